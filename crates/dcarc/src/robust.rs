//! The nonlinear robust feedback `u_s2` and its gain `h`, eqs. (7), (13)–(16), (35)–(36).
//!
//! | code      | symbol | where              |
//! |-----------|--------|--------------------|
//! | `h`       | h      | (14), (36)         |
//! | `epsilon` | ε      | (7), (13), (35)    |
//! | `s`       | z, ξ (or z_u) | the sliding-like variable the term acts on |
//!
//! Both forms satisfy the robust-performance condition
//! `s[−φᵀθ̃ + Δ + u_s2] ≤ ε` (i) and the passivity condition `s·u_s2 ≤ 0` (ii)
//! whenever `h ≥ |φᵀθ̃| + |Δ|`, because
//! `|η| − η tanh(η/c) ≤ 0.2785 c` and `a|s| − a²s²/(4ε) ≤ ε`.

use crate::scalar::{c, Real};

/// The constant κ = 0.2785 of `|η| − η tanh(η/κ⁻¹…)`: `|η| − η·tanh(η/c) ≤ κ c`.
pub const TANH_KAPPA: f64 = 0.2785;

/// Which smooth function of `s` realises `u_s2`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum RobustForm {
    /// `u_s2 = −h·tanh(κ h s / ε)`, κ = 0.2785 — eq. (15). Bounded by `h`.
    Tanh,
    /// `u_s2 = −h² s / (4ε)` — eqs. (16), (36). Linear in `s`, unbounded in `h`.
    Quadratic,
    /// No nonlinear robust feedback (`u_s2 = 0`): only for the plain adaptive
    /// control baseline, which has no robustness guarantee.
    Off,
}

/// How the robust gain `h` is obtained.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum HBound<T> {
    /// `h = Σ_i |φ_i| θ_M,i + δ` — the tighter valid choice (docs/theory.md §2); default.
    Elementwise,
    /// `h = ‖φ‖ ‖θ_M‖ + δ` — eq. (14) as printed in the paper.
    Norm,
    /// A user-given constant `h` (the user vouches that it dominates `|φᵀθ̃| + |Δ|`
    /// over the operating region).
    Given(T),
    /// `h = Σ_i √(φ_i² + η²) θ_M,i + δ`: the element-wise bound made C^∞ in φ
    /// (`|a| ≤ √(a² + η²) ≤ |a| + η`), so it still dominates and is at most
    /// `η Σ_i θ_M,i` larger. The backstepping law uses it in place of
    /// [`HBound::Elementwise`] when the partials of α_s are computed by AD
    /// (docs/theory.md §5); the value is η > 0.
    SmoothElementwise(T),
    /// `h = √(‖φ‖² + η²) ‖θ_M‖ + δ`: the norm bound (14) made C^∞ in φ
    /// (its derivative at φ = 0 is 0 instead of 0/0); at most `η ‖θ_M‖`
    /// larger. Used in place of [`HBound::Norm`] with AD partials.
    SmoothNorm(T),
}

/// The smoothing `η` of [`HBound::SmoothElementwise`] / [`HBound::SmoothNorm`]
/// the backstepping design uses with AD partials, in the units of φ: `h`
/// grows by at most `η Σ_i θ_M,i`, and `∂h/∂φ_i` turns from `−θ_M,i` to
/// `+θ_M,i` over `|φ_i| ≲ η` instead of jumping at `φ_i = 0`.
pub const H_SMOOTHING_ETA: f64 = 1e-4;

/// Which form of `h` a law uses, for reports (serialized in snake_case:
/// `"elementwise"`, `"norm"`, `"given"`, `"smooth_elementwise"`, `"smooth_norm"`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
#[non_exhaustive]
pub enum HForm {
    /// [`HBound::Elementwise`].
    Elementwise,
    /// [`HBound::Norm`].
    Norm,
    /// [`HBound::Given`].
    Given,
    /// [`HBound::SmoothElementwise`].
    SmoothElementwise,
    /// [`HBound::SmoothNorm`].
    SmoothNorm,
}

impl<T: Real> HBound<T> {
    /// The C^∞ counterpart with smoothing `eta` (element-wise and norm forms;
    /// a given constant is already smooth and is returned unchanged).
    pub fn smoothed(self, eta: T) -> Self {
        match self {
            HBound::Elementwise => HBound::SmoothElementwise(eta),
            HBound::Norm => HBound::SmoothNorm(eta),
            other => other,
        }
    }

    /// The form, for reports.
    pub fn form(&self) -> HForm {
        match self {
            HBound::Elementwise => HForm::Elementwise,
            HBound::Norm => HForm::Norm,
            HBound::Given(_) => HForm::Given,
            HBound::SmoothElementwise(_) => HForm::SmoothElementwise,
            HBound::SmoothNorm(_) => HForm::SmoothNorm,
        }
    }

    /// The smoothing η (0 for the non-smoothed forms).
    pub fn smoothing(&self) -> T {
        match self {
            HBound::SmoothElementwise(eta) | HBound::SmoothNorm(eta) => *eta,
            _ => T::zero(),
        }
    }
}

/// `u_s2` of eq. (15) or (16) for gain `h ≥ 0`, variable `s` and `ε > 0`.
///
/// ```
/// use dcarc::robust::{robust_term, RobustForm};
/// // quadratic: −h² s / (4ε) = −(2²·0.5)/(4·0.1) = −5
/// assert!((robust_term(RobustForm::Quadratic, 2.0_f64, 0.5, 0.1) + 5.0).abs() < 1e-12);
/// ```
#[inline(always)]
pub fn robust_term<T: Real>(form: RobustForm, h: T, s: T, epsilon: T) -> T {
    robust_term_scaled(form, h, s, robust_scale(form, epsilon))
}

/// The constant factor of `u_s2` for `ε`: `κ/ε` (tanh form, eq. (15)),
/// `1/(4ε)` (quadratic, eq. (16)), 0 (off). The laws compute it once at
/// design time, so that a step multiplies instead of dividing (a divide
/// sits on the path from the measurement to `u`).
#[inline]
pub fn robust_scale<T: Real>(form: RobustForm, epsilon: T) -> T {
    match form {
        RobustForm::Tanh => c::<T>(TANH_KAPPA) / epsilon,
        RobustForm::Quadratic => T::one() / (c::<T>(4.0) * epsilon),
        RobustForm::Off => T::zero(),
    }
}

/// [`robust_term`] with its factor from [`robust_scale`]:
/// `−h tanh(scale·h s)` (tanh) or `−h² s·scale` (quadratic).
///
/// ```
/// use dcarc::robust::{robust_scale, robust_term, robust_term_scaled, RobustForm};
/// let (h, s, eps) = (2.0_f64, 0.03, 0.05);
/// for form in [RobustForm::Tanh, RobustForm::Quadratic] {
///     let a = robust_term_scaled(form, h, s, robust_scale(form, eps));
///     assert!((a - robust_term(form, h, s, eps)).abs() < 1e-15);
/// }
/// ```
#[inline(always)]
pub fn robust_term_scaled<T: Real>(form: RobustForm, h: T, s: T, scale: T) -> T {
    match form {
        RobustForm::Tanh => -h * (scale * h * s).tanh(),
        RobustForm::Quadratic => -h * h * s * scale,
        RobustForm::Off => T::zero(),
    }
}

/// `∂u_s2/∂s` of (15)/(16) for a constant gain `h` (closed form):
/// `−κh²/ε · (1 − tanh²(κ h s/ε))` (tanh form), `−h²/(4ε)` (quadratic), 0 (off).
///
/// ```
/// use dcarc::robust::{robust_term_slope, RobustForm};
/// // quadratic: −h²/(4ε) = −4/0.4 = −10, whatever s
/// assert!((robust_term_slope(RobustForm::Quadratic, 2.0_f64, 0.5, 0.1) + 10.0).abs() < 1e-12);
/// ```
#[inline]
pub fn robust_term_slope<T: Real>(form: RobustForm, h: T, s: T, epsilon: T) -> T {
    match form {
        RobustForm::Tanh => {
            let g = c::<T>(TANH_KAPPA) * h / epsilon;
            let th = (g * s).tanh();
            -g * h * (T::one() - th * th)
        }
        RobustForm::Quadratic => -h * h / (c::<T>(4.0) * epsilon),
        RobustForm::Off => T::zero(),
    }
}

/// `h` of eq. (14)/(36) (or its smoothed form) from the regressor `phi` the law uses (φ_d for DCARC,
/// φ(x) for ARC), the box widths via `theta_m(i)`, and the bound `delta ≥ |Δ|`.
#[inline]
pub fn h_value<T: Real>(bound: HBound<T>, phi: &[T], theta_m: impl Fn(usize) -> T, delta: T) -> T {
    h_value_with(bound, phi.len(), |i| phi[i], theta_m, delta)
}

/// [`h_value`] with the `p` regressor entries read through `phi(i)`, so that
/// it runs in any scalar (e.g. dual numbers) without a buffer.
#[inline(always)]
pub fn h_value_with<T: Real>(
    bound: HBound<T>,
    p: usize,
    phi: impl Fn(usize) -> T,
    theta_m: impl Fn(usize) -> T,
    delta: T,
) -> T {
    match bound {
        HBound::Elementwise => {
            let mut acc = delta;
            for i in 0..p {
                acc += phi(i).abs() * theta_m(i);
            }
            acc
        }
        HBound::Norm | HBound::SmoothNorm(_) => {
            let mut phi2 = T::zero();
            let mut tm2 = T::zero();
            for i in 0..p {
                let f = phi(i);
                phi2 += f * f;
                let w = theta_m(i);
                tm2 += w * w;
            }
            if let HBound::SmoothNorm(eta) = bound {
                phi2 += eta * eta;
            }
            phi2.sqrt() * tm2.sqrt() + delta
        }
        HBound::SmoothElementwise(eta) => {
            let mut acc = delta;
            let eta2 = eta * eta;
            for i in 0..p {
                let f = phi(i);
                acc += (f * f + eta2).sqrt() * theta_m(i);
            }
            acc
        }
        HBound::Given(h) => h,
    }
}
