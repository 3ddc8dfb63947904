//! Per-step cost of the §5 DCARC backstepping law
//! (`cargo bench -p dcarc --bench backstepping`).
//!
//! The plant is the motor axis of `examples/motor_backstepping.toml` (n = 2,
//! p = 4, no compensator, x_ξ = [e_1]): position x_1, velocity x_2, torque
//! u through first-order current dynamics, new input v,
//!
//! ```text
//! ẍ = θ_1 ẋ + θ_2 + Δ + u,   u̇ = θ_3 u + θ_4 ẋ + Δ_u + v,
//! φ = [x_2, 1, 0, 0],   φ_u = [0, 0, u, x_2],   δ = δ_u = 0.05,
//! ```
//!
//! with the example's design (k = 2, ε = 0.2, quadratic, h = 2 given,
//! L̄ = [2], Q_ξ = 10, δ_φ = [0, 1], ε_u = 0.2, δ_φu3 = 34, δ_φu4 = 3, k_su
//! from (55)). The trajectory is precomputed ONCE by running the closed loop
//! (the f64 closed-form law at T_s = 1 ms, the plant by 10 Euler sub-steps
//! per sample under the held v) for [`WARM_IN`] samples and recording the
//! next [`BATCH`]: measured `[x_1, x_2]`, `u`, `[y_d … y_d⁽³⁾]` and θ̂ at the
//! start of the batch. Every benchmark replays that batch with
//! `Backstepping::step` (the sampled-data step the simulator calls once per
//! sample), starting from the recorded θ̂ at every batch (a copy, no
//! allocation); criterion reports the time per step
//! (`Throughput::Elements(BATCH)`).
//!
//! Variants, per `{f64,f32}/const` and `f64/dyn`:
//! - `alpha_layer`: the plain normal-form DCARC law (33) alone
//!   (`Controller::step` of the α layer, same spec) — what §5 builds on;
//! - `closed_form`: §5 with closed-form partials of α_s, φ̇_d by hand;
//! - `autodiff`: §5 with the partials by forward-mode AD (num-dual, n_c + n + 1
//!   = 3 dual passes of α_s per step), φ̇_d by hand;
//! - `autodiff_ad_rate` (f64/const only): AD partials AND φ̇_d by
//!   `regressor_rate_ad` — what the simulator's `partials = "autodiff"` does.
//!
//! Before anything is timed, [`checks`] asserts along the whole batch that
//! the replay reproduces the recorded v exactly, that closed-form and AD
//! partials give the same v (1e-9 relative) and θ̂, that Dyn equals Const
//! (1e-12), and that f32 follows f64 to a loose tolerance.

// Index loops mirror the subscripts of the equations (as in the crate itself).
#![allow(clippy::needless_range_loop)]

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use dcarc::autodiff::{backstepping_ad, regressor_rate_ad, AdReal};
use dcarc::backstepping::{AlphaSPartials, BacksteppingOutput, BacksteppingState};
use dcarc::nalgebra::{
    allocator::Allocator, Const, DefaultAllocator, Dim, Dyn, OMatrix, OVector, U1, U2, U4,
};
use dcarc::scalar::{c as cst, to_f64};
use dcarc::BacksteppingDesign;
use dcarc::{
    backstepping, design::normal_form, AdaptationRate, Backstepping, BacksteppingInput,
    BacksteppingSpec, Compensator, Controller, ControllerState, Gains, HBound, InputModel, LawDims,
    Model, NormalFormSpec, ParamBox, Real, RegressorSource, RobustForm, StepInput, StepOutput,
};
use std::hint::black_box;

mod common;
use std::time::Duration;

/// Steps per timed batch.
const BATCH: usize = 1024;
/// Samples run before the recorded batch (past the initial transient).
const WARM_IN: usize = 1000;
/// Sample period T_s.
const TS: f64 = 1e-3;
/// Plant order n.
const N: usize = 2;
/// Reference derivatives the §5 step reads: y_d … y_d^(n+1).
const ND: usize = N + 2;

// The example's plant and design (examples/motor_backstepping.toml).
const THETA: [f64; 4] = [-0.5, 0.3, -2.0, -0.4];
const THETA_MIN: [f64; 4] = [-1.0, -0.5, -3.0, -1.0];
const THETA_MAX: [f64; 4] = [0.0, 0.5, -1.0, 0.0];
const GAMMA: [f64; 4] = [5.0; 4];
const DELTA: f64 = 0.05;
const DELTA_U: f64 = 0.05;
const REF_A: f64 = 0.5;
const REF_W: f64 = 2.0 * std::f64::consts::PI * 0.25;

/// The motor: `φ = [x_2, 1, 0, 0]`, `φ_u = [0, 0, u, x_2]`. `AD_RATE` selects
/// φ̇_d by hand (`false`) or by `regressor_rate_ad` (`true`).
#[derive(Debug, Clone, Copy)]
struct Motor<const AD_RATE: bool>;

impl<T: Real, const AD_RATE: bool> Model<T> for Motor<AD_RATE> {
    fn num_params(&self) -> usize {
        4
    }
    #[inline]
    fn regressor(&self, x: &[T], phi: &mut [T]) {
        phi[0] = x[1];
        phi[1] = T::one();
        phi[2] = T::zero();
        phi[3] = T::zero();
    }
    #[inline]
    fn delta_bound(&self, _t: T, _x: &[T]) -> T {
        cst(DELTA)
    }
}

impl<T: AdReal, const AD_RATE: bool> InputModel<T> for Motor<AD_RATE> {
    #[inline]
    fn input_regressor(&self, x: &[T], u: T, phi_u: &mut [T]) {
        phi_u[0] = T::zero();
        phi_u[1] = T::zero();
        phi_u[2] = u;
        phi_u[3] = x[1];
    }
    #[inline]
    fn input_delta_bound(&self, _t: T, _x: &[T], _u: T) -> T {
        cst(DELTA_U)
    }
    #[inline]
    fn regressor_rate(&self, x_d: &[T], x_d_dot: &[T], phi_d_dot: &mut [T]) {
        if AD_RATE {
            regressor_rate_ad(self, x_d, x_d_dot, phi_d_dot);
        } else {
            phi_d_dot[0] = x_d_dot[1];
            phi_d_dot[1] = T::zero();
            phi_d_dot[2] = T::zero();
            phi_d_dot[3] = T::zero();
        }
    }
}

fn vector<T: Real, P: Dim>(p: P, v: &[f64]) -> OVector<T, P>
where
    DefaultAllocator: Allocator<P>,
{
    OVector::from_iterator_generic(p, U1, v.iter().map(|&x| cst::<T>(x)))
}

/// The α-layer spec of the example (§4, DCARC, constant h).
fn alpha_spec<'a, T: Real, P: Dim, NC: Dim, NX: Dim>(
    p: P,
    nc: NC,
    nx: NX,
    l_bar: &'a [T],
    delta_phi: &'a [T],
) -> NormalFormSpec<'a, T, P, NC, NX>
where
    DefaultAllocator: Allocator<P> + Allocator<NC> + Allocator<NC, NC> + Allocator<NX, NX>,
{
    NormalFormSpec {
        source: RegressorSource::Desired,
        theta_box: ParamBox::new(vector(p, &THETA_MIN), vector(p, &THETA_MAX)).unwrap(),
        gamma: AdaptationRate::new(vector(p, &GAMMA)).unwrap(),
        gains: Gains {
            k: cst(2.0),
            epsilon: cst(0.2),
            k_s1: None,
            robust: RobustForm::Quadratic,
            h_bound: HBound::Given(cst(2.0)),
        },
        l_bar,
        compensator: Compensator::none(nc),
        q_xi: Some(OMatrix::from_element_generic(nx, nx, cst(10.0))),
        k_q: None,
        delta_phi,
    }
}

/// The §5 spec of the example on top of [`alpha_spec`].
fn bs_spec<'a, T: Real, P: Dim, NC: Dim, NX: Dim>(
    alpha: NormalFormSpec<'a, T, P, NC, NX>,
) -> BacksteppingSpec<'a, T, P, NC, NX>
where
    DefaultAllocator: Allocator<P> + Allocator<NC> + Allocator<NC, NC> + Allocator<NX, NX>,
{
    BacksteppingSpec {
        alpha,
        epsilon_u: cst(0.2),
        k_su: None,
        robust_u: RobustForm::Quadratic,
        h_u_bound: HBound::Elementwise,
        delta_phi_u3: cst(34.0),
        delta_phi_u4: cst(3.0),
        d_1: None,
        d_2: None,
        d_3: None,
        alpha_s_xi_bound: None,
    }
}

/// Design constants as slices of `T` (the specs borrow them).
fn l_bar<T: Real>() -> [T; 1] {
    [cst(2.0)]
}
fn delta_phi<T: Real>() -> [T; 2] {
    [cst(0.0), cst(1.0)]
}

/// `y_d = a sin ωt` and its derivatives up to y_d⁽³⁾.
fn reference(t: f64) -> [f64; ND] {
    let (s, co) = (REF_W * t).sin_cos();
    let (a, w) = (REF_A, REF_W);
    [a * s, a * w * co, -a * w * w * s, -a * w * w * w * co]
}

/// The recorded batch: `t_k`, `x_k` (n per sample), `u_k`, `[y_d … y_d⁽³⁾](t_k)`,
/// θ̂ at its start, and the v the recording controller applied.
struct Traj<T> {
    t: Vec<T>,
    x: Vec<T>,
    u: Vec<T>,
    y_d: Vec<T>,
    theta0: [f64; 4],
    v: Vec<f64>,
}

impl<T: Real> Traj<T> {
    fn input(&self, k: usize) -> BacksteppingInput<'_, T> {
        BacksteppingInput {
            t: self.t[k],
            x: &self.x[k * N..(k + 1) * N],
            u: self.u[k],
            y_d: &self.y_d[k * ND..(k + 1) * ND],
            phi_d: None,
            phi_d_dot: None,
        }
    }

    fn alpha_input(&self, k: usize) -> StepInput<'_, T> {
        StepInput {
            t: self.t[k],
            x: &self.x[k * N..(k + 1) * N],
            y_d: &self.y_d[k * ND..k * ND + N + 1],
            phi_d: None,
        }
    }

    fn convert<S: Real>(&self) -> Traj<S> {
        let f = |v: &Vec<T>| v.iter().map(|&a| cst::<S>(to_f64(a))).collect();
        Traj {
            t: f(&self.t),
            x: f(&self.x),
            u: f(&self.u),
            y_d: f(&self.y_d),
            theta0: self.theta0,
            v: self.v.clone(),
        }
    }
}

/// Runs the closed loop (the closed-form law in `T`, Const dimensions; the
/// plant in f64) for `WARM_IN + BATCH` samples and records the last `BATCH`.
fn record<T: AdReal>() -> Traj<T> {
    let (lb, dp) = (l_bar::<T>(), delta_phi::<T>());
    let spec = bs_spec(alpha_spec(U4, Const::<0>, U1, &lb, &dp));
    let BacksteppingDesign {
        controller: ctrl,
        report,
        ..
    } = backstepping(Motor::<false>, spec, U2, U1).expect("design");
    let mut x = [0.1, 0.0];
    let mut u = 0.0;
    let theta_init = [-0.5, 0.0, -2.0, -0.5].map(cst::<T>);
    let mut st = ctrl
        .initial_state(
            &theta_init,
            &x.map(cst::<T>),
            &reference(0.0).map(cst::<T>)[..N],
        )
        .unwrap();
    let mut out = ctrl.new_output();
    let mut tr = Traj {
        t: Vec::with_capacity(BATCH),
        x: Vec::with_capacity(BATCH * N),
        u: Vec::with_capacity(BATCH),
        y_d: Vec::with_capacity(BATCH * ND),
        theta0: [0.0; 4],
        v: Vec::with_capacity(BATCH),
    };
    const SUB: usize = 10;
    for k in 0..WARM_IN + BATCH {
        let t = k as f64 * TS;
        if k == WARM_IN {
            tr.theta0 = core::array::from_fn(|i| to_f64(st.theta_hat[i]));
        }
        let (tt, xt, ut, y_d) = (
            cst::<T>(t),
            x.map(cst::<T>),
            cst::<T>(u),
            reference(t).map(cst::<T>),
        );
        let input = BacksteppingInput {
            t: tt,
            x: &xt,
            u: ut,
            y_d: &y_d,
            phi_d: None,
            phi_d_dot: None,
        };
        let v = to_f64(ctrl.step(&mut st, &input, cst(TS), &mut out));
        assert!(out.is_ok(), "recording: step {k} faulted: {:?}", out.status);
        if k >= WARM_IN {
            tr.t.push(tt);
            tr.x.extend_from_slice(&xt);
            tr.u.push(ut);
            tr.y_d.extend_from_slice(&y_d);
            tr.v.push(v);
        }
        let h = TS / SUB as f64;
        for j in 0..SUB {
            let tj = t + j as f64 * h;
            let delta = DELTA * (2.0 * std::f64::consts::PI * tj).sin();
            let delta_u = DELTA_U * (2.0 * std::f64::consts::PI * 2.0 * tj).sin();
            let x2_dot = THETA[0] * x[1] + THETA[1] + delta + u;
            let u_dot = THETA[2] * u + THETA[3] * x[1] + delta_u + v;
            x[0] += h * x[1];
            x[1] += h * x2_dot;
            u += h * u_dot;
        }
    }
    let e1_max = (0..BATCH)
        .map(|k| to_f64(tr.x[k * N] - tr.y_d[k * ND]).abs())
        .fold(0.0, f64::max);
    let v_max = tr.v.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    eprintln!(
        "recorded {} batch: k_su = {:.1}, t in [{:.3}, {:.3}] s, max |e_1| = {e1_max:.2e} \
         (Theorem 4 final bound {:.2e}), max |v| = {v_max:.3}, theta_hat(start) = {:.4?}",
        core::any::type_name::<T>(),
        report.k_su,
        to_f64(tr.t[0]),
        to_f64(tr.t[BATCH - 1]),
        report.predicted_final_e1,
        tr.theta0,
    );
    tr
}

/// A backstepping controller with its state, output buffer and trajectory.
struct BsRig<T: Real, M, N: Dim, P: Dim, NC: Dim, D>
where
    DefaultAllocator: LawDims<N, P, NC>,
{
    ctrl: Backstepping<T, M, N, P, NC, D>,
    state: BacksteppingState<T, P, NC>,
    state0: BacksteppingState<T, P, NC>,
    out: BacksteppingOutput<T, N, P, NC>,
    tr: Traj<T>,
}

impl<T: Real, M: InputModel<T>, N: Dim, P: Dim, NC: Dim, D> BsRig<T, M, N, P, NC, D>
where
    DefaultAllocator: LawDims<N, P, NC>,
    D: AlphaSPartials<T, M, N, P, NC>,
{
    fn new(ctrl: Backstepping<T, M, N, P, NC, D>, tr: Traj<T>) -> Self {
        let theta0: Vec<T> = tr.theta0.iter().map(|&v| cst(v)).collect();
        let state0 = ctrl
            .initial_state(&theta0, &tr.x[..N], &tr.y_d[..N])
            .unwrap();
        let out = ctrl.new_output();
        Self {
            state: state0.clone(),
            state0,
            ctrl,
            out,
            tr,
        }
    }

    fn reset(&mut self) {
        self.state.theta_hat.copy_from(&self.state0.theta_hat);
        self.state.x_c.copy_from(&self.state0.x_c);
        self.state.last_v = self.state0.last_v;
    }

    /// One batch of steps from the recorded state; returns Σv (kept alive).
    #[inline]
    fn batch(&mut self) -> T {
        self.reset();
        let ts = cst::<T>(TS);
        let mut acc = T::zero();
        for k in 0..BATCH {
            let input = self.tr.input(k);
            acc += self
                .ctrl
                .step(&mut self.state, black_box(&input), ts, &mut self.out);
        }
        assert_eq!(
            self.state.faults, 0,
            "a benchmarked step faulted: {:?}",
            self.out.status
        );
        acc
    }

    /// The v of every step of a batch, in f64.
    fn replay(&mut self) -> Vec<f64> {
        self.reset();
        (0..BATCH).map(|k| self.step_k(k)).collect()
    }
}

/// One step of any rig from a given state, in f64 (for the checks).
trait Shadow {
    fn set_state(&mut self, theta: &[f64], last_v: f64);
    fn step_k(&mut self, k: usize) -> f64;
    fn theta(&self) -> Vec<f64>;
}

impl<T: Real, M: InputModel<T>, N: Dim, P: Dim, NC: Dim, D> Shadow for BsRig<T, M, N, P, NC, D>
where
    DefaultAllocator: LawDims<N, P, NC>,
    D: AlphaSPartials<T, M, N, P, NC>,
{
    fn set_state(&mut self, theta: &[f64], last_v: f64) {
        for (t, &v) in self.state.theta_hat.iter_mut().zip(theta) {
            *t = cst(v);
        }
        self.state.last_v = cst(last_v);
    }
    fn step_k(&mut self, k: usize) -> f64 {
        let input = self.tr.input(k);
        let v = self
            .ctrl
            .step(&mut self.state, &input, cst(TS), &mut self.out);
        assert!(self.out.is_ok(), "step {k} faulted: {:?}", self.out.status);
        to_f64(v)
    }
    fn theta(&self) -> Vec<f64> {
        self.state.theta_hat.iter().map(|&t| to_f64(t)).collect()
    }
}

/// The α layer (§4 law (33)) alone, on the same trajectory.
struct AlphaRig<T: Real, M, N: Dim, P: Dim, NC: Dim>
where
    DefaultAllocator: LawDims<N, P, NC>,
{
    ctrl: Controller<T, M, N, P, NC>,
    state: ControllerState<T, P, NC>,
    state0: ControllerState<T, P, NC>,
    out: StepOutput<T, N, P, NC>,
    tr: Traj<T>,
}

impl<T: Real, M: Model<T>, N: Dim, P: Dim, NC: Dim> AlphaRig<T, M, N, P, NC>
where
    DefaultAllocator: LawDims<N, P, NC>,
{
    fn new(ctrl: Controller<T, M, N, P, NC>, tr: Traj<T>) -> Self {
        let theta0: Vec<T> = tr.theta0.iter().map(|&v| cst(v)).collect();
        let state0 = ctrl
            .initial_state(&theta0, &tr.x[..N], &tr.y_d[..N])
            .unwrap();
        let out = ctrl.new_output();
        Self {
            state: state0.clone(),
            state0,
            ctrl,
            out,
            tr,
        }
    }

    #[inline]
    fn batch(&mut self) -> T {
        self.state.theta_hat.copy_from(&self.state0.theta_hat);
        self.state.x_c.copy_from(&self.state0.x_c);
        let ts = cst::<T>(TS);
        let mut acc = T::zero();
        for k in 0..BATCH {
            let input = self.tr.alpha_input(k);
            acc += self
                .ctrl
                .step(&mut self.state, black_box(&input), ts, &mut self.out);
        }
        assert_eq!(
            self.state.faults, 0,
            "a benchmarked α-layer step faulted: {:?}",
            self.out.status
        );
        acc
    }
}

/// Every rig of one scalar type and one kind of dimensions.
macro_rules! rigs {
    ($t:ty, $tr:expr, $p:expr, $nc:expr, $nx:expr, $n:expr) => {{
        let (lb, dp) = (l_bar::<$t>(), delta_phi::<$t>());
        let spec = || bs_spec(alpha_spec($p, $nc, $nx, &lb, &dp));
        let alpha = normal_form(Motor::<false>, alpha_spec($p, $nc, $nx, &lb, &dp), $n, $nx)
            .expect("alpha design")
            .controller;
        let cf = backstepping(Motor::<false>, spec(), $n, $nx)
            .expect("closed-form design")
            .controller;
        let ad = backstepping_ad(Motor::<false>, spec(), $n, $nx)
            .expect("AD design")
            .controller;
        let ad_rate = backstepping_ad(Motor::<true>, spec(), $n, $nx)
            .expect("AD design")
            .controller;
        let tr = || $tr.convert::<$t>();
        (
            AlphaRig::new(alpha, tr()),
            BsRig::new(cf, tr()),
            BsRig::new(ad, tr()),
            BsRig::new(ad_rate, tr()),
        )
    }};
}

/// `|a − b| / (1 + max(|a|, |b|))`.
fn rel_err(a: f64, b: f64) -> f64 {
    (a - b).abs() / (1.0 + a.abs().max(b.abs()))
}

/// Asserts, along the whole batch, before anything is timed:
/// - replaying a recording reproduces its v bit for bit (f64 and f32);
/// - per step, from the SAME state (θ̂ and last v copied from the reference,
///   the f64 closed-form Const law stepping along the f64 recording): AD
///   partials give the closed-form v and θ̂_{k+1} to 1e-9, Dyn gives Const's
///   to 1e-12, f32 gives f64's to 5e-3 (relative to 1 + |v|: k_su ≈ 1100
///   times the f32 rounding of the measurements, ≈ 3e-8 through
///   ξ = l_1 e_1 + e_2 and |∂α_s/∂ξ| ≈ 10, is ≈ 1e-3 in v);
/// - the f32 closed loop follows the f64 one (v to 1e-2 relative).
///
/// Per-step, not free-running, comparisons: replayed open loop (u fixed to
/// the recording), the θ̂ dynamics are unstable — ∂z_u/∂θ̂ = φ_dᵀ feeds
/// Γϕ_u z_u back with ϕ_u ≈ φ_ud − (∂α_s/∂ξ)φ_d, ∂α_s/∂ξ ≈ −10 — so any
/// rounding difference between two variants grows until θ̂ hits the box.
fn checks(tr64: &Traj<f64>, tr32: &Traj<f32>) {
    let (_, mut reference, ad, ad_rate) = rigs!(f64, tr64, U4, Const::<0>, U1, U2);
    let (_, cf_dyn, ad_dyn, _) = rigs!(f64, tr64, Dyn(4), Dyn(0), Dyn(1), Dyn(2));
    let (_, cf32, ad32, _) = rigs!(f32, tr64, U4, Const::<0>, U1, U2);
    let (_, mut cf32_own, _, _) = rigs!(f32, tr32, U4, Const::<0>, U1, U2);

    let replay = reference.replay();
    assert!(
        replay.iter().zip(&tr64.v).all(|(a, b)| a == b),
        "f64 replay differs from its recording"
    );
    let replay = cf32_own.replay();
    assert!(
        replay.iter().zip(&tr32.v).all(|(a, b)| a == b),
        "f32 replay differs from its recording"
    );

    let mut shadows: Vec<(&str, f64, Box<dyn Shadow>, f64)> = vec![
        ("f64/const/autodiff", 1e-9, Box::new(ad), 0.0),
        ("f64/const/autodiff_ad_rate", 1e-9, Box::new(ad_rate), 0.0),
        ("f64/dyn/closed_form", 1e-12, Box::new(cf_dyn), 0.0),
        ("f64/dyn/autodiff", 1e-12, Box::new(ad_dyn), 0.0),
        ("f32/const/closed_form", 5e-3, Box::new(cf32), 0.0),
        ("f32/const/autodiff", 5e-3, Box::new(ad32), 0.0),
    ];
    reference.reset();
    for k in 0..BATCH {
        let theta = reference.theta();
        let last_v = to_f64(reference.state.last_v);
        let v = reference.step_k(k);
        let theta_next = reference.theta();
        for (name, tol, rig, worst) in shadows.iter_mut() {
            rig.set_state(&theta, last_v);
            let vs = rig.step_k(k);
            let err = rel_err(vs, v);
            assert!(
                err <= *tol,
                "{name} step {k}: v {vs} vs f64/const/closed_form {v}"
            );
            for (i, (&a, &b)) in rig.theta().iter().zip(&theta_next).enumerate() {
                assert!(
                    rel_err(a, b) <= *tol,
                    "{name} step {k}: theta_hat[{i}] {a} vs {b}"
                );
            }
            *worst = worst.max(err);
        }
    }
    let closed = (0..BATCH)
        .map(|k| rel_err(tr32.v[k], tr64.v[k]))
        .fold(0.0, f64::max);
    assert!(
        closed <= 1e-2,
        "f32 closed loop: max relative v error {closed:.2e}"
    );
    eprintln!("checks passed over {BATCH} steps (replays bit-exact); max |dv|/(1+|v|) vs f64/const/closed_form:");
    for (name, tol, _, worst) in &shadows {
        eprintln!("  {name:<28} per step {worst:.1e} (tolerance {tol:.0e})");
    }
    eprintln!("  f32 closed loop vs f64 closed loop {closed:.1e} (tolerance 1e-2)");
}

fn bench(c: &mut Criterion) {
    let tr64 = record::<f64>();
    let tr32 = record::<f32>();
    checks(&tr64, &tr32);

    // f32 replays its own closed loop (see `checks` on why not the f64 one).
    let (mut a64, mut cf64, mut ad64, mut adr64) = rigs!(f64, tr64, U4, Const::<0>, U1, U2);
    let (mut a32, mut cf32, mut ad32, _) = rigs!(f32, tr32, U4, Const::<0>, U1, U2);
    let (mut ad_, mut cfd, mut add, _) = rigs!(f64, tr64, Dyn(4), Dyn(0), Dyn(1), Dyn(2));
    common::paired(
        "backstepping",
        BATCH,
        &mut [
            ("f64/const/alpha_layer", &mut || a64.batch()),
            ("f64/const/closed_form", &mut || cf64.batch()),
            ("f64/const/autodiff", &mut || ad64.batch()),
            ("f64/const/autodiff_ad_rate", &mut || adr64.batch()),
            ("f32/const/alpha_layer", &mut || f64::from(a32.batch())),
            ("f32/const/closed_form", &mut || f64::from(cf32.batch())),
            ("f32/const/autodiff", &mut || f64::from(ad32.batch())),
            ("f64/dyn/alpha_layer", &mut || ad_.batch()),
            ("f64/dyn/closed_form", &mut || cfd.batch()),
            ("f64/dyn/autodiff", &mut || add.batch()),
        ],
    );

    let mut g = c.benchmark_group("backstepping/f64/const");
    g.throughput(Throughput::Elements(BATCH as u64));
    g.bench_function("alpha_layer", |b| b.iter(|| black_box(a64.batch())));
    g.bench_function("closed_form", |b| b.iter(|| black_box(cf64.batch())));
    g.bench_function("autodiff", |b| b.iter(|| black_box(ad64.batch())));
    g.bench_function("autodiff_ad_rate", |b| b.iter(|| black_box(adr64.batch())));
    g.finish();

    let mut g = c.benchmark_group("backstepping/f32/const");
    g.throughput(Throughput::Elements(BATCH as u64));
    g.bench_function("alpha_layer", |b| b.iter(|| black_box(a32.batch())));
    g.bench_function("closed_form", |b| b.iter(|| black_box(cf32.batch())));
    g.bench_function("autodiff", |b| b.iter(|| black_box(ad32.batch())));
    g.finish();

    let mut g = c.benchmark_group("backstepping/f64/dyn");
    g.throughput(Throughput::Elements(BATCH as u64));
    g.bench_function("alpha_layer", |b| b.iter(|| black_box(ad_.batch())));
    g.bench_function("closed_form", |b| b.iter(|| black_box(cfd.batch())));
    g.bench_function("autodiff", |b| b.iter(|| black_box(add.batch())));
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));
    targets = bench
}
criterion_main!(benches);
