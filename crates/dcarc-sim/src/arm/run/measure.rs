//! What a manipulator run observes at every evaluation point: the true
//! errors and the Lyapunov function against its envelope, the per-joint and
//! whole-arm metrics, the torque noise of τ and of each term of the law, the
//! box-edge arrivals of the estimates, and the (R8) and δ checks.

use super::super::design::mismatch_regressor;
use super::super::model::{mul, norm};
use super::super::scenario::ArmLawKind;
use super::ArmRun;
use crate::metrics::Point;
use crate::sim::vouch_ratio;
use dcarc::Status;

impl ArmRun<'_> {
    /// Observes the point `(t, z = [q | q̇])` with the law's output in `out`
    /// and θ̂ as the law used it in `theta_log`: metrics, envelope, checks.
    pub(super) fn measure(&mut self, t: f64, z: &[f64]) {
        let (e_norm, s_norm, v) = self.errors(t, z);
        let setup = self.setup;
        let plan = &setup.plan;
        let law = plan.controller.kind();
        if let Some(ch) = &plan.plant.payload_change {
            if !self.change_seen && t >= ch.t {
                self.change_seen = true;
                self.origin = (t, v);
            }
        }
        let env = setup.envelope(self.origin.1, t - self.origin.0, self.k_bar);
        self.last_v = v;
        self.last_env = env;
        let has_theorem = setup.theorem().is_some();
        let excess = if has_theorem { v - env } else { f64::NAN };
        let projects = matches!(law, ArmLawKind::Arc | ArmLawKind::Dcarc);
        let in_box = !projects || setup.controller.theta_box().contains(&self.theta_log);
        let fault = !self.out.is_ok();
        let saturated = matches!(self.out.status, Status::Saturated);
        let cont = self.continuous;
        let in_final = t >= self.final_start;
        let e_dot_norm = if e_norm > 0.0 {
            self.e.iter().zip(&self.de).map(|(a, b)| a * b).sum::<f64>() / e_norm
        } else {
            0.0
        };
        self.joints(t, fault, in_final);
        if projects && plan.controller.law.adapts() {
            self.edges(t, in_final);
        }
        self.overall.push(Point {
            t,
            e1: e_norm,
            e1_dot: cont.then_some(e_dot_norm),
            u: norm(self.out.tau.as_slice()),
            excess,
            in_box,
            fault,
            saturated,
        });
        self.mismatch(t, e_norm, s_norm);
        if has_theorem {
            self.disturb(t, z);
            let r = (0..self.n)
                .map(|i| vouch_ratio(self.d[i].abs(), plan.plant.delta[i]))
                .fold(0.0, f64::max);
            self.delta_worst.push(r, t);
        }
        if let Some(p) = self.progress {
            p.set(t);
        }
    }

    /// The true `e`, `ė`, `s = ė + Λe` at `z`, the running `k̄_M` and V (`V_s`
    /// for ARC, `W` for DCARC/DRC, NaN otherwise): `(‖e‖, ‖s‖, V)`.
    fn errors(&mut self, t: f64, z: &[f64]) -> (f64, f64, f64) {
        let setup = self.setup;
        let plan = &setup.plan;
        let n = self.n;
        let lam = &setup.controller.gains().lambda;
        for i in 0..n {
            self.e[i] = z[i] - self.at.q[i];
            self.de[i] = z[n + i] - self.at.dq[i];
            self.s[i] = self.de[i] + lam[i] * self.e[i];
        }
        let theta = plan.plant.theta_at(t);
        let (vs, lmax) = super::super::setup::kinetic_s(
            &plan.model,
            theta,
            &z[..n],
            &self.s,
            &mut self.m,
            &mut self.ws,
        );
        self.k_bar = self.k_bar.max(lmax);
        let e_norm = norm(&self.e);
        let s_norm = norm(&self.s);
        let v = match plan.controller.kind() {
            ArmLawKind::Arc => vs,
            ArmLawKind::Dcarc | ArmLawKind::Drc => setup.report.w_value(vs, e_norm * e_norm),
            _ => f64::NAN,
        };
        (e_norm, s_norm, v)
    }

    /// The per-joint metrics, the second differences of τ and of the law's
    /// terms, and the settling after a payload change.
    fn joints(&mut self, t: f64, fault: bool, in_final: bool) {
        let plan = &self.setup.plan;
        let limits = plan.controller.tau_max.as_deref();
        let cont = self.continuous;
        // A second difference exists from the third point on (two earlier τ).
        let has_d2 = self
            .noise
            .prev
            .first()
            .is_some_and(|p| p[0].is_finite() && p[1].is_finite());
        for i in 0..self.n {
            let sat_i = limits.is_some_and(|l| self.out.tau_law[i].abs() > l[i]);
            self.joint_acc[i].push(Point {
                t,
                e1: self.e[i],
                e1_dot: cont.then_some(self.de[i]),
                u: self.out.tau[i],
                excess: 0.0,
                in_box: true,
                fault,
                saturated: sat_i,
            });
            let pr = &mut self.noise.prev[i];
            let tau = self.out.tau[i];
            if pr[0].is_finite() && pr[1].is_finite() {
                let d2 = tau - 2.0 * pr[1] + pr[0];
                self.noise.sum[i] += d2 * d2;
                if in_final {
                    self.noise.sum_final[i] += d2 * d2;
                }
            }
            *pr = [pr[1], tau];
            if self.change_seen && self.e[i].abs() > plan.settle_bands[i] {
                self.unsettled_after_change = Some(t);
            }
        }
        self.terms.push(&self.out, in_final);
        if has_d2 {
            self.noise.count += 1;
            if in_final {
                self.noise.count_final += 1;
            }
        }
    }

    /// The arrivals of the free estimates on an edge of their box.
    fn edges(&mut self, t: f64, in_final: bool) {
        let pl = &self.setup.plan.plant;
        let (lo, hi) = (&pl.theta_min, &pl.theta_max);
        for j in 0..self.p {
            if pl.is_known(j) {
                continue;
            }
            let th = self.theta_log[j];
            let on = th <= lo[j] || th >= hi[j];
            if in_final {
                if on && !self.edges.on[j] {
                    self.edges.arrivals += 1;
                }
                if self.edges.span.0.is_nan() {
                    self.edges.span.0 = t;
                }
                self.edges.span.1 = t;
            }
            self.edges.on[j] = on;
        }
    }

    /// The (R8) ratio `‖Ỹ_Lθ‖ / (ζ_1‖e‖ + ζ_2‖s‖ + ζ_3‖s‖‖e‖ + ζ_4‖e‖²)` with the
    /// true θ, and the operating region `‖e‖ ≤ e_max`, where the law uses ζ.
    fn mismatch(&mut self, t: f64, e_norm: f64, s_norm: f64) {
        let setup = self.setup;
        let plan = &setup.plan;
        self.last_ratio = f64::NAN;
        if let (Some(zeta), Some(m)) = (setup.zeta(), plan.controller.law.mismatch()) {
            let theta = plan.plant.theta_at(t);
            let model = plan.model.dynamics();
            mismatch_regressor(
                model,
                m.lambda,
                m.bounded,
                &self.at,
                &self.e,
                &self.s,
                &mut self.y_d,
                &mut self.y,
                &mut self.scratch,
            );
            mul(&self.y, theta, self.n, &mut self.tm);
            let actual = norm(&self.tm);
            let bound = dcarc::arm::design::mismatch_bound(zeta, e_norm, s_norm);
            let r = vouch_ratio(actual, bound);
            self.last_ratio = r;
            self.zeta_worst.push(r, t);
            if let Some(e_max) = m.zeta.e_max() {
                if self.region_left_at.is_none() && e_norm > e_max {
                    self.region_left_at = Some(t);
                }
            }
        }
    }
}
