//! Smooth polynomial moves between two values, once or back and forth.

use super::binomial::{binom, falling};
use super::trajectory::Reference;

/// Largest accepted [`PointToPoint::smoothness`] in a validated spec.
///
/// The polynomial has degree `2r + 1`; beyond this its coefficients exceed
/// the range where `f64` keeps the derivatives accurate.
pub const MAX_SMOOTHNESS: usize = 32;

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
    pub(super) fn poly_derivative(r: usize, k: usize, s: f64) -> f64 {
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
