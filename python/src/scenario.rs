//! `dcarc.Scenario` and `dcarc.load_scenario`: a validated, designed
//! scenario, single-input or manipulator, as the CLI loads it.
//!
//! URDF paths of a manipulator scenario resolve against the scenario file's
//! directory (`load_scenario`, as `dcarc run`), or against `base_dir`
//! (`Scenario.from_toml`; default: the current working directory).

use crate::errors::{guarded, scenario_error, SimulationError};
use crate::result::RunResult;
use dcarc_sim::arm::observe::ArmRecording;
use dcarc_sim::arm::{simulate_arm, ArmFinished, ArmSetup};
use dcarc_sim::scenario::ScenarioError as SimScenarioError;
use dcarc_sim::sim::{simulate_report, Finished, Recording, Setup};
use dcarc_sim::Plan;
use pyo3::prelude::*;
use std::path::{Path, PathBuf};

/// What a scenario file became: a designed single-input or manipulator setup.
enum Loaded {
    Siso(Box<Setup>),
    Arm(Box<ArmSetup>),
}

/// Parses, validates and designs a scenario document, dispatching on
/// `[plant] kind` as the CLI does (`arm::resolve::is_manipulator`); `base`
/// is the directory URDF paths are relative to.
fn load(text: &str, base: &Path) -> Result<Loaded, SimScenarioError> {
    if dcarc_sim::arm::resolve::is_manipulator(text) {
        let plan = dcarc_sim::arm::resolve::plan_from_str(text, base, dcarc_sim::arm::urdf::load)?;
        Ok(Loaded::Arm(Box::new(ArmSetup::from_plan(plan)?)))
    } else {
        Ok(Loaded::Siso(Box::new(Setup::from_plan(
            Plan::from_toml_str(text)?,
        )?)))
    }
}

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
    loaded: Loaded,
}

impl Scenario {
    /// The design report as a dict (the JSON of `dcarc design --json`).
    fn design_dict(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let json = guarded(py, "the design report", || -> Result<String, String> {
            let v = match &self.loaded {
                Loaded::Siso(s) => {
                    dcarc_cli::run::design_report(s).map_err(|e| format!("{e:#}"))?
                }
                Loaded::Arm(s) => dcarc_cli::arm::design_json(s),
            };
            serde_json::to_string(&v).map_err(|e| e.to_string())
        })?
        .map_err(SimulationError::new_err)?;
        json_loads(py, &json)
    }

    fn from_text(py: Python<'_>, text: String, base: PathBuf) -> PyResult<Self> {
        guarded(py, "loading the scenario", move || load(&text, &base))?
            .map(|loaded| Scenario { loaded })
            .map_err(|e| scenario_error(py, e))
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
        match &self.loaded {
            Loaded::Siso(s) => &s.plan.name,
            Loaded::Arm(s) => &s.plan.name,
        }
    }

    /// ``"single_input"`` or ``"manipulator"``.
    #[getter]
    fn kind(&self) -> &'static str {
        match &self.loaded {
            Loaded::Siso(_) => "single_input",
            Loaded::Arm(_) => "manipulator",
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
        match &self.loaded {
            Loaded::Siso(setup) => {
                let out = guarded(py, "the run", || {
                    let mut rec = Recording::default();
                    simulate_report(setup, &mut rec, None).map(|f| (rec, f))
                })?;
                let (rec, Finished { summary, stopped }) = out.map_err(|e| {
                    SimulationError::new_err(format!("the run could not start: {e}"))
                })?;
                let warnings = dcarc_sim::sim::warnings(setup);
                let json = serde_json::to_string(&dcarc_cli::run::Summary::new(
                    setup,
                    &summary,
                    stopped.as_ref(),
                    &warnings,
                ))
                .map_err(|e| SimulationError::new_err(e.to_string()))?;
                let names: Vec<String> = rec.columns().iter().map(|q| q.name()).collect();
                let columns = rec.columns().iter().map(|&q| rec.column(q));
                let result = RunResult::new(py, names, columns, json)?;
                finish(py, result, stopped.map(|e| e.to_string()))
            }
            Loaded::Arm(setup) => {
                let out = guarded(py, "the run", || {
                    let mut rec = ArmRecording::default();
                    simulate_arm(setup, &mut rec).map(|f| (rec, f))
                })?;
                let (rec, ArmFinished { summary, stopped }) = out.map_err(|e| {
                    SimulationError::new_err(format!("the run could not start: {e}"))
                })?;
                let json = serde_json::to_string(&dcarc_cli::arm::ArmSummaryJson::new(
                    setup,
                    &summary,
                    stopped.as_ref(),
                ))
                .map_err(|e| SimulationError::new_err(e.to_string()))?;
                let names = rec.names().to_vec();
                let columns = rec.columns().iter().map(|&q| rec.column(q));
                let result = RunResult::new(py, names, columns, json)?;
                finish(py, result, stopped.map(|e| e.to_string()))
            }
        }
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
        match &self.loaded {
            Loaded::Siso(s) => crate::controller::siso_controller(py, s),
            Loaded::Arm(s) => crate::controller::arm_controller(py, s),
        }
    }

    /// The scenario's reference at time ``t``, as the simulator evaluates it:
    /// single-input, a numpy array [y_d, y_d', …, y_d^(n)] (what
    /// :meth:`Controller.step` reads as ``y_d``); manipulator, the tuple
    /// (q_d, dq_d, ddq_d) of numpy arrays.
    fn reference<'py>(&self, py: Python<'py>, t: f64) -> PyResult<Bound<'py, PyAny>> {
        Ok(match &self.loaded {
            Loaded::Siso(s) => {
                crate::controller::siso_reference(py, &*s.reference, s.plan.order(), t).into_any()
            }
            Loaded::Arm(s) => {
                crate::controller::arm_reference(py, &s.reference, s.plan.joints(), t)
                    .into_pyobject(py)?
                    .into_any()
            }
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

/// `json.loads(text)`: the dict of a serde JSON document.
pub(crate) fn json_loads(py: Python<'_>, text: &str) -> PyResult<Py<PyAny>> {
    Ok(py.import("json")?.call_method1("loads", (text,))?.unbind())
}

/// The `OSError` subclass of `e` (`FileNotFoundError`, `PermissionError`, …)
/// with a message naming the file and what it was read as.
pub(crate) fn io_error(py: Python<'_>, what: &str, path: &Path, e: std::io::Error) -> PyErr {
    let err = PyErr::from(e);
    let msg = format!("cannot read {what} {}: {}", path.display(), err.value(py));
    match err.get_type(py).call1((msg,)) {
        Ok(v) => PyErr::from_value(v),
        Err(e) => e,
    }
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
