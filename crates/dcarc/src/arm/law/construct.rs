//! Construction: a spec validated into a controller ([`ArmController::new`]),
//! a copy with another Γ, and the initial state.

use super::controller::{ArmController, ArmState};
use super::spec::{ArmDims, ArmGains, ArmLaw, ArmSpec, TauLimits};
use crate::arm::model::ArmModel;
use crate::error::{DesignError, Param};
use crate::param::AdaptationRate;
use crate::robust::robust_scale;
use crate::scalar::{c, to_f64, Real};
use crate::step::FaultInput;
use nalgebra::{allocator::Allocator, DefaultAllocator, Dim, OMatrix, OVector, U1};

/// Every entry of `v` finite and `ok`, else the error naming the first that is not.
fn check_finite_vec<T: Real>(
    param: Param,
    name: &'static str,
    v: &[T],
    rule: &'static str,
    ok: impl Fn(T) -> bool,
) -> Result<(), DesignError> {
    for (i, &x) in v.iter().enumerate() {
        if !(x.is_finite() && ok(x)) {
            return Err(DesignError::InvalidValue {
                param,
                name,
                index: Some(i),
                value: to_f64(x),
                rule,
            });
        }
    }
    Ok(())
}

/// The symmetric part `(K + Kᵀ)/2`, checked finite and positive definite.
fn spd_part<T: Real, J: Dim>(
    param: Param,
    name: &'static str,
    k: &OMatrix<T, J, J>,
    n: usize,
) -> Result<OMatrix<T, J, J>, DesignError>
where
    DefaultAllocator: Allocator<J, J>,
{
    if k.nrows() != n || k.ncols() != n {
        return Err(DesignError::Dimension {
            name,
            expected: n,
            found: k.nrows().max(k.ncols()),
        });
    }
    check_finite_vec(param, name, k.as_slice(), "must be finite", |_| true)?;
    let sym = (k + k.transpose()) * c::<T>(0.5);
    let (lmin, _) = crate::lyapunov::symmetric_extreme_eigenvalues(&sym);
    if lmin <= T::zero() || !lmin.is_finite() {
        return Err(DesignError::Condition {
            param,
            name: match param {
                Param::ArmKs => "K_s symmetric positive definite: lambda_min(K_s) > 0",
                Param::ArmKp => "K_p symmetric positive definite: lambda_min(K_p) > 0",
                _ => "K_d symmetric positive definite: lambda_min(K_d) > 0",
            },
            lhs: to_f64(lmin),
            rhs: 0.0,
        });
    }
    Ok(sym)
}

/// `Ok` when a length is the expected one, else the dimension error naming it.
fn dim(name: &'static str, expected: usize, found: usize) -> Result<(), DesignError> {
    if expected == found {
        Ok(())
    } else {
        Err(DesignError::Dimension {
            name,
            expected,
            found,
        })
    }
}

/// The spec's lengths against the model's `n` joints (at least one) and `p`
/// parameters: the box, Γ, θ_0, and the per-joint Λ, ε, δ, b.
fn check_dimensions<T: Real, J: Dim, P: Dim>(
    spec: &ArmSpec<T, J, P>,
    n: usize,
    p: usize,
) -> Result<(), DesignError>
where
    DefaultAllocator: ArmDims<J, P>,
{
    dim("number of joints", 1, n.min(1))?;
    dim(
        "theta_min length (model parameters)",
        p,
        spec.theta_box.len(),
    )?;
    dim("gamma length", p, spec.gamma.diagonal().len())?;
    dim("theta_0 length", p, spec.theta_0.len())?;
    let g = &spec.gains;
    dim("lambda length (joints)", n, g.lambda.len())?;
    dim("epsilon length (joints)", n, g.epsilon.len())?;
    dim("delta length (joints)", n, g.delta.len())?;
    dim("b length (joints)", n, g.b.len())?;
    Ok(())
}

/// θ_0 finite and, for DRC (`θ̂ = θ_0` in (R6)), inside the box.
fn check_theta_0<T: Real, J: Dim, P: Dim>(
    spec: &ArmSpec<T, J, P>,
    p: usize,
) -> Result<(), DesignError>
where
    DefaultAllocator: ArmDims<J, P>,
{
    check_finite_vec(
        Param::ArmTheta0,
        "theta_0",
        spec.theta_0.as_slice(),
        "must be finite",
        |_| true,
    )?;
    if spec.law == ArmLaw::Drc && !spec.theta_box.contains(spec.theta_0.as_slice()) {
        let i = (0..p)
            .find(|&i| {
                spec.theta_0[i] < spec.theta_box.theta_min()[i]
                    || spec.theta_0[i] > spec.theta_box.theta_max()[i]
            })
            .unwrap_or(0);
        return Err(DesignError::InvalidValue {
            param: Param::ArmTheta0,
            name: "theta_0",
            index: Some(i),
            value: to_f64(spec.theta_0[i]),
            rule: "must lie in the box [theta_min, theta_max] (DRC: theta_hat = theta_0 in (R6))",
        });
    }
    Ok(())
}

/// Λ of (R3) checked positive, and the symmetric parts `(K_s, K_p, K_d)` of
/// the gain matrices the law reads, checked positive definite (zero for the
/// ones it does not read).
#[allow(clippy::type_complexity)]
fn gain_matrices<T: Real, J: Dim>(
    law: ArmLaw,
    g: &ArmGains<T, J>,
    n: usize,
) -> Result<(OMatrix<T, J, J>, OMatrix<T, J, J>, OMatrix<T, J, J>), DesignError>
where
    DefaultAllocator: Allocator<J> + Allocator<J, J>,
{
    check_finite_vec(
        Param::ArmLambda,
        "lambda",
        g.lambda.as_slice(),
        "must be finite and > 0 (R3)",
        |x| x > T::zero(),
    )?;
    let zero_m = || {
        let j = g.lambda.shape_generic().0;
        OMatrix::<T, J, J>::zeros_generic(j, j)
    };
    let k_s = if law.uses_k_s() {
        spd_part(Param::ArmKs, "k_s", &g.k_s, n)?
    } else {
        zero_m()
    };
    let k_p = if law.uses_k_p() {
        spd_part(Param::ArmKp, "k_p", &g.k_p, n)?
    } else {
        zero_m()
    };
    let k_d = if law.uses_k_d() {
        spd_part(Param::ArmKd, "k_d", &g.k_d, n)?
    } else {
        zero_m()
    };
    Ok((k_s, k_p, k_d))
}

/// The other gains the law reads: `k_a > 0` (DCAL), `ε_i > 0` (robust laws,
/// (R6)), `δ_i ≥ 0` (R1), `b_i ≥ 0` (R6), `ζ_i ≥ 0` (R8), all finite.
fn check_gain_values<T: Real, J: Dim>(law: ArmLaw, g: &ArmGains<T, J>) -> Result<(), DesignError>
where
    DefaultAllocator: Allocator<J> + Allocator<J, J>,
{
    if law == ArmLaw::Dcal && !(g.k_a.is_finite() && g.k_a > T::zero()) {
        return Err(DesignError::InvalidValue {
            param: Param::ArmKa,
            name: "k_a",
            index: None,
            value: to_f64(g.k_a),
            rule: "must be finite and > 0 (DCAL)",
        });
    }
    if law.robust() {
        check_finite_vec(
            Param::ArmEpsilon,
            "epsilon",
            g.epsilon.as_slice(),
            "must be finite and > 0 (R6)",
            |x| x > T::zero(),
        )?;
    }
    check_finite_vec(
        Param::ArmDelta,
        "delta",
        g.delta.as_slice(),
        "must be finite and >= 0 (R1)",
        |x| x >= T::zero(),
    )?;
    check_finite_vec(
        Param::ArmB,
        "b",
        g.b.as_slice(),
        "must be finite and >= 0 (R6)",
        |x| x >= T::zero(),
    )?;
    check_finite_vec(
        Param::ArmZeta,
        "zeta",
        &g.zeta,
        "must be finite and >= 0 (R8)",
        |x| x >= T::zero(),
    )
}

/// μ of (R9): the given one, or `λ_min(K_s) λ_Λ² / 4` for the laws with
/// `K_s` (1 for the others), checked finite and `> 0`.
fn resolve_mu<T: Real, J: Dim>(
    law: ArmLaw,
    g: &ArmGains<T, J>,
    k_s: &OMatrix<T, J, J>,
) -> Result<T, DesignError>
where
    DefaultAllocator: Allocator<J> + Allocator<J, J>,
{
    let lambda_min = g.lambda.iter().fold(g.lambda[0], |a, &b| a.min(b));
    let mu = match g.mu {
        Some(mu) => mu,
        None if law.uses_k_s() => {
            let (lks, _) = crate::lyapunov::symmetric_extreme_eigenvalues(k_s);
            lks * lambda_min * lambda_min * c::<T>(0.25)
        }
        None => T::one(),
    };
    if !(mu.is_finite() && mu > T::zero()) {
        return Err(DesignError::InvalidValue {
            param: Param::ArmMu,
            name: "mu",
            index: None,
            value: to_f64(mu),
            rule: "must be finite and > 0 (R9)",
        });
    }
    Ok(mu)
}

/// The torque limits (`τ_min,i < τ_max,i`, finite, n each) and a configured
/// fault torque (finite, n entries).
fn check_torque_limits<T: Real, J: Dim>(
    tau_limits: &Option<TauLimits<T, J>>,
    fault_torque: &FaultInput<OVector<T, J>>,
    n: usize,
) -> Result<(), DesignError>
where
    DefaultAllocator: Allocator<J>,
{
    if let Some((lo, hi)) = tau_limits {
        dim("tau_min length (joints)", n, lo.len())?;
        dim("tau_max length (joints)", n, hi.len())?;
        for i in 0..n {
            if !(lo[i].is_finite() && hi[i].is_finite() && lo[i] < hi[i]) {
                return Err(DesignError::Condition {
                    param: Param::ArmTauLimits,
                    name: "torque limits: tau_min[i] < tau_max[i], both finite",
                    lhs: to_f64(lo[i]),
                    rhs: to_f64(hi[i]),
                });
            }
        }
    }
    if let FaultInput::Value(v) = fault_torque {
        dim("fault torque length (joints)", n, v.len())?;
        check_finite_vec(
            Param::ArmTauLimits,
            "fault torque",
            v.as_slice(),
            "must be finite",
            |_| true,
        )?;
    }
    Ok(())
}

/// The per-joint constants of τ_s2 (R6): the factor `robust_scale(form, ε_i)`
/// (robust laws; 0 otherwise) and the constant part `δ_i (+ b_i for
/// DCARC/DRC)` of `h_i`.
fn robust_constants<T: Real, J: Dim>(
    law: ArmLaw,
    g: &ArmGains<T, J>,
    n: usize,
) -> (OVector<T, J>, OVector<T, J>)
where
    DefaultAllocator: Allocator<J> + Allocator<J, J>,
{
    let j = g.lambda.shape_generic().0;
    let mut scale = OVector::<T, J>::zeros_generic(j, U1);
    let mut h_offset = OVector::<T, J>::zeros_generic(j, U1);
    for i in 0..n {
        if law.robust() {
            scale[i] = robust_scale(g.robust, g.epsilon[i]);
        }
        h_offset[i] = g.delta[i]
            + if law.nonlinear_gain() {
                g.b[i]
            } else {
                T::zero()
            };
    }
    (scale, h_offset)
}

impl<T: Real, M: ArmModel<T>, J: Dim, P: Dim> ArmController<T, M, J, P>
where
    DefaultAllocator: ArmDims<J, P>,
{
    /// Validates `spec` against `model` and builds the controller.
    ///
    /// Refuses (naming the element, value and rule): dimension mismatches
    /// between the model, the box, Γ, θ_0 and the gains; non-finite values;
    /// `Λ_i ≤ 0`; `K_s` (laws with s), `K_p` (PD, CT, DCAL), `K_d` (PD, CT)
    /// not positive definite in their symmetric parts; `k_a ≤ 0` (DCAL);
    /// `ε_i ≤ 0` (robust laws); `δ_i < 0`, `b_i < 0`, `ζ_i < 0`, `μ ≤ 0`;
    /// θ_0 outside the box (DRC); torque limits with `τ_min,i ≥ τ_max,i`.
    /// The theorems' conditions (R10, DCAL's) are not refused here: the
    /// design report of [`crate::arm::design`] lists them.
    pub fn new(model: M, spec: ArmSpec<T, J, P>) -> Result<Self, DesignError> {
        let law = spec.law;
        let n = model.joints();
        let p = model.num_params();
        check_dimensions(&spec, n, p)?;
        check_theta_0(&spec, p)?;
        let g = spec.gains;
        let (k_s, k_p, k_d) = gain_matrices(law, &g, n)?;
        check_gain_values(law, &g)?;
        let mu = resolve_mu(law, &g, &k_s)?;
        check_torque_limits(&spec.tau_limits, &spec.fault_torque, n)?;
        let (scale, h_offset) = robust_constants(law, &g, n);
        let gains = ArmGains {
            k_s,
            k_p,
            k_d,
            mu: Some(mu),
            ..g
        };
        let theta_m = spec.theta_box.theta_max() - spec.theta_box.theta_min();
        Ok(Self {
            model,
            law,
            theta_m,
            theta_box: spec.theta_box,
            theta_0: spec.theta_0,
            gamma: spec.gamma,
            gains,
            mu,
            inv_4mu: T::one() / (c::<T>(4.0) * mu),
            robust_scale: scale,
            h_offset,
            tau_limits: spec.tau_limits,
            fault_torque: spec.fault_torque,
        })
    }

    /// A copy with another Γ (the robust part is unchanged).
    pub fn with_gamma(&self, gamma: AdaptationRate<T, P>) -> Result<Self, DesignError>
    where
        M: Clone,
    {
        if gamma.diagonal().len() != self.num_params() {
            return Err(DesignError::Dimension {
                name: "gamma length",
                expected: self.num_params(),
                found: gamma.diagonal().len(),
            });
        }
        let mut c = self.clone();
        c.gamma = gamma;
        Ok(c)
    }

    /// Initial state: θ̂(0) = `theta_hat0` for the adaptive laws (clamped into
    /// the box for ARC and DCARC), θ_0 for the others or when `None`.
    pub fn initial_state(
        &self,
        theta_hat0: Option<&[T]>,
    ) -> Result<ArmState<T, J, P>, DesignError> {
        let p = self.num_params();
        let mut theta_hat = self.theta_0.clone();
        if let (true, Some(t0)) = (self.law.adaptive(), theta_hat0) {
            if t0.len() != p {
                return Err(DesignError::Dimension {
                    name: "theta_hat0 length",
                    expected: p,
                    found: t0.len(),
                });
            }
            check_finite_vec(Param::ThetaHat0, "theta_hat0", t0, "must be finite", |_| {
                true
            })?;
            theta_hat.as_mut_slice().copy_from_slice(t0);
        }
        if self.law.projected() {
            self.theta_box.clamp_in_place(theta_hat.as_mut_slice());
        }
        Ok(ArmState {
            theta_hat,
            last_tau: OVector::zeros_generic(self.gains.lambda.shape_generic().0, U1),
            faults: 0,
        })
    }
}
