//! Comparative studies and parameter sweeps (docs/theory.md §7): one base scenario, a
//! list of controllers, a list of conditions, seeded Monte Carlo
//! repetitions, and verdicts on the paper's claims computed from the numbers.
//!
//! A study file is TOML:
//!
//! ```toml
//! name = "claim3_noise"
//! base = "../first_order_dcarc_sampled.toml"   # relative to the study file
//! seeds = 4                                    # Monte Carlo repetitions
//!
//! [[controllers]]
//! name = "DCARC"
//! set = { law = "dcarc" }                      # overrides of [controller] keys
//!
//! [[conditions]]
//! name = "noise x10"
//! set = { noise_scale = 10.0, "simulation.t_end" = 5.0 }
//! ```
//!
//! A top-level `set` applies to every run. Condition keys are dotted paths into the scenario (`"sensor.quantum"`,
//! `"plant.disturbance"`, …) or one of the study parameters:
//! `gamma_scale` (multiplies every Γ_i), `noise_scale` (multiplies every
//! sensor noise σ_i), `quantum_scale`, and `disturbance_off = true` (the
//! plant's Δ is set to zero while the controller keeps the designed bound δ).
//! Repetition `s` adds `s` to the sensor seed and to the seed of a
//! `random_smooth` Δ.
//!
//! Results are deterministic: every job is a pure function of the study and
//! its index, and jobs are collected in index order whatever the number of
//! worker threads. The only non-deterministic figure, the on-line time per
//! controller step, is kept out of the results and measured separately.

use crate::arm::observe::{ArmDecimated, NullArmObserver};
use crate::arm::plan::ArmPlan;
use crate::arm::resolve::law_reads;
use crate::arm::scenario::ArmLawKind;
use crate::arm::{simulate_arm, ArmRecording, ArmRunSummary, ArmScenario, ArmSetup};
use crate::error::FieldError;
use crate::plan::Plan;
use crate::scenario::{parse_toml, FileKind, ScenarioError};
use crate::sim::{simulate, Decimated, NullObserver, Recording, RunStatus, RunSummary, Setup};
use rayon::prelude::*;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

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

/// A loaded study: the spec and its base scenario document.
#[derive(Debug, Clone)]
pub struct Study {
    /// The spec.
    pub spec: StudySpec,
    /// The base scenario as a TOML table.
    pub base: toml::Table,
    /// Where the study file lives.
    pub path: PathBuf,
    /// The base is a manipulator scenario (`[plant] kind = "manipulator"`).
    pub manipulator: bool,
}

/// The resolved scenario of one run of a study: single-input or manipulator.
#[derive(Debug, Clone)]
pub enum StudyPlan {
    /// A single-input scenario.
    Siso(Box<Plan>),
    /// A manipulator scenario.
    Arm(Box<ArmPlan>),
}

impl StudyPlan {
    /// The single-input plan (`None` for a manipulator).
    pub fn siso(&self) -> Option<&Plan> {
        match self {
            StudyPlan::Siso(p) => Some(p),
            StudyPlan::Arm(_) => None,
        }
    }

    /// The manipulator plan (`None` for a single-input scenario).
    pub fn arm(&self) -> Option<&ArmPlan> {
        match self {
            StudyPlan::Arm(p) => Some(p),
            StudyPlan::Siso(_) => None,
        }
    }
}

/// A designed run of a study, ready to simulate.
#[derive(Debug)]
pub enum StudySetup {
    /// A single-input scenario.
    Siso(Box<Setup>),
    /// A manipulator scenario.
    Arm(Box<ArmSetup>),
}

impl StudySetup {
    /// Designs the controller of a resolved run.
    pub fn from_plan(plan: StudyPlan) -> Result<Self, ScenarioError> {
        Ok(match plan {
            StudyPlan::Siso(p) => StudySetup::Siso(Box::new(Setup::from_plan(*p)?)),
            StudyPlan::Arm(p) => StudySetup::Arm(Box::new(ArmSetup::from_plan(*p)?)),
        })
    }
}

/// The thinned recording of one run (for the overlay plots).
#[derive(Debug, Clone)]
pub enum StudyRecording {
    /// A single-input run.
    Siso(Recording),
    /// A manipulator run: every logged row of the steady-state zoom window
    /// ([`zoom_window`]), about 4000 rows elsewhere.
    Arm(ArmRecording),
}

/// The steady-state window the arm overlay plots zoom into: the last 0.1 s of the
/// run (at most the final window), where every logged row is kept so that the
/// torque noise is visible sample by sample.
pub fn zoom_window(h: &crate::plan::Horizon) -> (f64, f64) {
    let len = h.final_window.min(0.1);
    (h.t_end - len, h.t_end)
}

/// One simulation of a study.
#[derive(Debug, Clone, PartialEq)]
pub struct Job {
    /// Index (the order of results).
    pub index: usize,
    /// Controller index.
    pub controller: usize,
    /// Condition index (or grid point for a sweep).
    pub condition: usize,
    /// Repetition.
    pub seed: u32,
}

/// Defines the metric columns of results.csv once: the fields of
/// [`JobResult`], the [`Metric`] names and the accessor come from one list.
macro_rules! job_result {
    (($run:ident, $setup:ident | $arun:ident, $asetup:ident) => $($(#[doc = $doc:literal])* $field:ident: $ty:ty => $variant:ident = $from:expr; $afrom:expr,)*) => {
        /// The result of one job, as a row of results.csv.
        #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
        pub struct JobResult {
            /// Job index.
            pub index: usize,
            /// Controller name.
            pub controller: String,
            /// Condition name.
            pub condition: String,
            /// Repetition.
            pub seed: u32,
            /// Sweep parameter values (`name=value;…`), empty for compare.
            pub params: String,
            /// How the run ended.
            pub status: RunStatus,
            $($(#[doc = $doc])* pub $field: $ty,)*
        }

        /// A numeric metric column of results.csv (and of summary.csv's
        /// `metric` column, and of a sweep's heat maps).
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
        #[serde(rename_all = "snake_case")]
        #[non_exhaustive]
        pub enum Metric {
            $($(#[doc = $doc])* $variant,)*
        }

        impl JobResult {
            /// A row without results: every metric NaN (counts 0).
            fn missing(
                index: usize,
                controller: String,
                condition: String,
                seed: u32,
                params: String,
                status: RunStatus,
            ) -> Self {
                JobResult {
                    index,
                    controller,
                    condition,
                    seed,
                    params,
                    status,
                    $($field: Missing::missing(),)*
                }
            }

            /// The metrics of a completed run, into a row that has the job's names.
            fn complete(mut self, $run: &RunSummary, $setup: &Setup) -> Self {
                self.status = RunStatus::Completed;
                $(self.$field = $from;)*
                self
            }

            /// The metrics of a completed manipulator run (`e` is `‖e‖`, `u` is `‖τ‖`).
            fn complete_arm(mut self, $arun: &ArmRunSummary, $asetup: &ArmSetup) -> Self {
                self.status = RunStatus::Completed;
                $(self.$field = $afrom;)*
                self
            }
        }

        impl Metric {
            /// Every metric, in the column order of results.csv.
            pub const ALL: &'static [Metric] = &[$(Metric::$variant,)*];

            /// The column name.
            pub fn name(self) -> &'static str {
                match self {
                    $(Metric::$variant => stringify!($field),)*
                }
            }

            /// What the column measures, in words (its documentation above; for the
            /// glossaries of the reports).
            pub fn description(self) -> &'static str {
                match self {
                    $(Metric::$variant => concat!($($doc),*).trim(),)*
                }
            }

            /// The value in a result row.
            pub fn of(self, r: &JobResult) -> f64 {
                match self {
                    $(Metric::$variant => r.$field as f64,)*
                }
            }
        }
    };
}

/// The value of a metric that was not measured.
trait Missing {
    fn missing() -> Self;
}

impl Missing for f64 {
    fn missing() -> Self {
        f64::NAN
    }
}

impl Missing for u64 {
    fn missing() -> Self {
        0
    }
}

job_result! {
    (run, setup | arm, arm_setup) =>
    /// RMS |e_1| over the run (manipulators: RMS ‖e‖).
    rms_e: f64 => RmsE = run.metrics.rms_e; arm.overall.rms_e,
    /// Max |e_1| over the run (manipulators: max ‖e‖).
    max_e: f64 => MaxE = run.metrics.max_e; arm.overall.max_e,
    /// RMS |e_1| over the final window (manipulators: ‖e‖).
    rms_e_final: f64 => RmsEFinal = run.metrics.rms_e_final; arm.overall.rms_e_final,
    /// Max |e_1| over the final window (manipulators: ‖e‖).
    max_e_final: f64 => MaxEFinal = run.metrics.max_e_final; arm.overall.max_e_final,
    /// Max |u| (manipulators: max ‖τ‖).
    max_u: f64 => MaxU = run.metrics.max_u; arm.overall.max_u,
    /// RMS u (manipulators: RMS ‖τ‖).
    rms_u: f64 => RmsU = run.metrics.rms_u; arm.overall.rms_u,
    /// Chattering: the total variation of u (manipulators: of ‖τ‖) per second.
    chattering: f64 => Chattering = run.metrics.chattering; arm.overall.chattering,
    /// Steady-state torque noise: of a manipulator's applied τ, `√Σ_i σ_i²` over the final
    /// window, with σ_i = `√(mean (Δ²τ_i)²/6)` the white part of τ_i (NaN for single-input runs).
    torque_noise_final: f64 => TorqueNoiseFinal = f64::NAN; arm.torque_noise_final,
    /// Steady-state torque noise of the model term (`Yθ̂`, `Y_dθ̂`) alone (manipulators; NaN
    /// otherwise): what the regressor carries of the measurement noise.
    noise_model_final: f64 => NoiseModelFinal = f64::NAN; arm.term_noise_final.model,
    /// Steady-state torque noise of `−K_s s` alone (manipulators).
    noise_ks_final: f64 => NoiseKsFinal = f64::NAN; arm.term_noise_final.k_s,
    /// Steady-state torque noise of the nonlinear-gain term `−k_n(e) s` (R9) alone (manipulators).
    noise_kn_final: f64 => NoiseKnFinal = f64::NAN; arm.term_noise_final.k_n,
    /// Steady-state torque noise of the robust term τ_s2 (R6) alone (manipulators).
    noise_robust_final: f64 => NoiseRobustFinal = f64::NAN; arm.term_noise_final.robust,
    /// Steady-state torque noise of PD's (and DCAL's) `K_p e`, `K_d ė` terms alone (manipulators).
    noise_pd_final: f64 => NoisePdFinal = f64::NAN; arm.term_noise_final.pd,
    /// The mean nonlinear gain k_n(e) of (R9) over the final window (manipulators; 0 for a law
    /// without it).
    k_n_final: f64 => KNFinal = f64::NAN; arm.k_n_final,
    /// Settling time, s (manipulators: of ‖e‖ against the norm of the joints' bands).
    settling_time: f64 => SettlingTime = run.metrics.settling_time; arm.overall.settling_time,
    /// Settling after the payload change, s: the last time after it that some |e_i| was outside
    /// its band, minus the change time (NaN without a change; manipulators only).
    settling_after_change: f64 => SettlingAfterChange = f64::NAN; arm.settling_after_change,
    /// Box-edge chattering of the estimates: arrivals of a free θ̂_j on an edge of its box over
    /// the final window, per free parameter per second (NaN without projection or for
    /// single-input runs).
    edge_rate_final: f64 => EdgeRateFinal = f64::NAN; arm.edge_rate_final,
    /// Largest V − envelope (NaN without a guarantee).
    envelope_max_excess: f64 => EnvelopeMaxExcess = run.metrics.envelope_max_excess; arm.overall.envelope_max_excess,
    /// `‖(θ̂_final − θ)/θ_M‖_∞` (NaN for PID and laws without adaptation).
    theta_error_final: f64 => ThetaErrorFinal = run.theta_error_final; arm.theta_error_final,
    /// Predicted final |e_1| bound (manipulators: ‖e‖; NaN without a guarantee).
    predicted_final_e1: f64 => PredictedFinalE1 = if setup.has_guarantee() {
        setup.predicted_final_e1()
    } else {
        f64::NAN
    }; if arm_setup.theorem().is_some() {
        arm_setup.predicted_final_e()
    } else {
        f64::NAN
    },
    /// Faulted steps.
    faults: u64 => Faults = run.metrics.faults; arm.overall.faults,
    /// Saturated steps.
    saturated: u64 => Saturated = run.metrics.saturated; arm.overall.saturated,
    /// Saturated steps as a fraction of all evaluation points.
    saturated_fraction: f64 => SaturatedFraction = fraction(run.metrics.saturated, run.metrics.points); fraction(arm.overall.saturated, arm.overall.points),
    /// 1 if the run is covered by its theorem's hypotheses, else 0.
    covered: u64 => Covered = u64::from(run.guarantee.covered); u64::from(arm.guarantee.covered),
    /// 1 if covered and the envelope held, 0 if covered and broken, NaN where not covered.
    guarantee_held: f64 => GuaranteeHeld = held(run.guarantee.held); held(arm.guarantee.held),
    /// Number of vouched constants that did not hold along the run.
    vouched_failed: u64 => VouchedFailed = run.vouched.iter().filter(|c| !c.held).count() as u64; arm.vouched.iter().filter(|c| !c.held).count() as u64,
}

fn fraction(k: u64, n: u64) -> f64 {
    if n == 0 {
        f64::NAN
    } else {
        k as f64 / n as f64
    }
}

fn held(h: Option<bool>) -> f64 {
    match h {
        Some(true) => 1.0,
        Some(false) => 0.0,
        None => f64::NAN,
    }
}

impl std::fmt::Display for Metric {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl JobResult {
    /// `true` if the run completed.
    pub fn completed(&self) -> bool {
        self.status == RunStatus::Completed
    }
}

fn field(path: &str, value: impl std::fmt::Display, rule: impl Into<String>) -> ScenarioError {
    ScenarioError::Field(FieldError::new(path, value, rule))
}

impl Study {
    /// Reads a study file and its base scenario; checks names and sizes.
    pub fn from_file(path: &Path) -> Result<Self, ScenarioError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| ScenarioError::Io(format!("{}: {e}", path.display())))?;
        let spec: StudySpec =
            parse_toml(&text).map_err(|e| match crate::scenario::file_kind(&text) {
                Some(FileKind::Scenario) => ScenarioError::WrongKind {
                    found: FileKind::Scenario,
                },
                _ => e,
            })?;
        let base_path = path.parent().unwrap_or(Path::new(".")).join(&spec.base);
        let base_text = std::fs::read_to_string(&base_path).map_err(|e| {
            ScenarioError::Io(format!(
                "base = {:?}: {}: {e}",
                spec.base,
                base_path.display()
            ))
        })?;
        let base: toml::Table = parse_toml(&base_text)?;
        Self::new(spec, base, path.to_path_buf())
    }

    /// Validates a study against its base scenario (every variant must build).
    pub fn new(
        mut spec: StudySpec,
        base: toml::Table,
        path: PathBuf,
    ) -> Result<Self, ScenarioError> {
        if spec.controllers.is_empty() {
            return Err(field(
                "controllers",
                "[]",
                "a study needs at least one controller",
            ));
        }
        if spec.seeds == 0 || spec.seeds > 10_000 {
            return Err(field("seeds", spec.seeds, "must be in 1..=10000"));
        }
        if spec.conditions.is_empty() {
            spec.conditions.push(Variant {
                name: "nominal".into(),
                set: toml::Table::new(),
            });
        }
        for (what, list) in [
            ("controllers", &spec.controllers),
            ("conditions", &spec.conditions),
        ] {
            for (i, v) in list.iter().enumerate() {
                if list.iter().take(i).any(|w| w.name == v.name) {
                    return Err(field(
                        &format!("{what}[{i}].name"),
                        &v.name,
                        "names must be unique",
                    ));
                }
            }
        }
        if let Some(sw) = &spec.sweep {
            if sw.axes.is_empty() || sw.axes.len() > 2 {
                return Err(field(
                    "sweep.axes",
                    sw.axes.len(),
                    "a sweep has one or two axes",
                ));
            }
            for (i, a) in sw.axes.iter().enumerate() {
                if a.values.is_empty() || a.values.iter().any(|v| !v.is_finite()) {
                    return Err(field(
                        &format!("sweep.axes[{i}].values"),
                        format!("{:?}", a.values),
                        "needs finite values",
                    ));
                }
            }
        }
        if let Some(c) = &spec.claim {
            for (key, v) in [
                ("claim.saturation_max", c.saturation_max),
                ("claim.edge_rate_max", c.edge_rate_max),
            ] {
                if let Some(x) = v {
                    if !(x.is_finite() && x >= 0.0) {
                        return Err(field(key, x, "must be finite and >= 0"));
                    }
                }
            }
            if c.settle_at == SettleAt::Largest {
                // "Largest" is the last in file order: the Γ multipliers must ascend.
                let g: Vec<Option<f64>> = spec
                    .conditions
                    .iter()
                    .map(|k| k.set.get("gamma_scale").and_then(number))
                    .collect();
                let ascending = g.iter().all(Option::is_some) && g.windows(2).all(|w| w[0] < w[1]);
                if !ascending {
                    return Err(field(
                        "claim.settle_at",
                        "\"largest\"",
                        "needs every condition to set gamma_scale, in ascending order",
                    ));
                }
            }
            if c.metrics.as_ref().is_some_and(|m| m.is_empty()) {
                return Err(field("claim.metrics", "[]", "needs at least one metric"));
            }
            if c.kind == ClaimKind::FastAdaptation
                && !c.tolerance.is_some_and(|t| t > 0.0 && t.is_finite())
            {
                return Err(field(
                    "claim.tolerance",
                    format!("{:?}", c.tolerance),
                    "fast_adaptation needs a finite tolerance > 0",
                ));
            }
        }
        let manipulator = base
            .get("plant")
            .and_then(|p| p.get("kind"))
            .and_then(|k| k.as_str())
            == Some("manipulator");
        let study = Self {
            spec,
            base,
            path,
            manipulator,
        };
        // Every controller × condition must give a valid scenario.
        for ci in 0..study.spec.controllers.len() {
            for ki in 0..study.spec.conditions.len() {
                study
                    .plan(ci, &study.spec.conditions[ki].set, 0)
                    .map_err(|e| {
                        let who = format!(
                            "{} / {}",
                            study.spec.controllers[ci].name, study.spec.conditions[ki].name
                        );
                        match e {
                            ScenarioError::Field(f) => {
                                field(&f.path, &f.value, format!("{} (in {who})", f.rule))
                            }
                            other => ScenarioError::Parse {
                                path: who,
                                message: other.to_string(),
                            },
                        }
                    })?;
            }
        }
        Ok(study)
    }

    /// The directory the base scenario's relative paths (a URDF) start from.
    pub fn base_dir(&self) -> PathBuf {
        let file = self
            .path
            .parent()
            .unwrap_or(Path::new("."))
            .join(&self.spec.base);
        file.parent()
            .map_or_else(|| PathBuf::from("."), Path::to_path_buf)
    }

    /// The resolved scenario of controller `ci` under the overrides `cond`
    /// and repetition `seed` (parsed and resolved once, here).
    pub fn plan(
        &self,
        ci: usize,
        cond: &toml::Table,
        seed: u32,
    ) -> Result<StudyPlan, ScenarioError> {
        let mut doc = self.base.clone();
        let ctrl = &self.spec.controllers[ci];
        {
            let c = doc
                .entry("controller")
                .or_insert_with(|| toml::Value::Table(toml::Table::new()));
            let toml::Value::Table(ct) = c else {
                return Err(field("controller", "(not a table)", "must be a table"));
            };
            for (k, v) in &ctrl.set {
                set_path(ct, k, v.clone());
            }
            if self.manipulator {
                // A compared law does not inherit the base's keys it does not read
                // (PD has no Γ, ε or ζ); keys the controller sets itself stay, so
                // that a wrong one is still refused.
                if let Some(law) = ct
                    .get("law")
                    .and_then(|v| v.clone().try_into::<ArmLawKind>().ok())
                {
                    ct.retain(|k, _| ctrl.set.contains_key(k) || law_reads(law, k));
                }
            } else if ct.get("law").and_then(|v| v.as_str()) == Some("pid") {
                // A law without Γ/k/ε (PID) must not inherit them from the base.
                for k in [
                    "k",
                    "epsilon",
                    "gamma",
                    "k_s1",
                    "delta_phi",
                    "delta_phi_value",
                    "phi_d",
                    "theta_hat0",
                ] {
                    if !ctrl.set.contains_key(k) {
                        ct.remove(k);
                    }
                }
            }
        }
        // δ as the base scenario tells it (parsed only: the document is
        // resolved once, below, after the study's parameters are applied).
        let original_delta = if self.manipulator {
            None
        } else {
            parse_toml::<crate::Scenario>(&toml::to_string(&doc).unwrap_or_default())
                .ok()
                .map(|s| s.delta())
        };
        for (k, v) in self.spec.set.iter().chain(cond) {
            apply_parameter(&mut doc, k, v, original_delta, self.manipulator)?;
        }
        if seed > 0 {
            bump_seeds(&mut doc, seed);
        }
        let name = format!("{}/{}", self.spec.name, ctrl.name);
        doc.insert("name".into(), toml::Value::String(name));
        let text =
            toml::to_string(&doc).map_err(|e| field("study", "(document)", e.to_string()))?;
        // Not `Plan::from_toml_str`: a snippet of this generated text would
        // point at no line of the user's files.
        if self.manipulator {
            let s: ArmScenario = parse_toml(&text)?;
            let plan = s.resolve(&self.base_dir(), crate::arm::urdf::load)?;
            Ok(StudyPlan::Arm(Box::new(plan)))
        } else {
            let plan = parse_toml::<crate::Scenario>(&text)?.resolve()?;
            Ok(StudyPlan::Siso(Box::new(plan)))
        }
    }

    /// The jobs of `dcarc compare`: controllers × conditions × seeds.
    pub fn compare_jobs(&self) -> Vec<Job> {
        let mut jobs = Vec::new();
        for controller in 0..self.spec.controllers.len() {
            for condition in 0..self.spec.conditions.len() {
                for seed in 0..self.spec.seeds {
                    jobs.push(Job {
                        index: jobs.len(),
                        controller,
                        condition,
                        seed,
                    });
                }
            }
        }
        jobs
    }

    /// The grid points of the sweep (each a set of overrides with its label),
    /// row-major over the axes; empty without `[sweep]`.
    pub fn grid(&self) -> Vec<(String, toml::Table)> {
        let Some(sw) = &self.spec.sweep else {
            return Vec::new();
        };
        let mut points = vec![(String::new(), toml::Table::new())];
        for a in &sw.axes {
            let mut next = Vec::new();
            for (label, set) in &points {
                for &v in &a.values {
                    let mut s = set.clone();
                    s.insert(a.name.clone(), toml::Value::Float(v));
                    let l = if label.is_empty() {
                        format!("{}={v}", a.name)
                    } else {
                        format!("{label};{}={v}", a.name)
                    };
                    next.push((l, s));
                }
            }
            points = next;
        }
        points
    }

    /// The jobs of `dcarc sweep`: controllers × grid points × seeds; with a
    /// shard `(i, n)` only the jobs whose index is `i` modulo `n`.
    pub fn sweep_jobs(&self, shard: Option<(usize, usize)>) -> Vec<Job> {
        let mut jobs = Vec::new();
        let points = self.grid().len();
        let mut index = 0;
        for controller in 0..self.spec.controllers.len() {
            for condition in 0..points {
                for seed in 0..self.spec.seeds {
                    if shard.is_none_or(|(i, n)| index % n == i) {
                        jobs.push(Job {
                            index,
                            controller,
                            condition,
                            seed,
                        });
                    }
                    index += 1;
                }
            }
        }
        jobs
    }
}

/// Sets `table[a][b]… = value` for the dotted path `key`.
fn set_path(table: &mut toml::Table, key: &str, value: toml::Value) {
    let mut parts = key.split('.').peekable();
    let mut t = table;
    while let Some(p) = parts.next() {
        if parts.peek().is_none() {
            t.insert(p.to_string(), value);
            return;
        }
        let entry = t
            .entry(p.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        if !entry.is_table() {
            *entry = toml::Value::Table(toml::Table::new());
        }
        let toml::Value::Table(inner) = entry else {
            return;
        };
        t = inner;
    }
}

fn get_path<'a>(table: &'a mut toml::Table, key: &str) -> Option<&'a mut toml::Value> {
    let mut parts = key.split('.');
    let first = parts.next()?;
    let mut v = table.get_mut(first)?;
    for p in parts {
        v = v.as_table_mut()?.get_mut(p)?;
    }
    Some(v)
}

fn number(v: &toml::Value) -> Option<f64> {
    v.as_float().or_else(|| v.as_integer().map(|i| i as f64))
}

/// Multiplies the number, or every number of the array, at `path` by `factor`.
fn scale_array(doc: &mut toml::Table, path: &str, factor: f64) {
    match get_path(doc, path) {
        Some(toml::Value::Array(a)) => {
            for x in a.iter_mut() {
                if let Some(f) = number(x) {
                    *x = toml::Value::Float(f * factor);
                }
            }
        }
        Some(x) => {
            if let Some(f) = number(x) {
                *x = toml::Value::Float(f * factor);
            }
        }
        None => {}
    }
}

/// Applies one study parameter or dotted-path override to a scenario document.
fn apply_parameter(
    doc: &mut toml::Table,
    key: &str,
    v: &toml::Value,
    original_delta: Option<f64>,
    manipulator: bool,
) -> Result<(), ScenarioError> {
    let num = || number(v).ok_or_else(|| field(key, v, "must be a number"));
    let only = |arm: bool| -> Result<(), ScenarioError> {
        if arm == manipulator {
            Ok(())
        } else if arm {
            Err(field(
                key,
                v,
                "applies to manipulator scenarios only (single-input: quantum_scale)",
            ))
        } else {
            Err(field(
                key,
                v,
                "applies to single-input scenarios only (manipulators: encoder_bits, or a dotted path such as \"plant.disturbance\")",
            ))
        }
    };
    match key {
        "gamma_scale" => {
            let f = num()?;
            if !(f.is_finite() && f >= 0.0) {
                return Err(field(key, f, "must be finite and >= 0"));
            }
            scale_array(doc, "controller.gamma", f)
        }
        "noise_scale" => {
            let f = num()?;
            if !(f.is_finite() && f >= 0.0) {
                return Err(field(key, f, "must be finite and >= 0"));
            }
            for path in ["sensor.noise_std", "sensor.noise_std_q", "sensor.noise_std_dq"] {
                scale_array(doc, path, f);
            }
        }
        "quantum_scale" => {
            only(false)?;
            scale_array(doc, "sensor.quantum", num()?)
        }
        "encoder_bits" => {
            only(true)?;
            let b = num()?;
            if !(b.fract() == 0.0 && (1.0..=40.0).contains(&b)) {
                return Err(field(key, b, "must be a whole number of bits in 1..=40"));
            }
            let counts = toml::Value::Float(2f64.powi(b as i32));
            match get_path(doc, "sensor.encoder_counts") {
                Some(toml::Value::Array(a)) => a.iter_mut().for_each(|x| *x = counts.clone()),
                _ => set_path(doc, "sensor.encoder_counts", counts),
            }
        }
        "sample_rate_hz" => {
            let f = num()?;
            if !(f.is_finite() && f > 0.0) {
                return Err(field(key, f, "must be finite and > 0"));
            }
            set_path(doc, "simulation.sample_period", toml::Value::Float(1.0 / f));
        }
        "disturbance_off" => {
            only(false)?;
            let off = v.as_bool().ok_or_else(|| field(key, v, "must be true or false"))?;
            if off {
                // The controller keeps the bound it was designed with.
                if let Some(d) = original_delta {
                    set_path(doc, "plant.delta", toml::Value::Float(d));
                }
                let mut zero = toml::Table::new();
                zero.insert("kind".into(), toml::Value::String("zero".into()));
                set_path(doc, "plant.disturbance", toml::Value::Table(zero));
            }
        }
        _ if key.contains('.') => set_path(doc, key, v.clone()),
        _ => {
            return Err(field(
                key,
                v,
                "unknown study parameter: use gamma_scale, noise_scale, quantum_scale, encoder_bits, sample_rate_hz, disturbance_off or a dotted scenario path",
            ))
        }
    }
    Ok(())
}

fn bump_seeds(doc: &mut toml::Table, seed: u32) {
    let s = seed as i64;
    let sensor = doc
        .entry("sensor")
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    if let toml::Value::Table(t) = sensor {
        let base = t.get("seed").and_then(|v| v.as_integer()).unwrap_or(0);
        t.insert("seed".into(), toml::Value::Integer(base.wrapping_add(s)));
    }
    if let Some(toml::Value::Table(d)) = get_path(doc, "plant.disturbance") {
        if d.get("kind").and_then(|k| k.as_str()) == Some("random_smooth") {
            let base = d.get("seed").and_then(|v| v.as_integer()).unwrap_or(0);
            d.insert("seed".into(), toml::Value::Integer(base.wrapping_add(s)));
        }
    }
    // A manipulator's true parameters drawn inside their box.
    if let Some(toml::Value::Table(r)) = get_path(doc, "plant.randomize") {
        let base = r.get("seed").and_then(|v| v.as_integer()).unwrap_or(0);
        r.insert("seed".into(), toml::Value::Integer(base.wrapping_add(s)));
    }
}

/// Runs one job; with `record`, also returns a thinned recording (≤ ~4000 rows;
/// manipulators also keep every row of the [`zoom_window`]).
pub fn run_job(
    study: &Study,
    job: &Job,
    sweep: bool,
    record: bool,
) -> (JobResult, Option<StudyRecording>) {
    let (cond_name, cond_set) = if sweep {
        study.grid().swap_remove(job.condition)
    } else {
        let c = &study.spec.conditions[job.condition];
        (c.name.clone(), c.set.clone())
    };
    let params = if sweep {
        cond_name.clone()
    } else {
        String::new()
    };
    let cname = study.spec.controllers[job.controller].name.clone();
    let fail = |status: RunStatus| {
        JobResult::missing(
            job.index,
            cname.clone(),
            cond_name.clone(),
            job.seed,
            params.clone(),
            status,
        )
    };
    let setup = match study
        .plan(job.controller, &cond_set, job.seed)
        .and_then(StudySetup::from_plan)
    {
        Ok(s) => s,
        Err(e) => return (fail(RunStatus::Failed(e.to_string())), None),
    };
    match setup {
        StudySetup::Siso(setup) => {
            let mut thin = Decimated::for_horizon(&setup.plan.horizon, 4000);
            let res = if record {
                simulate(&setup, &mut thin)
            } else {
                simulate(&setup, &mut NullObserver)
            };
            let rec = record.then_some(StudyRecording::Siso(thin.rec));
            match res {
                Ok(s) => (fail(RunStatus::Completed).complete(&s, &setup), rec),
                Err(e) => (fail(RunStatus::from(&e)), rec),
            }
        }
        StudySetup::Arm(setup) => {
            let h = &setup.plan.horizon;
            let mut thin = ArmDecimated::new(h.rows(), 4000).keep_window(zoom_window(h));
            let res = if record {
                simulate_arm(&setup, &mut thin)
            } else {
                simulate_arm(&setup, &mut NullArmObserver)
            };
            let rec = record.then_some(StudyRecording::Arm(thin.rec));
            match res {
                Ok(f) => match f.stopped {
                    None => (
                        fail(RunStatus::Completed).complete_arm(&f.summary, &setup),
                        rec,
                    ),
                    Some(e) => (fail(RunStatus::from(&e)), rec),
                },
                Err(e) => (fail(RunStatus::from(&e)), rec),
            }
        }
    }
}

/// Runs jobs in parallel on the current rayon pool, calling `progress` after
/// each; results come back in job order (deterministic for any thread count).
/// Recordings are kept for seed 0 when `record_seed0`.
pub fn run_jobs(
    study: &Study,
    jobs: &[Job],
    sweep: bool,
    record_seed0: bool,
    progress: &(dyn Fn() + Sync),
) -> Vec<(JobResult, Option<StudyRecording>)> {
    jobs.par_iter()
        .map(|j| {
            let r = run_job(study, j, sweep, record_seed0 && j.seed == 0);
            progress();
            r
        })
        .collect()
}

/// Mean and sample standard deviation of the measured values (NaN, "not measured", is
/// skipped; NaN if none). An infinite value is a measurement ("never settled"): the mean
/// is then that infinity (NaN for both signs) and the spread NaN.
pub fn mean_std(v: impl Iterator<Item = f64>) -> (f64, f64, usize) {
    let xs: Vec<f64> = v.filter(|x| !x.is_nan()).collect();
    let n = xs.len();
    if n == 0 {
        return (f64::NAN, f64::NAN, 0);
    }
    if xs.iter().any(|x| x.is_infinite()) {
        return (xs.iter().sum::<f64>(), f64::NAN, n);
    }
    let m = xs.iter().sum::<f64>() / n as f64;
    let s = if n > 1 {
        (xs.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1) as f64).sqrt()
    } else {
        0.0
    };
    (m, s, n)
}

/// One line of summary.csv: a metric's mean and spread for a controller × condition.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SummaryRow {
    /// Controller.
    pub controller: String,
    /// Condition.
    pub condition: String,
    /// Repetitions that completed / all.
    pub completed: String,
    /// The metric.
    pub metric: Metric,
    /// Mean over completed repetitions.
    pub mean: f64,
    /// Sample standard deviation.
    pub std: f64,
}

/// Aggregates results per controller × condition (in first-appearance order).
pub fn summarize(results: &[JobResult]) -> Vec<SummaryRow> {
    let mut keys: Vec<(String, String)> = Vec::new();
    for r in results {
        let k = (r.controller.clone(), r.condition.clone());
        if !keys.contains(&k) {
            keys.push(k);
        }
    }
    let mut out = Vec::new();
    for (c, k) in keys {
        let group: Vec<&JobResult> = results
            .iter()
            .filter(|r| r.controller == c && r.condition == k)
            .collect();
        let done = group.iter().filter(|r| r.completed()).count();
        for &m in Metric::ALL {
            let (mean, std, _) = mean_std(group.iter().filter(|r| r.completed()).map(|r| m.of(r)));
            out.push(SummaryRow {
                controller: c.clone(),
                condition: k.clone(),
                completed: format!("{done}/{}", group.len()),
                metric: m,
                mean,
                std,
            });
        }
    }
    out
}

/// Looks up the mean of `metric` for a controller × condition.
pub fn summary_mean(rows: &[SummaryRow], controller: &str, condition: &str, metric: Metric) -> f64 {
    rows.iter()
        .find(|r| r.controller == controller && r.condition == condition && r.metric == metric)
        .map_or(f64::NAN, |r| r.mean)
}

mod claim;
mod timing;

pub use claim::{broken_rule, evaluate_claim, tolerated, tolerated_run, Outcome, Verdict};
pub use timing::{
    time_arm_step, time_controller_step, time_interleaved, time_study_controller, StepTime,
    StepTiming, Timings,
};
