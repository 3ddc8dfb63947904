//! The backstepping design of §5: the α layer by [`normal_form`], then the
//! input layer's conditions (51), (55) and the Theorem 4 bound (56).

use super::controller::Backstepping;
use super::input_model::InputModel;
use super::partials::{alpha_s1_coefficients, ClosedForm, PartialsMethod};
use crate::design::{
    lyapunov_envelope, normal_form, Condition, Conditions, DesignReport, NormalFormDesign,
    NormalFormSpec, XiSystem,
};
use crate::error::{DesignError, Param};
use crate::law::{Gains, LawDims, RegressorSource};
use crate::robust::{robust_scale, HBound, HForm, RobustForm, H_SMOOTHING_ETA, TANH_KAPPA};
use crate::scalar::{c, to_f64, Real};
use crate::step::FaultInput;
use nalgebra::{allocator::Allocator, DefaultAllocator, Dim};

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
    let spec = checked_spec(spec, method)?;
    let g = spec.alpha.gains;
    let eps_u = spec.epsilon_u;

    let NormalFormDesign {
        controller: alpha,
        report: alpha_report,
        xi: xs,
    } = normal_form(model, spec.alpha, n_dim, nx_dim)?;
    let nx = nx_dim.value();
    let mut conds = Conditions::default();
    let (d_1, d_2, d_3) = auxiliary_gains(
        (eps_u, spec.d_1, spec.d_2, spec.d_3),
        g.k,
        &xs,
        nx,
        &mut conds,
    )?;

    // |∂α_s/∂ξ| over the operating region.
    let closed = alpha_s1_coefficients(&alpha.params);
    let a_xi = alpha_s_xi_bound(spec.alpha_s_xi_bound, &g, &closed)?;

    // (55).
    let (k_su, required) = k_su_condition(
        (spec.delta_phi_u3, spec.delta_phi_u4, spec.k_su),
        a_xi,
        (d_1, d_2, d_3),
        &xs,
        nx,
        &mut conds,
    )?;

    // (56).
    let mut lambda_v = (2.0 * (to_f64(g.k) - to_f64(d_3))).min(2.0 * to_f64(d_1));
    if nx > 0 {
        let gap = xs.lambda_min_q - xs.k_q; // λ_min(Q_ξ) − k_Q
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

/// The spec as the method designs it, checked: DCARC (`Desired`) only; with
/// AD partials the α layer's `h` replaced by its C^∞ dominating form (docs/theory.md
/// §5, "A smooth h"); with closed-form partials a constant `h`; the input
/// layer's numbers finite (and `≥ 0` where the bounds need it).
fn checked_spec<'a, T: Real, P: Dim, NC: Dim, NX: Dim>(
    spec: BacksteppingSpec<'a, T, P, NC, NX>,
    method: PartialsMethod,
) -> Result<BacksteppingSpec<'a, T, P, NC, NX>, DesignError>
where
    DefaultAllocator: Allocator<P> + Allocator<NC> + Allocator<NC, NC> + Allocator<NX, NX>,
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
    Ok(spec)
}

/// The input layer's conditions on `ε_u` (51) and on `d_1`, `d_2`, `d_3` of
/// (55), recorded in `conds`: `(ε_u, d_1, d_2, d_3)` as given (`None` ⇒ the
/// defaults `k`, half of `λ_min(Q_ξ) − k_Q`, `k/2`); returns `(d_1, d_2, d_3)`
/// (`d_2 = 0` when x_ξ is empty) or the first failing condition.
#[allow(clippy::type_complexity)]
fn auxiliary_gains<T: Real, NX: Dim>(
    (eps_u, d_1, d_2, d_3): (T, Option<T>, Option<T>, Option<T>),
    k: T,
    xs: &XiSystem<T, NX>,
    nx: usize,
    conds: &mut Conditions,
) -> Result<(T, T, T), DesignError>
where
    DefaultAllocator: Allocator<NX, NX> + Allocator<NX>,
{
    conds.check_ge(
        Param::EpsilonU,
        "(51) epsilon_u > 0",
        to_f64(eps_u),
        0.0,
        true,
    );
    let d_1 = d_1.unwrap_or(k);
    conds.check_ge(Param::D1, "(55) d_1 > 0", to_f64(d_1), 0.0, true);
    let gap = xs.lambda_min_q - xs.k_q; // λ_min(Q_ξ) − k_Q
    let d_2 = if nx > 0 {
        let d_2 = d_2.unwrap_or(gap * c::<T>(0.5));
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
    let d_3 = d_3.unwrap_or(k * c::<T>(0.5));
    conds.check_ge(Param::D3, "(55) d_3 > 0", to_f64(d_3), 0.0, true);
    conds.check_lt(Param::D3, "(55) d_3 < k", to_f64(d_3), to_f64(k));
    if let Some(f) = conds.first_failure() {
        return Err(f);
    }
    Ok((d_1, d_2, d_3))
}

/// The bound on `|∂α_s/∂ξ|` over the operating region that (55) uses: the
/// one given, or (constant `h`) `max(|∂α_s1/∂ξ|, |∂α_s1/∂ξ + s_min|)` with
/// the most negative slope `s_min` of α_s2; refused when `h` varies and no
/// bound is given.
fn alpha_s_xi_bound<T: Real, N: Dim, NC: Dim>(
    given: Option<T>,
    g: &Gains<T>,
    closed: &ClosedForm<T, N, NC>,
) -> Result<T, DesignError>
where
    DefaultAllocator: Allocator<N> + Allocator<NC>,
{
    Ok(match (given, g.h_bound) {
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
    })
}

/// The gain condition (55) on `k_su`, recorded in `conds`: from
/// `(δ_φu3, δ_φu4, k_su)` of the spec, the bound `a_xi` on `|∂α_s/∂ξ|` and
/// `(d_1, d_2, d_3)`; returns `(k_su, the smallest k_su (55) allows)`
/// (`k_su = None` ⇒ that smallest value) or the failed condition.
fn k_su_condition<T: Real, NX: Dim>(
    (delta_phi_u3, delta_phi_u4, k_su): (T, T, Option<T>),
    a_xi: T,
    (d_1, d_2, d_3): (T, T, T),
    xs: &XiSystem<T, NX>,
    nx: usize,
    conds: &mut Conditions,
) -> Result<(T, T), DesignError>
where
    DefaultAllocator: Allocator<NX, NX> + Allocator<NX>,
{
    let c1 = delta_phi_u3 + a_xi * xs.delta_x_xi;
    let c2 = delta_phi_u3 + a_xi * xs.delta_xi;
    let mut required = d_1 + delta_phi_u4 + c2 * c2 / (c::<T>(4.0) * d_3);
    if nx > 0 {
        required += c1 * c1 / (c::<T>(2.0) * d_2);
    }
    let k_su = k_su.unwrap_or(required);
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
    Ok((k_su, required))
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
