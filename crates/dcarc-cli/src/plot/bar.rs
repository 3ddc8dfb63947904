//! Grouped bar charts with optional error bars.

use anyhow::{bail, Result};
use plotters::coord::Shift;
use plotters::prelude::*;

use super::axes::{axis_ticks, cell_ticks, min_max, padded_range, styled_mesh, to_axis, usable};
use super::legend::{draw_legend, legend_fraction, make_room_for_legend, place_legend};
use super::sealed::Draw;
use super::style::{draw_note, font, palette, text_width, titled, Frame, Sizes};
use super::Plot;

/// Grouped bar chart: one group per entry of `groups` (e.g. conditions), one bar per entry of
/// `bars` (e.g. controllers) in every group, with optional error bars (spread).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct BarChart {
    /// Title drawn at the top of the image (may be empty).
    pub title: String,
    /// Label of the y axis.
    pub y_label: String,
    /// Group names, along the x axis.
    pub groups: Vec<String>,
    /// Bar names, shown in the legend.
    pub bars: Vec<String>,
    /// Bar heights, indexed `[bar][group]`; NaN/inf (and non-positive on a log axis) bars are
    /// left out.
    pub values: Vec<Vec<f64>>,
    /// Optional symmetric error-bar half-lengths, same shape as `values`; NaN or negative entries
    /// draw no error bar.
    pub errors: Option<Vec<Vec<f64>>>,
    /// Logarithmic (base 10) y axis; bars then rise from the bottom of the axis.
    pub log_y: bool,
}

impl BarChart {
    /// Checks that there is something to draw and that the matrices have the declared shape.
    fn validate(&self) -> Result<()> {
        if self.groups.is_empty() || self.bars.is_empty() {
            bail!(
                "bar chart '{}' needs at least one group and one bar (got {} groups, {} bars)",
                self.title,
                self.groups.len(),
                self.bars.len()
            );
        }
        let check = |what: &str, m: &[Vec<f64>]| -> Result<()> {
            if m.len() != self.bars.len() {
                bail!(
                    "bar chart {what} has {} rows, expected one per bar ({})",
                    m.len(),
                    self.bars.len()
                );
            }
            for (b, row) in m.iter().enumerate() {
                if row.len() != self.groups.len() {
                    bail!(
                        "bar chart {what}[{b}] has {} entries, expected one per group ({})",
                        row.len(),
                        self.groups.len()
                    );
                }
            }
            Ok(())
        };
        check("values", &self.values)?;
        if let Some(e) = &self.errors {
            check("errors", e)?;
        }
        Ok(())
    }

    /// The drawable error-bar half-length of bar `b` in group `g`, if any.
    fn error(&self, b: usize, g: usize) -> Option<f64> {
        let e = *self.errors.as_ref()?.get(b)?.get(g)?;
        (usable(e) && e >= 0.0).then_some(e)
    }
}

impl Plot for BarChart {}

impl Draw for BarChart {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, sz: &Sizes) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        self.validate()?;
        let log = self.log_y;
        let ng = self.groups.len();
        let nb = self.bars.len();
        let area = titled(root, &self.title, sz)?;
        let (aw, ah) = area.dim_in_pixel();

        // Bar geometry in x units: group g spans [g, g+1).
        let inner = 0.8;
        let bw = inner / nb as f64;
        let bar_x = |b: usize, g: usize| g as f64 + (1.0 - inner) / 2.0 + b as f64 * bw;

        // Values and whisker ends in axis space.
        let mut extent = Vec::new();
        let mut tops = Vec::new();
        let mut boxes = Vec::new();
        for b in 0..nb {
            for g in 0..ng {
                let v = self.values[b][g];
                let Some(va) = to_axis(v, log) else { continue };
                extent.push(va);
                let mut top = va;
                if let Some(e) = self.error(b, g) {
                    if let Some(hi) = to_axis(v + e, log) {
                        extent.push(hi);
                        top = top.max(hi);
                    }
                    if let Some(lo) = to_axis(v - e, log) {
                        extent.push(lo);
                    }
                }
                tops.push((bar_x(b, g) + bw, top));
                boxes.push((bar_x(b, g), bar_x(b, g) + bw, top));
            }
        }
        let data = min_max(extent.iter().copied());
        let (y_lo, mut y_hi) = if log {
            padded_range(data, 0.05, 0.05)
        } else {
            // Bars rise from zero: include it, pad away from it.
            let (lo, hi) = data.map_or((0.0, 1.0), |(lo, hi)| (lo.min(0.0), hi.max(0.0)));
            let pad_lo = if lo < 0.0 { 0.05 } else { 0.0 };
            let pad_hi = if hi > 0.0 || lo >= 0.0 { 0.05 } else { 0.0 };
            padded_range(Some((lo, hi)), pad_lo, pad_hi)
        };

        let x_area = sz.px(if self.y_label.is_empty() { 40.0 } else { 44.0 });
        let right_margin = sz.px(18.0);
        let top_margin = sz.px(10.0);
        let plot_h = (ah as i32 - x_area - top_margin).max(1) as f64;
        if plot_h < 60.0 * sz.s {
            bail!("image too small for a bar chart");
        }
        let y_target = ((plot_h / (45.0 * sz.s)) as usize).clamp(2, 10);
        let pre_ticks = axis_ticks(y_lo, y_hi, log, y_target);
        let y_area = sz.y_label_area(pre_ticks.max_label_width(sz.tick));
        let plot_w = (aw as i32 - y_area - right_margin).max(1) as f64;

        let labels: Vec<&str> = self.bars.iter().map(String::as_str).collect();
        let frac = legend_fraction(&labels, plot_w, plot_h, sz);
        // Bars rise from zero, or from the bottom of a log axis.
        let base = if log { y_lo } else { 0.0 };
        let legend_pos;
        (legend_pos, y_hi) = place_legend(
            |r| {
                boxes.iter().any(|&(x0, x1, top)| {
                    let (b0, b1) = (base.min(top), base.max(top));
                    x0 < r[1] && x1 > r[0] && b0 < r[3] && b1 > r[2]
                })
            },
            |fy| {
                make_room_for_legend(
                    tops.iter().copied(),
                    (0.0, ng as f64),
                    (y_lo, y_hi),
                    (frac.0, fy),
                )
            },
            (0.0, ng as f64),
            (y_lo, y_hi),
            frac,
        );
        let y_ticks = axis_ticks(y_lo, y_hi, log, y_target);

        // Group labels at the group centres, shrunk to fit their slot.
        let slot = plot_w / ng as f64;
        let widest = self
            .groups
            .iter()
            .map(|g| text_width(g, sz.tick))
            .fold(1.0, f64::max);
        let group_font = (sz.tick * (0.95 * slot / widest).min(1.0)).max(6.0);
        let x_ticks = cell_ticks(self.groups.clone(), usize::MAX);

        let frame = Frame {
            top: top_margin,
            right: right_margin,
            x_area,
            y_area,
        };
        let mut chart = frame
            .builder(&area, sz)
            .build_cartesian_2d(x_ticks.axis(0.0, ng as f64), y_ticks.axis(y_lo, y_hi))?;
        styled_mesh(&mut chart, sz)
            .disable_x_mesh()
            .x_label_style(font(group_font))
            .y_desc(self.y_label.as_str())
            .draw()?;

        let gap = bw * 0.08;
        let whisker = sz.px(1.5).max(1) as u32;
        for (b, name) in self.bars.iter().enumerate() {
            let color = palette(b);
            let mut rects = Vec::new();
            let mut whiskers = Vec::new();
            for g in 0..ng {
                let v = self.values[b][g];
                let Some(va) = to_axis(v, log) else { continue };
                let x0 = bar_x(b, g) + gap;
                let x1 = bar_x(b, g) + bw - gap;
                rects.push(Rectangle::new([(x0, base), (x1, va)], color.filled()));
                if let Some(e) = self.error(b, g) {
                    let hi = to_axis(v + e, log).unwrap_or(va);
                    let lo = to_axis(v - e, log).unwrap_or(y_lo).max(y_lo);
                    let xm = (x0 + x1) / 2.0;
                    let cap = (x1 - x0) * 0.25;
                    whiskers.push(PathElement::new(
                        vec![(xm, lo), (xm, hi)],
                        BLACK.stroke_width(whisker),
                    ));
                    for y in [lo, hi] {
                        whiskers.push(PathElement::new(
                            vec![(xm - cap, y), (xm + cap, y)],
                            BLACK.stroke_width(whisker),
                        ));
                    }
                }
            }
            let legend_sz = sz.px(12.0);
            chart
                .draw_series(rects)?
                .label(name.as_str())
                .legend(move |(x, y)| {
                    Rectangle::new(
                        [
                            (x, y - legend_sz / 2),
                            (x + 2 * legend_sz, y + legend_sz / 2),
                        ],
                        color.filled(),
                    )
                });
            chart.draw_series(whiskers)?;
        }

        if extent.is_empty() {
            let centre = (ng as f64 / 2.0, (y_lo + y_hi) / 2.0);
            draw_note(chart.plotting_area(), "no data", centre, sz)?;
        }

        draw_legend(&mut chart, legend_pos, sz)?;
        Ok(())
    }
}
