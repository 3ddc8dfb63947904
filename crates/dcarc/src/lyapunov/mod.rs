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
mod tests;
