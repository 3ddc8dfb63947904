//! `dcarc schema`: the JSON Schema of scenario or study files, generated
//! from the file types of `dcarc-sim` (the same text as the shipped
//! `docs/scenario.schema.json` and `docs/study.schema.json`).

use dcarc_sim::schema::{scenario_schema, study_schema, to_pretty_json};

/// Which kind of file a schema describes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum SchemaKind {
    /// A scenario file (`dcarc run`, `dcarc design`).
    Scenario,
    /// A study file (`dcarc compare`, `dcarc sweep`).
    Study,
}

/// The schema of `kind` as pretty JSON with a final newline.
pub fn schema_text(kind: SchemaKind) -> String {
    to_pretty_json(&match kind {
        SchemaKind::Scenario => scenario_schema(),
        SchemaKind::Study => study_schema(),
    })
}

/// Prints the schema of `kind` to standard output.
pub fn print_schema(kind: SchemaKind) -> anyhow::Result<()> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    out.write_all(schema_text(kind).as_bytes())?;
    out.flush()?;
    Ok(())
}
