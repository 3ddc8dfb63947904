//! The exit status of `dcarc`, one code per kind of outcome, so that
//! scripts and CI jobs can tell a refused input from a failed run.
//!
//! | code | meaning |
//! |------|---------|
//! | 0 | success (with `--strict`: and every covered guarantee held, every vouched constant held) |
//! | 1 | `--strict`: a covered guarantee was broken or a vouched constant did not hold |
//! | 2 | usage error: bad command line, or an output directory that would be overwritten without `--force` |
//! | 3 | invalid input: a scenario or study file that cannot be read, parsed, validated or designed |
//! | 4 | failed run: the simulation stopped early (diverged, integration failed) or output could not be written |

use dcarc_sim::scenario::ScenarioError;
use std::fmt;
use std::process::ExitCode;

/// The kinds of outcome, with their exit codes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Exit {
    /// 0.
    Success,
    /// 1: `--strict` refused the result.
    Strict,
    /// 2: the command line was wrong.
    Usage,
    /// 3: the input file was refused.
    Input,
    /// 4: the run or the output failed.
    Failed,
}

impl Exit {
    /// The numeric code.
    pub fn code(self) -> u8 {
        match self {
            Exit::Success => 0,
            Exit::Strict => 1,
            Exit::Usage => 2,
            Exit::Input => 3,
            Exit::Failed => 4,
        }
    }

    /// The kind of an error returned by a command.
    pub fn of(e: &anyhow::Error) -> Exit {
        if e.downcast_ref::<Usage>().is_some() {
            Exit::Usage
        } else if e.downcast_ref::<ScenarioError>().is_some()
            || e.downcast_ref::<Invalid>().is_some()
        {
            Exit::Input
        } else {
            Exit::Failed
        }
    }
}

impl From<Exit> for ExitCode {
    fn from(e: Exit) -> Self {
        ExitCode::from(e.code())
    }
}

/// A usage error: the command line asks for something the command will
/// not do (exit code 2, like clap's own usage errors).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Usage(pub String);

impl fmt::Display for Usage {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Usage {}

/// Returns early with a [`Usage`] error.
#[macro_export]
macro_rules! usage {
    ($($arg:tt)*) => {
        return Err(anyhow::Error::new($crate::exit::Usage(format!($($arg)*))))
    };
}

/// An input refused by the command itself (not by the scenario loader),
/// e.g. a study without the table a command needs, or shard directories
/// that do not belong together (exit code 3).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Invalid(pub String);

impl fmt::Display for Invalid {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Invalid {}

/// Returns early with an [`Invalid`] error.
#[macro_export]
macro_rules! invalid {
    ($($arg:tt)*) => {
        return Err(anyhow::Error::new($crate::exit::Invalid(format!($($arg)*))))
    };
}
