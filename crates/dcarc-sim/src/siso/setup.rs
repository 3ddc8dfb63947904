//! Set-up: a resolved [`Plan`] designed into controller, plant and reference.
//!
//! This is the only place the simulator calls the core's design functions;
//! a refused design names the scenario key it is about.

use super::plan::{
    BacksteppingPlan, ControllerPlan, DeltaPhiPlan, LawPlan, PartialsSpec, Plan, Structure,
};
use super::plant::Plant;
use super::regressor::{Catalogue, InputCatalogue};
use super::scenario::Scenario;
use crate::reference::Reference;
use crate::scenario::{design_field_error, ScenarioError};
use dcarc::autodiff::{backstepping_ad, AutoDiff};
use dcarc::backstepping::{
    backstepping, Backstepping, BacksteppingInput, BacksteppingOutput, BacksteppingReport,
    BacksteppingSpec, BacksteppingState, ClosedForm, PartialsMethod,
};
use dcarc::nalgebra::{DMatrix, DVector, Dyn};
use dcarc::pid::Pid;
use dcarc::{
    AdaptationRate, Compensator, Controller, ControllerState, DesignReport, NormalFormSpec,
    ParamBox, StepOutput, XiSystem,
};
use std::fmt;

/// The controller type scenarios build: `f64`, dimensions chosen at run time.
pub type DynController = Controller<f64, Catalogue, Dyn, Dyn, Dyn>;
/// Its state.
pub type DynState = ControllerState<f64, Dyn, Dyn>;
/// Its step output.
pub type DynOutput = StepOutput<f64, Dyn, Dyn, Dyn>;

/// The controller of a run: one of the core's laws.
#[derive(Debug, Clone)]
#[allow(clippy::large_enum_variant)] // one per run, never in a collection
#[non_exhaustive]
pub enum LoopController {
    /// The ARC/DCARC family (ARC, DCARC, DRC, AC, DC-AC): one law, `dcarc::law`.
    /// For backstepping: the α layer (33).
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

/// The backstepping controller of a scenario (§5), with the partials
/// method it was designed with.
#[derive(Debug, Clone)]
#[non_exhaustive]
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

/// Everything a run needs, designed from a [`Plan`].
pub struct Setup {
    /// The resolved scenario.
    pub plan: Plan,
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
            .field("scenario", &self.plan.name)
            .field("report", &self.report)
            .finish()
    }
}

fn design_error(path: &str, e: dcarc::DesignError) -> ScenarioError {
    ScenarioError::Field(design_field_error(path, e))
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

/// The designed ARC-family law with what its design reported.
struct DesignedLaw {
    controller: DynController,
    report: DesignReport,
    xi: XiSystem<f64, Dyn>,
    region: Option<Vec<f64>>,
    delta_phi: Vec<f64>,
    backstepping: Option<BacksteppingSetup>,
}

impl Setup {
    /// Resolves the scenario ([`Scenario::resolve`]) and designs it
    /// ([`Setup::from_plan`]).
    pub fn new(scenario: &Scenario) -> Result<Self, ScenarioError> {
        Self::from_plan(scenario.resolve()?)
    }

    /// Designs the controller and builds plant and reference. The design's
    /// conditions ((12)/(34)/(55)) are checked here; a refusal names the key.
    pub fn from_plan(plan: Plan) -> Result<Self, ScenarioError> {
        let pl = &plan.plant;
        let n = pl.order;
        let model = Catalogue::new(pl.regressor.clone(), pl.theta_bar(), pl.delta);
        let reference = plan.reference.build();
        let mut plant = Plant::new(model.clone(), pl.theta.clone(), pl.disturbance.build());
        if let Some(inp) = &pl.input {
            plant = plant.with_input_dynamics(inp.regressor.clone(), inp.disturbance.build());
        }
        let law = match &plan.controller {
            ControllerPlan::Pid(pid) => {
                let pid = Pid::new(pid.gains).map_err(|e| design_error("controller.pid", e))?;
                return Ok(Self {
                    controller: LoopController::Pid(pid),
                    report: no_guarantee_report(n),
                    plant,
                    reference,
                    theta_hat0: Vec::new(),
                    xi: empty_xi(),
                    region: None,
                    delta_phi: Vec::new(),
                    backstepping: None,
                    plan,
                });
            }
            ControllerPlan::Law(law) => design_law(&plan, law, None, model, &*reference)?,
            ControllerPlan::Backstepping(bs) => {
                design_law(&plan, &bs.alpha, Some(bs), model, &*reference)?
            }
        };
        let theta_hat0 = plan
            .controller
            .law()
            .map_or_else(Vec::new, |l| l.theta_hat0.clone());
        Ok(Self {
            controller: LoopController::Law(law.controller),
            report: law.report,
            plant,
            reference,
            theta_hat0,
            xi: law.xi,
            region: law.region,
            delta_phi: law.delta_phi,
            backstepping: law.backstepping,
            plan,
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
        self.plan.plant.order + usize::from(self.plant.has_input_dynamics())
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
        match &self.plan.controller {
            ControllerPlan::Law(l) => matches!(l.structure, Structure::FirstOrder { .. }),
            ControllerPlan::Pid(_) => self.plan.order() == 1,
            ControllerPlan::Backstepping(_) => false,
        }
    }

    /// `true` when Theorems 1–4 apply (ARC, DCARC, DRC, backstepping); false for AC and PID.
    pub fn has_guarantee(&self) -> bool {
        self.plan.controller.kind().has_guarantee()
    }

    /// Every design condition checked: for backstepping the α layer's, then
    /// the input layer's (51), (55); none for PID.
    pub fn conditions(&self) -> Vec<&dcarc::Condition> {
        match &self.backstepping {
            Some(b) => b.report.all_conditions().collect(),
            None => self.report.conditions.as_slice().iter().collect(),
        }
    }

    /// The tolerance of the envelope check: the bound is exact in
    /// continuous time; the integrator adds an error of the order of its
    /// tolerance, `1e-6 (1 + ε/λ_V)` in the units of V.
    pub fn envelope_tolerance(&self) -> f64 {
        let v_final = self.predicted_final_v().max(1e-12);
        1e-6 * (1.0 + v_final)
    }

    /// `true` when θ̂ is projected (every law but the plain adaptive ones).
    pub fn projects(&self) -> bool {
        self.plan.controller.law().is_none_or(|l| l.projection)
    }
}

/// Designs the ARC-family law `law` (first order or normal form) and, for
/// backstepping, the §5 law on top of the same α-layer spec.
fn design_law(
    plan: &Plan,
    law: &LawPlan,
    bs: Option<&BacksteppingPlan>,
    model: Catalogue,
    reference: &dyn Reference,
) -> Result<DesignedLaw, ScenarioError> {
    let pl = &plan.plant;
    let n = pl.order;
    let theta_box = ParamBox::new(
        DVector::from_vec(pl.theta_min.clone()),
        DVector::from_vec(pl.theta_max.clone()),
    )
    .map_err(|e| design_error("plant.theta_min", e))?;
    let gamma = AdaptationRate::new(DVector::from_vec(law.gamma.clone()))
        .map_err(|e| design_error("controller.gamma", e))?;
    let mut designed = match &law.structure {
        Structure::FirstOrder { delta_phi } => {
            let spec = dcarc::FirstOrderSpec {
                source: law.source,
                theta_box,
                gamma,
                gains: law.gains,
                delta_phi: *delta_phi,
            };
            // The first-order law has fixed sizes (n = 1, n_c = 0); the loop
            // runs every ARC-family law with run-time sizes.
            let d = dcarc::first_order(model, spec).map_err(|e| design_error("controller", e))?;
            DesignedLaw {
                controller: d.controller.into_dyn(),
                report: d.report,
                xi: empty_xi(),
                region: None,
                delta_phi: Vec::new(),
                backstepping: None,
            }
        }
        Structure::NormalForm(nf) => {
            let nc = nf.compensator.len();
            let nx = nc + n - 1;
            let comp = Compensator {
                a: DMatrix::from_fn(nc, nc, |i, j| nf.compensator.a[i][j]),
                b: DVector::from_vec(nf.compensator.b.clone()),
                c: DVector::from_vec(nf.compensator.c.clone()),
            };
            let mut region = None;
            let dphi: Vec<f64> = match &nf.delta_phi {
                DeltaPhiPlan::Zero => vec![0.0; n],
                DeltaPhiPlan::Constant(v) => v.clone(),
                DeltaPhiPlan::Catalogue { margin } => {
                    let m = operating_region(reference, plan.horizon.t_end, n, margin.as_deref());
                    let d = (1..=n).map(|j| model.delta_phi_region(&m, j)).collect();
                    region = Some(m);
                    d
                }
            };
            let spec = NormalFormSpec {
                source: law.source,
                theta_box,
                gamma,
                gains: law.gains,
                l_bar: &nf.l_bar,
                compensator: comp,
                q_xi: Some(DMatrix::from_fn(nx, nx, |i, j| nf.q_xi[i][j])),
                k_q: nf.k_q,
                delta_phi: &dphi,
            };
            let backstepping = match bs {
                Some(bs) => Some(design_backstepping(plan, bs, &model, spec.clone(), n, nx)?),
                None => None,
            };
            let d = dcarc::normal_form(model, spec, Dyn(n), Dyn(nx))
                .map_err(|e| design_error("controller", e))?;
            DesignedLaw {
                controller: d.controller,
                report: d.report,
                xi: d.xi,
                region,
                delta_phi: dphi,
                backstepping,
            }
        }
    };
    if !law.projection {
        designed.controller = designed.controller.without_projection();
    }
    if let Some(limits) = law.u_limits {
        designed.controller = designed
            .controller
            .with_input_limits(Some(limits))
            .map_err(|e| design_error("controller.u_limits", e))?;
    }
    Ok(designed)
}

/// The region `|x_j| ≤ max_t |x_d,j(t)| + m_j` over which the catalogue
/// bounds δ_φ of (23) by the mean-value theorem (`margin` default
/// `0.1 + 0.25 max_t |x_d,j|`), from 20 001 samples of the reference.
fn operating_region(
    reference: &dyn Reference,
    t_end: f64,
    n: usize,
    margin: Option<&[f64]>,
) -> Vec<f64> {
    let mut peak = vec![0.0f64; n];
    let mut yd = vec![0.0; n + 1];
    let samples = 20_000;
    for k in 0..=samples {
        reference.eval(t_end * k as f64 / samples as f64, &mut yd);
        for j in 0..n {
            peak[j] = peak[j].max(yd[j].abs());
        }
    }
    (0..n)
        .map(|j| peak[j] + margin.map_or(0.1 + 0.25 * peak[j], |m| m[j]))
        .collect()
}

/// Designs the §5 law on top of the α-layer spec `alpha` (the same spec the
/// §4 α-layer controller is designed from), with partials as the plan asks.
fn design_backstepping(
    plan: &Plan,
    bs: &BacksteppingPlan,
    model: &Catalogue,
    alpha: NormalFormSpec<'_, f64, Dyn, Dyn, Dyn>,
    n: usize,
    nx: usize,
) -> Result<BacksteppingSetup, ScenarioError> {
    let inp = plan.plant.input.as_ref().ok_or_else(|| {
        ScenarioError::Field(crate::error::FieldError::new(
            "plant.input",
            "(missing)",
            "required",
        ))
    })?;
    let spec = BacksteppingSpec {
        alpha,
        epsilon_u: bs.epsilon_u,
        k_su: bs.k_su,
        robust_u: bs.robust_u,
        h_u_bound: bs.h_u_bound,
        delta_phi_u3: bs.delta_phi_u3,
        delta_phi_u4: bs.delta_phi_u4,
        d_1: bs.d_1,
        d_2: bs.d_2,
        d_3: bs.d_3,
        alpha_s_xi_bound: bs.alpha_s_xi_bound,
    };
    let model = InputCatalogue {
        state: model.clone(),
        input_terms: inp.regressor.clone(),
        delta_u: inp.delta_u,
    };
    let (controller, report) = match bs.partials {
        PartialsSpec::ClosedForm => backstepping(model, spec, Dyn(n), Dyn(nx))
            .map(|d| (BacksteppingController::ClosedForm(d.controller), d.report)),
        PartialsSpec::Autodiff => backstepping_ad(model, spec, Dyn(n), Dyn(nx))
            .map(|d| (BacksteppingController::AutoDiff(d.controller), d.report)),
    }
    .map_err(|e| design_error("controller", e))?;
    Ok(BacksteppingSetup { controller, report })
}
