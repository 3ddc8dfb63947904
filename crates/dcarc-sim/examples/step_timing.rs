//! The Rust side of `bench/python/bench.py`: one controller `step` of a
//! scenario file, timed in-process, for the ratio "Python `Controller.step` /
//! the same step in Rust".
//!
//! ```text
//! cargo run --release -p dcarc-sim --example step_timing -- <scenario.toml> <steps> <repetitions> [dt]
//! ```
//!
//! The controller is the one `dcarc.Scenario.controller()` wraps (the
//! scenario's designed [`dcarc_sim::sim::LoopController::Law`], `Dyn` sizes, or
//! the manipulator's `DArmController`), started from the same state
//! (θ̂(0) of the scenario, ξ(0) from `x0`, `y_d(0)`), stepped with the
//! scenario's `T_s` (or `dt` for a continuous scenario, as `step(..., dt=…)`)
//! along the same inputs bench.py feeds the Python side:
//! at `t_k = k T_s` the reference of the scenario and
//! - single-input: `x = y_d(t_k) + 0.01 sin(2π t_k)` (plus `y_d^(i)` for `x_{i+1}`, n ≥ 2),
//! - manipulator: `q_j = q_d,j(t_k) + 0.01 sin(2π t_k + j)`, `q̇ = q̇_d`,
//!
//! with φ_d / Y_d computed on-line (no table passed), as `ctrl.step(t, x, y_d)`
//! does. The inputs are precomputed; each repetition times the whole batch of
//! `steps` steps from a fresh copy of the initial state.
//!
//! Prints one JSON object: `ns_per_step` of each repetition, their median, and
//! `checksum`, the sum of every `u` (or every τ entry) of the last repetition,
//! which bench.py compares with the Python side's (the same work was timed).

use dcarc::arm::ArmInput;
use dcarc::StepInput;
use dcarc_sim::arm::reference::JointTargets;
use dcarc_sim::arm::ArmSetup;
use dcarc_sim::plan::Timing;
use dcarc_sim::siso::Setup;
use std::f64::consts::PI;
use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if !(3..=4).contains(&args.len()) {
        eprintln!("usage: step_timing <scenario.toml> <steps> <repetitions> [dt]");
        std::process::exit(2);
    }
    let path = Path::new(&args[0]);
    let steps: usize = args[1].parse().expect("steps: a positive integer");
    let reps: usize = args[2].parse().expect("repetitions: a positive integer");
    let dt: Option<f64> = args.get(3).map(|s| s.parse().expect("dt: a number"));
    let plan = dcarc_sim::Plan::from_file(path).unwrap_or_else(|e| fail(e));
    let (kind, (ns, checksum)) = match plan {
        dcarc_sim::Plan::Arm(plan) => {
            let setup = ArmSetup::from_plan(*plan).unwrap_or_else(|e| fail(e));
            ("manipulator", time_arm(&setup, steps, reps, dt))
        }
        dcarc_sim::Plan::Siso(plan) => {
            let setup = Setup::from_plan(*plan).unwrap_or_else(|e| fail(e));
            ("single_input", time_siso(&setup, steps, reps, dt))
        }
    };
    let mut sorted = ns.clone();
    sorted.sort_by(f64::total_cmp);
    let median = sorted[sorted.len() / 2];
    println!(
        "{{\"kind\": \"{kind}\", \"steps\": {steps}, \"repetitions\": {reps}, \
         \"ns_per_step\": {ns:?}, \"median_ns_per_step\": {median}, \"checksum\": {checksum:e}}}"
    );
}

fn fail(e: impl std::fmt::Display) -> ! {
    eprintln!("error: {e}");
    std::process::exit(3);
}

/// The sampled-data steps of a single-input scenario's law.
fn time_siso(setup: &Setup, steps: usize, reps: usize, dt: Option<f64>) -> (Vec<f64>, f64) {
    let ctrl = setup
        .controller
        .law()
        .unwrap_or_else(|| fail("not an ARC-family law (pid has no Controller in Python)"));
    let ts = match (&setup.plan.timing, dt) {
        (Timing::Sampled(s), _) => s.ts,
        (_, Some(dt)) => dt,
        _ => fail("a continuous scenario has no sample period: pass dt"),
    };
    let n = setup.plan.order();
    let mut yd0 = vec![0.0; n + 1];
    setup.reference.eval(0.0, &mut yd0);
    let state0 = ctrl
        .initial_state(&setup.theta_hat0, &setup.plan.plant.x0, &yd0[..n])
        .unwrap_or_else(|e| fail(e));
    // Inputs: y_d and its derivatives, x = y_d + offset (first entry only).
    let mut yd = vec![0.0; steps * (n + 1)];
    let mut x = vec![0.0; steps * n];
    for k in 0..steps {
        let t = k as f64 * ts;
        let row = &mut yd[k * (n + 1)..(k + 1) * (n + 1)];
        setup.reference.eval(t, row);
        x[k * n..(k + 1) * n].copy_from_slice(&row[..n]);
        x[k * n] += 0.01 * (2.0 * PI * t).sin();
    }
    let mut out = ctrl.new_output();
    let mut ns = Vec::with_capacity(reps);
    let mut sum = 0.0;
    for _ in 0..reps {
        let mut state = state0.clone();
        sum = 0.0;
        let start = Instant::now();
        for k in 0..steps {
            let input = StepInput {
                t: k as f64 * ts,
                x: &x[k * n..(k + 1) * n],
                y_d: &yd[k * (n + 1)..(k + 1) * (n + 1)],
                phi_d: None,
            };
            sum += ctrl.step(&mut state, black_box(&input), ts, &mut out);
        }
        ns.push(start.elapsed().as_nanos() as f64 / steps as f64);
        black_box(&state);
    }
    (ns, sum)
}

/// The sampled-data steps of a manipulator scenario's law.
fn time_arm(setup: &ArmSetup, steps: usize, reps: usize, dt: Option<f64>) -> (Vec<f64>, f64) {
    let ctrl = &setup.controller;
    let ts = match (&setup.plan.timing, dt) {
        (Timing::Sampled(s), _) => s.ts,
        (_, Some(dt)) => dt,
        _ => fail("a continuous scenario has no sample period: pass dt"),
    };
    let c = &setup.plan.controller;
    let theta_hat0 = c.law.adaptation().map(|a| a.theta_hat0.clone());
    let state0 = ctrl
        .initial_state(theta_hat0.as_deref())
        .unwrap_or_else(|e| fail(e));
    let n = ctrl.joints();
    // Inputs: per step q, dq, q_d, dq_d, ddq_d (5 n numbers).
    let mut inp = vec![0.0; steps * 5 * n];
    let mut tgt = JointTargets::new(n);
    for k in 0..steps {
        let t = k as f64 * ts;
        setup.reference.eval(t, &mut tgt);
        let row = &mut inp[k * 5 * n..(k + 1) * 5 * n];
        for j in 0..n {
            row[j] = tgt.q[j] + 0.01 * (2.0 * PI * t + j as f64).sin();
            row[n + j] = tgt.dq[j];
            row[2 * n + j] = tgt.q[j];
            row[3 * n + j] = tgt.dq[j];
            row[4 * n + j] = tgt.ddq[j];
        }
    }
    let mut out = ctrl.new_output();
    let mut ns = Vec::with_capacity(reps);
    let mut sum = 0.0;
    for _ in 0..reps {
        let mut state = state0.clone();
        sum = 0.0;
        let start = Instant::now();
        for k in 0..steps {
            let row = &inp[k * 5 * n..(k + 1) * 5 * n];
            let input = ArmInput {
                t: k as f64 * ts,
                q: &row[..n],
                dq: &row[n..2 * n],
                q_d: &row[2 * n..3 * n],
                dq_d: &row[3 * n..4 * n],
                ddq_d: &row[4 * n..],
                y_d: None,
            };
            ctrl.step(&mut state, black_box(&input), ts, &mut out);
            sum += out.tau.iter().sum::<f64>();
        }
        ns.push(start.elapsed().as_nanos() as f64 / steps as f64);
        black_box(&state);
    }
    (ns, sum)
}
