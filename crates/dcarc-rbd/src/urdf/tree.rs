//! The topology of the document: links by name, each link's parent joint and child joints,
//! the root; the refusals of a document that is not one tree (duplicate names, unknown links,
//! unsupported or mimic joints, several parents or roots, closed loops).

use super::error::{joint as joint_el, link as link_el, list, UrdfError, UrdfErrorKind};
use std::collections::HashMap;
use urdf_rs::JointType;

/// Whether a joint type is a moving one (revolute, continuous, prismatic).
pub(super) fn is_moving(t: &JointType) -> bool {
    matches!(
        t,
        JointType::Revolute | JointType::Continuous | JointType::Prismatic
    )
}

/// The joint type as the URDF spells it.
fn type_name(t: &JointType) -> &'static str {
    match t {
        JointType::Revolute => "revolute",
        JointType::Continuous => "continuous",
        JointType::Prismatic => "prismatic",
        JointType::Fixed => "fixed",
        JointType::Floating => "floating",
        JointType::Planar => "planar",
        JointType::Spherical => "spherical",
    }
}

/// The topology: link indices by name, each link's parent joint, each link's child joints.
pub(super) struct Tree<'a> {
    /// The document.
    pub doc: &'a urdf_rs::Robot,
    /// Link index (in `doc.links`) by name.
    pub link_index: HashMap<&'a str, usize>,
    /// Each link's parent joint (index in `doc.joints`; `None` for the root).
    pub parent: Vec<Option<usize>>,
    /// Each link's child joints, in document order.
    pub children: Vec<Vec<usize>>,
    /// The root link.
    pub root: usize,
}

impl<'a> Tree<'a> {
    /// The tree of `doc`, or the refusal of a document that is not one tree.
    pub fn new(doc: &'a urdf_rs::Robot) -> Result<Self, UrdfError> {
        let robot = format!("robot `{}`", doc.name);
        if doc.links.is_empty() {
            return Err(UrdfError::new(
                UrdfErrorKind::NoMovingJoint,
                robot,
                "no <link>",
                "a URDF needs at least one link",
            ));
        }
        let mut link_index = HashMap::new();
        for (i, l) in doc.links.iter().enumerate() {
            if link_index.insert(l.name.as_str(), i).is_some() {
                return Err(UrdfError::new(
                    UrdfErrorKind::DuplicateName,
                    link_el(&l.name),
                    "defined twice",
                    "link names must be unique",
                ));
            }
        }
        let mut joint_names = HashMap::new();
        for j in &doc.joints {
            if joint_names.insert(j.name.as_str(), ()).is_some() {
                return Err(UrdfError::new(
                    UrdfErrorKind::DuplicateName,
                    joint_el(&j.name),
                    "defined twice",
                    "joint names must be unique",
                ));
            }
        }
        let mut parent: Vec<Option<usize>> = vec![None; doc.links.len()];
        let mut children = vec![Vec::new(); doc.links.len()];
        for (k, j) in doc.joints.iter().enumerate() {
            let el = joint_el(&j.name);
            if !is_moving(&j.joint_type) && j.joint_type != JointType::Fixed {
                return Err(UrdfError::new(
                    UrdfErrorKind::UnsupportedJoint,
                    el,
                    format!("type = \"{}\"", type_name(&j.joint_type)),
                    "only revolute, continuous, prismatic and fixed joints are supported",
                ));
            }
            if let Some(m) = &j.mimic {
                return Err(UrdfError::new(
                    UrdfErrorKind::Mimic,
                    el,
                    format!("<mimic joint=\"{}\">", m.joint),
                    "mimic joints are not supported (a mimic joint's position is not a free coordinate)",
                ));
            }
            let find = |name: &str, role: &str| {
                link_index.get(name).copied().ok_or_else(|| {
                    UrdfError::new(
                        UrdfErrorKind::UnknownLink,
                        joint_el(&j.name),
                        format!("{role} link=\"{name}\""),
                        "must name a link of the document",
                    )
                })
            };
            let p = find(&j.parent.link, "parent")?;
            let c = find(&j.child.link, "child")?;
            if p == c {
                return Err(UrdfError::new(
                    UrdfErrorKind::Loop,
                    el,
                    format!("parent = child = `{}`", j.child.link),
                    "a joint must connect two different links (no closed loops)",
                ));
            }
            if let Some(other) = parent[c] {
                return Err(UrdfError::new(
                    UrdfErrorKind::SeveralParents,
                    link_el(&j.child.link),
                    format!("child of joints `{}` and `{}`", doc.joints[other].name, j.name),
                    "a link must be the child of at most one joint (closed loops are not supported)",
                ));
            }
            parent[c] = Some(k);
            children[p].push(k);
        }
        let roots: Vec<usize> = (0..doc.links.len())
            .filter(|&i| parent[i].is_none())
            .collect();
        let names = |ids: &[usize]| {
            ids.iter()
                .map(|&i| doc.links[i].name.as_str())
                .collect::<Vec<_>>()
        };
        if roots.len() > 1 {
            return Err(UrdfError::new(
                UrdfErrorKind::SeveralRoots,
                robot,
                format!("root links {}", list(&names(&roots))),
                "a URDF must have exactly one root (one link that is no joint's child)",
            ));
        }
        // With every link the child of at most one joint, links not reachable from the root lie
        // on (or hang off) a closed loop; with no root at all every link does.
        let mut reached = vec![false; doc.links.len()];
        if let Some(&root) = roots.first() {
            let mut stack = vec![root];
            while let Some(l) = stack.pop() {
                reached[l] = true;
                stack.extend(
                    children[l]
                        .iter()
                        .map(|&j| link_index[doc.joints[j].child.link.as_str()]),
                );
            }
        }
        let in_loop: Vec<usize> = (0..doc.links.len()).filter(|&i| !reached[i]).collect();
        if !in_loop.is_empty() {
            let joint = parent[in_loop[0]].map_or("?", |j| doc.joints[j].name.as_str());
            return Err(UrdfError::new(
                UrdfErrorKind::Loop,
                joint_el(joint),
                format!("closes a loop through links {}", list(&names(&in_loop))),
                "the joints must form a tree (closed kinematic loops are not supported)",
            ));
        }
        Ok(Self {
            doc,
            link_index,
            parent,
            children,
            root: roots[0],
        })
    }

    /// The child link of joint `j`.
    pub fn child(&self, j: usize) -> usize {
        self.link_index[self.doc.joints[j].child.link.as_str()]
    }

    /// The parent link of joint `j`.
    pub fn parent_link(&self, j: usize) -> usize {
        self.link_index[self.doc.joints[j].parent.link.as_str()]
    }
}
