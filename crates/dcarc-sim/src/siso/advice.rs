//! Warnings about a single-input scenario's valid but doubtful settings: a
//! run that will go ahead, but whose result a user would want to read with a
//! caveat.

use super::setup::Setup;
use crate::plan::Timing;
use crate::sim::Warning;

/// `k_s1·T_s` beyond this draws a warning: the discrete error dynamics
/// `e_{k+1} ≈ (1 − k_s1 T_s) e_k` of the sampled law are then far from the
/// continuous-time ones the design speaks of (and unstable beyond 2).
pub const MAX_GAIN_PERIOD: f64 = 0.2;

/// A decay `λ_V t_end` below this draws a warning: the envelope has not
/// come near its final value by the end of the run.
pub const MIN_DECAYS: f64 = 3.0;

fn warn(field: &str, message: String) -> Warning {
    Warning {
        field: field.into(),
        message,
    }
}

/// The warnings of `setup`, in a fixed order.
pub fn warnings(setup: &Setup) -> Vec<Warning> {
    let plan = &setup.plan;
    let h = &plan.horizon;
    let mut w = Vec::new();
    if h.output_interval > h.t_end {
        w.push(warn(
            "simulation.output_interval",
            format!(
                "output_interval = {} is longer than t_end = {}: only the rows at t = 0 and \
                 t_end are logged, so the trajectory and plots show almost nothing (the \
                 metrics are computed at every step and are not affected)",
                h.output_interval, h.t_end
            ),
        ));
    }
    if let Timing::Sampled(s) = &plan.timing {
        if h.output_interval < s.ts * (1.0 - 1e-9) {
            w.push(warn(
                "simulation.output_interval",
                format!(
                    "output_interval = {} is shorter than sample_period = {}: rows are logged \
                     once per sample",
                    h.output_interval, s.ts
                ),
            ));
        } else {
            let m = h.output_interval / s.ts;
            if (m - m.round()).abs() > 1e-6 * m {
                w.push(warn(
                    "simulation.output_interval",
                    format!(
                        "output_interval = {} is not a whole number of samples (T_s = {}): \
                         rows are logged every {} samples",
                        h.output_interval,
                        s.ts,
                        m.round().max(1.0)
                    ),
                ));
            }
        }
        if let Some(law) = plan.controller.law() {
            let k_s1 = setup.report.k_s1;
            let k = if k_s1.is_finite() { k_s1 } else { law.gains.k };
            // With input dynamics the input layer's k_su acts on z_u at the same rate.
            let (k, name) = match &setup.backstepping {
                Some(b) if b.report.k_su > k => (b.report.k_su, "k_su"),
                _ => (k, "k_s1"),
            };
            let kt = k * s.ts;
            if kt > MAX_GAIN_PERIOD {
                w.push(warn(
                    "simulation.sample_period",
                    format!(
                        "{name} * T_s = {k:.4} * {} = {kt:.3} is not small: the sampled loop \
                         e_(k+1) ~ (1 - {name} T_s) e_k is far from the continuous-time design \
                         (unstable beyond 2); lower sample_period below {:.3e} or the gains",
                        s.ts,
                        MAX_GAIN_PERIOD / k
                    ),
                ));
            }
        }
    }
    if setup.has_guarantee() {
        let lambda_v = match &setup.backstepping {
            Some(b) => b.report.lambda_v,
            None => setup.report.lambda_v,
        };
        let decays = lambda_v * h.final_window_start();
        if decays.is_finite() && decays < MIN_DECAYS {
            w.push(warn(
                "simulation.t_end",
                format!(
                    "the envelope decays as exp(-lambda_V t) with lambda_V = {lambda_v:.4}: by \
                     the start of the final window (t = {}) it is still exp(-{decays:.2}) = \
                     {:.2} of its initial distance from the final bound, so the final-window \
                     error is not compared with a bound the theory has reached",
                    h.final_window_start(),
                    (-decays).exp()
                ),
            ));
        }
    }
    w
}
