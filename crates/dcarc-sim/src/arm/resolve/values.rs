//! Values written in a manipulator scenario: a parameter named by string
//! (with the closest-name hint), a per-entry value (one for all, or one
//! each), a gain (a number, a diagonal or a matrix).

use crate::arm::scenario::{EachSpec, GainSpec};
use crate::error::FieldError;
use crate::rules::*;
use crate::scenario::source::closest;

/// The index of parameter `name` at `path`, or the error naming the closest one.
pub(super) fn param_index(names: &[String], name: &str, path: &str) -> Result<usize, FieldError> {
    names.iter().position(|n| n == name).ok_or_else(|| {
        let hint = match closest(name, names.iter().map(String::as_str)) {
            Some(k) => format!("did you mean `{k}`?"),
            None => format!(
                "the parameters are {}",
                names
                    .iter()
                    .take(12)
                    .map(|n| format!("`{n}`"))
                    .collect::<Vec<_>>()
                    .join(", ")
                    + if names.len() > 12 { ", …" } else { "" }
            ),
        };
        FieldError::new(
            path,
            format!("{name:?}"),
            format!("not a parameter of this arm; {hint}"),
        )
    })
}

/// `path."name"`: the key path of a name-keyed entry.
pub(super) fn named(path: &str, name: &str) -> String {
    format!("{path}.\"{name}\"")
}

/// A per-entry value: `k` entries (one for all, or an array of `k`), each by `rule`.
pub(super) fn each_of(
    path: &str,
    v: &EachSpec,
    k: usize,
    what: &str,
    rule: fn(&str, f64) -> Result<(), FieldError>,
) -> Result<Vec<f64>, FieldError> {
    match v {
        EachSpec::All(x) => {
            rule(path, *x)?;
            Ok(vec![*x; k])
        }
        EachSpec::Each(xs) => {
            len(path, xs, k, what)?;
            each(path, xs, rule)?;
            Ok(xs.clone())
        }
    }
}

/// A gain as an `n × n` column-major symmetric positive definite matrix
/// (a matrix's symmetric part is used, as the spec says).
pub(super) fn gain(path: &str, g: &GainSpec, n: usize) -> Result<Vec<f64>, FieldError> {
    let mut m = vec![0.0; n * n];
    match g {
        GainSpec::Scalar(k) => {
            positive(path, *k)?;
            for i in 0..n {
                m[i + n * i] = *k;
            }
        }
        GainSpec::Diagonal(d) => {
            len(path, d, n, "one per joint (a diagonal)")?;
            each(path, d, positive)?;
            for i in 0..n {
                m[i + n * i] = d[i];
            }
        }
        GainSpec::Matrix(rows) => {
            if rows.len() != n || rows.iter().any(|r| r.len() != n) {
                return Err(FieldError::new(
                    path,
                    format!("{rows:?}"),
                    format!("must be {n} rows of {n} entries (an n × n matrix)"),
                ));
            }
            for (i, r) in rows.iter().enumerate() {
                each(&format!("{path}[{i}]"), r, finite)?;
            }
            for i in 0..n {
                for j in 0..n {
                    m[i + n * j] = 0.5 * (rows[i][j] + rows[j][i]);
                }
            }
            let (lo, _) = crate::arm::model::eigen_range(&m, n);
            if lo.is_nan() || lo <= 0.0 {
                return Err(FieldError::new(
                    path,
                    format!("{rows:?}"),
                    format!(
                        "its symmetric part must be positive definite (smallest eigenvalue {lo:.6e})"
                    ),
                ));
            }
        }
    }
    Ok(m)
}
