//! The paper's four claims: criteria fixed in the study file, verdicts computed from
//! the numbers (docs/theory.md §7).

use super::{
    summarize, summary_mean, ClaimKind, ClaimSpec, JobResult, Metric, SettleAt, Study, SummaryRow,
    Timings,
};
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

/// What every claim compares: the study's results and summary, the two compared
/// controllers and the conditions.
struct Compared<'a> {
    /// The study.
    study: &'a Study,
    /// Its claim.
    claim: &'a ClaimSpec,
    /// Every run's result.
    results: &'a [JobResult],
    /// The results summarised per controller × condition × metric.
    summary: Vec<SummaryRow>,
    /// The DCARC controller's name.
    dc: String,
    /// The ARC controller's name.
    arc: String,
    /// The conditions' names, in file order.
    conds: Vec<String>,
    /// The error the criteria name: |e| for one axis, ‖e‖ over the joints of an arm.
    en: &'static str,
}

impl Compared<'_> {
    /// The mean of `m` for controller `c` under condition `k`.
    fn mean(&self, c: &str, k: &str, m: Metric) -> f64 {
        summary_mean(&self.summary, c, k, m)
    }

    /// A condition counts for a claim only if every repetition of the compared laws ran to
    /// the end: the means skip a diverged run, which must not pass unseen.
    fn all_done(&self, c: &str, k: &str) -> bool {
        let g: Vec<&JobResult> = self
            .results
            .iter()
            .filter(|r| r.controller == c && r.condition == k)
            .collect();
        !g.is_empty() && g.iter().all(|r| r.completed())
    }

    /// [`tolerated`] for controller `c`.
    fn tolerated(&self, c: &str) -> Vec<usize> {
        tolerated(self.study, self.results, c)
    }

    /// The settling time (`settling`) of controller `c` over its tolerated conditions `ok`:
    /// the fastest, or at the largest, as the claim's `settle_at` says.
    fn settle(&self, c: &str, ok: &[usize], settling: Metric) -> f64 {
        match self.claim.settle_at {
            SettleAt::Fastest => ok
                .iter()
                .map(|&i| self.mean(c, &self.conds[i], settling))
                .fold(f64::INFINITY, f64::min),
            SettleAt::Largest => ok
                .last()
                .map_or(f64::INFINITY, |&i| self.mean(c, &self.conds[i], settling)),
        }
    }
}

/// PASS when the criterion held at all `total` places, FAIL at none, MIXED otherwise.
fn tri(good: usize, total: usize) -> Outcome {
    if total > 0 && good == total {
        Outcome::Pass
    } else if good == 0 {
        Outcome::Fail
    } else {
        Outcome::Mixed
    }
}

/// Evaluates the study's claim from its results and timing.
pub fn evaluate_claim(study: &Study, results: &[JobResult], timing: &Timings) -> Option<Verdict> {
    let claim = study.spec.claim.as_ref()?;
    let c = Compared {
        study,
        claim,
        results,
        summary: summarize(results),
        dc: claim.dcarc.clone().unwrap_or_else(|| "DCARC".into()),
        arc: claim.arc.clone().unwrap_or_else(|| "ARC".into()),
        conds: study
            .spec
            .conditions
            .iter()
            .map(|c| c.name.clone())
            .collect(),
        en: if study.manipulator() {
            "‖e‖"
        } else {
            "|e|"
        },
    };
    Some(match claim.kind {
        ClaimKind::Computation => computation(&c, timing),
        ClaimKind::Separation => separation(&c),
        ClaimKind::Noise => noise(&c),
        ClaimKind::FastAdaptation => fast_adaptation(&c),
    })
}

/// Claim (1): the inter-quartile ranges of the per-step times apart (PASS or FAIL) or
/// overlapping (MIXED).
fn computation(c: &Compared, timing: &Timings) -> Verdict {
    let (dc, arc) = (&c.dc, &c.arc);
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
    let verdict = match (get(dc), get(arc)) {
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
        claim: c.claim.kind,
        statement: "(1) φ_d can be computed off-line, so DCARC needs less on-line computation per step than ARC".into(),
        criterion: format!("PASS if the inter-quartile range of {dc}'s per-step time (tabulated φ_d) lies below {arc}'s (φ(x) on-line), FAIL if above, MIXED if they overlap"),
        verdict,
        evidence,
    }
}

/// Claim (2): DCARC's mean final-window error within its predicted bound, per condition.
fn separation(c: &Compared) -> Verdict {
    let (dc, arc, en) = (&c.dc, &c.arc, c.en);
    let mut good = 0;
    let mut evidence = Vec::new();
    for k in &c.conds {
        let e = c.mean(dc, k, Metric::MaxEFinal);
        let b = c.mean(dc, k, Metric::PredictedFinalE1);
        let done = c.all_done(dc, k);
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
        let worst = c
            .results
            .iter()
            .filter(|r| &r.controller == dc && r.condition == *k && r.completed())
            .map(|r| (r.max_e_final / r.predicted_final_e1, r.seed))
            .fold((f64::NEG_INFINITY, 0), |a, b| if b.0 > a.0 { b } else { a });
        if worst.0.is_finite() && c.study.spec.seeds > 1 {
            evidence.push(format!(
                "  worst repetition (seed {}): {:.3}× its bound",
                worst.1, worst.0
            ));
        }
        let ea = c.mean(arc, k, Metric::MaxEFinal);
        if ea.is_finite() {
            let ba = c.mean(arc, k, Metric::PredictedFinalE1);
            evidence.push(format!(
                "{arc} under {k}: final max {en} = {ea:.3e} vs predicted {ba:.3e}"
            ));
        }
    }
    Verdict {
        claim: c.claim.kind,
        statement: "(2) the robust law and the adaptation barely interact: the final accuracy follows the predicted bound whatever Γ, including Γ = 0".into(),
        criterion: format!("PASS if {dc}'s mean final-window max {en} is within its predicted bound in every condition (every Γ, every repetition completed), FAIL if in none, MIXED otherwise"),
        verdict: tri(good, c.conds.len()),
        evidence,
    }
}

/// Claim (3): DCARC's mean of every claimed metric below ARC's, per condition.
fn noise(c: &Compared) -> Verdict {
    let (dc, arc) = (&c.dc, &c.arc);
    let metrics = c
        .claim
        .metrics
        .clone()
        .unwrap_or_else(|| vec![Metric::RmsEFinal]);
    let mut good = 0;
    let mut evidence = Vec::new();
    for k in &c.conds {
        let mut all = c.all_done(dc, k) && c.all_done(arc, k);
        let mut parts = Vec::new();
        if !all {
            parts.push("NOT COUNTED: a repetition did not complete".to_string());
        }
        for &m in &metrics {
            let d = c.mean(dc, k, m);
            let a = c.mean(arc, k, m);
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
        claim: c.claim.kind,
        statement: "(3) measurement noise hurts DCARC less than ARC, because φ_d (Y_d) sees no noise".into(),
        criterion: format!(
            "PASS if {dc}'s mean {} {} below {arc}'s at every condition (every repetition of both completed), FAIL if at none, MIXED otherwise",
            names.join(" and "),
            if names.len() > 1 { "are all" } else { "is" }
        ),
        verdict: tri(good, c.conds.len()),
        evidence,
    }
}

/// Claim (4): DCARC tolerates every Γ multiplier ARC does and more, settling at least as
/// fast.
fn fast_adaptation(c: &Compared) -> Verdict {
    let (claim, dc, arc, en) = (c.claim, &c.dc, &c.arc, c.en);
    let tol = claim.tolerance.unwrap_or(f64::INFINITY);
    let settling = claim.settling.unwrap_or(Metric::SettlingTime);
    let mut evidence = Vec::new();
    for ctl in &c.study.spec.controllers {
        evidence.extend(tolerance_evidence(c, &ctl.name, settling));
    }
    let (od, oa) = (c.tolerated(dc), c.tolerated(arc));
    let superset = oa.iter().all(|i| od.contains(i));
    let (sd, sa) = (c.settle(dc, &od, settling), c.settle(arc, &oa, settling));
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

/// The fast-adaptation evidence of controller `name`: the conditions it tolerates and its
/// settling there, what the rules without the box-edge one would admit (for information),
/// and per condition not tolerated the first rule a repetition broke.
fn tolerance_evidence(c: &Compared, name: &str, settling: Metric) -> Vec<String> {
    let (claim, conds) = (c.claim, &c.conds);
    let tol = claim.tolerance.unwrap_or(f64::INFINITY);
    let where_ = match claim.settle_at {
        SettleAt::Fastest => "fastest settling there",
        SettleAt::Largest => "settling at the largest",
    };
    let mut evidence = Vec::new();
    let ok = c.tolerated(name);
    let names: Vec<&str> = ok.iter().map(|&i| conds[i].as_str()).collect();
    evidence.push(format!(
        "{}: tolerates {}/{} conditions [{}]; {where_} ({}) {}",
        name,
        ok.len(),
        conds.len(),
        names.join(", "),
        settling.name(),
        if ok.is_empty() {
            "none".to_string()
        } else {
            format!("{:.3} s", c.settle(name, &ok, settling))
        }
    ));
    // For information (not the verdict): what the error and torque rules alone admit.
    if claim.edge_rate_max.is_some() {
        let mut relaxed = claim.clone();
        relaxed.edge_rate_max = None;
        let ok2: Vec<&str> = conds
            .iter()
            .filter(|k| {
                let g: Vec<&JobResult> = c
                    .results
                    .iter()
                    .filter(|r| r.controller == name && r.condition == **k)
                    .collect();
                !g.is_empty() && g.iter().all(|r| tolerated_run(&relaxed, r))
            })
            .map(String::as_str)
            .collect();
        evidence.push(format!(
            "  {} without the box-edge rule (for information, not the verdict): {}/{} [{}]",
            name,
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
        let why: Vec<String> = c
            .results
            .iter()
            .filter(|r| r.controller == name && r.condition == *k)
            .filter(|r| !tolerated_run(claim, r))
            .map(|r| refusal(r, tol, claim.saturation_max, claim.edge_rate_max))
            .collect();
        if let Some(first) = why.first() {
            evidence.push(format!(
                "  {} under {k}: {} of {} repetitions not tolerated (e.g. {first})",
                name,
                why.len(),
                c.study.spec.seeds
            ));
        }
    }
    evidence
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
