//! What the controller knows about the plant: the regressor φ and the bounds
//! δ of assumption A1, as a small trait that user code implements.
//!
//! The plant of eqs. (1)/(22) is `x⁽ⁿ⁾ = φ(x)ᵀθ + Δ(x,t) + u`; the controller
//! needs φ (to evaluate φ(x) on-line for ARC, or φ_d = φ(x_d(t)) for DCARC,
//! possibly tabulated off-line) and the bound `δ(x,t) ≥ |Δ(x,t)|`.

use crate::scalar::Real;

/// The known structure of the plant: regressor φ(x) of eq. (1)/(22) and the
/// bound δ(x,t) of assumption A1.
///
/// Implement [`Model::regressor`] (and, if Δ ≠ 0 is possible,
/// [`Model::delta_bound`]). The state slice is `x = [x_1, …, x_n]`.
///
/// Writing the impl generic over the scalar (`impl<T: Real> Model<T> for …`)
/// lets the same model run in `f32`, `f64` and in dual numbers.
pub trait Model<T: Real> {
    /// Number of unknown parameters `p` (length of φ).
    fn num_params(&self) -> usize;

    /// Writes `φ(x)` into `phi` (length `p`). Must not allocate.
    fn regressor(&self, x: &[T], phi: &mut [T]);

    /// `δ(x,t)` with `|Δ(x,t)| ≤ δ(x,t)` (A1). Default: 0 (purely parametric).
    fn delta_bound(&self, _t: T, _x: &[T]) -> T {
        T::zero()
    }

    /// A local bound `δ_φ(x,t)` with `|φ̃ᵀθ| ≤ δ_φ |z|` (eq. (10)) for the
    /// first-order DCARC, valid for every θ in the box: options 1 (user
    /// function) and 3 (closed form from a catalogue) of docs/theory.md §3.
    /// `x` is the measured state, `x_d` the desired one. Default: `None`
    /// (not provided; choosing [`crate::DeltaPhi::Model`] then fails at design).
    fn delta_phi(&self, _x: &[T], _x_d: &[T]) -> Option<T> {
        None
    }
}

impl<T: Real, M: Model<T> + ?Sized> Model<T> for &M {
    fn num_params(&self) -> usize {
        (**self).num_params()
    }
    fn regressor(&self, x: &[T], phi: &mut [T]) {
        (**self).regressor(x, phi)
    }
    fn delta_bound(&self, t: T, x: &[T]) -> T {
        (**self).delta_bound(t, x)
    }
    fn delta_phi(&self, x: &[T], x_d: &[T]) -> Option<T> {
        (**self).delta_phi(x, x_d)
    }
}
