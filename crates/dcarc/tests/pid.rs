//! The PID baseline: hand-computed steps, anti-windup, the tuning rule.

use dcarc::pid::{Pid, PidGains, PidOutput, PidState};
use dcarc::{Status, StepInput};

fn pid() -> Pid<f64> {
    Pid::new(PidGains {
        kp: 2.0,
        ki: 3.0,
        kd: 0.5,
        t_f: 0.1,
        t_t: 1.0,
        u_limits: Some((-1.0, 1.0)),
    })
    .unwrap()
}

/// One PID step through the shape the laws share: y = x[0], y_d = y_d[0].
fn step(c: &Pid<f64>, st: &mut PidState<f64>, y: f64, y_d: f64, ts: f64) -> PidOutput<f64> {
    let mut out = c.new_output();
    let input = StepInput {
        t: 0.0,
        x: &[y],
        y_d: &[y_d],
        phi_d: None,
    };
    let u = c.step(st, &input, ts, &mut out);
    assert_eq!(u.to_bits(), out.u.to_bits());
    out
}

fn evaluate(c: &Pid<f64>, st: &PidState<f64>, y: f64, y_d: f64) -> PidOutput<f64> {
    let mut out = c.new_output();
    let input = StepInput {
        t: 0.0,
        x: &[y],
        y_d: &[y_d],
        phi_d: None,
    };
    c.evaluate(st, &input, &mut out);
    out
}

#[test]
fn hand_computed_step() {
    let c = pid();
    let mut st = c.initial_state(0.9);
    st.integral = 0.2;
    let out = step(&c, &mut st, 1.0, 1.5, 0.01);
    // e = 0.5; ẏ_f = (1 − 0.9)/0.1 = 1; P = 1, I = 0.2, D = −0.5 ⇒ u = 0.7
    assert!((out.u - 0.7).abs() < 1e-12);
    assert_eq!(out.status, Status::Ok);
    // dI/dt = k_i e = 1.5 ⇒ I = 0.2 + 0.015
    assert!((st.integral - 0.215).abs() < 1e-12);
    // x_f = 0.9 + (1 − e^{−0.1})·0.1 = 0.9095163
    assert!((st.x_f - (0.9 + (1.0 - (-0.1f64).exp()) * 0.1)).abs() < 1e-12);
}

#[test]
fn back_calculation_bleeds_the_integrator_when_saturated() {
    let c = pid();
    let mut st = c.initial_state(0.9);
    st.integral = 0.2;
    let out = evaluate(&c, &st, 1.0, 3.0);
    // e = 2: ū = 4 + 0.2 − 0.5 = 3.7 ⇒ u = 1; dI/dt = 3·2 + (1 − 3.7)/1 = 3.3
    assert_eq!(out.u, 1.0);
    assert_eq!(out.status, Status::Saturated);
    assert!((out.integral_dot - 3.3).abs() < 1e-12);
    // Without limits the integrator would grow at k_i e = 6: windup is reduced.
    let free = Pid::new(PidGains {
        u_limits: None,
        ..*c.gains()
    })
    .unwrap();
    assert!((evaluate(&free, &st, 1.0, 3.0).integral_dot - 6.0).abs() < 1e-12);
}

#[test]
fn pole_placement_rule() {
    let g = PidGains::<f64>::pole_placement(2, 2.0).unwrap();
    // (s + 2)³ = s³ + 6 s² + 12 s + 8
    assert_eq!((g.kd, g.kp, g.ki), (6.0, 12.0, 8.0));
    assert!((g.t_f - 0.05).abs() < 1e-15); // T_d/10 = (6/12)/10
    assert!((g.t_t - (1.5f64 * 0.5).sqrt()).abs() < 1e-15);
    let g1 = PidGains::<f64>::pole_placement(1, 4.0).unwrap();
    assert_eq!((g1.kp, g1.ki, g1.kd), (8.0, 16.0, 0.0));
    assert!(PidGains::<f64>::pole_placement(3, 1.0).is_err());
    assert!(Pid::new(PidGains { kp: -1.0, ..g })
        .unwrap_err()
        .to_string()
        .contains("kp = -1"));
}

#[test]
fn closed_loop_on_a_double_integrator_tracks_a_step() {
    // y'' = u + 0.5 (constant disturbance): the integral action removes the offset.
    let c = Pid::new(PidGains::pole_placement(2, 5.0).unwrap()).unwrap();
    let (mut y, mut v) = (0.0f64, 0.0f64);
    let mut st = c.initial_state(y);
    let ts = 1e-3;
    for _ in 0..10_000 {
        let u = step(&c, &mut st, y, 1.0, ts).u;
        for _ in 0..10 {
            let h = ts / 10.0;
            y += h * v;
            v += h * (u + 0.5);
        }
    }
    assert!((y - 1.0).abs() < 1e-3, "y = {y}");
}

#[test]
fn nan_measurement_is_a_fault_and_holds_u() {
    let c = pid();
    let mut st = c.initial_state(0.0);
    let u0 = step(&c, &mut st, 0.0, 0.2, 0.01).u;
    let before = st;
    let out = step(&c, &mut st, f64::NAN, 0.2, 0.01);
    assert!(matches!(out.status, Status::Fault(_)));
    assert_eq!(out.u, u0);
    assert_eq!((st.integral, st.x_f), (before.integral, before.x_f));
}

#[test]
fn empty_measurement_or_reference_is_a_fault_and_holds_u() {
    let c = pid();
    let mut st = c.initial_state(0.0);
    let u0 = step(&c, &mut st, 0.0, 0.2, 0.01).u;
    let before = st;
    let mut out = c.new_output();
    for (x, y_d) in [(&[][..], &[0.2][..]), (&[0.0][..], &[][..])] {
        let input = StepInput {
            t: 0.0,
            x,
            y_d,
            phi_d: None,
        };
        assert_eq!(c.step(&mut st, &input, 0.01, &mut out), u0);
        assert_eq!(out.status, Status::Fault(dcarc::Fault::BadInputLength));
    }
    assert_eq!(
        (st.integral, st.x_f, st.faults),
        (before.integral, before.x_f, 2)
    );
}
