//! DCARC backstepping for the normal form with first-order input dynamics —
//! docs/theory.md §5, eqs. (42)–(59), Theorem 4.
//!
//! Plant (42)–(43): the normal form (22) whose input `u` is itself a state,
//! driven by the new input `v` through uncertain dynamics with the SAME θ:
//!
//! ```text
//! ẋ_i = x_{i+1} (i < n),   ẋ_n = φ(x)ᵀθ + Δ(x,t) + u,   y = x_1          (22)
//! u̇   = φ_u(x,u)ᵀθ + Δ_u(x,u,t) + v,   |Δ_u| ≤ δ_u(x,u,t)                (43)
//! ```
//!
//! The α layer is the §4 law (33) of [`crate::law`] (designed by
//! [`crate::design::normal_form`]), used as the desired value of `u`:
//! `α = α_f + α_s`, `z_u = u − α`. The law for `v` (46):
//!
//! ```text
//! u_d   = α_f(θ̂,t) = y_d^(n) − φ_dᵀθ̂,   φ_ud = φ_u(x_d, u_d)
//! v     = v_f + v_s1 + v_s2 + v_s3
//! v_f   = ∂α_f/∂t − φ_udᵀθ̂,            ∂α_f/∂t = y_d^(n+1) − φ̇_dᵀθ̂,  φ̇_d = (∂φ/∂x)(x_d) ẋ_d
//! v_s1  = −k_su z_u − ξ + ∂α_s/∂t + (∂α_s/∂x_ξ)(A_ξ x_ξ + B_ξ ξ)
//!         + (∂α_s/∂ξ)(z_u − k_s1 ξ − B_ξᵀP_ξ x_ξ + α_s2)
//! ϕ_u   = φ_ud − (∂α_s/∂ξ) φ_d                                           (48)
//! v_s2  = −h_u tanh(0.2785 h_u z_u/ε_u)  or  −h_u² z_u/(4ε_u)            (52)
//!         h_u = Σ|ϕ_u,i| θ_M,i + δ_u + |∂α_s/∂ξ| δ   (or ‖ϕ_u‖‖θ_M‖ + …, or given)
//! τ     = φ_d ξ + ϕ_u z_u                                                 (53)
//! v_s3  = (∂α_f/∂θ̂) Proj(Γτ) = −φ_dᵀ Proj(Γτ)                            (54)
//! ```
//!
//! The corrected error equation (the paper's (47) is garbled in the seed
//! text). From `ż_u = u̇ − α̇` with
//! `α̇ = (∂α_f/∂θ̂)θ̂̇ + ∂α_f/∂t + ∂α_s/∂t + (∂α_s/∂x_ξ)ẋ_ξ + (∂α_s/∂ξ)ξ̇`,
//! (39) for ξ̇ and `ẋ_ξ = A_ξx_ξ + B_ξξ`:
//!
//! ```text
//! ż_u = −k_su z_u − ξ + φ̃_uᵀθ − (∂α_s/∂ξ) φ̃ᵀθ + v_s2 − ϕ_uᵀθ̃ + Δ_u
//!       − (∂α_s/∂ξ) Δ + v_s3 − (∂α_f/∂θ̂) dθ̂/dt                          (47)
//! ```
//!
//! with `φ̃_u = φ_u(x,u) − φ_ud`, `φ̃ = φ(x) − φ_d`, `θ̃ = θ̂ − θ`. In
//! continuous time the last two terms cancel.
//!
//! | code                | symbol                 | where       |
//! |---------------------|------------------------|-------------|
//! | `u`                 | u (a measured state)   | (42)–(43)   |
//! | `v`                 | v (the new input)      | (43), (46)  |
//! | `z_u`               | z_u = u − α            | (44), (47)  |
//! | `u_d`               | u_d = α_f(θ̂,t)         | (44)        |
//! | `phi_ud`            | φ_ud = φ_u(x_d, u_d)   | (44)        |
//! | `phi_d_dot`         | φ̇_d                    | (46)        |
//! | `d_alpha_f_dt`      | ∂α_f/∂t                | (46)        |
//! | `partials.d_t`      | ∂α_s/∂t                | (46)        |
//! | `partials.d_x_c`, `partials.d_e` | ∂α_s/∂x_ξ (x_c and ē parts) | (46) |
//! | `partials.d_xi`     | ∂α_s/∂ξ                | (46), (48)  |
//! | `v_f`, `v_s1`, `v_s2`, `v_s3` | v_f, v_s1, v_s2, v_s3 | (46), (52), (54) |
//! | `varphi_u`          | ϕ_u                    | (48)        |
//! | `h_u`               | h_u                    | (52)        |
//! | `epsilon_u`         | ε_u                    | (51)        |
//! | `tau`               | τ                      | (53)        |
//! | `k_su`              | k_su                   | (46), (55)  |
//! | `d_1`, `d_2`, `d_3` | d_1, d_2, d_3          | (55)        |
//! | `delta_phi_u3`, `delta_phi_u4` | δ_φu3, δ_φu4 | (44)–(45)  |
//! | `lambda_v`, `epsilon_v` | λ_V, ε_V = ε + ε_u | (56)        |
//!
//! ## The partial derivatives of α_s
//!
//! `α_s` is viewed as a function of `x_e = [x_ξ; ξ]` and `t`, with
//! `x_ξ = [x_c; e_1 … e_{n−1}]` and `e_n = ξ − L̄ᵀē − C_c x_c`. It is computed
//! by ONE generic function (`LawParams::alpha_s` in [`crate::law`], the one
//! the §2–4 law uses); its partials come from that same code:
//!
//! - [`ClosedForm`] (no_std, the default, [`backstepping`]): requires a
//!   constant `h` ([`HBound::Given`](crate::HBound::Given)). Then `α_s1` is linear in `x_e` with
//!   constant coefficients and `α_s2` depends on ξ only: `∂α_s/∂t = 0`,
//!   `∂α_s/∂x_ξ` is a constant row, `∂α_s/∂ξ = ∂α_s1/∂ξ + ∂α_s2/∂ξ` with the
//!   closed-form slope of [`robust_term_slope`](crate::robust::robust_term_slope). The constant coefficients
//!   are read off at design time by evaluating the generic `α_s1` at the
//!   unit vectors of `x_e` — exact, because a linear form evaluated at the
//!   j-th unit vector IS its j-th coefficient (no step size, no truncation).
//! - `AutoDiff` (feature `std`, `crate::autodiff`): any `h` (depending on
//!   `t` through `φ_d(t)` and on `x` through `δ(x,t)`): forward-mode dual
//!   numbers through the same generic `α_s`, one pass per coordinate of
//!   `(x_e, t)`. Needs the model's `δ` to be generic over the scalar.
//!
//! No finite differences are used anywhere.
//!
//! ## Where φ̇_d comes from
//!
//! `φ̇_d(t) = (∂φ/∂x)(x_d(t)) ẋ_d(t)` depends on the reference only, so it
//! can be tabulated off-line ([`BacksteppingInput::phi_d_dot`]). Otherwise
//! the law calls [`InputModel::regressor_rate`], which the user provides —
//! by hand, or (with `std`) by forward-mode AD of the user's generic
//! regressor with `crate::autodiff::regressor_rate_ad`. The trait method
//! keeps the no_std core free of any AD dependency.
//!
//! ## Sampled-data use
//!
//! [`Backstepping::step`] evaluates the law, then
//! `θ̂_{k+1} = clamp(θ̂_k + T_s Γ τ_k)` and uses the SAME update in
//! `v_s3 = −φ_dᵀ(θ̂_{k+1} − θ̂_k)/T_s`, so `v_s3` cancels exactly the change of
//! `α_f` the adaptation causes over the sample; `x_c ← x_c + T_s ẋ_c`.
//! [`Backstepping::evaluate`] is the continuous-time law (v_s3 of (54)) that
//! returns `dθ̂/dt` and `dx_c/dt` for an integrator.
//!
//! ## Files
//! - `input_model`: [`InputModel`], the known structure of the input layer (43).
//! - `partials`: the partials of α_s (46), [`ClosedForm`] and what an
//!   [`AlphaSPartials`] method reads and writes.
//! - `design`: [`backstepping`], the conditions (51), (55) and the bound (56).
//! - `controller`: [`Backstepping`] and its [`BacksteppingState`].
//! - `io`: [`BacksteppingInput`] and [`BacksteppingOutput`], what a step reads and writes.
//! - `evaluate`: the law (46)–(54) and the sampled-data step.

mod controller;
mod design;
mod evaluate;
mod input_model;
mod io;
mod partials;

pub use controller::{Backstepping, BacksteppingState};
// For the AD partials of `crate::autodiff` (feature `std`).
#[cfg(feature = "std")]
pub(crate) use design::design_with;
pub use design::{
    backstepping, lyapunov_value_st, BacksteppingDesign, BacksteppingReport, BacksteppingSpec,
};
pub use input_model::InputModel;
pub use io::{BacksteppingInput, BacksteppingOutput};
#[cfg(feature = "std")]
pub(crate) use partials::{alpha_s_at_xe, e_n_from_xe};
pub use partials::{AlphaSGradient, AlphaSPartials, AlphaSPoint, ClosedForm, PartialsMethod};
