//! Design-time checks and predicted bounds: the gain conditions (12)/(34),
//! the decay rate λ_V of (38) and the guaranteed final accuracy of
//! Theorems 1–3.
//!
//! A design that breaks a condition is refused with a [`DesignError`] naming
//! the condition and both sides' numbers; a design that passes comes with a
//! [`DesignReport`] listing every condition checked.

use crate::error::DesignError;
use crate::law::{
    Compensator, Controller, DeltaPhi, FaultInput, Gains, LawDims, LawParams, RegressorSource,
};
use crate::model::Model;
use crate::param::{AdaptationRate, ParamBox};
use crate::robust::HBound;
use crate::scalar::{to_f64, Real};
use nalgebra::{DefaultAllocator, Dim, OVector, U1};

/// Maximum number of conditions a report lists.
pub const MAX_CONDITIONS: usize = 12;

/// One inequality checked at design time: `lhs ≥ rhs` unless the name says otherwise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Condition {
    /// The condition with its equation number, e.g. `"(12) k_s1 >= k + delta_phi"`.
    pub name: &'static str,
    /// Left-hand side.
    pub lhs: f64,
    /// Right-hand side.
    pub rhs: f64,
    /// Whether it holds.
    pub holds: bool,
}

/// A fixed-capacity list of [`Condition`]s (no allocation).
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
            }; MAX_CONDITIONS],
            len: 0,
        }
    }
}

impl Conditions {
    /// Records `lhs ≥ rhs` (`strict`: `lhs > rhs`) under `name`; returns whether it holds.
    pub fn check_ge(&mut self, name: &'static str, lhs: f64, rhs: f64, strict: bool) -> bool {
        let holds = if strict { lhs > rhs } else { lhs >= rhs };
        self.push(Condition {
            name,
            lhs,
            rhs,
            holds,
        });
        holds
    }

    /// Records `lhs < rhs` under `name`; returns whether it holds.
    pub fn check_lt(&mut self, name: &'static str, lhs: f64, rhs: f64) -> bool {
        let holds = lhs < rhs;
        self.push(Condition {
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
                name: c.name,
                lhs: c.lhs,
                rhs: c.rhs,
            })
    }
}

/// What a successful design guarantees (Theorems 1–3), in `f64`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DesignReport {
    /// Plant order n.
    pub n: usize,
    /// Compensator order n_c.
    pub n_c: usize,
    /// The constant linear gain `k_s1` used.
    pub k_s1: f64,
    /// The smallest `k_s1` the condition (12)/(34) allows.
    pub k_s1_required: f64,
    /// Exponential rate λ_V of the Lyapunov bound (38) (2k for n = 1).
    pub lambda_v: f64,
    /// ε of the robust term.
    pub epsilon: f64,
    /// Final bound on the Lyapunov function: `V_s(∞) ≤ ε/λ_V`.
    pub predicted_final_vs: f64,
    /// Final bound on the output error `|e_1(∞)|` (√(ε/k) for n = 1, Theorem 1/2).
    pub predicted_final_e1: f64,
    /// Every inequality checked.
    pub conditions: Conditions,
}

impl DesignReport {
    /// The Theorem 1/2/3 part A envelope on the Lyapunov function,
    /// `V(t) ≤ e^{−λ_V t} V(0) + (ε/λ_V)(1 − e^{−λ_V t})` (eq. (38)).
    pub fn vs_envelope(&self, v0: f64, t: f64) -> f64 {
        lyapunov_envelope(self.lambda_v, self.epsilon, v0, t)
    }
}

/// `e^{−λ t} V0 + (ε/λ)(1 − e^{−λ t})`, the bound of Theorems 1–4 part A.
/// For n = 1 with `V = ½z²` and `λ = 2k` it is Theorem 1's
/// `z² ≤ e^{−2kt} z(0)² + (ε/k)(1 − e^{−2kt})`.
pub fn lyapunov_envelope(lambda: f64, epsilon: f64, v0: f64, t: f64) -> f64 {
    let decay = libm::exp(-lambda * t);
    decay * v0 + (epsilon / lambda) * (1.0 - decay)
}

/// A designed controller with its report.
pub type Designed<T, M, N, P, NC> = (Controller<T, M, N, P, NC>, DesignReport);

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
            name: "k",
            index: None,
            value: to_f64(g.k),
            rule: "must be finite and > 0",
        });
    }
    if !(g.epsilon.is_finite() && g.epsilon > T::zero()) {
        return Err(DesignError::InvalidValue {
            name: "epsilon",
            index: None,
            value: to_f64(g.epsilon),
            rule: "must be finite and > 0",
        });
    }
    if let HBound::Given(h) = g.h_bound {
        if !(h.is_finite() && h >= T::zero()) {
            return Err(DesignError::InvalidValue {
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
                name: "k_s1",
                index: None,
                value: to_f64(k_s1),
                rule: "must be finite",
            });
        }
    }
    conds.check_ge("k > 0", to_f64(g.k), 0.0, true);
    conds.check_ge("epsilon > 0", to_f64(g.epsilon), 0.0, true);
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
    if !conds.check_ge(name, to_f64(k_s1), to_f64(required), false) {
        return Err(DesignError::Condition {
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
/// `n` and `n_c` are the dimension values (`U1`/`Const<0>` or `Dyn(1)`/`Dyn(0)`);
/// anything else is refused. Checks `k > 0`, `ε > 0`, `Γ ≥ 0`, the box, and
/// condition (12) `k_s1 ≥ k + δ_φ` for a constant δ_φ (for the on-line
/// options the term `δ_φ(x,t)` is added to `k_s1` at every step, so (12)
/// holds by construction). The report carries Theorem 1/2's λ_V = 2k and
/// final bound `|z(∞)| ≤ √(ε/k)`.
pub fn first_order<T: Real, M: Model<T>, N: Dim, P: Dim, NC: Dim>(
    model: M,
    spec: FirstOrderSpec<T, P>,
    n: N,
    n_c: NC,
) -> Result<Designed<T, M, N, P, NC>, DesignError>
where
    DefaultAllocator: LawDims<N, P, NC>,
{
    if n.value() != 1 {
        return Err(DesignError::Dimension {
            name: "plant order n (first-order design)",
            expected: 1,
            found: n.value(),
        });
    }
    if n_c.value() != 0 {
        return Err(DesignError::Dimension {
            name: "compensator order n_c (first-order design)",
            expected: 0,
            found: n_c.value(),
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
    let mut conds = Conditions::default();
    validate_gains(&spec.gains, &mut conds)?;
    let g = spec.gains;
    let (delta_phi, required, name) = match spec.source {
        RegressorSource::Measured => (None, g.k, "(6) k_s1 >= k"),
        RegressorSource::Desired => match spec.delta_phi {
            DeltaPhi::Constant(d) => {
                if !(d.is_finite() && d >= T::zero()) {
                    return Err(DesignError::InvalidValue {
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
        conditions: conds,
    };
    let params = LawParams {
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
        delta_phi,
        gains: g,
        projection: true,
        u_limits: None,
        fault_input: FaultInput::HoldLast,
    };
    Ok((Controller { model, params }, report))
}
