//! The step-size controller: how far a step's error norm lets the next step grow or shrink.
//!
//! Measured and left out: scaling the first step of a change of variable by what the first
//! attempts of earlier ones allowed (a running geometric mean per kind) moved the rejections
//! of the steps before a release from the first attempt to the second and added steps (canonical
//! scene at rtol 1e-8: 3082 steps against 2772, 57873 right-hand sides against 52883).

/// Safety factor of the step-size controller.
pub(super) const SAFETY: f64 = 0.9;
/// Exponent of the controller: the estimate is of 5th order, so the local error is O(h^6).
pub(super) const CONTROL_EXPONENT: f64 = 1.0 / 6.0;
/// Bounds of one step-size change.
pub(super) const FAC_MIN: f64 = 0.2;
pub(super) const FAC_MAX: f64 = 5.0;

/// The factor by which the step after one of error norm `err` changes.
pub(super) fn factor(err: f64) -> f64 {
    if err == 0.0 {
        FAC_MAX
    } else if err.is_finite() {
        (SAFETY * err.powf(-CONTROL_EXPONENT)).clamp(FAC_MIN, FAC_MAX)
    } else {
        FAC_MIN
    }
}
