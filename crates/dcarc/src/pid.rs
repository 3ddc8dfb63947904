//! A PID controller, the industrial default the comparative study measures
//! ARC and DCARC against (docs/theory.md §7).
//!
//! ```text
//! e    = y_d − y                                  (reference minus measured output)
//! u_P  = k_p e
//! u_I  = I,            dI/dt = k_i e + (u − ū)/T_t      (back-calculation anti-windup)
//! u_D  = −k_d ẏ_f,     ẏ_f = (y − x_f)/T_f,  dx_f/dt = ẏ_f (derivative on measurement,
//!                                                       first-order filter 1/(1 + s T_f))
//! ū    = u_P + u_I + u_D,   u = sat(ū)
//! ```
//!
//! | code      | symbol | meaning                                   |
//! |-----------|--------|-------------------------------------------|
//! | `kp`      | k_p    | proportional gain                         |
//! | `ki`      | k_i    | integral gain                             |
//! | `kd`      | k_d    | derivative gain                           |
//! | `t_f`     | T_f    | derivative filter time constant           |
//! | `t_t`     | T_t    | anti-windup tracking time constant        |
//! | `integral`| I      | integral term (state)                     |
//! | `x_f`     | x_f    | derivative filter state (state)           |
//!
//! Derivative on measurement avoids the derivative kick of a reference
//! step; the back-calculation term bleeds the integrator while the output
//! is saturated, so it does not wind up.
//!
//! Tuning rule ([`PidGains::pole_placement`]): for the nominal plant
//! `y⁽ⁿ⁾ = u` (the known chain of integrators of the normal form, with all
//! of φᵀθ treated as disturbance), place every closed-loop pole at `−ω`:
//! n = 1 (PI): `s² + k_p s + k_i = (s+ω)²` ⇒ `k_p = 2ω, k_i = ω², k_d = 0`;
//! n = 2: `s³ + k_d s² + k_p s + k_i = (s+ω)³` ⇒ `k_d = 3ω, k_p = 3ω², k_i = ω³`.
//! Then `T_f = T_d/N` with `T_d = k_d/k_p` and `N = 10`, and
//! `T_t = √(T_i T_d)` with `T_i = k_p/k_i` (Åström & Hägglund), or `T_t = T_i`
//! when `k_d = 0`.

use crate::error::{DesignError, Param};
use crate::scalar::{c, to_f64, Real};
use crate::step::{Fault, FaultInput, SampledControl, Status, StepInput};

/// PID gains and options.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PidGains<T> {
    /// k_p ≥ 0.
    pub kp: T,
    /// k_i ≥ 0.
    pub ki: T,
    /// k_d ≥ 0.
    pub kd: T,
    /// T_f > 0 (used when k_d > 0).
    pub t_f: T,
    /// T_t > 0 (used with input limits).
    pub t_t: T,
    /// Actuator limits (u_min, u_max).
    pub u_limits: Option<(T, T)>,
}

impl<T: Real> PidGains<T> {
    /// The documented tuning rule: all closed-loop poles of the nominal chain
    /// of integrators `y⁽ⁿ⁾ = u` at `−ω` (n = 1 or 2).
    pub fn pole_placement(n: usize, omega: T) -> Result<Self, DesignError> {
        if !(omega.is_finite() && omega > T::zero()) {
            return Err(DesignError::InvalidValue {
                param: Param::PidOmega,
                name: "omega",
                index: None,
                value: to_f64(omega),
                rule: "must be finite and > 0",
            });
        }
        let w = omega;
        let (kp, ki, kd) = match n {
            1 => (c::<T>(2.0) * w, w * w, T::zero()),
            2 => (c::<T>(3.0) * w * w, w * w * w, c::<T>(3.0) * w),
            _ => {
                return Err(DesignError::Dimension {
                    name: "plant order for the PID pole-placement rule (1 or 2)",
                    expected: 2,
                    found: n,
                })
            }
        };
        let ti = kp / ki;
        let (t_f, t_t) = if kd > T::zero() {
            let td = kd / kp;
            (td / c::<T>(10.0), (ti * td).sqrt())
        } else {
            (T::one() / (c::<T>(10.0) * w), ti)
        };
        Ok(Self {
            kp,
            ki,
            kd,
            t_f,
            t_t,
            u_limits: None,
        })
    }
}

/// The PID state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PidState<T> {
    /// Integral term I.
    pub integral: T,
    /// Derivative filter state x_f.
    pub x_f: T,
    /// Last valid u.
    pub last_u: T,
    /// Number of faulted steps.
    pub faults: u64,
}

/// One PID step's output with its terms.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PidOutput<T> {
    /// Applied u.
    pub u: T,
    /// Unsaturated ū.
    pub u_unsat: T,
    /// k_p e.
    pub p: T,
    /// I.
    pub i: T,
    /// −k_d ẏ_f.
    pub d: T,
    /// e = y_d − y.
    pub e: T,
    /// dI/dt.
    pub integral_dot: T,
    /// dx_f/dt.
    pub x_f_dot: T,
    /// Outcome.
    pub status: Status,
}

/// A validated PID controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pid<T> {
    gains: PidGains<T>,
    fault_input: FaultInput<T>,
}

impl<T: Real> Pid<T> {
    /// Validates the gains: finite, non-negative gains; `T_f, T_t > 0`; `u_min < u_max`.
    pub fn new(gains: PidGains<T>) -> Result<Self, DesignError> {
        for (param, v) in [
            (Param::PidKp, gains.kp),
            (Param::PidKi, gains.ki),
            (Param::PidKd, gains.kd),
        ] {
            if !(v.is_finite() && v >= T::zero()) {
                return Err(DesignError::InvalidValue {
                    param,
                    name: param.name(),
                    index: None,
                    value: to_f64(v),
                    rule: "must be finite and >= 0",
                });
            }
        }
        for (param, v) in [(Param::PidTF, gains.t_f), (Param::PidTT, gains.t_t)] {
            if !(v.is_finite() && v > T::zero()) {
                return Err(DesignError::InvalidValue {
                    param,
                    name: param.name(),
                    index: None,
                    value: to_f64(v),
                    rule: "must be finite and > 0",
                });
            }
        }
        if let Some((lo, hi)) = gains.u_limits {
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(DesignError::Condition {
                    param: Param::ULimits,
                    name: "input limits: u_min < u_max, both finite",
                    lhs: to_f64(lo),
                    rhs: to_f64(hi),
                });
            }
        }
        Ok(Self {
            gains,
            fault_input: FaultInput::HoldLast,
        })
    }

    /// What `u` to output on a fault.
    pub fn with_fault_input(mut self, f: FaultInput<T>) -> Self {
        self.fault_input = f;
        self
    }

    /// The gains.
    pub fn gains(&self) -> &PidGains<T> {
        &self.gains
    }

    /// Initial state: I = 0, filter at the initial measurement (no derivative kick).
    pub fn initial_state(&self, y0: T) -> PidState<T> {
        PidState {
            integral: T::zero(),
            x_f: y0,
            last_u: T::zero(),
            faults: 0,
        }
    }

    /// A zeroed output buffer (the counterpart of [`crate::Controller::new_output`]).
    pub fn new_output(&self) -> PidOutput<T> {
        let z = T::zero();
        PidOutput {
            u: z,
            u_unsat: z,
            p: z,
            i: z,
            d: z,
            e: z,
            integral_dot: z,
            x_f_dot: z,
            status: Status::Ok,
        }
    }

    /// Evaluates the PID at the current state into `out`, with the
    /// continuous-time derivatives `dI/dt` and `dx_f/dt`; the same step shape
    /// as [`crate::Controller::evaluate`]. Reads the measured output
    /// `y = input.x[0]` and the reference `y_d = input.y_d[0]` (`t` and
    /// `phi_d` are not used).
    ///
    /// A non-finite `y` or `y_d`, or an empty `x` or `y_d`, gives
    /// `out.status = Status::Fault(..)`, `out.u` from the [`FaultInput`]
    /// policy and zero terms.
    pub fn evaluate(&self, state: &PidState<T>, input: &StepInput<'_, T>, out: &mut PidOutput<T>) {
        let (y, y_d) = match (input.x.first(), input.y_d.first()) {
            (Some(&y), Some(&y_d)) => (y, y_d),
            _ => return self.fault(state, out, Fault::BadInputLength),
        };
        if !y.is_finite() || !y_d.is_finite() {
            let f = if y.is_finite() {
                Fault::NonFiniteReference
            } else {
                Fault::NonFiniteMeasurement
            };
            return self.fault(state, out, f);
        }
        let g = &self.gains;
        let e = y_d - y;
        let ydot_f = (y - state.x_f) / g.t_f;
        let p = g.kp * e;
        let i = state.integral;
        let d = -g.kd * ydot_f;
        let u_unsat = p + i + d;
        let (u, status) = match g.u_limits {
            Some((_, hi)) if u_unsat > hi => (hi, Status::Saturated),
            Some((lo, _)) if u_unsat < lo => (lo, Status::Saturated),
            _ => (u_unsat, Status::Ok),
        };
        // Back-calculation: bleed the integrator by (u − ū)/T_t while saturated.
        let integral_dot = g.ki * e + (u - u_unsat) / g.t_t;
        *out = PidOutput {
            u,
            u_unsat,
            p,
            i,
            d,
            e,
            integral_dot,
            x_f_dot: ydot_f,
            status,
        };
    }

    #[cold]
    fn fault(&self, state: &PidState<T>, out: &mut PidOutput<T>, f: Fault) {
        *out = PidOutput {
            u: self.fault_input.output(state.last_u, self.gains.u_limits),
            status: Status::Fault(f),
            ..self.new_output()
        };
    }

    /// Discrete update after [`Self::evaluate`]: `I ← I + T_s dI/dt`, and the
    /// filter's exact zero-order-hold update `x_f ← x_f + (1 − e^{−T_s/T_f})(y − x_f)`.
    pub fn advance(&self, state: &mut PidState<T>, out: &PidOutput<T>, ts: T) {
        if let Status::Fault(_) = out.status {
            state.faults += 1;
            return;
        }
        state.integral += ts * out.integral_dot;
        let a = T::one() - (-ts / self.gains.t_f).exp();
        // out.x_f_dot · T_f = y − x_f
        state.x_f += a * out.x_f_dot * self.gains.t_f;
        state.last_u = out.u;
    }

    /// One sampled-data step: [`Self::evaluate`] into `out`, then
    /// [`Self::advance`]. Returns `out.u`; the same step shape as
    /// [`crate::Controller::step`].
    pub fn step(
        &self,
        state: &mut PidState<T>,
        input: &StepInput<'_, T>,
        ts: T,
        out: &mut PidOutput<T>,
    ) -> T {
        self.evaluate(state, input, out);
        self.advance(state, out, ts);
        out.u
    }
}

/// The PID's step shape: [`StepInput`] in (`x[0]` = y, `y_d[0]`), `u` (one entry) applied.
impl<T: Real> SampledControl<T> for Pid<T> {
    type State = PidState<T>;
    type Input<'a> = StepInput<'a, T>;
    type Output = PidOutput<T>;

    fn new_output(&self) -> Self::Output {
        Pid::new_output(self)
    }

    fn evaluate(&self, state: &Self::State, input: &StepInput<'_, T>, out: &mut Self::Output) {
        Pid::evaluate(self, state, input, out)
    }

    fn step(
        &self,
        state: &mut Self::State,
        input: &StepInput<'_, T>,
        ts: T,
        out: &mut Self::Output,
    ) -> Status {
        Pid::step(self, state, input, ts, out);
        out.status
    }

    fn applied<'o>(&self, out: &'o Self::Output) -> &'o [T] {
        core::slice::from_ref(&out.u)
    }
}
