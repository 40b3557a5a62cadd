//! The paper's claims as checks (issue 5); [`chain`] holds the long-chain measurements.
pub mod chain;
