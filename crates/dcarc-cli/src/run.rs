//! `dcarc run`: simulate one scenario and write the trajectory, the summary
//! and the plots.

use crate::output::{write_atomic, OutputDir};
use crate::plot::{render_png, render_svg, Figure, LineStyle, Panel, Series};
use anyhow::{Context, Result};
use dcarc_sim::scenario::Mode;
use dcarc_sim::sim::{simulate, Observer, Recording, Row, RunSummary, Setup, SimError};
use dcarc_sim::Scenario;
use serde::Serialize;
use std::io::Write;
use std::path::Path;

/// Streams every logged row to a CSV file.
pub struct CsvObserver<W: Write> {
    w: csv::Writer<W>,
    header_done: bool,
    buf: Vec<String>,
}

impl<W: Write> CsvObserver<W> {
    /// Wraps a writer.
    pub fn new(w: W) -> Self {
        Self {
            w: csv::Writer::from_writer(w),
            header_done: false,
            buf: Vec::new(),
        }
    }

    /// Flushes the writer.
    pub fn flush(&mut self) -> std::io::Result<()> {
        self.w.flush()
    }
}

fn status_name(s: dcarc::Status) -> &'static str {
    match s {
        dcarc::Status::Ok => "ok",
        dcarc::Status::Saturated => "saturated",
        dcarc::Status::Fault(_) => "fault",
    }
}

impl<W: Write> Observer for CsvObserver<W> {
    fn record(&mut self, r: &Row<'_>) -> Result<(), String> {
        let p = r.theta_hat.len();
        if !self.header_done {
            let mut h: Vec<String> = [
                "t",
                "y_d",
                "y",
                "e",
                "u",
                "u_f",
                "u_s1",
                "u_s2",
                "xi",
                "h",
                "k_s1",
                "delta_phi",
            ]
            .iter()
            .map(|s| s.to_string())
            .collect();
            h.extend((1..=r.x.len()).map(|i| format!("x{i}")));
            h.extend((1..=r.y_meas.len()).map(|i| format!("x{i}_meas")));
            h.extend((1..=p).map(|i| format!("theta_hat{i}")));
            h.extend((1..=p).map(|i| format!("tau{i}")));
            h.extend(["v", "v_envelope", "status"].iter().map(|s| s.to_string()));
            self.w.write_record(&h).map_err(|e| e.to_string())?;
            self.header_done = true;
        }
        self.buf.clear();
        let o = r.out;
        for v in [
            r.t,
            r.y_d[0],
            r.x[0],
            r.x[0] - r.y_d[0],
            o.u,
            o.alpha_f,
            o.alpha_s1,
            o.alpha_s2,
            o.xi,
            o.h,
            o.k_s1,
            o.delta_phi,
        ] {
            self.buf.push(format!("{v:e}"));
        }
        self.buf.extend(r.x.iter().map(|v| format!("{v:e}")));
        self.buf.extend(r.y_meas.iter().map(|v| format!("{v:e}")));
        self.buf
            .extend(r.theta_hat.iter().map(|v| format!("{v:e}")));
        self.buf.extend(o.tau.iter().map(|v| format!("{v:e}")));
        self.buf.push(format!("{:e}", r.v));
        self.buf.push(format!("{:e}", r.v_envelope));
        self.buf.push(status_name(o.status).to_string());
        self.w.write_record(&self.buf).map_err(|e| e.to_string())
    }
}

/// Keeps every `stride`-th row in memory for the plots.
struct Decimated {
    rec: Recording,
    stride: u64,
    seen: u64,
}

impl Observer for Decimated {
    fn record(&mut self, r: &Row<'_>) -> Result<(), String> {
        let keep = self.seen.is_multiple_of(self.stride);
        self.seen += 1;
        if keep {
            self.rec.record(r)?;
        }
        Ok(())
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
    /// `"completed"` or `"diverged"`.
    pub status: &'a str,
    /// Error message when the run stopped early.
    pub error: Option<String>,
    /// Predicted final bound on |e_1|: √(ε/k) for the first-order laws (Theorems 1/2).
    pub predicted_final_bound: f64,
    /// Whether the final-window max |e_1| is within the predicted bound.
    pub final_error_within_bound: Option<bool>,
    /// Whether the Theorem 1/2 part A envelope held along the run (max excess ≤ tolerance).
    pub envelope_held: Option<bool>,
    /// Tolerance used for `envelope_held` (integration error allowance).
    pub envelope_tolerance: f64,
    /// The design report (gains, λ_V, conditions).
    pub design: DesignJson,
    /// Metrics and run statistics.
    pub run: Option<RunSummary>,
}

/// The design report as JSON.
#[derive(Debug, Serialize)]
pub struct DesignJson {
    /// k_s1 used.
    pub k_s1: f64,
    /// Smallest k_s1 allowed.
    pub k_s1_required: f64,
    /// λ_V.
    pub lambda_v: f64,
    /// ε.
    pub epsilon: f64,
    /// V_s(∞) bound.
    pub predicted_final_vs: f64,
    /// |e_1(∞)| bound.
    pub predicted_final_e1: f64,
    /// Every condition checked.
    pub conditions: Vec<ConditionJson>,
}

/// One design condition.
#[derive(Debug, Serialize)]
pub struct ConditionJson {
    /// Name with equation number.
    pub name: String,
    /// Left-hand side.
    pub lhs: f64,
    /// Right-hand side.
    pub rhs: f64,
    /// Whether it holds.
    pub holds: bool,
}

/// Converts a design report.
pub fn design_json(r: &dcarc::DesignReport) -> DesignJson {
    DesignJson {
        k_s1: r.k_s1,
        k_s1_required: r.k_s1_required,
        lambda_v: r.lambda_v,
        epsilon: r.epsilon,
        predicted_final_vs: r.predicted_final_vs,
        predicted_final_e1: r.predicted_final_e1,
        conditions: r
            .conditions
            .as_slice()
            .iter()
            .map(|c| ConditionJson {
                name: c.name.to_string(),
                lhs: c.lhs,
                rhs: c.rhs,
                holds: c.holds,
            })
            .collect(),
    }
}

/// The tolerance on the envelope check: the bound is exact in continuous
/// time; an integrator adds an error of the order of its tolerance.
fn envelope_tolerance(setup: &Setup) -> f64 {
    let v0 = setup.report.predicted_final_vs.max(1e-12);
    1e-6 * (1.0 + v0)
}

/// Runs `scenario_path` and writes `out/{trajectory.csv, summary.json, plot.png, plot.svg}`.
pub fn run(scenario_path: &Path, out: &Path, force: bool, quiet: bool) -> Result<bool> {
    let scenario = Scenario::from_file(scenario_path)?;
    let setup = Setup::new(&scenario)?;
    let dir = OutputDir::create(out, force)?;
    let file = std::fs::File::create(dir.file("trajectory.csv"))
        .context("cannot create trajectory.csv")?;
    let mut csv_obs = CsvObserver::new(std::io::BufWriter::new(file));
    let sm = &scenario.simulation;
    let rows_expected = (sm.t_end / sm.output_interval.unwrap_or(1e-3)).max(1.0) as u64;
    let mut dec = Decimated {
        rec: Recording::default(),
        stride: (rows_expected / 20_000).max(1),
        seen: 0,
    };
    let result = simulate(&setup, &mut Tee(&mut csv_obs, &mut dec));
    csv_obs.flush().context("cannot write trajectory.csv")?;
    drop(csv_obs);

    let tol = envelope_tolerance(&setup);
    let bound = setup.report.predicted_final_e1;
    let (status, error, run) = match result {
        Ok(s) => ("completed", None, Some(s)),
        Err(e @ SimError::Diverged { .. }) => ("diverged", Some(e.to_string()), None),
        Err(e) => return Err(e.into()),
    };
    let summary = Summary {
        scenario: &scenario.name,
        controller: scenario.controller.law,
        mode: sm.mode,
        status,
        error: error.clone(),
        predicted_final_bound: bound,
        final_error_within_bound: run.as_ref().map(|r| r.metrics.max_e_final <= bound),
        envelope_held: run.as_ref().map(|r| r.metrics.envelope_max_excess <= tol),
        envelope_tolerance: tol,
        design: design_json(&setup.report),
        run,
    };
    write_atomic(
        &dir.file("summary.json"),
        serde_json::to_string_pretty(&summary)?.as_bytes(),
    )?;
    let fig = figure(&scenario, &setup, &dec.rec);
    render_png(&fig, &dir.file("plot.png"), 1200, 1400)?;
    render_svg(&fig, &dir.file("plot.svg"), 1200, 1400)?;
    let target = dir.commit()?;
    if !quiet {
        print_summary(&summary, &target);
    }
    if let Some(e) = error {
        anyhow::bail!("{e} (data up to that time is in {})", target.display());
    }
    Ok(summary.envelope_held.unwrap_or(false))
}

fn print_summary(s: &Summary<'_>, target: &Path) {
    println!("scenario      {}", s.scenario);
    println!("controller    {:?} ({:?} mode)", s.controller, s.mode);
    if let Some(r) = &s.run {
        let m = &r.metrics;
        println!(
            "tracking      rms |e| = {:.4e}, max |e| = {:.4e}",
            m.rms_e, m.max_e
        );
        println!(
            "final window  rms |e| = {:.4e}, max |e| = {:.4e}   (predicted bound sqrt(eps/k) = {:.4e}: {})",
            m.rms_e_final,
            m.max_e_final,
            s.predicted_final_bound,
            if s.final_error_within_bound == Some(true) { "within" } else { "EXCEEDED" }
        );
        println!(
            "Theorem A     max[z^2 - envelope] = {:.3e} at t = {:.3} ({})",
            m.envelope_max_excess,
            m.envelope_max_excess_t,
            if s.envelope_held == Some(true) {
                "bound held"
            } else {
                "bound VIOLATED"
            }
        );
        println!(
            "input         max |u| = {:.4e}, rms u = {:.4e}, chattering = {:.3e}",
            m.max_u, m.rms_u, m.chattering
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
    }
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

/// The standard figure of a run.
pub fn figure(scn: &Scenario, setup: &Setup, r: &Recording) -> Figure {
    let t = &r.t;
    let bound = setup.report.predicted_final_e1;
    // Theorem 1/2 envelope on |z|: sqrt(2 V_env).
    let env: Vec<f64> = r.v_envelope.iter().map(|v| (2.0 * v).sqrt()).collect();
    let mut panels = vec![
        Panel {
            title: "Output and reference".into(),
            y_label: "y".into(),
            series: vec![
                series("y_d", t, r.y_d.clone(), LineStyle::Dashed, 1),
                series("y = x1", t, r.y.clone(), LineStyle::Solid, 0),
            ],
            log_y: false,
        },
        Panel {
            title: "Tracking error |e| against the Theorem 1/2 envelope and final bound".into(),
            y_label: "|e| (log)".into(),
            series: vec![
                series(
                    "|e|",
                    t,
                    r.e.iter().map(|v| v.abs()).collect(),
                    LineStyle::Solid,
                    0,
                ),
                series(
                    "envelope sqrt(e^-2kt z0^2 + eps/k (1-e^-2kt))",
                    t,
                    env.clone(),
                    LineStyle::Dashed,
                    1,
                ),
                series("sqrt(eps/k)", t, vec![bound; t.len()], LineStyle::Dotted, 2),
            ],
            log_y: true,
        },
        Panel {
            title: "Control input and its terms".into(),
            y_label: "u".into(),
            series: vec![
                series("u", t, r.u.clone(), LineStyle::Solid, 0),
                series("u_f", t, r.alpha_f.clone(), LineStyle::Dashed, 1),
                series("u_s1", t, r.alpha_s1.clone(), LineStyle::Dotted, 2),
                series("u_s2", t, r.alpha_s2.clone(), LineStyle::Dotted, 4),
            ],
            log_y: false,
        },
    ];
    // Estimates normalised to their box, (θ̂_i − θ_min,i)/(θ_max,i − θ_min,i) ∈ [0, 1],
    // so that parameters of different scales share one readable panel.
    let mut est = Vec::new();
    for (i, col) in r.theta_hat.iter().enumerate() {
        let (lo, hi) = (scn.plant.theta_min[i], scn.plant.theta_max[i]);
        let norm = |v: f64| (v - lo) / (hi - lo);
        let color = i % 8;
        est.push(series(
            &format!("theta_hat{}", i + 1),
            t,
            col.iter().map(|&v| norm(v)).collect(),
            LineStyle::Solid,
            color,
        ));
        est.push(series(
            &format!("theta{} true", i + 1),
            t,
            vec![norm(scn.plant.theta[i]); t.len()],
            LineStyle::Dashed,
            color,
        ));
    }
    est.push(series("box", t, vec![0.0; t.len()], LineStyle::Dotted, 6));
    est.push(series("", t, vec![1.0; t.len()], LineStyle::Dotted, 6));
    panels.push(Panel {
        title: "Parameter estimates and true values, normalised to the box [theta_min, theta_max]"
            .into(),
        y_label: "(theta - theta_min)/theta_M".into(),
        series: est,
        log_y: false,
    });
    Figure {
        title: format!(
            "{} — {:?}, {:?} mode",
            scn.name, scn.controller.law, scn.simulation.mode
        ),
        x_label: "t [s]".into(),
        panels,
    }
}
