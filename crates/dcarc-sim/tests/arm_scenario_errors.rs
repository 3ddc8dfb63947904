//! Every rule of a manipulator scenario: a valid base document with one
//! field changed is refused with an error that names the key path, the
//! value and the rule (and, for a misspelt key or parameter name, the
//! closest known one). The bases are the shipped examples
//! `examples/arm/linear_motor_dcarc.toml` (inline joint, sampled) and
//! `examples/arm/planar2_dcarc.toml` (URDF, continuous).

use dcarc_sim::arm::resolve::plan_from_str;
use dcarc_sim::arm::urdf::load;
use dcarc_sim::scenario::ScenarioError;
use std::path::{Path, PathBuf};
use toml::{Table, Value};

fn dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/arm")
}

fn base(name: &str) -> Table {
    std::fs::read_to_string(dir().join(name))
        .unwrap()
        .parse()
        .unwrap()
}

/// The table at the dotted `path` (created as needed).
fn table_at<'a>(doc: &'a mut Table, path: &[&str]) -> &'a mut Table {
    let mut t = doc;
    for k in path {
        t = t
            .entry(k.to_string())
            .or_insert_with(|| Value::Table(Table::new()))
            .as_table_mut()
            .unwrap();
    }
    t
}

/// An edit: set `path` to a value, or delete it (`None`).
type Edit = (&'static str, Option<Value>);

fn apply(mut doc: Table, edits: &[Edit]) -> String {
    for (path, v) in edits {
        let parts: Vec<&str> = path.split('.').collect();
        let (last, head) = parts.split_last().unwrap();
        let t = table_at(&mut doc, head);
        match v {
            Some(v) => {
                t.insert(last.to_string(), v.clone());
            }
            None => {
                t.remove(*last);
            }
        }
    }
    toml::to_string(&doc).unwrap()
}

fn f(v: f64) -> Option<Value> {
    Some(Value::Float(v))
}
fn s(v: &str) -> Option<Value> {
    Some(Value::String(v.into()))
}
fn fs(v: &[f64]) -> Option<Value> {
    Some(Value::Array(v.iter().map(|x| Value::Float(*x)).collect()))
}
fn raw(text: &str) -> Option<Value> {
    let t: Table = format!("x = {text}").parse().unwrap();
    Some(t["x"].clone())
}

fn error(doc: &str) -> ScenarioError {
    match plan_from_str(doc, &dir(), load) {
        Ok(_) => panic!("accepted:\n{doc}"),
        Err(e) => e,
    }
}

/// (case, base, edits, path (or message fragment for parse errors), value fragment, rule fragment)
type Case = (
    &'static str,
    &'static str,
    Vec<Edit>,
    &'static str,
    &'static str,
    &'static str,
);

const MOTOR: &str = "linear_motor_dcarc.toml";
const PLANAR: &str = "planar2_dcarc.toml";

fn cases() -> Vec<Case> {
    vec![
        // [plant]
        ("no model", MOTOR, vec![("plant.joint", None)], "plant.urdf", "(missing)", "a URDF"),
        ("both models", PLANAR, vec![("plant.joint", raw("{ kind = \"prismatic\", mass = 1.0, range = [0.0, 1.0] }"))], "plant.joint", "(given)", "not both"),
        ("tip without urdf", MOTOR, vec![("plant.tip", s("x"))], "plant.tip", "\"x\"", "only used with plant.urdf"),
        ("unknown tip", PLANAR, vec![("plant.tip", s("tol"))], "plant.tip", "\"tol\"", "no such link"),
        ("missing urdf file", PLANAR, vec![("plant.urdf", s("nothere.urdf"))], "plant.urdf", "nothere.urdf", "readable URDF"),
        ("gravity", MOTOR, vec![("plant.gravity", fs(&[0.0, f64::NAN, 0.0]))], "plant.gravity[1]", "NaN", "finite"),
        ("mass", MOTOR, vec![("plant.joint.mass", f(0.0))], "plant.joint.mass", "0", "> 0"),
        ("axis", MOTOR, vec![("plant.joint.axis", fs(&[0.0, 0.0, 0.0]))], "plant.joint.axis", "[0.0, 0.0, 0.0]", "zero vector"),
        ("range", MOTOR, vec![("plant.joint.range", fs(&[0.1, -0.1]))], "plant.joint.range", "[0.1, -0.1]", "lower < upper"),
        ("pitch", MOTOR, vec![("plant.joint.cogging.pitch", f(-1.0))], "plant.joint.cogging.pitch", "-1", "> 0"),
        ("harmonics", MOTOR, vec![("plant.joint.cogging.harmonics", raw("[1, 1]"))], "plant.joint.cogging.harmonics[1]", "1", "distinct"),
        ("cogging sin", MOTOR, vec![("plant.joint.cogging.sin", fs(&[0.1]))], "plant.joint.cogging.sin", "length 1", "one per harmonic"),
        ("rotor inertia inline", MOTOR, vec![("plant.rotor_inertia", fs(&[0.1]))], "plant.rotor_inertia", "(given)", "moving mass"),
        ("payload inline", MOTOR, vec![("plant.payload", raw("{ frame = \"tool\", mass = 1.0 }"))], "plant.payload.frame", "\"tool\"", "no frames"),
        ("payload frame", PLANAR, vec![("plant.payload", raw("{ frame = \"tol\", mass = 1.0 }"))], "plant.payload.frame", "\"tol\"", "no such frame"),
        ("payload both forms", PLANAR, vec![("plant.payload", raw("{ frame = \"tool\", mass = 1.0, params = [1, 0, 0, 0, 0, 0, 0, 0, 0, 0] }"))], "plant.payload.params", "(given)", "not both"),
        ("payload mass", PLANAR, vec![("plant.payload", raw("{ frame = \"tool\", mass = -1.0 }"))], "plant.payload.mass", "-1", ">= 0"),
        ("payload change time", PLANAR, vec![("plant.payload", raw("{ frame = \"tool\", mass = 0.0, change = { t = 60.0, mass = 1.0 } }"))], "plant.payload.change.t", "60", "inside (0, t_end)"),
        ("theta name", PLANAR, vec![("plant.theta", raw("{ \"link2.mm\" = 3.0 }"))], "plant.theta.\"link2.mm\"", "link2.mm", "did you mean `link2.m`?"),
        ("nominal name", PLANAR, vec![("plant.nominal", raw("{ \"lnk1.m\" = 3.0 }"))], "plant.nominal.\"lnk1.m\"", "lnk1.m", "did you mean `link1.m`?"),
        ("box name", PLANAR, vec![("plant.box", raw("{ \"link9.m\" = [1.0, 2.0] }"))], "plant.box.\"link9.m\"", "link9.m", "not a parameter of this arm"),
        ("box order", PLANAR, vec![("plant.box", raw("{ \"link2.m\" = [3.0, 2.0] }"))], "plant.box.\"link2.m\"", "3", "<= its upper bound"),
        ("randomize scale", PLANAR, vec![("plant.randomize", raw("{ seed = 1, scale = 1.0 }"))], "plant.randomize.scale", "1", "in [0, 1)"),
        ("randomize leaves the box", PLANAR, vec![("plant.randomize", raw("{ scale = 0.2 }"))], "plant.randomize.scale", "0.2", "leaves its box"),
        ("theta outside box", PLANAR, vec![("plant.theta", raw("{ \"link2.m\" = 9.0 }"))], "plant.theta.\"link2.m\"", "9", "must lie in its box"),
        ("no box", PLANAR, vec![("plant.box_relative", None), ("plant.box", None)], "plant.box_relative", "(missing)", "parameter box is required"),
        ("negative box_relative", PLANAR, vec![("plant.box_relative", f(-0.1))], "plant.box_relative", "-0.1", ">= 0"),
        ("absolute and relative", MOTOR, vec![("plant.box_relative", f(0.1))], "plant.box_relative", "0.1", "not both"),
        ("theta_min alone", MOTOR, vec![("plant.theta_max", None)], "plant.theta_max", "(missing)", "required with plant.theta_min"),
        ("theta_min length", MOTOR, vec![("plant.theta_min", fs(&[0.0]))], "plant.theta_min", "length 1", "one per parameter"),
        ("q0 length", PLANAR, vec![("plant.q0", fs(&[0.0]))], "plant.q0", "length 1", "one per joint"),
        ("dq0 finite", PLANAR, vec![("plant.dq0", fs(&[0.0, f64::INFINITY]))], "plant.dq0[1]", "inf", "finite"),
        ("disturbance count", PLANAR, vec![("plant.disturbance", raw("[{ kind = \"zero\" }]"))], "plant.disturbance", "(1 entries)", "2 entries"),
        ("disturbance rule", PLANAR, vec![("plant.disturbance", raw("[{ kind = \"zero\" }, { kind = \"sinusoid\", amplitude = -1.0, frequency_hz = 1.0 }]"))], "plant.disturbance[1].amplitude", "-1", ">= 0"),
        ("delta", PLANAR, vec![("plant.delta", fs(&[0.1, -0.1]))], "plant.delta[1]", "-0.1", ">= 0"),
        ("friction f_v", PLANAR, vec![("plant.friction.f_v", fs(&[-1.0, 0.0]))], "plant.friction.f_v[0]", "-1", ">= 0"),
        ("friction v_c", PLANAR, vec![("plant.friction.v_c", fs(&[0.01, 0.0]))], "plant.friction.v_c[1]", "0", "> 0"),
        ("rotor inertia length", PLANAR, vec![("plant.rotor_inertia", fs(&[0.1]))], "plant.rotor_inertia", "length 1", "one per joint"),
        ("joint ranges", PLANAR, vec![("plant.joint_ranges", raw("[[0.0, 1.0], [1.0, 1.0]]"))], "plant.joint_ranges[1]", "[1.0, 1.0]", "lower < upper"),
        // [reference]
        ("references per joint", PLANAR, vec![("reference.joints", raw("[{ kind = \"constant\", value = 0.0 }]"))], "reference.joints", "(1 references)", "2 entries"),
        ("smoothness", PLANAR, vec![("reference.joints", raw("[{ kind = \"constant\", value = 0.0 }, { kind = \"point_to_point\", y0 = 0.0, y1 = 1.0, duration = 1.0, smoothness = 1 }]"))], "reference.joints[1].smoothness", "1", ">= 2"),
        ("filter order", PLANAR, vec![("reference.joints", raw("[{ kind = \"constant\", value = 0.0 }, { kind = \"filtered_square\", amplitude = 1.0, period = 2.0, omega = 10.0, order = 2 }]"))], "reference.joints[1].order", "2", ">= 3"),
        ("via times", PLANAR, vec![("reference", raw("{ kind = \"via_points\", times = [0.0, 1.0, 1.0], points = [[0.0, 0.0], [1.0, 1.0], [0.0, 0.0]] }"))], "reference.times[2]", "1", "strictly increasing"),
        ("via points", PLANAR, vec![("reference", raw("{ kind = \"via_points\", times = [0.0, 1.0], points = [[0.0, 0.0], [1.0]] }"))], "reference.points[1]", "length 1", "one per joint"),
        ("via count", PLANAR, vec![("reference", raw("{ kind = \"via_points\", times = [0.0], points = [[0.0, 0.0]] }"))], "reference.times", "[0.0]", "at least 2"),
        // [controller]
        ("key the law does not read", PLANAR, vec![("controller.k_d", f(1.0))], "controller.k_d", "(given)", "not used by law = \"dcarc\""),
        ("missing key", PLANAR, vec![("controller.epsilon", None)], "controller.epsilon", "(missing)", "required for law = \"dcarc\""),
        ("lambda", PLANAR, vec![("controller.lambda", fs(&[1.0, 0.0]))], "controller.lambda[1]", "0", "> 0"),
        ("k_s length", PLANAR, vec![("controller.k_s", fs(&[1.0]))], "controller.k_s", "length 1", "one per joint"),
        ("k_s matrix", PLANAR, vec![("controller.k_s", raw("[[1.0, 0.0], [0.0, -1.0]]"))], "controller.k_s", "-1", "positive definite"),
        ("k_s shape", PLANAR, vec![("controller.k_s", raw("[[1.0, 0.0]]"))], "controller.k_s", "[[1.0, 0.0]]", "2 rows of 2"),
        ("gamma", PLANAR, vec![("controller.gamma", f(-1.0))], "controller.gamma", "-1", ">= 0"),
        ("epsilon", PLANAR, vec![("controller.epsilon", f(0.0))], "controller.epsilon", "0", "> 0"),
        ("zeta length", PLANAR, vec![("controller.zeta", fs(&[1.0, 2.0]))], "controller.zeta", "length 2", "zeta_1"),
        ("zeta_safety", PLANAR, vec![("controller.zeta_safety", f(0.5))], "controller.zeta_safety", "0.5", ">= 1"),
        ("zeta_safety given", PLANAR, vec![("controller.zeta", fs(&[1.0, 1.0, 0.0, 0.0])), ("controller.zeta_safety", f(2.0))], "controller.zeta_safety", "2", "only used with zeta = \"estimate\""),
        ("e_max required", PLANAR, vec![("controller.e_max", None)], "controller.e_max", "(missing)", "required with zeta = \"estimate\""),
        ("mu", PLANAR, vec![("controller.mu", f(0.0))], "controller.mu", "0", "> 0"),
        ("bounded name", PLANAR, vec![("controller.bounded", raw("[\"joint1.f_cc\"]"))], "controller.bounded[0]", "joint1.f_cc", "did you mean `joint1.f_c`?"),
        ("bounded column", PLANAR, vec![("controller.bounded", raw("[\"link2.m\"]"))], "controller.bounded[0]", "link2.m", "state-independent bound"),
        ("theta_hat0 box", PLANAR, vec![("controller.theta_hat0", raw("[7.0, 1.98, 0, 0, 0.00955833333333333, 0, 0.6566583333333338, 0, 0, 0.6601500000000002, 9.0, 0.64, 0, 0, 0.00147333333333333, 0, 0.1717233333333329, 0, 0, 0.1717233333333329, 1.0, 2.0, 0.5, 1.0]"))], "controller.theta_hat0[10]", "9", "must lie in its box"),
        ("y_d table law", PLANAR, vec![("controller.law", s("arc")), ("controller.zeta", None), ("controller.e_max", None), ("controller.y_d", s("table"))], "controller.y_d", "\"table\"", "does not use Y_d"),
        ("y_d table continuous", PLANAR, vec![("controller.y_d", s("table"))], "controller.y_d", "\"table\"", "only allowed in sampled mode"),
        ("robust for pd", PLANAR, vec![("controller.law", s("pd")), ("controller.lambda", None), ("controller.k_s", None), ("controller.gamma", None), ("controller.epsilon", None), ("controller.zeta", None), ("controller.e_max", None), ("controller.k_p", f(100.0)), ("controller.k_d", f(20.0)), ("controller.robust", s("quadratic"))], "controller.robust", "\"quadratic\"", "no robust term"),
        ("tau_max", PLANAR, vec![("controller.tau_max", fs(&[1.0, 0.0]))], "controller.tau_max[1]", "0", "> 0"),
        ("fault_tau", PLANAR, vec![("controller.fault_tau", fs(&[1.0]))], "controller.fault_tau", "length 1", "one per joint"),
        ("design_samples", PLANAR, vec![("controller.design_samples", raw("0"))], "controller.design_samples", "0", "1..=1000000"),
        // [simulation], [sensor]
        ("sensor in continuous mode", PLANAR, vec![("sensor.encoder_counts", fs(&[1000.0, 1000.0]))], "sensor.encoder_counts", "[1000.0, 1000.0]", "only allowed in sampled mode"),
        ("velocity in continuous mode", PLANAR, vec![("sensor.velocity", s("difference"))], "sensor.velocity", "difference", "only allowed in sampled mode"),
        ("encoder length", MOTOR, vec![("sensor.encoder_counts", fs(&[1.0, 2.0]))], "sensor.encoder_counts", "length 2", "one per joint"),
        ("encoder scalar", MOTOR, vec![("sensor.encoder_counts", f(-1.0))], "sensor.encoder_counts", "-1", ">= 0"),
        ("encoder scalar in continuous mode", PLANAR, vec![("sensor.encoder_counts", f(4096.0))], "sensor.encoder_counts", "4096", "only allowed in sampled mode"),
        ("filter cutoff missing", MOTOR, vec![("sensor.velocity", s("filter"))], "sensor.velocity_cutoff_hz", "(missing)", "required with velocity = \"filter\""),
        ("filter cutoff nyquist", MOTOR, vec![("sensor.velocity", s("filter")), ("sensor.velocity_cutoff_hz", f(1500.0))], "sensor.velocity_cutoff_hz", "1500", "Nyquist"),
        ("cutoff without filter", MOTOR, vec![("sensor.velocity_cutoff_hz", f(100.0))], "sensor.velocity_cutoff_hz", "100", "only used with velocity = \"filter\""),
        ("noise", MOTOR, vec![("sensor.noise_std_q", fs(&[-1.0]))], "sensor.noise_std_q[0]", "-1", ">= 0"),
        ("sample period", MOTOR, vec![("simulation.sample_period", None)], "simulation.sample_period", "(missing)", "required in sampled mode"),
        ("t_end", MOTOR, vec![("simulation.t_end", f(-1.0))], "simulation.t_end", "-1", "> 0"),
    ]
}

#[test]
fn every_rule_names_the_key_the_value_and_the_rule() {
    let mut failures = Vec::new();
    for (name, b, edits, path, value, rule) in cases() {
        let text = apply(base(b), &edits);
        match error(&text) {
            ScenarioError::Field(e) => {
                if e.path != path || !e.value.contains(value) || !e.rule.contains(rule) {
                    failures.push(format!(
                        "{name}: got `{e}`, expected path `{path}`, value with `{value}`, rule with `{rule}`"
                    ));
                }
            }
            other => failures.push(format!("{name}: not a field error: {other}")),
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn unknown_keys_get_the_closest_known_one_with_a_snippet() {
    for (b, edits, word, hint) in [
        (
            PLANAR,
            vec![("controller.lamda", f(1.0))],
            "lamda",
            "did you mean `lambda`?",
        ),
        (
            PLANAR,
            vec![("plant.box_relativ", f(0.3))],
            "box_relativ",
            "did you mean `box_relative`?",
        ),
        (
            MOTOR,
            vec![("sensor.encoder_count", fs(&[1.0]))],
            "encoder_count",
            "did you mean `encoder_counts`?",
        ),
        (
            MOTOR,
            vec![("plant.joint.mas", f(1.0))],
            "mas",
            "did you mean `mass`?",
        ),
    ] {
        let text = apply(base(b), &edits);
        let e = error(&text).to_string();
        assert!(e.contains(word) && e.contains(hint), "{e}");
        assert!(e.contains("line "), "no snippet: {e}");
    }
    // A wrong kind of gain is explained.
    let text = apply(base(PLANAR), &[("controller.k_s", s("big"))]);
    let e = error(&text).to_string();
    assert!(
        e.contains("controller.k_s") && e.contains("a diagonal"),
        "{e}"
    );
}

#[test]
fn a_rule_error_shows_the_line_of_its_key() {
    let text = apply(base(PLANAR), &[("controller.lambda", fs(&[1.0, 0.0]))]);
    let e = error(&text).to_string();
    assert!(e.contains("lambda = [1.0, 0.0]") && e.contains('^'), "{e}");
    // A quoted parameter key is found in the text.
    let text = apply(
        base(PLANAR),
        &[("plant.box", raw("{ \"link9.m\" = [1.0, 2.0] }"))],
    );
    let e = error(&text).to_string();
    assert!(e.contains("\"link9.m\"") && e.contains('^'), "{e}");
}

#[test]
fn a_single_input_loader_refuses_a_manipulator_file_by_name() {
    let text = std::fs::read_to_string(dir().join(PLANAR)).unwrap();
    let kind = dcarc_sim::Document::from_text(text.as_str(), &dir())
        .unwrap()
        .kind;
    assert_eq!(kind, dcarc_sim::PlantKind::Manipulator);
    let e = dcarc_sim::siso::Plan::from_toml_str(&text)
        .unwrap_err()
        .to_string();
    assert!(e.contains("manipulator"), "{e}");
}

mod no_panic {
    use super::*;
    use proptest::prelude::*;

    /// One step down a document.
    #[derive(Debug, Clone)]
    enum Step {
        Key(String),
        Index(usize),
    }

    /// Every leaf of a document with its path.
    fn leaves(v: &Value, at: Vec<Step>, out: &mut Vec<Vec<Step>>) {
        match v {
            Value::Table(t) => {
                for (k, x) in t {
                    let mut p = at.clone();
                    p.push(Step::Key(k.clone()));
                    leaves(x, p, out);
                }
            }
            Value::Array(a) => {
                for (i, x) in a.iter().enumerate() {
                    let mut p = at.clone();
                    p.push(Step::Index(i));
                    leaves(x, p, out);
                }
            }
            _ => out.push(at),
        }
    }

    fn set_leaf(v: &mut Value, path: &[Step], new: Value) {
        let mut cur = v;
        for step in path {
            cur = match step {
                Step::Key(k) => cur.get_mut(k.as_str()).unwrap(),
                Step::Index(i) => cur.get_mut(*i).unwrap(),
            };
        }
        *cur = new;
    }

    fn weird() -> impl Strategy<Value = Value> {
        prop_oneof![
            Just(Value::Float(f64::NAN)),
            Just(Value::Float(f64::INFINITY)),
            Just(Value::Float(-1.0)),
            Just(Value::Float(0.0)),
            Just(Value::Float(1e300)),
            Just(Value::Float(1e-300)),
            Just(Value::Integer(0)),
            Just(Value::Integer(-3)),
            Just(Value::String("x".into())),
            Just(Value::Array(vec![])),
            (-1e3f64..1e3).prop_map(Value::Float),
        ]
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]
        /// One leaf of a shipped example replaced by an odd value: refused
        /// with an error or designed and run briefly, never a panic.
        #[test]
        fn odd_values_never_panic(which in 0usize..4, leaf in 0usize..1000, value in weird()) {
            let name = ["linear_motor_dcarc.toml", "planar2_dcarc.toml", "planar2_dcarc_sampled.toml", "planar2_arc.toml"][which];
            let mut doc = Value::Table(base(name));
            let mut all = Vec::new();
            leaves(&doc, Vec::new(), &mut all);
            let path = all[leaf % all.len()].clone();
            set_leaf(&mut doc, &path, value);
            // A short, cheap run, whatever the file said (a value set by the edit is kept).
            if let Some(sim) = doc.get_mut("simulation").and_then(|s| s.as_table_mut()) {
                if sim.get("t_end").and_then(Value::as_float).is_some_and(|t| t > 0.05) {
                    sim.insert("t_end".into(), Value::Float(0.05));
                }
                sim.entry("max_steps").or_insert(Value::Integer(20_000));
            }
            if let Some(c) = doc.get_mut("controller").and_then(|s| s.as_table_mut()) {
                c.entry("design_samples").or_insert(Value::Integer(50));
            }
            let text = toml::to_string(&doc).unwrap();
            if let Ok(plan) = plan_from_str(&text, &dir(), load) {
                if let Ok(setup) = dcarc_sim::arm::ArmSetup::from_plan(plan) {
                    let _ = dcarc_sim::arm::simulate_arm(&setup, &mut dcarc_sim::sim::NullObserver, None);
                }
            }
        }
    }
}
