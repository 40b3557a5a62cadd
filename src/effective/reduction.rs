//! The reduction of any decorated chain to its large granules: one builder for every run of
//! small granules.
//!
//! # Derivation
//!
//! Cut the chain at its large granules. Between two consecutive large granules `a` (left) and
//! `b` (right) lies a run of $M \ge 0$ small granules $1, \dots, M$ and $M + 1$ contacts
//! $j = 0, \dots, M$ (contact $j$ joins granule $j$ and $j+1$, with granule 0 = `a` and
//! granule $M+1$ = `b`), each with the force law $F_j = c_j d_j^{\,n-1}$ for its overlap $d_j$
//! and its stiffness constant $c_j$ (`r-prime`, the actual radii of the two granules it joins).
//!
//! **Mean positions** (`lg-2`, `lg-3` for $M = 1$). As in Sec. III, the small granules are
//! replaced by their mean positions, where the net force on each vanishes (`a`,
//! $\ddot{\bar x}_i = 0$). Then every contact of the run carries the same force $F$, so
//! $d_j = (F/c_j)^{1/(n-1)}$: the overlaps are shared in proportion to the compliances
//! $w_j = c_j^{-1/(n-1)}$. With $D = x_a - x_b = \sum_j d_j$ and $W = \sum_{j=0}^{M} w_j$,
//! $$ \bar x_i = x_a - \sum_{j<i} d_j = (1-\lambda_i)\,x_a + \lambda_i\,x_b,\qquad
//!    \lambda_i = \frac{1}{W}\sum_{j=0}^{i-1} w_j , $$
//! $\lambda_i$ the compliance of the contacts to the left of granule $i$ as a fraction of the
//! run's. For $M = 1$, $\lambda_1 = w_0/(w_0+w_1) = \alpha/(1+\alpha)$ with
//! $\alpha = (c_1/c_0)^{1/(n-1)}$: this is `lg-2` with `lg-3` (and `eq-1aa` for equal contacts,
//! $\lambda = 1/2$).
//!
//! **Stiffness** (`lg-6` for $M = 1$; `lg-5` for the interaction). From
//! $D = F^{1/(n-1)} W$ the run acts as one contact $F = \zeta D^{\,n-1}$ with
//! $$ \zeta = \Bigl[\sum_{j=0}^{M} c_j^{-1/(n-1)}\Bigr]^{-(n-1)} = W^{-(n-1)}, $$
//! power-law springs in series; its potential is $\zeta D^n/n$, the run's potential energy at
//! the mean positions. For $M = 1$ this is `lg-6`; for $M = 0$ (two large granules in direct
//! contact) it is $c_0$: the contact is kept as it is.
//!
//! **Masses** (`eq-1aaaa` $\to$ `massren`; `ma`, `mb`, `mc` for $M = 1$). The net force on the
//! run's granules is the force the rest of the chain exerts on `a` and `b` (the generalization
//! of `eq-1aaaa`, whose right-hand side is zero for the isolated three-grain chain). The
//! $\lambda_i$ are constants, so $\ddot{\bar x}_i = (1-\lambda_i)\ddot x_a + \lambda_i \ddot x_b$
//! and
//! $$ m_a\ddot x_a + \sum_i m_i\ddot{\bar x}_i + m_b\ddot x_b =
//!    \Bigl(m_a + \sum_i (1-\lambda_i) m_i\Bigr)\ddot x_a +
//!    \Bigl(m_b + \sum_i \lambda_i m_i\Bigr)\ddot x_b : $$
//! each small mass $m_i$ is shared as $(1-\lambda_i, \lambda_i)$ between `a` and `b`. A large
//! granule collects the shares of the runs on both its sides: an interior one two shares (`ma`),
//! the first and the last one share each (`mb`, `mc`). For the three-grain chain
//! ($\lambda = 1/2$) each large granule gets $1 + m/2$ (`massren`); for the simple decorated
//! chain an interior one gets $1 + m$ (`interiorrenmass`). Keeping only these row sums is the
//! paper's reduction: the constraint also couples $\ddot x_a$ and $\ddot x_b$ (a full mass
//! matrix), which it drops.
//!
//! # Numerics
//! The compliances are computed relative to the stiffest-to-softest scale of the run,
//! $w_j = (c_{min}/c_j)^{1/(n-1)} \in (0, 1]$, and $\zeta = c_{min}/W^{n-1}$: the same numbers
//! without overflow for `n` near 1 (where $c^{-1/(n-1)}$ alone overflows). For $M = 1$ this is
//! bit for bit [`super::effective_stiffness`]. The mass shares are $m_i T_i/W$ and $m_i S_i/W$
//! ($S_i$, $T_i$ the compliances left and right of granule $i$): for one small granule the share
//! of the neighbour on the stiffer contact's side is bit for bit the paper's
//! $m/(1+(c_a/c_b)^{1/(n-1)})$ of `ma`, `mb`, `mc`; the other share can differ from it in the
//! last bit (one rounding of $1/q$ against $(c_b/c_a)^{1/(n-1)}$), and equal contacts give
//! exactly $m/2$.

use super::{check_exponent, check_positive, EffectiveError};
use crate::chain::{Chain, Kind};

/// One effective contact: the granules from large granule `left` to large granule `right`
/// (chain indices from 0), with the small granules between them reduced to mean positions.
#[derive(Debug, Clone, PartialEq)]
pub struct Link {
    /// Chain index of the large granule on the left.
    pub left: usize,
    /// Chain index of the large granule on the right.
    pub right: usize,
    /// The run's contacts in series: the effective stiffness (`lg-6` for one small granule,
    /// the contact's own `r-prime` stiffness for none) and the small granules' weights.
    pub series: Series,
}

/// A decorated chain reduced to its large granules (see the module documentation).
#[derive(Debug, Clone, PartialEq)]
pub struct Reduction {
    /// Chain indices (from 0) of the large granules, in chain order.
    pub large: Vec<usize>,
    /// One effective contact per pair of consecutive large granules.
    pub links: Vec<Link>,
    /// Renormalized masses $\mu_k$ of the large granules (`mb`, `ma`, ..., `ma`, `mc` for one
    /// small granule per gap).
    pub masses: Vec<f64>,
    /// The mass each large granule gains, $\mu_k - m_k$, summed from the small granules'
    /// shares (not by that subtraction, which would lose the digits of a small mass).
    pub added: Vec<f64>,
}

/// The compliance weights $w_j = (c_{min}/c_j)^{1/(n-1)}$ of a run's contacts and their sum
/// $W$, relative to the softest contact $c_{min}$ (which gets weight exactly 1).
fn compliances(contacts: &[f64], n: f64) -> (Vec<f64>, f64, f64) {
    let softest = contacts.iter().copied().fold(f64::INFINITY, f64::min);
    let p = 1.0 / (n - 1.0);
    let w: Vec<f64> = contacts.iter().map(|&c| (softest / c).powf(p)).collect();
    let total = w.iter().sum();
    (w, total, softest)
}

/// Contacts in series (from left to right), as one effective contact.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// $\zeta = [\sum_j c_j^{-1/(n-1)}]^{-(n-1)}$ (`lg-6` for two contacts).
    pub stiffness: f64,
    /// For each granule between two contacts, $(1-\lambda_i, \lambda_i)$ (`lg-2`, `lg-3` for
    /// one granule).
    pub weights: Vec<(f64, f64)>,
    /// The compliances on the right and on the left of each granule (unnormalized).
    parts: Vec<(f64, f64)>,
    /// Their total $W$ (relative to the softest contact).
    total: f64,
}

impl Series {
    /// The mean positions $\bar x_i = (1-\lambda_i) x_a + \lambda_i x_b$ of the granules
    /// between the contacts (`lg-2` for one), given the positions of the two outer granules.
    pub fn mean_positions(&self, x_left: f64, x_right: f64) -> Vec<f64> {
        self.weights
            .iter()
            .map(|&(wl, wr)| wl * x_left + wr * x_right)
            .collect()
    }

    /// The force $\zeta (x_a - x_b)_+^{n-1}$ the effective contact carries (`lg-5`), zero when
    /// it is open.
    pub fn force(&self, n: f64, x_left: f64, x_right: f64) -> f64 {
        let d = x_left - x_right;
        if d > 0.0 {
            self.stiffness * d.powf(n - 1.0)
        } else {
            0.0
        }
    }

    /// The shares $(\sum_i (1-\lambda_i) m_i, \sum_i \lambda_i m_i)$ of the inner granules'
    /// masses carried by the left and the right outer granule (each mass times its
    /// compliance, divided by $W$ last).
    fn mass_shares(&self, inner_masses: &[f64]) -> (f64, f64) {
        let total = self.total;
        self.parts
            .iter()
            .zip(inner_masses)
            .fold((0.0, 0.0), |(l, r), (&(after, before), &m)| {
                (l + m * after / total, r + m * before / total)
            })
    }
}

/// The contacts of stiffness constants `contacts` (force $c_j d_j^{n-1}$) in series: the
/// effective stiffness and the weights of the granules between them (module documentation).
///
/// # Errors
/// [`EffectiveError`] for `n` outside (1, inf), no contact, or a stiffness not finite and > 0.
pub fn series(contacts: &[f64], n: f64) -> Result<Series, EffectiveError> {
    let n = check_exponent(n)?;
    if contacts.is_empty() {
        return Err(EffectiveError::LengthMismatch {
            name: "contacts",
            count: 0,
            expected: 1,
        });
    }
    for &c in contacts {
        check_positive("stiffnesses", c)?;
    }
    let (w, total, softest) = compliances(contacts, n);
    let stiffness = softest / total.powf(n - 1.0);
    // lambda_i from the contacts on the left of granule i, 1 - lambda_i from those on its
    // right: each summed directly, so neither is a difference of nearly equal numbers.
    let mut parts = Vec::with_capacity(contacts.len() - 1);
    let mut before = 0.0;
    for i in 1..contacts.len() {
        before += w[i - 1];
        let after: f64 = w[i..].iter().sum();
        parts.push((after, before));
    }
    let weights = parts.iter().map(|&(a, b)| (a / total, b / total)).collect();
    Ok(Series {
        stiffness,
        weights,
        parts,
        total,
    })
}

/// The maximal runs between consecutive large granules: pairs of chain indices.
fn large_pairs(large: &[usize]) -> impl Iterator<Item = (usize, usize)> + '_ {
    large.windows(2).map(|w| (w[0], w[1]))
}

fn check_ends(chain: &Chain) -> Result<(), EffectiveError> {
    let kinds = chain.kinds();
    if !chain.has_small() {
        return Err(EffectiveError::NoSmallGranules { field: "kinds" });
    }
    for index in [0, kinds.len() - 1] {
        if kinds[index] != Kind::Large {
            return Err(EffectiveError::SmallAtEnd { index: index + 1 });
        }
    }
    Ok(())
}

impl Reduction {
    /// The reduction of `chain`: every maximal run of small granules between two large ones
    /// becomes one [`Link`], direct large-large contacts are kept.
    ///
    /// # Errors
    /// [`EffectiveError::NoSmallGranules`] for a chain without small granules,
    /// [`EffectiveError::SmallAtEnd`] when the first or last granule is small (it has no large
    /// neighbour on one side to share its mass with).
    pub fn of(chain: &Chain) -> Result<Self, EffectiveError> {
        check_ends(chain)?;
        let n = chain.exponent();
        let large = chain.large_indices();
        let links = large_pairs(&large)
            .map(|(a, b)| {
                Ok(Link {
                    left: a,
                    right: b,
                    series: series(&chain.stiffnesses()[a..b], n)?,
                })
            })
            .collect::<Result<Vec<_>, EffectiveError>>()?;
        let shares = shares_of_large(chain, &links);
        // mu_k = m_k + left share + right share, added in the order of `ma` (so that for one
        // small granule per gap `mb` and `mc` come out as they are: the missing share is 0.0).
        let m = chain.masses();
        let masses = large
            .iter()
            .zip(&shares)
            .map(|(&i, &(l, r))| m[i] + l + r)
            .collect();
        let added = shares.iter().map(|&(l, r)| l + r).collect();
        Ok(Reduction {
            large,
            links,
            masses,
            added,
        })
    }
}

/// The shares (from the run on its left, from the run on its right) of the small masses each
/// large granule carries.
fn shares_of_large(chain: &Chain, links: &[Link]) -> Vec<(f64, f64)> {
    let m = chain.masses();
    let runs: Vec<(f64, f64)> = links
        .iter()
        .map(|l| l.series.mass_shares(&m[l.left + 1..l.right]))
        .collect();
    (0..=links.len())
        .map(|k| {
            // An edge granule has an exact 0.0 for its missing side.
            let from_left = if k > 0 { runs[k - 1].1 } else { 0.0 };
            let from_right = runs.get(k).map_or(0.0, |s| s.0);
            (from_left, from_right)
        })
        .collect()
}
