//! A manipulator scenario resolved: every default applied once, every rule
//! checked once ([`resolve`](super::resolve)). Nothing downstream
//! re-validates or re-defaults (as [`crate::plan`] for single-input plants).
//!
//! | TOML | plan |
//! |---|---|
//! | `[plant]` (+ the URDF) | [`ArmPlantPlan`] and the model [`ArmModelKind`] |
//! | `[reference]` | [`ArmReferenceSpec`] (validated as it is) |
//! | `[controller]` | [`ArmControllerPlan`] |
//! | `[simulation]`, `[sensor]` | [`Timing`] (with [`ArmSensor`]) and [`Horizon`] |

use super::model::{ArmDynamics, JointType, LinearAxis, Workspace};
use super::scenario::{ArmLawKind, ArmReferenceSpec};
use super::sensor::ArmSensor;
use crate::noise::DisturbanceSpec;
use crate::plan::{Horizon, Mode, PhiDSource, Timing};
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
    /// Continuous or sampled, with the joint sensors.
    pub timing: Timing<ArmSensor>,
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
        self.timing.mode()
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

/// The ζ of (R8), and the operating region `‖e‖ ≤ e_max` they hold on
/// (DCAL, DRC, DCARC: the laws whose proofs use (R8)).
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum ZetaPlan {
    /// Given by the user, on the region `e_max` if one is stated (`controller.e_max`).
    Given {
        /// `[ζ_1, ζ_2, ζ_3, ζ_4]`.
        zeta: [f64; 4],
        /// The region's radius (`None`: the user states none; the design then
        /// checks no region condition).
        e_max: Option<f64>,
    },
    /// Estimated at design time by sampling the region `‖e‖ ≤ e_max`, times `safety`.
    Estimate {
        /// The safety factor (`controller.zeta_safety`, default
        /// [`defaults::ZETA_SAFETY`]).
        safety: f64,
        /// The region's radius (`controller.e_max`, required).
        e_max: f64,
    },
}

impl ZetaPlan {
    /// The radius of the operating region, if there is one.
    pub fn e_max(&self) -> Option<f64> {
        match self {
            ZetaPlan::Given { e_max, .. } => *e_max,
            ZetaPlan::Estimate { e_max, .. } => Some(*e_max),
        }
    }
}

/// The sliding variable `s = ė + Λe` and its feedback `−K_s s` (R3): every law
/// but PD and computed torque.
#[derive(Debug, Clone, PartialEq)]
pub struct Sliding {
    /// Λ diagonal, n (`controller.lambda`, required).
    pub lambda: Vec<f64>,
    /// K_s, n × n column-major, symmetric positive definite (`controller.k_s`, required).
    pub k_s: Vec<f64>,
}

/// The linear feedback `−K_p e − K_d ė` of PD and computed torque.
#[derive(Debug, Clone, PartialEq)]
pub struct Feedback {
    /// K_p, n × n (`controller.k_p`, required).
    pub k_p: Vec<f64>,
    /// K_d, n × n (`controller.k_d`, required).
    pub k_d: Vec<f64>,
}

/// The adaptation law of the adaptive laws (Slotine–Li, DCAL, ARC, DCARC).
#[derive(Debug, Clone, PartialEq)]
pub struct Adaptation {
    /// Γ diagonal, p (`controller.gamma`, required; a known parameter's entry is
    /// 0 in the core, whatever is given).
    pub gamma: Vec<f64>,
    /// θ̂(0), p (default: the nominal θ_0 clamped into the box).
    pub theta_hat0: Vec<f64>,
}

/// The robust term τ_s2 of (R6) (DRC, ARC, DCARC).
#[derive(Debug, Clone, PartialEq)]
pub struct Robust {
    /// ε_i, n (`controller.epsilon`, required).
    pub epsilon: Vec<f64>,
    /// Its form (`controller.robust`, default tanh).
    pub form: RobustForm,
    /// The parameters whose mismatch goes to `b_i` instead of (R8), indices
    /// (`controller.bounded`, DRC and DCARC; default: the Coulomb ones; ARC
    /// has none: its `h_i` bounds the whole mismatch).
    pub bounded: Vec<usize>,
}

/// A law with exactly the gains it reads (`[controller] law = …` and its keys).
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum ArmLawPlan {
    /// PD (+ gravity): `τ = −K_p e − K_d ė [+ G(q; θ_0)]`.
    Pd {
        /// K_p, K_d.
        feedback: Feedback,
        /// Add `G(q; θ_0)` (`controller.gravity_compensation`, default true).
        gravity_compensation: bool,
    },
    /// Computed torque with the nominal θ_0.
    Ct {
        /// K_p, K_d.
        feedback: Feedback,
    },
    /// Passivity-based (non-adaptive Slotine–Li) with θ_0.
    Passivity {
        /// Λ, K_s.
        sliding: Sliding,
    },
    /// Slotine–Li adaptive control (no projection).
    SlotineLi {
        /// Λ, K_s.
        sliding: Sliding,
        /// Γ, θ̂(0).
        adaptation: Adaptation,
    },
    /// Sadegh–Horowitz desired compensation adaptive law (no projection).
    Dcal {
        /// Λ, K_s.
        sliding: Sliding,
        /// K_p of `−K_p e`, n × n (`controller.k_p`, required).
        k_p: Vec<f64>,
        /// k_a > 0 of `−k_a ‖e‖² s` (`controller.k_a`, required).
        k_a: f64,
        /// Γ, θ̂(0).
        adaptation: Adaptation,
        /// ζ of (R8) and its region.
        zeta: ZetaPlan,
    },
    /// Deterministic robust control: DCARC with Γ = 0, θ̂ = θ_0.
    Drc {
        /// Λ, K_s.
        sliding: Sliding,
        /// τ_s2.
        robust: Robust,
        /// ζ of (R8) and its region.
        zeta: ZetaPlan,
        /// μ of (R9) (`None`: `λ_min(K_s) λ_Λ²/4`, the core's default).
        mu: Option<f64>,
    },
    /// Adaptive robust control (R5).
    Arc {
        /// Λ, K_s.
        sliding: Sliding,
        /// Γ, θ̂(0).
        adaptation: Adaptation,
        /// τ_s2.
        robust: Robust,
    },
    /// Desired compensation ARC (R7).
    Dcarc {
        /// Λ, K_s.
        sliding: Sliding,
        /// Γ, θ̂(0).
        adaptation: Adaptation,
        /// τ_s2.
        robust: Robust,
        /// ζ of (R8) and its region.
        zeta: ZetaPlan,
        /// μ of (R9) (`None`: `λ_min(K_s) λ_Λ²/4`, the core's default).
        mu: Option<f64>,
    },
}

impl ArmLawPlan {
    /// The law as the scenario names it.
    pub fn kind(&self) -> ArmLawKind {
        match self {
            ArmLawPlan::Pd { .. } => ArmLawKind::Pd,
            ArmLawPlan::Ct { .. } => ArmLawKind::Ct,
            ArmLawPlan::Passivity { .. } => ArmLawKind::Passivity,
            ArmLawPlan::SlotineLi { .. } => ArmLawKind::Ac,
            ArmLawPlan::Dcal { .. } => ArmLawKind::Dcal,
            ArmLawPlan::Drc { .. } => ArmLawKind::Drc,
            ArmLawPlan::Arc { .. } => ArmLawKind::Arc,
            ArmLawPlan::Dcarc { .. } => ArmLawKind::Dcarc,
        }
    }

    /// Λ and K_s (every law but PD and computed torque).
    pub fn sliding(&self) -> Option<&Sliding> {
        match self {
            ArmLawPlan::Pd { .. } | ArmLawPlan::Ct { .. } => None,
            ArmLawPlan::Passivity { sliding }
            | ArmLawPlan::SlotineLi { sliding, .. }
            | ArmLawPlan::Dcal { sliding, .. }
            | ArmLawPlan::Drc { sliding, .. }
            | ArmLawPlan::Arc { sliding, .. }
            | ArmLawPlan::Dcarc { sliding, .. } => Some(sliding),
        }
    }

    /// Γ and θ̂(0) (the adaptive laws).
    pub fn adaptation(&self) -> Option<&Adaptation> {
        match self {
            ArmLawPlan::SlotineLi { adaptation, .. }
            | ArmLawPlan::Dcal { adaptation, .. }
            | ArmLawPlan::Arc { adaptation, .. }
            | ArmLawPlan::Dcarc { adaptation, .. } => Some(adaptation),
            _ => None,
        }
    }

    /// τ_s2 of (R6) (DRC, ARC, DCARC).
    pub fn robust(&self) -> Option<&Robust> {
        match self {
            ArmLawPlan::Drc { robust, .. }
            | ArmLawPlan::Arc { robust, .. }
            | ArmLawPlan::Dcarc { robust, .. } => Some(robust),
            _ => None,
        }
    }

    /// The ζ of (R8) and their region (DCAL, DRC, DCARC).
    pub fn zeta(&self) -> Option<&ZetaPlan> {
        match self {
            ArmLawPlan::Dcal { zeta, .. }
            | ArmLawPlan::Drc { zeta, .. }
            | ArmLawPlan::Dcarc { zeta, .. } => Some(zeta),
            _ => None,
        }
    }

    /// μ of (R9) where the law has the nonlinear gain (DRC, DCARC; `None`: the
    /// core's default).
    pub fn mu(&self) -> Option<f64> {
        match self {
            ArmLawPlan::Drc { mu, .. } | ArmLawPlan::Dcarc { mu, .. } => *mu,
            _ => None,
        }
    }

    /// The parameters whose mismatch goes to `b_i` (empty without a robust term).
    pub fn bounded(&self) -> &[usize] {
        self.robust().map_or(&[], |r| r.bounded.as_slice())
    }

    /// What the mismatch bound (R8) of the law is about (DCAL, DRC, DCARC).
    pub fn mismatch(&self) -> Option<Mismatch<'_>> {
        Some(Mismatch {
            lambda: &self.sliding()?.lambda,
            zeta: self.zeta()?,
            bounded: self.bounded(),
        })
    }

    /// `true` for the laws that adapt θ̂.
    pub fn adapts(&self) -> bool {
        self.adaptation().is_some()
    }
}

/// The mismatch `Ỹ_Lθ` of (R8) as a law sees it: its Λ (in `q̇_r = q̇_d − Λe`),
/// the ζ that bound it and the parameters whose columns go to `b_i` instead.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mismatch<'a> {
    /// Λ diagonal, n.
    pub lambda: &'a [f64],
    /// The ζ of (R8) and their region.
    pub zeta: &'a ZetaPlan,
    /// The bounded columns.
    pub bounded: &'a [usize],
}

/// How the design samples the arm (`controller.design_samples`, `design_seed`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DesignSampling {
    /// Random configurations (default [`defaults::DESIGN_SAMPLES`]).
    pub samples: usize,
    /// The seed (default 0).
    pub seed: u64,
}

/// The resolved `[controller]`: the law with exactly its gains, and what every
/// law has.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmControllerPlan {
    /// The law and its gains.
    pub law: ArmLawPlan,
    /// Y_d on-line or tabulated (DCAL, DRC, DCARC in sampled mode; default on-line).
    pub y_d: PhiDSource,
    /// Torque limits per joint (default none).
    pub tau_max: Option<Vec<f64>>,
    /// Torque on a fault (default: hold the last valid one).
    pub fault_tau: Option<Vec<f64>>,
    /// The design's sampling.
    pub design: DesignSampling,
}

impl ArmControllerPlan {
    /// The law as the scenario names it.
    pub fn kind(&self) -> ArmLawKind {
        self.law.kind()
    }
}
