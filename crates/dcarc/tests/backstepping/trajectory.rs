//! α̇ and the corrected error equation (47) along closed-loop trajectories,
//! and the partials of α_s: AD against the closed form and against central
//! differences.

use super::motor::{dot, random_cfg, simulate, xi_dot_true, Cfg, Motor, Rng};
use dcarc::autodiff::backstepping_ad;
use dcarc::backstepping::{backstepping, BacksteppingInput};
use dcarc::nalgebra::Dyn;
use dcarc::BacksteppingDesign;
use dcarc::{HBound, RobustForm};

#[test]
fn alpha_dot_and_corrected_z_u_equation_match_the_trajectory() {
    // State- and time-dependent h (norm form: smooth in t), δ(x) = 0.1 + 0.05 x_1²,
    // tanh forms, integrator compensator: partials by AD.
    let mut cfg = Cfg {
        lo: [-0.5, -0.6, -0.8],
        hi: [0.5, 0.2, -0.2],
        theta: [0.3, -0.3, -0.5],
        gamma: [2.0, 1.0, 1.5],
        k: 1.0,
        eps: 0.3,
        l_bar: [2.0],
        k_i: Some(0.5),
        robust: RobustForm::Tanh,
        h_bound: HBound::Norm,
        eps_u: 0.3,
        robust_u: RobustForm::Tanh,
        h_u_bound: HBound::Elementwise,
        // The identities checked here hold whatever the bounds; zero bounds keep
        // (55) small (k_su = 5) so the loop is not stiff.
        delta_phi: [0.0, 0.0],
        dphi_u3: 0.0,
        dphi_u4: 0.0,
        alpha_s_xi_bound: Some(20.0),
        k_su: None,
        model: Motor {
            d0: 0.1,
            d1: 0.05,
            du: 0.1,
        },
        delta_amp: 0.08,
        delta_u_amp: 0.07,
        ref_a: 0.6,
        ref_w: 1.3,
    };
    cfg.k_su = Some(5.0);
    let BacksteppingDesign {
        controller: ctrl, ..
    } = backstepping_ad(cfg.model, cfg.spec(), Dyn(2), Dyn(2)).unwrap();
    // Central differences with a 5e-5 step: the residual is O(dt²) truncation
    // (halving dt divides it by 4), here ~3e-6 relative.
    let dt = 5e-5;
    let rec = simulate(
        &ctrl,
        &cfg,
        vec![0.3, -0.2, 0.4, 0.0, -0.1, -0.4, 0.0],
        dt,
        20000,
    );
    let th = cfg.theta;
    let (mut worst_a, mut worst_z, mut scale_a, mut scale_z) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for k in 1..rec.len() - 1 {
        let smp = &rec[k];
        let o = &smp.out;
        let x = &smp.s[..2];
        let u = smp.s[2];
        let theta_hat = &smp.s[3..6];
        let theta_tilde: Vec<f64> = (0..3).map(|i| theta_hat[i] - th[i]).collect();
        let phi_d = o.alpha_layer.phi.as_slice();
        let phi_tilde: Vec<f64> = (0..3).map(|i| Cfg::phi(x)[i] - phi_d[i]).collect();
        let phi_u_tilde: Vec<f64> = (0..3).map(|i| Cfg::phi_u(x, u)[i] - o.phi_ud[i]).collect();
        let a = o.partials.d_xi;
        let delta = cfg.delta(smp.t);
        // α̇ from the partials: the known part plus (∂α_s/∂ξ)(ξ̇_true − ξ̇_known).
        let alpha_dot = o.alpha_dot_known + a * (xi_dot_true(&cfg, smp) - o.xi_dot_known);
        // ... which must equal (∂α_s/∂ξ)(φ̃ᵀθ − φ_dᵀθ̃ + Δ) on top of the known part (39).
        let unc = dot(&phi_tilde, &th) - dot(phi_d, &theta_tilde) + delta;
        assert!((alpha_dot - (o.alpha_dot_known + a * unc)).abs() < 1e-9 * (1.0 + alpha_dot.abs()));
        let fd_alpha = (rec[k + 1].out.alpha - rec[k - 1].out.alpha) / (2.0 * dt);
        worst_a = worst_a.max((alpha_dot - fd_alpha).abs());
        scale_a = scale_a.max(alpha_dot.abs());
        // Corrected (47); in continuous time v_s3 − (∂α_f/∂θ̂)θ̂̇ = v_s3 + φ_dᵀθ̂̇ = 0.
        let z_dot = -ctrl.k_su() * o.z_u - o.xi + dot(&phi_u_tilde, &th) - a * dot(&phi_tilde, &th)
            + o.v_s2
            - dot(o.varphi_u.as_slice(), &theta_tilde)
            + cfg.delta_u(smp.t)
            - a * delta
            + o.v_s3
            + dot(phi_d, o.theta_hat_dot.as_slice());
        // Also ż_u = u̇ − α̇ directly.
        assert!(
            (z_dot - (smp.u_dot - alpha_dot)).abs() < 1e-8 * (1.0 + z_dot.abs()),
            "t={}",
            smp.t
        );
        let fd_z = (rec[k + 1].out.z_u - rec[k - 1].out.z_u) / (2.0 * dt);
        worst_z = worst_z.max((z_dot - fd_z).abs());
        scale_z = scale_z.max(z_dot.abs());
    }
    assert!(
        scale_a > 0.1 && scale_z > 0.1,
        "trivial trajectory: {scale_a} {scale_z}"
    );
    assert!(
        worst_a < 1e-5 * scale_a,
        "α̇: worst {worst_a} vs scale {scale_a}"
    );
    assert!(
        worst_z < 1e-5 * scale_z,
        "ż_u: worst {worst_z} vs scale {scale_z}"
    );
    // ∂α_s/∂t is really exercised (h depends on t through φ_d).
    assert!(rec.iter().any(|s| s.out.partials.d_t.abs() > 1e-3));
}

#[test]
fn ad_partials_equal_closed_form_for_constant_gains() {
    for (k_i, robust) in [
        (None, RobustForm::Tanh),
        (Some(0.7), RobustForm::Tanh),
        (Some(0.4), RobustForm::Quadratic),
    ] {
        let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
        let mut cfg = random_cfg(&mut rng, 0, true);
        cfg.k_i = k_i;
        cfg.robust = robust;
        cfg.k_su = None;
        let BacksteppingDesign { controller: cf, .. } =
            backstepping(cfg.model, cfg.spec(), Dyn(2), Dyn(1 + cfg.nc())).unwrap();
        let BacksteppingDesign { controller: ad, .. } =
            backstepping_ad(cfg.model, cfg.spec(), Dyn(2), Dyn(1 + cfg.nc())).unwrap();
        // Hand formula for n = 2, n_c = 0 (A_ξ = −l_1, P_ξ = 1/(2l_1)):
        // α_s1 = −k_s1ξ − l_1e_2 − e_1/(2l_1), e_2 = ξ − l_1e_1
        // ⇒ ∂α_s1/∂ξ = −k_s1 − l_1, ∂α_s1/∂e_1 = l_1² − 1/(2l_1).
        if k_i.is_none() {
            let l1 = cfg.l_bar[0];
            let ks1 = cf.alpha_layer().k_s1();
            assert!((cf.partials().d_xi_s1 - (-ks1 - l1)).abs() < 1e-12);
            assert!((cf.partials().d_e[0] - (l1 * l1 - 0.5 / l1)).abs() < 1e-12);
        }
        let (mut oc, mut oa) = (cf.new_output(), ad.new_output());
        for _ in 0..20 {
            let t = rng.uniform(0.0, 10.0);
            let x = [rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0)];
            let u = rng.uniform(-1.0, 1.0);
            let th: Vec<f64> = (0..3).map(|i| rng.uniform(cfg.lo[i], cfg.hi[i])).collect();
            let mut st = cf.initial_state(&th, &x, &cfg.reference(t)[..2]).unwrap();
            if k_i.is_some() {
                st.x_c[0] = rng.uniform(-1.0, 1.0);
            }
            let yd = cfg.reference(t);
            let inp = BacksteppingInput {
                t,
                x: &x,
                u,
                y_d: &yd,
                phi_d: None,
                phi_d_dot: None,
            };
            cf.evaluate(&st, &inp, &mut oc);
            ad.evaluate(&st, &inp, &mut oa);
            let (pc, pa) = (&oc.partials, &oa.partials);
            let tol = 1e-12 * (1.0 + pc.d_xi.abs());
            assert!(
                (pc.d_xi - pa.d_xi).abs() < tol,
                "{} vs {}",
                pc.d_xi,
                pa.d_xi
            );
            assert!(pa.d_t.abs() < 1e-12 && pc.d_t == 0.0);
            assert!((pc.d_e[0] - pa.d_e[0]).abs() < tol);
            if k_i.is_some() {
                assert!((pc.d_x_c[0] - pa.d_x_c[0]).abs() < tol);
            }
            assert!((oc.v - oa.v).abs() < 1e-10 * (1.0 + oc.v.abs()));
        }
    }
}

#[test]
fn ad_partials_match_central_differences_for_state_and_time_dependent_h() {
    // h element-wise (depends on t through φ_d), δ(x) = 0.1 + 0.3 x_1² (depends on x):
    // compare with central differences of α_s in the x_e, t coordinates.
    let mut rng = Rng(42);
    let mut cfg = random_cfg(&mut rng, 1, true);
    cfg.model = Motor {
        d0: 0.1,
        d1: 0.3,
        du: 0.1,
    };
    cfg.h_bound = HBound::Elementwise;
    cfg.alpha_s_xi_bound = Some(100.0);
    cfg.k_su = Some(1e6);
    let BacksteppingDesign { controller: ad, .. } =
        backstepping_ad(cfg.model, cfg.spec(), Dyn(2), Dyn(2)).unwrap();
    let ki = cfg.k_i.unwrap();
    let l1 = cfg.l_bar[0];
    let mut out = ad.new_output();
    // α_s at (x_c, e_1, ξ, t), with e_2 = ξ − l_1 e_1 − k_I x_c and x = x_d(t) + e.
    let mut alpha_s = |xc: f64, e1: f64, xi: f64, t: f64| {
        let yd = cfg.reference(t);
        let e2 = xi - l1 * e1 - ki * xc;
        let x = [yd[0] + e1, yd[1] + e2];
        let mut st = ad.initial_state(&[0.0, 0.0, 0.0], &x, &yd[..2]).unwrap();
        st.x_c[0] = xc;
        ad.evaluate(
            &st,
            &BacksteppingInput {
                t,
                x: &x,
                u: 0.0,
                y_d: &yd,
                phi_d: None,
                phi_d_dot: None,
            },
            &mut out,
        );
        assert!(out.is_ok());
        let a = &out.alpha_layer;
        (a.alpha_s1 + a.alpha_s2, out.partials.clone())
    };
    for _ in 0..10 {
        let (xc, e1, xi, t) = (
            rng.uniform(-1.0, 1.0),
            rng.uniform(-1.0, 1.0),
            rng.uniform(-0.3, 0.3),
            rng.uniform(0.1, 5.0),
        );
        let (_, g) = alpha_s(xc, e1, xi, t);
        let hs = 1e-5;
        let cd = |f: &mut dyn FnMut(f64) -> f64| (f(hs) - f(-hs)) / (2.0 * hs);
        let d_xc = cd(&mut |d| alpha_s(xc + d, e1, xi, t).0);
        let d_e1 = cd(&mut |d| alpha_s(xc, e1 + d, xi, t).0);
        let d_xi = cd(&mut |d| alpha_s(xc, e1, xi + d, t).0);
        let d_t = cd(&mut |d| alpha_s(xc, e1, xi, t + d).0);
        let close = |a: f64, b: f64| (a - b).abs() < 1e-6 * (1.0 + b.abs());
        assert!(close(g.d_x_c[0], d_xc), "x_c: {} vs {d_xc}", g.d_x_c[0]);
        assert!(close(g.d_e[0], d_e1), "e_1: {} vs {d_e1}", g.d_e[0]);
        assert!(close(g.d_xi, d_xi), "ξ: {} vs {d_xi}", g.d_xi);
        assert!(close(g.d_t, d_t), "t: {} vs {d_t}", g.d_t);
    }
}
