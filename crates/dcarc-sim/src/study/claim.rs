//! The paper's four claims: criteria fixed in the study file, verdicts computed from
//! the numbers (docs/theory.md §7).

use super::{summarize, summary_mean, ClaimKind, JobResult, Metric, SettleAt, Study, Timings};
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
    // A condition counts for a claim only if every repetition of the compared laws ran to
    // the end: the means skip a diverged run, which must not pass unseen.
    let all_done = |c: &str, k: &str| {
        let g: Vec<&JobResult> = results
            .iter()
            .filter(|r| r.controller == c && r.condition == k)
            .collect();
        !g.is_empty() && g.iter().all(|r| r.completed())
    };
    // The error the criteria name: |e| for one axis, ‖e‖ over the joints of an arm.
    let en = if study.manipulator() {
        "‖e‖"
    } else {
        "|e|"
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
                let done = all_done(&dc, k);
                let held = done && e <= b;
                good += held as usize;
                evidence.push(format!(
                    "{dc} under {k}: final max {en} = {e:.3e} vs predicted {b:.3e} ({})",
                    if !done {
                        "NOT COUNTED: a repetition did not complete"
                    } else if held {
                        "within"
                    } else {
                        "EXCEEDED"
                    }
                ));
                // For information: the worst repetition against its own bound.
                let worst = results
                    .iter()
                    .filter(|r| r.controller == dc && r.condition == *k && r.completed())
                    .map(|r| (r.max_e_final / r.predicted_final_e1, r.seed))
                    .fold((f64::NEG_INFINITY, 0), |a, b| if b.0 > a.0 { b } else { a });
                if worst.0.is_finite() && study.spec.seeds > 1 {
                    evidence.push(format!(
                        "  worst repetition (seed {}): {:.3}× its bound",
                        worst.1, worst.0
                    ));
                }
                let ea = summary_mean(&summary, &arc, k, Metric::MaxEFinal);
                if ea.is_finite() {
                    let ba = summary_mean(&summary, &arc, k, Metric::PredictedFinalE1);
                    evidence.push(format!(
                        "{arc} under {k}: final max {en} = {ea:.3e} vs predicted {ba:.3e}"
                    ));
                }
            }
            Verdict {
                claim: claim.kind,
                statement: "(2) the robust law and the adaptation barely interact: the final accuracy follows the predicted bound whatever Γ, including Γ = 0".into(),
                criterion: format!("PASS if {dc}'s mean final-window max {en} is within its predicted bound in every condition (every Γ, every repetition completed), FAIL if in none, MIXED otherwise"),
                verdict: tri(good, conds.len()),
                evidence,
            }
        }
        ClaimKind::Noise => {
            let metrics = claim
                .metrics
                .clone()
                .unwrap_or_else(|| vec![Metric::RmsEFinal]);
            let mut good = 0;
            let mut evidence = Vec::new();
            for k in &conds {
                let mut all = all_done(&dc, k) && all_done(&arc, k);
                let mut parts = Vec::new();
                if !all {
                    parts.push("NOT COUNTED: a repetition did not complete".to_string());
                }
                for &m in &metrics {
                    let d = summary_mean(&summary, &dc, k, m);
                    let a = summary_mean(&summary, &arc, k, m);
                    let ratio = d / a;
                    all &= ratio < 1.0;
                    parts.push(format!(
                        "{} {dc} = {d:.3e}, {arc} = {a:.3e}, ratio = {ratio:.3}",
                        m.name()
                    ));
                }
                good += all as usize;
                evidence.push(format!("{k}: {}", parts.join("; ")));
            }
            let names: Vec<&str> = metrics.iter().map(|m| m.name()).collect();
            Verdict {
                claim: claim.kind,
                statement: "(3) measurement noise hurts DCARC less than ARC, because φ_d (Y_d) sees no noise".into(),
                criterion: format!(
                    "PASS if {dc}'s mean {} {} below {arc}'s at every condition (every repetition of both completed), FAIL if at none, MIXED otherwise",
                    names.join(" and "),
                    if names.len() > 1 { "are all" } else { "is" }
                ),
                verdict: tri(good, conds.len()),
                evidence,
            }
        }
        ClaimKind::FastAdaptation => {
            let tol = claim.tolerance.unwrap_or(f64::INFINITY);
            let settling = claim.settling.unwrap_or(Metric::SettlingTime);
            let ok_run = |r: &JobResult| tolerated_run(claim, r);
            let tolerated = |c: &str| tolerated(study, results, c);
            let settle = |c: &str, ok: &[usize]| match claim.settle_at {
                SettleAt::Fastest => ok
                    .iter()
                    .map(|&i| summary_mean(&summary, c, &conds[i], settling))
                    .fold(f64::INFINITY, f64::min),
                SettleAt::Largest => ok.last().map_or(f64::INFINITY, |&i| {
                    summary_mean(&summary, c, &conds[i], settling)
                }),
            };
            let where_ = match claim.settle_at {
                SettleAt::Fastest => "fastest settling there",
                SettleAt::Largest => "settling at the largest",
            };
            let mut evidence = Vec::new();
            for ctl in &study.spec.controllers {
                let ok = tolerated(&ctl.name);
                let names: Vec<&str> = ok.iter().map(|&i| conds[i].as_str()).collect();
                evidence.push(format!(
                    "{}: tolerates {}/{} conditions [{}]; {where_} ({}) {}",
                    ctl.name,
                    ok.len(),
                    conds.len(),
                    names.join(", "),
                    settling.name(),
                    if ok.is_empty() {
                        "none".to_string()
                    } else {
                        format!("{:.3} s", settle(&ctl.name, &ok))
                    }
                ));
                // For information (not the verdict): what the error and torque rules alone admit.
                if claim.edge_rate_max.is_some() {
                    let mut relaxed = claim.clone();
                    relaxed.edge_rate_max = None;
                    let ok2: Vec<&str> = conds
                        .iter()
                        .filter(|k| {
                            let g: Vec<&JobResult> = results
                                .iter()
                                .filter(|r| r.controller == ctl.name && r.condition == **k)
                                .collect();
                            !g.is_empty() && g.iter().all(|r| tolerated_run(&relaxed, r))
                        })
                        .map(String::as_str)
                        .collect();
                    evidence.push(format!(
                        "  {} without the box-edge rule (for information, not the verdict): {}/{} [{}]",
                        ctl.name,
                        ok2.len(),
                        conds.len(),
                        ok2.join(", ")
                    ));
                }
                // Why the others were not tolerated: the first failing rule per condition.
                for (i, k) in conds.iter().enumerate() {
                    if ok.contains(&i) {
                        continue;
                    }
                    let why: Vec<String> = results
                        .iter()
                        .filter(|r| r.controller == ctl.name && r.condition == *k)
                        .filter(|r| !ok_run(r))
                        .map(|r| refusal(r, tol, claim.saturation_max, claim.edge_rate_max))
                        .collect();
                    if let Some(first) = why.first() {
                        evidence.push(format!(
                            "  {} under {k}: {} of {} repetitions not tolerated (e.g. {first})",
                            ctl.name,
                            why.len(),
                            study.spec.seeds
                        ));
                    }
                }
            }
            let (od, oa) = (tolerated(&dc), tolerated(&arc));
            let superset = oa.iter().all(|i| od.contains(i));
            let (sd, sa) = (settle(&dc, &od), settle(&arc, &oa));
            let verdict = if superset && od.len() > oa.len() && sd <= sa {
                Outcome::Pass
            } else if od.len() < oa.len() || (superset && od.len() == oa.len() && sd > sa) {
                Outcome::Fail
            } else {
                Outcome::Mixed
            };
            let mut rules = format!("final max {en} <= {tol:e}");
            if let Some(m) = claim.saturation_max {
                rules += &format!(", saturated fraction <= {m}");
            }
            if let Some(m) = claim.edge_rate_max {
                rules += &format!(", box-edge arrivals <= {m} per parameter per second");
            }
            let at = match claim.settle_at {
                SettleAt::Fastest => "its fastest tolerated",
                SettleAt::Largest => "its largest tolerated",
            };
            Verdict {
                claim: claim.kind,
                statement: "(4) hence a faster adaptation rate can be used with DCARC: faster transients and better tracking".into(),
                criterion: format!("a run is tolerated if every repetition completes with {rules}; PASS if {dc} tolerates every Γ multiplier {arc} does and more, with {} at {at} Γ at most {arc}'s; FAIL if it tolerates fewer (or as many, settling slower); MIXED otherwise", settling.name()),
                verdict,
                evidence,
            }
        }
    };
    Some(v)
}

/// Whether one run passes a fast-adaptation claim's rules: completed, final max |e| within
/// the tolerance, and (where the claim sets them) the saturated fraction and the box-edge
/// arrival rate within theirs.
pub fn tolerated_run(claim: &super::ClaimSpec, r: &JobResult) -> bool {
    let tol = claim.tolerance.unwrap_or(f64::INFINITY);
    r.completed()
        && r.max_e_final <= tol
        && claim
            .saturation_max
            .is_none_or(|m| r.saturated_fraction <= m)
        && claim
            .edge_rate_max
            .is_none_or(|m| r.edge_rate_final.is_nan() || r.edge_rate_final <= m)
}

/// The conditions (indices, in file order) under which every repetition of `controller`
/// passes [`tolerated_run`] (empty without a claim).
pub fn tolerated(study: &Study, results: &[JobResult], controller: &str) -> Vec<usize> {
    let Some(claim) = &study.spec.claim else {
        return Vec::new();
    };
    study
        .spec
        .conditions
        .iter()
        .enumerate()
        .filter(|(_, k)| {
            let group: Vec<&JobResult> = results
                .iter()
                .filter(|r| r.controller == controller && r.condition == k.name)
                .collect();
            !group.is_empty() && group.iter().all(|r| tolerated_run(claim, r))
        })
        .map(|(i, _)| i)
        .collect()
}

/// The first rule of a fast-adaptation claim that run `r` breaks, as a short name
/// (`"did not complete"`, `"final error"`, `"saturation"`, `"box-edge chattering"`), or
/// `None` if it is tolerated.
pub fn broken_rule(claim: &super::ClaimSpec, r: &JobResult) -> Option<&'static str> {
    let tol = claim.tolerance.unwrap_or(f64::INFINITY);
    if !r.completed() {
        Some("did not complete")
    } else if r.max_e_final.is_nan() || r.max_e_final > tol {
        Some("final error")
    } else if claim
        .saturation_max
        .is_some_and(|m| r.saturated_fraction.is_nan() || r.saturated_fraction > m)
    {
        Some("saturation")
    } else if claim.edge_rate_max.is_some_and(|m| r.edge_rate_final > m) {
        Some("box-edge chattering")
    } else {
        None
    }
}

/// The first rule of a fast-adaptation claim that run `r` broke, in words.
fn refusal(r: &JobResult, tol: f64, sat: Option<f64>, edge: Option<f64>) -> String {
    if !r.completed() {
        return format!("seed {}: {}", r.seed, String::from(r.status.clone()));
    }
    if r.max_e_final.is_nan() || r.max_e_final > tol {
        return format!(
            "seed {}: final max |e| {:.3e} > {tol:e}",
            r.seed, r.max_e_final
        );
    }
    if let Some(m) = sat {
        if r.saturated_fraction.is_nan() || r.saturated_fraction > m {
            return format!(
                "seed {}: saturated fraction {:.3} > {m}",
                r.seed, r.saturated_fraction
            );
        }
    }
    if let Some(m) = edge {
        if r.edge_rate_final > m {
            return format!(
                "seed {}: box-edge arrivals {:.3}/s > {m}",
                r.seed, r.edge_rate_final
            );
        }
    }
    format!("seed {}", r.seed)
}
