//! `dcarc.Scenario` and `dcarc.load_scenario`: a validated, designed
//! scenario, single-input or manipulator, as the CLI loads it.
//!
//! URDF paths of a manipulator scenario resolve against the scenario file's
//! directory (`load_scenario`, as `dcarc run`), or against `base_dir`
//! (`Scenario.from_toml`; default: the current working directory).

use crate::controller::{ArmController, Controller};
use crate::convert::{array, json_loads};
use crate::errors::{guarded, io_error, scenario_error, SimulationError};
use crate::result::RunResult;
use dcarc_cli::report::{with_report, Report, Visit};
use dcarc_sim::arm::reference::{ArmReference, JointTargets};
use dcarc_sim::reference::Reference;
use dcarc_sim::sim::{Finished, Recording};
use dcarc_sim::{Plan, Setup};
use numpy::PyArray1;
use pyo3::prelude::*;
use std::path::{Path, PathBuf};

/// A scenario, validated and designed: what ``dcarc run`` and ``dcarc design``
/// read, single-input (``[plant]`` in normal form) or manipulator
/// (``[plant] kind = "manipulator"``).
///
/// Build one with :func:`dcarc.load_scenario` or :meth:`Scenario.from_toml`;
/// the validation and its messages are the CLI's (docs/scenarios.md), a
/// refused file raises :class:`dcarc.ScenarioError` with the key path.
/// Immutable: :meth:`run` can be called any number of times and gives the
/// same numbers (noise is seeded by ``simulation.seed``).
#[pyclass(module = "dcarc", name = "Scenario", frozen)]
pub struct Scenario {
    setup: Setup,
}

impl Scenario {
    /// The design report as a dict (the JSON of `dcarc design --json`).
    fn design_dict(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let json = guarded(py, "the design report", || {
            with_report(&self.setup, DesignJson)
        })?
        .map_err(SimulationError::new_err)?;
        json_loads(py, &json)
    }

    /// Parses, validates and designs a scenario document through the one
    /// entry for every plant kind (`Plan::from_text`, which reads `[plant]
    /// kind`, then `Setup::from_plan`); `base` is the directory URDF paths
    /// are relative to.
    fn from_text(py: Python<'_>, text: String, base: PathBuf) -> PyResult<Self> {
        guarded(py, "loading the scenario", move || {
            Plan::from_text(&text, &base).and_then(Setup::from_plan)
        })?
        .map(|setup| Scenario { setup })
        .map_err(|e| scenario_error(py, e))
    }
}

/// What `dcarc design --json` prints ([`Report::design_report`]), as JSON text.
struct DesignJson;

impl Visit for DesignJson {
    type Output = Result<String, String>;

    fn visit<S: Report>(self, setup: &S) -> Self::Output {
        let v = setup.design_report().map_err(|e| format!("{e:#}"))?;
        serde_json::to_string(&v).map_err(|e| e.to_string())
    }
}

/// `Scenario.run()` for a scenario of any kind: the engine's run recorded in
/// full, and the `summary.json` the CLI writes (`dcarc_cli::run::Summary`).
struct RunVisit<'py> {
    py: Python<'py>,
}

impl Visit for RunVisit<'_> {
    type Output = PyResult<RunResult>;

    fn visit<S: Report>(self, setup: &S) -> PyResult<RunResult> {
        let py = self.py;
        let out = guarded(py, "the run", || {
            let mut rec = Recording::<S::Quantity>::default();
            setup.simulate(&mut rec, None).map(|f| (rec, f))
        })?;
        let (rec, Finished { summary, stopped }) =
            out.map_err(|e| SimulationError::new_err(format!("the run could not start: {e}")))?;
        let warnings = setup.warnings();
        let json = serde_json::to_string(&dcarc_cli::run::Summary::new(
            setup,
            &summary,
            stopped.as_ref(),
            warnings.as_deref(),
        ))
        .map_err(|e| SimulationError::new_err(e.to_string()))?;
        let names = rec.names().to_vec();
        let columns = rec.data().iter().map(Vec::as_slice);
        let result = RunResult::new(py, names, columns, json)?;
        finish(py, result, stopped.map(|e| e.to_string()))
    }
}

#[pymethods]
impl Scenario {
    /// Parses, validates and designs a scenario from its TOML text.
    ///
    /// Args:
    ///     text: the TOML document (str).
    ///     base_dir: directory that relative URDF paths of a manipulator scenario
    ///         resolve against (str or os.PathLike); default: the current directory.
    ///
    /// Raises:
    ///     ScenarioError: the document is refused (``.key_path`` names the key).
    ///     TypeError: ``text`` is not a str, or ``base_dir`` not a path.
    #[staticmethod]
    #[pyo3(signature = (text, base_dir = None))]
    fn from_toml(py: Python<'_>, text: String, base_dir: Option<PathBuf>) -> PyResult<Self> {
        Self::from_text(py, text, base_dir.unwrap_or_else(|| PathBuf::from(".")))
    }

    /// The scenario's ``name``.
    #[getter]
    fn name(&self) -> &str {
        self.setup.name()
    }

    /// ``"single_input"`` or ``"manipulator"``.
    #[getter]
    fn kind(&self) -> &'static str {
        match &self.setup {
            Setup::Siso(_) => "single_input",
            Setup::Arm(_) => "manipulator",
        }
    }

    /// The design report as a :class:`DesignReport` (typed accessors:
    /// ``conditions``, ``holds``, ``predicted_final_error``, ``theorem``,
    /// ``lambda_v`` …; ``.to_dict()`` is the JSON ``dcarc design --json``
    /// prints): for a single-input scenario the core's ``DesignReport`` with the error
    /// system (28)–(30), δ_φ of (23), the conditions (12)/(34)/(55), λ_V of
    /// (38), the vouched constants checked before the run and the warnings; for
    /// a manipulator the report of Theorems R-A/R-C, the sampled k_m, k_M, ζ of
    /// (R8), b_i and the gains). A new object on every call.
    fn design(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let report = self.design_dict(py)?;
        Ok(py
            .import("dcarc._design")?
            .getattr("DesignReport")?
            .call1((self.kind(), report))?
            .unbind())
    }

    /// Simulates the scenario, as ``dcarc run`` does, and returns a
    /// :class:`RunResult`: every logged row of ``trajectory.csv`` as numpy
    /// arrays by column name, and the ``summary.json`` the CLI would write.
    ///
    /// Raises:
    ///     SimulationError: the run stopped early (diverged, integrator
    ///         failure, step budget); its ``.result`` holds the rows and the
    ///         summary up to there (the CLI writes them too and exits with 4).
    fn run(&self, py: Python<'_>) -> PyResult<RunResult> {
        with_report(&self.setup, RunVisit { py })
    }

    /// The scenario's controller for the user's own loop, with the
    /// scenario's design, θ̂(0) and initial state: a :class:`Controller`
    /// (single-input ARC-family laws) or an :class:`ArmController`
    /// (manipulator). Its ``step`` is the function the simulator's sampled
    /// loop calls, so fed the same measurements it returns the same inputs
    /// bit for bit. A new, independent controller on every call.
    ///
    /// Raises:
    ///     ValueError: the scenario's law has no step here (``pid``,
    ///         ``dcarc_backstepping``: run them with :meth:`run`).
    fn controller(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        Ok(match &self.setup {
            Setup::Siso(s) => Py::new(py, Controller::from_setup(s, None)?)?.into_any(),
            Setup::Arm(s) => Py::new(py, ArmController::from_setup(s)?)?.into_any(),
        })
    }

    /// The scenario's reference at time ``t``, as the simulator evaluates it:
    /// single-input, a numpy array [y_d, y_d', …, y_d^(n)] (what
    /// :meth:`Controller.step` reads as ``y_d``); manipulator, the tuple
    /// (q_d, dq_d, ddq_d) of numpy arrays.
    fn reference<'py>(&self, py: Python<'py>, t: f64) -> PyResult<Bound<'py, PyAny>> {
        Ok(match &self.setup {
            Setup::Siso(s) => siso_reference(py, &*s.reference, s.plan.order(), t).into_any(),
            Setup::Arm(s) => arm_reference(py, &s.reference, s.plan.joints(), t)
                .into_pyobject(py)?
                .into_any(),
        })
    }

    fn __repr__(&self) -> String {
        format!("<dcarc.Scenario {:?} ({})>", self.name(), self.kind())
    }
}

/// The result of a completed run, or `SimulationError` carrying it.
fn finish(py: Python<'_>, result: RunResult, stopped: Option<String>) -> PyResult<RunResult> {
    match stopped {
        None => Ok(result),
        Some(why) => {
            let err = SimulationError::new_err(format!("the run stopped early: {why}"));
            err.value(py).setattr("result", Py::new(py, result)?)?;
            Err(err)
        }
    }
}

/// `scenario.reference(t)` for a single-input scenario: [y_d, …, y_d^(n)].
fn siso_reference<'py>(
    py: Python<'py>,
    reference: &dyn Reference,
    n: usize,
    t: f64,
) -> Bound<'py, PyArray1<f64>> {
    let mut out = vec![0.0; n + 1];
    reference.eval(t, &mut out);
    array(py, &out)
}

/// (q_d, q̇_d, q̈_d) as numpy arrays.
type Targets<'py> = (
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
);

/// `scenario.reference(t)` for a manipulator: (q_d, q̇_d, q̈_d).
fn arm_reference<'py>(py: Python<'py>, reference: &ArmReference, n: usize, t: f64) -> Targets<'py> {
    let mut out = JointTargets::new(n);
    reference.eval(t, &mut out);
    (array(py, &out.q), array(py, &out.dq), array(py, &out.ddq))
}

/// Reads, validates and designs the scenario file at ``path`` (str or
/// os.PathLike), as ``dcarc run`` does: a manipulator scenario's URDF paths
/// resolve against the file's directory.
///
/// Raises:
///     ScenarioError: the file is refused (``.key_path`` names the key).
///     OSError: the file cannot be read (FileNotFoundError when absent).
///     TypeError: ``path`` is not a str or os.PathLike.
#[pyfunction]
pub fn load_scenario(py: Python<'_>, path: PathBuf) -> PyResult<Scenario> {
    let text = std::fs::read_to_string(&path).map_err(|e| io_error(py, "scenario", &path, e))?;
    let base = path
        .parent()
        .map_or_else(|| PathBuf::from("."), Path::to_path_buf);
    Scenario::from_text(py, text, base)
}
