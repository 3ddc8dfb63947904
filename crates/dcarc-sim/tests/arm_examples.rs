//! Every manipulator example (`examples/arm/`) designs and runs (briefly),
//! and its numbers agree with what the example promises: continuous runs are
//! covered by their theorem and the envelope held; the sampled linear motor
//! tracks to micrometres; the payload example picks up its load.

use dcarc_sim::arm::ArmRecording;
use dcarc_sim::arm::{resolve, simulate_arm, ArmSetup};
use std::path::{Path, PathBuf};

fn example(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples/arm")
        .join(name)
}

/// The example with `t_end` shortened (a payload change kept inside the run).
fn short(name: &str, t_end: f64) -> ArmSetup {
    let path = example(name);
    let text = std::fs::read_to_string(&path).unwrap();
    let mut doc: toml::Table = text.parse().unwrap();
    doc["simulation"]["t_end"] = toml::Value::Float(t_end);
    if let Some(c) = doc["plant"]
        .get_mut("payload")
        .and_then(|p| p.get_mut("change"))
        .and_then(|c| c.as_table_mut())
    {
        let t = c["t"].as_float().unwrap().min(0.5 * t_end);
        c.insert("t".into(), toml::Value::Float(t));
    }
    let text = toml::to_string(&doc).unwrap();
    let plan = resolve::plan_from_str(&text, path.parent().unwrap(), dcarc_sim::arm::urdf::load)
        .unwrap_or_else(|e| panic!("{name}: {e}"));
    ArmSetup::from_plan(plan).unwrap_or_else(|e| panic!("{name}: {e}"))
}

#[test]
fn every_example_runs_and_continuous_ones_are_covered() {
    let mut names: Vec<String> = std::fs::read_dir(example(""))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".toml"))
        .collect();
    names.sort();
    assert!(names.len() >= 6, "{names:?}");
    for name in names {
        let setup = short(&name, 0.5);
        let mut rec = ArmRecording::default();
        let f = simulate_arm(&setup, &mut rec, None).unwrap();
        assert!(f.stopped.is_none(), "{name}: {:?}", f.stopped);
        let s = &f.summary;
        assert!(rec.len() > 10, "{name}");
        assert_eq!(s.joints.len(), setup.plan.joints());
        assert!(setup.theorem().is_some(), "{name}");
        let continuous = setup.plan.mode() == dcarc_sim::scenario::Mode::Continuous;
        if continuous {
            assert!(
                s.guarantee.covered,
                "{name}: {:?}",
                s.guarantee.not_covered_because
            );
            assert_eq!(s.guarantee.held, Some(true), "{name}");
        } else {
            assert!(!s.guarantee.covered && s.guarantee.held.is_none(), "{name}");
        }
        assert!(s.overall.theta_hat_in_box, "{name}");
        for c in &s.vouched {
            assert!(c.held, "{name}: {c:?}");
        }
    }
}

#[test]
fn the_linear_motor_tracks_to_micrometres() {
    let setup = short("linear_motor_dcarc.toml", 1.0);
    let f = simulate_arm(&setup, &mut ArmRecording::default(), None).unwrap();
    let j = &f.summary.joints[0];
    // 20 mm amplitude at 1 Hz, 1 um encoder, 2 kHz: the error stays within tens of um.
    assert!(j.max_e_final < 5e-5, "{}", j.max_e_final);
    assert!(j.max_tau <= 5.0);
    assert_eq!(setup.sampled.zeta_source, "estimate");
    // Coulomb friction went to the robust term: b = 2 max(|A|) = 0.3.
    assert!(
        (setup.sampled.b[0] - 0.3).abs() < 1e-12,
        "{:?}",
        setup.sampled.b
    );
}

#[test]
fn the_payload_is_picked_up() {
    let setup = short("planar2_dcarc_sampled.toml", 6.0);
    let mut rec = ArmRecording::default();
    let f = simulate_arm(&setup, &mut rec, None).unwrap();
    let pl = &setup.plan.plant;
    let ch = pl.payload_change.as_ref().unwrap();
    let j = pl
        .param_names
        .iter()
        .position(|n| n == "payload.m")
        .unwrap();
    assert_eq!((pl.theta[j], ch.theta[j]), (0.0, 1.5));
    assert_eq!(f.summary.theta_true[j], 1.5);
    // The estimate of the payload mass moves towards the load after it is picked up at 3 s.
    let t = rec.t();
    let th = rec.column(dcarc_sim::arm::ArmQuantity::ThetaHat(j));
    let at = |tt: f64| th[t.iter().position(|&x| x >= tt).unwrap()];
    assert!(at(2.99) < 0.3, "before: {}", at(2.99));
    assert!(
        f.summary.theta_hat_final[j] > at(2.99) + 0.15,
        "{} -> {}",
        at(2.99),
        f.summary.theta_hat_final[j]
    );
}

/// The payload example with the change at `tc`, or without a change
/// (`tc = None`; the payload stays at its initial mass 0), sampled or made
/// continuous, over 0.4 s.
fn payload_variant(tc: Option<f64>, continuous: bool) -> ArmSetup {
    let path = example("planar2_dcarc_sampled.toml");
    let mut doc: toml::Table = std::fs::read_to_string(&path).unwrap().parse().unwrap();
    doc["simulation"]["t_end"] = toml::Value::Float(0.4);
    let payload = doc["plant"]["payload"].as_table_mut().unwrap();
    match tc {
        Some(tc) => {
            payload["change"]["t"] = toml::Value::Float(tc);
        }
        None => {
            payload.remove("change");
        }
    }
    if continuous {
        let sim = doc["simulation"].as_table_mut().unwrap();
        sim.insert("mode".into(), toml::Value::String("continuous".into()));
        sim.remove("sample_period");
        sim.remove("substeps");
        sim.insert("output_interval".into(), toml::Value::Float(1e-3));
        doc.remove("sensor");
        doc["controller"]
            .as_table_mut()
            .unwrap()
            .insert("y_d".into(), toml::Value::String("online".into()));
    }
    let text = toml::to_string(&doc).unwrap();
    let plan = resolve::plan_from_str(&text, path.parent().unwrap(), dcarc_sim::arm::urdf::load)
        .unwrap_or_else(|e| panic!("{e}"));
    ArmSetup::from_plan(plan).unwrap()
}

#[test]
fn a_payload_change_acts_from_its_time_on_not_at_the_last_stage_before_it() {
    // The change falls exactly on a logged time t_c (a sample, or an output time
    // in continuous mode). The integration segment that ends at t_c belongs to
    // the old payload, stage at t = t_c included: the state at t_c must be
    // bit for bit the one of the run without any change, and the next logged
    // state must differ.
    for (continuous, dt) in [(false, 5e-4), (true, 1e-3)] {
        let k = 300.0;
        let tc = k * dt; // the loop's own t_k = k·T_s (or j·Δt_out)
        let (mut a, mut b) = (ArmRecording::default(), ArmRecording::default());
        simulate_arm(&payload_variant(Some(tc), continuous), &mut a, None).unwrap();
        simulate_arm(&payload_variant(None, continuous), &mut b, None).unwrap();
        let i = a
            .t()
            .iter()
            .position(|&t| t == tc)
            .expect("t_c is a logged time");
        for q in [
            dcarc_sim::arm::ArmQuantity::Q(0),
            dcarc_sim::arm::ArmQuantity::DQ(1),
        ] {
            let (qa, qb) = (a.column(q), b.column(q));
            let first_diff = (0..=i).find(|&r| qa[r].to_bits() != qb[r].to_bits());
            assert_eq!(
                first_diff, None,
                "continuous = {continuous}: rows up to t_c (row {i})"
            );
            assert_ne!(qa[i + 1], qb[i + 1], "continuous = {continuous}: after t_c");
        }
    }
}
