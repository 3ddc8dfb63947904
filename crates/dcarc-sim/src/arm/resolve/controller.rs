//! `[controller]` of a manipulator scenario: the law-keys rules
//! ([`LAW_KEYS`]), the checks of every key, and the law-tagged plan with
//! exactly the gains the law reads.

use super::values::{each_of, gain, param_index};
use crate::arm::design::bounded_joint;
use crate::arm::plan::{
    defaults, Adaptation, ArmControllerPlan, ArmLawPlan, ArmPlantPlan, DesignSampling, Feedback,
    Robust, Sliding, ZetaPlan,
};
use crate::arm::scenario::{ArmControllerSpec, ArmLawKind, ZetaSpec};
use crate::error::FieldError;
use crate::plan::PhiDSource;
use crate::rules::*;
use crate::rules::{LawKey, LawKeys, Readers};
use crate::scenario::RobustFormSpec;
use dcarc::RobustForm;

/// The laws that read a `[controller]` key other than `law`, and those that
/// require it: the one place these rules live. A key given to a law that does
/// not read it is refused; studies drop a base's keys a compared law does not
/// read ([`law_reads`]).
pub(crate) const LAW_KEYS: LawKeys<ArmLawKind> = {
    use ArmLawKind::*;
    const SLIDING: &[ArmLawKind] = &[Passivity, Ac, Dcal, Drc, Arc, Dcarc];
    const ADAPTIVE: &[ArmLawKind] = &[Ac, Dcal, Arc, Dcarc];
    const ROBUST: &[ArmLawKind] = &[Drc, Arc, Dcarc];
    const ZETA: &[ArmLawKind] = &[Dcal, Drc, Dcarc];
    const fn key(
        key: &'static str,
        read_by: &'static [ArmLawKind],
        required_by: &'static [ArmLawKind],
    ) -> LawKey<ArmLawKind> {
        LawKey {
            key,
            readers: Readers::Only(read_by),
            required_by,
        }
    }
    LawKeys(&[
        key("lambda", SLIDING, SLIDING),
        key("k_s", SLIDING, SLIDING),
        key("k_p", &[Pd, Ct, Dcal], &[Pd, Ct, Dcal]),
        key("k_d", &[Pd, Ct], &[Pd, Ct]),
        key("k_a", &[Dcal], &[Dcal]),
        key("gravity_compensation", &[Pd], &[]),
        key("gamma", ADAPTIVE, ADAPTIVE),
        key("theta_hat0", ADAPTIVE, &[]),
        key("epsilon", ROBUST, ROBUST),
        key("zeta", ZETA, ZETA),
        key("zeta_safety", ZETA, &[]),
        key("mu", &[Drc, Dcarc], &[]),
        key("e_max", ZETA, &[]),
        key("bounded", &[Drc, Dcarc], &[]),
    ])
};

/// `true` if `law` reads the `[controller]` key `key`: the law-specific keys
/// as [`LAW_KEYS`] says, every other key for every law. Studies use it to drop
/// a base scenario's keys that a compared law does not read.
pub fn law_reads(law: ArmLawKind, key: &str) -> bool {
    LAW_KEYS.reads(law, key)
}

fn laws_named(laws: &[ArmLawKind]) -> String {
    laws.iter()
        .map(|l| format!("{:?}", l.name()))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Refuses a key the law does not read and requires the keys it needs.
fn check_law_keys(c: &ArmControllerSpec) -> Result<(), FieldError> {
    LAW_KEYS.refuse_unread(c.law, |k| c.given(k))?;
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
    LAW_KEYS.require(c.law, |k| c.given(k))
}

/// `[controller]` against the resolved plant: every key checked (in the order
/// of the file's table), then sorted into the law's plan.
pub(super) fn resolve_controller(
    c: &ArmControllerSpec,
    pl: &ArmPlantPlan,
) -> Result<ArmControllerPlan, FieldError> {
    check_law_keys(c)?;
    let (n, p) = (pl.joint_names.len(), pl.param_names.len());
    let mut values = gains(c, n, p)?;
    values.theta_hat0 = theta_hat0(c, pl)?;
    values.zeta = zeta(c)?;
    if let Some(mu) = c.mu {
        positive("controller.mu", mu)?;
    }
    if let Some(e) = c.e_max {
        positive("controller.e_max", e)?;
    }
    values.bounded = bounded(c, pl)?;
    let (tau_max, fault_tau) = limits(c, n)?;
    let design_samples = c.design_samples.unwrap_or(defaults::DESIGN_SAMPLES);
    if design_samples == 0 || design_samples > 1_000_000 {
        return Err(FieldError::new(
            "controller.design_samples",
            design_samples,
            "must be in 1..=1000000",
        ));
    }
    Ok(ArmControllerPlan {
        law: law_plan(c, values)?,
        y_d: c.y_d,
        tau_max,
        fault_tau,
        design: DesignSampling {
            samples: design_samples,
            seed: c.design_seed.unwrap_or(0),
        },
    })
}

/// Λ, K_s, K_p, K_d, k_a, Γ (default zeros) and ε, each checked where given.
fn gains(c: &ArmControllerSpec, n: usize, p: usize) -> Result<Values, FieldError> {
    let lambda = match &c.lambda {
        Some(l) => Some(each_of(
            "controller.lambda",
            l,
            n,
            "one per joint",
            positive,
        )?),
        None => None,
    };
    let k_s = match &c.k_s {
        Some(g) => Some(gain("controller.k_s", g, n)?),
        None => None,
    };
    let k_p = match &c.k_p {
        Some(g) => Some(gain("controller.k_p", g, n)?),
        None => None,
    };
    let k_d = match &c.k_d {
        Some(g) => Some(gain("controller.k_d", g, n)?),
        None => None,
    };
    if let Some(k) = c.k_a {
        positive("controller.k_a", k)?;
    }
    let k_a = c.k_a;
    let gamma = match &c.gamma {
        Some(g) => each_of("controller.gamma", g, p, "one per parameter", non_negative)?,
        None => vec![0.0; p],
    };
    let epsilon = match &c.epsilon {
        Some(e) => Some(each_of(
            "controller.epsilon",
            e,
            n,
            "one per joint",
            positive,
        )?),
        None => None,
    };
    Ok(Values {
        lambda,
        k_s,
        k_p,
        k_d,
        k_a,
        gamma,
        theta_hat0: Vec::new(),
        epsilon,
        zeta: None,
        bounded: Vec::new(),
    })
}

/// θ̂(0) (default: θ_0 clamped into the box): in the box for the laws that
/// project, equal to a known parameter's value.
fn theta_hat0(c: &ArmControllerSpec, pl: &ArmPlantPlan) -> Result<Vec<f64>, FieldError> {
    let p = pl.param_names.len();
    Ok(match &c.theta_hat0 {
        Some(t) => {
            len("controller.theta_hat0", t, p, "one per parameter")?;
            each("controller.theta_hat0", t, finite)?;
            let projects = c.law.projects();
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
    })
}

/// The ζ of (R8), given or to be estimated on its region `e_max` (`None`:
/// the law has no ζ, [`LAW_KEYS`]).
fn zeta(c: &ArmControllerSpec) -> Result<Option<ZetaPlan>, FieldError> {
    Ok(match &c.zeta {
        None => None,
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
            Some(ZetaPlan::Given {
                zeta: [z[0], z[1], z[2], z[3]],
                e_max: c.e_max,
            })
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
            let Some(e_max) = c.e_max else {
                return Err(FieldError::new(
                    "controller.e_max",
                    "(missing)",
                    "required with zeta = \"estimate\": the region ‖e‖ <= e_max the ζ of (R8) are fitted on",
                ));
            };
            Some(ZetaPlan::Estimate { safety, e_max })
        }
    })
}

/// The parameters whose mismatch goes to `b_i` (default for DCARC and DRC:
/// the Coulomb ones): columns with a state-independent bound, each named once.
fn bounded(c: &ArmControllerSpec, pl: &ArmPlantPlan) -> Result<Vec<usize>, FieldError> {
    Ok(match &c.bounded {
        Some(names) => {
            let mut v = Vec::new();
            for (i, name) in names.iter().enumerate() {
                let path = format!("controller.bounded[{i}]");
                let j = param_index(&pl.param_names, name, &path)?;
                if bounded_joint(name).is_none() {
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
        None if matches!(c.law, ArmLawKind::Dcarc | ArmLawKind::Drc) => {
            pl.coulomb.iter().map(|&(_, j)| j).collect()
        }
        None => Vec::new(),
    })
}

/// Per-joint torques of `[controller]`: the limits and the torque on a fault.
type Torques = (Option<Vec<f64>>, Option<Vec<f64>>);

/// The torque limits and the torque on a fault, one per joint.
fn limits(c: &ArmControllerSpec, n: usize) -> Result<Torques, FieldError> {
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
    Ok((tau_max, fault_tau))
}

/// The checked values of `[controller]`, before they are sorted into the law's plan.
struct Values {
    lambda: Option<Vec<f64>>,
    k_s: Option<Vec<f64>>,
    k_p: Option<Vec<f64>>,
    k_d: Option<Vec<f64>>,
    k_a: Option<f64>,
    gamma: Vec<f64>,
    theta_hat0: Vec<f64>,
    epsilon: Option<Vec<f64>>,
    zeta: Option<ZetaPlan>,
    bounded: Vec<usize>,
}

/// A key the law requires ([`LAW_KEYS`] has refused its absence already).
fn required<T>(v: Option<T>, key: &str, c: &ArmControllerSpec) -> Result<T, FieldError> {
    v.ok_or_else(|| {
        FieldError::new(
            format!("controller.{key}"),
            "(missing)",
            format!("required for law = {:?}", c.law.name()),
        )
    })
}

/// The law's plan: exactly the gains it reads.
fn law_plan(c: &ArmControllerSpec, v: Values) -> Result<ArmLawPlan, FieldError> {
    let sliding = |v: &Values| -> Result<Sliding, FieldError> {
        Ok(Sliding {
            lambda: required(v.lambda.clone(), "lambda", c)?,
            k_s: required(v.k_s.clone(), "k_s", c)?,
        })
    };
    let feedback = |v: &Values| -> Result<Feedback, FieldError> {
        Ok(Feedback {
            k_p: required(v.k_p.clone(), "k_p", c)?,
            k_d: required(v.k_d.clone(), "k_d", c)?,
        })
    };
    let adaptation = |v: &Values| Adaptation {
        gamma: v.gamma.clone(),
        theta_hat0: v.theta_hat0.clone(),
    };
    let robust = |v: &Values| -> Result<Robust, FieldError> {
        Ok(Robust {
            epsilon: required(v.epsilon.clone(), "epsilon", c)?,
            form: match c.robust {
                RobustFormSpec::Tanh => RobustForm::Tanh,
                RobustFormSpec::Quadratic => RobustForm::Quadratic,
            },
            bounded: v.bounded.clone(),
        })
    };
    let zeta = |v: &Values| required(v.zeta.clone(), "zeta", c);
    Ok(match c.law {
        ArmLawKind::Pd => ArmLawPlan::Pd {
            feedback: feedback(&v)?,
            gravity_compensation: c.gravity_compensation.unwrap_or(true),
        },
        ArmLawKind::Ct => ArmLawPlan::Ct {
            feedback: feedback(&v)?,
        },
        ArmLawKind::Passivity => ArmLawPlan::Passivity {
            sliding: sliding(&v)?,
        },
        ArmLawKind::Ac => ArmLawPlan::SlotineLi {
            sliding: sliding(&v)?,
            adaptation: adaptation(&v),
        },
        ArmLawKind::Dcal => ArmLawPlan::Dcal {
            sliding: sliding(&v)?,
            k_p: required(v.k_p.clone(), "k_p", c)?,
            k_a: required(v.k_a, "k_a", c)?,
            adaptation: adaptation(&v),
            zeta: zeta(&v)?,
        },
        ArmLawKind::Drc => ArmLawPlan::Drc {
            sliding: sliding(&v)?,
            robust: robust(&v)?,
            zeta: zeta(&v)?,
            mu: c.mu,
        },
        ArmLawKind::Arc => ArmLawPlan::Arc {
            sliding: sliding(&v)?,
            adaptation: adaptation(&v),
            robust: robust(&v)?,
        },
        ArmLawKind::Dcarc => ArmLawPlan::Dcarc {
            sliding: sliding(&v)?,
            adaptation: adaptation(&v),
            robust: robust(&v)?,
            zeta: zeta(&v)?,
            mu: c.mu,
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `given` knows every key of [`LAW_KEYS`]: a table that sets the key alone
    /// is given it, one without the key is not.
    #[test]
    fn every_law_key_is_seen_when_given() {
        let value = |key: &str| match key {
            "gravity_compensation" => "false",
            "theta_hat0" => "[1.0]",
            "zeta" => "\"estimate\"",
            "bounded" => "[\"joint1.f_c\"]",
            _ => "1.0",
        };
        let none: ArmControllerSpec = toml::from_str("law = \"pd\"").unwrap();
        for k in LAW_KEYS.0 {
            let text = format!("law = \"pd\"\n{} = {}", k.key, value(k.key));
            let spec: ArmControllerSpec = toml::from_str(&text).unwrap();
            assert!(spec.given(k.key), "{}", k.key);
            assert!(!none.given(k.key), "{}", k.key);
        }
    }
}
