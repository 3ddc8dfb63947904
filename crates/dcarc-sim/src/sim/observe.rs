//! What a run reports: the terms of a step, logged rows and their observers.

use crate::plan::Horizon;
use dcarc::Status;
use serde::Serialize;

/// The terms of one controller step, whatever the controller.
#[derive(Debug, Clone, PartialEq)]
pub struct Terms {
    /// Applied input u.
    pub u: f64,
    /// Unsaturated law output.
    pub alpha: f64,
    /// Model compensation α_f / u_f (PID: 0).
    pub alpha_f: f64,
    /// Linear feedback α_s1 / u_s1 (PID: P + I + D).
    pub alpha_s1: f64,
    /// Nonlinear robust feedback α_s2 / u_s2 (PID: 0).
    pub alpha_s2: f64,
    /// ξ as the controller computed it (PID: −e).
    pub xi: f64,
    /// Robust gain h.
    pub h: f64,
    /// Effective k_s1.
    pub k_s1: f64,
    /// δ_φ used.
    pub delta_phi: f64,
    /// Step outcome.
    pub status: Status,
    /// Adaptation function τ (empty for PID).
    pub tau: Vec<f64>,
    /// Backstepping (§5) only: `v` and its terms, `z_u`. Then `u` is the
    /// plant's input state and `alpha`, `alpha_f`, `alpha_s1`, `alpha_s2`
    /// are the α layer's (the desired u).
    pub backstepping: Option<BacksteppingTerms>,
}

/// The input-layer terms of the backstepping law (46).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BacksteppingTerms {
    /// The new input v (what the plant receives).
    pub v: f64,
    /// `v_f = ∂α_f/∂t − φ_udᵀθ̂`.
    pub v_f: f64,
    /// `v_s1` of (46).
    pub v_s1: f64,
    /// `v_s2` of (52).
    pub v_s2: f64,
    /// `v_s3` of (54) (sampled: of the clamped update).
    pub v_s3: f64,
    /// `z_u = u − α`.
    pub z_u: f64,
}

impl Terms {
    /// `true` unless the step faulted.
    pub fn is_ok(&self) -> bool {
        !matches!(self.status, Status::Fault(_))
    }
}

/// One logged row of a run.
#[derive(Debug)]
pub struct Row<'a> {
    /// Time t.
    pub t: f64,
    /// `[y_d, ẏ_d, …, y_d^(n)]`.
    pub y_d: &'a [f64],
    /// True plant state x(t).
    pub x: &'a [f64],
    /// What the controller measured (equals `x` in continuous mode).
    pub y_meas: &'a [f64],
    /// θ̂ used at this step (empty for PID).
    pub theta_hat: &'a [f64],
    /// The controller's output (u and every term).
    pub terms: &'a Terms,
    /// Lyapunov function value `V(t)` (½z² for n = 1) from the true state; NaN without a guarantee.
    pub v: f64,
    /// Its Theorem 1–3 envelope.
    pub v_envelope: f64,
}

/// Receives logged rows (an in-memory recording, a CSV stream, …).
pub trait Observer {
    /// Called once per logged row, in time order.
    fn record(&mut self, row: &Row<'_>) -> Result<(), String>;
}

/// Discards everything (metrics only).
#[derive(Debug, Default)]
pub struct NullObserver;

impl Observer for NullObserver {
    fn record(&mut self, _row: &Row<'_>) -> Result<(), String> {
        Ok(())
    }
}

/// An in-memory recording, one vector per column.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Recording {
    /// Time.
    pub t: Vec<f64>,
    /// Reference y_d.
    pub y_d: Vec<f64>,
    /// Output y = x_1.
    pub y: Vec<f64>,
    /// Tracking error e_1 = x_1 − y_d (true).
    pub e: Vec<f64>,
    /// Applied input u.
    pub u: Vec<f64>,
    /// α_f (u_f).
    pub alpha_f: Vec<f64>,
    /// α_s1 (u_s1).
    pub alpha_s1: Vec<f64>,
    /// α_s2 (u_s2).
    pub alpha_s2: Vec<f64>,
    /// ξ as the controller computed it.
    pub xi: Vec<f64>,
    /// Robust gain h.
    pub h: Vec<f64>,
    /// Effective k_s1.
    pub k_s1: Vec<f64>,
    /// θ̂, one vector per parameter.
    pub theta_hat: Vec<Vec<f64>>,
    /// Lyapunov function V.
    pub v: Vec<f64>,
    /// Its envelope.
    pub v_envelope: Vec<f64>,
    /// Backstepping: the new input v (empty otherwise).
    pub v_in: Vec<f64>,
    /// Backstepping: v_f.
    pub v_f: Vec<f64>,
    /// Backstepping: v_s1.
    pub v_s1: Vec<f64>,
    /// Backstepping: v_s2.
    pub v_s2: Vec<f64>,
    /// Backstepping: v_s3.
    pub v_s3: Vec<f64>,
    /// Backstepping: z_u = u − α.
    pub z_u: Vec<f64>,
}

impl Observer for Recording {
    fn record(&mut self, r: &Row<'_>) -> Result<(), String> {
        self.t.push(r.t);
        self.y_d.push(r.y_d[0]);
        self.y.push(r.x[0]);
        self.e.push(r.x[0] - r.y_d[0]);
        self.u.push(r.terms.u);
        self.alpha_f.push(r.terms.alpha_f);
        self.alpha_s1.push(r.terms.alpha_s1);
        self.alpha_s2.push(r.terms.alpha_s2);
        self.xi.push(r.terms.xi);
        self.h.push(r.terms.h);
        self.k_s1.push(r.terms.k_s1);
        if self.theta_hat.is_empty() {
            self.theta_hat = vec![Vec::new(); r.theta_hat.len()];
        }
        for (col, &v) in self.theta_hat.iter_mut().zip(r.theta_hat) {
            col.push(v);
        }
        self.v.push(r.v);
        self.v_envelope.push(r.v_envelope);
        if let Some(b) = &r.terms.backstepping {
            self.v_in.push(b.v);
            self.v_f.push(b.v_f);
            self.v_s1.push(b.v_s1);
            self.v_s2.push(b.v_s2);
            self.v_s3.push(b.v_s3);
            self.z_u.push(b.z_u);
        }
        Ok(())
    }
}

/// Keeps every `stride`-th logged row in a [`Recording`] (for plots of long
/// runs, whose full data goes to a stream).
#[derive(Debug, Clone, Default)]
pub struct Decimated {
    /// The rows kept.
    pub rec: Recording,
    stride: u64,
    seen: u64,
}

impl Decimated {
    /// Keeps about `max_rows` of the rows a run over `horizon` will log.
    pub fn for_horizon(horizon: &Horizon, max_rows: u64) -> Self {
        let rows = horizon.rows();
        Self {
            rec: Recording::default(),
            stride: (rows / max_rows.max(1)).max(1),
            seen: 0,
        }
    }
}

impl Observer for Decimated {
    fn record(&mut self, r: &Row<'_>) -> Result<(), String> {
        let keep = self.seen.is_multiple_of(self.stride);
        self.seen += 1;
        if keep {
            self.rec.record(r)?;
        }
        Ok(())
    }
}
