//! Coefficients of the Dormand-Prince 8(5,3) pair (placeholder until the stepper lands).
