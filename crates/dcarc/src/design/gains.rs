//! The checks on the gains that the first-order and the normal-form designs
//! share: `k > 0`, `ε > 0`, a given `h ≥ 0`, a finite `k_s1`, and `k_s1`
//! against its required minimum ((6), (12), (34)).

use super::report::Conditions;
use crate::error::{DesignError, Param};
use crate::law::Gains;
use crate::robust::HBound;
use crate::scalar::{to_f64, Real};

/// Checks `k`, `ε`, a given `h` and a given `k_s1`, recording `k > 0` and
/// `ε > 0` in `conds`.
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
