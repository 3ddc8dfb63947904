//! The robust-term conditions (7)/(13)/(35) for random `s`, `h`, `ε`,
//! including extremes: (i) s[w + u_s2] ≤ ε for every |w| ≤ h, (ii) s·u_s2 ≤ 0.

use dcarc::robust::{h_value, robust_term, HBound, RobustForm};
use proptest::prelude::*;

fn magnitude() -> impl Strategy<Value = f64> {
    prop_oneof![1e-9..1e-3f64, 1e-3..10.0f64, 10.0..1e6f64]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(5000))]

    #[test]
    fn conditions_7_and_13_hold(
        s in prop_oneof![-1e3..1e3f64, -1e-6..1e-6f64, Just(0.0)],
        h in prop_oneof![magnitude(), Just(0.0)],
        eps in magnitude(),
        frac in -1.0..=1.0f64,
        quadratic in any::<bool>(),
    ) {
        let form = if quadratic { RobustForm::Quadratic } else { RobustForm::Tanh };
        let u = robust_term(form, h, s, eps);
        // (ii) passivity
        prop_assert!(s * u <= 0.0, "s u_s2 = {} > 0", s * u);
        // (i) the worst uncertainty |w| ≤ h is w = h·sign(s); also test a random one.
        for w in [h * s.signum(), frac * h] {
            let lhs = s * (w + u);
            // Rounding: allow a relative error on the two products.
            let tol = 1e-9 * (s.abs() * h + s.abs() * u.abs()) + 1e-300;
            prop_assert!(lhs <= eps + tol, "form {form:?}: s(w+u) = {lhs} > eps = {eps} (s={s}, h={h})");
        }
    }
}

#[test]
fn tanh_bound_constant_is_tight() {
    // max over η of |η| − η tanh(η) is 0.2785 (to 4 digits), reached near η ≈ 1.2.
    let m = (0..200_000)
        .map(|i| i as f64 * 1e-4)
        .map(|e: f64| e - e * e.tanh())
        .fold(0.0, f64::max);
    assert!(m <= 0.2785 && m > 0.2784, "{m}");
}

#[test]
fn h_bounds_by_hand() {
    // φ = [1, −2], θ_M = [2, 0.5], δ = 0.1
    let phi = [1.0f64, -2.0];
    let tm = [2.0f64, 0.5];
    // element-wise: 1·2 + 2·0.5 + 0.1 = 3.1
    assert!((h_value(HBound::Elementwise, &phi, |i| tm[i], 0.1) - 3.1).abs() < 1e-12);
    // norm: √5 · √4.25 + 0.1
    let want = 5f64.sqrt() * 4.25f64.sqrt() + 0.1;
    assert!((h_value(HBound::Norm, &phi, |i| tm[i], 0.1) - want).abs() < 1e-12);
    // Cauchy–Schwarz: the element-wise h is never larger.
    assert!(h_value(HBound::Elementwise, &phi, |i| tm[i], 0.1) <= want);
    assert_eq!(h_value(HBound::Given(7.0), &phi, |i| tm[i], 0.1), 7.0);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(3000))]

    /// The smooth forms used with AD partials (docs/theory.md §5, "A smooth
    /// h") dominate the plain ones everywhere, so (35)/(52) still hold, and
    /// cost at most η Σ θ_M,i (element-wise) or η ‖θ_M‖ (norm).
    #[test]
    fn smoothed_h_dominates_the_plain_h_by_at_most_eta_sum_theta_m(
        phi in proptest::collection::vec(prop_oneof![-1e3..1e3f64, -1e-5..1e-5f64, Just(0.0)], 1..6),
        tm_seed in proptest::collection::vec(1e-3..10.0f64, 6),
        delta in 0.0..2.0f64,
        eta in prop_oneof![1e-8..1e-4f64, 1e-4..1.0f64],
    ) {
        let tm = &tm_seed[..phi.len()];
        let sum_tm: f64 = tm.iter().sum();
        let norm_tm = tm.iter().map(|w| w * w).sum::<f64>().sqrt();
        for (plain, smooth, price) in [
            (HBound::Elementwise, HBound::SmoothElementwise(eta), eta * sum_tm),
            (HBound::Norm, HBound::SmoothNorm(eta), eta * norm_tm),
        ] {
            let h0 = h_value(plain, &phi, |i| tm[i], delta);
            let h1 = h_value(smooth, &phi, |i| tm[i], delta);
            let tol = 1e-12 * (1.0 + h0);
            prop_assert!(h1 >= h0 - tol, "{smooth:?}: {h1} < {h0}");
            prop_assert!(h1 <= h0 + price + tol, "{smooth:?}: {h1} > {h0} + {price}");
            prop_assert!(price <= eta * sum_tm * (1.0 + 1e-12));
        }
        // And `smoothed` maps each plain form to its smooth one.
        prop_assert_eq!(HBound::Elementwise.smoothed(eta), HBound::SmoothElementwise(eta));
        prop_assert_eq!(HBound::Norm.smoothed(eta), HBound::SmoothNorm(eta));
        prop_assert_eq!(HBound::Given(3.0).smoothed(eta), HBound::Given(3.0));
    }
}

#[test]
fn smoothed_h_at_phi_zero_is_eta_times_theta_m() {
    let tm = [2.0f64, 4.0];
    let eta = 1e-4f64;
    let e = h_value(HBound::SmoothElementwise(eta), &[0.0, 0.0], |i| tm[i], 0.1);
    assert!((e - (0.1 + eta * 6.0)).abs() < 1e-15);
    let n = h_value(HBound::SmoothNorm(eta), &[0.0, 0.0], |i| tm[i], 0.1);
    assert!((n - (0.1 + eta * 20f64.sqrt())).abs() < 1e-15);
}
