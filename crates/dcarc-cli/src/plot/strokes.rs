//! Turning a series into strokes: splitting it into drawable runs, min/max decimation, dash
//! patterns, and stroking pixel polylines without the rasteriser's spikes at sharp turns.

use anyhow::{bail, Result};
use plotters::coord::Shift;
use plotters::prelude::*;

use super::axes::{to_axis, usable};
use super::style::Sizes;

/// Upper bound on the number of points drawn for one series (after decimation).
pub const MAX_DRAWN_POINTS: usize = 4000;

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
    /// A solid zero-order-hold staircase: each value holds until the next sample
    /// (a sampled-data input).
    Steps,
}

impl LineStyle {
    /// The `(on, off)` dash lengths in pixels for a line `stroke` pixels wide (`None`: solid).
    pub(super) fn dash(self, stroke: u32, sz: &Sizes) -> Option<(i32, i32)> {
        match self {
            LineStyle::Solid | LineStyle::Steps => None,
            LineStyle::Dashed => Some((sz.px(9.0).max(2), sz.px(6.0).max(2))),
            LineStyle::Dotted => Some((stroke as i32, (2 * stroke as i32 + 1).max(3))),
        }
    }
}

/// Strokes a polyline given in backend pixels, optionally dashed (`(on, off)` lengths in
/// pixels). The path is split at sharp turns: plotters' thick-line rasteriser joins segments by
/// intersecting their offset edges, which shoots long spikes at near-reversals (common in dense,
/// decimated data).
pub(super) fn stroke_path<DB: DrawingBackend>(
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

/// Reduces a polyline in pixels to at most four points per pixel column (the first, lowest,
/// highest and last point of the column, in their original order): what a screen can show
/// of a dense series, without the zig-zag of drawing every point.
pub(super) fn decimate_per_pixel(run: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(run.len().min(4096));
    let mut i = 0;
    while i < run.len() {
        let col = run[i].0.floor();
        let mut j = i;
        let (mut lo, mut hi) = (i, i);
        while j < run.len() && run[j].0.floor() == col {
            if run[j].1 < run[lo].1 {
                lo = j;
            }
            if run[j].1 > run[hi].1 {
                hi = j;
            }
            j += 1;
        }
        let mut keep = [i, lo, hi, j - 1];
        keep.sort_unstable();
        for (k, &idx) in keep.iter().enumerate() {
            if k == 0 || idx != keep[k - 1] {
                out.push(run[idx]);
            }
        }
        i = j;
    }
    out
}

/// One line of a panel: `y` against `t`.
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

/// Splits a series into runs of drawable points (in axis space) and decimates each run so the
/// whole series has at most about [`MAX_DRAWN_POINTS`] points.
pub(super) fn prepare_series(s: &Series, log: bool) -> Result<Vec<Vec<(f64, f64)>>> {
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
    let steps = s.style == LineStyle::Steps;
    for (&t, &y) in s.t.iter().zip(&s.y) {
        match (usable(t), to_axis(y, log)) {
            (true, Some(y)) => {
                // Zero-order hold: the previous value holds up to this sample.
                if let (true, Some(&(_, prev))) = (steps, current.last()) {
                    current.push((t, prev));
                }
                current.push((t, y));
            }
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

#[cfg(test)]
mod tests {
    use super::*;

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
    fn short_series_are_kept_whole() {
        let pts: Vec<(f64, f64)> = (0..10).map(|i| (f64::from(i), f64::from(i % 3))).collect();
        assert_eq!(decimate_min_max(&pts, 10), pts);
        // A budget below four is raised to four: the first and last point and one bucket over
        // points 1..=8 (y = 1, 2, 0, 1, 2, 0, 1, 2), which keeps its first maximum (t = 2) and
        // first minimum (t = 3) in their original order.
        let d = decimate_min_max(&pts, 1);
        assert_eq!(d, vec![(0.0, 0.0), (2.0, 2.0), (3.0, 0.0), (9.0, 0.0)]);
    }

    #[test]
    fn series_runs_break_at_unusable_values() {
        let s = Series {
            label: "s".into(),
            t: vec![0.0, 1.0, 2.0, 3.0, 4.0, 5.0],
            y: vec![1.0, -1.0, f64::NAN, 10.0, 1e301, 100.0],
            style: LineStyle::Solid,
            color: 0,
        };
        let lin = prepare_series(&s, false).unwrap();
        assert_eq!(
            lin,
            vec![
                vec![(0.0, 1.0), (1.0, -1.0)],
                vec![(3.0, 10.0)],
                vec![(5.0, 100.0)]
            ]
        );
        // On a log axis the non-positive value breaks the line too; values become log10.
        let log = prepare_series(&s, true).unwrap();
        assert_eq!(
            log,
            vec![vec![(0.0, 0.0)], vec![(3.0, 1.0)], vec![(5.0, 2.0)]]
        );
        let bad = Series { y: vec![1.0], ..s };
        assert!(prepare_series(&bad, false).is_err());
    }

    #[test]
    fn sharp_turns_split_the_path() {
        // Straight on, then a right angle (a turn by more than 60°: cos 90° = 0 < 0.5), then straight.
        let path = [(0, 0), (10, 0), (20, 0), (20, 10), (20, 20)];
        let parts = split_at_sharp_turns(&path);
        assert_eq!(
            parts,
            vec![
                vec![(0, 0), (10, 0), (20, 0)],
                vec![(20, 0), (20, 10), (20, 20)]
            ]
        );
        // A gentle 45° bend (cos = 0.71 ≥ 0.5) stays one piece.
        let gentle = [(0, 0), (10, 0), (20, 10)];
        assert_eq!(split_at_sharp_turns(&gentle), vec![gentle.to_vec()]);
    }

    #[test]
    fn dashes_alternate_on_and_off() {
        // 0..30 along x with 4 on, 6 off: on at [0, 4], [10, 14], [20, 24].
        let pieces = dash_pieces(&[(0, 0), (30, 0)], 4.0, 6.0);
        assert_eq!(
            pieces,
            vec![
                vec![(0, 0), (4, 0)],
                vec![(10, 0), (14, 0)],
                vec![(20, 0), (24, 0)]
            ]
        );
    }
}
