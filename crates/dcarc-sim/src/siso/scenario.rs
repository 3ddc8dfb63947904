//! The file format of a single-input scenario (a plant in normal form,
//! `[plant] kind = "normal_form"` or no `kind`): the types a TOML document is
//! parsed into, strictly, before [`Scenario::resolve`] checks every rule and
//! applies every default.
//!
//! ```toml
//! name = "first_order_dcarc"
//!
//! [plant]
//! order = 1
//! regressor = [{ kind = "constant" }, { kind = "sin", omega = 2.0 }]
//! theta = [1.0, -0.5]
//! theta_min = [0.0, -2.0]
//! theta_max = [2.0, 1.0]
//! x0 = [0.5]
//! disturbance = { kind = "sinusoid", amplitude = 0.2, frequency_hz = 1.0 }
//!
//! [reference]
//! kind = "sinusoids"
//! terms = [{ amplitude = 1.0, frequency_hz = 0.5 }]
//!
//! [controller]
//! law = "dcarc"
//! k = 10.0
//! epsilon = 0.01
//! gamma = [20.0, 20.0]
//!
//! [simulation]
//! mode = "continuous"
//! t_end = 10.0
//! ```

use super::regressor::TermSpec;
use crate::noise::DisturbanceSpec;
use crate::plan::PhiDSource;
use crate::reference::ReferenceSpec;
use crate::scenario::{RobustFormSpec, SimulationSpec};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// A dcarc scenario file: a plant, a reference, a controller and how to
/// simulate them (every key: docs/scenarios.md).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Name used in reports.
    pub name: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// The plant `x⁽ⁿ⁾ = φ(x)ᵀθ + Δ(x,t) + u`.
    pub plant: PlantSpec,
    /// The reference `y_d(t)`.
    pub reference: ReferenceSpec,
    /// The controller.
    pub controller: ControllerSpec,
    /// How to simulate.
    pub simulation: SimulationSpec,
    /// Sensor models (sampled mode).
    #[serde(default)]
    pub sensor: SensorSpec,
}

/// The plant of eqs. (1)/(22).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PlantSpec {
    /// The plant kind: `"normal_form"`, the default (`"manipulator"` makes the
    /// file a manipulator scenario, with its own keys).
    #[serde(default)]
    pub kind: Option<NormalFormKind>,
    /// Order n, 1 ≤ n ≤ 6 (n = 1: eq. (1); the state is x_1 … x_n, y = x_1).
    pub order: usize,
    /// Regressor terms φ_i(x) from the catalogue, one per parameter (p ≥ 1);
    /// a term's `x = j` is a 1-based state index.
    pub regressor: Vec<TermSpec>,
    /// True parameters θ (unknown to the controller).
    pub theta: Vec<f64>,
    /// Lower bounds θ_min of A1.
    pub theta_min: Vec<f64>,
    /// Upper bounds θ_max of A1.
    pub theta_max: Vec<f64>,
    /// Initial state x(0) = [x_1, …, x_n]: n entries, in state units.
    pub x0: Vec<f64>,
    /// Uncertain nonlinearity Δ(x,t) (default zero).
    #[serde(default = "zero_disturbance")]
    pub disturbance: DisturbanceSpec,
    /// The bound δ the controller is told; default: the disturbance's own bound.
    #[serde(default)]
    pub delta: Option<f64>,
    /// First-order input dynamics (42)–(43) (`law = "dcarc_backstepping"` only).
    #[serde(default)]
    pub input: Option<InputSpec>,
    /// Units of time, output and input, for plot labels only (default: none shown).
    #[serde(default)]
    pub units: Option<UnitsSpec>,
}

/// The value of `[plant] kind` of a single-input scenario (the default when
/// the key is absent).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum NormalFormKind {
    /// A single-input plant in normal form, (1)/(22).
    NormalForm,
}

/// Units of the plant's signals, used only to label plots and reports (`y [m]`); the
/// simulation does not read them.
///
/// ```toml
/// [plant]
/// units = { time = "s", y = "m", u = "N" }   # every entry optional
/// ```
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct UnitsSpec {
    /// Unit of time t (non-empty, at most 16 printable characters).
    #[serde(default)]
    pub time: Option<String>,
    /// Unit of the output y = x_1 and of the reference y_d (same rule).
    #[serde(default)]
    pub y: Option<String>,
    /// Unit of the input u (same rule).
    #[serde(default)]
    pub u: Option<String>,
}

/// The input layer (43) of a plant with first-order input dynamics:
/// `u̇ = φ_u(x,u)ᵀθ + Δ_u(x,t) + v`, with the SAME θ as the state layer.
///
/// ```toml
/// [plant.input]
/// # one term per parameter, aligned with plant.regressor / theta;
/// # `zero` where θ_i does not enter this layer; x = "u" reads the input u
/// regressor = [{ kind = "zero" }, { kind = "power", x = 2, k = 1 }, { kind = "power", x = "u", k = 1 }]
/// disturbance = { kind = "sinusoid", amplitude = 0.05, frequency_hz = 2.0 }
/// delta_u = 0.05     # optional; default: the disturbance's own bound
/// u0 = 0.0           # optional; default: α(0), i.e. z_u(0) = 0
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct InputSpec {
    /// φ_u(x, u) terms, one per parameter (p entries, the same order as
    /// `plant.regressor`); terms may use `x = "u"`.
    pub regressor: Vec<TermSpec>,
    /// Δ_u (default zero), from the disturbance catalogue (evaluated at x, t).
    #[serde(default = "zero_disturbance")]
    pub disturbance: DisturbanceSpec,
    /// The bound δ_u the controller is told; default: the disturbance's own bound.
    #[serde(default)]
    pub delta_u: Option<f64>,
    /// Initial input u(0); default: α(0) (so that z_u(0) = 0).
    #[serde(default)]
    pub u0: Option<f64>,
}

fn zero_disturbance() -> DisturbanceSpec {
    DisturbanceSpec::Zero {}
}

/// PID gains: either `omega` (the pole-placement rule of `dcarc::pid`) or explicit gains.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema, Default)]
#[serde(deny_unknown_fields)]
pub struct PidSpec {
    /// Closed-loop pole location −ω of the tuning rule, rad/s.
    #[serde(default)]
    pub omega: Option<f64>,
    /// k_p (explicit gains instead of `omega`).
    #[serde(default)]
    pub kp: Option<f64>,
    /// k_i.
    #[serde(default)]
    pub ki: Option<f64>,
    /// k_d.
    #[serde(default)]
    pub kd: Option<f64>,
    /// Derivative filter time constant T_f (default from the rule).
    #[serde(default)]
    pub t_f: Option<f64>,
    /// Anti-windup tracking time T_t (default from the rule).
    #[serde(default)]
    pub t_t: Option<f64>,
}

/// How `h` is obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema, Default)]
#[serde(rename_all = "snake_case")]
pub enum HBoundSpec {
    /// `h = Σ |φ_i| θ_M,i + δ`.
    #[default]
    Elementwise,
    /// `h = ‖φ‖‖θ_M‖ + δ` (eq. (14)).
    Norm,
    /// `h = h_given`.
    Given,
}

/// How δ_φ of (10) is obtained (first-order DCARC).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema, Default)]
#[serde(rename_all = "snake_case")]
pub enum DeltaPhiSpec {
    /// Option 2: computed on-line from φ(x), φ_d and the box (evaluates φ(x)).
    #[default]
    Computed,
    /// Option 3: closed-form local bound from the catalogue.
    Catalogue,
    /// Option 1: the constant `delta_phi_value`.
    Constant,
}

/// The compensator `ẋ_c = A_c x_c + B_c e_1`, `y_c = C_c x_c` of (24).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum CompensatorSpec {
    /// No compensator (n_c = 0).
    None {},
    /// An integrator: `A_c = 0`, `B_c = 1`, `C_c = k_i` (a PID-like sliding surface).
    Integrator {
        /// Integral gain `k_i`.
        k_i: f64,
    },
    /// A general state-space compensator.
    StateSpace {
        /// `A_c` as rows (n_c × n_c).
        a: Vec<Vec<f64>>,
        /// `B_c` (n_c entries).
        b: Vec<f64>,
        /// `C_c` (n_c entries).
        c: Vec<f64>,
    },
}

impl Default for CompensatorSpec {
    fn default() -> Self {
        CompensatorSpec::None {}
    }
}

impl CompensatorSpec {
    /// Number of compensator states n_c.
    pub fn len(&self) -> usize {
        match self {
            CompensatorSpec::None {} => 0,
            CompensatorSpec::Integrator { .. } => 1,
            CompensatorSpec::StateSpace { b, .. } => b.len(),
        }
    }

    /// `true` for no compensator.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// `(A_c rows, B_c, C_c)`.
    pub fn matrices(&self) -> (Vec<Vec<f64>>, Vec<f64>, Vec<f64>) {
        match self {
            CompensatorSpec::None {} => (vec![], vec![], vec![]),
            CompensatorSpec::Integrator { k_i } => (vec![vec![0.0]], vec![1.0], vec![*k_i]),
            CompensatorSpec::StateSpace { a, b, c } => (a.clone(), b.clone(), c.clone()),
        }
    }
}

/// The controller of a scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ControllerSpec {
    /// Which law.
    pub law: LawKind,
    /// Convergence rate k > 0, 1/s (all laws but `pid`; required).
    #[serde(default)]
    pub k: Option<f64>,
    /// ε > 0: the final accuracy is √(ε/k) (all laws but `pid`; required).
    #[serde(default)]
    pub epsilon: Option<f64>,
    /// PID gains (`law = "pid"` only).
    #[serde(default)]
    pub pid: Option<PidSpec>,
    /// Linear gain k_s1 (default: the smallest the conditions allow).
    #[serde(default)]
    pub k_s1: Option<f64>,
    /// Form of u_s2 (default `"tanh"`).
    #[serde(default)]
    pub robust: RobustFormSpec,
    /// How h is computed (default `"elementwise"`).
    #[serde(default)]
    pub h_bound: HBoundSpec,
    /// h when `h_bound = "given"`.
    #[serde(default)]
    pub h_given: Option<f64>,
    /// Diagonal of Γ, one entry per parameter (ignored by `drc`; all laws but `pid`).
    #[serde(default)]
    pub gamma: Option<Vec<f64>>,
    /// θ̂(0); default: the midpoint of the box.
    #[serde(default)]
    pub theta_hat0: Option<Vec<f64>>,
    /// How δ_φ of (10)/(23) is obtained (default `"computed"`).
    #[serde(default)]
    pub delta_phi: DeltaPhiSpec,
    /// δ_φ when `delta_phi = "constant"`: n entries, `|φ̃ᵀθ| ≤ δ_φᵀ|e|` (eq. (10)/(23)).
    #[serde(default)]
    pub delta_phi_value: Option<Vec<f64>>,
    /// Normal form: the margins `m_j` of the operating region
    /// `|x_j| ≤ max_t |x_d,j(t)| + m_j` over which `delta_phi = "catalogue"`
    /// bounds the regressor's derivatives (default `0.1 + 0.25 max_t |x_d,j|`).
    #[serde(default)]
    pub region_margin: Option<Vec<f64>>,
    /// Normal form: `L̄ = [l_1 … l_{n−1}]` of (25) (required for n ≥ 2).
    #[serde(default)]
    pub l_bar: Option<Vec<f64>>,
    /// Normal form: the dynamic compensator (24) (default none).
    #[serde(default)]
    pub compensator: CompensatorSpec,
    /// Normal form: `Q_ξ` of (30), rows (default identity).
    #[serde(default)]
    pub q_xi: Option<Vec<Vec<f64>>>,
    /// Normal form: `k_Q` of (34) (default λ_min(Q_ξ)/2).
    #[serde(default)]
    pub k_q: Option<f64>,
    /// φ_d on-line or from an off-line table (default `"online"`; `"table"`: sampled mode only).
    #[serde(default)]
    pub phi_d: PhiDSource,
    /// Actuator limits `[u_min, u_max]`, input units (default: none).
    #[serde(default)]
    pub u_limits: Option<Vec<f64>>,
    /// Backstepping: ε_u > 0 of (51) (required).
    #[serde(default)]
    pub epsilon_u: Option<f64>,
    /// Backstepping: k_su of (46) (default: the smallest (55) allows).
    #[serde(default)]
    pub k_su: Option<f64>,
    /// Backstepping: d_1 > 0 of (55) (default k).
    #[serde(default)]
    pub d_1: Option<f64>,
    /// Backstepping: 0 < d_2 < λ_min(Q_ξ) − k_Q of (55) (default half the limit).
    #[serde(default)]
    pub d_2: Option<f64>,
    /// Backstepping: 0 < d_3 < k of (55) (default k/2).
    #[serde(default)]
    pub d_3: Option<f64>,
    /// Backstepping: form of v_s2 (52) (default tanh).
    #[serde(default)]
    pub robust_u: Option<RobustFormSpec>,
    /// Backstepping: how h_u of (52) is computed (default element-wise).
    #[serde(default)]
    pub h_u_bound: Option<HBoundSpec>,
    /// Backstepping: h_u when `h_u_bound = "given"`.
    #[serde(default)]
    pub h_u_given: Option<f64>,
    /// Backstepping: δ_φu3 ≥ 0 of (44)–(45), `|φ̃_uᵀθ| ≤ δ_φu3 ‖x_e‖ + δ_φu4 |z_u|`
    /// (required unless every input-layer term is `zero`/`constant`).
    #[serde(default)]
    pub delta_phi_u3: Option<f64>,
    /// Backstepping: δ_φu4 ≥ 0 of (44)–(45) (required like `delta_phi_u3`).
    #[serde(default)]
    pub delta_phi_u4: Option<f64>,
    /// Backstepping: a bound on |∂α_s/∂ξ| over the operating region for (55)
    /// (default: computed, which needs `h_bound = "given"`; required otherwise).
    #[serde(default)]
    pub alpha_s_xi_bound: Option<f64>,
    /// Backstepping: partials of α_s (default `closed_form` when
    /// `h_bound = "given"`, else `autodiff`).
    #[serde(default)]
    pub partials: Option<PartialsSpec>,
}

impl ControllerSpec {
    /// `true` if the key `key` of `[controller]` is given: an optional key
    /// present, a key with a default set to another value (what the law-keys
    /// rules check, [`crate::rules::LawKeys`]); `false` for a key this table
    /// does not have.
    pub fn given(&self, key: &str) -> bool {
        match key {
            "law" => true,
            "k" => self.k.is_some(),
            "epsilon" => self.epsilon.is_some(),
            "pid" => self.pid.is_some(),
            "k_s1" => self.k_s1.is_some(),
            "robust" => self.robust != RobustFormSpec::default(),
            "h_bound" => self.h_bound != HBoundSpec::default(),
            "h_given" => self.h_given.is_some(),
            "gamma" => self.gamma.is_some(),
            "theta_hat0" => self.theta_hat0.is_some(),
            "delta_phi" => self.delta_phi != DeltaPhiSpec::default(),
            "delta_phi_value" => self.delta_phi_value.is_some(),
            "region_margin" => self.region_margin.is_some(),
            "l_bar" => self.l_bar.is_some(),
            "compensator" => self.compensator != CompensatorSpec::default(),
            "q_xi" => self.q_xi.is_some(),
            "k_q" => self.k_q.is_some(),
            "phi_d" => self.phi_d != PhiDSource::default(),
            "u_limits" => self.u_limits.is_some(),
            "epsilon_u" => self.epsilon_u.is_some(),
            "k_su" => self.k_su.is_some(),
            "d_1" => self.d_1.is_some(),
            "d_2" => self.d_2.is_some(),
            "d_3" => self.d_3.is_some(),
            "robust_u" => self.robust_u.is_some(),
            "h_u_bound" => self.h_u_bound.is_some(),
            "h_u_given" => self.h_u_given.is_some(),
            "delta_phi_u3" => self.delta_phi_u3.is_some(),
            "delta_phi_u4" => self.delta_phi_u4.is_some(),
            "alpha_s_xi_bound" => self.alpha_s_xi_bound.is_some(),
            "partials" => self.partials.is_some(),
            _ => false,
        }
    }

    /// The partials method a backstepping scenario uses (explicit or default).
    pub fn partials_method(&self) -> PartialsSpec {
        self.partials
            .unwrap_or(if self.h_bound == HBoundSpec::Given {
                PartialsSpec::ClosedForm
            } else {
                PartialsSpec::Autodiff
            })
    }
}

/// Sensor models applied to the measured state in sampled mode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema, Default)]
#[serde(deny_unknown_fields)]
pub struct SensorSpec {
    /// Standard deviation of additive Gaussian noise per state entry (default 0).
    #[serde(default)]
    pub noise_std: Option<Vec<f64>>,
    /// Quantisation step per state entry (0 = none).
    #[serde(default)]
    pub quantum: Option<Vec<f64>>,
    /// Seed of the noise generator (default 0).
    #[serde(default)]
    pub seed: u64,
    /// The controller measures only x_1; x_2 … x_n are backward differences
    /// of the measured x_1 (an encoder axis without a velocity sensor). Sampled mode, n ≥ 2.
    #[serde(default)]
    pub differentiate: bool,
}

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

impl crate::rules::NamedLaw for LawKind {
    fn name(self) -> &'static str {
        LawKind::name(self)
    }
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
/// Largest plant order supported by scenario files.
pub const MAX_ORDER: usize = 6;
