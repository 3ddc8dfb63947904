//! The error system of (28)–(30): `A_ξ`, `B_ξ` of (29), the Lyapunov
//! equation (30) for `P_ξ`, and the constants of (32)–(34) ([`XiSystem`]).

use super::report::Conditions;
use crate::error::{DesignError, Param};
use crate::law::Compensator;
use crate::lyapunov::{solve_lyapunov, LyapunovError};
use crate::scalar::{to_f64, Real};
use nalgebra::{allocator::Allocator, DefaultAllocator, Dim, OMatrix, OVector, U1};

/// The error system of (28)–(30) and the constants of (32)–(34).
#[derive(Debug, Clone, PartialEq)]
pub struct XiSystem<T: Real, NX: Dim>
where
    DefaultAllocator: Allocator<NX, NX> + Allocator<NX>,
{
    /// `A_ξ` of (29).
    pub a_xi: OMatrix<T, NX, NX>,
    /// `B_ξ` of (29).
    pub b_xi: OVector<T, NX>,
    /// `Q_ξ`.
    pub q_xi: OMatrix<T, NX, NX>,
    /// `P_ξ`, the solution of (30).
    pub p_xi: OMatrix<T, NX, NX>,
    /// `‖A_ξᵀP_ξ + P_ξA_ξ + Q_ξ‖_F / ‖Q_ξ‖_F`.
    pub lyapunov_residual: T,
    /// λ_min(P_ξ).
    pub lambda_min_p: T,
    /// λ_max(P_ξ).
    pub lambda_max_p: T,
    /// λ_min(Q_ξ).
    pub lambda_min_q: T,
    /// k_Q used.
    pub k_q: T,
    /// `δ_ξ` of (32): `δ_φ,n`.
    pub delta_xi: T,
    /// `δ_xξ` of (32): `‖[δ_φ,1 … δ_φ,n−1]‖ + δ_φ,n ‖[C_c, L̄ᵀ]‖`.
    pub delta_x_xi: T,
}

impl<T: Real, NX: Dim> XiSystem<T, NX>
where
    DefaultAllocator: Allocator<NX, NX> + Allocator<NX>,
{
    /// `V_s = ½ x_ξᵀ P_ξ x_ξ + ½ ξ²` of (37), with `x_ξ = [x_c; e_1 … e_{n−1}]`
    /// given as its two parts.
    pub fn lyapunov_value(&self, x_c: &[T], e: &[T], xi: T) -> T {
        let nc = x_c.len();
        let nx = self.p_xi.nrows();
        let comp = |i: usize| if i < nc { x_c[i] } else { e[i - nc] };
        let mut v = T::zero();
        for i in 0..nx {
            for j in 0..nx {
                v += comp(i) * self.p_xi[(i, j)] * comp(j);
            }
        }
        crate::scalar::c::<T>(0.5) * (v + xi * xi)
    }
}

/// Builds `A_ξ` and `B_ξ` of (29) for `x_ξ = [x_c; e_1 … e_{n−1}]`:
///
/// ```text
///        ⎡ A_c    B_c s₁ᵀ ⎤        n ≥ 2:  B_ξ = [0 … 0 1]ᵀ
/// A_ξ =  ⎢ 0      S       ⎥        n = 1:  A_ξ = A_c − B_c C_c,  B_ξ = B_c
///        ⎣ −C_c   −L̄ᵀ     ⎦
/// ```
/// `n` is the plant order, `l_bar` has n − 1 entries, `nx` = n_c + n − 1.
pub fn xi_matrices<T: Real, NC: Dim, NX: Dim>(
    n: usize,
    l_bar: &[T],
    comp: &Compensator<T, NC>,
    nx: NX,
) -> (OMatrix<T, NX, NX>, OVector<T, NX>)
where
    DefaultAllocator: Allocator<NC> + Allocator<NC, NC> + Allocator<NX, NX> + Allocator<NX>,
{
    let nc = comp.len();
    let mut a = OMatrix::<T, NX, NX>::zeros_generic(nx, nx);
    let mut b = OVector::<T, NX>::zeros_generic(nx, U1);
    if n == 1 {
        for i in 0..nc {
            b[i] = comp.b[i];
            for j in 0..nc {
                a[(i, j)] = comp.a[(i, j)] - comp.b[i] * comp.c[j];
            }
        }
        return (a, b);
    }
    // Rows of x_c: ẋ_c = A_c x_c + B_c e_1.
    for i in 0..nc {
        for j in 0..nc {
            a[(i, j)] = comp.a[(i, j)];
        }
        a[(i, nc)] = comp.b[i];
    }
    // Rows of e_1 … e_{n−2}: ė_i = e_{i+1}.
    for i in 0..n.saturating_sub(2) {
        a[(nc + i, nc + i + 1)] = T::one();
    }
    // Row of e_{n−1}: ė_{n−1} = e_n = ξ − L̄ᵀē − C_c x_c.
    let last = nc + n - 2;
    for j in 0..nc {
        a[(last, j)] = -comp.c[j];
    }
    for j in 0..n - 1 {
        a[(last, nc + j)] = -l_bar[j];
    }
    b[last] = T::one();
    (a, b)
}

/// `P_ξ` of the Lyapunov equation (30) `A_ξᵀP_ξ + P_ξA_ξ = −Q_ξ` with what
/// the design reads off it: `(P_ξ, relative residual, λ_min(P_ξ), λ_max(P_ξ),
/// λ_min(Q_ξ))`. Records `Q_ξ` s.p.d., `A_ξ` Hurwitz, the residual and `P_ξ`
/// s.p.d. in `conds`; refuses a `Q_ξ` that is not s.p.d. and an `A_ξ` that is
/// not Hurwitz (naming a Gershgorin bound on its eigenvalues). An empty `x_ξ`
/// (`nx = 0`) gives an empty `P_ξ` and unit constants.
#[allow(clippy::type_complexity)]
pub(crate) fn solve_xi_lyapunov<T: Real, NX: Dim>(
    a_xi: &OMatrix<T, NX, NX>,
    q_xi: &OMatrix<T, NX, NX>,
    nx_dim: NX,
    conds: &mut Conditions,
) -> Result<(OMatrix<T, NX, NX>, T, T, T, T), DesignError>
where
    DefaultAllocator: Allocator<NX, NX> + Allocator<NX>,
{
    if nx_dim.value() == 0 {
        return Ok((
            OMatrix::<T, NX, NX>::zeros_generic(nx_dim, nx_dim),
            T::zero(),
            T::one(),
            T::one(),
            T::one(),
        ));
    }
    let (lq_min, _) = crate::lyapunov::symmetric_extreme_eigenvalues(q_xi);
    if !conds.check_ge(
        Param::QXi,
        "Q_xi symmetric positive definite: lambda_min(Q_xi) > 0",
        to_f64(lq_min),
        0.0,
        true,
    ) {
        return Err(conds.first_failure().unwrap_or(DesignError::Lyapunov {
            reason: "Q_xi",
            residual: 0.0,
        }));
    }
    let sol = solve_lyapunov(a_xi, q_xi).map_err(|e| match e {
        LyapunovError::NotHurwitz { .. } | LyapunovError::Singular => DesignError::NotHurwitz {
            gershgorin_bound: max_real_part_estimate(a_xi),
        },
        LyapunovError::NoConvergence { residual, .. } => DesignError::Lyapunov {
            reason: "no convergence",
            residual: to_f64(residual),
        },
        LyapunovError::NotPositiveDefinite { lambda_min } => DesignError::Lyapunov {
            reason: "P_xi not positive definite",
            residual: to_f64(lambda_min),
        },
        _ => DesignError::Lyapunov {
            reason: "invalid input",
            residual: f64::NAN,
        },
    })?;
    conds.check_ge(
        Param::LBar,
        "A_xi Hurwitz (29): Lyapunov equation (30) solvable with P_xi > 0",
        1.0,
        0.0,
        true,
    );
    conds.check_lt(
        Param::LBar,
        "(30) relative Lyapunov residual < 1e-8 (f64) / 1e-3 (f32)",
        to_f64(sol.residual),
        residual_limit::<T>(),
    );
    conds.check_ge(
        Param::LBar,
        "P_xi symmetric positive definite: lambda_min(P_xi) > 0",
        to_f64(sol.lambda_min),
        0.0,
        true,
    );
    Ok((sol.p, sol.residual, sol.lambda_min, sol.lambda_max, lq_min))
}

/// The largest relative residual of (30) the design accepts: 1e-8 in
/// `f64`, 1e-3 in `f32`.
fn residual_limit<T: Real>() -> f64 {
    if T::default_epsilon() > crate::scalar::c::<T>(1e-10) {
        1e-3
    } else {
        1e-8
    }
}

/// A cheap upper estimate of the largest real part of A's eigenvalues for the
/// error message (Gershgorin discs): `max_i (a_ii + Σ_{j≠i} |a_ij|)`.
fn max_real_part_estimate<T: Real, NX: Dim>(a: &OMatrix<T, NX, NX>) -> f64
where
    DefaultAllocator: Allocator<NX, NX>,
{
    let mut m = f64::NEG_INFINITY;
    for i in 0..a.nrows() {
        let mut r = to_f64(a[(i, i)]);
        for j in 0..a.ncols() {
            if j != i {
                r += to_f64(a[(i, j)].abs());
            }
        }
        m = m.max(r);
    }
    m
}
