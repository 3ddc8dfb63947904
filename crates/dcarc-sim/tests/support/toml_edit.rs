//! Editing a TOML fixture by key path, so that a test names only what it
//! changes: `set("plant.regressor[2].c", f(0.0))` on the shared scenario of
//! `tests/fixtures/first_order.toml` is the whole of a case.
//!
//! A path is the one the scenario errors print: dotted keys with `[i]` array
//! indices (`plant.regressor[2].c`, `controller.gamma[0]`, `reference`). An
//! edit sets the value at the path (missing tables on the way are created;
//! an index one past the end appends) or, with `None`, removes it.
//!
//! Included by path (`#[path = "support/toml_edit.rs"] mod toml_edit;`) by
//! the test files that vary a fixture; each uses only some of the helpers.

#![allow(dead_code)]

use toml::{Table, Value};

/// One edit of a document: the value to set at the path, or `None` to
/// remove what is there.
pub type Edit<'a> = (&'a str, Option<Value>);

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
pub fn apply(root: &mut Value, path: &str, v: Option<Value>) -> bool {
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

/// The document `base` as a TOML value (it must be valid TOML).
pub fn root(base: &str) -> Value {
    Value::Table(toml::from_str::<Table>(base).expect("base parses as TOML"))
}

/// `base` with the edits applied, as TOML text. Panics if an edit does not
/// fit the document (a removed key that is not there, an index beyond the
/// end), so that a test cannot silently edit nothing.
pub fn edited(base: &str, edits: &[Edit<'_>]) -> String {
    let mut r = root(base);
    for (p, v) in edits {
        assert!(
            apply(&mut r, p, v.clone()),
            "edit of `{p}` does not fit the base document"
        );
    }
    toml::to_string(&r).expect("serialises")
}

/// Sets `p` to `v`.
pub fn set(p: &str, v: Value) -> Edit<'_> {
    (p, Some(v))
}

/// Removes `p`.
pub fn del(p: &str) -> Edit<'_> {
    (p, None)
}

/// A TOML float.
pub fn f(x: f64) -> Value {
    Value::Float(x)
}

/// A TOML integer.
pub fn i(x: i64) -> Value {
    Value::Integer(x)
}

/// A TOML string.
pub fn s(x: &str) -> Value {
    Value::String(x.to_string())
}

/// A TOML array of floats.
pub fn fs(xs: &[f64]) -> Value {
    Value::Array(xs.iter().map(|&x| Value::Float(x)).collect())
}

/// An inline TOML table.
pub fn tbl(entries: &[(&str, Value)]) -> Value {
    Value::Table(
        entries
            .iter()
            .map(|(k, v)| (k.to_string(), v.clone()))
            .collect(),
    )
}
