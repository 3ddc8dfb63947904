//! The built-in regressor catalogue: φ(x) assembled from named terms, usable
//! by the plant (with the true θ) and by the controller (as its [`Model`]).
//!
//! Terms (state indices are 1-based, as in the paper's `x_1 … x_n`):
//!
//! | `kind`          | term φ_i(x)        | fields            |
//! |-----------------|--------------------|-------------------|
//! | `constant`      | 1                  |                   |
//! | `power`         | x_j^k              | `x = j`, `k ≥ 0`  |
//! | `signed_square` | x_j·|x_j|          | `x = j`           |
//! | `sin`           | sin(ω x_j)         | `x = j`, `omega`  |
//! | `cos`           | cos(ω x_j)         | `x = j`, `omega`  |
//! | `tanh`          | tanh(x_j / c)      | `x = j`, `c > 0`  |
//! | `product`       | Π factors          | `factors = [...]` |
//!
//! Evaluation is generic over the scalar, so the same catalogue runs in
//! `f32`, `f64` and dual numbers (for exact derivatives).

use crate::error::FieldError;
use dcarc::scalar::{c, Real};
use dcarc::Model;
use serde::{Deserialize, Serialize};

fn one() -> usize {
    1
}

/// One regressor term as written in a scenario file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum TermSpec {
    /// φ_i = 1. (An empty struct variant, so that unknown keys are refused.)
    Constant {},
    /// φ_i = x_j^k.
    Power {
        /// State index j (1-based).
        #[serde(default = "one")]
        x: usize,
        /// Exponent k ≥ 0.
        k: u32,
    },
    /// φ_i = x_j |x_j| (e.g. quadratic drag).
    SignedSquare {
        /// State index j (1-based).
        #[serde(default = "one")]
        x: usize,
    },
    /// φ_i = sin(ω x_j).
    Sin {
        /// State index j (1-based).
        #[serde(default = "one")]
        x: usize,
        /// ω (finite, ≠ 0).
        omega: f64,
    },
    /// φ_i = cos(ω x_j).
    Cos {
        /// State index j (1-based).
        #[serde(default = "one")]
        x: usize,
        /// ω (finite, ≠ 0).
        omega: f64,
    },
    /// φ_i = tanh(x_j / c) (a smooth Coulomb-friction-like term).
    Tanh {
        /// State index j (1-based).
        #[serde(default = "one")]
        x: usize,
        /// c > 0.
        c: f64,
    },
    /// φ_i = product of the factors.
    Product {
        /// The factors (at least one).
        factors: Vec<TermSpec>,
    },
}

impl TermSpec {
    /// Checks the term against a state of dimension `n`; `path` names it in errors.
    pub fn validate(&self, path: &str, n: usize) -> Result<(), FieldError> {
        let check_x = |x: usize| {
            if x == 0 || x > n {
                Err(FieldError::new(
                    format!("{path}.x"),
                    x,
                    format!("state index must be in 1..={n} (1-based, the plant order is {n})"),
                ))
            } else {
                Ok(())
            }
        };
        match self {
            TermSpec::Constant {} => Ok(()),
            TermSpec::Power { x, k } => {
                check_x(*x)?;
                if *k > 16 {
                    return Err(FieldError::new(
                        format!("{path}.k"),
                        k,
                        "exponent must be in 0..=16",
                    ));
                }
                Ok(())
            }
            TermSpec::SignedSquare { x } => check_x(*x),
            TermSpec::Sin { x, omega } | TermSpec::Cos { x, omega } => {
                check_x(*x)?;
                if !omega.is_finite() || *omega == 0.0 {
                    return Err(FieldError::new(
                        format!("{path}.omega"),
                        omega,
                        "must be finite and non-zero",
                    ));
                }
                Ok(())
            }
            TermSpec::Tanh { x, c } => {
                check_x(*x)?;
                if !c.is_finite() || *c <= 0.0 {
                    return Err(FieldError::new(
                        format!("{path}.c"),
                        c,
                        "must be finite and > 0",
                    ));
                }
                Ok(())
            }
            TermSpec::Product { factors } => {
                if factors.is_empty() {
                    return Err(FieldError::new(
                        format!("{path}.factors"),
                        "[]",
                        "a product needs at least one factor",
                    ));
                }
                for (i, f) in factors.iter().enumerate() {
                    f.validate(&format!("{path}.factors[{i}]"), n)?;
                }
                Ok(())
            }
        }
    }

    /// Evaluates the term at state `x`.
    pub fn eval<T: Real>(&self, x: &[T]) -> T {
        match self {
            TermSpec::Constant {} => T::one(),
            TermSpec::Power { x: j, k } => x[j - 1].powi(*k as i32),
            TermSpec::SignedSquare { x: j } => x[j - 1] * x[j - 1].abs(),
            TermSpec::Sin { x: j, omega } => (c::<T>(*omega) * x[j - 1]).sin(),
            TermSpec::Cos { x: j, omega } => (c::<T>(*omega) * x[j - 1]).cos(),
            TermSpec::Tanh { x: j, c: cc } => (x[j - 1] / c::<T>(*cc)).tanh(),
            TermSpec::Product { factors } => {
                factors.iter().fold(T::one(), |acc, f| acc * f.eval(x))
            }
        }
    }

    /// Human-readable formula, e.g. `sin(2 x1)`.
    pub fn formula(&self) -> String {
        match self {
            TermSpec::Constant {} => "1".into(),
            TermSpec::Power { x, k } => format!("x{x}^{k}"),
            TermSpec::SignedSquare { x } => format!("x{x}|x{x}|"),
            TermSpec::Sin { x, omega } => format!("sin({omega} x{x})"),
            TermSpec::Cos { x, omega } => format!("cos({omega} x{x})"),
            TermSpec::Tanh { x, c } => format!("tanh(x{x}/{c})"),
            TermSpec::Product { factors } => factors
                .iter()
                .map(|f| f.formula())
                .collect::<Vec<_>>()
                .join("*"),
        }
    }

    /// Closed-form bounds over a box region of the state in which
    /// `|x_i| ≤ m[i]` (0-based `m`): returns `(sup |φ_i|, sup |∂φ_i/∂x_j|)` for
    /// the 1-based state index `j`. Used by the catalogue bounds on δ_φ
    /// (spec §3 option 3, and (23) for the normal form). Allocation-free, so
    /// it may run inside a controller step.
    pub fn region_bounds(&self, m: &[f64], j: usize) -> (f64, f64) {
        let mx = |x: usize| m[x - 1];
        let d = |x: usize| if x == j { 1.0 } else { 0.0 };
        match self {
            TermSpec::Constant {} => (1.0, 0.0),
            TermSpec::Power { x, k } => {
                let k = *k as i32;
                let lip = if k == 0 {
                    0.0
                } else {
                    k as f64 * mx(*x).powi(k - 1)
                };
                (mx(*x).powi(k), d(*x) * lip)
            }
            TermSpec::SignedSquare { x } => (mx(*x) * mx(*x), d(*x) * 2.0 * mx(*x)),
            TermSpec::Sin { x, omega } | TermSpec::Cos { x, omega } => (1.0, d(*x) * omega.abs()),
            TermSpec::Tanh { x, c } => (1.0, d(*x) / c),
            TermSpec::Product { factors } => {
                // |∂(Π f)/∂x_j| ≤ Σ_f |∂f/∂x_j| Π_{g≠f} sup|g|, accumulated in one pass
                // (the product rule: L ← L·s_f + S·l_f, S ← S·s_f), so nested products cost O(size).
                let (mut sup, mut lip) = (1.0, 0.0);
                for f in factors {
                    let (s_f, l_f) = f.region_bounds(m, j);
                    lip = lip * s_f + sup * l_f;
                    sup *= s_f;
                }
                (sup, lip)
            }
        }
    }

    fn max_state_index(&self) -> usize {
        match self {
            TermSpec::Constant {} => 0,
            TermSpec::Power { x, .. }
            | TermSpec::SignedSquare { x }
            | TermSpec::Sin { x, .. }
            | TermSpec::Cos { x, .. }
            | TermSpec::Tanh { x, .. } => *x,
            TermSpec::Product { factors } => factors
                .iter()
                .map(|f| f.max_state_index())
                .max()
                .unwrap_or(0),
        }
    }
}

/// φ(x) as a list of catalogue terms, with the bound `δ ≥ |Δ|` the controller
/// is told. Implements [`Model`] for every scalar.
#[derive(Debug, Clone, PartialEq)]
pub struct Catalogue {
    terms: Vec<TermSpec>,
    /// θ̄_i = max(|θ_min,i|, |θ_max,i|), for the catalogue δ_φ bound.
    theta_bar: Vec<f64>,
    delta: f64,
}

impl Catalogue {
    /// Builds the model from validated terms, θ̄ and the constant bound δ.
    pub fn new(terms: Vec<TermSpec>, theta_bar: Vec<f64>, delta: f64) -> Self {
        Self {
            terms,
            theta_bar,
            delta,
        }
    }

    /// The terms.
    pub fn terms(&self) -> &[TermSpec] {
        &self.terms
    }

    /// The bound δ the controller uses.
    pub fn delta(&self) -> f64 {
        self.delta
    }

    /// The largest state index any term uses (1-based; 0 for constants only).
    pub fn max_state_index(&self) -> usize {
        self.terms
            .iter()
            .map(|t| t.max_state_index())
            .max()
            .unwrap_or(0)
    }

    /// `Σ_i θ̄_i sup |∂φ_i/∂x_j|` over the region `|x_i| ≤ m[i]`: entry `j`
    /// (1-based) of a δ_φ with `|φ̃ᵀθ| ≤ δ_φᵀ|e|` (eq. (23)) for `x`, `x_d` in
    /// that (convex) region, by the mean-value theorem.
    pub fn delta_phi_region(&self, m: &[f64], j: usize) -> f64 {
        self.terms
            .iter()
            .zip(&self.theta_bar)
            .map(|(t, tb)| t.region_bounds(m, j).1 * tb)
            .sum()
    }

    /// Evaluates φ(x) into `phi`.
    pub fn eval<T: Real>(&self, x: &[T], phi: &mut [T]) {
        for (p, t) in phi.iter_mut().zip(&self.terms) {
            *p = t.eval(x);
        }
    }
}

impl<T: Real> Model<T> for Catalogue {
    fn num_params(&self) -> usize {
        self.terms.len()
    }

    fn regressor(&self, x: &[T], phi: &mut [T]) {
        self.eval(x, phi)
    }

    fn delta_bound(&self, _t: T, _x: &[T]) -> T {
        c(self.delta)
    }

    /// Spec §3 option 3: `δ_φ = Σ_i L_i θ̄_i`, `L_i` the largest `|φ_i'|`
    /// between `x_d` and `x` (closed form per term), so
    /// `|φ̃ᵀθ| ≤ Σ |φ_i(x) − φ_i(x_d)| θ̄_i ≤ δ_φ |z|`. Scalar state only.
    fn delta_phi(&self, x: &[T], x_d: &[T]) -> Option<T> {
        if x.len() != 1 {
            return None;
        }
        // The segment between x_d and x lies in |x| ≤ max(|x|, |x_d|).
        let m = [dcarc::scalar::to_f64(x[0])
            .abs()
            .max(dcarc::scalar::to_f64(x_d[0]).abs())];
        Some(c(self.delta_phi_region(&m, 1)))
    }
}
