//! URDF models for manipulator scenarios: `dcarc_rbd::urdf::Robot` behind
//! the resolver's [`UrdfLoader`](super::resolve::UrdfLoader) signature.
//!
//! The loader's refusals keep their wording (element, value, rule); the
//! resolver reports them at `plant.urdf`, or at `plant.tip` /
//! `plant.payload.frame` when they are about the tip or the payload frame.
//! Per-joint Coulomb scales `v_c,i` are set on the loaded chain joint by
//! joint (the loader takes one scale for every joint).

use super::chain::ChainArm;
use super::plan::{ArmModelKind, ArmPlan};
use super::resolve::{LoadedModel, UrdfRequest};
use crate::scenario::{Document, ScenarioError};
use dcarc_rbd::urdf::{Robot, UrdfErrorKind, UrdfOptions};
use std::path::Path;
use std::sync::Arc;

/// Loads the URDF of `req`. `Err` is the rule broken; it starts with
/// `tip: ` or `frame: ` when the tip or the payload frame is unknown.
pub fn load(req: &UrdfRequest<'_>) -> Result<LoadedModel, String> {
    let opts = UrdfOptions {
        tip: req.tip.map(str::to_string),
        gravity: req.gravity,
        friction: req.friction,
        rotor_inertia: req.rotor_inertia,
        payload_frame: req.payload_frame.map(str::to_string),
        ..UrdfOptions::default()
    };
    let robot = Robot::from_urdf_file(req.path, &opts).map_err(|e| {
        let prefix = match (e.kind, e.element.as_str()) {
            (UrdfErrorKind::UnknownName, "option `payload_frame`") => "frame: ",
            (UrdfErrorKind::UnknownName, "option `tip`") => "tip: ",
            _ => "",
        };
        format!("{prefix}{e}")
    })?;
    let mut chain = robot.chain;
    if let (true, Some(vc)) = (req.friction, &req.v_c) {
        if vc.len() == chain.joints() {
            for (i, &v) in vc.iter().enumerate() {
                chain = chain.with_coulomb(i, v).map_err(|e| e.to_string())?;
            }
        }
    }
    let limits = robot
        .limits
        .iter()
        .map(|l| match (l.lower, l.upper) {
            (Some(lo), Some(hi)) if lo < hi => Some([lo, hi]),
            _ => None,
        })
        .collect();
    Ok(LoadedModel {
        model: ArmModelKind::Other(Arc::new(ChainArm {
            chain,
            joint_names: robot.joint_names,
        })),
        nominal: robot.theta,
        limits,
        frames: robot.frames.into_iter().map(|f| f.name).collect(),
    })
}

impl ArmPlan {
    /// Parses and resolves a manipulator document, its URDF read by [`load`].
    pub fn from_document(doc: &Document) -> Result<Self, ScenarioError> {
        Self::from_document_with(doc, load)
    }

    /// Reads, parses and resolves a manipulator scenario file.
    pub fn from_file(path: &Path) -> Result<Self, ScenarioError> {
        Self::from_document(&Document::from_file(path)?)
    }
}
