//! The same law in f32 and f64 gives the same run within f32 precision.

use dcarc::nalgebra::Vector2;
use dcarc::scalar::Real;
use dcarc::FirstOrderDesign;
use dcarc::{design, AdaptationRate, DeltaPhi, Gains, Model, ParamBox, RegressorSource, StepInput};

/// φ(x) = [sin x, x|x|], generic over the scalar.
struct Plant;
impl<T: Real> Model<T> for Plant {
    fn num_params(&self) -> usize {
        2
    }
    fn regressor(&self, x: &[T], phi: &mut [T]) {
        phi[0] = x[0].sin();
        phi[1] = x[0] * x[0].abs();
    }
    fn delta_bound(&self, _t: T, _x: &[T]) -> T {
        dcarc::scalar::c(0.05)
    }
}

/// Runs 4000 samples of the sampled-data loop with the controller in `T`
/// and the plant in f64; returns (errors, final θ̂).
fn run<T: Real>() -> (Vec<f64>, Vec<f64>) {
    let c = |v: f64| dcarc::scalar::c::<T>(v);
    let spec = design::FirstOrderSpec {
        source: RegressorSource::Desired,
        theta_box: ParamBox::new(Vector2::new(c(-1.0), c(-1.0)), Vector2::new(c(2.0), c(1.0)))
            .unwrap(),
        gamma: AdaptationRate::new(Vector2::new(c(50.0), c(50.0))).unwrap(),
        gains: Gains::new(c(8.0), c(0.01)),
        delta_phi: DeltaPhi::Computed,
    };
    let FirstOrderDesign {
        controller: ctrl, ..
    } = design::first_order(Plant, spec).unwrap();
    let ts = 1e-3;
    let mut x = 0.4f64;
    let mut st = ctrl
        .initial_state(&[c(0.0), c(0.0)], &[c(x)], &[c(0.0)])
        .unwrap();
    let mut out = ctrl.new_output();
    let mut errs = Vec::new();
    for k in 0..4000 {
        let t = k as f64 * ts;
        let yd = [c((2.0 * t).sin()), c(2.0 * (2.0 * t).cos())];
        let u = ctrl.step(
            &mut st,
            &StepInput {
                t: c(t),
                x: &[c(x)],
                y_d: &yd,
                phi_d: None,
            },
            c(ts),
            &mut out,
        );
        let u = dcarc::scalar::to_f64(u);
        for _ in 0..10 {
            let h = ts / 10.0;
            x += h * (1.2 * x.sin() - 0.4 * x * x.abs() + 0.05 * (3.0 * t).sin() + u);
        }
        errs.push(x - ((k + 1) as f64 * ts * 2.0).sin());
    }
    (
        errs,
        st.theta_hat
            .iter()
            .map(|v| dcarc::scalar::to_f64(*v))
            .collect(),
    )
}

#[test]
fn f32_and_f64_agree() {
    let (e64, th64) = run::<f64>();
    let (e32, th32) = run::<f32>();
    let max_diff = e64
        .iter()
        .zip(&e32)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let max_err = e64.iter().map(|a| a.abs()).fold(0.0, f64::max);
    // f32 has ~7 digits: the trajectories agree to well below the error itself.
    assert!(max_diff < 1e-4, "max |e64 − e32| = {max_diff}");
    assert!(
        max_err > 1e-3,
        "the comparison is not vacuous: max |e| = {max_err}"
    );
    for (a, b) in th64.iter().zip(&th32) {
        assert!((a - b).abs() < 1e-3, "θ̂ differs: {a} vs {b}");
    }
}
