//! Grouped bar charts with optional error bars: bars rising from zero on a linear axis, or, on
//! a log axis (where a bar has no base), dots with error bars.

use anyhow::{bail, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::HPos;

use super::axes::{axis_ticks, min_max, padded_range, to_axis, usable, y_range, Ticks};
use super::draw::draw_planned;
use super::labels::{
    thin_labels, title_lines, y_label_boxes, y_label_col, y_label_lines, y_tick_boxes,
};
use super::layout::{
    ellipsize, hbox, hbox_centred, text_height, text_width, Layout, PanelLayout, Rect, TextBox,
};
use super::legend::{legend_at, legend_size, place_legend};
use super::plan::{grid, line_width, Map, PanelPlot, Planned, Stroke};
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

/// What is drawn for one bar, in axis space: its outline (bars) or its dot and whisker.
struct Item {
    /// The bar's index (its colour).
    b: usize,
    /// Left edge.
    x0: f64,
    /// Right edge.
    x1: f64,
    /// The value (axis space).
    v: f64,
    /// The error bar `(lo, hi)` (axis space; `lo` is −∞ below a log axis).
    whisker: Option<(f64, f64)>,
}

/// The geometry of a bar chart in x units (group g spans `[g, g+1)`): the bars fill the
/// `inner` share of a group.
#[derive(Clone, Copy)]
struct Slots {
    /// The share of a group the bars fill.
    inner: f64,
    /// Width of one bar.
    bw: f64,
}

impl Slots {
    /// Left edge of bar `b` in group `g`.
    fn bar_x(&self, b: usize, g: usize) -> f64 {
        g as f64 + (1.0 - self.inner) / 2.0 + b as f64 * self.bw
    }
}

/// A log floor for whiskers reaching zero or below.
fn clamp_lo(v: f64) -> f64 {
    if v.is_finite() {
        v
    } else {
        f64::NEG_INFINITY
    }
}

/// The drawn shapes of `items` in axis space, for legend placement: per item the whisker
/// line through the dot (log) or the bar's outline up to its whisker (linear).
fn outline(items: &[Item], log: bool, yr: (f64, f64)) -> Vec<Vec<(f64, f64)>> {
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
}

/// The vertical budget of a bar chart: its title, the plot area's top and height.
struct Rows {
    /// The title lines.
    title: Vec<TextBox>,
    /// Top of the plot area.
    top: f64,
    /// Height of the plot area.
    plot_h: f64,
    /// Height of a tick label.
    th_tick: f64,
}

impl Planned for BarChart {
    fn plan(&self, sz: &Sizes, width: u32, height: u32) -> Result<(Layout, Vec<PanelPlot>)> {
        self.validate()?;
        let log = self.log_y;
        let ng = self.groups.len();
        let (w, h) = (f64::from(width), f64::from(height));

        // Bar geometry in x units: group g spans [g, g+1).
        let inner = 0.8;
        let slots = Slots {
            inner,
            bw: inner / self.bars.len() as f64,
        };
        let (items, extent) = self.items(slots);
        let yr = data_range(&extent, log);
        let rows = self.rows(w, h, sz)?;
        // Group labels: one line, shrunk to their slot (at most to 70 %), then cut.
        let left = 8.0 * sz.s;
        let (yl, ysize) = y_label_lines(&self.y_label, rows.plot_h, sz);
        let label_col = y_label_col(yl.len(), ysize);
        let y_target = ((rows.plot_h / (45.0 * sz.s)) as usize).clamp(2, 10);
        let labels = self.bars.clone();
        let (lw, lh, ..) = legend_size(&labels, sz);
        let edges = |tick_col: f64, outside: bool| {
            let x0 = left + label_col + 6.0 * sz.s + tick_col + 6.0 * sz.s;
            let x1 = w - 18.0 * sz.s - if outside { lw + 8.0 * sz.s } else { 0.0 };
            (x0, x1, Rect::new(x0, rows.top, x1, rows.top + rows.plot_h))
        };
        let mut tick_col = axis_ticks(yr.0, yr.1, log, y_target).max_label_width(sz.tick);
        let mut outside = false;
        let mut yr = yr;
        for _ in 0..4 {
            let (_, _, area) = edges(tick_col, outside);
            let runs = outline(&items, log, yr);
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
        let (x0, x1, area) = edges(tick_col, outside);
        let outside_legend = || legend_at(&labels, x1 + 8.0 * sz.s, area.y0, false, sz);
        let legend = if outside {
            outside_legend()
        } else {
            let runs = outline(&items, log, yr);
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
        let x_ticks = self.group_labels(&m, rows.th_tick, sz);
        let (plot, drawn) = self.marks(&items, slots, &m, &yt, sz);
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
                title: rows.title,
                panels: vec![panel],
                extra,
            },
            vec![plot],
        ))
    }
}

/// The y range of the drawable values `extent` (axis space): the log rule of a figure's
/// panel, or on a linear axis a range that includes zero (bars rise from it), padded away
/// from it.
fn data_range(extent: &[f64], log: bool) -> (f64, f64) {
    if log {
        y_range(&mut extent.to_vec(), true)
    } else {
        // Bars rise from zero: include it, pad away from it.
        let (lo, hi) = min_max(extent.iter().copied())
            .map_or((0.0, 1.0), |(lo, hi)| (lo.min(0.0), hi.max(0.0)));
        let pad_lo = if lo < 0.0 { 0.05 } else { 0.0 };
        let pad_hi = if hi > 0.0 || lo >= 0.0 { 0.05 } else { 0.0 };
        padded_range(Some((lo, hi)), pad_lo, pad_hi)
    }
}

impl BarChart {
    /// The drawable bars (axis space), and every value the y range must show (values and
    /// whisker ends).
    fn items(&self, slots: Slots) -> (Vec<Item>, Vec<f64>) {
        let log = self.log_y;
        let mut items = Vec::new();
        let mut extent = Vec::new();
        for b in 0..self.bars.len() {
            for g in 0..self.groups.len() {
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
                    x0: slots.bar_x(b, g),
                    x1: slots.bar_x(b, g) + slots.bw,
                    v: va,
                    whisker,
                });
            }
        }
        (items, extent)
    }

    /// The vertical budget on a `w` × `h` image: the title, then the plot area down to the
    /// group labels.
    fn rows(&self, w: f64, h: f64, sz: &Sizes) -> Result<Rows> {
        let (title, title_bottom) = title_lines(&self.title, w, 8.0 * sz.s, sz);
        let top = if title.is_empty() {
            12.0 * sz.s
        } else {
            title_bottom + 10.0 * sz.s
        };
        let th_tick = text_height(sz.tick, false);
        let bottom = th_tick / 2.0 + 3.0 * sz.s + th_tick + 10.0 * sz.s;
        let plot_h = h - top - bottom;
        if plot_h < 60.0 * sz.s {
            bail!("image too small for a bar chart");
        }
        Ok(Rows {
            title,
            top,
            plot_h,
            th_tick,
        })
    }

    /// The group labels under the plot area, fitted to their slots: one line, shrunk (at
    /// most to 70 %), then cut.
    fn group_labels(&self, m: &Map, th_tick: f64, sz: &Sizes) -> Vec<TextBox> {
        let area = m.area;
        let slot = area.w() / self.groups.len() as f64;
        let widest = self
            .groups
            .iter()
            .map(|g| text_width(g, sz.tick, false))
            .fold(1.0, f64::max);
        let gsize = (sz.tick * (0.92 * slot / widest).min(1.0)).max(sz.tick * 0.7);
        thin_labels(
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
        )
    }

    /// What is drawn in the plot area, in pixels: the grid, the bars (linear) or dots (log),
    /// the whiskers, the legend keys; and every drawn segment, for the layout check.
    fn marks(
        &self,
        items: &[Item],
        slots: Slots,
        m: &Map,
        yt: &Ticks,
        sz: &Sizes,
    ) -> (PanelPlot, Vec<Vec<(f64, f64)>>) {
        let log = self.log_y;
        let bw = slots.bw;
        let yr = m.y;
        let mut plot = PanelPlot::empty();
        plot.grid_major.1 = grid(yt, |v| m.px_y(v)).0;
        plot.grid_minor.1 = grid(yt, |v| m.px_y(v)).1;
        let whisker_w = line_width(sz);
        let mut whiskers = Vec::new();
        let mut drawn = Vec::new();
        for it in items {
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
        plot.legend_keys = (0..self.bars.len())
            .map(|b| (palette(b), LineStyle::Solid))
            .collect();
        plot.legend_width = Some(if log {
            (8.0 * sz.s) as u32
        } else {
            (12.0 * sz.s) as u32
        });
        (plot, drawn)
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
