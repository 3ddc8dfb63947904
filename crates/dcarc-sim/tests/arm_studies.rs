//! Comparative studies on manipulator bases (issue 14): the study parameters an
//! arm base takes (`encoder_bits`, `sample_rate_hz`, `gamma_scale` on a scalar
//! Γ) and those it refuses; the repetitions (the true θ drawn again inside the
//! box, results independent of the thread count); the arm metric columns of
//! results.csv recomputed from a full recording of the same run (torque noise,
//! settling after the payload change, box-edge arrivals, RMS ‖e‖, saturated
//! fraction); the verdicts of the noise and fast-adaptation claims on hand-made
//! result rows; the step timing; and one short study end to end, whose
//! recordings keep every row of the zoom window and thin the rest.
//!
//! Runs are short (`simulation.t_end` ≤ 1 s with the payload change moved
//! inside, except the one run that must be long enough to be thinned).

use dcarc_sim::arm::plan::ArmPlan;
use dcarc_sim::arm::scenario::ArmLawKind;
use dcarc_sim::arm::{simulate_arm, ArmQuantity, ArmRecording, ArmRunSummary, ArmSetup};
use dcarc_sim::plan::Timing;
use dcarc_sim::scenario::ScenarioError;
use dcarc_sim::sim::RunStatus;
use dcarc_sim::study::{
    evaluate_claim, run_job, run_jobs, time_study_controller, tolerated, tolerated_run,
    zoom_window, ClaimSpec, JobResult, Metric, Outcome, Study, StudyRecording, StudySpec,
};
use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use toml::{Table, Value};

// ---------------------------------------------------------------- helpers

fn arm_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/studies/arm")
}

/// A shipped base scenario of the arm studies, as a TOML table.
fn base(name: &str) -> Table {
    std::fs::read_to_string(arm_dir().join(name))
        .unwrap()
        .parse()
        .unwrap()
}

/// A study from its TOML text and a base table; the study "lives" in
/// examples/studies/arm, so the base's URDF path resolves as for the shipped studies.
fn try_study(spec: &str, base: Table) -> Result<Study, ScenarioError> {
    let spec: StudySpec = toml::from_str(spec).unwrap_or_else(|e| panic!("{e}"));
    Study::new(spec, base, arm_dir().join("arm_studies_test.toml"))
}

fn study(spec: &str, base: Table) -> Study {
    try_study(spec, base).unwrap_or_else(|e| panic!("{e}"))
}

fn arm(p: dcarc_sim::Plan) -> ArmPlan {
    match p {
        dcarc_sim::Plan::Arm(p) => *p,
        dcarc_sim::Plan::Siso(_) => panic!("an arm base resolved to a single-input plan"),
    }
}

/// The plan of controller `ci` under `cond` (TOML inline-table text), repetition `seed`.
fn plan(s: &Study, ci: usize, cond: &str, seed: u32) -> ArmPlan {
    let cond: Table = toml::from_str::<Table>(&format!("c = {cond}")).unwrap()["c"]
        .as_table()
        .unwrap()
        .clone();
    arm(s.plan(ci, &cond, seed).unwrap_or_else(|e| panic!("{e}")))
}

fn sampling(p: &ArmPlan) -> &dcarc_sim::plan::Sampling<dcarc_sim::arm::sensor::ArmSensor> {
    match &p.timing {
        Timing::Sampled(s) => s,
        other => panic!("not sampled: {other:?}"),
    }
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(f64::MIN_POSITIVE)
}

fn assert_rel(what: &str, got: f64, want: f64, tol: f64) {
    assert!(
        rel(got, want) <= tol,
        "{what}: got {got:e}, want {want:e} (relative error {:e} > {tol:e})",
        rel(got, want)
    );
}

/// The error message of a study that must be refused.
fn refused(spec: &str, base: Table) -> String {
    match try_study(spec, base) {
        Ok(_) => panic!("accepted:\n{spec}"),
        Err(e) => e.to_string(),
    }
}

const PLANAR: &str = "planar2_base.toml";
const PUMA: &str = "puma560_base.toml";

/// One DCARC controller on `base`, every run under the top-level `set` (inline table text).
fn one_controller(base_file: &str, set: &str) -> String {
    format!(
        "name = \"t\"\nbase = \"{base_file}\"\nset = {set}\n\
         [[controllers]]\nname = \"DCARC\"\nset = {{ law = \"dcarc\" }}\n"
    )
}

// ------------------------------------------- 1. study parameters on an arm base

#[test]
fn encoder_bits_sets_the_encoder_step_of_every_joint_on_array_and_scalar_bases() {
    // Per-joint array bases: planar2 (2 joints) and PUMA 560 (6), 2^16 counts each.
    for (file, n) in [(PLANAR, 2), (PUMA, 6)] {
        let s = study(&one_controller(file, "{}"), base(file));
        let before = sampling(&plan(&s, 0, "{}", 0)).sensor.quantum.clone();
        assert_eq!(before.len(), n);
        for q in &before {
            assert_rel(&format!("{file}: base step"), *q, 2.0 * PI / 65536.0, 1e-15);
        }
        let after = plan(&s, 0, "{ encoder_bits = 12 }", 0);
        let q = &sampling(&after).sensor.quantum;
        assert_eq!(q.len(), n, "{file}");
        for (i, q) in q.iter().enumerate() {
            // 2π / 2^12 = 1.5339807878856412e-3 rad
            assert_rel(
                &format!("{file} joint {}", i + 1),
                *q,
                1.5339807878856412e-3,
                1e-15,
            );
        }
    }
    // A scalar base: `encoder_counts = 1000` for every joint.
    let mut b = base(PLANAR);
    b["sensor"]
        .as_table_mut()
        .unwrap()
        .insert("encoder_counts".into(), Value::Integer(1000));
    let s = study(&one_controller(PLANAR, "{}"), b);
    let q0 = &sampling(&plan(&s, 0, "{}", 0)).sensor.quantum.clone();
    assert_eq!(q0, &vec![2.0 * PI / 1000.0; 2]);
    let p = plan(&s, 0, "{ encoder_bits = 12 }", 0);
    for q in &sampling(&p).sensor.quantum {
        assert_rel("scalar base", *q, 2.0 * PI / 4096.0, 1e-15);
    }
}

#[test]
fn sample_rate_hz_sets_the_sample_period() {
    let s = study(&one_controller(PLANAR, "{}"), base(PLANAR));
    assert_eq!(sampling(&plan(&s, 0, "{}", 0)).ts, 5e-4, "the base's T_s");
    let p = plan(&s, 0, "{ sample_rate_hz = 4000.0 }", 0);
    // 1 / 4000 Hz = 2.5e-4 s
    assert_rel("T_s", sampling(&p).ts, 2.5e-4, 1e-15);
    // An integer rate too.
    let p = plan(&s, 0, "{ sample_rate_hz = 1000 }", 0);
    assert_rel("T_s", sampling(&p).ts, 1e-3, 1e-15);
    // And refused when it is not a rate.
    let msg = refused(
        &one_controller(PLANAR, "{ sample_rate_hz = 0.0 }"),
        base(PLANAR),
    );
    assert!(
        msg.contains("sample_rate_hz") && msg.contains("> 0"),
        "{msg}"
    );
}

#[test]
fn gamma_scale_multiplies_every_gamma_of_a_scalar_gamma_base() {
    // Both bases give Γ as one scalar (planar2: 2.0, PUMA 560: 1.0).
    for (file, g) in [(PLANAR, 2.0), (PUMA, 1.0)] {
        assert_eq!(base(file)["controller"]["gamma"].as_float(), Some(g));
        let s = study(&one_controller(file, "{}"), base(file));
        let gamma = |set: &str| {
            let c = plan(&s, 0, set, 0).controller;
            c.law
                .adaptation()
                .map(|a| a.gamma.clone())
                .unwrap_or_default()
        };
        let g0 = gamma("{}");
        let g10 = gamma("{ gamma_scale = 10.0 }");
        assert_eq!(g0.len(), g10.len());
        let free = g0.iter().filter(|&&x| x > 0.0).count();
        assert!(free > 0, "{file}: no adapted parameter");
        for (j, (a, b)) in g0.iter().zip(&g10).enumerate() {
            if *a > 0.0 {
                assert_eq!(*a, g, "{file}: base Γ_{j}");
            }
            assert_rel(&format!("{file}: Γ_{j} x 10"), *b, 10.0 * a, 1e-15);
        }
        // Γ x 0 is allowed (the separation study's Γ = 0).
        let z = gamma("{ gamma_scale = 0.0 }");
        assert!(z.iter().all(|&x| x == 0.0), "{file}: {z:?}");
    }
}

#[test]
fn noise_scale_multiplies_the_joint_sensor_noise() {
    let mut b = base(PLANAR);
    let sensor = b["sensor"].as_table_mut().unwrap();
    let arr = |a: f64, c: f64| Value::Array(vec![Value::Float(a), Value::Float(c)]);
    sensor.insert("noise_std_q".into(), arr(1e-4, 2e-4));
    sensor.insert("noise_std_dq".into(), arr(1e-2, 3e-2));
    let s = study(&one_controller(PLANAR, "{}"), b);
    let p = plan(&s, 0, "{ noise_scale = 3.0 }", 0);
    let sn = &sampling(&p).sensor;
    for (got, want) in sn.noise_q.iter().zip([3e-4, 6e-4]) {
        assert_rel("sigma_q", *got, want, 1e-15);
    }
    for (got, want) in sn.noise_dq.iter().zip([3e-2, 9e-2]) {
        assert_rel("sigma_dq", *got, want, 1e-15);
    }
    // The encoder step is not noise: it stays.
    assert_rel("step", sn.quantum[0], 2.0 * PI / 65536.0, 1e-15);
}

#[test]
fn single_input_parameters_and_fractional_bits_are_refused_naming_the_key() {
    for (cond, key) in [
        ("{ quantum_scale = 2.0 }", "quantum_scale"),
        ("{ disturbance_off = true }", "disturbance_off"),
    ] {
        let spec = format!(
            "{}[[conditions]]\nname = \"c\"\nset = {cond}\n",
            one_controller(PLANAR, "{}")
        );
        let msg = refused(&spec, base(PLANAR));
        assert!(
            msg.contains(key) && msg.contains("single-input scenarios only"),
            "{key}: {msg}"
        );
        // The run it was refused in is named.
        assert!(msg.contains("DCARC / c"), "{msg}");
    }
    let msg = refused(
        &one_controller(PLANAR, "{ encoder_bits = 12.5 }"),
        base(PLANAR),
    );
    assert!(
        msg.contains("encoder_bits") && msg.contains("12.5") && msg.contains("whole number"),
        "{msg}"
    );
    for bits in ["0", "41"] {
        let msg = refused(
            &one_controller(PLANAR, &format!("{{ encoder_bits = {bits} }}")),
            base(PLANAR),
        );
        assert!(
            msg.contains("encoder_bits") && msg.contains("1..=40"),
            "{msg}"
        );
    }
    // And the other way round: encoder_bits on a single-input base.
    let siso: Table = std::fs::read_to_string(arm_dir().join("../axis_encoder.toml"))
        .unwrap()
        .parse()
        .unwrap();
    let spec = "name = \"t\"\nbase = \"../axis_encoder.toml\"\nset = { encoder_bits = 12 }\n\
                [[controllers]]\nname = \"DCARC\"\nset = { law = \"dcarc\" }\n";
    let msg = refused(spec, siso);
    assert!(
        msg.contains("encoder_bits") && msg.contains("manipulator scenarios only"),
        "{msg}"
    );
}

#[test]
fn a_pd_controller_drops_the_dcarc_keys_of_the_base_but_not_its_own() {
    let pd = "{ law = \"pd\", k_p = [300.0, 100.0], k_d = [60.0, 20.0] }";
    let spec = format!(
        "name = \"t\"\nbase = \"{PLANAR}\"\n\
         [[controllers]]\nname = \"DCARC\"\nset = {{ law = \"dcarc\" }}\n\
         [[controllers]]\nname = \"PD\"\nset = {pd}\n"
    );
    let s = study(&spec, base(PLANAR));
    let d = plan(&s, 0, "{}", 0).controller;
    let p = plan(&s, 1, "{}", 0).controller;
    assert_eq!(d.kind(), ArmLawKind::Dcarc);
    let (Some(a), Some(r)) = (d.law.adaptation(), d.law.robust()) else {
        panic!("DCARC adapts and has a robust term: {:?}", d.law)
    };
    assert!(a.gamma.contains(&2.0) && r.epsilon == [1.0, 0.5]);
    assert_eq!(p.kind(), ArmLawKind::Pd);
    // The base's Γ, ε, ζ, λ, K_s, e_max are gone; its torque limits (read by PD) stay.
    assert!(p.law.adaptation().is_none() && p.law.robust().is_none());
    assert!(p.law.sliding().is_none() && p.law.zeta().is_none());
    assert_eq!(p.tau_max, Some(vec![120.0, 30.0]));
    // K_p, K_d as given, n × n column-major: diag(300, 100), diag(60, 20).
    let dcarc_sim::arm::plan::ArmLawPlan::Pd { feedback, .. } = &p.law else {
        panic!("a PD plan: {:?}", p.law)
    };
    assert_eq!(feedback.k_p, [300.0, 0.0, 0.0, 100.0]);
    assert_eq!(feedback.k_d, [60.0, 0.0, 0.0, 20.0]);
    // A PD controller that sets Γ itself is refused by the resolver.
    let spec = format!(
        "name = \"t\"\nbase = \"{PLANAR}\"\n\
         [[controllers]]\nname = \"PD\"\nset = {{ law = \"pd\", k_p = [300.0, 100.0], k_d = [60.0, 20.0], gamma = 1.0 }}\n"
    );
    let msg = refused(&spec, base(PLANAR));
    assert!(
        msg.contains("controller.gamma") && msg.contains("not used by law"),
        "{msg}"
    );
}

// ------------------------------------------------------------- 2. repetitions

#[test]
fn a_repetition_draws_the_true_parameters_again_inside_the_box() {
    let s = study(&one_controller(PLANAR, "{}"), base(PLANAR));
    let p0 = plan(&s, 0, "{}", 0);
    let p1 = plan(&s, 0, "{}", 1);
    // The base says randomize.seed = 1 and no sensor seed (0): repetition s adds s.
    assert_eq!(p0.plant.randomized.as_ref().map(|r| r.seed), Some(1));
    assert_eq!(p1.plant.randomized.as_ref().map(|r| r.seed), Some(2));
    assert_eq!(
        (sampling(&p0).sensor.seed, sampling(&p1).sensor.seed),
        (0, 1)
    );
    let (a, b) = (&p0.plant.theta, &p1.plant.theta);
    let differ = a.iter().zip(b).filter(|(x, y)| x != y).count();
    assert!(differ > 0, "repetitions 0 and 1 have the same truth");
    for (name, th) in [("rep 0", a), ("rep 1", b)] {
        for (j, x) in th.iter().enumerate() {
            let (lo, hi) = (p0.plant.theta_min[j], p0.plant.theta_max[j]);
            assert!(
                lo <= *x && *x <= hi,
                "{name}: {} = {x} outside [{lo}, {hi}]",
                p0.plant.param_names[j],
            );
        }
    }
    // The same draw two ways: repetition 1 of the base is repetition 0 of a base
    // whose randomize.seed is 2.
    let mut b2 = base(PLANAR);
    b2["plant"]["randomize"]
        .as_table_mut()
        .unwrap()
        .insert("seed".into(), Value::Integer(2));
    let s2 = study(&one_controller(PLANAR, "{}"), b2);
    assert_eq!(plan(&s2, 0, "{}", 0).plant.theta, p1.plant.theta);
}

/// A job's row in a form where NaN equals NaN (`JobResult: PartialEq` does not).
fn row_text(r: &JobResult) -> String {
    format!("{r:?}")
}

#[test]
fn a_job_is_a_pure_function_and_the_thread_count_does_not_change_the_rows() {
    let spec = format!(
        "name = \"t\"\nbase = \"{PLANAR}\"\nseeds = 2\n\
         set = {{ \"simulation.t_end\" = 0.3, \"plant.payload.change.t\" = 0.15 }}\n\
         [[controllers]]\nname = \"DCARC\"\nset = {{ law = \"dcarc\", y_d = \"table\" }}\n\
         [[controllers]]\nname = \"ARC\"\nset = {{ law = \"arc\" }}\n"
    );
    let s = study(&spec, base(PLANAR));
    let jobs = s.compare_jobs();
    assert_eq!(jobs.len(), 4);
    let (a, _) = run_job(&s, &jobs[1], false, false);
    let (b, _) = run_job(&s, &jobs[1], false, false);
    assert!(a.completed(), "{:?}", a.status);
    assert_eq!(row_text(&a), row_text(&b));
    let pool = |n| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
    };
    let one = pool(1).install(|| run_jobs(&s, &jobs, false, false, &|| {}));
    let two = pool(2).install(|| run_jobs(&s, &jobs, false, false, &|| {}));
    assert_eq!(one.len(), 4);
    for (k, ((r1, _), (r2, _))) in one.iter().zip(&two).enumerate() {
        assert_eq!(r1.index, k, "rows in job order");
        assert!(r1.completed(), "{:?}", r1.status);
        assert_eq!(row_text(r1), row_text(r2), "job {k}");
    }
    assert_eq!(row_text(&one[1].0), row_text(&a));
    // The repetitions are different runs (other truth, other sensor seed).
    assert_eq!((one[0].0.seed, one[1].0.seed), (0, 1));
    assert_ne!(one[0].0.rms_e, one[1].0.rms_e);
}

// ------------------------------------------ 3. the arm metrics, computed two ways

/// A planar2 DCARC run logged at every sample, its summary, and the results.csv row
/// of the same job through the study machinery.
struct Logged {
    setup: ArmSetup,
    rec: ArmRecording,
    summary: ArmRunSummary,
    row: JobResult,
}

fn logged(file: &str, set: &str) -> Logged {
    let s = study(&one_controller(file, set), base(file));
    let p = plan(&s, 0, "{}", 0);
    assert_eq!(
        p.horizon.output_interval,
        sampling(&p).ts,
        "one row per sample"
    );
    let setup = ArmSetup::from_plan(p).unwrap_or_else(|e| panic!("{e}"));
    let mut rec = ArmRecording::default();
    let f = simulate_arm(&setup, &mut rec, None).unwrap();
    assert!(f.stopped.is_none(), "{:?}", f.stopped);
    assert_eq!(
        rec.len() as u64,
        f.summary.overall.points,
        "every point logged"
    );
    let (row, _) = run_job(&s, &s.compare_jobs()[0], false, false);
    assert!(row.completed(), "{:?}", row.status);
    Logged {
        setup,
        rec,
        summary: f.summary,
        row,
    }
}

/// `√(mean_k (Δ²τ)_k² / 6)` over the rows k ≥ 2 with `t_k ≥ start`, where
/// `(Δ²τ)_k = τ_k − 2τ_{k−1} + τ_{k−2}` (its first terms may reach before `start`).
fn torque_noise(t: &[f64], tau: &[f64], start: f64) -> (f64, usize) {
    let (mut sum, mut count) = (0.0, 0);
    for k in 2..t.len() {
        if t[k] >= start {
            let d2 = tau[k] - 2.0 * tau[k - 1] + tau[k - 2];
            sum += d2 * d2;
            count += 1;
        }
    }
    ((sum / count as f64 / 6.0).sqrt(), count)
}

/// ‖e‖ at every row, from the e_i columns.
fn e_norm(rec: &ArmRecording, n: usize) -> Vec<f64> {
    (0..rec.len())
        .map(|k| {
            (0..n)
                .map(|i| rec.column(ArmQuantity::E(i))[k].powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .collect()
}

#[test]
fn torque_noise_settling_and_rms_error_recomputed_from_the_recording() {
    // 1 s at 2 kHz, payload at 0.3 s, a settling band of 3 mrad per joint.
    let l = logged(
        PLANAR,
        "{ \"simulation.t_end\" = 1.0, \"plant.payload.change.t\" = 0.3, \
         \"simulation.settle_band\" = 3e-3 }",
    );
    let plan = &l.setup.plan;
    let n = plan.joints();
    let t = l.rec.t();
    let start = plan.horizon.final_window_start();
    // Final window: the last 20 % of 1 s = 0.2 s, 400 samples and the row at t_end.
    assert_rel("window start", start, 0.8, 1e-12);

    // (a) torque noise per joint and their root-sum-square.
    let mut rss = 0.0;
    for i in 0..n {
        let tau = l.rec.column(ArmQuantity::Tau(i));
        let (sigma, count) = torque_noise(t, tau, start);
        assert!((400..=401).contains(&count), "{count} points in the window");
        let j = &l.summary.joints[i];
        assert_rel(
            &format!("joint {} final noise", i + 1),
            j.torque_noise_final,
            sigma,
            1e-9,
        );
        // The same estimator over the whole run (every point from the third).
        let (whole, count) = torque_noise(t, tau, f64::NEG_INFINITY);
        assert_eq!(count, t.len() - 2);
        assert_rel(
            &format!("joint {} noise", i + 1),
            j.torque_noise,
            whole,
            1e-9,
        );
        rss += sigma * sigma;
    }
    let rss = rss.sqrt();
    assert!(rss > 0.0);
    assert_rel("arm noise", l.summary.torque_noise_final, rss, 1e-9);
    assert_rel("results.csv noise", l.row.torque_noise_final, rss, 1e-9);

    // (b) settling after the pick-up: the last row at or after t_c with some |e_i|
    // outside its band, minus t_c.
    let tc = plan.plant.payload_change.as_ref().unwrap().t;
    assert_eq!(tc, 0.3);
    assert_eq!(plan.settle_bands, [3e-3, 3e-3]);
    let mut last = None;
    for (k, &tk) in t.iter().enumerate() {
        let out = (0..n).any(|i| l.rec.column(ArmQuantity::E(i))[k].abs() > plan.settle_bands[i]);
        if tk >= tc && out {
            last = Some(tk);
        }
    }
    let want = last.map_or(0.0, |u| u - tc);
    // Not vacuous: the arm leaves the band after the pick-up, and settles before the end.
    assert!(want > 0.0 && want < 0.7 - 0.01, "settling {want}");
    assert_rel(
        "settling_after_change",
        l.summary.settling_after_change,
        want,
        1e-12,
    );
    assert_rel(
        "results.csv settling",
        l.row.settling_after_change,
        want,
        1e-12,
    );

    // (d) RMS ‖e‖ over the final window: the trapezoid time average of ‖e‖²
    // (a step that straddles the window start counts by its share).
    let en = e_norm(&l.rec, n);
    let (mut int, mut span) = (0.0, 0.0);
    for k in 1..t.len() {
        let dt = t[k] - t[k - 1];
        let w = t[k] - t[k - 1].max(start);
        if w > 0.0 {
            int += 0.5 * dt * (en[k - 1].powi(2) + en[k].powi(2)) * (w / dt);
            span += w;
        }
    }
    let rms = (int / span).sqrt();
    assert_rel("rms ||e|| final", l.summary.overall.rms_e_final, rms, 1e-9);
    assert_eq!(l.row.rms_e_final, l.summary.overall.rms_e_final);
    let max_final = t
        .iter()
        .zip(&en)
        .filter(|(t, _)| **t >= start)
        .map(|(_, e)| *e)
        .fold(0.0, f64::max);
    assert_rel("max ||e|| final", l.row.max_e_final, max_final, 1e-12);
}

/// Box-edge arrivals and saturation of a run at Γ x 10^4 (the estimates hit their
/// box edges over and over), recomputed from the recording.
fn edges_and_saturation(file: &str) {
    let l = logged(
        file,
        "{ \"simulation.t_end\" = 0.6, \"plant.payload.change.t\" = 0.3, gamma_scale = 1e4 }",
    );
    let plan = &l.setup.plan;
    let t = l.rec.t();
    let start = plan.horizon.final_window_start();
    let (lo, hi) = (&plan.plant.theta_min, &plan.plant.theta_max);
    let free: Vec<usize> = (0..plan.num_params()).filter(|&j| lo[j] != hi[j]).collect();
    assert!(!free.is_empty());

    // (c) arrivals of a free θ̂_j on an edge from inside, counted in the final window
    // (the previous row may be before it), per free parameter per second of the window.
    let mut on = vec![false; plan.num_params()];
    let mut arrivals = 0u64;
    let mut span = (f64::NAN, f64::NAN);
    for (k, &tk) in t.iter().enumerate() {
        for &j in &free {
            let th = l.rec.column(ArmQuantity::ThetaHat(j))[k];
            let now = th <= lo[j] || th >= hi[j];
            if tk >= start && now && !on[j] {
                arrivals += 1;
            }
            on[j] = now;
        }
        if tk >= start {
            if span.0.is_nan() {
                span.0 = tk;
            }
            span.1 = tk;
        }
    }
    assert!(
        arrivals > 0,
        "no box-edge arrival: the test would be vacuous"
    );
    assert_rel("window span", span.1 - span.0, 0.12, 1e-9);
    let rate = arrivals as f64 / (free.len() as f64 * (span.1 - span.0));
    assert_rel("edge_rate_final", l.summary.edge_rate_final, rate, 1e-12);
    assert_rel("results.csv edge rate", l.row.edge_rate_final, rate, 1e-12);

    // saturated fraction = saturated points / points; the status column says which.
    let status = l.rec.column(ArmQuantity::Status);
    let sat = status.iter().filter(|&&s| s == 1.0).count() as u64;
    assert!(sat > 0, "no saturation: the test would be vacuous");
    assert_eq!(l.summary.overall.saturated, sat);
    assert_eq!(l.row.saturated, sat);
    assert_eq!(
        l.row.saturated_fraction,
        sat as f64 / l.summary.overall.points as f64
    );
    assert_eq!(l.summary.overall.points, t.len() as u64);
}

#[test]
fn edge_rate_and_saturated_fraction_recomputed_from_the_recording_at_a_large_gamma() {
    edges_and_saturation(PLANAR);
}

/// The PUMA 560's box has free parameters of negligible width (URDF rounding residue,
/// not "measurable"): they are still free parameters of the edge rate.
#[test]
fn edge_rate_counts_every_free_parameter_of_the_puma560() {
    edges_and_saturation(PUMA);
}

// ------------------------------------------------ 4. claims on hand-made rows

/// The count columns of results.csv (every other metric is a float).
const COUNTS: [&str; 4] = ["faults", "saturated", "covered", "vouched_failed"];

/// A completed row with every metric NaN (counts 0), read through serde as
/// results.csv rows are (`JobResult` derives `Deserialize`).
fn blank(controller: &str, condition: &str, seed: u32) -> JobResult {
    let mut t = Table::new();
    t.insert("index".into(), Value::Integer(0));
    t.insert("controller".into(), Value::String(controller.into()));
    t.insert("condition".into(), Value::String(condition.into()));
    t.insert("seed".into(), Value::Integer(seed.into()));
    t.insert("params".into(), Value::String(String::new()));
    t.insert("status".into(), Value::String("completed".into()));
    for m in Metric::ALL {
        let v = if COUNTS.contains(&m.name()) {
            Value::Integer(0)
        } else {
            Value::Float(f64::NAN)
        };
        t.insert(m.name().into(), v);
    }
    Value::Table(t)
        .try_into()
        .unwrap_or_else(|e| panic!("a new count column? add it to COUNTS: {e}"))
}

/// A study with these controllers, conditions and claim, built without a base
/// (the verdicts read only the names, the seeds and the claim).
fn claim_study(controllers: &[&str], conditions: &[&str], seeds: u32, claim: &str) -> Study {
    let mut text = format!("name = \"t\"\nbase = \"{PLANAR}\"\nseeds = {seeds}\n");
    for c in controllers {
        text += &format!("[[controllers]]\nname = \"{c}\"\n");
    }
    for c in conditions {
        text += &format!("[[conditions]]\nname = \"{c}\"\n");
    }
    text += claim;
    Study {
        spec: toml::from_str(&text).unwrap_or_else(|e| panic!("{e}")),
        base: Table::new(),
        path: arm_dir().join("claim_test.toml"),
        kind: dcarc_sim::PlantKind::Manipulator,
    }
}

const NOISE_CLAIM: &str =
    "[claim]\nkind = \"noise\"\nmetrics = [\"rms_e_final\", \"torque_noise_final\"]\n";

/// The rows of DCARC and ARC at condition `k`, two seeds each. DCARC's final RMS
/// ‖e‖ is 1e-3 and 3e-3 (mean 2e-3: one seed above ARC's 2.5e-3, the mean decides),
/// its torque noise `dcarc_noise` in both; ARC's are 2.5e-3 and 2.0. The ratios:
/// 0.8 for the error, `dcarc_noise / 2` for the torque noise.
fn noise_pair(k: &str, dcarc_noise: f64) -> Vec<JobResult> {
    let mut rows = Vec::new();
    for (seed, e) in [(0, 1e-3), (1, 3e-3)] {
        let mut r = blank("DCARC", k, seed);
        (r.rms_e_final, r.torque_noise_final) = (e, dcarc_noise);
        rows.push(r);
        let mut r = blank("ARC", k, seed);
        (r.rms_e_final, r.torque_noise_final) = (2.5e-3, 2.0);
        rows.push(r);
    }
    rows
}

#[test]
fn the_noise_claim_needs_every_listed_metric_below_arc_at_a_condition() {
    let conds = ["2^16", "2^12"];
    let s = claim_study(&["DCARC", "ARC"], &conds, 2, NOISE_CLAIM);
    let rows = |a: f64, b: f64| [noise_pair(conds[0], a), noise_pair(conds[1], b)].concat();
    let verdict = |s: &Study, rows: Vec<JobResult>| evaluate_claim(s, &rows, &Vec::new()).unwrap();
    // Both ratios below 1 at both conditions (0.8 and 0.5).
    let v = verdict(&s, rows(1.0, 1.0));
    assert_eq!(v.verdict, Outcome::Pass, "{:#?}", v.evidence);
    assert!(
        v.evidence[0].contains("rms_e_final")
            && v.evidence[0].contains("ratio = 0.800")
            && v.evidence[0].contains("ratio = 0.500"),
        "{:?}",
        v.evidence
    );
    assert!(v
        .criterion
        .contains("rms_e_final and torque_noise_final are all below"));
    // The torque noise fails at one condition: 3.0 / 2.0 = 1.5.
    let v = verdict(&s, rows(1.0, 3.0));
    assert_eq!(v.verdict, Outcome::Mixed, "{:#?}", v.evidence);
    assert!(v.evidence[1].contains("ratio = 1.500"), "{:?}", v.evidence);
    // At none: a ratio of exactly 1 (2.0 / 2.0) is not below 1.
    let v = verdict(&s, rows(2.0, 3.0));
    assert_eq!(v.verdict, Outcome::Fail, "{:#?}", v.evidence);
    // The same rows judged on the error alone (the default metric list) pass: the
    // torque-noise metric is what made them MIXED and FAIL.
    let s1 = claim_study(&["DCARC", "ARC"], &conds, 2, "[claim]\nkind = \"noise\"\n");
    assert_eq!(verdict(&s1, rows(1.0, 3.0)).verdict, Outcome::Pass);
    assert_eq!(verdict(&s1, rows(2.0, 3.0)).verdict, Outcome::Pass);
}

const FAST_CLAIM: &str = "[claim]\nkind = \"fast_adaptation\"\ntolerance = 5e-3\n\
     saturation_max = 0.05\nedge_rate_max = 1.0\nsettling = \"settling_after_change\"\n\
     settle_at = \"largest\"\n";

const GAMMAS: [&str; 3] = ["Gamma x1", "Gamma x10", "Gamma x100"];

/// A fast-adaptation row: final max ‖e‖, saturated fraction, edge rate, settling.
fn fa(c: &str, k: usize, seed: u32, e: f64, sat: f64, edge: f64, settle: f64) -> JobResult {
    let mut r = blank(c, GAMMAS[k], seed);
    r.max_e_final = e;
    r.saturated_fraction = sat;
    r.edge_rate_final = edge;
    r.settling_after_change = settle;
    r
}

/// Two seeds of a tolerated run (e 1e-3, 1 % saturated, 0.5 arrivals/s) settling in `settle`.
fn ok2(c: &str, k: usize, settle: f64) -> [JobResult; 2] {
    [
        fa(c, k, 0, 1e-3, 0.01, 0.5, settle),
        fa(c, k, 1, 2e-3, 0.0, 0.0, settle),
    ]
}

fn fast_study(settle_at: &str) -> Study {
    let claim = FAST_CLAIM.replace("\"largest\"", settle_at);
    claim_study(&["DCARC", "ARC", "Slotine-Li"], &GAMMAS, 2, &claim)
}

/// ARC tolerates Γ x1 and x10 (settling 0.4 s, 0.3 s) but not x100, where one of its
/// two repetitions saturates 20 % of the samples; Slotine-Li (no projection: NaN edge
/// rate) tolerates all three.
fn arc_and_ac() -> Vec<JobResult> {
    let mut rows = Vec::new();
    rows.extend(ok2("ARC", 0, 0.4));
    rows.extend(ok2("ARC", 1, 0.3));
    rows.push(fa("ARC", 2, 0, 1e-3, 0.01, 0.2, 0.2));
    rows.push(fa("ARC", 2, 1, 1e-3, 0.2, 0.2, 0.2));
    for k in 0..3 {
        rows.push(fa("Slotine-Li", k, 0, 1e-3, 0.0, f64::NAN, 0.5));
        rows.push(fa("Slotine-Li", k, 1, 1e-3, 0.0, f64::NAN, 0.5));
    }
    rows
}

#[test]
fn fast_adaptation_verdicts_on_hand_made_rows() {
    let s = fast_study("\"largest\"");
    let verdict = |s: &Study, rows: &[JobResult]| evaluate_claim(s, rows, &Vec::new()).unwrap();

    // PASS: DCARC tolerates all three (a superset of ARC's two) and at its largest,
    // Γ x100, settles in 0.2 s <= ARC's 0.3 s at its largest, Γ x10.
    let mut pass = arc_and_ac();
    pass.extend(ok2("DCARC", 0, 0.5));
    pass.extend(ok2("DCARC", 1, 0.35));
    pass.extend(ok2("DCARC", 2, 0.2));
    assert_eq!(tolerated(&s, &pass, "ARC"), [0, 1]);
    assert_eq!(tolerated(&s, &pass, "DCARC"), [0, 1, 2]);
    assert_eq!(
        tolerated(&s, &pass, "Slotine-Li"),
        [0, 1, 2],
        "NaN edge rate passes"
    );
    let v = verdict(&s, &pass);
    assert_eq!(v.verdict, Outcome::Pass, "{:#?}", v.evidence);
    assert!(
        v.evidence.iter().any(|e| e.contains("ARC under Gamma x100")
            && e.contains("1 of 2")
            && e.contains("saturated fraction 0.200")),
        "{:#?}",
        v.evidence
    );

    // MIXED: the same tolerated sets, but DCARC settles in 0.45 s at Γ x100, slower than
    // ARC's 0.3 s, although its fastest (0.1 s at Γ x10) is faster.
    let mut slow = arc_and_ac();
    slow.extend(ok2("DCARC", 0, 0.5));
    slow.extend(ok2("DCARC", 1, 0.1));
    slow.extend(ok2("DCARC", 2, 0.45));
    let v = verdict(&s, &slow);
    assert_eq!(v.verdict, Outcome::Mixed, "{:#?}", v.evidence);
    // ... and the same rows compared at the fastest tolerated Γ pass (0.1 <= 0.3).
    assert_eq!(
        verdict(&fast_study("\"fastest\""), &slow).verdict,
        Outcome::Pass
    );

    // FAIL: DCARC tolerates fewer: at Γ x10 one repetition's error is 6e-3 > 5e-3, at
    // Γ x100 one's estimates chatter at the edges (2 arrivals/s > 1).
    let mut fewer = arc_and_ac();
    fewer.extend(ok2("DCARC", 0, 0.1));
    fewer.push(fa("DCARC", 1, 0, 6e-3, 0.0, 0.0, 0.1));
    fewer.push(fa("DCARC", 1, 1, 1e-3, 0.0, 0.0, 0.1));
    fewer.push(fa("DCARC", 2, 0, 1e-3, 0.0, 0.5, 0.1));
    fewer.push(fa("DCARC", 2, 1, 1e-3, 0.0, 2.0, 0.1));
    assert_eq!(tolerated(&s, &fewer, "DCARC"), [0]);
    let v = verdict(&s, &fewer);
    assert_eq!(v.verdict, Outcome::Fail, "{:#?}", v.evidence);
    assert!(
        v.evidence
            .iter()
            .any(|e| e.contains("DCARC under Gamma x100")
                && e.contains("box-edge arrivals 2.000/s > 1")),
        "{:#?}",
        v.evidence
    );
    // For information: without the edge rule DCARC would tolerate Γ x1 and x100.
    assert!(
        v.evidence
            .iter()
            .any(|e| e.contains("DCARC without the box-edge rule") && e.contains("2/3")),
        "{:#?}",
        v.evidence
    );

    // FAIL too: as many as ARC (the same two), settling slower at the largest (0.5 > 0.3).
    let mut same = arc_and_ac();
    same.extend(ok2("DCARC", 0, 0.1));
    same.extend(ok2("DCARC", 1, 0.5));
    same.push(fa("DCARC", 2, 0, 1.0, 0.0, 0.0, 0.1));
    same.push(fa("DCARC", 2, 1, 1.0, 0.0, 0.0, 0.1));
    assert_eq!(verdict(&s, &same).verdict, Outcome::Fail);
    // MIXED: as many, but not the same ones (DCARC: x1 and x100; ARC: x1 and x10).
    let mut other = arc_and_ac();
    other.extend(ok2("DCARC", 0, 0.1));
    other.push(fa("DCARC", 1, 0, 1.0, 0.0, 0.0, 0.1));
    other.push(fa("DCARC", 1, 1, 1.0, 0.0, 0.0, 0.1));
    other.extend(ok2("DCARC", 2, 0.1));
    assert_eq!(tolerated(&s, &other, "DCARC"), [0, 2]);
    assert_eq!(verdict(&s, &other).verdict, Outcome::Mixed);
}

#[test]
fn a_run_is_tolerated_by_the_error_torque_and_edge_rules_at_their_bounds() {
    let claim: ClaimSpec = toml::from_str::<Table>(FAST_CLAIM).unwrap()["claim"]
        .clone()
        .try_into()
        .unwrap();
    let ok = |e, sat, edge| tolerated_run(&claim, &fa("DCARC", 0, 0, e, sat, edge, 0.1));
    assert!(ok(5e-3, 0.05, 1.0), "every bound is inclusive");
    assert!(!ok(5.000001e-3, 0.0, 0.0), "error above the tolerance");
    assert!(!ok(f64::NAN, 0.0, 0.0), "error not measured");
    assert!(!ok(1e-3, 0.0500001, 0.0), "saturated too often");
    assert!(!ok(1e-3, 0.0, 1.0000001), "chattering at the edges");
    assert!(
        ok(1e-3, 0.0, f64::NAN),
        "a law without projection passes the edge rule"
    );
    let mut failed = fa("DCARC", 0, 0, 1e-3, 0.0, 0.0, 0.1);
    failed.status = RunStatus::Diverged;
    assert!(
        !tolerated_run(&claim, &failed),
        "a run that did not complete"
    );
    // Rules a claim does not set are not checked.
    let mut bare = claim.clone();
    bare.saturation_max = None;
    bare.edge_rate_max = None;
    assert!(tolerated_run(
        &bare,
        &fa("DCARC", 0, 0, 1e-3, 0.9, 100.0, 0.1)
    ));
}

// ------------------------------------------------------------------ 5. timing

#[test]
fn study_step_timing_gives_ordered_quartiles_for_every_controller() {
    let s = Study::from_file(&arm_dir().join("planar2_claim1_computation.toml"))
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(s.manipulator());
    assert_eq!(s.spec.controllers.len(), 3);
    for ci in 0..3 {
        let t = time_study_controller(&s, ci, 200, 9).unwrap_or_else(|e| panic!("{e}"));
        let name = &s.spec.controllers[ci].name;
        for x in [t.q1_ns, t.median_ns, t.q3_ns] {
            assert!(x.is_finite() && x > 0.0, "{name}: {t:?}");
        }
        assert!(
            t.q1_ns <= t.median_ns && t.median_ns <= t.q3_ns,
            "{name}: {t:?}"
        );
    }
}

// ---------------------------------------------------------- 6. end to end

#[test]
fn a_short_arm_study_end_to_end_keeps_every_row_of_the_zoom_window() {
    // 4.2 s at 2 kHz: 8400 rows, more than twice the 4000 kept, so the recording thins
    // (every second row) outside the last 0.1 s.
    let spec = format!(
        "name = \"t\"\nbase = \"{PLANAR}\"\nset = {{ \"simulation.t_end\" = 4.2 }}\n\
         [[controllers]]\nname = \"DCARC\"\nset = {{ law = \"dcarc\", y_d = \"table\" }}\n\
         [[controllers]]\nname = \"ARC\"\nset = {{ law = \"arc\" }}\n\
         [[controllers]]\nname = \"PD\"\nset = {{ law = \"pd\", k_p = [300.0, 100.0], k_d = [60.0, 20.0] }}\n\
         [[conditions]]\nname = \"2^14 counts/rev\"\nset = {{ encoder_bits = 14 }}\n"
    );
    let s = study(&spec, base(PLANAR));
    let jobs = s.compare_jobs();
    assert_eq!(jobs.len(), 3);
    let out = run_jobs(&s, &jobs, false, true, &|| {});
    let p = plan(&s, 0, "{ encoder_bits = 14 }", 0);
    let h = &p.horizon;
    let (a, b) = zoom_window(h);
    // min(final window 0.84 s, 0.1 s) before t_end.
    assert_rel("zoom start", a, 4.1, 1e-12);
    assert_eq!(b, 4.2);
    let dt = h.output_interval;
    assert_eq!(dt, 5e-4);
    for (r, rec) in &out {
        assert!(r.completed(), "{}: {:?}", r.controller, r.status);
        assert!(r.rms_e_final.is_finite() && r.torque_noise_final > 0.0);
        let Some(StudyRecording::Arm(rec)) = rec else {
            panic!("{}: no arm recording", r.controller)
        };
        let t = rec.t();
        assert_eq!(*t.last().unwrap(), 4.2, "{}: the final row", r.controller);
        let inside: Vec<f64> = t.iter().copied().filter(|&x| x >= a && x <= b).collect();
        // 4.1 s … 4.1995 s and the row at 4.2 s (the first may fall a rounding off 4.1).
        assert!((200..=201).contains(&inside.len()), "{}", inside.len());
        for w in inside.windows(2) {
            assert_rel("step in the zoom window", w[1] - w[0], dt, 1e-6);
        }
        let before: Vec<f64> = t.iter().copied().filter(|&x| x < a).collect();
        assert!(
            before.len() < 4300,
            "{}: not thinned ({})",
            r.controller,
            before.len()
        );
        for w in before.windows(2) {
            assert_rel("step before the window", w[1] - w[0], 2.0 * dt, 1e-6);
        }
    }
    // The kept rows are the rows of the full recording of the same run: every second
    // row, and every row of the zoom window.
    let setup = ArmSetup::from_plan(p).unwrap();
    let mut full = ArmRecording::default();
    simulate_arm(&setup, &mut full, None).unwrap();
    let Some(StudyRecording::Arm(thin)) = &out[0].1 else {
        unreachable!()
    };
    let ft = full.t();
    let kept: Vec<usize> = (0..full.len())
        .filter(|&k| k % 2 == 0 || (ft[k] >= a && ft[k] <= b))
        .collect();
    assert_eq!(thin.len(), kept.len());
    for q in [ArmQuantity::T, ArmQuantity::Tau(0), ArmQuantity::E(1)] {
        let want: Vec<f64> = kept.iter().map(|&k| full.column(q)[k]).collect();
        assert_eq!(thin.column(q), want.as_slice(), "{q:?}");
    }
}

#[test]
fn the_noise_of_each_law_term_and_the_mean_k_n_recomputed_from_the_recording() {
    // DCARC at 2^14 counts: every term of the law carries some noise.
    let l = logged(
        PLANAR,
        "{ \"simulation.t_end\" = 1.0, \"plant.payload.change.t\" = 0.3, encoder_bits = 14 }",
    );
    let plan = &l.setup.plan;
    let n = plan.joints();
    let t = l.rec.t();
    let start = plan.horizon.final_window_start();
    // √Σ_i σ_i² of one term's columns.
    let rss = |col: &dyn Fn(usize) -> Vec<f64>| -> f64 {
        (0..n)
            .map(|i| torque_noise(t, &col(i), start).0.powi(2))
            .sum::<f64>()
            .sqrt()
    };
    let c = |q: ArmQuantity| l.rec.column(q).to_vec();
    let tn = &l.summary.term_noise_final;
    let model = rss(&|i| c(ArmQuantity::TauModel(i)));
    let ks = rss(&|i| c(ArmQuantity::TauKs(i)));
    let kn = rss(&|i| c(ArmQuantity::TauKn(i)));
    let robust = rss(&|i| c(ArmQuantity::TauS2(i)));
    let pd = rss(&|i| {
        let a = c(ArmQuantity::TauPd(i));
        let b = c(ArmQuantity::TauDcal(i));
        a.iter().zip(&b).map(|(x, y)| x + y).collect()
    });
    for (what, got, want) in [
        ("model", tn.model, model),
        ("K_s s", tn.k_s, ks),
        ("k_n s", tn.k_n, kn),
        ("robust", tn.robust, robust),
    ] {
        assert!(want > 0.0, "{what}: no noise at 2^14 counts");
        assert_rel(&format!("{what} term noise"), got, want, 1e-9);
    }
    // DCARC has no PD term.
    assert_eq!(tn.pd, 0.0);
    assert_eq!(pd, 0.0);
    // The row carries the same numbers.
    assert_rel("row model", l.row.noise_model_final, model, 1e-9);
    assert_rel("row k_n", l.row.noise_kn_final, kn, 1e-9);
    // The mean k_n over the final window's points.
    let k = l.rec.column(ArmQuantity::KN);
    let (sum, count) = t
        .iter()
        .zip(k)
        .filter(|(t, _)| **t >= start)
        .fold((0.0, 0), |(s, c), (_, k)| (s + k, c + 1));
    assert!(count > 0);
    assert_rel("mean k_n", l.summary.k_n_final, sum / count as f64, 1e-12);
    assert!(l.summary.k_n_final > 0.0);
}

#[test]
fn an_arm_sweep_sharded_in_three_gives_the_unsharded_rows() {
    // DCARC and ARC over Γ × encoder bits (2 × 2), 0.4 s each: 8 jobs.
    let spec = "name = \"sweep\"\nbase = \"planar2_base.toml\"\n\
        set = { \"simulation.t_end\" = 0.4, \"plant.payload.change.t\" = 0.2 }\n\
        [[controllers]]\nname = \"DCARC\"\nset = { law = \"dcarc\", y_d = \"table\" }\n\
        [[controllers]]\nname = \"ARC\"\nset = { law = \"arc\" }\n\
        [sweep]\nmetric = \"torque_noise_final\"\naxes = [\n\
          { name = \"gamma_scale\", values = [1.0, 100.0] },\n\
          { name = \"encoder_bits\", values = [12.0, 16.0] },\n]\n";
    let s = study(spec, base(PLANAR));
    let all = s.sweep_jobs(None);
    assert_eq!(all.len(), 8);
    let whole = run_jobs(&s, &all, true, false, &|| ());
    let mut sharded: Vec<JobResult> = (0..3)
        .flat_map(|i| {
            let jobs = s.sweep_jobs(Some((i, 3)));
            run_jobs(&s, &jobs, true, false, &|| ())
                .into_iter()
                .map(|(r, _)| r)
        })
        .collect();
    sharded.sort_by_key(|r| r.index);
    let whole: Vec<String> = whole.iter().map(|(r, _)| row_text(r)).collect();
    let sharded: Vec<String> = sharded.iter().map(row_text).collect();
    assert_eq!(whole, sharded);
    // The grid reached the runs: coarser encoders, more torque noise (each controller, Γ × 1).
    let rows: Vec<JobResult> = run_jobs(&s, &all, true, false, &|| ())
        .into_iter()
        .map(|(r, _)| r)
        .collect();
    for c in ["DCARC", "ARC"] {
        let at = |bits: &str| {
            rows.iter()
                .find(|r| {
                    r.controller == c
                        && r.params.contains("gamma_scale=1;")
                        && r.params.ends_with(&format!("encoder_bits={bits}"))
                })
                .unwrap_or_else(|| panic!("{c} {bits}"))
                .torque_noise_final
        };
        assert!(at("12") > at("16"), "{c}: {} vs {}", at("12"), at("16"));
    }
}

#[test]
fn a_condition_with_a_repetition_that_did_not_complete_does_not_count() {
    let conds = ["2^16", "2^12"];
    let s = claim_study(&["DCARC", "ARC"], &conds, 2, NOISE_CLAIM);
    // PASS on the numbers, but one ARC repetition at 2^12 diverged (its metrics NaN,
    // skipped by the means): that condition must not count.
    let mut rows = [noise_pair(conds[0], 1.0), noise_pair(conds[1], 1.0)].concat();
    let v = evaluate_claim(&s, &rows, &Vec::new()).unwrap();
    assert_eq!(v.verdict, Outcome::Pass);
    let r = rows
        .iter_mut()
        .find(|r| r.controller == "ARC" && r.condition == conds[1] && r.seed == 1)
        .unwrap();
    r.status = RunStatus::Diverged;
    (r.rms_e_final, r.torque_noise_final) = (f64::NAN, f64::NAN);
    let v = evaluate_claim(&s, &rows, &Vec::new()).unwrap();
    assert_eq!(v.verdict, Outcome::Mixed, "{:#?}", v.evidence);
    assert!(v.evidence[1].contains("NOT COUNTED"), "{:?}", v.evidence);
}

#[test]
fn settle_at_largest_needs_ascending_gamma_multipliers() {
    let spec = |g: [f64; 3]| {
        let mut t = "name = \"t\"\nbase = \"planar2_base.toml\"\n\
            [[controllers]]\nname = \"DCARC\"\nset = { law = \"dcarc\" }\n"
            .to_string();
        for x in g {
            t += &format!("[[conditions]]\nname = \"G{x}\"\nset = {{ gamma_scale = {x:?} }}\n");
        }
        t + "[claim]\nkind = \"fast_adaptation\"\ntolerance = 1e-3\nsettle_at = \"largest\"\n"
    };
    assert!(try_study(&spec([0.1, 1.0, 10.0]), base(PLANAR)).is_ok());
    let e = try_study(&spec([1.0, 10.0, 0.1]), base(PLANAR))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("claim.settle_at") && e.contains("ascending"),
        "{e}"
    );
}
