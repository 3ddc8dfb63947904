//! Theorems R-A and R-C along whole simulated runs, and the honesty of the
//! guarantee record:
//! - part A's envelope holds at every evaluation point on continuous-time,
//!   exact-sensing runs of randomly drawn physical arms (URDFs written here)
//!   within the theorems' hypotheses (|d_i| ≤ δ_i, θ in the box), for ARC and DCARC;
//! - part B (d = 0 ⇒ e → 0) on a long run;
//! - the sampled loop converges to the continuous one as T_s → 0;
//! - every hypothesis that breaks shows as a "not covered" reason, and a ζ
//!   that is too small shows as a worst (R8) ratio above 1.

use dcarc_sim::arm::resolve::plan_from_str;
use dcarc_sim::arm::{simulate_arm, ArmRunSummary, ArmSetup};
use dcarc_sim::arm::{ArmQuantity, ArmRecording};
use dcarc_sim::sim::{Finished, NullObserver};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::{Path, PathBuf};

fn examples() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/arm")
}

fn setup_in(text: &str, dir: &Path) -> ArmSetup {
    let plan = plan_from_str(text, dir, dcarc_sim::arm::urdf::load)
        .unwrap_or_else(|e| panic!("{e}\n{text}"));
    ArmSetup::from_plan(plan).unwrap_or_else(|e| panic!("{e}"))
}

fn run(setup: &ArmSetup) -> Finished<ArmRunSummary> {
    let f = simulate_arm(setup, &mut NullObserver, None).unwrap();
    assert!(f.stopped.is_none(), "{:?}", f.stopped);
    f
}

/// A planar arm of `n` revolute z-joints in the vertical x–y plane of its
/// base (gravity along −y), links of length `l_i` along x, each a uniform bar
/// of mass `m_i` with a point mass `tip_i` at its end.
fn planar_urdf(n: usize, rng: &mut ChaCha8Rng) -> String {
    let mut s =
        String::from("<?xml version=\"1.0\"?>\n<robot name=\"random\">\n<link name=\"base\"/>\n");
    let mut parent = "base".to_string();
    let mut offset = 0.0;
    for i in 0..n {
        let l: f64 = 0.2 + 0.3 * rng.random::<f64>();
        let m: f64 = 0.5 + 4.0 * rng.random::<f64>();
        let tip: f64 = 2.0 * rng.random::<f64>();
        let mt = m + tip;
        let cx = (m * l / 2.0 + tip * l) / mt;
        // Bar about its centre: Izz = m l²/12 (plus a small thickness), moved to the COM, plus the tip.
        let b = 0.04;
        let izz = m * (l * l + b * b) / 12.0 + m * (l / 2.0 - cx).powi(2) + tip * (l - cx).powi(2);
        let ixx = m * 2.0 * b * b / 12.0 + 1e-4;
        let iyy = izz;
        let name = format!("l{}", i + 1);
        s += &format!(
            "<joint name=\"j{}\" type=\"revolute\"><parent link=\"{parent}\"/><child link=\"{name}\"/>\
             <origin xyz=\"{offset} 0 0\" rpy=\"0 0 0\"/><axis xyz=\"0 0 1\"/>\
             <limit lower=\"-3\" upper=\"3\" effort=\"100\" velocity=\"10\"/></joint>\n\
             <link name=\"{name}\"><inertial><origin xyz=\"{cx} 0 0\" rpy=\"0 0 0\"/><mass value=\"{mt}\"/>\
             <inertia ixx=\"{ixx}\" ixy=\"0\" ixz=\"0\" iyy=\"{iyy}\" iyz=\"0\" izz=\"{izz}\"/></inertial></link>\n",
            i + 1
        );
        parent = name;
        offset = l;
    }
    s += "</robot>\n";
    s
}

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("dcarc_arm_{tag}_{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A continuous exact-sensing scenario for the random arm `robot.urdf` in `dir`.
fn random_scenario(
    law: &str,
    n: usize,
    rng: &mut ChaCha8Rng,
    t_end: f64,
    link1_mass: f64,
) -> String {
    let mut joints = Vec::new();
    let mut dist = Vec::new();
    for _ in 0..n {
        let a = 0.2 + 0.4 * rng.random::<f64>();
        let f = 0.2 + 0.5 * rng.random::<f64>();
        joints.push(format!(
            "{{ kind = \"sinusoids\", terms = [{{ amplitude = {a}, frequency_hz = {f} }}] }}"
        ));
        let d = 0.3 * rng.random::<f64>();
        let fd = 0.5 + 2.0 * rng.random::<f64>();
        dist.push(format!(
            "{{ kind = \"sinusoid\", amplitude = {d}, frequency_hz = {fd} }}"
        ));
    }
    let zeta = if law == "dcarc" {
        "zeta = \"estimate\"\ne_max = 0.5\ndesign_samples = 400\n"
    } else {
        ""
    };
    let q0: Vec<String> = (0..n)
        .map(|_| format!("{}", 0.2 * (rng.random::<f64>() - 0.5)))
        .collect();
    format!(
        "name = \"random\"\n[plant]\nkind = \"manipulator\"\nurdf = \"robot.urdf\"\ngravity = [0.0, -9.81, 0.0]\n\
         box_relative = 0.4\nfriction = {{ f_v = [{fv}], f_c = [{fc}], v_c = [{vc}] }}\n\
         q0 = [{q0}]\ndisturbance = [{dist}]\n\
         [plant.theta]\n\"link1.m\" = {m1}\n\n\
         [reference]\nkind = \"per_joint\"\njoints = [{joints}]\n\
         [controller]\nlaw = \"{law}\"\nlambda = 6.0\nk_s = 15.0\ngamma = 3.0\nepsilon = 0.05\n{zeta}\
         [simulation]\nmode = \"continuous\"\nt_end = {t_end}\noutput_interval = 0.01\n",
        fv = vec!["0.3"; n].join(", "),
        fc = vec!["0.2"; n].join(", "),
        vc = vec!["0.05"; n].join(", "),
        q0 = q0.join(", "),
        dist = dist.join(", "),
        joints = joints.join(", "),
        m1 = link1_mass,
    )
}

#[test]
fn part_a_envelopes_hold_on_random_arms() {
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    let dir = temp_dir("envelopes");
    let mut checked = 0;
    for case in 0..6 {
        let n = 2 + case % 2;
        let urdf = planar_urdf(n, &mut rng);
        std::fs::write(dir.join("robot.urdf"), &urdf).unwrap();
        for law in ["arc", "dcarc"] {
            // The true link-1 mass a little off the URDF's, inside the 40 % box.
            let nominal: f64 = urdf
                .split("<mass value=\"")
                .nth(1)
                .and_then(|s| s.split('"').next())
                .unwrap()
                .parse()
                .unwrap();
            let truth = nominal * (1.0 + 0.3 * (rng.random::<f64>() - 0.5));
            let text = random_scenario(law, n, &mut rng, 3.0, truth);
            let setup = setup_in(&text, &dir);
            let f = run(&setup);
            let g = &f.summary.guarantee;
            assert!(
                g.covered,
                "case {case} {law}: not covered: {:?}",
                g.not_covered_because
            );
            assert_eq!(
                g.held,
                Some(true),
                "case {case} {law}: envelope exceeded by {} at t = {} (tolerance {})",
                g.envelope_max_excess,
                g.envelope_max_excess_t,
                g.envelope_tolerance
            );
            // The envelope is not vacuous: V came close to it or decayed with it.
            assert!(g.envelope_max_excess <= g.envelope_tolerance);
            assert!(f.summary.k_bar_m > 0.0);
            checked += 1;
        }
    }
    assert_eq!(checked, 12);
}

#[test]
fn part_b_without_disturbance_the_error_goes_to_zero() {
    // planar2 without friction (R-B for ARC needs no bounded part), d = 0, a long run.
    let text = std::fs::read_to_string(examples().join("planar2_arc.toml")).unwrap();
    assert!(
        text.contains(", \"joint1.f_v\" = 1.2 }"),
        "the example changed"
    );
    let text = text
        .replace(
            "friction = { v_c = [0.01, 0.01] }       # f_v, f_c columns, nominal from <dynamics>",
            "",
        )
        .replace(", \"joint1.f_v\" = 1.2 }", " }")
        .replace("t_end = 6.0", "t_end = 30.0")
        .replace(
            "output_interval = 2e-3",
            "output_interval = 0.05\nfinal_window = 5.0",
        );
    let text = {
        // drop the disturbance
        let mut doc: toml::Table = text.parse().unwrap();
        doc["plant"].as_table_mut().unwrap().remove("disturbance");
        doc["plant"]
            .as_table_mut()
            .unwrap()
            .insert("q0".into(), toml::Value::try_from(vec![0.5, -0.4]).unwrap());
        toml::to_string(&doc).unwrap()
    };
    let setup = setup_in(&text, &examples());
    let f = run(&setup);
    let m = &f.summary.overall;
    assert!(
        f.summary.guarantee.held == Some(true),
        "{:?}",
        f.summary.guarantee
    );
    // From about 0.6 rad to under 1e-3 of it in the last 5 s.
    assert!(m.max_e > 0.5, "{}", m.max_e);
    assert!(
        m.max_e_final < 1e-3 * m.max_e,
        "final-window max ||e|| = {}",
        m.max_e_final
    );
}

/// The sampled loop with exact sensing at `ts`, and the continuous one, at the same times.
#[test]
fn sampled_converges_to_continuous_as_ts_goes_to_zero() {
    let base = std::fs::read_to_string(examples().join("planar2_arc.toml"))
        .unwrap()
        .replace("t_end = 6.0", "t_end = 1.0")
        .replace("output_interval = 2e-3", "output_interval = 0.01");
    let q1_at = |text: &str| -> Vec<f64> {
        let setup = setup_in(text, &examples());
        let mut rec = ArmRecording::default();
        let f = simulate_arm(&setup, &mut rec, None).unwrap();
        assert!(f.stopped.is_none());
        let t = rec.t().to_vec();
        let q = rec.column(ArmQuantity::Q(0)).to_vec();
        let q2 = rec.column(ArmQuantity::Q(1)).to_vec();
        [0.25, 0.5, 0.75, 1.0]
            .iter()
            .flat_map(|&tt| {
                let i = t.iter().position(|&x| (x - tt).abs() < 1e-9).unwrap();
                [q[i], q2[i]]
            })
            .collect()
    };
    let continuous = q1_at(&base);
    let mut errs = Vec::new();
    for ts in [1e-3, 2.5e-4, 6.25e-5] {
        let text = base.replace(
            "mode = \"continuous\"",
            &format!("mode = \"sampled\"\nsample_period = {ts}\nsubsteps = 2"),
        );
        let q = q1_at(&text);
        let e = q
            .iter()
            .zip(&continuous)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        errs.push(e);
    }
    // Each quartering of T_s cuts the difference (zero-order hold: about linearly).
    assert!(
        errs[1] < 0.5 * errs[0] && errs[2] < 0.5 * errs[1],
        "{errs:?}"
    );
    assert!(errs[2] < 1e-3, "{errs:?}");
}

#[test]
fn a_zeta_too_small_shows_as_a_ratio_above_one_and_is_not_covered() {
    let text = std::fs::read_to_string(examples().join("planar2_dcarc.toml"))
        .unwrap()
        .replace("zeta = \"estimate\"", "zeta = [1.0, 0.1, 0.0, 0.0]")
        .replace("t_end = 6.0", "t_end = 1.0");
    let mut doc: toml::Table = text.parse().unwrap();
    doc["plant"]
        .as_table_mut()
        .unwrap()
        .insert("q0".into(), toml::Value::try_from(vec![0.6, -0.3]).unwrap());
    let setup = setup_in(&toml::to_string(&doc).unwrap(), &examples());
    let f = run(&setup);
    let z = f
        .summary
        .vouched
        .iter()
        .find(|c| c.name == "controller.zeta")
        .unwrap();
    assert!(z.worst_ratio > 1.0 && !z.held, "{z:?}");
    let g = &f.summary.guarantee;
    assert!(!g.covered && g.held.is_none());
    assert!(
        g.not_covered_because
            .iter()
            .any(|r| r.contains("controller.zeta does not hold")),
        "{:?}",
        g.not_covered_because
    );
    // With the estimate, the same run's ratio stays below 1.
    let text = text.replace("zeta = [1.0, 0.1, 0.0, 0.0]", "zeta = \"estimate\"");
    let mut doc: toml::Table = text.parse().unwrap();
    doc["plant"]
        .as_table_mut()
        .unwrap()
        .insert("q0".into(), toml::Value::try_from(vec![0.6, -0.3]).unwrap());
    let f = run(&setup_in(&toml::to_string(&doc).unwrap(), &examples()));
    let z = f
        .summary
        .vouched
        .iter()
        .find(|c| c.name == "controller.zeta")
        .unwrap();
    assert!(z.worst_ratio < 1.0 && z.held, "{z:?}");
}

/// The reasons of a run, joined.
fn reasons(text: &str) -> String {
    let f = run(&setup_in(text, &examples()));
    f.summary.guarantee.not_covered_because.join(" | ")
}

#[test]
fn every_broken_hypothesis_is_a_reason() {
    let planar = std::fs::read_to_string(examples().join("planar2_dcarc.toml"))
        .unwrap()
        .replace("t_end = 6.0", "t_end = 1.0");
    // Sampled, quantised, differenced, noisy.
    let r = reasons(&(planar.replace(
        "mode = \"continuous\"",
        "mode = \"sampled\"\nsample_period = 1e-3",
    ) + "\n[sensor]\nencoder_counts = [4096, 4096]\nvelocity = \"difference\"\nnoise_std_dq = [0.001, 0.0]\n"));
    for w in [
        "sampled-data (T_s = 1 ms)",
        "quantised positions (encoder) on joints 1, 2",
        "backward difference",
        "measurement noise on joints 1",
    ] {
        assert!(r.contains(w), "{w}: {r}");
    }
    // Saturation.
    let r = reasons(&planar.replace("e_max = 0.3", "e_max = 0.3\ntau_max = [5.0, 5.0]"));
    assert!(r.contains("actuator saturation active"), "{r}");
    // A disturbance larger than the delta told.
    let r = reasons(&planar.replace("[reference]", "delta = [0.1, 0.1]\n\n[reference]"));
    assert!(r.contains("plant.delta does not hold"), "{r}");
    // A law without a theorem.
    let r = reasons(
        &planar
            .replace("law = \"dcarc\"", "law = \"ac\"")
            .replace("epsilon = 0.05\n", "")
            .replace("zeta = \"estimate\"\n", "")
            .replace("e_max = 0.3\n", ""),
    );
    assert!(r.contains("law = \"ac\" has no guarantee"), "{r}");
    // A payload picked up outside the box.
    let sampled = std::fs::read_to_string(examples().join("planar2_dcarc_sampled.toml"))
        .unwrap()
        .replace("t_end = 6.0", "t_end = 3.5")
        .replace("mass = 1.5", "mass = 4.0");
    let r = reasons(&sampled);
    assert!(
        r.contains("the payload changed at t = 3 s to parameters outside the box (payload.m"),
        "{r}"
    );
    // The region of (R8) left (a prismatic joint: the region matters), in continuous time.
    let motor = std::fs::read_to_string(examples().join("linear_motor_dcarc.toml"))
        .unwrap()
        .replace("mode = \"sampled\"", "mode = \"continuous\"")
        .replace("sample_period = 5e-4\nsubsteps = 4\n", "")
        .replace(
            "[sensor]\nencoder_counts = [1e6]\nvelocity = \"difference\"\n",
            "",
        )
        .replace("t_end = 2.0", "t_end = 0.2")
        .replace("e_max = 5e-3", "e_max = 5e-3\n[plant.q0_placeholder]");
    let motor = motor.replace("\n[plant.q0_placeholder]", "");
    let mut doc: toml::Table = motor.parse().unwrap();
    doc["plant"]
        .as_table_mut()
        .unwrap()
        .insert("q0".into(), toml::Value::try_from(vec![0.02]).unwrap());
    let r = reasons(&toml::to_string(&doc).unwrap());
    assert!(
        r.contains("operating region ||e|| <= e_max = 0.005 of (R8) left at t = 0 s"),
        "{r}"
    );
}

#[test]
fn the_encoder_quantises_what_the_law_sees() {
    let text = std::fs::read_to_string(examples().join("linear_motor_dcarc.toml"))
        .unwrap()
        .replace("t_end = 2.0", "t_end = 0.05")
        .replace("encoder_counts = [1e6]", "encoder_counts = [1e4]");
    let setup = setup_in(&text, &examples());
    let mut rec = ArmRecording::default();
    simulate_arm(&setup, &mut rec, None).unwrap();
    let qm = rec.column(ArmQuantity::QMeas(0));
    let q = rec.column(ArmQuantity::Q(0));
    // 1e4 counts per metre: multiples of 0.1 mm, within half a count of the truth.
    for (m, t) in qm.iter().zip(q).take(qm.len() - 1) {
        let k = m / 1e-4;
        assert!((k - k.round()).abs() < 1e-6, "{m}");
        assert!((m - t).abs() <= 0.5e-4 + 1e-12, "{m} vs {t}");
    }
    assert!(qm.iter().any(|&m| m != 0.0));
}
