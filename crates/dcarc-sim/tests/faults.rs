//! Faults at simulation level: a run that diverges stops with
//! `SimError::Diverged` naming the time, the state and the bound, and the
//! rows recorded before the stop are complete and finite — in both modes,
//! for a tiny `divergence_bound` and for a plant that really runs away
//! (an unstable plant behind an actuator too weak for it).

use dcarc_sim::siso::Scenario;
use dcarc_sim::siso::{simulate, Recording, Setup};
use dcarc_sim::SimError;
use std::path::PathBuf;

fn example_text(name: &str) -> String {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples")
        .join(name);
    std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// `text` with `line` added at the end of its `[simulation]` table (the
/// examples keep `[simulation]` before `[sensor]` or at the end).
fn with_simulation_line(text: &str, line: &str) -> String {
    let start = text.find("[simulation]").expect("has [simulation]");
    let end = text[start..]
        .find("\n[")
        .map_or(text.len(), |i| start + i + 1);
    let mut s = String::new();
    s.push_str(text[..end].trim_end());
    s.push('\n');
    s.push_str(line);
    s.push_str("\n\n");
    s.push_str(&text[end..]);
    s
}

/// Every recorded row is complete (every column has a value) and finite.
fn assert_rows_complete_and_finite(rec: &Recording) -> usize {
    let n = rec.t().len();
    let cols: [(&str, &[f64]); 13] = [
        ("t", rec.t()),
        ("y_d", rec.y_d()),
        ("y", rec.y()),
        ("e", rec.e()),
        ("u", rec.u()),
        ("alpha_f", rec.alpha_f()),
        ("alpha_s1", rec.alpha_s1()),
        ("alpha_s2", rec.alpha_s2()),
        ("xi", rec.xi()),
        ("h", rec.h()),
        ("k_s1", rec.k_s1()),
        ("v", rec.v()),
        ("v_envelope", rec.v_envelope()),
    ];
    for (name, col) in cols {
        assert_eq!(col.len(), n, "column {name} incomplete");
        assert!(
            col.iter().all(|v| v.is_finite()),
            "column {name} non-finite"
        );
    }
    for (i, col) in rec.theta_hats().enumerate() {
        assert_eq!(col.len(), n, "theta_hat{} incomplete", i + 1);
        assert!(col.iter().all(|v| v.is_finite()));
    }
    assert!(
        rec.t().windows(2).all(|w| w[0] < w[1]),
        "time not increasing"
    );
    n
}

fn run(
    text: &str,
) -> (
    Result<dcarc_sim::siso::RunSummary, SimError>,
    Recording,
    Setup,
) {
    let scn = Scenario::from_toml_str(text).unwrap_or_else(|e| panic!("{e}"));
    let setup = Setup::new(&scn).unwrap_or_else(|e| panic!("{e}"));
    let mut rec = Recording::default();
    let r = simulate(&setup, &mut rec);
    (r, rec, setup)
}

/// A reference of amplitude up to 1.3 against a bound of 0.5: the run must
/// stop at the first sample / output instant where |x| > 0.5.
#[test]
fn a_tiny_divergence_bound_stops_the_run_with_time_and_state() {
    for name in ["first_order_dcarc_sampled.toml", "first_order_dcarc.toml"] {
        let text = with_simulation_line(&example_text(name), "divergence_bound = 0.5");
        let (r, rec, setup) = run(&text);
        let Err(SimError::Diverged { t, state, bound }) = r else {
            panic!("{name}: expected Diverged, got {r:?}");
        };
        assert_eq!(bound, 0.5);
        assert!(t > 0.0 && t < setup.plan.horizon.t_end, "{name}: t = {t}");
        assert_eq!(state.len(), setup.plan.plant.order);
        assert!(state.iter().all(|v| v.is_finite()));
        assert!(state.iter().any(|v| v.abs() > 0.5), "{name}: {state:?}");
        let msg = SimError::Diverged {
            t,
            state: state.clone(),
            bound,
        }
        .to_string();
        assert!(
            msg.contains(&format!("t = {t}")) && msg.contains("0.5"),
            "{msg}"
        );
        // The rows before the stop: complete, finite, strictly before t, and
        // inside the bound (each was checked before it was logged).
        let rows = assert_rows_complete_and_finite(&rec);
        assert!(rows > 10, "{name}: only {rows} rows");
        assert!(
            rec.t().iter().all(|&tr| tr < t),
            "{name}: a row at or after t"
        );
        assert!(rec.y().iter().all(|y| y.abs() <= 0.5), "{name}");
        // The last recorded row is one output interval (or less) before t.
        let dt = setup.plan.horizon.output_interval;
        assert!(t - rec.t()[rows - 1] <= dt + 1e-12, "{name}");
    }
}

/// `ẋ = θ x + u`, θ ∈ (2, 6), true θ = 5, `|u| ≤ 1`, x(0) = 1: no input in
/// the limits can hold the state, which grows like e^{5t} past the default
/// bound 1e6 (at t ≈ 2.8 s). The design itself is valid (the limits are
/// outside the design conditions).
fn runaway(mode: &str) -> String {
    let sim = match mode {
        "sampled" => {
            "mode = \"sampled\"\nsample_period = 0.001\nt_end = 10.0\noutput_interval = 0.01"
        }
        _ => "mode = \"continuous\"\nintegrator = \"dopri5\"\nt_end = 10.0\noutput_interval = 0.01",
    };
    format!(
        r#"name = "runaway_{mode}"
[plant]
order = 1
regressor = [{{ kind = "power", k = 1 }}]
theta = [5.0]
theta_min = [2.0]
theta_max = [6.0]
x0 = [1.0]
[reference]
kind = "constant"
value = 0.0
[controller]
law = "dcarc"
k = 2.0
epsilon = 0.1
gamma = [10.0]
delta_phi = "catalogue"
u_limits = [-1.0, 1.0]
[simulation]
{sim}
"#
    )
}

#[test]
fn a_plant_that_runs_away_behind_saturation_stops_as_diverged() {
    for mode in ["sampled", "continuous"] {
        let (r, rec, _) = run(&runaway(mode));
        let Err(SimError::Diverged { t, state, bound }) = r else {
            panic!("{mode}: expected Diverged, got {r:?}");
        };
        assert_eq!(bound, 1e6, "the default bound");
        // x(t) ≥ (1 − 1/5) e^{5t} + 1/5 with |u| ≤ 1: beyond 1e6 from t ≈ 2.81 s.
        assert!((2.0..3.5).contains(&t), "{mode}: t = {t}");
        assert!(state[0] > 1e6 && state[0].is_finite(), "{mode}: {state:?}");
        let rows = assert_rows_complete_and_finite(&rec);
        assert!(rows >= 200, "{mode}: {rows} rows");
        assert!(rec.y().iter().all(|y| y.abs() <= 1e6));
        // θ̂ stayed in its box all along, and u at its limit at the end.
        for col in rec.theta_hats() {
            assert!(col.iter().all(|v| (2.0..=6.0).contains(v)));
        }
        assert_eq!(*rec.u().last().unwrap(), -1.0, "{mode}: saturated at u_min");
    }
}
