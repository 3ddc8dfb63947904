//! The laws (R3)–(R9) at the current state, and the sampled-data step: the
//! law, then the update of θ̂ (projected for ARC and DCARC).

use super::controller::{ArmController, ArmState};
use super::io::{ArmInput, ArmOutput};
use super::spec::{ArmDims, ArmLaw};
use crate::arm::model::ArmModel;
use crate::robust::robust_term_scaled;
use crate::scalar::Real;
use crate::step::{Fault, FaultInput, SampledControl, Status};
use nalgebra::{DefaultAllocator, Dim, OVector};

/// Rows handled per block by [`regressor_pass`] (their accumulators stay in registers).
const LANES: usize = 8;

/// One pass over the regressor `y` (`n × p`, column-major): `tm_i = Σ_j Y_ij θ_j`,
/// `hs_i = h0_i + Σ_j |Y_ij| θ_M,j` (if `ROBUST`, else 0) and `adapt_j = −Σ_i Y_ij s_i` (if
/// `ADAPT`, else 0); returns `Σ_j adapt_j` (non-finite if some `adapt_j` is). Column by
/// column (a column's n entries are contiguous), rows in blocks of up to [`LANES`] with local
/// accumulators: the p-long sums run as independent chains in registers rather than one
/// dependency chain per row through memory, and every entry is read once.
///
/// Summation order (fixed, independent of the data, the same for a tabulated and an on-line
/// `Y`): the row sums in the order j = 0, 1, …; `Σ_i Y_ij s_i` per block of rows as
/// (even rows in order) + (odd rows in order), blocks in order — two chains that vectorise.
#[inline(always)]
#[allow(clippy::type_complexity)]
fn regressor_pass<T: Real, const ROBUST: bool, const ADAPT: bool>(
    (y, n, theta, theta_m, s, h0): (&[T], usize, &[T], &[T], &[T], &[T]),
    (tm, hs, adapt): (&mut [T], &mut [T], &mut [T]),
) -> T {
    let z = T::zero();
    let mut i0 = 0;
    while i0 < n {
        let m = (n - i0).min(LANES);
        let mut sl = [z; LANES];
        let mut t = [z; LANES];
        let mut h = [z; LANES];
        sl[..m].copy_from_slice(&s[i0..i0 + m]);
        if ROBUST {
            h[..m].copy_from_slice(&h0[i0..i0 + m]);
        }
        for (((col, &th), &w), ad) in y
            .chunks_exact(n)
            .zip(theta)
            .zip(theta_m)
            .zip(adapt.iter_mut())
        {
            let col = &col[i0..i0 + m];
            let (mut a0, mut a1) = (z, z);
            for i in 0..m {
                let v = col[i];
                t[i] += v * th;
                if ROBUST {
                    h[i] += v.abs() * w;
                }
                if ADAPT {
                    if i % 2 == 0 {
                        a0 += v * sl[i];
                    } else {
                        a1 += v * sl[i];
                    }
                }
            }
            if ADAPT {
                *ad = if i0 == 0 { a0 + a1 } else { *ad + (a0 + a1) };
            }
        }
        tm[i0..i0 + m].copy_from_slice(&t[..m]);
        hs[i0..i0 + m].copy_from_slice(&h[..m]);
        i0 += m;
    }
    if !ADAPT {
        adapt.fill(z);
        return z;
    }
    let mut sum = [z; 4];
    for (k, ad) in adapt.iter_mut().enumerate() {
        *ad = -*ad;
        sum[k % 4] += *ad;
    }
    (sum[0] + sum[1]) + (sum[2] + sum[3])
}

impl<T: Real, M: ArmModel<T>, J: Dim, P: Dim> ArmController<T, M, J, P>
where
    DefaultAllocator: ArmDims<J, P>,
{
    #[cold]
    #[inline(never)]
    fn fault(&self, last_tau: &OVector<T, J>, out: &mut ArmOutput<T, J, P>, f: Fault) {
        let z = T::zero();
        match &self.fault_torque {
            FaultInput::HoldLast => out.tau.copy_from(last_tau),
            FaultInput::Value(v) => {
                for i in 0..out.tau.len() {
                    out.tau[i] = match &self.tau_limits {
                        Some((lo, hi)) => v[i].max(lo[i]).min(hi[i]),
                        None => v[i],
                    };
                }
            }
        }
        for v in [
            &mut out.tau_law,
            &mut out.tau_model,
            &mut out.tau_ks,
            &mut out.tau_kn,
            &mut out.tau_s2,
            &mut out.tau_pd,
            &mut out.tau_dcal,
            &mut out.e,
            &mut out.de,
            &mut out.s,
            &mut out.dq_r,
            &mut out.ddq_r,
            &mut out.h,
        ] {
            v.fill(z);
        }
        out.k_n = z;
        out.adapt.fill(z);
        out.theta_hat_dot.fill(z);
        out.status = Status::Fault(f);
    }

    /// Evaluates the law at the current state without changing it: the
    /// torque, every term and the continuous-time `θ̂̇`. Allocation-free.
    ///
    /// Non-finite measurements, references, regressor or torque, or wrong
    /// slice lengths give `out.status = Status::Fault(..)`, `out.tau` from the
    /// fault policy and zero terms and rates.
    pub fn evaluate(
        &self,
        state: &ArmState<T, J, P>,
        input: &ArmInput<'_, T>,
        out: &mut ArmOutput<T, J, P>,
    ) {
        self.evaluate_parts::<true>(&state.theta_hat, &state.last_tau, input, out)
    }

    /// One sampled-data step: the law of [`Self::evaluate`], then
    /// `θ̂ ← clamp(θ̂ + T_s Γ adapt)` (ARC, DCARC; unclamped for Slotine–Li and
    /// DCAL; no change for the non-adaptive laws). `out.theta_hat_dot`
    /// reports the realised `(θ̂_{k+1} − θ̂_k)/T_s`. A faulted step leaves θ̂
    /// untouched and counts the fault. Returns nothing: the torque is `out.tau`.
    #[inline]
    pub fn step(
        &self,
        state: &mut ArmState<T, J, P>,
        input: &ArmInput<'_, T>,
        ts: T,
        out: &mut ArmOutput<T, J, P>,
    ) {
        self.evaluate_parts::<false>(&state.theta_hat, &state.last_tau, input, out);
        if !out.is_ok() {
            state.faults += 1;
            return;
        }
        if self.law.adaptive() {
            let p = state.theta_hat.len();
            let gamma = &self.gamma.diagonal().as_slice()[..p];
            let inv_ts = T::one() / ts;
            let lo = &self.theta_box.theta_min().as_slice()[..p];
            let hi = &self.theta_box.theta_max().as_slice()[..p];
            let adapt = &out.adapt.as_slice()[..p];
            let rate = &mut out.theta_hat_dot.as_mut_slice()[..p];
            let theta = &mut state.theta_hat.as_mut_slice()[..p];
            // Every value here is finite (a non-finite adaptation faulted the step), so
            // plain comparisons clamp exactly as `max`/`min` would.
            if self.law.projected() {
                for i in 0..p {
                    let old = theta[i];
                    let euler = old + ts * gamma[i] * adapt[i];
                    let new = if euler < lo[i] { lo[i] } else { euler };
                    let new = if new > hi[i] { hi[i] } else { new };
                    rate[i] = (new - old) * inv_ts;
                    theta[i] = new;
                }
            } else {
                for i in 0..p {
                    let old = theta[i];
                    let new = old + ts * gamma[i] * adapt[i];
                    rate[i] = (new - old) * inv_ts;
                    theta[i] = new;
                }
            }
        }
        state.last_tau.copy_from(&out.tau);
    }

    /// The law of [`Self::evaluate`] on the parts of the state (θ̂, the last
    /// torque). With `CONTINUOUS = false` (the sampled-data [`Self::step`])
    /// the continuous-time rate θ̂̇ is not computed: the step applies the
    /// discrete update instead.
    #[inline(always)]
    fn evaluate_parts<const CONTINUOUS: bool>(
        &self,
        theta_hat_v: &OVector<T, P>,
        last_tau: &OVector<T, J>,
        input: &ArmInput<'_, T>,
        out: &mut ArmOutput<T, J, P>,
    ) {
        let law = self.law;
        let n = self.gains.lambda.len();
        let p = self.theta_box.len();
        let np = n * p;
        if let Err(f) = self.check_input(input) {
            return self.fault(last_tau, out, f);
        }
        let (q, dq) = (&input.q[..n], &input.dq[..n]);
        let (q_d, dq_d, ddq_d) = (&input.q_d[..n], &input.dq_d[..n], &input.ddq_d[..n]);
        let g = &self.gains;

        // Errors (R3).
        let e2 = self.tracking_errors(q, dq, q_d, dq_d, ddq_d, out);
        let e_norm = e2.sqrt();

        // The regressor of the law, read in place (a tabulated Y_d is not copied).
        let y: &[T] = match (law.uses_desired_regressor(), input.y_d) {
            (true, Some(table)) => &table[..np],
            _ => {
                self.online_regressor(q, dq, q_d, dq_d, ddq_d, out);
                out.y.as_slice()
            }
        };
        // One pass over the regressor (`regressor_pass`): the model term Yθ (θ = θ̂ for the
        // adaptive laws, θ_0 otherwise), h_i of (R6) and the adaptation function −Yᵀs.
        let theta: &[T] = if law.adaptive() {
            theta_hat_v.as_slice()
        } else {
            self.theta_0.as_slice()
        };
        let z = T::zero();
        let adapt_sum = if law == ArmLaw::Pd {
            out.tau_model.fill(z);
            out.h.fill(z);
            out.adapt.fill(z);
            z
        } else {
            let outs = (
                &mut out.tau_model.as_mut_slice()[..n],
                &mut out.h.as_mut_slice()[..n],
                &mut out.adapt.as_mut_slice()[..p],
            );
            match self.model_terms(&y[..np], &theta[..p], &out.s.as_slice()[..n], outs) {
                Ok(sum) => sum,
                Err(f) => return self.fault(last_tau, out, f),
            }
        };

        // Nonlinear gain (R9).
        let k_n = if law.nonlinear_gain() {
            let a = g.zeta[0] + g.zeta[3] * e_norm;
            g.zeta[1] + g.zeta[2] * e_norm + a * a * self.inv_4mu
        } else {
            z
        };
        let k_a_e2 = if law == ArmLaw::Dcal { g.k_a * e2 } else { z };

        let saturated = match self.torques(k_n, k_a_e2, out) {
            Ok(saturated) => saturated,
            Err(f) => return self.fault(last_tau, out, f),
        };
        if let Err(f) = self.adaptation_rate::<CONTINUOUS>(theta, adapt_sum, out) {
            return self.fault(last_tau, out, f);
        }
        out.k_n = k_n;
        out.status = if saturated {
            Status::Saturated
        } else {
            Status::Ok
        };
    }

    /// The checks of a step's input: every slice `n` long (`y_d`: `n·p`),
    /// finite measurements, a finite time and reference.
    #[inline(always)]
    fn check_input(&self, input: &ArmInput<'_, T>) -> Result<(), Fault> {
        let n = self.gains.lambda.len();
        let p = self.theta_box.len();
        let np = n * p;
        if input.q.len() != n
            || input.dq.len() != n
            || input.q_d.len() != n
            || input.dq_d.len() != n
            || input.ddq_d.len() != n
            || input.y_d.is_some_and(|y| y.len() != np)
        {
            return Err(Fault::BadInputLength);
        }
        let (q, dq) = (&input.q[..n], &input.dq[..n]);
        let (q_d, dq_d, ddq_d) = (&input.q_d[..n], &input.dq_d[..n], &input.ddq_d[..n]);
        if !(q.iter().all(|v| v.is_finite()) && dq.iter().all(|v| v.is_finite())) {
            return Err(Fault::NonFiniteMeasurement);
        }
        if !(input.t.is_finite()
            && q_d.iter().all(|v| v.is_finite())
            && dq_d.iter().all(|v| v.is_finite())
            && ddq_d.iter().all(|v| v.is_finite()))
        {
            return Err(Fault::NonFiniteReference);
        }
        Ok(())
    }

    /// The errors of (R3) into `out`: `e = q − q_d`, `ė = q̇ − q̇_d`,
    /// `s = ė + Λe`, `q̇_r = q̇_d − Λe`, `q̈_r = q̈_d − Λė`; returns `‖e‖²`.
    #[inline(always)]
    fn tracking_errors(
        &self,
        q: &[T],
        dq: &[T],
        q_d: &[T],
        dq_d: &[T],
        ddq_d: &[T],
        out: &mut ArmOutput<T, J, P>,
    ) -> T {
        let n = self.gains.lambda.len();
        let g = &self.gains;
        let mut e2 = T::zero();
        for i in 0..n {
            let e = q[i] - q_d[i];
            let de = dq[i] - dq_d[i];
            let l = g.lambda[i];
            out.e[i] = e;
            out.de[i] = de;
            out.s[i] = de + l * e;
            out.dq_r[i] = dq_d[i] - l * e;
            out.ddq_r[i] = ddq_d[i] - l * de;
            e2 += e * e;
        }
        e2
    }

    /// The law's regressor computed on-line into `out.y` (column-major
    /// `n × p`): `Y(q, 0, 0, 0)` (PD + G), `Y(q, q̇, q̇, q̈_d − K_d ė − K_p e)`
    /// (CT), `Y(q, q̇, q̇_r, q̈_r)` (passivity, Slotine–Li, ARC),
    /// `Y_d = Y(q_d, q̇_d, q̇_d, q̈_d)` (DCAL, DRC, DCARC); nothing for PD.
    #[inline(always)]
    fn online_regressor(
        &self,
        q: &[T],
        dq: &[T],
        q_d: &[T],
        dq_d: &[T],
        ddq_d: &[T],
        out: &mut ArmOutput<T, J, P>,
    ) {
        let n = self.gains.lambda.len();
        let g = &self.gains;
        match self.law {
            ArmLaw::Pd => {}
            ArmLaw::PdGravity => {
                let z = out.zero.as_slice();
                self.model.regressor(q, z, z, z, out.y.as_mut_slice());
            }
            ArmLaw::ComputedTorque => {
                for i in 0..n {
                    let mut fb = T::zero();
                    for j in 0..n {
                        fb += g.k_d[(i, j)] * out.de[j] + g.k_p[(i, j)] * out.e[j];
                    }
                    out.aux[i] = ddq_d[i] - fb;
                }
                self.model
                    .regressor(q, dq, dq, out.aux.as_slice(), out.y.as_mut_slice());
            }
            ArmLaw::Passivity | ArmLaw::SlotineLi | ArmLaw::Arc => {
                self.model.regressor(
                    q,
                    dq,
                    out.dq_r.as_slice(),
                    out.ddq_r.as_slice(),
                    out.y.as_mut_slice(),
                );
            }
            ArmLaw::Dcal | ArmLaw::Drc | ArmLaw::Dcarc => {
                self.model
                    .regressor(q_d, dq_d, dq_d, ddq_d, out.y.as_mut_slice());
            }
        }
    }

    /// The pass over the regressor `y` ([`regressor_pass`]) for the law's
    /// terms: the model term `tm = Yθ`, `h` of (R6) (robust laws) and the
    /// adaptation function `adapt = −Yᵀs` (adaptive laws); returns `Σ_j adapt_j`,
    /// or a fault when `Y` is not finite.
    #[inline(always)]
    #[allow(clippy::type_complexity)]
    fn model_terms(
        &self,
        y: &[T],
        theta: &[T],
        s: &[T],
        (tm, hs, adapt): (&mut [T], &mut [T], &mut [T]),
    ) -> Result<T, Fault> {
        let n = s.len();
        let p = theta.len();
        let args = (
            y,
            n,
            theta,
            &self.theta_m.as_slice()[..p],
            s,
            &self.h_offset.as_slice()[..n],
        );
        let outs = (&mut *tm, hs, adapt);
        let adapt_sum = match (self.law.robust(), self.law.adaptive()) {
            (true, true) => regressor_pass::<T, true, true>(args, outs),
            (true, false) => regressor_pass::<T, true, false>(args, outs),
            (false, true) => regressor_pass::<T, false, true>(args, outs),
            (false, false) => regressor_pass::<T, false, false>(args, outs),
        };
        // Finiteness of Y: a row sum Σ_j Y_ij θ_j is finite only if every Y_ij is (a
        // NaN or ±∞ term makes the running sum NaN or ±∞ for good, and ∞ · 0 is NaN),
        // so one sum of the n row sums decides it; a finite Y whose sums overflow is
        // reported here too, instead of as a non-finite torque a moment later.
        let mut nan_if_bad = T::zero();
        for &v in &tm[..n] {
            nan_if_bad += v;
        }
        if !nan_if_bad.is_finite() {
            return Err(Fault::NonFiniteRegressor);
        }
        Ok(adapt_sum)
    }

    /// The torque per joint from the model term and `h` already in `out`:
    /// `−K_s s`, `−K_p e − K_d ė` (PD) or `−K_p e` (DCAL), τ_s2 of (R6),
    /// `−k_n s` (R9), `−k_a ‖e‖² s` (`k_a_e2`; DCAL), their sum `tau_law` and the
    /// applied `tau` within the limits. Returns whether a joint saturated, or
    /// a fault when a torque is not finite.
    #[inline(always)]
    fn torques(&self, k_n: T, k_a_e2: T, out: &mut ArmOutput<T, J, P>) -> Result<bool, Fault> {
        let law = self.law;
        let n = self.gains.lambda.len();
        let g = &self.gains;
        let z = T::zero();
        let robust = law.robust();
        let uses_k_s = law.uses_k_s();
        let mut saturated = false;
        for i in 0..n {
            let s_i = out.s[i];
            // −K_s s
            let mut ks = z;
            if uses_k_s {
                for j in 0..n {
                    ks += g.k_s[(i, j)] * out.s[j];
                }
            }
            let tau_ks = -ks;
            // −K_p e − K_d ė (PD) or −K_p e (DCAL)
            let mut pd = z;
            match law {
                ArmLaw::Pd | ArmLaw::PdGravity => {
                    for j in 0..n {
                        pd += g.k_p[(i, j)] * out.e[j] + g.k_d[(i, j)] * out.de[j];
                    }
                }
                ArmLaw::Dcal => {
                    for j in 0..n {
                        pd += g.k_p[(i, j)] * out.e[j];
                    }
                }
                _ => {}
            }
            let tau_pd = -pd;
            // τ_s2 of (R6) with h_i = Σ_j |Y_ij| θ_M,j + δ_i (+ b_i).
            let h = out.h[i];
            let tau_s2 = if robust {
                robust_term_scaled(g.robust, h, s_i, self.robust_scale[i])
            } else {
                z
            };
            let tau_kn = -k_n * s_i;
            let tau_dcal = -k_a_e2 * s_i;
            let tau_law = out.tau_model[i] + tau_ks + tau_kn + tau_s2 + tau_pd + tau_dcal;
            if !tau_law.is_finite() {
                return Err(Fault::NonFiniteOutput);
            }
            let tau = match &self.tau_limits {
                Some((_, hi)) if tau_law > hi[i] => {
                    saturated = true;
                    hi[i]
                }
                Some((lo, _)) if tau_law < lo[i] => {
                    saturated = true;
                    lo[i]
                }
                _ => tau_law,
            };
            out.tau_ks[i] = tau_ks;
            out.tau_kn[i] = tau_kn;
            out.tau_s2[i] = tau_s2;
            out.tau_pd[i] = tau_pd;
            out.tau_dcal[i] = tau_dcal;
            out.h[i] = h;
            out.tau_law[i] = tau_law;
            out.tau[i] = tau;
        }
        Ok(saturated)
    }

    /// θ̂̇ = Proj(Γ adapt) (ARC, DCARC) or Γ adapt (Slotine–Li, DCAL) from the
    /// adaptation function of the pass over Y, with `CONTINUOUS`; a fault
    /// when the adaptation is not finite (`adapt_sum`, `Σ_j adapt_j` of the
    /// pass). Zero adaptation and rate for the non-adaptive laws.
    #[inline(always)]
    fn adaptation_rate<const CONTINUOUS: bool>(
        &self,
        theta: &[T],
        adapt_sum: T,
        out: &mut ArmOutput<T, J, P>,
    ) -> Result<(), Fault> {
        let p = self.theta_box.len();
        if self.law.adaptive() {
            let gamma = self.gamma.diagonal();
            let projected = self.law.projected();
            for j in 0..p {
                let a = out.adapt[j];
                if CONTINUOUS {
                    let r = gamma[j] * a;
                    out.theta_hat_dot[j] = if projected {
                        self.theta_box.proj_element(j, theta[j], r)
                    } else {
                        r
                    };
                }
            }
            // Σ_j adapt_j from the pass: non-finite iff some adapt_j is (or the sum
            // overflows, for an adaptation no step could use anyway).
            if !adapt_sum.is_finite() {
                return Err(Fault::NonFiniteOutput);
            }
        } else {
            let z = T::zero();
            out.adapt.fill(z);
            out.theta_hat_dot.fill(z);
        }
        Ok(())
    }
}

/// The manipulator laws' step shape: [`ArmInput`] in, the torque `τ` (one
/// entry per joint) applied.
impl<T: Real, M: ArmModel<T>, J: Dim, P: Dim> SampledControl<T> for ArmController<T, M, J, P>
where
    DefaultAllocator: ArmDims<J, P>,
{
    type State = ArmState<T, J, P>;
    type Input<'a> = ArmInput<'a, T>;
    type Output = ArmOutput<T, J, P>;

    fn new_output(&self) -> Self::Output {
        ArmController::new_output(self)
    }

    fn evaluate(&self, state: &Self::State, input: &ArmInput<'_, T>, out: &mut Self::Output) {
        ArmController::evaluate(self, state, input, out)
    }

    #[inline]
    fn step(
        &self,
        state: &mut Self::State,
        input: &ArmInput<'_, T>,
        ts: T,
        out: &mut Self::Output,
    ) -> Status {
        ArmController::step(self, state, input, ts, out);
        out.status
    }

    fn applied<'o>(&self, out: &'o Self::Output) -> &'o [T] {
        out.tau.as_slice()
    }
}
