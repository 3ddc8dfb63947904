//! Joint sensors of the sampled loop: encoders, velocity estimation and
//! additive noise (the noise and quantisation models of [`crate::noise`]).
//!
//! | code name | symbol | meaning |
//! |-----------|--------|---------|
//! | `quantum[i]` | `Δq_i` | encoder step: `2π / counts` (revolute) or `1 / counts` (prismatic) |
//! | `noise_q[i]`, `noise_dq[i]` | `σ` | standard deviations of additive Gaussian noise |
//! | `alpha` | `a = e^{−2π f_c T_s}` | the pole of the discrete first-order velocity filter |
//!
//! At sample `k`, per joint `i`:
//!
//! ```text
//! q_m,k  = Q(q(t_k) + w_k)                                    (noise, then quantisation)
//! exact:      q̇_m,k = q̇(t_k) + w'_k
//! difference: q̇_m,k = (q_m,k − q_m,k−1) / T_s + w'_k
//! filter:     v_k = a v_{k−1} + (1 − a)(q_m,k − q_m,k−1) / T_s,   q̇_m,k = v_k + w'_k
//! ```
//!
//! At `k = 0` the difference and the filter start from the true `q̇(0)`
//! (the axis starts from a known state, as the single-input differencing
//! does).

use crate::noise::{channel_noise, quantize, GaussianNoise};

/// How the controller gets joint velocities (resolved `sensor.velocity`).
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum Velocity {
    /// The true q̇ (continuous mode always).
    Exact,
    /// Backward difference of the measured positions.
    Difference,
    /// The difference through `a v_{k−1} + (1 − a) d_k`, `a = e^{−2π f_c T_s}`.
    Filter {
        /// Corner frequency f_c, Hz.
        cutoff_hz: f64,
    },
}

/// The resolved sensor table: per joint (default: exact, noiseless).
#[derive(Debug, Clone, PartialEq)]
pub struct ArmSensor {
    /// Encoder step per joint, rad or m (0: none).
    pub quantum: Vec<f64>,
    /// Velocity measurement.
    pub velocity: Velocity,
    /// σ of the noise on q, per joint.
    pub noise_q: Vec<f64>,
    /// σ of the noise on the measured q̇, per joint.
    pub noise_dq: Vec<f64>,
    /// Seed of the noise generators.
    pub seed: u64,
}

impl ArmSensor {
    /// Exact sensing of `n` joints.
    pub fn exact(n: usize) -> Self {
        Self {
            quantum: vec![0.0; n],
            velocity: Velocity::Exact,
            noise_q: vec![0.0; n],
            noise_dq: vec![0.0; n],
            seed: 0,
        }
    }

    /// `true` when the controller sees the true q and q̇.
    pub fn is_exact(&self) -> bool {
        self.velocity == Velocity::Exact
            && self.quantum.iter().all(|&q| q == 0.0)
            && self.noise_q.iter().all(|&s| s == 0.0)
            && self.noise_dq.iter().all(|&s| s == 0.0)
    }

    /// The encoder step of `counts` per revolution (`revolute`) or per metre.
    pub fn quantum_of(counts: f64, revolute: bool) -> f64 {
        if counts == 0.0 {
            0.0
        } else if revolute {
            2.0 * std::f64::consts::PI / counts
        } else {
            1.0 / counts
        }
    }
}

/// The running sensors (state of the difference and the filter, noise streams).
#[derive(Debug, Clone)]
pub struct JointSensors {
    spec: ArmSensor,
    ts: f64,
    alpha: f64,
    noise_q: Vec<GaussianNoise>,
    noise_dq: Vec<GaussianNoise>,
    prev_q: Vec<f64>,
    filt: Vec<f64>,
    started: bool,
}

impl JointSensors {
    /// Sensors sampled every `ts` seconds.
    pub fn new(spec: &ArmSensor, ts: f64) -> Self {
        let n = spec.quantum.len();
        // Channels: q_i is i, q̇_i is 2^32 + i.
        let stream = |base: u64, i: usize, std: f64| channel_noise(std, spec.seed, base + i as u64);
        let alpha = match spec.velocity {
            Velocity::Filter { cutoff_hz } => (-2.0 * std::f64::consts::PI * cutoff_hz * ts).exp(),
            _ => 0.0,
        };
        Self {
            noise_q: (0..n).map(|i| stream(0, i, spec.noise_q[i])).collect(),
            noise_dq: (0..n)
                .map(|i| stream(1 << 32, i, spec.noise_dq[i]))
                .collect(),
            spec: spec.clone(),
            ts,
            alpha,
            prev_q: vec![0.0; n],
            filt: vec![0.0; n],
            started: false,
        }
    }

    /// Measures the true `(q, dq)` into `(q_m, dq_m)`; allocation-free.
    pub fn measure_joints(&mut self, q: &[f64], dq: &[f64], q_m: &mut [f64], dq_m: &mut [f64]) {
        let s = &self.spec;
        for i in 0..q.len() {
            let noisy = if s.noise_q[i] > 0.0 {
                q[i] + self.noise_q[i].sample()
            } else {
                q[i]
            };
            q_m[i] = quantize(noisy, s.quantum[i]);
            let v = match s.velocity {
                Velocity::Exact => dq[i],
                Velocity::Difference if !self.started => dq[i],
                Velocity::Difference => (q_m[i] - self.prev_q[i]) / self.ts,
                Velocity::Filter { .. } => {
                    self.filt[i] = if self.started {
                        let d = (q_m[i] - self.prev_q[i]) / self.ts;
                        self.alpha * self.filt[i] + (1.0 - self.alpha) * d
                    } else {
                        dq[i]
                    };
                    self.filt[i]
                }
            };
            dq_m[i] = if s.noise_dq[i] > 0.0 {
                v + self.noise_dq[i].sample()
            } else {
                v
            };
            self.prev_q[i] = q_m[i];
        }
        self.started = true;
    }
}

impl crate::sim::Sensor for JointSensors {
    /// `x = [q | q̇]` in, `y = [q_m | q̇_m]` out.
    fn measure(&mut self, x: &[f64], y: &mut [f64]) {
        let n = x.len() / 2;
        let (q_m, dq_m) = y.split_at_mut(n);
        self.measure_joints(&x[..n], &x[n..], q_m, dq_m);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn encoder_steps_from_counts() {
        // 2^17 counts per revolution: 2π / 131072 = 4.7937e-5 rad.
        let q = ArmSensor::quantum_of(131_072.0, true);
        assert!((q - 4.793_689_962_142_687e-5).abs() < 1e-18);
        // 1 µm encoder: 1e6 counts per metre.
        assert_eq!(ArmSensor::quantum_of(1e6, false), 1e-6);
        assert_eq!(ArmSensor::quantum_of(0.0, true), 0.0);
    }

    #[test]
    fn quantised_positions_and_their_differences() {
        let spec = ArmSensor {
            quantum: vec![0.25, 0.0],
            velocity: Velocity::Difference,
            ..ArmSensor::exact(2)
        };
        let mut s = JointSensors::new(&spec, 0.1);
        let (mut q, mut dq) = ([0.0; 2], [0.0; 2]);
        // k = 0: q = (0.37, 1.0) -> (0.25, 1.0); the true q̇ is used.
        s.measure_joints(&[0.37, 1.0], &[3.0, 4.0], &mut q, &mut dq);
        assert_eq!((q, dq), ([0.25, 1.0], [3.0, 4.0]));
        // k = 1: q = (0.63, 1.5) -> (0.75, 1.5); differences (0.75-0.25)/0.1, (1.5-1)/0.1.
        s.measure_joints(&[0.63, 1.5], &[0.0, 0.0], &mut q, &mut dq);
        assert_eq!(q, [0.75, 1.5]);
        assert!((dq[0] - 5.0).abs() < 1e-12 && (dq[1] - 5.0).abs() < 1e-12);
    }

    #[test]
    fn the_filter_is_a_first_order_lag_of_the_difference() {
        let spec = ArmSensor {
            velocity: Velocity::Filter { cutoff_hz: 10.0 },
            ..ArmSensor::exact(1)
        };
        let ts = 1e-3;
        let a = (-2.0 * std::f64::consts::PI * 10.0 * ts).exp();
        let mut s = JointSensors::new(&spec, ts);
        let (mut q, mut dq) = ([0.0], [0.0]);
        s.measure_joints(&[0.0], &[0.0], &mut q, &mut dq);
        // A ramp of slope 2 from k = 1 on: v_k = 2 (1 − a^k).
        for k in 1..=50 {
            s.measure_joints(&[2.0 * ts * k as f64], &[2.0], &mut q, &mut dq);
            let expect = 2.0 * (1.0 - a.powi(k));
            assert!((dq[0] - expect).abs() < 1e-9, "{k}: {} vs {expect}", dq[0]);
        }
    }
}
