//! The guarantee record and the vouched constants: a run is covered by its
//! theorem only where the hypotheses hold, every constant a scenario vouches
//! for is checked against the truth (recomputed here independently from the
//! logged trajectory and the closed-form reference), and the metrics do not
//! depend on how densely the run is logged.

#[path = "support/toml_edit.rs"]
mod toml_edit;

use dcarc_sim::sim::{NullObserver, Theorem};
use dcarc_sim::siso::Plan;
use dcarc_sim::siso::{simulate, Decimated, RunSummary, Setup};
use std::f64::consts::PI;
use toml_edit::{del, edited, f, s, set, Edit};

const BASE: &str = include_str!("fixtures/first_order.toml");
const SAMPLED: &str = include_str!("fixtures/first_order_sampled.toml");

fn setup(base: &str, edits: &[Edit<'_>]) -> Setup {
    let text = edited(base, edits);
    Setup::from_plan(Plan::from_toml_str(&text).expect("valid scenario")).expect("designs")
}

fn run(base: &str, edits: &[Edit<'_>]) -> RunSummary {
    simulate(&setup(base, edits), &mut NullObserver).expect("runs")
}

/// The fixture's reference, in closed form: `y_d(t) = sin(2π·0.25t) + 0.3 sin(2π·0.7t + 1)`.
fn y_d(t: f64) -> f64 {
    (2.0 * PI * 0.25 * t).sin() + 0.3 * (2.0 * PI * 0.7 * t + 1.0).sin()
}

/// The fixture's regressor `[1, sin 2x, tanh(x/0.05), x|x|]`, by hand.
fn phi(x: f64) -> [f64; 4] {
    [1.0, (2.0 * x).sin(), (x / 0.05).tanh(), x * x.abs()]
}

/// The fixture's Δ(t) = 0.2 sin(2π·2t), its θ and box widths θ_M.
fn delta(t: f64) -> f64 {
    0.2 * (2.0 * PI * 2.0 * t).sin()
}
const THETA: [f64; 4] = [0.5, 1.0, -0.8, -0.3];
const WIDTH: [f64; 4] = [2.0, 2.0, 2.0, 1.5];

#[test]
fn a_continuous_dcarc_run_is_covered_by_theorem_2_and_the_bound_held() {
    let r = run(BASE, &[]);
    let g = &r.guarantee;
    assert_eq!(g.theorem, Some(Theorem::Two));
    assert!(g.covered, "{:?}", g.not_covered_because);
    assert_eq!(g.held, Some(true));
    assert!(g.envelope_max_excess <= g.envelope_tolerance);
    // The default δ is the disturbance's own bound: checked, and it held.
    let d = r.vouched.iter().find(|c| c.name.starts_with("plant.delta"));
    assert!(d.is_some_and(|d| d.held && d.worst_ratio <= 1.0 + 1e-12));
    // ARC in the same setting is Theorem 1's.
    let arc = run(
        BASE,
        &[set("controller.law", s("arc")), del("controller.delta_phi")],
    );
    assert_eq!(arc.guarantee.theorem, Some(Theorem::One));
}

#[test]
fn a_sampled_run_is_not_covered_and_gets_no_verdict() {
    let r = run(SAMPLED, &[]);
    let g = &r.guarantee;
    assert_eq!(g.theorem, Some(Theorem::Two));
    assert!(!g.covered);
    assert_eq!(g.held, None);
    assert!(
        g.not_covered_because
            .iter()
            .any(|w| w.contains("sampled-data (T_s = 1 ms)")),
        "{:?}",
        g.not_covered_because
    );
}

#[test]
fn active_saturation_voids_the_guarantee_and_says_how_often() {
    let r = run(
        BASE,
        &[set(
            "controller.u_limits",
            toml::Value::Array(vec![f(-0.5), f(0.5)]),
        )],
    );
    let m = &r.metrics;
    assert!(m.saturated > 0);
    let g = &r.guarantee;
    assert!(!g.covered && g.held.is_none());
    let why = g.not_covered_because.join("\n");
    assert!(
        why.contains(&format!(
            "saturation active at {} of {}",
            m.saturated, m.points
        )),
        "{why}"
    );
}

#[test]
fn pid_has_no_theorem() {
    let r = run(
        BASE,
        &[
            set("controller.law", s("pid")),
            del("controller.delta_phi"),
            del("controller.gamma"),
            del("controller.k"),
            del("controller.epsilon"),
            set("controller.pid.omega", f(5.0)),
        ],
    );
    assert_eq!(r.guarantee.theorem, None);
    assert!(!r.guarantee.covered && r.guarantee.held.is_none());
    assert!(r.vouched.is_empty());
}

/// A δ below the true |Δ|: the check finds the ratio max|Δ|/δ = 0.2/0.1 = 2
/// (the integrator's steps land near the peak at t = 0.125 s).
#[test]
fn a_delta_below_the_true_disturbance_is_caught() {
    let r = run(BASE, &[set("plant.delta", f(0.1))]);
    let d = r
        .vouched
        .iter()
        .find(|c| c.name == "plant.delta")
        .expect("checked");
    assert!(!d.held);
    assert!((d.worst_ratio - 2.0).abs() < 1e-3, "{}", d.worst_ratio);
    assert!((d.at_t - 0.125).abs() < 5e-3, "{}", d.at_t);
    assert!(!r.guarantee.covered);
    assert!(r
        .guarantee
        .not_covered_because
        .iter()
        .any(|w| w.starts_with("plant.delta does not hold")));
}

/// A given h too small for (14): the before-run check equals the worst case
/// over the box computed here by hand on the same grid, and the along-run
/// check is at least what the logged rows show (recomputed from θ̂, the
/// reference and Δ in closed form) and not much more.
#[test]
fn a_given_h_is_checked_before_and_along_the_run() {
    let h = 1.0;
    let edits = [
        set("controller.h_bound", s("given")),
        set("controller.h_given", f(h)),
        set("simulation.output_interval", f(1e-4)),
    ];
    let st = setup(BASE, &edits);
    let before = dcarc_sim::siso::vouched_before_run(&st);
    assert_eq!(before.len(), 1);
    let b = before[0]
        .before_run
        .as_ref()
        .expect("DCARC: checked before the run");
    let (mut worst, mut at) = (0.0f64, 0.0);
    for k in 0..20_001 {
        let t = 0.2 * k as f64 / 20_000.0;
        let p = phi(y_d(t));
        let required: f64 = (0..4).map(|i| p[i].abs() * WIDTH[i]).sum::<f64>() + 0.2;
        if required / h > worst {
            worst = required / h;
            at = t;
        }
    }
    assert!(
        (b.worst_ratio - worst).abs() < 1e-12,
        "{} vs {worst}",
        b.worst_ratio
    );
    assert!((b.at_t - at).abs() < 1e-12);
    assert!(!b.held && worst > 1.0);

    let mut dec = Decimated::for_horizon(&st.plan.horizon, 1 << 20);
    let r = simulate(&st, &mut dec).expect("runs");
    let c = r
        .vouched
        .iter()
        .find(|c| c.name == "controller.h_given")
        .expect("checked");
    let rec = &dec.rec;
    let mut logged = 0.0f64;
    for (j, &t) in rec.t().iter().enumerate() {
        let p = phi(rec.y_d()[j]);
        let tilde: f64 = (0..4)
            .map(|i| p[i] * (rec.theta_hat(i)[j] - THETA[i]))
            .sum();
        logged = logged.max((-tilde + delta(t)).abs() / h);
    }
    assert!(logged > 0.0);
    assert!(
        c.worst_ratio >= logged * (1.0 - 1e-9),
        "{} < {logged}",
        c.worst_ratio
    );
    assert!(
        c.worst_ratio <= logged * 1.01,
        "{} vs {logged}",
        c.worst_ratio
    );
    assert_eq!(c.held, c.worst_ratio <= 1.0);
}

/// A constant δ_φ too small for (10) is caught; a generous one holds.
#[test]
fn a_constant_delta_phi_is_checked_along_the_run() {
    let small = run(
        BASE,
        &[
            set("controller.delta_phi", s("constant")),
            set(
                "controller.delta_phi_value",
                toml::Value::Array(vec![f(0.01)]),
            ),
        ],
    );
    let c = small
        .vouched
        .iter()
        .find(|c| c.name == "controller.delta_phi_value")
        .expect("checked");
    assert!(!c.held && c.worst_ratio > 1.0);
    assert!(!small.guarantee.covered);
    // The true Lipschitz constant of φᵀθ on the run's range is below
    // Σ_i θ̄_i sup|φ_i'| = 1·2 + 2·20 + 1·2·|x|max: 100 is generous.
    let big = run(
        BASE,
        &[
            set("controller.delta_phi", s("constant")),
            set(
                "controller.delta_phi_value",
                toml::Value::Array(vec![f(100.0)]),
            ),
        ],
    );
    let c = big
        .vouched
        .iter()
        .find(|c| c.name == "controller.delta_phi_value")
        .expect("checked");
    assert!(c.held && c.worst_ratio > 0.0, "{}", c.worst_ratio);
}

/// Metrics are computed at every accepted step (every sample): the logging
/// interval changes only what is logged.
#[test]
fn metrics_do_not_depend_on_the_output_interval() {
    let dense = run(BASE, &[set("simulation.output_interval", f(1e-4))]);
    let sparse = run(BASE, &[set("simulation.output_interval", f(100.0))]);
    let (a, b) = (&dense.metrics, &sparse.metrics);
    let close = |x: f64, y: f64| (x - y).abs() <= 1e-4 * x.abs().max(y.abs()) + 1e-12;
    for (name, x, y) in [
        ("rms_e", a.rms_e, b.rms_e),
        ("max_e", a.max_e, b.max_e),
        ("rms_e_final", a.rms_e_final, b.rms_e_final),
        ("rms_u", a.rms_u, b.rms_u),
        ("max_u", a.max_u, b.max_u),
    ] {
        assert!(close(x, y), "{name}: {x} (dense log) vs {y} (sparse log)");
    }
    // The total variation of u from its values at the points is a lower
    // bound that converges as the steps shrink: a looser match.
    let (x, y) = (a.chattering, b.chattering);
    assert!((x - y).abs() <= 1e-3 * x, "chattering: {x} vs {y}");
    assert!(dense.rows > 1000 && sparse.rows == 2);
    // Sampled: the same samples whatever is logged, so identical metrics.
    let a = run(SAMPLED, &[set("simulation.output_interval", f(0.001))]);
    let b = run(SAMPLED, &[set("simulation.output_interval", f(100.0))]);
    assert_eq!(a.metrics, b.metrics);
}

#[test]
fn doubtful_settings_are_warned_about() {
    let st = setup(
        SAMPLED,
        &[
            set("simulation.sample_period", f(0.05)),
            set("simulation.output_interval", f(0.01)),
        ],
    );
    let w = dcarc_sim::siso::warnings(&st);
    let fields: Vec<&str> = w.iter().map(|w| w.field.as_str()).collect();
    assert!(fields.contains(&"simulation.sample_period"), "{w:?}");
    assert!(fields.contains(&"simulation.output_interval"), "{w:?}");
    assert!(w.iter().any(|w| w.message.contains("k_s1 * T_s")));
    // The fixture as shipped draws no warning about sampling.
    let st = setup(SAMPLED, &[]);
    assert!(dcarc_sim::siso::warnings(&st)
        .iter()
        .all(|w| w.field != "simulation.sample_period"));
}
