//! `dcarc.compare`: a comparative study (controllers × conditions × seeds) run
//! as `dcarc compare` runs it, returning its `results.csv` and `summary.csv`
//! tables (no files, plots, timing or claim verdict yet).

use crate::convert::to_dataframe;
use crate::errors::{guarded, io_error, scenario_error, SimulationError};
use dcarc_sim::study::{run_jobs, summarize, Metric, Study};
use numpy::PyArray1;
use pyo3::exceptions::{PyKeyError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyList;
use serde::Serialize;
use std::path::PathBuf;

/// A table of a study (``results.csv`` or ``summary.csv``): its columns by
/// name, numeric ones as read-only 1-D numpy float64 arrays, text ones
/// (controller, condition, status, …) as lists of str.
#[pyclass(module = "dcarc", name = "Table", frozen)]
pub struct Table {
    names: Vec<String>,
    columns: Vec<Py<PyAny>>,
    rows: usize,
}

impl Table {
    /// The CSV the CLI writes for `rows` (`csv::Writer::serialize`, as
    /// `dcarc compare` does), read back into columns; the columns named in
    /// `numeric` become float arrays (the CSV's shortest round-trip numbers,
    /// `NaN` and `inf` included, parse exactly).
    fn from_rows<T: Serialize>(py: Python<'_>, rows: &[T], numeric: &[&str]) -> PyResult<Self> {
        let err = |e: &dyn std::fmt::Display| SimulationError::new_err(format!("the table: {e}"));
        let mut w = csv::Writer::from_writer(Vec::new());
        for r in rows {
            w.serialize(r).map_err(|e| err(&e))?;
        }
        let bytes = w.into_inner().map_err(|e| err(&e))?;
        let mut r = csv::Reader::from_reader(bytes.as_slice());
        let names: Vec<String> = r
            .headers()
            .map_err(|e| err(&e))?
            .iter()
            .map(str::to_string)
            .collect();
        let mut text: Vec<Vec<String>> = vec![Vec::new(); names.len()];
        for rec in r.records() {
            let rec = rec.map_err(|e| err(&e))?;
            for (col, v) in text.iter_mut().zip(rec.iter()) {
                col.push(v.to_string());
            }
        }
        let columns = names
            .iter()
            .zip(&text)
            .map(|(name, col)| -> PyResult<Py<PyAny>> {
                if numeric.contains(&name.as_str()) {
                    let v = col
                        .iter()
                        .map(|s| s.parse::<f64>())
                        .collect::<Result<Vec<f64>, _>>()
                        .map_err(|e| err(&format!("column {name}: {e}")))?;
                    let a = PyArray1::from_vec(py, v);
                    a.getattr("flags")?.setattr("writeable", false)?;
                    Ok(a.into_any().unbind())
                } else {
                    Ok(PyList::new(py, col)?.into_any().unbind())
                }
            })
            .collect::<PyResult<Vec<_>>>()?;
        Ok(Self {
            names,
            columns,
            rows: rows.len(),
        })
    }
}

#[pymethods]
impl Table {
    /// The column names, in the order of the CLI's CSV file.
    #[getter]
    fn columns(&self) -> Vec<String> {
        self.names.clone()
    }

    /// The number of rows.
    #[getter]
    fn n_rows(&self) -> usize {
        self.rows
    }

    /// The column ``name``: a read-only float64 array, or a list of str for a
    /// text column (a fresh list each time).
    ///
    /// Raises:
    ///     KeyError: no such column (the message lists them).
    fn __getitem__(&self, py: Python<'_>, name: &str) -> PyResult<Py<PyAny>> {
        let i = self.names.iter().position(|n| n == name).ok_or_else(|| {
            PyKeyError::new_err(format!(
                "no column {name:?} in this table; its columns are: {}",
                self.names.join(", ")
            ))
        })?;
        let c = self.columns[i].bind(py);
        match c.cast::<PyList>() {
            Ok(l) => Ok(PyList::new(py, l.iter())?.into_any().unbind()),
            Err(_) => Ok(c.clone().unbind()),
        }
    }

    fn __contains__(&self, name: &str) -> bool {
        self.names.iter().any(|n| n == name)
    }

    /// The table as a ``pandas.DataFrame`` (pandas is imported only here).
    ///
    /// Raises:
    ///     ImportError: pandas is not installed.
    fn to_pandas(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        to_dataframe(
            py,
            "Table",
            "",
            self.names
                .iter()
                .zip(&self.columns)
                .map(|(n, c)| (n.as_str(), c.bind(py).clone())),
        )
    }

    fn __repr__(&self) -> String {
        format!(
            "<dcarc.Table: {} rows × {} columns>",
            self.rows,
            self.names.len()
        )
    }
}

/// The outcome of :func:`compare`: the study's tables.
#[pyclass(module = "dcarc", name = "StudyResult", frozen)]
pub struct StudyResult {
    /// ``results.csv``: one row per run (controller × condition × seed), the
    /// metric columns of ``dcarc compare``.
    #[pyo3(get)]
    results: Py<Table>,
    /// ``summary.csv``: mean and sample standard deviation of every metric per
    /// controller × condition, over the completed repetitions.
    #[pyo3(get)]
    summary: Py<Table>,
    /// The study's ``name``.
    #[pyo3(get)]
    name: String,
}

#[pymethods]
impl StudyResult {
    fn __repr__(&self, py: Python<'_>) -> String {
        format!(
            "<dcarc.StudyResult {:?}: {} runs>",
            self.name,
            self.results.bind(py).get().rows
        )
    }
}

/// Runs the comparative study at ``study_path`` as ``dcarc compare`` does
/// (the same jobs, in the same order, the same seeds) and returns its tables:
/// ``results`` (``results.csv``) and ``summary`` (``summary.csv``). Writes no
/// files; no plots, timing or claim verdict (yet).
///
/// Args:
///     study_path: the study file (str or os.PathLike); its ``base`` scenario
///         resolves against the file's directory.
///     threads: worker threads (default: all cores); at least 1.
///
/// Raises:
///     ScenarioError: the study or a variant of its base is refused.
///     OSError: a file cannot be read.
///     ValueError: ``threads`` is 0.
///     TypeError: an argument of the wrong type.
#[pyfunction]
#[pyo3(signature = (study_path, threads = None))]
pub fn compare(
    py: Python<'_>,
    study_path: PathBuf,
    threads: Option<usize>,
) -> PyResult<StudyResult> {
    if threads == Some(0) {
        return Err(PyValueError::new_err(
            "threads = 0: must be at least 1 (None: all cores)",
        ));
    }
    // The file's own read error (FileNotFoundError, …); the loader's is a string.
    std::fs::metadata(&study_path).map_err(|e| io_error(py, "study", &study_path, e))?;
    let study = guarded(py, "loading the study", || Study::from_file(&study_path))?
        .map_err(|e| scenario_error(py, e))?;
    let rows = guarded(py, "the study", || {
        let mut b = rayon::ThreadPoolBuilder::new();
        if let Some(t) = threads {
            b = b.num_threads(t);
        }
        let pool = b.build().map_err(|e| e.to_string())?;
        let jobs = study.compare_jobs();
        let out = pool.install(|| run_jobs(&study, &jobs, false, false, &|| ()));
        Ok::<_, String>(out.into_iter().map(|(r, _)| r).collect::<Vec<_>>())
    })?
    .map_err(|e| SimulationError::new_err(format!("cannot start the worker threads: {e}")))?;
    let summary = summarize(&rows);
    let mut numeric: Vec<&str> = vec!["index", "seed"];
    numeric.extend(Metric::ALL.iter().map(|m| m.name()));
    let results = Table::from_rows(py, &rows, &numeric)?;
    let summary = Table::from_rows(py, &summary, &["mean", "std"])?;
    Ok(StudyResult {
        results: Py::new(py, results)?,
        summary: Py::new(py, summary)?,
        name: study.spec.name.clone(),
    })
}
