//! Design arithmetic of the manipulator laws (docs/theory.md §10): the rates
//! and final bounds of Theorems R-A and R-C, the design condition of (R10),
//! the region condition of R-C, DCAL's gain conditions, and the guarantee
//! envelopes a simulator checks along a run.
//!
//! | code         | symbol                                   | where |
//! |--------------|------------------------------------------|-------|
//! | `k_m`, `k_big_m` | k_m, k_M (`k_m I ≤ M(q) ≤ k_M I`)    | (P1)  |
//! | `lambda_a`   | λ = 2 λ_min(K_s)/k_M                     | R-A   |
//! | `epsilon`    | ε = Σ ε_i                                | (R6)  |
//! | `beta`       | β = 4μ/λ_Λ                               | (R10) |
//! | `c_s`        | c_s = λ_min(K_s) − 2μ/λ_Λ²               | (R10) |
//! | `lambda_w`   | λ_W = min(2c_s/k_M, λ_Λ/2)               | (R10) |
//! | `zeta`, `mu` | ζ_1…ζ_4, μ                                | (R8), (R9) |
//!
//! `k_m`, `k_M` and the ζ are inputs here: the `no_std` core computes no
//! dynamics over a region. They are given by the user, or estimated
//! std-side by sampling; [`Provenance`] and [`ZetaSource`] carry which, and
//! the report repeats it. Every condition is recorded in the report's
//! [`Conditions`]; none is refused here (a front end refuses with
//! `report.conditions.first_failure()` if it wants to).

use crate::arm::law::{ArmController, ArmDims, ArmLaw};
use crate::arm::model::ArmModel;
use crate::design::{lyapunov_envelope, Conditions};
use crate::error::{DesignError, Param};
use crate::lyapunov::symmetric_extreme_eigenvalues;
use crate::robust::RobustForm;
use crate::scalar::{to_f64, Real};
use nalgebra::{DefaultAllocator, Dim};

/// Where a design constant comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
#[non_exhaustive]
pub enum Provenance {
    /// Given by the user (who vouches for it).
    Given,
    /// Estimated by sampling the operating region: an estimate, not a proof.
    Estimated,
}

/// Where the ζ of (R8) come from (docs/theory.md §10, "Where the ζ come from").
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
#[non_exhaustive]
pub enum ZetaSource {
    /// Given by the user.
    Given,
    /// Estimated by sampling the operating region and fitting the smallest
    /// ζ that bound every sample, times `safety_factor`: an estimate, not a proof.
    Estimated {
        /// The factor the fitted ζ were multiplied by (≥ 1).
        safety_factor: f64,
    },
}

/// The state of the region condition of Theorem R-C.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
#[non_exhaustive]
pub enum Region {
    /// Revolute joints only and ζ given by the user without an `e_max`: (R8) holds
    /// globally, no region condition needed.
    Global,
    /// `2 max(W(0), ε/λ_W)/β < e_max²` (and the `s_max` one, if given) holds.
    Holds,
    /// The region condition fails: R-C's bound is not guaranteed.
    Fails,
    /// Not checked: `e_max` or the initial state was not given.
    NotChecked,
    /// The law has no region condition (not DCARC/DRC).
    NotApplicable,
}

/// The initial errors for `W(0)` and `V_s(0)`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct InitialErrors {
    /// `V_s(0) = ½ s(0)ᵀ M(q(0)) s(0)` (or an upper bound, e.g. `½ k_M ‖s(0)‖²`).
    pub vs0: f64,
    /// `‖e(0)‖²`.
    pub e0_sq: f64,
}

/// The inputs of the design arithmetic besides the controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmDesignInputs {
    /// `k_m > 0`: smallest eigenvalue of `M(q)` over the operating region (P1).
    pub k_m: f64,
    /// `k_M ≥ k_m`: largest eigenvalue of `M(q)` over the operating region (P1).
    pub k_big_m: f64,
    /// Whether `k_m`, `k_M` are given or estimated by sampling.
    pub inertia: Provenance,
    /// Where the controller's ζ come from.
    pub zeta_source: ZetaSource,
    /// Initial errors, for `W(0)` of the region condition; `None` ⇒ not checked.
    pub initial: Option<InitialErrors>,
    /// `e_max` of the operating region `‖e‖ ≤ e_max` of (R8); `None` ⇒ not checked.
    pub e_max: Option<f64>,
    /// `s_max`, if the ζ were fitted only for `‖s‖ ≤ s_max`.
    pub s_max: Option<f64>,
    /// `true` for arms with revolute joints only: (R8) then holds globally.
    pub revolute_only: bool,
}

impl ArmDesignInputs {
    /// Given `k_m`, `k_M`, given ζ, nothing else.
    pub fn new(k_m: f64, k_big_m: f64) -> Self {
        Self {
            k_m,
            k_big_m,
            inertia: Provenance::Given,
            zeta_source: ZetaSource::Given,
            initial: None,
            e_max: None,
            s_max: None,
            revolute_only: false,
        }
    }
}

/// DCAL's gain conditions (with `V = ½sᵀMs + ½eᵀK_pe + ½θ̃ᵀΓ⁻¹θ̃`).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct DcalConditions {
    /// `a = λ_min(K_s) − ζ_2 − ζ_3²/(2k_a)`, must be `> 0`.
    pub a: f64,
    /// `b = λ_min(K_pΛ) − ζ_4²/(2k_a)` (symmetric part of `K_pΛ`), must be `> 0`.
    pub b: f64,
    /// `4ab`, must exceed `ζ_1²`.
    pub four_ab: f64,
    /// `ζ_1²`.
    pub zeta1_sq: f64,
    /// All three hold.
    pub holds: bool,
}

/// What the design guarantees (Theorems R-A … R-D), in `f64`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct ArmDesignReport {
    /// The law.
    pub law: ArmLaw,
    /// Number of joints `n`.
    pub joints: usize,
    /// Number of parameters `p`.
    pub params: usize,
    /// The theorem giving the transient and final bounds: `"R-A"` (ARC),
    /// `"R-C"` (DCARC, DRC), `None` for the other laws and when the robust
    /// term is off ([`crate::RobustForm::Off`]: (R6) fails).
    pub bound_theorem: Option<&'static str>,
    /// The theorem giving `e → 0` when `d = 0`: `"R-B"` (ARC), `"R-D"`
    /// (DCARC, with Γ > 0 on every free parameter and no `b_i`), `None` otherwise.
    pub asymptotic_theorem: Option<&'static str>,
    /// Why no asymptotic theorem applies (empty when one does).
    pub asymptotic_note: &'static str,
    /// `λ_min(K_s)` (symmetric part).
    pub lambda_min_k_s: f64,
    /// `λ_max(K_s)`.
    pub lambda_max_k_s: f64,
    /// `λ_Λ = λ_min(Λ)`.
    pub lambda_lambda: f64,
    /// `ε = Σ ε_i`.
    pub epsilon: f64,
    /// `k_m`.
    pub k_m: f64,
    /// `k_M`.
    pub k_big_m: f64,
    /// Whether `k_m`, `k_M` were given or estimated.
    pub inertia: Provenance,
    /// ζ_1 … ζ_4.
    pub zeta: [f64; 4],
    /// Where the ζ come from.
    pub zeta_source: ZetaSource,
    /// μ of (R9) as used.
    pub mu: f64,
    /// `Σ b_i`: the bounded mismatch parts moved into `h` (DCARC/DRC); > 0 voids R-D.
    pub b_total: f64,
    /// R-A: `λ = 2 λ_min(K_s)/k_M`.
    pub lambda_a: f64,
    /// R-A: `‖s(∞)‖² ≤ 2ε/(λ k_m)`.
    pub final_s_sq_a: f64,
    /// R-A: `‖e(∞)‖ ≤ ‖s(∞)‖/λ_Λ`.
    pub final_e_a: f64,
    /// R-C: `β = 4μ/λ_Λ`.
    pub beta: f64,
    /// R-C: `c_s = λ_min(K_s) − 2μ/λ_Λ²`.
    pub c_s: f64,
    /// R-C: `λ_W = min(2c_s/k_M, λ_Λ/2)` (NaN-free; meaningful when `c_s > 0`).
    pub lambda_w: f64,
    /// R-C: `W(∞) ≤ ε/λ_W`.
    pub final_w: f64,
    /// R-C: `‖e(∞)‖² ≤ 2ε/(βλ_W)`.
    pub final_e_sq_c: f64,
    /// R-C: `‖e(∞)‖ ≤ √(2ε/(βλ_W))`.
    pub final_e_c: f64,
    /// `W(0) = V_s(0) + (β/2)‖e(0)‖²`, when the initial errors were given.
    pub w0: Option<f64>,
    /// The region condition's state.
    pub region: Region,
    /// Left side `2 max(W(0), ε/λ_W)/β` of the region condition (NaN when not computed).
    pub region_lhs: f64,
    /// Right side `e_max²` (NaN when not given).
    pub region_rhs: f64,
    /// DCAL's conditions (DCAL only).
    pub dcal: Option<DcalConditions>,
    /// Every inequality checked.
    pub conditions: Conditions,
}

impl ArmDesignReport {
    /// Theorem R-A's envelope `V_s(t) ≤ e^{−λt} V_s(0) + (ε/λ)(1 − e^{−λt})`.
    pub fn vs_envelope(&self, vs0: f64, t: f64) -> f64 {
        lyapunov_envelope(self.lambda_a, self.epsilon, vs0, t)
    }

    /// Theorem R-C's envelope `W(t) ≤ e^{−λ_W t} W(0) + (ε/λ_W)(1 − e^{−λ_W t})`.
    pub fn w_envelope(&self, w0: f64, t: f64) -> f64 {
        lyapunov_envelope(self.lambda_w, self.epsilon, w0, t)
    }

    /// R-A's rate for another `k_M`, e.g. the running maximum
    /// `k̄_M(t) = max_{τ≤t} λ_max(M(q(τ)))` along a run: `2 λ_min(K_s)/k_M`.
    pub fn lambda_a_for(&self, k_big_m: f64) -> f64 {
        2.0 * self.lambda_min_k_s / k_big_m
    }

    /// R-C's rate for another `k_M`: `min(2c_s/k_M, λ_Λ/2)`.
    pub fn lambda_w_for(&self, k_big_m: f64) -> f64 {
        (2.0 * self.c_s / k_big_m).min(self.lambda_lambda / 2.0)
    }

    /// `W = V_s + (β/2)‖e‖²` of (R10) from `V_s = ½sᵀMs` and `‖e‖²`.
    pub fn w_value(&self, vs: f64, e_sq: f64) -> f64 {
        vs + 0.5 * self.beta * e_sq
    }
}

/// The right side of (R8): `ζ_1‖e‖ + ζ_2‖s‖ + ζ_3‖s‖‖e‖ + ζ_4‖e‖²`.
#[inline]
pub fn mismatch_bound<T: Real>(zeta: &[T; 4], e_norm: T, s_norm: T) -> T {
    zeta[0] * e_norm + zeta[1] * s_norm + zeta[2] * s_norm * e_norm + zeta[3] * e_norm * e_norm
}

/// The nonlinear gain (R9): `k_n(e) = ζ_2 + ζ_3‖e‖ + (ζ_1 + ζ_4‖e‖)²/(4μ)`.
/// It gives `−k_n‖s‖² + ‖s‖·mismatch_bound ≤ μ‖e‖²`.
#[inline]
pub fn nonlinear_gain<T: Real>(zeta: &[T; 4], mu: T, e_norm: T) -> T {
    let a = zeta[0] + zeta[3] * e_norm;
    zeta[1] + zeta[2] * e_norm + a * a / (crate::scalar::c::<T>(4.0) * mu)
}

/// `V_s = ½ sᵀ M(q) s` from the model alone, for parameters `theta`:
/// `M(q) s = Y(q, 0, 0, s)θ − Y(q, 0, 0, 0)θ` by (R2), so no mass matrix is
/// formed. `y` (length `n·p`) and `zero` (length `n`, overwritten with zeros)
/// are scratch. Allocation-free; what a simulator evaluates along a run for
/// the envelopes of Theorems R-A and R-C (with the true θ).
pub fn vs_value<T: Real, M: ArmModel<T>>(
    model: &M,
    theta: &[T],
    q: &[T],
    s: &[T],
    y: &mut [T],
    zero: &mut [T],
) -> T {
    let n = model.joints();
    let p = model.num_params();
    zero.fill(T::zero());
    let z = &zero[..n];
    // sᵀ Y(q, 0, 0, s) θ
    model.regressor(q, z, z, &s[..n], y);
    let mut acc = T::zero();
    for j in 0..p {
        for i in 0..n {
            acc += s[i] * y[i + n * j] * theta[j];
        }
    }
    // − sᵀ Y(q, 0, 0, 0) θ = − sᵀ G(q)
    model.regressor(q, z, z, z, y);
    for j in 0..p {
        for i in 0..n {
            acc -= s[i] * y[i + n * j] * theta[j];
        }
    }
    crate::scalar::c::<T>(0.5) * acc
}

/// The envelope `e^{−λt} V0 + (ε/λ)(1 − e^{−λt})` of Theorems R-A (`V = V_s`, λ)
/// and R-C (`V = W`, λ_W).
pub fn envelope(lambda: f64, epsilon: f64, v0: f64, t: f64) -> f64 {
    lyapunov_envelope(lambda, epsilon, v0, t)
}

fn positive(param: Param, name: &'static str, v: f64) -> Result<(), DesignError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(DesignError::InvalidValue {
            param,
            name,
            index: None,
            value: v,
            rule: "must be finite and > 0",
        })
    }
}

/// The design arithmetic of docs/theory.md §10 for `ctrl` (its law, Λ, K_s,
/// K_p, k_a, ε_i, b_i, ζ, μ, Γ, box) and `inputs`.
///
/// Refuses only invalid inputs (`k_m ≤ 0`, `k_M < k_m`, non-finite values,
/// a non-positive `e_max`/`s_max`, negative initial errors); every theorem
/// condition is recorded in `conditions`:
/// - all laws with `s`: `λ_min(K_s) > 0`;
/// - DCARC, DRC: (R10) `λ_min(K_s) > 2μ/λ_Λ²`, and the region condition
///   `2 max(W(0), ε/λ_W)/β < e_max²` (and `… /k_m < s_max²`) when not global;
/// - DCAL: `a > 0`, `b > 0`, `4ab > ζ_1²`.
pub fn arm_design<T: Real, M: ArmModel<T>, J: Dim, P: Dim>(
    ctrl: &ArmController<T, M, J, P>,
    inputs: &ArmDesignInputs,
) -> Result<ArmDesignReport, DesignError>
where
    DefaultAllocator: ArmDims<J, P>,
{
    check_inputs(inputs)?;
    let law = ctrl.law();
    let n = ctrl.joints();
    let mut conds = Conditions::default();
    let k = gain_constants(ctrl);
    let (k_m, k_big_m) = (inputs.k_m, inputs.k_big_m);

    if law.uses_k_s() {
        conds.check_ge(
            Param::ArmKs,
            "K_s symmetric positive definite: lambda_min(K_s) > 0",
            k.lks_min,
            0.0,
            true,
        );
    }

    // R-A.
    let lambda_a = 2.0 * k.lks_min / k_big_m;
    let final_s_sq_a = 2.0 * k.epsilon / (lambda_a * k_m);
    let final_e_a = libm::sqrt(final_s_sq_a) / k.lambda_lambda;

    // R-C and (R10).
    let rc = theorem_rc(&k, inputs);
    let (region, region_lhs, region_rhs) = if law.nonlinear_gain() {
        region_condition(&k, &rc, inputs, &mut conds)
    } else {
        (Region::NotApplicable, f64::NAN, f64::NAN)
    };

    // DCAL.
    let dcal = if law == ArmLaw::Dcal {
        Some(dcal_conditions(ctrl, &k, &mut conds))
    } else {
        None
    };

    let (bound_theorem, asymptotic_theorem, asymptotic_note) = theorems(ctrl, k.b_total);

    Ok(ArmDesignReport {
        law,
        joints: n,
        params: ctrl.num_params(),
        bound_theorem,
        asymptotic_theorem,
        asymptotic_note,
        lambda_min_k_s: k.lks_min,
        lambda_max_k_s: k.lks_max,
        lambda_lambda: k.lambda_lambda,
        epsilon: k.epsilon,
        k_m,
        k_big_m,
        inertia: inputs.inertia,
        zeta: k.zeta,
        zeta_source: inputs.zeta_source,
        mu: k.mu,
        b_total: k.b_total,
        lambda_a,
        final_s_sq_a,
        final_e_a,
        beta: rc.beta,
        c_s: rc.c_s,
        lambda_w: rc.lambda_w,
        final_w: rc.final_w,
        final_e_sq_c: rc.final_e_sq_c,
        final_e_c: rc.final_e_c,
        w0: rc.w0,
        region,
        region_lhs,
        region_rhs,
        dcal,
        conditions: conds,
    })
}

/// The inputs' checks: `0 < k_m ≤ k_M` (P1), a safety factor `≥ 1` for
/// estimated ζ, positive `e_max`/`s_max`, finite non-negative initial errors.
fn check_inputs(inputs: &ArmDesignInputs) -> Result<(), DesignError> {
    positive(Param::ArmInertiaBounds, "k_m", inputs.k_m)?;
    positive(Param::ArmInertiaBounds, "k_M", inputs.k_big_m)?;
    if inputs.k_big_m < inputs.k_m {
        return Err(DesignError::Condition {
            param: Param::ArmInertiaBounds,
            name: "(P1) k_M >= k_m",
            lhs: inputs.k_big_m,
            rhs: inputs.k_m,
        });
    }
    if let ZetaSource::Estimated { safety_factor } = inputs.zeta_source {
        if !(safety_factor.is_finite() && safety_factor >= 1.0) {
            return Err(DesignError::InvalidValue {
                param: Param::ArmZeta,
                name: "zeta safety factor",
                index: None,
                value: safety_factor,
                rule: "must be finite and >= 1",
            });
        }
    }
    if let Some(e) = inputs.e_max {
        positive(Param::ArmRegion, "e_max", e)?;
    }
    if let Some(s) = inputs.s_max {
        positive(Param::ArmRegion, "s_max", s)?;
    }
    if let Some(i) = inputs.initial {
        if !(i.vs0.is_finite() && i.vs0 >= 0.0) {
            return Err(DesignError::InvalidValue {
                param: Param::ArmRegion,
                name: "V_s(0)",
                index: None,
                value: i.vs0,
                rule: "must be finite and >= 0",
            });
        }
        if !(i.e0_sq.is_finite() && i.e0_sq >= 0.0) {
            return Err(DesignError::InvalidValue {
                param: Param::ArmRegion,
                name: "|e(0)|^2",
                index: None,
                value: i.e0_sq,
                rule: "must be finite and >= 0",
            });
        }
    }
    Ok(())
}

/// The controller's constants the bounds are made of, in `f64`.
struct GainConstants {
    /// `λ_min(K_s)` (0 for the laws without `K_s`).
    lks_min: f64,
    /// `λ_max(K_s)` (0 for the laws without `K_s`).
    lks_max: f64,
    /// `λ_Λ = λ_min(Λ)`.
    lambda_lambda: f64,
    /// `ε = Σ ε_i` (robust laws; 0 otherwise).
    epsilon: f64,
    /// `Σ b_i` (DCARC, DRC; 0 otherwise).
    b_total: f64,
    /// ζ_1 … ζ_4.
    zeta: [f64; 4],
    /// μ of (R9).
    mu: f64,
}

/// [`GainConstants`] of `ctrl`.
fn gain_constants<T: Real, M: ArmModel<T>, J: Dim, P: Dim>(
    ctrl: &ArmController<T, M, J, P>,
) -> GainConstants
where
    DefaultAllocator: ArmDims<J, P>,
{
    let law = ctrl.law();
    let g = ctrl.gains();
    let (lks_min, lks_max) = if law.uses_k_s() {
        let (a, b) = symmetric_extreme_eigenvalues(&g.k_s);
        (to_f64(a), to_f64(b))
    } else {
        (0.0, 0.0)
    };
    let lambda_lambda = g
        .lambda
        .iter()
        .map(|&v| to_f64(v))
        .fold(f64::INFINITY, f64::min);
    let epsilon: f64 = if law.robust() {
        g.epsilon.iter().map(|&v| to_f64(v)).sum()
    } else {
        0.0
    };
    let b_total: f64 = if law.nonlinear_gain() {
        g.b.iter().map(|&v| to_f64(v)).sum()
    } else {
        0.0
    };
    let zeta = [
        to_f64(g.zeta[0]),
        to_f64(g.zeta[1]),
        to_f64(g.zeta[2]),
        to_f64(g.zeta[3]),
    ];
    GainConstants {
        lks_min,
        lks_max,
        lambda_lambda,
        epsilon,
        b_total,
        zeta,
        mu: to_f64(ctrl.mu()),
    }
}

/// Theorem R-C's constants of (R10) and bounds.
struct TheoremRc {
    /// `β = 4μ/λ_Λ`.
    beta: f64,
    /// `c_s = λ_min(K_s) − 2μ/λ_Λ²`.
    c_s: f64,
    /// `λ_W = min(2c_s/k_M, λ_Λ/2)`.
    lambda_w: f64,
    /// `W(∞) ≤ ε/λ_W`.
    final_w: f64,
    /// `‖e(∞)‖² ≤ 2ε/(βλ_W)`.
    final_e_sq_c: f64,
    /// `‖e(∞)‖ ≤ √(2ε/(βλ_W))`.
    final_e_c: f64,
    /// `W(0) = V_s(0) + (β/2)‖e(0)‖²`, when the initial errors were given.
    w0: Option<f64>,
}

/// [`TheoremRc`] from the gains' constants and `k_M`, `W(0)` of the inputs.
fn theorem_rc(k: &GainConstants, inputs: &ArmDesignInputs) -> TheoremRc {
    let (lks_min, mu, lambda_lambda, epsilon) = (k.lks_min, k.mu, k.lambda_lambda, k.epsilon);
    let k_big_m = inputs.k_big_m;
    let beta = 4.0 * mu / lambda_lambda;
    let c_s = lks_min - 2.0 * mu / (lambda_lambda * lambda_lambda);
    let lambda_w = (2.0 * c_s / k_big_m).min(lambda_lambda / 2.0);
    let final_w = epsilon / lambda_w;
    let final_e_sq_c = 2.0 * epsilon / (beta * lambda_w);
    let final_e_c = libm::sqrt(final_e_sq_c);
    let w0 = inputs.initial.map(|i| i.vs0 + 0.5 * beta * i.e0_sq);
    TheoremRc {
        beta,
        c_s,
        lambda_w,
        final_w,
        final_e_sq_c,
        final_e_c,
        w0,
    }
}

/// R-C's conditions (DCARC, DRC), recorded in `conds`: (R10)
/// `λ_min(K_s) > 2μ/λ_Λ²`, and the region condition
/// `2 max(W(0), ε/λ_W)/β < e_max²` (with `… /k_m < s_max²` when `s_max` is
/// given) unless (R8) holds globally. Returns the region's state and the two
/// sides of its `e_max` condition (NaN when not computed).
fn region_condition(
    k: &GainConstants,
    rc: &TheoremRc,
    inputs: &ArmDesignInputs,
    conds: &mut Conditions,
) -> (Region, f64, f64) {
    let (lks_min, mu, lambda_lambda) = (k.lks_min, k.mu, k.lambda_lambda);
    let (beta, final_w, w0) = (rc.beta, rc.final_w, rc.w0);
    let k_m = inputs.k_m;
    let mut region_lhs = f64::NAN;
    let mut region_rhs = f64::NAN;
    conds.check_ge(
        Param::ArmKs,
        "(R10) lambda_min(K_s) > 2 mu / lambda_Lambda^2",
        lks_min,
        2.0 * mu / (lambda_lambda * lambda_lambda),
        true,
    );
    let wmax = w0.map(|w| w.max(final_w));
    if let (Some(wmax), Some(e_max)) = (wmax, inputs.e_max) {
        region_lhs = 2.0 * wmax / beta;
        region_rhs = e_max * e_max;
    }
    // (R8) holds globally for revolute-only arms only for ζ that bound the mismatch
    // everywhere: ζ the user gives without an e_max. Estimated ζ were fitted on
    // ‖e‖ ≤ e_max (their ζ_3, ζ_4 often come out near 0), so the region condition applies.
    let region = if inputs.revolute_only
        && matches!(inputs.zeta_source, ZetaSource::Given)
        && inputs.e_max.is_none()
    {
        Region::Global
    } else {
        match (wmax, inputs.e_max) {
            (Some(wmax), Some(e_max)) => {
                let mut ok = conds.check_lt(
                    Param::ArmRegion,
                    "(R-C) region: 2 max(W(0), eps/lambda_W)/beta < e_max^2",
                    2.0 * wmax / beta,
                    e_max * e_max,
                );
                if let Some(s_max) = inputs.s_max {
                    ok &= conds.check_lt(
                        Param::ArmRegion,
                        "(R-C) region: 2 max(W(0), eps/lambda_W)/k_m < s_max^2",
                        2.0 * wmax / k_m,
                        s_max * s_max,
                    );
                }
                if ok {
                    Region::Holds
                } else {
                    Region::Fails
                }
            }
            _ => Region::NotChecked,
        }
    };
    (region, region_lhs, region_rhs)
}

/// DCAL's gain conditions `a > 0`, `b > 0`, `4ab > ζ_1²`, recorded in `conds`.
fn dcal_conditions<T: Real, M: ArmModel<T>, J: Dim, P: Dim>(
    ctrl: &ArmController<T, M, J, P>,
    k: &GainConstants,
    conds: &mut Conditions,
) -> DcalConditions
where
    DefaultAllocator: ArmDims<J, P>,
{
    let g = ctrl.gains();
    let n = ctrl.joints();
    let (lks_min, zeta) = (k.lks_min, k.zeta);
    let k_a = to_f64(g.k_a);
    let mut kpl = g.k_p.clone();
    for j in 0..n {
        for i in 0..n {
            kpl[(i, j)] *= g.lambda[j];
        }
    }
    let (lkpl, _) = symmetric_extreme_eigenvalues(&kpl);
    let a = lks_min - zeta[1] - zeta[2] * zeta[2] / (2.0 * k_a);
    let b = to_f64(lkpl) - zeta[3] * zeta[3] / (2.0 * k_a);
    let ha = conds.check_ge(
        Param::ArmKs,
        "DCAL a = lambda_min(K_s) - zeta_2 - zeta_3^2/(2 k_a) > 0",
        a,
        0.0,
        true,
    );
    let hb = conds.check_ge(
        Param::ArmKp,
        "DCAL b = lambda_min(K_p Lambda) - zeta_4^2/(2 k_a) > 0",
        b,
        0.0,
        true,
    );
    let hab = conds.check_ge(
        Param::ArmKs,
        "DCAL 4ab > zeta_1^2",
        4.0 * a * b,
        zeta[0] * zeta[0],
        true,
    );
    DcalConditions {
        a,
        b,
        four_ab: 4.0 * a * b,
        zeta1_sq: zeta[0] * zeta[0],
        holds: ha && hb && hab,
    }
}

/// Which theorems apply to `ctrl`: the bound theorem (R-A, R-C), the
/// asymptotic one (R-B, R-D), and why none does when it does not.
fn theorems<T: Real, M: ArmModel<T>, J: Dim, P: Dim>(
    ctrl: &ArmController<T, M, J, P>,
    b_total: f64,
) -> (Option<&'static str>, Option<&'static str>, &'static str)
where
    DefaultAllocator: ArmDims<J, P>,
{
    let law = ctrl.law();
    let g = ctrl.gains();
    let gamma_free_positive = {
        let bx = ctrl.theta_box();
        let gd = ctrl.gamma().diagonal();
        (0..ctrl.num_params()).all(|j| bx.theta_m(j) <= T::zero() || gd[j] > T::zero())
    };
    // τ_s2 = 0 breaks (R6), on which R-A and R-C (and through them R-B, R-D) rest.
    let robust_off = law.robust() && g.robust == RobustForm::Off;
    match law {
        _ if robust_off => (
            None,
            None,
            "robust term off (RobustForm::Off): (R6) does not hold, no theorem of R-A..R-D applies",
        ),
        ArmLaw::Arc if !gamma_free_positive => (
            Some("R-A"),
            None,
            "Gamma = 0 on a free parameter: R-B (e -> 0) needs Gamma > 0 on every free parameter",
        ),
        ArmLaw::Arc => (Some("R-A"), Some("R-B"), ""),
        ArmLaw::Dcarc if b_total > 0.0 => (
            Some("R-C"),
            None,
            "bounded mismatch parts b_i > 0 act like a disturbance: R-D (e -> 0) does not follow",
        ),
        ArmLaw::Dcarc if !gamma_free_positive => (
            Some("R-C"),
            None,
            "Gamma = 0 on a free parameter: R-D (e -> 0) needs Gamma > 0 on every free parameter",
        ),
        ArmLaw::Dcarc => (Some("R-C"), Some("R-D"), ""),
        ArmLaw::Drc => (
            Some("R-C"),
            None,
            "DRC does not adapt: the R-C bound only, no asymptotic tracking",
        ),
        _ => (
            None,
            None,
            "no theorem of R-A..R-D covers this law (a baseline of the comparison)",
        ),
    }
}
