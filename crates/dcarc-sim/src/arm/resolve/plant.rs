//! `[plant]` of a manipulator scenario: the nominal, true and bounding
//! parameters (friction, rotor inertia, payload, overrides by name), the box,
//! the Monte-Carlo draw of the truth, the payload change, the initial state,
//! the disturbances and the joint ranges — in that order, so that the first
//! broken rule is the first one met.

use super::model::LoadedModel;
use super::payload::{payload_change_params, payload_params, write_payload};
use super::values::{named, param_index};
use crate::arm::plan::{defaults, ArmPlantPlan, PayloadChange, RandomizedTruth};
use crate::arm::scenario::ArmPlantSpec;
use crate::error::FieldError;
use crate::noise::DisturbanceSpec;
use crate::rules::*;
use dcarc_rbd::ParamName;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The parameters' and joints' names of the loaded model.
struct Names {
    params: Vec<String>,
    joints: Vec<String>,
}

/// `[plant]`: the true, nominal and bounding parameters, friction, payload,
/// disturbance, initial state (q0/dq0 left empty for the reference's default,
/// which the caller fills once the reference is validated).
pub(super) fn resolve_plant(
    pl: &ArmPlantSpec,
    loaded: &LoadedModel,
    t_end: f64,
) -> Result<ArmPlantPlan, FieldError> {
    let dynamics = loaded.model.dynamics();
    let names = Names {
        params: dynamics.param_names(),
        joints: dynamics.joint_names(),
    };
    let joint_types = dynamics.joint_types();
    let Nominal {
        nominal,
        coulomb,
        change,
    } = nominal(pl, loaded, &names, t_end)?;
    let mut theta = nominal.clone();
    let truth_overrides = truth(pl, &names)?;
    for &(j, v) in &truth_overrides {
        theta[j] = v;
    }
    let (lo, hi) = parameter_box(pl, &names, &nominal, &theta)?;
    let randomized = randomize(pl, &names, &lo, &hi, &mut theta)?;
    let payload_change = change.map(|(t, params)| {
        let mut after = theta.clone();
        write_payload(&names.params, &mut after, &params);
        let outside = (0..after.len())
            .filter(|&j| !(after[j] >= lo[j] && after[j] <= hi[j]))
            .map(|j| names.params[j].clone())
            .collect();
        PayloadChange {
            t,
            theta: after,
            outside_box: outside,
        }
    });
    let start = initial_state(pl, loaded, names.joints.len())?;
    Ok(ArmPlantPlan {
        joint_names: names.joints,
        joint_types,
        param_names: names.params,
        theta,
        randomized,
        nominal,
        theta_min: lo,
        theta_max: hi,
        payload_change,
        q0: start.q0,
        dq0: start.dq0,
        disturbance: start.disturbance,
        delta: start.delta,
        joint_ranges: start.joint_ranges,
        coulomb,
        gravity: pl.gravity.unwrap_or(defaults::GRAVITY),
    })
}

/// The nominal θ_0 and what is stated with it.
struct Nominal {
    /// The model's values with the stated friction, rotor inertia, payload
    /// and `plant.nominal` overrides.
    nominal: Vec<f64>,
    /// The Coulomb columns, `(joint, parameter)`.
    coulomb: Vec<(usize, usize)>,
    /// The payload change of `[plant.payload.change]`: its time and 10 parameters.
    change: Option<(f64, [f64; 10])>,
}

/// [`Nominal`] of `[plant]` (the payload change's parameters checked here).
fn nominal(
    pl: &ArmPlantSpec,
    loaded: &LoadedModel,
    names: &Names,
    t_end: f64,
) -> Result<Nominal, FieldError> {
    let (names, joint_names) = (&names.params, &names.joints);
    let n = joint_names.len();
    let mut nominal = loaded.nominal.clone();
    // Friction and rotor inertia: the stated true values replace the nominal ones.
    let coulomb: Vec<(usize, usize)> = (0..n)
        .filter_map(|i| {
            let name = format!("joint{}.f_c", i + 1);
            names.iter().position(|x| *x == name).map(|j| (i, j))
        })
        .collect();
    if let Some(f) = &pl.friction {
        for (key, v) in [("f_v", &f.f_v), ("f_c", &f.f_c)] {
            if let Some(v) = v {
                let path = format!("plant.friction.{key}");
                len(&path, v, n, "one per joint")?;
                each(&path, v, non_negative)?;
                for (i, &x) in v.iter().enumerate() {
                    let name = format!("joint{}.{key}", i + 1);
                    if let Some(j) = names.iter().position(|y| *y == name) {
                        nominal[j] = x;
                    }
                }
            }
        }
    }
    if let Some(ia) = &pl.rotor_inertia {
        len("plant.rotor_inertia", ia, n, "one per joint")?;
        each("plant.rotor_inertia", ia, non_negative)?;
        for (i, &x) in ia.iter().enumerate() {
            let name = format!("{}.I_a", joint_names[i]);
            let alt = format!("joint{}.I_a", i + 1);
            if let Some(j) = names.iter().position(|y| *y == name || *y == alt) {
                nominal[j] = x;
            }
        }
    }
    let mut payload_change = None;
    if let Some(pay) = &pl.payload {
        let params = payload_params(pay, "plant.payload")?;
        write_payload(names, &mut nominal, &params);
        if let Some(c) = &pay.change {
            let after = payload_change_params(c)?;
            if !(c.t > 0.0 && c.t < t_end) {
                return Err(FieldError::new(
                    "plant.payload.change.t",
                    c.t,
                    format!("must lie inside (0, t_end) = (0, {t_end})"),
                ));
            }
            payload_change = Some((c.t, after));
        }
    }
    for (name, &v) in &pl.nominal {
        let path = named("plant.nominal", name);
        let j = param_index(names, name, &path)?;
        finite(&path, v)?;
        nominal[j] = v;
    }
    Ok(Nominal {
        nominal,
        coulomb,
        change: payload_change,
    })
}

/// The truth's overrides by name (`plant.theta`): `(parameter, value)`.
fn truth(pl: &ArmPlantSpec, names: &Names) -> Result<Vec<(usize, f64)>, FieldError> {
    let names = &names.params;
    let mut truth_overrides = Vec::new();
    for (name, &v) in &pl.theta {
        let path = named("plant.theta", name);
        let j = param_index(names, name, &path)?;
        finite(&path, v)?;
        truth_overrides.push((j, v));
    }
    Ok(truth_overrides)
}

/// The key that set parameter `j`'s bounds (`name`: `theta_min` or `theta_max`).
fn box_key(pl: &ArmPlantSpec, names: &[String], name: &str, j: usize) -> String {
    if pl.param_box.contains_key(&names[j]) {
        named("plant.box", &names[j])
    } else if pl.theta_min.is_some() {
        format!("plant.{name}[{j}]")
    } else {
        "plant.box_relative".into()
    }
}

/// The box `[θ_min, θ_max]` (absolute, relative to θ_0, per parameter by
/// name), each bound ordered and holding the truth.
fn parameter_box(
    pl: &ArmPlantSpec,
    names: &Names,
    nominal: &[f64],
    theta: &[f64],
) -> Result<(Vec<f64>, Vec<f64>), FieldError> {
    let names = &names.params;
    let p = names.len();
    let (mut lo, mut hi) = match (&pl.theta_min, &pl.theta_max) {
        (Some(a), Some(b)) => {
            len("plant.theta_min", a, p, "one per parameter")?;
            len("plant.theta_max", b, p, "one per parameter")?;
            each("plant.theta_min", a, finite)?;
            each("plant.theta_max", b, finite)?;
            if pl.box_relative.is_some() {
                return Err(FieldError::new(
                    "plant.box_relative",
                    pl.box_relative.unwrap_or_default(),
                    "give either an absolute box (theta_min, theta_max) or box_relative, not both",
                ));
            }
            (a.clone(), b.clone())
        }
        (Some(_), None) => {
            return Err(FieldError::new(
                "plant.theta_max",
                "(missing)",
                "required with plant.theta_min",
            ))
        }
        (None, Some(_)) => {
            return Err(FieldError::new(
                "plant.theta_min",
                "(missing)",
                "required with plant.theta_max",
            ))
        }
        (None, None) => {
            let r =
                match pl.box_relative {
                    Some(r) => {
                        non_negative("plant.box_relative", r)?;
                        r
                    }
                    None if !pl.param_box.is_empty() => 0.0,
                    None => return Err(FieldError::new(
                        "plant.box_relative",
                        "(missing)",
                        "the parameter box is required: give plant.theta_min and plant.theta_max, \
                         plant.box_relative, or per-parameter bounds in plant.box",
                    )),
                };
            let lo = nominal.iter().map(|v| v - r * v.abs()).collect();
            let hi = nominal.iter().map(|v| v + r * v.abs()).collect();
            (lo, hi)
        }
    };
    for (name, b) in &pl.param_box {
        let path = named("plant.box", name);
        let j = param_index(names, name, &path)?;
        finite(&format!("{path}[0]"), b[0])?;
        finite(&format!("{path}[1]"), b[1])?;
        lo[j] = b[0];
        hi[j] = b[1];
    }
    for j in 0..p {
        let key = |name: &str| box_key(pl, names, name, j);
        if lo[j] > hi[j] {
            return Err(FieldError::new(
                key("theta_min"),
                lo[j],
                format!(
                    "the lower bound of {} must be <= its upper bound {} (θ_min <= θ_max; equal holds it known)",
                    names[j], hi[j]
                ),
            ));
        }
        if !(theta[j] >= lo[j] && theta[j] <= hi[j]) {
            let path = if pl.theta.contains_key(&names[j]) {
                named("plant.theta", &names[j])
            } else {
                key("theta_min")
            };
            let what = if pl.theta.contains_key(&names[j]) {
                "the true value"
            } else {
                "the true (nominal) value"
            };
            return Err(FieldError::new(
                path,
                theta[j],
                format!(
                    "{what} of {} must lie in its box [{}, {}] (the theorems assume θ in the box)",
                    names[j], lo[j], hi[j]
                ),
            ));
        }
    }
    Ok((lo, hi))
}

/// The Monte-Carlo draw of the truth (`plant.randomize`), after the overrides
/// so that the payload change starts from it; `theta` is drawn in place.
fn randomize(
    pl: &ArmPlantSpec,
    names: &Names,
    lo: &[f64],
    hi: &[f64],
    theta: &mut [f64],
) -> Result<Option<RandomizedTruth>, FieldError> {
    let names = &names.params;
    let p = names.len();
    Ok(match &pl.randomize {
        None => None,
        Some(r) => {
            let path = "plant.randomize.scale";
            if !(r.scale.is_finite() && (0.0..1.0).contains(&r.scale)) {
                return Err(FieldError::new(
                    path,
                    r.scale,
                    "must be finite and in [0, 1) (every factor is drawn in \
                     [1 - scale, 1 + scale], which must stay positive)",
                ));
            }
            let factors = truth_factors(names, r.seed, r.scale);
            // The extremes: the box is convex, so θ_j s for every s in
            // [1 − scale, 1 + scale] is in it when both ends are (to rounding).
            for j in (0..p).filter(|&j| !is_payload(&names[j])) {
                let (a, b) = (theta[j] * (1.0 - r.scale), theta[j] * (1.0 + r.scale));
                let (a, b) = (a.min(b), a.max(b));
                let tol = 1e-12 * theta[j].abs();
                let (low_ok, high_ok) = (a >= lo[j] - tol, b <= hi[j] + tol);
                if !(low_ok && high_ok) {
                    return Err(FieldError::new(
                        path,
                        r.scale,
                        format!(
                            "{} = {} times 1 ± {} ranges over [{a}, {b}], which leaves its box \
                             [{}, {}] (set by {}): every seed must give a θ in the box; \
                             lower the scale or widen the box",
                            names[j],
                            theta[j],
                            r.scale,
                            lo[j],
                            hi[j],
                            box_key(pl, names, if low_ok { "theta_max" } else { "theta_min" }, j)
                        ),
                    ));
                }
            }
            for j in 0..p {
                theta[j] = (theta[j] * factors[j]).clamp(lo[j], hi[j]);
            }
            Some(RandomizedTruth {
                seed: r.seed,
                scale: r.scale,
                factors,
            })
        }
    })
}

/// The plant's start and its surroundings: `q(0)`, `q̇(0)` (empty: the
/// reference's), the disturbances, the δ_i told to the controller and the
/// joint ranges the design samples.
struct Start {
    q0: Vec<f64>,
    dq0: Vec<f64>,
    disturbance: Vec<DisturbanceSpec>,
    delta: Vec<f64>,
    joint_ranges: Vec<[f64; 2]>,
}

/// [`Start`] of `[plant]` for `n` joints.
fn initial_state(pl: &ArmPlantSpec, loaded: &LoadedModel, n: usize) -> Result<Start, FieldError> {
    let q0 = match &pl.q0 {
        Some(q) => {
            len("plant.q0", q, n, "one per joint")?;
            each("plant.q0", q, finite)?;
            q.clone()
        }
        None => Vec::new(),
    };
    let dq0 = match &pl.dq0 {
        Some(q) => {
            len("plant.dq0", q, n, "one per joint")?;
            each("plant.dq0", q, finite)?;
            q.clone()
        }
        None => Vec::new(),
    };
    let disturbance = match &pl.disturbance {
        Some(d) => {
            if d.len() != n {
                return Err(FieldError::new(
                    "plant.disturbance",
                    format!("({} entries)", d.len()),
                    format!("must have {n} entries (one per joint)"),
                ));
            }
            for (i, x) in d.iter().enumerate() {
                x.validate(&format!("plant.disturbance[{i}]"))?;
            }
            d.clone()
        }
        None => vec![DisturbanceSpec::Zero {}; n],
    };
    let delta = match &pl.delta {
        Some(d) => {
            len("plant.delta", d, n, "one per joint")?;
            each("plant.delta", d, non_negative)?;
            d.clone()
        }
        None => disturbance.iter().map(|d| d.bound()).collect(),
    };
    let joint_ranges = match &pl.joint_ranges {
        Some(r) => {
            if r.len() != n {
                return Err(FieldError::new(
                    "plant.joint_ranges",
                    format!("({} ranges)", r.len()),
                    format!("must have {n} entries (one per joint)"),
                ));
            }
            for (i, x) in r.iter().enumerate() {
                if !(x[0].is_finite() && x[1].is_finite() && x[0] < x[1]) {
                    return Err(FieldError::new(
                        format!("plant.joint_ranges[{i}]"),
                        format!("{x:?}"),
                        "must be [lower, upper] with finite lower < upper",
                    ));
                }
            }
            r.clone()
        }
        None => loaded
            .limits
            .iter()
            .map(|l| l.unwrap_or(defaults::CONTINUOUS_RANGE))
            .collect(),
    };
    Ok(Start {
        q0,
        dq0,
        disturbance,
        delta,
        joint_ranges,
    })
}

/// `true` for a `payload.*` parameter (never randomized).
fn is_payload(name: &str) -> bool {
    matches!(name.parse::<ParamName>(), Ok(ParamName::Payload(_)))
}

/// The factors of `plant.randomize` (see [`RandomizeSpec`](super::scenario::RandomizeSpec)):
/// from a ChaCha8 stream seeded by `seed`, in parameter order, one
/// `U[1 − scale, 1 + scale]` draw per moving link (at its first parameter,
/// shared by its 10) and one per other parameter; 1 for the payload's.
fn truth_factors(names: &[String], seed: u64, scale: f64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut draw = || 1.0 - scale + 2.0 * scale * rng.random::<f64>();
    let mut links: Vec<(usize, f64)> = Vec::new();
    names
        .iter()
        .map(|name| match name.parse::<ParamName>() {
            Ok(ParamName::Payload(_)) => 1.0,
            Ok(ParamName::Link { link, .. }) => match links.iter().find(|(k, _)| *k == link) {
                Some(&(_, s)) => s,
                None => {
                    let s = draw();
                    links.push((link, s));
                    s
                }
            },
            _ => draw(),
        })
        .collect()
}
