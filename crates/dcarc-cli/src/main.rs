//! The `dcarc` command-line tool.

use clap::{Parser, Subcommand};
use dcarc_cli::exit::Exit;
use dcarc_cli::{compare, robot, run, schema};
use std::path::PathBuf;
use std::process::ExitCode;

/// Where a newcomer finds the file formats (the `after_help` of the commands that read files).
const FILES_HELP: &str = "Scenario files: examples/*.toml; study files: examples/studies/*.toml.\n\
Every table and key, with units, defaults and rules: docs/scenarios.md.\n\
JSON Schema for editors and validators: `dcarc schema` (`dcarc schema study`).";

/// Adaptive robust control (ARC) and desired compensation ARC (DCARC): design, simulate, compare.
///
/// Exit status: 0 success; 1 --strict refused the result (a covered guarantee
/// broken, or a vouched constant that did not hold); 2 usage error; 3 invalid
/// input (a scenario or study refused); 4 failed run (stopped early, or output
/// not written).
#[derive(Debug, Parser)]
#[command(name = "dcarc", version, about, after_help = FILES_HELP)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Simulate a scenario; write trajectory.csv, summary.json, plot.png and plot.svg.
    #[command(after_help = FILES_HELP)]
    Run {
        /// Scenario file (TOML).
        scenario: PathBuf,
        /// Output directory (must be empty or absent unless --force).
        #[arg(long, default_value = "out/run")]
        out: PathBuf,
        /// Replace a non-empty output directory.
        #[arg(long)]
        force: bool,
        /// Print nothing on success.
        #[arg(long)]
        quiet: bool,
        /// Exit with status 1 when the run is covered by its theorem and the
        /// bound did not hold, or when a vouched constant did not hold.
        #[arg(long)]
        strict: bool,
    },
    /// Run a comparative study: controllers × conditions × seeds; tables, plots, report, claim verdict.
    #[command(after_help = FILES_HELP)]
    Compare {
        /// Study file (TOML).
        study: PathBuf,
        /// Output directory.
        #[arg(long, default_value = "out/compare")]
        out: PathBuf,
        /// Replace a non-empty output directory.
        #[arg(long)]
        force: bool,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Print nothing on success.
        #[arg(long)]
        quiet: bool,
        /// Exit with status 1 when a run's covered guarantee broke or a
        /// vouched constant did not hold.
        #[arg(long)]
        strict: bool,
    },
    /// Run the study's [sweep] grid in parallel; heat maps per controller.
    #[command(after_help = FILES_HELP)]
    Sweep {
        /// Study file (TOML) with a [sweep] table.
        study: PathBuf,
        /// Output directory.
        #[arg(long, default_value = "out/sweep")]
        out: PathBuf,
        /// Replace a non-empty output directory.
        #[arg(long)]
        force: bool,
        /// Run only the I-th of N deterministic slices (for job arrays), e.g. 0/4.
        #[arg(long)]
        shard: Option<String>,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Print nothing on success.
        #[arg(long)]
        quiet: bool,
    },
    /// Merge the outputs of sweep shards into the unsharded result.
    Merge {
        /// Shard output directories.
        dirs: Vec<PathBuf>,
        /// Output directory.
        #[arg(long)]
        out: PathBuf,
        /// Replace a non-empty output directory.
        #[arg(long)]
        force: bool,
    },
    /// Check a scenario's design conditions and print the guaranteed bounds.
    #[command(after_help = FILES_HELP)]
    Design {
        /// Scenario file (TOML).
        scenario: PathBuf,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Rigid-body dynamics of a URDF at one state: M, G, C, Y, τ = Yθ, forward dynamics.
    ///
    /// How anyone checks dcarc against another library (tests/pinocchio/ does it against
    /// pinocchio). Values are comma-separated, one per joint: --q=-0.5,1.2 or --q -0.5,1.2.
    Robot {
        #[command(subcommand)]
        command: robot::RobotCommand,
    },
    /// Print the JSON Schema of scenario files (or of study files), for editors and validators.
    Schema {
        /// Which kind of file.
        #[arg(value_enum, default_value = "scenario")]
        kind: schema::SchemaKind,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Run {
            scenario,
            out,
            force,
            quiet,
            strict,
        } => run::run(&scenario, &out, force, quiet).map(|o| match o.strict_failure() {
            Some(why) if strict => {
                eprintln!("strict: {why}");
                Exit::Strict
            }
            _ => Exit::Success,
        }),
        Command::Design { scenario, json } => {
            dcarc_cli::report::design(&scenario, json).map(|()| Exit::Success)
        }
        Command::Compare {
            study,
            out,
            force,
            threads,
            quiet,
            strict,
        } => compare::compare(&study, &out, force, threads, quiet).map(|o| {
            if strict && !o.strict_failures.is_empty() {
                eprintln!("strict: {}", o.strict_failures.join("; "));
                Exit::Strict
            } else {
                Exit::Success
            }
        }),
        Command::Sweep {
            study,
            out,
            force,
            shard,
            threads,
            quiet,
        } => shard
            .as_deref()
            .map(compare::parse_shard)
            .transpose()
            .and_then(|s| compare::sweep(&study, &out, force, s, threads, quiet))
            .map(|()| Exit::Success),
        Command::Merge { dirs, out, force } => {
            compare::merge(&dirs, &out, force).map(|()| Exit::Success)
        }
        Command::Robot { command } => robot::run(command).map(|()| Exit::Success),
        Command::Schema { kind } => schema::print_schema(kind).map(|()| Exit::Success),
    };
    match result {
        Ok(exit) => exit.into(),
        Err(e) => {
            eprintln!("error: {e:#}");
            Exit::of(&e).into()
        }
    }
}
