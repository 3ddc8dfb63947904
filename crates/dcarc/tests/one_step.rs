//! Hand-computed one-step values of the first-order ARC (6)–(8) and DCARC
//! (11)–(12) laws, the discrete adaptation update, and fault handling.

use dcarc::nalgebra::{Const, Vector2, U1};
use dcarc::FirstOrderDesign;
use dcarc::{
    design, AdaptationRate, DeltaPhi, Fault, FaultInput, Gains, HBound, Model, ParamBox,
    RegressorSource, RobustForm, Status, StepInput,
};

/// φ(x) = [1, x], δ = 0.1.
#[derive(Clone)]
struct Lin;
impl Model<f64> for Lin {
    fn num_params(&self) -> usize {
        2
    }
    fn regressor(&self, x: &[f64], phi: &mut [f64]) {
        phi[0] = 1.0;
        phi[1] = x[0];
    }
    fn delta_bound(&self, _t: f64, _x: &[f64]) -> f64 {
        0.1
    }
    fn delta_phi(&self, _x: &[f64], _x_d: &[f64]) -> Option<f64> {
        Some(0.25)
    }
}

type Ctrl = dcarc::Controller<f64, Lin, U1, Const<2>, Const<0>>;

/// Box [−1, 1] × [−2, 2] (θ_M = [2, 4], θ̄ = [1, 2]), Γ = diag(10, 10), k = 2, ε = 0.1.
fn ctrl(source: RegressorSource, delta_phi: DeltaPhi<f64>, robust: RobustForm) -> Ctrl {
    let spec = design::FirstOrderSpec {
        source,
        theta_box: ParamBox::new(Vector2::new(-1.0, -2.0), Vector2::new(1.0, 2.0)).unwrap(),
        gamma: AdaptationRate::new(Vector2::new(10.0, 10.0)).unwrap(),
        gains: Gains {
            k: 2.0,
            epsilon: 0.1,
            k_s1: None,
            robust,
            h_bound: HBound::Elementwise,
        },
        delta_phi,
    };
    design::first_order(Lin, spec).unwrap().controller
}

// Common step: x = 0.5, y_d = 0.2, ẏ_d = 1.0 ⇒ z = 0.3; θ̂ = [0.5, −1].
const X: [f64; 1] = [0.5];
const YD: [f64; 2] = [0.2, 1.0];

fn input() -> StepInput<'static, f64> {
    StepInput {
        t: 0.0,
        x: &X,
        y_d: &YD,
        phi_d: None,
    }
}

#[test]
fn dcarc_quadratic_constant_delta_phi() {
    let c = ctrl(
        RegressorSource::Desired,
        DeltaPhi::Constant(0.5),
        RobustForm::Quadratic,
    );
    let mut st = c.initial_state(&[0.5, -1.0], &X, &YD).unwrap();
    let mut out = c.new_output();
    c.evaluate(&st, &input(), &mut out);
    // φ_d = [1, 0.2]; α_f = ẏ_d − φ_dᵀθ̂ = 1 − (0.5 − 0.2) = 0.7
    assert!((out.alpha_f - 0.7).abs() < 1e-12);
    // k_s1 = k + δ_φ = 2.5 ⇒ α_s1 = −2.5·0.3 = −0.75
    assert!((out.alpha_s1 + 0.75).abs() < 1e-12);
    // h = |1|·2 + |0.2|·4 + 0.1 = 2.9 ⇒ α_s2 = −h² z/(4ε) = −8.41·0.3/0.4 = −6.3075
    assert!((out.h - 2.9).abs() < 1e-12);
    assert!((out.alpha_s2 + 6.3075).abs() < 1e-12);
    // u = 0.7 − 0.75 − 6.3075 = −6.3575
    assert!((out.u + 6.3575).abs() < 1e-12);
    // τ = φ_d z = [0.3, 0.06]
    assert!((out.tau[0] - 0.3).abs() < 1e-12 && (out.tau[1] - 0.06).abs() < 1e-12);
    // θ̂ ← clamp(θ̂ + T_s Γ τ) with T_s = 0.01: [0.5 + 0.03, −1 + 0.006]
    c.advance(&mut st, &out, 0.01);
    assert!((st.theta_hat[0] - 0.53).abs() < 1e-12);
    assert!((st.theta_hat[1] + 0.994).abs() < 1e-12);
    assert_eq!(st.last_u, out.u);
}

#[test]
fn arc_quadratic() {
    let c = ctrl(
        RegressorSource::Measured,
        DeltaPhi::Constant(0.5),
        RobustForm::Quadratic,
    );
    let st = c.initial_state(&[0.5, -1.0], &X, &YD).unwrap();
    let mut out = c.new_output();
    c.evaluate(&st, &input(), &mut out);
    // φ(x) = [1, 0.5]; α_f = 1 − (0.5 − 0.5) = 1.0
    assert!((out.alpha_f - 1.0).abs() < 1e-12);
    // ARC has no φ̃ term: k_s1 = k = 2 ⇒ α_s1 = −0.6 (δ_φ is ignored)
    assert!((out.alpha_s1 + 0.6).abs() < 1e-12);
    // h = 2 + 0.5·4 + 0.1 = 4.1 ⇒ α_s2 = −16.81·0.3/0.4 = −12.6075
    assert!((out.alpha_s2 + 12.6075).abs() < 1e-12);
    assert!((out.u + 12.2075).abs() < 1e-12);
    // τ = φ(x) z = [0.3, 0.15]
    assert!((out.tau[1] - 0.15).abs() < 1e-12);
}

#[test]
fn dcarc_tanh_computed_delta_phi() {
    let c = ctrl(
        RegressorSource::Desired,
        DeltaPhi::Computed,
        RobustForm::Tanh,
    );
    let st = c.initial_state(&[0.5, -1.0], &X, &YD).unwrap();
    let mut out = c.new_output();
    c.evaluate(&st, &input(), &mut out);
    // φ(x) − φ_d = [0, 0.3], θ̄ = [1, 2] ⇒ Σ|φ̃_i|θ̄_i = 0.6, δ_φ = 0.6/0.3 = 2
    assert!((out.delta_phi - 2.0).abs() < 1e-12);
    // α_s1 = −k z − δ_φ z = −0.6 − 0.6 = −1.2
    assert!((out.alpha_s1 + 1.2).abs() < 1e-12);
    // α_s2 = −h tanh(0.2785 h z/ε) = −2.9 tanh(0.2785·2.9·0.3/0.1) = −2.9 tanh(2.42295)
    //      = −2.9 · 0.9844015… = −2.8547644…
    assert!((out.alpha_s2 + 2.9 * 2.42295f64.tanh()).abs() < 1e-12);
    assert!((out.alpha_s2 + 2.8547644).abs() < 1e-6);
}

#[test]
fn dcarc_model_delta_phi_and_table() {
    let c = ctrl(
        RegressorSource::Desired,
        DeltaPhi::Model,
        RobustForm::Quadratic,
    );
    let st = c.initial_state(&[0.5, -1.0], &X, &YD).unwrap();
    let mut out = c.new_output();
    // A tabulated φ_d that differs from φ(x_d) proves the table is what is used.
    let table = [1.0, 0.4];
    c.evaluate(
        &st,
        &StepInput {
            phi_d: Some(&table),
            ..input()
        },
        &mut out,
    );
    // α_f = 1 − (0.5 − 0.4) = 0.9; model δ_φ = 0.25 ⇒ α_s1 = −(2 + 0.25)·0.3 = −0.675
    assert!((out.alpha_f - 0.9).abs() < 1e-12);
    assert!((out.alpha_s1 + 0.675).abs() < 1e-12);
}

#[test]
fn projection_holds_a_face() {
    let c = ctrl(
        RegressorSource::Desired,
        DeltaPhi::Constant(0.0),
        RobustForm::Quadratic,
    );
    // θ̂_1 on its upper face; τ_1 = 0.3 > 0 pushes outward.
    let mut st = c.initial_state(&[1.0, 0.0], &X, &YD).unwrap();
    let mut out = c.new_output();
    c.evaluate(&st, &input(), &mut out);
    assert_eq!(out.theta_hat_dot[0], 0.0); // Proj zeroes the outward rate (4)
    assert!((out.theta_hat_dot[1] - 10.0 * 0.06).abs() < 1e-12);
    c.advance(&mut st, &out, 1.0);
    assert_eq!(st.theta_hat[0], 1.0);
}

#[test]
fn nan_measurement_faults_and_leaves_state_untouched() {
    let c = ctrl(
        RegressorSource::Desired,
        DeltaPhi::Computed,
        RobustForm::Tanh,
    );
    let mut st = c.initial_state(&[0.5, -1.0], &X, &YD).unwrap();
    let mut out = c.new_output();
    let u_ok = c.step(&mut st, &input(), 1e-3, &mut out);
    let before = st.clone();
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let u = c.step(
            &mut st,
            &StepInput {
                x: &[bad],
                ..input()
            },
            1e-3,
            &mut out,
        );
        assert_eq!(out.status, Status::Fault(Fault::NonFiniteMeasurement));
        assert_eq!(u, u_ok, "holds the last valid u");
        assert_eq!(st.theta_hat, before.theta_hat);
        assert_eq!(st.x_c, before.x_c);
        assert!(out.theta_hat_dot.iter().all(|v| *v == 0.0));
    }
    assert_eq!(st.faults, 3);
    // A NaN reference derivative and a wrong-length slice are faults too.
    c.step(
        &mut st,
        &StepInput {
            y_d: &[0.2, f64::NAN],
            ..input()
        },
        1e-3,
        &mut out,
    );
    assert_eq!(out.status, Status::Fault(Fault::NonFiniteReference));
    c.step(
        &mut st,
        &StepInput {
            x: &[0.1, 0.2],
            ..input()
        },
        1e-3,
        &mut out,
    );
    assert_eq!(out.status, Status::Fault(Fault::BadInputLength));
    c.step(
        &mut st,
        &StepInput {
            phi_d: Some(&[1.0, f64::NAN]),
            ..input()
        },
        1e-3,
        &mut out,
    );
    assert_eq!(out.status, Status::Fault(Fault::NonFiniteRegressor));
    assert_eq!(st.theta_hat, before.theta_hat);
    // It resumes normally on the next valid sample.
    c.step(&mut st, &input(), 1e-3, &mut out);
    assert_eq!(out.status, Status::Ok);
    assert_ne!(st.theta_hat, before.theta_hat);
}

#[test]
fn fault_value_policy_and_saturation() {
    let c = ctrl(
        RegressorSource::Desired,
        DeltaPhi::Constant(0.5),
        RobustForm::Quadratic,
    )
    .with_fault_input(FaultInput::Value(-0.25))
    .with_input_limits(Some((-5.0, 5.0)))
    .unwrap();
    let mut st = c.initial_state(&[0.5, -1.0], &X, &YD).unwrap();
    let mut out = c.new_output();
    assert_eq!(
        c.step(
            &mut st,
            &StepInput {
                x: &[f64::NAN],
                ..input()
            },
            1e-3,
            &mut out
        ),
        -0.25
    );
    // Unsaturated law output is −6.3575 (see above) ⇒ clipped to −5, adaptation still runs.
    let u = c.step(&mut st, &input(), 0.01, &mut out);
    assert_eq!(u, -5.0);
    assert_eq!(out.status, Status::Saturated);
    assert!((out.alpha + 6.3575).abs() < 1e-12);
    assert!((st.theta_hat[0] - 0.53).abs() < 1e-12);
    assert!(c.clone().with_input_limits(Some((1.0, 1.0))).is_err());
}

#[test]
fn design_refusals_name_the_condition() {
    let base = |g: Gains<f64>, dp: DeltaPhi<f64>| {
        let spec = design::FirstOrderSpec {
            source: RegressorSource::Desired,
            theta_box: ParamBox::new(Vector2::new(-1.0, -2.0), Vector2::new(1.0, 2.0)).unwrap(),
            gamma: AdaptationRate::new(Vector2::new(10.0, 10.0)).unwrap(),
            gains: g,
            delta_phi: dp,
        };
        design::first_order(Lin, spec)
            .map(|_| ())
            .unwrap_err()
            .to_string()
    };
    let g = Gains::new(2.0, 0.1);
    assert!(base(Gains { epsilon: 0.0, ..g }, DeltaPhi::Computed)
        .contains("epsilon = 0: must be finite and > 0"));
    assert!(
        base(Gains { k: -1.0, ..g }, DeltaPhi::Computed).contains("k = -1: must be finite and > 0")
    );
    let m = base(
        Gains {
            k_s1: Some(2.2),
            ..g
        },
        DeltaPhi::Constant(0.5),
    );
    assert!(
        m.contains("(12) k_s1 >= k + delta_phi")
            && m.contains("lhs = 2.2")
            && m.contains("rhs = 2.5"),
        "{m}"
    );
    assert!(base(g, DeltaPhi::Constant(-1.0)).contains("delta_phi = -1"));
    assert!(base(
        Gains {
            h_bound: HBound::Given(f64::NAN),
            ..g
        },
        DeltaPhi::Computed
    )
    .contains("h = NaN"));
}

#[test]
fn report_predicts_theorem_bounds() {
    let spec = design::FirstOrderSpec {
        source: RegressorSource::Measured,
        theta_box: ParamBox::new(Vector2::new(-1.0, -2.0), Vector2::new(1.0, 2.0)).unwrap(),
        gamma: AdaptationRate::new(Vector2::new(10.0, 10.0)).unwrap(),
        gains: Gains::new(4.0, 0.01),
        delta_phi: DeltaPhi::Computed,
    };
    let FirstOrderDesign { report: r, .. } = design::first_order(Lin, spec).unwrap();
    assert_eq!(r.lambda_v, 8.0); // λ_V = 2k
    assert!((r.predicted_final_e1 - 0.05).abs() < 1e-15); // √(0.01/4)
                                                          // The envelope in V = ½z² units equals Theorem 1's z² bound halved:
                                                          // z0 = 1, t = 0.1: e^{−0.8}·1 + (0.01/4)(1 − e^{−0.8}) = 0.449329 + 0.001377 = 0.450706
    let z2 = 2.0 * r.vs_envelope(0.5, 0.1);
    assert!((z2 - ((-0.8f64).exp() + 0.0025 * (1.0 - (-0.8f64).exp()))).abs() < 1e-15);
    assert!(r.conditions.all_hold());
}

#[test]
fn plain_adaptive_control_baseline() {
    // AC: certainty equivalence with the state regressor, no u_s2, no projection.
    let c = ctrl(
        RegressorSource::Measured,
        DeltaPhi::Constant(0.5),
        RobustForm::Off,
    )
    .without_projection();
    let mut st = c.initial_state(&[1.0, -1.0], &X, &YD).unwrap();
    let mut out = c.new_output();
    c.evaluate(&st, &input(), &mut out);
    // φ(x) = [1, 0.5]; α_f = 1 − (1 − 0.5) = 0.5; α_s1 = −k z = −0.6; α_s2 = 0 ⇒ u = −0.1
    assert!((out.alpha_f - 0.5).abs() < 1e-12);
    assert_eq!(out.alpha_s2, 0.0);
    assert!((out.u + 0.1).abs() < 1e-12);
    // Without projection θ̂_1 leaves the box: 1 + 0.01·10·0.3 = 1.03 > θ_max,1 = 1.
    assert_eq!(out.theta_hat_dot[0], 3.0);
    c.advance(&mut st, &out, 0.01);
    assert!((st.theta_hat[0] - 1.03).abs() < 1e-12);
    assert!(!c.theta_box().contains(st.theta_hat.as_slice()));
}

#[test]
fn fused_step_equals_evaluate_then_advance() {
    // The same state trajectory computed two ways; θ̂ is driven onto a face
    // of the box so that the clamp is exercised.
    let c = ctrl(
        RegressorSource::Desired,
        DeltaPhi::Computed,
        RobustForm::Tanh,
    );
    let mut a = c.initial_state(&[0.9, 1.9], &X, &YD).unwrap();
    let mut b = a.clone();
    let (mut oa, mut ob) = (c.new_output(), c.new_output());
    let mut x = 0.5;
    for k in 0..2000 {
        let t = k as f64 * 1e-3;
        let yd = [0.2 * t.sin(), 0.2 * t.cos()];
        let inp = StepInput {
            t,
            x: &[x],
            y_d: &yd,
            phi_d: None,
        };
        let ua = c.step(&mut a, &inp, 1e-3, &mut oa);
        c.evaluate(&b, &inp, &mut ob);
        c.advance(&mut b, &ob, 1e-3);
        assert_eq!(ua, ob.u, "step {k}");
        assert_eq!(a.theta_hat, b.theta_hat, "step {k}");
        // The fused step reports the realised discrete rate.
        // A constant load of 3 lies outside the box (θ_max,1 = 1): θ̂_1 is pinned at its face.
        x += 1e-3 * (3.0 + 0.8 * x + ua);
    }
    assert_eq!(a.theta_hat[0], 1.0, "the clamp was exercised");
}
