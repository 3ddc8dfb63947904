//! Every rule of the scenario schema, one test each: a valid base document
//! with one field changed must be refused with an error that names the exact
//! field path, the offending value and the rule. Then a property test feeds
//! arbitrary and mutated documents through parsing, design and a very short
//! run: nothing may panic.
//!
//! Tests named `gap_*` (and a few rule tests, see their comments) document
//! missing rules or imprecise messages found while writing this file; they
//! fail until the source is fixed.

use dcarc_sim::error::FieldError;
use dcarc_sim::integrate::DpOptions;
use dcarc_sim::noise::GaussianNoise;
use dcarc_sim::reference::ReferenceSpec;
use dcarc_sim::scenario::{IntegratorKind, Mode};
use dcarc_sim::sim::{simulate, Observer, Row, Setup};
use dcarc_sim::{Scenario, ScenarioError};
use proptest::prelude::*;
use std::time::{Duration, Instant};
use toml::{Table, Value};

/// A valid continuous-mode scenario (short run).
const BASE: &str = r#"
name = "base"
description = "valid base document of the scenario error tests"

[plant]
order = 1
regressor = [
    { kind = "constant" },
    { kind = "sin", omega = 2.0 },
    { kind = "tanh", c = 0.05 },
    { kind = "signed_square" },
]
theta = [0.5, 1.0, -0.8, -0.3]
theta_min = [-1.0, 0.0, -2.0, -1.0]
theta_max = [1.0, 2.0, 0.0, 0.5]
x0 = [0.3]
disturbance = { kind = "sinusoid", amplitude = 0.2, frequency_hz = 2.0 }

[reference]
kind = "sinusoids"
terms = [
    { amplitude = 1.0, frequency_hz = 0.25 },
    { amplitude = 0.3, frequency_hz = 0.7, phase_rad = 1.0 },
]

[controller]
law = "dcarc"
k = 10.0
epsilon = 0.005
gamma = [20.0, 20.0, 20.0, 20.0]
delta_phi = "computed"

[simulation]
mode = "continuous"
integrator = "dopri5"
rtol = 1e-8
atol = 1e-10
t_end = 0.2
output_interval = 0.01

[sensor]
seed = 1
"#;

/// A valid sampled-mode scenario (short run).
const BASE_SAMPLED: &str = r#"
name = "base_sampled"

[plant]
order = 1
regressor = [
    { kind = "constant" },
    { kind = "sin", omega = 2.0 },
    { kind = "tanh", c = 0.05 },
    { kind = "signed_square" },
]
theta = [0.5, 1.0, -0.8, -0.3]
theta_min = [-1.0, 0.0, -2.0, -1.0]
theta_max = [1.0, 2.0, 0.0, 0.5]
x0 = [0.3]
disturbance = { kind = "random_smooth", amplitude = 0.2, knot_period = 0.1, seed = 7 }

[reference]
kind = "sinusoids"
terms = [{ amplitude = 1.0, frequency_hz = 0.25 }]

[controller]
law = "dcarc"
k = 10.0
epsilon = 0.005
gamma = [20.0, 20.0, 20.0, 20.0]
delta_phi = "catalogue"
phi_d = "table"
u_limits = [-20.0, 20.0]

[simulation]
mode = "sampled"
sample_period = 0.001
substeps = 10
t_end = 0.2
output_interval = 0.002

[sensor]
noise_std = [0.001]
quantum = [0.0005]
seed = 42
"#;

// ---------------------------------------------------------------------------
// Editing helpers
// ---------------------------------------------------------------------------

enum Seg {
    Key(String),
    Idx(usize),
}

/// `plant.regressor[2].c` → `[plant, regressor, 2, c]`.
fn segs(path: &str) -> Vec<Seg> {
    let mut out = Vec::new();
    for part in path.split('.') {
        let (key, rest) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        out.push(Seg::Key(key.to_string()));
        for idx in rest.split('[').filter(|s| !s.is_empty()) {
            out.push(Seg::Idx(idx.trim_end_matches(']').parse().expect("index")));
        }
    }
    out
}

/// Sets (`Some`) or deletes (`None`) the value at `path`; creates missing
/// tables on the way. Returns `false` if the structure does not fit.
fn apply(root: &mut Value, path: &str, v: Option<Value>) -> bool {
    let segs = segs(path);
    let (last, parents) = segs.split_last().expect("non-empty path");
    let mut cur = root;
    for s in parents {
        cur = match s {
            Seg::Key(k) => {
                let Some(t) = cur.as_table_mut() else {
                    return false;
                };
                if !t.contains_key(k) {
                    t.insert(k.clone(), Value::Table(Table::new()));
                }
                match t.get_mut(k) {
                    Some(v) => v,
                    None => return false,
                }
            }
            Seg::Idx(j) => match cur.as_array_mut().and_then(|a| a.get_mut(*j)) {
                Some(v) => v,
                None => return false,
            },
        };
    }
    match (last, v) {
        (Seg::Key(k), Some(v)) => match cur.as_table_mut() {
            Some(t) => {
                t.insert(k.clone(), v);
                true
            }
            None => false,
        },
        (Seg::Key(k), None) => cur.as_table_mut().is_some_and(|t| t.remove(k).is_some()),
        (Seg::Idx(j), Some(v)) => match cur.as_array_mut() {
            Some(a) if *j < a.len() => {
                a[*j] = v;
                true
            }
            Some(a) => {
                a.push(v);
                true
            }
            None => false,
        },
        (Seg::Idx(j), None) => match cur.as_array_mut() {
            Some(a) if *j < a.len() => {
                a.remove(*j);
                true
            }
            _ => false,
        },
    }
}

fn root(base: &str) -> Value {
    Value::Table(toml::from_str::<Table>(base).expect("base parses as TOML"))
}

/// The base document with the edits applied, as TOML text.
fn edited(base: &str, edits: &[(&str, Option<Value>)]) -> String {
    let mut r = root(base);
    for (p, v) in edits {
        assert!(
            apply(&mut r, p, v.clone()),
            "edit of `{p}` does not fit the base document"
        );
    }
    toml::to_string(&r).expect("serialises")
}

fn set(p: &str, v: Value) -> (&str, Option<Value>) {
    (p, Some(v))
}

fn del(p: &str) -> (&str, Option<Value>) {
    (p, None)
}

fn f(x: f64) -> Value {
    Value::Float(x)
}

fn i(x: i64) -> Value {
    Value::Integer(x)
}

fn s(x: &str) -> Value {
    Value::String(x.to_string())
}

fn fs(xs: &[f64]) -> Value {
    Value::Array(xs.iter().map(|&x| Value::Float(x)).collect())
}

fn tbl(entries: &[(&str, Value)]) -> Value {
    Value::Table(
        entries
            .iter()
            .map(|(k, v)| (k.to_string(), v.clone()))
            .collect(),
    )
}

/// Asserts the field error and its display (as `FieldError` and as the
/// CLI's `ScenarioError`) name `path`, contain `value` and the rule word.
fn assert_field(e: &ScenarioError, path: &str, value: &str, rule_word: &str) {
    let ScenarioError::Field(fe) = e else {
        panic!("expected a field error at `{path}`, got {e:?}");
    };
    assert_eq!(fe.path, path, "path of {fe:?}");
    assert!(
        fe.value.contains(value),
        "value of {fe:?} should contain `{value}`"
    );
    assert!(
        fe.rule.contains(rule_word),
        "rule of {fe:?} should contain `{rule_word}`"
    );
    for shown in [fe.to_string(), e.to_string()] {
        assert!(shown.contains(path), "`{shown}` should name `{path}`");
        assert!(shown.contains(value), "`{shown}` should contain `{value}`");
        assert!(
            shown.contains(rule_word),
            "`{shown}` should contain `{rule_word}`"
        );
    }
}

/// The base with `edits` must be refused by validation at `path`.
fn rule(base: &str, edits: &[(&str, Option<Value>)], path: &str, value: &str, rule_word: &str) {
    let text = edited(base, edits);
    match Scenario::from_toml_str(&text) {
        Ok(_) => {
            panic!("accepted, expected `{path}` = {value} to be refused ({rule_word}):\n{text}")
        }
        Err(e) => assert_field(&e, path, value, rule_word),
    }
}

/// The base with `edits` must be accepted.
fn accepted(base: &str, edits: &[(&str, Option<Value>)]) -> Scenario {
    let text = edited(base, edits);
    Scenario::from_toml_str(&text).unwrap_or_else(|e| panic!("refused: {e}\n{text}"))
}

/// Asserts a schema (parse) error at `path` whose message contains every word.
fn assert_parse(e: &ScenarioError, path: &str, words: &[&str]) {
    let ScenarioError::Parse { path: p, message } = e else {
        panic!("expected a parse error at `{path}`, got {e:?}");
    };
    let root_path = path.is_empty() && p == ".";
    assert!(p == path || root_path, "path of {e:?} should be `{path}`");
    let shown = e.to_string();
    if !path.is_empty() {
        assert!(
            shown.contains(&format!("`{path}`")),
            "`{shown}` should name `{path}`"
        );
    }
    assert!(
        shown.contains(message.as_str()),
        "`{shown}` should contain the message"
    );
    for w in words {
        assert!(
            message.contains(w),
            "message `{message}` should contain `{w}`"
        );
    }
}

fn parse_error_text(text: &str, path: &str, words: &[&str]) {
    match Scenario::from_toml_str(text) {
        Ok(_) => panic!("accepted, expected a parse error at `{path}`:\n{text}"),
        Err(e) => assert_parse(&e, path, words),
    }
}

fn parse_error(base: &str, edits: &[(&str, Option<Value>)], path: &str, words: &[&str]) {
    parse_error_text(&edited(base, edits), path, words);
}

// ---------------------------------------------------------------------------
// The bases are valid, design and run
// ---------------------------------------------------------------------------

#[test]
fn bases_are_valid_design_and_run() {
    for base in [BASE, BASE_SAMPLED] {
        let scn = Scenario::from_toml_str(base).unwrap();
        let setup = Setup::new(&scn).unwrap();
        simulate(&setup, &mut dcarc_sim::sim::NullObserver).unwrap();
        // The editing helpers round-trip.
        assert_eq!(Scenario::from_toml_str(&edited(base, &[])).unwrap(), scn);
    }
}

#[test]
fn shipped_examples_are_valid() {
    for name in ["first_order_dcarc.toml", "first_order_dcarc_sampled.toml"] {
        let path = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("../../examples")
            .join(name);
        let scn = Scenario::from_file(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
        Setup::new(&scn).unwrap_or_else(|e| panic!("{name}: {e}"));
    }
}

// ---------------------------------------------------------------------------
// Schema errors (parse stage)
// ---------------------------------------------------------------------------

#[test]
fn unknown_key_top_level() {
    parse_error(
        BASE,
        &[set("colour", s("red"))],
        "colour",
        &["unknown field `colour`"],
    );
}

#[test]
fn unknown_key_plant() {
    parse_error(
        BASE,
        &[set("plant.mass", f(1.0))],
        "plant.mass",
        &["unknown field `mass`"],
    );
}

#[test]
fn unknown_key_controller() {
    parse_error(
        BASE,
        &[set("controller.kp", f(1.0))],
        "controller.kp",
        &["unknown field `kp`"],
    );
}

#[test]
fn unknown_key_simulation() {
    parse_error(
        BASE,
        &[set("simulation.dt", f(1e-3))],
        "simulation.dt",
        &["unknown field `dt`"],
    );
}

#[test]
fn unknown_key_sensor() {
    parse_error(
        BASE,
        &[set("sensor.bias", f(0.1))],
        "sensor.bias",
        &["unknown field `bias`"],
    );
}

#[test]
fn unknown_key_in_regressor_term() {
    // Internally tagged enums: serde_path_to_error stops at the term; the
    // message names the key.
    parse_error(
        BASE,
        &[set("plant.regressor[1].phase", f(0.1))],
        "plant.regressor[1]",
        &["unknown field `phase`"],
    );
    parse_error(
        BASE,
        &[
            set("plant.regressor[2].x", i(1)),
            set("plant.regressor[2].w", f(1.0)),
        ],
        "plant.regressor[2]",
        &["unknown field `w`"],
    );
}

/// BUG: a unit variant (`kind = "constant"`) silently ignores unknown keys.
#[test]
fn unknown_key_in_constant_regressor_term() {
    parse_error(
        BASE,
        &[set("plant.regressor[0].omega", f(3.0))],
        "plant.regressor[0]",
        &["unknown field `omega`"],
    );
}

#[test]
fn unknown_key_in_reference() {
    parse_error(
        BASE,
        &[set("reference.colour", s("red"))],
        "reference",
        &["unknown field `colour`"],
    );
}

#[test]
fn unknown_key_in_reference_term() {
    parse_error(
        BASE,
        &[set("reference.terms[1].omega", f(3.0))],
        "reference",
        &["unknown field `omega`"],
    );
}

#[test]
fn unknown_key_in_disturbance() {
    parse_error(
        BASE,
        &[set("plant.disturbance.seed", i(3))],
        "plant.disturbance",
        &["unknown field `seed`"],
    );
}

/// BUG: `kind = "zero"` silently ignores unknown keys (a typo'd disturbance
/// is accepted as no disturbance at all).
#[test]
fn unknown_key_in_zero_disturbance() {
    parse_error(
        BASE,
        &[set(
            "plant.disturbance",
            tbl(&[("kind", s("zero")), ("amplitude", f(0.2))]),
        )],
        "plant.disturbance",
        &["unknown field `amplitude`"],
    );
}

#[test]
fn unknown_regressor_kind() {
    parse_error(
        BASE,
        &[set("plant.regressor[1].kind", s("sine"))],
        "plant.regressor[1].kind",
        &["unknown variant `sine`", "constant", "product"],
    );
}

#[test]
fn missing_regressor_kind() {
    parse_error(
        BASE,
        &[del("plant.regressor[1].kind")],
        "plant.regressor[1]",
        &["kind"],
    );
}

#[test]
fn unknown_reference_and_disturbance_kind() {
    parse_error(
        BASE,
        &[set("reference.kind", s("triangle"))],
        "reference.kind",
        &["unknown variant `triangle`"],
    );
    parse_error(
        BASE,
        &[set("plant.disturbance.kind", s("chirp"))],
        "plant.disturbance.kind",
        &["unknown variant `chirp`"],
    );
}

#[test]
fn unknown_enum_variants() {
    parse_error(
        BASE,
        &[set("controller.law", s("pi_d"))],
        "controller.law",
        &["unknown variant `pi_d`"],
    );
    parse_error(
        BASE,
        &[set("simulation.mode", s("discrete"))],
        "simulation.mode",
        &["unknown variant `discrete`"],
    );
    parse_error(
        BASE,
        &[set("simulation.integrator", s("euler"))],
        "simulation.integrator",
        &["unknown variant `euler`"],
    );
    parse_error(
        BASE,
        &[set("controller.robust", s("sign"))],
        "controller.robust",
        &["unknown variant `sign`"],
    );
    parse_error(
        BASE,
        &[set("controller.h_bound", s("max"))],
        "controller.h_bound",
        &["unknown variant `max`"],
    );
    parse_error(
        BASE,
        &[set("controller.delta_phi", s("zero"))],
        "controller.delta_phi",
        &["unknown variant `zero`"],
    );
    parse_error(
        BASE,
        &[set("controller.phi_d", s("cache"))],
        "controller.phi_d",
        &["unknown variant `cache`"],
    );
}

#[test]
fn wrong_types() {
    parse_error(
        BASE,
        &[set("controller.k", s("ten"))],
        "controller.k",
        &["invalid type", "string", "f64"],
    );
    parse_error(
        BASE,
        &[set("plant.order", f(1.5))],
        "plant.order",
        &["invalid type", "1.5"],
    );
    parse_error(BASE, &[set("plant.order", i(-1))], "plant.order", &["-1"]);
    parse_error(
        BASE,
        &[set("plant.theta[1]", s("a"))],
        "plant.theta[1]",
        &["invalid type", "f64"],
    );
    parse_error(
        BASE,
        &[set("plant.theta", f(1.0))],
        "plant.theta",
        &["invalid type"],
    );
    parse_error(
        BASE,
        &[set("plant.regressor", s("constant"))],
        "plant.regressor",
        &["invalid type"],
    );
    parse_error(BASE, &[set("name", i(3))], "name", &["invalid type"]);
    parse_error(
        BASE,
        &[set("simulation.t_end", Value::Boolean(true))],
        "simulation.t_end",
        &["invalid type"],
    );
    parse_error(
        BASE,
        &[set("simulation.substeps", f(10.0))],
        "simulation.substeps",
        &["invalid type"],
    );
    parse_error(BASE, &[set("sensor.seed", i(-1))], "sensor.seed", &["-1"]);
    parse_error(
        BASE,
        &[set("controller.gamma[0]", Value::Boolean(false))],
        "controller.gamma[0]",
        &["invalid type"],
    );
    parse_error(
        BASE,
        &[set("controller.theta_hat0", f(0.0))],
        "controller.theta_hat0",
        &["invalid type"],
    );
    parse_error(BASE, &[set("sensor", i(1))], "sensor", &["invalid type"]);
    parse_error(
        BASE,
        &[set("plant.delta", s("0.1"))],
        "plant.delta",
        &["invalid type"],
    );
}

#[test]
fn u_limits_must_be_a_pair() {
    for v in [fs(&[1.0]), fs(&[1.0, 2.0, 3.0])] {
        let e =
            Scenario::from_toml_str(&edited(BASE, &[set("controller.u_limits", v)])).unwrap_err();
        match e {
            ScenarioError::Field(f) => {
                assert_eq!(f.path, "controller.u_limits");
                assert!(f.rule.contains("2 entries"), "{f}");
            }
            other => panic!("expected a field error at controller.u_limits, got {other:?}"),
        }
    }
}

/// GAP: inside internally tagged enums (regressor terms, the reference, the
/// disturbance) a wrong type is reported at the enclosing element, and the
/// message (`invalid type: string "x", expected f64`) does not name the field.
#[test]
fn wrong_type_inside_regressor_term_names_the_field() {
    let e = Scenario::from_toml_str(&edited(BASE, &[set("plant.regressor[1].omega", s("x"))]))
        .unwrap_err();
    let shown = e.to_string();
    assert!(shown.contains("plant.regressor[1]"), "{shown}");
    assert!(
        shown.contains("omega"),
        "`{shown}` should name the field `omega`"
    );
}

/// GAP: as above, for a term of the reference.
#[test]
fn wrong_type_inside_reference_term_names_the_field() {
    let e = Scenario::from_toml_str(&edited(
        BASE,
        &[set("reference.terms[1].amplitude", s("big"))],
    ))
    .unwrap_err();
    let shown = e.to_string();
    assert!(shown.contains("reference"), "{shown}");
    assert!(
        shown.contains("amplitude"),
        "`{shown}` should name the field `amplitude`"
    );
    assert!(
        shown.contains("terms[1]"),
        "`{shown}` should name the term `terms[1]`"
    );
}

/// GAP: as above, for the disturbance.
#[test]
fn wrong_type_inside_disturbance_names_the_field() {
    let e = Scenario::from_toml_str(&edited(
        BASE,
        &[set("plant.disturbance.amplitude", s("small"))],
    ))
    .unwrap_err();
    let shown = e.to_string();
    assert!(shown.contains("plant.disturbance"), "{shown}");
    assert!(
        shown.contains("amplitude"),
        "`{shown}` should name the field `amplitude`"
    );
}

#[test]
fn missing_required_keys() {
    for (p, parent, key) in [
        ("name", "", "name"),
        ("plant", "", "plant"),
        ("reference", "", "reference"),
        ("controller", "", "controller"),
        ("simulation", "", "simulation"),
        ("plant.order", "plant", "order"),
        ("plant.regressor", "plant", "regressor"),
        ("plant.theta", "plant", "theta"),
        ("plant.theta_min", "plant", "theta_min"),
        ("plant.theta_max", "plant", "theta_max"),
        ("plant.x0", "plant", "x0"),
        ("controller.law", "controller", "law"),
        ("simulation.mode", "simulation", "mode"),
        ("simulation.t_end", "simulation", "t_end"),
        ("reference.terms", "reference", "terms"),
        ("plant.regressor[1].omega", "plant.regressor[1]", "omega"),
        ("plant.regressor[2].c", "plant.regressor[2]", "c"),
        (
            "plant.disturbance.frequency_hz",
            "plant.disturbance",
            "frequency_hz",
        ),
        ("reference.terms[0].amplitude", "reference", "amplitude"),
    ] {
        parse_error(
            BASE,
            &[del(p)],
            parent,
            &["missing field", &format!("`{key}`")],
        );
    }
}

/// `k`, `epsilon` and `gamma` are required for the ARC family: either as a
/// schema error or as a validation error naming the field.
#[test]
fn missing_controller_gains() {
    for key in ["k", "epsilon", "gamma"] {
        let e = Scenario::from_toml_str(&edited(BASE, &[del(&format!("controller.{key}"))]))
            .unwrap_err();
        match &e {
            ScenarioError::Parse { .. } => {
                assert_parse(&e, "controller", &["missing field", &format!("`{key}`")])
            }
            _ => assert_field(&e, &format!("controller.{key}"), "(missing)", "required"),
        }
    }
}

/// BUG (reference.rs, `FilteredSquare::eval`): one evaluation sums every
/// past switching whose transient is not yet below 1e-300, i.e. all those of
/// the last ~700/omega seconds: O(t / period) work per call. Found by the
/// property test below: `period = 1e-300` first overflowed `last + 1`
/// (panic), then hung once that was guarded; scenario.rs now refuses more
/// than 1e9 switchings per run, but at that limit one evaluation still walks
/// up to 1e9 steps and a run makes thousands of evaluations. Here
/// (4e8 switchings, accepted) a single evaluation at t_end takes seconds.
/// Validation should bound `period` against `1/omega`, or `eval` should sum
/// settled steps in closed form. The evaluation runs on a watchdog thread so
/// that a hang fails the test instead of blocking the suite.
#[test]
fn filtered_square_tiny_period_evaluates_promptly() {
    let text = edited(
        BASE,
        &[fsq(&[
            ("period", f(1e-9)),
            ("omega", f(1.0)),
            ("order", i(8)),
        ])],
    );
    let scn = match Scenario::from_toml_str(&text) {
        Ok(scn) => scn,
        // Refusing the period is a fix too.
        Err(ScenarioError::Field(e)) if e.path == "reference.period" => return,
        Err(e) => panic!("refused for another reason: {e}"),
    };
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let r = std::panic::catch_unwind(|| {
            let reference = scn.reference.build();
            let mut out = [0.0; 2];
            reference.eval(0.2, &mut out);
            out
        });
        let _ = tx.send(r.is_ok());
    });
    match rx.recv_timeout(Duration::from_secs(1)) {
        Ok(true) => {}
        Ok(false) => {
            panic!("reference.period = 1e-9 is accepted but FilteredSquare::eval panics")
        }
        Err(_) => panic!(
            "reference.period = 1e-9 (t_end = 0.2) is accepted but one FilteredSquare::eval takes more than 1 s"
        ),
    }
}

#[test]
fn toml_syntax_errors_have_an_empty_path() {
    parse_error_text("name = ", "", &["TOML parse error"]);
    parse_error_text(
        &format!("{BASE}\n[plant]\norder = 2\n"),
        "",
        &["TOML parse error"],
    );
    let dup = BASE.replacen("x0 = [0.3]", "x0 = [0.3]\nx0 = [1.0]", 1);
    parse_error_text(&dup, "", &["duplicate key"]);
    let e = Scenario::from_toml_str("name = ").unwrap_err();
    assert!(e.to_string().starts_with("invalid scenario: "), "{e}");
}

#[test]
fn parse_error_display_has_path_and_message() {
    let e = Scenario::from_toml_str(&edited(BASE, &[set("controller.k", s("ten"))])).unwrap_err();
    let ScenarioError::Parse { path, message } = &e else {
        panic!("{e:?}")
    };
    let shown = e.to_string();
    assert_eq!(path, "controller.k");
    assert!(
        shown.starts_with("invalid scenario at `controller.k`: "),
        "{shown}"
    );
    assert!(shown.ends_with(message.as_str()), "{shown}");
    assert!(message.contains("line"), "message has the line: {message}");
}

#[test]
fn field_error_display_has_path_value_and_rule() {
    let e =
        Scenario::from_toml_str(&edited(BASE, &[set("controller.epsilon", f(-0.25))])).unwrap_err();
    assert_eq!(
        e.to_string(),
        "invalid scenario: controller.epsilon = -0.25: must be finite and > 0"
    );
    let ScenarioError::Field(fe) = &e else {
        panic!("{e:?}")
    };
    assert_eq!(
        fe,
        &FieldError::new("controller.epsilon", -0.25, "must be finite and > 0")
    );
    assert_eq!(
        fe.to_string(),
        "controller.epsilon = -0.25: must be finite and > 0"
    );
}

#[test]
fn io_error_display_names_the_file() {
    let e = Scenario::from_file(std::path::Path::new("/nonexistent/scenario.toml")).unwrap_err();
    assert!(matches!(e, ScenarioError::Io(_)));
    assert!(e.to_string().contains("/nonexistent/scenario.toml"), "{e}");
}

// ---------------------------------------------------------------------------
// scenario.rs: plant
// ---------------------------------------------------------------------------

#[test]
fn plant_order_zero() {
    rule(
        BASE,
        &[set("plant.order", i(0))],
        "plant.order",
        "0",
        "1..=6",
    );
}

#[test]
fn plant_order_above_max() {
    rule(
        BASE,
        &[set("plant.order", i(7))],
        "plant.order",
        "7",
        "1..=6",
    );
    rule(
        BASE,
        &[set("plant.order", i(i64::MAX))],
        "plant.order",
        &i64::MAX.to_string(),
        "1..=6",
    );
}

/// This version designs first-order plants only (`order = 1`); a plant of
/// order 2..=6 is refused either by that rule or (when higher orders are
/// supported) by the length of `x0` (one per state).
#[test]
fn plant_order_above_one_is_not_supported() {
    for n in 2..=6 {
        let e = Scenario::from_toml_str(&edited(BASE, &[set("plant.order", i(n))])).unwrap_err();
        let ScenarioError::Field(fe) = &e else {
            panic!("{e:?}")
        };
        if fe.path == "plant.order" {
            assert_field(&e, "plant.order", &n.to_string(), "first-order");
        } else {
            assert_field(&e, "plant.x0", "length 1", &format!("{n} entries"));
        }
    }
}

#[test]
fn empty_regressor() {
    rule(
        BASE,
        &[set("plant.regressor", Value::Array(vec![]))],
        "plant.regressor",
        "[]",
        "at least one",
    );
}

#[test]
fn theta_length() {
    rule(
        BASE,
        &[set("plant.theta", fs(&[0.5, 1.0, -0.8]))],
        "plant.theta",
        "length 3",
        "4 entries",
    );
    rule(
        BASE,
        &[set("plant.theta", fs(&[0.5, 1.0, -0.8, -0.3, 0.0]))],
        "plant.theta",
        "length 5",
        "4 entries",
    );
}

#[test]
fn theta_min_length() {
    rule(
        BASE,
        &[set("plant.theta_min", fs(&[-1.0]))],
        "plant.theta_min",
        "length 1",
        "4 entries",
    );
}

#[test]
fn theta_max_length() {
    rule(
        BASE,
        &[set("plant.theta_max", fs(&[]))],
        "plant.theta_max",
        "length 0",
        "4 entries",
    );
}

#[test]
fn theta_finite() {
    rule(
        BASE,
        &[set("plant.theta[1]", f(f64::NAN))],
        "plant.theta[1]",
        "NaN",
        "finite",
    );
    rule(
        BASE,
        &[set("plant.theta[3]", f(f64::INFINITY))],
        "plant.theta[3]",
        "inf",
        "finite",
    );
}

#[test]
fn theta_min_finite() {
    rule(
        BASE,
        &[set("plant.theta_min[2]", f(f64::NEG_INFINITY))],
        "plant.theta_min[2]",
        "-inf",
        "finite",
    );
    rule(
        BASE,
        &[set("plant.theta_min[0]", f(f64::NAN))],
        "plant.theta_min[0]",
        "NaN",
        "finite",
    );
}

#[test]
fn theta_max_finite() {
    rule(
        BASE,
        &[set("plant.theta_max[0]", f(f64::INFINITY))],
        "plant.theta_max[0]",
        "inf",
        "finite",
    );
}

#[test]
fn theta_min_below_theta_max() {
    // equal
    rule(
        BASE,
        &[set("plant.theta_min[1]", f(2.0))],
        "plant.theta_min[1]",
        "2",
        "< plant.theta_max[1]",
    );
    // greater
    rule(
        BASE,
        &[
            set("plant.theta_min[3]", f(0.75)),
            set("plant.theta[3]", f(0.6)),
        ],
        "plant.theta_min[3]",
        "0.75",
        "< plant.theta_max[3]",
    );
}

#[test]
fn theta_outside_box() {
    rule(
        BASE,
        &[set("plant.theta[1]", f(7.5))],
        "plant.theta[1]",
        "7.5",
        "strictly inside",
    );
    rule(
        BASE,
        &[set("plant.theta[0]", f(-1.25))],
        "plant.theta[0]",
        "-1.25",
        "strictly inside",
    );
}

#[test]
fn theta_on_box_boundary() {
    rule(
        BASE,
        &[set("plant.theta[1]", f(2.0))],
        "plant.theta[1]",
        "2",
        "strictly inside",
    );
    rule(
        BASE,
        &[set("plant.theta[2]", f(-2.0))],
        "plant.theta[2]",
        "-2",
        "strictly inside",
    );
}

#[test]
fn x0_length() {
    rule(
        BASE,
        &[set("plant.x0", fs(&[0.3, 0.0]))],
        "plant.x0",
        "length 2",
        "1 entries",
    );
    rule(
        BASE,
        &[set("plant.x0", fs(&[]))],
        "plant.x0",
        "length 0",
        "one per state",
    );
}

#[test]
fn x0_finite() {
    rule(
        BASE,
        &[set("plant.x0[0]", f(f64::NAN))],
        "plant.x0[0]",
        "NaN",
        "finite",
    );
}

#[test]
fn delta_non_negative() {
    rule(
        BASE,
        &[set("plant.delta", f(-0.5))],
        "plant.delta",
        "-0.5",
        ">= 0",
    );
    rule(
        BASE,
        &[set("plant.delta", f(f64::INFINITY))],
        "plant.delta",
        "inf",
        "finite",
    );
    accepted(BASE, &[set("plant.delta", f(0.0))]);
}

// ---------------------------------------------------------------------------
// regressor.rs: TermSpec::validate
// ---------------------------------------------------------------------------

fn term(entries: &[(&str, Value)]) -> Value {
    tbl(entries)
}

#[test]
fn regressor_state_index_zero() {
    for kind in ["power", "signed_square", "sin", "cos", "tanh"] {
        let t = term(&[
            ("kind", s(kind)),
            ("x", i(0)),
            ("k", i(2)),
            ("omega", f(1.0)),
            ("c", f(1.0)),
        ]);
        let t = match kind {
            "power" => term(&[("kind", s(kind)), ("x", i(0)), ("k", i(2))]),
            "signed_square" => term(&[("kind", s(kind)), ("x", i(0))]),
            "sin" | "cos" => term(&[("kind", s(kind)), ("x", i(0)), ("omega", f(1.0))]),
            "tanh" => term(&[("kind", s(kind)), ("x", i(0)), ("c", f(1.0))]),
            _ => t,
        };
        rule(
            BASE,
            &[set("plant.regressor[3]", t)],
            "plant.regressor[3].x",
            "0",
            "state index",
        );
    }
}

#[test]
fn regressor_state_index_above_order() {
    rule(
        BASE,
        &[set("plant.regressor[1].x", i(2))],
        "plant.regressor[1].x",
        "2",
        "1..=1",
    );
    rule(
        BASE,
        &[set(
            "plant.regressor[3]",
            term(&[("kind", s("signed_square")), ("x", i(9))]),
        )],
        "plant.regressor[3].x",
        "9",
        "state index",
    );
}

#[test]
fn regressor_power_exponent() {
    rule(
        BASE,
        &[set(
            "plant.regressor[3]",
            term(&[("kind", s("power")), ("k", i(17))]),
        )],
        "plant.regressor[3].k",
        "17",
        "0..=16",
    );
    accepted(
        BASE,
        &[set(
            "plant.regressor[3]",
            term(&[("kind", s("power")), ("k", i(16))]),
        )],
    );
    accepted(
        BASE,
        &[set(
            "plant.regressor[3]",
            term(&[("kind", s("power")), ("k", i(0))]),
        )],
    );
}

#[test]
fn regressor_sin_omega() {
    rule(
        BASE,
        &[set("plant.regressor[1].omega", f(0.0))],
        "plant.regressor[1].omega",
        "0",
        "non-zero",
    );
    rule(
        BASE,
        &[set("plant.regressor[1].omega", f(f64::NAN))],
        "plant.regressor[1].omega",
        "NaN",
        "finite",
    );
    rule(
        BASE,
        &[set("plant.regressor[1].omega", f(f64::INFINITY))],
        "plant.regressor[1].omega",
        "inf",
        "finite",
    );
    accepted(BASE, &[set("plant.regressor[1].omega", f(-3.0))]);
}

#[test]
fn regressor_cos_omega() {
    rule(
        BASE,
        &[set(
            "plant.regressor[3]",
            term(&[("kind", s("cos")), ("omega", f(-0.0))]),
        )],
        "plant.regressor[3].omega",
        "0",
        "non-zero",
    );
}

#[test]
fn regressor_tanh_c() {
    rule(
        BASE,
        &[set("plant.regressor[2].c", f(0.0))],
        "plant.regressor[2].c",
        "0",
        "> 0",
    );
    rule(
        BASE,
        &[set("plant.regressor[2].c", f(-0.05))],
        "plant.regressor[2].c",
        "-0.05",
        "> 0",
    );
    rule(
        BASE,
        &[set("plant.regressor[2].c", f(f64::INFINITY))],
        "plant.regressor[2].c",
        "inf",
        "finite",
    );
}

#[test]
fn regressor_product_needs_factors() {
    rule(
        BASE,
        &[set(
            "plant.regressor[3]",
            term(&[("kind", s("product")), ("factors", Value::Array(vec![]))]),
        )],
        "plant.regressor[3].factors",
        "[]",
        "at least one factor",
    );
}

#[test]
fn regressor_product_factors_are_validated() {
    let bad = term(&[(
        "factors",
        Value::Array(vec![
            term(&[("kind", s("constant"))]),
            term(&[("kind", s("tanh")), ("c", f(-1.5))]),
        ]),
    )]);
    let mut bad_t = bad.as_table().unwrap().clone();
    bad_t.insert("kind".into(), s("product"));
    rule(
        BASE,
        &[set("plant.regressor[3]", Value::Table(bad_t))],
        "plant.regressor[3].factors[1].c",
        "-1.5",
        "> 0",
    );
    let nested = term(&[
        ("kind", s("product")),
        (
            "factors",
            Value::Array(vec![term(&[
                ("kind", s("product")),
                (
                    "factors",
                    Value::Array(vec![term(&[
                        ("kind", s("sin")),
                        ("x", i(3)),
                        ("omega", f(1.0)),
                    ])]),
                ),
            ])]),
        ),
    ]);
    rule(
        BASE,
        &[set("plant.regressor[3]", nested)],
        "plant.regressor[3].factors[0].factors[0].x",
        "3",
        "state index",
    );
}

// ---------------------------------------------------------------------------
// noise.rs: DisturbanceSpec::validate, GaussianNoise::try_new
// ---------------------------------------------------------------------------

fn disturbance(entries: &[(&str, Value)]) -> (&'static str, Option<Value>) {
    ("plant.disturbance", Some(tbl(entries)))
}

#[test]
fn disturbance_constant_value_finite() {
    rule(
        BASE,
        &[disturbance(&[
            ("kind", s("constant")),
            ("value", f(f64::NAN)),
        ])],
        "plant.disturbance.value",
        "NaN",
        "finite",
    );
    accepted(
        BASE,
        &[disturbance(&[("kind", s("constant")), ("value", f(-0.3))])],
    );
}

#[test]
fn disturbance_sinusoid_negative_amplitude() {
    rule(
        BASE,
        &[set("plant.disturbance.amplitude", f(-0.2))],
        "plant.disturbance.amplitude",
        "-0.2",
        "≥ 0",
    );
    rule(
        BASE,
        &[set("plant.disturbance.amplitude", f(f64::INFINITY))],
        "plant.disturbance.amplitude",
        "inf",
        "finite",
    );
}

#[test]
fn disturbance_sinusoid_frequency() {
    rule(
        BASE,
        &[set("plant.disturbance.frequency_hz", f(-2.0))],
        "plant.disturbance.frequency_hz",
        "-2",
        "≥ 0",
    );
    accepted(BASE, &[set("plant.disturbance.frequency_hz", f(0.0))]);
}

#[test]
fn disturbance_sinusoid_phase() {
    rule(
        BASE,
        &[set("plant.disturbance.phase_rad", f(f64::NAN))],
        "plant.disturbance.phase_rad",
        "NaN",
        "finite",
    );
}

#[test]
fn disturbance_random_smooth_amplitude() {
    rule(
        BASE_SAMPLED,
        &[set("plant.disturbance.amplitude", f(-1.5))],
        "plant.disturbance.amplitude",
        "-1.5",
        "≥ 0",
    );
}

#[test]
fn disturbance_random_smooth_knot_period() {
    rule(
        BASE_SAMPLED,
        &[set("plant.disturbance.knot_period", f(0.0))],
        "plant.disturbance.knot_period",
        "0",
        "> 0",
    );
    rule(
        BASE_SAMPLED,
        &[set("plant.disturbance.knot_period", f(-0.1))],
        "plant.disturbance.knot_period",
        "-0.1",
        "> 0",
    );
    rule(
        BASE_SAMPLED,
        &[set("plant.disturbance.knot_period", f(f64::INFINITY))],
        "plant.disturbance.knot_period",
        "inf",
        "finite",
    );
}

fn state_dependent(amplitude: f64, gain: f64, frequency_hz: f64) -> (&'static str, Option<Value>) {
    disturbance(&[
        ("kind", s("state_dependent")),
        ("amplitude", f(amplitude)),
        ("gain", f(gain)),
        ("frequency_hz", f(frequency_hz)),
    ])
}

#[test]
fn disturbance_state_dependent_amplitude() {
    rule(
        BASE,
        &[state_dependent(-0.5, 1.0, 1.0)],
        "plant.disturbance.amplitude",
        "-0.5",
        "≥ 0",
    );
}

#[test]
fn disturbance_state_dependent_gain() {
    rule(
        BASE,
        &[state_dependent(0.5, f64::NEG_INFINITY, 1.0)],
        "plant.disturbance.gain",
        "-inf",
        "finite",
    );
    accepted(BASE, &[state_dependent(0.5, -3.0, 1.0)]);
}

#[test]
fn disturbance_state_dependent_frequency() {
    rule(
        BASE,
        &[state_dependent(0.5, 1.0, -1.25)],
        "plant.disturbance.frequency_hz",
        "-1.25",
        "≥ 0",
    );
}

#[test]
fn gaussian_noise_std() {
    let e = GaussianNoise::try_new(-0.5, 1, "sensor.noise_std[0]").unwrap_err();
    assert_eq!(
        e.to_string(),
        "sensor.noise_std[0] = -0.5: must be finite and ≥ 0"
    );
    let e = GaussianNoise::try_new(f64::NAN, 1, "s").unwrap_err();
    assert_eq!((e.path.as_str(), e.value.as_str()), ("s", "NaN"));
    assert!(GaussianNoise::try_new(0.0, 1, "s").is_ok());
}

// ---------------------------------------------------------------------------
// reference.rs: ReferenceSpec::validate
// ---------------------------------------------------------------------------

fn reference(entries: &[(&str, Value)]) -> (&'static str, Option<Value>) {
    ("reference", Some(tbl(entries)))
}

fn p2p(over: &[(&str, Value)]) -> (&'static str, Option<Value>) {
    let mut e: Vec<(&str, Value)> = vec![
        ("kind", s("point_to_point")),
        ("y0", f(0.0)),
        ("y1", f(1.0)),
        ("t0", f(0.05)),
        ("duration", f(0.1)),
        ("smoothness", i(2)),
        ("return_after", f(0.05)),
    ];
    for (k, v) in over {
        match e.iter_mut().find(|(kk, _)| kk == k) {
            Some(slot) => slot.1 = v.clone(),
            None => e.push((k, v.clone())),
        }
    }
    reference(&e)
}

fn fsq(over: &[(&str, Value)]) -> (&'static str, Option<Value>) {
    let mut e: Vec<(&str, Value)> = vec![
        ("kind", s("filtered_square")),
        ("offset", f(0.1)),
        ("amplitude", f(1.0)),
        ("period", f(0.1)),
        ("omega", f(30.0)),
        ("order", i(3)),
    ];
    for (k, v) in over {
        if let Some(slot) = e.iter_mut().find(|(kk, _)| kk == k) {
            slot.1 = v.clone();
        }
    }
    reference(&e)
}

#[test]
fn reference_kinds_are_valid() {
    for edit in [
        reference(&[("kind", s("constant")), ("value", f(0.5))]),
        p2p(&[]),
        fsq(&[]),
    ] {
        let scn = accepted(BASE, &[edit]);
        Setup::new(&scn).unwrap();
    }
}

#[test]
fn reference_constant_value() {
    rule(
        BASE,
        &[reference(&[
            ("kind", s("constant")),
            ("value", f(f64::INFINITY)),
        ])],
        "reference.value",
        "inf",
        "finite",
    );
}

#[test]
fn reference_sinusoids_offset() {
    rule(
        BASE,
        &[set("reference.offset", f(f64::NAN))],
        "reference.offset",
        "NaN",
        "finite",
    );
}

#[test]
fn reference_sinusoids_empty_terms() {
    rule(
        BASE,
        &[set("reference.terms", Value::Array(vec![]))],
        "reference.terms",
        "[]",
        "at least one term",
    );
}

#[test]
fn reference_sinusoid_term_amplitude() {
    rule(
        BASE,
        &[set("reference.terms[1].amplitude", f(f64::NEG_INFINITY))],
        "reference.terms[1].amplitude",
        "-inf",
        "finite",
    );
}

#[test]
fn reference_sinusoid_term_frequency() {
    rule(
        BASE,
        &[set("reference.terms[0].frequency_hz", f(-0.25))],
        "reference.terms[0].frequency_hz",
        "-0.25",
        "≥ 0",
    );
    rule(
        BASE,
        &[set("reference.terms[0].frequency_hz", f(f64::NAN))],
        "reference.terms[0].frequency_hz",
        "NaN",
        "finite",
    );
}

#[test]
fn reference_sinusoid_term_phase() {
    rule(
        BASE,
        &[set("reference.terms[1].phase_rad", f(f64::INFINITY))],
        "reference.terms[1].phase_rad",
        "inf",
        "finite",
    );
}

#[test]
fn reference_p2p_y0_y1_t0() {
    rule(
        BASE,
        &[p2p(&[("y0", f(f64::NAN))])],
        "reference.y0",
        "NaN",
        "finite",
    );
    rule(
        BASE,
        &[p2p(&[("y1", f(f64::INFINITY))])],
        "reference.y1",
        "inf",
        "finite",
    );
    rule(
        BASE,
        &[p2p(&[("t0", f(f64::NEG_INFINITY))])],
        "reference.t0",
        "-inf",
        "finite",
    );
}

#[test]
fn reference_p2p_duration() {
    rule(
        BASE,
        &[p2p(&[("duration", f(0.0))])],
        "reference.duration",
        "0",
        "> 0",
    );
    rule(
        BASE,
        &[p2p(&[("duration", f(-1.5))])],
        "reference.duration",
        "-1.5",
        "> 0",
    );
    rule(
        BASE,
        &[p2p(&[("duration", f(f64::INFINITY))])],
        "reference.duration",
        "inf",
        "finite",
    );
}

#[test]
fn reference_p2p_smoothness() {
    rule(
        BASE,
        &[p2p(&[("smoothness", i(33))])],
        "reference.smoothness",
        "33",
        "≤ 32",
    );
    accepted(BASE, &[p2p(&[("smoothness", i(32))])]);
    accepted(BASE, &[p2p(&[("smoothness", i(0))])]);
}

#[test]
fn reference_p2p_return_after() {
    rule(
        BASE,
        &[p2p(&[("return_after", f(-0.5))])],
        "reference.return_after",
        "-0.5",
        "≥ 0",
    );
    rule(
        BASE,
        &[p2p(&[("return_after", f(f64::NAN))])],
        "reference.return_after",
        "NaN",
        "finite",
    );
    accepted(BASE, &[p2p(&[("return_after", f(0.0))])]);
}

#[test]
fn reference_filtered_square_offset_amplitude() {
    rule(
        BASE,
        &[fsq(&[("offset", f(f64::NAN))])],
        "reference.offset",
        "NaN",
        "finite",
    );
    rule(
        BASE,
        &[fsq(&[("amplitude", f(f64::INFINITY))])],
        "reference.amplitude",
        "inf",
        "finite",
    );
}

#[test]
fn reference_filtered_square_period() {
    rule(
        BASE,
        &[fsq(&[("period", f(0.0))])],
        "reference.period",
        "0",
        "> 0",
    );
    rule(
        BASE,
        &[fsq(&[("period", f(-2.5))])],
        "reference.period",
        "-2.5",
        "> 0",
    );
}

#[test]
fn reference_filtered_square_omega() {
    rule(
        BASE,
        &[fsq(&[("omega", f(0.0))])],
        "reference.omega",
        "0",
        "> 0",
    );
    rule(
        BASE,
        &[fsq(&[("omega", f(-2.0))])],
        "reference.omega",
        "-2",
        "> 0",
    );
    rule(
        BASE,
        &[fsq(&[("omega", f(f64::NAN))])],
        "reference.omega",
        "NaN",
        "finite",
    );
}

#[test]
fn reference_filtered_square_order() {
    rule(
        BASE,
        &[fsq(&[("order", i(0))])],
        "reference.order",
        "0",
        "[1, 64]",
    );
    rule(
        BASE,
        &[fsq(&[("order", i(65))])],
        "reference.order",
        "65",
        "[1, 64]",
    );
    accepted(BASE, &[fsq(&[("order", i(64))])]);
}

// ---------------------------------------------------------------------------
// scenario.rs: controller
// ---------------------------------------------------------------------------

#[test]
fn controller_k_positive() {
    rule(
        BASE,
        &[set("controller.k", f(0.0))],
        "controller.k",
        "0",
        "> 0",
    );
    rule(
        BASE,
        &[set("controller.k", f(-10.0))],
        "controller.k",
        "-10",
        "> 0",
    );
    rule(
        BASE,
        &[set("controller.k", f(f64::NAN))],
        "controller.k",
        "NaN",
        "finite",
    );
}

#[test]
fn controller_epsilon_positive() {
    rule(
        BASE,
        &[set("controller.epsilon", f(0.0))],
        "controller.epsilon",
        "0",
        "> 0",
    );
    rule(
        BASE,
        &[set("controller.epsilon", f(-0.005))],
        "controller.epsilon",
        "-0.005",
        "> 0",
    );
    rule(
        BASE,
        &[set("controller.epsilon", f(f64::INFINITY))],
        "controller.epsilon",
        "inf",
        "finite",
    );
}

#[test]
fn controller_k_s1_positive() {
    rule(
        BASE,
        &[set("controller.k_s1", f(0.0))],
        "controller.k_s1",
        "0",
        "> 0",
    );
    rule(
        BASE,
        &[set("controller.k_s1", f(-1.5))],
        "controller.k_s1",
        "-1.5",
        "> 0",
    );
    rule(
        BASE,
        &[set("controller.k_s1", f(f64::INFINITY))],
        "controller.k_s1",
        "inf",
        "finite",
    );
}

/// GAP: the design refusal is reported at `controller` with value
/// `(design)`; the display names k_s1 and the value only inside the rule text.
#[test]
fn controller_k_s1_below_design_minimum() {
    let scn = accepted(BASE, &[set("controller.k_s1", f(5.5))]);
    let e = Setup::new(&scn).unwrap_err();
    let shown = e.to_string();
    assert!(
        shown.contains("k_s1") && shown.contains("5.5") && shown.contains("(12)"),
        "{shown}"
    );
    assert_field(&e, "controller.k_s1", "5.5", "k_s1 >= k");
}

#[test]
fn controller_k_s1_at_design_minimum_designs() {
    let scn = accepted(BASE, &[set("controller.k_s1", f(10.0))]);
    Setup::new(&scn).unwrap();
    let scn = accepted(
        BASE,
        &[
            set("controller.k_s1", f(9.0)),
            set("controller.law", s("arc")),
        ],
    );
    assert!(Setup::new(&scn).is_err());
}

#[test]
fn controller_gamma_length() {
    rule(
        BASE,
        &[set("controller.gamma", fs(&[20.0, 20.0]))],
        "controller.gamma",
        "length 2",
        "4 entries",
    );
    rule(
        BASE,
        &[set("controller.gamma", fs(&[]))],
        "controller.gamma",
        "length 0",
        "one per parameter",
    );
}

#[test]
fn controller_gamma_non_negative() {
    rule(
        BASE,
        &[set("controller.gamma[2]", f(-20.0))],
        "controller.gamma[2]",
        "-20",
        ">= 0",
    );
    rule(
        BASE,
        &[set("controller.gamma[0]", f(f64::INFINITY))],
        "controller.gamma[0]",
        "inf",
        "finite",
    );
    accepted(BASE, &[set("controller.gamma[0]", f(0.0))]);
}

#[test]
fn controller_h_given_missing() {
    rule(
        BASE,
        &[set("controller.h_bound", s("given"))],
        "controller.h_given",
        "(missing)",
        "required when h_bound",
    );
}

#[test]
fn controller_h_given_non_negative() {
    rule(
        BASE,
        &[
            set("controller.h_bound", s("given")),
            set("controller.h_given", f(-3.5)),
        ],
        "controller.h_given",
        "-3.5",
        ">= 0",
    );
    accepted(
        BASE,
        &[
            set("controller.h_bound", s("given")),
            set("controller.h_given", f(3.5)),
        ],
    );
}

#[test]
fn controller_h_given_extra() {
    rule(
        BASE,
        &[set("controller.h_given", f(3.5))],
        "controller.h_given",
        "3.5",
        "only allowed with h_bound",
    );
    rule(
        BASE,
        &[
            set("controller.h_bound", s("norm")),
            set("controller.h_given", f(3.5)),
        ],
        "controller.h_given",
        "3.5",
        "only allowed",
    );
}

#[test]
fn controller_delta_phi_value_missing() {
    rule(
        BASE,
        &[set("controller.delta_phi", s("constant"))],
        "controller.delta_phi_value",
        "(missing)",
        "required when delta_phi",
    );
}

/// `delta_phi_value` is a number (one state) or, in versions with n-th order
/// plants, one entry per state; both forms are tried.
fn delta_phi_value_edits(v: f64) -> [Vec<(&'static str, Option<Value>)>; 2] {
    [
        vec![
            set("controller.delta_phi", s("constant")),
            set("controller.delta_phi_value", f(v)),
        ],
        vec![
            set("controller.delta_phi", s("constant")),
            set("controller.delta_phi_value", fs(&[v])),
        ],
    ]
}

fn first_schema_valid(variants: &[Vec<(&'static str, Option<Value>)>]) -> ScenarioError {
    let mut last = None;
    for v in variants {
        match Scenario::from_toml_str(&edited(BASE, v)) {
            Ok(_) => panic!("accepted: {v:?}"),
            Err(e @ ScenarioError::Parse { .. }) => last = Some(e),
            Err(e) => return e,
        }
    }
    panic!("no variant passes the schema: {last:?}")
}

#[test]
fn controller_delta_phi_value_non_negative() {
    for (v, shown, word) in [(-0.75, "-0.75", ">= 0"), (f64::NAN, "NaN", "finite")] {
        let e = first_schema_valid(&delta_phi_value_edits(v));
        let ScenarioError::Field(fe) = &e else {
            unreachable!()
        };
        let path = if fe.path.ends_with("[0]") {
            "controller.delta_phi_value[0]"
        } else {
            "controller.delta_phi_value"
        };
        assert_field(&e, path, shown, word);
    }
}

#[test]
fn controller_delta_phi_value_extra() {
    let variants = delta_phi_value_edits(0.75).map(|mut v| {
        v.remove(0);
        v
    });
    let e = first_schema_valid(&variants);
    assert_field(
        &e,
        "controller.delta_phi_value",
        "0.75",
        "only allowed with delta_phi",
    );
}

#[test]
fn controller_theta_hat0_length() {
    rule(
        BASE,
        &[set("controller.theta_hat0", fs(&[0.0]))],
        "controller.theta_hat0",
        "length 1",
        "4 entries",
    );
}

#[test]
fn controller_theta_hat0_finite() {
    rule(
        BASE,
        &[set("controller.theta_hat0", fs(&[0.0, 1.0, f64::NAN, 0.0]))],
        "controller.theta_hat0[2]",
        "NaN",
        "finite",
    );
}

#[test]
fn controller_theta_hat0_outside_box() {
    rule(
        BASE,
        &[set("controller.theta_hat0", fs(&[0.0, 2.5, -1.0, 0.0]))],
        "controller.theta_hat0[1]",
        "2.5",
        "[theta_min, theta_max]",
    );
    rule(
        BASE,
        &[set("controller.theta_hat0", fs(&[0.0, 1.0, -1.0, -1.125]))],
        "controller.theta_hat0[3]",
        "-1.125",
        "must lie in",
    );
}

#[test]
fn controller_theta_hat0_on_boundary_is_accepted() {
    let scn = accepted(
        BASE,
        &[set("controller.theta_hat0", fs(&[-1.0, 2.0, 0.0, 0.5]))],
    );
    Setup::new(&scn).unwrap();
}

#[test]
fn controller_u_limits_finite() {
    rule(
        BASE,
        &[set("controller.u_limits", fs(&[f64::NAN, 1.0]))],
        "controller.u_limits[0]",
        "NaN",
        "finite",
    );
    rule(
        BASE,
        &[set("controller.u_limits", fs(&[-1.0, f64::INFINITY]))],
        "controller.u_limits[1]",
        "inf",
        "finite",
    );
}

#[test]
fn controller_u_limits_ordered() {
    rule(
        BASE,
        &[set("controller.u_limits", fs(&[2.5, -2.5]))],
        "controller.u_limits",
        "[2.5, -2.5]",
        "u_min < u_max",
    );
    rule(
        BASE,
        &[set("controller.u_limits", fs(&[1.5, 1.5]))],
        "controller.u_limits",
        "[1.5, 1.5]",
        "u_min < u_max",
    );
}

// ---------------------------------------------------------------------------
// scenario.rs: simulation
// ---------------------------------------------------------------------------

#[test]
fn simulation_t_end_positive() {
    rule(
        BASE,
        &[set("simulation.t_end", f(0.0))],
        "simulation.t_end",
        "0",
        "> 0",
    );
    rule(
        BASE,
        &[set("simulation.t_end", f(-1.5))],
        "simulation.t_end",
        "-1.5",
        "> 0",
    );
    rule(
        BASE,
        &[set("simulation.t_end", f(f64::INFINITY))],
        "simulation.t_end",
        "inf",
        "finite",
    );
}

#[test]
fn simulation_step_positive() {
    rule(
        BASE,
        &[
            set("simulation.integrator", s("rk4")),
            set("simulation.step", f(-1e-3)),
        ],
        "simulation.step",
        "-0.001",
        "> 0",
    );
    rule(
        BASE,
        &[set("simulation.step", f(0.0))],
        "simulation.step",
        "0",
        "> 0",
    );
}

#[test]
fn simulation_step_at_most_t_end() {
    rule(
        BASE,
        &[
            set("simulation.integrator", s("rk4")),
            set("simulation.step", f(0.5)),
        ],
        "simulation.step",
        "0.5",
        "<= t_end",
    );
}

#[test]
fn simulation_rtol_positive() {
    rule(
        BASE,
        &[set("simulation.rtol", f(0.0))],
        "simulation.rtol",
        "0",
        "> 0",
    );
    rule(
        BASE,
        &[set("simulation.rtol", f(f64::NAN))],
        "simulation.rtol",
        "NaN",
        "finite",
    );
}

#[test]
fn simulation_atol_positive() {
    rule(
        BASE,
        &[set("simulation.atol", f(-1e-10))],
        "simulation.atol",
        "-0.0000000001",
        "> 0",
    );
}

#[test]
fn simulation_output_interval_positive() {
    rule(
        BASE,
        &[set("simulation.output_interval", f(0.0))],
        "simulation.output_interval",
        "0",
        "> 0",
    );
}

#[test]
fn simulation_final_window_positive() {
    rule(
        BASE,
        &[set("simulation.final_window", f(-0.1))],
        "simulation.final_window",
        "-0.1",
        "> 0",
    );
}

#[test]
fn simulation_final_window_at_most_t_end() {
    rule(
        BASE,
        &[set("simulation.final_window", f(0.25))],
        "simulation.final_window",
        "0.25",
        "<= t_end",
    );
    accepted(BASE, &[set("simulation.final_window", f(0.2))]);
}

#[test]
fn simulation_divergence_bound_positive() {
    rule(
        BASE,
        &[set("simulation.divergence_bound", f(0.0))],
        "simulation.divergence_bound",
        "0",
        "> 0",
    );
    rule(
        BASE,
        &[set("simulation.divergence_bound", f(f64::INFINITY))],
        "simulation.divergence_bound",
        "inf",
        "finite",
    );
}

#[test]
fn sampled_sample_period_missing() {
    rule(
        BASE_SAMPLED,
        &[del("simulation.sample_period")],
        "simulation.sample_period",
        "(missing)",
        "required in sampled",
    );
    rule(
        BASE,
        &[set("simulation.mode", s("sampled"))],
        "simulation.sample_period",
        "(missing)",
        "required in sampled mode",
    );
}

#[test]
fn sampled_sample_period_positive() {
    rule(
        BASE_SAMPLED,
        &[set("simulation.sample_period", f(0.0))],
        "simulation.sample_period",
        "0",
        "> 0",
    );
    rule(
        BASE_SAMPLED,
        &[set("simulation.sample_period", f(-0.001))],
        "simulation.sample_period",
        "-0.001",
        "> 0",
    );
    rule(
        BASE_SAMPLED,
        &[set("simulation.sample_period", f(f64::NAN))],
        "simulation.sample_period",
        "NaN",
        "finite",
    );
}

#[test]
fn sampled_sample_period_at_most_t_end() {
    rule(
        BASE_SAMPLED,
        &[set("simulation.sample_period", f(0.25))],
        "simulation.sample_period",
        "0.25",
        "<= t_end",
    );
}

#[test]
fn sampled_substeps_range() {
    rule(
        BASE_SAMPLED,
        &[set("simulation.substeps", i(0))],
        "simulation.substeps",
        "0",
        "1..=10000",
    );
    rule(
        BASE_SAMPLED,
        &[set("simulation.substeps", i(10_001))],
        "simulation.substeps",
        "10001",
        "1..=10000",
    );
    accepted(BASE_SAMPLED, &[set("simulation.substeps", i(10_000))]);
}

#[test]
fn sampled_sample_count_bound() {
    rule(
        BASE_SAMPLED,
        &[set("simulation.sample_period", f(1e-12))],
        "simulation.sample_period",
        "0.000000000001",
        "<= 1e10",
    );
}

#[test]
fn continuous_sample_period_not_allowed() {
    rule(
        BASE,
        &[set("simulation.sample_period", f(0.001))],
        "simulation.sample_period",
        "0.001",
        "only allowed in sampled",
    );
    rule(
        BASE_SAMPLED,
        &[
            set("simulation.mode", s("continuous")),
            set("controller.phi_d", s("online")),
            del("sensor.noise_std"),
            del("sensor.quantum"),
        ],
        "simulation.sample_period",
        "0.001",
        "sampled mode",
    );
}

#[test]
fn continuous_phi_d_table_not_allowed() {
    rule(
        BASE,
        &[set("controller.phi_d", s("table"))],
        "controller.phi_d",
        "table",
        "only allowed in sampled",
    );
    accepted(BASE, &[set("controller.phi_d", s("online"))]);
}

/// GAP: the error names `sensor` with the value `noise/quantisation`, not
/// the field (`sensor.noise_std`) nor the offending value.
#[test]
fn continuous_sensor_noise_not_allowed() {
    rule(
        BASE,
        &[set("sensor.noise_std", fs(&[0.01]))],
        "sensor.noise_std",
        "0.01",
        "only allowed in sampled",
    );
}

/// GAP: as above, for `sensor.quantum`.
#[test]
fn continuous_sensor_quantum_not_allowed() {
    rule(
        BASE,
        &[set("sensor.quantum", fs(&[0.125]))],
        "sensor.quantum",
        "0.125",
        "only allowed in sampled",
    );
}

#[test]
fn continuous_zero_sensor_models_are_allowed() {
    accepted(
        BASE,
        &[
            set("sensor.noise_std", fs(&[0.0])),
            set("sensor.quantum", fs(&[0.0])),
        ],
    );
}

#[test]
fn sensor_noise_std_length() {
    rule(
        BASE_SAMPLED,
        &[set("sensor.noise_std", fs(&[0.001, 0.001]))],
        "sensor.noise_std",
        "length 2",
        "1 entries",
    );
    rule(
        BASE,
        &[set("sensor.noise_std", fs(&[0.0, 0.0]))],
        "sensor.noise_std",
        "length 2",
        "one per state",
    );
}

#[test]
fn sensor_noise_std_non_negative() {
    rule(
        BASE_SAMPLED,
        &[set("sensor.noise_std", fs(&[-0.001]))],
        "sensor.noise_std[0]",
        "-0.001",
        ">= 0",
    );
    rule(
        BASE_SAMPLED,
        &[set("sensor.noise_std", fs(&[f64::INFINITY]))],
        "sensor.noise_std[0]",
        "inf",
        "finite",
    );
}

#[test]
fn sensor_quantum_length() {
    rule(
        BASE_SAMPLED,
        &[set("sensor.quantum", fs(&[]))],
        "sensor.quantum",
        "length 0",
        "1 entries",
    );
}

#[test]
fn sensor_quantum_non_negative() {
    rule(
        BASE_SAMPLED,
        &[set("sensor.quantum", fs(&[-0.5]))],
        "sensor.quantum[0]",
        "-0.5",
        ">= 0",
    );
    rule(
        BASE_SAMPLED,
        &[set("sensor.quantum", fs(&[f64::NAN]))],
        "sensor.quantum[0]",
        "NaN",
        "finite",
    );
}

// ---------------------------------------------------------------------------
// integrate.rs: DpOptions::validate (scenario files only set rtol/atol, which
// are already checked > 0, so these rules are exercised directly)
// ---------------------------------------------------------------------------

fn dp_err(o: DpOptions, path: &str, value: &str, rule_word: &str) {
    let e = o.validate("simulation").unwrap_err();
    assert_field(&ScenarioError::Field(e), path, value, rule_word);
}

#[test]
fn dp_options_default_is_valid() {
    DpOptions::default().validate("simulation").unwrap();
    DpOptions {
        rtol: 0.0,
        ..DpOptions::default()
    }
    .validate("simulation")
    .unwrap();
}

#[test]
fn dp_rtol() {
    dp_err(
        DpOptions {
            rtol: -1e-6,
            ..DpOptions::default()
        },
        "simulation.rtol",
        "-0.000001",
        "≥ 0",
    );
    dp_err(
        DpOptions {
            rtol: f64::NAN,
            ..DpOptions::default()
        },
        "simulation.rtol",
        "NaN",
        "finite",
    );
}

#[test]
fn dp_atol() {
    dp_err(
        DpOptions {
            atol: f64::INFINITY,
            ..DpOptions::default()
        },
        "simulation.atol",
        "inf",
        "finite",
    );
    dp_err(
        DpOptions {
            atol: -1.5,
            ..DpOptions::default()
        },
        "simulation.atol",
        "-1.5",
        "≥ 0",
    );
}

#[test]
fn dp_tolerances_not_both_zero() {
    dp_err(
        DpOptions {
            rtol: 0.0,
            atol: 0.0,
            ..DpOptions::default()
        },
        "simulation.atol",
        "0",
        "rtol + atol must be > 0",
    );
}

#[test]
fn dp_h_min() {
    dp_err(
        DpOptions {
            h_min: -1e-3,
            ..DpOptions::default()
        },
        "simulation.h_min",
        "-0.001",
        "≥ 0",
    );
    dp_err(
        DpOptions {
            h_min: f64::INFINITY,
            ..DpOptions::default()
        },
        "simulation.h_min",
        "inf",
        "finite",
    );
}

#[test]
fn dp_h_max() {
    dp_err(
        DpOptions {
            h_max: 0.0,
            ..DpOptions::default()
        },
        "simulation.h_max",
        "0",
        "> 0",
    );
    dp_err(
        DpOptions {
            h_max: f64::NAN,
            ..DpOptions::default()
        },
        "simulation.h_max",
        "NaN",
        "> 0",
    );
    dp_err(
        DpOptions {
            h_min: 0.5,
            h_max: 0.25,
            ..DpOptions::default()
        },
        "simulation.h_max",
        "0.25",
        "≥ h_min",
    );
}

#[test]
fn dp_h_init() {
    dp_err(
        DpOptions {
            h_init: Some(0.0),
            ..DpOptions::default()
        },
        "simulation.h_init",
        "0",
        "> 0",
    );
    dp_err(
        DpOptions {
            h_init: Some(f64::INFINITY),
            ..DpOptions::default()
        },
        "simulation.h_init",
        "inf",
        "finite",
    );
}

#[test]
fn dp_max_steps() {
    dp_err(
        DpOptions {
            max_steps: 0,
            ..DpOptions::default()
        },
        "simulation.max_steps",
        "0",
        "≥ 1",
    );
}

// ---------------------------------------------------------------------------
// Gaps: inputs that pass validation but cannot run
// ---------------------------------------------------------------------------

/// GAP: continuous mode bounds nothing like `t_end / output_interval`
/// (sampled mode bounds `t_end / sample_period`): this run would log
/// ~1e300 rows, i.e. never finish.
#[test]
fn gap_continuous_output_interval_count_is_unbounded() {
    let text = edited(BASE, &[set("simulation.output_interval", f(1e-300))]);
    assert!(
        Scenario::from_toml_str(&text).is_err(),
        "t_end / output_interval = 2e299 rows accepted"
    );
}

/// GAP: likewise `t_end` itself (continuous: `t_end = 1e300` with the
/// default output interval of 1e-3).
#[test]
fn gap_continuous_t_end_is_unbounded() {
    let text = edited(
        BASE,
        &[
            set("simulation.t_end", f(1e300)),
            del("simulation.output_interval"),
        ],
    );
    assert!(
        Scenario::from_toml_str(&text).is_err(),
        "t_end = 1e300 accepted"
    );
}

/// GAP: RK4 `step` has no lower bound relative to `t_end`: ~1e299 steps.
#[test]
fn gap_rk4_step_count_is_unbounded() {
    let text = edited(
        BASE,
        &[
            set("simulation.integrator", s("rk4")),
            set("simulation.step", f(1e-300)),
        ],
    );
    assert!(
        Scenario::from_toml_str(&text).is_err(),
        "t_end / step = 2e299 steps accepted"
    );
}

/// GAP/BUG: `t_end / sample_period <= 1e10` admits 1e10 samples; with
/// `phi_d = "table"` `simulate` then allocates `1e10 · p` f64 (320 GB for
/// p = 4) in sim.rs (`vec![0.0; k_total * p]`) and the process aborts
/// instead of returning an error. Validation should refuse it (or the table
/// size should be checked).
#[test]
fn gap_sampled_phi_d_table_size_is_unbounded() {
    let text = edited(
        BASE_SAMPLED,
        &[
            set("simulation.t_end", f(1e4)),
            set("simulation.sample_period", f(1e-6)),
        ],
    );
    let scn = Scenario::from_toml_str(&text);
    assert!(
        scn.is_err(),
        "1e10 samples with a 4e10-entry phi_d table accepted"
    );
}

/// GAP: the `substeps` rule only runs in sampled mode, while the mirror case
/// (`sample_period` in continuous mode) is refused: `substeps = 0` in
/// continuous mode is silently accepted and ignored.
#[test]
fn gap_substeps_zero_in_continuous_mode_is_accepted() {
    let text = edited(BASE, &[set("simulation.substeps", i(0))]);
    assert!(
        Scenario::from_toml_str(&text).is_err(),
        "substeps = 0 accepted in continuous mode"
    );
}

// ---------------------------------------------------------------------------
// Property test: nothing panics
// ---------------------------------------------------------------------------

const KEYS: &[&str] = &[
    "name",
    "description",
    "plant",
    "reference",
    "controller",
    "simulation",
    "sensor",
    "order",
    "regressor",
    "theta",
    "theta_min",
    "theta_max",
    "x0",
    "disturbance",
    "delta",
    "kind",
    "x",
    "k",
    "omega",
    "c",
    "factors",
    "law",
    "epsilon",
    "k_s1",
    "robust",
    "h_bound",
    "h_given",
    "gamma",
    "theta_hat0",
    "delta_phi",
    "delta_phi_value",
    "phi_d",
    "u_limits",
    "mode",
    "t_end",
    "integrator",
    "step",
    "rtol",
    "atol",
    "sample_period",
    "substeps",
    "output_interval",
    "final_window",
    "divergence_bound",
    "noise_std",
    "quantum",
    "seed",
    "value",
    "offset",
    "terms",
    "amplitude",
    "frequency_hz",
    "phase_rad",
    "y0",
    "y1",
    "t0",
    "duration",
    "smoothness",
    "return_after",
    "period",
    "knot_period",
    "gain",
];

const WORDS: &[&str] = &[
    "dcarc",
    "arc",
    "drc",
    "tanh",
    "quadratic",
    "elementwise",
    "norm",
    "given",
    "computed",
    "catalogue",
    "constant",
    "online",
    "table",
    "continuous",
    "sampled",
    "rk4",
    "dopri5",
    "power",
    "signed_square",
    "sin",
    "cos",
    "product",
    "zero",
    "sinusoid",
    "random_smooth",
    "state_dependent",
    "sinusoids",
    "point_to_point",
    "filtered_square",
    "",
];

/// Paths of the base documents (and optional keys) that overrides target.
const PATHS: &[&str] = &[
    "name",
    "plant",
    "plant.order",
    "plant.regressor",
    "plant.regressor[0]",
    "plant.regressor[1]",
    "plant.regressor[1].omega",
    "plant.regressor[1].x",
    "plant.regressor[2].c",
    "plant.regressor[3].kind",
    "plant.theta",
    "plant.theta[0]",
    "plant.theta_min[1]",
    "plant.theta_max[2]",
    "plant.theta_max",
    "plant.x0",
    "plant.x0[0]",
    "plant.delta",
    "plant.disturbance",
    "plant.disturbance.kind",
    "plant.disturbance.amplitude",
    "reference",
    "reference.kind",
    "reference.terms",
    "reference.terms[0].frequency_hz",
    "reference.terms[0].amplitude",
    "reference.offset",
    "controller",
    "controller.law",
    "controller.k",
    "controller.epsilon",
    "controller.k_s1",
    "controller.robust",
    "controller.h_bound",
    "controller.h_given",
    "controller.gamma",
    "controller.gamma[1]",
    "controller.theta_hat0",
    "controller.delta_phi",
    "controller.delta_phi_value",
    "controller.phi_d",
    "controller.u_limits",
    "simulation",
    "simulation.mode",
    "simulation.t_end",
    "simulation.integrator",
    "simulation.step",
    "simulation.rtol",
    "simulation.atol",
    "simulation.sample_period",
    "simulation.substeps",
    "simulation.output_interval",
    "simulation.final_window",
    "simulation.divergence_bound",
    "sensor",
    "sensor.noise_std",
    "sensor.quantum",
    "sensor.seed",
];

fn special_float() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(f64::MAX),
        Just(f64::MIN),
        Just(f64::MIN_POSITIVE),
        Just(5e-324),
        Just(0.0),
        Just(-0.0),
        Just(1e300),
        Just(-1e300),
        Just(1e-300),
        any::<f64>(),
        -2.0..2.0f64,
        0.0..1e-3f64,
        -1e6..1e6f64,
    ]
}

fn toml_float(x: f64) -> String {
    if x.is_nan() {
        "nan".into()
    } else if x == f64::INFINITY {
        "inf".into()
    } else if x == f64::NEG_INFINITY {
        "-inf".into()
    } else {
        format!("{x:?}")
    }
}

fn key() -> impl Strategy<Value = String> {
    prop_oneof![3 => prop::sample::select(KEYS).prop_map(String::from), 1 => "[a-z_]{1,8}"]
}

fn value() -> impl Strategy<Value = Value> {
    let leaf = prop_oneof![
        special_float().prop_map(Value::Float),
        prop_oneof![
            Just(0i64),
            Just(1),
            Just(2),
            Just(7),
            Just(-1),
            Just(i64::MAX),
            Just(i64::MIN),
            any::<i64>()
        ]
        .prop_map(Value::Integer),
        (0i64..20).prop_map(Value::Integer),
        any::<bool>().prop_map(Value::Boolean),
        prop_oneof![3 => prop::sample::select(WORDS).prop_map(String::from), 1 => ".{0,8}"]
            .prop_map(Value::String),
    ];
    leaf.prop_recursive(3, 24, 5, |inner| {
        prop_oneof![
            prop::collection::vec(special_float().prop_map(Value::Float), 0..6)
                .prop_map(Value::Array),
            prop::collection::vec(inner.clone(), 0..5).prop_map(Value::Array),
            (
                prop::sample::select(WORDS),
                prop::collection::vec((key(), inner), 0..4)
            )
                .prop_map(|(kind, kv)| {
                    let mut t: Table = kv.into_iter().collect();
                    t.insert("kind".into(), Value::String(kind.to_string()));
                    Value::Table(t)
                }),
        ]
    })
}

/// A random document: random sections with real and random keys.
fn random_document() -> impl Strategy<Value = String> {
    prop::collection::vec((key(), prop::collection::vec((key(), value()), 0..8)), 0..7).prop_map(
        |sections| {
            let t: Table = sections
                .into_iter()
                .map(|(k, kv)| (k, Value::Table(kv.into_iter().collect())))
                .collect();
            toml::to_string(&t).unwrap_or_default()
        },
    )
}

/// A base document with random overrides / deletions of real paths.
fn overridden_base() -> impl Strategy<Value = String> {
    (
        any::<bool>(),
        prop::collection::vec(
            (
                prop::sample::select(PATHS),
                prop::option::weighted(0.85, value()),
            ),
            1..4,
        ),
    )
        .prop_map(|(sampled, edits)| {
            let mut r = root(if sampled { BASE_SAMPLED } else { BASE });
            for (p, v) in edits {
                apply(&mut r, p, v);
            }
            toml::to_string(&r).unwrap_or_default()
        })
}

const FLOAT_PATHS: &[&str] = &[
    "plant.delta",
    "plant.theta[0]",
    "plant.theta[3]",
    "plant.theta_min[1]",
    "plant.theta_max[2]",
    "plant.x0[0]",
    "plant.regressor[1].omega",
    "plant.regressor[2].c",
    "plant.disturbance.amplitude",
    "plant.disturbance.frequency_hz",
    "reference.offset",
    "reference.terms[0].amplitude",
    "reference.terms[0].frequency_hz",
    "reference.terms[0].phase_rad",
    "controller.k",
    "controller.epsilon",
    "controller.k_s1",
    "controller.h_given",
    "controller.delta_phi_value",
    "controller.gamma[1]",
    "simulation.t_end",
    "simulation.step",
    "simulation.rtol",
    "simulation.atol",
    "simulation.sample_period",
    "simulation.output_interval",
    "simulation.final_window",
    "simulation.divergence_bound",
];

const VECTOR_PATHS: &[&str] = &[
    "plant.theta",
    "plant.theta_min",
    "plant.theta_max",
    "plant.x0",
    "controller.gamma",
    "controller.theta_hat0",
    "controller.u_limits",
    "sensor.noise_std",
    "sensor.quantum",
];

const INT_PATHS: &[&str] = &[
    "plant.order",
    "plant.regressor[1].x",
    "simulation.substeps",
    "sensor.seed",
];

const ENUM_PATHS: &[(&str, &[&str])] = &[
    ("controller.law", &["dcarc", "arc", "drc"]),
    ("controller.robust", &["tanh", "quadratic"]),
    ("controller.h_bound", &["elementwise", "norm", "given"]),
    (
        "controller.delta_phi",
        &["computed", "catalogue", "constant"],
    ),
    ("controller.phi_d", &["online", "table"]),
    ("simulation.mode", &["continuous", "sampled"]),
    ("simulation.integrator", &["rk4", "dopri5"]),
];

fn plausible_float() -> impl Strategy<Value = f64> {
    prop_oneof![
        3 => -2.0..2.0f64,
        2 => 1e-6..1.0f64,
        1 => -1e4..1e4f64,
        2 => special_float(),
    ]
}

fn sane_term() -> impl Strategy<Value = Value> {
    let kinds = prop::sample::select(
        &[
            "constant",
            "power",
            "signed_square",
            "sin",
            "cos",
            "tanh",
            "product",
        ][..],
    );
    (kinds, 0i64..4, 0i64..20, plausible_float()).prop_map(|(kind, x, k, w)| {
        let mut t = Table::new();
        t.insert("kind".into(), s(kind));
        match kind {
            "power" => {
                t.insert("x".into(), i(x));
                t.insert("k".into(), i(k));
            }
            "signed_square" => {
                t.insert("x".into(), i(x));
            }
            "sin" | "cos" => {
                t.insert("omega".into(), f(w));
            }
            "tanh" => {
                t.insert("c".into(), f(w));
            }
            "product" => {
                let factor = tbl(&[("kind", s("power")), ("x", i(1)), ("k", i(k % 4))]);
                t.insert(
                    "factors".into(),
                    Value::Array(vec![factor; (x as usize) % 3]),
                );
            }
            _ => {}
        }
        Value::Table(t)
    })
}

fn sane_reference() -> impl Strategy<Value = Value> {
    let kinds = prop::sample::select(&["constant", "point_to_point", "filtered_square"][..]);
    (
        kinds,
        plausible_float(),
        plausible_float(),
        0i64..70,
        any::<bool>(),
    )
        .prop_map(|(kind, a, b, n, dwell)| match kind {
            "constant" => tbl(&[("kind", s(kind)), ("value", f(a))]),
            "point_to_point" => {
                let mut t = tbl(&[
                    ("kind", s(kind)),
                    ("y0", f(a)),
                    ("y1", f(1.0)),
                    ("duration", f(b)),
                    ("smoothness", i(n % 40)),
                ]);
                if dwell {
                    t.as_table_mut()
                        .unwrap()
                        .insert("return_after".into(), f(b.abs() * 0.5));
                }
                t
            }
            _ => tbl(&[
                ("kind", s(kind)),
                ("amplitude", f(a)),
                ("period", f(b)),
                ("omega", f(a.abs() * 50.0)),
                ("order", i(n)),
            ]),
        })
}

fn sane_disturbance() -> impl Strategy<Value = Value> {
    let kinds = prop::sample::select(
        &[
            "zero",
            "constant",
            "sinusoid",
            "random_smooth",
            "state_dependent",
        ][..],
    );
    (kinds, plausible_float(), plausible_float(), any::<u64>()).prop_map(|(kind, a, b, seed)| {
        match kind {
            "zero" => tbl(&[("kind", s(kind))]),
            "constant" => tbl(&[("kind", s(kind)), ("value", f(a))]),
            "sinusoid" => tbl(&[
                ("kind", s(kind)),
                ("amplitude", f(a)),
                ("frequency_hz", f(b)),
                ("phase_rad", f(b)),
            ]),
            "random_smooth" => tbl(&[
                ("kind", s(kind)),
                ("amplitude", f(a)),
                ("knot_period", f(b)),
                ("seed", i((seed >> 1) as i64)),
            ]),
            _ => tbl(&[
                ("kind", s(kind)),
                ("amplitude", f(a)),
                ("gain", f(b)),
                ("frequency_hz", f(b.abs())),
            ]),
        }
    })
}

/// One override whose value has (mostly) the right type for its path, so
/// that documents get past the schema into validation, design and the run.
fn typed_edit() -> impl Strategy<Value = (String, Option<Value>)> {
    prop_oneof![
        6 => (prop::sample::select(FLOAT_PATHS), plausible_float()).prop_map(|(p, x)| (p.to_string(), Some(f(x)))),
        3 => (prop::sample::select(VECTOR_PATHS), prop::collection::vec(plausible_float(), 0..6))
            .prop_map(|(p, v)| (p.to_string(), Some(fs(&v)))),
        2 => (prop::sample::select(VECTOR_PATHS), prop::sample::select(&[1usize, 2, 4][..]), plausible_float())
            .prop_map(|(p, n, x)| (p.to_string(), Some(fs(&vec![x; n])))),
        2 => (prop::sample::select(INT_PATHS), prop_oneof![0i64..8, any::<i64>(), 9990i64..10010])
            .prop_map(|(p, n)| (p.to_string(), Some(i(n)))),
        3 => (prop::sample::select(ENUM_PATHS), any::<prop::sample::Index>())
            .prop_map(|((p, vs), ix)| (p.to_string(), Some(s(ix.get::<&str>(vs))))),
        2 => sane_term().prop_map(|t| ("plant.regressor[3]".to_string(), Some(t))),
        1 => sane_term().prop_map(|t| ("plant.regressor[4]".to_string(), Some(t))),
        2 => sane_reference().prop_map(|r| ("reference".to_string(), Some(r))),
        2 => sane_disturbance().prop_map(|d| ("plant.disturbance".to_string(), Some(d))),
        2 => prop::sample::select(PATHS).prop_map(|p| (p.to_string(), None)),
        1 => (prop::sample::select(PATHS), value()).prop_map(|(p, v)| (p.to_string(), Some(v))),
    ]
}

fn typed_overrides() -> impl Strategy<Value = String> {
    (any::<bool>(), prop::collection::vec(typed_edit(), 1..4)).prop_map(|(sampled, edits)| {
        let mut r = root(if sampled { BASE_SAMPLED } else { BASE });
        for (p, v) in edits {
            apply(&mut r, &p, v);
        }
        toml::to_string(&r).unwrap_or_default()
    })
}

#[derive(Debug, Clone)]
enum Mutation {
    DeleteLine(usize),
    DuplicateLine(usize),
    Number(usize, String),
    StringValue(usize, String),
    InsertLine(usize, String, String),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        1 => any::<usize>().prop_map(Mutation::DeleteLine),
        1 => any::<usize>().prop_map(Mutation::DuplicateLine),
        3 => (any::<usize>(), prop_oneof![
            special_float().prop_map(toml_float),
            any::<i64>().prop_map(|i| i.to_string()),
            (0i64..12).prop_map(|i| i.to_string()),
        ])
            .prop_map(|(i, v)| Mutation::Number(i, v)),
        1 => (any::<usize>(), prop_oneof![prop::sample::select(WORDS).prop_map(String::from), "[a-z]{0,6}"])
            .prop_map(|(i, v)| Mutation::StringValue(i, v)),
        1 => (any::<usize>(), key(), value()).prop_map(|(i, k, v)| {
            let text = toml::to_string(&Table::from_iter([("v".to_string(), v)])).unwrap_or_default();
            let v = text.strip_prefix("v = ").unwrap_or("1").trim().to_string();
            Mutation::InsertLine(i, k, v)
        }),
    ]
}

/// Spans of number tokens (integers, floats, nan, inf) in `text`.
fn number_spans(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut spans = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let prev_ok =
            i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_' || b[i - 1] == b'"');
        let starts =
            b[i].is_ascii_digit() || (b[i] == b'-' && i + 1 < b.len() && b[i + 1].is_ascii_digit());
        if prev_ok && starts {
            let s = i;
            i += 1;
            while i < b.len() && (b[i].is_ascii_digit() || b"._eE+-".contains(&b[i])) {
                i += 1;
            }
            spans.push((s, i));
        } else {
            i += 1;
        }
    }
    spans
}

fn mutate(base: &str, muts: &[Mutation]) -> String {
    let mut text = base.to_string();
    for m in muts {
        let mut lines: Vec<String> = text.lines().map(String::from).collect();
        let n = lines.len().max(1);
        match m {
            Mutation::DeleteLine(i) if !lines.is_empty() => {
                lines.remove(i % n);
            }
            Mutation::DuplicateLine(i) if !lines.is_empty() => {
                let l = lines[i % n].clone();
                lines.insert(i % n, l);
            }
            Mutation::Number(i, v) => {
                let spans = number_spans(&text);
                if !spans.is_empty() {
                    let (a, b) = spans[i % spans.len()];
                    text.replace_range(a..b, v);
                }
                continue;
            }
            Mutation::StringValue(i, v) => {
                let eq: Vec<usize> = (0..lines.len())
                    .filter(|&j| lines[j].contains(" = "))
                    .collect();
                if !eq.is_empty() {
                    let j = eq[i % eq.len()];
                    let k = lines[j].find(" = ").unwrap_or(0);
                    lines[j] = format!("{} = \"{v}\"", &lines[j][..k]);
                }
            }
            Mutation::InsertLine(i, k, v) => {
                lines.insert(i % (lines.len() + 1), format!("{k} = {v}"));
            }
            _ => {}
        }
        text = lines.join("\n");
    }
    text
}

/// Stops a run (cleanly, through the observer's error) after a time budget.
struct Budget {
    start: Instant,
    limit: Duration,
}

impl Observer for Budget {
    fn record(&mut self, _row: &Row<'_>) -> Result<(), String> {
        if self.start.elapsed() > self.limit {
            Err("time budget exhausted".into())
        } else {
            Ok(())
        }
    }
}

/// The scenario with a very short horizon and bounded step/sample counts.
fn shortened(scn: &Scenario) -> Scenario {
    let mut s = scn.clone();
    let sm = &mut s.simulation;
    let t_end = sm.t_end.min(0.05);
    sm.t_end = t_end;
    sm.final_window = sm.final_window.map(|w| w.min(t_end));
    match sm.mode {
        Mode::Continuous => {
            sm.output_interval = Some(t_end / 10.0);
            if sm.integrator == IntegratorKind::Rk4 {
                sm.step = Some(sm.step.unwrap_or(1e-4).clamp(t_end * 1e-4, t_end));
            } else {
                sm.step = sm.step.map(|h| h.min(t_end));
            }
        }
        Mode::Sampled => {
            let ts = sm
                .sample_period
                .unwrap_or(1e-3)
                .clamp(t_end / 2000.0, t_end);
            sm.sample_period = Some(ts);
            sm.output_interval = Some(ts);
            sm.substeps = Some(sm.substeps.unwrap_or(10).clamp(1, 50));
        }
    }
    s
}

/// Inputs that hit the known `FilteredSquare` hang (see
/// `filtered_square_tiny_period_evaluates_promptly`): not run, so the property
/// test stays bounded in time.
fn known_hang(s: &Scenario) -> bool {
    match s.reference {
        ReferenceSpec::FilteredSquare { period, .. } => s.simulation.t_end / (0.5 * period) > 1e4,
        _ => false,
    }
}

/// Parses, designs and (shortened) runs; anything but a panic is fine.
fn exercise(text: &str) {
    let Ok(scn) = Scenario::from_toml_str(text) else {
        return;
    };
    // A validated scenario re-validates.
    scn.validate().unwrap();
    if let Err(e) = Setup::new(&scn) {
        assert!(!e.to_string().is_empty());
    }
    let short = shortened(&scn);
    if known_hang(&short) {
        return;
    }
    if let Ok(setup) = Setup::new(&short) {
        let mut obs = Budget {
            start: Instant::now(),
            limit: Duration::from_millis(500),
        };
        if let Err(e) = simulate(&setup, &mut obs) {
            assert!(!e.to_string().is_empty());
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_strings_never_panic(text in prop_oneof![any::<String>(), "[ -~\n]{0,300}", "[\\[\\]a-z_=\"{}.,0-9\n -]{0,300}"]) {
        exercise(&text);
    }

    #[test]
    fn random_documents_never_panic(text in random_document()) {
        exercise(&text);
    }

    #[test]
    fn overridden_bases_never_panic(text in overridden_base()) {
        exercise(&text);
    }

    #[test]
    fn typed_overrides_never_panic(text in typed_overrides()) {
        exercise(&text);
    }

    #[test]
    fn mutated_bases_never_panic(sampled in any::<bool>(), muts in prop::collection::vec(mutation(), 1..4)) {
        let base = if sampled { BASE_SAMPLED } else { BASE };
        exercise(&mutate(base, &muts));
    }
}
