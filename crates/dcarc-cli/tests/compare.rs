//! `dcarc compare`, `sweep` and `merge` end to end: every controller ×
//! condition × seed is present with finite metrics, reports are written,
//! results do not depend on the number of threads, and merged shards equal
//! the unsharded sweep.

mod support;

use std::path::{Path, PathBuf};
use support::{assert_success, dcarc, dcarc_on, example};

/// A small study over the sampled first-order example: five controllers,
/// two conditions, two seeds, one second each.
fn write_study(dir: &Path) -> PathBuf {
    let base = example("first_order_dcarc_sampled.toml");
    let text = format!(
        r#"
name = "small"
description = "test study"
base = {base:?}
seeds = 2
set = {{ "simulation.t_end" = 1.0 }}

[[controllers]]
name = "DCARC"
set = {{ law = "dcarc" }}

[[controllers]]
name = "ARC"
set = {{ law = "arc", phi_d = "online" }}

[[controllers]]
name = "DRC"
set = {{ law = "drc" }}

[[controllers]]
name = "AC"
set = {{ law = "ac", phi_d = "online" }}

[[controllers]]
name = "PID"
set = {{ law = "pid", pid = {{ omega = 20.0 }} }}

[[conditions]]
name = "noise x1"
set = {{ noise_scale = 1.0 }}

[[conditions]]
name = "noise x5 without disturbance"
set = {{ noise_scale = 5.0, disturbance_off = true }}

[claim]
kind = "noise"

[sweep]
metric = "rms_e_final"
axes = [
    {{ name = "gamma_scale", values = [0.0, 1.0, 10.0] }},
    {{ name = "noise_scale", values = [0.0, 2.0] }},
]
"#,
        base = base.display().to_string()
    );
    let p = dir.join("study.toml");
    std::fs::write(&p, text).unwrap();
    p
}

fn run(args: &[&str], study: &Path, out: &Path) {
    let o = dcarc_on(&[args, &["--quiet"]].concat(), study, out);
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

#[test]
fn compare_writes_every_run_and_is_independent_of_threads() {
    let tmp = tempfile::tempdir().unwrap();
    let study = write_study(tmp.path());
    let (a, b) = (tmp.path().join("t1"), tmp.path().join("t2"));
    run(&["compare", "--threads", "1"], &study, &a);
    run(&["compare", "--threads", "2"], &study, &b);
    for f in ["results.csv", "summary.csv"] {
        let x = std::fs::read(a.join(f)).unwrap();
        let y = std::fs::read(b.join(f)).unwrap();
        assert!(x == y, "{f} differs between 1 and 2 threads");
    }
    let csv = std::fs::read_to_string(a.join("results.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 5 * 2 * 2, "controllers × conditions × seeds");
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    for c in ["DCARC", "ARC", "DRC", "AC", "PID"] {
        for k in ["noise x1", "noise x5 without disturbance"] {
            let n = rows
                .iter()
                .filter(|r| r[col("controller")] == c && r[col("condition")] == k)
                .count();
            assert_eq!(n, 2, "{c} / {k}");
        }
    }
    for r in &rows {
        assert_eq!(r[col("status")], "completed", "{r:?}");
        for m in [
            "rms_e",
            "max_e",
            "rms_e_final",
            "max_e_final",
            "max_u",
            "rms_u",
            "chattering",
            "settling_time",
        ] {
            let v: f64 = r[col(m)].parse().unwrap();
            assert!(v.is_finite(), "{m} = {v} in {r:?}");
        }
        // The base scenario of this study is sampled-data: no run is covered
        // by a theorem, so none gets a verdict; PID and AC have no theorem.
        assert_eq!(r[col("covered")], "0", "{r:?}");
        assert_eq!(r[col("guarantee_held")], "NaN", "{r:?}");
    }
    // The two repetitions differ (different noise seeds).
    let dc: Vec<&Vec<&str>> = rows
        .iter()
        .filter(|r| r[col("controller")] == "DCARC")
        .collect();
    assert_ne!(dc[0][col("rms_e")], dc[1][col("rms_e")]);
    // Reports: Markdown, self-contained HTML with embedded plots, a verdict.
    let md = std::fs::read_to_string(a.join("report.md")).unwrap();
    assert!(md.contains("Verdict:") && md.contains("| DCARC |"), "{md}");
    let html = std::fs::read_to_string(a.join("report.html")).unwrap();
    assert!(html.contains("data:image/png;base64,") && html.contains("<table>"));
    assert!(a.join("overlay_0.png").exists() && a.join("bars_rms_e_final.svg").exists());
    let t = std::fs::read_to_string(a.join("timing.csv")).unwrap();
    assert_eq!(t.lines().count(), 1 + 5);
}

#[test]
fn merged_shards_equal_the_unsharded_sweep() {
    let tmp = tempfile::tempdir().unwrap();
    let study = write_study(tmp.path());
    let full = tmp.path().join("full");
    run(&["sweep", "--threads", "2"], &study, &full);
    let s0 = tmp.path().join("s0");
    let s1 = tmp.path().join("s1");
    let s2 = tmp.path().join("s2");
    run(&["sweep", "--shard", "0/3", "--threads", "1"], &study, &s0);
    run(&["sweep", "--shard", "1/3"], &study, &s1);
    run(&["sweep", "--shard", "2/3"], &study, &s2);
    let merged = tmp.path().join("merged");
    let o = dcarc()
        .arg("merge")
        .arg(&s2)
        .arg(&s0)
        .arg(&s1)
        .arg("--out")
        .arg(&merged)
        .output()
        .unwrap();
    assert_success(&o);
    for f in ["results.csv", "summary.csv"] {
        assert!(
            std::fs::read(full.join(f)).unwrap() == std::fs::read(merged.join(f)).unwrap(),
            "{f} differs"
        );
    }
    // 5 controllers × 6 grid points × 2 seeds, and one heat map per controller.
    assert_eq!(
        std::fs::read_to_string(full.join("results.csv"))
            .unwrap()
            .lines()
            .count(),
        1 + 60
    );
    assert!(full.join("heatmap_DCARC.png").exists() && merged.join("heatmap_PID.svg").exists());
    // A missing shard is refused.
    let o = dcarc()
        .arg("merge")
        .arg(&s0)
        .arg(&s1)
        .arg("--out")
        .arg(tmp.path().join("bad"))
        .output()
        .unwrap();
    // (exit status 3: an invalid input)
    assert_eq!(o.status.code(), Some(3));
    assert!(String::from_utf8_lossy(&o.stderr).contains("shard is missing"));
}

#[test]
fn bad_studies_are_refused_with_the_field() {
    let tmp = tempfile::tempdir().unwrap();
    let study = write_study(tmp.path());
    let text = std::fs::read_to_string(&study).unwrap();
    for (from, to, needle) in [
        ("seeds = 2", "seeds = 0", "seeds"),
        (
            "set = { noise_scale = 1.0 }",
            "set = { noise_sclae = 1.0 }",
            "unknown study parameter",
        ),
        ("name = \"ARC\"", "name = \"DCARC\"", "names must be unique"),
        (
            "set = { law = \"arc\", phi_d = \"online\" }",
            "set = { law = \"arc\", k = -1.0 }",
            "controller.k",
        ),
    ] {
        let bad = tmp.path().join("bad.toml");
        std::fs::write(&bad, text.replacen(from, to, 1)).unwrap();
        let o = dcarc_on(&["compare"], &bad, &tmp.path().join("o"));
        assert_eq!(o.status.code(), Some(3), "{to}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(needle), "{to}: {err}");
        assert!(!tmp.path().join("o").exists());
    }
}
