//! The scenario loader never panics: arbitrary TOML documents — generated
//! from the schema's real key names mixed with random ones and values of
//! random types, mutations of the shipped examples, and raw text edits of
//! them — give `Ok` or a clean error from `Scenario::from_toml_str`, then
//! from `Setup::new`, then a short (budgeted) simulation.
//!
//! The coverage-guided counterpart is the cargo-fuzz target in `fuzz/`
//! (docs/RELIABILITY.md). Input classes that once hung or panicked have
//! regression tests below.

use dcarc_sim::siso::Scenario;
use dcarc_sim::siso::{simulate, Recording, Setup};
use dcarc_sim::ScenarioError;
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;
use std::path::PathBuf;
use toml::{Table, Value};

#[path = "support/budget.rs"]
mod budget;

// ---------------------------------------------------------------------------
// The schema, as key names and rough value types
// ---------------------------------------------------------------------------

/// The rough type of a key's value (what a plausible value looks like).
#[derive(Debug, Clone, Copy)]
enum Ty {
    /// A float.
    F,
    /// A non-negative integer.
    U,
    /// An array of floats.
    Fs,
    /// An array of arrays of floats.
    Fss,
    /// One of the given strings.
    S(&'static [&'static str]),
    /// Free text.
    Text,
    /// A table with these keys.
    T(&'static [Key]),
    /// A tagged union (`kind = "…"` plus that variant's keys).
    V(&'static [(&'static str, &'static [Key])]),
    /// An array of tagged unions.
    Vs(&'static [(&'static str, &'static [Key])]),
    /// An array of tables.
    Ts(&'static [Key]),
}

/// A key of the schema: name, type, and whether the schema requires it
/// (required keys are generated almost always, optional ones sometimes).
type Key = (&'static str, Ty, bool);

const X: Key = ("x", Ty::U, false);
const TERM_LEAF: &[(&str, &[Key])] = &[
    ("constant", &[]),
    ("power", &[X, ("k", Ty::U, true)]),
    ("signed_square", &[X]),
    ("sin", &[X, ("omega", Ty::F, true)]),
    ("cos", &[X, ("omega", Ty::F, true)]),
    ("tanh", &[X, ("c", Ty::F, true)]),
];
/// Product factors are generated one level deep (deeper nesting comes from
/// the mutation strategy).
const TERM: &[(&str, &[Key])] = &[
    ("constant", &[]),
    ("power", &[X, ("k", Ty::U, true)]),
    ("signed_square", &[X]),
    ("sin", &[X, ("omega", Ty::F, true)]),
    ("cos", &[X, ("omega", Ty::F, true)]),
    ("tanh", &[X, ("c", Ty::F, true)]),
    ("product", &[("factors", Ty::Vs(TERM_LEAF), true)]),
];
const DISTURBANCE: &[(&str, &[Key])] = &[
    ("zero", &[]),
    ("constant", &[("value", Ty::F, true)]),
    (
        "sinusoid",
        &[
            ("amplitude", Ty::F, true),
            ("frequency_hz", Ty::F, true),
            ("phase_rad", Ty::F, false),
        ],
    ),
    (
        "random_smooth",
        &[
            ("amplitude", Ty::F, true),
            ("knot_period", Ty::F, true),
            ("seed", Ty::U, true),
        ],
    ),
    (
        "state_dependent",
        &[
            ("amplitude", Ty::F, true),
            ("gain", Ty::F, true),
            ("frequency_hz", Ty::F, true),
        ],
    ),
];
const PLANT: &[Key] = &[
    ("order", Ty::U, true),
    ("regressor", Ty::Vs(TERM), true),
    ("theta", Ty::Fs, true),
    ("theta_min", Ty::Fs, true),
    ("theta_max", Ty::Fs, true),
    ("x0", Ty::Fs, true),
    ("disturbance", Ty::V(DISTURBANCE), false),
    ("delta", Ty::F, false),
];
const SINE_TERM: &[Key] = &[
    ("amplitude", Ty::F, true),
    ("frequency_hz", Ty::F, true),
    ("phase_rad", Ty::F, false),
];
const REFERENCE: &[(&str, &[Key])] = &[
    ("constant", &[("value", Ty::F, true)]),
    (
        "sinusoids",
        &[("offset", Ty::F, false), ("terms", Ty::Ts(SINE_TERM), true)],
    ),
    (
        "point_to_point",
        &[
            ("y0", Ty::F, true),
            ("y1", Ty::F, true),
            ("t0", Ty::F, false),
            ("duration", Ty::F, true),
            ("smoothness", Ty::U, true),
            ("return_after", Ty::F, false),
        ],
    ),
    (
        "filtered_square",
        &[
            ("offset", Ty::F, false),
            ("amplitude", Ty::F, true),
            ("period", Ty::F, true),
            ("omega", Ty::F, true),
            ("order", Ty::U, true),
        ],
    ),
];
const COMPENSATOR: &[(&str, &[Key])] = &[
    ("none", &[]),
    ("integrator", &[("k_i", Ty::F, true)]),
    (
        "state_space",
        &[
            ("a", Ty::Fss, true),
            ("b", Ty::Fs, true),
            ("c", Ty::Fs, true),
        ],
    ),
];
const CONTROLLER: &[Key] = &[
    ("law", Ty::S(&["dcarc", "arc", "drc"]), true),
    ("k", Ty::F, true),
    ("epsilon", Ty::F, true),
    ("k_s1", Ty::F, false),
    ("robust", Ty::S(&["tanh", "quadratic"]), false),
    ("h_bound", Ty::S(&["elementwise", "norm", "given"]), false),
    ("h_given", Ty::F, false),
    ("gamma", Ty::Fs, true),
    ("theta_hat0", Ty::Fs, false),
    (
        "delta_phi",
        Ty::S(&["computed", "catalogue", "constant"]),
        false,
    ),
    ("delta_phi_value", Ty::Fs, false),
    ("region_margin", Ty::Fs, false),
    ("l_bar", Ty::Fs, false),
    ("compensator", Ty::V(COMPENSATOR), false),
    ("q_xi", Ty::Fss, false),
    ("k_q", Ty::F, false),
    ("phi_d", Ty::S(&["online", "table"]), false),
    ("u_limits", Ty::Fs, false),
];
const SIMULATION: &[Key] = &[
    ("mode", Ty::S(&["continuous", "sampled"]), true),
    ("t_end", Ty::F, true),
    ("integrator", Ty::S(&["rk4", "dopri5"]), false),
    ("step", Ty::F, false),
    ("rtol", Ty::F, false),
    ("atol", Ty::F, false),
    ("sample_period", Ty::F, false),
    ("substeps", Ty::U, false),
    ("output_interval", Ty::F, false),
    ("final_window", Ty::F, false),
    ("divergence_bound", Ty::F, false),
];
const SENSOR: &[Key] = &[
    ("noise_std", Ty::Fs, false),
    ("quantum", Ty::Fs, false),
    ("seed", Ty::U, false),
];
const TOP: &[Key] = &[
    ("name", Ty::Text, true),
    ("description", Ty::Text, false),
    ("plant", Ty::T(PLANT), true),
    ("reference", Ty::V(REFERENCE), true),
    ("controller", Ty::T(CONTROLLER), true),
    ("simulation", Ty::T(SIMULATION), true),
    ("sensor", Ty::T(SENSOR), false),
];

/// Every key name of the schema (for mutations that add a real key in the wrong place).
fn all_key_names() -> Vec<&'static str> {
    fn walk(keys: &[Key], out: &mut Vec<&'static str>) {
        for &(k, ty, _) in keys {
            out.push(k);
            walk_ty(ty, out);
        }
    }
    fn walk_ty(ty: Ty, out: &mut Vec<&'static str>) {
        match ty {
            Ty::T(keys) | Ty::Ts(keys) => walk(keys, out),
            Ty::V(vs) | Ty::Vs(vs) => {
                out.push("kind");
                for (_, keys) in vs {
                    walk(keys, out);
                }
            }
            _ => {}
        }
    }
    let mut v = Vec::new();
    walk(TOP, &mut v);
    v.sort_unstable();
    v.dedup();
    v
}

// ---------------------------------------------------------------------------
// Value strategies
// ---------------------------------------------------------------------------

/// Floats that exercise the rules: ordinary values, zero, signs, tiny, huge,
/// non-finite. (Tiny square-wave periods, which once hung the run, are
/// refused by validation: see the regression tests at the end.)
fn float() -> impl Strategy<Value = f64> {
    prop_oneof![
        6 => -10.0f64..10.0,
        2 => 0.0f64..1.0,
        1 => Just(0.0),
        1 => Just(-0.0),
        1 => Just(1.0),
        1 => Just(-1.0),
        1 => Just(1e-3),
        1 => Just(1e-12),
        1 => Just(1e6),
        1 => Just(1e300),
        1 => Just(-1e300),
        1 => Just(f64::MIN_POSITIVE),
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
    ]
}

fn uint() -> impl Strategy<Value = i64> {
    prop_oneof![
        6 => 0i64..5,
        2 => 0i64..70,
        1 => Just(-1),
        1 => Just(100_000),
        1 => Just(i64::MAX),
        1 => Just(i64::MIN),
    ]
}

fn floats() -> impl Strategy<Value = Vec<f64>> {
    prop_oneof![
        6 => prop::collection::vec(float(), 1..3),
        1 => prop::collection::vec(float(), 0..7),
    ]
}

/// An arbitrary TOML value of any type (bounded depth).
fn any_value() -> impl Strategy<Value = Value> {
    let leaf = prop_oneof![
        float().prop_map(Value::Float),
        any::<i64>().prop_map(Value::Integer),
        any::<bool>().prop_map(Value::Boolean),
        "[a-z_]{0,12}".prop_map(Value::String),
        any::<String>().prop_map(Value::String),
    ];
    leaf.prop_recursive(3, 24, 5, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..5).prop_map(Value::Array),
            prop::collection::vec(("[a-z_]{1,10}", inner), 0..5)
                .prop_map(|kv| Value::Table(kv.into_iter().collect())),
        ]
    })
}

/// A plausible value for a key of type `ty`.
fn typed_value(ty: Ty) -> BoxedStrategy<Value> {
    match ty {
        Ty::F => float().prop_map(Value::Float).boxed(),
        Ty::U => uint().prop_map(Value::Integer).boxed(),
        Ty::Fs => floats()
            .prop_map(|v| Value::Array(v.into_iter().map(Value::Float).collect()))
            .boxed(),
        Ty::Fss => prop::collection::vec(floats(), 0..4)
            .prop_map(|m| {
                Value::Array(
                    m.into_iter()
                        .map(|r| Value::Array(r.into_iter().map(Value::Float).collect()))
                        .collect(),
                )
            })
            .boxed(),
        Ty::S(names) => prop_oneof![
            30 => prop::sample::select(names).prop_map(|s| Value::String(s.to_string())),
            1 => "[a-z_]{0,10}".prop_map(Value::String),
        ]
        .boxed(),
        Ty::Text => any::<String>().prop_map(Value::String).boxed(),
        Ty::T(keys) => table(keys).prop_map(Value::Table).boxed(),
        Ty::Ts(keys) => prop::collection::vec(table(keys), 0..5)
            .prop_map(|v| Value::Array(v.into_iter().map(Value::Table).collect()))
            .boxed(),
        Ty::V(variants) => variant(variants).prop_map(Value::Table).boxed(),
        Ty::Vs(variants) => prop::collection::vec(variant(variants), 0..5)
            .prop_map(|v| Value::Array(v.into_iter().map(Value::Table).collect()))
            .boxed(),
    }
}

/// A table with the schema's required keys (almost always) and optional
/// keys (sometimes), each with a plausible value (values of other types and
/// unknown keys come from the edits applied on top, see
/// `generated_documents_never_panic`).
fn table(keys: &'static [Key]) -> BoxedStrategy<Table> {
    let entries: Vec<BoxedStrategy<Option<(String, Value)>>> = keys
        .iter()
        .map(|&(k, ty, required)| {
            let (absent, typed) = if required { (1, 60) } else { (3, 1) };
            prop_oneof![
                absent => Just(None),
                typed => typed_value(ty).prop_map(move |v| Some((k.to_string(), v))),
            ]
            .boxed()
        })
        .collect();
    entries
        .prop_map(|entries| entries.into_iter().flatten().collect())
        .boxed()
}

/// A tagged union: `kind` (usually a real variant name) and that variant's keys.
fn variant(variants: &'static [(&'static str, &'static [Key])]) -> BoxedStrategy<Table> {
    let arms: Vec<BoxedStrategy<Table>> = variants
        .iter()
        .map(|&(kind, keys)| {
            table(keys)
                .prop_map(move |mut t| {
                    t.insert("kind".into(), Value::String(kind.into()));
                    t
                })
                .boxed()
        })
        .collect();
    prop_oneof![
        20 => prop::strategy::Union::new(arms),
        1 => ("[a-z_]{0,10}", table(variants[variants.len() - 1].1)).prop_map(|(k, mut t)| {
            t.insert("kind".into(), Value::String(k));
            t
        }),
    ]
    .boxed()
}

// ---------------------------------------------------------------------------
// Mutations of the shipped examples
// ---------------------------------------------------------------------------

fn examples() -> Vec<(String, String)> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    let mut v: Vec<(String, String)> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| {
            let p = e.ok()?.path();
            (p.extension()? == "toml").then(|| {
                (
                    p.file_name().unwrap().to_string_lossy().into_owned(),
                    std::fs::read_to_string(&p).unwrap(),
                )
            })
        })
        .collect();
    v.sort();
    assert!(v.len() >= 3, "examples/ should hold the seed scenarios");
    v
}

/// One edit of a TOML tree, addressed by random numbers (resolved against
/// whatever the tree holds when the edit is applied).
#[derive(Debug, Clone)]
enum Edit {
    /// Remove the selected entry.
    Remove,
    /// Replace the selected value by an arbitrary value.
    Replace(Value),
    /// Replace the selected number by a special number.
    Number(f64),
    /// Scale the selected number.
    Scale(f64),
    /// Push a copy of the last element onto the selected array, or pop it.
    Resize(bool),
    /// Insert a real key name (of any section) with an arbitrary value into the selected table.
    InsertKnown(usize, Value),
    /// Insert a random key.
    InsertRandom(String, Value),
    /// Replace the selected string by another string of the schema.
    Rename(usize),
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        2 => Just(Edit::Remove),
        2 => any_value().prop_map(Edit::Replace),
        4 => float().prop_map(Edit::Number),
        2 => prop_oneof![Just(-1.0), Just(0.0), Just(0.5), Just(2.0), Just(1e3), Just(1e-3)]
            .prop_map(Edit::Scale),
        2 => any::<bool>().prop_map(Edit::Resize),
        2 => (any::<usize>(), any_value()).prop_map(|(k, v)| Edit::InsertKnown(k, v)),
        1 => ("[a-z_]{1,10}", any_value()).prop_map(|(k, v)| Edit::InsertRandom(k, v)),
        2 => any::<usize>().prop_map(Edit::Rename),
    ]
}

const ENUM_WORDS: &[&str] = &[
    "constant",
    "power",
    "signed_square",
    "sin",
    "cos",
    "tanh",
    "product",
    "zero",
    "sinusoid",
    "random_smooth",
    "state_dependent",
    "sinusoids",
    "point_to_point",
    "filtered_square",
    "none",
    "integrator",
    "state_space",
    "dcarc",
    "arc",
    "drc",
    "quadratic",
    "elementwise",
    "norm",
    "given",
    "computed",
    "catalogue",
    "online",
    "table",
    "continuous",
    "sampled",
    "rk4",
    "dopri5",
];

/// Walks to the `pick`-th node (pre-order) of the tree and applies `e` there.
/// Returns `true` once applied.
fn apply(v: &mut Value, pick: &mut usize, e: &Edit, known: &[&str]) -> bool {
    if *pick == 0 {
        match (e, &mut *v) {
            (Edit::Replace(n), _) => *v = n.clone(),
            (Edit::Number(x), Value::Float(_) | Value::Integer(_)) => *v = Value::Float(*x),
            (Edit::Scale(s), Value::Float(f)) => *f *= s,
            (Edit::Scale(s), Value::Integer(i)) => *i = (*i as f64 * s) as i64,
            (Edit::Resize(true), Value::Array(a)) => {
                if let Some(last) = a.last().cloned() {
                    a.push(last)
                }
            }
            (Edit::Resize(false), Value::Array(a)) => {
                a.pop();
            }
            (Edit::InsertKnown(k, n), Value::Table(t)) => {
                t.insert(known[k % known.len()].to_string(), n.clone());
            }
            (Edit::InsertRandom(k, n), Value::Table(t)) => {
                t.insert(k.clone(), n.clone());
            }
            (Edit::Rename(k), Value::String(s)) => *s = ENUM_WORDS[k % ENUM_WORDS.len()].into(),
            _ => return false, // edit does not fit this node: try the next one
        }
        return true;
    }
    *pick -= 1;
    match v {
        Value::Array(a) => {
            let mut i = 0;
            while i < a.len() {
                if *pick == 0 && matches!(e, Edit::Remove) {
                    a.remove(i);
                    return true;
                }
                if apply(&mut a[i], pick, e, known) {
                    return true;
                }
                i += 1;
            }
            false
        }
        Value::Table(t) => {
            let keys: Vec<String> = t.keys().cloned().collect();
            for k in keys {
                if *pick == 0 && matches!(e, Edit::Remove) {
                    t.remove(&k);
                    return true;
                }
                if apply(t.get_mut(&k).unwrap(), pick, e, known) {
                    return true;
                }
            }
            false
        }
        _ => false,
    }
}

fn count_nodes(v: &Value) -> usize {
    1 + match v {
        Value::Array(a) => a.iter().map(count_nodes).sum(),
        Value::Table(t) => t.values().map(count_nodes).sum(),
        _ => 0,
    }
}

fn mutate(text: &str, edits: &[(usize, Edit)], known: &[&str]) -> String {
    let mut root = Value::Table(text.parse::<Table>().expect("the start is valid TOML"));
    for (pick, e) in edits {
        let n = count_nodes(&root);
        // Try the picked node, then the following ones, until the edit fits.
        let start = pick % n;
        for off in 0..n {
            let mut p = (start + off) % n;
            if apply(&mut root, &mut p, e, known) {
                break;
            }
        }
    }
    match root {
        Value::Table(t) => toml::to_string(&t).unwrap_or_default(),
        _ => String::new(),
    }
}

/// Raw text edits (to reach syntax errors and odd spellings): delete, insert
/// or replace a few characters, truncate.
#[derive(Debug, Clone)]
enum TextEdit {
    Delete(usize, usize),
    Insert(usize, String),
    Truncate(usize),
    Duplicate(usize, usize),
}

fn text_edit() -> impl Strategy<Value = TextEdit> {
    prop_oneof![
        (any::<usize>(), 1usize..8).prop_map(|(a, n)| TextEdit::Delete(a, n)),
        (
            any::<usize>(),
            prop_oneof![
                "[\\[\\]{}=,.\"'#\n 0-9a-z_-]{1,6}",
                any::<String>(),
                Just("nan".to_string()),
                Just("-inf".to_string()),
                Just("1e999".to_string()),
                Just("\n[plant]\n".to_string()),
            ]
        )
            .prop_map(|(a, s)| TextEdit::Insert(a, s)),
        any::<usize>().prop_map(TextEdit::Truncate),
        (any::<usize>(), 1usize..40).prop_map(|(a, n)| TextEdit::Duplicate(a, n)),
    ]
}

fn char_boundary(s: &str, i: usize) -> usize {
    let mut i = i % (s.len() + 1);
    while !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

fn text_mutate(text: &str, edits: &[TextEdit]) -> String {
    let mut s = text.to_string();
    for e in edits {
        match e {
            TextEdit::Delete(a, n) => {
                let a = char_boundary(&s, *a);
                let b = char_boundary(&s, (a + n).min(s.len()));
                s.replace_range(a..b.max(a), "");
            }
            TextEdit::Insert(a, ins) => {
                let a = char_boundary(&s, *a);
                s.insert_str(a, ins);
            }
            TextEdit::Truncate(a) => {
                let a = char_boundary(&s, *a);
                s.truncate(a);
            }
            TextEdit::Duplicate(a, n) => {
                let a = char_boundary(&s, *a);
                let b = char_boundary(&s, (a + n).min(s.len())).max(a);
                let piece = s[a..b].to_string();
                s.insert_str(b, &piece);
            }
        }
    }
    s
}

// ---------------------------------------------------------------------------
// The property
// ---------------------------------------------------------------------------

/// The loader, the design and a short run: `Ok` or a clean error.
fn check_document(text: &str) -> Result<(), TestCaseError> {
    let scenario = match Scenario::from_toml_str(text) {
        Ok(s) => s,
        Err(e) => {
            check_error(&e)?;
            return Ok(());
        }
    };
    prop_assert!(scenario.validate().is_ok(), "loaded but invalid");
    let setup = match Setup::new(&scenario) {
        Ok(s) => s,
        Err(e) => {
            check_error(&e)?;
            return Ok(());
        }
    };
    drop(setup);
    let short = budget::budgeted(&scenario);
    let setup = match Setup::new(&short) {
        Ok(s) => s,
        Err(e) => {
            check_error(&e)?;
            return Ok(());
        }
    };
    let mut rec = Recording::default();
    if let Err(e) = simulate(&setup, &mut rec) {
        prop_assert!(!e.to_string().is_empty());
    }
    prop_assert!(
        rec.y().iter().all(|v| v.is_finite()),
        "non-finite state logged"
    );
    prop_assert!(
        rec.t().windows(2).all(|w| w[0] <= w[1]),
        "time not monotone"
    );
    Ok(())
}

/// A clean error names where and why.
fn check_error(e: &ScenarioError) -> Result<(), TestCaseError> {
    let msg = e.to_string();
    prop_assert!(!msg.is_empty());
    match e {
        ScenarioError::Parse { message, .. } => prop_assert!(!message.is_empty(), "{msg}"),
        ScenarioError::Field(f) => {
            prop_assert!(!f.path.is_empty(), "{msg}");
            prop_assert!(!f.rule.is_empty(), "{msg}");
        }
        ScenarioError::Io(_) => prop_assert!(false, "no I/O in from_toml_str: {msg}"),
        other => prop_assert!(false, "an error kind this test does not know: {other:?}"),
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 3000, ..ProptestConfig::default() })]

    /// Documents generated from the schema (real key names with plausible
    /// values), then up to two edits: values of random types, real keys in
    /// the wrong place, random keys, removals, special numbers.
    #[test]
    fn generated_documents_never_panic(
        doc in table(TOP),
        edits in prop::collection::vec((any::<usize>(), edit()), 0..3),
    ) {
        let text = toml::to_string(&doc).unwrap_or_default();
        check_document(&mutate(&text, &edits, &all_key_names()))?;
    }

    /// Tree mutations of the shipped examples (most stay close to valid, so
    /// they reach `Setup::new` and the simulation).
    #[test]
    fn mutated_examples_never_panic(
        which in any::<usize>(),
        edits in prop::collection::vec((any::<usize>(), edit()), 1..3),
    ) {
        let ex = examples();
        let known = all_key_names();
        let (_, text) = &ex[which % ex.len()];
        check_document(&mutate(text, &edits, &known))?;
    }

    /// Raw text edits of the shipped examples (syntax errors, odd spellings).
    #[test]
    fn text_edited_examples_never_panic(
        which in any::<usize>(),
        edits in prop::collection::vec(text_edit(), 1..4),
    ) {
        let ex = examples();
        let (_, text) = &ex[which % ex.len()];
        check_document(&text_mutate(text, &edits))?;
    }
}

/// Every unmodified example passes the whole pipeline (so the mutation
/// strategies start from documents that reach the simulation).
#[test]
fn examples_pass_the_pipeline() {
    for (name, text) in examples() {
        let s = Scenario::from_toml_str(&text).unwrap_or_else(|e| panic!("{name}: {e}"));
        Setup::new(&s).unwrap_or_else(|e| panic!("{name}: {e}"));
        let setup = Setup::new(&budget::budgeted(&s)).unwrap_or_else(|e| panic!("{name}: {e}"));
        simulate(&setup, &mut Recording::default()).unwrap_or_else(|e| panic!("{name}: {e}"));
    }
}

// ---------------------------------------------------------------------------
// Bugs found by fuzzing, now fixed: regression tests (docs/RELIABILITY.md)
// ---------------------------------------------------------------------------

fn first_order_doc(regressor: &str, reference: &str, delta_phi: &str) -> String {
    format!(
        r#"name = "regression"
[plant]
order = 1
regressor = [{regressor}]
theta = [0.5]
theta_min = [0.0]
theta_max = [1.0]
x0 = [0.0]
[reference]
{reference}
[controller]
law = "dcarc"
k = 1.0
epsilon = 0.1
gamma = [1.0]
delta_phi = "{delta_phi}"
[simulation]
mode = "sampled"
sample_period = 0.001
t_end = 0.01
"#
    )
}

/// Regression (bug 1 of docs/RELIABILITY.md, reference/filtered_square.rs,
/// `FilteredSquare::eval`). Scenarios that passed validation hung the run:
/// - `t / (period/2) ≥ 2^64`: the switching index saturated at `u64::MAX`;
///   before 73e5c32 `last + 1` then overflowed (a panic in debug builds),
///   after it the backward sum over past switchings started at index
///   2^64 − 1 and walked down all of them: an endless loop;
/// - many switchings within one filter time constant (`period · omega`
///   tiny): the backward sum never met its stopping test (`u ≥ r` needs
///   `ω (t − t_j) ≥ r`) and walked all `t / (period/2)` switchings — 2·10^9
///   for the values below at t = 1 s, at every evaluation (the simulator
///   evaluates the reference at every step, `Setup::new` 20 001 times for a
///   catalogue δ_φ).
///
/// Such periods are refused by validation now (`period · omega >= 1` in
/// `ReferenceSpec::validate`, at most 1e9 switchings per run in
/// `Scenario::validate`), and evaluation at the smallest accepted period is
/// fast.
#[test]
fn filtered_square_tiny_period_is_refused_and_the_smallest_accepted_is_fast() {
    use dcarc_sim::reference::ReferenceSpec;
    let spec = |period: f64, omega: f64| ReferenceSpec::FilteredSquare {
        offset: 0.0,
        amplitude: 1.0,
        period,
        omega,
        order: 3,
    };
    for (period, omega) in [(1e-20, 1.0), (1e-9, 1.0)] {
        let e = spec(period, omega).validate("reference").unwrap_err();
        assert_eq!(e.path, "reference.period", "{e}");
        assert!(e.rule.contains("period · omega >= 1"), "{e}");
    }
    let r = spec(1.0, 1.0);
    r.validate("reference")
        .expect("period · omega = 1 is accepted");
    let start = std::time::Instant::now();
    let mut out = [0.0; 3];
    let built = r.build();
    for k in 0..1000 {
        built.eval(1e6 + k as f64, &mut out);
        assert!(out.iter().all(|v| v.is_finite()));
    }
    assert!(
        start.elapsed().as_secs_f64() < 5.0,
        "1000 evaluations took {:?}",
        start.elapsed()
    );
}

/// Regression (found while writing these generators, fixed in 73e5c32):
/// `TermSpec::region_bounds` for a `Product` evaluated its factors' bounds
/// three times per level, so a product nested d deep cost ~3^d — a 40-level
/// regressor (a 2 kB document, inside the TOML nesting limit) never
/// finished `Setup::new` (n ≥ 2 with `delta_phi = "catalogue"`) or a
/// first-order catalogue step. Depth 30 (3^30 ≈ 2·10^14 calls before the
/// fix) must now take well under a second.
#[test]
fn nested_product_bounds_cost_linear_time_in_depth() {
    let mut term = String::from(r#"{ kind = "sin", omega = 1.0 }"#);
    for _ in 0..30 {
        term = format!(r#"{{ kind = "product", factors = [{term}, {{ kind = "constant" }}] }}"#);
    }
    let doc = first_order_doc(&term, "kind = \"constant\"\nvalue = 0.5", "catalogue");
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let s = Scenario::from_toml_str(&doc).expect("the scenario is valid");
        let setup = Setup::new(&s).expect("designs");
        let r = simulate(&setup, &mut Recording::default()).map(|s| s.rows);
        let _ = tx.send(r.is_ok());
    });
    let done = rx.recv_timeout(std::time::Duration::from_secs(10));
    assert_eq!(
        done,
        Ok(true),
        "depth-30 product: failed or still running after 10 s"
    );
}
