//! Short names for the controller types at fixed (`S…`, const-generic, as
//! nalgebra's `SMatrix`) and dynamic (`D…`, as `DMatrix`) sizes, so that a
//! function taking a controller does not spell out its dimension types.
//!
//! `N` is the plant order, `P` the number of parameters, `NC` the number of
//! compensator states.
//!
//! ```
//! use dcarc::{Model, SController};
//! // Any n = 2 controller with three parameters and one compensator state.
//! fn gain<M: Model<f64>>(c: &SController<f64, M, 2, 3, 1>) -> f64 {
//!     c.k_s1()
//! }
//! ```

use crate::backstepping::{Backstepping, BacksteppingOutput, BacksteppingState, ClosedForm};
use crate::law::{Controller, ControllerState, StepOutput};
use nalgebra::{Const, Dyn, U0, U1};

/// An ARC/DCARC controller with sizes fixed at compile time.
pub type SController<T, M, const N: usize, const P: usize, const NC: usize> =
    Controller<T, M, Const<N>, Const<P>, Const<NC>>;
/// An ARC/DCARC controller with sizes chosen at run time.
pub type DController<T, M> = Controller<T, M, Dyn, Dyn, Dyn>;
/// The first-order controller of §2–3 ([`crate::design::first_order`]) with `P` parameters.
pub type FirstOrderController<T, M, const P: usize> = Controller<T, M, U1, Const<P>, U0>;

/// The state of an [`SController`].
pub type SControllerState<T, const P: usize, const NC: usize> =
    ControllerState<T, Const<P>, Const<NC>>;
/// The state of a [`DController`].
pub type DControllerState<T> = ControllerState<T, Dyn, Dyn>;
/// The state of a [`FirstOrderController`].
pub type FirstOrderState<T, const P: usize> = ControllerState<T, Const<P>, U0>;

/// The step output of an [`SController`].
pub type SStepOutput<T, const N: usize, const P: usize, const NC: usize> =
    StepOutput<T, Const<N>, Const<P>, Const<NC>>;
/// The step output of a [`DController`].
pub type DStepOutput<T> = StepOutput<T, Dyn, Dyn, Dyn>;
/// The step output of a [`FirstOrderController`].
pub type FirstOrderOutput<T, const P: usize> = StepOutput<T, U1, Const<P>, U0>;

/// A §5 backstepping controller with sizes fixed at compile time
/// (closed-form partials of α_s unless `D` says otherwise).
pub type SBackstepping<
    T,
    M,
    const N: usize,
    const P: usize,
    const NC: usize,
    D = ClosedForm<T, Const<N>, Const<NC>>,
> = Backstepping<T, M, Const<N>, Const<P>, Const<NC>, D>;
/// A §5 backstepping controller with sizes chosen at run time.
pub type DBackstepping<T, M, D = ClosedForm<T, Dyn, Dyn>> = Backstepping<T, M, Dyn, Dyn, Dyn, D>;

/// The state of an [`SBackstepping`].
pub type SBacksteppingState<T, const P: usize, const NC: usize> =
    BacksteppingState<T, Const<P>, Const<NC>>;
/// The state of a [`DBackstepping`].
pub type DBacksteppingState<T> = BacksteppingState<T, Dyn, Dyn>;

/// The step output of an [`SBackstepping`].
pub type SBacksteppingOutput<T, const N: usize, const P: usize, const NC: usize> =
    BacksteppingOutput<T, Const<N>, Const<P>, Const<NC>>;
/// The step output of a [`DBackstepping`].
pub type DBacksteppingOutput<T> = BacksteppingOutput<T, Dyn, Dyn, Dyn>;
