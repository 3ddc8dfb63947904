//! Manipulator scenarios: n-joint arms described by a URDF (or one inline
//! joint), the eight laws of the manipulator spec (`dcarc::arm`), the
//! continuous and sampled-data loops, and the checks of Theorems R-A/R-C
//! along every run (docs/theory.md, manipulator part, labels R1–R10).
//!
//! The same one-way trip as a single-input scenario (docs/architecture.md):
//! file → [`ArmScenario`] (strict parse) → [`ArmPlan`](plan::ArmPlan)
//! (every rule and default, [`resolve`]) → design → loop → observe → assess → report.

pub mod chain;
pub mod design;
pub mod model;
pub mod observe;
pub mod reference;
pub mod run;
pub mod scenario;
pub mod sensor;

pub use scenario::ArmScenario;
pub mod plan;
pub mod resolve;
pub mod setup;
pub mod urdf;

pub use observe::ArmQuantity;
pub use run::{simulate_arm, ArmRunSummary, JointMetrics};
pub use setup::ArmSetup;

/// A manipulator run's recording.
pub type ArmRecording = crate::sim::Recording<ArmQuantity>;
/// A manipulator run's thinned recording.
pub type ArmDecimated = crate::sim::Decimated<ArmQuantity>;
