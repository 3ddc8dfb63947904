//! `[plant]` and `[reference]`: the rules of A1 and of a usable reference.

use crate::error::FieldError;
use crate::reference::ReferenceSpec;
use crate::rules::*;
use crate::siso::plan::{LawKind, PlantPlan};
use crate::siso::scenario::{ControllerSpec, PlantSpec, MAX_ORDER};

/// Checks `[plant]` (without `[plant.input]`, which the backstepping law's
/// rules check) and returns it resolved.
pub(super) fn resolve_plant(pl: &PlantSpec) -> Result<PlantPlan, FieldError> {
    let n = pl.order;
    if n == 0 || n > MAX_ORDER {
        return Err(FieldError::new(
            "plant.order",
            n,
            format!("must be in 1..={MAX_ORDER}"),
        ));
    }
    if pl.regressor.is_empty() {
        return Err(FieldError::new(
            "plant.regressor",
            "[]",
            "needs at least one term (p >= 1)",
        ));
    }
    for (i, t) in pl.regressor.iter().enumerate() {
        t.validate(&format!("plant.regressor[{i}]"), n)?;
    }
    let p = pl.regressor.len();
    len("plant.theta", &pl.theta, p, "one per regressor term")?;
    len(
        "plant.theta_min",
        &pl.theta_min,
        p,
        "one per regressor term",
    )?;
    len(
        "plant.theta_max",
        &pl.theta_max,
        p,
        "one per regressor term",
    )?;
    each("plant.theta", &pl.theta, finite)?;
    each("plant.theta_min", &pl.theta_min, finite)?;
    each("plant.theta_max", &pl.theta_max, finite)?;
    for i in 0..p {
        if pl.theta_min[i] >= pl.theta_max[i] {
            return Err(FieldError::new(
                format!("plant.theta_min[{i}]"),
                pl.theta_min[i],
                format!("must be < plant.theta_max[{i}] = {} (A1)", pl.theta_max[i]),
            ));
        }
        if !(pl.theta[i] > pl.theta_min[i] && pl.theta[i] < pl.theta_max[i]) {
            return Err(FieldError::new(
                format!("plant.theta[{i}]"),
                pl.theta[i],
                format!(
                    "must lie strictly inside (theta_min, theta_max) = ({}, {}) (A1)",
                    pl.theta_min[i], pl.theta_max[i]
                ),
            ));
        }
    }
    len("plant.x0", &pl.x0, n, "one per state")?;
    each("plant.x0", &pl.x0, finite)?;
    pl.disturbance.validate("plant.disturbance")?;
    if let Some(d) = pl.delta {
        non_negative("plant.delta", d)?;
    }

    let units = pl.units.clone().unwrap_or_default();
    for (key, unit) in [("time", &units.time), ("y", &units.y), ("u", &units.u)] {
        if let Some(u) = unit {
            unit_text(&format!("plant.units.{key}"), u)?;
        }
    }

    Ok(PlantPlan {
        order: n,
        regressor: pl.regressor.clone(),
        theta: pl.theta.clone(),
        theta_min: pl.theta_min.clone(),
        theta_max: pl.theta_max.clone(),
        x0: pl.x0.clone(),
        disturbance: pl.disturbance.clone(),
        delta: spec_delta(pl),
        input: None,
        units,
    })
}

/// A unit for labels: non-empty, at most 16 characters, none of them a control character.
fn unit_text(path: &str, u: &str) -> Result<(), FieldError> {
    if u.trim().is_empty() || u.chars().count() > 16 || u.chars().any(char::is_control) {
        return Err(FieldError::new(
            path,
            format!("{u:?}"),
            "must be 1 to 16 printable characters",
        ));
    }
    Ok(())
}

/// δ of A1 as the plant table tells it: `plant.delta`, or the disturbance's
/// own bound (the one place this default is applied).
pub(super) fn spec_delta(pl: &PlantSpec) -> f64 {
    pl.delta.unwrap_or_else(|| pl.disturbance.bound())
}

/// Checks `[reference]` against the plant order, the law and the run length.
pub(super) fn check_reference(
    reference: &ReferenceSpec,
    plant: &PlantPlan,
    c: &ControllerSpec,
    t_end: f64,
) -> Result<(), FieldError> {
    let n = plant.order;
    reference.validate("reference")?;
    if let ReferenceSpec::FilteredSquare { period, .. } = &reference {
        if t_end / (0.5 * period) > 1e9 {
            return Err(FieldError::new(
                "reference.period",
                period,
                format!(
                    "too short for t_end = {}: at most 1e9 switchings per run",
                    t_end
                ),
            ));
        }
    }
    let backstepping = c.law == LawKind::DcarcBackstepping;
    if let ReferenceSpec::FilteredSquare { order, .. } = &reference {
        if backstepping && *order < n + 2 {
            return Err(FieldError::new(
                "reference.order",
                order,
                format!(
                    "must be >= n + 2 = {} for law = \"dcarc_backstepping\", so that y_d^(n+1), which the law (46) uses, is continuous",
                    n + 2
                ),
            ));
        }
        if *order < n + 1 {
            return Err(FieldError::new(
                "reference.order",
                order,
                format!(
                    "must be >= n + 1 = {} so that y_d^(n), which the law uses, is continuous",
                    n + 1
                ),
            ));
        }
    }

    Ok(())
}
