//! The manipulator controller (a model and a validated law) and its state:
//! the fields and the accessors.

use super::spec::{ArmDims, ArmGains, ArmLaw, TauLimits};
use crate::arm::model::ArmModel;
use crate::param::{AdaptationRate, ParamBox};
use crate::scalar::Real;
use crate::step::FaultInput;
use nalgebra::{allocator::Allocator, DefaultAllocator, Dim, OVector};

/// A manipulator controller: a model (R2) and a validated law. Immutable;
/// its state lives in [`ArmState`].
#[derive(Debug, Clone)]
pub struct ArmController<T: Real, M, J: Dim, P: Dim>
where
    DefaultAllocator: ArmDims<J, P>,
{
    pub(super) model: M,
    pub(super) law: ArmLaw,
    pub(super) theta_box: ParamBox<T, P>,
    /// The box widths `θ_M,j` of (R6), contiguous for the pass over Y.
    pub(super) theta_m: OVector<T, P>,
    pub(super) theta_0: OVector<T, P>,
    pub(super) gamma: AdaptationRate<T, P>,
    /// The gains with symmetrised matrices and the resolved μ.
    pub(super) gains: ArmGains<T, J>,
    pub(super) mu: T,
    /// `1/(4μ)` of (R9).
    pub(super) inv_4mu: T,
    /// `robust_scale(form, ε_i)` per joint.
    pub(super) robust_scale: OVector<T, J>,
    /// `δ_i (+ b_i for DCARC/DRC)`, the constant part of `h_i`.
    pub(super) h_offset: OVector<T, J>,
    pub(super) tau_limits: Option<TauLimits<T, J>>,
    pub(super) fault_torque: FaultInput<OVector<T, J>>,
}

/// What a manipulator law keeps between steps. Clone it, reset it, log it.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmState<T: Real, J: Dim, P: Dim>
where
    DefaultAllocator: Allocator<J> + Allocator<P>,
{
    /// Parameter estimate θ̂ (θ_0 for the non-adaptive laws).
    pub theta_hat: OVector<T, P>,
    /// The last valid torque (what [`FaultInput::HoldLast`] outputs; zero before the first step).
    pub last_tau: OVector<T, J>,
    /// Number of faulted steps so far.
    pub faults: u64,
}

impl<T: Real, M: ArmModel<T>, J: Dim, P: Dim> ArmController<T, M, J, P>
where
    DefaultAllocator: ArmDims<J, P>,
{
    /// The model.
    pub fn model(&self) -> &M {
        &self.model
    }

    /// The law.
    pub fn law(&self) -> ArmLaw {
        self.law
    }

    /// Number of joints `n`.
    pub fn joints(&self) -> usize {
        self.gains.lambda.len()
    }

    /// Number of parameters `p`.
    pub fn num_params(&self) -> usize {
        self.theta_box.len()
    }

    /// The parameter box.
    pub fn theta_box(&self) -> &ParamBox<T, P> {
        &self.theta_box
    }

    /// Nominal parameters θ_0.
    pub fn theta_0(&self) -> &OVector<T, P> {
        &self.theta_0
    }

    /// The adaptation rate Γ.
    pub fn gamma(&self) -> &AdaptationRate<T, P> {
        &self.gamma
    }

    /// The gains as the law uses them: symmetric parts of `K_s`, `K_p`, `K_d`
    /// (zero where the law does not read them) and the resolved `μ` in `mu`.
    pub fn gains(&self) -> &ArmGains<T, J> {
        &self.gains
    }

    /// `μ` of (R9) as used (the default resolved).
    pub fn mu(&self) -> T {
        self.mu
    }

    /// The torque limits.
    pub fn tau_limits(&self) -> Option<&TauLimits<T, J>> {
        self.tau_limits.as_ref()
    }

    /// `Y_d = Y(q_d, q̇_d, q̇_d, q̈_d)` into `y` (column-major `n × p`): what an
    /// off-line table stores, computed exactly as the on-line law does.
    pub fn desired_regressor(&self, q_d: &[T], dq_d: &[T], ddq_d: &[T], y: &mut [T]) {
        self.model.regressor(q_d, dq_d, dq_d, ddq_d, y);
    }
}
