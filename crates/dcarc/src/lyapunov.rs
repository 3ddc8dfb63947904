//! Continuous-time Lyapunov equation and Hurwitz test (docs/theory.md §4, paper eq. (30)).
//!
//! Given a square matrix `A ∈ ℝⁿˣⁿ` and a symmetric positive definite `Q`, the
//! Lyapunov equation
//!
//! ```text
//!     Aᵀ P + P A = −Q                                                    (30)
//! ```
//!
//! has a unique solution `P` for every `Q` iff `λᵢ(A) + λⱼ(A) ≠ 0` for all
//! eigenvalue pairs, and (Lyapunov's theorem) `A` is Hurwitz — every eigenvalue
//! has `Re λ < 0` — iff that solution is symmetric positive definite for one
//! (hence every) `Q ≻ 0`. Then `P = ∫₀^∞ e^{Aᵀt} Q e^{At} dt`.
//!
//! # Method: matrix sign-function iteration (Roberts 1971, Byers 1987)
//!
//! Everything works on `n×n` matrices only (no Kronecker product, no
//! allocation beyond the `OMatrix<T, D, D>` values themselves), so the module
//! is `no_std` with `Const<N>` sizes and works unchanged with `Dyn` when
//! nalgebra's `alloc`/`std` feature is on.
//!
//! If `P` solves `AᵀP + PA = −Q`, then multiplying by `A⁻ᵀ` on the left and
//! `A⁻¹` on the right shows that the same `P` solves
//! `(A⁻¹)ᵀP + PA⁻¹ = −A⁻ᵀQA⁻¹`; averaging the two equations (after scaling
//! `A, Q` by `c > 0`, which also leaves `P` unchanged) gives the iteration
//!
//! ```text
//!     A₀ = A,  Q₀ = Q,
//!     A_{k+1} = ½ (c_k A_k + c_k⁻¹ A_k⁻¹),
//!     Q_{k+1} = ½ (c_k Q_k + c_k⁻¹ A_k⁻ᵀ Q_k A_k⁻¹),
//! ```
//!
//! with `A_{k+1}ᵀ P + P A_{k+1} = −Q_{k+1}` for every `k`. `A_k` is Newton's
//! iteration for the matrix sign function, `A_k → sign(A)`, which equals `−I`
//! **iff** every eigenvalue of `A` lies in the open left half plane. In the
//! limit `−2P = −Q_∞`, i.e. `P = Q_∞ / 2`. The determinant scaling
//! `c_k = |det A_k|^{−1/n}` (Byers) makes the early iterations fast; it is
//! switched off once the relative step `‖A_{k+1} − A_k‖_F / ‖A_{k+1}‖_F`
//! drops below `10⁻²` so that the final quadratic convergence is unaffected.
//!
//! After convergence `P` is symmetrised, the relative residual
//! `‖AᵀP + PA + Q‖_F / ‖Q‖_F` is computed against the **original** `A` and
//! `Q`, and if it exceeds `max(10⁻¹², 64 ε)` up to two steps of iterative
//! refinement are made: `R = AᵀP + PA + Q`, solve `AᵀE + EA = −R` with the
//! same iteration, `P ← P + E` (kept only if the residual decreases).
//!
//! Inverses are computed by Gauss–Jordan elimination with partial pivoting,
//! which also yields `log|det A_k| = Σ log|pivot|` for the scaling without
//! overflow. A pivot `|u| ≤ n ε max|A_k|` is treated as singular.
//!
//! # Why a hand-written Jacobi eigenvalue routine
//!
//! nalgebra's `symmetric_eigenvalues` requires `D: DimSub<U1>` plus
//! `Allocator<DimDiff<D, U1>>` bounds. For `Const<N>` these are only
//! satisfied through typenum conversions and for `Dyn(0)` the subtraction
//! `0 − 1` underflows, so the bounds would leak into this public API and the
//! 0×0 case would panic. [`symmetric_extreme_eigenvalues`] therefore uses a
//! small cyclic Jacobi method, which needs only `Allocator<D, D>` and is very
//! accurate (also in the relative sense for small eigenvalues of s.p.d.
//! matrices) at the small sizes used here.

use nalgebra::allocator::Allocator;
use nalgebra::{convert, DefaultAllocator, Dim, OMatrix, RealField};

/// Maximum number of sign-function iterations per solve. With determinant
/// scaling a Hurwitz matrix whose eigenvalues satisfy `|Re λ| ≥ δ |λ|`
/// converges in about `log₂(1/δ) + 6` iterations, so 100 is only reached when
/// eigenvalues lie on (or within rounding of) the imaginary axis.
const MAX_SIGN_ITERATIONS: usize = 100;

/// Maximum number of iterative-refinement steps after the first solve.
const MAX_REFINEMENT_STEPS: usize = 2;

/// Maximum number of cyclic Jacobi sweeps (convergence is quadratic; ~6–10
/// sweeps are typical for n ≤ 10).
const MAX_JACOBI_SWEEPS: usize = 64;

/// Solution of `Aᵀ P + P A = −Q` (paper eq. (30)).
///
/// Invariants when returned by [`solve_lyapunov`]: `p` is exactly symmetric,
/// `lambda_min > 0` (so `p` is positive definite), `residual ≤ √ε`.
#[derive(Debug, Clone, PartialEq)]
pub struct LyapunovSolution<T: RealField, D: Dim>
where
    DefaultAllocator: Allocator<D, D>,
{
    /// The solution `P = Pᵀ ≻ 0` of `AᵀP + PA = −Q_s`, `Q_s = (Q + Qᵀ)/2`.
    pub p: OMatrix<T, D, D>,
    /// Relative residual `‖AᵀP + PA + Q_s‖_F / ‖Q_s‖_F`, evaluated with the
    /// original `A` and `Q` (for symmetric `Q`, `Q_s = Q`). It is `0` for the
    /// 0×0 problem.
    pub residual: T,
    /// Smallest eigenvalue `λ_min(P) > 0` (`+∞` for the 0×0 problem: the
    /// minimum over an empty spectrum).
    pub lambda_min: T,
    /// Largest eigenvalue `λ_max(P) = ‖P‖₂` (`0` for the 0×0 problem: the
    /// norm of the zero operator on `ℝ⁰`). With these conventions
    /// `λ_V = min{(λ_min(Q) − k_Q)/λ_max(P), 2k}` (38) evaluates to `2k`.
    pub lambda_max: T,
    /// Total number of sign-function iterations, including those of the
    /// refinement solves (`0` for the 0×0 problem).
    pub iterations: usize,
}

/// Why the sign-function iteration shows that `A` is **not** Hurwitz.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum HurwitzEvidence<T> {
    /// The iteration converged to an involution `S = sign(A) ≠ −I`.
    /// `sign(A)` has eigenvalue `−1` for every eigenvalue of `A` with
    /// `Re λ < 0` and `+1` for every one with `Re λ > 0`, so
    /// `count = (n + tr S)/2` eigenvalues of `A` have positive real part.
    /// (Eigenvalues within rounding of the imaginary axis are pushed to an
    /// arbitrary side by the iteration and may be counted here.)
    UnstableEigenvalues {
        /// Number of eigenvalues of `A` with `Re λ > 0` (rounded `(n + tr S)/2`, ≥ 1).
        count: usize,
        /// `‖S + I‖_F`, which is `≥ 2` for any involution `S ≠ −I`.
        sign_defect: T,
    },
    /// An iterate `A_k` (`k ≥ 1`) is numerically singular. Since
    /// `½(cz + 1/(cz)) = 0` iff `cz = ±i`, this only happens when `A` has a
    /// purely imaginary eigenvalue (the iteration maps the imaginary axis
    /// into itself).
    ImaginaryAxisEigenvalue {
        /// Index `k` of the singular iterate.
        iteration: usize,
    },
    /// No convergence within the iteration limit: eigenvalues on or within
    /// rounding of the imaginary axis (on the axis the scalar iteration is
    /// chaotic and never converges).
    NoSignConvergence {
        /// Iterations performed.
        iterations: usize,
        /// Last relative step `‖A_{k+1} − A_k‖_F / ‖A_{k+1}‖_F`.
        last_step: T,
    },
}

/// Failure of [`solve_lyapunov`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum LyapunovError<T> {
    /// `A` is not square, or `Q` does not have the shape of `A`
    /// (only possible with `Dyn` dimensions).
    NotSquare,
    /// `A` is not Hurwitz: the sign iteration did not converge to `−I`.
    NotHurwitz {
        /// What the sign iteration showed.
        evidence: HurwitzEvidence<T>,
    },
    /// `A` itself is numerically singular (largest-magnitude pivot
    /// `≤ n ε max|Aᵢⱼ|`): an eigenvalue at (or within rounding of) `0`, so
    /// `A` is not Hurwitz.
    Singular,
    /// The iteration reached `−I` but the relative residual
    /// `‖AᵀP + PA + Q‖_F/‖Q‖_F` stays above `√ε` after refinement
    /// (extremely ill-conditioned problem). Typical cause: eigenvalues on or
    /// within rounding of the imaginary axis, which rounding pushed into the
    /// left half plane so that `A_k → −I`, while `AᵀP + PA = −Q` is
    /// (numerically) singular because `λ + λ̄ ≈ 0`. `A` is then not
    /// certified Hurwitz ([`is_hurwitz`] returns `false`).
    NoConvergence {
        /// Total sign-function iterations performed.
        iterations: usize,
        /// Best relative residual reached.
        residual: T,
    },
    /// `P` was computed (small residual) but is not positive definite:
    /// `λ_min(P) ≤ 0` (happens when `Q` is not positive definite).
    NotPositiveDefinite {
        /// Smallest eigenvalue of the computed `P`.
        lambda_min: T,
    },
    /// `A` or `Q` contains NaN/∞, or an iterate overflowed.
    NonFinite,
}

/// Solves the Lyapunov equation `AᵀP + PA = −Q` (paper eq. (30)) for a
/// Hurwitz `A` and symmetric positive definite `Q`.
///
/// Only the symmetric part `Q_s = (Q + Qᵀ)/2` of `Q` is used: `AᵀP + PA` is
/// symmetric for symmetric `P`, and `xᵀQx = xᵀQ_s x`, so the Lyapunov
/// argument `V̇ = −xᵀQx` is unchanged.
///
/// Method: scaled matrix sign-function iteration (see the module docs),
/// `P = Q_∞/2`, symmetrisation, residual against the original `A, Q`, up to
/// two steps of iterative refinement, then a positive-definiteness check via
/// the Jacobi eigenvalues of `P`. A successful result is a numerical
/// Lyapunov certificate that `A` is Hurwitz when `Q ≻ 0`.
///
/// The 0×0 problem (`Dyn(0)`) returns `Ok` with an empty `P`,
/// `residual = 0`, `lambda_min = +∞`, `lambda_max = 0`, `iterations = 0`
/// (`A` has no eigenvalues, so it is vacuously Hurwitz).
///
/// Errors, in the order they are checked: [`LyapunovError::NotSquare`],
/// [`LyapunovError::NonFinite`] (inputs), [`LyapunovError::Singular`],
/// [`LyapunovError::NotHurwitz`], [`LyapunovError::NonFinite`] (overflow),
/// [`LyapunovError::NoConvergence`], [`LyapunovError::NotPositiveDefinite`].
/// Never panics.
pub fn solve_lyapunov<T: RealField + Copy, D: Dim>(
    a: &OMatrix<T, D, D>,
    q: &OMatrix<T, D, D>,
) -> Result<LyapunovSolution<T, D>, LyapunovError<T>>
where
    DefaultAllocator: Allocator<D, D>,
{
    let n = a.nrows();
    if a.ncols() != n || q.nrows() != n || q.ncols() != n {
        return Err(LyapunovError::NotSquare);
    }
    if !all_finite(a) || !all_finite(q) {
        return Err(LyapunovError::NonFinite);
    }
    if n == 0 {
        return Ok(LyapunovSolution {
            p: q.clone(),
            residual: T::zero(),
            lambda_min: convert(f64::INFINITY),
            lambda_max: T::zero(),
            iterations: 0,
        });
    }

    let eps = T::default_epsilon();
    let qs = symmetrize(q);
    let q_norm = qs.norm();

    let (mut p, mut iterations) = sign_solve(a, &qs)?;
    let mut res = residual_matrix(a, &p, &qs);
    let mut rel = relative(res.norm(), q_norm);

    let refine_threshold = convert::<f64, T>(1e-12).max(eps * convert::<f64, T>(64.0));
    let mut steps = 0;
    while rel > refine_threshold && steps < MAX_REFINEMENT_STEPS {
        steps += 1;
        let (e, it) = match sign_solve(a, &res) {
            Ok(x) => x,
            Err(_) => break,
        };
        iterations += it;
        let candidate = symmetrize(&(&p + &e));
        let cand_res = residual_matrix(a, &candidate, &qs);
        let cand_rel = relative(cand_res.norm(), q_norm);
        if !lt(cand_rel, rel) {
            break;
        }
        p = candidate;
        res = cand_res;
        rel = cand_rel;
    }

    if !all_finite(&p) || !rel.is_finite() {
        return Err(LyapunovError::NonFinite);
    }
    if rel > eps.sqrt() {
        return Err(LyapunovError::NoConvergence {
            iterations,
            residual: rel,
        });
    }
    let (lambda_min, lambda_max) = symmetric_extreme_eigenvalues(&p);
    if !lt(T::zero(), lambda_min) {
        return Err(LyapunovError::NotPositiveDefinite { lambda_min });
    }
    Ok(LyapunovSolution {
        p,
        residual: rel,
        lambda_min,
        lambda_max,
        iterations,
    })
}

/// `true` iff every eigenvalue of `A` has negative real part.
///
/// Decided by Lyapunov's theorem with a numerical certificate:
/// `A` is Hurwitz iff `AᵀP + PA = −I` has a solution `P ≻ 0`. The function
/// runs [`solve_lyapunov`] with `Q = I`, which requires
/// 1. the scaled sign iteration to converge to `−I` (`sign(A) = −I` is an
///    exact characterisation of "all eigenvalues in the open left half
///    plane"; a singular `A` or iterate, i.e. an eigenvalue at `0` or on the
///    imaginary axis, and non-convergence are rejected),
/// 2. the computed `P` to have `λ_min(P) > 0`, and
/// 3. the residual `R = AᵀP + PA + I` to satisfy `‖R‖₂ ≤ ‖R‖_F < ½`, so that
///    `AᵀP + PA = −I + R ≺ 0` — with `P ≻ 0` this certifies stability even
///    though `P` is only approximate.
///
/// Non-square or non-finite `A` gives `false`; the 0×0 matrix gives `true`
/// (empty spectrum). Never panics.
pub fn is_hurwitz<T: RealField + Copy, D: Dim>(a: &OMatrix<T, D, D>) -> bool
where
    DefaultAllocator: Allocator<D, D>,
{
    let (r, c) = a.shape_generic();
    if r.value() != c.value() {
        return false;
    }
    let id = OMatrix::<T, D, D>::identity_generic(r, c);
    match solve_lyapunov(a, &id) {
        // residual is relative to ‖I‖_F = √n; require ‖R‖_F = residual·√n < ½.
        Ok(sol) => {
            let n: T = convert(r.value() as f64);
            sol.residual * n.sqrt() < convert(0.5)
        }
        Err(_) => false,
    }
}

/// Extreme eigenvalues `(λ_min, λ_max)` of a symmetric matrix.
///
/// Uses the symmetric part `(M + Mᵀ)/2` (so for symmetric input exactly `M`)
/// and cyclic Jacobi rotations `M ← JᵀMJ`, each annihilating one
/// off-diagonal pair with the stable rotation
/// `θ = (m_qq − m_pp)/(2m_pq)`, `t = sgn θ/(|θ| + √(θ²+1))`,
/// `c = 1/√(t²+1)`, `s = tc`, until `off(M) = (Σ_{i≠j} m_ij²)^{1/2} ≤
/// ε ‖M‖_F` (at most 64 sweeps). The eigenvalues are then the diagonal.
/// See the module docs for why nalgebra's `symmetric_eigenvalues` is not used.
///
/// Conventions: 0×0 ⇒ `(+∞, 0)` (see [`LyapunovSolution`]); non-square or
/// non-finite input ⇒ `(NaN, NaN)`. Never panics.
pub fn symmetric_extreme_eigenvalues<T: RealField + Copy, D: Dim>(m: &OMatrix<T, D, D>) -> (T, T)
where
    DefaultAllocator: Allocator<D, D>,
{
    let n = m.nrows();
    if m.ncols() != n || !all_finite(m) {
        let nan: T = convert(f64::NAN);
        return (nan, nan);
    }
    if n == 0 {
        return (convert(f64::INFINITY), T::zero());
    }
    let mut s = symmetrize(m);
    let eps = T::default_epsilon();
    let two: T = convert(2.0);
    let big_theta = T::one() / eps.sqrt();
    for _ in 0..MAX_JACOBI_SWEEPS {
        let fro = s.norm();
        let off = off_diagonal_norm(&s);
        if !lt(eps * fro, off) {
            break;
        }
        for p in 0..n {
            for q in (p + 1)..n {
                let apq = s[(p, q)];
                if apq == T::zero() {
                    continue;
                }
                let theta = (s[(q, q)] - s[(p, p)]) / (two * apq);
                let t = if theta.abs() > big_theta {
                    // t ≈ 1/(2θ) avoids overflow of θ².
                    T::one() / (two * theta)
                } else {
                    let sgn = if theta < T::zero() {
                        -T::one()
                    } else {
                        T::one()
                    };
                    sgn / (theta.abs() + (theta * theta + T::one()).sqrt())
                };
                let c = T::one() / (t * t + T::one()).sqrt();
                let sn = t * c;
                rotate(&mut s, p, q, c, sn);
            }
        }
    }
    let mut lo = s[(0, 0)];
    let mut hi = lo;
    for i in 1..n {
        lo = lo.min(s[(i, i)]);
        hi = hi.max(s[(i, i)]);
    }
    (lo, hi)
}

/// `M ← JᵀMJ` for the Jacobi rotation `J` with `J_pp = J_qq = c`,
/// `J_pq = s`, `J_qp = −s`; then sets `m_pq = m_qp = 0` exactly.
fn rotate<T: RealField + Copy, D: Dim>(m: &mut OMatrix<T, D, D>, p: usize, q: usize, c: T, s: T)
where
    DefaultAllocator: Allocator<D, D>,
{
    let n = m.nrows();
    for k in 0..n {
        let mkp = m[(k, p)];
        let mkq = m[(k, q)];
        m[(k, p)] = c * mkp - s * mkq;
        m[(k, q)] = s * mkp + c * mkq;
    }
    for k in 0..n {
        let mpk = m[(p, k)];
        let mqk = m[(q, k)];
        m[(p, k)] = c * mpk - s * mqk;
        m[(q, k)] = s * mpk + c * mqk;
    }
    m[(p, q)] = T::zero();
    m[(q, p)] = T::zero();
}

/// `(Σ_{i≠j} m_ij²)^{1/2}`.
fn off_diagonal_norm<T: RealField + Copy, D: Dim>(m: &OMatrix<T, D, D>) -> T
where
    DefaultAllocator: Allocator<D, D>,
{
    let mut acc = T::zero();
    for ((i, j), v) in (0..m.ncols())
        .flat_map(|j| (0..m.nrows()).map(move |i| (i, j)))
        .zip(m.iter())
    {
        if i != j {
            acc += *v * *v;
        }
    }
    acc.sqrt()
}

/// `Ok((X, iterations))` of [`sign_solve`].
type SignResult<T, D> = Result<(OMatrix<T, D, D>, usize), LyapunovError<T>>;

/// Scaled sign-function iteration for `AᵀX + XA = −Q` (square, finite,
/// `n ≥ 1` inputs). Returns the symmetrised `X = Q_∞/2` and the iteration
/// count.
fn sign_solve<T: RealField + Copy, D: Dim>(
    a: &OMatrix<T, D, D>,
    q: &OMatrix<T, D, D>,
) -> SignResult<T, D>
where
    DefaultAllocator: Allocator<D, D>,
{
    let n = a.nrows();
    let nt: T = convert(n as f64);
    let half: T = convert(0.5);
    let eps = T::default_epsilon();
    let tol = nt * eps * convert::<f64, T>(10.0);
    let sqrt_tol = tol.sqrt();
    let scaling_off: T = convert(1e-2);

    let mut ak = a.clone();
    let mut qk = q.clone();
    let mut scaling = true;
    let mut near = 0usize;
    let mut step = T::max_value().unwrap_or_else(T::one);
    let mut converged = false;
    let mut iterations = 0usize;

    while iterations < MAX_SIGN_ITERATIONS {
        let (inv, log_abs_det) = match invert_with_log_det(&ak) {
            Some(x) => x,
            None => {
                return Err(if iterations == 0 {
                    LyapunovError::Singular
                } else {
                    LyapunovError::NotHurwitz {
                        evidence: HurwitzEvidence::ImaginaryAxisEigenvalue {
                            iteration: iterations,
                        },
                    }
                });
            }
        };
        let mut c = if scaling {
            (-log_abs_det / nt).exp()
        } else {
            T::one()
        };
        if !(c.is_finite() && c > T::zero()) {
            c = T::one();
        }
        let a_next = (&ak * c + &inv / c) * half;
        let inv_t = inv.transpose();
        let q_next = symmetrize(&((&qk * c + inv_t * &qk * &inv / c) * half));
        if !all_finite(&a_next) || !all_finite(&q_next) {
            return Err(LyapunovError::NonFinite);
        }
        let next_norm = a_next.norm();
        step = (&a_next - &ak).norm() / next_norm;
        ak = a_next;
        qk = q_next;
        iterations += 1;
        if step <= scaling_off {
            scaling = false;
        }
        if step <= tol {
            converged = true;
            break;
        }
        if step <= sqrt_tol {
            // Quadratic convergence: the next step should be ≤ tol. Allow two
            // more iterations for rounding-level stagnation.
            near += 1;
            if near >= 3 {
                converged = true;
                break;
            }
        }
    }
    if !converged {
        return Err(LyapunovError::NotHurwitz {
            evidence: HurwitzEvidence::NoSignConvergence {
                iterations,
                last_step: step,
            },
        });
    }

    // ak ≈ sign(A); Hurwitz iff sign(A) = −I. Any involution S ≠ −I has
    // ‖S + I‖_F ≥ ‖S + I‖₂ ≥ 2, so the threshold 1 cleanly separates.
    let mut defect_m = ak.clone();
    let mut trace = T::zero();
    for i in 0..n {
        defect_m[(i, i)] += T::one();
        trace += ak[(i, i)];
    }
    let defect = defect_m.norm();
    if !lt(defect, T::one()) {
        let k = ((nt + trace) * half).round();
        let mut count = if k > T::zero() {
            // k is an integer-valued T in [0, n] up to rounding.
            let mut c = 0usize;
            while c < n && convert::<f64, T>((c + 1) as f64) <= k {
                c += 1;
            }
            c
        } else {
            0
        };
        if count == 0 {
            count = 1;
        }
        return Err(LyapunovError::NotHurwitz {
            evidence: HurwitzEvidence::UnstableEigenvalues {
                count,
                sign_defect: defect,
            },
        });
    }
    Ok((qk * half, iterations))
}

/// Inverse by Gauss–Jordan elimination with partial pivoting, together with
/// `log|det M| = Σ log|pivot|`. `None` if a pivot is `≤ n ε max|m_ij|`
/// (numerically singular) or NaN.
fn invert_with_log_det<T: RealField + Copy, D: Dim>(
    m: &OMatrix<T, D, D>,
) -> Option<(OMatrix<T, D, D>, T)>
where
    DefaultAllocator: Allocator<D, D>,
{
    let (r, c) = m.shape_generic();
    let n = r.value();
    let mut w = m.clone();
    let mut inv = OMatrix::<T, D, D>::identity_generic(r, c);
    let scale = max_abs(m);
    let threshold = convert::<f64, T>(n as f64) * T::default_epsilon() * scale;
    let mut log_det = T::zero();
    for col in 0..n {
        let mut piv = col;
        let mut best = w[(col, col)].abs();
        for row in (col + 1)..n {
            let v = w[(row, col)].abs();
            if v > best {
                best = v;
                piv = row;
            }
        }
        if !lt(threshold, best) {
            return None;
        }
        if piv != col {
            w.swap_rows(piv, col);
            inv.swap_rows(piv, col);
        }
        log_det += best.ln();
        let pinv = T::one() / w[(col, col)];
        for j in 0..n {
            w[(col, j)] *= pinv;
            inv[(col, j)] *= pinv;
        }
        for row in 0..n {
            if row == col {
                continue;
            }
            let f = w[(row, col)];
            if f == T::zero() {
                continue;
            }
            for j in 0..n {
                let wc = w[(col, j)];
                let ic = inv[(col, j)];
                w[(row, j)] -= f * wc;
                inv[(row, j)] -= f * ic;
            }
        }
    }
    Some((inv, log_det))
}

/// `AᵀP + PA + Q`.
fn residual_matrix<T: RealField + Copy, D: Dim>(
    a: &OMatrix<T, D, D>,
    p: &OMatrix<T, D, D>,
    q: &OMatrix<T, D, D>,
) -> OMatrix<T, D, D>
where
    DefaultAllocator: Allocator<D, D>,
{
    a.tr_mul(p) + p * a + q
}

/// `num/den`, or `num` when `den = 0`.
fn relative<T: RealField + Copy>(num: T, den: T) -> T {
    if den > T::zero() {
        num / den
    } else {
        num
    }
}

/// `(M + Mᵀ)/2` for a square `M`.
fn symmetrize<T: RealField + Copy, D: Dim>(m: &OMatrix<T, D, D>) -> OMatrix<T, D, D>
where
    DefaultAllocator: Allocator<D, D>,
{
    (m + m.transpose()) * convert::<f64, T>(0.5)
}

/// `a < b`; `false` if either is NaN (so `!lt(..)` also catches NaN).
fn lt<T: PartialOrd>(a: T, b: T) -> bool {
    a < b
}

/// Every entry finite.
fn all_finite<T: RealField + Copy, D: Dim>(m: &OMatrix<T, D, D>) -> bool
where
    DefaultAllocator: Allocator<D, D>,
{
    m.iter().all(|v| v.is_finite())
}

/// `max |m_ij|` (0 for an empty matrix).
fn max_abs<T: RealField + Copy, D: Dim>(m: &OMatrix<T, D, D>) -> T
where
    DefaultAllocator: Allocator<D, D>,
{
    m.iter().fold(T::zero(), |acc, v| acc.max(v.abs()))
}

#[cfg(test)]
mod tests {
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
}
