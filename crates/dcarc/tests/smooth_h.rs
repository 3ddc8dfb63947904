//! The backstepping law with AD partials of α_s through φ_d = 0
//! (docs/theory.md §5, "A smooth h"): the plain `|φ_d,i|` and `‖φ_d‖` are
//! not differentiable there (the norm's dual part is 0/0), so the design
//! replaces them by `√(φ² + η²)`; the AD partials are then finite and equal
//! central differences of α_s, for both forms.

use dcarc::autodiff::{backstepping_ad, regressor_rate_ad, AdReal};
use dcarc::backstepping::{BacksteppingInput, BacksteppingSpec, InputModel, PartialsMethod};
use dcarc::design::NormalFormSpec;
use dcarc::nalgebra::{DVector, Dyn};
use dcarc::robust::{HForm, H_SMOOTHING_ETA};
use dcarc::scalar::c;
use dcarc::{
    AdaptationRate, BacksteppingDesign, Compensator, Gains, HBound, Model, ParamBox, Real,
    RegressorSource, RobustForm,
};

/// φ(x) = [x_1, sin x_1], φ_u = [0, u]: with y_d = a sin(w t), φ_d(0) = 0.
#[derive(Debug, Clone, Copy)]
struct Axis;
impl<T: Real> Model<T> for Axis {
    fn num_params(&self) -> usize {
        2
    }
    fn regressor(&self, x: &[T], phi: &mut [T]) {
        phi[0] = x[0];
        phi[1] = x[0].sin();
    }
    fn delta_bound(&self, _t: T, _x: &[T]) -> T {
        c(0.1)
    }
}
impl<T: AdReal> InputModel<T> for Axis {
    fn input_regressor(&self, _x: &[T], u: T, phi_u: &mut [T]) {
        phi_u[0] = T::zero();
        phi_u[1] = u;
    }
    fn regressor_rate(&self, x_d: &[T], x_d_dot: &[T], phi_d_dot: &mut [T]) {
        regressor_rate_ad(self, x_d, x_d_dot, phi_d_dot);
    }
}

const L1: f64 = 2.0;

fn spec(h_bound: HBound<f64>, robust: RobustForm) -> BacksteppingSpec<'static, f64, Dyn, Dyn, Dyn> {
    BacksteppingSpec {
        alpha: NormalFormSpec {
            source: RegressorSource::Desired,
            theta_box: ParamBox::new(
                DVector::from_vec(vec![-1.0, -2.0]),
                DVector::from_vec(vec![1.0, 2.0]),
            )
            .unwrap(),
            gamma: AdaptationRate::new(DVector::from_vec(vec![5.0, 5.0])).unwrap(),
            gains: Gains {
                k: 2.0,
                epsilon: 0.05,
                k_s1: None,
                robust,
                h_bound,
            },
            l_bar: &[L1],
            compensator: Compensator::none(Dyn(0)),
            q_xi: None,
            k_q: None,
            delta_phi: &[3.0, 0.0],
        },
        epsilon_u: 0.05,
        k_su: None,
        robust_u: RobustForm::Tanh,
        h_u_bound: HBound::Elementwise,
        delta_phi_u3: 0.0,
        delta_phi_u4: 0.0,
        d_1: None,
        d_2: None,
        d_3: None,
        alpha_s_xi_bound: Some(200.0),
    }
}

fn reference(t: f64) -> [f64; 4] {
    let (a, w) = (0.5, 3.0);
    let (s, co) = (w * t).sin_cos();
    [a * s, a * w * co, -a * w * w * s, -a * w * w * w * co]
}

#[test]
fn ad_partials_through_phi_d_zero_are_finite_and_equal_central_differences() {
    for (plain, form) in [
        (HBound::Norm, HForm::SmoothNorm),
        (HBound::Elementwise, HForm::SmoothElementwise),
    ] {
        for robust in [RobustForm::Tanh, RobustForm::Quadratic] {
            let BacksteppingDesign {
                controller: ad,
                report,
                ..
            } = backstepping_ad(Axis, spec(plain, robust), Dyn(2), Dyn(1)).unwrap();
            assert_eq!(report.partials, PartialsMethod::AutoDiff);
            assert_eq!((report.h_form, report.h_smoothing), (form, H_SMOOTHING_ETA));
            let mut out = ad.new_output();
            // α_s at (e_1, ξ, t), with e_2 = ξ − l_1 e_1 and x = x_d(t) + e.
            let mut alpha_s = |e1: f64, xi: f64, t: f64| {
                let yd = reference(t);
                let x = [yd[0] + e1, yd[1] + xi - L1 * e1];
                let st = ad.initial_state(&[0.2, -0.3], &x, &yd[..2]).unwrap();
                let input = BacksteppingInput {
                    t,
                    x: &x,
                    u: 0.0,
                    y_d: &yd,
                    phi_d: None,
                    phi_d_dot: None,
                };
                ad.evaluate(&st, &input, &mut out);
                assert!(
                    out.is_ok(),
                    "{plain:?} {robust:?} at t = {t}: {:?}",
                    out.status
                );
                let a = &out.alpha_layer;
                (a.alpha_s1 + a.alpha_s2, out.partials.clone())
            };
            // t = 0: φ_d = [y_d, sin y_d] = 0 exactly, φ̇_d = [ẏ_d, ẏ_d] ≠ 0.
            assert_eq!(reference(0.0)[0], 0.0);
            for (e1, xi) in [(0.1, 0.02), (-0.3, 0.0), (0.0, -0.05)] {
                let (_, g) = alpha_s(e1, xi, 0.0);
                assert!(g.d_t.is_finite() && g.d_xi.is_finite() && g.d_e[0].is_finite());
                // Central differences with a step well inside the smoothing
                // width η/|φ̇_d| ≈ 7e-5 s.
                let hs = 1e-7;
                let cd = |f: &mut dyn FnMut(f64) -> f64| (f(hs) - f(-hs)) / (2.0 * hs);
                let d_e1 = cd(&mut |d| alpha_s(e1 + d, xi, 0.0).0);
                let d_xi = cd(&mut |d| alpha_s(e1, xi + d, 0.0).0);
                let d_t = cd(&mut |d| alpha_s(e1, xi, d).0);
                let close = |a: f64, b: f64| (a - b).abs() < 1e-5 * (1.0 + b.abs());
                let what = format!("{plain:?} {robust:?} e1 {e1} xi {xi}");
                assert!(close(g.d_e[0], d_e1), "{what}: e_1: {} vs {d_e1}", g.d_e[0]);
                assert!(close(g.d_xi, d_xi), "{what}: ξ: {} vs {d_xi}", g.d_xi);
                assert!(close(g.d_t, d_t), "{what}: t: {} vs {d_t}", g.d_t);
            }
        }
    }
}
