//! The scalar type every law is generic over.

use nalgebra::RealField;

/// A real scalar: `f32`, `f64`, or any [`RealField`] such as a dual number
/// for forward-mode automatic differentiation.
pub trait Real: RealField + Copy {}

impl<T: RealField + Copy> Real for T {}

/// Converts an `f64` constant into `T` (exact for `f64`, rounded for `f32`).
#[inline(always)]
pub fn c<T: Real>(v: f64) -> T {
    nalgebra::convert(v)
}

/// Converts `T` into `f64` for reports and errors (lossless for `f32`/`f64`).
#[inline(always)]
pub fn to_f64<T: Real>(v: T) -> f64 {
    v.to_subset().unwrap_or(f64::NAN)
}
