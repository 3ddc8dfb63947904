//! What a manipulator run reports: the columns of its rows ([`ArmQuantity`]:
//! name, order, value, defined once), per joint; the generic rows, observers
//! and recordings of [`crate::sim::observe`] carry them.
//!
//! Column names count joints from 1 and name parameters as the model does:
//! `q1`, `q_d1`, `e1`, `s1`, `tau1`, `tau_s2_3` (a term whose name ends in
//! a digit gets `_` before the joint), `theta_hat[link2.m]`.

use crate::sim::{status_code, Columns};
use dcarc::arm::DArmOutput;

/// The state of one logged point of a manipulator run, from which the run
/// fills its row.
#[derive(Debug)]
pub(crate) struct ArmRowView<'a> {
    /// Time t, s.
    pub(crate) t: f64,
    /// True joint positions q.
    pub(crate) q: &'a [f64],
    /// True joint velocities q̇.
    pub(crate) dq: &'a [f64],
    /// Reference q_d.
    pub(crate) q_d: &'a [f64],
    /// Reference velocity q̇_d.
    pub(crate) dq_d: &'a [f64],
    /// What the controller measured (q).
    pub(crate) q_meas: &'a [f64],
    /// What the controller measured (q̇).
    pub(crate) dq_meas: &'a [f64],
    /// The true sliding variable `s = ė + Λe`.
    pub(crate) s: &'a [f64],
    /// θ̂ the law used.
    pub(crate) theta_hat: &'a [f64],
    /// The law's output (τ and every term).
    pub(crate) out: &'a DArmOutput<f64>,
    /// V_s (R-A) or W (R-C) from the true state; NaN without a theorem.
    pub(crate) v: f64,
    /// Its envelope (at the running k̄_M).
    pub(crate) v_envelope: f64,
    /// The running maximum `k̄_M(t) = max_{τ≤t} λ_max(M(q(τ)))`.
    pub(crate) k_bar_m: f64,
    /// `‖Ỹ_Lθ‖` over the right side of (R8) here (NaN where not checked).
    pub(crate) zeta_ratio: f64,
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

impl crate::sim::Quantity for ArmQuantity {
    fn is_status(self) -> bool {
        self == ArmQuantity::Status
    }
}

/// The columns of a manipulator run with `n` joints and the parameters
/// `param_names`, named.
pub fn columns(n: usize, param_names: &[String]) -> Columns<ArmQuantity> {
    let q = ArmQuantity::columns(n, param_names.len());
    let names = q.iter().map(|c| c.name(param_names)).collect();
    Columns::new(q, names)
}

impl ArmRowView<'_> {
    /// Writes the value of every column into `values`.
    pub(crate) fn fill(&self, columns: &Columns<ArmQuantity>, values: &mut Vec<f64>) {
        values.clear();
        values.extend(columns.quantities().iter().map(|&q| self.value(q)));
    }

    /// The value of `q` in this row (NaN for an index out of range).
    pub(crate) fn value(&self, q: ArmQuantity) -> f64 {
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
            Status => status_code(o.status),
        }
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
