//! A time budget for running arbitrary (fuzzed or generated) scenarios: shrink
//! a scenario that passed validation so that its simulation costs at most a
//! few hundred controller steps, while keeping every other field as written.
//!
//! Shared by the cargo-fuzz target (`fuzz/fuzz_targets/scenario.rs`) and the
//! loader proptest (`tests/loader_fuzz.rs`), which include this file by path.

use dcarc_sim::scenario::{IntegratorKind, Mode};
use dcarc_sim::siso::Scenario;

/// Longest simulated time of a budgeted case, s.
pub const T_END_MAX: f64 = 0.05;
/// Most sample periods / integrator steps in a budgeted case.
pub const STEPS_MAX: f64 = 200.0;
/// Most logged rows in a budgeted case.
pub const ROWS_MAX: f64 = 50.0;

/// A copy of `s` whose simulation is cheap: `t_end ≤ 0.05 s`, at most 200
/// samples (sampled mode, ≤ 10 RK4 sub-steps each) or 200 fixed RK4 steps
/// (continuous mode: Dormand–Prince is replaced by RK4, because an arbitrary
/// scenario can be arbitrarily stiff and an adaptive step would then take
/// millions of steps), at most 50 logged rows. Every rule that ties a field
/// to `t_end` (`step`, `sample_period`, `final_window ≤ t_end`) still holds.
pub fn budgeted(s: &Scenario) -> Scenario {
    let mut s = s.clone();
    let sm = &mut s.simulation;
    sm.t_end = sm.t_end.min(T_END_MAX);
    let t_end = sm.t_end;
    let min_dt = t_end / STEPS_MAX;
    sm.output_interval = Some(sm.output_interval.unwrap_or(1e-3).max(t_end / ROWS_MAX));
    sm.final_window = sm.final_window.map(|w| w.min(t_end));
    match sm.mode {
        Mode::Sampled => {
            sm.sample_period = sm.sample_period.map(|ts| ts.clamp(min_dt, t_end));
            sm.substeps = Some(sm.substeps.unwrap_or(10).min(10));
        }
        Mode::Continuous => {
            sm.integrator = IntegratorKind::Rk4;
            sm.step = Some(sm.step.unwrap_or(1e-4).clamp(min_dt, t_end));
        }
    }
    s
}
