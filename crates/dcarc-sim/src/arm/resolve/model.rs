//! Where a manipulator's model comes from: a URDF, through the loader the
//! resolver is given (so that tests can hand it another), or one inline
//! linear axis (`[plant.joint]`, the linear-motor case).

use crate::arm::model::LinearAxis;
use crate::arm::plan::{defaults, ArmModelKind};
use crate::arm::scenario::{ArmPlantSpec, InlineJointSpec};
use crate::error::FieldError;
use crate::rules::*;
use std::path::Path;

/// What a model source gives the resolver besides the model itself.
#[derive(Debug, Clone)]
pub struct LoadedModel {
    /// The model.
    pub model: ArmModelKind,
    /// The nominal θ_0 (the URDF's inertial values, friction from `<dynamics>`).
    pub nominal: Vec<f64>,
    /// Joint limits `[lower, upper]` where the URDF states them.
    pub limits: Vec<Option<[f64; 2]>>,
    /// Every frame a payload may be attached to.
    pub frames: Vec<String>,
}

/// How the resolver obtains a URDF model (`dcarc_rbd::urdf` in the build
/// that has it): from the URDF path, the tip link, gravity, whether to add
/// friction columns (with their `v_c`), rotor inertia columns and a payload frame.
pub struct UrdfRequest<'a> {
    /// The URDF file.
    pub path: &'a Path,
    /// The tip link (`plant.tip`).
    pub tip: Option<&'a str>,
    /// Gravity.
    pub gravity: [f64; 3],
    /// Add the friction columns (viscous `f_v`, Coulomb `f_c`).
    pub friction: bool,
    /// The Coulomb velocity scales `v_c` (positive; `None`: 0.01 for every joint).
    pub v_c: Option<Vec<f64>>,
    /// Add the rotor inertia columns.
    pub rotor_inertia: bool,
    /// The payload frame, to add the payload's 10 columns.
    pub payload_frame: Option<&'a str>,
}

/// Loads a URDF model; `Err` is the rule broken, worded for `plant.urdf`.
pub type UrdfLoader = fn(&UrdfRequest<'_>) -> Result<LoadedModel, String>;

impl ArmModelKind {
    /// The number of joints of the model.
    pub(super) fn joints_of(&self) -> usize {
        self.dynamics().joint_names().len()
    }
}

/// The model: the URDF (via `urdf`) or the inline joint.
pub(super) fn load_model(
    pl: &ArmPlantSpec,
    base: &Path,
    urdf: UrdfLoader,
) -> Result<LoadedModel, FieldError> {
    let gravity = pl.gravity.unwrap_or(defaults::GRAVITY);
    for (i, g) in gravity.iter().enumerate() {
        finite(&format!("plant.gravity[{i}]"), *g)?;
    }
    match (&pl.urdf, &pl.joint) {
        (Some(_), Some(_)) => Err(FieldError::new(
            "plant.joint",
            "(given)",
            "give either plant.urdf or an inline [plant.joint], not both",
        )),
        (None, None) => Err(FieldError::new(
            "plant.urdf",
            "(missing)",
            "a manipulator needs a URDF (plant.urdf) or one inline joint ([plant.joint])",
        )),
        (None, Some(j)) => {
            if let Some(t) = &pl.tip {
                return Err(FieldError::new(
                    "plant.tip",
                    format!("{t:?}"),
                    "only used with plant.urdf (an inline joint is its own tip)",
                ));
            }
            inline_model(pl, j, gravity)
        }
        (Some(file), None) => {
            let path = base.join(file);
            let v_c = pl.friction.as_ref().and_then(|f| f.v_c.clone());
            if let Some(v) = &v_c {
                each("plant.friction.v_c", v, positive)?;
            }
            let req = UrdfRequest {
                path: &path,
                tip: pl.tip.as_deref(),
                gravity,
                friction: pl.friction.is_some(),
                v_c: v_c.clone(),
                rotor_inertia: pl.rotor_inertia.is_some(),
                payload_frame: pl.payload.as_ref().map(|p| p.frame.as_str()),
            };
            let loaded = urdf(&req).map_err(|rule| {
                // An unknown tip or payload frame is that key's error.
                if let (Some(p), Some(rest)) = (&pl.payload, rule.strip_prefix("frame: ")) {
                    return FieldError::new("plant.payload.frame", format!("{:?}", p.frame), rest);
                }
                if let (Some(t), Some(rest)) = (&pl.tip, rule.strip_prefix("tip: ")) {
                    return FieldError::new("plant.tip", format!("{t:?}"), rest);
                }
                FieldError::new("plant.urdf", format!("{file:?}"), rule)
            })?;
            if let Some(v) = &v_c {
                len(
                    "plant.friction.v_c",
                    v,
                    loaded.model.joints_of(),
                    "one per joint",
                )?;
            }
            Ok(loaded)
        }
    }
}

/// `v_c` of `n` joints (default 0.01), each > 0.
fn v_c(v: Option<&[f64]>, n: usize) -> Result<Vec<f64>, FieldError> {
    match v {
        Some(v) => {
            len("plant.friction.v_c", v, n, "one per joint")?;
            each("plant.friction.v_c", v, positive)?;
            Ok(v.to_vec())
        }
        None => Ok(vec![defaults::V_C; n]),
    }
}

/// The inline linear axis of `[plant.joint]`.
fn inline_model(
    pl: &ArmPlantSpec,
    j: &InlineJointSpec,
    gravity: [f64; 3],
) -> Result<LoadedModel, FieldError> {
    positive("plant.joint.mass", j.mass)?;
    let axis = j.axis.unwrap_or([1.0, 0.0, 0.0]);
    for (i, a) in axis.iter().enumerate() {
        finite(&format!("plant.joint.axis[{i}]"), *a)?;
    }
    let norm = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
    if norm.is_nan() || norm <= 0.0 {
        return Err(FieldError::new(
            "plant.joint.axis",
            format!("{axis:?}"),
            "must not be the zero vector",
        ));
    }
    let range_ok = j.range[0].is_finite() && j.range[1].is_finite() && j.range[0] < j.range[1];
    if !range_ok {
        return Err(FieldError::new(
            "plant.joint.range",
            format!("{:?}", j.range),
            "must be [lower, upper] with finite lower < upper",
        ));
    }
    if pl.rotor_inertia.is_some() {
        return Err(FieldError::new(
            "plant.rotor_inertia",
            "(given)",
            "not used by an inline joint: a linear axis's moving mass (plant.joint.mass) includes it",
        ));
    }
    if let Some(p) = &pl.payload {
        return Err(FieldError::new(
            "plant.payload.frame",
            format!("{:?}", p.frame),
            "an inline joint has no frames: add the payload's mass to plant.joint.mass \
             (or describe the arm in a URDF)",
        ));
    }
    if let Some(r) = &pl.joint_ranges {
        return Err(FieldError::new(
            "plant.joint_ranges",
            format!("{r:?}"),
            "an inline joint's range is plant.joint.range",
        ));
    }
    let friction_vc = match &pl.friction {
        Some(f) => Some(v_c(f.v_c.as_deref(), 1)?[0]),
        None => None,
    };
    let (pitch, harmonics, sin, cos) = match &j.cogging {
        None => (1.0, Vec::new(), Vec::new(), Vec::new()),
        Some(c) => {
            positive("plant.joint.cogging.pitch", c.pitch)?;
            if c.harmonics.is_empty() {
                return Err(FieldError::new(
                    "plant.joint.cogging.harmonics",
                    "[]",
                    "needs at least one harmonic",
                ));
            }
            for (i, &k) in c.harmonics.iter().enumerate() {
                if k == 0 || c.harmonics[..i].contains(&k) {
                    return Err(FieldError::new(
                        format!("plant.joint.cogging.harmonics[{i}]"),
                        k,
                        "harmonics must be distinct and >= 1",
                    ));
                }
            }
            let h = c.harmonics.len();
            len("plant.joint.cogging.sin", &c.sin, h, "one per harmonic")?;
            each("plant.joint.cogging.sin", &c.sin, finite)?;
            let cos = c.cos.clone().unwrap_or_else(|| vec![0.0; h]);
            len("plant.joint.cogging.cos", &cos, h, "one per harmonic")?;
            each("plant.joint.cogging.cos", &cos, finite)?;
            (c.pitch, c.harmonics.clone(), c.sin.clone(), cos)
        }
    };
    let gravity_along = (gravity[0] * axis[0] + gravity[1] * axis[1] + gravity[2] * axis[2]) / norm;
    let ax = LinearAxis {
        gravity_along,
        friction_vc,
        pitch,
        harmonics,
    };
    // Nominal: the stated values (friction: 0 unless [plant.friction] says).
    let mut nominal = vec![j.mass];
    if friction_vc.is_some() {
        nominal.extend([0.0, 0.0]);
    }
    for (s, c) in sin.iter().zip(&cos) {
        nominal.extend([*s, *c]);
    }
    Ok(LoadedModel {
        model: ArmModelKind::Axis(ax),
        nominal,
        limits: vec![Some(j.range)],
        frames: Vec::new(),
    })
}
