//! Faults at run time, in a running sampled-data loop written against the
//! core API only (no simulator): non-finite measurements and references,
//! actuator saturation, and what the adaptation does while saturated.
//!
//! The loop: a second-order axis `ẍ = θ_1 + θ_2 ẋ + Δ(t) + u` (a constant
//! load and viscous friction), integrated with RK4 between samples under a
//! zero-order hold; DCARC (§4) with an integrator compensator, so that the
//! state has both θ̂ and `x_c`; `T_s = 1 ms`.

use dcarc::design::{normal_form, NormalFormSpec};
use dcarc::nalgebra::{Matrix1, Matrix2, Vector1, Vector2, U1, U2};
use dcarc::NormalFormDesign;
use dcarc::{
    AdaptationRate, Compensator, Controller, ControllerState, Fault, FaultInput, Gains, HBound,
    Model, ParamBox, RegressorSource, RobustForm, Status, StepInput,
};

/// φ(x) = [1, x_2], δ = 0.2.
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
        0.2
    }
}

type Ctrl = Controller<f64, Axis, U2, dcarc::nalgebra::Const<2>, U1>;
type State = ControllerState<f64, dcarc::nalgebra::Const<2>, U1>;

const THETA: [f64; 2] = [0.4, -0.8];
const THETA_MIN: [f64; 2] = [-1.0, -2.0];
const THETA_MAX: [f64; 2] = [1.0, 0.0];
const TS: f64 = 1e-3;
const SUBSTEPS: usize = 4;

/// k = 5, ε = 0.01, ξ = 10 e_1 + e_2 + 20 ∫e_1, Γ = diag(50, 50),
/// Q_ξ = 1000 I; δ_φ of (23) is [0, θ̄_2] = [0, 2] (φ̃ᵀθ = θ_2 (x_2 − ẋ_d)).
fn controller() -> (Ctrl, f64) {
    controller_with(Some(20.0))
}

/// `k_i = Some(..)`: the integrator compensator; `None`: a compensator that
/// does nothing (`A_c = −1, B_c = 0, C_c = 0`, so `x_c ≡ 0` and ξ = 10 e_1 + e_2),
/// which keeps the controller's type.
fn controller_with(k_i: Option<f64>) -> (Ctrl, f64) {
    let compensator = match k_i {
        Some(k_i) => Compensator {
            a: Matrix1::new(0.0),
            b: Vector1::new(1.0),
            c: Vector1::new(k_i),
        },
        None => Compensator {
            a: Matrix1::new(-1.0),
            b: Vector1::new(0.0),
            c: Vector1::new(0.0),
        },
    };
    let NormalFormDesign {
        controller: c,
        report,
        ..
    } = normal_form(
        Axis,
        NormalFormSpec {
            source: RegressorSource::Desired,
            theta_box: ParamBox::new(Vector2::from(THETA_MIN), Vector2::from(THETA_MAX)).unwrap(),
            gamma: AdaptationRate::new(Vector2::new(50.0, 50.0)).unwrap(),
            gains: Gains {
                k: 5.0,
                epsilon: 0.01,
                k_s1: None,
                robust: RobustForm::Tanh,
                h_bound: HBound::Elementwise,
            },
            l_bar: &[10.0],
            compensator,
            // Q_ξ scaled so that δ_xξ²/(2 k_Q) of (34) stays small: k_s1 moderate,
            // and the sampled loop (T_s = 1 ms) far from its stability limit.
            q_xi: Some(Matrix2::identity() * 1000.0),
            k_q: None,
            delta_phi: &[0.0, 2.0],
        },
        U2,
        U2,
    )
    .expect("design conditions hold");
    (c, report.predicted_final_e1)
}

/// `[y_d, ẏ_d, ÿ_d]` of `y_d = a sin(2π f t)`.
fn reference(t: f64, a: f64, f: f64) -> [f64; 3] {
    let w = 2.0 * std::f64::consts::PI * f;
    let (s, c) = (w * t).sin_cos();
    [a * s, a * w * c, -a * w * w * s]
}

/// The true plant over one hold interval (RK4, `SUBSTEPS` steps).
fn plant_hold(t0: f64, x: &mut [f64; 2], u: f64) {
    let f = |t: f64, x: [f64; 2]| {
        let delta = 0.15 * (7.0 * t).sin();
        [x[1], THETA[0] + THETA[1] * x[1] + delta + u]
    };
    let h = TS / SUBSTEPS as f64;
    let mut t = t0;
    for _ in 0..SUBSTEPS {
        let k1 = f(t, *x);
        let k2 = f(
            t + h / 2.0,
            [x[0] + h / 2.0 * k1[0], x[1] + h / 2.0 * k1[1]],
        );
        let k3 = f(
            t + h / 2.0,
            [x[0] + h / 2.0 * k2[0], x[1] + h / 2.0 * k2[1]],
        );
        let k4 = f(t + h, [x[0] + h * k3[0], x[1] + h * k3[1]]);
        for i in 0..2 {
            x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        t += h;
    }
}

fn in_box(th: &[f64]) -> bool {
    th.iter()
        .zip(THETA_MIN.iter().zip(&THETA_MAX))
        .all(|(v, (lo, hi))| lo <= v && v <= hi)
}

/// State equality ignoring the fault counter.
fn same_state(a: &State, b: &State) -> bool {
    a.theta_hat == b.theta_hat && a.x_c == b.x_c && a.last_u.to_bits() == b.last_u.to_bits()
}

/// What is injected at a sample.
#[derive(Debug, Clone, Copy)]
enum Inject {
    /// The measured x_1 is this value.
    X1(f64),
    /// The measured x_2 is this value.
    X2(f64),
    /// ÿ_d (the reference's highest derivative) is this value.
    Ydd(f64),
}

#[test]
fn non_finite_samples_hold_u_keep_the_state_and_the_loop_resumes() {
    let (c, bound) = controller();
    // 3 s, faults in a burst (three samples in a row), alone, and in the reference.
    let faults: &[(usize, Inject, Fault)] = &[
        (500, Inject::X1(f64::NAN), Fault::NonFiniteMeasurement),
        (501, Inject::X2(f64::INFINITY), Fault::NonFiniteMeasurement),
        (
            502,
            Inject::X1(f64::NEG_INFINITY),
            Fault::NonFiniteMeasurement,
        ),
        (1200, Inject::X2(f64::NAN), Fault::NonFiniteMeasurement),
        (1800, Inject::Ydd(f64::NAN), Fault::NonFiniteReference),
        (2400, Inject::X1(f64::INFINITY), Fault::NonFiniteMeasurement),
    ];
    let mut x = [0.05, 0.0];
    let yd0 = reference(0.0, 0.5, 0.5);
    let mut st = c.initial_state(&[0.0, -1.0], &x, &yd0[..2]).unwrap();
    let mut out = c.new_output();
    let mut prev_u = 0.0f64;
    let mut max_e_last = 0.0f64;
    let mut after_fault: Option<State> = None;
    let steps = 3000;
    for k in 0..steps {
        let t = k as f64 * TS;
        let mut yd = reference(t, 0.5, 0.5);
        let mut meas = x;
        let injected = faults.iter().find(|f| f.0 == k);
        if let Some(&(_, inj, _)) = injected {
            match inj {
                Inject::X1(v) => meas[0] = v,
                Inject::X2(v) => meas[1] = v,
                Inject::Ydd(v) => yd[2] = v,
            }
        }
        let before = st.clone();
        let input = StepInput {
            t,
            x: &meas,
            y_d: &yd,
            phi_d: None,
        };
        let u = c.step(&mut st, &input, TS, &mut out);
        match injected {
            Some(&(_, _, fault)) => {
                assert_eq!(out.status, Status::Fault(fault), "sample {k}");
                // The defined safe input (default policy): the last valid u.
                assert_eq!(u.to_bits(), prev_u.to_bits(), "sample {k}: holds last u");
                assert_eq!(u.to_bits(), before.last_u.to_bits());
                // θ̂, x_c and last_u untouched; only the counter moves.
                assert!(same_state(&st, &before), "sample {k}: state changed");
                assert_eq!(st.faults, before.faults + 1);
                // No derivative leaks out of a faulted step.
                assert!(out.theta_hat_dot.iter().all(|v| *v == 0.0));
                assert!(out.x_c_dot.iter().all(|v| *v == 0.0));
                after_fault = Some(st.clone());
            }
            None => {
                assert!(out.is_ok(), "sample {k}: {:?}", out.status);
                if let Some(snap) = after_fault.take() {
                    // Resumes on the next valid sample, from exactly the
                    // pre-fault state: the step equals a fresh evaluation of it.
                    let mut fresh = c.new_output();
                    c.evaluate(&snap, &input, &mut fresh);
                    assert_eq!(fresh.u.to_bits(), u.to_bits(), "sample {k}");
                    assert_ne!(st.theta_hat, snap.theta_hat, "adaptation resumed");
                }
                prev_u = u;
            }
        }
        assert!(u.is_finite() && in_box(st.theta_hat.as_slice()));
        assert!(st.x_c.iter().all(|v| v.is_finite()));
        plant_hold(t, &mut x, u);
        if k >= steps - 1000 {
            max_e_last = max_e_last.max((x[0] - reference(t + TS, 0.5, 0.5)[0]).abs());
        }
    }
    assert_eq!(st.faults, faults.len() as u64);
    // Six held samples do not spoil the tracking: the last second stays
    // within the Theorem 3 final bound (continuous-time bound; a 1 ms hold
    // adds little here).
    assert!(
        max_e_last <= bound,
        "max |e_1| over the last second {max_e_last:.3e} > predicted bound {bound:.3e}"
    );
}

#[test]
fn a_configured_fault_input_is_output_and_the_state_kept() {
    let (c, _) = controller();
    let c = c.with_fault_input(FaultInput::Value(0.0));
    let mut x = [0.05, 0.0];
    let yd0 = reference(0.0, 0.5, 0.5);
    let mut st = c.initial_state(&[0.0, -1.0], &x, &yd0[..2]).unwrap();
    let mut out = c.new_output();
    for k in 0..1000 {
        let t = k as f64 * TS;
        let yd = reference(t, 0.5, 0.5);
        let bad = k % 97 == 13;
        let meas = if bad { [f64::NAN, x[1]] } else { x };
        let before = st.clone();
        let u = c.step(
            &mut st,
            &StepInput {
                t,
                x: &meas,
                y_d: &yd,
                phi_d: None,
            },
            TS,
            &mut out,
        );
        if bad {
            assert_eq!(u, 0.0);
            assert!(same_state(&st, &before));
        } else {
            assert!(out.is_ok());
        }
        plant_hold(t, &mut x, u);
    }
    assert_eq!(st.faults, (0..1000).filter(|k| k % 97 == 13).count() as u64);
}

#[test]
fn a_fault_value_outside_the_input_limits_is_clipped_to_them() {
    let (c, _) = controller();
    // The configured "safe" value 5 lies outside [−3, 3]; a fault must not
    // send it to the actuator.
    let c = c
        .with_input_limits(Some((-3.0, 3.0)))
        .unwrap()
        .with_fault_input(FaultInput::Value(5.0));
    let x = [0.05, 0.0];
    let yd = reference(0.0, 0.5, 0.5);
    let mut st = c.initial_state(&[0.0, -1.0], &x, &yd[..2]).unwrap();
    let mut out = c.new_output();
    let before = st.clone();
    let u = c.step(
        &mut st,
        &StepInput {
            t: 0.0,
            x: &[f64::INFINITY, 0.0],
            y_d: &yd,
            phi_d: None,
        },
        TS,
        &mut out,
    );
    assert_eq!(u, 3.0);
    assert_eq!(out.status, Status::Fault(Fault::NonFiniteMeasurement));
    assert!(same_state(&st, &before));
    // Below the range: clipped to u_min.
    let c = c.with_fault_input(FaultInput::Value(-7.5));
    c.evaluate(
        &st,
        &StepInput {
            t: 0.0,
            x: &x,
            y_d: &[f64::NAN, 0.0, 0.0],
            phi_d: None,
        },
        &mut out,
    );
    assert_eq!(out.u, -3.0);
    assert_eq!(out.status, Status::Fault(Fault::NonFiniteReference));
}

/// What happens to the adaptation while the actuator saturates, measured.
#[derive(Debug, Default)]
struct SaturationStats {
    /// Saturated samples in phase 1 (of 2000) and phase 2.
    saturated: [usize; 2],
    /// Saturated samples in which θ̂ moved.
    adapted_while_saturated: usize,
    /// Saturated samples that ended with some θ̂_i on a face of the box.
    on_face_while_saturated: usize,
    /// Largest |x_c| reached (integrator windup).
    max_x_c: f64,
    /// Last time in phase 2 with |e_1| above the predicted final bound.
    last_violation_t: f64,
    /// max |e_1| over the last second.
    max_e_last_second: f64,
}

/// Phase 1 (0–2 s): a reference the actuator cannot follow (ÿ_d up to
/// 0.5·(2π·2)² ≈ 79 against |u| ≤ 3) — saturated most of the time; phase 2
/// (2 s – `steps`·T_s): a feasible reference (|ÿ_d| ≤ 0.51).
fn saturating_run(c: &Ctrl, gamma: f64, bound: f64, steps: usize) -> SaturationStats {
    let (lo, hi) = (-3.0, 3.0);
    let mut x = [0.0, 0.0];
    let yd_at = |t: f64| {
        if t < 2.0 {
            reference(t, 0.5, 2.0)
        } else {
            reference(t, 0.5, 0.16)
        }
    };
    let mut st = c.initial_state(&[0.0, -1.0], &x, &yd_at(0.0)[..2]).unwrap();
    let mut out = c.new_output();
    let mut s = SaturationStats::default();
    for k in 0..steps {
        let t = k as f64 * TS;
        let yd = yd_at(t);
        let before = st.theta_hat;
        let u = c.step(
            &mut st,
            &StepInput {
                t,
                x: &x,
                y_d: &yd,
                phi_d: None,
            },
            TS,
            &mut out,
        );
        // The applied u is the unsaturated α clipped to the limits.
        assert!((lo..=hi).contains(&u), "u = {u}");
        assert_eq!(u.to_bits(), out.alpha.clamp(lo, hi).to_bits());
        assert_eq!(
            out.status == Status::Saturated,
            out.alpha < lo || out.alpha > hi
        );
        // P1 at every sample, saturated or not.
        assert!(in_box(st.theta_hat.as_slice()), "θ̂ = {:?}", st.theta_hat);
        if out.status == Status::Saturated {
            s.saturated[usize::from(t >= 2.0)] += 1;
            // The adaptation runs on the unsaturated law's ξ:
            // θ̂⁺ = clamp(θ̂ + T_s Γ τ), τ = φ_d ξ.
            for i in 0..2 {
                let tau = out.phi[i] * out.xi;
                assert!((out.tau[i] - tau).abs() <= 1e-12 * (1.0 + tau.abs()));
                let want = (before[i] + TS * gamma * tau).clamp(THETA_MIN[i], THETA_MAX[i]);
                assert!(
                    (st.theta_hat[i] - want).abs() <= 1e-12,
                    "θ̂_{i}: {} vs {want}",
                    st.theta_hat[i]
                );
            }
            if st.theta_hat != before {
                s.adapted_while_saturated += 1;
            }
            if (0..2).any(|i| st.theta_hat[i] == THETA_MIN[i] || st.theta_hat[i] == THETA_MAX[i]) {
                s.on_face_while_saturated += 1;
            }
        }
        s.max_x_c = s.max_x_c.max(st.x_c[0].abs());
        plant_hold(t, &mut x, u);
        assert!(x.iter().all(|v| v.is_finite()));
        let e = (x[0] - yd_at(t + TS)[0]).abs();
        if t >= 2.0 && e > bound {
            s.last_violation_t = t + TS;
        }
        if k >= steps - 1000 {
            s.max_e_last_second = s.max_e_last_second.max(e);
        }
    }
    s
}

/// Saturation with the adaptation on, without and with an integrator
/// compensator. Measured (printed with `--nocapture`, recorded in
/// docs/RELIABILITY.md): while saturated the adaptation keeps integrating
/// `τ = φ_d ξ` of the unsaturated law, so θ̂ is driven to a face of its box
/// — bounded by the projection, never beyond. Without a compensator the loop
/// recovers within a fraction of a second once the reference is feasible.
/// With the integrator compensator, `x_c` (which the core does not
/// protect against windup) grows during the saturation and the recovery is
/// several times slower.
#[test]
fn saturation_keeps_u_in_limits_theta_hat_in_its_box_and_recovers() {
    for gamma in [50.0, 500.0] {
        let (c, bound) = controller_with(None);
        let c = c
            .with_input_limits(Some((-3.0, 3.0)))
            .unwrap()
            .with_gamma(AdaptationRate::new(Vector2::new(gamma, gamma)).unwrap());
        let s = saturating_run(&c, gamma, bound, 6000);
        eprintln!("no compensator, Γ = {gamma}: {s:?}; predicted final bound {bound:.3e}");
        // The scenario does saturate, and the adaptation keeps running on ξ.
        assert!(s.saturated[0] > 1000, "{s:?}");
        // Not frozen: θ̂ moved in saturated samples (each by the clamp rule
        // checked in the loop), and was pinned on a face in most of them.
        assert!(s.adapted_while_saturated > 0, "{s:?}");
        assert!(s.on_face_while_saturated > s.saturated[0] / 2, "{s:?}");
        // With the reference feasible again, tracking recovers to the final bound.
        assert!(
            s.last_violation_t < 3.0,
            "Γ = {gamma}: {s:?}, bound {bound:.3e}"
        );
        assert!(s.max_e_last_second <= bound, "{s:?}");
    }
    let (c, bound) = controller_with(Some(20.0));
    let c = c.with_input_limits(Some((-3.0, 3.0))).unwrap();
    let s = saturating_run(&c, 50.0, bound, 12_000);
    eprintln!("integrator k_i = 20, Γ = 50: {s:?}; predicted final bound {bound:.3e}");
    assert!(s.saturated[0] > 1000, "{s:?}");
    // Anti-windup by conditional integration (x_c frozen while saturated):
    // before it, phase 2 stayed saturated for more than 2000 samples (recovery
    // ~5.2 s after the reference became feasible, against ~0.85 s without the
    // integrator); with it, 1052 samples and the last violation at 4.7 s.
    assert!(s.saturated[1] < 2000, "{s:?}");
    assert!(s.last_violation_t < 10.0, "{s:?}");
    assert!(s.max_e_last_second <= bound, "{s:?}");
}
