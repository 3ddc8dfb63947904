//! The continuous-time loop: the law inside the ODE right-hand side (the
//! order of events is documented in the parent module).

use super::{check_divergence, Loop, Observer, SimError};
use crate::integrate::{DormandPrince54, OdeSystem, Rk4};
use crate::plan::{Horizon, Integrator};

/// The ODE of a continuous run: `z = [x (plant) | c (controller states)]`.
struct Closed<'r, L> {
    run: &'r mut L,
    /// Length of the plant state.
    np: usize,
    /// The point of the last right-hand-side evaluation `(t, z)`: when an
    /// accepted step ends there (Dormand–Prince's FSAL stage, no projection),
    /// the law's output already is the law at that point.
    last_rhs: (f64, Vec<f64>),
}

impl<L: Loop> OdeSystem for Closed<'_, L> {
    fn rhs(&mut self, t: f64, z: &[f64], dz: &mut [f64]) {
        let np = self.np;
        let run = &mut *self.run;
        run.load(&z[np..]);
        run.reference(t);
        run.evaluate(t, &z[..np]);
        run.plant(t, &z[..np], &mut dz[..np]);
        run.rates(&mut dz[np..]);
        self.last_rhs.0 = t;
        self.last_rhs.1.clear();
        self.last_rhs.1.extend_from_slice(z);
    }

    /// Clamps θ̂ into its box after an accepted step (an RK stage can
    /// overshoot the discontinuous projection by O(h)), then evaluates the
    /// law at the accepted state for the metrics, the envelope check and the
    /// vouched constants.
    fn post_step(&mut self, t: f64, z: &mut [f64]) -> bool {
        let np = self.np;
        let run = &mut *self.run;
        let clamped = run.clamp(&mut z[np..]);
        run.load(&z[np..]);
        // Dormand–Prince's last stage is the law at the accepted point
        // (unless the projection moved it): reuse its output.
        if !(self.last_rhs.0 == t && self.last_rhs.1 == z) {
            run.reference(t);
            run.evaluate(t, &z[..np]);
        }
        run.accepted(t, &z[..np]);
        clamped
    }
}

/// One integrator, chosen once (one per run: the size difference is irrelevant).
#[allow(clippy::large_enum_variant)]
enum Stepper {
    Rk4(Rk4, f64),
    DormandPrince(DormandPrince54),
}

impl Stepper {
    fn rhs_evals(&self) -> u64 {
        match self {
            Stepper::Rk4(rk4, _) => rk4.rhs_evals(),
            Stepper::DormandPrince(dp) => dp.rhs_evals(),
        }
    }
}

/// Integrates `[x | c]` from 0 to `t_end`, landing on every logging instant
/// `t_j = j·output_interval` and on the kind's events between them; returns
/// the number of right-hand-side evaluations (with the error if the run
/// stopped early).
pub(super) fn run<L: Loop>(
    run: &mut L,
    integrator: &Integrator,
    h: &Horizon,
    obs: &mut dyn Observer<L::Quantity>,
) -> Result<u64, (SimError, u64)> {
    let (t_end, out_dt, bound) = (h.t_end, h.log_interval(), h.divergence_bound);
    let np = run.plant_len();
    let mut z = vec![0.0; np + run.controller_len()];
    run.initial_plant(&mut z[..np]);
    run.initial_controller(&mut z[np..]);
    let steps = ((t_end / out_dt).round() as u64).max(1);
    let mut stepper = match integrator {
        Integrator::Rk4 { step } => Stepper::Rk4(Rk4::new(z.len()), *step),
        Integrator::DormandPrince(opts) => Stepper::DormandPrince(
            DormandPrince54::new(z.len(), *opts)
                .map_err(|e| (SimError::Integration(e.to_string()), 0))?,
        ),
    };
    let mut sys = Closed {
        run,
        np,
        last_rhs: (f64::NAN, Vec::new()),
    };
    let mut t = 0.0;
    let mut drive = || -> Result<(), SimError> {
        for j in 0..=steps {
            let tj = if j == steps { t_end } else { j as f64 * out_dt };
            if j > 0 {
                // Land on the kind's event when it falls inside this interval.
                let mut targets = [tj, tj];
                if let Some(te) = sys.run.event_in(t, tj) {
                    targets[0] = te;
                }
                for target in targets {
                    if target <= t {
                        continue;
                    }
                    sys.run.segment(t);
                    match &mut stepper {
                        Stepper::DormandPrince(dp) => {
                            if let Err(e) = dp.integrate_to(&mut sys, &mut t, &mut z, target) {
                                let (t, z) = (t, &z);
                                return Err(SimError::of_integration(e, dp, || {
                                    sys.run.fastest(t, z)
                                }));
                            }
                        }
                        Stepper::Rk4(rk4, step) => {
                            rk4.integrate_to(&mut sys, &mut t, &mut z, target, *step)
                        }
                    }
                    t = target;
                }
            }
            check_divergence(t, &z[..np], bound)?;
            sys.run.load(&z[np..]);
            sys.run.log_point(j == 0, t, &z[..np], obs)?;
        }
        Ok(())
    };
    let result = drive();
    let rhs = stepper.rhs_evals();
    result.map(|()| rhs).map_err(|e| (e, rhs))
}
