//! A square wave through a critically damped filter, in closed form.

use super::binomial::binom;
use super::trajectory::Reference;

/// Largest accepted [`FilteredSquare::order`] in a validated spec.
pub const MAX_FILTER_ORDER: usize = 64;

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
