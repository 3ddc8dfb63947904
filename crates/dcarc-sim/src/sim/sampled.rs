//! The sampled-data loop: sample, step, log, hold and integrate (the order
//! of events is documented in the parent module).

use super::plant::HeldPlant;
use super::{check_divergence, Observer, Run, SimError};
use crate::integrate::Rk4;
use crate::noise::{quantize, GaussianNoise};
use crate::plan::Sampling;
use crate::scenario::PhiDSource;
use crate::sim::LoopController;

/// The φ_d table (Remark 2 (i)) is filled ahead of the loop in blocks of
/// this many samples, so memory stays bounded on long runs.
const TABLE_BLOCK: usize = 1 << 14;

/// Runs the samples `k = 0 … K−1` and the final row at `t_end`; returns the
/// number of plant right-hand-side evaluations (with the error if the run
/// stopped early).
pub(super) fn run(
    run: &mut Run<'_>,
    sampling: &Sampling,
    x: Vec<f64>,
    obs: &mut dyn Observer,
) -> Result<u64, (SimError, u64)> {
    let mut rk4 = Rk4::new(run.nz);
    let result = samples(run, sampling, x, obs, &mut rk4);
    let rhs = rk4.rhs_evals();
    result.map(|()| rhs).map_err(|e| (e, rhs))
}

fn samples(
    run: &mut Run<'_>,
    sampling: &Sampling,
    mut x: Vec<f64>,
    obs: &mut dyn Observer,
    rk4: &mut Rk4,
) -> Result<(), SimError> {
    let setup = run.setup;
    let h = &setup.plan.horizon;
    let (t_end, bound) = (h.t_end, h.divergence_bound);
    let (n, nz, p) = (run.n, run.nz, setup.plan.num_params());
    let ts = sampling.ts;
    // K samples cover [0, t_end]; when T_s does not divide t_end the last
    // hold interval is shortened so that the run ends exactly at t_end.
    let ratio = t_end / ts;
    let k_total = ((ratio - 1e-9 * ratio.max(1.0)).ceil() as u64).max(1);
    let decim = ((h.log_interval() / ts).round() as u64).max(1);
    let sensor = &sampling.sensor;
    let mut noise: Vec<GaussianNoise> = sensor
        .noise_std
        .iter()
        .enumerate()
        .map(|(i, &s)| {
            GaussianNoise::new(
                s,
                sensor
                    .seed
                    .wrapping_mul(0x9E37_79B9_7F4A_7C15)
                    .wrapping_add(i as u64),
            )
        })
        .collect();
    // Each table row is φ(x_d(t_k)) at exactly the t_k = k·T_s the loop uses.
    let table_ctrl = match (&setup.controller, sampling.phi_d) {
        (LoopController::Law(ctrl), PhiDSource::Table) => Some(ctrl),
        _ => None,
    };
    let mut table = table_ctrl.map(|_| (vec![0.0; TABLE_BLOCK * p], usize::MAX));
    let mut table_scratch = vec![0.0; n + 2];
    // With input dynamics the measured u (last entry) is exact.
    let mut y_meas = x.clone();
    // Differencing: history of the measured x_1 (and of its differences).
    let mut prev = vec![f64::NAN; n];
    let mut t = 0.0;
    for k in 0..k_total {
        let tk = k as f64 * ts;
        // 1. sample
        for i in 0..n {
            let noisy = if sensor.noise_std[i] > 0.0 {
                x[i] + noise[i].sample()
            } else {
                x[i]
            };
            y_meas[i] = quantize(noisy, sensor.quantum[i]);
        }
        y_meas[n..nz].copy_from_slice(&x[n..nz]);
        if sensor.differentiate {
            // x_{j+1} ≈ (d_j,k − d_j,k−1)/T_s, d_0 = measured x_1; at k = 0 the
            // true initial derivatives are used (the axis starts from a known state).
            let mut d = y_meas[0];
            for j in 1..n {
                let next = if k == 0 { x[j] } else { (d - prev[j - 1]) / ts };
                prev[j - 1] = d;
                d = next;
                y_meas[j] = d;
            }
        }
        // 2. reference and table row
        let row = match (&mut table, table_ctrl) {
            (Some((buf, start)), Some(ctrl)) => {
                let k = k as usize;
                if *start == usize::MAX || k >= *start + TABLE_BLOCK {
                    for (j, r) in buf.chunks_exact_mut(p).enumerate() {
                        let tj = (k + j) as f64 * ts;
                        setup.reference.eval(tj, &mut table_scratch[..n + 1]);
                        ctrl.desired_regressor(&table_scratch[..n + 1], r);
                    }
                    *start = k;
                }
                let i = k - *start;
                Some(&buf[i * p..(i + 1) * p])
            }
            _ => None,
        };
        run.reference(tk);
        // V and θ̂ of the row come from the state the law uses, before its update.
        let v = run.observe_state(tk, &x);
        // 3. law and discrete update: the core's step
        run.ctrl
            .step(tk, &y_meas, &run.y_d, row, ts, &mut run.terms);
        run.evals += 1;
        // 4. log and metrics
        run.record(tk, &x, &y_meas, v, true, k.is_multiple_of(decim), obs)?;
        // 5. hold u_k (v_k with input dynamics) and integrate the plant over [t_k, t_{k+1}]
        let u = run.drive();
        let mut held = HeldPlant {
            plant: &mut run.plant,
            u,
        };
        t = tk;
        let t_next = if k + 1 == k_total {
            t_end
        } else {
            (k + 1) as f64 * ts
        };
        rk4.integrate_to(
            &mut held,
            &mut t,
            &mut x,
            t_next,
            ts / sampling.substeps as f64,
        );
        // 6. divergence check
        check_divergence(t, &x, bound)?;
    }
    // Final row at t_end, with the law evaluated (not applied) there.
    let xs = x.clone();
    run.evaluate_and_record(t, &xs, true, obs)
}
