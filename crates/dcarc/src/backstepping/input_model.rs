//! The known structure of the input layer (43): `φ_u`, `δ_u` and the rate
//! `φ̇_d` of the state regressor along the reference.

use crate::model::Model;
use crate::scalar::Real;

/// The known structure of the input layer (43) on top of the state layer's
/// [`Model`]: `u̇ = φ_u(x,u)ᵀθ + Δ_u(x,u,t) + v`, `|Δ_u| ≤ δ_u(x,u,t)`, with
/// the same θ (same length `p`) as `φ`.
pub trait InputModel<T: Real>: Model<T> {
    /// Writes `φ_u(x, u)` of (43) into `phi_u` (length `p`). Must not allocate.
    fn input_regressor(&self, x: &[T], u: T, phi_u: &mut [T]);

    /// `δ_u(x,u,t) ≥ |Δ_u(x,u,t)|`. Default: 0.
    fn input_delta_bound(&self, _t: T, _x: &[T], _u: T) -> T {
        T::zero()
    }

    /// The directional derivative `φ̇_d = (∂φ/∂x)(x_d) ẋ_d` of the state
    /// regressor along the reference, written into `phi_d_dot` (length `p`).
    /// `x_d = [y_d … y_d^(n−1)]`, `x_d_dot = [ẏ_d … y_d^(n)]`.
    ///
    /// Write it by hand, or (feature `std`) call
    /// `dcarc::autodiff::regressor_rate_ad(self, x_d, x_d_dot, phi_d_dot)`
    /// when the model is generic over the scalar. Not called when the step
    /// input carries a tabulated `φ̇_d`.
    fn regressor_rate(&self, x_d: &[T], x_d_dot: &[T], phi_d_dot: &mut [T]);
}

impl<T: Real, M: InputModel<T> + ?Sized> InputModel<T> for &M {
    fn input_regressor(&self, x: &[T], u: T, phi_u: &mut [T]) {
        (**self).input_regressor(x, u, phi_u)
    }
    fn input_delta_bound(&self, t: T, x: &[T], u: T) -> T {
        (**self).input_delta_bound(t, x, u)
    }
    fn regressor_rate(&self, x_d: &[T], x_d_dot: &[T], phi_d_dot: &mut [T]) {
        (**self).regressor_rate(x_d, x_d_dot, phi_d_dot)
    }
}
