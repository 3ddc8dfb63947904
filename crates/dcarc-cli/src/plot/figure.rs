//! Figures of vertically stacked time-series panels sharing the x axis: their layout
//! ([`Figure::layout`]) and drawing it.
//!
//! The layout is computed first, in pixels, and drawing only follows it, so what
//! [`super::Layout::problems`] checks is what is drawn. Per panel: the y range (linear: the data
//! padded by 5 %; log: the data's decades, clipped below at the 2 % quantile and at most six
//! decades under the maximum, so a dip to 1e-300 or a zero crossing does not squash the rest);
//! the ticks; the y description fitted to the plot height (shrunk, wrapped into two lines, cut);
//! the series in pixels, decimated to at most four points per pixel column; the legend in the
//! corner where it hides the fewest drawn points — when every corner hides some, the y range is
//! stretched to free the top or bottom corner that needs the least stretch, and when that would
//! squash the data, the legend goes right of the plot areas.

use anyhow::{bail, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::HPos;

use super::axes::{axis_ticks, linear_ticks, min_max, padded_range, Ticks};
use super::layout::{
    fit_text, hbox, hbox_centred, polyline_hit_count, text_height, text_width, vbox, Layout,
    LegendLayout, PanelLayout, Rect, TextBox,
};
use super::sealed::Draw;
use super::strokes::{decimate_per_pixel, prepare_series, stroke_path, LineStyle, Series};
use super::style::{palette, Sizes};
use super::Plot;

/// One sub-plot of a [`Figure`], with its own y axis and legend.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Panel {
    /// Title drawn above the panel (may be empty).
    pub title: String,
    /// Label of the y axis.
    pub y_label: String,
    /// Lines drawn in the panel, in order (the last on top).
    pub series: Vec<Series>,
    /// Logarithmic (base 10) y axis.
    pub log_y: bool,
}

/// A figure of vertically stacked [`Panel`]s sharing the x axis.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Figure {
    /// Title drawn at the top of the image (may be empty).
    pub title: String,
    /// Label of the shared x axis (drawn under the bottom panel).
    pub x_label: String,
    /// Panels, top to bottom; at least one is required.
    pub panels: Vec<Panel>,
}

/// A line to draw, in pixels.
#[derive(Debug, Clone)]
pub(super) struct Stroke {
    pub(super) color: RGBColor,
    pub(super) style: LineStyle,
    pub(super) width: u32,
    pub(super) runs: Vec<Vec<(f64, f64)>>,
}

/// What drawing one panel needs beyond its [`PanelLayout`].
#[derive(Debug, Clone)]
pub(super) struct PanelPlot {
    /// Pixel positions of the bold (labelled) grid lines, x then y.
    pub(super) grid_major: (Vec<f64>, Vec<f64>),
    /// Pixel positions of the light grid lines.
    pub(super) grid_minor: (Vec<f64>, Vec<f64>),
    /// Lines, in drawing order.
    pub(super) strokes: Vec<Stroke>,
    /// Legend entries' colour and style (aligned with the legend's entries).
    pub(super) legend_keys: Vec<(RGBColor, LineStyle)>,
    /// Filled rectangles (bars) and their colour.
    pub(super) bars: Vec<(Rect, RGBColor)>,
    /// Filled dots (centre, radius, colour).
    pub(super) dots: Vec<((f64, f64), f64, RGBColor)>,
    /// Width of the legend's line samples, if not that of the lines (bars: a thick swatch).
    pub(super) legend_width: Option<u32>,
}

impl PanelPlot {
    /// A panel with nothing drawn yet.
    pub(super) fn empty() -> Self {
        PanelPlot {
            grid_major: (vec![], vec![]),
            grid_minor: (vec![], vec![]),
            strokes: vec![],
            legend_keys: vec![],
            bars: vec![],
            dots: vec![],
            legend_width: None,
        }
    }
}

/// Maps axis coordinates into a plot area.
#[derive(Debug, Clone, Copy)]
pub(super) struct Map {
    pub(super) area: Rect,
    pub(super) x: (f64, f64),
    pub(super) y: (f64, f64),
}

impl Map {
    /// Pixel x of axis value `x` (clamped to the area).
    pub(super) fn px_x(&self, x: f64) -> f64 {
        let f = (x - self.x.0) / (self.x.1 - self.x.0);
        (self.area.x0 + f * self.area.w()).clamp(self.area.x0, self.area.x1)
    }

    /// Pixel y of axis value `y` (clamped to the area: values off the axis sit on its edge).
    pub(super) fn px_y(&self, y: f64) -> f64 {
        let f = (y - self.y.0) / (self.y.1 - self.y.0);
        let v = self.area.y1 - f * self.area.h();
        if v.is_finite() {
            v.clamp(self.area.y0, self.area.y1)
        } else {
            self.area.y1
        }
    }

    /// A run of axis points in pixels, at most four points per pixel column.
    pub(super) fn run(&self, run: &[(f64, f64)]) -> Vec<(f64, f64)> {
        let px: Vec<(f64, f64)> = run
            .iter()
            .map(|&(x, y)| (self.px_x(x), self.px_y(y)))
            .collect();
        decimate_per_pixel(&px)
    }
}

/// The y range of a panel from its drawable values (axis space).
pub(super) fn y_range(values: &mut [f64], log: bool) -> (f64, f64) {
    if values.is_empty() {
        return if log { (-1.0, 1.0) } else { (0.0, 1.0) };
    }
    if !log {
        return padded_range(min_max(values.iter().copied()), 0.05, 0.05);
    }
    values.sort_by(f64::total_cmp);
    let hi = values[values.len() - 1];
    let q = values[values.len() / 50];
    let lo = values[0].max(q - 0.25).max(hi - 6.0);
    let (lo, hi) = if hi - lo < 0.3 {
        let c = (hi + lo) / 2.0;
        (c - 0.15, c + 0.15)
    } else {
        (lo, hi)
    };
    let pad = (hi - lo) * 0.04;
    (lo - pad, hi + pad)
}

/// Sizes of a legend: `(width, height, line height, sample length, padding)`.
pub(super) fn legend_size(labels: &[String], sz: &Sizes) -> (f64, f64, f64, f64, f64) {
    let pad = 6.0 * sz.s;
    let line_h = text_height(sz.legend, false) * 1.15;
    let sample = 26.0 * sz.s;
    let text_w = labels
        .iter()
        .map(|l| text_width(l, sz.legend, false))
        .fold(0.0, f64::max);
    (
        text_w + sample + 3.0 * pad,
        labels.len() as f64 * line_h + 2.0 * pad - (line_h - text_height(sz.legend, false)),
        line_h,
        sample,
        pad,
    )
}

/// A legend laid out with its top-left corner at `(x0, y0)`.
pub(super) fn legend_at(
    labels: &[String],
    x0: f64,
    y0: f64,
    inside: bool,
    sz: &Sizes,
) -> LegendLayout {
    let (w, h, line_h, sample, pad) = legend_size(labels, sz);
    let th = text_height(sz.legend, false);
    let mut entries = Vec::new();
    let mut samples = Vec::new();
    for (i, l) in labels.iter().enumerate() {
        let cy = y0 + pad + i as f64 * line_h + th / 2.0;
        samples.push((x0 + pad, x0 + pad + sample, cy));
        entries.push(hbox_centred(
            l,
            sz.legend,
            false,
            x0 + 2.0 * pad + sample,
            cy,
            HPos::Left,
        ));
    }
    LegendLayout {
        rect: Rect::new(x0, y0, x0 + w, y0 + h),
        entries,
        inside,
        samples,
    }
}

/// Where a legend of `size` goes in `area`: the corner (or mid-height side) whose box meets the
/// fewest drawn segments (preferring upper right, upper left, lower right, lower left, middle
/// right, middle left on ties), or, when every one
/// meets some, the top or bottom corner freed by the smallest stretch of the y range (stretching
/// so that the data keep at least 55 % of the height). `runs` are the axis-space runs; returns
/// the legend's box and the y range, or `None` when no corner can be freed.
pub(super) fn place_legend(
    runs: &[&[(f64, f64)]],
    area: Rect,
    x: (f64, f64),
    y: (f64, f64),
    (w, h): (f64, f64),
    inset: f64,
) -> Option<(Rect, (f64, f64))> {
    if w + 2.0 * inset > area.w() || h + 2.0 * inset > area.h() {
        return None;
    }
    let corners = |a: Rect| {
        let ym = (a.y0 + a.y1 - h) / 2.0;
        [
            Rect::new(
                a.x1 - inset - w,
                a.y0 + inset,
                a.x1 - inset,
                a.y0 + inset + h,
            ),
            Rect::new(
                a.x0 + inset,
                a.y0 + inset,
                a.x0 + inset + w,
                a.y0 + inset + h,
            ),
            Rect::new(
                a.x1 - inset - w,
                a.y1 - inset - h,
                a.x1 - inset,
                a.y1 - inset,
            ),
            Rect::new(
                a.x0 + inset,
                a.y1 - inset - h,
                a.x0 + inset + w,
                a.y1 - inset,
            ),
            // Mid-height on either side: free when the data leave a band empty.
            Rect::new(a.x1 - inset - w, ym, a.x1 - inset, ym + h),
            Rect::new(a.x0 + inset, ym, a.x0 + inset + w, ym + h),
        ]
    };
    let hits = |y: (f64, f64), r: &Rect| -> usize {
        let m = Map { area, x, y };
        runs.iter()
            .map(|run| polyline_hit_count(&m.run(run), &r.grown(2.0)))
            .sum()
    };
    let boxes = corners(area);
    let counts: Vec<usize> = boxes.iter().map(|r| hits(y, r)).collect();
    let best = (0..boxes.len()).min_by_key(|&i| counts[i]).unwrap_or(0);
    if counts[best] == 0 {
        return Some((boxes[best], y));
    }
    // Stretch the range: the data under a top (bottom) corner's columns must end below (above)
    // the legend, with a little air.
    let f = (h + 2.0 * inset + 4.0) / area.h();
    if f > 0.45 {
        return None;
    }
    let mut options: Vec<(f64, Rect, (f64, f64))> = Vec::new();
    let m0 = Map { area, x, y };
    for (i, r) in boxes.iter().take(4).enumerate() {
        let top = i < 2;
        let cols = |px: f64| px >= r.x0 - 3.0 && px <= r.x1 + 3.0;
        let ys = runs
            .iter()
            .flat_map(|run| run.iter())
            .filter(|&&(xv, _)| cols(m0.px_x(xv)))
            .map(|&(_, yv)| yv);
        let new = if top {
            let peak = ys.fold(f64::NEG_INFINITY, f64::max);
            if !peak.is_finite() {
                continue;
            }
            (y.0, ((peak - f * y.0) / (1.0 - f)).max(y.1))
        } else {
            let low = ys.fold(f64::INFINITY, f64::min);
            if !low.is_finite() {
                continue;
            }
            (((low - f * y.1) / (1.0 - f)).min(y.0), y.1)
        };
        let span = new.1 - new.0;
        let new = if top {
            (new.0, new.1 + span * 0.01)
        } else {
            (new.0 - span * 0.01, new.1)
        };
        if hits(new, r) == 0 {
            options.push(((new.1 - new.0) - (y.1 - y.0), *r, new));
        }
    }
    options
        .into_iter()
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, r, y)| (r, y))
}

/// Drops the tick labels that would overlap the previous kept one.
pub(super) fn thin_labels(boxes: Vec<TextBox>) -> Vec<TextBox> {
    let mut out: Vec<TextBox> = Vec::new();
    for b in boxes {
        if out
            .last()
            .is_some_and(|p| p.rect.grown(2.0).overlaps(&b.rect))
        {
            continue;
        }
        out.push(b);
    }
    out
}

/// The title lines of an image `w` pixels wide, from `top`; returns them and their bottom.
pub(super) fn title_lines(title: &str, w: f64, top: f64, sz: &Sizes) -> (Vec<TextBox>, f64) {
    let margin = 12.0 * sz.s;
    let (lines, size) = fit_text(title, sz.title, sz.title * 0.75, true, w - 2.0 * margin, 2);
    let lh = text_height(size, true) * 1.1;
    let boxes: Vec<TextBox> = lines
        .iter()
        .enumerate()
        .map(|(i, l)| hbox(l, size, true, w / 2.0, top + i as f64 * lh, HPos::Center))
        .collect();
    let bottom = boxes.last().map_or(top, |b| b.rect.y1);
    (boxes, bottom)
}

/// The y description of a panel, fitted to `length` pixels, as rotated lines in a column
/// starting at `x0`; `None` for the line sizes if it is empty.
pub(super) fn y_label_lines(text: &str, length: f64, sz: &Sizes) -> (Vec<String>, f64) {
    fit_text(text, sz.label, sz.label * 0.8, false, length, 2)
}

/// Width of the y-description column for lines at `size`.
pub(super) fn y_label_col(lines: usize, size: f64) -> f64 {
    lines as f64 * text_height(size, false) * 1.05
}

/// Rotated boxes for `lines`, in a column starting at `x0`, centred on `cy`.
pub(super) fn y_label_boxes(lines: &[String], size: f64, x0: f64, cy: f64) -> Vec<TextBox> {
    let lh = text_height(size, false) * 1.05;
    lines
        .iter()
        .enumerate()
        .map(|(i, l)| vbox(l, size, x0 + (i as f64 + 0.5) * lh, cy))
        .collect()
}

/// The y tick labels of a panel, right-aligned at `x`.
pub(super) fn y_tick_boxes(ticks: &Ticks, m: &Map, x: f64, sz: &Sizes) -> Vec<TextBox> {
    let mut b: Vec<TextBox> = ticks
        .major
        .iter()
        .map(|t| hbox_centred(&t.label, sz.tick, false, x, m.px_y(t.pos), HPos::Right))
        .collect();
    // Bottom to top, so that thinning keeps the lowest label.
    b.sort_by(|p, q| q.rect.y0.total_cmp(&p.rect.y0));
    thin_labels(b)
}

/// The x tick labels under a plot area, their tops at `top`.
pub(super) fn x_tick_boxes(ticks: &Ticks, m: &Map, top: f64, sz: &Sizes) -> Vec<TextBox> {
    thin_labels(
        ticks
            .major
            .iter()
            .map(|t| hbox(&t.label, sz.tick, false, m.px_x(t.pos), top, HPos::Center))
            .collect(),
    )
}

/// Grid positions of ticks in pixels.
pub(super) fn grid(ticks: &Ticks, f: impl Fn(f64) -> f64) -> (Vec<f64>, Vec<f64>) {
    (
        ticks.major.iter().map(|t| f(t.pos)).collect(),
        ticks.minor.iter().map(|&p| f(p)).collect(),
    )
}

/// Line width of data lines at this scale (about 1.5 px at 1200 px wide, drawn crisp).
pub(super) fn line_width(sz: &Sizes) -> u32 {
    (1.2 * sz.s).round().max(1.0) as u32
}

/// A plot whose every box is planned before it is drawn (the run figure,
/// the bar charts): its layout, and its drawing, come from one plan.
pub(super) trait Planned {
    /// The layout and what drawing it needs.
    fn plan(&self, sz: &Sizes, width: u32, height: u32) -> Result<(Layout, Vec<PanelPlot>)>;

    /// The layout on a `width` × `height` image.
    fn planned_layout(&self, width: u32, height: u32) -> Result<Layout> {
        super::style::ensure_fonts()?;
        super::check_dims(width, height)?;
        Ok(self.plan(&Sizes::new(width, height), width, height)?.0)
    }
}

/// Draws a [`Planned`] plot on `root`, exactly as planned.
pub(super) fn draw_planned<DB: DrawingBackend>(
    p: &impl Planned,
    root: &DrawingArea<DB, Shift>,
    sz: &Sizes,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let (w, h) = root.dim_in_pixel();
    let (layout, plots) = p.plan(sz, w, h)?;
    draw_layout(root, &layout, &plots, sz)
}

impl Figure {
    /// The layout of this figure on a `width` × `height` image.
    pub fn layout(&self, width: u32, height: u32) -> Result<Layout> {
        self.planned_layout(width, height)
    }
}

impl Planned for Figure {
    fn plan(&self, sz: &Sizes, width: u32, height: u32) -> Result<(Layout, Vec<PanelPlot>)> {
        if self.panels.is_empty() {
            bail!("figure '{}' has no panels", self.title);
        }
        let (w, h) = (f64::from(width), f64::from(height));
        let prepared = self
            .panels
            .iter()
            .map(|p| {
                p.series
                    .iter()
                    .map(|s| prepare_series(s, p.log_y))
                    .collect::<Result<Vec<_>>>()
            })
            .collect::<Result<Vec<_>>>()?;
        let n = self.panels.len();

        // Vertical budget.
        let (title, title_bottom) = title_lines(&self.title, w, 8.0 * sz.s, sz);
        let top = if title.is_empty() {
            10.0 * sz.s
        } else {
            title_bottom + 10.0 * sz.s
        };
        let th_tick = text_height(sz.tick, false);
        let th_label = text_height(sz.label, false);
        let cap_size = sz.label * 0.95;
        let cap_h = text_height(cap_size, true) + 6.0 * sz.s;
        let has_x_label = !self.x_label.trim().is_empty();
        let x_ticks_top_gap = th_tick / 2.0 + 3.0 * sz.s;
        let bottom = x_ticks_top_gap
            + th_tick
            + if has_x_label {
                5.0 * sz.s + th_label
            } else {
                0.0
            }
            + 8.0 * sz.s;
        let gap = (th_tick * 0.6 + 6.0 * sz.s).max(10.0 * sz.s);
        let caps: Vec<f64> = self
            .panels
            .iter()
            .map(|p| {
                if p.title.trim().is_empty() {
                    0.0
                } else {
                    cap_h
                }
            })
            .collect();
        let plot_h =
            (h - top - bottom - caps.iter().sum::<f64>() - (n as f64 - 1.0) * gap) / n as f64;
        if plot_h < 50.0 * sz.s {
            bail!(
                "image height too small for {n} panels (each would get {:.0} px of plot height)",
                plot_h.max(0.0)
            );
        }
        let mut y0s = Vec::with_capacity(n);
        let mut y = top;
        for c in &caps {
            y += c;
            y0s.push(y);
            y += plot_h + gap;
        }

        // Shared x range: data extent, no padding.
        let x_range = padded_range(
            min_max(
                prepared
                    .iter()
                    .flatten()
                    .flatten()
                    .flatten()
                    .map(|&(t, _)| t),
            ),
            0.0,
            0.0,
        );
        // Per-panel y ranges (from the data, stretched for the legend below).
        let mut ranges: Vec<(f64, f64)> = vec![(0.0, 1.0); n];
        let y_target = ((plot_h / (45.0 * sz.s)) as usize).clamp(2, 8);

        // y descriptions fitted to the plot height.
        let y_labels: Vec<(Vec<String>, f64)> = self
            .panels
            .iter()
            .map(|p| y_label_lines(&p.y_label, plot_h, sz))
            .collect();
        let label_col = y_labels
            .iter()
            .map(|(l, s)| y_label_col(l.len(), *s))
            .fold(0.0, f64::max);

        let labels_of = |p: &Panel| -> Vec<String> {
            p.series
                .iter()
                .filter(|s| !s.label.is_empty())
                .map(|s| s.label.clone())
                .collect()
        };
        let left = 8.0 * sz.s;
        let inset = 6.0 * sz.s;
        let mut tick_col = 0.0f64;
        let mut outside_w = 0.0f64;
        let mut legends: Vec<Option<LegendLayout>> = vec![None; n];
        // The plot areas' left and right edges, from the tick column and the
        // strip of outside legends found so far.
        let edges = |tick_col: f64, outside_w: f64| {
            let x0 = left + label_col + 6.0 * sz.s + tick_col + 6.0 * sz.s;
            let strip = if outside_w > 0.0 {
                outside_w + 8.0 * sz.s
            } else {
                0.0
            };
            (x0, w - 18.0 * sz.s - strip)
        };
        for _ in 0..5 {
            let (x0, x1) = edges(tick_col, outside_w);
            if x1 - x0 < 100.0 * sz.s {
                bail!("image width too small for the figure's labels");
            }
            let mut need_outside = 0.0f64;
            let mut widest_tick = 0.0f64;
            for (i, p) in self.panels.iter().enumerate() {
                let area = Rect::new(x0, y0s[i], x1, y0s[i] + plot_h);
                let mut yr = y_range(
                    &mut prepared[i]
                        .iter()
                        .flatten()
                        .flatten()
                        .map(|&(_, y)| y)
                        .collect::<Vec<_>>(),
                    p.log_y,
                );
                let labels = labels_of(p);
                legends[i] = None;
                if !labels.is_empty() {
                    let (lw, lh, ..) = legend_size(&labels, sz);
                    let runs: Vec<&[(f64, f64)]> =
                        prepared[i].iter().flatten().map(Vec::as_slice).collect();
                    match place_legend(&runs, area, x_range, yr, (lw, lh), inset) {
                        Some((r, new)) => {
                            yr = new;
                            legends[i] = Some(legend_at(&labels, r.x0, r.y0, true, sz));
                        }
                        None => {
                            need_outside = need_outside.max(lw);
                            legends[i] =
                                Some(legend_at(&labels, x1 + 8.0 * sz.s, area.y0, false, sz));
                        }
                    }
                }
                ranges[i] = yr;
                let ticks = axis_ticks(yr.0, yr.1, p.log_y, y_target);
                widest_tick = widest_tick.max(ticks.max_label_width(sz.tick));
            }
            if widest_tick <= tick_col && need_outside <= outside_w {
                break;
            }
            tick_col = tick_col.max(widest_tick);
            outside_w = outside_w.max(need_outside);
        }

        let (x0, x1) = edges(tick_col, outside_w);
        let plot_w = x1 - x0;
        let mut x_target = ((plot_w / (110.0 * sz.s)) as usize).clamp(2, 12);
        let mut x_ticks = linear_ticks(x_range.0, x_range.1, x_target);
        // Fewer x ticks while their labels would crowd.
        while x_target > 2 {
            let widest = x_ticks.max_label_width(sz.tick);
            let n_ticks = x_ticks.major.len().max(2) as f64;
            if plot_w / (n_ticks - 1.0) >= widest + 16.0 * sz.s {
                break;
            }
            x_target -= 1;
            x_ticks = linear_ticks(x_range.0, x_range.1, x_target);
        }

        let mut panels = Vec::with_capacity(n);
        let mut plots = Vec::with_capacity(n);
        let mut extra = Vec::new();
        let lw = line_width(sz);
        for (i, p) in self.panels.iter().enumerate() {
            let area = Rect::new(x0, y0s[i], x1, y0s[i] + plot_h);
            let m = Map {
                area,
                x: x_range,
                y: ranges[i],
            };
            let yt = axis_ticks(ranges[i].0, ranges[i].1, p.log_y, y_target);
            let last = i + 1 == n;
            let title = (!p.title.trim().is_empty()).then(|| {
                let (lines, size) = fit_text(&p.title, cap_size, cap_size * 0.8, true, area.w(), 1);
                let text = lines.into_iter().next().unwrap_or_default();
                hbox(
                    &text,
                    size,
                    true,
                    (area.x0 + area.x1) / 2.0,
                    area.y0 - 4.0 * sz.s - text_height(size, true),
                    HPos::Center,
                )
            });
            let (yl, ysize) = &y_labels[i];
            let y_label = y_label_boxes(yl, *ysize, left, (area.y0 + area.y1) / 2.0);
            let y_ticks = y_tick_boxes(&yt, &m, x0 - 6.0 * sz.s, sz);
            let (x_ticks_b, x_label) = if last {
                let xt = x_tick_boxes(&x_ticks, &m, area.y1 + x_ticks_top_gap, sz);
                let xl = has_x_label.then(|| {
                    let text = super::layout::ellipsize(&self.x_label, sz.label, false, plot_w);
                    hbox(
                        &text,
                        sz.label,
                        false,
                        (area.x0 + area.x1) / 2.0,
                        area.y1 + x_ticks_top_gap + th_tick + 5.0 * sz.s,
                        HPos::Center,
                    )
                });
                (xt, xl)
            } else {
                (Vec::new(), None)
            };
            let mut strokes = Vec::new();
            let mut keys = Vec::new();
            for (s, runs) in p.series.iter().zip(&prepared[i]) {
                let width = match s.style {
                    LineStyle::Solid | LineStyle::Steps => lw,
                    LineStyle::Dashed | LineStyle::Dotted => lw + 1,
                };
                let color = palette(s.color);
                strokes.push(Stroke {
                    color,
                    style: s.style,
                    width,
                    runs: runs.iter().map(|r| m.run(r)).collect(),
                });
                if !s.label.is_empty() {
                    keys.push((color, s.style));
                }
            }
            if prepared[i].iter().all(Vec::is_empty) {
                let text = if p.log_y && p.series.iter().any(|s| !s.y.is_empty()) {
                    "no positive finite data"
                } else {
                    "no data"
                };
                extra.push(hbox_centred(
                    text,
                    sz.label,
                    false,
                    (area.x0 + area.x1) / 2.0,
                    (area.y0 + area.y1) / 2.0,
                    HPos::Center,
                ));
            }
            let drawn = strokes.iter().flat_map(|s| s.runs.clone()).collect();
            panels.push(PanelLayout {
                plot_area: area,
                title,
                y_label,
                y_ticks,
                x_ticks: x_ticks_b,
                x_label,
                legend: legends[i].take(),
                drawn,
            });
            plots.push(PanelPlot {
                grid_major: (grid(&x_ticks, |v| m.px_x(v)).0, grid(&yt, |v| m.px_y(v)).0),
                grid_minor: (grid(&x_ticks, |v| m.px_x(v)).1, grid(&yt, |v| m.px_y(v)).1),
                strokes,
                legend_keys: keys,
                ..PanelPlot::empty()
            });
        }
        Ok((
            Layout {
                canvas: Rect::new(0.0, 0.0, w, h),
                title,
                panels,
                extra,
            },
            plots,
        ))
    }
}

impl Plot for Figure {}

impl Draw for Figure {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, sz: &Sizes) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        draw_planned(self, root, sz)
    }
}

/// Draws a text box.
pub(super) fn draw_text<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    t: &TextBox,
    color: RGBColor,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let style = TextStyle::from(t.spec.font())
        .color(&color)
        .pos(t.spec.pos());
    root.draw(&Text::new(t.text.as_str(), t.spec.at, style))?;
    Ok(())
}

/// A pixel polyline as integer backend coordinates.
fn ipath(pts: &[(f64, f64)]) -> Vec<(i32, i32)> {
    pts.iter()
        .map(|&(x, y)| (x.round() as i32, y.round() as i32))
        .collect()
}

/// Draws a laid-out chart: grid, bars, lines, dots, frame, legends, then every text.
pub(super) fn draw_layout<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    layout: &Layout,
    plots: &[PanelPlot],
    sz: &Sizes,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let major = BLACK.mix(0.16).stroke_width(1);
    let minor = BLACK.mix(0.06).stroke_width(1);
    for (p, d) in layout.panels.iter().zip(plots) {
        let a = p.plot_area;
        let (ax0, ay0, ax1, ay1) = (
            a.x0.round() as i32,
            a.y0.round() as i32,
            a.x1.round() as i32,
            a.y1.round() as i32,
        );
        for (xs, ys, style) in [
            (&d.grid_minor.0, &d.grid_minor.1, minor),
            (&d.grid_major.0, &d.grid_major.1, major),
        ] {
            for &x in xs {
                let x = x.round() as i32;
                root.draw(&PathElement::new(vec![(x, ay0), (x, ay1)], style))?;
            }
            for &y in ys {
                let y = y.round() as i32;
                root.draw(&PathElement::new(vec![(ax0, y), (ax1, y)], style))?;
            }
        }
        for (r, c) in &d.bars {
            root.draw(&Rectangle::new(
                [
                    (r.x0.round() as i32, r.y0.round() as i32),
                    (r.x1.round() as i32, r.y1.round() as i32),
                ],
                c.filled(),
            ))?;
        }
        for s in &d.strokes {
            let style = s.color.stroke_width(s.width);
            let dash = s.style.dash(s.width, sz);
            for run in &s.runs {
                if let [single] = run.as_slice() {
                    let c = (single.0.round() as i32, single.1.round() as i32);
                    root.draw(&Circle::new(c, s.width + 1, s.color.filled()))?;
                } else {
                    stroke_path(root, &ipath(run), style, dash)?;
                }
            }
        }
        for &(c, r, color) in &d.dots {
            root.draw(&Circle::new(
                (c.0.round() as i32, c.1.round() as i32),
                r.round().max(1.0) as u32,
                color.filled(),
            ))?;
        }
        root.draw(&Rectangle::new(
            [(ax0, ay0), (ax1, ay1)],
            BLACK.mix(0.55).stroke_width(1),
        ))?;
        if let Some(l) = &p.legend {
            let r = l.rect;
            let ri = [
                (r.x0.round() as i32, r.y0.round() as i32),
                (r.x1.round() as i32, r.y1.round() as i32),
            ];
            root.draw(&Rectangle::new(ri, WHITE.mix(0.9).filled()))?;
            root.draw(&Rectangle::new(ri, BLACK.mix(0.35).stroke_width(1)))?;
            for ((x0, x1, y), (color, style)) in l.samples.iter().zip(&d.legend_keys) {
                let width = d.legend_width.unwrap_or(line_width(sz) + 1);
                let pts = if *style == LineStyle::Steps {
                    let xm = (x0 + x1) / 2.0;
                    let d = 4.0 * sz.s;
                    vec![(*x0, y + d), (xm, y + d), (xm, y - d), (*x1, y - d)]
                } else {
                    vec![(*x0, *y), (*x1, *y)]
                };
                stroke_path(
                    root,
                    &ipath(&pts),
                    color.stroke_width(width),
                    style.dash(width, sz),
                )?;
            }
            for t in &l.entries {
                draw_text(root, t, BLACK)?;
            }
        }
        for t in p.texts() {
            draw_text(root, t, BLACK)?;
        }
    }
    for t in &layout.title {
        draw_text(root, t, BLACK)?;
    }
    for t in &layout.extra {
        draw_text(root, t, RGBColor(110, 110, 110))?;
    }
    Ok(())
}
