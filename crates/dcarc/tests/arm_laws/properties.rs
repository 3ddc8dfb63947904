//! Properties at random states of the 2-link arm: the per-term sums, the
//! robust-term (R6) and nonlinear-gain (R9) inequalities.

use crate::arm_loop::{self, ctrl, spec, Ctrl};
use crate::planar2::{self, P};
use dcarc::arm::design::{mismatch_bound, nonlinear_gain};
use dcarc::arm::{ArmInput, ArmLaw};
use dcarc::nalgebra::{SVector, Vector2};
use dcarc::{AdaptationRate, RobustForm, Status};
use proptest::prelude::*;

fn draw_state(v: &[f64]) -> ([f64; 2], [f64; 2], f64) {
    let (qd, dqd, _) = planar2::reference(v[4] * 10.0);
    (
        [qd[0] + v[0], qd[1] + v[1]],
        [dqd[0] + 3.0 * v[2], dqd[1] + 3.0 * v[3]],
        v[4] * 10.0,
    )
}

fn theta_in_box(u: &[f64]) -> [f64; P] {
    let (lo, hi) = planar2::theta_box();
    let mut th = [0.0; P];
    for j in 0..P {
        th[j] = lo[j] + u[j] * (hi[j] - lo[j]);
    }
    th
}

pub(crate) fn eval(
    c: &Ctrl,
    theta_hat: &[f64],
    q: &[f64; 2],
    dq: &[f64; 2],
    t: f64,
) -> arm_loop::Out {
    let st = c.initial_state(Some(theta_hat)).unwrap();
    let mut out = c.new_output();
    let r = planar2::reference(t);
    let input = ArmInput {
        t,
        q,
        dq,
        q_d: &r.0,
        dq_d: &r.1,
        ddq_d: &r.2,
        y_d: None,
    };
    c.evaluate(&st, &input, &mut out);
    out
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 128, .. ProptestConfig::default() })]

    /// Every law: τ_law is the sum of its six terms, τ = τ_law without limits,
    /// and the terms a law does not have are zero.
    #[test]
    fn terms_sum_to_tau(
        v in proptest::collection::vec(-1.0..1.0f64, 5),
        u in proptest::collection::vec(0.0..1.0f64, P),
        k in 0usize..9,
    ) {
        let law = ArmLaw::ALL[k];
        let mut sp = spec(law);
        sp.gains.zeta = [3.0, 1.0, 2.0, 4.0];
        sp.gains.b = Vector2::new(0.3, 0.2);
        let c = ctrl(sp);
        let (q, dq, t) = draw_state(&v);
        let out = eval(&c, &theta_in_box(&u), &q, &dq, t);
        prop_assert_eq!(out.status, Status::Ok);
        for i in 0..2 {
            let sum = out.tau_model[i] + out.tau_ks[i] + out.tau_kn[i] + out.tau_s2[i]
                + out.tau_pd[i] + out.tau_dcal[i];
            prop_assert!((out.tau_law[i] - sum).abs() <= 1e-12 * (1.0 + sum.abs()));
            prop_assert_eq!(out.tau[i], out.tau_law[i]);
            prop_assert_eq!(out.tau_ks[i] == 0.0, !law.uses_k_s());
            prop_assert_eq!(out.tau_s2[i] != 0.0, law.robust());
            prop_assert_eq!(out.tau_kn[i] != 0.0, law.nonlinear_gain());
            prop_assert_eq!(out.tau_dcal[i] != 0.0, law == ArmLaw::Dcal);
            prop_assert_eq!(out.tau_model[i] == 0.0, law == ArmLaw::Pd);
        }
    }

    /// (R6) for ARC (Y) and DCARC (Y_d, with b), both forms, at random states,
    /// with the worst θ̃ the box allows (θ̂ at a vertex, θ at the opposite one
    /// where it increases s_i(Yθ̃)_i) and the worst d = −δ sign(s):
    /// s_i(τ_s2,i + (Yθ̃ − d)_i + m_i) ≤ ε_i for every |m_i| ≤ b_i, and s_i τ_s2,i ≤ 0.
    #[test]
    fn robust_term_inequalities(
        v in proptest::collection::vec(-1.0..1.0f64, 5),
        corner in proptest::collection::vec(any::<bool>(), P),
        quadratic in any::<bool>(),
        dcarc in any::<bool>(),
        eps in 0.001..2.0f64,
    ) {
        let law = if dcarc { ArmLaw::Dcarc } else { ArmLaw::Arc };
        let mut sp = spec(law);
        sp.gains.robust = if quadratic { RobustForm::Quadratic } else { RobustForm::Tanh };
        sp.gains.epsilon = Vector2::new(eps, 2.0 * eps);
        sp.gains.b = Vector2::new(0.4, 0.1);
        let c = ctrl(sp);
        let (lo, hi) = planar2::theta_box();
        let th_hat: Vec<f64> = (0..P).map(|j| if corner[j] { hi[j] } else { lo[j] }).collect();
        let (q, dq, t) = draw_state(&v);
        let out = eval(&c, &th_hat, &q, &dq, t);
        for i in 0..2 {
            let s = out.s[i];
            // worst θ per joint: the vertex maximising s_i Σ_j Y_ij (θ̂_j − θ_j)
            let mut yt = 0.0;
            for j in 0..P {
                let y = out.y[(i, j)];
                let a = y * (th_hat[j] - lo[j]);
                let b = y * (th_hat[j] - hi[j]);
                yt += if s * a > s * b { a } else { b };
            }
            let d = -0.5 * s.signum();
            let m = if dcarc { [0.4, 0.1][i] * s.signum() } else { 0.0 };
            let lhs = s * (out.tau_s2[i] + yt - d + m);
            let e_i = c.gains().epsilon[i];
            prop_assert!(lhs <= e_i * (1.0 + 1e-12), "joint {}: {} > eps {}", i, lhs, e_i);
            prop_assert!(s * out.tau_s2[i] <= 0.0);
        }
    }

    /// (R9): k_n(e) = ζ_2 + ζ_3‖e‖ + (ζ_1 + ζ_4‖e‖)²/(4μ) gives
    /// −k_n‖s‖² + ‖s‖(ζ_1‖e‖ + ζ_2‖s‖ + ζ_3‖s‖‖e‖ + ζ_4‖e‖²) ≤ μ‖e‖², and the
    /// law's k_n is that formula at its ‖e‖.
    #[test]
    fn nonlinear_gain_inequality(
        zeta in proptest::collection::vec(0.0..50.0f64, 4),
        mu in 0.01..100.0f64,
        e in 0.0..3.0f64,
        s in 0.0..30.0f64,
        v in proptest::collection::vec(-1.0..1.0f64, 5),
    ) {
        let z = [zeta[0], zeta[1], zeta[2], zeta[3]];
        let k_n = nonlinear_gain(&z, mu, e);
        let lhs = -k_n * s * s + s * mismatch_bound(&z, e, s);
        prop_assert!(lhs <= mu * e * e + 1e-9 * (1.0 + (k_n * s * s).abs()), "{} > {}", lhs, mu * e * e);
        let mut sp = spec(ArmLaw::Dcarc);
        sp.gains.zeta = z;
        sp.gains.mu = Some(mu);
        let c = ctrl(sp);
        let (q, dq, t) = draw_state(&v);
        let out = eval(&c, c.theta_0().as_slice(), &q, &dq, t);
        let en = out.e.norm();
        prop_assert!((out.k_n - nonlinear_gain(&z, mu, en)).abs() <= 1e-12 * (1.0 + out.k_n));
    }

    /// Sampled steps of ARC and DCARC with large Γ keep θ̂ in the box (P1),
    /// whatever the measurements; Slotine–Li's may leave it.
    #[test]
    fn projection_keeps_theta_hat_in_the_box(
        vs in proptest::collection::vec(proptest::collection::vec(-3.0..3.0f64, 5), 1..40),
        gamma in 1.0..1e4f64,
        dcarc in any::<bool>(),
    ) {
        let mut sp = spec(if dcarc { ArmLaw::Dcarc } else { ArmLaw::Arc });
        sp.gamma = AdaptationRate::new(SVector::from([gamma; P])).unwrap();
        let c = ctrl(sp);
        let mut st = c.initial_state(None).unwrap();
        let mut out = c.new_output();
        for v in &vs {
            let (q, dq, t) = draw_state(v);
            let r = planar2::reference(t);
            let input = ArmInput { t, q: &q, dq: &dq, q_d: &r.0, dq_d: &r.1, ddq_d: &r.2, y_d: None };
            c.step(&mut st, &input, 1e-2, &mut out);
            prop_assert!(c.theta_box().contains(st.theta_hat.as_slice()));
        }
    }
}
