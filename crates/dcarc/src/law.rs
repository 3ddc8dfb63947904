//! The ARC / DCARC control law for the normal form (22) — eqs. (6)–(8),
//! (11)–(12) and (25)–(33) — in one implementation.
//!
//! The first-order laws of §2–3 are the case `n = 1` without compensator
//! (`ξ = z`); ARC (§2) and DCARC (§3–4) differ only in the regressor the law
//! uses ([`RegressorSource`]); DRC is the same law with Γ = 0.
//!
//! ```text
//! e     = x − x_d,                x_d = [y_d, ẏ_d, …, y_d^(n−1)]
//! ξ     = L̄ᵀ ē_(n−1) + e_n + C_c x_c                                   (25)
//! φ_u   = φ_d(t) = φ(x_d(t))  (DCARC)   or   φ(x)  (ARC)
//! u     = α = α_f + α_s1 + α_s2                                        (33)
//! α_f   = y_d^(n) − φ_uᵀ θ̂                                             (6)/(11)/(33)
//! α_s1  = −k_s1 ξ − C_c(A_c x_c + B_c e_1) − L̄ᵀ[e_2 … e_n]ᵀ − B_ξᵀP_ξ x_ξ
//!         (− δ_φ(x,t) ξ for the on-line δ_φ options of the first-order DCARC, (12))
//! α_s2  = −h tanh(0.2785 h ξ/ε)  or  −h² ξ/(4ε),   h = Σ|φ_u,i| θ_M,i + δ  (14)–(16), (36)
//! τ     = φ_u ξ                                                         (8)/(11)/(33)
//! dθ̂/dt = Proj_θ̂(Γ τ)                                                  (3)–(4)
//! dx_c/dt = A_c x_c + B_c e_1                                           (24)
//! ```
//!
//! | code            | symbol          | where       |
//! |-----------------|-----------------|-------------|
//! | `theta_hat`     | θ̂               | (3)         |
//! | `x_c`           | x_c             | (24)        |
//! | `xi`            | ξ (= z for n=1) | (25)        |
//! | `alpha_f`       | α_f (= u_f)     | (6), (11), (33) |
//! | `alpha_s1`      | α_s1 (= u_s1)   | (6), (12), (33) |
//! | `alpha_s2`      | α_s2 (= u_s2)   | (15), (16), (36) |
//! | `tau`           | τ               | (8), (11), (33) |
//! | `phi`           | φ_d or φ(x)     | (10), (11)  |
//! | `k_s1`          | k_s1            | (12), (34)  |
//!
//! Sampled-data use (docs/theory.md §1, §6): [`Controller::step`] evaluates the law
//! and then applies the discrete updates
//! `θ̂_{k+1} = clamp(θ̂_k + T_s Γ τ_k, θ_min, θ_max)` and
//! `x_c,k+1 = x_c,k + T_s (A_c x_c,k + B_c e_1,k)`.
//! Continuous-time use: [`Controller::evaluate`] returns `dθ̂/dt` and
//! `dx_c/dt` for an integrator to integrate with the plant.

use crate::error::{DesignError, Param};
use crate::model::Model;
use crate::param::{AdaptationRate, ParamBox};
use crate::robust::{h_value_with, robust_term_scaled, HBound, RobustForm};
use crate::scalar::{to_f64, Real};
pub use crate::step::{Fault, FaultInput, Status, StepInput};
#[cfg(feature = "std")]
use nalgebra::Dyn;
use nalgebra::{allocator::Allocator, DefaultAllocator, Dim, OMatrix, OVector, U1};

#[cfg(feature = "std")]
/// A copy of `x` as a dynamically sized vector (outside any generic
/// allocator bounds, which would otherwise capture the inference).
fn dyn_vector<T: Real>(x: &[T]) -> OVector<T, Dyn> {
    OVector::<T, Dyn>::from_column_slice(x)
}

#[cfg(feature = "std")]
/// A copy of the column-major `x` as a dynamically sized `rows × cols` matrix.
fn dyn_matrix<T: Real>(rows: usize, cols: usize, x: &[T]) -> OMatrix<T, Dyn, Dyn> {
    OMatrix::<T, Dyn, Dyn>::from_column_slice(rows, cols, x)
}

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
    /// [`Model::delta_phi`].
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

/// Everything the law keeps between steps. Clone it, reset it, log it.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerState<T: Real, P: Dim, NC: Dim>
where
    DefaultAllocator: Allocator<P> + Allocator<NC>,
{
    /// Parameter estimate θ̂.
    pub theta_hat: OVector<T, P>,
    /// Compensator state `x_c` of eq. (24).
    pub x_c: OVector<T, NC>,
    /// The last valid control `u` (what [`FaultInput::HoldLast`] outputs).
    pub last_u: T,
    /// Number of faulted steps so far.
    pub faults: u64,
}

/// The result of one step: `u` with every term, as the `pid` crate does.
#[derive(Debug, Clone, PartialEq)]
pub struct StepOutput<T: Real, N: Dim, P: Dim, NC: Dim>
where
    DefaultAllocator: LawDims<N, P, NC>,
{
    /// Control input actually applied (after saturation or fault handling).
    pub u: T,
    /// Unsaturated law output `α = α_f + α_s1 + α_s2`.
    pub alpha: T,
    /// Model compensation `α_f` (= `u_f`).
    pub alpha_f: T,
    /// Linear robust feedback `α_s1` (= `u_s1`).
    pub alpha_s1: T,
    /// Nonlinear robust feedback `α_s2` (= `u_s2`).
    pub alpha_s2: T,
    /// ξ of eq. (25) (= z for n = 1 without compensator).
    pub xi: T,
    /// Tracking error `e = x − x_d` (e_1 = z).
    pub e: OVector<T, N>,
    /// Effective linear gain used this step (k_s1 plus an on-line δ_φ).
    pub k_s1: T,
    /// δ_φ used this step (first-order DCARC), else 0.
    pub delta_phi: T,
    /// Robust gain `h`.
    pub h: T,
    /// Regressor used (φ_d or φ(x)).
    pub phi: OVector<T, P>,
    /// Adaptation function τ.
    pub tau: OVector<T, P>,
    /// `dθ̂/dt = Proj(Γτ)` (continuous time).
    pub theta_hat_dot: OVector<T, P>,
    /// `dx_c/dt = A_c x_c + B_c e_1`.
    pub x_c_dot: OVector<T, NC>,
    /// Step outcome.
    pub status: Status,
    /// Scratch: φ(x) for the on-line δ_φ option.
    phi_aux: OVector<T, P>,
}

impl<T: Real, N: Dim, P: Dim, NC: Dim> StepOutput<T, N, P, NC>
where
    DefaultAllocator: LawDims<N, P, NC>,
{
    /// `true` unless the step faulted.
    pub fn is_ok(&self) -> bool {
        !matches!(self.status, Status::Fault(_))
    }
}

/// The ARC/DCARC controller: a model (regressor and bounds) plus validated
/// parameters. Immutable; its state lives in [`ControllerState`].
#[derive(Debug, Clone)]
pub struct Controller<T: Real, M, N: Dim, P: Dim, NC: Dim>
where
    DefaultAllocator: LawDims<N, P, NC>,
{
    pub(crate) model: M,
    pub(crate) params: LawParams<T, N, P, NC>,
}

impl<T: Real, M: Model<T>, N: Dim, P: Dim, NC: Dim> Controller<T, M, N, P, NC>
where
    DefaultAllocator: LawDims<N, P, NC>,
{
    /// The model the controller was designed for.
    pub fn model(&self) -> &M {
        &self.model
    }

    /// Plant order `n`.
    pub fn order(&self) -> usize {
        self.params.l.len()
    }

    /// Number of parameters `p`.
    pub fn num_params(&self) -> usize {
        self.params.theta_box.len()
    }

    /// Number of compensator states `n_c`.
    pub fn compensator_len(&self) -> usize {
        self.params.comp.len()
    }

    /// The parameter box.
    pub fn theta_box(&self) -> &ParamBox<T, P> {
        &self.params.theta_box
    }

    /// The adaptation rate Γ.
    pub fn gamma(&self) -> &AdaptationRate<T, P> {
        &self.params.gamma
    }

    /// The gains the controller was designed with.
    pub fn gains(&self) -> &Gains<T> {
        &self.params.gains
    }

    /// The constant part of the linear gain `k_s1`.
    pub fn k_s1(&self) -> T {
        self.params.k_s1
    }

    /// ARC or DCARC.
    pub fn source(&self) -> RegressorSource {
        self.params.source
    }

    /// `L̄ = [l_1 … l_{n−1}]`.
    pub fn l_bar(&self) -> &[T] {
        let n = self.order();
        &self.params.l.as_slice()[..n - 1]
    }

    /// The compensator.
    pub fn compensator(&self) -> &Compensator<T, NC> {
        &self.params.comp
    }

    /// A copy of the controller with a different adaptation rate (the robust
    /// part is unchanged, so the design conditions still hold).
    pub fn with_gamma(&self, gamma: AdaptationRate<T, P>) -> Self
    where
        M: Clone,
    {
        let mut c = self.clone();
        c.params.gamma = gamma;
        c
    }

    /// The same controller with dynamic dimensions (`Dyn` for `n`, `p` and
    /// `n_c`), e.g. to keep controllers of different sizes behind one type,
    /// as a simulator reading them from files does. Copies the parameters;
    /// the law then performs the same floating-point operations.
    #[cfg(feature = "std")]
    pub fn into_dyn(self) -> Controller<T, M, Dyn, Dyn, Dyn> {
        let p = self.params;
        let nc = p.comp.len();
        let comp = Compensator::<T, Dyn> {
            a: dyn_matrix(nc, nc, p.comp.a.as_slice()),
            b: dyn_vector(p.comp.b.as_slice()),
            c: dyn_vector(p.comp.c.as_slice()),
        };
        let params = LawParams::<T, Dyn, Dyn, Dyn> {
            source: p.source,
            theta_box: p.theta_box.to_dyn(),
            gamma: p.gamma.to_dyn(),
            l: dyn_vector(p.l.as_slice()),
            comp,
            ca: dyn_vector(p.ca.as_slice()),
            cb: p.cb,
            pb_c: dyn_vector(p.pb_c.as_slice()),
            pb_e: dyn_vector(p.pb_e.as_slice()),
            k_s1: p.k_s1,
            robust_scale: p.robust_scale,
            delta_phi: p.delta_phi,
            gains: p.gains,
            projection: p.projection,
            u_limits: p.u_limits,
            fault_input: p.fault_input,
        };
        Controller::<T, M, Dyn, Dyn, Dyn> {
            model: self.model,
            params,
        }
    }

    /// The same validated law with another model of the same structure: the
    /// regressor φ and bound δ come from `model` from now on; every gain, the
    /// box, Γ, L̄ and the compensator stay as designed.
    ///
    /// For a model that has no closed form the design could read (a regressor
    /// written in another language, say): design with a stand-in of the same
    /// length, then swap. The caller keeps what the design assumed about the
    /// model true — the bound δ the stand-in reported and, for a δ_φ taken from
    /// the model ([`DeltaPhi::Model`]), the new model's `delta_phi`.
    /// Refused when the numbers of parameters differ.
    pub fn with_model<M2: Model<T>>(
        self,
        model: M2,
    ) -> Result<Controller<T, M2, N, P, NC>, DesignError> {
        let (expected, found) = (self.num_params(), model.num_params());
        if expected != found {
            return Err(DesignError::Dimension {
                name: "model parameters (length of phi)",
                expected,
                found,
            });
        }
        Ok(Controller {
            model,
            params: self.params,
        })
    }

    /// Actuator limits `(u_min, u_max)`; `None` removes them.
    pub fn with_input_limits(mut self, limits: Option<(T, T)>) -> Result<Self, DesignError> {
        if let Some((lo, hi)) = limits {
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(DesignError::Condition {
                    param: Param::ULimits,
                    name: "input limits: u_min < u_max, both finite",
                    lhs: to_f64(lo),
                    rhs: to_f64(hi),
                });
            }
        }
        self.params.u_limits = limits;
        Ok(self)
    }

    /// What `u` to output on a fault.
    pub fn with_fault_input(mut self, fault_input: FaultInput<T>) -> Self {
        self.params.fault_input = fault_input;
        self
    }

    /// Disables the projection (plain adaptive-control baseline only: θ̂ may
    /// then leave the box and none of the theorems apply).
    pub fn without_projection(mut self) -> Self {
        self.params.projection = false;
        self
    }

    /// Initial state with θ̂(0) = `theta_hat0` (clamped into the box) and
    /// `x_c(0)` from eq. (27): the minimum-norm `x_c(0)` with
    /// `C_c x_c(0) = −(L̄ᵀē(0) + e_n(0))`, so that ξ(0) = 0. With no
    /// compensator (or C_c = 0), `x_c(0) = 0`.
    ///
    /// `x0` is the initial state, `y_d0 = [y_d(0), …, y_d^(n−1)(0)]`.
    pub fn initial_state(
        &self,
        theta_hat0: &[T],
        x0: &[T],
        y_d0: &[T],
    ) -> Result<ControllerState<T, P, NC>, DesignError> {
        let p = self.num_params();
        let n = self.order();
        if theta_hat0.len() != p {
            return Err(DesignError::Dimension {
                name: "theta_hat0 length",
                expected: p,
                found: theta_hat0.len(),
            });
        }
        if x0.len() != n || y_d0.len() < n {
            return Err(DesignError::Dimension {
                name: "initial state length",
                expected: n,
                found: x0.len().min(y_d0.len()),
            });
        }
        for (i, &v) in theta_hat0.iter().enumerate() {
            if !v.is_finite() {
                return Err(DesignError::InvalidValue {
                    param: Param::ThetaHat0,
                    name: "theta_hat0",
                    index: Some(i),
                    value: to_f64(v),
                    rule: "must be finite",
                });
            }
        }
        let pdim = self.params.theta_box.theta_min().shape_generic().0;
        let ncdim = self.params.comp.b.shape_generic().0;
        let mut theta_hat =
            OVector::<T, P>::from_iterator_generic(pdim, U1, theta_hat0.iter().copied());
        self.params
            .theta_box
            .clamp_in_place(theta_hat.as_mut_slice());
        let mut x_c = OVector::<T, NC>::zeros_generic(ncdim, U1);
        let cc2 = self.params.comp.c.norm_squared();
        if !x_c.is_empty() && cc2 > T::zero() {
            let mut s = T::zero();
            for i in 0..n {
                s += self.params.l[i] * (x0[i] - y_d0[i]);
            }
            for j in 0..x_c.len() {
                x_c[j] = -self.params.comp.c[j] * s / cc2;
            }
        }
        Ok(ControllerState {
            theta_hat,
            x_c,
            last_u: T::zero(),
            faults: 0,
        })
    }

    /// A zeroed output buffer of the right dimensions (allocates only for
    /// dynamic dimensions; create it once, outside the loop).
    pub fn new_output(&self) -> StepOutput<T, N, P, NC> {
        let pdim = self.params.theta_box.theta_min().shape_generic().0;
        let ndim = self.params.l.shape_generic().0;
        let ncdim = self.params.comp.b.shape_generic().0;
        let z = T::zero();
        StepOutput {
            u: z,
            alpha: z,
            alpha_f: z,
            alpha_s1: z,
            alpha_s2: z,
            xi: z,
            e: OVector::zeros_generic(ndim, U1),
            k_s1: z,
            delta_phi: z,
            h: z,
            phi: OVector::zeros_generic(pdim, U1),
            tau: OVector::zeros_generic(pdim, U1),
            theta_hat_dot: OVector::zeros_generic(pdim, U1),
            x_c_dot: OVector::zeros_generic(ncdim, U1),
            status: Status::Ok,
            phi_aux: OVector::zeros_generic(pdim, U1),
        }
    }

    #[cold]
    #[inline(never)]
    fn fault(&self, last_u: T, out: &mut StepOutput<T, N, P, NC>, f: Fault) {
        let z = T::zero();
        out.u = self.params.fault_input.output(last_u, self.params.u_limits);
        out.alpha = z;
        out.alpha_f = z;
        out.alpha_s1 = z;
        out.alpha_s2 = z;
        out.xi = z;
        out.k_s1 = z;
        out.delta_phi = z;
        out.h = z;
        out.e.fill(z);
        out.tau.fill(z);
        out.theta_hat_dot.fill(z);
        out.x_c_dot.fill(z);
        out.status = Status::Fault(f);
    }

    /// Evaluates the law at the current state without changing it: `u`, every
    /// term, τ, `dθ̂/dt = Proj(Γτ)` and `dx_c/dt`. Allocation-free.
    ///
    /// Non-finite inputs, wrong slice lengths or a non-finite result give
    /// `out.status = Status::Fault(..)`, `out.u` from the [`FaultInput`]
    /// policy and zero derivatives.
    pub fn evaluate(
        &self,
        state: &ControllerState<T, P, NC>,
        input: &StepInput<'_, T>,
        out: &mut StepOutput<T, N, P, NC>,
    ) {
        self.evaluate_parts::<true>(&state.theta_hat, &state.x_c, state.last_u, input, out)
    }

    /// [`Self::evaluate`] on the parts of the state (θ̂, `x_c`, last `u`), so
    /// that the backstepping law of §5 can evaluate its α layer without
    /// copying its own state. With `CONTINUOUS = false` (the sampled-data
    /// [`Self::step`]) the continuous-time rate `Proj(Γτ)` is not computed:
    /// the step applies the discrete law instead.
    #[inline(always)]
    pub(crate) fn evaluate_parts<const CONTINUOUS: bool>(
        &self,
        theta_hat_v: &OVector<T, P>,
        x_c_v: &OVector<T, NC>,
        last_u: T,
        input: &StepInput<'_, T>,
        out: &mut StepOutput<T, N, P, NC>,
    ) {
        let prm = &self.params;
        let n = prm.l.len();
        let p = prm.theta_box.len();
        if input.x.len() != n
            || input.y_d.len() < n + 1
            || input.phi_d.is_some_and(|t| t.len() != p)
        {
            return self.fault(last_u, out, Fault::BadInputLength);
        }
        // Slices cut to the checked lengths, so that loops over them have a
        // length known at compile time for `Const` dimensions.
        let x = &input.x[..n];
        if !x.iter().all(|v| v.is_finite()) {
            return self.fault(last_u, out, Fault::NonFiniteMeasurement);
        }
        if !input.t.is_finite() || !input.y_d[..=n].iter().all(|v| v.is_finite()) {
            return self.fault(last_u, out, Fault::NonFiniteReference);
        }
        let x_d = &input.y_d[..n];
        let theta_hat = theta_hat_v.as_slice();
        let x_c = x_c_v.as_slice();

        // Tracking error and ξ of eq. (25).
        for i in 0..n {
            out.e[i] = x[i] - x_d[i];
        }
        let e = out.e.as_slice();
        let mut xi = prm.comp.c.dot(x_c_v);
        for i in 0..n {
            xi += prm.l[i] * e[i];
        }

        // Regressor: φ_d (DCARC, on-line or tabulated) or φ(x) (ARC).
        // A tabulated row is read in place: `out.phi` gets a copy for the
        // diagnostics but is not read back (BENCHMARKS.md §1).
        let phi: &[T] = match (prm.source, input.phi_d) {
            (RegressorSource::Desired, Some(table)) => {
                let table = &table[..p];
                out.phi.as_mut_slice().copy_from_slice(table);
                table
            }
            (RegressorSource::Desired, None) => {
                self.model.regressor(x_d, out.phi.as_mut_slice());
                out.phi.as_slice()
            }
            (RegressorSource::Measured, _) => {
                self.model.regressor(x, out.phi.as_mut_slice());
                out.phi.as_slice()
            }
        };
        // φ_i − φ_i is 0 for a finite φ_i and NaN otherwise; one sum, one branch.
        let mut nan_if_bad = T::zero();
        for &v in phi {
            #[allow(clippy::eq_op)] // v − v is the point: NaN iff v is not finite
            {
                nan_if_bad += v - v;
            }
        }
        if !nan_if_bad.is_finite() {
            return self.fault(last_u, out, Fault::NonFiniteRegressor);
        }

        // Model compensation α_f = y_d^(n) − φᵀθ̂.
        let mut phi_theta = T::zero();
        for i in 0..p {
            phi_theta += phi[i] * theta_hat[i];
        }
        let alpha_f = input.y_d[n] - phi_theta;

        // On-line δ_φ of the first-order DCARC (docs/theory.md §3, options 2 and 1/3).
        let mut delta_phi = T::zero();
        let mut extra = T::zero();
        match prm.delta_phi {
            Some(DeltaPhi::Computed) => {
                self.model.regressor(x, out.phi_aux.as_mut_slice());
                let mut s = T::zero();
                for i in 0..p {
                    s += (out.phi_aux[i] - phi[i]).abs() * prm.theta_box.theta_bar(i);
                }
                // −δ_φ ξ with δ_φ = s/|ξ| is −s·sign(ξ); it vanishes with ξ.
                if xi > T::zero() {
                    extra = -s;
                } else if xi < T::zero() {
                    extra = s;
                }
                if !xi.is_zero() {
                    delta_phi = s / xi.abs();
                }
            }
            Some(DeltaPhi::Model) => match self.model.delta_phi(x, x_d) {
                Some(d) if d.is_finite() && d >= T::zero() => {
                    delta_phi = d;
                    extra = -d * xi;
                }
                _ => return self.fault(last_u, out, Fault::MissingDeltaPhi),
            },
            Some(DeltaPhi::Constant(_)) | None => {}
        }

        // α_s = α_s1 + α_s2 of (33), (14)–(16)/(36): the one generic
        // implementation, shared with the backstepping law of §5.
        let delta = self.model.delta_bound(input.t, x);
        let terms = prm.alpha_s(|v| v, |j| x_c[j], |i| e[i], xi, extra, |i| phi[i], delta);
        let (alpha_s1, alpha_s2, h) = (terms.alpha_s1, terms.alpha_s2, terms.h);

        let alpha = alpha_f + alpha_s1 + alpha_s2;
        if !alpha.is_finite() {
            return self.fault(last_u, out, Fault::NonFiniteOutput);
        }
        let (u, status) = match prm.u_limits {
            Some((_, hi)) if alpha > hi => (hi, Status::Saturated),
            Some((lo, _)) if alpha < lo => (lo, Status::Saturated),
            _ => (alpha, Status::Ok),
        };

        // Adaptation function τ = φ ξ and dθ̂/dt = Proj(Γτ).
        let gamma = prm.gamma.diagonal();
        for i in 0..p {
            let t = phi[i] * xi;
            out.tau[i] = t;
            if CONTINUOUS {
                let g = gamma[i] * t;
                out.theta_hat_dot[i] = if prm.projection {
                    prm.theta_box.proj_element(i, theta_hat[i], g)
                } else {
                    g
                };
            }
        }
        // Compensator dynamics (24). Anti-windup by conditional integration: while
        // the input is saturated the loop is open, and an integrating compensator
        // would keep accumulating e_1 and overshoot on recovery, so x_c is frozen.
        // (The theorems assume no saturation; θ̂ stays bounded by the projection.)
        let frozen = matches!(status, Status::Saturated);
        for j in 0..x_c.len() {
            let mut acc = prm.comp.b[j] * e[0];
            for (k, &xck) in x_c.iter().enumerate() {
                acc += prm.comp.a[(j, k)] * xck;
            }
            out.x_c_dot[j] = if frozen { T::zero() } else { acc };
        }
        if (CONTINUOUS && !out.theta_hat_dot.iter().all(|v| v.is_finite()))
            || !out.x_c_dot.iter().all(|v| v.is_finite())
        {
            return self.fault(last_u, out, Fault::NonFiniteOutput);
        }

        out.u = u;
        out.alpha = alpha;
        out.alpha_f = alpha_f;
        out.alpha_s1 = alpha_s1;
        out.alpha_s2 = alpha_s2;
        out.xi = xi;
        out.k_s1 = prm.k_s1 + delta_phi;
        out.delta_phi = delta_phi;
        out.h = h;
        out.status = status;
    }

    /// Applies the discrete updates of docs/theory.md §1/§6 after [`Self::evaluate`]:
    /// `θ̂ ← clamp(θ̂ + T_s Γ τ)` (projection of the Euler step onto the box;
    /// keeps P1 exactly and is non-expansive) and `x_c ← x_c + T_s ẋ_c`.
    /// Does nothing but count the fault when `out` reports one.
    pub fn advance(
        &self,
        state: &mut ControllerState<T, P, NC>,
        out: &StepOutput<T, N, P, NC>,
        ts: T,
    ) {
        if !out.is_ok() {
            state.faults += 1;
            return;
        }
        let prm = &self.params;
        let gamma = prm.gamma.diagonal();
        for i in 0..state.theta_hat.len() {
            state.theta_hat[i] += ts * gamma[i] * out.tau[i];
        }
        if prm.projection {
            prm.theta_box.clamp_in_place(state.theta_hat.as_mut_slice());
        }
        for j in 0..state.x_c.len() {
            state.x_c[j] += ts * out.x_c_dot[j];
        }
        state.last_u = out.u;
    }

    /// One sampled-data step: the law of [`Self::evaluate`] followed by the
    /// discrete updates of [`Self::advance`], fused: the continuous-time
    /// rate `Proj(Γτ)` is not computed, and `out.theta_hat_dot` reports the
    /// realised discrete rate `(θ̂_{k+1} − θ̂_k)/T_s` instead (the quantity the
    /// backstepping law's discrete `v_s3` uses). Returns `out.u`.
    /// Allocation-free; the same state trajectory as `evaluate` + `advance`.
    #[inline(always)]
    pub fn step(
        &self,
        state: &mut ControllerState<T, P, NC>,
        input: &StepInput<'_, T>,
        ts: T,
        out: &mut StepOutput<T, N, P, NC>,
    ) -> T {
        self.evaluate_parts::<false>(&state.theta_hat, &state.x_c, state.last_u, input, out);
        if !out.is_ok() {
            state.faults += 1;
            return out.u;
        }
        let prm = &self.params;
        let gamma = prm.gamma.diagonal();
        let inv_ts = T::one() / ts;
        let (lo, hi) = (prm.theta_box.theta_min(), prm.theta_box.theta_max());
        let projection = prm.projection;
        for i in 0..state.theta_hat.len() {
            let old = state.theta_hat[i];
            let euler = old + ts * gamma[i] * out.tau[i];
            // θ̂_{k+1} = clamp(θ̂_k + T_s Γ τ_k, θ_min, θ_max)  (docs/theory.md §1)
            let new = if projection {
                euler.max(lo[i]).min(hi[i])
            } else {
                euler
            };
            out.theta_hat_dot[i] = (new - old) * inv_ts;
            state.theta_hat[i] = new;
        }
        for j in 0..state.x_c.len() {
            state.x_c[j] += ts * out.x_c_dot[j];
        }
        state.last_u = out.u;
        out.u
    }

    /// `φ_d(t) = φ(x_d(t))` written into `phi_d`: what an off-line table stores.
    pub fn desired_regressor(&self, y_d: &[T], phi_d: &mut [T]) {
        let n = self.order();
        self.model.regressor(&y_d[..n], phi_d);
    }
}

/// The law's step shape: [`StepInput`] in, `u` (one entry) applied.
impl<T: Real, M: Model<T>, N: Dim, P: Dim, NC: Dim> crate::step::SampledControl<T>
    for Controller<T, M, N, P, NC>
where
    DefaultAllocator: LawDims<N, P, NC>,
{
    type State = ControllerState<T, P, NC>;
    type Input<'a> = StepInput<'a, T>;
    type Output = StepOutput<T, N, P, NC>;

    fn new_output(&self) -> Self::Output {
        Controller::new_output(self)
    }

    fn evaluate(&self, state: &Self::State, input: &StepInput<'_, T>, out: &mut Self::Output) {
        Controller::evaluate(self, state, input, out)
    }

    #[inline(always)]
    fn step(
        &self,
        state: &mut Self::State,
        input: &StepInput<'_, T>,
        ts: T,
        out: &mut Self::Output,
    ) -> Status {
        Controller::step(self, state, input, ts, out);
        out.status
    }

    fn applied<'o>(&self, out: &'o Self::Output) -> &'o [T] {
        core::slice::from_ref(&out.u)
    }
}
