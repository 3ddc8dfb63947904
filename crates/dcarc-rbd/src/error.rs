//! Errors of chain construction and of the dynamics functions.
//!
//! Every variant names the element (joint numbers from 1, as in parameter names), the value
//! and the rule it breaks.

use crate::cogging::MAX_HARMONICS;
use core::fmt;

/// A refused chain description or a refused call.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum RbdError {
    /// A joint was added to a chain that already holds `capacity` joints (the `N` of
    /// `Chain<T, N>`).
    TooManyJoints {
        /// The chain's capacity `N`.
        capacity: usize,
    },
    /// A joint index that does not exist.
    NoSuchJoint {
        /// The 0-based index given.
        joint: usize,
        /// How many joints the chain has.
        joints: usize,
    },
    /// A joint axis that is zero or not finite (a unit axis is required; a nonzero finite
    /// one is normalised).
    BadAxis {
        /// 0-based joint index.
        joint: usize,
        /// The axis given.
        axis: [f64; 3],
    },
    /// An origin rotation that is not a rotation matrix (`RᵀR = 1`, `det R = 1`), or a
    /// payload rotation likewise.
    BadRotation {
        /// 0-based joint index (for a payload: its link).
        joint: usize,
        /// `‖RᵀR − 1‖` plus `|det R − 1|`.
        deviation: f64,
    },
    /// A non-finite number in a joint's origin or a payload placement.
    NotFinite {
        /// 0-based joint index (for a payload: its link).
        joint: usize,
        /// Which quantity.
        what: &'static str,
    },
    /// A gravity vector that is not finite.
    BadGravity {
        /// The vector given.
        gravity: [f64; 3],
    },
    /// A Coulomb velocity scale `v_c` that is not positive and finite.
    BadCoulombVelocity {
        /// 0-based joint index.
        joint: usize,
        /// The `v_c` given.
        v_c: f64,
    },
    /// A cogging pitch that is not positive and finite.
    BadPitch {
        /// 0-based joint index.
        joint: usize,
        /// The pitch given.
        pitch: f64,
    },
    /// Cogging harmonics that are empty, contain 0 or a repeat, or exceed the
    /// [`MAX_HARMONICS`] per joint.
    BadHarmonics {
        /// 0-based joint index.
        joint: usize,
        /// How many were given.
        count: usize,
    },
    /// A slice argument of the wrong length.
    DimensionMismatch {
        /// The argument's name.
        argument: &'static str,
        /// The length required.
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// The joint-space inertia matrix is not positive definite (Cholesky pivot not positive,
    /// or not finite): the parameters are not those of a real arm at this `q`.
    NotPositiveDefinite {
        /// 0-based index of the joint whose pivot failed.
        joint: usize,
        /// The pivot `M_jj − Σ L_jk²`.
        pivot: f64,
    },
}

impl fmt::Display for RbdError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            RbdError::TooManyJoints { capacity } => {
                write!(f, "joint {}: the chain holds at most {capacity} joints (its capacity N)", capacity + 1)
            }
            RbdError::NoSuchJoint { joint, joints } => {
                write!(f, "joint {}: no such joint (the chain has {joints})", joint + 1)
            }
            RbdError::BadAxis { joint, axis } => write!(
                f,
                "joint {}: axis [{}, {}, {}] must be nonzero and finite",
                joint + 1,
                axis[0],
                axis[1],
                axis[2]
            ),
            RbdError::BadRotation { joint, deviation } => write!(
                f,
                "joint {}: the origin rotation is not a rotation matrix (‖RᵀR − 1‖ + |det R − 1| = {deviation:e})",
                joint + 1
            ),
            RbdError::NotFinite { joint, what } => write!(f, "joint {}: {what} must be finite", joint + 1),
            RbdError::BadGravity { gravity } => {
                write!(f, "gravity [{}, {}, {}] must be finite", gravity[0], gravity[1], gravity[2])
            }
            RbdError::BadCoulombVelocity { joint, v_c } => {
                write!(f, "joint {}: Coulomb velocity scale v_c = {v_c} must be positive and finite", joint + 1)
            }
            RbdError::BadPitch { joint, pitch } => {
                write!(f, "joint {}: cogging pitch {pitch} must be positive and finite", joint + 1)
            }
            RbdError::BadHarmonics { joint, count } => write!(
                f,
                "joint {}: {count} cogging harmonics given; 1 to {} distinct harmonics ≥ 1 required",
                joint + 1,
                MAX_HARMONICS
            ),
            RbdError::DimensionMismatch { argument, expected, got } => {
                write!(f, "argument `{argument}` has length {got}, {expected} required")
            }
            RbdError::NotPositiveDefinite { joint, pivot } => write!(
                f,
                "joint {}: the inertia matrix M(q) is not positive definite (Cholesky pivot {pivot:e} is not positive)",
                joint + 1
            ),
        }
    }
}

impl core::error::Error for RbdError {}

/// `Ok` if slice `argument` has the `expected` length, else [`RbdError::DimensionMismatch`].
pub(crate) fn check_len(
    argument: &'static str,
    expected: usize,
    got: usize,
) -> Result<(), RbdError> {
    if expected == got {
        Ok(())
    } else {
        Err(RbdError::DimensionMismatch {
            argument,
            expected,
            got,
        })
    }
}
