//! Rendering tests: every kind of plot to both formats, degenerate data, and the errors that
//! replace panics.

use std::path::{Path, PathBuf};

use super::*;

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
        ("fig.png", render(&fig, &dir.file("fig.png"), 800, 600)),
        ("fig.svg", render(&fig, &dir.file("fig.svg"), 800, 600)),
        ("bars.png", render(&bars, &dir.file("bars.png"), 640, 480)),
        ("bars.svg", render(&bars, &dir.file("bars.svg"), 640, 480)),
        ("map.png", render(&map, &dir.file("map.png"), 640, 480)),
        ("map.svg", render(&map, &dir.file("map.svg"), 640, 480)),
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
    render(&sample_figure(500), &path, 800, 600).unwrap();
    let svg = std::fs::read_to_string(&path).unwrap();
    for label in ["tracking error", "envelope", "envelope (log)", "time [s]"] {
        assert!(svg.contains(label), "SVG lacks text '{label}'");
    }
    let bpath = dir.file("bars.svg");
    render(&sample_bars(), &bpath, 640, 480).unwrap();
    let svg = std::fs::read_to_string(&bpath).unwrap();
    for label in ["ARC", "DCARC", "nominal", "fault"] {
        assert!(svg.contains(label), "bar SVG lacks text '{label}'");
    }
}

#[test]
fn large_series_render() {
    let dir = TempDir::new("large");
    let start = std::time::Instant::now();
    render(&sample_figure(1_000_000), &dir.file("big.png"), 1200, 900).unwrap();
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
    render(&fig, &dir.file("d.png"), 800, 1200).unwrap();
    render(&fig, &dir.file("d.svg"), 800, 1200).unwrap();
    let only_nan = Figure {
        title: "nan".into(),
        x_label: "t".into(),
        panels: vec![panel(vec![nan], false)],
    };
    render(&only_nan, &dir.file("nan.png"), 400, 300).unwrap();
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
    assert!(render(&mismatched, &dir.file("m.png"), 400, 300).is_err());
    assert!(render(&Figure::default(), &dir.file("e.png"), 400, 300).is_err());
    assert!(render(&only_nan, &dir.file("z.png"), 0, 0).is_err());
    assert!(render(&only_nan, &dir.file("huge.png"), u32::MAX, u32::MAX).is_err());
    assert!(render(&only_nan, &dir.file("nan.jpg"), 400, 300).is_err());
    let many = Figure {
        panels: vec![Panel::default(); 100],
        ..Figure::default()
    };
    assert!(render(&many, &dir.file("many.png"), 400, 300).is_err());
    assert!(render(&only_nan, &dir.0.join("missing/dir/x.png"), 400, 300).is_err());

    // Bars and heat maps with awkward data.
    let mut bars = sample_bars();
    bars.values = vec![vec![f64::NAN; 3], vec![-1.0, 0.0, f64::INFINITY]];
    bars.log_y = true;
    render(&bars, &dir.file("b.png"), 400, 300).unwrap();
    bars.log_y = false;
    render(&bars, &dir.file("b.svg"), 400, 300).unwrap();
    bars.values.pop();
    assert!(render(&bars, &dir.file("b2.png"), 400, 300).is_err());
    let mut map = sample_heatmap();
    map.values = vec![vec![f64::NAN; 4]; 3];
    render(&map, &dir.file("h.png"), 400, 300).unwrap();
    map.values = vec![vec![5.0; 4]; 3];
    map.log_color = false;
    render(&map, &dir.file("h.svg"), 400, 300).unwrap();
    map.values.pop();
    assert!(render(&map, &dir.file("h2.png"), 400, 300).is_err());
}

#[test]
fn format_follows_the_extension() {
    let dir = TempDir::new("format");
    let fig = sample_figure(100);
    render(&fig, &dir.file("upper.PNG"), 400, 300).unwrap();
    let png = std::fs::read(dir.file("upper.PNG")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    render(&fig, &dir.file("upper.Svg"), 400, 300).unwrap();
    let svg = std::fs::read_to_string(dir.file("upper.Svg")).unwrap();
    assert!(
        svg.starts_with("<svg"),
        "not an SVG: {}",
        &svg[..svg.len().min(40)]
    );

    let err = render(&fig, &dir.file("plot.jpg"), 400, 300).unwrap_err();
    let msg = format!("{err:#}");
    assert!(
        msg.contains("'.jpg'") && msg.contains("use .png or .svg"),
        "{msg}"
    );
    let err = render(&fig, &dir.file("plot"), 400, 300).unwrap_err();
    assert!(format!("{err:#}").contains("no extension"), "{err:#}");
    assert!(!dir.file("plot.jpg").exists() && !dir.file("plot").exists());
}

#[test]
fn the_layout_check_can_fail() {
    style::ensure_fonts().unwrap();
    let (w, h) = (800, 600);
    let mut fig = sample_figure(500);
    fig.title = "A deliberately over-long title that names everything: the scenario, the law, \
                 the mode, the sample period, the noise level and the seed of every run"
        .into();
    // Fitted, the long title passes (it is shrunk, wrapped and cut).
    let good = fig.layout(w, h).unwrap();
    assert!(good.problems().is_empty(), "{:?}", good.problems());
    assert!(good.title.len() <= 2);

    // The same title unfitted, at the title size: detected.
    let sz = Sizes::new(w, h);
    let mut bad = good.clone();
    bad.title = vec![layout::hbox(
        &fig.title,
        sz.title,
        true,
        f64::from(w) / 2.0,
        8.0,
        plotters::style::text_anchor::HPos::Center,
    )];
    let p = bad.problems();
    assert!(p.iter().any(|m| m.contains("leaves the canvas")), "{p:?}");

    // A legend moved onto the data: detected.
    let mut bad = good.clone();
    let panel = &mut bad.panels[0];
    let legend = panel.legend.as_mut().unwrap();
    let (lw, lh) = (legend.rect.w(), legend.rect.h());
    let mid = panel.drawn[0][panel.drawn[0].len() / 2];
    legend.rect = layout::Rect::new(
        mid.0 - lw / 2.0,
        mid.1 - lh / 2.0,
        mid.0 + lw / 2.0,
        mid.1 + lh / 2.0,
    );
    let p = bad.problems();
    assert!(p.iter().any(|m| m.contains("hides")), "{p:?}");

    // A y label taller than its panel, and two overlapping labels: detected.
    let mut bad = good.clone();
    let a = bad.panels[0].plot_area;
    bad.panels[0].y_label = vec![layout::vbox(
        &"a very long y label ".repeat(20),
        sz.label,
        20.0,
        (a.y0 + a.y1) / 2.0,
    )];
    let p = bad.problems();
    assert!(
        p.iter().any(|m| m.contains("taller than its plot area")),
        "{p:?}"
    );
    let mut bad = good;
    let first = bad.panels[1].y_ticks[0].clone();
    bad.panels[1].y_ticks.push(first);
    let p = bad.problems();
    assert!(p.iter().any(|m| m.contains("overlaps text")), "{p:?}");
}
