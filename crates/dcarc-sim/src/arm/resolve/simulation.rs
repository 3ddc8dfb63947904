//! `[simulation]` (the shared rules of [`crate::scenario::simulation`]) and
//! `[sensor]` of a manipulator scenario: encoders, velocity estimation, noise.

use super::values::each_of;
use crate::arm::model::JointType;
use crate::arm::plan::{ArmControllerPlan, ArmPlantPlan};
use crate::arm::reference::{ArmReference, JointTargets};
use crate::arm::scenario::{ArmScenario, ArmSensorSpec, EachSpec, VelocitySpec};
use crate::arm::sensor::{ArmSensor, Velocity};
use crate::error::FieldError;
use crate::plan::{defaults as sim_defaults, Mode, PhiDSource, Sampling, Timing};
use crate::rules::*;
use crate::scenario::simulation as sim_rules;

/// `[simulation]` (the single-input rules, shared) and `[sensor]`.
pub(super) fn resolve_simulation(
    s: &ArmScenario,
    pl: &ArmPlantPlan,
    c: &ArmControllerPlan,
    reference: &ArmReference,
) -> Result<(Timing<ArmSensor>, crate::plan::Horizon, Vec<f64>), FieldError> {
    let sm = &s.simulation;
    let (n, p) = (pl.joint_names.len(), pl.param_names.len());
    sim_rules::check_horizon(sm)?;
    let table = c.y_d == PhiDSource::Table;
    let timing = match sm.mode {
        Mode::Sampled => {
            let ts = sim_rules::check_sampled(sm, table.then_some(("controller.y_d", n * p)))?;
            let sensor = resolve_sensor(&s.sensor, pl, ts)?;
            Timing::Sampled(Sampling {
                ts,
                substeps: sm.substeps.unwrap_or(sim_defaults::SUBSTEPS),
                phi_d: c.y_d,
                sensor,
            })
        }
        Mode::Continuous => {
            sim_rules::check_continuous(sm, table.then_some("controller.y_d"))?;
            check_no_sensor_models(&s.sensor)?;
            sim_rules::dp_options(sm).validate("simulation")?;
            Timing::Continuous(sim_rules::integrator(sm))
        }
    };
    let bands = match sm.settle_band {
        Some(b) => vec![b; n],
        None => {
            let mut peak = vec![0.0f64; n];
            let mut at = JointTargets::new(n);
            for k in 0..=1000 {
                reference.eval(sm.t_end * k as f64 / 1000.0, &mut at);
                for i in 0..n {
                    peak[i] = peak[i].max(at.q[i].abs());
                }
            }
            peak.iter().map(|m| (0.02 * m).max(1e-9)).collect()
        }
    };
    let band = bands.iter().copied().fold(0.0, f64::max);
    Ok((timing, sim_rules::horizon(sm, band), bands))
}

/// Continuous mode: every sensor key at its exact value.
fn check_no_sensor_models(s: &ArmSensorSpec) -> Result<(), FieldError> {
    let refuse = |key: &str, v: String| {
        Err(FieldError::new(
            format!("sensor.{key}"),
            v,
            "sensor models act at samples: only allowed in sampled mode",
        ))
    };
    match &s.encoder_counts {
        Some(EachSpec::All(c)) if *c != 0.0 => return refuse("encoder_counts", c.to_string()),
        Some(EachSpec::Each(v)) if v.iter().any(|&x| x != 0.0) => {
            return refuse("encoder_counts", format!("{v:?}"))
        }
        _ => {}
    }
    for (key, v) in [
        ("noise_std_q", &s.noise_std_q),
        ("noise_std_dq", &s.noise_std_dq),
    ] {
        if let Some(v) = v.as_ref().filter(|v| v.iter().any(|&x| x != 0.0)) {
            return refuse(key, format!("{v:?}"));
        }
    }
    if s.velocity != VelocitySpec::Exact {
        return refuse("velocity", format!("{:?}", s.velocity).to_lowercase());
    }
    if let Some(f) = s.velocity_cutoff_hz {
        return refuse("velocity_cutoff_hz", f.to_string());
    }
    Ok(())
}

/// `[sensor]` in sampled mode.
fn resolve_sensor(s: &ArmSensorSpec, pl: &ArmPlantPlan, ts: f64) -> Result<ArmSensor, FieldError> {
    let n = pl.joint_names.len();
    let per_joint = |key: &str, v: &Option<Vec<f64>>| -> Result<Vec<f64>, FieldError> {
        match v {
            Some(v) => {
                let path = format!("sensor.{key}");
                len(&path, v, n, "one per joint")?;
                each(&path, v, non_negative)?;
                Ok(v.clone())
            }
            None => Ok(vec![0.0; n]),
        }
    };
    let counts = match &s.encoder_counts {
        Some(c) => each_of("sensor.encoder_counts", c, n, "one per joint", non_negative)?,
        None => vec![0.0; n],
    };
    let quantum = counts
        .iter()
        .zip(&pl.joint_types)
        .map(|(&c, t)| ArmSensor::quantum_of(c, *t == JointType::Revolute))
        .collect();
    let velocity = match (s.velocity, s.velocity_cutoff_hz) {
        (VelocitySpec::Filter, Some(f)) => {
            positive("sensor.velocity_cutoff_hz", f)?;
            if f >= 0.5 / ts {
                return Err(FieldError::new(
                    "sensor.velocity_cutoff_hz",
                    f,
                    format!(
                        "must be below the Nyquist frequency 1/(2 T_s) = {} Hz",
                        0.5 / ts
                    ),
                ));
            }
            Velocity::Filter { cutoff_hz: f }
        }
        (VelocitySpec::Filter, None) => {
            return Err(FieldError::new(
                "sensor.velocity_cutoff_hz",
                "(missing)",
                "required with velocity = \"filter\"",
            ))
        }
        (_, Some(f)) => {
            return Err(FieldError::new(
                "sensor.velocity_cutoff_hz",
                f,
                "only used with velocity = \"filter\"",
            ))
        }
        (VelocitySpec::Exact, None) => Velocity::Exact,
        (VelocitySpec::Difference, None) => Velocity::Difference,
    };
    Ok(ArmSensor {
        quantum,
        velocity,
        noise_q: per_joint("noise_std_q", &s.noise_std_q)?,
        noise_dq: per_joint("noise_std_dq", &s.noise_std_dq)?,
        seed: s.seed,
    })
}
