//! The rules of a manipulator scenario and its resolution into an
//! [`ArmPlan`]: one function per table, with the helpers of
//! [`crate::rules`], so that every rule names the key, the value and the
//! rule, as for single-input scenarios. A name that is not a parameter (or
//! a frame) gets the closest known one ("did you mean").

use super::model::{JointType, LinearAxis};
use super::plan::{
    defaults, ArmControllerPlan, ArmModelKind, ArmPlan, ArmPlantPlan, ArmSampling, ArmTiming,
    PayloadChange, RandomizedTruth, ZetaPlan,
};
use super::reference::{self, ArmReference, JointTargets};
use super::scenario::{
    ArmControllerSpec, ArmLawKind, ArmPlantSpec, ArmScenario, ArmSensorSpec, EachSpec, GainSpec,
    InlineJointSpec, PayloadChangeSpec, PayloadSpec, VelocitySpec, ZetaSpec,
};
use super::sensor::{ArmSensor, Velocity};
use crate::error::FieldError;
use crate::plan::{defaults as sim_defaults, Mode, PhiDSource};
use crate::rules::*;
use crate::scenario::simulation as sim_rules;
use crate::scenario::source::closest;
use crate::scenario::{RobustFormSpec, ScenarioError};
use dcarc::RobustForm;
use dcarc_rbd::ParamName;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::{Path, PathBuf};

/// What a model source gives the resolver besides the model itself.
#[derive(Debug, Clone)]
pub struct LoadedModel {
    /// The model.
    pub model: ArmModelKind,
    /// The nominal θ_0 (the URDF's inertial values, friction from `<dynamics>`).
    pub nominal: Vec<f64>,
    /// Joint limits `[lower, upper]` where the URDF states them.
    pub limits: Vec<Option<[f64; 2]>>,
    /// Every frame a payload may be attached to.
    pub frames: Vec<String>,
}

/// How the resolver obtains a URDF model (`dcarc_rbd::urdf` in the build
/// that has it): from the URDF path, the tip link, gravity, whether to add
/// friction columns (with their `v_c`), rotor inertia columns and a payload frame.
pub struct UrdfRequest<'a> {
    /// The URDF file.
    pub path: &'a Path,
    /// The tip link (`plant.tip`).
    pub tip: Option<&'a str>,
    /// Gravity.
    pub gravity: [f64; 3],
    /// Add the friction columns (viscous `f_v`, Coulomb `f_c`).
    pub friction: bool,
    /// The Coulomb velocity scales `v_c` (positive; `None`: 0.01 for every joint).
    pub v_c: Option<Vec<f64>>,
    /// Add the rotor inertia columns.
    pub rotor_inertia: bool,
    /// The payload frame, to add the payload's 10 columns.
    pub payload_frame: Option<&'a str>,
}

/// Loads a URDF model; `Err` is the rule broken, worded for `plant.urdf`.
pub type UrdfLoader = fn(&UrdfRequest<'_>) -> Result<LoadedModel, String>;

impl ArmScenario {
    /// Resolves the scenario, reading a URDF relative to `base` (the
    /// directory of the scenario file) with `urdf`.
    pub fn resolve(&self, base: &Path, urdf: UrdfLoader) -> Result<ArmPlan, FieldError> {
        let t_end = self.simulation.t_end;
        let loaded = load_model(&self.plant, base, urdf)?;
        let n = loaded.model.joints_of();
        let plant = resolve_plant(&self.plant, &loaded, t_end)?;
        reference::validate(&self.reference, n, t_end)?;
        // q(0), q̇(0) default to the reference at 0.
        let r = ArmReference::build(&self.reference, n);
        let mut at0 = JointTargets::new(n);
        r.eval(0.0, &mut at0);
        let mut plant = plant;
        if plant.q0.is_empty() {
            plant.q0 = at0.q.clone();
        }
        if plant.dq0.is_empty() {
            plant.dq0 = at0.dq.clone();
        }
        let controller = resolve_controller(&self.controller, &plant)?;
        let (timing, horizon, settle_bands) = resolve_simulation(self, &plant, &controller, &r)?;
        Ok(ArmPlan {
            name: self.name.clone(),
            description: self.description.clone(),
            model: loaded.model,
            plant,
            reference: self.reference.clone(),
            controller,
            timing,
            horizon,
            settle_bands,
        })
    }
}

impl ArmModelKind {
    fn joints_of(&self) -> usize {
        self.dynamics().joint_names().len()
    }
}

/// Parses and resolves a manipulator scenario document; `base` is the
/// directory URDF paths are relative to. Errors carry the snippet of
/// their key ([`ScenarioError::located`]).
pub fn plan_from_str(text: &str, base: &Path, urdf: UrdfLoader) -> Result<ArmPlan, ScenarioError> {
    let s: ArmScenario = crate::scenario::parse_toml(text)?;
    s.resolve(base, urdf)
        .map_err(|e| ScenarioError::from(e).located(text))
}

/// The number of joints the model of a manipulator `[plant]` table has (its
/// URDF read relative to `base`, or 1 for an inline joint), for callers that
/// build a document around a plant and need a reference of the right size
/// (the Python `ArmController(**kwargs)`). `None` when the table does not
/// load: the full [`plan_from_str`] of the document then reports why, with
/// its key path.
pub fn plant_joints(plant: &toml::Table, base: &Path, urdf: UrdfLoader) -> Option<usize> {
    let spec: ArmPlantSpec = toml::Value::Table(plant.clone()).try_into().ok()?;
    load_model(&spec, base, urdf)
        .ok()
        .map(|m| m.model.joints_of())
}

/// Reads, parses and resolves a manipulator scenario file.
pub fn plan_from_file(path: &Path, urdf: UrdfLoader) -> Result<ArmPlan, ScenarioError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| ScenarioError::Io(format!("{}: {e}", path.display())))?;
    let base = path
        .parent()
        .map_or_else(|| PathBuf::from("."), Path::to_path_buf);
    plan_from_str(&text, &base, urdf)
}

/// `true` when a TOML document is a manipulator scenario (`[plant] kind = "manipulator"`).
pub fn is_manipulator(text: &str) -> bool {
    text.parse::<toml::Table>().ok().is_some_and(|doc| {
        doc.get("plant")
            .and_then(|p| p.get("kind"))
            .and_then(|k| k.as_str())
            == Some("manipulator")
    })
}

// ---------------------------------------------------------------------------
// [plant]
// ---------------------------------------------------------------------------

/// The model: the URDF (via `urdf`) or the inline joint.
fn load_model(pl: &ArmPlantSpec, base: &Path, urdf: UrdfLoader) -> Result<LoadedModel, FieldError> {
    let gravity = pl.gravity.unwrap_or(defaults::GRAVITY);
    for (i, g) in gravity.iter().enumerate() {
        finite(&format!("plant.gravity[{i}]"), *g)?;
    }
    match (&pl.urdf, &pl.joint) {
        (Some(_), Some(_)) => Err(FieldError::new(
            "plant.joint",
            "(given)",
            "give either plant.urdf or an inline [plant.joint], not both",
        )),
        (None, None) => Err(FieldError::new(
            "plant.urdf",
            "(missing)",
            "a manipulator needs a URDF (plant.urdf) or one inline joint ([plant.joint])",
        )),
        (None, Some(j)) => {
            if let Some(t) = &pl.tip {
                return Err(FieldError::new(
                    "plant.tip",
                    format!("{t:?}"),
                    "only used with plant.urdf (an inline joint is its own tip)",
                ));
            }
            inline_model(pl, j, gravity)
        }
        (Some(file), None) => {
            let path = base.join(file);
            let v_c = pl.friction.as_ref().and_then(|f| f.v_c.clone());
            if let Some(v) = &v_c {
                each("plant.friction.v_c", v, positive)?;
            }
            let req = UrdfRequest {
                path: &path,
                tip: pl.tip.as_deref(),
                gravity,
                friction: pl.friction.is_some(),
                v_c: v_c.clone(),
                rotor_inertia: pl.rotor_inertia.is_some(),
                payload_frame: pl.payload.as_ref().map(|p| p.frame.as_str()),
            };
            let loaded = urdf(&req).map_err(|rule| {
                // An unknown tip or payload frame is that key's error.
                if let (Some(p), Some(rest)) = (&pl.payload, rule.strip_prefix("frame: ")) {
                    return FieldError::new("plant.payload.frame", format!("{:?}", p.frame), rest);
                }
                if let (Some(t), Some(rest)) = (&pl.tip, rule.strip_prefix("tip: ")) {
                    return FieldError::new("plant.tip", format!("{t:?}"), rest);
                }
                FieldError::new("plant.urdf", format!("{file:?}"), rule)
            })?;
            if let Some(v) = &v_c {
                len(
                    "plant.friction.v_c",
                    v,
                    loaded.model.joints_of(),
                    "one per joint",
                )?;
            }
            Ok(loaded)
        }
    }
}

/// `v_c` of `n` joints (default 0.01), each > 0.
fn v_c(v: Option<&[f64]>, n: usize) -> Result<Vec<f64>, FieldError> {
    match v {
        Some(v) => {
            len("plant.friction.v_c", v, n, "one per joint")?;
            each("plant.friction.v_c", v, positive)?;
            Ok(v.to_vec())
        }
        None => Ok(vec![defaults::V_C; n]),
    }
}

/// The inline linear axis of `[plant.joint]`.
fn inline_model(
    pl: &ArmPlantSpec,
    j: &InlineJointSpec,
    gravity: [f64; 3],
) -> Result<LoadedModel, FieldError> {
    positive("plant.joint.mass", j.mass)?;
    let axis = j.axis.unwrap_or([1.0, 0.0, 0.0]);
    for (i, a) in axis.iter().enumerate() {
        finite(&format!("plant.joint.axis[{i}]"), *a)?;
    }
    let norm = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
    if norm.is_nan() || norm <= 0.0 {
        return Err(FieldError::new(
            "plant.joint.axis",
            format!("{axis:?}"),
            "must not be the zero vector",
        ));
    }
    let range_ok = j.range[0].is_finite() && j.range[1].is_finite() && j.range[0] < j.range[1];
    if !range_ok {
        return Err(FieldError::new(
            "plant.joint.range",
            format!("{:?}", j.range),
            "must be [lower, upper] with finite lower < upper",
        ));
    }
    if pl.rotor_inertia.is_some() {
        return Err(FieldError::new(
            "plant.rotor_inertia",
            "(given)",
            "not used by an inline joint: a linear axis's moving mass (plant.joint.mass) includes it",
        ));
    }
    if let Some(p) = &pl.payload {
        return Err(FieldError::new(
            "plant.payload.frame",
            format!("{:?}", p.frame),
            "an inline joint has no frames: add the payload's mass to plant.joint.mass \
             (or describe the arm in a URDF)",
        ));
    }
    if let Some(r) = &pl.joint_ranges {
        return Err(FieldError::new(
            "plant.joint_ranges",
            format!("{r:?}"),
            "an inline joint's range is plant.joint.range",
        ));
    }
    let friction_vc = match &pl.friction {
        Some(f) => Some(v_c(f.v_c.as_deref(), 1)?[0]),
        None => None,
    };
    let (pitch, harmonics, sin, cos) = match &j.cogging {
        None => (1.0, Vec::new(), Vec::new(), Vec::new()),
        Some(c) => {
            positive("plant.joint.cogging.pitch", c.pitch)?;
            if c.harmonics.is_empty() {
                return Err(FieldError::new(
                    "plant.joint.cogging.harmonics",
                    "[]",
                    "needs at least one harmonic",
                ));
            }
            for (i, &k) in c.harmonics.iter().enumerate() {
                if k == 0 || c.harmonics[..i].contains(&k) {
                    return Err(FieldError::new(
                        format!("plant.joint.cogging.harmonics[{i}]"),
                        k,
                        "harmonics must be distinct and >= 1",
                    ));
                }
            }
            let h = c.harmonics.len();
            len("plant.joint.cogging.sin", &c.sin, h, "one per harmonic")?;
            each("plant.joint.cogging.sin", &c.sin, finite)?;
            let cos = c.cos.clone().unwrap_or_else(|| vec![0.0; h]);
            len("plant.joint.cogging.cos", &cos, h, "one per harmonic")?;
            each("plant.joint.cogging.cos", &cos, finite)?;
            (c.pitch, c.harmonics.clone(), c.sin.clone(), cos)
        }
    };
    let gravity_along = (gravity[0] * axis[0] + gravity[1] * axis[1] + gravity[2] * axis[2]) / norm;
    let ax = LinearAxis {
        gravity_along,
        friction_vc,
        pitch,
        harmonics,
    };
    // Nominal: the stated values (friction: 0 unless [plant.friction] says).
    let mut nominal = vec![j.mass];
    if friction_vc.is_some() {
        nominal.extend([0.0, 0.0]);
    }
    for (s, c) in sin.iter().zip(&cos) {
        nominal.extend([*s, *c]);
    }
    Ok(LoadedModel {
        model: ArmModelKind::Axis(ax),
        nominal,
        limits: vec![Some(j.range)],
        frames: Vec::new(),
    })
}

/// The index of parameter `name` at `path`, or the error naming the closest one.
fn param_index(names: &[String], name: &str, path: &str) -> Result<usize, FieldError> {
    names.iter().position(|n| n == name).ok_or_else(|| {
        let hint = match closest(name, names.iter().map(String::as_str)) {
            Some(k) => format!("did you mean `{k}`?"),
            None => format!(
                "the parameters are {}",
                names
                    .iter()
                    .take(12)
                    .map(|n| format!("`{n}`"))
                    .collect::<Vec<_>>()
                    .join(", ")
                    + if names.len() > 12 { ", …" } else { "" }
            ),
        };
        FieldError::new(
            path,
            format!("{name:?}"),
            format!("not a parameter of this arm; {hint}"),
        )
    })
}

/// `path."name"`: the key path of a name-keyed entry.
fn named(path: &str, name: &str) -> String {
    format!("{path}.\"{name}\"")
}

/// `[plant]`: the true, nominal and bounding parameters, friction, payload,
/// disturbance, initial state (q0/dq0 left empty for the reference's default).
fn resolve_plant(
    pl: &ArmPlantSpec,
    loaded: &LoadedModel,
    t_end: f64,
) -> Result<ArmPlantPlan, FieldError> {
    let dynamics = loaded.model.dynamics();
    let names = dynamics.param_names();
    let joint_names = dynamics.joint_names();
    let joint_types = dynamics.joint_types();
    let (n, p) = (joint_names.len(), names.len());
    let mut nominal = loaded.nominal.clone();
    // Friction and rotor inertia: the stated true values replace the nominal ones.
    let coulomb: Vec<(usize, usize)> = (0..n)
        .filter_map(|i| {
            let name = format!("joint{}.f_c", i + 1);
            names.iter().position(|x| *x == name).map(|j| (i, j))
        })
        .collect();
    let mut truth_overrides: Vec<(usize, f64)> = Vec::new();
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
        write_payload(&names, &mut nominal, &params);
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
    // Nominal overrides, then the truth: nominal + the truth's overrides.
    for (name, &v) in &pl.nominal {
        let path = named("plant.nominal", name);
        let j = param_index(&names, name, &path)?;
        finite(&path, v)?;
        nominal[j] = v;
    }
    let mut theta = nominal.clone();
    for (name, &v) in &pl.theta {
        let path = named("plant.theta", name);
        let j = param_index(&names, name, &path)?;
        finite(&path, v)?;
        truth_overrides.push((j, v));
    }
    for &(j, v) in &truth_overrides {
        theta[j] = v;
    }
    // The box.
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
        let j = param_index(&names, name, &path)?;
        finite(&format!("{path}[0]"), b[0])?;
        finite(&format!("{path}[1]"), b[1])?;
        lo[j] = b[0];
        hi[j] = b[1];
    }
    // The key that set parameter j's bounds.
    let box_key = |name: &str, j: usize| -> String {
        if pl.param_box.contains_key(&names[j]) {
            named("plant.box", &names[j])
        } else if pl.theta_min.is_some() {
            format!("plant.{name}[{j}]")
        } else {
            "plant.box_relative".into()
        }
    };
    for j in 0..p {
        let key = |name: &str| box_key(name, j);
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
    // The Monte-Carlo draw of the truth (after the overrides, so the payload
    // change below starts from it).
    let randomized = match &pl.randomize {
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
            let factors = truth_factors(&names, r.seed, r.scale);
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
                            box_key(if low_ok { "theta_max" } else { "theta_min" }, j)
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
    };
    let payload_change = match payload_change {
        None => None,
        Some((t, params)) => {
            let mut after = theta.clone();
            write_payload(&names, &mut after, &params);
            let outside = (0..p)
                .filter(|&j| !(after[j] >= lo[j] && after[j] <= hi[j]))
                .map(|j| names[j].clone())
                .collect();
            Some(PayloadChange {
                t,
                theta: after,
                outside_box: outside,
            })
        }
    };
    // Initial state.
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
        None => vec![crate::noise::DisturbanceSpec::Zero {}; n],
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
    Ok(ArmPlantPlan {
        joint_names,
        joint_types,
        param_names: names,
        theta,
        randomized,
        nominal,
        theta_min: lo,
        theta_max: hi,
        payload_change,
        q0,
        dq0,
        disturbance,
        delta,
        joint_ranges,
        coulomb,
        gravity: pl.gravity.unwrap_or(defaults::GRAVITY),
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

/// The payload's 10 parameters from `mass`/`com`/`inertia` or `params` at `path`.
fn payload_inertia(
    mass: Option<f64>,
    com: Option<[f64; 3]>,
    inertia: Option<[f64; 6]>,
    params: Option<[f64; 10]>,
    path: &str,
) -> Result<[f64; 10], FieldError> {
    if let Some(p) = params {
        if mass.is_some() || com.is_some() || inertia.is_some() {
            return Err(FieldError::new(
                format!("{path}.params"),
                "(given)",
                "give either params (10 values) or mass/com/inertia, not both",
            ));
        }
        for (i, v) in p.iter().enumerate() {
            finite(&format!("{path}.params[{i}]"), *v)?;
        }
        return Ok(p);
    }
    let m = mass.unwrap_or(0.0);
    non_negative(&format!("{path}.mass"), m)?;
    let c = com.unwrap_or([0.0; 3]);
    for (i, v) in c.iter().enumerate() {
        finite(&format!("{path}.com[{i}]"), *v)?;
    }
    let ic = inertia.unwrap_or([0.0; 6]);
    for (i, v) in ic.iter().enumerate() {
        finite(&format!("{path}.inertia[{i}]"), *v)?;
    }
    // About the frame origin (parallel axis): I_o = I_c + m (cᵀc 1 − c cᵀ),
    // order [xx, xy, yy, xz, yz, zz].
    let (x, y, z) = (c[0], c[1], c[2]);
    Ok([
        m,
        m * x,
        m * y,
        m * z,
        ic[0] + m * (y * y + z * z),
        ic[1] - m * x * y,
        ic[2] + m * (x * x + z * z),
        ic[3] - m * x * z,
        ic[4] - m * y * z,
        ic[5] + m * (x * x + y * y),
    ])
}

fn payload_params(p: &PayloadSpec, path: &str) -> Result<[f64; 10], FieldError> {
    payload_inertia(p.mass, p.com, p.inertia, p.params, path)
}

fn payload_change_params(c: &PayloadChangeSpec) -> Result<[f64; 10], FieldError> {
    finite("plant.payload.change.t", c.t)?;
    payload_inertia(c.mass, c.com, c.inertia, c.params, "plant.payload.change")
}

/// The payload columns' names, in the order of the 10 parameters.
pub const PAYLOAD_NAMES: [&str; 10] = [
    "payload.m",
    "payload.mc_x",
    "payload.mc_y",
    "payload.mc_z",
    "payload.I_xx",
    "payload.I_xy",
    "payload.I_yy",
    "payload.I_xz",
    "payload.I_yz",
    "payload.I_zz",
];

fn write_payload(names: &[String], theta: &mut [f64], params: &[f64; 10]) {
    for (k, pn) in PAYLOAD_NAMES.iter().enumerate() {
        if let Some(j) = names.iter().position(|n| n == pn) {
            theta[j] = params[k];
        }
    }
}

// ---------------------------------------------------------------------------
// [controller]
// ---------------------------------------------------------------------------

/// The laws that read a `[controller]` key other than `law`: the one place
/// these rules live. A key given to a law that does not read it is refused.
const LAW_KEYS: &[(&str, &[ArmLawKind])] = {
    use ArmLawKind::*;
    &[
        ("lambda", &[Passivity, Ac, Dcal, Drc, Arc, Dcarc]),
        ("k_s", &[Passivity, Ac, Dcal, Drc, Arc, Dcarc]),
        ("k_p", &[Pd, Ct, Dcal]),
        ("k_d", &[Pd, Ct]),
        ("k_a", &[Dcal]),
        ("gravity_compensation", &[Pd]),
        ("gamma", &[Ac, Dcal, Arc, Dcarc]),
        ("theta_hat0", &[Ac, Dcal, Arc, Dcarc]),
        ("epsilon", &[Drc, Arc, Dcarc]),
        ("zeta", &[Dcal, Drc, Dcarc]),
        ("zeta_safety", &[Dcal, Drc, Dcarc]),
        ("mu", &[Drc, Dcarc]),
        ("e_max", &[Dcal, Drc, Dcarc]),
        ("bounded", &[Drc, Dcarc]),
    ]
};

/// `true` if `law` reads the `[controller]` key `key`: the law-specific keys
/// as the resolver's own table says, every other key for every law. Studies
/// use it to drop a base scenario's keys that a compared law does not read.
pub fn law_reads(law: ArmLawKind, key: &str) -> bool {
    LAW_KEYS
        .iter()
        .find(|(k, _)| *k == key)
        .is_none_or(|(_, laws)| laws.contains(&law))
}

/// The keys each law requires.
const REQUIRED: &[(&str, &[ArmLawKind])] = {
    use ArmLawKind::*;
    &[
        ("lambda", &[Passivity, Ac, Dcal, Drc, Arc, Dcarc]),
        ("k_s", &[Passivity, Ac, Dcal, Drc, Arc, Dcarc]),
        ("k_p", &[Pd, Ct, Dcal]),
        ("k_d", &[Pd, Ct]),
        ("k_a", &[Dcal]),
        ("gamma", &[Ac, Dcal, Arc, Dcarc]),
        ("epsilon", &[Drc, Arc, Dcarc]),
        ("zeta", &[Dcal, Drc, Dcarc]),
    ]
};

fn laws_named(laws: &[ArmLawKind]) -> String {
    laws.iter()
        .map(|l| format!("{:?}", l.name()))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Refuses a key the law does not read and requires the keys it needs.
fn check_law_keys(c: &ArmControllerSpec) -> Result<(), FieldError> {
    let fields = serde_json::to_value(c).unwrap_or_default();
    let given = |k: &str| fields.get(k).is_some_and(|v| !v.is_null());
    for &(key, laws) in LAW_KEYS {
        if given(key) && !laws.contains(&c.law) {
            return Err(FieldError::new(
                format!("controller.{key}"),
                "(given)",
                format!(
                    "not used by law = {:?} (only by {}): remove it",
                    c.law.name(),
                    laws_named(laws)
                ),
            ));
        }
    }
    if c.robust != RobustFormSpec::Tanh && !c.law.has_guarantee() {
        return Err(FieldError::new(
            "controller.robust",
            "\"quadratic\"",
            format!(
                "not used by law = {:?} (it has no robust term τ_s2): remove it",
                c.law.name()
            ),
        ));
    }
    if c.y_d == PhiDSource::Table && !c.law.desired() {
        return Err(FieldError::new(
            "controller.y_d",
            "\"table\"",
            format!(
                "law = {:?} does not use Y_d (only {} do)",
                c.law.name(),
                laws_named(&[ArmLawKind::Dcal, ArmLawKind::Drc, ArmLawKind::Dcarc])
            ),
        ));
    }
    for &(key, laws) in REQUIRED {
        if laws.contains(&c.law) && !given(key) {
            return Err(FieldError::new(
                format!("controller.{key}"),
                "(missing)",
                format!("required for law = {:?}", c.law.name()),
            ));
        }
    }
    Ok(())
}

/// A per-entry value: `k` entries (one for all, or an array of `k`), each by `rule`.
fn each_of(
    path: &str,
    v: &EachSpec,
    k: usize,
    what: &str,
    rule: fn(&str, f64) -> Result<(), FieldError>,
) -> Result<Vec<f64>, FieldError> {
    match v {
        EachSpec::All(x) => {
            rule(path, *x)?;
            Ok(vec![*x; k])
        }
        EachSpec::Each(xs) => {
            len(path, xs, k, what)?;
            each(path, xs, rule)?;
            Ok(xs.clone())
        }
    }
}

/// A gain as an `n × n` column-major symmetric positive definite matrix
/// (a matrix's symmetric part is used, as the spec says).
fn gain(path: &str, g: &GainSpec, n: usize) -> Result<Vec<f64>, FieldError> {
    let mut m = vec![0.0; n * n];
    match g {
        GainSpec::Scalar(k) => {
            positive(path, *k)?;
            for i in 0..n {
                m[i + n * i] = *k;
            }
        }
        GainSpec::Diagonal(d) => {
            len(path, d, n, "one per joint (a diagonal)")?;
            each(path, d, positive)?;
            for i in 0..n {
                m[i + n * i] = d[i];
            }
        }
        GainSpec::Matrix(rows) => {
            if rows.len() != n || rows.iter().any(|r| r.len() != n) {
                return Err(FieldError::new(
                    path,
                    format!("{rows:?}"),
                    format!("must be {n} rows of {n} entries (an n × n matrix)"),
                ));
            }
            for (i, r) in rows.iter().enumerate() {
                each(&format!("{path}[{i}]"), r, finite)?;
            }
            for i in 0..n {
                for j in 0..n {
                    m[i + n * j] = 0.5 * (rows[i][j] + rows[j][i]);
                }
            }
            let (lo, _) = super::model::eigen_range(&m, n);
            if lo.is_nan() || lo <= 0.0 {
                return Err(FieldError::new(
                    path,
                    format!("{rows:?}"),
                    format!(
                        "its symmetric part must be positive definite (smallest eigenvalue {lo:.6e})"
                    ),
                ));
            }
        }
    }
    Ok(m)
}

/// `[controller]` against the resolved plant.
fn resolve_controller(
    c: &ArmControllerSpec,
    pl: &ArmPlantPlan,
) -> Result<ArmControllerPlan, FieldError> {
    check_law_keys(c)?;
    let (n, p) = (pl.joint_names.len(), pl.param_names.len());
    let lambda = match &c.lambda {
        Some(l) => each_of("controller.lambda", l, n, "one per joint", positive)?,
        None => Vec::new(),
    };
    let k_s = match &c.k_s {
        Some(g) => gain("controller.k_s", g, n)?,
        None => Vec::new(),
    };
    let k_p = match &c.k_p {
        Some(g) => gain("controller.k_p", g, n)?,
        None => Vec::new(),
    };
    let k_d = match &c.k_d {
        Some(g) => gain("controller.k_d", g, n)?,
        None => Vec::new(),
    };
    let k_a = match c.k_a {
        Some(k) => {
            positive("controller.k_a", k)?;
            k
        }
        None => 0.0,
    };
    let gamma = match &c.gamma {
        Some(g) => each_of("controller.gamma", g, p, "one per parameter", non_negative)?,
        None => vec![0.0; p],
    };
    let epsilon = match &c.epsilon {
        Some(e) => each_of("controller.epsilon", e, n, "one per joint", positive)?,
        None => Vec::new(),
    };
    let theta_hat0 = match &c.theta_hat0 {
        Some(t) => {
            len("controller.theta_hat0", t, p, "one per parameter")?;
            each("controller.theta_hat0", t, finite)?;
            let projects = matches!(c.law, ArmLawKind::Arc | ArmLawKind::Dcarc);
            for j in 0..p {
                let inside = t[j] >= pl.theta_min[j] && t[j] <= pl.theta_max[j];
                if projects && !inside {
                    return Err(FieldError::new(
                        format!("controller.theta_hat0[{j}]"),
                        t[j],
                        format!(
                            "θ̂(0) of {} must lie in its box [{}, {}] (the projection keeps θ̂ there)",
                            pl.param_names[j], pl.theta_min[j], pl.theta_max[j]
                        ),
                    ));
                }
                if pl.is_known(j) && t[j] != pl.theta_min[j] {
                    return Err(FieldError::new(
                        format!("controller.theta_hat0[{j}]"),
                        t[j],
                        format!(
                            "{} is held known at {} (θ_min = θ_max): θ̂(0) must equal it",
                            pl.param_names[j], pl.theta_min[j]
                        ),
                    ));
                }
            }
            t.clone()
        }
        None => (0..p)
            .map(|j| pl.nominal[j].clamp(pl.theta_min[j], pl.theta_max[j]))
            .collect(),
    };
    let zeta = match &c.zeta {
        None => ZetaPlan::Unused,
        Some(ZetaSpec::Given(z)) => {
            len(
                "controller.zeta",
                z,
                4,
                "[zeta_1, zeta_2, zeta_3, zeta_4] of (R8)",
            )?;
            each("controller.zeta", z, non_negative)?;
            if c.zeta_safety.is_some() {
                return Err(FieldError::new(
                    "controller.zeta_safety",
                    c.zeta_safety.unwrap_or_default(),
                    "only used with zeta = \"estimate\"",
                ));
            }
            ZetaPlan::Given([z[0], z[1], z[2], z[3]])
        }
        Some(ZetaSpec::Estimate) => {
            let safety = c.zeta_safety.unwrap_or(defaults::ZETA_SAFETY);
            if !(safety.is_finite() && safety >= 1.0) {
                return Err(FieldError::new(
                    "controller.zeta_safety",
                    safety,
                    "must be finite and >= 1 (it multiplies the sampled estimate)",
                ));
            }
            if c.e_max.is_none() {
                return Err(FieldError::new(
                    "controller.e_max",
                    "(missing)",
                    "required with zeta = \"estimate\": the region ‖e‖ <= e_max the ζ of (R8) are fitted on",
                ));
            }
            ZetaPlan::Estimate { safety }
        }
    };
    if let Some(mu) = c.mu {
        positive("controller.mu", mu)?;
    }
    if let Some(e) = c.e_max {
        positive("controller.e_max", e)?;
    }
    let bounded = match &c.bounded {
        Some(names) => {
            let mut v = Vec::new();
            for (i, name) in names.iter().enumerate() {
                let path = format!("controller.bounded[{i}]");
                let j = param_index(&pl.param_names, name, &path)?;
                if super::design::bounded_joint(name).is_none() {
                    return Err(FieldError::new(
                        path,
                        format!("{name:?}"),
                        "only a column with a state-independent bound |Y_ij| <= 1 can go to b_i: \
                         a Coulomb (jointK.f_c) or cogging (jointK.cog_sinH, jointK.cog_cosH) parameter",
                    ));
                }
                if v.contains(&j) {
                    return Err(FieldError::new(path, format!("{name:?}"), "named twice"));
                }
                v.push(j);
            }
            v
        }
        None if c.law == ArmLawKind::Dcarc || c.law == ArmLawKind::Drc => {
            pl.coulomb.iter().map(|&(_, j)| j).collect()
        }
        None => Vec::new(),
    };
    let tau_max = match &c.tau_max {
        Some(t) => {
            len("controller.tau_max", t, n, "one per joint")?;
            each("controller.tau_max", t, positive)?;
            Some(t.clone())
        }
        None => None,
    };
    let fault_tau = match &c.fault_tau {
        Some(t) => {
            len("controller.fault_tau", t, n, "one per joint")?;
            each("controller.fault_tau", t, finite)?;
            Some(t.clone())
        }
        None => None,
    };
    let design_samples = c.design_samples.unwrap_or(defaults::DESIGN_SAMPLES);
    if design_samples == 0 || design_samples > 1_000_000 {
        return Err(FieldError::new(
            "controller.design_samples",
            design_samples,
            "must be in 1..=1000000",
        ));
    }
    let robust = match (c.law.has_guarantee(), c.robust) {
        (false, _) => RobustForm::Off,
        (true, RobustFormSpec::Tanh) => RobustForm::Tanh,
        (true, RobustFormSpec::Quadratic) => RobustForm::Quadratic,
    };
    Ok(ArmControllerPlan {
        law: c.law,
        lambda,
        k_s,
        k_p,
        k_d,
        k_a,
        gravity_compensation: c.gravity_compensation.unwrap_or(true),
        gamma,
        theta_hat0,
        epsilon,
        robust,
        zeta,
        mu: c.mu,
        e_max: c.e_max,
        bounded,
        y_d: c.y_d,
        tau_max,
        fault_tau,
        design_samples,
        design_seed: c.design_seed.unwrap_or(0),
    })
}

// ---------------------------------------------------------------------------
// [simulation], [sensor]
// ---------------------------------------------------------------------------

/// `[simulation]` (the single-input rules, shared) and `[sensor]`.
fn resolve_simulation(
    s: &ArmScenario,
    pl: &ArmPlantPlan,
    c: &ArmControllerPlan,
    reference: &ArmReference,
) -> Result<(ArmTiming, crate::plan::Horizon, Vec<f64>), FieldError> {
    let sm = &s.simulation;
    let (n, p) = (pl.joint_names.len(), pl.param_names.len());
    sim_rules::check_horizon(sm)?;
    let table = c.y_d == PhiDSource::Table;
    let timing = match sm.mode {
        Mode::Sampled => {
            let ts = sim_rules::check_sampled(sm, table.then_some(("controller.y_d", n * p)))?;
            let sensor = resolve_sensor(&s.sensor, pl, ts)?;
            ArmTiming::Sampled(ArmSampling {
                ts,
                substeps: sm.substeps.unwrap_or(sim_defaults::SUBSTEPS),
                y_d: c.y_d,
                sensor,
            })
        }
        Mode::Continuous => {
            sim_rules::check_continuous(sm, table.then_some("controller.y_d"))?;
            check_no_sensor_models(&s.sensor)?;
            sim_rules::dp_options(sm).validate("simulation")?;
            ArmTiming::Continuous(sim_rules::integrator(sm))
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
