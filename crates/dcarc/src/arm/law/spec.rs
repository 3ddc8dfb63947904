//! What a manipulator controller is built from: the law of the table of R3,
//! its gains (R3, R5–R9), the parameter box, θ_0, Γ, torque limits and the
//! fault torque.

use crate::param::{AdaptationRate, ParamBox};
use crate::robust::RobustForm;
use crate::scalar::Real;
use crate::step::FaultInput;
use nalgebra::{allocator::Allocator, DefaultAllocator, Dim, OMatrix, OVector, U1};

/// The allocator bounds the manipulator laws need (J joints, P parameters), in one name.
pub trait ArmDims<J: Dim, P: Dim>:
    Allocator<J> + Allocator<P> + Allocator<J, J> + Allocator<J, P>
{
}

impl<J: Dim, P: Dim> ArmDims<J, P> for DefaultAllocator where
    DefaultAllocator: Allocator<J> + Allocator<P> + Allocator<J, J> + Allocator<J, P>
{
}

/// Per-joint torque limits `(τ_min, τ_max)`.
pub type TauLimits<T, J> = (OVector<T, J>, OVector<T, J>);

/// Which of the eight manipulator laws of docs/theory.md §10 (table of R3) a
/// controller runs. Serialized in snake_case (`"pd"`, `"pd_gravity"`,
/// `"computed_torque"`, `"passivity"`, `"slotine_li"`, `"dcal"`, `"drc"`,
/// `"arc"`, `"dcarc"`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
#[non_exhaustive]
pub enum ArmLaw {
    /// `τ = −K_p e − K_d ė`.
    Pd,
    /// `τ = −K_p e − K_d ė + G(q; θ_0)`, `G(q; θ_0) = Y(q, 0, 0, 0) θ_0`.
    PdGravity,
    /// Computed torque with nominal parameters:
    /// `τ = Y(q, q̇, q̇, q̈_d − K_d ė − K_p e) θ_0`; exact θ_0 gives `ë + K_d ė + K_p e = 0`.
    ComputedTorque,
    /// Passivity-based nominal law (non-adaptive Slotine–Li): `τ = Y θ_0 − K_s s`.
    Passivity,
    /// Slotine–Li adaptive control: `τ = Y θ̂ − K_s s`, `θ̂̇ = −Γ Yᵀ s` (no projection).
    SlotineLi,
    /// Sadegh–Horowitz desired compensation adaptation law:
    /// `τ = Y_d θ̂ − K_s s − K_p e − k_a ‖e‖² s`, `θ̂̇ = −Γ Y_dᵀ s` (no projection).
    Dcal,
    /// Desired compensation robust control: DCARC (R7) with `Γ = 0`, `θ̂ = θ_0`.
    Drc,
    /// Adaptive robust control (R5): `τ = Y θ̂ − K_s s + τ_s2`, `θ̂̇ = Proj(−Γ Yᵀ s)`.
    Arc,
    /// Desired compensation ARC (R7):
    /// `τ = Y_d θ̂ − K_s s − k_n(e) s + τ_s2`, `θ̂̇ = Proj(−Γ Y_dᵀ s)`.
    Dcarc,
}

impl ArmLaw {
    /// Every law, in the order of the table of R3.
    pub const ALL: [ArmLaw; 9] = [
        ArmLaw::Pd,
        ArmLaw::PdGravity,
        ArmLaw::ComputedTorque,
        ArmLaw::Passivity,
        ArmLaw::SlotineLi,
        ArmLaw::Dcal,
        ArmLaw::Drc,
        ArmLaw::Arc,
        ArmLaw::Dcarc,
    ];

    /// The law's code name (as serialized), e.g. `"dcarc"`.
    pub const fn name(self) -> &'static str {
        match self {
            ArmLaw::Pd => "pd",
            ArmLaw::PdGravity => "pd_gravity",
            ArmLaw::ComputedTorque => "computed_torque",
            ArmLaw::Passivity => "passivity",
            ArmLaw::SlotineLi => "slotine_li",
            ArmLaw::Dcal => "dcal",
            ArmLaw::Drc => "drc",
            ArmLaw::Arc => "arc",
            ArmLaw::Dcarc => "dcarc",
        }
    }

    /// `true` when θ̂ adapts (Slotine–Li, DCAL, ARC, DCARC).
    pub const fn adaptive(self) -> bool {
        matches!(
            self,
            ArmLaw::SlotineLi | ArmLaw::Dcal | ArmLaw::Arc | ArmLaw::Dcarc
        )
    }

    /// `true` when the adaptation is projected onto the box (ARC, DCARC).
    pub const fn projected(self) -> bool {
        matches!(self, ArmLaw::Arc | ArmLaw::Dcarc)
    }

    /// `true` when the law uses the reference-only regressor `Y_d` (DCAL, DRC, DCARC),
    /// which may then come from a table.
    pub const fn uses_desired_regressor(self) -> bool {
        matches!(self, ArmLaw::Dcal | ArmLaw::Drc | ArmLaw::Dcarc)
    }

    /// `true` when the law has the robust term τ_s2 of (R6) (ARC, DCARC, DRC).
    pub const fn robust(self) -> bool {
        matches!(self, ArmLaw::Arc | ArmLaw::Dcarc | ArmLaw::Drc)
    }

    /// `true` when the law has the nonlinear gain `k_n(e)` of (R9) (DCARC, DRC).
    pub const fn nonlinear_gain(self) -> bool {
        matches!(self, ArmLaw::Dcarc | ArmLaw::Drc)
    }

    /// `true` when the law feeds back `s` through `K_s` (all but PD and CT).
    pub const fn uses_k_s(self) -> bool {
        !matches!(
            self,
            ArmLaw::Pd | ArmLaw::PdGravity | ArmLaw::ComputedTorque
        )
    }

    /// `true` when the law reads `K_p` (PD, CT, DCAL).
    pub const fn uses_k_p(self) -> bool {
        matches!(
            self,
            ArmLaw::Pd | ArmLaw::PdGravity | ArmLaw::ComputedTorque | ArmLaw::Dcal
        )
    }

    /// `true` when the law reads `K_d` (PD, CT).
    pub const fn uses_k_d(self) -> bool {
        matches!(
            self,
            ArmLaw::Pd | ArmLaw::PdGravity | ArmLaw::ComputedTorque
        )
    }
}

impl core::fmt::Display for ArmLaw {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.name())
    }
}

/// The gains of the manipulator laws (R3, R5–R9). A law reads only its own
/// (see [`ArmLaw::uses_k_s`] and friends); the others may stay zero.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmGains<T: Real, J: Dim>
where
    DefaultAllocator: Allocator<J> + Allocator<J, J>,
{
    /// `Λ = diag(lambda)` of (R3), every entry `> 0`.
    pub lambda: OVector<T, J>,
    /// `K_s` of (R5)/(R7), symmetric positive definite (its symmetric part is used).
    pub k_s: OMatrix<T, J, J>,
    /// `K_p` (PD, computed torque, DCAL), symmetric positive definite.
    pub k_p: OMatrix<T, J, J>,
    /// `K_d` (PD, computed torque), symmetric positive definite.
    pub k_d: OMatrix<T, J, J>,
    /// DCAL's `k_a > 0` of `−k_a ‖e‖² s`.
    pub k_a: T,
    /// `ε_i > 0` of (R6), per joint (ARC, DCARC, DRC). `ε = Σ ε_i` enters the bounds.
    pub epsilon: OVector<T, J>,
    /// `δ_i ≥ |d_i(t)|` of (R1), per joint, added to `h_i` (R6).
    pub delta: OVector<T, J>,
    /// `b_i ≥ |(Ỹ_B θ)_i|`, the bounded mismatch parts moved into `h_i`
    /// (DCARC and DRC only; ARC has no mismatch term and ignores it).
    pub b: OVector<T, J>,
    /// Form of τ_s2 ([`RobustForm::Tanh`] or [`RobustForm::Quadratic`];
    /// [`RobustForm::Off`] drops it, and with it every guarantee).
    pub robust: RobustForm,
    /// `ζ_1 … ζ_4` of the mismatch bound (R8) (DCARC, DRC: the nonlinear gain
    /// (R9); DCAL: its gain conditions), each `≥ 0`.
    pub zeta: [T; 4],
    /// `μ > 0` of (R9); `None` ⇒ `λ_min(K_s) λ_Λ² / 4` (so `c_s = λ_min(K_s)/2` in (R10)).
    pub mu: Option<T>,
}

impl<T: Real, J: Dim> ArmGains<T, J>
where
    DefaultAllocator: Allocator<J> + Allocator<J, J>,
{
    /// `Λ`, `K_s` and `ε_i` given; `K_p = K_d = 0`, `k_a = 0`, `δ = b = 0`,
    /// tanh robust term, `ζ = 0`, default `μ`.
    pub fn new(lambda: OVector<T, J>, k_s: OMatrix<T, J, J>, epsilon: OVector<T, J>) -> Self {
        let j = lambda.shape_generic().0;
        Self {
            lambda,
            k_s,
            k_p: OMatrix::zeros_generic(j, j),
            k_d: OMatrix::zeros_generic(j, j),
            k_a: T::zero(),
            epsilon,
            delta: OVector::zeros_generic(j, U1),
            b: OVector::zeros_generic(j, U1),
            robust: RobustForm::Tanh,
            zeta: [T::zero(); 4],
            mu: None,
        }
    }
}

/// Everything a manipulator controller is built from (validated by [`ArmController::new`](crate::arm::ArmController::new)).
#[derive(Debug, Clone, PartialEq)]
pub struct ArmSpec<T: Real, J: Dim, P: Dim>
where
    DefaultAllocator: ArmDims<J, P>,
{
    /// The law.
    pub law: ArmLaw,
    /// The parameter box `θ_min ≤ θ ≤ θ_max` (projection, `θ_M` of (R6)).
    pub theta_box: ParamBox<T, P>,
    /// Nominal parameters `θ_0` (PD + G, CT, passivity, DRC; DRC needs them in the box).
    pub theta_0: OVector<T, P>,
    /// Γ (diagonal, `≥ 0`), read by the adaptive laws.
    pub gamma: AdaptationRate<T, P>,
    /// The gains.
    pub gains: ArmGains<T, J>,
    /// Per-joint torque limits `(τ_min, τ_max)`, `τ_min,i < τ_max,i`; `None` ⇒ unlimited.
    pub tau_limits: Option<TauLimits<T, J>>,
    /// The torque output on a faulted step: the last valid torque, or a
    /// configured one (clipped to the limits).
    pub fault_torque: FaultInput<OVector<T, J>>,
}

impl<T: Real, J: Dim, P: Dim> ArmSpec<T, J, P>
where
    DefaultAllocator: ArmDims<J, P>,
{
    /// A spec without torque limits that holds the last torque on a fault.
    pub fn new(
        law: ArmLaw,
        theta_box: ParamBox<T, P>,
        theta_0: OVector<T, P>,
        gamma: AdaptationRate<T, P>,
        gains: ArmGains<T, J>,
    ) -> Self {
        Self {
            law,
            theta_box,
            theta_0,
            gamma,
            gains,
            tau_limits: None,
            fault_torque: FaultInput::HoldLast,
        }
    }
}
