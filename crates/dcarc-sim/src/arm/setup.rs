//! Design of a manipulator scenario: the only place the arm simulator calls
//! the core's `dcarc::arm` (the controller `ArmController::new`, the design
//! arithmetic `arm_design`), after the std-side estimates of
//! [`super::design::sample`].
//!
//! A parameter held known (`θ_min = θ_max`) reaches the core as a box entry of
//! width 0 (`ParamBox::with_known`) with Γ = 0: θ̂ stays at the known value and
//! the parameter adds nothing to `h_i` in (R6).

use super::design::{self, SampledDesign};
use super::plan::{ArmLawPlan, ArmModelKind, ArmPlan};
use super::reference::{ArmReference, JointTargets};
use super::scenario::ArmLawKind;
use crate::error::FieldError;
use crate::scenario::{param_key, ScenarioError};
use dcarc::arm::{
    arm_design, ArmController, ArmDesignInputs, ArmDesignReport, ArmGains, ArmLaw, ArmSpec,
    DArmController, InitialErrors, Provenance,
};
use dcarc::nalgebra::{DMatrix, DVector, Dyn};
use dcarc::{AdaptationRate, DesignError, FaultInput, ParamBox, RobustForm};

/// A designed manipulator scenario: the plan, the core controller, the
/// sampled estimates and the core's design report.
#[derive(Debug)]
pub struct ArmSetup {
    /// The resolved scenario.
    pub plan: ArmPlan,
    /// The core controller (the same one firmware builds).
    pub controller: DArmController<f64, ArmModelKind>,
    /// The sampled estimates (k_m, k_M, ζ, b_i, corners).
    pub sampled: SampledDesign,
    /// The core's design report (rates, bounds, conditions).
    pub report: ArmDesignReport,
    /// The reference.
    pub reference: ArmReference,
    /// `V_s(0)` or `W(0)` from the true initial state (NaN without a theorem).
    pub v0: f64,
}

/// The core law of a scenario's law.
pub fn core_law(law: &ArmLawPlan) -> ArmLaw {
    match law {
        ArmLawPlan::Pd {
            gravity_compensation: true,
            ..
        } => ArmLaw::PdGravity,
        ArmLawPlan::Pd { .. } => ArmLaw::Pd,
        ArmLawPlan::Ct { .. } => ArmLaw::ComputedTorque,
        ArmLawPlan::Passivity { .. } => ArmLaw::Passivity,
        ArmLawPlan::SlotineLi { .. } => ArmLaw::SlotineLi,
        ArmLawPlan::Dcal { .. } => ArmLaw::Dcal,
        ArmLawPlan::Drc { .. } => ArmLaw::Drc,
        ArmLawPlan::Arc { .. } => ArmLaw::Arc,
        ArmLawPlan::Dcarc { .. } => ArmLaw::Dcarc,
    }
}

/// The core's gains from the law's plan and the sampled design (`b_i`, ζ).
/// The core's `ArmGains` holds every law's gains and validates them all; a
/// law ignores those it does not read, which are set here to neutral values:
/// Λ = 1, K_s = K_p = K_d = I, ε = 1, k_a = 0, μ = the core's default, and no
/// robust term (`RobustForm::Off`) for the laws without one.
fn gains(plan: &ArmPlan, sampled: &SampledDesign) -> ArmGains<f64, Dyn> {
    let n = plan.joints();
    let law = &plan.controller.law;
    let vector = |v: Option<&[f64]>| {
        v.map_or_else(|| DVector::from_element(n, 1.0), DVector::from_column_slice)
    };
    let matrix = |m: Option<&[f64]>| {
        m.map_or_else(
            || DMatrix::identity(n, n),
            |m| DMatrix::from_column_slice(n, n, m),
        )
    };
    let sliding = law.sliding();
    let robust = law.robust();
    let (k_p, k_d, k_a) = match law {
        ArmLawPlan::Pd { feedback, .. } | ArmLawPlan::Ct { feedback } => {
            (Some(&feedback.k_p[..]), Some(&feedback.k_d[..]), 0.0)
        }
        ArmLawPlan::Dcal { k_p, k_a, .. } => (Some(&k_p[..]), None, *k_a),
        _ => (None, None, 0.0),
    };
    let mut gains = ArmGains::new(
        vector(sliding.map(|s| &s.lambda[..])),
        matrix(sliding.map(|s| &s.k_s[..])),
        vector(robust.map(|r| &r.epsilon[..])),
    );
    gains.k_p = matrix(k_p);
    gains.k_d = matrix(k_d);
    gains.k_a = k_a;
    gains.delta = DVector::from_column_slice(&plan.plant.delta);
    gains.b = DVector::from_column_slice(&sampled.b);
    gains.robust = robust.map_or(RobustForm::Off, |r| r.form);
    gains.zeta = sampled.zeta;
    gains.mu = law.mu();
    gains
}

fn refused(e: DesignError) -> ScenarioError {
    let key = e.param().and_then(param_key).unwrap_or("controller");
    let value = match &e {
        DesignError::InvalidValue { value, .. } => value.to_string(),
        DesignError::Condition { lhs, .. } => lhs.to_string(),
        _ => "(design)".into(),
    };
    ScenarioError::Field(FieldError::new(key, value, e.to_string()))
}

/// `(½ sᵀ M(q; θ) s, λ_max(M(q; θ)))` with `s = ė + Λe` of the true state;
/// `m` is scratch (overwritten). Allocation-free.
pub(crate) fn kinetic_s(
    model: &ArmModelKind,
    theta: &[f64],
    q: &[f64],
    s: &[f64],
    m: &mut [f64],
    ws: &mut super::model::Workspace,
) -> (f64, f64) {
    let n = q.len();
    model.dynamics().mass_matrix(theta, q, m, ws);
    let mut v = 0.0;
    for i in 0..n {
        for j in 0..n {
            v += s[i] * m[i + n * j] * s[j];
        }
    }
    // λ_max in place (the loops call this at every point): M is not needed after.
    let (_, hi) = super::model::eigen_range_in_place(m, n);
    (0.5 * v, hi)
}

impl ArmSetup {
    /// Designs `plan`: samples the estimates, builds the core controller,
    /// runs the core's design arithmetic. A refused design names its key.
    pub fn from_plan(plan: ArmPlan) -> Result<Self, ScenarioError> {
        let sampled = design::sample(&plan);
        let pl = &plan.plant;
        let c = &plan.controller;
        let (n, p) = (plan.joints(), plan.num_params());
        let law = core_law(&c.law);
        let theta_box = ParamBox::with_known(
            DVector::from_column_slice(&pl.theta_min),
            DVector::from_column_slice(&pl.theta_max),
        )
        .map_err(refused)?;
        let gamma = c.law.adaptation().map(|a| a.gamma.as_slice());
        let gamma = AdaptationRate::new(DVector::from_iterator(
            p,
            (0..p).map(|j| match gamma {
                Some(g) if !pl.is_known(j) => g[j],
                _ => 0.0,
            }),
        ))
        .map_err(refused)?;
        let gains = gains(&plan, &sampled);
        // θ_0: the nominal values, with the known ones exact.
        let theta_0 = DVector::from_column_slice(&pl.nominal);
        let mut spec = ArmSpec::new(law, theta_box, theta_0, gamma, gains);
        if let Some(t) = &c.tau_max {
            let hi = DVector::from_column_slice(t);
            spec.tau_limits = Some((-&hi, hi));
        }
        if let Some(v) = &c.fault_tau {
            spec.fault_torque = FaultInput::Value(DVector::from_column_slice(v));
        }
        let controller = ArmController::new(plan.model.clone(), spec).map_err(refused)?;

        // Initial errors of the true state for W(0), V_s(0).
        let reference = ArmReference::build(&plan.reference, n);
        let mut at = JointTargets::new(n);
        reference.eval(0.0, &mut at);
        let lam = &controller.gains().lambda;
        let e0: Vec<f64> = (0..n).map(|i| pl.q0[i] - at.q[i]).collect();
        let s0: Vec<f64> = (0..n)
            .map(|i| pl.dq0[i] - at.dq[i] + lam[i] * e0[i])
            .collect();
        let mut ws = plan.model.workspace();
        let mut m = vec![0.0; n * n];
        let (vs0, _) = kinetic_s(&plan.model, &pl.theta, &pl.q0, &s0, &mut m, &mut ws);
        let e0_sq: f64 = e0.iter().map(|v| v * v).sum();
        let zeta_source = sampled.zeta_source();
        let inputs = ArmDesignInputs {
            k_m: sampled.k_m,
            k_big_m: sampled.k_big_m,
            inertia: Provenance::Estimated,
            zeta_source,
            initial: Some(InitialErrors { vs0, e0_sq }),
            e_max: c.law.zeta().and_then(|z| z.e_max()),
            s_max: None,
            revolute_only: sampled.revolute_only,
        };
        let report = arm_design(&controller, &inputs).map_err(refused)?;
        let v0 = match c.kind() {
            ArmLawKind::Arc => vs0,
            ArmLawKind::Dcarc | ArmLawKind::Drc => report.w_value(vs0, e0_sq),
            _ => f64::NAN,
        };
        Ok(Self {
            plan,
            controller,
            sampled,
            report,
            reference,
            v0,
        })
    }

    /// Plans and designs a manipulator scenario file (URDFs by [`super::urdf::load`]).
    pub fn from_file(path: &std::path::Path) -> Result<Self, ScenarioError> {
        Self::from_plan(ArmPlan::from_file(path)?)
    }

    /// The ζ of (R8) the law uses (given or estimated at design time; `None`
    /// for a law without them): the one place the run reads them.
    pub fn zeta(&self) -> Option<&[f64; 4]> {
        self.plan
            .controller
            .law
            .zeta()
            .map(|_| &self.controller.gains().zeta)
    }

    /// The theorem whose envelope the run checks: R-A (ARC) or R-C (DCARC, DRC).
    pub fn theorem(&self) -> Option<crate::sim::Theorem> {
        match self.plan.controller.kind() {
            ArmLawKind::Arc => Some(crate::sim::Theorem::RA),
            ArmLawKind::Dcarc | ArmLawKind::Drc => Some(crate::sim::Theorem::RC),
            _ => None,
        }
    }

    /// The envelope of the run's theorem at `t` from `v0`, at the rate of
    /// `k_big_m` (the running maximum of `λ_max(M(q(τ)))` along the run).
    pub fn envelope(&self, v0: f64, t: f64, k_big_m: f64) -> f64 {
        let r = &self.report;
        match self.plan.controller.kind() {
            ArmLawKind::Arc => {
                dcarc::arm::design::envelope(r.lambda_a_for(k_big_m), r.epsilon, v0, t)
            }
            ArmLawKind::Dcarc | ArmLawKind::Drc => {
                dcarc::arm::design::envelope(r.lambda_w_for(k_big_m), r.epsilon, v0, t)
            }
            _ => f64::NAN,
        }
    }

    /// The predicted final bound on `‖e‖` (R-A or R-C; NaN for the other laws).
    pub fn predicted_final_e(&self) -> f64 {
        match self.plan.controller.kind() {
            ArmLawKind::Arc => self.report.final_e_a,
            ArmLawKind::Dcarc | ArmLawKind::Drc => self.report.final_e_c,
            _ => f64::NAN,
        }
    }

    /// The integration-error allowance of the envelope check, in the units
    /// of V: `1e-6 (1 + ε/λ)`, as for single-input runs.
    pub fn envelope_tolerance(&self) -> f64 {
        let r = &self.report;
        let v_final = match self.plan.controller.kind() {
            ArmLawKind::Arc => r.epsilon / r.lambda_a,
            _ => r.final_w,
        };
        1e-6 * (1.0 + v_final.abs().max(1e-12))
    }
}
