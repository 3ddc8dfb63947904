//! Theorem 3 along whole trajectories for randomly drawn normal-form designs
//! (n = 2, 3; with and without an integrator compensator) and random plants
//! satisfying A1, in continuous time: part A, `V_s(t) ≤ e^{−λ_V t}V_s(0) +
//! (ε/λ_V)(1 − e^{−λ_V t})` (38), and part B, `e → 0` when Δ = 0.
//!
//! The regressors use globally Lipschitz catalogue terms (1, x_j, sin(ω x_j)),
//! so the constant δ_φ of (23) given to the design is an exact global bound:
//! δ_φ,j = Σ_i θ̄_i sup|∂φ_i/∂x_j|.

use dcarc_sim::siso::Scenario;
use dcarc_sim::siso::{simulate, Recording, Setup};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A random DCARC design and plant; `disturbance` false ⇒ Δ = 0 (part B).
fn random_scenario(seed: u64, disturbance: bool) -> String {
    random_scenario_for(seed, disturbance, "dcarc")
}

/// As [`random_scenario`] for `law` (`"dcarc"`, or `"arc"`, which has no
/// δ_φ keys: its law uses φ(x) and there is no φ̃ term).
fn random_scenario_for(seed: u64, disturbance: bool, law: &str) -> String {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    let n: usize = if r.random_bool(0.5) { 2 } else { 3 };
    let integrator = r.random_bool(0.5);
    let p = r.random_range(2..=3usize);
    let mut terms = Vec::new();
    let mut lips = Vec::new(); // (state index, Lipschitz constant) per term
    for i in 0..p {
        let j = r.random_range(1..=n);
        match (i, r.random_range(0..3)) {
            (0, _) | (_, 0) => {
                terms.push(format!("{{ kind = \"power\", x = {j}, k = 1 }}"));
                lips.push((j, 1.0));
            }
            (_, 1) => {
                let w: f64 = r.random_range(0.5..3.0);
                terms.push(format!("{{ kind = \"sin\", x = {j}, omega = {w} }}"));
                lips.push((j, w));
            }
            _ => {
                terms.push("{ kind = \"constant\" }".to_string());
                lips.push((j, 0.0));
            }
        }
    }
    let lo: Vec<f64> = (0..p).map(|_| -r.random_range(0.2..2.0)).collect();
    let hi: Vec<f64> = (0..p).map(|_| r.random_range(0.2..2.0)).collect();
    let theta: Vec<f64> = (0..p)
        .map(|i| lo[i] + r.random_range(0.05..0.95) * (hi[i] - lo[i]))
        .collect();
    let th0: Vec<f64> = (0..p)
        .map(|i| lo[i] + r.random_range(0.0..=1.0) * (hi[i] - lo[i]))
        .collect();
    let mut dphi = vec![0.0; n];
    for (i, &(j, l)) in lips.iter().enumerate() {
        dphi[j - 1] += l * lo[i].abs().max(hi[i].abs());
    }
    // L̄ from random stable poles −p_i: Π (s + p_i) = s^(n−1) + l_(n−1) s^(n−2) + … + l_1.
    let poles: Vec<f64> = (0..n - 1).map(|_| r.random_range(1.0..5.0)).collect();
    let l_bar = if n == 2 {
        vec![poles[0]]
    } else {
        vec![poles[0] * poles[1], poles[0] + poles[1]]
    };
    // Integrator k_i inside the Routh bound (n = 3: k_i < l_1 l_2).
    let k_i = if n == 2 {
        r.random_range(0.5..3.0)
    } else {
        r.random_range(0.05..0.5) * l_bar[0] * l_bar[1]
    };
    let nx = n - 1 + integrator as usize;
    let q: f64 = r.random_range(10.0..200.0);
    let q_rows: Vec<String> = (0..nx)
        .map(|a| {
            format!(
                "[{}]",
                (0..nx)
                    .map(|b| if a == b { q } else { 0.0 }.to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        })
        .collect();
    let k: f64 = r.random_range(1.0..5.0);
    let eps: f64 = r.random_range(0.01..0.1);
    let gamma: Vec<f64> = (0..p)
        .map(|_| {
            if r.random_bool(0.2) {
                0.0
            } else {
                r.random_range(0.1..20.0)
            }
        })
        .collect();
    let dist = if !disturbance {
        "{ kind = \"zero\" }".to_string()
    } else if r.random_bool(0.5) {
        format!(
            "{{ kind = \"sinusoid\", amplitude = {}, frequency_hz = {} }}",
            r.random_range(0.05..0.5),
            r.random_range(0.2..3.0)
        )
    } else {
        format!(
            "{{ kind = \"random_smooth\", amplitude = {}, knot_period = 0.1, seed = {seed} }}",
            r.random_range(0.05..0.5)
        )
    };
    let reference = if r.random_bool(0.5) {
        format!(
            "kind = \"sinusoids\"\nterms = [{{ amplitude = {}, frequency_hz = {} }}]",
            r.random_range(0.1..1.0),
            r.random_range(0.1..0.5)
        )
    } else {
        format!(
            "kind = \"filtered_square\"\namplitude = {}\nperiod = 4.0\nomega = 4.0\norder = {}",
            r.random_range(0.1..0.8),
            n + 2
        )
    };
    let x0: Vec<f64> = (0..n).map(|_| r.random_range(-0.2..0.2)).collect();
    let comp = if integrator {
        format!("compensator = {{ kind = \"integrator\", k_i = {k_i} }}\n")
    } else {
        String::new()
    };
    let v = |x: &[f64]| {
        format!(
            "[{}]",
            x.iter()
                .map(|v| format!("{v:e}"))
                .collect::<Vec<_>>()
                .join(", ")
        )
    };
    format!(
        r#"name = "random_theorem3_{seed}"
[plant]
order = {n}
regressor = [{terms}]
theta = {theta}
theta_min = {lo}
theta_max = {hi}
x0 = {x0}
disturbance = {dist}
[reference]
{reference}
[controller]
law = "{law}"
k = {k}
epsilon = {eps}
l_bar = {l_bar}
{comp}q_xi = [{q_rows}]
gamma = {gamma}
theta_hat0 = {th0}
{dphi}robust = "{robust}"
[simulation]
mode = "continuous"
integrator = "dopri5"
rtol = 1e-9
atol = 1e-11
t_end = {t_end}
output_interval = 0.002
"#,
        terms = terms.join(", "),
        theta = v(&theta),
        lo = v(&lo),
        hi = v(&hi),
        x0 = v(&x0),
        l_bar = v(&l_bar),
        q_rows = q_rows.join(", "),
        gamma = v(&gamma),
        th0 = v(&th0),
        dphi = if law == "arc" {
            String::new()
        } else {
            format!("delta_phi = \"constant\"\ndelta_phi_value = {}\n", v(&dphi))
        },
        robust = if r.random_bool(0.5) {
            "tanh"
        } else {
            "quadratic"
        },
        t_end = if disturbance { 2.0 } else { 12.0 },
    )
}

fn run(text: &str) -> (Setup, dcarc_sim::siso::RunSummary, Recording) {
    let scn = Scenario::from_toml_str(text).unwrap_or_else(|e| panic!("{e}\n{text}"));
    let setup = Setup::new(&scn).unwrap_or_else(|e| panic!("{e}\n{text}"));
    let mut rec = Recording::default();
    let s = simulate(&setup, &mut rec).unwrap_or_else(|e| panic!("{e}\n{text}"));
    (setup, s, rec)
}

#[test]
fn theorem3_part_a_random_designs_and_plants() {
    let mut nontrivial = 0;
    for seed in 0..16 {
        let text = random_scenario(seed, true);
        let (setup, s, rec) = run(&text);
        let v0 = rec.v()[0];
        let tol = 1e-6 * (1.0 + v0);
        assert!(
            s.metrics.envelope_max_excess <= tol,
            "seed {seed}: V_s exceeds its envelope by {}\n{text}",
            s.metrics.envelope_max_excess
        );
        // The same check recomputed from the recording (the envelope of (38)).
        for (i, &t) in rec.t().iter().enumerate() {
            let env = setup.report.vs_envelope(v0, t);
            assert!(
                rec.v()[i] <= env + tol,
                "seed {seed}, t = {t}: V_s = {} > {env}",
                rec.v()[i]
            );
        }
        assert!(
            s.metrics.theta_hat_in_box && s.metrics.faults == 0,
            "seed {seed}"
        );
        // Not vacuous: V_s moves, and gets within a factor 10 of the envelope at some time.
        let closest = rec
            .t()
            .iter()
            .enumerate()
            .skip(1)
            .map(|(i, &t)| rec.v()[i] / setup.report.vs_envelope(v0, t))
            .fold(0.0, f64::max);
        if closest > 0.1 {
            nontrivial += 1;
        }
    }
    assert!(nontrivial >= 4, "only {nontrivial} of 16 runs come near their envelope: the test would not notice a wrong bound");
}

#[test]
fn theorem3_part_b_error_converges_without_disturbance() {
    for seed in 100..106 {
        let text = random_scenario(seed, false);
        let (setup, _s, rec) = run(&text);
        let window_max = |a: f64, b: f64| {
            rec.t()
                .iter()
                .zip(rec.e())
                .filter(|(t, _)| **t >= a && **t <= b)
                .map(|(_, e)| e.abs())
                .fold(0.0, f64::max)
        };
        let (w1, w2) = (window_max(6.0, 9.0), window_max(9.0, 12.0));
        let first = window_max(0.0, 3.0);
        // Asymptotic convergence (Theorem 3 B; no rate is guaranteed): the late
        // error does not grow, is within the final bound, and is a fraction of the early one.
        assert!(
            w2 <= 1.05 * w1 + 1e-9,
            "seed {seed}: late error grows ({w1:e} → {w2:e})\n{text}"
        );
        assert!(
            w2 < setup.report.predicted_final_e1,
            "seed {seed}: {w2:e} vs bound {:e}\n{text}",
            setup.report.predicted_final_e1
        );
        assert!(
            w2 < 0.5 * first + 1e-9,
            "seed {seed}: no convergence ({first:e} → {w2:e})\n{text}"
        );
    }
}

/// ARC in the normal form has no φ̃ term, so (38) holds with the tighter
/// `λ_V = min{λ_min(Q_ξ)/λ_max(P_ξ), 2k}` (no `−k_Q`; docs/theory.md §4,
/// "ARC"): the simulated V_s stays under that envelope, and the envelope is
/// tight enough that runs come near it.
#[test]
fn theorem3_part_a_arc_with_the_tighter_rate() {
    let (mut nontrivial, mut tighter) = (0, 0);
    for seed in 200..216 {
        let text = random_scenario_for(seed, true, "arc");
        let (setup, s, rec) = run(&text);
        let xs = &setup.xi;
        let k = setup.report.k_s1_required; // = k for ARC: (34) without the cross term
        assert_eq!(setup.report.k_s1_required, setup.report.k_s1, "seed {seed}");
        let want = (xs.lambda_min_q / xs.lambda_max_p).min(2.0 * k);
        assert!(
            (setup.report.lambda_v - want).abs() <= 1e-12 * want,
            "seed {seed}: λ_V = {} vs {want}",
            setup.report.lambda_v
        );
        let old = ((xs.lambda_min_q - xs.k_q) / xs.lambda_max_p).min(2.0 * k);
        if want > old * (1.0 + 1e-9) {
            tighter += 1;
        }
        let v0 = rec.v()[0];
        let tol = 1e-6 * (1.0 + v0);
        assert!(
            s.metrics.envelope_max_excess <= tol,
            "seed {seed}: V_s exceeds its envelope by {}\n{text}",
            s.metrics.envelope_max_excess
        );
        let mut closest = 0.0f64;
        for (i, &t) in rec.t().iter().enumerate() {
            let env = setup.report.vs_envelope(v0, t);
            assert!(
                rec.v()[i] <= env + tol,
                "seed {seed}, t = {t}: V_s = {} > {env}\n{text}",
                rec.v()[i]
            );
            if i > 0 {
                closest = closest.max(rec.v()[i] / env);
            }
        }
        if closest > 0.1 {
            nontrivial += 1;
        }
    }
    assert!(
        tighter >= 4,
        "only {tighter} of 16 designs have a tighter rate than with k_Q"
    );
    assert!(
        nontrivial >= 4,
        "only {nontrivial} of 16 ARC runs come near their envelope"
    );
}
