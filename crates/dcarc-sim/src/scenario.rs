//! Scenario files: one TOML document describing a plant, a reference, a
//! controller and how to simulate them.
//!
//! Parsing is strict (unknown keys and wrong types are errors that name the
//! key path), then every field is checked against its rule in
//! [`Scenario::validate`]; all rules live in this file. A scenario that
//! passes validation builds without panicking.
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

use crate::error::FieldError;
use crate::integrate::DpOptions;
use crate::noise::DisturbanceSpec;
use crate::reference::ReferenceSpec;
use crate::regressor::TermSpec;
use serde::{Deserialize, Serialize};
use std::fmt;

/// A complete scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantSpec {
    /// Order n ≥ 1 (n = 1: eq. (1)).
    pub order: usize,
    /// Regressor terms φ_i(x) from the catalogue.
    pub regressor: Vec<TermSpec>,
    /// True parameters θ (unknown to the controller).
    pub theta: Vec<f64>,
    /// Lower bounds θ_min of A1.
    pub theta_min: Vec<f64>,
    /// Upper bounds θ_max of A1.
    pub theta_max: Vec<f64>,
    /// Initial state x(0).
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
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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

/// Which law.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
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
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PartialsSpec {
    /// Constant gains (`h_bound = "given"`): constant ∂α_s/∂x_ξ, ∂α_s/∂t = 0.
    ClosedForm,
    /// Forward-mode automatic differentiation of the generic α_s (any h).
    Autodiff,
}

/// PID gains: either `omega` (the pole-placement rule of `dcarc::pid`) or explicit gains.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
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

/// `u_s2` form.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum RobustFormSpec {
    /// Eq. (15).
    #[default]
    Tanh,
    /// Eq. (16).
    Quadratic,
}

/// How `h` is obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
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
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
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
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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

/// Where φ_d comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum PhiDSource {
    /// Evaluate φ(x_d(t)) at every step.
    #[default]
    Online,
    /// Tabulate φ_d at the sample instants before the run (sampled mode).
    Table,
}

/// The controller of a scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerSpec {
    /// Which law.
    pub law: LawKind,
    /// Convergence rate k > 0 (all laws but `pid`).
    #[serde(default)]
    pub k: Option<f64>,
    /// ε > 0 (all laws but `pid`).
    #[serde(default)]
    pub epsilon: Option<f64>,
    /// PID gains (`law = "pid"` only).
    #[serde(default)]
    pub pid: Option<PidSpec>,
    /// Linear gain k_s1 (default: the smallest the conditions allow).
    #[serde(default)]
    pub k_s1: Option<f64>,
    /// Form of u_s2.
    #[serde(default)]
    pub robust: RobustFormSpec,
    /// How h is computed.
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
    /// δ_φ option (first-order DCARC).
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
    /// φ_d on-line or from an off-line table.
    #[serde(default)]
    pub phi_d: PhiDSource,
    /// Actuator limits `[u_min, u_max]`.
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

/// Continuous (theorem) or sampled-data (implementation) simulation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// Controller inside the ODE right-hand side (spec §6).
    Continuous,
    /// Period T_s, zero-order hold, discrete laws (spec §6).
    Sampled,
}

/// Continuous-mode integrator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum IntegratorKind {
    /// Fixed-step RK4 with step `step`.
    Rk4,
    /// Adaptive Dormand–Prince 5(4) with `rtol`, `atol`.
    #[default]
    Dopri5,
}

/// How to simulate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimulationSpec {
    /// Mode.
    pub mode: Mode,
    /// Final time > 0, s.
    pub t_end: f64,
    /// Continuous mode: integrator.
    #[serde(default)]
    pub integrator: IntegratorKind,
    /// Continuous RK4: step, s (default 1e-4).
    #[serde(default)]
    pub step: Option<f64>,
    /// Continuous Dormand–Prince: relative tolerance (default 1e-8).
    #[serde(default)]
    pub rtol: Option<f64>,
    /// Continuous Dormand–Prince: absolute tolerance (default 1e-10).
    #[serde(default)]
    pub atol: Option<f64>,
    /// Sampled mode: sample period T_s, s.
    #[serde(default)]
    pub sample_period: Option<f64>,
    /// Sampled mode: RK4 sub-steps of the plant per sample (default 10).
    #[serde(default)]
    pub substeps: Option<usize>,
    /// Interval between logged rows, s (default 1e-3; sampled: rounded to a
    /// whole number of samples).
    #[serde(default)]
    pub output_interval: Option<f64>,
    /// Length of the final window for steady-state metrics, s (default 20 % of t_end).
    #[serde(default)]
    pub final_window: Option<f64>,
    /// A state entry beyond this magnitude stops the run as diverged (default 1e6).
    #[serde(default)]
    pub divergence_bound: Option<f64>,
    /// Settling band for the transient metric: the settling time is the last
    /// time |e_1| exceeds it (default 2 % of max |y_d|, at least 1e-9).
    #[serde(default)]
    pub settle_band: Option<f64>,
}

/// Sensor models applied to the measured state in sampled mode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct SensorSpec {
    /// Standard deviation of additive Gaussian noise per state entry (default 0).
    #[serde(default)]
    pub noise_std: Option<Vec<f64>>,
    /// Quantisation step per state entry (0 = none).
    #[serde(default)]
    pub quantum: Option<Vec<f64>>,
    /// Seed of the noise generator.
    #[serde(default)]
    pub seed: u64,
    /// The controller measures only x_1; x_2 … x_n are backward differences
    /// of the measured x_1 (an encoder axis without a velocity sensor). Sampled mode, n ≥ 2.
    #[serde(default)]
    pub differentiate: bool,
}

/// Why a scenario was refused.
#[derive(Debug, Clone, PartialEq)]
pub enum ScenarioError {
    /// The document is not valid TOML or does not match the schema (wrong
    /// type, unknown or missing key); `path` is the key path.
    Parse {
        /// Key path where parsing failed (may be empty for syntax errors).
        path: String,
        /// The parser's message (with line and column).
        message: String,
    },
    /// A field breaks a rule.
    Field(FieldError),
    /// The file could not be read.
    Io(String),
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ScenarioError::Parse { path, message } if path.is_empty() || path == "." => {
                write!(f, "invalid scenario: {message}")
            }
            ScenarioError::Parse { path, message } => {
                write!(f, "invalid scenario at `{path}`: {message}")
            }
            ScenarioError::Field(e) => write!(f, "invalid scenario: {e}"),
            ScenarioError::Io(e) => write!(f, "cannot read scenario: {e}"),
        }
    }
}

impl std::error::Error for ScenarioError {}

impl From<FieldError> for ScenarioError {
    fn from(e: FieldError) -> Self {
        ScenarioError::Field(e)
    }
}

/// Strict TOML parsing that reports the key path of a schema error.
pub fn parse_toml<T: serde::de::DeserializeOwned>(text: &str) -> Result<T, ScenarioError> {
    let de = toml::Deserializer::parse(text).map_err(|e| ScenarioError::Parse {
        path: String::new(),
        message: e.to_string().trim().to_string(),
    })?;
    serde_path_to_error::deserialize(de).map_err(|e| {
        let message = e.inner().to_string().trim().to_string();
        let path = refine_path(text, &e.path().to_string(), &message);
        ScenarioError::Parse { path, message }
    })
}

/// Inside an internally tagged item (a regressor term, a reference, a
/// disturbance) serde reports the path of the item, not of the field: find
/// the one key of that item whose value is the one the message quotes.
fn refine_path(text: &str, path: &str, message: &str) -> String {
    let Ok(doc) = text.parse::<toml::Table>() else {
        return path.to_string();
    };
    let mut v = toml::Value::Table(doc);
    for part in path.split('.') {
        let (name, idx) = match part.split_once('[') {
            Some((n, rest)) => (n, rest.trim_end_matches(']').parse::<usize>().ok()),
            None => (part, None),
        };
        let Some(next) = v.get(name).cloned() else {
            return path.to_string();
        };
        v = match idx {
            Some(i) => match next.get(i) {
                Some(x) => x.clone(),
                None => return path.to_string(),
            },
            None => next,
        };
    }
    let quoted = |x: &toml::Value| match x {
        toml::Value::String(s) => Some(format!("string {s:?}")),
        toml::Value::Integer(i) => Some(format!("integer `{i}`")),
        toml::Value::Float(f) => Some(format!("floating point `{f}`")),
        toml::Value::Boolean(b) => Some(format!("boolean `{b}`")),
        _ => None,
    };
    // Every leaf below the item, with its relative path.
    fn leaves(v: &toml::Value, at: String, out: &mut Vec<(String, toml::Value)>) {
        match v {
            toml::Value::Table(t) => {
                for (k, x) in t {
                    if k != "kind" {
                        leaves(x, format!("{at}.{k}"), out);
                    }
                }
            }
            toml::Value::Array(a) => {
                for (i, x) in a.iter().enumerate() {
                    leaves(x, format!("{at}[{i}]"), out);
                }
            }
            other => out.push((at, other.clone())),
        }
    }
    let mut all = Vec::new();
    leaves(&v, String::new(), &mut all);
    let hits: Vec<&String> = all
        .iter()
        .filter(|(_, x)| quoted(x).is_some_and(|q| message.contains(&q)))
        .map(|(p, _)| p)
        .collect();
    match hits.as_slice() {
        [k] => format!("{path}{k}"),
        _ => path.to_string(),
    }
}

/// Rule helpers shared by every validation in the crate.
pub mod rules {
    use crate::error::FieldError;

    /// `v` finite.
    pub fn finite(path: &str, v: f64) -> Result<(), FieldError> {
        if v.is_finite() {
            Ok(())
        } else {
            Err(FieldError::new(path, v, "must be a finite number"))
        }
    }

    /// `v` finite and > 0.
    pub fn positive(path: &str, v: f64) -> Result<(), FieldError> {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(FieldError::new(path, v, "must be finite and > 0"))
        }
    }

    /// `v` finite and ≥ 0.
    pub fn non_negative(path: &str, v: f64) -> Result<(), FieldError> {
        if v.is_finite() && v >= 0.0 {
            Ok(())
        } else {
            Err(FieldError::new(path, v, "must be finite and >= 0"))
        }
    }

    /// Every entry satisfies `rule`; errors name `path[i]`.
    pub fn each(
        path: &str,
        v: &[f64],
        rule: fn(&str, f64) -> Result<(), FieldError>,
    ) -> Result<(), FieldError> {
        for (i, &x) in v.iter().enumerate() {
            rule(&format!("{path}[{i}]"), x)?;
        }
        Ok(())
    }

    /// Length check.
    pub fn len(path: &str, v: &[f64], expected: usize, what: &str) -> Result<(), FieldError> {
        if v.len() == expected {
            Ok(())
        } else {
            Err(FieldError::new(
                path,
                format!("{:?} (length {})", v, v.len()),
                format!("must have {expected} entries ({what})"),
            ))
        }
    }
}

/// Largest plant order supported by scenario files.
pub const MAX_ORDER: usize = 6;

impl Scenario {
    /// Parses and validates a scenario document.
    pub fn from_toml_str(text: &str) -> Result<Self, ScenarioError> {
        let s: Scenario = parse_toml(text)?;
        s.validate()?;
        Ok(s)
    }

    /// Reads, parses and validates a scenario file.
    pub fn from_file(path: &std::path::Path) -> Result<Self, ScenarioError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| ScenarioError::Io(format!("{}: {e}", path.display())))?;
        Self::from_toml_str(&text)
    }

    /// Checks every rule; the first broken one is returned.
    pub fn validate(&self) -> Result<(), FieldError> {
        use rules::*;
        let pl = &self.plant;
        let n = pl.order;
        if n == 0 || n > MAX_ORDER {
            return Err(FieldError::new(
                "plant.order",
                n,
                format!("must be in 1..={MAX_ORDER}"),
            ));
        }
        if pl.regressor.is_empty() {
            return Err(FieldError::new(
                "plant.regressor",
                "[]",
                "needs at least one term (p >= 1)",
            ));
        }
        for (i, t) in pl.regressor.iter().enumerate() {
            t.validate(&format!("plant.regressor[{i}]"), n)?;
        }
        let p = pl.regressor.len();
        len("plant.theta", &pl.theta, p, "one per regressor term")?;
        len(
            "plant.theta_min",
            &pl.theta_min,
            p,
            "one per regressor term",
        )?;
        len(
            "plant.theta_max",
            &pl.theta_max,
            p,
            "one per regressor term",
        )?;
        each("plant.theta", &pl.theta, finite)?;
        each("plant.theta_min", &pl.theta_min, finite)?;
        each("plant.theta_max", &pl.theta_max, finite)?;
        for i in 0..p {
            if pl.theta_min[i] >= pl.theta_max[i] {
                return Err(FieldError::new(
                    format!("plant.theta_min[{i}]"),
                    pl.theta_min[i],
                    format!("must be < plant.theta_max[{i}] = {} (A1)", pl.theta_max[i]),
                ));
            }
            if !(pl.theta[i] > pl.theta_min[i] && pl.theta[i] < pl.theta_max[i]) {
                return Err(FieldError::new(
                    format!("plant.theta[{i}]"),
                    pl.theta[i],
                    format!(
                        "must lie strictly inside (theta_min, theta_max) = ({}, {}) (A1)",
                        pl.theta_min[i], pl.theta_max[i]
                    ),
                ));
            }
        }
        len("plant.x0", &pl.x0, n, "one per state")?;
        each("plant.x0", &pl.x0, finite)?;
        pl.disturbance.validate("plant.disturbance")?;
        if let Some(d) = pl.delta {
            non_negative("plant.delta", d)?;
        }

        self.reference.validate("reference")?;
        if let ReferenceSpec::FilteredSquare { period, .. } = &self.reference {
            if self.simulation.t_end / (0.5 * period) > 1e9 {
                return Err(FieldError::new(
                    "reference.period",
                    period,
                    format!(
                        "too short for t_end = {}: at most 1e9 switchings per run",
                        self.simulation.t_end
                    ),
                ));
            }
        }
        let backstepping = self.controller.law == LawKind::DcarcBackstepping;
        if let ReferenceSpec::FilteredSquare { order, .. } = &self.reference {
            if backstepping && *order < n + 2 {
                return Err(FieldError::new(
                    "reference.order",
                    order,
                    format!(
                        "must be >= n + 2 = {} for law = \"dcarc_backstepping\", so that y_d^(n+1), which the law (46) uses, is continuous",
                        n + 2
                    ),
                ));
            }
            if *order < n + 1 {
                return Err(FieldError::new(
                    "reference.order",
                    order,
                    format!(
                        "must be >= n + 1 = {} so that y_d^(n), which the law uses, is continuous",
                        n + 1
                    ),
                ));
            }
        }

        let c = &self.controller;
        let need = |field: &str| {
            FieldError::new(
                format!("controller.{field}"),
                "(missing)",
                format!("required for law = {:?}", c.law).to_lowercase(),
            )
        };
        let forbid = |field: &str| {
            FieldError::new(
                format!("controller.{field}"),
                "(given)",
                "not used by law = \"pid\": remove it",
            )
        };
        if c.law == LawKind::Pid {
            for (f, given) in [
                ("k", c.k.is_some()),
                ("epsilon", c.epsilon.is_some()),
                ("gamma", c.gamma.is_some()),
            ] {
                if given {
                    return Err(forbid(f));
                }
            }
            let Some(ps) = &c.pid else {
                return Err(need("pid"));
            };
            if n > 2 {
                return Err(FieldError::new(
                    "controller.law",
                    "\"pid\"",
                    format!("a PID controls plants of order 1 or 2; this plant has order {n}"),
                ));
            }
            match (ps.omega, ps.kp) {
                (Some(w), None) => positive("controller.pid.omega", w)?,
                (None, Some(kp)) => {
                    non_negative("controller.pid.kp", kp)?;
                    for (f, v) in [("ki", ps.ki), ("kd", ps.kd)] {
                        if let Some(v) = v {
                            non_negative(&format!("controller.pid.{f}"), v)?;
                        }
                    }
                }
                (Some(_), Some(kp)) => {
                    return Err(FieldError::new(
                        "controller.pid.kp",
                        kp,
                        "give either omega (tuning rule) or explicit gains, not both",
                    ))
                }
                (None, None) => {
                    return Err(FieldError::new(
                        "controller.pid",
                        "{}",
                        "needs omega (tuning rule) or kp",
                    ))
                }
            }
            if ps.omega.is_some() && (ps.ki.is_some() || ps.kd.is_some()) {
                return Err(FieldError::new(
                    "controller.pid",
                    "omega with ki/kd",
                    "give either omega (tuning rule) or explicit gains, not both",
                ));
            }
            for (f, v) in [("t_f", ps.t_f), ("t_t", ps.t_t)] {
                if let Some(v) = v {
                    positive(&format!("controller.pid.{f}"), v)?;
                }
            }
        } else if c.pid.is_some() {
            return Err(FieldError::new(
                "controller.pid",
                "(given)",
                "only used by law = \"pid\"",
            ));
        }
        let k = if c.law == LawKind::Pid {
            1.0
        } else {
            c.k.ok_or_else(|| need("k"))?
        };
        let epsilon = if c.law == LawKind::Pid {
            1.0
        } else {
            c.epsilon.ok_or_else(|| need("epsilon"))?
        };
        positive("controller.k", k)?;
        positive("controller.epsilon", epsilon)?;
        if let Some(k) = c.k_s1 {
            positive("controller.k_s1", k)?;
        }
        if c.law != LawKind::Pid {
            let gamma = c.gamma.as_ref().ok_or_else(|| need("gamma"))?;
            len("controller.gamma", gamma, p, "one per parameter")?;
            each("controller.gamma", gamma, non_negative)?;
        }
        match (c.h_bound, c.h_given) {
            (HBoundSpec::Given, None) => {
                return Err(FieldError::new(
                    "controller.h_given",
                    "(missing)",
                    "required when h_bound = \"given\"",
                ))
            }
            (HBoundSpec::Given, Some(h)) => non_negative("controller.h_given", h)?,
            (_, Some(h)) => {
                return Err(FieldError::new(
                    "controller.h_given",
                    h,
                    "only allowed with h_bound = \"given\"",
                ))
            }
            _ => {}
        }
        match (&c.delta_phi, &c.delta_phi_value) {
            (DeltaPhiSpec::Constant, None) => {
                return Err(FieldError::new(
                    "controller.delta_phi_value",
                    "(missing)",
                    "required when delta_phi = \"constant\"",
                ))
            }
            (DeltaPhiSpec::Constant, Some(d)) => {
                len(
                    "controller.delta_phi_value",
                    d,
                    n,
                    "one per state: |phi~ theta| <= delta_phi^T |e| (23)",
                )?;
                each("controller.delta_phi_value", d, non_negative)?;
            }
            (_, Some(d)) => {
                return Err(FieldError::new(
                    "controller.delta_phi_value",
                    format!("{d:?}"),
                    "only allowed with delta_phi = \"constant\"",
                ))
            }
            _ => {}
        }
        let nc = c.compensator.len();
        let first_order_law = n == 1 && nc == 0;
        let uses_delta_phi = matches!(c.law, LawKind::Dcarc | LawKind::Drc);
        if c.delta_phi == DeltaPhiSpec::Computed && !first_order_law && uses_delta_phi {
            return Err(FieldError::new(
                "controller.delta_phi",
                "\"computed\"",
                "the on-line delta_phi (spec §3 option 2) exists only for n = 1 without compensator; use \"catalogue\" or \"constant\"",
            ));
        }
        if let Some(m) = &c.region_margin {
            len("controller.region_margin", m, n, "one per state")?;
            each("controller.region_margin", m, non_negative)?;
        }
        match (&c.l_bar, n) {
            (None, 1) => {}
            (None, _) => {
                return Err(FieldError::new(
                    "controller.l_bar",
                    "(missing)",
                    format!("required for order n = {n}: n - 1 = {} entries", n - 1),
                ))
            }
            (Some(l), _) => {
                len(
                    "controller.l_bar",
                    l,
                    n - 1,
                    "n - 1 entries [l_1 … l_(n-1)] of (25)",
                )?;
                each("controller.l_bar", l, finite)?;
            }
        }
        match &c.compensator {
            CompensatorSpec::None {} => {}
            CompensatorSpec::Integrator { k_i } => finite("controller.compensator.k_i", *k_i)?,
            CompensatorSpec::StateSpace { a, b, c: cc } => {
                if b.is_empty() || b.len() > 4 {
                    return Err(FieldError::new(
                        "controller.compensator.b",
                        format!("{b:?}"),
                        "n_c = length of b must be in 1..=4",
                    ));
                }
                each("controller.compensator.b", b, finite)?;
                len(
                    "controller.compensator.c",
                    cc,
                    b.len(),
                    "n_c entries (the length of b)",
                )?;
                each("controller.compensator.c", cc, finite)?;
                if a.len() != b.len() {
                    return Err(FieldError::new(
                        "controller.compensator.a",
                        format!("{} rows", a.len()),
                        format!("A_c must be square n_c x n_c = {0} x {0}", b.len()),
                    ));
                }
                for (i, row) in a.iter().enumerate() {
                    len(
                        &format!("controller.compensator.a[{i}]"),
                        row,
                        b.len(),
                        "A_c must be square n_c x n_c",
                    )?;
                    each(&format!("controller.compensator.a[{i}]"), row, finite)?;
                }
            }
        }
        let nx = nc + n - 1;
        if let Some(q) = &c.q_xi {
            if q.len() != nx {
                return Err(FieldError::new(
                    "controller.q_xi",
                    format!("{} rows", q.len()),
                    format!("Q_xi must be (n_c + n - 1) x (n_c + n - 1) = {nx} x {nx}"),
                ));
            }
            for (i, row) in q.iter().enumerate() {
                len(
                    &format!("controller.q_xi[{i}]"),
                    row,
                    nx,
                    "Q_xi must be square",
                )?;
                each(&format!("controller.q_xi[{i}]"), row, finite)?;
                for j in 0..i {
                    if (q[i][j] - q[j][i]).abs() > 1e-12 * (1.0 + q[i][j].abs()) {
                        return Err(FieldError::new(
                            format!("controller.q_xi[{i}][{j}]"),
                            q[i][j],
                            format!("Q_xi must be symmetric: q_xi[{j}][{i}] = {}", q[j][i]),
                        ));
                    }
                }
            }
        }
        if let Some(kq) = c.k_q {
            positive("controller.k_q", kq)?;
        }
        if let Some(th) = &c.theta_hat0 {
            len("controller.theta_hat0", th, p, "one per parameter")?;
            each("controller.theta_hat0", th, finite)?;
            for i in 0..p {
                if th[i] < pl.theta_min[i] || th[i] > pl.theta_max[i] {
                    return Err(FieldError::new(
                        format!("controller.theta_hat0[{i}]"),
                        th[i],
                        format!(
                            "must lie in [theta_min, theta_max] = [{}, {}]",
                            pl.theta_min[i], pl.theta_max[i]
                        ),
                    ));
                }
            }
        }
        if let Some(ul) = &c.u_limits {
            len("controller.u_limits", ul, 2, "[u_min, u_max]")?;
            let (lo, hi) = (ul[0], ul[1]);
            finite("controller.u_limits[0]", lo)?;
            finite("controller.u_limits[1]", hi)?;
            if lo >= hi {
                return Err(FieldError::new(
                    "controller.u_limits",
                    format!("[{lo}, {hi}]"),
                    "must satisfy u_min < u_max",
                ));
            }
        }

        self.validate_backstepping()?;

        let sm = &self.simulation;
        positive("simulation.t_end", sm.t_end)?;
        if let Some(s) = sm.step {
            positive("simulation.step", s)?;
            if s > sm.t_end {
                return Err(FieldError::new(
                    "simulation.step",
                    s,
                    format!("must be <= t_end = {}", sm.t_end),
                ));
            }
        }
        if let Some(v) = sm.rtol {
            positive("simulation.rtol", v)?;
        }
        if let Some(v) = sm.atol {
            positive("simulation.atol", v)?;
        }
        if let Some(v) = sm.output_interval {
            positive("simulation.output_interval", v)?;
        }
        let rows = sm.t_end / sm.output_interval.unwrap_or(1e-3);
        if rows > 1e8 {
            return Err(FieldError::new(
                "simulation.output_interval",
                sm.output_interval.unwrap_or(1e-3),
                format!("t_end / output_interval = {rows:.3e} logged rows; at most 1e8"),
            ));
        }
        if sm.t_end > 1e7 {
            return Err(FieldError::new(
                "simulation.t_end",
                sm.t_end,
                "must be <= 1e7 s",
            ));
        }
        if let Some(v) = sm.final_window {
            positive("simulation.final_window", v)?;
            if v > sm.t_end {
                return Err(FieldError::new(
                    "simulation.final_window",
                    v,
                    format!("must be <= t_end = {}", sm.t_end),
                ));
            }
        }
        if let Some(v) = sm.divergence_bound {
            positive("simulation.divergence_bound", v)?;
        }
        if let Some(v) = sm.settle_band {
            positive("simulation.settle_band", v)?;
        }
        if self.sensor.differentiate {
            if sm.mode != Mode::Sampled {
                return Err(FieldError::new(
                    "sensor.differentiate",
                    true,
                    "differencing acts at samples: only allowed in sampled mode",
                ));
            }
            if n < 2 {
                return Err(FieldError::new(
                    "sensor.differentiate",
                    true,
                    "needs a plant of order n >= 2 (there is no derivative to estimate for n = 1)",
                ));
            }
        }
        match sm.mode {
            Mode::Sampled => {
                let Some(ts) = sm.sample_period else {
                    return Err(FieldError::new(
                        "simulation.sample_period",
                        "(missing)",
                        "required in sampled mode",
                    ));
                };
                positive("simulation.sample_period", ts)?;
                if ts > sm.t_end {
                    return Err(FieldError::new(
                        "simulation.sample_period",
                        ts,
                        format!("must be <= t_end = {}", sm.t_end),
                    ));
                }
                if let Some(s) = sm.substeps {
                    if s == 0 || s > 10_000 {
                        return Err(FieldError::new(
                            "simulation.substeps",
                            s,
                            "must be in 1..=10000",
                        ));
                    }
                }
                if (sm.t_end / ts) > 1e10 {
                    return Err(FieldError::new(
                        "simulation.sample_period",
                        ts,
                        "t_end / sample_period must be <= 1e10",
                    ));
                }
                let entries = sm.t_end / ts * p as f64;
                if c.phi_d == PhiDSource::Table && entries > 1e8 {
                    return Err(FieldError::new(
                        "controller.phi_d",
                        "\"table\"",
                        format!("the table would hold {entries:.3e} entries (t_end / sample_period × p); at most 1e8 per run: use phi_d = \"online\" or a shorter run"),
                    ));
                }
                for (name, given) in [
                    ("step", sm.step.is_some()),
                    ("rtol", sm.rtol.is_some()),
                    ("atol", sm.atol.is_some()),
                ] {
                    if given {
                        return Err(FieldError::new(format!("simulation.{name}"), "(given)", "a continuous-mode integrator setting: not used in sampled mode (the plant uses `substeps` RK4 steps per sample)"));
                    }
                }
            }
            Mode::Continuous => {
                if sm.sample_period.is_some() {
                    return Err(FieldError::new(
                        "simulation.sample_period",
                        sm.sample_period.unwrap_or_default(),
                        "only allowed in sampled mode (mode = \"sampled\")",
                    ));
                }
                if let Some(s) = sm.substeps {
                    return Err(FieldError::new(
                        "simulation.substeps",
                        s,
                        "only used in sampled mode (mode = \"sampled\")",
                    ));
                }
                if let (IntegratorKind::Rk4, step) = (sm.integrator, sm.step.unwrap_or(1e-4)) {
                    if sm.t_end / step > 1e10 {
                        return Err(FieldError::new(
                            "simulation.step",
                            step,
                            "t_end / step must be <= 1e10",
                        ));
                    }
                }
                if c.phi_d == PhiDSource::Table {
                    return Err(FieldError::new(
                        "controller.phi_d",
                        "\"table\"",
                        "a phi_d table is indexed by sample: only allowed in sampled mode",
                    ));
                }
                for (name, v) in [
                    ("noise_std", &self.sensor.noise_std),
                    ("quantum", &self.sensor.quantum),
                ] {
                    if let Some(v) = v.as_ref().filter(|v| v.iter().any(|&x| x != 0.0)) {
                        return Err(FieldError::new(
                            format!("sensor.{name}"),
                            format!("{v:?}"),
                            "sensor models act at samples: only allowed in sampled mode",
                        ));
                    }
                }
                let dp = DpOptions {
                    rtol: sm.rtol.unwrap_or(1e-8),
                    atol: sm.atol.unwrap_or(1e-10),
                    ..DpOptions::default()
                };
                dp.validate("simulation")?;
            }
        }
        if let Some(v) = &self.sensor.noise_std {
            len("sensor.noise_std", v, n, "one per state")?;
            each("sensor.noise_std", v, non_negative)?;
        }
        if let Some(v) = &self.sensor.quantum {
            len("sensor.quantum", v, n, "one per state")?;
            each("sensor.quantum", v, non_negative)?;
        }
        Ok(())
    }

    /// The rules of the backstepping law (§5) and of `[plant.input]`.
    fn validate_backstepping(&self) -> Result<(), FieldError> {
        use rules::*;
        let c = &self.controller;
        let pl = &self.plant;
        let n = pl.order;
        let p = pl.regressor.len();
        let bs = c.law == LawKind::DcarcBackstepping;
        if !bs {
            if pl.input.is_some() {
                return Err(FieldError::new(
                    "plant.input",
                    "(given)",
                    "input dynamics (42)-(43) are only simulated with law = \"dcarc_backstepping\"",
                ));
            }
            for (f, given) in [
                ("epsilon_u", c.epsilon_u.is_some()),
                ("k_su", c.k_su.is_some()),
                ("d_1", c.d_1.is_some()),
                ("d_2", c.d_2.is_some()),
                ("d_3", c.d_3.is_some()),
                ("robust_u", c.robust_u.is_some()),
                ("h_u_bound", c.h_u_bound.is_some()),
                ("h_u_given", c.h_u_given.is_some()),
                ("delta_phi_u3", c.delta_phi_u3.is_some()),
                ("delta_phi_u4", c.delta_phi_u4.is_some()),
                ("alpha_s_xi_bound", c.alpha_s_xi_bound.is_some()),
                ("partials", c.partials.is_some()),
            ] {
                if given {
                    return Err(FieldError::new(
                        format!("controller.{f}"),
                        "(given)",
                        "only used by law = \"dcarc_backstepping\": remove it",
                    ));
                }
            }
            return Ok(());
        }
        let Some(inp) = &pl.input else {
            return Err(FieldError::new(
                "plant.input",
                "(missing)",
                "law = \"dcarc_backstepping\" needs the input dynamics (43): a [plant.input] table",
            ));
        };
        if inp.regressor.len() != p {
            return Err(FieldError::new(
                "plant.input.regressor",
                format!("{} terms", inp.regressor.len()),
                format!(
                    "must have p = {p} terms, one per parameter in the order of plant.regressor \
                     (the same theta in both layers; use {{ kind = \"zero\" }} where theta_i does not enter)"
                ),
            ));
        }
        for (i, t) in inp.regressor.iter().enumerate() {
            t.validate_input_layer(&format!("plant.input.regressor[{i}]"), n)?;
        }
        inp.disturbance.validate("plant.input.disturbance")?;
        if let Some(d) = inp.delta_u {
            non_negative("plant.input.delta_u", d)?;
        }
        if let Some(u0) = inp.u0 {
            finite("plant.input.u0", u0)?;
        }
        let eps_u = c.epsilon_u.ok_or_else(|| {
            FieldError::new(
                "controller.epsilon_u",
                "(missing)",
                "required for law = \"dcarc_backstepping\" (epsilon_u > 0 of (51))",
            )
        })?;
        positive("controller.epsilon_u", eps_u)?;
        for (f, v) in [
            ("k_su", c.k_su),
            ("d_1", c.d_1),
            ("d_2", c.d_2),
            ("d_3", c.d_3),
        ] {
            if let Some(v) = v {
                positive(&format!("controller.{f}"), v)?;
            }
        }
        match (c.h_u_bound.unwrap_or_default(), c.h_u_given) {
            (HBoundSpec::Given, None) => {
                return Err(FieldError::new(
                    "controller.h_u_given",
                    "(missing)",
                    "required when h_u_bound = \"given\"",
                ))
            }
            (HBoundSpec::Given, Some(h)) => non_negative("controller.h_u_given", h)?,
            (_, Some(h)) => {
                return Err(FieldError::new(
                    "controller.h_u_given",
                    h,
                    "only allowed with h_u_bound = \"given\"",
                ))
            }
            _ => {}
        }
        let varying = inp.regressor.iter().any(|t| t.is_varying());
        for (f, v) in [
            ("delta_phi_u3", c.delta_phi_u3),
            ("delta_phi_u4", c.delta_phi_u4),
        ] {
            match v {
                Some(v) => non_negative(&format!("controller.{f}"), v)?,
                None if varying => {
                    return Err(FieldError::new(
                        format!("controller.{f}"),
                        "(missing)",
                        "required when an input-layer term depends on x or u: \
                         |phi_u~ theta| <= delta_phi_u3 ||x_e|| + delta_phi_u4 |z_u| (44)-(45)",
                    ))
                }
                None => {}
            }
        }
        if let Some(b) = c.alpha_s_xi_bound {
            non_negative("controller.alpha_s_xi_bound", b)?;
        }
        let h_given = c.h_bound == HBoundSpec::Given;
        match c.partials_method() {
            PartialsSpec::ClosedForm if !h_given => {
                return Err(FieldError::new(
                    "controller.partials",
                    "\"closed_form\"",
                    "closed-form partials of alpha_s need constant gains: h_bound = \"given\" \
                     (or use partials = \"autodiff\")",
                ))
            }
            _ => {}
        }
        if !h_given && c.alpha_s_xi_bound.is_none() {
            return Err(FieldError::new(
                "controller.alpha_s_xi_bound",
                "(missing)",
                "required when h_bound is not \"given\": (55) needs a bound on |d alpha_s / d xi| \
                 over the operating region",
            ));
        }
        if c.delta_phi == DeltaPhiSpec::Computed {
            return Err(FieldError::new(
                "controller.delta_phi",
                "\"computed\"",
                "law = \"dcarc_backstepping\" uses the normal-form alpha layer (33): \
                 use \"catalogue\" or \"constant\"",
            ));
        }
        if c.u_limits.is_some() {
            return Err(FieldError::new(
                "controller.u_limits",
                "(given)",
                "not supported with law = \"dcarc_backstepping\" (u is a plant state; v is not limited)",
            ));
        }
        if c.phi_d == PhiDSource::Table {
            return Err(FieldError::new(
                "controller.phi_d",
                "\"table\"",
                "not supported with law = \"dcarc_backstepping\" (phi_d and its rate are evaluated on-line)",
            ));
        }
        Ok(())
    }

    /// The bound δ_u the controller is told (0 without `[plant.input]`).
    pub fn delta_u(&self) -> f64 {
        self.plant
            .input
            .as_ref()
            .map_or(0.0, |i| i.delta_u.unwrap_or_else(|| i.disturbance.bound()))
    }

    /// The bound δ the controller is told.
    pub fn delta(&self) -> f64 {
        self.plant
            .delta
            .unwrap_or_else(|| self.plant.disturbance.bound())
    }
}
