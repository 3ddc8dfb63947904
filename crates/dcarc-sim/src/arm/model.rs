//! The arm the simulator integrates and the laws use: a linear-in-parameters
//! model (R2) with the extra operations the loops and the design need.
//!
//! | code name | symbol | meaning |
//! |-----------|--------|---------|
//! | `regressor(q, v, w, a, y)` | `Y(q, v, w, a)` | the regressor of (R2), column-major n × p |
//! | `mass_matrix` | `M(q)` | joint-space inertia |
//! | `bias` | `C(q, q̇)q̇ + G(q) + F(q̇)` | `Y(q, q̇, q̇, 0)θ` |
//! | `forward_dynamics` | `q̈ = M⁻¹(τ − d − bias)` | the plant (R1), by a Cholesky solve |
//!
//! Two kinds of model: a URDF chain (`dcarc_rbd`, with its recursive
//! algorithms) and the inline single axis [`LinearAxis`] (the linear-motor
//! case). Both implement [`dcarc::arm::ArmModel`]; [`ArmDynamics`] adds what
//! the simulator needs, with defaults computed from the regressor alone
//! (`M(q) e_j = Y(q, 0, 0, e_j)θ − Y(q, 0, 0, 0)θ`), so that the plant's
//! dynamics and the laws' model are the same function.

use dcarc::arm::ArmModel;
use dcarc::nalgebra::{DMatrix, DVector};
use dcarc_rbd::linalg;

/// The kind of a joint: what its encoder counts per (revolution or metre).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum JointType {
    /// Rotates about its axis; q in rad.
    Revolute,
    /// Slides along its axis; q in m.
    Prismatic,
}

/// What the simulator needs of an arm model beyond the regressor (R2).
/// Every method writes into caller-provided buffers and uses only the
/// scratch `ws` (no allocation).
pub trait ArmDynamics: ArmModel<f64> + Send + Sync + std::fmt::Debug {
    /// The parameter names, `p` of them (`link2.m`, `joint1.f_c`, …).
    fn param_names(&self) -> Vec<String>;
    /// The joint names, root to tip.
    fn joint_names(&self) -> Vec<String>;
    /// The joint kinds, root to tip.
    fn joint_types(&self) -> Vec<JointType>;
    /// Physical consistency of θ (mass > 0, rotational inertia about the
    /// centre of mass positive definite, triangle inequality): `Err` names
    /// the first link and rule that fail.
    fn consistency(&self, theta: &[f64]) -> Result<(), String>;

    /// The rigid bodies whose 10 parameters are checked together (name,
    /// parameter range); empty: the whole θ is one group.
    fn bodies(&self) -> Vec<(String, std::ops::Range<usize>)> {
        Vec::new()
    }

    /// Every failing body of θ with its rule, `(body, rule)`, the body named
    /// as in [`ArmDynamics::bodies`]; empty: θ is consistent.
    fn violations(&self, theta: &[f64]) -> Vec<(String, String)> {
        match self.consistency(theta) {
            Ok(()) => Vec::new(),
            Err(why) => vec![("the arm".into(), why)],
        }
    }

    /// `M(q)` into `m` (column-major n × n).
    fn mass_matrix(&self, theta: &[f64], q: &[f64], m: &mut [f64], ws: &mut Workspace) {
        let n = self.joints();
        ws.zero.fill(0.0);
        self.regressor(q, &ws.zero, &ws.zero, &ws.zero, &mut ws.y);
        let g = &mut ws.g;
        mul(&ws.y, theta, n, g);
        for j in 0..n {
            ws.unit.fill(0.0);
            ws.unit[j] = 1.0;
            self.regressor(q, &ws.zero, &ws.zero, &ws.unit, &mut ws.y);
            mul(&ws.y, theta, n, &mut ws.col);
            for i in 0..n {
                m[i + n * j] = ws.col[i] - g[i];
            }
        }
        // Symmetrise the rounding.
        for i in 0..n {
            for j in 0..i {
                let v = 0.5 * (m[i + n * j] + m[j + n * i]);
                m[i + n * j] = v;
                m[j + n * i] = v;
            }
        }
    }

    /// `Y(q, v, w, a)θ` into `out`.
    #[allow(clippy::too_many_arguments)]
    fn apply(
        &self,
        theta: &[f64],
        q: &[f64],
        v: &[f64],
        w: &[f64],
        a: &[f64],
        out: &mut [f64],
        ws: &mut Workspace,
    ) {
        self.regressor(q, v, w, a, &mut ws.y);
        mul(&ws.y, theta, self.joints(), out);
    }

    /// `q̈ = M(q)⁻¹ (τ − d − C(q, q̇)q̇ − G(q) − F(q̇))` of (R1).
    fn forward_dynamics(
        &self,
        theta: &[f64],
        q: &[f64],
        dq: &[f64],
        tau_minus_d: &[f64],
        ddq: &mut [f64],
        ws: &mut Workspace,
    ) -> Result<(), String> {
        let n = self.joints();
        let mut m = std::mem::take(&mut ws.m);
        self.mass_matrix(theta, q, &mut m, ws);
        ws.zero.fill(0.0);
        self.regressor(q, dq, dq, &ws.zero, &mut ws.y);
        mul(&ws.y, theta, n, &mut ws.rhs);
        for i in 0..n {
            ws.rhs[i] = tau_minus_d[i] - ws.rhs[i];
        }
        let ok = cholesky_solve(&m, &mut ws.rhs, n);
        ddq.copy_from_slice(&ws.rhs[..n]);
        ws.m = m;
        if ok {
            Ok(())
        } else {
            Err("M(q) is not positive definite (physically inconsistent parameters?)".into())
        }
    }
}

/// `out = Y θ` for a column-major `n × p` matrix `y`.
pub fn mul(y: &[f64], theta: &[f64], n: usize, out: &mut [f64]) {
    out[..n].fill(0.0);
    for (j, th) in theta.iter().enumerate() {
        if *th != 0.0 {
            for i in 0..n {
                out[i] += y[i + n * j] * th;
            }
        }
    }
}

/// Solves `m x = b` in place (`b ← x`) by nalgebra's Cholesky factorisation on the stack
/// ([`linalg::cholesky_solve`], `n ≤ 8`: every model of the simulator) or, above, of a
/// `DMatrix`. `false` when `m` is not positive definite.
fn cholesky_solve(m: &[f64], b: &mut [f64], n: usize) -> bool {
    if n <= linalg::MAX_FIXED {
        return linalg::cholesky_solve::<f64, { linalg::MAX_FIXED }>(m, b, n).is_ok();
    }
    match DMatrix::from_column_slice(n, n, &m[..n * n]).cholesky() {
        Some(c) => {
            let x = c.solve(&DVector::from_column_slice(&b[..n]));
            b[..n].copy_from_slice(x.as_slice());
            true
        }
        None => false,
    }
}

/// Scratch of the [`ArmDynamics`] defaults, sized once for `n` joints and `p` parameters.
#[derive(Debug, Clone)]
pub struct Workspace {
    /// `Y`, n × p.
    pub y: Vec<f64>,
    zero: Vec<f64>,
    unit: Vec<f64>,
    g: Vec<f64>,
    col: Vec<f64>,
    rhs: Vec<f64>,
    m: Vec<f64>,
}

impl Workspace {
    /// Scratch for an arm of `n` joints and `p` parameters.
    pub fn new(n: usize, p: usize) -> Self {
        Self {
            y: vec![0.0; n * p],
            zero: vec![0.0; n],
            unit: vec![0.0; n],
            g: vec![0.0; n],
            col: vec![0.0; n],
            rhs: vec![0.0; n],
            m: vec![0.0; n * n],
        }
    }
}

/// `(λ_min, λ_max)` of a symmetric column-major `n × n` matrix.
pub fn eigen_range(m: &[f64], n: usize) -> (f64, f64) {
    // nalgebra's decompositions may panic on non-finite input.
    if m[..n * n].iter().any(|v| !v.is_finite()) {
        return (f64::NAN, f64::NAN);
    }
    let e = DMatrix::from_column_slice(n, n, m).symmetric_eigenvalues();
    (e.min(), e.max())
}

/// `(λ_min, λ_max)` of the symmetric column-major `n × n` matrix `a` without
/// allocating, for the loops: nalgebra's symmetric eigen-decomposition of a
/// fixed-size matrix on the stack ([`linalg::eigen_range`], `n ≤ 8`: every
/// model of the simulator; the same values as [`eigen_range`]); other sizes by
/// [`eigen_range`]. NaN in, NaN out.
pub fn eigen_range_in_place(a: &[f64], n: usize) -> (f64, f64) {
    if (1..=linalg::MAX_FIXED).contains(&n) {
        linalg::eigen_range(&a[..n * n], n)
    } else {
        eigen_range(a, n)
    }
}

/// The spectral norm (largest singular value) of a column-major `n × m` matrix.
pub fn spectral_norm(a: &[f64], rows: usize, cols: usize) -> f64 {
    if rows == 0 || cols == 0 {
        return 0.0;
    }
    if a[..rows * cols].iter().any(|v| !v.is_finite()) {
        return f64::NAN;
    }
    let a = DMatrix::from_column_slice(rows, cols, a);
    a.singular_values().max()
}

/// The Euclidean norm of a vector (allocation-free).
pub fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// A single linear axis stated inline (the linear-motor case of the
/// manipulator spec): one prismatic joint along the unit `axis`, with
///
/// ```text
/// M q̈ + f_v q̇ + f_c tanh(q̇ / v_c) + Σ_k [a_k sin(2πkq/p) + b_k cos(2πkq/p)] − M gᵀu + d = u
/// ```
///
/// Parameters, in this order: `link1.m` (M), then, if friction is
/// modelled, `joint1.f_v` and `joint1.f_c`, then per harmonic `k`
/// `joint1.cog_sin{k}` and `joint1.cog_cos{k}` (the names `dcarc_rbd`
/// gives the same columns). `Y(q, v, w, a) = [a − gᵀu, v, tanh(v/v_c),
/// sin(2πkq/p), cos(2πkq/p), …]`; there is no Coriolis term (`C = 0`, so
/// P2 holds trivially).
#[derive(Debug, Clone, PartialEq)]
pub struct LinearAxis {
    /// `gᵀu`: gravity along the axis, m/s².
    pub gravity_along: f64,
    /// `Some(v_c)` when the friction columns are present.
    pub friction_vc: Option<f64>,
    /// The pitch p of the cogging columns, m.
    pub pitch: f64,
    /// The harmonics k.
    pub harmonics: Vec<u32>,
}

impl LinearAxis {
    /// Number of parameters `p = 1 + 2 (friction) + 2 per harmonic`.
    pub fn params(&self) -> usize {
        1 + if self.friction_vc.is_some() { 2 } else { 0 } + 2 * self.harmonics.len()
    }
}

impl ArmModel<f64> for LinearAxis {
    fn joints(&self) -> usize {
        1
    }

    fn num_params(&self) -> usize {
        self.params()
    }

    fn regressor(&self, q: &[f64], v: &[f64], _w: &[f64], a: &[f64], y: &mut [f64]) {
        y[0] = a[0] - self.gravity_along;
        let mut j = 1;
        if let Some(vc) = self.friction_vc {
            y[1] = v[0];
            y[2] = (v[0] / vc).tanh();
            j = 3;
        }
        for &k in &self.harmonics {
            let (s, c) = (2.0 * std::f64::consts::PI * k as f64 * q[0] / self.pitch).sin_cos();
            y[j] = s;
            y[j + 1] = c;
            j += 2;
        }
    }
}

impl ArmDynamics for LinearAxis {
    fn param_names(&self) -> Vec<String> {
        let mut v = vec!["link1.m".to_string()];
        if self.friction_vc.is_some() {
            v.push("joint1.f_v".into());
            v.push("joint1.f_c".into());
        }
        for k in &self.harmonics {
            v.push(format!("joint1.cog_sin{k}"));
            v.push(format!("joint1.cog_cos{k}"));
        }
        v
    }

    fn joint_names(&self) -> Vec<String> {
        vec!["joint1".into()]
    }

    fn joint_types(&self) -> Vec<JointType> {
        vec![JointType::Prismatic]
    }

    fn bodies(&self) -> Vec<(String, std::ops::Range<usize>)> {
        vec![("link 1".into(), 0..1)]
    }

    fn violations(&self, theta: &[f64]) -> Vec<(String, String)> {
        match self.consistency(theta) {
            Ok(()) => Vec::new(),
            Err(why) => vec![("link 1".into(), why)],
        }
    }

    fn consistency(&self, theta: &[f64]) -> Result<(), String> {
        if theta[0] > 0.0 {
            Ok(())
        } else {
            Err(format!("link1: mass {} must be > 0", theta[0]))
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A 2-link planar arm in the vertical plane with lumped parameters
    /// (Slotine–Li's example): θ = [I_1 + m_2 l_1² + …] written directly:
    /// `M = [[a1 + 2 a3 c2, a2 + a3 c2], [a2 + a3 c2, a2]]`,
    /// `C = a3 s2 [[-q̇2, -(q̇1 + q̇2)], [q̇1, 0]]`, `G = g [a4 c1 + a5 c12, a5 c12]`.
    #[derive(Debug, Clone)]
    pub(crate) struct Planar2;

    impl ArmModel<f64> for Planar2 {
        fn joints(&self) -> usize {
            2
        }
        fn num_params(&self) -> usize {
            5
        }
        fn regressor(&self, q: &[f64], v: &[f64], w: &[f64], a: &[f64], y: &mut [f64]) {
            let (c2, s2) = (q[1].cos(), q[1].sin());
            let (c1, c12) = (q[0].cos(), (q[0] + q[1]).cos());
            let g = 9.81;
            // column-major 2 × 5: y[i + 2 j]
            y[0] = a[0];
            y[1] = 0.0;
            y[2] = a[1];
            y[3] = a[0] + a[1];
            y[4] = c2 * (2.0 * a[0] + a[1]) - s2 * (v[1] * w[0] + (v[0] + v[1]) * w[1]);
            y[5] = c2 * a[0] + s2 * v[0] * w[0];
            y[6] = g * c1;
            y[7] = 0.0;
            y[8] = g * c12;
            y[9] = g * c12;
        }
    }

    impl ArmDynamics for Planar2 {
        fn param_names(&self) -> Vec<String> {
            (1..=5).map(|i| format!("a{i}")).collect()
        }
        fn joint_names(&self) -> Vec<String> {
            vec!["j1".into(), "j2".into()]
        }
        fn joint_types(&self) -> Vec<JointType> {
            vec![JointType::Revolute; 2]
        }
        fn consistency(&self, th: &[f64]) -> Result<(), String> {
            // M ≻ 0 for every q iff a2 > 0 and a1 a2 − a2² − a3² > 0 (worst c2 = ±1).
            if th[1] > 0.0 && th[0] * th[1] - th[1] * th[1] - th[2] * th[2] > 0.0 {
                Ok(())
            } else {
                Err("lumped parameters give an indefinite M".into())
            }
        }
    }

    pub(crate) const THETA: [f64; 5] = [3.0, 0.6, 0.5, 2.0, 0.6];

    #[test]
    fn mass_matrix_from_the_regressor_is_the_closed_form() {
        let mut ws = Workspace::new(2, 5);
        let mut m = [0.0; 4];
        let q = [0.3, -1.1];
        Planar2.mass_matrix(&THETA, &q, &mut m, &mut ws);
        let c2 = q[1].cos();
        let expect = [3.0 + 2.0 * 0.5 * c2, 0.6 + 0.5 * c2, 0.6 + 0.5 * c2, 0.6];
        for i in 0..4 {
            assert!((m[i] - expect[i]).abs() < 1e-14, "{m:?} vs {expect:?}");
        }
    }

    #[test]
    fn forward_dynamics_inverts_inverse_dynamics() {
        let mut ws = Workspace::new(2, 5);
        let (q, dq, ddq) = ([0.3, -1.1], [0.7, -0.4], [1.5, 2.5]);
        let mut tau = [0.0; 2];
        Planar2.apply(&THETA, &q, &dq, &dq, &ddq, &mut tau, &mut ws);
        let mut back = [0.0; 2];
        Planar2
            .forward_dynamics(&THETA, &q, &dq, &tau, &mut back, &mut ws)
            .unwrap();
        assert!((back[0] - ddq[0]).abs() < 1e-12 && (back[1] - ddq[1]).abs() < 1e-12);
        // An indefinite M is refused, not solved.
        let bad = [0.1, 0.6, 0.5, 2.0, 0.6];
        assert!(Planar2
            .forward_dynamics(&bad, &q, &dq, &tau, &mut back, &mut ws)
            .is_err());
    }

    #[test]
    fn the_loops_eigenvalues_agree_with_the_set_up_ones() {
        let m = [4.0, 1.0, -2.0, 1.0, 3.0, 0.5, -2.0, 0.5, 1.0];
        let (lo, hi) = eigen_range(&m, 3);
        let (lo2, hi2) = eigen_range_in_place(&m, 3);
        assert!(
            (lo - lo2).abs() < 1e-12 && (hi - hi2).abs() < 1e-12,
            "{lo} {hi} vs {lo2} {hi2}"
        );
        // A diagonal matrix is its own answer; an indefinite one gives a negative minimum.
        assert_eq!(eigen_range_in_place(&[2.0, 0.0, 0.0, -1.0], 2), (-1.0, 2.0));
        assert!(eigen_range_in_place(&[f64::NAN, 0.0, 0.0, 1.0], 2)
            .0
            .is_nan());
        // Above the fixed sizes: the heap path, the same values.
        let n = 9;
        let d: Vec<f64> = (0..n * n)
            .map(|k| {
                if k % (n + 1) == 0 {
                    1.0 + (k / (n + 1)) as f64
                } else {
                    0.0
                }
            })
            .collect();
        assert_eq!(eigen_range_in_place(&d, n), (1.0, 9.0));
    }

    #[test]
    fn cholesky_solve_above_the_fixed_sizes() {
        let n = 9;
        let mut m = vec![0.0; n * n];
        for i in 0..n {
            m[i + n * i] = 4.0;
            if i + 1 < n {
                m[i + 1 + n * i] = 1.0;
                m[i + n * (i + 1)] = 1.0;
            }
        }
        let x: Vec<f64> = (0..n).map(|i| 1.0 + i as f64).collect();
        let mut b: Vec<f64> = (0..n)
            .map(|i| (0..n).map(|k| m[i + n * k] * x[k]).sum())
            .collect();
        assert!(cholesky_solve(&m, &mut b, n));
        for i in 0..n {
            assert!((b[i] - x[i]).abs() < 1e-12, "{b:?}");
        }
        m[0] = -1.0;
        assert!(!cholesky_solve(&m, &mut b, n));
    }

    #[test]
    fn the_linear_axis_regressor_row() {
        let ax = LinearAxis {
            gravity_along: -9.81,
            friction_vc: Some(1e-3),
            pitch: 0.06,
            harmonics: vec![1, 3],
        };
        assert_eq!(ax.params(), 7);
        assert_eq!(
            ax.param_names(),
            [
                "link1.m",
                "joint1.f_v",
                "joint1.f_c",
                "joint1.cog_sin1",
                "joint1.cog_cos1",
                "joint1.cog_sin3",
                "joint1.cog_cos3"
            ]
        );
        let mut y = [0.0; 7];
        ax.regressor(&[0.01], &[2e-3], &[0.0], &[4.0], &mut y);
        let w = 2.0 * std::f64::consts::PI * 0.01 / 0.06;
        let expect = [
            4.0 + 9.81,
            2e-3,
            2f64.tanh(),
            w.sin(),
            w.cos(),
            (3.0 * w).sin(),
            (3.0 * w).cos(),
        ];
        for i in 0..7 {
            assert!((y[i] - expect[i]).abs() < 1e-15, "{i}: {y:?}");
        }
        assert!(ax.consistency(&[0.0; 7]).is_err());
    }
}
