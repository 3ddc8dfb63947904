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
        match e.downcast_ref::<Refused>() {
            Some(Refused::Usage(_)) => Exit::Usage,
            Some(Refused::Invalid(_)) => Exit::Input,
            None if e.downcast_ref::<ScenarioError>().is_some() => Exit::Input,
            None => Exit::Failed,
        }
    }
}

impl From<Exit> for ExitCode {
    fn from(e: Exit) -> Self {
        ExitCode::from(e.code())
    }
}

/// A refusal by the command itself, with what kind of exit it gets.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Refused {
    /// The command line asks for something the command will not do, e.g.
    /// an output directory overwritten without `--force` (exit code 2, like
    /// clap's own usage errors).
    Usage(String),
    /// An input refused by the command rather than the scenario loader, e.g.
    /// a study without the table a command needs, or shard directories that
    /// do not belong together (exit code 3).
    Invalid(String),
}

impl fmt::Display for Refused {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Refused::Usage(m) | Refused::Invalid(m) => f.write_str(m),
        }
    }
}

impl std::error::Error for Refused {}

/// Returns early with a [`Refused::Usage`] error.
#[macro_export]
macro_rules! usage {
    ($($arg:tt)*) => {
        return Err(anyhow::Error::new($crate::exit::Refused::Usage(format!($($arg)*))))
    };
}

/// Returns early with a [`Refused::Invalid`] error.
#[macro_export]
macro_rules! invalid {
    ($($arg:tt)*) => {
        return Err(anyhow::Error::new($crate::exit::Refused::Invalid(format!($($arg)*))))
    };
}
