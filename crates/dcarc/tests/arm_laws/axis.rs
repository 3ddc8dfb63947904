//! Hand-computed one-step values on a one-joint axis, and the projection at
//! the boundary of the box.

use dcarc::arm::{ArmController, ArmGains, ArmInput, ArmLaw, ArmModel, ArmSpec};
use dcarc::nalgebra::{Const, Matrix1, Vector1, Vector3};
use dcarc::{AdaptationRate, ParamBox, RobustForm, Status};

/// One joint with inertia, viscous friction and a constant load:
/// `θ_1 q̈ + θ_2 q̇ + θ_3 = τ`, `Y(q, v, w, a) = [a, w, 1]`, so `G = θ_3`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Axis;
impl<T: dcarc::Real> ArmModel<T> for Axis {
    fn joints(&self) -> usize {
        1
    }
    fn num_params(&self) -> usize {
        3
    }
    fn regressor(&self, _q: &[T], _v: &[T], w: &[T], a: &[T], y: &mut [T]) {
        y[0] = a[0];
        y[1] = w[0];
        y[2] = T::one();
    }
}

pub(crate) type AxisCtrl = ArmController<f64, Axis, Const<1>, Const<3>>;

/// Box [0.5, 2] × [0, 1] × [0, 2], θ_0 = θ̂ = [1, 0.5, 1], Γ = 5, Λ = 20,
/// K_s = 10, K_p = 7, K_d = 2, k_a = 3, ε = 0.01, δ = 0.1, quadratic τ_s2,
/// ζ = [1, 2, 3, 4], μ = 5.
pub(crate) fn axis(law: ArmLaw) -> AxisCtrl {
    let mut g = ArmGains::new(Vector1::new(20.0), Matrix1::new(10.0), Vector1::new(0.01));
    g.k_p = Matrix1::new(7.0);
    g.k_d = Matrix1::new(2.0);
    g.k_a = 3.0;
    g.delta = Vector1::new(0.1);
    g.robust = RobustForm::Quadratic;
    g.zeta = [1.0, 2.0, 3.0, 4.0];
    g.mu = Some(5.0);
    let b = ParamBox::new(Vector3::new(0.5, 0.0, 0.0), Vector3::new(2.0, 1.0, 2.0)).unwrap();
    let sp = ArmSpec::new(
        law,
        b,
        Vector3::new(1.0, 0.5, 1.0),
        AdaptationRate::new(Vector3::new(5.0, 5.0, 5.0)).unwrap(),
        g,
    );
    ArmController::new(Axis, sp).unwrap()
}

/// q = 0.1, q̇ = 0.2, q_d = 0, q̇_d = 1, q̈_d = 0.5.
pub(crate) fn axis_input() -> ArmInput<'static, f64> {
    ArmInput {
        t: 0.0,
        q: &[0.1],
        dq: &[0.2],
        q_d: &[0.0],
        dq_d: &[1.0],
        ddq_d: &[0.5],
        y_d: None,
    }
}

pub(crate) fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-10 * (1.0 + b.abs())
}

/// e = 0.1, ė = −0.8, s = ė + 20e = 1.2, q̇_r = 1 − 2 = −1, q̈_r = 0.5 + 16 = 16.5;
/// Y_d = [0.5, 1, 1], Y = [16.5, −1, 1]; Y_dθ̂ = 2, Yθ̂ = 17; −K_s s = −12.
/// k_n = 2 + 3·0.1 + (1 + 4·0.1)²/20 = 2.398, −k_n s = −2.8776.
/// DCARC h = 0.5·1.5 + 1·1 + 1·2 + 0.1 = 3.85, τ_s2 = −3.85²·1.2/0.04 = −444.675:
///   τ = 2 − 12 − 2.8776 − 444.675 = −457.5526; θ̂̇ = −5·Y_d·1.2 = [−3, −6, −6].
/// ARC h = 16.5·1.5 + 1 + 2 + 0.1 = 27.85, τ_s2 = −27.85²·30 = −23268.675:
///   τ = 17 − 12 − 23268.675 = −23263.675; θ̂̇ = −5·Y·1.2 = [−99, 6, −6].
/// DCAL: 2 − 12 − 7·0.1 − 3·0.01·1.2 = −10.736, θ̂̇ = [−3, −6, −6].
/// PD: −0.7 + 1.6 = 0.9; PD + G: 0.9 + θ_3 = 1.9.
/// CT: a = 0.5 − 2·(−0.8) − 7·0.1 = 1.4, τ = [1.4, 0.2, 1]·θ_0 = 2.5.
/// Passivity and Slotine–Li: 17 − 12 = 5 (Slotine–Li θ̂̇ = [−99, 6, −6]).
/// DRC = DCARC's torque with θ̂̇ = 0.
#[test]
fn one_step_by_hand() {
    let cases: [(ArmLaw, f64, [f64; 3]); 9] = [
        (ArmLaw::Dcarc, -457.5526, [-3.0, -6.0, -6.0]),
        (ArmLaw::Arc, -23263.675, [-99.0, 6.0, -6.0]),
        (ArmLaw::Drc, -457.5526, [0.0; 3]),
        (ArmLaw::Dcal, -10.736, [-3.0, -6.0, -6.0]),
        (ArmLaw::SlotineLi, 5.0, [-99.0, 6.0, -6.0]),
        (ArmLaw::Passivity, 5.0, [0.0; 3]),
        (ArmLaw::ComputedTorque, 2.5, [0.0; 3]),
        (ArmLaw::Pd, 0.9, [0.0; 3]),
        (ArmLaw::PdGravity, 1.9, [0.0; 3]),
    ];
    for (law, tau, rate) in cases {
        let c = axis(law);
        let st = c.initial_state(Some(&[1.0, 0.5, 1.0])).unwrap();
        let mut out = c.new_output();
        c.evaluate(&st, &axis_input(), &mut out);
        assert_eq!(out.status, Status::Ok, "{law}");
        assert!(close(out.tau[0], tau), "{law}: tau {} != {tau}", out.tau[0]);
        for j in 0..3 {
            assert!(
                close(out.theta_hat_dot[j], rate[j]),
                "{law}: rate[{j}] {} != {}",
                out.theta_hat_dot[j],
                rate[j]
            );
        }
        assert!(close(out.s[0], 1.2) && close(out.dq_r[0], -1.0) && close(out.ddq_r[0], 16.5));
    }
    // The nonlinear gain and the robust gain of DCARC.
    let c = axis(ArmLaw::Dcarc);
    let mut out = c.new_output();
    c.evaluate(&c.initial_state(None).unwrap(), &axis_input(), &mut out);
    assert!(close(out.k_n, 2.398) && close(out.h[0], 3.85));
    assert!(close(out.tau_kn[0], -2.8776) && close(out.tau_s2[0], -444.675));
    assert!(close(out.tau_model[0], 2.0) && close(out.tau_ks[0], -12.0));
    // One sampled step of DCARC with T_s = 0.01: θ̂ = [1, 0.5, 1] + 0.01·[−3, −6, −6].
    let mut st = c.initial_state(None).unwrap();
    c.step(&mut st, &axis_input(), 0.01, &mut out);
    for (j, v) in [0.97, 0.44, 0.94].iter().enumerate() {
        assert!(
            close(st.theta_hat[j], *v),
            "theta_hat[{j}] = {}",
            st.theta_hat[j]
        );
    }
    assert_eq!(st.last_tau[0], out.tau[0]);
}

/// On the box's lower face with a rate pointing out, the projected laws stop
/// (Proj of (4)); Slotine–Li and DCAL, which have no projection, do not.
#[test]
fn projection_at_the_boundary() {
    for (law, stops) in [
        (ArmLaw::Dcarc, true),
        (ArmLaw::Arc, true),
        (ArmLaw::Dcal, false),
        (ArmLaw::SlotineLi, false),
    ] {
        let c = axis(law);
        // θ̂ = [0.5, 0, 0]: on θ_min; the DCARC/DCAL rates are all negative there,
        // ARC's/Slotine–Li's first and third.
        let st = c.initial_state(Some(&[0.5, 0.0, 0.0])).unwrap();
        let mut out = c.new_output();
        c.evaluate(&st, &axis_input(), &mut out);
        for j in 0..3 {
            let raw = 5.0 * out.adapt[j];
            let expect = if stops && raw < 0.0 { 0.0 } else { raw };
            assert_eq!(out.theta_hat_dot[j], expect, "{law}, j = {j}");
        }
        let mut st2 = st.clone();
        c.step(&mut st2, &axis_input(), 0.01, &mut out);
        assert_eq!(
            c.theta_box().contains(st2.theta_hat.as_slice()),
            stops,
            "{law}"
        );
    }
}
