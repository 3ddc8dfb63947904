//! A manipulator scenario resolved: every default applied once, every rule
//! checked once ([`resolve`](super::resolve)). Nothing downstream
//! re-validates or re-defaults (as [`crate::plan`] for single-input plants).
//!
//! | TOML | plan |
//! |---|---|
//! | `[plant]` (+ the URDF) | [`ArmPlantPlan`] and the model [`ArmModelKind`] |
//! | `[reference]` | [`ArmReferenceSpec`] (validated as it is) |
//! | `[controller]` | [`ArmControllerPlan`] |
//! | `[simulation]`, `[sensor]` | [`ArmTiming`] and [`Horizon`] |

use super::model::{ArmDynamics, JointType, LinearAxis, Workspace};
use super::scenario::{ArmLawKind, ArmReferenceSpec};
use super::sensor::ArmSensor;
use crate::noise::DisturbanceSpec;
use crate::plan::{Horizon, Integrator, Mode, PhiDSource};
use dcarc::arm::ArmModel;
use dcarc::RobustForm;
use std::sync::Arc;

/// The defaults of the manipulator keys, in one place.
pub mod defaults {
    /// `plant.gravity`, m/s².
    pub const GRAVITY: [f64; 3] = [0.0, 0.0, -9.81];
    /// `plant.friction.v_c`, rad/s or m/s.
    pub const V_C: f64 = 0.01;
    /// The range of a joint without limits (continuous), rad: `[-π, π]`.
    pub const CONTINUOUS_RANGE: [f64; 2] = [-std::f64::consts::PI, std::f64::consts::PI];
    /// `controller.zeta_safety`.
    pub const ZETA_SAFETY: f64 = 2.0;
    /// `controller.design_samples`.
    pub const DESIGN_SAMPLES: usize = 2000;
}

/// The arm's model: what the plant integrates and the laws evaluate.
#[derive(Debug, Clone)]
#[non_exhaustive]
pub enum ArmModelKind {
    /// One inline linear axis.
    Axis(LinearAxis),
    /// Any other model (a URDF chain, a test arm).
    Other(Arc<dyn ArmDynamics>),
}

impl ArmModelKind {
    /// The model as the simulator's trait object.
    pub fn dynamics(&self) -> &dyn ArmDynamics {
        match self {
            ArmModelKind::Axis(a) => a,
            ArmModelKind::Other(m) => m.as_ref(),
        }
    }

    /// Scratch for this model's defaults.
    pub fn workspace(&self) -> Workspace {
        Workspace::new(self.joints(), self.num_params())
    }
}

impl ArmModel<f64> for ArmModelKind {
    fn joints(&self) -> usize {
        self.dynamics().joints()
    }
    fn num_params(&self) -> usize {
        self.dynamics().num_params()
    }
    fn regressor(&self, q: &[f64], v: &[f64], w: &[f64], a: &[f64], y: &mut [f64]) {
        match self {
            ArmModelKind::Axis(ax) => ax.regressor(q, v, w, a, y),
            ArmModelKind::Other(m) => m.regressor(q, v, w, a, y),
        }
    }
}

/// A resolved manipulator scenario.
#[derive(Debug, Clone)]
pub struct ArmPlan {
    /// Name used in reports.
    pub name: String,
    /// Free text (default empty).
    pub description: String,
    /// The model (URDF chain or inline axis).
    pub model: ArmModelKind,
    /// The true arm and what the controller is told about it.
    pub plant: ArmPlantPlan,
    /// The joint-space reference (validated).
    pub reference: ArmReferenceSpec,
    /// The controller.
    pub controller: ArmControllerPlan,
    /// Continuous or sampled.
    pub timing: ArmTiming,
    /// Length of the run, logging and the metrics' windows.
    pub horizon: Horizon,
    /// The settling band per joint (default 2 % of max |q_d,i|, at least 1e-9).
    pub settle_bands: Vec<f64>,
}

impl ArmPlan {
    /// Number of joints n.
    pub fn joints(&self) -> usize {
        self.plant.joint_names.len()
    }

    /// Number of parameters p.
    pub fn num_params(&self) -> usize {
        self.plant.param_names.len()
    }

    /// Continuous or sampled.
    pub fn mode(&self) -> Mode {
        match self.timing {
            ArmTiming::Continuous(_) => Mode::Continuous,
            ArmTiming::Sampled(_) => Mode::Sampled,
        }
    }
}

/// The true arm (R1) and the bounds the controller is told.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmPlantPlan {
    /// Joint names, root to tip.
    pub joint_names: Vec<String>,
    /// Joint kinds.
    pub joint_types: Vec<JointType>,
    /// Parameter names, p.
    pub param_names: Vec<String>,
    /// The true θ until a payload change (default: the nominal θ_0 with the
    /// `plant.theta` overrides; with `plant.randomize`, that times the drawn
    /// factors of [`RandomizedTruth`]).
    pub theta: Vec<f64>,
    /// The draw of `plant.randomize` (`None`: the truth as stated).
    pub randomized: Option<RandomizedTruth>,
    /// The nominal θ_0 (the URDF's values, with `plant.nominal` overrides).
    pub nominal: Vec<f64>,
    /// θ_min (θ_min,j = θ_max,j: parameter j is known).
    pub theta_min: Vec<f64>,
    /// θ_max.
    pub theta_max: Vec<f64>,
    /// The payload change, if any.
    pub payload_change: Option<PayloadChange>,
    /// q(0) (default q_d(0)).
    pub q0: Vec<f64>,
    /// q̇(0) (default q̇_d(0)).
    pub dq0: Vec<f64>,
    /// The actual disturbance per joint (default zero).
    pub disturbance: Vec<DisturbanceSpec>,
    /// δ_i told to the controller (default: the disturbance's bound).
    pub delta: Vec<f64>,
    /// Joint ranges for the design's sampling.
    pub joint_ranges: Vec<[f64; 2]>,
    /// The Coulomb parameters: `(joint, parameter index)`.
    pub coulomb: Vec<(usize, usize)>,
    /// Gravity, m/s².
    pub gravity: [f64; 3],
}

impl ArmPlantPlan {
    /// `θ̄_j = max(|θ_min,j|, |θ_max,j|)`.
    pub fn theta_bar(&self) -> Vec<f64> {
        self.theta_min
            .iter()
            .zip(&self.theta_max)
            .map(|(lo, hi)| lo.abs().max(hi.abs()))
            .collect()
    }

    /// `θ_M = θ_max − θ_min`.
    pub fn theta_width(&self) -> Vec<f64> {
        self.theta_min
            .iter()
            .zip(&self.theta_max)
            .map(|(lo, hi)| hi - lo)
            .collect()
    }

    /// `true` for a parameter held known (θ_min = θ_max).
    pub fn is_known(&self, j: usize) -> bool {
        self.theta_min[j] == self.theta_max[j]
    }

    /// The free parameters whose box is not negligibly narrow: width at least 1e-9 of
    /// the widest. A URDF's rounding residue (a product of inertia of 1e-17 in a box of
    /// ±20 %) gives a width no estimate can be measured against; normalised errors skip it.
    pub fn measurable(&self) -> Vec<usize> {
        let w = self.theta_width();
        let widest = w.iter().copied().fold(0.0, f64::max);
        (0..w.len())
            .filter(|&j| !self.is_known(j) && w[j] >= 1e-9 * widest)
            .collect()
    }

    /// The true θ at time `t` (after the payload change when there is one).
    pub fn theta_at(&self, t: f64) -> &[f64] {
        match &self.payload_change {
            Some(c) if t >= c.t => &c.theta,
            _ => &self.theta,
        }
    }
}

/// The realised draw of `plant.randomize`: `theta_j = factors_j · θ_j` of
/// the stated truth (nominal with the `plant.theta` overrides), one common
/// factor for the 10 parameters of a link, one each for the others, 1 for
/// the payload's (see [`RandomizeSpec`](super::scenario::RandomizeSpec)).
#[derive(Debug, Clone, PartialEq)]
pub struct RandomizedTruth {
    /// The seed.
    pub seed: u64,
    /// The half-width of every factor's interval `[1 − scale, 1 + scale]`.
    pub scale: f64,
    /// The factor of every parameter, p (1 for `payload.*`).
    pub factors: Vec<f64>,
}

/// A payload change: from `t` on the true θ is `theta`.
#[derive(Debug, Clone, PartialEq)]
pub struct PayloadChange {
    /// When, s.
    pub t: f64,
    /// The true θ from then on.
    pub theta: Vec<f64>,
    /// The payload parameters of the new θ outside the box, by name (empty: inside).
    pub outside_box: Vec<String>,
}

/// Where the ζ of (R8) come from.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum ZetaPlan {
    /// Given by the user.
    Given([f64; 4]),
    /// Estimated at design time by sampling, times `safety`.
    Estimate {
        /// The safety factor (default 2).
        safety: f64,
    },
    /// The law does not use ζ.
    Unused,
}

/// The resolved `[controller]`.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmControllerPlan {
    /// Which law.
    pub law: ArmLawKind,
    /// Λ diagonal, n (empty for PD and CT).
    pub lambda: Vec<f64>,
    /// K_s, n × n column-major, symmetric (empty for PD and CT).
    pub k_s: Vec<f64>,
    /// K_p, n × n (PD, CT, DCAL; else empty).
    pub k_p: Vec<f64>,
    /// K_d, n × n (PD, CT; else empty).
    pub k_d: Vec<f64>,
    /// k_a (DCAL; else 0).
    pub k_a: f64,
    /// PD: add G(q; θ_0) (default true).
    pub gravity_compensation: bool,
    /// Γ diagonal, p (zeros for the laws that do not adapt).
    pub gamma: Vec<f64>,
    /// θ̂(0), p (default θ_0 clamped into the box).
    pub theta_hat0: Vec<f64>,
    /// ε_i, n (ARC, DCARC, DRC; else empty).
    pub epsilon: Vec<f64>,
    /// The form of τ_s2 (R6) (default tanh).
    pub robust: RobustForm,
    /// ζ of (R8).
    pub zeta: ZetaPlan,
    /// μ of (R9) (`None`: `λ_min(K_s) λ_Λ²/4`).
    pub mu: Option<f64>,
    /// e_max of (R8), if given.
    pub e_max: Option<f64>,
    /// Parameters whose mismatch goes to `b_i` (default: the Coulomb ones), indices.
    pub bounded: Vec<usize>,
    /// Y_d on-line or tabulated (sampled mode only).
    pub y_d: PhiDSource,
    /// Torque limits per joint (default none).
    pub tau_max: Option<Vec<f64>>,
    /// Torque on a fault (default: hold the last valid one).
    pub fault_tau: Option<Vec<f64>>,
    /// Design sampling: random configurations (default 2000).
    pub design_samples: usize,
    /// Design sampling: seed (default 0).
    pub design_seed: u64,
}

/// Continuous time (the theorems' setting) or sampled data.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum ArmTiming {
    /// The law inside the ODE right-hand side (exact sensing).
    Continuous(Integrator),
    /// Period T_s, zero-order hold, the law's step.
    Sampled(ArmSampling),
}

/// The sampled-data loop of an arm.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmSampling {
    /// T_s, s.
    pub ts: f64,
    /// RK4 sub-steps of the plant per sample (default 10).
    pub substeps: usize,
    /// Y_d on-line or from a table filled ahead (default on-line).
    pub y_d: PhiDSource,
    /// The joint sensors.
    pub sensor: ArmSensor,
}
