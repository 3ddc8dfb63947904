//! The first-order design: ARC (§2, eqs. (6)–(8)) and DCARC (§3, eqs.
//! (11)–(12)) for `ẋ = φ(x)ᵀθ + Δ + u`, the `n = 1` case of the normal form
//! without compensator.

use super::gains::{resolve_k_s1, validate_gains};
use super::report::{Conditions, DesignReport};
use crate::error::{DesignError, Param};
use crate::law::{
    Compensator, Controller, DeltaPhi, FaultInput, Gains, LawDims, LawParams, RegressorSource,
};
use crate::model::Model;
use crate::param::{AdaptationRate, ParamBox};
use crate::robust::robust_scale;
use crate::scalar::{to_f64, Real};
use nalgebra::{allocator::Allocator, DefaultAllocator, Dim, OVector, U0, U1};

/// A designed first-order controller (§2 ARC, §3 DCARC) with what it guarantees.
#[derive(Debug, Clone)]
pub struct FirstOrderDesign<T: Real, M, P: Dim>
where
    DefaultAllocator: Allocator<P>,
{
    /// The controller: plant order `n = 1`, no compensator.
    pub controller: Controller<T, M, U1, P, U0>,
    /// The conditions checked and the bounds of Theorems 1/2.
    pub report: DesignReport,
}

/// Inputs of the first-order design (§2 ARC, §3 DCARC).
#[derive(Debug, Clone, PartialEq)]
pub struct FirstOrderSpec<T: Real, P: Dim>
where
    DefaultAllocator: nalgebra::allocator::Allocator<P>,
{
    /// ARC (`Measured`) or DCARC (`Desired`).
    pub source: RegressorSource,
    /// θ_min, θ_max.
    pub theta_box: ParamBox<T, P>,
    /// Γ.
    pub gamma: AdaptationRate<T, P>,
    /// k, ε, k_s1, robust form, h.
    pub gains: Gains<T>,
    /// How δ_φ of (10) is obtained (DCARC only; ignored by ARC).
    pub delta_phi: DeltaPhi<T>,
}

/// Designs the first-order ARC (§2, eqs. (6)–(8)) or DCARC (§3, eqs.
/// (11)–(12)) controller for `ẋ = φ(x)ᵀθ + Δ + u`.
///
/// The law is the `n = 1` case of the normal form without compensator, so
/// the controller's dimensions are `U1` and `U0`; the number of parameters
/// `P` is the box's ([`crate::FirstOrderController`] for `Const` sizes;
/// [`Controller::into_dyn`] gives the all-`Dyn` controller).
/// Checks `k > 0`, `ε > 0`, `Γ ≥ 0`, the box, and
/// condition (12) `k_s1 ≥ k + δ_φ` for a constant δ_φ (for the on-line
/// options the term `δ_φ(x,t)` is added to `k_s1` at every step, so (12)
/// holds by construction). The report carries Theorem 1/2's λ_V = 2k and
/// final bound `|z(∞)| ≤ √(ε/k)`.
pub fn first_order<T: Real, M: Model<T>, P: Dim>(
    model: M,
    spec: FirstOrderSpec<T, P>,
) -> Result<FirstOrderDesign<T, M, P>, DesignError>
where
    DefaultAllocator: Allocator<P>,
{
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
    let mut conds = Conditions::default();
    validate_gains(&spec.gains, &mut conds)?;
    let g = spec.gains;
    let (delta_phi, required, name) = match spec.source {
        RegressorSource::Measured => (None, g.k, "(6) k_s1 >= k"),
        RegressorSource::Desired => match spec.delta_phi {
            DeltaPhi::Constant(d) => {
                if !(d.is_finite() && d >= T::zero()) {
                    return Err(DesignError::InvalidValue {
                        param: Param::DeltaPhi,
                        name: "delta_phi",
                        index: None,
                        value: to_f64(d),
                        rule: "must be finite and >= 0",
                    });
                }
                (
                    Some(DeltaPhi::Constant(d)),
                    g.k + d,
                    "(12) k_s1 >= k + delta_phi",
                )
            }
            other => (
                Some(other),
                g.k,
                "(12) k_s1 >= k (delta_phi(x,t) added on-line)",
            ),
        },
    };
    let k_s1 = resolve_k_s1(&g, required, name, &mut conds)?;
    let k = to_f64(g.k);
    let eps = to_f64(g.epsilon);
    let lambda_v = 2.0 * k;
    let report = DesignReport {
        n: 1,
        n_c: 0,
        k_s1: to_f64(k_s1),
        k_s1_required: to_f64(required),
        lambda_v,
        epsilon: eps,
        predicted_final_vs: eps / lambda_v,
        predicted_final_e1: libm::sqrt(eps / k),
        e1_per_sqrt_vs: core::f64::consts::SQRT_2,
        conditions: conds,
    };
    let params = first_order_params::<T, U1, P, U0>(spec, g, k_s1, delta_phi, U1, U0);
    Ok(FirstOrderDesign {
        controller: Controller::<T, M, U1, P, U0> { model, params },
        report,
    })
}

/// The law's parameters for `n = 1` without compensator (`n`, `n_c` are
/// `U1`, `U0`; generic so that the allocator bounds resolve in one place).
fn first_order_params<T: Real, N: Dim, P: Dim, NC: Dim>(
    spec: FirstOrderSpec<T, P>,
    g: Gains<T>,
    k_s1: T,
    delta_phi: Option<DeltaPhi<T>>,
    n: N,
    n_c: NC,
) -> LawParams<T, N, P, NC>
where
    DefaultAllocator: LawDims<N, P, NC>,
{
    LawParams {
        source: spec.source,
        theta_box: spec.theta_box,
        gamma: spec.gamma,
        l: OVector::from_element_generic(n, U1, T::one()),
        comp: Compensator::none(n_c),
        ca: OVector::zeros_generic(n_c, U1),
        cb: T::zero(),
        pb_c: OVector::zeros_generic(n_c, U1),
        pb_e: OVector::zeros_generic(n, U1),
        k_s1,
        robust_scale: robust_scale(g.robust, g.epsilon),
        delta_phi,
        gains: g,
        projection: true,
        u_limits: None,
        fault_input: FaultInput::HoldLast,
    }
}
