//! The normal-form design of §4 (eqs. (22)–(38)): the checks of the spec,
//! the error system, the conditions (34) and the bound (38) of Theorem 3,
//! and the constants the law (33) uses at every step.

use super::gains::{resolve_k_s1, validate_gains};
use super::report::{Conditions, DesignReport};
use super::xi_system::{solve_xi_lyapunov, xi_matrices, XiSystem};
use crate::error::{DesignError, Param};
use crate::law::{Compensator, Controller, FaultInput, Gains, LawDims, LawParams, RegressorSource};
use crate::model::Model;
use crate::param::{AdaptationRate, ParamBox};
use crate::robust::robust_scale;
use crate::scalar::{to_f64, Real};
use nalgebra::{allocator::Allocator, DefaultAllocator, Dim, OMatrix, OVector, U1};

/// Inputs of the normal-form design (§4, eqs. (22)–(38)).
#[derive(Debug, Clone)]
pub struct NormalFormSpec<'a, T: Real, P: Dim, NC: Dim, NX: Dim>
where
    DefaultAllocator: Allocator<P> + Allocator<NC> + Allocator<NC, NC> + Allocator<NX, NX>,
{
    /// ARC (`Measured`) or DCARC (`Desired`).
    pub source: RegressorSource,
    /// θ_min, θ_max.
    pub theta_box: ParamBox<T, P>,
    /// Γ.
    pub gamma: AdaptationRate<T, P>,
    /// k, ε, k_s1, robust form, h.
    pub gains: Gains<T>,
    /// `L̄ = [l_1, …, l_{n−1}]` of eq. (25) (empty for n = 1).
    pub l_bar: &'a [T],
    /// The compensator (24) (`Compensator::none` for n_c = 0).
    pub compensator: Compensator<T, NC>,
    /// `Q_ξ` of (30), symmetric positive definite; `None` ⇒ identity.
    pub q_xi: Option<OMatrix<T, NX, NX>>,
    /// `k_Q` of (34), `0 < k_Q < λ_min(Q_ξ)`; `None` ⇒ `λ_min(Q_ξ)/2`.
    /// Checked but unused for ARC (`Measured`): without a φ̃ term there is no
    /// cross term for it to absorb, and (38) reads
    /// `λ_V = min{λ_min(Q_ξ)/λ_max(P_ξ), 2k}`.
    pub k_q: Option<T>,
    /// `δ_φ` of (23), `|φ̃ᵀθ| ≤ δ_φᵀ|e|`, n entries, a bound valid on the
    /// operating region (DCARC only; ARC has no φ̃ term and ignores it).
    pub delta_phi: &'a [T],
}

/// A designed normal-form controller (§4) with what it guarantees and its
/// error system.
#[derive(Debug, Clone)]
pub struct NormalFormDesign<T: Real, M, N: Dim, P: Dim, NC: Dim, NX: Dim>
where
    DefaultAllocator: LawDims<N, P, NC> + Allocator<NX, NX> + Allocator<NX>,
{
    /// The controller (law (33)).
    pub controller: Controller<T, M, N, P, NC>,
    /// The conditions checked and the bounds of Theorem 3.
    pub report: DesignReport,
    /// The error system of (28)–(30): `A_ξ`, `B_ξ`, `P_ξ`, and the constants of (32).
    pub xi: XiSystem<T, NX>,
}

/// Every entry of `v` finite, else the error naming the first that is not.
fn check_finite<T: Real>(param: Param, name: &'static str, v: &[T]) -> Result<(), DesignError> {
    for (i, &x) in v.iter().enumerate() {
        if !x.is_finite() {
            return Err(DesignError::InvalidValue {
                param,
                name,
                index: Some(i),
                value: to_f64(x),
                rule: "must be finite",
            });
        }
    }
    Ok(())
}

/// Designs the normal-form ARC/DCARC controller of §4 (eqs. (22)–(38)).
///
/// Checks, and refuses with the failing condition and both sides' numbers:
/// the box and Γ; `k > 0`, `ε > 0`; finite `L̄`, compensator and δ_φ;
/// `A_ξ` Hurwitz (so `G_ξ(s)` of (26) is stable); the Lyapunov equation (30)
/// solved with a small residual and `P_ξ` s.p.d.; `0 < k_Q < λ_min(Q_ξ)`; and
/// (34) `k_s1 ≥ k + δ_ξ + δ_xξ²/(2k_Q)`. Reports λ_V of (38), the final bound
/// `V_s(∞) ≤ ε/λ_V` and the implied bound on `|e_1(∞)|` (docs/theory.md §4).
///
/// `nx` is the dimension value of `x_ξ` and must equal `n_c + n − 1`
/// (`Const<…>` for embedded code, `Dyn(..)` otherwise).
pub fn normal_form<T: Real, M: Model<T>, N: Dim, P: Dim, NC: Dim, NX: Dim>(
    model: M,
    spec: NormalFormSpec<'_, T, P, NC, NX>,
    n_dim: N,
    nx_dim: NX,
) -> Result<NormalFormDesign<T, M, N, P, NC, NX>, DesignError>
where
    DefaultAllocator: LawDims<N, P, NC> + Allocator<NX, NX> + Allocator<NX>,
{
    let n = n_dim.value();
    let nx = nx_dim.value();
    check_spec(&model, &spec, n, nx)?;
    let dphi_needed = spec.source == RegressorSource::Desired;
    let mut conds = Conditions::default();
    validate_gains(&spec.gains, &mut conds)?;
    let g = spec.gains;
    let comp = spec.compensator;

    // (29)–(30): the error system and its Lyapunov function.
    let (a_xi, b_xi) = xi_matrices(n, spec.l_bar, &comp, nx_dim);
    let q_xi = spec
        .q_xi
        .unwrap_or_else(|| OMatrix::<T, NX, NX>::identity_generic(nx_dim, nx_dim));
    check_finite(Param::QXi, "q_xi", q_xi.as_slice())?;
    let (p_xi, residual, lambda_min_p, lambda_max_p, lambda_min_q) =
        solve_xi_lyapunov(&a_xi, &q_xi, nx_dim, &mut conds)?;
    if let Some(f) = conds.first_failure() {
        return Err(f);
    }

    // (32): δ_ξ and δ_xξ from δ_φ of (23).
    let (delta_xi, delta_x_xi) = if dphi_needed {
        phi_tilde_bounds(spec.delta_phi, spec.l_bar, &comp, n)
    } else {
        (T::zero(), T::zero())
    };

    // (34): k_Q and k_s1.
    let k_q = resolve_k_q(spec.k_q, lambda_min_q, nx, &mut conds)?;
    let xi_sys = XiSystem {
        a_xi,
        b_xi,
        q_xi,
        p_xi,
        lyapunov_residual: residual,
        lambda_min_p,
        lambda_max_p,
        lambda_min_q,
        k_q,
        delta_xi,
        delta_x_xi,
    };
    let (required, k_s1) = k_s1_condition(&g, &xi_sys, dphi_needed, &mut conds)?;

    // (38): λ_V and the predicted bounds.
    let report = theorem3_report(
        (n, nx),
        &g,
        &comp,
        &xi_sys,
        dphi_needed,
        (k_s1, required),
        conds,
    );

    // Step constants: ξ = lᵀe + C_c x_c, P_ξB_ξ split into x_c and ē parts.
    let mut l = OVector::<T, N>::from_element_generic(n_dim, U1, T::one());
    for i in 0..n - 1 {
        l[i] = spec.l_bar[i];
    }
    let (pb_c, pb_e) = pb_parts(&xi_sys, &comp, n_dim);
    let ca = comp.a.tr_mul(&comp.c);
    let cb = comp.c.dot(&comp.b);
    let params = LawParams {
        source: spec.source,
        theta_box: spec.theta_box,
        gamma: spec.gamma,
        l,
        comp,
        ca,
        cb,
        pb_c,
        pb_e,
        k_s1,
        robust_scale: robust_scale(g.robust, g.epsilon),
        delta_phi: None,
        gains: g,
        projection: true,
        u_limits: None,
        fault_input: FaultInput::HoldLast,
    };
    Ok(NormalFormDesign {
        controller: Controller { model, params },
        report,
        xi: xi_sys,
    })
}

/// The checks of the spec before any arithmetic: `n ≥ 1`, `nx = n_c + n − 1`,
/// the lengths of `L̄` (n − 1), of φ (the box's p), of Γ and (DCARC) of δ_φ
/// (n); finite `L̄` and compensator; finite `δ_φ ≥ 0` (DCARC).
fn check_spec<T: Real, M: Model<T>, P: Dim, NC: Dim, NX: Dim>(
    model: &M,
    spec: &NormalFormSpec<'_, T, P, NC, NX>,
    n: usize,
    nx: usize,
) -> Result<(), DesignError>
where
    DefaultAllocator: Allocator<P> + Allocator<NC> + Allocator<NC, NC> + Allocator<NX, NX>,
{
    let nc = spec.compensator.len();
    if n == 0 {
        return Err(DesignError::Dimension {
            name: "plant order n",
            expected: 1,
            found: 0,
        });
    }
    if nx != nc + n - 1 {
        return Err(DesignError::Dimension {
            name: "dimension of x_xi (n_c + n - 1)",
            expected: nc + n - 1,
            found: nx,
        });
    }
    if spec.l_bar.len() != n - 1 {
        return Err(DesignError::Dimension {
            name: "l_bar length (n - 1)",
            expected: n - 1,
            found: spec.l_bar.len(),
        });
    }
    let p = spec.theta_box.len();
    if model.num_params() != p {
        return Err(DesignError::Dimension {
            name: "model regressor length",
            expected: p,
            found: model.num_params(),
        });
    }
    if spec.gamma.diagonal().len() != p {
        return Err(DesignError::Dimension {
            name: "gamma length",
            expected: p,
            found: spec.gamma.diagonal().len(),
        });
    }
    let dphi_needed = spec.source == RegressorSource::Desired;
    if dphi_needed && spec.delta_phi.len() != n {
        return Err(DesignError::Dimension {
            name: "delta_phi length (n)",
            expected: n,
            found: spec.delta_phi.len(),
        });
    }
    check_finite(Param::LBar, "l_bar", spec.l_bar)?;
    let comp_param = Param::Compensator;
    check_finite(comp_param, "compensator A_c", spec.compensator.a.as_slice())?;
    check_finite(comp_param, "compensator B_c", spec.compensator.b.as_slice())?;
    check_finite(comp_param, "compensator C_c", spec.compensator.c.as_slice())?;
    if dphi_needed {
        for (i, &d) in spec.delta_phi.iter().enumerate() {
            if !(d.is_finite() && d >= T::zero()) {
                return Err(DesignError::InvalidValue {
                    param: Param::DeltaPhi,
                    name: "delta_phi",
                    index: Some(i),
                    value: to_f64(d),
                    rule: "must be finite and >= 0",
                });
            }
        }
    }
    Ok(())
}

/// `(δ_ξ, δ_xξ)` of (32) from δ_φ of (23): `δ_ξ = δ_φ,n`,
/// `δ_xξ = ‖[δ_φ,1 … δ_φ,n−1]‖ + δ_φ,n ‖[C_c, L̄ᵀ]‖`.
fn phi_tilde_bounds<T: Real, NC: Dim>(
    delta_phi: &[T],
    l_bar: &[T],
    comp: &Compensator<T, NC>,
    n: usize,
) -> (T, T)
where
    DefaultAllocator: Allocator<NC> + Allocator<NC, NC>,
{
    let dn = delta_phi[n - 1];
    let mut dbar2 = T::zero();
    for &d in &delta_phi[..n - 1] {
        dbar2 += d * d;
    }
    let cl2 = comp.c.norm_squared() + l_bar.iter().fold(T::zero(), |a, &l| a + l * l);
    (dn, dbar2.sqrt() + dn * cl2.sqrt())
}

/// `k_Q` of (34): the given one or `λ_min(Q_ξ)/2`, with `0 < k_Q < λ_min(Q_ξ)`
/// recorded in `conds` (1 and nothing recorded when `x_ξ` is empty).
fn resolve_k_q<T: Real>(
    k_q: Option<T>,
    lambda_min_q: T,
    nx: usize,
    conds: &mut Conditions,
) -> Result<T, DesignError> {
    let k_q = if nx == 0 {
        T::one()
    } else {
        k_q.unwrap_or(lambda_min_q * crate::scalar::c(0.5))
    };
    if nx > 0 {
        conds.check_ge(Param::KQ, "(34) k_Q > 0", to_f64(k_q), 0.0, true);
        conds.check_lt(
            Param::KQ,
            "(34) k_Q < lambda_min(Q_xi)",
            to_f64(k_q),
            to_f64(lambda_min_q),
        );
        if let Some(f) = conds.first_failure() {
            return Err(f);
        }
    }
    Ok(k_q)
}

/// The condition (34) on `k_s1`, recorded in `conds`; returns `(the smallest
/// k_s1 it allows, the k_s1 used)`.
fn k_s1_condition<T: Real, NX: Dim>(
    g: &Gains<T>,
    xs: &XiSystem<T, NX>,
    dphi_needed: bool,
    conds: &mut Conditions,
) -> Result<(T, T), DesignError>
where
    DefaultAllocator: Allocator<NX, NX> + Allocator<NX>,
{
    let (k_q, delta_xi, delta_x_xi) = (xs.k_q, xs.delta_xi, xs.delta_x_xi);
    // ARC (φ(x) in α_f, h and τ) has no φ̃ term in (39): δ_ξ = δ_xξ = 0, so
    // (34) reduces to k_s1 ≥ k and k_Q, which only absorbs the cross term
    // δ_xξ‖x_ξ‖|ξ| of (32), plays no role (docs/theory.md §4, "ARC").
    let (required, k_s1_rule) = if dphi_needed {
        (
            g.k + delta_xi + delta_x_xi * delta_x_xi / (crate::scalar::c::<T>(2.0) * k_q),
            "(34) k_s1 >= k + delta_xi + delta_xxi^2/(2 k_Q)",
        )
    } else {
        (g.k, "(34) k_s1 >= k (ARC: no phi~ term)")
    };
    let k_s1 = resolve_k_s1(g, required, k_s1_rule, conds)?;
    Ok((required, k_s1))
}

/// The report of Theorem 3: λ_V of (38) — the x_ξ rate is
/// `(λ_min(Q_ξ) − k_Q)/λ_max(P_ξ)` with a φ̃ term and `λ_min(Q_ξ)/λ_max(P_ξ)`
/// for ARC (no cross term to absorb) — the final bound `V_s(∞) ≤ ε/λ_V` and
/// the bound on `|e_1|` it implies.
fn theorem3_report<T: Real, NC: Dim, NX: Dim>(
    (n, nx): (usize, usize),
    g: &Gains<T>,
    comp: &Compensator<T, NC>,
    xs: &XiSystem<T, NX>,
    dphi_needed: bool,
    (k_s1, required): (T, T),
    conds: Conditions,
) -> DesignReport
where
    DefaultAllocator: Allocator<NC> + Allocator<NC, NC> + Allocator<NX, NX> + Allocator<NX>,
{
    let nc = comp.len();
    let (lambda_min_q, lambda_max_p, lambda_min_p, k_q) =
        (xs.lambda_min_q, xs.lambda_max_p, xs.lambda_min_p, xs.k_q);
    let k = to_f64(g.k);
    let eps = to_f64(g.epsilon);
    let q_rate = if dphi_needed {
        to_f64(lambda_min_q) - to_f64(k_q)
    } else {
        to_f64(lambda_min_q)
    };
    let lambda_v = if nx == 0 {
        2.0 * k
    } else {
        (q_rate / to_f64(lambda_max_p)).min(2.0 * k)
    };
    let lmin_p = to_f64(lambda_min_p);
    let e1_per_sqrt_vs = if n >= 2 {
        libm::sqrt(2.0 / lmin_p)
    } else if nc == 0 {
        core::f64::consts::SQRT_2
    } else {
        core::f64::consts::SQRT_2
            + libm::sqrt(to_f64(comp.c.norm_squared())) * libm::sqrt(2.0 / lmin_p)
    };
    let vs_final = eps / lambda_v;
    DesignReport {
        n,
        n_c: nc,
        k_s1: to_f64(k_s1),
        k_s1_required: to_f64(required),
        lambda_v,
        epsilon: eps,
        predicted_final_vs: vs_final,
        predicted_final_e1: e1_per_sqrt_vs * libm::sqrt(vs_final),
        e1_per_sqrt_vs,
        conditions: conds,
    }
}

/// `P_ξB_ξ` split into its `x_c` part (`pb_c`, n_c entries) and its `ē` part
/// (`pb_e`, padded with trailing zeros to n entries), so that the law reads
/// `B_ξᵀP_ξx_ξ = pb_c·x_c + pb_e·ē`.
fn pb_parts<T: Real, N: Dim, NC: Dim, NX: Dim>(
    xs: &XiSystem<T, NX>,
    comp: &Compensator<T, NC>,
    n_dim: N,
) -> (OVector<T, NC>, OVector<T, N>)
where
    DefaultAllocator:
        Allocator<N> + Allocator<NC> + Allocator<NC, NC> + Allocator<NX, NX> + Allocator<NX>,
{
    let nc = comp.len();
    let nx = xs.b_xi.len();
    let (p_xi, b_xi) = (&xs.p_xi, &xs.b_xi);
    let ncd = comp.b.shape_generic().0;
    let mut pb_c = OVector::<T, NC>::zeros_generic(ncd, U1);
    let mut pb_e = OVector::<T, N>::zeros_generic(n_dim, U1);
    for i in 0..nx {
        let mut acc = T::zero();
        for j in 0..nx {
            acc += p_xi[(i, j)] * b_xi[j];
        }
        if i < nc {
            pb_c[i] = acc;
        } else {
            pb_e[i - nc] = acc;
        }
    }
    (pb_c, pb_e)
}
