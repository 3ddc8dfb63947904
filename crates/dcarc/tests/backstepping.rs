//! DCARC backstepping with first-order input dynamics (docs/theory.md §5): a
//! hand-computed step, the partials of α_s (closed form vs AD vs central
//! differences), α̇ and the corrected ż_u (47) along a simulated trajectory,
//! Theorem 4 parts A and B in continuous time, refusals, faults, f32.

use dcarc::autodiff::{backstepping_ad, regressor_rate_ad, AdReal};
use dcarc::backstepping::{
    backstepping, lyapunov_value_st, AlphaSPartials, Backstepping, BacksteppingInput,
    BacksteppingOutput, BacksteppingReport, BacksteppingSpec, ClosedForm, InputModel,
    PartialsMethod,
};
use dcarc::design::{NormalFormSpec, XiSystem};
use dcarc::nalgebra::{Const, DMatrix, DVector, Dyn, Vector2, U1, U2};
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

// ---------------------------------------------------------------------------
// A motor-like n = 2 plant: position x_1, velocity x_2, torque u with its own
// uncertain dynamics, the same θ in both layers.
//   ẍ = θ_1 + θ_2 ẋ + θ_3 sin x + Δ + u,   u̇ = θ_1 sin x + θ_2 ẋ + θ_3 u + Δ_u + v

#[derive(Debug, Clone, Copy)]
struct Motor {
    /// δ(x) = d0 + d1 x_1².
    d0: f64,
    d1: f64,
    /// δ_u.
    du: f64,
}
impl<T: Real> Model<T> for Motor {
    fn num_params(&self) -> usize {
        3
    }
    fn regressor(&self, x: &[T], phi: &mut [T]) {
        phi[0] = T::one();
        phi[1] = x[1];
        phi[2] = x[0].sin();
    }
    fn delta_bound(&self, _t: T, x: &[T]) -> T {
        c::<T>(self.d0) + c::<T>(self.d1) * x[0] * x[0]
    }
}
impl<T: AdReal> InputModel<T> for Motor {
    fn input_regressor(&self, x: &[T], u: T, phi_u: &mut [T]) {
        phi_u[0] = x[0].sin();
        phi_u[1] = x[1];
        phi_u[2] = u;
    }
    fn input_delta_bound(&self, _t: T, _x: &[T], _u: T) -> T {
        c(self.du)
    }
    fn regressor_rate(&self, x_d: &[T], x_d_dot: &[T], phi_d_dot: &mut [T]) {
        // φ̇_d by forward-mode AD of the generic regressor above.
        regressor_rate_ad(self, x_d, x_d_dot, phi_d_dot);
    }
}

#[test]
fn regressor_rate_by_ad_equals_hand_derivative() {
    let m = Motor {
        d0: 0.1,
        d1: 0.0,
        du: 0.1,
    };
    let (x_d, x_d_dot) = ([0.7, -0.3], [-0.3, 1.9]);
    let mut r = [0.0; 3];
    InputModel::<f64>::regressor_rate(&m, &x_d, &x_d_dot, &mut r);
    // φ = [1, x_2, sin x_1] ⇒ φ̇_d = [0, ẍ_d, cos(x_d1) ẋ_d1]
    assert_eq!(r[0], 0.0);
    assert!((r[1] - 1.9).abs() < 1e-15);
    assert!((r[2] - 0.7f64.cos() * -0.3).abs() < 1e-15);
}

/// Everything a trial varies.
#[derive(Clone)]
struct Cfg {
    lo: [f64; 3],
    hi: [f64; 3],
    theta: [f64; 3],
    gamma: [f64; 3],
    k: f64,
    eps: f64,
    l_bar: [f64; 1],
    /// Integrator gain k_I (compensator A_c = 0, B_c = 1, C_c = k_I), or none.
    k_i: Option<f64>,
    robust: RobustForm,
    h_bound: HBound<f64>,
    eps_u: f64,
    robust_u: RobustForm,
    h_u_bound: HBound<f64>,
    delta_phi: [f64; 2],
    dphi_u3: f64,
    dphi_u4: f64,
    alpha_s_xi_bound: Option<f64>,
    k_su: Option<f64>,
    model: Motor,
    /// Δ = delta_amp sin(3t) (|Δ| ≤ d0), Δ_u = delta_u_amp cos(2t) (|Δ_u| ≤ du).
    delta_amp: f64,
    delta_u_amp: f64,
    /// y_d = ref_a sin(ref_w t).
    ref_a: f64,
    ref_w: f64,
}

impl Cfg {
    fn theta_bar(&self, i: usize) -> f64 {
        self.lo[i].abs().max(self.hi[i].abs())
    }
    fn nc(&self) -> usize {
        usize::from(self.k_i.is_some())
    }
    fn spec(&self) -> BacksteppingSpec<'_, f64, Dyn, Dyn, Dyn> {
        let compensator = match self.k_i {
            Some(ki) => Compensator {
                a: DMatrix::zeros(1, 1),
                b: DVector::from_element(1, 1.0),
                c: DVector::from_element(1, ki),
            },
            None => Compensator::none(Dyn(0)),
        };
        BacksteppingSpec {
            alpha: NormalFormSpec {
                source: RegressorSource::Desired,
                theta_box: ParamBox::new(
                    DVector::from_column_slice(&self.lo),
                    DVector::from_column_slice(&self.hi),
                )
                .unwrap(),
                gamma: AdaptationRate::new(DVector::from_column_slice(&self.gamma)).unwrap(),
                gains: Gains {
                    k: self.k,
                    epsilon: self.eps,
                    k_s1: None,
                    robust: self.robust,
                    h_bound: self.h_bound,
                },
                l_bar: &self.l_bar,
                compensator,
                q_xi: None,
                k_q: None,
                delta_phi: &self.delta_phi,
            },
            epsilon_u: self.eps_u,
            k_su: self.k_su,
            robust_u: self.robust_u,
            h_u_bound: self.h_u_bound,
            delta_phi_u3: self.dphi_u3,
            delta_phi_u4: self.dphi_u4,
            d_1: None,
            d_2: None,
            d_3: None,
            alpha_s_xi_bound: self.alpha_s_xi_bound,
        }
    }
    fn reference(&self, t: f64) -> [f64; 4] {
        let (a, w) = (self.ref_a, self.ref_w);
        let (s, co) = (w * t).sin_cos();
        [a * s, a * w * co, -a * w * w * s, -a * w * w * w * co]
    }
    fn delta(&self, t: f64) -> f64 {
        self.delta_amp * (3.0 * t).sin()
    }
    fn delta_u(&self, t: f64) -> f64 {
        self.delta_u_amp * (2.0 * t).cos()
    }
    fn phi(x: &[f64]) -> [f64; 3] {
        [1.0, x[1], x[0].sin()]
    }
    fn phi_u(x: &[f64], u: f64) -> [f64; 3] {
        [x[0].sin(), x[1], u]
    }
}

type DynBs<D> = Backstepping<f64, Motor, Dyn, Dyn, Dyn, D>;

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// One recorded sample of the continuous closed loop.
struct Sample {
    t: f64,
    /// [x_1, x_2, u, θ̂_1..3, x_c…]
    s: Vec<f64>,
    out: BacksteppingOutput<f64, Dyn, Dyn, Dyn>,
    /// True ẋ_2 and u̇ at the sample.
    x2_dot: f64,
    u_dot: f64,
}

/// The closed loop (42)+(43) with the continuous-time law inside the RK4
/// right-hand side; θ̂ clamped into the box after every step (docs/theory.md §1).
fn simulate<D>(ctrl: &DynBs<D>, cfg: &Cfg, s0: Vec<f64>, dt: f64, steps: usize) -> Vec<Sample>
where
    D: AlphaSPartials<f64, Motor, Dyn, Dyn, Dyn>,
{
    let nc = cfg.nc();
    let mut st = ctrl
        .initial_state(&s0[3..6], &s0[..2], &cfg.reference(0.0)[..2])
        .unwrap();
    let mut out = ctrl.new_output();
    let mut rhs = |t: f64, s: &[f64], out: &mut BacksteppingOutput<f64, Dyn, Dyn, Dyn>| {
        st.theta_hat.as_mut_slice().copy_from_slice(&s[3..6]);
        st.x_c.as_mut_slice().copy_from_slice(&s[6..6 + nc]);
        let yd = cfg.reference(t);
        let x = &s[..2];
        let u = s[2];
        ctrl.evaluate(
            &st,
            &BacksteppingInput {
                t,
                x,
                u,
                y_d: &yd,
                phi_d: None,
                phi_d_dot: None,
            },
            out,
        );
        assert!(out.is_ok(), "fault at t = {t}: {:?}", out.status);
        let mut ds = vec![0.0; s.len()];
        ds[0] = s[1];
        ds[1] = dot(&Cfg::phi(x), &cfg.theta) + cfg.delta(t) + u;
        ds[2] = dot(&Cfg::phi_u(x, u), &cfg.theta) + cfg.delta_u(t) + out.v;
        ds[3..6].copy_from_slice(out.theta_hat_dot.as_slice());
        ds[6..6 + nc].copy_from_slice(out.alpha_layer.x_c_dot.as_slice());
        ds
    };
    let mut s = s0;
    // x_c(0) from (27): ξ(0) = 0.
    if nc > 0 {
        let st0 = ctrl
            .initial_state(&s[3..6], &s[..2], &cfg.reference(0.0)[..2])
            .unwrap();
        s[6] = st0.x_c[0];
    }
    let mut rec = Vec::with_capacity(steps + 1);
    let mut t = 0.0;
    for k in 0..=steps {
        let k1 = rhs(t, &s, &mut out);
        rec.push(Sample {
            t,
            s: s.clone(),
            out: out.clone(),
            x2_dot: k1[1],
            u_dot: k1[2],
        });
        if k == steps {
            break;
        }
        let add = |a: &[f64], b: &[f64], h: f64| {
            a.iter().zip(b).map(|(x, y)| x + h * y).collect::<Vec<_>>()
        };
        let k2 = rhs(t + dt / 2.0, &add(&s, &k1, dt / 2.0), &mut out);
        let k3 = rhs(t + dt / 2.0, &add(&s, &k2, dt / 2.0), &mut out);
        let k4 = rhs(t + dt, &add(&s, &k3, dt), &mut out);
        for i in 0..s.len() {
            s[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        for i in 0..3 {
            s[3 + i] = s[3 + i].clamp(cfg.lo[i], cfg.hi[i]);
        }
        t = (k + 1) as f64 * dt;
    }
    rec
}

fn v_st(xs: &XiSystem<f64, Dyn>, smp: &Sample, nc: usize) -> f64 {
    let o = &smp.out;
    lyapunov_value_st(
        xs,
        &smp.s[6..6 + nc],
        o.alpha_layer.e.as_slice(),
        o.xi,
        o.z_u,
    )
}

/// A tiny deterministic generator (xorshift64*), uniform in [a, b).
struct Rng(u64);
impl Rng {
    fn uniform(&mut self, a: f64, b: f64) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let r = (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64;
        a + (b - a) * r
    }
}

/// A random plant and design satisfying A1 and the bounds (23), (44) honestly
/// (constant δ so that a constant h dominates |φ_dᵀθ̃| + δ along the reference).
fn random_cfg(rng: &mut Rng, trial: usize, with_delta: bool) -> Cfg {
    let mut lo = [0.0; 3];
    let mut hi = [0.0; 3];
    let mut theta = [0.0; 3];
    for i in 0..3 {
        let mid = rng.uniform(-0.3, 0.3);
        let w = rng.uniform(0.05, 0.3);
        lo[i] = mid - w;
        hi[i] = mid + w;
        theta[i] = rng.uniform(lo[i] + 0.1 * w, hi[i] - 0.1 * w);
    }
    let d0 = if with_delta {
        rng.uniform(0.02, 0.2)
    } else {
        0.0
    };
    let du = if with_delta {
        rng.uniform(0.02, 0.2)
    } else {
        0.0
    };
    let (ref_a, ref_w) = (rng.uniform(0.2, 0.8), rng.uniform(0.5, 1.5));
    let mut cfg = Cfg {
        lo,
        hi,
        theta,
        gamma: [
            rng.uniform(0.5, 5.0),
            rng.uniform(0.5, 5.0),
            rng.uniform(0.5, 5.0),
        ],
        k: rng.uniform(0.5, 2.0),
        eps: rng.uniform(0.05, 0.5),
        l_bar: [rng.uniform(1.0, 3.0)],
        k_i: if !trial.is_multiple_of(2) {
            Some(rng.uniform(0.2, 1.0))
        } else {
            None
        },
        robust: if trial.is_multiple_of(3) {
            RobustForm::Quadratic
        } else {
            RobustForm::Tanh
        },
        h_bound: HBound::Elementwise,
        eps_u: rng.uniform(0.05, 0.5),
        robust_u: if trial.is_multiple_of(2) {
            RobustForm::Tanh
        } else {
            RobustForm::Quadratic
        },
        h_u_bound: HBound::Elementwise,
        delta_phi: [0.0; 2],
        dphi_u3: 0.0,
        dphi_u4: 0.0,
        alpha_s_xi_bound: None,
        k_su: None,
        model: Motor { d0, d1: 0.0, du },
        delta_amp: d0 * rng.uniform(0.3, 1.0),
        delta_u_amp: du * rng.uniform(0.3, 1.0),
        ref_a,
        ref_w,
    };
    let tbv = [cfg.theta_bar(0), cfg.theta_bar(1), cfg.theta_bar(2)];
    let tb = |i: usize| tbv[i];
    // (23): φ̃ᵀθ = θ_2 e_2 + θ_3 (sin x_1 − sin x_d1) ⇒ δ_φ = [θ̄_3, θ̄_2].
    cfg.delta_phi = [tb(2), tb(1)];
    // A constant h ≥ Σ_i max|φ_d,i| θ_M,i + δ, with φ_d = [1, ẏ_d, sin y_d].
    let tm = |i: usize| cfg.hi[i] - cfg.lo[i];
    let h = tm(0) + tm(1) * ref_a * ref_w + tm(2) * ref_a.min(1.0) + d0;
    cfg.h_bound = HBound::Given(h);
    // (44): φ̃_u = [sin x_1 − sin x_d1, e_2, u − u_d], u − u_d = z_u + α_s.
    // Read the α_s1 coefficients from a closed-form design (the α layer only),
    // |α_s2| ≤ s|ξ| with s = h²/(4ε) or κh²/ε.
    let mut pre = cfg.clone();
    pre.k_su = Some(1e12);
    let BacksteppingDesign {
        controller: ctrl, ..
    } = backstepping(Motor { ..cfg.model }, pre.spec(), Dyn(2), Dyn(1 + cfg.nc())).unwrap();
    let cf: &ClosedForm<f64, Dyn, Dyn> = ctrl.partials();
    let s = match cfg.robust {
        RobustForm::Quadratic => h * h / (4.0 * cfg.eps),
        _ => 0.2785 * h * h / cfg.eps,
    };
    let mut g2 = cf.d_e[0].powi(2) + (cf.d_xi_s1.abs() + s).powi(2);
    let mut e2 = 1.0 + cfg.l_bar[0].powi(2); // e_2 = ξ − l_1 e_1 − k_I x_c
    if let Some(ki) = cfg.k_i {
        g2 += cf.d_x_c[0].powi(2);
        e2 += ki * ki;
    }
    cfg.dphi_u3 = tb(0) + tb(1) * e2.sqrt() + tb(2) * g2.sqrt();
    cfg.dphi_u4 = tb(2);
    cfg
}

/// The true ξ̇ (from the plant), to turn `alpha_dot_known` into the true α̇.
fn xi_dot_true(cfg: &Cfg, smp: &Sample) -> f64 {
    let yd = cfg.reference(smp.t);
    let e = smp.out.alpha_layer.e.as_slice();
    // ξ = l_1 e_1 + e_2 + k_I x_c ⇒ ξ̇ = l_1 e_2 + (ẋ_2 − ÿ_d) + k_I e_1
    let mut v = cfg.l_bar[0] * e[1] + (smp.x2_dot - yd[2]);
    if let Some(ki) = cfg.k_i {
        v += ki * e[0];
    }
    v
}

#[test]
fn alpha_dot_and_corrected_z_u_equation_match_the_trajectory() {
    // State- and time-dependent h (norm form: smooth in t), δ(x) = 0.1 + 0.05 x_1²,
    // tanh forms, integrator compensator: partials by AD.
    let mut cfg = Cfg {
        lo: [-0.5, -0.6, -0.8],
        hi: [0.5, 0.2, -0.2],
        theta: [0.3, -0.3, -0.5],
        gamma: [2.0, 1.0, 1.5],
        k: 1.0,
        eps: 0.3,
        l_bar: [2.0],
        k_i: Some(0.5),
        robust: RobustForm::Tanh,
        h_bound: HBound::Norm,
        eps_u: 0.3,
        robust_u: RobustForm::Tanh,
        h_u_bound: HBound::Elementwise,
        // The identities checked here hold whatever the bounds; zero bounds keep
        // (55) small (k_su = 5) so the loop is not stiff.
        delta_phi: [0.0, 0.0],
        dphi_u3: 0.0,
        dphi_u4: 0.0,
        alpha_s_xi_bound: Some(20.0),
        k_su: None,
        model: Motor {
            d0: 0.1,
            d1: 0.05,
            du: 0.1,
        },
        delta_amp: 0.08,
        delta_u_amp: 0.07,
        ref_a: 0.6,
        ref_w: 1.3,
    };
    cfg.k_su = Some(5.0);
    let BacksteppingDesign {
        controller: ctrl, ..
    } = backstepping_ad(cfg.model, cfg.spec(), Dyn(2), Dyn(2)).unwrap();
    // Central differences with a 5e-5 step: the residual is O(dt²) truncation
    // (halving dt divides it by 4), here ~3e-6 relative.
    let dt = 5e-5;
    let rec = simulate(
        &ctrl,
        &cfg,
        vec![0.3, -0.2, 0.4, 0.0, -0.1, -0.4, 0.0],
        dt,
        20000,
    );
    let th = cfg.theta;
    let (mut worst_a, mut worst_z, mut scale_a, mut scale_z) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for k in 1..rec.len() - 1 {
        let smp = &rec[k];
        let o = &smp.out;
        let x = &smp.s[..2];
        let u = smp.s[2];
        let theta_hat = &smp.s[3..6];
        let theta_tilde: Vec<f64> = (0..3).map(|i| theta_hat[i] - th[i]).collect();
        let phi_d = o.alpha_layer.phi.as_slice();
        let phi_tilde: Vec<f64> = (0..3).map(|i| Cfg::phi(x)[i] - phi_d[i]).collect();
        let phi_u_tilde: Vec<f64> = (0..3).map(|i| Cfg::phi_u(x, u)[i] - o.phi_ud[i]).collect();
        let a = o.partials.d_xi;
        let delta = cfg.delta(smp.t);
        // α̇ from the partials: the known part plus (∂α_s/∂ξ)(ξ̇_true − ξ̇_known).
        let alpha_dot = o.alpha_dot_known + a * (xi_dot_true(&cfg, smp) - o.xi_dot_known);
        // ... which must equal (∂α_s/∂ξ)(φ̃ᵀθ − φ_dᵀθ̃ + Δ) on top of the known part (39).
        let unc = dot(&phi_tilde, &th) - dot(phi_d, &theta_tilde) + delta;
        assert!((alpha_dot - (o.alpha_dot_known + a * unc)).abs() < 1e-9 * (1.0 + alpha_dot.abs()));
        let fd_alpha = (rec[k + 1].out.alpha - rec[k - 1].out.alpha) / (2.0 * dt);
        worst_a = worst_a.max((alpha_dot - fd_alpha).abs());
        scale_a = scale_a.max(alpha_dot.abs());
        // Corrected (47); in continuous time v_s3 − (∂α_f/∂θ̂)θ̂̇ = v_s3 + φ_dᵀθ̂̇ = 0.
        let z_dot = -ctrl.k_su() * o.z_u - o.xi + dot(&phi_u_tilde, &th) - a * dot(&phi_tilde, &th)
            + o.v_s2
            - dot(o.varphi_u.as_slice(), &theta_tilde)
            + cfg.delta_u(smp.t)
            - a * delta
            + o.v_s3
            + dot(phi_d, o.theta_hat_dot.as_slice());
        // Also ż_u = u̇ − α̇ directly.
        assert!(
            (z_dot - (smp.u_dot - alpha_dot)).abs() < 1e-8 * (1.0 + z_dot.abs()),
            "t={}",
            smp.t
        );
        let fd_z = (rec[k + 1].out.z_u - rec[k - 1].out.z_u) / (2.0 * dt);
        worst_z = worst_z.max((z_dot - fd_z).abs());
        scale_z = scale_z.max(z_dot.abs());
    }
    assert!(
        scale_a > 0.1 && scale_z > 0.1,
        "trivial trajectory: {scale_a} {scale_z}"
    );
    assert!(
        worst_a < 1e-5 * scale_a,
        "α̇: worst {worst_a} vs scale {scale_a}"
    );
    assert!(
        worst_z < 1e-5 * scale_z,
        "ż_u: worst {worst_z} vs scale {scale_z}"
    );
    // ∂α_s/∂t is really exercised (h depends on t through φ_d).
    assert!(rec.iter().any(|s| s.out.partials.d_t.abs() > 1e-3));
}

#[test]
fn ad_partials_equal_closed_form_for_constant_gains() {
    for (k_i, robust) in [
        (None, RobustForm::Tanh),
        (Some(0.7), RobustForm::Tanh),
        (Some(0.4), RobustForm::Quadratic),
    ] {
        let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
        let mut cfg = random_cfg(&mut rng, 0, true);
        cfg.k_i = k_i;
        cfg.robust = robust;
        cfg.k_su = None;
        let BacksteppingDesign { controller: cf, .. } =
            backstepping(cfg.model, cfg.spec(), Dyn(2), Dyn(1 + cfg.nc())).unwrap();
        let BacksteppingDesign { controller: ad, .. } =
            backstepping_ad(cfg.model, cfg.spec(), Dyn(2), Dyn(1 + cfg.nc())).unwrap();
        // Hand formula for n = 2, n_c = 0 (A_ξ = −l_1, P_ξ = 1/(2l_1)):
        // α_s1 = −k_s1ξ − l_1e_2 − e_1/(2l_1), e_2 = ξ − l_1e_1
        // ⇒ ∂α_s1/∂ξ = −k_s1 − l_1, ∂α_s1/∂e_1 = l_1² − 1/(2l_1).
        if k_i.is_none() {
            let l1 = cfg.l_bar[0];
            let ks1 = cf.alpha_layer().k_s1();
            assert!((cf.partials().d_xi_s1 - (-ks1 - l1)).abs() < 1e-12);
            assert!((cf.partials().d_e[0] - (l1 * l1 - 0.5 / l1)).abs() < 1e-12);
        }
        let (mut oc, mut oa) = (cf.new_output(), ad.new_output());
        for _ in 0..20 {
            let t = rng.uniform(0.0, 10.0);
            let x = [rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0)];
            let u = rng.uniform(-1.0, 1.0);
            let th: Vec<f64> = (0..3).map(|i| rng.uniform(cfg.lo[i], cfg.hi[i])).collect();
            let mut st = cf.initial_state(&th, &x, &cfg.reference(t)[..2]).unwrap();
            if k_i.is_some() {
                st.x_c[0] = rng.uniform(-1.0, 1.0);
            }
            let yd = cfg.reference(t);
            let inp = BacksteppingInput {
                t,
                x: &x,
                u,
                y_d: &yd,
                phi_d: None,
                phi_d_dot: None,
            };
            cf.evaluate(&st, &inp, &mut oc);
            ad.evaluate(&st, &inp, &mut oa);
            let (pc, pa) = (&oc.partials, &oa.partials);
            let tol = 1e-12 * (1.0 + pc.d_xi.abs());
            assert!(
                (pc.d_xi - pa.d_xi).abs() < tol,
                "{} vs {}",
                pc.d_xi,
                pa.d_xi
            );
            assert!(pa.d_t.abs() < 1e-12 && pc.d_t == 0.0);
            assert!((pc.d_e[0] - pa.d_e[0]).abs() < tol);
            if k_i.is_some() {
                assert!((pc.d_x_c[0] - pa.d_x_c[0]).abs() < tol);
            }
            assert!((oc.v - oa.v).abs() < 1e-10 * (1.0 + oc.v.abs()));
        }
    }
}

#[test]
fn ad_partials_match_central_differences_for_state_and_time_dependent_h() {
    // h element-wise (depends on t through φ_d), δ(x) = 0.1 + 0.3 x_1² (depends on x):
    // compare with central differences of α_s in the x_e, t coordinates.
    let mut rng = Rng(42);
    let mut cfg = random_cfg(&mut rng, 1, true);
    cfg.model = Motor {
        d0: 0.1,
        d1: 0.3,
        du: 0.1,
    };
    cfg.h_bound = HBound::Elementwise;
    cfg.alpha_s_xi_bound = Some(100.0);
    cfg.k_su = Some(1e6);
    let BacksteppingDesign { controller: ad, .. } =
        backstepping_ad(cfg.model, cfg.spec(), Dyn(2), Dyn(2)).unwrap();
    let ki = cfg.k_i.unwrap();
    let l1 = cfg.l_bar[0];
    let mut out = ad.new_output();
    // α_s at (x_c, e_1, ξ, t), with e_2 = ξ − l_1 e_1 − k_I x_c and x = x_d(t) + e.
    let mut alpha_s = |xc: f64, e1: f64, xi: f64, t: f64| {
        let yd = cfg.reference(t);
        let e2 = xi - l1 * e1 - ki * xc;
        let x = [yd[0] + e1, yd[1] + e2];
        let mut st = ad.initial_state(&[0.0, 0.0, 0.0], &x, &yd[..2]).unwrap();
        st.x_c[0] = xc;
        ad.evaluate(
            &st,
            &BacksteppingInput {
                t,
                x: &x,
                u: 0.0,
                y_d: &yd,
                phi_d: None,
                phi_d_dot: None,
            },
            &mut out,
        );
        assert!(out.is_ok());
        let a = &out.alpha_layer;
        (a.alpha_s1 + a.alpha_s2, out.partials.clone())
    };
    for _ in 0..10 {
        let (xc, e1, xi, t) = (
            rng.uniform(-1.0, 1.0),
            rng.uniform(-1.0, 1.0),
            rng.uniform(-0.3, 0.3),
            rng.uniform(0.1, 5.0),
        );
        let (_, g) = alpha_s(xc, e1, xi, t);
        let hs = 1e-5;
        let cd = |f: &mut dyn FnMut(f64) -> f64| (f(hs) - f(-hs)) / (2.0 * hs);
        let d_xc = cd(&mut |d| alpha_s(xc + d, e1, xi, t).0);
        let d_e1 = cd(&mut |d| alpha_s(xc, e1 + d, xi, t).0);
        let d_xi = cd(&mut |d| alpha_s(xc, e1, xi + d, t).0);
        let d_t = cd(&mut |d| alpha_s(xc, e1, xi, t + d).0);
        let close = |a: f64, b: f64| (a - b).abs() < 1e-6 * (1.0 + b.abs());
        assert!(close(g.d_x_c[0], d_xc), "x_c: {} vs {d_xc}", g.d_x_c[0]);
        assert!(close(g.d_e[0], d_e1), "e_1: {} vs {d_e1}", g.d_e[0]);
        assert!(close(g.d_xi, d_xi), "ξ: {} vs {d_xi}", g.d_xi);
        assert!(close(g.d_t, d_t), "t: {} vs {d_t}", g.d_t);
    }
}

fn check_theorem4_a<D>(
    ctrl: &DynBs<D>,
    r: &BacksteppingReport,
    xs: &XiSystem<f64, Dyn>,
    cfg: &Cfg,
    s0: Vec<f64>,
    trial: usize,
) where
    D: AlphaSPartials<f64, Motor, Dyn, Dyn, Dyn>,
{
    let dt = (0.5 / r.k_su.max(1.0)).min(2e-3);
    let t_end = 3.0;
    let rec = simulate(ctrl, cfg, s0, dt, (t_end / dt) as usize);
    let nc = cfg.nc();
    let v0 = v_st(xs, &rec[0], nc);
    let mut worst = f64::NEG_INFINITY;
    for smp in &rec {
        let v = v_st(xs, smp, nc);
        let env = r.vst_envelope(v0, smp.t);
        worst = worst.max(v - env);
        assert!(
            v <= env + 1e-6 * (1.0 + v0),
            "trial {trial}: V_st({}) = {v} > envelope {env}",
            smp.t
        );
        assert!(cfg
            .lo
            .iter()
            .zip(&cfg.hi)
            .enumerate()
            .all(|(i, (l, h))| smp.s[3 + i] >= *l && smp.s[3 + i] <= *h));
    }
    assert!(worst.is_finite());
}

#[test]
fn theorem4_part_a_along_random_closed_loops() {
    let mut rng = Rng(0xD1B5_4A32_D192_ED03);
    for trial in 0..6 {
        let mut cfg = random_cfg(&mut rng, trial, true);
        let nx = Dyn(1 + cfg.nc());
        // Initial errors in position, velocity and z_u.
        let yd = cfg.reference(0.0);
        let th0: Vec<f64> = (0..3).map(|i| rng.uniform(cfg.lo[i], cfg.hi[i])).collect();
        let x0 = [
            yd[0] + rng.uniform(-0.3, 0.3),
            yd[1] + rng.uniform(-0.3, 0.3),
        ];
        if trial.is_multiple_of(2) {
            let BacksteppingDesign {
                controller: ctrl,
                report: r,
                xi: xs,
            } = backstepping(cfg.model, cfg.spec(), Dyn(2), nx).unwrap();
            assert!(r.conditions.all_hold() && r.k_su >= r.k_su_required);
            let u0 = alpha_at(&ctrl, &cfg, &x0, &th0) + rng.uniform(-0.3, 0.3);
            let mut s0 = vec![x0[0], x0[1], u0];
            s0.extend(&th0);
            s0.extend(std::iter::repeat_n(0.0, cfg.nc()));
            check_theorem4_a(&ctrl, &r, &xs, &cfg, s0, trial);
        } else {
            // h element-wise (time-varying through φ_d(t)), partials by AD:
            // |∂α_s/∂ξ| ≤ |∂α_s1/∂ξ| + κ h_max²/ε (tanh) or h_max²/(4ε) (quadratic).
            let HBound::Given(h_max) = cfg.h_bound else {
                unreachable!()
            };
            let mut pre = cfg.clone();
            pre.k_su = Some(1e12);
            let BacksteppingDesign { controller: p, .. } =
                backstepping(cfg.model, pre.spec(), Dyn(2), nx).unwrap();
            let s = match cfg.robust {
                RobustForm::Quadratic => h_max * h_max / (4.0 * cfg.eps),
                _ => 0.2785 * h_max * h_max / cfg.eps,
            };
            cfg.alpha_s_xi_bound = Some(p.partials().d_xi_s1.abs() + s);
            cfg.h_bound = HBound::Elementwise;
            let BacksteppingDesign {
                controller: ctrl,
                report: r,
                xi: xs,
            } = backstepping_ad(cfg.model, cfg.spec(), Dyn(2), nx).unwrap();
            let u0 = alpha_at(&ctrl, &cfg, &x0, &th0) + rng.uniform(-0.3, 0.3);
            let mut s0 = vec![x0[0], x0[1], u0];
            s0.extend(&th0);
            s0.extend(std::iter::repeat_n(0.0, cfg.nc()));
            check_theorem4_a(&ctrl, &r, &xs, &cfg, s0, trial);
        }
    }
}

/// α at t = 0 for the initial state (to start with a chosen z_u(0)).
fn alpha_at<D: AlphaSPartials<f64, Motor, Dyn, Dyn, Dyn>>(
    ctrl: &DynBs<D>,
    cfg: &Cfg,
    x0: &[f64],
    th0: &[f64],
) -> f64 {
    let yd = cfg.reference(0.0);
    let st = ctrl.initial_state(th0, x0, &yd[..2]).unwrap();
    let mut out = ctrl.new_output();
    ctrl.evaluate(
        &st,
        &BacksteppingInput {
            t: 0.0,
            x: x0,
            u: 0.0,
            y_d: &yd,
            phi_d: None,
            phi_d_dot: None,
        },
        &mut out,
    );
    out.alpha
}

#[test]
fn theorem4_part_b_tracking_error_converges_without_disturbances() {
    let mut rng = Rng(7);
    for trial in 0..2 {
        let cfg = random_cfg(&mut rng, trial, false);
        let BacksteppingDesign {
            controller: ctrl,
            report: r,
            ..
        } = backstepping(cfg.model, cfg.spec(), Dyn(2), Dyn(1 + cfg.nc())).unwrap();
        let yd = cfg.reference(0.0);
        let th0: Vec<f64> = (0..3).map(|i| 0.5 * (cfg.lo[i] + cfg.hi[i])).collect();
        let x0 = [yd[0] + 0.3, yd[1] - 0.2];
        let u0 = alpha_at(&ctrl, &cfg, &x0, &th0) + 0.2;
        let mut s0 = vec![x0[0], x0[1], u0];
        s0.extend(&th0);
        s0.extend(std::iter::repeat_n(0.0, cfg.nc()));
        let dt = (0.5 / r.k_su.max(1.0)).min(2e-3);
        let t_end = 40.0;
        let rec = simulate(&ctrl, &cfg, s0, dt, (t_end / dt) as usize);
        let max_e = |from: f64, to: f64| {
            rec.iter()
                .filter(|s| s.t >= from && s.t <= to)
                .map(|s| {
                    s.out.alpha_layer.e[0]
                        .abs()
                        .max(s.out.alpha_layer.e[1].abs())
                })
                .fold(0.0f64, f64::max)
        };
        // Windowed maxima of |e|: strictly decreasing, and the last one small.
        let w = [
            max_e(0.0, 2.0),
            max_e(10.0, 12.0),
            max_e(20.0, 22.0),
            max_e(t_end - 2.0, t_end),
        ];
        let (early, late) = (w[0], w[3]);
        assert!(early >= 0.2);
        assert!(
            w.windows(2).all(|p| p[1] < p[0]),
            "trial {trial}: not decreasing {w:?}"
        );
        assert!(late < 1e-2 * early, "trial {trial}: {w:?}");
    }
}
