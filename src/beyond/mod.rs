//! Beyond the paper: the effective chain for any decoration, measured against the exact
//! dynamics.
//!
//! The paper's scheme covers one small granule of one size between large ones; its conclusions
//! name what is left: small granules of varying size, runs of large granules, and several small
//! granules per gap ("a more extensive generalization"). [`crate::effective::Reduction`]
//! reduces any of them; [`crate::effective::FullMassChain`] keeps the full mass matrix of the
//! same constraint, where the paper keeps its row sums. This module runs the verification
//! families of `verification/beyond.toml` on both:
//!
//! | module | what |
//! |---|---|
//! | [`full_mass_dynamics`] | $\mathsf M\ddot x = F(x)$ integrated (`ode_solvers` Dop853, a Thomas solve per right-hand side), peaks and arrivals |
//! | [`to_arrival`] | an exact or row-sum run stopped when the pulse reaches a large granule |
//! | [`mod@families`] | the families, one chain at a time: the measure of Fig. 9 for both reductions, BCA arrival times, verdicts |
//! | [`expectations`] | `verification/beyond.toml`, read and compared |
//!
//! These are extensions, not claims of the paper: their rules are in [`crate::prec`]
//! ([`crate::prec::BEYOND_VALIDITY`], [`crate::prec::BEYOND_ARRIVAL`],
//! [`crate::prec::BEYOND_CLOSER_FACTOR`]), their expectations in `verification/beyond.toml`,
//! written before they were measured, and `decochain verify` does not run them (the report
//! does).

pub mod expectations;
pub mod families;
pub mod full_mass_dynamics;
pub mod to_arrival;

pub use expectations::{Comparison, Expectation, Expectations};
pub use families::{
    families, Family, FamilyKind, Measure, Member, MemberOutcome, ReductionKind, FAMILY_LARGE,
    FAMILY_TARGET,
};
pub use full_mass_dynamics::{run_full_mass, FullMassRun};

use crate::claims::chain::ChainClaimError;
use crate::scene::SceneError;
use thiserror::Error;

/// The harness failed (not a family failing its rule).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum BeyondError {
    /// A scene, a formula, the effective chain or its force kernel failed (as in the chain
    /// claims).
    #[error(transparent)]
    Chain(#[from] ChainClaimError),
    /// A run's observers or integrator rejected their input.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// The target granule is not in the chain.
    #[error("target: large granule {target}, allowed: 2..={large}")]
    Target { target: usize, large: usize },
    /// An exact or row-sum run ended before the pulse reached the target.
    #[error("{what}: the run stopped with {stop} at t = {t} before the pulse reached large granule {target}")]
    NotArrived {
        what: String,
        stop: &'static str,
        t: f64,
        target: usize,
    },
    /// The full-matrix run failed.
    #[error("full-matrix run: {reason}")]
    FullMassRun { reason: String },
    /// `verification/beyond.toml` does not parse or misses a family.
    #[error("verification/beyond.toml: {reason}")]
    Expectations { reason: String },
}
