//! The true plant of a single-input run.

use super::regressor::{Catalogue, TermSpec};
use crate::noise::Disturbance;

/// The true plant `x⁽ⁿ⁾ = φ(x)ᵀθ + Δ(x,t) + u` in normal form (22),
/// optionally with first-order input dynamics (43).
#[derive(Debug, Clone)]
pub struct Plant {
    regressor: Catalogue,
    theta: Vec<f64>,
    disturbance: Disturbance,
    phi: Vec<f64>,
    input: Option<InputLayer>,
}

/// The true input layer (43): `u̇ = φ_u(x,u)ᵀθ + Δ_u(x,t) + v`.
#[derive(Debug, Clone)]
struct InputLayer {
    terms: Vec<TermSpec>,
    disturbance: Disturbance,
}

impl Plant {
    /// Builds the plant from its regressor, true θ and Δ.
    pub fn new(regressor: Catalogue, theta: Vec<f64>, disturbance: Disturbance) -> Self {
        let p = theta.len();
        Self {
            regressor,
            theta,
            disturbance,
            phi: vec![0.0; p],
            input: None,
        }
    }

    /// Adds the input dynamics (43): the plant state becomes `[x | u]` and
    /// the input of [`Plant::state_derivative`] is `v`.
    pub fn with_input_dynamics(mut self, terms: Vec<TermSpec>, disturbance: Disturbance) -> Self {
        self.input = Some(InputLayer { terms, disturbance });
        self
    }

    /// `true` when the plant has input dynamics (state `[x | u]`).
    pub fn has_input_dynamics(&self) -> bool {
        self.input.is_some()
    }

    /// The derivative of the whole plant state `s` under the input `w`:
    /// `s = x`, `w = u` for (22); `s = [x | u]`, `w = v` with input dynamics (43).
    #[inline]
    pub fn state_derivative(&mut self, t: f64, s: &[f64], w: f64, ds: &mut [f64]) {
        let Some(inp) = &self.input else {
            return self.derivative(t, s, w, ds);
        };
        let n = s.len() - 1;
        let (x, u) = (&s[..n], s[n]);
        let mut u_dot = w + inp.disturbance.eval(t, x);
        for (term, th) in inp.terms.iter().zip(&self.theta) {
            u_dot += term.eval_xu(x, u) * th;
        }
        self.derivative(t, x, u, &mut ds[..n]);
        ds[n] = u_dot;
    }

    /// Order n.
    pub fn order(&self) -> usize {
        self.regressor.max_state_index().max(1)
    }

    /// True parameters θ.
    pub fn theta(&self) -> &[f64] {
        &self.theta
    }

    /// The true uncertain nonlinearity `Δ(x, t)` of (1)/(22).
    pub fn disturbance(&self, t: f64, x: &[f64]) -> f64 {
        self.disturbance.eval(t, x)
    }

    /// The true regressor `φ(x)` into `phi` (p entries).
    pub fn regressor(&self, x: &[f64], phi: &mut [f64]) {
        self.regressor.eval(x, phi);
    }

    /// The input layer's true `Δ_u(x, t)` of (43) (0 without input dynamics).
    pub fn input_disturbance(&self, t: f64, x: &[f64]) -> f64 {
        self.input
            .as_ref()
            .map_or(0.0, |i| i.disturbance.eval(t, x))
    }

    /// The input layer's regressor `φ_u(x, u)` into `phi` (zeros without
    /// input dynamics).
    pub fn input_regressor(&self, x: &[f64], u: f64, phi: &mut [f64]) {
        phi.fill(0.0);
        if let Some(inp) = &self.input {
            for (p, term) in phi.iter_mut().zip(&inp.terms) {
                *p = term.eval_xu(x, u);
            }
        }
    }

    /// `x⁽ⁿ⁾ = φ(x)ᵀθ + Δ(x,t) + u`.
    #[inline]
    pub fn highest_derivative(&mut self, t: f64, x: &[f64], u: f64) -> f64 {
        self.regressor.eval(x, &mut self.phi);
        let mut acc = u + self.disturbance.eval(t, x);
        for (p, th) in self.phi.iter().zip(&self.theta) {
            acc += p * th;
        }
        acc
    }

    /// `dx = [x_2, …, x_n, x⁽ⁿ⁾]`.
    #[inline]
    pub fn derivative(&mut self, t: f64, x: &[f64], u: f64, dx: &mut [f64]) {
        let n = x.len();
        dx[..n - 1].copy_from_slice(&x[1..n]);
        dx[n - 1] = self.highest_derivative(t, x, u);
    }
}
