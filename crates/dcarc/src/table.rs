//! Off-line tables of the desired regressor `φ_d(t_k) = φ(x_d(t_k))` —
//! Remark 2 (i): DCARC's regressor depends on the reference only, so it can
//! be computed before the run and merely read on-line.
//!
//! The table borrows its storage (a `static` array on a microcontroller, a
//! `Vec` on a host), so it allocates nothing itself. Row `k` holds φ_d at
//! `t_k = t0 + k·T_s`, the sample instants of a sampled-data loop.

use crate::law::{Controller, LawDims};
use crate::model::Model;
use crate::scalar::Real;
use nalgebra::{DefaultAllocator, Dim};

/// A read-only table of `φ_d` at uniformly spaced sample instants.
#[derive(Debug, Clone, Copy)]
pub struct PhiTable<'a, T> {
    data: &'a [T],
    p: usize,
}

impl<'a, T: Real> PhiTable<'a, T> {
    /// Wraps `data` (row-major, `p` entries per sample). Returns `None` if
    /// `p == 0` or the length is not a multiple of `p`.
    pub fn new(data: &'a [T], p: usize) -> Option<Self> {
        (p > 0 && data.len().is_multiple_of(p)).then_some(Self { data, p })
    }

    /// Number of samples stored.
    pub fn len(&self) -> usize {
        self.data.len() / self.p
    }

    /// `true` if the table holds no sample.
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    /// `φ_d(t_k)`, or `None` past the end of the table.
    #[inline]
    pub fn row(&self, k: usize) -> Option<&'a [T]> {
        let start = k.checked_mul(self.p)?;
        self.data.get(start..start + self.p)
    }
}

/// Fills `data` with `φ_d(t_k)` for `k = 0, 1, …` (as many rows as fit),
/// where `y_d(t_k, out)` writes `[y_d, ẏ_d, …, y_d^(n−1)]` (at least `n`
/// entries) into `out`, a scratch buffer of length ≥ n supplied by the caller.
pub fn fill_phi_table<T: Real, M: Model<T>, N: Dim, P: Dim, NC: Dim>(
    ctrl: &Controller<T, M, N, P, NC>,
    data: &mut [T],
    t0: T,
    ts: T,
    scratch: &mut [T],
    mut y_d: impl FnMut(T, &mut [T]),
) where
    DefaultAllocator: LawDims<N, P, NC>,
{
    let p = ctrl.num_params();
    for (k, row) in data.chunks_exact_mut(p).enumerate() {
        let t = t0 + ts * crate::scalar::c::<T>(k as f64);
        y_d(t, scratch);
        ctrl.desired_regressor(scratch, row);
    }
}
