//! Every shipped example's run figure and every study's figures, laid out at the sizes the CLI
//! writes them: no text leaves the canvas, no two labels overlap, no legend hides a drawn line
//! or touches another panel, no y label is taller than its panel (`Layout::problems`). And the
//! error panel's envelope is the design's bound on |e_1|, not a fixed √2.

use std::path::{Path, PathBuf};

use dcarc_cli::compare::{bar_charts, overlay_figure, overlay_runs, BAR_SIZE, OVERLAY_SIZE};
use dcarc_cli::figure::{e1_per_sqrt_v, figure, figure_for_run, run_figure_height};
use dcarc_cli::plot::{render, Layout};
use dcarc_sim::sim::Guarantee;
use dcarc_sim::siso::{simulate, Plan, Setup};
use dcarc_sim::siso::{Decimated, Recording};
use dcarc_sim::study::{run_jobs, summarize, Study};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn tomls(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    v.sort();
    v
}

/// Runs a scenario as `dcarc run` does (the plot's decimated recording).
fn run(path: &Path) -> (Setup, Recording) {
    let (setup, rec, _) = run_with_guarantee(path);
    (setup, rec)
}

/// [`run`], with the run's guarantee record.
fn run_with_guarantee(path: &Path) -> (Setup, Recording, Guarantee) {
    let setup = Setup::from_plan(Plan::from_file(path).unwrap()).unwrap();
    let mut dec = Decimated::for_horizon(&setup.plan.horizon, 20_000);
    let s = simulate(&setup, &mut dec).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    (setup, dec.rec, s.guarantee)
}

fn assert_clean(what: &str, layout: &Layout) {
    let p = layout.problems();
    assert!(p.is_empty(), "{what}:\n  {}", p.join("\n  "));
}

#[test]
fn every_example_figure_fits() {
    let examples = tomls(&root().join("examples"));
    assert!(examples.len() >= 7, "{examples:?}");
    let dir = tempfile::tempdir().unwrap();
    for path in examples {
        // The figure `dcarc run` draws, with the titles of a run not covered.
        let (setup, rec, g) = run_with_guarantee(&path);
        let fig = figure_for_run(&setup, &rec, &g);
        let h = run_figure_height(fig.panels.len());
        let layout = fig.layout(1200, h).unwrap();
        assert_eq!(layout.panels.len(), fig.panels.len());
        assert_clean(&path.display().to_string(), &layout);
        // A legend is placed for every panel with labelled series, and it is where it is drawn.
        assert!(layout.panels.iter().all(|p| p.legend.is_some()));
        render(&fig, &dir.path().join("plot.png"), 1200, h).unwrap();
    }
}

#[test]
fn every_study_figure_fits() {
    let dir = root().join("examples/studies");
    let mut studies = 0;
    // The manipulator studies: the noise studies have the most controllers and panels.
    let arm = root().join("examples/studies/arm");
    let arm_studies = [
        arm.join("planar2_claim3_noise.toml"),
        arm.join("puma560_claim3_noise.toml"),
    ];
    for path in tomls(&dir).into_iter().chain(arm_studies) {
        // Base scenarios live next to the studies; only study files have `base`.
        let Ok(mut study) = Study::from_file(&path) else {
            continue;
        };
        studies += 1;
        // A real but short run: one repetition of 0.3 s.
        study.spec.seeds = 1;
        study
            .spec
            .set
            .insert("simulation.t_end".into(), toml::Value::Float(0.3));
        study
            .spec
            .set
            .insert("simulation.final_window".into(), toml::Value::Float(0.1));
        if study.manipulator() {
            // The payload pick-up inside the short run.
            study
                .spec
                .set
                .insert("plant.payload.change.t".into(), toml::Value::Float(0.2));
        }
        let jobs = study.compare_jobs();
        let results = run_jobs(&study, &jobs, false, true, &|| ());
        let (rows, recs): (Vec<_>, Vec<_>) = results.into_iter().unzip();
        for (ki, k) in study.spec.conditions.iter().enumerate() {
            let list = overlay_runs(&rows, &recs, &k.name);
            let figs = overlay_figure(&study, ki, &list).unwrap();
            assert_eq!(
                figs.len(),
                if study.manipulator() { 2 } else { 1 },
                "{}",
                path.display()
            );
            for (fi, fig) in figs.iter().enumerate() {
                let layout = fig.layout(OVERLAY_SIZE.0, OVERLAY_SIZE.1).unwrap();
                assert_clean(&format!("{}: overlay {ki}.{fi}", path.display()), &layout);
                // Every panel has data: a zoom window without samples would be empty.
                for p in &fig.panels {
                    assert!(
                        p.series.iter().any(|s| s.t.len() > 1),
                        "{}: overlay {ki}.{fi} panel {:?} is empty",
                        path.display(),
                        p.title
                    );
                }
            }
        }
        for (metric, chart) in bar_charts(&study, &summarize(&rows)) {
            let layout = chart.layout(BAR_SIZE.0, BAR_SIZE.1).unwrap();
            assert_clean(&format!("{}: bars of {metric}", path.display()), &layout);
        }
    }
    assert!(studies >= 4, "{studies} studies found");
}

/// The plotted |e_1| bound is `c √(V envelope)` with the design's `c`, and at the end of the
/// run it has decayed to the predicted final bound `c √(ε/λ_V)`: within
/// `c √(e^{−λ_V t} |V(0) − ε/λ_V|)`, since `√(a + b) − √a ≤ √b`.
#[test]
fn the_error_envelope_is_the_designs_bound() {
    for (name, with_input_layer) in [
        ("positioning_dcarc.toml", false),
        ("motor_backstepping.toml", true),
    ] {
        let (setup, rec) = run(&root().join("examples").join(name));
        assert_eq!(setup.is_backstepping(), with_input_layer);
        let fig = figure(&setup, &rec);
        let env = &fig.panels[1].series[1];
        assert!(env.label.starts_with("bound "), "{}", env.label);
        let c = e1_per_sqrt_v(&setup);
        // The factor is the design's, named in the legend.
        let design_c = match &setup.backstepping {
            Some(b) => b.report.alpha_layer.e1_per_sqrt_vs,
            None => setup.report.e1_per_sqrt_vs,
        };
        assert_eq!(c, design_c);
        assert!(env.label.contains(&format!("{c:.3}")), "{}", env.label);
        for (k, (&v, &plotted)) in rec.v_envelope().iter().zip(&env.y).enumerate() {
            let expected = match &setup.backstepping {
                Some(b) => b.report.alpha_layer.e1_bound(v),
                None => setup.report.e1_bound(v),
            };
            assert!(
                (plotted - expected).abs() <= 1e-12 * expected.max(1e-300),
                "{name} row {k}: {plotted} vs {expected}"
            );
        }
        let (lambda, v_final) = match &setup.backstepping {
            Some(b) => (b.report.lambda_v, b.report.predicted_final_vst),
            None => (setup.report.lambda_v, setup.report.predicted_final_vs),
        };
        let t_end = *rec.t().last().unwrap();
        let v0 = rec.v_envelope()[0];
        let slack = c * ((-lambda * t_end).exp() * (v0 - v_final).abs()).sqrt() + 1e-12;
        let last = *env.y.last().unwrap();
        let bound = setup.predicted_final_e1();
        assert!(
            (last - bound).abs() <= slack,
            "{name}: envelope at t_end {last} vs predicted final bound {bound} (slack {slack})"
        );
        // The old constant √2 does not pass this check.
        let old = std::f64::consts::SQRT_2 * rec.v_envelope().last().unwrap().sqrt();
        assert!(
            (old - bound).abs() > slack,
            "{name}: √2 would pass too ({old} vs {bound}, slack {slack})"
        );
    }
}
