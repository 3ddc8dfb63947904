//! The figure of a manipulator run (`dcarc run`'s `plot.png` / `plot.svg`):
//! per joint the position and its reference, the errors against the theorem's
//! final bound, the Lyapunov function against its envelope, per joint the
//! torque and its terms, and the estimates that moved most.

use crate::plot::{Figure, LineStyle, Panel, Series};
use dcarc_sim::arm::{ArmQuantity, ArmRecording, ArmSetup};
use dcarc_sim::plan::Timing;
use dcarc_sim::sim::Guarantee;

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
        Timing::Sampled(s) => Some(s.ts),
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
            plan.controller.kind().name().to_uppercase(),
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
