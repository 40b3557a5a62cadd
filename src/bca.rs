//! The binary collision approximation on the effective chain (Sec. IV of the paper).
//!
//! The pulse is a succession of two-body collisions: granule $k$, moving with $v_k$, hits
//! granule $k+1$ at rest (no precompression) and hands the pulse on. The difference variable
//! $z_k = x_k - x_{k+1}$ then moves in the potential $\zeta_k z^n/n$ with the reduced mass
//! $\mathcal M_k$, which gives the residence time $T_k$, the maximum compression and the maximum
//! force in closed form. This module has one function per labelled formula of Sec. IV, the
//! printed special cases (`max-force`, `freq-1`, and `TK` of Sec. V A) beside the general
//! formula specialized, and [`predict`], the whole BCA prediction for an effective chain.
//!
//! Domains: the formulas are defined for `n > 1` and positive stiffnesses, masses and
//! velocities; anything else, NaN included, is a [`BcaError`]. The approximation itself is
//! physically valid only for `n > 2` (Sec. V, ref. `alexandremono`): that is the [`Validity`]
//! of [`bca_validity`] and [`BcaPrediction::validity`], never an error.

use crate::effective::{self, EffectiveChain, EffectiveError, Validity};
use serde::Serialize;
use statrs::function::gamma::gamma;
use thiserror::Error;

/// Invalid arguments of the BCA formulas. Each variant names the argument and the allowed range.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum BcaError {
    /// The exponent `n` of the contact law.
    #[error("exponent: n = {value}, allowed: finite and > 1")]
    InvalidExponent { value: f64 },
    /// A stiffness, mass or velocity that must be positive.
    #[error("{name}: {value}, allowed: finite and > 0")]
    NotPositive { name: &'static str, value: f64 },
    /// A position, compression or time that must be finite (and non-negative for times).
    #[error("{name}: {value}, allowed: {allowed}")]
    OutOfRange {
        name: &'static str,
        value: f64,
        allowed: &'static str,
    },
    /// A compression outside $[0, z_{max}]$, where $\dot z$ of `max` is real.
    #[error("z: {value}, allowed: 0 <= z <= z_max = {z_max}")]
    CompressionOutOfRange { value: f64, z_max: f64 },
    /// Too few granules for a collision.
    #[error("{name}: {count} granules, allowed: at least {min}")]
    TooFew {
        name: &'static str,
        count: usize,
        min: usize,
    },
    /// An effective-chain formula (the specialized forms call them) rejected an argument.
    #[error(transparent)]
    Effective(#[from] EffectiveError),
}

fn check_exponent(n: f64) -> Result<f64, BcaError> {
    if n.is_finite() && n > 1.0 {
        Ok(n)
    } else {
        Err(BcaError::InvalidExponent { value: n })
    }
}

fn check_positive(name: &'static str, value: f64) -> Result<f64, BcaError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(BcaError::NotPositive { name, value })
    }
}

fn check_finite(name: &'static str, value: f64) -> Result<f64, BcaError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(BcaError::OutOfRange {
            name,
            value,
            allowed: "finite",
        })
    }
}

/// Stiffness, reduced mass, exponent and initial rate of one collision, validated.
fn check_collision(zeta: f64, mass: f64, n: f64, zdot0: f64) -> Result<(), BcaError> {
    check_exponent(n)?;
    check_positive("zeta", zeta)?;
    check_positive("reduced_mass", mass)?;
    check_positive("zdot0", zdot0)?;
    Ok(())
}

/// $y^p\theta(y)$.
fn contact_power(y: f64, p: f64) -> f64 {
    if y > 0.0 {
        y.powf(p)
    } else {
        0.0
    }
}

/// The BCA's physical validity for exponent `n`: it needs `n > 2` (Sec. V: "our binary
/// collision approximation is valid for $n>2$", ref. `alexandremono`).
pub fn bca_validity(n: f64) -> Validity {
    if n > 2.0 {
        Validity::ok()
    } else {
        Validity::invalid(format!(
            "the binary collision approximation needs n > 2 (Sec. V), n = {n}"
        ))
    }
}

/// Paper label `binary-1` (Sec. IV): the velocity $v_k$ with which each granule leaves its
/// collision with the one before, for $v_1 = 1$.
///
/// # Formula
/// ```math
/// $$ v_k = \prod_{k'=1}^{k-1} \frac{2}{1 + \frac{\mu_{k'+1}}{\mu_{k'}}} $$
/// ```
///
/// # Domain
/// At least one mass, all `> 0`. Returns one velocity per mass ($v_1 = 1$).
///
/// # Errors
/// [`BcaError::TooFew`] for no masses, [`BcaError::NotPositive`] for a mass not finite and > 0.
pub fn bca_velocities(masses: &[f64]) -> Result<Vec<f64>, BcaError> {
    if masses.is_empty() {
        return Err(BcaError::TooFew {
            name: "masses",
            count: 0,
            min: 1,
        });
    }
    for &mu in masses {
        check_positive("masses", mu)?;
    }
    let mut v = Vec::with_capacity(masses.len());
    let mut current = 1.0;
    v.push(current);
    for pair in masses.windows(2) {
        current *= 2.0 / (1.0 + pair[1] / pair[0]);
        v.push(current);
    }
    Ok(v)
}

/// Paper label `variable` (Sec. IV): the compression of the contact between granules $k$ and
/// $k+1$.
///
/// # Formula
/// ```math
/// $$ z_k = x_k - x_{k+1} $$
/// ```
///
/// # Domain
/// Positions finite (a negative $z_k$ is an open contact).
///
/// # Errors
/// [`BcaError::OutOfRange`] for a non-finite position.
pub fn compression(x_k: f64, x_next: f64) -> Result<f64, BcaError> {
    Ok(check_finite("x_k", x_k)? - check_finite("x_next", x_next)?)
}

/// Paper label `eom-11` (Sec. IV): the accelerations $(\ddot x_k, \ddot x_{k+1})$ of two
/// colliding effective granules.
///
/// # Formula
/// ```math
/// $$ \ddot x_k = -\frac{\zeta_k(n)}{\mu_k}(x_k - x_{k+1})^{n-1},\qquad
///    \ddot x_{k+1} = \frac{\zeta_k(n)}{\mu_{k+1}}(x_k - x_{k+1})^{n-1} $$
/// ```
///
/// # Domain
/// `n > 1`, $\zeta_k, \mu_k, \mu_{k+1} > 0$, positions finite (no force on an open contact).
///
/// # Errors
/// [`BcaError`] naming the first argument outside its domain.
pub fn pair_accelerations(
    zeta: f64,
    mu_k: f64,
    mu_next: f64,
    n: f64,
    x_k: f64,
    x_next: f64,
) -> Result<(f64, f64), BcaError> {
    let n = check_exponent(n)?;
    let zeta = check_positive("zeta", zeta)?;
    let mu_k = check_positive("mu_k", mu_k)?;
    let mu_next = check_positive("mu_next", mu_next)?;
    let force = zeta * contact_power(compression(x_k, x_next)?, n - 1.0);
    Ok((-force / mu_k, force / mu_next))
}

/// Paper label `eq-z1` (Sec. IV): the acceleration of the compression $z_k$.
///
/// # Formula
/// ```math
/// $$ \ddot z_k = -\frac{\zeta_k(n)}{\mathcal M_k} z_k^{n-1} $$
/// ```
///
/// # Domain
/// `n > 1`, $\zeta_k, \mathcal M_k > 0$, `z` finite (zero for `z <= 0`).
///
/// # Errors
/// [`BcaError`] naming the first argument outside its domain.
pub fn compression_acceleration(
    zeta: f64,
    reduced_mass: f64,
    n: f64,
    z: f64,
) -> Result<f64, BcaError> {
    let n = check_exponent(n)?;
    let zeta = check_positive("zeta", zeta)?;
    let mass = check_positive("reduced_mass", reduced_mass)?;
    Ok(-zeta / mass * contact_power(check_finite("z", z)?, n - 1.0))
}

/// Paper label `reducedmass` (Sec. IV): the reduced mass of two colliding granules.
///
/// # Formula
/// ```math
/// $$ \mathcal M_k = \frac{\mu_k \mu_{k+1}}{\mu_k + \mu_{k+1}} $$
/// ```
///
/// # Domain
/// $\mu_k, \mu_{k+1} > 0$.
///
/// # Errors
/// [`BcaError::NotPositive`] for a mass not finite and > 0.
pub fn reduced_mass(mu_k: f64, mu_next: f64) -> Result<f64, BcaError> {
    let a = check_positive("mu_k", mu_k)?;
    let b = check_positive("mu_next", mu_next)?;
    Ok(a * b / (a + b))
}

/// Paper label `max1` (Sec. IV): the energy of the compression per unit reduced mass, which is
/// conserved and equals $\tfrac12 \dot z_k^2(0)$; returns the left-hand side.
///
/// # Formula
/// ```math
/// $$ \tfrac12 \dot z_k^2(t) + \frac{\zeta_k(n)}{n\mathcal M_k} z_k^n(t)
///    = \tfrac12 \dot z_k^2(0) $$
/// ```
///
/// # Domain
/// `n > 1`, $\zeta_k, \mathcal M_k > 0$, `z` and `zdot` finite (the potential is zero for
/// `z <= 0`).
///
/// # Errors
/// [`BcaError`] naming the first argument outside its domain.
pub fn compression_energy(
    zeta: f64,
    reduced_mass: f64,
    n: f64,
    z: f64,
    zdot: f64,
) -> Result<f64, BcaError> {
    let n = check_exponent(n)?;
    let zeta = check_positive("zeta", zeta)?;
    let mass = check_positive("reduced_mass", reduced_mass)?;
    let z = check_finite("z", z)?;
    let zdot = check_finite("zdot", zdot)?;
    Ok(0.5 * zdot * zdot + zeta / (n * mass) * contact_power(z, n))
}

/// The maximum compression $z_k^{max}$ (Sec. IV, unlabelled, after `TK-eq`), where the two
/// granules' velocities are equal.
///
/// # Formula
/// ```math
/// $$ z_k^{max} = \left(\frac{n\mathcal M_k}{2\zeta_k(n)}\dot z_k^2(0)\right)^{1/n} $$
/// ```
///
/// # Domain
/// `n > 1`, $\zeta_k, \mathcal M_k, \dot z_k(0) > 0$.
///
/// # Errors
/// [`BcaError`] naming the first argument outside its domain.
pub fn max_compression(zeta: f64, reduced_mass: f64, n: f64, zdot0: f64) -> Result<f64, BcaError> {
    check_collision(zeta, reduced_mass, n, zdot0)?;
    Ok((n * reduced_mass / (2.0 * zeta) * zdot0 * zdot0).powf(1.0 / n))
}

/// Paper label `max` (Sec. IV): the compression rate $\dot z_k$ at compression `z` during the
/// approach, from energy conservation (`max1`).
///
/// # Formula
/// ```math
/// $$ \dot z_k(t) = \left(\dot z_k^2(0) - \frac{2\zeta_k(n)}{n\mathcal M_k} z_k^n(t)\right)^{1/2} $$
/// ```
///
/// # Domain
/// `n > 1`, $\zeta_k, \mathcal M_k, \dot z_k(0) > 0$, $0 \le z \le z_k^{max}$.
///
/// # Errors
/// [`BcaError::CompressionOutOfRange`] outside $[0, z^{max}]$, [`BcaError`] naming any other
/// argument outside its domain.
pub fn compression_rate(
    zeta: f64,
    reduced_mass: f64,
    n: f64,
    zdot0: f64,
    z: f64,
) -> Result<f64, BcaError> {
    let z_max = max_compression(zeta, reduced_mass, n, zdot0)?;
    let radicand = zdot0 * zdot0 - 2.0 * zeta / (n * reduced_mass) * contact_power(z, n);
    if !(z >= 0.0 && radicand >= 0.0) {
        return Err(BcaError::CompressionOutOfRange { value: z, z_max });
    }
    Ok(radicand.sqrt())
}

/// Paper label `compress-time` (Sec. IV): the residence time $T_k$ in closed form, the integral
/// `TK-eq` done exactly. (The integral itself is evaluated numerically, independently, by
/// [`crate::quadrature::residence_time_quadrature`].)
///
/// # Formula
/// ```math
/// $$ T_k = \sqrt\pi \left(\frac{n\mathcal M_k}{2\zeta_k(n)}\right)^{1/n}
///    [\dot z_k(0)]^{2/n-1}\frac{\Gamma(1+1/n)}{\Gamma(1/n + 1/2)} $$
/// ```
///
/// # Domain
/// `n > 1`, $\zeta_k, \mathcal M_k, \dot z_k(0) > 0$.
///
/// # Errors
/// [`BcaError`] naming the first argument outside its domain.
pub fn residence_time(zeta: f64, reduced_mass: f64, n: f64, zdot0: f64) -> Result<f64, BcaError> {
    check_collision(zeta, reduced_mass, n, zdot0)?;
    let gamma_ratio = gamma(1.0 + 1.0 / n) / gamma(1.0 / n + 0.5);
    Ok(std::f64::consts::PI.sqrt()
        * (n * reduced_mass / (2.0 * zeta)).powf(1.0 / n)
        * zdot0.powf(2.0 / n - 1.0)
        * gamma_ratio)
}

/// Rounding of statrs' Gamma ratio $\Gamma(1+1/n)/\Gamma(1/n+1/2)$ in [`residence_time`], in
/// machine epsilons: measured worst 33 ulp over 40 001 values of n in [1.001, 6] against
/// 30-digit arithmetic (statrs' Lanczos Gamma is good to about 18 ulp per call, not the
/// 16 digits its documentation claims); 48 leaves a margin of 1.5.
pub const GAMMA_RATIO_ROUNDING_ULPS: f64 = 48.0;

/// A bound on the relative rounding error of [`residence_time`] as evaluated in `f64`, for
/// comparisons against an independent evaluation (the quadrature of `TK-eq`).
///
/// # Formula
/// ```math
/// $$ \epsilon\left(G + 6 + \frac{|\ln A|}{2n} + \tfrac32|\ln\dot z_k(0)|\right),\qquad
///    A = \frac{n\mathcal M_k}{2\zeta_k(n)} $$
/// ```
/// with $G$ = [`GAMMA_RATIO_ROUNDING_ULPS`]: six correctly rounded products, quotients and
/// powers, the rounding of the exponents $1/n$ and $2/n-1$ (half an ulp and one and a half
/// ulp, amplified by the logarithms of their bases), and the Gamma ratio.
///
/// # Domain
/// As [`residence_time`].
///
/// # Errors
/// [`BcaError`] naming the first argument outside its domain.
pub fn residence_time_rounding(
    zeta: f64,
    reduced_mass: f64,
    n: f64,
    zdot0: f64,
) -> Result<f64, BcaError> {
    check_collision(zeta, reduced_mass, n, zdot0)?;
    let a = n * reduced_mass / (2.0 * zeta);
    Ok(f64::EPSILON
        * (GAMMA_RATIO_ROUNDING_ULPS + 6.0 + a.ln().abs() / (2.0 * n) + 1.5 * zdot0.ln().abs()))
}

/// Paper label `totaltime` (Sec. IV): the time for the pulse to pass granule $k$,
/// $t_k = \sum_{k'=1}^{k} T_{k'}$, for every $k$ (cumulative sums of the residence times).
///
/// # Formula
/// ```math
/// $$ t = \sum_{k'=1}^{k} T_{k'} $$
/// ```
///
/// # Domain
/// Residence times finite and `>= 0`.
///
/// # Errors
/// [`BcaError::OutOfRange`] for a residence time that is negative or not finite.
pub fn total_times(residence_times: &[f64]) -> Result<Vec<f64>, BcaError> {
    let mut sum = 0.0;
    residence_times
        .iter()
        .map(|&t| {
            if !(t.is_finite() && t >= 0.0) {
                return Err(BcaError::OutOfRange {
                    name: "residence_times",
                    value: t,
                    allowed: "finite and >= 0",
                });
            }
            sum += t;
            Ok(sum)
        })
        .collect()
}

/// Arrival times of the pulse at each granule from the residence times ($T_k$ of the contact
/// $(k, k+1)$, `k = 1..N-1`): the convention is `arrival_1 = 0` and
/// `arrival_{k+1} = arrival_k + T_k`, so `arrival_{k+1}` is $t_k$ of `totaltime`. Returns N
/// values.
///
/// # Errors
/// As [`total_times`].
pub fn arrival_times(residence_times: &[f64]) -> Result<Vec<f64>, BcaError> {
    let mut arrivals = Vec::with_capacity(residence_times.len() + 1);
    arrivals.push(0.0);
    arrivals.extend(total_times(residence_times)?);
    Ok(arrivals)
}

/// The force of the effective contact at compression `z`, $\zeta_k(n) z_+^{n-1}$ (the first line
/// of `max-force-general` at $z = z^{max}$).
///
/// # Errors
/// [`BcaError`] naming the first argument outside its domain.
pub fn contact_force(zeta: f64, n: f64, z: f64) -> Result<f64, BcaError> {
    let n = check_exponent(n)?;
    let zeta = check_positive("zeta", zeta)?;
    Ok(zeta * contact_power(check_finite("z", z)?, n - 1.0))
}

/// Paper label `max-force-general` (Sec. IV): the maximum force $\bar F$ between two colliding
/// granules, at the maximum compression (second line of the printed equation; the first line
/// is [`contact_force`] at [`max_compression`]).
///
/// # Formula
/// ```math
/// $$ \bar F = \zeta_k(n) (z_k^{max})^{n-1}
///    = [\zeta_k(n)]^{1/n}\left(\frac{n\mathcal M_k \dot z_k^2(0)}{2}\right)^{\frac{n-1}{n}} $$
/// ```
///
/// # Domain
/// `n > 1`, $\zeta_k, \mathcal M_k, \dot z_k(0) > 0$.
///
/// # Errors
/// [`BcaError`] naming the first argument outside its domain.
pub fn max_force(zeta: f64, reduced_mass: f64, n: f64, zdot0: f64) -> Result<f64, BcaError> {
    check_collision(zeta, reduced_mass, n, zdot0)?;
    Ok(zeta.powf(1.0 / n) * (n * reduced_mass * zdot0 * zdot0 / 2.0).powf((n - 1.0) / n))
}

/// The special arguments of Sec. IV for two equal granules around one small one:
/// $\zeta_k(n) = \mathcal R/2^{n-1}$ and $\mathcal M_k = \mu/2$.
fn equal_pair(stiffness: f64, mu: f64, n: f64) -> Result<(f64, f64), BcaError> {
    let n = check_exponent(n)?;
    let zeta = check_positive("stiffness", stiffness)? / 2f64.powf(n - 1.0);
    Ok((zeta, check_positive("mu", mu)? / 2.0))
}

/// Paper label `max-force` (Sec. IV), as printed: the maximum force in the three-grain chain.
/// Typed from the paper; shares no code with [`max_force_three_grain`].
///
/// # Formula
/// ```math
/// $$ \bar F = \frac{n\mu}{4}\left(\frac{\mathcal R}{n 2^{n-3}\mu}\right)^{1/n} $$
/// ```
///
/// # Domain
/// `n > 1`, $\mu, \mathcal R > 0$.
///
/// # Errors
/// [`BcaError`] naming the first argument outside its domain.
pub fn max_force_three_grain_printed(mu: f64, stiffness: f64, n: f64) -> Result<f64, BcaError> {
    if !(n.is_finite() && n > 1.0) {
        return Err(BcaError::InvalidExponent { value: n });
    }
    for (name, value) in [("mu", mu), ("stiffness", stiffness)] {
        if !(value.is_finite() && value > 0.0) {
            return Err(BcaError::NotPositive { name, value });
        }
    }
    Ok(n * mu / 4.0 * (stiffness / (n * 2f64.powf(n - 3.0) * mu)).powf(1.0 / n))
}

/// `max-force` specialized: `max-force-general` ([`max_force`]) with
/// $\mathcal M_k = \mu/2$, $\zeta_k(n) = \mathcal R/2^{n-1}$ and $\dot z_k(0) = 1$.
///
/// # Errors
/// [`BcaError`] naming the first argument outside its domain.
pub fn max_force_three_grain(mu: f64, stiffness: f64, n: f64) -> Result<f64, BcaError> {
    let (zeta, mass) = equal_pair(stiffness, mu, n)?;
    max_force(zeta, mass, n, 1.0)
}

/// Paper label `freq-1` (Sec. IV), as printed: the small granule's frequency in the three-grain
/// chain. Typed from the paper; shares no code with [`frequency_three_grain`].
///
/// # Formula
/// ```math
/// $$ f \approx \frac{1}{2\pi}\sqrt{\frac{2(n-1)\mu}{m}}\left(\frac{\mathcal R}{\mu}\right)^{1/n}
///    \left(\frac{n}{8}\right)^{\frac{n-2}{2n}} $$
/// ```
///
/// # Domain
/// `n > 1`, $m, \mu, \mathcal R > 0$.
///
/// # Errors
/// [`BcaError`] naming the first argument outside its domain.
pub fn frequency_three_grain_printed(
    m: f64,
    mu: f64,
    stiffness: f64,
    n: f64,
) -> Result<f64, BcaError> {
    if !(n.is_finite() && n > 1.0) {
        return Err(BcaError::InvalidExponent { value: n });
    }
    for (name, value) in [("small_mass", m), ("mu", mu), ("stiffness", stiffness)] {
        if !(value.is_finite() && value > 0.0) {
            return Err(BcaError::NotPositive { name, value });
        }
    }
    Ok(1.0 / (2.0 * std::f64::consts::PI)
        * (2.0 * (n - 1.0) * mu / m).sqrt()
        * (stiffness / mu).powf(1.0 / n)
        * (n / 8.0).powf((n - 2.0) / (2.0 * n)))
}

/// `freq-1` specialized: `eq-3` ([`effective::small_granule_frequency`]) with the force of
/// `max-force-general` specialized ([`max_force_three_grain`]).
///
/// # Errors
/// [`BcaError`] naming the first argument outside its domain.
pub fn frequency_three_grain(m: f64, mu: f64, stiffness: f64, n: f64) -> Result<f64, BcaError> {
    let force = max_force_three_grain(mu, stiffness, n)?;
    Ok(effective::small_granule_frequency(m, stiffness, n, force)?)
}

/// Paper label `TK` (Sec. V A), as printed: the residence time on an interior granule of the
/// simple decorated chain. Typed from the paper; shares no code with [`residence_time_simple`].
///
/// # Formula
/// ```math
/// $$ T_k = \sqrt\pi\left(\frac{n 2^{n-3}\mu}{\mathcal R^{n-1}}\right)^{1/n}
///    \frac{\Gamma(1+1/n)}{\Gamma(1/n+1/2)} $$
/// ```
/// with $\mu$ of `interiorrenmass`.
///
/// # Domain
/// `n > 1`, $\mu, \mathcal R > 0$.
///
/// # Errors
/// [`BcaError`] naming the first argument outside its domain.
pub fn residence_time_simple_printed(mu: f64, stiffness: f64, n: f64) -> Result<f64, BcaError> {
    if !(n.is_finite() && n > 1.0) {
        return Err(BcaError::InvalidExponent { value: n });
    }
    for (name, value) in [("mu", mu), ("stiffness", stiffness)] {
        if !(value.is_finite() && value > 0.0) {
            return Err(BcaError::NotPositive { name, value });
        }
    }
    let base = n * 2f64.powf(n - 3.0) * mu / stiffness.powf(n - 1.0);
    Ok(
        std::f64::consts::PI.sqrt() * base.powf(1.0 / n) * gamma(1.0 + 1.0 / n)
            / gamma(1.0 / n + 0.5),
    )
}

/// `TK` specialized: `compress-time` ([`residence_time`]) with $\mathcal M_k = \mu/2$,
/// $\zeta_k(n) = \mathcal R/2^{n-1}$ and $\dot z_k(0) = v_k$, the granule's `binary-1` velocity
/// (which the printed form leaves out, i.e. sets to 1).
///
/// # Errors
/// [`BcaError`] naming the first argument outside its domain.
pub fn residence_time_simple(
    mu: f64,
    stiffness: f64,
    n: f64,
    velocity: f64,
) -> Result<f64, BcaError> {
    let (zeta, mass) = equal_pair(stiffness, mu, n)?;
    residence_time(zeta, mass, n, velocity)
}

/// The BCA prediction for an effective chain of N granules.
///
/// Per granule $k = 1..N$: the velocity $v_k$ (`binary-1` times the chain's initial velocity;
/// the collisions are elastic, so all velocities scale with it) and the arrival time.
/// Per contact $(k, k+1)$, $k = 1..N-1$: reduced mass (`reducedmass`), residence time $T_k$
/// (`compress-time` with $\dot z_k(0) = v_k$), maximum compression and maximum force
/// (`max-force-general`). Arrival times follow `totaltime` with the convention
/// `arrival_1 = 0`, `arrival_{k+1} = arrival_k + T_k`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BcaPrediction {
    /// $v_k$, one per granule.
    pub velocities: Vec<f64>,
    /// Arrival time of the pulse at each granule ($0$ for the first).
    pub arrival_times: Vec<f64>,
    /// $\mathcal M_k$, one per contact.
    pub reduced_masses: Vec<f64>,
    /// $T_k$, one per contact.
    pub residence_times: Vec<f64>,
    /// $z_k^{max}$, one per contact.
    pub max_compressions: Vec<f64>,
    /// $\bar F_k$, one per contact.
    pub max_forces: Vec<f64>,
    /// The BCA needs `n > 2` and the effective chain's own validity.
    pub validity: Validity,
}

/// The BCA prediction for an effective chain (see [`BcaPrediction`]).
///
/// # Errors
/// [`BcaError`] if a formula rejects the chain's parameters (it cannot for a chain built by
/// [`EffectiveChain::of`] or [`EffectiveChain::from_parts`]).
pub fn predict(chain: &EffectiveChain) -> Result<BcaPrediction, BcaError> {
    let n = chain.exponent();
    let v1 = chain.initial_velocity();
    let velocities: Vec<f64> = bca_velocities(chain.masses())?
        .into_iter()
        .map(|v| v * v1)
        .collect();
    let contacts = chain.len() - 1;
    let mut prediction = BcaPrediction {
        velocities,
        arrival_times: Vec::new(),
        reduced_masses: Vec::with_capacity(contacts),
        residence_times: Vec::with_capacity(contacts),
        max_compressions: Vec::with_capacity(contacts),
        max_forces: Vec::with_capacity(contacts),
        validity: bca_validity(n).and(chain.validity().clone()),
    };
    for k in 0..contacts {
        let (zeta, v) = (chain.stiffnesses()[k], prediction.velocities[k]);
        let mass = reduced_mass(chain.masses()[k], chain.masses()[k + 1])?;
        prediction.reduced_masses.push(mass);
        prediction
            .residence_times
            .push(residence_time(zeta, mass, n, v)?);
        prediction
            .max_compressions
            .push(max_compression(zeta, mass, n, v)?);
        prediction.max_forces.push(max_force(zeta, mass, n, v)?);
    }
    prediction.arrival_times = arrival_times(&prediction.residence_times)?;
    Ok(prediction)
}
