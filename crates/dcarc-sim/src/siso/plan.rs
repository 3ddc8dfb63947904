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

use super::regressor::TermSpec;
use super::scenario::UnitsSpec;
pub use super::scenario::{LawKind, PartialsSpec};
use crate::noise::DisturbanceSpec;
use crate::plan::{Horizon, Mode, Timing};
use crate::reference::ReferenceSpec;
use dcarc::pid::PidGains;
use dcarc::{DeltaPhi, Gains, HBound, RegressorSource, RobustForm};

/// A resolved scenario: what [`super::Setup::from_plan`] designs and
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
    pub timing: Timing<SensorPlan>,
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
        self.timing.mode()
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
    pub units: UnitsSpec,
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

/// Sensor models, applied per state entry at every sample.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorPlan {
    /// Standard deviation of additive Gaussian noise, n entries (default 0).
    pub noise_std: Vec<f64>,
    /// Quantisation step, n entries (default 0 = none).
    pub quantum: Vec<f64>,
    /// Seed of the noise generator (default 0).
    pub seed: u64,
    /// x_2 … x_n are backward differences of the measured x_1 (default false).
    pub differentiate: bool,
}
