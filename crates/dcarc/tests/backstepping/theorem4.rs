//! Theorem 4 part A (the bound (56)) along random closed loops and part B
//! (convergence without disturbances).

use super::motor::{random_cfg, simulate, v_st, Cfg, DynBs, Motor, Rng};
use dcarc::autodiff::backstepping_ad;
use dcarc::backstepping::{backstepping, AlphaSPartials, BacksteppingInput, BacksteppingReport};
use dcarc::design::XiSystem;
use dcarc::nalgebra::Dyn;
use dcarc::BacksteppingDesign;
use dcarc::{HBound, RobustForm};

fn check_theorem4_a<D>(
    ctrl: &DynBs<D>,
    r: &BacksteppingReport,
    xs: &XiSystem<f64, Dyn>,
    cfg: &Cfg,
    s0: Vec<f64>,
    trial: usize,
) where
    D: AlphaSPartials<f64, Motor, Dyn, Dyn, Dyn>,
{
    let dt = (0.5 / r.k_su.max(1.0)).min(2e-3);
    let t_end = 3.0;
    let rec = simulate(ctrl, cfg, s0, dt, (t_end / dt) as usize);
    let nc = cfg.nc();
    let v0 = v_st(xs, &rec[0], nc);
    let mut worst = f64::NEG_INFINITY;
    for smp in &rec {
        let v = v_st(xs, smp, nc);
        let env = r.vst_envelope(v0, smp.t);
        worst = worst.max(v - env);
        assert!(
            v <= env + 1e-6 * (1.0 + v0),
            "trial {trial}: V_st({}) = {v} > envelope {env}",
            smp.t
        );
        assert!(cfg
            .lo
            .iter()
            .zip(&cfg.hi)
            .enumerate()
            .all(|(i, (l, h))| smp.s[3 + i] >= *l && smp.s[3 + i] <= *h));
    }
    assert!(worst.is_finite());
}

#[test]
fn theorem4_part_a_along_random_closed_loops() {
    let mut rng = Rng(0xD1B5_4A32_D192_ED03);
    for trial in 0..6 {
        let mut cfg = random_cfg(&mut rng, trial, true);
        let nx = Dyn(1 + cfg.nc());
        // Initial errors in position, velocity and z_u.
        let yd = cfg.reference(0.0);
        let th0: Vec<f64> = (0..3).map(|i| rng.uniform(cfg.lo[i], cfg.hi[i])).collect();
        let x0 = [
            yd[0] + rng.uniform(-0.3, 0.3),
            yd[1] + rng.uniform(-0.3, 0.3),
        ];
        if trial.is_multiple_of(2) {
            let BacksteppingDesign {
                controller: ctrl,
                report: r,
                xi: xs,
            } = backstepping(cfg.model, cfg.spec(), Dyn(2), nx).unwrap();
            assert!(r.conditions.all_hold() && r.k_su >= r.k_su_required);
            let u0 = alpha_at(&ctrl, &cfg, &x0, &th0) + rng.uniform(-0.3, 0.3);
            let mut s0 = vec![x0[0], x0[1], u0];
            s0.extend(&th0);
            s0.extend(std::iter::repeat_n(0.0, cfg.nc()));
            check_theorem4_a(&ctrl, &r, &xs, &cfg, s0, trial);
        } else {
            // h element-wise (time-varying through φ_d(t)), partials by AD:
            // |∂α_s/∂ξ| ≤ |∂α_s1/∂ξ| + κ h_max²/ε (tanh) or h_max²/(4ε) (quadratic).
            let HBound::Given(h_max) = cfg.h_bound else {
                unreachable!()
            };
            let mut pre = cfg.clone();
            pre.k_su = Some(1e12);
            let BacksteppingDesign { controller: p, .. } =
                backstepping(cfg.model, pre.spec(), Dyn(2), nx).unwrap();
            let s = match cfg.robust {
                RobustForm::Quadratic => h_max * h_max / (4.0 * cfg.eps),
                _ => 0.2785 * h_max * h_max / cfg.eps,
            };
            cfg.alpha_s_xi_bound = Some(p.partials().d_xi_s1.abs() + s);
            cfg.h_bound = HBound::Elementwise;
            let BacksteppingDesign {
                controller: ctrl,
                report: r,
                xi: xs,
            } = backstepping_ad(cfg.model, cfg.spec(), Dyn(2), nx).unwrap();
            let u0 = alpha_at(&ctrl, &cfg, &x0, &th0) + rng.uniform(-0.3, 0.3);
            let mut s0 = vec![x0[0], x0[1], u0];
            s0.extend(&th0);
            s0.extend(std::iter::repeat_n(0.0, cfg.nc()));
            check_theorem4_a(&ctrl, &r, &xs, &cfg, s0, trial);
        }
    }
}

/// α at t = 0 for the initial state (to start with a chosen z_u(0)).
fn alpha_at<D: AlphaSPartials<f64, Motor, Dyn, Dyn, Dyn>>(
    ctrl: &DynBs<D>,
    cfg: &Cfg,
    x0: &[f64],
    th0: &[f64],
) -> f64 {
    let yd = cfg.reference(0.0);
    let st = ctrl.initial_state(th0, x0, &yd[..2]).unwrap();
    let mut out = ctrl.new_output();
    ctrl.evaluate(
        &st,
        &BacksteppingInput {
            t: 0.0,
            x: x0,
            u: 0.0,
            y_d: &yd,
            phi_d: None,
            phi_d_dot: None,
        },
        &mut out,
    );
    out.alpha
}

#[test]
fn theorem4_part_b_tracking_error_converges_without_disturbances() {
    let mut rng = Rng(7);
    for trial in 0..2 {
        let cfg = random_cfg(&mut rng, trial, false);
        let BacksteppingDesign {
            controller: ctrl,
            report: r,
            ..
        } = backstepping(cfg.model, cfg.spec(), Dyn(2), Dyn(1 + cfg.nc())).unwrap();
        let yd = cfg.reference(0.0);
        let th0: Vec<f64> = (0..3).map(|i| 0.5 * (cfg.lo[i] + cfg.hi[i])).collect();
        let x0 = [yd[0] + 0.3, yd[1] - 0.2];
        let u0 = alpha_at(&ctrl, &cfg, &x0, &th0) + 0.2;
        let mut s0 = vec![x0[0], x0[1], u0];
        s0.extend(&th0);
        s0.extend(std::iter::repeat_n(0.0, cfg.nc()));
        let dt = (0.5 / r.k_su.max(1.0)).min(2e-3);
        let t_end = 40.0;
        let rec = simulate(&ctrl, &cfg, s0, dt, (t_end / dt) as usize);
        let max_e = |from: f64, to: f64| {
            rec.iter()
                .filter(|s| s.t >= from && s.t <= to)
                .map(|s| {
                    s.out.alpha_layer.e[0]
                        .abs()
                        .max(s.out.alpha_layer.e[1].abs())
                })
                .fold(0.0f64, f64::max)
        };
        // Windowed maxima of |e|: strictly decreasing, and the last one small.
        let w = [
            max_e(0.0, 2.0),
            max_e(10.0, 12.0),
            max_e(20.0, 22.0),
            max_e(t_end - 2.0, t_end),
        ];
        let (early, late) = (w[0], w[3]);
        assert!(early >= 0.2);
        assert!(
            w.windows(2).all(|p| p[1] < p[0]),
            "trial {trial}: not decreasing {w:?}"
        );
        assert!(late < 1e-2 * early, "trial {trial}: {w:?}");
    }
}
