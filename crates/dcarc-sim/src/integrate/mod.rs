//! ODE integrators for `ẋ = f(t, x)`, allocation-free after construction.
//!
//! * [`Rk4`]: the classical fixed-step fourth-order Runge–Kutta method, for
//!   sub-stepping the plant between samples in the sampled-data mode.
//! * [`DormandPrince54`]: the adaptive embedded 5(4) pair of Dormand and
//!   Prince (FSAL, 7 stages, 6 new derivative evaluations per step), for the
//!   continuous mode where controller, `θ̂` and `x_c` are integrated with the
//!   plant. [`DormandPrince54::integrate_dense`] adds the continuous
//!   extension of Dormand and Prince (Hairer, Nørsett & Wanner, *Solving
//!   Ordinary Differential Equations I*, §II.6): it steps freely across
//!   output times and reports the state there by interpolation.
//!
//! Both call [`OdeSystem::post_step`] after every accepted step, which is
//! where a discontinuous projection may clamp `θ̂` into its box.
//!
//! The pieces: `system` ([`OdeSystem`]), `rk4` ([`Rk4`]), `dopri` ([`DormandPrince54`], its
//! options and errors: stepping and error control), `tableau` (the Dormand–Prince
//! coefficients) and `dense` (the continuous extension behind
//! [`DormandPrince54::integrate_dense`]).

mod dense;
mod dopri;
mod rk4;
mod system;
mod tableau;
#[cfg(test)]
mod tests;

pub use dopri::{DormandPrince54, DpOptions, IntegrationError};
pub use rk4::Rk4;
pub use system::OdeSystem;
