//! The bare formulas: the same u and θ̂ update, written out by hand, no
//! abstraction, no input checks, fixed-size arrays; and the checks that they
//! reproduce dcarc's u, θ̂ and x_c along a batch.

use crate::rig::{Axis, Inputs, Rig, Trig, BATCH, DELTA, FO_EPS, FO_GAMMA, FO_MAX, FO_MIN, TS};
use dcarc::nalgebra::{Const, U1, U2, U3, U4};
use std::hint::black_box;

/// Constants of the bare first-order DCARC.
pub(crate) struct BareFirst {
    pub(crate) theta_min: [f64; 4],
    pub(crate) theta_max: [f64; 4],
    pub(crate) theta_m: [f64; 4],
    pub(crate) gamma: [f64; 4],
    pub(crate) k_s1: f64,
    /// κ/ε, computed once (as dcarc does).
    pub(crate) kappa_eps: f64,
    pub(crate) delta: f64,
}

/// First-order DCARC (11)–(15): `u = ẋ_d − φ_dᵀθ̂ − k_s1 z − h tanh(0.2785 h z/ε)`,
/// `θ̂ ← clamp(θ̂ + T_s Γ φ_d z)`. `phi_d = None` ⇒ φ(x_d) computed here.
#[inline]
pub(crate) fn bare_first(
    c: &BareFirst,
    theta: &mut [f64; 4],
    x: f64,
    y_d: &[f64],
    phi_d: Option<&[f64]>,
    ts: f64,
) -> f64 {
    let x_d = y_d[0];
    let z = x - x_d;
    let phi = match phi_d {
        Some(r) => [r[0], r[1], r[2], r[3]],
        None => [1.0, (2.0 * x_d).sin(), x_d.cos(), (x_d / 0.05).tanh()],
    };
    let mut phi_theta = 0.0;
    for i in 0..4 {
        phi_theta += phi[i] * theta[i];
    }
    let alpha_f = y_d[1] - phi_theta;
    let alpha_s1 = -c.k_s1 * z;
    let mut h = c.delta;
    for i in 0..4 {
        h += phi[i].abs() * c.theta_m[i];
    }
    let alpha_s2 = -h * (c.kappa_eps * h * z).tanh();
    let u = alpha_f + alpha_s1 + alpha_s2;
    for i in 0..4 {
        theta[i] = (theta[i] + ts * c.gamma[i] * (phi[i] * z))
            .max(c.theta_min[i])
            .min(c.theta_max[i]);
    }
    u
}

/// Constants of the bare normal-form n = 2 DCARC with an integrator compensator.
pub(crate) struct BareN2 {
    pub(crate) theta_min: [f64; 3],
    pub(crate) theta_max: [f64; 3],
    pub(crate) theta_m: [f64; 3],
    pub(crate) gamma: [f64; 3],
    pub(crate) l1: f64,
    pub(crate) k_i: f64,
    /// `P_ξ B_ξ = [pb_c, pb_e]` with `x_ξ = [x_c, e_1]`.
    pub(crate) pb_c: f64,
    pub(crate) pb_e: f64,
    pub(crate) k_s1: f64,
    /// κ/ε, computed once (as dcarc does).
    pub(crate) kappa_eps: f64,
    pub(crate) delta: f64,
}

/// Normal form n = 2, (25) and (33): `ξ = k_I x_c + l_1 e_1 + e_2`,
/// `u = ÿ_d − φ_dᵀθ̂ − k_s1 ξ − k_I e_1 − l_1 e_2 − (pb_c x_c + pb_e e_1) − h tanh(0.2785 h ξ/ε)`,
/// `θ̂ ← clamp(θ̂ + T_s Γ φ_d ξ)`, `x_c ← x_c + T_s e_1`.
#[inline]
pub(crate) fn bare_n2(
    c: &BareN2,
    theta: &mut [f64; 3],
    x_c: &mut f64,
    x: &[f64],
    y_d: &[f64],
    phi_d: Option<&[f64]>,
    ts: f64,
) -> f64 {
    let e1 = x[0] - y_d[0];
    let e2 = x[1] - y_d[1];
    let xi = c.k_i * *x_c + c.l1 * e1 + e2;
    let phi = match phi_d {
        Some(r) => [r[0], r[1], r[2]],
        None => [1.0, y_d[1], y_d[0].sin()],
    };
    let mut phi_theta = 0.0;
    for i in 0..3 {
        phi_theta += phi[i] * theta[i];
    }
    let alpha_f = y_d[2] - phi_theta;
    let alpha_s1 = -c.k_s1 * xi - c.k_i * e1 - c.l1 * e2 - (c.pb_c * *x_c + c.pb_e * e1);
    let mut h = c.delta;
    for i in 0..3 {
        h += phi[i].abs() * c.theta_m[i];
    }
    let alpha_s2 = -h * (c.kappa_eps * h * xi).tanh();
    let u = alpha_f + alpha_s1 + alpha_s2;
    for i in 0..3 {
        theta[i] = (theta[i] + ts * c.gamma[i] * (phi[i] * xi))
            .max(c.theta_min[i])
            .min(c.theta_max[i]);
    }
    *x_c += ts * e1;
    u
}

pub(crate) fn widths<const P: usize>(lo: &[f64; P], hi: &[f64; P]) -> [f64; P] {
    core::array::from_fn(|i| hi[i] - lo[i])
}

pub(crate) fn bare_first_consts(k_s1: f64) -> BareFirst {
    BareFirst {
        theta_min: FO_MIN,
        theta_max: FO_MAX,
        theta_m: widths(&FO_MIN, &FO_MAX),
        gamma: FO_GAMMA,
        k_s1,
        kappa_eps: 0.2785 / FO_EPS,
        delta: DELTA,
    }
}

/// A batch of the bare first-order formula; `CHAIN` as in `Rig::batch_chained`.
pub(crate) fn bare_first_batch<const CHAIN: bool>(
    c: &BareFirst,
    theta0: &[f64; 4],
    inp: &Inputs<f64>,
    table: bool,
) -> f64 {
    let mut theta = *theta0;
    let mut acc = 0.0;
    let zero = black_box(0.0);
    let mut u = 0.0;
    for k in 0..BATCH {
        let inp = black_box(inp);
        let y_d = &inp.y_d[k * 2..k * 2 + 2];
        let row = table.then(|| &inp.phi_d[k * 4..k * 4 + 4]);
        let x = if CHAIN { inp.x[k] + zero * u } else { inp.x[k] };
        u = bare_first(c, &mut theta, x, y_d, row, TS);
        acc += u;
    }
    acc + theta[0]
}

/// A batch of the bare n = 2 formula; `CHAIN` as in `Rig::batch_chained`.
pub(crate) fn bare_n2_batch<const CHAIN: bool>(
    c: &BareN2,
    theta0: &[f64; 3],
    x_c0: f64,
    inp: &Inputs<f64>,
    table: bool,
) -> f64 {
    let mut theta = *theta0;
    let mut x_c = x_c0;
    let mut acc = 0.0;
    let zero = black_box(0.0);
    let mut u = 0.0;
    let mut xb = [0.0; 2];
    for k in 0..BATCH {
        let inp = black_box(inp);
        let x = &inp.x[k * 2..k * 2 + 2];
        let x = if CHAIN {
            xb.copy_from_slice(x);
            xb[0] += zero * u;
            &xb[..]
        } else {
            x
        };
        let y_d = &inp.y_d[k * 3..k * 3 + 3];
        let row = table.then(|| &inp.phi_d[k * 3..k * 3 + 3]);
        u = bare_n2(c, &mut theta, &mut x_c, x, y_d, row, TS);
        acc += u;
    }
    acc + theta[0] + x_c
}

pub(crate) fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * (1.0 + a.abs().max(b.abs()))
}

/// The bare first-order formula gives dcarc's u and θ̂ at every step (1e-12).
pub(crate) fn check_bare_first_order(rig: &mut Rig<f64, Trig, U1, U4, Const<0>>, c: &BareFirst) {
    for table in [false, true] {
        rig.state.theta_hat.copy_from(&rig.theta0);
        let mut theta: [f64; 4] = core::array::from_fn(|i| rig.theta0[i]);
        let tb = rig.inputs.table();
        for k in 0..BATCH {
            let input = rig.inputs.input(k, table.then_some(&tb));
            let u = rig.ctrl.step(&mut rig.state, &input, TS, &mut rig.out);
            let ub = bare_first(c, &mut theta, input.x[0], input.y_d, input.phi_d, TS);
            assert!(
                close(u, ub),
                "first order (table {table}) step {k}: u {u} vs bare {ub}"
            );
            for i in 0..4 {
                assert!(
                    close(rig.state.theta_hat[i], theta[i]),
                    "first order (table {table}) step {k}: theta_hat[{i}]"
                );
            }
        }
    }
}

/// The bare n = 2 formula gives dcarc's u, θ̂ and x_c at every step (1e-12).
pub(crate) fn check_bare_n2(rig: &mut Rig<f64, Axis, U2, U3, U1>, c: &BareN2) {
    for table in [false, true] {
        rig.state.theta_hat.copy_from(&rig.theta0);
        rig.state.x_c.copy_from(&rig.x_c0);
        let mut theta: [f64; 3] = core::array::from_fn(|i| rig.theta0[i]);
        let mut x_c = rig.x_c0[0];
        let tb = rig.inputs.table();
        for k in 0..BATCH {
            let input = rig.inputs.input(k, table.then_some(&tb));
            let u = rig.ctrl.step(&mut rig.state, &input, TS, &mut rig.out);
            let ub = bare_n2(c, &mut theta, &mut x_c, input.x, input.y_d, input.phi_d, TS);
            assert!(
                close(u, ub),
                "n = 2 (table {table}) step {k}: u {u} vs bare {ub}"
            );
            for i in 0..3 {
                assert!(
                    close(rig.state.theta_hat[i], theta[i]),
                    "n = 2 step {k}: theta_hat[{i}]"
                );
            }
            assert!(close(rig.state.x_c[0], x_c), "n = 2 step {k}: x_c");
        }
    }
}
