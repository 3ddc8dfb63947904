//! The CSV files of a study's results: written from rows, read back (`dcarc merge`).

use anyhow::{Context, Result};
use dcarc_sim::study::JobResult;
use serde::Serialize;
use std::path::Path;

/// Writes `rows` to `path` as CSV, one row each, with a header.
pub(super) fn write_csv<T: Serialize>(path: &Path, rows: &[T]) -> Result<()> {
    let mut w =
        csv::Writer::from_path(path).with_context(|| format!("cannot write {}", path.display()))?;
    for r in rows {
        w.serialize(r)?;
    }
    w.flush()?;
    Ok(())
}

/// The result rows of a `results.csv`.
pub(super) fn read_results(path: &Path) -> Result<Vec<JobResult>> {
    let mut r =
        csv::Reader::from_path(path).with_context(|| format!("cannot read {}", path.display()))?;
    let mut out = Vec::new();
    for row in r.deserialize() {
        out.push(row.with_context(|| format!("malformed row in {}", path.display()))?);
    }
    Ok(out)
}
