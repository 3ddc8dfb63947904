//! What one step of the law writes: `u` with every term, the rates of the
//! state and the step's status, in a buffer allocated once.

use super::controller::Controller;
use super::params::LawDims;
use crate::model::Model;
use crate::scalar::Real;
use crate::step::Status;
use nalgebra::{DefaultAllocator, Dim, OVector, U1};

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
    pub(crate) phi_aux: OVector<T, P>,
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

impl<T: Real, M: Model<T>, N: Dim, P: Dim, NC: Dim> Controller<T, M, N, P, NC>
where
    DefaultAllocator: LawDims<N, P, NC>,
{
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
}
