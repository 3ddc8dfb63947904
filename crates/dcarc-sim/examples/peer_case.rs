//! The dcarc side of the peer comparison in `bench/peers/` (run by
//! `bench/peers/run.sh`; the Python side is `bench/peers/peers.py`).
//!
//! The case: first-order DCARC (§3) in continuous time on
//! `ẋ = θ_1 + θ_2 sin 2x + θ_3 tanh(x/0.05) + θ_4 x|x| + Δ(t) + u`,
//! `Δ = 0.2 sin(2π·2 t)`, `y_d = sin(2π·0.25 t) + 0.3 sin(2π·0.7 t + 1)`,
//! tanh robust term (15), element-wise h, constant δ_φ (so `k_s1 = k + δ_φ`),
//! 10 s, rows every 10 ms. Every number here is repeated in `peers.py`.
//!
//! ```text
//! cargo run --release -p dcarc-sim --example peer_case -- \
//!     <dopri5|rk4> <rtol> <atol> <rk4 step> <repetitions> <trajectory.csv>
//! ```
//!
//! Prints one JSON object: the wall time of each `simulate` call (measured
//! in-process around the call, scenario parsing and design excluded), their
//! median, the integrator's right-hand-side evaluations
//! (`RunSummary.rhs_evaluations`) and where the trajectory went
//! (`t, x, θ̂_1..θ̂_4` per logged row).

use dcarc_sim::sim::Recording;
use dcarc_sim::{simulate, Scenario, Setup};
use std::io::Write;
use std::time::Instant;

const CASE: &str = r#"
name = "peer_case"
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

[controller]
law = "dcarc"
k = 10.0
epsilon = 0.05
gamma = [2.0, 2.0, 2.0, 2.0]
delta_phi = "constant"
delta_phi_value = [47.0]
"#;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() != 6 {
        eprintln!(
            "usage: peer_case <dopri5|rk4> <rtol> <atol> <rk4 step> <repetitions> <trajectory.csv>"
        );
        std::process::exit(2);
    }
    let integrator = &args[0];
    let rtol: f64 = args[1].parse().expect("rtol");
    let atol: f64 = args[2].parse().expect("atol");
    let step: f64 = args[3].parse().expect("step");
    let reps: usize = args[4].parse().expect("repetitions");
    let text = format!(
        "{CASE}\n[simulation]\nmode = \"continuous\"\nintegrator = \"{integrator}\"\n\
         rtol = {rtol:e}\natol = {atol:e}\nstep = {step:e}\nt_end = 10.0\noutput_interval = 0.01\n"
    );
    let scenario = Scenario::from_toml_str(&text).expect("peer case parses");
    let setup = Setup::new(&scenario).expect("peer case designs");

    let mut times = Vec::with_capacity(reps);
    let mut last = None;
    for _ in 0..reps.max(1) {
        let mut rec = Recording::default();
        let start = Instant::now();
        let summary = simulate(&setup, &mut rec).expect("peer case runs");
        times.push(start.elapsed().as_secs_f64());
        last = Some((summary, rec));
    }
    let (summary, rec) = last.expect("at least one run");
    let mut sorted = times.clone();
    sorted.sort_by(f64::total_cmp);
    let median = sorted[sorted.len() / 2];

    let mut f = std::io::BufWriter::new(std::fs::File::create(&args[5]).expect("csv"));
    writeln!(f, "t,x,theta_hat_1,theta_hat_2,theta_hat_3,theta_hat_4").unwrap();
    for i in 0..rec.t.len() {
        write!(f, "{:.17e},{:.17e}", rec.t[i], rec.y[i]).unwrap();
        for col in &rec.theta_hat {
            write!(f, ",{:.17e}", col[i]).unwrap();
        }
        writeln!(f).unwrap();
    }
    f.flush().unwrap();

    let k_s1 = setup.controller.law().map_or(f64::NAN, |c| c.k_s1());
    let json = serde_json::json!({
        "integrator": integrator,
        "rtol": rtol,
        "atol": atol,
        "step": step,
        "times_s": times,
        "median_s": median,
        "rhs_evaluations": summary.rhs_evaluations,
        "controller_evaluations": summary.controller_evaluations,
        "rows": summary.rows,
        "k_s1": k_s1,
        "theta_hat_final": summary.theta_hat_final,
    });
    println!("{json}");
}
