//! `dcarc.Controller` and `dcarc.ArmController`: the core's sampled-data
//! laws in the user's own loop.
//!
//! Both wrap the very controller the simulator runs — `dcarc::Controller`
//! (the ARC-family law of the normal form, eqs. (6)–(8), (11)–(16), (25)–(33))
//! and `dcarc::arm::ArmController` (the eight arm laws, (R3)–(R10)) — and
//! drive it through the core's one step shape, `dcarc::SampledControl`: their
//! `step` is the core's `step`, the function `dcarc-embedded` calls. Both are
//! built from a designed `dcarc_sim::Setup`: a scenario's own
//! (`Scenario.controller()`), or one designed from keyword arguments, which
//! are written as a scenario document and go through the same entry
//! (`Plan::from_text`, `Setup::from_plan`), so every rule and message is the
//! scenario file's (docs/scenarios.md).
//!
//! A Python regressor (a callable `phi(x)`) is accepted for single-input
//! controllers, for prototyping: the law is designed with a stand-in
//! catalogue of the same length and then given the callback
//! (`dcarc::Controller::with_model`). Each step then calls into Python once or
//! twice, some hundred times slower than a catalogue regressor.
//!
//! | file | what |
//! |---|---|
//! | `siso.rs` | `dcarc.Controller` (single-input laws) |
//! | `arm.rs` | `dcarc.ArmController` (manipulator laws) |
//! | `kwargs.rs` | keyword arguments as a scenario document, designed |
//! | `regressor.rs` | a Python callable as the regressor φ(x) |
//! | `step.rs` | the step shape both drive (`SampledControl`), the step period, the status in words |

mod arm;
mod kwargs;
mod regressor;
mod siso;
mod step;

pub use arm::ArmController;
pub use siso::Controller;
