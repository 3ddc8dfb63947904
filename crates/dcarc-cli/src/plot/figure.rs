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

use super::axes::{axis_ticks, linear_ticks, min_max, padded_range, y_range, Ticks};
use super::draw::draw_planned;
use super::labels::{
    title_lines, x_tick_boxes, y_label_boxes, y_label_col, y_label_lines, y_tick_boxes,
};
use super::layout::{
    ellipsize, fit_text, hbox, hbox_centred, text_height, Layout, LegendLayout, PanelLayout, Rect,
    TextBox,
};
use super::legend::{legend_at, legend_size, place_legend};
use super::plan::{grid, line_width, Map, PanelPlot, Planned, Stroke};
use super::sealed::Draw;
use super::strokes::{prepare_series, LineStyle, Series};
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

impl Figure {
    /// The layout of this figure on a `width` × `height` image.
    pub fn layout(&self, width: u32, height: u32) -> Result<Layout> {
        self.planned_layout(width, height)
    }
}

/// A series prepared for drawing: its drawable runs, in axis space.
type Runs = Vec<Vec<(f64, f64)>>;

/// The vertical budget of a figure: the title, and where the plot areas go.
struct Rows {
    /// The title lines.
    title: Vec<TextBox>,
    /// Height of a tick label.
    th_tick: f64,
    /// Font size of the panel titles.
    cap_size: f64,
    /// Whether the figure has an x description.
    has_x_label: bool,
    /// Gap between a plot area's bottom and the top of its x tick labels.
    x_ticks_top_gap: f64,
    /// Top of each plot area.
    y0s: Vec<f64>,
    /// Height of every plot area.
    plot_h: f64,
}

/// The left and right edges of the plot areas: after the y-description column, the tick
/// column and gaps on the left; before the strip of outside legends on the right.
struct Edges {
    /// Left margin.
    left: f64,
    /// Width of the y-description column.
    label_col: f64,
    /// Image width.
    w: f64,
    /// The image's scale factor (`Sizes::s`).
    s: f64,
}

impl Edges {
    /// `(x0, x1)` with a tick column `tick_col` wide and outside legends `outside_w` wide.
    fn at(&self, tick_col: f64, outside_w: f64) -> (f64, f64) {
        let x0 = self.left + self.label_col + 6.0 * self.s + tick_col + 6.0 * self.s;
        let strip = if outside_w > 0.0 {
            outside_w + 8.0 * self.s
        } else {
            0.0
        };
        (x0, self.w - 18.0 * self.s - strip)
    }
}

/// Where the columns settled: the tick column, the outside-legend strip, and per panel the
/// y range and the legend.
struct Columns {
    /// Width of the y tick-label column.
    tick_col: f64,
    /// Width of the strip of outside legends (0: none).
    outside_w: f64,
    /// Per panel: the y range (axis space).
    ranges: Vec<(f64, f64)>,
    /// Per panel: the legend, if the panel has labelled series.
    legends: Vec<Option<LegendLayout>>,
}

/// One panel's y range and legend in a plot area: the legend inside where it fits (the range
/// stretched for it), or at `outside_x` right of the plot areas; the width it needs outside.
struct PanelFit {
    /// The y range.
    y: (f64, f64),
    /// The legend, if the panel has labelled series.
    legend: Option<LegendLayout>,
    /// The legend's width when it has to go outside.
    outside: Option<f64>,
}

impl Planned for Figure {
    fn plan(&self, sz: &Sizes, width: u32, height: u32) -> Result<(Layout, Vec<PanelPlot>)> {
        if self.panels.is_empty() {
            bail!("figure '{}' has no panels", self.title);
        }
        let (w, h) = (f64::from(width), f64::from(height));
        let prepared = self.prepare()?;
        let n = self.panels.len();
        let rows = self.rows(w, h, sz)?;
        let plot_h = rows.plot_h;
        let x_range = x_extent(&prepared);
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
        let edges = Edges {
            left: 8.0 * sz.s,
            label_col,
            w,
            s: sz.s,
        };
        let mut cols = self.fit_columns(&prepared, &rows, &edges, x_range, y_target, sz)?;

        let (x0, x1) = edges.at(cols.tick_col, cols.outside_w);
        let plot_w = x1 - x0;
        let x_ticks = x_ticks_fitted(x_range, plot_w, sz);

        let mut panels = Vec::with_capacity(n);
        let mut plots = Vec::with_capacity(n);
        let mut extra = Vec::new();
        let lw = line_width(sz);
        for (i, p) in self.panels.iter().enumerate() {
            let area = Rect::new(x0, rows.y0s[i], x1, rows.y0s[i] + plot_h);
            let m = Map {
                area,
                x: x_range,
                y: cols.ranges[i],
            };
            let yt = axis_ticks(cols.ranges[i].0, cols.ranges[i].1, p.log_y, y_target);
            let last = i + 1 == n;
            let title = panel_title(p, area, rows.cap_size, sz);
            let (yl, ysize) = &y_labels[i];
            let y_label = y_label_boxes(yl, *ysize, edges.left, (area.y0 + area.y1) / 2.0);
            let y_ticks = y_tick_boxes(&yt, &m, x0 - 6.0 * sz.s, sz);
            let (x_ticks_b, x_label) = if last {
                self.x_axis_boxes(&x_ticks, &m, &rows, plot_w, sz)
            } else {
                (Vec::new(), None)
            };
            let (strokes, keys) = panel_strokes(p, &prepared[i], &m, lw);
            if let Some(note) = no_data_note(p, &prepared[i], area, sz) {
                extra.push(note);
            }
            let drawn = strokes.iter().flat_map(|s| s.runs.clone()).collect();
            panels.push(PanelLayout {
                plot_area: area,
                title,
                y_label,
                y_ticks,
                x_ticks: x_ticks_b,
                x_label,
                legend: cols.legends[i].take(),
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
                title: rows.title,
                panels,
                extra,
            },
            plots,
        ))
    }
}

impl Figure {
    /// Every series of every panel split into drawable runs (axis space).
    fn prepare(&self) -> Result<Vec<Vec<Runs>>> {
        self.panels
            .iter()
            .map(|p| {
                p.series
                    .iter()
                    .map(|s| prepare_series(s, p.log_y))
                    .collect::<Result<Vec<_>>>()
            })
            .collect::<Result<Vec<_>>>()
    }

    /// The vertical budget on a `w` × `h` image: the title, the panel titles, the gaps and
    /// the x axis under the last panel; the rest is shared equally by the plot areas.
    fn rows(&self, w: f64, h: f64, sz: &Sizes) -> Result<Rows> {
        let n = self.panels.len();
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
        Ok(Rows {
            title,
            th_tick,
            cap_size,
            has_x_label,
            x_ticks_top_gap,
            y0s,
            plot_h,
        })
    }

    /// The tick column and the outside-legend strip, widened (at most five times) until
    /// every panel's y tick labels and outside legend fit, with the y ranges and legends of
    /// the last round.
    fn fit_columns(
        &self,
        prepared: &[Vec<Runs>],
        rows: &Rows,
        edges: &Edges,
        x_range: (f64, f64),
        y_target: usize,
        sz: &Sizes,
    ) -> Result<Columns> {
        let n = self.panels.len();
        // Per-panel y ranges (from the data, stretched for the legend below).
        let mut ranges: Vec<(f64, f64)> = vec![(0.0, 1.0); n];
        let mut tick_col = 0.0f64;
        let mut outside_w = 0.0f64;
        let mut legends: Vec<Option<LegendLayout>> = vec![None; n];
        for _ in 0..5 {
            let (x0, x1) = edges.at(tick_col, outside_w);
            if x1 - x0 < 100.0 * sz.s {
                bail!("image width too small for the figure's labels");
            }
            let mut need_outside = 0.0f64;
            let mut widest_tick = 0.0f64;
            for (i, p) in self.panels.iter().enumerate() {
                let area = Rect::new(x0, rows.y0s[i], x1, rows.y0s[i] + rows.plot_h);
                let fit = fit_panel(p, &prepared[i], area, x_range, x1 + 8.0 * sz.s, sz);
                if let Some(lw) = fit.outside {
                    need_outside = need_outside.max(lw);
                }
                legends[i] = fit.legend;
                ranges[i] = fit.y;
                let ticks = axis_ticks(fit.y.0, fit.y.1, p.log_y, y_target);
                widest_tick = widest_tick.max(ticks.max_label_width(sz.tick));
            }
            if widest_tick <= tick_col && need_outside <= outside_w {
                break;
            }
            tick_col = tick_col.max(widest_tick);
            outside_w = outside_w.max(need_outside);
        }
        Ok(Columns {
            tick_col,
            outside_w,
            ranges,
            legends,
        })
    }

    /// The x tick labels and the x description under the last panel's plot area.
    fn x_axis_boxes(
        &self,
        x_ticks: &Ticks,
        m: &Map,
        rows: &Rows,
        plot_w: f64,
        sz: &Sizes,
    ) -> (Vec<TextBox>, Option<TextBox>) {
        let area = m.area;
        let xt = x_tick_boxes(x_ticks, m, area.y1 + rows.x_ticks_top_gap, sz);
        let xl = rows.has_x_label.then(|| {
            let text = ellipsize(&self.x_label, sz.label, false, plot_w);
            hbox(
                &text,
                sz.label,
                false,
                (area.x0 + area.x1) / 2.0,
                area.y1 + rows.x_ticks_top_gap + rows.th_tick + 5.0 * sz.s,
                HPos::Center,
            )
        });
        (xt, xl)
    }
}

/// The shared x range: the data's extent, no padding.
fn x_extent(prepared: &[Vec<Runs>]) -> (f64, f64) {
    padded_range(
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
    )
}

/// The y range of panel `p` (runs `runs`) in `area`, with its legend placed inside
/// ([`place_legend`], which may stretch the range) or at `outside_x` beside the plot areas.
fn fit_panel(
    p: &Panel,
    runs: &[Runs],
    area: Rect,
    x_range: (f64, f64),
    outside_x: f64,
    sz: &Sizes,
) -> PanelFit {
    let inset = 6.0 * sz.s;
    let mut yr = y_range(
        &mut runs
            .iter()
            .flatten()
            .flatten()
            .map(|&(_, y)| y)
            .collect::<Vec<_>>(),
        p.log_y,
    );
    let labels: Vec<String> = p
        .series
        .iter()
        .filter(|s| !s.label.is_empty())
        .map(|s| s.label.clone())
        .collect();
    let mut legend = None;
    let mut outside = None;
    if !labels.is_empty() {
        let (lw, lh, ..) = legend_size(&labels, sz);
        let refs: Vec<&[(f64, f64)]> = runs.iter().flatten().map(Vec::as_slice).collect();
        match place_legend(&refs, area, x_range, yr, (lw, lh), inset) {
            Some((r, new)) => {
                yr = new;
                legend = Some(legend_at(&labels, r.x0, r.y0, true, sz));
            }
            None => {
                outside = Some(lw);
                legend = Some(legend_at(&labels, outside_x, area.y0, false, sz));
            }
        }
    }
    PanelFit {
        y: yr,
        legend,
        outside,
    }
}

/// The x ticks for a plot `plot_w` wide: fewer while their labels would crowd.
fn x_ticks_fitted(x_range: (f64, f64), plot_w: f64, sz: &Sizes) -> Ticks {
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
    x_ticks
}

/// A panel's title, on one line fitted to the plot area's width, above it.
fn panel_title(p: &Panel, area: Rect, cap_size: f64, sz: &Sizes) -> Option<TextBox> {
    (!p.title.trim().is_empty()).then(|| {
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
    })
}

/// The strokes of a panel's series in pixels (dashed and dotted lines one pixel wider), and
/// the legend keys of the labelled ones.
fn panel_strokes(
    p: &Panel,
    runs: &[Runs],
    m: &Map,
    lw: u32,
) -> (Vec<Stroke>, Vec<(RGBColor, LineStyle)>) {
    let mut strokes = Vec::new();
    let mut keys = Vec::new();
    for (s, runs) in p.series.iter().zip(runs) {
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
    (strokes, keys)
}

/// The note in the middle of a panel with nothing to draw.
fn no_data_note(p: &Panel, runs: &[Runs], area: Rect, sz: &Sizes) -> Option<TextBox> {
    if !runs.iter().all(Vec::is_empty) {
        return None;
    }
    let text = if p.log_y && p.series.iter().any(|s| !s.y.is_empty()) {
        "no positive finite data"
    } else {
        "no data"
    };
    Some(hbox_centred(
        text,
        sz.label,
        false,
        (area.x0 + area.x1) / 2.0,
        (area.y0 + area.y1) / 2.0,
        HPos::Center,
    ))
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
