//! A single-input run as the engine drives it ([`crate::sim`]'s order of
//! events), and its summary.
//!
//! # What the loop integrates and observes
//! The plant state is `x` (n entries) or, with first-order input dynamics
//! (43) (`law = "dcarc_backstepping"`), `[x | u]` with
//! `u̇ = φ_u(x,u)ᵀθ + Δ_u(x,t) + v`, where the law (46) outputs `v`. The
//! controller states integrated in continuous mode are `[θ̂ (p) | x_c (n_c)]`
//! (`dθ̂/dt = Proj(Γτ)`, `dx_c/dt = A_c x_c + B_c e_1`); PID's are its
//! integral and filter states. The metrics, the envelope check and the
//! vouched constants are fed at every evaluation point with the true error
//! `x(t) − x_d(t)` and the state `(θ̂, x_c)` the law used (sampled: before the
//! step's update, V computed from it).
//!
//! Backstepping, sampled: the measurement of `u` is exact (sensor models act
//! on `x` only); the core's discrete step makes the held `v_k` carry
//! `v_s3 = −φ_dᵀ(θ̂_{k+1} − θ̂_k)/T_s` of the clamped update. The logged `V` is
//! `V_st` of (49) from the TRUE state (the law is evaluated once more at the
//! true `x, u` to get `z_u`), against the Theorem 4 envelope (56).

use super::control::{self, Control};
use super::guarantee;
use super::observe::{columns, Quantity, RowView, Terms};
use super::plant::Plant;
use super::sensor::StateSensors;
use super::setup::{LoopController, Setup};
use super::vouch;
use crate::metrics::{Metrics, MetricsAccumulator, Point};
use crate::plan::{PhiDSource, Timing};
use crate::sim::budget::FastTerm;
use crate::sim::{Columns, Ending, Guarantee, Loop, Observer, Progress, Row, RunReport, SimError};
use crate::sim::{Finished, VouchedCheck};
use dcarc::Status;
use serde::Serialize;

/// The φ_d table (Remark 2 (i)) is filled ahead of the loop in blocks of
/// this many samples, so memory stays bounded on long runs.
const TABLE_BLOCK: usize = 1 << 14;

/// Summary of a finished run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunSummary {
    /// The metrics.
    pub metrics: Metrics,
    /// θ̂ at the end.
    pub theta_hat_final: Vec<f64>,
    /// True θ.
    pub theta_true: Vec<f64>,
    /// Estimate convergence: `‖(θ̂_final − θ)/θ_M‖_∞`, the largest final
    /// estimation error relative to the box width (NaN for PID).
    pub theta_error_final: f64,
    /// Controller steps (sampled) or right-hand-side evaluations (continuous).
    pub controller_evaluations: u64,
    /// Plant right-hand-side evaluations by the integrator.
    pub rhs_evaluations: u64,
    /// Logged rows.
    pub rows: u64,
    /// Wall-clock time of the simulation loop, s.
    pub wall_time_s: f64,
    /// The region of validity of a catalogue δ_φ (normal form), if one was used.
    pub operating_region: Option<Vec<f64>>,
    /// Whether the true state stayed in that region (if not, the δ_φ of (23),
    /// and with it the Theorem 3 guarantee, was not valid along the whole run).
    pub operating_region_held: Option<bool>,
    /// When the true state first left that region, s.
    pub operating_region_left_at: Option<f64>,
    /// Every constant the scenario vouches for, checked along the run
    /// (`summary.json` writes it at the top level).
    #[serde(skip)]
    pub vouched: Vec<VouchedCheck>,
    /// Which theorem speaks of the run, whether it is covered, and only
    /// then whether its bound held (`summary.json` writes it at the top level).
    #[serde(skip)]
    pub guarantee: Guarantee,
}

impl RunReport for RunSummary {
    fn guarantee(&self) -> &Guarantee {
        &self.guarantee
    }

    fn vouched(&self) -> &[VouchedCheck] {
        &self.vouched
    }

    fn metrics(&self) -> &Metrics {
        &self.metrics
    }

    fn theta_error_final(&self) -> f64 {
        self.theta_error_final
    }
}

/// Runs the scenario, sending logged rows to `obs`; returns the summary.
/// On divergence the rows already recorded stay valid and an error is returned.
pub fn simulate(setup: &Setup, obs: &mut dyn Observer<Quantity>) -> Result<RunSummary, SimError> {
    simulate_report(setup, obs, None)?.completed()
}

/// Runs the scenario as [`simulate`] does, noting the simulated time in
/// `progress`; a run that stops early (divergence, integration failure)
/// still returns its summary up to that point, with the reason. Fails only
/// when the run cannot start (the controller's initial state).
pub fn simulate_report(
    setup: &Setup,
    obs: &mut dyn Observer<Quantity>,
    progress: Option<&Progress>,
) -> Result<Finished<RunSummary>, SimError> {
    let start = std::time::Instant::now();
    let run = Run::new(setup, progress)?;
    let plan = &setup.plan;
    Ok(crate::sim::run_loop(
        run,
        &plan.timing,
        &plan.horizon,
        obs,
        start,
    ))
}

/// The running controller, the plant, the reference buffer, and the logging
/// and metrics of the evaluation points.
pub(crate) struct Run<'a> {
    setup: &'a Setup,
    ctrl: Box<dyn Control>,
    plant: Plant,
    /// Order n.
    n: usize,
    /// Plant state length (n, or n + 1 with input dynamics).
    nz: usize,
    /// The initial plant state (`[x(0) | u(0)]` with input dynamics).
    x0: Vec<f64>,
    /// `[y_d, …, y_d^(n)]` (`y_d^(n+1)` too for backstepping) at the last evaluation.
    y_d: Vec<f64>,
    /// The last step's terms.
    terms: Terms,
    /// Controller evaluations so far.
    evals: u64,
    acc: MetricsAccumulator,
    /// V(0) (NaN without a guarantee).
    v0: f64,
    guarantee: bool,
    /// First-order: the envelope check in z² units (Theorem 1's statement).
    excess_scale: f64,
    e_buf: Vec<f64>,
    /// θ̂ as the law used it at the point being logged.
    theta_log: Vec<f64>,
    /// x_c as the law used it there (sampled: before the step's update).
    x_c_log: Vec<f64>,
    /// V at the point observed last.
    last_v: f64,
    region_left_at: Option<f64>,
    checks: vouch::Checks,
    progress: Option<&'a Progress>,
    /// Continuous mode (the loop knows ė_1 at its points).
    continuous: bool,
    /// Scratch for the plant state at an accepted step (continuous mode).
    xs_buf: Vec<f64>,
    /// The columns of the rows and the values of the row being logged.
    columns: Columns<Quantity>,
    row: Vec<f64>,
    /// Scratch of the φ_d table's reference.
    table_scratch: Vec<f64>,
    rows: u64,
}

impl<'a> Run<'a> {
    /// Builds the controller from the initial state (with input dynamics,
    /// `u(0)` extends the plant state).
    fn new(setup: &'a Setup, progress: Option<&'a Progress>) -> Result<Self, SimError> {
        let n = setup.plan.order();
        let h = &setup.plan.horizon;
        let mut x = setup.plan.plant.x0.clone();
        let mut y_d0 = vec![0.0; n + 1];
        setup.reference.eval(0.0, &mut y_d0);
        let ctrl = control::start(setup, &mut x, &y_d0)?;
        let p = ctrl.theta_hat().len();
        let backstepping = setup.is_backstepping();
        let mut run = Run {
            setup,
            plant: setup.plant.clone(),
            n,
            nz: setup.plant_state_len(),
            x0: x,
            y_d: vec![0.0; if backstepping { n + 2 } else { n + 1 }],
            terms: Terms {
                u: 0.0,
                alpha: 0.0,
                alpha_f: 0.0,
                alpha_s1: 0.0,
                alpha_s2: 0.0,
                xi: 0.0,
                h: 0.0,
                k_s1: 0.0,
                delta_phi: 0.0,
                status: Status::Ok,
                tau: vec![0.0; p],
                phi: vec![0.0; p],
                phi_ud: Vec::new(),
                varphi_u: Vec::new(),
                backstepping: None,
            },
            ctrl,
            evals: 0,
            acc: MetricsAccumulator::new(h.final_window_start(), h.settle_band),
            v0: f64::NAN,
            guarantee: setup.has_guarantee(),
            excess_scale: if setup.is_first_order() { 2.0 } else { 1.0 },
            e_buf: vec![0.0; n],
            theta_log: vec![0.0; p],
            x_c_log: Vec::new(),
            last_v: f64::NAN,
            region_left_at: None,
            checks: vouch::Checks::new(setup),
            progress,
            continuous: matches!(setup.plan.timing, Timing::Continuous(_)),
            xs_buf: Vec::new(),
            columns: columns(n, p, backstepping),
            row: Vec::new(),
            table_scratch: vec![0.0; n + 2],
            rows: 0,
        };
        if run.guarantee {
            run.reference(0.0);
            let x0 = run.x0.clone();
            let e0: Vec<f64> = (0..n).map(|i| x0[i] - y_d0[i]).collect();
            run.v0 = run.ctrl.lyapunov(setup, 0.0, &e0, &x0, &run.y_d);
        }
        Ok(run)
    }

    /// The input the plant receives: `u`, or `v` with input dynamics.
    fn drive(&self) -> f64 {
        self.terms.backstepping.map_or(self.terms.u, |b| b.v)
    }

    /// The true error at the true state `xs` (reference in `y_d`), the
    /// operating-region check, and V from the controller's current state.
    /// Also notes θ̂ for the row: call it before a step updates the state.
    fn observe_state(&mut self, t: f64, xs: &[f64]) -> f64 {
        for i in 0..self.n {
            self.e_buf[i] = xs[i] - self.y_d[i];
        }
        if let Some(m) = &self.setup.region {
            if self.region_left_at.is_none() && !xs.iter().zip(m).all(|(v, m)| v.abs() <= *m) {
                self.region_left_at = Some(t);
            }
        }
        self.theta_log.copy_from_slice(self.ctrl.theta_hat());
        self.x_c_log.clear();
        self.x_c_log.extend_from_slice(self.ctrl.x_c());
        if self.guarantee {
            self.ctrl
                .lyapunov(self.setup, t, &self.e_buf, xs, &self.y_d)
        } else {
            f64::NAN
        }
    }

    /// The part A envelope at `t` from V(0) (NaN without a guarantee).
    fn envelope_at(&self, t: f64) -> f64 {
        if self.guarantee {
            self.setup.envelope(self.v0, t)
        } else {
            f64::NAN
        }
    }

    /// Feeds the metrics and the vouched checks with the point observed
    /// last (V = `v`) and the terms of the step taken there; `e1_dot` is
    /// the error's rate where the loop knows it (continuous mode).
    fn measure(&mut self, t: f64, xs: &[f64], v: f64, e1_dot: Option<f64>) {
        let env = self.envelope_at(t);
        let th = &self.theta_log;
        // P1, checked by the core's box wherever θ̂ is projected.
        let in_box = self.ctrl.projection_box().is_none_or(|b| b.contains(th));
        let tm = &self.terms;
        self.acc.push(Point {
            t,
            e1: self.e_buf[0],
            e1_dot,
            u: tm.u,
            excess: self.excess_scale * (v - env),
            in_box,
            fault: !tm.is_ok(),
            saturated: matches!(tm.status, Status::Saturated),
        });
        self.checks.observe(
            self.setup,
            &vouch::At {
                t,
                xs,
                e: &self.e_buf,
                y_d: &self.y_d,
                theta_hat: th,
                x_c: &self.x_c_log,
                terms: tm,
            },
        );
        if let Some(p) = self.progress {
            p.set(t);
        }
    }

    /// Logs a row of the point observed last (V = `v`) and the terms of
    /// the step taken there; with `measure`, feeds the metrics too.
    #[allow(clippy::too_many_arguments)]
    fn record(
        &mut self,
        t: f64,
        xs: &[f64],
        y_meas: &[f64],
        v: f64,
        measure: bool,
        log: bool,
        obs: &mut dyn Observer<Quantity>,
    ) -> Result<(), SimError> {
        if measure {
            let e1_dot = self.continuous.then(|| self.e1_dot(t, xs));
            self.measure(t, xs, v, e1_dot);
        }
        if log {
            if obs.wants_rows() {
                let n = self.n;
                let view = RowView {
                    t,
                    y_d: &self.y_d,
                    x: &xs[..n],
                    y_meas: &y_meas[..n],
                    theta_hat: &self.theta_log,
                    terms: &self.terms,
                    v,
                    v_envelope: self.envelope_at(t),
                };
                view.fill(&self.columns, &mut self.row);
                let row = Row {
                    columns: &self.columns,
                    values: &self.row,
                };
                obs.record(&row).map_err(SimError::Output)?;
            }
            self.rows += 1;
        }
        Ok(())
    }

    /// `ė_1 = ẋ_1 − ẏ_d` at the true state `xs` under the input of the
    /// last evaluation (the reference in `y_d`).
    fn e1_dot(&mut self, t: f64, xs: &[f64]) -> f64 {
        let n = self.n;
        let x1_dot = if n >= 2 {
            xs[1]
        } else {
            // With input dynamics the plant's u is its state.
            let u = if self.nz > n { xs[n] } else { self.terms.u };
            self.plant.highest_derivative(t, &xs[..n], u)
        };
        x1_dot - self.y_d[1]
    }

    /// The continuous-time law at `(t, x)` with the state held, observed
    /// (V returned).
    fn evaluate_at(&mut self, t: f64, xs: &[f64]) -> f64 {
        Loop::reference(self, t);
        Loop::evaluate(self, t, xs);
        self.observe_state(t, xs)
    }
}

impl Loop for Run<'_> {
    type Quantity = Quantity;
    type Sensor = StateSensors;
    type Summary = RunSummary;

    fn plant_len(&self) -> usize {
        self.nz
    }

    fn controller_len(&self) -> usize {
        self.ctrl.cstate_len()
    }

    fn initial_plant(&self, x: &mut [f64]) {
        x.copy_from_slice(&self.x0);
    }

    fn initial_controller(&self, c: &mut [f64]) {
        self.ctrl.store(c);
    }

    fn reference(&mut self, t: f64) {
        self.setup.reference.eval(t, &mut self.y_d);
    }

    fn load(&mut self, c: &[f64]) {
        self.ctrl.load(c);
    }

    fn evaluate(&mut self, t: f64, x: &[f64]) {
        self.ctrl.evaluate(t, x, &self.y_d, &mut self.terms);
        self.evals += 1;
    }

    fn rates(&self, dc: &mut [f64]) {
        self.ctrl.cstate_dot(dc);
    }

    fn plant(&mut self, t: f64, x: &[f64], dx: &mut [f64]) {
        let w = self.drive();
        self.plant.state_derivative(t, x, w, dx);
    }

    fn clamp(&self, c: &mut [f64]) -> bool {
        let p = self.ctrl.theta_hat().len();
        match self.ctrl.projection_box().filter(|_| p > 0) {
            Some(theta_box) if !theta_box.contains(&c[..p]) => {
                theta_box.clamp_in_place(&mut c[..p]);
                true
            }
            _ => false,
        }
    }

    fn accepted(&mut self, t: f64, x: &[f64]) {
        let mut xs = std::mem::take(&mut self.xs_buf);
        xs.clear();
        xs.extend_from_slice(x);
        let v = self.observe_state(t, &xs);
        let e1_dot = self.e1_dot(t, &xs);
        self.measure(t, &xs, v, Some(e1_dot));
        self.xs_buf = xs;
    }

    fn log_point(
        &mut self,
        first: bool,
        t: f64,
        x: &[f64],
        obs: &mut dyn Observer<Quantity>,
    ) -> Result<(), SimError> {
        // The metrics saw t_j at the step that landed there (t = 0: here).
        let v = self.evaluate_at(t, x);
        self.record(t, x, x, v, first, true, obs)
    }

    fn fastest(&mut self, t: f64, z: &[f64]) -> Option<Box<FastTerm>> {
        // The plant's rate where the integrator stopped.
        let nz = self.nz;
        let mut dz = vec![0.0; nz];
        self.load(&z[nz..]);
        Loop::reference(self, t);
        Loop::evaluate(self, t, &z[..nz]);
        self.plant(t, &z[..nz], &mut dz);
        let plan = &self.setup.plan;
        let (pl, h) = (&plan.plant, &plan.horizon);
        let terms = super::budget::fast_terms(pl, &plan.reference, h.t_end, Some(&dz[..pl.order]));
        crate::sim::budget::suspicious_term(terms, h.log_interval()).map(Box::new)
    }

    fn sensor(&self, ts: f64) -> StateSensors {
        let Timing::Sampled(s) = &self.setup.plan.timing else {
            unreachable!("the sampled loop runs a sampled plan")
        };
        StateSensors::new(&s.sensor, self.n, ts)
    }

    fn table(&self) -> Option<(usize, usize)> {
        // Each table row is φ(x_d(t_k)) at exactly the t_k = k·T_s the loop uses.
        let table = match (&self.setup.controller, &self.setup.plan.timing) {
            (LoopController::Law(_), Timing::Sampled(s)) => s.phi_d == PhiDSource::Table,
            _ => false,
        };
        table.then(|| (self.setup.plan.num_params(), TABLE_BLOCK))
    }

    fn table_row(&mut self, t: f64, row: &mut [f64]) {
        let n = self.n;
        if let LoopController::Law(ctrl) = &self.setup.controller {
            self.setup
                .reference
                .eval(t, &mut self.table_scratch[..n + 1]);
            ctrl.desired_regressor(&self.table_scratch[..n + 1], row);
        }
    }

    fn before_step(&mut self, t: f64, x: &[f64]) {
        // V and θ̂ of the row come from the state the law uses, before its update.
        self.last_v = self.observe_state(t, x);
    }

    fn step(&mut self, t: f64, meas: &[f64], row: Option<&[f64]>, ts: f64) {
        self.ctrl.step(t, meas, &self.y_d, row, ts, &mut self.terms);
        self.evals += 1;
    }

    fn observe(
        &mut self,
        t: f64,
        x: &[f64],
        meas: &[f64],
        log: bool,
        obs: &mut dyn Observer<Quantity>,
    ) -> Result<(), SimError> {
        let v = self.last_v;
        self.record(t, x, meas, v, true, log, obs)
    }

    fn final_point(
        &mut self,
        t: f64,
        x: &[f64],
        obs: &mut dyn Observer<Quantity>,
    ) -> Result<(), SimError> {
        let v = self.evaluate_at(t, x);
        self.record(t, x, x, v, true, true, obs)
    }

    fn last_t(&self) -> Option<f64> {
        self.acc.last_t()
    }

    fn finish(self, rhs_evaluations: u64, start: std::time::Instant, ending: Ending) -> RunSummary {
        let th = self.ctrl.theta_hat().to_vec();
        let pl = &self.setup.plan.plant;
        let theta_error_final = if th.is_empty() {
            f64::NAN
        } else {
            (0..th.len())
                .map(|i| ((th[i] - pl.theta[i]) / (pl.theta_max[i] - pl.theta_min[i])).abs())
                .fold(0.0, f64::max)
        };
        let metrics = self.acc.finish();
        let vouched = self.checks.finish();
        let guarantee =
            guarantee::assess(self.setup, &metrics, &vouched, self.region_left_at, ending);
        RunSummary {
            metrics,
            theta_hat_final: th,
            theta_true: self.setup.plant.theta().to_vec(),
            theta_error_final,
            controller_evaluations: self.evals,
            rhs_evaluations,
            rows: self.rows,
            wall_time_s: start.elapsed().as_secs_f64(),
            operating_region: self.setup.region.clone(),
            operating_region_held: self
                .setup
                .region
                .as_ref()
                .map(|_| self.region_left_at.is_none()),
            operating_region_left_at: self.region_left_at,
            vouched,
            guarantee,
        }
    }
}

impl crate::kind::Designed for Setup {
    type Quantity = Quantity;
    type Summary = RunSummary;

    const KIND: crate::scenario::PlantKind = crate::scenario::PlantKind::NormalForm;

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
        Setup::theorem(self)
    }

    fn predicted_final_error(&self) -> f64 {
        if self.has_guarantee() {
            self.predicted_final_e1()
        } else {
            f64::NAN
        }
    }

    fn warnings(&self) -> Option<Vec<crate::sim::Warning>> {
        Some(super::advice::warnings(self))
    }

    fn simulate(
        &self,
        obs: &mut dyn Observer<Quantity>,
        progress: Option<&Progress>,
    ) -> Result<Finished<RunSummary>, SimError> {
        simulate_report(self, obs, progress)
    }
}
