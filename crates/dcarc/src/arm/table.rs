//! Off-line tables of the desired regressor `Y_d(t_k) = Y(q_d, q̇_d, q̇_d, q̈_d)(t_k)`
//! (R7): DCARC's (and DCAL's, DRC's) regressor depends on the reference
//! only, so it can be computed before the run and merely read on-line.
//!
//! The table borrows its storage (a `static` array on a microcontroller, a
//! `Vec` on a host), so it allocates nothing itself. Sample `k` holds
//! `Y_d(t_k)`, `t_k = t0 + k·T_s`, column-major `n × p` (`n·p` entries), written
//! by the same [`ArmModel::regressor`] call the on-line law makes, so a law
//! reading the table computes bit for bit what it computes on-line.

use crate::arm::model::ArmModel;
use crate::scalar::{c, Real};

/// A read-only table of `Y_d` at uniformly spaced sample instants.
#[derive(Debug, Clone, Copy)]
pub struct YdTable<'a, T> {
    data: &'a [T],
    np: usize,
}

impl<'a, T: Real> YdTable<'a, T> {
    /// Wraps `data` (`n·p` entries per sample, each column-major `n × p`).
    /// Returns `None` if `n·p == 0` or the length is not a multiple of `n·p`.
    pub fn new(data: &'a [T], joints: usize, params: usize) -> Option<Self> {
        let np = joints.checked_mul(params)?;
        (np > 0 && data.len().is_multiple_of(np)).then_some(Self { data, np })
    }

    /// Number of samples stored.
    pub fn len(&self) -> usize {
        self.data.len() / self.np
    }

    /// `true` if the table holds no sample.
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    /// `Y_d(t_k)` (column-major `n × p`), or `None` past the end of the table:
    /// what [`crate::arm::ArmInput::y_d`] takes.
    #[inline]
    pub fn sample(&self, k: usize) -> Option<&'a [T]> {
        let start = k.checked_mul(self.np)?;
        self.data.get(start..start.checked_add(self.np)?)
    }
}

/// Fills `data` with `Y_d(t_k)` for `k = 0, 1, …` (as many samples as fit,
/// `n·p` entries each) and returns the number of samples written.
/// `reference(t_k, q_d, dq_d, ddq_d)` writes the reference and its first two
/// derivatives at `t_k` into the three length-`n` slices; `scratch` (length
/// `≥ 3n`) holds them. Allocation-free. Returns 0 when `scratch` is too short.
pub fn fill_yd_table<T: Real, M: ArmModel<T>>(
    model: &M,
    data: &mut [T],
    t0: T,
    ts: T,
    scratch: &mut [T],
    mut reference: impl FnMut(T, &mut [T], &mut [T], &mut [T]),
) -> usize {
    let n = model.joints();
    let np = n * model.num_params();
    if np == 0 || scratch.len() < 3 * n {
        return 0;
    }
    let (q_d, rest) = scratch.split_at_mut(n);
    let (dq_d, rest) = rest.split_at_mut(n);
    let ddq_d = &mut rest[..n];
    let mut written = 0;
    for (k, block) in data.chunks_exact_mut(np).enumerate() {
        let t = t0 + ts * c::<T>(k as f64);
        reference(t, q_d, dq_d, ddq_d);
        model.regressor(q_d, dq_d, dq_d, ddq_d, block);
        written += 1;
    }
    written
}
