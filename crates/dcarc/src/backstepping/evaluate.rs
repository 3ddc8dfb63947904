//! The law (46)–(54) at the current state, and the sampled-data step: the
//! law, then the clamped update of θ̂ with the consistent discrete `v_s3`,
//! and the update of `x_c`.

use super::controller::{Backstepping, BacksteppingState};
use super::input_model::InputModel;
use super::io::{BacksteppingInput, BacksteppingOutput};
use super::partials::{AlphaSGradient, AlphaSPartials, AlphaSPoint};
use crate::law::{LawDims, StepOutput};
use crate::robust::{h_value, robust_term_scaled};
use crate::scalar::Real;
use crate::step::{Fault, SampledControl, Status, StepInput};
use nalgebra::{DefaultAllocator, Dim, OVector};

/// What [`Backstepping::v_s1`] computes: `v_s1` and the two known rates it
/// is made of, which `α̇`'s known part repeats.
struct VS1<T> {
    /// `(∂α_s/∂x_ξ) ẋ_ξ`.
    d_xxi: T,
    /// The known part of ξ̇ (39).
    xi_dot_known: T,
    /// `v_s1` of (46).
    v_s1: T,
}

impl<T: Real, M: InputModel<T>, N: Dim, P: Dim, NC: Dim, D> Backstepping<T, M, N, P, NC, D>
where
    DefaultAllocator: LawDims<N, P, NC>,
    D: AlphaSPartials<T, M, N, P, NC>,
{
    fn fault(
        &self,
        state: &BacksteppingState<T, P, NC>,
        out: &mut BacksteppingOutput<T, N, P, NC>,
        f: Fault,
    ) {
        let z = T::zero();
        out.v = self.fault_input.output(state.last_v, None);
        out.v_f = z;
        out.v_s1 = z;
        out.v_s2 = z;
        out.v_s3 = z;
        out.z_u = z;
        out.xi = z;
        out.alpha = z;
        out.u_d = z;
        out.d_alpha_f_dt = z;
        out.alpha_dot_known = z;
        out.xi_dot_known = z;
        out.h_u = z;
        out.partials.fill_zero();
        out.tau.fill(z);
        out.theta_hat_dot.fill(z);
        out.alpha_layer.x_c_dot.fill(z);
        out.status = Status::Fault(f);
    }

    /// Evaluates the continuous-time law (46) at the current state without
    /// changing it: `v` with every term, τ, `dθ̂/dt = Proj(Γτ)` and (in
    /// `alpha_layer.x_c_dot`) `dx_c/dt`. Allocation-free.
    ///
    /// Wrong slice lengths, non-finite inputs or a non-finite result give
    /// `out.status = Status::Fault(..)`, `out.v` from the [`FaultInput`](crate::FaultInput)
    /// policy and zero derivatives.
    pub fn evaluate(
        &self,
        state: &BacksteppingState<T, P, NC>,
        input: &BacksteppingInput<'_, T>,
        out: &mut BacksteppingOutput<T, N, P, NC>,
    ) {
        let prm = &self.alpha.params;
        let model = &self.alpha.model;
        let n = prm.l.len();
        if let Err(f) = self.check_input(input) {
            return self.fault(state, out, f);
        }

        // The α layer (33): e, ξ, φ_d, α_f, α_s1, α_s2, h, ẋ_c.
        self.alpha.evaluate_parts::<true>(
            &state.theta_hat,
            &state.x_c,
            T::zero(),
            &StepInput {
                t: input.t,
                x: input.x,
                y_d: &input.y_d[..=n],
                phi_d: input.phi_d,
            },
            &mut out.alpha_layer,
        );
        if let Status::Fault(f) = out.alpha_layer.status {
            return self.fault(state, out, f);
        }
        let a = &out.alpha_layer;
        let theta_hat = state.theta_hat.as_slice();
        let x_d = &input.y_d[..n];
        let x_d_dot = &input.y_d[1..=n];
        let xi = a.xi;
        let alpha = a.alpha;
        let alpha_f = a.alpha_f;
        let z_u = input.u - alpha;

        // φ̇_d and ∂α_f/∂t = y_d^(n+1) − φ̇_dᵀθ̂.
        let d_alpha_f_dt = match self.alpha_f_rate(input, theta_hat, &mut out.phi_d_dot) {
            Ok(d) => d,
            Err(f) => return self.fault(state, out, f),
        };

        // u_d = α_f, φ_ud = φ_u(x_d, u_d), v_f = ∂α_f/∂t − φ_udᵀθ̂.
        let u_d = alpha_f;
        let v_f = match self.v_f(x_d, u_d, d_alpha_f_dt, theta_hat, &mut out.phi_ud) {
            Ok(v_f) => v_f,
            Err(f) => return self.fault(state, out, f),
        };

        // Partials of α_s.
        let point = AlphaSPoint {
            t: input.t,
            x_d,
            x_d_dot,
            x_c: state.x_c.as_slice(),
            e: a.e.as_slice(),
            xi,
            phi_d: a.phi.as_slice(),
            phi_d_dot: out.phi_d_dot.as_slice(),
            h: a.h,
        };
        if !self
            .partials
            .alpha_s_partials(prm, model, &point, &mut out.partials)
        {
            return self.fault(state, out, Fault::NonFiniteOutput);
        }
        let gr = &out.partials;
        let a = &out.alpha_layer;

        // v_s1 of (46) with the known parts of ẋ_ξ and ξ̇ (39).
        let VS1 {
            d_xxi,
            xi_dot_known,
            v_s1,
        } = self.v_s1(state.x_c.as_slice(), a, gr, z_u);

        // ϕ_u (48) and v_s2 (52) with h_u ≥ |ϕ_uᵀθ̃| + δ_u + |∂α_s/∂ξ| δ.
        let d_xi = gr.d_xi;
        let (h_u, v_s2) = self.v_s2(input, z_u, d_xi, a, &out.phi_ud, &mut out.varphi_u);

        // τ = φ_d ξ + ϕ_u z_u (53), dθ̂/dt = Proj(Γτ), v_s3 = −φ_dᵀ Proj(Γτ) (54).
        let v_s3 = self.adaptation(
            theta_hat,
            xi,
            z_u,
            a,
            &out.varphi_u,
            &mut out.tau,
            &mut out.theta_hat_dot,
        );
        let v = v_f + v_s1 + v_s2 + v_s3;
        let alpha_dot_known = v_s3 + d_alpha_f_dt + gr.d_t + d_xxi + d_xi * xi_dot_known;
        if !(v.is_finite() && out.tau.iter().all(|t| t.is_finite())) {
            return self.fault(state, out, Fault::NonFiniteOutput);
        }
        out.v = v;
        out.v_f = v_f;
        out.v_s1 = v_s1;
        out.v_s2 = v_s2;
        out.v_s3 = v_s3;
        out.z_u = z_u;
        out.xi = xi;
        out.alpha = alpha;
        out.u_d = u_d;
        out.d_alpha_f_dt = d_alpha_f_dt;
        out.alpha_dot_known = alpha_dot_known;
        out.xi_dot_known = xi_dot_known;
        out.h_u = h_u;
        out.status = Status::Ok;
    }

    /// The checks of a step's input: slice lengths (`x`: n, `y_d`: ≥ n + 2,
    /// tabulated `φ_d`, `φ̇_d`: p), finite measurements `x`, `u`, a finite time
    /// and reference.
    fn check_input(&self, input: &BacksteppingInput<'_, T>) -> Result<(), Fault> {
        let prm = &self.alpha.params;
        let n = prm.l.len();
        let p = prm.theta_box.len();
        if input.x.len() != n
            || input.y_d.len() < n + 2
            || input.phi_d.is_some_and(|s| s.len() != p)
            || input.phi_d_dot.is_some_and(|s| s.len() != p)
        {
            return Err(Fault::BadInputLength);
        }
        if !input.u.is_finite() || !input.x.iter().all(|v| v.is_finite()) {
            return Err(Fault::NonFiniteMeasurement);
        }
        if !input.t.is_finite() || !input.y_d[..n + 2].iter().all(|v| v.is_finite()) {
            return Err(Fault::NonFiniteReference);
        }
        Ok(())
    }

    /// `φ̇_d` (tabulated, or [`InputModel::regressor_rate`]) into `phi_d_dot`,
    /// checked finite, and `∂α_f/∂t = y_d^(n+1) − φ̇_dᵀθ̂` of (46).
    fn alpha_f_rate(
        &self,
        input: &BacksteppingInput<'_, T>,
        theta_hat: &[T],
        phi_d_dot: &mut OVector<T, P>,
    ) -> Result<T, Fault> {
        let prm = &self.alpha.params;
        let n = prm.l.len();
        let p = prm.theta_box.len();
        let x_d = &input.y_d[..n];
        let x_d_dot = &input.y_d[1..=n];
        match input.phi_d_dot {
            Some(table) => phi_d_dot.as_mut_slice().copy_from_slice(table),
            None => self
                .alpha
                .model
                .regressor_rate(x_d, x_d_dot, phi_d_dot.as_mut_slice()),
        }
        if !phi_d_dot.iter().all(|v| v.is_finite()) {
            return Err(Fault::NonFiniteRegressor);
        }
        let mut phid_dot_theta = T::zero();
        for i in 0..p {
            phid_dot_theta += phi_d_dot[i] * theta_hat[i];
        }
        Ok(input.y_d[n + 1] - phid_dot_theta)
    }

    /// `φ_ud = φ_u(x_d, u_d)` of (44) into `phi_ud`, checked finite, and
    /// `v_f = ∂α_f/∂t − φ_udᵀθ̂` of (46).
    fn v_f(
        &self,
        x_d: &[T],
        u_d: T,
        d_alpha_f_dt: T,
        theta_hat: &[T],
        phi_ud: &mut OVector<T, P>,
    ) -> Result<T, Fault> {
        let p = self.alpha.params.theta_box.len();
        self.alpha
            .model
            .input_regressor(x_d, u_d, phi_ud.as_mut_slice());
        if !phi_ud.iter().all(|v| v.is_finite()) {
            return Err(Fault::NonFiniteRegressor);
        }
        let mut phi_ud_theta = T::zero();
        for i in 0..p {
            phi_ud_theta += phi_ud[i] * theta_hat[i];
        }
        Ok(d_alpha_f_dt - phi_ud_theta)
    }

    /// `v_s1 = −k_su z_u − ξ + ∂α_s/∂t + (∂α_s/∂x_ξ)ẋ_ξ + (∂α_s/∂ξ)(z_u − k_s1 ξ
    /// − B_ξᵀP_ξx_ξ + α_s2)` of (46), from the α layer's output `a` and the
    /// partials `gr`.
    fn v_s1(
        &self,
        x_c: &[T],
        a: &StepOutput<T, N, P, NC>,
        gr: &AlphaSGradient<T, N, NC>,
        z_u: T,
    ) -> VS1<T> {
        let prm = &self.alpha.params;
        let n = prm.l.len();
        let e = a.e.as_slice();
        let xi = a.xi;
        // (∂α_s/∂x_ξ) ẋ_ξ with ẋ_ξ = A_ξx_ξ + B_ξξ = [A_c x_c + B_c e_1; e_2 … e_n].
        let mut d_xxi = T::zero();
        for j in 0..x_c.len() {
            d_xxi += gr.d_x_c[j] * a.x_c_dot[j];
        }
        for i in 0..n - 1 {
            d_xxi += gr.d_e[i] * e[i + 1];
        }
        // The known part of ξ̇ (39): z_u − k_s1 ξ − B_ξᵀP_ξx_ξ + α_s2.
        let mut cross = T::zero();
        for j in 0..x_c.len() {
            cross += prm.pb_c[j] * x_c[j];
        }
        for i in 0..n {
            cross += prm.pb_e[i] * e[i];
        }
        let xi_dot_known = z_u - prm.k_s1 * xi - cross + a.alpha_s2;
        let v_s1 = -self.k_su * z_u - xi + gr.d_t + d_xxi + gr.d_xi * xi_dot_known;
        VS1 {
            d_xxi,
            xi_dot_known,
            v_s1,
        }
    }

    /// `ϕ_u = φ_ud − (∂α_s/∂ξ) φ_d` of (48) into `varphi_u`, and `(h_u, v_s2)`
    /// of (52) with `h_u ≥ |ϕ_uᵀθ̃| + δ_u + |∂α_s/∂ξ| δ`.
    fn v_s2(
        &self,
        input: &BacksteppingInput<'_, T>,
        z_u: T,
        d_xi: T,
        a: &StepOutput<T, N, P, NC>,
        phi_ud: &OVector<T, P>,
        varphi_u: &mut OVector<T, P>,
    ) -> (T, T) {
        let prm = &self.alpha.params;
        let model = &self.alpha.model;
        let p = prm.theta_box.len();
        for i in 0..p {
            varphi_u[i] = phi_ud[i] - d_xi * a.phi[i];
        }
        let delta = model.delta_bound(input.t, input.x);
        let delta_u = model.input_delta_bound(input.t, input.x, input.u);
        let h_u = h_value(
            self.h_u_bound,
            varphi_u.as_slice(),
            |i| prm.theta_box.theta_m(i),
            delta_u + d_xi.abs() * delta,
        );
        let v_s2 = robust_term_scaled(self.robust_u, h_u, z_u, self.robust_u_scale);
        (h_u, v_s2)
    }

    /// `τ = φ_d ξ + ϕ_u z_u` (53) into `tau`, `dθ̂/dt = Proj(Γτ)` into
    /// `theta_hat_dot`, and `v_s3 = −φ_dᵀ Proj(Γτ)` of (54) (returned).
    #[allow(clippy::too_many_arguments)]
    fn adaptation(
        &self,
        theta_hat: &[T],
        xi: T,
        z_u: T,
        a: &StepOutput<T, N, P, NC>,
        varphi_u: &OVector<T, P>,
        tau: &mut OVector<T, P>,
        theta_hat_dot: &mut OVector<T, P>,
    ) -> T {
        let prm = &self.alpha.params;
        let p = prm.theta_box.len();
        let gamma = prm.gamma.diagonal();
        let mut v_s3 = T::zero();
        for i in 0..p {
            let t = a.phi[i] * xi + varphi_u[i] * z_u;
            tau[i] = t;
            let th = prm.theta_box.proj_element(i, theta_hat[i], gamma[i] * t);
            theta_hat_dot[i] = th;
            v_s3 -= a.phi[i] * th;
        }
        v_s3
    }

    /// One sampled-data step: [`Self::evaluate`], then the clamped update
    /// `θ̂_{k+1} = clamp(θ̂_k + T_s Γ τ_k)` with the consistent
    /// `v_s3 = −φ_dᵀ(θ̂_{k+1} − θ̂_k)/T_s` (so `v` changes accordingly), and
    /// `x_c ← x_c + T_s ẋ_c`. Returns `out.v`. On a fault the state is left
    /// untouched except the fault counter. Allocation-free.
    pub fn step(
        &self,
        state: &mut BacksteppingState<T, P, NC>,
        input: &BacksteppingInput<'_, T>,
        ts: T,
        out: &mut BacksteppingOutput<T, N, P, NC>,
    ) -> T {
        self.evaluate(state, input, out);
        if !out.is_ok() {
            state.faults += 1;
            return out.v;
        }
        let prm = &self.alpha.params;
        let gamma = prm.gamma.diagonal();
        let p = state.theta_hat.len();
        for i in 0..p {
            out.theta_next[i] = state.theta_hat[i] + ts * gamma[i] * out.tau[i];
        }
        prm.theta_box.clamp_in_place(out.theta_next.as_mut_slice());
        let phi_d = &out.alpha_layer.phi;
        let mut v_s3 = T::zero();
        for i in 0..p {
            v_s3 -= phi_d[i] * (out.theta_next[i] - state.theta_hat[i]) / ts;
        }
        let v = out.v_f + out.v_s1 + out.v_s2 + v_s3;
        if !v.is_finite() {
            self.fault(state, out, Fault::NonFiniteOutput);
            state.faults += 1;
            return out.v;
        }
        out.v_s3 = v_s3;
        out.v = v;
        state.theta_hat.copy_from(&out.theta_next);
        for j in 0..state.x_c.len() {
            state.x_c[j] += ts * out.alpha_layer.x_c_dot[j];
        }
        state.last_v = v;
        v
    }
}

/// The backstepping law's step shape: [`BacksteppingInput`] in, `v` (one
/// entry) applied.
impl<T: Real, M: InputModel<T>, N: Dim, P: Dim, NC: Dim, D> SampledControl<T>
    for Backstepping<T, M, N, P, NC, D>
where
    DefaultAllocator: LawDims<N, P, NC>,
    D: AlphaSPartials<T, M, N, P, NC>,
{
    type State = BacksteppingState<T, P, NC>;
    type Input<'a> = BacksteppingInput<'a, T>;
    type Output = BacksteppingOutput<T, N, P, NC>;

    fn new_output(&self) -> Self::Output {
        Backstepping::new_output(self)
    }

    fn evaluate(
        &self,
        state: &Self::State,
        input: &BacksteppingInput<'_, T>,
        out: &mut Self::Output,
    ) {
        Backstepping::evaluate(self, state, input, out)
    }

    fn step(
        &self,
        state: &mut Self::State,
        input: &BacksteppingInput<'_, T>,
        ts: T,
        out: &mut Self::Output,
    ) -> Status {
        Backstepping::step(self, state, input, ts, out);
        out.status
    }

    fn applied<'o>(&self, out: &'o Self::Output) -> &'o [T] {
        core::slice::from_ref(&out.v)
    }
}
