//! The closed loop: a scenario's plant, reference and controller, simulated
//! in continuous time or as a sampled-data system (spec §6).
//!
//! # Continuous mode (what the theorems speak of)
//! The ODE state is `[x (n) | θ̂ (p) | x_c (n_c)]`. The right-hand side
//! evaluates the reference at `t`, the controller law at the exact state
//! (no sensor model), and the plant `x⁽ⁿ⁾ = φ(x)ᵀθ + Δ(x,t) + u`, with
//! `dθ̂/dt = Proj(Γτ)` and `dx_c/dt = A_c x_c + B_c e_1`. After every accepted
//! integrator step θ̂ is clamped into its box (an RK stage can overshoot the
//! box by O(h) because the projection is discontinuous). Rows are logged at
//! `t_j = j·output_interval` (the integrator lands on them exactly); metrics
//! use the logged rows.
//!
//! # Sampled mode (what a real controller runs)
//! For every sample `k = 0, 1, …, K−1` with `t_k = k·T_s`, in this order:
//! 1. **sample**: measure `y_k = Q(x(t_k) + w_k)` (Gaussian noise `w`, then
//!    quantisation `Q`, per state entry);
//! 2. **reference**: `y_d(t_k) … y_d^(n)(t_k)`, and `φ_d(t_k)` from the
//!    off-line table if the scenario asks for one;
//! 3. **law**: evaluate `u_k` and all terms from `y_k` and the state
//!    `(θ̂_k, x_c,k)`;
//! 4. **log** (every `m`-th sample) and update the metrics (every sample),
//!    with the true error `x(t_k) − x_d(t_k)`;
//! 5. **discrete update**: `θ̂_{k+1} = clamp(θ̂_k + T_s Γ τ_k)`,
//!    `x_c,k+1 = x_c,k + T_s ẋ_c,k` (skipped on a fault);
//! 6. **hold and integrate**: `u_k` is held constant (zero-order hold) while
//!    the plant is integrated from `t_k` to `t_{k+1}` with `substeps` RK4
//!    steps (Δ(x,t) varies continuously inside the interval);
//! 7. **divergence check** of the plant state.
//!
//! A final row at `t_K = t_end` is logged after the last interval.

use crate::error::FieldError;
use crate::integrate::{DormandPrince54, DpOptions, OdeSystem, Rk4};
use crate::metrics::{Metrics, MetricsAccumulator};
use crate::noise::{quantize, Disturbance, GaussianNoise};
use crate::reference::Reference;
use crate::regressor::Catalogue;
use crate::scenario::{
    DeltaPhiSpec, HBoundSpec, IntegratorKind, LawKind, Mode, PhiDSource, RobustFormSpec, Scenario,
    ScenarioError,
};
use dcarc::nalgebra::{DMatrix, DVector, Dyn};
use dcarc::pid::{Pid, PidGains, PidOutput, PidState};
use dcarc::{
    AdaptationRate, Compensator, Controller, ControllerState, DeltaPhi, DesignReport, Gains,
    HBound, NormalFormSpec, ParamBox, RegressorSource, RobustForm, Status, StepInput, StepOutput,
    XiSystem,
};
use serde::Serialize;
use std::fmt;

/// The controller type scenarios build: `f64`, dimensions chosen at run time.
pub type DynController = Controller<f64, Catalogue, Dyn, Dyn, Dyn>;
/// Its state.
pub type DynState = ControllerState<f64, Dyn, Dyn>;
/// Its step output.
pub type DynOutput = StepOutput<f64, Dyn, Dyn, Dyn>;

/// The true plant `x⁽ⁿ⁾ = φ(x)ᵀθ + Δ(x,t) + u` in normal form (22).
#[derive(Debug, Clone)]
pub struct Plant {
    regressor: Catalogue,
    theta: Vec<f64>,
    disturbance: Disturbance,
    phi: Vec<f64>,
}

impl Plant {
    /// Builds the plant from its regressor, true θ and Δ.
    pub fn new(regressor: Catalogue, theta: Vec<f64>, disturbance: Disturbance) -> Self {
        let p = theta.len();
        Self {
            regressor,
            theta,
            disturbance,
            phi: vec![0.0; p],
        }
    }

    /// Order n.
    pub fn order(&self) -> usize {
        self.regressor.max_state_index().max(1)
    }

    /// True parameters θ.
    pub fn theta(&self) -> &[f64] {
        &self.theta
    }

    /// `x⁽ⁿ⁾ = φ(x)ᵀθ + Δ(x,t) + u`.
    #[inline]
    pub fn highest_derivative(&mut self, t: f64, x: &[f64], u: f64) -> f64 {
        self.regressor.eval(x, &mut self.phi);
        let mut acc = u + self.disturbance.eval(t, x);
        for (p, th) in self.phi.iter().zip(&self.theta) {
            acc += p * th;
        }
        acc
    }

    /// `dx = [x_2, …, x_n, x⁽ⁿ⁾]`.
    #[inline]
    pub fn derivative(&mut self, t: f64, x: &[f64], u: f64, dx: &mut [f64]) {
        let n = x.len();
        dx[..n - 1].copy_from_slice(&x[1..n]);
        dx[n - 1] = self.highest_derivative(t, x, u);
    }
}

/// The controller of a run: one of the core's laws.
#[derive(Debug, Clone)]
#[allow(clippy::large_enum_variant)] // one per run, never in a collection
pub enum LoopController {
    /// The ARC/DCARC family (ARC, DCARC, DRC, AC, DC-AC): one law, `dcarc::law`.
    Law(DynController),
    /// The PID baseline, `dcarc::pid`.
    Pid(Pid<f64>),
}

impl LoopController {
    /// The ARC-family law, if this is one.
    pub fn law(&self) -> Option<&DynController> {
        match self {
            LoopController::Law(c) => Some(c),
            LoopController::Pid(_) => None,
        }
    }
}

/// Everything a run needs, built and validated from a [`Scenario`].
pub struct Setup {
    /// The scenario.
    pub scenario: Scenario,
    /// The designed controller.
    pub controller: LoopController,
    /// What the design guarantees (meaningful when [`Setup::has_guarantee`]).
    pub report: DesignReport,
    /// The true plant.
    pub plant: Plant,
    /// The reference.
    pub reference: Box<dyn Reference>,
    /// θ̂(0) (empty for PID).
    pub theta_hat0: Vec<f64>,
    /// The error system (28)–(30) with P_ξ (empty for the first-order law).
    pub xi: XiSystem<f64, Dyn>,
    /// For `delta_phi = "catalogue"` in the normal form: the region
    /// `|x_j| ≤ region[j]` over which δ_φ of (23) was computed.
    pub region: Option<Vec<f64>>,
    /// The δ_φ vector of (23) the normal-form design used (empty for n = 1).
    pub delta_phi: Vec<f64>,
}

impl fmt::Debug for Setup {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Setup")
            .field("scenario", &self.scenario.name)
            .field("report", &self.report)
            .finish()
    }
}

fn design_error(path: &str, e: dcarc::DesignError) -> ScenarioError {
    use dcarc::DesignError as D;
    // Name the scenario field the refused condition is about.
    let (field, value) = match &e {
        D::Condition { name, lhs, .. } => {
            let f = if name.contains("k_s1") {
                "controller.k_s1".to_string()
            } else if name.contains("k_Q") {
                "controller.k_q".to_string()
            } else if name.contains("Q_xi") {
                "controller.q_xi".to_string()
            } else {
                path.to_string()
            };
            (f, lhs.to_string())
        }
        D::InvalidValue {
            name, index, value, ..
        } => {
            let idx = index.map_or(String::new(), |i| format!("[{i}]"));
            (format!("{path}.{name}{idx}"), value.to_string())
        }
        D::NotHurwitz { .. } => (
            "controller.l_bar".to_string(),
            "(with the compensator)".to_string(),
        ),
        _ => (path.to_string(), "(design)".to_string()),
    };
    ScenarioError::Field(FieldError::new(field, value, e.to_string()))
}

fn empty_xi() -> XiSystem<f64, Dyn> {
    let empty = DMatrix::zeros(0, 0);
    XiSystem {
        a_xi: empty.clone(),
        b_xi: DVector::zeros(0),
        q_xi: empty.clone(),
        p_xi: empty,
        lyapunov_residual: 0.0,
        lambda_min_p: f64::INFINITY,
        lambda_max_p: 0.0,
        lambda_min_q: f64::INFINITY,
        k_q: 0.0,
        delta_xi: 0.0,
        delta_x_xi: 0.0,
    }
}

/// A report for a controller without a guarantee (PID): every bound is NaN.
fn no_guarantee_report(n: usize) -> DesignReport {
    DesignReport {
        n,
        n_c: 0,
        k_s1: f64::NAN,
        k_s1_required: f64::NAN,
        lambda_v: f64::NAN,
        epsilon: f64::NAN,
        predicted_final_vs: f64::NAN,
        predicted_final_e1: f64::NAN,
        e1_per_sqrt_vs: f64::NAN,
        conditions: dcarc::Conditions::default(),
    }
}

impl Setup {
    /// Designs the controller and builds plant and reference. The design's
    /// conditions ((12)/(34)) are checked here; a refusal names the condition.
    pub fn new(scenario: &Scenario) -> Result<Self, ScenarioError> {
        scenario.validate()?;
        let pl = &scenario.plant;
        let c = &scenario.controller;
        let n = pl.order;
        let p = pl.regressor.len();
        let theta_bar: Vec<f64> = (0..p)
            .map(|i| pl.theta_min[i].abs().max(pl.theta_max[i].abs()))
            .collect();
        let model = Catalogue::new(pl.regressor.clone(), theta_bar, scenario.delta());
        let reference = scenario.reference.build();
        let plant = Plant::new(model.clone(), pl.theta.clone(), pl.disturbance.build());
        if c.law == LawKind::Pid {
            let ps = c.pid.clone().unwrap_or_default();
            let mut g = match ps.omega {
                Some(w) => {
                    PidGains::pole_placement(n, w).map_err(|e| design_error("controller.pid", e))?
                }
                None => {
                    let kp = ps.kp.unwrap_or(0.0);
                    let ki = ps.ki.unwrap_or(0.0);
                    let kd = ps.kd.unwrap_or(0.0);
                    let ti = if ki > 0.0 { kp / ki } else { 1.0 };
                    let td = if kp > 0.0 { kd / kp } else { 0.0 };
                    PidGains {
                        kp,
                        ki,
                        kd,
                        t_f: (td / 10.0).max(1e-4),
                        t_t: if td > 0.0 { (ti * td).sqrt() } else { ti },
                        u_limits: None,
                    }
                }
            };
            if let Some(v) = ps.t_f {
                g.t_f = v;
            }
            if let Some(v) = ps.t_t {
                g.t_t = v;
            }
            g.u_limits = c.u_limits.as_ref().map(|v| (v[0], v[1]));
            let pid = Pid::new(g).map_err(|e| design_error("controller.pid", e))?;
            return Ok(Self {
                scenario: scenario.clone(),
                controller: LoopController::Pid(pid),
                report: no_guarantee_report(n),
                plant,
                reference,
                theta_hat0: Vec::new(),
                xi: empty_xi(),
                region: None,
                delta_phi: Vec::new(),
            });
        }
        let theta_box = ParamBox::new(
            DVector::from_vec(pl.theta_min.clone()),
            DVector::from_vec(pl.theta_max.clone()),
        )
        .map_err(|e| design_error("plant.theta_min", e))?;
        let gamma_v = match c.law {
            LawKind::Drc => DVector::zeros(p),
            _ => DVector::from_vec(c.gamma.clone().unwrap_or_else(|| vec![0.0; p])),
        };
        let gamma =
            AdaptationRate::new(gamma_v).map_err(|e| design_error("controller.gamma", e))?;
        let plain_adaptive = matches!(c.law, LawKind::Ac | LawKind::Dcac);
        let gains = Gains {
            k: c.k.unwrap_or(1.0),
            epsilon: c.epsilon.unwrap_or(1.0),
            k_s1: c.k_s1,
            robust: match (plain_adaptive, c.robust) {
                (true, _) => RobustForm::Off,
                (false, RobustFormSpec::Tanh) => RobustForm::Tanh,
                (false, RobustFormSpec::Quadratic) => RobustForm::Quadratic,
            },
            h_bound: match c.h_bound {
                HBoundSpec::Elementwise => HBound::Elementwise,
                HBoundSpec::Norm => HBound::Norm,
                HBoundSpec::Given => HBound::Given(c.h_given.unwrap_or(0.0)),
            },
        };
        let source = match c.law {
            LawKind::Arc | LawKind::Ac => RegressorSource::Measured,
            _ => RegressorSource::Desired,
        };
        // Plain adaptive control has no φ̃ domination: k_s1 = k.
        let delta_phi = match (plain_adaptive, c.delta_phi) {
            (true, _) => DeltaPhi::Constant(0.0),
            (false, DeltaPhiSpec::Computed) => DeltaPhi::Computed,
            (false, DeltaPhiSpec::Catalogue) => DeltaPhi::Model,
            (false, DeltaPhiSpec::Constant) => {
                DeltaPhi::Constant(c.delta_phi_value.as_ref().map_or(0.0, |v| v[0]))
            }
        };
        let nc = c.compensator.len();
        let nx = nc + n - 1;
        let (mut controller, report, xi, region, delta_phi_used) = if n == 1 && nc == 0 {
            let spec = dcarc::FirstOrderSpec {
                source,
                theta_box,
                gamma,
                gains,
                delta_phi,
            };
            let (ctrl, report) = dcarc::first_order(model, spec, Dyn(1), Dyn(0))
                .map_err(|e| design_error("controller", e))?;
            (ctrl, report, empty_xi(), None, Vec::new())
        } else {
            let (a_rows, b, cc) = c.compensator.matrices();
            let comp = Compensator {
                a: DMatrix::from_fn(nc, nc, |i, j| a_rows[i][j]),
                b: DVector::from_vec(b),
                c: DVector::from_vec(cc),
            };
            let mut region = None;
            let dphi: Vec<f64> = match (source, plain_adaptive, c.delta_phi) {
                (RegressorSource::Measured, _, _) | (_, true, _) => vec![0.0; n],
                (_, _, DeltaPhiSpec::Constant) => {
                    c.delta_phi_value.clone().unwrap_or_else(|| vec![0.0; n])
                }
                _ => {
                    // (23) over the region |x_j| ≤ max_t |x_d,j| + m_j (mean-value theorem).
                    let mut peak = vec![0.0f64; n];
                    let mut yd = vec![0.0; n + 1];
                    let samples = 20_000;
                    for k in 0..=samples {
                        reference.eval(
                            scenario.simulation.t_end * k as f64 / samples as f64,
                            &mut yd,
                        );
                        for j in 0..n {
                            peak[j] = peak[j].max(yd[j].abs());
                        }
                    }
                    let m: Vec<f64> = (0..n)
                        .map(|j| {
                            peak[j]
                                + c.region_margin
                                    .as_ref()
                                    .map_or(0.1 + 0.25 * peak[j], |m| m[j])
                        })
                        .collect();
                    let d = (1..=n).map(|j| model.delta_phi_region(&m, j)).collect();
                    region = Some(m);
                    d
                }
            };
            let q_xi = c
                .q_xi
                .as_ref()
                .map(|rows| DMatrix::from_fn(nx, nx, |i, j| rows[i][j]));
            let l_bar = c.l_bar.clone().unwrap_or_default();
            let spec = NormalFormSpec {
                source,
                theta_box,
                gamma,
                gains,
                l_bar: &l_bar,
                compensator: comp,
                q_xi,
                k_q: c.k_q,
                delta_phi: &dphi,
            };
            let (ctrl, report, xi) = dcarc::normal_form(model, spec, Dyn(n), Dyn(nx))
                .map_err(|e| design_error("controller", e))?;
            (ctrl, report, xi, region, dphi)
        };
        if plain_adaptive {
            controller = controller.without_projection();
        }
        if let Some(&[lo, hi]) = c.u_limits.as_deref() {
            controller = controller
                .with_input_limits(Some((lo, hi)))
                .map_err(|e| design_error("controller.u_limits", e))?;
        }
        let theta_hat0 = c
            .theta_hat0
            .clone()
            .unwrap_or_else(|| controller.theta_box().midpoint().as_slice().to_vec());
        Ok(Self {
            scenario: scenario.clone(),
            controller: LoopController::Law(controller),
            report,
            plant,
            reference,
            theta_hat0,
            xi,
            region,
            delta_phi: delta_phi_used,
        })
    }

    /// `V_s` of (37) from the true error `e` and the compensator state
    /// (`½z²` for the first-order law); NaN for a controller without one (PID).
    pub fn lyapunov_value(&self, e: &[f64], x_c: &[f64]) -> f64 {
        let Some(ctrl) = self.controller.law() else {
            return f64::NAN;
        };
        let l = ctrl.l_bar();
        let cc = &ctrl.compensator().c;
        let n = e.len();
        let mut xi = e[n - 1];
        for i in 0..n - 1 {
            xi += l[i] * e[i];
        }
        for (j, &v) in x_c.iter().enumerate() {
            xi += cc[j] * v;
        }
        self.xi.lyapunov_value(x_c, &e[..n - 1], xi)
    }

    /// `true` for the first-order setting (n = 1, no compensator), whose
    /// envelope check is reported in z² units as Theorem 1/2 state it.
    pub fn is_first_order(&self) -> bool {
        self.scenario.plant.order == 1 && self.scenario.controller.compensator.is_empty()
    }

    /// `true` when Theorems 1–3 apply (ARC, DCARC, DRC); false for AC and PID.
    pub fn has_guarantee(&self) -> bool {
        self.scenario.controller.law.has_guarantee()
    }

    /// `true` when θ̂ is projected (every law but the plain adaptive ones).
    pub fn projects(&self) -> bool {
        !matches!(self.scenario.controller.law, LawKind::Ac | LawKind::Dcac)
    }

    /// The parameter box (from the scenario).
    pub fn theta_in_box(&self, th: &[f64]) -> bool {
        let pl = &self.scenario.plant;
        th.iter()
            .zip(pl.theta_min.iter().zip(&pl.theta_max))
            .all(|(v, (lo, hi))| v >= lo && v <= hi)
    }
}

/// The terms of one controller step, whatever the controller.
#[derive(Debug, Clone, PartialEq)]
pub struct Terms {
    /// Applied input u.
    pub u: f64,
    /// Unsaturated law output.
    pub alpha: f64,
    /// Model compensation α_f / u_f (PID: 0).
    pub alpha_f: f64,
    /// Linear feedback α_s1 / u_s1 (PID: P + I + D).
    pub alpha_s1: f64,
    /// Nonlinear robust feedback α_s2 / u_s2 (PID: 0).
    pub alpha_s2: f64,
    /// ξ as the controller computed it (PID: −e).
    pub xi: f64,
    /// Robust gain h.
    pub h: f64,
    /// Effective k_s1.
    pub k_s1: f64,
    /// δ_φ used.
    pub delta_phi: f64,
    /// Step outcome.
    pub status: Status,
    /// Adaptation function τ (empty for PID).
    pub tau: Vec<f64>,
}

impl Terms {
    /// `true` unless the step faulted.
    pub fn is_ok(&self) -> bool {
        !matches!(self.status, Status::Fault(_))
    }
}

/// One logged row of a run.
#[derive(Debug)]
pub struct Row<'a> {
    /// Time t.
    pub t: f64,
    /// `[y_d, ẏ_d, …, y_d^(n)]`.
    pub y_d: &'a [f64],
    /// True plant state x(t).
    pub x: &'a [f64],
    /// What the controller measured (equals `x` in continuous mode).
    pub y_meas: &'a [f64],
    /// θ̂ used at this step (empty for PID).
    pub theta_hat: &'a [f64],
    /// The controller's output (u and every term).
    pub terms: &'a Terms,
    /// Lyapunov function value `V(t)` (½z² for n = 1) from the true state; NaN without a guarantee.
    pub v: f64,
    /// Its Theorem 1–3 envelope.
    pub v_envelope: f64,
}

/// Receives logged rows (an in-memory recording, a CSV stream, …).
pub trait Observer {
    /// Called once per logged row, in time order.
    fn record(&mut self, row: &Row<'_>) -> Result<(), String>;
}

/// Discards everything (metrics only).
#[derive(Debug, Default)]
pub struct NullObserver;

impl Observer for NullObserver {
    fn record(&mut self, _row: &Row<'_>) -> Result<(), String> {
        Ok(())
    }
}

/// An in-memory recording, one vector per column.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Recording {
    /// Time.
    pub t: Vec<f64>,
    /// Reference y_d.
    pub y_d: Vec<f64>,
    /// Output y = x_1.
    pub y: Vec<f64>,
    /// Tracking error e_1 = x_1 − y_d (true).
    pub e: Vec<f64>,
    /// Applied input u.
    pub u: Vec<f64>,
    /// α_f (u_f).
    pub alpha_f: Vec<f64>,
    /// α_s1 (u_s1).
    pub alpha_s1: Vec<f64>,
    /// α_s2 (u_s2).
    pub alpha_s2: Vec<f64>,
    /// ξ as the controller computed it.
    pub xi: Vec<f64>,
    /// Robust gain h.
    pub h: Vec<f64>,
    /// Effective k_s1.
    pub k_s1: Vec<f64>,
    /// θ̂, one vector per parameter.
    pub theta_hat: Vec<Vec<f64>>,
    /// Lyapunov function V.
    pub v: Vec<f64>,
    /// Its envelope.
    pub v_envelope: Vec<f64>,
}

impl Observer for Recording {
    fn record(&mut self, r: &Row<'_>) -> Result<(), String> {
        self.t.push(r.t);
        self.y_d.push(r.y_d[0]);
        self.y.push(r.x[0]);
        self.e.push(r.x[0] - r.y_d[0]);
        self.u.push(r.terms.u);
        self.alpha_f.push(r.terms.alpha_f);
        self.alpha_s1.push(r.terms.alpha_s1);
        self.alpha_s2.push(r.terms.alpha_s2);
        self.xi.push(r.terms.xi);
        self.h.push(r.terms.h);
        self.k_s1.push(r.terms.k_s1);
        if self.theta_hat.is_empty() {
            self.theta_hat = vec![Vec::new(); r.theta_hat.len()];
        }
        for (col, &v) in self.theta_hat.iter_mut().zip(r.theta_hat) {
            col.push(v);
        }
        self.v.push(r.v);
        self.v_envelope.push(r.v_envelope);
        Ok(())
    }
}

/// Why a run stopped early.
#[derive(Debug, Clone, PartialEq)]
pub enum SimError {
    /// The plant state left the divergence bound or became non-finite.
    Diverged {
        /// Time of detection, s.
        t: f64,
        /// The state then.
        state: Vec<f64>,
        /// The bound.
        bound: f64,
    },
    /// The adaptive integrator failed.
    Integration(String),
    /// The observer failed (e.g. a write error).
    Output(String),
}

impl fmt::Display for SimError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SimError::Diverged { t, state, bound } => {
                write!(f, "simulation diverged at t = {t}: state {state:?} is non-finite or beyond the bound {bound}")
            }
            SimError::Integration(e) => write!(f, "integration failed: {e}"),
            SimError::Output(e) => write!(f, "writing output failed: {e}"),
        }
    }
}

impl std::error::Error for SimError {}

/// Summary of a finished run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunSummary {
    /// The metrics.
    pub metrics: Metrics,
    /// θ̂ at the end.
    pub theta_hat_final: Vec<f64>,
    /// True θ.
    pub theta_true: Vec<f64>,
    /// Estimate convergence: `‖(θ̂_final − θ)/θ_M‖_∞`, the largest final
    /// estimation error relative to the box width (NaN for PID).
    pub theta_error_final: f64,
    /// Controller steps (sampled) or right-hand-side evaluations (continuous).
    pub controller_evaluations: u64,
    /// Plant right-hand-side evaluations by the integrator.
    pub rhs_evaluations: u64,
    /// Logged rows.
    pub rows: u64,
    /// Wall-clock time of the simulation loop, s.
    pub wall_time_s: f64,
    /// The region of validity of a catalogue δ_φ (normal form), if one was used.
    pub operating_region: Option<Vec<f64>>,
    /// Whether the true state stayed in that region (if not, the δ_φ of (23),
    /// and with it the Theorem 3 guarantee, was not valid along the whole run).
    pub operating_region_held: Option<bool>,
}

/// The controller's run-time state inside the loop.
#[allow(clippy::large_enum_variant)] // one per run
enum Running {
    Law {
        ctrl: DynController,
        state: DynState,
        out: DynOutput,
    },
    Pid {
        pid: Pid<f64>,
        state: PidState<f64>,
        out: Option<PidOutput<f64>>,
    },
}

struct Loop<'a> {
    setup: &'a Setup,
    plant: Plant,
    n: usize,
    y_d: Vec<f64>,
    run: Running,
    terms: Terms,
    projects: bool,
    evals: u64,
}

impl Loop<'_> {
    /// Number of controller states integrated with the plant in continuous mode.
    fn cstate_len(&self) -> usize {
        match &self.run {
            Running::Law { state, .. } => state.theta_hat.len() + state.x_c.len(),
            Running::Pid { .. } => 2,
        }
    }

    fn store(&self, z: &mut [f64]) {
        match &self.run {
            Running::Law { state, .. } => {
                let p = state.theta_hat.len();
                z[..p].copy_from_slice(state.theta_hat.as_slice());
                z[p..].copy_from_slice(state.x_c.as_slice());
            }
            Running::Pid { state, .. } => {
                z[0] = state.integral;
                z[1] = state.x_f;
            }
        }
    }

    fn load(&mut self, z: &[f64]) {
        match &mut self.run {
            Running::Law { state, .. } => {
                let p = state.theta_hat.len();
                state.theta_hat.as_mut_slice().copy_from_slice(&z[..p]);
                state.x_c.as_mut_slice().copy_from_slice(&z[p..]);
            }
            Running::Pid { state, .. } => {
                state.integral = z[0];
                state.x_f = z[1];
            }
        }
    }

    fn cstate_dot(&self, dz: &mut [f64]) {
        match &self.run {
            Running::Law { out, .. } => {
                let p = out.theta_hat_dot.len();
                dz[..p].copy_from_slice(out.theta_hat_dot.as_slice());
                dz[p..].copy_from_slice(out.x_c_dot.as_slice());
            }
            Running::Pid { out, .. } => {
                let o = out.as_ref().expect("evaluated before use");
                dz[0] = o.integral_dot;
                dz[1] = o.x_f_dot;
            }
        }
    }

    fn theta_hat(&self) -> &[f64] {
        match &self.run {
            Running::Law { state, .. } => state.theta_hat.as_slice(),
            Running::Pid { .. } => &[],
        }
    }

    fn x_c(&self) -> &[f64] {
        match &self.run {
            Running::Law { state, .. } => state.x_c.as_slice(),
            Running::Pid { .. } => &[],
        }
    }

    /// Evaluates the controller at `(t, x)` with the state currently held.
    fn eval(&mut self, t: f64, x: &[f64], phi_d: Option<&[f64]>) {
        self.setup.reference.eval(t, &mut self.y_d);
        let tm = &mut self.terms;
        match &mut self.run {
            Running::Law { ctrl, state, out } => {
                let input = StepInput {
                    t,
                    x,
                    y_d: &self.y_d,
                    phi_d,
                };
                ctrl.evaluate(state, &input, out);
                tm.u = out.u;
                tm.alpha = out.alpha;
                tm.alpha_f = out.alpha_f;
                tm.alpha_s1 = out.alpha_s1;
                tm.alpha_s2 = out.alpha_s2;
                tm.xi = out.xi;
                tm.h = out.h;
                tm.k_s1 = out.k_s1;
                tm.delta_phi = out.delta_phi;
                tm.status = out.status;
                tm.tau.copy_from_slice(out.tau.as_slice());
            }
            Running::Pid { pid, state, out } => {
                let o = pid.evaluate(state, x[0], self.y_d[0]);
                tm.u = o.u;
                tm.alpha = o.u_unsat;
                tm.alpha_f = 0.0;
                tm.alpha_s1 = o.p + o.i + o.d;
                tm.alpha_s2 = 0.0;
                tm.xi = -o.e;
                tm.h = 0.0;
                tm.k_s1 = 0.0;
                tm.delta_phi = 0.0;
                tm.status = o.status;
                *out = Some(o);
            }
        }
        self.evals += 1;
    }

    /// The discrete update of a sampled step.
    fn advance(&mut self, ts: f64) {
        match &mut self.run {
            Running::Law { ctrl, state, out } => ctrl.advance(state, out, ts),
            Running::Pid { pid, state, out } => {
                if let Some(o) = out {
                    pid.advance(state, o, ts)
                }
            }
        }
    }
}

impl OdeSystem for Loop<'_> {
    fn rhs(&mut self, t: f64, z: &[f64], dz: &mut [f64]) {
        let n = self.n;
        self.load(&z[n..]);
        self.eval(t, &z[..n], None);
        let u = self.terms.u;
        self.plant.derivative(t, &z[..n], u, &mut dz[..n]);
        self.cstate_dot(&mut dz[n..]);
    }

    fn post_step(&mut self, _t: f64, z: &mut [f64]) -> bool {
        let (n, p) = (self.n, self.theta_hat().len());
        if !self.projects || p == 0 {
            return false;
        }
        let Running::Law { ctrl, .. } = &self.run else {
            return false;
        };
        let th = &mut z[n..n + p];
        if ctrl.theta_box().contains(th) {
            return false;
        }
        ctrl.theta_box().clamp_in_place(th);
        true
    }
}

/// Plant-only ODE under a held input (sampled mode).
struct HeldPlant<'a> {
    plant: &'a mut Plant,
    u: f64,
}

impl OdeSystem for HeldPlant<'_> {
    fn rhs(&mut self, t: f64, x: &[f64], dx: &mut [f64]) {
        self.plant.derivative(t, x, self.u, dx);
    }
}

fn check_divergence(t: f64, x: &[f64], bound: f64) -> Result<(), SimError> {
    if x.iter().all(|v| v.is_finite() && v.abs() <= bound) {
        Ok(())
    } else {
        Err(SimError::Diverged {
            t,
            state: x.to_vec(),
            bound,
        })
    }
}

/// Runs the scenario, sending logged rows to `obs`; returns the summary.
/// On divergence the rows already recorded stay valid and an error is returned.
pub fn simulate(setup: &Setup, obs: &mut dyn Observer) -> Result<RunSummary, SimError> {
    let start = std::time::Instant::now();
    let scn = &setup.scenario;
    let sm = &scn.simulation;
    let n = scn.plant.order;
    let p = scn.plant.regressor.len();
    let t_end = sm.t_end;
    let final_window = sm.final_window.unwrap_or(0.2 * t_end);
    let bound = sm.divergence_bound.unwrap_or(1e6);
    let out_dt = sm.output_interval.unwrap_or(1e-3).min(t_end);

    let mut x = scn.plant.x0.clone();
    let mut y_d0 = vec![0.0; n + 1];
    setup.reference.eval(0.0, &mut y_d0);
    let settle_band = sm.settle_band.unwrap_or_else(|| {
        let mut peak = 0.0f64;
        let mut yd = vec![0.0; n + 1];
        for k in 0..=1000 {
            setup.reference.eval(t_end * k as f64 / 1000.0, &mut yd);
            peak = peak.max(yd[0].abs());
        }
        (0.02 * peak).max(1e-9)
    });
    let mut acc = MetricsAccumulator::new(t_end - final_window, settle_band);
    let run = match &setup.controller {
        LoopController::Law(ctrl) => {
            let state = ctrl
                .initial_state(&setup.theta_hat0, &x, &y_d0[..n])
                .map_err(|e| SimError::Output(e.to_string()))?;
            Running::Law {
                ctrl: ctrl.clone(),
                state,
                out: ctrl.new_output(),
            }
        }
        LoopController::Pid(pid) => Running::Pid {
            pid: *pid,
            state: pid.initial_state(x[0]),
            out: None,
        },
    };
    let tau_len = if matches!(run, Running::Law { .. }) {
        p
    } else {
        0
    };
    let mut lp = Loop {
        setup,
        plant: setup.plant.clone(),
        n,
        y_d: vec![0.0; n + 1],
        run,
        terms: Terms {
            u: 0.0,
            alpha: 0.0,
            alpha_f: 0.0,
            alpha_s1: 0.0,
            alpha_s2: 0.0,
            xi: 0.0,
            h: 0.0,
            k_s1: 0.0,
            delta_phi: 0.0,
            status: Status::Ok,
            tau: vec![0.0; tau_len],
        },
        projects: setup.projects(),
        evals: 0,
    };
    let guarantee = setup.has_guarantee();
    let e0: Vec<f64> = (0..n).map(|i| x[i] - y_d0[i]).collect();
    let v0 = if guarantee {
        setup.lyapunov_value(&e0, lp.x_c())
    } else {
        f64::NAN
    };
    // First-order: report the envelope check in z² units (Theorem 1's statement).
    let excess_scale = if setup.is_first_order() { 2.0 } else { 1.0 };
    let report = setup.report;
    let mut e_buf = vec![0.0; n];
    let mut region_held = true;
    let mut rows = 0u64;
    let rhs_evals;

    // Logs a row and feeds the metrics; `x` is the true state, `y_meas` the measurement.
    macro_rules! log_point {
        ($t:expr, $x:expr, $y_meas:expr, $log:expr) => {{
            let t = $t;
            let xs: &[f64] = $x;
            for i in 0..n {
                e_buf[i] = xs[i] - lp.y_d[i];
            }
            if let Some(m) = &setup.region {
                region_held &= xs.iter().zip(m).all(|(v, m)| v.abs() <= *m);
            }
            let e1 = e_buf[0];
            let (v, env) = if guarantee {
                (
                    setup.lyapunov_value(&e_buf, lp.x_c()),
                    report.vs_envelope(v0, t),
                )
            } else {
                (f64::NAN, f64::NAN)
            };
            let th = lp.theta_hat();
            let in_box = !lp.projects || setup.theta_in_box(th);
            let fault = !lp.terms.is_ok();
            let sat = matches!(lp.terms.status, Status::Saturated);
            acc.push(
                t,
                e1,
                lp.terms.u,
                excess_scale * (v - env),
                in_box,
                fault,
                sat,
            );
            if $log {
                let row = Row {
                    t,
                    y_d: &lp.y_d,
                    x: xs,
                    y_meas: $y_meas,
                    theta_hat: th,
                    terms: &lp.terms,
                    v,
                    v_envelope: env,
                };
                obs.record(&row).map_err(SimError::Output)?;
                rows += 1;
            }
        }};
    }

    match sm.mode {
        Mode::Continuous => {
            let mut z = vec![0.0; n + lp.cstate_len()];
            z[..n].copy_from_slice(&x);
            lp.store(&mut z[n..]);
            let steps = ((t_end / out_dt).round() as u64).max(1);
            let mut rk4 = Rk4::new(z.len());
            let mut dp = match sm.integrator {
                IntegratorKind::Dopri5 => Some(
                    DormandPrince54::new(
                        z.len(),
                        DpOptions {
                            rtol: sm.rtol.unwrap_or(1e-8),
                            atol: sm.atol.unwrap_or(1e-10),
                            ..DpOptions::default()
                        },
                    )
                    .map_err(|e| SimError::Integration(e.to_string()))?,
                ),
                IntegratorKind::Rk4 => None,
            };
            let h = sm.step.unwrap_or(1e-4);
            let mut t = 0.0;
            let mut xs = vec![0.0; n];
            for j in 0..=steps {
                let tj = if j == steps { t_end } else { j as f64 * out_dt };
                if j > 0 {
                    match dp.as_mut() {
                        Some(dp) => dp
                            .integrate_to(&mut lp, &mut t, &mut z, tj)
                            .map_err(|e| SimError::Integration(e.to_string()))?,
                        None => rk4.integrate_to(&mut lp, &mut t, &mut z, tj, h),
                    }
                    t = tj;
                }
                check_divergence(t, &z[..n], bound)?;
                lp.load(&z[n..]);
                xs.copy_from_slice(&z[..n]);
                lp.eval(t, &xs, None);
                log_point!(t, &xs[..], &xs[..], true);
            }
            rhs_evals = dp.as_ref().map_or(rk4.rhs_evals(), |d| d.rhs_evals());
            x.copy_from_slice(&z[..n]);
        }
        Mode::Sampled => {
            let ts = sm.sample_period.unwrap_or(1e-3);
            // K samples cover [0, t_end]; when T_s does not divide t_end the last
            // hold interval is shortened so that the run ends exactly at t_end.
            let ratio = t_end / ts;
            let k_total = ((ratio - 1e-9 * ratio.max(1.0)).ceil() as u64).max(1);
            let decim = ((out_dt / ts).round() as u64).max(1);
            let substeps = sm.substeps.unwrap_or(10);
            let noise_std = scn.sensor.noise_std.clone().unwrap_or_else(|| vec![0.0; n]);
            let quantum = scn.sensor.quantum.clone().unwrap_or_else(|| vec![0.0; n]);
            let differentiate = scn.sensor.differentiate;
            let mut noise: Vec<GaussianNoise> = noise_std
                .iter()
                .enumerate()
                .map(|(i, &s)| {
                    GaussianNoise::new(
                        s,
                        scn.sensor
                            .seed
                            .wrapping_mul(0x9E37_79B9_7F4A_7C15)
                            .wrapping_add(i as u64),
                    )
                })
                .collect();
            let table: Option<Vec<f64>> = match (&setup.controller, scn.controller.phi_d) {
                (LoopController::Law(ctrl), PhiDSource::Table) => {
                    let mut data = vec![0.0; (k_total as usize) * p];
                    let mut scratch = vec![0.0; n + 1];
                    dcarc::table::fill_phi_table(
                        ctrl,
                        &mut data,
                        0.0,
                        ts,
                        &mut scratch,
                        |t, out| setup.reference.eval(t, out),
                    );
                    Some(data)
                }
                _ => None,
            };
            let mut rk4 = Rk4::new(n);
            let mut y_meas = vec![0.0; n];
            // Differencing: history of the measured x_1 (and of its differences).
            let mut prev = vec![f64::NAN; n];
            let mut t = 0.0;
            for k in 0..k_total {
                let tk = k as f64 * ts;
                // 1. sample
                for i in 0..n {
                    let noisy = if noise_std[i] > 0.0 {
                        x[i] + noise[i].sample()
                    } else {
                        x[i]
                    };
                    y_meas[i] = quantize(noisy, quantum[i]);
                }
                if differentiate {
                    // x_{j+1} ≈ (d_j,k − d_j,k−1)/T_s, d_0 = measured x_1; at k = 0 the
                    // true initial derivatives are used (the axis starts from a known state).
                    let mut d = y_meas[0];
                    for j in 1..n {
                        let next = if k == 0 { x[j] } else { (d - prev[j - 1]) / ts };
                        prev[j - 1] = d;
                        d = next;
                        y_meas[j] = d;
                    }
                }
                // 2.–3. reference, table row, law
                let row = table
                    .as_ref()
                    .map(|d| &d[k as usize * p..(k as usize + 1) * p]);
                lp.eval(tk, &y_meas, row);
                // 4. log and metrics
                log_point!(tk, &x[..], &y_meas[..], k.is_multiple_of(decim));
                // 5. discrete update
                lp.advance(ts);
                // 6. hold u_k and integrate the plant over [t_k, t_{k+1}]
                let u = lp.terms.u;
                let mut held = HeldPlant {
                    plant: &mut lp.plant,
                    u,
                };
                t = tk;
                let t_next = if k + 1 == k_total {
                    t_end
                } else {
                    (k + 1) as f64 * ts
                };
                rk4.integrate_to(&mut held, &mut t, &mut x, t_next, ts / substeps as f64);
                // 7. divergence check
                check_divergence(t, &x, bound)?;
            }
            // Final row at t_end, with the law evaluated (not applied) there.
            let xs = x.clone();
            lp.eval(t, &xs, None);
            log_point!(t, &xs[..], &xs[..], true);
            rhs_evals = rk4.rhs_evals();
        }
    }
    let th = lp.theta_hat().to_vec();
    let pl = &scn.plant;
    let theta_error_final = if th.is_empty() {
        f64::NAN
    } else {
        (0..p)
            .map(|i| ((th[i] - pl.theta[i]) / (pl.theta_max[i] - pl.theta_min[i])).abs())
            .fold(0.0, f64::max)
    };
    Ok(RunSummary {
        metrics: acc.finish(),
        theta_hat_final: th,
        theta_true: setup.plant.theta().to_vec(),
        theta_error_final,
        controller_evaluations: lp.evals,
        rhs_evaluations: rhs_evals,
        rows,
        wall_time_s: start.elapsed().as_secs_f64(),
        operating_region: setup.region.clone(),
        operating_region_held: setup.region.as_ref().map(|_| region_held),
    })
}
