//! `dcarc run`: simulate one scenario of any plant kind and write the
//! trajectory, the summary and the plots — one path for every kind, with the
//! kind supplying its columns (the engine's rows), its design report and its
//! figure ([`crate::report::Report`]).

use crate::output::{write_atomic, OutputDir};
use crate::plot::render;
use crate::report::{with_report, Estimate, Report, Visit};
use anyhow::{Context, Result};
use dcarc_sim::scenario::Mode;
use dcarc_sim::sim::{
    status_word, Decimated, Guarantee, Observer, Progress, Quantity, Row, RunReport, RunStatus,
    SimError, Tee, VouchedCheck, Warning,
};
use dcarc_sim::Setup;
use serde::Serialize;
use std::io::Write;
use std::path::Path;

/// Streams every logged row to a CSV file, one column per quantity of the
/// run (the header comes from the first row); numbers in `{:e}`, the step
/// status as a word.
pub struct CsvObserver<W: Write> {
    w: csv::Writer<W>,
    started: bool,
    buf: Vec<String>,
}

impl<W: Write> CsvObserver<W> {
    /// Wraps a writer.
    pub fn new(w: W) -> Self {
        Self {
            w: csv::Writer::from_writer(w),
            started: false,
            buf: Vec::new(),
        }
    }

    /// Flushes the writer.
    pub fn flush(&mut self) -> std::io::Result<()> {
        self.w.flush()
    }
}

impl<W: Write, Q: Quantity> Observer<Q> for CsvObserver<W> {
    fn record(&mut self, r: &Row<'_, Q>) -> Result<(), String> {
        if !self.started {
            self.started = true;
            let header = r.columns.names();
            self.w.write_record(header).map_err(|e| e.to_string())?;
        }
        self.buf.clear();
        for (&q, &v) in r.columns.quantities().iter().zip(r.values) {
            self.buf.push(if q.is_status() {
                status_word(v).to_string()
            } else {
                format!("{v:e}")
            });
        }
        self.w.write_record(&self.buf).map_err(|e| e.to_string())
    }
}

/// `summary.json`, whatever the plant kind; `R` is the kind's run summary.
#[derive(Debug, Serialize)]
pub struct Summary<'a, R> {
    /// Scenario name.
    pub scenario: &'a str,
    /// The plant kind where it is not the single-input default (`"manipulator"`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub plant: Option<&'static str>,
    /// The law, as the scenario names it.
    pub controller: &'static str,
    /// Simulation mode.
    pub mode: Mode,
    /// `"completed"`, `"diverged"` or `"failed: …"`.
    pub status: RunStatus,
    /// Error message when the run stopped early.
    pub error: Option<String>,
    /// Which theorem speaks of the run, whether the run is covered by its
    /// hypotheses (and if not, why), the envelope excess over every
    /// evaluation point, and the verdict — only where covered.
    pub guarantee: &'a Guarantee,
    /// Every constant the scenario vouches for, checked along the run
    /// (and before it where the reference alone determines it).
    pub vouched: &'a [VouchedCheck],
    /// Valid but doubtful settings (kinds that give advice).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub warnings: Option<&'a [Warning]>,
    /// The design report: [`Report::design_json`].
    pub design: serde_json::Value,
    /// Metrics and run statistics (the kind's run summary).
    pub run: &'a R,
    /// θ̂ at the end by parameter name (kinds with named parameters).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub estimates: Option<Vec<Estimate>>,
}

impl<'a, R: RunReport + Serialize> Summary<'a, R> {
    /// The `summary.json` of a run of `setup` that ended with `run` (and
    /// `stopped`, the reason it stopped early, if it did); `warnings` are the
    /// setup's advice ([`dcarc_sim::Designed::warnings`]). The Python package
    /// builds its `RunResult.summary` with this same function.
    pub fn new<S: Report<Summary = R>>(
        setup: &'a S,
        run: &'a R,
        stopped: Option<&SimError>,
        warnings: Option<&'a [Warning]>,
    ) -> Self {
        Summary {
            scenario: setup.name(),
            plant: setup.plant_tag(),
            controller: setup.law_name(),
            mode: setup.mode(),
            status: stopped.map_or(RunStatus::Completed, RunStatus::from),
            error: stopped.map(|e| e.to_string()),
            guarantee: run.guarantee(),
            vouched: run.vouched(),
            warnings,
            design: setup.design_json(),
            run,
            estimates: setup.estimates(run),
        }
    }
}

/// What a finished `run` found, for the exit status of `--strict`.
#[derive(Debug, Clone, PartialEq)]
pub struct RunOutcome {
    /// The run is covered by its theorem and the bound did not hold.
    pub guarantee_broken: bool,
    /// The vouched constants that did not hold (their scenario keys).
    pub vouched_failed: Vec<String>,
}

impl RunOutcome {
    /// What `--strict` refuses, in words (`None`: nothing).
    pub fn strict_failure(&self) -> Option<String> {
        let mut why = Vec::new();
        if self.guarantee_broken {
            why.push("the covered guarantee did not hold".to_string());
        }
        if !self.vouched_failed.is_empty() {
            why.push(format!(
                "vouched constants did not hold: {}",
                self.vouched_failed.join("; ")
            ));
        }
        (!why.is_empty()).then(|| why.join(", and "))
    }
}

/// Shows a progress bar on a terminal while `work` runs longer than a
/// second, from the simulated time in `progress` (up to `t_end`).
fn with_progress<R>(show: bool, t_end: f64, progress: &Progress, work: impl FnOnce() -> R) -> R {
    use std::io::IsTerminal;
    if !show || !std::io::stderr().is_terminal() {
        return work();
    }
    let done = std::sync::atomic::AtomicBool::new(false);
    std::thread::scope(|scope| {
        scope.spawn(|| {
            let start = std::time::Instant::now();
            let mut bar: Option<indicatif::ProgressBar> = None;
            while !done.load(std::sync::atomic::Ordering::Relaxed) {
                std::thread::sleep(std::time::Duration::from_millis(100));
                if bar.is_none() && start.elapsed().as_secs_f64() > 1.0 {
                    let b = indicatif::ProgressBar::new(1000);
                    if let Ok(style) = indicatif::ProgressStyle::with_template(
                        "{bar:40} {msg} (elapsed {elapsed}, about {eta} left)",
                    ) {
                        b.set_style(style);
                    }
                    bar = Some(b);
                }
                if let Some(b) = &bar {
                    let t = progress.get();
                    b.set_position((1000.0 * t / t_end).clamp(0.0, 1000.0) as u64);
                    b.set_message(format!("t = {t:.4} of {t_end} s"));
                }
            }
            if let Some(b) = bar {
                b.finish_and_clear();
            }
        });
        let r = work();
        done.store(true, std::sync::atomic::Ordering::Relaxed);
        r
    })
}

/// Runs `scenario_path` (any plant kind) and writes
/// `out/{trajectory.csv, summary.json, plot.png, plot.svg}`. A run that stops
/// early still writes what it has and then returns the [`SimError`] (with
/// where the data is) as the error.
pub fn run(scenario_path: &Path, out: &Path, force: bool, quiet: bool) -> Result<RunOutcome> {
    let setup = Setup::from_file(scenario_path)?;
    with_report(&setup, Run { out, force, quiet })
}

/// The one run path, generic over the kind.
struct Run<'a> {
    out: &'a Path,
    force: bool,
    quiet: bool,
}

impl Visit for Run<'_> {
    type Output = Result<RunOutcome>;

    fn visit<S: Report>(self, setup: &S) -> Result<RunOutcome> {
        let warnings = setup.warnings();
        let dir = OutputDir::create(self.out, self.force)?;
        let file = std::fs::File::create(dir.file("trajectory.csv"))
            .context("cannot create trajectory.csv")?;
        let mut csv_obs = CsvObserver::new(std::io::BufWriter::new(file));
        let horizon = setup.horizon();
        let mut dec = Decimated::for_horizon(horizon, 20_000);
        let progress = Progress::new();
        let finished = with_progress(!self.quiet, horizon.t_end, &progress, || {
            setup.simulate(&mut Tee(&mut csv_obs, &mut dec), Some(&progress))
        })?;
        csv_obs.flush().context("cannot write trajectory.csv")?;
        drop(csv_obs);

        let run = &finished.summary;
        let stopped = finished.stopped.as_ref();
        let summary = Summary::new(setup, run, stopped, warnings.as_deref());
        write_atomic(
            &dir.file("summary.json"),
            serde_json::to_string_pretty(&summary)?.as_bytes(),
        )?;
        let fig = setup.figure(&dec.rec, run.guarantee());
        let height = crate::figure::run_figure_height(fig.panels.len());
        render(&fig, &dir.file("plot.png"), 1200, height)?;
        render(&fig, &dir.file("plot.svg"), 1200, height)?;
        let target = dir.commit()?;
        if !self.quiet {
            print_summary(setup, &summary, run, &target);
        }
        if let Some(e) = finished.stopped {
            return Err(anyhow::Error::new(e).context(format!(
                "the run stopped early (data up to that time is in {})",
                target.display()
            )));
        }
        Ok(RunOutcome {
            guarantee_broken: run.guarantee().broken(),
            vouched_failed: run
                .vouched()
                .iter()
                .filter(|c| !c.held)
                .map(|c| c.name.clone())
                .collect(),
        })
    }
}

/// `x` with 4 significant digits, plain or in e-notation as fits.
pub(crate) fn num(x: f64) -> String {
    if x == 0.0 || (1e-3..1e4).contains(&x.abs()) {
        format!("{}", (x * 1e4).round() / 1e4)
    } else {
        format!("{x:.3e}")
    }
}

/// The guarantee, the vouched constants and the warnings for people.
pub fn print_guarantee(g: &Guarantee, vouched: &[VouchedCheck], warnings: &[Warning]) {
    match g.theorem {
        None => println!(
            "guarantee     none: {}",
            g.not_covered_because.first().map_or("", |s| s.as_str())
        ),
        Some(th) => {
            println!("{:<13} {}", th.to_string(), g.statement);
            let excess = format!(
                "max[{} - envelope] = {} at t = {} s",
                g.quantity,
                num(g.envelope_max_excess),
                num(g.envelope_max_excess_t)
            );
            match g.held {
                Some(true) => println!("              covered: {excess} -> bound held"),
                Some(false) => println!(
                    "              covered: {excess} -> bound VIOLATED (tolerance {})",
                    num(g.envelope_tolerance)
                ),
                None => {
                    println!("              NOT covered by its hypotheses, no verdict:");
                    for why in &g.not_covered_because {
                        println!("                - {why}");
                    }
                    println!("              (for information: {excess})");
                }
            }
        }
    }
    for c in vouched {
        let before = c.before_run.as_ref().map_or(String::new(), |b| {
            format!(
                "; before the run, worst case over the box: {} at t = {} s{}",
                num(b.worst_ratio),
                num(b.at_t),
                if b.held { "" } else { " (exceeds 1)" }
            )
        });
        let values: Vec<String> = c.value.iter().map(|&v| num(v)).collect();
        println!(
            "{}{} = [{}]: worst actual/{} = {} at t = {} s -> {}{before}",
            if c.estimated {
                "estimated     "
            } else {
                "vouched       "
            },
            c.name,
            values.join(", "),
            if c.estimated { "estimate" } else { "vouched" },
            num(c.worst_ratio),
            num(c.at_t),
            if c.held { "held" } else { "DOES NOT HOLD" },
        );
    }
    for w in warnings {
        println!("warning       {}: {}", w.field, w.message);
    }
}

/// The run for people: the scenario and the controller, the kind's metrics
/// around the guarantee, and where the files are.
fn print_summary<S: Report>(
    setup: &S,
    s: &Summary<'_, S::Summary>,
    run: &S::Summary,
    target: &Path,
) {
    println!("scenario      {}{}", s.scenario, setup.scenario_note(run));
    println!(
        "controller    {} ({} mode)",
        s.controller,
        match s.mode {
            Mode::Continuous => "continuous",
            Mode::Sampled => "sampled-data",
        }
    );
    setup.print_metrics(run);
    print_guarantee(s.guarantee, s.vouched, s.warnings.unwrap_or(&[]));
    setup.print_estimates(run);
    println!(
        "wrote         {}/{{trajectory.csv, summary.json, plot.png, plot.svg}}",
        target.display()
    );
}
