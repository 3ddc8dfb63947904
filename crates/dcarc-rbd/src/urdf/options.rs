//! The loader's options and their checks: gravity, the Coulomb velocity scale, the joints to
//! lock.

use super::error::{list, UrdfError, UrdfErrorKind};

/// Options of the loader.
#[derive(Clone, Debug, PartialEq)]
pub struct UrdfOptions {
    /// The tip link: the chain is the path from the root to it (default: the unique chain of
    /// moving joints).
    pub tip: Option<String>,
    /// Gravity in the root frame (default `[0, 0, −9.81]`).
    pub gravity: [f64; 3],
    /// Add viscous `f_v` and Coulomb `f_c` columns to every moving joint, nominal values from
    /// `<dynamics damping friction>` (default: false).
    pub friction: bool,
    /// The velocity scale `v_c` of the Coulomb columns `tanh(q̇ / v_c)` (default 0.01, in rad/s
    /// or m/s).
    pub coulomb_velocity: f64,
    /// Add a rotor-inertia column `I_a` to every moving joint, nominal 0 (default: false).
    pub rotor_inertia: bool,
    /// Add payload columns for a payload in this frame (a link name; default: none). Its
    /// nominal parameters are 0 (no payload).
    pub payload_frame: Option<String>,
    /// Moving joints to lock at the given position (treated as fixed there).
    pub lock: Vec<(String, f64)>,
    /// Lock every moving joint off the root → tip path at `q = 0` (default: false, refuse them).
    pub lock_branches: bool,
}

impl Default for UrdfOptions {
    fn default() -> Self {
        Self {
            tip: None,
            gravity: [0.0, 0.0, -9.81],
            friction: false,
            coulomb_velocity: 0.01,
            rotor_inertia: false,
            payload_frame: None,
            lock: Vec::new(),
            lock_branches: false,
        }
    }
}

/// Refuses a non-finite gravity and, with friction columns, a Coulomb velocity scale that is
/// not positive and finite.
pub(super) fn check(opts: &UrdfOptions) -> Result<(), UrdfError> {
    if opts.gravity.iter().any(|g| !g.is_finite()) {
        return Err(UrdfError::new(
            UrdfErrorKind::BadOption,
            "option `gravity`",
            format!("{:?}", opts.gravity),
            "must be finite",
        ));
    }
    if opts.friction && !(opts.coulomb_velocity.is_finite() && opts.coulomb_velocity > 0.0) {
        return Err(UrdfError::new(
            UrdfErrorKind::BadOption,
            "option `coulomb_velocity`",
            opts.coulomb_velocity.to_string(),
            "the Coulomb velocity scale v_c must be positive and finite",
        ));
    }
    Ok(())
}

/// The position each joint of the document is locked at by [`UrdfOptions::lock`] (`None`:
/// not locked), indexed like `doc.joints`; refuses an unknown joint or a non-finite position.
pub(super) fn lock_positions(
    doc: &urdf_rs::Robot,
    opts: &UrdfOptions,
) -> Result<Vec<Option<f64>>, UrdfError> {
    let joint_names: Vec<&str> = doc.joints.iter().map(|j| j.name.as_str()).collect();
    let mut lock_at: Vec<Option<f64>> = vec![None; doc.joints.len()];
    for (name, q) in &opts.lock {
        let Some(k) = joint_names.iter().position(|j| j == name) else {
            return Err(UrdfError::new(
                UrdfErrorKind::UnknownName,
                "option `lock`",
                format!("\"{name}\""),
                format!("no such joint; the joints are {}", list(&joint_names)),
            ));
        };
        if !q.is_finite() {
            return Err(UrdfError::new(
                UrdfErrorKind::BadOption,
                "option `lock`",
                format!("\"{name}\" at {q}"),
                "the locked position must be finite",
            ));
        }
        lock_at[k] = Some(*q);
    }
    Ok(lock_at)
}
