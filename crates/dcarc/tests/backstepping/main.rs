//! DCARC backstepping with first-order input dynamics (docs/theory.md §5): a
//! hand-computed step, the partials of α_s (closed form vs AD vs central
//! differences), α̇ and the corrected ż_u (47) along a simulated trajectory,
//! Theorem 4 parts A and B in continuous time, refusals, faults, f32.
//!
//! Files: `first_order.rs` (the hand-computed n = 1 step, faults, refusals,
//! f32), `motor.rs` (the n = 2 motor plant and its closed loop), `trajectory.rs`
//! (α̇ and (47) along trajectories, the partials of α_s), `theorem4.rs`
//! (Theorem 4 parts A and B).

mod first_order;
mod motor;
mod theorem4;
mod trajectory;
