//! The step shape both controller classes drive: a core controller with its
//! state and output buffer, stepped and evaluated through the core's one
//! step shape (`dcarc::SampledControl`, which `dcarc::Controller` and
//! `dcarc::arm::ArmController` implement), the period of a step, and the
//! step status in words.

use crate::errors::guarded_holding_gil;
use dcarc::{Fault, SampledControl, Status};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// A core controller in the user's loop: the law, the state only
/// [`Driven::step`] changes, the output buffer every call writes, and T_s.
pub(super) struct Driven<C: SampledControl<f64>> {
    /// The designed controller (immutable).
    pub law: C,
    /// Its state between steps.
    pub state: C::State,
    /// The terms of the last `step`/`evaluate`.
    pub out: C::Output,
    /// T_s of `step` (`None`: a continuous-time scenario).
    pub ts: Option<f64>,
}

impl<C: SampledControl<f64>> Driven<C> {
    /// The controller `law` from `state`, with a zeroed output.
    pub fn new(law: C, state: C::State, ts: Option<f64>) -> Self {
        let out = law.new_output();
        Self {
            law,
            state,
            out,
            ts,
        }
    }

    /// The period of one step: `dt` if given, else T_s ([`step_period`]).
    pub fn period(&self, dt: Option<f64>) -> PyResult<f64> {
        step_period(dt, self.ts)
    }

    /// One sampled-data step over `ts` — the core's `step`, the function the
    /// simulator's sampled loop calls; returns the applied input.
    pub fn step(&mut self, input: &C::Input<'_>, ts: f64) -> PyResult<&[f64]> {
        let (law, state, out) = (&self.law, &mut self.state, &mut self.out);
        guarded_holding_gil("the step", || law.step(state, input, ts, out))?;
        Ok(self.law.applied(&self.out))
    }

    /// The continuous-time law at `state` (default: the current one), which
    /// it leaves unchanged — the core's `evaluate`; returns the applied input.
    pub fn evaluate(&mut self, state: Option<&C::State>, input: &C::Input<'_>) -> PyResult<&[f64]> {
        let st = state.unwrap_or(&self.state);
        let (law, out) = (&self.law, &mut self.out);
        guarded_holding_gil("evaluate", || law.evaluate(st, input, out))?;
        Ok(self.law.applied(&self.out))
    }

    /// Restarts from `state`, with a zeroed output.
    pub fn restart(&mut self, state: C::State) {
        self.state = state;
        self.out = self.law.new_output();
    }
}

/// The step status as a word: `"ok"`, `"saturated"` or `"fault: …"`.
pub(super) fn status_word(s: Status) -> String {
    match s {
        Status::Ok => "ok".to_string(),
        Status::Saturated => "saturated".to_string(),
        Status::Fault(f) => format!("fault: {}", fault_word(f)),
        _ => format!("{s:?}").to_lowercase(),
    }
}

fn fault_word(f: Fault) -> &'static str {
    use dcarc::Fault::*;
    match f {
        NonFiniteMeasurement => "non-finite measurement",
        NonFiniteReference => "non-finite reference",
        NonFiniteRegressor => "non-finite regressor",
        BadInputLength => "wrong input length",
        MissingDeltaPhi => "the model gave no delta_phi",
        NonFiniteOutput => "non-finite output",
        _ => "other fault",
    }
}

/// The period of one `step`: `dt` if given, else the controller's
/// `sample_period`; finite and > 0.
fn step_period(dt: Option<f64>, sample_period: Option<f64>) -> PyResult<f64> {
    match dt.or(sample_period) {
        Some(ts) if ts.is_finite() && ts > 0.0 => Ok(ts),
        Some(ts) => Err(PyValueError::new_err(format!(
            "dt: must be finite and > 0, got {ts}"
        ))),
        None => Err(PyValueError::new_err(
            "dt: this controller has no sample_period (its scenario is continuous); \
             pass step(..., dt=T_s) or build it with sample_period=T_s",
        )),
    }
}

/// `sample_period` as Python prints it.
pub(super) fn period(ts: Option<f64>) -> String {
    ts.map_or_else(|| "None".to_string(), |t| format!("{t:?}"))
}
