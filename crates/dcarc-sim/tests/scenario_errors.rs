//! Every rule of the scenario schema: a valid base document with one field
//! changed must be refused with an error that names the exact field path,
//! the offending value and the rule. Then a property test feeds arbitrary and
//! mutated documents through parsing, design and a very short run: nothing
//! may panic.
//!
//! The bases are the shared fixtures `tests/fixtures/first_order.toml`
//! (continuous) and `first_order_sampled.toml` (sampled). The rules are case
//! tables, one per part of the schema: a row is a case's name, its base, the
//! edits (`support/toml_edit.rs`: `set("plant.order", i(0))`, `del(..)`) and
//! what is expected (the error's path, a fragment of its value and of its
//! rule or message). One driver runs a table and names every failing case.
//! Checks that do not fit a row (several stages, either of two forms of the
//! error, the display of an error) stay as tests of their own.
//!
//! The regression tests at the end (`*_is_bounded`, `*_is_refused`) guard
//! rules that were missing when this file was written and have since been
//! added to the validation.

#[path = "support/toml_edit.rs"]
mod toml_edit;

use dcarc_sim::error::FieldError;
use dcarc_sim::integrate::DpOptions;
use dcarc_sim::noise::GaussianNoise;
use dcarc_sim::sim::{Observer, Row};
use dcarc_sim::siso::Scenario;
use dcarc_sim::siso::{simulate, Quantity, Setup};
use dcarc_sim::ScenarioError;
use proptest::prelude::*;
use std::collections::HashSet;
use std::time::{Duration, Instant};
use toml::{Table, Value};
use toml_edit::{apply, del, edited, f, fs, i, root, s, set, tbl, Edit};

/// A valid continuous-mode scenario (short run).
const BASE: &str = include_str!("fixtures/first_order.toml");

/// A valid sampled-mode scenario (short run).
const BASE_SAMPLED: &str = include_str!("fixtures/first_order_sampled.toml");

// ---------------------------------------------------------------------------
// Checks and the table driver
// ---------------------------------------------------------------------------

/// A check's verdict: `Err` says what is wrong.
type Check = Result<(), String>;

/// `Err(format!(..))` unless `cond`.
macro_rules! ensure {
    ($cond:expr, $($msg:tt)+) => {
        if !$cond {
            return Err(format!($($msg)+));
        }
    };
}

/// The text the carets of a source snippet are under (the snippet of a
/// field error, or the one in a parse error's message).
fn underlined(snippet: &str) -> Option<String> {
    let lines: Vec<&str> = snippet.lines().collect();
    let i = lines.iter().position(|l| l.contains('^'))?;
    let carets = lines[i];
    let src: Vec<char> = lines.get(i.checked_sub(1)?)?.chars().collect();
    let start = carets.find('^')?;
    let n = carets.matches('^').count();
    Some(src.get(start..start + n)?.iter().collect())
}

/// The snippet of a field error is shown after it; when the line is the
/// field's own (the key is written in the file, not defaulted) and the value
/// is a number, the carets are under that number as the file writes it.
fn check_snippet(e: &ScenarioError, fe: &FieldError, snippet: &str) -> Check {
    ensure!(
        e.to_string().ends_with(snippet.trim_end()),
        "`{e}` should show the snippet"
    );
    let last_key = fe.path.rsplit('.').next().unwrap_or_default();
    let last_key = last_key.split('[').next().unwrap_or_default();
    let source_line = snippet.lines().nth(2).unwrap_or_default();
    if let (Some(v), true) = (number(&fe.value), source_line.contains(last_key)) {
        let under = underlined(snippet).unwrap_or_default();
        ensure!(
            number(&under).is_some_and(|u| u == v || (u.is_nan() && v.is_nan())),
            "the carets should be under {v}, are under `{under}`:\n{snippet}"
        );
    }
    Ok(())
}

/// A number as written in TOML (`nan`, `-inf`, `1e-3`, `7`).
fn number(s: &str) -> Option<f64> {
    let s = s.trim().replace('_', "");
    s.parse().ok()
}

/// The field error and its display (as `FieldError` and as the CLI's
/// `ScenarioError`) name `path`, contain `value` and the rule word. An
/// error checked against the text shows the line of the field (see
/// [`check_snippet`]).
fn check_field(e: &ScenarioError, path: &str, value: &str, rule_word: &str) -> Check {
    let ScenarioError::Field(fe) = e else {
        return Err(format!("expected a field error at `{path}`, got {e:?}"));
    };
    if let Some(snippet) = &fe.snippet {
        check_snippet(e, fe, snippet)?;
    }
    ensure!(fe.path == path, "path of {fe:?} should be `{path}`");
    ensure!(
        fe.value.contains(value),
        "value of {fe:?} should contain `{value}`"
    );
    ensure!(
        fe.rule.contains(rule_word),
        "rule of {fe:?} should contain `{rule_word}`"
    );
    for shown in [fe.to_string(), e.to_string()] {
        ensure!(shown.contains(path), "`{shown}` should name `{path}`");
        ensure!(shown.contains(value), "`{shown}` should contain `{value}`");
        ensure!(
            shown.contains(rule_word),
            "`{shown}` should contain `{rule_word}`"
        );
    }
    Ok(())
}

/// A schema (parse) error at `path` (`""`: the document's root) whose
/// message contains every word, and whose display names the path and shows
/// the message.
fn check_parse(e: &ScenarioError, path: &str, words: &[&str]) -> Check {
    let ScenarioError::Parse { path: p, message } = e else {
        return Err(format!("expected a parse error at `{path}`, got {e:?}"));
    };
    let root_path = path.is_empty() && p == ".";
    ensure!(p == path || root_path, "path of {e:?} should be `{path}`");
    let shown = e.to_string();
    if !path.is_empty() {
        ensure!(
            shown.contains(&format!("`{path}`")),
            "`{shown}` should name `{path}`"
        );
    }
    ensure!(
        shown.contains(message.as_str()),
        "`{shown}` should contain the message"
    );
    for w in words {
        ensure!(
            message.contains(w),
            "message `{message}` should contain `{w}`"
        );
    }
    Ok(())
}

/// Runs `check` on every case of a table and fails naming every case that
/// failed, with what was wrong. Case names are unique within a table.
fn drive<T>(table: &str, cases: &[T], name: impl Fn(&T) -> &str, check: impl Fn(&T) -> Check) {
    assert!(!cases.is_empty(), "{table}: empty table");
    let mut seen = HashSet::new();
    let mut failed = Vec::new();
    for c in cases {
        assert!(
            seen.insert(name(c)),
            "{table}: two cases named `{}`",
            name(c)
        );
        if let Err(why) = check(c) {
            failed.push(format!("case `{}`: {why}", name(c)));
        }
    }
    assert!(
        failed.is_empty(),
        "{table}: {} of {} cases failed:\n{}",
        failed.len(),
        cases.len(),
        failed.join("\n")
    );
}

/// What a document must give.
enum Expect {
    /// Refused by validation: a field error at `path` whose value contains
    /// `value` and whose rule contains `rule` (see [`check_field`]).
    Field {
        path: String,
        value: String,
        rule: String,
    },
    /// Refused by the schema: a parse error at `path` whose message contains
    /// every word (see [`check_parse`]).
    Parse {
        path: &'static str,
        words: Vec<String>,
    },
    /// Refused, and the displayed error contains every fragment (the field
    /// inside a tagged table, where the path stops at the table).
    Shows(&'static [&'static str]),
    /// Refused, and the carets of the displayed snippet are under exactly
    /// this text (an array element, a field of an inline table, a key).
    Caret(&'static str),
    /// Accepted by validation.
    Accepted,
    /// Accepted, and `Setup::new` designs the controller.
    Designs,
}

/// One row of a case table: the base document with `edits` must give `expect`.
struct Case {
    name: String,
    base: &'static str,
    edits: Vec<Edit<'static>>,
    expect: Expect,
}

/// Refused by validation at `path` (value and rule fragments).
fn refused(
    name: &str,
    base: &'static str,
    edits: &[Edit<'static>],
    path: &str,
    value: &str,
    rule: &str,
) -> Case {
    Case {
        name: name.into(),
        base,
        edits: edits.to_vec(),
        expect: Expect::Field {
            path: path.into(),
            value: value.into(),
            rule: rule.into(),
        },
    }
}

/// Refused by the schema at `path`, the message containing every word.
fn schema(
    name: &str,
    base: &'static str,
    edits: &[Edit<'static>],
    path: &'static str,
    words: &[&str],
) -> Case {
    Case {
        name: name.into(),
        base,
        edits: edits.to_vec(),
        expect: Expect::Parse {
            path,
            words: words.iter().map(|w| w.to_string()).collect(),
        },
    }
}

/// Refused, the display containing every fragment.
fn shows(name: &str, edits: &[Edit<'static>], fragments: &'static [&'static str]) -> Case {
    Case {
        name: name.into(),
        base: BASE,
        edits: edits.to_vec(),
        expect: Expect::Shows(fragments),
    }
}

/// Refused, the carets under `under`.
fn caret(name: &str, edits: &[Edit<'static>], under: &'static str) -> Case {
    Case {
        name: name.into(),
        base: BASE,
        edits: edits.to_vec(),
        expect: Expect::Caret(under),
    }
}

/// Accepted by validation.
fn ok(name: &str, base: &'static str, edits: &[Edit<'static>]) -> Case {
    Case {
        name: name.into(),
        base,
        edits: edits.to_vec(),
        expect: Expect::Accepted,
    }
}

/// Accepted, and designs.
fn designs(name: &str, base: &'static str, edits: &[Edit<'static>]) -> Case {
    Case {
        name: name.into(),
        base,
        edits: edits.to_vec(),
        expect: Expect::Designs,
    }
}

impl Case {
    fn check(&self) -> Check {
        let text = edited(self.base, &self.edits);
        let parsed = Scenario::from_toml_str(&text);
        match (&self.expect, parsed) {
            (Expect::Field { path, value, rule }, Ok(_)) => Err(format!(
                "accepted, expected `{path}` = {value} to be refused ({rule}):\n{text}"
            )),
            (Expect::Field { path, value, rule }, Err(e)) => {
                // Refused from the text: the error shows its line.
                ensure!(
                    matches!(&e, ScenarioError::Field(fe) if fe.snippet.is_some()),
                    "{e:?} has no snippet"
                );
                check_field(&e, path, value, rule)
            }
            (Expect::Parse { path, .. }, Ok(_)) => Err(format!(
                "accepted, expected a parse error at `{path}`:\n{text}"
            )),
            (Expect::Parse { path, words }, Err(e)) => {
                let words: Vec<&str> = words.iter().map(String::as_str).collect();
                check_parse(&e, path, &words)
            }
            (Expect::Shows(_), Ok(_)) => Err(format!("accepted, expected an error:\n{text}")),
            (Expect::Shows(fragments), Err(e)) => {
                let shown = e.to_string();
                for w in *fragments {
                    ensure!(shown.contains(w), "`{shown}` should contain `{w}`");
                }
                Ok(())
            }
            (Expect::Caret(_), Ok(_)) => Err(format!("accepted, expected an error:\n{text}")),
            (Expect::Caret(under), Err(e)) => {
                let shown = e.to_string();
                let found = underlined(&shown);
                ensure!(
                    found.as_deref() == Some(*under),
                    "carets under {found:?}, expected under `{under}`:\n{shown}"
                );
                Ok(())
            }
            (Expect::Accepted | Expect::Designs, Err(e)) => Err(format!("refused: {e}\n{text}")),
            (Expect::Accepted, Ok(_)) => Ok(()),
            (Expect::Designs, Ok(scn)) => match Setup::new(&scn) {
                Ok(_) => Ok(()),
                Err(e) => Err(format!("accepted but does not design: {e}\n{text}")),
            },
        }
    }
}

/// Runs a table of [`Case`]s.
fn run(table: &str, cases: &[Case]) {
    drive(table, cases, |c| &c.name, Case::check);
}

/// The base with `edits` must be accepted (for the tests that go on with it).
fn accepted(base: &str, edits: &[Edit<'_>]) -> Scenario {
    let text = edited(base, edits);
    Scenario::from_toml_str(&text).unwrap_or_else(|e| panic!("refused: {e}\n{text}"))
}

/// Panics with the check's message.
fn must(c: Check) {
    if let Err(why) = c {
        panic!("{why}");
    }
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

#[test]
fn the_driver_names_the_failing_case() {
    let cases = [
        refused(
            "holds",
            BASE,
            &[set("plant.order", i(0))],
            "plant.order",
            "0",
            "1..=6",
        ),
        refused(
            "wrong rule fragment",
            BASE,
            &[set("plant.order", i(0))],
            "plant.order",
            "0",
            "no such rule",
        ),
        ok("wrongly accepted", BASE, &[set("plant.order", i(0))]),
    ];
    let failure = std::panic::catch_unwind(|| run("demo", &cases)).unwrap_err();
    let msg = failure
        .downcast_ref::<String>()
        .expect("a formatted panic message");
    assert!(msg.starts_with("demo: 2 of 3 cases failed"), "{msg}");
    assert!(msg.contains("case `wrong rule fragment`: rule of"), "{msg}");
    assert!(msg.contains("case `wrongly accepted`: refused"), "{msg}");
    assert!(!msg.contains("case `holds`"), "{msg}");
}

// ---------------------------------------------------------------------------
// Schema errors (parse stage)
// ---------------------------------------------------------------------------

/// Unknown keys, unknown variants, wrong types, missing keys.
#[test]
#[rustfmt::skip]
fn schema_errors() {
    let mut cases = vec![
        // Unknown keys.
        schema("unknown key at the top level", BASE, &[set("colour", s("red"))], "colour", &["unknown field `colour`"]),
        schema("unknown key in plant", BASE, &[set("plant.mass", f(1.0))], "plant.mass", &["unknown field `mass`"]),
        schema("unknown unit", BASE, &[set("plant.units.x", s("m"))], "plant.units.x", &["unknown field `x`"]),
        schema("unknown key in controller", BASE, &[set("controller.kp", f(1.0))], "controller.kp", &["unknown field `kp`"]),
        schema("unknown key in simulation", BASE, &[set("simulation.dt", f(1e-3))], "simulation.dt", &["unknown field `dt`"]),
        schema("unknown key in sensor", BASE, &[set("sensor.bias", f(0.1))], "sensor.bias", &["unknown field `bias`"]),
        // Internally tagged enums: serde_path_to_error stops at the term; the
        // path is refined to the one key of that name below it.
        schema("unknown key in a regressor term", BASE, &[set("plant.regressor[1].phase", f(0.1))], "plant.regressor[1].phase", &["unknown field `phase` in `plant.regressor[1]`"]),
        schema("unknown key in a regressor term after a valid one", BASE, &[set("plant.regressor[2].x", i(1)), set("plant.regressor[2].w", f(1.0))], "plant.regressor[2].w", &["unknown field `w` in `plant.regressor[2]`"]),
        // A unit variant (`kind = "constant"`) refuses unknown keys too.
        schema("unknown key in a constant regressor term", BASE, &[set("plant.regressor[0].omega", f(3.0))], "plant.regressor[0].omega", &["unknown field `omega` in `plant.regressor[0]`; it has no fields but `kind`"]),
        schema("unknown key in reference", BASE, &[set("reference.colour", s("red"))], "reference.colour", &["unknown field `colour` in [reference]"]),
        schema("unknown key in a reference term", BASE, &[set("reference.terms[1].omega", f(3.0))], "reference.terms[1].omega", &["unknown field `omega` in `reference.terms[1]`"]),
        schema("unknown key in disturbance", BASE, &[set("plant.disturbance.seed", i(3))], "plant.disturbance.seed", &["unknown field `seed` in [plant.disturbance]"]),
        // `kind = "zero"` refuses unknown keys (a typo'd disturbance is not
        // taken for no disturbance at all).
        schema("unknown key in a zero disturbance", BASE, &[set("plant.disturbance", tbl(&[("kind", s("zero")), ("amplitude", f(0.2))]))], "plant.disturbance.amplitude", &["unknown field `amplitude` in [plant.disturbance]"]),
        // A typo of a known key: the known one is suggested.
        schema("typo in controller", BASE, &[set("controller.epsilonn", f(0.1))], "controller.epsilonn", &["unknown field `epsilonn` in [controller]; did you mean `epsilon`?"]),
        schema("typo in plant", BASE, &[set("plant.theta_mni", fs(&[0.0]))], "plant.theta_mni", &["unknown field `theta_mni` in [plant]; did you mean `theta_min`?"]),
        schema("typo in simulation", BASE, &[set("simulation.t_edn", f(1.0))], "simulation.t_edn", &["in [simulation]; did you mean `t_end`?"]),
        schema("typo in a regressor term", BASE, &[set("plant.regressor[1].omgea", f(2.0))], "plant.regressor[1].omgea", &["unknown field `omgea` in `plant.regressor[1]`; did you mean `omega`?"]),
        schema("typo in the pid table", BASE, &[set("controller.pid.omgea", f(2.0))], "controller.pid.omgea", &["in [controller.pid]; did you mean `omega`?"]),
        schema("typo at the top level", BASE, &[set("descripton", s("x"))], "descripton", &["unknown field `descripton` at the top level; did you mean `description`?"]),
        // Far from every known key: the known keys are listed instead.
        schema("unknown key far from any", BASE, &[set("controller.zzzzzz", f(0.1))], "controller.zzzzzz", &["in [controller]; expected one of `law`"]),
        // Unknown kinds and variants.
        schema("unknown regressor kind", BASE, &[set("plant.regressor[1].kind", s("sine"))], "plant.regressor[1].kind", &["unknown variant `sine`", "constant", "product"]),
        schema("missing regressor kind", BASE, &[del("plant.regressor[1].kind")], "plant.regressor[1]", &["kind"]),
        schema("unknown reference kind", BASE, &[set("reference.kind", s("triangle"))], "reference.kind", &["unknown variant `triangle`"]),
        schema("unknown disturbance kind", BASE, &[set("plant.disturbance.kind", s("chirp"))], "plant.disturbance.kind", &["unknown variant `chirp`"]),
        schema("unknown law", BASE, &[set("controller.law", s("pi_d"))], "controller.law", &["unknown variant `pi_d`"]),
        schema("unknown mode", BASE, &[set("simulation.mode", s("discrete"))], "simulation.mode", &["unknown variant `discrete`"]),
        schema("unknown integrator", BASE, &[set("simulation.integrator", s("euler"))], "simulation.integrator", &["unknown variant `euler`"]),
        schema("unknown robust form", BASE, &[set("controller.robust", s("sign"))], "controller.robust", &["unknown variant `sign`"]),
        schema("unknown h_bound", BASE, &[set("controller.h_bound", s("max"))], "controller.h_bound", &["unknown variant `max`"]),
        schema("unknown delta_phi", BASE, &[set("controller.delta_phi", s("zero"))], "controller.delta_phi", &["unknown variant `zero`"]),
        schema("unknown phi_d", BASE, &[set("controller.phi_d", s("cache"))], "controller.phi_d", &["unknown variant `cache`"]),
        // Wrong types.
        schema("k a string", BASE, &[set("controller.k", s("ten"))], "controller.k", &["invalid type", "string", "f64"]),
        schema("order a float", BASE, &[set("plant.order", f(1.5))], "plant.order", &["invalid type", "1.5"]),
        schema("order negative", BASE, &[set("plant.order", i(-1))], "plant.order", &["-1"]),
        schema("theta entry a string", BASE, &[set("plant.theta[1]", s("a"))], "plant.theta[1]", &["invalid type", "f64"]),
        schema("theta a number", BASE, &[set("plant.theta", f(1.0))], "plant.theta", &["invalid type"]),
        schema("regressor a string", BASE, &[set("plant.regressor", s("constant"))], "plant.regressor", &["invalid type"]),
        schema("name an integer", BASE, &[set("name", i(3))], "name", &["invalid type"]),
        schema("t_end a boolean", BASE, &[set("simulation.t_end", Value::Boolean(true))], "simulation.t_end", &["invalid type"]),
        schema("max_steps negative", BASE, &[set("simulation.max_steps", i(-5))], "simulation.max_steps", &["expected u64"]),
        schema("substeps a float", BASE, &[set("simulation.substeps", f(10.0))], "simulation.substeps", &["invalid type"]),
        schema("seed negative", BASE, &[set("sensor.seed", i(-1))], "sensor.seed", &["-1"]),
        schema("gamma entry a boolean", BASE, &[set("controller.gamma[0]", Value::Boolean(false))], "controller.gamma[0]", &["invalid type"]),
        schema("theta_hat0 a number", BASE, &[set("controller.theta_hat0", f(0.0))], "controller.theta_hat0", &["invalid type"]),
        schema("sensor an integer", BASE, &[set("sensor", i(1))], "sensor", &["invalid type"]),
        schema("delta a string", BASE, &[set("plant.delta", s("0.1"))], "plant.delta", &["invalid type"]),
        // Inside internally tagged enums (regressor terms, the reference, the
        // disturbance) the path stops at the enclosing element: the message
        // must name the field (and the term).
        shows("wrong type inside a regressor term", &[set("plant.regressor[1].omega", s("x"))], &["plant.regressor[1]", "omega"]),
        shows("wrong type inside a reference term", &[set("reference.terms[1].amplitude", s("big"))], &["reference", "amplitude", "terms[1]"]),
        shows("wrong type inside the disturbance", &[set("plant.disturbance.amplitude", s("small"))], &["plant.disturbance", "amplitude"]),
        // A study file is not a scenario: say which command reads it.
        shows("a study file", &[del("plant"), del("reference"), del("controller"), del("simulation"), del("sensor"), set("base", s("first_order.toml"))], &["this is a study file", "use `dcarc compare` (or `dcarc sweep`)"]),
        // The caret is under the offending element, not the array or table.
        caret("caret under a wrong type in a term", &[set("plant.regressor[1].omega", s("x"))], "\"x\""),
        caret("caret under a wrong array element", &[set("plant.theta[2]", s("a"))], "\"a\""),
        caret("caret under an unknown key", &[set("controller.epsilonn", f(0.1))], "epsilonn"),
        caret("caret under an unknown key in a term", &[set("plant.regressor[2].w", f(1.0))], "w"),
    ];
    // Missing required keys: (removed path, the parent named, the key).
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
        ("plant.disturbance.frequency_hz", "plant.disturbance", "frequency_hz"),
        ("reference.terms[0].amplitude", "reference", "amplitude"),
    ] {
        cases.push(schema(&format!("missing {p}"), BASE, &[del(p)], parent, &["missing field", &format!("`{key}`")]));
    }
    run("schema", &cases);
}

/// `k`, `epsilon` and `gamma` are required for the ARC family: either as a
/// schema error or as a validation error naming the field.
#[test]
fn missing_controller_gains() {
    for key in ["k", "epsilon", "gamma"] {
        let path = format!("controller.{key}");
        let e = Scenario::from_toml_str(&edited(BASE, &[del(&path)])).unwrap_err();
        must(match &e {
            ScenarioError::Parse { .. } => {
                check_parse(&e, "controller", &["missing field", &format!("`{key}`")])
            }
            _ => check_field(&e, &path, "(missing)", "required"),
        });
    }
}

fn parse_error_text(text: &str, path: &str, words: &[&str]) {
    match Scenario::from_toml_str(text) {
        Ok(_) => panic!("accepted, expected a parse error at `{path}`:\n{text}"),
        Err(e) => must(check_parse(&e, path, words)),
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
    assert_ne!(dup, BASE, "the fixture has the line `x0 = [0.3]`");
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
    let text = edited(BASE, &[set("controller.epsilon", f(-0.25))]);
    let e = Scenario::from_toml_str(&text).unwrap_err();
    let line = text
        .lines()
        .position(|l| l.starts_with("epsilon = "))
        .unwrap()
        + 1;
    let pad = " ".repeat(line.to_string().len());
    assert_eq!(
        e.to_string(),
        format!(
            "invalid scenario: controller.epsilon = -0.25: must be finite and > 0\n\
             at line {line}, column 11\n{pad} |\n{line} | epsilon = -0.25\n{pad} |           ^^^^^"
        )
    );
    let ScenarioError::Field(fe) = &e else {
        panic!("{e:?}")
    };
    // Without the text (validation of a parsed scenario) there is no snippet.
    let parsed: Scenario = toml::from_str(&text).unwrap();
    let plain = parsed.validate().unwrap_err();
    assert_eq!(
        plain,
        FieldError::new("controller.epsilon", -0.25, "must be finite and > 0")
    );
    assert_eq!(
        (&fe.path, &fe.value, &fe.rule),
        (&plain.path, &plain.value, &plain.rule)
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
// siso/resolve/plant.rs: plant
// ---------------------------------------------------------------------------

#[test]
#[rustfmt::skip]
fn plant_rules() {
    let mut cases = vec![
        refused("order 0", BASE, &[set("plant.order", i(0))], "plant.order", "0", "1..=6"),
        refused("order 7", BASE, &[set("plant.order", i(7))], "plant.order", "7", "1..=6"),
        refused("order i64::MAX", BASE, &[set("plant.order", i(i64::MAX))], "plant.order", "9223372036854775807", "1..=6"),
        refused("empty regressor", BASE, &[set("plant.regressor", Value::Array(vec![]))], "plant.regressor", "[]", "at least one"),
        refused("theta too short", BASE, &[set("plant.theta", fs(&[0.5, 1.0, -0.8]))], "plant.theta", "length 3", "4 entries"),
        refused("theta too long", BASE, &[set("plant.theta", fs(&[0.5, 1.0, -0.8, -0.3, 0.0]))], "plant.theta", "length 5", "4 entries"),
        refused("theta_min length", BASE, &[set("plant.theta_min", fs(&[-1.0]))], "plant.theta_min", "length 1", "4 entries"),
        refused("theta_max length", BASE, &[set("plant.theta_max", fs(&[]))], "plant.theta_max", "length 0", "4 entries"),
        refused("theta NaN", BASE, &[set("plant.theta[1]", f(f64::NAN))], "plant.theta[1]", "NaN", "finite"),
        refused("theta inf", BASE, &[set("plant.theta[3]", f(f64::INFINITY))], "plant.theta[3]", "inf", "finite"),
        refused("theta_min -inf", BASE, &[set("plant.theta_min[2]", f(f64::NEG_INFINITY))], "plant.theta_min[2]", "-inf", "finite"),
        refused("theta_min NaN", BASE, &[set("plant.theta_min[0]", f(f64::NAN))], "plant.theta_min[0]", "NaN", "finite"),
        refused("theta_max inf", BASE, &[set("plant.theta_max[0]", f(f64::INFINITY))], "plant.theta_max[0]", "inf", "finite"),
        refused("theta_min equal to theta_max", BASE, &[set("plant.theta_min[1]", f(2.0))], "plant.theta_min[1]", "2", "< plant.theta_max[1]"),
        refused("theta_min above theta_max", BASE, &[set("plant.theta_min[3]", f(0.75)), set("plant.theta[3]", f(0.6))], "plant.theta_min[3]", "0.75", "< plant.theta_max[3]"),
        refused("theta above the box", BASE, &[set("plant.theta[1]", f(7.5))], "plant.theta[1]", "7.5", "strictly inside"),
        refused("theta below the box", BASE, &[set("plant.theta[0]", f(-1.25))], "plant.theta[0]", "-1.25", "strictly inside"),
        refused("theta on the upper bound", BASE, &[set("plant.theta[1]", f(2.0))], "plant.theta[1]", "2", "strictly inside"),
        refused("theta on the lower bound", BASE, &[set("plant.theta[2]", f(-2.0))], "plant.theta[2]", "-2", "strictly inside"),
        refused("x0 too long", BASE, &[set("plant.x0", fs(&[0.3, 0.0]))], "plant.x0", "length 2", "1 entries"),
        refused("x0 empty", BASE, &[set("plant.x0", fs(&[]))], "plant.x0", "length 0", "one per state"),
        refused("x0 NaN", BASE, &[set("plant.x0[0]", f(f64::NAN))], "plant.x0[0]", "NaN", "finite"),
        refused("delta negative", BASE, &[set("plant.delta", f(-0.5))], "plant.delta", "-0.5", ">= 0"),
        refused("delta inf", BASE, &[set("plant.delta", f(f64::INFINITY))], "plant.delta", "inf", "finite"),
        ok("delta 0", BASE, &[set("plant.delta", f(0.0))]),
        ok("units", BASE, &[set("plant.units.y", s("m")), set("plant.units.u", s("N·m")), set("plant.units.time", s("s"))]),
        refused("empty unit", BASE, &[set("plant.units.y", s(" "))], "plant.units.y", "\" \"", "1 to 16 printable"),
        refused("long unit", BASE, &[set("plant.units.u", s("abcdefghijklmnopq"))], "plant.units.u", "abcdefghijklmnopq", "1 to 16 printable"),
        refused("control character in a unit", BASE, &[set("plant.units.time", s("s\n"))], "plant.units.time", "\"s\\n\"", "printable"),
    ];
    // A plant of order n needs n initial states (the base has one).
    for n in 2..=6 {
        cases.push(refused(&format!("order {n} with one initial state"), BASE, &[set("plant.order", i(n))], "plant.x0", "length 1", &format!("{n} entries")));
    }
    run("plant", &cases);
}

// ---------------------------------------------------------------------------
// siso/regressor.rs: TermSpec::validate
// ---------------------------------------------------------------------------

#[test]
#[rustfmt::skip]
fn regressor_rules() {
    let term = tbl;
    let mut cases = vec![
        refused("state index above the order", BASE, &[set("plant.regressor[1].x", i(2))], "plant.regressor[1].x", "2", "1..=1"),
        refused("state index 9", BASE, &[set("plant.regressor[3]", term(&[("kind", s("signed_square")), ("x", i(9))]))], "plant.regressor[3].x", "9", "state index"),
        refused("power exponent 17", BASE, &[set("plant.regressor[3]", term(&[("kind", s("power")), ("k", i(17))]))], "plant.regressor[3].k", "17", "0..=16"),
        ok("power exponent 16", BASE, &[set("plant.regressor[3]", term(&[("kind", s("power")), ("k", i(16))]))]),
        ok("power exponent 0", BASE, &[set("plant.regressor[3]", term(&[("kind", s("power")), ("k", i(0))]))]),
        refused("sin omega 0", BASE, &[set("plant.regressor[1].omega", f(0.0))], "plant.regressor[1].omega", "0", "non-zero"),
        refused("sin omega NaN", BASE, &[set("plant.regressor[1].omega", f(f64::NAN))], "plant.regressor[1].omega", "NaN", "finite"),
        refused("sin omega inf", BASE, &[set("plant.regressor[1].omega", f(f64::INFINITY))], "plant.regressor[1].omega", "inf", "finite"),
        ok("sin omega negative", BASE, &[set("plant.regressor[1].omega", f(-3.0))]),
        refused("cos omega -0", BASE, &[set("plant.regressor[3]", term(&[("kind", s("cos")), ("omega", f(-0.0))]))], "plant.regressor[3].omega", "0", "non-zero"),
        refused("tanh c 0", BASE, &[set("plant.regressor[2].c", f(0.0))], "plant.regressor[2].c", "0", "> 0"),
        refused("tanh c negative", BASE, &[set("plant.regressor[2].c", f(-0.05))], "plant.regressor[2].c", "-0.05", "> 0"),
        refused("tanh c inf", BASE, &[set("plant.regressor[2].c", f(f64::INFINITY))], "plant.regressor[2].c", "inf", "finite"),
        refused("product without factors", BASE, &[set("plant.regressor[3]", term(&[("kind", s("product")), ("factors", Value::Array(vec![]))]))], "plant.regressor[3].factors", "[]", "at least one factor"),
        refused("product factor validated", BASE, &[set("plant.regressor[3]", term(&[("factors", Value::Array(vec![term(&[("kind", s("constant"))]), term(&[("kind", s("tanh")), ("c", f(-1.5))])])), ("kind", s("product"))]))], "plant.regressor[3].factors[1].c", "-1.5", "> 0"),
        refused("nested product factor validated", BASE, &[set("plant.regressor[3]", term(&[("kind", s("product")), ("factors", Value::Array(vec![term(&[("kind", s("product")), ("factors", Value::Array(vec![term(&[("kind", s("sin")), ("x", i(3)), ("omega", f(1.0))])]))])]))]))], "plant.regressor[3].factors[0].factors[0].x", "3", "state index"),
    ];
    // State index 0, for every kind that takes one.
    for t in [
        term(&[("kind", s("power")), ("x", i(0)), ("k", i(2))]),
        term(&[("kind", s("signed_square")), ("x", i(0))]),
        term(&[("kind", s("sin")), ("x", i(0)), ("omega", f(1.0))]),
        term(&[("kind", s("cos")), ("x", i(0)), ("omega", f(1.0))]),
        term(&[("kind", s("tanh")), ("x", i(0)), ("c", f(1.0))]),
    ] {
        let name = format!("{} state index 0", t["kind"].as_str().unwrap());
        cases.push(refused(&name, BASE, &[set("plant.regressor[3]", t)], "plant.regressor[3].x", "0", "state index"));
    }
    run("regressor", &cases);
}

// ---------------------------------------------------------------------------
// noise.rs: DisturbanceSpec::validate, GaussianNoise::try_new
// ---------------------------------------------------------------------------

fn disturbance(entries: &[(&str, Value)]) -> Edit<'static> {
    ("plant.disturbance", Some(tbl(entries)))
}

fn state_dependent(amplitude: f64, gain: f64, frequency_hz: f64) -> Edit<'static> {
    disturbance(&[
        ("kind", s("state_dependent")),
        ("amplitude", f(amplitude)),
        ("gain", f(gain)),
        ("frequency_hz", f(frequency_hz)),
    ])
}

#[test]
#[rustfmt::skip]
fn disturbance_rules() {
    run("disturbance", &[
        refused("constant value NaN", BASE, &[disturbance(&[("kind", s("constant")), ("value", f(f64::NAN))])], "plant.disturbance.value", "NaN", "finite"),
        ok("constant value negative", BASE, &[disturbance(&[("kind", s("constant")), ("value", f(-0.3))])]),
        refused("sinusoid amplitude negative", BASE, &[set("plant.disturbance.amplitude", f(-0.2))], "plant.disturbance.amplitude", "-0.2", ">= 0"),
        refused("sinusoid amplitude inf", BASE, &[set("plant.disturbance.amplitude", f(f64::INFINITY))], "plant.disturbance.amplitude", "inf", "finite"),
        refused("sinusoid frequency negative", BASE, &[set("plant.disturbance.frequency_hz", f(-2.0))], "plant.disturbance.frequency_hz", "-2", ">= 0"),
        ok("sinusoid frequency 0", BASE, &[set("plant.disturbance.frequency_hz", f(0.0))]),
        refused("sinusoid phase NaN", BASE, &[set("plant.disturbance.phase_rad", f(f64::NAN))], "plant.disturbance.phase_rad", "NaN", "finite"),
        refused("random_smooth amplitude negative", BASE_SAMPLED, &[set("plant.disturbance.amplitude", f(-1.5))], "plant.disturbance.amplitude", "-1.5", ">= 0"),
        refused("random_smooth knot_period 0", BASE_SAMPLED, &[set("plant.disturbance.knot_period", f(0.0))], "plant.disturbance.knot_period", "0", "> 0"),
        refused("random_smooth knot_period negative", BASE_SAMPLED, &[set("plant.disturbance.knot_period", f(-0.1))], "plant.disturbance.knot_period", "-0.1", "> 0"),
        refused("random_smooth knot_period inf", BASE_SAMPLED, &[set("plant.disturbance.knot_period", f(f64::INFINITY))], "plant.disturbance.knot_period", "inf", "finite"),
        refused("state_dependent amplitude negative", BASE, &[state_dependent(-0.5, 1.0, 1.0)], "plant.disturbance.amplitude", "-0.5", ">= 0"),
        refused("state_dependent gain -inf", BASE, &[state_dependent(0.5, f64::NEG_INFINITY, 1.0)], "plant.disturbance.gain", "-inf", "finite"),
        ok("state_dependent gain negative", BASE, &[state_dependent(0.5, -3.0, 1.0)]),
        refused("state_dependent frequency negative", BASE, &[state_dependent(0.5, 1.0, -1.25)], "plant.disturbance.frequency_hz", "-1.25", ">= 0"),
    ]);
}

#[test]
fn gaussian_noise_std() {
    let e = GaussianNoise::try_new(-0.5, 1, "sensor.noise_std[0]").unwrap_err();
    assert_eq!(
        e.to_string(),
        "sensor.noise_std[0] = -0.5: must be finite and >= 0"
    );
    let e = GaussianNoise::try_new(f64::NAN, 1, "s").unwrap_err();
    assert_eq!((e.path.as_str(), e.value.as_str()), ("s", "NaN"));
    assert!(GaussianNoise::try_new(0.0, 1, "s").is_ok());
}

// ---------------------------------------------------------------------------
// reference/spec.rs: ReferenceSpec::validate
// ---------------------------------------------------------------------------

fn reference(entries: &[(&str, Value)]) -> Edit<'static> {
    ("reference", Some(tbl(entries)))
}

/// A valid point-to-point reference with the entries of `over` replaced.
fn p2p(over: &[(&str, Value)]) -> Edit<'static> {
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

/// A valid filtered square wave with the entries of `over` replaced.
fn fsq(over: &[(&str, Value)]) -> Edit<'static> {
    let mut e: Vec<(&str, Value)> = vec![
        ("kind", s("filtered_square")),
        ("offset", f(0.1)),
        ("amplitude", f(1.0)),
        ("period", f(0.1)),
        ("omega", f(30.0)),
        ("order", i(3)),
    ];
    for (k, v) in over {
        let slot = e.iter_mut().find(|(kk, _)| kk == k);
        slot.expect("a key of the filtered square").1 = v.clone();
    }
    reference(&e)
}

#[test]
#[rustfmt::skip]
fn reference_rules() {
    run("reference", &[
        designs("constant designs", BASE, &[reference(&[("kind", s("constant")), ("value", f(0.5))])]),
        designs("point_to_point designs", BASE, &[p2p(&[])]),
        designs("filtered_square designs", BASE, &[fsq(&[])]),
        refused("constant value inf", BASE, &[reference(&[("kind", s("constant")), ("value", f(f64::INFINITY))])], "reference.value", "inf", "finite"),
        refused("sinusoids offset NaN", BASE, &[set("reference.offset", f(f64::NAN))], "reference.offset", "NaN", "finite"),
        refused("sinusoids without terms", BASE, &[set("reference.terms", Value::Array(vec![]))], "reference.terms", "[]", "at least one term"),
        refused("term amplitude -inf", BASE, &[set("reference.terms[1].amplitude", f(f64::NEG_INFINITY))], "reference.terms[1].amplitude", "-inf", "finite"),
        refused("term frequency negative", BASE, &[set("reference.terms[0].frequency_hz", f(-0.25))], "reference.terms[0].frequency_hz", "-0.25", ">= 0"),
        refused("term frequency NaN", BASE, &[set("reference.terms[0].frequency_hz", f(f64::NAN))], "reference.terms[0].frequency_hz", "NaN", "finite"),
        refused("term phase inf", BASE, &[set("reference.terms[1].phase_rad", f(f64::INFINITY))], "reference.terms[1].phase_rad", "inf", "finite"),
        refused("p2p y0 NaN", BASE, &[p2p(&[("y0", f(f64::NAN))])], "reference.y0", "NaN", "finite"),
        refused("p2p y1 inf", BASE, &[p2p(&[("y1", f(f64::INFINITY))])], "reference.y1", "inf", "finite"),
        refused("p2p t0 -inf", BASE, &[p2p(&[("t0", f(f64::NEG_INFINITY))])], "reference.t0", "-inf", "finite"),
        refused("p2p duration 0", BASE, &[p2p(&[("duration", f(0.0))])], "reference.duration", "0", "> 0"),
        refused("p2p duration negative", BASE, &[p2p(&[("duration", f(-1.5))])], "reference.duration", "-1.5", "> 0"),
        refused("p2p duration inf", BASE, &[p2p(&[("duration", f(f64::INFINITY))])], "reference.duration", "inf", "finite"),
        refused("p2p smoothness 33", BASE, &[p2p(&[("smoothness", i(33))])], "reference.smoothness", "33", "<= 32"),
        ok("p2p smoothness 32", BASE, &[p2p(&[("smoothness", i(32))])]),
        ok("p2p smoothness 0", BASE, &[p2p(&[("smoothness", i(0))])]),
        refused("p2p return_after negative", BASE, &[p2p(&[("return_after", f(-0.5))])], "reference.return_after", "-0.5", ">= 0"),
        refused("p2p return_after NaN", BASE, &[p2p(&[("return_after", f(f64::NAN))])], "reference.return_after", "NaN", "finite"),
        ok("p2p return_after 0", BASE, &[p2p(&[("return_after", f(0.0))])]),
        refused("square offset NaN", BASE, &[fsq(&[("offset", f(f64::NAN))])], "reference.offset", "NaN", "finite"),
        refused("square amplitude inf", BASE, &[fsq(&[("amplitude", f(f64::INFINITY))])], "reference.amplitude", "inf", "finite"),
        refused("square period 0", BASE, &[fsq(&[("period", f(0.0))])], "reference.period", "0", "> 0"),
        refused("square period negative", BASE, &[fsq(&[("period", f(-2.5))])], "reference.period", "-2.5", "> 0"),
        // Regression: one evaluation of the filtered square summed every past
        // switching whose transient was not yet below 1e-300, i.e. O(t / period)
        // work per call; this period (4e8 switchings in the run) was accepted
        // and one evaluation took seconds (a smaller one overflowed or hung).
        refused("square period far below 1/omega", BASE, &[fsq(&[("period", f(1e-9)), ("omega", f(1.0)), ("order", i(8))])], "reference.period", "0.000000001", "period · omega >= 1"),
        refused("square omega 0", BASE, &[fsq(&[("omega", f(0.0))])], "reference.omega", "0", "> 0"),
        refused("square omega negative", BASE, &[fsq(&[("omega", f(-2.0))])], "reference.omega", "-2", "> 0"),
        refused("square omega NaN", BASE, &[fsq(&[("omega", f(f64::NAN))])], "reference.omega", "NaN", "finite"),
        refused("square order 0", BASE, &[fsq(&[("order", i(0))])], "reference.order", "0", "[1, 64]"),
        refused("square order 65", BASE, &[fsq(&[("order", i(65))])], "reference.order", "65", "[1, 64]"),
        ok("square order 64", BASE, &[fsq(&[("order", i(64))])]),
    ]);
}

// ---------------------------------------------------------------------------
// siso/resolve/controller.rs: controller
// ---------------------------------------------------------------------------

#[test]
#[rustfmt::skip]
fn controller_rules() {
    run("controller", &[
        // Keys only some laws read (one table, LAW_KEYS in siso/resolve/controller.rs).
        refused("pid given k", BASE, &[set("controller.law", s("pid")), set("controller.pid", tbl(&[("omega", f(5.0))]))], "controller.k", "(given)", "not used by law = \"pid\": remove it"),
        refused("pid given gamma", BASE, &[set("controller.law", s("pid")), set("controller.pid", tbl(&[("omega", f(5.0))])), del("controller.k"), del("controller.epsilon")], "controller.gamma", "(given)", "not used by law = \"pid\": remove it"),
        refused("dcarc given a pid table", BASE, &[set("controller.pid", tbl(&[("omega", f(5.0))]))], "controller.pid", "(given)", "not used by law = \"dcarc\" (only by \"pid\"): remove it"),
        refused("dcarc given epsilon_u", BASE, &[set("controller.epsilon_u", f(0.1))], "controller.epsilon_u", "(given)", "not used by law = \"dcarc\" (only by \"dcarc_backstepping\"): remove it"),
        refused("arc given partials", BASE, &[set("controller.law", s("arc")), set("controller.partials", s("autodiff"))], "controller.partials", "(given)", "not used by law = \"arc\" (only by \"dcarc_backstepping\"): remove it"),
        refused("k 0", BASE, &[set("controller.k", f(0.0))], "controller.k", "0", "> 0"),
        refused("k negative", BASE, &[set("controller.k", f(-10.0))], "controller.k", "-10", "> 0"),
        refused("k NaN", BASE, &[set("controller.k", f(f64::NAN))], "controller.k", "NaN", "finite"),
        refused("epsilon 0", BASE, &[set("controller.epsilon", f(0.0))], "controller.epsilon", "0", "> 0"),
        refused("epsilon negative", BASE, &[set("controller.epsilon", f(-0.005))], "controller.epsilon", "-0.005", "> 0"),
        refused("epsilon inf", BASE, &[set("controller.epsilon", f(f64::INFINITY))], "controller.epsilon", "inf", "finite"),
        refused("k_s1 0", BASE, &[set("controller.k_s1", f(0.0))], "controller.k_s1", "0", "> 0"),
        refused("k_s1 negative", BASE, &[set("controller.k_s1", f(-1.5))], "controller.k_s1", "-1.5", "> 0"),
        refused("k_s1 inf", BASE, &[set("controller.k_s1", f(f64::INFINITY))], "controller.k_s1", "inf", "finite"),
        designs("k_s1 at the design minimum", BASE, &[set("controller.k_s1", f(10.0))]),
        refused("gamma too short", BASE, &[set("controller.gamma", fs(&[20.0, 20.0]))], "controller.gamma", "length 2", "4 entries"),
        refused("gamma empty", BASE, &[set("controller.gamma", fs(&[]))], "controller.gamma", "length 0", "one per parameter"),
        refused("gamma negative", BASE, &[set("controller.gamma[2]", f(-20.0))], "controller.gamma[2]", "-20", ">= 0"),
        refused("gamma inf", BASE, &[set("controller.gamma[0]", f(f64::INFINITY))], "controller.gamma[0]", "inf", "finite"),
        ok("gamma 0", BASE, &[set("controller.gamma[0]", f(0.0))]),
        refused("h_given missing", BASE, &[set("controller.h_bound", s("given"))], "controller.h_given", "(missing)", "required when h_bound"),
        refused("h_given negative", BASE, &[set("controller.h_bound", s("given")), set("controller.h_given", f(-3.5))], "controller.h_given", "-3.5", ">= 0"),
        ok("h_given with h_bound given", BASE, &[set("controller.h_bound", s("given")), set("controller.h_given", f(3.5))]),
        refused("h_given without h_bound", BASE, &[set("controller.h_given", f(3.5))], "controller.h_given", "3.5", "only allowed with h_bound"),
        refused("h_given with h_bound norm", BASE, &[set("controller.h_bound", s("norm")), set("controller.h_given", f(3.5))], "controller.h_given", "3.5", "only allowed"),
        refused("delta_phi_value missing", BASE, &[set("controller.delta_phi", s("constant"))], "controller.delta_phi_value", "(missing)", "required when delta_phi"),
        refused("theta_hat0 length", BASE, &[set("controller.theta_hat0", fs(&[0.0]))], "controller.theta_hat0", "length 1", "4 entries"),
        refused("theta_hat0 NaN", BASE, &[set("controller.theta_hat0", fs(&[0.0, 1.0, f64::NAN, 0.0]))], "controller.theta_hat0[2]", "NaN", "finite"),
        refused("theta_hat0 above the box", BASE, &[set("controller.theta_hat0", fs(&[0.0, 2.5, -1.0, 0.0]))], "controller.theta_hat0[1]", "2.5", "[theta_min, theta_max]"),
        refused("theta_hat0 below the box", BASE, &[set("controller.theta_hat0", fs(&[0.0, 1.0, -1.0, -1.125]))], "controller.theta_hat0[3]", "-1.125", "must lie in"),
        designs("theta_hat0 on the boundary", BASE, &[set("controller.theta_hat0", fs(&[-1.0, 2.0, 0.0, 0.5]))]),
        refused("u_limits one entry", BASE, &[set("controller.u_limits", fs(&[1.0]))], "controller.u_limits", "", "2 entries"),
        refused("u_limits three entries", BASE, &[set("controller.u_limits", fs(&[1.0, 2.0, 3.0]))], "controller.u_limits", "", "2 entries"),
        refused("u_min NaN", BASE, &[set("controller.u_limits", fs(&[f64::NAN, 1.0]))], "controller.u_limits[0]", "NaN", "finite"),
        refused("u_max inf", BASE, &[set("controller.u_limits", fs(&[-1.0, f64::INFINITY]))], "controller.u_limits[1]", "inf", "finite"),
        refused("u_min above u_max", BASE, &[set("controller.u_limits", fs(&[2.5, -2.5]))], "controller.u_limits", "[2.5, -2.5]", "u_min < u_max"),
        refused("u_min equal to u_max", BASE, &[set("controller.u_limits", fs(&[1.5, 1.5]))], "controller.u_limits", "[1.5, 1.5]", "u_min < u_max"),
    ]);
}

/// Below the design minimum `k_s1 >= k` of (12) the design refuses; the
/// error names the field and the value.
#[test]
fn controller_k_s1_below_design_minimum() {
    let scn = accepted(BASE, &[set("controller.k_s1", f(5.5))]);
    let e = Setup::new(&scn).unwrap_err();
    let shown = e.to_string();
    assert!(
        shown.contains("k_s1") && shown.contains("5.5") && shown.contains("(12)"),
        "{shown}"
    );
    must(check_field(&e, "controller.k_s1", "5.5", "k_s1 >= k"));
}

#[test]
fn controller_k_s1_below_k_does_not_design_for_arc() {
    let scn = accepted(
        BASE,
        &[
            set("controller.k_s1", f(9.0)),
            set("controller.law", s("arc")),
        ],
    );
    assert!(Setup::new(&scn).is_err());
}

/// `delta_phi_value` is a number (one state) or, in versions with n-th order
/// plants, one entry per state; both forms are tried.
fn delta_phi_value_edits(v: f64) -> [Vec<Edit<'static>>; 2] {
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

fn first_schema_valid(variants: &[Vec<Edit<'static>>]) -> ScenarioError {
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
        must(check_field(&e, path, shown, word));
    }
}

#[test]
fn controller_delta_phi_value_extra() {
    let variants = delta_phi_value_edits(0.75).map(|mut v| {
        v.remove(0);
        v
    });
    let e = first_schema_valid(&variants);
    must(check_field(
        &e,
        "controller.delta_phi_value",
        "0.75",
        "only allowed with delta_phi",
    ));
}

// ---------------------------------------------------------------------------
// scenario/simulation.rs: simulation and sensor
// ---------------------------------------------------------------------------

#[test]
#[rustfmt::skip]
fn simulation_rules() {
    run("simulation", &[
        refused("t_end 0", BASE, &[set("simulation.t_end", f(0.0))], "simulation.t_end", "0", "> 0"),
        refused("t_end negative", BASE, &[set("simulation.t_end", f(-1.5))], "simulation.t_end", "-1.5", "> 0"),
        refused("t_end inf", BASE, &[set("simulation.t_end", f(f64::INFINITY))], "simulation.t_end", "inf", "finite"),
        refused("rk4 step negative", BASE, &[set("simulation.integrator", s("rk4")), set("simulation.step", f(-1e-3))], "simulation.step", "-0.001", "> 0"),
        refused("step 0", BASE, &[set("simulation.step", f(0.0))], "simulation.step", "0", "> 0"),
        refused("rk4 step above t_end", BASE, &[set("simulation.integrator", s("rk4")), set("simulation.step", f(0.5))], "simulation.step", "0.5", "<= t_end"),
        refused("rtol 0", BASE, &[set("simulation.rtol", f(0.0))], "simulation.rtol", "0", "> 0"),
        refused("rtol NaN", BASE, &[set("simulation.rtol", f(f64::NAN))], "simulation.rtol", "NaN", "finite"),
        refused("atol negative", BASE, &[set("simulation.atol", f(-1e-10))], "simulation.atol", "-0.0000000001", "> 0"),
        refused("output_interval 0", BASE, &[set("simulation.output_interval", f(0.0))], "simulation.output_interval", "0", "> 0"),
        refused("final_window negative", BASE, &[set("simulation.final_window", f(-0.1))], "simulation.final_window", "-0.1", "> 0"),
        refused("final_window above t_end", BASE, &[set("simulation.final_window", f(0.25))], "simulation.final_window", "0.25", "<= t_end"),
        ok("final_window equal to t_end", BASE, &[set("simulation.final_window", f(0.2))]),
        refused("divergence_bound 0", BASE, &[set("simulation.divergence_bound", f(0.0))], "simulation.divergence_bound", "0", "> 0"),
        refused("divergence_bound inf", BASE, &[set("simulation.divergence_bound", f(f64::INFINITY))], "simulation.divergence_bound", "inf", "finite"),
        refused("sampled without sample_period", BASE_SAMPLED, &[del("simulation.sample_period")], "simulation.sample_period", "(missing)", "required in sampled"),
        refused("continuous base switched to sampled", BASE, &[set("simulation.mode", s("sampled"))], "simulation.sample_period", "(missing)", "required in sampled mode"),
        refused("sample_period 0", BASE_SAMPLED, &[set("simulation.sample_period", f(0.0))], "simulation.sample_period", "0", "> 0"),
        refused("sample_period negative", BASE_SAMPLED, &[set("simulation.sample_period", f(-0.001))], "simulation.sample_period", "-0.001", "> 0"),
        refused("sample_period NaN", BASE_SAMPLED, &[set("simulation.sample_period", f(f64::NAN))], "simulation.sample_period", "NaN", "finite"),
        refused("sample_period above t_end", BASE_SAMPLED, &[set("simulation.sample_period", f(0.25))], "simulation.sample_period", "0.25", "<= t_end"),
        refused("substeps 0", BASE_SAMPLED, &[set("simulation.substeps", i(0))], "simulation.substeps", "0", "1..=10000"),
        refused("substeps 10001", BASE_SAMPLED, &[set("simulation.substeps", i(10_001))], "simulation.substeps", "10001", "1..=10000"),
        ok("substeps 10000", BASE_SAMPLED, &[set("simulation.substeps", i(10_000))]),
        refused("more than 1e10 samples", BASE_SAMPLED, &[set("simulation.sample_period", f(1e-12))], "simulation.sample_period", "0.000000000001", "<= 1e10"),
        refused("sample_period in continuous mode", BASE, &[set("simulation.sample_period", f(0.001))], "simulation.sample_period", "0.001", "only allowed in sampled"),
        refused("sampled base switched to continuous", BASE_SAMPLED, &[set("simulation.mode", s("continuous")), set("controller.phi_d", s("online")), del("sensor.noise_std"), del("sensor.quantum")], "simulation.sample_period", "0.001", "sampled mode"),
        refused("phi_d table in continuous mode", BASE, &[set("controller.phi_d", s("table"))], "controller.phi_d", "table", "only allowed in sampled"),
        ok("phi_d online in continuous mode", BASE, &[set("controller.phi_d", s("online"))]),
    ]);
}

/// The work of a run is bounded (docs/theory.md §6, "Bounded work"): the
/// step budget `simulation.max_steps` (default 2e7) and the floor `h_min`,
/// and the refusals of work that is predictably beyond the budget.
#[test]
#[rustfmt::skip]
fn budget_rules() {
    let sin = |w: f64| tbl(&[("kind", s("sin")), ("omega", f(w))]);
    run("budget", &[
        refused("max_steps 0", BASE, &[set("simulation.max_steps", i(0))], "simulation.max_steps", "0", ">= 1"),
        ok("max_steps 1 resolves", BASE, &[set("simulation.max_steps", i(1))]),
        refused("h_min 0", BASE, &[set("simulation.h_min", f(0.0))], "simulation.h_min", "0", "> 0"),
        refused("h_min NaN", BASE, &[set("simulation.h_min", f(f64::NAN))], "simulation.h_min", "NaN", "finite"),
        refused("h_min at t_end", BASE, &[set("simulation.h_min", f(0.2))], "simulation.h_min", "0.2", "< t_end"),
        ok("h_min 1e-9", BASE, &[set("simulation.h_min", f(1e-9))]),
        refused("h_min in sampled mode", BASE_SAMPLED, &[set("simulation.h_min", f(1e-9))], "simulation.h_min", "(given)", "not used in sampled mode"),
        refused("h_min with rk4", BASE, &[set("simulation.integrator", s("rk4")), set("simulation.h_min", f(1e-9))], "simulation.h_min", "0.000000001", "not used by integrator = \"rk4\""),
        // Sampled: 200 samples × 10 substeps = 2000 RK4 steps.
        ok("sampled at the budget", BASE_SAMPLED, &[set("simulation.max_steps", i(2000))]),
        refused("sampled beyond the budget", BASE_SAMPLED, &[set("simulation.max_steps", i(1999))], "simulation.sample_period", "0.001", "2.000e3 integrator steps, more than the run's budget simulation.max_steps = 1999"),
        refused("sampled beyond the default budget", BASE_SAMPLED, &[set("simulation.t_end", f(1e4)), set("controller.phi_d", s("online"))], "simulation.sample_period", "0.001", "simulation.max_steps = 20000000: use a longer sample_period, fewer substeps or a shorter t_end, or raise"),
        ok("sampled default budget raised", BASE_SAMPLED, &[set("simulation.t_end", f(1e4)), set("controller.phi_d", s("online")), set("simulation.max_steps", i(100_000_000))]),
        // Continuous RK4: 20 intervals of 0.01 s, 100 steps of 1e-4 each (+1 interval of margin).
        refused("rk4 beyond the budget", BASE, &[set("simulation.integrator", s("rk4")), set("simulation.step", f(1e-4)), set("simulation.max_steps", i(2000))], "simulation.step", "0.0001", "more than the run's budget simulation.max_steps = 2000"),
        ok("rk4 within the budget", BASE, &[set("simulation.integrator", s("rk4")), set("simulation.step", f(1e-4)), set("simulation.max_steps", i(2100))]),
        refused("rk4 beyond the default budget", BASE, &[set("simulation.integrator", s("rk4")), set("simulation.step", f(1e-9))], "simulation.step", "0.000000001", "simulation.max_steps = 20000000: use a longer step"),
        refused("5e7 rows", BASE, &[set("simulation.output_interval", f(1e-9))], "simulation.output_interval", "0.000000001", "logged rows; at most 5e7"),
        // Continuous Dormand–Prince: ≥ 20 steps per period of every frequency.
        refused("disturbance frequency beyond the budget", BASE, &[set("plant.disturbance.frequency_hz", f(1e9))], "plant.disturbance.frequency_hz", "1000000000", "goes through 2.000e8 periods over t_end = 0.2 s"),
        refused("state_dependent frequency beyond the budget", BASE, &[state_dependent(0.1, 1.0, 1e9)], "plant.disturbance.frequency_hz", "1000000000", "at least 20 steps"),
        refused("random_smooth knot_period beyond the budget", BASE, &[disturbance(&[("kind", s("random_smooth")), ("amplitude", f(0.1)), ("knot_period", f(1e-9)), ("seed", i(1))])], "plant.disturbance.knot_period", "0.000000001", "simulation.max_steps"),
        refused("disturbance frequency beyond a small budget", BASE, &[set("plant.disturbance.frequency_hz", f(2e3)), set("simulation.max_steps", i(1000))], "plant.disturbance.frequency_hz", "2000", "needs 8.000e3 integrator steps"),
        ok("disturbance frequency within the budget", BASE, &[set("plant.disturbance.frequency_hz", f(2e3))]),
        refused("reference frequency beyond the budget", BASE, &[set("reference.terms[1].frequency_hz", f(1e9))], "reference.terms[1].frequency_hz", "1000000000", "or use mode = \"sampled\""),
        refused("regressor omega beyond the budget", BASE, &[set("plant.regressor[1]", sin(1e9))], "plant.regressor[1].omega", "1000000000", "periods along the reference"),
        ok("regressor omega with a constant reference", BASE, &[set("plant.regressor[1]", sin(1e9)), reference(&[("kind", s("constant")), ("value", f(0.0))])]),
        ok("frequencies are not refused in sampled mode", BASE_SAMPLED, &[set("plant.disturbance", tbl(&[("kind", s("sinusoid")), ("amplitude", f(0.1)), ("frequency_hz", f(1e9))]))]),
        ok("frequencies are not refused with rk4", BASE, &[set("simulation.integrator", s("rk4")), set("plant.disturbance.frequency_hz", f(1e9))]),
    ]);
}

#[test]
#[rustfmt::skip]
fn sensor_rules() {
    run("sensor", &[
        refused("noise in continuous mode", BASE, &[set("sensor.noise_std", fs(&[0.01]))], "sensor.noise_std", "0.01", "only allowed in sampled"),
        refused("quantum in continuous mode", BASE, &[set("sensor.quantum", fs(&[0.125]))], "sensor.quantum", "0.125", "only allowed in sampled"),
        ok("zero noise and quantum in continuous mode", BASE, &[set("sensor.noise_std", fs(&[0.0])), set("sensor.quantum", fs(&[0.0]))]),
        refused("noise_std too long", BASE_SAMPLED, &[set("sensor.noise_std", fs(&[0.001, 0.001]))], "sensor.noise_std", "length 2", "1 entries"),
        refused("noise_std too long in continuous mode", BASE, &[set("sensor.noise_std", fs(&[0.0, 0.0]))], "sensor.noise_std", "length 2", "one per state"),
        refused("noise_std negative", BASE_SAMPLED, &[set("sensor.noise_std", fs(&[-0.001]))], "sensor.noise_std[0]", "-0.001", ">= 0"),
        refused("noise_std inf", BASE_SAMPLED, &[set("sensor.noise_std", fs(&[f64::INFINITY]))], "sensor.noise_std[0]", "inf", "finite"),
        refused("quantum empty", BASE_SAMPLED, &[set("sensor.quantum", fs(&[]))], "sensor.quantum", "length 0", "1 entries"),
        refused("quantum negative", BASE_SAMPLED, &[set("sensor.quantum", fs(&[-0.5]))], "sensor.quantum[0]", "-0.5", ">= 0"),
        refused("quantum NaN", BASE_SAMPLED, &[set("sensor.quantum", fs(&[f64::NAN]))], "sensor.quantum[0]", "NaN", "finite"),
    ]);
}

// ---------------------------------------------------------------------------
// integrate/dopri.rs: DpOptions::validate (scenario files only set rtol/atol, which
// are already checked > 0, so these rules are exercised directly)
// ---------------------------------------------------------------------------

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
#[rustfmt::skip]
fn dp_options_rules() {
    let d = DpOptions::default;
    let cases: &[(&str, DpOptions, &str, &str, &str)] = &[
        ("rtol negative", DpOptions { rtol: -1e-6, ..d() }, "simulation.rtol", "-0.000001", ">= 0"),
        ("rtol NaN", DpOptions { rtol: f64::NAN, ..d() }, "simulation.rtol", "NaN", "finite"),
        ("atol inf", DpOptions { atol: f64::INFINITY, ..d() }, "simulation.atol", "inf", "finite"),
        ("atol negative", DpOptions { atol: -1.5, ..d() }, "simulation.atol", "-1.5", ">= 0"),
        ("both tolerances 0", DpOptions { rtol: 0.0, atol: 0.0, ..d() }, "simulation.atol", "0", "rtol + atol must be > 0"),
        ("h_min negative", DpOptions { h_min: -1e-3, ..d() }, "simulation.h_min", "-0.001", ">= 0"),
        ("h_min inf", DpOptions { h_min: f64::INFINITY, ..d() }, "simulation.h_min", "inf", "finite"),
        ("h_max 0", DpOptions { h_max: 0.0, ..d() }, "simulation.h_max", "0", "> 0"),
        ("h_max NaN", DpOptions { h_max: f64::NAN, ..d() }, "simulation.h_max", "NaN", "> 0"),
        ("h_max below h_min", DpOptions { h_min: 0.5, h_max: 0.25, ..d() }, "simulation.h_max", "0.25", ">= h_min"),
        ("h_init 0", DpOptions { h_init: Some(0.0), ..d() }, "simulation.h_init", "0", "> 0"),
        ("h_init inf", DpOptions { h_init: Some(f64::INFINITY), ..d() }, "simulation.h_init", "inf", "finite"),
        ("max_steps 0", DpOptions { max_steps: 0, ..d() }, "simulation.max_steps", "0", ">= 1"),
    ];
    drive("dp_options", cases, |c| c.0, |(_, o, path, value, rule)| match o.validate("simulation") {
        Ok(()) => Err(format!("{o:?} accepted")),
        Err(e) => check_field(&ScenarioError::Field(e), path, value, rule),
    });
}

// ---------------------------------------------------------------------------
// Regression tests: inputs that once passed validation but could not run
// ---------------------------------------------------------------------------

/// The run would log ~1e300 rows (`t_end / output_interval`), i.e. never
/// finish; sampled mode bounds `t_end / sample_period` likewise.
#[test]
#[rustfmt::skip]
fn continuous_output_interval_count_is_bounded() {
    run("regression", &[
        refused("2e299 rows", BASE, &[set("simulation.output_interval", f(1e-300))], "simulation.output_interval", "0.000000000000000", "logged rows; at most 5e7"),
    ]);
}

/// Likewise `t_end` itself (continuous: `t_end = 1e300` with the default
/// output interval of 1e-3).
#[test]
#[rustfmt::skip]
fn continuous_t_end_is_bounded() {
    run("regression", &[
        refused("t_end 1e300", BASE, &[set("simulation.t_end", f(1e300)), del("simulation.output_interval")], "simulation.output_interval", "0.001", "logged rows; at most 5e7"),
    ]);
}

/// A fixed RK4 `step` is bounded below relative to `t_end` (not ~1e299 steps).
#[test]
#[rustfmt::skip]
fn rk4_step_count_is_bounded() {
    run("regression", &[
        refused("2e299 steps", BASE, &[set("simulation.integrator", s("rk4")), set("simulation.step", f(1e-300))], "simulation.step", "0.000000000000000", "t_end / step must be <= 1e10"),
    ]);
}

/// `t_end / sample_period <= 1e10` admits 1e10 samples; with
/// `phi_d = "table"` `simulate` would then allocate `1e10 · p` f64 (320 GB
/// for p = 4) and the process abort instead of returning an error: the
/// table's size is bounded by validation.
#[test]
#[rustfmt::skip]
fn sampled_phi_d_table_size_is_bounded() {
    run("regression", &[
        refused("4e10 table entries", BASE_SAMPLED, &[set("simulation.t_end", f(1e4)), set("simulation.sample_period", f(1e-6))], "controller.phi_d", "table", "at most 1e8 per run"),
    ]);
}

/// The mirror of `sample_period` in continuous mode (refused): `substeps`
/// is checked in continuous mode too, not silently ignored.
#[test]
#[rustfmt::skip]
fn substeps_zero_in_continuous_mode_is_refused() {
    run("regression", &[
        refused("substeps 0 in continuous mode", BASE, &[set("simulation.substeps", i(0))], "simulation.substeps", "0", "only used in sampled mode"),
    ]);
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

impl Observer<Quantity> for Budget {
    fn record(&mut self, _row: &Row<'_, Quantity>) -> Result<(), String> {
        if self.start.elapsed() > self.limit {
            Err("time budget exhausted".into())
        } else {
            Ok(())
        }
    }
}

/// `text`, a document that loaded, with a very short horizon and bounded
/// step and sample counts. Edited as TOML (not as a `Scenario`), so that the
/// property does not depend on how the simulator stores a scenario; the
/// defaults are the documented ones (`step` 1e-4, `sample_period` 1e-3,
/// `substeps` 10). `None` if `[simulation]` lacks `t_end` or `mode`.
fn shortened(text: &str) -> Option<String> {
    let mut doc: Table = toml::from_str(text).ok()?;
    let sim = doc.get_mut("simulation")?.as_table_mut()?;
    let num = |sim: &Table, key: &str| {
        let v = sim.get(key)?;
        v.as_float().or(v.as_integer().map(|n| n as f64))
    };
    let t_end = num(sim, "t_end")?.min(0.05);
    sim.insert("t_end".into(), f(t_end));
    if let Some(w) = num(sim, "final_window") {
        sim.insert("final_window".into(), f(w.min(t_end)));
    }
    match sim.get("mode")?.as_str()? {
        "continuous" => {
            sim.insert("output_interval".into(), f(t_end / 10.0));
            let step = num(sim, "step");
            if sim.get("integrator").and_then(Value::as_str) == Some("rk4") {
                let h = step.unwrap_or(1e-4).clamp(t_end * 1e-4, t_end);
                sim.insert("step".into(), f(h));
            } else if let Some(h) = step {
                sim.insert("step".into(), f(h.min(t_end)));
            }
        }
        "sampled" => {
            let ts = num(sim, "sample_period")
                .unwrap_or(1e-3)
                .clamp(t_end / 2000.0, t_end);
            sim.insert("sample_period".into(), f(ts));
            sim.insert("output_interval".into(), f(ts));
            let substeps = sim.get("substeps").and_then(Value::as_integer);
            sim.insert("substeps".into(), i(substeps.unwrap_or(10).clamp(1, 50)));
        }
        _ => return None,
    }
    toml::to_string(&doc).ok()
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
    let short = shortened(text).expect("a loaded scenario has simulation.t_end and mode");
    let Ok(short) = Scenario::from_toml_str(&short) else {
        return;
    };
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
