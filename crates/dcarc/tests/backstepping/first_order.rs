//! The hand-computed step of a first-order plant with input dynamics (n = 1,
//! n_c = 0, static dimensions), faults, refusals, f32 against f64.

use dcarc::autodiff::backstepping_ad;
use dcarc::backstepping::{
    backstepping, BacksteppingInput, BacksteppingSpec, InputModel, PartialsMethod,
};
use dcarc::design::NormalFormSpec;
use dcarc::nalgebra::{Const, Vector2, U1, U2};
use dcarc::scalar::c;
use dcarc::{
    AdaptationRate, Compensator, DesignError, Fault, Gains, HBound, Model, ParamBox, Real,
    RegressorSource, RobustForm, Status,
};
use dcarc::{BacksteppingDesign, Param};

// ---------------------------------------------------------------------------
// Hand-computed step, n = 1, n_c = 0 (static dimensions).

/// φ(x) = [x, 1], φ_u(x,u) = [u, x], δ = 0.1, δ_u = 0.2.
#[derive(Debug)]
struct Tiny;
impl<T: Real> Model<T> for Tiny {
    fn num_params(&self) -> usize {
        2
    }
    fn regressor(&self, x: &[T], phi: &mut [T]) {
        phi[0] = x[0];
        phi[1] = T::one();
    }
    fn delta_bound(&self, _t: T, _x: &[T]) -> T {
        c(0.1)
    }
}
impl<T: Real> InputModel<T> for Tiny {
    fn input_regressor(&self, x: &[T], u: T, phi_u: &mut [T]) {
        phi_u[0] = u;
        phi_u[1] = x[0];
    }
    fn input_delta_bound(&self, _t: T, _x: &[T], _u: T) -> T {
        c(0.2)
    }
    fn regressor_rate(&self, _x_d: &[T], x_d_dot: &[T], phi_d_dot: &mut [T]) {
        phi_d_dot[0] = x_d_dot[0];
        phi_d_dot[1] = T::zero();
    }
}

fn tiny_spec<T: Real>(k_su: Option<T>) -> BacksteppingSpec<'static, T, U2, Const<0>, Const<0>> {
    BacksteppingSpec {
        alpha: NormalFormSpec {
            source: RegressorSource::Desired,
            theta_box: ParamBox::new(
                Vector2::new(-T::one(), -T::one()),
                Vector2::new(T::one(), T::one()),
            )
            .unwrap(),
            gamma: AdaptationRate::new(Vector2::new(T::one(), c(0.1))).unwrap(),
            gains: Gains {
                k: T::one(),
                epsilon: c(0.5),
                k_s1: Some(c(2.0)),
                robust: RobustForm::Quadratic,
                h_bound: HBound::Given(c(3.0)),
            },
            l_bar: &[],
            compensator: Compensator::none(Const::<0>),
            q_xi: None,
            k_q: None,
            delta_phi: &[],
        },
        epsilon_u: c(10.0),
        k_su,
        robust_u: RobustForm::Quadratic,
        h_u_bound: HBound::Elementwise,
        delta_phi_u3: T::zero(),
        delta_phi_u4: T::zero(),
        d_1: Some(T::one()),
        d_2: None,
        d_3: None,
        alpha_s_xi_bound: None,
    }
}

fn tiny_spec_f64(k_su: Option<f64>) -> BacksteppingSpec<'static, f64, U2, Const<0>, Const<0>> {
    let mut s = tiny_spec::<f64>(k_su);
    s.alpha.delta_phi = &[0.0];
    s
}

#[test]
fn hand_computed_first_order_step() {
    let BacksteppingDesign {
        controller: ctrl,
        report: r,
        ..
    } = backstepping(Tiny, tiny_spec_f64(Some(3.0)), U1, Const::<0>).unwrap();
    // α layer (34) with δ_φ = 0: k_s1 ≥ k = 1; given 2.
    assert!((r.alpha_layer.k_s1 - 2.0).abs() < 1e-15);
    // |∂α_s/∂ξ| = |−k_s1 − h²/(4ε)| = |−2 − 9/2| = 6.5 (quadratic, constant h)
    assert!((r.alpha_s_xi_bound - 6.5).abs() < 1e-12);
    // (55) with δ_φu3 = δ_φu4 = 0, δ_ξ = δ_xξ = 0, n_x = 0: k_su ≥ d_1 = 1
    assert!((r.k_su_required - 1.0).abs() < 1e-12);
    // (56): λ_V = min(2(k − d_3), 2d_1) = min(2·0.5, 2) = 1; ε_V = 0.5 + 10
    assert!((r.lambda_v - 1.0).abs() < 1e-12);
    assert!((r.epsilon_v - 10.5).abs() < 1e-12);
    assert!((r.predicted_final_vst - 10.5).abs() < 1e-12);
    assert_eq!(r.partials, PartialsMethod::ClosedForm);
    assert!(r.conditions.all_hold() && r.all_conditions().count() > r.conditions.as_slice().len());

    // x = 0.5, u = 0.3, θ̂ = [0.2, −0.4], y_d = [0.1, 0.2, 0.4].
    let mut st = ctrl.initial_state(&[0.2, -0.4], &[0.5], &[0.1]).unwrap();
    let mut out = ctrl.new_output();
    let input = BacksteppingInput {
        t: 0.0,
        x: &[0.5],
        u: 0.3,
        y_d: &[0.1, 0.2, 0.4],
        phi_d: None,
        phi_d_dot: None,
    };
    ctrl.evaluate(&st, &input, &mut out);
    assert_eq!(out.status, Status::Ok);
    let close = |a: f64, b: f64| (a - b).abs() < 1e-10;
    // ξ = e = 0.4; φ_d = [0.1, 1]; α_f = ẏ_d − φ_dᵀθ̂ = 0.2 − (0.02 − 0.4) = 0.58
    assert!(close(out.xi, 0.4) && close(out.u_d, 0.58));
    // α_s1 = −2·0.4 = −0.8; α_s2 = −9·0.4/2 = −1.8; α = −2.02; z_u = 0.3 + 2.02 = 2.32
    assert!(close(out.alpha_layer.alpha_s1, -0.8) && close(out.alpha_layer.alpha_s2, -1.8));
    assert!(close(out.alpha, -2.02) && close(out.z_u, 2.32));
    // φ̇_d = [ẏ_d, 0] = [0.2, 0]; ∂α_f/∂t = ÿ_d − φ̇_dᵀθ̂ = 0.4 − 0.04 = 0.36
    assert!(close(out.d_alpha_f_dt, 0.36));
    // φ_ud = [u_d, x_d] = [0.58, 0.1]; v_f = 0.36 − (0.116 − 0.04) = 0.284
    assert!(close(out.phi_ud[0], 0.58) && close(out.phi_ud[1], 0.1));
    assert!(close(out.v_f, 0.284));
    // ∂α_s/∂ξ = −6.5, ∂α_s/∂t = 0
    assert!(close(out.partials.d_xi, -6.5) && out.partials.d_t == 0.0);
    // known ξ̇ = z_u − k_s1 ξ + α_s2 = 2.32 − 0.8 − 1.8 = −0.28
    assert!(close(out.xi_dot_known, -0.28));
    // v_s1 = −3·2.32 − 0.4 + (−6.5)(−0.28) = −6.96 − 0.4 + 1.82 = −5.54
    assert!(close(out.v_s1, -5.54));
    // ϕ_u = φ_ud + 6.5 φ_d = [0.58 + 0.65, 0.1 + 6.5] = [1.23, 6.6]
    assert!(close(out.varphi_u[0], 1.23) && close(out.varphi_u[1], 6.6));
    // h_u = 2·1.23 + 2·6.6 + δ_u + 6.5·δ = 2.46 + 13.2 + 0.2 + 0.65 = 16.51
    assert!(close(out.h_u, 16.51));
    // v_s2 = −h_u² z_u/(4ε_u) = −272.5801·2.32/40 = −15.8096458
    assert!(close(out.v_s2, -15.8096458));
    // τ = φ_d ξ + ϕ_u z_u = [0.04 + 2.8536, 0.4 + 15.312] = [2.8936, 15.712]
    assert!(close(out.tau[0], 2.8936) && close(out.tau[1], 15.712));
    // Γτ = [2.8936, 1.5712] (interior); v_s3 = −(0.1·2.8936 + 1.5712) = −1.86056
    assert!(close(out.theta_hat_dot[1], 1.5712) && close(out.v_s3, -1.86056));
    // v = 0.284 − 5.54 − 15.8096458 − 1.86056 = −22.9262058
    assert!(close(out.v, -22.9262058));

    // Sampled step, T_s = 0.5: θ̂ + T_sΓτ = [1.6468, 0.3856] → clamp [1, 0.3856];
    // v_s3 = −φ_dᵀ[0.8, 0.7856]/0.5 = −(0.16 + 1.5712) = −1.7312; v = −21.0656458 − 1.7312
    let v = ctrl.step(&mut st, &input, 0.5, &mut out);
    assert!(close(out.v_s3, -1.7312) && close(v, -22.7968458));
    assert!(close(st.theta_hat[0], 1.0) && close(st.theta_hat[1], 0.3856));
    assert!(close(st.last_v, -22.7968458));
}

#[test]
fn faults_hold_last_v_and_leave_state_untouched() {
    let BacksteppingDesign {
        controller: ctrl, ..
    } = backstepping(Tiny, tiny_spec_f64(Some(3.0)), U1, Const::<0>).unwrap();
    let mut st = ctrl.initial_state(&[0.2, -0.4], &[0.5], &[0.1]).unwrap();
    let mut out = ctrl.new_output();
    let good = BacksteppingInput {
        t: 0.0,
        x: &[0.5],
        u: 0.3,
        y_d: &[0.1, 0.2, 0.4],
        phi_d: None,
        phi_d_dot: None,
    };
    let v0 = ctrl.step(&mut st, &good, 1e-3, &mut out);
    let before = st.clone();
    for (bad, fault) in [
        (
            BacksteppingInput {
                u: f64::NAN,
                ..good
            },
            Fault::NonFiniteMeasurement,
        ),
        (
            BacksteppingInput {
                y_d: &[0.1, 0.2, f64::INFINITY],
                ..good
            },
            Fault::NonFiniteReference,
        ),
        (
            BacksteppingInput {
                y_d: &[0.1, 0.2],
                ..good
            },
            Fault::BadInputLength,
        ),
        (
            BacksteppingInput {
                phi_d_dot: Some(&[f64::NAN, 0.0]),
                ..good
            },
            Fault::NonFiniteRegressor,
        ),
    ] {
        let v = ctrl.step(&mut st, &bad, 1e-3, &mut out);
        assert_eq!(out.status, Status::Fault(fault));
        assert_eq!(v, v0);
        assert_eq!(st.theta_hat, before.theta_hat);
        assert_eq!(st.last_v, before.last_v);
    }
    assert_eq!(st.faults, 4);
}

#[test]
fn refusals_name_the_condition_with_both_numbers() {
    // The Tiny plant honestly bounded: φ̃ᵀθ = θ_1 e ⇒ δ_φ = θ̄_1 = 1, so δ_ξ = 1 and
    // k_s1 ≥ k + 1 = 2 holds. φ̃_uᵀθ = θ_1(u − u_d) + θ_2 e, u − u_d = z_u + α_s,
    // α_s = −6.5ξ ⇒ |φ̃_uᵀθ| ≤ |z_u| + 7.5|ξ|: δ_φu3 = 7.5, δ_φu4 = 1.
    // (55): k_su ≥ d_1 + 1 + (7.5 + 6.5·1)²/(4·0.5) = 1 + 1 + 98 = 100.
    let mut spec = tiny_spec_f64(Some(3.0));
    spec.alpha.delta_phi = &[1.0];
    spec.delta_phi_u3 = 7.5;
    spec.delta_phi_u4 = 1.0;
    match backstepping(Tiny, spec.clone(), U1, Const::<0>) {
        Err(DesignError::Condition {
            param: Param::KSu,
            name,
            lhs,
            rhs,
        }) => {
            assert!(name.starts_with("(55) k_su"), "{name}");
            assert_eq!(lhs, 3.0);
            assert!((rhs - 100.0).abs() < 1e-9, "rhs = {rhs}");
        }
        other => panic!("expected the (55) refusal, got {other:?}"),
    }
    // The minimal k_su passes and is reported.
    spec.k_su = None;
    let BacksteppingDesign { report: r, .. } =
        backstepping(Tiny, spec.clone(), U1, Const::<0>).unwrap();
    assert!((r.k_su - 100.0).abs() < 1e-9);

    // d_3 must be < k.
    let mut s2 = spec.clone();
    s2.d_3 = Some(1.0);
    assert!(matches!(
        backstepping(Tiny, s2, U1, Const::<0>),
        Err(DesignError::Condition { param: Param::D3, name: "(55) d_3 < k", lhs, rhs }) if lhs == 1.0 && rhs == 1.0
    ));
    // Closed form needs a constant h.
    let mut s3 = spec.clone();
    s3.alpha.gains.h_bound = HBound::Elementwise;
    assert!(matches!(
        backstepping(Tiny, s3.clone(), U1, Const::<0>),
        Err(DesignError::InvalidValue { .. })
    ));
    // AD accepts it, but then needs the |∂α_s/∂ξ| bound for (55).
    assert!(matches!(
        backstepping_ad(Tiny, s3.clone(), U1, Const::<0>),
        Err(DesignError::InvalidValue {
            name: "alpha_s_xi_bound",
            ..
        })
    ));
    s3.alpha_s_xi_bound = Some(8.0);
    let BacksteppingDesign { report: r, .. } = backstepping_ad(Tiny, s3, U1, Const::<0>).unwrap();
    assert_eq!(r.partials, PartialsMethod::AutoDiff);
    // ARC source is not the §5 law.
    let mut s4 = spec;
    s4.alpha.source = RegressorSource::Measured;
    assert!(backstepping(Tiny, s4, U1, Const::<0>).is_err());
}

#[test]
fn f32_and_f64_agree_on_a_step() {
    let mut s32 = tiny_spec::<f32>(Some(3.0));
    s32.alpha.delta_phi = &[0.0];
    let BacksteppingDesign {
        controller: c32, ..
    } = backstepping(Tiny, s32, U1, Const::<0>).unwrap();
    let BacksteppingDesign {
        controller: c64, ..
    } = backstepping(Tiny, tiny_spec_f64(Some(3.0)), U1, Const::<0>).unwrap();
    let mut st32 = c32.initial_state(&[0.2, -0.4], &[0.5], &[0.1]).unwrap();
    let mut st64 = c64.initial_state(&[0.2, -0.4], &[0.5], &[0.1]).unwrap();
    let (mut o32, mut o64) = (c32.new_output(), c64.new_output());
    for k in 0..50 {
        let t = k as f64 * 1e-2;
        let x = 0.5 + 0.1 * t;
        let yd = [0.1 * t.cos(), -0.1 * t.sin(), -0.1 * t.cos()];
        let in64 = BacksteppingInput {
            t,
            x: &[x],
            u: 0.3,
            y_d: &yd,
            phi_d: None,
            phi_d_dot: None,
        };
        let yd32 = yd.map(|v| v as f32);
        let in32 = BacksteppingInput {
            t: t as f32,
            x: &[x as f32],
            u: 0.3f32,
            y_d: &yd32,
            phi_d: None,
            phi_d_dot: None,
        };
        let v64 = c64.step(&mut st64, &in64, 1e-2, &mut o64);
        let v32 = c32.step(&mut st32, &in32, 1e-2, &mut o32);
        assert!(
            ((v32 as f64) - v64).abs() < 1e-4 * (1.0 + v64.abs()),
            "k={k}: {v32} vs {v64}"
        );
    }
    // The AD path in f32 too.
    let mut s = tiny_spec::<f32>(Some(3.0));
    s.alpha.delta_phi = &[0.0];
    let BacksteppingDesign {
        controller: a32, ..
    } = backstepping_ad(Tiny, s, U1, Const::<0>).unwrap();
    let st = a32.initial_state(&[0.2, -0.4], &[0.5], &[0.1]).unwrap();
    let mut o = a32.new_output();
    let inp = BacksteppingInput {
        t: 0.0f32,
        x: &[0.5f32],
        u: 0.3,
        y_d: &[0.1, 0.2, 0.4],
        phi_d: None,
        phi_d_dot: None,
    };
    a32.evaluate(&st, &inp, &mut o);
    assert!((o.v + 22.926_206).abs() < 1e-3, "{}", o.v);
}
