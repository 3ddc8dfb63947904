//! `dcarc sweep STUDY --out DIR [--shard I/N]` and `dcarc merge DIR... --out DIR`: a study's
//! parameter grid, sharded over a batch scheduler, and the shards combined.

use super::files::{read_results, write_csv};
use super::heatmap::heatmaps;
use super::workers::{pool, Progress};
use crate::output::{write_atomic, OutputDir};
use anyhow::{Context, Result};
use dcarc_sim::study::{run_jobs, summarize, Axis, JobResult, Metric, Study};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// What a sweep directory describes (`meta.json`), so shards can be merged.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepMeta {
    /// Study name.
    pub study: String,
    /// Controllers, in order.
    pub controllers: Vec<String>,
    /// The grid axes.
    pub axes: Vec<Axis>,
    /// The heat-map metric.
    pub metric: Metric,
    /// Repetitions.
    pub seeds: u32,
    /// Jobs of the whole (unsharded) sweep.
    pub total_jobs: usize,
    /// `(i, n)` when this directory holds shard i of n.
    pub shard: Option<(usize, usize)>,
}

/// Parses `I/N`.
pub fn parse_shard(s: &str) -> Result<(usize, usize)> {
    let Some((i, n)) = s.split_once('/') else {
        crate::usage!("--shard {s}: expected I/N, e.g. 0/4")
    };
    let (Ok(i), Ok(n)) = (i.trim().parse::<usize>(), n.trim().parse::<usize>()) else {
        crate::usage!("--shard {s}: I and N must be whole numbers, e.g. 0/4")
    };
    if n == 0 || i >= n {
        crate::usage!("--shard {s}: need 0 <= I < N");
    }
    Ok((i, n))
}

/// `dcarc sweep STUDY --out DIR [--shard I/N]`.
pub fn sweep(
    study_path: &Path,
    out: &Path,
    force: bool,
    shard: Option<(usize, usize)>,
    threads: Option<usize>,
    quiet: bool,
) -> Result<()> {
    let study = Study::from_file(study_path)?;
    let Some(sw) = study.spec.sweep.clone() else {
        crate::invalid!("{}: the study has no [sweep] table", study_path.display())
    };
    let dir = OutputDir::create(out, force)?;
    let jobs = study.sweep_jobs(shard);
    let total = study.sweep_jobs(None).len();
    let progress = Progress::new(jobs.len(), quiet);
    let results =
        pool(threads)?.install(|| run_jobs(&study, &jobs, true, false, &|| progress.tick()));
    progress.finish();
    let rows: Vec<JobResult> = results.into_iter().map(|r| r.0).collect();
    write_csv(&dir.file("results.csv"), &rows)?;
    let meta = SweepMeta {
        study: study.spec.name.clone(),
        controllers: study
            .spec
            .controllers
            .iter()
            .map(|c| c.name.clone())
            .collect(),
        axes: sw.axes.clone(),
        metric: sw.metric,
        seeds: study.spec.seeds,
        total_jobs: total,
        shard,
    };
    write_atomic(
        &dir.file("meta.json"),
        serde_json::to_string_pretty(&meta)?.as_bytes(),
    )?;
    if shard.is_none() {
        write_csv(&dir.file("summary.csv"), &summarize(&rows))?;
        heatmaps(&dir, &meta.controllers, &meta.axes, meta.metric, &rows)?;
    }
    let target = dir.commit()?;
    if !quiet {
        println!("{} of {total} runs; wrote {}", rows.len(), target.display());
    }
    Ok(())
}

/// `dcarc merge DIR... --out DIR`: combines shard outputs into the result of
/// the unsharded sweep (same rows, same order, same summary and heat maps).
pub fn merge(dirs: &[PathBuf], out: &Path, force: bool) -> Result<()> {
    if dirs.is_empty() {
        crate::usage!("merge: give at least one shard directory");
    }
    let mut meta: Option<SweepMeta> = None;
    let mut rows: Vec<JobResult> = Vec::new();
    for d in dirs {
        let m: SweepMeta = serde_json::from_str(
            &std::fs::read_to_string(d.join("meta.json"))
                .with_context(|| format!("{}: no meta.json (not a sweep output)", d.display()))?,
        )
        .with_context(|| format!("{}/meta.json is malformed", d.display()))?;
        if let Some(prev) = &meta {
            if prev.study != m.study
                || prev.axes != m.axes
                || prev.controllers != m.controllers
                || prev.seeds != m.seeds
            {
                crate::invalid!(
                    "{}: belongs to a different sweep than {}",
                    d.display(),
                    dirs[0].display()
                );
            }
        }
        rows.extend(read_results(&d.join("results.csv"))?);
        meta = Some(m);
    }
    let mut meta = meta.expect("at least one directory");
    rows.sort_by_key(|r| r.index);
    for w in rows.windows(2) {
        if w[0].index == w[1].index {
            crate::invalid!("merge: run {} appears in more than one shard", w[0].index);
        }
    }
    if rows.len() != meta.total_jobs {
        crate::invalid!(
            "merge: {} of {} runs present — a shard is missing",
            rows.len(),
            meta.total_jobs
        );
    }
    meta.shard = None;
    let dir = OutputDir::create(out, force)?;
    write_csv(&dir.file("results.csv"), &rows)?;
    write_csv(&dir.file("summary.csv"), &summarize(&rows))?;
    write_atomic(
        &dir.file("meta.json"),
        serde_json::to_string_pretty(&meta)?.as_bytes(),
    )?;
    heatmaps(&dir, &meta.controllers, &meta.axes, meta.metric, &rows)?;
    dir.commit()?;
    Ok(())
}
