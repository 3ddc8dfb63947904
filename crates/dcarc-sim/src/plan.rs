//! The resolved vocabulary every plant kind shares: how a run is timed
//! ([`Timing`]: continuous with an [`Integrator`], or [`Sampling`] with the
//! kind's sensor), its [`Horizon`], and the defaults of the `[simulation]` keys.
//!
//! A kind's file (`crate::siso::Scenario`, `crate::arm::ArmScenario`) is
//! resolved once into its plan (`crate::siso::Plan`, `crate::arm::ArmPlan`), in
//! which nothing is optional unless "absent" is itself a choice; each field's
//! doc says its default. The simulator builds and runs a plan and never
//! re-validates or re-defaults it (the model is rapier's `IntegrationParameters`).

use crate::integrate::DpOptions;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// The defaults of the optional `[simulation]` keys, set in one place (the
/// resolver reads them; nothing downstream of a [`Plan`] does).
pub mod defaults {
    /// `simulation.output_interval`, s.
    pub const OUTPUT_INTERVAL: f64 = 1e-3;
    /// `simulation.step` of the continuous RK4, s.
    pub const RK4_STEP: f64 = 1e-4;
    /// `simulation.rtol` of Dormand–Prince.
    pub const RTOL: f64 = 1e-8;
    /// `simulation.atol` of Dormand–Prince.
    pub const ATOL: f64 = 1e-10;
    /// `simulation.substeps`: RK4 steps of the plant per sample.
    pub const SUBSTEPS: usize = 10;
    /// `simulation.divergence_bound`.
    pub const DIVERGENCE_BOUND: f64 = 1e6;
    /// `simulation.final_window` as a fraction of `t_end`.
    pub const FINAL_WINDOW_FRACTION: f64 = 0.2;
    /// `simulation.max_steps`: integrator steps over the whole run (sampled:
    /// samples × substeps RK4 steps; continuous RK4: its fixed steps;
    /// Dormand–Prince: attempted steps, accepted and rejected, across all
    /// logging intervals). 100 times the largest shipped example (the
    /// sampled `first_order_dcarc_sampled.toml`, 2e5 steps), 500 times the
    /// largest continuous one (about 4e4 Dormand–Prince steps).
    pub const MAX_STEPS: u64 = 20_000_000;
    /// `simulation.h_min` of Dormand–Prince as a fraction of `t_end`: the
    /// step-size floor below which the run stops (`StepCollapsed`).
    pub const H_MIN_PER_T_END: f64 = 1e-12;
    /// Largest number of logged rows `t_end / output_interval`.
    pub const MAX_ROWS: f64 = 5e7;
}

/// Continuous time (what the theorems speak of) or sampled data (what a
/// real controller runs), with the plant kind's sensor `S`; docs/theory.md §6.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Timing<S> {
    /// The controller inside the ODE right-hand side (exact sensing).
    Continuous(Integrator),
    /// Period T_s, zero-order hold, the discrete laws.
    Sampled(Sampling<S>),
}

impl<S> Timing<S> {
    /// Continuous or sampled.
    pub fn mode(&self) -> Mode {
        match self {
            Timing::Continuous(_) => Mode::Continuous,
            Timing::Sampled(_) => Mode::Sampled,
        }
    }

    /// The sampled loop, if this is one.
    pub fn sampling(&self) -> Option<&Sampling<S>> {
        match self {
            Timing::Sampled(s) => Some(s),
            Timing::Continuous(_) => None,
        }
    }

    /// `T_s` of a sampled run.
    pub fn sample_period(&self) -> Option<f64> {
        self.sampling().map(|s| s.ts)
    }
}

/// The continuous-mode integrator.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Integrator {
    /// Fixed-step RK4 (default step 1e-4 s).
    Rk4 {
        /// Step, s.
        step: f64,
    },
    /// Adaptive Dormand–Prince 5(4) (default `rtol = 1e-8`, `atol = 1e-10`,
    /// the rest of [`DpOptions::default`]). The default integrator.
    DormandPrince(DpOptions),
}

/// The sampled-data loop, with the plant kind's sensor `S`.
#[derive(Debug, Clone, PartialEq)]
pub struct Sampling<S> {
    /// Sample period `T_s` > 0, s (`simulation.sample_period`, required).
    pub ts: f64,
    /// RK4 sub-steps of the plant per sample (default 10).
    pub substeps: usize,
    /// The desired regressor (`φ_d`; a manipulator's `Y_d`) on-line or from an
    /// off-line table (`controller.phi_d`, `controller.y_d`; default on-line;
    /// only the laws that use one).
    pub phi_d: PhiDSource,
    /// What the controller measures.
    pub sensor: S,
}

/// Length of the run, logging and the metrics' windows.
#[derive(Debug, Clone, PartialEq)]
pub struct Horizon {
    /// Final time, s.
    pub t_end: f64,
    /// Interval between logged rows, s (default 1e-3; sampled: rounded to a
    /// whole number of samples).
    pub output_interval: f64,
    /// Length of the final window for steady-state metrics, s (default 20 % of t_end).
    pub final_window: f64,
    /// A state entry beyond this magnitude stops the run as diverged (default 1e6).
    pub divergence_bound: f64,
    /// Settling band (default 2 % of max |y_d| over 1001 points, at least 1e-9).
    pub settle_band: f64,
}

impl Horizon {
    /// The interval between logged rows, never longer than the run.
    pub fn log_interval(&self) -> f64 {
        self.output_interval.min(self.t_end)
    }

    /// Start of the final window.
    pub fn final_window_start(&self) -> f64 {
        self.t_end - self.final_window
    }

    /// The steady-state window a study's overlay plots zoom into: the last
    /// 0.1 s of the run (at most the final window), where every logged row is
    /// kept so that the input noise is visible sample by sample.
    pub fn zoom_window(&self) -> (f64, f64) {
        let len = self.final_window.min(0.1);
        (self.t_end - len, self.t_end)
    }

    /// About how many rows a run logs.
    pub fn rows(&self) -> u64 {
        (self.t_end / self.output_interval).max(1.0) as u64
    }
}

/// Where φ_d comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema, Default)]
#[serde(rename_all = "snake_case")]
pub enum PhiDSource {
    /// Evaluate φ(x_d(t)) at every step.
    #[default]
    Online,
    /// Tabulate φ_d at the sample instants before the run (sampled mode).
    Table,
}

/// Continuous (theorem) or sampled-data (implementation) simulation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// Controller inside the ODE right-hand side (docs/theory.md §6).
    Continuous,
    /// Period T_s, zero-order hold, discrete laws (docs/theory.md §6).
    Sampled,
}
