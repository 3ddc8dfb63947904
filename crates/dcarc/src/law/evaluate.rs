//! The law (25)–(33) at the current state, and the sampled-data step: the
//! law, then the discrete updates of θ̂ and `x_c` (docs/theory.md §1, §6).

use super::controller::{Controller, ControllerState};
use super::output::StepOutput;
use super::params::{DeltaPhi, LawDims, RegressorSource};
use crate::model::Model;
use crate::scalar::Real;
use crate::step::{Fault, SampledControl, Status, StepInput};
use nalgebra::{DefaultAllocator, Dim, OVector};

impl<T: Real, M: Model<T>, N: Dim, P: Dim, NC: Dim> Controller<T, M, N, P, NC>
where
    DefaultAllocator: LawDims<N, P, NC>,
{
    #[cold]
    #[inline(never)]
    fn fault(&self, last_u: T, out: &mut StepOutput<T, N, P, NC>, f: Fault) {
        let z = T::zero();
        out.u = self.params.fault_input.output(last_u, self.params.u_limits);
        out.alpha = z;
        out.alpha_f = z;
        out.alpha_s1 = z;
        out.alpha_s2 = z;
        out.xi = z;
        out.k_s1 = z;
        out.delta_phi = z;
        out.h = z;
        out.e.fill(z);
        out.tau.fill(z);
        out.theta_hat_dot.fill(z);
        out.x_c_dot.fill(z);
        out.status = Status::Fault(f);
    }

    /// Evaluates the law at the current state without changing it: `u`, every
    /// term, τ, `dθ̂/dt = Proj(Γτ)` and `dx_c/dt`. Allocation-free.
    ///
    /// Non-finite inputs, wrong slice lengths or a non-finite result give
    /// `out.status = Status::Fault(..)`, `out.u` from the [`FaultInput`](crate::FaultInput)
    /// policy and zero derivatives.
    pub fn evaluate(
        &self,
        state: &ControllerState<T, P, NC>,
        input: &StepInput<'_, T>,
        out: &mut StepOutput<T, N, P, NC>,
    ) {
        self.evaluate_parts::<true>(&state.theta_hat, &state.x_c, state.last_u, input, out)
    }

    /// [`Self::evaluate`] on the parts of the state (θ̂, `x_c`, last `u`), so
    /// that the backstepping law of §5 can evaluate its α layer without
    /// copying its own state. With `CONTINUOUS = false` (the sampled-data
    /// [`Self::step`]) the continuous-time rate `Proj(Γτ)` is not computed:
    /// the step applies the discrete law instead.
    #[inline(always)]
    pub(crate) fn evaluate_parts<const CONTINUOUS: bool>(
        &self,
        theta_hat_v: &OVector<T, P>,
        x_c_v: &OVector<T, NC>,
        last_u: T,
        input: &StepInput<'_, T>,
        out: &mut StepOutput<T, N, P, NC>,
    ) {
        let prm = &self.params;
        let n = prm.l.len();
        let p = prm.theta_box.len();
        if let Err(f) = self.check_input(input) {
            return self.fault(last_u, out, f);
        }
        // Slices cut to the checked lengths, so that loops over them have a
        // length known at compile time for `Const` dimensions.
        let x = &input.x[..n];
        let x_d = &input.y_d[..n];
        let theta_hat = theta_hat_v.as_slice();
        let x_c = x_c_v.as_slice();

        // Tracking error and ξ of eq. (25).
        let xi = self.tracking_error(x, x_d, x_c_v, &mut out.e);
        let e = out.e.as_slice();

        // Regressor: φ_d (DCARC, on-line or tabulated) or φ(x) (ARC).
        let phi = match self.law_regressor(x, x_d, input.phi_d, &mut out.phi) {
            Ok(phi) => phi,
            Err(f) => return self.fault(last_u, out, f),
        };

        // Model compensation α_f = y_d^(n) − φᵀθ̂.
        let mut phi_theta = T::zero();
        for i in 0..p {
            phi_theta += phi[i] * theta_hat[i];
        }
        let alpha_f = input.y_d[n] - phi_theta;

        // On-line δ_φ of the first-order DCARC (docs/theory.md §3, options 2 and 1/3).
        let (delta_phi, extra) = match self.online_delta_phi(x, x_d, phi, xi, &mut out.phi_aux) {
            Ok(d) => d,
            Err(f) => return self.fault(last_u, out, f),
        };

        // α_s = α_s1 + α_s2 of (33), (14)–(16)/(36): the one generic
        // implementation, shared with the backstepping law of §5.
        let delta = self.model.delta_bound(input.t, x);
        let terms = prm.alpha_s(|v| v, |j| x_c[j], |i| e[i], xi, extra, |i| phi[i], delta);
        let (alpha_s1, alpha_s2, h) = (terms.alpha_s1, terms.alpha_s2, terms.h);

        let alpha = alpha_f + alpha_s1 + alpha_s2;
        if !alpha.is_finite() {
            return self.fault(last_u, out, Fault::NonFiniteOutput);
        }
        let (u, status) = match prm.u_limits {
            Some((_, hi)) if alpha > hi => (hi, Status::Saturated),
            Some((lo, _)) if alpha < lo => (lo, Status::Saturated),
            _ => (alpha, Status::Ok),
        };

        // Adaptation function τ = φ ξ and dθ̂/dt = Proj(Γτ).
        self.adaptation::<CONTINUOUS>(phi, xi, theta_hat, &mut out.tau, &mut out.theta_hat_dot);
        // Compensator dynamics (24), frozen while saturated.
        let frozen = matches!(status, Status::Saturated);
        self.compensator_rate(x_c, e, frozen, &mut out.x_c_dot);
        if (CONTINUOUS && !out.theta_hat_dot.iter().all(|v| v.is_finite()))
            || !out.x_c_dot.iter().all(|v| v.is_finite())
        {
            return self.fault(last_u, out, Fault::NonFiniteOutput);
        }

        out.u = u;
        out.alpha = alpha;
        out.alpha_f = alpha_f;
        out.alpha_s1 = alpha_s1;
        out.alpha_s2 = alpha_s2;
        out.xi = xi;
        out.k_s1 = prm.k_s1 + delta_phi;
        out.delta_phi = delta_phi;
        out.h = h;
        out.status = status;
    }

    /// The checks of a step's input: slice lengths (`x`: n, `y_d`: ≥ n + 1,
    /// a tabulated `φ_d`: p), a finite measurement, a finite time and reference.
    #[inline(always)]
    fn check_input(&self, input: &StepInput<'_, T>) -> Result<(), Fault> {
        let prm = &self.params;
        let n = prm.l.len();
        let p = prm.theta_box.len();
        if input.x.len() != n
            || input.y_d.len() < n + 1
            || input.phi_d.is_some_and(|t| t.len() != p)
        {
            return Err(Fault::BadInputLength);
        }
        let x = &input.x[..n];
        if !x.iter().all(|v| v.is_finite()) {
            return Err(Fault::NonFiniteMeasurement);
        }
        if !input.t.is_finite() || !input.y_d[..=n].iter().all(|v| v.is_finite()) {
            return Err(Fault::NonFiniteReference);
        }
        Ok(())
    }

    /// The tracking error `e = x − x_d` (written into `e`) and
    /// `ξ = L̄ᵀē + e_n + C_c x_c` of eq. (25) (returned).
    #[inline(always)]
    fn tracking_error(
        &self,
        x: &[T],
        x_d: &[T],
        x_c_v: &OVector<T, NC>,
        e: &mut OVector<T, N>,
    ) -> T {
        let prm = &self.params;
        let n = prm.l.len();
        for i in 0..n {
            e[i] = x[i] - x_d[i];
        }
        let e = e.as_slice();
        let mut xi = prm.comp.c.dot(x_c_v);
        for i in 0..n {
            xi += prm.l[i] * e[i];
        }
        xi
    }

    /// The regressor the law uses, checked finite: `φ_d` (DCARC; the
    /// tabulated row `phi_d` if given, else `φ(x_d)` on-line) or `φ(x)` (ARC).
    /// A tabulated row is read in place: `phi` gets a copy for the
    /// diagnostics but is not read back (BENCHMARKS.md §1).
    #[inline(always)]
    fn law_regressor<'s>(
        &self,
        x: &[T],
        x_d: &[T],
        phi_d: Option<&'s [T]>,
        phi: &'s mut OVector<T, P>,
    ) -> Result<&'s [T], Fault> {
        let p = self.params.theta_box.len();
        let phi: &[T] = match (self.params.source, phi_d) {
            (RegressorSource::Desired, Some(table)) => {
                let table = &table[..p];
                phi.as_mut_slice().copy_from_slice(table);
                table
            }
            (RegressorSource::Desired, None) => {
                self.model.regressor(x_d, phi.as_mut_slice());
                phi.as_slice()
            }
            (RegressorSource::Measured, _) => {
                self.model.regressor(x, phi.as_mut_slice());
                phi.as_slice()
            }
        };
        // φ_i − φ_i is 0 for a finite φ_i and NaN otherwise; one sum, one branch.
        let mut nan_if_bad = T::zero();
        for &v in phi {
            #[allow(clippy::eq_op)] // v − v is the point: NaN iff v is not finite
            {
                nan_if_bad += v - v;
            }
        }
        if !nan_if_bad.is_finite() {
            return Err(Fault::NonFiniteRegressor);
        }
        Ok(phi)
    }

    /// The on-line `δ_φ` of the first-order DCARC (docs/theory.md §3,
    /// options 2 and 1/3) and the term `−δ_φ ξ` it adds to α_s1 (12), as
    /// `(δ_φ, −δ_φ ξ)`; `(0, 0)` for a constant δ_φ (folded into `k_s1`) and
    /// for the normal form. `phi_aux` is the scratch for φ(x) (option 2).
    #[inline(always)]
    fn online_delta_phi(
        &self,
        x: &[T],
        x_d: &[T],
        phi: &[T],
        xi: T,
        phi_aux: &mut OVector<T, P>,
    ) -> Result<(T, T), Fault> {
        let prm = &self.params;
        let p = prm.theta_box.len();
        let mut delta_phi = T::zero();
        let mut extra = T::zero();
        match prm.delta_phi {
            Some(DeltaPhi::Computed) => {
                self.model.regressor(x, phi_aux.as_mut_slice());
                let mut s = T::zero();
                for i in 0..p {
                    s += (phi_aux[i] - phi[i]).abs() * prm.theta_box.theta_bar(i);
                }
                // −δ_φ ξ with δ_φ = s/|ξ| is −s·sign(ξ); it vanishes with ξ.
                if xi > T::zero() {
                    extra = -s;
                } else if xi < T::zero() {
                    extra = s;
                }
                if !xi.is_zero() {
                    delta_phi = s / xi.abs();
                }
            }
            Some(DeltaPhi::Model) => match self.model.delta_phi(x, x_d) {
                Some(d) if d.is_finite() && d >= T::zero() => {
                    delta_phi = d;
                    extra = -d * xi;
                }
                _ => return Err(Fault::MissingDeltaPhi),
            },
            Some(DeltaPhi::Constant(_)) | None => {}
        }
        Ok((delta_phi, extra))
    }

    /// The adaptation function `τ = φ ξ` (8)/(11)/(33) into `tau` and, with
    /// `CONTINUOUS`, the rate `dθ̂/dt = Proj_θ̂(Γτ)` (3)–(4) into `theta_hat_dot`.
    #[inline(always)]
    fn adaptation<const CONTINUOUS: bool>(
        &self,
        phi: &[T],
        xi: T,
        theta_hat: &[T],
        tau: &mut OVector<T, P>,
        theta_hat_dot: &mut OVector<T, P>,
    ) {
        let prm = &self.params;
        let p = prm.theta_box.len();
        let gamma = prm.gamma.diagonal();
        for i in 0..p {
            let t = phi[i] * xi;
            tau[i] = t;
            if CONTINUOUS {
                let g = gamma[i] * t;
                theta_hat_dot[i] = if prm.projection {
                    prm.theta_box.proj_element(i, theta_hat[i], g)
                } else {
                    g
                };
            }
        }
    }

    /// The compensator dynamics (24), `dx_c/dt = A_c x_c + B_c e_1`, into
    /// `x_c_dot`. Anti-windup by conditional integration: while the input is
    /// saturated (`frozen`) the loop is open, and an integrating compensator
    /// would keep accumulating e_1 and overshoot on recovery, so x_c is frozen.
    /// (The theorems assume no saturation; θ̂ stays bounded by the projection.)
    #[inline(always)]
    fn compensator_rate(&self, x_c: &[T], e: &[T], frozen: bool, x_c_dot: &mut OVector<T, NC>) {
        let comp = &self.params.comp;
        for j in 0..x_c.len() {
            let mut acc = comp.b[j] * e[0];
            for (k, &xck) in x_c.iter().enumerate() {
                acc += comp.a[(j, k)] * xck;
            }
            x_c_dot[j] = if frozen { T::zero() } else { acc };
        }
    }

    /// Applies the discrete updates of docs/theory.md §1/§6 after [`Self::evaluate`]:
    /// `θ̂ ← clamp(θ̂ + T_s Γ τ)` (projection of the Euler step onto the box;
    /// keeps P1 exactly and is non-expansive) and `x_c ← x_c + T_s ẋ_c`.
    /// Does nothing but count the fault when `out` reports one.
    pub fn advance(
        &self,
        state: &mut ControllerState<T, P, NC>,
        out: &StepOutput<T, N, P, NC>,
        ts: T,
    ) {
        if !out.is_ok() {
            state.faults += 1;
            return;
        }
        let prm = &self.params;
        let gamma = prm.gamma.diagonal();
        for i in 0..state.theta_hat.len() {
            state.theta_hat[i] += ts * gamma[i] * out.tau[i];
        }
        if prm.projection {
            prm.theta_box.clamp_in_place(state.theta_hat.as_mut_slice());
        }
        for j in 0..state.x_c.len() {
            state.x_c[j] += ts * out.x_c_dot[j];
        }
        state.last_u = out.u;
    }

    /// One sampled-data step: the law of [`Self::evaluate`] followed by the
    /// discrete updates of [`Self::advance`], fused: the continuous-time
    /// rate `Proj(Γτ)` is not computed, and `out.theta_hat_dot` reports the
    /// realised discrete rate `(θ̂_{k+1} − θ̂_k)/T_s` instead (the quantity the
    /// backstepping law's discrete `v_s3` uses). Returns `out.u`.
    /// Allocation-free; the same state trajectory as `evaluate` + `advance`.
    #[inline(always)]
    pub fn step(
        &self,
        state: &mut ControllerState<T, P, NC>,
        input: &StepInput<'_, T>,
        ts: T,
        out: &mut StepOutput<T, N, P, NC>,
    ) -> T {
        self.evaluate_parts::<false>(&state.theta_hat, &state.x_c, state.last_u, input, out);
        if !out.is_ok() {
            state.faults += 1;
            return out.u;
        }
        let prm = &self.params;
        let gamma = prm.gamma.diagonal();
        let inv_ts = T::one() / ts;
        let (lo, hi) = (prm.theta_box.theta_min(), prm.theta_box.theta_max());
        let projection = prm.projection;
        for i in 0..state.theta_hat.len() {
            let old = state.theta_hat[i];
            let euler = old + ts * gamma[i] * out.tau[i];
            // θ̂_{k+1} = clamp(θ̂_k + T_s Γ τ_k, θ_min, θ_max)  (docs/theory.md §1)
            let new = if projection {
                euler.max(lo[i]).min(hi[i])
            } else {
                euler
            };
            out.theta_hat_dot[i] = (new - old) * inv_ts;
            state.theta_hat[i] = new;
        }
        for j in 0..state.x_c.len() {
            state.x_c[j] += ts * out.x_c_dot[j];
        }
        state.last_u = out.u;
        out.u
    }

    /// `φ_d(t) = φ(x_d(t))` written into `phi_d`: what an off-line table stores.
    pub fn desired_regressor(&self, y_d: &[T], phi_d: &mut [T]) {
        let n = self.order();
        self.model.regressor(&y_d[..n], phi_d);
    }
}

/// The law's step shape: [`StepInput`] in, `u` (one entry) applied.
impl<T: Real, M: Model<T>, N: Dim, P: Dim, NC: Dim> SampledControl<T> for Controller<T, M, N, P, NC>
where
    DefaultAllocator: LawDims<N, P, NC>,
{
    type State = ControllerState<T, P, NC>;
    type Input<'a> = StepInput<'a, T>;
    type Output = StepOutput<T, N, P, NC>;

    fn new_output(&self) -> Self::Output {
        Controller::new_output(self)
    }

    fn evaluate(&self, state: &Self::State, input: &StepInput<'_, T>, out: &mut Self::Output) {
        Controller::evaluate(self, state, input, out)
    }

    #[inline(always)]
    fn step(
        &self,
        state: &mut Self::State,
        input: &StepInput<'_, T>,
        ts: T,
        out: &mut Self::Output,
    ) -> Status {
        Controller::step(self, state, input, ts, out);
        out.status
    }

    fn applied<'o>(&self, out: &'o Self::Output) -> &'o [T] {
        core::slice::from_ref(&out.u)
    }
}
