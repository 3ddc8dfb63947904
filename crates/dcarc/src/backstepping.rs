//! DCARC backstepping for the normal form with first-order input dynamics —
//! docs/theory.md §5, eqs. (42)–(59), Theorem 4.
//!
//! Plant (42)–(43): the normal form (22) whose input `u` is itself a state,
//! driven by the new input `v` through uncertain dynamics with the SAME θ:
//!
//! ```text
//! ẋ_i = x_{i+1} (i < n),   ẋ_n = φ(x)ᵀθ + Δ(x,t) + u,   y = x_1          (22)
//! u̇   = φ_u(x,u)ᵀθ + Δ_u(x,u,t) + v,   |Δ_u| ≤ δ_u(x,u,t)                (43)
//! ```
//!
//! The α layer is the §4 law (33) of [`crate::law`] (designed by
//! [`crate::design::normal_form`]), used as the desired value of `u`:
//! `α = α_f + α_s`, `z_u = u − α`. The law for `v` (46):
//!
//! ```text
//! u_d   = α_f(θ̂,t) = y_d^(n) − φ_dᵀθ̂,   φ_ud = φ_u(x_d, u_d)
//! v     = v_f + v_s1 + v_s2 + v_s3
//! v_f   = ∂α_f/∂t − φ_udᵀθ̂,            ∂α_f/∂t = y_d^(n+1) − φ̇_dᵀθ̂,  φ̇_d = (∂φ/∂x)(x_d) ẋ_d
//! v_s1  = −k_su z_u − ξ + ∂α_s/∂t + (∂α_s/∂x_ξ)(A_ξ x_ξ + B_ξ ξ)
//!         + (∂α_s/∂ξ)(z_u − k_s1 ξ − B_ξᵀP_ξ x_ξ + α_s2)
//! ϕ_u   = φ_ud − (∂α_s/∂ξ) φ_d                                           (48)
//! v_s2  = −h_u tanh(0.2785 h_u z_u/ε_u)  or  −h_u² z_u/(4ε_u)            (52)
//!         h_u = Σ|ϕ_u,i| θ_M,i + δ_u + |∂α_s/∂ξ| δ   (or ‖ϕ_u‖‖θ_M‖ + …, or given)
//! τ     = φ_d ξ + ϕ_u z_u                                                 (53)
//! v_s3  = (∂α_f/∂θ̂) Proj(Γτ) = −φ_dᵀ Proj(Γτ)                            (54)
//! ```
//!
//! The corrected error equation (the paper's (47) is garbled in the seed
//! text). From `ż_u = u̇ − α̇` with
//! `α̇ = (∂α_f/∂θ̂)θ̂̇ + ∂α_f/∂t + ∂α_s/∂t + (∂α_s/∂x_ξ)ẋ_ξ + (∂α_s/∂ξ)ξ̇`,
//! (39) for ξ̇ and `ẋ_ξ = A_ξx_ξ + B_ξξ`:
//!
//! ```text
//! ż_u = −k_su z_u − ξ + φ̃_uᵀθ − (∂α_s/∂ξ) φ̃ᵀθ + v_s2 − ϕ_uᵀθ̃ + Δ_u
//!       − (∂α_s/∂ξ) Δ + v_s3 − (∂α_f/∂θ̂) dθ̂/dt                          (47)
//! ```
//!
//! with `φ̃_u = φ_u(x,u) − φ_ud`, `φ̃ = φ(x) − φ_d`, `θ̃ = θ̂ − θ`. In
//! continuous time the last two terms cancel.
//!
//! | code                | symbol                 | where       |
//! |---------------------|------------------------|-------------|
//! | `u`                 | u (a measured state)   | (42)–(43)   |
//! | `v`                 | v (the new input)      | (43), (46)  |
//! | `z_u`               | z_u = u − α            | (44), (47)  |
//! | `u_d`               | u_d = α_f(θ̂,t)         | (44)        |
//! | `phi_ud`            | φ_ud = φ_u(x_d, u_d)   | (44)        |
//! | `phi_d_dot`         | φ̇_d                    | (46)        |
//! | `d_alpha_f_dt`      | ∂α_f/∂t                | (46)        |
//! | `partials.d_t`      | ∂α_s/∂t                | (46)        |
//! | `partials.d_x_c`, `partials.d_e` | ∂α_s/∂x_ξ (x_c and ē parts) | (46) |
//! | `partials.d_xi`     | ∂α_s/∂ξ                | (46), (48)  |
//! | `v_f`, `v_s1`, `v_s2`, `v_s3` | v_f, v_s1, v_s2, v_s3 | (46), (52), (54) |
//! | `varphi_u`          | ϕ_u                    | (48)        |
//! | `h_u`               | h_u                    | (52)        |
//! | `epsilon_u`         | ε_u                    | (51)        |
//! | `tau`               | τ                      | (53)        |
//! | `k_su`              | k_su                   | (46), (55)  |
//! | `d_1`, `d_2`, `d_3` | d_1, d_2, d_3          | (55)        |
//! | `delta_phi_u3`, `delta_phi_u4` | δ_φu3, δ_φu4 | (44)–(45)  |
//! | `lambda_v`, `epsilon_v` | λ_V, ε_V = ε + ε_u | (56)        |
//!
//! ## The partial derivatives of α_s
//!
//! `α_s` is viewed as a function of `x_e = [x_ξ; ξ]` and `t`, with
//! `x_ξ = [x_c; e_1 … e_{n−1}]` and `e_n = ξ − L̄ᵀē − C_c x_c`. It is computed
//! by ONE generic function (`LawParams::alpha_s` in [`crate::law`], the one
//! the §2–4 law uses); its partials come from that same code:
//!
//! - [`ClosedForm`] (no_std, the default, [`backstepping`]): requires a
//!   constant `h` ([`HBound::Given`]). Then `α_s1` is linear in `x_e` with
//!   constant coefficients and `α_s2` depends on ξ only: `∂α_s/∂t = 0`,
//!   `∂α_s/∂x_ξ` is a constant row, `∂α_s/∂ξ = ∂α_s1/∂ξ + ∂α_s2/∂ξ` with the
//!   closed-form slope of [`robust_term_slope`]. The constant coefficients
//!   are read off at design time by evaluating the generic `α_s1` at the
//!   unit vectors of `x_e` — exact, because a linear form evaluated at the
//!   j-th unit vector IS its j-th coefficient (no step size, no truncation).
//! - `AutoDiff` (feature `std`, `crate::autodiff`): any `h` (depending on
//!   `t` through `φ_d(t)` and on `x` through `δ(x,t)`): forward-mode dual
//!   numbers through the same generic `α_s`, one pass per coordinate of
//!   `(x_e, t)`. Needs the model's `δ` to be generic over the scalar.
//!
//! No finite differences are used anywhere.
//!
//! ## Where φ̇_d comes from
//!
//! `φ̇_d(t) = (∂φ/∂x)(x_d(t)) ẋ_d(t)` depends on the reference only, so it
//! can be tabulated off-line ([`BacksteppingInput::phi_d_dot`]). Otherwise
//! the law calls [`InputModel::regressor_rate`], which the user provides —
//! by hand, or (with `std`) by forward-mode AD of the user's generic
//! regressor with `crate::autodiff::regressor_rate_ad`. The trait method
//! keeps the no_std core free of any AD dependency.
//!
//! ## Sampled-data use
//!
//! [`Backstepping::step`] evaluates the law, then
//! `θ̂_{k+1} = clamp(θ̂_k + T_s Γ τ_k)` and uses the SAME update in
//! `v_s3 = −φ_dᵀ(θ̂_{k+1} − θ̂_k)/T_s`, so `v_s3` cancels exactly the change of
//! `α_f` the adaptation causes over the sample; `x_c ← x_c + T_s ẋ_c`.
//! [`Backstepping::evaluate`] is the continuous-time law (v_s3 of (54)) that
//! returns `dθ̂/dt` and `dx_c/dt` for an integrator.

use crate::design::{
    lyapunov_envelope, normal_form, Condition, Conditions, DesignReport, NormalFormDesign,
    NormalFormSpec, XiSystem,
};
use crate::error::{DesignError, Param};
use crate::law::{
    AlphaS, Controller, ControllerState, Fault, FaultInput, LawDims, LawParams, RegressorSource,
    Status, StepInput, StepOutput,
};
use crate::model::Model;
use crate::robust::{
    h_value, robust_scale, robust_term_scaled, robust_term_slope, HBound, HForm, RobustForm,
    H_SMOOTHING_ETA, TANH_KAPPA,
};
use crate::scalar::{c, to_f64, Real};
use nalgebra::{allocator::Allocator, DefaultAllocator, Dim, OVector, U1};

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
    fn zeros(n: N, nc: NC) -> Self {
        Self {
            d_t: T::zero(),
            d_xi: T::zero(),
            d_x_c: OVector::zeros_generic(nc, U1),
            d_e: OVector::zeros_generic(n, U1),
        }
    }

    fn fill_zero(&mut self) {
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
fn alpha_s1_coefficients<T: Real, N: Dim, P: Dim, NC: Dim>(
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

/// Inputs of the backstepping design (§5): the α-layer design of §4 plus the
/// input layer's gains and bounds.
#[derive(Debug, Clone)]
pub struct BacksteppingSpec<'a, T: Real, P: Dim, NC: Dim, NX: Dim>
where
    DefaultAllocator: Allocator<P> + Allocator<NC> + Allocator<NC, NC> + Allocator<NX, NX>,
{
    /// The α layer: the normal-form spec of §4 (must be DCARC, `Desired`).
    pub alpha: NormalFormSpec<'a, T, P, NC, NX>,
    /// `ε_u > 0` of (51).
    pub epsilon_u: T,
    /// `k_su` of (46); `None` ⇒ the smallest value (55) allows.
    pub k_su: Option<T>,
    /// Form of `v_s2` (52).
    pub robust_u: RobustForm,
    /// How `h_u` of (52) is computed: element-wise (default choice),
    /// norm, or a given constant the user vouches for.
    pub h_u_bound: HBound<T>,
    /// `δ_φu3 ≥ 0` of (44)–(45): `|φ̃_uᵀθ| ≤ δ_φu3 ‖x_e‖ + δ_φu4 |z_u|`.
    pub delta_phi_u3: T,
    /// `δ_φu4 ≥ 0` of (44)–(45).
    pub delta_phi_u4: T,
    /// `d_1 > 0` of (55); `None` ⇒ `k`.
    pub d_1: Option<T>,
    /// `0 < d_2 < λ_min(Q_ξ) − k_Q` of (55); `None` ⇒ half the upper limit.
    /// Unused when `x_ξ` is empty (n = 1, n_c = 0).
    pub d_2: Option<T>,
    /// `0 < d_3 < k` of (55); `None` ⇒ `k/2`.
    pub d_3: Option<T>,
    /// A bound on `|∂α_s/∂ξ|` over the operating region, used in (55).
    /// `None` ⇒ computed, which needs constant gains (`h` given); with a
    /// state/time-dependent `h` it must be supplied.
    pub alpha_s_xi_bound: Option<T>,
}

/// What a successful backstepping design guarantees (Theorem 4), in `f64`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[non_exhaustive]
pub struct BacksteppingReport {
    /// The α layer's report (Theorem 3 of the §4 design it reuses).
    pub alpha_layer: DesignReport,
    /// `k_su` used.
    pub k_su: f64,
    /// The smallest `k_su` (55) allows.
    pub k_su_required: f64,
    /// `d_1` used.
    pub d_1: f64,
    /// `d_2` used (0 when x_ξ is empty).
    pub d_2: f64,
    /// `d_3` used.
    pub d_3: f64,
    /// The bound on `|∂α_s/∂ξ|` used in (55).
    pub alpha_s_xi_bound: f64,
    /// λ_V of (56): `min{(λ_min(Q_ξ) − k_Q − d_2)/λ_max(P_ξ), 2(k − d_3), 2d_1}`.
    pub lambda_v: f64,
    /// ε_u.
    pub epsilon_u: f64,
    /// ε_V = ε + ε_u of (56).
    pub epsilon_v: f64,
    /// Final bound `V_st(∞) ≤ ε_V/λ_V`.
    pub predicted_final_vst: f64,
    /// Final bound on `|e_1(∞)|` implied by it (`V_s ≤ V_st`).
    pub predicted_final_e1: f64,
    /// How the partials of α_s are computed.
    pub partials: PartialsMethod,
    /// The form of the α layer's `h` the law uses: with AD partials the
    /// element-wise and norm forms are replaced by their C^∞ counterparts
    /// `smooth_elementwise`, `smooth_norm` (docs/theory.md §5, "A smooth h").
    pub h_form: HForm,
    /// The smoothing η of a smooth `h` (0 otherwise): `h` is at most
    /// `η Σ_i θ_M,i` above the plain form.
    pub h_smoothing: f64,
    /// The conditions of the input layer: ε_u, d_1, d_2, d_3 and (55).
    pub conditions: Conditions,
}

impl BacksteppingReport {
    /// Theorem 4 part A (56):
    /// `V_st(t) ≤ e^{−λ_V t} V_st(0) + (ε_V/λ_V)(1 − e^{−λ_V t})`.
    pub fn vst_envelope(&self, v0: f64, t: f64) -> f64 {
        lyapunov_envelope(self.lambda_v, self.epsilon_v, v0, t)
    }

    /// The bound on `|e_1(t)|` implied by a bound `v` on `V_st(t)`.
    pub fn e1_bound(&self, v: f64) -> f64 {
        self.alpha_layer.e1_bound(v)
    }

    /// Every condition checked: the α layer's, then the input layer's.
    pub fn all_conditions(&self) -> impl Iterator<Item = &Condition> {
        self.alpha_layer
            .conditions
            .as_slice()
            .iter()
            .chain(self.conditions.as_slice().iter())
    }
}

/// `V_st = ½ x_ξᵀP_ξx_ξ + ½ξ² + ½z_u²` of (49).
pub fn lyapunov_value_st<T: Real, NX: Dim>(
    xi_sys: &XiSystem<T, NX>,
    x_c: &[T],
    e: &[T],
    xi: T,
    z_u: T,
) -> T
where
    DefaultAllocator: Allocator<NX, NX> + Allocator<NX>,
{
    xi_sys.lyapunov_value(x_c, e, xi) + c::<T>(0.5) * z_u * z_u
}

/// The backstepping controller of §5: the α-layer controller of §4, the
/// input-layer gains and the partials method `D`. Immutable; its state lives
/// in [`BacksteppingState`].
#[derive(Debug, Clone)]
pub struct Backstepping<T: Real, M, N: Dim, P: Dim, NC: Dim, D>
where
    DefaultAllocator: LawDims<N, P, NC>,
{
    alpha: Controller<T, M, N, P, NC>,
    partials: D,
    k_su: T,
    epsilon_u: T,
    robust_u: RobustForm,
    /// `robust_scale(robust_u, epsilon_u)`: the factor of `v_s2`.
    robust_u_scale: T,
    h_u_bound: HBound<T>,
    fault_input: FaultInput<T>,
}

/// A designed backstepping controller (§5) with what it guarantees and the
/// α layer's error system.
#[derive(Debug, Clone)]
pub struct BacksteppingDesign<T: Real, M, N: Dim, P: Dim, NC: Dim, NX: Dim, D>
where
    DefaultAllocator: LawDims<N, P, NC> + Allocator<NX, NX> + Allocator<NX>,
{
    /// The controller (law (46)) with its partials method `D`.
    pub controller: Backstepping<T, M, N, P, NC, D>,
    /// The conditions checked and the bounds of Theorem 4 (with the α layer's report).
    pub report: BacksteppingReport,
    /// The α layer's error system of (28)–(30).
    pub xi: XiSystem<T, NX>,
}

/// What the backstepping law keeps between steps.
#[derive(Debug, Clone, PartialEq)]
pub struct BacksteppingState<T: Real, P: Dim, NC: Dim>
where
    DefaultAllocator: Allocator<P> + Allocator<NC>,
{
    /// Parameter estimate θ̂ (shared by both layers).
    pub theta_hat: OVector<T, P>,
    /// Compensator state `x_c` of (24).
    pub x_c: OVector<T, NC>,
    /// The last valid `v` (what [`FaultInput::HoldLast`] outputs).
    pub last_v: T,
    /// Number of faulted steps so far.
    pub faults: u64,
}

/// What one step reads.
#[derive(Debug, Clone, Copy)]
pub struct BacksteppingInput<'a, T> {
    /// Time `t`.
    pub t: T,
    /// Measured state `x = [x_1 … x_n]`.
    pub x: &'a [T],
    /// Measured input state `u`.
    pub u: T,
    /// `[y_d, ẏ_d, …, y_d^(n+1)]` (at least n + 2 entries).
    pub y_d: &'a [T],
    /// Tabulated `φ_d(t)`; `None` ⇒ `φ(x_d)` on-line.
    pub phi_d: Option<&'a [T]>,
    /// Tabulated `φ̇_d(t)`; `None` ⇒ [`InputModel::regressor_rate`].
    pub phi_d_dot: Option<&'a [T]>,
}

/// The result of one step: `v` with every term.
#[derive(Debug, Clone, PartialEq)]
pub struct BacksteppingOutput<T: Real, N: Dim, P: Dim, NC: Dim>
where
    DefaultAllocator: LawDims<N, P, NC>,
{
    /// The input `v` applied (the fault value on a fault).
    pub v: T,
    /// `v_f = ∂α_f/∂t − φ_udᵀθ̂`.
    pub v_f: T,
    /// `v_s1` of (46).
    pub v_s1: T,
    /// `v_s2` of (52).
    pub v_s2: T,
    /// `v_s3` of (54) (continuous), or `−φ_dᵀ(θ̂_{k+1} − θ̂_k)/T_s` after [`Backstepping::step`].
    pub v_s3: T,
    /// `z_u = u − α`.
    pub z_u: T,
    /// ξ of (25).
    pub xi: T,
    /// `α = α_f + α_s1 + α_s2` (the desired `u`).
    pub alpha: T,
    /// `u_d = α_f`.
    pub u_d: T,
    /// `∂α_f/∂t = y_d^(n+1) − φ̇_dᵀθ̂`.
    pub d_alpha_f_dt: T,
    /// The part of `α̇` computable from measurements:
    /// `−φ_dᵀθ̂̇ + ∂α_f/∂t + ∂α_s/∂t + (∂α_s/∂x_ξ)ẋ_ξ + (∂α_s/∂ξ)·xi_dot_known`.
    /// The true α̇ adds `(∂α_s/∂ξ)(φ̃ᵀθ − φ_dᵀθ̃ + Δ)`.
    pub alpha_dot_known: T,
    /// The known part of ξ̇ in (39): `z_u − k_s1 ξ − B_ξᵀP_ξx_ξ + α_s2`.
    pub xi_dot_known: T,
    /// Robust gain `h_u` of (52).
    pub h_u: T,
    /// Partials of α_s.
    pub partials: AlphaSGradient<T, N, NC>,
    /// `φ̇_d`.
    pub phi_d_dot: OVector<T, P>,
    /// `φ_ud = φ_u(x_d, u_d)`.
    pub phi_ud: OVector<T, P>,
    /// `ϕ_u = φ_ud − (∂α_s/∂ξ)φ_d` of (48).
    pub varphi_u: OVector<T, P>,
    /// `τ = φ_d ξ + ϕ_u z_u` of (53).
    pub tau: OVector<T, P>,
    /// `dθ̂/dt = Proj(Γτ)`.
    pub theta_hat_dot: OVector<T, P>,
    /// The α layer's terms: `α_f`, `α_s1`, `α_s2`, `h`, `e`, `φ_d` (in `phi`),
    /// `dx_c/dt` (its `u`, `tau` and `theta_hat_dot` belong to §4 and are not used here).
    pub alpha_layer: StepOutput<T, N, P, NC>,
    /// Step outcome (`Ok` or `Fault`).
    pub status: Status,
    /// Scratch for θ̂_{k+1}.
    theta_next: OVector<T, P>,
}

impl<T: Real, N: Dim, P: Dim, NC: Dim> BacksteppingOutput<T, N, P, NC>
where
    DefaultAllocator: LawDims<N, P, NC>,
{
    /// `true` unless the step faulted.
    pub fn is_ok(&self) -> bool {
        !matches!(self.status, Status::Fault(_))
    }
}

fn check_nonneg<T: Real>(param: Param, name: &'static str, v: T) -> Result<(), DesignError> {
    if v.is_finite() && v >= T::zero() {
        Ok(())
    } else {
        Err(DesignError::InvalidValue {
            param,
            name,
            index: None,
            value: to_f64(v),
            rule: "must be finite and >= 0",
        })
    }
}

fn check_finite_opt<T: Real>(
    param: Param,
    name: &'static str,
    v: Option<T>,
) -> Result<(), DesignError> {
    match v {
        Some(x) if !x.is_finite() => Err(DesignError::InvalidValue {
            param,
            name,
            index: None,
            value: to_f64(x),
            rule: "must be finite",
        }),
        _ => Ok(()),
    }
}

/// Shared design of both partials methods; `closed` is the closed-form
/// coefficient set (always computed: it also gives |∂α_s/∂ξ| for constant gains).
#[allow(clippy::type_complexity)] // the design type spelled out, as the docs show it
pub(crate) fn design_with<T, M, N, P, NC, NX, D>(
    model: M,
    spec: BacksteppingSpec<'_, T, P, NC, NX>,
    n_dim: N,
    nx_dim: NX,
    method: PartialsMethod,
    make: impl FnOnce(ClosedForm<T, N, NC>) -> D,
) -> Result<BacksteppingDesign<T, M, N, P, NC, NX, D>, DesignError>
where
    T: Real,
    M: InputModel<T>,
    N: Dim,
    P: Dim,
    NC: Dim,
    NX: Dim,
    DefaultAllocator: LawDims<N, P, NC> + Allocator<NX, NX> + Allocator<NX>,
{
    if spec.alpha.source != RegressorSource::Desired {
        return Err(DesignError::Condition {
            param: Param::Source,
            name: "(44)-(53) backstepping DCARC needs the desired regressor (source = Desired)",
            lhs: 0.0,
            rhs: 1.0,
        });
    }
    // With AD partials h must be differentiable: |φ_d,i| and ‖φ_d‖ are not
    // at φ_d = 0 (‖·‖'s dual part is 0/0 there), so the α layer uses the C^∞
    // dominating forms √(φ² + η²) (docs/theory.md §5, "A smooth h").
    let mut spec = spec;
    if method == PartialsMethod::AutoDiff {
        spec.alpha.gains.h_bound = spec.alpha.gains.h_bound.smoothed(c::<T>(H_SMOOTHING_ETA));
    }
    let h_const = matches!(spec.alpha.gains.h_bound, HBound::Given(_));
    if method == PartialsMethod::ClosedForm && !h_const {
        return Err(DesignError::InvalidValue {
            param: Param::HBound,
            name: "h_bound (closed-form partials of alpha_s)",
            index: None,
            value: f64::NAN,
            rule: "closed-form partials need a constant h (HBound::Given); \
                   with h depending on x or t use autodiff::backstepping_ad (feature std)",
        });
    }
    let g = spec.alpha.gains;
    let eps_u = spec.epsilon_u;
    check_nonneg(Param::DeltaPhiU3, "delta_phi_u3", spec.delta_phi_u3)?;
    check_nonneg(Param::DeltaPhiU4, "delta_phi_u4", spec.delta_phi_u4)?;
    check_finite_opt(Param::KSu, "k_su", spec.k_su)?;
    check_finite_opt(Param::D1, "d_1", spec.d_1)?;
    check_finite_opt(Param::D2, "d_2", spec.d_2)?;
    check_finite_opt(Param::D3, "d_3", spec.d_3)?;
    if let HBound::Given(h) = spec.h_u_bound {
        check_nonneg(Param::HUGiven, "h_u", h)?;
    }
    if let Some(b) = spec.alpha_s_xi_bound {
        check_nonneg(Param::AlphaSXiBound, "alpha_s_xi_bound", b)?;
    }
    if !eps_u.is_finite() {
        return Err(DesignError::InvalidValue {
            param: Param::EpsilonU,
            name: "epsilon_u",
            index: None,
            value: to_f64(eps_u),
            rule: "must be finite and > 0",
        });
    }

    let NormalFormDesign {
        controller: alpha,
        report: alpha_report,
        xi: xs,
    } = normal_form(model, spec.alpha, n_dim, nx_dim)?;
    let nx = nx_dim.value();
    let mut conds = Conditions::default();
    let fail = |conds: &Conditions| conds.first_failure();

    conds.check_ge(
        Param::EpsilonU,
        "(51) epsilon_u > 0",
        to_f64(eps_u),
        0.0,
        true,
    );
    let k = g.k;
    let d_1 = spec.d_1.unwrap_or(k);
    conds.check_ge(Param::D1, "(55) d_1 > 0", to_f64(d_1), 0.0, true);
    let gap = xs.lambda_min_q - xs.k_q; // λ_min(Q_ξ) − k_Q
    let d_2 = if nx > 0 {
        let d_2 = spec.d_2.unwrap_or(gap * c::<T>(0.5));
        conds.check_ge(Param::D2, "(55) d_2 > 0", to_f64(d_2), 0.0, true);
        conds.check_lt(
            Param::D2,
            "(55) d_2 < lambda_min(Q_xi) - k_Q",
            to_f64(d_2),
            to_f64(gap),
        );
        d_2
    } else {
        T::zero()
    };
    let d_3 = spec.d_3.unwrap_or(k * c::<T>(0.5));
    conds.check_ge(Param::D3, "(55) d_3 > 0", to_f64(d_3), 0.0, true);
    conds.check_lt(Param::D3, "(55) d_3 < k", to_f64(d_3), to_f64(k));
    if let Some(f) = fail(&conds) {
        return Err(f);
    }

    // |∂α_s/∂ξ| over the operating region.
    let closed = alpha_s1_coefficients(&alpha.params);
    let a_xi = match (spec.alpha_s_xi_bound, g.h_bound) {
        (Some(b), _) => b,
        (None, HBound::Given(h)) => {
            // ∂α_s2/∂ξ ∈ [s_min, 0]: s_min = −h²/(4ε) (quadratic), −κh²/ε (tanh, at ξ = 0).
            let s_min = match g.robust {
                RobustForm::Quadratic => -h * h / (c::<T>(4.0) * g.epsilon),
                RobustForm::Tanh => -c::<T>(TANH_KAPPA) * h * h / g.epsilon,
                RobustForm::Off => T::zero(),
            };
            let a = closed.d_xi_s1;
            a.abs().max((a + s_min).abs())
        }
        (None, _) => {
            return Err(DesignError::InvalidValue {
                param: Param::AlphaSXiBound,
                name: "alpha_s_xi_bound",
                index: None,
                value: f64::NAN,
                rule: "a bound on |d alpha_s / d xi| over the operating region is required \
                       for (55) when h depends on x or t",
            })
        }
    };

    // (55).
    let c1 = spec.delta_phi_u3 + a_xi * xs.delta_x_xi;
    let c2 = spec.delta_phi_u3 + a_xi * xs.delta_xi;
    let mut required = d_1 + spec.delta_phi_u4 + c2 * c2 / (c::<T>(4.0) * d_3);
    if nx > 0 {
        required += c1 * c1 / (c::<T>(2.0) * d_2);
    }
    let k_su = spec.k_su.unwrap_or(required);
    let name = "(55) k_su >= d_1 + delta_phiu4 + (delta_phiu3 + |da_s/dxi| delta_xxi)^2/(2 d_2) \
                + (delta_phiu3 + |da_s/dxi| delta_xi)^2/(4 d_3)";
    if !conds.check_ge(Param::KSu, name, to_f64(k_su), to_f64(required), false) {
        return Err(DesignError::Condition {
            param: Param::KSu,
            name,
            lhs: to_f64(k_su),
            rhs: to_f64(required),
        });
    }

    // (56).
    let mut lambda_v = (2.0 * (to_f64(k) - to_f64(d_3))).min(2.0 * to_f64(d_1));
    if nx > 0 {
        lambda_v = lambda_v.min(to_f64(gap - d_2) / to_f64(xs.lambda_max_p));
    }
    let epsilon_v = to_f64(g.epsilon) + to_f64(eps_u);
    let vst_final = epsilon_v / lambda_v;
    let report = BacksteppingReport {
        alpha_layer: alpha_report,
        k_su: to_f64(k_su),
        k_su_required: to_f64(required),
        d_1: to_f64(d_1),
        d_2: to_f64(d_2),
        d_3: to_f64(d_3),
        alpha_s_xi_bound: to_f64(a_xi),
        lambda_v,
        epsilon_u: to_f64(eps_u),
        epsilon_v,
        predicted_final_vst: vst_final,
        predicted_final_e1: alpha_report.e1_bound(vst_final),
        partials: method,
        h_form: g.h_bound.form(),
        h_smoothing: to_f64(g.h_bound.smoothing()),
        conditions: conds,
    };
    let ctrl = Backstepping {
        alpha,
        partials: make(closed),
        k_su,
        epsilon_u: eps_u,
        robust_u: spec.robust_u,
        robust_u_scale: robust_scale(spec.robust_u, eps_u),
        h_u_bound: spec.h_u_bound,
        fault_input: FaultInput::HoldLast,
    };
    Ok(BacksteppingDesign {
        controller: ctrl,
        report,
        xi: xs,
    })
}

/// Designs the DCARC backstepping controller of §5 with closed-form partials
/// of α_s (constant gains: `h` must be [`HBound::Given`]; `no_std`).
///
/// Designs the α layer with [`normal_form`] (refusing as it does), then
/// checks and refuses with both sides' numbers: `ε_u > 0`, `d_1 > 0`,
/// `0 < d_2 < λ_min(Q_ξ) − k_Q` (when x_ξ is not empty), `0 < d_3 < k`, and
/// the gain condition (55). Reports λ_V and the Theorem 4 bound (56).
#[allow(clippy::type_complexity)] // the design type spelled out, as the docs show it
pub fn backstepping<T, M, N, P, NC, NX>(
    model: M,
    spec: BacksteppingSpec<'_, T, P, NC, NX>,
    n_dim: N,
    nx_dim: NX,
) -> Result<BacksteppingDesign<T, M, N, P, NC, NX, ClosedForm<T, N, NC>>, DesignError>
where
    T: Real,
    M: InputModel<T>,
    N: Dim,
    P: Dim,
    NC: Dim,
    NX: Dim,
    DefaultAllocator: LawDims<N, P, NC> + Allocator<NX, NX> + Allocator<NX>,
{
    design_with(
        model,
        spec,
        n_dim,
        nx_dim,
        PartialsMethod::ClosedForm,
        |cf| cf,
    )
}

impl<T: Real, M: InputModel<T>, N: Dim, P: Dim, NC: Dim, D> Backstepping<T, M, N, P, NC, D>
where
    DefaultAllocator: LawDims<N, P, NC>,
    D: AlphaSPartials<T, M, N, P, NC>,
{
    /// The α-layer controller (§4 law (33)).
    pub fn alpha_layer(&self) -> &Controller<T, M, N, P, NC> {
        &self.alpha
    }

    /// The partials method and its data.
    pub fn partials(&self) -> &D {
        &self.partials
    }

    /// `k_su`.
    pub fn k_su(&self) -> T {
        self.k_su
    }

    /// `ε_u`.
    pub fn epsilon_u(&self) -> T {
        self.epsilon_u
    }

    /// What `v` to output on a fault.
    pub fn with_fault_input(mut self, fault_input: FaultInput<T>) -> Self {
        self.fault_input = fault_input;
        self
    }

    /// Initial state: θ̂(0) clamped into the box, `x_c(0)` from (27) (ξ(0) = 0),
    /// `last_v = 0`. `x0` is the initial state, `y_d0 = [y_d(0) … y_d^(n−1)(0)]`.
    pub fn initial_state(
        &self,
        theta_hat0: &[T],
        x0: &[T],
        y_d0: &[T],
    ) -> Result<BacksteppingState<T, P, NC>, DesignError> {
        let ControllerState { theta_hat, x_c, .. } =
            self.alpha.initial_state(theta_hat0, x0, y_d0)?;
        Ok(BacksteppingState {
            theta_hat,
            x_c,
            last_v: T::zero(),
            faults: 0,
        })
    }

    /// A zeroed output buffer (allocates only for dynamic dimensions; create
    /// it once, outside the loop).
    pub fn new_output(&self) -> BacksteppingOutput<T, N, P, NC> {
        let prm = &self.alpha.params;
        let pdim = prm.theta_box.theta_min().shape_generic().0;
        let ndim = prm.l.shape_generic().0;
        let ncdim = prm.comp.b.shape_generic().0;
        let z = T::zero();
        let pv = || OVector::<T, P>::zeros_generic(pdim, U1);
        BacksteppingOutput {
            v: z,
            v_f: z,
            v_s1: z,
            v_s2: z,
            v_s3: z,
            z_u: z,
            xi: z,
            alpha: z,
            u_d: z,
            d_alpha_f_dt: z,
            alpha_dot_known: z,
            xi_dot_known: z,
            h_u: z,
            partials: AlphaSGradient::zeros(ndim, ncdim),
            phi_d_dot: pv(),
            phi_ud: pv(),
            varphi_u: pv(),
            tau: pv(),
            theta_hat_dot: pv(),
            alpha_layer: self.alpha.new_output(),
            status: Status::Ok,
            theta_next: pv(),
        }
    }

    fn fault(
        &self,
        state: &BacksteppingState<T, P, NC>,
        out: &mut BacksteppingOutput<T, N, P, NC>,
        f: Fault,
    ) {
        let z = T::zero();
        out.v = self.fault_input.output(state.last_v, None);
        out.v_f = z;
        out.v_s1 = z;
        out.v_s2 = z;
        out.v_s3 = z;
        out.z_u = z;
        out.xi = z;
        out.alpha = z;
        out.u_d = z;
        out.d_alpha_f_dt = z;
        out.alpha_dot_known = z;
        out.xi_dot_known = z;
        out.h_u = z;
        out.partials.fill_zero();
        out.tau.fill(z);
        out.theta_hat_dot.fill(z);
        out.alpha_layer.x_c_dot.fill(z);
        out.status = Status::Fault(f);
    }

    /// Evaluates the continuous-time law (46) at the current state without
    /// changing it: `v` with every term, τ, `dθ̂/dt = Proj(Γτ)` and (in
    /// `alpha_layer.x_c_dot`) `dx_c/dt`. Allocation-free.
    ///
    /// Wrong slice lengths, non-finite inputs or a non-finite result give
    /// `out.status = Status::Fault(..)`, `out.v` from the [`FaultInput`]
    /// policy and zero derivatives.
    pub fn evaluate(
        &self,
        state: &BacksteppingState<T, P, NC>,
        input: &BacksteppingInput<'_, T>,
        out: &mut BacksteppingOutput<T, N, P, NC>,
    ) {
        let prm = &self.alpha.params;
        let model = &self.alpha.model;
        let n = prm.l.len();
        let p = prm.theta_box.len();
        if input.x.len() != n
            || input.y_d.len() < n + 2
            || input.phi_d.is_some_and(|s| s.len() != p)
            || input.phi_d_dot.is_some_and(|s| s.len() != p)
        {
            return self.fault(state, out, Fault::BadInputLength);
        }
        if !input.u.is_finite() || !input.x.iter().all(|v| v.is_finite()) {
            return self.fault(state, out, Fault::NonFiniteMeasurement);
        }
        if !input.t.is_finite() || !input.y_d[..n + 2].iter().all(|v| v.is_finite()) {
            return self.fault(state, out, Fault::NonFiniteReference);
        }

        // The α layer (33): e, ξ, φ_d, α_f, α_s1, α_s2, h, ẋ_c.
        self.alpha.evaluate_parts::<true>(
            &state.theta_hat,
            &state.x_c,
            T::zero(),
            &StepInput {
                t: input.t,
                x: input.x,
                y_d: &input.y_d[..=n],
                phi_d: input.phi_d,
            },
            &mut out.alpha_layer,
        );
        if let Status::Fault(f) = out.alpha_layer.status {
            return self.fault(state, out, f);
        }
        let a = &out.alpha_layer;
        let theta_hat = state.theta_hat.as_slice();
        let x_d = &input.y_d[..n];
        let x_d_dot = &input.y_d[1..=n];
        let xi = a.xi;
        let alpha = a.alpha;
        let alpha_f = a.alpha_f;
        let z_u = input.u - alpha;

        // φ̇_d and ∂α_f/∂t = y_d^(n+1) − φ̇_dᵀθ̂.
        match input.phi_d_dot {
            Some(table) => out.phi_d_dot.as_mut_slice().copy_from_slice(table),
            None => model.regressor_rate(x_d, x_d_dot, out.phi_d_dot.as_mut_slice()),
        }
        if !out.phi_d_dot.iter().all(|v| v.is_finite()) {
            return self.fault(state, out, Fault::NonFiniteRegressor);
        }
        let mut phid_dot_theta = T::zero();
        for i in 0..p {
            phid_dot_theta += out.phi_d_dot[i] * theta_hat[i];
        }
        let d_alpha_f_dt = input.y_d[n + 1] - phid_dot_theta;

        // u_d = α_f, φ_ud = φ_u(x_d, u_d), v_f = ∂α_f/∂t − φ_udᵀθ̂.
        let u_d = alpha_f;
        model.input_regressor(x_d, u_d, out.phi_ud.as_mut_slice());
        if !out.phi_ud.iter().all(|v| v.is_finite()) {
            return self.fault(state, out, Fault::NonFiniteRegressor);
        }
        let mut phi_ud_theta = T::zero();
        for i in 0..p {
            phi_ud_theta += out.phi_ud[i] * theta_hat[i];
        }
        let v_f = d_alpha_f_dt - phi_ud_theta;

        // Partials of α_s.
        let point = AlphaSPoint {
            t: input.t,
            x_d,
            x_d_dot,
            x_c: state.x_c.as_slice(),
            e: a.e.as_slice(),
            xi,
            phi_d: a.phi.as_slice(),
            phi_d_dot: out.phi_d_dot.as_slice(),
            h: a.h,
        };
        if !self
            .partials
            .alpha_s_partials(prm, model, &point, &mut out.partials)
        {
            return self.fault(state, out, Fault::NonFiniteOutput);
        }
        let gr = &out.partials;
        let a = &out.alpha_layer;
        let e = a.e.as_slice();

        // (∂α_s/∂x_ξ) ẋ_ξ with ẋ_ξ = A_ξx_ξ + B_ξξ = [A_c x_c + B_c e_1; e_2 … e_n].
        let mut d_xxi = T::zero();
        for j in 0..state.x_c.len() {
            d_xxi += gr.d_x_c[j] * a.x_c_dot[j];
        }
        for i in 0..n - 1 {
            d_xxi += gr.d_e[i] * e[i + 1];
        }
        // The known part of ξ̇ (39): z_u − k_s1 ξ − B_ξᵀP_ξx_ξ + α_s2.
        let mut cross = T::zero();
        for j in 0..state.x_c.len() {
            cross += prm.pb_c[j] * state.x_c[j];
        }
        for i in 0..n {
            cross += prm.pb_e[i] * e[i];
        }
        let xi_dot_known = z_u - prm.k_s1 * xi - cross + a.alpha_s2;
        let v_s1 = -self.k_su * z_u - xi + gr.d_t + d_xxi + gr.d_xi * xi_dot_known;

        // ϕ_u (48) and v_s2 (52) with h_u ≥ |ϕ_uᵀθ̃| + δ_u + |∂α_s/∂ξ| δ.
        let d_xi = gr.d_xi;
        for i in 0..p {
            out.varphi_u[i] = out.phi_ud[i] - d_xi * a.phi[i];
        }
        let delta = model.delta_bound(input.t, input.x);
        let delta_u = model.input_delta_bound(input.t, input.x, input.u);
        let h_u = h_value(
            self.h_u_bound,
            out.varphi_u.as_slice(),
            |i| prm.theta_box.theta_m(i),
            delta_u + d_xi.abs() * delta,
        );
        let v_s2 = robust_term_scaled(self.robust_u, h_u, z_u, self.robust_u_scale);

        // τ = φ_d ξ + ϕ_u z_u (53), dθ̂/dt = Proj(Γτ), v_s3 = −φ_dᵀ Proj(Γτ) (54).
        let gamma = prm.gamma.diagonal();
        let mut v_s3 = T::zero();
        for i in 0..p {
            let t = a.phi[i] * xi + out.varphi_u[i] * z_u;
            out.tau[i] = t;
            let th = prm.theta_box.proj_element(i, theta_hat[i], gamma[i] * t);
            out.theta_hat_dot[i] = th;
            v_s3 -= a.phi[i] * th;
        }
        let v = v_f + v_s1 + v_s2 + v_s3;
        let alpha_dot_known = v_s3 + d_alpha_f_dt + gr.d_t + d_xxi + d_xi * xi_dot_known;
        if !(v.is_finite() && out.tau.iter().all(|t| t.is_finite())) {
            return self.fault(state, out, Fault::NonFiniteOutput);
        }
        out.v = v;
        out.v_f = v_f;
        out.v_s1 = v_s1;
        out.v_s2 = v_s2;
        out.v_s3 = v_s3;
        out.z_u = z_u;
        out.xi = xi;
        out.alpha = alpha;
        out.u_d = u_d;
        out.d_alpha_f_dt = d_alpha_f_dt;
        out.alpha_dot_known = alpha_dot_known;
        out.xi_dot_known = xi_dot_known;
        out.h_u = h_u;
        out.status = Status::Ok;
    }

    /// One sampled-data step: [`Self::evaluate`], then the clamped update
    /// `θ̂_{k+1} = clamp(θ̂_k + T_s Γ τ_k)` with the consistent
    /// `v_s3 = −φ_dᵀ(θ̂_{k+1} − θ̂_k)/T_s` (so `v` changes accordingly), and
    /// `x_c ← x_c + T_s ẋ_c`. Returns `out.v`. On a fault the state is left
    /// untouched except the fault counter. Allocation-free.
    pub fn step(
        &self,
        state: &mut BacksteppingState<T, P, NC>,
        input: &BacksteppingInput<'_, T>,
        ts: T,
        out: &mut BacksteppingOutput<T, N, P, NC>,
    ) -> T {
        self.evaluate(state, input, out);
        if !out.is_ok() {
            state.faults += 1;
            return out.v;
        }
        let prm = &self.alpha.params;
        let gamma = prm.gamma.diagonal();
        let p = state.theta_hat.len();
        for i in 0..p {
            out.theta_next[i] = state.theta_hat[i] + ts * gamma[i] * out.tau[i];
        }
        prm.theta_box.clamp_in_place(out.theta_next.as_mut_slice());
        let phi_d = &out.alpha_layer.phi;
        let mut v_s3 = T::zero();
        for i in 0..p {
            v_s3 -= phi_d[i] * (out.theta_next[i] - state.theta_hat[i]) / ts;
        }
        let v = out.v_f + out.v_s1 + out.v_s2 + v_s3;
        if !v.is_finite() {
            self.fault(state, out, Fault::NonFiniteOutput);
            state.faults += 1;
            return out.v;
        }
        out.v_s3 = v_s3;
        out.v = v;
        state.theta_hat.copy_from(&out.theta_next);
        for j in 0..state.x_c.len() {
            state.x_c[j] += ts * out.alpha_layer.x_c_dot[j];
        }
        state.last_v = v;
        v
    }
}

/// The backstepping law's step shape: [`BacksteppingInput`] in, `v` (one
/// entry) applied.
impl<T: Real, M: InputModel<T>, N: Dim, P: Dim, NC: Dim, D> crate::step::SampledControl<T>
    for Backstepping<T, M, N, P, NC, D>
where
    DefaultAllocator: LawDims<N, P, NC>,
    D: AlphaSPartials<T, M, N, P, NC>,
{
    type State = BacksteppingState<T, P, NC>;
    type Input<'a> = BacksteppingInput<'a, T>;
    type Output = BacksteppingOutput<T, N, P, NC>;

    fn new_output(&self) -> Self::Output {
        Backstepping::new_output(self)
    }

    fn evaluate(
        &self,
        state: &Self::State,
        input: &BacksteppingInput<'_, T>,
        out: &mut Self::Output,
    ) {
        Backstepping::evaluate(self, state, input, out)
    }

    fn step(
        &self,
        state: &mut Self::State,
        input: &BacksteppingInput<'_, T>,
        ts: T,
        out: &mut Self::Output,
    ) -> Status {
        Backstepping::step(self, state, input, ts, out);
        out.status
    }

    fn applied<'o>(&self, out: &'o Self::Output) -> &'o [T] {
        core::slice::from_ref(&out.v)
    }
}
