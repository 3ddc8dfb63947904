//! The one step shape every controller of the core shares, and what a step
//! reads and reports.
//!
//! The four controllers — the ARC/DCARC law ([`crate::Controller`], eq. (33)),
//! the PID baseline ([`crate::pid::Pid`], docs/theory.md §7), the §5
//! backstepping law ([`crate::Backstepping`], eq. (46)) and the manipulator
//! laws ([`crate::arm::ArmController`], (R3)–(R9)) — are split the same way:
//!
//! - the controller itself (`&self`): immutable, validated parameters;
//! - its **State** ([`SampledControl::State`]): what the law keeps between
//!   steps (θ̂, the compensator's `x_c`, the PID's integral and filter, the
//!   last valid input, the fault counter) — only [`SampledControl::step`]
//!   changes it;
//! - its **Input** ([`SampledControl::Input`]): what one step reads — time,
//!   measurement, reference, optionally tabulated regressors; borrowed
//!   slices, so building one per sample costs nothing. [`StepInput`] for the
//!   law and the PID, [`crate::BacksteppingInput`] (adds the input state `u`
//!   and `φ̇_d`), [`crate::ArmInput`] (joint positions, velocities and the
//!   reference's first two derivatives);
//! - its **Output** ([`SampledControl::Output`]): a buffer allocated once,
//!   outside the loop, by [`SampledControl::new_output`]; every step writes
//!   the applied input, every term of the law, the rates of the state and
//!   the step's [`Status`] into it.
//!
//! A step is the law at the current state, THEN the discrete update of the
//! state over the sample time `T_s` (docs/theory.md §1, §6): the law is
//! evaluated with the state of sample k, the state of sample k + 1 is
//! written afterwards. A step allocates nothing (for `Const` and `Dyn`
//! sizes alike: every buffer is in the output), and a step that faults
//! ([`Status::Fault`]) leaves the state untouched but for its fault counter.
//!
//! Code that drives "a controller" — a firmware loop, the simulator, a timing
//! harness — is written once against [`SampledControl`].

use crate::scalar::Real;

/// What one step of the normal-form law ([`crate::Controller`]) or the PID
/// ([`crate::pid::Pid`]) reads: time, measured state, reference and
/// optionally a tabulated `φ_d(t)`.
#[derive(Debug, Clone, Copy)]
pub struct StepInput<'a, T> {
    /// Time `t`.
    pub t: T,
    /// Measured state `x = [x_1 … x_n]`.
    pub x: &'a [T],
    /// Reference and derivatives `[y_d, ẏ_d, …, y_d^(n)]` (at least n + 1 entries).
    pub y_d: &'a [T],
    /// `φ_d(t)` read from an off-line table (Remark 2 (i)); `None` ⇒ the law
    /// evaluates `φ(x_d(t))` on-line. Ignored by ARC.
    pub phi_d: Option<&'a [T]>,
}

/// What input a controller outputs when a step reports a fault.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum FaultInput<T> {
    /// Hold the last valid input (zero before the first valid step).
    HoldLast,
    /// Output a configured safe value.
    Value(T),
}

impl<T: Real> FaultInput<T> {
    /// The input to apply on a faulted step: the last valid one, or the
    /// configured value clipped to the actuator limits (so that a safe value
    /// configured outside `[u_min, u_max]` never reaches the actuator).
    ///
    /// ```
    /// use dcarc::FaultInput;
    /// assert_eq!(FaultInput::Value(5.0).output(1.0, Some((-2.0, 2.0))), 2.0);
    /// assert_eq!(FaultInput::<f64>::HoldLast.output(1.0, Some((-2.0, 2.0))), 1.0);
    /// ```
    #[inline]
    pub fn output(self, last: T, limits: Option<(T, T)>) -> T {
        match (self, limits) {
            (FaultInput::HoldLast, _) => last,
            (FaultInput::Value(v), Some((lo, hi))) => v.max(lo).min(hi),
            (FaultInput::Value(v), None) => v,
        }
    }
}

/// A fault detected by a step. The state is left untouched.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Fault {
    /// A measured state entry is NaN or infinite.
    NonFiniteMeasurement,
    /// A reference value or derivative is NaN or infinite.
    NonFiniteReference,
    /// The regressor (on-line or tabulated) returned NaN or infinity.
    NonFiniteRegressor,
    /// A slice passed to the step has the wrong length.
    BadInputLength,
    /// [`crate::DeltaPhi::Model`] was chosen but the model returned no bound.
    MissingDeltaPhi,
    /// The computed control or an update is NaN or infinite (overflow).
    NonFiniteOutput,
}

/// Outcome of one step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Status {
    /// Normal step.
    Ok,
    /// The input was clipped to the actuator limits. Adaptation still runs
    /// (the projection keeps θ̂ in its box either way); the compensator state
    /// `x_c` is frozen (anti-windup by conditional integration).
    Saturated,
    /// A fault: the input is the [`FaultInput`] value and the state was not updated.
    Fault(Fault),
}

impl Status {
    /// `true` unless the step faulted.
    #[inline]
    pub fn is_ok(self) -> bool {
        !matches!(self, Status::Fault(_))
    }
}

/// A sampled-data controller: immutable parameters (`self`), a
/// [`State`](Self::State) that only [`step`](Self::step) changes, the
/// [`Input`](Self::Input) one step reads and an [`Output`](Self::Output)
/// buffer it writes (see the [module documentation](self)).
///
/// The inherent methods of the same names stay the primary interface (the
/// scalar laws' `step` returns the applied input itself); this trait is the
/// shape they share, for code written once for all of them.
pub trait SampledControl<T: Real> {
    /// What the controller keeps between steps.
    type State;
    /// What one step reads (borrowed slices: time, measurement, reference,
    /// tabulated regressors).
    type Input<'a>;
    /// The applied input with every term, the state's rates and the step's status.
    type Output;

    /// A zeroed output buffer (allocates only for `Dyn` sizes: create it
    /// once, outside the loop).
    fn new_output(&self) -> Self::Output;

    /// The continuous-time law at the current state, which it leaves
    /// unchanged; the output holds the input, the terms and the state's
    /// continuous-time rates (for an integrator). Allocation-free.
    fn evaluate(&self, state: &Self::State, input: &Self::Input<'_>, out: &mut Self::Output);

    /// One sampled-data step: the law at the current state, then the
    /// discrete update of the state over `ts`. Allocation-free. Returns the
    /// step's status; the applied input is [`applied`](Self::applied)`(out)`.
    fn step(
        &self,
        state: &mut Self::State,
        input: &Self::Input<'_>,
        ts: T,
        out: &mut Self::Output,
    ) -> Status;

    /// The input the last `evaluate`/`step` applies to the plant, after
    /// saturation or fault handling: `u` (law, PID; one entry), `v`
    /// (backstepping; one entry), `τ` (manipulator; one entry per joint).
    fn applied<'o>(&self, out: &'o Self::Output) -> &'o [T];
}
