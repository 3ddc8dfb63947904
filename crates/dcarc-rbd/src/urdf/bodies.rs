//! The bodies of the chain: every URDF link merged into the moving link it rides on (through
//! fixed and locked joints), its frame there, each active joint's origin in its parent body's
//! frame, and each body's summed inertial parameters.

use super::path::Path;
use super::tree::Tree;
use crate::inertial;
use crate::spatial::{axis_rotation, Xform};
use nalgebra::{Matrix3, Vector3};
use urdf_rs::JointType;

/// A URDF link's frame in the frame of the moving link it was merged into.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// The URDF link's name.
    pub name: String,
    /// The moving link (0-based) it belongs to; `None` for the fixed base.
    pub link: Option<usize>,
    /// Rotation moving-link frame ← this frame.
    pub rotation: Matrix3<f64>,
    /// This frame's origin in the moving link's frame.
    pub translation: Vector3<f64>,
}

/// The URDF links placed on the moving links.
pub(super) struct Bodies {
    /// Each URDF link's moving link (0-based), `None` for the fixed base.
    pub body: Vec<Option<usize>>,
    /// Each URDF link's frame in its moving link's frame (or the base's).
    pub in_body: Vec<Xform<f64>>,
    /// Each active joint's origin in its parent body's frame, root → tip.
    pub joint_origin: Vec<Xform<f64>>,
    /// Each moving link's 10 inertial parameters (R1), its merged links' summed.
    pub params: Vec<[f64; 10]>,
}

impl Bodies {
    /// Merges the links of `tree` into the bodies of `path`'s joints; `origins` are the
    /// joints' `<origin>` transforms, `params` the links' inertial parameters about their
    /// frames, both in document order.
    pub fn merge(tree: &Tree, path: &Path, origins: &[Xform<f64>], params: &[[f64; 10]]) -> Self {
        let doc = tree.doc;
        let (lock_at, path) = (&path.lock_at, &path.joints);
        let mut moving_index = vec![None; doc.joints.len()];
        for (i, &j) in path.iter().enumerate() {
            moving_index[j] = Some(i);
        }

        // Bodies: each link's moving link and its frame there; each active joint's origin in its
        // parent body's frame.
        let mut body: Vec<Option<usize>> = vec![None; doc.links.len()];
        let mut in_body = vec![Xform::identity(); doc.links.len()];
        let mut joint_origin = vec![Xform::identity(); path.len()];
        let mut stack = vec![tree.root];
        while let Some(l) = stack.pop() {
            for &j in &tree.children[l] {
                let c = tree.child(j);
                let through = in_body[l].compose(&origins[j]);
                if let Some(i) = moving_index[j] {
                    body[c] = Some(i);
                    in_body[c] = Xform::identity();
                    joint_origin[i] = through;
                } else {
                    let q = lock_at[j].unwrap_or(0.0);
                    let jt = &doc.joints[j];
                    let motion = match jt.joint_type {
                        JointType::Revolute | JointType::Continuous => Xform {
                            r: axis_rotation(&Vector3::from(jt.axis.xyz.0).normalize(), q),
                            p: Vector3::zeros(),
                        },
                        JointType::Prismatic => Xform {
                            r: Matrix3::identity(),
                            p: Vector3::from(jt.axis.xyz.0).normalize() * q,
                        },
                        _ => Xform::identity(),
                    };
                    body[c] = body[l];
                    in_body[c] = through.compose(&motion);
                }
                stack.push(c);
            }
        }
        let mut body_params = vec![[0.0; 10]; path.len()];
        for (l, p) in params.iter().enumerate() {
            if let Some(b) = body[l] {
                let moved = inertial::transform(p, &in_body[l].r, &in_body[l].p);
                body_params[b] = inertial::add(&body_params[b], &moved);
            }
        }
        Bodies {
            body,
            in_body,
            joint_origin,
            params: body_params,
        }
    }

    /// Every URDF link's frame, in document order.
    pub fn frames(&self, doc: &urdf_rs::Robot) -> Vec<Frame> {
        let (body, in_body) = (&self.body, &self.in_body);
        doc.links
            .iter()
            .enumerate()
            .map(|(l, link)| Frame {
                name: link.name.clone(),
                link: body[l],
                rotation: in_body[l].r,
                translation: in_body[l].p,
            })
            .collect()
    }
}
