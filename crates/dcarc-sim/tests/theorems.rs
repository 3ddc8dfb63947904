//! Layer 3 and 4 of the test plan (STYLE.md "Tests, in layers"): the
//! theorem bounds of docs/theory.md §2–3 checked along whole simulated trajectories,
//! and the same trajectory computed two ways (docs/theory.md §6).
//!
//! | test | what it checks |
//! |------|----------------|
//! | `theorem1_arc_part_a_random_plants` | Theorem 1 A envelope, P1, no faults (random A1 plants) |
//! | `theorem2_dcarc_part_a_random_plants` | Theorem 2 A, both δ_φ options |
//! | `drc_keeps_envelope_and_theta_hat_frozen` | adaptation off: Theorem A still holds, θ̂ ≡ θ̂(0) |
//! | `part_b_parametric_uncertainty_error_converges` | Δ = 0: V non-increasing, ∫z² ≤ V(0)/k, z → 0 |
//! | `final_accuracy_bound_sqrt_eps_over_k` | |z| ≤ √(ε/k) under a persistent Δ at its bound, and not vacuous |
//! | `sampled_converges_to_continuous_first_order` | sampled → continuous as T_s → 0, O(T_s) |
//! | `phi_d_table_equals_online_bitwise` | off-line φ_d table gives the on-line run bit for bit |
//! | `same_seed_same_recording_different_seed_different` | determinism of noise and random Δ |
//! | `sampled_run_ends_at_t_end_when_t_s_does_not_divide_it` | regression: the last sampled row is at t_end |
//!
//! Scenarios are written as TOML text (the public scenario format), so a
//! failing case prints a document that can be re-run with the CLI.

use dcarc_sim::siso::Scenario;
use dcarc_sim::siso::{simulate, Recording, RunSummary, Setup};
use proptest::prelude::*;
use proptest::test_runner::{Config as ProptestConfig, TestCaseError};
use std::fmt::Write as _;

// ---------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------

/// Parses, designs and runs a scenario document, recording every row.
fn run(text: &str) -> (Setup, RunSummary, Recording) {
    let scn =
        Scenario::from_toml_str(text).unwrap_or_else(|e| panic!("scenario refused: {e}\n{text}"));
    let setup = Setup::new(&scn).unwrap_or_else(|e| panic!("design refused: {e}\n{text}"));
    let mut rec = Recording::default();
    let summary = simulate(&setup, &mut rec).unwrap_or_else(|e| panic!("run failed: {e}\n{text}"));
    (setup, summary, rec)
}

/// Largest `z(t)² − [e^{−2kt} z(0)² + (ε/k)(1 − e^{−2kt})]` over the
/// recorded rows, computed here from `e` and `t` only — an independent
/// check of `Metrics::envelope_max_excess`.
fn envelope_excess(rec: &Recording, k: f64, eps: f64) -> f64 {
    let z0 = rec.e()[0];
    rec.t()
        .iter()
        .zip(rec.e())
        .map(|(&t, &z)| {
            let d = (-2.0 * k * t).exp();
            z * z - (d * z0 * z0 + (eps / k) * (1.0 - d))
        })
        .fold(f64::NEG_INFINITY, f64::max)
}

/// max |e| over the recorded rows with `t0 ≤ t ≤ t1`.
fn max_abs_e(rec: &Recording, t0: f64, t1: f64) -> f64 {
    rec.t()
        .iter()
        .zip(rec.e())
        .filter(|(&t, _)| t >= t0 - 1e-12 && t <= t1 + 1e-12)
        .map(|(_, e)| e.abs())
        .fold(0.0, f64::max)
}

/// Every column of a recording (the run's row schema), for bitwise comparisons.
fn columns(r: &Recording) -> Vec<(String, &[f64])> {
    r.columns()
        .iter()
        .map(|&q| (q.name(), r.column(q)))
        .collect()
}

/// `None` if `a` and `b` agree bit for bit in every column, else the first
/// differing column and row.
fn first_bit_difference(a: &Recording, b: &Recording) -> Option<String> {
    let (ca, cb) = (columns(a), columns(b));
    if ca.len() != cb.len() {
        return Some(format!("column count {} vs {}", ca.len(), cb.len()));
    }
    for ((name, va), (_, vb)) in ca.iter().zip(&cb) {
        if va.len() != vb.len() {
            return Some(format!("{name}: length {} vs {}", va.len(), vb.len()));
        }
        if let Some(i) = va
            .iter()
            .zip(vb.iter())
            .position(|(x, y)| x.to_bits() != y.to_bits())
        {
            return Some(format!("{name}[{i}]: {:e} vs {:e}", va[i], vb[i]));
        }
    }
    None
}

fn proptest_config(cases: u32) -> ProptestConfig {
    // No regression files: this test file is the only artefact we write.
    ProptestConfig {
        cases,
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

// ---------------------------------------------------------------------------
// Random first-order plants satisfying A1
// ---------------------------------------------------------------------------

/// A regressor term of the built-in catalogue.
#[derive(Debug, Clone)]
enum Term {
    Constant,
    Power(u32),
    SignedSquare,
    Sin(f64),
    Cos(f64),
    Tanh(f64),
}

impl Term {
    fn toml(&self) -> String {
        match self {
            Term::Constant => r#"{ kind = "constant" }"#.into(),
            Term::Power(k) => format!(r#"{{ kind = "power", k = {k} }}"#),
            Term::SignedSquare => r#"{ kind = "signed_square" }"#.into(),
            Term::Sin(w) => format!(r#"{{ kind = "sin", omega = {w:?} }}"#),
            Term::Cos(w) => format!(r#"{{ kind = "cos", omega = {w:?} }}"#),
            Term::Tanh(c) => format!(r#"{{ kind = "tanh", c = {c:?} }}"#),
        }
    }
}

fn term() -> impl Strategy<Value = Term> {
    prop_oneof![
        Just(Term::Constant),
        (1u32..=3).prop_map(Term::Power),
        Just(Term::SignedSquare),
        (0.5f64..5.0).prop_map(Term::Sin),
        (0.5f64..5.0).prop_map(Term::Cos),
        (0.05f64..1.0).prop_map(Term::Tanh),
    ]
}

/// One parameter: its term, box `[lo, lo + width]`, the true θ strictly
/// inside (fraction in (0.05, 0.95)), θ̂(0) anywhere in the closed box, Γ_i.
#[derive(Debug, Clone)]
struct Param {
    term: Term,
    lo: f64,
    width: f64,
    f_theta: f64,
    f_hat: f64,
    gamma: f64,
}

impl Param {
    fn hi(&self) -> f64 {
        self.lo + self.width
    }
    fn theta(&self) -> f64 {
        self.lo + self.f_theta * self.width
    }
    fn theta_hat0(&self) -> f64 {
        (self.lo + self.f_hat * self.width).clamp(self.lo, self.hi())
    }
}

fn param() -> impl Strategy<Value = Param> {
    (
        term(),
        -2.0f64..0.5,
        0.2f64..2.5,
        0.05f64..0.95,
        prop_oneof![Just(0.0), Just(1.0), 0.0f64..1.0],
        prop_oneof![Just(0.0), 0.0f64..50.0],
    )
        .prop_map(|(term, lo, width, f_theta, f_hat, gamma)| Param {
            term,
            lo,
            width,
            f_theta,
            f_hat,
            gamma,
        })
}

/// The disturbance catalogue, each entry with its own bound.
#[derive(Debug, Clone)]
enum Dist {
    Zero,
    Constant(f64),
    Sinusoid {
        amplitude: f64,
        f: f64,
        phase: f64,
    },
    RandomSmooth {
        amplitude: f64,
        knot: f64,
        seed: u64,
    },
    StateDependent {
        amplitude: f64,
        gain: f64,
        f: f64,
    },
}

impl Dist {
    fn toml(&self) -> String {
        match self {
            Dist::Zero => r#"{ kind = "zero" }"#.into(),
            Dist::Constant(v) => format!(r#"{{ kind = "constant", value = {v:?} }}"#),
            Dist::Sinusoid {
                amplitude,
                f,
                phase,
            } => format!(
                r#"{{ kind = "sinusoid", amplitude = {amplitude:?}, frequency_hz = {f:?}, phase_rad = {phase:?} }}"#
            ),
            Dist::RandomSmooth {
                amplitude,
                knot,
                seed,
            } => format!(
                r#"{{ kind = "random_smooth", amplitude = {amplitude:?}, knot_period = {knot:?}, seed = {seed} }}"#
            ),
            Dist::StateDependent { amplitude, gain, f } => format!(
                r#"{{ kind = "state_dependent", amplitude = {amplitude:?}, gain = {gain:?}, frequency_hz = {f:?} }}"#
            ),
        }
    }
}

fn dist() -> impl Strategy<Value = Dist> {
    prop_oneof![
        Just(Dist::Zero),
        (-0.5f64..0.5).prop_map(Dist::Constant),
        (0.0f64..0.5, 0.1f64..3.0, 0.0f64..6.3).prop_map(|(amplitude, f, phase)| Dist::Sinusoid {
            amplitude,
            f,
            phase
        }),
        (0.0f64..0.5, 0.05f64..0.5, 0u64..1000).prop_map(|(amplitude, knot, seed)| {
            Dist::RandomSmooth {
                amplitude,
                knot,
                seed,
            }
        }),
        (0.0f64..0.5, -5.0f64..5.0, 0.0f64..3.0)
            .prop_map(|(amplitude, gain, f)| Dist::StateDependent { amplitude, gain, f }),
    ]
}

/// References with moderate amplitude (|y_d| ≲ 1.3) so x|x|, x³ stay moderate.
fn reference() -> impl Strategy<Value = String> {
    let sine = (0.0f64..0.8, 0.1f64..1.5, 0.0f64..6.3).prop_map(|(a, f, ph)| {
        format!("{{ amplitude = {a:?}, frequency_hz = {f:?}, phase_rad = {ph:?} }}")
    });
    prop_oneof![
        (-0.3f64..0.3, prop::collection::vec(sine, 1..=2)).prop_map(|(offset, terms)| format!(
            "kind = \"sinusoids\"\noffset = {offset:?}\nterms = [{}]\n",
            terms.join(", ")
        )),
        (-1.0f64..1.0, -1.0f64..1.0, 0.0f64..0.5, 0.3f64..1.5, 1usize..=4, prop::option::of(0.0f64..0.5)).prop_map(
            |(y0, y1, t0, d, r, back)| {
                let mut s = format!(
                    "kind = \"point_to_point\"\ny0 = {y0:?}\ny1 = {y1:?}\nt0 = {t0:?}\nduration = {d:?}\nsmoothness = {r}\n"
                );
                if let Some(b) = back {
                    let _ = writeln!(s, "return_after = {b:?}");
                }
                s
            }
        ),
        (-0.3f64..0.3, 0.1f64..1.0, 0.5f64..2.0, 3.0f64..20.0, 2usize..=4).prop_map(|(offset, a, period, w, order)| {
            format!(
                "kind = \"filtered_square\"\noffset = {offset:?}\namplitude = {a:?}\nperiod = {period:?}\nomega = {w:?}\norder = {order}\n"
            )
        }),
    ]
}

/// A random continuous-mode first-order scenario satisfying A1.
#[derive(Debug, Clone)]
struct Case {
    params: Vec<Param>,
    all_gamma_zero: bool,
    x0: f64,
    dist: Dist,
    reference: String,
    k: f64,
    eps: f64,
    quadratic: bool,
    catalogue_delta_phi: bool,
    norm_h: bool,
    dopri: bool,
}

fn case() -> impl Strategy<Value = Case> {
    (
        prop::collection::vec(param(), 1..=4),
        prop::bool::weighted(0.2),
        -1.5f64..1.5,
        dist(),
        reference(),
        2.0f64..20.0,
        5e-3f64..0.1,
        any::<bool>(),
        any::<bool>(),
        prop::bool::weighted(0.25),
        prop::bool::weighted(0.75),
    )
        .prop_map(
            |(
                params,
                all_gamma_zero,
                x0,
                dist,
                reference,
                k,
                eps,
                quadratic,
                catalogue_delta_phi,
                norm_h,
                dopri,
            )| Case {
                params,
                all_gamma_zero,
                x0,
                dist,
                reference,
                k,
                eps,
                quadratic,
                catalogue_delta_phi,
                norm_h,
                dopri,
            },
        )
}

/// Horizon of the random runs: long enough for several time constants
/// 1/(2k) and for the adaptation to act, short enough for the time budget.
const T_RANDOM: f64 = 1.5;

impl Case {
    fn toml(&self, law: &str) -> String {
        let list = |f: &dyn Fn(&Param) -> f64| {
            self.params
                .iter()
                .map(|p| format!("{:?}", f(p)))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let terms = self
            .params
            .iter()
            .map(|p| p.term.toml())
            .collect::<Vec<_>>()
            .join(", ");
        let gamma = if self.all_gamma_zero {
            list(&|_| 0.0)
        } else {
            list(&|p| p.gamma)
        };
        let robust = if self.quadratic { "quadratic" } else { "tanh" };
        let delta_phi = if self.catalogue_delta_phi {
            "catalogue"
        } else {
            "computed"
        };
        // Eq. (14) as printed (‖φ‖‖θ_M‖ + δ) is a larger valid h than the default.
        let h_bound = if self.norm_h { "norm" } else { "elementwise" };
        // Fixed-step RK4 only when the loop is not too stiff: the robust
        // gain near z = 0 is ≲ h²/(4ε) (quadratic) or 0.2785 h²/ε (tanh);
        // RK4 is stable for h_step·gain ≲ 2.7, accurate well below that.
        let integrator = if self.dopri {
            "integrator = \"dopri5\"\nrtol = 1e-9\natol = 1e-11".to_string()
        } else {
            "integrator = \"rk4\"\nstep = 2e-5".to_string()
        };
        format!(
            r#"name = "random_{law}"

[plant]
order = 1
regressor = [{terms}]
theta = [{theta}]
theta_min = [{lo}]
theta_max = [{hi}]
x0 = [{x0:?}]
disturbance = {dist}

[reference]
{reference}
[controller]
law = "{law}"
k = {k:?}
epsilon = {eps:?}
gamma = [{gamma}]
theta_hat0 = [{hat}]
robust = "{robust}"
delta_phi = "{delta_phi}"
h_bound = "{h_bound}"

[simulation]
mode = "continuous"
{integrator}
t_end = {T_RANDOM:?}
output_interval = 1e-3
"#,
            theta = list(&|p| p.theta()),
            lo = list(&|p| p.lo),
            hi = list(&|p| p.hi()),
            hat = list(&|p| p.theta_hat0()),
            x0 = self.x0,
            dist = self.dist.toml(),
            reference = self.reference,
            k = self.k,
            eps = self.eps,
        )
    }
}

/// Runs `case` under `law` and checks Theorem 1/2 part A along the whole
/// trajectory, P1 and the absence of faults. Returns the recording.
fn check_part_a(case: &Case, law: &str) -> Result<(Setup, RunSummary, Recording), TestCaseError> {
    let text = case.toml(law);
    let scn =
        Scenario::from_toml_str(&text).map_err(|e| TestCaseError::fail(format!("{e}\n{text}")))?;
    let setup = Setup::new(&scn).map_err(|e| TestCaseError::fail(format!("{e}\n{text}")))?;
    let mut rec = Recording::default();
    let s = simulate(&setup, &mut rec).map_err(|e| TestCaseError::fail(format!("{e}\n{text}")))?;
    let m = &s.metrics;
    let z0 = rec.e()[0];
    // Integration error of z² is far below this (rtol 1e-9 / RK4 at 2e-5);
    // a violated theorem shows up as an O(ε/k) or O(z0²) excess.
    let tol = 1e-6 * (1.0 + z0 * z0);
    prop_assert!(
        m.envelope_max_excess <= tol,
        "{law}: envelope exceeded by {:e} at t = {} (tol {:e})\n{text}",
        m.envelope_max_excess,
        m.envelope_max_excess_t,
        tol
    );
    let own = envelope_excess(&rec, case.k, case.eps);
    prop_assert!(
        own <= tol,
        "{law}: recomputed envelope exceeded by {own:e}\n{text}"
    );
    // The metric is the same quantity: both ways must agree.
    prop_assert!(
        (own - m.envelope_max_excess).abs() <= 1e-9 * (1.0 + z0 * z0),
        "{law}: metric {:e} vs recomputed {:e}\n{text}",
        m.envelope_max_excess,
        own
    );
    prop_assert!(
        m.theta_hat_in_box,
        "{law}: metrics say θ̂ left the box\n{text}"
    );
    for (i, (col, p)) in rec.theta_hats().zip(&case.params).enumerate() {
        let (lo, hi) = (
            col.iter().cloned().fold(f64::INFINITY, f64::min),
            col.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
        );
        prop_assert!(
            lo >= p.lo && hi <= p.hi(),
            "{law}: θ̂[{i}] ∈ [{lo}, {hi}] outside [{}, {}]\n{text}",
            p.lo,
            p.hi()
        );
    }
    prop_assert_eq!(m.faults, 0, "{}: faults\n{}", law, text);
    prop_assert!(rec.t().len() as f64 >= T_RANDOM / 1e-3);
    Ok((setup, s, rec))
}

/// Cases per property: each case is one 1.5 s closed-loop run (a few ms
/// to ~0.1 s in the test profile).
const CASES: u32 = 64;

proptest! {
    #![proptest_config(proptest_config(CASES))]

    /// Theorem 1 A (docs/theory.md §2) for ARC: z² ≤ e^{−2kt}z(0)² + (ε/k)(1 − e^{−2kt}).
    #[test]
    fn theorem1_arc_part_a_random_plants(c in case()) {
        check_part_a(&c, "arc")?;
    }

    /// Theorem 2 A (docs/theory.md §3) for DCARC, with δ_φ "computed" or "catalogue".
    #[test]
    fn theorem2_dcarc_part_a_random_plants(c in case()) {
        check_part_a(&c, "dcarc")?;
    }

    /// Adaptation switched off (docs/theory.md §1 last note; §7 baseline DRC): the
    /// transient bound of part A still holds and θ̂ never moves — not even
    /// by a rounding error — although Γ in the file is non-zero.
    #[test]
    fn drc_keeps_envelope_and_theta_hat_frozen(mut c in case()) {
        c.all_gamma_zero = false;
        for p in &mut c.params {
            p.gamma = p.gamma.max(1.0);
        }
        let (setup, s, rec) = check_part_a(&c, "drc")?;
        for (i, col) in rec.theta_hats().enumerate() {
            let th0 = setup.theta_hat0[i];
            prop_assert!(col.iter().all(|v| v.to_bits() == th0.to_bits()), "θ̂[{}] moved from {}", i, th0);
            prop_assert_eq!(s.theta_hat_final[i].to_bits(), th0.to_bits());
        }
    }
}

// ---------------------------------------------------------------------------
// Part B: Δ = 0 ⇒ z → 0
// ---------------------------------------------------------------------------

/// A plant with purely parametric uncertainty (Δ = 0) and a persistently
/// exciting reference; θ̂(0) at a corner of the box, far from θ.
fn parametric_scenario(law: &str, t_end: f64, gamma: f64) -> String {
    format!(
        r#"name = "part_b_{law}"
[plant]
order = 1
regressor = [{{ kind = "constant" }}, {{ kind = "sin", omega = 2.0 }}, {{ kind = "tanh", c = 0.2 }}, {{ kind = "signed_square" }}]
theta = [0.5, 1.0, -0.8, -0.3]
theta_min = [-1.0, 0.0, -2.0, -1.0]
theta_max = [1.0, 2.0, 0.0, 0.5]
x0 = [0.3]
disturbance = {{ kind = "zero" }}

[reference]
kind = "sinusoids"
terms = [{{ amplitude = 1.0, frequency_hz = 0.5 }}, {{ amplitude = 0.3, frequency_hz = 1.3, phase_rad = 1.0 }}]

[controller]
law = "{law}"
k = 5.0
epsilon = 0.05
gamma = [{gamma:?}, {gamma:?}, {gamma:?}, {gamma:?}]
theta_hat0 = [-1.0, 2.0, 0.0, 0.5]

[simulation]
mode = "continuous"
integrator = "dopri5"
rtol = 1e-9
atol = 1e-11
t_end = {t_end:?}
output_interval = 1e-3
"#
    )
}

/// Theorem 1/2 B. With Δ = 0 the proof gives, for
/// `V = ½z² + ½ θ̃ᵀΓ⁻¹θ̃`, `V̇ ≤ −k z²` (P2 and `z u_s2 ≤ 0`; for DCARC
/// also `k_s1 ≥ k + δ_φ`), and the box clamp only shrinks |θ̃_i|. So we
/// check what the proof proves: V is non-increasing and
/// `k ∫_{t1}^{t2} z² ≤ V(t1) − V(t2)`. Convergence (Barbalat) has no rate,
/// so for the limit z → 0 we check only that the error keeps shrinking
/// between the third and last quarter and ends far below the robust-only
/// level √(ε/k) — and below what DRC (no adaptation) achieves on the same
/// plant, so the check would catch an adaptation law that did nothing.
#[test]
fn part_b_parametric_uncertainty_error_converges() {
    let t_end = 12.0;
    let gamma = 100.0;
    let (_, drc, drc_rec) = run(&parametric_scenario("drc", t_end, gamma));
    let drc_final = max_abs_e(&drc_rec, 0.75 * t_end, t_end);
    for law in ["arc", "dcarc"] {
        let (setup, s, rec) = run(&parametric_scenario(law, t_end, gamma));
        assert_eq!(s.metrics.faults, 0);
        assert!(s.metrics.theta_hat_in_box);
        let k = 5.0;
        let theta = setup.plant.theta().to_vec();
        let v: Vec<f64> = (0..rec.t().len())
            .map(|j| {
                let th: f64 = rec
                    .theta_hats()
                    .zip(&theta)
                    .map(|(col, t)| (col[j] - t).powi(2) / gamma)
                    .sum();
                0.5 * rec.e()[j] * rec.e()[j] + 0.5 * th
            })
            .collect();
        let v0 = v[0];
        // V non-increasing (up to integration error).
        let mut worst_rise = 0.0f64;
        for w in v.windows(2) {
            worst_rise = worst_rise.max(w[1] - w[0]);
        }
        assert!(
            worst_rise <= 1e-8 * v0,
            "{law}: V rose by {worst_rise:e} (V(0) = {v0})"
        );
        // k ∫ z² ≤ V(t1) − V(t2) over [0, T] and [T/2, T] (trapezoid rule; its
        // error on a 1 ms grid is a tiny fraction of the integral).
        for (a, b) in [
            (0usize, rec.t().len() - 1),
            (rec.t().len() / 2, rec.t().len() - 1),
        ] {
            let mut int = 0.0;
            for j in a..b {
                int += 0.5
                    * (rec.e()[j].powi(2) + rec.e()[j + 1].powi(2))
                    * (rec.t()[j + 1] - rec.t()[j]);
            }
            let drop = v[a] - v[b];
            assert!(
                k * int <= drop * (1.0 + 1e-3) + 1e-12,
                "{law}: k∫z² = {:e} > V({}) − V({}) = {drop:e}",
                k * int,
                rec.t()[a],
                rec.t()[b]
            );
        }
        let third = max_abs_e(&rec, 0.5 * t_end, 0.75 * t_end);
        let last = max_abs_e(&rec, 0.75 * t_end, t_end);
        let bound = setup.report.predicted_final_e1;
        eprintln!(
            "part B {law}: max|e| [T/2,3T/4] = {third:.3e}, [3T/4,T] = {last:.3e}, √(ε/k) = {bound:.3e}, DRC final = {drc_final:.3e}, V(0) = {v0:.3e}, V(T) = {:.3e}",
            v[v.len() - 1]
        );
        assert!(
            last < third,
            "{law}: error not decreasing: {last:e} ≥ {third:e}"
        );
        assert!(
            last < 0.1 * bound,
            "{law}: final error {last:e} not well below √(ε/k) = {bound:e}"
        );
        assert!(
            last < 0.2 * drc_final,
            "{law}: final error {last:e} vs DRC {drc_final:e}: adaptation did not help"
        );
    }
    assert_eq!(drc.metrics.faults, 0);
}

// ---------------------------------------------------------------------------
// Final accuracy √(ε/k) under a persistent disturbance at its bound
// ---------------------------------------------------------------------------

/// x(0) = y_d(0), so z(0) = 0 and Theorem 1/2 A reads z(t)² ≤ (ε/k)(1 − e^{−2kt})
/// < ε/k for every t: the final bound must hold on the final window exactly
/// (no transient to wait for). Δ = 0.5 sin(2π·3 t) sits at its bound δ = 0.5
/// and never vanishes, so adaptation cannot drive z to zero: the bound is
/// approached from below and the error is not zero.
fn accuracy_scenario(law: &str, robust: &str, k: f64, eps: f64) -> String {
    format!(
        r#"name = "accuracy_{law}"
[plant]
order = 1
regressor = [{{ kind = "sin", omega = 2.0 }}, {{ kind = "signed_square" }}]
theta = [1.0, -0.3]
theta_min = [0.0, -1.0]
theta_max = [2.0, 0.5]
x0 = [0.2]
disturbance = {{ kind = "sinusoid", amplitude = 0.5, frequency_hz = 3.0 }}

[reference]
kind = "sinusoids"
offset = 0.2
terms = [{{ amplitude = 0.8, frequency_hz = 0.5 }}]

[controller]
law = "{law}"
k = {k:?}
epsilon = {eps:?}
gamma = [10.0, 10.0]
robust = "{robust}"

[simulation]
mode = "continuous"
integrator = "dopri5"
rtol = 1e-9
atol = 1e-11
t_end = 4.0
output_interval = 1e-3
final_window = 1.0
"#
    )
}

#[test]
fn final_accuracy_bound_sqrt_eps_over_k() {
    for (k, eps) in [(2.0, 0.05), (5.0, 0.02), (10.0, 0.01), (20.0, 0.1)] {
        for law in ["arc", "dcarc", "drc"] {
            for robust in ["tanh", "quadratic"] {
                let (setup, s, rec) = run(&accuracy_scenario(law, robust, k, eps));
                let bound = (eps / k).sqrt();
                assert!((setup.report.predicted_final_e1 - bound).abs() <= 1e-12 * bound);
                assert_eq!(rec.e()[0], 0.0, "z(0) must be 0 for this check");
                let fin = s.metrics.max_e_final;
                assert!(
                    (fin - max_abs_e(&rec, 3.0, 4.0)).abs() <= 1e-15,
                    "metric final window disagrees"
                );
                eprintln!("accuracy {law}/{robust} k = {k}, ε = {eps}: max|e| final = {fin:.3e}, √(ε/k) = {bound:.3e}, ratio {:.3}", fin / bound);
                assert!(
                    fin <= bound,
                    "{law}/{robust} k={k} ε={eps}: final |e| {fin:e} > √(ε/k) = {bound:e}"
                );
                assert!(
                    s.metrics.max_e <= bound,
                    "{law}/{robust}: |e| {:e} > √(ε/k) at some t",
                    s.metrics.max_e
                );
                // Not vacuous: the persistent Δ keeps the error away from zero,
                // and on this plant it reaches a sizeable fraction of the bound
                // (measured 0.18–0.60 over these (k, ε), laws and forms; 0.05
                // leaves margin for a change of integrator or reference).
                assert!(
                    fin > 1e-6,
                    "{law}/{robust}: final |e| {fin:e} is zero — the check says nothing"
                );
                assert!(
                    fin > 0.05 * bound,
                    "{law}/{robust}: final |e| {fin:e} ≪ √(ε/k) = {bound:e}: the bound is not exercised"
                );
            }
        }
    }
}

// ---------------------------------------------------------------------------
// Sampled mode → continuous mode as T_s → 0
// ---------------------------------------------------------------------------

/// A smooth scenario (tanh robust form, smooth Δ, no noise, no
/// quantisation, no actuator limit, φ_d on-line) in either mode.
fn convergence_scenario(law: &str, mode: &str, phi_d: &str, sensor: &str) -> String {
    format!(
        r#"name = "convergence_{law}"
[plant]
order = 1
regressor = [{{ kind = "constant" }}, {{ kind = "sin", omega = 2.0 }}, {{ kind = "tanh", c = 0.5 }}, {{ kind = "signed_square" }}]
theta = [0.5, 1.0, -0.8, -0.3]
theta_min = [-1.0, 0.0, -2.0, -1.0]
theta_max = [1.0, 2.0, 0.0, 0.5]
x0 = [0.3]
disturbance = {{ kind = "sinusoid", amplitude = 0.2, frequency_hz = 1.0 }}

[reference]
kind = "sinusoids"
terms = [{{ amplitude = 1.0, frequency_hz = 0.25 }}, {{ amplitude = 0.3, frequency_hz = 0.7, phase_rad = 1.0 }}]

[controller]
law = "{law}"
k = 5.0
epsilon = 0.2
gamma = [5.0, 5.0, 5.0, 5.0]
delta_phi = "catalogue"
phi_d = "{phi_d}"

[simulation]
{mode}
t_end = 2.0
output_interval = 0.02
{sensor}
"#
    )
}

const CONTINUOUS: &str =
    "mode = \"continuous\"\nintegrator = \"dopri5\"\nrtol = 1e-10\natol = 1e-12";

fn sampled(ts: f64) -> String {
    format!("mode = \"sampled\"\nsample_period = {ts:?}\nsubsteps = 10")
}

/// Largest |y_a − y_b| at the common output times (asserted equal).
fn max_output_gap(a: &Recording, b: &Recording) -> f64 {
    assert_eq!(a.t().len(), b.t().len(), "different output grids");
    a.t()
        .iter()
        .zip(b.t())
        .for_each(|(ta, tb)| assert!((ta - tb).abs() <= 1e-9, "output times {ta} vs {tb}"));
    a.y()
        .iter()
        .zip(b.y())
        .map(|(p, q)| (p - q).abs())
        .fold(0.0, f64::max)
}

/// docs/theory.md §6. The zero-order hold of u and the Euler update of θ̂ are both
/// first-order in T_s (the RK4 sub-steps are O((T_s/10)^4), negligible), so
/// `max_t |y_sampled − y_cont| ≈ C·T_s`: halving T_s should roughly halve the
/// gap. The band [1.5, 2.6] on the ratio of successive gaps allows for the
/// O(T_s²) remainder at the coarse end (pulls the ratio above 2) and for the
/// continuous reference's own error (≈ 1e-9, pulls it below 2 only when the
/// gap is ≲ 1e-7, far from here).
#[test]
fn sampled_converges_to_continuous_first_order() {
    for law in ["dcarc", "arc"] {
        let (_, sc, cont) = run(&convergence_scenario(law, CONTINUOUS, "online", ""));
        assert_eq!(sc.metrics.faults, 0);
        let mut gaps = Vec::new();
        for ts in [4e-3, 2e-3, 1e-3, 5e-4] {
            let (_, s, rec) = run(&convergence_scenario(law, &sampled(ts), "online", ""));
            assert_eq!(s.metrics.faults, 0);
            gaps.push(max_output_gap(&rec, &cont));
        }
        let ratios: Vec<f64> = gaps.windows(2).map(|w| w[0] / w[1]).collect();
        let show: Vec<String> = gaps.iter().map(|g| format!("{g:.3e}")).collect();
        eprintln!("sampled→continuous {law}: gaps {show:?}, ratios {ratios:.3?}");
        for (i, r) in ratios.iter().enumerate() {
            assert!(
                (1.5..=2.6).contains(r),
                "{law}: gap ratio {r} (step {i}) outside [1.5, 2.6]; gaps {gaps:?}"
            );
        }
        // And the gap is small in absolute terms at the finest T_s.
        assert!(gaps[3] < 1e-2, "{law}: gap {} at T_s = 5e-4", gaps[3]);
    }
}

// ---------------------------------------------------------------------------
// Off-line φ_d table = on-line φ_d
// ---------------------------------------------------------------------------

/// Remark 2 (i): the table holds exactly φ(x_d(t_k)) at t_k = k·T_s, so a
/// run that reads it must be the on-line run bit for bit — with and
/// without sensor noise and quantisation.
#[test]
fn phi_d_table_equals_online_bitwise() {
    let noisy = "\n[sensor]\nnoise_std = [0.001]\nquantum = [0.0005]\nseed = 3\n";
    for sensor in ["", noisy] {
        for ts in [1e-3, 3e-4] {
            let (_, s_on, on) = run(&convergence_scenario(
                "dcarc",
                &sampled(ts),
                "online",
                sensor,
            ));
            let (_, s_tab, tab) = run(&convergence_scenario(
                "dcarc",
                &sampled(ts),
                "table",
                sensor,
            ));
            assert!(on.t().len() > 50);
            if let Some(d) = first_bit_difference(&on, &tab) {
                panic!(
                    "T_s = {ts}, sensor = {sensor:?}: table run differs from on-line run at {d}"
                );
            }
            assert_eq!(s_on.metrics, s_tab.metrics);
            assert_eq!(s_on.theta_hat_final, s_tab.theta_hat_final);
        }
    }
}

// ---------------------------------------------------------------------------
// Determinism
// ---------------------------------------------------------------------------

fn seeded_scenario(mode: &str, sensor_seed: u64, dist_seed: u64) -> String {
    let sensor = if mode == "sampled" {
        format!("\n[sensor]\nnoise_std = [0.002]\nquantum = [0.0001]\nseed = {sensor_seed}\n")
    } else {
        String::new()
    };
    let sim = if mode == "sampled" {
        sampled(1e-3)
    } else {
        CONTINUOUS
            .replace("1e-10", "1e-8")
            .replace("1e-12", "1e-10")
    };
    format!(
        r#"name = "seeded"
[plant]
order = 1
regressor = [{{ kind = "constant" }}, {{ kind = "sin", omega = 2.0 }}, {{ kind = "signed_square" }}]
theta = [0.5, 1.0, -0.3]
theta_min = [-1.0, 0.0, -1.0]
theta_max = [1.0, 2.0, 0.5]
x0 = [0.3]
disturbance = {{ kind = "random_smooth", amplitude = 0.3, knot_period = 0.05, seed = {dist_seed} }}

[reference]
kind = "filtered_square"
amplitude = 0.8
period = 1.0
omega = 10.0
order = 3

[controller]
law = "dcarc"
k = 10.0
epsilon = 0.01
gamma = [20.0, 20.0, 20.0]

[simulation]
{sim}
t_end = 1.0
output_interval = 0.002
{sensor}"#
    )
}

/// Same scenario and seeds ⇒ the same recording bit for bit; changing the
/// sensor seed or the disturbance seed changes it.
#[test]
fn same_seed_same_recording_different_seed_different() {
    for mode in ["sampled", "continuous"] {
        let (_, s1, a) = run(&seeded_scenario(mode, 42, 7));
        let (_, s2, b) = run(&seeded_scenario(mode, 42, 7));
        if let Some(d) = first_bit_difference(&a, &b) {
            panic!("{mode}: two runs of the same scenario differ at {d}");
        }
        assert_eq!(s1.metrics, s2.metrics);
        let (_, _, c) = run(&seeded_scenario(mode, 42, 8));
        assert!(
            first_bit_difference(&a, &c).is_some(),
            "{mode}: changing the Δ seed changed nothing"
        );
        // The true output differs, not only the bookkeeping.
        assert!(
            a.y().iter().zip(c.y()).any(|(p, q)| (p - q).abs() > 1e-9),
            "{mode}: Δ seed does not reach y"
        );
        if mode == "sampled" {
            let (_, _, d) = run(&seeded_scenario(mode, 43, 7));
            assert!(
                a.y().iter().zip(d.y()).any(|(p, q)| (p - q).abs() > 1e-9),
                "sensor seed does not reach y"
            );
        }
    }
}

// ---------------------------------------------------------------------------
// Regression: where a sampled run ends
// ---------------------------------------------------------------------------

/// The simulator (sim/mod.rs) documents "a final row at t_K = t_end"; with K = round(t_end/T_s)
/// that holds only when T_s divides t_end. Validation accepts any
/// T_s ≤ t_end, so a sampled run must still end (and log its last row) at
/// t_end, not at K·T_s before or after it.
#[test]
fn sampled_run_ends_at_t_end_when_t_s_does_not_divide_it() {
    for ts in [6e-4, 3e-4, 7e-3] {
        let text = seeded_scenario("sampled", 42, 7)
            .replace("sample_period = 0.001", &format!("sample_period = {ts:?}"));
        assert!(text.contains(&format!("sample_period = {ts:?}")));
        let (_, _, rec) = run(&text);
        let last = *rec.t().last().unwrap();
        assert!(
            (last - 1.0).abs() <= 1e-12,
            "T_s = {ts}: last row at t = {last}, t_end = 1.0"
        );
    }
}
