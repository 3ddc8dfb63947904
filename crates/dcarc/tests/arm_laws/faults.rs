//! Faults and saturation, and the refusals of bad gains.

use crate::arm_loop::{self, ctrl, spec};
use crate::axis::{axis, axis_input, close, Axis};
use crate::planar2::{self, Planar2, P};
use dcarc::arm::{ArmController, ArmInput, ArmLaw, ArmSpec};
use dcarc::nalgebra::{Matrix2, Vector1, Vector2};
use dcarc::{DesignError, Fault, FaultInput, Param, Status};

#[test]
fn non_finite_inputs_fault_and_leave_theta_hat_untouched() {
    let c = ctrl(spec(ArmLaw::Dcarc));
    let mut st = c.initial_state(None).unwrap();
    let mut out = c.new_output();
    let r = planar2::reference(0.0);
    let (q, dq) = ([0.5, -0.3], [0.8, 0.2]);
    let good = ArmInput {
        t: 0.0,
        q: &q,
        dq: &dq,
        q_d: &r.0,
        dq_d: &r.1,
        ddq_d: &r.2,
        y_d: None,
    };
    c.step(&mut st, &good, 1e-3, &mut out);
    assert_eq!(out.status, Status::Ok);
    let last = out.tau;
    let th = st.theta_hat;
    let nan_q = [f64::NAN, -0.3];
    let inf_ref = [0.0, f64::INFINITY];
    let short = [0.5];
    let bad_table = [f64::NAN; 2 * P];
    let short_table = [0.0; 3];
    let cases: [(ArmInput<'_, f64>, Fault); 6] = [
        (ArmInput { q: &nan_q, ..good }, Fault::NonFiniteMeasurement),
        (ArmInput { dq: &nan_q, ..good }, Fault::NonFiniteMeasurement),
        (
            ArmInput {
                ddq_d: &inf_ref,
                ..good
            },
            Fault::NonFiniteReference,
        ),
        (
            ArmInput {
                q_d: &short,
                ..good
            },
            Fault::BadInputLength,
        ),
        (
            ArmInput {
                y_d: Some(&bad_table),
                ..good
            },
            Fault::NonFiniteRegressor,
        ),
        (
            ArmInput {
                y_d: Some(&short_table),
                ..good
            },
            Fault::BadInputLength,
        ),
    ];
    for (n, (input, fault)) in cases.iter().enumerate() {
        c.step(&mut st, input, 1e-3, &mut out);
        assert_eq!(out.status, Status::Fault(*fault));
        assert_eq!(out.tau, last, "holds the last valid torque");
        assert_eq!(st.theta_hat, th, "theta_hat untouched");
        assert_eq!(st.faults, n as u64 + 1);
        assert!(out.theta_hat_dot.iter().all(|&v| v == 0.0));
    }
    // A non-finite time is a reference fault too.
    c.evaluate(
        &st,
        &ArmInput {
            t: f64::NAN,
            ..good
        },
        &mut out,
    );
    assert_eq!(out.status, Status::Fault(Fault::NonFiniteReference));
    // A configured fault torque is clipped to the limits.
    let mut sp = spec(ArmLaw::Arc);
    sp.tau_limits = Some((Vector2::new(-5.0, -5.0), Vector2::new(5.0, 5.0)));
    sp.fault_torque = FaultInput::Value(Vector2::new(9.0, -1.0));
    let c = ctrl(sp);
    let st = c.initial_state(None).unwrap();
    c.evaluate(&st, &ArmInput { q: &nan_q, ..good }, &mut out);
    assert_eq!(out.tau, Vector2::new(5.0, -1.0));
}

#[test]
fn torque_limits_saturate_and_adaptation_runs() {
    let mut sp = spec(ArmLaw::Dcarc);
    sp.tau_limits = Some((Vector2::new(-1.0, -2.0), Vector2::new(1.0, 2.0)));
    let c = ctrl(sp);
    let st = c.initial_state(None).unwrap();
    let mut out = c.new_output();
    let r = planar2::reference(0.0);
    let (q, dq) = ([r.0[0] + 0.5, r.0[1] - 0.5], [r.1[0] + 2.0, r.1[1] - 2.0]);
    let input = ArmInput {
        t: 0.0,
        q: &q,
        dq: &dq,
        q_d: &r.0,
        dq_d: &r.1,
        ddq_d: &r.2,
        y_d: None,
    };
    c.evaluate(&st, &input, &mut out);
    assert_eq!(out.status, Status::Saturated);
    // Both joints beyond their limits here (τ_law ≈ [−67, 77]).
    assert!(
        out.tau_law[0] < -1.0 && out.tau_law[1] > 2.0,
        "{:?}",
        out.tau_law
    );
    assert_eq!(out.tau, Vector2::new(-1.0, 2.0));
    // Within wide limits: no saturation, the same torque as without limits.
    let mut sp = spec(ArmLaw::Dcarc);
    sp.tau_limits = Some((Vector2::new(-1e3, -1e3), Vector2::new(1e3, 1e3)));
    let wide = ctrl(sp);
    wide.evaluate(&st, &input, &mut out);
    assert_eq!(out.status, Status::Ok);
    assert_eq!(out.tau, out.tau_law);
    assert!(out.theta_hat_dot.iter().any(|&v| v != 0.0));
}

#[test]
fn bad_gains_are_refused_by_name() {
    let refuse = |f: &dyn Fn(&mut arm_loop::Spec), law: ArmLaw| {
        let mut sp = spec(law);
        f(&mut sp);
        ArmController::new(Planar2, sp).unwrap_err()
    };
    let e = refuse(&|s| s.gains.lambda[1] = 0.0, ArmLaw::Arc);
    assert_eq!(e.param(), Some(Param::ArmLambda));
    assert_eq!(e.to_string(), "lambda[1] = 0: must be finite and > 0 (R3)");
    let e = refuse(
        &|s| s.gains.k_s = Matrix2::new(1.0, 3.0, 3.0, 1.0),
        ArmLaw::Dcarc,
    );
    assert_eq!(e.param(), Some(Param::ArmKs));
    assert!(e.to_string().contains("lambda_min(K_s) > 0"), "{e}");
    let e = refuse(&|s| s.gains.k_a = 0.0, ArmLaw::Dcal);
    assert_eq!(e.param(), Some(Param::ArmKa));
    let e = refuse(&|s| s.gains.k_p = Matrix2::zeros(), ArmLaw::Pd);
    assert_eq!(e.param(), Some(Param::ArmKp));
    let e = refuse(&|s| s.gains.epsilon[0] = -1.0, ArmLaw::Arc);
    assert_eq!(e.param(), Some(Param::ArmEpsilon));
    let e = refuse(&|s| s.gains.zeta[2] = f64::NAN, ArmLaw::Dcarc);
    assert_eq!(e.param(), Some(Param::ArmZeta));
    let e = refuse(&|s| s.gains.mu = Some(0.0), ArmLaw::Dcarc);
    assert_eq!(e.param(), Some(Param::ArmMu));
    let e = refuse(&|s| s.theta_0[3] = 100.0, ArmLaw::Drc);
    assert_eq!(e.param(), Some(Param::ArmTheta0));
    assert!(e.to_string().starts_with("theta_0[3] = 100"), "{e}");
    let e = refuse(
        &|s| s.tau_limits = Some((Vector2::new(1.0, -1.0), Vector2::new(1.0, 1.0))),
        ArmLaw::Arc,
    );
    assert_eq!(e.param(), Some(Param::ArmTauLimits));
    // K_s is not read by PD, so an indefinite one is fine there.
    let mut sp = spec(ArmLaw::Pd);
    sp.gains.k_s = Matrix2::new(1.0, 3.0, 3.0, 1.0);
    assert!(ArmController::new(Planar2, sp).is_ok());
    // The model's size must match the box.
    let e = ArmController::new(Axis, spec(ArmLaw::Arc)).unwrap_err();
    assert!(matches!(e, DesignError::Dimension { .. }), "{e}");
    assert_eq!(
        e.to_string(),
        "theta_min length (model parameters) = 9: must be 3"
    );
}

/// b_i (the bounded mismatch parts) enters h_i of DCARC and DRC only: ARC has
/// no mismatch term. On the axis of `one_step_by_hand` with b = 0.7, ARC's
/// h stays 16.5·1.5 + 1 + 2 + 0.1 = 27.85, DCARC's and DRC's become 3.85 + 0.7.
#[test]
fn bounded_part_enters_the_desired_compensation_h_only() {
    for (law, h) in [
        (ArmLaw::Arc, 27.85),
        (ArmLaw::Dcarc, 4.55),
        (ArmLaw::Drc, 4.55),
    ] {
        let c0 = axis(law);
        let mut g = c0.gains().clone();
        g.b = Vector1::new(0.7);
        let sp = ArmSpec::new(
            law,
            c0.theta_box().clone(),
            *c0.theta_0(),
            c0.gamma().clone(),
            g,
        );
        let c = ArmController::new(Axis, sp).unwrap();
        let mut out = c.new_output();
        c.evaluate(&c.initial_state(None).unwrap(), &axis_input(), &mut out);
        assert!(close(out.h[0], h), "{law}: h = {} != {h}", out.h[0]);
    }
}
