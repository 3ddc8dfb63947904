//! The continuous-time loop: the law inside the ODE right-hand side.

use super::{check_divergence, Observer, Run, SimError};
use crate::integrate::{DormandPrince54, IntegrationError, OdeSystem, Rk4};
use crate::plan::Integrator;

/// Integrates `[x | controller states]` from 0 to `t_end`, landing on every
/// logging instant `t_j = j·output_interval`; returns the number of
/// right-hand-side evaluations (with the error if the run stopped early).
pub(super) fn run(
    run: &mut Run<'_>,
    integrator: &Integrator,
    x: Vec<f64>,
    obs: &mut dyn Observer,
) -> Result<u64, (SimError, u64)> {
    let h = &run.setup.plan.horizon;
    let (t_end, out_dt, bound) = (h.t_end, h.log_interval(), h.divergence_bound);
    let nz = run.nz;
    let mut z = vec![0.0; nz + run.ctrl.cstate_len()];
    z[..nz].copy_from_slice(&x);
    run.ctrl.store(&mut z[nz..]);
    let steps = ((t_end / out_dt).round() as u64).max(1);
    // One integrator, chosen once (one per run: the size difference is irrelevant).
    #[allow(clippy::large_enum_variant)]
    enum Stepper {
        Rk4(Rk4, f64),
        DormandPrince(DormandPrince54),
    }
    let mut stepper = match integrator {
        Integrator::Rk4 { step } => Stepper::Rk4(Rk4::new(z.len()), *step),
        Integrator::DormandPrince(opts) => Stepper::DormandPrince(
            DormandPrince54::new(z.len(), *opts)
                .map_err(|e| (SimError::Integration(e.to_string()), 0))?,
        ),
    };
    let mut t = 0.0;
    let mut xs = vec![0.0; nz];
    let mut drive = || -> Result<(), SimError> {
        for j in 0..=steps {
            let tj = if j == steps { t_end } else { j as f64 * out_dt };
            if j > 0 {
                match &mut stepper {
                    Stepper::DormandPrince(dp) => {
                        if let Err(e) = dp.integrate_to(run, &mut t, &mut z, tj) {
                            return Err(integration_failed(run, dp, e, t, &z));
                        }
                    }
                    Stepper::Rk4(rk4, step) => rk4.integrate_to(run, &mut t, &mut z, tj, *step),
                }
                t = tj;
            }
            check_divergence(t, &z[..nz], bound)?;
            run.ctrl.load(&z[nz..]);
            xs.copy_from_slice(&z[..nz]);
            // The metrics saw t_j at the step that landed there (t = 0: here).
            run.evaluate_and_record(t, &xs, j == 0, obs)?;
        }
        Ok(())
    };
    let result = drive();
    let rhs = match &stepper {
        Stepper::Rk4(rk4, _) => rk4.rhs_evals(),
        Stepper::DormandPrince(dp) => dp.rhs_evals(),
    };
    result.map(|()| rhs).map_err(|e| (e, rhs))
}

/// The run's error for a failed Dormand–Prince call, naming the fastest
/// term at the state where the integrator stopped (docs/theory.md §6).
fn integration_failed(
    run: &mut Run<'_>,
    dp: &DormandPrince54,
    e: IntegrationError,
    t: f64,
    z: &[f64],
) -> SimError {
    let mut fastest = || {
        let mut dz = vec![0.0; z.len()];
        run.rhs(t, z, &mut dz);
        let plan = &run.setup.plan;
        let (pl, h) = (&plan.plant, &plan.horizon);
        let terms = crate::budget::fast_terms(pl, &plan.reference, h.t_end, Some(&dz[..pl.order]));
        crate::budget::suspicious_term(terms, h.log_interval()).map(Box::new)
    };
    let rhs_evals = dp.rhs_evals();
    match e {
        IntegrationError::StepTooSmall { t, h } => SimError::StepCollapsed {
            t,
            h,
            h_min: dp.options().h_min,
            rhs_evals,
            fastest: fastest(),
        },
        IntegrationError::TooManySteps { t } => SimError::Budget {
            t,
            max_steps: dp.options().max_steps,
            rhs_evals,
            fastest: fastest(),
        },
        e => SimError::Integration(e.to_string()),
    }
}

impl OdeSystem for Run<'_> {
    fn rhs(&mut self, t: f64, z: &[f64], dz: &mut [f64]) {
        let n = self.nz;
        self.ctrl.load(&z[n..]);
        self.reference(t);
        self.ctrl.evaluate(t, &z[..n], &self.y_d, &mut self.terms);
        self.evals += 1;
        let w = self.drive();
        self.plant.state_derivative(t, &z[..n], w, &mut dz[..n]);
        self.ctrl.cstate_dot(&mut dz[n..]);
        self.last_rhs.0 = t;
        self.last_rhs.1.clear();
        self.last_rhs.1.extend_from_slice(z);
    }

    /// Clamps θ̂ into its box after an accepted step (an RK stage can
    /// overshoot the discontinuous projection by O(h)), then evaluates the
    /// law at the accepted state for the metrics, the envelope check and
    /// the vouched constants.
    fn post_step(&mut self, t: f64, z: &mut [f64]) -> bool {
        let n = self.nz;
        let p = self.ctrl.theta_hat().len();
        let clamped = match self.ctrl.projection_box().filter(|_| p > 0) {
            Some(theta_box) if !theta_box.contains(&z[n..n + p]) => {
                theta_box.clamp_in_place(&mut z[n..n + p]);
                true
            }
            _ => false,
        };
        self.ctrl.load(&z[n..]);
        let mut xs = std::mem::take(&mut self.xs_buf);
        xs.clear();
        xs.extend_from_slice(&z[..n]);
        // Dormand–Prince's last stage is the law at the accepted point
        // (unless the projection moved it): reuse its terms.
        let v = if self.last_rhs.0 == t && self.last_rhs.1 == z {
            self.observe_state(t, &xs)
        } else {
            self.evaluate_at(t, &xs)
        };
        let e1_dot = self.e1_dot(t, &xs);
        self.measure(t, &xs, v, Some(e1_dot));
        self.xs_buf = xs;
        clamped
    }
}
