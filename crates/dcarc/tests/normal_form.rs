//! The normal-form design of §4: A_ξ of (29) against hand-written matrices,
//! the Lyapunov solution, a hand-computed step of (33), ξ(0) = 0 from (27),
//! the refusals, and the first-order law as the n = 1, n_c = 0 case.

use dcarc::design::{normal_form, xi_matrices, NormalFormSpec};
use dcarc::nalgebra::{
    dmatrix, dvector, Const, DMatrix, DVector, Dyn, Matrix1, Vector1, Vector2, U1, U2,
};
use dcarc::{
    design, AdaptationRate, Compensator, DeltaPhi, Gains, HBound, Model, ParamBox, RegressorSource,
    RobustForm, StepInput,
};
use dcarc::{FirstOrderDesign, NormalFormDesign};

fn comp(a: DMatrix<f64>, b: DVector<f64>, c: DVector<f64>) -> Compensator<f64, Dyn> {
    Compensator { a, b, c }
}

fn a_xi(n: usize, l_bar: &[f64], c: &Compensator<f64, Dyn>) -> (DMatrix<f64>, DVector<f64>) {
    xi_matrices(n, l_bar, c, Dyn(c.len() + n - 1))
}

#[test]
fn a_xi_by_hand_for_every_case() {
    let none = comp(DMatrix::zeros(0, 0), DVector::zeros(0), DVector::zeros(0));
    let integ = comp(dmatrix![0.0], dvector![1.0], dvector![7.0]);
    let two = comp(
        dmatrix![1.0, 2.0; 3.0, 4.0],
        dvector![5.0, 6.0],
        dvector![7.0, 8.0],
    );

    // n = 1, n_c = 0: x_ξ is empty.
    let (a, b) = a_xi(1, &[], &none);
    assert_eq!((a.nrows(), b.len()), (0, 0));
    // n = 1, n_c = 1: A_ξ = A_c − B_c C_c = 0 − 7, B_ξ = B_c.
    let (a, b) = a_xi(1, &[], &integ);
    assert_eq!(a, dmatrix![-7.0]);
    assert_eq!(b, dvector![1.0]);
    // n = 1, n_c = 2: A_c − B_c C_c = [[1−35, 2−40], [3−42, 4−48]].
    let (a, b) = a_xi(1, &[], &two);
    assert_eq!(a, dmatrix![-34.0, -38.0; -39.0, -44.0]);
    assert_eq!(b, dvector![5.0, 6.0]);
    // n = 2, n_c = 0: ξ = ė + l_1 e ⇒ A_ξ = [−l_1].
    let (a, b) = a_xi(2, &[3.0], &none);
    assert_eq!(a, dmatrix![-3.0]);
    assert_eq!(b, dvector![1.0]);
    // n = 2, n_c = 1: [[A_c, B_c], [−C_c, −l_1]].
    let (a, b) = a_xi(2, &[3.0], &integ);
    assert_eq!(a, dmatrix![0.0, 1.0; -7.0, -3.0]);
    assert_eq!(b, dvector![0.0, 1.0]);
    // n = 2, n_c = 2.
    let (a, _) = a_xi(2, &[3.0], &two);
    assert_eq!(a, dmatrix![1.0, 2.0, 5.0; 3.0, 4.0, 6.0; -7.0, -8.0, -3.0]);
    // n = 3, n_c = 0: companion form of s² + l_2 s + l_1.
    let (a, b) = a_xi(3, &[2.0, 3.0], &none);
    assert_eq!(a, dmatrix![0.0, 1.0; -2.0, -3.0]);
    assert_eq!(b, dvector![0.0, 1.0]);
    // n = 3, n_c = 1.
    let (a, _) = a_xi(3, &[2.0, 3.0], &integ);
    assert_eq!(a, dmatrix![0.0, 1.0, 0.0; 0.0, 0.0, 1.0; -7.0, -2.0, -3.0]);
    // n = 3, n_c = 2: x_ξ = [x_c1, x_c2, e_1, e_2].
    let (a, b) = a_xi(3, &[2.0, 3.0], &two);
    #[rustfmt::skip]
    let want = dmatrix![
         1.0,  2.0,  5.0,  0.0;
         3.0,  4.0,  6.0,  0.0;
         0.0,  0.0,  0.0,  1.0;
        -7.0, -8.0, -2.0, -3.0
    ];
    assert_eq!(a, want);
    assert_eq!(b, dvector![0.0, 0.0, 0.0, 1.0]);
    // n = 4, n_c = 1.
    let (a, _) = a_xi(4, &[1.0, 2.0, 3.0], &integ);
    #[rustfmt::skip]
    let want = dmatrix![
         0.0,  1.0,  0.0,  0.0;
         0.0,  0.0,  1.0,  0.0;
         0.0,  0.0,  0.0,  1.0;
        -7.0, -1.0, -2.0, -3.0
    ];
    assert_eq!(a, want);
    // n = 4, n_c = 0.
    let (a, b) = a_xi(4, &[1.0, 2.0, 3.0], &none);
    assert_eq!(a, dmatrix![0.0, 1.0, 0.0; 0.0, 0.0, 1.0; -1.0, -2.0, -3.0]);
    assert_eq!(b, dvector![0.0, 0.0, 1.0]);
    // n = 4, n_c = 2: x_ξ = [x_c1, x_c2, e_1, e_2, e_3].
    let (a, b) = a_xi(4, &[1.0, 2.0, 3.0], &two);
    #[rustfmt::skip]
    let want = dmatrix![
         1.0,  2.0,  5.0,  0.0,  0.0;
         3.0,  4.0,  6.0,  0.0,  0.0;
         0.0,  0.0,  0.0,  1.0,  0.0;
         0.0,  0.0,  0.0,  0.0,  1.0;
        -7.0, -8.0, -1.0, -2.0, -3.0
    ];
    assert_eq!(a, want);
    assert_eq!(b, dvector![0.0, 0.0, 0.0, 0.0, 1.0]);
}

/// φ(x) = [1, x_2] (a constant load and viscous friction), δ = 0.1.
#[derive(Clone)]
struct Axis;
impl Model<f64> for Axis {
    fn num_params(&self) -> usize {
        2
    }
    fn regressor(&self, x: &[f64], phi: &mut [f64]) {
        phi[0] = 1.0;
        phi[1] = x[1];
    }
    fn delta_bound(&self, _t: f64, _x: &[f64]) -> f64 {
        0.1
    }
}

/// The spec of the hand-computed example (a macro, so that the `x_ξ`
/// dimension can be chosen at the call site).
macro_rules! spec {
    ($k_s1:expr, $k_q:expr, $l_bar:expr) => {
        NormalFormSpec {
            source: RegressorSource::Desired,
            theta_box: ParamBox::new(Vector2::new(-1.0, -2.0), Vector2::new(1.0, 2.0)).unwrap(),
            gamma: AdaptationRate::new(Vector2::new(10.0, 10.0)).unwrap(),
            gains: Gains {
                k: 1.0,
                epsilon: 0.1,
                k_s1: $k_s1,
                robust: RobustForm::Quadratic,
                h_bound: HBound::Elementwise,
            },
            l_bar: $l_bar,
            // Integrator compensator: A_c = 0, B_c = 1, C_c = k_I = 2.
            compensator: Compensator {
                a: Matrix1::new(0.0),
                b: Vector1::new(1.0),
                c: Vector1::new(2.0),
            },
            q_xi: None,
            k_q: $k_q,
            delta_phi: &[0.0, 0.5],
        }
    };
}

#[test]
fn hand_computed_second_order_step() {
    let NormalFormDesign {
        controller: c,
        report: r,
        xi: xs,
    } = normal_form(Axis, spec!(Some(5.0), None, &[3.0]), U2, U2).unwrap();
    // A_ξ = [[0, 1], [−2, −3]] (eigenvalues −1, −2). With Q = I the closed form for
    // A = [[0,1],[−a0,−a1]] is P = [[(a0²+a0+a1²)/(2a0a1), 1/(2a0)], [1/(2a0), (1+a0)/(2a0a1)]]
    // = [[15/12, 1/4], [1/4, 3/12]].
    assert!((xs.p_xi[(0, 0)] - 1.25).abs() < 1e-12 && (xs.p_xi[(0, 1)] - 0.25).abs() < 1e-12);
    assert!((xs.p_xi[(1, 1)] - 0.25).abs() < 1e-12);
    assert!(xs.lyapunov_residual < 1e-12);
    // λ(P) = (1.5 ± √1.25)/2 = 1.309017, 0.190983
    assert!((xs.lambda_max_p - (1.5 + 1.25f64.sqrt()) / 2.0).abs() < 1e-12);
    assert!((xs.lambda_min_p - (1.5 - 1.25f64.sqrt()) / 2.0).abs() < 1e-12);
    // (32): δ_ξ = δ_φ,2 = 0.5; δ_xξ = |δ_φ,1| + 0.5·‖[C_c, l_1]‖ = 0.5 √13
    assert!((xs.delta_xi - 0.5).abs() < 1e-15);
    assert!((xs.delta_x_xi - 0.5 * 13f64.sqrt()).abs() < 1e-12);
    // (34) with k_Q = λ_min(Q)/2 = 0.5: k_s1 ≥ 1 + 0.5 + 3.25/(2·0.5) = 4.75
    assert!((r.k_s1_required - 4.75).abs() < 1e-12);
    // (38): λ_V = min((1 − 0.5)/1.309017, 2k = 2) = 0.381966
    assert!((r.lambda_v - 0.5 / ((1.5 + 1.25f64.sqrt()) / 2.0)).abs() < 1e-12);
    // |e_1(∞)| ≤ √(2 V∞/λ_min(P)), V∞ = ε/λ_V
    assert!(
        (r.predicted_final_e1 - (2.0 * 0.1 / r.lambda_v / xs.lambda_min_p).sqrt()).abs() < 1e-12
    );

    // The step: x = [0.5, 0.2], y_d = [0.2, 1.0, −0.5], x_c = 0.1, θ̂ = [0.5, −1].
    let mut st = c
        .initial_state(&[0.5, -1.0], &[0.5, 0.2], &[0.2, 1.0])
        .unwrap();
    st.x_c[0] = 0.1;
    let mut out = c.new_output();
    c.evaluate(
        &st,
        &StepInput {
            t: 0.0,
            x: &[0.5, 0.2],
            y_d: &[0.2, 1.0, -0.5],
            phi_d: None,
        },
        &mut out,
    );
    // e = [0.3, −0.8]; ξ = l_1 e_1 + e_2 + C_c x_c = 0.9 − 0.8 + 0.2 = 0.3
    assert!((out.xi - 0.3).abs() < 1e-12);
    // φ_d = [1, ẏ_d] = [1, 1]; α_f = ÿ_d − φ_dᵀθ̂ = −0.5 − (0.5 − 1) = 0
    assert!(out.alpha_f.abs() < 1e-12);
    // α_s1 = −k_s1 ξ − C_c(A_c x_c + B_c e_1) − l_1 e_2 − B_ξᵀP_ξ x_ξ
    //      = −1.5 − 2·0.3 + 2.4 − (0.25·0.1 + 0.25·0.3) = 0.2
    assert!((out.alpha_s1 - 0.2).abs() < 1e-12);
    // h = 1·2 + 1·4 + 0.1 = 6.1; α_s2 = −h²ξ/(4ε) = −37.21·0.3/0.4 = −27.9075
    assert!((out.alpha_s2 + 27.9075).abs() < 1e-10);
    assert!((out.u + 27.7075).abs() < 1e-10);
    // ẋ_c = e_1 = 0.3, τ = φ_d ξ = [0.3, 0.3]
    assert!((out.x_c_dot[0] - 0.3).abs() < 1e-12);
    assert!((out.tau[0] - 0.3).abs() < 1e-12 && (out.tau[1] - 0.3).abs() < 1e-12);
}

#[test]
fn arc_normal_form_lambda_v_has_no_k_q() {
    // The example above with ARC (φ(x) in α_f, h, τ): no φ̃ term, so (34) is
    // k_s1 ≥ k and (38) is λ_V = min{λ_min(Q)/λ_max(P), 2k} = min{1/1.309017, 2}.
    let lambda_max_p = (1.5 + 1.25f64.sqrt()) / 2.0;
    for k_q in [None, Some(0.9)] {
        let mut spec = spec!(None, k_q, &[3.0]);
        spec.source = RegressorSource::Measured;
        let NormalFormDesign {
            report: r, xi: xs, ..
        } = normal_form(Axis, spec, U2, U2).unwrap();
        assert!((xs.lambda_max_p - lambda_max_p).abs() < 1e-12);
        assert_eq!((xs.delta_xi, xs.delta_x_xi), (0.0, 0.0));
        assert!(
            (r.lambda_v - 1.0 / lambda_max_p).abs() < 1e-12,
            "{}",
            r.lambda_v
        );
        assert!((r.lambda_v - 0.763932).abs() < 1e-6);
        assert_eq!((r.k_s1_required, r.k_s1), (1.0, 1.0));
        // The DCARC design of the same system pays k_Q in the rate.
        let dcarc = normal_form(Axis, spec!(None, k_q, &[3.0]), U2, U2).unwrap();
        let kq = k_q.unwrap_or(0.5);
        assert!((dcarc.report.lambda_v - (1.0 - kq) / lambda_max_p).abs() < 1e-12);
        assert!(dcarc.report.lambda_v < r.lambda_v);
    }
    // With a small k the 2k entry binds for ARC too.
    let mut spec = spec!(None, None, &[3.0]);
    spec.source = RegressorSource::Measured;
    spec.gains.k = 0.25;
    let r = normal_form(Axis, spec, U2, U2).unwrap().report;
    assert!((r.lambda_v - 0.5).abs() < 1e-15);
}

#[test]
fn initial_compensator_state_makes_xi_zero() {
    let NormalFormDesign { controller: c, .. } =
        normal_form(Axis, spec!(None, None, &[3.0]), U2, U2).unwrap();
    let (x0, yd0) = ([0.7, -0.4], [0.2, 1.0, 0.0]);
    let st = c.initial_state(&[0.0, 0.0], &x0, &yd0[..2]).unwrap();
    let mut out = c.new_output();
    c.evaluate(
        &st,
        &StepInput {
            t: 0.0,
            x: &x0,
            y_d: &yd0,
            phi_d: None,
        },
        &mut out,
    );
    // (27): C_c x_c(0) = −(l_1 e_1(0) + e_2(0)) = −(1.5 − 1.4) ⇒ x_c(0) = −0.05
    assert!((st.x_c[0] + 0.05).abs() < 1e-12);
    assert!(out.xi.abs() < 1e-12, "ξ(0) = {}", out.xi);
}

#[test]
fn refusals_name_the_failed_condition() {
    // l_1 < 0 ⇒ A_ξ = [[0, 1], [−2, 3]] is not Hurwitz.
    let e = normal_form(Axis, spec!(None, None, &[-3.0]), U2, U2)
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(e.contains("not Hurwitz"), "{e}");
    // k_Q ≥ λ_min(Q_ξ) = 1.
    let e = normal_form(Axis, spec!(None, Some(1.0), &[3.0]), U2, U2)
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("k_Q < lambda_min(Q_xi)") && e.contains("lhs = 1") && e.contains("rhs = 1"),
        "{e}"
    );
    // k_s1 below (34).
    let e = normal_form(Axis, spec!(Some(4.0), None, &[3.0]), U2, U2)
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("(34) k_s1") && e.contains("lhs = 4") && e.contains("rhs = 4.75"),
        "{e}"
    );
    // Wrong x_ξ dimension and wrong L̄ length.
    let e = normal_form(Axis, spec!(None, None, &[3.0]), U2, Const::<3>)
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(e.contains("n_c + n - 1"), "{e}");
    let e = normal_form(Axis, spec!(None, None, &[3.0, 1.0]), U2, U2)
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(e.contains("l_bar length"), "{e}");
}

/// φ(x) = [1, sin x].
#[derive(Clone)]
struct First;
impl Model<f64> for First {
    fn num_params(&self) -> usize {
        2
    }
    fn regressor(&self, x: &[f64], phi: &mut [f64]) {
        phi[0] = 1.0;
        phi[1] = x[0].sin();
    }
    fn delta_bound(&self, _t: f64, _x: &[f64]) -> f64 {
        0.2
    }
}

#[test]
fn first_order_law_is_the_n1_nc0_normal_form() {
    let bx = ParamBox::new(Vector2::new(-1.0, 0.0), Vector2::new(1.0, 2.0)).unwrap();
    let gamma = AdaptationRate::new(Vector2::new(3.0, 4.0)).unwrap();
    for source in [RegressorSource::Desired, RegressorSource::Measured] {
        for robust in [RobustForm::Tanh, RobustForm::Quadratic] {
            let gains = Gains {
                k: 5.0,
                epsilon: 0.02,
                k_s1: None,
                robust,
                h_bound: HBound::Elementwise,
            };
            let fo = design::FirstOrderSpec {
                source,
                theta_box: bx.clone(),
                gamma: gamma.clone(),
                gains,
                delta_phi: DeltaPhi::Constant(1.5),
            };
            let FirstOrderDesign {
                controller: a,
                report: ra,
            } = design::first_order(First, fo).unwrap();
            let nf = NormalFormSpec {
                source,
                theta_box: bx.clone(),
                gamma: gamma.clone(),
                gains,
                l_bar: &[],
                compensator: Compensator::none(Const::<0>),
                q_xi: None,
                k_q: None,
                delta_phi: &[1.5],
            };
            let NormalFormDesign {
                controller: b,
                report: rb,
                ..
            } = normal_form(First, nf, U1, Const::<0>).unwrap();
            assert_eq!(ra.k_s1, rb.k_s1);
            assert_eq!(ra.lambda_v, rb.lambda_v);
            assert!((ra.predicted_final_e1 - rb.predicted_final_e1).abs() < 1e-15);
            let (mut sa, mut sb) = (
                a.initial_state(&[0.3, 1.0], &[0.1], &[0.0]).unwrap(),
                b.initial_state(&[0.3, 1.0], &[0.1], &[0.0]).unwrap(),
            );
            let (mut oa, mut ob) = (a.new_output(), b.new_output());
            let mut x = 0.1;
            for k in 0..500 {
                let t = k as f64 * 1e-3;
                let yd = [t.sin(), t.cos()];
                let inp = StepInput {
                    t,
                    x: &[x],
                    y_d: &yd,
                    phi_d: None,
                };
                let ua = a.step(&mut sa, &inp, 1e-3, &mut oa);
                let ub = b.step(&mut sb, &inp, 1e-3, &mut ob);
                assert_eq!(ua, ub, "step {k}");
                assert_eq!(sa.theta_hat, sb.theta_hat);
                x += 1e-3 * (0.5 + 1.2 * x.sin() + ua);
            }
        }
    }
}

#[test]
fn integrator_is_frozen_while_saturated() {
    // The hand-computed step above gives α = −27.7075; with |u| ≤ 5 it saturates.
    let NormalFormDesign { controller: c, .. } =
        normal_form(Axis, spec!(Some(5.0), None, &[3.0]), U2, U2).unwrap();
    let c = c.with_input_limits(Some((-5.0, 5.0))).unwrap();
    let mut st = c
        .initial_state(&[0.5, -1.0], &[0.5, 0.2], &[0.2, 1.0])
        .unwrap();
    st.x_c[0] = 0.1;
    let mut out = c.new_output();
    let inp = StepInput {
        t: 0.0,
        x: &[0.5, 0.2],
        y_d: &[0.2, 1.0, -0.5],
        phi_d: None,
    };
    c.step(&mut st, &inp, 1e-3, &mut out);
    assert_eq!(out.status, dcarc::Status::Saturated);
    assert_eq!(out.u, -5.0);
    assert_eq!(out.x_c_dot[0], 0.0, "conditional integration: no windup");
    assert_eq!(st.x_c[0], 0.1);
    // θ̂ still adapts (projection keeps it bounded).
    assert!((st.theta_hat[0] - (0.5 + 1e-3 * 10.0 * 0.3)).abs() < 1e-12);
    // Unsaturated, the same step integrates e_1 = 0.3.
    let free = c.clone().with_input_limits(None).unwrap();
    let mut st2 = free
        .initial_state(&[0.5, -1.0], &[0.5, 0.2], &[0.2, 1.0])
        .unwrap();
    st2.x_c[0] = 0.1;
    free.step(&mut st2, &inp, 1e-3, &mut out);
    assert!((st2.x_c[0] - (0.1 + 1e-3 * 0.3)).abs() < 1e-15);
}
