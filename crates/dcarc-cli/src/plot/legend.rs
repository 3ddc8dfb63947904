//! Legends: their size, their entries laid out at a corner, and where in a plot area one goes
//! (the corner, or mid-height side, that hides the fewest drawn segments, or the y range
//! stretched to free one).

use plotters::style::text_anchor::HPos;

use super::layout::{
    hbox_centred, polyline_hit_count, text_height, text_width, LegendLayout, Rect,
};
use super::plan::Map;
use super::style::Sizes;

/// Sizes of a legend: `(width, height, line height, sample length, padding)`.
pub(super) fn legend_size(labels: &[String], sz: &Sizes) -> (f64, f64, f64, f64, f64) {
    let pad = 6.0 * sz.s;
    let line_h = text_height(sz.legend, false) * 1.15;
    let sample = 26.0 * sz.s;
    let text_w = labels
        .iter()
        .map(|l| text_width(l, sz.legend, false))
        .fold(0.0, f64::max);
    (
        text_w + sample + 3.0 * pad,
        labels.len() as f64 * line_h + 2.0 * pad - (line_h - text_height(sz.legend, false)),
        line_h,
        sample,
        pad,
    )
}

/// A legend laid out with its top-left corner at `(x0, y0)`.
pub(super) fn legend_at(
    labels: &[String],
    x0: f64,
    y0: f64,
    inside: bool,
    sz: &Sizes,
) -> LegendLayout {
    let (w, h, line_h, sample, pad) = legend_size(labels, sz);
    let th = text_height(sz.legend, false);
    let mut entries = Vec::new();
    let mut samples = Vec::new();
    for (i, l) in labels.iter().enumerate() {
        let cy = y0 + pad + i as f64 * line_h + th / 2.0;
        samples.push((x0 + pad, x0 + pad + sample, cy));
        entries.push(hbox_centred(
            l,
            sz.legend,
            false,
            x0 + 2.0 * pad + sample,
            cy,
            HPos::Left,
        ));
    }
    LegendLayout {
        rect: Rect::new(x0, y0, x0 + w, y0 + h),
        entries,
        inside,
        samples,
    }
}

/// Where a legend of `size` goes in `area`: the corner (or mid-height side) whose box meets the
/// fewest drawn segments (preferring upper right, upper left, lower right, lower left, middle
/// right, middle left on ties), or, when every one
/// meets some, the top or bottom corner freed by the smallest stretch of the y range (stretching
/// so that the data keep at least 55 % of the height). `runs` are the axis-space runs; returns
/// the legend's box and the y range, or `None` when no corner can be freed.
pub(super) fn place_legend(
    runs: &[&[(f64, f64)]],
    area: Rect,
    x: (f64, f64),
    y: (f64, f64),
    (w, h): (f64, f64),
    inset: f64,
) -> Option<(Rect, (f64, f64))> {
    if w + 2.0 * inset > area.w() || h + 2.0 * inset > area.h() {
        return None;
    }
    let corners = |a: Rect| {
        let ym = (a.y0 + a.y1 - h) / 2.0;
        [
            Rect::new(
                a.x1 - inset - w,
                a.y0 + inset,
                a.x1 - inset,
                a.y0 + inset + h,
            ),
            Rect::new(
                a.x0 + inset,
                a.y0 + inset,
                a.x0 + inset + w,
                a.y0 + inset + h,
            ),
            Rect::new(
                a.x1 - inset - w,
                a.y1 - inset - h,
                a.x1 - inset,
                a.y1 - inset,
            ),
            Rect::new(
                a.x0 + inset,
                a.y1 - inset - h,
                a.x0 + inset + w,
                a.y1 - inset,
            ),
            // Mid-height on either side: free when the data leave a band empty.
            Rect::new(a.x1 - inset - w, ym, a.x1 - inset, ym + h),
            Rect::new(a.x0 + inset, ym, a.x0 + inset + w, ym + h),
        ]
    };
    let hits = |y: (f64, f64), r: &Rect| -> usize {
        let m = Map { area, x, y };
        runs.iter()
            .map(|run| polyline_hit_count(&m.run(run), &r.grown(2.0)))
            .sum()
    };
    let boxes = corners(area);
    let counts: Vec<usize> = boxes.iter().map(|r| hits(y, r)).collect();
    let best = (0..boxes.len()).min_by_key(|&i| counts[i]).unwrap_or(0);
    if counts[best] == 0 {
        return Some((boxes[best], y));
    }
    // Stretch the range: the data under a top (bottom) corner's columns must end below (above)
    // the legend, with a little air.
    let f = (h + 2.0 * inset + 4.0) / area.h();
    if f > 0.45 {
        return None;
    }
    let mut options: Vec<(f64, Rect, (f64, f64))> = Vec::new();
    let m0 = Map { area, x, y };
    for (i, r) in boxes.iter().take(4).enumerate() {
        let top = i < 2;
        let cols = |px: f64| px >= r.x0 - 3.0 && px <= r.x1 + 3.0;
        let ys = runs
            .iter()
            .flat_map(|run| run.iter())
            .filter(|&&(xv, _)| cols(m0.px_x(xv)))
            .map(|&(_, yv)| yv);
        let new = if top {
            let peak = ys.fold(f64::NEG_INFINITY, f64::max);
            if !peak.is_finite() {
                continue;
            }
            (y.0, ((peak - f * y.0) / (1.0 - f)).max(y.1))
        } else {
            let low = ys.fold(f64::INFINITY, f64::min);
            if !low.is_finite() {
                continue;
            }
            (((low - f * y.1) / (1.0 - f)).min(y.0), y.1)
        };
        let span = new.1 - new.0;
        let new = if top {
            (new.0, new.1 + span * 0.01)
        } else {
            (new.0 - span * 0.01, new.1)
        };
        if hits(new, r) == 0 {
            options.push(((new.1 - new.0) - (y.1 - y.0), *r, new));
        }
    }
    options
        .into_iter()
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, r, y)| (r, y))
}
