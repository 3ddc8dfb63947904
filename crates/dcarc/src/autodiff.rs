//! Exact partial derivatives by forward-mode automatic differentiation
//! (dual numbers from `num-dual`; feature `std`) — docs/theory.md §5, "the partial
//! derivatives of α_s".
//!
//! When the robust gain `h` of α_s2 depends on time (through `φ_d(t)`) or on
//! the state (through `δ(x,t)`), the partials `∂α_s/∂t`, `∂α_s/∂x_ξ`,
//! `∂α_s/∂ξ` that the backstepping law (46) needs are not constant. They are
//! computed here by running the ONE generic `α_s` of [`crate::law`] in dual
//! numbers `a + b·ϵ` (ϵ² = 0), once per coordinate of `(x_e, t)`:
//!
//! | direction | seeds (ϵ parts)                                                     |
//! |-----------|---------------------------------------------------------------------|
//! | `x_c,j`   | `x_c,j`; `e_n = ξ − L̄ᵀē − C_c x_c` then carries `−C_c,j`             |
//! | `e_i`, i < n | `e_i`; `e_n` carries `−l_i`                                      |
//! | `ξ`       | `ξ`; `e_n` carries 1                                                |
//! | `t`       | `t`, `x_d → ẋ_d`, `φ_d → φ̇_d`; `x = x_d(t) + e` follows             |
//!
//! The ϵ part of `α_s` is the exact partial. Cost: `n_c + n + 1` evaluations
//! of α_s and of the model's `δ` per step, no allocation (the dual copies of
//! `x` and `φ` live in fixed stack buffers of [`MAX_AD_DIM`] entries).
//!
//! The model must implement [`Model`] for the dual scalar too, which is
//! automatic when it is written generically (`impl<T: Real> Model<T> for …`).
//!
//! The same machinery gives `φ̇_d = (∂φ/∂x)(x_d)ẋ_d` from a generic regressor:
//! [`regressor_rate_ad`], for use in [`InputModel::regressor_rate`] or to
//! tabulate φ̇_d off-line.

use crate::backstepping::{
    alpha_s_at_xe, design_with, e_n_from_xe, AlphaSGradient, AlphaSPartials, AlphaSPoint,
    BacksteppingDesign, BacksteppingSpec, InputModel, PartialsMethod,
};
use crate::error::DesignError;
use crate::law::{LawDims, LawParams};
use crate::model::Model;
use crate::scalar::Real;
use nalgebra::{allocator::Allocator, DefaultAllocator, Dim};
use num_dual::{Dual, Dual32, Dual64};

/// Capacity of the stack scratch buffers: `n ≤ MAX_AD_DIM` and
/// `p ≤ MAX_AD_DIM` in the AD paths (larger systems fault / write NaN).
pub const MAX_AD_DIM: usize = 32;

/// A scalar with a forward-mode dual-number counterpart that is itself a
/// [`Real`]: `f32` ↔ `Dual32`, `f64` ↔ `Dual64`.
pub trait AdReal: Real {
    /// The dual number `a + b·ϵ` over `Self`.
    type Dual: Real;
    /// `re + eps·ϵ`.
    fn dual(re: Self, eps: Self) -> Self::Dual;
    /// The real part.
    fn re(d: Self::Dual) -> Self;
    /// The derivative part.
    fn eps(d: Self::Dual) -> Self;
}

impl AdReal for f64 {
    type Dual = Dual64;
    #[inline]
    fn dual(re: f64, eps: f64) -> Dual64 {
        Dual::new(re, eps)
    }
    #[inline]
    fn re(d: Dual64) -> f64 {
        d.re
    }
    #[inline]
    fn eps(d: Dual64) -> f64 {
        d.eps
    }
}

impl AdReal for f32 {
    type Dual = Dual32;
    #[inline]
    fn dual(re: f32, eps: f32) -> Dual32 {
        Dual::new(re, eps)
    }
    #[inline]
    fn re(d: Dual32) -> f32 {
        d.re
    }
    #[inline]
    fn eps(d: Dual32) -> f32 {
        d.eps
    }
}

/// Partials of α_s by forward-mode AD of the generic α_s (any `h`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct AutoDiff;

impl<T, M, N: Dim, P: Dim, NC: Dim> AlphaSPartials<T, M, N, P, NC> for AutoDiff
where
    T: AdReal,
    M: Model<T::Dual>,
    DefaultAllocator: LawDims<N, P, NC>,
{
    const METHOD: PartialsMethod = PartialsMethod::AutoDiff;

    fn alpha_s_partials(
        &self,
        law: &LawParams<T, N, P, NC>,
        model: &M,
        at: &AlphaSPoint<'_, T>,
        grad: &mut AlphaSGradient<T, N, NC>,
    ) -> bool {
        let n = law.l.len();
        let nc = law.comp.len();
        if n > MAX_AD_DIM {
            return false;
        }
        let z = T::zero();
        let lift = |v: T| T::dual(v, z);
        let mut x_buf = [lift(z); MAX_AD_DIM];
        // Directions: x_c,0..n_c, then e_0..e_{n−2}, then ξ, then t.
        let dirs = nc + n + 1;
        for dir in 0..dirs {
            let seed = |k: usize| if k == dir { T::one() } else { z };
            let st = seed(nc + n);
            let x_c = |j: usize| T::dual(at.x_c[j], seed(j));
            let e_bar = |i: usize| T::dual(at.e[i], seed(nc + i));
            let xi = T::dual(at.xi, seed(nc + n - 1));
            let t = T::dual(at.t, st);
            let phi = |i: usize| T::dual(at.phi_d[i], st * at.phi_d_dot[i]);
            // x = x_d(t) + e(x_e), for δ(x, t).
            let e_n = e_n_from_xe(law, lift, x_c, e_bar, xi);
            for i in 0..n {
                let e_i = if i + 1 < n { e_bar(i) } else { e_n };
                x_buf[i] = T::dual(at.x_d[i], st * at.x_d_dot[i]) + e_i;
            }
            let delta = <M as Model<T::Dual>>::delta_bound(model, t, &x_buf[..n]);
            let a = alpha_s_at_xe(law, lift, x_c, e_bar, xi, phi, delta);
            let d = T::eps(a.alpha_s1 + a.alpha_s2);
            if !d.is_finite() {
                return false;
            }
            if dir < nc {
                grad.d_x_c[dir] = d;
            } else if dir < nc + n - 1 {
                grad.d_e[dir - nc] = d;
            } else if dir == nc + n - 1 {
                grad.d_xi = d;
            } else {
                grad.d_t = d;
            }
        }
        if n >= 1 {
            grad.d_e[n - 1] = z;
        }
        true
    }
}

/// Designs the DCARC backstepping controller of §5 with partials of α_s by
/// forward-mode AD ([`AutoDiff`]): any [`crate::HBound`] (with `h` depending
/// on `x` or `t`, supply [`BacksteppingSpec::alpha_s_xi_bound`] for (55)).
/// Otherwise identical to [`crate::backstepping::backstepping`].
#[allow(clippy::type_complexity)] // the design type spelled out, as the docs show it
pub fn backstepping_ad<T, M, N, P, NC, NX>(
    model: M,
    spec: BacksteppingSpec<'_, T, P, NC, NX>,
    n_dim: N,
    nx_dim: NX,
) -> Result<BacksteppingDesign<T, M, N, P, NC, NX, AutoDiff>, DesignError>
where
    T: AdReal,
    M: InputModel<T> + Model<T::Dual>,
    N: Dim,
    P: Dim,
    NC: Dim,
    NX: Dim,
    DefaultAllocator: LawDims<N, P, NC> + Allocator<NX, NX> + Allocator<NX>,
{
    design_with(model, spec, n_dim, nx_dim, PartialsMethod::AutoDiff, |_| {
        AutoDiff
    })
}

/// `φ̇_d = (∂φ/∂x)(x_d) ẋ_d` by one forward-mode pass through the model's
/// generic regressor (`x = x_d + ẋ_d ϵ`). Returns `false` (and writes NaN, so
/// that a law using it faults) when `n` or `p` exceeds [`MAX_AD_DIM`] or the
/// lengths disagree.
pub fn regressor_rate_ad<T: AdReal, M: Model<T::Dual> + ?Sized>(
    model: &M,
    x_d: &[T],
    x_d_dot: &[T],
    phi_d_dot: &mut [T],
) -> bool {
    let n = x_d.len();
    let p = phi_d_dot.len();
    if n > MAX_AD_DIM || p > MAX_AD_DIM || x_d_dot.len() < n {
        phi_d_dot.fill(T::zero() / T::zero());
        return false;
    }
    // Small systems use small buffers: zero-filling two MAX_AD_DIM-entry
    // dual arrays every call cost 10–14 ns per step (benches/backstepping.rs).
    if n <= SMALL_AD_DIM && p <= SMALL_AD_DIM {
        rate_in::<T, M, SMALL_AD_DIM>(model, x_d, x_d_dot, phi_d_dot);
    } else {
        rate_in::<T, M, MAX_AD_DIM>(model, x_d, x_d_dot, phi_d_dot);
    }
    true
}

/// Buffer capacity of the fast path of [`regressor_rate_ad`].
const SMALL_AD_DIM: usize = 8;

/// [`regressor_rate_ad`] with stack buffers of `CAP ≥ n, p` entries.
#[inline]
fn rate_in<T: AdReal, M: Model<T::Dual> + ?Sized, const CAP: usize>(
    model: &M,
    x_d: &[T],
    x_d_dot: &[T],
    phi_d_dot: &mut [T],
) {
    let (n, p) = (x_d.len(), phi_d_dot.len());
    let zero = T::dual(T::zero(), T::zero());
    let mut x = [zero; CAP];
    for i in 0..n {
        x[i] = T::dual(x_d[i], x_d_dot[i]);
    }
    let mut phi = [zero; CAP];
    model.regressor(&x[..n], &mut phi[..p]);
    for i in 0..p {
        phi_d_dot[i] = T::eps(phi[i]);
    }
}
