//! `dcarc run` and `dcarc design` on manipulator scenarios: every shipped
//! example in `examples/arm/` runs (briefly) through the binary and writes
//! its outputs with the documented columns; `design --json` says where ζ
//! came from; refused input and a failed run get their exit codes; the run
//! figure of every example lays out without problems.

mod support;

use dcarc_cli::arm::figure;
use dcarc_sim::arm::ArmDecimated;
use dcarc_sim::arm::{simulate_arm, ArmSetup};
use std::path::{Path, PathBuf};
use support::{assert_success, dcarc, read_json};

fn arm_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/arm")
}

fn arm_examples() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(arm_dir())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    v.sort();
    v
}

/// The example with `t_end` shortened, written into `dir` (its URDF path made absolute).
fn shortened(path: &Path, t_end: f64, dir: &Path) -> PathBuf {
    let mut doc: toml::Table = std::fs::read_to_string(path).unwrap().parse().unwrap();
    doc["simulation"]["t_end"] = toml::Value::Float(t_end);
    let plant = doc["plant"].as_table_mut().unwrap();
    // A payload change inside the shortened run.
    if let Some(c) = plant
        .get_mut("payload")
        .and_then(|p| p.get_mut("change"))
        .and_then(|c| c.as_table_mut())
    {
        c.insert("t".into(), toml::Value::Float(0.5 * t_end));
    }
    if let Some(u) = plant
        .get("urdf")
        .and_then(|u| u.as_str())
        .map(str::to_string)
    {
        let abs = path.parent().unwrap().join(u);
        plant.insert(
            "urdf".into(),
            toml::Value::String(abs.display().to_string()),
        );
    }
    let out = dir.join(path.file_name().unwrap());
    std::fs::write(&out, toml::to_string(&doc).unwrap()).unwrap();
    out
}

#[test]
fn every_arm_example_runs_through_the_binary() {
    let examples = arm_examples();
    assert!(examples.len() >= 6, "{examples:?}");
    let tmp = tempfile::tempdir().unwrap();
    for path in examples {
        let short = shortened(&path, 0.3, tmp.path());
        let out = tmp.path().join(path.file_stem().unwrap());
        let o = dcarc()
            .arg("run")
            .arg(&short)
            .arg("--out")
            .arg(&out)
            .arg("--quiet")
            .output()
            .unwrap();
        assert_success(&o);
        let s = read_json(&out.join("summary.json"));
        assert_eq!(s["status"], "completed", "{}", path.display());
        assert_eq!(s["plant"], "manipulator");
        let n = s["run"]["joints"].as_array().unwrap().len();
        assert!(n >= 1);
        let header = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
        let header = header.lines().next().unwrap();
        for col in [
            "t",
            "q1",
            "q_d1",
            "e1",
            "s1",
            "tau1",
            "tau_s2_1",
            "tau_model1",
            "v",
            "v_envelope",
            "k_bar_m",
            "zeta_ratio",
            "status",
        ] {
            assert!(
                header.split(',').any(|c| c == col),
                "{col} missing in {}",
                path.display()
            );
        }
        assert!(header.contains("theta_hat[link1.m]"), "{header}");
        let g = &s["guarantee"];
        // Every example has a theorem; continuous ones are covered, sampled ones say why not.
        assert!(g["theorem"] == "R-A" || g["theorem"] == "R-C", "{g}");
        if s["mode"] == "continuous" {
            assert_eq!(g["covered"], true, "{}: {g}", path.display());
            assert_eq!(g["held"], true, "{}: {g}", path.display());
        } else {
            assert_eq!(g["covered"], false);
            assert!(g["held"].is_null());
        }
        for f in ["plot.png", "plot.svg"] {
            assert!(std::fs::metadata(out.join(f)).unwrap().len() > 1000, "{f}");
        }
    }
}

#[test]
fn design_json_says_where_zeta_comes_from() {
    let o = dcarc()
        .args(["design", "--json"])
        .arg(arm_dir().join("planar2_dcarc.toml"))
        .output()
        .unwrap();
    assert_success(&o);
    let d: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(d["zeta_source"], "estimate");
    assert_eq!(d["theorem"], "R-C");
    assert!(d["sampled"]["zeta_fitted"].is_array());
    assert!(d["sampled"]["note"].as_str().unwrap().contains("estimates"));
    assert!(d["report"]["lambda_w"].as_f64().unwrap() > 0.0);
    assert!(d["sampled"]["corners"]["all_consistent"].is_boolean());
    let text = dcarc()
        .arg("design")
        .arg(arm_dir().join("planar2_dcarc.toml"))
        .output()
        .unwrap();
    assert_success(&text);
    let text = String::from_utf8_lossy(&text.stdout);
    assert!(text.contains("(estimate: fitted"), "{text}");
    assert!(text.contains("box corners physically consistent"), "{text}");
}

#[test]
fn refused_input_and_failed_runs_get_their_exit_codes() {
    let tmp = tempfile::tempdir().unwrap();
    // A rule broken: exit 3, the key named.
    let bad = tmp.path().join("bad.toml");
    let text = std::fs::read_to_string(arm_dir().join("linear_motor_dcarc.toml"))
        .unwrap()
        .replace("lambda = 50.0", "lambda = -1.0");
    std::fs::write(&bad, text).unwrap();
    let o = dcarc()
        .arg("run")
        .arg(&bad)
        .arg("--out")
        .arg(tmp.path().join("o"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(3));
    assert!(String::from_utf8_lossy(&o.stderr).contains("controller.lambda = -1"));
    // A diverging run: exit 4, the data up to then written.
    let text = std::fs::read_to_string(arm_dir().join("linear_motor_dcarc.toml"))
        .unwrap()
        .replace("sample_period = 5e-4", "sample_period = 2e-2")
        .replace("k_s = 5.0", "k_s = 50.0")
        .replace("\ntau_max = [5.0]", "");
    let div = tmp.path().join("div.toml");
    std::fs::write(&div, text).unwrap();
    let out = tmp.path().join("div");
    let o = dcarc()
        .arg("run")
        .arg(&div)
        .arg("--out")
        .arg(&out)
        .arg("--quiet")
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(4),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let s = read_json(&out.join("summary.json"));
    assert_eq!(s["status"], "diverged");
    assert!(s["guarantee"]["not_covered_because"]
        .as_array()
        .unwrap()
        .iter()
        .any(|r| r.as_str().unwrap().contains("stopped early")));
}

#[test]
fn every_arm_example_figure_fits() {
    let tmp = tempfile::tempdir().unwrap();
    for path in arm_examples() {
        let short = shortened(&path, 0.5, tmp.path());
        let setup = ArmSetup::from_file(&short).unwrap();
        let mut dec = ArmDecimated::for_horizon(&setup.plan.horizon, 20_000);
        let f = simulate_arm(&setup, &mut dec, None).unwrap();
        let fig = figure(&setup, &dec.rec, &f.summary.guarantee);
        let h = dcarc_cli::figure::run_figure_height(fig.panels.len());
        let layout = fig.layout(1200, h).unwrap();
        let p = layout.problems();
        assert!(p.is_empty(), "{}:\n  {}", path.display(), p.join("\n  "));
    }
}
