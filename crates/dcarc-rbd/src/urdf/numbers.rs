//! The numbers of each element, checked (a NaN anywhere is refused) and converted: a joint's
//! `<origin>`, `<axis>`, `<limit>` and `<dynamics>`, a link's `<inertial>`.

use super::error::{joint as joint_el, link as link_el, triple, UrdfError, UrdfErrorKind};
use super::tree::is_moving;
use crate::inertial;
use crate::rpy_matrix;
use crate::spatial::Xform;
use nalgebra::{Matrix3, Vector3};
use urdf_rs::JointType;

/// Limits of a moving joint; `None` where the URDF gives none (a `continuous` joint's
/// position, a missing `<limit>`, which urdf-rs reads as all zeros, an infinite value of
/// URDF 1.2, or a zero effort/velocity).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct JointLimits {
    /// Lower position limit (rad or m).
    pub lower: Option<f64>,
    /// Upper position limit (rad or m).
    pub upper: Option<f64>,
    /// Effort limit (N·m or N).
    pub effort: Option<f64>,
    /// Velocity limit (rad/s or m/s).
    pub velocity: Option<f64>,
}

/// An `<origin>` as a transform (`R = rpy_matrix(rpy)`, `p = xyz`); refuses non-finite numbers.
fn pose(p: &urdf_rs::Pose, element: &str, what: &str) -> Result<Xform<f64>, UrdfError> {
    for (name, v) in [("xyz", &p.xyz.0), ("rpy", &p.rpy.0)] {
        if v.iter().any(|x| !x.is_finite()) {
            return Err(UrdfError::new(
                UrdfErrorKind::NotFinite,
                element,
                format!("{what} {name} = {}", triple(v)),
                "must be three finite numbers",
            ));
        }
    }
    Ok(Xform {
        r: rpy_matrix(p.rpy.0),
        p: Vector3::from(p.xyz.0),
    })
}

/// Checks the numbers of a joint: origin, axis (moving joints), limits, dynamics.
pub(super) fn check_joint(j: &urdf_rs::Joint) -> Result<Xform<f64>, UrdfError> {
    let el = joint_el(&j.name);
    let origin = pose(&j.origin, &el, "<origin>")?;
    if is_moving(&j.joint_type) {
        let a = &j.axis.xyz.0;
        if a.iter().any(|x| !x.is_finite()) {
            return Err(UrdfError::new(
                UrdfErrorKind::NotFinite,
                el,
                format!("<axis xyz={}>", triple(a)),
                "must be three finite numbers",
            ));
        }
        if a.iter().all(|x| *x == 0.0) {
            return Err(UrdfError::new(
                UrdfErrorKind::BadAxis,
                el,
                format!("<axis xyz={}>", triple(a)),
                "the joint axis must be nonzero",
            ));
        }
        let l = &j.limit;
        for (name, v) in [
            ("lower", l.lower),
            ("upper", l.upper),
            ("effort", l.effort),
            ("velocity", l.velocity),
        ] {
            if v.is_nan() {
                return Err(UrdfError::new(
                    UrdfErrorKind::NotFinite,
                    el,
                    format!("<limit {name}=\"NaN\">"),
                    "limits must be numbers",
                ));
            }
        }
        if l.lower > l.upper {
            return Err(UrdfError::new(
                UrdfErrorKind::BadLimits,
                el,
                format!("<limit lower=\"{}\" upper=\"{}\">", l.lower, l.upper),
                "the lower limit must not exceed the upper limit",
            ));
        }
        for (name, v) in [("effort", l.effort), ("velocity", l.velocity)] {
            if v < 0.0 {
                return Err(UrdfError::new(
                    UrdfErrorKind::BadLimits,
                    el,
                    format!("<limit {name}=\"{v}\">"),
                    "must not be negative",
                ));
            }
        }
        if let Some(d) = &j.dynamics {
            for (name, v) in [("damping", d.damping), ("friction", d.friction)] {
                if !v.is_finite() {
                    return Err(UrdfError::new(
                        UrdfErrorKind::NotFinite,
                        el,
                        format!("<dynamics {name}=\"{v}\">"),
                        "must be a finite number",
                    ));
                }
                if v < 0.0 {
                    return Err(UrdfError::new(
                        UrdfErrorKind::BadDynamics,
                        el,
                        format!("<dynamics {name}=\"{v}\">"),
                        "must not be negative",
                    ));
                }
            }
        }
    }
    Ok(origin)
}

/// The 10 parameters of a link's `<inertial>` about the link frame origin.
pub(super) fn link_params(l: &urdf_rs::Link) -> Result<[f64; 10], UrdfError> {
    let el = link_el(&l.name);
    let inl = &l.inertial;
    let m = inl.mass.value;
    if !m.is_finite() || m < 0.0 {
        return Err(UrdfError::new(
            UrdfErrorKind::BadMass,
            el,
            format!("<mass value=\"{m}\">"),
            "a mass must be finite and not negative",
        ));
    }
    let i = &inl.inertia;
    let entries = [
        ("ixx", i.ixx),
        ("ixy", i.ixy),
        ("ixz", i.ixz),
        ("iyy", i.iyy),
        ("iyz", i.iyz),
        ("izz", i.izz),
    ];
    for (name, v) in entries {
        if !v.is_finite() {
            return Err(UrdfError::new(
                UrdfErrorKind::NotFinite,
                el,
                format!("<inertia {name}=\"{v}\">"),
                "must be a finite number",
            ));
        }
    }
    let x = pose(&inl.origin, &el, "<inertial><origin>")?;
    let ic = Matrix3::new(
        i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz,
    );
    Ok(inertial::transform(
        &inertial::from_com(m, &Vector3::zeros(), &ic),
        &x.r,
        &x.p,
    ))
}

/// The limits of moving joint `jt` as [`JointLimits`] (`None` where the URDF gives none).
pub(super) fn limits(jt: &urdf_rs::Joint) -> JointLimits {
    let l = &jt.limit;
    let missing = l.lower == 0.0 && l.upper == 0.0 && l.effort == 0.0 && l.velocity == 0.0;
    let finite = |v: f64| (v.is_finite()).then_some(v);
    let positive = |v: f64| (v.is_finite() && v > 0.0).then_some(v);
    let position = !missing && jt.joint_type != JointType::Continuous;
    JointLimits {
        lower: if position { finite(l.lower) } else { None },
        upper: if position { finite(l.upper) } else { None },
        effort: positive(l.effort),
        velocity: positive(l.velocity),
    }
}
