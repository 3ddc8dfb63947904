//! End-to-end tests of the `dcarc` binary: outputs, exit codes, messages,
//! and that a failed run leaves nothing that looks complete.

mod support;

use support::{assert_success, dcarc_on, design_json, example, example_text, read_json};

#[test]
fn run_writes_every_output_and_the_bound_holds() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("run");
    let o = dcarc_on(&["run"], &example("first_order_dcarc.toml"), &out);
    assert_success(&o);
    for f in ["trajectory.csv", "summary.json", "plot.png", "plot.svg"] {
        let m = std::fs::metadata(out.join(f)).unwrap_or_else(|_| panic!("{f} missing"));
        assert!(m.len() > 100, "{f} is nearly empty");
    }
    let s = read_json(&out.join("summary.json"));
    assert_eq!(s["status"], "completed");
    // Continuous-time first-order DCARC: Theorem 2, covered, and it held.
    let g = &s["guarantee"];
    assert_eq!(g["theorem"], "2");
    assert_eq!(g["covered"], true, "{g}");
    assert_eq!(g["not_covered_because"].as_array().unwrap().len(), 0);
    assert_eq!(g["held"], true);
    assert!(
        s["run"]["metrics"]["max_e_final"].as_f64().unwrap()
            <= g["predicted_final_e1"].as_f64().unwrap()
    );
    let bound = g["predicted_final_e1"].as_f64().unwrap();
    assert!(
        (bound - (0.005f64 / 10.0).sqrt()).abs() < 1e-12,
        "√(ε/k) = {bound}"
    );
    assert!(s["run"]["metrics"]["rms_e"].as_f64().unwrap().is_finite());
    // CSV header and one row per output interval (20 s / 2 ms + 1).
    let csv = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    for col in [
        "t",
        "y_d",
        "y",
        "e",
        "u",
        "u_f",
        "u_s1",
        "u_s2",
        "theta_hat1",
        "theta_hat4",
        "tau1",
        "v_envelope",
    ] {
        assert!(
            header.split(',').any(|c| c == col),
            "column {col} missing in {header}"
        );
    }
    assert_eq!(csv.lines().count(), 1 + 10_001);
    let svg = std::fs::read_to_string(out.join("plot.svg")).unwrap();
    for legend in ["estimate θ1", "bound 1.41·√(½z² envelope)", "reference y_d"] {
        assert!(svg.contains(legend), "plot.svg lacks '{legend}'");
    }
    // A second run into the same directory is refused without --force, accepted with it.
    // (exit status 2: a usage error)
    let o = dcarc_on(&["run"], &example("first_order_dcarc.toml"), &out);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--force"));
    let o = dcarc_on(
        &["run", "--quiet", "--force"],
        &example("first_order_arc.toml"),
        &out,
    );
    assert!(o.status.success());
    let s = std::fs::read_to_string(out.join("summary.json")).unwrap();
    assert!(s.contains("\"controller\": \"arc\""));
}

fn run_bad(doc: &str) -> (i32, String, bool) {
    let tmp = tempfile::tempdir().unwrap();
    let scn = tmp.path().join("bad.toml");
    std::fs::write(&scn, doc).unwrap();
    let out = tmp.path().join("out");
    let o = dcarc_on(&["run"], &scn, &out);
    let leftovers = std::fs::read_dir(tmp.path()).unwrap().count() > 1;
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stderr).into_owned(),
        leftovers,
    )
}

#[test]
fn invalid_scenarios_exit_non_zero_with_field_value_rule_and_no_output() {
    let base = example_text("first_order_dcarc.toml");
    let cases: &[(&str, &str, &[&str])] = &[
        (
            "epsilon = 0.005",
            "epsilon = 0.0",
            &["controller.epsilon", "0", "> 0"],
        ),
        ("k = 10.0", "k = -3.0", &["controller.k", "-3", "> 0"]),
        (
            "theta = [0.5, 1.0, -0.8, -0.3]",
            "theta = [0.5, 3.0, -0.8, -0.3]",
            &["plant.theta[1]", "3", "inside"],
        ),
        (
            "theta_min = [-1.0, 0.0, -2.0, -1.0]",
            "theta_min = [-1.0, 2.0, -2.0, -1.0]",
            &["plant.theta_min[1]", "2", "< plant.theta_max[1]"],
        ),
        (
            "gamma = [200.0, 200.0, 200.0, 200.0]",
            "gamma = [200.0, -1.0, 200.0, 200.0]",
            &["controller.gamma[1]", "-1", ">= 0"],
        ),
        (
            "k = 10.0",
            "k = 10.0\nkp = 3.0",
            &["controller", "unknown field `kp`"],
        ),
        ("k = 10.0", "k = \"ten\"", &["controller.k", "invalid type"]),
        (
            "epsilon = 0.005",
            "epsilon = nan",
            &["controller.epsilon", "NaN"],
        ),
        (
            "t_end = 20.0",
            "t_end = 20.0\nsample_period = -1.0",
            &["simulation.sample_period"],
        ),
        (
            "{ kind = \"constant\" },",
            "{ kind = \"cubic\" },",
            &["plant.regressor", "unknown variant `cubic`"],
        ),
    ];
    for (from, to, needles) in cases {
        assert!(base.contains(from), "test setup: {from}");
        let (code, err, leftovers) = run_bad(&base.replacen(from, to, 1));
        // exit status 3: an invalid input
        assert_eq!(code, 3, "{to}: {err}");
        for n in *needles {
            assert!(err.contains(n), "{to}: message lacks {n:?}: {err}");
        }
        assert!(!err.contains("panicked"), "{err}");
        assert!(!leftovers, "{to}: output left behind");
    }
    // An empty regressor is refused by name.
    let doc = base.replace(
        "regressor = [\n    { kind = \"constant\" },\n    { kind = \"sin\", omega = 2.0 },\n    { kind = \"tanh\", c = 0.05 },\n    { kind = \"signed_square\" },\n]",
        "regressor = []",
    );
    assert_ne!(doc, base, "test setup: the example's four-term regressor");
    let (code, err, _) = run_bad(&doc);
    assert_eq!(code, 3);
    assert!(
        err.contains("plant.regressor") && err.contains("at least one term"),
        "{err}"
    );
}

#[test]
fn design_prints_conditions() {
    let v = design_json(&example("first_order_dcarc.toml"));
    assert_eq!(v["lambda_v"], 20.0);
    assert!(v["conditions"]
        .as_array()
        .unwrap()
        .iter()
        .all(|c| c["holds"] == true));
}

/// A δ below the example's disturbance amplitude: the run says which
/// theorem, that it is not covered and why, and `--strict` exits 1; without
/// `--strict` the run succeeds (exit 0) — the output is honest either way.
#[test]
fn strict_refuses_a_vouched_constant_that_did_not_hold() {
    let tmp = tempfile::tempdir().unwrap();
    let base = example_text("first_order_dcarc.toml");
    assert!(base.contains("[plant]\n"), "test setup");
    let scn = tmp.path().join("low_delta.toml");
    std::fs::write(
        &scn,
        base.replacen("[plant]\n", "[plant]\ndelta = 0.01\n", 1),
    )
    .unwrap();
    let o = dcarc_on(&["run"], &scn, &tmp.path().join("a"));
    assert_success(&o);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("Theorem 2"), "{stdout}");
    assert!(stdout.contains("NOT covered"), "{stdout}");
    assert!(
        stdout.contains("plant.delta = [0.01]") && stdout.contains("DOES NOT HOLD"),
        "{stdout}"
    );
    let s = read_json(&tmp.path().join("a").join("summary.json"));
    assert_eq!(s["guarantee"]["covered"], false);
    assert!(s["guarantee"]["held"].is_null());
    let d = &s["vouched"][0];
    assert_eq!(d["name"], "plant.delta");
    assert_eq!(d["held"], false);
    assert!(d["worst_ratio"].as_f64().unwrap() > 19.0);
    let o = dcarc_on(&["run", "--strict"], &scn, &tmp.path().join("b"));
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr)
        .contains("strict: vouched constants did not hold: plant.delta"));
    // The example as shipped passes --strict.
    let o = dcarc_on(
        &["run", "--strict"],
        &example("first_order_dcarc.toml"),
        &tmp.path().join("c"),
    );
    assert_success(&o);
}
