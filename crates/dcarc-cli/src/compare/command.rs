//! `dcarc compare STUDY --out DIR`: runs the study, writes its data (results, summary,
//! timing), its figures and its reports, and tells what `--strict` would refuse.

use super::bars::{bar_charts, BAR_SIZE};
use super::files::write_csv;
use super::markup::markdown_table;
use super::overlay::{overlay_figure, overlay_runs, OVERLAY_SIZE};
use super::report::{machine_line, Report};
use super::table::{metric_table, table_columns};
use super::timing::measure_timing;
use super::why::verdict_reason;
use super::workers::{pool, Progress};
use crate::output::{write_atomic, OutputDir};
use crate::plot::render;
use anyhow::Result;
use dcarc_sim::study::{
    evaluate_claim, run_jobs, summarize, JobResult, Study, StudyRecording, SummaryRow, Verdict,
};
use std::path::Path;

/// What `--strict` refuses in a study's results: the runs whose covered
/// guarantee broke and those with a vouched constant that did not hold,
/// as `controller / condition / seed` (empty: nothing to refuse).
pub fn strict_failures(rows: &[JobResult]) -> Vec<String> {
    rows.iter()
        .filter(|r| r.guarantee_held == 0.0 || r.vouched_failed > 0)
        .map(|r| {
            let what = if r.guarantee_held == 0.0 {
                "covered guarantee broken"
            } else {
                "a vouched constant did not hold"
            };
            format!(
                "{} / {} / seed {}: {what}",
                r.controller, r.condition, r.seed
            )
        })
        .collect()
}

/// What `dcarc compare` found.
#[derive(Debug, Clone)]
pub struct CompareOutcome {
    /// The claim's verdict, if the study states a claim.
    pub verdict: Option<Verdict>,
    /// [`strict_failures`] of the results.
    pub strict_failures: Vec<String>,
}

/// `dcarc compare STUDY --out DIR`.
pub fn compare(
    study_path: &Path,
    out: &Path,
    force: bool,
    threads: Option<usize>,
    quiet: bool,
) -> Result<CompareOutcome> {
    let study = Study::from_file(study_path)?;
    let dir = OutputDir::create(out, force)?;
    let jobs = study.compare_jobs();
    let progress = Progress::new(jobs.len(), quiet);
    let results =
        pool(threads)?.install(|| run_jobs(&study, &jobs, false, true, &|| progress.tick()));
    progress.finish();
    let (rows, recs): (Vec<JobResult>, Vec<Option<StudyRecording>>) = results.into_iter().unzip();
    let timing = measure_timing(&study)?;
    let summary = summarize(&rows);
    write_csv(&dir.file("results.csv"), &rows)?;
    write_csv(&dir.file("summary.csv"), &summary)?;
    write_csv(&dir.file("timing.csv"), &timing)?;
    let figures = write_figures(&dir, &study, &rows, &recs, &summary)?;

    let verdict = evaluate_claim(&study, &rows, &timing);
    let table = metric_table(&study, &summary, &timing);
    let report = Report {
        study: &study,
        study_path,
        runs: rows.len(),
        machine: machine_line(),
        verdict: verdict.as_ref(),
        reason: verdict
            .as_ref()
            .map(|v| verdict_reason(&study, &rows, &summary, &timing, v))
            .unwrap_or_default(),
        table: &table,
        columns: table_columns(study.manipulator()),
        figures: &figures,
    };
    write_atomic(&dir.file("report.md"), report.markdown().as_bytes())?;
    write_atomic(&dir.file("report.html"), report.html(&dir).as_bytes())?;
    if let Some(v) = &verdict {
        write_atomic(
            &dir.file("verdict.json"),
            serde_json::to_string_pretty(v)?.as_bytes(),
        )?;
    }
    let target = dir.commit()?;
    if !quiet {
        print_outcome(&table, verdict.as_ref(), &target);
    }
    Ok(CompareOutcome {
        verdict,
        strict_failures: strict_failures(&rows),
    })
}

/// Writes the figures of a study into `dir`, PNG and SVG: the overlay plots of every
/// condition (repetition 0), then the bar charts of the main metrics. Returns their titles
/// and PNG file names, in order.
fn write_figures(
    dir: &OutputDir,
    study: &Study,
    rows: &[JobResult],
    recs: &[Option<StudyRecording>],
    summary: &[SummaryRow],
) -> Result<Vec<(String, String)>> {
    // Overlay plots, one per condition, of repetition 0.
    let mut figures = Vec::new();
    for (ki, k) in study.spec.conditions.iter().enumerate() {
        let list = overlay_runs(rows, recs, &k.name);
        for (fi, fig) in overlay_figure(study, ki, &list)?.iter().enumerate() {
            let (name, what) = match fi {
                0 => (format!("overlay_{ki}"), String::new()),
                _ => (format!("zoom_{ki}"), ", steady-state zoom".to_string()),
            };
            let (w, h) = OVERLAY_SIZE;
            render(fig, &dir.file(&format!("{name}.png")), w, h)?;
            render(fig, &dir.file(&format!("{name}.svg")), w, h)?;
            figures.push((
                format!("Condition “{}”{what}", k.name),
                format!("{name}.png"),
            ));
        }
    }
    // Bar charts of the main metrics.
    for (metric, chart) in bar_charts(study, summary) {
        let (w, h) = BAR_SIZE;
        render(&chart, &dir.file(&format!("bars_{metric}.png")), w, h)?;
        render(&chart, &dir.file(&format!("bars_{metric}.svg")), w, h)?;
        figures.push((format!("Bar chart: {metric}"), format!("bars_{metric}.png")));
    }
    Ok(figures)
}

/// What `dcarc compare` prints when not quiet: the results table, the claim with its verdict
/// and evidence, and where the files went.
fn print_outcome(table: &[Vec<String>], verdict: Option<&Verdict>, target: &Path) {
    println!("{}", markdown_table(table));
    if let Some(v) = verdict {
        println!("claim: {}\nverdict: {}", v.statement, v.verdict);
        for e in &v.evidence {
            println!("  - {e}");
        }
    }
    println!(
        "wrote {}/{{results.csv, summary.csv, timing.csv, report.md, report.html, *.png, *.svg}}",
        target.display()
    );
}
