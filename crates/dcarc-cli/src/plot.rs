//! Static plots (PNG and SVG) of simulation results: stacked time-series panels, grouped bar
//! charts and annotated heat maps.
//!
//! Everything is drawn with `plotters` using an embedded DejaVu Sans font (registered once,
//! internally, on first use), so no system font, fontconfig or freetype is needed. The PNG and SVG
//! entry points share one generic implementation over the drawing backend.
//!
//! Robustness rules applied to every input:
//! * non-finite values (NaN, ±inf) and values with magnitude above `1e300` are skipped; on a log
//!   axis non-positive values are skipped too; a gap in a series breaks its line;
//! * constant, empty and all-invalid data get a sensible axis range (a panel without any drawable
//!   data is drawn empty with a "no data" note);
//! * y ranges are padded by 5 % (and raised further when the legend would hide data);
//! * long series are decimated to at most [`MAX_DRAWN_POINTS`] points per series with a min/max
//!   preserving decimation, so spikes stay visible;
//! * malformed input (mismatched lengths, an image too small or too large, ...) gives an error,
//!   never a panic.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;
use std::sync::OnceLock;

use anyhow::{anyhow, bail, Context, Result};
use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// Upper bound on the number of points drawn for one series (after decimation).
pub const MAX_DRAWN_POINTS: usize = 4000;

/// Largest accepted image side, in pixels.
const MAX_SIDE: u32 = 16_384;
/// Largest accepted image area, in pixels.
const MAX_PIXELS: u64 = 64 * 1024 * 1024;
/// Values whose magnitude exceeds this are treated like non-finite values.
const MAX_ABS_VALUE: f64 = 1e300;
/// Font family name under which the embedded DejaVu Sans is registered.
const FONT_FAMILY: &str = "sans-serif";
/// When a series has more finite runs than this, gaps are ignored (drawn as one line).
const MAX_SEGMENTS: usize = 1000;

/// How a series' line is stroked.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LineStyle {
    /// A continuous line.
    #[default]
    Solid,
    /// Long dashes (e.g. for envelopes, bounds or reference values).
    Dashed,
    /// Short dots.
    Dotted,
}

/// One line of a [`Panel`]: `y` against `t`.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text; an empty label leaves the series out of the legend.
    pub label: String,
    /// Abscissa values (usually time); must have the same length as `y`.
    pub t: Vec<f64>,
    /// Ordinate values; NaN/inf (and, on a log panel, non-positive values) are skipped and break
    /// the line.
    pub y: Vec<f64>,
    /// Stroke style.
    pub style: LineStyle,
    /// Index into the fixed colour-blind-friendly Okabe–Ito palette (taken modulo its length).
    pub color: usize,
}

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

/// Renders the figure as vertically stacked panels sharing the x axis into a PNG file
/// (`path` must end in `.png`).
pub fn render_png(fig: &Figure, path: &Path, width: u32, height: u32) -> Result<()> {
    render_bitmap(fig, path, width, height)
}

/// Renders the figure as vertically stacked panels sharing the x axis into an SVG file.
pub fn render_svg(fig: &Figure, path: &Path, width: u32, height: u32) -> Result<()> {
    render_vector(fig, path, width, height)
}

/// Renders the bar chart into a PNG file (`path` must end in `.png`).
pub fn render_bars_png(chart: &BarChart, path: &Path, w: u32, h: u32) -> Result<()> {
    render_bitmap(chart, path, w, h)
}

/// Renders the bar chart into an SVG file.
pub fn render_bars_svg(chart: &BarChart, path: &Path, w: u32, h: u32) -> Result<()> {
    render_vector(chart, path, w, h)
}

/// Renders the heat map into a PNG file (`path` must end in `.png`).
pub fn render_heatmap_png(map: &HeatMap, path: &Path, w: u32, h: u32) -> Result<()> {
    render_bitmap(map, path, w, h)
}

/// Renders the heat map into an SVG file.
pub fn render_heatmap_svg(map: &HeatMap, path: &Path, w: u32, h: u32) -> Result<()> {
    render_vector(map, path, w, h)
}

// ---------------------------------------------------------------------------------------------
// Shared rendering machinery
// ---------------------------------------------------------------------------------------------

/// Something that can be drawn on any plotters backend.
trait Plot {
    /// Draws the plot on `root` (already filled white).
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, sz: &Sizes) -> Result<()>
    where
        DB::ErrorType: 'static;
}

fn render_bitmap<P: Plot>(plot: &P, path: &Path, w: u32, h: u32) -> Result<()> {
    check_dims(w, h)?;
    let is_png = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("png"));
    if !is_png {
        bail!("PNG output path must end in .png: {}", path.display());
    }
    ensure_fonts()?;
    guarded(|| {
        let root = BitMapBackend::new(path, (w, h)).into_drawing_area();
        draw_root(plot, &root, w, h)
    })
    .with_context(|| format!("rendering PNG {}", path.display()))
}

fn render_vector<P: Plot>(plot: &P, path: &Path, w: u32, h: u32) -> Result<()> {
    check_dims(w, h)?;
    ensure_fonts()?;
    guarded(|| {
        let root = SVGBackend::new(path, (w, h)).into_drawing_area();
        draw_root(plot, &root, w, h)
    })
    .with_context(|| format!("rendering SVG {}", path.display()))
}

fn draw_root<P: Plot, DB: DrawingBackend>(
    plot: &P,
    root: &DrawingArea<DB, Shift>,
    w: u32,
    h: u32,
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

fn check_dims(w: u32, h: u32) -> Result<()> {
    if w < 200 || h < 150 {
        bail!("image size {w}x{h} is too small (minimum 200x150)");
    }
    if w > MAX_SIDE || h > MAX_SIDE || u64::from(w) * u64::from(h) > MAX_PIXELS {
        bail!("image size {w}x{h} is too large (max {MAX_SIDE} per side, {MAX_PIXELS} pixels)");
    }
    Ok(())
}

/// Registers the embedded DejaVu Sans fonts with plotters (once per process).
fn ensure_fonts() -> Result<()> {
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
struct Sizes {
    s: f64,
    title: f64,
    label: f64,
    tick: f64,
    legend: f64,
}

impl Sizes {
    fn new(w: u32, h: u32) -> Self {
        let s = ((f64::from(w) * f64::from(h)).sqrt() / 900.0).clamp(0.75, 4.0);
        Sizes {
            s,
            title: 24.0 * s,
            label: 18.0 * s,
            tick: 15.0 * s,
            legend: 15.0 * s,
        }
    }

    /// Scales a base pixel length.
    fn px(&self, base: f64) -> i32 {
        (base * self.s).round() as i32
    }
}

fn font(size: f64) -> FontDesc<'static> {
    FontDesc::new(FontFamily::Name(FONT_FAMILY), size, FontStyle::Normal)
}

fn bold_font(size: f64) -> FontDesc<'static> {
    FontDesc::new(FontFamily::Name(FONT_FAMILY), size, FontStyle::Bold)
}

/// Estimated rendered width of `text` in pixels.
fn text_width(text: &str, size: f64) -> f64 {
    font(size)
        .box_size(text)
        .map(|(w, _)| f64::from(w))
        .unwrap_or(text.chars().count() as f64 * size * 0.6)
}

/// Draws the image title (if any) and returns the remaining area.
fn titled<DB: DrawingBackend>(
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

fn palette(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

fn grid_bold() -> ShapeStyle {
    BLACK.mix(0.18).stroke_width(1)
}

fn grid_light() -> ShapeStyle {
    BLACK.mix(0.06).stroke_width(1)
}

/// A value that can be placed on an axis.
fn usable(v: f64) -> bool {
    v.is_finite() && v.abs() <= MAX_ABS_VALUE
}

/// Maps a data value to axis space (`log10` on a log axis); `None` if it cannot be drawn.
fn to_axis(v: f64, log: bool) -> Option<f64> {
    if !usable(v) {
        None
    } else if log {
        (v > 0.0).then(|| v.log10())
    } else {
        Some(v)
    }
}

/// Min and max of the usable values.
fn min_max<I: IntoIterator<Item = f64>>(it: I) -> Option<(f64, f64)> {
    it.into_iter()
        .filter(|v| usable(*v))
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

/// Axis range around `[lo, hi]` padded by `pad` (fraction of the span) on each side; constant
/// data get a range around the value and no data gets `[0, 1]`.
fn padded_range(data: Option<(f64, f64)>, pad_lo: f64, pad_hi: f64) -> (f64, f64) {
    let Some((lo, hi)) = data else {
        return (0.0, 1.0);
    };
    let span = hi - lo;
    let mag = lo.abs().max(hi.abs());
    if span <= mag * 1e-10 || span <= 1e-200 {
        let d = if mag > 1e-200 { mag * 0.05 } else { 1.0 };
        return (lo - d, hi + d);
    }
    (lo - span * pad_lo, hi + span * pad_hi)
}

/// A tick with its label.
struct Tick {
    pos: f64,
    label: String,
}

/// Ticks of one axis: labelled (bold grid) and unlabelled (light grid) key points.
struct Ticks {
    major: Vec<Tick>,
    minor: Vec<f64>,
}

impl Ticks {
    fn positions(&self) -> Vec<f64> {
        self.major.iter().map(|t| t.pos).collect()
    }

    fn label(&self, v: f64) -> String {
        self.major
            .iter()
            .find(|t| (t.pos - v).abs() <= 1e-12 * (1.0 + v.abs()))
            .map(|t| t.label.clone())
            .unwrap_or_else(|| fmt_compact(v))
    }

    fn max_label_width(&self, size: f64) -> f64 {
        self.major
            .iter()
            .map(|t| text_width(&t.label, size))
            .fold(0.0, f64::max)
    }

    /// A linear coordinate over `[lo, hi]` with these ticks.
    fn coord(&self, lo: f64, hi: f64) -> TickAxis {
        TickAxis {
            lo,
            hi,
            major: self.positions(),
            minor: self.minor.clone(),
        }
    }
}

/// A linear axis with explicit tick (bold grid) and minor (light grid) positions.
struct TickAxis {
    lo: f64,
    hi: f64,
    major: Vec<f64>,
    minor: Vec<f64>,
}

impl Ranged for TickAxis {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        let span = self.hi - self.lo;
        let (a, b) = (f64::from(limit.0), f64::from(limit.1));
        if !(span > 0.0 && span.is_finite() && value.is_finite()) {
            return ((a + b) / 2.0) as i32;
        }
        let px = a + (value - self.lo) / span * (b - a);
        // Keep far-away points at a sane distance so that no line becomes absurdly long.
        let reach = 4.0 * (b - a).abs() + 100.0;
        px.clamp(a.min(b) - reach, a.max(b) + reach).round() as i32
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            self.minor.clone()
        } else {
            self.major.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.lo..self.hi
    }
}

/// A "nice" step (1, 2 or 5 × 10^k) giving about `target` intervals over `span`; the second
/// value is the number of minor intervals per step.
fn nice_step(span: f64, target: usize) -> (f64, usize) {
    let raw = span / target.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let r = raw / mag;
    if r <= 1.5 {
        (mag, 5)
    } else if r <= 3.0 {
        (2.0 * mag, 4)
    } else if r <= 7.0 {
        (5.0 * mag, 5)
    } else {
        (10.0 * mag, 5)
    }
}

/// Formats a tick value given the tick step.
fn fmt_tick(v: f64, step: f64) -> String {
    if v == 0.0 || v.abs() < step * 1e-9 {
        return "0".to_string();
    }
    let mag = v.abs().log10().floor();
    let step_mag = step.log10().floor();
    if v.abs() >= 1e5 || v.abs() < 1e-3 {
        let digits = (mag - step_mag).clamp(0.0, 8.0) as usize;
        let s = format!("{:.*e}", digits, v);
        return tidy_exp(&s);
    }
    let decimals = (-step_mag).clamp(0.0, 10.0) as usize;
    format!("{:.*}", decimals, v)
}

/// Rewrites Rust's `1.5e-5` exponent notation as `1.5e-5` / `2e3` (drops a trailing `.0`).
fn tidy_exp(s: &str) -> String {
    match s.split_once('e') {
        Some((m, e)) => {
            let m = if m.contains('.') {
                m.trim_end_matches('0').trim_end_matches('.')
            } else {
                m
            };
            format!("{m}e{e}")
        }
        None => s.to_string(),
    }
}

/// Compact value formatting with about three significant digits.
fn fmt_compact(v: f64) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    if v == 0.0 {
        return "0".to_string();
    }
    let a = v.abs();
    if !(1e-2..1e5).contains(&a) {
        return tidy_exp(&format!("{v:.2e}"));
    }
    let decimals = (2.0 - a.log10().floor()).clamp(0.0, 4.0) as usize;
    let s = format!("{v:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// Ticks for a linear axis over `[lo, hi]` with about `target` intervals.
fn linear_ticks(lo: f64, hi: f64, target: usize) -> Ticks {
    let fallback = || Ticks {
        major: [lo, hi]
            .iter()
            .map(|&v| Tick {
                pos: v,
                label: fmt_compact(v),
            })
            .collect(),
        minor: vec![],
    };
    let span = hi - lo;
    if !(span.is_finite() && span > 0.0) {
        return fallback();
    }
    let (step, minor_div) = nice_step(span, target);
    if !(step.is_finite() && step > 0.0) {
        return fallback();
    }
    let k0 = (lo / step).ceil();
    let k1 = (hi / step).floor();
    if !(k0.is_finite() && k1.is_finite()) || k1 < k0 || k1 - k0 > 200.0 {
        return fallback();
    }
    let mut major: Vec<Tick> = Vec::new();
    for i in 0..=((k1 - k0) as usize) {
        let mut v = (k0 + i as f64) * step;
        if v.abs() < step * 1e-9 {
            v = 0.0;
        }
        if v < lo || v > hi || major.last().is_some_and(|t| t.pos >= v) {
            continue;
        }
        major.push(Tick {
            pos: v,
            label: fmt_tick(v, step),
        });
    }
    if major.is_empty() {
        return fallback();
    }
    let mstep = step / minor_div as f64;
    let m0 = (lo / mstep).ceil();
    let m1 = (hi / mstep).floor();
    let mut minor = Vec::new();
    if m0.is_finite() && m1.is_finite() && m1 >= m0 && m1 - m0 < 2000.0 {
        for i in 0..=((m1 - m0) as usize) {
            let v = (m0 + i as f64) * mstep;
            if v >= lo && v <= hi {
                minor.push(v);
            }
        }
    }
    Ticks { major, minor }
}

/// Superscript rendering of an integer exponent.
fn superscript(k: i64) -> String {
    k.to_string()
        .chars()
        .map(|c| match c {
            '-' => '⁻',
            '0' => '⁰',
            '1' => '¹',
            '2' => '²',
            '3' => '³',
            '4' => '⁴',
            '5' => '⁵',
            '6' => '⁶',
            '7' => '⁷',
            '8' => '⁸',
            '9' => '⁹',
            other => other,
        })
        .collect()
}

fn fmt_pow10(k: i64) -> String {
    match k {
        -2..=3 => fmt_compact(10f64.powi(k as i32)),
        _ => format!("10{}", superscript(k)),
    }
}

/// Ticks for a log axis; `lo` and `hi` are `log10` of the range ends.
fn log_ticks(lo: f64, hi: f64, target: usize) -> Ticks {
    let d0 = lo.ceil();
    let d1 = hi.floor();
    if hi - lo >= 1.0 && d1 >= d0 && d1 - d0 < 2.0 && hi - lo < 4.0 {
        // One or two decades: label 1, 2 and 5 times each power of ten.
        let mut major = Vec::new();
        let mut minor = Vec::new();
        let mut k = lo.floor();
        while k <= hi {
            for m in 1..10 {
                let pos = k + f64::from(m).log10();
                if pos < lo || pos > hi {
                    continue;
                }
                if matches!(m, 1 | 2 | 5) {
                    major.push(Tick {
                        pos,
                        label: fmt_compact(f64::from(m) * 10f64.powf(k)),
                    });
                } else {
                    minor.push(pos);
                }
            }
            k += 1.0;
        }
        return Ticks { major, minor };
    }
    if hi - lo >= 1.0 && d1 >= d0 {
        let ndec = (d1 - d0) as usize + 1;
        let stride = ndec.div_ceil(target.max(1)).max(1);
        let mut major = Vec::new();
        let mut minor = Vec::new();
        for i in 0..ndec {
            let k = d0 + i as f64;
            if i % stride == 0 {
                major.push(Tick {
                    pos: k,
                    label: fmt_pow10(k as i64),
                });
            } else {
                minor.push(k);
            }
        }
        if stride == 1 && ndec <= 40 {
            let mut k = lo.floor();
            while k <= hi {
                for m in 2..10 {
                    let p = k + f64::from(m).log10();
                    if p >= lo && p <= hi {
                        minor.push(p);
                    }
                }
                k += 1.0;
            }
        }
        return Ticks { major, minor };
    }
    // Less than a decade: linear ticks in value space, placed at their logarithm.
    let (vlo, vhi) = (10f64.powf(lo), 10f64.powf(hi));
    let lin = linear_ticks(vlo, vhi, target.min(5));
    Ticks {
        major: lin
            .major
            .into_iter()
            .filter(|t| t.pos > 0.0)
            .map(|t| Tick {
                pos: t.pos.log10().clamp(lo, hi),
                label: t.label,
            })
            .collect(),
        minor: lin
            .minor
            .into_iter()
            .filter(|v| *v > 0.0)
            .map(|v| v.log10().clamp(lo, hi))
            .collect(),
    }
}

fn axis_ticks(lo: f64, hi: f64, log: bool, target: usize) -> Ticks {
    if log {
        log_ticks(lo, hi, target)
    } else {
        linear_ticks(lo, hi, target)
    }
}

/// Estimated legend box size (pixels) for the given labels.
fn legend_box(labels: &[&str], sz: &Sizes) -> (f64, f64) {
    let text_w = labels
        .iter()
        .map(|l| text_width(l, sz.legend))
        .fold(0.0, f64::max);
    let margin = f64::from(sz.px(8.0));
    let line_h = (sz.legend / 1.24).max(1.0) * 1.25;
    (
        text_w + f64::from(sz.px(34.0)) + 2.0 * margin + 5.0,
        labels.len() as f64 * line_h + 2.0 * margin + 5.0,
    )
}

/// Picks the legend position: top-right when it hides no data there, possibly after raising the
/// top of the y range a little; else the first free other spot; else top-right, raising the range
/// when the legend is not too tall. `hits([x0, x1, y0, y1], y_hi)` says whether data lie in that
/// box (axis coordinates) when the y range ends at `y_hi`; `raise(fy)` gives the `y_hi` that frees
/// the top `fy` fraction of the plot. Returns the position and the (possibly raised) `y_hi`.
fn place_legend(
    hits: impl Fn([f64; 4]) -> bool,
    raise: impl Fn(f64) -> f64,
    (x_lo, x_hi): (f64, f64),
    (y_lo, y_hi): (f64, f64),
    (fx, fy): (f64, f64),
) -> (SeriesLabelPosition, f64) {
    use SeriesLabelPosition as P;
    if !(fx > 0.0 && fy > 0.0 && fx < 0.95 && fy < 0.95) {
        return (P::UpperRight, y_hi);
    }
    let rect = |pos: &P, top: f64| {
        let (u0, u1) = match pos {
            P::UpperLeft | P::MiddleLeft | P::LowerLeft => (0.0, fx),
            _ => (1.0 - fx, 1.0),
        };
        let (v0, v1) = match pos {
            P::UpperRight | P::UpperLeft => (1.0 - fy, 1.0),
            P::MiddleRight | P::MiddleLeft => (0.5 - fy / 2.0, 0.5 + fy / 2.0),
            _ => (0.0, fy),
        };
        [
            x_lo + u0 * (x_hi - x_lo),
            x_lo + u1 * (x_hi - x_lo),
            y_lo + v0 * (top - y_lo),
            y_lo + v1 * (top - y_lo),
        ]
    };
    if !hits(rect(&P::UpperRight, y_hi)) {
        return (P::UpperRight, y_hi);
    }
    if fy <= 0.35 {
        let top = raise(fy);
        if !hits(rect(&P::UpperRight, top)) {
            return (P::UpperRight, top);
        }
    }
    for pos in [
        P::MiddleRight,
        P::LowerRight,
        P::UpperLeft,
        P::MiddleLeft,
        P::LowerLeft,
    ] {
        if !hits(rect(&pos, y_hi)) {
            return (pos, y_hi);
        }
    }
    (P::UpperRight, if fy < 0.6 { raise(fy) } else { y_hi })
}

/// Whether the segment `a`–`b` meets the box `[x0, x1, y0, y1]` (Liang–Barsky clipping).
fn segment_hits(a: (f64, f64), b: (f64, f64), r: [f64; 4]) -> bool {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let mut t0: f64 = 0.0;
    let mut t1: f64 = 1.0;
    for (p, q) in [
        (-dx, a.0 - r[0]),
        (dx, r[1] - a.0),
        (-dy, a.1 - r[2]),
        (dy, r[3] - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return false;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
            if t0 > t1 {
                return false;
            }
        }
    }
    true
}

/// Whether any run (polyline, or isolated point) meets the box `r`.
fn runs_hit<'a>(mut runs: impl Iterator<Item = &'a Vec<(f64, f64)>>, r: [f64; 4]) -> bool {
    runs.any(|run| match run.as_slice() {
        [p] => segment_hits(*p, *p, r),
        pts => pts.windows(2).any(|w| segment_hits(w[0], w[1], r)),
    })
}

/// Raises `y_hi` so that no point lies under a legend box occupying the top-right
/// `fx` × `fy` fraction of the plot; gives up when the legend is too large.
fn make_room_for_legend(
    points: impl Iterator<Item = (f64, f64)>,
    (x_lo, x_hi): (f64, f64),
    (y_lo, y_hi): (f64, f64),
    (fx, fy): (f64, f64),
) -> f64 {
    if !(fx > 0.0 && fy > 0.0 && fx < 0.95 && fy < 0.6) {
        return y_hi;
    }
    let fy = fy + 0.02;
    let x_cut = x_hi - fx * (x_hi - x_lo);
    let y_cut = y_hi - fy * (y_hi - y_lo);
    let top = points
        .filter(|(x, _)| *x >= x_cut)
        .map(|(_, y)| y)
        .fold(f64::NEG_INFINITY, f64::max);
    if top <= y_cut {
        return y_hi;
    }
    let needed = (top - fy * y_lo) / (1.0 - fy);
    if needed.is_finite() && needed > y_hi {
        needed
    } else {
        y_hi
    }
}

/// Strokes a polyline given in backend pixels, optionally dashed (`(on, off)` lengths in
/// pixels). The path is split at sharp turns: plotters' thick-line rasteriser joins segments by
/// intersecting their offset edges, which shoots long spikes at near-reversals (common in dense,
/// decimated data).
fn stroke_path<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    pts: &[(i32, i32)],
    style: ShapeStyle,
    dash: Option<(i32, i32)>,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let mut path: Vec<(i32, i32)> = Vec::with_capacity(pts.len());
    for &q in pts {
        if path.last() != Some(&q) {
            path.push(q);
        }
    }
    if path.len() < 2 {
        return Ok(());
    }
    let pieces = match dash {
        None => vec![path],
        Some((on, off)) => dash_pieces(&path, f64::from(on.max(1)), f64::from(off.max(1))),
    };
    for piece in &pieces {
        for part in split_at_sharp_turns(piece) {
            area.draw(&PathElement::new(part, style))?;
        }
    }
    Ok(())
}

/// Cuts a pixel polyline into the "on" pieces of an `on`/`off` dash pattern.
fn dash_pieces(path: &[(i32, i32)], on: f64, off: f64) -> Vec<Vec<(i32, i32)>> {
    let round = |p: (f64, f64)| (p.0.round() as i32, p.1.round() as i32);
    let mut pieces = Vec::new();
    let mut current = vec![path[0]];
    let mut is_on = true;
    let mut left = on;
    for w in path.windows(2) {
        let a = (f64::from(w[0].0), f64::from(w[0].1));
        let b = (f64::from(w[1].0), f64::from(w[1].1));
        let len = (b.0 - a.0).hypot(b.1 - a.1);
        let mut done = 0.0;
        while len - done > 1e-9 {
            let step = left.min(len - done);
            done += step;
            left -= step;
            let f = done / len;
            let q = round((a.0 + (b.0 - a.0) * f, a.1 + (b.1 - a.1) * f));
            if is_on && current.last() != Some(&q) {
                current.push(q);
            }
            if left <= 1e-9 {
                if is_on {
                    if current.len() >= 2 {
                        pieces.push(std::mem::take(&mut current));
                    }
                    current.clear();
                    left = off;
                } else {
                    current = vec![q];
                    left = on;
                }
                is_on = !is_on;
            }
        }
    }
    if is_on && current.len() >= 2 {
        pieces.push(current);
    }
    pieces
}

/// Splits a pixel polyline where it turns by more than 60°.
fn split_at_sharp_turns(path: &[(i32, i32)]) -> Vec<Vec<(i32, i32)>> {
    let mut parts = Vec::new();
    if path.len() < 2 {
        return parts;
    }
    let mut current = vec![path[0]];
    for i in 1..path.len() {
        current.push(path[i]);
        if i + 1 < path.len() {
            let d1 = (
                f64::from(path[i].0 - path[i - 1].0),
                f64::from(path[i].1 - path[i - 1].1),
            );
            let d2 = (
                f64::from(path[i + 1].0 - path[i].0),
                f64::from(path[i + 1].1 - path[i].1),
            );
            let dot = d1.0 * d2.0 + d1.1 * d2.1;
            let norm = d1.0.hypot(d1.1) * d2.0.hypot(d2.1);
            if dot < 0.5 * norm {
                parts.push(std::mem::replace(&mut current, vec![path[i]]));
            }
        }
    }
    if current.len() >= 2 {
        parts.push(current);
    }
    parts
}

// ---------------------------------------------------------------------------------------------
// Decimation
// ---------------------------------------------------------------------------------------------

/// Reduces `pts` to at most `max_points` (≥ 4) points, keeping the first and last point and,
/// in each of `(max_points - 2) / 2` consecutive buckets, the points with the minimum and the
/// maximum `y` (in their original order), so extremes and spikes survive.
fn decimate_min_max(pts: &[(f64, f64)], max_points: usize) -> Vec<(f64, f64)> {
    let n = pts.len();
    let max_points = max_points.max(4);
    if n <= max_points {
        return pts.to_vec();
    }
    let buckets = (max_points - 2) / 2;
    let mut out = Vec::with_capacity(max_points);
    out.push(pts[0]);
    let inner = &pts[1..n - 1];
    let m = inner.len();
    for b in 0..buckets {
        let start = b * m / buckets;
        let end = ((b + 1) * m / buckets).min(m);
        if start >= end {
            continue;
        }
        let (mut imin, mut imax) = (start, start);
        for i in start..end {
            if inner[i].1 < inner[imin].1 {
                imin = i;
            }
            if inner[i].1 > inner[imax].1 {
                imax = i;
            }
        }
        let (a, c) = if imin <= imax {
            (imin, imax)
        } else {
            (imax, imin)
        };
        out.push(inner[a]);
        if c != a {
            out.push(inner[c]);
        }
    }
    out.push(pts[n - 1]);
    out
}

/// Splits a series into runs of drawable points (in axis space) and decimates each run so the
/// whole series has at most about [`MAX_DRAWN_POINTS`] points.
fn prepare_series(s: &Series, log: bool) -> Result<Vec<Vec<(f64, f64)>>> {
    if s.t.len() != s.y.len() {
        bail!(
            "series '{}' has {} t values but {} y values",
            s.label,
            s.t.len(),
            s.y.len()
        );
    }
    let mut runs: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut current: Vec<(f64, f64)> = Vec::new();
    for (&t, &y) in s.t.iter().zip(&s.y) {
        match (usable(t), to_axis(y, log)) {
            (true, Some(y)) => current.push((t, y)),
            _ => {
                if !current.is_empty() {
                    runs.push(std::mem::take(&mut current));
                }
            }
        }
    }
    if !current.is_empty() {
        runs.push(current);
    }
    if runs.len() > MAX_SEGMENTS {
        runs = vec![runs.concat()];
    }
    let total: usize = runs.iter().map(Vec::len).sum();
    if total <= MAX_DRAWN_POINTS {
        return Ok(runs);
    }
    Ok(runs
        .iter()
        .map(|r| {
            let budget = (MAX_DRAWN_POINTS as f64 * r.len() as f64 / total as f64) as usize;
            decimate_min_max(r, budget.max(4))
        })
        .collect())
}

// ---------------------------------------------------------------------------------------------
// Figure (stacked time-series panels)
// ---------------------------------------------------------------------------------------------

/// A panel's series, ready to draw.
struct PreparedPanel<'a> {
    panel: &'a Panel,
    series: Vec<Vec<Vec<(f64, f64)>>>,
}

impl PreparedPanel<'_> {
    fn points(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.series.iter().flatten().flatten().copied()
    }
}

impl Plot for Figure {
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
        let y_area = (tick_w + sz.label * 1.6 + 14.0 * sz.s).round() as i32;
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
                x_area: if last { x_area } else { 0 },
                y_area,
                right_margin,
                y_ticks_target,
            };
            draw_panel(&sub, p, &opts, sz)?;
        }
        Ok(())
    }
}

struct PanelLayout<'a> {
    x_range: (f64, f64),
    x_ticks: &'a Ticks,
    /// `Some` for the bottom panel, which shows the x tick labels and axis label.
    x_label: Option<&'a str>,
    x_area: i32,
    y_area: i32,
    right_margin: i32,
    y_ticks_target: usize,
}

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
    let top_margin = sz.px(10.0);
    let caption_h = if panel.title.is_empty() {
        0
    } else {
        (sz.label * 1.3).round() as i32
    };
    let plot_w = (aw as i32 - lay.y_area - lay.right_margin).max(1) as f64;
    let plot_h = (ah as i32 - lay.x_area - top_margin - caption_h).max(1) as f64;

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
        let (lw, lh) = legend_box(&labels, sz);
        let frac = ((lw + 6.0) / plot_w, (lh + 6.0 * sz.s) / plot_h);
        (legend_pos, y_hi) = place_legend(
            |r| runs_hit(p.series.iter().flatten(), r),
            |fy| make_room_for_legend(p.points(), lay.x_range, (y_lo, y_hi), (frac.0, fy)),
            lay.x_range,
            (y_lo, y_hi),
            frac,
        );
    }
    let y_ticks = axis_ticks(y_lo, y_hi, log, lay.y_ticks_target);

    let mut builder = ChartBuilder::on(area);
    builder
        .margin_top(top_margin)
        .margin_left(sz.px(8.0))
        .margin_right(lay.right_margin)
        .x_label_area_size(lay.x_area)
        .y_label_area_size(lay.y_area);
    if !panel.title.is_empty() {
        builder.caption(&panel.title, bold_font(sz.label * 0.95));
    }
    let mut chart = builder.build_cartesian_2d(
        lay.x_ticks.coord(lay.x_range.0, lay.x_range.1),
        y_ticks.coord(y_lo, y_hi),
    )?;

    let x_fmt = |v: &f64| lay.x_ticks.label(*v);
    let y_fmt = |v: &f64| y_ticks.label(*v);
    let mut mesh = chart.configure_mesh();
    mesh.x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .label_style(font(sz.tick))
        .axis_desc_style(font(sz.label))
        .bold_line_style(grid_bold())
        .light_line_style(grid_light())
        .axis_style(BLACK.mix(0.6))
        .y_desc(panel.y_label.as_str());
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
        let dash = match s.style {
            LineStyle::Solid => None,
            LineStyle::Dashed => Some((sz.px(9.0).max(2), sz.px(6.0).max(2))),
            LineStyle::Dotted => Some((stroke as i32, (2 * stroke as i32 + 1).max(3))),
        };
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
        chart.plotting_area().draw(&Text::new(
            text,
            ((lay.x_range.0 + lay.x_range.1) / 2.0, (y_lo + y_hi) / 2.0),
            TextStyle::from(font(sz.label))
                .color(&BLACK.mix(0.5))
                .pos(Pos::new(HPos::Center, VPos::Center)),
        ))?;
    }

    if !labels.is_empty() {
        chart
            .configure_series_labels()
            .position(legend_pos)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK.mix(0.35))
            .label_font(font(sz.legend))
            .legend_area_size(sz.px(34.0))
            .margin(sz.px(8.0))
            .draw()?;
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Bar chart
// ---------------------------------------------------------------------------------------------

impl BarChart {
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

    fn error(&self, b: usize, g: usize) -> Option<f64> {
        let e = *self.errors.as_ref()?.get(b)?.get(g)?;
        (usable(e) && e >= 0.0).then_some(e)
    }
}

impl Plot for BarChart {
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
        let y_area =
            (pre_ticks.max_label_width(sz.tick) + sz.label * 1.6 + 14.0 * sz.s).round() as i32;
        let plot_w = (aw as i32 - y_area - right_margin).max(1) as f64;

        let labels: Vec<&str> = self.bars.iter().map(String::as_str).collect();
        let (lw, lh) = legend_box(&labels, sz);
        let frac = ((lw + 6.0) / plot_w, (lh + 6.0 * sz.s) / plot_h);
        let bar_base = if log { y_lo } else { 0.0 };
        let legend_pos;
        (legend_pos, y_hi) = place_legend(
            |r| {
                boxes.iter().any(|&(x0, x1, top)| {
                    let (b0, b1) = (bar_base.min(top), bar_base.max(top));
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
        let base = if log { y_lo } else { 0.0 };

        // Group labels at the group centres, shrunk to fit their slot.
        let slot = plot_w / ng as f64;
        let widest = self
            .groups
            .iter()
            .map(|g| text_width(g, sz.tick))
            .fold(1.0, f64::max);
        let group_font = (sz.tick * (0.95 * slot / widest).min(1.0)).max(6.0);
        let x_ticks = Ticks {
            major: self
                .groups
                .iter()
                .enumerate()
                .map(|(g, name)| Tick {
                    pos: g as f64 + 0.5,
                    label: name.clone(),
                })
                .collect(),
            minor: vec![],
        };

        let mut chart = ChartBuilder::on(&area)
            .margin_top(top_margin)
            .margin_left(sz.px(8.0))
            .margin_right(right_margin)
            .x_label_area_size(x_area)
            .y_label_area_size(y_area)
            .build_cartesian_2d(x_ticks.coord(0.0, ng as f64), y_ticks.coord(y_lo, y_hi))?;
        let x_fmt = |v: &f64| x_ticks.label(*v);
        let y_fmt = |v: &f64| y_ticks.label(*v);
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_label_formatter(&x_fmt)
            .y_label_formatter(&y_fmt)
            .x_label_style(font(group_font))
            .y_label_style(font(sz.tick))
            .axis_desc_style(font(sz.label))
            .bold_line_style(grid_bold())
            .light_line_style(grid_light())
            .axis_style(BLACK.mix(0.6))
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
            chart.plotting_area().draw(&Text::new(
                "no data",
                (ng as f64 / 2.0, (y_lo + y_hi) / 2.0),
                TextStyle::from(font(sz.label))
                    .color(&BLACK.mix(0.5))
                    .pos(Pos::new(HPos::Center, VPos::Center)),
            ))?;
        }

        chart
            .configure_series_labels()
            .position(legend_pos)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK.mix(0.35))
            .label_font(font(sz.legend))
            .legend_area_size(sz.px(34.0))
            .margin(sz.px(8.0))
            .draw()?;
        Ok(())
    }
}

// ---------------------------------------------------------------------------------------------
// Heat map
// ---------------------------------------------------------------------------------------------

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

/// Labels for `n` cells from the grid values, thinned to at most `max` labels.
fn cell_ticks(values: &[f64], max: usize) -> Ticks {
    let n = values.len();
    let stride = n.div_ceil(max.max(1)).max(1);
    Ticks {
        major: values
            .iter()
            .enumerate()
            .filter(|(i, _)| i % stride == 0)
            .map(|(i, v)| Tick {
                pos: i as f64 + 0.5,
                label: fmt_compact(*v),
            })
            .collect(),
        minor: vec![],
    }
}

impl HeatMap {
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

impl Plot for HeatMap {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, sz: &Sizes) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        self.validate()?;
        let log = self.log_color;
        let nx = self.x.len();
        let ny = self.y.len();
        let area = titled(root, &self.title, sz)?;
        let (aw, ah) = area.dim_in_pixel();

        // Colour scale over the drawable values.
        let scaled = |v: f64| to_axis(v, log);
        let c_range = min_max(self.values.iter().flatten().filter_map(|&v| scaled(v)));
        let (c_lo, c_hi) = match c_range {
            Some((lo, hi)) if hi > lo => (lo, hi),
            other => padded_range(other, 0.0, 0.0),
        };
        let unit = |a: f64| (a - c_lo) / (c_hi - c_lo);

        let cbar_w = sz.px(24.0);
        let c_ticks = axis_ticks(
            c_lo,
            c_hi,
            log,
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
        let y_labels = cell_ticks(&self.y, ((plot_h / (30.0 * sz.s)) as usize).max(1));
        let y_area =
            (y_labels.max_label_width(sz.tick) + sz.label * 1.6 + 14.0 * sz.s).round() as i32;
        let plot_w = (main_w - y_area - sz.px(10.0)).max(1) as f64;
        let widest_x = self
            .x
            .iter()
            .map(|v| text_width(&fmt_compact(*v), sz.tick))
            .fold(1.0, f64::max);
        let x_labels = cell_ticks(
            &self.x,
            ((plot_w / (widest_x + 12.0 * sz.s)) as usize).max(1),
        );

        let (main, bar) = area.split_horizontally(main_w);
        let mut chart = ChartBuilder::on(&main)
            .margin_top(top_margin)
            .margin_left(sz.px(8.0))
            .margin_right(sz.px(10.0))
            .x_label_area_size(x_area)
            .y_label_area_size(y_area)
            .build_cartesian_2d(
                x_labels.coord(0.0, nx as f64),
                y_labels.coord(0.0, ny as f64),
            )?;
        let x_fmt = |v: &f64| x_labels.label(*v);
        let y_fmt = |v: &f64| y_labels.label(*v);
        chart
            .configure_mesh()
            .disable_mesh()
            .x_label_formatter(&x_fmt)
            .y_label_formatter(&y_fmt)
            .label_style(font(sz.tick))
            .axis_desc_style(font(sz.label))
            .axis_style(BLACK.mix(0.6))
            .x_desc(self.x_label.as_str())
            .y_desc(self.y_label.as_str())
            .draw()?;

        let missing = RGBColor(200, 200, 200);
        let cells = self.values.iter().enumerate().flat_map(|(iy, row)| {
            row.iter().enumerate().map(move |(ix, &v)| {
                let c = scaled(v).map_or(missing, |a| viridis(unit(a)));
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

        // Values in the cells, when they fit.
        let cell_w = plot_w / nx as f64;
        let cell_h = plot_h / ny as f64;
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
                let bg = scaled(v).map_or(missing, |a| viridis(unit(a)));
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

        // Colour bar, aligned with the plot area.
        let mut cbar = ChartBuilder::on(&bar)
            .margin_top(top_margin)
            .margin_left(sz.px(10.0))
            .x_label_area_size(x_area)
            .y_label_area_size(0)
            .right_y_label_area_size(cbar_area_w - cbar_w - sz.px(10.0))
            .build_cartesian_2d(0.0..1.0, c_ticks.coord(c_lo, c_hi))?;
        let c_fmt = |v: &f64| c_ticks.label(*v);
        cbar.configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_label_formatter(&c_fmt)
            .label_style(font(sz.tick))
            .axis_style(BLACK.mix(0.6))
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
}

// ---------------------------------------------------------------------------------------------
// Tests
// ---------------------------------------------------------------------------------------------

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    /// A fresh temporary directory, removed on drop.
    struct TempDir(PathBuf);

    impl TempDir {
        fn new(name: &str) -> Self {
            let dir = std::env::temp_dir().join(format!(
                "dcarc-plot-{}-{}-{:?}",
                name,
                std::process::id(),
                std::time::SystemTime::now()
                    .duration_since(std::time::UNIX_EPOCH)
                    .map(|d| d.as_nanos())
                    .unwrap_or(0)
            ));
            std::fs::create_dir_all(&dir).unwrap();
            TempDir(dir)
        }
        fn file(&self, name: &str) -> PathBuf {
            self.0.join(name)
        }
    }

    impl Drop for TempDir {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }

    fn non_empty(p: &Path) -> bool {
        std::fs::metadata(p).map(|m| m.len() > 0).unwrap_or(false)
    }

    fn sample_figure(n: usize) -> Figure {
        let t: Vec<f64> = (0..n).map(|i| i as f64 * 1e-3).collect();
        let e: Vec<f64> = t.iter().map(|t| (-t).exp() * (10.0 * t).sin()).collect();
        let env: Vec<f64> = t.iter().map(|t| (-t).exp()).collect();
        Figure {
            title: "Tracking".into(),
            x_label: "time [s]".into(),
            panels: vec![
                Panel {
                    title: "error".into(),
                    y_label: "e".into(),
                    series: vec![
                        Series {
                            label: "tracking error".into(),
                            t: t.clone(),
                            y: e,
                            style: LineStyle::Solid,
                            color: 0,
                        },
                        Series {
                            label: "envelope".into(),
                            t: t.clone(),
                            y: env.clone(),
                            style: LineStyle::Dashed,
                            color: 1,
                        },
                    ],
                    log_y: false,
                },
                Panel {
                    title: String::new(),
                    y_label: "|e|".into(),
                    series: vec![Series {
                        label: "envelope (log)".into(),
                        t,
                        y: env,
                        style: LineStyle::Dotted,
                        color: 2,
                    }],
                    log_y: true,
                },
            ],
        }
    }

    fn sample_bars() -> BarChart {
        BarChart {
            title: "RMS error".into(),
            y_label: "rms".into(),
            groups: vec!["nominal".into(), "noisy".into(), "fault".into()],
            bars: vec!["ARC".into(), "DCARC".into()],
            values: vec![vec![1.0, 2.0, 3.0], vec![0.5, f64::NAN, 1.5]],
            errors: Some(vec![vec![0.1, 0.2, 0.3], vec![0.05, 0.1, f64::NAN]]),
            log_y: false,
        }
    }

    fn sample_heatmap() -> HeatMap {
        let x = vec![0.1, 0.2, 0.5, 1.0];
        let y = vec![1.0, 10.0, 100.0];
        let values = y
            .iter()
            .map(|yy| x.iter().map(|xx| xx * yy).collect())
            .collect();
        HeatMap {
            title: "sweep".into(),
            x_label: "gain".into(),
            y_label: "noise".into(),
            x,
            y,
            values,
            log_color: true,
        }
    }

    #[test]
    fn renders_all_kinds_to_non_empty_files() {
        let dir = TempDir::new("all");
        let fig = sample_figure(2000);
        let bars = sample_bars();
        let map = sample_heatmap();
        let files = [
            ("fig.png", render_png(&fig, &dir.file("fig.png"), 800, 600)),
            ("fig.svg", render_svg(&fig, &dir.file("fig.svg"), 800, 600)),
            (
                "bars.png",
                render_bars_png(&bars, &dir.file("bars.png"), 640, 480),
            ),
            (
                "bars.svg",
                render_bars_svg(&bars, &dir.file("bars.svg"), 640, 480),
            ),
            (
                "map.png",
                render_heatmap_png(&map, &dir.file("map.png"), 640, 480),
            ),
            (
                "map.svg",
                render_heatmap_svg(&map, &dir.file("map.svg"), 640, 480),
            ),
        ];
        for (name, result) in files {
            result.unwrap_or_else(|e| panic!("{name}: {e:#}"));
            assert!(non_empty(&dir.file(name)), "{name} is empty");
        }
        let png = std::fs::read(dir.file("fig.png")).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    }

    #[test]
    fn svg_contains_legend_labels_as_text() {
        let dir = TempDir::new("legend");
        let path = dir.file("fig.svg");
        render_svg(&sample_figure(500), &path, 800, 600).unwrap();
        let svg = std::fs::read_to_string(&path).unwrap();
        for label in ["tracking error", "envelope", "envelope (log)", "time [s]"] {
            assert!(svg.contains(label), "SVG lacks text '{label}'");
        }
        let bpath = dir.file("bars.svg");
        render_bars_svg(&sample_bars(), &bpath, 640, 480).unwrap();
        let svg = std::fs::read_to_string(&bpath).unwrap();
        for label in ["ARC", "DCARC", "nominal", "fault"] {
            assert!(svg.contains(label), "bar SVG lacks text '{label}'");
        }
    }

    #[test]
    fn decimation_keeps_min_and_max() {
        let n = 1_000_000;
        let mut pts: Vec<(f64, f64)> = (0..n)
            .map(|i| (i as f64, (i as f64 * 0.01).sin()))
            .collect();
        pts[123_457].1 = 50.0;
        pts[876_543].1 = -70.0;
        let d = decimate_min_max(&pts, MAX_DRAWN_POINTS);
        assert!(d.len() <= MAX_DRAWN_POINTS, "{} points", d.len());
        assert!(d.contains(&(123_457.0, 50.0)));
        assert!(d.contains(&(876_543.0, -70.0)));
        assert_eq!(d.first(), pts.first());
        assert_eq!(d.last(), pts.last());
        assert!(d.windows(2).all(|w| w[0].0 < w[1].0), "order not preserved");

        // Through the series path too, with gaps.
        let mut s = Series {
            label: "s".into(),
            t: pts.iter().map(|p| p.0).collect(),
            y: pts.iter().map(|p| p.1).collect(),
            style: LineStyle::Solid,
            color: 0,
        };
        s.y[500_000] = f64::NAN;
        let runs = prepare_series(&s, false).unwrap();
        assert_eq!(runs.len(), 2);
        let all: Vec<(f64, f64)> = runs.concat();
        assert!(all.len() <= MAX_DRAWN_POINTS + 8);
        let max = all.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
        let min = all.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
        assert_eq!((min, max), (-70.0, 50.0));
    }

    #[test]
    fn large_series_render() {
        let dir = TempDir::new("large");
        let start = std::time::Instant::now();
        render_png(&sample_figure(1_000_000), &dir.file("big.png"), 1200, 900).unwrap();
        assert!(non_empty(&dir.file("big.png")));
        assert!(start.elapsed().as_secs() < 60);
    }

    #[test]
    fn degenerate_inputs_do_not_panic() {
        let dir = TempDir::new("degenerate");
        let nan = Series {
            label: "nan only".into(),
            t: vec![0.0, 1.0, 2.0],
            y: vec![f64::NAN; 3],
            style: LineStyle::Solid,
            color: 0,
        };
        let constant = Series {
            label: "constant".into(),
            t: vec![0.0, 1.0, 2.0],
            y: vec![3.0; 3],
            style: LineStyle::Dashed,
            color: 99,
        };
        let empty = Series {
            label: "empty".into(),
            t: vec![],
            y: vec![],
            style: LineStyle::Dotted,
            color: 2,
        };
        let weird = Series {
            label: "weird".into(),
            t: vec![0.0, f64::INFINITY, 2.0, 3.0, 4.0],
            y: vec![-1.0, 2.0, f64::NEG_INFINITY, 1e-300, 1e300],
            style: LineStyle::Solid,
            color: 3,
        };
        let panel = |series: Vec<Series>, log_y: bool| Panel {
            title: "p".into(),
            y_label: "y".into(),
            series,
            log_y,
        };
        let fig = Figure {
            title: String::new(),
            x_label: String::new(),
            panels: vec![
                panel(vec![nan.clone()], false),
                panel(vec![nan.clone()], true),
                panel(vec![constant.clone(), empty.clone()], false),
                panel(vec![constant, weird.clone()], true),
                panel(vec![], false),
                panel(vec![weird], false),
            ],
        };
        render_png(&fig, &dir.file("d.png"), 800, 1200).unwrap();
        render_svg(&fig, &dir.file("d.svg"), 800, 1200).unwrap();
        let only_nan = Figure {
            title: "nan".into(),
            x_label: "t".into(),
            panels: vec![panel(vec![nan], false)],
        };
        render_png(&only_nan, &dir.file("nan.png"), 400, 300).unwrap();
        assert!(non_empty(&dir.file("nan.png")));

        // Errors instead of panics.
        let mismatched = Figure {
            panels: vec![panel(
                vec![Series {
                    label: "m".into(),
                    t: vec![0.0],
                    y: vec![],
                    style: LineStyle::Solid,
                    color: 0,
                }],
                false,
            )],
            ..Figure::default()
        };
        assert!(render_png(&mismatched, &dir.file("m.png"), 400, 300).is_err());
        assert!(render_png(&Figure::default(), &dir.file("e.png"), 400, 300).is_err());
        assert!(render_png(&only_nan, &dir.file("z.png"), 0, 0).is_err());
        assert!(render_png(&only_nan, &dir.file("huge.png"), u32::MAX, u32::MAX).is_err());
        assert!(render_png(&only_nan, &dir.file("nan.jpg"), 400, 300).is_err());
        let many = Figure {
            panels: vec![Panel::default(); 100],
            ..Figure::default()
        };
        assert!(render_png(&many, &dir.file("many.png"), 400, 300).is_err());
        assert!(render_png(&only_nan, &dir.0.join("missing/dir/x.png"), 400, 300).is_err());

        // Bars and heat maps with awkward data.
        let mut bars = sample_bars();
        bars.values = vec![vec![f64::NAN; 3], vec![-1.0, 0.0, f64::INFINITY]];
        bars.log_y = true;
        render_bars_png(&bars, &dir.file("b.png"), 400, 300).unwrap();
        bars.log_y = false;
        render_bars_svg(&bars, &dir.file("b.svg"), 400, 300).unwrap();
        bars.values.pop();
        assert!(render_bars_png(&bars, &dir.file("b2.png"), 400, 300).is_err());
        let mut map = sample_heatmap();
        map.values = vec![vec![f64::NAN; 4]; 3];
        render_heatmap_png(&map, &dir.file("h.png"), 400, 300).unwrap();
        map.values = vec![vec![5.0; 4]; 3];
        map.log_color = false;
        render_heatmap_svg(&map, &dir.file("h.svg"), 400, 300).unwrap();
        map.values.pop();
        assert!(render_heatmap_png(&map, &dir.file("h2.png"), 400, 300).is_err());
    }

    #[test]
    fn ticks_and_ranges() {
        assert_eq!(padded_range(None, 0.05, 0.05), (0.0, 1.0));
        let (lo, hi) = padded_range(Some((2.0, 2.0)), 0.05, 0.05);
        assert!(lo < 2.0 && hi > 2.0);
        let (lo, hi) = padded_range(Some((0.0, 10.0)), 0.05, 0.05);
        assert!((lo + 0.5).abs() < 1e-12 && (hi - 10.5).abs() < 1e-12);
        let t = linear_ticks(0.0, 10.0, 5);
        assert_eq!(t.positions(), vec![0.0, 2.0, 4.0, 6.0, 8.0, 10.0]);
        let t = log_ticks(-3.0, 1.0, 8);
        assert_eq!(t.positions(), vec![-3.0, -2.0, -1.0, 0.0, 1.0]);
        assert_eq!(t.major[1].label, "0.01");
        assert_eq!(t.major[0].label, "10⁻³");
        assert_eq!(fmt_compact(0.000123), "1.23e-4");
        assert_eq!(fmt_compact(12.5), "12.5");
    }
}
