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
//! Two dcarc paths, chosen by the environment variable `DCARC_PEER_PATH`:
//! - `library` (default): what a Rust user writes against the crates — the
//!   core controller with compile-time dimensions (`Const<4>` parameters),
//!   the simulator's integrators, plant model and reference, in a 30-line
//!   `OdeSystem`;
//! - `scenario`: the same case through the scenario file, `Setup::new` and
//!   `simulate` (dimensions chosen at run time, `Dyn`), as `dcarc run` does.
//!
//! Prints one JSON object: the wall time of each simulation call (measured
//! in-process around the call, scenario parsing and design excluded), their
//! median, the integrator's right-hand-side evaluations
//! (`RunSummary.rhs_evaluations`) and where the trajectory went
//! (`t, x, θ̂_1..θ̂_4` per logged row).

use dcarc::nalgebra::{Const, SVector, U1};
use dcarc::{
    design, AdaptationRate, Controller, ControllerState, DeltaPhi, Gains, HBound, ParamBox,
    RegressorSource, RobustForm, StepInput, StepOutput,
};
use dcarc_sim::integrate::{DormandPrince54, DpOptions, OdeSystem, Rk4};
use dcarc_sim::reference::Reference;
use dcarc_sim::regressor::Catalogue;
use dcarc_sim::sim::{Plant, Recording};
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

type Ctrl = Controller<f64, Catalogue, U1, Const<4>, Const<0>>;

/// The closed loop `[x | θ̂]` with the controller inside the right-hand side.
struct Loop<'a> {
    ctrl: &'a Ctrl,
    state: ControllerState<f64, Const<4>, Const<0>>,
    out: StepOutput<f64, U1, Const<4>, Const<0>>,
    reference: &'a dyn Reference,
    plant: Plant,
    y_d: [f64; 2],
}

impl OdeSystem for Loop<'_> {
    fn rhs(&mut self, t: f64, z: &[f64], dz: &mut [f64]) {
        self.state
            .theta_hat
            .as_mut_slice()
            .copy_from_slice(&z[1..5]);
        self.reference.eval(t, &mut self.y_d);
        let input = StepInput {
            t,
            x: &z[..1],
            y_d: &self.y_d,
            phi_d: None,
        };
        self.ctrl.evaluate(&self.state, &input, &mut self.out);
        dz[0] = self.plant.highest_derivative(t, &z[..1], self.out.u);
        dz[1..5].copy_from_slice(self.out.theta_hat_dot.as_slice());
    }

    fn post_step(&mut self, _t: f64, z: &mut [f64]) -> bool {
        let b = self.ctrl.theta_box();
        if b.contains(&z[1..5]) {
            return false;
        }
        b.clamp_in_place(&mut z[1..5]);
        true
    }
}

/// The library path: returns (rows t, x, θ̂; rhs evaluations).
fn run_library(
    scenario: &Scenario,
    setup: &Setup,
    integrator: &str,
    rtol: f64,
    atol: f64,
    step: f64,
) -> (Recording, u64) {
    let pl = &scenario.plant;
    let v4 = |v: &[f64]| SVector::<f64, 4>::from_column_slice(v);
    let theta_bar: Vec<f64> = (0..4)
        .map(|i| pl.theta_min[i].abs().max(pl.theta_max[i].abs()))
        .collect();
    let model = Catalogue::new(pl.regressor.clone(), theta_bar, scenario.delta());
    let spec = design::FirstOrderSpec {
        source: RegressorSource::Desired,
        theta_box: ParamBox::new(v4(&pl.theta_min), v4(&pl.theta_max)).expect("box"),
        gamma: AdaptationRate::new(v4(&[2.0; 4])).expect("gamma"),
        gains: Gains {
            k: 10.0,
            epsilon: 0.05,
            k_s1: None,
            robust: RobustForm::Tanh,
            h_bound: HBound::Elementwise,
        },
        delta_phi: DeltaPhi::Constant(47.0),
    };
    let (ctrl, _) = design::first_order(model, spec, U1, Const::<0>).expect("design");
    let mut y_d0 = [0.0; 2];
    setup.reference.eval(0.0, &mut y_d0);
    let th0 = ctrl.theta_box().midpoint();
    let state = ctrl
        .initial_state(th0.as_slice(), &pl.x0, &y_d0[..1])
        .expect("state");
    let mut lp = Loop {
        ctrl: &ctrl,
        out: ctrl.new_output(),
        state,
        reference: setup.reference.as_ref(),
        plant: setup.plant.clone(),
        y_d: [0.0; 2],
    };
    let mut z = [0.0; 5];
    z[0] = pl.x0[0];
    z[1..5].copy_from_slice(th0.as_slice());
    let mut rec = Recording {
        theta_hat: vec![Vec::new(); 4],
        ..Recording::default()
    };
    let push = |t: f64, z: &[f64; 5], rec: &mut Recording| {
        rec.t.push(t);
        rec.y.push(z[0]);
        for i in 0..4 {
            rec.theta_hat[i].push(z[1 + i]);
        }
    };
    push(0.0, &z, &mut rec);
    let mut t = 0.0;
    let (mut dp, mut rk4) = (
        DormandPrince54::new(
            5,
            DpOptions {
                rtol,
                atol,
                ..DpOptions::default()
            },
        )
        .expect("options"),
        Rk4::new(5),
    );
    for j in 1..=1000 {
        let tj = if j == 1000 { 10.0 } else { j as f64 * 0.01 };
        if integrator == "dopri5" {
            dp.integrate_to(&mut lp, &mut t, &mut z, tj)
                .expect("integrates");
        } else {
            rk4.integrate_to(&mut lp, &mut t, &mut z, tj, step);
        }
        t = tj;
        push(t, &z, &mut rec);
    }
    (
        rec,
        if integrator == "dopri5" {
            dp.rhs_evals()
        } else {
            rk4.rhs_evals()
        },
    )
}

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

    let path = std::env::var("DCARC_PEER_PATH").unwrap_or_else(|_| "library".into());
    let mut times = Vec::with_capacity(reps);
    let mut last = None;
    for _ in 0..reps.max(1) {
        let start = Instant::now();
        let (rec, rhs, evals, rows, th) = if path == "scenario" {
            let mut rec = Recording::default();
            let s = simulate(&setup, &mut rec).expect("peer case runs");
            (
                rec,
                s.rhs_evaluations,
                s.controller_evaluations,
                s.rows,
                s.theta_hat_final,
            )
        } else {
            let (rec, rhs) = run_library(&scenario, &setup, integrator, rtol, atol, step);
            let th: Vec<f64> = rec
                .theta_hat
                .iter()
                .map(|c| *c.last().expect("rows"))
                .collect();
            let rows = rec.t.len() as u64;
            (rec, rhs, rhs, rows, th)
        };
        times.push(start.elapsed().as_secs_f64());
        last = Some((rec, rhs, evals, rows, th));
    }
    let (rec, rhs, evals, rows, theta_hat_final) = last.expect("at least one run");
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
        "path": path,
        "rhs_evaluations": rhs,
        "controller_evaluations": evals,
        "rows": rows,
        "k_s1": k_s1,
        "theta_hat_final": theta_hat_final,
    });
    println!("{json}");
}
