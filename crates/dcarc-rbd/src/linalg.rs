//! Solves and eigenvalues of small symmetric matrices — the joint-space inertia matrix
//! `M(q)` (P1) — by nalgebra's decompositions on the stack: `no_std`, allocation-free,
//! generic over the scalar.
//!
//! Matrices are column-major slices of a run-time size `n` (entry `(i, j)` at `i + n j`);
//! only their lower triangle is read. Each call copies the matrix into an `SMatrix` of that
//! size, chosen by a `match` on `n` up to [`MAX_FIXED`]: a fixed-size decomposition costs what
//! its size costs, so one `N × N` matrix for every `n ≤ N` would make a 2-joint arm in a
//! `DChain` pay for 8 joints (BENCHMARKS §6, "Linear algebra").

use dcarc::scalar::c;
use dcarc::Real;
use nalgebra::{Cholesky, SMatrix, SVector, SymmetricEigen};

/// The largest size with its own fixed-size path (the capacity of [`DChain`](crate::DChain)).
pub const MAX_FIXED: usize = 8;

/// Most iterations of the implicit QR sweeps of [`eigen_range`] before it gives up.
const MAX_ITERATIONS: usize = 1000;

/// A Cholesky pivot that is not positive and finite: where the factorisation `M = L Lᵀ`
/// stopped.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pivot<T> {
    /// The 0-based row and column `j`.
    pub index: usize,
    /// The pivot `M_jj − Σ_{k<j} L_jk²`.
    pub value: T,
}

/// `$body` with the constant `$k` equal to the run-time size `$n` for `$n` in
/// `1..=MAX_FIXED`, else `$other` (nalgebra's eigen-solver needs sizes with a type-level
/// `n − 1`, which a generic `const K` does not give; the literals do).
macro_rules! with_size {
    ($n:expr, $k:ident => $body:expr, _ => $other:expr) => {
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
            _ => $other,
        }
    };
}

/// Solves `M x = b` in place (`b ← x`) by nalgebra's Cholesky factorisation `M = L Lᵀ`, then
/// `L y = b`, `Lᵀ x = y`. `m` is `n × n` (`n ≤ max(N, MAX_FIXED)`); sizes above
/// [`MAX_FIXED`] factor the `N × N` matrix with `M` in its leading block and the identity in
/// the rest. Refuses, with the first failing [`Pivot`], an `M` that is not positive definite
/// or not finite (`b` is then unchanged).
///
/// # Panics
/// If `n > max(N, MAX_FIXED)` or a slice is shorter than `n × n`, `n`.
pub fn cholesky_solve<T: Real, const N: usize>(
    m: &[T],
    b: &mut [T],
    n: usize,
) -> Result<(), Pivot<T>> {
    with_size!(n, K => solve_in::<T, K>(m, b, n), _ => solve_in::<T, N>(m, b, n))
}

/// [`cholesky_solve`] in a `K × K` matrix (`n ≤ K`): `M` in the leading `n × n` block, the
/// identity in the rest, `b` padded with zeros, so that the leading block of the factor and
/// the leading `n` entries of the solution are those of `M` alone.
fn solve_in<T: Real, const K: usize>(m: &[T], b: &mut [T], n: usize) -> Result<(), Pivot<T>> {
    assert!(n <= K, "cholesky_solve: {n} × {n} does not fit {K} × {K}");
    let a = if n == K {
        SMatrix::<T, K, K>::from_column_slice(&m[..K * K])
    } else {
        let mut a = SMatrix::<T, K, K>::identity();
        for j in 0..n {
            for i in j..n {
                a[(i, j)] = m[i + n * j];
            }
        }
        a
    };
    // Unchecked: the square root of a pivot that is not positive is NaN (or 0, or ∞ for an
    // infinite one), which the diagonal below shows; nalgebra's checked `new` would not say
    // which pivot failed.
    let chol = Cholesky::new_unchecked(a);
    let l = chol.l_dirty();
    if let Some(j) = (0..n).find(|&j| !(l[(j, j)] > T::zero() && l[(j, j)].is_finite())) {
        // The pivot as the factorisation formed it: M_jj − L_j0² − … − L_j,j−1².
        let mut d = m[j + n * j];
        for k in 0..j {
            d -= l[(j, k)] * l[(j, k)];
        }
        return Err(Pivot { index: j, value: d });
    }
    let mut x = SVector::<T, K>::zeros();
    x.as_mut_slice()[..n].copy_from_slice(&b[..n]);
    chol.solve_mut(&mut x);
    b[..n].copy_from_slice(&x.as_slice()[..n]);
    Ok(())
}

/// `(λ_min, λ_max)` of the symmetric `n × n` matrix `m` (`n` in `1..=MAX_FIXED`) by
/// nalgebra's [`SymmetricEigen`] (Householder tridiagonalisation, then implicit QR sweeps with
/// Wilkinson shifts), at most 1000 sweeps. NaN for a matrix with a non-finite entry or
/// without convergence.
///
/// # Panics
/// If `n` is 0 or above [`MAX_FIXED`], or `m` is shorter than `n × n`.
pub fn eigen_range<T: Real>(m: &[T], n: usize) -> (T, T) {
    let nan = (c::<T>(f64::NAN), c::<T>(f64::NAN));
    if m[..n * n].iter().any(|v| !v.is_finite()) {
        return nan;
    }
    // `try_new` (it also forms the eigenvectors) rather than `symmetric_eigenvalues`, whose
    // sweeps have no bound.
    with_size!(n, K => {
        let a = SMatrix::<T, K, K>::from_column_slice(&m[..K * K]);
        match SymmetricEigen::try_new(a, T::default_epsilon(), MAX_ITERATIONS) {
            Some(e) => (e.eigenvalues.min(), e.eigenvalues.max()),
            None => nan,
        }
    }, _ => panic!("eigen_range: size {n} is not in 1..={MAX_FIXED}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A symmetric positive definite `n × n` matrix with entries of mixed size.
    fn spd(n: usize) -> [f64; 100] {
        let mut b = [0.0; 100];
        for j in 0..n {
            for i in 0..n {
                b[i + n * j] = ((i * 7 + j * 3) % 5) as f64 - 2.0 + if i == j { 0.5 } else { 0.0 };
            }
        }
        // M = B Bᵀ + I
        let mut m = [0.0; 100];
        for j in 0..n {
            for i in 0..n {
                let mut s = if i == j { 1.0 } else { 0.0 };
                for k in 0..n {
                    s += b[i + n * k] * b[j + n * k];
                }
                m[i + n * j] = s;
            }
        }
        m
    }

    #[test]
    fn cholesky_solve_solves_every_size() {
        for n in 1..=10 {
            let m = spd(n);
            let x: [f64; 10] = core::array::from_fn(|i| 1.0 - 0.3 * i as f64);
            let mut b = [0.0; 10];
            for i in 0..n {
                b[i] = (0..n).map(|k| m[i + n * k] * x[k]).sum();
            }
            cholesky_solve::<f64, 10>(&m[..n * n], &mut b[..n], n).unwrap();
            for i in 0..n {
                assert!((b[i] - x[i]).abs() < 1e-9, "n = {n}: {b:?} against {x:?}");
            }
        }
    }

    #[test]
    fn cholesky_solve_names_the_failing_pivot() {
        // [[1, 2], [2, 1]]: pivot 2 is 1 − 2² = −3.
        let mut b = [1.0, 1.0];
        let err = cholesky_solve::<f64, 2>(&[1.0, 2.0, 2.0, 1.0], &mut b, 2).unwrap_err();
        assert_eq!(
            err,
            Pivot {
                index: 1,
                value: -3.0
            }
        );
        assert_eq!(b, [1.0, 1.0]);
        let err = cholesky_solve::<f64, 2>(&[0.0, 0.0, 0.0, 1.0], &mut b, 2).unwrap_err();
        assert_eq!(
            err,
            Pivot {
                index: 0,
                value: 0.0
            }
        );
        let err = cholesky_solve::<f64, 2>(&[f64::NAN, 0.0, 0.0, 1.0], &mut b, 2).unwrap_err();
        assert!(err.index == 0 && err.value.is_nan());
        let err = cholesky_solve::<f64, 2>(&[f64::INFINITY, 0.0, 0.0, 1.0], &mut b, 2);
        assert_eq!(err.unwrap_err().index, 0);
    }

    #[test]
    fn eigen_range_of_known_spectra() {
        assert_eq!(eigen_range(&[2.0, 0.0, 0.0, -1.0], 2), (-1.0, 2.0));
        let (lo, hi) = eigen_range::<f64>(&[2.0, 1.0, 1.0, 2.0], 2);
        assert!((lo - 1.0).abs() < 1e-15 && (hi - 3.0).abs() < 1e-15);
        assert!(eigen_range(&[f64::NAN, 0.0, 0.0, 1.0], 2).0.is_nan());
        for n in 1..=MAX_FIXED {
            let m = spd(n);
            let (lo, hi) = eigen_range(&m[..n * n], n);
            // Gershgorin bounds and λ_min ≥ 1 (M = B Bᵀ + I).
            let gersh = (0..n)
                .map(|i| (0..n).map(|k| m[i + n * k].abs()).sum::<f64>())
                .fold(0.0, f64::max);
            assert!(
                lo >= 1.0 - 1e-12 && lo <= hi && hi <= gersh + 1e-12,
                "n = {n}"
            );
        }
    }
}
