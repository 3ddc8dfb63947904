//! `[simulation]` and `[sensor]` of a single-input scenario: continuous or
//! sampled timing (the shared rules of [`crate::scenario::simulation`]), the
//! run's horizon, the sensor models, and the frequencies no step budget resolves.

use crate::error::FieldError;
use crate::plan::{defaults, Horizon, Mode, PhiDSource, Sampling, Timing};
use crate::reference::ReferenceSpec;
use crate::rules::*;
use crate::scenario::simulation::*;
use crate::scenario::{IntegratorKind, SimulationSpec};
use crate::sim::budget::unresolvable;
use crate::siso::budget::fast_terms;
use crate::siso::plan::{PlantPlan, SensorPlan};
use crate::siso::scenario::{ControllerSpec, SensorSpec};

/// Checks `[simulation]` and `[sensor]` and returns the resolved timing and
/// horizon. `c.phi_d` is checked here because a table is indexed by sample.
pub(super) fn resolve_simulation(
    sm: &SimulationSpec,
    sensor: &SensorSpec,
    c: &ControllerSpec,
    pl: &PlantPlan,
    reference: &ReferenceSpec,
) -> Result<(Timing<SensorPlan>, Horizon), FieldError> {
    let (n, p) = (pl.order, pl.theta.len());
    check_horizon(sm)?;
    check_differencing(sm, sensor, n)?;
    let ts = match sm.mode {
        Mode::Sampled => {
            let table = (c.phi_d == PhiDSource::Table).then_some(("controller.phi_d", p));
            Some(check_sampled(sm, table)?)
        }
        Mode::Continuous => {
            let table = (c.phi_d == PhiDSource::Table).then_some("controller.phi_d");
            check_continuous(sm, table)?;
            check_no_sensor_models(sensor)?;
            dp_options(sm).validate("simulation")?;
            if sm.integrator == IntegratorKind::Dopri5 {
                check_frequencies(sm, pl, reference)?;
            }
            None
        }
    };
    if let Some(v) = &sensor.noise_std {
        len("sensor.noise_std", v, n, "one per state")?;
        each("sensor.noise_std", v, non_negative)?;
    }
    if let Some(v) = &sensor.quantum {
        len("sensor.quantum", v, n, "one per state")?;
        each("sensor.quantum", v, non_negative)?;
    }
    let timing = match ts {
        Some(ts) => Timing::Sampled(Sampling {
            ts,
            substeps: sm.substeps.unwrap_or(defaults::SUBSTEPS),
            phi_d: c.phi_d,
            sensor: SensorPlan {
                noise_std: sensor.noise_std.clone().unwrap_or_else(|| vec![0.0; n]),
                quantum: sensor.quantum.clone().unwrap_or_else(|| vec![0.0; n]),
                seed: sensor.seed,
                differentiate: sensor.differentiate,
            },
        }),
        None => Timing::Continuous(integrator(sm)),
    };
    let t_end = sm.t_end;
    let settle_band = sm.settle_band.unwrap_or_else(|| {
        let reference = reference.build();
        let mut peak = 0.0f64;
        let mut yd = vec![0.0; n + 1];
        for k in 0..=1000 {
            reference.eval(t_end * k as f64 / 1000.0, &mut yd);
            peak = peak.max(yd[0].abs());
        }
        (0.02 * peak).max(1e-9)
    });
    let horizon = horizon(sm, settle_band);
    Ok((timing, horizon))
}

/// Continuous Dormand–Prince: a disturbance, reference or regressor
/// frequency that needs more than the step budget at
/// [`crate::sim::budget::STEPS_PER_PERIOD`] steps per period is refused at its key.
fn check_frequencies(
    sm: &SimulationSpec,
    pl: &PlantPlan,
    reference: &ReferenceSpec,
) -> Result<(), FieldError> {
    let terms = fast_terms(pl, reference, sm.t_end, None);
    match unresolvable(&terms, max_steps(sm), sm.t_end) {
        Some((path, value, rule)) => Err(FieldError::new(path, value, rule)),
        None => Ok(()),
    }
}

/// `sensor.differentiate`: sampled mode, n ≥ 2.
fn check_differencing(
    sm: &SimulationSpec,
    sensor: &SensorSpec,
    n: usize,
) -> Result<(), FieldError> {
    if sensor.differentiate {
        if sm.mode != Mode::Sampled {
            return Err(FieldError::new(
                "sensor.differentiate",
                true,
                "differencing acts at samples: only allowed in sampled mode",
            ));
        }
        if n < 2 {
            return Err(FieldError::new(
                "sensor.differentiate",
                true,
                "needs a plant of order n >= 2 (there is no derivative to estimate for n = 1)",
            ));
        }
    }
    Ok(())
}

/// Continuous mode: the sensor models act at samples.
fn check_no_sensor_models(sensor: &SensorSpec) -> Result<(), FieldError> {
    for (name, v) in [
        ("noise_std", &sensor.noise_std),
        ("quantum", &sensor.quantum),
    ] {
        if let Some(v) = v.as_ref().filter(|v| v.iter().any(|&x| x != 0.0)) {
            return Err(FieldError::new(
                format!("sensor.{name}"),
                format!("{v:?}"),
                "sensor models act at samples: only allowed in sampled mode",
            ));
        }
    }
    Ok(())
}
