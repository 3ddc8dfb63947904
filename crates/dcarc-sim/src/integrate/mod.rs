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

use crate::error::FieldError;
use std::fmt;

/// A system of ordinary differential equations `ẋ = f(t, x)`.
pub trait OdeSystem {
    /// Writes `f(t, x)` into `dx` (`dx.len() == x.len()`).
    fn rhs(&mut self, t: f64, x: &[f64], dx: &mut [f64]);
    /// Called after every accepted step; may project the state (e.g. clamp a parameter estimate into its box). Return true if it changed x.
    fn post_step(&mut self, _t: f64, _x: &mut [f64]) -> bool {
        false
    }
}

// ---------------------------------------------------------------------------
// RK4
// ---------------------------------------------------------------------------

/// Classical Runge–Kutta method of order 4 with a fixed step `h`:
///
/// ```text
/// k1 = f(t, x)
/// k2 = f(t + h/2, x + h/2 k1)
/// k3 = f(t + h/2, x + h/2 k2)
/// k4 = f(t + h,   x + h k3)
/// x ← x + h/6 (k1 + 2 k2 + 2 k3 + k4)
/// ```
///
/// Exactly 4 evaluations of `f` per step; the local error is `O(h⁵)`, the
/// global error `O(h⁴)`.
#[derive(Debug, Clone)]
pub struct Rk4 {
    k1: Vec<f64>,
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    tmp: Vec<f64>,
    rhs_evals: u64,
}

impl Rk4 {
    /// Allocates the work space for states of dimension `dim`.
    pub fn new(dim: usize) -> Self {
        Self {
            k1: vec![0.0; dim],
            k2: vec![0.0; dim],
            k3: vec![0.0; dim],
            k4: vec![0.0; dim],
            tmp: vec![0.0; dim],
            rhs_evals: 0,
        }
    }

    /// State dimension this integrator was built for.
    pub fn dim(&self) -> usize {
        self.tmp.len()
    }

    /// Number of evaluations of `f` since construction (4 per [`step`](Self::step)).
    pub fn rhs_evals(&self) -> u64 {
        self.rhs_evals
    }

    /// Advances `x` from `t` to `t + h` by one RK4 step, then calls
    /// `sys.post_step(t + h, x)`.
    ///
    /// # Panics
    /// If `x.len() != self.dim()`.
    pub fn step(&mut self, sys: &mut impl OdeSystem, t: f64, x: &mut [f64], h: f64) {
        assert_eq!(x.len(), self.dim(), "Rk4::step: state dimension mismatch");
        let half = 0.5 * h;
        sys.rhs(t, x, &mut self.k1);
        for ((y, xi), k) in self.tmp.iter_mut().zip(x.iter()).zip(&self.k1) {
            *y = xi + half * k;
        }
        sys.rhs(t + half, &self.tmp, &mut self.k2);
        for ((y, xi), k) in self.tmp.iter_mut().zip(x.iter()).zip(&self.k2) {
            *y = xi + half * k;
        }
        sys.rhs(t + half, &self.tmp, &mut self.k3);
        for ((y, xi), k) in self.tmp.iter_mut().zip(x.iter()).zip(&self.k3) {
            *y = xi + h * k;
        }
        sys.rhs(t + h, &self.tmp, &mut self.k4);
        self.rhs_evals += 4;
        let sixth = h / 6.0;
        for (i, xi) in x.iter_mut().enumerate() {
            *xi += sixth * (self.k1[i] + 2.0 * self.k2[i] + 2.0 * self.k3[i] + self.k4[i]);
        }
        sys.post_step(t + h, x);
    }

    /// Advances from `*t` to `t_end` in `n = max(1, ⌈(t_end − t)/h_max⌉)`
    /// equal steps (so `t_end` is hit exactly) and sets `*t = t_end`.
    /// Does nothing if `t_end == *t`. The ceiling forgives a relative
    /// rounding excess of `1e-9` in the ratio, so that a span of
    /// `10 · h_max` up to rounding (e.g. `0.001 / 0.0001 = 10.000000000000002`)
    /// takes exactly 10 steps: the step counts computed up front
    /// (`simulation.max_steps`) are exact.
    ///
    /// # Panics
    /// If `x.len() != self.dim()` or `h_max` is not positive.
    pub fn integrate_to(
        &mut self,
        sys: &mut impl OdeSystem,
        t: &mut f64,
        x: &mut [f64],
        t_end: f64,
        h_max: f64,
    ) {
        assert!(h_max > 0.0, "Rk4::integrate_to: h_max must be > 0");
        let span = t_end - *t;
        if span == 0.0 {
            return;
        }
        let ratio = span.abs() / h_max;
        let n = ((ratio - 1e-9 * ratio).ceil() as u64).max(1);
        let h = span / n as f64;
        let t0 = *t;
        for i in 0..n {
            self.step(sys, t0 + i as f64 * h, x, h);
        }
        *t = t_end;
    }
}

// ---------------------------------------------------------------------------
// Dormand–Prince 5(4)
// ---------------------------------------------------------------------------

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

// Butcher tableau of Dormand & Prince (1980), as in Hairer, Nørsett & Wanner, Table II.5.2.
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
// Fifth-order weights (= a7j, FSAL).
const B1: f64 = 35.0 / 384.0;
const B3: f64 = 500.0 / 1113.0;
const B4: f64 = 125.0 / 192.0;
const B5: f64 = -2187.0 / 6784.0;
const B6: f64 = 11.0 / 84.0;
// e_j = b_j − b*_j (difference to the embedded fourth-order weights).
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
// Dense output of Dormand & Prince (Hairer, Nørsett & Wanner, §II.6; CONTD5 of
// Hairer's dopri5.f): the coefficients d_j of the θ⁴ term of the quartic
// continuous extension. They are the last column of the matrix P of scipy's
// RK45 (`_dense_output`), whose other columns the form below builds from
// x_old, x_new, k1 and k7.
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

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
    k: [Vec<f64>; 7],
    x_new: Vec<f64>,
    tmp: Vec<f64>,
    /// Coefficients `r_1 … r_4` of the continuous extension of the last
    /// accepted step (`r_0` is the state at the start of the step).
    dense: [Vec<f64>; 4],
    /// The interpolated state handed to the output callback.
    x_dense: Vec<f64>,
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
            dense: std::array::from_fn(|_| vec![0.0; dim]),
            x_dense: vec![0.0; dim],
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
                    self.dense_coefficients(x, h_try);
                    while next_out < out_times.len() && out_times[next_out] < t_new {
                        let to = out_times[next_out];
                        self.dense_eval(x, (to - *t) / h_try);
                        on_output(to, &self.x_dense);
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

    /// Coefficients of the continuous extension of the step `x → x_new` of
    /// size `h` just computed by [`stages`](Self::stages) (k1…k7 in place):
    /// `r_1 = Δ`, `r_2 = h k1 − Δ`, `r_3 = Δ − h k7 − r_2`,
    /// `r_4 = h Σ_j d_j k_j` (Hairer, Nørsett & Wanner, §II.6; `dopri5.f`).
    fn dense_coefficients(&mut self, x: &[f64], h: f64) {
        let [k1, _, k3, k4, k5, k6, k7] = &self.k;
        let [r1, r2, r3, r4] = &mut self.dense;
        for i in 0..x.len() {
            let diff = self.x_new[i] - x[i];
            let bspl = h * k1[i] - diff;
            r1[i] = diff;
            r2[i] = bspl;
            r3[i] = diff - h * k7[i] - bspl;
            r4[i] =
                h * (D1 * k1[i] + D3 * k3[i] + D4 * k4[i] + D5 * k5[i] + D6 * k6[i] + D7 * k7[i]);
        }
    }

    /// `x_dense = x_n + θ(r_1 + θ'(r_2 + θ(r_3 + θ' r_4)))`, `θ' = 1 − θ`,
    /// with `x = x_n` and the coefficients of [`dense_coefficients`](Self::dense_coefficients).
    fn dense_eval(&mut self, x: &[f64], theta: f64) {
        let theta1 = 1.0 - theta;
        let [r1, r2, r3, r4] = &self.dense;
        for i in 0..x.len() {
            self.x_dense[i] =
                x[i] + theta * (r1[i] + theta1 * (r2[i] + theta * (r3[i] + theta1 * r4[i])));
        }
    }

    /// Computes stages k2…k7 and the fifth-order solution into `x_new`.
    fn stages(&mut self, sys: &mut impl OdeSystem, t: f64, x: &[f64], h: f64) {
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

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// `ẋ = x²`: from x(0) = 1 it blows up at t = 1.
    struct Blowup;
    impl OdeSystem for Blowup {
        fn rhs(&mut self, _t: f64, x: &[f64], dx: &mut [f64]) {
            dx[0] = x[0] * x[0];
        }
    }

    /// ẋ = −x + sin t; exact x(t) = (x0 + 1/2) e^{−t} + (sin t − cos t)/2.
    struct Forced;
    impl OdeSystem for Forced {
        fn rhs(&mut self, t: f64, x: &[f64], dx: &mut [f64]) {
            dx[0] = -x[0] + t.sin();
        }
    }
    fn forced_exact(x0: f64, t: f64) -> f64 {
        (x0 + 0.5) * (-t).exp() + 0.5 * (t.sin() - t.cos())
    }

    struct Growth;
    impl OdeSystem for Growth {
        fn rhs(&mut self, _t: f64, x: &[f64], dx: &mut [f64]) {
            dx.copy_from_slice(x);
        }
    }

    /// ẍ = −ω² x as a first-order system.
    struct Oscillator {
        omega: f64,
    }
    impl OdeSystem for Oscillator {
        fn rhs(&mut self, _t: f64, x: &[f64], dx: &mut [f64]) {
            dx[0] = x[1];
            dx[1] = -self.omega * self.omega * x[0];
        }
    }

    struct Decay {
        lambda: f64,
    }
    impl OdeSystem for Decay {
        fn rhs(&mut self, _t: f64, x: &[f64], dx: &mut [f64]) {
            dx[0] = -self.lambda * x[0];
        }
    }

    /// ẋ = 1 with x clamped into [−∞, 0.5] after each step.
    struct Clamped {
        clamps: u32,
    }
    impl OdeSystem for Clamped {
        fn rhs(&mut self, _t: f64, _x: &[f64], dx: &mut [f64]) {
            dx[0] = 1.0;
            dx[1] = 2.0;
        }
        fn post_step(&mut self, _t: f64, x: &mut [f64]) -> bool {
            if x[0] > 0.5 {
                x[0] = 0.5;
                self.clamps += 1;
                true
            } else {
                false
            }
        }
    }

    #[test]
    fn rk4_single_step_by_hand() {
        // ẋ = x, x0 = 1, h = 0.1: x1 = 1 + h + h²/2 + h³/6 + h⁴/24 = 1.105170833333…
        let mut rk = Rk4::new(1);
        let mut x = [1.0];
        let h = 0.1;
        rk.step(&mut Growth, 0.0, &mut x, h);
        let expect = 1.0 + h + h * h / 2.0 + h.powi(3) / 6.0 + h.powi(4) / 24.0;
        assert_relative_eq!(x[0], expect, epsilon = 1e-15);
        assert_relative_eq!(x[0], 1.105_170_833_333_333_3, epsilon = 1e-15);
        assert_eq!(rk.rhs_evals(), 4);
    }

    #[test]
    fn rk4_counts_four_evaluations_per_step() {
        let mut rk = Rk4::new(1);
        let mut x = [0.0];
        for i in 0..25 {
            rk.step(&mut Forced, i as f64 * 0.01, &mut x, 0.01);
        }
        assert_eq!(rk.rhs_evals(), 100);
        let mut t = 0.0;
        rk.integrate_to(&mut Forced, &mut t, &mut x, 1.0, 0.3);
        assert_eq!(t, 1.0);
        assert_eq!(rk.rhs_evals(), 100 + 4 * 4);
    }

    #[test]
    fn rk4_is_fourth_order() {
        // (t_end = 2 is a bad choice: the leading error coefficient nearly vanishes there.)
        let t_end = 3.0;
        let err = |n: u32| {
            let mut rk = Rk4::new(1);
            let mut x = [1.0];
            let h = t_end / n as f64;
            for i in 0..n {
                rk.step(&mut Forced, i as f64 * h, &mut x, h);
            }
            (x[0] - forced_exact(1.0, t_end)).abs()
        };
        let (e1, e2, e3) = (err(20), err(40), err(80));
        let (r1, r2) = (e1 / e2, e2 / e3);
        assert!((14.0..18.0).contains(&r1), "ratio {r1}");
        assert!((14.0..18.0).contains(&r2), "ratio {r2}");
    }

    #[test]
    fn dp54_harmonic_oscillator_meets_tolerance() {
        for &tol in &[1e-5, 1e-8] {
            let opts = DpOptions {
                rtol: tol,
                atol: tol,
                ..Default::default()
            };
            let mut dp = DormandPrince54::new(2, opts).unwrap();
            let mut sys = Oscillator { omega: 2.0 };
            let mut t = 0.0;
            let mut x = [1.0, 0.0];
            // Many calls, like a logger sampling every 0.1 s.
            for i in 1..=100 {
                dp.integrate_to(&mut sys, &mut t, &mut x, i as f64 * 0.1)
                    .unwrap();
                assert_eq!(t, i as f64 * 0.1);
            }
            let err = (x[0] - (2.0 * t).cos())
                .abs()
                .max((x[1] + 2.0 * (2.0 * t).sin()).abs());
            // Global error over ~3 periods; allow 10 × tol.
            assert!(err < 10.0 * tol, "tol {tol}: err {err}");
            assert!(dp.accepted() > 0);
        }
    }

    #[test]
    fn dp54_exponential_decay_long_horizon() {
        let tol = 1e-8;
        // Pure relative control: x spans 11 decades.
        let opts = DpOptions {
            rtol: tol,
            atol: 0.0,
            ..Default::default()
        };
        let mut dp = DormandPrince54::new(1, opts).unwrap();
        let mut sys = Decay { lambda: 0.5 };
        let mut t = 0.0;
        let mut x = [1.0];
        dp.integrate_to(&mut sys, &mut t, &mut x, 50.0).unwrap();
        assert_eq!(t, 50.0);
        let exact = (-25.0f64).exp();
        let rel = (x[0] - exact).abs() / exact;
        assert!(rel < 10.0 * tol, "relative error {rel}");
        // Stiffer decay, absolute tolerance dominates.
        let opts = DpOptions {
            rtol: 1e-7,
            atol: 1e-7,
            ..Default::default()
        };
        let mut dp = DormandPrince54::new(1, opts).unwrap();
        let mut sys = Decay { lambda: 3.0 };
        let (mut t, mut x) = (0.0, [2.0]);
        dp.integrate_to(&mut sys, &mut t, &mut x, 200.0).unwrap();
        assert!(x[0].abs() < 1e-6, "{}", x[0]);
    }

    #[test]
    fn dp54_statistics_are_consistent() {
        let mut dp = DormandPrince54::new(2, DpOptions::default()).unwrap();
        let mut sys = Oscillator { omega: 1.0 };
        let (mut t, mut x) = (0.0, [1.0, 0.0]);
        dp.integrate_to(&mut sys, &mut t, &mut x, 10.0).unwrap();
        // 1 fresh k1 + 1 for the initial step heuristic + 6 per attempted step.
        assert_eq!(dp.rhs_evals(), 2 + 6 * (dp.accepted() + dp.rejected()));
        let evals = dp.rhs_evals();
        let attempts = dp.accepted() + dp.rejected();
        dp.integrate_to(&mut sys, &mut t, &mut x, 20.0).unwrap();
        assert_eq!(
            dp.rhs_evals() - evals,
            1 + 6 * (dp.accepted() + dp.rejected() - attempts)
        );
    }

    #[test]
    fn post_step_clamping_is_respected() {
        let mut sys = Clamped { clamps: 0 };
        let mut dp = DormandPrince54::new(2, DpOptions::default()).unwrap();
        let (mut t, mut x) = (0.0, [0.0, 0.0]);
        dp.integrate_to(&mut sys, &mut t, &mut x, 3.0).unwrap();
        assert_eq!(x[0], 0.5);
        assert_relative_eq!(x[1], 6.0, epsilon = 1e-9);
        assert!(sys.clamps > 0);

        let mut sys = Clamped { clamps: 0 };
        let mut rk = Rk4::new(2);
        let mut x = [0.0, 0.0];
        for i in 0..30 {
            rk.step(&mut sys, i as f64 * 0.1, &mut x, 0.1);
            assert!(x[0] <= 0.5);
        }
        assert_eq!(x[0], 0.5);
        assert!(sys.clamps > 0);
    }

    #[test]
    fn dp54_errors() {
        // ẋ = x², x(0) = 1 blows up at t = 1.
        let mut dp = DormandPrince54::new(1, DpOptions::default()).unwrap();
        let (mut t, mut x) = (0.0, [1.0]);
        let e = dp
            .integrate_to(&mut Blowup, &mut t, &mut x, 2.0)
            .unwrap_err();
        assert!(matches!(
            e,
            IntegrationError::StepTooSmall { .. } | IntegrationError::NonFinite { .. }
        ));
        assert!(t < 1.01 && t > 0.99, "{t}");
        assert!(!e.to_string().is_empty());

        let opts = DpOptions {
            max_steps: 3,
            h_max: 0.01,
            ..Default::default()
        };
        let mut dp = DormandPrince54::new(1, opts).unwrap();
        let (mut t, mut x) = (0.0, [1.0]);
        let e = dp
            .integrate_to(&mut Decay { lambda: 1.0 }, &mut t, &mut x, 1.0)
            .unwrap_err();
        assert!(matches!(e, IntegrationError::TooManySteps { .. }));

        let mut dp = DormandPrince54::new(1, DpOptions::default()).unwrap();
        let (mut t, mut x) = (0.0, [f64::NAN]);
        let e = dp
            .integrate_to(&mut Decay { lambda: 1.0 }, &mut t, &mut x, 1.0)
            .unwrap_err();
        assert_eq!(e, IntegrationError::NonFinite { t: 0.0 });
    }

    /// Uniform output grid `[t0, t0 + dt, …, t_end]` with the last entry exactly `t_end`.
    fn grid(t_end: f64, n: usize) -> Vec<f64> {
        (0..=n)
            .map(|j| {
                if j == n {
                    t_end
                } else {
                    j as f64 * t_end / n as f64
                }
            })
            .collect()
    }

    /// One Dormand–Prince step by hand (k1, stages, dense coefficients).
    fn one_step(dp: &mut DormandPrince54, sys: &mut impl OdeSystem, t: f64, x: &[f64], h: f64) {
        sys.rhs(t, x, &mut dp.k[0]);
        dp.stages(sys, t, x, h);
        dp.dense_coefficients(x, h);
    }

    #[test]
    fn dense_interpolant_hits_both_step_endpoints() {
        let mut dp = DormandPrince54::new(2, DpOptions::default()).unwrap();
        let mut sys = Oscillator { omega: 2.0 };
        let (t, x, h) = (0.3, [0.7, -1.1], 0.25);
        one_step(&mut dp, &mut sys, t, &x, h);
        dp.dense_eval(&x, 0.0);
        assert_eq!(dp.x_dense, x);
        dp.dense_eval(&x, 1.0);
        for i in 0..2 {
            // x_n + (x_{n+1} − x_n): one rounding away from x_{n+1}.
            assert_relative_eq!(
                dp.x_dense[i],
                dp.x_new[i],
                max_relative = 4.0 * f64::EPSILON
            );
        }
        // Slopes k1 at θ = 0 and k7 at θ = 1 (central differences in θ).
        let d = 1e-6;
        for (theta, k) in [(0.0, 0), (1.0, 6)] {
            dp.dense_eval(&x, theta + d);
            let plus = dp.x_dense.clone();
            dp.dense_eval(&x, theta - d);
            for i in 0..2 {
                let slope = (plus[i] - dp.x_dense[i]) / (2.0 * d * h);
                assert_relative_eq!(slope, dp.k[k][i], max_relative = 1e-8);
            }
        }
    }

    #[test]
    fn dense_interpolant_is_scipys_p_matrix_polynomial() {
        // scipy.integrate._ivp.rk.RK45.P: x(t_n + θh) = x_n + h Kᵀ P [θ, θ², θ³, θ⁴].
        const P: [[f64; 4]; 7] = [
            [
                1.0,
                -8048581381.0 / 2820520608.0,
                8663915743.0 / 2820520608.0,
                -12715105075.0 / 11282082432.0,
            ],
            [0.0; 4],
            [
                0.0,
                131558114200.0 / 32700410799.0,
                -68118460800.0 / 10900136933.0,
                87487479700.0 / 32700410799.0,
            ],
            [
                0.0,
                -1754552775.0 / 470086768.0,
                14199869525.0 / 1410260304.0,
                -10690763975.0 / 1880347072.0,
            ],
            [
                0.0,
                127303824393.0 / 49829197408.0,
                -318862633887.0 / 49829197408.0,
                701980252875.0 / 199316789632.0,
            ],
            [
                0.0,
                -282668133.0 / 205662961.0,
                2019193451.0 / 616988883.0,
                -1453857185.0 / 822651844.0,
            ],
            [
                0.0,
                40617522.0 / 29380423.0,
                -110615467.0 / 29380423.0,
                69997945.0 / 29380423.0,
            ],
        ];
        let mut dp = DormandPrince54::new(1, DpOptions::default()).unwrap();
        let (t, x, h) = (0.2, [0.4], 0.3);
        one_step(&mut dp, &mut Forced, t, &x, h);
        for j in 0..=10 {
            let theta = j as f64 / 10.0;
            let pw = [theta, theta.powi(2), theta.powi(3), theta.powi(4)];
            let mut q = 0.0;
            for (s, row) in P.iter().enumerate() {
                let c: f64 = row.iter().zip(&pw).map(|(p, w)| p * w).sum();
                q += dp.k[s][0] * c;
            }
            dp.dense_eval(&x, theta);
            assert_relative_eq!(dp.x_dense[0], x[0] + h * q, epsilon = 1e-14);
        }
    }

    /// A system that records, in `post_step`, the worst error of the
    /// accepted steps against the exact solution.
    struct StepError<S> {
        sys: S,
        exact: fn(f64, &[f64]) -> f64,
        worst: f64,
    }
    impl<S: OdeSystem> OdeSystem for StepError<S> {
        fn rhs(&mut self, t: f64, x: &[f64], dx: &mut [f64]) {
            self.sys.rhs(t, x, dx)
        }
        fn post_step(&mut self, t: f64, x: &mut [f64]) -> bool {
            self.worst = self.worst.max((self.exact)(t, x));
            false
        }
    }

    #[test]
    fn dense_output_meets_tolerance_like_the_steps() {
        // Harmonic oscillator ω = 2, ~3 periods: 1001 output times plus irregular ones.
        fn osc_err(t: f64, x: &[f64]) -> f64 {
            (x[0] - (2.0 * t).cos())
                .abs()
                .max((x[1] + 2.0 * (2.0 * t).sin()).abs())
        }
        let mut times = grid(10.0, 1000);
        times.extend([0.0123, 3.3333, 7.777, 9.999_999]);
        times.sort_by(f64::total_cmp);
        for &tol in &[1e-5, 1e-6, 1e-8] {
            let opts = DpOptions {
                rtol: tol,
                atol: tol,
                ..Default::default()
            };
            let mut dp = DormandPrince54::new(2, opts).unwrap();
            let mut sys = StepError {
                sys: Oscillator { omega: 2.0 },
                exact: osc_err,
                worst: 0.0,
            };
            let (mut t, mut x) = (0.0, [1.0, 0.0]);
            let mut worst = 0.0f64;
            let mut n = 0;
            dp.integrate_dense(&mut sys, &mut t, &mut x, 10.0, &times, |to, xo| {
                worst = worst.max(osc_err(to, xo));
                n += 1;
            })
            .unwrap();
            assert_eq!((n, t), (times.len(), 10.0));
            // The interpolated values are as accurate as the steps themselves
            // (the interpolant adds a local O(h⁵) error of the order of tol to
            // the global error the steps carry) ...
            assert!(
                worst <= sys.worst + tol,
                "tol {tol}: interpolated {worst:e}, steps {:e}",
                sys.worst
            );
            // ... and the steps meet the tolerance: global error over ~3
            // periods of unshortened steps within 20 × tol.
            assert!(sys.worst < 20.0 * tol, "tol {tol}: steps {:e}", sys.worst);
            // Far fewer steps than output times: most outputs were interpolated.
            assert!(dp.accepted() < times.len() as u64 / 2, "{}", dp.accepted());
        }
        // Exponential decay over 11 decades, pure relative control.
        fn decay_err(t: f64, x: &[f64]) -> f64 {
            let exact = (-0.5 * t).exp();
            (x[0] - exact).abs() / exact
        }
        let tol = 1e-8;
        let opts = DpOptions {
            rtol: tol,
            atol: 0.0,
            ..Default::default()
        };
        let mut dp = DormandPrince54::new(1, opts).unwrap();
        let mut sys = StepError {
            sys: Decay { lambda: 0.5 },
            exact: decay_err,
            worst: 0.0,
        };
        let times = grid(50.0, 997);
        let (mut t, mut x) = (0.0, [1.0]);
        let mut worst = 0.0f64;
        dp.integrate_dense(&mut sys, &mut t, &mut x, 50.0, &times, |to, xo| {
            worst = worst.max(decay_err(to, xo));
        })
        .unwrap();
        assert!(
            worst <= sys.worst + tol,
            "interpolated {worst:e}, steps {:e}",
            sys.worst
        );
        assert!(sys.worst < 10.0 * tol, "steps {:e}", sys.worst);
    }

    #[test]
    fn dense_output_needs_fewer_rhs_evaluations_than_integrate_to() {
        let times = grid(10.0, 1000);
        let mut sys = Oscillator { omega: 2.0 };
        let mut dp = DormandPrince54::new(2, DpOptions::default()).unwrap();
        let (mut t, mut x) = (0.0, [1.0, 0.0]);
        let mut dense = Vec::new();
        dp.integrate_dense(&mut sys, &mut t, &mut x, 10.0, &times, |_, xo| {
            dense.push(xo[0])
        })
        .unwrap();
        // 1 fresh k1 + 1 for the first-step heuristic + 6 per attempted step.
        assert_eq!(dp.rhs_evals(), 2 + 6 * (dp.accepted() + dp.rejected()));
        let mut stop = DormandPrince54::new(2, DpOptions::default()).unwrap();
        let (mut t, mut x) = (0.0, [1.0, 0.0]);
        let mut stopped = vec![x[0]];
        for &tj in &times[1..] {
            stop.integrate_to(&mut sys, &mut t, &mut x, tj).unwrap();
            stopped.push(x[0]);
        }
        assert!(
            2 * dp.rhs_evals() < stop.rhs_evals(),
            "dense {} vs stopping {}",
            dp.rhs_evals(),
            stop.rhs_evals()
        );
        // Both are within the tolerance of the exact solution, hence of each other.
        for (a, b) in dense.iter().zip(&stopped) {
            assert!((a - b).abs() < 1e-4, "{a} vs {b}");
        }
    }

    #[test]
    fn dense_output_reports_exactly_the_requested_times_in_order() {
        let times = [0.0, 0.0, 1e-9, 0.1, 0.1, 0.25, 1.0 / 3.0, 2.0, 2.5, 2.5];
        let mut dp = DormandPrince54::new(1, DpOptions::default()).unwrap();
        let (mut t, mut x) = (0.0, [0.3]);
        let mut seen: Vec<(f64, f64)> = Vec::new();
        dp.integrate_dense(&mut Forced, &mut t, &mut x, 2.5, &times, |to, xo| {
            seen.push((to, xo[0]))
        })
        .unwrap();
        let got: Vec<f64> = seen.iter().map(|s| s.0).collect();
        assert_eq!(got, times);
        // The start time reports the initial state, t_end the stored final state.
        assert_eq!(seen[0].1, 0.3);
        assert_eq!(seen[1].1, 0.3);
        assert_eq!((t, seen[8].1, seen[9].1), (2.5, x[0], x[0]));
        for &(to, xo) in &seen {
            assert!((xo - forced_exact(0.3, to)).abs() < 1e-6, "t {to}");
        }
        // A zero-length span reports its (start = end) output times and does nothing.
        let (evals, x_end) = (dp.rhs_evals(), x[0]);
        let mut n = 0;
        dp.integrate_dense(&mut Forced, &mut t, &mut x, 2.5, &[2.5, 2.5], |to, xo| {
            assert_eq!((to, xo[0]), (2.5, x_end));
            n += 1;
        })
        .unwrap();
        assert_eq!((n, dp.rhs_evals()), (2, evals));
        // No output times at all: just the integration.
        dp.integrate_dense(&mut Forced, &mut t, &mut x, 3.0, &[], |_, _| unreachable!())
            .unwrap();
        assert_eq!(t, 3.0);
    }

    #[test]
    #[should_panic(expected = "out of order")]
    fn dense_output_refuses_unsorted_times() {
        let mut dp = DormandPrince54::new(1, DpOptions::default()).unwrap();
        let (mut t, mut x) = (0.0, [0.3]);
        let _ = dp.integrate_dense(&mut Forced, &mut t, &mut x, 1.0, &[0.5, 0.2], |_, _| {});
    }

    #[test]
    fn dense_output_respects_post_step() {
        // ẋ_0 = 1 clamped at 0.5, ẋ_1 = 2: the clamp fires at the first step end past 0.5.
        let mut sys = Clamped { clamps: 0 };
        let mut dp = DormandPrince54::new(2, DpOptions::default()).unwrap();
        let times = grid(3.0, 300);
        let (mut t, mut x) = (0.0, [0.0, 0.0]);
        let mut seen = Vec::new();
        dp.integrate_dense(&mut sys, &mut t, &mut x, 3.0, &times, |to, xo| {
            seen.push((to, xo[0], xo[1]))
        })
        .unwrap();
        assert_eq!(seen.len(), times.len());
        assert!(sys.clamps > 0);
        // Every clamp re-evaluates k1.
        assert_eq!(
            dp.rhs_evals(),
            2 + 6 * (dp.accepted() + dp.rejected()) + u64::from(sys.clamps)
        );
        assert_eq!(x[0], 0.5);
        let last = seen.last().unwrap();
        assert_eq!((last.0, last.1), (3.0, 0.5));
        for &(to, x0, x1) in &seen {
            assert_relative_eq!(x1, 2.0 * to, epsilon = 1e-9);
            // Below the clamp the interpolant is exact; past it, the interior
            // values follow the step's unclamped polynomial (documented), at
            // most one step above the box.
            if to <= 0.5 {
                assert_relative_eq!(x0, to, epsilon = 1e-9);
            } else {
                assert!((0.5..=0.5 + to).contains(&x0), "t {to}: {x0}");
            }
        }
    }

    #[test]
    fn dense_output_errors_are_returned() {
        // ẋ = x², x(0) = 1 blows up at t = 1; outputs before it are reported.
        let mut dp = DormandPrince54::new(1, DpOptions::default()).unwrap();
        let (mut t, mut x) = (0.0, [1.0]);
        let times = grid(2.0, 200);
        let mut last = 0.0;
        let e = dp
            .integrate_dense(&mut Blowup, &mut t, &mut x, 2.0, &times, |to, xo| {
                if to < 0.9 {
                    assert_relative_eq!(xo[0], 1.0 / (1.0 - to), max_relative = 1e-4);
                }
                last = to;
            })
            .unwrap_err();
        assert!(matches!(
            e,
            IntegrationError::StepTooSmall { .. } | IntegrationError::NonFinite { .. }
        ));
        assert!(t < 1.01 && t > 0.99, "{t}");
        assert!(last > 0.95 && last <= t, "{last}");

        let opts = DpOptions {
            max_steps: 3,
            h_max: 0.01,
            ..Default::default()
        };
        let mut dp = DormandPrince54::new(1, opts).unwrap();
        let (mut t, mut x) = (0.0, [1.0]);
        let mut n = 0;
        let e = dp
            .integrate_dense(
                &mut Decay { lambda: 1.0 },
                &mut t,
                &mut x,
                1.0,
                &times[..101],
                |_, _| n += 1,
            )
            .unwrap_err();
        assert!(matches!(e, IntegrationError::TooManySteps { .. }));
        // Three steps of 0.01 reach t = 0.03: outputs 0, 0.01, 0.02, 0.03.
        assert_eq!(n, 4);

        let mut dp = DormandPrince54::new(1, DpOptions::default()).unwrap();
        let (mut t, mut x) = (0.0, [f64::NAN]);
        let e = dp
            .integrate_dense(
                &mut Decay { lambda: 1.0 },
                &mut t,
                &mut x,
                1.0,
                &[0.5],
                |_, _| unreachable!(),
            )
            .unwrap_err();
        assert_eq!(e, IntegrationError::NonFinite { t: 0.0 });
    }

    #[test]
    fn max_steps_counts_attempts_across_calls() {
        // Every call needs a few steps, far fewer than max_steps; their sum
        // exceeds it, and the call that reaches it fails.
        let opts = DpOptions {
            max_steps: 40,
            h_max: 0.01,
            ..Default::default()
        };
        let mut dp = DormandPrince54::new(1, opts).unwrap();
        let (mut t, mut x) = (0.0, [1.0]);
        let mut calls = 0;
        let e = loop {
            let before = dp.accepted() + dp.rejected();
            let t_next = t + 0.05;
            match dp.integrate_to(&mut Decay { lambda: 1.0 }, &mut t, &mut x, t_next) {
                Ok(()) => assert!(dp.accepted() + dp.rejected() - before <= 6),
                Err(e) => break e,
            }
            calls += 1;
        };
        assert!(matches!(e, IntegrationError::TooManySteps { .. }));
        assert!(calls >= 6, "{calls}");
        assert_eq!(dp.accepted() + dp.rejected(), 40);
    }

    #[test]
    fn rk4_takes_the_intended_number_of_steps_despite_rounding() {
        // 0.001 / 0.0001 = 10.000000000000002 in f64.
        let mut rk = Rk4::new(1);
        let (mut t, mut x) = (0.0, [1.0]);
        rk.integrate_to(&mut Forced, &mut t, &mut x, 0.001, 0.001 / 10.0);
        assert_eq!(rk.rhs_evals(), 4 * 10);
    }

    #[test]
    fn dp_options_validation_names_the_field() {
        let e = DormandPrince54::new(
            1,
            DpOptions {
                rtol: -1.0,
                ..Default::default()
            },
        )
        .unwrap_err();
        assert_eq!(e.path, "integrator.rtol");
        let e = DpOptions {
            h_init: Some(0.0),
            ..Default::default()
        }
        .validate("sim")
        .unwrap_err();
        assert_eq!(e.path, "sim.h_init");
    }
}
