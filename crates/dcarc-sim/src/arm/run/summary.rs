//! The summary of a manipulator run (`summary.json` `run`): per-joint and
//! whole-arm metrics, the torque noise of each term of the law, the box-edge
//! arrivals, the settling after a payload change, the vouched checks (δ, the
//! ζ of (R8)) and the guarantee record of Theorems R-A/R-C.

use super::super::plan::ArmPlan;
use super::super::sensor::{ArmSensor, Velocity};
use super::super::setup::ArmSetup;
use super::accumulate::{Noise, Worst};
use super::ArmRun;
use crate::metrics::{Metrics, TermNoise};
use crate::plan::Timing;
use crate::sim::{human_time, vouch_held, Ending, Facts, Guarantee, RunReport, VouchedCheck};
use serde::Serialize;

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

impl RunReport for ArmRunSummary {
    fn guarantee(&self) -> &Guarantee {
        &self.guarantee
    }

    fn vouched(&self) -> &[VouchedCheck] {
        &self.vouched
    }

    fn metrics(&self) -> &Metrics {
        &self.overall
    }

    fn theta_error_final(&self) -> f64 {
        self.theta_error_final
    }

    fn torque_noise_final(&self) -> f64 {
        self.torque_noise_final
    }

    fn term_noise_final(&self) -> Option<&TermNoise> {
        Some(&self.term_noise_final)
    }

    fn k_n_final(&self) -> f64 {
        self.k_n_final
    }

    fn settling_after_change(&self) -> f64 {
        self.settling_after_change
    }

    fn edge_rate_final(&self) -> f64 {
        self.edge_rate_final
    }
}

impl ArmRun<'_> {
    /// The summary once the loop has ended (`ending`), with the wall time since `start`.
    pub(super) fn summary(
        self,
        rhs: u64,
        start: std::time::Instant,
        ending: Ending,
    ) -> ArmRunSummary {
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
        let projects = plan.controller.kind().projects();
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
        if let Some(value) = setup.zeta() {
            let mut zeta = check(
                "controller.zeta",
                value.to_vec(),
                "||Y~_L theta|| <= zeta_1||e|| + zeta_2||s|| + zeta_3||s|| ||e|| + zeta_4||e||^2 \
                 (R8), true theta along the run",
                self.zeta_worst,
                overall.points,
            );
            zeta.estimated = setup.sampled.zeta_source == "estimate";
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
    let law = plan.controller.kind();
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
        Timing::Sampled(s) => {
            sensing = sensing_reasons(&s.sensor, plan);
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
            plan.controller.law.zeta().and_then(|z| z.e_max()).unwrap_or(f64::NAN),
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
fn sensing_reasons(sn: &ArmSensor, plan: &ArmPlan) -> Vec<String> {
    let mut v = Vec::new();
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
