//! A Python callable as the regressor of a single-input law: the
//! `dcarc::Model` that `dcarc::Controller::with_model` swaps in for the
//! stand-in catalogue a `Controller(regressor=phi, ...)` is designed with.
//! Each step then calls into Python once or twice, some hundred times slower
//! than a catalogue regressor.

use crate::args::{check_len, read_vec};
use dcarc::Model;
use numpy::PyArray1;
use pyo3::prelude::*;
use std::sync::Mutex;

/// φ(x) computed by a Python callable: `phi(x) -> sequence of p floats`, with
/// the constant bound δ of assumption A1.
///
/// [`Model::regressor`] cannot fail, so an exception raised by the callback
/// (or a result of the wrong length) is kept here and φ is filled with NaN:
/// the core's step then reports a fault and leaves its state untouched, and
/// the binding re-raises the exception after the step.
pub(super) struct PyRegressor {
    callback: Py<PyAny>,
    p: usize,
    delta: f64,
    error: Mutex<Option<PyErr>>,
}

impl PyRegressor {
    /// `callback` as φ(x) of `p` entries, with the constant bound `delta` of A1.
    pub(super) fn new(callback: Py<PyAny>, p: usize, delta: f64) -> Self {
        Self {
            callback,
            p,
            delta,
            error: Mutex::new(None),
        }
    }

    fn call(&self, py: Python<'_>, x: &[f64], phi: &mut [f64]) -> PyResult<()> {
        let arg = PyArray1::from_slice(py, x);
        let r = self.callback.bind(py).call1((arg,))?;
        let mut buf = Vec::with_capacity(self.p);
        read_vec(&r, "the regressor callback's result", &mut buf)?;
        check_len(
            "the regressor callback's result",
            &buf,
            self.p,
            "one per parameter, the length of theta_min",
        )?;
        phi.copy_from_slice(&buf);
        Ok(())
    }

    /// The exception a call of the callback raised since the last `take_error`, if any.
    pub(super) fn take_error(&self) -> Option<PyErr> {
        self.error.lock().ok().and_then(|mut e| e.take())
    }
}

impl Model<f64> for PyRegressor {
    fn num_params(&self) -> usize {
        self.p
    }

    fn regressor(&self, x: &[f64], phi: &mut [f64]) {
        let r = Python::attach(|py| self.call(py, x, phi));
        if let Err(e) = r {
            phi.fill(f64::NAN);
            if let Ok(mut slot) = self.error.lock() {
                slot.get_or_insert(e);
            }
        }
    }

    fn delta_bound(&self, _t: f64, _x: &[f64]) -> f64 {
        self.delta
    }
}
