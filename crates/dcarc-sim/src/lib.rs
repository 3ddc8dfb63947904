//! # dcarc-sim — simulating dcarc controllers
//!
//! Plants in normal form built from a regressor catalogue, reference
//! trajectories with exact derivatives, integrators (RK4, Dormand–Prince
//! 5(4)), sensor and disturbance models, the continuous and sampled-data
//! closed loop, scenario files and metrics. The controller itself is the
//! `dcarc` core's — the simulator never re-implements a law.
#![deny(missing_docs)]
// Index loops mirror the subscripts of the equations and walk parallel arrays.
#![allow(clippy::needless_range_loop)]

pub mod error;
pub mod integrate;
pub mod metrics;
pub mod noise;
pub mod plan;
pub mod reference;
pub mod regressor;
pub mod rules;
pub mod scenario;
pub mod sim;
pub mod study;

pub use error::FieldError;
pub use plan::Plan;
pub use scenario::{Scenario, ScenarioError};
pub use sim::{simulate, Observer, Recording, RunSummary, Setup, SimError};
