//! The constant reference.

use super::trajectory::Reference;

/// The constant reference `y_d(t) = value`; all derivatives are zero.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Constant {
    /// The constant value `y_d`.
    pub value: f64,
}

impl Reference for Constant {
    fn eval(&self, _t: f64, out: &mut [f64]) {
        out.fill(0.0);
        if let Some(y) = out.first_mut() {
            *y = self.value;
        }
    }
}
