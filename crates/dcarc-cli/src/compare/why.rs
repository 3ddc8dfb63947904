//! The "why" of a verdict: one paragraph computed from the numbers, per claim kind.

use dcarc_sim::study::{
    broken_rule, tolerated, ClaimKind, ClaimSpec, JobResult, Metric, Study, SummaryRow, Timings,
    Verdict,
};

/// What every reason names: the study, the two compared controllers, the conditions (file
/// order) and what a number is taken over.
struct Compared<'a> {
    /// The study.
    study: &'a Study,
    /// Its summary rows.
    summary: &'a [SummaryRow],
    /// The DCARC controller's name.
    dc: String,
    /// The ARC controller's name.
    arc: String,
    /// The conditions' names, in file order.
    conds: Vec<&'a str>,
    /// "one repetition" or "the mean of n repetitions".
    reps: String,
}

impl Compared<'_> {
    /// The mean of `m` for controller `c` under condition `k` (NaN if not measured).
    fn mean(&self, c: &str, k: &str, m: Metric) -> f64 {
        self.summary
            .iter()
            .find(|r| r.controller == c && r.condition == k && r.metric == m)
            .map_or(f64::NAN, |r| r.mean)
    }
}

/// Why the verdict is what it is, in one paragraph computed from the numbers: the ratio or
/// margin the claim compares, its range over the conditions, the criterion, and where it held.
pub fn verdict_reason(
    study: &Study,
    results: &[JobResult],
    summary: &[SummaryRow],
    timing: &Timings,
    v: &Verdict,
) -> String {
    let Some(claim) = &study.spec.claim else {
        return String::new();
    };
    let s = Compared {
        study,
        summary,
        dc: claim.dcarc.clone().unwrap_or_else(|| "DCARC".into()),
        arc: claim.arc.clone().unwrap_or_else(|| "ARC".into()),
        conds: study
            .spec
            .conditions
            .iter()
            .map(|c| c.name.as_str())
            .collect(),
        reps: match study.spec.seeds {
            1 => "one repetition".to_string(),
            n => format!("the mean of {n} repetitions"),
        },
    };
    let text = match claim.kind {
        ClaimKind::Noise => noise_reason(&s, claim),
        ClaimKind::Separation => separation_reason(&s),
        ClaimKind::Computation => computation_reason(&s, timing),
        ClaimKind::FastAdaptation => fast_adaptation_reason(&s, claim, results),
        _ => String::new(),
    };
    format!("{text} Verdict: {}.", v.verdict)
}

/// The range of the finite ratios `xs`: `r×`, `between lo× and hi×`, or "not measured".
fn ratio_range(xs: &[f64]) -> String {
    let f: Vec<f64> = xs.iter().copied().filter(|x| x.is_finite()).collect();
    if f.is_empty() {
        return "not measured".into();
    }
    let lo = f.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = f.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if (hi - lo).abs() <= 1e-12 * hi.abs() {
        format!("{lo:.3}×")
    } else {
        format!("between {lo:.3}× and {hi:.3}×")
    }
}

/// Claim (3), noise: DCARC's metrics against ARC's, per metric and condition, and (for a
/// manipulator) where the torque noise came from.
fn noise_reason(s: &Compared, claim: &ClaimSpec) -> String {
    let (dc, arc, conds) = (&s.dc, &s.arc, &s.conds);
    let metrics = claim
        .metrics
        .clone()
        .unwrap_or_else(|| vec![Metric::RmsEFinal]);
    let mut parts = Vec::new();
    let mut held = 0;
    let mut each = vec![0usize; metrics.len()];
    for k in conds {
        let mut all = true;
        for (mi, &m) in metrics.iter().enumerate() {
            let r = s.mean(dc, k, m) / s.mean(arc, k, m);
            all &= r < 1.0;
            each[mi] += (r < 1.0) as usize;
        }
        held += all as usize;
    }
    for (mi, &m) in metrics.iter().enumerate() {
        let ratios: Vec<f64> = conds
            .iter()
            .map(|k| s.mean(dc, k, m) / s.mean(arc, k, m))
            .collect();
        let what = match m {
            Metric::RmsEFinal if s.study.manipulator() => "steady-state RMS ‖e‖".to_string(),
            Metric::TorqueNoiseFinal => "steady-state torque noise".to_string(),
            _ => m.description().trim_end_matches('.').to_string(),
        };
        parts.push(format!(
            "{dc}'s {} ({what}) was {} {arc}'s across the {} conditions, below 1 at {} of them",
            m.name(),
            ratio_range(&ratios),
            conds.len(),
            each[mi]
        ));
    }
    let mut text = format!(
        "{} ({}). The claim needs every ratio below 1 at every condition; that held at \
         {held} of {}.",
        parts.join("; "),
        s.reps,
        conds.len()
    );
    if s.study.manipulator() {
        text += &noise_sources(s);
    }
    text
}

/// Claim (2), separation: DCARC's final-window error against its predicted bound.
fn separation_reason(s: &Compared) -> String {
    let (dc, conds) = (&s.dc, &s.conds);
    let e = if s.study.manipulator() {
        "‖e‖"
    } else {
        "|e₁|"
    };
    let ratios: Vec<f64> = conds
        .iter()
        .map(|k| s.mean(dc, k, Metric::MaxEFinal) / s.mean(dc, k, Metric::PredictedFinalE1))
        .collect();
    let held = ratios.iter().filter(|r| **r <= 1.0).count();
    format!(
        "{dc}'s final-window max {e} ({}) was {} its predicted bound across the {} \
         conditions; the claim needs at most 1× in every condition; it held in {held} of {}.",
        s.reps,
        ratio_range(&ratios),
        conds.len(),
        conds.len()
    )
}

/// Claim (1), computation: the median step times and their inter-quartile ranges.
fn computation_reason(s: &Compared, timing: &Timings) -> String {
    let (dc, arc) = (&s.dc, &s.arc);
    let get = |n: &str| timing.iter().find(|t| t.controller == n);
    match (get(dc), get(arc)) {
        (Some(d), Some(a)) => format!(
            "{dc}'s median step took {:.3}× {arc}'s ({:.0} vs {:.0} ns); the claim needs \
             {dc}'s inter-quartile range [{:.0}, {:.0}] ns entirely below {arc}'s [{:.0}, \
             {:.0}] ns.",
            d.ns_per_step_median / a.ns_per_step_median,
            d.ns_per_step_median,
            a.ns_per_step_median,
            d.ns_per_step_q1,
            d.ns_per_step_q3,
            a.ns_per_step_q1,
            a.ns_per_step_q3
        ),
        _ => format!("{dc} or {arc} was not timed."),
    }
}

/// Claim (4), fast adaptation: the Γ multipliers each law tolerated, and for a law that
/// tolerated none, the rule its runs broke first.
fn fast_adaptation_reason(s: &Compared, claim: &ClaimSpec, results: &[JobResult]) -> String {
    let (study, dc, arc, conds) = (s.study, &s.dc, &s.arc, &s.conds);
    let tol = claim.tolerance.unwrap_or(f64::INFINITY);
    let largest = |c: &str| {
        tolerated(study, results, c)
            .last()
            .map_or("none".to_string(), |&i| format!("“{}”", conds[i]))
    };
    let en = if study.manipulator() {
        "‖e‖"
    } else {
        "|e|"
    };
    let mut rules = format!("final max {en} at most {tol:e}");
    if let Some(m) = claim.saturation_max {
        rules += &format!(", at most {m} of the points saturated");
    }
    if let Some(m) = claim.edge_rate_max {
        rules += &format!(", at most {m} box-edge arrivals per parameter per second");
    }
    let mut text = format!(
        "With a run tolerated when every repetition completes with {rules}, {dc} tolerated \
         {} (largest {}) and {arc} {} (largest {}) of the {} Γ multipliers; the claim \
         needs {dc} to tolerate every multiplier {arc} does and more, settling at least \
         as fast ({}).",
        tolerated(study, results, dc).len(),
        largest(dc),
        tolerated(study, results, arc).len(),
        largest(arc),
        conds.len(),
        claim.settling.unwrap_or(Metric::SettlingTime).name()
    );
    for c in [dc, arc] {
        if tolerated(study, results, c).is_empty() {
            text += &first_broken_rules(claim, results, c);
        }
    }
    if tolerated(study, results, dc).is_empty() && tolerated(study, results, arc).is_empty() {
        text += " With neither law tolerating any multiplier, the criterion does not separate them: the verdict is MIXED by default, not evidence either way.";
    }
    text
}

/// What stopped controller `c`, which tolerated no multiplier: the rule most runs broke first.
fn first_broken_rules(claim: &ClaimSpec, results: &[JobResult], c: &str) -> String {
    let mut counts: Vec<(&str, usize)> = Vec::new();
    for r in results.iter().filter(|r| r.controller == c) {
        if let Some(rule) = broken_rule(claim, r) {
            match counts.iter_mut().find(|(n, _)| *n == rule) {
                Some(e) => e.1 += 1,
                None => counts.push((rule, 1)),
            }
        }
    }
    counts.sort_by_key(|c| std::cmp::Reverse(c.1));
    let total: usize = counts.iter().map(|c| c.1).sum();
    let list: Vec<String> = counts.iter().map(|(n, k)| format!("{n} in {k}")).collect();
    format!(
        " {c} tolerated no multiplier: of its {total} runs, the first rule broken was {}.",
        list.join(", ")
    )
}

/// Where a manipulator's steady-state torque noise came from, for DCARC and ARC at the first
/// and the last condition: the noise of each term of the law, computed from the means.
fn noise_sources(s: &Compared) -> String {
    let (dc, arc) = (s.dc.as_str(), s.arc.as_str());
    let mut out = String::new();
    let ends: Vec<&str> = match s.conds.as_slice() {
        [] => Vec::new(),
        [one] => vec![*one],
        [first, .., last] => vec![*first, *last],
    };
    for k in ends {
        let f = |c: &str, m: Metric| s.mean(c, k, m);
        let (dm, am) = (
            f(dc, Metric::NoiseModelFinal),
            f(arc, Metric::NoiseModelFinal),
        );
        let (dkn, dks, aks) = (
            f(dc, Metric::NoiseKnFinal),
            f(dc, Metric::NoiseKsFinal),
            f(arc, Metric::NoiseKsFinal),
        );
        let (dr, ar) = (
            f(dc, Metric::NoiseRobustFinal),
            f(arc, Metric::NoiseRobustFinal),
        );
        if ![dm, am, dkn, dks, aks].iter().all(|x| x.is_finite()) {
            continue;
        }
        out += &format!(
            " Where the torque noise came from at “{k}” (σ of each term): {dc}: model term \
             Y_dθ̂ {dm:.3}, K_s s {dks:.3}, k_n s {dkn:.3} (mean k_n = {:.1}), robust {dr:.3}; \
             {arc}: model term Yθ̂ {am:.3}, K_s s {aks:.3}, robust {ar:.3}. {arc}'s regressor \
             carried {:.3}× the noise of {dc}'s (the paper's mechanism: Y_d sees no measurement), \
             while {dc}'s nonlinear-gain term alone was {:.3}× {arc}'s whole model-term noise.",
            f(dc, Metric::KNFinal),
            if dm > 0.0 { am / dm } else { f64::INFINITY },
            if am > 0.0 { dkn / am } else { f64::INFINITY },
        );
    }
    out
}
