//! The eight manipulator laws of docs/theory.md §10 (R3–R9), in one
//! implementation: [`ArmController`] with its [`ArmLaw`].
//!
//! ```text
//! e   = q − q_d,   ė = q̇ − q̇_d,   s = ė + Λe,   q̇_r = q̇_d − Λe,   q̈_r = q̈_d − Λė     (R3)
//! Y   = Y(q, q̇, q̇_r, q̈_r)   (measured),     Y_d = Y(q_d, q̇_d, q̇_d, q̈_d)   (reference only)
//!
//! PD          τ = −K_p e − K_d ė
//! PD + G      τ = −K_p e − K_d ė + Y(q, 0, 0, 0) θ_0
//! CT          τ = Y(q, q̇, q̇, q̈_d − K_d ė − K_p e) θ_0
//! passivity   τ = Y θ_0 − K_s s
//! Slotine–Li  τ = Y θ̂ − K_s s,                           θ̂̇ = −Γ Yᵀ s
//! DCAL        τ = Y_d θ̂ − K_s s − K_p e − k_a ‖e‖² s,      θ̂̇ = −Γ Y_dᵀ s
//! DRC         τ = Y_d θ_0 − K_s s − k_n(e) s + τ_s2        (DCARC with Γ = 0, θ̂ = θ_0)
//! ARC   (R5)  τ = Y θ̂ − K_s s + τ_s2,                      θ̂̇ = Proj(−Γ Yᵀ s)
//! DCARC (R7)  τ = Y_d θ̂ − K_s s − k_n(e) s + τ_s2,          θ̂̇ = Proj(−Γ Y_dᵀ s)
//!
//! τ_s2,i = −h_i tanh(0.2785 h_i s_i / ε_i)  or  −h_i² s_i / (4 ε_i)               (R6)
//! h_i    = Σ_j |Y_ij| θ_M,j + δ_i   (ARC; Y_d and + b_i for DCARC/DRC)          (R6)
//! k_n(e) = ζ_2 + ζ_3 ‖e‖ + (ζ_1 + ζ_4 ‖e‖)² / (4μ)                            (R9)
//! ```
//!
//! | code            | symbol          | where        |
//! |-----------------|-----------------|--------------|
//! | `lambda`        | Λ (diagonal)    | (R3)         |
//! | `k_s`           | K_s             | (R5), (R7)   |
//! | `k_p`, `k_d`    | K_p, K_d        | PD, CT, DCAL |
//! | `k_a`           | k_a             | DCAL         |
//! | `epsilon`, `delta`, `b` | ε_i, δ_i, b_i | (R6)   |
//! | `zeta`, `mu`    | ζ_1…ζ_4, μ      | (R8), (R9)   |
//! | `theta_hat`     | θ̂               | (R5), (R7)   |
//! | `theta_0`       | θ_0 (nominal)   | PD+G, CT, passivity, DRC |
//! | `tau_model`     | Yθ̂, Y_dθ̂, G, or the whole CT torque | |
//! | `tau_ks`        | −K_s s = τ_s1 (ARC) | (R5), (R7) |
//! | `tau_kn`        | −k_n(e) s       | (R7), (R9)   |
//! | `tau_s2`        | τ_s2            | (R6)         |
//! | `tau_pd`        | −K_p e − K_d ė (PD), −K_p e (DCAL) | |
//! | `tau_dcal`      | −k_a ‖e‖² s     | DCAL         |
//! | `adapt`         | −Yᵀs or −Y_dᵀs (adaptation function) | |
//!
//! Sampled-data use: [`ArmController::step`] evaluates the law and then
//! applies `θ̂_{k+1} = clamp(θ̂_k + T_s Γ adapt_k, θ_min, θ_max)` (ARC, DCARC;
//! without the clamp for Slotine–Li and DCAL, which have no projection;
//! nothing for the non-adaptive laws). Continuous-time use:
//! [`ArmController::evaluate`] returns `θ̂̇` for an integrator.
//!
//! Gain matrices are used through their symmetric parts `(K + Kᵀ)/2`, taken
//! once at construction.
//!
//! ## Files
//! - `spec`: the law ([`ArmLaw`]), its gains ([`ArmGains`]) and everything a
//!   controller is built from ([`ArmSpec`]).
//! - `controller`: [`ArmController`] and its [`ArmState`]: the fields and accessors.
//! - `construct`: validating a spec into a controller, another Γ, the initial state.
//! - `io`: [`ArmInput`] and [`ArmOutput`], what a step reads and writes.
//! - `evaluate`: the laws (R3)–(R9) and the sampled-data step.

mod construct;
mod controller;
mod evaluate;
mod io;
mod spec;

pub use controller::{ArmController, ArmState};
pub use io::{ArmInput, ArmOutput};
pub use spec::{ArmDims, ArmGains, ArmLaw, ArmSpec, TauLimits};
