//! The backstepping controller (the α layer of §4 plus the input layer's
//! gains) and its state: accessors, builders, the initial state.

use super::input_model::InputModel;
use super::partials::AlphaSPartials;
use crate::error::DesignError;
use crate::law::{Controller, ControllerState, LawDims};
use crate::robust::{HBound, RobustForm};
use crate::scalar::Real;
use crate::step::FaultInput;
use nalgebra::{allocator::Allocator, DefaultAllocator, Dim, OVector};

/// The backstepping controller of §5: the α-layer controller of §4, the
/// input-layer gains and the partials method `D`. Immutable; its state lives
/// in [`BacksteppingState`].
#[derive(Debug, Clone)]
pub struct Backstepping<T: Real, M, N: Dim, P: Dim, NC: Dim, D>
where
    DefaultAllocator: LawDims<N, P, NC>,
{
    pub(super) alpha: Controller<T, M, N, P, NC>,
    pub(super) partials: D,
    pub(super) k_su: T,
    pub(super) epsilon_u: T,
    pub(super) robust_u: RobustForm,
    /// `robust_scale(robust_u, epsilon_u)`: the factor of `v_s2`.
    pub(super) robust_u_scale: T,
    pub(super) h_u_bound: HBound<T>,
    pub(super) fault_input: FaultInput<T>,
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
}
