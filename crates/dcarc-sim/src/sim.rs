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
use dcarc::{
    AdaptationRate, Compensator, Controller, ControllerState, DeltaPhi, DesignReport, Gains,
    HBound, NormalFormSpec, ParamBox, RegressorSource, RobustForm, StepInput, StepOutput, XiSystem,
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

/// Everything a run needs, built and validated from a [`Scenario`].
pub struct Setup {
    /// The scenario.
    pub scenario: Scenario,
    /// The designed controller.
    pub controller: DynController,
    /// What the design guarantees.
    pub report: DesignReport,
    /// The true plant.
    pub plant: Plant,
    /// The reference.
    pub reference: Box<dyn Reference>,
    /// θ̂(0).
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
    ScenarioError::Field(FieldError::new(path, "(design)", e.to_string()))
}

impl Setup {
    /// Designs the controller and builds plant and reference. The design's
    /// conditions ((12)/(34)) are checked here; a refusal names the condition.
    pub fn new(scenario: &Scenario) -> Result<Self, ScenarioError> {
        scenario.validate()?;
        let pl = &scenario.plant;
        let c = &scenario.controller;
        let p = pl.regressor.len();
        let theta_bar: Vec<f64> = (0..p)
            .map(|i| pl.theta_min[i].abs().max(pl.theta_max[i].abs()))
            .collect();
        let model = Catalogue::new(pl.regressor.clone(), theta_bar.clone(), scenario.delta());
        let theta_box = ParamBox::new(
            DVector::from_vec(pl.theta_min.clone()),
            DVector::from_vec(pl.theta_max.clone()),
        )
        .map_err(|e| design_error("plant.theta_min", e))?;
        let gamma_v = match c.law {
            LawKind::Drc => DVector::zeros(p),
            _ => DVector::from_vec(c.gamma.clone()),
        };
        let gamma =
            AdaptationRate::new(gamma_v).map_err(|e| design_error("controller.gamma", e))?;
        let gains = Gains {
            k: c.k,
            epsilon: c.epsilon,
            k_s1: c.k_s1,
            robust: match c.robust {
                RobustFormSpec::Tanh => RobustForm::Tanh,
                RobustFormSpec::Quadratic => RobustForm::Quadratic,
            },
            h_bound: match c.h_bound {
                HBoundSpec::Elementwise => HBound::Elementwise,
                HBoundSpec::Norm => HBound::Norm,
                HBoundSpec::Given => HBound::Given(c.h_given.unwrap_or(0.0)),
            },
        };
        let source = match c.law {
            LawKind::Arc => RegressorSource::Measured,
            LawKind::Dcarc | LawKind::Drc => RegressorSource::Desired,
        };
        let delta_phi = match c.delta_phi {
            DeltaPhiSpec::Computed => DeltaPhi::Computed,
            DeltaPhiSpec::Catalogue => DeltaPhi::Model,
            DeltaPhiSpec::Constant => {
                DeltaPhi::Constant(c.delta_phi_value.as_ref().map_or(0.0, |v| v[0]))
            }
        };
        let n = pl.order;
        let nc = c.compensator.len();
        let nx = nc + n - 1;
        let reference = scenario.reference.build();
        let (mut controller, report, xi, region, delta_phi_used) = if n == 1 && nc == 0 {
            let spec = dcarc::FirstOrderSpec {
                source,
                theta_box,
                gamma,
                gains,
                delta_phi,
            };
            let (ctrl, report) = dcarc::first_order(model.clone(), spec, Dyn(1), Dyn(0))
                .map_err(|e| design_error("controller", e))?;
            let empty = DMatrix::zeros(0, 0);
            let xi = XiSystem {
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
            };
            (ctrl, report, xi, None, Vec::new())
        } else {
            let (a_rows, b, cc) = c.compensator.matrices();
            let comp = Compensator {
                a: DMatrix::from_fn(nc, nc, |i, j| a_rows[i][j]),
                b: DVector::from_vec(b),
                c: DVector::from_vec(cc),
            };
            let mut region = None;
            let dphi: Vec<f64> = match (c.law, c.delta_phi) {
                (LawKind::Arc, _) => vec![0.0; n],
                (_, DeltaPhiSpec::Constant) => {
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
            let (ctrl, report, xi) = dcarc::normal_form(model.clone(), spec, Dyn(n), Dyn(nx))
                .map_err(|e| design_error("controller", e))?;
            (ctrl, report, xi, region, dphi)
        };
        if let Some([lo, hi]) = c.u_limits {
            controller = controller
                .with_input_limits(Some((lo, hi)))
                .map_err(|e| design_error("controller.u_limits", e))?;
        }
        let theta_hat0 = c
            .theta_hat0
            .clone()
            .unwrap_or_else(|| controller.theta_box().midpoint().as_slice().to_vec());
        let plant = Plant::new(model, pl.theta.clone(), pl.disturbance.build());
        Ok(Self {
            scenario: scenario.clone(),
            controller,
            report,
            plant,
            reference,
            theta_hat0,
            xi,
            region,
            delta_phi: delta_phi_used,
        })
    }

    /// `V_s` of (37) from the true error `e`, the compensator state and the
    /// controller's L̄, C_c (`½z²` for the first-order law).
    pub fn lyapunov_value(&self, e: &[f64], x_c: &[f64]) -> f64 {
        let l = self.controller.l_bar();
        let cc = &self.controller.compensator().c;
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

    /// `true` for the first-order law (n = 1, no compensator), whose envelope
    /// check is reported in z² units as Theorem 1/2 state it.
    pub fn is_first_order(&self) -> bool {
        self.controller.order() == 1 && self.controller.compensator_len() == 0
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
    /// θ̂ used at this step.
    pub theta_hat: &'a [f64],
    /// The law's output (u and every term).
    pub out: &'a DynOutput,
    /// Lyapunov function value `V(t)` (½z² for n = 1) from the true state.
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
        self.u.push(r.out.u);
        self.alpha_f.push(r.out.alpha_f);
        self.alpha_s1.push(r.out.alpha_s1);
        self.alpha_s2.push(r.out.alpha_s2);
        self.xi.push(r.out.xi);
        self.h.push(r.out.h);
        self.k_s1.push(r.out.k_s1);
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

struct Loop<'a> {
    setup: &'a Setup,
    plant: Plant,
    n: usize,
    p: usize,
    y_d: Vec<f64>,
    state: DynState,
    out: DynOutput,
    evals: u64,
}

impl Loop<'_> {
    /// Evaluates the law at `(t, x)` with the state currently held.
    fn eval_law(&mut self, t: f64, x: &[f64], phi_d: Option<&[f64]>) {
        self.setup.reference.eval(t, &mut self.y_d);
        let input = StepInput {
            t,
            x,
            y_d: &self.y_d,
            phi_d,
        };
        self.setup
            .controller
            .evaluate(&self.state, &input, &mut self.out);
        self.evals += 1;
    }
}

impl OdeSystem for Loop<'_> {
    fn rhs(&mut self, t: f64, z: &[f64], dz: &mut [f64]) {
        let (n, p) = (self.n, self.p);
        self.state
            .theta_hat
            .as_mut_slice()
            .copy_from_slice(&z[n..n + p]);
        self.state.x_c.as_mut_slice().copy_from_slice(&z[n + p..]);
        self.eval_law(t, &z[..n], None);
        let u = self.out.u;
        self.plant.derivative(t, &z[..n], u, &mut dz[..n]);
        dz[n..n + p].copy_from_slice(self.out.theta_hat_dot.as_slice());
        dz[n + p..].copy_from_slice(self.out.x_c_dot.as_slice());
    }

    fn post_step(&mut self, _t: f64, z: &mut [f64]) -> bool {
        let (n, p) = (self.n, self.p);
        let th = &mut z[n..n + p];
        let before_inside = self.setup.controller.theta_box().contains(th);
        if before_inside {
            return false;
        }
        self.setup.controller.theta_box().clamp_in_place(th);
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
    let ctrl = &setup.controller;
    let t_end = sm.t_end;
    let final_window = sm.final_window.unwrap_or(0.2 * t_end);
    let bound = sm.divergence_bound.unwrap_or(1e6);
    let out_dt = sm.output_interval.unwrap_or(1e-3).min(t_end);
    let mut acc = MetricsAccumulator::new(t_end - final_window);

    let mut x = scn.plant.x0.clone();
    let mut y_d0 = vec![0.0; n + 1];
    setup.reference.eval(0.0, &mut y_d0);
    let state = ctrl
        .initial_state(&setup.theta_hat0, &x, &y_d0[..n])
        .map_err(|e| SimError::Output(e.to_string()))?;
    let e0: Vec<f64> = (0..n).map(|i| x[i] - y_d0[i]).collect();
    let v0 = setup.lyapunov_value(&e0, state.x_c.as_slice());
    // First-order: report the envelope check in z² units (Theorem 1's statement).
    let excess_scale = if setup.is_first_order() { 2.0 } else { 1.0 };
    let mut e_buf = vec![0.0; n];
    let mut region_held = true;
    let report = setup.report;
    let mut lp = Loop {
        setup,
        plant: setup.plant.clone(),
        n,
        p,
        y_d: vec![0.0; n + 1],
        state,
        out: ctrl.new_output(),
        evals: 0,
    };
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
            let v = setup.lyapunov_value(&e_buf, lp.state.x_c.as_slice());
            let env = report.vs_envelope(v0, t);
            let th = lp.state.theta_hat.as_slice();
            let in_box = ctrl.theta_box().contains(th);
            let fault = !lp.out.is_ok();
            let sat = matches!(lp.out.status, dcarc::Status::Saturated);
            acc.push(
                t,
                e1,
                lp.out.u,
                excess_scale * (v - env),
                in_box,
                fault,
                sat,
            );
            if $log {
                let row = Row {
                    t,
                    y_d: &lp.y_d,
                    x: $x,
                    y_meas: $y_meas,
                    theta_hat: th,
                    out: &lp.out,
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
            let nc = ctrl.compensator_len();
            let mut z = Vec::with_capacity(n + p + nc);
            z.extend_from_slice(&x);
            z.extend_from_slice(lp.state.theta_hat.as_slice());
            z.extend_from_slice(lp.state.x_c.as_slice());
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
                lp.state
                    .theta_hat
                    .as_mut_slice()
                    .copy_from_slice(&z[n..n + p]);
                lp.state.x_c.as_mut_slice().copy_from_slice(&z[n + p..]);
                lp.eval_law(t, &z[..n], None);
                let xs = z[..n].to_vec();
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
            let table: Option<Vec<f64>> = (scn.controller.phi_d == PhiDSource::Table).then(|| {
                let mut data = vec![0.0; (k_total as usize) * p];
                let mut scratch = vec![0.0; n + 1];
                dcarc::table::fill_phi_table(ctrl, &mut data, 0.0, ts, &mut scratch, |t, out| {
                    setup.reference.eval(t, out)
                });
                data
            });
            let mut rk4 = Rk4::new(n);
            let mut y_meas = vec![0.0; n];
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
                // 2.–3. reference, table row, law
                let row = table
                    .as_ref()
                    .map(|d| &d[k as usize * p..(k as usize + 1) * p]);
                lp.eval_law(tk, &y_meas, row);
                // 4. log and metrics
                log_point!(tk, &x[..], &y_meas[..], k.is_multiple_of(decim));
                // 5. discrete update
                ctrl.advance(&mut lp.state, &lp.out, ts);
                // 6. hold u_k and integrate the plant over [t_k, t_{k+1}]
                let u = lp.out.u;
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
            lp.eval_law(t, &xs, None);
            log_point!(t, &xs[..], &xs[..], true);
            rhs_evals = rk4.rhs_evals();
        }
    }
    Ok(RunSummary {
        metrics: acc.finish(),
        theta_hat_final: lp.state.theta_hat.as_slice().to_vec(),
        theta_true: setup.plant.theta().to_vec(),
        controller_evaluations: lp.evals,
        rhs_evaluations: rhs_evals,
        rows,
        wall_time_s: start.elapsed().as_secs_f64(),
        operating_region: setup.region.clone(),
        operating_region_held: setup.region.as_ref().map(|_| region_held),
    })
}
