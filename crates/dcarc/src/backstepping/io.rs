//! What one step of the backstepping law reads ([`BacksteppingInput`]) and
//! writes ([`BacksteppingOutput`]: `v` with every term, in a buffer allocated once).

use super::controller::Backstepping;
use super::input_model::InputModel;
use super::partials::{AlphaSGradient, AlphaSPartials};
use crate::law::{LawDims, StepOutput};
use crate::scalar::Real;
use crate::step::Status;
use nalgebra::{DefaultAllocator, Dim, OVector, U1};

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
    pub(crate) theta_next: OVector<T, P>,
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

impl<T: Real, M: InputModel<T>, N: Dim, P: Dim, NC: Dim, D> Backstepping<T, M, N, P, NC, D>
where
    DefaultAllocator: LawDims<N, P, NC>,
    D: AlphaSPartials<T, M, N, P, NC>,
{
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
}
