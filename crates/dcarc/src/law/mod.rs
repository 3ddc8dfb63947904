//! The ARC / DCARC control law for the normal form (22) — eqs. (6)–(8),
//! (11)–(12) and (25)–(33) — in one implementation.
//!
//! The first-order laws of §2–3 are the case `n = 1` without compensator
//! (`ξ = z`); ARC (§2) and DCARC (§3–4) differ only in the regressor the law
//! uses ([`RegressorSource`]); DRC is the same law with Γ = 0.
//!
//! ```text
//! e     = x − x_d,                x_d = [y_d, ẏ_d, …, y_d^(n−1)]
//! ξ     = L̄ᵀ ē_(n−1) + e_n + C_c x_c                                   (25)
//! φ_u   = φ_d(t) = φ(x_d(t))  (DCARC)   or   φ(x)  (ARC)
//! u     = α = α_f + α_s1 + α_s2                                        (33)
//! α_f   = y_d^(n) − φ_uᵀ θ̂                                             (6)/(11)/(33)
//! α_s1  = −k_s1 ξ − C_c(A_c x_c + B_c e_1) − L̄ᵀ[e_2 … e_n]ᵀ − B_ξᵀP_ξ x_ξ
//!         (− δ_φ(x,t) ξ for the on-line δ_φ options of the first-order DCARC, (12))
//! α_s2  = −h tanh(0.2785 h ξ/ε)  or  −h² ξ/(4ε),   h = Σ|φ_u,i| θ_M,i + δ  (14)–(16), (36)
//! τ     = φ_u ξ                                                         (8)/(11)/(33)
//! dθ̂/dt = Proj_θ̂(Γ τ)                                                  (3)–(4)
//! dx_c/dt = A_c x_c + B_c e_1                                           (24)
//! ```
//!
//! | code            | symbol          | where       |
//! |-----------------|-----------------|-------------|
//! | `theta_hat`     | θ̂               | (3)         |
//! | `x_c`           | x_c             | (24)        |
//! | `xi`            | ξ (= z for n=1) | (25)        |
//! | `alpha_f`       | α_f (= u_f)     | (6), (11), (33) |
//! | `alpha_s1`      | α_s1 (= u_s1)   | (6), (12), (33) |
//! | `alpha_s2`      | α_s2 (= u_s2)   | (15), (16), (36) |
//! | `tau`           | τ               | (8), (11), (33) |
//! | `phi`           | φ_d or φ(x)     | (10), (11)  |
//! | `k_s1`          | k_s1            | (12), (34)  |
//!
//! Sampled-data use (docs/theory.md §1, §6): [`Controller::step`] evaluates the law
//! and then applies the discrete updates
//! `θ̂_{k+1} = clamp(θ̂_k + T_s Γ τ_k, θ_min, θ_max)` and
//! `x_c,k+1 = x_c,k + T_s (A_c x_c,k + B_c e_1,k)`.
//! Continuous-time use: [`Controller::evaluate`] returns `dθ̂/dt` and
//! `dx_c/dt` for an integrator to integrate with the plant.
//!
//! ## Files
//! - `params`: the options (ARC/DCARC, δ_φ), the gains, the compensator (24),
//!   the validated parameters and THE generic `α_s` of (33).
//! - `controller`: [`Controller`] and its [`ControllerState`]: accessors,
//!   builders, the initial state (27).
//! - `output`: [`StepOutput`], what a step writes.
//! - `evaluate`: the law (25)–(33) and the discrete update.

mod controller;
mod evaluate;
mod output;
mod params;

pub use crate::step::{Fault, FaultInput, Status, StepInput};
pub use controller::{Controller, ControllerState};
pub use output::StepOutput;
pub(crate) use params::AlphaS;
pub use params::{Compensator, DeltaPhi, Gains, LawDims, LawParams, RegressorSource};
