//! What a planned chart is made of: the strokes and marks of a panel in pixels, the map from
//! axis values to the pixels of a plot area, the grid, and [`Planned`], the plots whose every
//! box is laid out before anything is drawn.

use anyhow::Result;
use plotters::prelude::*;

use super::axes::Ticks;
use super::layout::{Layout, Rect};
use super::strokes::{decimate_per_pixel, LineStyle};
use super::style::Sizes;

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
