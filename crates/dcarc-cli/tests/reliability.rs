//! Reliability of `dcarc run` end to end: a diverging run exits non-zero but
//! leaves a complete, valid output (summary with status "diverged", a
//! trajectory whose every line is complete); the same scenario and seed give
//! bit-identical outputs on every run.

mod support;

use std::path::{Path, PathBuf};
use std::process::Output;
use support::{assert_success, dcarc_on, example_text, read_json};

fn run(scenario: &Path, out: &Path) -> Output {
    dcarc_on(&["run", "--quiet"], scenario, out)
}

/// The sampled example (noise, quantisation, random disturbance, φ_d table,
/// input limits) with a divergence bound the reference crosses (|y_d| reaches 1.3).
fn diverging_scenario(dir: &Path) -> PathBuf {
    let text = example_text("first_order_dcarc_sampled.toml").replace(
        "output_interval = 0.002",
        "output_interval = 0.002\ndivergence_bound = 0.5",
    );
    assert!(text.contains("divergence_bound = 0.5"));
    let p = dir.join("diverging.toml");
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn a_diverging_run_exits_non_zero_and_leaves_valid_complete_output() {
    let tmp = tempfile::tempdir().unwrap();
    let scn = diverging_scenario(tmp.path());
    let out = tmp.path().join("out");
    let o = run(&scn, &out);
    let stderr = String::from_utf8_lossy(&o.stderr);
    // (exit status 4: a failed run)
    assert_eq!(o.status.code(), Some(4), "{stderr}");
    assert!(stderr.contains("diverged at t = "), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    // The directory was committed (nothing partial is left beside it).
    let names: Vec<String> = std::fs::read_dir(tmp.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(
        names.iter().all(|n| !n.contains("partial")),
        "partial output left: {names:?}"
    );
    for f in ["trajectory.csv", "summary.json", "plot.png", "plot.svg"] {
        assert!(out.join(f).is_file(), "{f} missing");
    }

    let s = read_json(&out.join("summary.json"));
    assert_eq!(s["status"], "diverged");
    let err = s["error"].as_str().expect("error message");
    assert!(
        err.contains("diverged at t = ") && err.contains("0.5"),
        "{err}"
    );
    // The time in the message, to compare with the trajectory.
    let t_div: f64 = err["simulation diverged at t = ".len()..]
        .split(':')
        .next()
        .unwrap()
        .trim()
        .parse()
        .unwrap_or_else(|e| panic!("{err}: {e}"));

    // trajectory.csv: a header, then only complete rows of finite numbers
    // (the last column is the status word), ending with a newline.
    let csv = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    assert!(csv.ends_with('\n'), "last line incomplete");
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header[0], "t");
    assert_eq!(*header.last().unwrap(), "status");
    let mut rows = 0;
    let mut last_t = f64::NEG_INFINITY;
    for (i, line) in lines.enumerate() {
        let fields: Vec<&str> = line.split(',').collect();
        assert_eq!(fields.len(), header.len(), "line {}: {line}", i + 2);
        for (name, v) in header.iter().zip(&fields).take(header.len() - 1) {
            let x: f64 = v
                .parse()
                .unwrap_or_else(|_| panic!("line {}: {name} = {v:?}", i + 2));
            assert!(x.is_finite(), "line {}: {name} = {v}", i + 2);
        }
        assert!(
            ["ok", "saturated", "fault"].contains(fields.last().unwrap()),
            "{line}"
        );
        let t: f64 = fields[0].parse().unwrap();
        assert!(t > last_t && t < t_div, "line {}: t = {t}", i + 2);
        last_t = t;
        rows += 1;
    }
    assert!(rows > 10, "only {rows} rows");
}

/// Copies `name` to `dir` (edited by `edit`) and runs it into `dir/{outs}`.
fn run_copies(
    dir: &Path,
    name: &str,
    edit: impl Fn(String) -> String,
    outs: &[&str],
) -> Vec<PathBuf> {
    let scn = dir.join(name);
    std::fs::write(&scn, edit(example_text(name))).unwrap();
    outs.iter()
        .map(|o| {
            let out = dir.join(o);
            assert_success(&run(&scn, &out));
            out
        })
        .collect()
}

/// `summary.json` without the one field that measures the machine, not the
/// run (`run.wall_time_s`).
fn summary_without_wall_time(dir: &Path) -> serde_json::Value {
    let mut v = read_json(&dir.join("summary.json"));
    let run = v["run"].as_object_mut().expect("run present");
    assert!(run.remove("wall_time_s").is_some());
    v
}

/// Same scenario + seed ⇒ bit-identical trajectory (CSV bytes, with every
/// float printed in full precision), summary and plots. Sampled mode with
/// Gaussian noise, quantisation, a random smooth disturbance and a φ_d
/// table; continuous mode with the adaptive integrator.
/// (Independence of the number of threads is checked by
/// `compare_writes_every_run_and_is_independent_of_threads` in compare.rs.)
#[test]
fn same_scenario_and_seed_give_bit_identical_outputs() {
    for name in ["first_order_dcarc_sampled.toml", "first_order_dcarc.toml"] {
        let tmp = tempfile::tempdir().unwrap();
        let outs = run_copies(tmp.path(), name, |s| s, &["a", "b"]);
        let (a, b) = (&outs[0], &outs[1]);
        for f in ["trajectory.csv", "plot.svg", "plot.png"] {
            let (x, y) = (
                std::fs::read(a.join(f)).unwrap(),
                std::fs::read(b.join(f)).unwrap(),
            );
            assert!(x.len() > 1000, "{name}: {f} nearly empty");
            assert!(x == y, "{name}: {f} differs between two runs");
        }
        assert_eq!(
            summary_without_wall_time(a),
            summary_without_wall_time(b),
            "{name}: summary.json differs"
        );
    }
}

/// The seed is what makes the noise: another seed changes the trajectory
/// (so the test above compares runs that do depend on random numbers).
#[test]
fn another_seed_gives_another_trajectory() {
    let name = "first_order_dcarc_sampled.toml";
    let (tmp, tmp2) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let a = &run_copies(tmp.path(), name, |s| s, &["a"])[0];
    let c = &run_copies(
        tmp2.path(),
        name,
        |s| {
            assert!(s.contains("seed = 42"), "the sensor seed");
            s.replace("seed = 42", "seed = 43")
        },
        &["c"],
    )[0];
    let (x, y) = (
        std::fs::read(a.join("trajectory.csv")).unwrap(),
        std::fs::read(c.join("trajectory.csv")).unwrap(),
    );
    assert!(!x.is_empty() && !y.is_empty());
    assert!(x != y, "the sensor seed has no effect");
}
