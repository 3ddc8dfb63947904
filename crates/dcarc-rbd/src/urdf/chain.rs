//! The [`DChain`] of the selected joints and bodies — gravity, the joints, the friction and
//! rotor-inertia columns, the payload — and its nominal θ from the document.

use super::bodies::Bodies;
use super::error::{joint as joint_el, list, UrdfError, UrdfErrorKind};
use super::options::UrdfOptions;
use super::tree::Tree;
use crate::chain::{DChain, JointSpec};
use crate::error::RbdError;
use crate::names::ParamName;
use nalgebra::Vector3;
use urdf_rs::JointType;

/// A refusal of [`DChain`]'s builder about document joint `j`.
fn rbd(doc: &urdf_rs::Robot, j: usize, e: RbdError) -> UrdfError {
    UrdfError::new(
        UrdfErrorKind::BadAxis,
        joint_el(&doc.joints[j].name),
        e.to_string(),
        "must describe a valid joint",
    )
}

/// The chain of the active joints `path` (root → tip) on `bodies`, with the options'
/// gravity, friction and rotor-inertia columns and payload.
pub(super) fn build(
    tree: &Tree,
    opts: &UrdfOptions,
    path: &[usize],
    bodies: &Bodies,
) -> Result<DChain, UrdfError> {
    let doc = tree.doc;
    let joint_origin = &bodies.joint_origin;
    let mut chain = DChain::new()
        .with_gravity(Vector3::from(opts.gravity))
        .map_err(|e| {
            UrdfError::new(
                UrdfErrorKind::BadOption,
                "option `gravity`",
                e.to_string(),
                "must be finite",
            )
        })?;
    for (i, &j) in path.iter().enumerate() {
        let jt = &doc.joints[j];
        let axis = Vector3::from(jt.axis.xyz.0);
        let spec = match jt.joint_type {
            JointType::Prismatic => JointSpec::prismatic(axis),
            _ => JointSpec::revolute(axis),
        }
        .with_origin(joint_origin[i].r, joint_origin[i].p);
        chain = chain.with_joint(spec).map_err(|e| rbd(doc, j, e))?;
    }
    for (i, &j) in path.iter().enumerate() {
        if opts.friction {
            chain = chain
                .with_viscous(i)
                .and_then(|c| c.with_coulomb(i, opts.coulomb_velocity))
                .map_err(|e| rbd(doc, j, e))?;
        }
        if opts.rotor_inertia {
            chain = chain.with_rotor_inertia(i).map_err(|e| rbd(doc, j, e))?;
        }
    }
    match &opts.payload_frame {
        Some(name) => with_payload(tree, chain, name, path, bodies),
        None => Ok(chain),
    }
}

/// The chain with payload columns for a payload in frame (link) `name`, which must ride on
/// a moving link.
fn with_payload(
    tree: &Tree,
    chain: DChain,
    name: &str,
    path: &[usize],
    bodies: &Bodies,
) -> Result<DChain, UrdfError> {
    let doc = tree.doc;
    let (body, in_body) = (&bodies.body, &bodies.in_body);
    let link_names: Vec<&str> = doc.links.iter().map(|l| l.name.as_str()).collect();
    let Some(&l) = tree.link_index.get(name) else {
        return Err(UrdfError::new(
            UrdfErrorKind::UnknownName,
            "option `payload_frame`",
            format!("\"{name}\""),
            format!("no such frame (link); the links are {}", list(&link_names)),
        ));
    };
    let Some(b) = body[l] else {
        return Err(UrdfError::new(
            UrdfErrorKind::BadOption,
            "option `payload_frame`",
            format!("\"{name}\""),
            format!(
                "is fixed to the base `{}`; a payload must ride on a moving link",
                doc.links[tree.root].name
            ),
        ));
    };
    chain
        .with_payload(b, in_body[l].r, in_body[l].p)
        .map_err(|e| rbd(doc, path[b], e))
}

/// Nominal θ in [`DChain::param_names`] order: the bodies' inertial parameters, `<dynamics
/// damping friction>` for the friction columns, 0 for the rotor inertia and the payload.
pub(super) fn nominal_theta(
    doc: &urdf_rs::Robot,
    chain: &DChain,
    path: &[usize],
    bodies: &Bodies,
) -> Vec<f64> {
    let body_params = &bodies.params;
    chain
        .param_names()
        .map(|name| match name {
            ParamName::Link { link, param } => body_params[link][param.index()],
            ParamName::Viscous { joint } => doc.joints[path[joint]]
                .dynamics
                .as_ref()
                .map_or(0.0, |d| d.damping),
            ParamName::Coulomb { joint } => doc.joints[path[joint]]
                .dynamics
                .as_ref()
                .map_or(0.0, |d| d.friction),
            _ => 0.0,
        })
        .collect()
}
