//! Tests of the integrators: orders, tolerances, statistics, projection, errors, and the
//! dense output against its definition and scipy's.

use super::*;
use approx::assert_relative_eq;

/// `ẋ = x²`: from x(0) = 1 it blows up at t = 1.
struct Blowup;
impl OdeSystem for Blowup {
    fn rhs(&mut self, _t: f64, x: &[f64], dx: &mut [f64]) {
        dx[0] = x[0] * x[0];
    }
}

/// ẋ = −x + sin t; exact x(t) = (x0 + 1/2) e^{−t} + (sin t − cos t)/2.
struct Forced;
impl OdeSystem for Forced {
    fn rhs(&mut self, t: f64, x: &[f64], dx: &mut [f64]) {
        dx[0] = -x[0] + t.sin();
    }
}
fn forced_exact(x0: f64, t: f64) -> f64 {
    (x0 + 0.5) * (-t).exp() + 0.5 * (t.sin() - t.cos())
}

struct Growth;
impl OdeSystem for Growth {
    fn rhs(&mut self, _t: f64, x: &[f64], dx: &mut [f64]) {
        dx.copy_from_slice(x);
    }
}

/// ẍ = −ω² x as a first-order system.
struct Oscillator {
    omega: f64,
}
impl OdeSystem for Oscillator {
    fn rhs(&mut self, _t: f64, x: &[f64], dx: &mut [f64]) {
        dx[0] = x[1];
        dx[1] = -self.omega * self.omega * x[0];
    }
}

struct Decay {
    lambda: f64,
}
impl OdeSystem for Decay {
    fn rhs(&mut self, _t: f64, x: &[f64], dx: &mut [f64]) {
        dx[0] = -self.lambda * x[0];
    }
}

/// ẋ = 1 with x clamped into [−∞, 0.5] after each step.
struct Clamped {
    clamps: u32,
}
impl OdeSystem for Clamped {
    fn rhs(&mut self, _t: f64, _x: &[f64], dx: &mut [f64]) {
        dx[0] = 1.0;
        dx[1] = 2.0;
    }
    fn post_step(&mut self, _t: f64, x: &mut [f64]) -> bool {
        if x[0] > 0.5 {
            x[0] = 0.5;
            self.clamps += 1;
            true
        } else {
            false
        }
    }
}

#[test]
fn rk4_single_step_by_hand() {
    // ẋ = x, x0 = 1, h = 0.1: x1 = 1 + h + h²/2 + h³/6 + h⁴/24 = 1.105170833333…
    let mut rk = Rk4::new(1);
    let mut x = [1.0];
    let h = 0.1;
    rk.step(&mut Growth, 0.0, &mut x, h);
    let expect = 1.0 + h + h * h / 2.0 + h.powi(3) / 6.0 + h.powi(4) / 24.0;
    assert_relative_eq!(x[0], expect, epsilon = 1e-15);
    assert_relative_eq!(x[0], 1.105_170_833_333_333_3, epsilon = 1e-15);
    assert_eq!(rk.rhs_evals(), 4);
}

#[test]
fn rk4_counts_four_evaluations_per_step() {
    let mut rk = Rk4::new(1);
    let mut x = [0.0];
    for i in 0..25 {
        rk.step(&mut Forced, i as f64 * 0.01, &mut x, 0.01);
    }
    assert_eq!(rk.rhs_evals(), 100);
    let mut t = 0.0;
    rk.integrate_to(&mut Forced, &mut t, &mut x, 1.0, 0.3);
    assert_eq!(t, 1.0);
    assert_eq!(rk.rhs_evals(), 100 + 4 * 4);
}

#[test]
fn rk4_is_fourth_order() {
    // (t_end = 2 is a bad choice: the leading error coefficient nearly vanishes there.)
    let t_end = 3.0;
    let err = |n: u32| {
        let mut rk = Rk4::new(1);
        let mut x = [1.0];
        let h = t_end / n as f64;
        for i in 0..n {
            rk.step(&mut Forced, i as f64 * h, &mut x, h);
        }
        (x[0] - forced_exact(1.0, t_end)).abs()
    };
    let (e1, e2, e3) = (err(20), err(40), err(80));
    let (r1, r2) = (e1 / e2, e2 / e3);
    assert!((14.0..18.0).contains(&r1), "ratio {r1}");
    assert!((14.0..18.0).contains(&r2), "ratio {r2}");
}

#[test]
fn dp54_harmonic_oscillator_meets_tolerance() {
    for &tol in &[1e-5, 1e-8] {
        let opts = DpOptions {
            rtol: tol,
            atol: tol,
            ..Default::default()
        };
        let mut dp = DormandPrince54::new(2, opts).unwrap();
        let mut sys = Oscillator { omega: 2.0 };
        let mut t = 0.0;
        let mut x = [1.0, 0.0];
        // Many calls, like a logger sampling every 0.1 s.
        for i in 1..=100 {
            dp.integrate_to(&mut sys, &mut t, &mut x, i as f64 * 0.1)
                .unwrap();
            assert_eq!(t, i as f64 * 0.1);
        }
        let err = (x[0] - (2.0 * t).cos())
            .abs()
            .max((x[1] + 2.0 * (2.0 * t).sin()).abs());
        // Global error over ~3 periods; allow 10 × tol.
        assert!(err < 10.0 * tol, "tol {tol}: err {err}");
        assert!(dp.accepted() > 0);
    }
}

#[test]
fn dp54_exponential_decay_long_horizon() {
    let tol = 1e-8;
    // Pure relative control: x spans 11 decades.
    let opts = DpOptions {
        rtol: tol,
        atol: 0.0,
        ..Default::default()
    };
    let mut dp = DormandPrince54::new(1, opts).unwrap();
    let mut sys = Decay { lambda: 0.5 };
    let mut t = 0.0;
    let mut x = [1.0];
    dp.integrate_to(&mut sys, &mut t, &mut x, 50.0).unwrap();
    assert_eq!(t, 50.0);
    let exact = (-25.0f64).exp();
    let rel = (x[0] - exact).abs() / exact;
    assert!(rel < 10.0 * tol, "relative error {rel}");
    // Stiffer decay, absolute tolerance dominates.
    let opts = DpOptions {
        rtol: 1e-7,
        atol: 1e-7,
        ..Default::default()
    };
    let mut dp = DormandPrince54::new(1, opts).unwrap();
    let mut sys = Decay { lambda: 3.0 };
    let (mut t, mut x) = (0.0, [2.0]);
    dp.integrate_to(&mut sys, &mut t, &mut x, 200.0).unwrap();
    assert!(x[0].abs() < 1e-6, "{}", x[0]);
}

#[test]
fn dp54_statistics_are_consistent() {
    let mut dp = DormandPrince54::new(2, DpOptions::default()).unwrap();
    let mut sys = Oscillator { omega: 1.0 };
    let (mut t, mut x) = (0.0, [1.0, 0.0]);
    dp.integrate_to(&mut sys, &mut t, &mut x, 10.0).unwrap();
    // 1 fresh k1 + 1 for the initial step heuristic + 6 per attempted step.
    assert_eq!(dp.rhs_evals(), 2 + 6 * (dp.accepted() + dp.rejected()));
    let evals = dp.rhs_evals();
    let attempts = dp.accepted() + dp.rejected();
    dp.integrate_to(&mut sys, &mut t, &mut x, 20.0).unwrap();
    assert_eq!(
        dp.rhs_evals() - evals,
        1 + 6 * (dp.accepted() + dp.rejected() - attempts)
    );
}

#[test]
fn post_step_clamping_is_respected() {
    let mut sys = Clamped { clamps: 0 };
    let mut dp = DormandPrince54::new(2, DpOptions::default()).unwrap();
    let (mut t, mut x) = (0.0, [0.0, 0.0]);
    dp.integrate_to(&mut sys, &mut t, &mut x, 3.0).unwrap();
    assert_eq!(x[0], 0.5);
    assert_relative_eq!(x[1], 6.0, epsilon = 1e-9);
    assert!(sys.clamps > 0);

    let mut sys = Clamped { clamps: 0 };
    let mut rk = Rk4::new(2);
    let mut x = [0.0, 0.0];
    for i in 0..30 {
        rk.step(&mut sys, i as f64 * 0.1, &mut x, 0.1);
        assert!(x[0] <= 0.5);
    }
    assert_eq!(x[0], 0.5);
    assert!(sys.clamps > 0);
}

#[test]
fn dp54_errors() {
    // ẋ = x², x(0) = 1 blows up at t = 1.
    let mut dp = DormandPrince54::new(1, DpOptions::default()).unwrap();
    let (mut t, mut x) = (0.0, [1.0]);
    let e = dp
        .integrate_to(&mut Blowup, &mut t, &mut x, 2.0)
        .unwrap_err();
    assert!(matches!(
        e,
        IntegrationError::StepTooSmall { .. } | IntegrationError::NonFinite { .. }
    ));
    assert!(t < 1.01 && t > 0.99, "{t}");
    assert!(!e.to_string().is_empty());

    let opts = DpOptions {
        max_steps: 3,
        h_max: 0.01,
        ..Default::default()
    };
    let mut dp = DormandPrince54::new(1, opts).unwrap();
    let (mut t, mut x) = (0.0, [1.0]);
    let e = dp
        .integrate_to(&mut Decay { lambda: 1.0 }, &mut t, &mut x, 1.0)
        .unwrap_err();
    assert!(matches!(e, IntegrationError::TooManySteps { .. }));

    let mut dp = DormandPrince54::new(1, DpOptions::default()).unwrap();
    let (mut t, mut x) = (0.0, [f64::NAN]);
    let e = dp
        .integrate_to(&mut Decay { lambda: 1.0 }, &mut t, &mut x, 1.0)
        .unwrap_err();
    assert_eq!(e, IntegrationError::NonFinite { t: 0.0 });
}

/// Uniform output grid `[t0, t0 + dt, …, t_end]` with the last entry exactly `t_end`.
fn grid(t_end: f64, n: usize) -> Vec<f64> {
    (0..=n)
        .map(|j| {
            if j == n {
                t_end
            } else {
                j as f64 * t_end / n as f64
            }
        })
        .collect()
}

/// One Dormand–Prince step by hand (k1, stages, dense coefficients).
fn one_step(dp: &mut DormandPrince54, sys: &mut impl OdeSystem, t: f64, x: &[f64], h: f64) {
    sys.rhs(t, x, &mut dp.k[0]);
    dp.stages(sys, t, x, h);
    dp.dense.coefficients(&dp.k, x, &dp.x_new, h);
}

#[test]
fn dense_interpolant_hits_both_step_endpoints() {
    let mut dp = DormandPrince54::new(2, DpOptions::default()).unwrap();
    let mut sys = Oscillator { omega: 2.0 };
    let (t, x, h) = (0.3, [0.7, -1.1], 0.25);
    one_step(&mut dp, &mut sys, t, &x, h);
    assert_eq!(dp.dense.eval(&x, 0.0), x);
    let end = dp.dense.eval(&x, 1.0).to_vec();
    for i in 0..2 {
        // x_n + (x_{n+1} − x_n): one rounding away from x_{n+1}.
        assert_relative_eq!(end[i], dp.x_new[i], max_relative = 4.0 * f64::EPSILON);
    }
    // Slopes k1 at θ = 0 and k7 at θ = 1 (central differences in θ).
    let d = 1e-6;
    for (theta, k) in [(0.0, 0), (1.0, 6)] {
        let plus = dp.dense.eval(&x, theta + d).to_vec();
        let minus = dp.dense.eval(&x, theta - d).to_vec();
        for i in 0..2 {
            let slope = (plus[i] - minus[i]) / (2.0 * d * h);
            assert_relative_eq!(slope, dp.k[k][i], max_relative = 1e-8);
        }
    }
}

#[test]
fn dense_interpolant_is_scipys_p_matrix_polynomial() {
    // scipy.integrate._ivp.rk.RK45.P: x(t_n + θh) = x_n + h Kᵀ P [θ, θ², θ³, θ⁴].
    const P: [[f64; 4]; 7] = [
        [
            1.0,
            -8048581381.0 / 2820520608.0,
            8663915743.0 / 2820520608.0,
            -12715105075.0 / 11282082432.0,
        ],
        [0.0; 4],
        [
            0.0,
            131558114200.0 / 32700410799.0,
            -68118460800.0 / 10900136933.0,
            87487479700.0 / 32700410799.0,
        ],
        [
            0.0,
            -1754552775.0 / 470086768.0,
            14199869525.0 / 1410260304.0,
            -10690763975.0 / 1880347072.0,
        ],
        [
            0.0,
            127303824393.0 / 49829197408.0,
            -318862633887.0 / 49829197408.0,
            701980252875.0 / 199316789632.0,
        ],
        [
            0.0,
            -282668133.0 / 205662961.0,
            2019193451.0 / 616988883.0,
            -1453857185.0 / 822651844.0,
        ],
        [
            0.0,
            40617522.0 / 29380423.0,
            -110615467.0 / 29380423.0,
            69997945.0 / 29380423.0,
        ],
    ];
    let mut dp = DormandPrince54::new(1, DpOptions::default()).unwrap();
    let (t, x, h) = (0.2, [0.4], 0.3);
    one_step(&mut dp, &mut Forced, t, &x, h);
    for j in 0..=10 {
        let theta = j as f64 / 10.0;
        let pw = [theta, theta.powi(2), theta.powi(3), theta.powi(4)];
        let mut q = 0.0;
        for (s, row) in P.iter().enumerate() {
            let c: f64 = row.iter().zip(&pw).map(|(p, w)| p * w).sum();
            q += dp.k[s][0] * c;
        }
        let xd = dp.dense.eval(&x, theta)[0];
        assert_relative_eq!(xd, x[0] + h * q, epsilon = 1e-14);
    }
}

/// A system that records, in `post_step`, the worst error of the
/// accepted steps against the exact solution.
struct StepError<S> {
    sys: S,
    exact: fn(f64, &[f64]) -> f64,
    worst: f64,
}
impl<S: OdeSystem> OdeSystem for StepError<S> {
    fn rhs(&mut self, t: f64, x: &[f64], dx: &mut [f64]) {
        self.sys.rhs(t, x, dx)
    }
    fn post_step(&mut self, t: f64, x: &mut [f64]) -> bool {
        self.worst = self.worst.max((self.exact)(t, x));
        false
    }
}

#[test]
fn dense_output_meets_tolerance_like_the_steps() {
    // Harmonic oscillator ω = 2, ~3 periods: 1001 output times plus irregular ones.
    fn osc_err(t: f64, x: &[f64]) -> f64 {
        (x[0] - (2.0 * t).cos())
            .abs()
            .max((x[1] + 2.0 * (2.0 * t).sin()).abs())
    }
    let mut times = grid(10.0, 1000);
    times.extend([0.0123, 3.3333, 7.777, 9.999_999]);
    times.sort_by(f64::total_cmp);
    for &tol in &[1e-5, 1e-6, 1e-8] {
        let opts = DpOptions {
            rtol: tol,
            atol: tol,
            ..Default::default()
        };
        let mut dp = DormandPrince54::new(2, opts).unwrap();
        let mut sys = StepError {
            sys: Oscillator { omega: 2.0 },
            exact: osc_err,
            worst: 0.0,
        };
        let (mut t, mut x) = (0.0, [1.0, 0.0]);
        let mut worst = 0.0f64;
        let mut n = 0;
        dp.integrate_dense(&mut sys, &mut t, &mut x, 10.0, &times, |to, xo| {
            worst = worst.max(osc_err(to, xo));
            n += 1;
        })
        .unwrap();
        assert_eq!((n, t), (times.len(), 10.0));
        // The interpolated values are as accurate as the steps themselves
        // (the interpolant adds a local O(h⁵) error of the order of tol to
        // the global error the steps carry) ...
        assert!(
            worst <= sys.worst + tol,
            "tol {tol}: interpolated {worst:e}, steps {:e}",
            sys.worst
        );
        // ... and the steps meet the tolerance: global error over ~3
        // periods of unshortened steps within 20 × tol.
        assert!(sys.worst < 20.0 * tol, "tol {tol}: steps {:e}", sys.worst);
        // Far fewer steps than output times: most outputs were interpolated.
        assert!(dp.accepted() < times.len() as u64 / 2, "{}", dp.accepted());
    }
    // Exponential decay over 11 decades, pure relative control.
    fn decay_err(t: f64, x: &[f64]) -> f64 {
        let exact = (-0.5 * t).exp();
        (x[0] - exact).abs() / exact
    }
    let tol = 1e-8;
    let opts = DpOptions {
        rtol: tol,
        atol: 0.0,
        ..Default::default()
    };
    let mut dp = DormandPrince54::new(1, opts).unwrap();
    let mut sys = StepError {
        sys: Decay { lambda: 0.5 },
        exact: decay_err,
        worst: 0.0,
    };
    let times = grid(50.0, 997);
    let (mut t, mut x) = (0.0, [1.0]);
    let mut worst = 0.0f64;
    dp.integrate_dense(&mut sys, &mut t, &mut x, 50.0, &times, |to, xo| {
        worst = worst.max(decay_err(to, xo));
    })
    .unwrap();
    assert!(
        worst <= sys.worst + tol,
        "interpolated {worst:e}, steps {:e}",
        sys.worst
    );
    assert!(sys.worst < 10.0 * tol, "steps {:e}", sys.worst);
}

#[test]
fn dense_output_needs_fewer_rhs_evaluations_than_integrate_to() {
    let times = grid(10.0, 1000);
    let mut sys = Oscillator { omega: 2.0 };
    let mut dp = DormandPrince54::new(2, DpOptions::default()).unwrap();
    let (mut t, mut x) = (0.0, [1.0, 0.0]);
    let mut dense = Vec::new();
    dp.integrate_dense(&mut sys, &mut t, &mut x, 10.0, &times, |_, xo| {
        dense.push(xo[0])
    })
    .unwrap();
    // 1 fresh k1 + 1 for the first-step heuristic + 6 per attempted step.
    assert_eq!(dp.rhs_evals(), 2 + 6 * (dp.accepted() + dp.rejected()));
    let mut stop = DormandPrince54::new(2, DpOptions::default()).unwrap();
    let (mut t, mut x) = (0.0, [1.0, 0.0]);
    let mut stopped = vec![x[0]];
    for &tj in &times[1..] {
        stop.integrate_to(&mut sys, &mut t, &mut x, tj).unwrap();
        stopped.push(x[0]);
    }
    assert!(
        2 * dp.rhs_evals() < stop.rhs_evals(),
        "dense {} vs stopping {}",
        dp.rhs_evals(),
        stop.rhs_evals()
    );
    // Both are within the tolerance of the exact solution, hence of each other.
    for (a, b) in dense.iter().zip(&stopped) {
        assert!((a - b).abs() < 1e-4, "{a} vs {b}");
    }
}

#[test]
fn dense_output_reports_exactly_the_requested_times_in_order() {
    let times = [0.0, 0.0, 1e-9, 0.1, 0.1, 0.25, 1.0 / 3.0, 2.0, 2.5, 2.5];
    let mut dp = DormandPrince54::new(1, DpOptions::default()).unwrap();
    let (mut t, mut x) = (0.0, [0.3]);
    let mut seen: Vec<(f64, f64)> = Vec::new();
    dp.integrate_dense(&mut Forced, &mut t, &mut x, 2.5, &times, |to, xo| {
        seen.push((to, xo[0]))
    })
    .unwrap();
    let got: Vec<f64> = seen.iter().map(|s| s.0).collect();
    assert_eq!(got, times);
    // The start time reports the initial state, t_end the stored final state.
    assert_eq!(seen[0].1, 0.3);
    assert_eq!(seen[1].1, 0.3);
    assert_eq!((t, seen[8].1, seen[9].1), (2.5, x[0], x[0]));
    for &(to, xo) in &seen {
        assert!((xo - forced_exact(0.3, to)).abs() < 1e-6, "t {to}");
    }
    // A zero-length span reports its (start = end) output times and does nothing.
    let (evals, x_end) = (dp.rhs_evals(), x[0]);
    let mut n = 0;
    dp.integrate_dense(&mut Forced, &mut t, &mut x, 2.5, &[2.5, 2.5], |to, xo| {
        assert_eq!((to, xo[0]), (2.5, x_end));
        n += 1;
    })
    .unwrap();
    assert_eq!((n, dp.rhs_evals()), (2, evals));
    // No output times at all: just the integration.
    dp.integrate_dense(&mut Forced, &mut t, &mut x, 3.0, &[], |_, _| unreachable!())
        .unwrap();
    assert_eq!(t, 3.0);
}

#[test]
#[should_panic(expected = "out of order")]
fn dense_output_refuses_unsorted_times() {
    let mut dp = DormandPrince54::new(1, DpOptions::default()).unwrap();
    let (mut t, mut x) = (0.0, [0.3]);
    let _ = dp.integrate_dense(&mut Forced, &mut t, &mut x, 1.0, &[0.5, 0.2], |_, _| {});
}

#[test]
fn dense_output_respects_post_step() {
    // ẋ_0 = 1 clamped at 0.5, ẋ_1 = 2: the clamp fires at the first step end past 0.5.
    let mut sys = Clamped { clamps: 0 };
    let mut dp = DormandPrince54::new(2, DpOptions::default()).unwrap();
    let times = grid(3.0, 300);
    let (mut t, mut x) = (0.0, [0.0, 0.0]);
    let mut seen = Vec::new();
    dp.integrate_dense(&mut sys, &mut t, &mut x, 3.0, &times, |to, xo| {
        seen.push((to, xo[0], xo[1]))
    })
    .unwrap();
    assert_eq!(seen.len(), times.len());
    assert!(sys.clamps > 0);
    // Every clamp re-evaluates k1.
    assert_eq!(
        dp.rhs_evals(),
        2 + 6 * (dp.accepted() + dp.rejected()) + u64::from(sys.clamps)
    );
    assert_eq!(x[0], 0.5);
    let last = seen.last().unwrap();
    assert_eq!((last.0, last.1), (3.0, 0.5));
    for &(to, x0, x1) in &seen {
        assert_relative_eq!(x1, 2.0 * to, epsilon = 1e-9);
        // Below the clamp the interpolant is exact; past it, the interior
        // values follow the step's unclamped polynomial (documented), at
        // most one step above the box.
        if to <= 0.5 {
            assert_relative_eq!(x0, to, epsilon = 1e-9);
        } else {
            assert!((0.5..=0.5 + to).contains(&x0), "t {to}: {x0}");
        }
    }
}

#[test]
fn dense_output_errors_are_returned() {
    // ẋ = x², x(0) = 1 blows up at t = 1; outputs before it are reported.
    let mut dp = DormandPrince54::new(1, DpOptions::default()).unwrap();
    let (mut t, mut x) = (0.0, [1.0]);
    let times = grid(2.0, 200);
    let mut last = 0.0;
    let e = dp
        .integrate_dense(&mut Blowup, &mut t, &mut x, 2.0, &times, |to, xo| {
            if to < 0.9 {
                assert_relative_eq!(xo[0], 1.0 / (1.0 - to), max_relative = 1e-4);
            }
            last = to;
        })
        .unwrap_err();
    assert!(matches!(
        e,
        IntegrationError::StepTooSmall { .. } | IntegrationError::NonFinite { .. }
    ));
    assert!(t < 1.01 && t > 0.99, "{t}");
    assert!(last > 0.95 && last <= t, "{last}");

    let opts = DpOptions {
        max_steps: 3,
        h_max: 0.01,
        ..Default::default()
    };
    let mut dp = DormandPrince54::new(1, opts).unwrap();
    let (mut t, mut x) = (0.0, [1.0]);
    let mut n = 0;
    let e = dp
        .integrate_dense(
            &mut Decay { lambda: 1.0 },
            &mut t,
            &mut x,
            1.0,
            &times[..101],
            |_, _| n += 1,
        )
        .unwrap_err();
    assert!(matches!(e, IntegrationError::TooManySteps { .. }));
    // Three steps of 0.01 reach t = 0.03: outputs 0, 0.01, 0.02, 0.03.
    assert_eq!(n, 4);

    let mut dp = DormandPrince54::new(1, DpOptions::default()).unwrap();
    let (mut t, mut x) = (0.0, [f64::NAN]);
    let e = dp
        .integrate_dense(
            &mut Decay { lambda: 1.0 },
            &mut t,
            &mut x,
            1.0,
            &[0.5],
            |_, _| unreachable!(),
        )
        .unwrap_err();
    assert_eq!(e, IntegrationError::NonFinite { t: 0.0 });
}

#[test]
fn max_steps_counts_attempts_across_calls() {
    // Every call needs a few steps, far fewer than max_steps; their sum
    // exceeds it, and the call that reaches it fails.
    let opts = DpOptions {
        max_steps: 40,
        h_max: 0.01,
        ..Default::default()
    };
    let mut dp = DormandPrince54::new(1, opts).unwrap();
    let (mut t, mut x) = (0.0, [1.0]);
    let mut calls = 0;
    let e = loop {
        let before = dp.accepted() + dp.rejected();
        let t_next = t + 0.05;
        match dp.integrate_to(&mut Decay { lambda: 1.0 }, &mut t, &mut x, t_next) {
            Ok(()) => assert!(dp.accepted() + dp.rejected() - before <= 6),
            Err(e) => break e,
        }
        calls += 1;
    };
    assert!(matches!(e, IntegrationError::TooManySteps { .. }));
    assert!(calls >= 6, "{calls}");
    assert_eq!(dp.accepted() + dp.rejected(), 40);
}

#[test]
fn rk4_takes_the_intended_number_of_steps_despite_rounding() {
    // 0.001 / 0.0001 = 10.000000000000002 in f64.
    let mut rk = Rk4::new(1);
    let (mut t, mut x) = (0.0, [1.0]);
    rk.integrate_to(&mut Forced, &mut t, &mut x, 0.001, 0.001 / 10.0);
    assert_eq!(rk.rhs_evals(), 4 * 10);
}

#[test]
fn dp_options_validation_names_the_field() {
    let e = DormandPrince54::new(
        1,
        DpOptions {
            rtol: -1.0,
            ..Default::default()
        },
    )
    .unwrap_err();
    assert_eq!(e.path, "integrator.rtol");
    let e = DpOptions {
        h_init: Some(0.0),
        ..Default::default()
    }
    .validate("sim")
    .unwrap_err();
    assert_eq!(e.path, "sim.h_init");
}
