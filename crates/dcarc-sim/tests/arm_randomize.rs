//! `[plant] randomize` (Monte-Carlo draws of the true θ inside its box) and
//! the scalar form of `[sensor] encoder_counts`, on the shipped arm examples:
//! a seed fixes the draw; a link's 10 parameters share one factor (checked
//! against the same scenario without `randomize`); the payload is never
//! drawn; every draw stays in the box; a scale that could leave the box is
//! refused naming the parameter; scale 0 is the identity; the drawn arms are
//! as physically consistent as the stated ones (dcarc-rbd's check); the
//! controller is told nothing about the draw.

use dcarc_rbd::urdf::{Robot, UrdfOptions};
use dcarc_sim::arm::plan::ArmPlan;
use dcarc_sim::arm::resolve::plan_from_str;
use dcarc_sim::arm::urdf::load;
use dcarc_sim::arm::ArmSetup;
use dcarc_sim::scenario::ScenarioError;
use std::path::{Path, PathBuf};
use toml::{Table, Value};

fn dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/arm")
}

fn doc(name: &str) -> Table {
    std::fs::read_to_string(dir().join(name))
        .unwrap()
        .parse()
        .unwrap()
}

fn plant(d: &mut Table) -> &mut Table {
    d["plant"].as_table_mut().unwrap()
}

/// `d` with `[plant] randomize = { seed, scale }`.
fn randomized(mut d: Table, seed: i64, scale: f64) -> Table {
    let r = Table::from_iter([
        ("seed".to_string(), Value::Integer(seed)),
        ("scale".to_string(), Value::Float(scale)),
    ]);
    plant(&mut d).insert("randomize".into(), Value::Table(r));
    d
}

fn try_plan(d: &Table) -> Result<ArmPlan, ScenarioError> {
    plan_from_str(&toml::to_string(d).unwrap(), &dir(), load)
}

fn plan(d: &Table) -> ArmPlan {
    try_plan(d).unwrap_or_else(|e| panic!("{e}"))
}

const PLANAR: &str = "planar2_dcarc.toml";
const SAMPLED: &str = "planar2_dcarc_sampled.toml";
const PUMA: &str = "puma560_dcarc.toml";

/// The largest scale whose both extremes keep every non-payload parameter
/// of the stated truth in its box (the rule, computed here independently),
/// and the parameter that sets it.
fn largest_scale(p: &ArmPlan) -> (f64, String) {
    let pl = &p.plant;
    let mut best = (f64::INFINITY, String::new());
    for (j, name) in pl.param_names.iter().enumerate() {
        let t = pl.theta[j];
        if name.starts_with("payload.") || t == 0.0 {
            continue;
        }
        // θ(1 ± s) ∈ [lo, hi]: s ≤ (hi − θ)/|θ| and s ≤ (θ − lo)/|θ|.
        let s = ((pl.theta_max[j] - t) / t.abs()).min((t - pl.theta_min[j]) / t.abs());
        if s < best.0 {
            best = (s, name.clone());
        }
    }
    best
}

#[test]
fn a_seed_fixes_the_draw_and_another_seed_changes_it() {
    let a = plan(&randomized(doc(SAMPLED), 7, 0.2));
    let b = plan(&randomized(doc(SAMPLED), 7, 0.2));
    let c = plan(&randomized(doc(SAMPLED), 8, 0.2));
    let stated = plan(&doc(SAMPLED));
    assert_eq!(a.plant.theta, b.plant.theta);
    assert_eq!(a.plant.randomized, b.plant.randomized);
    assert_ne!(a.plant.theta, c.plant.theta);
    assert_ne!(a.plant.theta, stated.plant.theta);
    let r = a.plant.randomized.as_ref().unwrap();
    assert_eq!((r.seed, r.scale), (7, 0.2));
    assert_eq!(r.factors.len(), a.num_params());
    // The realised factors are what multiplied the stated truth.
    for j in 0..a.num_params() {
        let expect = stated.plant.theta[j] * r.factors[j];
        assert!(
            (a.plant.theta[j] - expect).abs() <= 1e-15 * expect.abs(),
            "{}: {} vs {expect}",
            a.plant.param_names[j],
            a.plant.theta[j]
        );
    }
}

#[test]
fn a_link_is_scaled_as_one_body_and_every_other_parameter_on_its_own() {
    let scale = 0.2;
    let stated = plan(&doc(SAMPLED));
    for seed in [0, 1, 2, 3] {
        let p = plan(&randomized(doc(SAMPLED), seed, scale));
        let names = &p.plant.param_names;
        let f = &p.plant.randomized.as_ref().unwrap().factors;
        let mut link_factors = Vec::new();
        let mut other_factors = Vec::new();
        for k in 1..=2 {
            let idx: Vec<usize> = (0..names.len())
                .filter(|&j| names[j].starts_with(&format!("link{k}.")))
                .collect();
            assert_eq!(idx.len(), 10, "link{k}");
            // The ratio to the stated truth, wherever it is defined, is one number.
            let ratios: Vec<f64> = idx
                .iter()
                .filter(|&&j| stated.plant.theta[j] != 0.0)
                .map(|&j| p.plant.theta[j] / stated.plant.theta[j])
                .collect();
            assert!(ratios.len() >= 4, "link{k}: {ratios:?}");
            for r in &ratios {
                assert!((r - ratios[0]).abs() < 1e-12, "link{k}: {ratios:?}");
            }
            assert!((1.0 - scale..=1.0 + scale).contains(&ratios[0]));
            assert!((ratios[0] - f[idx[0]]).abs() < 1e-12);
            assert!(idx.iter().all(|&j| f[j] == f[idx[0]]));
            link_factors.push(ratios[0]);
        }
        for (j, name) in names.iter().enumerate() {
            if name.starts_with("joint") {
                assert!((1.0 - scale..=1.0 + scale).contains(&f[j]), "{name}");
                other_factors.push(f[j]);
            }
        }
        // f_v, f_c of two joints: four factors of their own.
        assert_eq!(other_factors.len(), 4, "{names:?}");
        let mut all: Vec<f64> = link_factors.iter().chain(&other_factors).copied().collect();
        all.sort_by(f64::total_cmp);
        assert!(all.windows(2).all(|w| w[0] < w[1]), "seed {seed}: {all:?}");
    }
}

#[test]
fn the_payload_is_never_drawn_and_its_change_starts_from_the_draw() {
    // A payload carried from the start (0.5 kg, 5 cm out) and the example's pick-up.
    let with_load = || {
        let mut d = doc(SAMPLED);
        let pay = plant(&mut d)["payload"].as_table_mut().unwrap();
        pay.insert("mass".into(), Value::Float(0.5));
        pay.insert(
            "com".into(),
            Value::Array(vec![
                Value::Float(0.05),
                Value::Float(0.0),
                Value::Float(0.0),
            ]),
        );
        d
    };
    let stated = plan(&with_load());
    let p = plan(&randomized(with_load(), 3, 0.25));
    let names = &p.plant.param_names;
    let pay: Vec<usize> = (0..names.len())
        .filter(|&j| names[j].starts_with("payload."))
        .collect();
    assert_eq!(pay.len(), 10);
    assert!(stated.plant.theta[pay[0]] == 0.5 && stated.plant.theta[pay[1]] != 0.0);
    let f = &p.plant.randomized.as_ref().unwrap().factors;
    for &j in &pay {
        assert_eq!(p.plant.theta[j], stated.plant.theta[j], "{}", names[j]);
        assert_eq!(f[j], 1.0);
    }
    let (c, c0) = (
        p.plant.payload_change.as_ref().unwrap(),
        stated.plant.payload_change.as_ref().unwrap(),
    );
    for (j, name) in names.iter().enumerate() {
        if pay.contains(&j) {
            // The new load as stated.
            assert_eq!(c.theta[j], c0.theta[j], "{name}");
        } else {
            // The arm as drawn.
            assert_eq!(c.theta[j], p.plant.theta[j], "{name}");
        }
    }
    assert_ne!(c.theta, c0.theta);
}

#[test]
fn every_draw_stays_in_the_box_and_a_scale_that_could_leave_it_is_refused() {
    for name in [PLANAR, PUMA] {
        let stated = plan(&doc(name));
        let (s_max, tight) = largest_scale(&stated);
        assert!(s_max > 0.01 && s_max < 0.3, "{name}: {s_max} {tight}");
        let scale = 0.999 * s_max;
        let mut near_edge = 0.0f64;
        for seed in 0..50 {
            let p = plan(&randomized(doc(name), seed, scale));
            let pl = &p.plant;
            for j in 0..p.num_params() {
                assert!(
                    pl.theta[j] >= pl.theta_min[j] && pl.theta[j] <= pl.theta_max[j],
                    "{name} seed {seed}: {} = {} outside [{}, {}]",
                    pl.param_names[j],
                    pl.theta[j],
                    pl.theta_min[j],
                    pl.theta_max[j]
                );
            }
            let j = pl.param_names.iter().position(|n| *n == tight).unwrap();
            let f = pl.randomized.as_ref().unwrap().factors[j];
            near_edge = near_edge.max((f - 1.0).abs() / scale);
        }
        // The draws do reach towards the edge the rule protects.
        assert!(near_edge > 0.8, "{name}: {near_edge}");
        // Just above the largest scale: refused, naming the parameter.
        let over = 1.001 * s_max;
        match try_plan(&randomized(doc(name), 0, over)) {
            Err(ScenarioError::Field(e)) => {
                assert_eq!(e.path, "plant.randomize.scale", "{e}");
                assert_eq!(e.value, over.to_string(), "{e}");
                assert!(
                    e.rule.contains(&tight) && e.rule.contains("leaves its box"),
                    "{name}: {e}"
                );
            }
            other => panic!("{name}: {over} accepted or wrong error: {other:?}"),
        }
    }
}

#[test]
fn scale_zero_is_the_identity() {
    for name in [PLANAR, SAMPLED, PUMA] {
        let stated = plan(&doc(name));
        let mut p = plan(&randomized(doc(name), 11, 0.0));
        let r = p.plant.randomized.take().unwrap();
        assert!(r.factors.iter().all(|&f| f == 1.0), "{name}");
        assert_eq!(p.plant, stated.plant, "{name}");
        assert_eq!(p.controller, stated.controller, "{name}");
    }
}

#[test]
fn bad_randomize_tables_are_refused_by_key() {
    for scale in [1.0, -0.1, f64::NAN, f64::INFINITY] {
        match try_plan(&randomized(doc(PLANAR), 0, scale)) {
            Err(ScenarioError::Field(e)) => {
                assert_eq!(e.path, "plant.randomize.scale", "{e}");
                assert!(e.rule.contains("in [0, 1)"), "{e}");
            }
            other => panic!("{scale}: {other:?}"),
        }
    }
    let mut d = doc(PLANAR);
    let t: Table = "r = { seed = 1, scal = 0.1 }".parse().unwrap();
    plant(&mut d).insert("randomize".into(), t["r"].clone());
    let e = try_plan(&d).unwrap_err().to_string();
    assert!(
        e.contains("scal") && e.contains("did you mean `scale`?"),
        "{e}"
    );
    // A parameter held known at a non-zero value cannot be drawn.
    let mut d = randomized(doc(PLANAR), 0, 0.01);
    let b: Table = "b = { \"link2.m\" = [3.6, 3.6] }".parse().unwrap();
    plant(&mut d).insert("box".into(), b["b"].clone());
    match try_plan(&d) {
        Err(ScenarioError::Field(e)) => {
            assert_eq!(e.path, "plant.randomize.scale");
            assert!(
                e.rule.contains("link2.m") && e.rule.contains("plant.box.\"link2.m\""),
                "{e}"
            );
        }
        other => panic!("{other:?}"),
    }
}

/// The failing bodies of `theta` by dcarc-rbd's physical-consistency check.
fn failing_bodies(urdf: &str, rotor_inertia: bool, theta: &[f64]) -> Vec<String> {
    let opts = UrdfOptions {
        friction: true,
        rotor_inertia,
        ..UrdfOptions::default()
    };
    let robot = Robot::from_urdf_file(&dir().join("../../robots").join(urdf), &opts).unwrap();
    let c = robot.chain.physical_consistency(theta).unwrap();
    c.violations().map(|(b, _)| b.to_string()).collect()
}

#[test]
fn a_drawn_arm_is_as_physical_as_the_stated_one() {
    for (name, urdf, rotor) in [
        (PLANAR, "planar2.urdf", false),
        (PUMA, "puma560.urdf", true),
    ] {
        let stated = plan(&doc(name));
        let before = failing_bodies(urdf, rotor, &stated.plant.theta);
        if name == PLANAR {
            assert!(before.is_empty(), "{before:?}");
        } else {
            // The published PUMA link 3 breaks the triangle inequality (the example says so).
            assert_eq!(before.len(), 1, "{before:?}");
        }
        let scale = 0.99 * largest_scale(&stated).0;
        for seed in 0..20 {
            let p = plan(&randomized(doc(name), seed, scale));
            assert_ne!(p.plant.theta, stated.plant.theta);
            let after = failing_bodies(urdf, rotor, &p.plant.theta);
            assert_eq!(after, before, "{name} seed {seed}");
        }
    }
}

#[test]
fn the_controller_is_told_nothing_about_the_draw() {
    let d = {
        let mut d = doc(PLANAR);
        // A quicker design (the comparison is exact either way).
        d["controller"]
            .as_table_mut()
            .unwrap()
            .insert("design_samples".into(), Value::Integer(300));
        d
    };
    let stated = ArmSetup::from_plan(plan(&d)).unwrap();
    let scale = 0.9 * largest_scale(&stated.plan).0;
    let drawn = ArmSetup::from_plan(plan(&randomized(d, 5, scale))).unwrap();
    let (a, b) = (&stated.plan, &drawn.plan);
    assert_ne!(a.plant.theta, b.plant.theta);
    assert_eq!(a.plant.nominal, b.plant.nominal);
    assert_eq!(a.plant.theta_min, b.plant.theta_min);
    assert_eq!(a.plant.theta_max, b.plant.theta_max);
    assert_eq!(a.controller, b.controller);
    // What the design hands the law: ζ (fitted on the box), b_i (from the box).
    assert_eq!(stated.sampled.zeta, drawn.sampled.zeta);
    assert_eq!(stated.sampled.zeta_fitted, drawn.sampled.zeta_fitted);
    assert_eq!(stated.sampled.b, drawn.sampled.b);
    let (ga, gb) = (stated.controller.gains(), drawn.controller.gains());
    assert_eq!(ga.lambda, gb.lambda);
    assert_eq!(ga.k_s, gb.k_s);
    assert_eq!(ga.zeta, gb.zeta);
    assert_eq!(ga.b, gb.b);
}

#[test]
fn one_encoder_count_for_every_joint_is_the_per_joint_array() {
    let with = |v: Value| {
        let mut d = doc(SAMPLED);
        d["sensor"]
            .as_table_mut()
            .unwrap()
            .insert("encoder_counts".into(), v);
        plan(&d)
    };
    let scalar = with(Value::Integer(4096));
    let array = with(Value::Array(vec![
        Value::Integer(4096),
        Value::Integer(4096),
    ]));
    assert_eq!(scalar.timing, array.timing);
    assert_eq!(scalar.plant, array.plant);
    match &scalar.timing {
        dcarc_sim::plan::Timing::Sampled(s) => {
            // 2π / 4096 per count on both revolute joints.
            for q in &s.sensor.quantum {
                assert!((q - std::f64::consts::TAU / 4096.0).abs() < 1e-15, "{q}");
            }
        }
        other => panic!("{other:?}"),
    }
    // A different count gives a different plan (the comparison can fail).
    assert_ne!(with(Value::Float(8192.0)).timing, array.timing);
}

#[test]
fn the_schema_knows_both_keys() {
    let schema = dcarc_sim::schema::scenario_schema();
    let v = jsonschema::draft7::new(&schema).expect("the schema compiles");
    let json = |d: &Table| serde_json::to_value(d).unwrap();
    let mut d = randomized(doc(SAMPLED), 4, 0.1);
    d["sensor"]
        .as_table_mut()
        .unwrap()
        .insert("encoder_counts".into(), Value::Integer(4096));
    assert!(v.is_valid(&json(&d)));
    plan(&d);
    // A misspelt key and a missing scale are refused by the schema as by the parser.
    for bad in ["{ seed = 1, scal = 0.1 }", "{ seed = 1 }"] {
        let mut d = doc(SAMPLED);
        let t: Table = format!("r = {bad}").parse().unwrap();
        plant(&mut d).insert("randomize".into(), t["r"].clone());
        assert!(!v.is_valid(&json(&d)), "{bad}");
        assert!(try_plan(&d).is_err(), "{bad}");
    }
}
