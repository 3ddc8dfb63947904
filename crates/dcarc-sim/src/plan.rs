//! A scenario resolved: every default applied once, every rule checked once.
//!
//! [`Scenario`](crate::Scenario) is the file format — keys a user may leave out
//! are `Option`s there. [`Scenario::resolve`](crate::Scenario::resolve) turns it
//! into a [`Plan`], in which nothing is optional unless "absent" is itself a
//! choice (no actuator limits, no input dynamics) or a value the design derives
//! (the smallest `k_s1` the conditions allow). Each field's doc says its default.
//! The simulator builds and runs a plan and never re-validates or re-defaults it
//! (the model is rapier's `IntegrationParameters`).
//!
//! | TOML                         | plan                                          |
//! |------------------------------|-----------------------------------------------|
//! | `[plant]`, `[plant.input]`   | [`PlantPlan`], [`InputPlan`]                  |
//! | `[reference]`                | [`ReferenceSpec`] (validated as it is)        |
//! | `[controller]`               | [`ControllerPlan`]: law, PID or backstepping  |
//! | `[simulation]`, `[sensor]`   | [`Timing`] and [`Horizon`]                    |

use crate::integrate::DpOptions;
use crate::noise::DisturbanceSpec;
use crate::reference::ReferenceSpec;
use crate::regressor::TermSpec;
use dcarc::pid::PidGains;
use dcarc::{DeltaPhi, Gains, HBound, RegressorSource, RobustForm};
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

/// A resolved scenario: what [`crate::sim::Setup::from_plan`] designs and
/// [`crate::simulate`] runs.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// Name used in reports.
    pub name: String,
    /// Free text (default empty).
    pub description: String,
    /// The true plant.
    pub plant: PlantPlan,
    /// The reference `y_d(t)`.
    pub reference: ReferenceSpec,
    /// The controller.
    pub controller: ControllerPlan,
    /// Continuous or sampled-data simulation, with its integrator or sampler.
    pub timing: Timing,
    /// Length of the run, logging and the metrics' windows.
    pub horizon: Horizon,
}

impl Plan {
    /// Plant order `n`.
    pub fn order(&self) -> usize {
        self.plant.order
    }

    /// Number of parameters `p`.
    pub fn num_params(&self) -> usize {
        self.plant.theta.len()
    }

    /// Continuous or sampled.
    pub fn mode(&self) -> Mode {
        match &self.timing {
            Timing::Continuous(_) => Mode::Continuous,
            Timing::Sampled(_) => Mode::Sampled,
        }
    }
}

/// The true plant `x⁽ⁿ⁾ = φ(x)ᵀθ + Δ(x,t) + u` of (1)/(22) and the bounds
/// the controller is told (assumption A1).
#[derive(Debug, Clone, PartialEq)]
pub struct PlantPlan {
    /// Order `n`, in `1..=MAX_ORDER`.
    pub order: usize,
    /// Regressor terms `φ_i(x)` (p ≥ 1).
    pub regressor: Vec<TermSpec>,
    /// True θ, strictly inside the box.
    pub theta: Vec<f64>,
    /// θ_min of A1.
    pub theta_min: Vec<f64>,
    /// θ_max of A1 (> θ_min entry-wise).
    pub theta_max: Vec<f64>,
    /// Initial state x(0).
    pub x0: Vec<f64>,
    /// Δ(x,t) (default zero).
    pub disturbance: DisturbanceSpec,
    /// The bound δ ≥ |Δ| the controller is told (default: the disturbance's own bound).
    pub delta: f64,
    /// First-order input dynamics (43) (`law = "dcarc_backstepping"` only).
    pub input: Option<InputPlan>,
    /// Units of time, output and input for labels (default: all `None`).
    pub units: crate::scenario::UnitsSpec,
}

impl PlantPlan {
    /// `θ̄_i = max(|θ_min,i|, |θ_max,i|)`, the bound δ_φ option 2 uses.
    pub fn theta_bar(&self) -> Vec<f64> {
        self.theta_min
            .iter()
            .zip(&self.theta_max)
            .map(|(lo, hi)| lo.abs().max(hi.abs()))
            .collect()
    }
}

/// The input layer (43): `u̇ = φ_u(x,u)ᵀθ + Δ_u(x,t) + v`, with the plant's θ.
#[derive(Debug, Clone, PartialEq)]
pub struct InputPlan {
    /// `φ_u` terms, one per parameter.
    pub regressor: Vec<TermSpec>,
    /// Δ_u (default zero).
    pub disturbance: DisturbanceSpec,
    /// The bound δ_u the controller is told (default: the disturbance's own bound).
    pub delta_u: f64,
    /// `u(0)`; `None`: `α(0)`, so that `z_u(0) = 0` (computed when the run starts).
    pub u0: Option<f64>,
}

/// The controller, tagged by law; each variant holds only what its law uses.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum ControllerPlan {
    /// The ARC/DCARC family: DCARC, ARC, DRC, AC, DC-AC (one core law).
    Law(LawPlan),
    /// The PID baseline.
    Pid(PidPlan),
    /// The §5 backstepping law (46) for a plant with input dynamics.
    Backstepping(BacksteppingPlan),
}

impl ControllerPlan {
    /// The law as the scenario names it.
    pub fn kind(&self) -> LawKind {
        match self {
            ControllerPlan::Law(l) => l.law,
            ControllerPlan::Pid(_) => LawKind::Pid,
            ControllerPlan::Backstepping(_) => LawKind::DcarcBackstepping,
        }
    }

    /// The ARC-family law (the α layer for backstepping), if there is one.
    pub fn law(&self) -> Option<&LawPlan> {
        match self {
            ControllerPlan::Law(l) => Some(l),
            ControllerPlan::Backstepping(b) => Some(&b.alpha),
            ControllerPlan::Pid(_) => None,
        }
    }
}

/// One law of the ARC family, resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct LawPlan {
    /// Which law the scenario names.
    pub law: LawKind,
    /// `φ(x)` (ARC, AC) or `φ_d` (DCARC, DRC, DC-AC, backstepping).
    pub source: RegressorSource,
    /// `k`, `ε`, `k_s1` (`None`: the smallest the design conditions allow),
    /// the robust form (`Off` for AC/DC-AC; default tanh (15)) and `h`
    /// (default element-wise).
    pub gains: Gains<f64>,
    /// The diagonal of Γ (all zero for DRC).
    pub gamma: Vec<f64>,
    /// θ̂(0) (default: the midpoint of the box).
    pub theta_hat0: Vec<f64>,
    /// `false` only for AC/DC-AC, which adapt without projection.
    pub projection: bool,
    /// Actuator limits `(u_min, u_max)` (default none).
    pub u_limits: Option<(f64, f64)>,
    /// First order (§2–3) or normal form (§4).
    pub structure: Structure,
}

/// Which design the law uses.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Structure {
    /// `n = 1` without compensator (§2–3), with δ_φ of (10)
    /// (default: option 2, computed on-line; AC/DC-AC: 0).
    FirstOrder {
        /// How δ_φ is obtained.
        delta_phi: DeltaPhi<f64>,
    },
    /// The normal form (22) with `L̄` and a compensator (§4).
    NormalForm(NormalFormPlan),
}

/// The normal-form design inputs (25)–(34).
#[derive(Debug, Clone, PartialEq)]
pub struct NormalFormPlan {
    /// `L̄ = [l_1 … l_{n−1}]` (empty for n = 1).
    pub l_bar: Vec<f64>,
    /// `A_c` rows, `B_c`, `C_c` of (24) (default: none, `n_c = 0`).
    pub compensator: CompensatorPlan,
    /// `Q_ξ` of (30), rows (default identity).
    pub q_xi: Vec<Vec<f64>>,
    /// `k_Q` of (34); `None`: `λ_min(Q_ξ)/2`, computed by the design.
    pub k_q: Option<f64>,
    /// δ_φ of (23).
    pub delta_phi: DeltaPhiPlan,
}

/// The compensator `ẋ_c = A_c x_c + B_c e_1`, `y_c = C_c x_c` (24).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CompensatorPlan {
    /// `A_c`, rows (n_c × n_c).
    pub a: Vec<Vec<f64>>,
    /// `B_c` (n_c).
    pub b: Vec<f64>,
    /// `C_c` (n_c).
    pub c: Vec<f64>,
}

impl CompensatorPlan {
    /// Number of compensator states `n_c`.
    pub fn len(&self) -> usize {
        self.b.len()
    }

    /// `true` without compensator.
    pub fn is_empty(&self) -> bool {
        self.b.is_empty()
    }
}

/// How the normal form's δ_φ vector of (23) is obtained.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum DeltaPhiPlan {
    /// No φ̃ term (ARC, AC, DC-AC): zero.
    Zero,
    /// A constant the user vouches for, n entries.
    Constant(Vec<f64>),
    /// The catalogue's bound over the region `|x_j| ≤ max_t |x_d,j(t)| + m_j`;
    /// `margin` m (`None`: `0.1 + 0.25 max_t |x_d,j|`).
    Catalogue {
        /// The margins `m_j`, n entries.
        margin: Option<Vec<f64>>,
    },
}

/// The PID baseline, resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct PidPlan {
    /// Gains (from `omega` by the pole-placement rule, or explicit), with the
    /// actuator limits; validated by `dcarc::pid::Pid::new` at set-up.
    pub gains: PidGains<f64>,
}

/// The §5 backstepping law, resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct BacksteppingPlan {
    /// The α layer (33): a normal-form law (structure [`Structure::NormalForm`]).
    pub alpha: LawPlan,
    /// ε_u > 0 of (51).
    pub epsilon_u: f64,
    /// k_su of (46); `None`: the smallest (55) allows.
    pub k_su: Option<f64>,
    /// Form of v_s2 (52) (default tanh).
    pub robust_u: RobustForm,
    /// h_u of (52) (default element-wise).
    pub h_u_bound: HBound<f64>,
    /// δ_φu3 of (44)–(45) (default 0: allowed only when no input-layer term varies).
    pub delta_phi_u3: f64,
    /// δ_φu4 of (44)–(45) (default 0, as δ_φu3).
    pub delta_phi_u4: f64,
    /// d_1 of (55); `None`: k.
    pub d_1: Option<f64>,
    /// d_2 of (55); `None`: half its limit.
    pub d_2: Option<f64>,
    /// d_3 of (55); `None`: k/2.
    pub d_3: Option<f64>,
    /// A bound on |∂α_s/∂ξ| for (55); `None`: computed (constant gains).
    pub alpha_s_xi_bound: Option<f64>,
    /// Partials of α_s (default closed form with `h_bound = "given"`, else AD).
    pub partials: PartialsSpec,
}

/// Continuous time (what the theorems speak of) or sampled data (what a
/// real controller runs); docs/theory.md §6.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Timing {
    /// The controller inside the ODE right-hand side.
    Continuous(Integrator),
    /// Period T_s, zero-order hold, the discrete laws.
    Sampled(Sampling),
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

/// The sampled-data loop.
#[derive(Debug, Clone, PartialEq)]
pub struct Sampling {
    /// Sample period `T_s` > 0, s (required).
    pub ts: f64,
    /// RK4 sub-steps of the plant per sample (default 10).
    pub substeps: usize,
    /// φ_d on-line or from an off-line table (default on-line; ARC-family laws only).
    pub phi_d: PhiDSource,
    /// What the controller measures.
    pub sensor: Sensor,
}

/// Sensor models, applied per state entry at every sample.
#[derive(Debug, Clone, PartialEq)]
pub struct Sensor {
    /// Standard deviation of additive Gaussian noise, n entries (default 0).
    pub noise_std: Vec<f64>,
    /// Quantisation step, n entries (default 0 = none).
    pub quantum: Vec<f64>,
    /// Seed of the noise generator (default 0).
    pub seed: u64,
    /// x_2 … x_n are backward differences of the measured x_1 (default false).
    pub differentiate: bool,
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

    /// About how many rows a run logs.
    pub fn rows(&self) -> u64 {
        (self.t_end / self.output_interval).max(1.0) as u64
    }
}

// The vocabulary the schema and the plan share.

/// Which law.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum LawKind {
    /// Desired compensation ARC (§3, §4).
    Dcarc,
    /// ARC with the measured-state regressor (§2).
    Arc,
    /// Deterministic robust control: the DCARC law with Γ = 0 and θ̂ fixed at `theta_hat0`.
    Drc,
    /// Plain adaptive control with the state regressor: certainty equivalence,
    /// `τ = φ(x) ξ`, no `u_s2`, no projection (no robustness guarantee).
    Ac,
    /// Desired-compensation adaptive control: as `ac` with `φ_d` (Sadegh–Horowitz).
    Dcac,
    /// PID on the output (derivative on measurement, filtered, anti-windup); see `[controller.pid]`.
    Pid,
    /// DCARC backstepping for a plant with first-order input dynamics (§5,
    /// law (46), Theorem 4); needs `[plant.input]`.
    DcarcBackstepping,
}

impl LawKind {
    /// The name a scenario file gives the law (`law = "..."`).
    pub fn name(self) -> &'static str {
        match self {
            LawKind::Dcarc => "dcarc",
            LawKind::Arc => "arc",
            LawKind::Drc => "drc",
            LawKind::Ac => "ac",
            LawKind::Dcac => "dcac",
            LawKind::Pid => "pid",
            LawKind::DcarcBackstepping => "dcarc_backstepping",
        }
    }

    /// `true` for the laws Theorems 1–4 speak of (ARC, DCARC, DRC = Γ = 0,
    /// DCARC backstepping).
    pub fn has_guarantee(self) -> bool {
        matches!(
            self,
            LawKind::Dcarc | LawKind::Arc | LawKind::Drc | LawKind::DcarcBackstepping
        )
    }
}

/// How the partials of α_s in (46) are computed (backstepping).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum PartialsSpec {
    /// Constant gains (`h_bound = "given"`): constant ∂α_s/∂x_ξ, ∂α_s/∂t = 0.
    ClosedForm,
    /// Forward-mode automatic differentiation of the generic α_s (any h).
    Autodiff,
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
