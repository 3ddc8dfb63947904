//! The eight manipulator laws of docs/theory.md §10 (R3–R9), in one
//! implementation: [`ArmController`] with its [`ArmLaw`].
//!
//! ```text
//! e   = q − q_d,   ė = q̇ − q̇_d,   s = ė + Λe,   q̇_r = q̇_d − Λe,   q̈_r = q̈_d − Λė     (R3)
//! Y   = Y(q, q̇, q̇_r, q̈_r)   (measured),     Y_d = Y(q_d, q̇_d, q̇_d, q̈_d)   (reference only)
//!
//! PD          τ = −K_p e − K_d ė
//! PD + G      τ = −K_p e − K_d ė + Y(q, 0, 0, 0) θ_0
//! CT          τ = Y(q, q̇, q̇, q̈_d − K_d ė − K_p e) θ_0
//! passivity   τ = Y θ_0 − K_s s
//! Slotine–Li  τ = Y θ̂ − K_s s,                           θ̂̇ = −Γ Yᵀ s
//! DCAL        τ = Y_d θ̂ − K_s s − K_p e − k_a ‖e‖² s,      θ̂̇ = −Γ Y_dᵀ s
//! DRC         τ = Y_d θ_0 − K_s s − k_n(e) s + τ_s2        (DCARC with Γ = 0, θ̂ = θ_0)
//! ARC   (R5)  τ = Y θ̂ − K_s s + τ_s2,                      θ̂̇ = Proj(−Γ Yᵀ s)
//! DCARC (R7)  τ = Y_d θ̂ − K_s s − k_n(e) s + τ_s2,          θ̂̇ = Proj(−Γ Y_dᵀ s)
//!
//! τ_s2,i = −h_i tanh(0.2785 h_i s_i / ε_i)  or  −h_i² s_i / (4 ε_i)               (R6)
//! h_i    = Σ_j |Y_ij| θ_M,j + δ_i   (ARC; Y_d and + b_i for DCARC/DRC)          (R6)
//! k_n(e) = ζ_2 + ζ_3 ‖e‖ + (ζ_1 + ζ_4 ‖e‖)² / (4μ)                            (R9)
//! ```
//!
//! | code            | symbol          | where        |
//! |-----------------|-----------------|--------------|
//! | `lambda`        | Λ (diagonal)    | (R3)         |
//! | `k_s`           | K_s             | (R5), (R7)   |
//! | `k_p`, `k_d`    | K_p, K_d        | PD, CT, DCAL |
//! | `k_a`           | k_a             | DCAL         |
//! | `epsilon`, `delta`, `b` | ε_i, δ_i, b_i | (R6)   |
//! | `zeta`, `mu`    | ζ_1…ζ_4, μ      | (R8), (R9)   |
//! | `theta_hat`     | θ̂               | (R5), (R7)   |
//! | `theta_0`       | θ_0 (nominal)   | PD+G, CT, passivity, DRC |
//! | `tau_model`     | Yθ̂, Y_dθ̂, G, or the whole CT torque | |
//! | `tau_ks`        | −K_s s = τ_s1 (ARC) | (R5), (R7) |
//! | `tau_kn`        | −k_n(e) s       | (R7), (R9)   |
//! | `tau_s2`        | τ_s2            | (R6)         |
//! | `tau_pd`        | −K_p e − K_d ė (PD), −K_p e (DCAL) | |
//! | `tau_dcal`      | −k_a ‖e‖² s     | DCAL         |
//! | `adapt`         | −Yᵀs or −Y_dᵀs (adaptation function) | |
//!
//! Sampled-data use: [`ArmController::step`] evaluates the law and then
//! applies `θ̂_{k+1} = clamp(θ̂_k + T_s Γ adapt_k, θ_min, θ_max)` (ARC, DCARC;
//! without the clamp for Slotine–Li and DCAL, which have no projection;
//! nothing for the non-adaptive laws). Continuous-time use:
//! [`ArmController::evaluate`] returns `θ̂̇` for an integrator.
//!
//! Gain matrices are used through their symmetric parts `(K + Kᵀ)/2`, taken
//! once at construction.

use crate::arm::ArmModel;
use crate::error::{DesignError, Param};
use crate::param::{AdaptationRate, ParamBox};
use crate::robust::{robust_scale, robust_term_scaled, RobustForm};
use crate::scalar::{c, to_f64, Real};
use crate::step::{Fault, FaultInput, Status};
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

/// Everything a manipulator controller is built from (validated by [`ArmController::new`]).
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

/// A manipulator controller: a model (R2) and a validated law. Immutable;
/// its state lives in [`ArmState`].
#[derive(Debug, Clone)]
pub struct ArmController<T: Real, M, J: Dim, P: Dim>
where
    DefaultAllocator: ArmDims<J, P>,
{
    model: M,
    law: ArmLaw,
    theta_box: ParamBox<T, P>,
    /// The box widths `θ_M,j` of (R6), contiguous for the pass over Y.
    theta_m: OVector<T, P>,
    theta_0: OVector<T, P>,
    gamma: AdaptationRate<T, P>,
    /// The gains with symmetrised matrices and the resolved μ.
    gains: ArmGains<T, J>,
    mu: T,
    /// `1/(4μ)` of (R9).
    inv_4mu: T,
    /// `robust_scale(form, ε_i)` per joint.
    robust_scale: OVector<T, J>,
    /// `δ_i (+ b_i for DCARC/DRC)`, the constant part of `h_i`.
    h_offset: OVector<T, J>,
    tau_limits: Option<TauLimits<T, J>>,
    fault_torque: FaultInput<OVector<T, J>>,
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
    aux: OVector<T, J>,
    /// Scratch: zeros for `Y(q, 0, 0, 0)`.
    zero: OVector<T, J>,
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

/// Rows handled per block by [`regressor_pass`] (their accumulators stay in registers).
const LANES: usize = 8;

/// One pass over the regressor `y` (`n × p`, column-major): `tm_i = Σ_j Y_ij θ_j`,
/// `hs_i = h0_i + Σ_j |Y_ij| θ_M,j` (if `ROBUST`, else 0) and `adapt_j = −Σ_i Y_ij s_i` (if
/// `ADAPT`, else 0); returns `Σ_j adapt_j` (non-finite if some `adapt_j` is). Column by
/// column (a column's n entries are contiguous), rows in blocks of up to [`LANES`] with local
/// accumulators: the p-long sums run as independent chains in registers rather than one
/// dependency chain per row through memory, and every entry is read once.
///
/// Summation order (fixed, independent of the data, the same for a tabulated and an on-line
/// `Y`): the row sums in the order j = 0, 1, …; `Σ_i Y_ij s_i` per block of rows as
/// (even rows in order) + (odd rows in order), blocks in order — two chains that vectorise.
#[inline(always)]
#[allow(clippy::type_complexity)]
fn regressor_pass<T: Real, const ROBUST: bool, const ADAPT: bool>(
    (y, n, theta, theta_m, s, h0): (&[T], usize, &[T], &[T], &[T], &[T]),
    (tm, hs, adapt): (&mut [T], &mut [T], &mut [T]),
) -> T {
    let z = T::zero();
    let mut i0 = 0;
    while i0 < n {
        let m = (n - i0).min(LANES);
        let mut sl = [z; LANES];
        let mut t = [z; LANES];
        let mut h = [z; LANES];
        sl[..m].copy_from_slice(&s[i0..i0 + m]);
        if ROBUST {
            h[..m].copy_from_slice(&h0[i0..i0 + m]);
        }
        for (((col, &th), &w), ad) in y
            .chunks_exact(n)
            .zip(theta)
            .zip(theta_m)
            .zip(adapt.iter_mut())
        {
            let col = &col[i0..i0 + m];
            let (mut a0, mut a1) = (z, z);
            for i in 0..m {
                let v = col[i];
                t[i] += v * th;
                if ROBUST {
                    h[i] += v.abs() * w;
                }
                if ADAPT {
                    if i % 2 == 0 {
                        a0 += v * sl[i];
                    } else {
                        a1 += v * sl[i];
                    }
                }
            }
            if ADAPT {
                *ad = if i0 == 0 { a0 + a1 } else { *ad + (a0 + a1) };
            }
        }
        tm[i0..i0 + m].copy_from_slice(&t[..m]);
        hs[i0..i0 + m].copy_from_slice(&h[..m]);
        i0 += m;
    }
    if !ADAPT {
        adapt.fill(z);
        return z;
    }
    let mut sum = [z; 4];
    for (k, ad) in adapt.iter_mut().enumerate() {
        *ad = -*ad;
        sum[k % 4] += *ad;
    }
    (sum[0] + sum[1]) + (sum[2] + sum[3])
}

fn check_finite_vec<T: Real>(
    param: Param,
    name: &'static str,
    v: &[T],
    rule: &'static str,
    ok: impl Fn(T) -> bool,
) -> Result<(), DesignError> {
    for (i, &x) in v.iter().enumerate() {
        if !(x.is_finite() && ok(x)) {
            return Err(DesignError::InvalidValue {
                param,
                name,
                index: Some(i),
                value: to_f64(x),
                rule,
            });
        }
    }
    Ok(())
}

/// The symmetric part `(K + Kᵀ)/2`, checked finite and positive definite.
fn spd_part<T: Real, J: Dim>(
    param: Param,
    name: &'static str,
    k: &OMatrix<T, J, J>,
    n: usize,
) -> Result<OMatrix<T, J, J>, DesignError>
where
    DefaultAllocator: Allocator<J, J>,
{
    if k.nrows() != n || k.ncols() != n {
        return Err(DesignError::Dimension {
            name,
            expected: n,
            found: k.nrows().max(k.ncols()),
        });
    }
    check_finite_vec(param, name, k.as_slice(), "must be finite", |_| true)?;
    let sym = (k + k.transpose()) * c::<T>(0.5);
    let (lmin, _) = crate::lyapunov::symmetric_extreme_eigenvalues(&sym);
    if lmin <= T::zero() || !lmin.is_finite() {
        return Err(DesignError::Condition {
            param,
            name: match param {
                Param::ArmKs => "K_s symmetric positive definite: lambda_min(K_s) > 0",
                Param::ArmKp => "K_p symmetric positive definite: lambda_min(K_p) > 0",
                _ => "K_d symmetric positive definite: lambda_min(K_d) > 0",
            },
            lhs: to_f64(lmin),
            rhs: 0.0,
        });
    }
    Ok(sym)
}

impl<T: Real, M: ArmModel<T>, J: Dim, P: Dim> ArmController<T, M, J, P>
where
    DefaultAllocator: ArmDims<J, P>,
{
    /// Validates `spec` against `model` and builds the controller.
    ///
    /// Refuses (naming the element, value and rule): dimension mismatches
    /// between the model, the box, Γ, θ_0 and the gains; non-finite values;
    /// `Λ_i ≤ 0`; `K_s` (laws with s), `K_p` (PD, CT, DCAL), `K_d` (PD, CT)
    /// not positive definite in their symmetric parts; `k_a ≤ 0` (DCAL);
    /// `ε_i ≤ 0` (robust laws); `δ_i < 0`, `b_i < 0`, `ζ_i < 0`, `μ ≤ 0`;
    /// θ_0 outside the box (DRC); torque limits with `τ_min,i ≥ τ_max,i`.
    /// The theorems' conditions (R10, DCAL's) are not refused here: the
    /// design report of [`crate::arm::design`] lists them.
    pub fn new(model: M, spec: ArmSpec<T, J, P>) -> Result<Self, DesignError> {
        let law = spec.law;
        let n = model.joints();
        let p = model.num_params();
        let dim = |name: &'static str, expected: usize, found: usize| {
            if expected == found {
                Ok(())
            } else {
                Err(DesignError::Dimension {
                    name,
                    expected,
                    found,
                })
            }
        };
        dim("number of joints", 1, n.min(1))?;
        dim(
            "theta_min length (model parameters)",
            p,
            spec.theta_box.len(),
        )?;
        dim("gamma length", p, spec.gamma.diagonal().len())?;
        dim("theta_0 length", p, spec.theta_0.len())?;
        let g = spec.gains;
        dim("lambda length (joints)", n, g.lambda.len())?;
        dim("epsilon length (joints)", n, g.epsilon.len())?;
        dim("delta length (joints)", n, g.delta.len())?;
        dim("b length (joints)", n, g.b.len())?;
        check_finite_vec(
            Param::ArmTheta0,
            "theta_0",
            spec.theta_0.as_slice(),
            "must be finite",
            |_| true,
        )?;
        if law == ArmLaw::Drc && !spec.theta_box.contains(spec.theta_0.as_slice()) {
            let i = (0..p)
                .find(|&i| {
                    spec.theta_0[i] < spec.theta_box.theta_min()[i]
                        || spec.theta_0[i] > spec.theta_box.theta_max()[i]
                })
                .unwrap_or(0);
            return Err(DesignError::InvalidValue {
                param: Param::ArmTheta0,
                name: "theta_0",
                index: Some(i),
                value: to_f64(spec.theta_0[i]),
                rule:
                    "must lie in the box [theta_min, theta_max] (DRC: theta_hat = theta_0 in (R6))",
            });
        }
        check_finite_vec(
            Param::ArmLambda,
            "lambda",
            g.lambda.as_slice(),
            "must be finite and > 0 (R3)",
            |x| x > T::zero(),
        )?;
        let zero_m = || {
            let j = g.lambda.shape_generic().0;
            OMatrix::<T, J, J>::zeros_generic(j, j)
        };
        let k_s = if law.uses_k_s() {
            spd_part(Param::ArmKs, "k_s", &g.k_s, n)?
        } else {
            zero_m()
        };
        let k_p = if law.uses_k_p() {
            spd_part(Param::ArmKp, "k_p", &g.k_p, n)?
        } else {
            zero_m()
        };
        let k_d = if law.uses_k_d() {
            spd_part(Param::ArmKd, "k_d", &g.k_d, n)?
        } else {
            zero_m()
        };
        if law == ArmLaw::Dcal && !(g.k_a.is_finite() && g.k_a > T::zero()) {
            return Err(DesignError::InvalidValue {
                param: Param::ArmKa,
                name: "k_a",
                index: None,
                value: to_f64(g.k_a),
                rule: "must be finite and > 0 (DCAL)",
            });
        }
        if law.robust() {
            check_finite_vec(
                Param::ArmEpsilon,
                "epsilon",
                g.epsilon.as_slice(),
                "must be finite and > 0 (R6)",
                |x| x > T::zero(),
            )?;
        }
        check_finite_vec(
            Param::ArmDelta,
            "delta",
            g.delta.as_slice(),
            "must be finite and >= 0 (R1)",
            |x| x >= T::zero(),
        )?;
        check_finite_vec(
            Param::ArmB,
            "b",
            g.b.as_slice(),
            "must be finite and >= 0 (R6)",
            |x| x >= T::zero(),
        )?;
        check_finite_vec(
            Param::ArmZeta,
            "zeta",
            &g.zeta,
            "must be finite and >= 0 (R8)",
            |x| x >= T::zero(),
        )?;
        let lambda_min = g.lambda.iter().fold(g.lambda[0], |a, &b| a.min(b));
        let mu = match g.mu {
            Some(mu) => mu,
            None if law.uses_k_s() => {
                let (lks, _) = crate::lyapunov::symmetric_extreme_eigenvalues(&k_s);
                lks * lambda_min * lambda_min * c::<T>(0.25)
            }
            None => T::one(),
        };
        if !(mu.is_finite() && mu > T::zero()) {
            return Err(DesignError::InvalidValue {
                param: Param::ArmMu,
                name: "mu",
                index: None,
                value: to_f64(mu),
                rule: "must be finite and > 0 (R9)",
            });
        }
        if let Some((lo, hi)) = &spec.tau_limits {
            dim("tau_min length (joints)", n, lo.len())?;
            dim("tau_max length (joints)", n, hi.len())?;
            for i in 0..n {
                if !(lo[i].is_finite() && hi[i].is_finite() && lo[i] < hi[i]) {
                    return Err(DesignError::Condition {
                        param: Param::ArmTauLimits,
                        name: "torque limits: tau_min[i] < tau_max[i], both finite",
                        lhs: to_f64(lo[i]),
                        rhs: to_f64(hi[i]),
                    });
                }
            }
        }
        if let FaultInput::Value(v) = &spec.fault_torque {
            dim("fault torque length (joints)", n, v.len())?;
            check_finite_vec(
                Param::ArmTauLimits,
                "fault torque",
                v.as_slice(),
                "must be finite",
                |_| true,
            )?;
        }
        let j = g.lambda.shape_generic().0;
        let mut scale = OVector::<T, J>::zeros_generic(j, U1);
        let mut h_offset = OVector::<T, J>::zeros_generic(j, U1);
        for i in 0..n {
            if law.robust() {
                scale[i] = robust_scale(g.robust, g.epsilon[i]);
            }
            h_offset[i] = g.delta[i]
                + if law.nonlinear_gain() {
                    g.b[i]
                } else {
                    T::zero()
                };
        }
        let gains = ArmGains {
            k_s,
            k_p,
            k_d,
            mu: Some(mu),
            ..g
        };
        let theta_m = spec.theta_box.theta_max() - spec.theta_box.theta_min();
        Ok(Self {
            model,
            law,
            theta_m,
            theta_box: spec.theta_box,
            theta_0: spec.theta_0,
            gamma: spec.gamma,
            gains,
            mu,
            inv_4mu: T::one() / (c::<T>(4.0) * mu),
            robust_scale: scale,
            h_offset,
            tau_limits: spec.tau_limits,
            fault_torque: spec.fault_torque,
        })
    }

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

    /// A copy with another Γ (the robust part is unchanged).
    pub fn with_gamma(&self, gamma: AdaptationRate<T, P>) -> Result<Self, DesignError>
    where
        M: Clone,
    {
        if gamma.diagonal().len() != self.num_params() {
            return Err(DesignError::Dimension {
                name: "gamma length",
                expected: self.num_params(),
                found: gamma.diagonal().len(),
            });
        }
        let mut c = self.clone();
        c.gamma = gamma;
        Ok(c)
    }

    /// Initial state: θ̂(0) = `theta_hat0` for the adaptive laws (clamped into
    /// the box for ARC and DCARC), θ_0 for the others or when `None`.
    pub fn initial_state(
        &self,
        theta_hat0: Option<&[T]>,
    ) -> Result<ArmState<T, J, P>, DesignError> {
        let p = self.num_params();
        let mut theta_hat = self.theta_0.clone();
        if let (true, Some(t0)) = (self.law.adaptive(), theta_hat0) {
            if t0.len() != p {
                return Err(DesignError::Dimension {
                    name: "theta_hat0 length",
                    expected: p,
                    found: t0.len(),
                });
            }
            check_finite_vec(Param::ThetaHat0, "theta_hat0", t0, "must be finite", |_| {
                true
            })?;
            theta_hat.as_mut_slice().copy_from_slice(t0);
        }
        if self.law.projected() {
            self.theta_box.clamp_in_place(theta_hat.as_mut_slice());
        }
        Ok(ArmState {
            theta_hat,
            last_tau: OVector::zeros_generic(self.gains.lambda.shape_generic().0, U1),
            faults: 0,
        })
    }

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

    /// `Y_d = Y(q_d, q̇_d, q̇_d, q̈_d)` into `y` (column-major `n × p`): what an
    /// off-line table stores, computed exactly as the on-line law does.
    pub fn desired_regressor(&self, q_d: &[T], dq_d: &[T], ddq_d: &[T], y: &mut [T]) {
        self.model.regressor(q_d, dq_d, dq_d, ddq_d, y);
    }

    #[cold]
    #[inline(never)]
    fn fault(&self, last_tau: &OVector<T, J>, out: &mut ArmOutput<T, J, P>, f: Fault) {
        let z = T::zero();
        match &self.fault_torque {
            FaultInput::HoldLast => out.tau.copy_from(last_tau),
            FaultInput::Value(v) => {
                for i in 0..out.tau.len() {
                    out.tau[i] = match &self.tau_limits {
                        Some((lo, hi)) => v[i].max(lo[i]).min(hi[i]),
                        None => v[i],
                    };
                }
            }
        }
        for v in [
            &mut out.tau_law,
            &mut out.tau_model,
            &mut out.tau_ks,
            &mut out.tau_kn,
            &mut out.tau_s2,
            &mut out.tau_pd,
            &mut out.tau_dcal,
            &mut out.e,
            &mut out.de,
            &mut out.s,
            &mut out.dq_r,
            &mut out.ddq_r,
            &mut out.h,
        ] {
            v.fill(z);
        }
        out.k_n = z;
        out.adapt.fill(z);
        out.theta_hat_dot.fill(z);
        out.status = Status::Fault(f);
    }

    /// Evaluates the law at the current state without changing it: the
    /// torque, every term and the continuous-time `θ̂̇`. Allocation-free.
    ///
    /// Non-finite measurements, references, regressor or torque, or wrong
    /// slice lengths give `out.status = Status::Fault(..)`, `out.tau` from the
    /// fault policy and zero terms and rates.
    pub fn evaluate(
        &self,
        state: &ArmState<T, J, P>,
        input: &ArmInput<'_, T>,
        out: &mut ArmOutput<T, J, P>,
    ) {
        self.evaluate_parts::<true>(&state.theta_hat, &state.last_tau, input, out)
    }

    /// One sampled-data step: the law of [`Self::evaluate`], then
    /// `θ̂ ← clamp(θ̂ + T_s Γ adapt)` (ARC, DCARC; unclamped for Slotine–Li and
    /// DCAL; no change for the non-adaptive laws). `out.theta_hat_dot`
    /// reports the realised `(θ̂_{k+1} − θ̂_k)/T_s`. A faulted step leaves θ̂
    /// untouched and counts the fault. Returns nothing: the torque is `out.tau`.
    #[inline]
    pub fn step(
        &self,
        state: &mut ArmState<T, J, P>,
        input: &ArmInput<'_, T>,
        ts: T,
        out: &mut ArmOutput<T, J, P>,
    ) {
        self.evaluate_parts::<false>(&state.theta_hat, &state.last_tau, input, out);
        if !out.is_ok() {
            state.faults += 1;
            return;
        }
        if self.law.adaptive() {
            let p = state.theta_hat.len();
            let gamma = &self.gamma.diagonal().as_slice()[..p];
            let inv_ts = T::one() / ts;
            let lo = &self.theta_box.theta_min().as_slice()[..p];
            let hi = &self.theta_box.theta_max().as_slice()[..p];
            let adapt = &out.adapt.as_slice()[..p];
            let rate = &mut out.theta_hat_dot.as_mut_slice()[..p];
            let theta = &mut state.theta_hat.as_mut_slice()[..p];
            // Every value here is finite (a non-finite adaptation faulted the step), so
            // plain comparisons clamp exactly as `max`/`min` would.
            if self.law.projected() {
                for i in 0..p {
                    let old = theta[i];
                    let euler = old + ts * gamma[i] * adapt[i];
                    let new = if euler < lo[i] { lo[i] } else { euler };
                    let new = if new > hi[i] { hi[i] } else { new };
                    rate[i] = (new - old) * inv_ts;
                    theta[i] = new;
                }
            } else {
                for i in 0..p {
                    let old = theta[i];
                    let new = old + ts * gamma[i] * adapt[i];
                    rate[i] = (new - old) * inv_ts;
                    theta[i] = new;
                }
            }
        }
        state.last_tau.copy_from(&out.tau);
    }

    #[inline(always)]
    fn evaluate_parts<const CONTINUOUS: bool>(
        &self,
        theta_hat_v: &OVector<T, P>,
        last_tau: &OVector<T, J>,
        input: &ArmInput<'_, T>,
        out: &mut ArmOutput<T, J, P>,
    ) {
        let law = self.law;
        let n = self.gains.lambda.len();
        let p = self.theta_box.len();
        let np = n * p;
        if input.q.len() != n
            || input.dq.len() != n
            || input.q_d.len() != n
            || input.dq_d.len() != n
            || input.ddq_d.len() != n
            || input.y_d.is_some_and(|y| y.len() != np)
        {
            return self.fault(last_tau, out, Fault::BadInputLength);
        }
        let (q, dq) = (&input.q[..n], &input.dq[..n]);
        let (q_d, dq_d, ddq_d) = (&input.q_d[..n], &input.dq_d[..n], &input.ddq_d[..n]);
        if !(q.iter().all(|v| v.is_finite()) && dq.iter().all(|v| v.is_finite())) {
            return self.fault(last_tau, out, Fault::NonFiniteMeasurement);
        }
        if !(input.t.is_finite()
            && q_d.iter().all(|v| v.is_finite())
            && dq_d.iter().all(|v| v.is_finite())
            && ddq_d.iter().all(|v| v.is_finite()))
        {
            return self.fault(last_tau, out, Fault::NonFiniteReference);
        }
        let g = &self.gains;

        // Errors (R3).
        let mut e2 = T::zero();
        for i in 0..n {
            let e = q[i] - q_d[i];
            let de = dq[i] - dq_d[i];
            let l = g.lambda[i];
            out.e[i] = e;
            out.de[i] = de;
            out.s[i] = de + l * e;
            out.dq_r[i] = dq_d[i] - l * e;
            out.ddq_r[i] = ddq_d[i] - l * de;
            e2 += e * e;
        }
        let e_norm = e2.sqrt();

        // The regressor of the law, read in place (a tabulated Y_d is not copied).
        let y: &[T] = match law {
            ArmLaw::Pd => out.y.as_slice(),
            ArmLaw::PdGravity => {
                let z = out.zero.as_slice();
                self.model.regressor(q, z, z, z, out.y.as_mut_slice());
                out.y.as_slice()
            }
            ArmLaw::ComputedTorque => {
                for i in 0..n {
                    let mut fb = T::zero();
                    for j in 0..n {
                        fb += g.k_d[(i, j)] * out.de[j] + g.k_p[(i, j)] * out.e[j];
                    }
                    out.aux[i] = ddq_d[i] - fb;
                }
                self.model
                    .regressor(q, dq, dq, out.aux.as_slice(), out.y.as_mut_slice());
                out.y.as_slice()
            }
            ArmLaw::Passivity | ArmLaw::SlotineLi | ArmLaw::Arc => {
                self.model.regressor(
                    q,
                    dq,
                    out.dq_r.as_slice(),
                    out.ddq_r.as_slice(),
                    out.y.as_mut_slice(),
                );
                out.y.as_slice()
            }
            ArmLaw::Dcal | ArmLaw::Drc | ArmLaw::Dcarc => match input.y_d {
                Some(table) => &table[..np],
                None => {
                    self.model
                        .regressor(q_d, dq_d, dq_d, ddq_d, out.y.as_mut_slice());
                    out.y.as_slice()
                }
            },
        };
        // One pass over the regressor (`regressor_pass`): the model term Yθ (θ = θ̂ for the
        // adaptive laws, θ_0 otherwise), h_i of (R6) and the adaptation function −Yᵀs.
        let theta: &[T] = if law.adaptive() {
            theta_hat_v.as_slice()
        } else {
            self.theta_0.as_slice()
        };
        let z = T::zero();
        let adaptive = law.adaptive();
        let robust = law.robust();
        let mut adapt_sum = z;
        if law == ArmLaw::Pd {
            out.tau_model.fill(z);
            out.h.fill(z);
            out.adapt.fill(z);
        } else {
            let args = (
                &y[..np],
                n,
                &theta[..p],
                &self.theta_m.as_slice()[..p],
                &out.s.as_slice()[..n],
                &self.h_offset.as_slice()[..n],
            );
            let outs = (
                &mut out.tau_model.as_mut_slice()[..n],
                &mut out.h.as_mut_slice()[..n],
                &mut out.adapt.as_mut_slice()[..p],
            );
            adapt_sum = match (robust, adaptive) {
                (true, true) => regressor_pass::<T, true, true>(args, outs),
                (true, false) => regressor_pass::<T, true, false>(args, outs),
                (false, true) => regressor_pass::<T, false, true>(args, outs),
                (false, false) => regressor_pass::<T, false, false>(args, outs),
            };
            // Finiteness of Y: a row sum Σ_j Y_ij θ_j is finite only if every Y_ij is (a
            // NaN or ±∞ term makes the running sum NaN or ±∞ for good, and ∞ · 0 is NaN),
            // so one sum of the n row sums decides it; a finite Y whose sums overflow is
            // reported here too, instead of as a non-finite torque a moment later.
            let mut nan_if_bad = z;
            for &v in &out.tau_model.as_slice()[..n] {
                nan_if_bad += v;
            }
            if !nan_if_bad.is_finite() {
                return self.fault(last_tau, out, Fault::NonFiniteRegressor);
            }
        }

        // Nonlinear gain (R9).
        let k_n = if law.nonlinear_gain() {
            let a = g.zeta[0] + g.zeta[3] * e_norm;
            g.zeta[1] + g.zeta[2] * e_norm + a * a * self.inv_4mu
        } else {
            z
        };
        let k_a_e2 = if law == ArmLaw::Dcal { g.k_a * e2 } else { z };

        let uses_k_s = law.uses_k_s();
        let mut saturated = false;
        for i in 0..n {
            let s_i = out.s[i];
            // −K_s s
            let mut ks = z;
            if uses_k_s {
                for j in 0..n {
                    ks += g.k_s[(i, j)] * out.s[j];
                }
            }
            let tau_ks = -ks;
            // −K_p e − K_d ė (PD) or −K_p e (DCAL)
            let mut pd = z;
            match law {
                ArmLaw::Pd | ArmLaw::PdGravity => {
                    for j in 0..n {
                        pd += g.k_p[(i, j)] * out.e[j] + g.k_d[(i, j)] * out.de[j];
                    }
                }
                ArmLaw::Dcal => {
                    for j in 0..n {
                        pd += g.k_p[(i, j)] * out.e[j];
                    }
                }
                _ => {}
            }
            let tau_pd = -pd;
            // τ_s2 of (R6) with h_i = Σ_j |Y_ij| θ_M,j + δ_i (+ b_i).
            let h = out.h[i];
            let tau_s2 = if robust {
                robust_term_scaled(g.robust, h, s_i, self.robust_scale[i])
            } else {
                z
            };
            let tau_kn = -k_n * s_i;
            let tau_dcal = -k_a_e2 * s_i;
            let tau_law = out.tau_model[i] + tau_ks + tau_kn + tau_s2 + tau_pd + tau_dcal;
            if !tau_law.is_finite() {
                return self.fault(last_tau, out, Fault::NonFiniteOutput);
            }
            let tau = match &self.tau_limits {
                Some((_, hi)) if tau_law > hi[i] => {
                    saturated = true;
                    hi[i]
                }
                Some((lo, _)) if tau_law < lo[i] => {
                    saturated = true;
                    lo[i]
                }
                _ => tau_law,
            };
            out.tau_ks[i] = tau_ks;
            out.tau_kn[i] = tau_kn;
            out.tau_s2[i] = tau_s2;
            out.tau_pd[i] = tau_pd;
            out.tau_dcal[i] = tau_dcal;
            out.h[i] = h;
            out.tau_law[i] = tau_law;
            out.tau[i] = tau;
        }

        // θ̂̇ = Proj(Γ(−Yᵀs)) from the adaptation function of the pass over Y above.
        if adaptive {
            let gamma = self.gamma.diagonal();
            let projected = law.projected();
            for j in 0..p {
                let a = out.adapt[j];
                if CONTINUOUS {
                    let r = gamma[j] * a;
                    out.theta_hat_dot[j] = if projected {
                        self.theta_box.proj_element(j, theta[j], r)
                    } else {
                        r
                    };
                }
            }
            // Σ_j adapt_j from the pass: non-finite iff some adapt_j is (or the sum
            // overflows, for an adaptation no step could use anyway).
            if !adapt_sum.is_finite() {
                return self.fault(last_tau, out, Fault::NonFiniteOutput);
            }
        } else {
            out.adapt.fill(z);
            out.theta_hat_dot.fill(z);
        }
        out.k_n = k_n;
        out.status = if saturated {
            Status::Saturated
        } else {
            Status::Ok
        };
    }
}

/// The manipulator laws' step shape: [`ArmInput`] in, the torque `τ` (one
/// entry per joint) applied.
impl<T: Real, M: ArmModel<T>, J: Dim, P: Dim> crate::step::SampledControl<T>
    for ArmController<T, M, J, P>
where
    DefaultAllocator: ArmDims<J, P>,
{
    type State = ArmState<T, J, P>;
    type Input<'a> = ArmInput<'a, T>;
    type Output = ArmOutput<T, J, P>;

    fn new_output(&self) -> Self::Output {
        ArmController::new_output(self)
    }

    fn evaluate(&self, state: &Self::State, input: &ArmInput<'_, T>, out: &mut Self::Output) {
        ArmController::evaluate(self, state, input, out)
    }

    #[inline]
    fn step(
        &self,
        state: &mut Self::State,
        input: &ArmInput<'_, T>,
        ts: T,
        out: &mut Self::Output,
    ) -> Status {
        ArmController::step(self, state, input, ts, out);
        out.status
    }

    fn applied<'o>(&self, out: &'o Self::Output) -> &'o [T] {
        out.tau.as_slice()
    }
}
