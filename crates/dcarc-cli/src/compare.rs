//! `dcarc compare`, `dcarc sweep` and `dcarc merge`: comparative studies
//! (docs/theory.md §7) with tables, plots, a Markdown and a self-contained HTML report,
//! and parameter sweeps that can be sharded over a batch scheduler.

use crate::figure::with_unit;
use crate::output::{write_atomic, OutputDir};
use crate::plot::{render, BarChart, Figure, HeatMap, LineStyle, Panel, Series};
use anyhow::{Context, Result};
use base64::Engine;
use dcarc_sim::arm::ArmQuantity;
use dcarc_sim::sim::Recording;
use dcarc_sim::siso::Quantity;

/// A manipulator run's recording.
type ArmRecording = Recording<ArmQuantity>;
use dcarc_sim::study::{
    broken_rule, evaluate_claim, mean_std, run_jobs, summarize, time_interleaved, tolerated,
    zoom_window, Axis, JobResult, Metric, StepTiming, Study, StudyRecording, SummaryRow, Timings,
    Verdict,
};
use serde::{Deserialize, Serialize};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

/// Progress reporting: a bar on a terminal, a few plain lines otherwise.
struct Progress {
    bar: Option<indicatif::ProgressBar>,
    done: AtomicUsize,
    total: usize,
    quiet: bool,
}

impl Progress {
    fn new(total: usize, quiet: bool) -> Self {
        let bar = (!quiet && std::io::stderr().is_terminal()).then(|| {
            let b = indicatif::ProgressBar::new(total as u64);
            if let Ok(style) = indicatif::ProgressStyle::with_template(
                "{bar:40} {pos}/{len} runs  {elapsed} (eta {eta})",
            ) {
                b.set_style(style);
            }
            b
        });
        Self {
            bar,
            done: AtomicUsize::new(0),
            total,
            quiet,
        }
    }

    fn tick(&self) {
        let k = self.done.fetch_add(1, Ordering::Relaxed) + 1;
        match &self.bar {
            Some(b) => b.inc(1),
            None if !self.quiet => {
                let step = (self.total / 10).max(1);
                if k.is_multiple_of(step) || k == self.total {
                    eprintln!("progress: {k}/{} runs", self.total);
                }
            }
            None => {}
        }
    }

    fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}

fn pool(threads: Option<usize>) -> Result<rayon::ThreadPool> {
    let mut b = rayon::ThreadPoolBuilder::new();
    if let Some(t) = threads {
        if t == 0 {
            crate::usage!("--threads 0: must be at least 1");
        }
        b = b.num_threads(t);
    }
    b.build().context("cannot start the worker threads")
}

fn write_csv<T: Serialize>(path: &Path, rows: &[T]) -> Result<()> {
    let mut w =
        csv::Writer::from_path(path).with_context(|| format!("cannot write {}", path.display()))?;
    for r in rows {
        w.serialize(r)?;
    }
    w.flush()?;
    Ok(())
}

fn read_results(path: &Path) -> Result<Vec<JobResult>> {
    let mut r =
        csv::Reader::from_path(path).with_context(|| format!("cannot read {}", path.display()))?;
    let mut out = Vec::new();
    for row in r.deserialize() {
        out.push(row.with_context(|| format!("malformed row in {}", path.display()))?);
    }
    Ok(out)
}

/// The on-line time per call of every controller of the study (first condition, repetition 0),
/// 9 batches of 20 000 calls each, interleaved across the controllers.
fn measure_timing(study: &Study) -> Result<Timings> {
    let setups = (0..study.spec.controllers.len())
        .map(|ci| {
            study
                .plan(ci, &study.spec.conditions[0].set, 0)
                .and_then(dcarc_sim::Setup::from_plan)
        })
        .collect::<Result<Vec<_>, _>>()?;
    let times = time_interleaved(&setups, 20_000, 9).map_err(anyhow::Error::msg)?;
    Ok(study
        .spec
        .controllers
        .iter()
        .zip(times)
        .map(|(c, time)| StepTiming {
            controller: c.name.clone(),
            ns_per_step_median: time.median_ns,
            ns_per_step_q1: time.q1_ns,
            ns_per_step_q3: time.q3_ns,
        })
        .collect())
}

fn fmt(v: f64) -> String {
    if v.is_nan() {
        "–".into()
    } else {
        format!("{v:.3e}")
    }
}

/// Image size of an overlay figure (one per condition).
pub const OVERLAY_SIZE: (u32, u32) = (1200, 1000);
/// Image size of a bar chart.
pub const BAR_SIZE: (u32, u32) = (1000, 600);
/// Image size of a sweep heat map.
pub const HEATMAP_SIZE: (u32, u32) = (900, 700);

/// The overlay figures of condition `cond` from the recordings `recs` (controller name,
/// recording) of repetition 0: for a single-input study one, every controller's `|e_1|`, input
/// and estimation error; for a manipulator study two, see [`arm_overlay_figures`].
pub fn overlay_figure(
    study: &Study,
    cond: usize,
    recs: &[(String, &StudyRecording)],
) -> Result<Vec<Figure>> {
    let plan = study.plan(0, &study.spec.conditions[cond].set, 0)?;
    match plan {
        dcarc_sim::Plan::Siso(scn) => {
            let list: Vec<(String, &Recording<Quantity>)> = recs
                .iter()
                .filter_map(|(n, r)| match r {
                    StudyRecording::Siso(r) => Some((n.clone(), r)),
                    StudyRecording::Arm(_) => None,
                })
                .collect();
            Ok(vec![siso_overlay_figure(study, cond, &scn, &list)?])
        }
        dcarc_sim::Plan::Arm(plan) => {
            let list: Vec<(String, &ArmRecording)> = recs
                .iter()
                .filter_map(|(n, r)| match r {
                    StudyRecording::Arm(r) => Some((n.clone(), r)),
                    StudyRecording::Siso(_) => None,
                })
                .collect();
            let (full, zoom) = arm_overlay_figures(study, cond, &plan, &list);
            Ok(vec![full, zoom])
        }
    }
}

fn siso_overlay_figure(
    study: &Study,
    cond: usize,
    scn: &dcarc_sim::siso::Plan,
    recs: &[(String, &Recording<Quantity>)],
) -> Result<Figure> {
    let mut err = Vec::new();
    let mut inp = Vec::new();
    let mut est = Vec::new();
    let pl = &scn.plant;
    let sampled = matches!(scn.timing, dcarc_sim::plan::Timing::Sampled(_));
    for (i, (name, r)) in recs.iter().enumerate() {
        err.push(Series {
            label: name.clone(),
            t: r.t().to_vec(),
            y: r.e().iter().map(|v| v.abs()).collect(),
            style: LineStyle::Solid,
            color: i,
        });
        inp.push(Series {
            label: name.clone(),
            t: r.t().to_vec(),
            y: r.u().to_vec(),
            style: if sampled {
                LineStyle::Steps
            } else {
                LineStyle::Solid
            },
            color: i,
        });
        if r.num_params() > 0 {
            let y: Vec<f64> = (0..r.t().len())
                .map(|k| {
                    (0..r.num_params())
                        .map(|j| {
                            ((r.theta_hat(j)[k] - pl.theta[j])
                                / (pl.theta_max[j] - pl.theta_min[j]))
                                .abs()
                        })
                        .fold(0.0, f64::max)
                })
                .collect();
            est.push(Series {
                label: name.clone(),
                t: r.t().to_vec(),
                y,
                style: LineStyle::Solid,
                color: i,
            });
        }
    }
    let units = &pl.units;
    let mut panels = vec![
        Panel {
            title: "Tracking error |e₁|".into(),
            y_label: format!("{} (log)", with_unit("|e₁|", units.y.as_deref())),
            series: err,
            log_y: true,
        },
        Panel {
            title: "Control input u".into(),
            y_label: with_unit("input u", units.u.as_deref()),
            series: inp,
            log_y: false,
        },
    ];
    if !est.is_empty() {
        panels.push(Panel {
            title: "Estimation error: largest |θ estimate − θ| as a fraction of the box width"
                .into(),
            y_label: "relative error".into(),
            series: est,
            log_y: false,
        });
    }
    Ok(Figure {
        title: format!(
            "{} — {} (repetition 0)",
            study.spec.name, study.spec.conditions[cond].name
        ),
        x_label: with_unit("time t", Some(units.time.as_deref().unwrap_or("s"))),
        panels,
    })
}

/// The rows of `r` with `t` in `[a, b]`: `(t, column)`.
fn window_of(r: &ArmRecording, q: ArmQuantity, (a, b): (f64, f64)) -> (Vec<f64>, Vec<f64>) {
    let t = r.t();
    let y = r.column(q);
    t.iter()
        .zip(y)
        .filter(|(t, _)| **t >= a && **t <= b)
        .map(|(t, y)| (*t, *y))
        .unzip()
}

/// The joints a manipulator overlay zooms on: the (at most) two with the largest torque
/// noise over the zoom window, summed over the controllers (the second differences of τ_i).
fn noisiest_joints(recs: &[(String, &ArmRecording)], n: usize, w: (f64, f64)) -> Vec<usize> {
    let mut score: Vec<(f64, usize)> = (0..n)
        .map(|i| {
            let s: f64 = recs
                .iter()
                .map(|(_, r)| {
                    let (_, y) = window_of(r, ArmQuantity::Tau(i), w);
                    y.windows(3)
                        .map(|v| (v[2] - 2.0 * v[1] + v[0]).powi(2))
                        .sum::<f64>()
                })
                .sum();
            (s, i)
        })
        .collect();
    score.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    let mut j: Vec<usize> = score.iter().take(2).map(|x| x.1).collect();
    j.sort_unstable();
    j
}

/// The overlay figures of a manipulator study's condition: (1) over the run, `‖e‖` (log) and
/// the largest relative estimation error of the adaptive laws; (2) the steady-state zoom
/// ([`zoom_window`], every logged sample, its own time axis) of `‖e‖` and of the torque of the
/// two joints with the most torque noise.
pub fn arm_overlay_figures(
    study: &Study,
    cond: usize,
    plan: &dcarc_sim::arm::plan::ArmPlan,
    recs: &[(String, &ArmRecording)],
) -> (Figure, Figure) {
    let n = plan.joints();
    let w = zoom_window(&plan.horizon);
    let sampled = matches!(plan.timing, dcarc_sim::plan::Timing::Sampled(_));
    let e_norm = |r: &ArmRecording, k: usize| -> f64 {
        (0..n)
            .map(|i| r.column(ArmQuantity::E(i))[k].powi(2))
            .sum::<f64>()
            .sqrt()
    };
    let series = |i: usize, name: &str, t: Vec<f64>, y: Vec<f64>, steps: bool| Series {
        label: name.to_string(),
        t,
        y,
        style: if steps {
            LineStyle::Steps
        } else {
            LineStyle::Solid
        },
        color: i,
    };
    let mut full = Vec::new();
    let mut zoom = Vec::new();
    for (i, (name, r)) in recs.iter().enumerate() {
        let t = r.t().to_vec();
        let y: Vec<f64> = (0..t.len()).map(|k| e_norm(r, k)).collect();
        full.push(series(i, name, t.clone(), y.clone(), false));
        let (tz, yz): (Vec<f64>, Vec<f64>) = t
            .iter()
            .zip(&y)
            .filter(|(t, _)| **t >= w.0 && **t <= w.1)
            .map(|(t, y)| (*t, *y))
            .unzip();
        zoom.push(series(i, name, tz, yz, sampled));
    }
    let prismatic =
        |i: usize| plan.plant.joint_types[i] == dcarc_sim::arm::model::JointType::Prismatic;
    let mut panels = vec![Panel {
        title: "Tracking error ‖e‖ over the run".into(),
        y_label: "‖e‖ (log)".into(),
        series: full,
        log_y: true,
    }];
    let mut zoom_panels = vec![Panel {
        title: format!(
            "Tracking error ‖e‖, steady state {:.3}–{:.3} s (every sample)",
            w.0, w.1
        ),
        // Log: the laws' errors differ by orders of magnitude (PD, CT against the
        // adaptive ones), and a linear axis would flatten all but the largest.
        y_label: "‖e‖ (log)".into(),
        series: zoom,
        log_y: true,
    }];
    for j in noisiest_joints(recs, n, w) {
        let s = recs
            .iter()
            .enumerate()
            .map(|(i, (name, r))| {
                let (t, y) = window_of(r, ArmQuantity::Tau(j), w);
                series(i, name, t, y, sampled)
            })
            .collect();
        zoom_panels.push(Panel {
            title: format!(
                "Torque τ{} ({}), steady state {:.3}–{:.3} s: the torque noise",
                j + 1,
                plan.plant.joint_names[j],
                w.0,
                w.1
            ),
            // N·m for a revolute joint of an SI URDF; a prismatic joint's input is a force.
            y_label: if prismatic(j) {
                format!("τ{} [force]", j + 1)
            } else {
                format!("τ{} [N·m]", j + 1)
            },
            series: s,
            log_y: false,
        });
    }
    let pl = &plan.plant;
    let free = pl.measurable();
    // Only the adaptive laws: a fixed θ̂ = θ_0 says nothing about estimation.
    let adaptive = |name: &str| {
        study
            .spec
            .controllers
            .iter()
            .position(|c| c.name == name)
            .and_then(|ci| study.plan(ci, &study.spec.conditions[cond].set, 0).ok())
            .and_then(|p| p.arm().map(|a| a.controller.law.adapts()))
            .unwrap_or(false)
    };
    let est: Vec<Series> = recs
        .iter()
        .enumerate()
        .filter(|(_, (name, _))| !free.is_empty() && adaptive(name))
        .map(|(i, (name, r))| {
            let t = r.t().to_vec();
            let y = t
                .iter()
                .enumerate()
                .map(|(k, &tk)| {
                    let th = pl.theta_at(tk);
                    free.iter()
                        .map(|&j| {
                            ((r.column(ArmQuantity::ThetaHat(j))[k] - th[j])
                                / (pl.theta_max[j] - pl.theta_min[j]))
                                .abs()
                        })
                        .fold(0.0, f64::max)
                })
                .collect();
            series(i, name, t, y, false)
        })
        .collect();
    if !est.is_empty() {
        panels.push(Panel {
            title: "Estimation error: largest |θ estimate − θ| / box width (θ changes at the payload pick-up; boxes narrower than 1e-9 of the widest skipped)".into(),
            // Log: laws without projection wander thousands of box widths, the projected
            // ones stay below 1.
            y_label: "relative error (log)".into(),
            series: est,
            log_y: true,
        });
    }
    let title = format!(
        "{} — {} (repetition 0)",
        study.spec.name, study.spec.conditions[cond].name
    );
    (
        Figure {
            title: title.clone(),
            x_label: "time t (s)".into(),
            panels,
        },
        Figure {
            title: format!("{title}: steady-state zoom"),
            x_label: "time t (s)".into(),
            panels: zoom_panels,
        },
    )
}

/// The metrics of the bar charts, and whether each is drawn on a log axis (as dots with error
/// bars: the controllers differ by orders of magnitude).
const BAR_METRICS: [(Metric, bool); 4] = [
    (Metric::RmsEFinal, true),
    (Metric::MaxEFinal, true),
    (Metric::MaxU, false),
    (Metric::Chattering, true),
];

/// The bar-chart metrics of a manipulator study: the same, and the steady-state torque noise.
const ARM_BAR_METRICS: [(Metric, bool); 5] = [
    (Metric::RmsEFinal, true),
    (Metric::MaxEFinal, true),
    (Metric::TorqueNoiseFinal, true),
    (Metric::MaxU, false),
    (Metric::Chattering, true),
];

/// One chart per metric of [`BAR_METRICS`]: the mean over repetitions of every controller
/// (bars) under every condition (groups), with the standard deviation as error bars when there
/// is more than one repetition.
pub fn bar_charts(study: &Study, summary: &[SummaryRow]) -> Vec<(Metric, BarChart)> {
    let groups: Vec<String> = study
        .spec
        .conditions
        .iter()
        .map(|c| c.name.clone())
        .collect();
    let bars: Vec<String> = study
        .spec
        .controllers
        .iter()
        .map(|c| c.name.clone())
        .collect();
    let units = study
        .spec
        .conditions
        .first()
        .and_then(|c| study.plan(0, &c.set, 0).ok())
        .and_then(|p| p.siso().map(|p| p.plant.units.clone()))
        .unwrap_or_default();
    let (uy, uu) = (units.y.as_deref(), units.u.as_deref());
    let metrics: &[(Metric, bool)] = if study.manipulator() {
        &ARM_BAR_METRICS
    } else {
        &BAR_METRICS
    };
    metrics
        .iter()
        .map(|&(metric, log)| {
            let get = |c: &str, k: &str, f: fn(&SummaryRow) -> f64| {
                summary
                    .iter()
                    .find(|r| r.controller == c && r.condition == k && r.metric == metric)
                    .map_or(f64::NAN, f)
            };
            let spread = if study.spec.seeds > 1 {
                format!(" ± std over {} repetitions", study.spec.seeds)
            } else {
                String::new()
            };
            let chart = BarChart {
                title: format!(
                    "{} — mean{spread}{}",
                    short_description(metric),
                    if log { " (log axis)" } else { "" }
                ),
                y_label: match metric {
                    _ if study.manipulator() => match metric {
                        Metric::RmsEFinal => "RMS ‖e‖, final window".into(),
                        Metric::MaxEFinal => "max ‖e‖, final window".into(),
                        Metric::TorqueNoiseFinal => "torque noise, final window".into(),
                        Metric::MaxU => "max ‖τ‖".into(),
                        Metric::Chattering => "variation of ‖τ‖ per second".into(),
                        m => m.name().into(),
                    },
                    Metric::RmsEFinal => with_unit("RMS |e₁|, final window", uy),
                    Metric::MaxEFinal => with_unit("max |e₁|, final window", uy),
                    Metric::MaxU => with_unit("max |u|", uu),
                    Metric::Chattering => with_unit(
                        "chattering: variation of u per second",
                        uu.map(|u| format!("{u}/s")).as_deref(),
                    ),
                    m => m.name().into(),
                },
                groups: groups.clone(),
                bars: bars.clone(),
                values: bars
                    .iter()
                    .map(|c| groups.iter().map(|k| get(c, k, |r| r.mean)).collect())
                    .collect(),
                errors: (study.spec.seeds > 1).then(|| {
                    bars.iter()
                        .map(|c| groups.iter().map(|k| get(c, k, |r| r.std)).collect())
                        .collect()
                }),
                log_y: log,
            };
            (metric, chart)
        })
        .collect()
}

fn embed_png(path: &Path) -> String {
    match std::fs::read(path) {
        Ok(b) => format!(
            "<img alt=\"{}\" src=\"data:image/png;base64,{}\"/>",
            path.file_name().unwrap_or_default().to_string_lossy(),
            base64::engine::general_purpose::STANDARD.encode(b)
        ),
        Err(_) => String::new(),
    }
}

fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// The metric columns of the results table.
const TABLE_METRICS: [Metric; 7] = [
    Metric::RmsEFinal,
    Metric::MaxEFinal,
    Metric::PredictedFinalE1,
    Metric::MaxU,
    Metric::Chattering,
    Metric::SettlingTime,
    Metric::ThetaErrorFinal,
];

/// The metric columns of a manipulator study's results table.
const ARM_TABLE_METRICS: [Metric; 10] = [
    Metric::RmsEFinal,
    Metric::MaxEFinal,
    Metric::PredictedFinalE1,
    Metric::TorqueNoiseFinal,
    Metric::MaxU,
    Metric::SaturatedFraction,
    Metric::SettlingAfterChange,
    Metric::EdgeRateFinal,
    Metric::ThetaErrorFinal,
    Metric::Covered,
];

fn table_metrics(manipulator: bool) -> &'static [Metric] {
    if manipulator {
        &ARM_TABLE_METRICS
    } else {
        &TABLE_METRICS
    }
}

/// The columns of the results table, `(header, what it means)`: the one list both the table
/// and its glossary are built from (a manipulator study has its own metric columns).
pub fn table_columns(manipulator: bool) -> Vec<(String, String)> {
    let mut c: Vec<(String, String)> = vec![
        (
            "controller".into(),
            "the controller's name in the study file".into(),
        ),
        (
            "condition".into(),
            "the condition's name in the study file".into(),
        ),
        (
            "completed".into(),
            "repetitions that ran to the end / all repetitions (a diverged run has no metrics)"
                .into(),
        ),
    ];
    for &m in table_metrics(manipulator) {
        c.push((
            m.name().into(),
            format!(
                "{} Mean over the completed repetitions (± sample standard deviation when there are several).",
                m.description()
            ),
        ));
    }
    c.push((
        "ns/step".into(),
        "on-line time of one controller call, median of 9 batches of 20 000 calls, interleaved across the controllers: the sampled step at T_s, \
         or one evaluation of the continuous-time law (a quick in-process timing; the rigorous \
         figures come from `cargo bench`)"
            .into(),
    ));
    c
}

/// Markdown table of the main metrics (means ± std over repetitions).
fn metric_table(study: &Study, summary: &[SummaryRow], timing: &Timings) -> Vec<Vec<String>> {
    let metrics = table_metrics(study.manipulator());
    let mut rows = vec![table_columns(study.manipulator())
        .into_iter()
        .map(|(h, _)| h)
        .collect()];
    for c in &study.spec.controllers {
        for k in &study.spec.conditions {
            let mut row = vec![c.name.clone(), k.name.clone()];
            let done = summary
                .iter()
                .find(|r| r.controller == c.name && r.condition == k.name)
                .map_or("0/0".into(), |r| r.completed.clone());
            row.push(done);
            for &m in metrics {
                let r = summary
                    .iter()
                    .find(|r| r.controller == c.name && r.condition == k.name && r.metric == m);
                row.push(match r {
                    Some(r) if study.spec.seeds > 1 && r.std.is_finite() => {
                        format!("{} ± {}", fmt(r.mean), fmt(r.std))
                    }
                    Some(r) => fmt(r.mean),
                    None => "–".into(),
                });
            }
            row.push(
                timing
                    .iter()
                    .find(|t| t.controller == c.name)
                    .map_or("–".into(), |t| format!("{:.0}", t.ns_per_step_median)),
            );
            rows.push(row);
        }
    }
    rows
}

/// Why the verdict is what it is, in one paragraph computed from the numbers: the ratio or
/// margin the claim compares, its range over the conditions, the criterion, and where it held.
pub fn verdict_reason(
    study: &Study,
    results: &[JobResult],
    summary: &[SummaryRow],
    timing: &Timings,
    v: &Verdict,
) -> String {
    let Some(claim) = &study.spec.claim else {
        return String::new();
    };
    let dc = claim.dcarc.clone().unwrap_or_else(|| "DCARC".into());
    let arc = claim.arc.clone().unwrap_or_else(|| "ARC".into());
    let conds: Vec<&str> = study
        .spec
        .conditions
        .iter()
        .map(|c| c.name.as_str())
        .collect();
    let reps = match study.spec.seeds {
        1 => "one repetition".to_string(),
        n => format!("the mean of {n} repetitions"),
    };
    let range = |xs: &[f64]| -> String {
        let f: Vec<f64> = xs.iter().copied().filter(|x| x.is_finite()).collect();
        if f.is_empty() {
            return "not measured".into();
        }
        let lo = f.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = f.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        if (hi - lo).abs() <= 1e-12 * hi.abs() {
            format!("{lo:.3}×")
        } else {
            format!("between {lo:.3}× and {hi:.3}×")
        }
    };
    let mean = |c: &str, k: &str, m: Metric| {
        summary
            .iter()
            .find(|r| r.controller == c && r.condition == k && r.metric == m)
            .map_or(f64::NAN, |r| r.mean)
    };
    use dcarc_sim::study::ClaimKind;
    let text = match claim.kind {
        ClaimKind::Noise => {
            let metrics = claim
                .metrics
                .clone()
                .unwrap_or_else(|| vec![Metric::RmsEFinal]);
            let mut parts = Vec::new();
            let mut held = 0;
            let mut each = vec![0usize; metrics.len()];
            for k in &conds {
                let mut all = true;
                for (mi, &m) in metrics.iter().enumerate() {
                    let r = mean(&dc, k, m) / mean(&arc, k, m);
                    all &= r < 1.0;
                    each[mi] += (r < 1.0) as usize;
                }
                held += all as usize;
            }
            for (mi, &m) in metrics.iter().enumerate() {
                let ratios: Vec<f64> = conds
                    .iter()
                    .map(|k| mean(&dc, k, m) / mean(&arc, k, m))
                    .collect();
                let what = match m {
                    Metric::RmsEFinal if study.manipulator() => "steady-state RMS ‖e‖".to_string(),
                    Metric::TorqueNoiseFinal => "steady-state torque noise".to_string(),
                    _ => m.description().trim_end_matches('.').to_string(),
                };
                parts.push(format!(
                    "{dc}'s {} ({what}) was {} {arc}'s across the {} conditions, below 1 at {} of them",
                    m.name(),
                    range(&ratios),
                    conds.len(),
                    each[mi]
                ));
            }
            let mut text = format!(
                "{} ({reps}). The claim needs every ratio below 1 at every condition; that held at \
                 {held} of {}.",
                parts.join("; "),
                conds.len()
            );
            if study.manipulator() {
                text += &noise_sources(&dc, &arc, &conds, &mean);
            }
            text
        }
        ClaimKind::Separation => {
            let e = if study.manipulator() {
                "‖e‖"
            } else {
                "|e₁|"
            };
            let ratios: Vec<f64> = conds
                .iter()
                .map(|k| mean(&dc, k, Metric::MaxEFinal) / mean(&dc, k, Metric::PredictedFinalE1))
                .collect();
            let held = ratios.iter().filter(|r| **r <= 1.0).count();
            format!(
                "{dc}'s final-window max {e} ({reps}) was {} its predicted bound across the {} \
                 conditions; the claim needs at most 1× in every condition; it held in {held} of {}.",
                range(&ratios),
                conds.len(),
                conds.len()
            )
        }
        ClaimKind::Computation => {
            let get = |n: &str| timing.iter().find(|t| t.controller == n);
            match (get(&dc), get(&arc)) {
                (Some(d), Some(a)) => format!(
                    "{dc}'s median step took {:.3}× {arc}'s ({:.0} vs {:.0} ns); the claim needs \
                     {dc}'s inter-quartile range [{:.0}, {:.0}] ns entirely below {arc}'s [{:.0}, \
                     {:.0}] ns.",
                    d.ns_per_step_median / a.ns_per_step_median,
                    d.ns_per_step_median,
                    a.ns_per_step_median,
                    d.ns_per_step_q1,
                    d.ns_per_step_q3,
                    a.ns_per_step_q1,
                    a.ns_per_step_q3
                ),
                _ => format!("{dc} or {arc} was not timed."),
            }
        }
        ClaimKind::FastAdaptation => {
            let tol = claim.tolerance.unwrap_or(f64::INFINITY);
            let largest = |c: &str| {
                tolerated(study, results, c)
                    .last()
                    .map_or("none".to_string(), |&i| format!("“{}”", conds[i]))
            };
            let en = if study.manipulator() {
                "‖e‖"
            } else {
                "|e|"
            };
            let mut rules = format!("final max {en} at most {tol:e}");
            if let Some(m) = claim.saturation_max {
                rules += &format!(", at most {m} of the points saturated");
            }
            if let Some(m) = claim.edge_rate_max {
                rules += &format!(", at most {m} box-edge arrivals per parameter per second");
            }
            let mut text = format!(
                "With a run tolerated when every repetition completes with {rules}, {dc} tolerated \
                 {} (largest {}) and {arc} {} (largest {}) of the {} Γ multipliers; the claim \
                 needs {dc} to tolerate every multiplier {arc} does and more, settling at least \
                 as fast ({}).",
                tolerated(study, results, &dc).len(),
                largest(&dc),
                tolerated(study, results, &arc).len(),
                largest(&arc),
                conds.len(),
                claim.settling.unwrap_or(Metric::SettlingTime).name()
            );
            for c in [&dc, &arc] {
                if tolerated(study, results, c).is_empty() {
                    // What stopped it: the rule most runs broke first.
                    let mut counts: Vec<(&str, usize)> = Vec::new();
                    for r in results.iter().filter(|r| &r.controller == c) {
                        if let Some(rule) = broken_rule(claim, r) {
                            match counts.iter_mut().find(|(n, _)| *n == rule) {
                                Some(e) => e.1 += 1,
                                None => counts.push((rule, 1)),
                            }
                        }
                    }
                    counts.sort_by_key(|c| std::cmp::Reverse(c.1));
                    let total: usize = counts.iter().map(|c| c.1).sum();
                    let list: Vec<String> =
                        counts.iter().map(|(n, k)| format!("{n} in {k}")).collect();
                    text += &format!(
                        " {c} tolerated no multiplier: of its {total} runs, the first rule broken was {}.",
                        list.join(", ")
                    );
                }
            }
            if tolerated(study, results, &dc).is_empty()
                && tolerated(study, results, &arc).is_empty()
            {
                text += " With neither law tolerating any multiplier, the criterion does not separate them: the verdict is MIXED by default, not evidence either way.";
            }
            text
        }
        _ => String::new(),
    };
    format!("{text} Verdict: {}.", v.verdict)
}

/// Where a manipulator's steady-state torque noise came from, for DCARC and ARC at the first
/// and the last condition: the noise of each term of the law, computed from the means.
fn noise_sources(
    dc: &str,
    arc: &str,
    conds: &[&str],
    mean: &dyn Fn(&str, &str, Metric) -> f64,
) -> String {
    let mut out = String::new();
    let ends: Vec<&str> = match conds {
        [] => Vec::new(),
        [one] => vec![*one],
        [first, .., last] => vec![*first, *last],
    };
    for k in ends {
        let f = |c: &str, m: Metric| mean(c, k, m);
        let (dm, am) = (
            f(dc, Metric::NoiseModelFinal),
            f(arc, Metric::NoiseModelFinal),
        );
        let (dkn, dks, aks) = (
            f(dc, Metric::NoiseKnFinal),
            f(dc, Metric::NoiseKsFinal),
            f(arc, Metric::NoiseKsFinal),
        );
        let (dr, ar) = (
            f(dc, Metric::NoiseRobustFinal),
            f(arc, Metric::NoiseRobustFinal),
        );
        if ![dm, am, dkn, dks, aks].iter().all(|x| x.is_finite()) {
            continue;
        }
        out += &format!(
            " Where the torque noise came from at “{k}” (σ of each term): {dc}: model term \
             Y_dθ̂ {dm:.3}, K_s s {dks:.3}, k_n s {dkn:.3} (mean k_n = {:.1}), robust {dr:.3}; \
             {arc}: model term Yθ̂ {am:.3}, K_s s {aks:.3}, robust {ar:.3}. {arc}'s regressor \
             carried {:.3}× the noise of {dc}'s (the paper's mechanism: Y_d sees no measurement), \
             while {dc}'s nonlinear-gain term alone was {:.3}× {arc}'s whole model-term noise.",
            f(dc, Metric::KNFinal),
            if dm > 0.0 { am / dm } else { f64::INFINITY },
            if am > 0.0 { dkn / am } else { f64::INFINITY },
        );
    }
    out
}

/// The first clause of a metric's description (up to its first parenthesis, comma or
/// colon), for titles that must fit on one line.
pub fn short_description(m: Metric) -> String {
    let d = m.description().trim_end_matches('.');
    let cut = [" (", ", ", ": "]
        .iter()
        .filter_map(|p| d.find(p))
        .min()
        .unwrap_or(d.len());
    d[..cut].to_string()
}

fn markdown_table(rows: &[Vec<String>]) -> String {
    let mut s = String::new();
    for (i, r) in rows.iter().enumerate() {
        s += &format!("| {} |\n", r.join(" | "));
        if i == 0 {
            s += &format!("|{}\n", "---|".repeat(r.len()));
        }
    }
    s
}

fn html_table(rows: &[Vec<String>]) -> String {
    let mut s = String::from("<table>\n");
    for (i, r) in rows.iter().enumerate() {
        let tag = if i == 0 { "th" } else { "td" };
        s += "<tr>";
        for c in r {
            s += &format!("<{tag}>{}</{tag}>", html_escape(c));
        }
        s += "</tr>\n";
    }
    s + "</table>\n"
}

/// The recorded runs of repetition 0 under condition `condition`, by
/// controller name: what an overlay figure draws.
pub fn overlay_runs<'a>(
    rows: &[JobResult],
    recs: &'a [Option<StudyRecording>],
    condition: &str,
) -> Vec<(String, &'a StudyRecording)> {
    rows.iter()
        .zip(recs)
        .filter(|(r, _)| r.condition == condition && r.seed == 0)
        .filter_map(|(r, rec)| rec.as_ref().map(|rec| (r.controller.clone(), rec)))
        .collect()
}

/// What `--strict` refuses in a study's results: the runs whose covered
/// guarantee broke and those with a vouched constant that did not hold,
/// as `controller / condition / seed` (empty: nothing to refuse).
pub fn strict_failures(rows: &[JobResult]) -> Vec<String> {
    rows.iter()
        .filter(|r| r.guarantee_held == 0.0 || r.vouched_failed > 0)
        .map(|r| {
            let what = if r.guarantee_held == 0.0 {
                "covered guarantee broken"
            } else {
                "a vouched constant did not hold"
            };
            format!(
                "{} / {} / seed {}: {what}",
                r.controller, r.condition, r.seed
            )
        })
        .collect()
}

/// What `dcarc compare` found.
#[derive(Debug, Clone)]
pub struct CompareOutcome {
    /// The claim's verdict, if the study states a claim.
    pub verdict: Option<Verdict>,
    /// [`strict_failures`] of the results.
    pub strict_failures: Vec<String>,
}

/// `dcarc compare STUDY --out DIR`.
pub fn compare(
    study_path: &Path,
    out: &Path,
    force: bool,
    threads: Option<usize>,
    quiet: bool,
) -> Result<CompareOutcome> {
    let study = Study::from_file(study_path)?;
    let dir = OutputDir::create(out, force)?;
    let jobs = study.compare_jobs();
    let progress = Progress::new(jobs.len(), quiet);
    let results =
        pool(threads)?.install(|| run_jobs(&study, &jobs, false, true, &|| progress.tick()));
    progress.finish();
    let (rows, recs): (Vec<JobResult>, Vec<Option<StudyRecording>>) = results.into_iter().unzip();
    let timing = measure_timing(&study)?;
    let summary = summarize(&rows);
    write_csv(&dir.file("results.csv"), &rows)?;
    write_csv(&dir.file("summary.csv"), &summary)?;
    write_csv(&dir.file("timing.csv"), &timing)?;

    // Overlay plots, one per condition, of repetition 0.
    let mut figures = Vec::new();
    for (ki, k) in study.spec.conditions.iter().enumerate() {
        let list = overlay_runs(&rows, &recs, &k.name);
        for (fi, fig) in overlay_figure(&study, ki, &list)?.iter().enumerate() {
            let (name, what) = match fi {
                0 => (format!("overlay_{ki}"), String::new()),
                _ => (format!("zoom_{ki}"), ", steady-state zoom".to_string()),
            };
            let (w, h) = OVERLAY_SIZE;
            render(fig, &dir.file(&format!("{name}.png")), w, h)?;
            render(fig, &dir.file(&format!("{name}.svg")), w, h)?;
            figures.push((
                format!("Condition “{}”{what}", k.name),
                format!("{name}.png"),
            ));
        }
    }
    // Bar charts of the main metrics.
    for (metric, chart) in bar_charts(&study, &summary) {
        let (w, h) = BAR_SIZE;
        render(&chart, &dir.file(&format!("bars_{metric}.png")), w, h)?;
        render(&chart, &dir.file(&format!("bars_{metric}.svg")), w, h)?;
        figures.push((format!("Bar chart: {metric}"), format!("bars_{metric}.png")));
    }

    let verdict = evaluate_claim(&study, &rows, &timing);
    let table = metric_table(&study, &summary, &timing);
    let machine = machine_line();
    let mut md = format!(
        "# {}\n\n{}\n\nStudy file `{}`; {} controllers × {} conditions × {} repetitions = {} runs. Generated by `dcarc compare` on {machine}.\n\n",
        study.spec.name,
        study.spec.description,
        study_path.display(),
        study.spec.controllers.len(),
        study.spec.conditions.len(),
        study.spec.seeds,
        rows.len()
    );
    let reason = verdict
        .as_ref()
        .map(|v| verdict_reason(&study, &rows, &summary, &timing, v))
        .unwrap_or_default();
    let columns = table_columns(study.manipulator());
    if let Some(v) = &verdict {
        md += &format!(
            "## Claim: {}\n\n**Verdict: {}**\n\nCriterion: {}\n\nWhy: {reason}\n\n",
            v.statement, v.verdict, v.criterion
        );
        for e in &v.evidence {
            md += &format!("- {e}\n");
        }
        md += "\n";
    }
    if !study.spec.changes.is_empty() {
        md += "## Changes after the first run\n\n";
        for c in &study.spec.changes {
            md += &format!("- {c}\n");
        }
        md += "\n";
    }
    md += "## Results (mean ± std over repetitions)\n\n";
    md += &markdown_table(&table);
    md += "\nColumns:\n\n";
    for (name, what) in &columns {
        md += &format!("- `{name}`: {what}\n");
    }
    md += "\nFull data: `results.csv` (one row per run), `summary.csv`, `timing.csv`.\n\n## Plots\n\n";
    for (title, file) in &figures {
        md += &format!("### {title}\n\n![{title}]({file})\n\n");
    }
    write_atomic(&dir.file("report.md"), md.as_bytes())?;

    let mut html = format!(
        "<!doctype html><html><head><meta charset=\"utf-8\"><title>{0}</title><style>body{{font-family:sans-serif;max-width:1250px;margin:2em auto;padding:0 1em;color:#222}}table{{border-collapse:collapse;font-size:13px}}td,th{{border:1px solid #ccc;padding:3px 6px;text-align:right}}th{{background:#f3f3f3}}img{{max-width:100%;border:1px solid #eee;margin:0.5em 0}}dl.glossary{{font-size:13px}}dl.glossary dt{{float:left;clear:left;width:11em;font-weight:bold}}dl.glossary dd{{margin-left:12em;margin-bottom:0.3em}}.PASS{{color:#060}}.FAIL{{color:#a00}}.MIXED{{color:#a60}}</style></head><body><h1>{0}</h1><p>{1}</p><p>Study file <code>{2}</code>; {3} runs. Generated by <code>dcarc compare</code> on {4}.</p>",
        html_escape(&study.spec.name),
        html_escape(&study.spec.description),
        html_escape(&study_path.display().to_string()),
        rows.len(),
        html_escape(&machine)
    );
    if let Some(v) = &verdict {
        html += &format!(
            "<h2>Claim</h2><p>{}</p><p><b class=\"{}\">Verdict: {}</b></p><p>Criterion: {}</p><p>Why: {}</p><p>Evidence:</p><ul>",
            html_escape(&v.statement),
            v.verdict,
            v.verdict,
            html_escape(&v.criterion),
            html_escape(&reason)
        );
        for e in &v.evidence {
            html += &format!("<li>{}</li>", html_escape(e));
        }
        html += "</ul>";
    }
    if !study.spec.changes.is_empty() {
        html += "<h2>Changes after the first run</h2><ul>";
        for c in &study.spec.changes {
            html += &format!("<li>{}</li>", html_escape(c));
        }
        html += "</ul>";
    }
    html += "<h2>Results (mean ± std over repetitions)</h2>";
    html += &html_table(&table);
    html += "<p>Columns:</p><dl class=\"glossary\">";
    for (name, what) in &columns {
        html += &format!(
            "<dt><code>{}</code></dt><dd>{}</dd>",
            html_escape(name),
            html_escape(what)
        );
    }
    html += "</dl><p>Full data: <code>results.csv</code> (one row per run), <code>summary.csv</code>, <code>timing.csv</code>.</p>";
    html += "<h2>Plots</h2>";
    for (title, file) in &figures {
        html += &format!(
            "<h3>{}</h3>{}",
            html_escape(title),
            embed_png(&dir.file(file))
        );
    }
    html += "</body></html>\n";
    write_atomic(&dir.file("report.html"), html.as_bytes())?;
    if let Some(v) = &verdict {
        write_atomic(
            &dir.file("verdict.json"),
            serde_json::to_string_pretty(v)?.as_bytes(),
        )?;
    }
    let target = dir.commit()?;
    if !quiet {
        println!("{}", markdown_table(&table));
        if let Some(v) = &verdict {
            println!("claim: {}\nverdict: {}", v.statement, v.verdict);
            for e in &v.evidence {
                println!("  - {e}");
            }
        }
        println!("wrote {}/{{results.csv, summary.csv, timing.csv, report.md, report.html, *.png, *.svg}}", target.display());
    }
    Ok(CompareOutcome {
        verdict,
        strict_failures: strict_failures(&rows),
    })
}

fn machine_line() -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    format!("{cpu}, {cores} cores")
}

/// What a sweep directory describes (`meta.json`), so shards can be merged.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepMeta {
    /// Study name.
    pub study: String,
    /// Controllers, in order.
    pub controllers: Vec<String>,
    /// The grid axes.
    pub axes: Vec<Axis>,
    /// The heat-map metric.
    pub metric: Metric,
    /// Repetitions.
    pub seeds: u32,
    /// Jobs of the whole (unsharded) sweep.
    pub total_jobs: usize,
    /// `(i, n)` when this directory holds shard i of n.
    pub shard: Option<(usize, usize)>,
}

/// Parses `I/N`.
pub fn parse_shard(s: &str) -> Result<(usize, usize)> {
    let Some((i, n)) = s.split_once('/') else {
        crate::usage!("--shard {s}: expected I/N, e.g. 0/4")
    };
    let (Ok(i), Ok(n)) = (i.trim().parse::<usize>(), n.trim().parse::<usize>()) else {
        crate::usage!("--shard {s}: I and N must be whole numbers, e.g. 0/4")
    };
    if n == 0 || i >= n {
        crate::usage!("--shard {s}: need 0 <= I < N");
    }
    Ok((i, n))
}

fn heatmaps(dir: &OutputDir, meta: &SweepMeta, rows: &[JobResult]) -> Result<Vec<String>> {
    let mut files = Vec::new();
    if meta.axes.len() != 2 {
        return Ok(files);
    }
    let (ax, ay) = (&meta.axes[0], &meta.axes[1]);
    for c in &meta.controllers {
        let values: Vec<Vec<f64>> = ay
            .values
            .iter()
            .map(|&vy| {
                ax.values
                    .iter()
                    .map(|&vx| {
                        let label = format!("{}={vx};{}={vy}", ax.name, ay.name);
                        mean_std(
                            rows.iter()
                                .filter(|r| {
                                    &r.controller == c && r.params == label && r.completed()
                                })
                                .map(|r| meta.metric.of(r)),
                        )
                        .0
                    })
                    .collect()
            })
            .collect();
        let map = HeatMap {
            title: format!(
                "{c}: {} — {}, mean (grey: no run)",
                short_description(meta.metric),
                meta.metric.name()
            ),
            x_label: ax.name.clone(),
            y_label: ay.name.clone(),
            x: ax.values.clone(),
            y: ay.values.clone(),
            values,
            log_color: true,
        };
        let safe: String = c
            .chars()
            .map(|ch| if ch.is_ascii_alphanumeric() { ch } else { '_' })
            .collect();
        let (w, h) = HEATMAP_SIZE;
        render(&map, &dir.file(&format!("heatmap_{safe}.png")), w, h)?;
        render(&map, &dir.file(&format!("heatmap_{safe}.svg")), w, h)?;
        files.push(format!("heatmap_{safe}.png"));
    }
    Ok(files)
}

/// `dcarc sweep STUDY --out DIR [--shard I/N]`.
pub fn sweep(
    study_path: &Path,
    out: &Path,
    force: bool,
    shard: Option<(usize, usize)>,
    threads: Option<usize>,
    quiet: bool,
) -> Result<()> {
    let study = Study::from_file(study_path)?;
    let Some(sw) = study.spec.sweep.clone() else {
        crate::invalid!("{}: the study has no [sweep] table", study_path.display())
    };
    let dir = OutputDir::create(out, force)?;
    let jobs = study.sweep_jobs(shard);
    let total = study.sweep_jobs(None).len();
    let progress = Progress::new(jobs.len(), quiet);
    let results =
        pool(threads)?.install(|| run_jobs(&study, &jobs, true, false, &|| progress.tick()));
    progress.finish();
    let rows: Vec<JobResult> = results.into_iter().map(|r| r.0).collect();
    write_csv(&dir.file("results.csv"), &rows)?;
    let meta = SweepMeta {
        study: study.spec.name.clone(),
        controllers: study
            .spec
            .controllers
            .iter()
            .map(|c| c.name.clone())
            .collect(),
        axes: sw.axes.clone(),
        metric: sw.metric,
        seeds: study.spec.seeds,
        total_jobs: total,
        shard,
    };
    write_atomic(
        &dir.file("meta.json"),
        serde_json::to_string_pretty(&meta)?.as_bytes(),
    )?;
    if shard.is_none() {
        write_csv(&dir.file("summary.csv"), &summarize(&rows))?;
        heatmaps(&dir, &meta, &rows)?;
    }
    let target = dir.commit()?;
    if !quiet {
        println!("{} of {total} runs; wrote {}", rows.len(), target.display());
    }
    Ok(())
}

/// `dcarc merge DIR... --out DIR`: combines shard outputs into the result of
/// the unsharded sweep (same rows, same order, same summary and heat maps).
pub fn merge(dirs: &[PathBuf], out: &Path, force: bool) -> Result<()> {
    if dirs.is_empty() {
        crate::usage!("merge: give at least one shard directory");
    }
    let mut meta: Option<SweepMeta> = None;
    let mut rows: Vec<JobResult> = Vec::new();
    for d in dirs {
        let m: SweepMeta = serde_json::from_str(
            &std::fs::read_to_string(d.join("meta.json"))
                .with_context(|| format!("{}: no meta.json (not a sweep output)", d.display()))?,
        )
        .with_context(|| format!("{}/meta.json is malformed", d.display()))?;
        if let Some(prev) = &meta {
            if prev.study != m.study
                || prev.axes != m.axes
                || prev.controllers != m.controllers
                || prev.seeds != m.seeds
            {
                crate::invalid!(
                    "{}: belongs to a different sweep than {}",
                    d.display(),
                    dirs[0].display()
                );
            }
        }
        rows.extend(read_results(&d.join("results.csv"))?);
        meta = Some(m);
    }
    let mut meta = meta.expect("at least one directory");
    rows.sort_by_key(|r| r.index);
    for w in rows.windows(2) {
        if w[0].index == w[1].index {
            crate::invalid!("merge: run {} appears in more than one shard", w[0].index);
        }
    }
    if rows.len() != meta.total_jobs {
        crate::invalid!(
            "merge: {} of {} runs present — a shard is missing",
            rows.len(),
            meta.total_jobs
        );
    }
    meta.shard = None;
    let dir = OutputDir::create(out, force)?;
    write_csv(&dir.file("results.csv"), &rows)?;
    write_csv(&dir.file("summary.csv"), &summarize(&rows))?;
    write_atomic(
        &dir.file("meta.json"),
        serde_json::to_string_pretty(&meta)?.as_bytes(),
    )?;
    heatmaps(&dir, &meta, &rows)?;
    dir.commit()?;
    Ok(())
}
