//! The guarantee record of a single-input run (docs/theory.md §9): which of
//! Theorems 1–4 speaks of it, and the hypotheses the run knows about, worded
//! by the engine's [`Guarantee::from_facts`] like every other kind's.

use super::plan::{ControllerPlan, LawKind, Structure};
use super::setup::Setup;
use crate::metrics::Metrics;
use crate::sim::{human_time as time, Ending, Facts, Guarantee, Theorem, VouchedCheck};

impl Setup {
    /// The theorem that speaks of the scenario's law and structure, if any: ARC
    /// first order → 1; DCARC and DRC first order → 2; the normal form
    /// (n ≥ 2, or a compensator) → 3; backstepping → 4; PID and the plain
    /// adaptive laws (no robust term, no projection) → none.
    pub fn theorem(&self) -> Option<Theorem> {
        match &self.plan.controller {
            ControllerPlan::Backstepping(_) => Some(Theorem::Four),
            ControllerPlan::Law(l) => match (l.law, &l.structure) {
                (LawKind::Arc, Structure::FirstOrder { .. }) => Some(Theorem::One),
                (LawKind::Dcarc | LawKind::Drc, Structure::FirstOrder { .. }) => Some(Theorem::Two),
                (LawKind::Arc | LawKind::Dcarc | LawKind::Drc, _) => Some(Theorem::Three),
                _ => None,
            },
            _ => None,
        }
    }
}

/// The record of a run of `setup` that produced `metrics`, with the
/// vouched checks, the time the operating region was left (if it was)
/// and how it ended.
pub(crate) fn assess(
    setup: &Setup,
    metrics: &Metrics,
    vouched: &[VouchedCheck],
    region_left_at: Option<f64>,
    ending: Ending,
) -> Guarantee {
    let theorem = setup.theorem().ok_or_else(|| {
        format!(
            "law = \"{}\" has no guarantee in this theory (no robust term with a \
             parameter box)",
            setup.plan.controller.kind().name()
        )
    });
    let failed_conditions = setup
        .conditions()
        .into_iter()
        .filter(|c| !c.holds)
        .map(|c| (c.name, c.lhs, c.rhs))
        .collect();
    let sampled = setup.plan.timing.sample_period();
    let other = region_left_at
        .map(|t| {
            format!(
                "operating region of delta_phi (23) left at t = {} s: delta_phi no longer bounds \
                 the regressor mismatch",
                time(t)
            )
        })
        .into_iter()
        .collect();
    Guarantee::from_facts(Facts {
        theorem,
        failed_conditions,
        sampled,
        sensing: Vec::new(),
        metrics,
        left_box: !metrics.theta_hat_in_box && setup.projects(),
        other,
        vouched,
        ending,
        tolerance: setup.envelope_tolerance(),
        predicted_final: setup.predicted_final_e1(),
    })
}
