//! `dcarc design --json` and `dcarc run` on the backstepping example (§5).

mod support;

use std::path::PathBuf;
use support::{assert_success, dcarc_on, design_json, read_json};

fn example() -> PathBuf {
    support::example("motor_backstepping.toml")
}

#[test]
fn design_json_lists_condition_55_and_theorem4_bounds() {
    let j = design_json(&example());
    let conds = j["conditions"].as_array().unwrap();
    let c55 = conds
        .iter()
        .find(|c| c["name"].as_str().unwrap().starts_with("(55) k_su"))
        .expect("the (55) k_su condition is listed");
    assert_eq!(c55["holds"], true);
    assert!(c55["lhs"].as_f64().unwrap() >= c55["rhs"].as_f64().unwrap());
    // The α layer's (34) is listed too, before the input layer's.
    let pos = |p: &str| {
        conds
            .iter()
            .position(|c| c["name"].as_str().unwrap().starts_with(p))
    };
    assert!(pos("(34) k_s1").unwrap() < pos("(55) k_su").unwrap());
    let b = &j["backstepping"];
    assert_eq!(b["lambda_v"].as_f64().unwrap(), 1.0);
    assert!((b["epsilon_v"].as_f64().unwrap() - 0.4).abs() < 1e-12);
    assert!(b["predicted_final_e1"].as_f64().unwrap() > 0.0);
    assert_eq!(b["partials"], "closed_form");
    assert!(b["conditions"].as_array().unwrap().len() >= 5);
}

#[test]
fn run_writes_z_u_column_and_the_theorem4_check() {
    let dir = std::env::temp_dir().join(format!("dcarc_bs_cli_{}", std::process::id()));
    let out = dcarc_on(&["run", "--force", "--quiet"], &example(), &dir);
    assert_success(&out);
    let csv = std::fs::read_to_string(dir.join("trajectory.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    for col in [
        "u",
        "u_f",
        "v",
        "v_envelope",
        "v_in",
        "v_f",
        "v_s1",
        "v_s2",
        "v_s3",
        "z_u",
    ] {
        assert!(header.contains(&col), "missing column {col}: {header:?}");
    }
    let iz = header.iter().position(|h| *h == "z_u").unwrap();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert!(rows.len() > 1000);
    assert!(rows.iter().all(|r| r.len() == header.len()));
    // z_u is a real signal: zero at t = 0 (u(0) = α(0)), non-zero later.
    assert_eq!(rows[0][iz].parse::<f64>().unwrap(), 0.0);
    assert!(rows
        .iter()
        .any(|r| r[iz].parse::<f64>().unwrap().abs() > 1e-6));
    let s = read_json(&dir.join("summary.json"));
    let g = &s["guarantee"];
    assert_eq!(g["theorem"], "4");
    assert_eq!(g["quantity"], "V_st");
    assert_eq!(g["covered"], true, "{g}");
    assert_eq!(g["held"], true);
    // Every vouched constant of the example is checked and held.
    let names: Vec<&str> = s["vouched"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["name"].as_str().unwrap())
        .collect();
    assert!(names.contains(&"controller.h_given"), "{names:?}");
    assert!(s["vouched"]
        .as_array()
        .unwrap()
        .iter()
        .all(|c| c["held"] == true));
    let _ = std::fs::remove_dir_all(&dir);
}
