//! The loaded arm, [`Robot`], and the loader's pipeline: read and parse the document, check
//! the options, build the tree, check every element's numbers, select the joints, merge the
//! bodies, build the chain.

use super::bodies::{Bodies, Frame};
use super::chain;
use super::error::{UrdfError, UrdfErrorKind};
use super::numbers::{self, JointLimits};
use super::options::{self, UrdfOptions};
use super::path;
use super::tree::Tree;
use crate::chain::DChain;
use std::path::Path;

/// An arm loaded from a URDF.
#[derive(Clone, Debug)]
pub struct Robot {
    /// The `<robot name>`.
    pub name: String,
    /// The chain (structure, gravity, optional columns).
    pub chain: DChain,
    /// Nominal θ from the URDF, in [`crate::Chain::param_names`] order.
    pub theta: Vec<f64>,
    /// The moving joints, root → tip.
    pub joint_names: Vec<String>,
    /// The child link of each moving joint.
    pub link_names: Vec<String>,
    /// The root link (the fixed base).
    pub base_link: String,
    /// Limits of each moving joint.
    pub limits: Vec<JointLimits>,
    /// Every URDF link's frame, in document order.
    pub frames: Vec<Frame>,
    /// The joints locked by [`UrdfOptions::lock`] or [`UrdfOptions::lock_branches`].
    pub locked: Vec<String>,
}

impl Robot {
    /// Loads a URDF file.
    pub fn from_urdf_file(path: &Path, opts: &UrdfOptions) -> Result<Robot, UrdfError> {
        let text = std::fs::read_to_string(path).map_err(|e| {
            UrdfError::new(
                UrdfErrorKind::Io,
                format!("file `{}`", path.display()),
                e.to_string(),
                "must be a readable URDF file",
            )
        })?;
        Self::from_urdf_str(&text, opts)
    }

    /// Loads a URDF document.
    pub fn from_urdf_str(text: &str, opts: &UrdfOptions) -> Result<Robot, UrdfError> {
        let doc = urdf_rs::read_from_string(text).map_err(|e| {
            UrdfError::new(
                UrdfErrorKind::Parse,
                "document",
                e.to_string(),
                "must be a well-formed URDF document (parsed by urdf-rs)",
            )
        })?;
        load(&doc, opts)
    }

    /// The frame of URDF link `name`.
    pub fn frame(&self, name: &str) -> Option<&Frame> {
        self.frames.iter().find(|f| f.name == name)
    }

    /// The index of moving joint `name`.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joint_names.iter().position(|j| j == name)
    }
}

/// The pipeline of [`Robot::from_urdf_str`] on a parsed document.
fn load(doc: &urdf_rs::Robot, opts: &UrdfOptions) -> Result<Robot, UrdfError> {
    options::check(opts)?;
    let tree = Tree::new(doc)?;

    // Numbers first, for every element: a NaN anywhere is refused.
    let mut origins = Vec::with_capacity(doc.joints.len());
    for j in &doc.joints {
        origins.push(numbers::check_joint(j)?);
    }
    let mut params = Vec::with_capacity(doc.links.len());
    for l in &doc.links {
        params.push(numbers::link_params(l)?);
    }

    let lock_at = options::lock_positions(doc, opts)?;
    let path = path::select(&tree, opts, lock_at)?;
    let bodies = Bodies::merge(&tree, &path, &origins, &params);
    let chain = chain::build(&tree, opts, &path.joints, &bodies)?;
    let theta = chain::nominal_theta(doc, &chain, &path.joints, &bodies);
    let limits: Vec<JointLimits> = path
        .joints
        .iter()
        .map(|&j| numbers::limits(&doc.joints[j]))
        .collect();
    Ok(Robot {
        name: doc.name.clone(),
        chain,
        theta,
        joint_names: path
            .joints
            .iter()
            .map(|&j| doc.joints[j].name.clone())
            .collect(),
        link_names: path
            .joints
            .iter()
            .map(|&j| doc.joints[j].child.link.clone())
            .collect(),
        base_link: doc.links[tree.root].name.clone(),
        limits,
        frames: bodies.frames(doc),
        locked: path.locked,
    })
}
