//! Python arguments in and out: numbers and vectors read into reused buffers
//! (the hot path of `Controller.step`), keyword arguments written as a
//! scenario document (so that `Controller(**kwargs)` is validated by the
//! scenario resolver, with its rules and messages), and the errors that name
//! the argument.

use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

/// Reads a float or a 1-D float sequence (numpy array, list, tuple) into
/// `buf`, which keeps its capacity between calls.
///
/// The common cases are checked first, without allocating: a Python float,
/// then a contiguous float64 numpy array. Anything else that converts (ints,
/// numpy scalars, lists, other dtypes) goes through the generic conversion.
pub fn read_vec(obj: &Bound<'_, PyAny>, name: &str, buf: &mut Vec<f64>) -> PyResult<()> {
    buf.clear();
    if let Ok(f) = obj.cast::<PyFloat>() {
        buf.push(f.value());
        return Ok(());
    }
    if let Ok(a) = obj.cast::<PyArray1<f64>>() {
        let r = a.try_readonly().map_err(|e| {
            PyValueError::new_err(format!("{name}: the array cannot be read ({e})"))
        })?;
        match r.as_slice() {
            Ok(s) => buf.extend_from_slice(s),
            Err(_) => buf.extend(r.as_array().iter().copied()),
        }
        return Ok(());
    }
    if obj.cast::<PyString>().is_err() {
        if let Ok(v) = obj.extract::<f64>() {
            buf.push(v);
            return Ok(());
        }
        if let Ok(v) = obj.extract::<Vec<f64>>() {
            buf.extend(v);
            return Ok(());
        }
        // A numpy array of another dtype, or of more dimensions.
        if let Ok(a) = obj.call_method0("tolist") {
            if let Ok(v) = a.extract::<Vec<f64>>() {
                buf.extend(v);
                return Ok(());
            }
        }
    }
    Err(PyTypeError::new_err(format!(
        "{name}: expected a float or a 1-D sequence of floats (numpy array, list, tuple), \
         got {}",
        type_name(obj)
    )))
}

/// Checks that an argument read by [`read_vec`] has `expected` entries.
pub fn check_len(name: &str, buf: &[f64], expected: usize, what: &str) -> PyResult<()> {
    if buf.len() == expected {
        Ok(())
    } else {
        Err(PyValueError::new_err(format!(
            "{name}: expected {expected} entries ({what}), got {}",
            buf.len()
        )))
    }
}

/// The Python type name of `obj`, for messages.
pub fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type()
        .name()
        .map_or_else(|_| "?".to_string(), |n| n.to_string())
}

/// A Python value as a TOML value: bool, int, float, str, dict (a table),
/// list or tuple (an array), and anything with a numpy-style ``tolist()``
/// (arrays, numpy scalars). `None` is `Ok(None)`: the key is left out, so
/// the scenario's default applies. `path` names the argument in errors.
pub fn to_toml(obj: &Bound<'_, PyAny>, path: &str) -> PyResult<Option<toml::Value>> {
    if obj.is_none() {
        return Ok(None);
    }
    if let Ok(b) = obj.cast::<PyBool>() {
        return Ok(Some(toml::Value::Boolean(b.is_true())));
    }
    if obj.cast::<PyInt>().is_ok() {
        return match obj.extract::<i64>() {
            Ok(i) => Ok(Some(toml::Value::Integer(i))),
            Err(_) => Err(PyValueError::new_err(format!(
                "{path}: the integer {} does not fit in 64 bits",
                obj.str().map_or_else(|_| "?".into(), |s| s.to_string())
            ))),
        };
    }
    if let Ok(f) = obj.cast::<PyFloat>() {
        return Ok(Some(toml::Value::Float(f.value())));
    }
    if let Ok(s) = obj.cast::<PyString>() {
        return Ok(Some(toml::Value::String(s.to_str()?.to_string())));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        return Ok(Some(toml::Value::Table(dict_to_table(d, path)?)));
    }
    if obj.cast::<PyList>().is_ok() || obj.cast::<PyTuple>().is_ok() {
        let mut items = Vec::new();
        for (i, item) in obj.try_iter()?.enumerate() {
            let p = format!("{path}[{i}]");
            match to_toml(&item?, &p)? {
                Some(v) => items.push(v),
                None => {
                    return Err(PyValueError::new_err(format!(
                        "{p}: None is not allowed inside a list"
                    )))
                }
            }
        }
        return Ok(Some(toml::Value::Array(items)));
    }
    if obj.hasattr("tolist")? {
        let plain = obj.call_method0("tolist")?;
        // A numpy scalar's tolist() is a Python scalar: no infinite recursion.
        if plain.hasattr("tolist")? {
            return Err(PyTypeError::new_err(format!(
                "{path}: cannot use a value of type {}",
                type_name(obj)
            )));
        }
        return to_toml(&plain, path);
    }
    if let Ok(f) = obj.extract::<f64>() {
        return Ok(Some(toml::Value::Float(f)));
    }
    Err(PyTypeError::new_err(format!(
        "{path}: cannot use a value of type {} (expected a number, str, bool, list, dict \
         or numpy array)",
        type_name(obj)
    )))
}

/// A dict with str keys as a TOML table; `None` values are left out.
pub fn dict_to_table(d: &Bound<'_, PyDict>, path: &str) -> PyResult<toml::Table> {
    let mut t = toml::Table::new();
    for (k, v) in d.iter() {
        let key: String = k.extract().map_err(|_| {
            PyTypeError::new_err(format!(
                "{path}: dict keys must be str, got {}",
                type_name(&k)
            ))
        })?;
        let p = if path.is_empty() {
            key.clone()
        } else {
            format!("{path}.{key}")
        };
        if let Some(v) = to_toml(&v, &p)? {
            t.insert(key, v);
        }
    }
    Ok(t)
}
