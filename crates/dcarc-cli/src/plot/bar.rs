//! Grouped bar charts with optional error bars: bars rising from zero on a linear axis, or, on
//! a log axis (where a bar has no base), dots with error bars.

use anyhow::{bail, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::HPos;

use super::axes::{axis_ticks, min_max, padded_range, to_axis, usable};
use super::figure::{
    draw_planned, grid, legend_at, legend_size, line_width, place_legend, thin_labels, title_lines,
    y_label_boxes, y_label_col, y_label_lines, y_range, y_tick_boxes, Map, PanelPlot, Planned,
    Stroke,
};
use super::layout::{
    ellipsize, hbox, hbox_centred, text_height, text_width, Layout, PanelLayout, Rect, TextBox,
};
use super::sealed::Draw;
use super::strokes::LineStyle;
use super::style::{palette, Sizes};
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
    /// Logarithmic (base 10) y axis; values are then drawn as dots with error bars (a bar on a
    /// log axis would have an arbitrary base).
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

impl BarChart {
    /// The layout of this chart on a `width` × `height` image.
    pub fn layout(&self, width: u32, height: u32) -> Result<Layout> {
        self.planned_layout(width, height)
    }
}

impl Planned for BarChart {
    fn plan(&self, sz: &Sizes, width: u32, height: u32) -> Result<(Layout, Vec<PanelPlot>)> {
        self.validate()?;
        let log = self.log_y;
        let ng = self.groups.len();
        let nb = self.bars.len();
        let (w, h) = (f64::from(width), f64::from(height));

        // Bar geometry in x units: group g spans [g, g+1).
        let inner = 0.8;
        let bw = inner / nb as f64;
        let bar_x = |b: usize, g: usize| g as f64 + (1.0 - inner) / 2.0 + b as f64 * bw;

        // What is drawn, in axis space: per bar the outline (bars) or the dot and its whisker.
        struct Item {
            b: usize,
            x0: f64,
            x1: f64,
            v: f64,
            whisker: Option<(f64, f64)>,
        }
        let mut items = Vec::new();
        let mut extent = Vec::new();
        for b in 0..nb {
            for g in 0..ng {
                let v = self.values[b][g];
                let Some(va) = to_axis(v, log) else { continue };
                extent.push(va);
                let whisker = self.error(b, g).map(|e| {
                    let hi = to_axis(v + e, log).unwrap_or(va);
                    let lo = to_axis(v - e, log);
                    extent.push(hi);
                    if let Some(lo) = lo {
                        extent.push(lo);
                    }
                    (lo.unwrap_or(f64::NEG_INFINITY), hi)
                });
                items.push(Item {
                    b,
                    x0: bar_x(b, g),
                    x1: bar_x(b, g) + bw,
                    v: va,
                    whisker,
                });
            }
        }
        let mut yr = if log {
            y_range(&mut extent.clone(), true)
        } else {
            // Bars rise from zero: include it, pad away from it.
            let (lo, hi) = min_max(extent.iter().copied())
                .map_or((0.0, 1.0), |(lo, hi)| (lo.min(0.0), hi.max(0.0)));
            let pad_lo = if lo < 0.0 { 0.05 } else { 0.0 };
            let pad_hi = if hi > 0.0 || lo >= 0.0 { 0.05 } else { 0.0 };
            padded_range(Some((lo, hi)), pad_lo, pad_hi)
        };
        // A log floor for whiskers reaching zero or below.
        let clamp_lo = |v: f64| if v.is_finite() { v } else { f64::NEG_INFINITY };

        let (title, title_bottom) = title_lines(&self.title, w, 8.0 * sz.s, sz);
        let top = if title.is_empty() {
            12.0 * sz.s
        } else {
            title_bottom + 10.0 * sz.s
        };
        // Group labels: one line, shrunk to their slot (at most to 70 %), then cut.
        let left = 8.0 * sz.s;
        let th_tick = text_height(sz.tick, false);
        let bottom = th_tick / 2.0 + 3.0 * sz.s + th_tick + 10.0 * sz.s;
        let plot_h = h - top - bottom;
        if plot_h < 60.0 * sz.s {
            bail!("image too small for a bar chart");
        }
        let (yl, ysize) = y_label_lines(&self.y_label, plot_h, sz);
        let label_col = y_label_col(yl.len(), ysize);
        let y_target = ((plot_h / (45.0 * sz.s)) as usize).clamp(2, 10);
        let labels = self.bars.clone();
        let (lw, lh, ..) = legend_size(&labels, sz);
        let mut tick_col = axis_ticks(yr.0, yr.1, log, y_target).max_label_width(sz.tick);
        let mut outside = false;
        let outline = |yr: (f64, f64)| -> Vec<Vec<(f64, f64)>> {
            items
                .iter()
                .map(|it| {
                    if log {
                        let (lo, hi) = it.whisker.unwrap_or((it.v, it.v));
                        let xm = (it.x0 + it.x1) / 2.0;
                        let lo = clamp_lo(lo).max(yr.0);
                        vec![(xm, lo), (xm, it.v), (xm, hi)]
                    } else {
                        let top = it.whisker.map_or(it.v, |(_, hi)| hi.max(it.v));
                        vec![(it.x0, 0.0), (it.x0, top), (it.x1, top), (it.x1, 0.0)]
                    }
                })
                .collect()
        };
        for _ in 0..4 {
            let x0 = left + label_col + 6.0 * sz.s + tick_col + 6.0 * sz.s;
            let x1 = w - 18.0 * sz.s - if outside { lw + 8.0 * sz.s } else { 0.0 };
            let area = Rect::new(x0, top, x1, top + plot_h);
            let runs = outline(yr);
            let refs: Vec<&[(f64, f64)]> = runs.iter().map(Vec::as_slice).collect();
            if !outside {
                match place_legend(&refs, area, (0.0, ng as f64), yr, (lw, lh), 6.0 * sz.s) {
                    Some((_, new)) => yr = new,
                    None => {
                        outside = true;
                        continue;
                    }
                }
            }
            let need = axis_ticks(yr.0, yr.1, log, y_target).max_label_width(sz.tick);
            if need <= tick_col {
                break;
            }
            tick_col = need;
        }
        let x0 = left + label_col + 6.0 * sz.s + tick_col + 6.0 * sz.s;
        let x1 = w - 18.0 * sz.s - if outside { lw + 8.0 * sz.s } else { 0.0 };
        let area = Rect::new(x0, top, x1, top + plot_h);
        let outside_legend = || legend_at(&labels, x1 + 8.0 * sz.s, area.y0, false, sz);
        let legend = if outside {
            outside_legend()
        } else {
            let runs = outline(yr);
            let refs: Vec<&[(f64, f64)]> = runs.iter().map(Vec::as_slice).collect();
            match place_legend(&refs, area, (0.0, ng as f64), yr, (lw, lh), 6.0 * sz.s) {
                Some((r, new)) => {
                    yr = new;
                    legend_at(&labels, r.x0, r.y0, true, sz)
                }
                None => outside_legend(),
            }
        };
        let m = Map {
            area,
            x: (0.0, ng as f64),
            y: yr,
        };
        let yt = axis_ticks(yr.0, yr.1, log, y_target);

        // Group labels fitted to their slots.
        let slot = area.w() / ng as f64;
        let widest = self
            .groups
            .iter()
            .map(|g| text_width(g, sz.tick, false))
            .fold(1.0, f64::max);
        let gsize = (sz.tick * (0.92 * slot / widest).min(1.0)).max(sz.tick * 0.7);
        let x_ticks: Vec<TextBox> = thin_labels(
            self.groups
                .iter()
                .enumerate()
                .map(|(g, name)| {
                    let text = ellipsize(name, gsize, false, 0.92 * slot);
                    hbox(
                        &text,
                        gsize,
                        false,
                        m.px_x(g as f64 + 0.5),
                        area.y1 + th_tick / 2.0 + 3.0 * sz.s,
                        HPos::Center,
                    )
                })
                .collect(),
        );

        let mut plot = PanelPlot::empty();
        plot.grid_major.1 = grid(&yt, |v| m.px_y(v)).0;
        plot.grid_minor.1 = grid(&yt, |v| m.px_y(v)).1;
        let whisker_w = line_width(sz);
        let mut whiskers = Vec::new();
        let mut drawn = Vec::new();
        for it in &items {
            let color = palette(it.b);
            let gap = bw * 0.08;
            let (xa, xb) = (m.px_x(it.x0 + gap), m.px_x(it.x1 - gap));
            let xm = (xa + xb) / 2.0;
            let cap = (xb - xa) * 0.25;
            if log {
                let r = (4.0 * sz.s).max(2.0);
                plot.dots.push(((xm, m.px_y(it.v)), r, color));
                drawn.push(vec![(xm - r, m.px_y(it.v)), (xm + r, m.px_y(it.v))]);
            } else {
                let r = Rect::new(xa, m.px_y(it.v.max(0.0)), xb, m.px_y(it.v.min(0.0)));
                drawn.push(vec![(r.x0, r.y1), (r.x0, r.y0), (r.x1, r.y0), (r.x1, r.y1)]);
                plot.bars.push((r, color));
            }
            if let Some((lo, hi)) = it.whisker {
                let (plo, phi) = (m.px_y(clamp_lo(lo).max(yr.0)), m.px_y(hi));
                whiskers.push(vec![(xm, plo), (xm, phi)]);
                whiskers.push(vec![(xm - cap, plo), (xm + cap, plo)]);
                whiskers.push(vec![(xm - cap, phi), (xm + cap, phi)]);
            }
        }
        drawn.extend(whiskers.iter().cloned());
        plot.strokes.push(Stroke {
            color: BLACK,
            style: LineStyle::Solid,
            width: whisker_w,
            runs: whiskers,
        });
        plot.legend_keys = (0..nb).map(|b| (palette(b), LineStyle::Solid)).collect();
        plot.legend_width = Some(if log {
            (8.0 * sz.s) as u32
        } else {
            (12.0 * sz.s) as u32
        });
        let mut extra = Vec::new();
        if items.is_empty() {
            extra.push(hbox_centred(
                "no data",
                sz.label,
                false,
                (area.x0 + area.x1) / 2.0,
                (area.y0 + area.y1) / 2.0,
                HPos::Center,
            ));
        }
        let panel = PanelLayout {
            plot_area: area,
            title: None,
            y_label: y_label_boxes(&yl, ysize, left, (area.y0 + area.y1) / 2.0),
            y_ticks: y_tick_boxes(&yt, &m, x0 - 6.0 * sz.s, sz),
            x_ticks,
            x_label: None,
            legend: Some(legend),
            drawn,
        };
        Ok((
            Layout {
                canvas: Rect::new(0.0, 0.0, w, h),
                title,
                panels: vec![panel],
                extra,
            },
            vec![plot],
        ))
    }
}

impl Plot for BarChart {}

impl Draw for BarChart {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, sz: &Sizes) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        draw_planned(self, root, sz)
    }
}
