//! Identity checks: one formula of the paper checking another.
//!
//! Each check evaluates both sides of an identity on a fixed, documented set of test points
//! spanning the domain (edges included: `n` near 1 and near 2, mass ratios 1e-6..1, `r` near 0
//! and near 1) and on [`RANDOM_POINTS`] points drawn from a ChaCha8 generator seeded with
//! [`SEED`] (the seed is part of the outcome). It returns a [`Discrepancy`]: the worst relative
//! deviation, the point where it occurred, and how many points were outside the tolerance. A
//! check passes only if every point passes.
//!
//! Each check also has a negative control ([`Variant::NegativeControl`]): a documented wrong
//! variant of one side (an exponent off by 0.1, a factor of 2) that the check must reject. A
//! check that cannot reject its control proves nothing.
//!
//! Printed special cases that disagree with the general formula (`TK`, the interior equation of
//! motion of Sec. V A) are measured, not corrected: their checks report the disagreement and
//! decompose it.
//!
//! The tolerances are named constants here (a later `prec.rs` will collect them), each set just
//! above the worst deviation measured over the test points with the margin stated.

mod closed_forms;
mod effective_checks;
mod labels;
mod printed;

pub use closed_forms::{
    binary1_elastic, compress_time_vs_quadrature, energy_along_max, eq3_condition, freq1_vs_eq3,
    max_force_general_forms, max_force_printed_vs_specialized, reduced_mass_identity,
    QuadratureCheck, COMPRESSION_FRACTIONS,
};
pub use effective_checks::{
    b_vs_derivative, interiorrenmass_printed_vs_specialized, lg2_reduces_to_eq1aa,
    lg5_reduces_to_effective_potential, lg6_reduces_to_equal_contacts, mass_partition,
    three_grain_effective_chain, LARGE_RADII, OVERLAPS, POSITION_PAIRS,
};
pub use labels::{Label, SpecialCase, LABELS, SPECIAL_CASES};
pub use printed::{
    interior_eom, tk_printed_vs_specialized, InteriorEomCheck, TkCheck, TkRow,
    COMPRESSION_PATTERNS, EOM_GRANULES, TK_CHAIN_LARGE,
};

use crate::bca::BcaError;
use crate::chain::ChainError;
use crate::effective::EffectiveError;
use crate::quadrature::QuadratureError;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use thiserror::Error;

/// The seed of every check's random test points (each check starts its own generator from it).
pub const SEED: u64 = 0x0dec_0c4a_1200_2009;

/// Number of random test points each check adds to its fixed ones.
pub const RANDOM_POINTS: usize = 200;

/// Fixed exponents: near 1, around 2 (where the BCA's validity and the printed `TK` change), the
/// Hertz value 5/2, and up to 6.
pub const EXPONENTS: &[f64] = &[
    1.001, 1.01, 1.1, 1.5, 1.9, 1.99, 2.0, 2.01, 2.1, 2.5, 3.0, 4.0, 5.0, 6.0,
];

/// Fixed small radii (large radius 1): mass ratios $m = r^3$ from 1e-6 to nearly 1.
pub const SMALL_RADII: &[f64] = &[0.01, 0.03, 0.1, 0.2, 0.3, 0.4, 0.5, 0.7, 0.9, 0.99, 0.999];

/// Fixed scales for stiffnesses, masses and velocities of one collision.
pub const SCALES: &[f64] = &[1e-6, 1e-3, 1.0, 1e3, 1e6];

/// Tolerance of `compress-time` against the quadrature of `TK-eq` (relative). The quadrature is
/// asked for [`crate::quadrature::REQUESTED_RTOL`] = 1e-13 and must reach it against the closed
/// form. Measured worst 4.9e-15 over 1950 points (n = 1.03; against 40-digit arithmetic the
/// quadrature is within 6e-16 there and the closed form, through statrs' Gamma, 4.8e-15 off):
/// margin 20.
pub const QUADRATURE_RTOL: f64 = 1e-13;

/// Tolerance of identities that only rearrange powers and products (`max-force`, `freq-1`
/// normalized by its condition number, `lg-2`/`lg-5`/`lg-6` reductions, `max-force-general`'s
/// two lines, `max1` along `max`, `eq-z1`, `interiorrenmass`, `TK` explained). Measured worst
/// 4.5e-15 (`max-force-general`'s two lines at n = 6 with scales 1e-6 and 1e6); the others stay
/// below 1e-15: margin 11.
pub const ALGEBRAIC_RTOL: f64 = 5e-14;

/// Tolerance of sums that must cancel or add up (mass partition, net force of the effective
/// equations of motion, elastic-collision energy), relative to the sum of the magnitudes.
/// Measured worst 2.3e-15 (mass partition of a 50-granule chain at n = 1.001): margin 8.
pub const CONSERVATION_RTOL: f64 = 2e-14;

/// Tolerance of `b` against the automatic derivative of `a`. Measured worst 1.9e-15 (n = 1.01,
/// overlaps 1e-3): margin 5.
pub const DERIVATIVE_RTOL: f64 = 1e-14;

/// A failure of the harness itself (a formula rejected a test point inside its domain).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum IdentityError {
    #[error(transparent)]
    Effective(#[from] EffectiveError),
    #[error(transparent)]
    Bca(#[from] BcaError),
    #[error(transparent)]
    Quadrature(#[from] QuadratureError),
    #[error(transparent)]
    Chain(#[from] ChainError),
}

/// Which side a check evaluates: the formulas as they stand, or the negative control.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Variant {
    /// The paper's formulas (printed or general, as the check states).
    AsStated,
    /// The check's documented wrong variant, which the check must reject.
    NegativeControl,
}

/// A test point: parameter names and values.
pub type Point = Vec<(&'static str, f64)>;

/// The measured discrepancy of one identity over its test points.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Discrepancy {
    /// The check's name.
    pub check: &'static str,
    /// The paper labels it relates.
    pub labels: &'static [&'static str],
    /// Formulas as stated or the negative control.
    pub variant: Variant,
    /// Relative tolerance per point.
    pub tolerance: f64,
    /// Worst relative deviation over all points (infinite if a side was not finite).
    pub worst: f64,
    /// Where the worst deviation occurred.
    pub worst_at: Point,
    /// Fixed test points evaluated.
    pub fixed_points: usize,
    /// Random test points evaluated.
    pub random_points: usize,
    /// Points whose deviation exceeded the tolerance (or was not finite).
    pub failures: usize,
    /// Seed of the random test points.
    pub seed: u64,
}

impl Discrepancy {
    /// True when every point is within the tolerance.
    pub fn passes(&self) -> bool {
        self.failures == 0 && self.fixed_points + self.random_points > 0
    }
}

/// $|a - b| / \max(|a|, |b|)$, 0 when both are equal (zero included), NaN when either is NaN.
pub fn relative_deviation(a: f64, b: f64) -> f64 {
    if a == b {
        0.0
    } else {
        (a - b).abs() / a.abs().max(b.abs())
    }
}

/// Accumulates a check's deviations.
pub(crate) struct Tally {
    d: Discrepancy,
    random: bool,
}

impl Tally {
    pub(crate) fn new(
        check: &'static str,
        labels: &'static [&'static str],
        variant: Variant,
        tolerance: f64,
    ) -> Self {
        Tally {
            d: Discrepancy {
                check,
                labels,
                variant,
                tolerance,
                worst: 0.0,
                worst_at: Vec::new(),
                fixed_points: 0,
                random_points: 0,
                failures: 0,
                seed: SEED,
            },
            random: false,
        }
    }

    /// From now on, points count as random.
    pub(crate) fn random_phase(&mut self) {
        self.random = true;
    }

    /// Records one point's deviation (NaN counts as infinite).
    pub(crate) fn record(&mut self, at: &[(&'static str, f64)], deviation: f64) {
        let deviation = if deviation.is_nan() {
            f64::INFINITY
        } else {
            deviation
        };
        if self.random {
            self.d.random_points += 1;
        } else {
            self.d.fixed_points += 1;
        }
        if deviation > self.d.tolerance {
            self.d.failures += 1;
        }
        if deviation > self.d.worst || self.d.worst_at.is_empty() {
            self.d.worst = deviation;
            self.d.worst_at = at.to_vec();
        }
    }

    pub(crate) fn finish(self) -> Discrepancy {
        self.d
    }
}

/// The generator of a check's random points.
pub(crate) fn generator() -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(SEED)
}

/// Uniform in `[lo, hi)`.
pub(crate) fn uniform(rng: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * rng.random::<f64>()
}

/// Log-uniform in `[lo, hi)`.
pub(crate) fn log_uniform(rng: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
    uniform(rng, lo.ln(), hi.ln()).exp()
}

/// An exponent in (1.001, 6], log-uniform in `n - 1` so that `n` near 1 is well sampled.
pub(crate) fn random_exponent(rng: &mut ChaCha8Rng) -> f64 {
    1.0 + log_uniform(rng, 1e-3, 5.0)
}

/// A small radius in [0.01, 0.999), log-uniform.
pub(crate) fn random_small_radius(rng: &mut ChaCha8Rng) -> f64 {
    log_uniform(rng, 0.01, 0.999)
}
