//! Zero allocation after construction.
//!
//! A counting `#[global_allocator]` (this test binary only) counts, per
//! thread, every `alloc`, `alloc_zeroed` and `realloc`. Then:
//! - every controller step — first-order ARC, DCARC (on-line φ_d, tabulated
//!   φ_d, the three δ_φ options), DRC, normal form n = 2 and n = 3 with an
//!   integrator compensator, saturated steps and faulted steps; `Const`
//!   dimensions (embedded) and `Dyn` dimensions (scenarios); f64 and f32 —
//!   allocates nothing once the controller, its state and its output buffer
//!   exist;
//! - the simulator's loops, through the public API only: `simulate` with a
//!   `NullObserver` performs the same number of allocations for N and 2N
//!   samples (sampled mode, with and without the φ_d table and with sensor
//!   noise) and for N and 2N integrator steps (continuous RK4 and
//!   Dormand–Prince), so nothing inside the per-sample / per-step loop
//!   allocates (the run's set-up allocates a fixed number of buffers; the
//!   φ_d table is one buffer whose *size* grows with N);
//! - `DormandPrince54::integrate_dense` (free stepping with interpolated
//!   output times, with an active projection) allocates nothing at all.

use dcarc::nalgebra::{
    allocator::Allocator, DefaultAllocator, Dim, Dyn, OMatrix, OVector, U0, U1, U2, U3, U4,
};
use dcarc::scalar::c as cst;
use dcarc::table::{fill_phi_table, PhiTable};
use dcarc::{
    design::{first_order, normal_form, FirstOrderSpec, NormalFormSpec},
    AdaptationRate, Compensator, Controller, DeltaPhi, Fault, Gains, LawDims, Model, ParamBox,
    Real, RegressorSource, Status, StepInput,
};
use dcarc_sim::sim::NullObserver;
use dcarc_sim::siso::{simulate, Scenario, Setup};

#[path = "support/toml_edit.rs"]
mod toml_edit;

use toml_edit::{del, edited, f, i, s, set, tbl, Edit};

// ---------------------------------------------------------------------------
// The counting allocator
// ---------------------------------------------------------------------------

#[path = "../../dcarc/tests/support/count_alloc.rs"]
mod count_alloc;
use count_alloc::count;

// ---------------------------------------------------------------------------
// Controllers
// ---------------------------------------------------------------------------

/// φ(x) = [1, sin 2x, cos x, tanh(x/0.05)], δ = 0.2, with a closed-form δ_φ.
#[derive(Debug, Clone, Copy)]
struct Trig;

impl<T: Real> Model<T> for Trig {
    fn num_params(&self) -> usize {
        4
    }
    fn regressor(&self, x: &[T], phi: &mut [T]) {
        let x = x[0];
        phi[0] = T::one();
        phi[1] = (cst::<T>(2.0) * x).sin();
        phi[2] = x.cos();
        phi[3] = (x / cst::<T>(0.05)).tanh();
    }
    fn delta_bound(&self, _t: T, _x: &[T]) -> T {
        cst(0.2)
    }
    fn delta_phi(&self, _x: &[T], _x_d: &[T]) -> Option<T> {
        // Σ sup|φ_i'| θ̄_i = 2·2 + 1·1 + 20·2.
        Some(cst(45.0))
    }
}

/// φ(x) = [1, x_n, sin x_1], δ = 0.2.
#[derive(Debug, Clone, Copy)]
struct Axis {
    n: usize,
}

impl<T: Real> Model<T> for Axis {
    fn num_params(&self) -> usize {
        3
    }
    fn regressor(&self, x: &[T], phi: &mut [T]) {
        phi[0] = T::one();
        phi[1] = x[self.n - 1];
        phi[2] = x[0].sin();
    }
    fn delta_bound(&self, _t: T, _x: &[T]) -> T {
        cst(0.2)
    }
}

fn vector<T: Real, P: Dim>(p: P, v: &[f64]) -> OVector<T, P>
where
    DefaultAllocator: Allocator<P>,
{
    OVector::from_iterator_generic(p, U1, v.iter().map(|&x| cst::<T>(x)))
}

/// The number of parameters and how the first-order controller (`n = 1`, no
/// compensator) is sized: kept as designed, or with all dimensions `Dyn`.
type FirstDims<T, N, P, NC> = (
    P,
    fn(Controller<T, Trig, U1, P, U0>) -> Controller<T, Trig, N, P, NC>,
);

fn first<T: Real, N: Dim, P: Dim, NC: Dim>(
    source: RegressorSource,
    adapt: bool,
    delta_phi: DeltaPhi<T>,
    dims: FirstDims<T, N, P, NC>,
) -> Controller<T, Trig, N, P, NC>
where
    DefaultAllocator: LawDims<N, P, NC>,
{
    let (p, sized) = dims;
    let gamma: &[f64] = if adapt { &[20.0; 4] } else { &[0.0; 4] };
    let spec = FirstOrderSpec {
        source,
        theta_box: ParamBox::new(
            vector(p, &[-1.0, 0.0, -1.0, -2.0]),
            vector(p, &[1.0, 2.0, 1.0, 0.0]),
        )
        .unwrap(),
        gamma: AdaptationRate::new(vector(p, gamma)).unwrap(),
        gains: Gains::new(cst(10.0), cst(0.01)),
        delta_phi,
    };
    sized(first_order(Trig, spec).unwrap().controller)
}

fn normal<T: Real, N: Dim, P: Dim, NC: Dim, NX: Dim>(
    source: RegressorSource,
    dims: (N, P, NC, NX),
) -> Controller<T, Axis, N, P, NC>
where
    DefaultAllocator: LawDims<N, P, NC> + Allocator<NX, NX> + Allocator<NX>,
{
    let (n, p, nc, nx) = dims;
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
        theta_box: ParamBox::new(vector(p, &[-1.0, -2.0, 0.0]), vector(p, &[1.0, 0.5, 2.0]))
            .unwrap(),
        gamma: AdaptationRate::new(vector(p, &[10.0; 3])).unwrap(),
        gains: Gains::new(cst(2.0), cst(0.05)),
        l_bar: &l_bar,
        compensator: Compensator {
            a: OMatrix::zeros_generic(nc, nc),
            b: OVector::from_element_generic(nc, U1, T::one()),
            c: OVector::from_element_generic(nc, U1, cst(1.0)),
        },
        q_xi: None,
        k_q: None,
        delta_phi: &dphi,
    };
    normal_form(Axis { n: nv }, spec, n, nx).unwrap().controller
}

const STEPS: usize = 2000;
const TS: f64 = 1e-3;

/// `y_d(t) = sin t + 0.3 sin(3t + 1)` and its derivatives into `out`.
fn reference(t: f64, out: &mut [f64]) {
    out.fill(0.0);
    for (a, w, ph) in [(1.0, 1.0f64, 0.0), (0.3, 3.0, 1.0)] {
        for (j, o) in out.iter_mut().enumerate() {
            *o +=
                a * w.powi(j as i32) * (w * t + ph + j as f64 * std::f64::consts::FRAC_PI_2).sin();
        }
    }
}

/// Steps `ctrl` for [`STEPS`] samples (φ_d on-line or from a table; every
/// 100th step with a NaN measurement, a NaN reference, a wrong-length input
/// or a NaN table row, each of which must fault) and asserts that no step
/// allocated. Everything is built before counting starts.
fn assert_steps_allocate_nothing<T: Real, M: Model<T>, N: Dim, P: Dim, NC: Dim>(
    what: &str,
    ctrl: &Controller<T, M, N, P, NC>,
    use_table: bool,
) where
    DefaultAllocator: LawDims<N, P, NC>,
{
    let n = ctrl.order();
    let p = ctrl.num_params();
    let mut x = vec![T::zero(); STEPS * n];
    let mut y_d = vec![T::zero(); STEPS * (n + 1)];
    let mut buf = vec![0.0; n + 1];
    for k in 0..STEPS {
        let t = k as f64 * TS;
        reference(t, &mut buf);
        for i in 0..n {
            x[k * n + i] = cst(buf[i] + 0.05 * (7.0 * t + i as f64).sin());
        }
        for j in 0..=n {
            y_d[k * (n + 1) + j] = cst(buf[j]);
        }
    }
    let mut data = vec![T::zero(); STEPS * p];
    let mut scratch = vec![T::zero(); n + 1];
    fill_phi_table(
        ctrl,
        &mut data,
        T::zero(),
        cst(TS),
        &mut scratch,
        |t, out| {
            reference(dcarc::scalar::to_f64(t), &mut buf);
            for (o, &v) in out.iter_mut().zip(&buf) {
                *o = cst(v);
            }
        },
    );
    let table = PhiTable::new(&data, p).unwrap();
    let nan_row = vec![cst::<T>(f64::NAN); p];
    let mut nan_x = vec![T::zero(); n];
    nan_x[0] = cst(f64::NAN);
    let mut nan_yd = y_d[..=n].to_vec();
    nan_yd[n] = cst(f64::NAN);
    let short_x = vec![T::zero(); n + 1];

    let theta0 = ctrl.theta_box().midpoint();
    let mut state = ctrl
        .initial_state(theta0.as_slice(), &x[..n], &y_d[..n])
        .unwrap();
    let mut out = ctrl.new_output();

    let ((ok, faults, saturated), allocs) = count(|| {
        let (mut ok, mut faults, mut saturated) = (0usize, 0usize, 0usize);
        for k in 0..STEPS {
            let mut input = StepInput {
                t: cst(k as f64 * TS),
                x: &x[k * n..(k + 1) * n],
                y_d: &y_d[k * (n + 1)..(k + 1) * (n + 1)],
                phi_d: if use_table { table.row(k) } else { None },
            };
            let expected_fault = match k % 100 {
                13 => {
                    input.x = &nan_x;
                    Some(Fault::NonFiniteMeasurement)
                }
                37 => {
                    input.y_d = &nan_yd;
                    Some(Fault::NonFiniteReference)
                }
                61 => {
                    input.x = &short_x;
                    Some(Fault::BadInputLength)
                }
                89 if use_table => {
                    input.phi_d = Some(&nan_row);
                    Some(Fault::NonFiniteRegressor)
                }
                _ => None,
            };
            ctrl.step(&mut state, &input, cst(TS), &mut out);
            match (expected_fault, out.status) {
                (Some(f), Status::Fault(g)) => {
                    assert_eq!(f, g, "{what}: step {k}");
                    faults += 1;
                }
                (None, Status::Ok) => ok += 1,
                (None, Status::Saturated) => saturated += 1,
                (e, s) => panic!("{what}: step {k}: expected {e:?}, got {s:?}"),
            }
            // The continuous-time path: evaluate without advancing.
            ctrl.evaluate(&state, &input, &mut out);
        }
        (ok, faults, saturated)
    });
    assert_eq!(allocs, 0, "{what}: {allocs} allocations in {STEPS} steps");
    assert!(
        faults >= 3 * STEPS / 100,
        "{what}: faulted steps were exercised"
    );
    assert!(ok + saturated > STEPS / 2, "{what}: most steps are valid");
    assert_eq!(state.faults as usize, faults, "{what}: fault counter");
    assert!(
        ctrl.theta_box().contains(state.theta_hat.as_slice()),
        "{what}: P1"
    );
}

/// All first-order variants for one scalar type and one kind of dimensions.
fn first_order_variants<T: Real, N: Dim, P: Dim, NC: Dim>(label: &str, dims: FirstDims<T, N, P, NC>)
where
    DefaultAllocator: LawDims<N, P, NC>,
{
    use RegressorSource::{Desired, Measured};
    let constant = DeltaPhi::Constant(cst::<T>(45.0));
    type Case<'a, T, N, P, NC> = (&'a str, Controller<T, Trig, N, P, NC>, bool);
    let cases: [Case<'_, T, N, P, NC>; 7] = [
        ("arc", first(Measured, true, constant, dims), false),
        (
            "dcarc on-line, constant δ_φ",
            first(Desired, true, constant, dims),
            false,
        ),
        (
            "dcarc table, constant δ_φ",
            first(Desired, true, constant, dims),
            true,
        ),
        (
            "dcarc on-line, computed δ_φ",
            first(Desired, true, DeltaPhi::Computed, dims),
            false,
        ),
        (
            "dcarc table, model δ_φ",
            first(Desired, true, DeltaPhi::Model, dims),
            true,
        ),
        ("drc table", first(Desired, false, constant, dims), true),
        (
            "dcarc table, input limits",
            first(Desired, true, constant, dims)
                .with_input_limits(Some((cst(-0.5), cst(0.5))))
                .unwrap(),
            true,
        ),
    ];
    for (name, ctrl, table) in &cases {
        assert_steps_allocate_nothing(&format!("first order {label} {name}"), ctrl, *table);
    }
}

/// ARC and DCARC (on-line and tabulated) normal form for one order, scalar and dims.
fn normal_form_variants<T: Real, N: Dim, P: Dim, NC: Dim, NX: Dim>(
    label: &str,
    dims: (N, P, NC, NX),
) where
    DefaultAllocator: LawDims<N, P, NC> + Allocator<NX, NX> + Allocator<NX>,
{
    let arc = normal::<T, _, _, _, _>(RegressorSource::Measured, dims);
    assert_steps_allocate_nothing(&format!("{label} arc"), &arc, false);
    let dcarc = normal::<T, _, _, _, _>(RegressorSource::Desired, dims);
    assert_steps_allocate_nothing(&format!("{label} dcarc on-line"), &dcarc, false);
    assert_steps_allocate_nothing(&format!("{label} dcarc table"), &dcarc, true);
}

#[test]
fn first_order_steps_allocate_nothing_const_dims() {
    first_order_variants::<f64, _, _, _>("f64 const", (U4, core::convert::identity));
    first_order_variants::<f32, _, _, _>("f32 const", (U4, core::convert::identity));
}

#[test]
fn first_order_steps_allocate_nothing_dyn_dims() {
    first_order_variants::<f64, _, _, _>("f64 dyn", (Dyn(4), Controller::into_dyn));
    first_order_variants::<f32, _, _, _>("f32 dyn", (Dyn(4), Controller::into_dyn));
}

#[test]
fn normal_form_steps_allocate_nothing_const_dims() {
    normal_form_variants::<f64, _, _, _, _>("n2 f64 const", (U2, U3, U1, U2));
    normal_form_variants::<f32, _, _, _, _>("n2 f32 const", (U2, U3, U1, U2));
    normal_form_variants::<f64, _, _, _, _>("n3 f64 const", (U3, U3, U1, U3));
}

#[test]
fn normal_form_steps_allocate_nothing_dyn_dims() {
    normal_form_variants::<f64, _, _, _, _>("n2 f64 dyn", (Dyn(2), Dyn(3), Dyn(1), Dyn(2)));
    normal_form_variants::<f64, _, _, _, _>("n3 f64 dyn", (Dyn(3), Dyn(3), Dyn(1), Dyn(3)));
    normal_form_variants::<f32, _, _, _, _>("n3 f32 dyn", (Dyn(3), Dyn(3), Dyn(1), Dyn(3)));
}

// ---------------------------------------------------------------------------
// The simulator's loops, through the public API
// ---------------------------------------------------------------------------

/// The shared sampled first-order scenario (sensor noise, quantisation, a
/// random disturbance, input limits), run for 1 s at T_s = 0.1 ms with 2
/// sub-steps per sample and a two-term reference; the tests below vary it
/// by TOML edits (`support/toml_edit.rs`), so they do not depend on how the
/// simulator stores a scenario.
fn first_order_scenario(edits: &[Edit<'_>]) -> String {
    let mut all = vec![
        set(
            "reference.terms[1]",
            tbl(&[
                ("amplitude", f(0.3)),
                ("frequency_hz", f(0.7)),
                ("phase_rad", f(1.0)),
            ]),
        ),
        del("controller.phi_d"),
        set("simulation.sample_period", f(1e-4)),
        set("simulation.substeps", i(2)),
        set("simulation.t_end", f(1.0)),
        del("simulation.output_interval"),
    ];
    all.extend_from_slice(edits);
    edited(include_str!("fixtures/first_order_sampled.toml"), &all)
}

fn scenario(text: &str) -> Scenario {
    Scenario::from_toml_str(text).expect("test scenario parses")
}

/// Allocations made by one `simulate(&setup, &mut NullObserver)` call.
fn run_allocations(s: &Scenario) -> (u64, u64, u64) {
    let setup = Setup::new(s).expect("test scenario designs");
    // One warm-up run so that lazily initialised std machinery is excluded.
    simulate(&setup, &mut NullObserver).expect("runs");
    let (summary, allocs) = count(|| simulate(&setup, &mut NullObserver).expect("runs"));
    (allocs, summary.controller_evaluations, summary.rows)
}

/// Same allocation count for a run and for a run twice as long.
fn assert_independent_of_length(what: &str, short: &Scenario, long: &Scenario) {
    let (a1, k1, r1) = run_allocations(short);
    let (a2, k2, r2) = run_allocations(long);
    assert!(
        k2 as f64 >= 1.5 * k1 as f64,
        "{what}: the long run has about twice the steps ({k1} vs {k2})"
    );
    assert_eq!(
        a1, a2,
        "{what}: {a1} allocations for {k1} steps/{r1} rows but {a2} for {k2} steps/{r2} rows"
    );
}

#[test]
fn sampled_loop_allocations_do_not_grow_with_samples() {
    for (phi_d, output_interval) in [("online", 1e-3), ("table", 1e-3), ("online", 1e-4)] {
        let edits = [
            set("controller.phi_d", s(phi_d)),
            set("simulation.output_interval", f(output_interval)),
        ];
        let short = scenario(&first_order_scenario(&edits));
        let long = scenario(&first_order_scenario(
            &[&edits[..], &[set("simulation.t_end", f(2.0))]].concat(),
        ));
        assert_independent_of_length(
            &format!("sampled, phi_d {phi_d}, output every {output_interval} s"),
            &short,
            &long,
        );
    }
}

/// `example` switched to sampled mode (T_s = 1 ms) with the edits; the
/// continuous-mode integrator settings are refused in sampled mode.
fn sampled_example(example: &str, edits: &[Edit<'_>]) -> Scenario {
    let mut all = vec![
        set("simulation.mode", s("sampled")),
        set("simulation.sample_period", f(1e-3)),
        del("simulation.rtol"),
        del("simulation.atol"),
    ];
    all.extend_from_slice(edits);
    scenario(&edited(example, &all))
}

#[test]
fn sampled_normal_form_loop_allocations_do_not_grow_with_samples() {
    let example = include_str!("../../../examples/positioning_dcarc.toml");
    let edits = [
        set("simulation.t_end", f(1.0)),
        set("simulation.output_interval", f(1e-2)),
    ];
    let short = sampled_example(example, &edits);
    let long = sampled_example(
        example,
        &[&edits[..], &[set("simulation.t_end", f(2.0))]].concat(),
    );
    assert_independent_of_length("sampled normal form", &short, &long);
}

#[test]
fn continuous_loop_allocations_do_not_grow_with_integrator_steps() {
    // The sampled scenario in continuous mode, without the sensor models.
    let continuous = |edits: &[Edit<'_>]| {
        let mut all = vec![
            set("simulation.mode", s("continuous")),
            del("simulation.sample_period"),
            del("simulation.substeps"),
            del("sensor"),
            set("simulation.integrator", s("rk4")),
            set("simulation.step", f(2e-4)),
            set("simulation.output_interval", f(1e-2)),
        ];
        all.extend_from_slice(edits);
        scenario(&first_order_scenario(&all))
    };
    let short = continuous(&[]);
    // Same rows, twice the RK4 steps.
    let long = continuous(&[set("simulation.step", f(1e-4))]);
    assert_independent_of_length("continuous rk4, steps", &short, &long);
    // Twice the rows (and steps).
    let long = continuous(&[set("simulation.t_end", f(2.0))]);
    assert_independent_of_length("continuous rk4, rows", &short, &long);
    // Dormand–Prince: twice the simulated time.
    let dopri5 = || set("simulation.integrator", s("dopri5"));
    let short = continuous(&[dopri5()]);
    let long = continuous(&[dopri5(), set("simulation.t_end", f(2.0))]);
    assert_independent_of_length("continuous dopri5", &short, &long);
}

/// A harmonic oscillator with a clamp, for the integrator alone.
struct Oscillator;

impl dcarc_sim::integrate::OdeSystem for Oscillator {
    fn rhs(&mut self, _t: f64, x: &[f64], dx: &mut [f64]) {
        dx[0] = x[1];
        dx[1] = -4.0 * x[0];
    }

    fn post_step(&mut self, _t: f64, x: &mut [f64]) -> bool {
        // Active now and then (|x_0| reaches 1): exercises the k1 re-evaluation.
        let clamped = x[0].clamp(-0.9, 0.9);
        let changed = clamped != x[0];
        x[0] = clamped;
        changed
    }
}

#[test]
fn dense_output_integration_allocates_nothing() {
    use dcarc_sim::integrate::{DormandPrince54, DpOptions};
    let mut dp = DormandPrince54::new(
        2,
        DpOptions {
            rtol: 1e-8,
            atol: 1e-10,
            ..DpOptions::default()
        },
    )
    .expect("options");
    let out_times: Vec<f64> = (0..=2000).map(|k| k as f64 * 5e-3).collect();
    let mut x = [1.0, 0.0];
    let mut t = 0.0;
    let mut seen = 0usize;
    let mut last = f64::NEG_INFINITY;
    let (res, allocs) = count(|| {
        dp.integrate_dense(
            &mut Oscillator,
            &mut t,
            &mut x,
            10.0,
            &out_times,
            |tk, xk| {
                assert!(tk >= last && xk.iter().all(|v| v.is_finite()));
                last = tk;
                seen += 1;
            },
        )
    });
    res.expect("integrates");
    assert_eq!(allocs, 0, "integrate_dense: {allocs} allocations");
    assert_eq!(seen, out_times.len());
    assert!(dp.accepted() > 100, "a real run: {} steps", dp.accepted());
}

#[test]
fn backstepping_loops_allocations_do_not_grow() {
    // The §5 law (motor with input dynamics), continuous as shipped …
    let example = include_str!("../../../examples/motor_backstepping.toml");
    let edits = [
        set("simulation.t_end", f(1.0)),
        set("simulation.output_interval", f(1e-2)),
    ];
    let long_edits = [&edits[..], &[set("simulation.t_end", f(2.0))]].concat();
    let short = scenario(&edited(example, &edits));
    let long = scenario(&edited(example, &long_edits));
    assert_independent_of_length("backstepping, continuous dopri5", &short, &long);
    // … and sampled.
    let short = sampled_example(example, &edits);
    let long = sampled_example(example, &long_edits);
    assert_independent_of_length("backstepping, sampled", &short, &long);
}
