//! The constants a scenario vouches for, checked against the truth the
//! simulator knows (docs/theory.md §9): the record every plant kind fills.
//!
//! A guarantee rests on bounds the user states and the controller trusts
//! (the δ of assumption A1, a given robust gain, a constant δ_φ, the ζ of
//! (R8), …). The simulator knows the true θ, disturbance and state, so at
//! every evaluation point (every accepted integrator step, every sample) a
//! kind computes the quantity each constant must bound and keeps the worst
//! ratio `actual / vouched` ([`ratio`]): the constant held along the run when
//! that ratio stayed ≤ 1 ([`held`]). Where the quantity depends only on the
//! reference it is also checked before the run ([`BeforeRun`]).

use serde::Serialize;

/// Ratios up to `1 + HELD_SLACK` count as held (rounding of equal sides).
const HELD_SLACK: f64 = 1e-9;

/// One vouched constant, checked (`summary.json` `vouched`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VouchedCheck {
    /// The scenario key (TOML path), e.g. `controller.h_given`.
    pub name: String,
    /// The vouched value(s).
    pub value: Vec<f64>,
    /// What it must bound, with the equation.
    pub rule: &'static str,
    /// The largest `actual / vouched` along the run (NaN if the run had no
    /// evaluation point; `inf` when a zero bound met a non-zero quantity).
    pub worst_ratio: f64,
    /// When the worst ratio occurred, s.
    pub at_t: f64,
    /// `worst_ratio ≤ 1`.
    pub held: bool,
    /// The check before the run, where the quantity is known from the
    /// reference alone.
    pub before_run: Option<BeforeRun>,
    /// `true` when the constant was estimated by dcarc at design time (the ζ of
    /// (R8) with `zeta = "estimate"`) rather than given by the user: it is
    /// checked against the truth the same way, but nobody vouched for it.
    pub estimated: bool,
}

/// A check made before the run, from the reference and the parameter box.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BeforeRun {
    /// What was evaluated.
    pub rule: &'static str,
    /// The largest `required / vouched` over the reference's time grid.
    pub worst_ratio: f64,
    /// When, s.
    pub at_t: f64,
    /// `worst_ratio ≤ 1`.
    pub held: bool,
}

/// `actual / bound`, with `0/0 = 0` and a zero bound under a non-zero quantity `inf`.
pub(crate) fn ratio(actual: f64, bound: f64) -> f64 {
    if actual == 0.0 {
        0.0
    } else if bound > 0.0 {
        actual / bound
    } else if actual.is_nan() || bound.is_nan() {
        f64::NAN
    } else {
        f64::INFINITY
    }
}

/// A worst ratio within rounding of 1 or below: the constant held.
pub(crate) fn held(r: f64) -> bool {
    r <= 1.0 + HELD_SLACK
}
