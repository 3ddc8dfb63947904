//! Design-time checks and predicted bounds: the gain conditions (12)/(34),
//! the decay rate λ_V of (38) and the guaranteed final accuracy of
//! Theorems 1–3.
//!
//! A design that breaks a condition is refused with a [`DesignError`](crate::DesignError) naming
//! the condition and both sides' numbers; a design that passes comes with a
//! [`DesignReport`] listing every condition checked.
//!
//! ## Files
//! - `report`: the conditions checked ([`Condition`], [`Conditions`]) and the
//!   guarantees ([`DesignReport`], [`lyapunov_envelope`]).
//! - `gains`: the checks on `k`, `ε`, `h`, `k_s1` both designs share.
//! - `first_order`: [`first_order`], §2 ARC and §3 DCARC.
//! - `xi_system`: the error system (28)–(30) ([`XiSystem`], [`xi_matrices`])
//!   and its Lyapunov equation.
//! - `normal_form`: [`normal_form`], the §4 design (22)–(38).

mod first_order;
mod gains;
mod normal_form;
mod report;
mod xi_system;

pub use first_order::{first_order, FirstOrderDesign, FirstOrderSpec};
pub use normal_form::{normal_form, NormalFormDesign, NormalFormSpec};
pub use report::{lyapunov_envelope, Condition, Conditions, DesignReport, MAX_CONDITIONS};
pub use xi_system::{xi_matrices, XiSystem};
