//! Drawing a laid-out chart exactly as planned: grid, bars, lines, dots, frame, legends and
//! every text box.

use anyhow::Result;
use plotters::coord::Shift;
use plotters::prelude::*;

use super::layout::{Layout, TextBox};
use super::plan::{line_width, PanelPlot, Planned};
use super::strokes::{stroke_path, LineStyle};
use super::style::Sizes;

/// Draws a [`Planned`] plot on `root`, exactly as planned.
pub(super) fn draw_planned<DB: DrawingBackend>(
    p: &impl Planned,
    root: &DrawingArea<DB, Shift>,
    sz: &Sizes,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let (w, h) = root.dim_in_pixel();
    let (layout, plots) = p.plan(sz, w, h)?;
    draw_layout(root, &layout, &plots, sz)
}

/// Draws a text box.
pub(super) fn draw_text<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    t: &TextBox,
    color: RGBColor,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let style = TextStyle::from(t.spec.font())
        .color(&color)
        .pos(t.spec.pos());
    root.draw(&Text::new(t.text.as_str(), t.spec.at, style))?;
    Ok(())
}

/// A pixel polyline as integer backend coordinates.
fn ipath(pts: &[(f64, f64)]) -> Vec<(i32, i32)> {
    pts.iter()
        .map(|&(x, y)| (x.round() as i32, y.round() as i32))
        .collect()
}

/// Draws a laid-out chart: grid, bars, lines, dots, frame, legends, then every text.
pub(super) fn draw_layout<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    layout: &Layout,
    plots: &[PanelPlot],
    sz: &Sizes,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let major = BLACK.mix(0.16).stroke_width(1);
    let minor = BLACK.mix(0.06).stroke_width(1);
    for (p, d) in layout.panels.iter().zip(plots) {
        let a = p.plot_area;
        let (ax0, ay0, ax1, ay1) = (
            a.x0.round() as i32,
            a.y0.round() as i32,
            a.x1.round() as i32,
            a.y1.round() as i32,
        );
        for (xs, ys, style) in [
            (&d.grid_minor.0, &d.grid_minor.1, minor),
            (&d.grid_major.0, &d.grid_major.1, major),
        ] {
            for &x in xs {
                let x = x.round() as i32;
                root.draw(&PathElement::new(vec![(x, ay0), (x, ay1)], style))?;
            }
            for &y in ys {
                let y = y.round() as i32;
                root.draw(&PathElement::new(vec![(ax0, y), (ax1, y)], style))?;
            }
        }
        for (r, c) in &d.bars {
            root.draw(&Rectangle::new(
                [
                    (r.x0.round() as i32, r.y0.round() as i32),
                    (r.x1.round() as i32, r.y1.round() as i32),
                ],
                c.filled(),
            ))?;
        }
        for s in &d.strokes {
            let style = s.color.stroke_width(s.width);
            let dash = s.style.dash(s.width, sz);
            for run in &s.runs {
                if let [single] = run.as_slice() {
                    let c = (single.0.round() as i32, single.1.round() as i32);
                    root.draw(&Circle::new(c, s.width + 1, s.color.filled()))?;
                } else {
                    stroke_path(root, &ipath(run), style, dash)?;
                }
            }
        }
        for &(c, r, color) in &d.dots {
            root.draw(&Circle::new(
                (c.0.round() as i32, c.1.round() as i32),
                r.round().max(1.0) as u32,
                color.filled(),
            ))?;
        }
        root.draw(&Rectangle::new(
            [(ax0, ay0), (ax1, ay1)],
            BLACK.mix(0.55).stroke_width(1),
        ))?;
        if let Some(l) = &p.legend {
            let r = l.rect;
            let ri = [
                (r.x0.round() as i32, r.y0.round() as i32),
                (r.x1.round() as i32, r.y1.round() as i32),
            ];
            root.draw(&Rectangle::new(ri, WHITE.mix(0.9).filled()))?;
            root.draw(&Rectangle::new(ri, BLACK.mix(0.35).stroke_width(1)))?;
            for ((x0, x1, y), (color, style)) in l.samples.iter().zip(&d.legend_keys) {
                let width = d.legend_width.unwrap_or(line_width(sz) + 1);
                let pts = if *style == LineStyle::Steps {
                    let xm = (x0 + x1) / 2.0;
                    let d = 4.0 * sz.s;
                    vec![(*x0, y + d), (xm, y + d), (xm, y - d), (*x1, y - d)]
                } else {
                    vec![(*x0, *y), (*x1, *y)]
                };
                stroke_path(
                    root,
                    &ipath(&pts),
                    color.stroke_width(width),
                    style.dash(width, sz),
                )?;
            }
            for t in &l.entries {
                draw_text(root, t, BLACK)?;
            }
        }
        for t in p.texts() {
            draw_text(root, t, BLACK)?;
        }
    }
    for t in &layout.title {
        draw_text(root, t, BLACK)?;
    }
    for t in &layout.extra {
        draw_text(root, t, RGBColor(110, 110, 110))?;
    }
    Ok(())
}
