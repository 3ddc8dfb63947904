//! The closed loops of a manipulator scenario, and what they observe.
//!
//! # Continuous mode (what Theorems R-A/R-C speak of)
//! The ODE state is `[q (n) | q̇ (n) | θ̂ (p)]`. The right-hand side
//! evaluates the reference at `t`, the core's `evaluate` at the exact state
//! (no sensor model), the disturbance `d_i(t, [q_i, q̇_i])` and the forward
//! dynamics `q̈ = M⁻¹(τ − d − C q̇ − G − F)` with the true θ of that time
//! (`dcarc_rbd`'s CRBA + Cholesky for a URDF chain); `θ̂̇` is the core's. The
//! integrator (Dormand–Prince or RK4) lands on every logging instant and on
//! the payload change; after every accepted step θ̂ is clamped into its box
//! (ARC, DCARC) and the law is evaluated once more at the accepted state for
//! the metrics, the envelope, the (R8) ratio and the δ check.
//!
//! # Sampled mode (what firmware runs)
//! For `k = 0 … K−1`, `t_k = k T_s`, in this order:
//! 1. **sample**: `q_m, q̇_m` from the sensors ([`super::sensor`]);
//! 2. **reference** `q_d, q̇_d, q̈_d (t_k)` and, with `y_d = "table"`, the
//!    row `Y_d(t_k)` of a table filled ahead in blocks;
//! 3. **law and update**: the core's `step` (the function firmware calls):
//!    τ_k with every term, then θ̂_{k+1} (clamped for ARC/DCARC);
//! 4. **log and observe** with the true state at `t_k` and θ̂_k as the law used it;
//! 5. **hold and integrate**: τ_k held (zero-order hold) while the plant is
//!    integrated to `t_{k+1}` with `substeps` RK4 steps (split at a payload change);
//! 6. **divergence check**.
//!
//! A final row at `t_end` evaluates (does not apply) the law at the true state.
//!
//! # What is observed at every evaluation point
//! The true `e`, `s = ė + Λe`, `V_s = ½ sᵀM(q)s` with the true θ of that
//! time, `W = V_s + (β/2)‖e‖²` (R-C), the running maximum
//! `k̄_M(t) = max_{τ≤t} λ_max(M(q(τ)))` and the envelope at the rate of
//! `k̄_M(t)` (the instantaneous `λ_max(M(q(t)))` in the constant-rate formula
//! would not be valid); after a payload change the envelope restarts from
//! V at the change (V jumps with M). The (R8) ratio `‖Ỹ_Lθ‖ / (ζ_1‖e‖ +
//! ζ_2‖s‖ + ζ_3‖s‖‖e‖ + ζ_4‖e‖²)` with the true θ, and `|d_i| / δ_i`, are
//! kept as vouched checks (`controller.zeta`, `plant.delta`).

use super::design::mismatch_regressor;
use super::model::{mul, norm, Workspace};
use super::observe::{ArmObserver, ArmRow};
use super::plan::{ArmSampling, ArmTiming, ZetaPlan};
use super::reference::JointTargets;
use super::scenario::ArmLawKind;
use super::sensor::{JointSensors, Velocity};
use super::setup::ArmSetup;
use crate::integrate::{DormandPrince54, IntegrationError, OdeSystem, Rk4};
use crate::metrics::{Metrics, MetricsAccumulator, Point};
use crate::noise::Disturbance;
use crate::plan::{Integrator, PhiDSource};
use crate::sim::{
    human_time, vouch_held, vouch_ratio, Ending, Facts, Guarantee, SimError, VouchedCheck,
};
use dcarc::arm::{DArmOutput, DArmState};
use dcarc::Status;
use serde::Serialize;

/// Y_d table blocks (samples) filled ahead of the loop.
const TABLE_BLOCK: usize = 1 << 12;

/// Per-joint metrics of a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct JointMetrics {
    /// The joint's name.
    pub joint: String,
    /// RMS of e_i over the run (time average).
    pub rms_e: f64,
    /// max |e_i|.
    pub max_e: f64,
    /// RMS of e_i over the final window.
    pub rms_e_final: f64,
    /// max |e_i| over the final window.
    pub max_e_final: f64,
    /// e_i at the last evaluation point.
    pub final_e: f64,
    /// RMS of τ_i (time average).
    pub rms_tau: f64,
    /// max |τ_i|.
    pub max_tau: f64,
    /// Torque noise: `√(mean (Δ²τ_i)² / 6)` over the evaluation points, the
    /// standard deviation of the white part of τ_i (a smooth τ contributes
    /// only `T_s² τ̈`); meaningful on the uniform grid of sampled mode.
    pub torque_noise: f64,
    /// The torque noise of τ_i over the final window (the steady state), by the
    /// same estimator as `torque_noise`.
    pub torque_noise_final: f64,
    /// Total variation of τ_i per second.
    pub chattering: f64,
    /// Evaluation points with |τ_law,i| beyond its limit.
    pub saturated: u64,
    /// Last time |e_i| was outside its settling band, s.
    pub settling_time: f64,
}

/// The summary of a manipulator run (`summary.json` `run`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ArmRunSummary {
    /// Per joint.
    pub joints: Vec<JointMetrics>,
    /// The whole arm: `e = ‖e‖`, `u = ‖τ‖`, the envelope, saturation, faults, the box.
    pub overall: Metrics,
    /// θ̂ at the end, by parameter.
    pub theta_hat_final: Vec<f64>,
    /// The true θ at the end.
    pub theta_true: Vec<f64>,
    /// `max_j |θ̂_j − θ_j| / θ_M,j` over the free parameters (NaN without adaptation).
    pub theta_error_final: f64,
    /// The running maximum `k̄_M` at the end (max over the run of `λ_max(M(q(t)))`).
    pub k_bar_m: f64,
    /// Steady-state torque noise of the whole arm: `√Σ_i σ_i²` of the joints'
    /// `torque_noise_final`.
    pub torque_noise_final: f64,
    /// Chattering of the estimates at the box edges: over the final window, the
    /// number of times a free θ̂_j arrives on an edge of its box (from inside), per
    /// free parameter per second. 0 for an estimate resting on an edge; NaN for a
    /// law without projection or without adaptation.
    pub edge_rate_final: f64,
    /// Settling after the payload change: the last time after the change at which
    /// some `|e_i|` was outside its settling band, minus the change time (0 if none
    /// was, +∞ if one still was at the last point); NaN without a payload change, or
    /// if the run ended before it.
    pub settling_after_change: f64,
    /// Where the steady-state torque noise comes from: the same estimator on each
    /// term of the law over the final window, `√Σ_i σ_i²` per term.
    pub term_noise_final: TermNoise,
    /// The mean nonlinear gain `k_n(e)` of (R9) over the final window (0 for a law
    /// without it).
    pub k_n_final: f64,
    /// When `‖e‖` first exceeded `e_max` (DCARC, DRC, DCAL with e_max).
    pub region_left_at: Option<f64>,
    /// Controller evaluations (continuous) or steps (sampled).
    pub controller_evaluations: u64,
    /// Plant right-hand-side evaluations.
    pub rhs_evaluations: u64,
    /// Logged rows.
    pub rows: u64,
    /// Wall-clock time of the loop, s.
    pub wall_time_s: f64,
    /// The vouched constants checked (`summary.json` writes them at the top level).
    #[serde(skip)]
    pub vouched: Vec<VouchedCheck>,
    /// The guarantee record (written at the top level).
    #[serde(skip)]
    pub guarantee: Guarantee,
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

/// Second differences of the law's terms over the final window.
#[derive(Debug, Clone)]
struct TermSums {
    /// Per term, per joint: the previous two values.
    prev: Vec<[[f64; 2]; 5]>,
    /// Per term, per joint: Σ (Δ²)².
    sum: Vec<[f64; 5]>,
    count: u64,
    k_n_sum: f64,
    k_n_count: u64,
}

impl TermSums {
    fn new(n: usize) -> Self {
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
    fn push(&mut self, out: &DArmOutput<f64>, in_final: bool) {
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

    fn finish(&self) -> (TermNoise, f64) {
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

/// A run that started: its summary and, if it stopped early, why.
#[derive(Debug, Clone)]
pub struct ArmFinished {
    /// The summary up to where the run got.
    pub summary: ArmRunSummary,
    /// Why it stopped early (`None`: completed).
    pub stopped: Option<SimError>,
}

/// A worst ratio along the run.
#[derive(Debug, Clone, Copy)]
struct Worst {
    ratio: f64,
    t: f64,
}

impl Worst {
    fn new() -> Self {
        Self {
            ratio: f64::NEG_INFINITY,
            t: 0.0,
        }
    }

    fn push(&mut self, r: f64, t: f64) {
        if r > self.ratio || (r.is_nan() && !self.ratio.is_nan()) {
            self.ratio = r;
            self.t = t;
        }
    }
}

/// The second differences of τ_i at the evaluation points.
#[derive(Debug, Clone, Default)]
struct Noise {
    prev: Vec<[f64; 2]>,
    count: u64,
    sum: Vec<f64>,
    /// The same over the final window.
    count_final: u64,
    sum_final: Vec<f64>,
}

impl Noise {
    /// `√(mean (Δ²τ_i)² / 6)` of the sums `sum` over `count` points.
    fn sigma(sum: f64, count: u64) -> f64 {
        if count > 0 {
            (sum / count as f64 / 6.0).sqrt()
        } else {
            0.0
        }
    }
}

/// Box-edge arrivals of the free estimates over the final window.
#[derive(Debug, Clone)]
struct Edges {
    /// Whether θ̂_j was on an edge at the previous point (free parameters only).
    on: Vec<bool>,
    /// Arrivals counted in the final window.
    arrivals: u64,
    /// First and last time seen in the final window.
    span: (f64, f64),
}

/// The loop's state and observers.
struct ArmRun<'a> {
    setup: &'a ArmSetup,
    n: usize,
    p: usize,
    state: DArmState<f64>,
    out: DArmOutput<f64>,
    at: JointTargets,
    ws: Workspace,
    m: Vec<f64>,
    dist: Vec<Disturbance>,
    d: Vec<f64>,
    tau_minus_d: Vec<f64>,
    theta_log: Vec<f64>,
    e: Vec<f64>,
    de: Vec<f64>,
    s: Vec<f64>,
    joint_acc: Vec<MetricsAccumulator>,
    overall: MetricsAccumulator,
    noise: Noise,
    k_bar: f64,
    /// (t, V) the envelope starts from (restarted at a payload change).
    origin: (f64, f64),
    change_seen: bool,
    /// Start of the integration segment being integrated. Segments are split
    /// at a payload change, so the true θ of the whole segment — including a
    /// stage evaluated at its end, t = t_change — is `theta_at(segment_start)`:
    /// the left limit before the change, the new θ from it on.
    segment_start: f64,
    /// Last time after the payload change that some |e_i| left its band.
    unsettled_after_change: Option<f64>,
    edges: Edges,
    terms: TermSums,
    final_start: f64,
    zeta_worst: Worst,
    delta_worst: Worst,
    region_left_at: Option<f64>,
    /// Scratch of the (R8) check.
    y_d: Vec<f64>,
    y: Vec<f64>,
    tm: Vec<f64>,
    scratch: [Vec<f64>; 4],
    last_v: f64,
    last_env: f64,
    last_ratio: f64,
    evals: u64,
    rows: u64,
    continuous: bool,
    /// The point of the last right-hand-side evaluation (continuous mode).
    last_rhs: (f64, Vec<f64>),
    xs: Vec<f64>,
    table: Option<(Vec<f64>, usize)>,
}

impl<'a> ArmRun<'a> {
    fn new(setup: &'a ArmSetup) -> Result<Self, SimError> {
        let plan = &setup.plan;
        let (n, p) = (plan.joints(), plan.num_params());
        let c = &plan.controller;
        let ctrl = &setup.controller;
        let theta_hat0 = c.law.adapts().then_some(c.theta_hat0.as_slice());
        let state = ctrl
            .initial_state(theta_hat0)
            .map_err(|e| SimError::InitialState(e.to_string()))?;
        let h = &plan.horizon;
        let bands = &plan.settle_bands;
        let table = match &plan.timing {
            ArmTiming::Sampled(s) if s.y_d == PhiDSource::Table => {
                Some((vec![0.0; TABLE_BLOCK * n * p], usize::MAX))
            }
            _ => None,
        };
        Ok(Self {
            setup,
            n,
            p,
            out: ctrl.new_output(),
            state,
            at: JointTargets::new(n),
            ws: plan.model.workspace(),
            m: vec![0.0; n * n],
            dist: plan.plant.disturbance.iter().map(|d| d.build()).collect(),
            d: vec![0.0; n],
            tau_minus_d: vec![0.0; n],
            theta_log: vec![0.0; p],
            e: vec![0.0; n],
            de: vec![0.0; n],
            s: vec![0.0; n],
            joint_acc: (0..n)
                .map(|i| MetricsAccumulator::new(h.final_window_start(), bands[i]))
                .collect(),
            overall: MetricsAccumulator::new(
                h.final_window_start(),
                bands.iter().map(|b| b * b).sum::<f64>().sqrt(),
            ),
            noise: Noise {
                prev: vec![[f64::NAN; 2]; n],
                count: 0,
                sum: vec![0.0; n],
                count_final: 0,
                sum_final: vec![0.0; n],
            },
            k_bar: 0.0,
            origin: (0.0, setup.v0),
            change_seen: false,
            segment_start: 0.0,
            unsettled_after_change: None,
            edges: Edges {
                on: vec![false; p],
                arrivals: 0,
                span: (f64::NAN, f64::NAN),
            },
            terms: TermSums::new(n),
            final_start: h.final_window_start(),
            zeta_worst: Worst::new(),
            delta_worst: Worst::new(),
            region_left_at: None,
            y_d: vec![0.0; n * p],
            y: vec![0.0; n * p],
            tm: vec![0.0; n],
            scratch: [vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]],
            last_v: f64::NAN,
            last_env: f64::NAN,
            last_ratio: f64::NAN,
            evals: 0,
            rows: 0,
            continuous: matches!(plan.timing, ArmTiming::Continuous(_)),
            last_rhs: (f64::NAN, Vec::new()),
            xs: vec![0.0; 2 * n],
            table,
        })
    }

    fn reference(&mut self, t: f64) {
        self.setup.reference.eval(t, &mut self.at);
    }

    /// The disturbance at the true state `z = [q | q̇]`.
    fn disturb(&mut self, t: f64, z: &[f64]) {
        let n = self.n;
        for i in 0..n {
            self.d[i] = self.dist[i].eval(t, &[z[i], z[n + i]]);
        }
    }

    /// The core's continuous-time law at `(q, q̇)` with the reference in `at`.
    fn evaluate(&mut self, t: f64, q: &[f64], dq: &[f64]) {
        let input = dcarc::arm::ArmInput {
            t,
            q,
            dq,
            q_d: &self.at.q,
            dq_d: &self.at.dq,
            ddq_d: &self.at.ddq,
            y_d: None,
        };
        self.setup
            .controller
            .evaluate(&self.state, &input, &mut self.out);
        self.evals += 1;
    }

    /// `q̈` of the plant at `z = [q | q̇]` under the current `out.tau`.
    fn plant_accel(&mut self, t: f64, z: &[f64], ddq: &mut [f64]) {
        let n = self.n;
        self.disturb(t, z);
        for i in 0..n {
            self.tau_minus_d[i] = self.out.tau[i] - self.d[i];
        }
        // The segment's θ, not θ(t): see `segment_start`.
        let theta = self.setup.plan.plant.theta_at(self.segment_start);
        let ok = self.setup.plan.model.dynamics().forward_dynamics(
            theta,
            &z[..n],
            &z[n..2 * n],
            &self.tau_minus_d,
            ddq,
            &mut self.ws,
        );
        if ok.is_err() {
            ddq.fill(f64::NAN);
        }
    }

    /// Observes the point `(t, z = [q | q̇])` with the law's output in `out`
    /// and θ̂ as the law used it in `theta_log`: metrics, envelope, checks.
    fn measure(&mut self, t: f64, z: &[f64]) {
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
        let (vs, lmax) = super::setup::kinetic_s(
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
        let law = plan.controller.law;
        let v = match law {
            ArmLawKind::Arc => vs,
            ArmLawKind::Dcarc | ArmLawKind::Drc => setup.report.w_value(vs, e_norm * e_norm),
            _ => f64::NAN,
        };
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
        let limits = plan.controller.tau_max.as_deref();
        let cont = self.continuous;
        let in_final = t >= self.final_start;
        let e_dot_norm = if e_norm > 0.0 {
            self.e.iter().zip(&self.de).map(|(a, b)| a * b).sum::<f64>() / e_norm
        } else {
            0.0
        };
        // A second difference exists from the third point on (two earlier τ).
        let has_d2 = self
            .noise
            .prev
            .first()
            .is_some_and(|p| p[0].is_finite() && p[1].is_finite());
        for i in 0..n {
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
        if projects && plan.controller.law.adapts() {
            let (lo, hi) = (&plan.plant.theta_min, &plan.plant.theta_max);
            for j in 0..self.p {
                if plan.plant.is_known(j) {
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
        // (R8) with the true θ.
        self.last_ratio = f64::NAN;
        if let ZetaPlan::Given(_) | ZetaPlan::Estimate { .. } = plan.controller.zeta {
            let model = plan.model.dynamics();
            mismatch_regressor(
                model,
                &plan.controller.lambda,
                &plan.controller.bounded,
                &self.at,
                &self.e,
                &self.s,
                &mut self.y_d,
                &mut self.y,
                &mut self.scratch,
            );
            mul(&self.y, theta, n, &mut self.tm);
            let actual = norm(&self.tm);
            let bound = dcarc::arm::design::mismatch_bound(&setup.sampled.zeta, e_norm, s_norm);
            let r = vouch_ratio(actual, bound);
            self.last_ratio = r;
            self.zeta_worst.push(r, t);
            if let Some(e_max) = plan.controller.e_max {
                if self.region_left_at.is_none() && e_norm > e_max {
                    self.region_left_at = Some(t);
                }
            }
        }
        if has_theorem {
            self.disturb(t, z);
            let r = (0..n)
                .map(|i| vouch_ratio(self.d[i].abs(), plan.plant.delta[i]))
                .fold(0.0, f64::max);
            self.delta_worst.push(r, t);
        }
    }

    /// Logs a row of the point observed last.
    fn record(
        &mut self,
        t: f64,
        z: &[f64],
        meas: Option<(&[f64], &[f64])>,
        obs: &mut dyn ArmObserver,
    ) -> Result<(), SimError> {
        let n = self.n;
        let (q_meas, dq_meas) = meas.unwrap_or((&z[..n], &z[n..2 * n]));
        let row = ArmRow {
            t,
            q: &z[..n],
            dq: &z[n..2 * n],
            q_d: &self.at.q,
            dq_d: &self.at.dq,
            ddq_d: &self.at.ddq,
            q_meas,
            dq_meas,
            s: &self.s,
            theta_hat: &self.theta_log,
            out: &self.out,
            v: self.last_v,
            v_envelope: self.last_env,
            k_bar_m: self.k_bar,
            zeta_ratio: self.last_ratio,
            param_names: &self.setup.plan.plant.param_names,
        };
        obs.record(&row).map_err(SimError::Output)?;
        self.rows += 1;
        Ok(())
    }

    /// Evaluates, observes and (with `log`) records the point `(t, z)`; `z`
    /// holds `[q | q̇ | θ̂]` (continuous) or `[q | q̇]` with θ̂ in the state.
    fn point(
        &mut self,
        t: f64,
        z: &[f64],
        log: bool,
        obs: &mut dyn ArmObserver,
    ) -> Result<(), SimError> {
        let n = self.n;
        self.reference(t);
        self.evaluate(t, &z[..n], &z[n..2 * n]);
        self.theta_log
            .copy_from_slice(self.state.theta_hat.as_slice());
        self.measure(t, z);
        if log {
            self.record(t, z, None, obs)?;
        }
        Ok(())
    }

    fn finish(self, rhs: u64, start: std::time::Instant, ending: Ending) -> ArmRunSummary {
        let setup = self.setup;
        let plan = &setup.plan;
        let pl = &plan.plant;
        let th = self.state.theta_hat.as_slice().to_vec();
        let t_last = self.overall.last_t().unwrap_or(0.0);
        let theta_true = pl.theta_at(t_last).to_vec();
        let free = pl.measurable();
        let theta_error_final = if plan.controller.law.adapts() && !free.is_empty() {
            free.iter()
                .map(|&j| ((th[j] - theta_true[j]) / (pl.theta_max[j] - pl.theta_min[j])).abs())
                .fold(0.0, f64::max)
        } else {
            f64::NAN
        };
        let overall = self.overall.finish();
        let joints = (0..self.n)
            .map(|i| {
                let m = self.joint_acc[i].finish();
                JointMetrics {
                    joint: pl.joint_names[i].clone(),
                    rms_e: m.rms_e,
                    max_e: m.max_e,
                    rms_e_final: m.rms_e_final,
                    max_e_final: m.max_e_final,
                    final_e: self.e[i],
                    rms_tau: m.rms_u,
                    max_tau: m.max_u,
                    torque_noise: Noise::sigma(self.noise.sum[i], self.noise.count),
                    torque_noise_final: Noise::sigma(
                        self.noise.sum_final[i],
                        self.noise.count_final,
                    ),
                    chattering: m.chattering,
                    saturated: m.saturated,
                    settling_time: m.settling_time,
                }
            })
            .collect::<Vec<JointMetrics>>();
        let torque_noise_final = joints
            .iter()
            .map(|j| j.torque_noise_final * j.torque_noise_final)
            .sum::<f64>()
            .sqrt();
        // Per free parameter (θ_min,j < θ_max,j), the set the arrivals are counted over
        // in `measure`: not only the measurable ones of `theta_error_final`.
        let n_free = (0..self.p).filter(|&j| !pl.is_known(j)).count();
        let projects = matches!(plan.controller.law, ArmLawKind::Arc | ArmLawKind::Dcarc);
        let (a, b) = self.edges.span;
        let edge_rate_final = if !(projects && plan.controller.law.adapts()) || n_free == 0 {
            f64::NAN
        } else if b > a {
            self.edges.arrivals as f64 / (n_free as f64 * (b - a))
        } else {
            0.0
        };
        // Still outside the band at the last point: it never settled (+∞), which must
        // not read as "settled at the end".
        let settling_after_change = match &pl.payload_change {
            Some(_) if self.change_seen && self.unsettled_after_change == Some(t_last) => {
                f64::INFINITY
            }
            Some(ch) if self.change_seen => self.unsettled_after_change.map_or(0.0, |u| u - ch.t),
            _ => f64::NAN,
        };
        let (term_noise_final, k_n_final) = self.terms.finish();
        let mut vouched = Vec::new();
        if setup.theorem().is_some() {
            vouched.push(check(
                "plant.delta",
                pl.delta.clone(),
                "|d_i(t)| <= delta_i for every joint (R1)",
                self.delta_worst,
                overall.points,
            ));
        }
        if !matches!(plan.controller.zeta, ZetaPlan::Unused) {
            let mut zeta = check(
                "controller.zeta",
                setup.sampled.zeta.to_vec(),
                "||Y~_L theta|| <= zeta_1||e|| + zeta_2||s|| + zeta_3||s|| ||e|| + zeta_4||e||^2 \
                 (R8), true theta along the run",
                self.zeta_worst,
                overall.points,
            );
            zeta.estimated = matches!(plan.controller.zeta, ZetaPlan::Estimate { .. });
            vouched.push(zeta);
        }
        let guarantee = assess(
            setup,
            &overall,
            &vouched,
            self.region_left_at,
            ending,
            t_last,
        );
        ArmRunSummary {
            joints,
            overall,
            theta_hat_final: th,
            theta_true,
            theta_error_final,
            k_bar_m: self.k_bar,
            torque_noise_final,
            edge_rate_final,
            settling_after_change,
            term_noise_final,
            k_n_final,
            region_left_at: self.region_left_at,
            controller_evaluations: self.evals,
            rhs_evaluations: rhs,
            rows: self.rows,
            wall_time_s: start.elapsed().as_secs_f64(),
            vouched,
            guarantee,
        }
    }
}

fn check(name: &str, value: Vec<f64>, rule: &'static str, w: Worst, points: u64) -> VouchedCheck {
    let worst = if points == 0 { f64::NAN } else { w.ratio };
    VouchedCheck {
        name: name.into(),
        value,
        rule,
        worst_ratio: worst,
        at_t: w.t,
        held: vouch_held(worst),
        before_run: None,
        estimated: false,
    }
}

/// The guarantee record of a manipulator run (same wording as single-input runs).
fn assess(
    setup: &ArmSetup,
    metrics: &Metrics,
    vouched: &[VouchedCheck],
    region_left_at: Option<f64>,
    ending: Ending,
    t_last: f64,
) -> Guarantee {
    let plan = &setup.plan;
    let law = plan.controller.law;
    let theorem = setup.theorem().ok_or_else(|| {
        format!(
            "law = \"{}\" has no guarantee in this theory (no robust term with a parameter box)",
            law.name()
        )
    });
    let failed_conditions = setup
        .report
        .conditions
        .as_slice()
        .iter()
        .filter(|c| !c.holds)
        .map(|c| (c.name, c.lhs, c.rhs))
        .collect();
    let mut sensing = Vec::new();
    let sampled = match &plan.timing {
        ArmTiming::Sampled(s) => {
            sensing = sensing_reasons(s, plan);
            Some(s.ts)
        }
        _ => None,
    };
    let mut other = Vec::new();
    if let (
        Some(t),
        dcarc::arm::Region::Holds | dcarc::arm::Region::Fails | dcarc::arm::Region::NotChecked,
    ) = (region_left_at, setup.report.region)
    {
        other.push(format!(
            "operating region ||e|| <= e_max = {} of (R8) left at t = {} s: the zeta no longer bound \
             the mismatch there",
            plan.controller.e_max.unwrap_or(f64::NAN),
            human_time(t)
        ));
    }
    if let Some(ch) = &plan.plant.payload_change {
        if !ch.outside_box.is_empty() && t_last >= ch.t {
            other.push(format!(
                "the payload changed at t = {} s to parameters outside the box ({}): theta is not in \
                 the box the controller is told",
                human_time(ch.t),
                ch.outside_box.join(", ")
            ));
        }
    }
    Guarantee::from_facts(Facts {
        theorem,
        failed_conditions,
        sampled,
        sensing,
        metrics,
        left_box: !metrics.theta_hat_in_box,
        other,
        vouched,
        ending,
        tolerance: setup.envelope_tolerance(),
        predicted_final: setup.predicted_final_e(),
    })
}

/// The sensing that the theorems do not cover, in words.
fn sensing_reasons(s: &ArmSampling, plan: &super::plan::ArmPlan) -> Vec<String> {
    let mut v = Vec::new();
    let sn = &s.sensor;
    let joints = |f: &dyn Fn(usize) -> bool| -> Vec<String> {
        (0..plan.joints())
            .filter(|&i| f(i))
            .map(|i| format!("{}", i + 1))
            .collect()
    };
    let q = joints(&|i| sn.quantum[i] > 0.0);
    if !q.is_empty() {
        v.push(format!(
            "quantised positions (encoder) on joints {}: the theorems assume exact q",
            q.join(", ")
        ));
    }
    match sn.velocity {
        Velocity::Difference => v.push(
            "velocity by backward difference of the measured positions: the theorems assume exact q'"
                .into(),
        ),
        Velocity::Filter { cutoff_hz } => v.push(format!(
            "velocity by a filtered difference ({cutoff_hz} Hz): the theorems assume exact q'"
        )),
        _ => {}
    }
    let noisy = joints(&|i| sn.noise_q[i] > 0.0 || sn.noise_dq[i] > 0.0);
    if !noisy.is_empty() {
        v.push(format!(
            "measurement noise on joints {}: the theorems assume exact q, q'",
            noisy.join(", ")
        ));
    }
    v
}

/// Runs a manipulator scenario, sending logged rows to `obs`; a run that
/// stops early returns its summary up to there with the reason.
pub fn simulate_arm(setup: &ArmSetup, obs: &mut dyn ArmObserver) -> Result<ArmFinished, SimError> {
    let start = std::time::Instant::now();
    let mut run = ArmRun::new(setup)?;
    let result = match &setup.plan.timing {
        ArmTiming::Continuous(i) => continuous(&mut run, i, obs),
        ArmTiming::Sampled(s) => sampled(&mut run, s, obs),
    };
    Ok(match result {
        Ok(rhs) => ArmFinished {
            summary: run.finish(rhs, start, Ending::Completed),
            stopped: None,
        },
        Err((e, rhs)) => {
            let t = run.overall.last_t().unwrap_or(0.0);
            ArmFinished {
                summary: run.finish(rhs, start, Ending::Stopped(t)),
                stopped: Some(e),
            }
        }
    })
}

fn diverged(t: f64, z: &[f64], bound: f64) -> Result<(), SimError> {
    if z.iter().all(|v| v.is_finite() && v.abs() <= bound) {
        Ok(())
    } else {
        Err(SimError::Diverged {
            t,
            state: z.to_vec(),
            bound,
        })
    }
}

impl OdeSystem for ArmRun<'_> {
    fn rhs(&mut self, t: f64, z: &[f64], dz: &mut [f64]) {
        let n = self.n;
        self.state
            .theta_hat
            .as_mut_slice()
            .copy_from_slice(&z[2 * n..]);
        self.reference(t);
        let (q, dq) = z[..2 * n].split_at(n);
        // The slices borrow z, not self.
        let input = dcarc::arm::ArmInput {
            t,
            q,
            dq,
            q_d: &self.at.q,
            dq_d: &self.at.dq,
            ddq_d: &self.at.ddq,
            y_d: None,
        };
        self.setup
            .controller
            .evaluate(&self.state, &input, &mut self.out);
        self.evals += 1;
        dz[..n].copy_from_slice(&z[n..2 * n]);
        let mut ddq = std::mem::take(&mut self.xs);
        self.plant_accel(t, z, &mut ddq[..n]);
        dz[n..2 * n].copy_from_slice(&ddq[..n]);
        self.xs = ddq;
        dz[2 * n..].copy_from_slice(self.out.theta_hat_dot.as_slice());
        self.last_rhs.0 = t;
        self.last_rhs.1.clear();
        self.last_rhs.1.extend_from_slice(z);
    }

    fn post_step(&mut self, t: f64, z: &mut [f64]) -> bool {
        let n = self.n;
        let projects = matches!(
            self.setup.plan.controller.law,
            ArmLawKind::Arc | ArmLawKind::Dcarc
        );
        let bx = self.setup.controller.theta_box();
        let clamped = projects && !bx.contains(&z[2 * n..]);
        if clamped {
            bx.clamp_in_place(&mut z[2 * n..]);
        }
        self.state
            .theta_hat
            .as_mut_slice()
            .copy_from_slice(&z[2 * n..]);
        if !(self.last_rhs.0 == t && self.last_rhs.1 == z) {
            self.reference(t);
            let (q, dq) = z[..2 * n].split_at(n);
            let input = dcarc::arm::ArmInput {
                t,
                q,
                dq,
                q_d: &self.at.q,
                dq_d: &self.at.dq,
                ddq_d: &self.at.ddq,
                y_d: None,
            };
            self.setup
                .controller
                .evaluate(&self.state, &input, &mut self.out);
            self.evals += 1;
        }
        self.theta_log.copy_from_slice(&z[2 * n..]);
        self.measure(t, z);
        clamped
    }
}

/// The continuous loop; returns the right-hand-side evaluations.
fn continuous(
    run: &mut ArmRun<'_>,
    integrator: &Integrator,
    obs: &mut dyn ArmObserver,
) -> Result<u64, (SimError, u64)> {
    let setup = run.setup;
    let plan = &setup.plan;
    let (n, p) = (run.n, run.p);
    let h = &plan.horizon;
    let (t_end, out_dt, bound) = (h.t_end, h.log_interval(), h.divergence_bound);
    let mut z = vec![0.0; 2 * n + p];
    z[..n].copy_from_slice(&plan.plant.q0);
    z[n..2 * n].copy_from_slice(&plan.plant.dq0);
    z[2 * n..].copy_from_slice(run.state.theta_hat.as_slice());
    #[allow(clippy::large_enum_variant)]
    enum Stepper {
        Rk4(Rk4, f64),
        Dp(DormandPrince54),
    }
    let mut stepper = match integrator {
        Integrator::Rk4 { step } => Stepper::Rk4(Rk4::new(z.len()), *step),
        Integrator::DormandPrince(o) => Stepper::Dp(
            DormandPrince54::new(z.len(), *o)
                .map_err(|e| (SimError::Integration(e.to_string()), 0))?,
        ),
    };
    let change = plan.plant.payload_change.as_ref().map(|c| c.t);
    let steps = ((t_end / out_dt).round() as u64).max(1);
    let mut t = 0.0;
    let mut drive = |run: &mut ArmRun<'_>| -> Result<(), SimError> {
        for j in 0..=steps {
            let tj = if j == steps { t_end } else { j as f64 * out_dt };
            if j > 0 {
                // Land on the payload change when it falls inside this interval.
                let mut targets = [tj, tj];
                if let Some(tc) = change.filter(|&tc| tc > t && tc < tj) {
                    targets[0] = tc;
                }
                for target in targets {
                    if target <= t {
                        continue;
                    }
                    run.segment_start = t;
                    match &mut stepper {
                        Stepper::Dp(dp) => {
                            if let Err(e) = dp.integrate_to(run, &mut t, &mut z, target) {
                                return Err(match e {
                                    IntegrationError::StepTooSmall { t, h } => {
                                        SimError::StepCollapsed {
                                            t,
                                            h,
                                            h_min: dp.options().h_min,
                                            rhs_evals: dp.rhs_evals(),
                                            fastest: None,
                                        }
                                    }
                                    IntegrationError::TooManySteps { t } => SimError::Budget {
                                        t,
                                        max_steps: dp.options().max_steps,
                                        rhs_evals: dp.rhs_evals(),
                                        fastest: None,
                                    },
                                    e => SimError::Integration(e.to_string()),
                                });
                            }
                        }
                        Stepper::Rk4(rk, step) => {
                            rk.integrate_to(run, &mut t, &mut z, target, *step)
                        }
                    }
                    t = target;
                }
            }
            diverged(t, &z[..2 * n], bound)?;
            run.state
                .theta_hat
                .as_mut_slice()
                .copy_from_slice(&z[2 * n..]);
            // The metrics saw t_j at the step that landed there (t = 0: here);
            // the law's output, e, s and V there are the ones that step observed.
            if j == 0 {
                run.point(t, &z, true, obs)?;
            } else {
                run.record(t, &z, None, obs)?;
            }
        }
        Ok(())
    };
    let result = drive(run);
    let rhs = match &stepper {
        Stepper::Rk4(rk, _) => rk.rhs_evals(),
        Stepper::Dp(dp) => dp.rhs_evals(),
    };
    result.map(|()| rhs).map_err(|e| (e, rhs))
}

/// The plant with τ held: `z = [q | q̇]`.
struct Held<'r, 'a> {
    run: &'r mut ArmRun<'a>,
}

impl OdeSystem for Held<'_, '_> {
    fn rhs(&mut self, t: f64, z: &[f64], dz: &mut [f64]) {
        let n = self.run.n;
        dz[..n].copy_from_slice(&z[n..2 * n]);
        let mut ddq = std::mem::take(&mut self.run.xs);
        self.run.plant_accel(t, z, &mut ddq[..n]);
        dz[n..2 * n].copy_from_slice(&ddq[..n]);
        self.run.xs = ddq;
    }
}

/// The sampled loop; returns the plant right-hand-side evaluations.
fn sampled(
    run: &mut ArmRun<'_>,
    s: &ArmSampling,
    obs: &mut dyn ArmObserver,
) -> Result<u64, (SimError, u64)> {
    let mut rk = Rk4::new(2 * run.n);
    let r = samples(run, s, obs, &mut rk);
    let rhs = rk.rhs_evals();
    r.map(|()| rhs).map_err(|e| (e, rhs))
}

fn samples(
    run: &mut ArmRun<'_>,
    s: &ArmSampling,
    obs: &mut dyn ArmObserver,
    rk: &mut Rk4,
) -> Result<(), SimError> {
    let setup = run.setup;
    let plan = &setup.plan;
    let (n, p) = (run.n, run.p);
    let h = &plan.horizon;
    let (t_end, bound, ts) = (h.t_end, h.divergence_bound, s.ts);
    let ratio = t_end / ts;
    let k_total = ((ratio - 1e-9 * ratio.max(1.0)).ceil() as u64).max(1);
    let decim = ((h.log_interval() / ts).round() as u64).max(1);
    let mut sensors = JointSensors::new(&s.sensor, ts);
    let mut z = vec![0.0; 2 * n];
    z[..n].copy_from_slice(&plan.plant.q0);
    z[n..].copy_from_slice(&plan.plant.dq0);
    let change = plan.plant.payload_change.as_ref().map(|c| c.t);
    let mut q_m = vec![0.0; n];
    let mut dq_m = vec![0.0; n];
    let mut scratch_ref = JointTargets::new(n);
    let np = n * p;
    let mut t = 0.0;
    for k in 0..k_total {
        let tk = k as f64 * ts;
        // 1. sample
        sensors.measure(&z[..n], &z[n..], &mut q_m, &mut dq_m);
        // 2. reference and table row
        run.reference(tk);
        if let Some((buf, start)) = &mut run.table {
            let kk = k as usize;
            if *start == usize::MAX || kk >= *start + TABLE_BLOCK {
                for (j, block) in buf.chunks_exact_mut(np).enumerate() {
                    let tj = (kk + j) as f64 * ts;
                    setup.reference.eval(tj, &mut scratch_ref);
                    setup.controller.desired_regressor(
                        &scratch_ref.q,
                        &scratch_ref.dq,
                        &scratch_ref.ddq,
                        block,
                    );
                }
                *start = kk;
            }
        }
        let row = run
            .table
            .as_ref()
            .map(|(buf, start)| &buf[(k as usize - start) * np..(k as usize - start + 1) * np]);
        // θ̂ as the law uses it, before its update.
        run.theta_log
            .copy_from_slice(run.state.theta_hat.as_slice());
        // 3. law and discrete update: the core's step
        let input = dcarc::arm::ArmInput {
            t: tk,
            q: &q_m,
            dq: &dq_m,
            q_d: &run.at.q,
            dq_d: &run.at.dq,
            ddq_d: &run.at.ddq,
            y_d: row,
        };
        setup
            .controller
            .step(&mut run.state, &input, ts, &mut run.out);
        run.evals += 1;
        // 4. observe and log
        run.measure(tk, &z);
        if k.is_multiple_of(decim) {
            run.record(tk, &z, Some((&q_m, &dq_m)), obs)?;
        }
        // 5. hold and integrate (split at a payload change)
        let t_next = if k + 1 == k_total {
            t_end
        } else {
            (k + 1) as f64 * ts
        };
        t = tk;
        let sub = ts / s.substeps as f64;
        let mut held = Held { run: &mut *run };
        if let Some(tc) = change.filter(|&tc| tc > tk && tc < t_next) {
            held.run.segment_start = t;
            rk.integrate_to(&mut held, &mut t, &mut z, tc, sub);
        }
        held.run.segment_start = t;
        rk.integrate_to(&mut held, &mut t, &mut z, t_next, sub);
        // 6. divergence
        diverged(t, &z, bound)?;
    }
    // Final row at t_end: the law evaluated (not applied) at the true state.
    run.point(t, &z, true, obs)
}
