//! What a design reports: every inequality it checked ([`Condition`],
//! [`Conditions`], no allocation) and what it guarantees ([`DesignReport`],
//! the envelope of Theorems 1–4 part A).

use crate::error::{DesignError, Param};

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
