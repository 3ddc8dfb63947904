//! The laws as loops: computed torque against the analytic error solution,
//! sampled → continuous as T_s → 0, the tabulated Y_d bit for bit, f32
//! against f64, `Const` against `Dyn`, gains through their symmetric part.

use crate::arm_loop::{ctrl, run_continuous, run_sampled, spec};
use crate::planar2::{self, Planar2, P};
use crate::properties::eval;
use dcarc::arm::{fill_yd_table, ArmController, ArmGains, ArmInput, ArmLaw, ArmSpec, YdTable};
use dcarc::nalgebra::{DMatrix, DVector, Matrix2, SVector, Vector2};
use dcarc::{AdaptationRate, ParamBox};

/// Computed torque with the exact θ_0 = θ and d = 0 makes the error linear:
/// ë + K_d ė + K_p e = 0, here decoupled (K_p = diag(25, 16), K_d = 10 I):
/// joint 1 critically damped, e = (e0 + (ė0 + 5e0)t)e^{−5t};
/// joint 2 roots −2, −8, e = A e^{−2t} + B e^{−8t}, A = (8e0 + ė0)/6, B = e0 − A.
#[test]
fn computed_torque_error_is_the_linear_solution() {
    let mut sp = spec(ArmLaw::ComputedTorque);
    sp.theta_0 = SVector::from(planar2::THETA);
    let c = ctrl(sp);
    let (qd, dqd, _) = planar2::reference(0.0);
    let (e0, de0) = ([0.3, -0.2], [0.5, 1.0]);
    let exact = |t: f64| {
        let e1 = (e0[0] + (de0[0] + 5.0 * e0[0]) * t) * (-5.0 * t).exp();
        let a = (8.0 * e0[1] + de0[1]) / 6.0;
        let e2 = a * (-2.0 * t).exp() + (e0[1] - a) * (-8.0 * t).exp();
        [e1, e2]
    };
    let mut worst = 0.0_f64;
    let mut n = 0;
    run_continuous(
        &c,
        &planar2::THETA,
        [qd[0] + e0[0], qd[1] + e0[1]],
        [dqd[0] + de0[0], dqd[1] + de0[1]],
        None,
        3.0,
        1e-3,
        |_, _| [0.0, 0.0],
        |smp| {
            let x = exact(smp.t);
            worst = worst.max((smp.out.e[0] - x[0]).abs().max((smp.out.e[1] - x[1]).abs()));
            n += 1;
        },
    );
    assert_eq!(n, 3001);
    assert!(
        worst < 1e-9,
        "CT error differs from the analytic solution by {worst}"
    );
    // With θ_0 off by 20 % the error is no longer the linear solution.
    let mut sp = spec(ArmLaw::ComputedTorque);
    sp.theta_0 = SVector::from(planar2::THETA) * 0.8;
    let c = ctrl(sp);
    let mut off = 0.0_f64;
    run_continuous(
        &c,
        &planar2::THETA,
        [qd[0] + e0[0], qd[1] + e0[1]],
        [dqd[0] + de0[0], dqd[1] + de0[1]],
        None,
        3.0,
        1e-3,
        |_, _| [0.0, 0.0],
        |smp| {
            let x = exact(smp.t);
            off = off.max((smp.out.e[0] - x[0]).abs());
        },
    );
    assert!(off > 1e-3, "a wrong theta_0 went unnoticed: {off}");
}

/// The sampled-data loop approaches the continuous-time one as T_s → 0:
/// the end-of-run error and θ̂ differences shrink roughly like T_s.
#[test]
fn sampled_tends_to_continuous() {
    for law in [ArmLaw::Arc, ArmLaw::Dcarc, ArmLaw::SlotineLi, ArmLaw::Dcal] {
        let c = ctrl(spec(law));
        let (qd, dqd, _) = planar2::reference(0.0);
        let (q0, dq0) = ([qd[0] + 0.2, qd[1] - 0.1], dqd);
        let t_end = 1.0;
        let mut cont = None;
        run_continuous(
            &c,
            &planar2::THETA,
            q0,
            dq0,
            None,
            t_end,
            1e-4,
            |_, _| [0.0, 0.0],
            |smp| {
                if (smp.t - t_end).abs() < 1e-12 {
                    cont = Some((smp.q, smp.state.theta_hat));
                }
            },
        );
        let (qc, thc) = cont.unwrap();
        let mut diffs = vec![];
        for ts in [4e-3, 1e-3, 2.5e-4] {
            let mut end = None;
            run_sampled(
                &c,
                &planar2::THETA,
                q0,
                dq0,
                None,
                t_end,
                ts,
                4,
                |_| [0.0, 0.0],
                |smp| {
                    if (smp.t - t_end).abs() < 1e-12 {
                        end = Some((smp.q, smp.state.theta_hat));
                    }
                },
            );
            let (qs, ths) = end.unwrap();
            let dq = ((qs[0] - qc[0]).powi(2) + (qs[1] - qc[1]).powi(2)).sqrt();
            let dth = (ths - thc).norm();
            diffs.push(dq + dth);
        }
        eprintln!("{law}: |sampled - continuous| at T_s = 4e-3, 1e-3, 2.5e-4: {diffs:?}");
        assert!(
            diffs[1] < 0.5 * diffs[0] && diffs[2] < 0.5 * diffs[1],
            "{law}: {diffs:?}"
        );
        assert!(diffs[2] < 5e-2, "{law}: {diffs:?}");
    }
}

/// DCARC (and DCAL, DRC) reading a table filled by `fill_yd_table` computes
/// bit for bit what it computes with Y_d on-line: torque, terms and θ̂.
#[test]
fn tabulated_y_d_is_bit_identical() {
    let ts = 1e-3;
    let k_max = 2000;
    let mut data = vec![0.0; k_max * 2 * P];
    let mut scratch = [0.0; 6];
    let filled = fill_yd_table(
        &Planar2,
        &mut data,
        0.0,
        ts,
        &mut scratch,
        |t, q, dq, ddq| {
            let r = planar2::reference(t);
            q.copy_from_slice(&r.0);
            dq.copy_from_slice(&r.1);
            ddq.copy_from_slice(&r.2);
        },
    );
    assert_eq!(filled, k_max);
    let table = YdTable::new(&data, 2, P).unwrap();
    assert_eq!(table.len(), k_max);
    assert!(table.sample(k_max).is_none());
    for law in [ArmLaw::Dcarc, ArmLaw::Dcal, ArmLaw::Drc] {
        let c = ctrl(spec(law));
        let (mut s1, mut s2) = (
            c.initial_state(None).unwrap(),
            c.initial_state(None).unwrap(),
        );
        let (mut o1, mut o2) = (c.new_output(), c.new_output());
        let (qd, dqd, _) = planar2::reference(0.0);
        let (mut q, mut dq) = ([qd[0] + 0.2, qd[1] - 0.1], dqd);
        for k in 0..k_max {
            let t = k as f64 * ts;
            let r = planar2::reference(t);
            let mk = |y_d| ArmInput {
                t,
                q: &q,
                dq: &dq,
                q_d: &r.0,
                dq_d: &r.1,
                ddq_d: &r.2,
                y_d,
            };
            c.step(&mut s1, &mk(None), ts, &mut o1);
            c.step(&mut s2, &mk(table.sample(k)), ts, &mut o2);
            for i in 0..2 {
                assert_eq!(o1.tau[i].to_bits(), o2.tau[i].to_bits(), "{law} k = {k}");
                assert_eq!(o1.tau_s2[i].to_bits(), o2.tau_s2[i].to_bits());
                assert_eq!(o1.h[i].to_bits(), o2.h[i].to_bits());
            }
            for j in 0..P {
                assert_eq!(
                    s1.theta_hat[j].to_bits(),
                    s2.theta_hat[j].to_bits(),
                    "{law} k = {k}"
                );
            }
            // plant: Euler is enough here, both paths see the same q, q̇
            let ddq = planar2::forward(&planar2::THETA, &q, &dq, o1.tau.as_slice(), &[0.0, 0.0]);
            for i in 0..2 {
                q[i] += ts * dq[i];
                dq[i] += ts * ddq[i];
            }
        }
    }
}

/// f32 and f64 run the same DCARC/ARC loop to within f32 precision.
#[test]
fn f32_matches_f64() {
    for law in [ArmLaw::Dcarc, ArmLaw::Arc, ArmLaw::ComputedTorque] {
        let c64 = ctrl(spec(law));
        let sp = spec(law);
        let g = &sp.gains;
        let cv = |v: &Vector2<f64>| v.map(|x| x as f32);
        let mut g32 = ArmGains::new(cv(&g.lambda), g.k_s.map(|x| x as f32), cv(&g.epsilon));
        g32.k_p = g.k_p.map(|x| x as f32);
        g32.k_d = g.k_d.map(|x| x as f32);
        g32.delta = cv(&g.delta);
        let (lo, hi) = planar2::theta_box();
        let b32 = ParamBox::new(
            SVector::<f32, P>::from(lo.map(|x| x as f32)),
            SVector::<f32, P>::from(hi.map(|x| x as f32)),
        )
        .unwrap();
        let sp32 = ArmSpec::new(
            law,
            b32.clone(),
            b32.midpoint(),
            AdaptationRate::new(SVector::from([5.0f32; P])).unwrap(),
            g32,
        );
        let c32 = ArmController::new(Planar2, sp32).unwrap();
        let (mut s64, mut s32) = (
            c64.initial_state(None).unwrap(),
            c32.initial_state(None).unwrap(),
        );
        let (mut o64, mut o32) = (c64.new_output(), c32.new_output());
        let ts = 1e-3;
        let mut worst = 0.0_f64;
        for k in 0..500 {
            let t = k as f64 * ts;
            let r = planar2::reference(t);
            let q = [r.0[0] + 0.1 * (3.0 * t).cos(), r.0[1] - 0.05];
            let dq = [r.1[0] - 0.3 * (3.0 * t).sin(), r.1[1] + 0.1];
            let i64 = ArmInput {
                t,
                q: &q,
                dq: &dq,
                q_d: &r.0,
                dq_d: &r.1,
                ddq_d: &r.2,
                y_d: None,
            };
            c64.step(&mut s64, &i64, ts, &mut o64);
            let f = |a: &[f64; 2]| [a[0] as f32, a[1] as f32];
            let (q32, dq32, qd32, dqd32, ddqd32) = (f(&q), f(&dq), f(&r.0), f(&r.1), f(&r.2));
            let i32_ = ArmInput {
                t: t as f32,
                q: &q32,
                dq: &dq32,
                q_d: &qd32,
                dq_d: &dqd32,
                ddq_d: &ddqd32,
                y_d: None,
            };
            c32.step(&mut s32, &i32_, ts as f32, &mut o32);
            for i in 0..2 {
                let d = (o64.tau[i] - o32.tau[i] as f64).abs() / (1.0 + o64.tau[i].abs());
                worst = worst.max(d);
            }
        }
        assert!(
            worst < 1e-4,
            "{law}: f32 vs f64 relative torque difference {worst}"
        );
    }
}

/// `Dyn` dimensions (the simulator's) give bit for bit the `Const` result.
#[test]
fn dyn_matches_const() {
    for law in ArmLaw::ALL {
        let c = ctrl(spec(law));
        let sp = spec(law);
        let g = &sp.gains;
        let dv = |v: &Vector2<f64>| DVector::from_column_slice(v.as_slice());
        let dm = |m: &Matrix2<f64>| DMatrix::from_column_slice(2, 2, m.as_slice());
        let mut gd = ArmGains::new(dv(&g.lambda), dm(&g.k_s), dv(&g.epsilon));
        gd.k_p = dm(&g.k_p);
        gd.k_d = dm(&g.k_d);
        gd.k_a = g.k_a;
        gd.delta = dv(&g.delta);
        let (lo, hi) = planar2::theta_box();
        let bd = ParamBox::new(
            DVector::from_column_slice(&lo),
            DVector::from_column_slice(&hi),
        )
        .unwrap();
        let spd = ArmSpec::new(
            law,
            bd.clone(),
            bd.midpoint(),
            AdaptationRate::new(DVector::from_element(P, 5.0)).unwrap(),
            gd,
        );
        let cd = ArmController::new(Planar2, spd).unwrap();
        let (mut s1, mut s2) = (
            c.initial_state(None).unwrap(),
            cd.initial_state(None).unwrap(),
        );
        let (mut o1, mut o2) = (c.new_output(), cd.new_output());
        for k in 0..50 {
            let t = k as f64 * 1e-2;
            let r = planar2::reference(t);
            let q = [r.0[0] + 0.1, r.0[1] - 0.05 * t];
            let dq = [r.1[0] - 0.3, r.1[1] + 0.1];
            let input = ArmInput {
                t,
                q: &q,
                dq: &dq,
                q_d: &r.0,
                dq_d: &r.1,
                ddq_d: &r.2,
                y_d: None,
            };
            c.step(&mut s1, &input, 1e-2, &mut o1);
            cd.step(&mut s2, &input, 1e-2, &mut o2);
            for i in 0..2 {
                assert_eq!(o1.tau[i].to_bits(), o2.tau[i].to_bits(), "{law}");
            }
            assert_eq!(s1.theta_hat.as_slice(), s2.theta_hat.as_slice(), "{law}");
        }
    }
}

/// A non-symmetric K_s acts through its symmetric part.
#[test]
fn gains_act_through_their_symmetric_part() {
    let mut a = spec(ArmLaw::Arc);
    a.gains.k_s = Matrix2::new(20.0, 6.0, -2.0, 15.0); // symmetric part [[20, 2], [2, 15]]
    let ca = ctrl(a);
    let cb = ctrl(spec(ArmLaw::Arc));
    assert_eq!(ca.gains().k_s, Matrix2::new(20.0, 2.0, 2.0, 15.0));
    let (q, dq) = ([0.4, -0.2], [0.1, 0.3]);
    let oa = eval(&ca, ca.theta_0().as_slice(), &q, &dq, 0.3);
    let ob = eval(&cb, cb.theta_0().as_slice(), &q, &dq, 0.3);
    assert_eq!(oa.tau, ob.tau);
}
