//! The linear algebra of the manipulators: the hand-written kernels against nalgebra's, side
//! by side in one run (`cargo bench -p dcarc-rbd --features urdf --bench linalg`; BENCHMARKS
//! §6, "Linear algebra").
//!
//! `M(q)` is the CRBA matrix of the shipped URDFs — `robots/planar2.urdf` (n = 2, friction)
//! and `robots/puma560.urdf` (n = 6, friction and the rotor inertias of its header), the
//! simulator's models — along a 1 kHz sum-of-sines trajectory of [`BATCH`] states. Each
//! candidate does one call per state; the `paired/linalg/...` lines interleave the candidates
//! (`common::paired`, 301 rounds) and give the ratios to quote, the criterion groups
//! `linalg/...` the detailed figures. Before the timings, the bench prints every candidate's
//! allocations per call (a counting global allocator) and its largest difference from the
//! first candidate.
//!
//! Groups, per robot:
//! - `fd/N{8,n}`: forward dynamics `q̈ = M⁻¹(τ − h)` on `DChain` (`N = 8`, the simulator's
//!   capacity) and on `Chain<f64, n>` (a firmware's): CRBA ([`Chain::mass_matrix`]) and the
//!   bias `h` ([`Chain::inverse_dynamics`] at `q̈ = 0`), then the factorisation and solve by
//!   `hand` (the kernel `Chain::forward_dynamics` had before nalgebra, on the stack),
//!   `nalgebra` (the shipped [`linalg::cholesky_solve`]: `Cholesky` of an `n × n` `SMatrix`,
//!   the size chosen by a `match` on `n`), `nalgebra_padded` (`Cholesky` of the `N × N`
//!   `SMatrix` with `M` in its leading block and the identity below); and `crate`,
//!   [`Chain::forward_dynamics`] as it is.
//! - `chol`: the factorisation and solve alone on precomputed `M`, `τ − h`: the same three
//!   kernels, the simulator's hand-written `cholesky_solve` (`sim_hand`: column-major, in
//!   place, as in `dcarc-sim`'s `arm/model.rs` before nalgebra) and `nalgebra_dmatrix`
//!   (`DMatrix`, heap).
//! - `eig`: `(λ_min, λ_max)` of `M`: `jacobi` (the simulator's cyclic Jacobi
//!   `eigen_range_in_place` before nalgebra, on a scratch copy), `nalgebra` (the shipped
//!   [`linalg::eigen_range`]: `SymmetricEigen::try_new` of an `n × n` `SMatrix` with a bound
//!   on its sweeps; it also forms the eigenvectors), `nalgebra_unbounded`
//!   (`SMatrix::symmetric_eigenvalues`, no bound), `nalgebra_dmatrix`
//!   (`DMatrix::symmetric_eigenvalues`, the simulator's set-up `eigen_range`).

// `!(x > 0)` refuses NaN as well (as in the crate).
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use dcarc_rbd::urdf::{Robot, UrdfOptions};
use dcarc_rbd::{linalg, Chain, DChain, ParamName};
use nalgebra::{Cholesky, DMatrix, SMatrix, SVector};
use std::alloc::{GlobalAlloc, Layout, System};
use std::hint::black_box;
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Duration;

#[path = "../../dcarc/benches/common/mod.rs"]
mod common;

/// States (calls) per timed batch.
const BATCH: usize = 256;
/// Rotor inertias `I_a = J_m G²` of the PUMA 560 (URDF header's drive table).
const PUMA_ROTOR: [f64; 6] = [0.784030, 2.32481, 0.576873, 0.190791, 0.170706, 0.194065];

// ---------------------------------------------------------------------------
// Allocation counting
// ---------------------------------------------------------------------------

struct Counting;

static ALLOCS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations per call of `f` (one call per state of a batch).
fn allocs_per_call(f: &mut dyn FnMut() -> f64) -> f64 {
    black_box(f());
    let before = ALLOCS.load(Ordering::Relaxed);
    black_box(f());
    (ALLOCS.load(Ordering::Relaxed) - before) as f64 / BATCH as f64
}

// ---------------------------------------------------------------------------
// The arms and the states
// ---------------------------------------------------------------------------

/// The shipped URDF `name` as the simulator loads it (`DChain`), with its nominal θ.
fn load(name: &str) -> (DChain, Vec<f64>) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../robots")
        .join(format!("{name}.urdf"));
    let rotor = name == "puma560";
    let opts = UrdfOptions {
        friction: true,
        rotor_inertia: rotor,
        ..UrdfOptions::default()
    };
    let robot = Robot::from_urdf_file(&path, &opts).unwrap_or_else(|e| panic!("{name}: {e}"));
    let mut theta = robot.theta.clone();
    if rotor {
        for (i, &ia) in PUMA_ROTOR.iter().enumerate() {
            let j = robot
                .chain
                .param_index(&ParamName::RotorInertia { joint: i })
                .unwrap();
            theta[j] = ia;
        }
    }
    (robot.chain, theta)
}

/// `src` rebuilt with capacity `N` (same joints, columns and θ layout).
fn rebuild<const N: usize>(src: &DChain) -> Chain<f64, N> {
    let mut chain = Chain::<f64, N>::new()
        .with_gravity(src.gravity_vector())
        .unwrap();
    for i in 0..src.joints() {
        let j = src.joint(i).unwrap();
        chain = chain.with_joint(*j).unwrap();
    }
    for i in 0..src.joints() {
        if let Some(v_c) = src.coulomb_velocity(i) {
            chain = chain.with_viscous(i).unwrap().with_coulomb(i, v_c).unwrap();
        }
        if src
            .param_index(&ParamName::RotorInertia { joint: i })
            .is_some()
        {
            chain = chain.with_rotor_inertia(i).unwrap();
        }
    }
    assert_eq!(chain.num_params(), src.num_params());
    chain
}

/// [`BATCH`] states `(q, q̇, τ)` along a sum-of-sines trajectory, `n` entries each.
struct States {
    n: usize,
    q: Vec<f64>,
    v: Vec<f64>,
    tau: Vec<f64>,
}

impl States {
    fn new(n: usize) -> Self {
        let (mut q, mut v, mut tau) = (vec![0.0; n * BATCH], vec![0.0; n * BATCH], vec![]);
        for k in 0..BATCH {
            let t = k as f64 * 1e-3;
            for i in 0..n {
                let (w1, a1, ph) = (
                    1.3 + 0.4 * i as f64,
                    0.6 / (1.0 + 0.3 * i as f64),
                    0.5 * i as f64,
                );
                q[n * k + i] = 0.4 + a1 * (w1 * t + ph).sin();
                v[n * k + i] = a1 * w1 * (w1 * t + ph).cos();
                tau.push(3.0 * (2.1 * t + i as f64).sin());
            }
        }
        Self { n, q, v, tau }
    }

    fn at(&self, k: usize) -> std::ops::Range<usize> {
        self.n * k..self.n * (k + 1)
    }
}

// ---------------------------------------------------------------------------
// The kernels
// ---------------------------------------------------------------------------

/// The factorisation and solve `Chain::forward_dynamics` had before nalgebra (its arrays
/// `mm[col][row]`, `l[col][row]` as the column-major `m`, `l` here, the same arithmetic):
/// `x = M⁻¹ r`; `false` at a pivot that is not positive and finite.
fn hand<const N: usize>(m: &[f64], r: &[f64], x: &mut [f64], n: usize) -> bool {
    let mut l = [[0.0; N]; N];
    for j in 0..n {
        let mut d = m[j + n * j];
        for k in 0..j {
            d -= l[k][j] * l[k][j];
        }
        if !(d > 0.0) || !d.is_finite() {
            return false;
        }
        let d = d.sqrt();
        l[j][j] = d;
        for i in j + 1..n {
            let mut s = m[i + n * j];
            for k in 0..j {
                s -= l[k][i] * l[k][j];
            }
            l[j][i] = s / d;
        }
    }
    let mut y = [0.0; N];
    for i in 0..n {
        let mut s = r[i];
        for k in 0..i {
            s -= l[k][i] * y[k];
        }
        y[i] = s / l[i][i];
    }
    for i in (0..n).rev() {
        let mut s = y[i];
        for k in i + 1..n {
            s -= l[i][k] * x[k];
        }
        x[i] = s / l[i][i];
    }
    true
}

/// The simulator's `cholesky_solve` before nalgebra: `b ← M⁻¹ b`, `m` overwritten by `L`.
fn sim_cholesky_solve(m: &mut [f64], b: &mut [f64], n: usize) -> bool {
    for j in 0..n {
        let mut d = m[j + n * j];
        for k in 0..j {
            d -= m[j + n * k] * m[j + n * k];
        }
        if d.is_nan() || d <= 0.0 || !d.is_finite() {
            return false;
        }
        let d = d.sqrt();
        m[j + n * j] = d;
        for i in j + 1..n {
            let mut s = m[i + n * j];
            for k in 0..j {
                s -= m[i + n * k] * m[j + n * k];
            }
            m[i + n * j] = s / d;
        }
    }
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= m[i + n * k] * b[k];
        }
        b[i] = s / m[i + n * i];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s -= m[k + n * i] * b[k];
        }
        b[i] = s / m[i + n * i];
    }
    true
}

/// Whether every diagonal entry of nalgebra's unchecked factor is positive and finite (the
/// square root of a pivot that is not is NaN, 0 or ∞).
fn pivots_ok<const K: usize>(l: &SMatrix<f64, K, K>, n: usize) -> bool {
    (0..n).all(|j| l[(j, j)] > 0.0 && l[(j, j)].is_finite())
}

/// nalgebra's `Cholesky` of the `N × N` matrix with `M` in its leading `n × n` block and the
/// identity in the rest: `x = M⁻¹ r`.
fn nalgebra_padded<const N: usize>(m: &[f64], r: &[f64], x: &mut [f64], n: usize) -> bool {
    let mut a = SMatrix::<f64, N, N>::identity();
    for j in 0..n {
        for i in 0..n {
            a[(i, j)] = m[i + n * j];
        }
    }
    let chol = Cholesky::new_unchecked(a);
    if !pivots_ok(chol.l_dirty(), n) {
        return false;
    }
    let mut b = SVector::<f64, N>::zeros();
    b.as_mut_slice()[..n].copy_from_slice(r);
    chol.solve_mut(&mut b);
    x.copy_from_slice(&b.as_slice()[..n]);
    true
}

/// The shipped kernel, [`linalg::cholesky_solve`]: nalgebra's `Cholesky` of an `n × n`
/// `SMatrix` (the size by a `match` on `n`).
fn nalgebra<const N: usize>(m: &[f64], r: &[f64], x: &mut [f64], n: usize) -> bool {
    x.copy_from_slice(r);
    linalg::cholesky_solve::<f64, N>(m, x, n).is_ok()
}

/// nalgebra's `Cholesky` of a `DMatrix` (heap).
fn nalgebra_dmatrix(m: &[f64], r: &[f64], x: &mut [f64], n: usize) -> bool {
    match DMatrix::from_column_slice(n, n, m).cholesky() {
        Some(c) => {
            x.copy_from_slice(c.solve(&nalgebra::DVector::from_column_slice(r)).as_slice());
            true
        }
        None => false,
    }
}

/// The simulator's cyclic Jacobi `eigen_range_in_place` before nalgebra (`a` destroyed).
fn jacobi(a: &mut [f64], n: usize) -> (f64, f64) {
    let frob: f64 = a[..n * n].iter().map(|v| v * v).sum::<f64>().sqrt();
    if !frob.is_finite() {
        return (f64::NAN, f64::NAN);
    }
    for _ in 0..60 {
        let off: f64 = (0..n)
            .flat_map(|j| (0..n).filter(move |&i| i != j).map(move |i| (i, j)))
            .map(|(i, j)| a[i + n * j] * a[i + n * j])
            .sum::<f64>()
            .sqrt();
        if off <= 1e-15 * frob {
            break;
        }
        for p in 0..n {
            for q in p + 1..n {
                let apq = a[p + n * q];
                if apq == 0.0 {
                    continue;
                }
                let (app, aqq) = (a[p + n * p], a[q + n * q]);
                let theta = (aqq - app) / (2.0 * apq);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..n {
                    let (akp, akq) = (a[k + n * p], a[k + n * q]);
                    a[k + n * p] = c * akp - s * akq;
                    a[k + n * q] = s * akp + c * akq;
                }
                for k in 0..n {
                    let (apk, aqk) = (a[p + n * k], a[q + n * k]);
                    a[p + n * k] = c * apk - s * aqk;
                    a[q + n * k] = s * apk + c * aqk;
                }
            }
        }
    }
    (0..n)
        .map(|i| a[i + n * i])
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        })
}

/// `$body` with the constant `$k` = the run-time `n` in `1..=8` (as in `linalg`).
macro_rules! with_size {
    ($n:expr, $k:ident => $body:expr) => {
        match $n {
            1 => {
                const $k: usize = 1;
                $body
            }
            2 => {
                const $k: usize = 2;
                $body
            }
            3 => {
                const $k: usize = 3;
                $body
            }
            4 => {
                const $k: usize = 4;
                $body
            }
            5 => {
                const $k: usize = 5;
                $body
            }
            6 => {
                const $k: usize = 6;
                $body
            }
            7 => {
                const $k: usize = 7;
                $body
            }
            8 => {
                const $k: usize = 8;
                $body
            }
            n => panic!("{n} joints: the bench sizes go to 8"),
        }
    };
}

/// `SMatrix::symmetric_eigenvalues` (no bound on its sweeps).
fn eig_unbounded(m: &[f64], n: usize) -> (f64, f64) {
    with_size!(n, K => {
        let e = SMatrix::<f64, K, K>::from_column_slice(&m[..K * K]).symmetric_eigenvalues();
        (e.min(), e.max())
    })
}

/// `DMatrix::symmetric_eigenvalues` (heap; the simulator's set-up `eigen_range`).
fn eig_dmatrix(m: &[f64], n: usize) -> (f64, f64) {
    let e = DMatrix::from_column_slice(n, n, m).symmetric_eigenvalues();
    (e.min(), e.max())
}

// ---------------------------------------------------------------------------
// The groups
// ---------------------------------------------------------------------------

/// A named candidate: one batch, returning a checksum.
type Cand<'a> = (&'a str, Box<dyn FnMut() -> f64 + 'a>);

/// Prints allocations per call and the largest difference of each candidate's outputs (after
/// a batch) from the first's, relative to the first's largest entry; then the paired
/// timings; then criterion.
fn run_group(c: &mut Criterion, label: &str, cands: &mut [Cand], outs: &[&dyn Fn() -> Vec<f64>]) {
    let mut first: Option<Vec<f64>> = None;
    for (i, (name, f)) in cands.iter_mut().enumerate() {
        let allocs = allocs_per_call(f.as_mut());
        let out = outs[i]();
        let diff = match &first {
            None => 0.0,
            Some(r) => {
                let scale = r.iter().fold(0.0, |s: f64, a| s.max(a.abs()));
                r.iter()
                    .zip(&out)
                    .fold(0.0, |d: f64, (a, b)| d.max((a - b).abs()))
                    / scale
            }
        };
        if first.is_none() {
            first = Some(out);
        }
        println!("{label}/{name:<18} allocations per call {allocs:5.2}   max |difference| from the first / its max |entry| {diff:.2e}");
    }
    {
        let mut refs: Vec<(&str, &mut dyn FnMut() -> f64)> = cands
            .iter_mut()
            .map(|(n, f)| (*n, f.as_mut() as &mut dyn FnMut() -> f64))
            .collect();
        common::paired(label, BATCH, &mut refs);
    }
    let mut g = c.benchmark_group(label);
    g.throughput(Throughput::Elements(BATCH as u64));
    for (name, f) in cands.iter_mut() {
        g.bench_function(*name, |b| b.iter(|| black_box(f())));
    }
    g.finish();
}

/// `fd/N{N}`: CRBA + bias + each kernel, and `Chain::forward_dynamics`.
fn fd_group<const N: usize>(c: &mut Criterion, name: &str, chain: &Chain<f64, N>, theta: &[f64]) {
    use std::cell::RefCell;
    let n = chain.joints();
    let st = States::new(n);
    let zeros = vec![0.0; n];
    type Kernel = fn(&[f64], &[f64], &mut [f64], usize) -> bool;
    let kernels: [(&str, Kernel); 3] = [
        ("hand", hand::<N>),
        ("nalgebra", nalgebra::<N>),
        ("nalgebra_padded", nalgebra_padded::<N>),
    ];
    let outs: Vec<RefCell<Vec<f64>>> = (0..4).map(|_| RefCell::new(vec![0.0; n * BATCH])).collect();
    let mut cands: Vec<Cand> = Vec::new();
    for (i, (kname, kernel)) in kernels.into_iter().enumerate() {
        let (st, zeros, out) = (&st, &zeros, &outs[i]);
        let (mut m, mut h, mut r) = (vec![0.0; n * n], vec![0.0; n], vec![0.0; n]);
        cands.push((
            kname,
            Box::new(move || {
                let mut out = out.borrow_mut();
                for k in 0..BATCH {
                    let s = st.at(k);
                    chain.mass_matrix(theta, &st.q[s.clone()], &mut m).unwrap();
                    chain
                        .inverse_dynamics(theta, &st.q[s.clone()], &st.v[s.clone()], zeros, &mut h)
                        .unwrap();
                    for i in 0..n {
                        r[i] = st.tau[s.start + i] - h[i];
                    }
                    assert!(kernel(&m, &r, &mut out[s], n));
                }
                out[0]
            }),
        ));
    }
    {
        let (st, out) = (&st, &outs[3]);
        cands.push((
            "crate",
            Box::new(move || {
                let mut out = out.borrow_mut();
                for k in 0..BATCH {
                    let s = st.at(k);
                    chain
                        .forward_dynamics(
                            theta,
                            &st.q[s.clone()],
                            &st.v[s.clone()],
                            &st.tau[s.clone()],
                            &mut out[s],
                        )
                        .unwrap();
                }
                out[0]
            }),
        ));
    }
    let getters: Vec<Box<dyn Fn() -> Vec<f64>>> = outs
        .iter()
        .map(|o| Box::new(move || o.borrow().clone()) as Box<dyn Fn() -> Vec<f64>>)
        .collect();
    let refs: Vec<&dyn Fn() -> Vec<f64>> = getters.iter().map(|g| g.as_ref()).collect();
    run_group(c, &format!("linalg/{name}/fd/N{N}"), &mut cands, &refs);
}

/// The precomputed `M(q_k)` and `τ_k − h_k` of the states.
fn matrices(chain: &DChain, theta: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let n = chain.joints();
    let st = States::new(n);
    let (mut ms, mut rs) = (vec![0.0; n * n * BATCH], vec![0.0; n * BATCH]);
    let zeros = vec![0.0; n];
    let mut h = vec![0.0; n];
    for k in 0..BATCH {
        let s = st.at(k);
        chain
            .mass_matrix(theta, &st.q[s.clone()], &mut ms[n * n * k..n * n * (k + 1)])
            .unwrap();
        chain
            .inverse_dynamics(theta, &st.q[s.clone()], &st.v[s.clone()], &zeros, &mut h)
            .unwrap();
        for i in 0..n {
            rs[n * k + i] = st.tau[s.start + i] - h[i];
        }
    }
    (ms, rs)
}

/// `chol`: the kernels alone.
fn chol_group(c: &mut Criterion, name: &str, chain: &DChain, theta: &[f64]) {
    use std::cell::RefCell;
    let n = chain.joints();
    let (ms, rs) = matrices(chain, theta);
    type Kernel = fn(&[f64], &[f64], &mut [f64], usize) -> bool;
    fn sim(m: &[f64], r: &[f64], x: &mut [f64], n: usize) -> bool {
        let mut a = [0.0; 64];
        a[..n * n].copy_from_slice(m);
        x.copy_from_slice(r);
        sim_cholesky_solve(&mut a[..n * n], x, n)
    }
    let kernels: [(&str, Kernel); 5] = [
        ("hand", hand::<8>),
        ("sim_hand", sim),
        ("nalgebra", nalgebra::<8>),
        ("nalgebra_padded", nalgebra_padded::<8>),
        ("nalgebra_dmatrix", nalgebra_dmatrix),
    ];
    let outs: Vec<RefCell<Vec<f64>>> = (0..5).map(|_| RefCell::new(vec![0.0; n * BATCH])).collect();
    let mut cands: Vec<Cand> = Vec::new();
    for (i, (kname, kernel)) in kernels.into_iter().enumerate() {
        let (ms, rs, out) = (&ms, &rs, &outs[i]);
        cands.push((
            kname,
            Box::new(move || {
                let mut out = out.borrow_mut();
                for k in 0..BATCH {
                    let (m, r) = (&ms[n * n * k..n * n * (k + 1)], &rs[n * k..n * (k + 1)]);
                    assert!(kernel(m, r, &mut out[n * k..n * (k + 1)], n));
                }
                out[0]
            }),
        ));
    }
    let getters: Vec<Box<dyn Fn() -> Vec<f64>>> = outs
        .iter()
        .map(|o| Box::new(move || o.borrow().clone()) as Box<dyn Fn() -> Vec<f64>>)
        .collect();
    let refs: Vec<&dyn Fn() -> Vec<f64>> = getters.iter().map(|g| g.as_ref()).collect();
    run_group(c, &format!("linalg/{name}/chol"), &mut cands, &refs);
}

/// `eig`: `(λ_min, λ_max)` of `M`.
fn eig_group(c: &mut Criterion, name: &str, chain: &DChain, theta: &[f64]) {
    use std::cell::RefCell;
    let n = chain.joints();
    let (ms, _) = matrices(chain, theta);
    type Kernel = fn(&[f64], usize) -> (f64, f64);
    fn jacobi_copy(m: &[f64], n: usize) -> (f64, f64) {
        let mut a = [0.0; 64];
        a[..n * n].copy_from_slice(m);
        jacobi(&mut a[..n * n], n)
    }
    let kernels: [(&str, Kernel); 4] = [
        ("jacobi", jacobi_copy),
        ("nalgebra", linalg::eigen_range::<f64>),
        ("nalgebra_unbounded", eig_unbounded),
        ("nalgebra_dmatrix", eig_dmatrix),
    ];
    let outs: Vec<RefCell<Vec<f64>>> = (0..4).map(|_| RefCell::new(vec![0.0; 2 * BATCH])).collect();
    let mut cands: Vec<Cand> = Vec::new();
    for (i, (kname, kernel)) in kernels.into_iter().enumerate() {
        let (ms, out) = (&ms, &outs[i]);
        cands.push((
            kname,
            Box::new(move || {
                let mut out = out.borrow_mut();
                for k in 0..BATCH {
                    let (lo, hi) = kernel(&ms[n * n * k..n * n * (k + 1)], n);
                    out[2 * k] = lo;
                    out[2 * k + 1] = hi;
                }
                out[1]
            }),
        ));
    }
    let getters: Vec<Box<dyn Fn() -> Vec<f64>>> = outs
        .iter()
        .map(|o| Box::new(move || o.borrow().clone()) as Box<dyn Fn() -> Vec<f64>>)
        .collect();
    let refs: Vec<&dyn Fn() -> Vec<f64>> = getters.iter().map(|g| g.as_ref()).collect();
    run_group(c, &format!("linalg/{name}/eig"), &mut cands, &refs);
}

fn linalg(c: &mut Criterion) {
    let (planar2, th2) = load("planar2");
    let (puma, th6) = load("puma560");
    fd_group(c, "planar2", &planar2, &th2);
    fd_group(c, "planar2", &rebuild::<2>(&planar2), &th2);
    fd_group(c, "puma560", &puma, &th6);
    fd_group(c, "puma560", &rebuild::<6>(&puma), &th6);
    chol_group(c, "planar2", &planar2, &th2);
    chol_group(c, "puma560", &puma, &th6);
    eig_group(c, "planar2", &planar2, &th2);
    eig_group(c, "puma560", &puma, &th6);
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(1));
    targets = linalg
}
criterion_main!(benches);
