//! Measurement noise, quantisation and the uncertain nonlinearity `Δ(x, t)`.
//!
//! | code name | symbol | meaning |
//! |-----------|--------|---------|
//! | `std` | `σ` | standard deviation of the measurement noise |
//! | `quantum` | `q` | quantisation step of a sensor |
//! | `Disturbance::eval` | `Δ(x, t)` | the lumped uncertain nonlinearity of the plant |
//! | `DisturbanceSpec::bound` | `δ` | a known bound, `|Δ(x, t)| ≤ δ` for all `x, t` |
//!
//! Everything is deterministic given its seed: the same scenario file gives
//! bit-identical runs.

use crate::error::FieldError;
use crate::rules::{at, finite, non_negative, positive};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Zero-mean Gaussian measurement noise `n ~ N(0, σ²)`, drawn from a seeded
/// ChaCha8 stream (bit-reproducible for the same seed).
#[derive(Debug, Clone)]
pub struct GaussianNoise {
    std: f64,
    rng: ChaCha8Rng,
}

impl GaussianNoise {
    /// Noise with standard deviation `std = σ`, seeded with `seed`
    /// (`ChaCha8Rng::seed_from_u64`).
    ///
    /// # Panics
    /// If `std` is negative or not finite; see [`try_new`](Self::try_new).
    pub fn new(std: f64, seed: u64) -> Self {
        match Self::try_new(std, seed, "std") {
            Ok(n) => n,
            Err(e) => panic!("GaussianNoise::new: {e}"),
        }
    }

    /// Like [`new`](Self::new), but returns an error naming `path` if `std`
    /// is negative or not finite.
    pub fn try_new(std: f64, seed: u64, path: &str) -> Result<Self, FieldError> {
        non_negative(path, std)?;
        Ok(Self {
            std,
            rng: ChaCha8Rng::seed_from_u64(seed),
        })
    }

    /// The standard deviation `σ`.
    pub fn std(&self) -> f64 {
        self.std
    }

    /// Draws `σ z` with `z ~ N(0, 1)` (one draw even when `σ = 0`, so the
    /// stream position does not depend on `σ`).
    pub fn sample(&mut self) -> f64 {
        let z: f64 = StandardNormal.sample(&mut self.rng);
        self.std * z
    }
}

/// The noise of measurement channel `channel` of a sensor seeded with `seed`:
/// its own ChaCha8 stream, seeded with `seed · 0x9E3779B97F4A7C15 + channel`
/// (the golden-ratio multiplier spreads consecutive seeds), so that channels
/// are independent and a repetition's `seed + s` moves every channel.
pub fn channel_noise(std: f64, seed: u64, channel: u64) -> GaussianNoise {
    GaussianNoise::new(
        std,
        seed.wrapping_mul(0x9E37_79B9_7F4A_7C15)
            .wrapping_add(channel),
    )
}

/// Rounds `value` to the nearest multiple of `quantum`:
/// `q · round(value / q)` (halves away from zero). `quantum = 0` means no
/// quantisation; the sign of `quantum` is ignored.
///
/// ```text
/// quantize(0.37, 0.25) = 0.25,  quantize(-0.38, 0.25) = -0.5,  quantize(0.37, 0.0) = 0.37
/// ```
pub fn quantize(value: f64, quantum: f64) -> f64 {
    let q = quantum.abs();
    if q == 0.0 || !q.is_finite() {
        return value;
    }
    (value / q).round() * q
}

/// An uncertain nonlinearity `Δ(x, t)` as written in a scenario file (`kind = "…"`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
#[non_exhaustive]
pub enum DisturbanceSpec {
    /// `Δ = 0`.
    Zero {},
    /// `Δ = value`.
    Constant {
        /// The constant value.
        value: f64,
    },
    /// `Δ = A sin(2π f t + φ)`.
    Sinusoid {
        /// Amplitude `A ≥ 0`.
        amplitude: f64,
        /// Frequency `f ≥ 0`, Hz.
        frequency_hz: f64,
        /// Phase `φ`, rad (default 0).
        #[serde(default)]
        phase_rad: f64,
    },
    /// A smooth random function of time: knot values `v_k ~ U[−A, A)` at
    /// `t_k = k T` (`T = knot_period`), drawn from ChaCha8 with key
    /// `seed_from_u64(seed)` and stream `k`, so `Δ(t)` does not depend on
    /// the order of evaluation. Between knots, with `s = t/T − k`,
    ///
    /// ```text
    /// Δ(t) = v_k + (v_{k+1} − v_k) S(s),    S(s) = 10s³ − 15s⁴ + 6s⁵
    /// ```
    ///
    /// a convex combination (`0 ≤ S ≤ 1`), so `|Δ| ≤ A`; `Δ ∈ C²` with
    /// `Δ̇ = Δ̈ = 0` at the knots.
    RandomSmooth {
        /// Amplitude `A ≥ 0`.
        amplitude: f64,
        /// Knot spacing `T > 0`, s.
        knot_period: f64,
        /// Seed of the knot values.
        seed: u64,
    },
    /// `Δ = A tanh(g x₁) cos(2π f t)`, with `x₁ = x[0]`.
    StateDependent {
        /// Amplitude `A ≥ 0`.
        amplitude: f64,
        /// Gain `g` (finite).
        gain: f64,
        /// Frequency `f ≥ 0`, Hz.
        frequency_hz: f64,
    },
}

impl DisturbanceSpec {
    /// Checks every field; errors name `{path}.{field}` (e.g. `plant.delta.knot_period`).
    pub fn validate(&self, path: &str) -> Result<(), FieldError> {
        match *self {
            Self::Zero {} => Ok(()),
            Self::Constant { value } => finite(&at(path, "value"), value),
            Self::Sinusoid {
                amplitude,
                frequency_hz,
                phase_rad,
            } => {
                non_negative(&at(path, "amplitude"), amplitude)?;
                non_negative(&at(path, "frequency_hz"), frequency_hz)?;
                finite(&at(path, "phase_rad"), phase_rad)
            }
            Self::RandomSmooth {
                amplitude,
                knot_period,
                ..
            } => {
                non_negative(&at(path, "amplitude"), amplitude)?;
                positive(&at(path, "knot_period"), knot_period)
            }
            Self::StateDependent {
                amplitude,
                gain,
                frequency_hz,
            } => {
                non_negative(&at(path, "amplitude"), amplitude)?;
                finite(&at(path, "gain"), gain)?;
                non_negative(&at(path, "frequency_hz"), frequency_hz)
            }
        }
    }

    /// A bound `δ` with `|Δ(x, t)| ≤ δ` for all `x, t`: `0` for `Zero`,
    /// `|value|` for `Constant`, `|A|` for the others.
    pub fn bound(&self) -> f64 {
        match *self {
            Self::Zero {} => 0.0,
            Self::Constant { value } => value.abs(),
            Self::Sinusoid { amplitude, .. }
            | Self::RandomSmooth { amplitude, .. }
            | Self::StateDependent { amplitude, .. } => amplitude.abs(),
        }
    }

    /// Builds the evaluator. Call [`validate`](Self::validate) first.
    pub fn build(&self) -> Disturbance {
        let key = match *self {
            Self::RandomSmooth { seed, .. } => ChaCha8Rng::seed_from_u64(seed).get_seed(),
            _ => [0; 32],
        };
        Disturbance {
            spec: self.clone(),
            key,
        }
    }
}

/// The evaluator of a [`DisturbanceSpec`]: a deterministic, allocation-free
/// function `Δ(x, t)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Disturbance {
    spec: DisturbanceSpec,
    /// ChaCha key of the `RandomSmooth` knots.
    key: [u8; 32],
}

impl Disturbance {
    /// The spec this evaluator was built from.
    pub fn spec(&self) -> &DisturbanceSpec {
        &self.spec
    }

    /// The bound `δ` of [`DisturbanceSpec::bound`].
    pub fn bound(&self) -> f64 {
        self.spec.bound()
    }

    /// Knot value `v_k ∈ [−A, A)`: first 53 bits of ChaCha8 stream `k`.
    fn knot(&self, k: i64, amplitude: f64) -> f64 {
        let mut rng = ChaCha8Rng::from_seed(self.key);
        rng.set_stream(k as u64);
        let u = (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
        amplitude * (2.0 * u - 1.0)
    }

    /// `Δ(x, t)`; only `StateDependent` reads `x`, and it takes `x₁ = 0`
    /// when `x` is empty.
    pub fn eval(&self, t: f64, x: &[f64]) -> f64 {
        match self.spec {
            DisturbanceSpec::Zero {} => 0.0,
            DisturbanceSpec::Constant { value } => value,
            DisturbanceSpec::Sinusoid {
                amplitude,
                frequency_hz,
                phase_rad,
            } => amplitude * (2.0 * PI * frequency_hz * t + phase_rad).sin(),
            DisturbanceSpec::RandomSmooth {
                amplitude,
                knot_period,
                ..
            } => {
                let r = t / knot_period;
                let kf = r.floor();
                let s = (r - kf).clamp(0.0, 1.0);
                let k = kf as i64;
                let v0 = self.knot(k, amplitude);
                let v1 = self.knot(k.wrapping_add(1), amplitude);
                let smooth = s * s * s * (10.0 + s * (-15.0 + 6.0 * s));
                // The clamp only guards against a last-ulp rounding excursion.
                (v0 + (v1 - v0) * smooth).clamp(-amplitude.abs(), amplitude.abs())
            }
            DisturbanceSpec::StateDependent {
                amplitude,
                gain,
                frequency_hz,
            } => {
                let x1 = x.first().copied().unwrap_or(0.0);
                amplitude * (gain * x1).tanh() * (2.0 * PI * frequency_hz * t).cos()
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn specs() -> Vec<DisturbanceSpec> {
        vec![
            DisturbanceSpec::Zero {},
            DisturbanceSpec::Constant { value: -0.7 },
            DisturbanceSpec::Sinusoid {
                amplitude: 1.5,
                frequency_hz: 0.3,
                phase_rad: 0.4,
            },
            DisturbanceSpec::RandomSmooth {
                amplitude: 2.0,
                knot_period: 0.25,
                seed: 7,
            },
            DisturbanceSpec::StateDependent {
                amplitude: 0.8,
                gain: 3.0,
                frequency_hz: 1.1,
            },
        ]
    }

    proptest! {
        #[test]
        fn disturbance_within_bound(t in -1e3f64..1e3, x0 in -1e3f64..1e3, x1 in -10f64..10.0) {
            for spec in specs() {
                spec.validate("delta").unwrap();
                let d = spec.build();
                let v = d.eval(t, &[x0, x1]);
                prop_assert!(v.is_finite());
                prop_assert!(v.abs() <= spec.bound(), "{:?}: {} > {}", spec, v, spec.bound());
            }
        }

        #[test]
        fn random_smooth_is_continuous(t in -100f64..100.0, seed in any::<u64>()) {
            let d = DisturbanceSpec::RandomSmooth { amplitude: 1.0, knot_period: 0.5, seed }.build();
            // |Δ'| ≤ 2A · max S' / T = 2 · 1.875 / 0.5 = 7.5.
            let h = 1e-7;
            prop_assert!((d.eval(t + h, &[]) - d.eval(t, &[])).abs() <= 7.5 * h * (1.0 + 1e-6));
        }
    }

    #[test]
    fn random_smooth_order_independent() {
        let spec = DisturbanceSpec::RandomSmooth {
            amplitude: 1.0,
            knot_period: 0.1,
            seed: 42,
        };
        let d = spec.build();
        let ts: Vec<f64> = (0..500).map(|i| -5.0 + i as f64 * 0.0317).collect();
        let forward: Vec<f64> = ts.iter().map(|&t| d.eval(t, &[])).collect();
        let backward: Vec<f64> = ts.iter().rev().map(|&t| d.eval(t, &[])).collect();
        let again: Vec<f64> = ts.iter().map(|&t| spec.build().eval(t, &[])).collect();
        for i in 0..ts.len() {
            assert_eq!(forward[i].to_bits(), backward[ts.len() - 1 - i].to_bits());
            assert_eq!(forward[i].to_bits(), again[i].to_bits());
        }
        // Knots take their values exactly, different seeds differ.
        let other = DisturbanceSpec::RandomSmooth {
            amplitude: 1.0,
            knot_period: 0.1,
            seed: 43,
        }
        .build();
        assert_ne!(d.eval(0.55, &[]), other.eval(0.55, &[]));
        let d4 = DisturbanceSpec::RandomSmooth {
            amplitude: 1.0,
            knot_period: 0.25,
            seed: 42,
        }
        .build();
        assert_eq!(d4.eval(0.75, &[]), d4.knot(3, 1.0));
        // Not constant.
        let spread = forward.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
            - forward.iter().cloned().fold(f64::INFINITY, f64::min);
        assert!(spread > 1.0);
    }

    #[test]
    fn gaussian_statistics() {
        let mut n = GaussianNoise::new(0.3, 2024);
        let count = 200_000;
        let (mut s, mut s2) = (0.0, 0.0);
        for _ in 0..count {
            let v = n.sample();
            s += v;
            s2 += v * v;
        }
        let mean = s / count as f64;
        let std = (s2 / count as f64 - mean * mean).sqrt();
        // Standard error of the mean: 0.3/√200000 ≈ 6.7e-4; of the std ≈ 4.7e-4.
        assert!(mean.abs() < 4e-3, "mean {mean}");
        assert!((std - 0.3).abs() < 3e-3, "std {std}");
    }

    #[test]
    fn gaussian_same_seed_same_sequence() {
        let mut a = GaussianNoise::new(1.0, 9);
        let mut b = GaussianNoise::new(1.0, 9);
        let mut c = GaussianNoise::new(1.0, 10);
        let va: Vec<u64> = (0..100).map(|_| a.sample().to_bits()).collect();
        let vb: Vec<u64> = (0..100).map(|_| b.sample().to_bits()).collect();
        let vc: Vec<u64> = (0..100).map(|_| c.sample().to_bits()).collect();
        assert_eq!(va, vb);
        assert_ne!(va, vc);
        let mut z = GaussianNoise::new(0.0, 9);
        assert_eq!(z.sample(), 0.0);
        assert!(GaussianNoise::try_new(-1.0, 0, "sensor.noise_std").is_err());
    }

    #[test]
    fn quantize_examples() {
        assert_eq!(quantize(0.37, 0.25), 0.25);
        assert_eq!(quantize(0.38, 0.25), 0.5);
        assert_eq!(quantize(-0.38, 0.25), -0.5);
        assert_eq!(quantize(1.0, 0.5), 1.0);
        assert_eq!(quantize(0.125, 0.25), 0.25); // half away from zero
        assert_eq!(quantize(3.3, 1.0), 3.0);
        assert_eq!(quantize(0.123_456, 0.0), 0.123_456);
        assert_eq!(quantize(7.0, -2.0), 8.0);
        assert!((quantize(0.1234, 1e-3) - 0.123).abs() < 1e-15);
    }

    #[test]
    fn state_dependent_and_sinusoid_values() {
        let d = DisturbanceSpec::StateDependent {
            amplitude: 2.0,
            gain: 1.0,
            frequency_hz: 0.0,
        }
        .build();
        assert!((d.eval(5.0, &[0.5]) - 2.0 * 0.5f64.tanh()).abs() < 1e-15);
        assert_eq!(d.eval(5.0, &[]), 0.0);
        let d = DisturbanceSpec::Sinusoid {
            amplitude: 1.0,
            frequency_hz: 0.25,
            phase_rad: 0.0,
        }
        .build();
        assert!((d.eval(1.0, &[]) - 1.0).abs() < 1e-15);
    }

    #[test]
    fn spec_serde_and_validation() {
        let s: DisturbanceSpec = serde_json::from_str(
            r#"{"kind":"random_smooth","amplitude":1,"knot_period":0.2,"seed":5}"#,
        )
        .unwrap();
        assert_eq!(s.bound(), 1.0);
        let z: DisturbanceSpec = serde_json::from_str(r#"{"kind":"zero"}"#).unwrap();
        assert_eq!(z, DisturbanceSpec::Zero {});
        assert!(
            serde_json::from_str::<DisturbanceSpec>(r#"{"kind":"constant","value":1,"x":2}"#)
                .is_err()
        );
        let e = DisturbanceSpec::RandomSmooth {
            amplitude: 1.0,
            knot_period: 0.0,
            seed: 1,
        }
        .validate("plant.delta")
        .unwrap_err();
        assert_eq!(e.path, "plant.delta.knot_period");
        let e = DisturbanceSpec::StateDependent {
            amplitude: -1.0,
            gain: 1.0,
            frequency_hz: 1.0,
        }
        .validate("d")
        .unwrap_err();
        assert_eq!(e.path, "d.amplitude");
        assert_eq!(e.to_string(), "d.amplitude = -1: must be finite and >= 0");
    }
}
