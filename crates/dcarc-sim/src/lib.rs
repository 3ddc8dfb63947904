//! # dcarc-sim — simulating dcarc controllers
//!
//! Scenario files of every plant kind — single-input plants in normal form
//! ([`siso`]) and n-joint manipulators ([`arm`]) — resolved, designed and run
//! through one pipeline: a document is read once and its `[plant] kind` picks
//! the kind ([`Document`], [`Plan`]); the kind resolves every rule and default
//! once into its plan and designs it into a setup ([`Setup`]); the one engine
//! ([`sim`]) runs it in continuous time or as a sampled-data system, with
//! the kind's sensors, observing every point; the rows go to any
//! [`Observer`] and the summary carries the guarantee record. The controller
//! itself is the `dcarc` core's — the simulator never re-implements a law.
//!
//! ```
//! use dcarc_sim::{Designed, Setup};
//! let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/first_order_dcarc.toml");
//! let Setup::Siso(setup) = Setup::from_file(path.as_ref()).unwrap() else {
//!     panic!("a single-input scenario")
//! };
//! let mut rec = dcarc_sim::siso::Recording::default();
//! let summary = dcarc_sim::simulate(&*setup, &mut rec).unwrap();
//! // Theorem 2: the final-window error is within the predicted bound √(ε/k).
//! assert!(summary.metrics.max_e_final <= setup.predicted_final_error());
//! assert_eq!(rec.t().len() as u64, summary.rows);
//! ```
#![deny(missing_docs)]
// Index loops mirror the subscripts of the equations and walk parallel arrays.
#![allow(clippy::needless_range_loop)]

pub mod any;
pub mod arm;
pub mod error;
pub mod integrate;
pub mod kind;
pub mod metrics;
pub mod noise;
pub mod plan;
pub mod reference;
pub mod rules;
pub mod scenario;
pub mod schema;
pub mod sim;
pub mod siso;
pub mod study;

pub use any::{Plan, Setup};
pub use error::FieldError;
pub use kind::{simulate, Designed};
pub use scenario::{Document, PlantKind, ScenarioError};
pub use sim::{Observer, Recording, SimError};
