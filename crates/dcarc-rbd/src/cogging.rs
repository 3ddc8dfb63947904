//! The cogging terms of one joint (R2): harmonics of the joint position over a pitch, in
//! fixed-size storage.

use dcarc::scalar::{c, to_f64};
use dcarc::Real;

/// Most cogging harmonics one joint can carry.
pub const MAX_HARMONICS: usize = 8;

/// Cogging terms of one joint: columns `sin(2π k q / pitch)`, `cos(2π k q / pitch)` for each
/// harmonic `k`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cogging<T: Real> {
    pitch: T,
    harmonics: [u16; MAX_HARMONICS],
    count: usize,
}

impl<T: Real> Cogging<T> {
    /// The terms of `harmonics` over `pitch`; the caller has checked both (a positive finite
    /// pitch, 1 to [`MAX_HARMONICS`] distinct harmonics ≥ 1).
    pub(crate) fn new(pitch: T, harmonics: &[u16]) -> Self {
        let mut h = [0u16; MAX_HARMONICS];
        h[..harmonics.len()].copy_from_slice(harmonics);
        Self {
            pitch,
            harmonics: h,
            count: harmonics.len(),
        }
    }

    /// The same terms in another scalar type (through `f64`).
    pub(crate) fn cast<U: Real>(&self) -> Cogging<U> {
        Cogging {
            pitch: c::<U>(to_f64(self.pitch)),
            harmonics: self.harmonics,
            count: self.count,
        }
    }

    /// The pitch (m for a prismatic joint, rad for a revolute one).
    pub fn pitch(&self) -> T {
        self.pitch
    }

    /// The harmonics `k`, in the order of their columns.
    pub fn harmonics(&self) -> &[u16] {
        &self.harmonics[..self.count]
    }
}
