//! Reference trajectories `y_d(t)` with exact derivatives.
//!
//! The control laws (docs/theory.md) need the desired output together with its
//! first `n` (normal form) or `n + 1` (backstepping with input dynamics)
//! time derivatives. Every reference here returns them in closed form, so no
//! numerical differentiation ever enters a control law.
//!
//! | code name | symbol | meaning |
//! |-----------|--------|---------|
//! | `t` | `t` | time, s |
//! | `out[k]` | `y_d^{(k)}(t)` | `k`-th time derivative of the reference |
//! | `frequency_hz` | `f` | frequency, Hz (`ω = 2πf`) |
//! | `omega` | `ω` | filter corner frequency, rad/s |
//! | `order` | `r` | filter order |
//! | `smoothness` | `r` | number of derivatives that vanish at both ends of a move |
//!
//! All `eval` implementations are allocation-free and accept any
//! `out.len()` (any number of derivatives, including zero).

use crate::error::FieldError;
use crate::rules::{at, finite, non_negative, positive};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// A reference trajectory `y_d(t)` together with its time derivatives.
pub trait Reference: Send + Sync {
    /// Writes `y_d(t), ẏ_d(t), …, y_d^{(m-1)}(t)` into `out` (`m = out.len()`).
    fn eval(&self, t: f64, out: &mut [f64]);
}

/// Largest accepted [`PointToPoint::smoothness`] in a validated spec.
///
/// The polynomial has degree `2r + 1`; beyond this its coefficients exceed
/// the range where `f64` keeps the derivatives accurate.
pub const MAX_SMOOTHNESS: usize = 32;

/// Largest accepted [`FilteredSquare::order`] in a validated spec.
pub const MAX_FILTER_ORDER: usize = 64;

/// Binomial coefficient `C(n, k)` as `f64` (exact while it fits in 53 bits).
fn binom(n: usize, k: usize) -> f64 {
    if k > n {
        return 0.0;
    }
    let k = k.min(n - k);
    let mut c = 1.0;
    for i in 0..k {
        c = c * (n - i) as f64 / (i + 1) as f64;
    }
    c
}

/// Falling factorial `(n)_i = n (n-1) … (n-i+1)`, zero when `i > n`.
fn falling(n: usize, i: usize) -> f64 {
    if i > n {
        return 0.0;
    }
    (0..i).fold(1.0, |acc, j| acc * (n - j) as f64)
}

// ---------------------------------------------------------------------------
// Constant
// ---------------------------------------------------------------------------

/// The constant reference `y_d(t) = value`; all derivatives are zero.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Constant {
    /// The constant value `y_d`.
    pub value: f64,
}

impl Reference for Constant {
    fn eval(&self, _t: f64, out: &mut [f64]) {
        out.fill(0.0);
        if let Some(y) = out.first_mut() {
            *y = self.value;
        }
    }
}

// ---------------------------------------------------------------------------
// Sinusoids
// ---------------------------------------------------------------------------

/// One sinusoidal term `A sin(2π f t + φ)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SineTerm {
    /// Amplitude `A`.
    pub amplitude: f64,
    /// Frequency `f` in Hz.
    pub frequency_hz: f64,
    /// Phase `φ` in rad (default 0).
    #[serde(default)]
    pub phase_rad: f64,
}

/// A sum of sinusoids,
///
/// ```text
/// y_d(t)     = offset + Σ_i A_i sin(ω_i t + φ_i),        ω_i = 2π f_i
/// y_d^(k)(t) =          Σ_i A_i ω_i^k sin(ω_i t + φ_i + kπ/2),   k ≥ 1
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Sinusoids {
    /// Constant offset added to the sum.
    pub offset: f64,
    /// The sinusoidal terms.
    pub terms: Vec<SineTerm>,
}

impl Reference for Sinusoids {
    fn eval(&self, t: f64, out: &mut [f64]) {
        out.fill(0.0);
        if out.is_empty() {
            return;
        }
        out[0] = self.offset;
        for term in &self.terms {
            let w = 2.0 * PI * term.frequency_hz;
            let (s, c) = (w * t + term.phase_rad).sin_cos();
            // sin(θ + kπ/2) cycles through s, c, -s, -c.
            let cycle = [s, c, -s, -c];
            let mut scale = term.amplitude;
            for (k, o) in out.iter_mut().enumerate() {
                *o += scale * cycle[k % 4];
                scale *= w;
            }
        }
    }
}

// ---------------------------------------------------------------------------
// Point to point
// ---------------------------------------------------------------------------

/// A smooth polynomial move from `y0` to `y1`.
///
/// With normalised time `s = (t − t0)/D` (`D = duration`) and `r = smoothness`,
///
/// ```text
/// y_d(t) = y0 + (y1 − y0) p(s),   0 ≤ s ≤ 1
/// p(s)   = Σ_{j=r+1}^{2r+1} C(2r+1, j) s^j (1−s)^{2r+1−j}      (degree 2r+1)
/// p'(s)  = c_r s^r (1−s)^r,        c_r = (2r+1)! / (r!)²
/// ```
///
/// so `p(0) = 0`, `p(1) = 1` and `p^{(k)}(0) = p^{(k)}(1) = 0` for
/// `k = 1…r`; e.g. `r = 2` gives the minimum-jerk quintic `10s³ − 15s⁴ + 6s⁵`.
/// The `k`-th time derivative is `(y1 − y0) p^{(k)}(s) / D^k`, with
/// `p^{(k)}` for `k ≥ 1` evaluated by the Leibniz rule on `s^r (1−s)^r`
/// (a sum of terms of moderate size, better conditioned than monomials).
/// Before `t0` the reference is `y0`, after `t0 + D` it is `y1`. Hence
/// `y_d ∈ C^r`; derivatives of order `r+1 … 2r+1` jump at the two ends and are
/// returned as right limits; higher orders are zero.
///
/// With `return_after = Some(T_w)` the motion is periodic with period
/// `2(D + T_w)`, starting at `t0`: move `y0 → y1` during `[0, D)`, dwell at
/// `y1` during `[D, D + T_w)`, move `y1 → y0` during `[D + T_w, 2D + T_w)`,
/// dwell at `y0` for `T_w`, repeat. Each move uses the same `p`, so the
/// derivatives stay exact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointToPoint {
    /// Start value.
    pub y0: f64,
    /// End value.
    pub y1: f64,
    /// Start time of the (first) move, s.
    pub t0: f64,
    /// Duration `D > 0` of one move, s.
    pub duration: f64,
    /// Number `r` of derivatives that vanish at both ends.
    pub smoothness: usize,
    /// Dwell time `T_w ≥ 0` after which the move is reversed; `None` for a single move.
    pub return_after: Option<f64>,
}

impl PointToPoint {
    /// `p^{(k)}(s)` for `0 ≤ s ≤ 1`.
    fn poly_derivative(r: usize, k: usize, s: f64) -> f64 {
        let n = 2 * r + 1;
        if k == 0 {
            // Incomplete-beta form: all terms positive.
            return (r + 1..=n)
                .map(|j| binom(n, j) * s.powi(j as i32) * (1.0 - s).powi((n - j) as i32))
                .sum();
        }
        if k > n {
            return 0.0;
        }
        // c_r = (2r+1)!/(r!)² = (2r+1) C(2r, r).
        let c = n as f64 * binom(2 * r, r);
        let m = k - 1; // derivative order of s^r (1-s)^r
        let mut sum = 0.0;
        for i in 0..=m {
            let j = m - i;
            if i > r || j > r {
                continue;
            }
            let sign = if j.is_multiple_of(2) { 1.0 } else { -1.0 };
            sum += binom(m, i)
                * falling(r, i)
                * falling(r, j)
                * sign
                * s.powi((r - i) as i32)
                * (1.0 - s).powi((r - j) as i32);
        }
        c * sum
    }

    /// Writes the derivatives of one move `a → b` starting at local time `tau`.
    fn eval_move(&self, a: f64, b: f64, tau: f64, out: &mut [f64]) {
        out.fill(0.0);
        if out.is_empty() {
            return;
        }
        if tau < 0.0 {
            out[0] = a;
            return;
        }
        if tau >= self.duration {
            out[0] = b;
            return;
        }
        let s = tau / self.duration;
        let mut scale = b - a;
        for (k, o) in out.iter_mut().enumerate() {
            *o = scale * Self::poly_derivative(self.smoothness, k, s);
            scale /= self.duration;
        }
        out[0] += a;
    }
}

impl Reference for PointToPoint {
    fn eval(&self, t: f64, out: &mut [f64]) {
        let tau = t - self.t0;
        match self.return_after {
            None => self.eval_move(self.y0, self.y1, tau, out),
            Some(dwell) => {
                if tau < 0.0 {
                    return self.eval_move(self.y0, self.y1, tau, out);
                }
                let half = self.duration + dwell;
                let period = 2.0 * half;
                let phase = (tau - (tau / period).floor() * period).clamp(0.0, period);
                if phase < half {
                    self.eval_move(self.y0, self.y1, phase, out);
                } else {
                    self.eval_move(self.y1, self.y0, phase - half, out);
                }
            }
        }
    }
}

// ---------------------------------------------------------------------------
// Filtered square wave
// ---------------------------------------------------------------------------

/// A square wave passed through the critically damped filter `(ω/(s+ω))^r`.
///
/// The command is `offset + amplitude` on `[kP, kP + P/2)` and
/// `offset − amplitude` on `[kP + P/2, (k+1)P)` for `k ≥ 0` (`P = period`);
/// the filter is at rest at `offset` for `t < 0`. The command is a sum of
/// steps `a_j` at `t_j = j P/2`: `a_0 = A`, `a_j = (−1)^j 2A` for `j ≥ 1`.
/// With `u = ωτ`, `τ = t − t_j`, `E_k(u) = e^{−u} u^k / k!`, the step
/// response and its derivatives are (closed form, valid for `τ ≥ 0`)
///
/// ```text
/// g(τ)     = 1 − Σ_{k=0}^{r−1} E_k(u)
/// g^(d)(τ) = ω^d Σ_{i=0}^{min(d−1, r−1)} C(d−1, i) (−1)^{d−1−i} E_{r−1−i}(u),  d ≥ 1
/// y_d(t)     = offset + Σ_{t_j ≤ t} a_j g(t − t_j)
///            = offset + c(t) − Σ_{t_j ≤ t} a_j Σ_{k<r} E_k(u_j)
/// y_d^(d)(t) = Σ_{t_j ≤ t} a_j g^(d)(t − t_j)
/// ```
///
/// where `c(t) = Σ a_j = ±A` is the current command: settled steps contribute
/// only their constant part, summed analytically. The transients are summed
/// from the most recent step backwards and the sum stops once `u ≥ r` and
/// the bound `2^m Σ_{k<r} E_k(u)` (which dominates every normalised transient
/// term of order `< m` and decreases in `u` for `u ≥ r − 1`) is below
/// `1e-300`; older steps cannot change the `f64` result.
///
/// # Smoothness (what the tests verify)
///
/// `g^(d)(0) = 0` for `d ≤ r − 1` and `g^(r)(0) = ω^r`, so `y_d ∈ C^{r−1}`:
/// `y_d, …, y_d^{(r−1)}` are continuous; `y_d^{(r)}` is bounded and jumps by
/// `a_j ω^r` at each switching instant; orders above `r` are exact between
/// switching instants and returned as right limits at them. A control law of
/// an order-`n` plant that uses `y_d, …, y_d^{(n)}` therefore needs
/// `order ≥ n + 1` (continuous `y_d^{(n)}`, bounded `y_d^{(n+1)}`); continuous
/// derivatives up to `n + 1` need `order ≥ n + 2`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FilteredSquare {
    /// Mean value of the square wave (and the filter's rest value for `t < 0`).
    pub offset: f64,
    /// Half the peak-to-peak height `A` of the square wave.
    pub amplitude: f64,
    /// Period `P > 0` of the square wave, s.
    pub period: f64,
    /// Filter corner frequency `ω > 0`, rad/s.
    pub omega: f64,
    /// Filter order `r ≥ 1`.
    pub order: usize,
}

impl FilteredSquare {
    /// Threshold below which older transients are dropped.
    const NEGLIGIBLE: f64 = 1e-300;
}

impl Reference for FilteredSquare {
    fn eval(&self, t: f64, out: &mut [f64]) {
        out.fill(0.0);
        if out.is_empty() {
            return;
        }
        if t.is_nan() || t < 0.0 {
            out[0] = self.offset;
            return;
        }
        let r = self.order.max(1);
        let m = out.len();
        let half = 0.5 * self.period;
        // Index of the last step at or before t (guard against rounding).
        let mut last = (t / half).floor() as u64;
        while last > 0 && (last as f64) * half > t {
            last -= 1;
        }
        while last < u64::MAX && ((last + 1) as f64) * half <= t {
            last += 1;
        }
        let command = if last.is_multiple_of(2) {
            self.amplitude
        } else {
            -self.amplitude
        };
        out[0] = self.offset + command;
        let bound_scale = 2f64.powi(m as i32);
        let mut j = last;
        loop {
            let tau = t - (j as f64) * half;
            let a = if j == 0 {
                self.amplitude
            } else if j % 2 == 1 {
                -2.0 * self.amplitude
            } else {
                2.0 * self.amplitude
            };
            let u = self.omega * tau.max(0.0);
            let e0 = (-u).exp();
            // Σ_{k<r} E_k(u), E_k by the recurrence E_{k+1} = E_k u/(k+1).
            let mut ek = e0;
            let mut tail = 0.0;
            for k in 0..r {
                tail += ek;
                ek *= u / (k + 1) as f64;
            }
            out[0] -= a * tail;
            let mut wd = self.omega;
            for (d, o) in out.iter_mut().enumerate().skip(1) {
                let imax = (d - 1).min(r - 1);
                // Start at E_{r-1-imax}, then walk up to E_{r-1} (i = imax … 0).
                let k0 = r - 1 - imax;
                let mut e = e0;
                for k in 0..k0 {
                    e *= u / (k + 1) as f64;
                }
                let mut s = 0.0;
                for i in (0..=imax).rev() {
                    let sign = if (d - 1 - i) % 2 == 0 { 1.0 } else { -1.0 };
                    s += binom(d - 1, i) * sign * e;
                    let k = r - 1 - i; // index of e
                    e *= u / (k + 1) as f64;
                }
                *o += a * wd * s;
                wd *= self.omega;
            }
            if j == 0 || (u >= r as f64 && bound_scale * tail < Self::NEGLIGIBLE) {
                break;
            }
            j -= 1;
        }
    }
}

// ---------------------------------------------------------------------------
// Scenario description
// ---------------------------------------------------------------------------

/// A reference as written in a scenario file (`kind = "…"`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
#[non_exhaustive]
pub enum ReferenceSpec {
    /// `y_d = value`; see [`Constant`].
    Constant {
        /// The constant value.
        value: f64,
    },
    /// `y_d = offset + Σ A sin(2π f t + φ)`; see [`Sinusoids`].
    Sinusoids {
        /// Constant offset (default 0).
        #[serde(default)]
        offset: f64,
        /// At least one term.
        terms: Vec<SineTerm>,
    },
    /// Smooth polynomial move; see [`PointToPoint`].
    PointToPoint {
        /// Start value.
        y0: f64,
        /// End value.
        y1: f64,
        /// Start time (default 0), s.
        #[serde(default)]
        t0: f64,
        /// Duration of one move, `> 0`, s.
        duration: f64,
        /// Number of derivatives vanishing at both ends, `≤ MAX_SMOOTHNESS`.
        smoothness: usize,
        /// Dwell time before moving back (periodic); absent for a single move.
        #[serde(default)]
        return_after: Option<f64>,
    },
    /// Square wave through `(ω/(s+ω))^order`; see [`FilteredSquare`].
    FilteredSquare {
        /// Mean value (default 0).
        #[serde(default)]
        offset: f64,
        /// Half the peak-to-peak height.
        amplitude: f64,
        /// Period `> 0`, s.
        period: f64,
        /// Corner frequency `> 0`, rad/s.
        omega: f64,
        /// Filter order, `1 ≤ order ≤ MAX_FILTER_ORDER`.
        order: usize,
    },
}

impl ReferenceSpec {
    /// Checks every field; `path` is the dotted path of this reference in the
    /// scenario (e.g. `reference`), and the error names `{path}.{field}`.
    pub fn validate(&self, path: &str) -> Result<(), FieldError> {
        match self {
            Self::Constant { value } => finite(&at(path, "value"), *value),
            Self::Sinusoids { offset, terms } => {
                finite(&at(path, "offset"), *offset)?;
                if terms.is_empty() {
                    return Err(FieldError::new(
                        format!("{path}.terms"),
                        "[]",
                        "must contain at least one term",
                    ));
                }
                for (i, term) in terms.iter().enumerate() {
                    let p = format!("{path}.terms[{i}]");
                    finite(&at(&p, "amplitude"), term.amplitude)?;
                    non_negative(&at(&p, "frequency_hz"), term.frequency_hz)?;
                    finite(&at(&p, "phase_rad"), term.phase_rad)?;
                }
                Ok(())
            }
            Self::PointToPoint {
                y0,
                y1,
                t0,
                duration,
                smoothness,
                return_after,
            } => {
                finite(&at(path, "y0"), *y0)?;
                finite(&at(path, "y1"), *y1)?;
                finite(&at(path, "t0"), *t0)?;
                positive(&at(path, "duration"), *duration)?;
                if *smoothness > MAX_SMOOTHNESS {
                    return Err(FieldError::new(
                        format!("{path}.smoothness"),
                        smoothness,
                        format!("must be <= {MAX_SMOOTHNESS}"),
                    ));
                }
                if let Some(dwell) = return_after {
                    non_negative(&at(path, "return_after"), *dwell)?;
                }
                Ok(())
            }
            Self::FilteredSquare {
                offset,
                amplitude,
                period,
                omega,
                order,
            } => {
                finite(&at(path, "offset"), *offset)?;
                finite(&at(path, "amplitude"), *amplitude)?;
                positive(&at(path, "period"), *period)?;
                positive(&at(path, "omega"), *omega)?;
                // An evaluation sums the switchings whose transients are still
                // alive (about 700/ω s back): a period far below 1/ω would make
                // that sum huge (and such a square wave is filtered to its mean).
                if period * omega < 1.0 {
                    return Err(FieldError::new(
                        format!("{path}.period"),
                        period,
                        format!("must be >= 1/omega = {} (period · omega >= 1)", 1.0 / omega),
                    ));
                }
                if !(1..=MAX_FILTER_ORDER).contains(order) {
                    return Err(FieldError::new(
                        format!("{path}.order"),
                        order,
                        format!("must lie in [1, {MAX_FILTER_ORDER}]"),
                    ));
                }
                Ok(())
            }
        }
    }

    /// Builds the evaluator. Call [`validate`](Self::validate) first: an
    /// invalid spec builds, but its values are meaningless (e.g. NaN).
    pub fn build(&self) -> Box<dyn Reference> {
        match self {
            Self::Constant { value } => Box::new(Constant { value: *value }),
            Self::Sinusoids { offset, terms } => Box::new(Sinusoids {
                offset: *offset,
                terms: terms.clone(),
            }),
            Self::PointToPoint {
                y0,
                y1,
                t0,
                duration,
                smoothness,
                return_after,
            } => Box::new(PointToPoint {
                y0: *y0,
                y1: *y1,
                t0: *t0,
                duration: *duration,
                smoothness: *smoothness,
                return_after: *return_after,
            }),
            Self::FilteredSquare {
                offset,
                amplitude,
                period,
                omega,
                order,
            } => Box::new(FilteredSquare {
                offset: *offset,
                amplitude: *amplitude,
                period: *period,
                omega: *omega,
                order: *order,
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    const MAXD: usize = 8;

    /// Central difference of out[k] gives out[k+1]; checks orders 0..=5.
    fn check_fd(r: &dyn Reference, ts: &[f64], h: f64, rel: f64) {
        let mut lo = [0.0; MAXD];
        let mut hi = [0.0; MAXD];
        let mut mid = [0.0; MAXD];
        for &t in ts {
            r.eval(t, &mut mid);
            r.eval(t - h, &mut lo);
            r.eval(t + h, &mut hi);
            for k in 0..=5 {
                let fd = (hi[k] - lo[k]) / (2.0 * h);
                let scale = 1.0 + mid[k + 1].abs() + mid[k].abs();
                assert!(
                    (fd - mid[k + 1]).abs() <= rel * scale,
                    "t={t} k={k}: fd={fd} exact={}",
                    mid[k + 1]
                );
            }
        }
    }

    #[test]
    fn sinusoids_match_finite_differences() {
        let r = Sinusoids {
            offset: 0.3,
            terms: vec![
                SineTerm {
                    amplitude: 1.0,
                    frequency_hz: 0.5,
                    phase_rad: 0.2,
                },
                SineTerm {
                    amplitude: -0.4,
                    frequency_hz: 1.3,
                    phase_rad: -1.0,
                },
            ],
        };
        check_fd(&r, &[0.0, 0.37, 1.9, 4.2], 1e-5, 1e-6);
        let mut out = [0.0; 3];
        r.eval(0.0, &mut out);
        // y(0) = 0.3 + sin(0.2) − 0.4 sin(−1).
        assert_relative_eq!(
            out[0],
            0.3 + 0.2f64.sin() - 0.4 * (-1.0f64).sin(),
            epsilon = 1e-15
        );
    }

    #[test]
    fn quintic_by_hand() {
        let r = PointToPoint {
            y0: 1.0,
            y1: 3.0,
            t0: 1.0,
            duration: 2.0,
            smoothness: 2,
            return_after: None,
        };
        let mut out = [0.0; 7];
        // t = 2 → s = 0.5: p = 10/8 − 15/16 + 6/32 = 0.5, y = 1 + 2·0.5 = 2.
        // p'(s) = 30s² − 60s³ + 30s⁴ = 30/4 − 60/8 + 30/16 = 1.875;
        // ẏ = 2 · 1.875 / 2 = 1.875.
        // p''(s) = 60s − 180s² + 120s³ = 30 − 45 + 15 = 0 → ÿ = 0.
        // p'''(s) = 60 − 360s + 360s² = 60 − 180 + 90 = −30 → y⁽³⁾ = 2·(−30)/8 = −7.5.
        // p⁽⁴⁾ = −360 + 720 s = 0; p⁽⁵⁾ = 720 → y⁽⁵⁾ = 2·720/32 = 45; p⁽⁶⁾ = 0.
        r.eval(2.0, &mut out);
        let expect = [2.0, 1.875, 0.0, -7.5, 0.0, 45.0, 0.0];
        for (o, e) in out.iter().zip(expect) {
            assert_relative_eq!(*o, e, epsilon = 1e-12);
        }
        // s = 0.25: p = 10/64 − 15/256 + 6/1024 = 0.103515625.
        r.eval(1.5, &mut out);
        assert_relative_eq!(out[0], 1.0 + 2.0 * 0.103515625, epsilon = 1e-14);
        r.eval(0.0, &mut out);
        assert_eq!(out, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
        r.eval(10.0, &mut out);
        assert_eq!(out, [3.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    }

    #[test]
    fn point_to_point_boundary_derivatives_vanish() {
        for r in 0..=8 {
            for k in 1..=r {
                assert!(PointToPoint::poly_derivative(r, k, 0.0).abs() < 1e-9);
                assert!(
                    PointToPoint::poly_derivative(r, k, 1.0).abs() < 1e-6 * binom(2 * r + 1, r)
                );
            }
            assert_relative_eq!(
                PointToPoint::poly_derivative(r, 0, 1.0),
                1.0,
                epsilon = 1e-12
            );
            // Symmetry p(s) + p(1−s) = 1.
            assert_relative_eq!(
                PointToPoint::poly_derivative(r, 0, 0.3) + PointToPoint::poly_derivative(r, 0, 0.7),
                1.0,
                epsilon = 1e-12
            );
        }
    }

    #[test]
    fn point_to_point_matches_finite_differences() {
        for smoothness in [2, 4, 7] {
            let r = PointToPoint {
                y0: -1.0,
                y1: 2.0,
                t0: 0.5,
                duration: 1.5,
                smoothness,
                return_after: Some(0.7),
            };
            // Interior points of both moves and of the dwells (second and third period too).
            let ts = [0.6, 1.1, 1.9, 2.5, 3.1, 4.0, 5.2, 7.35, 9.55];
            check_fd(&r, &ts, 1e-5, 1e-5);
        }
    }

    #[test]
    fn point_to_point_return_is_periodic_and_continuous() {
        let r = PointToPoint {
            y0: 0.0,
            y1: 1.0,
            t0: 0.0,
            duration: 1.0,
            smoothness: 3,
            return_after: Some(0.5),
        };
        let period = 3.0;
        let mut a = [0.0; 4];
        let mut b = [0.0; 4];
        for t in [0.2, 1.2, 1.7, 2.3] {
            r.eval(t, &mut a);
            r.eval(t + 2.0 * period, &mut b);
            for k in 0..4 {
                assert_relative_eq!(a[k], b[k], epsilon = 1e-9);
            }
        }
        // Derivatives 0..=3 continuous at the switching instants.
        for ts in [1.0, 1.5, 2.5, 3.0] {
            r.eval(ts - 1e-9, &mut a);
            r.eval(ts + 1e-9, &mut b);
            for k in 0..4 {
                assert!((a[k] - b[k]).abs() < 1e-6, "t={ts} k={k}");
            }
        }
    }

    fn fsq(order: usize) -> FilteredSquare {
        FilteredSquare {
            offset: 0.5,
            amplitude: 1.2,
            period: 2.0,
            omega: 6.0,
            order,
        }
    }

    #[test]
    fn filtered_square_matches_finite_differences() {
        for order in [1, 3, 6, 8] {
            let r = fsq(order);
            // Avoid the switching instants (multiples of 1.0) by more than h.
            let ts = [0.05, 0.4, 0.99, 1.01, 1.6, 2.3, 7.77, 40.5];
            check_fd(&r, &ts, 1e-6, 2e-5);
        }
    }

    /// Integrates the chain ẋ_1 = ω(c(t) − x_1), ẋ_i = ω(x_{i−1} − x_i) with RK4.
    fn simulate_filter(f: &FilteredSquare, t_end: f64, h: f64) -> Vec<f64> {
        let r = f.order;
        let half = f.period / 2.0;
        let command = |t: f64| {
            if ((t / half).floor() as i64) % 2 == 0 {
                f.offset + f.amplitude
            } else {
                f.offset - f.amplitude
            }
        };
        let rhs = |t: f64, x: &[f64], dx: &mut [f64], c: f64| {
            let _ = t;
            dx[0] = f.omega * (c - x[0]);
            for i in 1..r {
                dx[i] = f.omega * (x[i - 1] - x[i]);
            }
        };
        let mut x = vec![f.offset; r];
        let n = (t_end / h).round() as usize;
        let (mut k1, mut k2, mut k3, mut k4, mut tmp) = (
            vec![0.0; r],
            vec![0.0; r],
            vec![0.0; r],
            vec![0.0; r],
            vec![0.0; r],
        );
        for i in 0..n {
            let t = i as f64 * h;
            // Steps are aligned with the switching instants; hold the command of this interval.
            let c = command(t + 0.5 * h);
            rhs(t, &x, &mut k1, c);
            for j in 0..r {
                tmp[j] = x[j] + 0.5 * h * k1[j];
            }
            rhs(t, &tmp, &mut k2, c);
            for j in 0..r {
                tmp[j] = x[j] + 0.5 * h * k2[j];
            }
            rhs(t, &tmp, &mut k3, c);
            for j in 0..r {
                tmp[j] = x[j] + h * k3[j];
            }
            rhs(t, &tmp, &mut k4, c);
            for j in 0..r {
                x[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
            }
        }
        x
    }

    #[test]
    fn filtered_square_closed_form_matches_ode() {
        for order in [1, 2, 4, 7] {
            let f = fsq(order);
            for t_end in [0.5, 1.0, 1.75, 3.3, 6.0] {
                let x = simulate_filter(&f, t_end, 1e-3);
                let mut out = [0.0; 1];
                f.eval(t_end, &mut out);
                assert!(
                    (x[order - 1] - out[0]).abs() < 1e-9,
                    "order {order} t {t_end}: ode {} closed {}",
                    x[order - 1],
                    out[0]
                );
            }
        }
    }

    #[test]
    fn filtered_square_continuity_up_to_order_minus_one() {
        let f = fsq(4);
        let mut a = [0.0; 6];
        let mut b = [0.0; 6];
        for ts in [0.0, 1.0, 2.0, 5.0] {
            f.eval(ts - 1e-10, &mut a);
            f.eval(ts, &mut b);
            for k in 0..4 {
                assert!(
                    (a[k] - b[k]).abs() < 1e-5 * 6f64.powi(k as i32),
                    "t={ts} k={k}"
                );
            }
            // The r-th derivative jumps by a_j ω^r.
            let aj = if ts == 0.0 {
                1.2
            } else if (ts as i64) % 2 == 1 {
                -2.4
            } else {
                2.4
            };
            assert_relative_eq!(b[4] - a[4], aj * 6f64.powi(4), max_relative = 1e-6);
        }
        // At rest before t = 0.
        f.eval(-1.0, &mut a);
        assert_eq!(a, [0.5, 0.0, 0.0, 0.0, 0.0, 0.0]);
    }

    #[test]
    fn filtered_square_long_horizon_is_periodic() {
        let f = fsq(5);
        let mut a = [0.0; 6];
        let mut b = [0.0; 6];
        f.eval(20.3, &mut a);
        f.eval(2000.3, &mut b);
        for k in 0..6 {
            assert_relative_eq!(a[k], b[k], epsilon = 1e-9 * 6f64.powi(k as i32));
        }
    }

    #[test]
    fn constant_reference() {
        let r = ReferenceSpec::Constant { value: 2.5 }.build();
        let mut out = [1.0; 4];
        r.eval(3.0, &mut out);
        assert_eq!(out, [2.5, 0.0, 0.0, 0.0]);
        r.eval(3.0, &mut []);
    }

    #[test]
    fn spec_parses_and_rejects_unknown_fields() {
        let spec: ReferenceSpec = serde_json::from_str(
            r#"{"kind":"filtered_square","amplitude":1,"period":2,"omega":5,"order":4}"#,
        )
        .unwrap();
        spec.validate("reference").unwrap();
        let bad = serde_json::from_str::<ReferenceSpec>(
            r#"{"kind":"constant","value":1,"colour":"red"}"#,
        );
        assert!(bad.is_err());
        let p2p: ReferenceSpec = serde_json::from_str(
            r#"{"kind":"point_to_point","y0":0,"y1":1,"duration":1,"smoothness":2}"#,
        )
        .unwrap();
        assert!(
            matches!(p2p, ReferenceSpec::PointToPoint { return_after: None, t0, .. } if t0 == 0.0)
        );
        let sines: ReferenceSpec = serde_json::from_str(
            r#"{"kind":"sinusoids","terms":[{"amplitude":1,"frequency_hz":0.5}]}"#,
        )
        .unwrap();
        sines.validate("reference").unwrap();
    }

    #[test]
    fn validation_names_the_field() {
        let e = ReferenceSpec::FilteredSquare {
            offset: 0.0,
            amplitude: 1.0,
            period: 1.0,
            omega: -2.0,
            order: 3,
        }
        .validate("reference")
        .unwrap_err();
        assert_eq!(e.path, "reference.omega");
        assert_eq!(e.value, "-2");
        let e = ReferenceSpec::FilteredSquare {
            offset: 0.0,
            amplitude: 1.0,
            period: 1.0,
            omega: 2.0,
            order: 0,
        }
        .validate("reference")
        .unwrap_err();
        assert_eq!(e.path, "reference.order");
        let e = ReferenceSpec::Sinusoids {
            offset: 0.0,
            terms: vec![],
        }
        .validate("ref")
        .unwrap_err();
        assert_eq!(e.path, "ref.terms");
        let e = ReferenceSpec::Sinusoids {
            offset: 0.0,
            terms: vec![SineTerm {
                amplitude: 1.0,
                frequency_hz: f64::NAN,
                phase_rad: 0.0,
            }],
        }
        .validate("ref")
        .unwrap_err();
        assert_eq!(e.path, "ref.terms[0].frequency_hz");
        let e = ReferenceSpec::PointToPoint {
            y0: 0.0,
            y1: 1.0,
            t0: 0.0,
            duration: 0.0,
            smoothness: 2,
            return_after: None,
        }
        .validate("reference")
        .unwrap_err();
        assert_eq!(e.path, "reference.duration");
        assert!(e.to_string().starts_with("reference.duration = 0: "));
        let e = ReferenceSpec::PointToPoint {
            y0: 0.0,
            y1: 1.0,
            t0: 0.0,
            duration: 1.0,
            smoothness: 2,
            return_after: Some(-1.0),
        }
        .validate("reference")
        .unwrap_err();
        assert_eq!(e.path, "reference.return_after");
        let e = ReferenceSpec::Constant {
            value: f64::INFINITY,
        }
        .validate("r")
        .unwrap_err();
        assert_eq!(e.path, "r.value");
    }
}
