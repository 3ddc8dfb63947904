//! DCARC backstepping (docs/theory.md §5) in the simulator: the motor example designs
//! and runs with the Theorem 4 envelope holding in continuous mode; part B
//! (Δ = Δ_u = 0); sampled mode converging to continuous as T_s → 0;
//! invalid backstepping scenarios refused with the field named.

use dcarc_sim::siso::Scenario;
use dcarc_sim::siso::{simulate, Recording, Setup};
use dcarc_sim::ScenarioError;
use std::path::PathBuf;
use toml::Value;
use toml_edit::Edit;

#[path = "support/toml_edit.rs"]
mod toml_edit;

fn example_text() -> String {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples/motor_backstepping.toml");
    std::fs::read_to_string(path).unwrap()
}

/// The example with `edits` applied (`support/toml_edit.rs`: `("a.b.c",
/// Some(v))` sets, `None` removes), parsed and designed.
fn edited(edits: &[Edit<'_>]) -> Result<Scenario, ScenarioError> {
    let s = Scenario::from_toml_str(&toml_edit::edited(&example_text(), edits))?;
    Setup::new(&s)?;
    Ok(s)
}

fn run(s: &Scenario) -> (Setup, Recording, dcarc_sim::siso::RunSummary) {
    let setup = Setup::new(s).unwrap();
    let mut rec = Recording::default();
    let sum = simulate(&setup, &mut rec).unwrap();
    (setup, rec, sum)
}

fn v(x: f64) -> Option<Value> {
    Some(Value::Float(x))
}

#[test]
fn motor_example_designs_and_theorem4_envelope_holds_in_continuous_mode() {
    let scn = Scenario::from_toml_str(&example_text()).unwrap();
    let (setup, rec, sum) = run(&scn);
    let bs = setup.backstepping.as_ref().expect("a backstepping setup");
    let r = &bs.report;
    assert!(r.conditions.all_hold() && r.all_conditions().all(|c| c.holds));
    assert!(r.k_su >= r.k_su_required && r.k_su_required > 0.0);
    // (56) with d_1 = k = 2, d_3 = k/2 = 1, d_2 = (λ_min(Q) − k_Q)/2 = 2.5, P_ξ = 2.5:
    // λ_V = min{(10 − 5 − 2.5)/2.5, 2(2 − 1), 2·2} = 1, ε_V = 0.2 + 0.2.
    assert!(
        (r.lambda_v - 1.0).abs() < 1e-12,
        "lambda_V = {}",
        r.lambda_v
    );
    assert!((r.epsilon_v - 0.4).abs() < 1e-12);
    let m = &sum.metrics;
    // Theorem 4 A: V_st ≤ e^{−λ_V t}V_st(0) + (ε_V/λ_V)(1 − e^{−λ_V t}), up to integration error.
    let tol = 1e-6 * (1.0 + r.predicted_final_vst);
    assert!(
        m.envelope_max_excess <= tol,
        "V_st exceeded its envelope by {} at t = {}",
        m.envelope_max_excess,
        m.envelope_max_excess_t
    );
    // The check is not vacuous: V_st(0) > 0 and the logged V_st is the real one
    // (it falls well below the envelope's floor ε_V/λ_V).
    assert!(rec.v()[0] > 0.1 && rec.v_envelope()[0] == rec.v()[0]);
    assert!(*rec.v().last().unwrap() < 1e-3 * r.predicted_final_vst);
    // z_u recorded at every row; starts at 0 (u(0) = α(0)) and stays small.
    assert_eq!(rec.z_u().len(), rec.t().len());
    assert!(rec.z_u()[0].abs() < 1e-12);
    assert!(m.max_e_final <= r.predicted_final_e1);
    assert!(m.theta_hat_in_box && m.faults == 0);
}

/// max |e_1| over `[from, to]`.
fn window(rec: &Recording, from: f64, to: f64) -> f64 {
    rec.t()
        .iter()
        .zip(rec.e())
        .filter(|(t, _)| **t >= from && **t <= to)
        .map(|(_, e)| e.abs())
        .fold(0.0, f64::max)
}

#[test]
fn theorem4_part_b_error_decreases_without_disturbances() {
    let zero = || {
        let mut t = toml::Table::new();
        t.insert("kind".into(), Value::String("zero".into()));
        Some(Value::Table(t))
    };
    let scn = edited(&[
        ("plant.disturbance", zero()),
        ("plant.input.disturbance", zero()),
        (
            "plant.x0",
            Some(Value::Array(vec![Value::Float(0.3), Value::Float(0.0)])),
        ),
        ("simulation.t_end", v(24.0)),
    ])
    .unwrap();
    let (_, rec, sum) = run(&scn);
    // Windowed maxima of |e_1|: the start, an early window, the last 8 s.
    // (e → 0 is asymptotic, not monotone: the estimates keep adapting.)
    let w = [
        window(&rec, 0.0, 2.0),
        window(&rec, 4.0, 6.0),
        window(&rec, 16.0, 24.0),
    ];
    assert!(w[0] >= 0.3 - 1e-12, "{w:?}");
    assert!(w.windows(2).all(|p| p[1] < p[0]), "not decreasing: {w:?}");
    assert!(w[2] < 1e-3 * w[0], "not small: {w:?}");
    assert!(sum.metrics.envelope_max_excess <= 1e-6);
}

#[test]
fn sampled_mode_converges_to_continuous_as_the_period_shrinks() {
    let t_end = 2.0;
    let cont = edited(&[("simulation.t_end", v(t_end))]).unwrap();
    let (_, rc, _) = run(&cont);
    let mut errs = Vec::new();
    for ts in [5e-4, 1e-4, 2e-5] {
        let s = edited(&[
            ("simulation.t_end", v(t_end)),
            ("simulation.mode", Some(Value::String("sampled".into()))),
            ("simulation.sample_period", v(ts)),
            ("simulation.substeps", Some(Value::Integer(4))),
            ("simulation.integrator", None),
            ("simulation.rtol", None),
            ("simulation.atol", None),
        ])
        .unwrap();
        let (_, rs, sum) = run(&s);
        assert_eq!(sum.metrics.faults, 0);
        assert!(sum.metrics.theta_hat_in_box);
        // Compare e_1 at the common logged instants (every 2 ms).
        let mut worst = 0.0f64;
        let mut matched = 0;
        for (t, e) in rs.t().iter().zip(rs.e()) {
            let j = (t / 0.002).round() as usize;
            if j < rc.t().len() && (rc.t()[j] - t).abs() < 1e-9 {
                worst = worst.max((e - rc.e()[j]).abs());
                matched += 1;
            }
        }
        assert!(matched > 900, "only {matched} common instants");
        eprintln!("T_s = {ts:e}: max |e_sampled - e_continuous| = {worst:e}");
        errs.push(worst);
    }
    // Error shrinks with T_s (first-order ZOH: about ∝ T_s) and becomes small.
    assert!(
        errs[1] < 0.4 * errs[0] && errs[2] < 0.4 * errs[1],
        "{errs:?}"
    );
    assert!(errs[2] < 1e-4, "{errs:?}");
}

/// Key edits: `("a.b", Some(v))` sets, `None` removes.
type Edits<'a> = Vec<Edit<'a>>;

fn field_of(e: ScenarioError) -> String {
    match e {
        ScenarioError::Field(f) => f.path,
        ScenarioError::Parse { path, message } => format!("parse {path}: {message}"),
        ScenarioError::Io(m) => m,
        other => other.to_string(),
    }
}

fn term(kind: &str, x: Value, k: i64) -> Value {
    let mut t = toml::Table::new();
    t.insert("kind".into(), Value::String(kind.into()));
    t.insert("x".into(), x);
    t.insert("k".into(), Value::Integer(k));
    Value::Table(t)
}

#[test]
fn invalid_backstepping_scenarios_name_the_field() {
    let s = |x: &str| Some(Value::String(x.into()));
    let doc: toml::Table = example_text().parse().unwrap();
    let mut state_terms = doc["plant"]["regressor"].as_array().unwrap().clone();
    state_terms[0] = term("power", Value::String("u".into()), 1);
    let mut short = doc["plant"]["input"]["regressor"]
        .as_array()
        .unwrap()
        .clone();
    short.pop();
    let cases: Vec<(Edits, &str, &str)> = vec![
        // u in the state-layer regressor φ(x)
        (
            vec![("plant.regressor", Some(Value::Array(state_terms)))],
            "plant.regressor[0].x",
            "[plant.input]",
        ),
        (vec![("plant.input", None)], "plant.input", "(43)"),
        (
            vec![("plant.input.regressor", Some(Value::Array(short)))],
            "plant.input.regressor",
            "p = 4",
        ),
        (
            vec![("controller.epsilon_u", None)],
            "controller.epsilon_u",
            "(51)",
        ),
        (
            vec![("controller.epsilon_u", v(-1.0))],
            "controller.epsilon_u",
            "> 0",
        ),
        (
            vec![("controller.d_3", v(2.0))],
            "controller.d_3",
            "d_3 < k",
        ),
        (
            vec![("controller.delta_phi_u3", None)],
            "controller.delta_phi_u3",
            "(44)",
        ),
        (
            vec![("controller.k_su", v(10.0))],
            "controller.k_su",
            "(55)",
        ),
        (
            vec![
                ("controller.partials", s("closed_form")),
                ("controller.h_bound", s("elementwise")),
                ("controller.h_given", None),
            ],
            "controller.partials",
            "h_bound",
        ),
        (
            vec![
                ("controller.h_bound", s("elementwise")),
                ("controller.h_given", None),
            ],
            "controller.alpha_s_xi_bound",
            "required",
        ),
        (
            vec![("controller.h_u_bound", s("given"))],
            "controller.h_u_given",
            "required",
        ),
        (
            vec![("plant.input.u0", v(f64::NAN))],
            "plant.input.u0",
            "finite",
        ),
        (
            vec![("controller.law", s("dcarc"))],
            "plant.input",
            "dcarc_backstepping",
        ),
    ];
    for (edits, field, rule) in cases {
        let e = edited(&edits).expect_err(&format!("{edits:?} must be refused"));
        let msg = e.to_string();
        assert_eq!(field_of(e), field, "{edits:?}: {msg}");
        assert!(msg.contains(rule), "{edits:?}: `{msg}` lacks `{rule}`");
    }
    // FilteredSquare references must give a continuous y_d^(n+1): order ≥ n + 2 = 4.
    let mut r = toml::Table::new();
    for (k, x) in [
        ("kind", s("filtered_square")),
        ("amplitude", v(0.2)),
        ("period", v(4.0)),
        ("omega", v(10.0)),
        ("order", Some(Value::Integer(3))),
    ] {
        r.insert(k.into(), x.unwrap());
    }
    let e = edited(&[("reference", Some(Value::Table(r.clone())))]).unwrap_err();
    assert_eq!(field_of(e), "reference.order");
    r.insert("order".into(), Value::Integer(4));
    edited(&[("reference", Some(Value::Table(r)))]).unwrap();
    // Backstepping keys on another law are refused.
    let e = edited(&[("controller.law", s("dcarc")), ("plant.input", None)]).unwrap_err();
    assert_eq!(field_of(e), "controller.epsilon_u");
}

#[test]
fn autodiff_partials_run_the_same_closed_loop() {
    // Constant h: AD partials equal the closed form, so the runs agree.
    let cf = edited(&[("simulation.t_end", v(1.0))]).unwrap();
    let ad = edited(&[
        ("simulation.t_end", v(1.0)),
        (
            "controller.partials",
            Some(Value::String("autodiff".into())),
        ),
    ])
    .unwrap();
    let (s1, r1, _) = run(&cf);
    let (s2, r2, _) = run(&ad);
    assert_ne!(
        s1.backstepping.unwrap().controller.method(),
        s2.backstepping.unwrap().controller.method()
    );
    let d = r1
        .e()
        .iter()
        .zip(r2.e())
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(d < 1e-9, "closed form vs AD runs differ by {d}");
}

#[test]
fn a_norm_h_run_through_phi_d_zero_does_not_fault() {
    // φ = [x_1, 0, 0, 0] with y_d = 0.5 sin(πt/2): φ_d(0) = 0 exactly. With
    // h_bound = "norm" the partials of α_s are computed by AD, where the plain
    // ‖φ_d‖ has the dual part 0/0 at φ_d = 0; the design uses the smooth
    // √(‖φ_d‖² + η²) instead (docs/theory.md §5, "A smooth h").
    let term = |kind: &str| {
        let mut t = toml::Table::new();
        t.insert("kind".into(), Value::String(kind.into()));
        t
    };
    let mut x1 = term("power");
    x1.insert("x".into(), Value::Integer(1));
    x1.insert("k".into(), Value::Integer(1));
    let regressor = Value::Array(vec![
        Value::Table(x1),
        Value::Table(term("zero")),
        Value::Table(term("zero")),
        Value::Table(term("zero")),
    ]);
    let scn = edited(&[
        ("plant.regressor", Some(regressor)),
        ("controller.h_bound", Some(Value::String("norm".into()))),
        ("controller.h_given", None),
        ("controller.alpha_s_xi_bound", v(30.0)),
        (
            "controller.delta_phi_value",
            Some(Value::Array(vec![Value::Float(1.0), Value::Float(0.0)])),
        ),
        ("simulation.t_end", v(2.5)),
    ])
    .unwrap_or_else(|e| panic!("{e}"));
    let (setup, rec, sum) = run(&scn);
    let r = &setup.backstepping.as_ref().unwrap().report;
    assert_eq!(r.partials, dcarc::backstepping::PartialsMethod::AutoDiff);
    assert_eq!(r.h_form, dcarc::HForm::SmoothNorm);
    assert_eq!(r.h_smoothing, dcarc::robust::H_SMOOTHING_ETA);
    assert_eq!(rec.t()[0], 0.0);
    let m = &sum.metrics;
    assert_eq!(m.faults, 0, "the law faulted");
    assert!(*rec.t().last().unwrap() == 2.5);
    let tol = 1e-6 * (1.0 + r.predicted_final_vst);
    assert!(
        m.envelope_max_excess <= tol,
        "V_st exceeded its envelope by {}",
        m.envelope_max_excess
    );
}
