//! Axis ranges, ticks and tick labels: what counts as a drawable value, padded ranges, "nice"
//! linear and logarithmic ticks, labelled cells, and the coordinate that carries them into a
//! plotters chart with the house grid style.

use plotters::chart::{ChartContext, MeshStyle};
use plotters::coord::ranged1d::{KeyPointHint, NoDefaultFormatting, Ranged, ValueFormatter};
use plotters::prelude::*;

use super::style::{font, text_width, Sizes};

/// Values whose magnitude exceeds this are treated like non-finite values.
const MAX_ABS_VALUE: f64 = 1e300;

/// A value that can be placed on an axis.
pub(super) fn usable(v: f64) -> bool {
    v.is_finite() && v.abs() <= MAX_ABS_VALUE
}

/// Maps a data value to axis space (`log10` on a log axis); `None` if it cannot be drawn.
pub(super) fn to_axis(v: f64, log: bool) -> Option<f64> {
    if !usable(v) {
        None
    } else if log {
        (v > 0.0).then(|| v.log10())
    } else {
        Some(v)
    }
}

/// Min and max of the usable values.
pub(super) fn min_max<I: IntoIterator<Item = f64>>(it: I) -> Option<(f64, f64)> {
    it.into_iter()
        .filter(|v| usable(*v))
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

/// Axis range around `[lo, hi]` padded by `pad` (fraction of the span) on each side; constant
/// data get a range around the value and no data gets `[0, 1]`.
pub(super) fn padded_range(data: Option<(f64, f64)>, pad_lo: f64, pad_hi: f64) -> (f64, f64) {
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

/// A tick with its label.
#[derive(Debug, Clone)]
pub(super) struct Tick {
    /// Position in axis space.
    pub(super) pos: f64,
    /// Text drawn at the tick.
    pub(super) label: String,
}

/// Ticks of one axis: labelled (bold grid) and unlabelled (light grid) key points.
#[derive(Debug, Clone)]
pub(super) struct Ticks {
    /// Labelled ticks, in increasing position.
    pub(super) major: Vec<Tick>,
    /// Positions of the unlabelled ticks.
    pub(super) minor: Vec<f64>,
}

impl Ticks {
    /// Positions of the labelled ticks.
    pub(super) fn positions(&self) -> Vec<f64> {
        self.major.iter().map(|t| t.pos).collect()
    }

    /// The label of the tick at `v` (or `v` formatted compactly if there is none).
    fn label(&self, v: f64) -> String {
        self.major
            .iter()
            .find(|t| (t.pos - v).abs() <= 1e-12 * (1.0 + v.abs()))
            .map(|t| t.label.clone())
            .unwrap_or_else(|| fmt_compact(v))
    }

    /// Width in pixels of the widest label at font size `size`.
    pub(super) fn max_label_width(&self, size: f64) -> f64 {
        self.major
            .iter()
            .map(|t| text_width(&t.label, size))
            .fold(0.0, f64::max)
    }

    /// A linear coordinate over `[lo, hi]` with these ticks and their labels.
    pub(super) fn axis(self, lo: f64, hi: f64) -> TickAxis {
        TickAxis {
            lo,
            hi,
            ticks: self,
        }
    }
}

/// A linear axis with explicit tick (bold grid, labelled) and minor (light grid) positions.
pub(super) struct TickAxis {
    lo: f64,
    hi: f64,
    ticks: Ticks,
}

impl Ranged for TickAxis {
    type FormatOption = NoDefaultFormatting;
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
            self.ticks.minor.clone()
        } else {
            self.ticks.positions()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.lo..self.hi
    }
}

impl ValueFormatter<f64> for TickAxis {
    fn format(value: &f64) -> String {
        fmt_compact(*value)
    }

    fn format_ext(&self, value: &f64) -> String {
        self.ticks.label(*value)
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

/// Formats a tick value given the tick step and the largest magnitude on the axis (which
/// decides, for the whole axis, between plain decimals and exponent notation).
fn fmt_tick(v: f64, step: f64, axis_max: f64) -> String {
    if v == 0.0 || v.abs() < step * 1e-9 {
        return "0".to_string();
    }
    let mag = v.abs().log10().floor();
    let step_mag = step.log10().floor();
    if !(1e-2..1e5).contains(&axis_max) {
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
pub(super) fn fmt_compact(v: f64) -> String {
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
pub(super) fn linear_ticks(lo: f64, hi: f64, target: usize) -> Ticks {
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
    let axis_max = (k0 * step).abs().max((k1 * step).abs());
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
            label: fmt_tick(v, step, axis_max),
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

/// `m × 10^k` as a label: plain decimals when `plain`, else `10ᵏ` / `m×10ᵏ`.
fn fmt_pow10(m: u32, k: i64, plain: bool) -> String {
    if plain {
        fmt_compact(f64::from(m) * 10f64.powi(k as i32))
    } else if m == 1 {
        format!("10{}", superscript(k))
    } else {
        format!("{m}×10{}", superscript(k))
    }
}

/// Whether every decade `10^k` with `k` in `[k0, k1]` reads well as a plain decimal.
fn plain_decades(k0: f64, k1: f64) -> bool {
    k0 >= -2.0 && k1 <= 3.0
}

/// Ticks for a log axis; `lo` and `hi` are `log10` of the range ends.
fn log_ticks(lo: f64, hi: f64, target: usize) -> Ticks {
    let d0 = lo.ceil();
    let d1 = hi.floor();
    if hi - lo >= 1.0 && d1 >= d0 && d1 - d0 < 2.0 && hi - lo < 4.0 {
        // One or two decades: label 1, 2 and 5 times each power of ten.
        let mut major = Vec::new();
        let mut minor = Vec::new();
        let plain = plain_decades(lo.floor(), hi.floor());
        let mut k = lo.floor();
        while k <= hi {
            for m in 1..10u32 {
                let pos = k + f64::from(m).log10();
                if pos < lo || pos > hi {
                    continue;
                }
                if matches!(m, 1 | 2 | 5) {
                    major.push(Tick {
                        pos,
                        label: fmt_pow10(m, k as i64, plain),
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
        let plain = plain_decades(d0, d1);
        for i in 0..ndec {
            let k = d0 + i as f64;
            if i % stride == 0 {
                major.push(Tick {
                    pos: k,
                    label: fmt_pow10(1, k as i64, plain),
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

/// Ticks for a log axis when `log`, else linear ones, over `[lo, hi]` (axis space).
pub(super) fn axis_ticks(lo: f64, hi: f64, log: bool, target: usize) -> Ticks {
    if log {
        log_ticks(lo, hi, target)
    } else {
        linear_ticks(lo, hi, target)
    }
}

/// Ticks at the centres of `labels.len()` unit cells (cell `i` spans `[i, i + 1)`), labelled in
/// order and thinned to every `stride`-th cell so that at most `max` labels are shown.
pub(super) fn cell_ticks(labels: Vec<String>, max: usize) -> Ticks {
    let stride = labels.len().div_ceil(max.max(1)).max(1);
    Ticks {
        major: labels
            .into_iter()
            .enumerate()
            .filter(|(i, _)| i % stride == 0)
            .map(|(i, label)| Tick {
                pos: i as f64 + 0.5,
                label,
            })
            .collect(),
        minor: vec![],
    }
}

/// Starts configuring the mesh of `chart` in the house style: tick labels at `sz.tick`, axis
/// descriptions at `sz.label`, a faint bold and a fainter light grid, grey axes. Tick labels
/// come from the axes themselves ([`TickAxis`]).
pub(super) fn styled_mesh<'a, 'b, DB, X, Y>(
    chart: &'b mut ChartContext<'a, DB, Cartesian2d<X, Y>>,
    sz: &Sizes,
) -> MeshStyle<'a, 'b, X, Y, DB>
where
    DB: DrawingBackend,
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let mut mesh = chart.configure_mesh();
    mesh.label_style(font(sz.tick))
        .axis_desc_style(font(sz.label))
        .bold_line_style(BLACK.mix(0.18).stroke_width(1))
        .light_line_style(BLACK.mix(0.06).stroke_width(1))
        .axis_style(BLACK.mix(0.6));
    mesh
}

#[cfg(test)]
mod tests {
    use super::*;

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
        // One format per axis: 10⁻³ does not read as a decimal, so neither does 0.01.
        assert_eq!(t.major[1].label, "10⁻²");
        assert_eq!(t.major[0].label, "10⁻³");
        let t = log_ticks(-2.0, 1.0, 8);
        assert_eq!(
            t.major.iter().map(|t| t.label.as_str()).collect::<Vec<_>>(),
            ["0.01", "0.1", "1", "10"]
        );
        assert_eq!(fmt_compact(0.000123), "1.23e-4");
        assert_eq!(fmt_compact(12.5), "12.5");
    }

    #[test]
    fn tick_labels() {
        assert_eq!(fmt_tick(0.25, 0.05, 1.0), "0.25");
        assert_eq!(fmt_tick(3.0, 1.0, 5.0), "3");
        assert_eq!(fmt_tick(2e5, 1e5, 3e5), "2e5");
        assert_eq!(fmt_tick(1.5e-5, 5e-6, 2e-5), "1.5e-5");
        assert_eq!(fmt_tick(1e-15, 0.1, 1.0), "0");
        assert_eq!(fmt_pow10(1, -1, true), "0.1");
        assert_eq!(fmt_pow10(1, 6, false), "10⁶");
        assert_eq!(fmt_pow10(2, -5, false), "2×10⁻⁵");
        // One format per axis: 0.005 and 0.01 on an axis up to 0.015 are both decimals,
        // 5e-4 and 1e-3 on an axis up to 1.5e-3 both in exponent notation.
        let labels = |t: Ticks| t.major.into_iter().map(|t| t.label).collect::<Vec<_>>();
        assert_eq!(
            labels(linear_ticks(0.0, 0.015, 3)),
            ["0", "0.005", "0.010", "0.015"]
        );
        assert_eq!(
            labels(linear_ticks(0.0, 1.5e-3, 3)),
            ["0", "5e-4", "1e-3", "1.5e-3"]
        );
        assert_eq!(fmt_compact(f64::NAN), "NaN");
        assert_eq!(fmt_compact(-123456.0), "-1.23e5");
        assert_eq!(fmt_compact(1.0), "1");
    }

    #[test]
    fn degenerate_and_special_ranges() {
        // Empty or reversed ranges fall back to their two ends.
        let t = linear_ticks(1.0, 1.0, 5);
        assert_eq!(t.positions(), vec![1.0, 1.0]);
        assert!(t.minor.is_empty());
        // Ticks near zero are exactly zero.
        let t = linear_ticks(-0.3, 0.3, 6);
        assert!(t.positions().contains(&0.0));
        assert_eq!(t.label(0.0), "0");
        // One decade on a log axis: 1, 2, 5 labelled, the other digits as minor ticks.
        let t = log_ticks(0.0, 1.0, 5);
        assert_eq!(
            t.major.iter().map(|t| t.label.as_str()).collect::<Vec<_>>(),
            ["1", "2", "5", "10"]
        );
        assert_eq!(t.minor.len(), 6);
        // Less than a decade: linear ticks in value space, placed at their log.
        let t = log_ticks(2f64.log10(), 8f64.log10(), 5);
        assert!(t.positions().iter().all(|p| (0.3..=0.91).contains(p)));
        // Many decades are thinned to about `target` labels.
        let t = log_ticks(-20.0, 20.0, 4);
        assert!(t.major.len() <= 5, "{} labels", t.major.len());
    }

    #[test]
    fn cells_are_labelled_at_their_centres() {
        let labels: Vec<String> = (0..7).map(|i| i.to_string()).collect();
        let t = cell_ticks(labels.clone(), usize::MAX);
        assert_eq!(t.positions(), vec![0.5, 1.5, 2.5, 3.5, 4.5, 5.5, 6.5]);
        let t = cell_ticks(labels, 3);
        assert_eq!(t.positions(), vec![0.5, 3.5, 6.5]);
        assert_eq!(t.label(3.5), "3");
    }

    #[test]
    fn drawable_values() {
        assert_eq!(to_axis(100.0, true), Some(2.0));
        assert_eq!(to_axis(0.0, true), None);
        assert_eq!(to_axis(-1.0, false), Some(-1.0));
        assert_eq!(to_axis(f64::INFINITY, false), None);
        assert_eq!(to_axis(2e300, false), None);
        assert_eq!(min_max([3.0, f64::NAN, -1.0, 1e301]), Some((-1.0, 3.0)));
        assert_eq!(min_max([f64::NAN]), None);
    }
}
