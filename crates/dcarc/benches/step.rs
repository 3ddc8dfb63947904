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
//!
//! Files: `step/rig.rs` (the controllers under test, the trajectory, the
//! batch runner), `step/bare.rs` (the bare formulas and their checks), this
//! file (the benchmark groups).

// Index loops mirror the subscripts of the equations (as in the crate itself);
// `normal` returns the controller with P_ξ for the bare formula's constants.
#![allow(clippy::needless_range_loop, clippy::type_complexity)]

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use dcarc::nalgebra::{Dyn, U1, U2, U3, U4};
use dcarc::scalar::c as cst;
use dcarc::{Controller, DeltaPhi, Real, RegressorSource, StepInput};
use std::hint::black_box;

mod common;
use std::time::Duration;

#[path = "step/bare.rs"]
mod bare;
#[path = "step/rig.rs"]
mod rig;
use bare::{
    bare_first_batch, bare_first_consts, bare_n2_batch, check_bare_first_order, check_bare_n2,
    widths, BareN2,
};
use rig::{
    first, normal, reference, Inputs, Rig, BATCH, DELTA, FO_DPHI, NF_EPS, NF_GAMMA, NF_K_I, NF_MAX,
    NF_MIN, TS,
};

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
