//! The file format of a study (`dcarc compare`, `dcarc sweep`): a base
//! scenario, controllers × conditions × seeds, an optional sweep grid and the
//! claim it evaluates (every key: docs/scenarios.md).

use super::result::Metric;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

fn one() -> u32 {
    1
}

/// A named set of overrides.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Variant {
    /// Name in tables and plots.
    pub name: String,
    /// Overrides: dotted scenario paths (`"simulation.t_end"`) or study
    /// parameters (`gamma_scale`, `noise_scale`, `quantum_scale`,
    /// `disturbance_off`) with their values; in `[[controllers]]`, keys of
    /// `[controller]` (default: none).
    #[serde(default)]
    #[schemars(with = "serde_json::Map<String, serde_json::Value>")]
    pub set: toml::Table,
}

/// A sweep axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Axis {
    /// A study parameter or dotted scenario path.
    pub name: String,
    /// Grid values.
    pub values: Vec<f64>,
}

/// The grid of `dcarc sweep`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    /// The metric the heat maps show (a column of results.csv; default `rms_e_final`).
    #[serde(default = "default_metric")]
    pub metric: Metric,
    /// One or two axes (two give heat maps).
    pub axes: Vec<Axis>,
}

fn default_metric() -> Metric {
    Metric::RmsEFinal
}

/// Which of the paper's claims a study tests (docs/theory.md §7).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum ClaimKind {
    /// (1) on-line computation per step: DCARC with tabulated φ_d vs ARC.
    Computation,
    /// (2) separation: final accuracy follows the predicted bound across Γ.
    Separation,
    /// (3) noise: steady-state error of DCARC vs ARC as noise grows.
    Noise,
    /// (4) fast adaptation: range of Γ multipliers tolerated, transient speed.
    FastAdaptation,
}

/// The claim a study evaluates.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ClaimSpec {
    /// Which claim.
    pub kind: ClaimKind,
    /// Name of the DCARC controller in `[[controllers]]` (default "DCARC").
    #[serde(default)]
    pub dcarc: Option<String>,
    /// Name of the ARC controller (default "ARC").
    #[serde(default)]
    pub arc: Option<String>,
    /// Fast adaptation: a run is tolerated when its final-window max |e|
    /// is at most this (required for `fast_adaptation`).
    #[serde(default)]
    pub tolerance: Option<f64>,
    /// Noise: the metrics compared at every condition; the condition counts for
    /// the claim when DCARC's mean is below ARC's in every one of them (default
    /// `["rms_e_final"]`; an arm study adds `"torque_noise_final"`).
    #[serde(default)]
    pub metrics: Option<Vec<Metric>>,
    /// Fast adaptation: a run is also tolerated only if at most this fraction of
    /// its evaluation points saturated the torque (`saturated_fraction`; default:
    /// not checked).
    #[serde(default)]
    pub saturation_max: Option<f64>,
    /// Fast adaptation: a run is also tolerated only if its estimates do not
    /// chatter at the box edges: `edge_rate_final` at most this many arrivals per
    /// parameter per second (a law without projection passes; default: not checked).
    #[serde(default)]
    pub edge_rate_max: Option<f64>,
    /// Fast adaptation: the settling metric compared (default `settling_time`; an
    /// arm study with a payload pick-up uses `settling_after_change`).
    #[serde(default)]
    pub settling: Option<Metric>,
    /// Fast adaptation: where the settling is compared — `"fastest"` over the
    /// tolerated conditions (default), or `"largest"`: at each law's largest
    /// tolerated condition in file order (list the Γ multipliers ascending).
    #[serde(default)]
    pub settle_at: SettleAt,
}

/// Where a fast-adaptation claim compares the settling time.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum SettleAt {
    /// The fastest settling over the tolerated conditions.
    #[default]
    Fastest,
    /// The settling at the largest tolerated condition (the last in file order).
    Largest,
}

/// A dcarc study file: a base scenario, controllers × conditions × seeds,
/// an optional sweep grid and claim (every key: docs/scenarios.md).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct StudySpec {
    /// Name.
    pub name: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// Base scenario, relative to the study file.
    pub base: String,
    /// Monte Carlo repetitions, 1 ≤ seeds ≤ 10000 (default 1).
    #[serde(default = "one")]
    pub seeds: u32,
    /// Overrides applied to every run, before those of the condition
    /// (same keys as a condition's `set`; default: none).
    #[serde(default)]
    #[schemars(with = "serde_json::Map<String, serde_json::Value>")]
    pub set: toml::Table,
    /// Controllers.
    pub controllers: Vec<Variant>,
    /// Conditions (default: one, "nominal", with no override).
    #[serde(default)]
    pub conditions: Vec<Variant>,
    /// Grid for `dcarc sweep`.
    #[serde(default)]
    pub sweep: Option<SweepSpec>,
    /// The claim evaluated.
    #[serde(default)]
    pub claim: Option<ClaimSpec>,
    /// Changes made to the study after its first run, each in words with the date, what
    /// changed and the verdict before it (criteria are fixed before the numbers are seen;
    /// a change is recorded here and printed in the report; default: none).
    #[serde(default)]
    pub changes: Vec<String>,
}
