//! The rules of a manipulator scenario and its resolution into an
//! [`ArmPlan`]: one function per table, with the helpers of
//! [`crate::rules`], so that every rule names the key, the value and the
//! rule, as for single-input scenarios. A name that is not a parameter (or
//! a frame) gets the closest known one ("did you mean").
//!
//! | file | table |
//! |---|---|
//! | `model.rs` | the model: the URDF (through the given loader) or the inline joint |
//! | `plant.rs`, `payload.rs` | `[plant]`: the parameters, the box, the truth, the payload |
//! | `controller.rs` | `[controller]`: the law-keys rules and the law-tagged plan |
//! | `simulation.rs` | `[simulation]`, `[sensor]` |
//! | `values.rs` | names, per-entry values and gains as the file writes them |

mod controller;
mod model;
mod payload;
mod plant;
mod simulation;
mod values;

pub use controller::law_reads;
pub use model::{LoadedModel, UrdfLoader, UrdfRequest};
pub use payload::PAYLOAD_NAMES;

use super::plan::ArmPlan;
use super::reference::{self, ArmReference, JointTargets};
use super::scenario::{ArmPlantSpec, ArmScenario};
use crate::error::FieldError;
use crate::scenario::{Document, PlantKind, ScenarioError};
use std::path::Path;

impl ArmScenario {
    /// Resolves the scenario, reading a URDF relative to `base` (the
    /// directory of the scenario file) with `urdf`.
    pub fn resolve(&self, base: &Path, urdf: UrdfLoader) -> Result<ArmPlan, FieldError> {
        let t_end = self.simulation.t_end;
        let loaded = model::load_model(&self.plant, base, urdf)?;
        let n = loaded.model.joints_of();
        let plant = plant::resolve_plant(&self.plant, &loaded, t_end)?;
        reference::validate(&self.reference, n, t_end)?;
        // q(0), q̇(0) default to the reference at 0.
        let r = ArmReference::build(&self.reference, n);
        let mut at0 = JointTargets::new(n);
        r.eval(0.0, &mut at0);
        let mut plant = plant;
        if plant.q0.is_empty() {
            plant.q0 = at0.q.clone();
        }
        if plant.dq0.is_empty() {
            plant.dq0 = at0.dq.clone();
        }
        let controller = controller::resolve_controller(&self.controller, &plant)?;
        let (timing, horizon, settle_bands) =
            simulation::resolve_simulation(self, &plant, &controller, &r)?;
        Ok(ArmPlan {
            name: self.name.clone(),
            description: self.description.clone(),
            model: loaded.model,
            plant,
            reference: self.reference.clone(),
            controller,
            timing,
            horizon,
            settle_bands,
        })
    }
}

impl ArmPlan {
    /// Parses and resolves a manipulator document, loading URDFs with `urdf`
    /// (relative to the document's directory). Errors carry the snippet of
    /// their key ([`ScenarioError::located`]); a document of another plant
    /// kind is refused as such.
    pub fn from_document_with(doc: &Document, urdf: UrdfLoader) -> Result<Self, ScenarioError> {
        doc.expect(PlantKind::Manipulator)?;
        let s: ArmScenario = doc.parse()?;
        s.resolve(&doc.base, urdf).map_err(|e| doc.locate(e))
    }
}

/// Parses and resolves a manipulator scenario document; `base` is the
/// directory URDF paths are relative to (errors as
/// [`ArmPlan::from_document_with`]'s).
pub fn plan_from_str(text: &str, base: &Path, urdf: UrdfLoader) -> Result<ArmPlan, ScenarioError> {
    ArmPlan::from_document_with(&Document::from_text(text, base)?, urdf)
}

/// The number of joints the model of a manipulator `[plant]` table has (its
/// URDF read relative to `base`, or 1 for an inline joint), for callers that
/// build a document around a plant and need a reference of the right size
/// (the Python `ArmController(**kwargs)`). `None` when the table does not
/// load: the full [`ArmPlan::from_document_with`] of the document then reports why, with
/// its key path.
pub fn plant_joints(plant: &toml::Table, base: &Path, urdf: UrdfLoader) -> Option<usize> {
    let spec: ArmPlantSpec = toml::Value::Table(plant.clone()).try_into().ok()?;
    model::load_model(&spec, base, urdf)
        .ok()
        .map(|m| m.model.joints_of())
}
