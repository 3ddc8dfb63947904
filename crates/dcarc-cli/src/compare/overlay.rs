//! The overlay figures of a study's condition: every controller's run of repetition 0 in
//! one figure (single input), or a figure over the run and a steady-state zoom (manipulator).

use crate::figure::with_unit;
use crate::plot::{Figure, LineStyle, Panel, Series};
use anyhow::Result;
use dcarc_sim::arm::{ArmQuantity, ArmRecording};
use dcarc_sim::siso::Recording;
use dcarc_sim::study::{zoom_window, JobResult, Study, StudyRecording};

/// Image size of an overlay figure (one per condition).
pub const OVERLAY_SIZE: (u32, u32) = (1200, 1000);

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
            let list: Vec<(String, &Recording)> = recs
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
    recs: &[(String, &Recording)],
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
    let est = arm_estimation_series(study, cond, plan, recs);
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

/// The estimation error of every adaptive law's run of a manipulator study's condition: at
/// each logged time the largest `|θ̂_j − θ_j(t)|` over the free parameters, as a fraction of
/// the box width `θ_max,j − θ_min,j` (none without free parameters).
fn arm_estimation_series(
    study: &Study,
    cond: usize,
    plan: &dcarc_sim::arm::plan::ArmPlan,
    recs: &[(String, &ArmRecording)],
) -> Vec<Series> {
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
    recs.iter()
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
            Series {
                label: name.to_string(),
                t,
                y,
                style: LineStyle::Solid,
                color: i,
            }
        })
        .collect()
}
