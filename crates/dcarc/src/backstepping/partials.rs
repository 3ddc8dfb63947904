//! The partial derivatives of α_s that the law (46) needs: where they are
//! evaluated, what they are, how a method computes them, and the closed form
//! for constant gains (the coefficients of the linear α_s1 plus the slope of
//! α_s2, [`robust_term_slope`]).

use crate::law::{AlphaS, LawDims, LawParams};
use crate::robust::robust_term_slope;
use crate::scalar::Real;
use nalgebra::{allocator::Allocator, DefaultAllocator, Dim, OVector, U1};

/// Where `α_s` and its partials are evaluated (all in `x_e`, `t` coordinates).
#[derive(Debug, Clone, Copy)]
pub struct AlphaSPoint<'a, T> {
    /// Time `t`.
    pub t: T,
    /// `x_d = [y_d … y_d^(n−1)]`.
    pub x_d: &'a [T],
    /// `ẋ_d = [ẏ_d … y_d^(n)]`.
    pub x_d_dot: &'a [T],
    /// Compensator state `x_c`.
    pub x_c: &'a [T],
    /// Tracking error `e` (n entries; `e_n` is consistent with ξ).
    pub e: &'a [T],
    /// ξ of (25).
    pub xi: T,
    /// `φ_d(t)`.
    pub phi_d: &'a [T],
    /// `φ̇_d(t)`.
    pub phi_d_dot: &'a [T],
    /// The robust gain `h` of α_s2 at this point.
    pub h: T,
}

/// The partial derivatives of `α_s(x_e, t)`, `x_e = [x_c; e_1 … e_{n−1}; ξ]`.
#[derive(Debug, Clone, PartialEq)]
pub struct AlphaSGradient<T: Real, N: Dim, NC: Dim>
where
    DefaultAllocator: Allocator<N> + Allocator<NC>,
{
    /// `∂α_s/∂t` (x_e fixed).
    pub d_t: T,
    /// `∂α_s/∂ξ`.
    pub d_xi: T,
    /// `∂α_s/∂x_c` (the x_c part of `∂α_s/∂x_ξ`).
    pub d_x_c: OVector<T, NC>,
    /// `∂α_s/∂e_i` for `i < n − 1` (the ē part of `∂α_s/∂x_ξ`); the last
    /// entry is unused and zero (e_n is not a coordinate of x_e).
    pub d_e: OVector<T, N>,
}

impl<T: Real, N: Dim, NC: Dim> AlphaSGradient<T, N, NC>
where
    DefaultAllocator: Allocator<N> + Allocator<NC>,
{
    pub(crate) fn zeros(n: N, nc: NC) -> Self {
        Self {
            d_t: T::zero(),
            d_xi: T::zero(),
            d_x_c: OVector::zeros_generic(nc, U1),
            d_e: OVector::zeros_generic(n, U1),
        }
    }

    pub(crate) fn fill_zero(&mut self) {
        self.d_t = T::zero();
        self.d_xi = T::zero();
        self.d_x_c.fill(T::zero());
        self.d_e.fill(T::zero());
    }
}

/// How the partials of `α_s` are computed: [`ClosedForm`] (no_std) or
/// `crate::autodiff::AutoDiff` (feature `std`). Not meant to be implemented
/// outside the crate.
pub trait AlphaSPartials<T: Real, M, N: Dim, P: Dim, NC: Dim>
where
    DefaultAllocator: LawDims<N, P, NC>,
{
    /// Which method this is (for reports).
    const METHOD: PartialsMethod;

    /// Writes `∂α_s/∂t`, `∂α_s/∂x_ξ`, `∂α_s/∂ξ` at `at` into `grad`.
    /// Returns `false` if they cannot be computed (non-finite, or a dimension
    /// beyond a fixed scratch capacity); the law then faults.
    fn alpha_s_partials(
        &self,
        law: &LawParams<T, N, P, NC>,
        model: &M,
        at: &AlphaSPoint<'_, T>,
        grad: &mut AlphaSGradient<T, N, NC>,
    ) -> bool;
}

/// Which way the partials of α_s are obtained. Serialized as
/// `"closed_form"` / `"autodiff"`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[non_exhaustive]
pub enum PartialsMethod {
    /// Constant gains: constant `∂α_s/∂x_ξ`, `∂α_s/∂t = 0`, closed-form `∂α_s/∂ξ`.
    #[cfg_attr(feature = "serde", serde(rename = "closed_form"))]
    ClosedForm,
    /// Forward-mode automatic differentiation of the generic α_s (feature `std`).
    #[cfg_attr(feature = "serde", serde(rename = "autodiff"))]
    AutoDiff,
}

/// Closed-form partials for constant gains (`h` given): the constant
/// coefficients of the linear `α_s1(x_e)` plus the closed-form slope of
/// `α_s2(ξ)` ([`robust_term_slope`]).
#[derive(Debug, Clone, PartialEq)]
pub struct ClosedForm<T: Real, N: Dim, NC: Dim>
where
    DefaultAllocator: Allocator<N> + Allocator<NC>,
{
    /// `∂α_s1/∂x_c`.
    pub d_x_c: OVector<T, NC>,
    /// `∂α_s1/∂e_i`, `i < n − 1` (last entry zero).
    pub d_e: OVector<T, N>,
    /// `∂α_s1/∂ξ`.
    pub d_xi_s1: T,
}

impl<T: Real, M, N: Dim, P: Dim, NC: Dim> AlphaSPartials<T, M, N, P, NC> for ClosedForm<T, N, NC>
where
    DefaultAllocator: LawDims<N, P, NC>,
{
    const METHOD: PartialsMethod = PartialsMethod::ClosedForm;

    fn alpha_s_partials(
        &self,
        law: &LawParams<T, N, P, NC>,
        _model: &M,
        at: &AlphaSPoint<'_, T>,
        grad: &mut AlphaSGradient<T, N, NC>,
    ) -> bool {
        grad.d_t = T::zero();
        grad.d_x_c.copy_from(&self.d_x_c);
        grad.d_e.copy_from(&self.d_e);
        grad.d_xi =
            self.d_xi_s1 + robust_term_slope(law.gains.robust, at.h, at.xi, law.gains.epsilon);
        grad.d_xi.is_finite()
    }
}

/// `e_n = ξ − L̄ᵀē − C_c x_c`, the last error in `x_e` coordinates (25).
#[inline]
pub(crate) fn e_n_from_xe<T: Real, S: Real, N: Dim, P: Dim, NC: Dim>(
    law: &LawParams<T, N, P, NC>,
    lift: impl Fn(T) -> S,
    x_c: impl Fn(usize) -> S,
    e_bar: impl Fn(usize) -> S,
    xi: S,
) -> S
where
    DefaultAllocator: LawDims<N, P, NC>,
{
    let n = law.l.len();
    let mut e_n = xi;
    for i in 0..n - 1 {
        e_n -= lift(law.l[i]) * e_bar(i);
    }
    for j in 0..law.comp.len() {
        e_n -= lift(law.comp.c[j]) * x_c(j);
    }
    e_n
}

/// The generic `α_s` of [`crate::law`] evaluated in `x_e` coordinates:
/// `x_c(j)`, `e_bar(i)` (i < n − 1), `ξ`, with `e_n` from (25).
#[allow(clippy::too_many_arguments)]
#[inline]
pub(crate) fn alpha_s_at_xe<T: Real, S: Real, N: Dim, P: Dim, NC: Dim>(
    law: &LawParams<T, N, P, NC>,
    lift: impl Fn(T) -> S + Copy,
    x_c: impl Fn(usize) -> S + Copy,
    e_bar: impl Fn(usize) -> S + Copy,
    xi: S,
    phi: impl Fn(usize) -> S,
    delta: S,
) -> AlphaS<S>
where
    DefaultAllocator: LawDims<N, P, NC>,
{
    let n = law.l.len();
    let e_n = e_n_from_xe(law, lift, x_c, e_bar, xi);
    let e = move |i: usize| if i + 1 < n { e_bar(i) } else { e_n };
    law.alpha_s(lift, x_c, e, xi, S::zero(), phi, delta)
}

/// The coefficients of the linear map `x_e ↦ α_s1(x_e)`, read off the generic
/// α_s1 at the unit vectors of `x_e` (exact for a linear form).
pub(crate) fn alpha_s1_coefficients<T: Real, N: Dim, P: Dim, NC: Dim>(
    law: &LawParams<T, N, P, NC>,
) -> ClosedForm<T, N, NC>
where
    DefaultAllocator: LawDims<N, P, NC>,
{
    let n = law.l.len();
    let nc = law.comp.len();
    let ndim = law.l.shape_generic().0;
    let ncdim = law.comp.b.shape_generic().0;
    let z = T::zero();
    let unit = |k: usize, at: usize| if k == at { T::one() } else { z };
    let s1 = |k: usize| {
        let xe_len = nc + n;
        debug_assert!(k < xe_len);
        alpha_s_at_xe(
            law,
            |v| v,
            |j| unit(k, j),
            |i| unit(k, nc + i),
            unit(k, nc + n - 1),
            |_| z,
            z,
        )
        .alpha_s1
    };
    let mut d_x_c = OVector::<T, NC>::zeros_generic(ncdim, U1);
    for j in 0..nc {
        d_x_c[j] = s1(j);
    }
    let mut d_e = OVector::<T, N>::zeros_generic(ndim, U1);
    for i in 0..n - 1 {
        d_e[i] = s1(nc + i);
    }
    ClosedForm {
        d_x_c,
        d_e,
        d_xi_s1: s1(nc + n - 1),
    }
}
