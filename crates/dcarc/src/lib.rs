//! # dcarc — adaptive robust control and its desired compensation form
//!
//! A `no_std`, allocation-free implementation of B. Yao's adaptive robust
//! control (ARC) and desired compensation ARC (DCARC), generic over the
//! scalar (`f32`, `f64`, dual numbers) and over the dimensions (nalgebra's
//! `Const<N>` for embedded code, `Dyn` when they come from a file).
//!
//! Equation numbers `(k)` are the paper's, as restated (with the corrections
//! to its garbled equations) in the repository's `docs/theory.md`, whose
//! sections `§N` the comments also cite.
//!
//! ## The embedded user's path
//!
//! A first-order plant `ẋ = θ_1 x² + θ_2 sin x + Δ + u`, a regressor written
//! by the user, a DCARC controller designed from the parameter bounds, and a
//! sampled-data loop at 1 kHz — no simulator involved:
//!
//! ```
//! use dcarc::nalgebra::Vector2;
//! use dcarc::{design, FirstOrderController, FirstOrderState, Model, ParamBox, AdaptationRate};
//! use dcarc::{Gains, RegressorSource, DeltaPhi, StepInput};
//!
//! struct MyPlant; // φ(x) = [x², sin x]
//! impl Model<f64> for MyPlant {
//!     fn num_params(&self) -> usize { 2 }
//!     fn regressor(&self, x: &[f64], phi: &mut [f64]) {
//!         phi[0] = x[0] * x[0];
//!         phi[1] = x[0].sin();
//!     }
//!     fn delta_bound(&self, _t: f64, _x: &[f64]) -> f64 { 0.1 }
//! }
//!
//! let spec = design::FirstOrderSpec {
//!     source: RegressorSource::Desired,
//!     theta_box: ParamBox::new(Vector2::new(-2.0, 0.0), Vector2::new(2.0, 3.0)).unwrap(),
//!     gamma: AdaptationRate::new(Vector2::new(5.0, 5.0)).unwrap(),
//!     gains: Gains::new(10.0, 0.01),
//!     delta_phi: DeltaPhi::Computed,
//! };
//! let design = design::first_order(MyPlant, spec).unwrap();
//! let (ctrl, report) = (design.controller, design.report);
//! assert!((report.predicted_final_e1 - (0.01f64 / 10.0).sqrt()).abs() < 1e-12);
//!
//! // One sample of the loop, as firmware would write it: u = step(x, y_d).
//! fn sample(
//!     ctrl: &FirstOrderController<f64, MyPlant, 2>,
//!     state: &mut FirstOrderState<f64, 2>,
//!     t: f64,
//!     x: f64,
//!     ts: f64,
//!     out: &mut dcarc::FirstOrderOutput<f64, 2>,
//! ) -> f64 {
//!     let y_d = [t.sin(), t.cos()]; // y_d and its derivative
//!     ctrl.step(state, &StepInput { t, x: &[x], y_d: &y_d, phi_d: None }, ts, out)
//! }
//!
//! // True plant (unknown to the controller): θ = [0.5, 1.5], Δ = 0.1 sin t.
//! let theta = [0.5, 1.5];
//! let (ts, mut x, mut t) = (1e-3, 0.2_f64, 0.0_f64);
//! let mut state = ctrl.initial_state(&[0.0, 1.0], &[x], &[0.0]).unwrap();
//! let mut out = ctrl.new_output();
//! for _ in 0..5000 {
//!     let u = sample(&ctrl, &mut state, t, x, ts, &mut out);
//!     // plant: 10 Euler sub-steps of the true dynamics under the held u
//!     for _ in 0..10 {
//!         x += ts / 10.0 * (theta[0] * x * x + theta[1] * x.sin() + 0.1 * t.sin() + u);
//!     }
//!     t += ts;
//! }
//! assert!((x - t.sin()).abs() < 2.0 * report.predicted_final_e1);
//! assert!(ctrl.theta_box().contains(state.theta_hat.as_slice()));
//! ```
//!
//! ## Map of the crate
//! - [`param`]: the box of A1, Γ, the projection (4) and its properties P1/P2.
//! - [`robust`]: `u_s2` of (15)/(16) and its gain `h` (14).
//! - [`model`]: the [`Model`] trait the user implements (φ, δ, δ_φ).
//! - [`law`]: the one ARC/DCARC law for the normal form, first order included.
//! - [`design`]: design-time conditions and the guaranteed bounds.
//! - [`backstepping`](mod@backstepping): the §5 DCARC backstepping law for plants with
//!   first-order input dynamics (Theorem 4), with closed-form partials of α_s.
//! - `autodiff` (feature `std`): exact partials of α_s and `φ̇_d` by
//!   forward-mode automatic differentiation (num-dual).
//! - [`table`]: off-line tables of `φ_d(t)` (Remark 2 (i)).
//! - [`step`]: the one step shape all four controllers share ([`SampledControl`]:
//!   state, input, output; the law, then the discrete update), with what a step
//!   reads ([`StepInput`]) and reports ([`Status`], [`Fault`], [`FaultInput`]).
//! - [`pid`]: the PID baseline of the comparative study (docs/theory.md §7).
//! - [`lyapunov`]: the Lyapunov equation (30) and the Hurwitz test, `no_std`.
//! - [`alias`]: `S…`/`D…` names for fixed and dynamic sizes
//!   ([`SController`], [`DController`], [`FirstOrderController`], …).
//! - [`error`]: [`DesignError`], naming the refused [`Param`].
//! - [`arm`]: n-joint robot manipulators (docs/theory.md §10, R1–R10): the
//!   [`ArmModel`] trait (R2), the eight laws of the table of R3 in one
//!   [`ArmController`] (PD, PD + gravity, computed torque, passivity-based,
//!   Slotine–Li, DCAL, DRC, ARC (R5), DCARC (R7)), their design arithmetic
//!   ([`arm_design`]: Theorems R-A/R-C, (R10), DCAL's conditions) and
//!   off-line `Y_d` tables ([`YdTable`]).
//!
//! Feature `serde`: the design reports ([`DesignReport`], [`Condition`],
//! [`Conditions`], [`BacksteppingReport`], [`ArmDesignReport`]) derive `serde::Serialize`.
#![cfg_attr(not(feature = "std"), no_std)]
#![deny(missing_docs)]
// Index loops mirror the subscripts of the equations and walk several
// parallel arrays at once; iterator chains would hide the math.
#![allow(clippy::needless_range_loop)]

pub mod alias;
pub mod arm;
#[cfg(feature = "std")]
pub mod autodiff;
pub mod backstepping;
pub mod design;
pub mod error;
pub mod law;
pub mod lyapunov;
pub mod model;
pub mod param;
pub mod pid;
pub mod robust;
pub mod scalar;
pub mod step;
pub mod table;

pub use nalgebra;

pub use alias::{
    DBackstepping, DBacksteppingOutput, DBacksteppingState, DController, DControllerState,
    DStepOutput, FirstOrderController, FirstOrderOutput, FirstOrderState, SBackstepping,
    SBacksteppingOutput, SBacksteppingState, SController, SControllerState, SStepOutput,
};
pub use arm::{
    arm_design, fill_yd_table, ArmController, ArmDesignInputs, ArmDesignReport, ArmGains, ArmInput,
    ArmLaw, ArmModel, ArmOutput, ArmSpec, ArmState, DArmController, DArmOutput, DArmState,
    SArmController, SArmOutput, SArmState, YdTable,
};
pub use backstepping::{
    backstepping, Backstepping, BacksteppingDesign, BacksteppingInput, BacksteppingOutput,
    BacksteppingReport, BacksteppingSpec, BacksteppingState, ClosedForm, InputModel,
    PartialsMethod,
};
pub use design::{
    first_order, normal_form, Condition, Conditions, DesignReport, FirstOrderDesign,
    FirstOrderSpec, NormalFormDesign, NormalFormSpec, XiSystem,
};
pub use error::{DesignError, Param};
pub use law::{
    Compensator, Controller, ControllerState, DeltaPhi, Gains, LawDims, RegressorSource, StepOutput,
};
pub use model::Model;
pub use param::{AdaptationRate, ParamBox};
pub use robust::{HBound, HForm, RobustForm};
pub use scalar::Real;
pub use step::{Fault, FaultInput, SampledControl, Status, StepInput};
