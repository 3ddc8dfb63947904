//! The URDF loader (feature `urdf`): a [`Robot`] — a [`DChain`](crate::DChain), its nominal
//! θ, names, limits and frames — from a URDF document parsed by urdf-rs.
//!
//! # What is read
//! - `revolute`, `continuous` (revolute without position limits) and `prismatic` joints with
//!   `<origin xyz rpy>` (`R = Rz(yaw) Ry(pitch) Rx(roll)`, [`crate::rpy_matrix`]) and
//!   `<axis xyz>` (normalised; default `1 0 0`);
//! - `fixed` joints: the child link is merged into its parent, as pinocchio does — its
//!   inertia is moved into the parent's frame ([`crate::inertial::transform`]) and added, and
//!   joints below it get their origins composed with the fixed joint's;
//! - `<inertial>`: mass, inertia about the centre of mass in the `<origin>` frame, converted to
//!   the 10 parameters about the link frame origin (R1);
//! - `<limit lower upper effort velocity>` into [`JointLimits`];
//! - `<dynamics damping friction>`: nominal viscous `f_v` and Coulomb `f_c` when
//!   [`UrdfOptions::friction`] is set (0 where absent).
//!
//! `<visual>`, `<collision>`, meshes, materials, `<calibration>` and `<safety_controller>`
//! are ignored.
//!
//! # Tree and tip
//! One serial chain, or a tree with a named tip ([`UrdfOptions::tip`], a link name): the
//! moving joints used are those on the path from the root to the tip. A moving joint off that
//! path (a gripper finger, a second arm) is refused, naming it, unless it is locked: listed in
//! [`UrdfOptions::lock`] with a position, or every such joint at `q = 0` with
//! [`UrdfOptions::lock_branches`]. A locked joint is treated as fixed at that position and its
//! subtree merged like a fixed joint's. Without a tip, the moving (unlocked) joints must lie on
//! one path from the root; the tip is then the last link reached through fixed joints only
//! from the last moving joint's child, merged into it.
//!
//! # Refusals
//! Every refusal is a [`UrdfError`] naming the element, the value and the rule: duplicate
//! names, a joint naming a missing link, floating/planar/spherical joints, `<mimic>`, a link
//! that is the child of two joints, closed loops, several roots, an unknown tip / payload
//! frame / locked joint, moving joints off the path, more than [`MAX_JOINTS`] moving joints or
//! none, negative or non-finite masses, non-finite numbers, zero axes, contradictory limits,
//! negative damping or friction.
//!
//! # Stages
//! [`Robot::from_urdf_str`] (in `robot.rs`) runs, in this order, so that the first refusal is
//! always the same: the option checks (`options.rs`), the topology (`tree.rs`), the numbers of
//! every joint and link (`numbers.rs`), the locked joints (`options.rs`), the tip and the
//! joints of the chain (`path.rs`), the merge of fixed and locked links into bodies
//! (`bodies.rs`), the [`DChain`](crate::DChain) with its columns and nominal θ (`chain.rs`).

mod bodies;
mod chain;
mod error;
mod numbers;
mod options;
mod path;
mod robot;
mod tree;

pub use bodies::Frame;
pub use error::{UrdfError, UrdfErrorKind};
pub use numbers::JointLimits;
pub use options::UrdfOptions;
pub use path::MAX_JOINTS;
pub use robot::Robot;
