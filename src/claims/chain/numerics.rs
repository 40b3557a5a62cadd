//! The shared numerical tools ([`crate::numerics`]) as measurement steps: their failures as
//! [`ChainClaimError`]s.

use super::ChainClaimError;
pub use crate::numerics::{brent_root, median, LineFit, NoBracket, Root};

impl From<NoBracket> for ChainClaimError {
    fn from(e: NoBracket) -> Self {
        ChainClaimError::Numerics {
            what: "brent root",
            reason: e.to_string(),
        }
    }
}

/// The least-squares line through `(x_i, y_i)` ([`crate::numerics::line_fit`]) as a measurement
/// step.
///
/// # Errors
/// [`ChainClaimError::Numerics`] for fewer than two points, lengths that differ, non-finite
/// values, or all `x` equal.
pub fn line_fit(x: &[f64], y: &[f64]) -> Result<LineFit, ChainClaimError> {
    crate::numerics::line_fit(x, y).ok_or_else(|| ChainClaimError::Numerics {
        what: "line fit",
        reason: format!(
            "{} x and {} y values, allowed: equal lengths >= 2, finite, at least two distinct x",
            x.len(),
            y.len()
        ),
    })
}
