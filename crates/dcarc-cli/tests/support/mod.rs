//! What the end-to-end tests of the `dcarc` binary share: running the
//! binary, the shipped examples, reading its JSON outputs.
//!
//! Each test file declares `mod support;` and uses only some of it.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The `dcarc` binary under test.
pub fn dcarc() -> Command {
    Command::new(env!("CARGO_BIN_EXE_dcarc"))
}

/// `dcarc <args…> <input> --out <out>` (a scenario or a study), run to the end.
pub fn dcarc_on(args: &[&str], input: &Path, out: &Path) -> Output {
    dcarc()
        .args(args)
        .arg(input)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap()
}

/// Panics with the command's stderr unless it succeeded.
pub fn assert_success(o: &Output) {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// `dcarc design --json <scenario>`, which must succeed, as JSON.
pub fn design_json(scenario: &Path) -> serde_json::Value {
    let o = dcarc()
        .args(["design", "--json"])
        .arg(scenario)
        .output()
        .unwrap();
    assert_success(&o);
    serde_json::from_slice(&o.stdout).unwrap()
}

/// The shipped example `examples/<name>`.
pub fn example(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples")
        .join(name)
}

/// The text of the shipped example `examples/<name>`.
pub fn example_text(name: &str) -> String {
    let p = example(name);
    std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// A JSON output file (`summary.json`), which must be valid JSON.
pub fn read_json(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}
