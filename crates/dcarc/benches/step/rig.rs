//! The controllers under test: their models and designs, a precomputed
//! trajectory of measurements and references, and the batch runner ([`Rig`]).

use dcarc::nalgebra::{allocator::Allocator, DefaultAllocator, Dim, OMatrix, OVector, U0, U1};
use dcarc::scalar::c as cst;
use dcarc::table::{fill_phi_table, PhiTable};
use dcarc::NormalFormDesign;
use dcarc::{
    design::{first_order, normal_form, FirstOrderSpec, NormalFormSpec},
    AdaptationRate, Compensator, Controller, ControllerState, DeltaPhi, Gains, LawDims, Model,
    ParamBox, Real, RegressorSource, StepInput, StepOutput,
};
use std::hint::black_box;

/// Steps per timed batch.
pub(crate) const BATCH: usize = 1024;
/// Sample period T_s.
pub(crate) const TS: f64 = 1e-3;

// First-order case: ẋ = θ_1 + θ_2 sin 2x + θ_3 cos x + θ_4 tanh(x/0.05) + Δ + u.
pub(crate) const FO_MIN: [f64; 4] = [-1.0, 0.0, -1.0, -2.0];
pub(crate) const FO_MAX: [f64; 4] = [1.0, 2.0, 1.0, 0.0];
pub(crate) const FO_GAMMA: [f64; 4] = [20.0, 20.0, 20.0, 20.0];
pub(crate) const FO_K: f64 = 10.0;
pub(crate) const FO_EPS: f64 = 0.01;
/// A constant δ_φ of (10) (folded into k_s1 = k + δ_φ at design time).
pub(crate) const FO_DPHI: f64 = 45.0;
pub(crate) const DELTA: f64 = 0.2;

// Normal-form case: x⁽ⁿ⁾ = θ_1 + θ_2 x_n + θ_3 sin x_1 + Δ + u.
pub(crate) const NF_MIN: [f64; 3] = [-1.0, -2.0, 0.0];
pub(crate) const NF_MAX: [f64; 3] = [1.0, 0.5, 2.0];
pub(crate) const NF_GAMMA: [f64; 3] = [10.0, 10.0, 10.0];
pub(crate) const NF_K_I: f64 = 1.0;
pub(crate) const NF_K: f64 = 2.0;
pub(crate) const NF_EPS: f64 = 0.05;

/// φ(x) = [1, sin 2x, cos x, tanh(x/0.05)], δ = 0.2.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Trig;

impl<T: Real> Model<T> for Trig {
    fn num_params(&self) -> usize {
        4
    }
    #[inline]
    fn regressor(&self, x: &[T], phi: &mut [T]) {
        let x = x[0];
        phi[0] = T::one();
        phi[1] = (cst::<T>(2.0) * x).sin();
        phi[2] = x.cos();
        phi[3] = (x / cst::<T>(0.05)).tanh();
    }
    #[inline]
    fn delta_bound(&self, _t: T, _x: &[T]) -> T {
        cst(DELTA)
    }
}

/// φ(x) = [1, x_n, sin x_1], δ = 0.2 (an axis with load, viscous friction
/// and a gravity-like term).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Axis {
    pub(crate) n: usize,
}

impl<T: Real> Model<T> for Axis {
    fn num_params(&self) -> usize {
        3
    }
    #[inline]
    fn regressor(&self, x: &[T], phi: &mut [T]) {
        phi[0] = T::one();
        phi[1] = x[self.n - 1];
        phi[2] = x[0].sin();
    }
    #[inline]
    fn delta_bound(&self, _t: T, _x: &[T]) -> T {
        cst(DELTA)
    }
}

/// A precomputed trajectory: `t_k`, measured `x_k` (n per sample),
/// `[y_d … y_d^(n)](t_k)` (n + 1 per sample) and the φ_d table (p per sample).
pub(crate) struct Inputs<T> {
    pub(crate) n: usize,
    pub(crate) p: usize,
    pub(crate) t: Vec<T>,
    pub(crate) x: Vec<T>,
    pub(crate) y_d: Vec<T>,
    pub(crate) phi_d: Vec<T>,
}

/// `y_d(t) = sin(2π·0.5 t) + 0.3 sin(2π·1.3 t + 1)` and its derivatives.
pub(crate) fn reference(t: f64, out: &mut [f64]) {
    let terms = [
        (1.0, 2.0 * std::f64::consts::PI * 0.5, 0.0),
        (0.3, 2.0 * std::f64::consts::PI * 1.3, 1.0),
    ];
    out.fill(0.0);
    for (a, w, ph) in terms {
        for (j, o) in out.iter_mut().enumerate() {
            *o +=
                a * w.powi(j as i32) * (w * t + ph + j as f64 * std::f64::consts::FRAC_PI_2).sin();
        }
    }
}

impl<T: Real> Inputs<T> {
    pub(crate) fn new<M: Model<T>, N: Dim, P: Dim, NC: Dim>(
        ctrl: &Controller<T, M, N, P, NC>,
    ) -> Self
    where
        DefaultAllocator: LawDims<N, P, NC>,
    {
        let n = ctrl.order();
        let p = ctrl.num_params();
        let mut t = Vec::with_capacity(BATCH);
        let mut x = Vec::with_capacity(BATCH * n);
        let mut y_d = Vec::with_capacity(BATCH * (n + 1));
        let mut buf = vec![0.0; n + 1];
        for k in 0..BATCH {
            let tk = k as f64 * TS;
            reference(tk, &mut buf);
            t.push(cst(tk));
            for i in 0..n {
                // A tracking error that changes sign, so every branch is taken.
                let err = 0.05 * (13.0 * tk + i as f64).sin();
                x.push(cst(buf[i] + err));
            }
            y_d.extend(buf.iter().map(|&v| cst::<T>(v)));
        }
        // The off-line table of Remark 2 (i), filled with the library's own helper.
        let mut phi_d = vec![T::zero(); BATCH * p];
        let mut scratch = vec![T::zero(); n + 1];
        fill_phi_table(
            ctrl,
            &mut phi_d,
            T::zero(),
            cst(TS),
            &mut scratch,
            |tk, out| {
                reference(dcarc::scalar::to_f64(tk), &mut buf);
                for (o, &v) in out.iter_mut().zip(&buf) {
                    *o = cst(v);
                }
            },
        );
        Self {
            n,
            p,
            t,
            x,
            y_d,
            phi_d,
        }
    }

    pub(crate) fn input<'a>(
        &'a self,
        k: usize,
        table: Option<&PhiTable<'a, T>>,
    ) -> StepInput<'a, T> {
        let n = self.n;
        StepInput {
            t: self.t[k],
            x: &self.x[k * n..(k + 1) * n],
            y_d: &self.y_d[k * (n + 1)..(k + 1) * (n + 1)],
            phi_d: table.and_then(|tb| tb.row(k)),
        }
    }

    pub(crate) fn table(&self) -> PhiTable<'_, T> {
        PhiTable::new(&self.phi_d, self.p).expect("table shape")
    }
}

pub(crate) fn vector<T: Real, P: Dim>(p: P, v: &[f64]) -> OVector<T, P>
where
    DefaultAllocator: Allocator<P>,
{
    OVector::from_iterator_generic(p, U1, v.iter().map(|&x| cst::<T>(x)))
}

/// First-order ARC (`Measured`) or DCARC (`Desired`), Γ on or off (DRC).
pub(crate) fn first<T: Real, P: Dim>(
    source: RegressorSource,
    adapt: bool,
    delta_phi: DeltaPhi<T>,
    p: P,
) -> Controller<T, Trig, U1, P, U0>
where
    DefaultAllocator: LawDims<U1, P, U0>,
{
    let spec = FirstOrderSpec {
        source,
        theta_box: ParamBox::new(vector(p, &FO_MIN), vector(p, &FO_MAX)).unwrap(),
        gamma: AdaptationRate::new(vector(p, if adapt { &FO_GAMMA } else { &[0.0; 4] })).unwrap(),
        gains: Gains::new(cst(FO_K), cst(FO_EPS)),
        delta_phi,
    };
    first_order(Trig, spec).unwrap().controller
}

/// Normal-form DCARC/ARC of order n (2 or 3) with an integrator compensator.
pub(crate) fn normal<T: Real, N: Dim, P: Dim, NC: Dim, NX: Dim>(
    source: RegressorSource,
    n: N,
    p: P,
    nc: NC,
    nx: NX,
) -> (Controller<T, Axis, N, P, NC>, OMatrix<T, NX, NX>)
where
    DefaultAllocator: LawDims<N, P, NC> + Allocator<NX, NX> + Allocator<NX>,
{
    let nv = n.value();
    let (l_bar, dphi): (&[f64], &[f64]) = if nv == 2 {
        (&[3.0], &[2.0, 2.0])
    } else {
        (&[3.0, 3.0], &[2.0, 0.0, 2.0])
    };
    let l_bar: Vec<T> = l_bar.iter().map(|&v| cst(v)).collect();
    let dphi: Vec<T> = dphi.iter().map(|&v| cst(v)).collect();
    let spec = NormalFormSpec {
        source,
        theta_box: ParamBox::new(vector(p, &NF_MIN), vector(p, &NF_MAX)).unwrap(),
        gamma: AdaptationRate::new(vector(p, &NF_GAMMA)).unwrap(),
        gains: Gains::new(cst(NF_K), cst(NF_EPS)),
        l_bar: &l_bar,
        compensator: Compensator {
            a: OMatrix::zeros_generic(nc, nc),
            b: OVector::from_element_generic(nc, U1, T::one()),
            c: OVector::from_element_generic(nc, U1, cst(NF_K_I)),
        },
        q_xi: None,
        k_q: None,
        delta_phi: &dphi,
    };
    let NormalFormDesign {
        controller: ctrl,
        report: _report,
        xi: xs,
    } = normal_form(Axis { n: nv }, spec, n, nx).unwrap();
    (ctrl, xs.p_xi)
}

/// A controller with its state, output buffer and trajectory, ready to step.
pub(crate) struct Rig<T: Real, M, N: Dim, P: Dim, NC: Dim>
where
    DefaultAllocator: LawDims<N, P, NC>,
{
    pub(crate) ctrl: Controller<T, M, N, P, NC>,
    pub(crate) state: ControllerState<T, P, NC>,
    pub(crate) theta0: OVector<T, P>,
    pub(crate) x_c0: OVector<T, NC>,
    pub(crate) out: StepOutput<T, N, P, NC>,
    pub(crate) inputs: Inputs<T>,
}

impl<T: Real, M: Model<T>, N: Dim, P: Dim, NC: Dim> Rig<T, M, N, P, NC>
where
    DefaultAllocator: LawDims<N, P, NC>,
{
    pub(crate) fn new(ctrl: Controller<T, M, N, P, NC>) -> Self {
        let inputs = Inputs::new(&ctrl);
        let n = ctrl.order();
        let theta0 = ctrl.theta_box().midpoint();
        let state = ctrl
            .initial_state(theta0.as_slice(), &inputs.x[..n], &inputs.y_d[..n])
            .unwrap();
        let x_c0 = state.x_c.clone();
        let out = ctrl.new_output();
        Self {
            ctrl,
            state,
            theta0,
            x_c0,
            out,
            inputs,
        }
    }

    /// One batch of steps from the initial state; returns Σu (kept alive).
    ///
    /// The harness is the bare batches' own: the state and the output
    /// buffer are locals of the batch (the bare formula's θ̂ is a local
    /// array), and the trajectory — a separate object — goes behind
    /// `black_box` every step, from which the step's slices are cut. (With
    /// the state inside the same struct as the black-boxed trajectory, the
    /// compiler must assume the state may change behind its back and reload
    /// it every step — an artefact the bare batches do not pay.)
    #[inline]
    pub(crate) fn batch(&mut self, use_table: bool) -> T {
        self.batch_mode::<false>(use_table)
    }

    /// [`Self::batch`] as a closed loop: the measurement of step k carries
    /// `0 · u_{k−1}` (a zero the compiler cannot see), so step k cannot
    /// start before step k − 1 has produced u — the latency a real-time loop
    /// pays, sensor to actuator. The bare batches get the same chain.
    #[inline]
    pub(crate) fn batch_chained(&mut self, use_table: bool) -> T {
        self.batch_mode::<true>(use_table)
    }

    #[inline(always)]
    pub(crate) fn batch_mode<const CHAIN: bool>(&mut self, use_table: bool) -> T {
        let mut state = self.state.clone();
        let mut out = self.out.clone();
        state.theta_hat.copy_from(&self.theta0);
        state.x_c.copy_from(&self.x_c0);
        let ts = cst::<T>(TS);
        let inputs = &self.inputs;
        let (n, p) = (inputs.n, inputs.p);
        let mut acc = T::zero();
        let zero = black_box(T::zero());
        let mut u = T::zero();
        let mut xb = [T::zero(); 3];
        for k in 0..BATCH {
            let inp = black_box(inputs);
            let x = &inp.x[k * n..(k + 1) * n];
            let x = if CHAIN {
                xb[..n].copy_from_slice(x);
                xb[0] += zero * u;
                &xb[..n]
            } else {
                x
            };
            let input = StepInput {
                t: inp.t[k],
                x,
                y_d: &inp.y_d[k * (n + 1)..(k + 1) * (n + 1)],
                phi_d: use_table.then(|| &inp.phi_d[k * p..(k + 1) * p]),
            };
            u = self.ctrl.step(&mut state, &input, ts, &mut out);
            acc += u;
        }
        assert_eq!(
            state.faults, 0,
            "a benchmarked step faulted: {:?}",
            out.status
        );
        self.state = state;
        self.out = out;
        acc
    }
}
