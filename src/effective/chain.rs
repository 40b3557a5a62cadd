//! The effective undecorated chain of Sec. III B, built from a decorated chain.

use super::{
    check_exponent, check_positive, effective_stiffness, first_mass, interior_mass, last_mass,
    EffectiveError, SmallGranule, Validity,
};
use crate::chain::{Chain, Kind};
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
/// Which formula gives each piece, for a decorated chain L S L S ... S L (any large and small
/// radii, as long as the kinds alternate):
/// - masses: `mb` ([`first_mass`]) for the first granule, `ma` ([`interior_mass`]) for the
///   interior ones, `mc` ([`last_mass`]) for the last, each with the actual masses of its small
///   neighbours;
/// - stiffness of the contact between effective granules $k$ and $k+1$: `lg-6`
///   ([`effective_stiffness`]) of the small granule's two contacts, $r_k = \sqrt{2R_k r/(R_k+r)}$
///   (`r-prime`, [`crate::chain::contact_stiffness`], with the actual neighbours' radii);
/// - interaction: $\zeta_k (x_k - x_{k+1})_+^{n-1}$ (`lg-5`), exponent `n` of the chain;
/// - radii: the large granules' $R_k$;
/// - initial velocity on the first granule: [`EffectiveStart`].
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

fn kind_name(kind: Kind) -> &'static str {
    kind.name()
}

fn check_alternating(chain: &Chain) -> Result<(), EffectiveError> {
    if !chain.has_small() {
        return Err(EffectiveError::NoSmallGranules { field: "kinds" });
    }
    let kinds = chain.kinds();
    let last = kinds.len() - 1;
    for (i, &kind) in kinds.iter().enumerate() {
        let expected = if i % 2 == 0 || i == last {
            Kind::Large
        } else {
            Kind::Small
        };
        if kind != expected {
            return Err(EffectiveError::NotAlternating {
                index: i + 1,
                found: kind_name(kind),
                expected: kind_name(expected),
            });
        }
    }
    if last % 2 == 1 {
        // Even length with both ends large: the last granule follows a large one.
        return Err(EffectiveError::NotAlternating {
            index: last + 1,
            found: kind_name(Kind::Large),
            expected: kind_name(Kind::Small),
        });
    }
    Ok(())
}

impl EffectiveChain {
    /// The effective chain of a decorated chain (see the type's documentation for which formula
    /// gives each piece).
    ///
    /// # Errors
    /// [`EffectiveError::NoSmallGranules`] for a chain without small granules,
    /// [`EffectiveError::NotAlternating`] when the kinds are not L S L ... S L.
    pub fn of(chain: &Chain, start: EffectiveStart) -> Result<Self, EffectiveError> {
        check_alternating(chain)?;
        let n = check_exponent(chain.exponent())?;
        let (m, s) = (chain.masses(), chain.stiffnesses());
        let small = |i: usize| SmallGranule {
            mass: m[i],
            left_stiffness: s[i - 1],
            right_stiffness: s[i],
        };
        let count = chain.len().div_ceil(2);
        let mut masses = Vec::with_capacity(count);
        for k in 0..count {
            let i = 2 * k;
            let mu = if k == 0 {
                first_mass(m[i], small(i + 1), n)?
            } else if k + 1 == count {
                last_mass(m[i], small(i - 1), n)?
            } else {
                interior_mass(m[i], small(i - 1), small(i + 1), n)?
            };
            masses.push(mu);
        }
        let stiffnesses = (0..count - 1)
            .map(|k| effective_stiffness(s[2 * k], s[2 * k + 1], n))
            .collect::<Result<Vec<_>, _>>()?;
        let radii = (0..count).map(|k| chain.radii()[2 * k]).collect();
        let initial_velocity = match start {
            EffectiveStart::Paper => 1.0,
            EffectiveStart::MomentumMatched => m[0] / masses[0],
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
