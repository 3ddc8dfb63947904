//! `dcarc schema`, the help texts that point at the file formats, and the
//! messages for a wrong file: a study given to `run`/`design`, a scenario
//! given to `compare`/`sweep`, a typo'd key, an out-of-range array element.

mod support;

use std::path::{Path, PathBuf};
use std::process::Output;
use support::{dcarc, dcarc_on, example, example_text};

fn repo(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(rel)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// `dcarc <args…>`, which must fail; its stderr.
fn fails(args: &[&str], file: &Path) -> String {
    let tmp = tempfile::tempdir().unwrap();
    let o = if args[0] == "design" {
        dcarc().args(args).arg(file).output().unwrap()
    } else {
        dcarc_on(args, file, &tmp.path().join("out"))
    };
    assert!(!o.status.success(), "{args:?} {} succeeded", file.display());
    // A refused file writes nothing.
    assert!(!tmp.path().join("out").exists());
    stderr(&o)
}

#[test]
fn schema_prints_the_shipped_schemas() {
    for (args, file) in [
        (&["schema"][..], "docs/scenario.schema.json"),
        (&["schema", "scenario"][..], "docs/scenario.schema.json"),
        (&["schema", "study"][..], "docs/study.schema.json"),
    ] {
        let o = dcarc().args(args).output().unwrap();
        assert!(o.status.success(), "{}", stderr(&o));
        let shipped = std::fs::read_to_string(repo(file)).unwrap();
        assert!(
            String::from_utf8_lossy(&o.stdout) == shipped,
            "`dcarc {}` differs from {file}",
            args.join(" ")
        );
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(v["$schema"], "http://json-schema.org/draft-07/schema#");
    }
    let o = dcarc().args(["schema", "scenarios"]).output().unwrap();
    assert!(!o.status.success());
    assert!(stderr(&o).contains("study"), "{}", stderr(&o));
}

#[test]
fn help_points_at_the_examples_and_the_reference() {
    for args in [
        &["--help"][..],
        &["run", "--help"][..],
        &["compare", "--help"][..],
        &["sweep", "--help"][..],
        &["design", "--help"][..],
    ] {
        let o = dcarc().args(args).output().unwrap();
        assert!(o.status.success(), "{}", stderr(&o));
        let out = String::from_utf8_lossy(&o.stdout);
        for w in [
            "examples/*.toml",
            "examples/studies",
            "docs/scenarios.md",
            "dcarc schema",
        ] {
            assert!(
                out.contains(w),
                "`dcarc {}` should mention {w}:\n{out}",
                args.join(" ")
            );
        }
        // The files it names exist.
        assert!(repo("docs/scenarios.md").is_file());
        assert!(repo("examples/studies").is_dir());
    }
}

#[test]
fn a_study_given_to_run_or_design_names_compare() {
    let study = example("studies/claim3_noise.toml");
    for args in [&["run"][..], &["design"][..]] {
        let e = fails(args, &study);
        assert!(e.contains("this is a study file"), "{e}");
        assert!(e.contains("use `dcarc compare` (or `dcarc sweep`)"), "{e}");
    }
}

#[test]
fn a_scenario_given_to_compare_or_sweep_names_run() {
    let scenario = example("first_order_dcarc.toml");
    for args in [&["compare"][..], &["sweep"][..]] {
        let e = fails(args, &scenario);
        assert!(e.contains("this is a scenario file"), "{e}");
        assert!(e.contains("use `dcarc run` (or `dcarc design`)"), "{e}");
    }
}

/// The example with `from` replaced by `to`, written to a temporary file.
fn edited_example(dir: &Path, from: &str, to: &str) -> PathBuf {
    let text = example_text("first_order_dcarc.toml");
    assert_eq!(text.matches(from).count(), 1, "`{from}`");
    let p = dir.join("edited.toml");
    std::fs::write(&p, text.replacen(from, to, 1)).unwrap();
    p
}

#[test]
fn a_typo_suggests_the_known_key() {
    let tmp = tempfile::tempdir().unwrap();
    let p = edited_example(tmp.path(), "epsilon =", "epsilonn =");
    for args in [&["run"][..], &["design"][..]] {
        let e = fails(args, &p);
        assert!(
            e.contains("unknown field `epsilonn` in [controller]; did you mean `epsilon`?"),
            "{e}"
        );
        // The caret is under the key.
        let lines: Vec<&str> = e.lines().collect();
        let i = lines.iter().position(|l| l.contains('^')).expect("a caret");
        let col = lines[i].find('^').unwrap();
        assert!(lines[i - 1][col..].starts_with("epsilonn"), "{e}");
    }
}

#[test]
fn the_caret_is_under_the_offending_element() {
    let tmp = tempfile::tempdir().unwrap();
    let text = example_text("first_order_dcarc.toml");
    let line = text
        .lines()
        .find(|l| l.starts_with("theta_max"))
        .expect("theta_max in the example");
    // The third upper bound becomes a NaN, which the rules refuse.
    let values: Vec<&str> = line
        .split_once('[')
        .unwrap()
        .1
        .trim_end_matches(']')
        .split(',')
        .map(str::trim)
        .collect();
    assert!(values.len() >= 3, "{line}");
    let mut bad = values.clone();
    bad[2] = "nan";
    let new_line = format!("theta_max = [{}]", bad.join(", "));
    let p = edited_example(tmp.path(), line, &new_line);
    let e = fails(&["design"], &p);
    assert!(e.contains("plant.theta_max[2] = NaN"), "{e}");
    let lines: Vec<&str> = e.lines().collect();
    let i = lines.iter().position(|l| l.contains('^')).expect("a caret");
    let col = lines[i].find('^').unwrap();
    assert_eq!(lines[i].matches('^').count(), 3, "{e}");
    assert!(lines[i - 1].ends_with(&new_line), "{e}");
    assert_eq!(&lines[i - 1][col..col + 3], "nan", "{e}");
}
