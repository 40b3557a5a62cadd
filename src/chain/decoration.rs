//! Decorated chains beyond the paper's: several small granules per gap, small radii that vary
//! from position to position or at random, and runs of large granules.
//!
//! A [`Decoration`] is a recipe: a pattern of large (`L`) and gap (`S`) entries repeated along
//! the chain until `large` large granules are placed, each `S` a gap of `smalls` small granules
//! sized by [`SmallSizes`]. The kinds come from the recipe, never from the radii: two adjacent
//! small granules of a gap are both small.

use super::{check_large, check_small_radius, ChainError, Kind};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

/// How the small granules of a [`Decoration`] are sized.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum SmallSizes {
    /// Every small granule has this radius.
    One { radius: f64 },
    /// One radius per position in a gap (as many as small granules per gap), the same in every
    /// gap.
    PerPosition { radii: Vec<f64> },
    /// Each small granule's radius drawn uniformly from `[lo, hi]`, gap by gap along the chain,
    /// from a ChaCha8 generator seeded with `seed` (the same seed gives the same chain).
    Random { lo: f64, hi: f64, seed: u64 },
}

/// A decorated chain's recipe (large granules of radius 1).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Decoration {
    /// Number N of large granules (>= 2).
    pub large: usize,
    /// Small granules per gap, M (>= 1).
    pub smalls: usize,
    /// Their radii.
    pub sizes: SmallSizes,
    /// The repeated pattern: `L` a large granule, `S` a gap. It starts with `L`, contains an
    /// `S`, and has no two `S` adjacent (also across the repeat). The paper's chain is `L,S`.
    pub pattern: Vec<Kind>,
}

/// The letters of a pattern, for messages (`L,L,S`).
fn pattern_text(pattern: &[Kind]) -> String {
    pattern
        .iter()
        .map(|k| match k {
            Kind::Large => "L",
            Kind::Small => "S",
        })
        .collect::<Vec<_>>()
        .join(",")
}

fn check_pattern(pattern: &[Kind]) -> Result<(), ChainError> {
    let len = pattern.len();
    let gaps_adjacent =
        (0..len).any(|i| pattern[i] == Kind::Small && pattern[(i + 1) % len] == Kind::Small);
    let ok = pattern.first() == Some(&Kind::Large) && pattern.contains(&Kind::Small);
    if ok && !gaps_adjacent {
        Ok(())
    } else {
        Err(ChainError::InvalidPattern {
            pattern: pattern_text(pattern),
        })
    }
}

fn check_sizes(sizes: &SmallSizes, smalls: usize) -> Result<(), ChainError> {
    match sizes {
        SmallSizes::One { radius } => check_small_radius(*radius),
        SmallSizes::PerPosition { radii } => {
            if radii.len() != smalls {
                return Err(ChainError::SmallRadiiLength {
                    count: radii.len(),
                    smalls,
                });
            }
            match radii.iter().position(|r| !(r.is_finite() && *r > 0.0)) {
                Some(i) => Err(ChainError::InvalidSmallRadii {
                    position: i + 1,
                    value: radii[i],
                }),
                None => Ok(()),
            }
        }
        SmallSizes::Random { lo, hi, .. } => {
            if lo.is_finite() && hi.is_finite() && *lo > 0.0 && lo <= hi {
                Ok(())
            } else {
                Err(ChainError::InvalidSmallRadiusRange { lo: *lo, hi: *hi })
            }
        }
    }
}

/// A uniform number in [0, 1) from the generator's next 53 bits: written out here so that a
/// seed gives the same radii whatever the `rand` version's sampling algorithms.
fn unit_interval(rng: &mut ChaCha8Rng) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// The radius of each small granule in turn.
enum SizeSource<'a> {
    One(f64),
    PerPosition(&'a [f64]),
    Random {
        lo: f64,
        hi: f64,
        rng: Box<ChaCha8Rng>,
    },
}

impl SizeSource<'_> {
    fn next(&mut self, position: usize) -> f64 {
        match self {
            SizeSource::One(r) => *r,
            SizeSource::PerPosition(radii) => radii[position],
            SizeSource::Random { lo, hi, rng } => *lo + (*hi - *lo) * unit_interval(rng),
        }
    }
}

impl Decoration {
    /// The paper's simple decorated chain (Sec. V A): one small granule of radius `r` per gap.
    pub fn simple(large: usize, small_radius: f64) -> Self {
        Decoration {
            large,
            smalls: 1,
            sizes: SmallSizes::One {
                radius: small_radius,
            },
            pattern: vec![Kind::Large, Kind::Small],
        }
    }

    /// The paper's chain when this recipe is one (one small granule of one radius per gap,
    /// pattern `L,S`): its small radius.
    pub fn simple_radius(&self) -> Option<f64> {
        match self.sizes {
            SmallSizes::One { radius }
                if self.smalls == 1 && self.pattern == [Kind::Large, Kind::Small] =>
            {
                Some(radius)
            }
            _ => None,
        }
    }

    /// Checks every parameter: an error names the field and the allowed range.
    ///
    /// # Errors
    /// [`ChainError`] for the first parameter out of range.
    pub fn validate(&self) -> Result<(), ChainError> {
        check_large(self.large, 2)?;
        if self.smalls == 0 {
            return Err(ChainError::TooFewSmalls { value: 0 });
        }
        check_sizes(&self.sizes, self.smalls)?;
        check_pattern(&self.pattern)
    }

    /// Radii and kinds in chain order, large radius from `large_radius(k)` (k = 0..N).
    ///
    /// # Errors
    /// [`ChainError`] as [`Decoration::validate`].
    pub fn layout(
        &self,
        large_radius: impl Fn(usize) -> f64,
    ) -> Result<(Vec<f64>, Vec<Kind>), ChainError> {
        self.validate()?;
        let mut sizes = match &self.sizes {
            SmallSizes::One { radius } => SizeSource::One(*radius),
            SmallSizes::PerPosition { radii } => SizeSource::PerPosition(radii),
            SmallSizes::Random { lo, hi, seed } => SizeSource::Random {
                lo: *lo,
                hi: *hi,
                rng: Box::new(ChaCha8Rng::seed_from_u64(*seed)),
            },
        };
        let (mut radii, mut kinds) = (Vec::new(), Vec::new());
        let mut placed = 0;
        for &entry in self.pattern.iter().cycle() {
            match entry {
                Kind::Large => {
                    radii.push(large_radius(placed));
                    kinds.push(Kind::Large);
                    placed += 1;
                    if placed == self.large {
                        break;
                    }
                }
                Kind::Small => {
                    for position in 0..self.smalls {
                        radii.push(sizes.next(position));
                        kinds.push(Kind::Small);
                    }
                }
            }
        }
        Ok((radii, kinds))
    }

    /// Number of granules of the chain this recipe builds, without building it (saturating).
    pub fn granules(&self) -> u64 {
        let per_cycle = |kind| self.pattern.iter().filter(|&&k| k == kind).count() as u64;
        let (l, s) = (per_cycle(Kind::Large).max(1), per_cycle(Kind::Small));
        let large = self.large as u64;
        // Gaps: one per S entry met before the last large granule.
        let full_cycles = large.saturating_sub(1) / l;
        let rest = large - full_cycles.saturating_mul(l);
        let rest_gaps = self.pattern_prefix_gaps(rest as usize);
        let gaps = full_cycles.saturating_mul(s).saturating_add(rest_gaps);
        large.saturating_add(gaps.saturating_mul(self.smalls as u64))
    }

    /// Gaps in the pattern before its `count`-th large entry.
    fn pattern_prefix_gaps(&self, count: usize) -> u64 {
        let mut seen = 0;
        let mut gaps = 0;
        for &k in &self.pattern {
            if k == Kind::Large {
                seen += 1;
                if seen == count {
                    break;
                }
            } else {
                gaps += 1;
            }
        }
        gaps
    }
}
