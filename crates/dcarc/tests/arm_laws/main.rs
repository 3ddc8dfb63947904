//! The manipulator laws one step at a time and as loops: hand-computed values
//! of every law, the per-term sums, computed torque against the analytic
//! error solution, the robust-term (R6) and nonlinear-gain (R9)
//! inequalities, the projection, faults and saturation, f32 against f64,
//! sampled → continuous as T_s → 0, the tabulated Y_d bit for bit, `Const`
//! against `Dyn`, and the refusals of bad gains.
//!
//! Files: `axis.rs` (hand-computed steps on a one-joint axis), `properties.rs`
//! (properties at random states of the 2-link arm), `loops.rs` (closed loops),
//! `faults.rs` (faults, saturation, refusals).

// Index loops mirror the subscripts of the equations, as in the crate.
#![allow(clippy::needless_range_loop)]

#[path = "../support/arm_loop.rs"]
mod arm_loop;
#[path = "../support/planar2.rs"]
mod planar2;

mod axis;
mod faults;
mod loops;
mod properties;
