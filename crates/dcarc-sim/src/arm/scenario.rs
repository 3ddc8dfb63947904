//! The file format of a manipulator scenario (`[plant] kind = "manipulator"`):
//! the types a TOML document is parsed into, strictly (unknown keys refused
//! with their key path and the closest known key), before
//! [`resolve`](super::resolve) checks every rule and applies every default.
//!
//! ```toml
//! name = "planar2_dcarc"
//!
//! [plant]
//! kind = "manipulator"
//! urdf = "../../robots/planar2.urdf"     # relative to this file
//! box_relative = 0.3                     # θ ∈ θ_0 ± 0.3 |θ_0|
//! box = { "link2.m" = [0.5, 3.0] }        # per-parameter overrides, by name
//! theta = { "link2.m" = 1.8 }             # the truth differs from the URDF here
//!
//! [reference]
//! kind = "per_joint"
//! joints = [
//!   { kind = "sinusoids", terms = [{ amplitude = 0.5, frequency_hz = 0.5 }] },
//!   { kind = "point_to_point", y0 = 0.0, y1 = 1.0, duration = 1.0, smoothness = 3, return_after = 0.5 },
//! ]
//!
//! [controller]
//! law = "dcarc"
//! lambda = 10.0
//! k_s = 20.0
//! gamma = 5.0
//! epsilon = 0.01
//! zeta = "estimate"
//! e_max = 0.2
//!
//! [simulation]
//! mode = "continuous"
//! t_end = 5.0
//! ```
//!
//! Every key: docs/scenarios.md, "Manipulator scenarios".

use crate::noise::DisturbanceSpec;
use crate::reference::ReferenceSpec;
use crate::scenario::{PhiDSource, RobustFormSpec, SimulationSpec};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt;

/// A manipulator scenario file: an n-joint arm (from a URDF, or one inline
/// joint), a joint-space reference, one of the eight laws and how to
/// simulate them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ArmScenario {
    /// Name used in reports.
    pub name: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// The arm (R1): `M(q)q̈ + C(q,q̇)q̇ + G(q) + F(q̇) + d(t) = τ`.
    pub plant: ArmPlantSpec,
    /// The joint-space reference `q_d(t)`.
    pub reference: ArmReferenceSpec,
    /// The controller: one of the eight laws of the manipulator spec (R3).
    pub controller: ArmControllerSpec,
    /// How to simulate (the same table as a single-input scenario's).
    pub simulation: SimulationSpec,
    /// Joint sensors (sampled mode).
    #[serde(default)]
    pub sensor: ArmSensorSpec,
}

/// The one value of `[plant] kind` that makes a scenario a manipulator scenario.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum ManipulatorKind {
    /// An n-joint serial arm (R1).
    Manipulator,
}

/// `[plant]` of a manipulator scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ArmPlantSpec {
    /// `"manipulator"` (required; without it the file is a single-input scenario).
    pub kind: ManipulatorKind,
    /// The robot's URDF, relative to the scenario file (exactly one of `urdf` and `joint`).
    #[serde(default)]
    pub urdf: Option<String>,
    /// The tip link of the chain when the URDF is a tree (default: the one leaf).
    #[serde(default)]
    pub tip: Option<String>,
    /// One joint stated inline instead of a URDF (the linear-motor case).
    #[serde(default)]
    pub joint: Option<InlineJointSpec>,
    /// Gravity in the base frame, m/s² (default `[0, 0, -9.81]`).
    #[serde(default)]
    pub gravity: Option<[f64; 3]>,
    /// Initial joint positions q(0), rad or m (default: `q_d(0)`).
    #[serde(default)]
    pub q0: Option<Vec<f64>>,
    /// Initial joint velocities q̇(0) (default: `q̇_d(0)`).
    #[serde(default)]
    pub dq0: Option<Vec<f64>>,
    /// The true parameters where they differ from the nominal ones, by name
    /// (`"link2.m" = 1.8`); default: the nominal θ_0 (the URDF's values).
    #[serde(default)]
    pub theta: BTreeMap<String, f64>,
    /// A Monte-Carlo draw of the true θ inside its box, applied after the
    /// `theta` overrides (default: none, the truth as stated).
    #[serde(default)]
    pub randomize: Option<RandomizeSpec>,
    /// The nominal θ_0 the non-adaptive laws use and θ̂(0) defaults to, where it
    /// differs from the URDF's, by name (default: the URDF's values).
    #[serde(default)]
    pub nominal: BTreeMap<String, f64>,
    /// Lower bounds θ_min, one per parameter, absolute (with `theta_max`).
    #[serde(default)]
    pub theta_min: Option<Vec<f64>>,
    /// Upper bounds θ_max, one per parameter, absolute (with `theta_min`).
    #[serde(default)]
    pub theta_max: Option<Vec<f64>>,
    /// A box relative to the nominal values: `θ_0 ± r |θ_0|` (a parameter
    /// whose nominal value is 0 is then known).
    #[serde(default)]
    pub box_relative: Option<f64>,
    /// Per-parameter bounds by name, `"link2.m" = [lo, hi]`, over the box
    /// given otherwise; `lo = hi` holds the parameter known.
    #[serde(default, rename = "box")]
    pub param_box: BTreeMap<String, [f64; 2]>,
    /// Joint friction (adds the viscous and Coulomb columns of every joint).
    #[serde(default)]
    pub friction: Option<FrictionSpec>,
    /// Motor rotor inertia `I_a,i` per joint (adds the columns `q̈_i`).
    #[serde(default)]
    pub rotor_inertia: Option<Vec<f64>>,
    /// A payload at a named frame (adds its 10 columns).
    #[serde(default)]
    pub payload: Option<PayloadSpec>,
    /// The actual disturbance `d_i(t)` per joint (default zero); `Δ(x, t)`
    /// kinds read `x = [q_i, q̇_i]`.
    #[serde(default)]
    pub disturbance: Option<Vec<DisturbanceSpec>>,
    /// The bound `δ_i ≥ |d_i|` the controller is told, per joint (default:
    /// each disturbance's own bound).
    #[serde(default)]
    pub delta: Option<Vec<f64>>,
    /// Joint ranges `[lower, upper]` for the design's sampling, per joint
    /// (default: the URDF's limits; `[-π, π]` for a continuous joint).
    #[serde(default)]
    pub joint_ranges: Option<Vec<[f64; 2]>>,
}

/// A seeded random draw of the true parameters (`[plant] randomize = { seed = 0, scale = 0.15 }`),
/// for Monte-Carlo repetitions over the truth inside its box.
///
/// With a ChaCha8 stream seeded by `seed` (as the design's sampling and the
/// sensors), the true θ (the nominal θ_0 with the `theta` overrides) becomes
///
/// ```text
/// θ_j ← s_K θ_j   for the 10 parameters linkK.* of moving link K, s_K ~ U[1 − scale, 1 + scale]
/// θ_j ← s_j θ_j   for every other parameter (f_v, f_c, I_a, cogging), s_j ~ U[1 − scale, 1 + scale]
/// θ_j             for payload.* (never drawn: the payload is the study's controlled unknown)
/// ```
///
/// One factor per link scales that body's density: the mass, first moments
/// and inertia about the origin scale together, so the centre of mass stays
/// where it is and the body stays physically consistent exactly when it was
/// (mass > 0, positive definite inertia about the centre of mass and the
/// triangle inequality are all invariant under a positive factor); an
/// independent factor per entry could make an impossible body. The draws
/// are taken in parameter order (a link's factor at its first parameter),
/// one per link or parameter whatever its value, so the same seed gives the
/// same θ. The controller is not told: θ_0, the box, the gains, ζ and
/// `b_i` are the stated scenario's; only the simulated arm and what is
/// computed about the true arm (the design's `k_m`, `k_M` sample, which
/// includes the true θ, `W(0)`, the true-θ diagnostics) see the draw.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RandomizeSpec {
    /// Seed of the draw (default 0).
    #[serde(default)]
    pub seed: u64,
    /// The relative half-width of every factor, `0 ≤ scale < 1`; every drawn
    /// parameter must stay in its box at both `1 − scale` and `1 + scale`
    /// (so that every seed gives a θ in the box).
    pub scale: f64,
}

/// One joint stated inline: a single-axis direct drive (`[plant.joint]`).
///
/// ```toml
/// [plant.joint]
/// kind = "prismatic"
/// mass = 0.055
/// range = [-0.1, 0.1]
/// cogging = { pitch = 0.06, harmonics = [1, 3], sin = [0.03, 0.02], cos = [0.01, 0.0] }
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct InlineJointSpec {
    /// `"prismatic"` (the only inline kind).
    pub kind: InlineJointKind,
    /// The moving mass M, kg (or the input's units per m/s²).
    pub mass: f64,
    /// The direction of motion in the base frame (default `[1, 0, 0]`); gravity acts along it.
    #[serde(default)]
    pub axis: Option<[f64; 3]>,
    /// The travel `[lower, upper]`, m (the design samples it).
    pub range: [f64; 2],
    /// Cogging/ripple columns `sin(2π k q / pitch)`, `cos(2π k q / pitch)`.
    #[serde(default)]
    pub cogging: Option<CoggingSpec>,
}

/// The kinds of inline joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum InlineJointKind {
    /// A linear axis: `M q̈ + … = u`.
    Prismatic,
}

/// Cogging terms of an inline joint: for each harmonic `k`, the true
/// amplitudes `a_k` of `sin(2π k q / pitch)` and `b_k` of `cos(2π k q / pitch)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CoggingSpec {
    /// The magnet pitch, m (`> 0`).
    pub pitch: f64,
    /// The harmonics `k` (distinct, `≥ 1`).
    pub harmonics: Vec<u32>,
    /// True amplitudes of the sine columns, one per harmonic.
    pub sin: Vec<f64>,
    /// True amplitudes of the cosine columns, one per harmonic (default zeros).
    #[serde(default)]
    pub cos: Option<Vec<f64>>,
}

/// Joint friction `f_v,i q̇_i + f_c,i tanh(q̇_i / v_c,i)` (`[plant.friction]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FrictionSpec {
    /// True viscous coefficients f_v, per joint (default: the URDF's `damping`, else 0).
    #[serde(default)]
    pub f_v: Option<Vec<f64>>,
    /// True Coulomb levels f_c, per joint (default: the URDF's `friction`, else 0).
    #[serde(default)]
    pub f_c: Option<Vec<f64>>,
    /// The known velocity scale v_c of the tanh, per joint, rad/s or m/s (default 0.01).
    #[serde(default)]
    pub v_c: Option<Vec<f64>>,
}

/// A payload rigidly attached to a named frame (`[plant.payload]`): its
/// mass, centre of mass and inertia about the centre of mass in that frame
/// (or its 10 parameters), and optionally a change at a given time.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PayloadSpec {
    /// The frame (a URDF link, fixed ones included) the payload is attached to.
    pub frame: String,
    /// Mass, kg (`≥ 0`; default 0).
    #[serde(default)]
    pub mass: Option<f64>,
    /// Centre of mass in the payload frame, m (default `[0, 0, 0]`).
    #[serde(default)]
    pub com: Option<[f64; 3]>,
    /// Rotational inertia about the centre of mass, in the frame's axes,
    /// `[I_xx, I_xy, I_yy, I_xz, I_yz, I_zz]`, kg m² (default zeros).
    #[serde(default)]
    pub inertia: Option<[f64; 6]>,
    /// The 10 parameters `[m, m c_x, m c_y, m c_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz]`
    /// about the frame origin, instead of `mass`, `com`, `inertia`.
    #[serde(default)]
    pub params: Option<[f64; 10]>,
    /// A change of the payload at time `t` (a load picked up or dropped).
    #[serde(default)]
    pub change: Option<PayloadChangeSpec>,
}

/// A change of the payload (`[plant.payload.change]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PayloadChangeSpec {
    /// When, s (`0 < t < t_end`).
    pub t: f64,
    /// Mass, kg (`≥ 0`; default 0).
    #[serde(default)]
    pub mass: Option<f64>,
    /// Centre of mass in the payload frame, m (default `[0, 0, 0]`).
    #[serde(default)]
    pub com: Option<[f64; 3]>,
    /// Rotational inertia about the centre of mass, in the frame's axes,
    /// `[I_xx, I_xy, I_yy, I_xz, I_yz, I_zz]`, kg m² (default zeros).
    #[serde(default)]
    pub inertia: Option<[f64; 6]>,
    /// The 10 parameters `[m, m c_x, m c_y, m c_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz]`
    /// about the frame origin, instead of `mass`, `com`, `inertia`.
    #[serde(default)]
    pub params: Option<[f64; 10]>,
}

/// The joint-space reference (`[reference]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ArmReferenceSpec {
    /// One single-input reference per joint (`constant`, `sinusoids`,
    /// `point_to_point` — quintic for `smoothness = 2`, septic for 3 — or
    /// `filtered_square`).
    PerJoint {
        /// One reference per joint, root to tip.
        joints: Vec<ReferenceSpec>,
    },
    /// A joint-space trajectory through via points: septic segments that
    /// match position, velocity, acceleration and jerk at every point.
    ViaPoints {
        /// The times of the points, s, strictly increasing.
        times: Vec<f64>,
        /// The points, one joint vector per time.
        points: Vec<Vec<f64>>,
        /// The joint velocities at the points (default: zero at the ends,
        /// the mean of the neighbouring slopes inside where they agree in sign, else 0).
        #[serde(default)]
        velocities: Option<Vec<Vec<f64>>>,
    },
}

/// The eight laws of the manipulator spec (R3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum ArmLawKind {
    /// PD (+ gravity): `τ = −K_p e − K_d ė [+ G(q; θ_0)]`.
    Pd,
    /// Computed torque with the nominal θ_0.
    Ct,
    /// Passivity-based (non-adaptive Slotine–Li) with θ_0.
    Passivity,
    /// Slotine–Li adaptive control (no projection).
    Ac,
    /// Sadegh–Horowitz desired compensation adaptive law (no projection).
    Dcal,
    /// Deterministic robust control: DCARC with Γ = 0, θ̂ = θ_0.
    Drc,
    /// Adaptive robust control (R5).
    Arc,
    /// Desired compensation ARC (R7).
    Dcarc,
}

impl ArmLawKind {
    /// The name a scenario file gives the law.
    pub fn name(self) -> &'static str {
        match self {
            ArmLawKind::Pd => "pd",
            ArmLawKind::Ct => "ct",
            ArmLawKind::Passivity => "passivity",
            ArmLawKind::Ac => "ac",
            ArmLawKind::Dcal => "dcal",
            ArmLawKind::Drc => "drc",
            ArmLawKind::Arc => "arc",
            ArmLawKind::Dcarc => "dcarc",
        }
    }

    /// Every law, in the order of the spec's table.
    pub const ALL: [ArmLawKind; 8] = [
        ArmLawKind::Pd,
        ArmLawKind::Ct,
        ArmLawKind::Passivity,
        ArmLawKind::Ac,
        ArmLawKind::Dcal,
        ArmLawKind::Drc,
        ArmLawKind::Arc,
        ArmLawKind::Dcarc,
    ];

    /// `true` for the laws with a Theorem R-A (ARC) or R-C (DCARC, DRC).
    pub fn has_guarantee(self) -> bool {
        matches!(self, ArmLawKind::Arc | ArmLawKind::Dcarc | ArmLawKind::Drc)
    }

    /// `true` for the laws that use `Y_d` (reference only): DCAL, DRC, DCARC.
    pub fn desired(self) -> bool {
        matches!(self, ArmLawKind::Dcal | ArmLawKind::Drc | ArmLawKind::Dcarc)
    }

    /// `true` for the laws that project θ̂ onto its box: ARC, DCARC.
    pub fn projects(self) -> bool {
        matches!(self, ArmLawKind::Arc | ArmLawKind::Dcarc)
    }

    /// `true` for the laws that adapt θ̂.
    pub fn adapts(self) -> bool {
        matches!(
            self,
            ArmLawKind::Ac | ArmLawKind::Dcal | ArmLawKind::Arc | ArmLawKind::Dcarc
        )
    }
}

impl crate::rules::NamedLaw for ArmLawKind {
    fn name(self) -> &'static str {
        ArmLawKind::name(self)
    }
}

impl fmt::Display for ArmLawKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A gain written as a scalar (`k I`), a per-joint diagonal, or a matrix (rows).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum GainSpec {
    /// `k I`.
    Scalar(f64),
    /// `diag(k_1, …, k_n)`.
    Diagonal(Vec<f64>),
    /// A full matrix, rows.
    Matrix(Vec<Vec<f64>>),
}

impl<'de> Deserialize<'de> for GainSpec {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Raw {
            Scalar(f64),
            Diagonal(Vec<f64>),
            Matrix(Vec<Vec<f64>>),
        }
        Raw::deserialize(d)
            .map(|r| match r {
                Raw::Scalar(v) => GainSpec::Scalar(v),
                Raw::Diagonal(v) => GainSpec::Diagonal(v),
                Raw::Matrix(v) => GainSpec::Matrix(v),
            })
            .map_err(|_| {
                serde::de::Error::custom(
                    "expected a number (k I), an array of numbers (a diagonal, one per joint) \
                     or an array of rows (a matrix)",
                )
            })
    }
}

impl JsonSchema for GainSpec {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "GainSpec".into()
    }

    fn json_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
        schemars::json_schema!({
            "description": "A gain: a number k (k I), an array of numbers (a diagonal, one per joint) or an array of rows (a symmetric positive definite matrix).",
            "anyOf": [
                { "type": "number" },
                { "type": "array", "items": { "type": "number" } },
                { "type": "array", "items": { "type": "array", "items": { "type": "number" } } }
            ]
        })
    }
}

/// A per-joint or per-parameter value written as one number for all or as an array.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum EachSpec {
    /// The same value for every entry.
    All(f64),
    /// One value per entry.
    Each(Vec<f64>),
}

impl<'de> Deserialize<'de> for EachSpec {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Raw {
            All(f64),
            Each(Vec<f64>),
        }
        Raw::deserialize(d)
            .map(|r| match r {
                Raw::All(v) => EachSpec::All(v),
                Raw::Each(v) => EachSpec::Each(v),
            })
            .map_err(|_| {
                serde::de::Error::custom(
                    "expected a number (for every entry) or an array of numbers",
                )
            })
    }
}

impl JsonSchema for EachSpec {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "EachSpec".into()
    }

    fn json_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
        schemars::json_schema!({
            "description": "One number for every entry, or an array with one number per entry.",
            "anyOf": [
                { "type": "number" },
                { "type": "array", "items": { "type": "number" } }
            ]
        })
    }
}

/// Where the ζ of (R8) come from.
#[derive(Debug, Clone, PartialEq)]
pub enum ZetaSpec {
    /// Given by the user: `[ζ_1, ζ_2, ζ_3, ζ_4]`.
    Given(Vec<f64>),
    /// `"estimate"`: fitted at design time by sampling, times `zeta_safety`.
    Estimate,
}

impl Serialize for ZetaSpec {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            ZetaSpec::Given(v) => v.serialize(s),
            ZetaSpec::Estimate => s.serialize_str("estimate"),
        }
    }
}

impl<'de> Deserialize<'de> for ZetaSpec {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Raw {
            Given(Vec<f64>),
            Word(String),
        }
        let msg = "expected [zeta_1, zeta_2, zeta_3, zeta_4] or \"estimate\"";
        match Raw::deserialize(d).map_err(|_| serde::de::Error::custom(msg))? {
            Raw::Given(v) => Ok(ZetaSpec::Given(v)),
            Raw::Word(w) if w == "estimate" => Ok(ZetaSpec::Estimate),
            Raw::Word(w) => Err(serde::de::Error::custom(format!("{w:?}: {msg}"))),
        }
    }
}

impl JsonSchema for ZetaSpec {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "ZetaSpec".into()
    }

    fn json_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
        schemars::json_schema!({
            "description": "The constants of (R8): [zeta_1, zeta_2, zeta_3, zeta_4] given, or \"estimate\" (sampled at design time, times zeta_safety; an estimate, not a proof).",
            "oneOf": [
                { "type": "array", "items": { "type": "number" }, "minItems": 4, "maxItems": 4 },
                { "const": "estimate" }
            ]
        })
    }
}

/// `[controller]` of a manipulator scenario: one flat table, `law = …`; the
/// resolver refuses a key the law does not read.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ArmControllerSpec {
    /// Which law.
    pub law: ArmLawKind,
    /// Λ of (R3), diagonal, 1/s: a number or one per joint (every law but `pd`, `ct`).
    #[serde(default)]
    pub lambda: Option<EachSpec>,
    /// K_s (every law but `pd`, `ct`): a number, a diagonal or a matrix.
    #[serde(default)]
    pub k_s: Option<GainSpec>,
    /// K_p (`pd`, `ct`, `dcal`).
    #[serde(default)]
    pub k_p: Option<GainSpec>,
    /// K_d (`pd`, `ct`).
    #[serde(default)]
    pub k_d: Option<GainSpec>,
    /// k_a > 0 of the `‖e‖² s` term (`dcal`).
    #[serde(default)]
    pub k_a: Option<f64>,
    /// PD only: add the gravity G(q; θ_0) (default true).
    #[serde(default)]
    pub gravity_compensation: Option<bool>,
    /// Diagonal of Γ: a number for every parameter or one per parameter (adaptive laws).
    #[serde(default)]
    pub gamma: Option<EachSpec>,
    /// θ̂(0), one per parameter (default: the nominal θ_0, clamped into the box).
    #[serde(default)]
    pub theta_hat0: Option<Vec<f64>>,
    /// ε_i > 0 of (R6), per joint or one for all (`arc`, `dcarc`, `drc`).
    #[serde(default)]
    pub epsilon: Option<EachSpec>,
    /// Form of τ_s2 (R6) (default `"tanh"`).
    #[serde(default)]
    pub robust: RobustFormSpec,
    /// The ζ of (R8) (`dcarc`, `drc`, `dcal`; required).
    #[serde(default)]
    pub zeta: Option<ZetaSpec>,
    /// The safety factor on estimated ζ (default 2).
    #[serde(default)]
    pub zeta_safety: Option<f64>,
    /// μ > 0 of (R9) (default `λ_min(K_s) λ_Λ² / 4`).
    #[serde(default)]
    pub mu: Option<f64>,
    /// The operating region `‖e‖ ≤ e_max` of (R8), rad or m (`dcarc`, `drc`, `dcal`; required with `zeta = "estimate"`).
    #[serde(default)]
    pub e_max: Option<f64>,
    /// Parameters whose mismatch goes to the robust term's `b_i` instead of
    /// (R8), by name (default: every Coulomb `f_c`); `dcarc`, `drc`.
    #[serde(default)]
    pub bounded: Option<Vec<String>>,
    /// Y_d on-line or from an off-line table filled before the run
    /// (`"table"`: sampled mode only; default `"online"`).
    #[serde(default)]
    pub y_d: PhiDSource,
    /// Torque limits `|τ_i| ≤ tau_max_i`, per joint (default none).
    #[serde(default)]
    pub tau_max: Option<Vec<f64>>,
    /// The torque applied on a fault (non-finite measurement), per joint,
    /// clipped to the limits (default: the last valid torque).
    #[serde(default)]
    pub fault_tau: Option<Vec<f64>>,
    /// Design sampling: number of random configurations (default 2000).
    #[serde(default)]
    pub design_samples: Option<usize>,
    /// Design sampling: seed (default 0).
    #[serde(default)]
    pub design_seed: Option<u64>,
}

impl ArmControllerSpec {
    /// `true` if the key `key` of `[controller]` is given: an optional key
    /// present, a key with a default set to another value (what the law-keys
    /// rules check, [`crate::rules::LawKeys`]); `false` for a key this table
    /// does not have.
    pub fn given(&self, key: &str) -> bool {
        match key {
            "law" => true,
            "lambda" => self.lambda.is_some(),
            "k_s" => self.k_s.is_some(),
            "k_p" => self.k_p.is_some(),
            "k_d" => self.k_d.is_some(),
            "k_a" => self.k_a.is_some(),
            "gravity_compensation" => self.gravity_compensation.is_some(),
            "gamma" => self.gamma.is_some(),
            "theta_hat0" => self.theta_hat0.is_some(),
            "epsilon" => self.epsilon.is_some(),
            "robust" => self.robust != RobustFormSpec::default(),
            "zeta" => self.zeta.is_some(),
            "zeta_safety" => self.zeta_safety.is_some(),
            "mu" => self.mu.is_some(),
            "e_max" => self.e_max.is_some(),
            "bounded" => self.bounded.is_some(),
            "y_d" => self.y_d != PhiDSource::default(),
            "tau_max" => self.tau_max.is_some(),
            "fault_tau" => self.fault_tau.is_some(),
            "design_samples" => self.design_samples.is_some(),
            "design_seed" => self.design_seed.is_some(),
            _ => false,
        }
    }
}

/// How the controller gets joint velocities in sampled mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum VelocitySpec {
    /// The true q̇ (plus `noise_std_dq`).
    #[default]
    Exact,
    /// The backward difference `(q_k − q_{k−1}) / T_s` of the measured positions.
    Difference,
    /// That difference through a first-order low-pass at `velocity_cutoff_hz`.
    Filter,
}

/// `[sensor]` of a manipulator scenario (sampled mode): encoders, velocity
/// estimation, additive noise.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ArmSensorSpec {
    /// Encoder resolution: counts per revolution (revolute) or per metre
    /// (prismatic), one number for every joint or one per joint; 0 = no
    /// quantisation (default none).
    #[serde(default)]
    pub encoder_counts: Option<EachSpec>,
    /// Velocity measurement (default `"exact"`).
    #[serde(default)]
    pub velocity: VelocitySpec,
    /// The corner frequency of `velocity = "filter"`, Hz.
    #[serde(default)]
    pub velocity_cutoff_hz: Option<f64>,
    /// Standard deviation of additive Gaussian noise on q, per joint (default 0).
    #[serde(default)]
    pub noise_std_q: Option<Vec<f64>>,
    /// Standard deviation of additive Gaussian noise on the measured q̇, per joint (default 0).
    #[serde(default)]
    pub noise_std_dq: Option<Vec<f64>>,
    /// Seed of the noise generators (default 0).
    #[serde(default)]
    pub seed: u64,
}
