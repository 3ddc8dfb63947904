//! The built-in regressor catalogue: φ(x) assembled from named terms, usable
//! by the plant (with the true θ) and by the controller (as its [`Model`]).
//!
//! Terms (state indices are 1-based, as in the paper's `x_1 … x_n`):
//!
//! | `kind`          | term φ_i(x)        | fields            |
//! |-----------------|--------------------|-------------------|
//! | `zero`          | 0                  |                   |
//! | `constant`      | 1                  |                   |
//! | `power`         | x_j^k              | `x = j`, `k ≥ 0`  |
//! | `signed_square` | x_j·|x_j|          | `x = j`           |
//! | `sin`           | sin(ω x_j)         | `x = j`, `omega`  |
//! | `cos`           | cos(ω x_j)         | `x = j`, `omega`  |
//! | `tanh`          | tanh(x_j / c)      | `x = j`, `c > 0`  |
//! | `product`       | Π factors          | `factors = [...]` |
//!
//! The variable `x` of a term is a 1-based state index `x = j`, or
//! `x = "u"` for the physical input `u` of a plant with input dynamics (42)–(43).
//! `"u"` is accepted only in `[plant.input] regressor` (φ_u(x,u)); the
//! state-layer regressor φ(x) is refused if a term uses it
//! ([`TermSpec::validate`] vs [`TermSpec::validate_input_layer`]).
//! `zero` exists so that the input layer's list can stay aligned with θ
//! (one entry per parameter, in the same order) when a parameter does not
//! enter that layer, and vice versa.
//!
//! Evaluation is generic over the scalar, so the same catalogue runs in
//! `f32`, `f64` and dual numbers (for exact derivatives).

use crate::error::FieldError;
use dcarc::scalar::{c, Real};
use dcarc::Model;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use std::fmt;

fn one() -> Var {
    Var::State(1)
}

/// The variable a term reads: a state `x_j` (1-based) or the input `u`.
/// Written `x = j` or `x = "u"` in a scenario file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Var {
    /// State `x_j`, 1-based.
    State(usize),
    /// The physical input `u` of (42)–(43) (input-layer terms only).
    Input,
}

impl fmt::Display for Var {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Var::State(j) => write!(f, "x{j}"),
            Var::Input => write!(f, "u"),
        }
    }
}

impl Serialize for Var {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Var::State(j) => s.serialize_u64(*j as u64),
            Var::Input => s.serialize_str("u"),
        }
    }
}

/// The schema of the custom [`Deserialize`] below: a state index `j ≥ 1` or `"u"`.
impl JsonSchema for Var {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "Var".into()
    }

    fn json_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
        schemars::json_schema!({
            "description": "The variable a term reads: `x = j` is the state x_j with a 1-based index (1 = x_1, the output; n = x_n), `x = \"u\"` the physical input u (only in `[plant.input] regressor`).",
            "oneOf": [
                { "type": "integer", "minimum": 1, "description": "1-based state index j: the term reads x_j." },
                { "const": "u", "description": "The input u (input-layer terms only)." }
            ]
        })
    }
}

impl<'de> Deserialize<'de> for Var {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl serde::de::Visitor<'_> for V {
            type Value = Var;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a 1-based state index or \"u\" (the input)")
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<Var, E> {
                usize::try_from(v)
                    .map(Var::State)
                    .map_err(|_| E::custom(format!("state index {v} is too large")))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<Var, E> {
                if v < 0 {
                    Err(E::invalid_value(serde::de::Unexpected::Signed(v), &self))
                } else {
                    self.visit_u64(v as u64)
                }
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<Var, E> {
                if v == "u" {
                    Ok(Var::Input)
                } else {
                    Err(E::invalid_value(serde::de::Unexpected::Str(v), &self))
                }
            }
        }
        d.deserialize_any(V)
    }
}

/// One regressor term as written in a scenario file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
#[non_exhaustive]
pub enum TermSpec {
    /// φ_i = 0: the parameter does not enter this layer (keeps the list aligned with θ).
    Zero {},
    /// φ_i = 1. (An empty struct variant, so that unknown keys are refused.)
    Constant {},
    /// φ_i = x_j^k.
    Power {
        /// Variable: the 1-based state index j of x_j (default 1, i.e. x_1) or
        /// `"u"` (input layer only).
        #[serde(default = "one")]
        x: Var,
        /// Exponent k ≥ 0.
        k: u32,
    },
    /// φ_i = x_j |x_j| (e.g. quadratic drag).
    SignedSquare {
        /// Variable: the 1-based state index j of x_j (default 1, i.e. x_1) or
        /// `"u"` (input layer only).
        #[serde(default = "one")]
        x: Var,
    },
    /// φ_i = sin(ω x_j).
    Sin {
        /// Variable: the 1-based state index j of x_j (default 1, i.e. x_1) or
        /// `"u"` (input layer only).
        #[serde(default = "one")]
        x: Var,
        /// ω (finite, ≠ 0).
        omega: f64,
    },
    /// φ_i = cos(ω x_j).
    Cos {
        /// Variable: the 1-based state index j of x_j (default 1, i.e. x_1) or
        /// `"u"` (input layer only).
        #[serde(default = "one")]
        x: Var,
        /// ω (finite, ≠ 0).
        omega: f64,
    },
    /// φ_i = tanh(x_j / c) (a smooth Coulomb-friction-like term).
    Tanh {
        /// Variable: the 1-based state index j of x_j (default 1, i.e. x_1) or
        /// `"u"` (input layer only).
        #[serde(default = "one")]
        x: Var,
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
    /// Checks a state-layer term φ_i(x) against a state of dimension `n`;
    /// `path` names it in errors. A term using the input `u` is refused.
    pub fn validate(&self, path: &str, n: usize) -> Result<(), FieldError> {
        self.validate_with(path, n, false)
    }

    /// Checks an input-layer term φ_u,i(x, u) of (43): as [`Self::validate`],
    /// and `x = "u"` is allowed.
    pub fn validate_input_layer(&self, path: &str, n: usize) -> Result<(), FieldError> {
        self.validate_with(path, n, true)
    }

    fn validate_with(&self, path: &str, n: usize, input: bool) -> Result<(), FieldError> {
        let check_x = |x: Var| match x {
            Var::State(j) if j == 0 || j > n => Err(FieldError::new(
                format!("{path}.x"),
                j,
                format!("state index must be in 1..={n} (1-based, the plant order is {n})"),
            )),
            Var::State(_) => Ok(()),
            Var::Input if input => Ok(()),
            Var::Input => Err(FieldError::new(
                format!("{path}.x"),
                "\"u\"",
                "the input u may appear only in [plant.input] regressor terms (phi_u of (43)); \
                 the state-layer regressor phi(x) depends on x only",
            )),
        };
        match self {
            TermSpec::Zero {} | TermSpec::Constant {} => Ok(()),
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
                    f.validate_with(&format!("{path}.factors[{i}]"), n, input)?;
                }
                Ok(())
            }
        }
    }

    /// Evaluates a state-layer term at state `x` (a term using `u`, refused
    /// by [`Self::validate`], evaluates to NaN).
    pub fn eval<T: Real>(&self, x: &[T]) -> T {
        self.eval_xu(x, T::zero() / T::zero())
    }

    /// Evaluates the term at state `x` and input `u`.
    pub fn eval_xu<T: Real>(&self, x: &[T], u: T) -> T {
        let get = |v: &Var| match *v {
            Var::State(j) => x[j - 1],
            Var::Input => u,
        };
        match self {
            TermSpec::Zero {} => T::zero(),
            TermSpec::Constant {} => T::one(),
            TermSpec::Power { x: j, k } => get(j).powi(*k as i32),
            TermSpec::SignedSquare { x: j } => get(j) * get(j).abs(),
            TermSpec::Sin { x: j, omega } => (c::<T>(*omega) * get(j)).sin(),
            TermSpec::Cos { x: j, omega } => (c::<T>(*omega) * get(j)).cos(),
            TermSpec::Tanh { x: j, c: cc } => (get(j) / c::<T>(*cc)).tanh(),
            TermSpec::Product { factors } => factors
                .iter()
                .fold(T::one(), |acc, f| acc * f.eval_xu(x, u)),
        }
    }

    /// `true` unless the term is `zero` or `constant` (or a product of them),
    /// i.e. unless φ̃ of this term vanishes identically.
    pub fn is_varying(&self) -> bool {
        match self {
            TermSpec::Zero {} | TermSpec::Constant {} => false,
            TermSpec::Product { factors } => factors.iter().any(|f| f.is_varying()),
            _ => true,
        }
    }

    /// Human-readable formula, e.g. `sin(2 x1)`.
    pub fn formula(&self) -> String {
        match self {
            TermSpec::Zero {} => "0".into(),
            TermSpec::Constant {} => "1".into(),
            TermSpec::Power { x, k } => format!("{x}^{k}"),
            TermSpec::SignedSquare { x } => format!("{x}|{x}|"),
            TermSpec::Sin { x, omega } => format!("sin({omega} {x})"),
            TermSpec::Cos { x, omega } => format!("cos({omega} {x})"),
            TermSpec::Tanh { x, c } => format!("tanh({x}/{c})"),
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
    /// (docs/theory.md §3 option 3, and (23) for the normal form). Allocation-free, so
    /// it may run inside a controller step.
    pub fn region_bounds(&self, m: &[f64], j: usize) -> (f64, f64) {
        // The input u has no region here (state-layer terms never use it).
        let mx = |x: Var| match x {
            Var::State(i) => m[i - 1],
            Var::Input => f64::INFINITY,
        };
        let d = |x: Var| if x == Var::State(j) { 1.0 } else { 0.0 };
        match self {
            TermSpec::Zero {} => (0.0, 0.0),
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
            TermSpec::Zero {} | TermSpec::Constant {} => 0,
            TermSpec::Power { x, .. }
            | TermSpec::SignedSquare { x }
            | TermSpec::Sin { x, .. }
            | TermSpec::Cos { x, .. }
            | TermSpec::Tanh { x, .. } => match x {
                Var::State(j) => *j,
                Var::Input => 0,
            },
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

    /// docs/theory.md §3 option 3: `δ_φ = Σ_i L_i θ̄_i`, `L_i` the largest `|φ_i'|`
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

/// The plant with first-order input dynamics (42)–(43) as the controller
/// knows it: the state layer's [`Catalogue`] φ(x) with δ, the input layer's
/// terms φ_u(x, u) (one per parameter, the same θ) and the bound δ_u.
/// Implements [`Model`] (delegating to the state layer) and
/// [`dcarc::backstepping::InputModel`], whose φ̇_d is computed exactly by
/// forward-mode AD of the generic catalogue ([`dcarc::autodiff::regressor_rate_ad`]).
#[derive(Debug, Clone, PartialEq)]
pub struct InputCatalogue {
    /// φ(x) and δ.
    pub state: Catalogue,
    /// φ_u(x, u) terms (p entries).
    pub input_terms: Vec<TermSpec>,
    /// δ_u ≥ |Δ_u|.
    pub delta_u: f64,
}

impl InputCatalogue {
    /// Evaluates φ_u(x, u) into `phi_u`.
    pub fn eval_input<T: Real>(&self, x: &[T], u: T, phi_u: &mut [T]) {
        for (p, t) in phi_u.iter_mut().zip(&self.input_terms) {
            *p = t.eval_xu(x, u);
        }
    }
}

impl<T: Real> Model<T> for InputCatalogue {
    fn num_params(&self) -> usize {
        <Catalogue as Model<T>>::num_params(&self.state)
    }
    fn regressor(&self, x: &[T], phi: &mut [T]) {
        self.state.eval(x, phi)
    }
    fn delta_bound(&self, t: T, x: &[T]) -> T {
        self.state.delta_bound(t, x)
    }
    fn delta_phi(&self, x: &[T], x_d: &[T]) -> Option<T> {
        self.state.delta_phi(x, x_d)
    }
}

impl<T: dcarc::autodiff::AdReal> dcarc::backstepping::InputModel<T> for InputCatalogue {
    fn input_regressor(&self, x: &[T], u: T, phi_u: &mut [T]) {
        self.eval_input(x, u, phi_u)
    }
    fn input_delta_bound(&self, _t: T, _x: &[T], _u: T) -> T {
        c(self.delta_u)
    }
    fn regressor_rate(&self, x_d: &[T], x_d_dot: &[T], phi_d_dot: &mut [T]) {
        // Exact directional derivative of the generic catalogue (dual numbers).
        dcarc::autodiff::regressor_rate_ad(&self.state, x_d, x_d_dot, phi_d_dot);
    }
}
