//! Which joints the chain is made of: the tip (named, or the end of the one chain of moving
//! joints), the moving joints off the root → tip path (refused or locked), and the active
//! joints on it, root → tip.

use super::error::{joint as joint_el, link as link_el, list, UrdfError, UrdfErrorKind};
use super::options::UrdfOptions;
use super::tree::{is_moving, Tree};

/// Most moving joints a URDF may have: the capacity of [`DChain`](crate::DChain).
pub const MAX_JOINTS: usize = 8;

/// The joints of the chain.
pub(super) struct Path {
    /// The active joints root → tip (indices in `doc.joints`).
    pub joints: Vec<usize>,
    /// The position each joint of the document is locked at (`None`: not locked).
    pub lock_at: Vec<Option<f64>>,
    /// The locked joints' names: those of [`UrdfOptions::lock`] in document order, then those
    /// locked by [`UrdfOptions::lock_branches`].
    pub locked: Vec<String>,
}

/// Whether joint `k` moves in the chain: a moving joint that is not locked.
fn active(doc: &urdf_rs::Robot, k: usize, lock_at: &[Option<f64>]) -> bool {
    is_moving(&doc.joints[k].joint_type) && lock_at[k].is_none()
}

/// The joints of the chain, from the options' tip and locks (`lock_at` from
/// [`super::options::lock_positions`]).
pub(super) fn select(
    tree: &Tree,
    opts: &UrdfOptions,
    mut lock_at: Vec<Option<f64>>,
) -> Result<Path, UrdfError> {
    let tip = match &opts.tip {
        Some(name) => named_tip(tree, name)?,
        None => inferred_tip(tree, &lock_at)?,
    };
    let locked = lock_off_path(tree, opts, tip, &mut lock_at)?;
    let joints = active_path(tree, tip, &lock_at)?;
    Ok(Path {
        joints,
        lock_at,
        locked,
    })
}

/// The link named by [`UrdfOptions::tip`].
fn named_tip(tree: &Tree, name: &str) -> Result<usize, UrdfError> {
    let doc = tree.doc;
    let link_names: Vec<&str> = doc.links.iter().map(|l| l.name.as_str()).collect();
    tree.link_index.get(name).copied().ok_or_else(|| {
        UrdfError::new(
            UrdfErrorKind::UnknownName,
            "option `tip`",
            format!("\"{name}\""),
            format!("no such link; the links are {}", list(&link_names)),
        )
    })
}

/// Without a tip: from the root, down the one child joint that leads to an active joint,
/// until none does; refuses a link with several such child joints.
fn inferred_tip(tree: &Tree, lock_at: &[Option<f64>]) -> Result<usize, UrdfError> {
    let doc = tree.doc;
    // Which child joints of each link lead to an active joint (subtree counts).
    let mut leads = vec![false; doc.joints.len()];
    // joints in reverse topological order: children after parents in a DFS from root
    let mut order = Vec::new();
    let mut stack = vec![tree.root];
    while let Some(l) = stack.pop() {
        for &j in &tree.children[l] {
            order.push(j);
            stack.push(tree.child(j));
        }
    }
    for &j in order.iter().rev() {
        let c = tree.child(j);
        leads[j] = active(doc, j, lock_at) || tree.children[c].iter().any(|&k| leads[k]);
    }
    let mut at = tree.root;
    loop {
        let next: Vec<usize> = tree.children[at]
            .iter()
            .copied()
            .filter(|&j| leads[j])
            .collect();
        match next.len() {
            0 => return Ok(at),
            1 => at = tree.child(next[0]),
            _ => {
                let names: Vec<&str> = next.iter().map(|&j| doc.joints[j].name.as_str()).collect();
                return Err(UrdfError::new(
                    UrdfErrorKind::Branch,
                    link_el(&doc.links[at].name),
                    format!("moving joints below it in several branches, through joints {}", list(&names)),
                    "without a tip (UrdfOptions::tip) the moving joints must form one chain; name the tip link",
                ));
            }
        }
    }
}

/// The names of the locked joints, after locking every active joint off the root → tip path
/// at `q = 0` with [`UrdfOptions::lock_branches`]; without it such a joint is refused.
fn lock_off_path(
    tree: &Tree,
    opts: &UrdfOptions,
    tip: usize,
    lock_at: &mut [Option<f64>],
) -> Result<Vec<String>, UrdfError> {
    let doc = tree.doc;
    let mut on_path = vec![false; doc.joints.len()];
    let mut at = tip;
    while let Some(j) = tree.parent[at] {
        on_path[j] = true;
        at = tree.parent_link(j);
    }
    let off: Vec<usize> = (0..doc.joints.len())
        .filter(|&k| !on_path[k] && active(doc, k, lock_at))
        .collect();
    let mut locked: Vec<String> = (0..doc.joints.len())
        .filter(|&k| lock_at[k].is_some())
        .map(|k| doc.joints[k].name.clone())
        .collect();
    if !off.is_empty() {
        if opts.lock_branches {
            for &k in &off {
                lock_at[k] = Some(0.0);
                locked.push(doc.joints[k].name.clone());
            }
        } else {
            let names: Vec<&str> = off.iter().map(|&j| doc.joints[j].name.as_str()).collect();
            return Err(UrdfError::new(
                UrdfErrorKind::Branch,
                joint_el(names[0]),
                format!(
                    "moving joints {} are off the path from `{}` to the tip `{}`",
                    list(&names),
                    doc.links[tree.root].name,
                    doc.links[tip].name
                ),
                "lock them (UrdfOptions::lock, UrdfOptions::lock_branches) or choose another tip",
            ));
        }
    }
    Ok(locked)
}

/// The active joints in path order (root → tip); refuses none or more than [`MAX_JOINTS`].
fn active_path(tree: &Tree, tip: usize, lock_at: &[Option<f64>]) -> Result<Vec<usize>, UrdfError> {
    let doc = tree.doc;
    let mut path = Vec::new();
    let mut at = tip;
    while let Some(j) = tree.parent[at] {
        if active(doc, j, lock_at) {
            path.push(j);
        }
        at = tree.parent_link(j);
    }
    path.reverse();
    if path.is_empty() {
        return Err(UrdfError::new(
            UrdfErrorKind::NoMovingJoint,
            format!("robot `{}`", doc.name),
            format!(
                "no moving joint between `{}` and `{}`",
                doc.links[tree.root].name, doc.links[tip].name
            ),
            "the chain needs at least one revolute, continuous or prismatic joint",
        ));
    }
    if path.len() > MAX_JOINTS {
        let names: Vec<&str> = path.iter().map(|&j| doc.joints[j].name.as_str()).collect();
        return Err(UrdfError::new(
            UrdfErrorKind::TooManyJoints,
            format!("robot `{}`", doc.name),
            format!("{} moving joints ({})", path.len(), list(&names)),
            format!("at most {MAX_JOINTS} moving joints are supported (DChain's capacity)"),
        ));
    }
    Ok(path)
}
