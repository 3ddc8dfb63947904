//! The adaptive Dormand–Prince 5(4) integrator: its options, its errors, the stepping with
//! error control and step-size control, and the driver behind both of its entry points.

use super::dense::DenseOutput;
use super::system::OdeSystem;
use super::tableau::*;
use crate::error::FieldError;
use std::fmt;

/// Options of [`DormandPrince54`].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DpOptions {
    /// Relative tolerance `rtol ≥ 0`.
    pub rtol: f64,
    /// Absolute tolerance `atol ≥ 0` (`rtol + atol > 0`).
    pub atol: f64,
    /// First step size; `None` selects it automatically (Hairer, Nørsett & Wanner, II.4).
    pub h_init: Option<f64>,
    /// Smallest step size `h_min ≥ 0`; a rejected step at `h_min` is an error.
    pub h_min: f64,
    /// Largest step size `h_max > 0` (may be `∞`).
    pub h_max: f64,
    /// Largest number of attempted steps (accepted + rejected) since the
    /// integrator was constructed, summed over all its
    /// [`DormandPrince54::integrate_to`] and
    /// [`DormandPrince54::integrate_dense`] calls: a budget for a whole run
    /// that calls the integrator once per logging interval. A call that
    /// reaches it returns [`IntegrationError::TooManySteps`].
    pub max_steps: u64,
}

impl Default for DpOptions {
    /// `rtol = 1e-6`, `atol = 1e-9`, automatic first step, `h_min = 1e-12`,
    /// `h_max = ∞`, `max_steps = 1_000_000`.
    fn default() -> Self {
        Self {
            rtol: 1e-6,
            atol: 1e-9,
            h_init: None,
            h_min: 1e-12,
            h_max: f64::INFINITY,
            max_steps: 1_000_000,
        }
    }
}

impl DpOptions {
    /// Checks the options; errors name `{path}.{field}`.
    pub fn validate(&self, path: &str) -> Result<(), FieldError> {
        use crate::rules::{at, non_negative, positive};
        non_negative(&at(path, "rtol"), self.rtol)?;
        non_negative(&at(path, "atol"), self.atol)?;
        if self.rtol + self.atol <= 0.0 {
            return Err(FieldError::new(
                at(path, "atol"),
                self.atol,
                "rtol + atol must be > 0",
            ));
        }
        non_negative(&at(path, "h_min"), self.h_min)?;
        if !(self.h_max > 0.0 && self.h_max >= self.h_min) {
            return Err(FieldError::new(
                at(path, "h_max"),
                self.h_max,
                "must be > 0 and >= h_min",
            ));
        }
        if let Some(h) = self.h_init {
            positive(&at(path, "h_init"), h)?;
        }
        if self.max_steps == 0 {
            return Err(FieldError::new(at(path, "max_steps"), 0, "must be >= 1"));
        }
        Ok(())
    }
}

/// Why [`DormandPrince54::integrate_to`] (or
/// [`DormandPrince54::integrate_dense`]) stopped before `t_end`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum IntegrationError {
    /// The error test failed with a step size at (or below) `h_min`.
    StepTooSmall {
        /// Time reached.
        t: f64,
        /// Step size that was rejected.
        h: f64,
    },
    /// `max_steps` attempts since construction did not reach `t_end`.
    TooManySteps {
        /// Time reached.
        t: f64,
    },
    /// The state or its derivative became NaN or infinite.
    NonFinite {
        /// Time reached.
        t: f64,
    },
}

impl fmt::Display for IntegrationError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::StepTooSmall { t, h } => {
                write!(f, "integration step size {h:e} below h_min at t = {t}")
            }
            Self::TooManySteps { t } => write!(f, "too many integration steps at t = {t}"),
            Self::NonFinite { t } => write!(f, "non-finite state or derivative at t = {t}"),
        }
    }
}

impl std::error::Error for IntegrationError {}

/// Adaptive Dormand–Prince 5(4) integrator (local extrapolation: the
/// solution advances with the fifth-order weights).
///
/// Error control, with `x̃` the new state and `ê = h Σ_j e_j k_j`:
///
/// ```text
/// err = sqrt( (1/n) Σ_i ( ê_i / (atol + rtol · max(|x_i|, |x̃_i|)) )² )
/// ```
///
/// a step is accepted iff `err ≤ 1`. The next step is `h · fac` with the PI
/// controller of Hairer & Wanner (DOPRI5):
/// `fac = 0.9 · err^{−0.17} · err_prev^{0.04}`, clipped to `[0.2, 5]`, and not
/// above 1 right after a rejection; `h` is finally clipped to `[h_min, h_max]`.
///
/// The last step of [`integrate_to`](Self::integrate_to) is shortened to land
/// on `t_end` exactly; the proposed step size is kept across calls (a
/// shortened last step does not shrink it). The FSAL derivative `k7 =
/// f(t + h, x̃)` serves as `k1` of the next step inside one call; at the start
/// of each call `k1` is evaluated afresh, because between calls the caller
/// may change the system (a new held input) or the state. After
/// `post_step` returns `true`, `k1` is re-evaluated at the projected state.
///
/// [`integrate_dense`](Self::integrate_dense) is the same stepping (same
/// error control, same step size controller) over a whole span in one call:
/// steps are not shortened at output times, `k1` comes from FSAL across them,
/// and the state at each output time is read off the step's continuous
/// extension (Hairer, Nørsett & Wanner, §II.6), a polynomial of degree 4 in
/// `θ = (t − t_n)/h` built from the stages the step computed anyway — no
/// extra evaluation of `f`. It is what scipy's `solve_ivp(method="RK45",
/// t_eval=…)` and Hairer's `dopri5.f` (`IOUT = 2`) do.
#[derive(Debug, Clone)]
pub struct DormandPrince54 {
    opts: DpOptions,
    /// The stages k1…k7 of the last step (visible to the tests).
    pub(super) k: [Vec<f64>; 7],
    /// The fifth-order solution of the last step.
    pub(super) x_new: Vec<f64>,
    tmp: Vec<f64>,
    /// The continuous extension of the last accepted step.
    pub(super) dense: DenseOutput,
    h: Option<f64>,
    err_prev: f64,
    rhs_evals: u64,
    accepted: u64,
    rejected: u64,
}

impl DormandPrince54 {
    /// Allocates the work space for states of dimension `dim`.
    ///
    /// Returns the first invalid option (path `integrator.<field>`) otherwise.
    pub fn new(dim: usize, opts: DpOptions) -> Result<Self, FieldError> {
        opts.validate("integrator")?;
        Ok(Self {
            opts,
            k: std::array::from_fn(|_| vec![0.0; dim]),
            x_new: vec![0.0; dim],
            tmp: vec![0.0; dim],
            dense: DenseOutput::new(dim),
            h: opts.h_init,
            err_prev: 1e-4,
            rhs_evals: 0,
            accepted: 0,
            rejected: 0,
        })
    }

    /// State dimension this integrator was built for.
    pub fn dim(&self) -> usize {
        self.tmp.len()
    }

    /// The options.
    pub fn options(&self) -> &DpOptions {
        &self.opts
    }

    /// Evaluations of `f` since construction.
    pub fn rhs_evals(&self) -> u64 {
        self.rhs_evals
    }

    /// Accepted steps since construction.
    pub fn accepted(&self) -> u64 {
        self.accepted
    }

    /// Rejected steps since construction.
    pub fn rejected(&self) -> u64 {
        self.rejected
    }

    /// Forgets the step size history (back to `h_init`), keeping the statistics.
    pub fn reset(&mut self) {
        self.h = self.opts.h_init;
        self.err_prev = 1e-4;
    }

    fn norm(&self, v: &[f64], x: &[f64]) -> f64 {
        let n = v.len().max(1) as f64;
        let s: f64 = v
            .iter()
            .zip(x)
            .map(|(vi, xi)| {
                let sc = self.opts.atol + self.opts.rtol * xi.abs();
                (vi / sc).powi(2)
            })
            .sum();
        (s / n).sqrt()
    }

    /// Initial step size of Hairer, Nørsett & Wanner (II.4), with `k[0] = f(t, x)`.
    fn initial_step(&mut self, sys: &mut impl OdeSystem, t: f64, x: &[f64], span: f64) -> f64 {
        let d0 = self.norm(x, x);
        let d1 = self.norm(&self.k[0], x);
        let mut h0 = if d0 < 1e-5 || d1 < 1e-5 {
            1e-6
        } else {
            0.01 * d0 / d1
        };
        h0 = h0.min(span).min(self.opts.h_max);
        for ((y, xi), k) in self.tmp.iter_mut().zip(x).zip(&self.k[0]) {
            *y = xi + h0 * k;
        }
        sys.rhs(t + h0, &self.tmp, &mut self.k[1]);
        self.rhs_evals += 1;
        let (first, rest) = self.k.split_at_mut(1);
        for (d, k0) in rest[0].iter_mut().zip(&first[0]) {
            *d -= k0;
        }
        let d2 = self.norm(&self.k[1], x) / h0;
        let dm = d1.max(d2);
        let h1 = if dm <= 1e-15 {
            (h0 * 1e-3).max(1e-6)
        } else {
            (0.01 / dm).powf(0.2)
        };
        (100.0 * h0).min(h1)
    }

    /// The preconditions of both drivers: a state of this integrator's
    /// dimension and `t_end ≥ t`.
    fn check_span(&self, x: &[f64], t: f64, t_end: f64) {
        assert_eq!(
            x.len(),
            self.dim(),
            "DormandPrince54: state dimension mismatch"
        );
        assert!(t_end >= t, "DormandPrince54: t_end = {t_end} < t = {t}");
    }

    /// Integrates from `*t` to `t_end` (which it reaches exactly), updating
    /// `*t` and `x` after every accepted step. On error, `*t` and `x` hold the
    /// last accepted state.
    ///
    /// # Panics
    /// If `x.len() != self.dim()` or `t_end < *t`.
    pub fn integrate_to(
        &mut self,
        sys: &mut impl OdeSystem,
        t: &mut f64,
        x: &mut [f64],
        t_end: f64,
    ) -> Result<(), IntegrationError> {
        self.check_span(x, *t, t_end);
        if t_end == *t {
            return Ok(());
        }
        // No output times: exactly the stepping of the dense driver, which
        // then never interpolates.
        self.drive(sys, t, x, t_end, &[], &mut |_, _| {})
    }

    /// Integrates from `*t` to `t_end` in one sweep and reports the state at
    /// each of `out_times` through `on_output(t_out, x(t_out))`, in order,
    /// with exactly the requested times. Steps are chosen by the error
    /// control alone (not shortened at output times; only the last one is
    /// shortened to land on `t_end`), and `k1` of each step is the FSAL
    /// derivative of the previous one, so the whole span costs one fresh
    /// evaluation of `f` (plus one for the automatic first step) plus 6 per
    /// attempted step, instead of one extra evaluation and a shortened step
    /// per output time as with repeated [`integrate_to`](Self::integrate_to).
    ///
    /// The reported state is:
    /// * at an output time equal to the start time `*t`: `x` as given;
    /// * at an output time equal to the end of an accepted step (in
    ///   particular `t_end`): the stored state, after `post_step`, exactly;
    /// * inside a step `[t_n, t_n + h]`: the continuous extension of
    ///   Dormand & Prince (Hairer, Nørsett & Wanner, §II.6, the dense output
    ///   of `dopri5.f`), with `θ = (t_out − t_n)/h`, `θ' = 1 − θ`,
    ///   `Δ = x_{n+1} − x_n`, `b = h k1 − Δ`:
    ///
    ///   ```text
    ///   x(t_n + θh) = x_n + θ(Δ + θ'(b + θ(Δ − h k7 − b + θ' h Σ_j d_j k_j)))
    ///   ```
    ///
    ///   a polynomial of degree 4, accurate to `O(h⁵)` locally (one order
    ///   below the step), equal to `x_n` at `θ = 0` and to `x_{n+1}` at
    ///   `θ = 1` (both to rounding), with slopes `k1` and `k7` there. It is the
    ///   same polynomial as scipy's `RK45._dense_output` (`x_n + h Kᵀ P
    ///   [θ, θ², θ³, θ⁴]`).
    ///
    /// Projection: `sys.post_step` is called after every accepted step as in
    /// [`integrate_to`](Self::integrate_to), and when it returns `true`, `k1`
    /// is re-evaluated at the projected state. Output times strictly inside a
    /// step are read off that step's polynomial, built from the unprojected
    /// `x_{n+1}`: the projection acts on the step ends only, so an
    /// interpolated value may lie outside the set `post_step` projects onto
    /// by at most what the step overshot. (Repeated `integrate_to` projects
    /// at every output time instead, because every output time is a step
    /// end; with an inactive projection the two differ only by the step
    /// placement.)
    ///
    /// `max_steps` bounds the attempted steps since construction (this call's
    /// and the earlier ones'). On error,
    /// every output time up to the last accepted step has been reported, and
    /// `*t` and `x` hold the last accepted state. Allocation-free.
    ///
    /// # Panics
    /// If `x.len() != self.dim()`, `t_end < *t`, or `out_times` is not
    /// non-decreasing inside `[*t, t_end]`.
    pub fn integrate_dense(
        &mut self,
        sys: &mut impl OdeSystem,
        t: &mut f64,
        x: &mut [f64],
        t_end: f64,
        out_times: &[f64],
        mut on_output: impl FnMut(f64, &[f64]),
    ) -> Result<(), IntegrationError> {
        self.check_span(x, *t, t_end);
        let t0 = *t;
        let mut prev = t0;
        for &to in out_times {
            assert!(
                to >= prev && to <= t_end,
                "DormandPrince54::integrate_dense: output time {to} out of order or outside [{t0}, {t_end}]"
            );
            prev = to;
        }
        let at_start = out_times.iter().take_while(|&&to| to == t0).count();
        for &to in &out_times[..at_start] {
            on_output(to, x);
        }
        if t_end == t0 {
            return Ok(());
        }
        self.drive(sys, t, x, t_end, &out_times[at_start..], &mut on_output)
    }

    /// The stepping loop shared by [`integrate_to`](Self::integrate_to)
    /// (no output times) and [`integrate_dense`](Self::integrate_dense):
    /// `out_times` are all in `(*t, t_end]`, non-decreasing.
    fn drive(
        &mut self,
        sys: &mut impl OdeSystem,
        t: &mut f64,
        x: &mut [f64],
        t_end: f64,
        out_times: &[f64],
        on_output: &mut impl FnMut(f64, &[f64]),
    ) -> Result<(), IntegrationError> {
        if x.iter().any(|v| !v.is_finite()) {
            return Err(IntegrationError::NonFinite { t: *t });
        }
        sys.rhs(*t, x, &mut self.k[0]);
        self.rhs_evals += 1;
        if self.k[0].iter().any(|v| !v.is_finite()) {
            return Err(IntegrationError::NonFinite { t: *t });
        }
        let mut h = match self.h {
            Some(h) => h,
            None => self.initial_step(sys, *t, x, t_end - *t),
        };
        h = h.clamp(self.opts.h_min, self.opts.h_max);
        let mut just_rejected = false;
        let mut next_out = 0usize;
        while *t < t_end {
            // The budget counts the attempts of every call since construction.
            if self.accepted + self.rejected >= self.opts.max_steps {
                self.h = Some(h);
                return Err(IntegrationError::TooManySteps { t: *t });
            }
            let remaining = t_end - *t;
            // Shorten the last step to land exactly on t_end (also when it would
            // overshoot by a hair, to avoid a useless sliver step afterwards).
            let clipped = h >= remaining * (1.0 - 1e-12);
            let h_try = if clipped { remaining } else { h };
            if *t + h_try == *t {
                return Err(IntegrationError::StepTooSmall { t: *t, h: h_try });
            }
            self.stages(sys, *t, x, h_try);
            let t_new = if clipped { t_end } else { *t + h_try };
            let finite = self.x_new.iter().all(|v| v.is_finite());
            let err = if finite {
                self.error_norm(x, h_try)
            } else {
                f64::NAN
            };
            if err.is_finite() && err <= 1.0 {
                // Accept.
                self.accepted += 1;
                // Output times inside the step: the continuous extension, built
                // (once per step, only if needed) from x (still x_n), x_new
                // and the stages, before the projection touches the state.
                if next_out < out_times.len() && out_times[next_out] < t_new {
                    self.dense.coefficients(&self.k, x, &self.x_new, h_try);
                    while next_out < out_times.len() && out_times[next_out] < t_new {
                        let to = out_times[next_out];
                        on_output(to, self.dense.eval(x, (to - *t) / h_try));
                        next_out += 1;
                    }
                }
                x.copy_from_slice(&self.x_new);
                *t = t_new;
                // FSAL: k7 = f(t_new, x_new) becomes k1.
                self.k.swap(0, 6);
                if sys.post_step(*t, x) {
                    sys.rhs(*t, x, &mut self.k[0]);
                    self.rhs_evals += 1;
                }
                // Output times at the step end: the stored (projected) state.
                while next_out < out_times.len() && out_times[next_out] <= t_new {
                    on_output(out_times[next_out], x);
                    next_out += 1;
                }
                let err_c = err.max(1e-4);
                let mut fac = 0.9 * err_c.powf(-0.17) * self.err_prev.powf(0.04);
                fac = fac.clamp(0.2, 5.0);
                if just_rejected {
                    fac = fac.min(1.0);
                }
                self.err_prev = err_c;
                let h_new = h_try * fac;
                h = if clipped { h_new.max(h) } else { h_new };
                h = h.clamp(self.opts.h_min, self.opts.h_max);
                just_rejected = false;
            } else {
                self.rejected += 1;
                if h_try <= self.opts.h_min * (1.0 + 1e-12) {
                    self.h = Some(h);
                    return Err(if !err.is_finite() {
                        IntegrationError::NonFinite { t: *t }
                    } else {
                        IntegrationError::StepTooSmall { t: *t, h: h_try }
                    });
                }
                let fac = if err.is_finite() {
                    (0.9 * err.powf(-0.2)).clamp(0.2, 1.0)
                } else {
                    0.2
                };
                h = (h_try * fac).max(self.opts.h_min);
                just_rejected = true;
            }
        }
        self.h = Some(h);
        Ok(())
    }

    /// Computes stages k2…k7 and the fifth-order solution into `x_new`.
    pub(super) fn stages(&mut self, sys: &mut impl OdeSystem, t: f64, x: &[f64], h: f64) {
        let n = x.len();
        let [k1, k2, k3, k4, k5, k6, k7] = &mut self.k;
        // Re-sliced to n so that the loops below carry no bounds checks.
        let (k1, k2, k3, k4, k5, k6, k7) = (
            &mut k1[..n],
            &mut k2[..n],
            &mut k3[..n],
            &mut k4[..n],
            &mut k5[..n],
            &mut k6[..n],
            &mut k7[..n],
        );
        let tmp = &mut self.tmp[..n];
        let x_new = &mut self.x_new[..n];
        for i in 0..n {
            tmp[i] = x[i] + h * A21 * k1[i];
        }
        sys.rhs(t + C2 * h, tmp, k2);
        for i in 0..n {
            tmp[i] = x[i] + h * (A31 * k1[i] + A32 * k2[i]);
        }
        sys.rhs(t + C3 * h, tmp, k3);
        for i in 0..n {
            tmp[i] = x[i] + h * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i]);
        }
        sys.rhs(t + C4 * h, tmp, k4);
        for i in 0..n {
            tmp[i] = x[i] + h * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i]);
        }
        sys.rhs(t + C5 * h, tmp, k5);
        for i in 0..n {
            tmp[i] =
                x[i] + h * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i]);
        }
        sys.rhs(t + h, tmp, k6);
        for i in 0..n {
            x_new[i] = x[i] + h * (B1 * k1[i] + B3 * k3[i] + B4 * k4[i] + B5 * k5[i] + B6 * k6[i]);
        }
        sys.rhs(t + h, x_new, k7);
        self.rhs_evals += 6;
    }

    /// RMS error norm of `ê = h Σ e_j k_j`, scaled by `atol + rtol·max(|x|, |x̃|)`.
    fn error_norm(&self, x: &[f64], h: f64) -> f64 {
        let [k1, _, k3, k4, k5, k6, k7] = &self.k;
        let n = x.len();
        if n == 0 {
            return 0.0;
        }
        let mut s = 0.0;
        for i in 0..n {
            let e =
                h * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
            let sc = self.opts.atol + self.opts.rtol * x[i].abs().max(self.x_new[i].abs());
            s += (e / sc).powi(2);
        }
        (s / n as f64).sqrt()
    }
}
