//! The text boxes around a plot area: the image title, the y description, the tick labels
//! (thinned where they would touch).

use plotters::style::text_anchor::HPos;

use super::axes::Ticks;
use super::layout::{fit_text, hbox, hbox_centred, text_height, vbox, TextBox};
use super::plan::Map;
use super::style::Sizes;

/// Drops the tick labels that would overlap the previous kept one.
pub(super) fn thin_labels(boxes: Vec<TextBox>) -> Vec<TextBox> {
    let mut out: Vec<TextBox> = Vec::new();
    for b in boxes {
        if out
            .last()
            .is_some_and(|p| p.rect.grown(2.0).overlaps(&b.rect))
        {
            continue;
        }
        out.push(b);
    }
    out
}

/// The title lines of an image `w` pixels wide, from `top`; returns them and their bottom.
pub(super) fn title_lines(title: &str, w: f64, top: f64, sz: &Sizes) -> (Vec<TextBox>, f64) {
    let margin = 12.0 * sz.s;
    let (lines, size) = fit_text(title, sz.title, sz.title * 0.75, true, w - 2.0 * margin, 2);
    let lh = text_height(size, true) * 1.1;
    let boxes: Vec<TextBox> = lines
        .iter()
        .enumerate()
        .map(|(i, l)| hbox(l, size, true, w / 2.0, top + i as f64 * lh, HPos::Center))
        .collect();
    let bottom = boxes.last().map_or(top, |b| b.rect.y1);
    (boxes, bottom)
}

/// The y description of a panel, fitted to `length` pixels, as rotated lines in a column
/// starting at `x0`; `None` for the line sizes if it is empty.
pub(super) fn y_label_lines(text: &str, length: f64, sz: &Sizes) -> (Vec<String>, f64) {
    fit_text(text, sz.label, sz.label * 0.8, false, length, 2)
}

/// Width of the y-description column for lines at `size`.
pub(super) fn y_label_col(lines: usize, size: f64) -> f64 {
    lines as f64 * text_height(size, false) * 1.05
}

/// Rotated boxes for `lines`, in a column starting at `x0`, centred on `cy`.
pub(super) fn y_label_boxes(lines: &[String], size: f64, x0: f64, cy: f64) -> Vec<TextBox> {
    let lh = text_height(size, false) * 1.05;
    lines
        .iter()
        .enumerate()
        .map(|(i, l)| vbox(l, size, x0 + (i as f64 + 0.5) * lh, cy))
        .collect()
}

/// The y tick labels of a panel, right-aligned at `x`.
pub(super) fn y_tick_boxes(ticks: &Ticks, m: &Map, x: f64, sz: &Sizes) -> Vec<TextBox> {
    let mut b: Vec<TextBox> = ticks
        .major
        .iter()
        .map(|t| hbox_centred(&t.label, sz.tick, false, x, m.px_y(t.pos), HPos::Right))
        .collect();
    // Bottom to top, so that thinning keeps the lowest label.
    b.sort_by(|p, q| q.rect.y0.total_cmp(&p.rect.y0));
    thin_labels(b)
}

/// The x tick labels under a plot area, their tops at `top`.
pub(super) fn x_tick_boxes(ticks: &Ticks, m: &Map, top: f64, sz: &Sizes) -> Vec<TextBox> {
    thin_labels(
        ticks
            .major
            .iter()
            .map(|t| hbox(&t.label, sz.tick, false, m.px_x(t.pos), top, HPos::Center))
            .collect(),
    )
}
