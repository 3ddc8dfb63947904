//! The classical fixed-step fourth-order Runge–Kutta method.

use super::system::OdeSystem;

/// Classical Runge–Kutta method of order 4 with a fixed step `h`:
///
/// ```text
/// k1 = f(t, x)
/// k2 = f(t + h/2, x + h/2 k1)
/// k3 = f(t + h/2, x + h/2 k2)
/// k4 = f(t + h,   x + h k3)
/// x ← x + h/6 (k1 + 2 k2 + 2 k3 + k4)
/// ```
///
/// Exactly 4 evaluations of `f` per step; the local error is `O(h⁵)`, the
/// global error `O(h⁴)`.
#[derive(Debug, Clone)]
pub struct Rk4 {
    k1: Vec<f64>,
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    tmp: Vec<f64>,
    rhs_evals: u64,
}

impl Rk4 {
    /// Allocates the work space for states of dimension `dim`.
    pub fn new(dim: usize) -> Self {
        Self {
            k1: vec![0.0; dim],
            k2: vec![0.0; dim],
            k3: vec![0.0; dim],
            k4: vec![0.0; dim],
            tmp: vec![0.0; dim],
            rhs_evals: 0,
        }
    }

    /// State dimension this integrator was built for.
    pub fn dim(&self) -> usize {
        self.tmp.len()
    }

    /// Number of evaluations of `f` since construction (4 per [`step`](Self::step)).
    pub fn rhs_evals(&self) -> u64 {
        self.rhs_evals
    }

    /// Advances `x` from `t` to `t + h` by one RK4 step, then calls
    /// `sys.post_step(t + h, x)`.
    ///
    /// # Panics
    /// If `x.len() != self.dim()`.
    pub fn step(&mut self, sys: &mut impl OdeSystem, t: f64, x: &mut [f64], h: f64) {
        assert_eq!(x.len(), self.dim(), "Rk4::step: state dimension mismatch");
        let half = 0.5 * h;
        sys.rhs(t, x, &mut self.k1);
        for ((y, xi), k) in self.tmp.iter_mut().zip(x.iter()).zip(&self.k1) {
            *y = xi + half * k;
        }
        sys.rhs(t + half, &self.tmp, &mut self.k2);
        for ((y, xi), k) in self.tmp.iter_mut().zip(x.iter()).zip(&self.k2) {
            *y = xi + half * k;
        }
        sys.rhs(t + half, &self.tmp, &mut self.k3);
        for ((y, xi), k) in self.tmp.iter_mut().zip(x.iter()).zip(&self.k3) {
            *y = xi + h * k;
        }
        sys.rhs(t + h, &self.tmp, &mut self.k4);
        self.rhs_evals += 4;
        let sixth = h / 6.0;
        for (i, xi) in x.iter_mut().enumerate() {
            *xi += sixth * (self.k1[i] + 2.0 * self.k2[i] + 2.0 * self.k3[i] + self.k4[i]);
        }
        sys.post_step(t + h, x);
    }

    /// Advances from `*t` to `t_end` in `n = max(1, ⌈(t_end − t)/h_max⌉)`
    /// equal steps (so `t_end` is hit exactly) and sets `*t = t_end`.
    /// Does nothing if `t_end == *t`. The ceiling forgives a relative
    /// rounding excess of `1e-9` in the ratio, so that a span of
    /// `10 · h_max` up to rounding (e.g. `0.001 / 0.0001 = 10.000000000000002`)
    /// takes exactly 10 steps: the step counts computed up front
    /// (`simulation.max_steps`) are exact.
    ///
    /// # Panics
    /// If `x.len() != self.dim()` or `h_max` is not positive.
    pub fn integrate_to(
        &mut self,
        sys: &mut impl OdeSystem,
        t: &mut f64,
        x: &mut [f64],
        t_end: f64,
        h_max: f64,
    ) {
        assert!(h_max > 0.0, "Rk4::integrate_to: h_max must be > 0");
        let span = t_end - *t;
        if span == 0.0 {
            return;
        }
        let ratio = span.abs() / h_max;
        let n = ((ratio - 1e-9 * ratio).ceil() as u64).max(1);
        let h = span / n as f64;
        let t0 = *t;
        for i in 0..n {
            self.step(sys, t0 + i as f64 * h, x, h);
        }
        *t = t_end;
    }
}
