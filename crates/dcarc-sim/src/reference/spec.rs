//! The reference as a scenario file writes it (`kind = "…"`): its fields, their checks and
//! the evaluator it builds.

use super::constant::Constant;
use super::filtered_square::{FilteredSquare, MAX_FILTER_ORDER};
use super::point_to_point::{PointToPoint, MAX_SMOOTHNESS};
use super::sinusoids::{SineTerm, Sinusoids};
use super::trajectory::Reference;
use crate::error::FieldError;
use crate::rules::{at, finite, non_negative, positive};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// A reference as written in a scenario file (`kind = "…"`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
#[non_exhaustive]
pub enum ReferenceSpec {
    /// `y_d = value`; see [`Constant`].
    Constant {
        /// The constant value.
        value: f64,
    },
    /// `y_d = offset + Σ A sin(2π f t + φ)`; see [`Sinusoids`].
    Sinusoids {
        /// Constant offset (default 0).
        #[serde(default)]
        offset: f64,
        /// At least one term.
        terms: Vec<SineTerm>,
    },
    /// Smooth polynomial move; see [`PointToPoint`].
    PointToPoint {
        /// Start value.
        y0: f64,
        /// End value.
        y1: f64,
        /// Start time (default 0), s.
        #[serde(default)]
        t0: f64,
        /// Duration of one move, `> 0`, s.
        duration: f64,
        /// Number of derivatives vanishing at both ends, `≤ MAX_SMOOTHNESS`.
        smoothness: usize,
        /// Dwell time before moving back (periodic); absent for a single move.
        #[serde(default)]
        return_after: Option<f64>,
    },
    /// Square wave through `(ω/(s+ω))^order`; see [`FilteredSquare`].
    FilteredSquare {
        /// Mean value (default 0).
        #[serde(default)]
        offset: f64,
        /// Half the peak-to-peak height.
        amplitude: f64,
        /// Period `> 0`, s.
        period: f64,
        /// Corner frequency `> 0`, rad/s.
        omega: f64,
        /// Filter order, `1 ≤ order ≤ MAX_FILTER_ORDER`.
        order: usize,
    },
}

impl ReferenceSpec {
    /// Checks every field; `path` is the dotted path of this reference in the
    /// scenario (e.g. `reference`), and the error names `{path}.{field}`.
    pub fn validate(&self, path: &str) -> Result<(), FieldError> {
        match self {
            Self::Constant { value } => finite(&at(path, "value"), *value),
            Self::Sinusoids { offset, terms } => {
                finite(&at(path, "offset"), *offset)?;
                if terms.is_empty() {
                    return Err(FieldError::new(
                        format!("{path}.terms"),
                        "[]",
                        "must contain at least one term",
                    ));
                }
                for (i, term) in terms.iter().enumerate() {
                    let p = format!("{path}.terms[{i}]");
                    finite(&at(&p, "amplitude"), term.amplitude)?;
                    non_negative(&at(&p, "frequency_hz"), term.frequency_hz)?;
                    finite(&at(&p, "phase_rad"), term.phase_rad)?;
                }
                Ok(())
            }
            Self::PointToPoint {
                y0,
                y1,
                t0,
                duration,
                smoothness,
                return_after,
            } => {
                finite(&at(path, "y0"), *y0)?;
                finite(&at(path, "y1"), *y1)?;
                finite(&at(path, "t0"), *t0)?;
                positive(&at(path, "duration"), *duration)?;
                if *smoothness > MAX_SMOOTHNESS {
                    return Err(FieldError::new(
                        format!("{path}.smoothness"),
                        smoothness,
                        format!("must be <= {MAX_SMOOTHNESS}"),
                    ));
                }
                if let Some(dwell) = return_after {
                    non_negative(&at(path, "return_after"), *dwell)?;
                }
                Ok(())
            }
            Self::FilteredSquare {
                offset,
                amplitude,
                period,
                omega,
                order,
            } => {
                finite(&at(path, "offset"), *offset)?;
                finite(&at(path, "amplitude"), *amplitude)?;
                positive(&at(path, "period"), *period)?;
                positive(&at(path, "omega"), *omega)?;
                // An evaluation sums the switchings whose transients are still
                // alive (about 700/ω s back): a period far below 1/ω would make
                // that sum huge (and such a square wave is filtered to its mean).
                if period * omega < 1.0 {
                    return Err(FieldError::new(
                        format!("{path}.period"),
                        period,
                        format!("must be >= 1/omega = {} (period · omega >= 1)", 1.0 / omega),
                    ));
                }
                if !(1..=MAX_FILTER_ORDER).contains(order) {
                    return Err(FieldError::new(
                        format!("{path}.order"),
                        order,
                        format!("must lie in [1, {MAX_FILTER_ORDER}]"),
                    ));
                }
                Ok(())
            }
        }
    }

    /// Builds the evaluator. Call [`validate`](Self::validate) first: an
    /// invalid spec builds, but its values are meaningless (e.g. NaN).
    pub fn build(&self) -> Box<dyn Reference> {
        match self {
            Self::Constant { value } => Box::new(Constant { value: *value }),
            Self::Sinusoids { offset, terms } => Box::new(Sinusoids {
                offset: *offset,
                terms: terms.clone(),
            }),
            Self::PointToPoint {
                y0,
                y1,
                t0,
                duration,
                smoothness,
                return_after,
            } => Box::new(PointToPoint {
                y0: *y0,
                y1: *y1,
                t0: *t0,
                duration: *duration,
                smoothness: *smoothness,
                return_after: *return_after,
            }),
            Self::FilteredSquare {
                offset,
                amplitude,
                period,
                omega,
                order,
            } => Box::new(FilteredSquare {
                offset: *offset,
                amplitude: *amplitude,
                period: *period,
                omega: *omega,
                order: *order,
            }),
        }
    }
}
