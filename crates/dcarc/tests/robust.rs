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
