//! The controller kinds behind one small trait, as the loops run them.
//!
//! Each kind owns the core controller, its state and its output buffer, and
//! translates the core's output into the run's [`Terms`]. The sampled loop
//! calls the core's `step` — the function firmware calls — and the
//! continuous loop its `evaluate`, whose rates are integrated with the plant.

use super::observe::{BacksteppingTerms, Terms};
use super::setup::{
    BacksteppingController, DynBacksteppingOutput, DynBacksteppingState, DynController, DynOutput,
    DynState, LoopController, Setup,
};
use crate::sim::SimError;
use dcarc::backstepping::BacksteppingInput;
use dcarc::nalgebra::Dyn;
use dcarc::pid::{Pid, PidOutput, PidState};
use dcarc::{Controller, ParamBox, SampledControl, StepInput};

/// A controller with its state, as the loops drive it.
pub(crate) trait Control {
    /// Number of controller states integrated with the plant in continuous mode.
    fn cstate_len(&self) -> usize;
    /// Writes the controller states into `z` (continuous mode).
    fn store(&self, z: &mut [f64]);
    /// Reads the controller states from `z` (continuous mode).
    fn load(&mut self, z: &[f64]);
    /// The rates of the controller states after [`Control::evaluate`].
    fn cstate_dot(&self, dz: &mut [f64]);
    /// The continuous-time law at the plant state `x` (`[x | u]` with input
    /// dynamics) and reference `y_d`, state unchanged.
    fn evaluate(&mut self, t: f64, x: &[f64], y_d: &[f64], terms: &mut Terms);
    /// One sampled-data step: the core's `step` (law and discrete update).
    fn step(
        &mut self,
        t: f64,
        x: &[f64],
        y_d: &[f64],
        phi_d: Option<&[f64]>,
        ts: f64,
        terms: &mut Terms,
    );
    /// θ̂ (empty for PID).
    fn theta_hat(&self) -> &[f64];
    /// The compensator state `x_c` (empty for PID and without compensator).
    fn x_c(&self) -> &[f64];
    /// The box θ̂ is projected onto, if it is.
    fn projection_box(&self) -> Option<&ParamBox<f64, Dyn>>;
    /// The Lyapunov function from the TRUE plant state `xs` (`e` its error,
    /// `y_d` the reference at `t`): V_s (½z² for n = 1), V_st = V_s + ½z_u²
    /// for backstepping, NaN for PID.
    fn lyapunov(&mut self, setup: &Setup, t: f64, e: &[f64], xs: &[f64], y_d: &[f64]) -> f64;
}

/// Builds the running controller of `setup` from the initial plant state
/// (`x` gets the input state `u(0)` appended for backstepping).
pub(crate) fn start(
    setup: &Setup,
    x: &mut Vec<f64>,
    y_d0: &[f64],
) -> Result<Box<dyn Control>, SimError> {
    let n = setup.plan.order();
    let init = |e: dcarc::DesignError| SimError::InitialState(e.to_string());
    if let Some(bs) = &setup.backstepping {
        let ctrl = bs.controller.clone();
        let state = ctrl
            .initial_state(&setup.theta_hat0, x, &y_d0[..n])
            .map_err(init)?;
        let mut out = ctrl.new_output();
        // u(0): given, or α(0) (z_u(0) = 0).
        let u0 = match setup.plan.plant.input.as_ref().and_then(|i| i.u0) {
            Some(u0) => u0,
            None => {
                let mut yd = vec![0.0; n + 2];
                setup.reference.eval(0.0, &mut yd);
                let input = BacksteppingInput {
                    t: 0.0,
                    x,
                    u: 0.0,
                    y_d: &yd,
                    phi_d: None,
                    phi_d_dot: None,
                };
                ctrl.evaluate(&state, &input, &mut out);
                out.alpha
            }
        };
        x.push(u0);
        return Ok(Box::new(BacksteppingRun {
            true_out: ctrl.new_output(),
            ctrl,
            state,
            out,
            n,
        }));
    }
    Ok(match &setup.controller {
        LoopController::Law(ctrl) => {
            let state = ctrl
                .initial_state(&setup.theta_hat0, x, &y_d0[..n])
                .map_err(init)?;
            Box::new(Stepped {
                out: ctrl.new_output(),
                ctrl: ctrl.clone(),
                state,
                projects: setup.projects(),
            })
        }
        LoopController::Pid(pid) => Box::new(Stepped {
            ctrl: *pid,
            state: pid.initial_state(x[0]),
            out: pid.new_output(),
            projects: false,
        }),
    })
}

/// What the loops need of a core controller beyond its step shape
/// ([`SampledControl`]): its run's terms, and which of its states the
/// continuous mode integrates with the plant.
trait Driven: for<'a> SampledControl<f64, Input<'a> = StepInput<'a, f64>> {
    /// The output's `u` and terms, as the run reports them.
    fn terms(out: &Self::Output, tm: &mut Terms);
    /// The controller states integrated in continuous mode.
    fn cstate_len(state: &Self::State) -> usize;
    /// Writes them into `z`.
    fn store(state: &Self::State, z: &mut [f64]);
    /// Reads them from `z`.
    fn load(state: &mut Self::State, z: &[f64]);
    /// Their rates, from an evaluated output.
    fn cstate_dot(out: &Self::Output, dz: &mut [f64]);
    /// θ̂ (empty without one).
    fn theta_hat(state: &Self::State) -> &[f64];
    /// The compensator state.
    fn x_c(state: &Self::State) -> &[f64];
    /// The parameter box.
    fn theta_box(&self) -> Option<&ParamBox<f64, Dyn>>;
    /// V from the true error (NaN without a guarantee).
    fn lyapunov(setup: &Setup, state: &Self::State, e: &[f64]) -> f64;
}

/// θ̂ then x_c: the controller part of the continuous-mode ODE state.
fn store_parts(theta_hat: &[f64], x_c: &[f64], z: &mut [f64]) {
    let p = theta_hat.len();
    z[..p].copy_from_slice(theta_hat);
    z[p..].copy_from_slice(x_c);
}

fn load_parts(theta_hat: &mut [f64], x_c: &mut [f64], z: &[f64]) {
    let p = theta_hat.len();
    theta_hat.copy_from_slice(&z[..p]);
    x_c.copy_from_slice(&z[p..]);
}

/// The ARC/DCARC family (ARC, DCARC, DRC, AC, DC-AC).
impl Driven for DynController {
    fn terms(out: &DynOutput, tm: &mut Terms) {
        tm.u = out.u;
        tm.alpha = out.alpha;
        tm.alpha_f = out.alpha_f;
        tm.alpha_s1 = out.alpha_s1;
        tm.alpha_s2 = out.alpha_s2;
        tm.xi = out.xi;
        tm.h = out.h;
        tm.k_s1 = out.k_s1;
        tm.delta_phi = out.delta_phi;
        tm.status = out.status;
        tm.tau.clear();
        tm.tau.extend_from_slice(out.tau.as_slice());
        tm.phi.clear();
        tm.phi.extend_from_slice(out.phi.as_slice());
    }

    fn x_c(state: &DynState) -> &[f64] {
        state.x_c.as_slice()
    }

    fn cstate_len(state: &DynState) -> usize {
        state.theta_hat.len() + state.x_c.len()
    }

    fn store(state: &DynState, z: &mut [f64]) {
        store_parts(state.theta_hat.as_slice(), state.x_c.as_slice(), z);
    }

    fn load(state: &mut DynState, z: &[f64]) {
        load_parts(state.theta_hat.as_mut_slice(), state.x_c.as_mut_slice(), z);
    }

    fn cstate_dot(out: &DynOutput, dz: &mut [f64]) {
        store_parts(out.theta_hat_dot.as_slice(), out.x_c_dot.as_slice(), dz);
    }

    fn theta_hat(state: &DynState) -> &[f64] {
        state.theta_hat.as_slice()
    }

    fn theta_box(&self) -> Option<&ParamBox<f64, Dyn>> {
        Some(Controller::theta_box(self))
    }

    fn lyapunov(setup: &Setup, state: &DynState, e: &[f64]) -> f64 {
        setup.lyapunov_value(e, state.x_c.as_slice())
    }
}

/// The PID baseline; its integral and filter states are the continuous states.
impl Driven for Pid<f64> {
    fn terms(o: &PidOutput<f64>, tm: &mut Terms) {
        tm.u = o.u;
        tm.alpha = o.u_unsat;
        tm.alpha_f = 0.0;
        tm.alpha_s1 = o.p + o.i + o.d;
        tm.alpha_s2 = 0.0;
        tm.xi = -o.e;
        tm.h = 0.0;
        tm.k_s1 = 0.0;
        tm.delta_phi = 0.0;
        tm.status = o.status;
        tm.tau.clear();
    }

    fn cstate_len(_: &PidState<f64>) -> usize {
        2
    }

    fn store(state: &PidState<f64>, z: &mut [f64]) {
        z[0] = state.integral;
        z[1] = state.x_f;
    }

    fn load(state: &mut PidState<f64>, z: &[f64]) {
        state.integral = z[0];
        state.x_f = z[1];
    }

    fn cstate_dot(out: &PidOutput<f64>, dz: &mut [f64]) {
        dz[0] = out.integral_dot;
        dz[1] = out.x_f_dot;
    }

    fn theta_hat(_: &PidState<f64>) -> &[f64] {
        &[]
    }

    fn x_c(_: &PidState<f64>) -> &[f64] {
        &[]
    }

    fn theta_box(&self) -> Option<&ParamBox<f64, Dyn>> {
        None
    }

    fn lyapunov(_: &Setup, _: &PidState<f64>, _: &[f64]) -> f64 {
        f64::NAN
    }
}

/// A core controller with its state and output, driven through its step shape.
struct Stepped<C: Driven> {
    ctrl: C,
    state: C::State,
    out: C::Output,
    /// θ̂ is projected onto the box (not for AC/DC-AC).
    projects: bool,
}

impl<C: Driven> Control for Stepped<C> {
    fn cstate_len(&self) -> usize {
        C::cstate_len(&self.state)
    }

    fn store(&self, z: &mut [f64]) {
        C::store(&self.state, z);
    }

    fn load(&mut self, z: &[f64]) {
        C::load(&mut self.state, z);
    }

    fn cstate_dot(&self, dz: &mut [f64]) {
        C::cstate_dot(&self.out, dz);
    }

    fn evaluate(&mut self, t: f64, x: &[f64], y_d: &[f64], terms: &mut Terms) {
        let input = StepInput {
            t,
            x,
            y_d,
            phi_d: None,
        };
        self.ctrl.evaluate(&self.state, &input, &mut self.out);
        C::terms(&self.out, terms);
    }

    fn step(
        &mut self,
        t: f64,
        x: &[f64],
        y_d: &[f64],
        phi_d: Option<&[f64]>,
        ts: f64,
        terms: &mut Terms,
    ) {
        let input = StepInput { t, x, y_d, phi_d };
        self.ctrl.step(&mut self.state, &input, ts, &mut self.out);
        C::terms(&self.out, terms);
    }

    fn theta_hat(&self) -> &[f64] {
        C::theta_hat(&self.state)
    }

    fn x_c(&self) -> &[f64] {
        C::x_c(&self.state)
    }

    fn projection_box(&self) -> Option<&ParamBox<f64, Dyn>> {
        self.ctrl.theta_box().filter(|_| self.projects)
    }

    fn lyapunov(&mut self, setup: &Setup, _t: f64, e: &[f64], _xs: &[f64], _y_d: &[f64]) -> f64 {
        C::lyapunov(setup, &self.state, e)
    }
}

/// The §5 backstepping law; `true_out` is the law at the true state (for V_st).
struct BacksteppingRun {
    ctrl: BacksteppingController,
    state: DynBacksteppingState,
    out: DynBacksteppingOutput,
    true_out: DynBacksteppingOutput,
    n: usize,
}

impl BacksteppingRun {
    fn input<'a>(&self, t: f64, x: &'a [f64], y_d: &'a [f64]) -> BacksteppingInput<'a, f64> {
        BacksteppingInput {
            t,
            x: &x[..self.n],
            u: x[self.n],
            y_d,
            phi_d: None,
            phi_d_dot: None,
        }
    }

    /// `u` is the plant's input state; `alpha…` are the α layer's (the desired u).
    fn terms(&self, u: f64, tm: &mut Terms) {
        let out = &self.out;
        // The α layer's terms as the ARC family reports them, then what the
        // input layer owns: u, α, ξ, the status and τ of (53).
        <DynController as Driven>::terms(&out.alpha_layer, tm);
        tm.u = u;
        tm.alpha = out.alpha;
        tm.xi = out.xi;
        tm.status = out.status;
        tm.tau.clear();
        tm.tau.extend_from_slice(out.tau.as_slice());
        tm.phi_ud.clear();
        tm.phi_ud.extend_from_slice(out.phi_ud.as_slice());
        tm.varphi_u.clear();
        tm.varphi_u.extend_from_slice(out.varphi_u.as_slice());
        tm.backstepping = Some(BacksteppingTerms {
            v: out.v,
            v_f: out.v_f,
            v_s1: out.v_s1,
            v_s2: out.v_s2,
            v_s3: out.v_s3,
            z_u: out.z_u,
            h_u: out.h_u,
            d_alpha_s_dxi: out.partials.d_xi,
        });
    }
}

impl Control for BacksteppingRun {
    fn cstate_len(&self) -> usize {
        self.state.theta_hat.len() + self.state.x_c.len()
    }

    fn store(&self, z: &mut [f64]) {
        store_parts(
            self.state.theta_hat.as_slice(),
            self.state.x_c.as_slice(),
            z,
        );
    }

    fn load(&mut self, z: &[f64]) {
        let s = &mut self.state;
        load_parts(s.theta_hat.as_mut_slice(), s.x_c.as_mut_slice(), z);
    }

    fn cstate_dot(&self, dz: &mut [f64]) {
        let (th, xc) = (&self.out.theta_hat_dot, &self.out.alpha_layer.x_c_dot);
        store_parts(th.as_slice(), xc.as_slice(), dz);
    }

    fn evaluate(&mut self, t: f64, x: &[f64], y_d: &[f64], terms: &mut Terms) {
        let input = self.input(t, x, y_d);
        self.ctrl.evaluate(&self.state, &input, &mut self.out);
        self.terms(x[self.n], terms);
    }

    fn step(
        &mut self,
        t: f64,
        x: &[f64],
        y_d: &[f64],
        _phi_d: Option<&[f64]>,
        ts: f64,
        terms: &mut Terms,
    ) {
        // The discrete step: the held v_k carries v_s3 of the clamped update.
        let input = self.input(t, x, y_d);
        self.ctrl.step(&mut self.state, &input, ts, &mut self.out);
        self.terms(x[self.n], terms);
    }

    fn theta_hat(&self) -> &[f64] {
        self.state.theta_hat.as_slice()
    }

    fn x_c(&self) -> &[f64] {
        self.state.x_c.as_slice()
    }

    fn projection_box(&self) -> Option<&ParamBox<f64, Dyn>> {
        Some(self.ctrl.theta_box())
    }

    fn lyapunov(&mut self, setup: &Setup, t: f64, e: &[f64], xs: &[f64], y_d: &[f64]) -> f64 {
        let input = self.input(t, xs, y_d);
        self.ctrl.evaluate(&self.state, &input, &mut self.true_out);
        let z_u = if self.true_out.is_ok() {
            self.true_out.z_u
        } else {
            f64::NAN
        };
        setup.lyapunov_value(e, self.state.x_c.as_slice()) + 0.5 * z_u * z_u
    }
}
