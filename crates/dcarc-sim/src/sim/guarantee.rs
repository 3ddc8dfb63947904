//! The guarantee record of a run: which theorem speaks of it, whether the
//! run is covered by its hypotheses, and only then whether its bound held
//! (docs/theory.md §9).

use super::vouch::VouchedCheck;
use crate::metrics::Metrics;
use serde::{Serialize, Serializer};
use std::fmt;

/// A theorem of the paper, by its number.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Theorem {
    /// Theorem 1: first-order ARC (§2).
    One,
    /// Theorem 2: first-order DCARC (§3); also DRC, its Γ = 0 case.
    Two,
    /// Theorem 3: DCARC/ARC for the n-th order normal form (§4).
    Three,
    /// Theorem 4: DCARC backstepping with input dynamics (§5).
    Four,
    /// Theorem R-A of the manipulator spec: ARC (R5) on an n-joint arm.
    RA,
    /// Theorem R-C of the manipulator spec: DCARC (R7) on an n-joint arm; also DRC.
    RC,
}

impl Theorem {
    /// The theorem's number as the paper writes it.
    pub fn number(self) -> &'static str {
        match self {
            Theorem::One => "1",
            Theorem::Two => "2",
            Theorem::Three => "3",
            Theorem::Four => "4",
            Theorem::RA => "R-A",
            Theorem::RC => "R-C",
        }
    }

    /// Part A, as the run checks it.
    pub fn statement(self) -> &'static str {
        match self {
            Theorem::One | Theorem::Two => {
                "z(t)^2 <= exp(-2kt) z(0)^2 + (eps/k)(1 - exp(-2kt)) (part A)"
            }
            Theorem::Three => {
                "V_s(t) <= exp(-lambda_V t) V_s(0) + (eps/lambda_V)(1 - exp(-lambda_V t)) (38)"
            }
            Theorem::Four => {
                "V_st(t) <= exp(-lambda_V t) V_st(0) + (eps_V/lambda_V)(1 - exp(-lambda_V t)) (56)"
            }
            Theorem::RA => {
                "V_s(t) <= exp(-lambda t) V_s(0) + (eps/lambda)(1 - exp(-lambda t)), \
                 lambda = 2 lambda_min(K_s)/kbar_M(t) (R-A)"
            }
            Theorem::RC => {
                "W(t) <= exp(-lambda_W t) W(0) + (eps/lambda_W)(1 - exp(-lambda_W t)), \
                 lambda_W = min(2 c_s/kbar_M(t), lambda_Lambda/2) (R-C)"
            }
        }
    }

    /// The quantity whose envelope is checked: `z^2`, `V_s` or `V_st`.
    pub fn quantity(self) -> &'static str {
        match self {
            Theorem::One | Theorem::Two => "z^2",
            Theorem::Three => "V_s",
            Theorem::Four => "V_st",
            Theorem::RA => "V_s",
            Theorem::RC => "W",
        }
    }
}

impl fmt::Display for Theorem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Theorem {}", self.number())
    }
}

/// What a run knows about the hypotheses of its theorem, whatever the
/// plant: the single-input runs and the manipulator runs build one of
/// these, and [`Guarantee::from_facts`] words the reasons the same way.
#[derive(Debug, Clone)]
pub(crate) struct Facts<'a> {
    /// The theorem, or `None` with why there is none.
    pub theorem: Result<Theorem, String>,
    /// The design conditions that do not hold: (name, lhs, rhs).
    pub failed_conditions: Vec<(&'static str, f64, f64)>,
    /// `Some(T_s)` for a sampled-data run.
    pub sampled: Option<f64>,
    /// Reasons about the sensing (quantisation, differenced velocity, noise), in order.
    pub sensing: Vec<String>,
    /// The metrics of the whole run (saturation, faults, points, envelope).
    pub metrics: &'a Metrics,
    /// `true` when θ̂ left its box although the law projects it.
    pub left_box: bool,
    /// Other broken hypotheses (region left, payload outside the box, …), in order.
    pub other: Vec<String>,
    /// The vouched checks.
    pub vouched: &'a [VouchedCheck],
    /// How the run ended.
    pub ending: Ending,
    /// The envelope tolerance.
    pub tolerance: f64,
    /// The predicted final error bound.
    pub predicted_final: f64,
}

impl Serialize for Theorem {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.number())
    }
}

/// What a run may claim about its theorem (`summary.json` `guarantee`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Guarantee {
    /// The theorem by the paper's number (`null`: the law has none).
    pub theorem: Option<Theorem>,
    /// Its part A as checked (empty without a theorem).
    pub statement: &'static str,
    /// The quantity checked against the envelope: `z^2`, `V_s`, `V_st`.
    pub quantity: &'static str,
    /// Whether every hypothesis of the theorem held for this run.
    pub covered: bool,
    /// Why not, one reason per broken hypothesis.
    pub not_covered_because: Vec<String>,
    /// `max_t [V(t) − envelope(t)]` over every evaluation point (every
    /// accepted integrator step, every sample); NaN without a theorem.
    pub envelope_max_excess: f64,
    /// When, s.
    pub envelope_max_excess_t: f64,
    /// The integration-error allowance: `held` means excess ≤ tolerance.
    pub envelope_tolerance: f64,
    /// The predicted final bound on |e_1| (a manipulator run: on ‖e‖); NaN without a theorem.
    pub predicted_final_e1: f64,
    /// The verdict, only where covered: `true` if the envelope held at
    /// every evaluation point; `null` where not covered.
    pub held: Option<bool>,
}

/// How a run ended, as the guarantee needs it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Ending {
    /// It reached `t_end`.
    Completed,
    /// It stopped early at `t`.
    Stopped(f64),
}

pub(crate) fn time(t: f64) -> String {
    format!("{t:.6}")
        .trim_end_matches('0')
        .trim_end_matches('.')
        .to_string()
}

/// `T_s` for people: `0.2 ms`, `1 ms`, `0.05 s`.
pub(crate) fn period(ts: f64) -> String {
    if ts < 1e-3 {
        format!("{} us", time(ts * 1e6))
    } else if ts < 1.0 {
        format!("{} ms", time(ts * 1e3))
    } else {
        format!("{} s", time(ts))
    }
}

impl Guarantee {
    /// The record from what the run knows: one reason per broken
    /// hypothesis, in a fixed order (design conditions, sampling, sensing,
    /// saturation, faults, the box, the other hypotheses, the vouched
    /// constants, an unevaluable V, an early stop), and a verdict only where
    /// none is broken.
    pub(crate) fn from_facts(f: Facts<'_>) -> Self {
        let metrics = f.metrics;
        let mut why = Vec::new();
        let th = match f.theorem {
            Ok(th) => th,
            Err(reason) => {
                why.push(reason);
                return Guarantee {
                    theorem: None,
                    statement: "",
                    quantity: "",
                    covered: false,
                    not_covered_because: why,
                    envelope_max_excess: f64::NAN,
                    envelope_max_excess_t: f64::NAN,
                    envelope_tolerance: f64::NAN,
                    predicted_final_e1: f64::NAN,
                    held: None,
                };
            }
        };
        for (name, lhs, rhs) in f.failed_conditions {
            why.push(format!(
                "design condition {name} does not hold (lhs = {lhs}, rhs = {rhs})"
            ));
        }
        if let Some(ts) = f.sampled {
            why.push(format!(
                "sampled-data (T_s = {}): the theorems are continuous-time statements",
                period(ts)
            ));
        }
        why.extend(f.sensing);
        if metrics.saturated > 0 {
            why.push(format!(
                "actuator saturation active at {} of {} evaluation points (first at t = {} s)",
                metrics.saturated,
                metrics.points,
                time(metrics.first_saturated_t.unwrap_or(f64::NAN))
            ));
        }
        if metrics.faults > 0 {
            why.push(format!(
                "the controller reported a fault at {} evaluation points (first at t = {} s)",
                metrics.faults,
                time(metrics.first_fault_t.unwrap_or(f64::NAN))
            ));
        }
        if f.left_box {
            why.push("theta_hat left its box (property P1 of the projection)".into());
        }
        why.extend(f.other);
        for c in f.vouched.iter().filter(|c| !c.held) {
            why.push(format!(
                "{} does not hold: {} reached {:.3} times the vouched value at t = {} s",
                c.name,
                c.rule,
                c.worst_ratio,
                time(c.at_t)
            ));
        }
        if metrics.points == 0 {
            why.push("the run has no evaluation point".into());
        } else if metrics.envelope_max_excess.is_nan() {
            why.push(format!(
                "the Lyapunov function could not be evaluated (NaN) at t = {} s",
                time(metrics.envelope_max_excess_t)
            ));
        }
        if let Ending::Stopped(t) = f.ending {
            why.push(format!("the run stopped early at t = {} s", time(t)));
        }
        let tol = f.tolerance;
        let covered = why.is_empty();
        Guarantee {
            theorem: Some(th),
            statement: th.statement(),
            quantity: th.quantity(),
            covered,
            not_covered_because: why,
            envelope_max_excess: metrics.envelope_max_excess,
            envelope_max_excess_t: metrics.envelope_max_excess_t,
            envelope_tolerance: tol,
            predicted_final_e1: f.predicted_final,
            held: covered.then_some(metrics.envelope_max_excess <= tol),
        }
    }

    /// `true` when the run is covered and its bound did not hold — the one
    /// outcome that contradicts the theory (or the implementation).
    pub fn broken(&self) -> bool {
        self.held == Some(false)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn human_times_and_periods() {
        assert_eq!(time(3.2), "3.2");
        assert_eq!(time(0.0), "0");
        assert_eq!(period(2e-4), "200 us");
        assert_eq!(period(1e-3), "1 ms");
        assert_eq!(period(0.05), "50 ms");
        assert_eq!(period(2.0), "2 s");
    }
}
