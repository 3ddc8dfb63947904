//! The standard figure of one run (`dcarc run`'s `plot.png` / `plot.svg`): the output
//! against the reference, the error against the theorems' bounds, the Lyapunov function
//! against its envelope, the input and its terms, and the estimates in their box.

use crate::plot::{Figure, LineStyle, Panel, Series};
use dcarc_sim::sim::{Recording, Setup};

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
pub fn figure(setup: &Setup, r: &Recording) -> Figure {
    let scn = &setup.plan;
    let t = r.t();
    let bound = setup.predicted_final_e1();
    // Theorem 1/2 envelope on |z|: sqrt(2 V_env).
    let env: Vec<f64> = r.v_envelope().iter().map(|v| (2.0 * v).sqrt()).collect();
    let mut panels = vec![
        Panel {
            title: "Output and reference".into(),
            y_label: "y".into(),
            series: vec![
                series("y_d", t, r.y_d().to_vec(), LineStyle::Dashed, 1),
                series("y = x1", t, r.y().to_vec(), LineStyle::Solid, 0),
            ],
            log_y: false,
        },
        Panel {
            title: if setup.is_first_order() {
                "Tracking error |e| against the Theorem 1/2 envelope and final bound".into()
            } else {
                if setup.is_backstepping() {
                    "Output error |e1| against the bound implied by the Theorem 4 envelope".into()
                } else {
                    "Output error |e1| against the bound implied by the Theorem 3 envelope".into()
                }
            },
            y_label: "|e| (log)".into(),
            series: vec![
                series(
                    "|e|",
                    t,
                    r.e().iter().map(|v| v.abs()).collect(),
                    LineStyle::Solid,
                    0,
                ),
                series(
                    if setup.is_first_order() {
                        "envelope sqrt(e^-2kt z0^2 + eps/k (1-e^-2kt))"
                    } else {
                        "c sqrt(V_s envelope)"
                    },
                    t,
                    env.clone(),
                    LineStyle::Dashed,
                    1,
                ),
                series(
                    if setup.is_first_order() {
                        "sqrt(eps/k)"
                    } else {
                        "predicted final |e1|"
                    },
                    t,
                    vec![bound; t.len()],
                    LineStyle::Dotted,
                    2,
                ),
            ],
            log_y: true,
        },
        Panel {
            title: "Control input and its terms".into(),
            y_label: "u".into(),
            series: vec![
                series("u", t, r.u().to_vec(), LineStyle::Solid, 0),
                series("u_f", t, r.alpha_f().to_vec(), LineStyle::Dashed, 1),
                series("u_s1", t, r.alpha_s1().to_vec(), LineStyle::Dotted, 2),
                series("u_s2", t, r.alpha_s2().to_vec(), LineStyle::Dotted, 4),
            ],
            log_y: false,
        },
    ];
    if !setup.is_first_order() {
        panels.insert(
            2,
            Panel {
                title: if setup.is_backstepping() {
                    "Lyapunov function V_st (49) against its Theorem 4 envelope (56)".into()
                } else {
                    "Lyapunov function V_s (37) against its Theorem 3 envelope (38)".into()
                },
                y_label: if setup.is_backstepping() {
                    "V_st (log)".into()
                } else {
                    "V_s (log)".into()
                },
                series: vec![
                    series(
                        if setup.is_backstepping() {
                            "V_st"
                        } else {
                            "V_s"
                        },
                        t,
                        r.v().to_vec(),
                        LineStyle::Solid,
                        0,
                    ),
                    series("envelope", t, r.v_envelope().to_vec(), LineStyle::Dashed, 1),
                    series(
                        if setup.is_backstepping() {
                            "eps_V/lambda_V"
                        } else {
                            "eps/lambda_V"
                        },
                        t,
                        vec![setup.predicted_final_v(); t.len()],
                        LineStyle::Dotted,
                        2,
                    ),
                ],
                log_y: true,
            },
        );
    }
    if setup.is_backstepping() && r.z_u().len() == t.len() {
        panels.push(Panel {
            title: "Input-layer error z_u = u - alpha (44)".into(),
            y_label: "z_u".into(),
            series: vec![series("z_u", t, r.z_u().to_vec(), LineStyle::Solid, 0)],
            log_y: false,
        });
        panels.push(Panel {
            title: "New input v (46) and its terms".into(),
            y_label: "v".into(),
            series: vec![
                series("v", t, r.v_in().to_vec(), LineStyle::Solid, 0),
                series("v_f", t, r.v_f().to_vec(), LineStyle::Dashed, 1),
                series("v_s1", t, r.v_s1().to_vec(), LineStyle::Dotted, 2),
                series("v_s2", t, r.v_s2().to_vec(), LineStyle::Dotted, 4),
                series("v_s3", t, r.v_s3().to_vec(), LineStyle::Dotted, 5),
            ],
            log_y: false,
        });
    }
    // Estimates normalised to their box, (θ̂_i − θ_min,i)/(θ_max,i − θ_min,i) ∈ [0, 1],
    // so that parameters of different scales share one readable panel.
    let mut est = Vec::new();
    for (i, col) in r.theta_hats().enumerate() {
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
        title: "Estimates and true values, normalised to the box [theta_min, theta_max]".into(),
        y_label: "(theta - theta_min)/theta_M".into(),
        series: est,
        log_y: false,
    });
    Figure {
        title: format!(
            "{} — {:?}, {:?} mode",
            scn.name,
            scn.controller.kind(),
            scn.mode()
        ),
        x_label: "t [s]".into(),
        panels,
    }
}
