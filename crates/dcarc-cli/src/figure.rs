//! The standard figure of one run (`dcarc run`'s `plot.png` / `plot.svg`): the output
//! against the reference, the error against the theorems' bounds, the Lyapunov function
//! against its envelope, the input and its terms, and the estimates in their box.

use crate::plot::{Figure, LineStyle, Panel, Series};
use dcarc_sim::plan::Timing;
use dcarc_sim::siso::{Plan, Recording, Setup};

fn series(label: &str, t: &[f64], y: Vec<f64>, style: LineStyle, color: usize) -> Series {
    Series {
        label: label.to_string(),
        t: t.to_vec(),
        y,
        style,
        color,
    }
}

/// `name [unit]`, or `name` without a unit.
pub fn with_unit(name: &str, unit: Option<&str>) -> String {
    match unit {
        Some(u) => format!("{name} [{u}]"),
        None => name.to_string(),
    }
}

/// The `|e_1|`-per-`√V` factor `c` of the design (`|e_1| ≤ c √V`): the α layer's for
/// backstepping (Theorem 4 bounds `V_st ≥ V_s`, and `predicted_final_e1` applies the same
/// factor to `ε_V/λ_V`), the design report's otherwise (√2 for n = 1 without compensator,
/// `√(2/λ_min(P_ξ))` for n ≥ 2; docs/theory.md §4).
pub fn e1_per_sqrt_v(setup: &Setup) -> f64 {
    setup
        .backstepping
        .as_ref()
        .map_or(setup.report.e1_per_sqrt_vs, |b| {
            b.report.alpha_layer.e1_per_sqrt_vs
        })
}

/// The bound on `|e_1(t)|` the envelope of `V` implies: `c √(V envelope)` at every logged time.
pub fn e1_envelope(setup: &Setup, r: &Recording) -> Vec<f64> {
    let c = e1_per_sqrt_v(setup);
    r.v_envelope()
        .iter()
        .map(|&v| c * v.max(0.0).sqrt())
        .collect()
}

/// A number for a legend, with three significant digits.
fn num(v: f64) -> String {
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e4).contains(&a) {
        let s = format!("{v:.2e}");
        match s.split_once('e') {
            Some((m, e)) => format!("{m}·10^{e}"),
            None => s,
        }
    } else {
        let d = if a == 0.0 {
            0
        } else {
            (2 - a.log10().floor() as i32).clamp(0, 6) as usize
        };
        let s = format!("{v:.d$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    }
}

/// The sample period when the run is sampled-data.
fn sample_period(plan: &Plan) -> Option<f64> {
    match &plan.timing {
        Timing::Sampled(s) => Some(s.ts),
        _ => None,
    }
}

/// [`figure`] for a finished run: where the run is not covered by its
/// theorem's hypotheses, the panels that draw the theorem's bounds say so.
pub fn figure_for_run(setup: &Setup, r: &Recording, g: &dcarc_sim::sim::Guarantee) -> Figure {
    let mut fig = figure(setup, r);
    if g.theorem.is_some() && !g.covered {
        for p in &mut fig.panels {
            if p.title.contains("Theorem") {
                p.title += " (not covered: no verdict)";
            }
        }
    }
    fig
}

/// What the panels of a run figure share: the run, its recording and times, and how the law
/// and its input are named and drawn.
struct RunView<'a> {
    /// The designed run.
    setup: &'a Setup,
    /// Its recording.
    r: &'a Recording,
    /// The logged times.
    t: &'a [f64],
    /// The name of the law's Lyapunov function (`V_st`, `½z²` or `V_s`).
    v_name: &'static str,
    /// The theorem the bounds come from (empty without one).
    theorem: String,
    /// The sample period when the run is sampled-data.
    sampled: Option<f64>,
    /// How the input is drawn: a staircase when it is held between samples.
    input_style: LineStyle,
}

/// The standard figure of a run.
pub fn figure(setup: &Setup, r: &Recording) -> Figure {
    let scn = &setup.plan;
    let units = &scn.plant.units;
    let first = setup.is_first_order();
    let bs = setup.is_backstepping();
    let v_name = if bs {
        "V_st"
    } else if first {
        "½z²"
    } else {
        "V_s"
    };
    let sampled = sample_period(scn);
    // A sampled input holds between samples: draw it as a staircase.
    let input_style = if sampled.is_some() {
        LineStyle::Steps
    } else {
        LineStyle::Solid
    };
    let theorem = setup.theorem().map_or(String::new(), |t| t.to_string());
    let run = RunView {
        setup,
        r,
        t: r.t(),
        v_name,
        theorem,
        sampled,
        input_style,
    };
    let mut panels = vec![output_panel(&run), error_panel(&run)];
    if !first && setup.has_guarantee() {
        panels.push(lyapunov_panel(&run));
    }
    panels.push(input_panel(&run));
    if bs && r.z_u().len() == run.t.len() {
        panels.extend(input_layer_panels(&run));
    }
    panels.extend(estimate_panel(&run));
    Figure {
        title: format!(
            "{} — {}, {}",
            scn.name,
            law_name(scn),
            match sampled {
                Some(ts) => format!("sampled at T_s = {} s", num(ts)),
                None => "continuous time".into(),
            }
        ),
        x_label: with_unit("time t", Some(units.time.as_deref().unwrap_or("s"))),
        panels,
    }
}

/// The output against the reference.
fn output_panel(run: &RunView) -> Panel {
    let (t, r) = (run.t, run.r);
    Panel {
        title: "Output and reference".into(),
        y_label: with_unit("output y", run.setup.plan.plant.units.y.as_deref()),
        series: vec![
            series("output y = x₁", t, r.y().to_vec(), LineStyle::Solid, 0),
            // The reference last, dashed, so that it shows on top of the output.
            series("reference y_d", t, r.y_d().to_vec(), LineStyle::Dashed, 1),
        ],
        log_y: false,
    }
}

/// The tracking error `|e_1|` (log), against the bound `c √(V envelope)` and the predicted
/// final bound when the law has a guarantee.
fn error_panel(run: &RunView) -> Panel {
    let (setup, t, r) = (run.setup, run.t, run.r);
    let mut panel = Panel {
        title: if setup.has_guarantee() {
            format!("Tracking error against the bounds of {}", run.theorem)
        } else {
            "Tracking error (this law has no bound)".into()
        },
        y_label: format!(
            "{} (log)",
            with_unit("|e₁|", setup.plan.plant.units.y.as_deref())
        ),
        series: vec![series(
            "|e₁| = |y − y_d|",
            t,
            r.e().iter().map(|v| v.abs()).collect(),
            LineStyle::Solid,
            0,
        )],
        log_y: true,
    };
    if setup.has_guarantee() {
        let bound = setup.predicted_final_e1();
        let c = e1_per_sqrt_v(setup);
        panel.series.extend([
            series(
                &format!("bound {}·√({} envelope)", num(c), run.v_name),
                t,
                e1_envelope(setup, r),
                LineStyle::Dashed,
                1,
            ),
            series(
                &format!("predicted final bound {}", num(bound)),
                t,
                vec![bound; t.len()],
                LineStyle::Dotted,
                2,
            ),
        ]);
    }
    panel
}

/// The Lyapunov function (log) against its envelope and its predicted final value.
fn lyapunov_panel(run: &RunView) -> Panel {
    let (setup, t, r, v_name) = (run.setup, run.t, run.r, run.v_name);
    let (eq, env_eq, final_name) = if setup.is_backstepping() {
        ("(49)", "(56)", "ε_V/λ_V")
    } else {
        ("(37)", "(38)", "ε/λ_V")
    };
    Panel {
        title: format!(
            "Lyapunov function {v_name} {eq} and its {} envelope {env_eq}",
            run.theorem
        ),
        y_label: format!("{v_name} (log)"),
        series: vec![
            series(v_name, t, r.v().to_vec(), LineStyle::Solid, 0),
            series("envelope", t, r.v_envelope().to_vec(), LineStyle::Dashed, 1),
            series(
                &format!("{final_name} = {}", num(setup.predicted_final_v())),
                t,
                vec![setup.predicted_final_v(); t.len()],
                LineStyle::Dotted,
                2,
            ),
        ],
        log_y: true,
    }
}

/// The control input and its terms, with the input limits when the law has them.
fn input_panel(run: &RunView) -> Panel {
    let (scn, t, r) = (&run.setup.plan, run.t, run.r);
    let mut input = vec![
        series("input u", t, r.u().to_vec(), run.input_style, 0),
        series(
            "model comp. u_f",
            t,
            r.alpha_f().to_vec(),
            LineStyle::Dashed,
            1,
        ),
        series(
            "linear fb. u_s1",
            t,
            r.alpha_s1().to_vec(),
            LineStyle::Dotted,
            2,
        ),
        series(
            "robust fb. u_s2",
            t,
            r.alpha_s2().to_vec(),
            LineStyle::Dotted,
            4,
        ),
    ];
    if let Some((lo, hi)) = scn.controller.law().and_then(|l| l.u_limits) {
        input.push(series(
            &format!("limits {} / {}", num(lo), num(hi)),
            t,
            vec![hi; t.len()],
            LineStyle::Dashed,
            6,
        ));
        input.push(series("", t, vec![lo; t.len()], LineStyle::Dashed, 6));
    }
    Panel {
        title: match run.sampled {
            Some(ts) => format!("Control input and its terms (held for T_s = {} s)", num(ts)),
            None => "Control input and its terms".into(),
        },
        y_label: with_unit("input u", scn.plant.units.u.as_deref()),
        series: input,
        log_y: false,
    }
}

/// Backstepping with input dynamics: the input-layer error `z_u` and the new input `v` with
/// its terms.
fn input_layer_panels(run: &RunView) -> [Panel; 2] {
    let (t, r) = (run.t, run.r);
    [
        Panel {
            title: "Input-layer error z_u = u − α (44)".into(),
            y_label: with_unit("z_u", run.setup.plan.plant.units.u.as_deref()),
            series: vec![series("z_u", t, r.z_u().to_vec(), LineStyle::Solid, 0)],
            log_y: false,
        },
        Panel {
            title: "New input v (46) and its terms".into(),
            y_label: "new input v".into(),
            series: vec![
                series("v", t, r.v_in().to_vec(), run.input_style, 0),
                series("v_f", t, r.v_f().to_vec(), LineStyle::Dashed, 1),
                series("v_s1", t, r.v_s1().to_vec(), LineStyle::Dotted, 2),
                series("v_s2", t, r.v_s2().to_vec(), LineStyle::Dotted, 4),
                series("v_s3", t, r.v_s3().to_vec(), LineStyle::Dotted, 5),
            ],
            log_y: false,
        },
    ]
}

/// The estimates and true values normalised to their box (none for a law without estimates).
fn estimate_panel(run: &RunView) -> Option<Panel> {
    let (scn, t, r) = (&run.setup.plan, run.t, run.r);
    // Estimates normalised to their box, (θ̂_i − θ_min,i)/(θ_max,i − θ_min,i) ∈ [0, 1],
    // so that parameters of different scales share one readable panel.
    let mut est = Vec::new();
    for (i, col) in r.theta_hats().enumerate() {
        let (lo, hi) = (scn.plant.theta_min[i], scn.plant.theta_max[i]);
        let norm = |v: f64| (v - lo) / (hi - lo);
        let color = i % 6;
        est.push(series(
            &format!("estimate θ{}", i + 1),
            t,
            col.iter().map(|&v| norm(v)).collect(),
            LineStyle::Solid,
            color,
        ));
        est.push(series(
            &format!("true θ{}", i + 1),
            t,
            vec![norm(scn.plant.theta[i]); t.len()],
            LineStyle::Dashed,
            color,
        ));
    }
    if est.is_empty() {
        return None;
    }
    est.push(series(
        "box edges",
        t,
        vec![0.0; t.len()],
        LineStyle::Dotted,
        6,
    ));
    est.push(series("", t, vec![1.0; t.len()], LineStyle::Dotted, 6));
    Some(Panel {
        title: "Estimates and true values, normalised to the box [θ_min, θ_max]".into(),
        y_label: "position in box".into(),
        series: est,
        log_y: false,
    })
}

/// The law as a reader names it.
fn law_name(plan: &Plan) -> String {
    let k = serde_json::to_value(plan.controller.kind())
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_default();
    match k.as_str() {
        "dcarc" => "DCARC".into(),
        "arc" => "ARC".into(),
        "drc" => "DRC".into(),
        "ac" => "AC".into(),
        "dcac" | "dc_ac" => "DC-AC".into(),
        "pid" => "PID".into(),
        "dcarc_backstepping" => "DCARC backstepping".into(),
        other => other.to_uppercase(),
    }
}

/// The image height of a run figure with `panels` panels at 1200 px wide.
pub fn run_figure_height(panels: usize) -> u32 {
    // About 280 px per panel, so that a seven-panel backstepping figure stays readable.
    (280 * panels as u32 + 160).max(1000)
}
