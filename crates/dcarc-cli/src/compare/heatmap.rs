//! The heat maps of a two-axis sweep: one per controller, of the sweep's metric.

use super::bars::short_description;
use crate::output::OutputDir;
use crate::plot::{render, HeatMap};
use anyhow::Result;
use dcarc_sim::study::{mean_std, Axis, JobResult, Metric};

/// Image size of a sweep heat map.
pub const HEATMAP_SIZE: (u32, u32) = (900, 700);

/// Writes the heat maps of a sweep over the two `axes` (none for another number of axes): per
/// controller the mean of `metric` over the completed repetitions at every grid point, as
/// `heatmap_<controller>.png` and `.svg`; returns the PNG files' names.
pub(super) fn heatmaps(
    dir: &OutputDir,
    controllers: &[String],
    axes: &[Axis],
    metric: Metric,
    rows: &[JobResult],
) -> Result<Vec<String>> {
    let mut files = Vec::new();
    if axes.len() != 2 {
        return Ok(files);
    }
    let (ax, ay) = (&axes[0], &axes[1]);
    for c in controllers {
        let values: Vec<Vec<f64>> = ay
            .values
            .iter()
            .map(|&vy| {
                ax.values
                    .iter()
                    .map(|&vx| {
                        let label = format!("{}={vx};{}={vy}", ax.name, ay.name);
                        mean_std(
                            rows.iter()
                                .filter(|r| {
                                    &r.controller == c && r.params == label && r.completed()
                                })
                                .map(|r| metric.of(r)),
                        )
                        .0
                    })
                    .collect()
            })
            .collect();
        let map = HeatMap {
            title: format!(
                "{c}: {} — {}, mean (grey: no run)",
                short_description(metric),
                metric.name()
            ),
            x_label: ax.name.clone(),
            y_label: ay.name.clone(),
            x: ax.values.clone(),
            y: ay.values.clone(),
            values,
            log_color: true,
        };
        let safe: String = c
            .chars()
            .map(|ch| if ch.is_ascii_alphanumeric() { ch } else { '_' })
            .collect();
        let (w, h) = HEATMAP_SIZE;
        render(&map, &dir.file(&format!("heatmap_{safe}.png")), w, h)?;
        render(&map, &dir.file(&format!("heatmap_{safe}.svg")), w, h)?;
        files.push(format!("heatmap_{safe}.png"));
    }
    Ok(files)
}
