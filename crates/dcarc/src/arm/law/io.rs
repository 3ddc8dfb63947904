//! What one step of a manipulator law reads ([`ArmInput`]) and writes
//! ([`ArmOutput`]: the torque with every term, in a buffer allocated once).

use super::controller::ArmController;
use super::spec::ArmDims;
use crate::arm::model::ArmModel;
use crate::scalar::Real;
use crate::step::Status;
use nalgebra::{DefaultAllocator, Dim, OMatrix, OVector, U1};

/// What one step reads: measured joint positions and velocities, the
/// reference with its first two derivatives, and optionally a tabulated `Y_d`.
/// Every slice has length `n` (joints), `y_d` has `n·p`.
#[derive(Debug, Clone, Copy)]
pub struct ArmInput<'a, T> {
    /// Time `t` (checked finite; the laws are time-invariant otherwise).
    pub t: T,
    /// Measured joint positions `q`.
    pub q: &'a [T],
    /// Measured joint velocities `q̇`.
    pub dq: &'a [T],
    /// Reference `q_d`.
    pub q_d: &'a [T],
    /// Reference velocity `q̇_d`.
    pub dq_d: &'a [T],
    /// Reference acceleration `q̈_d`.
    pub ddq_d: &'a [T],
    /// `Y_d = Y(q_d, q̇_d, q̇_d, q̈_d)` read from an off-line table
    /// ([`crate::arm::table::YdTable`]), column-major `n × p`; `None` ⇒ the
    /// law computes it on-line. Read only by DCAL, DRC and DCARC.
    pub y_d: Option<&'a [T]>,
}

/// The result of one step: the torque with every term (sum:
/// `tau_law = tau_model + tau_ks + tau_kn + tau_s2 + tau_pd + tau_dcal`),
/// the errors, the robust gains and the adaptation.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmOutput<T: Real, J: Dim, P: Dim>
where
    DefaultAllocator: ArmDims<J, P>,
{
    /// Torque applied (after the limits, or the fault torque).
    pub tau: OVector<T, J>,
    /// Unsaturated law output, the sum of the six terms below.
    pub tau_law: OVector<T, J>,
    /// Model term: `Yθ̂` (Slotine–Li, ARC), `Y_dθ̂` (DCAL, DCARC), `Yθ_0`
    /// (passivity), `Y_dθ_0` (DRC), `G(q; θ_0)` (PD + G), the whole
    /// computed-torque torque (CT), 0 (PD).
    pub tau_model: OVector<T, J>,
    /// `−K_s s` (τ_s1 of (R5); the linear part of τ_s1 of (R7)).
    pub tau_ks: OVector<T, J>,
    /// `−k_n(e) s` of (R7), (R9) (DCARC, DRC).
    pub tau_kn: OVector<T, J>,
    /// τ_s2 of (R6) (ARC, DCARC, DRC).
    pub tau_s2: OVector<T, J>,
    /// `−K_p e − K_d ė` (PD, PD + G), `−K_p e` (DCAL).
    pub tau_pd: OVector<T, J>,
    /// `−k_a ‖e‖² s` (DCAL).
    pub tau_dcal: OVector<T, J>,
    /// `e = q − q_d`.
    pub e: OVector<T, J>,
    /// `ė = q̇ − q̇_d`.
    pub de: OVector<T, J>,
    /// `s = ė + Λe` (R3).
    pub s: OVector<T, J>,
    /// `q̇_r = q̇_d − Λe` (R3).
    pub dq_r: OVector<T, J>,
    /// `q̈_r = q̈_d − Λė` (R3).
    pub ddq_r: OVector<T, J>,
    /// Robust gains `h_i` of (R6) (0 for laws without τ_s2).
    pub h: OVector<T, J>,
    /// Nonlinear gain `k_n(e)` of (R9) (0 for laws without it).
    pub k_n: T,
    /// Adaptation function `−Yᵀs` (Slotine–Li, ARC) or `−Y_dᵀs` (DCAL, DCARC); 0 otherwise.
    pub adapt: OVector<T, P>,
    /// `θ̂̇`: `Proj(Γ adapt)` (ARC, DCARC) or `Γ adapt` (Slotine–Li, DCAL) from
    /// `evaluate`; the realised `(θ̂_{k+1} − θ̂_k)/T_s` from `step`; 0 for the
    /// non-adaptive laws.
    pub theta_hat_dot: OVector<T, P>,
    /// The regressor the step computed on-line (`Y`, `Y_d`, `Y(q,0,0,0)` or
    /// CT's), column-major `n × p`. Not written when `Y_d` came from a table
    /// (the table row is the regressor then) nor by PD.
    pub y: OMatrix<T, J, P>,
    /// Step outcome: [`Status::Ok`], [`Status::Saturated`] (some joint hit
    /// its torque limit; adaptation still runs) or [`Status::Fault`].
    pub status: Status,
    /// Scratch: CT's commanded acceleration.
    pub(super) aux: OVector<T, J>,
    /// Scratch: zeros for `Y(q, 0, 0, 0)`.
    pub(super) zero: OVector<T, J>,
}

impl<T: Real, J: Dim, P: Dim> ArmOutput<T, J, P>
where
    DefaultAllocator: ArmDims<J, P>,
{
    /// `true` unless the step faulted.
    pub fn is_ok(&self) -> bool {
        !matches!(self.status, Status::Fault(_))
    }
}

impl<T: Real, M: ArmModel<T>, J: Dim, P: Dim> ArmController<T, M, J, P>
where
    DefaultAllocator: ArmDims<J, P>,
{
    /// A zeroed output buffer (allocates only for `Dyn` dimensions; create it
    /// once, outside the loop).
    pub fn new_output(&self) -> ArmOutput<T, J, P> {
        let j = self.gains.lambda.shape_generic().0;
        let pd = self.theta_0.shape_generic().0;
        let zj = || OVector::<T, J>::zeros_generic(j, U1);
        let zp = || OVector::<T, P>::zeros_generic(pd, U1);
        ArmOutput {
            tau: zj(),
            tau_law: zj(),
            tau_model: zj(),
            tau_ks: zj(),
            tau_kn: zj(),
            tau_s2: zj(),
            tau_pd: zj(),
            tau_dcal: zj(),
            e: zj(),
            de: zj(),
            s: zj(),
            dq_r: zj(),
            ddq_r: zj(),
            h: zj(),
            k_n: T::zero(),
            adapt: zp(),
            theta_hat_dot: zp(),
            y: OMatrix::zeros_generic(j, pd),
            status: Status::Ok,
            aux: zj(),
            zero: zj(),
        }
    }
}
