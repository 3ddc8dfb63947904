//! The manipulator loops allocate nothing per step: through the public API,
//! `simulate_arm` with a null observer performs the same number of
//! allocations for N and 2N samples (sampled mode, on-line and tabulated
//! Y_d, encoder + filtered velocity + noise, a payload change) and for N and
//! 2N integrator steps (continuous RK4 and Dormand–Prince) — the set-up and
//! the summary allocate a fixed number of buffers. The 6-joint PUMA 560 too:
//! sampled at 2 kHz (DCARC with the Y_d table and on-line, ARC; encoders,
//! filtered velocity) and continuous (DCARC, ARC). A counting
//! `#[global_allocator]` (this test binary only) counts, per thread.

use dcarc_sim::arm::resolve::plan_from_str;
use dcarc_sim::arm::{simulate_arm, ArmSetup};
use dcarc_sim::sim::NullObserver;
use std::path::{Path, PathBuf};

#[path = "../../dcarc/tests/support/count_alloc.rs"]
mod count_alloc;
use count_alloc::count;

fn dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/arm")
}

fn setup(example: &str, edit: impl Fn(&mut toml::Table)) -> ArmSetup {
    let mut doc: toml::Table = std::fs::read_to_string(dir().join(example))
        .unwrap()
        .parse()
        .unwrap();
    edit(&mut doc);
    let plan = plan_from_str(
        &toml::to_string(&doc).unwrap(),
        &dir(),
        dcarc_sim::arm::urdf::load,
    )
    .unwrap();
    ArmSetup::from_plan(plan).unwrap()
}

/// Allocations of one run (after a warm-up run), with its evaluations.
fn allocations(s: &ArmSetup) -> (u64, u64) {
    simulate_arm(s, &mut NullObserver, None).unwrap();
    let (f, n) = count(|| simulate_arm(s, &mut NullObserver, None).unwrap());
    assert!(f.stopped.is_none());
    (n, f.summary.controller_evaluations)
}

fn assert_independent(what: &str, example: &str, edit: impl Fn(&mut toml::Table, f64)) {
    let short = setup(example, |d| edit(d, 0.2));
    let long = setup(example, |d| edit(d, 0.4));
    let (a1, k1) = allocations(&short);
    let (a2, k2) = allocations(&long);
    assert!(
        k2 as f64 >= 1.5 * k1 as f64,
        "{what}: {k1} vs {k2} evaluations"
    );
    assert_eq!(
        a1, a2,
        "{what}: {a1} allocations for {k1} evaluations, {a2} for {k2}"
    );
}

/// Sets `path` (created as needed) to `v`.
fn set(d: &mut toml::Table, path: &[&str], v: toml::Value) {
    let (last, head) = path.split_last().unwrap();
    let mut t = d;
    for k in head {
        t = t
            .entry(k.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()))
            .as_table_mut()
            .unwrap();
    }
    t.insert(last.to_string(), v);
}

fn t_end(d: &mut toml::Table, t: f64) {
    set(d, &["simulation", "t_end"], toml::Value::Float(t));
}

#[test]
fn sampled_loops_allocate_nothing_per_sample() {
    assert_independent(
        "linear motor, encoder, differenced",
        "linear_motor_dcarc.toml",
        t_end,
    );
    assert_independent("linear motor, noise", "linear_motor_dcarc.toml", |d, t| {
        t_end(d, t);
        set(
            d,
            &["sensor", "noise_std_q"],
            toml::Value::try_from(vec![1e-7]).unwrap(),
        );
    });
    assert_independent(
        "planar2, table, filter, payload change",
        "planar2_dcarc_sampled.toml",
        |d, t| {
            t_end(d, t);
            set(
                d,
                &["plant", "payload", "change", "t"],
                toml::Value::Float(0.1),
            );
        },
    );
}

#[test]
fn continuous_loops_allocate_nothing_per_step() {
    assert_independent("planar2 DCARC, Dormand-Prince", "planar2_dcarc.toml", t_end);
    assert_independent("planar2 ARC, RK4", "planar2_arc.toml", |d, t| {
        t_end(d, t);
        set(
            d,
            &["simulation", "integrator"],
            toml::Value::String("rk4".into()),
        );
        set(d, &["simulation", "step"], toml::Value::Float(1e-3));
    });
}

/// The PUMA 560 example edited into a 2 kHz sampled run: encoders, filtered velocity, and
/// `Y_d` from the table (or on-line); 200 samples of the ζ estimate at set-up.
fn puma_sampled(d: &mut toml::Table, t: f64, law: &str, y_d: Option<&str>) {
    let sim = toml::Table::from_iter([
        ("mode".to_string(), toml::Value::String("sampled".into())),
        ("t_end".to_string(), toml::Value::Float(t)),
        ("sample_period".to_string(), toml::Value::Float(5e-4)),
        ("substeps".to_string(), toml::Value::Integer(2)),
    ]);
    d.insert("simulation".into(), toml::Value::Table(sim));
    set(d, &["controller", "law"], toml::Value::String(law.into()));
    if let Some(y) = y_d {
        set(d, &["controller", "y_d"], toml::Value::String(y.into()));
    }
    let c = d["controller"].as_table_mut().unwrap();
    if law == "arc" {
        for k in ["zeta", "zeta_safety", "e_max", "design_samples"] {
            c.remove(k);
        }
    } else {
        c.insert("design_samples".into(), toml::Value::Integer(200));
    }
    set(
        d,
        &["sensor", "encoder_counts"],
        toml::Value::try_from(vec![131072; 6]).unwrap(),
    );
    set(
        d,
        &["sensor", "velocity"],
        toml::Value::String("filter".into()),
    );
    set(
        d,
        &["sensor", "velocity_cutoff_hz"],
        toml::Value::Float(200.0),
    );
}

#[test]
fn puma560_loops_allocate_nothing_per_step() {
    assert_independent(
        "PUMA 560 DCARC, sampled, table",
        "puma560_dcarc.toml",
        |d, t| puma_sampled(d, t, "dcarc", Some("table")),
    );
    assert_independent(
        "PUMA 560 DCARC, sampled, on-line",
        "puma560_dcarc.toml",
        |d, t| puma_sampled(d, t, "dcarc", Some("online")),
    );
    assert_independent("PUMA 560 ARC, sampled", "puma560_arc.toml", |d, t| {
        puma_sampled(d, t, "arc", None)
    });
    assert_independent(
        "PUMA 560 DCARC, Dormand-Prince",
        "puma560_dcarc.toml",
        |d, t| {
            t_end(d, t);
            set(
                d,
                &["controller", "design_samples"],
                toml::Value::Integer(200),
            );
        },
    );
    assert_independent("PUMA 560 ARC, Dormand-Prince", "puma560_arc.toml", t_end);
}
