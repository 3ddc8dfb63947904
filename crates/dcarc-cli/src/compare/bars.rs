//! The bar charts of a study: the mean of every main metric per controller and condition.

use crate::figure::with_unit;
use crate::plot::BarChart;
use dcarc_sim::study::{Metric, Study, SummaryRow};

/// Image size of a bar chart.
pub const BAR_SIZE: (u32, u32) = (1000, 600);

/// The metrics of the bar charts, and whether each is drawn on a log axis (as dots with error
/// bars: the controllers differ by orders of magnitude).
const BAR_METRICS: [(Metric, bool); 4] = [
    (Metric::RmsEFinal, true),
    (Metric::MaxEFinal, true),
    (Metric::MaxU, false),
    (Metric::Chattering, true),
];

/// The bar-chart metrics of a manipulator study: the same, and the steady-state torque noise.
const ARM_BAR_METRICS: [(Metric, bool); 5] = [
    (Metric::RmsEFinal, true),
    (Metric::MaxEFinal, true),
    (Metric::TorqueNoiseFinal, true),
    (Metric::MaxU, false),
    (Metric::Chattering, true),
];

/// One chart per metric of [`BAR_METRICS`]: the mean over repetitions of every controller
/// (bars) under every condition (groups), with the standard deviation as error bars when there
/// is more than one repetition.
pub fn bar_charts(study: &Study, summary: &[SummaryRow]) -> Vec<(Metric, BarChart)> {
    let groups: Vec<String> = study
        .spec
        .conditions
        .iter()
        .map(|c| c.name.clone())
        .collect();
    let bars: Vec<String> = study
        .spec
        .controllers
        .iter()
        .map(|c| c.name.clone())
        .collect();
    let units = study
        .spec
        .conditions
        .first()
        .and_then(|c| study.plan(0, &c.set, 0).ok())
        .and_then(|p| p.siso().map(|p| p.plant.units.clone()))
        .unwrap_or_default();
    let (uy, uu) = (units.y.as_deref(), units.u.as_deref());
    let metrics: &[(Metric, bool)] = if study.manipulator() {
        &ARM_BAR_METRICS
    } else {
        &BAR_METRICS
    };
    metrics
        .iter()
        .map(|&(metric, log)| {
            let get = |c: &str, k: &str, f: fn(&SummaryRow) -> f64| {
                summary
                    .iter()
                    .find(|r| r.controller == c && r.condition == k && r.metric == metric)
                    .map_or(f64::NAN, f)
            };
            let spread = if study.spec.seeds > 1 {
                format!(" ± std over {} repetitions", study.spec.seeds)
            } else {
                String::new()
            };
            let chart = BarChart {
                title: format!(
                    "{} — mean{spread}{}",
                    short_description(metric),
                    if log { " (log axis)" } else { "" }
                ),
                y_label: match metric {
                    _ if study.manipulator() => match metric {
                        Metric::RmsEFinal => "RMS ‖e‖, final window".into(),
                        Metric::MaxEFinal => "max ‖e‖, final window".into(),
                        Metric::TorqueNoiseFinal => "torque noise, final window".into(),
                        Metric::MaxU => "max ‖τ‖".into(),
                        Metric::Chattering => "variation of ‖τ‖ per second".into(),
                        m => m.name().into(),
                    },
                    Metric::RmsEFinal => with_unit("RMS |e₁|, final window", uy),
                    Metric::MaxEFinal => with_unit("max |e₁|, final window", uy),
                    Metric::MaxU => with_unit("max |u|", uu),
                    Metric::Chattering => with_unit(
                        "chattering: variation of u per second",
                        uu.map(|u| format!("{u}/s")).as_deref(),
                    ),
                    m => m.name().into(),
                },
                groups: groups.clone(),
                bars: bars.clone(),
                values: bars
                    .iter()
                    .map(|c| groups.iter().map(|k| get(c, k, |r| r.mean)).collect())
                    .collect(),
                errors: (study.spec.seeds > 1).then(|| {
                    bars.iter()
                        .map(|c| groups.iter().map(|k| get(c, k, |r| r.std)).collect())
                        .collect()
                }),
                log_y: log,
            };
            (metric, chart)
        })
        .collect()
}

/// The first clause of a metric's description (up to its first parenthesis, comma or
/// colon), for titles that must fit on one line.
pub fn short_description(m: Metric) -> String {
    let d = m.description().trim_end_matches('.');
    let cut = [" (", ", ", ": "]
        .iter()
        .filter_map(|p| d.find(p))
        .min()
        .unwrap_or(d.len());
    d[..cut].to_string()
}
