//! The state of a manipulator run: the core controller's state and output,
//! the plant's scratch, the reference, and everything the run observes.

use super::super::model::Workspace;
use super::super::observe::{columns, ArmQuantity, ArmRowView};
use super::super::reference::JointTargets;
use super::super::setup::ArmSetup;
use super::accumulate::{Edges, Noise, TermSums, Worst};
use crate::metrics::MetricsAccumulator;
use crate::noise::Disturbance;
use crate::plan::Timing;
use crate::sim::{Columns, Observer, Progress, Row, SimError};
use dcarc::arm::{DArmOutput, DArmState};

/// The loop's state and observers.
pub(crate) struct ArmRun<'a> {
    pub(super) setup: &'a ArmSetup,
    pub(super) n: usize,
    pub(super) p: usize,
    pub(super) state: DArmState<f64>,
    pub(super) out: DArmOutput<f64>,
    pub(super) at: JointTargets,
    pub(super) ws: Workspace,
    pub(super) m: Vec<f64>,
    pub(super) dist: Vec<Disturbance>,
    pub(super) d: Vec<f64>,
    pub(super) tau_minus_d: Vec<f64>,
    pub(super) theta_log: Vec<f64>,
    pub(super) e: Vec<f64>,
    pub(super) de: Vec<f64>,
    pub(super) s: Vec<f64>,
    pub(super) joint_acc: Vec<MetricsAccumulator>,
    pub(super) overall: MetricsAccumulator,
    pub(super) noise: Noise,
    pub(super) k_bar: f64,
    /// (t, V) the envelope starts from (restarted at a payload change).
    pub(super) origin: (f64, f64),
    pub(super) change_seen: bool,
    /// Start of the integration segment being integrated. Segments are split
    /// at a payload change, so the true θ of the whole segment — including a
    /// stage evaluated at its end, t = t_change — is `theta_at(segment_start)`:
    /// the left limit before the change, the new θ from it on.
    pub(super) segment_start: f64,
    /// Last time after the payload change that some |e_i| left its band.
    pub(super) unsettled_after_change: Option<f64>,
    pub(super) edges: Edges,
    pub(super) terms: TermSums,
    pub(super) final_start: f64,
    pub(super) zeta_worst: Worst,
    pub(super) delta_worst: Worst,
    pub(super) region_left_at: Option<f64>,
    /// Scratch of the (R8) check.
    pub(super) y_d: Vec<f64>,
    pub(super) y: Vec<f64>,
    pub(super) tm: Vec<f64>,
    pub(super) scratch: [Vec<f64>; 4],
    pub(super) last_v: f64,
    pub(super) last_env: f64,
    pub(super) last_ratio: f64,
    pub(super) evals: u64,
    pub(super) rows: u64,
    /// Continuous mode (the loop knows ė at its points).
    pub(super) continuous: bool,
    /// The columns of the rows and the values of the row being logged.
    pub(super) columns: Columns<ArmQuantity>,
    pub(super) row: Vec<f64>,
    /// Scratch of the Y_d table's reference.
    pub(super) table_ref: JointTargets,
    /// Where a progress bar reads the simulated time.
    pub(super) progress: Option<&'a Progress>,
}

impl<'a> ArmRun<'a> {
    /// The run of `setup` from its initial state.
    pub(super) fn new(
        setup: &'a ArmSetup,
        progress: Option<&'a Progress>,
    ) -> Result<Self, SimError> {
        let plan = &setup.plan;
        let (n, p) = (plan.joints(), plan.num_params());
        let c = &plan.controller;
        let ctrl = &setup.controller;
        let theta_hat0 = c.law.adaptation().map(|a| a.theta_hat0.as_slice());
        let state = ctrl
            .initial_state(theta_hat0)
            .map_err(|e| SimError::InitialState(e.to_string()))?;
        let h = &plan.horizon;
        let bands = &plan.settle_bands;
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
            continuous: matches!(plan.timing, Timing::Continuous(_)),
            columns: columns(n, &plan.plant.param_names),
            row: Vec::new(),
            table_ref: JointTargets::new(n),
            progress,
        })
    }

    /// The reference at `t` into `at`.
    pub(super) fn reference(&mut self, t: f64) {
        self.setup.reference.eval(t, &mut self.at);
    }

    /// The disturbance at the true state `z = [q | q̇]`.
    pub(super) fn disturb(&mut self, t: f64, z: &[f64]) {
        let n = self.n;
        for i in 0..n {
            self.d[i] = self.dist[i].eval(t, &[z[i], z[n + i]]);
        }
    }

    /// The core's continuous-time law at `(q, q̇)` with the reference in `at`.
    pub(super) fn evaluate(&mut self, t: f64, q: &[f64], dq: &[f64]) {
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
    pub(super) fn plant_accel(&mut self, t: f64, z: &[f64], ddq: &mut [f64]) {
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

    /// Logs a row of the point observed last (`meas`: what the sensors
    /// measured, `[q_m | q̇_m]`; the true state where `None`).
    pub(super) fn record(
        &mut self,
        t: f64,
        z: &[f64],
        meas: Option<&[f64]>,
        obs: &mut dyn Observer<ArmQuantity>,
    ) -> Result<(), SimError> {
        let n = self.n;
        if obs.wants_rows() {
            let meas = meas.unwrap_or(&z[..2 * n]);
            let view = ArmRowView {
                t,
                q: &z[..n],
                dq: &z[n..2 * n],
                q_d: &self.at.q,
                dq_d: &self.at.dq,
                q_meas: &meas[..n],
                dq_meas: &meas[n..2 * n],
                s: &self.s,
                theta_hat: &self.theta_log,
                out: &self.out,
                v: self.last_v,
                v_envelope: self.last_env,
                k_bar_m: self.k_bar,
                zeta_ratio: self.last_ratio,
            };
            view.fill(&self.columns, &mut self.row);
            let row = Row {
                columns: &self.columns,
                values: &self.row,
            };
            obs.record(&row).map_err(SimError::Output)?;
        }
        self.rows += 1;
        Ok(())
    }
}
