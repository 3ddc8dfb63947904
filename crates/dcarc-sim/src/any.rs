//! A scenario of any plant kind: the registry of kinds, and the one place the
//! kind read from the document ([`Document::kind`]) picks the kind's loader.
//! Every tool enters here ([`Setup::from_file`]) and then works through
//! [`Designed`] (a `match` on [`Setup`] hands the typed setup to generic code).
//!
//! A new plant kind adds a variant to [`PlantKind`] (`scenario/document.rs`)
//! and to [`Plan`], [`Setup`] and [`AnyRecording`] here; the enums are
//! exhaustive, so the compiler then lists every dispatch that must learn it
//! (here, the studies' step timing, the CLI's reports, the Python package).

use crate::arm::plan::ArmPlan;
use crate::arm::scenario::ArmLawKind;
use crate::arm::{ArmQuantity, ArmSetup};
use crate::kind::Designed;
use crate::plan::Horizon;
use crate::scenario::{Document, PlantKind, ScenarioError};
use crate::sim::Recording;
use crate::siso;
use std::path::Path;

/// A resolved scenario of any kind.
#[derive(Debug, Clone)]
pub enum Plan {
    /// A single-input plant in normal form.
    Siso(Box<siso::Plan>),
    /// A manipulator.
    Arm(Box<ArmPlan>),
}

impl Plan {
    /// Parses and resolves a document with its kind's rules.
    pub fn from_document(doc: &Document) -> Result<Self, ScenarioError> {
        Ok(match doc.kind {
            PlantKind::NormalForm => Plan::Siso(Box::new(siso::Plan::from_document(doc)?)),
            PlantKind::Manipulator => Plan::Arm(Box::new(ArmPlan::from_document(doc)?)),
        })
    }

    /// Reads, parses and resolves a scenario file of any kind.
    pub fn from_file(path: &Path) -> Result<Self, ScenarioError> {
        Self::from_document(&Document::from_file(path)?)
    }

    /// Parses and resolves a scenario document whose relative paths start at `base`.
    pub fn from_text(text: &str, base: &Path) -> Result<Self, ScenarioError> {
        Self::from_document(&Document::from_text(text, base)?)
    }

    /// Designs the plan (a refused design names its key).
    pub fn design(self) -> Result<Setup, ScenarioError> {
        Setup::from_plan(self)
    }

    /// The plant kind.
    pub fn kind(&self) -> PlantKind {
        match self {
            Plan::Siso(_) => PlantKind::NormalForm,
            Plan::Arm(_) => PlantKind::Manipulator,
        }
    }

    /// The single-input plan, if it is one.
    pub fn siso(&self) -> Option<&siso::Plan> {
        match self {
            Plan::Siso(p) => Some(p),
            Plan::Arm(_) => None,
        }
    }

    /// The manipulator plan, if it is one.
    pub fn arm(&self) -> Option<&ArmPlan> {
        match self {
            Plan::Arm(p) => Some(p),
            Plan::Siso(_) => None,
        }
    }

    /// Length of the run, logging and the metrics' windows.
    pub fn horizon(&self) -> &Horizon {
        match self {
            Plan::Siso(p) => &p.horizon,
            Plan::Arm(p) => &p.horizon,
        }
    }
}

/// A designed scenario of any kind.
#[derive(Debug)]
pub enum Setup {
    /// A single-input plant in normal form.
    Siso(Box<siso::Setup>),
    /// A manipulator.
    Arm(Box<ArmSetup>),
}

impl Setup {
    /// Designs a plan of any kind.
    pub fn from_plan(plan: Plan) -> Result<Self, ScenarioError> {
        Ok(match plan {
            Plan::Siso(p) => Setup::Siso(Box::new(siso::Setup::from_plan(*p)?)),
            Plan::Arm(p) => Setup::Arm(Box::new(ArmSetup::from_plan(*p)?)),
        })
    }

    /// Reads, parses, resolves and designs a scenario file of any kind.
    pub fn from_file(path: &Path) -> Result<Self, ScenarioError> {
        Self::from_plan(Plan::from_file(path)?)
    }

    /// The plant kind.
    pub fn kind(&self) -> PlantKind {
        match self {
            Setup::Siso(_) => PlantKind::NormalForm,
            Setup::Arm(_) => PlantKind::Manipulator,
        }
    }

    /// The scenario's name.
    pub fn name(&self) -> &str {
        match self {
            Setup::Siso(s) => s.name(),
            Setup::Arm(s) => s.name(),
        }
    }

    /// Length of the run, logging and the metrics' windows.
    pub fn horizon(&self) -> &Horizon {
        match self {
            Setup::Siso(s) => s.horizon(),
            Setup::Arm(s) => s.horizon(),
        }
    }

    /// The single-input setup, if it is one.
    pub fn siso(&self) -> Option<&siso::Setup> {
        match self {
            Setup::Siso(s) => Some(s),
            Setup::Arm(_) => None,
        }
    }

    /// The manipulator setup, if it is one.
    pub fn arm(&self) -> Option<&ArmSetup> {
        match self {
            Setup::Arm(s) => Some(s),
            Setup::Siso(_) => None,
        }
    }
}

/// The recording of a run of any kind (a study keeps one per controller and
/// condition for its overlay plots).
#[derive(Debug, Clone)]
pub enum AnyRecording {
    /// A single-input run.
    Siso(Recording<siso::Quantity>),
    /// A manipulator run.
    Arm(Recording<ArmQuantity>),
}

/// `true` if a law of the plant kind `kind`, named `law` (the value of
/// `controller.law`), reads the `[controller]` key `key` (the kind's
/// law-keys table); studies drop a base's keys a compared law does not read.
/// An unknown law reads every key (the resolver then names it).
pub fn law_reads(kind: PlantKind, law: &toml::Value, key: &str) -> bool {
    match kind {
        PlantKind::NormalForm => law
            .clone()
            .try_into::<siso::LawKind>()
            .map_or(true, |l| siso::law_reads(l, key)),
        PlantKind::Manipulator => law
            .clone()
            .try_into::<ArmLawKind>()
            .map_or(true, |l| crate::arm::resolve::law_reads(l, key)),
    }
}
