//! The options, gains and validated parameters of the law, and THE generic
//! `α_s = α_s1 + α_s2` of (33) that the §2–4 law and the §5 backstepping law share.

use crate::param::{AdaptationRate, ParamBox};
use crate::robust::{h_value_with, robust_term_scaled, HBound, RobustForm};
use crate::scalar::Real;
use crate::step::FaultInput;
use nalgebra::{allocator::Allocator, DefaultAllocator, Dim, OMatrix, OVector, U1};

/// The allocator bounds every law needs, in one name.
pub trait LawDims<N: Dim, P: Dim, NC: Dim>:
    Allocator<N> + Allocator<P> + Allocator<NC> + Allocator<NC, NC>
{
}

impl<N: Dim, P: Dim, NC: Dim> LawDims<N, P, NC> for DefaultAllocator where
    DefaultAllocator: Allocator<N> + Allocator<P> + Allocator<NC> + Allocator<NC, NC>
{
}

/// Which regressor the model compensation, `h` and τ use.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum RegressorSource {
    /// DCARC: the desired regressor `φ_d(t) = φ(x_d(t))` (eqs. (11), (33)),
    /// computed on-line from the reference or read from an off-line table.
    Desired,
    /// ARC: the regressor of the measured state `φ(x)` (eqs. (6), (8)).
    Measured,
}

/// How the first-order DCARC obtains `δ_φ` of eq. (10), `|φ̃ᵀθ| ≤ δ_φ |z|`.
///
/// Only meaningful for `n = 1` without compensator; the normal-form design
/// takes the constant vector bound of eq. (23) instead.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum DeltaPhi<T> {
    /// Option 1, a constant: a Lipschitz bound valid on the operating region.
    /// Folded into the constant `k_s1 = k + δ_φ` at design time.
    Constant(T),
    /// Option 2, computed on-line from the regressor and the box:
    /// `δ_φ = Σ_i |φ_i(x) − φ_i(x_d)| θ̄_i / |z|` — the smallest valid value,
    /// but it evaluates φ(x) on-line, which DCARC otherwise avoids.
    Computed,
    /// Options 1 (user function) and 3 (closed-form catalogue bound), from
    /// [`Model::delta_phi`](crate::Model::delta_phi).
    Model,
}

/// Gains and options of the law (everything but the plant structure).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gains<T> {
    /// Desired exponential convergence rate `k > 0` of Theorems 1–3.
    pub k: T,
    /// Robust-performance level `ε > 0` of (7)/(13)/(35).
    pub epsilon: T,
    /// Linear feedback gain `k_s1`; `None` ⇒ the smallest value the design
    /// conditions (12)/(34) allow.
    pub k_s1: Option<T>,
    /// Form of `u_s2`.
    pub robust: RobustForm,
    /// How `h` is computed.
    pub h_bound: HBound<T>,
}

impl<T: Real> Gains<T> {
    /// `k`, `ε`, tanh robust term, element-wise `h`, minimal `k_s1`.
    pub fn new(k: T, epsilon: T) -> Self {
        Self {
            k,
            epsilon,
            k_s1: None,
            robust: RobustForm::Tanh,
            h_bound: HBound::Elementwise,
        }
    }
}

/// The dynamic compensator `ẋ_c = A_c x_c + B_c e_1`, `y_c = C_c x_c` of eq. (24).
#[derive(Debug, Clone, PartialEq)]
pub struct Compensator<T: Real, NC: Dim>
where
    DefaultAllocator: Allocator<NC> + Allocator<NC, NC>,
{
    /// `A_c` (n_c × n_c).
    pub a: OMatrix<T, NC, NC>,
    /// `B_c` (n_c × 1).
    pub b: OVector<T, NC>,
    /// `C_cᵀ` (C_c is 1 × n_c).
    pub c: OVector<T, NC>,
}

impl<T: Real, NC: Dim> Compensator<T, NC>
where
    DefaultAllocator: Allocator<NC> + Allocator<NC, NC>,
{
    /// No compensator (`n_c = 0`). `nc` must be zero (`Const<0>` or `Dyn(0)`).
    pub fn none(nc: NC) -> Self {
        Self {
            a: OMatrix::zeros_generic(nc, nc),
            b: OVector::zeros_generic(nc, U1),
            c: OVector::zeros_generic(nc, U1),
        }
    }

    /// Number of compensator states `n_c`.
    pub fn len(&self) -> usize {
        self.b.len()
    }

    /// `true` when there is no compensator.
    pub fn is_empty(&self) -> bool {
        self.b.is_empty()
    }
}

/// The immutable, validated parameters of the law. Built by the design
/// functions of [`crate::design`], which check the paper's conditions.
#[derive(Debug, Clone, PartialEq)]
pub struct LawParams<T: Real, N: Dim, P: Dim, NC: Dim>
where
    DefaultAllocator: LawDims<N, P, NC>,
{
    pub(crate) source: RegressorSource,
    pub(crate) theta_box: ParamBox<T, P>,
    pub(crate) gamma: AdaptationRate<T, P>,
    /// `[l_1, …, l_{n−1}, 1]`: ξ = lᵀe + C_c x_c.
    pub(crate) l: OVector<T, N>,
    pub(crate) comp: Compensator<T, NC>,
    /// `A_cᵀ C_cᵀ`, so that `C_c A_c x_c = ca·x_c`.
    pub(crate) ca: OVector<T, NC>,
    /// `C_c B_c`.
    pub(crate) cb: T,
    /// The `x_c` part of `P_ξ B_ξ`.
    pub(crate) pb_c: OVector<T, NC>,
    /// The `ē` part of `P_ξ B_ξ`, padded with a trailing zero to length n.
    pub(crate) pb_e: OVector<T, N>,
    pub(crate) k_s1: T,
    /// `robust_scale(gains.robust, gains.epsilon)`: the factor of `u_s2`.
    pub(crate) robust_scale: T,
    pub(crate) delta_phi: Option<DeltaPhi<T>>,
    pub(crate) gains: Gains<T>,
    pub(crate) projection: bool,
    pub(crate) u_limits: Option<(T, T)>,
    pub(crate) fault_input: FaultInput<T>,
}

/// The terms of `α_s = α_s1 + α_s2` of (33), in any scalar `S`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct AlphaS<S> {
    /// `α_s1`.
    pub(crate) alpha_s1: S,
    /// `α_s2`.
    pub(crate) alpha_s2: S,
    /// The robust gain `h` used by `α_s2`.
    pub(crate) h: S,
}

impl<T: Real, N: Dim, P: Dim, NC: Dim> LawParams<T, N, P, NC>
where
    DefaultAllocator: LawDims<N, P, NC>,
{
    /// `α_s = α_s1 + α_s2` of (33) — THE implementation, generic over the
    /// scalar `S` so that the same code runs in `T` (the law of §2–4) and in
    /// dual numbers over `T` (the exact partial derivatives that the
    /// backstepping law of §5 needs). `lift` embeds the design constants into
    /// `S`; `x_c(j)`, `e(i)` (i < n), `phi(i)` (i < p) read the arguments;
    /// `extra` is the on-line `−δ_φ ξ` term of the first-order DCARC (12)
    /// (zero otherwise); `delta ≥ |Δ|` is the bound of A1.
    ///
    /// ```text
    /// α_s1 = −k_s1 ξ − C_c(A_c x_c + B_c e_1) − L̄ᵀ[e_2 … e_n]ᵀ − B_ξᵀP_ξ x_ξ + extra
    /// α_s2 = −h tanh(0.2785 h ξ/ε)  or  −h² ξ/(4ε),   h from (14)/(36)
    /// ```
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub(crate) fn alpha_s<S: Real>(
        &self,
        lift: impl Fn(T) -> S,
        x_c: impl Fn(usize) -> S,
        e: impl Fn(usize) -> S,
        xi: S,
        extra: S,
        phi: impl Fn(usize) -> S,
        delta: S,
    ) -> AlphaS<S> {
        let n = self.l.len();
        let nc = self.comp.len();
        // C_c(A_c x_c + B_c e_1)
        let mut comp_rate = S::zero();
        for j in 0..nc {
            comp_rate += lift(self.ca[j]) * x_c(j);
        }
        if nc > 0 {
            comp_rate += lift(self.cb) * e(0);
        }
        // L̄ᵀ[e_2 … e_n]
        let mut lbar_de = S::zero();
        for i in 0..n - 1 {
            lbar_de += lift(self.l[i]) * e(i + 1);
        }
        // B_ξᵀ P_ξ x_ξ
        let mut cross = S::zero();
        for j in 0..nc {
            cross += lift(self.pb_c[j]) * x_c(j);
        }
        // (pb_e[n − 1] is the zero padding: x_ξ = [x_c, ē], ē = e_1..e_{n−1}.)
        for i in 0..n - 1 {
            cross += lift(self.pb_e[i]) * e(i);
        }
        let alpha_s1 = -lift(self.k_s1) * xi - comp_rate - lbar_de - cross + extra;

        let bound = match self.gains.h_bound {
            HBound::Elementwise => HBound::Elementwise,
            HBound::Norm => HBound::Norm,
            HBound::Given(h) => HBound::Given(lift(h)),
            HBound::SmoothElementwise(eta) => HBound::SmoothElementwise(lift(eta)),
            HBound::SmoothNorm(eta) => HBound::SmoothNorm(lift(eta)),
        };
        let h = h_value_with(
            bound,
            self.theta_box.len(),
            phi,
            |i| lift(self.theta_box.theta_m(i)),
            delta,
        );
        let alpha_s2 = robust_term_scaled(self.gains.robust, h, xi, lift(self.robust_scale));
        AlphaS {
            alpha_s1,
            alpha_s2,
            h,
        }
    }
}
