//! A manipulator run as the engine drives it ([`crate::sim`]'s order of
//! events), what it observes, and its summary.
//!
//! # What the loop integrates
//! The plant state is `[q (n) | q̇ (n)]`; the controller state integrated in
//! continuous mode is θ̂ (p), with the core's `θ̂̇`. The plant is the forward
//! dynamics `q̈ = M⁻¹(τ − d − C q̇ − G − F)` with the true θ of the segment
//! (`dcarc_rbd`'s CRBA + Cholesky for a URDF chain) and the disturbance
//! `d_i(t, [q_i, q̇_i])`; a payload change is the kind's event, on which the
//! integrator lands (continuous) or which splits a sample interval (sampled).
//! The sensors are [`super::sensor`]'s (encoders, velocity estimation, noise);
//! with `y_d = "table"` the rows of the table are `Y_d(t_k)`.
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

mod accumulate;
mod measure;
mod state;
mod summary;

pub use summary::{ArmRunSummary, JointMetrics};

use super::observe::ArmQuantity;
use super::sensor::JointSensors;
use super::setup::ArmSetup;
use crate::plan::{PhiDSource, Timing};
use crate::sim::{Ending, Finished, Loop, Observer, Progress, SimError};
use state::ArmRun;

/// Y_d table blocks (samples) filled ahead of the loop.
const TABLE_BLOCK: usize = 1 << 12;

/// Runs a manipulator scenario, sending logged rows to `obs`; a run that
/// stops early returns its summary up to there with the reason. Fails only
/// when the run cannot start (the controller's initial state).
pub fn simulate_arm(
    setup: &ArmSetup,
    obs: &mut dyn Observer<ArmQuantity>,
    progress: Option<&Progress>,
) -> Result<Finished<ArmRunSummary>, SimError> {
    let start = std::time::Instant::now();
    let run = ArmRun::new(setup, progress)?;
    let plan = &setup.plan;
    Ok(crate::sim::run_loop(
        run,
        &plan.timing,
        &plan.horizon,
        obs,
        start,
    ))
}

impl ArmRun<'_> {
    /// Evaluates, observes and (with `log`) records the point `(t, z)` with
    /// `z = [q | q̇]` and θ̂ in the state.
    fn point(
        &mut self,
        t: f64,
        z: &[f64],
        log: bool,
        obs: &mut dyn Observer<ArmQuantity>,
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

    /// ARC and DCARC project θ̂ onto its box.
    fn projects(&self) -> bool {
        self.setup.plan.controller.kind().projects()
    }
}

impl Loop for ArmRun<'_> {
    type Quantity = ArmQuantity;
    type Sensor = JointSensors;
    type Summary = ArmRunSummary;

    fn plant_len(&self) -> usize {
        2 * self.n
    }

    fn controller_len(&self) -> usize {
        self.p
    }

    fn initial_plant(&self, x: &mut [f64]) {
        let (n, pl) = (self.n, &self.setup.plan.plant);
        x[..n].copy_from_slice(&pl.q0);
        x[n..].copy_from_slice(&pl.dq0);
    }

    fn initial_controller(&self, c: &mut [f64]) {
        c.copy_from_slice(self.state.theta_hat.as_slice());
    }

    fn event_in(&self, a: f64, b: f64) -> Option<f64> {
        let change = self.setup.plan.plant.payload_change.as_ref();
        change.map(|c| c.t).filter(|&tc| tc > a && tc < b)
    }

    fn segment(&mut self, t: f64) {
        self.segment_start = t;
    }

    fn reference(&mut self, t: f64) {
        ArmRun::reference(self, t);
    }

    fn load(&mut self, c: &[f64]) {
        self.state.theta_hat.as_mut_slice().copy_from_slice(c);
    }

    fn evaluate(&mut self, t: f64, x: &[f64]) {
        let n = self.n;
        ArmRun::evaluate(self, t, &x[..n], &x[n..2 * n]);
    }

    fn rates(&self, dc: &mut [f64]) {
        dc.copy_from_slice(self.out.theta_hat_dot.as_slice());
    }

    fn plant(&mut self, t: f64, x: &[f64], dx: &mut [f64]) {
        let n = self.n;
        let (dq, ddq) = dx.split_at_mut(n);
        dq.copy_from_slice(&x[n..2 * n]);
        self.plant_accel(t, x, ddq);
    }

    fn clamp(&self, c: &mut [f64]) -> bool {
        let bx = self.setup.controller.theta_box();
        let clamped = self.projects() && !bx.contains(c);
        if clamped {
            bx.clamp_in_place(c);
        }
        clamped
    }

    fn accepted(&mut self, t: f64, x: &[f64]) {
        self.theta_log
            .copy_from_slice(self.state.theta_hat.as_slice());
        self.measure(t, x);
    }

    fn log_point(
        &mut self,
        first: bool,
        t: f64,
        x: &[f64],
        obs: &mut dyn Observer<ArmQuantity>,
    ) -> Result<(), SimError> {
        // The metrics saw t_j at the step that landed there (t = 0: here);
        // the law's output, e, s and V there are the ones that step observed.
        if first {
            self.point(t, x, true, obs)
        } else {
            self.record(t, x, None, obs)
        }
    }

    fn sensor(&self, ts: f64) -> JointSensors {
        let Timing::Sampled(s) = &self.setup.plan.timing else {
            unreachable!("the sampled loop runs a sampled plan")
        };
        JointSensors::new(&s.sensor, ts)
    }

    fn table(&self) -> Option<(usize, usize)> {
        let table = self
            .setup
            .plan
            .timing
            .sampling()
            .is_some_and(|s| s.phi_d == PhiDSource::Table);
        table.then_some((self.n * self.p, TABLE_BLOCK))
    }

    fn table_row(&mut self, t: f64, row: &mut [f64]) {
        let setup = self.setup;
        setup.reference.eval(t, &mut self.table_ref);
        let r = &self.table_ref;
        setup.controller.desired_regressor(&r.q, &r.dq, &r.ddq, row);
    }

    fn before_step(&mut self, _t: f64, _x: &[f64]) {
        // θ̂ as the law uses it, before its update.
        self.theta_log
            .copy_from_slice(self.state.theta_hat.as_slice());
    }

    fn step(&mut self, t: f64, meas: &[f64], row: Option<&[f64]>, ts: f64) {
        let n = self.n;
        let input = dcarc::arm::ArmInput {
            t,
            q: &meas[..n],
            dq: &meas[n..2 * n],
            q_d: &self.at.q,
            dq_d: &self.at.dq,
            ddq_d: &self.at.ddq,
            y_d: row,
        };
        self.setup
            .controller
            .step(&mut self.state, &input, ts, &mut self.out);
        self.evals += 1;
    }

    fn observe(
        &mut self,
        t: f64,
        x: &[f64],
        meas: &[f64],
        log: bool,
        obs: &mut dyn Observer<ArmQuantity>,
    ) -> Result<(), SimError> {
        self.measure(t, x);
        if log {
            self.record(t, x, Some(meas), obs)?;
        }
        Ok(())
    }

    fn final_point(
        &mut self,
        t: f64,
        x: &[f64],
        obs: &mut dyn Observer<ArmQuantity>,
    ) -> Result<(), SimError> {
        // The law evaluated (not applied) at the true state.
        self.point(t, x, true, obs)
    }

    fn last_t(&self) -> Option<f64> {
        self.overall.last_t()
    }

    fn finish(self, rhs: u64, start: std::time::Instant, ending: Ending) -> ArmRunSummary {
        self.summary(rhs, start, ending)
    }
}

impl crate::kind::Designed for ArmSetup {
    type Quantity = ArmQuantity;
    type Summary = ArmRunSummary;

    const KIND: crate::scenario::PlantKind = crate::scenario::PlantKind::Manipulator;

    fn name(&self) -> &str {
        &self.plan.name
    }

    fn law_name(&self) -> &'static str {
        self.plan.controller.kind().name()
    }

    fn mode(&self) -> crate::plan::Mode {
        self.plan.mode()
    }

    fn horizon(&self) -> &crate::plan::Horizon {
        &self.plan.horizon
    }

    fn theorem(&self) -> Option<crate::sim::Theorem> {
        ArmSetup::theorem(self)
    }

    fn predicted_final_error(&self) -> f64 {
        if self.theorem().is_some() {
            self.predicted_final_e()
        } else {
            f64::NAN
        }
    }

    /// Also every row of the steady-state zoom window, where the overlays show
    /// the per-sample torque noise.
    fn study_recorder(&self) -> crate::sim::Decimated<ArmQuantity> {
        let h = &self.plan.horizon;
        crate::sim::Decimated::for_horizon(h, 4000).keep_window(h.zoom_window())
    }

    fn simulate(
        &self,
        obs: &mut dyn Observer<ArmQuantity>,
        progress: Option<&Progress>,
    ) -> Result<Finished<ArmRunSummary>, SimError> {
        simulate_arm(self, obs, progress)
    }
}
