//! The work a run may do, and the terms that make it large (docs/theory.md §6,
//! "Bounded work").
//!
//! Every run is bounded by `simulation.max_steps` integrator steps over the
//! WHOLE run (default [`defaults::MAX_STEPS`](crate::plan::defaults::MAX_STEPS)):
//! fixed-step RK4 (continuous) and the sampled loop know their step count up
//! front, and a scenario beyond the budget is refused at resolution; the
//! adaptive Dormand–Prince integrator counts its attempted steps across all
//! its calls and stops the run with
//! [`SimError::Budget`](crate::sim::SimError::Budget) when the budget is used
//! up, or with [`SimError::StepCollapsed`](crate::sim::SimError::StepCollapsed)
//! when its step falls to `simulation.h_min` (default `1e-12 · t_end`).
//!
//! A plant kind lists its scenario's fast terms ([`FastTerm`]: the explicit
//! frequencies of the disturbances and the reference, found by the functions
//! here, and its own, such as a single-input regressor's `sin(ω x_j)`), so
//! that an error can name the term to look at ([`suspicious_term`]) and so
//! that resolution can refuse a frequency that no budget resolves
//! ([`unresolvable`]).

use crate::noise::DisturbanceSpec;
use crate::reference::ReferenceSpec;
use std::f64::consts::PI;
use std::fmt;

/// Steps per period the continuous-mode check assumes a sinusoid needs to
/// be resolved (a lower estimate: Dormand–Prince at the default tolerances
/// takes more).
pub const STEPS_PER_PERIOD: f64 = 20.0;

/// Points of the grid over `[0, t_end]` on which the reference is sampled to
/// estimate the speed and the total variation of `x_d`.
const GRID: usize = 20_000;

/// One term of a scenario that varies in time, and how fast.
#[derive(Debug, Clone, PartialEq)]
pub struct FastTerm {
    /// Its key path, e.g. `plant.regressor[2]` or `plant.disturbance`.
    pub path: String,
    /// What it is, e.g. `sin, omega = 1e7` or `sinusoid, frequency_hz = 5e8`.
    pub what: String,
    /// Its angular rate in time, rad/s: `2π f` for an explicit frequency,
    /// `ω·|ẋ_j|` for `sin(ω x_j)`, `|ẋ_j|/c` for `tanh(x_j/c)`, with `|ẋ_j|`
    /// the larger of the state's speed (when known) and the reference's.
    pub rate: f64,
    /// The key to change and its value.
    pub field: Option<(String, f64)>,
    /// Periods over the run (explicit frequencies: `f·t_end`; a regressor
    /// `sin`/`cos`: `ω·TV(x_d,j)/(2π)` along the reference; 0 if unknown).
    pub periods: f64,
    /// The periods are counted along the reference (a regressor term).
    pub along_reference: bool,
}

impl fmt::Display for FastTerm {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} ({}, about {:.1e} rad/s)",
            self.path, self.what, self.rate
        )
    }
}

/// The reference's `x_d,j = y_d^(j−1)` over the run: the largest speed
/// `max_t |y_d^(j)|` and the total variation `Σ |Δ x_d,j|` on the grid, j = 1 … n.
pub(crate) fn reference_motion(
    reference: &ReferenceSpec,
    n: usize,
    t_end: f64,
) -> (Vec<f64>, Vec<f64>) {
    let r = reference.build();
    let mut yd = vec![0.0; n + 1];
    let mut prev = vec![0.0; n];
    let (mut speed, mut tv) = (vec![0.0f64; n], vec![0.0f64; n]);
    for k in 0..=GRID {
        r.eval(t_end * k as f64 / GRID as f64, &mut yd);
        for j in 0..n {
            speed[j] = speed[j].max(yd[j + 1].abs());
            if k > 0 {
                tv[j] += (yd[j] - prev[j]).abs();
            }
            prev[j] = yd[j];
        }
    }
    (speed, tv)
}

/// The disturbance `d` at `path` as a fast term, if it has a frequency.
pub(crate) fn push_disturbance(
    out: &mut Vec<FastTerm>,
    path: &str,
    d: &DisturbanceSpec,
    t_end: f64,
) {
    let (key, value, rate, what) = match *d {
        DisturbanceSpec::Sinusoid { frequency_hz, .. } => (
            "frequency_hz",
            frequency_hz,
            2.0 * PI * frequency_hz,
            format!("sinusoid, frequency_hz = {frequency_hz:e}"),
        ),
        DisturbanceSpec::StateDependent { frequency_hz, .. } => (
            "frequency_hz",
            frequency_hz,
            2.0 * PI * frequency_hz,
            format!("state_dependent, frequency_hz = {frequency_hz:e}"),
        ),
        // One smooth quintic per knot interval: about one "period" per knot.
        DisturbanceSpec::RandomSmooth { knot_period, .. } => (
            "knot_period",
            knot_period,
            2.0 * PI / knot_period,
            format!("random_smooth, knot_period = {knot_period:e} s"),
        ),
        _ => return,
    };
    out.push(FastTerm {
        path: path.into(),
        what,
        rate,
        field: Some((format!("{path}.{key}"), value)),
        periods: rate * t_end / (2.0 * PI),
        along_reference: false,
    });
}

/// The reference's explicit frequencies as fast terms (`sinusoids`; a
/// `filtered_square` is named, not counted in periods).
pub(crate) fn push_reference(out: &mut Vec<FastTerm>, reference: &ReferenceSpec, t_end: f64) {
    match reference {
        ReferenceSpec::Sinusoids { terms, .. } => {
            for (i, s) in terms.iter().enumerate() {
                let f = s.frequency_hz;
                let path = format!("reference.terms[{i}]");
                out.push(FastTerm {
                    what: format!("sinusoid, frequency_hz = {f:e}"),
                    rate: 2.0 * PI * f.abs(),
                    field: Some((format!("{path}.frequency_hz"), f)),
                    periods: f.abs() * t_end,
                    along_reference: false,
                    path,
                });
            }
        }
        // Fast only near its edges: named in errors, not counted in periods.
        ReferenceSpec::FilteredSquare { omega, .. } => out.push(FastTerm {
            path: "reference".into(),
            what: format!("filtered_square, omega = {omega:e} rad/s"),
            rate: *omega,
            field: None,
            periods: 0.0,
            along_reference: false,
        }),
        _ => {}
    }
}

/// The fastest term, if it is suspicious: its period `2π/rate` is shorter
/// than the logging interval (the rows cannot even show it).
pub fn suspicious_term(terms: Vec<FastTerm>, log_interval: f64) -> Option<FastTerm> {
    terms
        .into_iter()
        .filter(|t| t.rate.is_finite() && t.rate * log_interval >= 2.0 * PI)
        .max_by(|a, b| a.rate.total_cmp(&b.rate))
}

/// The refusal of continuous mode with the adaptive integrator: a term
/// with at least one period over the run and
/// `STEPS_PER_PERIOD · periods > max_steps` cannot be resolved within the
/// budget. Returns the first such term's key, value and the rule.
pub fn unresolvable(
    terms: &[FastTerm],
    max_steps: u64,
    t_end: f64,
) -> Option<(String, f64, String)> {
    terms.iter().find_map(|t| {
        let needed = STEPS_PER_PERIOD * t.periods;
        let (key, value) = t.field.clone()?;
        // A fraction of a period needs no resolving of its own.
        if t.periods < 1.0 || needed <= max_steps as f64 {
            return None;
        }
        let along = if t.along_reference {
            " along the reference"
        } else {
            ""
        };
        Some((
            key,
            value,
            format!(
                "{} ({}) goes through {:.3e} periods{along} over t_end = {t_end} s; \
                 resolving each with at least {STEPS_PER_PERIOD} steps needs {needed:.3e} \
                 integrator steps, more than simulation.max_steps = {max_steps}: lower it, \
                 shorten t_end, raise simulation.max_steps, or use mode = \"sampled\" \
                 (fixed work per sample)",
                t.path, t.what, t.periods
            ),
        ))
    })
}
