//! `dcarc.RunResult`: the trajectory of a run as numpy arrays by column name,
//! with the summary the CLI writes to `summary.json`.

use crate::convert::{json_loads, to_dataframe};
use numpy::PyArray1;
use pyo3::exceptions::PyKeyError;
use pyo3::prelude::*;

/// The result of :meth:`Scenario.run`: every logged row of the run — the rows
/// and columns of the CLI's ``trajectory.csv`` — and its ``summary.json``.
///
/// ``result["e"]`` (or ``result.array("e")``) is a read-only 1-D numpy
/// float64 array; ``result.columns`` lists the names in the CSV's order
/// (single-input: ``t, y_d, y, e, u, u_f, u_s1, u_s2, xi, h, k_s1,
/// delta_phi, x1…, x1_meas…, theta_hat1…, tau1…, v, v_envelope, status``;
/// manipulator: per joint ``q1, e1, tau2`` …). The ``status`` column holds
/// the step status as a number (0 ok, 1 saturated, 2 fault) where the CSV
/// writes the word.
#[pyclass(module = "dcarc", name = "RunResult", frozen)]
pub struct RunResult {
    names: Vec<String>,
    arrays: Vec<Py<PyArray1<f64>>>,
    rows: usize,
    summary_json: String,
}

impl RunResult {
    /// Copies each column into a read-only numpy array.
    pub fn new<'a>(
        py: Python<'_>,
        names: Vec<String>,
        columns: impl Iterator<Item = &'a [f64]>,
        summary_json: String,
    ) -> PyResult<Self> {
        let mut rows = 0;
        let arrays = columns
            .map(|c| {
                rows = c.len();
                let a = PyArray1::from_slice(py, c);
                a.getattr("flags")?.setattr("writeable", false)?;
                Ok(a.unbind())
            })
            .collect::<PyResult<Vec<_>>>()?;
        Ok(Self {
            names,
            arrays,
            rows,
            summary_json,
        })
    }

    fn find(&self, name: &str) -> PyResult<usize> {
        self.names.iter().position(|n| n == name).ok_or_else(|| {
            PyKeyError::new_err(format!(
                "no column {name:?} in this run; its columns are: {}",
                self.names.join(", ")
            ))
        })
    }
}

#[pymethods]
impl RunResult {
    /// The column names, in the order of ``trajectory.csv``.
    #[getter]
    fn columns(&self) -> Vec<String> {
        self.names.clone()
    }

    /// The number of logged rows.
    #[getter]
    fn n_rows(&self) -> usize {
        self.rows
    }

    /// The column ``name`` as a read-only 1-D numpy float64 array.
    ///
    /// Raises:
    ///     KeyError: the run has no such column (the message lists them).
    ///     TypeError: ``name`` is not a str.
    fn array(&self, py: Python<'_>, name: &str) -> PyResult<Py<PyArray1<f64>>> {
        let i = self.find(name)?;
        Ok(self.arrays[i].clone_ref(py))
    }

    fn __getitem__(&self, py: Python<'_>, name: &str) -> PyResult<Py<PyArray1<f64>>> {
        self.array(py, name)
    }

    fn __contains__(&self, name: &str) -> bool {
        self.names.iter().any(|n| n == name)
    }

    /// The ``summary.json`` the CLI writes for this run, as a fresh dict:
    /// scenario, controller, mode, status, error, guarantee, vouched,
    /// warnings (single-input), design, run (metrics; per joint for a
    /// manipulator), estimates (manipulator).
    #[getter]
    fn summary(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        json_loads(py, &self.summary_json)
    }

    /// The guarantee record (``summary["guarantee"]``): which theorem, whether
    /// the run is covered by its hypotheses (and why not), the envelope excess,
    /// and the verdict ``held`` only where covered.
    #[getter]
    fn guarantee(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let s = self.summary(py)?;
        Ok(s.bind(py).get_item("guarantee")?.unbind())
    }

    /// ``summary["status"]``: ``"completed"`` for a returned result.
    #[getter]
    fn status(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let s = self.summary(py)?;
        Ok(s.bind(py).get_item("status")?.unbind())
    }

    /// The ``summary.json`` text, exactly as serialized (compact).
    fn summary_json(&self) -> &str {
        &self.summary_json
    }

    /// The trajectory as a ``pandas.DataFrame``, one column per name (pandas is
    /// imported only here; the package does not require it).
    ///
    /// Raises:
    ///     ImportError: pandas is not installed.
    fn to_pandas(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        to_dataframe(
            py,
            "RunResult",
            "; without it, result[name] gives each column as a numpy array",
            self.names
                .iter()
                .zip(&self.arrays)
                .map(|(n, a)| (n.as_str(), a.bind(py).clone().into_any())),
        )
    }

    fn __repr__(&self) -> String {
        format!(
            "<dcarc.RunResult: {} rows × {} columns>",
            self.rows,
            self.names.len()
        )
    }
}
