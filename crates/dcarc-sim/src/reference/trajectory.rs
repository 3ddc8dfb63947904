//! What every reference is: `y_d(t)` with any number of its time derivatives.

/// A reference trajectory `y_d(t)` together with its time derivatives.
pub trait Reference: Send + Sync {
    /// Writes `y_d(t), ẏ_d(t), …, y_d^{(m-1)}(t)` into `out` (`m = out.len()`).
    fn eval(&self, t: f64, out: &mut [f64]);
}
