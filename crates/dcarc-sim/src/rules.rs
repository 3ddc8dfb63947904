//! Rule helpers shared by every validation in the crate — scenarios,
//! references, disturbances, integrator options — so that one rule is
//! worded one way: each error names the key path, the value and the rule.

use crate::error::FieldError;

/// `v` finite.
pub fn finite(path: &str, v: f64) -> Result<(), FieldError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(FieldError::new(path, v, "must be a finite number"))
    }
}

/// `v` finite and > 0.
pub fn positive(path: &str, v: f64) -> Result<(), FieldError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(FieldError::new(path, v, "must be finite and > 0"))
    }
}

/// `v` finite and ≥ 0.
pub fn non_negative(path: &str, v: f64) -> Result<(), FieldError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(FieldError::new(path, v, "must be finite and >= 0"))
    }
}

/// Every entry satisfies `rule`; errors name `path[i]`.
pub fn each(
    path: &str,
    v: &[f64],
    rule: fn(&str, f64) -> Result<(), FieldError>,
) -> Result<(), FieldError> {
    for (i, &x) in v.iter().enumerate() {
        rule(&format!("{path}[{i}]"), x)?;
    }
    Ok(())
}

/// Length check.
pub fn len(path: &str, v: &[f64], expected: usize, what: &str) -> Result<(), FieldError> {
    if v.len() == expected {
        Ok(())
    } else {
        Err(FieldError::new(
            path,
            format!("{:?} (length {})", v, v.len()),
            format!("must have {expected} entries ({what})"),
        ))
    }
}

/// The key path of `field` inside the table at `path`: `{path}.{field}`.
pub fn at(path: &str, field: &str) -> String {
    format!("{path}.{field}")
}
