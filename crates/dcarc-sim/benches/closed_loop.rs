//! Closed-loop simulation throughput (`cargo bench -p dcarc-sim --bench closed_loop`).
//!
//! Every run is built from a scenario TOML string (the first-order DCARC
//! plant of `examples/first_order_dcarc.toml`, δ_φ from the catalogue),
//! resolved and designed once (`Plan::from_toml_str`, `Setup::from_plan`),
//! outside the timing; each iteration is one whole
//! `simulate(&setup, &mut NullObserver)`.
//!
//! - `sampled`: 10 kHz for 10 s (10⁵ samples), 4 RK4 sub-steps per sample,
//!   φ_d on-line and from the off-line table; throughput in samples/s.
//! - `continuous`: fixed-step RK4 (h = 1e-4, 10⁵ steps) and Dormand–Prince
//!   5(4) (rtol 1e-8, atol 1e-10) over 10 s; throughput in right-hand-side
//!   evaluations/s (one rhs = reference + law + plant).
//! - `components`: what one sample or one rhs is made of — a controller step
//!   on the scenario's `Dyn` controller, one reference evaluation, one plant
//!   evaluation, one RK4 step of the plant alone. The overhead of the loop
//!   is the per-sample time minus `ref + step + substeps × rk4_step`
//!   (sampled) or the per-rhs time minus `ref + evaluate + plant` (continuous);
//!   BENCHMARKS.md does this arithmetic.
//!
//! Rows are logged every 10 ms (1 000 rows per run) into a `NullObserver`.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use dcarc::StepInput;
use dcarc_sim::integrate::{OdeSystem, Rk4};
use dcarc_sim::sim::NullObserver;
use dcarc_sim::siso::Plant;
use dcarc_sim::siso::{simulate, Plan, Setup};
use std::hint::black_box;
use std::time::Duration;

/// Plant, reference and controller shared by every run.
const BASE: &str = r#"
name = "bench_first_order_dcarc"

[plant]
order = 1
regressor = [
    { kind = "constant" },
    { kind = "sin", omega = 2.0 },
    { kind = "tanh", c = 0.05 },
    { kind = "signed_square" },
]
theta = [0.5, 1.0, -0.8, -0.3]
theta_min = [-1.0, 0.0, -2.0, -1.0]
theta_max = [1.0, 2.0, 0.0, 0.5]
x0 = [0.3]
disturbance = { kind = "sinusoid", amplitude = 0.2, frequency_hz = 2.0 }

[reference]
kind = "sinusoids"
terms = [
    { amplitude = 1.0, frequency_hz = 0.25 },
    { amplitude = 0.3, frequency_hz = 0.7, phase_rad = 1.0 },
]
"#;

/// 4 sub-steps per sample.
const SUBSTEPS: usize = 4;

fn setup(controller_extra: &str, simulation: &str) -> Setup {
    let text = format!(
        "{BASE}\n[controller]\nlaw = \"dcarc\"\nk = 10.0\nepsilon = 0.005\n\
         gamma = [20.0, 20.0, 20.0, 20.0]\ndelta_phi = \"catalogue\"\n{controller_extra}\n\
         [simulation]\n{simulation}\n"
    );
    let plan = Plan::from_toml_str(&text).expect("bench scenario resolves");
    Setup::from_plan(plan).expect("bench scenario designs")
}

fn sampled(phi_d: &str) -> Setup {
    setup(
        &format!("phi_d = \"{phi_d}\""),
        &format!(
            "mode = \"sampled\"\nsample_period = 1e-4\nsubsteps = {SUBSTEPS}\nt_end = 10.0\noutput_interval = 0.01"
        ),
    )
}

fn continuous(integrator: &str) -> Setup {
    setup(
        "",
        &format!(
            "mode = \"continuous\"\nintegrator = \"{integrator}\"\nstep = 1e-4\nrtol = 1e-8\natol = 1e-10\n\
             t_end = 10.0\noutput_interval = 0.01"
        ),
    )
}

fn closed_loop(c: &mut Criterion) {
    let mut g = c.benchmark_group("closed_loop/sampled_10kHz_10s");
    for phi_d in ["online", "table"] {
        let s = sampled(phi_d);
        let summary = simulate(&s, &mut NullObserver).expect("runs");
        g.throughput(Throughput::Elements(summary.controller_evaluations));
        g.bench_function(format!("phi_d_{phi_d}"), |b| {
            b.iter(|| black_box(simulate(black_box(&s), &mut NullObserver).unwrap().rows))
        });
    }
    g.finish();

    let mut g = c.benchmark_group("closed_loop/continuous_10s");
    for integrator in ["rk4", "dopri5"] {
        let s = continuous(integrator);
        let summary = simulate(&s, &mut NullObserver).expect("runs");
        println!(
            "continuous {integrator}: {} rhs evaluations, {} law evaluations, {} rows",
            summary.rhs_evaluations, summary.controller_evaluations, summary.rows
        );
        g.throughput(Throughput::Elements(summary.rhs_evaluations));
        g.bench_function(integrator, |b| {
            b.iter(|| black_box(simulate(black_box(&s), &mut NullObserver).unwrap().rows))
        });
    }
    g.finish();
}

/// The plant alone under a held input (what the sampled loop integrates).
struct Held {
    plant: Plant,
    u: f64,
}

impl OdeSystem for Held {
    fn rhs(&mut self, t: f64, x: &[f64], dx: &mut [f64]) {
        self.plant.derivative(t, x, self.u, dx);
    }
}

fn components(c: &mut Criterion) {
    const CALLS: usize = 1000;
    let s = sampled("online");
    let ctrl = s.controller.law().expect("an ARC-family law");
    let mut y_d = vec![0.0; 2];
    s.reference.eval(0.0, &mut y_d);
    let x0 = s.plan.plant.x0.clone();
    let mut state = ctrl.initial_state(&s.theta_hat0, &x0, &y_d[..1]).unwrap();
    let theta0 = state.theta_hat.clone();
    let mut out = ctrl.new_output();
    // A thousand (t, x, y_d) points along the reference, with a tracking error.
    let pts: Vec<(f64, f64, [f64; 2])> = (0..CALLS)
        .map(|k| {
            let t = k as f64 * 1e-3;
            let mut yd = [0.0; 2];
            s.reference.eval(t, &mut yd);
            (t, yd[0] + 0.05 * (13.0 * t).sin(), yd)
        })
        .collect();

    let mut g = c.benchmark_group("closed_loop/components");
    g.throughput(Throughput::Elements(CALLS as u64));
    g.bench_function("reference_eval", |b| {
        let mut buf = [0.0; 2];
        b.iter(|| {
            let mut acc = 0.0;
            for &(t, _, _) in &pts {
                s.reference.eval(black_box(t), &mut buf);
                acc += buf[1];
            }
            acc
        })
    });
    g.bench_function("controller_step_dyn", |b| {
        b.iter(|| {
            state.theta_hat.copy_from(&theta0);
            let mut acc = 0.0;
            for (t, x, yd) in &pts {
                let input = StepInput {
                    t: *t,
                    x: std::slice::from_ref(x),
                    y_d: yd,
                    phi_d: None,
                };
                acc += ctrl.step(&mut state, black_box(&input), 1e-4, &mut out);
            }
            acc
        })
    });
    g.bench_function("controller_evaluate_dyn", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for (t, x, yd) in &pts {
                let input = StepInput {
                    t: *t,
                    x: std::slice::from_ref(x),
                    y_d: yd,
                    phi_d: None,
                };
                ctrl.evaluate(&state, black_box(&input), &mut out);
                acc += out.u;
            }
            acc
        })
    });
    let mut plant = s.plant.clone();
    g.bench_function("plant_eval", |b| {
        let mut dx = [0.0];
        b.iter(|| {
            let mut acc = 0.0;
            for (t, x, _) in &pts {
                plant.derivative(black_box(*t), std::slice::from_ref(x), 0.5, &mut dx);
                acc += dx[0];
            }
            acc
        })
    });
    let mut held = Held {
        plant: s.plant.clone(),
        u: 0.5,
    };
    let mut rk4 = Rk4::new(1);
    g.bench_function("rk4_plant_step", |b| {
        b.iter(|| {
            let mut x = [0.3];
            for &(t, _, _) in &pts {
                rk4.step(&mut held, black_box(t), &mut x, 2.5e-5);
            }
            x[0]
        })
    });
    g.finish();
}

/// Sweep scaling: the same 24 runs of a small study on a pool of 1 and of 2
/// worker threads, timed side by side (interleaved rounds), as `dcarc sweep`
/// runs them. Prints the median speed-up; target ≥ 1.8× on 2 cores.
fn sweep_scaling(_c: &mut Criterion) {
    use dcarc_sim::study::{run_jobs, Study, StudySpec};
    let base_text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/first_order_dcarc_sampled.toml"
    ))
    .expect("example");
    let base: toml::Table = base_text.parse().expect("toml");
    let spec: StudySpec = toml::from_str(
        r#"
name = "scaling"
base = "unused"
seeds = 2
set = { "simulation.t_end" = 2.0 }
controllers = [{ name = "DCARC", set = { law = "dcarc" } }, { name = "ARC", set = { law = "arc", phi_d = "online" } }]
[sweep]
axes = [{ name = "gamma_scale", values = [0.0, 1.0, 10.0] }, { name = "noise_scale", values = [0.0, 5.0] }]
"#,
    )
    .expect("study");
    let study = Study::new(spec, base, "scaling.toml".into()).expect("valid study");
    let jobs = study.sweep_jobs(None);
    let pools: Vec<rayon::ThreadPool> = [1, 2]
        .iter()
        .map(|&t| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(t)
                .build()
                .expect("pool")
        })
        .collect();
    let mut times = [Vec::new(), Vec::new()];
    for round in 0..7 {
        for i in 0..2 {
            let i = if round % 2 == 0 { i } else { 1 - i };
            let start = std::time::Instant::now();
            let r = pools[i].install(|| run_jobs(&study, &jobs, true, false, &|| ()));
            black_box(r);
            times[i].push(start.elapsed().as_secs_f64());
        }
    }
    for t in times.iter_mut() {
        t.sort_by(f64::total_cmp);
    }
    let (t1, t2) = (times[0][3], times[1][3]);
    println!(
        "sweep_scaling: {} runs; 1 thread {:.3} s, 2 threads {:.3} s (medians of 7 interleaved rounds); speed-up {:.2}x (target >= 1.8x)",
        jobs.len(),
        t1,
        t2,
        t1 / t2
    );
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(3));
    targets = closed_loop, components, sweep_scaling
}
criterion_main!(benches);
