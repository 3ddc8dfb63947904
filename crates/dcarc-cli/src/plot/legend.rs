//! The legend: its size, where it goes (a corner or side free of data, raising the y range when
//! that frees the top right), and drawing it in the house style.

use anyhow::Result;
use plotters::chart::ChartContext;
use plotters::coord::CoordTranslate;
use plotters::prelude::*;

use super::style::{font, text_width, Sizes};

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

/// The fraction `(fx, fy)` of a `plot_w` × `plot_h` plot area that a legend listing `labels`
/// covers, with a little air around it.
pub(super) fn legend_fraction(labels: &[&str], plot_w: f64, plot_h: f64, sz: &Sizes) -> (f64, f64) {
    let (lw, lh) = legend_box(labels, sz);
    ((lw + 6.0) / plot_w, (lh + 6.0 * sz.s) / plot_h)
}

/// Picks the legend position: top-right when it hides no data there, possibly after raising the
/// top of the y range a little; else the first free other spot; else top-right, raising the range
/// when the legend is not too tall. `hits([x0, x1, y0, y1], y_hi)` says whether data lie in that
/// box (axis coordinates) when the y range ends at `y_hi`; `raise(fy)` gives the `y_hi` that frees
/// the top `fy` fraction of the plot. Returns the position and the (possibly raised) `y_hi`.
pub(super) fn place_legend(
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
pub(super) fn runs_hit<'a>(
    mut runs: impl Iterator<Item = &'a Vec<(f64, f64)>>,
    r: [f64; 4],
) -> bool {
    runs.any(|run| match run.as_slice() {
        [p] => segment_hits(*p, *p, r),
        pts => pts.windows(2).any(|w| segment_hits(w[0], w[1], r)),
    })
}

/// Raises `y_hi` so that no point lies under a legend box occupying the top-right
/// `fx` × `fy` fraction of the plot; gives up when the legend is too large.
pub(super) fn make_room_for_legend(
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

/// Draws the legend of the labelled series of `chart` at `pos` on a translucent white box.
pub(super) fn draw_legend<'a, DB, CT>(
    chart: &mut ChartContext<'a, DB, CT>,
    pos: SeriesLabelPosition,
    sz: &Sizes,
) -> Result<()>
where
    DB: DrawingBackend + 'a,
    DB::ErrorType: 'static,
    CT: CoordTranslate,
{
    chart
        .configure_series_labels()
        .position(pos)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK.mix(0.35))
        .label_font(font(sz.legend))
        .legend_area_size(sz.px(34.0))
        .margin(sz.px(8.0))
        .draw()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segments_meet_boxes() {
        let r = [0.0, 1.0, 0.0, 1.0];
        assert!(segment_hits((-1.0, 0.5), (2.0, 0.5), r), "crosses the box");
        assert!(!segment_hits((-1.0, 2.0), (2.0, 2.0), r), "passes above");
        assert!(segment_hits((0.5, 0.5), (0.5, 0.5), r), "a point inside");
        assert!(
            !segment_hits((1.5, 0.0), (3.0, -1.0), r),
            "right of the box"
        );
        assert!(
            segment_hits((-0.5, 0.5), (0.5, 1.5), r),
            "cuts the top-left corner"
        );
    }

    #[test]
    fn legend_goes_where_it_hides_no_data() {
        // A line at y = 0.95 across x ∈ [0, 10] with y ∈ [0, 1]; the legend takes 30 % × 20 %.
        let runs = [vec![(0.0, 0.95), (10.0, 0.95)]];
        let (x, y, frac) = ((0.0, 10.0), (0.0, 1.0), (0.3, 0.2));
        let hits = |r| runs_hit(runs.iter(), r);

        // Not allowed to raise the range: the top corners are taken, the middle right is free.
        let (pos, top) = place_legend(hits, |_| y.1, x, y, frac);
        assert_eq!((pos, top), (SeriesLabelPosition::MiddleRight, 1.0));

        // Raising the top so that the box (20 % + 2 % air) starts at 0.95:
        // y_hi = 0.95 / (1 − 0.22) = 1.2179…, and then the top right is free.
        let raise = |fy| make_room_for_legend(runs[0].iter().copied(), x, y, (frac.0, fy));
        let needed = raise(frac.1);
        assert!((needed * (1.0 - 0.22) - 0.95).abs() < 1e-12, "{needed}");
        let (pos, top) = place_legend(hits, raise, x, y, frac);
        assert_eq!((pos, top), (SeriesLabelPosition::UpperRight, needed));

        // A legend too large to place gives the top right, unraised.
        let (pos, top) = place_legend(hits, raise, x, y, (0.3, 0.97));
        assert_eq!((pos, top), (SeriesLabelPosition::UpperRight, 1.0));
    }
}
