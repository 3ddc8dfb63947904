//! Where everything of a chart goes, in pixels, computed before anything is drawn: the boxes
//! of every text (measured with the font the renderer draws with), the plot areas and the
//! legends. [`Layout::problems`] checks that the boxes fit the canvas and do not collide.
//!
//! Text metrics: widths are plotters' own estimate (the advance widths of the embedded DejaVu
//! Sans, the same call the renderer makes to anchor the text), heights the font's ascent and
//! descent at that size (read from the same font data with `ab_glyph`, which plotters uses to
//! rasterise). The renderer puts the baseline half a font size below a top-anchored position;
//! [`TextSpec::draw_pos`] undoes that, so the drawn ink lies inside the computed box.

use std::sync::OnceLock;

use ab_glyph::{Font, FontRef, ScaleFont};
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::FontTransform;

use super::style::{bold_font, font};

/// An axis-aligned box in image pixels (y grows downwards).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rect {
    /// Left edge.
    pub x0: f64,
    /// Top edge.
    pub y0: f64,
    /// Right edge.
    pub x1: f64,
    /// Bottom edge.
    pub y1: f64,
}

impl Rect {
    /// The box with these edges.
    pub fn new(x0: f64, y0: f64, x1: f64, y1: f64) -> Self {
        Rect { x0, y0, x1, y1 }
    }

    /// Width.
    pub fn w(&self) -> f64 {
        self.x1 - self.x0
    }

    /// Height.
    pub fn h(&self) -> f64 {
        self.y1 - self.y0
    }

    /// Whether the two boxes share an area (touching edges do not count).
    pub fn overlaps(&self, o: &Rect) -> bool {
        self.x0 < o.x1 - 0.5 && o.x0 < self.x1 - 0.5 && self.y0 < o.y1 - 0.5 && o.y0 < self.y1 - 0.5
    }

    /// Whether `o` lies inside this box (half a pixel of rounding allowed).
    pub fn contains(&self, o: &Rect) -> bool {
        o.x0 >= self.x0 - 0.5
            && o.x1 <= self.x1 + 0.5
            && o.y0 >= self.y0 - 0.5
            && o.y1 <= self.y1 + 0.5
    }

    /// The box grown by `d` on every side.
    pub fn grown(&self, d: f64) -> Rect {
        Rect::new(self.x0 - d, self.y0 - d, self.x1 + d, self.y1 + d)
    }
}

/// One drawn text and the box its ink occupies.
#[derive(Debug, Clone, PartialEq)]
pub struct TextBox {
    /// The text.
    pub text: String,
    /// Where it is drawn.
    pub rect: Rect,
    /// How to draw it (font size, weight, anchor).
    pub(super) spec: TextSpec,
}

/// How a text is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct TextSpec {
    /// Font size.
    pub(super) size: f64,
    /// Bold face.
    pub(super) bold: bool,
    /// Read bottom to top (a y-axis description).
    pub(super) rotated: bool,
    /// The anchor point handed to plotters.
    pub(super) at: (i32, i32),
    /// The anchor: horizontal alignment (`-1` left, `0` centre, `1` right) and whether the
    /// anchor is the vertical centre (else the top).
    pub(super) anchor: (i8, bool),
}

impl TextSpec {
    /// The anchor position handed to plotters.
    pub(super) fn pos(&self) -> Pos {
        let h = match self.anchor.0 {
            -1 => HPos::Left,
            0 => HPos::Center,
            _ => HPos::Right,
        };
        Pos::new(
            h,
            if self.anchor.1 {
                VPos::Center
            } else {
                VPos::Top
            },
        )
    }

    /// The font.
    pub(super) fn font(&self) -> plotters::style::FontDesc<'static> {
        let f = if self.bold {
            bold_font(self.size)
        } else {
            font(self.size)
        };
        if self.rotated {
            f.transform(FontTransform::Rotate270)
        } else {
            f
        }
    }
}

/// The legend of a panel.
#[derive(Debug, Clone, PartialEq)]
pub struct LegendLayout {
    /// The legend's frame.
    pub rect: Rect,
    /// Its texts.
    pub entries: Vec<TextBox>,
    /// `true` inside the plot area (a corner free of data), `false` right of it.
    pub inside: bool,
    /// Where each entry's line sample is drawn: `(x0, x1, y)`.
    pub(super) samples: Vec<(f64, f64, f64)>,
}

/// One panel of a chart: its plot area and every box drawn around it.
#[derive(Debug, Clone, PartialEq)]
pub struct PanelLayout {
    /// The plot area (inside the axes).
    pub plot_area: Rect,
    /// The panel title (above the plot area).
    pub title: Option<TextBox>,
    /// The y-axis description (one or two rotated lines).
    pub y_label: Vec<TextBox>,
    /// The y tick labels.
    pub y_ticks: Vec<TextBox>,
    /// The x tick labels (bottom panel, or every panel of a bar chart).
    pub x_ticks: Vec<TextBox>,
    /// The x-axis description (bottom panel).
    pub x_label: Option<TextBox>,
    /// The legend, if the panel has labelled series.
    pub legend: Option<LegendLayout>,
    /// Every drawn line, in pixels, after decimation (what a legend must not hide).
    pub drawn: Vec<Vec<(f64, f64)>>,
}

impl PanelLayout {
    /// Every text box of the panel except the legend's.
    pub fn texts(&self) -> impl Iterator<Item = &TextBox> {
        self.title
            .iter()
            .chain(&self.y_label)
            .chain(&self.y_ticks)
            .chain(&self.x_ticks)
            .chain(&self.x_label)
    }
}

/// The layout of a whole image.
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    /// The image.
    pub canvas: Rect,
    /// The image title (one or two lines).
    pub title: Vec<TextBox>,
    /// The panels, top to bottom.
    pub panels: Vec<PanelLayout>,
    /// Other texts (colour-bar ticks, ...).
    pub extra: Vec<TextBox>,
}

impl Layout {
    /// Every text box, with the index of the legend it belongs to (if any).
    fn all_texts(&self) -> Vec<(&TextBox, Option<usize>)> {
        let mut v: Vec<(&TextBox, Option<usize>)> = self.title.iter().map(|t| (t, None)).collect();
        v.extend(self.extra.iter().map(|t| (t, None)));
        for (i, p) in self.panels.iter().enumerate() {
            v.extend(p.texts().map(|t| (t, None)));
            if let Some(l) = &p.legend {
                v.extend(l.entries.iter().map(|t| (t, Some(i))));
            }
        }
        v
    }

    /// What is wrong with the layout, one sentence per problem (empty: nothing).
    ///
    /// Checks that every text box and legend lies inside the canvas; that no two text boxes
    /// overlap; that a legend lies inside its plot area (or, outside, overlaps no plot area),
    /// hides none of its panel's drawn lines and covers no text but its own; that a y-axis
    /// description is no taller than its plot area.
    pub fn problems(&self) -> Vec<String> {
        let mut out = Vec::new();
        let texts = self.all_texts();
        for (t, _) in &texts {
            if !self.canvas.contains(&t.rect) {
                out.push(format!(
                    "text '{}' at {:?} leaves the canvas {:?}",
                    t.text, t.rect, self.canvas
                ));
            }
        }
        for (i, (a, la)) in texts.iter().enumerate() {
            for (b, lb) in &texts[i + 1..] {
                if la.is_some() && la == lb {
                    continue;
                }
                if a.rect.overlaps(&b.rect) {
                    out.push(format!(
                        "text '{}' {:?} overlaps text '{}' {:?}",
                        a.text, a.rect, b.text, b.rect
                    ));
                }
            }
        }
        for (i, p) in self.panels.iter().enumerate() {
            for l in &p.y_label {
                if l.rect.y0 < p.plot_area.y0 - 0.5 || l.rect.y1 > p.plot_area.y1 + 0.5 {
                    out.push(format!(
                        "panel {i}: y label '{}' ({:.0} px) is taller than its plot area ({:.0} px)",
                        l.text,
                        l.rect.h(),
                        p.plot_area.h()
                    ));
                }
            }
            let Some(leg) = &p.legend else { continue };
            if !self.canvas.contains(&leg.rect) {
                out.push(format!(
                    "panel {i}: legend {:?} leaves the canvas",
                    leg.rect
                ));
            }
            if leg.inside && !p.plot_area.contains(&leg.rect) {
                out.push(format!(
                    "panel {i}: legend {:?} leaves its plot area {:?}",
                    leg.rect, p.plot_area
                ));
            }
            for (j, q) in self.panels.iter().enumerate() {
                if (j != i || !leg.inside) && leg.rect.overlaps(&q.plot_area) {
                    out.push(format!(
                        "panel {i}: legend overlaps the plot area of panel {j}"
                    ));
                }
            }
            for (t, owner) in &texts {
                if *owner != Some(i) && leg.rect.overlaps(&t.rect) {
                    out.push(format!("panel {i}: legend overlaps text '{}'", t.text));
                }
            }
            let hidden = p
                .drawn
                .iter()
                .filter(|run| polyline_hits(run, &leg.rect))
                .count();
            if hidden > 0 {
                out.push(format!(
                    "panel {i}: legend {:?} hides {hidden} drawn line(s)",
                    leg.rect
                ));
            }
        }
        out
    }
}

/// Whether the segment `a`–`b` meets the box `r` (Liang–Barsky clipping).
pub(super) fn segment_hits(a: (f64, f64), b: (f64, f64), r: &Rect) -> bool {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let mut t0: f64 = 0.0;
    let mut t1: f64 = 1.0;
    for (p, q) in [
        (-dx, a.0 - r.x0),
        (dx, r.x1 - a.0),
        (-dy, a.1 - r.y0),
        (dy, r.y1 - a.1),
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

/// Number of segments (or single points) of the pixel polyline `run` that meet `r`.
pub(super) fn polyline_hit_count(run: &[(f64, f64)], r: &Rect) -> usize {
    match run {
        [] => 0,
        [p] => usize::from(segment_hits(*p, *p, r)),
        pts => pts
            .windows(2)
            .filter(|w| segment_hits(w[0], w[1], r))
            .count(),
    }
}

/// Whether the pixel polyline `run` meets `r`.
pub(super) fn polyline_hits(run: &[(f64, f64)], r: &Rect) -> bool {
    polyline_hit_count(run, r) > 0
}

/// The embedded font's `(ascent, descent)` per pixel of font size (descent positive).
fn vertical_metrics(bold: bool) -> (f64, f64) {
    static M: OnceLock<[(f64, f64); 2]> = OnceLock::new();
    let m = M.get_or_init(|| {
        let one = |bytes: &'static [u8]| {
            FontRef::try_from_slice(bytes).map_or((0.8, 0.2), |f| {
                let s = f.as_scaled(1000.0);
                (
                    f64::from(s.ascent()) / 1000.0,
                    -f64::from(s.descent()) / 1000.0,
                )
            })
        };
        [one(dejavu::sans::regular()), one(dejavu::sans::bold())]
    });
    m[usize::from(bold)]
}

/// plotters' layout box of `text`: `(width, height)` in pixels, as the renderer computes it.
fn layout_box(text: &str, size: f64, bold: bool) -> (i32, i32) {
    let f = if bold { bold_font(size) } else { font(size) };
    f.box_size(text)
        .map(|(w, h)| (w as i32, h as i32))
        .unwrap_or((
            (text.chars().count() as f64 * size * 0.6) as i32,
            (size / 1.24) as i32,
        ))
}

/// Width of `text` in pixels.
pub(super) fn text_width(text: &str, size: f64, bold: bool) -> f64 {
    f64::from(layout_box(text, size, bold).0)
}

/// Height of a line of text (ascent + descent) in pixels.
pub(super) fn text_height(size: f64, bold: bool) -> f64 {
    let (a, d) = vertical_metrics(bold);
    (a + d) * size
}

/// A horizontal text whose ink box has its top at `top` and is aligned at `x` by `h`.
pub(super) fn hbox(text: &str, size: f64, bold: bool, x: f64, top: f64, h: HPos) -> TextBox {
    let (w, _) = layout_box(text, size, bold);
    let (asc, desc) = vertical_metrics(bold);
    let xi = x.round() as i32;
    let x0 = match h {
        HPos::Left => xi,
        HPos::Center => xi - w / 2,
        HPos::Right => xi - w,
    };
    // plotters puts the baseline size/2 below a top-anchored point.
    let at_y = (top + asc * size - size / 2.0).round() as i32;
    let baseline = f64::from(at_y) + (size / 2.0).trunc();
    TextBox {
        text: text.to_string(),
        rect: Rect::new(
            f64::from(x0),
            baseline - asc * size,
            f64::from(x0 + w),
            baseline + desc * size,
        ),
        spec: TextSpec {
            size,
            bold,
            rotated: false,
            at: (xi, at_y),
            anchor: (
                match h {
                    HPos::Left => -1,
                    HPos::Center => 0,
                    HPos::Right => 1,
                },
                false,
            ),
        },
    }
}

/// A horizontal text vertically centred (by its ink box) on `cy`.
pub(super) fn hbox_centred(text: &str, size: f64, bold: bool, x: f64, cy: f64, h: HPos) -> TextBox {
    hbox(text, size, bold, x, cy - text_height(size, bold) / 2.0, h)
}

/// A text read bottom to top, centred on `(cx, cy)` by its ink box.
pub(super) fn vbox(text: &str, size: f64, cx: f64, cy: f64) -> TextBox {
    let (w, h) = layout_box(text, size, false);
    let (asc, desc) = vertical_metrics(false);
    // Unrotated, relative to the anchor: u ∈ [−w/2, w − w/2], v (down) ∈ [dy + s/2 − asc, dy + s/2 + desc]
    // with dy = −h/2; Rotate270 maps (u, v) to (v, −u).
    let dy = f64::from(-h / 2);
    let half = (size / 2.0).trunc();
    let v0 = dy + half - asc * size;
    let v1 = dy + half + desc * size;
    // Centre the ink horizontally on cx.
    let shift = -(v0 + v1) / 2.0;
    let at = ((cx + shift).round() as i32, cy.round() as i32);
    let (ax, ay) = (f64::from(at.0), f64::from(at.1));
    let dx = f64::from(-w / 2);
    TextBox {
        text: text.to_string(),
        rect: Rect::new(ax + v0, ay - (f64::from(w) + dx), ax + v1, ay - dx),
        spec: TextSpec {
            size,
            bold: false,
            rotated: true,
            at,
            anchor: (0, true),
        },
    }
}

/// Fits `text` into at most `max_lines` lines no wider than `width` pixels: first at `size`,
/// then at smaller sizes down to `min_size`, wrapping at spaces, and as a last resort cutting
/// the last line with an ellipsis. Returns the lines and the size used.
pub(super) fn fit_text(
    text: &str,
    size: f64,
    min_size: f64,
    bold: bool,
    width: f64,
    max_lines: usize,
) -> (Vec<String>, f64) {
    let text = text.trim();
    if text.is_empty() {
        return (Vec::new(), size);
    }
    let fits = |s: &str, sz: f64| text_width(s, sz, bold) <= width;
    let mut sz = size;
    loop {
        if fits(text, sz) {
            return (vec![text.to_string()], sz);
        }
        if sz <= min_size {
            break;
        }
        sz = (sz * 0.93).max(min_size);
    }
    let sz = min_size;
    // Greedy word wrap at the smallest size.
    let mut lines: Vec<String> = Vec::new();
    let mut cur = String::new();
    for word in text.split_whitespace() {
        let cand = if cur.is_empty() {
            word.to_string()
        } else {
            format!("{cur} {word}")
        };
        if fits(&cand, sz) || cur.is_empty() {
            cur = cand;
        } else {
            lines.push(std::mem::replace(&mut cur, word.to_string()));
        }
    }
    lines.push(cur);
    if lines.len() > max_lines.max(1) {
        let rest = lines.split_off(max_lines.max(1) - 1).join(" ");
        lines.push(rest);
    }
    for l in &mut lines {
        if !fits(l, sz) {
            *l = ellipsize(l, sz, bold, width);
        }
    }
    (lines, sz)
}

/// `text` cut (with "…") to fit `width` pixels.
pub(super) fn ellipsize(text: &str, size: f64, bold: bool, width: f64) -> String {
    if text_width(text, size, bold) <= width {
        return text.to_string();
    }
    let chars: Vec<char> = text.chars().collect();
    for n in (0..chars.len()).rev() {
        let s: String = chars[..n].iter().collect::<String>().trim_end().to_string() + "…";
        if text_width(&s, size, bold) <= width {
            return s;
        }
    }
    String::new()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn boxes_overlap_and_contain() {
        let a = Rect::new(0.0, 0.0, 10.0, 10.0);
        assert!(a.overlaps(&Rect::new(5.0, 5.0, 15.0, 15.0)));
        assert!(
            !a.overlaps(&Rect::new(10.0, 0.0, 20.0, 10.0)),
            "touching edges"
        );
        assert!(a.contains(&Rect::new(1.0, 1.0, 9.0, 9.0)));
        assert!(!a.contains(&Rect::new(1.0, 1.0, 12.0, 9.0)));
    }

    #[test]
    fn text_is_fitted_wrapped_and_cut() {
        super::super::style::ensure_fonts().unwrap();
        let long = "a fairly long title that cannot fit into a narrow image at all";
        let w = text_width(long, 20.0, false);
        let (lines, sz) = fit_text(long, 20.0, 16.0, false, w + 1.0, 2);
        assert_eq!((lines.len(), sz), (1, 20.0));
        let (lines, sz) = fit_text(long, 20.0, 16.0, false, w * 0.9, 2);
        assert_eq!(lines.len(), 1, "shrinking by 10 % suffices: {lines:?}");
        assert!((16.0..20.0).contains(&sz));
        let (lines, sz) = fit_text(long, 20.0, 16.0, false, w * 0.5, 2);
        assert_eq!((lines.len(), sz), (2, 16.0), "{lines:?}");
        assert!(lines.iter().all(|l| text_width(l, sz, false) <= w * 0.5));
        let (lines, _) = fit_text(long, 20.0, 16.0, false, w * 0.2, 2);
        assert_eq!(lines.len(), 2);
        assert!(lines[1].ends_with('…'), "{lines:?}");
        // A box is as wide as the text and as tall as the font's ascent + descent.
        let b = hbox("Hello", 20.0, false, 100.0, 50.0, HPos::Center);
        assert!((b.rect.w() - text_width("Hello", 20.0, false)).abs() < 1e-9);
        assert!((b.rect.h() - text_height(20.0, false)).abs() < 1e-9);
        assert!((b.rect.y0 - 50.0).abs() <= 0.5 + 1e-9, "{:?}", b.rect);
        // A rotated box swaps the sides.
        let v = vbox("Hello", 20.0, 30.0, 200.0);
        assert!((v.rect.h() - text_width("Hello", 20.0, false)).abs() < 1e-9);
        assert!((v.rect.w() - text_height(20.0, false)).abs() < 1e-9);
        assert!(((v.rect.x0 + v.rect.x1) / 2.0 - 30.0).abs() <= 0.5 + 1e-9);
    }
}
