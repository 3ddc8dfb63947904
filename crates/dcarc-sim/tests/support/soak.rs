//! The soak loop: N sampled-data controller steps under measurement noise,
//! quantisation and a disturbance, checking at every step that θ̂ stays in its
//! box and that nothing non-finite appears, and measuring the tracking error
//! per quarter of the run.
//!
//! Shared by the 10⁶-step test (`tests/soak.rs`) and the long-run example
//! (`examples/soak.rs`, which includes this file by path). Written against
//! the core API plus the simulator's regressor catalogue and noise models
//! (not the simulator loop), so that it measures the controller alone.
//!
//! The plant is first order, `ẋ = θ_1 + θ_2 sin 2x + θ_3 tanh(x/0.05) +
//! θ_4 x|x| + Δ(t) + u` (the `first_order_dcarc_sampled` example), with
//! `Δ = 0.2 sin(2π·1.3 t)`; the reference `sin(2π·0.25 t) + 0.3 sin(2π·0.75 t + 1)`
//! is periodic (4 s), so every quarter of a run longer than a few periods
//! sees the same conditions; T_s = 1 ms, RK4 with 2 sub-steps per hold.

use dcarc::nalgebra::DVector;
use dcarc::{AdaptationRate, DeltaPhi, Gains, ParamBox, RegressorSource, StepInput};
use dcarc_sim::noise::{quantize, GaussianNoise};
use dcarc_sim::siso::regressor::{Catalogue, TermSpec};

/// Sample period, s.
pub const TS: f64 = 1e-3;
const SUBSTEPS: usize = 2;
const THETA: [f64; 4] = [0.5, 1.0, -0.8, -0.3];
const THETA_MIN: [f64; 4] = [-1.0, 0.0, -2.0, -1.0];
const THETA_MAX: [f64; 4] = [1.0, 2.0, 0.0, 0.5];

/// What a soak run measured.
#[derive(Debug, Clone, PartialEq)]
pub struct SoakReport {
    /// Controller steps.
    pub steps: u64,
    /// Steps whose output, θ̂ or plant state had a non-finite value.
    pub non_finite: u64,
    /// Steps after which θ̂ was outside its box.
    pub out_of_box: u64,
    /// Faulted steps (the controller's own count).
    pub faults: u64,
    /// Saturated steps.
    pub saturated: u64,
    /// RMS of the true tracking error e = x − y_d per quarter of the run.
    pub rms_quarter: [f64; 4],
    /// max |e| per quarter.
    pub max_quarter: [f64; 4],
    /// Smallest and largest θ̂_i seen.
    pub theta_hat_range: Vec<(f64, f64)>,
    /// θ̂ at the end.
    pub theta_hat_final: Vec<f64>,
    /// √(ε/k), the Theorem 2 final bound (continuous time).
    pub predicted_final_bound: f64,
}

/// The regressor, written as in a scenario file (independent of how the
/// catalogue's enum spells its variants).
fn terms() -> Vec<TermSpec> {
    let doc: toml::Table = r#"regressor = [
        { kind = "constant" },
        { kind = "sin", omega = 2.0 },
        { kind = "tanh", c = 0.05 },
        { kind = "signed_square" },
    ]"#
    .parse()
    .unwrap();
    doc["regressor"].clone().try_into().unwrap()
}

fn plant_rhs(cat: &Catalogue, phi: &mut [f64], t: f64, x: f64, u: f64) -> f64 {
    cat.eval(&[x], phi);
    let mut acc = u + 0.2 * (2.0 * std::f64::consts::PI * 1.3 * t).sin();
    for (p, th) in phi.iter().zip(&THETA) {
        acc += p * th;
    }
    acc
}

fn reference(t: f64, out: &mut [f64; 2]) {
    use std::f64::consts::PI;
    let (w1, w2) = (2.0 * PI * 0.25, 2.0 * PI * 0.75);
    out[0] = (w1 * t).sin() + 0.3 * (w2 * t + 1.0).sin();
    out[1] = w1 * (w1 * t).cos() + 0.3 * w2 * (w2 * t + 1.0).cos();
}

/// Runs `steps` controller steps with sensor noise seed `seed`.
/// `progress` is called every 2^24 steps with the step count.
pub fn soak(steps: u64, seed: u64, mut progress: impl FnMut(u64)) -> SoakReport {
    let theta_bar: Vec<f64> = (0..4)
        .map(|i| f64::max(THETA_MIN[i].abs(), THETA_MAX[i].abs()))
        .collect();
    let model = Catalogue::new(terms(), theta_bar, 0.2);
    let spec = dcarc::FirstOrderSpec {
        source: RegressorSource::Desired,
        theta_box: ParamBox::new(
            DVector::from_column_slice(&THETA_MIN),
            DVector::from_column_slice(&THETA_MAX),
        )
        .unwrap(),
        gamma: AdaptationRate::new(DVector::from_element(4, 20.0)).unwrap(),
        gains: Gains::new(10.0, 0.005),
        delta_phi: DeltaPhi::Model,
    };
    let dcarc::FirstOrderDesign {
        controller: ctrl,
        report,
    } = dcarc::first_order(model.clone(), spec).expect("design conditions hold");
    let ctrl = ctrl.with_input_limits(Some((-20.0, 20.0))).unwrap();
    let theta_box = ctrl.theta_box().clone();

    let mut noise = GaussianNoise::new(1e-3, seed);
    let quantum = 5e-4;
    let mut x = 0.3f64;
    let mut yd = [0.0; 2];
    reference(0.0, &mut yd);
    let mut st = ctrl.initial_state(&[0.0; 4], &[x], &yd[..1]).unwrap();
    let mut out = ctrl.new_output();
    let mut phi = [0.0; 4];

    let mut rep = SoakReport {
        steps,
        non_finite: 0,
        out_of_box: 0,
        faults: 0,
        saturated: 0,
        rms_quarter: [0.0; 4],
        max_quarter: [0.0; 4],
        theta_hat_range: vec![(f64::INFINITY, f64::NEG_INFINITY); 4],
        theta_hat_final: Vec::new(),
        predicted_final_bound: report.predicted_final_e1,
    };
    let mut sum_sq = [0.0f64; 4];
    let mut count = [0u64; 4];
    let quarter_len = steps.div_ceil(4).max(1);
    let h = TS / SUBSTEPS as f64;
    for k in 0..steps {
        let t = k as f64 * TS;
        reference(t, &mut yd);
        let y = quantize(x + noise.sample(), quantum);
        let input = StepInput {
            t,
            x: std::slice::from_ref(&y),
            y_d: &yd,
            phi_d: None,
        };
        let u = ctrl.step(&mut st, &input, TS, &mut out);
        if matches!(out.status, dcarc::Status::Saturated) {
            rep.saturated += 1;
        }
        let th = st.theta_hat.as_slice();
        if !theta_box.contains(th) {
            rep.out_of_box += 1;
        }
        for (i, &v) in th.iter().enumerate() {
            let r = &mut rep.theta_hat_range[i];
            r.0 = r.0.min(v);
            r.1 = r.1.max(v);
        }
        let finite = u.is_finite()
            && out.alpha.is_finite()
            && out.xi.is_finite()
            && out.h.is_finite()
            && out.tau.iter().all(|v| v.is_finite())
            && th.iter().all(|v| v.is_finite());
        // True error at t_k (before the hold), per quarter.
        let e = x - yd[0];
        let q = ((k / quarter_len) as usize).min(3);
        sum_sq[q] += e * e;
        count[q] += 1;
        rep.max_quarter[q] = rep.max_quarter[q].max(e.abs());
        // Hold u over [t_k, t_k+1]: RK4.
        let mut tt = t;
        for _ in 0..SUBSTEPS {
            let k1 = plant_rhs(&model, &mut phi, tt, x, u);
            let k2 = plant_rhs(&model, &mut phi, tt + h / 2.0, x + h / 2.0 * k1, u);
            let k3 = plant_rhs(&model, &mut phi, tt + h / 2.0, x + h / 2.0 * k2, u);
            let k4 = plant_rhs(&model, &mut phi, tt + h, x + h * k3, u);
            x += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
            tt += h;
        }
        if !(finite && x.is_finite()) {
            rep.non_finite += 1;
        }
        if k & ((1 << 24) - 1) == 0 && k > 0 {
            progress(k);
        }
    }
    for q in 0..4 {
        rep.rms_quarter[q] = (sum_sq[q] / count[q].max(1) as f64).sqrt();
    }
    rep.faults = st.faults;
    rep.theta_hat_final = st.theta_hat.as_slice().to_vec();
    rep
}
