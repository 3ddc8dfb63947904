//! `dcarc run`: simulate one scenario and write the trajectory, the summary
//! and the plots.

pub use crate::figure::{figure, figure_for_run};
use crate::output::{write_atomic, OutputDir};
use crate::plot::render;
use anyhow::{Context, Result};
use dcarc_sim::plan::{ControllerPlan, Plan};
use dcarc_sim::scenario::Mode;
use dcarc_sim::sim::{
    simulate_report, status_name, Decimated, Finished, Guarantee, Observer, Progress, Quantity,
    Row, RunStatus, RunSummary, Setup, SimError, VouchedCheck, Warning,
};
use serde::Serialize;
use std::io::Write;
use std::path::Path;

/// Streams every logged row to a CSV file, one column per
/// [`Quantity`] of the row (the header comes from the first row).
pub struct CsvObserver<W: Write> {
    w: csv::Writer<W>,
    columns: Vec<Quantity>,
    buf: Vec<String>,
}

impl<W: Write> CsvObserver<W> {
    /// Wraps a writer.
    pub fn new(w: W) -> Self {
        Self {
            w: csv::Writer::from_writer(w),
            columns: Vec::new(),
            buf: Vec::new(),
        }
    }

    /// Flushes the writer.
    pub fn flush(&mut self) -> std::io::Result<()> {
        self.w.flush()
    }
}

impl<W: Write> Observer for CsvObserver<W> {
    fn record(&mut self, r: &Row<'_>) -> Result<(), String> {
        if self.columns.is_empty() {
            self.columns = r.columns();
            let header = self.columns.iter().map(|q| q.name());
            self.w.write_record(header).map_err(|e| e.to_string())?;
        }
        self.buf.clear();
        for &q in &self.columns {
            self.buf.push(match q {
                Quantity::Status => status_name(r.terms.status).to_string(),
                q => format!("{:e}", r.value(q)),
            });
        }
        self.w.write_record(&self.buf).map_err(|e| e.to_string())
    }
}

struct Tee<'a>(&'a mut dyn Observer, &'a mut dyn Observer);

impl Observer for Tee<'_> {
    fn record(&mut self, r: &Row<'_>) -> Result<(), String> {
        self.0.record(r)?;
        self.1.record(r)
    }
}

/// `summary.json`.
#[derive(Debug, Serialize)]
pub struct Summary<'a> {
    /// Scenario name.
    pub scenario: &'a str,
    /// Law.
    pub controller: dcarc_sim::scenario::LawKind,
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
    /// Valid but doubtful settings.
    pub warnings: &'a [Warning],
    /// The design report (gains, λ_V, conditions): [`design_json`].
    pub design: serde_json::Value,
    /// Metrics and run statistics.
    pub run: &'a RunSummary,
}

impl<'a> Summary<'a> {
    /// The `summary.json` of a run of `setup` that ended with `run` (and
    /// `stopped`, the reason it stopped early, if it did); `warnings` are
    /// [`dcarc_sim::sim::warnings`] of `setup`. The Python package builds its
    /// `RunResult.summary` with this same function.
    pub fn new(
        setup: &'a Setup,
        run: &'a RunSummary,
        stopped: Option<&SimError>,
        warnings: &'a [Warning],
    ) -> Self {
        let plan = &setup.plan;
        Summary {
            scenario: &plan.name,
            controller: plan.controller.kind(),
            mode: plan.mode(),
            status: stopped.map_or(RunStatus::Completed, RunStatus::from),
            error: stopped.map(|e| e.to_string()),
            guarantee: &run.guarantee,
            vouched: &run.vouched,
            warnings,
            design: design_json(setup),
            run,
        }
    }
}

/// What `dcarc design --json` prints for a single-input scenario: [`design_json`]
/// with the vouched constants checked before the run
/// ([`dcarc_sim::sim::vouched_before_run`]) and the warnings
/// ([`dcarc_sim::sim::warnings`]).
pub fn design_report(setup: &Setup) -> Result<serde_json::Value> {
    let mut d = design_json(setup);
    d["vouched_before_run"] = serde_json::to_value(dcarc_sim::sim::vouched_before_run(setup))?;
    d["warnings"] = serde_json::to_value(dcarc_sim::sim::warnings(setup))?;
    Ok(d)
}

/// The error system of (28)–(30) as plain rows (`XiSystem` holds nalgebra
/// matrices), with the eigenvalues of `A_ξ` that the `no_std` core does not
/// compute. λ(P_ξ) and k_Q are `None` when `x_ξ` is empty (n = 1 without
/// compensator).
#[derive(Debug, Serialize)]
pub struct XiJson {
    /// `A_ξ` of (29), rows.
    pub a_xi: Vec<Vec<f64>>,
    /// Eigenvalues of `A_ξ` as `[re, im]` pairs.
    pub a_xi_eigenvalues: Vec<[f64; 2]>,
    /// `B_ξ` of (29).
    pub b_xi: Vec<f64>,
    /// `Q_ξ` of (30), rows.
    pub q_xi: Vec<Vec<f64>>,
    /// `P_ξ` solving (30), rows.
    pub p_xi: Vec<Vec<f64>>,
    /// `‖A_ξᵀP_ξ + P_ξA_ξ + Q_ξ‖_F/‖Q_ξ‖_F`.
    pub lyapunov_residual: f64,
    /// λ_min(P_ξ).
    pub lambda_min_p: Option<f64>,
    /// λ_max(P_ξ).
    pub lambda_max_p: Option<f64>,
    /// k_Q of (34).
    pub k_q: Option<f64>,
    /// δ_ξ of (32).
    pub delta_xi: f64,
    /// δ_xξ of (32).
    pub delta_x_xi: f64,
}

fn rows(m: &dcarc::nalgebra::DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| m.row(i).iter().copied().collect())
        .collect()
}

impl XiJson {
    /// The error system of `setup` (the α layer's for backstepping).
    pub fn new(setup: &Setup) -> Self {
        let xi = &setup.xi;
        let nx = xi.a_xi.nrows();
        let eig = if nx == 0 {
            Vec::new()
        } else {
            let mut v: Vec<[f64; 2]> = xi
                .a_xi
                .complex_eigenvalues()
                .iter()
                .map(|c| [c.re, c.im])
                .collect();
            v.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
            v
        };
        let some = |v: f64| (nx > 0).then_some(v);
        Self {
            a_xi: rows(&xi.a_xi),
            a_xi_eigenvalues: eig,
            b_xi: xi.b_xi.iter().copied().collect(),
            q_xi: rows(&xi.q_xi),
            p_xi: rows(&xi.p_xi),
            lyapunov_residual: xi.lyapunov_residual,
            lambda_min_p: some(xi.lambda_min_p),
            lambda_max_p: some(xi.lambda_max_p),
            k_q: some(xi.k_q),
            delta_xi: xi.delta_xi,
            delta_x_xi: xi.delta_x_xi,
        }
    }
}

fn object(v: impl Serialize) -> serde_json::Map<String, serde_json::Value> {
    match serde_json::to_value(v) {
        Ok(serde_json::Value::Object(m)) => m,
        _ => unreachable!("a struct serializes to a JSON object"),
    }
}

/// The design of a scenario as JSON (what `dcarc design --json` prints and
/// `summary.json` holds under `design`): the core's [`dcarc::DesignReport`]
/// (serialized by dcarc's `serde` feature), the error system ([`XiJson`]),
/// the δ_φ of (23) used and the region of a catalogue δ_φ. `conditions`
/// lists every condition checked. For backstepping (§5) the fields above
/// describe the α layer (33), and `backstepping` holds the core's
/// [`dcarc::BacksteppingReport`] (without `alpha_layer`, which is the top
/// level) with what the scenario told the controller: δ_φu3, δ_φu4, δ_u.
pub fn design_json(setup: &Setup) -> serde_json::Value {
    let mut j = object(setup.report);
    j.extend(object(XiJson::new(setup)));
    j.insert("delta_phi".into(), setup.delta_phi.clone().into());
    j.insert(
        "operating_region".into(),
        serde_json::to_value(&setup.region).unwrap_or_default(),
    );
    if let Some(b) = &setup.backstepping {
        let (dphi_u3, dphi_u4, delta_u) = input_layer_bounds(setup);
        j.insert(
            "conditions".into(),
            serde_json::to_value(setup.conditions()).unwrap_or_default(),
        );
        let mut bj = object(b.report);
        bj.remove("alpha_layer");
        bj.insert("delta_phi_u3".into(), dphi_u3.into());
        bj.insert("delta_phi_u4".into(), dphi_u4.into());
        bj.insert("delta_u".into(), delta_u.into());
        j.insert("backstepping".into(), bj.into());
    }
    j.into()
}

/// What a backstepping scenario told the controller about the input layer:
/// `(δ_φu3, δ_φu4, δ_u)` of (43)–(45) (zeros for every other law).
fn input_layer_bounds(setup: &Setup) -> (f64, f64, f64) {
    let delta_u = setup.plan.plant.input.as_ref().map_or(0.0, |i| i.delta_u);
    match &setup.plan.controller {
        ControllerPlan::Backstepping(b) => (b.delta_phi_u3, b.delta_phi_u4, delta_u),
        _ => (0.0, 0.0, delta_u),
    }
}

/// Prints the design report for people.
pub fn print_design(name: &str, setup: &Setup) {
    let r = &setup.report;
    let d = XiJson::new(setup);
    println!("design of {name}: n = {}, n_c = {}", r.n, r.n_c);
    match dcarc_sim::sim::Theorem::of(setup) {
        Some(th) => println!("  guarantee: {th}, part A: {}", th.statement()),
        None => println!(
            "  guarantee: none (law = \"{}\" has no theorem in this theory)",
            setup.plan.controller.kind().name()
        ),
    }
    if !d.a_xi.is_empty() {
        println!("  A_xi (29) = {:?}", d.a_xi);
        println!("  eigenvalues of A_xi = {:?}", d.a_xi_eigenvalues);
        println!(
            "  P_xi (30) = {:?}   (residual {:.2e})",
            d.p_xi, d.lyapunov_residual
        );
        println!(
            "  lambda(P_xi) in [{:.6}, {:.6}], k_Q = {:.6}",
            d.lambda_min_p.unwrap_or(f64::NAN),
            d.lambda_max_p.unwrap_or(f64::NAN),
            d.k_q.unwrap_or(f64::NAN)
        );
        println!(
            "  delta_phi (23) = {:?} -> delta_xi = {:.6}, delta_xxi = {:.6} (32)",
            setup.delta_phi, d.delta_xi, d.delta_x_xi
        );
        if let Some(m) = &setup.region {
            println!("  (delta_phi from the catalogue, valid while |x_j| <= {m:?})");
        }
    }
    for c in setup.conditions() {
        let tag = if c.holds { " ok " } else { "FAIL" };
        println!(
            "  [{tag}] {:<62} lhs = {:<12.6} rhs = {:<12.6}",
            c.name, c.lhs, c.rhs
        );
    }
    println!("  k_s1 = {} (required >= {})", r.k_s1, r.k_s1_required);
    println!(
        "  lambda_V (38) = {:.6}; V_s(inf) <= eps/lambda_V = {:.4e}; |e_1(inf)| <= {:.4e}",
        r.lambda_v, r.predicted_final_vs, r.predicted_final_e1
    );
    if let Some(bs) = &setup.backstepping {
        let b = &bs.report;
        let (dphi_u3, dphi_u4, delta_u) = input_layer_bounds(setup);
        // The core's serialized name ("closed_form", "autodiff").
        let partials = serde_json::to_value(b.partials).unwrap_or_default();
        println!(
            "  backstepping (46), partials of alpha_s: {}",
            partials.as_str().unwrap_or("?")
        );
        println!(
            "  delta_phiu3 = {}, delta_phiu4 = {} (44)-(45); delta_u = {}; |d alpha_s/d xi| <= {:.6}",
            dphi_u3, dphi_u4, delta_u,
            b.alpha_s_xi_bound
        );
        println!(
            "  d_1 = {}, d_2 = {}, d_3 = {}; k_su = {} (required >= {} by (55))",
            b.d_1, b.d_2, b.d_3, b.k_su, b.k_su_required
        );
        println!(
            "  lambda_V (56) = {:.6}; eps_V = eps + eps_u = {}; V_st(inf) <= eps_V/lambda_V = {:.4e}; |e_1(inf)| <= {:.4e}",
            b.lambda_v, b.epsilon_v, b.predicted_final_vst, b.predicted_final_e1
        );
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

/// Runs `scenario_path` and writes `out/{trajectory.csv, summary.json, plot.png, plot.svg}`
/// (a manipulator scenario, `[plant] kind = "manipulator"`, goes to [`crate::arm::run`]).
/// A run that stops early still writes what it has and then returns the
/// [`dcarc_sim::sim::SimError`] (with where the data is) as the error.
pub fn run(scenario_path: &Path, out: &Path, force: bool, quiet: bool) -> Result<RunOutcome> {
    if crate::arm::is_manipulator_file(scenario_path) {
        return crate::arm::run(scenario_path, out, force, quiet);
    }
    let setup = Setup::from_plan(Plan::from_file(scenario_path)?)?;
    let plan = &setup.plan;
    let warnings = dcarc_sim::sim::warnings(&setup);
    let dir = OutputDir::create(out, force)?;
    let file = std::fs::File::create(dir.file("trajectory.csv"))
        .context("cannot create trajectory.csv")?;
    let mut csv_obs = CsvObserver::new(std::io::BufWriter::new(file));
    let mut dec = Decimated::for_horizon(&plan.horizon, 20_000);
    let progress = Progress::new();
    let finished = with_progress(!quiet, plan.horizon.t_end, &progress, || {
        simulate_report(&setup, &mut Tee(&mut csv_obs, &mut dec), Some(&progress))
    })?;
    csv_obs.flush().context("cannot write trajectory.csv")?;
    drop(csv_obs);

    let Finished {
        summary: run,
        stopped,
    } = finished;
    let summary = Summary::new(&setup, &run, stopped.as_ref(), &warnings);
    write_atomic(
        &dir.file("summary.json"),
        serde_json::to_string_pretty(&summary)?.as_bytes(),
    )?;
    let fig = figure_for_run(&setup, &dec.rec, &run.guarantee);
    let height = crate::figure::run_figure_height(fig.panels.len());
    render(&fig, &dir.file("plot.png"), 1200, height)?;
    render(&fig, &dir.file("plot.svg"), 1200, height)?;
    let target = dir.commit()?;
    if !quiet {
        print_summary(&summary, &target);
    }
    if let Some(e) = stopped {
        return Err(anyhow::Error::new(e).context(format!(
            "the run stopped early (data up to that time is in {})",
            target.display()
        )));
    }
    Ok(RunOutcome {
        guarantee_broken: run.guarantee.broken(),
        vouched_failed: run
            .vouched
            .iter()
            .filter(|c| !c.held)
            .map(|c| c.name.clone())
            .collect(),
    })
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

fn print_summary(s: &Summary<'_>, target: &Path) {
    println!("scenario      {}", s.scenario);
    println!(
        "controller    {} ({} mode)",
        s.controller.name(),
        match s.mode {
            Mode::Continuous => "continuous",
            Mode::Sampled => "sampled-data",
        }
    );
    let r = s.run;
    let m = &r.metrics;
    println!(
        "tracking      rms |e| = {}, max |e| = {}  (over {} evaluation points)",
        num(m.rms_e),
        num(m.max_e),
        m.points
    );
    println!(
        "final window  rms |e| = {}, max |e| = {}  (from t = {} s; predicted final bound {})",
        num(m.rms_e_final),
        num(m.max_e_final),
        num(m.final_window_start),
        if s.guarantee.theorem.is_some() {
            num(s.guarantee.predicted_final_e1)
        } else {
            "none for this law".into()
        }
    );
    print_guarantee(s.guarantee, s.vouched, s.warnings);
    println!(
        "input         max |u| = {}, rms u = {}, chattering = {} per s",
        num(m.max_u),
        num(m.rms_u),
        num(m.chattering)
    );
    println!(
        "estimates     theta_hat = {:?} (true {:?}), stayed in box: {}",
        r.theta_hat_final
            .iter()
            .map(|v| (v * 1e4).round() / 1e4)
            .collect::<Vec<_>>(),
        r.theta_true,
        m.theta_hat_in_box
    );
    println!(
        "wrote         {}/{{trajectory.csv, summary.json, plot.png, plot.svg}}",
        target.display()
    );
}
