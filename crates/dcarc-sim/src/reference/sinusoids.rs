//! A sum of sinusoids with its derivatives in closed form.

use super::trajectory::Reference;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// One sinusoidal term `A sin(2π f t + φ)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SineTerm {
    /// Amplitude `A`.
    pub amplitude: f64,
    /// Frequency `f` in Hz.
    pub frequency_hz: f64,
    /// Phase `φ` in rad (default 0).
    #[serde(default)]
    pub phase_rad: f64,
}

/// A sum of sinusoids,
///
/// ```text
/// y_d(t)     = offset + Σ_i A_i sin(ω_i t + φ_i),        ω_i = 2π f_i
/// y_d^(k)(t) =          Σ_i A_i ω_i^k sin(ω_i t + φ_i + kπ/2),   k ≥ 1
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Sinusoids {
    /// Constant offset added to the sum.
    pub offset: f64,
    /// The sinusoidal terms.
    pub terms: Vec<SineTerm>,
}

impl Reference for Sinusoids {
    fn eval(&self, t: f64, out: &mut [f64]) {
        out.fill(0.0);
        if out.is_empty() {
            return;
        }
        out[0] = self.offset;
        for term in &self.terms {
            let w = 2.0 * PI * term.frequency_hz;
            let (s, c) = (w * t + term.phase_rad).sin_cos();
            // sin(θ + kπ/2) cycles through s, c, -s, -c.
            let cycle = [s, c, -s, -c];
            let mut scale = term.amplitude;
            for (k, o) in out.iter_mut().enumerate() {
                *o += scale * cycle[k % 4];
                scale *= w;
            }
        }
    }
}
