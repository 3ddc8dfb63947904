//! The closed loop, written once for every plant kind: a scenario's plant,
//! reference and controller simulated in continuous time or as a
//! sampled-data system (docs/theory.md §6). A plant kind (the single-input
//! normal form of `crate::siso`, the manipulator of `crate::arm`) supplies
//! its run as a [`Loop`]: its plant, its law, what it observes and logs at
//! each point. The order of events below is the engine's, the same for
//! every kind.
//!
//! # Continuous mode (what the theorems speak of)
//! The ODE state is `[x (plant) | c (controller: θ̂ first, then e.g. the
//! compensator's x_c)]`. The right-hand side ([`Loop`]'s hooks, in this order)
//! reads the controller states, evaluates the reference at `t`, the law at
//! the exact plant state (no sensor model), and the plant under that input,
//! with the controller states' rates (`dθ̂/dt = Proj(Γτ)`, …). After every
//! accepted integrator step θ̂ is clamped into its box (an RK stage can
//! overshoot the box by O(h) because the projection is discontinuous) and the
//! law is evaluated once more at the accepted, clamped state (unless the last
//! stage already was that point: Dormand–Prince's FSAL stage) for the
//! metrics, the envelope check and the vouched constants, so that they do not
//! depend on `output_interval`. Rows are logged at `t_j = j·output_interval`
//! (the integrator lands on them exactly, and on a kind's events, such as a
//! payload change, between them).
//!
//! # Sampled mode (what a real controller runs)
//! For every sample `k = 0, 1, …, K−1` with `t_k = k·T_s`, in this order:
//! 1. **sample**: the kind's [`Sensor`] measures the true plant state
//!    (noise, quantisation, velocity estimation);
//! 2. **reference** at `t_k`, and the row of the desired regressor (`φ_d`,
//!    `Y_d`) from an off-line table filled ahead in blocks if the scenario
//!    asks for one;
//! 3. **law and discrete update**: the core's `step` — the same function
//!    embedded code calls — computes the input and every term from the
//!    measurement and the controller state, then updates that state
//!    (θ̂ clamped into its box; skipped on a fault); the state the law used
//!    is noted first, for the row;
//! 4. **log** (every `m`-th sample) and update the metrics (every sample),
//!    with the true state at `t_k` and the controller state the law used;
//! 5. **hold and integrate**: the input is held constant (zero-order hold)
//!    while the plant is integrated from `t_k` to `t_{k+1}` with `substeps`
//!    RK4 steps (split at a kind's event, such as a payload change);
//! 6. **divergence check** of the plant state.
//!
//! A final row at `t_K = t_end` evaluates (does not apply) the law at the
//! true state. A kind documents what its plant state, controller states and
//! law are (`crate::siso`, `crate::arm`).

pub mod budget;
mod continuous;
mod guarantee;
pub mod observe;
mod sampled;
mod sensor;
mod vouch;

pub(crate) use guarantee::{time as human_time, Facts};
pub use guarantee::{Ending, Guarantee, Theorem};
pub use observe::{
    status_code, status_name, status_word, Columns, Decimated, NullObserver, Observer, Quantity,
    Recording, Row, Tee,
};
pub use sensor::Sensor;
pub(crate) use vouch::{held as vouch_held, ratio as vouch_ratio};
pub use vouch::{BeforeRun, VouchedCheck};

use crate::integrate::{DormandPrince54, IntegrationError};
use crate::metrics::{Metrics, TermNoise};
use crate::plan::{Horizon, Timing};
use budget::FastTerm;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::sync::atomic::{AtomicU64, Ordering};

impl From<&SimError> for RunStatus {
    fn from(e: &SimError) -> Self {
        match e {
            SimError::Diverged { .. } => RunStatus::Diverged,
            e => RunStatus::Failed(e.to_string()),
        }
    }
}

/// How a run ended (`summary.json`, a study's results.csv); written as
/// `completed`, `diverged` or `failed: …`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(into = "String", from = "String")]
#[non_exhaustive]
pub enum RunStatus {
    /// The run reached `t_end`.
    Completed,
    /// The plant state left the divergence bound.
    Diverged,
    /// The scenario or design was refused, or the run failed, with why.
    Failed(String),
}

impl From<RunStatus> for String {
    fn from(s: RunStatus) -> String {
        match s {
            RunStatus::Completed => "completed".into(),
            RunStatus::Diverged => "diverged".into(),
            RunStatus::Failed(why) => format!("failed: {why}"),
        }
    }
}

impl From<String> for RunStatus {
    fn from(s: String) -> Self {
        match s.as_str() {
            "completed" => RunStatus::Completed,
            "diverged" => RunStatus::Diverged,
            _ => RunStatus::Failed(s.strip_prefix("failed: ").unwrap_or(&s).to_string()),
        }
    }
}

/// Why a run stopped early.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum SimError {
    /// The plant state left the divergence bound or became non-finite.
    Diverged {
        /// Time of detection, s.
        t: f64,
        /// The state then.
        state: Vec<f64>,
        /// The bound.
        bound: f64,
    },
    /// The controller's initial state could not be built from θ̂(0), x(0), y_d(0).
    InitialState(String),
    /// The adaptive integrator failed.
    Integration(String),
    /// The adaptive integrator's step fell to its floor `simulation.h_min`
    /// and the error test still failed: the right-hand side changes faster
    /// than the integrator can follow (docs/theory.md §6, "Bounded work").
    StepCollapsed {
        /// Time reached, s.
        t: f64,
        /// The rejected step, s.
        h: f64,
        /// The floor `simulation.h_min`, s.
        h_min: f64,
        /// Right-hand-side evaluations of the integrator so far.
        rhs_evals: u64,
        /// The fastest term of the scenario, if one is suspicious.
        fastest: Option<Box<FastTerm>>,
    },
    /// The run's step budget `simulation.max_steps` was used up before
    /// `t_end` (docs/theory.md §6, "Bounded work").
    Budget {
        /// Time reached, s.
        t: f64,
        /// The budget, attempted steps over the whole run.
        max_steps: u64,
        /// Right-hand-side evaluations of the integrator so far.
        rhs_evals: u64,
        /// The fastest term of the scenario, if one is suspicious.
        fastest: Option<Box<FastTerm>>,
    },
    /// The observer failed (e.g. a write error).
    Output(String),
}

impl fmt::Display for SimError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SimError::Diverged { t, state, bound } => {
                write!(f, "simulation diverged at t = {t}: state {state:?} is non-finite or beyond the bound {bound}")
            }
            SimError::InitialState(e) => write!(f, "initial controller state refused: {e}"),
            SimError::Integration(e) => write!(f, "integration failed: {e}"),
            SimError::StepCollapsed {
                t,
                h,
                h_min,
                fastest,
                ..
            } => {
                write!(
                    f,
                    "integration stopped at t = {t} s: the step size fell to {h:.1e} s \
                     (simulation.h_min = {h_min:e}). The right-hand side changes faster \
                     than the integrator can follow: "
                )?;
                fastest_hint(f, fastest.as_deref())
            }
            SimError::Budget {
                t,
                max_steps,
                rhs_evals,
                fastest,
            } => {
                write!(
                    f,
                    "integration stopped at t = {t} s: the run's step budget \
                     simulation.max_steps = {max_steps} is used up ({rhs_evals} \
                     right-hand-side evaluations). The right-hand side needs smaller steps \
                     than the budget allows: "
                )?;
                fastest_hint(f, fastest.as_deref())?;
                write!(f, " Or raise simulation.max_steps.")
            }
            SimError::Output(e) => write!(f, "writing output failed: {e}"),
        }
    }
}

impl std::error::Error for SimError {}

/// The advice of [`SimError::StepCollapsed`] and [`SimError::Budget`].
fn fastest_hint(f: &mut fmt::Formatter<'_>, fastest: Option<&FastTerm>) -> fmt::Result {
    match fastest {
        Some(term) => write!(
            f,
            "check the fastest term — {term} — or use mode = \"sampled\"."
        ),
        None => write!(
            f,
            "no term of the scenario oscillates faster than the logging interval; check \
             the gains (a large k, k_s1, Γ or h²/(4ε) makes the loop stiff) and Δ, or use \
             mode = \"sampled\"."
        ),
    }
}

impl SimError {
    /// The error of a failed Dormand–Prince call, with the fastest term of the
    /// scenario where the kind names one.
    fn of_integration(
        e: IntegrationError,
        dp: &DormandPrince54,
        fastest: impl FnOnce() -> Option<Box<FastTerm>>,
    ) -> Self {
        let rhs_evals = dp.rhs_evals();
        match e {
            IntegrationError::StepTooSmall { t, h } => SimError::StepCollapsed {
                t,
                h,
                h_min: dp.options().h_min,
                rhs_evals,
                fastest: fastest(),
            },
            IntegrationError::TooManySteps { t } => SimError::Budget {
                t,
                max_steps: dp.options().max_steps,
                rhs_evals,
                fastest: fastest(),
            },
            e => SimError::Integration(e.to_string()),
        }
    }
}

/// How far a running simulation has got, readable from another thread
/// (a progress bar): the simulated time of the last evaluation point.
#[derive(Debug, Default)]
pub struct Progress(AtomicU64);

impl Progress {
    /// At t = 0.
    pub fn new() -> Self {
        Self(AtomicU64::new(0f64.to_bits()))
    }

    /// Notes the simulated time `t`.
    pub fn set(&self, t: f64) {
        self.0.store(t.to_bits(), Ordering::Relaxed);
    }

    /// The simulated time last noted, s.
    pub fn get(&self) -> f64 {
        f64::from_bits(self.0.load(Ordering::Relaxed))
    }
}

/// A run that started: its summary (metrics up to where it got) and, if it
/// stopped before `t_end`, why.
#[derive(Debug, Clone)]
pub struct Finished<S> {
    /// The summary, with the guarantee record.
    pub summary: S,
    /// Why the run stopped early (`None`: it completed).
    pub stopped: Option<SimError>,
}

impl<S> Finished<S> {
    /// The summary of a completed run, or why the run stopped early.
    pub fn completed(self) -> Result<S, SimError> {
        match self.stopped {
            Some(e) => Err(e),
            None => Ok(self.summary),
        }
    }
}

/// A valid but doubtful setting, with the scenario key it is about: a run
/// that will go ahead, but whose result a user would want to read with a caveat.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Warning {
    /// The scenario key (TOML path) to look at.
    pub field: String,
    /// What is doubtful and why.
    pub message: String,
}

/// What the summary of a run of any plant kind reports: the guarantee
/// record, the vouched constants and the metrics every kind measures (a
/// multi-input kind's over the norms of its error and input); what a kind
/// does not measure is NaN (the defaults).
pub trait RunReport {
    /// Which theorem speaks of the run, whether it is covered, and only then
    /// whether its bound held.
    fn guarantee(&self) -> &Guarantee;
    /// Every constant the scenario vouches for, checked along the run.
    fn vouched(&self) -> &[VouchedCheck];
    /// The metrics of the whole run (a manipulator's over `‖e‖` and `‖τ‖`).
    fn metrics(&self) -> &Metrics;
    /// The largest final estimation error relative to the box width (NaN
    /// without adaptation).
    fn theta_error_final(&self) -> f64;
    /// The steady-state noise of the applied input, `√Σ_i σ_i²` of the
    /// second-difference estimator over the final window.
    fn torque_noise_final(&self) -> f64 {
        f64::NAN
    }
    /// The same estimator on each term of the law.
    fn term_noise_final(&self) -> Option<&TermNoise> {
        None
    }
    /// The mean nonlinear gain `k_n(e)` of (R9) over the final window.
    fn k_n_final(&self) -> f64 {
        f64::NAN
    }
    /// The settling after a change of the plant (a payload picked up), s.
    fn settling_after_change(&self) -> f64 {
        f64::NAN
    }
    /// Arrivals of the free estimates on an edge of their box over the final
    /// window, per free parameter per second.
    fn edge_rate_final(&self) -> f64 {
        f64::NAN
    }
}

/// One run of a plant kind, as the engine drives it: the plant, the running
/// controller and what the kind observes. The engine calls the hooks in the
/// order of events of the module documentation; every hook that evaluates
/// the law counts one controller evaluation.
pub(crate) trait Loop {
    /// The kind's columns.
    type Quantity: Quantity;
    /// The kind's sensors (sampled mode).
    type Sensor: Sensor;
    /// The kind's summary of a run.
    type Summary;

    /// Length of the plant state (the ODE of a sample interval).
    fn plant_len(&self) -> usize;
    /// Length of the controller states integrated with the plant in
    /// continuous mode (θ̂ first).
    fn controller_len(&self) -> usize;
    /// The initial plant state into `x` (`plant_len` entries).
    fn initial_plant(&self, x: &mut [f64]);
    /// The controller's initial continuous states into `c` (`controller_len`).
    fn initial_controller(&self, c: &mut [f64]);
    /// The first instant in `(a, b)` at which the plant changes (a payload
    /// change): the integrator lands on it.
    fn event_in(&self, _a: f64, _b: f64) -> Option<f64> {
        None
    }
    /// An integration segment starts at `t` (its stages, the one at its end
    /// included, use the plant of `t`).
    fn segment(&mut self, _t: f64) {}

    /// Evaluates the reference at `t`.
    fn reference(&mut self, t: f64);
    /// Reads the controller states from the ODE state (continuous mode).
    fn load(&mut self, c: &[f64]);
    /// The continuous-time law at the exact plant state `x`, the reference at
    /// `t` and the controller state held (one evaluation).
    fn evaluate(&mut self, t: f64, x: &[f64]);
    /// The rates of the controller states, from the last evaluation.
    fn rates(&self, dc: &mut [f64]);
    /// The plant's derivative at `x` under the law's last input (held).
    fn plant(&mut self, t: f64, x: &[f64], dx: &mut [f64]);
    /// Clamps θ̂ of the controller states into its box after an accepted
    /// step; `true` if it moved.
    fn clamp(&self, c: &mut [f64]) -> bool;
    /// Observes an accepted integrator step at `(t, x)`, where the law was
    /// evaluated last (metrics, envelope, checks).
    fn accepted(&mut self, t: f64, x: &[f64]);
    /// The continuous loop lands on the logging instant `t` (`first`: t = 0,
    /// which no accepted step observed): log it.
    fn log_point(
        &mut self,
        first: bool,
        t: f64,
        x: &[f64],
        obs: &mut dyn Observer<Self::Quantity>,
    ) -> Result<(), SimError>;
    /// The fastest term of the scenario, for an integrator that stopped at
    /// `(t, z)` (`None`: the kind names none).
    fn fastest(&mut self, _t: f64, _z: &[f64]) -> Option<Box<FastTerm>> {
        None
    }

    /// The sensors of a sampled run with period `ts`.
    fn sensor(&self, ts: f64) -> Self::Sensor;
    /// With a desired-regressor table: the length of one row and the rows per block.
    fn table(&self) -> Option<(usize, usize)>;
    /// Fills the table row of time `t`.
    fn table_row(&mut self, t: f64, row: &mut [f64]);
    /// Notes, before the step, the controller state the law uses at `(t, x)`.
    fn before_step(&mut self, t: f64, x: &[f64]);
    /// The core's step at the measurement `meas` (one evaluation).
    fn step(&mut self, t: f64, meas: &[f64], row: Option<&[f64]>, ts: f64);
    /// Observes the sample at `(t, x)` (metrics every sample) and, with `log`,
    /// logs it.
    fn observe(
        &mut self,
        t: f64,
        x: &[f64],
        meas: &[f64],
        log: bool,
        obs: &mut dyn Observer<Self::Quantity>,
    ) -> Result<(), SimError>;
    /// The final row at `t_end`: the law evaluated (not applied) at the true state.
    fn final_point(
        &mut self,
        t: f64,
        x: &[f64],
        obs: &mut dyn Observer<Self::Quantity>,
    ) -> Result<(), SimError>;

    /// The time of the last evaluation point (`None` before the first).
    fn last_t(&self) -> Option<f64>;
    /// The summary once the loop has ended (`ending`), with the right-hand-side
    /// evaluations and the wall time since `start`.
    fn finish(
        self,
        rhs_evaluations: u64,
        start: std::time::Instant,
        ending: Ending,
    ) -> Self::Summary;
}

/// Refuses a plant state that is non-finite or beyond `bound`.
fn check_divergence(t: f64, x: &[f64], bound: f64) -> Result<(), SimError> {
    if x.iter().all(|v| v.is_finite() && v.abs() <= bound) {
        Ok(())
    } else {
        Err(SimError::Diverged {
            t,
            state: x.to_vec(),
            bound,
        })
    }
}

/// Runs `run` to the end of `horizon` in the mode of `timing`, sending logged
/// rows to `obs`; a run that stops early (divergence, integration failure)
/// still returns its summary up to that point, with the reason.
pub(crate) fn run_loop<L: Loop, S>(
    mut run: L,
    timing: &Timing<S>,
    horizon: &Horizon,
    obs: &mut dyn Observer<L::Quantity>,
    start: std::time::Instant,
) -> Finished<L::Summary> {
    let result = match timing {
        Timing::Continuous(integrator) => continuous::run(&mut run, integrator, horizon, obs),
        Timing::Sampled(sampling) => sampled::run(&mut run, sampling, horizon, obs),
    };
    match result {
        Ok(rhs) => Finished {
            summary: run.finish(rhs, start, Ending::Completed),
            stopped: None,
        },
        Err((e, rhs)) => {
            let t = run.last_t().unwrap_or(0.0);
            Finished {
                summary: run.finish(rhs, start, Ending::Stopped(t)),
                stopped: Some(e),
            }
        }
    }
}
