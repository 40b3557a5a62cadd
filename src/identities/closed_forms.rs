//! Identity checks of Sec. IV: the closed forms of the binary collision approximation.

use super::{
    generator, log_uniform, random_exponent, random_small_radius, relative_deviation, Discrepancy,
    IdentityError, Point, Tally, Variant, ALGEBRAIC_RTOL, CONSERVATION_RTOL, EXPONENTS,
    QUADRATURE_RTOL, RANDOM_POINTS, SCALES, SMALL_RADII,
};
use crate::bca;
use crate::chain::Chain;
use crate::effective::{self, EffectiveChain, EffectiveStart};
use crate::quadrature;
use serde::Serialize;
use statrs::function::gamma::gamma;

/// `compress-time` against the quadrature of `TK-eq`, and whether the quadrature's error
/// estimate bounds the difference.
///
/// The difference $|T_{quad} - T_{closed}|$ contains the rounding of both sides. The strict
/// comparison asks the quadrature's estimate alone to bound it; the full one adds the closed
/// form's own rounding bound ([`bca::residence_time_rounding`], dominated by statrs' Gamma).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct QuadratureCheck {
    /// Closed form against quadrature.
    pub agreement: Discrepancy,
    /// Points where the difference exceeded the quadrature's estimate plus the closed form's
    /// rounding bound.
    pub bound_violations: usize,
    /// Largest ratio of the difference to that bound (must stay <= 1).
    pub worst_error_to_bound: f64,
    /// Where it occurred.
    pub worst_error_to_bound_at: Point,
    /// Points where the difference exceeded the quadrature's estimate alone.
    pub strict_bound_violations: usize,
    /// Largest ratio of the difference to the quadrature's estimate alone.
    pub worst_error_to_estimate: f64,
    /// Where it occurred.
    pub worst_error_to_estimate_at: Point,
    /// Largest number of integrand evaluations at one point.
    pub max_evaluations: usize,
}

/// The worst ratio seen and where, counting the points above 1.
#[derive(Default)]
struct RatioTally {
    worst: f64,
    at: Point,
    violations: usize,
}

impl RatioTally {
    fn record(&mut self, ratio: f64, at: &Point) {
        if ratio.is_nan() || ratio > 1.0 {
            self.violations += 1;
        }
        if ratio.is_nan() || ratio > self.worst || self.at.is_empty() {
            self.worst = ratio;
            self.at = at.clone();
        }
    }
}

/// The closed form with the exponent of $\dot z_k(0)$ off by 0.1 ($2/n - 0.9$): the negative
/// control of [`compress_time_vs_quadrature`].
fn residence_time_wrong(zeta: f64, mass: f64, n: f64, zdot0: f64) -> f64 {
    std::f64::consts::PI.sqrt()
        * (n * mass / (2.0 * zeta)).powf(1.0 / n)
        * zdot0.powf(2.0 / n - 0.9)
        * gamma(1.0 + 1.0 / n)
        / gamma(1.0 / n + 0.5)
}

/// `compress-time` (closed form, Gamma functions) against `TK-eq` by quadrature.
///
/// Fixed points: every combination of [`EXPONENTS`] and [`SCALES`] for $\zeta_k$,
/// $\mathcal M_k$ and $\dot z_k(0)$; random points: `n` in (1.001, 6], the three scales
/// log-uniform in [1e-6, 1e6]. Tolerance [`QUADRATURE_RTOL`]. Also counts the points where the
/// quadrature's error estimate, alone and with the closed form's rounding bound, fails to bound
/// $|T_{quad} - T_{closed}|$ (see [`QuadratureCheck`]).
///
/// Negative control: the exponent of $\dot z_k(0)$ off by 0.1 ($2/n - 0.9$).
///
/// # Errors
/// [`IdentityError`] if a formula rejects a test point or the quadrature does not converge.
pub fn compress_time_vs_quadrature(variant: Variant) -> Result<QuadratureCheck, IdentityError> {
    let mut tally = Tally::new(
        "compress-time-vs-quadrature",
        &["compress-time", "TK-eq"],
        variant,
        QUADRATURE_RTOL,
    );
    let (mut full, mut strict) = (RatioTally::default(), RatioTally::default());
    let mut max_evaluations = 0;
    let mut point = |tally: &mut Tally, zeta: f64, mass: f64, n: f64, v: f64| {
        let quad = quadrature::residence_time_quadrature(zeta, mass, n, v)?;
        let closed = match variant {
            Variant::AsStated => bca::residence_time(zeta, mass, n, v)?,
            Variant::NegativeControl => residence_time_wrong(zeta, mass, n, v),
        };
        let at = vec![
            ("n", n),
            ("zeta", zeta),
            ("reduced_mass", mass),
            ("zdot0", v),
        ];
        tally.record(&at, relative_deviation(quad.value, closed));
        let difference = (quad.value - closed).abs();
        let closed_rounding = bca::residence_time_rounding(zeta, mass, n, v)? * closed.abs();
        full.record(difference / (quad.error_estimate + closed_rounding), &at);
        strict.record(difference / quad.error_estimate, &at);
        max_evaluations = max_evaluations.max(quad.evaluations);
        Ok::<(), IdentityError>(())
    };
    for &n in EXPONENTS {
        for &zeta in SCALES {
            for &mass in SCALES {
                for &v in SCALES {
                    point(&mut tally, zeta, mass, n, v)?;
                }
            }
        }
    }
    tally.random_phase();
    let mut rng = generator();
    for _ in 0..RANDOM_POINTS {
        let n = random_exponent(&mut rng);
        let zeta = log_uniform(&mut rng, 1e-6, 1e6);
        let mass = log_uniform(&mut rng, 1e-6, 1e6);
        let v = log_uniform(&mut rng, 1e-6, 1e6);
        point(&mut tally, zeta, mass, n, v)?;
    }
    Ok(QuadratureCheck {
        agreement: tally.finish(),
        bound_violations: full.violations,
        worst_error_to_bound: full.worst,
        worst_error_to_bound_at: full.at,
        strict_bound_violations: strict.violations,
        worst_error_to_estimate: strict.worst,
        worst_error_to_estimate_at: strict.at,
        max_evaluations,
    })
}

/// The three-grain parameters at a small radius `r`: $(m, \mathcal R, \mu)$ from `radiusren` and
/// `massren`.
fn three_grain_parameters(r: f64) -> Result<(f64, f64, f64), IdentityError> {
    let m = r * r * r;
    Ok((
        m,
        effective::three_grain_stiffness(r)?,
        effective::three_grain_mass(m)?,
    ))
}

/// Runs `point(tally, n, r)` on the fixed grid [`EXPONENTS`] x [`SMALL_RADII`] and on
/// [`RANDOM_POINTS`] random `(n, r)`.
fn over_exponents_and_radii(
    tally: &mut Tally,
    mut point: impl FnMut(&mut Tally, f64, f64) -> Result<(), IdentityError>,
) -> Result<(), IdentityError> {
    for &n in EXPONENTS {
        for &r in SMALL_RADII {
            point(tally, n, r)?;
        }
    }
    tally.random_phase();
    let mut rng = generator();
    for _ in 0..RANDOM_POINTS {
        let n = random_exponent(&mut rng);
        let r = random_small_radius(&mut rng);
        point(tally, n, r)?;
    }
    Ok(())
}

/// `max-force` as printed against `max-force-general` specialized ($\mathcal M_k = \mu/2$,
/// $\zeta_k = \mathcal R/2^{n-1}$, $\dot z_k(0) = 1$), with $\mathcal R$ of `radiusren` and $\mu$
/// of `massren` at each small radius.
///
/// Points: [`EXPONENTS`] x [`SMALL_RADII`] and random `(n, r)`. Tolerance [`ALGEBRAIC_RTOL`].
///
/// Negative control: the printed form with $n\mu/2$ for $n\mu/4$ (a factor of 2).
///
/// # Errors
/// [`IdentityError`] if a formula rejects a test point.
pub fn max_force_printed_vs_specialized(variant: Variant) -> Result<Discrepancy, IdentityError> {
    let mut tally = Tally::new(
        "max-force",
        &["max-force", "max-force-general"],
        variant,
        ALGEBRAIC_RTOL,
    );
    over_exponents_and_radii(&mut tally, |tally, n, r| {
        let (_, stiffness, mu) = three_grain_parameters(r)?;
        let printed = bca::max_force_three_grain_printed(mu, stiffness, n)?;
        let printed = match variant {
            Variant::AsStated => printed,
            Variant::NegativeControl => 2.0 * printed,
        };
        let specialized = bca::max_force_three_grain(mu, stiffness, n)?;
        tally.record(
            &[("n", n), ("r", r)],
            relative_deviation(printed, specialized),
        );
        Ok(())
    })?;
    Ok(tally.finish())
}

/// The two lines of `max-force-general`: $\zeta_k (z_k^{max})^{n-1}$ against
/// $\zeta_k^{1/n}(n\mathcal M_k\dot z_k^2(0)/2)^{(n-1)/n}$.
///
/// Points: [`EXPONENTS`] x [`SCALES`]^3 and random. Tolerance [`ALGEBRAIC_RTOL`].
///
/// Negative control: the second line's outer exponent off by 0.1 ($(n-1)/n + 0.1$).
///
/// # Errors
/// [`IdentityError`] if a formula rejects a test point.
pub fn max_force_general_forms(variant: Variant) -> Result<Discrepancy, IdentityError> {
    let mut tally = Tally::new(
        "max-force-general-forms",
        &["max-force-general"],
        variant,
        ALGEBRAIC_RTOL,
    );
    let point = |tally: &mut Tally, zeta: f64, mass: f64, n: f64, v: f64| {
        let z_max = bca::max_compression(zeta, mass, n, v)?;
        let first = bca::contact_force(zeta, n, z_max)?;
        let second = match variant {
            Variant::AsStated => bca::max_force(zeta, mass, n, v)?,
            Variant::NegativeControl => {
                zeta.powf(1.0 / n) * (n * mass * v * v / 2.0).powf((n - 1.0) / n + 0.1)
            }
        };
        let at = [
            ("n", n),
            ("zeta", zeta),
            ("reduced_mass", mass),
            ("zdot0", v),
        ];
        tally.record(&at, relative_deviation(first, second));
        Ok::<(), IdentityError>(())
    };
    over_collisions(&mut tally, point)?;
    Ok(tally.finish())
}

/// Runs `point(tally, zeta, mass, n, zdot0)` on [`EXPONENTS`] x [`SCALES`]^3 and random points.
fn over_collisions(
    tally: &mut Tally,
    mut point: impl FnMut(&mut Tally, f64, f64, f64, f64) -> Result<(), IdentityError>,
) -> Result<(), IdentityError> {
    for &n in EXPONENTS {
        for &zeta in SCALES {
            for &mass in SCALES {
                for &v in SCALES {
                    point(tally, zeta, mass, n, v)?;
                }
            }
        }
    }
    tally.random_phase();
    let mut rng = generator();
    for _ in 0..RANDOM_POINTS {
        let n = random_exponent(&mut rng);
        let zeta = log_uniform(&mut rng, 1e-6, 1e6);
        let mass = log_uniform(&mut rng, 1e-6, 1e6);
        let v = log_uniform(&mut rng, 1e-6, 1e6);
        point(tally, zeta, mass, n, v)?;
    }
    Ok(())
}

/// The condition number of `eq-3` with respect to $\mathcal R$ and $\bar F$, at least 1: the sum
/// of the magnitudes of their exponents, $(1 + |n-2|)/(2(n-1))$ (about 1000 at n = 1.001).
pub fn eq3_condition(n: f64) -> f64 {
    ((1.0 + (n - 2.0).abs()) / (2.0 * (n - 1.0))).max(1.0)
}

/// `freq-1` as printed against `eq-3` composed with `max-force`, both with `max-force` as printed
/// and with `max-force-general` specialized (the worse of the two is recorded), at the
/// three-grain parameters of each small radius.
///
/// The recorded deviation is the relative deviation divided by the condition number of `eq-3`
/// (`eq3_condition`): near n = 1, `eq-3` raises $\mathcal R$ and $\bar F$ to powers near
/// $\pm 1/(2(n-1))$ and amplifies their rounding by that much (measured: 7.5e-14 raw at
/// n = 1.001, r = 0.01, where the printed form is exact to 6e-17 against 40-digit arithmetic).
///
/// Points: [`EXPONENTS`] x [`SMALL_RADII`] and random `(n, r)`. Tolerance [`ALGEBRAIC_RTOL`].
///
/// Negative control: the printed form with the exponent of $\mathcal R/\mu$ off by 0.1
/// ($1/n + 0.1$).
///
/// # Errors
/// [`IdentityError`] if a formula rejects a test point.
pub fn freq1_vs_eq3(variant: Variant) -> Result<Discrepancy, IdentityError> {
    let mut tally = Tally::new(
        "freq-1",
        &["freq-1", "eq-3", "max-force"],
        variant,
        ALGEBRAIC_RTOL,
    );
    over_exponents_and_radii(&mut tally, |tally, n, r| {
        let (m, stiffness, mu) = three_grain_parameters(r)?;
        let printed = bca::frequency_three_grain_printed(m, mu, stiffness, n)?;
        let printed = match variant {
            Variant::AsStated => printed,
            Variant::NegativeControl => printed * (stiffness / mu).powf(0.1),
        };
        let specialized = bca::frequency_three_grain(m, mu, stiffness, n)?;
        let force = bca::max_force_three_grain_printed(mu, stiffness, n)?;
        let via_printed_force = effective::small_granule_frequency(m, stiffness, n, force)?;
        let deviation = relative_deviation(printed, specialized)
            .max(relative_deviation(printed, via_printed_force));
        tally.record(&[("n", n), ("r", r)], deviation / eq3_condition(n));
        Ok(())
    })?;
    Ok(tally.finish())
}

/// Fractions of $z^{max}$ at which [`energy_along_max`] evaluates the energy.
pub const COMPRESSION_FRACTIONS: &[f64] = &[0.0, 0.3, 0.7, 0.99, 0.999_999];

/// `max1` along `max`: the energy $\tfrac12\dot z^2 + \zeta z^n/(n\mathcal M)$ with $\dot z$ of
/// `max` equals $\tfrac12\dot z_k^2(0)$ at compressions $z = s\,z^{max}$,
/// $s \in$ [`COMPRESSION_FRACTIONS`].
///
/// Points: [`EXPONENTS`] x [`SCALES`]^3 (each at every fraction) and random. Tolerance
/// [`ALGEBRAIC_RTOL`].
///
/// Negative control: `max` with $\zeta/(n\mathcal M)$ for $2\zeta/(n\mathcal M)$ (a factor of 2).
///
/// # Errors
/// [`IdentityError`] if a formula rejects a test point.
pub fn energy_along_max(variant: Variant) -> Result<Discrepancy, IdentityError> {
    let mut tally = Tally::new("energy-z", &["max1", "max"], variant, ALGEBRAIC_RTOL);
    over_collisions(&mut tally, |tally, zeta, mass, n, v| {
        let z_max = bca::max_compression(zeta, mass, n, v)?;
        let mut worst: f64 = 0.0;
        for &s in COMPRESSION_FRACTIONS {
            let z = s * z_max;
            let zdot = match variant {
                Variant::AsStated => bca::compression_rate(zeta, mass, n, v, z)?,
                Variant::NegativeControl => (v * v - zeta / (n * mass) * z.powf(n)).sqrt(),
            };
            let energy = bca::compression_energy(zeta, mass, n, z, zdot)?;
            worst = worst.max(relative_deviation(energy, 0.5 * v * v));
        }
        let at = [
            ("n", n),
            ("zeta", zeta),
            ("reduced_mass", mass),
            ("zdot0", v),
        ];
        tally.record(&at, worst);
        Ok(())
    })?;
    Ok(tally.finish())
}

/// `eom-11` and `eq-z1` with `reducedmass`: $\ddot x_k - \ddot x_{k+1}$ of the pair equals
/// $-\zeta_k z^{n-1}/\mathcal M_k$.
///
/// Points: [`EXPONENTS`] x [`SCALES`] for $\mu_k$ and $\mu_{k+1}$ x compressions
/// {1e-3, 0.1, 1, 3}, $\zeta_k = 1$, and random. Tolerance [`ALGEBRAIC_RTOL`].
///
/// Negative control: the reduced mass doubled.
///
/// # Errors
/// [`IdentityError`] if a formula rejects a test point.
pub fn reduced_mass_identity(variant: Variant) -> Result<Discrepancy, IdentityError> {
    let mut tally = Tally::new(
        "reduced-mass",
        &["eom-11", "eq-z1", "reducedmass", "variable"],
        variant,
        ALGEBRAIC_RTOL,
    );
    let point = |tally: &mut Tally, zeta: f64, a: f64, b: f64, n: f64, z: f64| {
        let (acc_k, acc_next) = bca::pair_accelerations(zeta, a, b, n, z, 0.0)?;
        let mass = bca::reduced_mass(a, b)?;
        let mass = match variant {
            Variant::AsStated => mass,
            Variant::NegativeControl => 2.0 * mass,
        };
        let zddot = bca::compression_acceleration(zeta, mass, n, bca::compression(z, 0.0)?)?;
        let at = [
            ("n", n),
            ("zeta", zeta),
            ("mu_k", a),
            ("mu_next", b),
            ("z", z),
        ];
        tally.record(&at, relative_deviation(acc_k - acc_next, zddot));
        Ok::<(), IdentityError>(())
    };
    for &n in EXPONENTS {
        for &a in SCALES {
            for &b in SCALES {
                for z in [1e-3, 0.1, 1.0, 3.0] {
                    point(&mut tally, 1.0, a, b, n, z)?;
                }
            }
        }
    }
    tally.random_phase();
    let mut rng = generator();
    for _ in 0..RANDOM_POINTS {
        let n = random_exponent(&mut rng);
        let zeta = log_uniform(&mut rng, 1e-6, 1e6);
        let a = log_uniform(&mut rng, 1e-6, 1e6);
        let b = log_uniform(&mut rng, 1e-6, 1e6);
        let z = log_uniform(&mut rng, 1e-6, 10.0);
        point(&mut tally, zeta, a, b, n, z)?;
    }
    Ok(tally.finish())
}

/// `binary-1` with a factor of 2 dropped: the negative control of [`binary1_elastic`].
fn velocities_wrong(masses: &[f64]) -> Vec<f64> {
    let mut v = vec![1.0];
    for pair in masses.windows(2) {
        let last = v[v.len() - 1];
        v.push(last / (1.0 + pair[1] / pair[0]));
    }
    v
}

/// Mass sequences for [`binary1_elastic`]: pairs with ratios 1e-6..1e6, the effective chains of
/// decorated chains (N = 5, every fixed `r` and `n`) and of a tapered one (N = 50, r = 0.3,
/// S = 0.006).
fn mass_sequences() -> Result<Vec<(Point, Vec<f64>)>, IdentityError> {
    let mut sequences = Vec::new();
    for ratio in [1e-6, 1e-3, 0.5, 1.0, 2.0, 1e3, 1e6] {
        sequences.push((vec![("mass_ratio", ratio)], vec![1.0, ratio]));
    }
    for &n in EXPONENTS {
        for &r in SMALL_RADII {
            let chain = EffectiveChain::of(&Chain::decorated(5, r, n)?, EffectiveStart::Paper)?;
            sequences.push((vec![("n", n), ("r", r)], chain.masses().to_vec()));
        }
    }
    let tapered = Chain::tapered_decorated(50, 0.3, 0.006, 2.5)?;
    let chain = EffectiveChain::of(&tapered, EffectiveStart::Paper)?;
    sequences.push((
        vec![("n", 2.5), ("r", 0.3), ("taper", 0.006)],
        chain.masses().to_vec(),
    ));
    Ok(sequences)
}

/// `binary-1` from momentum and energy conservation: for each collision $k \to k+1$ of a mass
/// sequence, given $v_k$ and $v_{k+1}$ of `binary-1`, momentum conservation fixes the striker's
/// velocity after the collision, $u = v_k - (\mu_{k+1}/\mu_k) v_{k+1}$, and the energy
/// $\mu_k v_k^2 - \mu_k u^2 - \mu_{k+1}v_{k+1}^2$ must vanish (relative to $\mu_k v_k^2$).
///
/// Points: mass pairs with ratios 1e-6..1e6, the effective chains of decorated chains (N = 5,
/// every fixed `r` and `n`) and of a tapered one (N = 50, r = 0.3, S = 0.006), and random
/// sequences of 10 masses log-uniform in [1e-3, 1e3]; the worst collision of a sequence is
/// recorded. Tolerance [`CONSERVATION_RTOL`].
///
/// Negative control: `binary-1` without its factor 2, $v_{k+1} = v_k/(1+\mu_{k+1}/\mu_k)$.
///
/// # Errors
/// [`IdentityError`] if a formula rejects a test point.
pub fn binary1_elastic(variant: Variant) -> Result<Discrepancy, IdentityError> {
    let mut tally = Tally::new("bca-velocity", &["binary-1"], variant, CONSERVATION_RTOL);
    let sequence = |tally: &mut Tally, at: &Point, masses: &[f64]| {
        let v = match variant {
            Variant::AsStated => bca::bca_velocities(masses)?,
            Variant::NegativeControl => velocities_wrong(masses),
        };
        let mut worst: f64 = 0.0;
        for k in 0..masses.len() - 1 {
            let (a, b) = (masses[k], masses[k + 1]);
            let u = v[k] - b / a * v[k + 1];
            let before = a * v[k] * v[k];
            let after = a * u * u + b * v[k + 1] * v[k + 1];
            worst = worst.max((before - after).abs() / before);
        }
        tally.record(at, worst);
        Ok::<(), IdentityError>(())
    };
    for (at, masses) in mass_sequences()? {
        sequence(&mut tally, &at, &masses)?;
    }
    tally.random_phase();
    let mut rng = generator();
    for i in 0..RANDOM_POINTS {
        let masses: Vec<f64> = (0..10).map(|_| log_uniform(&mut rng, 1e-3, 1e3)).collect();
        sequence(&mut tally, &vec![("random_sequence", i as f64)], &masses)?;
    }
    Ok(tally.finish())
}
