//! Streaming metrics of a run (Yao's experimental papers' figures of merit
//! plus the Theorem 1–3 envelope check). Fed once per evaluation point, so
//! they see every sample even when the logged output is decimated.

use serde::{Deserialize, Serialize};

/// Accumulates the metrics of one run.
#[derive(Debug, Clone)]
pub struct MetricsAccumulator {
    final_start: f64,
    n: u64,
    sum_e2: f64,
    max_e: f64,
    n_final: u64,
    sum_e2_final: f64,
    max_e_final: f64,
    sum_u2: f64,
    max_u: f64,
    sum_du: f64,
    n_du: u64,
    last_u: Option<f64>,
    max_excess: f64,
    t_max_excess: f64,
    in_box: bool,
    faults: u64,
    saturated: u64,
    settle_band: f64,
    last_outside: f64,
}

/// Final metrics, as written to `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// RMS of the tracking error e_1 over the whole run.
    pub rms_e: f64,
    /// Max |e_1| over the whole run.
    pub max_e: f64,
    /// RMS of e_1 over the final window.
    pub rms_e_final: f64,
    /// Max |e_1| over the final window.
    pub max_e_final: f64,
    /// Start of the final window, s.
    pub final_window_start: f64,
    /// Max |u|.
    pub max_u: f64,
    /// RMS of u.
    pub rms_u: f64,
    /// Chattering index: mean |u_k − u_{k−1}| between consecutive evaluation points.
    pub chattering: f64,
    /// Largest `V(t) − envelope(t)` along the run (≤ 0: the Theorem 1–3 part A bound held).
    /// For n = 1 without compensator it is expressed in `z²` units, i.e.
    /// `max z(t)² − [e^{−2kt} z(0)² + (ε/k)(1 − e^{−2kt})]`.
    pub envelope_max_excess: f64,
    /// Time at which the excess is largest, s.
    pub envelope_max_excess_t: f64,
    /// θ̂ stayed in `[θ_min, θ_max]` at every evaluation point (property P1).
    pub theta_hat_in_box: bool,
    /// Number of controller steps that reported a fault.
    pub faults: u64,
    /// Number of steps with the input saturated.
    pub saturated: u64,
    /// Number of evaluation points.
    pub points: u64,
    /// Settling band used for `settling_time`.
    pub settle_band: f64,
    /// Transient speed: the last time |e_1| was outside the settling band
    /// (0 if it never was), s.
    pub settling_time: f64,
}

impl MetricsAccumulator {
    /// New accumulator; the final window starts at `final_start`; the
    /// settling time is measured against `settle_band`.
    pub fn new(final_start: f64, settle_band: f64) -> Self {
        Self {
            final_start,
            n: 0,
            sum_e2: 0.0,
            max_e: 0.0,
            n_final: 0,
            sum_e2_final: 0.0,
            max_e_final: 0.0,
            sum_u2: 0.0,
            max_u: 0.0,
            sum_du: 0.0,
            n_du: 0,
            last_u: None,
            max_excess: f64::NEG_INFINITY,
            t_max_excess: 0.0,
            in_box: true,
            faults: 0,
            saturated: 0,
            settle_band,
            last_outside: 0.0,
        }
    }

    /// Records one evaluation point: time, tracking error, input, the
    /// Lyapunov-function excess over its envelope, whether θ̂ is in the box,
    /// and the step status flags.
    #[allow(clippy::too_many_arguments)]
    pub fn push(
        &mut self,
        t: f64,
        e1: f64,
        u: f64,
        excess: f64,
        in_box: bool,
        fault: bool,
        saturated: bool,
    ) {
        self.n += 1;
        let ae = e1.abs();
        // NaN counts as outside the band.
        if ae.is_nan() || ae > self.settle_band {
            self.last_outside = t;
        }
        self.sum_e2 += e1 * e1;
        self.max_e = self.max_e.max(ae);
        if t >= self.final_start - 1e-12 {
            self.n_final += 1;
            self.sum_e2_final += e1 * e1;
            self.max_e_final = self.max_e_final.max(ae);
        }
        self.sum_u2 += u * u;
        self.max_u = self.max_u.max(u.abs());
        if let Some(prev) = self.last_u {
            self.sum_du += (u - prev).abs();
            self.n_du += 1;
        }
        self.last_u = Some(u);
        if excess > self.max_excess || self.n == 1 {
            self.max_excess = excess;
            self.t_max_excess = t;
        }
        self.in_box &= in_box;
        self.faults += fault as u64;
        self.saturated += saturated as u64;
    }

    /// The metrics so far.
    pub fn finish(&self) -> Metrics {
        let rms = |s: f64, n: u64| if n == 0 { 0.0 } else { (s / n as f64).sqrt() };
        Metrics {
            rms_e: rms(self.sum_e2, self.n),
            max_e: self.max_e,
            rms_e_final: rms(self.sum_e2_final, self.n_final),
            max_e_final: self.max_e_final,
            final_window_start: self.final_start,
            max_u: self.max_u,
            rms_u: rms(self.sum_u2, self.n),
            chattering: if self.n_du == 0 {
                0.0
            } else {
                self.sum_du / self.n_du as f64
            },
            envelope_max_excess: self.max_excess,
            envelope_max_excess_t: self.t_max_excess,
            theta_hat_in_box: self.in_box,
            faults: self.faults,
            saturated: self.saturated,
            points: self.n,
            settle_band: self.settle_band,
            settling_time: self.last_outside,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_computed_metrics() {
        // e = [1, -2, 2], u = [0, 3, -1], final window from t = 1 (last two points).
        let mut m = MetricsAccumulator::new(1.0, 1.5);
        m.push(0.0, 1.0, 0.0, -0.5, true, false, false);
        m.push(1.0, -2.0, 3.0, 0.25, true, false, true);
        m.push(2.0, 2.0, -1.0, -1.0, true, true, false);
        let r = m.finish();
        // rms_e = sqrt((1+4+4)/3) = sqrt(3)
        assert!((r.rms_e - 3f64.sqrt()).abs() < 1e-12);
        assert_eq!(r.max_e, 2.0);
        // final: sqrt((4+4)/2) = 2
        assert!((r.rms_e_final - 2.0).abs() < 1e-12);
        // rms_u = sqrt((0+9+1)/3)
        assert!((r.rms_u - (10f64 / 3.0).sqrt()).abs() < 1e-12);
        // chattering = (|3-0| + |-1-3|)/2 = 3.5
        assert!((r.chattering - 3.5).abs() < 1e-12);
        assert_eq!(r.envelope_max_excess, 0.25);
        assert_eq!(r.envelope_max_excess_t, 1.0);
        assert_eq!((r.faults, r.saturated, r.points), (1, 1, 3));
        // |e| > 1.5 last at t = 2
        assert_eq!(r.settling_time, 2.0);
    }
}
