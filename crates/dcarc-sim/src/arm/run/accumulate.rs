//! The accumulators of a manipulator run: the second differences of τ and
//! of each term of the law (the torque noise), the box-edge arrivals of the
//! estimates, and the worst ratios of the vouched checks.

use crate::metrics::TermNoise;
use dcarc::arm::DArmOutput;

/// Second differences of the law's terms over the final window.
#[derive(Debug, Clone)]
pub(super) struct TermSums {
    /// Per term, per joint: the previous two values.
    prev: Vec<[[f64; 2]; 5]>,
    /// Per term, per joint: Σ (Δ²)².
    sum: Vec<[f64; 5]>,
    count: u64,
    k_n_sum: f64,
    k_n_count: u64,
}

impl TermSums {
    pub(super) fn new(n: usize) -> Self {
        Self {
            prev: vec![[[f64::NAN; 2]; 5]; n],
            sum: vec![[0.0; 5]; n],
            count: 0,
            k_n_sum: 0.0,
            k_n_count: 0,
        }
    }

    /// Feeds every evaluation point (so that the first second differences of the
    /// final window reach back before it, as `torque_noise_final`'s do); sums only
    /// where `in_final`.
    pub(super) fn push(&mut self, out: &DArmOutput<f64>, in_final: bool) {
        let n = self.prev.len();
        let mut complete = false;
        for i in 0..n {
            let v = [
                out.tau_model[i],
                out.tau_ks[i],
                out.tau_kn[i],
                out.tau_s2[i],
                out.tau_pd[i] + out.tau_dcal[i],
            ];
            for (k, &x) in v.iter().enumerate() {
                let pr = &mut self.prev[i][k];
                if in_final && pr[0].is_finite() && pr[1].is_finite() {
                    let d2 = x - 2.0 * pr[1] + pr[0];
                    self.sum[i][k] += d2 * d2;
                    complete = true;
                }
                *pr = [pr[1], x];
            }
        }
        if complete {
            self.count += 1;
        }
        if in_final {
            self.k_n_sum += out.k_n;
            self.k_n_count += 1;
        }
    }

    pub(super) fn finish(&self) -> (TermNoise, f64) {
        let term = |k: usize| {
            self.sum
                .iter()
                .map(|s| Noise::sigma(s[k], self.count).powi(2))
                .sum::<f64>()
                .sqrt()
        };
        let k_n = if self.k_n_count > 0 {
            self.k_n_sum / self.k_n_count as f64
        } else {
            f64::NAN
        };
        (
            TermNoise {
                model: term(0),
                k_s: term(1),
                k_n: term(2),
                robust: term(3),
                pd: term(4),
            },
            k_n,
        )
    }
}

/// A worst ratio along the run.
#[derive(Debug, Clone, Copy)]
pub(super) struct Worst {
    pub(super) ratio: f64,
    pub(super) t: f64,
}

impl Worst {
    pub(super) fn new() -> Self {
        Self {
            ratio: f64::NEG_INFINITY,
            t: 0.0,
        }
    }

    pub(super) fn push(&mut self, r: f64, t: f64) {
        if r > self.ratio || (r.is_nan() && !self.ratio.is_nan()) {
            self.ratio = r;
            self.t = t;
        }
    }
}

/// The second differences of τ_i at the evaluation points.
#[derive(Debug, Clone, Default)]
pub(super) struct Noise {
    pub(super) prev: Vec<[f64; 2]>,
    pub(super) count: u64,
    pub(super) sum: Vec<f64>,
    /// The same over the final window.
    pub(super) count_final: u64,
    pub(super) sum_final: Vec<f64>,
}

impl Noise {
    /// `√(mean (Δ²τ_i)² / 6)` of the sums `sum` over `count` points.
    pub(super) fn sigma(sum: f64, count: u64) -> f64 {
        if count > 0 {
            (sum / count as f64 / 6.0).sqrt()
        } else {
            0.0
        }
    }
}

/// Box-edge arrivals of the free estimates over the final window.
#[derive(Debug, Clone)]
pub(super) struct Edges {
    /// Whether θ̂_j was on an edge at the previous point (free parameters only).
    pub(super) on: Vec<bool>,
    /// Arrivals counted in the final window.
    pub(super) arrivals: u64,
    /// First and last time seen in the final window.
    pub(super) span: (f64, f64),
}
