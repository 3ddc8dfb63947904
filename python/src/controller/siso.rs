//! `dcarc.Controller`: a single-input ARC-family law of the core
//! (`dcarc::Controller`, eqs. (6)–(8), (11)–(16), (25)–(33)) in the user's
//! own loop, with the scenario's catalogue regressor or a Python callable
//! (`regressor.rs`), driven through the core's step shape (`step.rs`).

use super::kwargs::siso_document;
use super::regressor::PyRegressor;
use super::step::{period, status_word, Driven};
use crate::args::{check_len, read_vec};
use crate::convert::array;
use dcarc::nalgebra::Dyn;
use dcarc::{ControllerState, SampledControl, Status, StepInput, StepOutput};
use dcarc_sim::siso::regressor::Catalogue;
use dcarc_sim::siso::{self, ControllerPlan, LoopController};
use dcarc_sim::{Designed, PlantKind, Setup};
use numpy::PyArray1;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::Path;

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
