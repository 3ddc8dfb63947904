//! The rules of `[simulation]` every plant kind shares: the horizon, the
//! continuous-mode integrator, the sampled loop's period and sub-steps, and the
//! step budget of the whole run (docs/theory.md §6, "Bounded work"). A kind adds
//! its sensor rules (`[sensor]`) and its own frequency checks.

use super::{IntegratorKind, SimulationSpec};
use crate::error::FieldError;
use crate::integrate::DpOptions;
use crate::plan::{defaults, Horizon, Integrator};
use crate::rules::*;

/// The continuous-mode integrator of `[simulation]` (default Dormand–Prince).
pub(crate) fn integrator(sm: &SimulationSpec) -> Integrator {
    match sm.integrator {
        IntegratorKind::Rk4 => Integrator::Rk4 {
            step: sm.step.unwrap_or(defaults::RK4_STEP),
        },
        IntegratorKind::Dopri5 => Integrator::DormandPrince(dp_options(sm)),
    }
}

/// The horizon of `[simulation]` with the resolved settling band.
pub(crate) fn horizon(sm: &SimulationSpec, settle_band: f64) -> Horizon {
    let t_end = sm.t_end;
    Horizon {
        t_end,
        output_interval: sm.output_interval.unwrap_or(defaults::OUTPUT_INTERVAL),
        final_window: sm
            .final_window
            .unwrap_or(defaults::FINAL_WINDOW_FRACTION * t_end),
        divergence_bound: sm.divergence_bound.unwrap_or(defaults::DIVERGENCE_BOUND),
        settle_band,
    }
}

/// The Dormand–Prince options of a continuous scenario: the tolerances,
/// the step-size floor `h_min` (default `1e-12 · t_end`) and the whole-run
/// step budget `max_steps`.
pub(crate) fn dp_options(sm: &SimulationSpec) -> DpOptions {
    DpOptions {
        rtol: sm.rtol.unwrap_or(defaults::RTOL),
        atol: sm.atol.unwrap_or(defaults::ATOL),
        h_min: sm.h_min.unwrap_or(defaults::H_MIN_PER_T_END * sm.t_end),
        max_steps: max_steps(sm),
        ..DpOptions::default()
    }
}

/// The step budget of the whole run (default [`defaults::MAX_STEPS`]).
pub(crate) fn max_steps(sm: &SimulationSpec) -> u64 {
    sm.max_steps.unwrap_or(defaults::MAX_STEPS)
}

/// `what` needs `steps` integrator steps: refused at `path` = `value` beyond
/// the budget, saying what to change.
pub(crate) fn within_budget(
    sm: &SimulationSpec,
    path: &str,
    value: impl std::fmt::Display,
    steps: f64,
    what: &str,
    change: &str,
) -> Result<(), FieldError> {
    let budget = max_steps(sm);
    if steps > budget as f64 {
        return Err(FieldError::new(
            path,
            value,
            format!(
                "{what} = {steps:.3e} integrator steps, more than the run's budget \
                 simulation.max_steps = {budget}: {change}, or raise simulation.max_steps"
            ),
        ));
    }
    Ok(())
}

/// `t_end`, the integrator keys' values, logging and the metrics' windows.
pub(crate) fn check_horizon(sm: &SimulationSpec) -> Result<(), FieldError> {
    positive("simulation.t_end", sm.t_end)?;
    if let Some(s) = sm.step {
        positive("simulation.step", s)?;
        if s > sm.t_end {
            return Err(FieldError::new(
                "simulation.step",
                s,
                format!("must be <= t_end = {}", sm.t_end),
            ));
        }
    }
    if let Some(v) = sm.rtol {
        positive("simulation.rtol", v)?;
    }
    if let Some(v) = sm.atol {
        positive("simulation.atol", v)?;
    }
    if let Some(v) = sm.output_interval {
        positive("simulation.output_interval", v)?;
    }
    let rows = sm.t_end / sm.output_interval.unwrap_or(defaults::OUTPUT_INTERVAL);
    if rows > defaults::MAX_ROWS {
        return Err(FieldError::new(
            "simulation.output_interval",
            sm.output_interval.unwrap_or(defaults::OUTPUT_INTERVAL),
            format!(
                "t_end / output_interval = {rows:.3e} logged rows; at most {:e}: \
                 use a longer output_interval or a shorter t_end",
                defaults::MAX_ROWS
            ),
        ));
    }
    if sm.max_steps == Some(0) {
        return Err(FieldError::new("simulation.max_steps", 0, "must be >= 1"));
    }
    if let Some(h) = sm.h_min {
        positive("simulation.h_min", h)?;
        if h >= sm.t_end {
            return Err(FieldError::new(
                "simulation.h_min",
                h,
                format!("must be < t_end = {}", sm.t_end),
            ));
        }
    }
    if sm.t_end > 1e7 {
        return Err(FieldError::new(
            "simulation.t_end",
            sm.t_end,
            "must be <= 1e7 s",
        ));
    }
    if let Some(v) = sm.final_window {
        positive("simulation.final_window", v)?;
        if v > sm.t_end {
            return Err(FieldError::new(
                "simulation.final_window",
                v,
                format!("must be <= t_end = {}", sm.t_end),
            ));
        }
    }
    if let Some(v) = sm.divergence_bound {
        positive("simulation.divergence_bound", v)?;
    }
    if let Some(v) = sm.settle_band {
        positive("simulation.settle_band", v)?;
    }
    Ok(())
}

/// Sampled mode: `T_s` (returned), sub-steps, the size of a table of `p`
/// entries per sample (`table = Some((key, p))` when the scenario asks for
/// one at `key`), no integrator keys.
pub(crate) fn check_sampled(
    sm: &SimulationSpec,
    table: Option<(&str, usize)>,
) -> Result<f64, FieldError> {
    let Some(ts) = sm.sample_period else {
        return Err(FieldError::new(
            "simulation.sample_period",
            "(missing)",
            "required in sampled mode",
        ));
    };
    positive("simulation.sample_period", ts)?;
    if ts > sm.t_end {
        return Err(FieldError::new(
            "simulation.sample_period",
            ts,
            format!("must be <= t_end = {}", sm.t_end),
        ));
    }
    if let Some(s) = sm.substeps {
        if s == 0 || s > 10_000 {
            return Err(FieldError::new(
                "simulation.substeps",
                s,
                "must be in 1..=10000",
            ));
        }
    }
    if (sm.t_end / ts) > 1e10 {
        return Err(FieldError::new(
            "simulation.sample_period",
            ts,
            "t_end / sample_period must be <= 1e10",
        ));
    }
    if let Some((key, p)) = table {
        let entries = sm.t_end / ts * p as f64;
        if entries > 1e8 {
            let short = key.rsplit('.').next().unwrap_or(key);
            return Err(FieldError::new(
                key,
                "\"table\"",
                format!("the table would hold {entries:.3e} entries (t_end / sample_period × p); at most 1e8 per run: use {short} = \"online\" or a shorter run"),
            ));
        }
    }
    let substeps = sm.substeps.unwrap_or(defaults::SUBSTEPS);
    within_budget(
        sm,
        "simulation.sample_period",
        ts,
        (sm.t_end / ts).ceil() * substeps as f64,
        &format!("⌈t_end / sample_period⌉ × substeps ({substeps}) RK4 steps"),
        "use a longer sample_period, fewer substeps or a shorter t_end",
    )?;
    for (name, given) in [
        ("step", sm.step.is_some()),
        ("rtol", sm.rtol.is_some()),
        ("atol", sm.atol.is_some()),
        ("h_min", sm.h_min.is_some()),
    ] {
        if given {
            return Err(FieldError::new(format!("simulation.{name}"), "(given)", "a continuous-mode integrator setting: not used in sampled mode (the plant uses `substeps` RK4 steps per sample)"));
        }
    }
    Ok(ts)
}

/// Continuous mode: no sampling keys, no table (asked for at `table`); the
/// tolerances are checked by the caller (`dp_options(sm).validate`), after its sensor rules.
pub(crate) fn check_continuous(sm: &SimulationSpec, table: Option<&str>) -> Result<(), FieldError> {
    if sm.sample_period.is_some() {
        return Err(FieldError::new(
            "simulation.sample_period",
            sm.sample_period.unwrap_or_default(),
            "only allowed in sampled mode (mode = \"sampled\")",
        ));
    }
    if let Some(s) = sm.substeps {
        return Err(FieldError::new(
            "simulation.substeps",
            s,
            "only used in sampled mode (mode = \"sampled\")",
        ));
    }
    if let (IntegratorKind::Rk4, step) = (sm.integrator, sm.step.unwrap_or(defaults::RK4_STEP)) {
        if sm.t_end / step > 1e10 {
            return Err(FieldError::new(
                "simulation.step",
                step,
                "t_end / step must be <= 1e10",
            ));
        }
        // Each logging interval is integrated in ⌈interval / step⌉ equal steps.
        let interval = sm
            .output_interval
            .unwrap_or(defaults::OUTPUT_INTERVAL)
            .min(sm.t_end);
        let intervals = (sm.t_end / interval).round().max(1.0) + 1.0;
        within_budget(
            sm,
            "simulation.step",
            step,
            intervals * (interval / step).ceil(),
            "the fixed-step RK4 run takes about t_end / step",
            "use a longer step, a shorter t_end, or integrator = \"dopri5\"",
        )?;
        if let Some(h) = sm.h_min {
            return Err(FieldError::new(
                "simulation.h_min",
                h,
                "a Dormand–Prince setting: not used by integrator = \"rk4\" (fixed step)",
            ));
        }
    }
    if let Some(key) = table {
        let short = key.rsplit('.').next().unwrap_or(key);
        return Err(FieldError::new(
            key,
            "\"table\"",
            format!("a {short} table is indexed by sample: only allowed in sampled mode"),
        ));
    }
    Ok(())
}
