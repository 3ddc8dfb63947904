//! Keyword arguments as a scenario document: `Controller(**kwargs)` and
//! `ArmController(**kwargs)` write their arguments into the tables of a
//! scenario file and design it through the one entry for every plant kind
//! (`dcarc_sim::Plan::from_text`, then `Setup::from_plan`), so every rule and
//! message is the scenario file's (docs/scenarios.md), with the argument named
//! (`errors::argument_error`).

use crate::args::{dict_to_table, type_name};
use crate::errors::{argument_error, guarded_holding_gil};
use dcarc_sim::{Plan, PlantKind, ScenarioError, Setup};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::Path;

/// The `[plant]` keys of a single-input scenario that a controller built from
/// keyword arguments takes (what it knows of the plant, and `x0`).
const SISO_PLANT_KEYS: &[&str] = &[
    "order",
    "regressor",
    "theta_min",
    "theta_max",
    "delta",
    "x0",
    "units",
];

/// The `[plant]` keys of a manipulator scenario (every key of the table).
const ARM_PLANT_KEYS: &[&str] = &[
    "urdf",
    "tip",
    "joint",
    "gravity",
    "q0",
    "dq0",
    "theta",
    "randomize",
    "nominal",
    "theta_min",
    "theta_max",
    "box_relative",
    "box",
    "friction",
    "rotor_inertia",
    "payload",
    "disturbance",
    "delta",
    "joint_ranges",
];

/// Keyword arguments sorted into the tables of a scenario document.
pub(super) struct KwargsDoc {
    class: &'static str,
    rest: toml::Table,
    tables: toml::Table,
    /// Python spellings of keys that differ from the scenario's
    /// (`lambda_` → `lambda`), for messages.
    renamed: Vec<(String, String)>,
    callables: Vec<(String, Py<PyAny>)>,
}

impl KwargsDoc {
    fn new(
        py: Python<'_>,
        class: &'static str,
        kwargs: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let mut callables = Vec::new();
        let plain = PyDict::new(py);
        if let Some(k) = kwargs {
            for (key, v) in k.iter() {
                let name: String = key.extract()?;
                if v.is_callable() && !v.hasattr("tolist")? {
                    callables.push((name, v.unbind()));
                } else {
                    plain.set_item(name, v)?;
                }
            }
        }
        let mut rest = dict_to_table(&plain, "")?;
        let mut renamed = Vec::new();
        if let Some(v) = rest.remove("lambda_") {
            rest.insert("lambda".into(), v);
            renamed.push(("lambda".to_string(), "lambda_".to_string()));
        }
        Ok(Self {
            class,
            rest,
            tables: toml::Table::new(),
            renamed,
            callables,
        })
    }

    /// Removes the callable given for `key`, if any. Another callable
    /// argument is refused.
    fn take_callable(&mut self, key: &str) -> PyResult<Option<Py<PyAny>>> {
        let mut found = None;
        for (name, f) in std::mem::take(&mut self.callables) {
            if name == key {
                found = Some(f);
            } else {
                return Err(PyTypeError::new_err(format!(
                    "{}(): argument {name}: a callable is accepted only for regressor",
                    self.class
                )));
            }
        }
        Ok(found)
    }

    /// Moves the arguments into `[plant]` (the keys `plant_keys`), `[reference]`
    /// (the `reference` argument), `[simulation]` (`sample_period` and `sim_keys`)
    /// and `[controller]` (everything else).
    fn route(&mut self, plant_keys: &[&str], sim_keys: &[&str]) -> PyResult<()> {
        let rest = std::mem::take(&mut self.rest);
        let mut sim = toml::Table::new();
        for (k, v) in rest {
            if k == "reference" {
                match v {
                    toml::Value::Table(t) => {
                        self.tables
                            .insert("reference".into(), toml::Value::Table(t));
                    }
                    _ => {
                        return Err(PyTypeError::new_err(format!(
                            "{}(): argument reference: expected a dict (a [reference] table)",
                            self.class
                        )))
                    }
                }
            } else if plant_keys.contains(&k.as_str()) {
                self.table("plant").insert(k, v);
            } else if k == "sample_period" || k == "t_end" || sim_keys.contains(&k.as_str()) {
                sim.insert(k, v);
            } else {
                self.table("controller").insert(k, v);
            }
        }
        let sampled = sim.contains_key("sample_period");
        let t_end = match sim.get("sample_period").and_then(|v| v.as_float()) {
            Some(ts) if ts.is_finite() && ts > 0.0 => (1000.0 * ts).max(1.0),
            _ => 1.0,
        };
        let t_end = sim.remove("t_end").unwrap_or(toml::Value::Float(t_end));
        sim.insert(
            "mode".into(),
            toml::Value::String(if sampled { "sampled" } else { "continuous" }.into()),
        );
        sim.insert("t_end".into(), t_end);
        self.tables
            .insert("simulation".into(), toml::Value::Table(sim));
        self.table("controller");
        Ok(())
    }

    /// The table `name`, created empty if absent.
    fn table(&mut self, name: &str) -> &mut toml::Table {
        let v = self
            .tables
            .entry(name.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        match v {
            toml::Value::Table(t) => t,
            _ => unreachable!("only tables are inserted at the top level"),
        }
    }

    /// Sets `[reference]` to `make()` when the caller gave none.
    fn default_reference(&mut self, make: impl FnOnce() -> toml::Table) {
        if !self.tables.contains_key("reference") {
            self.tables
                .insert("reference".into(), toml::Value::Table(make()));
        }
    }

    /// The document's text.
    fn finish(&mut self) -> String {
        let mut doc = std::mem::take(&mut self.tables);
        doc.insert(
            "name".into(),
            toml::Value::String(format!("{}(**kwargs)", self.class)),
        );
        toml::to_string(&doc).unwrap_or_default()
    }

    /// Designs the document as `dcarc run` designs a scenario file, through
    /// the one entry for every plant kind (`Plan::from_text`, which reads
    /// `[plant] kind`, then `Setup::from_plan`); relative paths start at
    /// `base`. A refusal is a `ScenarioError` naming the argument.
    pub(super) fn design(&mut self, py: Python<'_>, base: &Path) -> PyResult<Setup> {
        let text = self.finish();
        guarded_holding_gil("building the controller", || {
            Plan::from_text(&text, base).and_then(Setup::from_plan)
        })?
        .map_err(|e| argument_error(py, e, self.class, &self.renamed))
    }

    /// The refusal of a designed setup of another plant kind than the class
    /// drives (`expected`).
    pub(super) fn wrong_plant(&self, py: Python<'_>, setup: &Setup, expected: PlantKind) -> PyErr {
        let e = ScenarioError::WrongPlant {
            found: setup.kind(),
            expected,
        };
        argument_error(py, e, self.class, &self.renamed)
    }
}

/// A Python callable given as `regressor`, with the number of parameters p.
pub(super) type Callback = (Py<PyAny>, usize);

/// The document of `Controller(**kwargs)`: the `[plant]` keys a single-input
/// controller knows (`order` default 1, `x0` default zeros, the true θ the
/// resolver needs set to the box midpoint), `[simulation]`, `[reference]`
/// (default constant 0) and `[controller]`. A Python callable given as
/// `regressor` is returned with p (the length of `theta_min`), and the
/// document gets a stand-in catalogue of p constant terms.
pub(super) fn siso_document(
    py: Python<'_>,
    kwargs: Option<&Bound<'_, PyDict>>,
) -> PyResult<(KwargsDoc, Option<Callback>)> {
    let mut doc = KwargsDoc::new(py, "Controller", kwargs)?;
    let callback = doc.take_callable("regressor")?;
    doc.route(SISO_PLANT_KEYS, &[])?;
    let plant = doc.table("plant");
    plant.entry("order").or_insert(toml::Value::Integer(1));
    let p = plant
        .get("theta_min")
        .and_then(|v| v.as_array())
        .map_or(0, |a| a.len());
    if let Some(cb) = &callback {
        if !cb.bind(py).is_callable() {
            return Err(PyTypeError::new_err(format!(
                "regressor: expected a list of catalogue terms or a callable phi(x), got {}",
                type_name(cb.bind(py))
            )));
        }
        let constant = || {
            let mut t = toml::Table::new();
            t.insert("kind".into(), toml::Value::String("constant".into()));
            toml::Value::Table(t)
        };
        plant.insert(
            "regressor".into(),
            toml::Value::Array((0..p).map(|_| constant()).collect()),
        );
    }
    // The true θ does not reach the controller; the resolver needs one.
    if !plant.contains_key("theta") {
        if let Some(mid) = midpoint(plant) {
            plant.insert("theta".into(), mid);
        }
    }
    if !plant.contains_key("x0") {
        let n = plant
            .get("order")
            .and_then(|v| v.as_integer())
            .unwrap_or(1)
            .clamp(1, 64);
        plant.insert(
            "x0".into(),
            toml::Value::Array((0..n).map(|_| toml::Value::Float(0.0)).collect()),
        );
    }
    if callback.is_some() {
        let dp = doc
            .tables
            .get("controller")
            .and_then(|c| c.get("delta_phi"))
            .and_then(|v| v.as_str().map(str::to_string));
        if dp.as_deref() == Some("catalogue") {
            return Err(PyValueError::new_err(
                "delta_phi = \"catalogue\" needs the closed-form bounds of catalogue terms; \
                 with a Python regressor use \"computed\" (from φ(x), φ_d and the box) or \
                 \"constant\" with delta_phi_value",
            ));
        }
    }
    doc.default_reference(|| {
        let mut t = toml::Table::new();
        t.insert("kind".into(), toml::Value::String("constant".into()));
        t.insert("value".into(), toml::Value::Float(0.0));
        t
    });
    Ok((doc, callback.map(|c| (c, p))))
}

/// The document of `ArmController(**kwargs)`: every `[plant]` key (with
/// `kind = "manipulator"`), `[simulation]` (also `substeps`), `[reference]`
/// (default: hold every joint of the URDF, read relative to `base`, at 0) and
/// `[controller]`.
pub(super) fn arm_document(
    py: Python<'_>,
    base: &Path,
    kwargs: Option<&Bound<'_, PyDict>>,
) -> PyResult<KwargsDoc> {
    let mut doc = KwargsDoc::new(py, "ArmController", kwargs)?;
    doc.take_callable("")?;
    doc.route(ARM_PLANT_KEYS, &["substeps"])?;
    doc.table("plant")
        .insert("kind".into(), toml::Value::String("manipulator".into()));
    let plant = doc.table("plant").clone();
    let n = guarded_holding_gil("reading the URDF", move || {
        dcarc_sim::arm::resolve::plant_joints(&plant, base, dcarc_sim::arm::urdf::load)
    })?
    .unwrap_or(1);
    doc.default_reference(|| hold_reference(n));
    Ok(doc)
}

/// The midpoint of `theta_min`/`theta_max` when both are equal-length arrays
/// of numbers.
fn midpoint(plant: &toml::Table) -> Option<toml::Value> {
    let num = |v: &toml::Value| v.as_float().or_else(|| v.as_integer().map(|i| i as f64));
    let lo = plant.get("theta_min")?.as_array()?;
    let hi = plant.get("theta_max")?.as_array()?;
    if lo.len() != hi.len() {
        return None;
    }
    let mid = lo
        .iter()
        .zip(hi)
        .map(|(a, b)| Some(toml::Value::Float(0.5 * (num(a)? + num(b)?))))
        .collect::<Option<Vec<_>>>()?;
    Some(toml::Value::Array(mid))
}

/// A `[reference]` that holds every joint at 0.
fn hold_reference(n: usize) -> toml::Table {
    let mut joint = toml::Table::new();
    joint.insert("kind".into(), toml::Value::String("constant".into()));
    joint.insert("value".into(), toml::Value::Float(0.0));
    let mut t = toml::Table::new();
    t.insert("kind".into(), toml::Value::String("per_joint".into()));
    t.insert(
        "joints".into(),
        toml::Value::Array((0..n).map(|_| toml::Value::Table(joint.clone())).collect()),
    );
    t
}
