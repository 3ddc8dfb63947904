//! The JSON Schemas of scenario and study files (`dcarc_sim::schema`):
//! the shipped `docs/*.schema.json` are what the code generates (so they
//! cannot drift), they are valid draft-7 schemas, every shipped example and
//! study validates against them with a real validator (`jsonschema`), and
//! files the parser refuses for their shape are refused by the schema too.

use dcarc_sim::scenario::{file_kind, FileKind};
use dcarc_sim::schema::{scenario_schema, study_schema, to_pretty_json};
use serde_json::Value;
use std::path::{Path, PathBuf};

fn repo(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(rel)
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// A TOML document as the JSON a validator sees.
fn toml_to_json(text: &str) -> Value {
    toml::from_str(text).unwrap_or_else(|e| panic!("not TOML: {e}\n{text}"))
}

/// The `.toml` files directly in `dir`, sorted.
fn tomls(dir: &str) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(repo(dir))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    v.sort();
    v
}

/// The validator's messages for `instance` (empty: valid).
fn errors(schema: &Value, instance: &Value) -> Vec<String> {
    let v = jsonschema::draft7::new(schema).expect("the schema compiles");
    v.iter_errors(instance)
        .map(|e| format!("{} at {}", e, e.instance_path()))
        .collect()
}

#[test]
fn shipped_schema_files_are_the_generated_ones() {
    for (file, schema) in [
        ("docs/scenario.schema.json", scenario_schema()),
        ("docs/study.schema.json", study_schema()),
    ] {
        let shipped = read(&repo(file));
        assert!(
            shipped == to_pretty_json(&schema),
            "{file} differs from the generated schema: regenerate it with \
             `dcarc schema > docs/scenario.schema.json` and \
             `dcarc schema study > docs/study.schema.json`"
        );
    }
}

#[test]
fn schemas_are_valid_draft7() {
    for schema in [scenario_schema(), study_schema()] {
        assert_eq!(schema["$schema"], "http://json-schema.org/draft-07/schema#");
        jsonschema::meta::validate(&schema).unwrap_or_else(|e| panic!("{e}"));
    }
}

#[test]
fn every_example_validates_against_the_scenario_schema() {
    let schema = scenario_schema();
    let files = tomls("examples");
    assert!(files.len() >= 7, "{files:?}");
    for p in files {
        let errs = errors(&schema, &toml_to_json(&read(&p)));
        assert!(errs.is_empty(), "{}: {errs:#?}", p.display());
    }
    let arm = tomls("examples/arm");
    assert!(arm.len() >= 6, "{arm:?}");
    for p in arm {
        let errs = errors(&schema, &toml_to_json(&read(&p)));
        assert!(errs.is_empty(), "{}: {errs:#?}", p.display());
    }
    for fixture in ["first_order.toml", "first_order_sampled.toml"] {
        let p = repo("crates/dcarc-sim/tests/fixtures").join(fixture);
        let errs = errors(&schema, &toml_to_json(&read(&p)));
        assert!(errs.is_empty(), "{}: {errs:#?}", p.display());
    }
}

#[test]
fn every_study_validates_against_the_study_schema() {
    // examples/studies holds studies and the base scenarios they name.
    let (mut studies, mut bases) = (0, 0);
    for p in tomls("examples/studies") {
        let text = read(&p);
        let (schema, count) = match file_kind(&text) {
            Some(FileKind::Study) => (study_schema(), &mut studies),
            Some(FileKind::Scenario) => (scenario_schema(), &mut bases),
            other => panic!("{}: {other:?}", p.display()),
        };
        *count += 1;
        let errs = errors(&schema, &toml_to_json(&text));
        assert!(errs.is_empty(), "{}: {errs:#?}", p.display());
        if let Some(base) = toml_to_json(&text)["base"].as_str() {
            let base = p.parent().unwrap().join(base);
            assert_eq!(
                file_kind(&read(&base)),
                Some(FileKind::Scenario),
                "{base:?}"
            );
        }
    }
    assert!(
        studies >= 4 && bases >= 2,
        "{studies} studies, {bases} bases"
    );
}

/// The fixture with one line replaced (`from` must occur once).
fn fixture_with(from: &str, to: &str) -> String {
    let text = read(&repo("crates/dcarc-sim/tests/fixtures/first_order.toml"));
    assert_eq!(text.matches(from).count(), 1, "`{from}` in the fixture");
    text.replacen(from, to, 1)
}

#[test]
fn the_schema_rejects_what_the_parser_rejects() {
    let schema = scenario_schema();
    // (what changes, replacement, a fragment of the validator's message)
    let cases = [
        (
            "law = \"dcarc\"",
            "law = \"dcarc\"\nepsilonn = 0.1",
            "epsilonn",
        ),
        ("law = \"dcarc\"", "law = \"pi_d\"", "pi_d"),
        ("mode = \"continuous\"", "mode = \"discrete\"", "discrete"),
        (
            "{ kind = \"constant\" }",
            "{ kind = \"sine\", omega = 1.0 }",
            "sine",
        ),
        (
            "{ kind = \"constant\" }",
            "{ kind = \"sin\", omega = \"x\" }",
            "\"x\"",
        ),
        (
            "{ kind = \"constant\" }",
            "{ kind = \"constant\", omega = 3.0 }",
            "omega",
        ),
        (
            "{ kind = \"constant\" }",
            "{ kind = \"sin\", omega = 1.0, x = 0 }",
            "0",
        ),
        ("order = 1", "order = 1.5", "1.5"),
        ("order = 1", "order = -1", "-1"),
        ("order = 1", "", "order"),
    ];
    for (from, to, word) in cases {
        let text = fixture_with(from, to);
        // dcarc refuses it (so the case is a real error) …
        assert!(
            dcarc_sim::siso::Scenario::from_toml_str(&text).is_err(),
            "dcarc accepts `{to}`"
        );
        // … and so does the schema, naming it.
        let errs = errors(&schema, &toml_to_json(&text));
        assert!(!errs.is_empty(), "the schema accepts `{to}`");
        assert!(
            errs.iter().any(|e| e.contains(word)),
            "`{to}`: no message names `{word}`: {errs:#?}"
        );
    }
    // A manipulator scenario is checked as one: the errors name its keys.
    let arm = read(&repo("examples/arm/planar2_dcarc.toml"));
    for (from, to, word) in [
        ("lambda = 10.0", "lamda = 10.0", "lamda"),
        ("law = \"dcarc\"", "law = \"dcarcc\"", "dcarcc"),
        ("zeta = \"estimate\"", "zeta = \"guess\"", "guess"),
        ("box_relative = 0.3", "box_relative = \"big\"", "big"),
    ] {
        assert_eq!(arm.matches(from).count(), 1, "{from}");
        let text = arm.replacen(from, to, 1);
        let errs = errors(&schema, &toml_to_json(&text));
        assert!(
            errs.iter().any(|e| e.contains(word)),
            "`{to}`: no message names `{word}`: {errs:#?}"
        );
    }
    // A study is not a scenario, and the reverse.
    let study = toml_to_json(&read(&repo("examples/studies/claim3_noise.toml")));
    assert!(!errors(&schema, &study).is_empty());
    let scenario = toml_to_json(&read(&repo("examples/first_order_dcarc.toml")));
    assert!(!errors(&study_schema(), &scenario).is_empty());
    // An unknown study key and a wrong claim kind.
    let mut bad = study.clone();
    bad["seedz"] = Value::from(3);
    assert!(errors(&study_schema(), &bad)
        .iter()
        .any(|e| e.contains("seedz")));
    let mut bad = study.clone();
    bad["claim"] = serde_json::json!({ "kind": "speed" });
    assert!(errors(&study_schema(), &bad)
        .iter()
        .any(|e| e.contains("speed")));
}

/// Every property name (`properties` keys) and every `const` string (kinds,
/// laws, enum values) of a schema, recursively.
fn names(v: &Value, props: &mut Vec<String>, consts: &mut Vec<String>) {
    match v {
        Value::Object(o) => {
            if let Some(Value::Object(p)) = o.get("properties") {
                props.extend(p.keys().cloned());
            }
            if let Some(Value::String(c)) = o.get("const") {
                consts.push(c.clone());
            }
            o.iter()
                .filter(|(k, _)| *k != "default")
                .for_each(|(_, x)| names(x, props, consts));
        }
        Value::Array(a) => a.iter().for_each(|x| names(x, props, consts)),
        _ => {}
    }
}

/// The backticked names in the first cell of every row of the tables of
/// `doc` whose header's first cell is `key`.
fn documented_keys(doc: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut in_key_table = false;
    for line in doc.lines() {
        let Some(row) = line.strip_prefix('|') else {
            in_key_table = false;
            continue;
        };
        let first = row.split('|').next().unwrap_or_default().trim();
        if first == "key" {
            in_key_table = true;
        } else if in_key_table && !first.starts_with("---") {
            out.extend(first.split('`').skip(1).step_by(2).map(str::to_string));
        }
    }
    out
}

#[test]
fn the_reference_documents_every_key_and_only_keys_that_exist() {
    let doc = read(&repo("docs/scenarios.md"));
    let (mut props, mut consts) = (Vec::new(), Vec::new());
    for schema in [scenario_schema(), study_schema()] {
        names(&schema, &mut props, &mut consts);
    }
    assert!(
        props.len() > 80 && consts.len() > 40,
        "{props:?} {consts:?}"
    );
    let missing: Vec<&String> = props
        .iter()
        .chain(&consts)
        // A name in backticks, or a value as TOML quotes it (`x = "u"`).
        .filter(|n| !doc.contains(&format!("`{n}`")) && !doc.contains(&format!("\"{n}\"")))
        .collect();
    assert!(
        missing.is_empty(),
        "docs/scenarios.md does not name {missing:?}"
    );
    let keys = documented_keys(&doc);
    assert!(keys.len() > 80, "{keys:?}");
    let unknown: Vec<&String> = keys.iter().filter(|k| !props.contains(k)).collect();
    assert!(
        unknown.is_empty(),
        "docs/scenarios.md documents keys the schema does not have: {unknown:?}"
    );
    // The minimal example of the page is a valid scenario.
    let example = doc
        .split("```toml\n")
        .nth(1)
        .and_then(|s| s.split("```").next())
        .unwrap();
    assert!(example.contains("name = \"minimal\""), "{example}");
    let s = dcarc_sim::siso::Scenario::from_toml_str(example).unwrap_or_else(|e| panic!("{e}"));
    dcarc_sim::siso::Setup::new(&s).unwrap_or_else(|e| panic!("{e}"));
    assert!(errors(&scenario_schema(), &toml_to_json(example)).is_empty());
}
