//! The shipped example scenarios load, design and run, and their numbers
//! agree with the theory (Theorems 1/2).

use dcarc_sim::siso::Scenario;
use dcarc_sim::siso::{simulate, Recording, Setup};
use std::path::PathBuf;

fn example(name: &str) -> Scenario {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples")
        .join(name);
    Scenario::from_file(&path).unwrap_or_else(|e| panic!("{name}: {e}"))
}

#[test]
fn continuous_examples_satisfy_theorem_part_a() {
    for name in [
        "first_order_dcarc.toml",
        "first_order_arc.toml",
        "first_order_dcarc_parametric.toml",
    ] {
        let scn = example(name);
        let setup = Setup::new(&scn).unwrap();
        let mut rec = Recording::default();
        let s = simulate(&setup, &mut rec).unwrap();
        let m = &s.metrics;
        // Theorem 1/2 A: z² ≤ e^{−2kt} z0² + (ε/k)(1 − e^{−2kt}), up to integration error.
        assert!(
            m.envelope_max_excess <= 1e-6,
            "{name}: envelope exceeded by {}",
            m.envelope_max_excess
        );
        assert!(
            m.max_e_final <= setup.report.predicted_final_e1,
            "{name}: {} > {}",
            m.max_e_final,
            setup.report.predicted_final_e1
        );
        assert!(m.theta_hat_in_box, "{name}: P1 violated");
        assert!(rec.t().len() > 1000);
    }
}

#[test]
fn sampled_example_runs_and_stays_in_box() {
    let scn = example("first_order_dcarc_sampled.toml");
    let setup = Setup::new(&scn).unwrap();
    let s = simulate(&setup, &mut dcarc_sim::sim::NullObserver).unwrap();
    assert!(s.metrics.theta_hat_in_box);
    assert_eq!(s.metrics.faults, 0);
    assert!(s.metrics.max_e_final.is_finite());
    // 20 s at 1 kHz: 20 000 samples plus the final evaluation.
    assert_eq!(s.controller_evaluations, 20_001);
}
