//! Rust values handed to Python: a serde JSON document as a dict, a slice as
//! a numpy array, named columns as a pandas DataFrame. Shared by the classes
//! (`result.rs`, `scenario.rs`, `study.rs`, `controller/`), below all of them.

use numpy::PyArray1;
use pyo3::exceptions::PyImportError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// `json.loads(text)`: the dict of a serde JSON document.
pub(crate) fn json_loads(py: Python<'_>, text: &str) -> PyResult<Py<PyAny>> {
    Ok(py.import("json")?.call_method1("loads", (text,))?.unbind())
}

/// A new 1-D numpy float64 array holding a copy of `v`.
pub(crate) fn array<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, v)
}

/// A ``pandas.DataFrame`` of named columns, for the ``to_pandas`` methods: pandas is
/// imported here only, and its absence is an ``ImportError`` that says what to install
/// (`owner` names the class, `hint` is added to the message).
pub(crate) fn to_dataframe<'py>(
    py: Python<'py>,
    owner: &str,
    hint: &str,
    columns: impl Iterator<Item = (&'py str, Bound<'py, PyAny>)>,
) -> PyResult<Py<PyAny>> {
    let pd = py.import("pandas").map_err(|e| {
        if e.is_instance_of::<PyImportError>(py) {
            PyImportError::new_err(format!(
                "{owner}.to_pandas() needs pandas, which cannot be imported ({}): \
                 pip install pandas{hint}",
                e.value(py)
            ))
        } else {
            e
        }
    })?;
    let d = PyDict::new(py);
    for (n, c) in columns {
        d.set_item(n, c)?;
    }
    Ok(pd.call_method1("DataFrame", (d,))?.unbind())
}
