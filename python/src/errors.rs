//! The Python exceptions of the package and the mapping of the Rust errors
//! onto them.
//!
//! | Python exception          | base            | raised for                                         |
//! |---------------------------|-----------------|----------------------------------------------------|
//! | `dcarc.ScenarioError`     | `ValueError`    | `dcarc_sim::scenario::ScenarioError` (parse, field rule, wrong kind of file) |
//! | `dcarc.SimulationError`   | `RuntimeError`  | a run that stopped early (`summary.json` `status` ≠ `"completed"`) or could not start |
//! | `dcarc.InternalError`     | `RuntimeError`  | a Rust panic caught at the boundary (a bug in dcarc) |
//! | `OSError` (`FileNotFoundError`, …) | —      | a scenario file that cannot be read                 |

use dcarc_sim::scenario::ScenarioError as SimScenarioError;
use pyo3::exceptions::{PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyType;
use std::path::Path;

pyo3::create_exception!(
    dcarc,
    ScenarioError,
    PyValueError,
    "A scenario was refused: the same strict validation and message as the CLI.\n\n\
Attributes:\n\
    key_path: the dotted key path of the offending field (``controller.k``,\n\
        ``plant.box.\"link2.m\"``), or None when the error is about the whole document.\n\
    value: the offending value as written, or None when not known.\n\
    rule: the rule the value breaks, in words, or None when not known.\n\
    snippet: the line of the file holding the field, with a caret, or None.\n\
    kind: 'parse' (not TOML, or not the schema: wrong type, unknown or missing key),\n\
        'field' (a value breaks a rule) or 'wrong_kind' (a study file, or a scenario\n\
        of another plant kind than the class reads).\n\
    argument: for a controller built from keyword arguments, the argument the error\n\
        is about (``k``, ``theta_min[1]``, ``lambda_``), else None."
);

pyo3::create_exception!(
    dcarc,
    SimulationError,
    PyRuntimeError,
    "A run stopped early (diverged, integrator failure, step budget) or could not start.\n\n\
Attributes:\n\
    result: the RunResult up to where the run got (its summary says why), or None\n\
        when the run could not start."
);

pyo3::create_exception!(
    dcarc,
    InternalError,
    PyRuntimeError,
    "A bug in dcarc: Rust code panicked. The panic was stopped at the boundary, so the\n\
interpreter keeps running; the message quotes the panic. Please report it."
);

/// Adds the exception types to the module, with the attributes of
/// `ScenarioError` and `SimulationError` defaulting to `None` on the class
/// (so an instance raised from Python code has them too).
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    let se: Bound<'_, PyType> = py.get_type::<ScenarioError>();
    for attr in ["key_path", "value", "rule", "snippet", "kind", "argument"] {
        se.setattr(attr, py.None())?;
    }
    m.add("ScenarioError", se)?;
    let sim = py.get_type::<SimulationError>();
    sim.setattr("result", py.None())?;
    m.add("SimulationError", sim)?;
    m.add("InternalError", py.get_type::<InternalError>())?;
    Ok(())
}

/// The Python exception for a refused scenario: `dcarc.ScenarioError` with
/// the key path, value, rule and snippet of a [`dcarc_sim::FieldError`], the
/// key path of a parse error; `OSError` for an unreadable file.
pub fn scenario_error(py: Python<'_>, e: SimScenarioError) -> PyErr {
    let message = e.to_string();
    build_scenario_error(py, e, message, None)
}

/// A `ScenarioError` for a scenario document written from the keyword
/// arguments of `class(...)` (`Controller(**kwargs)`): the message starts with
/// the argument the key path is about (`controller.k` → `k`,
/// `plant.theta_min[1]` → `theta_min[1]`), which is also set as `.argument`;
/// `.key_path` keeps the scenario key. `renamed` maps scenario keys to their
/// Python spelling (`lambda` → `lambda_`).
pub fn argument_error(
    py: Python<'_>,
    e: SimScenarioError,
    class: &str,
    renamed: &[(String, String)],
) -> PyErr {
    let path = match &e {
        SimScenarioError::Parse { path, .. } => Some(path.clone()),
        SimScenarioError::Field(f) => Some(f.path.clone()),
        _ => None,
    };
    let argument = path
        .filter(|p| !p.is_empty() && p != ".")
        .map(|p| argument_of(&p, renamed));
    // The document was written from the arguments: its line numbers and
    // snippets would point into text the caller never saw.
    let what = match &e {
        SimScenarioError::Field(f) => {
            let mut f = f.clone();
            f.snippet = None;
            f.to_string()
        }
        SimScenarioError::Parse { message, .. } => message
            .lines()
            .map(str::trim)
            .filter(|l| {
                !(l.is_empty()
                    || l.starts_with('|')
                    || l.starts_with("TOML parse error")
                    || l.split_once(" |")
                        .is_some_and(|(n, _)| n.trim().parse::<u32>().is_ok()))
            })
            .collect::<Vec<_>>()
            .join(" "),
        other => other.to_string(),
    };
    let message = match &argument {
        Some(a) => format!("{class}(): argument {a}: {what}"),
        None => format!("{class}(): {what}"),
    };
    build_scenario_error(py, e, message, argument)
}

/// The keyword argument a scenario key path came from.
fn argument_of(path: &str, renamed: &[(String, String)]) -> String {
    let mut p = path;
    for table in ["plant.", "controller.", "simulation."] {
        if let Some(rest) = p.strip_prefix(table) {
            p = rest;
            break;
        }
    }
    for (key, py_name) in renamed {
        if let Some(rest) = p.strip_prefix(key.as_str()) {
            if rest.is_empty() || rest.starts_with(['.', '[']) {
                return format!("{py_name}{rest}");
            }
        }
    }
    p.to_string()
}

fn build_scenario_error(
    py: Python<'_>,
    e: SimScenarioError,
    message: String,
    argument: Option<String>,
) -> PyErr {
    let none = || None::<String>;
    let (kind, key_path, value, rule, snippet) = match e {
        SimScenarioError::Parse { path, .. } => {
            let path = (!path.is_empty() && path != ".").then_some(path);
            ("parse", path, none(), none(), none())
        }
        SimScenarioError::Field(f) => (
            "field",
            Some(f.path),
            Some(f.value),
            Some(f.rule),
            f.snippet.filter(|_| argument.is_none()),
        ),
        SimScenarioError::Io(_) => return PyOSError::new_err(message),
        SimScenarioError::WrongKind { .. } | SimScenarioError::WrongPlant { .. } => {
            ("wrong_kind", none(), none(), none(), none())
        }
        _ => ("other", none(), none(), none(), none()),
    };
    let err = ScenarioError::new_err(message);
    let v = err.value(py);
    let set = |name: &str, x: Option<String>| v.setattr(name, x);
    let attrs = set("kind", Some(kind.to_string()))
        .and_then(|()| set("key_path", key_path))
        .and_then(|()| set("value", value))
        .and_then(|()| set("rule", rule))
        .and_then(|()| set("snippet", snippet))
        .and_then(|()| set("argument", argument));
    match attrs {
        Ok(()) => err,
        Err(e) => e,
    }
}

/// The `OSError` subclass of `e` (`FileNotFoundError`, `PermissionError`, …)
/// with a message naming the file and what it was read as.
pub fn io_error(py: Python<'_>, what: &str, path: &Path, e: std::io::Error) -> PyErr {
    let err = PyErr::from(e);
    let msg = format!("cannot read {what} {}: {}", path.display(), err.value(py));
    match err.get_type(py).call1((msg,)) {
        Ok(v) => PyErr::from_value(v),
        Err(e) => e,
    }
}

/// Runs `f` with the GIL released (a long run does not block other Python
/// threads) inside `catch_unwind`: a panic becomes `dcarc.InternalError`
/// quoting the panic's message, never an abort or a `PanicException`.
pub fn guarded<T, F>(py: Python<'_>, what: &str, f: F) -> PyResult<T>
where
    F: FnOnce() -> T + Send,
    T: Send,
{
    let caught = py.detach(|| std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)));
    caught.map_err(|payload| internal_error(what, payload))
}

/// [`guarded`] without releasing the GIL: for short calls (building a
/// controller) and for code that calls back into Python.
pub fn guarded_holding_gil<T, F>(what: &str, f: F) -> PyResult<T>
where
    F: FnOnce() -> T,
{
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(f))
        .map_err(|payload| internal_error(what, payload))
}

/// `dcarc.InternalError` quoting a caught panic's message.
fn internal_error(what: &str, payload: Box<dyn std::any::Any + Send>) -> PyErr {
    let msg = payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "(no message)".to_string());
    InternalError::new_err(format!(
        "internal error in dcarc during {what} (a Rust panic, stopped at the boundary; \
         please report it): {msg}"
    ))
}

/// Panics inside [`guarded`]: exists only so that the tests can show a Rust
/// panic reaching Python as `dcarc.InternalError` (and the interpreter going on).
#[pyfunction]
pub fn _panic_inside_guard(py: Python<'_>) -> PyResult<()> {
    guarded(py, "the panic test", || -> () {
        panic!("deliberate panic of the test hook")
    })
}
