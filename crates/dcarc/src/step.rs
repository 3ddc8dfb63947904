//! The one step shape every single-input controller of the core shares.
//!
//! The ARC/DCARC law ([`crate::Controller`]) and the PID baseline
//! ([`crate::pid::Pid`]) read the same [`StepInput`], keep their state in a
//! separate struct and write every term into an output buffer allocated once.
//! Code that drives "a controller" — a firmware loop, the simulator, a timing
//! harness — is written once against this trait.

use crate::law::StepInput;
use crate::scalar::Real;

/// A sampled-data controller: immutable parameters (`self`), a state that
/// only [`SampledControl::step`] changes, and an output buffer.
pub trait SampledControl<T: Real> {
    /// What the controller keeps between steps.
    type State;
    /// `u` with every term and the step's status.
    type Output;

    /// A zeroed output buffer (create it once, outside the loop).
    fn new_output(&self) -> Self::Output;

    /// The continuous-time law at the current state, which it leaves
    /// unchanged; the output holds `u`, the terms and the state's rates.
    fn evaluate(&self, state: &Self::State, input: &StepInput<'_, T>, out: &mut Self::Output);

    /// One sampled-data step: the law, then the discrete update of the state
    /// over `ts`. Returns the applied `u`.
    fn step(
        &self,
        state: &mut Self::State,
        input: &StepInput<'_, T>,
        ts: T,
        out: &mut Self::Output,
    ) -> T;
}
