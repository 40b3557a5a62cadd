//! The effective undecorated chain of Sec. III B, built from a decorated chain.

use super::{check_exponent, check_positive, EffectiveError, Reduction, Validity};
use crate::chain::Chain;
use serde::Serialize;

/// The initial condition of an effective chain.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum EffectiveStart {
    /// Velocity 1 on the first effective granule, as the paper's BCA assumes (`binary-1`).
    Paper,
    /// The momentum of the decorated chain's first granule, $m_1 \cdot 1$, on the first
    /// effective granule: velocity $m_1/\mu_1$ (that is $1/\mu_1$ for the paper's chains, where
    /// $m_1 = R_1^3 = 1$).
    MomentumMatched,
}

/// The effective undecorated chain of Sec. III B: large granules only, in chain order.
///
/// Built by [`Reduction`] (its module documentation has the derivation). Which formula gives
/// each piece, for the paper's chains L S L S ... S L (any large and small radii):
/// - masses: `mb` ([`super::first_mass`]) for the first granule, `ma`
///   ([`super::interior_mass`]) for the interior ones, `mc` ([`super::last_mass`]) for the last,
///   each with the actual masses of its small neighbours;
/// - stiffness of the contact between effective granules $k$ and $k+1$: `lg-6`
///   ([`super::effective_stiffness`]) of the small granule's two contacts,
///   $r_k = \sqrt{2R_k r/(R_k+r)}$ (`r-prime`, [`crate::chain::contact_stiffness`], with the
///   actual neighbours' radii);
/// - interaction: $\zeta_k (x_k - x_{k+1})_+^{n-1}$ (`lg-5`), exponent `n` of the chain;
/// - radii: the large granules' $R_k$;
/// - initial velocity on the first granule: [`EffectiveStart`].
///
/// For any other decoration (several small granules between two large ones, runs of large
/// granules) the same builder gives the generalizations: the run's contacts in series for the
/// stiffness, each small mass shared between the two large granules of its run.
///
/// For the three-grain chain this is two granules of mass `massren` $1 + m/2$ with stiffness
/// $\mathcal R/2^{n-1}$ (`effective-potential`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EffectiveChain {
    masses: Vec<f64>,
    stiffnesses: Vec<f64>,
    radii: Vec<f64>,
    exponent: f64,
    start: EffectiveStart,
    initial_velocity: f64,
    validity: Validity,
}

impl EffectiveChain {
    /// The effective chain of a decorated chain (see the type's documentation for which formula
    /// gives each piece), from [`Reduction::of`].
    ///
    /// # Errors
    /// [`EffectiveError::NoSmallGranules`] for a chain without small granules,
    /// [`EffectiveError::SmallAtEnd`] when the first or the last granule is small.
    pub fn of(chain: &Chain, start: EffectiveStart) -> Result<Self, EffectiveError> {
        let n = check_exponent(chain.exponent())?;
        let reduction = Reduction::of(chain)?;
        let stiffnesses = reduction.links.iter().map(|l| l.series.stiffness).collect();
        let radii = reduction.large.iter().map(|&i| chain.radii()[i]).collect();
        let masses = reduction.masses;
        let initial_velocity = match start {
            EffectiveStart::Paper => 1.0,
            EffectiveStart::MomentumMatched => chain.masses()[0] / masses[0],
        };
        let validity = match chain.theory_invalid_reason() {
            None => Validity::ok(),
            Some(reason) => Validity::invalid(reason),
        };
        Ok(EffectiveChain {
            masses,
            stiffnesses,
            radii,
            exponent: n,
            start,
            initial_velocity,
            validity,
        })
    }

    /// An effective chain given by its parts (for undecorated or hand-made effective chains):
    /// `masses` and `radii` of length N >= 2, `stiffnesses` of length N - 1, all positive,
    /// initial velocity on the first granule.
    ///
    /// # Errors
    /// [`EffectiveError`] naming the first part outside its domain.
    pub fn from_parts(
        masses: Vec<f64>,
        stiffnesses: Vec<f64>,
        radii: Vec<f64>,
        exponent: f64,
        initial_velocity: f64,
    ) -> Result<Self, EffectiveError> {
        let n = check_exponent(exponent)?;
        let count = masses.len();
        let lengths = [
            ("masses", count, count.max(2)),
            ("stiffnesses", stiffnesses.len(), count.max(2) - 1),
            ("radii", radii.len(), count.max(2)),
        ];
        for (name, count, expected) in lengths {
            if count != expected {
                return Err(EffectiveError::LengthMismatch {
                    name,
                    count,
                    expected,
                });
            }
        }
        for &v in masses.iter() {
            check_positive("masses", v)?;
        }
        for &v in stiffnesses.iter() {
            check_positive("stiffnesses", v)?;
        }
        for &v in radii.iter() {
            check_positive("radii", v)?;
        }
        check_positive("initial_velocity", initial_velocity)?;
        Ok(EffectiveChain {
            masses,
            stiffnesses,
            radii,
            exponent: n,
            start: EffectiveStart::Paper,
            initial_velocity,
            validity: Validity::ok(),
        })
    }

    /// Renormalized masses $\mu_k$ (`mb`, `ma`, ..., `ma`, `mc`).
    pub fn masses(&self) -> &[f64] {
        &self.masses
    }
    /// Effective contact stiffnesses $\zeta_k(n)$ (`lg-6`), one per contact (length `len() - 1`).
    pub fn stiffnesses(&self) -> &[f64] {
        &self.stiffnesses
    }
    /// Radii $R_k$ of the large granules.
    pub fn radii(&self) -> &[f64] {
        &self.radii
    }
    /// The exponent `n` of the contact law.
    pub fn exponent(&self) -> f64 {
        self.exponent
    }
    /// Number of effective granules (large granules of the decorated chain).
    pub fn len(&self) -> usize {
        self.masses.len()
    }
    /// Never true for a constructed chain (at least two granules).
    pub fn is_empty(&self) -> bool {
        self.masses.is_empty()
    }
    /// Initial velocity of the first effective granule (all others at rest).
    pub fn initial_velocity(&self) -> f64 {
        self.initial_velocity
    }
    /// Which initial condition was chosen.
    pub fn start(&self) -> EffectiveStart {
        self.start
    }
    /// Whether the effective theory applies to the decorated chain (every small granule smaller
    /// than both neighbours).
    pub fn validity(&self) -> &Validity {
        &self.validity
    }
    /// Total mass $\sum_k \mu_k$.
    pub fn total_mass(&self) -> f64 {
        self.masses.iter().sum()
    }
}
