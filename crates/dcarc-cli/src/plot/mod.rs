//! Static plots (PNG and SVG) of simulation results: stacked time-series panels ([`Figure`]),
//! grouped bar charts ([`BarChart`]) and annotated heat maps ([`HeatMap`]), all drawn by one
//! entry, [`render`], which picks the image format from the file name.
//!
//! Everything is drawn with `plotters` using an embedded DejaVu Sans font (registered once,
//! internally, on first use), so no system font, fontconfig or freetype is needed. PNG and SVG
//! share one implementation, generic over the drawing backend.
//!
//! Robustness rules applied to every input:
//! * non-finite values (NaN, ±inf) and values with magnitude above `1e300` are skipped; on a log
//!   axis non-positive values are skipped too; a gap in a series breaks its line;
//! * constant, empty and all-invalid data get a sensible axis range (a panel without any drawable
//!   data is drawn empty with a "no data" note);
//! * y ranges are padded by 5 % (and raised further when the legend would hide data);
//! * long series are decimated to at most [`MAX_DRAWN_POINTS`] points per series with a min/max
//!   preserving decimation, so spikes stay visible;
//! * malformed input (mismatched lengths, an image too small or too large, an unknown file
//!   extension, ...) gives an error, never a panic.
//!
//! The pieces: `figure` (panels of series), `bar` (bar charts), `heatmap` (heat maps and their
//! colour map), built on `axes` (ranges, ticks, tick labels), `layout` (text boxes, the layout
//! and its check), `plan` (a planned chart's strokes and marks, the axis-to-pixel map),
//! `labels` (title, y description and tick labels), `legend` (legend box and placement),
//! `draw` (drawing a layout), `strokes` (series preparation, decimation, dashes, sharp turns)
//! and `style` (sizes, font, palette, chart frame).

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;

use anyhow::{anyhow, bail, Context, Result};
use plotters::coord::Shift;
use plotters::prelude::*;

mod axes;
mod bar;
mod draw;
mod figure;
mod heatmap;
mod labels;
mod layout;
mod legend;
mod plan;
mod strokes;
mod style;
#[cfg(test)]
mod tests;

pub use bar::BarChart;
pub use figure::{Figure, Panel};
pub use heatmap::HeatMap;
pub use layout::{Layout, LegendLayout, PanelLayout, Rect, TextBox};
pub use strokes::{LineStyle, Series, MAX_DRAWN_POINTS};

use style::{ensure_fonts, Sizes};

/// Largest accepted image side, in pixels.
const MAX_SIDE: u32 = 16_384;
/// Largest accepted image area, in pixels.
const MAX_PIXELS: u64 = 64 * 1024 * 1024;

/// Something [`render`] can draw: a [`Figure`], a [`BarChart`] or a [`HeatMap`].
///
/// The trait is sealed: how a plot is drawn is internal to this module.
pub trait Plot: sealed::Draw {}

mod sealed {
    use anyhow::Result;
    use plotters::coord::Shift;
    use plotters::prelude::*;

    use super::Sizes;

    /// The drawing behind [`super::Plot`].
    pub trait Draw {
        /// Draws the plot on `root` (already filled white).
        fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, sz: &Sizes) -> Result<()>
        where
            DB::ErrorType: 'static;
    }
}

/// An image file format, chosen by the file name's extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Format {
    /// `.png`: a bitmap.
    Png,
    /// `.svg`: a vector image.
    Svg,
}

impl Format {
    /// The format named by the extension of `path` (case-insensitive), or an error naming it.
    fn of(path: &Path) -> Result<Format> {
        let Some(ext) = path.extension() else {
            bail!(
                "cannot tell the image format of {}: the file name has no extension \
                 (use .png or .svg)",
                path.display()
            );
        };
        let ext = ext.to_string_lossy();
        if ext.eq_ignore_ascii_case("png") {
            Ok(Format::Png)
        } else if ext.eq_ignore_ascii_case("svg") {
            Ok(Format::Svg)
        } else {
            bail!(
                "unsupported image format '.{ext}' for {} (use .png or .svg)",
                path.display()
            )
        }
    }

    /// The name used in messages.
    fn name(self) -> &'static str {
        match self {
            Format::Png => "PNG",
            Format::Svg => "SVG",
        }
    }
}

/// Renders `plot` into a `width` × `height` pixel image at `path`, as PNG or SVG according to
/// the extension of `path` (`.png` or `.svg`, in any case); any other extension is an error.
///
/// Fails, without panicking, on malformed plot data, an image smaller than 200 × 150 or larger
/// than 16 384 pixels a side or 64 Mi pixels, or a file that cannot be written.
pub fn render(plot: &impl Plot, path: &Path, width: u32, height: u32) -> Result<()> {
    check_dims(width, height)?;
    let format = Format::of(path)?;
    ensure_fonts()?;
    let size = (width, height);
    guarded(|| match format {
        Format::Png => draw_root(
            plot,
            &BitMapBackend::new(path, size).into_drawing_area(),
            size,
        ),
        Format::Svg => draw_root(plot, &SVGBackend::new(path, size).into_drawing_area(), size),
    })
    .with_context(|| format!("rendering {} {}", format.name(), path.display()))
}

/// Fills `root` white, draws `plot` on it and writes it out.
fn draw_root<P: Plot, DB: DrawingBackend>(
    plot: &P,
    root: &DrawingArea<DB, Shift>,
    (w, h): (u32, u32),
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    plot.draw(root, &Sizes::new(w, h))?;
    root.present()?;
    Ok(())
}

/// Runs `f`, turning a panic inside the drawing library into an error.
fn guarded<F: FnOnce() -> Result<()>>(f: F) -> Result<()> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(payload) => {
            let msg = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".to_string());
            Err(anyhow!("plotting library panicked: {msg}"))
        }
    }
}

/// Checks that a `w` × `h` image is neither too small to lay out nor too large to allocate.
pub(crate) fn check_dims(w: u32, h: u32) -> Result<()> {
    if w < 200 || h < 150 {
        bail!("image size {w}x{h} is too small (minimum 200x150)");
    }
    if w > MAX_SIDE || h > MAX_SIDE || u64::from(w) * u64::from(h) > MAX_PIXELS {
        bail!("image size {w}x{h} is too large (max {MAX_SIDE} per side, {MAX_PIXELS} pixels)");
    }
    Ok(())
}
