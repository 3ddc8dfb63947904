//! The on-line time per call of every controller of a study, for its results table and the
//! computation claim.

use anyhow::Result;
use dcarc_sim::study::{time_interleaved, StepTiming, Study, Timings};

/// The on-line time per call of every controller of the study (first condition, repetition 0),
/// 9 batches of 20 000 calls each, interleaved across the controllers.
pub(super) fn measure_timing(study: &Study) -> Result<Timings> {
    let setups = (0..study.spec.controllers.len())
        .map(|ci| {
            study
                .plan(ci, &study.spec.conditions[0].set, 0)
                .and_then(dcarc_sim::Setup::from_plan)
        })
        .collect::<Result<Vec<_>, _>>()?;
    let times = time_interleaved(&setups, 20_000, 9).map_err(anyhow::Error::msg)?;
    Ok(study
        .spec
        .controllers
        .iter()
        .zip(times)
        .map(|(c, time)| StepTiming {
            controller: c.name.clone(),
            ns_per_step_median: time.median_ns,
            ns_per_step_q1: time.q1_ns,
            ns_per_step_q3: time.q3_ns,
        })
        .collect())
}
