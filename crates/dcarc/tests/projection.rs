//! Properties P1 and P2 of the projection (4), and of its discrete analogue
//! (the clamped Euler step), for random inputs.

use dcarc::nalgebra::DVector;
use dcarc::ParamBox;
use proptest::prelude::*;

/// A random box of dimension 1..=6 with a random θ̂ in it (sometimes on a face)
/// and a random true θ inside.
/// (θ_min, θ_max, θ̂, θ, •, Γ).
type Case = (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>);

fn box_and_points() -> impl Strategy<Value = Case> {
    (1usize..=6).prop_flat_map(|p| {
        (
            prop::collection::vec(-100.0..100.0f64, p),
            prop::collection::vec(1e-3..50.0f64, p),
            prop::collection::vec(0.0..=1.0f64, p),
            prop::collection::vec(0.0..=1.0f64, p),
            prop::collection::vec(prop_oneof![-1e6..1e6f64, Just(0.0), -1e-9..1e-9f64], p),
            prop::collection::vec(prop_oneof![1e-6..1e3f64, Just(1.0)], p),
        )
            .prop_map(|(lo, w, a, b, v, g)| {
                let hi: Vec<f64> = lo.iter().zip(&w).map(|(l, w)| l + w).collect();
                // θ̂: snap to a face when a < 0.2 or a > 0.8, so faces are exercised.
                let th_hat: Vec<f64> = (0..lo.len())
                    .map(|i| {
                        if a[i] < 0.2 {
                            lo[i]
                        } else if a[i] > 0.8 {
                            hi[i]
                        } else {
                            lo[i] + a[i] * w[i]
                        }
                    })
                    .collect();
                let th: Vec<f64> = (0..lo.len())
                    .map(|i| lo[i] + (0.01 + 0.98 * b[i]) * w[i])
                    .collect();
                (lo, hi, th_hat, th, v, g)
            })
    })
}

fn make_box(lo: &[f64], hi: &[f64]) -> ParamBox<f64, dcarc::nalgebra::Dyn> {
    ParamBox::new(
        DVector::from_vec(lo.to_vec()),
        DVector::from_vec(hi.to_vec()),
    )
    .unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    /// P2: θ̃ᵀ(Γ⁻¹Proj(Γ•) − •) ≤ 0 for every θ in the box.
    #[test]
    fn p2_holds((lo, hi, th_hat, th, v, g) in box_and_points()) {
        let b = make_box(&lo, &hi);
        let gv: Vec<f64> = g.iter().zip(&v).map(|(g, v)| g * v).collect();
        let mut pr = vec![0.0; lo.len()];
        b.proj(&th_hat, &gv, &mut pr);
        let (mut s, mut scale) = (0.0, 0.0);
        for i in 0..lo.len() {
            s += (th_hat[i] - th[i]) * (pr[i] / g[i] - v[i]);
            scale += ((th_hat[i] - th[i]) * v[i]).abs();
        }
        // (Γ•)/Γ differs from • by one rounding where the projection is the identity.
        prop_assert!(s <= 1e-14 * scale, "P2 violated: {s}");
    }

    /// The projected rate never points out of the box from a face
    /// (so exact integration keeps P1).
    #[test]
    fn proj_never_points_outward((lo, hi, th_hat, _th, v, _g) in box_and_points()) {
        let b = make_box(&lo, &hi);
        let mut pr = vec![0.0; lo.len()];
        b.proj(&th_hat, &v, &mut pr);
        for i in 0..lo.len() {
            if th_hat[i] >= hi[i] { prop_assert!(pr[i] <= 0.0); }
            if th_hat[i] <= lo[i] { prop_assert!(pr[i] >= 0.0); }
            // Inside the box the projection is the identity.
            if th_hat[i] > lo[i] && th_hat[i] < hi[i] { prop_assert_eq!(pr[i], v[i]); }
        }
    }

    /// P1 for the discrete law θ̂_{k+1} = clamp(θ̂_k + T_s Γτ), and
    /// non-expansiveness: |clamp(a) − θ| ≤ |a − θ| for θ in the box.
    #[test]
    fn clamped_step_keeps_p1_and_is_non_expansive((lo, hi, th_hat, th, v, g) in box_and_points(), ts in 1e-6..1.0f64) {
        let b = make_box(&lo, &hi);
        let mut next: Vec<f64> = (0..lo.len()).map(|i| th_hat[i] + ts * g[i] * v[i]).collect();
        let raw = next.clone();
        b.clamp_in_place(&mut next);
        prop_assert!(b.contains(&next));
        for i in 0..lo.len() {
            prop_assert!((next[i] - th[i]).abs() <= (raw[i] - th[i]).abs() + 1e-12);
        }
    }
}

#[test]
fn box_refuses_bad_bounds() {
    let e = ParamBox::new(
        DVector::from_vec(vec![0.0, 1.0]),
        DVector::from_vec(vec![1.0, 1.0]),
    )
    .unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("theta_min < theta_max"), "{msg}");
    let e = ParamBox::new(
        DVector::from_vec(vec![f64::NAN]),
        DVector::from_vec(vec![1.0]),
    )
    .unwrap_err();
    assert!(
        e.to_string().contains("theta_min[0] = NaN: must be finite"),
        "{e}"
    );
    let e =
        ParamBox::<f64, _>::new(DVector::from_vec(vec![]), DVector::from_vec(vec![])).unwrap_err();
    assert!(e.to_string().contains("number of parameters"), "{e}");
}

#[test]
fn gamma_refuses_negative_and_allows_zero() {
    use dcarc::AdaptationRate;
    let e = AdaptationRate::new(DVector::from_vec(vec![1.0, -0.5])).unwrap_err();
    assert!(
        e.to_string()
            .contains("gamma[1] = -0.5: must be finite and >= 0"),
        "{e}"
    );
    assert!(AdaptationRate::new(DVector::from_vec(vec![0.0, 0.0]))
        .unwrap()
        .is_off());
}
