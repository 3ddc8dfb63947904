//! Tests of the Lyapunov solver, the Hurwitz test and the symmetric eigenvalue bounds.

extern crate std;

use super::*;
use nalgebra::{DMatrix, Dyn, Matrix1, Matrix2, Matrix4, SMatrix};
use proptest::prelude::*;
use std::vec::Vec;

/// Independent relative residual ‖AᵀP + PA + Q‖_F / ‖Q‖_F with nalgebra ops.
fn rel_residual(a: &DMatrix<f64>, p: &DMatrix<f64>, q: &DMatrix<f64>) -> f64 {
    (a.transpose() * p + p * a + q).norm() / q.norm()
}

/// Kronecker-product oracle: (I⊗Aᵀ + Aᵀ⊗I) vec P = −vec Q (column-major vec).
fn kron_solve(a: &DMatrix<f64>, q: &DMatrix<f64>) -> DMatrix<f64> {
    let n = a.nrows();
    let id = DMatrix::<f64>::identity(n, n);
    let at = a.transpose();
    let k = id.kronecker(&at) + at.kronecker(&id);
    let rhs = -DMatrix::from_column_slice(n * n, 1, q.as_slice());
    let x = k.lu().solve(&rhs).expect("Kronecker system singular");
    DMatrix::from_column_slice(n, n, x.as_slice())
}

/// A = S(−D + K)S⁻¹ with D = diag(d) > 0, K skew, S = I + E, ‖E‖_F ≤ 0.9.
/// The symmetric part of −D + K is −D ≺ 0, so every eigenvalue of −D + K
/// (and of the similar A) has Re λ ≤ −min dᵢ < 0.
fn hurwitz_similar(n: usize, d: &[f64], k: &[f64], e: &[f64]) -> DMatrix<f64> {
    let mut core = DMatrix::<f64>::zeros(n, n);
    for i in 0..n {
        core[(i, i)] = -d[i];
        for j in (i + 1)..n {
            core[(i, j)] = k[i * n + j];
            core[(j, i)] = -k[i * n + j];
        }
    }
    similar(n, &core, e)
}

/// S·M·S⁻¹ with S = I + E, entries of E scaled into [−0.9/n, 0.9/n].
fn similar(n: usize, m: &DMatrix<f64>, e: &[f64]) -> DMatrix<f64> {
    let s = DMatrix::<f64>::identity(n, n)
        + DMatrix::from_row_slice(n, n, &e[..n * n]) * (0.9 / n as f64);
    let s_inv = s.clone().try_inverse().expect("‖E‖ < 1 ⇒ invertible");
    s * m * s_inv
}

/// Gershgorin construction: A = M − (max_i Σ_j |m_ij| + margin) I. Every
/// Gershgorin disc lies in Re z ≤ −margin, so A is Hurwitz (and non-normal).
fn hurwitz_gershgorin(n: usize, m: &[f64], margin: f64) -> DMatrix<f64> {
    let mut a = DMatrix::from_row_slice(n, n, &m[..n * n]);
    let r = (0..n)
        .map(|i| (0..n).map(|j| a[(i, j)].abs()).sum::<f64>())
        .fold(0.0, f64::max);
    for i in 0..n {
        a[(i, i)] -= r + margin;
    }
    a
}

/// Q = L Lᵀ + 0.1 I ≻ 0.
fn spd(n: usize, l: &[f64]) -> DMatrix<f64> {
    let l = DMatrix::from_row_slice(n, n, &l[..n * n]);
    &l * l.transpose() + DMatrix::<f64>::identity(n, n) * 0.1
}

fn to_f32(m: &DMatrix<f64>) -> DMatrix<f32> {
    m.map(|v| v as f32)
}

/// Deterministic xorshift for the statistics test.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
    fn vec(&mut self, len: usize, lo: f64, hi: f64) -> Vec<f64> {
        (0..len).map(|_| self.uniform(lo, hi)).collect()
    }
}

type Case = (usize, Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>);

fn case_strategy(max_n: usize) -> impl Strategy<Value = Case> {
    (1usize..=max_n).prop_flat_map(|n| {
        (
            Just(n),
            proptest::collection::vec(0.1f64..5.0, n),
            proptest::collection::vec(-3.0f64..3.0, n * n),
            proptest::collection::vec(-1.0f64..1.0, n * n),
            proptest::collection::vec(-1.0f64..1.0, n * n),
        )
    })
}

// ---------------------------------------------------------------- 2×2 closed form
//
// A = [[0, 1], [−a0, −a1]] (companion of s² + a1 s + a0, Hurwitz iff a0, a1 > 0),
// Q = I, P = [[p11, p12], [p12, p22]]:
//   PA   = [[−a0 p12, p11 − a1 p12], [−a0 p22, p12 − a1 p22]],  AᵀP = (PA)ᵀ,
//   (1,1): −2 a0 p12            = −1  ⇒ p12 = 1/(2 a0)
//   (2,2): 2 (p12 − a1 p22)     = −1  ⇒ p22 = (p12 + ½)/a1 = (1 + a0)/(2 a0 a1)
//   (1,2): p11 − a1 p12 − a0 p22 = 0  ⇒ p11 = a1/(2 a0) + (1 + a0)/(2 a1)
// e.g. a0 = a1 = 1: P = [[3/2, 1/2], [1/2, 1]].
fn closed_form(a0: f64, a1: f64) -> Matrix2<f64> {
    let p12 = 1.0 / (2.0 * a0);
    let p22 = (1.0 + a0) / (2.0 * a0 * a1);
    let p11 = a1 / (2.0 * a0) + (1.0 + a0) / (2.0 * a1);
    Matrix2::new(p11, p12, p12, p22)
}

#[test]
fn closed_form_unit_case() {
    let a = Matrix2::new(0.0, 1.0, -1.0, -1.0);
    let sol = solve_lyapunov(&a, &Matrix2::identity()).unwrap();
    let expected = Matrix2::new(1.5, 0.5, 0.5, 1.0);
    assert!((sol.p - expected).norm() <= 1e-14, "{}", sol.p);
    // eigenvalues of [[3/2,1/2],[1/2,1]]: (5/2 ± √(1/4 + 1))/2 = (5 ± √5)/4
    let s5 = 5f64.sqrt();
    assert!((sol.lambda_min - (5.0 - s5) / 4.0).abs() <= 1e-14);
    assert!((sol.lambda_max - (5.0 + s5) / 4.0).abs() <= 1e-14);
    assert!(sol.residual <= 1e-15);
}

proptest! {
    #[test]
    fn closed_form_2x2(a0 in 0.05f64..20.0, a1 in 0.05f64..20.0) {
        let a = Matrix2::new(0.0, 1.0, -a0, -a1);
        let sol = solve_lyapunov(&a, &Matrix2::identity()).unwrap();
        let expected = closed_form(a0, a1);
        prop_assert!((sol.p - expected).norm() <= 1e-12 * expected.norm(),
            "P = {} expected {}", sol.p, expected);
        let tr = expected.trace();
        let det = expected.determinant();
        let disc = (tr * tr - 4.0 * det).sqrt();
        prop_assert!((sol.lambda_max - (tr + disc) / 2.0).abs() <= 1e-12 * tr);
        prop_assert!((sol.lambda_min - 2.0 * det / (tr + disc)).abs()
            <= 1e-10 * sol.lambda_min);
    }

    #[test]
    fn random_hurwitz_similar(case in case_strategy(8), l in proptest::collection::vec(-1.0f64..1.0, 64)) {
        let (n, d, k, e, _) = case;
        let a = hurwitz_similar(n, &d, &k, &e);
        let q = spd(n, &l);
        let sol = solve_lyapunov(&a, &q).unwrap();
        let r = rel_residual(&a, &sol.p, &q);
        prop_assert!(r <= 1e-10, "n={} residual {}", n, r);
        prop_assert!((r - sol.residual).abs() <= 1e-12);
        prop_assert_eq!(&sol.p, &sol.p.transpose());
        prop_assert!(sol.lambda_min > 0.0 && sol.lambda_min <= sol.lambda_max);
        let oracle = kron_solve(&a, &q);
        prop_assert!((&sol.p - &oracle).norm() <= 1e-9 * oracle.norm());
        prop_assert!(is_hurwitz(&a));
    }

    #[test]
    fn random_hurwitz_gershgorin(
        n in 1usize..=8,
        m in proptest::collection::vec(-2.0f64..2.0, 64),
        l in proptest::collection::vec(-1.0f64..1.0, 64),
        margin in 0.05f64..2.0,
    ) {
        let a = hurwitz_gershgorin(n, &m, margin);
        let q = spd(n, &l);
        let sol = solve_lyapunov(&a, &q).unwrap();
        let r = rel_residual(&a, &sol.p, &q);
        prop_assert!(r <= 1e-10, "n={} residual {}", n, r);
        let oracle = kron_solve(&a, &q);
        prop_assert!((&sol.p - &oracle).norm() <= 1e-9 * oracle.norm());
        prop_assert!(is_hurwitz(&a));
    }

    /// Triangular T with known eigenvalues (its diagonal, |dᵢ| ≥ 0.2, random
    /// signs), made dense by a similarity. Must be accepted iff all dᵢ < 0,
    /// and otherwise the evidence must count exactly the positive dᵢ.
    #[test]
    fn mixed_spectrum(
        n in 1usize..=8,
        mag in proptest::collection::vec(0.2f64..5.0, 8),
        pos in proptest::collection::vec(any::<bool>(), 8),
        upper in proptest::collection::vec(-2.0f64..2.0, 64),
        e in proptest::collection::vec(-1.0f64..1.0, 64),
    ) {
        let mut t = DMatrix::<f64>::zeros(n, n);
        for i in 0..n {
            t[(i, i)] = if pos[i] { mag[i] } else { -mag[i] };
            for j in (i + 1)..n {
                t[(i, j)] = upper[i * 8 + j];
            }
        }
        let a = similar(n, &t, &e);
        let unstable = pos[..n].iter().filter(|&&b| b).count();
        let result = solve_lyapunov(&a, &DMatrix::identity(n, n));
        if unstable == 0 {
            prop_assert!(result.is_ok(), "{:?}", result);
            prop_assert!(is_hurwitz(&a));
        } else {
            prop_assert!(!is_hurwitz(&a));
            match result {
                Err(LyapunovError::NotHurwitz {
                    evidence: HurwitzEvidence::UnstableEigenvalues { count, sign_defect },
                }) => {
                    prop_assert_eq!(count, unstable);
                    prop_assert!(sign_defect >= 1.9);
                }
                other => prop_assert!(false, "unexpected {:?}", other),
            }
        }
    }

    #[test]
    fn f32_and_f64_agree(case in case_strategy(6), l in proptest::collection::vec(-1.0f64..1.0, 36)) {
        let (n, d, k, e, _) = case;
        let a = hurwitz_similar(n, &d, &k, &e);
        let q = spd(n, &l);
        let p64 = solve_lyapunov(&a, &q).unwrap().p;
        let a32 = to_f32(&a);
        let q32 = to_f32(&q);
        let s32 = solve_lyapunov(&a32, &q32).unwrap();
        prop_assert!(s32.residual <= 1e-4, "f32 residual {}", s32.residual);
        let p32 = s32.p.map(f64::from);
        // f32 data is a perturbation of relative size 6e-8 of the f64 data.
        prop_assert!((&p32 - &p64).norm() <= 1e-4 * p64.norm(),
            "rel diff {}", (&p32 - &p64).norm() / p64.norm());
    }

    #[test]
    fn jacobi_matches_nalgebra(n in 1usize..=8, v in proptest::collection::vec(-10.0f64..10.0, 64)) {
        let m = DMatrix::from_row_slice(n, n, &v[..n * n]);
        let m = &m + m.transpose();
        let (lo, hi) = symmetric_extreme_eigenvalues(&m);
        let ev = m.symmetric_eigenvalues();
        let elo = ev.iter().cloned().fold(f64::INFINITY, f64::min);
        let ehi = ev.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        prop_assert!((lo - elo).abs() <= 1e-12 * m.norm().max(1.0), "{} vs {}", lo, elo);
        prop_assert!((hi - ehi).abs() <= 1e-12 * m.norm().max(1.0), "{} vs {}", hi, ehi);
    }
}

// ---------------------------------------------------------------- Const vs Dyn

#[test]
fn const_and_dyn_agree() {
    let mut rng = Rng(0x1234_5678_9abc_def1);
    for _ in 0..50 {
        let a = hurwitz_similar(
            4,
            &rng.vec(4, 0.1, 5.0),
            &rng.vec(16, -3.0, 3.0),
            &rng.vec(16, -1.0, 1.0),
        );
        let q = spd(4, &rng.vec(16, -1.0, 1.0));
        let a4 = Matrix4::from_iterator(a.iter().cloned());
        let q4 = Matrix4::from_iterator(q.iter().cloned());
        let sd = solve_lyapunov(&a, &q).unwrap();
        let sc = solve_lyapunov(&a4, &q4).unwrap();
        let pc = DMatrix::from_iterator(4, 4, sc.p.iter().cloned());
        assert!((&pc - &sd.p).norm() <= 1e-13 * sd.p.norm());
        assert!((sc.lambda_min - sd.lambda_min).abs() <= 1e-13 * sd.lambda_max);
        assert!((sc.lambda_max - sd.lambda_max).abs() <= 1e-13 * sd.lambda_max);
        assert_eq!(sc.iterations, sd.iterations);
        assert_eq!(is_hurwitz(&a4), is_hurwitz(&a));
    }
    // 8×8 Const as well.
    let a = hurwitz_gershgorin(8, &rng.vec(64, -2.0, 2.0), 0.3);
    let a8 = SMatrix::<f64, 8, 8>::from_iterator(a.iter().cloned());
    let sd = solve_lyapunov(&a, &DMatrix::identity(8, 8)).unwrap();
    let sc = solve_lyapunov(&a8, &SMatrix::<f64, 8, 8>::identity()).unwrap();
    let pc = DMatrix::from_iterator(8, 8, sc.p.iter().cloned());
    assert!((&pc - &sd.p).norm() <= 1e-13 * sd.p.norm());
}

#[test]
fn one_by_one_const_and_dyn() {
    // a p + p a = −q ⇒ p = q / (−2a) = 3/4.
    let c = solve_lyapunov(&Matrix1::new(-2.0f64), &Matrix1::new(3.0)).unwrap();
    assert!((c.p[(0, 0)] - 0.75).abs() <= 1e-15);
    assert_eq!((c.lambda_min, c.lambda_max), (c.p[(0, 0)], c.p[(0, 0)]));
    let d = solve_lyapunov(
        &DMatrix::from_element(1, 1, -2.0f32),
        &DMatrix::from_element(1, 1, 3.0f32),
    )
    .unwrap();
    assert!((d.p[(0, 0)] - 0.75).abs() <= 1e-7);
    assert_eq!(d.p.shape(), (1, 1));
    assert!(is_hurwitz(&Matrix1::new(-1e-3)));
    assert!(!is_hurwitz(&Matrix1::new(1e-3)));
    assert!(matches!(
        solve_lyapunov(&Matrix1::new(0.0), &Matrix1::new(1.0)),
        Err(LyapunovError::Singular)
    ));
    assert!(matches!(
        solve_lyapunov(
            &DMatrix::from_element(1, 1, 2.0),
            &DMatrix::from_element(1, 1, 1.0)
        ),
        Err(LyapunovError::NotHurwitz {
            evidence: HurwitzEvidence::UnstableEigenvalues { count: 1, .. }
        })
    ));
}

#[test]
fn empty_dyn() {
    // DMatrix = OMatrix<_, Dyn, Dyn>; spell it out for the 0×0 case.
    let a: OMatrix<f64, Dyn, Dyn> = OMatrix::zeros_generic(Dyn(0), Dyn(0));
    let sol = solve_lyapunov(&a, &a).unwrap();
    assert_eq!(sol.p.shape(), (0, 0));
    assert_eq!(sol.residual, 0.0);
    assert_eq!(sol.lambda_min, f64::INFINITY);
    assert_eq!(sol.lambda_max, 0.0);
    assert_eq!(sol.iterations, 0);
    assert!(is_hurwitz(&a));
    assert_eq!(symmetric_extreme_eigenvalues(&a), (f64::INFINITY, 0.0));
    let a32 = DMatrix::<f32>::zeros(0, 0);
    assert!(solve_lyapunov(&a32, &a32).is_ok());
    assert!(is_hurwitz(&a32));
}

#[test]
fn shape_and_finiteness_errors() {
    let a = DMatrix::<f64>::from_element(2, 3, -1.0);
    assert_eq!(solve_lyapunov(&a, &a), Err(LyapunovError::NotSquare));
    assert!(!is_hurwitz(&a));
    let (lo, hi) = symmetric_extreme_eigenvalues(&a);
    assert!(lo.is_nan() && hi.is_nan());
    let a = -DMatrix::<f64>::identity(2, 2);
    let q = DMatrix::<f64>::identity(3, 3);
    assert_eq!(solve_lyapunov(&a, &q), Err(LyapunovError::NotSquare));
    let mut bad = a.clone();
    bad[(0, 1)] = f64::NAN;
    assert_eq!(solve_lyapunov(&bad, &a), Err(LyapunovError::NonFinite));
    assert_eq!(
        solve_lyapunov(&a, &(&a * f64::INFINITY)),
        Err(LyapunovError::NonFinite)
    );
    assert!(!is_hurwitz(&bad));
}

#[test]
fn not_positive_definite_q() {
    let a = Matrix2::new(0.0, 1.0, -2.0, -3.0);
    match solve_lyapunov(&a, &(-Matrix2::identity())) {
        Err(LyapunovError::NotPositiveDefinite { lambda_min }) => {
            // P(−I) = −P(I); λ_min(−P(I)) = −λ_max(P(I)).
            let p = closed_form(2.0, 3.0);
            let tr = p.trace();
            let lmax = (tr + (tr * tr - 4.0 * p.determinant()).sqrt()) / 2.0;
            assert!((lambda_min + lmax).abs() <= 1e-12);
        }
        other => panic!("{other:?}"),
    }
    assert!(matches!(
        solve_lyapunov(&a, &Matrix2::zeros()),
        Err(LyapunovError::NotPositiveDefinite { .. })
    ));
}

#[test]
fn nonsymmetric_q_uses_symmetric_part() {
    let a = Matrix2::new(-1.0, 2.0, 0.0, -3.0);
    let q = Matrix2::new(2.0, 1.0, -1.0, 1.0);
    let qs = (q + q.transpose()) * 0.5;
    let s1 = solve_lyapunov(&a, &q).unwrap();
    let s2 = solve_lyapunov(&a, &qs).unwrap();
    assert!((s1.p - s2.p).norm() <= 1e-14);
    assert!((a.transpose() * s1.p + s1.p * a + qs).norm() <= 1e-13);
}

// ---------------------------------------------------------------- non-Hurwitz

#[test]
fn eigenvalue_at_zero_rejected() {
    // eigenvalues 0, −1
    let a = Matrix2::new(0.0, 1.0, 0.0, -1.0);
    assert_eq!(
        solve_lyapunov(&a, &Matrix2::identity()),
        Err(LyapunovError::Singular)
    );
    assert!(!is_hurwitz(&a));
    // dense 3×3 similar to diag(0, −1, −2) (not exactly singular in floating point)
    let mut rng = Rng(99);
    for _ in 0..20 {
        let t = DMatrix::from_row_slice(3, 3, &[0.0, 1.0, 0.5, 0.0, -1.0, 2.0, 0.0, 0.0, -2.0]);
        let a = similar(3, &t, &rng.vec(9, -1.0, 1.0));
        assert!(!is_hurwitz(&a), "{a}");
        assert!(solve_lyapunov(&a, &DMatrix::identity(3, 3)).is_err());
        assert!(!is_hurwitz(&to_f32(&a)));
    }
    // the zero matrix
    assert_eq!(
        solve_lyapunov(&Matrix4::<f64>::zeros(), &Matrix4::identity()),
        Err(LyapunovError::Singular)
    );
}

#[test]
fn positive_real_part_rejected() {
    let a = Matrix2::new(1.0, 0.0, 0.0, -2.0);
    assert!(matches!(
        solve_lyapunov(&a, &Matrix2::identity()),
        Err(LyapunovError::NotHurwitz {
            evidence: HurwitzEvidence::UnstableEigenvalues { count: 1, .. }
        })
    ));
    // complex pair 0.1 ± 2i with a stable real eigenvalue, made dense
    let mut rng = Rng(7);
    for _ in 0..20 {
        let t = DMatrix::from_row_slice(3, 3, &[0.1, 2.0, 1.0, -2.0, 0.1, 0.3, 0.0, 0.0, -1.0]);
        let a = similar(3, &t, &rng.vec(9, -1.0, 1.0));
        assert!(!is_hurwitz(&a));
        assert!(matches!(
            solve_lyapunov(&a, &DMatrix::identity(3, 3)),
            Err(LyapunovError::NotHurwitz {
                evidence: HurwitzEvidence::UnstableEigenvalues { count: 2, .. }
            })
        ));
    }
    // −(Hurwitz) is anti-stable: all n eigenvalues in the right half plane.
    let a = -hurwitz_gershgorin(5, &rng.vec(25, -2.0, 2.0), 0.5);
    assert!(matches!(
        solve_lyapunov(&a, &DMatrix::identity(5, 5)),
        Err(LyapunovError::NotHurwitz {
            evidence: HurwitzEvidence::UnstableEigenvalues { count: 5, .. }
        })
    ));
}

#[test]
fn pure_imaginary_pair_rejected() {
    let a = Matrix2::new(0.0, 1.0, -1.0, 0.0);
    assert!(!is_hurwitz(&a));
    assert!(matches!(
        solve_lyapunov(&a, &Matrix2::identity()),
        Err(LyapunovError::NotHurwitz { .. })
    ));
    assert!(!is_hurwitz(&Matrix2::new(0.0f32, 1.0, -1.0, 0.0)));
    let mut rng = Rng(3);
    for omega in [0.01, 0.5, 1.0, 3.0, 100.0] {
        for _ in 0..10 {
            // ±iω and −1, made dense (eigenvalues only within rounding of the axis)
            let t = DMatrix::from_row_slice(
                3,
                3,
                &[0.0, omega, 1.0, -omega, 0.0, -0.5, 0.0, 0.0, -1.0],
            );
            let a = similar(3, &t, &rng.vec(9, -1.0, 1.0));
            assert!(!is_hurwitz(&a), "ω = {omega}: {a}");
            assert!(solve_lyapunov(&a, &DMatrix::identity(3, 3)).is_err());
            assert!(!is_hurwitz(&to_f32(&a)));
        }
    }
    // a 4×4 with a double imaginary pair (Jordan-like block)
    let a = DMatrix::from_row_slice(
        4,
        4,
        &[
            0.0, 1.0, 1.0, 0.0, -1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, -1.0, 0.0,
        ],
    );
    assert!(!is_hurwitz(&a));
}

#[test]
fn near_boundary_and_scaling() {
    // −δ ± i: Hurwitz for δ > 0, not for δ < 0.
    for delta in [1e-2, 1e-4, 1e-6] {
        let a = Matrix2::new(-delta, 1.0, -1.0, -delta);
        let sol = solve_lyapunov(&a, &Matrix2::identity()).unwrap();
        // P = I/(2δ) exactly for this normal A.
        assert!((sol.p - Matrix2::identity() / (2.0 * delta)).norm() <= 1e-8 / delta);
        assert!(is_hurwitz(&a));
        assert!(!is_hurwitz(&Matrix2::new(delta, 1.0, -1.0, delta)));
    }
    // scale invariance: P(sA, Q) = P(A, Q)/s
    let a = Matrix2::new(0.0, 1.0, -2.0, -3.0);
    let p = closed_form(2.0, 3.0);
    for s in [1e-6, 1e-3, 1e3, 1e6] {
        let sol = solve_lyapunov(&(a * s), &Matrix2::identity()).unwrap();
        assert!((sol.p * s - p).norm() <= 1e-12 * p.norm(), "s = {s}");
        assert!(sol.residual <= 1e-14);
    }
}

/// Residual statistics (printed with `--nocapture`) on 500 random Hurwitz
/// problems per size, for both constructions, f64 and f32.
#[test]
fn residual_statistics() {
    let mut rng = Rng(0xdead_beef_cafe_f00d);
    for n in 1..=8usize {
        let mut worst64: f64 = 0.0;
        let mut worst32: f64 = 0.0;
        let mut iters = 0usize;
        for trial in 0..500 {
            let a = if trial % 2 == 0 {
                hurwitz_similar(
                    n,
                    &rng.vec(n, 0.1, 5.0),
                    &rng.vec(n * n, -3.0, 3.0),
                    &rng.vec(n * n, -1.0, 1.0),
                )
            } else {
                let margin = rng.uniform(0.05, 2.0);
                hurwitz_gershgorin(n, &rng.vec(n * n, -2.0, 2.0), margin)
            };
            let q = spd(n, &rng.vec(n * n, -1.0, 1.0));
            let sol = solve_lyapunov(&a, &q).unwrap();
            worst64 = worst64.max(rel_residual(&a, &sol.p, &q));
            iters = iters.max(sol.iterations);
            let s32 = solve_lyapunov(&to_f32(&a), &to_f32(&q)).unwrap();
            worst32 = worst32.max(f64::from(s32.residual));
        }
        std::println!(
            "n={n}: max rel residual f64 {worst64:.2e}, f32 {worst32:.2e}, max iterations {iters}"
        );
        assert!(worst64 <= 1e-10);
        assert!(worst32 <= 1e-4);
    }
}
