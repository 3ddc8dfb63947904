//! Scenario files, whatever the plant kind: reading a document, finding its
//! kind (`[plant] kind`), strict parsing with key paths and snippets, the
//! errors that name the key, the value and the rule, and the tables every
//! kind shares (`[simulation]`, [`SimulationSpec`]; the robust term's form).
//!
//! A plant kind's file format and its resolution live with the kind
//! (`crate::siso` for the single-input normal form, `crate::arm` for
//! manipulators); [`crate::Plan::from_file`] reads the kind once and hands
//! the document to it.

use crate::error::FieldError;
pub use crate::plan::{Mode, PhiDSource};
pub use crate::rules;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use std::fmt;

/// `u_s2` form.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema, Default)]
#[serde(rename_all = "snake_case")]
pub enum RobustFormSpec {
    /// Eq. (15).
    #[default]
    Tanh,
    /// Eq. (16).
    Quadratic,
}

/// Continuous-mode integrator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema, Default)]
#[serde(rename_all = "snake_case")]
pub enum IntegratorKind {
    /// Fixed-step RK4 with step `step`.
    Rk4,
    /// Adaptive Dormand–Prince 5(4) with `rtol`, `atol`.
    #[default]
    Dopri5,
}

/// How to simulate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SimulationSpec {
    /// `"continuous"` (the theorems' setting) or `"sampled"` (required).
    pub mode: Mode,
    /// Final time > 0, s.
    pub t_end: f64,
    /// Continuous mode: integrator (default `"dopri5"`).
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
    /// Continuous Dormand–Prince: the step-size floor, s (default
    /// `1e-12 · t_end`, `plan::defaults::H_MIN_PER_T_END`). When the error
    /// control rejects a step at this size the run stops with
    /// `SimError::StepCollapsed`, naming the fastest term of the scenario
    /// (docs/theory.md §6, "Bounded work"). `0 < h_min < t_end`.
    #[serde(default)]
    pub h_min: Option<f64>,
    /// The step budget of the WHOLE run, ≥ 1 (default 2e7,
    /// `plan::defaults::MAX_STEPS`): sampled mode, `⌈t_end/sample_period⌉ ·
    /// substeps` RK4 steps; continuous RK4, its fixed steps — both refused
    /// up front beyond the budget; continuous Dormand–Prince, the attempted
    /// steps (accepted and rejected) summed over all logging intervals,
    /// stopping the run with `SimError::Budget` when used up. A step costs 4
    /// (RK4) or 6 (Dormand–Prince) right-hand-side evaluations; with
    /// Dormand–Prince add one per logging interval and one per projection of
    /// θ̂. Continuous Dormand–Prince also refuses a disturbance, reference or
    /// regressor frequency that needs more than the budget at 20 steps per
    /// period (docs/theory.md §6, "Bounded work").
    #[serde(default)]
    pub max_steps: Option<u64>,
    /// Sampled mode: sample period T_s, s (required in sampled mode).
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

/// Why a scenario was refused.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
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
    /// The file is of the other kind: a study file where a scenario is
    /// expected, or a scenario file where a study is expected.
    WrongKind {
        /// What the file is.
        found: FileKind,
    },
    /// The scenario describes another plant kind than the one asked for
    /// (a manipulator scenario given to the single-input loader).
    WrongPlant {
        /// The kind the document's `[plant] kind` names.
        found: PlantKind,
        /// The kind the caller reads.
        expected: PlantKind,
    },
}

/// The two kinds of TOML file the tools read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum FileKind {
    /// A scenario (of any plant kind, [`PlantKind`]): `[plant]`, `[reference]`,
    /// `[controller]`, `[simulation]`.
    Scenario,
    /// A study (`crate::study::StudySpec`): `base`, `[[controllers]]`, ….
    Study,
}

/// The top-level keys only a scenario has, and those only a study has.
const SCENARIO_KEYS: &[&str] = &["plant", "reference", "controller", "simulation", "sensor"];
const STUDY_KEYS: &[&str] = &[
    "base",
    "controllers",
    "conditions",
    "seeds",
    "sweep",
    "claim",
    "set",
];

/// What kind of file a TOML document is, by its top-level keys: a study has
/// `base`, `[[controllers]]`, `[[conditions]]`, `seeds`, `set`, `[sweep]` or
/// `[claim]` and none of a scenario's tables (`[plant]`, `[reference]`,
/// `[controller]`, `[simulation]`, `[sensor]`), a scenario the reverse;
/// `None` for a document that is not TOML, has both or has neither.
pub fn file_kind(text: &str) -> Option<FileKind> {
    let doc = text.parse::<toml::Table>().ok()?;
    let has = |keys: &[&str]| keys.iter().any(|k| doc.contains_key(*k));
    match (has(SCENARIO_KEYS), has(STUDY_KEYS)) {
        (true, false) => Some(FileKind::Scenario),
        (false, true) => Some(FileKind::Study),
        _ => None,
    }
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
            ScenarioError::Field(e) => {
                write!(f, "invalid scenario: {e}")?;
                match &e.snippet {
                    Some(s) => write!(f, "\nat {}", s.trim_end()),
                    None => Ok(()),
                }
            }
            ScenarioError::Io(e) => write!(f, "cannot read scenario: {e}"),
            ScenarioError::WrongKind {
                found: FileKind::Study,
            } => f.write_str(
                "this is a study file, not a scenario (its top level has study keys such as \
                 `base` or `[[controllers]]` and no `[plant]`): use `dcarc compare` (or `dcarc sweep`)",
            ),
            ScenarioError::WrongPlant { found, expected } => write!(
                f,
                "this is {} ([plant] kind = \"{}\"), not {}: `dcarc run` and `dcarc design` \
                 read every kind; in code, dcarc_sim::Plan::from_file or dcarc_sim::Setup::from_file",
                found.describe(),
                found.tag(),
                expected.describe()
            ),
            ScenarioError::WrongKind {
                found: FileKind::Scenario,
            } => f.write_str(
                "this is a scenario file, not a study (its top level has scenario tables such as \
                 `[plant]` and no `base`): use `dcarc run` (or `dcarc design`)",
            ),
        }
    }
}

impl std::error::Error for ScenarioError {}

impl From<FieldError> for ScenarioError {
    fn from(e: FieldError) -> Self {
        ScenarioError::Field(e)
    }
}

impl ScenarioError {
    /// The error checked against the document's `text`: a field error gets
    /// the snippet of its field ([`FieldError::snippet`]).
    pub fn located(self, text: &str) -> Self {
        match self {
            ScenarioError::Field(mut e) if e.snippet.is_none() => {
                e.snippet = source::snippet_at(text, &e.path, false);
                ScenarioError::Field(e)
            }
            other => other,
        }
    }
}

/// Strict TOML parsing that reports the key path of a schema error, with
/// the source line of the offending key or value (a caret under it) and,
/// for an unknown key close to a known one, the known one.
pub fn parse_toml<T: serde::de::DeserializeOwned>(text: &str) -> Result<T, ScenarioError> {
    let de = toml::Deserializer::parse(text).map_err(|e| ScenarioError::Parse {
        path: String::new(),
        message: e.to_string().trim().to_string(),
    })?;
    serde_path_to_error::deserialize(de).map_err(|e| {
        let raw = e.inner().message().trim().to_string();
        let path = refine_path(text, &e.path().to_string(), &raw);
        let unknown = raw.starts_with("unknown field `");
        let message = source::explain_unknown_field(&raw, &path);
        let exact =
            source::find(text, &path).is_some_and(|f| f.depth == source::steps(&path).len());
        let span = match (exact, e.inner().span()) {
            (true, _) | (false, None) => source::span_of(text, &path, unknown),
            (false, Some(s)) => Some(s),
        };
        let message = match span {
            Some(s) => format!("TOML parse error at {}{message}", source::snippet(text, s)),
            None => message,
        };
        ScenarioError::Parse { path, message }
    })
}

/// Inside an internally tagged item (a regressor term, a reference, a
/// disturbance) serde reports the path of the item, not of the field: find
/// the one key of that item whose value is the one the message quotes, or,
/// for an unknown key, the one key below the item with that name.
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
    // An unknown key: the one key below the item with that name.
    if let Some(name) = message
        .strip_prefix("unknown field `")
        .and_then(|r| r.split_once('`'))
        .map(|(n, _)| n)
    {
        fn keys(v: &toml::Value, at: String, name: &str, out: &mut Vec<String>) {
            match v {
                toml::Value::Table(t) => {
                    for (k, x) in t {
                        if k == name {
                            out.push(format!("{at}.{k}"));
                        }
                        keys(x, format!("{at}.{k}"), name, out);
                    }
                }
                toml::Value::Array(a) => {
                    for (i, x) in a.iter().enumerate() {
                        keys(x, format!("{at}[{i}]"), name, out);
                    }
                }
                _ => {}
            }
        }
        if path.rsplit('.').next() == Some(name) {
            return path.to_string();
        }
        let mut found = Vec::new();
        keys(&v, String::new(), name, &mut found);
        return match found.as_slice() {
            [k] if path == "." || path.is_empty() => k.trim_start_matches('.').to_string(),
            [k] => format!("{path}{k}"),
            _ => path.to_string(),
        };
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

mod document;
pub(crate) mod simulation;
pub(crate) mod source;

pub use document::{Document, PlantKind};

/// The scenario key of each design parameter the core can refuse, for every
/// plant kind: the one table that maps a core [`dcarc::Param`] back to the
/// file (`None`: the parameter has no key of its own; the caller names the
/// table the design read).
pub fn param_key(param: dcarc::Param) -> Option<&'static str> {
    use dcarc::Param as P;
    Some(match param {
        P::K => "controller.k",
        P::Epsilon => "controller.epsilon",
        P::KS1 => "controller.k_s1",
        P::HGiven => "controller.h_given",
        P::HBound => "controller.h_bound",
        P::ThetaMin => "plant.theta_min",
        P::ThetaMax => "plant.theta_max",
        P::Gamma => "controller.gamma",
        P::ThetaHat0 => "controller.theta_hat0",
        P::Source => "controller.law",
        P::DeltaPhi => "controller.delta_phi",
        P::LBar => "controller.l_bar",
        P::Compensator => "controller.compensator",
        P::QXi => "controller.q_xi",
        P::KQ => "controller.k_q",
        P::ULimits => "controller.u_limits",
        P::EpsilonU => "controller.epsilon_u",
        P::KSu => "controller.k_su",
        P::HUGiven => "controller.h_u_given",
        P::DeltaPhiU3 => "controller.delta_phi_u3",
        P::DeltaPhiU4 => "controller.delta_phi_u4",
        P::D1 => "controller.d_1",
        P::D2 => "controller.d_2",
        P::D3 => "controller.d_3",
        P::AlphaSXiBound => "controller.alpha_s_xi_bound",
        P::PidOmega => "controller.pid.omega",
        P::PidKp => "controller.pid.kp",
        P::PidKi => "controller.pid.ki",
        P::PidKd => "controller.pid.kd",
        P::PidTF => "controller.pid.t_f",
        P::PidTT => "controller.pid.t_t",
        P::ArmLambda => "controller.lambda",
        P::ArmKs => "controller.k_s",
        P::ArmKp => "controller.k_p",
        P::ArmKd => "controller.k_d",
        P::ArmKa => "controller.k_a",
        P::ArmEpsilon => "controller.epsilon",
        P::ArmDelta => "plant.delta",
        P::ArmB => "controller.bounded",
        P::ArmZeta => "controller.zeta",
        P::ArmMu => "controller.mu",
        P::ArmTheta0 => "plant.nominal",
        P::ArmTauLimits => "controller.tau_max",
        P::ArmInertiaBounds => "plant",
        P::ArmRegion => "controller.e_max",
        _ => return None,
    })
}

/// Names the scenario key a refused core design is about, by the error's
/// [`dcarc::Param`] and [`param_key`]; `table` (the table the design read,
/// e.g. `controller`) when the error names no parameter.
pub(crate) fn design_field_error(table: &str, e: dcarc::DesignError) -> FieldError {
    use dcarc::DesignError as D;
    let key = |i: Option<usize>| {
        let base = e.param().and_then(param_key).unwrap_or(table);
        match i {
            Some(i) => format!("{base}[{i}]"),
            None => base.to_string(),
        }
    };
    let (field, value) = match &e {
        D::Condition { lhs, .. } => (key(None), lhs.to_string()),
        D::InvalidValue { index, value, .. } => (key(*index), value.to_string()),
        D::NotHurwitz { .. } => (
            "controller.l_bar".to_string(),
            "(with the compensator)".to_string(),
        ),
        _ => (table.to_string(), "(design)".to_string()),
    };
    FieldError::new(field, value, e.to_string())
}
