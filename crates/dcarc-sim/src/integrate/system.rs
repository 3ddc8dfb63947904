//! The interface every integrator steps: a system `ẋ = f(t, x)` with a hook after each
//! accepted step.

/// A system of ordinary differential equations `ẋ = f(t, x)`.
pub trait OdeSystem {
    /// Writes `f(t, x)` into `dx` (`dx.len() == x.len()`).
    fn rhs(&mut self, t: f64, x: &[f64], dx: &mut [f64]);
    /// Called after every accepted step; may project the state (e.g. clamp a parameter estimate into its box). Return true if it changed x.
    fn post_step(&mut self, _t: f64, _x: &mut [f64]) -> bool {
        false
    }
}
