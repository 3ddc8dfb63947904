//! The sensors of a single-input sampled run, per state entry (resolved
//! `[sensor]`, [`SensorPlan`]):
//!
//! ```text
//! y_i,k = Q(x_i(t_k) + w_i,k)        (Gaussian noise w, then quantisation Q), i = 1 … n
//! differentiate: y_j+1,k = (d_j,k − d_j,k−1) / T_s,  d_0 = y_1,k   (k ≥ 1; k = 0: the true x_j+1(0))
//! ```
//!
//! With input dynamics (43) the plant state is `[x | u]` and the measurement
//! of `u` is exact.

use super::plan::SensorPlan;
use crate::noise::{channel_noise, quantize, GaussianNoise};

/// The running sensors: noise streams and the differences' history.
#[derive(Debug, Clone)]
pub struct StateSensors {
    plan: SensorPlan,
    /// The order n (the measured entries; a longer state is copied).
    n: usize,
    ts: f64,
    noise: Vec<GaussianNoise>,
    /// The previous sample's measured x_1 and its differences.
    prev: Vec<f64>,
    started: bool,
}

impl StateSensors {
    /// Sensors of the `n` state entries sampled every `ts` seconds.
    pub fn new(plan: &SensorPlan, n: usize, ts: f64) -> Self {
        Self {
            noise: plan
                .noise_std
                .iter()
                .enumerate()
                .map(|(i, &s)| channel_noise(s, plan.seed, i as u64))
                .collect(),
            plan: plan.clone(),
            n,
            ts,
            prev: vec![f64::NAN; n],
            started: false,
        }
    }
}

impl crate::sim::Sensor for StateSensors {
    fn measure(&mut self, x: &[f64], y: &mut [f64]) {
        let (n, s) = (self.n, &self.plan);
        for i in 0..n {
            let noisy = if s.noise_std[i] > 0.0 {
                x[i] + self.noise[i].sample()
            } else {
                x[i]
            };
            y[i] = quantize(noisy, s.quantum[i]);
        }
        y[n..].copy_from_slice(&x[n..]);
        if s.differentiate {
            // x_{j+1} ≈ (d_j,k − d_j,k−1)/T_s, d_0 = measured x_1; at k = 0 the
            // true initial derivatives are used (the axis starts from a known state).
            let mut d = y[0];
            for j in 1..n {
                let next = if self.started {
                    (d - self.prev[j - 1]) / self.ts
                } else {
                    x[j]
                };
                self.prev[j - 1] = d;
                d = next;
                y[j] = d;
            }
        }
        self.started = true;
    }
}
