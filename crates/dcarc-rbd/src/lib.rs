//! # dcarc-rbd — rigid-body dynamics of serial manipulators for dcarc
//!
//! The linear-in-parameters model (R1–R2 of the manipulator spec) of an n-joint serial arm,
//! `no_std` and allocation-free, generic over the scalar (`f32`, `f64`), implementing
//! [`dcarc::arm::ArmModel`]; the URDF loader behind the `urdf` feature.
//!
//! ```text
//! M(q) q̈ + C(q, q̇) q̇ + G(q) + F(q̇) = τ                                  (R1)
//! Y(q, v, w, a) θ = M(q) a + C(q, v) w + G(q) + F(v)   (+ cogging(q))       (R2)
//! ```
//!
//! - [`Chain`]: the structure of the arm (joints, optional friction / rotor-inertia / cogging
//!   columns, an optional payload, gravity) and the layout of θ ([`Chain::param_names`]).
//! - [`regressor`]: `Y(q, v, w, a)` by the Niemeyer–Slotine recursion, so that the realised
//!   `C` satisfies the skew-symmetry property (P2).
//! - [`dynamics`]: inverse dynamics (RNEA), `M(q)` (CRBA), gravity, the Coriolis matrix
//!   realised by `Y`, forward dynamics (Cholesky of CRBA), physical consistency.
//! - [`inertial`]: the 10 inertial parameters, their frame changes and the orders of
//!   Atkeson–An–Hollerbach and Khalil–Gautier.
//! - [`linalg`]: Cholesky solves and the eigenvalue range of `M(q)`-sized matrices by
//!   nalgebra on the stack.
//! - `urdf` (feature `urdf`, std): `urdf::Robot::from_urdf_file`.
//!
//! Every function takes slices and writes into slices; matrices are column-major
//! (nalgebra's layout: entry `(i, j)` of an `n × p` matrix at `i + n j`). Joints and links are
//! numbered from 1 in names and messages, from 0 in indices.
//!
//! ```
//! use dcarc_rbd::{Chain, JointSpec};
//! use nalgebra::Vector3;
//!
//! // A 2R planar arm in the x–y plane (gravity along −y), links of length 1 along x.
//! let arm = Chain::<f64, 2>::new()
//!     .with_gravity(Vector3::new(0.0, -9.81, 0.0)).unwrap()
//!     .with_joint(JointSpec::revolute(Vector3::z())).unwrap()
//!     .with_joint(JointSpec::revolute(Vector3::z()).with_origin_rpy([0.0; 3], [1.0, 0.0, 0.0])).unwrap();
//! // Point masses of 1 kg at the link tips: [m, m c, I about the origin].
//! let tip = [1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0];
//! let theta: Vec<f64> = tip.iter().chain(tip.iter()).copied().collect();
//! let mut g = [0.0; 2];
//! arm.gravity(&theta, &[0.0, 0.0], &mut g).unwrap();
//! // Stretched out horizontally: G = (m1 l1 + m2 (l1 + l2), m2 l2) g = (3 g, g).
//! assert!((g[0] - 3.0 * 9.81).abs() < 1e-12 && (g[1] - 9.81).abs() < 1e-12);
//! ```
#![cfg_attr(not(feature = "std"), no_std)]
#![deny(missing_docs)]
// `!(x > 0)` is how a check refuses NaN as well as non-positive values.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
// Index loops mirror the subscripts of the equations (as in the `dcarc` crate).
#![allow(clippy::needless_range_loop)]

pub mod chain;
mod cogging;
pub mod dynamics;
mod error;
pub mod inertial;
pub mod linalg;
mod names;
pub mod regressor;
mod spatial;
#[cfg(feature = "urdf")]
pub mod urdf;

pub use chain::{rpy_matrix, Chain, DChain, JointKind, JointSpec};
pub use cogging::{Cogging, MAX_HARMONICS};
pub use dynamics::{Body, Consistency};
pub use error::RbdError;
pub use inertial::Violation;
pub use names::{Inertial, ParamName, ParseParamNameError, Split};
