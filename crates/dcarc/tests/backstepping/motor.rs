//! A motor-like n = 2 plant with input dynamics, the trials' configurations
//! and the continuous closed loop they run.

use dcarc::autodiff::{regressor_rate_ad, AdReal};
use dcarc::backstepping::{
    backstepping, lyapunov_value_st, AlphaSPartials, Backstepping, BacksteppingInput,
    BacksteppingOutput, BacksteppingSpec, ClosedForm, InputModel,
};
use dcarc::design::{NormalFormSpec, XiSystem};
use dcarc::nalgebra::{DMatrix, DVector, Dyn};
use dcarc::scalar::c;
use dcarc::BacksteppingDesign;
use dcarc::{
    AdaptationRate, Compensator, Gains, HBound, Model, ParamBox, Real, RegressorSource, RobustForm,
};

// ---------------------------------------------------------------------------
// A motor-like n = 2 plant: position x_1, velocity x_2, torque u with its own
// uncertain dynamics, the same θ in both layers.
//   ẍ = θ_1 + θ_2 ẋ + θ_3 sin x + Δ + u,   u̇ = θ_1 sin x + θ_2 ẋ + θ_3 u + Δ_u + v

#[derive(Debug, Clone, Copy)]
pub(crate) struct Motor {
    /// δ(x) = d0 + d1 x_1².
    pub(crate) d0: f64,
    pub(crate) d1: f64,
    /// δ_u.
    pub(crate) du: f64,
}
impl<T: Real> Model<T> for Motor {
    fn num_params(&self) -> usize {
        3
    }
    fn regressor(&self, x: &[T], phi: &mut [T]) {
        phi[0] = T::one();
        phi[1] = x[1];
        phi[2] = x[0].sin();
    }
    fn delta_bound(&self, _t: T, x: &[T]) -> T {
        c::<T>(self.d0) + c::<T>(self.d1) * x[0] * x[0]
    }
}
impl<T: AdReal> InputModel<T> for Motor {
    fn input_regressor(&self, x: &[T], u: T, phi_u: &mut [T]) {
        phi_u[0] = x[0].sin();
        phi_u[1] = x[1];
        phi_u[2] = u;
    }
    fn input_delta_bound(&self, _t: T, _x: &[T], _u: T) -> T {
        c(self.du)
    }
    fn regressor_rate(&self, x_d: &[T], x_d_dot: &[T], phi_d_dot: &mut [T]) {
        // φ̇_d by forward-mode AD of the generic regressor above.
        regressor_rate_ad(self, x_d, x_d_dot, phi_d_dot);
    }
}

#[test]
pub(crate) fn regressor_rate_by_ad_equals_hand_derivative() {
    let m = Motor {
        d0: 0.1,
        d1: 0.0,
        du: 0.1,
    };
    let (x_d, x_d_dot) = ([0.7, -0.3], [-0.3, 1.9]);
    let mut r = [0.0; 3];
    InputModel::<f64>::regressor_rate(&m, &x_d, &x_d_dot, &mut r);
    // φ = [1, x_2, sin x_1] ⇒ φ̇_d = [0, ẍ_d, cos(x_d1) ẋ_d1]
    assert_eq!(r[0], 0.0);
    assert!((r[1] - 1.9).abs() < 1e-15);
    assert!((r[2] - 0.7f64.cos() * -0.3).abs() < 1e-15);
}

/// Everything a trial varies.
#[derive(Clone)]
pub(crate) struct Cfg {
    pub(crate) lo: [f64; 3],
    pub(crate) hi: [f64; 3],
    pub(crate) theta: [f64; 3],
    pub(crate) gamma: [f64; 3],
    pub(crate) k: f64,
    pub(crate) eps: f64,
    pub(crate) l_bar: [f64; 1],
    /// Integrator gain k_I (compensator A_c = 0, B_c = 1, C_c = k_I), or none.
    pub(crate) k_i: Option<f64>,
    pub(crate) robust: RobustForm,
    pub(crate) h_bound: HBound<f64>,
    pub(crate) eps_u: f64,
    pub(crate) robust_u: RobustForm,
    pub(crate) h_u_bound: HBound<f64>,
    pub(crate) delta_phi: [f64; 2],
    pub(crate) dphi_u3: f64,
    pub(crate) dphi_u4: f64,
    pub(crate) alpha_s_xi_bound: Option<f64>,
    pub(crate) k_su: Option<f64>,
    pub(crate) model: Motor,
    /// Δ = delta_amp sin(3t) (|Δ| ≤ d0), Δ_u = delta_u_amp cos(2t) (|Δ_u| ≤ du).
    pub(crate) delta_amp: f64,
    pub(crate) delta_u_amp: f64,
    /// y_d = ref_a sin(ref_w t).
    pub(crate) ref_a: f64,
    pub(crate) ref_w: f64,
}

impl Cfg {
    pub(crate) fn theta_bar(&self, i: usize) -> f64 {
        self.lo[i].abs().max(self.hi[i].abs())
    }
    pub(crate) fn nc(&self) -> usize {
        usize::from(self.k_i.is_some())
    }
    pub(crate) fn spec(&self) -> BacksteppingSpec<'_, f64, Dyn, Dyn, Dyn> {
        let compensator = match self.k_i {
            Some(ki) => Compensator {
                a: DMatrix::zeros(1, 1),
                b: DVector::from_element(1, 1.0),
                c: DVector::from_element(1, ki),
            },
            None => Compensator::none(Dyn(0)),
        };
        BacksteppingSpec {
            alpha: NormalFormSpec {
                source: RegressorSource::Desired,
                theta_box: ParamBox::new(
                    DVector::from_column_slice(&self.lo),
                    DVector::from_column_slice(&self.hi),
                )
                .unwrap(),
                gamma: AdaptationRate::new(DVector::from_column_slice(&self.gamma)).unwrap(),
                gains: Gains {
                    k: self.k,
                    epsilon: self.eps,
                    k_s1: None,
                    robust: self.robust,
                    h_bound: self.h_bound,
                },
                l_bar: &self.l_bar,
                compensator,
                q_xi: None,
                k_q: None,
                delta_phi: &self.delta_phi,
            },
            epsilon_u: self.eps_u,
            k_su: self.k_su,
            robust_u: self.robust_u,
            h_u_bound: self.h_u_bound,
            delta_phi_u3: self.dphi_u3,
            delta_phi_u4: self.dphi_u4,
            d_1: None,
            d_2: None,
            d_3: None,
            alpha_s_xi_bound: self.alpha_s_xi_bound,
        }
    }
    pub(crate) fn reference(&self, t: f64) -> [f64; 4] {
        let (a, w) = (self.ref_a, self.ref_w);
        let (s, co) = (w * t).sin_cos();
        [a * s, a * w * co, -a * w * w * s, -a * w * w * w * co]
    }
    pub(crate) fn delta(&self, t: f64) -> f64 {
        self.delta_amp * (3.0 * t).sin()
    }
    pub(crate) fn delta_u(&self, t: f64) -> f64 {
        self.delta_u_amp * (2.0 * t).cos()
    }
    pub(crate) fn phi(x: &[f64]) -> [f64; 3] {
        [1.0, x[1], x[0].sin()]
    }
    pub(crate) fn phi_u(x: &[f64], u: f64) -> [f64; 3] {
        [x[0].sin(), x[1], u]
    }
}

pub(crate) type DynBs<D> = Backstepping<f64, Motor, Dyn, Dyn, Dyn, D>;

pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// One recorded sample of the continuous closed loop.
pub(crate) struct Sample {
    pub(crate) t: f64,
    /// [x_1, x_2, u, θ̂_1..3, x_c…]
    pub(crate) s: Vec<f64>,
    pub(crate) out: BacksteppingOutput<f64, Dyn, Dyn, Dyn>,
    /// True ẋ_2 and u̇ at the sample.
    pub(crate) x2_dot: f64,
    pub(crate) u_dot: f64,
}

/// The closed loop (42)+(43) with the continuous-time law inside the RK4
/// right-hand side; θ̂ clamped into the box after every step (docs/theory.md §1).
pub(crate) fn simulate<D>(
    ctrl: &DynBs<D>,
    cfg: &Cfg,
    s0: Vec<f64>,
    dt: f64,
    steps: usize,
) -> Vec<Sample>
where
    D: AlphaSPartials<f64, Motor, Dyn, Dyn, Dyn>,
{
    let nc = cfg.nc();
    let mut st = ctrl
        .initial_state(&s0[3..6], &s0[..2], &cfg.reference(0.0)[..2])
        .unwrap();
    let mut out = ctrl.new_output();
    let mut rhs = |t: f64, s: &[f64], out: &mut BacksteppingOutput<f64, Dyn, Dyn, Dyn>| {
        st.theta_hat.as_mut_slice().copy_from_slice(&s[3..6]);
        st.x_c.as_mut_slice().copy_from_slice(&s[6..6 + nc]);
        let yd = cfg.reference(t);
        let x = &s[..2];
        let u = s[2];
        ctrl.evaluate(
            &st,
            &BacksteppingInput {
                t,
                x,
                u,
                y_d: &yd,
                phi_d: None,
                phi_d_dot: None,
            },
            out,
        );
        assert!(out.is_ok(), "fault at t = {t}: {:?}", out.status);
        let mut ds = vec![0.0; s.len()];
        ds[0] = s[1];
        ds[1] = dot(&Cfg::phi(x), &cfg.theta) + cfg.delta(t) + u;
        ds[2] = dot(&Cfg::phi_u(x, u), &cfg.theta) + cfg.delta_u(t) + out.v;
        ds[3..6].copy_from_slice(out.theta_hat_dot.as_slice());
        ds[6..6 + nc].copy_from_slice(out.alpha_layer.x_c_dot.as_slice());
        ds
    };
    let mut s = s0;
    // x_c(0) from (27): ξ(0) = 0.
    if nc > 0 {
        let st0 = ctrl
            .initial_state(&s[3..6], &s[..2], &cfg.reference(0.0)[..2])
            .unwrap();
        s[6] = st0.x_c[0];
    }
    let mut rec = Vec::with_capacity(steps + 1);
    let mut t = 0.0;
    for k in 0..=steps {
        let k1 = rhs(t, &s, &mut out);
        rec.push(Sample {
            t,
            s: s.clone(),
            out: out.clone(),
            x2_dot: k1[1],
            u_dot: k1[2],
        });
        if k == steps {
            break;
        }
        let add = |a: &[f64], b: &[f64], h: f64| {
            a.iter().zip(b).map(|(x, y)| x + h * y).collect::<Vec<_>>()
        };
        let k2 = rhs(t + dt / 2.0, &add(&s, &k1, dt / 2.0), &mut out);
        let k3 = rhs(t + dt / 2.0, &add(&s, &k2, dt / 2.0), &mut out);
        let k4 = rhs(t + dt, &add(&s, &k3, dt), &mut out);
        for i in 0..s.len() {
            s[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        for i in 0..3 {
            s[3 + i] = s[3 + i].clamp(cfg.lo[i], cfg.hi[i]);
        }
        t = (k + 1) as f64 * dt;
    }
    rec
}

pub(crate) fn v_st(xs: &XiSystem<f64, Dyn>, smp: &Sample, nc: usize) -> f64 {
    let o = &smp.out;
    lyapunov_value_st(
        xs,
        &smp.s[6..6 + nc],
        o.alpha_layer.e.as_slice(),
        o.xi,
        o.z_u,
    )
}

/// A tiny deterministic generator (xorshift64*), uniform in [a, b).
pub(crate) struct Rng(pub(crate) u64);
impl Rng {
    pub(crate) fn uniform(&mut self, a: f64, b: f64) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let r = (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64;
        a + (b - a) * r
    }
}

/// A random plant and design satisfying A1 and the bounds (23), (44) honestly
/// (constant δ so that a constant h dominates |φ_dᵀθ̃| + δ along the reference).
pub(crate) fn random_cfg(rng: &mut Rng, trial: usize, with_delta: bool) -> Cfg {
    let mut lo = [0.0; 3];
    let mut hi = [0.0; 3];
    let mut theta = [0.0; 3];
    for i in 0..3 {
        let mid = rng.uniform(-0.3, 0.3);
        let w = rng.uniform(0.05, 0.3);
        lo[i] = mid - w;
        hi[i] = mid + w;
        theta[i] = rng.uniform(lo[i] + 0.1 * w, hi[i] - 0.1 * w);
    }
    let d0 = if with_delta {
        rng.uniform(0.02, 0.2)
    } else {
        0.0
    };
    let du = if with_delta {
        rng.uniform(0.02, 0.2)
    } else {
        0.0
    };
    let (ref_a, ref_w) = (rng.uniform(0.2, 0.8), rng.uniform(0.5, 1.5));
    let mut cfg = Cfg {
        lo,
        hi,
        theta,
        gamma: [
            rng.uniform(0.5, 5.0),
            rng.uniform(0.5, 5.0),
            rng.uniform(0.5, 5.0),
        ],
        k: rng.uniform(0.5, 2.0),
        eps: rng.uniform(0.05, 0.5),
        l_bar: [rng.uniform(1.0, 3.0)],
        k_i: if !trial.is_multiple_of(2) {
            Some(rng.uniform(0.2, 1.0))
        } else {
            None
        },
        robust: if trial.is_multiple_of(3) {
            RobustForm::Quadratic
        } else {
            RobustForm::Tanh
        },
        h_bound: HBound::Elementwise,
        eps_u: rng.uniform(0.05, 0.5),
        robust_u: if trial.is_multiple_of(2) {
            RobustForm::Tanh
        } else {
            RobustForm::Quadratic
        },
        h_u_bound: HBound::Elementwise,
        delta_phi: [0.0; 2],
        dphi_u3: 0.0,
        dphi_u4: 0.0,
        alpha_s_xi_bound: None,
        k_su: None,
        model: Motor { d0, d1: 0.0, du },
        delta_amp: d0 * rng.uniform(0.3, 1.0),
        delta_u_amp: du * rng.uniform(0.3, 1.0),
        ref_a,
        ref_w,
    };
    let tbv = [cfg.theta_bar(0), cfg.theta_bar(1), cfg.theta_bar(2)];
    let tb = |i: usize| tbv[i];
    // (23): φ̃ᵀθ = θ_2 e_2 + θ_3 (sin x_1 − sin x_d1) ⇒ δ_φ = [θ̄_3, θ̄_2].
    cfg.delta_phi = [tb(2), tb(1)];
    // A constant h ≥ Σ_i max|φ_d,i| θ_M,i + δ, with φ_d = [1, ẏ_d, sin y_d].
    let tm = |i: usize| cfg.hi[i] - cfg.lo[i];
    let h = tm(0) + tm(1) * ref_a * ref_w + tm(2) * ref_a.min(1.0) + d0;
    cfg.h_bound = HBound::Given(h);
    // (44): φ̃_u = [sin x_1 − sin x_d1, e_2, u − u_d], u − u_d = z_u + α_s.
    // Read the α_s1 coefficients from a closed-form design (the α layer only),
    // |α_s2| ≤ s|ξ| with s = h²/(4ε) or κh²/ε.
    let mut pre = cfg.clone();
    pre.k_su = Some(1e12);
    let BacksteppingDesign {
        controller: ctrl, ..
    } = backstepping(Motor { ..cfg.model }, pre.spec(), Dyn(2), Dyn(1 + cfg.nc())).unwrap();
    let cf: &ClosedForm<f64, Dyn, Dyn> = ctrl.partials();
    let s = match cfg.robust {
        RobustForm::Quadratic => h * h / (4.0 * cfg.eps),
        _ => 0.2785 * h * h / cfg.eps,
    };
    let mut g2 = cf.d_e[0].powi(2) + (cf.d_xi_s1.abs() + s).powi(2);
    let mut e2 = 1.0 + cfg.l_bar[0].powi(2); // e_2 = ξ − l_1 e_1 − k_I x_c
    if let Some(ki) = cfg.k_i {
        g2 += cf.d_x_c[0].powi(2);
        e2 += ki * ki;
    }
    cfg.dphi_u3 = tb(0) + tb(1) * e2.sqrt() + tb(2) * g2.sqrt();
    cfg.dphi_u4 = tb(2);
    cfg
}

/// The true ξ̇ (from the plant), to turn `alpha_dot_known` into the true α̇.
pub(crate) fn xi_dot_true(cfg: &Cfg, smp: &Sample) -> f64 {
    let yd = cfg.reference(smp.t);
    let e = smp.out.alpha_layer.e.as_slice();
    // ξ = l_1 e_1 + e_2 + k_I x_c ⇒ ξ̇ = l_1 e_2 + (ẋ_2 − ÿ_d) + k_I e_1
    let mut v = cfg.l_bar[0] * e[1] + (smp.x2_dot - yd[2]);
    if let Some(ki) = cfg.k_i {
        v += ki * e[0];
    }
    v
}
