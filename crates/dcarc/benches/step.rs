//! Per-step cost of the dcarc controllers (`cargo bench -p dcarc --bench step`).
//!
//! Every benchmark runs a batch of [`BATCH`] consecutive sampled-data steps
//! (`Controller::step`: evaluate the law, then θ̂ ← clamp(θ̂ + T_s Γ τ),
//! x_c ← x_c + T_s ẋ_c) over a precomputed trajectory of measurements and
//! references, so the state evolves as in a real loop and the branch
//! predictor sees realistic data. Criterion reports the time per step
//! (`Throughput::Elements(BATCH)`). The state is reset at the start of each
//! batch (a copy, no allocation), so every batch does the same work.
//!
//! Groups (each group is measured side by side in one run):
//! - `first_order/{f64,f32}/{const,dyn}`: ARC, DCARC with on-line φ_d, DCARC
//!   with a tabulated φ_d ([`PhiTable`] rows passed as `StepInput::phi_d`),
//!   DRC (Γ = 0), DCARC with the on-line computed δ_φ (option 2, which
//!   evaluates φ(x) as well); in `f64/const` also the hand-inlined "bare
//!   formula" for DCARC on-line and tabulated — the limit dcarc is held to.
//!   The regressor `φ(x) = [1, sin 2x, cos x, tanh(x/0.05)]` has
//!   transcendental terms, so `arc` vs `dcarc_table` measures claim (1) of
//!   the paper (Remark 2 (i)): the off-line table removes them from the
//!   on-line computation.
//! - `normal_form_n2/...`, `normal_form_n3/...`: the normal-form law (33) with
//!   an integrator compensator (A_c = 0, B_c = 1, C_c = k_I), φ(x) =
//!   [1, x_n, sin x_1]; in `n2/f64/const` also the bare formula.
//!
//! The limit is also measured as a closed loop (`paired/.../closed_loop`):
//! the measurement of step k carries `0 · u_{k−1}` (a zero hidden from the
//! compiler), so a step cannot start before the previous one has produced
//! `u`. That is the sensor-to-actuator latency a real-time loop pays; the
//! open batches measure throughput instead (independent steps overlap in the
//! CPU, which rewards the shortest instruction stream, not the shortest
//! path to `u`). dcarc and the bare formulas run in the same harness either
//! way: state and output buffer local to the batch, the trajectory behind
//! `black_box` every step.
//!
//! `Const` dimensions are the embedded case, `Dyn` the CLI/scenario case.
//! Before anything is timed, [`check_bare_first_order`] and
//! [`check_bare_n2`] assert that the bare formulas reproduce dcarc's `u` and
//! θ̂ (and x_c) to 1e-12 along the whole batch.

// Index loops mirror the subscripts of the equations (as in the crate itself);
// `normal` returns the controller with P_ξ for the bare formula's constants.
#![allow(clippy::needless_range_loop, clippy::type_complexity)]

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use dcarc::nalgebra::{
    allocator::Allocator, Const, DefaultAllocator, Dim, Dyn, OMatrix, OVector, U0, U1, U2, U3, U4,
};
use dcarc::scalar::c as cst;
use dcarc::table::{fill_phi_table, PhiTable};
use dcarc::NormalFormDesign;
use dcarc::{
    design::{first_order, normal_form, FirstOrderSpec, NormalFormSpec},
    AdaptationRate, Compensator, Controller, ControllerState, DeltaPhi, Gains, LawDims, Model,
    ParamBox, Real, RegressorSource, StepInput, StepOutput,
};
use std::hint::black_box;

mod common;
use std::time::Duration;

/// Steps per timed batch.
const BATCH: usize = 1024;
/// Sample period T_s.
const TS: f64 = 1e-3;

// First-order case: ẋ = θ_1 + θ_2 sin 2x + θ_3 cos x + θ_4 tanh(x/0.05) + Δ + u.
const FO_MIN: [f64; 4] = [-1.0, 0.0, -1.0, -2.0];
const FO_MAX: [f64; 4] = [1.0, 2.0, 1.0, 0.0];
const FO_GAMMA: [f64; 4] = [20.0, 20.0, 20.0, 20.0];
const FO_K: f64 = 10.0;
const FO_EPS: f64 = 0.01;
/// A constant δ_φ of (10) (folded into k_s1 = k + δ_φ at design time).
const FO_DPHI: f64 = 45.0;
const DELTA: f64 = 0.2;

// Normal-form case: x⁽ⁿ⁾ = θ_1 + θ_2 x_n + θ_3 sin x_1 + Δ + u.
const NF_MIN: [f64; 3] = [-1.0, -2.0, 0.0];
const NF_MAX: [f64; 3] = [1.0, 0.5, 2.0];
const NF_GAMMA: [f64; 3] = [10.0, 10.0, 10.0];
const NF_K_I: f64 = 1.0;
const NF_K: f64 = 2.0;
const NF_EPS: f64 = 0.05;

/// φ(x) = [1, sin 2x, cos x, tanh(x/0.05)], δ = 0.2.
#[derive(Debug, Clone, Copy)]
struct Trig;

impl<T: Real> Model<T> for Trig {
    fn num_params(&self) -> usize {
        4
    }
    #[inline]
    fn regressor(&self, x: &[T], phi: &mut [T]) {
        let x = x[0];
        phi[0] = T::one();
        phi[1] = (cst::<T>(2.0) * x).sin();
        phi[2] = x.cos();
        phi[3] = (x / cst::<T>(0.05)).tanh();
    }
    #[inline]
    fn delta_bound(&self, _t: T, _x: &[T]) -> T {
        cst(DELTA)
    }
}

/// φ(x) = [1, x_n, sin x_1], δ = 0.2 (an axis with load, viscous friction
/// and a gravity-like term).
#[derive(Debug, Clone, Copy)]
struct Axis {
    n: usize,
}

impl<T: Real> Model<T> for Axis {
    fn num_params(&self) -> usize {
        3
    }
    #[inline]
    fn regressor(&self, x: &[T], phi: &mut [T]) {
        phi[0] = T::one();
        phi[1] = x[self.n - 1];
        phi[2] = x[0].sin();
    }
    #[inline]
    fn delta_bound(&self, _t: T, _x: &[T]) -> T {
        cst(DELTA)
    }
}

/// A precomputed trajectory: `t_k`, measured `x_k` (n per sample),
/// `[y_d … y_d^(n)](t_k)` (n + 1 per sample) and the φ_d table (p per sample).
struct Inputs<T> {
    n: usize,
    p: usize,
    t: Vec<T>,
    x: Vec<T>,
    y_d: Vec<T>,
    phi_d: Vec<T>,
}

/// `y_d(t) = sin(2π·0.5 t) + 0.3 sin(2π·1.3 t + 1)` and its derivatives.
fn reference(t: f64, out: &mut [f64]) {
    let terms = [
        (1.0, 2.0 * std::f64::consts::PI * 0.5, 0.0),
        (0.3, 2.0 * std::f64::consts::PI * 1.3, 1.0),
    ];
    out.fill(0.0);
    for (a, w, ph) in terms {
        for (j, o) in out.iter_mut().enumerate() {
            *o +=
                a * w.powi(j as i32) * (w * t + ph + j as f64 * std::f64::consts::FRAC_PI_2).sin();
        }
    }
}

impl<T: Real> Inputs<T> {
    fn new<M: Model<T>, N: Dim, P: Dim, NC: Dim>(ctrl: &Controller<T, M, N, P, NC>) -> Self
    where
        DefaultAllocator: LawDims<N, P, NC>,
    {
        let n = ctrl.order();
        let p = ctrl.num_params();
        let mut t = Vec::with_capacity(BATCH);
        let mut x = Vec::with_capacity(BATCH * n);
        let mut y_d = Vec::with_capacity(BATCH * (n + 1));
        let mut buf = vec![0.0; n + 1];
        for k in 0..BATCH {
            let tk = k as f64 * TS;
            reference(tk, &mut buf);
            t.push(cst(tk));
            for i in 0..n {
                // A tracking error that changes sign, so every branch is taken.
                let err = 0.05 * (13.0 * tk + i as f64).sin();
                x.push(cst(buf[i] + err));
            }
            y_d.extend(buf.iter().map(|&v| cst::<T>(v)));
        }
        // The off-line table of Remark 2 (i), filled with the library's own helper.
        let mut phi_d = vec![T::zero(); BATCH * p];
        let mut scratch = vec![T::zero(); n + 1];
        fill_phi_table(
            ctrl,
            &mut phi_d,
            T::zero(),
            cst(TS),
            &mut scratch,
            |tk, out| {
                reference(dcarc::scalar::to_f64(tk), &mut buf);
                for (o, &v) in out.iter_mut().zip(&buf) {
                    *o = cst(v);
                }
            },
        );
        Self {
            n,
            p,
            t,
            x,
            y_d,
            phi_d,
        }
    }

    fn input<'a>(&'a self, k: usize, table: Option<&PhiTable<'a, T>>) -> StepInput<'a, T> {
        let n = self.n;
        StepInput {
            t: self.t[k],
            x: &self.x[k * n..(k + 1) * n],
            y_d: &self.y_d[k * (n + 1)..(k + 1) * (n + 1)],
            phi_d: table.and_then(|tb| tb.row(k)),
        }
    }

    fn table(&self) -> PhiTable<'_, T> {
        PhiTable::new(&self.phi_d, self.p).expect("table shape")
    }
}

fn vector<T: Real, P: Dim>(p: P, v: &[f64]) -> OVector<T, P>
where
    DefaultAllocator: Allocator<P>,
{
    OVector::from_iterator_generic(p, U1, v.iter().map(|&x| cst::<T>(x)))
}

/// First-order ARC (`Measured`) or DCARC (`Desired`), Γ on or off (DRC).
fn first<T: Real, P: Dim>(
    source: RegressorSource,
    adapt: bool,
    delta_phi: DeltaPhi<T>,
    p: P,
) -> Controller<T, Trig, U1, P, U0>
where
    DefaultAllocator: LawDims<U1, P, U0>,
{
    let spec = FirstOrderSpec {
        source,
        theta_box: ParamBox::new(vector(p, &FO_MIN), vector(p, &FO_MAX)).unwrap(),
        gamma: AdaptationRate::new(vector(p, if adapt { &FO_GAMMA } else { &[0.0; 4] })).unwrap(),
        gains: Gains::new(cst(FO_K), cst(FO_EPS)),
        delta_phi,
    };
    first_order(Trig, spec).unwrap().controller
}

/// Normal-form DCARC/ARC of order n (2 or 3) with an integrator compensator.
fn normal<T: Real, N: Dim, P: Dim, NC: Dim, NX: Dim>(
    source: RegressorSource,
    n: N,
    p: P,
    nc: NC,
    nx: NX,
) -> (Controller<T, Axis, N, P, NC>, OMatrix<T, NX, NX>)
where
    DefaultAllocator: LawDims<N, P, NC> + Allocator<NX, NX> + Allocator<NX>,
{
    let nv = n.value();
    let (l_bar, dphi): (&[f64], &[f64]) = if nv == 2 {
        (&[3.0], &[2.0, 2.0])
    } else {
        (&[3.0, 3.0], &[2.0, 0.0, 2.0])
    };
    let l_bar: Vec<T> = l_bar.iter().map(|&v| cst(v)).collect();
    let dphi: Vec<T> = dphi.iter().map(|&v| cst(v)).collect();
    let spec = NormalFormSpec {
        source,
        theta_box: ParamBox::new(vector(p, &NF_MIN), vector(p, &NF_MAX)).unwrap(),
        gamma: AdaptationRate::new(vector(p, &NF_GAMMA)).unwrap(),
        gains: Gains::new(cst(NF_K), cst(NF_EPS)),
        l_bar: &l_bar,
        compensator: Compensator {
            a: OMatrix::zeros_generic(nc, nc),
            b: OVector::from_element_generic(nc, U1, T::one()),
            c: OVector::from_element_generic(nc, U1, cst(NF_K_I)),
        },
        q_xi: None,
        k_q: None,
        delta_phi: &dphi,
    };
    let NormalFormDesign {
        controller: ctrl,
        report: _report,
        xi: xs,
    } = normal_form(Axis { n: nv }, spec, n, nx).unwrap();
    (ctrl, xs.p_xi)
}

/// A controller with its state, output buffer and trajectory, ready to step.
struct Rig<T: Real, M, N: Dim, P: Dim, NC: Dim>
where
    DefaultAllocator: LawDims<N, P, NC>,
{
    ctrl: Controller<T, M, N, P, NC>,
    state: ControllerState<T, P, NC>,
    theta0: OVector<T, P>,
    x_c0: OVector<T, NC>,
    out: StepOutput<T, N, P, NC>,
    inputs: Inputs<T>,
}

impl<T: Real, M: Model<T>, N: Dim, P: Dim, NC: Dim> Rig<T, M, N, P, NC>
where
    DefaultAllocator: LawDims<N, P, NC>,
{
    fn new(ctrl: Controller<T, M, N, P, NC>) -> Self {
        let inputs = Inputs::new(&ctrl);
        let n = ctrl.order();
        let theta0 = ctrl.theta_box().midpoint();
        let state = ctrl
            .initial_state(theta0.as_slice(), &inputs.x[..n], &inputs.y_d[..n])
            .unwrap();
        let x_c0 = state.x_c.clone();
        let out = ctrl.new_output();
        Self {
            ctrl,
            state,
            theta0,
            x_c0,
            out,
            inputs,
        }
    }

    /// One batch of steps from the initial state; returns Σu (kept alive).
    ///
    /// The harness is the bare batches' own: the state and the output
    /// buffer are locals of the batch (the bare formula's θ̂ is a local
    /// array), and the trajectory — a separate object — goes behind
    /// `black_box` every step, from which the step's slices are cut. (With
    /// the state inside the same struct as the black-boxed trajectory, the
    /// compiler must assume the state may change behind its back and reload
    /// it every step — an artefact the bare batches do not pay.)
    #[inline]
    fn batch(&mut self, use_table: bool) -> T {
        self.batch_mode::<false>(use_table)
    }

    /// [`Self::batch`] as a closed loop: the measurement of step k carries
    /// `0 · u_{k−1}` (a zero the compiler cannot see), so step k cannot
    /// start before step k − 1 has produced u — the latency a real-time loop
    /// pays, sensor to actuator. The bare batches get the same chain.
    #[inline]
    fn batch_chained(&mut self, use_table: bool) -> T {
        self.batch_mode::<true>(use_table)
    }

    #[inline(always)]
    fn batch_mode<const CHAIN: bool>(&mut self, use_table: bool) -> T {
        let mut state = self.state.clone();
        let mut out = self.out.clone();
        state.theta_hat.copy_from(&self.theta0);
        state.x_c.copy_from(&self.x_c0);
        let ts = cst::<T>(TS);
        let inputs = &self.inputs;
        let (n, p) = (inputs.n, inputs.p);
        let mut acc = T::zero();
        let zero = black_box(T::zero());
        let mut u = T::zero();
        let mut xb = [T::zero(); 3];
        for k in 0..BATCH {
            let inp = black_box(inputs);
            let x = &inp.x[k * n..(k + 1) * n];
            let x = if CHAIN {
                xb[..n].copy_from_slice(x);
                xb[0] += zero * u;
                &xb[..n]
            } else {
                x
            };
            let input = StepInput {
                t: inp.t[k],
                x,
                y_d: &inp.y_d[k * (n + 1)..(k + 1) * (n + 1)],
                phi_d: use_table.then(|| &inp.phi_d[k * p..(k + 1) * p]),
            };
            u = self.ctrl.step(&mut state, &input, ts, &mut out);
            acc += u;
        }
        assert_eq!(
            state.faults, 0,
            "a benchmarked step faulted: {:?}",
            out.status
        );
        self.state = state;
        self.out = out;
        acc
    }
}

// ---------------------------------------------------------------------------
// The bare formulas: the same u and θ̂ update, written out by hand, no
// abstraction, no input checks, fixed-size arrays.
// ---------------------------------------------------------------------------

/// Constants of the bare first-order DCARC.
struct BareFirst {
    theta_min: [f64; 4],
    theta_max: [f64; 4],
    theta_m: [f64; 4],
    gamma: [f64; 4],
    k_s1: f64,
    /// κ/ε, computed once (as dcarc does).
    kappa_eps: f64,
    delta: f64,
}

/// First-order DCARC (11)–(15): `u = ẋ_d − φ_dᵀθ̂ − k_s1 z − h tanh(0.2785 h z/ε)`,
/// `θ̂ ← clamp(θ̂ + T_s Γ φ_d z)`. `phi_d = None` ⇒ φ(x_d) computed here.
#[inline]
fn bare_first(
    c: &BareFirst,
    theta: &mut [f64; 4],
    x: f64,
    y_d: &[f64],
    phi_d: Option<&[f64]>,
    ts: f64,
) -> f64 {
    let x_d = y_d[0];
    let z = x - x_d;
    let phi = match phi_d {
        Some(r) => [r[0], r[1], r[2], r[3]],
        None => [1.0, (2.0 * x_d).sin(), x_d.cos(), (x_d / 0.05).tanh()],
    };
    let mut phi_theta = 0.0;
    for i in 0..4 {
        phi_theta += phi[i] * theta[i];
    }
    let alpha_f = y_d[1] - phi_theta;
    let alpha_s1 = -c.k_s1 * z;
    let mut h = c.delta;
    for i in 0..4 {
        h += phi[i].abs() * c.theta_m[i];
    }
    let alpha_s2 = -h * (c.kappa_eps * h * z).tanh();
    let u = alpha_f + alpha_s1 + alpha_s2;
    for i in 0..4 {
        theta[i] = (theta[i] + ts * c.gamma[i] * (phi[i] * z))
            .max(c.theta_min[i])
            .min(c.theta_max[i]);
    }
    u
}

/// Constants of the bare normal-form n = 2 DCARC with an integrator compensator.
struct BareN2 {
    theta_min: [f64; 3],
    theta_max: [f64; 3],
    theta_m: [f64; 3],
    gamma: [f64; 3],
    l1: f64,
    k_i: f64,
    /// `P_ξ B_ξ = [pb_c, pb_e]` with `x_ξ = [x_c, e_1]`.
    pb_c: f64,
    pb_e: f64,
    k_s1: f64,
    /// κ/ε, computed once (as dcarc does).
    kappa_eps: f64,
    delta: f64,
}

/// Normal form n = 2, (25) and (33): `ξ = k_I x_c + l_1 e_1 + e_2`,
/// `u = ÿ_d − φ_dᵀθ̂ − k_s1 ξ − k_I e_1 − l_1 e_2 − (pb_c x_c + pb_e e_1) − h tanh(0.2785 h ξ/ε)`,
/// `θ̂ ← clamp(θ̂ + T_s Γ φ_d ξ)`, `x_c ← x_c + T_s e_1`.
#[inline]
fn bare_n2(
    c: &BareN2,
    theta: &mut [f64; 3],
    x_c: &mut f64,
    x: &[f64],
    y_d: &[f64],
    phi_d: Option<&[f64]>,
    ts: f64,
) -> f64 {
    let e1 = x[0] - y_d[0];
    let e2 = x[1] - y_d[1];
    let xi = c.k_i * *x_c + c.l1 * e1 + e2;
    let phi = match phi_d {
        Some(r) => [r[0], r[1], r[2]],
        None => [1.0, y_d[1], y_d[0].sin()],
    };
    let mut phi_theta = 0.0;
    for i in 0..3 {
        phi_theta += phi[i] * theta[i];
    }
    let alpha_f = y_d[2] - phi_theta;
    let alpha_s1 = -c.k_s1 * xi - c.k_i * e1 - c.l1 * e2 - (c.pb_c * *x_c + c.pb_e * e1);
    let mut h = c.delta;
    for i in 0..3 {
        h += phi[i].abs() * c.theta_m[i];
    }
    let alpha_s2 = -h * (c.kappa_eps * h * xi).tanh();
    let u = alpha_f + alpha_s1 + alpha_s2;
    for i in 0..3 {
        theta[i] = (theta[i] + ts * c.gamma[i] * (phi[i] * xi))
            .max(c.theta_min[i])
            .min(c.theta_max[i]);
    }
    *x_c += ts * e1;
    u
}

fn widths<const P: usize>(lo: &[f64; P], hi: &[f64; P]) -> [f64; P] {
    core::array::from_fn(|i| hi[i] - lo[i])
}

fn bare_first_consts(k_s1: f64) -> BareFirst {
    BareFirst {
        theta_min: FO_MIN,
        theta_max: FO_MAX,
        theta_m: widths(&FO_MIN, &FO_MAX),
        gamma: FO_GAMMA,
        k_s1,
        kappa_eps: 0.2785 / FO_EPS,
        delta: DELTA,
    }
}

/// A batch of the bare first-order formula; `CHAIN` as in `Rig::batch_chained`.
fn bare_first_batch<const CHAIN: bool>(
    c: &BareFirst,
    theta0: &[f64; 4],
    inp: &Inputs<f64>,
    table: bool,
) -> f64 {
    let mut theta = *theta0;
    let mut acc = 0.0;
    let zero = black_box(0.0);
    let mut u = 0.0;
    for k in 0..BATCH {
        let inp = black_box(inp);
        let y_d = &inp.y_d[k * 2..k * 2 + 2];
        let row = table.then(|| &inp.phi_d[k * 4..k * 4 + 4]);
        let x = if CHAIN { inp.x[k] + zero * u } else { inp.x[k] };
        u = bare_first(c, &mut theta, x, y_d, row, TS);
        acc += u;
    }
    acc + theta[0]
}

/// A batch of the bare n = 2 formula; `CHAIN` as in `Rig::batch_chained`.
fn bare_n2_batch<const CHAIN: bool>(
    c: &BareN2,
    theta0: &[f64; 3],
    x_c0: f64,
    inp: &Inputs<f64>,
    table: bool,
) -> f64 {
    let mut theta = *theta0;
    let mut x_c = x_c0;
    let mut acc = 0.0;
    let zero = black_box(0.0);
    let mut u = 0.0;
    let mut xb = [0.0; 2];
    for k in 0..BATCH {
        let inp = black_box(inp);
        let x = &inp.x[k * 2..k * 2 + 2];
        let x = if CHAIN {
            xb.copy_from_slice(x);
            xb[0] += zero * u;
            &xb[..]
        } else {
            x
        };
        let y_d = &inp.y_d[k * 3..k * 3 + 3];
        let row = table.then(|| &inp.phi_d[k * 3..k * 3 + 3]);
        u = bare_n2(c, &mut theta, &mut x_c, x, y_d, row, TS);
        acc += u;
    }
    acc + theta[0] + x_c
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * (1.0 + a.abs().max(b.abs()))
}

/// The bare first-order formula gives dcarc's u and θ̂ at every step (1e-12).
fn check_bare_first_order(rig: &mut Rig<f64, Trig, U1, U4, Const<0>>, c: &BareFirst) {
    for table in [false, true] {
        rig.state.theta_hat.copy_from(&rig.theta0);
        let mut theta: [f64; 4] = core::array::from_fn(|i| rig.theta0[i]);
        let tb = rig.inputs.table();
        for k in 0..BATCH {
            let input = rig.inputs.input(k, table.then_some(&tb));
            let u = rig.ctrl.step(&mut rig.state, &input, TS, &mut rig.out);
            let ub = bare_first(c, &mut theta, input.x[0], input.y_d, input.phi_d, TS);
            assert!(
                close(u, ub),
                "first order (table {table}) step {k}: u {u} vs bare {ub}"
            );
            for i in 0..4 {
                assert!(
                    close(rig.state.theta_hat[i], theta[i]),
                    "first order (table {table}) step {k}: theta_hat[{i}]"
                );
            }
        }
    }
}

/// The bare n = 2 formula gives dcarc's u, θ̂ and x_c at every step (1e-12).
fn check_bare_n2(rig: &mut Rig<f64, Axis, U2, U3, U1>, c: &BareN2) {
    for table in [false, true] {
        rig.state.theta_hat.copy_from(&rig.theta0);
        rig.state.x_c.copy_from(&rig.x_c0);
        let mut theta: [f64; 3] = core::array::from_fn(|i| rig.theta0[i]);
        let mut x_c = rig.x_c0[0];
        let tb = rig.inputs.table();
        for k in 0..BATCH {
            let input = rig.inputs.input(k, table.then_some(&tb));
            let u = rig.ctrl.step(&mut rig.state, &input, TS, &mut rig.out);
            let ub = bare_n2(c, &mut theta, &mut x_c, input.x, input.y_d, input.phi_d, TS);
            assert!(
                close(u, ub),
                "n = 2 (table {table}) step {k}: u {u} vs bare {ub}"
            );
            for i in 0..3 {
                assert!(
                    close(rig.state.theta_hat[i], theta[i]),
                    "n = 2 step {k}: theta_hat[{i}]"
                );
            }
            assert!(close(rig.state.x_c[0], x_c), "n = 2 step {k}: x_c");
        }
    }
}

// ---------------------------------------------------------------------------
// Benchmarks
// ---------------------------------------------------------------------------

macro_rules! bench_rig {
    ($group:expr, $name:expr, $rig:expr, $table:expr) => {{
        let mut rig = $rig;
        $group.bench_function($name, |b| b.iter(|| black_box(rig.batch($table))));
    }};
}

/// The first-order controllers for one scalar type and one kind of dimensions.
macro_rules! first_order_group {
    ($c:expr, $label:expr, $t:ty, $p:expr, $sized:expr) => {{
        let mut g = $c.benchmark_group(concat!("first_order/", $label));
        g.throughput(Throughput::Elements(BATCH as u64));
        let dc = DeltaPhi::Constant(cst::<$t>(FO_DPHI));
        use RegressorSource::{Desired, Measured};
        bench_rig!(
            g,
            "arc",
            Rig::new($sized(first::<$t, _>(Measured, true, dc, $p))),
            false
        );
        bench_rig!(
            g,
            "dcarc_online",
            Rig::new($sized(first::<$t, _>(Desired, true, dc, $p))),
            false
        );
        bench_rig!(
            g,
            "dcarc_table",
            Rig::new($sized(first::<$t, _>(Desired, true, dc, $p))),
            true
        );
        bench_rig!(
            g,
            "drc_table",
            Rig::new($sized(first::<$t, _>(Desired, false, dc, $p))),
            true
        );
        bench_rig!(
            g,
            "dcarc_online_computed_delta_phi",
            Rig::new($sized(first::<$t, _>(
                Desired,
                true,
                DeltaPhi::Computed,
                $p
            ))),
            false
        );
        g.finish();
    }};
}

/// The normal-form controllers for one order, scalar type and kind of dimensions.
macro_rules! normal_form_group {
    ($c:expr, $label:expr, $t:ty, $n:expr, $p:expr, $nc:expr, $nx:expr) => {{
        let mut g = $c.benchmark_group($label);
        g.throughput(Throughput::Elements(BATCH as u64));
        use RegressorSource::{Desired, Measured};
        bench_rig!(
            g,
            "arc",
            Rig::new(normal::<$t, _, _, _, _>(Measured, $n, $p, $nc, $nx).0),
            false
        );
        bench_rig!(
            g,
            "dcarc_online",
            Rig::new(normal::<$t, _, _, _, _>(Desired, $n, $p, $nc, $nx).0),
            false
        );
        bench_rig!(
            g,
            "dcarc_table",
            Rig::new(normal::<$t, _, _, _, _>(Desired, $n, $p, $nc, $nx).0),
            true
        );
        g.finish();
    }};
}

/// The limit: dcarc against the bare formulas, f64, Const dimensions — the
/// first-order law on the transcendental regressor (so `arc` vs
/// `dcarc_table` here is claim (1)) and the n = 2 normal form.
fn limit(c: &mut Criterion) {
    let dc = DeltaPhi::Constant(FO_DPHI);
    let ctrl = first::<f64, _>(RegressorSource::Desired, true, dc, U4);
    let bare = bare_first_consts(ctrl.k_s1());
    let mut rig = Rig::new(ctrl);
    check_bare_first_order(&mut rig, &bare);
    let theta0: [f64; 4] = core::array::from_fn(|i| rig.theta0[i]);
    {
        let inputs = Inputs::<f64>::new(&rig.ctrl);
        let mut online = Rig::new(rig.ctrl.clone());
        let mut table = Rig::new(rig.ctrl.clone());
        let mut arc = Rig::new(first::<f64, _>(RegressorSource::Measured, true, dc, U4));
        common::paired(
            "first_order/f64/const",
            BATCH,
            &mut [
                ("bare_dcarc_online", &mut || {
                    bare_first_batch::<false>(&bare, &theta0, &inputs, false)
                }),
                ("dcarc_online", &mut || online.batch(false)),
                ("bare_dcarc_table", &mut || {
                    bare_first_batch::<false>(&bare, &theta0, &inputs, true)
                }),
                ("dcarc_table", &mut || table.batch(true)),
                ("arc", &mut || arc.batch(false)),
            ],
        );
        common::paired(
            "first_order/f64/const/closed_loop",
            BATCH,
            &mut [
                ("bare_dcarc_online", &mut || {
                    bare_first_batch::<true>(&bare, &theta0, &inputs, false)
                }),
                ("dcarc_online", &mut || online.batch_chained(false)),
                ("bare_dcarc_table", &mut || {
                    bare_first_batch::<true>(&bare, &theta0, &inputs, true)
                }),
                ("dcarc_table", &mut || table.batch_chained(true)),
                ("arc", &mut || arc.batch_chained(false)),
            ],
        );
    }

    let mut g = c.benchmark_group("limit_first_order/f64/const");
    g.throughput(Throughput::Elements(BATCH as u64));
    g.bench_function("bare_dcarc_online", |b| {
        b.iter(|| {
            black_box(bare_first_batch::<false>(
                &bare,
                &theta0,
                &rig.inputs,
                false,
            ))
        })
    });
    g.bench_function("bare_dcarc_table", |b| {
        b.iter(|| black_box(bare_first_batch::<false>(&bare, &theta0, &rig.inputs, true)))
    });
    g.bench_function("dcarc_online", |b| b.iter(|| black_box(rig.batch(false))));
    g.bench_function("dcarc_table", |b| b.iter(|| black_box(rig.batch(true))));
    bench_rig!(
        g,
        "arc",
        Rig::new(first::<f64, _>(RegressorSource::Measured, true, dc, U4)),
        false
    );
    g.finish();

    let (ctrl, p_xi) = normal::<f64, _, _, _, _>(RegressorSource::Desired, U2, U3, U1, U2);
    let bare = BareN2 {
        theta_min: NF_MIN,
        theta_max: NF_MAX,
        theta_m: widths(&NF_MIN, &NF_MAX),
        gamma: NF_GAMMA,
        l1: 3.0,
        k_i: NF_K_I,
        pb_c: p_xi[(0, 1)],
        pb_e: p_xi[(1, 1)],
        k_s1: ctrl.k_s1(),
        kappa_eps: 0.2785 / NF_EPS,
        delta: DELTA,
    };
    let mut rig = Rig::new(ctrl);
    check_bare_n2(&mut rig, &bare);
    let theta0: [f64; 3] = core::array::from_fn(|i| rig.theta0[i]);
    let x_c0 = rig.x_c0[0];
    {
        let inputs = Inputs::<f64>::new(&rig.ctrl);
        let mut online = Rig::new(rig.ctrl.clone());
        let mut table = Rig::new(rig.ctrl.clone());
        common::paired(
            "normal_form_n2/f64/const",
            BATCH,
            &mut [
                ("bare_dcarc_online", &mut || {
                    bare_n2_batch::<false>(&bare, &theta0, x_c0, &inputs, false)
                }),
                ("dcarc_online", &mut || online.batch(false)),
                ("bare_dcarc_table", &mut || {
                    bare_n2_batch::<false>(&bare, &theta0, x_c0, &inputs, true)
                }),
                ("dcarc_table", &mut || table.batch(true)),
            ],
        );
        common::paired(
            "normal_form_n2/f64/const/closed_loop",
            BATCH,
            &mut [
                ("bare_dcarc_online", &mut || {
                    bare_n2_batch::<true>(&bare, &theta0, x_c0, &inputs, false)
                }),
                ("dcarc_online", &mut || online.batch_chained(false)),
                ("bare_dcarc_table", &mut || {
                    bare_n2_batch::<true>(&bare, &theta0, x_c0, &inputs, true)
                }),
                ("dcarc_table", &mut || table.batch_chained(true)),
            ],
        );
    }
    let mut g = c.benchmark_group("limit_normal_form_n2/f64/const");
    g.throughput(Throughput::Elements(BATCH as u64));
    g.bench_function("bare_dcarc_online", |b| {
        b.iter(|| {
            black_box(bare_n2_batch::<false>(
                &bare,
                &theta0,
                x_c0,
                &rig.inputs,
                false,
            ))
        })
    });
    g.bench_function("bare_dcarc_table", |b| {
        b.iter(|| {
            black_box(bare_n2_batch::<false>(
                &bare,
                &theta0,
                x_c0,
                &rig.inputs,
                true,
            ))
        })
    });
    g.bench_function("dcarc_online", |b| b.iter(|| black_box(rig.batch(false))));
    g.bench_function("dcarc_table", |b| b.iter(|| black_box(rig.batch(true))));
    g.finish();
}

/// The PID baseline (`dcarc::pid`), f64 and f32, 1024-step batches along the
/// same reference as the other controllers.
fn pid_bench(c: &mut Criterion) {
    use dcarc::pid::{Pid, PidGains};
    fn group<T: Real>(c: &mut Criterion, name: &str) {
        let pid =
            Pid::new(PidGains::<T>::pole_placement(2, cst(20.0)).expect("rule")).expect("valid");
        let mut buf = [0.0; 3];
        let (y, yd): (Vec<T>, Vec<T>) = (0..BATCH)
            .map(|k| {
                reference(k as f64 * TS, &mut buf);
                (
                    cst::<T>(buf[0] + 0.01 * (13.0 * k as f64 * TS).sin()),
                    cst::<T>(buf[0]),
                )
            })
            .unzip();
        let mut g = c.benchmark_group(name);
        g.throughput(Throughput::Elements(BATCH as u64));
        g.bench_function("pid", |b| {
            b.iter(|| {
                let mut st = pid.initial_state(y[0]);
                let mut out = pid.new_output();
                let mut acc = T::zero();
                for k in 0..BATCH {
                    let input = StepInput {
                        t: T::zero(),
                        x: &[black_box(y[k])],
                        y_d: &yd[k..=k],
                        phi_d: None,
                    };
                    acc += pid.step(&mut st, &input, cst(TS), &mut out);
                }
                acc
            })
        });
        g.finish();
    }
    group::<f64>(c, "pid/f64");
    group::<f32>(c, "pid/f32");
}

fn controllers(c: &mut Criterion) {
    first_order_group!(c, "f64/const", f64, U4, core::convert::identity);
    first_order_group!(c, "f64/dyn", f64, Dyn(4), Controller::into_dyn);
    first_order_group!(c, "f32/const", f32, U4, core::convert::identity);
    first_order_group!(c, "f32/dyn", f32, Dyn(4), Controller::into_dyn);
    normal_form_group!(c, "normal_form_n2/f64/const", f64, U2, U3, U1, U2);
    normal_form_group!(
        c,
        "normal_form_n2/f64/dyn",
        f64,
        Dyn(2),
        Dyn(3),
        Dyn(1),
        Dyn(2)
    );
    normal_form_group!(c, "normal_form_n2/f32/const", f32, U2, U3, U1, U2);
    normal_form_group!(
        c,
        "normal_form_n2/f32/dyn",
        f32,
        Dyn(2),
        Dyn(3),
        Dyn(1),
        Dyn(2)
    );
    normal_form_group!(c, "normal_form_n3/f64/const", f64, U3, U3, U1, U3);
    normal_form_group!(
        c,
        "normal_form_n3/f64/dyn",
        f64,
        Dyn(3),
        Dyn(3),
        Dyn(1),
        Dyn(3)
    );
    normal_form_group!(c, "normal_form_n3/f32/const", f32, U3, U3, U1, U3);
    normal_form_group!(
        c,
        "normal_form_n3/f32/dyn",
        f32,
        Dyn(3),
        Dyn(3),
        Dyn(1),
        Dyn(3)
    );
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));
    targets = limit, controllers, pid_bench
}
criterion_main!(benches);
