//! Annotated heat maps over a 2-D grid, with the viridis colour map and a colour bar.

use anyhow::{bail, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::axes::{
    axis_ticks, cell_ticks, fmt_compact, min_max, padded_range, styled_mesh, to_axis, usable,
    TickAxis, Ticks,
};
use super::sealed::Draw;
use super::style::{font, text_width, titled, Frame, Sizes};
use super::Plot;

/// Heat map of one metric over a 2-D grid (`x` values × `y` values), with a colour bar and the
/// value printed in each cell (when the cells are large enough). Cells are drawn with equal size
/// whatever the spacing of the grid values, which label the cells.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct HeatMap {
    /// Title drawn at the top of the image (may be empty).
    pub title: String,
    /// Label of the x axis.
    pub x_label: String,
    /// Label of the y axis.
    pub y_label: String,
    /// Grid values along x (one column of cells each).
    pub x: Vec<f64>,
    /// Grid values along y (one row of cells each, first row at the bottom).
    pub y: Vec<f64>,
    /// Metric values, indexed `[iy][ix]`; NaN/inf (and non-positive with `log_color`) cells are
    /// drawn grey.
    pub values: Vec<Vec<f64>>,
    /// Logarithmic colour scale.
    pub log_color: bool,
}

/// Viridis colour map control points (perceptually uniform, colour-blind friendly).
const VIRIDIS: [(u8, u8, u8); 11] = [
    (68, 1, 84),
    (72, 36, 117),
    (65, 68, 135),
    (53, 95, 141),
    (42, 120, 142),
    (33, 145, 140),
    (34, 168, 132),
    (68, 191, 112),
    (122, 209, 81),
    (189, 223, 38),
    (253, 231, 37),
];

/// Viridis colour at `u ∈ [0, 1]` (clamped; NaN maps to 0).
fn viridis(u: f64) -> RGBColor {
    let u = if u.is_nan() { 0.0 } else { u.clamp(0.0, 1.0) };
    let x = u * (VIRIDIS.len() - 1) as f64;
    let i = (x.floor() as usize).min(VIRIDIS.len() - 2);
    let f = x - i as f64;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    let lerp = |p: u8, q: u8| (f64::from(p) + (f64::from(q) - f64::from(p)) * f).round() as u8;
    RGBColor(lerp(a.0, b.0), lerp(a.1, b.1), lerp(a.2, b.2))
}

/// Black or white, whichever reads better on `c`.
fn text_color_on(c: RGBColor) -> RGBColor {
    let lum = 0.299 * f64::from(c.0) + 0.587 * f64::from(c.1) + 0.114 * f64::from(c.2);
    if lum > 140.0 {
        BLACK
    } else {
        WHITE
    }
}

/// The labels of grid values, one per cell.
fn value_labels(values: &[f64]) -> Vec<String> {
    values.iter().map(|v| fmt_compact(*v)).collect()
}

impl HeatMap {
    /// Checks that the grid is non-empty, not too large, and that `values` has its shape.
    fn validate(&self) -> Result<()> {
        if self.x.is_empty() || self.y.is_empty() {
            bail!(
                "heat map '{}' needs at least one x and one y value (got {} x, {} y)",
                self.title,
                self.x.len(),
                self.y.len()
            );
        }
        if self.values.len() != self.y.len() {
            bail!(
                "heat map values has {} rows, expected one per y value ({})",
                self.values.len(),
                self.y.len()
            );
        }
        for (iy, row) in self.values.iter().enumerate() {
            if row.len() != self.x.len() {
                bail!(
                    "heat map values[{iy}] has {} entries, expected one per x value ({})",
                    row.len(),
                    self.x.len()
                );
            }
        }
        if self.x.len() > 2000 || self.y.len() > 2000 {
            bail!(
                "heat map grid {}x{} is too large (max 2000 per side)",
                self.x.len(),
                self.y.len()
            );
        }
        Ok(())
    }
}

/// The colour of a cell without a drawable value.
const MISSING: RGBColor = RGBColor(200, 200, 200);

/// The colour scale of a heat map: the range of its drawable values (axis space: log10 with a
/// logarithmic scale), mapped onto viridis.
#[derive(Debug, Clone, Copy)]
struct ColourScale {
    /// Logarithmic scale.
    log: bool,
    /// Lower end (axis space).
    lo: f64,
    /// Upper end (axis space).
    hi: f64,
}

impl ColourScale {
    /// The scale over the drawable values of `map`.
    fn of(map: &HeatMap) -> Self {
        let log = map.log_color;
        let c_range = min_max(map.values.iter().flatten().filter_map(|&v| to_axis(v, log)));
        let (lo, hi) = match c_range {
            Some((lo, hi)) if hi > lo => (lo, hi),
            other => padded_range(other, 0.0, 0.0),
        };
        ColourScale { log, lo, hi }
    }

    /// `v` in axis space, if drawable.
    fn scaled(&self, v: f64) -> Option<f64> {
        to_axis(v, self.log)
    }

    /// Where axis value `a` lies on the scale (0 at the low end, 1 at the high end).
    fn unit(&self, a: f64) -> f64 {
        (a - self.lo) / (self.hi - self.lo)
    }

    /// The colour of a cell of value `v` (grey if not drawable).
    fn colour(&self, v: f64) -> RGBColor {
        self.scaled(v).map_or(MISSING, |a| viridis(self.unit(a)))
    }
}

/// How the image is shared between the heat map and its colour bar, in pixels, and the ticks
/// of the three axes.
struct Geometry {
    /// Width of the colour bar itself.
    cbar_w: i32,
    /// Width of the colour bar with its tick labels and margins.
    cbar_area_w: i32,
    /// Width of the heat map's part of the image.
    main_w: i32,
    /// Height of the x-label area.
    x_area: i32,
    /// Margin above the plot areas.
    top_margin: i32,
    /// Width of the y-label area.
    y_area: i32,
    /// Width of the cells' area.
    plot_w: f64,
    /// Height of the cells' area.
    plot_h: f64,
    /// Ticks of the colour bar.
    c_ticks: Ticks,
    /// Labelled columns.
    x_labels: Ticks,
    /// Labelled rows.
    y_labels: Ticks,
}

/// A heat map's chart: cells `[ix, ix + 1) × [iy, iy + 1)`.
type CellChart<'a, DB> = ChartContext<'a, DB, Cartesian2d<TickAxis, TickAxis>>;

impl Plot for HeatMap {}

impl Draw for HeatMap {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, sz: &Sizes) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        self.validate()?;
        let nx = self.x.len();
        let ny = self.y.len();
        let area = titled(root, &self.title, sz)?;
        let (aw, ah) = area.dim_in_pixel();

        // Colour scale over the drawable values.
        let scale = ColourScale::of(self);
        let g = self.geometry(aw, ah, &scale, sz)?;

        let (main, bar) = area.split_horizontally(g.main_w);
        let frame = Frame {
            top: g.top_margin,
            right: sz.px(10.0),
            x_area: g.x_area,
            y_area: g.y_area,
        };
        let mut chart = frame.builder(&main, sz).build_cartesian_2d(
            g.x_labels.axis(0.0, nx as f64),
            g.y_labels.axis(0.0, ny as f64),
        )?;
        styled_mesh(&mut chart, sz)
            .disable_mesh()
            .x_desc(self.x_label.as_str())
            .y_desc(self.y_label.as_str())
            .draw()?;
        self.draw_cells(&mut chart, &scale)?;
        self.draw_values(&chart, &scale, g.plot_w, g.plot_h, sz)?;
        draw_colour_bar(&bar, &scale, g.c_ticks, &frame, g.cbar_w, g.cbar_area_w, sz)
    }
}

impl HeatMap {
    /// The share of the image (`aw` × `ah` below the title) of the cells, the labels and the
    /// colour bar; an error if the image is too small for them.
    fn geometry(&self, aw: u32, ah: u32, scale: &ColourScale, sz: &Sizes) -> Result<Geometry> {
        let cbar_w = sz.px(24.0);
        let c_ticks = axis_ticks(
            scale.lo,
            scale.hi,
            scale.log,
            ((f64::from(ah) / (60.0 * sz.s)) as usize).clamp(2, 8),
        );
        let cbar_area_w =
            cbar_w + (c_ticks.max_label_width(sz.tick) + 34.0 * sz.s).round() as i32 + sz.px(10.0);
        let main_w = aw as i32 - cbar_area_w;
        let x_area = sz.px(if self.x_label.is_empty() { 36.0 } else { 62.0 });
        let top_margin = sz.px(10.0);
        let plot_h = (ah as i32 - x_area - top_margin) as f64;
        if main_w < sz.px(150.0) || plot_h < 60.0 * sz.s {
            bail!("image too small for a heat map");
        }
        let y_labels = cell_ticks(
            value_labels(&self.y),
            ((plot_h / (30.0 * sz.s)) as usize).max(1),
        );
        let y_area = sz.y_label_area(y_labels.max_label_width(sz.tick));
        let plot_w = (main_w - y_area - sz.px(10.0)).max(1) as f64;
        let widest_x = self
            .x
            .iter()
            .map(|v| text_width(&fmt_compact(*v), sz.tick))
            .fold(1.0, f64::max);
        let x_labels = cell_ticks(
            value_labels(&self.x),
            ((plot_w / (widest_x + 12.0 * sz.s)) as usize).max(1),
        );
        Ok(Geometry {
            cbar_w,
            cbar_area_w,
            main_w,
            x_area,
            top_margin,
            y_area,
            plot_w,
            plot_h,
            c_ticks,
            x_labels,
            y_labels,
        })
    }

    /// The cells in their colours, with white borders while there are at most 10 000.
    fn draw_cells<DB: DrawingBackend>(
        &self,
        chart: &mut CellChart<'_, DB>,
        scale: &ColourScale,
    ) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let (nx, ny) = (self.x.len(), self.y.len());
        let cells = self.values.iter().enumerate().flat_map(|(iy, row)| {
            row.iter().enumerate().map(move |(ix, &v)| {
                let c = scale.colour(v);
                Rectangle::new(
                    [(ix as f64, iy as f64), (ix as f64 + 1.0, iy as f64 + 1.0)],
                    c.filled(),
                )
            })
        });
        chart.draw_series(cells)?;
        if nx * ny <= 10_000 {
            let borders = (0..ny).flat_map(|iy| {
                (0..nx).map(move |ix| {
                    Rectangle::new(
                        [(ix as f64, iy as f64), (ix as f64 + 1.0, iy as f64 + 1.0)],
                        WHITE.stroke_width(1),
                    )
                })
            });
            chart.draw_series(borders)?;
        }
        Ok(())
    }

    /// The values in the cells (`plot_w` × `plot_h` pixels in all), when they fit: black or
    /// white, whichever reads better on the cell.
    fn draw_values<DB: DrawingBackend>(
        &self,
        chart: &CellChart<'_, DB>,
        scale: &ColourScale,
        plot_w: f64,
        plot_h: f64,
        sz: &Sizes,
    ) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let cell_w = plot_w / self.x.len() as f64;
        let cell_h = plot_h / self.y.len() as f64;
        let texts: Vec<(usize, usize, String)> = self
            .values
            .iter()
            .enumerate()
            .flat_map(|(iy, row)| {
                row.iter().enumerate().map(move |(ix, &v)| {
                    let s = if usable(v) {
                        fmt_compact(v)
                    } else {
                        "–".to_string()
                    };
                    (ix, iy, s)
                })
            })
            .collect();
        let widest = texts
            .iter()
            .map(|(_, _, s)| text_width(s, 100.0) / 100.0)
            .fold(0.1, f64::max);
        let cell_font = (sz.tick)
            .min(0.85 * cell_w / widest)
            .min(0.45 * cell_h * 1.24);
        if cell_font >= 7.0 {
            for (ix, iy, s) in &texts {
                let v = self.values[*iy][*ix];
                let bg = scale.colour(v);
                let tc = text_color_on(bg);
                chart.plotting_area().draw(&Text::new(
                    s.as_str(),
                    (*ix as f64 + 0.5, *iy as f64 + 0.5),
                    TextStyle::from(font(cell_font))
                        .color(&tc)
                        .pos(Pos::new(HPos::Center, VPos::Center)),
                ))?;
            }
        }
        Ok(())
    }
}

/// The colour bar on `bar`, aligned with the plot area of `frame`: 256 steps of the scale,
/// framed, with the ticks `c_ticks`.
fn draw_colour_bar<DB: DrawingBackend>(
    bar: &DrawingArea<DB, Shift>,
    scale: &ColourScale,
    c_ticks: Ticks,
    frame: &Frame,
    cbar_w: i32,
    cbar_area_w: i32,
    sz: &Sizes,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let (c_lo, c_hi) = (scale.lo, scale.hi);
    let mut cbar = ChartBuilder::on(bar)
        .margin_top(frame.top)
        .margin_left(sz.px(10.0))
        .x_label_area_size(frame.x_area)
        .y_label_area_size(0)
        .right_y_label_area_size(cbar_area_w - cbar_w - sz.px(10.0))
        .build_cartesian_2d(0.0..1.0, c_ticks.axis(c_lo, c_hi))?;
    styled_mesh(&mut cbar, sz)
        .disable_mesh()
        .disable_x_axis()
        .draw()?;
    let steps = 256;
    cbar.draw_series((0..steps).map(|i| {
        let a0 = c_lo + (c_hi - c_lo) * i as f64 / steps as f64;
        let a1 = c_lo + (c_hi - c_lo) * (i + 1) as f64 / steps as f64;
        Rectangle::new(
            [(0.0, a0), (1.0, a1)],
            viridis((i as f64 + 0.5) / steps as f64).filled(),
        )
    }))?;
    cbar.draw_series(std::iter::once(Rectangle::new(
        [(0.0, c_lo), (1.0, c_hi)],
        BLACK.mix(0.6).stroke_width(1),
    )))?;
    Ok(())
}
