//! Granular chains (Sec. II and V of the paper): radii, kinds, masses, contact stiffnesses.
//!
//! All quantities are in the paper's rescaled units (`eq:motion_rescaled`): the first granule has
//! radius `R_1 = 1`, masses are `m_k = R_k^3` and the contact between granules `k` and `k+1` has
//! the stiffness `r_k` of `r-prime`. Granules are numbered from 1 in the paper; this module
//! indexes them from 0 (`index 0` is the paper's granule 1) and says so wherever an index is
//! shown to a user.
//!
//! A chain is pure geometry and material: it knows nothing of integration (see
//! [`crate::integrate`]) or of the effective theory (see [`crate::effective`]).

mod decoration;

pub use decoration::{Decoration, SmallSizes};

use serde::Serialize;
use thiserror::Error;

/// Whether a granule is one of the large granules of a decorated chain or a small one between
/// them. A granule's kind is structural: the builders set it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Kind {
    /// A large granule (`R_k` in the paper).
    Large,
    /// A small decorating granule (`r` in the paper).
    Small,
}

impl Kind {
    /// The name used in JSON, CSV and on the command line (`large`, `small`).
    pub fn name(self) -> &'static str {
        match self {
            Kind::Large => "large",
            Kind::Small => "small",
        }
    }
}

/// How a chain was built; kept so outputs can say what was simulated.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Recipe {
    /// `monodisperse(N)`: N equal granules of radius 1.
    Monodisperse { large: usize },
    /// `three_grain(r)`: large, small, large.
    ThreeGrain { small_radius: f64 },
    /// `decorated(N, r)`: N large granules with one small granule between each pair.
    Decorated { large: usize, small_radius: f64 },
    /// `tapered_decorated(N, r, S)`: large radii `R_k = 1 - S (k - 1)`.
    Tapered {
        large: usize,
        small_radius: f64,
        taper: f64,
    },
    /// `decoration(recipe)`: M small granules per gap, sized per position or at random, gaps
    /// placed by a repeated pattern (a [`Decoration`] other than the paper's simple chain).
    Decoration(Decoration),
    /// `custom(radii, kinds)`.
    Custom,
}

/// Invalid chain parameters. Each variant names the field and the allowed range.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ChainError {
    #[error("large: {value} large granules given, allowed: at least {min}")]
    TooFewLarge { value: usize, min: usize },
    #[error("radius of granule {index} (counting from 1) is {value}, allowed: finite and > 0")]
    InvalidRadius { index: usize, value: f64 },
    #[error("small-radius: {value}, allowed: finite and > 0")]
    InvalidSmallRadius { value: f64 },
    #[error(
        "taper: S = {value} makes the last large radius 1 - S (N - 1) = {last} for N = {large}, \
         allowed: 0 <= S < 1/(N - 1) = {max}"
    )]
    TaperTooLarge {
        value: f64,
        large: usize,
        last: f64,
        max: f64,
    },
    #[error("exponent: n = {value}, allowed: finite and > 1")]
    InvalidExponent { value: f64 },
    #[error("radii: {count} radii given, allowed: at least 2")]
    TooFewRadii { count: usize },
    #[error("kinds: {kinds} kinds given for {radii} radii, allowed: exactly one kind per radius")]
    KindsLength { kinds: usize, radii: usize },
    #[error("smalls: {value} small granules per gap, allowed: at least 1")]
    TooFewSmalls { value: usize },
    #[error(
        "small-radii: {count} radii given for smalls = {smalls}, allowed: exactly one per \
         position in a gap"
    )]
    SmallRadiiLength { count: usize, smalls: usize },
    #[error("small-radii: radius {position} of a gap is {value}, allowed: finite and > 0")]
    InvalidSmallRadii { position: usize, value: f64 },
    #[error("small-radius-range: lo = {lo}, hi = {hi}, allowed: finite with 0 < lo <= hi")]
    InvalidSmallRadiusRange { lo: f64, hi: f64 },
    #[error(
        "pattern: {pattern}, allowed: L and S, starting with L, containing S, no two S adjacent \
         (also across the repeat)"
    )]
    InvalidPattern { pattern: String },
}

/// A one-dimensional chain of granules in rescaled units.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Chain {
    recipe: Recipe,
    radii: Vec<f64>,
    kinds: Vec<Kind>,
    masses: Vec<f64>,
    stiffnesses: Vec<f64>,
    exponent: f64,
}

/// The contact stiffness `r_k` between granules of radii `a` and `b`.
///
/// Paper label `r-prime` (Sec. II):
/// $$ r_k = \left(\frac{2 R_k R_{k+1}}{R_k + R_{k+1}}\right)^{1/2} $$
/// Domain: `a, b > 0`.
pub fn contact_stiffness(a: f64, b: f64) -> f64 {
    (2.0 * a * b / (a + b)).sqrt()
}

fn check_exponent(exponent: f64) -> Result<(), ChainError> {
    if exponent.is_finite() && exponent > 1.0 {
        Ok(())
    } else {
        Err(ChainError::InvalidExponent { value: exponent })
    }
}

fn check_small_radius(r: f64) -> Result<(), ChainError> {
    if r.is_finite() && r > 0.0 {
        Ok(())
    } else {
        Err(ChainError::InvalidSmallRadius { value: r })
    }
}

fn check_large(large: usize, min: usize) -> Result<(), ChainError> {
    if large >= min {
        Ok(())
    } else {
        Err(ChainError::TooFewLarge { value: large, min })
    }
}

impl Chain {
    fn from_radii(
        recipe: Recipe,
        radii: Vec<f64>,
        kinds: Vec<Kind>,
        exponent: f64,
    ) -> Result<Self, ChainError> {
        check_exponent(exponent)?;
        if radii.len() < 2 && !matches!(recipe, Recipe::Monodisperse { .. }) {
            return Err(ChainError::TooFewRadii { count: radii.len() });
        }
        if kinds.len() != radii.len() {
            return Err(ChainError::KindsLength {
                kinds: kinds.len(),
                radii: radii.len(),
            });
        }
        if let Some((index, &value)) = radii
            .iter()
            .enumerate()
            .find(|(_, r)| !(r.is_finite() && **r > 0.0))
        {
            return Err(ChainError::InvalidRadius {
                index: index + 1,
                value,
            });
        }
        let masses = radii.iter().map(|r| r * r * r).collect();
        let stiffnesses = radii
            .windows(2)
            .map(|w| contact_stiffness(w[0], w[1]))
            .collect();
        Ok(Chain {
            recipe,
            radii,
            kinds,
            masses,
            stiffnesses,
            exponent,
        })
    }

    /// `N` equal granules of radius 1 (an undecorated chain). Requires `N >= 1`.
    pub fn monodisperse(large: usize, exponent: f64) -> Result<Self, ChainError> {
        check_large(large, 1)?;
        Self::from_radii(
            Recipe::Monodisperse { large },
            vec![1.0; large],
            vec![Kind::Large; large],
            exponent,
        )
    }

    /// The three-grain chain of Sec. III A: large (radius 1), small (radius `r`), large.
    pub fn three_grain(small_radius: f64, exponent: f64) -> Result<Self, ChainError> {
        check_small_radius(small_radius)?;
        Self::from_radii(
            Recipe::ThreeGrain { small_radius },
            vec![1.0, small_radius, 1.0],
            vec![Kind::Large, Kind::Small, Kind::Large],
            exponent,
        )
    }

    /// The simple decorated chain of Sec. V A: `N` large granules of radius 1 with one small
    /// granule of radius `r` between each pair (`2N - 1` granules, first and last large).
    pub fn decorated(large: usize, small_radius: f64, exponent: f64) -> Result<Self, ChainError> {
        Self::decoration(&Decoration::simple(large, small_radius), exponent)
    }

    /// A decorated chain of large granules of radius 1 built by `recipe` (see [`Decoration`]).
    /// The paper's simple chain (one small granule of one radius per gap, pattern `L,S`) keeps
    /// its recipe [`Recipe::Decorated`].
    ///
    /// # Errors
    /// [`ChainError`] naming the first parameter out of range.
    pub fn decoration(recipe: &Decoration, exponent: f64) -> Result<Self, ChainError> {
        check_exponent(exponent)?;
        let (radii, kinds) = recipe.layout(|_| 1.0)?;
        let named = match recipe.simple_radius() {
            Some(small_radius) => Recipe::Decorated {
                large: recipe.large,
                small_radius,
            },
            None => Recipe::Decoration(recipe.clone()),
        };
        Self::from_radii(named, radii, kinds, exponent)
    }

    /// The linearly tapered decorated chain of Sec. V B: large radii `R_k = 1 - S (k - 1)`
    /// (k = 1..N), one small granule of radius `r` between each pair.
    pub fn tapered_decorated(
        large: usize,
        small_radius: f64,
        taper: f64,
        exponent: f64,
    ) -> Result<Self, ChainError> {
        check_large(large, 2)?;
        check_small_radius(small_radius)?;
        let last = 1.0 - taper * (large as f64 - 1.0);
        if !(taper.is_finite() && taper >= 0.0 && last > 0.0) {
            return Err(ChainError::TaperTooLarge {
                value: taper,
                large,
                last,
                max: 1.0 / (large as f64 - 1.0),
            });
        }
        let (radii, kinds) =
            Decoration::simple(large, small_radius).layout(|k| 1.0 - taper * k as f64)?;
        Self::from_radii(
            Recipe::Tapered {
                large,
                small_radius,
                taper,
            },
            radii,
            kinds,
            exponent,
        )
    }

    /// A chain of arbitrary radii. Without `kinds`, a granule is called small when it is
    /// smaller than both of its neighbours (end granules are large).
    pub fn custom(
        radii: Vec<f64>,
        kinds: Option<Vec<Kind>>,
        exponent: f64,
    ) -> Result<Self, ChainError> {
        let kinds = kinds.unwrap_or_else(|| infer_kinds(&radii));
        Self::from_radii(Recipe::Custom, radii, kinds, exponent)
    }

    /// How the chain was built.
    pub fn recipe(&self) -> &Recipe {
        &self.recipe
    }
    /// Radii `R_k`, in chain order.
    pub fn radii(&self) -> &[f64] {
        &self.radii
    }
    /// Kinds, in chain order.
    pub fn kinds(&self) -> &[Kind] {
        &self.kinds
    }
    /// Masses `m_k = R_k^3`.
    pub fn masses(&self) -> &[f64] {
        &self.masses
    }
    /// Contact stiffnesses `r_k` (`r-prime`), one per contact (length `len() - 1`).
    pub fn stiffnesses(&self) -> &[f64] {
        &self.stiffnesses
    }
    /// The exponent `n` of the contact potential (5/2 for Hertz).
    pub fn exponent(&self) -> f64 {
        self.exponent
    }
    /// Number of granules.
    pub fn len(&self) -> usize {
        self.radii.len()
    }
    /// True for a chain without granules (never produced by the builders).
    pub fn is_empty(&self) -> bool {
        self.radii.is_empty()
    }
    /// Indices (from 0) of the large granules, in chain order.
    pub fn large_indices(&self) -> Vec<usize> {
        (0..self.len())
            .filter(|&i| self.kinds[i] == Kind::Large)
            .collect()
    }
    /// Whether the chain has at least one small granule.
    pub fn has_small(&self) -> bool {
        self.kinds.contains(&Kind::Small)
    }
    /// The reason the effective theory does not apply, if a small granule is not smaller than
    /// both large granules that bound its run of small granules (the chain is still valid to
    /// simulate). In the paper's chains these are the small granule's two neighbours.
    pub fn theory_invalid_reason(&self) -> Option<String> {
        let large = self.large_indices();
        large
            .windows(2)
            .flat_map(|w| (w[0] + 1..w[1]).map(move |i| (i, w[0], w[1])))
            .find(|&(i, a, b)| self.radii[i] >= self.radii[a] || self.radii[i] >= self.radii[b])
            .map(|(i, _, _)| {
                format!(
                    "small granule {} (radius {}) is not smaller than both large granules around \
                     it",
                    i + 1,
                    self.radii[i]
                )
            })
    }
}

fn infer_kinds(radii: &[f64]) -> Vec<Kind> {
    (0..radii.len())
        .map(|i| {
            let interior = i > 0 && i + 1 < radii.len();
            if interior && radii[i] < radii[i - 1] && radii[i] < radii[i + 1] {
                Kind::Small
            } else {
                Kind::Large
            }
        })
        .collect()
}
