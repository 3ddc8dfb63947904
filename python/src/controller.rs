//! `dcarc.Controller` and `dcarc.ArmController`: the core's sampled-data
//! laws in the user's own loop.
//!
//! Both wrap the very controller the simulator runs — `dcarc::Controller`
//! (the ARC-family law of the normal form, eqs. (6)–(8), (11)–(16), (25)–(33))
//! and `dcarc::arm::ArmController` (the eight arm laws, (R3)–(R10)) — and
//! drive it through the core's one step shape, `dcarc::SampledControl`: their
//! `step` is the core's `step`, the function `dcarc-embedded` calls. Both are
//! built from a designed `dcarc_sim::Setup`: a scenario's own
//! (`Scenario.controller()`), or one designed from keyword arguments, which
//! are written as a scenario document and go through the same entry
//! (`Plan::from_text`, `Setup::from_plan`), so every rule and message is the
//! scenario file's (docs/scenarios.md).
//!
//! A Python regressor (a callable `phi(x)`) is accepted for single-input
//! controllers, for prototyping: the law is designed with a stand-in
//! catalogue of the same length and then given the callback
//! (`dcarc::Controller::with_model`). Each step then calls into Python once or
//! twice, some hundred times slower than a catalogue regressor.

use crate::args::{check_len, dict_to_table, read_vec, type_name};
use crate::convert::array;
use crate::errors::{argument_error, guarded_holding_gil};
use dcarc::arm::{ArmInput, DArmController};
use dcarc::nalgebra::Dyn;
use dcarc::{ControllerState, Fault, Model, SampledControl, Status, StepInput, StepOutput};
use dcarc_sim::arm::plan::ArmModelKind;
use dcarc_sim::arm::reference::{ArmReference, JointTargets};
use dcarc_sim::arm::ArmSetup;
use dcarc_sim::reference::Reference;
use dcarc_sim::siso::regressor::Catalogue;
use dcarc_sim::siso::{self, ControllerPlan, LoopController};
use dcarc_sim::{Designed, Plan, PlantKind, ScenarioError, Setup};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

// ---------------------------------------------------------------------------
// The Python regressor
// ---------------------------------------------------------------------------

/// φ(x) computed by a Python callable: `phi(x) -> sequence of p floats`, with
/// the constant bound δ of assumption A1.
///
/// [`Model::regressor`] cannot fail, so an exception raised by the callback
/// (or a result of the wrong length) is kept here and φ is filled with NaN:
/// the core's step then reports a fault and leaves its state untouched, and
/// the binding re-raises the exception after the step.
struct PyRegressor {
    callback: Py<PyAny>,
    p: usize,
    delta: f64,
    error: Mutex<Option<PyErr>>,
}

impl PyRegressor {
    /// `callback` as φ(x) of `p` entries, with the constant bound `delta` of A1.
    fn new(callback: Py<PyAny>, p: usize, delta: f64) -> Self {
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
    fn take_error(&self) -> Option<PyErr> {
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

// ---------------------------------------------------------------------------
// The step shape both controllers drive
// ---------------------------------------------------------------------------

/// A core controller in the user's loop: the law, the state only
/// [`Driven::step`] changes, the output buffer every call writes, and T_s.
struct Driven<C: SampledControl<f64>> {
    /// The designed controller (immutable).
    pub law: C,
    /// Its state between steps.
    pub state: C::State,
    /// The terms of the last `step`/`evaluate`.
    pub out: C::Output,
    /// T_s of `step` (`None`: a continuous-time scenario).
    pub ts: Option<f64>,
}

impl<C: SampledControl<f64>> Driven<C> {
    /// The controller `law` from `state`, with a zeroed output.
    pub fn new(law: C, state: C::State, ts: Option<f64>) -> Self {
        let out = law.new_output();
        Self {
            law,
            state,
            out,
            ts,
        }
    }

    /// The period of one step: `dt` if given, else T_s ([`step_period`]).
    pub fn period(&self, dt: Option<f64>) -> PyResult<f64> {
        step_period(dt, self.ts)
    }

    /// One sampled-data step over `ts` — the core's `step`, the function the
    /// simulator's sampled loop calls; returns the applied input.
    pub fn step(&mut self, input: &C::Input<'_>, ts: f64) -> PyResult<&[f64]> {
        let (law, state, out) = (&self.law, &mut self.state, &mut self.out);
        guarded_holding_gil("the step", || law.step(state, input, ts, out))?;
        Ok(self.law.applied(&self.out))
    }

    /// The continuous-time law at `state` (default: the current one), which
    /// it leaves unchanged — the core's `evaluate`; returns the applied input.
    pub fn evaluate(&mut self, state: Option<&C::State>, input: &C::Input<'_>) -> PyResult<&[f64]> {
        let st = state.unwrap_or(&self.state);
        let (law, out) = (&self.law, &mut self.out);
        guarded_holding_gil("evaluate", || law.evaluate(st, input, out))?;
        Ok(self.law.applied(&self.out))
    }

    /// Restarts from `state`, with a zeroed output.
    pub fn restart(&mut self, state: C::State) {
        self.state = state;
        self.out = self.law.new_output();
    }
}

/// The step status as a word: `"ok"`, `"saturated"` or `"fault: …"`.
fn status_word(s: Status) -> String {
    match s {
        Status::Ok => "ok".to_string(),
        Status::Saturated => "saturated".to_string(),
        Status::Fault(f) => format!("fault: {}", fault_word(f)),
        _ => format!("{s:?}").to_lowercase(),
    }
}

fn fault_word(f: Fault) -> &'static str {
    use dcarc::Fault::*;
    match f {
        NonFiniteMeasurement => "non-finite measurement",
        NonFiniteReference => "non-finite reference",
        NonFiniteRegressor => "non-finite regressor",
        BadInputLength => "wrong input length",
        MissingDeltaPhi => "the model gave no delta_phi",
        NonFiniteOutput => "non-finite output",
        _ => "other fault",
    }
}

/// The period of one `step`: `dt` if given, else the controller's
/// `sample_period`; finite and > 0.
fn step_period(dt: Option<f64>, sample_period: Option<f64>) -> PyResult<f64> {
    match dt.or(sample_period) {
        Some(ts) if ts.is_finite() && ts > 0.0 => Ok(ts),
        Some(ts) => Err(PyValueError::new_err(format!(
            "dt: must be finite and > 0, got {ts}"
        ))),
        None => Err(PyValueError::new_err(
            "dt: this controller has no sample_period (its scenario is continuous); \
             pass step(..., dt=T_s) or build it with sample_period=T_s",
        )),
    }
}

/// `sample_period` as Python prints it.
fn period(ts: Option<f64>) -> String {
    ts.map_or_else(|| "None".to_string(), |t| format!("{t:?}"))
}

// ---------------------------------------------------------------------------
// Single-input: dcarc.Controller
// ---------------------------------------------------------------------------

type CatalogueLaw = dcarc::Controller<f64, Catalogue, Dyn, Dyn, Dyn>;
type CallbackLaw = dcarc::Controller<f64, PyRegressor, Dyn, Dyn, Dyn>;
type SisoState = ControllerState<f64, Dyn, Dyn>;
type SisoOutput = StepOutput<f64, Dyn, Dyn, Dyn>;

/// The law behind a `Controller`: with the scenario's catalogue regressor, or
/// with a Python callable.
enum SisoLaw {
    Catalogue(CatalogueLaw),
    Callback(CallbackLaw),
}

macro_rules! siso {
    ($s:expr, $c:ident => $e:expr) => {
        match $s {
            SisoLaw::Catalogue($c) => $e,
            SisoLaw::Callback($c) => $e,
        }
    };
}

/// The law's step shape, whichever the regressor: the core's
/// `SampledControl` of `dcarc::Controller`.
impl SampledControl<f64> for SisoLaw {
    type State = SisoState;
    type Input<'a> = StepInput<'a, f64>;
    type Output = SisoOutput;

    fn new_output(&self) -> SisoOutput {
        siso!(self, c => c.new_output())
    }

    fn evaluate(&self, state: &SisoState, input: &StepInput<'_, f64>, out: &mut SisoOutput) {
        siso!(self, c => SampledControl::evaluate(c, state, input, out))
    }

    fn step(
        &self,
        state: &mut SisoState,
        input: &StepInput<'_, f64>,
        ts: f64,
        out: &mut SisoOutput,
    ) -> Status {
        siso!(self, c => SampledControl::step(c, state, input, ts, out))
    }

    fn applied<'o>(&self, out: &'o SisoOutput) -> &'o [f64] {
        siso!(self, c => c.applied(out))
    }
}

/// What a single-input controller starts from by default.
struct SisoStart {
    theta_hat0: Vec<f64>,
    x0: Vec<f64>,
    y_d0: Vec<f64>,
}

/// A single-input ARC-family controller (first-order, §2–§4, or normal form
/// with compensator, §4.2): ``law`` one of ``arc``, ``dcarc``, ``drc``, ``ac``,
/// ``dcac``.
///
/// Build it from a scenario (``scenario.controller()``: the scenario's own
/// design) or from keyword arguments named as the scenario keys, e.g.::
///
///     ctrl = dcarc.Controller(
///         law="dcarc", order=1,
///         regressor=[{"kind": "constant"}, {"kind": "sin", "omega": 2.0}],
///         theta_min=[-1.0, 0.0], theta_max=[1.0, 2.0], delta=0.2,
///         k=10.0, epsilon=0.005, gamma=[200.0, 200.0],
///         sample_period=1e-3)
///
/// The ``[plant]`` keys the controller knows (``order``, ``regressor``,
/// ``theta_min``, ``theta_max``, ``delta``; ``x0`` its initial state),
/// ``sample_period`` (T_s of :meth:`step`; without it only :meth:`evaluate`
/// and ``step(..., dt=...)`` work), ``reference`` (a ``[reference]`` table,
/// for y_d(0) of the initial state; default constant 0) and every
/// ``[controller]`` key (docs/scenarios.md). They are validated by the
/// scenario resolver: a refusal raises :class:`ScenarioError` naming the
/// argument. ``regressor`` may also be a Python callable ``phi(x)`` returning
/// the p regressor values (for prototyping; each step calls it, which is
/// slow), with ``delta_phi = "computed"`` or ``"constant"``.
///
/// The state (θ̂, x_c, the last u, the fault count) lives in the object;
/// :meth:`step` advances it, :meth:`evaluate` does not.
#[pyclass(module = "dcarc", name = "Controller")]
pub struct Controller {
    core: Driven<SisoLaw>,
    name: &'static str,
    start: SisoStart,
    x_buf: Vec<f64>,
    yd_buf: Vec<f64>,
    phi_buf: Vec<f64>,
}

/// The initial state from (27), with the argument names in errors.
fn siso_initial(law: &SisoLaw, s: &SisoStart) -> PyResult<SisoState> {
    siso!(law, c => c.initial_state(&s.theta_hat0, &s.x0, &s.y_d0))
        .map_err(|e| PyValueError::new_err(format!("initial state: {e}")))
}

impl Controller {
    /// The controller of a designed single-input scenario.
    pub fn from_setup(setup: &siso::Setup, callback: Option<(Py<PyAny>, usize)>) -> PyResult<Self> {
        let (law, name) = match (&setup.controller, &setup.plan.controller) {
            (LoopController::Law(c), ControllerPlan::Law(l)) => (c.clone(), l.law.name()),
            _ => {
                return Err(PyValueError::new_err(format!(
                    "scenario {:?}: controller.law = {:?} has no step in dcarc.Controller \
                     (it drives the ARC-family laws arc, dcarc, drc, ac, dcac); \
                     run the scenario with Scenario.run() instead",
                    setup.plan.name,
                    setup.law_name()
                )))
            }
        };
        let law = match callback {
            None => SisoLaw::Catalogue(law),
            Some((callback, p)) => {
                let model = PyRegressor::new(callback, p, law.model().delta());
                SisoLaw::Callback(
                    law.with_model(model)
                        .map_err(|e| PyValueError::new_err(format!("regressor: {e}")))?,
                )
            }
        };
        let n = setup.plan.order();
        let mut yd = vec![0.0; n + 1];
        setup.reference.eval(0.0, &mut yd);
        let start = SisoStart {
            theta_hat0: setup.theta_hat0.clone(),
            x0: setup.plan.plant.x0.clone(),
            y_d0: yd[..n].to_vec(),
        };
        let state = siso_initial(&law, &start)?;
        let p = siso!(&law, c => c.num_params());
        Ok(Self {
            core: Driven::new(law, state, setup.plan.timing.sample_period()),
            name,
            start,
            x_buf: Vec::with_capacity(n),
            yd_buf: Vec::with_capacity(n + 1),
            phi_buf: Vec::with_capacity(p),
        })
    }

    fn order_n(&self) -> usize {
        siso!(&self.core.law, c => c.order())
    }

    /// Reads `x`, `y_d` (and `phi_d`) into the buffers, checking lengths.
    fn read_inputs(
        &mut self,
        x: &Bound<'_, PyAny>,
        y_d: &Bound<'_, PyAny>,
        phi_d: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<bool> {
        let n = self.order_n();
        read_vec(x, "x", &mut self.x_buf)?;
        check_len("x", &self.x_buf, n, "the measured state [x_1 … x_n]")?;
        read_vec(y_d, "y_d", &mut self.yd_buf)?;
        check_len(
            "y_d",
            &self.yd_buf,
            n + 1,
            "the reference and its derivatives [y_d, y_d', …, y_d^(n)]",
        )?;
        match phi_d {
            None => Ok(false),
            Some(p) => {
                read_vec(p, "phi_d", &mut self.phi_buf)?;
                let np = siso!(&self.core.law, c => c.num_params());
                check_len("phi_d", &self.phi_buf, np, "one per parameter")?;
                Ok(true)
            }
        }
    }

    /// Re-raises an exception of the Python regressor, if the step called it
    /// and it failed.
    fn callback_error(&self) -> PyResult<()> {
        match &self.core.law {
            SisoLaw::Callback(c) => match c.model().take_error() {
                Some(e) => Err(e),
                None => Ok(()),
            },
            SisoLaw::Catalogue(_) => Ok(()),
        }
    }
}

#[pymethods]
impl Controller {
    #[new]
    #[pyo3(signature = (**kwargs))]
    fn py_new(py: Python<'_>, kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let (mut doc, callback) = siso_document(py, kwargs)?;
        match doc.design(py, Path::new("."))? {
            Setup::Siso(s) => Self::from_setup(&s, callback),
            other => Err(doc.wrong_plant(py, &other, PlantKind::NormalForm)),
        }
    }

    /// One sampled-data step of the law — the core's ``Controller::step``, the
    /// function the simulator's sampled loop and firmware call:
    /// u = α_f + α_s1 + α_s2 (eqs. (6)/(11)/(33), (12)/(34), (15)/(16)/(36)),
    /// then θ̂ ← clamp(θ̂ + T_s Γ τ, θ_min, θ_max) and x_c ← x_c + T_s ẋ_c
    /// (docs/theory.md §1).
    ///
    /// Args:
    ///     t: time, s.
    ///     x: the measured state [x_1 … x_n] (a float when n = 1).
    ///     y_d: the reference and its n derivatives [y_d, y_d', …, y_d^(n)].
    ///     phi_d: optional tabulated φ_d(t) = φ(x_d(t)) (p values; DCARC only).
    ///     dt: the period of this step; default ``sample_period``.
    ///
    /// Returns:
    ///     u (float), the input to apply over the next period. Every term of the
    ///     step is in :attr:`terms`.
    ///
    /// A NaN or infinite input does not raise: the step reports a fault
    /// (``terms["status"]``), returns the fault input and leaves θ̂ and x_c
    /// unchanged; :attr:`faults` counts it. Wrong lengths or types raise
    /// ``ValueError`` / ``TypeError`` naming the argument.
    #[pyo3(signature = (t, x, y_d, phi_d = None, dt = None))]
    fn step(
        &mut self,
        t: f64,
        x: &Bound<'_, PyAny>,
        y_d: &Bound<'_, PyAny>,
        phi_d: Option<&Bound<'_, PyAny>>,
        dt: Option<f64>,
    ) -> PyResult<f64> {
        let ts = self.core.period(dt)?;
        let tabulated = self.read_inputs(x, y_d, phi_d)?;
        let input = StepInput {
            t,
            x: &self.x_buf,
            y_d: &self.yd_buf,
            phi_d: tabulated.then_some(self.phi_buf.as_slice()),
        };
        let u = self.core.step(&input, ts)?[0];
        self.callback_error()?;
        Ok(u)
    }

    /// The continuous-time law at the current state (or at ``theta_hat`` /
    /// ``x_c`` when given) without changing it — the core's ``evaluate``,
    /// what the simulator's continuous mode puts in the ODE right-hand side.
    /// Returns u; :attr:`terms` holds every term and the rates
    /// ``theta_hat_dot`` = Proj(Γτ) (eqs. (3)–(4)) and ``x_c_dot`` (eq. (24)),
    /// so θ̂ and x_c can be states of the user's own integrator (a
    /// python-control ``nlsys``, scipy ``solve_ivp``).
    #[pyo3(signature = (t, x, y_d, theta_hat = None, x_c = None, phi_d = None))]
    fn evaluate(
        &mut self,
        t: f64,
        x: &Bound<'_, PyAny>,
        y_d: &Bound<'_, PyAny>,
        theta_hat: Option<&Bound<'_, PyAny>>,
        x_c: Option<&Bound<'_, PyAny>>,
        phi_d: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<f64> {
        let tabulated = self.read_inputs(x, y_d, phi_d)?;
        let mut state = None;
        if theta_hat.is_some() || x_c.is_some() {
            let mut s = self.core.state.clone();
            let mut buf = Vec::new();
            if let Some(th) = theta_hat {
                read_vec(th, "theta_hat", &mut buf)?;
                check_len("theta_hat", &buf, s.theta_hat.len(), "one per parameter")?;
                s.theta_hat.as_mut_slice().copy_from_slice(&buf);
            }
            if let Some(xc) = x_c {
                read_vec(xc, "x_c", &mut buf)?;
                check_len("x_c", &buf, s.x_c.len(), "the compensator order n_c")?;
                s.x_c.as_mut_slice().copy_from_slice(&buf);
            }
            state = Some(s);
        }
        let input = StepInput {
            t,
            x: &self.x_buf,
            y_d: &self.yd_buf,
            phi_d: tabulated.then_some(self.phi_buf.as_slice()),
        };
        let u = self.core.evaluate(state.as_ref(), &input)?[0];
        self.callback_error()?;
        Ok(u)
    }

    /// Every term of the last :meth:`step` or :meth:`evaluate`, as a new dict:
    /// ``u`` (applied), ``alpha`` (= α_f + α_s1 + α_s2, before limits),
    /// ``alpha_f`` (model compensation, (6)/(11)/(33)), ``alpha_s1`` (linear
    /// feedback −k_s1 ξ …, (12)/(34)), ``alpha_s2`` (nonlinear robust term,
    /// (15)/(16)/(36)), ``xi`` (ξ of (25); z for n = 1), ``k_s1``,
    /// ``delta_phi``, ``h`` ((14)) as floats; ``e`` (x − x_d), ``phi`` (the
    /// regressor used: φ_d or φ(x)), ``tau`` (the adaptation function τ = φξ),
    /// ``theta_hat_dot``, ``x_c_dot`` as numpy arrays; ``status``
    /// (``"ok"``, ``"saturated"`` or ``"fault: …"``).
    #[getter]
    fn terms<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let o = &self.core.out;
        let d = PyDict::new(py);
        for (k, v) in [
            ("u", o.u),
            ("alpha", o.alpha),
            ("alpha_f", o.alpha_f),
            ("alpha_s1", o.alpha_s1),
            ("alpha_s2", o.alpha_s2),
            ("xi", o.xi),
            ("k_s1", o.k_s1),
            ("delta_phi", o.delta_phi),
            ("h", o.h),
        ] {
            d.set_item(k, v)?;
        }
        for (k, v) in [
            ("e", o.e.as_slice()),
            ("phi", o.phi.as_slice()),
            ("tau", o.tau.as_slice()),
            ("theta_hat_dot", o.theta_hat_dot.as_slice()),
            ("x_c_dot", o.x_c_dot.as_slice()),
        ] {
            d.set_item(k, array(py, v))?;
        }
        d.set_item("status", status_word(o.status))?;
        Ok(d)
    }

    /// Restarts the controller: θ̂(0) clamped into the box, x_c(0) from (27)
    /// (ξ(0) = 0), the last u and the fault count zeroed. Each argument
    /// defaults to what the controller was built with (the scenario's
    /// ``theta_hat0`` or the box midpoint, its ``x0``, and y_d(0) of its
    /// reference).
    #[pyo3(signature = (x0 = None, y_d0 = None, theta_hat0 = None))]
    fn reset(
        &mut self,
        x0: Option<&Bound<'_, PyAny>>,
        y_d0: Option<&Bound<'_, PyAny>>,
        theta_hat0: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let n = self.order_n();
        let np = siso!(&self.core.law, c => c.num_params());
        let mut s = SisoStart {
            theta_hat0: self.start.theta_hat0.clone(),
            x0: self.start.x0.clone(),
            y_d0: self.start.y_d0.clone(),
        };
        if let Some(v) = x0 {
            read_vec(v, "x0", &mut s.x0)?;
            check_len("x0", &s.x0, n, "the state [x_1 … x_n]")?;
        }
        if let Some(v) = y_d0 {
            read_vec(v, "y_d0", &mut s.y_d0)?;
            check_len("y_d0", &s.y_d0, n, "[y_d(0) … y_d^(n−1)(0)]")?;
        }
        if let Some(v) = theta_hat0 {
            read_vec(v, "theta_hat0", &mut s.theta_hat0)?;
            check_len("theta_hat0", &s.theta_hat0, np, "one per parameter")?;
        }
        let state = siso_initial(&self.core.law, &s)?;
        self.core.restart(state);
        Ok(())
    }

    /// The parameter estimate θ̂ (a copy).
    #[getter]
    fn theta_hat<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array(py, self.core.state.theta_hat.as_slice())
    }

    /// The compensator state x_c of (24) (a copy; empty without compensator).
    #[getter]
    fn x_c<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array(py, self.core.state.x_c.as_slice())
    }

    /// The parameter box (θ_min, θ_max) the projection keeps θ̂ in.
    #[getter]
    fn theta_box<'py>(
        &self,
        py: Python<'py>,
    ) -> (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>) {
        let b = siso!(&self.core.law, c => c.theta_box());
        (
            array(py, b.theta_min().as_slice()),
            array(py, b.theta_max().as_slice()),
        )
    }

    /// Number of faulted steps since the start (or the last :meth:`reset`).
    #[getter]
    fn faults(&self) -> u64 {
        self.core.state.faults
    }

    /// The order n of the normal form (1 for the first-order laws).
    #[getter]
    fn order(&self) -> usize {
        self.order_n()
    }

    /// The number of parameters p.
    #[getter]
    fn num_params(&self) -> usize {
        siso!(&self.core.law, c => c.num_params())
    }

    /// The law: ``"arc"``, ``"dcarc"``, ``"drc"``, ``"ac"`` or ``"dcac"``.
    #[getter]
    fn law(&self) -> &'static str {
        self.name
    }

    /// T_s of :meth:`step`, s (None for a continuous-time scenario).
    #[getter]
    fn sample_period(&self) -> Option<f64> {
        self.core.ts
    }

    /// The linear gain k_s1 of (12)/(34) the design chose.
    #[getter]
    fn k_s1(&self) -> f64 {
        siso!(&self.core.law, c => c.k_s1())
    }

    fn __repr__(&self) -> String {
        format!(
            "<dcarc.Controller law={:?} n={} p={} sample_period={}{}>",
            self.name,
            self.order_n(),
            siso!(&self.core.law, c => c.num_params()),
            period(self.core.ts),
            match self.core.law {
                SisoLaw::Callback(_) => " regressor=<Python callable>",
                SisoLaw::Catalogue(_) => "",
            }
        )
    }
}

// ---------------------------------------------------------------------------
// Keyword arguments as a scenario document
// ---------------------------------------------------------------------------

/// The `[plant]` keys of a single-input scenario that a controller built from
/// keyword arguments takes (what it knows of the plant, and `x0`).
const SISO_PLANT_KEYS: &[&str] = &[
    "order",
    "regressor",
    "theta_min",
    "theta_max",
    "delta",
    "x0",
    "units",
];

/// The `[plant]` keys of a manipulator scenario (every key of the table).
const ARM_PLANT_KEYS: &[&str] = &[
    "urdf",
    "tip",
    "joint",
    "gravity",
    "q0",
    "dq0",
    "theta",
    "randomize",
    "nominal",
    "theta_min",
    "theta_max",
    "box_relative",
    "box",
    "friction",
    "rotor_inertia",
    "payload",
    "disturbance",
    "delta",
    "joint_ranges",
];

/// Keyword arguments sorted into the tables of a scenario document.
struct KwargsDoc {
    class: &'static str,
    rest: toml::Table,
    tables: toml::Table,
    /// Python spellings of keys that differ from the scenario's
    /// (`lambda_` → `lambda`), for messages.
    renamed: Vec<(String, String)>,
    callables: Vec<(String, Py<PyAny>)>,
}

impl KwargsDoc {
    fn new(
        py: Python<'_>,
        class: &'static str,
        kwargs: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let mut callables = Vec::new();
        let plain = PyDict::new(py);
        if let Some(k) = kwargs {
            for (key, v) in k.iter() {
                let name: String = key.extract()?;
                if v.is_callable() && !v.hasattr("tolist")? {
                    callables.push((name, v.unbind()));
                } else {
                    plain.set_item(name, v)?;
                }
            }
        }
        let mut rest = dict_to_table(&plain, "")?;
        let mut renamed = Vec::new();
        if let Some(v) = rest.remove("lambda_") {
            rest.insert("lambda".into(), v);
            renamed.push(("lambda".to_string(), "lambda_".to_string()));
        }
        Ok(Self {
            class,
            rest,
            tables: toml::Table::new(),
            renamed,
            callables,
        })
    }

    /// Removes the callable given for `key`, if any. Another callable
    /// argument is refused.
    fn take_callable(&mut self, key: &str) -> PyResult<Option<Py<PyAny>>> {
        let mut found = None;
        for (name, f) in std::mem::take(&mut self.callables) {
            if name == key {
                found = Some(f);
            } else {
                return Err(PyTypeError::new_err(format!(
                    "{}(): argument {name}: a callable is accepted only for regressor",
                    self.class
                )));
            }
        }
        Ok(found)
    }

    /// Moves the arguments into `[plant]` (the keys `plant_keys`), `[reference]`
    /// (the `reference` argument), `[simulation]` (`sample_period` and `sim_keys`)
    /// and `[controller]` (everything else).
    fn route(&mut self, plant_keys: &[&str], sim_keys: &[&str]) -> PyResult<()> {
        let rest = std::mem::take(&mut self.rest);
        let mut sim = toml::Table::new();
        for (k, v) in rest {
            if k == "reference" {
                match v {
                    toml::Value::Table(t) => {
                        self.tables
                            .insert("reference".into(), toml::Value::Table(t));
                    }
                    _ => {
                        return Err(PyTypeError::new_err(format!(
                            "{}(): argument reference: expected a dict (a [reference] table)",
                            self.class
                        )))
                    }
                }
            } else if plant_keys.contains(&k.as_str()) {
                self.table("plant").insert(k, v);
            } else if k == "sample_period" || k == "t_end" || sim_keys.contains(&k.as_str()) {
                sim.insert(k, v);
            } else {
                self.table("controller").insert(k, v);
            }
        }
        let sampled = sim.contains_key("sample_period");
        let t_end = match sim.get("sample_period").and_then(|v| v.as_float()) {
            Some(ts) if ts.is_finite() && ts > 0.0 => (1000.0 * ts).max(1.0),
            _ => 1.0,
        };
        let t_end = sim.remove("t_end").unwrap_or(toml::Value::Float(t_end));
        sim.insert(
            "mode".into(),
            toml::Value::String(if sampled { "sampled" } else { "continuous" }.into()),
        );
        sim.insert("t_end".into(), t_end);
        self.tables
            .insert("simulation".into(), toml::Value::Table(sim));
        self.table("controller");
        Ok(())
    }

    /// The table `name`, created empty if absent.
    fn table(&mut self, name: &str) -> &mut toml::Table {
        let v = self
            .tables
            .entry(name.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        match v {
            toml::Value::Table(t) => t,
            _ => unreachable!("only tables are inserted at the top level"),
        }
    }

    /// Sets `[reference]` to `make()` when the caller gave none.
    fn default_reference(&mut self, make: impl FnOnce() -> toml::Table) {
        if !self.tables.contains_key("reference") {
            self.tables
                .insert("reference".into(), toml::Value::Table(make()));
        }
    }

    /// The document's text.
    fn finish(&mut self) -> String {
        let mut doc = std::mem::take(&mut self.tables);
        doc.insert(
            "name".into(),
            toml::Value::String(format!("{}(**kwargs)", self.class)),
        );
        toml::to_string(&doc).unwrap_or_default()
    }

    /// Designs the document as `dcarc run` designs a scenario file, through
    /// the one entry for every plant kind (`Plan::from_text`, which reads
    /// `[plant] kind`, then `Setup::from_plan`); relative paths start at
    /// `base`. A refusal is a `ScenarioError` naming the argument.
    fn design(&mut self, py: Python<'_>, base: &Path) -> PyResult<Setup> {
        let text = self.finish();
        guarded_holding_gil("building the controller", || {
            Plan::from_text(&text, base).and_then(Setup::from_plan)
        })?
        .map_err(|e| argument_error(py, e, self.class, &self.renamed))
    }

    /// The refusal of a designed setup of another plant kind than the class
    /// drives (`expected`).
    fn wrong_plant(&self, py: Python<'_>, setup: &Setup, expected: PlantKind) -> PyErr {
        let e = ScenarioError::WrongPlant {
            found: setup.kind(),
            expected,
        };
        argument_error(py, e, self.class, &self.renamed)
    }
}

/// A Python callable given as `regressor`, with the number of parameters p.
type Callback = (Py<PyAny>, usize);

/// The document of `Controller(**kwargs)`: the `[plant]` keys a single-input
/// controller knows (`order` default 1, `x0` default zeros, the true θ the
/// resolver needs set to the box midpoint), `[simulation]`, `[reference]`
/// (default constant 0) and `[controller]`. A Python callable given as
/// `regressor` is returned with p (the length of `theta_min`), and the
/// document gets a stand-in catalogue of p constant terms.
fn siso_document(
    py: Python<'_>,
    kwargs: Option<&Bound<'_, PyDict>>,
) -> PyResult<(KwargsDoc, Option<Callback>)> {
    let mut doc = KwargsDoc::new(py, "Controller", kwargs)?;
    let callback = doc.take_callable("regressor")?;
    doc.route(SISO_PLANT_KEYS, &[])?;
    let plant = doc.table("plant");
    plant.entry("order").or_insert(toml::Value::Integer(1));
    let p = plant
        .get("theta_min")
        .and_then(|v| v.as_array())
        .map_or(0, |a| a.len());
    if let Some(cb) = &callback {
        if !cb.bind(py).is_callable() {
            return Err(PyTypeError::new_err(format!(
                "regressor: expected a list of catalogue terms or a callable phi(x), got {}",
                type_name(cb.bind(py))
            )));
        }
        let constant = || {
            let mut t = toml::Table::new();
            t.insert("kind".into(), toml::Value::String("constant".into()));
            toml::Value::Table(t)
        };
        plant.insert(
            "regressor".into(),
            toml::Value::Array((0..p).map(|_| constant()).collect()),
        );
    }
    // The true θ does not reach the controller; the resolver needs one.
    if !plant.contains_key("theta") {
        if let Some(mid) = midpoint(plant) {
            plant.insert("theta".into(), mid);
        }
    }
    if !plant.contains_key("x0") {
        let n = plant
            .get("order")
            .and_then(|v| v.as_integer())
            .unwrap_or(1)
            .clamp(1, 64);
        plant.insert(
            "x0".into(),
            toml::Value::Array((0..n).map(|_| toml::Value::Float(0.0)).collect()),
        );
    }
    if callback.is_some() {
        let dp = doc
            .tables
            .get("controller")
            .and_then(|c| c.get("delta_phi"))
            .and_then(|v| v.as_str().map(str::to_string));
        if dp.as_deref() == Some("catalogue") {
            return Err(PyValueError::new_err(
                "delta_phi = \"catalogue\" needs the closed-form bounds of catalogue terms; \
                 with a Python regressor use \"computed\" (from φ(x), φ_d and the box) or \
                 \"constant\" with delta_phi_value",
            ));
        }
    }
    doc.default_reference(|| {
        let mut t = toml::Table::new();
        t.insert("kind".into(), toml::Value::String("constant".into()));
        t.insert("value".into(), toml::Value::Float(0.0));
        t
    });
    Ok((doc, callback.map(|c| (c, p))))
}

/// The document of `ArmController(**kwargs)`: every `[plant]` key (with
/// `kind = "manipulator"`), `[simulation]` (also `substeps`), `[reference]`
/// (default: hold every joint of the URDF, read relative to `base`, at 0) and
/// `[controller]`.
fn arm_document(
    py: Python<'_>,
    base: &Path,
    kwargs: Option<&Bound<'_, PyDict>>,
) -> PyResult<KwargsDoc> {
    let mut doc = KwargsDoc::new(py, "ArmController", kwargs)?;
    doc.take_callable("")?;
    doc.route(ARM_PLANT_KEYS, &["substeps"])?;
    doc.table("plant")
        .insert("kind".into(), toml::Value::String("manipulator".into()));
    let plant = doc.table("plant").clone();
    let n = guarded_holding_gil("reading the URDF", move || {
        dcarc_sim::arm::resolve::plant_joints(&plant, base, dcarc_sim::arm::urdf::load)
    })?
    .unwrap_or(1);
    doc.default_reference(|| hold_reference(n));
    Ok(doc)
}

/// The midpoint of `theta_min`/`theta_max` when both are equal-length arrays
/// of numbers.
fn midpoint(plant: &toml::Table) -> Option<toml::Value> {
    let num = |v: &toml::Value| v.as_float().or_else(|| v.as_integer().map(|i| i as f64));
    let lo = plant.get("theta_min")?.as_array()?;
    let hi = plant.get("theta_max")?.as_array()?;
    if lo.len() != hi.len() {
        return None;
    }
    let mid = lo
        .iter()
        .zip(hi)
        .map(|(a, b)| Some(toml::Value::Float(0.5 * (num(a)? + num(b)?))))
        .collect::<Option<Vec<_>>>()?;
    Some(toml::Value::Array(mid))
}

/// A `[reference]` that holds every joint at 0.
fn hold_reference(n: usize) -> toml::Table {
    let mut joint = toml::Table::new();
    joint.insert("kind".into(), toml::Value::String("constant".into()));
    joint.insert("value".into(), toml::Value::Float(0.0));
    let mut t = toml::Table::new();
    t.insert("kind".into(), toml::Value::String("per_joint".into()));
    t.insert(
        "joints".into(),
        toml::Value::Array((0..n).map(|_| toml::Value::Table(joint.clone())).collect()),
    );
    t
}

// ---------------------------------------------------------------------------
// Manipulators: dcarc.ArmController
// ---------------------------------------------------------------------------

type ArmLaw = DArmController<f64, ArmModelKind>;

/// A manipulator controller: one of the eight arm laws of docs/theory.md §10
/// — ``pd``, ``pd_gravity`` …, ``slotine_li``, ``dcal``, ``arc``, ``drc``,
/// ``dcarc`` (see ``controller.law`` in docs/scenarios.md) — over the URDF
/// (or inline linear-axis) regressor Y(q, q̇, q̇_r, q̈_r) of (R1)–(R2).
///
/// Build it from a manipulator scenario (``scenario.controller()``) or from
/// keyword arguments named as the scenario keys::
///
///     arm = dcarc.ArmController(
///         urdf="robots/planar2.urdf", box_relative=0.3,
///         law="dcarc", lambda_=5.0, k_s=[60.0, 20.0], gamma=2.0,
///         epsilon=[1.0, 0.5], zeta="estimate", e_max=0.3,
///         sample_period=1e-3)
///
/// Every ``[plant]`` key (``urdf`` relative to ``base_dir``, default the
/// current directory), ``sample_period``, ``reference`` (a ``[reference]``
/// table; default: hold 0), ``t_end`` and every ``[controller]`` key
/// (``lambda`` is spelt ``lambda_``) are validated and designed as a scenario
/// file is. ``zeta = "estimate"`` samples the reference over [0, t_end]
/// (default 1 s, or 1000 samples): give the reference and horizon the
/// controller will run on to get the scenario's own design.
#[pyclass(module = "dcarc", name = "ArmController")]
pub struct ArmController {
    core: Driven<ArmLaw>,
    name: &'static str,
    theta_hat0: Option<Vec<f64>>,
    bufs: [Vec<f64>; 5],
    yd_buf: Vec<f64>,
}

impl ArmController {
    /// The controller of a designed manipulator scenario.
    pub fn from_setup(setup: &ArmSetup) -> PyResult<Self> {
        let law = setup.controller.clone();
        let c = &setup.plan.controller;
        let theta_hat0 = c.law.adaptation().map(|a| a.theta_hat0.clone());
        let state = law
            .initial_state(theta_hat0.as_deref())
            .map_err(|e| PyValueError::new_err(format!("initial state: {e}")))?;
        let n = law.joints();
        Ok(Self {
            name: c.kind().name(),
            core: Driven::new(law, state, setup.plan.timing.sample_period()),
            theta_hat0,
            bufs: std::array::from_fn(|_| Vec::with_capacity(n)),
            yd_buf: Vec::new(),
        })
    }

    #[allow(clippy::too_many_arguments)]
    fn read_inputs(
        &mut self,
        q: &Bound<'_, PyAny>,
        dq: &Bound<'_, PyAny>,
        q_d: &Bound<'_, PyAny>,
        dq_d: &Bound<'_, PyAny>,
        ddq_d: &Bound<'_, PyAny>,
        y_d: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<bool> {
        let n = self.core.law.joints();
        let names = ["q", "dq", "q_d", "dq_d", "ddq_d"];
        for (i, obj) in [q, dq, q_d, dq_d, ddq_d].into_iter().enumerate() {
            read_vec(obj, names[i], &mut self.bufs[i])?;
            check_len(names[i], &self.bufs[i], n, "one per joint")?;
        }
        match y_d {
            None => Ok(false),
            Some(y) => {
                let shape_ok = y
                    .getattr("ndim")
                    .and_then(|d| d.extract::<usize>())
                    .is_ok_and(|d| d == 2);
                // A 2-D n × p array is read column-major (the core's layout).
                let flat = if shape_ok {
                    y.call_method1("ravel", ("F",))?
                } else {
                    y.clone()
                };
                read_vec(&flat, "y_d", &mut self.yd_buf)?;
                check_len(
                    "y_d",
                    &self.yd_buf,
                    n * self.core.law.num_params(),
                    "the n × p regressor Y_d, column-major when flat",
                )?;
                Ok(true)
            }
        }
    }
}

#[pymethods]
impl ArmController {
    #[new]
    #[pyo3(signature = (base_dir = None, **kwargs))]
    fn py_new(
        py: Python<'_>,
        base_dir: Option<PathBuf>,
        kwargs: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let base = base_dir.unwrap_or_else(|| PathBuf::from("."));
        let mut doc = arm_document(py, &base, kwargs)?;
        match doc.design(py, &base)? {
            Setup::Arm(s) => Self::from_setup(&s),
            other => Err(doc.wrong_plant(py, &other, PlantKind::Manipulator)),
        }
    }

    /// One sampled-data step — the core's ``ArmController::step``, the
    /// function the simulator's sampled loop and the PUMA 560 firmware loop
    /// call: τ = the law's terms (R3)–(R10) (``terms`` has each), then
    /// θ̂ ← clamp(θ̂ + T_s Γ adapt) for the adaptive laws.
    ///
    /// Args:
    ///     t: time, s.
    ///     q, dq: measured joint positions and velocities (n each).
    ///     q_d, dq_d, ddq_d: the reference and its first two derivatives.
    ///     y_d: optional tabulated Y_d = Y(q_d, q̇_d, q̇_d, q̈_d), an n × p array
    ///         (read only by dcal, drc, dcarc).
    ///     dt: the period of this step; default ``sample_period``.
    ///
    /// Returns:
    ///     τ, a new numpy array of n torques (forces for prismatic joints).
    ///
    /// NaN or infinite inputs report a fault (``terms["status"]``), return the
    /// fault torque and leave θ̂ unchanged.
    #[pyo3(signature = (t, q, dq, q_d, dq_d, ddq_d, y_d = None, dt = None))]
    #[allow(clippy::too_many_arguments)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        t: f64,
        q: &Bound<'_, PyAny>,
        dq: &Bound<'_, PyAny>,
        q_d: &Bound<'_, PyAny>,
        dq_d: &Bound<'_, PyAny>,
        ddq_d: &Bound<'_, PyAny>,
        y_d: Option<&Bound<'_, PyAny>>,
        dt: Option<f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let ts = self.core.period(dt)?;
        let tab = self.read_inputs(q, dq, q_d, dq_d, ddq_d, y_d)?;
        let input = arm_input(t, &self.bufs, tab.then_some(self.yd_buf.as_slice()));
        let tau = self.core.step(&input, ts)?;
        Ok(array(py, tau))
    }

    /// The continuous-time law at the current θ̂ (or at ``theta_hat``)
    /// without changing it — the core's ``evaluate``. Returns τ; ``terms``
    /// has ``theta_hat_dot`` = Proj(Γ adapt) for the user's own integrator.
    #[pyo3(signature = (t, q, dq, q_d, dq_d, ddq_d, theta_hat = None, y_d = None))]
    #[allow(clippy::too_many_arguments)]
    fn evaluate<'py>(
        &mut self,
        py: Python<'py>,
        t: f64,
        q: &Bound<'_, PyAny>,
        dq: &Bound<'_, PyAny>,
        q_d: &Bound<'_, PyAny>,
        dq_d: &Bound<'_, PyAny>,
        ddq_d: &Bound<'_, PyAny>,
        theta_hat: Option<&Bound<'_, PyAny>>,
        y_d: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let tab = self.read_inputs(q, dq, q_d, dq_d, ddq_d, y_d)?;
        let mut state = None;
        if let Some(th) = theta_hat {
            let mut s = self.core.state.clone();
            let mut buf = Vec::new();
            read_vec(th, "theta_hat", &mut buf)?;
            check_len("theta_hat", &buf, s.theta_hat.len(), "one per parameter")?;
            s.theta_hat.as_mut_slice().copy_from_slice(&buf);
            state = Some(s);
        }
        let input = arm_input(t, &self.bufs, tab.then_some(self.yd_buf.as_slice()));
        let tau = self.core.evaluate(state.as_ref(), &input)?;
        Ok(array(py, tau))
    }

    /// Every term of the last step as a new dict: ``tau`` (applied),
    /// ``tau_law`` (before limits; = ``tau_model + tau_ks + tau_kn + tau_s2 +
    /// tau_pd + tau_dcal``), ``tau_model`` (Yθ̂, Y_dθ̂, …), ``tau_ks`` (−K_s s,
    /// (R5)), ``tau_kn`` (−k_n(e) s, (R7)/(R9)), ``tau_s2`` ((R6)),
    /// ``tau_pd``, ``tau_dcal``, ``e``, ``de``, ``s`` (ė + Λe, (R3)), ``h``
    /// ((R6)), ``adapt``, ``theta_hat_dot`` as numpy arrays; ``k_n`` (float);
    /// ``status``.
    #[getter]
    fn terms<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let o = &self.core.out;
        let d = PyDict::new(py);
        for (k, v) in [
            ("tau", o.tau.as_slice()),
            ("tau_law", o.tau_law.as_slice()),
            ("tau_model", o.tau_model.as_slice()),
            ("tau_ks", o.tau_ks.as_slice()),
            ("tau_kn", o.tau_kn.as_slice()),
            ("tau_s2", o.tau_s2.as_slice()),
            ("tau_pd", o.tau_pd.as_slice()),
            ("tau_dcal", o.tau_dcal.as_slice()),
            ("e", o.e.as_slice()),
            ("de", o.de.as_slice()),
            ("s", o.s.as_slice()),
            ("h", o.h.as_slice()),
            ("adapt", o.adapt.as_slice()),
            ("theta_hat_dot", o.theta_hat_dot.as_slice()),
        ] {
            d.set_item(k, array(py, v))?;
        }
        d.set_item("k_n", o.k_n)?;
        d.set_item("status", status_word(o.status))?;
        Ok(d)
    }

    /// Restarts the law: θ̂(0) (``theta_hat0``, default what it was built
    /// with; clamped into the box for the projected laws), last τ and the
    /// fault count zeroed.
    #[pyo3(signature = (theta_hat0 = None))]
    fn reset(&mut self, theta_hat0: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        let mut th = self.theta_hat0.clone();
        if let Some(v) = theta_hat0 {
            let mut buf = Vec::new();
            read_vec(v, "theta_hat0", &mut buf)?;
            check_len(
                "theta_hat0",
                &buf,
                self.core.law.num_params(),
                "one per parameter",
            )?;
            th = Some(buf);
        }
        let state = self
            .core
            .law
            .initial_state(th.as_deref())
            .map_err(|e| PyValueError::new_err(format!("theta_hat0: {e}")))?;
        self.core.restart(state);
        Ok(())
    }

    /// Y_d = Y(q_d, q̇_d, q̇_d, q̈_d), the desired regressor of (R4) — what an
    /// off-line table stores and ``step(..., y_d=...)`` reads — as a new
    /// n × p numpy array (the core's ``desired_regressor``).
    fn desired_regressor<'py>(
        &mut self,
        py: Python<'py>,
        q_d: &Bound<'_, PyAny>,
        dq_d: &Bound<'_, PyAny>,
        ddq_d: &Bound<'_, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let n = self.core.law.joints();
        let p = self.core.law.num_params();
        let names = ["q_d", "dq_d", "ddq_d"];
        let mut v: [Vec<f64>; 3] = Default::default();
        for (i, obj) in [q_d, dq_d, ddq_d].into_iter().enumerate() {
            read_vec(obj, names[i], &mut v[i])?;
            check_len(names[i], &v[i], n, "one per joint")?;
        }
        let mut y = vec![0.0; n * p];
        self.core.law.desired_regressor(&v[0], &v[1], &v[2], &mut y);
        // Column-major n × p: the transpose of the p × n row-major array.
        array(py, &y)
            .reshape([p, n])?
            .call_method0("transpose")?
            .call_method0("copy")
    }

    /// The parameter estimate θ̂ (a copy; θ_0 for the non-adaptive laws).
    #[getter]
    fn theta_hat<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array(py, self.core.state.theta_hat.as_slice())
    }

    /// The names of the parameters, in θ's order (``link1.m``, ``joint1.f_v`` …).
    #[getter]
    fn param_names(&self) -> Vec<String> {
        self.core.law.model().dynamics().param_names()
    }

    /// Number of faulted steps since the start (or the last :meth:`reset`).
    #[getter]
    fn faults(&self) -> u64 {
        self.core.state.faults
    }

    /// The number of joints n.
    #[getter]
    fn joints(&self) -> usize {
        self.core.law.joints()
    }

    /// The number of parameters p.
    #[getter]
    fn num_params(&self) -> usize {
        self.core.law.num_params()
    }

    /// The law's scenario name (``"dcarc"``, ``"arc"`` …).
    #[getter]
    fn law(&self) -> &'static str {
        self.name
    }

    /// T_s of :meth:`step`, s (None for a continuous-time scenario).
    #[getter]
    fn sample_period(&self) -> Option<f64> {
        self.core.ts
    }

    fn __repr__(&self) -> String {
        format!(
            "<dcarc.ArmController law={:?} joints={} p={} sample_period={}>",
            self.name,
            self.core.law.joints(),
            self.core.law.num_params(),
            period(self.core.ts)
        )
    }
}

/// The core's step input from the buffers `read_inputs` filled
/// (`q, dq, q_d, dq_d, ddq_d`) and an optional tabulated Y_d.
fn arm_input<'a>(t: f64, bufs: &'a [Vec<f64>; 5], y_d: Option<&'a [f64]>) -> ArmInput<'a, f64> {
    let [q, dq, q_d, dq_d, ddq_d] = bufs;
    ArmInput {
        t,
        q,
        dq,
        q_d,
        dq_d,
        ddq_d,
        y_d,
    }
}

// ---------------------------------------------------------------------------
// Scenario.reference(t)
// ---------------------------------------------------------------------------

/// `scenario.reference(t)` for a single-input scenario: [y_d, …, y_d^(n)].
pub fn siso_reference<'py>(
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
pub type Targets<'py> = (
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
);

/// `scenario.reference(t)` for a manipulator: (q_d, q̇_d, q̈_d).
pub fn arm_reference<'py>(
    py: Python<'py>,
    reference: &ArmReference,
    n: usize,
    t: f64,
) -> Targets<'py> {
    let mut out = JointTargets::new(n);
    reference.eval(t, &mut out);
    (array(py, &out.q), array(py, &out.dq), array(py, &out.ddq))
}
