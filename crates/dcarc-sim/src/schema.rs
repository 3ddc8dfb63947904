//! JSON Schemas of scenario and study files, generated from the file types
//! themselves ([`Scenario`](crate::siso::Scenario), [`StudySpec`](crate::study::StudySpec))
//! by `schemars`, so that the schema cannot disagree with the parser.
//!
//! The schemas follow JSON Schema draft 7 (what TOML language servers such
//! as taplo understand). The derive reads the serde attributes:
//! `deny_unknown_fields` becomes `additionalProperties: false`, the
//! internally tagged enums (`tag = "kind"`) become a `oneOf` of objects with
//! a `const` `kind`, `rename_all = "snake_case"` the spelled names,
//! `#[serde(default)]` a field that is not `required` plus its `default`
//! value; doc comments become descriptions. The one custom deserializer, a
//! term's variable `x` ([`Var`](crate::siso::regressor::Var)), has its schema written by hand.
//!
//! Three differences between serde's JSON and TOML are then removed, so that
//! the schema describes the TOML a user writes: TOML has no `null`, so an
//! `Option` field is just its value type (absent = `None`) and `null`s are
//! dropped from defaults; and the Rust-specific `format`s (`double`,
//! `uint64`, …) are dropped, their ranges being kept as `minimum`.

use crate::siso::Scenario;
use crate::study::StudySpec;
use schemars::generate::SchemaSettings;
use schemars::JsonSchema;
use serde_json::{Map, Value};

/// The JSON Schema of a scenario file (what `dcarc schema` prints): a
/// single-input scenario ([`Scenario`]), or, when `[plant] kind =
/// "manipulator"`, a manipulator scenario
/// ([`ArmScenario`](crate::arm::ArmScenario)) — draft 7's `if`/`then`/`else`
/// on `plant.kind`, so that a validator reports the errors of the kind the
/// file is (not of both). The two kinds share their common definitions
/// (`SimulationSpec`, `ReferenceSpec`, …), which are the same types.
pub fn scenario_schema() -> Value {
    let mut siso = schema_for::<Scenario>();
    let mut arm = schema_for::<crate::arm::ArmScenario>();
    let take_defs = |v: &mut Value| match v.as_object_mut().and_then(|o| o.remove("definitions")) {
        Some(Value::Object(m)) => m,
        _ => Map::new(),
    };
    let mut defs = take_defs(&mut siso);
    for (k, d) in take_defs(&mut arm) {
        match defs.get(&k) {
            Some(prev) => assert_eq!(
                prev, &d,
                "definition {k} differs between the two scenario kinds"
            ),
            None => {
                defs.insert(k, d);
            }
        }
    }
    let strip = |v: &mut Value| {
        if let Some(o) = v.as_object_mut() {
            o.remove("$schema");
        }
    };
    strip(&mut siso);
    strip(&mut arm);
    let title = siso
        .get("title")
        .cloned()
        .unwrap_or(Value::from("Scenario"));
    let description = siso.get("description").cloned().unwrap_or(Value::Null);
    defs.insert("ArmScenario".into(), arm);
    let mut root = Map::new();
    root.insert(
        "$schema".into(),
        Value::from("http://json-schema.org/draft-07/schema#"),
    );
    root.insert("title".into(), title);
    if !description.is_null() {
        root.insert("description".into(), description);
    }
    root.insert(
        "if".into(),
        serde_json::json!({
            "properties": { "plant": { "properties": { "kind": { "const": "manipulator" } }, "required": ["kind"] } },
            "required": ["plant"]
        }),
    );
    root.insert(
        "then".into(),
        serde_json::json!({ "$ref": "#/definitions/ArmScenario" }),
    );
    root.insert("else".into(), siso);
    root.insert("definitions".into(), Value::Object(defs));
    Value::Object(root)
}

/// The JSON Schema of a study file (what `dcarc schema study` prints).
pub fn study_schema() -> Value {
    schema_for::<StudySpec>()
}

/// A schema as the shipped files hold it: pretty JSON with a final newline.
pub fn to_pretty_json(schema: &Value) -> String {
    let mut s = serde_json::to_string_pretty(schema).unwrap_or_default();
    s.push('\n');
    s
}

fn schema_for<T: JsonSchema>() -> Value {
    let schema = SchemaSettings::draft07()
        .into_generator()
        .into_root_schema_for::<T>();
    let mut v = schema.to_value();
    for_toml(&mut v);
    v
}

/// Rust formats that say nothing to a TOML user (their ranges stay as `minimum`).
const RUST_FORMATS: &[&str] = &[
    "double", "float", "uint", "uint8", "uint16", "uint32", "uint64", "int", "int8", "int16",
    "int32", "int64",
];

/// Rewrites a serde-JSON schema into one for TOML, recursively (see the module docs).
fn for_toml(v: &mut Value) {
    match v {
        Value::Object(o) => {
            drop_null_type(o);
            if o.get("format")
                .and_then(Value::as_str)
                .is_some_and(|f| RUST_FORMATS.contains(&f))
            {
                o.remove("format");
            }
            if let Some(d) = o.get_mut("default") {
                drop_nulls(d);
                if d.is_null() {
                    o.remove("default");
                }
            }
            for (k, x) in o.iter_mut() {
                // `default`, `const` and `examples` hold values, not schemas.
                if !matches!(k.as_str(), "default" | "const" | "examples" | "enum") {
                    for_toml(x);
                }
            }
        }
        Value::Array(a) => a.iter_mut().for_each(for_toml),
        _ => {}
    }
}

/// `"type": ["number", "null"]` → `"type": "number"`; `anyOf: [S, {"type": "null"}]` → S.
fn drop_null_type(o: &mut Map<String, Value>) {
    if let Some(Value::Array(types)) = o.get_mut("type") {
        types.retain(|t| t != "null");
        if types.len() == 1 {
            let t = types.remove(0);
            o.insert("type".into(), t);
        }
    }
    if let Some(Value::Array(alts)) = o.get_mut("anyOf") {
        let is_null = |s: &Value| {
            s.get("type") == Some(&Value::from("null"))
                && s.as_object().is_some_and(|m| m.len() == 1)
        };
        if alts.iter().any(is_null) {
            alts.retain(|s| !is_null(s));
            if alts.len() == 1 {
                let only = alts.remove(0);
                o.remove("anyOf");
                match only {
                    // A `$ref` keeps no siblings in draft 7: wrap it.
                    Value::Object(m) if m.contains_key("$ref") => {
                        o.insert("allOf".into(), Value::Array(vec![Value::Object(m)]));
                    }
                    Value::Object(m) => {
                        for (k, x) in m {
                            o.entry(k).or_insert(x);
                        }
                    }
                    other => {
                        o.insert("allOf".into(), Value::Array(vec![other]));
                    }
                }
            }
        }
    }
}

/// Removes `null` entries from objects (and turns a lone `null` into nothing).
fn drop_nulls(v: &mut Value) {
    match v {
        Value::Object(o) => {
            o.retain(|_, x| !x.is_null());
            o.values_mut().for_each(drop_nulls);
        }
        Value::Array(a) => a.iter_mut().for_each(drop_nulls),
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every `type` left in the schema, recursively.
    fn types(v: &Value, out: &mut Vec<String>) {
        match v {
            Value::Object(o) => {
                if let Some(t) = o.get("type") {
                    out.push(t.to_string());
                }
                o.iter()
                    .filter(|(k, _)| *k != "default")
                    .for_each(|(_, x)| types(x, out));
            }
            Value::Array(a) => a.iter().for_each(|x| types(x, out)),
            _ => {}
        }
    }

    #[test]
    fn no_null_type_is_left() {
        for s in [scenario_schema(), study_schema()] {
            let mut t = Vec::new();
            types(&s, &mut t);
            assert!(t.iter().any(|t| t == "\"number\""), "{t:?}");
            assert!(!t.iter().any(|t| t.contains("null")), "{t:?}");
            assert!(!to_pretty_json(&s).contains("null"));
        }
    }

    #[test]
    fn option_fields_are_optional_and_typed() {
        let s = scenario_schema();
        let k = &s["definitions"]["ControllerSpec"]["properties"]["k"];
        assert_eq!(k["type"], "number", "{k}");
        let required = s["definitions"]["ControllerSpec"]["required"]
            .as_array()
            .unwrap();
        assert_eq!(required, &vec![Value::from("law")]);
        // A defaulted field shows its default.
        let sim = &s["definitions"]["SimulationSpec"]["properties"];
        assert_eq!(sim["integrator"]["default"], "dopri5", "{sim}");
        // The plant's disturbance defaults to `kind = "zero"`.
        let d = &s["definitions"]["PlantSpec"]["properties"]["disturbance"]["default"];
        assert_eq!(d, &serde_json::json!({ "kind": "zero" }));
    }
}
