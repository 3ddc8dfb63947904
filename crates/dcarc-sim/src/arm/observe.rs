//! What a manipulator run reports: logged rows, their columns, observers and
//! an in-memory recording — the pattern of [`crate::sim::observe`] (the
//! columns of a row are defined once, by [`ArmQuantity`]: name, order,
//! value), with per-joint columns.
//!
//! Column names count joints from 1 and name parameters as the model does:
//! `q1`, `q_d1`, `e1`, `s1`, `tau1`, `tau_s2_3` (a term whose name ends in
//! a digit gets `_` before the joint), `theta_hat[link2.m]`.

use dcarc::arm::DArmOutput;

/// One logged row of a manipulator run.
#[derive(Debug)]
pub struct ArmRow<'a> {
    /// Time t, s.
    pub t: f64,
    /// True joint positions q.
    pub q: &'a [f64],
    /// True joint velocities q̇.
    pub dq: &'a [f64],
    /// Reference q_d.
    pub q_d: &'a [f64],
    /// Reference velocity q̇_d.
    pub dq_d: &'a [f64],
    /// Reference acceleration q̈_d.
    pub ddq_d: &'a [f64],
    /// What the controller measured (q).
    pub q_meas: &'a [f64],
    /// What the controller measured (q̇).
    pub dq_meas: &'a [f64],
    /// The true sliding variable `s = ė + Λe`.
    pub s: &'a [f64],
    /// θ̂ the law used.
    pub theta_hat: &'a [f64],
    /// The law's output (τ and every term).
    pub out: &'a DArmOutput<f64>,
    /// V_s (R-A) or W (R-C) from the true state; NaN without a theorem.
    pub v: f64,
    /// Its envelope (at the running k̄_M).
    pub v_envelope: f64,
    /// The running maximum `k̄_M(t) = max_{τ≤t} λ_max(M(q(τ)))`.
    pub k_bar_m: f64,
    /// `‖Ỹ_Lθ‖` over the right side of (R8) here (NaN where not checked).
    pub zeta_ratio: f64,
    /// Parameter names (for the θ̂ columns).
    pub param_names: &'a [String],
}

/// Receives logged rows.
pub trait ArmObserver {
    /// Called once per logged row, in time order.
    fn record(&mut self, row: &ArmRow<'_>) -> Result<(), String>;
}

/// Discards everything.
#[derive(Debug, Default)]
pub struct NullArmObserver;

impl ArmObserver for NullArmObserver {
    fn record(&mut self, _row: &ArmRow<'_>) -> Result<(), String> {
        Ok(())
    }
}

/// One quantity of a logged row (a column of trajectory.csv).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum ArmQuantity {
    /// Time t.
    T,
    /// q_i (true).
    Q(usize),
    /// q_d,i.
    QD(usize),
    /// q̇_i (true).
    DQ(usize),
    /// q̇_d,i.
    DQD(usize),
    /// e_i = q_i − q_d,i (true).
    E(usize),
    /// s_i = ė_i + Λ_i e_i (true).
    S(usize),
    /// Measured q_i.
    QMeas(usize),
    /// Measured q̇_i.
    DQMeas(usize),
    /// Applied τ_i.
    Tau(usize),
    /// The model term of τ_i (Yθ̂, Y_dθ̂, …).
    TauModel(usize),
    /// −(K_s s)_i.
    TauKs(usize),
    /// −k_n(e) s_i.
    TauKn(usize),
    /// τ_s2,i of (R6).
    TauS2(usize),
    /// −(K_p e + K_d ė)_i (PD), −(K_p e)_i (DCAL).
    TauPd(usize),
    /// −k_a ‖e‖² s_i (DCAL).
    TauDcal(usize),
    /// The robust gain h_i.
    H(usize),
    /// θ̂_j.
    ThetaHat(usize),
    /// k_n(e) of (R9).
    KN,
    /// V_s or W.
    V,
    /// Its envelope.
    VEnvelope,
    /// k̄_M(t).
    KBarM,
    /// The (R8) ratio.
    ZetaRatio,
    /// 0 ok, 1 saturated, 2 fault (the CSV writes the word).
    Status,
}

impl ArmQuantity {
    /// The columns of a run with `n` joints and `p` parameters, in the
    /// order of trajectory.csv.
    pub fn columns(n: usize, p: usize) -> Vec<ArmQuantity> {
        use ArmQuantity::*;
        let mut c = vec![T];
        for f in [
            Q, QD, DQ, DQD, E, S, QMeas, DQMeas, Tau, TauModel, TauKs, TauKn, TauS2, TauPd,
            TauDcal, H,
        ] {
            c.extend((0..n).map(f));
        }
        c.extend((0..p).map(ThetaHat));
        c.extend([KN, V, VEnvelope, KBarM, ZetaRatio, Status]);
        c
    }

    /// The column name (joints from 1; θ̂ by parameter name).
    pub fn name(self, param_names: &[String]) -> String {
        use ArmQuantity::*;
        let joint = |base: &str, i: usize| {
            if base.ends_with(|c: char| c.is_ascii_digit()) {
                format!("{base}_{}", i + 1)
            } else {
                format!("{base}{}", i + 1)
            }
        };
        match self {
            T => "t".into(),
            Q(i) => joint("q", i),
            QD(i) => joint("q_d", i),
            DQ(i) => joint("dq", i),
            DQD(i) => joint("dq_d", i),
            E(i) => joint("e", i),
            S(i) => joint("s", i),
            QMeas(i) => joint("q_meas", i),
            DQMeas(i) => joint("dq_meas", i),
            Tau(i) => joint("tau", i),
            TauModel(i) => joint("tau_model", i),
            TauKs(i) => joint("tau_ks", i),
            TauKn(i) => joint("tau_kn", i),
            TauS2(i) => joint("tau_s2", i),
            TauPd(i) => joint("tau_pd", i),
            TauDcal(i) => joint("tau_dcal", i),
            H(i) => joint("h", i),
            ThetaHat(j) => format!(
                "theta_hat[{}]",
                param_names.get(j).map_or("?", String::as_str)
            ),
            KN => "k_n".into(),
            V => "v".into(),
            VEnvelope => "v_envelope".into(),
            KBarM => "k_bar_m".into(),
            ZetaRatio => "zeta_ratio".into(),
            Status => "status".into(),
        }
    }
}

impl ArmRow<'_> {
    /// The columns this row has.
    pub fn columns(&self) -> Vec<ArmQuantity> {
        ArmQuantity::columns(self.q.len(), self.theta_hat.len())
    }

    /// The value of `q` in this row (NaN for an index out of range).
    pub fn value(&self, q: ArmQuantity) -> f64 {
        use ArmQuantity::*;
        let at = |v: &[f64], i: usize| v.get(i).copied().unwrap_or(f64::NAN);
        let o = self.out;
        match q {
            T => self.t,
            Q(i) => at(self.q, i),
            QD(i) => at(self.q_d, i),
            DQ(i) => at(self.dq, i),
            DQD(i) => at(self.dq_d, i),
            E(i) => at(self.q, i) - at(self.q_d, i),
            S(i) => at(self.s, i),
            QMeas(i) => at(self.q_meas, i),
            DQMeas(i) => at(self.dq_meas, i),
            Tau(i) => at(o.tau.as_slice(), i),
            TauModel(i) => at(o.tau_model.as_slice(), i),
            TauKs(i) => at(o.tau_ks.as_slice(), i),
            TauKn(i) => at(o.tau_kn.as_slice(), i),
            TauS2(i) => at(o.tau_s2.as_slice(), i),
            TauPd(i) => at(o.tau_pd.as_slice(), i),
            TauDcal(i) => at(o.tau_dcal.as_slice(), i),
            H(i) => at(o.h.as_slice(), i),
            ThetaHat(j) => at(self.theta_hat, j),
            KN => o.k_n,
            V => self.v,
            VEnvelope => self.v_envelope,
            KBarM => self.k_bar_m,
            ZetaRatio => self.zeta_ratio,
            Status => match o.status {
                dcarc::Status::Ok => 0.0,
                dcarc::Status::Saturated => 1.0,
                _ => 2.0,
            },
        }
    }
}

/// An in-memory recording of a manipulator run: one column per quantity.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ArmRecording {
    columns: Vec<ArmQuantity>,
    names: Vec<String>,
    data: Vec<Vec<f64>>,
}

impl ArmRecording {
    /// The quantities recorded, in column order.
    pub fn columns(&self) -> &[ArmQuantity] {
        &self.columns
    }

    /// The column names, in order.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.data.first().map_or(0, Vec::len)
    }

    /// `true` before the first row.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The column of `q` (empty if not recorded).
    pub fn column(&self, q: ArmQuantity) -> &[f64] {
        self.columns
            .iter()
            .position(|&c| c == q)
            .map_or(&[], |i| &self.data[i])
    }

    /// The column called `name`, if recorded.
    pub fn by_name(&self, name: &str) -> Option<&[f64]> {
        let i = self.names.iter().position(|n| n == name)?;
        Some(&self.data[i])
    }

    /// Time.
    pub fn t(&self) -> &[f64] {
        self.column(ArmQuantity::T)
    }
}

impl ArmObserver for ArmRecording {
    fn record(&mut self, r: &ArmRow<'_>) -> Result<(), String> {
        if self.columns.is_empty() {
            self.columns = r.columns();
            self.names = self.columns.iter().map(|q| q.name(r.param_names)).collect();
            self.data = vec![Vec::new(); self.columns.len()];
        }
        for (q, col) in self.columns.iter().zip(&mut self.data) {
            col.push(r.value(*q));
        }
        Ok(())
    }
}

/// Keeps every `stride`-th row in an [`ArmRecording`] (plots of long runs).
#[derive(Debug, Clone, Default)]
pub struct ArmDecimated {
    /// The rows kept.
    pub rec: ArmRecording,
    stride: u64,
    seen: u64,
    /// Rows with `t` in this window are all kept.
    window: Option<(f64, f64)>,
}

impl ArmDecimated {
    /// Keeps about `max_rows` of the `rows` a run will log.
    pub fn new(rows: u64, max_rows: u64) -> Self {
        Self {
            rec: ArmRecording::default(),
            stride: (rows / max_rows.max(1)).max(1),
            seen: 0,
            window: None,
        }
    }

    /// Also keeps every row with `window.0 <= t <= window.1` (a zoom on the
    /// steady state, where thinning would hide the per-sample torque noise).
    pub fn keep_window(mut self, window: (f64, f64)) -> Self {
        self.window = Some(window);
        self
    }
}

impl ArmObserver for ArmDecimated {
    fn record(&mut self, r: &ArmRow<'_>) -> Result<(), String> {
        let keep = self.seen.is_multiple_of(self.stride)
            || self.window.is_some_and(|(a, b)| r.t >= a && r.t <= b);
        self.seen += 1;
        if keep {
            self.rec.record(r)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn column_names_count_joints_from_one() {
        let names = vec!["link1.m".to_string(), "link2.m".to_string()];
        let n: Vec<String> = ArmQuantity::columns(3, 2)
            .into_iter()
            .map(|q| q.name(&names))
            .collect();
        for want in [
            "t",
            "q1",
            "q_d3",
            "e2",
            "s1",
            "tau3",
            "tau_s2_3",
            "tau_model1",
            "theta_hat[link2.m]",
            "k_bar_m",
            "status",
        ] {
            assert!(n.iter().any(|x| x == want), "{want} not in {n:?}");
        }
        // Unique names.
        let mut u = n.clone();
        u.sort();
        u.dedup();
        assert_eq!(u.len(), n.len());
    }
}
