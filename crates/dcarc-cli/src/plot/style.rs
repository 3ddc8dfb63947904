//! The house style shared by every plot: sizes scaled with the image, the embedded font, the
//! palette, grid lines, the image title, the frame of a chart and its notes.

use std::sync::OnceLock;

use anyhow::{anyhow, Result};
use plotters::coord::Shift;
use plotters::prelude::*;

/// Font family name under which the embedded DejaVu Sans is registered.
const FONT_FAMILY: &str = "sans-serif";

/// Registers the embedded DejaVu Sans fonts with plotters (once per process).
pub(super) fn ensure_fonts() -> Result<()> {
    static REGISTERED: OnceLock<std::result::Result<(), String>> = OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            let fonts: [(FontStyle, &'static [u8]); 4] = [
                (FontStyle::Normal, dejavu::sans::regular()),
                (FontStyle::Bold, dejavu::sans::bold()),
                (FontStyle::Italic, dejavu::sans::oblique()),
                (FontStyle::Oblique, dejavu::sans::oblique()),
            ];
            for (style, bytes) in fonts {
                plotters::style::register_font(FONT_FAMILY, style, bytes)
                    .map_err(|_| format!("cannot register embedded font ({})", style.as_str()))?;
            }
            Ok(())
        })
        .clone()
        .map_err(|e| anyhow!(e))
}

/// Font and spacing sizes, scaled with the image size.
///
/// `pub` only because the sealed drawing trait names it; this module is private, so the type
/// cannot be named outside `plot`.
pub struct Sizes {
    /// Scale factor: 1 for an image of about 900 × 900 pixels.
    pub(super) s: f64,
    /// Image title font size.
    pub(super) title: f64,
    /// Axis description font size.
    pub(super) label: f64,
    /// Tick label font size.
    pub(super) tick: f64,
    /// Legend font size.
    pub(super) legend: f64,
}

impl Sizes {
    /// The sizes for an image of `w` × `h` pixels.
    pub(super) fn new(w: u32, h: u32) -> Self {
        // Tall images (many panels) scale with their width, so text stays in proportion.
        let (w, h) = (f64::from(w), f64::from(h));
        let s = ((w * h).sqrt() / 900.0).min(w / 900.0).clamp(0.75, 4.0);
        Sizes {
            s,
            title: 21.0 * s,
            label: 16.0 * s,
            tick: 14.0 * s,
            legend: 14.0 * s,
        }
    }

    /// Scales a base pixel length.
    pub(super) fn px(&self, base: f64) -> i32 {
        (base * self.s).round() as i32
    }

    /// Width of a y-label area holding tick labels up to `tick_w` pixels wide and the rotated
    /// axis description.
    pub(super) fn y_label_area(&self, tick_w: f64) -> i32 {
        (tick_w + self.label * 1.6 + 14.0 * self.s).round() as i32
    }
}

/// The embedded font at `size` pixels.
pub(super) fn font(size: f64) -> FontDesc<'static> {
    FontDesc::new(FontFamily::Name(FONT_FAMILY), size, FontStyle::Normal)
}

/// The embedded bold font at `size` pixels.
pub(super) fn bold_font(size: f64) -> FontDesc<'static> {
    FontDesc::new(FontFamily::Name(FONT_FAMILY), size, FontStyle::Bold)
}

/// Estimated rendered width of `text` in pixels.
pub(super) fn text_width(text: &str, size: f64) -> f64 {
    font(size)
        .box_size(text)
        .map(|(w, _)| f64::from(w))
        .unwrap_or(text.chars().count() as f64 * size * 0.6)
}

/// Okabe–Ito palette, ordered so that the first colours contrast most on white.
const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 114, 178),   // blue
    RGBColor(213, 94, 0),    // vermillion
    RGBColor(0, 158, 115),   // bluish green
    RGBColor(230, 159, 0),   // orange
    RGBColor(204, 121, 167), // reddish purple
    RGBColor(86, 180, 233),  // sky blue
    RGBColor(0, 0, 0),       // black
    RGBColor(240, 228, 66),  // yellow
];

/// Colour `i` of the palette (taken modulo its length).
pub(super) fn palette(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// Draws the image title (if any) and returns the remaining area.
pub(super) fn titled<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    sz: &Sizes,
) -> Result<DrawingArea<DB, Shift>>
where
    DB::ErrorType: 'static,
{
    if title.trim().is_empty() {
        return Ok(root.margin(sz.px(8.0), 0, 0, 0));
    }
    let area = root.margin(sz.px(6.0), 0, 0, 0);
    Ok(area.titled(title, bold_font(sz.title))?)
}

/// Margins and label areas of a chart, in pixels (the left margin is the same for all).
pub(super) struct Frame {
    /// Margin above the plot area.
    pub(super) top: i32,
    /// Margin right of the plot area.
    pub(super) right: i32,
    /// Height of the x-label area under the plot area.
    pub(super) x_area: i32,
    /// Width of the y-label area left of the plot area.
    pub(super) y_area: i32,
}

impl Frame {
    /// A chart builder on `area` with these margins and label areas.
    pub(super) fn builder<'a, 'b, DB: DrawingBackend>(
        &self,
        area: &'a DrawingArea<DB, Shift>,
        sz: &Sizes,
    ) -> ChartBuilder<'a, 'b, DB> {
        let mut builder = ChartBuilder::on(area);
        builder
            .margin_top(self.top)
            .margin_left(sz.px(8.0))
            .margin_right(self.right)
            .x_label_area_size(self.x_area)
            .y_label_area_size(self.y_area);
        builder
    }
}
