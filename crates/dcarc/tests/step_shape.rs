//! The one step shape: the four controllers of the core — the ARC/DCARC law,
//! the PID, the §5 backstepping law and the manipulator laws — driven in
//! closed loop by ONE generic function written only against
//! [`SampledControl`].

use dcarc::arm::{ArmController, ArmGains, ArmInput, ArmLaw, ArmSpec};
use dcarc::backstepping::{backstepping, BacksteppingInput, BacksteppingSpec, InputModel};
use dcarc::design::{self, NormalFormSpec};
use dcarc::nalgebra::{Const, Matrix1, Vector1, Vector2, U1, U2};
use dcarc::pid::{Pid, PidGains};
use dcarc::{
    AdaptationRate, ArmModel, Compensator, DeltaPhi, Gains, HBound, Model, ParamBox,
    RegressorSource, RobustForm, SampledControl, Status, StepInput,
};

/// A plant in closed loop with a controller of type `C`: it builds the
/// controller's input at sample `k` and integrates itself under the held
/// input the controller applied.
trait Loop<C: SampledControl<f64>> {
    /// The controller's input at sample `k` (the plant's state, the reference at `t_k`).
    fn input(&mut self, k: usize) -> C::Input<'_>;
    /// The plant over one sample `ts` under the held input `applied`.
    fn apply(&mut self, applied: &[f64], ts: f64);
}

/// What [`drive`] saw.
struct Run {
    /// The status of every step.
    statuses: Vec<Status>,
    /// The number of entries of the applied input (the same at every step).
    width: usize,
}

/// `steps` samples of the loop, through the trait alone: per sample, the
/// continuous-time law (`evaluate`, which leaves the state alone) and the
/// sampled-data step (law, then discrete update), whose applied input drives
/// the plant.
fn drive<C: SampledControl<f64>, L: Loop<C>>(
    ctrl: &C,
    state: &mut C::State,
    plant: &mut L,
    steps: usize,
    ts: f64,
) -> Run {
    let mut out = ctrl.new_output();
    let mut law = ctrl.new_output();
    let mut statuses = Vec::with_capacity(steps);
    let mut width = None;
    for k in 0..steps {
        let status = {
            let input = plant.input(k);
            ctrl.evaluate(state, &input, &mut law);
            assert!(ctrl.applied(&law).iter().all(|v| v.is_finite()));
            ctrl.step(state, &input, ts, &mut out)
        };
        let applied = ctrl.applied(&out);
        assert_eq!(*width.get_or_insert(applied.len()), applied.len());
        plant.apply(applied, ts);
        statuses.push(status);
    }
    Run {
        statuses,
        width: width.unwrap_or(0),
    }
}

/// Euler sub-steps per sample for the plants below.
const SUB: usize = 10;

// ---------------------------------------------------------------------------
// The ARC/DCARC law and the PID on one first-order plant.

/// `ẋ = θ_1 x² + θ_2 sin x + Δ + u` with the regressor `φ(x) = [x², sin x]`.
struct Square;
impl Model<f64> for Square {
    fn num_params(&self) -> usize {
        2
    }
    fn regressor(&self, x: &[f64], phi: &mut [f64]) {
        phi[0] = x[0] * x[0];
        phi[1] = x[0].sin();
    }
    fn delta_bound(&self, _t: f64, _x: &[f64]) -> f64 {
        0.1
    }
}

/// The true first-order plant (θ = [0.5, 1.5], Δ = 0.1 sin t) tracking
/// `y_d = sin t`; `y_d` holds the reference and its derivative at `t_k`.
struct FirstOrderPlant {
    x: [f64; 1],
    y_d: [f64; 2],
    t: f64,
    ts: f64,
}

impl FirstOrderPlant {
    fn new(x0: f64, ts: f64) -> Self {
        Self {
            x: [x0],
            y_d: [0.0, 1.0],
            t: 0.0,
            ts,
        }
    }

    fn reference(&mut self, k: usize) -> StepInput<'_, f64> {
        self.t = k as f64 * self.ts;
        self.y_d = [self.t.sin(), self.t.cos()];
        StepInput {
            t: self.t,
            x: &self.x,
            y_d: &self.y_d,
            phi_d: None,
        }
    }

    fn integrate(&mut self, u: f64, ts: f64) {
        let x = &mut self.x[0];
        for _ in 0..SUB {
            *x += ts / SUB as f64 * (0.5 * *x * *x + 1.5 * x.sin() + 0.1 * self.t.sin() + u);
        }
    }
}

impl<C: for<'a> SampledControl<f64, Input<'a> = StepInput<'a, f64>>> Loop<C> for FirstOrderPlant {
    fn input(&mut self, k: usize) -> StepInput<'_, f64> {
        self.reference(k)
    }
    fn apply(&mut self, applied: &[f64], ts: f64) {
        self.integrate(applied[0], ts);
    }
}

#[test]
fn the_law_through_the_step_shape() {
    let spec = design::FirstOrderSpec {
        source: RegressorSource::Desired,
        theta_box: ParamBox::new(Vector2::new(-2.0, 0.0), Vector2::new(2.0, 3.0)).unwrap(),
        gamma: AdaptationRate::new(Vector2::new(5.0, 5.0)).unwrap(),
        gains: Gains::new(10.0, 0.01),
        delta_phi: DeltaPhi::Computed,
    };
    let d = design::first_order(Square, spec).unwrap();
    let (ctrl, bound) = (d.controller, d.report.predicted_final_e1);
    let ts = 1e-3;
    let mut plant = FirstOrderPlant::new(0.2, ts);
    let mut state = ctrl.initial_state(&[0.0, 1.0], &plant.x, &[0.0]).unwrap();
    let run = drive(&ctrl, &mut state, &mut plant, 5000, ts);
    assert_eq!(run.width, 1);
    assert!(run.statuses.iter().all(|s| *s == Status::Ok));
    assert!((plant.x[0] - plant.t.sin()).abs() < 2.0 * bound);
    assert!(ctrl.theta_box().contains(state.theta_hat.as_slice()));
    assert_eq!(state.faults, 0);
}

#[test]
fn the_pid_through_the_step_shape() {
    let mut gains = PidGains::pole_placement(1, 20.0).unwrap();
    gains.u_limits = Some((-50.0, 50.0));
    let pid = Pid::new(gains).unwrap();
    let ts = 1e-3;
    let mut plant = FirstOrderPlant::new(0.2, ts);
    let mut state = pid.initial_state(plant.x[0]);
    let run = drive(&pid, &mut state, &mut plant, 5000, ts);
    assert_eq!(run.width, 1);
    assert!(run.statuses.iter().all(|s| s.is_ok()));
    // A PI without model compensation: tracking, but not to the law's accuracy.
    assert!((plant.x[0] - plant.t.sin()).abs() < 0.05);
    assert_eq!(state.faults, 0);
}

// ---------------------------------------------------------------------------
// The backstepping law of §5 on a plant with first-order input dynamics.

/// `φ(x) = [x, 1]`, `φ_u(x, u) = [u, x]`, `δ = 0.1`, `δ_u = 0.2`.
struct Tiny;
impl Model<f64> for Tiny {
    fn num_params(&self) -> usize {
        2
    }
    fn regressor(&self, x: &[f64], phi: &mut [f64]) {
        phi[0] = x[0];
        phi[1] = 1.0;
    }
    fn delta_bound(&self, _t: f64, _x: &[f64]) -> f64 {
        0.1
    }
}
impl InputModel<f64> for Tiny {
    fn input_regressor(&self, x: &[f64], u: f64, phi_u: &mut [f64]) {
        phi_u[0] = u;
        phi_u[1] = x[0];
    }
    fn input_delta_bound(&self, _t: f64, _x: &[f64], _u: f64) -> f64 {
        0.2
    }
    fn regressor_rate(&self, _x_d: &[f64], x_d_dot: &[f64], phi_d_dot: &mut [f64]) {
        phi_d_dot[0] = x_d_dot[0];
        phi_d_dot[1] = 0.0;
    }
}

/// `ẋ = θᵀφ(x) + u`, `u̇ = θᵀφ_u(x, u) + v` with θ = [0.5, −0.3], tracking
/// `y_d = 0.5 sin t` (with its first two derivatives).
struct InputPlant {
    x: [f64; 1],
    u: f64,
    y_d: [f64; 3],
    t: f64,
    ts: f64,
}

impl Loop<dcarc::SBackstepping<f64, Tiny, 1, 2, 0>> for InputPlant {
    fn input(&mut self, k: usize) -> BacksteppingInput<'_, f64> {
        self.t = k as f64 * self.ts;
        let t = self.t;
        self.y_d = [0.5 * t.sin(), 0.5 * t.cos(), -0.5 * t.sin()];
        BacksteppingInput {
            t,
            x: &self.x,
            u: self.u,
            y_d: &self.y_d,
            phi_d: None,
            phi_d_dot: None,
        }
    }
    fn apply(&mut self, applied: &[f64], ts: f64) {
        let (theta, v, h) = ([0.5, -0.3], applied[0], ts / SUB as f64);
        for _ in 0..SUB {
            let (x, u) = (self.x[0], self.u);
            self.x[0] += h * (theta[0] * x + theta[1] + u);
            self.u += h * (theta[0] * u + theta[1] * x + v);
        }
    }
}

#[test]
fn the_backstepping_law_through_the_step_shape() {
    let spec: BacksteppingSpec<'static, f64, U2, Const<0>, Const<0>> = BacksteppingSpec {
        alpha: NormalFormSpec {
            source: RegressorSource::Desired,
            theta_box: ParamBox::new(Vector2::new(-1.0, -1.0), Vector2::new(1.0, 1.0)).unwrap(),
            gamma: AdaptationRate::new(Vector2::new(1.0, 0.1)).unwrap(),
            gains: Gains {
                k: 2.0,
                epsilon: 0.5,
                k_s1: Some(4.0),
                robust: RobustForm::Tanh,
                h_bound: HBound::Given(3.0),
            },
            l_bar: &[],
            compensator: Compensator::none(Const::<0>),
            q_xi: None,
            k_q: None,
            delta_phi: &[0.0],
        },
        epsilon_u: 0.5,
        k_su: None,
        robust_u: RobustForm::Tanh,
        h_u_bound: HBound::Elementwise,
        delta_phi_u3: 0.0,
        delta_phi_u4: 0.0,
        d_1: None,
        d_2: None,
        d_3: None,
        alpha_s_xi_bound: None,
    };
    let d = backstepping(Tiny, spec, U1, Const::<0>).unwrap();
    let (ctrl, bound) = (d.controller, d.report.predicted_final_e1);
    let ts = 1e-3;
    let mut plant = InputPlant {
        x: [0.1],
        u: 0.0,
        y_d: [0.0; 3],
        t: 0.0,
        ts,
    };
    let mut state = ctrl.initial_state(&[0.0, 0.0], &plant.x, &[0.0]).unwrap();
    let run = drive(&ctrl, &mut state, &mut plant, 10_000, ts);
    assert_eq!(run.width, 1);
    assert!(run.statuses.iter().all(|s| *s == Status::Ok));
    // Theorem 4's final bound (56), and the run does much better than it.
    let e = (plant.x[0] - 0.5 * plant.t.sin()).abs();
    assert!(e < bound && e < 0.1, "{e} {bound}");
    assert!(ctrl
        .alpha_layer()
        .theta_box()
        .contains(state.theta_hat.as_slice()));
    assert_eq!(state.faults, 0);
}

// ---------------------------------------------------------------------------
// A manipulator law (DCARC, (R7)) on one prismatic joint.

/// `m q̈ + f q̇ = τ`, θ = [m, f], `Y(q, v, w, a) = [a, w]`.
struct Axis;
impl ArmModel<f64> for Axis {
    fn joints(&self) -> usize {
        1
    }
    fn num_params(&self) -> usize {
        2
    }
    fn regressor(&self, _q: &[f64], _v: &[f64], w: &[f64], a: &[f64], y: &mut [f64]) {
        y[0] = a[0];
        y[1] = w[0];
    }
}

/// The true axis (m = 1.3, f = 0.2, a disturbance 0.1 cos t) tracking `q_d = sin t`.
struct AxisPlant {
    q: [f64; 1],
    dq: [f64; 1],
    reference: [[f64; 1]; 3],
    t: f64,
    ts: f64,
}

impl Loop<dcarc::SArmController<f64, Axis, 1, 2>> for AxisPlant {
    fn input(&mut self, k: usize) -> ArmInput<'_, f64> {
        self.t = k as f64 * self.ts;
        let t = self.t;
        self.reference = [[t.sin()], [t.cos()], [-t.sin()]];
        let [q_d, dq_d, ddq_d] = &self.reference;
        ArmInput {
            t,
            q: &self.q,
            dq: &self.dq,
            q_d,
            dq_d,
            ddq_d,
            y_d: None,
        }
    }
    fn apply(&mut self, applied: &[f64], ts: f64) {
        let (m, f, h) = (1.3, 0.2, ts / SUB as f64);
        for _ in 0..SUB {
            let ddq = (applied[0] - f * self.dq[0] + 0.1 * self.t.cos()) / m;
            self.q[0] += h * self.dq[0];
            self.dq[0] += h * ddq;
        }
    }
}

#[test]
fn a_manipulator_law_through_the_step_shape() {
    let theta_box = ParamBox::new(Vector2::new(0.5, 0.0), Vector2::new(2.0, 1.0)).unwrap();
    let mut gains = ArmGains::new(Vector1::new(20.0), Matrix1::new(10.0), Vector1::new(0.01));
    gains.delta = Vector1::new(0.1);
    let spec = ArmSpec::new(
        ArmLaw::Dcarc,
        theta_box,
        Vector2::new(1.0, 0.5),
        AdaptationRate::new(Vector2::new(5.0, 5.0)).unwrap(),
        gains,
    );
    let ctrl = ArmController::new(Axis, spec).unwrap();
    let ts = 1e-3;
    let mut plant = AxisPlant {
        q: [0.1],
        dq: [0.0],
        reference: [[0.0]; 3],
        t: 0.0,
        ts,
    };
    let mut state = ctrl.initial_state(None).unwrap();
    let run = drive(&ctrl, &mut state, &mut plant, 3000, ts);
    assert_eq!(run.width, 1);
    assert!(run.statuses.iter().all(|s| *s == Status::Ok));
    assert!((plant.q[0] - plant.t.sin()).abs() < 5e-3);
    assert!(ctrl.theta_box().contains(state.theta_hat.as_slice()));
    assert_eq!(state.faults, 0);
}

/// The trait's step is the inherent one: the same applied input and the same
/// state, bit for bit (the law; the other three delegate the same way).
#[test]
fn the_trait_step_is_the_inherent_step() {
    let spec = design::FirstOrderSpec {
        source: RegressorSource::Measured,
        theta_box: ParamBox::new(Vector2::new(-2.0, 0.0), Vector2::new(2.0, 3.0)).unwrap(),
        gamma: AdaptationRate::new(Vector2::new(5.0, 5.0)).unwrap(),
        gains: Gains::new(10.0, 0.01),
        delta_phi: DeltaPhi::Computed,
    };
    let ctrl = design::first_order(Square, spec).unwrap().controller;
    let ts = 1e-3;
    let (mut a, mut b) = (FirstOrderPlant::new(0.3, ts), FirstOrderPlant::new(0.3, ts));
    let mut sa = ctrl.initial_state(&[0.0, 1.0], &a.x, &[0.0]).unwrap();
    let mut sb = sa.clone();
    let (mut oa, mut ob) = (ctrl.new_output(), ctrl.new_output());
    for k in 0..2000 {
        let ua = ctrl.step(&mut sa, &a.reference(k), ts, &mut oa);
        let status = SampledControl::step(&ctrl, &mut sb, &b.reference(k), ts, &mut ob);
        let ub = SampledControl::applied(&ctrl, &ob)[0];
        assert_eq!(status, ob.status);
        assert_eq!(ua.to_bits(), ub.to_bits());
        a.integrate(ua, ts);
        b.integrate(ub, ts);
    }
    assert_eq!(sa, sb);
}
