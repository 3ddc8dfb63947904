//! A scenario document, read once: its text, its TOML table, the directory
//! its relative paths start from, and its plant kind. This is the one place
//! the `[plant] kind` tag is read; every loader (the CLI, the studies, the
//! Python package) goes through [`Document`] and hands it to its kind.

use super::{file_kind, parse_toml, FileKind, ScenarioError};
use crate::error::FieldError;
use std::path::{Path, PathBuf};

/// The plant kinds a scenario can describe, named by `[plant] kind`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum PlantKind {
    /// A single-input plant in normal form ((1), (22); with first-order
    /// input dynamics (43)): `kind = "normal_form"`, the default when the key
    /// is absent.
    NormalForm,
    /// An n-joint serial arm (R1): `kind = "manipulator"`.
    Manipulator,
}

impl PlantKind {
    /// Every kind, in the order the messages list them.
    pub const ALL: [PlantKind; 2] = [PlantKind::NormalForm, PlantKind::Manipulator];

    /// The value of `[plant] kind`.
    pub fn tag(self) -> &'static str {
        match self {
            PlantKind::NormalForm => "normal_form",
            PlantKind::Manipulator => "manipulator",
        }
    }

    /// The kind in words, for messages.
    pub fn describe(self) -> &'static str {
        match self {
            PlantKind::NormalForm => "a single-input scenario (a plant in normal form)",
            PlantKind::Manipulator => "a manipulator scenario",
        }
    }

    /// The kind a `[plant] kind` value names (`None`: the key is absent).
    fn of(tag: Option<&toml::Value>) -> Result<Self, FieldError> {
        let expected = || {
            Self::ALL
                .iter()
                .map(|k| format!("\"{}\"", k.tag()))
                .collect::<Vec<_>>()
                .join(" or ")
        };
        match tag {
            None => Ok(PlantKind::NormalForm),
            Some(toml::Value::String(s)) => {
                Self::ALL.into_iter().find(|k| k.tag() == s).ok_or_else(|| {
                    FieldError::new(
                        "plant.kind",
                        format!("{s:?}"),
                        format!(
                            "unknown plant kind: expected {} (without the key: \"normal_form\")",
                            expected()
                        ),
                    )
                })
            }
            Some(v) => Err(FieldError::new(
                "plant.kind",
                v.to_string(),
                format!("must be a string: {}", expected()),
            )),
        }
    }
}

/// A scenario document read once.
#[derive(Debug, Clone)]
pub struct Document {
    /// The text as read (error snippets point into it).
    pub text: String,
    /// The parsed TOML.
    pub table: toml::Table,
    /// The directory relative paths in the document (a URDF) start from.
    pub base: PathBuf,
    /// The plant kind the document describes.
    pub kind: PlantKind,
    /// The text was generated (a study's run), not written by the user: its
    /// rule errors carry no snippet, which would point at no line of the
    /// user's files.
    pub generated: bool,
}

impl Document {
    /// Reads a scenario file; its relative paths start from its directory.
    pub fn from_file(path: &Path) -> Result<Self, ScenarioError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| ScenarioError::Io(format!("{}: {e}", path.display())))?;
        let base = path
            .parent()
            .map_or_else(|| PathBuf::from("."), Path::to_path_buf);
        Self::from_text(text, &base)
    }

    /// Parses a scenario document whose relative paths start from `base`. A
    /// TOML error names its line; a study file is refused as such
    /// ([`ScenarioError::WrongKind`]); a `[plant] kind` that names no kind is
    /// refused at `plant.kind`.
    pub fn from_text(text: impl Into<String>, base: &Path) -> Result<Self, ScenarioError> {
        let text = text.into();
        let table: toml::Table = parse_toml(&text)?;
        if !table.contains_key("plant") && file_kind(&text) == Some(FileKind::Study) {
            return Err(ScenarioError::WrongKind {
                found: FileKind::Study,
            });
        }
        let kind = Self::kind_of(&table).map_err(|e| e.located(&text))?;
        Ok(Self {
            text,
            table,
            base: base.to_path_buf(),
            kind,
            generated: false,
        })
    }

    /// A document generated for a scenario of `kind` (a study's run, whose
    /// kind its base named): parsed like any other, its errors without snippets.
    pub fn generated(text: String, base: &Path, kind: PlantKind) -> Self {
        let table = text.parse().unwrap_or_default();
        Self {
            text,
            table,
            base: base.to_path_buf(),
            kind,
            generated: true,
        }
    }

    /// The plant kind a parsed document's `[plant] kind` names (absent: the
    /// single-input normal form).
    pub fn kind_of(table: &toml::Table) -> Result<PlantKind, ScenarioError> {
        let tag = table.get("plant").and_then(|p| p.get("kind"));
        PlantKind::of(tag).map_err(ScenarioError::from)
    }

    /// A rule broken in this document, with the snippet of its key (none for
    /// a generated document).
    pub fn locate(&self, e: impl Into<ScenarioError>) -> ScenarioError {
        let e = e.into();
        if self.generated {
            e
        } else {
            e.located(&self.text)
        }
    }

    /// Refuses a document of another kind than `kind`.
    pub fn expect(&self, kind: PlantKind) -> Result<(), ScenarioError> {
        if self.kind == kind {
            Ok(())
        } else {
            Err(ScenarioError::WrongPlant {
                found: self.kind,
                expected: kind,
            })
        }
    }

    /// The document parsed into a kind's file type, strictly (key paths,
    /// snippets, the closest known key).
    pub fn parse<T: serde::de::DeserializeOwned>(&self) -> Result<T, ScenarioError> {
        parse_toml(&self.text)
    }

    /// `true` if `[table]` has the key `key` (as the user wrote it).
    pub fn has(&self, table: &str, key: &str) -> bool {
        self.table
            .get(table)
            .and_then(|t| t.as_table())
            .is_some_and(|t| t.contains_key(key))
    }
}
