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
//!
//! # Plants with first-order input dynamics (§5, `law = "dcarc_backstepping"`)
//! The plant state becomes `[x (n) | u]` with `u̇ = φ_u(x,u)ᵀθ + Δ_u(x,t) + v`;
//! the law (46) outputs `v`. Continuous mode: the ODE state is
//! `[x | u | θ̂ | x_c]`, the continuous law (v_s3 of (54)) is evaluated in the
//! right-hand side, θ̂ is clamped after every accepted step as above.
//! Sampled mode: the same order of events, with these differences: the
//! measurement of `u` is exact (sensor models act on `x` only); in step 3
//! the core's discrete step is run on a copy of the state, so that the held
//! `v_k` carries `v_s3 = −φ_dᵀ(θ̂_{k+1} − θ̂_k)/T_s` of the clamped update;
//! step 4 logs with `θ̂_k`; step 5 adopts the updated copy; step 6 holds `v_k`.
//! The logged `V` is `V_st` of (49) from the TRUE state (the law is evaluated
//! once more at the true `x, u` to get `z_u`), against the Theorem 4 envelope (56).

use crate::error::FieldError;
use crate::integrate::{DormandPrince54, DpOptions, OdeSystem, Rk4};
use crate::metrics::{Metrics, MetricsAccumulator};
use crate::noise::{quantize, Disturbance, GaussianNoise};
use crate::reference::Reference;
use crate::regressor::{Catalogue, InputCatalogue, TermSpec};
use crate::scenario::{
    DeltaPhiSpec, HBoundSpec, IntegratorKind, LawKind, Mode, PartialsSpec, PhiDSource,
    RobustFormSpec, Scenario, ScenarioError,
};
use dcarc::autodiff::{backstepping_ad, AutoDiff};
use dcarc::backstepping::{
    backstepping, Backstepping, BacksteppingInput, BacksteppingOutput, BacksteppingReport,
    BacksteppingSpec, BacksteppingState, ClosedForm, PartialsMethod,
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

/// The true plant `x⁽ⁿ⁾ = φ(x)ᵀθ + Δ(x,t) + u` in normal form (22),
/// optionally with first-order input dynamics (43).
#[derive(Debug, Clone)]
pub struct Plant {
    regressor: Catalogue,
    theta: Vec<f64>,
    disturbance: Disturbance,
    phi: Vec<f64>,
    input: Option<InputLayer>,
}

/// The true input layer (43): `u̇ = φ_u(x,u)ᵀθ + Δ_u(x,t) + v`.
#[derive(Debug, Clone)]
struct InputLayer {
    terms: Vec<TermSpec>,
    disturbance: Disturbance,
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
            input: None,
        }
    }

    /// Adds the input dynamics (43): the plant state becomes `[x | u]` and
    /// the input of [`Plant::state_derivative`] is `v`.
    pub fn with_input_dynamics(mut self, terms: Vec<TermSpec>, disturbance: Disturbance) -> Self {
        self.input = Some(InputLayer { terms, disturbance });
        self
    }

    /// `true` when the plant has input dynamics (state `[x | u]`).
    pub fn has_input_dynamics(&self) -> bool {
        self.input.is_some()
    }

    /// The derivative of the whole plant state `s` under the input `w`:
    /// `s = x`, `w = u` for (22); `s = [x | u]`, `w = v` with input dynamics (43).
    #[inline]
    pub fn state_derivative(&mut self, t: f64, s: &[f64], w: f64, ds: &mut [f64]) {
        let Some(inp) = &self.input else {
            return self.derivative(t, s, w, ds);
        };
        let n = s.len() - 1;
        let (x, u) = (&s[..n], s[n]);
        let mut u_dot = w + inp.disturbance.eval(t, x);
        for (term, th) in inp.terms.iter().zip(&self.theta) {
            u_dot += term.eval_xu(x, u) * th;
        }
        self.derivative(t, x, u, &mut ds[..n]);
        ds[n] = u_dot;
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

/// The backstepping controller of a scenario (§5), with the partials
/// method it was designed with.
#[derive(Debug, Clone)]
pub enum BacksteppingController {
    /// Closed-form partials of α_s (constant gains).
    ClosedForm(Backstepping<f64, InputCatalogue, Dyn, Dyn, Dyn, ClosedForm<f64, Dyn, Dyn>>),
    /// Partials by forward-mode automatic differentiation.
    AutoDiff(Backstepping<f64, InputCatalogue, Dyn, Dyn, Dyn, AutoDiff>),
}

/// The backstepping law's state.
pub type DynBacksteppingState = BacksteppingState<f64, Dyn, Dyn>;
/// The backstepping law's output.
pub type DynBacksteppingOutput = BacksteppingOutput<f64, Dyn, Dyn, Dyn>;

macro_rules! bs_dispatch {
    ($s:expr, $c:ident => $e:expr) => {
        match $s {
            BacksteppingController::ClosedForm($c) => $e,
            BacksteppingController::AutoDiff($c) => $e,
        }
    };
}

impl BacksteppingController {
    /// Initial state (θ̂(0) clamped, x_c(0) from (27)).
    pub fn initial_state(
        &self,
        theta_hat0: &[f64],
        x0: &[f64],
        y_d0: &[f64],
    ) -> Result<DynBacksteppingState, dcarc::DesignError> {
        bs_dispatch!(self, c => c.initial_state(theta_hat0, x0, y_d0))
    }

    /// A zeroed output buffer.
    pub fn new_output(&self) -> DynBacksteppingOutput {
        bs_dispatch!(self, c => c.new_output())
    }

    /// The continuous-time law (46).
    pub fn evaluate(
        &self,
        state: &DynBacksteppingState,
        input: &BacksteppingInput<'_, f64>,
        out: &mut DynBacksteppingOutput,
    ) {
        bs_dispatch!(self, c => c.evaluate(state, input, out))
    }

    /// One sampled-data step (clamped θ̂ update, consistent v_s3).
    pub fn step(
        &self,
        state: &mut DynBacksteppingState,
        input: &BacksteppingInput<'_, f64>,
        ts: f64,
        out: &mut DynBacksteppingOutput,
    ) -> f64 {
        bs_dispatch!(self, c => c.step(state, input, ts, out))
    }

    /// The parameter box.
    pub fn theta_box(&self) -> &ParamBox<f64, Dyn> {
        bs_dispatch!(self, c => c.alpha_layer().theta_box())
    }

    /// How the partials of α_s are computed.
    pub fn method(&self) -> PartialsMethod {
        match self {
            BacksteppingController::ClosedForm(_) => PartialsMethod::ClosedForm,
            BacksteppingController::AutoDiff(_) => PartialsMethod::AutoDiff,
        }
    }
}

/// The §5 part of a backstepping scenario's setup.
#[derive(Debug, Clone)]
pub struct BacksteppingSetup {
    /// The designed law (46).
    pub controller: BacksteppingController,
    /// What Theorem 4 guarantees: (55) conditions, λ_V, ε_V, bounds.
    pub report: BacksteppingReport,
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
    /// `law = "dcarc_backstepping"`: the §5 law and its Theorem 4 report.
    /// `controller` then holds the α layer (33) designed from the same spec
    /// (what `report` describes), and `plant` has the input dynamics (43).
    pub backstepping: Option<BacksteppingSetup>,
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
        D::Condition { param, lhs, .. } => {
            use dcarc::Param as P;
            let f = match param {
                P::KSu | P::D1 | P::D2 | P::D3 | P::EpsilonU | P::KS1 | P::KQ | P::QXi => {
                    format!("controller.{}", param.name())
                }
                _ => path.to_string(),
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

fn robust_form(f: RobustFormSpec) -> RobustForm {
    match f {
        RobustFormSpec::Tanh => RobustForm::Tanh,
        RobustFormSpec::Quadratic => RobustForm::Quadratic,
    }
}

/// Designs the §5 law on top of the α-layer spec `alpha` (the same spec the
/// §4 α-layer controller is designed from), with partials as the scenario asks.
fn design_backstepping(
    scenario: &Scenario,
    model: &Catalogue,
    alpha: NormalFormSpec<'_, f64, Dyn, Dyn, Dyn>,
    n: usize,
    nx: usize,
) -> Result<BacksteppingSetup, ScenarioError> {
    let c = &scenario.controller;
    let inp = scenario.plant.input.as_ref().ok_or_else(|| {
        ScenarioError::Field(FieldError::new("plant.input", "(missing)", "required"))
    })?;
    let spec = BacksteppingSpec {
        alpha,
        epsilon_u: c.epsilon_u.unwrap_or(f64::NAN),
        k_su: c.k_su,
        robust_u: robust_form(c.robust_u.unwrap_or_default()),
        h_u_bound: match c.h_u_bound.unwrap_or_default() {
            HBoundSpec::Elementwise => HBound::Elementwise,
            HBoundSpec::Norm => HBound::Norm,
            HBoundSpec::Given => HBound::Given(c.h_u_given.unwrap_or(0.0)),
        },
        delta_phi_u3: c.delta_phi_u3.unwrap_or(0.0),
        delta_phi_u4: c.delta_phi_u4.unwrap_or(0.0),
        d_1: c.d_1,
        d_2: c.d_2,
        d_3: c.d_3,
        alpha_s_xi_bound: c.alpha_s_xi_bound,
    };
    let model = InputCatalogue {
        state: model.clone(),
        input_terms: inp.regressor.clone(),
        delta_u: scenario.delta_u(),
    };
    let (controller, report) = match c.partials_method() {
        PartialsSpec::ClosedForm => backstepping(model, spec, Dyn(n), Dyn(nx))
            .map(|d| (BacksteppingController::ClosedForm(d.controller), d.report)),
        PartialsSpec::Autodiff => backstepping_ad(model, spec, Dyn(n), Dyn(nx))
            .map(|d| (BacksteppingController::AutoDiff(d.controller), d.report)),
    }
    .map_err(|e| design_error("controller", e))?;
    Ok(BacksteppingSetup { controller, report })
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
        let mut plant = Plant::new(model.clone(), pl.theta.clone(), pl.disturbance.build());
        if let Some(inp) = &pl.input {
            plant = plant.with_input_dynamics(inp.regressor.clone(), inp.disturbance.build());
        }
        let is_bs = c.law == LawKind::DcarcBackstepping;
        let mut bs_setup = None;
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
                backstepping: None,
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
        let (mut controller, report, xi, region, delta_phi_used) = if n == 1 && nc == 0 && !is_bs {
            let spec = dcarc::FirstOrderSpec {
                source,
                theta_box,
                gamma,
                gains,
                delta_phi,
            };
            let d = dcarc::first_order(model, spec).map_err(|e| design_error("controller", e))?;
            (
                d.controller.into_dyn(),
                d.report,
                empty_xi(),
                None,
                Vec::new(),
            )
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
            if is_bs {
                bs_setup = Some(design_backstepping(scenario, &model, spec.clone(), n, nx)?);
            }
            let d = dcarc::normal_form(model, spec, Dyn(n), Dyn(nx))
                .map_err(|e| design_error("controller", e))?;
            (d.controller, d.report, d.xi, region, dphi)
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
            backstepping: bs_setup,
        })
    }

    /// `true` for a backstepping scenario (§5).
    pub fn is_backstepping(&self) -> bool {
        self.backstepping.is_some()
    }

    /// The predicted final bound on |e_1|: Theorem 4 (56) for backstepping,
    /// else the design report's (Theorems 1–3).
    pub fn predicted_final_e1(&self) -> f64 {
        self.backstepping
            .as_ref()
            .map_or(self.report.predicted_final_e1, |b| {
                b.report.predicted_final_e1
            })
    }

    /// The predicted final bound on the Lyapunov function: `ε_V/λ_V` (V_st,
    /// Theorem 4) for backstepping, `ε/λ_V` (V_s) otherwise.
    pub fn predicted_final_v(&self) -> f64 {
        self.backstepping
            .as_ref()
            .map_or(self.report.predicted_final_vs, |b| {
                b.report.predicted_final_vst
            })
    }

    /// The Theorem 1–4 part A envelope at `t` from `V(0) = v0`.
    pub fn envelope(&self, v0: f64, t: f64) -> f64 {
        match &self.backstepping {
            Some(b) => b.report.vst_envelope(v0, t),
            None => self.report.vs_envelope(v0, t),
        }
    }

    /// Dimension of the plant state: n, or n + 1 with input dynamics.
    pub fn plant_state_len(&self) -> usize {
        self.scenario.plant.order + usize::from(self.plant.has_input_dynamics())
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
        self.scenario.plant.order == 1
            && self.scenario.controller.compensator.is_empty()
            && self.backstepping.is_none()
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
    /// Backstepping (§5) only: `v` and its terms, `z_u`. Then `u` is the
    /// plant's input state and `alpha`, `alpha_f`, `alpha_s1`, `alpha_s2`
    /// are the α layer's (the desired u).
    pub backstepping: Option<BacksteppingTerms>,
}

/// The input-layer terms of the backstepping law (46).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BacksteppingTerms {
    /// The new input v (what the plant receives).
    pub v: f64,
    /// `v_f = ∂α_f/∂t − φ_udᵀθ̂`.
    pub v_f: f64,
    /// `v_s1` of (46).
    pub v_s1: f64,
    /// `v_s2` of (52).
    pub v_s2: f64,
    /// `v_s3` of (54) (sampled: of the clamped update).
    pub v_s3: f64,
    /// `z_u = u − α`.
    pub z_u: f64,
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
    /// Backstepping: the new input v (empty otherwise).
    pub v_in: Vec<f64>,
    /// Backstepping: v_f.
    pub v_f: Vec<f64>,
    /// Backstepping: v_s1.
    pub v_s1: Vec<f64>,
    /// Backstepping: v_s2.
    pub v_s2: Vec<f64>,
    /// Backstepping: v_s3.
    pub v_s3: Vec<f64>,
    /// Backstepping: z_u = u − α.
    pub z_u: Vec<f64>,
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
        if let Some(b) = &r.terms.backstepping {
            self.v_in.push(b.v);
            self.v_f.push(b.v_f);
            self.v_s1.push(b.v_s1);
            self.v_s2.push(b.v_s2);
            self.v_s3.push(b.v_s3);
            self.z_u.push(b.z_u);
        }
        Ok(())
    }
}

/// Keeps every `stride`-th logged row in a [`Recording`] (for plots of long
/// runs, whose full data goes to a stream).
#[derive(Debug, Clone, Default)]
pub struct Decimated {
    /// The rows kept.
    pub rec: Recording,
    stride: u64,
    seen: u64,
}

impl Decimated {
    /// Keeps about `max_rows` of the rows `scenario` will log.
    pub fn for_scenario(scenario: &Scenario, max_rows: u64) -> Self {
        let sm = &scenario.simulation;
        let rows = (sm.t_end / sm.output_interval.unwrap_or(1e-3)).max(1.0) as u64;
        Self {
            rec: Recording::default(),
            stride: (rows / max_rows.max(1)).max(1),
            seen: 0,
        }
    }
}

impl Observer for Decimated {
    fn record(&mut self, r: &Row<'_>) -> Result<(), String> {
        let keep = self.seen.is_multiple_of(self.stride);
        self.seen += 1;
        if keep {
            self.rec.record(r)?;
        }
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
    /// §5: `next` is the state after a sampled step (adopted by `advance`),
    /// `true_out` the law at the true state (for V_st).
    Bs {
        ctrl: BacksteppingController,
        state: DynBacksteppingState,
        out: DynBacksteppingOutput,
        next: DynBacksteppingState,
        true_out: DynBacksteppingOutput,
    },
}

struct Loop<'a> {
    setup: &'a Setup,
    plant: Plant,
    n: usize,
    /// Plant state length (n, or n + 1 with input dynamics).
    nz: usize,
    /// Sampled mode: the sample period for the backstepping step.
    ts: Option<f64>,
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
            Running::Bs { state, .. } => state.theta_hat.len() + state.x_c.len(),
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
            Running::Bs { state, .. } => {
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
            Running::Bs { state, .. } => {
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
            Running::Bs { out, .. } => {
                let p = out.theta_hat_dot.len();
                dz[..p].copy_from_slice(out.theta_hat_dot.as_slice());
                dz[p..].copy_from_slice(out.alpha_layer.x_c_dot.as_slice());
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
            Running::Bs { state, .. } => state.theta_hat.as_slice(),
            Running::Pid { .. } => &[],
        }
    }

    /// The input the plant receives: `u`, or `v` with input dynamics.
    fn drive(&self) -> f64 {
        self.terms.backstepping.map_or(self.terms.u, |b| b.v)
    }

    /// The Lyapunov function from the TRUE plant state `xs` (`e` its error):
    /// V_s (or ½z²), or V_st = V_s + ½z_u² for backstepping, with z_u from
    /// the law evaluated at `xs` (uses the reference held in `y_d`).
    fn lyapunov(&mut self, t: f64, e: &[f64], xs: &[f64]) -> f64 {
        let n = self.n;
        match &mut self.run {
            Running::Bs {
                ctrl,
                state,
                true_out,
                ..
            } => {
                let input = BacksteppingInput {
                    t,
                    x: &xs[..n],
                    u: xs[n],
                    y_d: &self.y_d,
                    phi_d: None,
                    phi_d_dot: None,
                };
                ctrl.evaluate(state, &input, true_out);
                let z_u = if true_out.is_ok() {
                    true_out.z_u
                } else {
                    f64::NAN
                };
                self.setup.lyapunov_value(e, state.x_c.as_slice()) + 0.5 * z_u * z_u
            }
            Running::Law { state, .. } => self.setup.lyapunov_value(e, state.x_c.as_slice()),
            Running::Pid { .. } => f64::NAN,
        }
    }

    /// Evaluates the controller at `(t, x)` with the state currently held
    /// (`x` is the plant state, `[x | u]` with input dynamics).
    fn eval(&mut self, t: f64, x: &[f64], phi_d: Option<&[f64]>) {
        self.setup.reference.eval(t, &mut self.y_d);
        let tm = &mut self.terms;
        let n = self.n;
        match &mut self.run {
            Running::Bs {
                ctrl,
                state,
                out,
                next,
                ..
            } => {
                let input = BacksteppingInput {
                    t,
                    x: &x[..n],
                    u: x[n],
                    y_d: &self.y_d,
                    phi_d: None,
                    phi_d_dot: None,
                };
                match self.ts {
                    Some(ts) => {
                        // The discrete step on a copy: v_s3 of the clamped update.
                        next.theta_hat.copy_from(&state.theta_hat);
                        next.x_c.copy_from(&state.x_c);
                        next.last_v = state.last_v;
                        next.faults = state.faults;
                        ctrl.step(next, &input, ts, out);
                    }
                    None => ctrl.evaluate(state, &input, out),
                }
                let a = &out.alpha_layer;
                tm.u = x[n];
                tm.alpha = out.alpha;
                tm.alpha_f = a.alpha_f;
                tm.alpha_s1 = a.alpha_s1;
                tm.alpha_s2 = a.alpha_s2;
                tm.xi = out.xi;
                tm.h = a.h;
                tm.k_s1 = a.k_s1;
                tm.delta_phi = a.delta_phi;
                tm.status = out.status;
                tm.tau.copy_from_slice(out.tau.as_slice());
                tm.backstepping = Some(BacksteppingTerms {
                    v: out.v,
                    v_f: out.v_f,
                    v_s1: out.v_s1,
                    v_s2: out.v_s2,
                    v_s3: out.v_s3,
                    z_u: out.z_u,
                });
            }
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
                let (y_d, phi_d) = (&self.y_d, None);
                let mut o = pid.new_output();
                pid.evaluate(state, &StepInput { t, x, y_d, phi_d }, &mut o);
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
            Running::Bs { state, next, .. } => std::mem::swap(state, next),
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
        let n = self.nz;
        self.load(&z[n..]);
        self.eval(t, &z[..n], None);
        let w = self.drive();
        self.plant.state_derivative(t, &z[..n], w, &mut dz[..n]);
        self.cstate_dot(&mut dz[n..]);
    }

    fn post_step(&mut self, _t: f64, z: &mut [f64]) -> bool {
        let (n, p) = (self.nz, self.theta_hat().len());
        if !self.projects || p == 0 {
            return false;
        }
        let theta_box = match &self.run {
            Running::Law { ctrl, .. } => ctrl.theta_box(),
            Running::Bs { ctrl, .. } => ctrl.theta_box(),
            Running::Pid { .. } => return false,
        };
        let th = &mut z[n..n + p];
        if theta_box.contains(th) {
            return false;
        }
        theta_box.clamp_in_place(th);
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
        // `u` is the held input of the plant: u, or v with input dynamics.
        self.plant.state_derivative(t, x, self.u, dx);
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
    let nz = setup.plant_state_len();
    let run = if let Some(bs) = &setup.backstepping {
        let ctrl = bs.controller.clone();
        let state = ctrl
            .initial_state(&setup.theta_hat0, &x, &y_d0[..n])
            .map_err(|e| SimError::Output(e.to_string()))?;
        let mut out = ctrl.new_output();
        // u(0): given, or α(0) (z_u(0) = 0).
        let u0 = match scn.plant.input.as_ref().and_then(|i| i.u0) {
            Some(u0) => u0,
            None => {
                let mut yd = vec![0.0; n + 2];
                setup.reference.eval(0.0, &mut yd);
                let input = BacksteppingInput {
                    t: 0.0,
                    x: &x,
                    u: 0.0,
                    y_d: &yd,
                    phi_d: None,
                    phi_d_dot: None,
                };
                ctrl.evaluate(&state, &input, &mut out);
                out.alpha
            }
        };
        x.push(u0);
        Running::Bs {
            next: state.clone(),
            true_out: ctrl.new_output(),
            ctrl,
            state,
            out,
        }
    } else {
        match &setup.controller {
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
        }
    };
    let tau_len = if matches!(run, Running::Law { .. } | Running::Bs { .. }) {
        p
    } else {
        0
    };
    let mut lp = Loop {
        setup,
        plant: setup.plant.clone(),
        n,
        nz,
        ts: None,
        y_d: vec![
            0.0;
            if setup.is_backstepping() {
                n + 2
            } else {
                n + 1
            }
        ],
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
            backstepping: None,
        },
        projects: setup.projects(),
        evals: 0,
    };
    let guarantee = setup.has_guarantee();
    let e0: Vec<f64> = (0..n).map(|i| x[i] - y_d0[i]).collect();
    let v0 = if guarantee {
        setup.reference.eval(0.0, &mut lp.y_d);
        let x0 = x.clone();
        lp.lyapunov(0.0, &e0, &x0)
    } else {
        f64::NAN
    };
    // First-order: report the envelope check in z² units (Theorem 1's statement).
    let excess_scale = if setup.is_first_order() { 2.0 } else { 1.0 };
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
                (lp.lyapunov(t, &e_buf, xs), setup.envelope(v0, t))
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
                    x: &xs[..n],
                    y_meas: &$y_meas[..n],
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
            let mut z = vec![0.0; nz + lp.cstate_len()];
            z[..nz].copy_from_slice(&x);
            lp.store(&mut z[nz..]);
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
            let mut xs = vec![0.0; nz];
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
                check_divergence(t, &z[..nz], bound)?;
                lp.load(&z[nz..]);
                xs.copy_from_slice(&z[..nz]);
                lp.eval(t, &xs, None);
                log_point!(t, &xs[..], &xs[..], true);
            }
            rhs_evals = dp.as_ref().map_or(rk4.rhs_evals(), |d| d.rhs_evals());
            x.copy_from_slice(&z[..nz]);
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
            // The φ_d table (Remark 2 (i)) is filled ahead of the loop in blocks of
            // TABLE_BLOCK samples, so memory stays bounded on long runs; each row is
            // φ(x_d(t_k)) at exactly the t_k = k·T_s the loop uses.
            const TABLE_BLOCK: usize = 1 << 14;
            let table_ctrl = match (&setup.controller, scn.controller.phi_d) {
                (LoopController::Law(ctrl), PhiDSource::Table) => Some(ctrl),
                _ => None,
            };
            let mut table = table_ctrl.map(|_| (vec![0.0; TABLE_BLOCK * p], usize::MAX));
            let mut table_scratch = vec![0.0; n + 2];
            let mut rk4 = Rk4::new(nz);
            // With input dynamics the measured u (last entry) is exact.
            let mut y_meas = x.clone();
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
                y_meas[n..nz].copy_from_slice(&x[n..nz]);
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
                let row = match (&mut table, table_ctrl) {
                    (Some((buf, start)), Some(ctrl)) => {
                        let k = k as usize;
                        if *start == usize::MAX || k >= *start + TABLE_BLOCK {
                            for (j, r) in buf.chunks_exact_mut(p).enumerate() {
                                let tj = (k + j) as f64 * ts;
                                setup.reference.eval(tj, &mut table_scratch[..n + 1]);
                                ctrl.desired_regressor(&table_scratch[..n + 1], r);
                            }
                            *start = k;
                        }
                        let i = k - *start;
                        Some(&buf[i * p..(i + 1) * p])
                    }
                    _ => None,
                };
                lp.ts = Some(ts);
                lp.eval(tk, &y_meas, row);
                // 4. log and metrics
                log_point!(tk, &x[..], &y_meas[..], k.is_multiple_of(decim));
                // 5. discrete update
                lp.advance(ts);
                // 6. hold u_k (v_k with input dynamics) and integrate the plant over [t_k, t_{k+1}]
                let u = lp.drive();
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
            lp.ts = None;
            if nz > n {
                y_meas[n] = x[n];
            }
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
