//! The rows of a study: one [`JobResult`] per run (a row of results.csv,
//! whose metric columns — the fields, the [`Metric`] names and their values —
//! come from one list, read from any plant kind's [`RunReport`]), and their
//! aggregates per controller × condition (summary.csv).

use crate::sim::{RunReport, RunStatus};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Defines the metric columns of results.csv once: the fields of
/// [`JobResult`], the [`Metric`] names and the accessor come from one list.
macro_rules! job_result {
    (($run:ident, $predicted:ident) => $($(#[doc = $doc:literal])* $field:ident: $ty:ty => $variant:ident = $from:expr,)*) => {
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
            pub(super) fn missing(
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

            /// The metrics of a completed run (a manipulator's `e` is `‖e‖`, `u` is
            /// `‖τ‖`) with the setup's predicted final bound, into a row that has the
            /// job's names.
            pub(super) fn complete(mut self, $run: &dyn RunReport, $predicted: f64) -> Self {
                self.status = RunStatus::Completed;
                $(self.$field = $from;)*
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
    (run, predicted) =>
    /// RMS |e_1| over the run (manipulators: RMS ‖e‖).
    rms_e: f64 => RmsE = run.metrics().rms_e,
    /// Max |e_1| over the run (manipulators: max ‖e‖).
    max_e: f64 => MaxE = run.metrics().max_e,
    /// RMS |e_1| over the final window (manipulators: ‖e‖).
    rms_e_final: f64 => RmsEFinal = run.metrics().rms_e_final,
    /// Max |e_1| over the final window (manipulators: ‖e‖).
    max_e_final: f64 => MaxEFinal = run.metrics().max_e_final,
    /// Max |u| (manipulators: max ‖τ‖).
    max_u: f64 => MaxU = run.metrics().max_u,
    /// RMS u (manipulators: RMS ‖τ‖).
    rms_u: f64 => RmsU = run.metrics().rms_u,
    /// Chattering: the total variation of u (manipulators: of ‖τ‖) per second.
    chattering: f64 => Chattering = run.metrics().chattering,
    /// Steady-state torque noise: of a manipulator's applied τ, `√Σ_i σ_i²` over the final
    /// window, with σ_i = `√(mean (Δ²τ_i)²/6)` the white part of τ_i (NaN for single-input runs).
    torque_noise_final: f64 => TorqueNoiseFinal = run.torque_noise_final(),
    /// Steady-state torque noise of the model term (`Yθ̂`, `Y_dθ̂`) alone (manipulators; NaN
    /// otherwise): what the regressor carries of the measurement noise.
    noise_model_final: f64 => NoiseModelFinal = run.term_noise_final().map_or(f64::NAN, |t| t.model),
    /// Steady-state torque noise of `−K_s s` alone (manipulators).
    noise_ks_final: f64 => NoiseKsFinal = run.term_noise_final().map_or(f64::NAN, |t| t.k_s),
    /// Steady-state torque noise of the nonlinear-gain term `−k_n(e) s` (R9) alone (manipulators).
    noise_kn_final: f64 => NoiseKnFinal = run.term_noise_final().map_or(f64::NAN, |t| t.k_n),
    /// Steady-state torque noise of the robust term τ_s2 (R6) alone (manipulators).
    noise_robust_final: f64 => NoiseRobustFinal = run.term_noise_final().map_or(f64::NAN, |t| t.robust),
    /// Steady-state torque noise of PD's (and DCAL's) `K_p e`, `K_d ė` terms alone (manipulators).
    noise_pd_final: f64 => NoisePdFinal = run.term_noise_final().map_or(f64::NAN, |t| t.pd),
    /// The mean nonlinear gain k_n(e) of (R9) over the final window (manipulators; 0 for a law
    /// without it).
    k_n_final: f64 => KNFinal = run.k_n_final(),
    /// Settling time, s (manipulators: of ‖e‖ against the norm of the joints' bands).
    settling_time: f64 => SettlingTime = run.metrics().settling_time,
    /// Settling after the payload change, s: the last time after it that some |e_i| was outside
    /// its band, minus the change time (NaN without a change; manipulators only).
    settling_after_change: f64 => SettlingAfterChange = run.settling_after_change(),
    /// Box-edge chattering of the estimates: arrivals of a free θ̂_j on an edge of its box over
    /// the final window, per free parameter per second (NaN without projection or for
    /// single-input runs).
    edge_rate_final: f64 => EdgeRateFinal = run.edge_rate_final(),
    /// Largest V − envelope (NaN without a guarantee).
    envelope_max_excess: f64 => EnvelopeMaxExcess = run.metrics().envelope_max_excess,
    /// `‖(θ̂_final − θ)/θ_M‖_∞` (NaN for PID and laws without adaptation).
    theta_error_final: f64 => ThetaErrorFinal = run.theta_error_final(),
    /// Predicted final |e_1| bound (manipulators: ‖e‖; NaN without a guarantee).
    predicted_final_e1: f64 => PredictedFinalE1 = predicted,
    /// Faulted steps.
    faults: u64 => Faults = run.metrics().faults,
    /// Saturated steps.
    saturated: u64 => Saturated = run.metrics().saturated,
    /// Saturated steps as a fraction of all evaluation points.
    saturated_fraction: f64 => SaturatedFraction = fraction(run.metrics().saturated, run.metrics().points),
    /// 1 if the run is covered by its theorem's hypotheses, else 0.
    covered: u64 => Covered = u64::from(run.guarantee().covered),
    /// 1 if covered and the envelope held, 0 if covered and broken, NaN where not covered.
    guarantee_held: f64 => GuaranteeHeld = held(run.guarantee().held),
    /// Number of vouched constants that did not hold along the run.
    vouched_failed: u64 => VouchedFailed = run.vouched().iter().filter(|c| !c.held).count() as u64,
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
