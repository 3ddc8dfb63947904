//! The results table of a study (means ± std over repetitions, and the on-line time per
//! call) and the glossary of its columns, both from one list of columns.

use dcarc_sim::study::{Metric, Study, SummaryRow, Timings};

/// A table cell: three significant digits in exponent form, "–" when not measured.
fn fmt(v: f64) -> String {
    if v.is_nan() {
        "–".into()
    } else {
        format!("{v:.3e}")
    }
}

/// The metric columns of the results table.
const TABLE_METRICS: [Metric; 7] = [
    Metric::RmsEFinal,
    Metric::MaxEFinal,
    Metric::PredictedFinalE1,
    Metric::MaxU,
    Metric::Chattering,
    Metric::SettlingTime,
    Metric::ThetaErrorFinal,
];

/// The metric columns of a manipulator study's results table.
const ARM_TABLE_METRICS: [Metric; 10] = [
    Metric::RmsEFinal,
    Metric::MaxEFinal,
    Metric::PredictedFinalE1,
    Metric::TorqueNoiseFinal,
    Metric::MaxU,
    Metric::SaturatedFraction,
    Metric::SettlingAfterChange,
    Metric::EdgeRateFinal,
    Metric::ThetaErrorFinal,
    Metric::Covered,
];

/// The metric columns of the results table of a single-input or a manipulator study.
fn table_metrics(manipulator: bool) -> &'static [Metric] {
    if manipulator {
        &ARM_TABLE_METRICS
    } else {
        &TABLE_METRICS
    }
}

/// The columns of the results table, `(header, what it means)`: the one list both the table
/// and its glossary are built from (a manipulator study has its own metric columns).
pub fn table_columns(manipulator: bool) -> Vec<(String, String)> {
    let mut c: Vec<(String, String)> = vec![
        (
            "controller".into(),
            "the controller's name in the study file".into(),
        ),
        (
            "condition".into(),
            "the condition's name in the study file".into(),
        ),
        (
            "completed".into(),
            "repetitions that ran to the end / all repetitions (a diverged run has no metrics)"
                .into(),
        ),
    ];
    for &m in table_metrics(manipulator) {
        c.push((
            m.name().into(),
            format!(
                "{} Mean over the completed repetitions (± sample standard deviation when there are several).",
                m.description()
            ),
        ));
    }
    c.push((
        "ns/step".into(),
        "on-line time of one controller call, median of 9 batches of 20 000 calls, interleaved across the controllers: the sampled step at T_s, \
         or one evaluation of the continuous-time law (a quick in-process timing; the rigorous \
         figures come from `cargo bench`)"
            .into(),
    ));
    c
}

/// Markdown table of the main metrics (means ± std over repetitions).
pub(super) fn metric_table(
    study: &Study,
    summary: &[SummaryRow],
    timing: &Timings,
) -> Vec<Vec<String>> {
    let metrics = table_metrics(study.manipulator());
    let mut rows = vec![table_columns(study.manipulator())
        .into_iter()
        .map(|(h, _)| h)
        .collect()];
    for c in &study.spec.controllers {
        for k in &study.spec.conditions {
            let mut row = vec![c.name.clone(), k.name.clone()];
            let done = summary
                .iter()
                .find(|r| r.controller == c.name && r.condition == k.name)
                .map_or("0/0".into(), |r| r.completed.clone());
            row.push(done);
            for &m in metrics {
                let r = summary
                    .iter()
                    .find(|r| r.controller == c.name && r.condition == k.name && r.metric == m);
                row.push(match r {
                    Some(r) if study.spec.seeds > 1 && r.std.is_finite() => {
                        format!("{} ± {}", fmt(r.mean), fmt(r.std))
                    }
                    Some(r) => fmt(r.mean),
                    None => "–".into(),
                });
            }
            row.push(
                timing
                    .iter()
                    .find(|t| t.controller == c.name)
                    .map_or("–".into(), |t| format!("{:.0}", t.ns_per_step_median)),
            );
            rows.push(row);
        }
    }
    rows
}
