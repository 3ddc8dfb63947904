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
//! The pieces: the [`Reference`] trait (`trajectory`); [`Constant`], [`Sinusoids`],
//! [`PointToPoint`] and [`FilteredSquare`] each in its own file; [`ReferenceSpec`] (`spec`),
//! the reference as a scenario file writes it; `binomial`, the coefficients the closed forms
//! share.

mod binomial;
mod constant;
mod filtered_square;
mod point_to_point;
mod sinusoids;
mod spec;
#[cfg(test)]
mod tests;
mod trajectory;

pub use constant::Constant;
pub use filtered_square::{FilteredSquare, MAX_FILTER_ORDER};
pub use point_to_point::{PointToPoint, MAX_SMOOTHNESS};
pub use sinusoids::{SineTerm, Sinusoids};
pub use spec::ReferenceSpec;
pub use trajectory::Reference;
