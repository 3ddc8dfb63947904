//! The rules of a single-input scenario and its resolution into a [`Plan`]:
//! one function per table (`plant.rs`, `controller.rs`, `simulation.rs`, with
//! the helpers of [`crate::rules`]), so that every rule names the key, the
//! value and the rule. A scenario that resolves designs and runs without
//! panicking.

mod controller;
mod plant;
mod simulation;

pub use controller::law_reads;

use super::plan::Plan;
use super::scenario::Scenario;
use crate::error::FieldError;
use crate::scenario::{Document, PlantKind, ScenarioError};
use std::path::Path;

impl Scenario {
    /// Parses a single-input document (strictly: key paths, snippets); a
    /// document of another plant kind is refused as such.
    pub fn from_document(doc: &Document) -> Result<Self, ScenarioError> {
        doc.expect(PlantKind::NormalForm)?;
        doc.parse()
    }

    /// Parses and validates a scenario document (the schema, then every rule).
    /// A field error carries the snippet of its line ([`ScenarioError::located`]);
    /// a study file is refused as such ([`ScenarioError::WrongKind`]).
    pub fn from_toml_str(text: &str) -> Result<Self, ScenarioError> {
        let s = Self::from_document(&Document::from_text(text, Path::new("."))?)?;
        s.validate()
            .map_err(|e| ScenarioError::from(e).located(text))?;
        Ok(s)
    }

    /// Reads, parses and validates a scenario file.
    pub fn from_file(path: &Path) -> Result<Self, ScenarioError> {
        let doc = Document::from_file(path)?;
        let s = Self::from_document(&doc)?;
        s.validate()
            .map_err(|e| ScenarioError::from(e).located(&doc.text))?;
        Ok(s)
    }

    /// Checks every rule; the first broken one is returned.
    pub fn validate(&self) -> Result<(), FieldError> {
        self.resolve().map(drop)
    }

    /// Checks every rule and applies every default: one function per table,
    /// each returning its resolved part, in the order plant, reference,
    /// controller, simulation and sensor. The first broken rule is returned.
    pub fn resolve(&self) -> Result<Plan, FieldError> {
        let mut plant = plant::resolve_plant(&self.plant)?;
        plant::check_reference(
            &self.reference,
            &plant,
            &self.controller,
            self.simulation.t_end,
        )?;
        let (controller, input) =
            controller::resolve_controller(&self.controller, &self.plant, &plant)?;
        plant.input = input;
        let (timing, horizon) = simulation::resolve_simulation(
            &self.simulation,
            &self.sensor,
            &self.controller,
            &plant,
            &self.reference,
        )?;
        Ok(Plan {
            name: self.name.clone(),
            description: self.description.clone(),
            plant,
            reference: self.reference.clone(),
            controller,
            timing,
            horizon,
        })
    }

    /// The bound δ the controller is told (what [`PlantPlan::delta`](super::plan::PlantPlan::delta) resolves to).
    pub fn delta(&self) -> f64 {
        plant::spec_delta(&self.plant)
    }
}

impl Plan {
    /// Parses and resolves a single-input document (errors with the snippet
    /// of their key).
    pub fn from_document(doc: &Document) -> Result<Self, ScenarioError> {
        Scenario::from_document(doc)?
            .resolve()
            .map_err(|e| doc.locate(e))
    }

    /// Parses and resolves a scenario document (errors as
    /// [`Scenario::from_toml_str`]'s).
    pub fn from_toml_str(text: &str) -> Result<Self, ScenarioError> {
        Self::from_document(&Document::from_text(text, Path::new("."))?)
    }

    /// Reads, parses and resolves a scenario file.
    pub fn from_file(path: &Path) -> Result<Self, ScenarioError> {
        Self::from_document(&Document::from_file(path)?)
    }
}
