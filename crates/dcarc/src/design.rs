//! Design-time checks and predicted bounds: the gain conditions (12)/(34),
//! the decay rate λ_V of (38) and the guaranteed final accuracy of
//! Theorems 1–3.
//!
//! A design that breaks a condition is refused with a [`DesignError`] naming
//! the condition and both sides' numbers; a design that passes comes with a
//! [`DesignReport`] listing every condition checked.

use crate::error::{DesignError, Param};
use crate::law::{
    Compensator, Controller, DeltaPhi, FaultInput, Gains, LawDims, LawParams, RegressorSource,
};
use crate::lyapunov::{solve_lyapunov, LyapunovError};
use crate::model::Model;
use crate::param::{AdaptationRate, ParamBox};
use crate::robust::{robust_scale, HBound};
use crate::scalar::{to_f64, Real};
use nalgebra::{allocator::Allocator, DefaultAllocator, Dim, OMatrix, OVector, U0, U1};

/// Maximum number of conditions a report lists.
pub const MAX_CONDITIONS: usize = 12;

/// One inequality checked at design time: `lhs ≥ rhs` unless the name says otherwise.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[non_exhaustive]
pub struct Condition {
    /// The condition with its equation number, e.g. `"(12) k_s1 >= k + delta_phi"`.
    pub name: &'static str,
    /// Left-hand side.
    pub lhs: f64,
    /// Right-hand side.
    pub rhs: f64,
    /// Whether it holds.
    pub holds: bool,
    /// The parameter to change when it does not hold.
    pub param: Param,
}

/// A fixed-capacity list of [`Condition`]s (no allocation). Serialized as
/// the sequence of the conditions recorded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Conditions {
    items: [Condition; MAX_CONDITIONS],
    len: usize,
}

impl Default for Conditions {
    fn default() -> Self {
        Self {
            items: [Condition {
                name: "",
                lhs: 0.0,
                rhs: 0.0,
                holds: true,
                param: Param::K,
            }; MAX_CONDITIONS],
            len: 0,
        }
    }
}

impl Conditions {
    /// Records `lhs ≥ rhs` (`strict`: `lhs > rhs`) under `name`, about
    /// `param`; returns whether it holds.
    pub fn check_ge(
        &mut self,
        param: Param,
        name: &'static str,
        lhs: f64,
        rhs: f64,
        strict: bool,
    ) -> bool {
        let holds = if strict { lhs > rhs } else { lhs >= rhs };
        self.push(Condition {
            param,
            name,
            lhs,
            rhs,
            holds,
        });
        holds
    }

    /// Records `lhs < rhs` under `name`, about `param`; returns whether it holds.
    pub fn check_lt(&mut self, param: Param, name: &'static str, lhs: f64, rhs: f64) -> bool {
        let holds = lhs < rhs;
        self.push(Condition {
            param,
            name,
            lhs,
            rhs,
            holds,
        });
        holds
    }

    fn push(&mut self, c: Condition) {
        if self.len < MAX_CONDITIONS {
            self.items[self.len] = c;
            self.len += 1;
        }
    }

    /// The conditions recorded, in order.
    pub fn as_slice(&self) -> &[Condition] {
        &self.items[..self.len]
    }

    /// `true` when every recorded condition holds.
    pub fn all_hold(&self) -> bool {
        self.as_slice().iter().all(|c| c.holds)
    }

    /// The first failing condition as an error.
    pub fn first_failure(&self) -> Option<DesignError> {
        self.as_slice()
            .iter()
            .find(|c| !c.holds)
            .map(|c| DesignError::Condition {
                param: c.param,
                name: c.name,
                lhs: c.lhs,
                rhs: c.rhs,
            })
    }
}

#[cfg(feature = "serde")]
impl serde::Serialize for Conditions {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(self.as_slice())
    }
}

/// What a successful design guarantees (Theorems 1–3), in `f64`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct DesignReport {
    /// Plant order n.
    pub n: usize,
    /// Compensator order n_c.
    pub n_c: usize,
    /// The constant linear gain `k_s1` used.
    pub k_s1: f64,
    /// The smallest `k_s1` the condition (12)/(34) allows.
    pub k_s1_required: f64,
    /// Exponential rate λ_V of the Lyapunov bound (38) (2k for n = 1):
    /// `min{(λ_min(Q_ξ) − k_Q)/λ_max(P_ξ), 2k}`, or
    /// `min{λ_min(Q_ξ)/λ_max(P_ξ), 2k}` for ARC (no φ̃ term).
    pub lambda_v: f64,
    /// ε of the robust term.
    pub epsilon: f64,
    /// Final bound on the Lyapunov function: `V_s(∞) ≤ ε/λ_V`.
    pub predicted_final_vs: f64,
    /// Final bound on the output error `|e_1(∞)|` (√(ε/k) for n = 1, Theorem 1/2).
    pub predicted_final_e1: f64,
    /// `c` with `|e_1| ≤ c √V_s` (docs/theory.md §4: `√(2/λ_min(P_ξ))` for n ≥ 2, √2 for n = 1
    /// without compensator, `√2 + ‖C_c‖√(2/λ_min(P_ξ))` for n = 1 with one).
    pub e1_per_sqrt_vs: f64,
    /// Every inequality checked.
    pub conditions: Conditions,
}

impl DesignReport {
    /// The Theorem 1/2/3 part A envelope on the Lyapunov function,
    /// `V(t) ≤ e^{−λ_V t} V(0) + (ε/λ_V)(1 − e^{−λ_V t})` (eq. (38)).
    pub fn vs_envelope(&self, v0: f64, t: f64) -> f64 {
        lyapunov_envelope(self.lambda_v, self.epsilon, v0, t)
    }

    /// The bound on `|e_1(t)|` implied by a bound `v` on `V_s(t)`.
    pub fn e1_bound(&self, v: f64) -> f64 {
        self.e1_per_sqrt_vs * libm::sqrt(v.max(0.0))
    }
}

/// `e^{−λ t} V0 + (ε/λ)(1 − e^{−λ t})`, the bound of Theorems 1–4 part A.
/// For n = 1 with `V = ½z²` and `λ = 2k` it is Theorem 1's
/// `z² ≤ e^{−2kt} z(0)² + (ε/k)(1 − e^{−2kt})`.
pub fn lyapunov_envelope(lambda: f64, epsilon: f64, v0: f64, t: f64) -> f64 {
    let decay = libm::exp(-lambda * t);
    decay * v0 + (epsilon / lambda) * (1.0 - decay)
}

/// A designed first-order controller (§2 ARC, §3 DCARC) with what it guarantees.
#[derive(Debug, Clone)]
pub struct FirstOrderDesign<T: Real, M, P: Dim>
where
    DefaultAllocator: Allocator<P>,
{
    /// The controller: plant order `n = 1`, no compensator.
    pub controller: Controller<T, M, U1, P, U0>,
    /// The conditions checked and the bounds of Theorems 1/2.
    pub report: DesignReport,
}

/// Inputs of the first-order design (§2 ARC, §3 DCARC).
#[derive(Debug, Clone, PartialEq)]
pub struct FirstOrderSpec<T: Real, P: Dim>
where
    DefaultAllocator: nalgebra::allocator::Allocator<P>,
{
    /// ARC (`Measured`) or DCARC (`Desired`).
    pub source: RegressorSource,
    /// θ_min, θ_max.
    pub theta_box: ParamBox<T, P>,
    /// Γ.
    pub gamma: AdaptationRate<T, P>,
    /// k, ε, k_s1, robust form, h.
    pub gains: Gains<T>,
    /// How δ_φ of (10) is obtained (DCARC only; ignored by ARC).
    pub delta_phi: DeltaPhi<T>,
}

pub(crate) fn validate_gains<T: Real>(
    g: &Gains<T>,
    conds: &mut Conditions,
) -> Result<(), DesignError> {
    if !(g.k.is_finite() && g.k > T::zero()) {
        return Err(DesignError::InvalidValue {
            param: Param::K,
            name: "k",
            index: None,
            value: to_f64(g.k),
            rule: "must be finite and > 0",
        });
    }
    if !(g.epsilon.is_finite() && g.epsilon > T::zero()) {
        return Err(DesignError::InvalidValue {
            param: Param::Epsilon,
            name: "epsilon",
            index: None,
            value: to_f64(g.epsilon),
            rule: "must be finite and > 0",
        });
    }
    if let HBound::Given(h) = g.h_bound {
        if !(h.is_finite() && h >= T::zero()) {
            return Err(DesignError::InvalidValue {
                param: Param::HGiven,
                name: "h",
                index: None,
                value: to_f64(h),
                rule: "must be finite and >= 0",
            });
        }
    }
    if let Some(k_s1) = g.k_s1 {
        if !k_s1.is_finite() {
            return Err(DesignError::InvalidValue {
                param: Param::KS1,
                name: "k_s1",
                index: None,
                value: to_f64(k_s1),
                rule: "must be finite",
            });
        }
    }
    conds.check_ge(Param::K, "k > 0", to_f64(g.k), 0.0, true);
    conds.check_ge(Param::Epsilon, "epsilon > 0", to_f64(g.epsilon), 0.0, true);
    Ok(())
}

/// Resolves `k_s1` against its required minimum, recording the condition.
pub(crate) fn resolve_k_s1<T: Real>(
    g: &Gains<T>,
    required: T,
    name: &'static str,
    conds: &mut Conditions,
) -> Result<T, DesignError> {
    let k_s1 = g.k_s1.unwrap_or(required);
    if !conds.check_ge(Param::KS1, name, to_f64(k_s1), to_f64(required), false) {
        return Err(DesignError::Condition {
            param: Param::KS1,
            name,
            lhs: to_f64(k_s1),
            rhs: to_f64(required),
        });
    }
    Ok(k_s1)
}

/// Designs the first-order ARC (§2, eqs. (6)–(8)) or DCARC (§3, eqs.
/// (11)–(12)) controller for `ẋ = φ(x)ᵀθ + Δ + u`.
///
/// The law is the `n = 1` case of the normal form without compensator, so
/// the controller's dimensions are `U1` and `U0`; the number of parameters
/// `P` is the box's ([`crate::FirstOrderController`] for `Const` sizes;
/// [`Controller::into_dyn`] gives the all-`Dyn` controller).
/// Checks `k > 0`, `ε > 0`, `Γ ≥ 0`, the box, and
/// condition (12) `k_s1 ≥ k + δ_φ` for a constant δ_φ (for the on-line
/// options the term `δ_φ(x,t)` is added to `k_s1` at every step, so (12)
/// holds by construction). The report carries Theorem 1/2's λ_V = 2k and
/// final bound `|z(∞)| ≤ √(ε/k)`.
pub fn first_order<T: Real, M: Model<T>, P: Dim>(
    model: M,
    spec: FirstOrderSpec<T, P>,
) -> Result<FirstOrderDesign<T, M, P>, DesignError>
where
    DefaultAllocator: Allocator<P>,
{
    let p = spec.theta_box.len();
    if model.num_params() != p {
        return Err(DesignError::Dimension {
            name: "model regressor length",
            expected: p,
            found: model.num_params(),
        });
    }
    if spec.gamma.diagonal().len() != p {
        return Err(DesignError::Dimension {
            name: "gamma length",
            expected: p,
            found: spec.gamma.diagonal().len(),
        });
    }
    let mut conds = Conditions::default();
    validate_gains(&spec.gains, &mut conds)?;
    let g = spec.gains;
    let (delta_phi, required, name) = match spec.source {
        RegressorSource::Measured => (None, g.k, "(6) k_s1 >= k"),
        RegressorSource::Desired => match spec.delta_phi {
            DeltaPhi::Constant(d) => {
                if !(d.is_finite() && d >= T::zero()) {
                    return Err(DesignError::InvalidValue {
                        param: Param::DeltaPhi,
                        name: "delta_phi",
                        index: None,
                        value: to_f64(d),
                        rule: "must be finite and >= 0",
                    });
                }
                (
                    Some(DeltaPhi::Constant(d)),
                    g.k + d,
                    "(12) k_s1 >= k + delta_phi",
                )
            }
            other => (
                Some(other),
                g.k,
                "(12) k_s1 >= k (delta_phi(x,t) added on-line)",
            ),
        },
    };
    let k_s1 = resolve_k_s1(&g, required, name, &mut conds)?;
    let k = to_f64(g.k);
    let eps = to_f64(g.epsilon);
    let lambda_v = 2.0 * k;
    let report = DesignReport {
        n: 1,
        n_c: 0,
        k_s1: to_f64(k_s1),
        k_s1_required: to_f64(required),
        lambda_v,
        epsilon: eps,
        predicted_final_vs: eps / lambda_v,
        predicted_final_e1: libm::sqrt(eps / k),
        e1_per_sqrt_vs: core::f64::consts::SQRT_2,
        conditions: conds,
    };
    let params = first_order_params::<T, U1, P, U0>(spec, g, k_s1, delta_phi, U1, U0);
    Ok(FirstOrderDesign {
        controller: Controller::<T, M, U1, P, U0> { model, params },
        report,
    })
}

/// The law's parameters for `n = 1` without compensator (`n`, `n_c` are
/// `U1`, `U0`; generic so that the allocator bounds resolve in one place).
fn first_order_params<T: Real, N: Dim, P: Dim, NC: Dim>(
    spec: FirstOrderSpec<T, P>,
    g: Gains<T>,
    k_s1: T,
    delta_phi: Option<DeltaPhi<T>>,
    n: N,
    n_c: NC,
) -> LawParams<T, N, P, NC>
where
    DefaultAllocator: LawDims<N, P, NC>,
{
    LawParams {
        source: spec.source,
        theta_box: spec.theta_box,
        gamma: spec.gamma,
        l: OVector::from_element_generic(n, U1, T::one()),
        comp: Compensator::none(n_c),
        ca: OVector::zeros_generic(n_c, U1),
        cb: T::zero(),
        pb_c: OVector::zeros_generic(n_c, U1),
        pb_e: OVector::zeros_generic(n, U1),
        k_s1,
        robust_scale: robust_scale(g.robust, g.epsilon),
        delta_phi,
        gains: g,
        projection: true,
        u_limits: None,
        fault_input: FaultInput::HoldLast,
    }
}

/// Inputs of the normal-form design (§4, eqs. (22)–(38)).
#[derive(Debug, Clone)]
pub struct NormalFormSpec<'a, T: Real, P: Dim, NC: Dim, NX: Dim>
where
    DefaultAllocator: Allocator<P> + Allocator<NC> + Allocator<NC, NC> + Allocator<NX, NX>,
{
    /// ARC (`Measured`) or DCARC (`Desired`).
    pub source: RegressorSource,
    /// θ_min, θ_max.
    pub theta_box: ParamBox<T, P>,
    /// Γ.
    pub gamma: AdaptationRate<T, P>,
    /// k, ε, k_s1, robust form, h.
    pub gains: Gains<T>,
    /// `L̄ = [l_1, …, l_{n−1}]` of eq. (25) (empty for n = 1).
    pub l_bar: &'a [T],
    /// The compensator (24) (`Compensator::none` for n_c = 0).
    pub compensator: Compensator<T, NC>,
    /// `Q_ξ` of (30), symmetric positive definite; `None` ⇒ identity.
    pub q_xi: Option<OMatrix<T, NX, NX>>,
    /// `k_Q` of (34), `0 < k_Q < λ_min(Q_ξ)`; `None` ⇒ `λ_min(Q_ξ)/2`.
    /// Checked but unused for ARC (`Measured`): without a φ̃ term there is no
    /// cross term for it to absorb, and (38) reads
    /// `λ_V = min{λ_min(Q_ξ)/λ_max(P_ξ), 2k}`.
    pub k_q: Option<T>,
    /// `δ_φ` of (23), `|φ̃ᵀθ| ≤ δ_φᵀ|e|`, n entries, a bound valid on the
    /// operating region (DCARC only; ARC has no φ̃ term and ignores it).
    pub delta_phi: &'a [T],
}

/// The error system of (28)–(30) and the constants of (32)–(34).
#[derive(Debug, Clone, PartialEq)]
pub struct XiSystem<T: Real, NX: Dim>
where
    DefaultAllocator: Allocator<NX, NX> + Allocator<NX>,
{
    /// `A_ξ` of (29).
    pub a_xi: OMatrix<T, NX, NX>,
    /// `B_ξ` of (29).
    pub b_xi: OVector<T, NX>,
    /// `Q_ξ`.
    pub q_xi: OMatrix<T, NX, NX>,
    /// `P_ξ`, the solution of (30).
    pub p_xi: OMatrix<T, NX, NX>,
    /// `‖A_ξᵀP_ξ + P_ξA_ξ + Q_ξ‖_F / ‖Q_ξ‖_F`.
    pub lyapunov_residual: T,
    /// λ_min(P_ξ).
    pub lambda_min_p: T,
    /// λ_max(P_ξ).
    pub lambda_max_p: T,
    /// λ_min(Q_ξ).
    pub lambda_min_q: T,
    /// k_Q used.
    pub k_q: T,
    /// `δ_ξ` of (32): `δ_φ,n`.
    pub delta_xi: T,
    /// `δ_xξ` of (32): `‖[δ_φ,1 … δ_φ,n−1]‖ + δ_φ,n ‖[C_c, L̄ᵀ]‖`.
    pub delta_x_xi: T,
}

impl<T: Real, NX: Dim> XiSystem<T, NX>
where
    DefaultAllocator: Allocator<NX, NX> + Allocator<NX>,
{
    /// `V_s = ½ x_ξᵀ P_ξ x_ξ + ½ ξ²` of (37), with `x_ξ = [x_c; e_1 … e_{n−1}]`
    /// given as its two parts.
    pub fn lyapunov_value(&self, x_c: &[T], e: &[T], xi: T) -> T {
        let nc = x_c.len();
        let nx = self.p_xi.nrows();
        let comp = |i: usize| if i < nc { x_c[i] } else { e[i - nc] };
        let mut v = T::zero();
        for i in 0..nx {
            for j in 0..nx {
                v += comp(i) * self.p_xi[(i, j)] * comp(j);
            }
        }
        crate::scalar::c::<T>(0.5) * (v + xi * xi)
    }
}

/// A designed normal-form controller (§4) with what it guarantees and its
/// error system.
#[derive(Debug, Clone)]
pub struct NormalFormDesign<T: Real, M, N: Dim, P: Dim, NC: Dim, NX: Dim>
where
    DefaultAllocator: LawDims<N, P, NC> + Allocator<NX, NX> + Allocator<NX>,
{
    /// The controller (law (33)).
    pub controller: Controller<T, M, N, P, NC>,
    /// The conditions checked and the bounds of Theorem 3.
    pub report: DesignReport,
    /// The error system of (28)–(30): `A_ξ`, `B_ξ`, `P_ξ`, and the constants of (32).
    pub xi: XiSystem<T, NX>,
}

fn check_finite<T: Real>(param: Param, name: &'static str, v: &[T]) -> Result<(), DesignError> {
    for (i, &x) in v.iter().enumerate() {
        if !x.is_finite() {
            return Err(DesignError::InvalidValue {
                param,
                name,
                index: Some(i),
                value: to_f64(x),
                rule: "must be finite",
            });
        }
    }
    Ok(())
}

/// Builds `A_ξ` and `B_ξ` of (29) for `x_ξ = [x_c; e_1 … e_{n−1}]`:
///
/// ```text
///        ⎡ A_c    B_c s₁ᵀ ⎤        n ≥ 2:  B_ξ = [0 … 0 1]ᵀ
/// A_ξ =  ⎢ 0      S       ⎥        n = 1:  A_ξ = A_c − B_c C_c,  B_ξ = B_c
///        ⎣ −C_c   −L̄ᵀ     ⎦
/// ```
/// `n` is the plant order, `l_bar` has n − 1 entries, `nx` = n_c + n − 1.
pub fn xi_matrices<T: Real, NC: Dim, NX: Dim>(
    n: usize,
    l_bar: &[T],
    comp: &Compensator<T, NC>,
    nx: NX,
) -> (OMatrix<T, NX, NX>, OVector<T, NX>)
where
    DefaultAllocator: Allocator<NC> + Allocator<NC, NC> + Allocator<NX, NX> + Allocator<NX>,
{
    let nc = comp.len();
    let mut a = OMatrix::<T, NX, NX>::zeros_generic(nx, nx);
    let mut b = OVector::<T, NX>::zeros_generic(nx, U1);
    if n == 1 {
        for i in 0..nc {
            b[i] = comp.b[i];
            for j in 0..nc {
                a[(i, j)] = comp.a[(i, j)] - comp.b[i] * comp.c[j];
            }
        }
        return (a, b);
    }
    // Rows of x_c: ẋ_c = A_c x_c + B_c e_1.
    for i in 0..nc {
        for j in 0..nc {
            a[(i, j)] = comp.a[(i, j)];
        }
        a[(i, nc)] = comp.b[i];
    }
    // Rows of e_1 … e_{n−2}: ė_i = e_{i+1}.
    for i in 0..n.saturating_sub(2) {
        a[(nc + i, nc + i + 1)] = T::one();
    }
    // Row of e_{n−1}: ė_{n−1} = e_n = ξ − L̄ᵀē − C_c x_c.
    let last = nc + n - 2;
    for j in 0..nc {
        a[(last, j)] = -comp.c[j];
    }
    for j in 0..n - 1 {
        a[(last, nc + j)] = -l_bar[j];
    }
    b[last] = T::one();
    (a, b)
}

/// Designs the normal-form ARC/DCARC controller of §4 (eqs. (22)–(38)).
///
/// Checks, and refuses with the failing condition and both sides' numbers:
/// the box and Γ; `k > 0`, `ε > 0`; finite `L̄`, compensator and δ_φ;
/// `A_ξ` Hurwitz (so `G_ξ(s)` of (26) is stable); the Lyapunov equation (30)
/// solved with a small residual and `P_ξ` s.p.d.; `0 < k_Q < λ_min(Q_ξ)`; and
/// (34) `k_s1 ≥ k + δ_ξ + δ_xξ²/(2k_Q)`. Reports λ_V of (38), the final bound
/// `V_s(∞) ≤ ε/λ_V` and the implied bound on `|e_1(∞)|` (docs/theory.md §4).
///
/// `nx` is the dimension value of `x_ξ` and must equal `n_c + n − 1`
/// (`Const<…>` for embedded code, `Dyn(..)` otherwise).
pub fn normal_form<T: Real, M: Model<T>, N: Dim, P: Dim, NC: Dim, NX: Dim>(
    model: M,
    spec: NormalFormSpec<'_, T, P, NC, NX>,
    n_dim: N,
    nx_dim: NX,
) -> Result<NormalFormDesign<T, M, N, P, NC, NX>, DesignError>
where
    DefaultAllocator: LawDims<N, P, NC> + Allocator<NX, NX> + Allocator<NX>,
{
    let n = n_dim.value();
    let nc = spec.compensator.len();
    let nx = nx_dim.value();
    if n == 0 {
        return Err(DesignError::Dimension {
            name: "plant order n",
            expected: 1,
            found: 0,
        });
    }
    if nx != nc + n - 1 {
        return Err(DesignError::Dimension {
            name: "dimension of x_xi (n_c + n - 1)",
            expected: nc + n - 1,
            found: nx,
        });
    }
    if spec.l_bar.len() != n - 1 {
        return Err(DesignError::Dimension {
            name: "l_bar length (n - 1)",
            expected: n - 1,
            found: spec.l_bar.len(),
        });
    }
    let p = spec.theta_box.len();
    if model.num_params() != p {
        return Err(DesignError::Dimension {
            name: "model regressor length",
            expected: p,
            found: model.num_params(),
        });
    }
    if spec.gamma.diagonal().len() != p {
        return Err(DesignError::Dimension {
            name: "gamma length",
            expected: p,
            found: spec.gamma.diagonal().len(),
        });
    }
    let dphi_needed = spec.source == RegressorSource::Desired;
    if dphi_needed && spec.delta_phi.len() != n {
        return Err(DesignError::Dimension {
            name: "delta_phi length (n)",
            expected: n,
            found: spec.delta_phi.len(),
        });
    }
    check_finite(Param::LBar, "l_bar", spec.l_bar)?;
    let comp_param = Param::Compensator;
    check_finite(comp_param, "compensator A_c", spec.compensator.a.as_slice())?;
    check_finite(comp_param, "compensator B_c", spec.compensator.b.as_slice())?;
    check_finite(comp_param, "compensator C_c", spec.compensator.c.as_slice())?;
    if dphi_needed {
        for (i, &d) in spec.delta_phi.iter().enumerate() {
            if !(d.is_finite() && d >= T::zero()) {
                return Err(DesignError::InvalidValue {
                    param: Param::DeltaPhi,
                    name: "delta_phi",
                    index: Some(i),
                    value: to_f64(d),
                    rule: "must be finite and >= 0",
                });
            }
        }
    }
    let mut conds = Conditions::default();
    validate_gains(&spec.gains, &mut conds)?;
    let g = spec.gains;
    let comp = spec.compensator;

    // (29)–(30): the error system and its Lyapunov function.
    let (a_xi, b_xi) = xi_matrices(n, spec.l_bar, &comp, nx_dim);
    let q_xi = spec
        .q_xi
        .unwrap_or_else(|| OMatrix::<T, NX, NX>::identity_generic(nx_dim, nx_dim));
    check_finite(Param::QXi, "q_xi", q_xi.as_slice())?;
    let (p_xi, residual, lambda_min_p, lambda_max_p, lambda_min_q) = if nx == 0 {
        (
            OMatrix::<T, NX, NX>::zeros_generic(nx_dim, nx_dim),
            T::zero(),
            T::one(),
            T::one(),
            T::one(),
        )
    } else {
        let (lq_min, _) = crate::lyapunov::symmetric_extreme_eigenvalues(&q_xi);
        if !conds.check_ge(
            Param::QXi,
            "Q_xi symmetric positive definite: lambda_min(Q_xi) > 0",
            to_f64(lq_min),
            0.0,
            true,
        ) {
            return Err(conds.first_failure().unwrap_or(DesignError::Lyapunov {
                reason: "Q_xi",
                residual: 0.0,
            }));
        }
        let sol = solve_lyapunov(&a_xi, &q_xi).map_err(|e| match e {
            LyapunovError::NotHurwitz { .. } | LyapunovError::Singular => DesignError::NotHurwitz {
                gershgorin_bound: max_real_part_estimate(&a_xi),
            },
            LyapunovError::NoConvergence { residual, .. } => DesignError::Lyapunov {
                reason: "no convergence",
                residual: to_f64(residual),
            },
            LyapunovError::NotPositiveDefinite { lambda_min } => DesignError::Lyapunov {
                reason: "P_xi not positive definite",
                residual: to_f64(lambda_min),
            },
            _ => DesignError::Lyapunov {
                reason: "invalid input",
                residual: f64::NAN,
            },
        })?;
        conds.check_ge(
            Param::LBar,
            "A_xi Hurwitz (29): Lyapunov equation (30) solvable with P_xi > 0",
            1.0,
            0.0,
            true,
        );
        conds.check_lt(
            Param::LBar,
            "(30) relative Lyapunov residual < 1e-8 (f64) / 1e-3 (f32)",
            to_f64(sol.residual),
            residual_limit::<T>(),
        );
        conds.check_ge(
            Param::LBar,
            "P_xi symmetric positive definite: lambda_min(P_xi) > 0",
            to_f64(sol.lambda_min),
            0.0,
            true,
        );
        (sol.p, sol.residual, sol.lambda_min, sol.lambda_max, lq_min)
    };
    if let Some(f) = conds.first_failure() {
        return Err(f);
    }

    // (32): δ_ξ and δ_xξ from δ_φ of (23).
    let (delta_xi, delta_x_xi) = if dphi_needed {
        let dn = spec.delta_phi[n - 1];
        let mut dbar2 = T::zero();
        for &d in &spec.delta_phi[..n - 1] {
            dbar2 += d * d;
        }
        let cl2 = comp.c.norm_squared() + spec.l_bar.iter().fold(T::zero(), |a, &l| a + l * l);
        (dn, dbar2.sqrt() + dn * cl2.sqrt())
    } else {
        (T::zero(), T::zero())
    };

    // (34): k_Q and k_s1.
    let k_q = if nx == 0 {
        T::one()
    } else {
        spec.k_q.unwrap_or(lambda_min_q * crate::scalar::c(0.5))
    };
    if nx > 0 {
        conds.check_ge(Param::KQ, "(34) k_Q > 0", to_f64(k_q), 0.0, true);
        conds.check_lt(
            Param::KQ,
            "(34) k_Q < lambda_min(Q_xi)",
            to_f64(k_q),
            to_f64(lambda_min_q),
        );
        if let Some(f) = conds.first_failure() {
            return Err(f);
        }
    }
    // ARC (φ(x) in α_f, h and τ) has no φ̃ term in (39): δ_ξ = δ_xξ = 0, so
    // (34) reduces to k_s1 ≥ k and k_Q, which only absorbs the cross term
    // δ_xξ‖x_ξ‖|ξ| of (32), plays no role (docs/theory.md §4, "ARC").
    let (required, k_s1_rule) = if dphi_needed {
        (
            g.k + delta_xi + delta_x_xi * delta_x_xi / (crate::scalar::c::<T>(2.0) * k_q),
            "(34) k_s1 >= k + delta_xi + delta_xxi^2/(2 k_Q)",
        )
    } else {
        (g.k, "(34) k_s1 >= k (ARC: no phi~ term)")
    };
    let k_s1 = resolve_k_s1(&g, required, k_s1_rule, &mut conds)?;

    // (38): λ_V and the predicted bounds; the x_ξ rate is
    // (λ_min(Q_ξ) − k_Q)/λ_max(P_ξ) with a φ̃ term and λ_min(Q_ξ)/λ_max(P_ξ)
    // for ARC (no cross term to absorb).
    let k = to_f64(g.k);
    let eps = to_f64(g.epsilon);
    let q_rate = if dphi_needed {
        to_f64(lambda_min_q) - to_f64(k_q)
    } else {
        to_f64(lambda_min_q)
    };
    let lambda_v = if nx == 0 {
        2.0 * k
    } else {
        (q_rate / to_f64(lambda_max_p)).min(2.0 * k)
    };
    let lmin_p = to_f64(lambda_min_p);
    let e1_per_sqrt_vs = if n >= 2 {
        libm::sqrt(2.0 / lmin_p)
    } else if nc == 0 {
        core::f64::consts::SQRT_2
    } else {
        core::f64::consts::SQRT_2
            + libm::sqrt(to_f64(comp.c.norm_squared())) * libm::sqrt(2.0 / lmin_p)
    };
    let vs_final = eps / lambda_v;
    let report = DesignReport {
        n,
        n_c: nc,
        k_s1: to_f64(k_s1),
        k_s1_required: to_f64(required),
        lambda_v,
        epsilon: eps,
        predicted_final_vs: vs_final,
        predicted_final_e1: e1_per_sqrt_vs * libm::sqrt(vs_final),
        e1_per_sqrt_vs,
        conditions: conds,
    };

    // Step constants: ξ = lᵀe + C_c x_c, P_ξB_ξ split into x_c and ē parts.
    let mut l = OVector::<T, N>::from_element_generic(n_dim, U1, T::one());
    for i in 0..n - 1 {
        l[i] = spec.l_bar[i];
    }
    let ncd = comp.b.shape_generic().0;
    let mut pb_c = OVector::<T, NC>::zeros_generic(ncd, U1);
    let mut pb_e = OVector::<T, N>::zeros_generic(n_dim, U1);
    for i in 0..nx {
        let mut acc = T::zero();
        for j in 0..nx {
            acc += p_xi[(i, j)] * b_xi[j];
        }
        if i < nc {
            pb_c[i] = acc;
        } else {
            pb_e[i - nc] = acc;
        }
    }
    let ca = comp.a.tr_mul(&comp.c);
    let cb = comp.c.dot(&comp.b);
    let xi_sys = XiSystem {
        a_xi,
        b_xi,
        q_xi,
        p_xi,
        lyapunov_residual: residual,
        lambda_min_p,
        lambda_max_p,
        lambda_min_q,
        k_q,
        delta_xi,
        delta_x_xi,
    };
    let params = LawParams {
        source: spec.source,
        theta_box: spec.theta_box,
        gamma: spec.gamma,
        l,
        comp,
        ca,
        cb,
        pb_c,
        pb_e,
        k_s1,
        robust_scale: robust_scale(g.robust, g.epsilon),
        delta_phi: None,
        gains: g,
        projection: true,
        u_limits: None,
        fault_input: FaultInput::HoldLast,
    };
    Ok(NormalFormDesign {
        controller: Controller { model, params },
        report,
        xi: xi_sys,
    })
}

fn residual_limit<T: Real>() -> f64 {
    if T::default_epsilon() > crate::scalar::c::<T>(1e-10) {
        1e-3
    } else {
        1e-8
    }
}

/// A cheap upper estimate of the largest real part of A's eigenvalues for the
/// error message (Gershgorin discs): `max_i (a_ii + Σ_{j≠i} |a_ij|)`.
fn max_real_part_estimate<T: Real, NX: Dim>(a: &OMatrix<T, NX, NX>) -> f64
where
    DefaultAllocator: Allocator<NX, NX>,
{
    let mut m = f64::NEG_INFINITY;
    for i in 0..a.nrows() {
        let mut r = to_f64(a[(i, i)]);
        for j in 0..a.ncols() {
            if j != i {
                r += to_f64(a[(i, j)].abs());
            }
        }
        m = m.max(r);
    }
    m
}
