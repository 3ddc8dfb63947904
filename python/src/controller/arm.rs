//! `dcarc.ArmController`: a manipulator law of the core
//! (`dcarc::arm::ArmController`, the eight laws of (R3)–(R10)) in the user's
//! own loop, driven through the core's step shape (`step.rs`).

use super::kwargs::arm_document;
use super::step::{period, status_word, Driven};
use crate::args::{check_len, read_vec};
use crate::convert::array;
use dcarc::arm::{ArmInput, DArmController};
use dcarc_sim::arm::plan::ArmModelKind;
use dcarc_sim::arm::ArmSetup;
use dcarc_sim::{PlantKind, Setup};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;

type ArmLaw = DArmController<f64, ArmModelKind>;

/// A manipulator controller: one of the eight arm laws of docs/theory.md §10
/// — ``pd`` (with G(q; θ_0) unless ``gravity_compensation = false``), ``ct``,
/// ``passivity``, ``ac`` (Slotine–Li), ``dcal``, ``drc``, ``arc``, ``dcarc``
/// (see ``controller.law`` in docs/scenarios.md) — over the URDF (or inline
/// linear-axis) regressor Y(q, q̇, q̇_r, q̈_r) of (R1)–(R2).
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
