//! On-line time per controller call, measured in-process beside a study's runs (the
//! rigorous figures come from `cargo bench`).

use crate::plan::Timing;
use crate::scenario::PhiDSource;
use crate::sim::SimError;
use crate::siso::{LoopController, Setup};
use serde::Serialize;

/// On-line time of one controller call over the batches of
/// [`time_controller_step`], ns.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepTime {
    /// Median.
    pub median_ns: f64,
    /// First quartile.
    pub q1_ns: f64,
    /// Third quartile.
    pub q3_ns: f64,
}

/// Median on-line time of one controller call (ns), from `batches` batches
/// of `steps` calls at inputs along the reference, in the scenario's timing:
/// sampled scenarios time the core's `step` (law and discrete update, with a
/// table of φ_d when the scenario asks for one) at their `T_s`; continuous
/// scenarios time one evaluation of the continuous-time law (`evaluate`), the
/// work of one right-hand-side call. A quick in-process figure; the rigorous
/// ones come from `cargo bench`. Quartiles, not extremes, because a shared
/// machine preempts the odd batch. Fails if the controller's initial state
/// cannot be built.
pub fn time_controller_step(
    setup: &Setup,
    steps: usize,
    batches: usize,
) -> Result<StepTime, SimError> {
    use dcarc::StepInput;
    let n = setup.plan.order();
    let sampled = match &setup.plan.timing {
        Timing::Sampled(s) => Some(s.ts),
        Timing::Continuous(_) => None,
    };
    // Inputs are spaced by T_s (sampled) or by the logging interval
    // (continuous: only the points along the reference matter, no update is applied).
    let dt = sampled.unwrap_or(setup.plan.horizon.output_interval);
    let m = 512;
    let mut yd = vec![0.0; m * (n + 1)];
    let mut xs = vec![0.0; m * n];
    for k in 0..m {
        let t = k as f64 * dt;
        setup
            .reference
            .eval(t, &mut yd[k * (n + 1)..(k + 1) * (n + 1)]);
        for j in 0..n {
            // a small, varying tracking error
            xs[k * n + j] = yd[k * (n + 1) + j] + 1e-3 * ((k + j) as f64).sin();
        }
    }
    fn input_at<'a>(
        xs: &'a [f64],
        yd: &'a [f64],
        n: usize,
        t: f64,
        k: usize,
        phi_d: Option<&'a [f64]>,
    ) -> StepInput<'a, f64> {
        StepInput {
            t,
            x: &xs[k * n..(k + 1) * n],
            y_d: &yd[k * (n + 1)..(k + 1) * (n + 1)],
            phi_d,
        }
    }
    let input = |k: usize, phi_d| input_at(&xs, &yd, n, k as f64 * dt, k, phi_d);
    /// Times `batches` batches of `steps` calls of one controller (monomorphised:
    /// no indirect call per step); `row(k)` is the φ_d table row of input `k`.
    #[allow(clippy::too_many_arguments)]
    fn time<'a, C: for<'b> dcarc::SampledControl<f64, Input<'b> = StepInput<'b, f64>>>(
        ctrl: &C,
        mut state: C::State,
        sampled: Option<f64>,
        batches: usize,
        steps: usize,
        m: usize,
        input: impl Fn(usize, Option<&'a [f64]>) -> StepInput<'a, f64>,
        row: impl Fn(usize) -> Option<&'a [f64]>,
    ) -> Vec<f64> {
        let mut out = ctrl.new_output();
        let mut samples = Vec::with_capacity(batches);
        for _ in 0..batches {
            let start = std::time::Instant::now();
            for i in 0..steps {
                let k = i % m;
                let inp = input(k, row(k));
                match sampled {
                    Some(ts) => {
                        ctrl.step(&mut state, std::hint::black_box(&inp), ts, &mut out);
                    }
                    None => ctrl.evaluate(&state, std::hint::black_box(&inp), &mut out),
                }
            }
            samples.push(start.elapsed().as_secs_f64() * 1e9 / steps as f64);
        }
        samples
    }
    let samples = match &setup.controller {
        LoopController::Law(ctrl) => {
            let p = ctrl.num_params();
            let use_table = matches!(
                &setup.plan.timing,
                Timing::Sampled(s) if s.phi_d == PhiDSource::Table
            );
            let mut table = vec![0.0; m * p];
            for k in 0..m {
                ctrl.desired_regressor(
                    &yd[k * (n + 1)..(k + 1) * (n + 1)],
                    &mut table[k * p..(k + 1) * p],
                );
            }
            let state = ctrl
                .initial_state(&setup.theta_hat0, &xs[..n], &yd[..n])
                .map_err(|e| SimError::InitialState(e.to_string()))?;
            let table = &table;
            let row = |k: usize| use_table.then(|| &table[k * p..(k + 1) * p]);
            time(ctrl, state, sampled, batches, steps, m, input, row)
        }
        LoopController::Pid(pid) => {
            let state = pid.initial_state(xs[0]);
            time(pid, state, sampled, batches, steps, m, input, |_| None)
        }
    };
    Ok(quartiles(samples))
}

/// One controller's on-line time per call, ns (a row of `timing.csv`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StepTiming {
    /// The controller's name in the study.
    pub controller: String,
    /// Median over the batches.
    pub ns_per_step_median: f64,
    /// First quartile.
    pub ns_per_step_q1: f64,
    /// Third quartile.
    pub ns_per_step_q3: f64,
}

/// Per-controller step timing.
pub type Timings = Vec<StepTiming>;

/// Median on-line time of one manipulator controller call (ns), as
/// [`time_controller_step`] does for a single-input one: sampled scenarios time
/// the core's `ArmController::step` (the law and the projected update, with the
/// `Y_d` row from a table filled ahead when the scenario says `y_d = "table"`) at
/// their `T_s`; continuous ones time one `evaluate`. Inputs are 512 points along
/// the reference with a small varying tracking error, as firmware sees them.
pub fn time_arm_step(
    setup: &crate::arm::ArmSetup,
    steps: usize,
    batches: usize,
) -> Result<StepTime, SimError> {
    use crate::arm::reference::JointTargets;
    let plan = &setup.plan;
    let (n, p) = (plan.joints(), plan.num_params());
    let (sampled, use_table) = match &plan.timing {
        Timing::Sampled(s) => (Some(s.ts), s.phi_d == PhiDSource::Table),
        _ => (None, false),
    };
    let dt = sampled.unwrap_or(plan.horizon.output_interval);
    let m = 512;
    let ctrl = &setup.controller;
    let mut at = JointTargets::new(n);
    let (mut q, mut dq, mut q_d, mut dq_d, mut ddq_d) = (
        vec![0.0; m * n],
        vec![0.0; m * n],
        vec![0.0; m * n],
        vec![0.0; m * n],
        vec![0.0; m * n],
    );
    let mut table = vec![0.0; if use_table { m * n * p } else { 0 }];
    for k in 0..m {
        setup.reference.eval(k as f64 * dt, &mut at);
        let r = k * n..(k + 1) * n;
        q_d[r.clone()].copy_from_slice(&at.q);
        dq_d[r.clone()].copy_from_slice(&at.dq);
        ddq_d[r.clone()].copy_from_slice(&at.ddq);
        for i in 0..n {
            // a small, varying tracking error
            q[k * n + i] = at.q[i] + 1e-3 * ((k + i) as f64).sin();
            dq[k * n + i] = at.dq[i] + 1e-2 * ((k + 2 * i) as f64).cos();
        }
        if use_table {
            ctrl.desired_regressor(
                &at.q,
                &at.dq,
                &at.ddq,
                &mut table[k * n * p..(k + 1) * n * p],
            );
        }
    }
    let theta_hat0 = plan
        .controller
        .law
        .adaptation()
        .map(|a| a.theta_hat0.as_slice());
    let mut state = ctrl
        .initial_state(theta_hat0)
        .map_err(|e| SimError::InitialState(e.to_string()))?;
    let mut out = ctrl.new_output();
    let mut samples = Vec::with_capacity(batches);
    for _ in 0..batches {
        let start = std::time::Instant::now();
        for i in 0..steps {
            let k = i % m;
            let r = k * n..(k + 1) * n;
            let input = dcarc::arm::ArmInput {
                t: k as f64 * dt,
                q: &q[r.clone()],
                dq: &dq[r.clone()],
                q_d: &q_d[r.clone()],
                dq_d: &dq_d[r.clone()],
                ddq_d: &ddq_d[r],
                y_d: use_table.then(|| &table[k * n * p..(k + 1) * n * p]),
            };
            match sampled {
                Some(ts) => ctrl.step(&mut state, std::hint::black_box(&input), ts, &mut out),
                None => ctrl.evaluate(&state, std::hint::black_box(&input), &mut out),
            }
        }
        samples.push(start.elapsed().as_secs_f64() * 1e9 / steps as f64);
    }
    Ok(quartiles(samples))
}

/// The median and quartiles of per-batch times.
fn quartiles(mut samples: Vec<f64>) -> StepTime {
    samples.sort_by(f64::total_cmp);
    let q = |f: f64| samples[((samples.len() - 1) as f64 * f).round() as usize];
    StepTime {
        median_ns: q(0.5),
        q1_ns: q(0.25),
        q3_ns: q(0.75),
    }
}

/// The on-line times per call (ns) of several designed controllers, their batches
/// interleaved: batch b of every controller runs before batch b + 1 of any, so that a
/// slow spell of a shared machine falls on all of them alike. Each batch is one call of
/// [`time_controller_step`] or [`time_arm_step`] with `steps` calls.
pub fn time_interleaved(
    setups: &[crate::any::Setup],
    steps: usize,
    batches: usize,
) -> Result<Vec<StepTime>, String> {
    let mut samples = vec![Vec::with_capacity(batches); setups.len()];
    for _ in 0..batches {
        for (s, out) in setups.iter().zip(samples.iter_mut()) {
            let t = time_any(s, steps, 1).map_err(|e| e.to_string())?;
            out.push(t.median_ns);
        }
    }
    Ok(samples.into_iter().map(quartiles).collect())
}

/// The on-line time per call of controller `ci` of a study (its first condition,
/// repetition 0), single-input or manipulator; `steps` calls per batch.
pub fn time_study_controller(
    study: &super::Study,
    ci: usize,
    steps: usize,
    batches: usize,
) -> Result<StepTime, String> {
    let cond = &study.spec.conditions[0].set;
    let setup = study
        .plan(ci, cond, 0)
        .and_then(crate::any::Setup::from_plan)
        .map_err(|e| e.to_string())?;
    time_any(&setup, steps, batches).map_err(|e| e.to_string())
}

/// The step time of a designed controller of any kind.
fn time_any(s: &crate::any::Setup, steps: usize, batches: usize) -> Result<StepTime, SimError> {
    match s {
        crate::any::Setup::Siso(s) => time_controller_step(s, steps, batches),
        crate::any::Setup::Arm(s) => time_arm_step(s, steps, batches),
    }
}
