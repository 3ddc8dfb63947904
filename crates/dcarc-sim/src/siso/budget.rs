//! The single-input scenario's fast terms (docs/theory.md §6, "Bounded work"):
//! the explicit frequencies of its disturbances and reference (the shared
//! [`crate::sim::budget`] rules) and the regressor terms `sin(ω x_j)`,
//! `cos(ω x_j)`, `tanh(x_j/c)` whose rate in time is `ω |ẋ_j|` (or `|ẋ_j|/c`).

use super::plan::PlantPlan;
use super::regressor::{TermSpec, Var};
use crate::reference::ReferenceSpec;
use crate::sim::budget::{push_disturbance, push_reference, reference_motion, FastTerm};
use std::f64::consts::PI;

/// A regressor term's rate `ω |ẋ_j|` (sin, cos) or `|ẋ_j|/c` (tanh), and
/// its count of periods along the reference `ω TV_j / (2π)` (sin, cos only),
/// summed over the factors of a product (whose periods are not counted).
fn term_rate(term: &TermSpec, speed: &dyn Fn(usize) -> f64, tv: &[f64]) -> (f64, f64, String) {
    match term {
        TermSpec::Sin {
            x: Var::State(j),
            omega,
        }
        | TermSpec::Cos {
            x: Var::State(j),
            omega,
        } => {
            let kind = if matches!(term, TermSpec::Sin { .. }) {
                "sin"
            } else {
                "cos"
            };
            let w = omega.abs();
            (
                w * speed(*j),
                w * tv.get(j - 1).copied().unwrap_or(0.0) / (2.0 * PI),
                format!("{kind} of x{j}, omega = {omega:e}"),
            )
        }
        TermSpec::Tanh {
            x: Var::State(j),
            c,
        } => (speed(*j) / c, 0.0, format!("tanh of x{j}, c = {c:e}")),
        TermSpec::Product { factors } => {
            let (mut rate, mut what) = (0.0, String::new());
            for f in factors {
                let (r, _, w) = term_rate(f, speed, tv);
                if r > 0.0 {
                    if !what.is_empty() {
                        what.push_str(" × ");
                    }
                    what.push_str(&w);
                }
                rate += r;
            }
            (rate, 0.0, format!("product: {what}"))
        }
        _ => (0.0, 0.0, String::new()),
    }
}

/// Every term of the plant and the reference that varies in time, with its
/// rate. `x_dot` is the plant state's derivative at some point of the run
/// (e.g. where the integrator stopped), or `None` at resolution.
pub fn fast_terms(
    plant: &PlantPlan,
    reference: &ReferenceSpec,
    t_end: f64,
    x_dot: Option<&[f64]>,
) -> Vec<FastTerm> {
    let n = plant.order;
    let (speed, tv) = reference_motion(reference, n, t_end);
    let speed_of = |j: usize| {
        let s = speed.get(j - 1).copied().unwrap_or(0.0);
        let x =
            x_dot
                .and_then(|d| d.get(j - 1))
                .map_or(0.0, |v| if v.is_finite() { v.abs() } else { 0.0 });
        s.max(x)
    };
    let mut out = Vec::new();
    for (i, term) in plant.regressor.iter().enumerate() {
        let (rate, periods, what) = term_rate(term, &speed_of, &tv);
        let omega = match term {
            TermSpec::Sin { omega, .. } | TermSpec::Cos { omega, .. } => Some(*omega),
            _ => None,
        };
        if rate > 0.0 || periods > 0.0 {
            out.push(FastTerm {
                path: format!("plant.regressor[{i}]"),
                what,
                rate,
                field: omega.map(|w| (format!("plant.regressor[{i}].omega"), w)),
                periods,
                along_reference: true,
            });
        }
    }
    push_disturbance(&mut out, "plant.disturbance", &plant.disturbance, t_end);
    if let Some(input) = &plant.input {
        push_disturbance(
            &mut out,
            "plant.input.disturbance",
            &input.disturbance,
            t_end,
        );
    }
    push_reference(&mut out, reference, t_end);
    out
}
