//! Figures of vertically stacked time-series panels sharing the x axis, and drawing one panel.

use anyhow::{bail, Result};
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;

use super::axes::{axis_ticks, linear_ticks, min_max, padded_range, styled_mesh, Ticks};
use super::legend::{draw_legend, legend_fraction, make_room_for_legend, place_legend, runs_hit};
use super::sealed::Draw;
use super::strokes::{prepare_series, stroke_path, Series};
use super::style::{bold_font, draw_note, palette, titled, Frame, Sizes};
use super::Plot;

/// One sub-plot of a [`Figure`], with its own y axis and legend.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Panel {
    /// Title drawn above the panel (may be empty).
    pub title: String,
    /// Label of the y axis.
    pub y_label: String,
    /// Lines drawn in the panel.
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

/// A panel's series, ready to draw.
struct PreparedPanel<'a> {
    panel: &'a Panel,
    series: Vec<Vec<Vec<(f64, f64)>>>,
}

impl PreparedPanel<'_> {
    /// All drawable points of the panel, in axis space.
    fn points(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.series.iter().flatten().flatten().copied()
    }
}

impl Plot for Figure {}

impl Draw for Figure {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, sz: &Sizes) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        if self.panels.is_empty() {
            bail!("figure '{}' has no panels", self.title);
        }
        let prepared = self
            .panels
            .iter()
            .map(|p| {
                let series = p
                    .series
                    .iter()
                    .map(|s| prepare_series(s, p.log_y))
                    .collect::<Result<Vec<_>>>()?;
                Ok(PreparedPanel { panel: p, series })
            })
            .collect::<Result<Vec<_>>>()?;

        let area = titled(root, &self.title, sz)?;
        let (aw, ah) = area.dim_in_pixel();
        let n = prepared.len() as i32;
        let x_area = sz.px(if self.x_label.trim().is_empty() {
            34.0
        } else {
            56.0
        });
        let panel_min = sz.px(70.0)
            + if prepared.iter().any(|p| !p.panel.title.is_empty()) {
                sz.px(24.0)
            } else {
                0
            };
        let avail = ah as i32 - x_area;
        if avail < n * panel_min {
            bail!(
                "image height too small for {n} panels (need at least {} px of plot height)",
                n * panel_min
            );
        }
        let panel_h = avail / n;

        // Shared x range: data extent, no padding.
        let x_range = padded_range(
            min_max(prepared.iter().flat_map(|p| p.points().map(|(t, _)| t))),
            0.0,
            0.0,
        );

        // Common y-label area width so that the plot areas line up.
        let right_margin = sz.px(18.0);
        let y_ticks_target = ((panel_h as f64 / (45.0 * sz.s)) as usize).clamp(2, 8);
        let tick_w = prepared
            .iter()
            .map(|p| {
                let (lo, hi) = padded_range(min_max(p.points().map(|(_, y)| y)), 0.05, 0.05);
                axis_ticks(lo, hi, p.panel.log_y, y_ticks_target).max_label_width(sz.tick)
            })
            .fold(0.0, f64::max);
        let y_area = sz.y_label_area(tick_w);
        let plot_w = (aw as i32 - y_area - right_margin).max(1);
        let x_ticks = linear_ticks(
            x_range.0,
            x_range.1,
            ((plot_w as f64 / (110.0 * sz.s)) as usize).clamp(2, 12),
        );

        let mut rest = area;
        for (i, p) in prepared.iter().enumerate() {
            let last = i + 1 == prepared.len();
            let sub = if last {
                rest.clone()
            } else {
                let (top, bottom) = rest.split_vertically(panel_h);
                rest = bottom;
                top
            };
            let opts = PanelLayout {
                x_range,
                x_ticks: &x_ticks,
                x_label: last.then_some(self.x_label.as_str()),
                frame: Frame {
                    top: sz.px(10.0),
                    right: right_margin,
                    x_area: if last { x_area } else { 0 },
                    y_area,
                },
                y_ticks_target,
            };
            draw_panel(&sub, p, &opts, sz)?;
        }
        Ok(())
    }
}

/// What the panels of a figure share, and where one panel's plot area goes.
struct PanelLayout<'a> {
    /// The shared x range.
    x_range: (f64, f64),
    /// The shared x ticks.
    x_ticks: &'a Ticks,
    /// `Some` for the bottom panel, which shows the x tick labels and axis label.
    x_label: Option<&'a str>,
    /// Margins and label areas (the same y-label width in every panel, so the plots line up).
    frame: Frame,
    /// About how many y tick intervals to aim for.
    y_ticks_target: usize,
}

/// Draws one panel: grid, series, legend (placed where it hides no data) and a note when
/// there is nothing to draw.
fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &PreparedPanel<'_>,
    lay: &PanelLayout<'_>,
    sz: &Sizes,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let panel = p.panel;
    let log = panel.log_y;
    let (aw, ah) = area.dim_in_pixel();
    let frame = &lay.frame;
    let caption_h = if panel.title.is_empty() {
        0
    } else {
        (sz.label * 1.3).round() as i32
    };
    let plot_w = (aw as i32 - frame.y_area - frame.right).max(1) as f64;
    let plot_h = (ah as i32 - frame.x_area - frame.top - caption_h).max(1) as f64;

    // y range with 5 % padding, raised if the legend would cover data.
    let (y_lo, mut y_hi) = padded_range(min_max(p.points().map(|(_, y)| y)), 0.05, 0.05);
    let labels: Vec<&str> = panel
        .series
        .iter()
        .map(|s| s.label.as_str())
        .filter(|l| !l.is_empty())
        .collect();
    let mut legend_pos = SeriesLabelPosition::UpperRight;
    if !labels.is_empty() {
        let frac = legend_fraction(&labels, plot_w, plot_h, sz);
        (legend_pos, y_hi) = place_legend(
            |r| runs_hit(p.series.iter().flatten(), r),
            |fy| make_room_for_legend(p.points(), lay.x_range, (y_lo, y_hi), (frac.0, fy)),
            lay.x_range,
            (y_lo, y_hi),
            frac,
        );
    }
    let y_ticks = axis_ticks(y_lo, y_hi, log, lay.y_ticks_target);

    let mut builder = frame.builder(area, sz);
    if !panel.title.is_empty() {
        builder.caption(&panel.title, bold_font(sz.label * 0.95));
    }
    let mut chart = builder.build_cartesian_2d(
        lay.x_ticks.clone().axis(lay.x_range.0, lay.x_range.1),
        y_ticks.axis(y_lo, y_hi),
    )?;

    let mut mesh = styled_mesh(&mut chart, sz);
    mesh.y_desc(panel.y_label.as_str());
    if let Some(xl) = lay.x_label {
        mesh.x_desc(xl);
    }
    mesh.draw()?;

    let stroke = sz.px(2.0).max(1) as u32;
    let legend_len = sz.px(26.0);
    let screen = chart.plotting_area().use_screen_coord();
    for (s, runs) in panel.series.iter().zip(&p.series) {
        let color = palette(s.color);
        let style = color.stroke_width(stroke);
        let dash = s.style.dash(stroke, sz);
        for run in runs {
            if let [single] = run.as_slice() {
                chart.draw_series(std::iter::once(Circle::new(
                    *single,
                    stroke + 1,
                    color.filled(),
                )))?;
            } else {
                let px: Vec<(i32, i32)> = run.iter().map(|q| chart.backend_coord(q)).collect();
                stroke_path(&screen, &px, style, dash)?;
            }
        }
        if !s.label.is_empty() {
            let label = if runs.is_empty() {
                format!("{} (no data)", s.label)
            } else {
                s.label.clone()
            };
            let ann = chart.draw_series(std::iter::empty::<PathElement<(f64, f64)>>())?;
            ann.label(label);
            match dash {
                None => ann.legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + legend_len, y)], style)
                }),
                Some((on, off)) => ann.legend(move |(x, y)| {
                    DashedPathElement::new(vec![(x, y), (x + legend_len, y)], on, off, style)
                }),
            };
        }
    }
    if p.points().next().is_none() {
        let text = if log && panel.series.iter().any(|s| !s.y.is_empty()) {
            "no positive finite data"
        } else {
            "no data"
        };
        let centre = ((lay.x_range.0 + lay.x_range.1) / 2.0, (y_lo + y_hi) / 2.0);
        draw_note(chart.plotting_area(), text, centre, sz)?;
    }

    if !labels.is_empty() {
        draw_legend(&mut chart, legend_pos, sz)?;
    }
    Ok(())
}
