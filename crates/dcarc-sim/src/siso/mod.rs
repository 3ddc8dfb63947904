//! Single-input plants in normal form (`[plant] kind = "normal_form"`, the
//! default): `x⁽ⁿ⁾ = φ(x)ᵀθ + Δ(x,t) + u` of (1)/(22), optionally with
//! first-order input dynamics (43), and the laws of the paper for them —
//! ARC, DCARC, DRC, AC, DC-AC, the §5 backstepping law and the PID baseline.
//!
//! The same one-way trip as every plant kind (docs/architecture.md): file →
//! [`Scenario`] (strict parse) → [`Plan`] (every rule and default,
//! `resolve/`) → [`Setup`] (the design, `setup.rs`, the only place the core's
//! design functions are called) → [`simulate`] (the engine's loops, `run.rs`)
//! → [`RunSummary`] with the guarantee record.
//!
//! | file | what |
//! |---|---|
//! | `scenario.rs` | the file format |
//! | `resolve/` | its rules, one function per table |
//! | `plan.rs` | the resolved scenario |
//! | `regressor.rs` | the regressor catalogue `φ_i(x)` |
//! | `budget.rs` | the scenario's fast terms |
//! | `setup.rs`, `control.rs` | the design; the controllers behind one trait |
//! | `plant.rs`, `sensor.rs` | the true plant; the sensors of a sampled run |
//! | `run.rs`, `observe.rs` | the run the engine drives; its columns |
//! | `vouch.rs`, `guarantee.rs`, `advice.rs` | the vouched checks, the guarantee record, the warnings |

mod advice;
pub mod budget;
mod control;
mod guarantee;
mod observe;
pub mod plan;
mod plant;
pub mod regressor;
mod resolve;
mod run;
pub mod scenario;
mod sensor;
mod setup;
mod vouch;

pub use advice::warnings;
pub use observe::{columns, BacksteppingTerms, Quantity, Terms};
pub use plan::{ControllerPlan, LawKind, PartialsSpec, Plan};
pub use plant::Plant;
pub use resolve::law_reads;
pub use run::{simulate, simulate_report, RunSummary};
pub use scenario::{Scenario, UnitsSpec};
pub use sensor::StateSensors;
pub use setup::{
    BacksteppingController, BacksteppingSetup, DynBacksteppingOutput, DynBacksteppingState,
    DynController, DynOutput, DynState, LoopController, Setup,
};
pub use vouch::before_run as vouched_before_run;

/// A single-input run's recording.
pub type Recording = crate::sim::Recording<Quantity>;
/// A single-input run's thinned recording.
pub type Decimated = crate::sim::Decimated<Quantity>;
