//! `dcarc._dcarc`: the Rust extension behind the Python package `dcarc`
//! (python/dcarc/__init__.py re-exports it).
//!
//! Every function here is a thin layer over the code the `dcarc` command-line
//! tool runs — nothing is re-implemented:
//!
//! | Python                           | Rust (what the CLI calls)                                   |
//! |----------------------------------|-------------------------------------------------------------|
//! | `Scenario.from_toml`, `load_scenario` | `dcarc_sim::Plan::from_text` (reads `[plant] kind` once) + `dcarc_sim::Setup::from_plan`, the one entry for every plant kind |
//! | `Scenario.design()`              | `dcarc_cli::report::Report::design_report` through `with_report` (`dcarc design --json`) |
//! | `Scenario.run()`                 | `dcarc_sim::Designed::simulate` through `dcarc_cli::report::with_report`, recorded by `dcarc_sim::sim::Recording`; summary by `dcarc_cli::run::Summary::new` (`summary.json`) |
//! | `compare(study_path)`            | `dcarc_sim::study::Study::from_file`, `compare_jobs`, `run_jobs`, `summarize` (`dcarc compare`'s results.csv, summary.csv) |
//! | `Scenario.controller()`, `Controller(**kwargs)` | the `dcarc::Controller` of `Setup::from_plan` (kwargs: a scenario document through `Plan::from_text`); `step`/`evaluate` = `dcarc::SampledControl::step`/`evaluate` |
//! | `ArmController`, `Scenario.controller()` of a manipulator | the `dcarc::arm::ArmController` of `Setup::from_plan` (kwargs: the same); `step`/`evaluate` = `SampledControl::step`/`evaluate` |
//! | `Scenario.reference(t)`          | the setup's `Reference::eval` / `ArmReference::eval` (what the loops read) |
//! | `ScenarioError`                  | `dcarc_sim::scenario::ScenarioError` (a `FieldError`'s path, value, rule) |
//!
//! | file | what |
//! |---|---|
//! | `scenario.rs` | `Scenario`, `load_scenario` |
//! | `result.rs` | `RunResult` |
//! | `study.rs` | `compare`, `Table`, `StudyResult` |
//! | `controller/` | `Controller`, `ArmController` |
//! | `errors.rs` | the exceptions, the mapping of Rust errors onto them, the panic guard |
//! | `args.rs` | Python arguments into Rust buffers and TOML values |
//! | `convert.rs` | Rust values out: JSON as a dict, numpy arrays, pandas DataFrames |
//!
//! Panics: every call into the simulation crates goes through
//! [`errors::guarded`], which runs it with the GIL released inside
//! `std::panic::catch_unwind` and turns a panic into `dcarc.InternalError`
//! (a `RuntimeError`), so `except Exception` catches it and the interpreter
//! keeps running. pyo3 itself would turn a panic escaping a method into
//! `pyo3_runtime.PanicException`, a `BaseException` that `except Exception`
//! does not catch; [`errors::guarded`] keeps that for code outside the
//! guarded calls (argument conversion, building numpy arrays), which does not
//! panic on user input.
#![deny(missing_docs)]

pub mod args;
pub mod controller;
pub mod convert;
pub mod errors;
pub mod result;
pub mod scenario;
pub mod study;

use pyo3::prelude::*;

/// The extension module `dcarc._dcarc`.
#[pymodule]
fn _dcarc(m: &Bound<'_, PyModule>) -> PyResult<()> {
    errors::register(m)?;
    m.add_class::<scenario::Scenario>()?;
    m.add_class::<controller::Controller>()?;
    m.add_class::<controller::ArmController>()?;
    m.add_class::<result::RunResult>()?;
    m.add_class::<study::Table>()?;
    m.add_class::<study::StudyResult>()?;
    m.add_function(wrap_pyfunction!(study::compare, m)?)?;
    m.add_function(wrap_pyfunction!(scenario::load_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(errors::_panic_inside_guard, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
