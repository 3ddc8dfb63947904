//! Errors returned by fallible construction and design.
//!
//! Every variant names the violated condition with the numbers on both sides,
//! so a refused design can be fixed without reading the source.

use core::fmt;

/// Why a parameter set or a controller design was refused.
#[derive(Debug, Clone, PartialEq)]
pub enum DesignError {
    /// A single value breaks a rule (`value` is reported as `f64`).
    InvalidValue {
        /// Name of the parameter, e.g. `"epsilon"` or `"theta_min"`.
        name: &'static str,
        /// Element index for vector-valued parameters.
        index: Option<usize>,
        /// The value found.
        value: f64,
        /// The rule it breaks, e.g. `"must be finite and > 0"`.
        rule: &'static str,
    },
    /// Two dimensions that must agree do not.
    Dimension {
        /// What was measured, e.g. `"l_bar length"`.
        name: &'static str,
        /// The length required.
        expected: usize,
        /// The length found.
        found: usize,
    },
    /// A design inequality `lhs ≥ rhs` (or `lhs < rhs`, as named) fails.
    Condition {
        /// The condition, with its equation number, e.g. `"(34) k_s1 >= k + delta_xi + delta_xxi^2/(2 k_Q)"`.
        name: &'static str,
        /// Left-hand side value.
        lhs: f64,
        /// Right-hand side value.
        rhs: f64,
    },
    /// `A_ξ` of eq. (29) is not Hurwitz, so `G_ξ(s)` of eq. (26) is unstable.
    NotHurwitz {
        /// Gershgorin upper bound on the largest real part of the eigenvalues
        /// (the `no_std` core computes no eigenvalues; `dcarc design` prints them).
        gershgorin_bound: f64,
    },
    /// The Lyapunov equation (30) could not be solved to the required accuracy.
    Lyapunov {
        /// What went wrong, in words.
        reason: &'static str,
        /// Relative residual reached, when known.
        residual: f64,
    },
}

impl fmt::Display for DesignError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DesignError::InvalidValue { name, index: Some(i), value, rule } => {
                write!(f, "{name}[{i}] = {value}: {rule}")
            }
            DesignError::InvalidValue { name, index: None, value, rule } => {
                write!(f, "{name} = {value}: {rule}")
            }
            DesignError::Dimension { name, expected, found } => {
                write!(f, "{name} = {found}: must be {expected}")
            }
            DesignError::Condition { name, lhs, rhs } => {
                write!(f, "design condition {name} fails: lhs = {lhs}, rhs = {rhs}")
            }
            DesignError::NotHurwitz { gershgorin_bound } => write!(
                f,
                "A_xi (29) is not Hurwitz (Gershgorin bound on the eigenvalues' real parts: {gershgorin_bound}): \
                 G_xi(s) of (26) is unstable; choose l_bar / the compensator so that \
                 s^(n-1) + l_(n-1) s^(n-2) + ... + l_1 + G_c(s) has its roots in the open left half-plane"
            ),
            DesignError::Lyapunov { reason, residual } => {
                write!(f, "Lyapunov equation (30) not solved: {reason} (relative residual {residual})")
            }
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for DesignError {}
