//! The payload's 10 inertial parameters (`[plant.payload]` and its
//! `change`): from a mass, a centre of mass and an inertia about it (the
//! parallel-axis theorem to the frame origin), or given directly.

use crate::arm::scenario::{PayloadChangeSpec, PayloadSpec};
use crate::error::FieldError;
use crate::rules::*;

/// The payload's 10 parameters from `mass`/`com`/`inertia` or `params` at `path`.
fn payload_inertia(
    mass: Option<f64>,
    com: Option<[f64; 3]>,
    inertia: Option<[f64; 6]>,
    params: Option<[f64; 10]>,
    path: &str,
) -> Result<[f64; 10], FieldError> {
    if let Some(p) = params {
        if mass.is_some() || com.is_some() || inertia.is_some() {
            return Err(FieldError::new(
                format!("{path}.params"),
                "(given)",
                "give either params (10 values) or mass/com/inertia, not both",
            ));
        }
        for (i, v) in p.iter().enumerate() {
            finite(&format!("{path}.params[{i}]"), *v)?;
        }
        return Ok(p);
    }
    let m = mass.unwrap_or(0.0);
    non_negative(&format!("{path}.mass"), m)?;
    let c = com.unwrap_or([0.0; 3]);
    for (i, v) in c.iter().enumerate() {
        finite(&format!("{path}.com[{i}]"), *v)?;
    }
    let ic = inertia.unwrap_or([0.0; 6]);
    for (i, v) in ic.iter().enumerate() {
        finite(&format!("{path}.inertia[{i}]"), *v)?;
    }
    // About the frame origin (parallel axis): I_o = I_c + m (cᵀc 1 − c cᵀ),
    // order [xx, xy, yy, xz, yz, zz].
    let (x, y, z) = (c[0], c[1], c[2]);
    Ok([
        m,
        m * x,
        m * y,
        m * z,
        ic[0] + m * (y * y + z * z),
        ic[1] - m * x * y,
        ic[2] + m * (x * x + z * z),
        ic[3] - m * x * z,
        ic[4] - m * y * z,
        ic[5] + m * (x * x + y * y),
    ])
}

pub(super) fn payload_params(p: &PayloadSpec, path: &str) -> Result<[f64; 10], FieldError> {
    payload_inertia(p.mass, p.com, p.inertia, p.params, path)
}

pub(super) fn payload_change_params(c: &PayloadChangeSpec) -> Result<[f64; 10], FieldError> {
    finite("plant.payload.change.t", c.t)?;
    payload_inertia(c.mass, c.com, c.inertia, c.params, "plant.payload.change")
}

/// The payload columns' names, in the order of the 10 parameters.
pub const PAYLOAD_NAMES: [&str; 10] = [
    "payload.m",
    "payload.mc_x",
    "payload.mc_y",
    "payload.mc_z",
    "payload.I_xx",
    "payload.I_xy",
    "payload.I_yy",
    "payload.I_xz",
    "payload.I_yz",
    "payload.I_zz",
];

pub(super) fn write_payload(names: &[String], theta: &mut [f64], params: &[f64; 10]) {
    for (k, pn) in PAYLOAD_NAMES.iter().enumerate() {
        if let Some(j) = names.iter().position(|n| n == pn) {
            theta[j] = params[k];
        }
    }
}
