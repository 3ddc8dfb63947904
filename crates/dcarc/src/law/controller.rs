//! The controller (a model plus validated parameters) and its state:
//! accessors, builders, and the initial state of eq. (27).

use super::params::{Compensator, Gains, LawDims, LawParams, RegressorSource};
use crate::error::{DesignError, Param};
use crate::model::Model;
use crate::param::{AdaptationRate, ParamBox};
use crate::scalar::{to_f64, Real};
use crate::step::FaultInput;
use nalgebra::{allocator::Allocator, DefaultAllocator, Dim, OVector, U1};
#[cfg(feature = "std")]
use nalgebra::{Dyn, OMatrix};

#[cfg(feature = "std")]
/// A copy of `x` as a dynamically sized vector (outside any generic
/// allocator bounds, which would otherwise capture the inference).
fn dyn_vector<T: Real>(x: &[T]) -> OVector<T, Dyn> {
    OVector::<T, Dyn>::from_column_slice(x)
}

#[cfg(feature = "std")]
/// A copy of the column-major `x` as a dynamically sized `rows × cols` matrix.
fn dyn_matrix<T: Real>(rows: usize, cols: usize, x: &[T]) -> OMatrix<T, Dyn, Dyn> {
    OMatrix::<T, Dyn, Dyn>::from_column_slice(rows, cols, x)
}

/// Everything the law keeps between steps. Clone it, reset it, log it.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerState<T: Real, P: Dim, NC: Dim>
where
    DefaultAllocator: Allocator<P> + Allocator<NC>,
{
    /// Parameter estimate θ̂.
    pub theta_hat: OVector<T, P>,
    /// Compensator state `x_c` of eq. (24).
    pub x_c: OVector<T, NC>,
    /// The last valid control `u` (what [`FaultInput::HoldLast`] outputs).
    pub last_u: T,
    /// Number of faulted steps so far.
    pub faults: u64,
}

/// The ARC/DCARC controller: a model (regressor and bounds) plus validated
/// parameters. Immutable; its state lives in [`ControllerState`].
#[derive(Debug, Clone)]
pub struct Controller<T: Real, M, N: Dim, P: Dim, NC: Dim>
where
    DefaultAllocator: LawDims<N, P, NC>,
{
    pub(crate) model: M,
    pub(crate) params: LawParams<T, N, P, NC>,
}

impl<T: Real, M: Model<T>, N: Dim, P: Dim, NC: Dim> Controller<T, M, N, P, NC>
where
    DefaultAllocator: LawDims<N, P, NC>,
{
    /// The model the controller was designed for.
    pub fn model(&self) -> &M {
        &self.model
    }

    /// Plant order `n`.
    pub fn order(&self) -> usize {
        self.params.l.len()
    }

    /// Number of parameters `p`.
    pub fn num_params(&self) -> usize {
        self.params.theta_box.len()
    }

    /// Number of compensator states `n_c`.
    pub fn compensator_len(&self) -> usize {
        self.params.comp.len()
    }

    /// The parameter box.
    pub fn theta_box(&self) -> &ParamBox<T, P> {
        &self.params.theta_box
    }

    /// The adaptation rate Γ.
    pub fn gamma(&self) -> &AdaptationRate<T, P> {
        &self.params.gamma
    }

    /// The gains the controller was designed with.
    pub fn gains(&self) -> &Gains<T> {
        &self.params.gains
    }

    /// The constant part of the linear gain `k_s1`.
    pub fn k_s1(&self) -> T {
        self.params.k_s1
    }

    /// ARC or DCARC.
    pub fn source(&self) -> RegressorSource {
        self.params.source
    }

    /// `L̄ = [l_1 … l_{n−1}]`.
    pub fn l_bar(&self) -> &[T] {
        let n = self.order();
        &self.params.l.as_slice()[..n - 1]
    }

    /// The compensator.
    pub fn compensator(&self) -> &Compensator<T, NC> {
        &self.params.comp
    }

    /// A copy of the controller with a different adaptation rate (the robust
    /// part is unchanged, so the design conditions still hold).
    pub fn with_gamma(&self, gamma: AdaptationRate<T, P>) -> Self
    where
        M: Clone,
    {
        let mut c = self.clone();
        c.params.gamma = gamma;
        c
    }

    /// The same controller with dynamic dimensions (`Dyn` for `n`, `p` and
    /// `n_c`), e.g. to keep controllers of different sizes behind one type,
    /// as a simulator reading them from files does. Copies the parameters;
    /// the law then performs the same floating-point operations.
    #[cfg(feature = "std")]
    pub fn into_dyn(self) -> Controller<T, M, Dyn, Dyn, Dyn> {
        let p = self.params;
        let nc = p.comp.len();
        let comp = Compensator::<T, Dyn> {
            a: dyn_matrix(nc, nc, p.comp.a.as_slice()),
            b: dyn_vector(p.comp.b.as_slice()),
            c: dyn_vector(p.comp.c.as_slice()),
        };
        let params = LawParams::<T, Dyn, Dyn, Dyn> {
            source: p.source,
            theta_box: p.theta_box.to_dyn(),
            gamma: p.gamma.to_dyn(),
            l: dyn_vector(p.l.as_slice()),
            comp,
            ca: dyn_vector(p.ca.as_slice()),
            cb: p.cb,
            pb_c: dyn_vector(p.pb_c.as_slice()),
            pb_e: dyn_vector(p.pb_e.as_slice()),
            k_s1: p.k_s1,
            robust_scale: p.robust_scale,
            delta_phi: p.delta_phi,
            gains: p.gains,
            projection: p.projection,
            u_limits: p.u_limits,
            fault_input: p.fault_input,
        };
        Controller::<T, M, Dyn, Dyn, Dyn> {
            model: self.model,
            params,
        }
    }

    /// The same validated law with another model of the same structure: the
    /// regressor φ and bound δ come from `model` from now on; every gain, the
    /// box, Γ, L̄ and the compensator stay as designed.
    ///
    /// For a model that has no closed form the design could read (a regressor
    /// written in another language, say): design with a stand-in of the same
    /// length, then swap. The caller keeps what the design assumed about the
    /// model true — the bound δ the stand-in reported and, for a δ_φ taken from
    /// the model ([`DeltaPhi::Model`](crate::DeltaPhi::Model)), the new model's `delta_phi`.
    /// Refused when the numbers of parameters differ.
    pub fn with_model<M2: Model<T>>(
        self,
        model: M2,
    ) -> Result<Controller<T, M2, N, P, NC>, DesignError> {
        let (expected, found) = (self.num_params(), model.num_params());
        if expected != found {
            return Err(DesignError::Dimension {
                name: "model parameters (length of phi)",
                expected,
                found,
            });
        }
        Ok(Controller {
            model,
            params: self.params,
        })
    }

    /// Actuator limits `(u_min, u_max)`; `None` removes them.
    pub fn with_input_limits(mut self, limits: Option<(T, T)>) -> Result<Self, DesignError> {
        if let Some((lo, hi)) = limits {
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(DesignError::Condition {
                    param: Param::ULimits,
                    name: "input limits: u_min < u_max, both finite",
                    lhs: to_f64(lo),
                    rhs: to_f64(hi),
                });
            }
        }
        self.params.u_limits = limits;
        Ok(self)
    }

    /// What `u` to output on a fault.
    pub fn with_fault_input(mut self, fault_input: FaultInput<T>) -> Self {
        self.params.fault_input = fault_input;
        self
    }

    /// Disables the projection (plain adaptive-control baseline only: θ̂ may
    /// then leave the box and none of the theorems apply).
    pub fn without_projection(mut self) -> Self {
        self.params.projection = false;
        self
    }

    /// Initial state with θ̂(0) = `theta_hat0` (clamped into the box) and
    /// `x_c(0)` from eq. (27): the minimum-norm `x_c(0)` with
    /// `C_c x_c(0) = −(L̄ᵀē(0) + e_n(0))`, so that ξ(0) = 0. With no
    /// compensator (or C_c = 0), `x_c(0) = 0`.
    ///
    /// `x0` is the initial state, `y_d0 = [y_d(0), …, y_d^(n−1)(0)]`.
    pub fn initial_state(
        &self,
        theta_hat0: &[T],
        x0: &[T],
        y_d0: &[T],
    ) -> Result<ControllerState<T, P, NC>, DesignError> {
        let p = self.num_params();
        let n = self.order();
        if theta_hat0.len() != p {
            return Err(DesignError::Dimension {
                name: "theta_hat0 length",
                expected: p,
                found: theta_hat0.len(),
            });
        }
        if x0.len() != n || y_d0.len() < n {
            return Err(DesignError::Dimension {
                name: "initial state length",
                expected: n,
                found: x0.len().min(y_d0.len()),
            });
        }
        for (i, &v) in theta_hat0.iter().enumerate() {
            if !v.is_finite() {
                return Err(DesignError::InvalidValue {
                    param: Param::ThetaHat0,
                    name: "theta_hat0",
                    index: Some(i),
                    value: to_f64(v),
                    rule: "must be finite",
                });
            }
        }
        let pdim = self.params.theta_box.theta_min().shape_generic().0;
        let ncdim = self.params.comp.b.shape_generic().0;
        let mut theta_hat =
            OVector::<T, P>::from_iterator_generic(pdim, U1, theta_hat0.iter().copied());
        self.params
            .theta_box
            .clamp_in_place(theta_hat.as_mut_slice());
        let mut x_c = OVector::<T, NC>::zeros_generic(ncdim, U1);
        let cc2 = self.params.comp.c.norm_squared();
        if !x_c.is_empty() && cc2 > T::zero() {
            let mut s = T::zero();
            for i in 0..n {
                s += self.params.l[i] * (x0[i] - y_d0[i]);
            }
            for j in 0..x_c.len() {
                x_c[j] = -self.params.comp.c[j] * s / cc2;
            }
        }
        Ok(ControllerState {
            theta_hat,
            x_c,
            last_u: T::zero(),
            faults: 0,
        })
    }
}
