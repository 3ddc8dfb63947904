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
//!
//! The pieces: [`Constant`], [`Sinusoids`], [`PointToPoint`] and [`FilteredSquare`] each in
//! its own file, and [`ReferenceSpec`] (`spec`), the reference as a scenario file writes it.

mod constant;
mod filtered_square;
mod point_to_point;
mod sinusoids;
mod spec;
#[cfg(test)]
mod tests;

pub use constant::Constant;
pub use filtered_square::FilteredSquare;
pub use point_to_point::PointToPoint;
pub use sinusoids::{SineTerm, Sinusoids};
pub use spec::ReferenceSpec;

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
