//! The sampled-data loop: sample, step, log, hold and integrate (the order
//! of events is documented in the parent module).

use super::{check_divergence, Loop, Observer, Sensor, SimError};
use crate::integrate::{OdeSystem, Rk4};
use crate::plan::{Horizon, Sampling};

/// The plant alone under the held input (a sample interval).
struct Held<'r, L> {
    run: &'r mut L,
}

impl<L: Loop> OdeSystem for Held<'_, L> {
    fn rhs(&mut self, t: f64, x: &[f64], dx: &mut [f64]) {
        self.run.plant(t, x, dx);
    }
}

/// The desired-regressor table (Remark 2 (i)), filled ahead of the loop in
/// blocks, so memory stays bounded on long runs; each row is the kind's row
/// at exactly the `t_k = k·T_s` the loop uses.
struct Table {
    buf: Vec<f64>,
    row: usize,
    /// The sample of the block's first row (`usize::MAX`: none filled yet).
    start: usize,
}

impl Table {
    fn new(row: usize, block: usize) -> Self {
        Self {
            buf: vec![0.0; row * block],
            row,
            start: usize::MAX,
        }
    }

    /// The row of sample `k`, filling the block that starts at `k` first if
    /// `k` is outside the current one.
    fn row<L: Loop>(&mut self, run: &mut L, k: usize, ts: f64) -> &[f64] {
        let block = self.buf.len() / self.row.max(1);
        if self.start == usize::MAX || k >= self.start + block {
            for (j, r) in self.buf.chunks_exact_mut(self.row).enumerate() {
                run.table_row((k + j) as f64 * ts, r);
            }
            self.start = k;
        }
        let i = k - self.start;
        &self.buf[i * self.row..(i + 1) * self.row]
    }
}

/// Runs the samples `k = 0 … K−1` and the final row at `t_end`; returns the
/// number of plant right-hand-side evaluations (with the error if the run
/// stopped early).
pub(super) fn run<L: Loop, S>(
    run: &mut L,
    sampling: &Sampling<S>,
    h: &Horizon,
    obs: &mut dyn Observer<L::Quantity>,
) -> Result<u64, (SimError, u64)> {
    let mut rk4 = Rk4::new(run.plant_len());
    let result = samples(run, sampling, h, obs, &mut rk4);
    let rhs = rk4.rhs_evals();
    result.map(|()| rhs).map_err(|e| (e, rhs))
}

fn samples<L: Loop, S>(
    run: &mut L,
    sampling: &Sampling<S>,
    h: &Horizon,
    obs: &mut dyn Observer<L::Quantity>,
    rk4: &mut Rk4,
) -> Result<(), SimError> {
    let (t_end, bound, ts) = (h.t_end, h.divergence_bound, sampling.ts);
    // K samples cover [0, t_end]; when T_s does not divide t_end the last
    // hold interval is shortened so that the run ends exactly at t_end.
    let ratio = t_end / ts;
    let k_total = ((ratio - 1e-9 * ratio.max(1.0)).ceil() as u64).max(1);
    let decim = ((h.log_interval() / ts).round() as u64).max(1);
    let np = run.plant_len();
    let mut x = vec![0.0; np];
    run.initial_plant(&mut x);
    let mut meas = x.clone();
    let mut sensor = run.sensor(ts);
    let mut table = run.table().map(|(row, block)| Table::new(row, block));
    let sub = ts / sampling.substeps as f64;
    let mut t = 0.0;
    for k in 0..k_total {
        let tk = k as f64 * ts;
        // 1. sample
        sensor.measure(&x, &mut meas);
        // 2. reference and table row
        let row = table.as_mut().map(|tb| tb.row(run, k as usize, ts));
        run.reference(tk);
        // 3. the state the law uses, then the law and its discrete update
        run.before_step(tk, &x);
        run.step(tk, &meas, row, ts);
        // 4. metrics (every sample) and log (every m-th)
        run.observe(tk, &x, &meas, k.is_multiple_of(decim), obs)?;
        // 5. hold the input and integrate the plant over [t_k, t_{k+1}],
        // split at the kind's event
        let t_next = if k + 1 == k_total {
            t_end
        } else {
            (k + 1) as f64 * ts
        };
        t = tk;
        let mut held = Held { run: &mut *run };
        if let Some(te) = held.run.event_in(tk, t_next) {
            held.run.segment(t);
            rk4.integrate_to(&mut held, &mut t, &mut x, te, sub);
        }
        held.run.segment(t);
        rk4.integrate_to(&mut held, &mut t, &mut x, t_next, sub);
        // 6. divergence check
        check_divergence(t, &x, bound)?;
    }
    // Final row at t_end, with the law evaluated (not applied) there.
    run.final_point(t, &x, obs)
}
