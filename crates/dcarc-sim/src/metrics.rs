//! Streaming metrics of a run (Yao's experimental papers' figures of merit
//! plus the Theorem 1–4 envelope check). Fed once per evaluation point —
//! every sample in sampled mode, every accepted integrator step in
//! continuous mode — so they do not depend on how densely the run is
//! logged (`output_interval`).
//!
//! Averages are time averages, `rms_e = √(∫e₁² dt / T)`, so that the
//! adaptive integrator's uneven steps do not weight the result. `∫e₁²` uses
//! the cubic Hermite rule `h/2 (f₀ + f₁) + h²/12 (f₀' − f₁')` with
//! `f = e₁²`, `f' = 2e₁ė₁` where the loop knows `ė₁` (continuous mode), which
//! is exact for cubics and fourth-order accurate, so that the few long steps
//! an adaptive integrator takes do not bias it; elsewhere (sampled mode, on
//! its uniform grid of samples, and `∫u²`) the trapezoidal rule.

use serde::{Deserialize, Serialize};

/// One evaluation point of a run, as the metrics see it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point {
    /// Time, s.
    pub t: f64,
    /// Tracking error e_1 (true state).
    pub e1: f64,
    /// Its rate ė_1 where the loop knows it (continuous mode).
    pub e1_dot: Option<f64>,
    /// Applied input u.
    pub u: f64,
    /// `V(t) − envelope(t)` (NaN without a guarantee).
    pub excess: f64,
    /// θ̂ is in its box (P1).
    pub in_box: bool,
    /// The step reported a fault.
    pub fault: bool,
    /// The input was saturated.
    pub saturated: bool,
}

/// Accumulates the metrics of one run.
#[derive(Debug, Clone)]
pub struct MetricsAccumulator {
    final_start: f64,
    n: u64,
    /// The previous point's (t, e², u², d(e²)/dt).
    prev: Option<(f64, f64, f64, Option<f64>)>,
    int_e2: f64,
    int_u2: f64,
    int_e2_final: f64,
    span: f64,
    span_final: f64,
    sum_e2: f64,
    sum_u2: f64,
    n_final: u64,
    sum_e2_final: f64,
    max_e: f64,
    max_e_final: f64,
    max_u: f64,
    total_variation_u: f64,
    t_first: f64,
    last_u: Option<f64>,
    max_excess: f64,
    t_max_excess: f64,
    in_box: bool,
    faults: u64,
    first_fault_t: Option<f64>,
    saturated: u64,
    first_saturated_t: Option<f64>,
    settle_band: f64,
    last_outside: f64,
}

/// Final metrics, as written to `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// RMS of the tracking error e_1 over the whole run (time average).
    pub rms_e: f64,
    /// Max |e_1| over the whole run.
    pub max_e: f64,
    /// RMS of e_1 over the final window (time average).
    pub rms_e_final: f64,
    /// Max |e_1| over the final window.
    pub max_e_final: f64,
    /// Start of the final window, s.
    pub final_window_start: f64,
    /// Max |u|.
    pub max_u: f64,
    /// RMS of u (time average).
    pub rms_u: f64,
    /// Chattering index: the total variation of u per second,
    /// `Σ_k |u_k − u_{k−1}| / (t_K − t_0)`, in units of u per second (in
    /// sampled mode: the mean `|u_k − u_{k−1}|` divided by T_s).
    pub chattering: f64,
    /// Largest `V(t) − envelope(t)` along the run (≤ 0: the Theorem 1–4 part A bound held);
    /// NaN if V could not be evaluated at some point (or the law has no theorem).
    /// For n = 1 without compensator it is expressed in `z²` units, i.e.
    /// `max z(t)² − [e^{−2kt} z(0)² + (ε/k)(1 − e^{−2kt})]`.
    pub envelope_max_excess: f64,
    /// Time at which the excess is largest, s.
    pub envelope_max_excess_t: f64,
    /// θ̂ stayed in `[θ_min, θ_max]` at every evaluation point (property P1).
    pub theta_hat_in_box: bool,
    /// Number of evaluation points at which the controller reported a fault.
    pub faults: u64,
    /// Time of the first fault, s.
    pub first_fault_t: Option<f64>,
    /// Number of evaluation points with the input saturated.
    pub saturated: u64,
    /// Time of the first saturated point, s.
    pub first_saturated_t: Option<f64>,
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
            prev: None,
            int_e2: 0.0,
            int_u2: 0.0,
            int_e2_final: 0.0,
            span: 0.0,
            span_final: 0.0,
            sum_e2: 0.0,
            sum_u2: 0.0,
            n_final: 0,
            sum_e2_final: 0.0,
            max_e: 0.0,
            max_e_final: 0.0,
            max_u: 0.0,
            total_variation_u: 0.0,
            t_first: 0.0,
            last_u: None,
            max_excess: f64::NEG_INFINITY,
            t_max_excess: 0.0,
            in_box: true,
            faults: 0,
            first_fault_t: None,
            saturated: 0,
            first_saturated_t: None,
            settle_band,
            last_outside: 0.0,
        }
    }

    /// Time of the last point pushed (`None` before the first).
    pub fn last_t(&self) -> Option<f64> {
        self.prev.map(|p| p.0)
    }

    /// Records one evaluation point (points come in non-decreasing time).
    pub fn push(&mut self, p: Point) {
        let Point { t, e1, u, .. } = p;
        self.n += 1;
        let ae = e1.abs();
        // NaN counts as outside the band.
        if ae.is_nan() || ae > self.settle_band {
            self.last_outside = t;
        }
        let (e2, u2) = (e1 * e1, u * u);
        let de2 = p.e1_dot.map(|d| 2.0 * e1 * d);
        let in_final = t >= self.final_start - 1e-12;
        match self.prev {
            None => self.t_first = t,
            Some((t0, e20, u20, de20)) => {
                let dt = t - t0;
                let mut int_e2 = 0.5 * dt * (e20 + e2);
                if let (Some(a), Some(b)) = (de20, de2) {
                    // Hermite correction; never below zero (e² ≥ 0).
                    int_e2 = (int_e2 + dt * dt / 12.0 * (a - b)).max(0.0);
                }
                self.int_e2 += int_e2;
                self.int_u2 += 0.5 * dt * (u20 + u2);
                self.span += dt;
                let w = t - t0.max(self.final_start);
                if w > 0.0 {
                    // A window starting inside the step takes its share.
                    self.int_e2_final += int_e2 * (w / dt);
                    self.span_final += w;
                }
            }
        }
        self.prev = Some((t, e2, u2, de2));
        self.sum_e2 += e2;
        self.sum_u2 += u2;
        self.max_e = self.max_e.max(ae);
        if in_final {
            self.n_final += 1;
            self.sum_e2_final += e2;
            self.max_e_final = self.max_e_final.max(ae);
        }
        self.max_u = self.max_u.max(u.abs());
        if let Some(prev) = self.last_u {
            self.total_variation_u += (u - prev).abs();
        }
        self.last_u = Some(u);
        // A NaN excess (V not evaluable) dominates and stays: it must not
        // read as "held".
        if p.excess > self.max_excess
            || self.n == 1
            || (p.excess.is_nan() && !self.max_excess.is_nan())
        {
            self.max_excess = p.excess;
            self.t_max_excess = t;
        }
        self.in_box &= p.in_box;
        if p.fault {
            self.faults += 1;
            self.first_fault_t.get_or_insert(t);
        }
        if p.saturated {
            self.saturated += 1;
            self.first_saturated_t.get_or_insert(t);
        }
    }

    /// The metrics so far.
    pub fn finish(&self) -> Metrics {
        // Time averages; a run of one instant falls back to the point mean.
        let rms = |int: f64, span: f64, sum: f64, n: u64| {
            if span > 0.0 {
                (int / span).sqrt()
            } else if n > 0 {
                (sum / n as f64).sqrt()
            } else {
                0.0
            }
        };
        let duration = self.prev.map_or(0.0, |p| p.0 - self.t_first);
        Metrics {
            rms_e: rms(self.int_e2, self.span, self.sum_e2, self.n),
            max_e: self.max_e,
            rms_e_final: rms(
                self.int_e2_final,
                self.span_final,
                self.sum_e2_final,
                self.n_final,
            ),
            max_e_final: self.max_e_final,
            final_window_start: self.final_start,
            max_u: self.max_u,
            rms_u: rms(self.int_u2, self.span, self.sum_u2, self.n),
            chattering: if duration > 0.0 {
                self.total_variation_u / duration
            } else {
                0.0
            },
            envelope_max_excess: self.max_excess,
            envelope_max_excess_t: self.t_max_excess,
            theta_hat_in_box: self.in_box,
            faults: self.faults,
            first_fault_t: self.first_fault_t,
            saturated: self.saturated,
            first_saturated_t: self.first_saturated_t,
            points: self.n,
            settle_band: self.settle_band,
            settling_time: self.last_outside,
        }
    }
}

/// The steady-state torque noise of each term of an arm law (`√Σ_i σ_i²` of the
/// second-difference estimator over the final window): which feedback carries the
/// measurement noise into τ.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct TermNoise {
    /// The model term (`Yθ̂`, `Y_dθ̂`, computed torque's model).
    pub model: f64,
    /// `−K_s s`.
    pub k_s: f64,
    /// `−k_n(e) s` (R9).
    pub k_n: f64,
    /// The robust term `τ_s2` (R6).
    pub robust: f64,
    /// PD's `−K_p e − K_d ė`, DCAL's `−K_p e` and `−k_a‖e‖²s`.
    pub pd: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(t: f64, e1: f64, u: f64, excess: f64) -> Point {
        Point {
            t,
            e1,
            e1_dot: None,
            u,
            excess,
            in_box: true,
            fault: false,
            saturated: false,
        }
    }

    #[test]
    fn hand_computed_metrics() {
        // e = [1, -2, 2] at t = [0, 1, 2], u = [0, 3, -1], final window from t = 1.
        let mut m = MetricsAccumulator::new(1.0, 1.5);
        m.push(point(0.0, 1.0, 0.0, -0.5));
        m.push(Point {
            saturated: true,
            ..point(1.0, -2.0, 3.0, 0.25)
        });
        m.push(Point {
            fault: true,
            ..point(2.0, 2.0, -1.0, -1.0)
        });
        let r = m.finish();
        // ∫e² by trapezoids: ½(1+4) + ½(4+4) = 6.5 over 2 s.
        assert!((r.rms_e - (6.5f64 / 2.0).sqrt()).abs() < 1e-12);
        assert_eq!(r.max_e, 2.0);
        // final window [1, 2]: ½(4+4) = 4 over 1 s.
        assert!((r.rms_e_final - 2.0).abs() < 1e-12);
        // ∫u²: ½(0+9) + ½(9+1) = 9.5 over 2 s.
        assert!((r.rms_u - (9.5f64 / 2.0).sqrt()).abs() < 1e-12);
        // total variation (3 + 4) over 2 s.
        assert!((r.chattering - 3.5).abs() < 1e-12);
        assert_eq!(r.envelope_max_excess, 0.25);
        assert_eq!(r.envelope_max_excess_t, 1.0);
        assert_eq!((r.faults, r.saturated, r.points), (1, 1, 3));
        assert_eq!(
            (r.first_fault_t, r.first_saturated_t),
            (Some(2.0), Some(1.0))
        );
        // |e| > 1.5 last at t = 2
        assert_eq!(r.settling_time, 2.0);
    }

    #[test]
    fn the_hermite_rule_is_exact_for_a_cubic_e_squared() {
        // e(t) = t on [0, 1] in two uneven steps with ė = 1: e² = t² is a
        // quadratic, so the Hermite rule gives ∫t² = 1/3 exactly.
        let mut m = MetricsAccumulator::new(0.0, 10.0);
        for t in [0.0, 0.3, 1.0] {
            m.push(Point {
                e1_dot: Some(1.0),
                ..point(t, t, 0.0, 0.0)
            });
        }
        assert!((m.finish().rms_e - (1.0f64 / 3.0).sqrt()).abs() < 1e-14);
    }

    #[test]
    fn a_nan_excess_dominates_wherever_it_comes() {
        let mut m = MetricsAccumulator::new(0.0, 10.0);
        m.push(point(0.0, 0.0, 0.0, -1.0));
        m.push(point(1.0, 0.0, 0.0, f64::NAN));
        m.push(point(2.0, 0.0, 0.0, 0.5));
        let r = m.finish();
        assert!(r.envelope_max_excess.is_nan());
        assert_eq!(r.envelope_max_excess_t, 1.0);
    }

    #[test]
    fn final_window_starting_inside_a_step_weights_only_its_part() {
        // e² = 4 on [0, 2]; the window starts at 1.5: ∫ over [1.5, 2] = 2, span 0.5.
        let mut m = MetricsAccumulator::new(1.5, 10.0);
        m.push(point(0.0, 2.0, 0.0, 0.0));
        m.push(point(2.0, 2.0, 0.0, 0.0));
        assert!((m.finish().rms_e_final - 2.0).abs() < 1e-12);
    }

    #[test]
    fn time_averages_do_not_depend_on_where_the_points_are() {
        // e(t) = t on [0, 1] (∫e² = 1/3) sampled on a coarse uneven and a fine
        // even grid: the trapezoidal RMS converges to √(1/3) on both; a point
        // mean over the uneven grid would not.
        let uneven = [0.0, 0.01, 0.02, 0.03, 0.5, 1.0];
        let mut a = MetricsAccumulator::new(0.0, 10.0);
        for &t in &uneven {
            a.push(point(t, t, 0.0, 0.0));
        }
        let mut b = MetricsAccumulator::new(0.0, 10.0);
        for k in 0..=1000 {
            let t = k as f64 / 1000.0;
            b.push(point(t, t, 0.0, 0.0));
        }
        let exact = (1.0f64 / 3.0).sqrt();
        assert!((b.finish().rms_e - exact).abs() < 1e-6);
        // Trapezoids over-estimate a convex integrand by at most h²/12 per unit length.
        assert!((a.finish().rms_e - exact).abs() < 0.06);
        let point_mean = (uneven.iter().map(|t| t * t).sum::<f64>() / 6.0).sqrt();
        assert!((point_mean - exact).abs() > 0.1);
    }
}
