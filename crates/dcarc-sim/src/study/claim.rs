//! The paper's four claims: criteria fixed in the study file, verdicts computed from
//! the numbers (docs/theory.md §7).

use super::{summarize, summary_mean, ClaimKind, JobResult, Metric, Study, Timings};
use serde::Serialize;

/// PASS, FAIL or MIXED with the evidence.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Verdict {
    /// The claim.
    pub claim: ClaimKind,
    /// What the claim says.
    pub statement: String,
    /// The criterion applied to the numbers.
    pub criterion: String,
    /// The outcome.
    pub verdict: Outcome,
    /// Lines of evidence with the numbers.
    pub evidence: Vec<String>,
}

/// A claim's outcome.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "UPPERCASE")]
#[non_exhaustive]
pub enum Outcome {
    /// The criterion holds everywhere it is evaluated.
    Pass,
    /// It holds nowhere.
    Fail,
    /// It holds somewhere, or the numbers do not separate.
    Mixed,
}

impl Outcome {
    /// `PASS`, `FAIL` or `MIXED`.
    pub fn as_str(self) -> &'static str {
        match self {
            Outcome::Pass => "PASS",
            Outcome::Fail => "FAIL",
            Outcome::Mixed => "MIXED",
        }
    }
}

impl std::fmt::Display for Outcome {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Evaluates the study's claim from its results and timing.
pub fn evaluate_claim(study: &Study, results: &[JobResult], timing: &Timings) -> Option<Verdict> {
    let claim = study.spec.claim.as_ref()?;
    let dc = claim.dcarc.clone().unwrap_or_else(|| "DCARC".into());
    let arc = claim.arc.clone().unwrap_or_else(|| "ARC".into());
    let summary = summarize(results);
    let conds: Vec<String> = study
        .spec
        .conditions
        .iter()
        .map(|c| c.name.clone())
        .collect();
    let tri = |good: usize, total: usize| {
        if total > 0 && good == total {
            Outcome::Pass
        } else if good == 0 {
            Outcome::Fail
        } else {
            Outcome::Mixed
        }
    };
    let v = match claim.kind {
        ClaimKind::Computation => {
            let get = |name: &str| {
                timing
                    .iter()
                    .find(|t| t.controller == name)
                    .map(|t| (t.ns_per_step_median, t.ns_per_step_q1, t.ns_per_step_q3))
            };
            let mut evidence = Vec::new();
            for t in timing {
                evidence.push(format!(
                    "{}: median {:.1} ns/step (quartiles {:.1} – {:.1})",
                    t.controller, t.ns_per_step_median, t.ns_per_step_q1, t.ns_per_step_q3
                ));
            }
            let verdict = match (get(&dc), get(&arc)) {
                (Some(d), Some(a)) => {
                    let ratio = d.0 / a.0;
                    evidence.push(format!("ratio {dc}/{arc} = {ratio:.3}"));
                    // Inter-quartile ranges apart: a clear verdict; overlapping: MIXED.
                    if d.2 < a.1 {
                        Outcome::Pass
                    } else if d.1 > a.2 {
                        Outcome::Fail
                    } else {
                        Outcome::Mixed
                    }
                }
                _ => Outcome::Mixed,
            };
            Verdict {
                claim: claim.kind,
                statement: "(1) φ_d can be computed off-line, so DCARC needs less on-line computation per step than ARC".into(),
                criterion: format!("PASS if the inter-quartile range of {dc}'s per-step time (tabulated φ_d) lies below {arc}'s (φ(x) on-line), FAIL if above, MIXED if they overlap"),
                verdict,
                evidence,
            }
        }
        ClaimKind::Separation => {
            let mut good = 0;
            let mut evidence = Vec::new();
            for k in &conds {
                let e = summary_mean(&summary, &dc, k, Metric::MaxEFinal);
                let b = summary_mean(&summary, &dc, k, Metric::PredictedFinalE1);
                let held = e <= b;
                good += held as usize;
                evidence.push(format!(
                    "{dc} under {k}: final max |e| = {e:.3e} vs predicted {b:.3e} ({})",
                    if held { "within" } else { "EXCEEDED" }
                ));
                let ea = summary_mean(&summary, &arc, k, Metric::MaxEFinal);
                if ea.is_finite() {
                    let ba = summary_mean(&summary, &arc, k, Metric::PredictedFinalE1);
                    evidence.push(format!(
                        "{arc} under {k}: final max |e| = {ea:.3e} vs predicted {ba:.3e}"
                    ));
                }
            }
            Verdict {
                claim: claim.kind,
                statement: "(2) the robust law and the adaptation barely interact: the final accuracy follows the predicted bound whatever Γ, including Γ = 0".into(),
                criterion: format!("PASS if {dc}'s mean final-window max |e| is within its predicted bound in every condition (every Γ), FAIL if in none, MIXED otherwise"),
                verdict: tri(good, conds.len()),
                evidence,
            }
        }
        ClaimKind::Noise => {
            let mut good = 0;
            let mut evidence = Vec::new();
            for k in &conds {
                let d = summary_mean(&summary, &dc, k, Metric::RmsEFinal);
                let a = summary_mean(&summary, &arc, k, Metric::RmsEFinal);
                let ratio = d / a;
                good += (ratio < 1.0) as usize;
                evidence.push(format!(
                    "{k}: steady-state RMS |e| {dc} = {d:.3e}, {arc} = {a:.3e}, ratio = {ratio:.3}"
                ));
            }
            Verdict {
                claim: claim.kind,
                statement: "(3) measurement noise hurts DCARC less than ARC, because φ_d sees no noise".into(),
                criterion: format!("PASS if {dc}'s mean steady-state RMS error is below {arc}'s at every noise level, FAIL if at none, MIXED otherwise"),
                verdict: tri(good, conds.len()),
                evidence,
            }
        }
        ClaimKind::FastAdaptation => {
            let tol = claim.tolerance.unwrap_or(f64::INFINITY);
            let tolerated = |c: &str| -> Vec<usize> {
                (0..conds.len())
                    .filter(|&i| {
                        let group: Vec<&JobResult> = results
                            .iter()
                            .filter(|r| r.controller == c && r.condition == conds[i])
                            .collect();
                        !group.is_empty()
                            && group.iter().all(|r| r.completed() && r.max_e_final <= tol)
                    })
                    .collect()
            };
            let best_settle = |c: &str, ok: &[usize]| {
                ok.iter()
                    .map(|&i| summary_mean(&summary, c, &conds[i], Metric::SettlingTime))
                    .fold(f64::INFINITY, f64::min)
            };
            let mut evidence = Vec::new();
            for ctl in &study.spec.controllers {
                let ok = tolerated(&ctl.name);
                let names: Vec<&str> = ok.iter().map(|&i| conds[i].as_str()).collect();
                evidence.push(format!(
                    "{}: tolerates {}/{} conditions [{}]; fastest settling there {:.3} s",
                    ctl.name,
                    ok.len(),
                    conds.len(),
                    names.join(", "),
                    best_settle(&ctl.name, &ok)
                ));
            }
            let (od, oa) = (tolerated(&dc), tolerated(&arc));
            let superset = oa.iter().all(|i| od.contains(i));
            let (sd, sa) = (best_settle(&dc, &od), best_settle(&arc, &oa));
            let verdict = if superset && od.len() > oa.len() && sd <= sa {
                Outcome::Pass
            } else if od.len() < oa.len() || (superset && od.len() == oa.len() && sd > sa) {
                Outcome::Fail
            } else {
                Outcome::Mixed
            };
            Verdict {
                claim: claim.kind,
                statement: "(4) hence a faster adaptation rate can be used with DCARC: faster transients and better tracking".into(),
                criterion: format!("a run is tolerated if every repetition completes with final max |e| <= {tol:e}; PASS if {dc} tolerates every Γ multiplier {arc} does and more, settling at least as fast; FAIL if it tolerates fewer; MIXED otherwise"),
                verdict,
                evidence,
            }
        }
    };
    Some(v)
}
