//! The effective undecorated chain (Sec. III of the paper).
//!
//! Sec. III A (the three-grain chain L S L) and Sec. III B (the five-grain chain L S L S L)
//! replace each small granule by its mean position `x-bar`. That splits the small granule's mass
//! between its two large neighbours, and it joins the small granule's two contacts into one
//! effective contact between the large granules. This module has one function per labelled
//! formula of Sec. III, the printed special cases of Sec. V A (`interiorrenmass`, the interior
//! equation of motion) beside their specializations, [`Reduction`], the one builder that reduces
//! any decorated chain (any number of small granules between two large ones; the paper's forms
//! are its special cases, derivation in its module), and [`EffectiveChain`], the effective chain
//! the integrator runs. Beyond the paper, [`FullMassChain`] keeps the full mass matrix the
//! mean positions imply, where the paper keeps its row sums.
//!
//! Conventions:
//! - All quantities are in the paper's rescaled units (`eq:motion_rescaled`).
//! - The θ-functions the paper leaves out "for economy of notation" are put back: a contact
//!   term $(y)^p$ is read as $y^p\,\theta(y)$, written $(y)_+^p$, so an open contact exerts no
//!   force.
//! - `left_stiffness` and `right_stiffness` are the `r-prime` stiffnesses
//!   ([`crate::chain::contact_stiffness`]) of a small granule's contacts with its left and its
//!   right large neighbour.
//! - The formulas are defined for `n > 1` and for positive masses, radii and stiffnesses. Any
//!   other argument, and any NaN or infinity, is an [`EffectiveError`] naming the argument.
//!   Whether the theory applies (a small granule smaller than its neighbours) is a [`Validity`]
//!   flag, not an error.

mod chain;
mod full_mass;
mod reduction;

pub use chain::{EffectiveChain, EffectiveStart};
pub use full_mass::FullMassChain;
pub use reduction::{series, Link, Reduction, Series};

use num_dual::DualNum;
use serde::Serialize;
use thiserror::Error;

/// Invalid arguments of the effective-chain formulas. Each variant names the argument and the
/// allowed range.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum EffectiveError {
    /// The exponent `n` of the contact law.
    #[error("exponent: n = {value}, allowed: finite and > 1")]
    InvalidExponent { value: f64 },
    /// A mass, radius, stiffness or weight ratio that must be positive.
    #[error("{name}: {value}, allowed: finite and > 0")]
    NotPositive { name: &'static str, value: f64 },
    /// A position or an acceleration that must be finite.
    #[error("{name}: {value}, allowed: finite")]
    NotFinite { name: &'static str, value: f64 },
    /// The chain has no small granule, so there is nothing to renormalize.
    #[error(
        "{field}: the chain has no small granule, allowed: at least one small granule, the \
         first and the last granule large"
    )]
    NoSmallGranules { field: &'static str },
    /// A small granule at an end of the chain has a large neighbour on one side only.
    #[error(
        "kinds: granule {index} (counting from 1) is small, allowed: large (the first and the \
         last granule are large)"
    )]
    SmallAtEnd { index: usize },
    /// An effective chain given by its parts has inconsistent lengths.
    #[error("{name}: {count} entries, allowed: {expected}")]
    LengthMismatch {
        name: &'static str,
        count: usize,
        expected: usize,
    },
}

/// Whether a theory's result can be trusted physically, and if not, why. A result outside its
/// physical validity is still computed: validity is a flag, not an error.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Validity {
    /// True when every condition of the theory holds.
    pub valid: bool,
    /// The reasons it does not, joined by "; " (`None` when valid).
    pub reason: Option<String>,
}

impl Validity {
    /// A valid result.
    pub fn ok() -> Self {
        Validity {
            valid: true,
            reason: None,
        }
    }
    /// An invalid result with its reason.
    pub fn invalid(reason: impl Into<String>) -> Self {
        Validity {
            valid: false,
            reason: Some(reason.into()),
        }
    }
    /// Both conditions: valid only if both are, with every reason kept.
    pub fn and(self, other: Validity) -> Self {
        match (self.reason, other.reason) {
            (None, None) => Validity::ok(),
            (Some(a), None) | (None, Some(a)) => Validity::invalid(a),
            (Some(a), Some(b)) => Validity::invalid(format!("{a}; {b}")),
        }
    }
}

pub(crate) fn check_exponent(n: f64) -> Result<f64, EffectiveError> {
    if n.is_finite() && n > 1.0 {
        Ok(n)
    } else {
        Err(EffectiveError::InvalidExponent { value: n })
    }
}

pub(crate) fn check_positive(name: &'static str, value: f64) -> Result<f64, EffectiveError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(EffectiveError::NotPositive { name, value })
    }
}

pub(crate) fn check_finite(name: &'static str, value: f64) -> Result<f64, EffectiveError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(EffectiveError::NotFinite { name, value })
    }
}

/// $(y)_+^p = y^p\,\theta(y)$: the contact term with its θ-function restored.
fn contact_power<D: DualNum<Primitive = f64> + Copy>(y: D, p: f64) -> D {
    if y.re() > 0.0 {
        y.powf(p)
    } else {
        D::from(0.0)
    }
}

/// Paper label `radiusren` (Sec. III A): the stiffness of the contact between a large granule
/// of radius 1 and a small one of radius `r`.
///
/// # Formula
/// ```math
/// $$ \mathcal R = \left(\frac{2r}{1+r}\right)^{1/2} $$
/// ```
/// (`r-prime` with $R_k = 1$, $R_{k+1} = r$).
///
/// # Domain
/// `r > 0`. The three-grain theory assumes `r < 1`; that is the caller's [`Validity`].
///
/// # Errors
/// [`EffectiveError::NotPositive`] for `r` not finite and > 0.
pub fn three_grain_stiffness(r: f64) -> Result<f64, EffectiveError> {
    let r = check_positive("small_radius", r)?;
    Ok((2.0 * r / (1.0 + r)).sqrt())
}

/// Paper label `displacement-1` (Sec. III A): the small granule's position as a mean motion plus
/// a small oscillation (Melo et al.'s ansatz).
///
/// # Formula
/// ```math
/// $$ x_k(t) = \bar x_k(t) + A \sin(\omega t + \phi) $$
/// ```
///
/// # Domain
/// All arguments finite.
///
/// # Errors
/// [`EffectiveError::NotFinite`] naming the first non-finite argument.
pub fn oscillating_position(
    mean: f64,
    amplitude: f64,
    omega: f64,
    phase: f64,
    t: f64,
) -> Result<f64, EffectiveError> {
    check_finite("mean", mean)?;
    check_finite("amplitude", amplitude)?;
    check_finite("omega", omega)?;
    check_finite("phase", phase)?;
    check_finite("t", t)?;
    Ok(mean + amplitude * (omega * t + phase).sin())
}

/// Paper label `a` (Sec. III A): the net force on the small granule at its mean position
/// (the right-hand side of $m\ddot{\bar x}_k$).
///
/// # Formula
/// ```math
/// $$ m\ddot{\bar x}_k \approx \mathcal R (x_{k-1}-\bar x_k)^{n-1}\theta(x_{k-1}-\bar x_k) -
///    \mathcal R (\bar x_k - x_{k+1})^{n-1}\theta(\bar x_k - x_{k+1}) $$
/// ```
/// The paper prints one $\mathcal R$ on both sides (three-grain chain); the same steps in
/// Sec. III B (`lg-1`) give $r_{i-1}$ on the left and $r_i$ on the right, so this function takes
/// both. Pass $\mathcal R$ twice for the printed form. Generic over dual numbers so that
/// `num-dual` can differentiate it (label `b`).
///
/// # Domain
/// `n > 1`, stiffnesses `> 0`, positions finite.
///
/// # Errors
/// [`EffectiveError`] naming the first argument outside its domain.
pub fn small_granule_net_force<D: DualNum<Primitive = f64> + Copy>(
    left_stiffness: f64,
    right_stiffness: f64,
    n: f64,
    x_left: D,
    xbar: D,
    x_right: D,
) -> Result<D, EffectiveError> {
    let n = check_exponent(n)?;
    let rl = check_positive("left_stiffness", left_stiffness)?;
    let rr = check_positive("right_stiffness", right_stiffness)?;
    check_finite("x_left", x_left.re())?;
    check_finite("xbar", xbar.re())?;
    check_finite("x_right", x_right.re())?;
    Ok(contact_power(x_left - xbar, n - 1.0) * rl - contact_power(xbar - x_right, n - 1.0) * rr)
}

/// Paper label `b` (Sec. III A): $m\omega^2$, the small granule's linearized restoring
/// stiffness about its mean position (the next order in $A$).
///
/// # Formula
/// ```math
/// $$ m\omega^2 \approx \mathcal R (n-1)\left[(x_{k-1}-\bar x_k)^{n-2}\theta(x_{k-1}-\bar x_k) +
///    (\bar x_k - x_{k+1})^{n-2}\theta(\bar x_k - x_{k+1})\right] $$
/// ```
/// With two stiffnesses (as in [`small_granule_net_force`]) each term carries its own.
///
/// # Domain
/// `n > 1`, stiffnesses `> 0`, positions finite. For `n < 2` a term diverges as its overlap
/// closes; an open contact (overlap <= 0) contributes 0.
///
/// # Errors
/// [`EffectiveError`] naming the first argument outside its domain.
pub fn small_granule_restoring_stiffness(
    left_stiffness: f64,
    right_stiffness: f64,
    n: f64,
    x_left: f64,
    xbar: f64,
    x_right: f64,
) -> Result<f64, EffectiveError> {
    let n = check_exponent(n)?;
    let rl = check_positive("left_stiffness", left_stiffness)?;
    let rr = check_positive("right_stiffness", right_stiffness)?;
    check_finite("x_left", x_left)?;
    check_finite("xbar", xbar)?;
    check_finite("x_right", x_right)?;
    let left = contact_power(x_left - xbar, n - 2.0);
    let right = contact_power(xbar - x_right, n - 2.0);
    Ok((n - 1.0) * (rl * left + rr * right))
}

/// Paper label `eq-3` (Sec. III A): the small granule's maximum oscillation frequency
/// $f = \omega/2\pi$ in terms of the force $\bar F$ on it at equilibrium.
///
/// # Formula
/// ```math
/// $$ f \approx \frac{1}{2\pi}\sqrt{\frac{2(n-1)}{m}}\,\mathcal R^{\frac{1}{2(n-1)}}
///    \bar F^{\frac{n-2}{2(n-1)}} $$
/// ```
///
/// The two powers are evaluated as one exponential (they overflow separately for `n` near 1).
/// The result's condition number with respect to $\mathcal R$ and $\bar F$ is about
/// $\max(1, |n-2|)/(2(n-1))$: 500 at n = 1.001, so rounding in the inputs is amplified there.
///
/// # Domain
/// `n > 1`, `m > 0`, $\mathcal R > 0$, $\bar F > 0$.
///
/// # Errors
/// [`EffectiveError`] naming the first argument outside its domain.
pub fn small_granule_frequency(
    m: f64,
    stiffness: f64,
    n: f64,
    force: f64,
) -> Result<f64, EffectiveError> {
    let n = check_exponent(n)?;
    let m = check_positive("small_mass", m)?;
    let r = check_positive("stiffness", stiffness)?;
    let f = check_positive("force", force)?;
    // R^{1/(2(n-1))} F^{(n-2)/(2(n-1))} as one exponential: each power alone overflows or
    // underflows for n near 1 (exponents near 1/(2(n-1))), their product does not.
    let powers = ((r.ln() + (n - 2.0) * f.ln()) / (2.0 * (n - 1.0))).exp();
    let omega = (2.0 * (n - 1.0) / m).sqrt() * powers;
    Ok(omega / (2.0 * std::f64::consts::PI))
}

/// Paper label `eq-1aa` (Sec. III A): the small granule's mean position between two equal
/// contacts, where the forces on its two sides cancel.
///
/// # Formula
/// ```math
/// $$ \bar x_k = \tfrac12 (x_{k+1} + x_{k-1}) $$
/// ```
///
/// # Domain
/// Positions finite.
///
/// # Errors
/// [`EffectiveError::NotFinite`] naming the first non-finite position.
pub fn mean_small_position_equal(x_left: f64, x_right: f64) -> Result<f64, EffectiveError> {
    check_finite("x_left", x_left)?;
    check_finite("x_right", x_right)?;
    Ok(0.5 * (x_right + x_left))
}

/// Paper label `eq-1aaaa` (Sec. III A): the net force on the three-grain chain (large masses
/// 1), which vanishes: returns the left-hand side.
///
/// # Formula
/// ```math
/// $$ m\ddot x_k + \ddot x_{k-1} + \ddot x_{k+1} = 0 $$
/// ```
///
/// # Domain
/// `m > 0`, accelerations finite.
///
/// # Errors
/// [`EffectiveError`] naming the first argument outside its domain.
pub fn three_grain_net_force(
    m: f64,
    acc_left: f64,
    acc_small: f64,
    acc_right: f64,
) -> Result<f64, EffectiveError> {
    let m = check_positive("small_mass", m)?;
    check_finite("acc_left", acc_left)?;
    check_finite("acc_small", acc_small)?;
    check_finite("acc_right", acc_right)?;
    Ok(m * acc_small + acc_left + acc_right)
}

/// Paper label `massren` (Sec. III A): the renormalized mass of each large granule of the
/// three-grain chain (large masses 1).
///
/// # Formula
/// ```math
/// $$ \mu = 1 + \frac{m}{2} $$
/// ```
///
/// # Domain
/// `m > 0`.
///
/// # Errors
/// [`EffectiveError::NotPositive`] for `m` not finite and > 0.
pub fn three_grain_mass(m: f64) -> Result<f64, EffectiveError> {
    let m = check_positive("small_mass", m)?;
    Ok(1.0 + m / 2.0)
}

/// The coefficient $\mathcal R/2^{n-1}$ of the equal-contact effective interaction
/// (`eq-5`, `effective-potential`; Sec. IV states it as $\zeta_k(n) = \mathcal R/2^{n-1}$).
fn equal_contacts_coefficient(stiffness: f64, n: f64) -> f64 {
    stiffness / 2f64.powf(n - 1.0)
}

/// Paper label `eq-5` (Sec. III A): the accelerations of the two large granules of the
/// three-grain chain in the effective description, returned as
/// $(\ddot x_{k-1}, \ddot x_{k+1})$.
///
/// # Formula
/// ```math
/// $$ \mu\ddot x_{k-1} \approx -\frac{\mathcal R}{2^{n-1}}(x_{k-1}-x_{k+1})^{n-1},\qquad
///    \mu\ddot x_{k+1} \approx \frac{\mathcal R}{2^{n-1}}(x_{k-1}-x_{k+1})^{n-1} $$
/// ```
///
/// # Domain
/// `n > 1`, $\mathcal R > 0$, $\mu > 0$, positions finite.
///
/// # Errors
/// [`EffectiveError`] naming the first argument outside its domain.
pub fn three_grain_effective_accelerations(
    stiffness: f64,
    mu: f64,
    n: f64,
    x_left: f64,
    x_right: f64,
) -> Result<(f64, f64), EffectiveError> {
    let n = check_exponent(n)?;
    let r = check_positive("stiffness", stiffness)?;
    let mu = check_positive("mu", mu)?;
    check_finite("x_left", x_left)?;
    check_finite("x_right", x_right)?;
    let force = equal_contacts_coefficient(r, n) * contact_power(x_left - x_right, n - 1.0);
    Ok((-force / mu, force / mu))
}

/// Paper label `effective-potential` (Sec. III A): the effective interaction between the two
/// large granules of the three-grain chain.
///
/// # Formula
/// ```math
/// $$ V_{eff} = \frac{\mathcal R}{n 2^{n-1}} (x_k - x_{k+1})^n $$
/// ```
///
/// # Domain
/// `n > 1`, $\mathcal R > 0$, positions finite (zero for an open contact).
///
/// # Errors
/// [`EffectiveError`] naming the first argument outside its domain.
pub fn three_grain_effective_potential(
    stiffness: f64,
    n: f64,
    x_k: f64,
    x_next: f64,
) -> Result<f64, EffectiveError> {
    let n = check_exponent(n)?;
    let r = check_positive("stiffness", stiffness)?;
    check_finite("x_k", x_k)?;
    check_finite("x_next", x_next)?;
    Ok(equal_contacts_coefficient(r, n) / n * contact_power(x_k - x_next, n))
}

/// Paper label `lg-3` (Sec. III B): the ratio $\alpha_i$ of the weights of the two neighbours in
/// a small granule's mean position.
///
/// # Formula
/// ```math
/// $$ \alpha_i = \left(\frac{r_i}{r_{i-1}}\right)^{\frac{1}{n-1}} $$
/// ```
/// with $r_{i-1}$ the left contact (`left_stiffness`) and $r_i$ the right one.
///
/// # Domain
/// `n > 1`, stiffnesses `> 0`. For `n` near 1 the power can overflow to infinity; then
/// [`mean_small_position`] rejects it and [`xbar_weights`] should be used.
///
/// # Errors
/// [`EffectiveError`] naming the first argument outside its domain.
pub fn xbar_alpha(
    left_stiffness: f64,
    right_stiffness: f64,
    n: f64,
) -> Result<f64, EffectiveError> {
    let n = check_exponent(n)?;
    let rl = check_positive("left_stiffness", left_stiffness)?;
    let rr = check_positive("right_stiffness", right_stiffness)?;
    Ok((rr / rl).powf(1.0 / (n - 1.0)))
}

/// Paper label `lg-2` (Sec. III B): a small granule's mean position between its neighbours,
/// where the forces of its two (unequal) contacts cancel.
///
/// # Formula
/// ```math
/// $$ \bar x_i = \frac{x_{i-1} + \alpha_i x_{i+1}}{1 + \alpha_i} $$
/// ```
///
/// # Domain
/// Positions finite, $\alpha_i$ finite and `> 0`.
///
/// # Errors
/// [`EffectiveError`] naming the first argument outside its domain.
pub fn mean_small_position(x_left: f64, x_right: f64, alpha: f64) -> Result<f64, EffectiveError> {
    check_finite("x_left", x_left)?;
    check_finite("x_right", x_right)?;
    let alpha = check_positive("alpha", alpha)?;
    Ok((x_left + alpha * x_right) / (1.0 + alpha))
}

/// The weights $(1/(1+\alpha_i), \alpha_i/(1+\alpha_i))$ of the left and right neighbours in a
/// small granule's mean position (`lg-2` with `lg-3`), evaluated without overflow
/// ($\ln\alpha_i$ first) so that `n` near 1 is safe. Both lie in (0, 1) up to rounding, sum to 1,
/// and are 1/2 for equal contacts.
///
/// # Errors
/// [`EffectiveError`] naming the first argument outside its domain.
pub fn xbar_weights(
    left_stiffness: f64,
    right_stiffness: f64,
    n: f64,
) -> Result<(f64, f64), EffectiveError> {
    let n = check_exponent(n)?;
    let rl = check_positive("left_stiffness", left_stiffness)?;
    let rr = check_positive("right_stiffness", right_stiffness)?;
    let ln_alpha = (rr.ln() - rl.ln()) / (n - 1.0);
    Ok((
        1.0 / (1.0 + ln_alpha.exp()),
        1.0 / (1.0 + (-ln_alpha).exp()),
    ))
}

/// A small granule seen from its large neighbours: its mass and the `r-prime` stiffnesses of its
/// contacts with the large granule on its left and on its right.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SmallGranule {
    /// Mass `m` (rescaled, $r^3$ for radius `r`).
    pub mass: f64,
    /// Stiffness of the contact with the left large neighbour.
    pub left_stiffness: f64,
    /// Stiffness of the contact with the right large neighbour.
    pub right_stiffness: f64,
}

impl SmallGranule {
    fn checked(self) -> Result<Self, EffectiveError> {
        check_positive("small_mass", self.mass)?;
        check_positive("left_stiffness", self.left_stiffness)?;
        check_positive("right_stiffness", self.right_stiffness)?;
        Ok(self)
    }
}

/// $m / (1 + (a/b)^p)$: the share of a small mass `m` that one neighbour carries.
fn mass_share(m: f64, a: f64, b: f64, p: f64) -> f64 {
    m / (1.0 + (a / b).powf(p))
}

/// Paper label `ma` (Sec. III B): the renormalized mass $\mu_m$ of an interior large granule,
/// which carries a share of each of its two small neighbours.
///
/// # Formula
/// ```math
/// $$ \mu_m = m_k + \frac{m}{1+\left(\frac{r_{k-2}}{r_{k-1}}\right)^{\frac{1}{n-1}}} +
///    \frac{m}{1+\left(\frac{r_{k+1}}{r_k}\right)^{\frac{1}{n-1}}} $$
/// ```
/// The left small granule ($k-1$) has contacts $r_{k-2}$ (left) and $r_{k-1}$ (right), the right
/// one ($k+1$) has $r_k$ and $r_{k+1}$. The paper prints one small mass `m`; each small
/// granule's own mass is used here (the printed form when they are equal).
///
/// # Domain
/// `n > 1`, masses and stiffnesses `> 0`.
///
/// # Errors
/// [`EffectiveError`] naming the first argument outside its domain.
pub fn interior_mass(
    m_k: f64,
    left: SmallGranule,
    right: SmallGranule,
    n: f64,
) -> Result<f64, EffectiveError> {
    let n = check_exponent(n)?;
    let m_k = check_positive("large_mass", m_k)?;
    let (left, right) = (left.checked()?, right.checked()?);
    let p = 1.0 / (n - 1.0);
    Ok(m_k
        + mass_share(left.mass, left.left_stiffness, left.right_stiffness, p)
        + mass_share(right.mass, right.right_stiffness, right.left_stiffness, p))
}

/// Paper label `mb` (Sec. III B): the renormalized mass $\mu_l$ of the first large granule,
/// which carries a share of its one small neighbour (contacts $r_{k-2}$, $r_{k-1}$).
///
/// # Formula
/// ```math
/// $$ \mu_l = m_{k-2} + \frac{m}{1+\left(\frac{r_{k-1}}{r_{k-2}}\right)^{\frac{1}{n-1}}} $$
/// ```
///
/// # Domain
/// `n > 1`, masses and stiffnesses `> 0`.
///
/// # Errors
/// [`EffectiveError`] naming the first argument outside its domain.
pub fn first_mass(m_first: f64, right: SmallGranule, n: f64) -> Result<f64, EffectiveError> {
    let n = check_exponent(n)?;
    let m_first = check_positive("large_mass", m_first)?;
    let right = right.checked()?;
    let p = 1.0 / (n - 1.0);
    Ok(m_first + mass_share(right.mass, right.right_stiffness, right.left_stiffness, p))
}

/// Paper label `mc` (Sec. III B): the renormalized mass $\mu_r$ of the last large granule,
/// which carries a share of its one small neighbour (contacts $r_k$, $r_{k+1}$).
///
/// # Formula
/// ```math
/// $$ \mu_r = m_{k+2} + \frac{m}{1+\left(\frac{r_{k}}{r_{k+1}}\right)^{\frac{1}{n-1}}} $$
/// ```
///
/// # Domain
/// `n > 1`, masses and stiffnesses `> 0`.
///
/// # Errors
/// [`EffectiveError`] naming the first argument outside its domain.
pub fn last_mass(m_last: f64, left: SmallGranule, n: f64) -> Result<f64, EffectiveError> {
    let n = check_exponent(n)?;
    let m_last = check_positive("large_mass", m_last)?;
    let left = left.checked()?;
    let p = 1.0 / (n - 1.0);
    Ok(m_last + mass_share(left.mass, left.left_stiffness, left.right_stiffness, p))
}

/// Paper label `lg-6` (Sec. III B): the stiffness $\zeta_k(n)$ of the effective contact between
/// large granules $k$ and $k+1$ (relabelled), the small granule's two contacts in series.
///
/// # Formula
/// ```math
/// $$ \zeta_k(n) = \frac{1}{\left[\left(\frac{1}{r_k}\right)^{\frac{1}{n-1}} +
///    \left(\frac{1}{r_{k+1}}\right)^{\frac{1}{n-1}}\right]^{n-1}},\qquad
///    r_k = \sqrt{\frac{2R_k r}{R_k + r}} $$
/// ```
/// Evaluated as $\zeta = r_a / (1 + (r_a/r_b)^{1/(n-1)})^{n-1}$ with $r_a \le r_b$ the smaller
/// stiffness, the same number without overflow for `n` near 1 (for equal stiffnesses it is
/// bit for bit $\mathcal R / 2^{n-1}$).
///
/// # Domain
/// `n > 1`, stiffnesses `> 0`.
///
/// # Errors
/// [`EffectiveError`] naming the first argument outside its domain.
pub fn effective_stiffness(
    left_stiffness: f64,
    right_stiffness: f64,
    n: f64,
) -> Result<f64, EffectiveError> {
    let n = check_exponent(n)?;
    let rl = check_positive("left_stiffness", left_stiffness)?;
    let rr = check_positive("right_stiffness", right_stiffness)?;
    let (small, large) = if rl <= rr { (rl, rr) } else { (rr, rl) };
    let q = (small / large).powf(1.0 / (n - 1.0));
    Ok(small / (1.0 + q).powf(n - 1.0))
}

/// Paper label `lg-5` (Sec. III B): the effective interaction between large granules $k$ and
/// $k+1$ (relabelled).
///
/// # Formula
/// ```math
/// $$ V_{eff} = \frac{\zeta_k(n)}{n} (x_k - x_{k+1})^n $$
/// ```
///
/// # Domain
/// `n > 1`, $\zeta_k > 0$, positions finite (zero for an open contact).
///
/// # Errors
/// [`EffectiveError`] naming the first argument outside its domain.
pub fn effective_potential(
    zeta: f64,
    n: f64,
    x_k: f64,
    x_next: f64,
) -> Result<f64, EffectiveError> {
    let n = check_exponent(n)?;
    let zeta = check_positive("zeta", zeta)?;
    check_finite("x_k", x_k)?;
    check_finite("x_next", x_next)?;
    Ok(zeta / n * contact_power(x_k - x_next, n))
}

/// Paper label `interiorrenmass` (Sec. V A), as printed: the interior effective mass of the
/// simple decorated chain. Typed from the paper; shares no code with [`interior_mass_simple`].
///
/// # Formula
/// ```math
/// $$ \mu_k = \mu = 1 + m $$
/// ```
///
/// # Domain
/// `m > 0`.
///
/// # Errors
/// [`EffectiveError::NotPositive`] for `m` not finite and > 0.
pub fn interior_mass_simple_printed(m: f64) -> Result<f64, EffectiveError> {
    if !(m.is_finite() && m > 0.0) {
        return Err(EffectiveError::NotPositive {
            name: "small_mass",
            value: m,
        });
    }
    Ok(1.0 + m)
}

/// `interiorrenmass` specialized: `ma` ([`interior_mass`]) for a large granule of mass 1 between
/// two small granules of mass `m` whose four contacts all have the stiffness
/// $\mathcal R$.
///
/// # Errors
/// [`EffectiveError`] naming the first argument outside its domain.
pub fn interior_mass_simple(m: f64, stiffness: f64, n: f64) -> Result<f64, EffectiveError> {
    let small = SmallGranule {
        mass: m,
        left_stiffness: stiffness,
        right_stiffness: stiffness,
    };
    interior_mass(1.0, small, small, n)
}

/// Paper label `interior-eom` (Sec. V A; unlabelled in the paper, named here), as printed: the
/// interior equation of motion of the simple decorated chain's effective chain, returning
/// $\ddot x_k$. Typed from the paper; shares no code with [`interior_acceleration`].
///
/// # Formula
/// ```math
/// $$ \ddot x_k = \frac{\mathcal R}{2^{n-1}\mu}\left[(x_{k-1}-x_k)^{n-1} -
///    (x_k - x_{k-1})^{n-1}\right] $$
/// ```
/// with the θ-functions the paper omits put back. As printed, the right-hand side does not
/// involve $x_{k+1}$ (`x_next` is validated and ignored).
///
/// # Domain
/// `n > 1`, $\mathcal R > 0$, $\mu > 0$, positions finite.
///
/// # Errors
/// [`EffectiveError`] naming the first argument outside its domain.
pub fn interior_acceleration_printed(
    stiffness: f64,
    mu: f64,
    n: f64,
    x_prev: f64,
    x_k: f64,
    x_next: f64,
) -> Result<f64, EffectiveError> {
    if !(n.is_finite() && n > 1.0) {
        return Err(EffectiveError::InvalidExponent { value: n });
    }
    for (name, value) in [("stiffness", stiffness), ("mu", mu)] {
        if !(value.is_finite() && value > 0.0) {
            return Err(EffectiveError::NotPositive { name, value });
        }
    }
    for (name, value) in [("x_prev", x_prev), ("x_k", x_k), ("x_next", x_next)] {
        if !value.is_finite() {
            return Err(EffectiveError::NotFinite { name, value });
        }
    }
    let plus = |y: f64| if y > 0.0 { y.powf(n - 1.0) } else { 0.0 };
    let coefficient = stiffness / (2f64.powf(n - 1.0) * mu);
    Ok(coefficient * (plus(x_prev - x_k) - plus(x_k - x_prev)))
}

/// The interior equation of motion that follows from `eq-5`: granule $k$ is the right granule of
/// the pair $(k-1, k)$ and the left granule of the pair $(k, k+1)$, each pair interacting as in
/// [`three_grain_effective_accelerations`]. Returns $\ddot x_k$.
///
/// # Formula
/// ```math
/// $$ \mu\ddot x_k = \frac{\mathcal R}{2^{n-1}}\left[(x_{k-1}-x_k)^{n-1} -
///    (x_k - x_{k+1})^{n-1}\right] $$
/// ```
///
/// # Errors
/// [`EffectiveError`] naming the first argument outside its domain.
pub fn interior_acceleration(
    stiffness: f64,
    mu: f64,
    n: f64,
    x_prev: f64,
    x_k: f64,
    x_next: f64,
) -> Result<f64, EffectiveError> {
    let (_, from_left_pair) = three_grain_effective_accelerations(stiffness, mu, n, x_prev, x_k)?;
    let (from_right_pair, _) = three_grain_effective_accelerations(stiffness, mu, n, x_k, x_next)?;
    Ok(from_left_pair + from_right_pair)
}
