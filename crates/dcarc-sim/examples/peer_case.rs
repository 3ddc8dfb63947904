//! The dcarc side of the peer comparison in `bench/peers/` (run by
//! `bench/peers/run.sh`; the Python side is `bench/peers/peers.py`).
//!
//! The case: first-order DCARC (§3) in continuous time on
//! `ẋ = θ_1 + θ_2 sin 2x + θ_3 tanh(x/0.05) + θ_4 x|x| + Δ(t) + u`,
//! `Δ = 0.2 sin(2π·2 t)`, `y_d = sin(2π·0.25 t) + 0.3 sin(2π·0.7 t + 1)`,
//! tanh robust term (15), element-wise h, constant δ_φ (so `k_s1 = k + δ_φ`),
//! 10 s, rows every 10 ms. Every number here is repeated in `peers.py`.
//!
//! ```text
//! cargo run --release -p dcarc-sim --example peer_case -- \
//!     <dopri5|rk4> <rtol> <atol> <rk4 step> <repetitions> <trajectory.csv>
//! cargo run --release -p dcarc-sim --example peer_case -- breakdown [rtol atol]
//! ```
//!
//! Two dcarc paths, chosen by the environment variable `DCARC_PEER_PATH`:
//! - `library` (default): what a Rust user writes against the core crate —
//!   a hand-written [`Model`] for φ(x) = [1, sin 2x, tanh(x/0.05), x|x|], a
//!   hand-written plant right-hand side and reference (one `sin_cos` per
//!   sinusoid), the core controller with compile-time dimensions
//!   (`Const<4>` parameters) evaluated inside an [`OdeSystem`], and the
//!   simulator's integrators. With `dopri5` the whole 10 s are one
//!   [`DormandPrince54::integrate_dense`] call: steps are chosen by the
//!   error control alone and the 1 001 output times are read off the
//!   Dormand–Prince continuous extension (Hairer, Nørsett & Wanner, §II.6).
//!   That is what the Python side does: scipy's
//!   `solve_ivp(method="RK45", t_eval=…)` (and python-control, which calls
//!   it with `t_eval`) interpolates at `t_eval` with the same polynomial, so
//!   dense output is the like-for-like comparison. With `rk4` the steps land
//!   on the output times (equal steps ≤ `step` inside each 10 ms interval),
//!   as the numpy RK4 loop of `peers.py` does;
//! - `scenario`: the same case through the scenario file, `Plan::from_toml_str`,
//!   `Setup::from_plan` and
//!   `simulate` (dimensions chosen at run time, `Dyn`), as `dcarc run` does.
//!   Its Dormand–Prince stops at every output time (`integrate_to`), so it
//!   needs ≈ 1 000 more evaluations and shorter steps, and its dopri5
//!   trajectory agrees with the library path to the tolerance, not to the
//!   bit; its RK4 trajectory agrees to rounding (the plant sums θᵀφ in
//!   another order).
//!
//! Prints one JSON object: the wall time of each simulation call (measured
//! in-process around the call; scenario parsing and design excluded), their
//! median, the integrator's right-hand-side evaluations and where the
//! trajectory went (`t, x, θ̂_1..θ̂_4` per logged row, into the CSV file).
//!
//! `breakdown` measures where the time of one right-hand-side evaluation of
//! the library path goes (reference, regressor, law, plant, the libm calls
//! alone, the integrator around them) and prints a table.

use dcarc::nalgebra::SVector;
use dcarc::{
    design, AdaptationRate, DeltaPhi, FirstOrderController, FirstOrderOutput, FirstOrderState,
    Gains, HBound, Model, ParamBox, RegressorSource, RobustForm, StepInput,
};
use dcarc_sim::integrate::{DormandPrince54, DpOptions, OdeSystem, Rk4};
use dcarc_sim::siso::Recording;
use dcarc_sim::siso::{simulate, Plan, Setup};
use std::f64::consts::PI;
use std::hint::black_box;
use std::io::Write;
use std::time::Instant;

// ---- the case (repeated in bench/peers/peers.py) ---------------------------

/// True parameters θ (unknown to the controller).
const THETA: [f64; 4] = [0.5, 1.0, -0.8, -0.3];
/// The box of A1.
const TH_MIN: [f64; 4] = [-1.0, 0.0, -2.0, -1.0];
const TH_MAX: [f64; 4] = [1.0, 2.0, 0.0, 0.5];
/// Γ, k, ε, constant δ_φ, and δ = the disturbance amplitude.
const GAMMA: [f64; 4] = [2.0; 4];
const K: f64 = 10.0;
const EPS: f64 = 0.05;
const DELTA_PHI: f64 = 47.0;
const DELTA: f64 = 0.2;
/// Disturbance `Δ(t) = 0.2 sin(2π·2 t)`.
const W_DIST: f64 = 2.0 * PI * 2.0;
/// Reference `y_d = a_1 sin(w_1 t) + a_2 sin(w_2 t + φ_2)`.
const A1: f64 = 1.0;
const W1: f64 = 2.0 * PI * 0.25;
const A2: f64 = 0.3;
const W2: f64 = 2.0 * PI * 0.7;
const PH2: f64 = 1.0;
const X0: f64 = 0.3;
const T_END: f64 = 10.0;
const DT_OUT: f64 = 0.01;
const N_OUT: usize = 1000;

/// The same case as a scenario file, for the `scenario` path.
const CASE: &str = r#"
name = "peer_case"
[plant]
order = 1
regressor = [
    { kind = "constant" },
    { kind = "sin", omega = 2.0 },
    { kind = "tanh", c = 0.05 },
    { kind = "signed_square" },
]
theta = [0.5, 1.0, -0.8, -0.3]
theta_min = [-1.0, 0.0, -2.0, -1.0]
theta_max = [1.0, 2.0, 0.0, 0.5]
x0 = [0.3]
disturbance = { kind = "sinusoid", amplitude = 0.2, frequency_hz = 2.0 }

[reference]
kind = "sinusoids"
terms = [
    { amplitude = 1.0, frequency_hz = 0.25 },
    { amplitude = 0.3, frequency_hz = 0.7, phase_rad = 1.0 },
]

[controller]
law = "dcarc"
k = 10.0
epsilon = 0.05
gamma = [2.0, 2.0, 2.0, 2.0]
delta_phi = "constant"
delta_phi_value = [47.0]
"#;

// ---- the library path: what a Rust user writes -------------------------------

/// φ(x) = [1, sin 2x, tanh(x/0.05), x|x|] and δ = 0.2.
#[derive(Debug, Clone, Copy)]
struct PeerModel;

impl Model<f64> for PeerModel {
    fn num_params(&self) -> usize {
        4
    }

    #[inline]
    fn regressor(&self, x: &[f64], phi: &mut [f64]) {
        let x = x[0];
        phi[0] = 1.0;
        phi[1] = (2.0 * x).sin();
        phi[2] = (x / 0.05).tanh();
        phi[3] = x * x.abs();
    }

    #[inline]
    fn delta_bound(&self, _t: f64, _x: &[f64]) -> f64 {
        DELTA
    }
}

/// `[y_d, ẏ_d]` at `t`: one `sin_cos` per sinusoid.
#[inline]
fn reference(t: f64) -> [f64; 2] {
    let (s1, c1) = (W1 * t).sin_cos();
    let (s2, c2) = (W2 * t + PH2).sin_cos();
    [A1 * s1 + A2 * s2, A1 * W1 * c1 + A2 * W2 * c2]
}

/// The true plant `ẋ = θᵀφ(x) + 0.2 sin(2π·2 t) + u`.
#[inline]
fn plant(t: f64, x: f64, u: f64) -> f64 {
    let mut phi = [0.0; 4];
    PeerModel.regressor(&[x], &mut phi);
    let mut theta_phi = 0.0;
    for i in 0..4 {
        theta_phi += phi[i] * THETA[i];
    }
    theta_phi + 0.2 * (W_DIST * t).sin() + u
}

type Ctrl = FirstOrderController<f64, PeerModel, 4>;

/// The closed loop `z = [x | θ̂]` with the controller inside the right-hand side.
struct Loop<'a> {
    ctrl: &'a Ctrl,
    state: FirstOrderState<f64, 4>,
    out: FirstOrderOutput<f64, 4>,
}

impl Loop<'_> {
    /// `u` and `dθ̂/dt = Proj(Γτ)` at `(t, z)` (into `self.out`); `false` on a fault.
    #[inline]
    fn law(&mut self, t: f64, z: &[f64]) -> bool {
        self.state
            .theta_hat
            .as_mut_slice()
            .copy_from_slice(&z[1..5]);
        let y_d = reference(t);
        let input = StepInput {
            t,
            x: &z[..1],
            y_d: &y_d,
            phi_d: None,
        };
        self.ctrl.evaluate(&self.state, &input, &mut self.out);
        self.out.is_ok()
    }
}

impl OdeSystem for Loop<'_> {
    #[inline]
    fn rhs(&mut self, t: f64, z: &[f64], dz: &mut [f64]) {
        if !self.law(t, z) {
            // A faulted evaluation (non-finite input or output) must stop the
            // integration, not continue with the fault policy's u.
            dz.fill(f64::NAN);
            return;
        }
        dz[0] = plant(t, z[0], self.out.u);
        dz[1..5].copy_from_slice(self.out.theta_hat_dot.as_slice());
    }

    /// The projection's clamp after each step (never active in this case).
    #[inline]
    fn post_step(&mut self, _t: f64, z: &mut [f64]) -> bool {
        let b = self.ctrl.theta_box();
        if b.contains(&z[1..5]) {
            return false;
        }
        b.clamp_in_place(&mut z[1..5]);
        true
    }
}

/// The designed controller of the case (design is outside the timed region).
fn controller() -> Ctrl {
    let v4 = SVector::<f64, 4>::from_column_slice;
    let spec = design::FirstOrderSpec {
        source: RegressorSource::Desired,
        theta_box: ParamBox::new(v4(&TH_MIN), v4(&TH_MAX)).expect("box"),
        gamma: AdaptationRate::new(v4(&GAMMA)).expect("gamma"),
        gains: Gains {
            k: K,
            epsilon: EPS,
            k_s1: None,
            robust: RobustForm::Tanh,
            h_bound: HBound::Elementwise,
        },
        delta_phi: DeltaPhi::Constant(DELTA_PHI),
    };
    design::first_order(PeerModel, spec)
        .expect("design")
        .controller
}

/// The output times `0, 0.01, …, 9.99, 10` (the last exactly `T_END`), as `T_OUT` in `peers.py`.
fn output_times() -> Vec<f64> {
    (0..=N_OUT)
        .map(|j| if j == N_OUT { T_END } else { j as f64 * DT_OUT })
        .collect()
}

/// One logged row: `t, x, θ̂_1..θ̂_4`.
type Row = [f64; 6];

/// The closed loop at its initial state, and `z(0)`.
fn initial_loop(ctrl: &Ctrl) -> (Loop<'_>, [f64; 5]) {
    let th0 = ctrl.theta_box().midpoint();
    let state = ctrl
        .initial_state(th0.as_slice(), &[X0], &reference(0.0)[..1])
        .expect("state");
    let mut z = [X0, 0.0, 0.0, 0.0, 0.0];
    z[1..5].copy_from_slice(th0.as_slice());
    let lp = Loop {
        ctrl,
        state,
        out: ctrl.new_output(),
    };
    (lp, z)
}

/// The library path: the logged rows and the rhs evaluations.
fn run_library(
    ctrl: &Ctrl,
    t_out: &[f64],
    integrator: &str,
    rtol: f64,
    atol: f64,
    step: f64,
) -> (Vec<Row>, u64) {
    let (mut lp, mut z) = initial_loop(ctrl);
    let mut rows: Vec<Row> = Vec::with_capacity(t_out.len());
    let row = |t: f64, z: &[f64]| [t, z[0], z[1], z[2], z[3], z[4]];
    let mut t = 0.0;
    if integrator == "dopri5" {
        let opts = DpOptions {
            rtol,
            atol,
            ..DpOptions::default()
        };
        let mut dp = DormandPrince54::new(5, opts).expect("options");
        dp.integrate_dense(&mut lp, &mut t, &mut z, T_END, t_out, |t, z| {
            rows.push(row(t, z))
        })
        .expect("integrates");
        (rows, dp.rhs_evals())
    } else {
        let mut rk4 = Rk4::new(5);
        rows.push(row(t, &z));
        for &tj in &t_out[1..] {
            rk4.integrate_to(&mut lp, &mut t, &mut z, tj, step);
            rows.push(row(t, &z));
        }
        (rows, rk4.rhs_evals())
    }
}

/// The scenario path: the logged rows, rhs evaluations, controller evaluations.
fn run_scenario(setup: &Setup) -> (Vec<Row>, u64, u64) {
    let mut rec = Recording::default();
    let s = simulate(setup, &mut rec).expect("peer case runs");
    let rows = (0..rec.t().len())
        .map(|i| {
            let mut r = [rec.t()[i], rec.y()[i], 0.0, 0.0, 0.0, 0.0];
            for (j, col) in rec.theta_hats().enumerate() {
                r[2 + j] = col[i];
            }
            r
        })
        .collect();
    (rows, s.rhs_evaluations, s.controller_evaluations)
}

// ---- breakdown: where the time of one rhs evaluation goes --------------------

/// Best-of-`reps` wall time per call of `f` over `n` calls, in ns.
fn ns_per_call(n: usize, reps: usize, mut f: impl FnMut(usize) -> f64) -> f64 {
    let mut best = f64::INFINITY;
    let mut acc = 0.0;
    for _ in 0..reps {
        let start = Instant::now();
        for i in 0..n {
            acc += f(i);
        }
        best = best.min(start.elapsed().as_secs_f64() * 1e9 / n as f64);
    }
    black_box(acc);
    best
}

/// One right-hand-side evaluation of a dopri5 run: `(t, z, u)`.
type RhsArg = (f64, [f64; 5], f64);

/// Representative arguments: every point at which the dopri5 run of the library path
/// evaluates the rhs; and the integrator that ran, for its step counts.
fn record_rhs_arguments(
    ctrl: &Ctrl,
    t_out: &[f64],
    rtol: f64,
    atol: f64,
) -> (Vec<RhsArg>, DormandPrince54) {
    struct Recorder<'a> {
        lp: Loop<'a>,
        at: Vec<RhsArg>,
    }
    impl OdeSystem for Recorder<'_> {
        fn rhs(&mut self, t: f64, z: &[f64], dz: &mut [f64]) {
            self.lp.rhs(t, z, dz);
            self.at.push((t, z.try_into().unwrap(), self.lp.out.u));
        }
    }
    let (lp, z0) = initial_loop(ctrl);
    let mut rec = Recorder { lp, at: Vec::new() };
    let opts = DpOptions {
        rtol,
        atol,
        ..DpOptions::default()
    };
    let (mut t, mut z) = (0.0, z0);
    let mut dp = DormandPrince54::new(5, opts).expect("options");
    dp.integrate_dense(&mut rec, &mut t, &mut z, T_END, t_out, |_, _| {})
        .expect("integrates");
    (rec.at, dp)
}

/// ns per call of the libm calls alone, on the arguments the rhs gives them.
struct Libm {
    sin: f64,
    cos: f64,
    sin_cos: f64,
    tanh: f64,
}

impl Libm {
    /// Per rhs: 2 sin_cos (reference), sin + tanh (φ_d), tanh (robust term),
    /// sin + tanh (φ(x) of the plant), sin (disturbance).
    fn per_rhs(&self) -> f64 {
        2.0 * self.sin_cos + 3.0 * self.sin + 3.0 * self.tanh
    }
}

/// The libm calls of the rhs timed alone over the recorded arguments `at` (`n` calls, best of
/// `reps`).
fn time_libm(at: &[RhsArg], n: usize, reps: usize) -> Libm {
    let m = at.len();
    let arg = |i: usize| &at[black_box(i % m)];
    let sin = ns_per_call(n, reps, |i| (W_DIST * arg(i).0).sin());
    let cos = ns_per_call(n, reps, |i| (W1 * arg(i).0).cos());
    let sin_cos = ns_per_call(n, reps, |i| {
        let (s, c) = (W2 * arg(i).0 + PH2).sin_cos();
        s + c
    });
    let tanh = ns_per_call(n, reps, |i| (arg(i).1[0] / 0.05).tanh());
    Libm {
        sin,
        cos,
        sin_cos,
        tanh,
    }
}

/// ns per call of the parts of one rhs evaluation of the library path.
struct Parts {
    reference: f64,
    regressor: f64,
    plant: f64,
    evaluate: f64,
    law: f64,
    rhs: f64,
    rhs_chain: f64,
    libm_chain: f64,
}

/// The reference, regressor, plant, law and whole rhs timed over the recorded arguments `at`,
/// then the rhs and its libm calls serialised.
fn time_parts(ctrl: &Ctrl, at: &[RhsArg], n: usize, reps: usize) -> Parts {
    let m = at.len();
    let arg = |i: usize| &at[black_box(i % m)];
    let reference_ns = ns_per_call(n, reps, |i| {
        let r = reference(arg(i).0);
        r[0] + r[1]
    });
    let regressor = ns_per_call(n, reps, |i| {
        let mut phi = [0.0; 4];
        PeerModel.regressor(&[arg(i).1[0]], &mut phi);
        phi[1] + phi[2] + phi[3]
    });
    let plant_ns = ns_per_call(n, reps, |i| {
        let (t, z, u) = arg(i);
        plant(*t, z[0], *u)
    });
    let (mut lp, _) = initial_loop(ctrl);
    // The law with a precomputed reference (evaluate alone), then with it.
    let y_ds: Vec<[f64; 2]> = at.iter().map(|a| reference(a.0)).collect();
    let evaluate = ns_per_call(n, reps, |i| {
        let k = black_box(i % m);
        let (t, z, _) = &at[k];
        lp.state.theta_hat.as_mut_slice().copy_from_slice(&z[1..5]);
        let input = StepInput {
            t: *t,
            x: &z[..1],
            y_d: &y_ds[k],
            phi_d: None,
        };
        lp.ctrl.evaluate(&lp.state, &input, &mut lp.out);
        lp.out.u + lp.out.theta_hat_dot[0]
    });
    let law = ns_per_call(n, reps, |i| {
        let (t, z, _) = arg(i);
        lp.law(*t, z);
        lp.out.u + lp.out.theta_hat_dot[0]
    });
    let mut dz = [0.0; 5];
    let rhs = ns_per_call(n, reps, |i| {
        let (t, z, _) = arg(i);
        lp.rhs(*t, z, &mut dz);
        dz[0] + dz[1]
    });
    // The same, serialised: each call's time depends on the previous result
    // (`· 0.0` keeps the value), as the stages of a Runge–Kutta step depend
    // on each other — latency instead of throughput.
    let mut prev = 0.0;
    let rhs_chain = ns_per_call(n, reps, |i| {
        let (t, z, _) = arg(i);
        lp.rhs(*t + prev * 0.0, z, &mut dz);
        prev = dz[0] + dz[1];
        prev
    });
    let mut prev = 0.0;
    let libm_chain = ns_per_call(n, reps, |i| {
        let (t, z, _) = arg(i);
        let t = *t + prev * 0.0;
        let (s1, c1) = (W1 * t).sin_cos();
        let (s2, c2) = (W2 * t + PH2).sin_cos();
        let y_d = s1 + 0.3 * s2;
        let a = (2.0 * y_d).sin() + (y_d / 0.05).tanh() + (z[0] - y_d).tanh();
        let b = (2.0 * z[0]).sin() + (z[0] / 0.05).tanh() + (W_DIST * t).sin();
        prev = a + b + c1 + c2;
        prev
    });
    Parts {
        reference: reference_ns,
        regressor,
        plant: plant_ns,
        evaluate,
        law,
        rhs,
        rhs_chain,
        libm_chain,
    }
}

/// The integrator alone: the same steps (`h_steps` each) with dense output on a trivial rhs
/// of the same size, in ns per rhs evaluation (best of `reps`).
fn time_integrator_alone(t_out: &[f64], h_steps: f64, reps: usize) -> f64 {
    struct Linear;
    impl OdeSystem for Linear {
        fn rhs(&mut self, _t: f64, z: &[f64], dz: &mut [f64]) {
            for (d, v) in dz.iter_mut().zip(z) {
                *d = -v;
            }
        }
    }
    let mut linear_evals = 0;
    ns_per_call(1, reps, |_| {
        let o = DpOptions {
            h_init: Some(h_steps),
            h_max: h_steps,
            rtol: 1.0,
            atol: 1.0,
            ..DpOptions::default()
        };
        let mut dp = DormandPrince54::new(5, o).expect("options");
        let (mut t, mut z) = (0.0, [1.0; 5]);
        let mut rows: Vec<Row> = Vec::with_capacity(t_out.len());
        dp.integrate_dense(&mut Linear, &mut t, &mut z, T_END, t_out, |t, z| {
            rows.push([t, z[0], z[1], z[2], z[3], z[4]])
        })
        .expect("integrates");
        linear_evals = dp.rhs_evals();
        rows[N_OUT][1]
    }) / linear_evals as f64
}

/// Where the time of one rhs evaluation of the library path goes (dopri5 at `rtol`, `atol`):
/// prints a table.
fn breakdown(rtol: f64, atol: f64) {
    let ctrl = controller();
    let t_out = output_times();
    let (at, dp) = record_rhs_arguments(&ctrl, &t_out, rtol, atol);
    let m = at.len();
    let reps = 15;
    let n = 20 * m;
    let libm = time_libm(&at, n, reps);
    let parts = time_parts(&ctrl, &at, n, reps);
    let h_steps = T_END / dp.accepted() as f64;
    let linear = time_integrator_alone(&t_out, h_steps, reps * 4);
    // The whole integration (as timed by the comparison), per rhs evaluation.
    let mut evals = 0;
    let whole = ns_per_call(1, reps * 4, |_| {
        let (rows, e) = run_library(&ctrl, &t_out, "dopri5", rtol, atol, 0.0);
        evals = e;
        rows[N_OUT][1]
    });
    let per_rhs = whole / evals as f64;
    println!(
        "breakdown, library path, dopri5 rtol {rtol:e} atol {atol:e}: {evals} rhs evaluations, \
         {} accepted + {} rejected steps",
        dp.accepted(),
        dp.rejected()
    );
    let Libm {
        sin,
        cos,
        sin_cos,
        tanh,
    } = libm;
    let libm_rhs = libm.per_rhs();
    println!("best of {reps} passes over {m} recorded rhs arguments ×20, ns per call:");
    println!("  libm  sin {sin:6.1}  cos {cos:6.1}  sin_cos {sin_cos:6.1}  tanh {tanh:6.1}");
    println!(
        "  libm per rhs: 2 sin_cos + 3 sin + 3 tanh = {libm_rhs:6.1} ns   (the floor of this rhs)"
    );
    println!(
        "  reference (2 sin_cos)                   {:6.1}",
        parts.reference
    );
    println!(
        "  regressor φ (sin, tanh)                 {:6.1}",
        parts.regressor
    );
    println!(
        "  law: evaluate alone (φ_d, h, tanh, Proj) {:6.1}",
        parts.evaluate
    );
    println!(
        "  law: reference + copy θ̂ + evaluate      {:6.1}",
        parts.law
    );
    println!(
        "  plant (φ(x), sin Δ)                     {:6.1}",
        parts.plant
    );
    println!(
        "  rhs                                     {:6.1}",
        parts.rhs
    );
    println!(
        "  rhs, serialised calls (latency)         {:6.1}",
        parts.rhs_chain
    );
    println!(
        "  the 10 libm calls of one rhs, serialised {:6.1}",
        parts.libm_chain
    );
    println!(
        "  integrator + dense output alone (trivial rhs, same step count) {linear:6.1} ns per rhs"
    );
    println!(
        "  whole run: {:.3} ms = {per_rhs:6.1} ns per rhs → integrator + output {:6.1} ns per rhs",
        whole * 1e-6,
        per_rhs - parts.rhs
    );
}

// ---- main ---------------------------------------------------------------------

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.first().map(String::as_str) == Some("breakdown") {
        let rtol = args.get(1).map_or(1e-6, |s| s.parse().expect("rtol"));
        let atol = args.get(2).map_or(1e-9, |s| s.parse().expect("atol"));
        breakdown(rtol, atol);
        return;
    }
    if args.len() != 6 {
        eprintln!(
            "usage: peer_case <dopri5|rk4> <rtol> <atol> <rk4 step> <repetitions> <trajectory.csv>\n       peer_case breakdown [rtol atol]"
        );
        std::process::exit(2);
    }
    let integrator = &args[0];
    let rtol: f64 = args[1].parse().expect("rtol");
    let atol: f64 = args[2].parse().expect("atol");
    let step: f64 = args[3].parse().expect("step");
    let reps: usize = args[4].parse().expect("repetitions");
    let text = format!(
        "{CASE}\n[simulation]\nmode = \"continuous\"\nintegrator = \"{integrator}\"\n\
         rtol = {rtol:e}\natol = {atol:e}\nstep = {step:e}\nt_end = {T_END:?}\noutput_interval = {DT_OUT:?}\n"
    );
    let plan = Plan::from_toml_str(&text).expect("peer case resolves");
    let setup = Setup::from_plan(plan).expect("peer case designs");
    let ctrl = controller();
    let k_s1 = setup.controller.law().map_or(f64::NAN, |c| c.k_s1());
    assert_eq!(ctrl.k_s1(), k_s1, "both paths design the same k_s1");
    let t_out = output_times();

    let path = std::env::var("DCARC_PEER_PATH").unwrap_or_else(|_| "library".into());
    let mut times = Vec::with_capacity(reps);
    let mut last = None;
    for _ in 0..reps.max(1) {
        let start = Instant::now();
        let (rows, rhs, evals) = if path == "scenario" {
            run_scenario(&setup)
        } else {
            let (rows, rhs) = run_library(&ctrl, &t_out, integrator, rtol, atol, step);
            (rows, rhs, rhs)
        };
        times.push(start.elapsed().as_secs_f64());
        last = Some((rows, rhs, evals));
    }
    let (rows, rhs, evals) = last.expect("at least one run");
    let mut sorted = times.clone();
    sorted.sort_by(f64::total_cmp);
    let median = sorted[sorted.len() / 2];

    let mut f = std::io::BufWriter::new(std::fs::File::create(&args[5]).expect("csv"));
    writeln!(f, "t,x,theta_hat_1,theta_hat_2,theta_hat_3,theta_hat_4").unwrap();
    for r in &rows {
        let cells: Vec<String> = r.iter().map(|v| format!("{v:.17e}")).collect();
        writeln!(f, "{}", cells.join(",")).unwrap();
    }
    f.flush().unwrap();

    let theta_hat_final = &rows.last().expect("rows")[2..];
    let json = serde_json::json!({
        "integrator": integrator,
        "rtol": rtol,
        "atol": atol,
        "step": step,
        "times_s": times,
        "median_s": median,
        "path": path,
        "rhs_evaluations": rhs,
        "controller_evaluations": evals,
        "rows": rows.len(),
        "k_s1": k_s1,
        "theta_hat_final": theta_hat_final,
    });
    println!("{json}");
}
