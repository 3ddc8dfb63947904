//! `dcarc run` and `dcarc design` on a manipulator scenario (`[plant] kind =
//! "manipulator"`): the same outputs as a single-input run — trajectory.csv
//! (per-joint columns), summary.json (per-joint metrics, the guarantee
//! record, the vouched checks, the design), plot.png and plot.svg (a panel
//! group per joint) — and the same exit statuses (crates/dcarc-cli/src/exit.rs).

use crate::output::{write_atomic, OutputDir};
use crate::plot::{render, Figure, LineStyle, Panel, Series};
use crate::run::RunOutcome;
use anyhow::{Context, Result};
use dcarc_sim::arm::observe::{ArmDecimated, ArmObserver, ArmQuantity, ArmRecording, ArmRow};
use dcarc_sim::arm::plan::ArmTiming;
use dcarc_sim::arm::scenario::ArmLawKind;
use dcarc_sim::arm::{simulate_arm, ArmFinished, ArmRunSummary, ArmSetup};
use dcarc_sim::scenario::Mode;
use dcarc_sim::sim::{Guarantee, RunStatus, SimError, VouchedCheck};
use serde::Serialize;
use std::io::Write;
use std::path::Path;

/// `true` when the file at `path` is a manipulator scenario (unreadable: `false`,
/// and the single-input loader reports the read error).
pub fn is_manipulator_file(path: &Path) -> bool {
    std::fs::read_to_string(path)
        .map(|t| dcarc_sim::arm::resolve::is_manipulator(&t))
        .unwrap_or(false)
}

/// Streams every logged row to a CSV file, one column per [`ArmQuantity`].
pub struct ArmCsv<W: Write> {
    w: csv::Writer<W>,
    columns: Vec<ArmQuantity>,
    buf: Vec<String>,
}

impl<W: Write> ArmCsv<W> {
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

impl<W: Write> ArmObserver for ArmCsv<W> {
    fn record(&mut self, r: &ArmRow<'_>) -> Result<(), String> {
        if self.columns.is_empty() {
            self.columns = r.columns();
            let header = self.columns.iter().map(|q| q.name(r.param_names));
            self.w.write_record(header).map_err(|e| e.to_string())?;
        }
        self.buf.clear();
        for &q in &self.columns {
            self.buf.push(match q {
                ArmQuantity::Status => dcarc_sim::sim::status_name(r.out.status).to_string(),
                q => format!("{:e}", r.value(q)),
            });
        }
        self.w.write_record(&self.buf).map_err(|e| e.to_string())
    }
}

struct Tee<'a>(&'a mut dyn ArmObserver, &'a mut dyn ArmObserver);

impl ArmObserver for Tee<'_> {
    fn record(&mut self, r: &ArmRow<'_>) -> Result<(), String> {
        self.0.record(r)?;
        self.1.record(r)
    }
}

/// `summary.json` of a manipulator run.
#[derive(Debug, Serialize)]
pub struct ArmSummaryJson<'a> {
    /// Scenario name.
    pub scenario: &'a str,
    /// `"manipulator"`.
    pub plant: &'static str,
    /// The law.
    pub controller: ArmLawKind,
    /// Simulation mode.
    pub mode: Mode,
    /// `"completed"`, `"diverged"` or `"failed: …"`.
    pub status: RunStatus,
    /// Error message when the run stopped early.
    pub error: Option<String>,
    /// Theorem R-A/R-C: covered or not (why), the envelope excess, the verdict where covered.
    pub guarantee: &'a Guarantee,
    /// The vouched constants checked along the run (δ, the ζ of (R8)).
    pub vouched: &'a [VouchedCheck],
    /// The design: [`design_json`].
    pub design: serde_json::Value,
    /// Per-joint and whole-arm metrics and run statistics.
    pub run: &'a ArmRunSummary,
    /// θ̂ at the end by parameter name (free parameters only).
    pub estimates: Vec<Estimate>,
}

impl<'a> ArmSummaryJson<'a> {
    /// The `summary.json` of a manipulator run of `setup` that ended with
    /// `run` (and `stopped`, the reason it stopped early, if it did). The
    /// Python package builds its `RunResult.summary` with this same function.
    pub fn new(setup: &'a ArmSetup, run: &'a ArmRunSummary, stopped: Option<&SimError>) -> Self {
        let plan = &setup.plan;
        let pl = &plan.plant;
        let estimates = (0..plan.num_params())
            .filter(|&j| !pl.is_known(j))
            .map(|j| Estimate {
                param: pl.param_names[j].clone(),
                theta_hat: run.theta_hat_final[j],
                theta: run.theta_true[j],
                theta_min: pl.theta_min[j],
                theta_max: pl.theta_max[j],
            })
            .collect();
        ArmSummaryJson {
            scenario: &plan.name,
            plant: "manipulator",
            controller: plan.controller.law,
            mode: plan.mode(),
            status: stopped.map_or(RunStatus::Completed, RunStatus::from),
            error: stopped.map(|e| e.to_string()),
            guarantee: &run.guarantee,
            vouched: &run.vouched,
            design: design_json(setup),
            run,
            estimates,
        }
    }
}

/// One estimate at the end of a run.
#[derive(Debug, Serialize)]
pub struct Estimate {
    /// Parameter name.
    pub param: String,
    /// θ̂ at the end.
    pub theta_hat: f64,
    /// The true value at the end.
    pub theta: f64,
    /// The box.
    pub theta_min: f64,
    /// The box.
    pub theta_max: f64,
}

/// The design of a manipulator scenario as JSON (`dcarc design --json`,
/// `summary.json` `design`): the core's report (rates, bounds, conditions,
/// region, DCAL's conditions), the sampled estimates (k_m, k_M, ζ with its
/// source — the word "estimate" when sampled — b_i per term, the box
/// corners' consistency) and the gains as the law uses them.
pub fn design_json(setup: &ArmSetup) -> serde_json::Value {
    let plan = &setup.plan;
    let g = setup.controller.gains();
    serde_json::json!({
        "law": plan.controller.law,
        "joints": plan.plant.joint_names,
        "params": plan.plant.param_names,
        "theorem": setup.theorem().map(|t| t.number()),
        "report": setup.report,
        "sampled": setup.sampled,
        "zeta": setup.sampled.zeta,
        "zeta_source": setup.sampled.zeta_source,
        "mu": setup.controller.mu(),
        "lambda": g.lambda.as_slice(),
        "b": setup.sampled.b,
        "predicted_final_e": setup.predicted_final_e(),
        "v0": setup.v0,
    })
}

/// The gist of the design for people.
pub fn print_design(setup: &ArmSetup) {
    let plan = &setup.plan;
    let r = &setup.report;
    let sd = &setup.sampled;
    println!(
        "design of {}: {} joints ({}), {} parameters, law = {}",
        plan.name,
        plan.joints(),
        plan.plant.joint_names.join(", "),
        plan.num_params(),
        plan.controller.law.name()
    );
    match setup.theorem() {
        Some(th) => println!("  guarantee: {th}: {}", th.statement()),
        None => println!(
            "  guarantee: none (law = \"{}\" has no theorem in this theory)",
            plan.controller.law.name()
        ),
    }
    println!(
        "  k_m = {:.6}, k_M = {:.6} (estimate: {} configurations; consistent box points: {} vertices, {} interior)",
        sd.k_m, sd.k_big_m, sd.q_samples, sd.theta_pool.0, sd.theta_pool.1
    );
    match sd.zeta_source {
        "estimate" => println!(
            "  zeta (R8) = {:?} (estimate: fitted {:?} x safety factor {}; not a proof, every run checks it)",
            sd.zeta,
            sd.zeta_fitted.unwrap_or_default(),
            sd.zeta_safety.unwrap_or(f64::NAN)
        ),
        "given" => println!("  zeta (R8) = {:?} (given)", sd.zeta),
        _ => {}
    }
    let bounded: Vec<&str> = sd
        .split
        .iter()
        .filter(|t| t.side == "bounded")
        .map(|t| t.param.as_str())
        .collect();
    if !bounded.is_empty() {
        println!(
            "  bounded part of the mismatch -> b_i = {:?}: {} (R-D then does not follow)",
            sd.b,
            bounded.join(", ")
        );
    }
    println!(
        "  box corners physically consistent: {} ({} of {} checked fail{}; {})",
        sd.corners.all_consistent,
        sd.corners.failed,
        sd.corners.checked,
        sd.corners
            .first_failure
            .as_ref()
            .map_or(String::new(), |f| format!(", e.g. {f}")),
        sd.corners.method
    );
    for c in r.conditions.as_slice() {
        let tag = if c.holds { " ok " } else { "FAIL" };
        println!(
            "  [{tag}] {:<62} lhs = {:<12.6} rhs = {:<12.6}",
            c.name, c.lhs, c.rhs
        );
    }
    match plan.controller.law {
        ArmLawKind::Arc => println!(
            "  R-A: lambda = {:.6}; ||s(inf)||^2 <= {:.4e}; ||e(inf)|| <= {:.4e}",
            r.lambda_a, r.final_s_sq_a, r.final_e_a
        ),
        ArmLawKind::Dcarc | ArmLawKind::Drc => {
            println!(
                "  R-C: mu = {:.6}, beta = {:.6}, c_s = {:.6}, lambda_W = {:.6}; W(inf) <= {:.4e}; ||e(inf)|| <= {:.4e}",
                r.mu, r.beta, r.c_s, r.lambda_w, r.final_w, r.final_e_c
            );
            println!(
                "  region of (R8): {:?} (2 max(W(0), eps/lambda_W)/beta = {:.4e}, e_max^2 = {:.4e})",
                r.region, r.region_lhs, r.region_rhs
            );
        }
        _ => {}
    }
}

/// `dcarc design` on a manipulator scenario.
pub fn design(path: &Path, json: bool) -> Result<()> {
    let setup = ArmSetup::from_file(path)?;
    if json {
        println!("{}", serde_json::to_string_pretty(&design_json(&setup))?);
    } else {
        print_design(&setup);
    }
    Ok(())
}

/// `dcarc run` on a manipulator scenario: writes
/// `out/{trajectory.csv, summary.json, plot.png, plot.svg}`; a run that stops
/// early writes what it has and returns the error.
pub fn run(path: &Path, out: &Path, force: bool, quiet: bool) -> Result<RunOutcome> {
    let setup = ArmSetup::from_file(path)?;
    let plan = &setup.plan;
    let dir = OutputDir::create(out, force)?;
    let file = std::fs::File::create(dir.file("trajectory.csv"))
        .context("cannot create trajectory.csv")?;
    let mut csv = ArmCsv::new(std::io::BufWriter::new(file));
    let mut dec = ArmDecimated::new(plan.horizon.rows(), 20_000);
    let finished = simulate_arm(&setup, &mut Tee(&mut csv, &mut dec))?;
    csv.flush().context("cannot write trajectory.csv")?;
    drop(csv);
    let ArmFinished {
        summary: run,
        stopped,
    } = finished;
    let summary = ArmSummaryJson::new(&setup, &run, stopped.as_ref());
    write_atomic(
        &dir.file("summary.json"),
        serde_json::to_string_pretty(&summary)?.as_bytes(),
    )?;
    let fig = figure(&setup, &dec.rec, &run.guarantee);
    let height = crate::figure::run_figure_height(fig.panels.len());
    render(&fig, &dir.file("plot.png"), 1200, height)?;
    render(&fig, &dir.file("plot.svg"), 1200, height)?;
    let target = dir.commit()?;
    if !quiet {
        print_summary(&setup, &summary, &target);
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

fn print_summary(setup: &ArmSetup, s: &ArmSummaryJson<'_>, target: &Path) {
    let r = s.run;
    println!(
        "scenario      {} (manipulator, {} joints)",
        s.scenario,
        r.joints.len()
    );
    println!(
        "controller    {} ({} mode)",
        s.controller.name(),
        match s.mode {
            Mode::Continuous => "continuous",
            Mode::Sampled => "sampled-data",
        }
    );
    for j in &r.joints {
        println!(
            "joint {:<8} rms e = {:.4e}, max e = {:.4e}, final-window max e = {:.4e}; rms tau = {:.4}, torque noise = {:.3e}, chattering = {:.4e}/s",
            j.joint, j.rms_e, j.max_e, j.max_e_final, j.rms_tau, j.torque_noise, j.chattering
        );
    }
    println!(
        "whole arm     final-window max ||e|| = {:.4e} (predicted final bound {})",
        r.overall.max_e_final,
        if setup.theorem().is_some() {
            format!("{:.4e}", setup.predicted_final_e())
        } else {
            "none for this law".into()
        }
    );
    if setup.sampled.zeta_source == "estimate" {
        println!(
            "zeta          [{}]: an estimate (sampled at design time, x {}), not a proof; this run's \
             worst ratio to (R8) is in `estimated controller.zeta` below",
            setup
                .sampled
                .zeta
                .iter()
                .map(|&z| crate::run::num(z))
                .collect::<Vec<_>>()
                .join(", "),
            setup.sampled.zeta_safety.unwrap_or(f64::NAN)
        );
    }
    crate::run::print_guarantee(s.guarantee, s.vouched, &[]);
    println!(
        "wrote         {}/{{trajectory.csv, summary.json, plot.png, plot.svg}}",
        target.display()
    );
}

fn series(label: &str, t: &[f64], y: Vec<f64>, style: LineStyle, color: usize) -> Series {
    Series {
        label: label.to_string(),
        t: t.to_vec(),
        y,
        style,
        color,
    }
}

/// Most estimates drawn (those that moved most, relative to their box).
const MAX_ESTIMATES: usize = 10;

/// The figure of a manipulator run: per joint a panel of `q_i` and `q_d,i`,
/// one of the errors `|e_i|` (log, with the predicted final bound on ‖e‖),
/// the Lyapunov function against its envelope (laws with a theorem), per
/// joint a panel of `τ_i` and its terms, and the estimates that moved most,
/// normalised to their box. Where the run is not covered, the panels that
/// draw a theorem's bound say so.
pub fn figure(setup: &ArmSetup, r: &ArmRecording, g: &Guarantee) -> Figure {
    let plan = &setup.plan;
    let sampled = match &plan.timing {
        ArmTiming::Sampled(s) => Some(s.ts),
        _ => None,
    };
    let not_covered = if g.theorem.is_some() && !g.covered {
        " (not covered: no verdict)"
    } else {
        ""
    };
    let mut panels = position_panels(setup, r);
    panels.push(error_panel(setup, r, not_covered));
    panels.extend(lyapunov_panel(setup, r, not_covered));
    panels.extend(torque_panels(setup, r, sampled.is_some()));
    panels.extend(estimate_panel(setup, r));
    Figure {
        title: format!(
            "{} — {}, {}",
            plan.name,
            plan.controller.law.name().to_uppercase(),
            match sampled {
                Some(ts) => format!("sampled at T_s = {ts} s"),
                None => "continuous time".into(),
            }
        ),
        x_label: "time t [s]".into(),
        panels,
    }
}

/// Per joint, the position `q_i` against its reference `q_d,i`.
fn position_panels(setup: &ArmSetup, r: &ArmRecording) -> Vec<Panel> {
    let pl = &setup.plan.plant;
    let t = r.t();
    let col = |q: ArmQuantity| r.column(q).to_vec();
    let unit = |i: usize| match pl.joint_types[i] {
        dcarc_sim::arm::model::JointType::Prismatic => "m",
        _ => "rad",
    };
    (0..setup.plan.joints())
        .map(|i| Panel {
            title: format!(
                "Joint {} ({}): position and reference",
                i + 1,
                pl.joint_names[i]
            ),
            y_label: format!("q{} [{}]", i + 1, unit(i)),
            series: vec![
                series(
                    &format!("q{}", i + 1),
                    t,
                    col(ArmQuantity::Q(i)),
                    LineStyle::Solid,
                    0,
                ),
                series(
                    &format!("q_d{}", i + 1),
                    t,
                    col(ArmQuantity::QD(i)),
                    LineStyle::Dashed,
                    1,
                ),
            ],
            log_y: false,
        })
        .collect()
}

/// The joints' errors `|e_i|` (log), with the theorem's predicted final bound on ‖e‖.
fn error_panel(setup: &ArmSetup, r: &ArmRecording, not_covered: &str) -> Panel {
    let t = r.t();
    let mut err: Vec<Series> = (0..setup.plan.joints())
        .map(|i| {
            series(
                &format!("|e{}|", i + 1),
                t,
                r.column(ArmQuantity::E(i))
                    .iter()
                    .map(|v| v.abs())
                    .collect(),
                LineStyle::Solid,
                i,
            )
        })
        .collect();
    if let Some(th) = setup.theorem() {
        let b = setup.predicted_final_e();
        err.push(series(
            &format!("{th} final bound on ‖e‖: {b:.3e}"),
            t,
            vec![b; t.len()],
            LineStyle::Dotted,
            7,
        ));
    }
    Panel {
        title: format!("Tracking errors{not_covered}"),
        y_label: "|e_i| (log)".into(),
        series: err,
        log_y: true,
    }
}

/// The Lyapunov function (log) against its envelope at the running `k̄_M(t)`, for a law
/// with a theorem.
fn lyapunov_panel(setup: &ArmSetup, r: &ArmRecording, not_covered: &str) -> Option<Panel> {
    let th = setup.theorem()?;
    let t = r.t();
    let col = |q: ArmQuantity| r.column(q).to_vec();
    let name = th.quantity();
    Some(Panel {
        title: format!("{name} and its {th} envelope at the running k̄_M(t){not_covered}"),
        y_label: format!("{name} (log)"),
        series: vec![
            series(name, t, col(ArmQuantity::V), LineStyle::Solid, 0),
            series(
                "envelope",
                t,
                col(ArmQuantity::VEnvelope),
                LineStyle::Dashed,
                1,
            ),
        ],
        log_y: true,
    })
}

/// Per joint, the torque `τ_i` (a staircase when `sampled`) and the law's terms that are
/// not zero throughout.
fn torque_panels(setup: &ArmSetup, r: &ArmRecording, sampled: bool) -> Vec<Panel> {
    let pl = &setup.plan.plant;
    let t = r.t();
    let col = |q: ArmQuantity| r.column(q).to_vec();
    let style = if sampled {
        LineStyle::Steps
    } else {
        LineStyle::Solid
    };
    let mut panels = Vec::new();
    for i in 0..setup.plan.joints() {
        let mut s = vec![series(
            &format!("τ{}", i + 1),
            t,
            col(ArmQuantity::Tau(i)),
            style,
            0,
        )];
        let terms = [
            ("model", ArmQuantity::TauModel(i), 1),
            ("−K_s s", ArmQuantity::TauKs(i), 2),
            ("−k_n s", ArmQuantity::TauKn(i), 3),
            ("τ_s2", ArmQuantity::TauS2(i), 4),
            ("PD", ArmQuantity::TauPd(i), 5),
            ("−k_a‖e‖²s", ArmQuantity::TauDcal(i), 6),
        ];
        for (label, q, color) in terms {
            let y = col(q);
            if y.iter().any(|v| *v != 0.0) {
                s.push(series(label, t, y, LineStyle::Dotted, color));
            }
        }
        panels.push(Panel {
            title: format!(
                "Joint {} ({}): torque and its terms",
                i + 1,
                pl.joint_names[i]
            ),
            // A revolute joint's torque is in N·m (SI URDF); a prismatic joint's input is a
            // force in the plant's own unit (N from a URDF, volts for the linear-motor example).
            y_label: match pl.joint_types[i] {
                dcarc_sim::arm::model::JointType::Prismatic => format!("τ{} [force]", i + 1),
                _ => format!("τ{} [N·m]", i + 1),
            },
            series: s,
            log_y: false,
        });
    }
    panels
}

/// The estimates that moved most (at most [`MAX_ESTIMATES`]), normalised to their box; none
/// when no free parameter moved.
fn estimate_panel(setup: &ArmSetup, r: &ArmRecording) -> Option<Panel> {
    let plan = &setup.plan;
    let pl = &plan.plant;
    let t = r.t();
    let col = |q: ArmQuantity| r.column(q).to_vec();
    // The estimates that moved most, normalised to their box.
    let mut moved: Vec<(f64, usize)> = (0..plan.num_params())
        .filter(|&j| !pl.is_known(j))
        .map(|j| {
            let c = col(ArmQuantity::ThetaHat(j));
            let w = pl.theta_max[j] - pl.theta_min[j];
            let (lo, hi) = c
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                    (a.min(v), b.max(v))
                });
            ((hi - lo) / w, j)
        })
        .filter(|(m, _)| *m > 0.0)
        .collect();
    moved.sort_by(|a, b| b.0.total_cmp(&a.0));
    let shown = moved.len().min(MAX_ESTIMATES);
    if shown == 0 {
        return None;
    }
    let mut est = Vec::new();
    for (k, &(_, j)) in moved.iter().take(shown).enumerate() {
        let (lo, hi) = (pl.theta_min[j], pl.theta_max[j]);
        let norm = |v: f64| (v - lo) / (hi - lo);
        est.push(series(
            &pl.param_names[j],
            t,
            col(ArmQuantity::ThetaHat(j))
                .iter()
                .map(|&v| norm(v))
                .collect(),
            LineStyle::Solid,
            k,
        ));
    }
    Some(Panel {
        title: format!(
            "Estimates normalised to the box ({} of {} free parameters, those that moved most)",
            shown,
            moved.len()
        ),
        y_label: "position in box".into(),
        series: est,
        log_y: false,
    })
}
