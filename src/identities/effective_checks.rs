//! Identity checks of Sec. III: the effective chain.

use super::{
    generator, log_uniform, random_exponent, random_small_radius, relative_deviation, uniform,
    Discrepancy, IdentityError, Tally, Variant, ALGEBRAIC_RTOL, CONSERVATION_RTOL, DERIVATIVE_RTOL,
    EXPONENTS, RANDOM_POINTS, SMALL_RADII,
};
use crate::chain::{contact_stiffness, Chain, Kind};
use crate::effective::{self, EffectiveChain, EffectiveStart, SmallGranule};
use num_dual::first_derivative;
use rand_chacha::ChaCha8Rng;

/// Radii of the equal large granules $R_k = R_{k\pm2}$ in the reduction checks.
pub const LARGE_RADII: &[f64] = &[0.5, 1.0, 2.0];

/// Positions $(x_{k-1}, x_{k+1})$ (or $(x_k, x_{k+1})$) in the reduction checks: compressions
/// from 1e-3 to 3, one open contact, away from and at the origin.
pub const POSITION_PAIRS: &[(f64, f64)] =
    &[(1e-3, 0.0), (0.4, 0.1), (1.0, -0.5), (3.0, 0.0), (0.2, 0.5)];

/// Runs `point(tally, n, stiffness, at)` for every fixed exponent, large radius and small radius
/// (stiffness $r_k$ = `r-prime` of the two), then for random ones.
fn over_equal_contacts(
    tally: &mut Tally,
    mut point: impl FnMut(&mut Tally, f64, f64, &[(&'static str, f64)]) -> Result<(), IdentityError>,
) -> Result<(), IdentityError> {
    for &n in EXPONENTS {
        for &big in LARGE_RADII {
            for &r in SMALL_RADII {
                let s = contact_stiffness(big, r);
                point(tally, n, s, &[("n", n), ("large_radius", big), ("r", r)])?;
            }
        }
    }
    tally.random_phase();
    let mut rng = generator();
    for _ in 0..RANDOM_POINTS {
        let n = random_exponent(&mut rng);
        let big = log_uniform(&mut rng, 0.1, 10.0);
        let r = random_small_radius(&mut rng);
        let s = contact_stiffness(big, r);
        point(tally, n, s, &[("n", n), ("large_radius", big), ("r", r)])?;
    }
    Ok(())
}

/// `lg-2` with `lg-3` reduces to `eq-1aa` for equal contacts ($R_k = R_{k\pm2}$): $\alpha = 1$
/// and $\bar x$ is the midpoint; [`effective::xbar_weights`] are (1/2, 1/2).
///
/// Points: [`EXPONENTS`] x large radii [`LARGE_RADII`] x [`SMALL_RADII`], each at the position pairs
/// of [`POSITION_PAIRS`], and random. The worst of $|\alpha - 1|$, the positions' and the weights'
/// relative deviations is recorded. Tolerance [`ALGEBRAIC_RTOL`].
///
/// Negative control: `lg-2` with $1 + 2\alpha$ in the denominator (a factor of 2).
///
/// # Errors
/// [`IdentityError`] if a formula rejects a test point.
pub fn lg2_reduces_to_eq1aa(variant: Variant) -> Result<Discrepancy, IdentityError> {
    let mut tally = Tally::new(
        "xbar-weights",
        &["lg-2", "lg-3", "eq-1aa"],
        variant,
        ALGEBRAIC_RTOL,
    );
    over_equal_contacts(&mut tally, |tally, n, s, at| {
        let alpha = effective::xbar_alpha(s, s, n)?;
        let (wl, wr) = effective::xbar_weights(s, s, n)?;
        let mut worst = (alpha - 1.0)
            .abs()
            .max(relative_deviation(wl, 0.5))
            .max(relative_deviation(wr, 0.5));
        for &(xl, xr) in POSITION_PAIRS {
            let general = match variant {
                Variant::AsStated => effective::mean_small_position(xl, xr, alpha)?,
                Variant::NegativeControl => (xl + alpha * xr) / (1.0 + 2.0 * alpha),
            };
            let equal = effective::mean_small_position_equal(xl, xr)?;
            worst = worst.max(relative_deviation(general, equal));
        }
        tally.record(at, worst);
        Ok(())
    })?;
    Ok(tally.finish())
}

/// `lg-6` with the exponent $1/(n-1)$ off by 0.1, evaluated as printed: the negative control of
/// [`lg6_reduces_to_equal_contacts`].
fn effective_stiffness_wrong(a: f64, b: f64, n: f64) -> f64 {
    let p = 1.0 / (n - 1.0) + 0.1;
    1.0 / ((1.0 / a).powf(p) + (1.0 / b).powf(p)).powf(n - 1.0)
}

/// `lg-6` reduces to $\zeta_k(n) = \mathcal R/2^{n-1}$ (Sec. IV, after `max-force-general`) for
/// equal contacts.
///
/// Points as [`lg2_reduces_to_eq1aa`] (without positions). Tolerance [`ALGEBRAIC_RTOL`]
/// (the measured deviation is 0: the evaluation is bit for bit $\mathcal R/2^{n-1}$).
///
/// Negative control: `lg-6` with the exponent $1/(n-1) + 0.1$.
///
/// # Errors
/// [`IdentityError`] if a formula rejects a test point.
pub fn lg6_reduces_to_equal_contacts(variant: Variant) -> Result<Discrepancy, IdentityError> {
    let mut tally = Tally::new(
        "zeta-equal-contacts",
        &["lg-6", "effective-potential"],
        variant,
        ALGEBRAIC_RTOL,
    );
    over_equal_contacts(&mut tally, |tally, n, s, at| {
        let zeta = match variant {
            Variant::AsStated => effective::effective_stiffness(s, s, n)?,
            Variant::NegativeControl => effective_stiffness_wrong(s, s, n),
        };
        tally.record(at, relative_deviation(zeta, s / 2f64.powf(n - 1.0)));
        Ok(())
    })?;
    Ok(tally.finish())
}

/// `lg-5` with `lg-6` reduces to `effective-potential` for equal contacts.
///
/// Points as [`lg2_reduces_to_eq1aa`], with $(x_k, x_{k+1})$ from [`POSITION_PAIRS`].
/// Tolerance [`ALGEBRAIC_RTOL`].
///
/// Negative control: `lg-5` with the power $z^{n+0.1}$.
///
/// # Errors
/// [`IdentityError`] if a formula rejects a test point.
pub fn lg5_reduces_to_effective_potential(variant: Variant) -> Result<Discrepancy, IdentityError> {
    let mut tally = Tally::new(
        "potential-equal-contacts",
        &["lg-5", "lg-6", "effective-potential"],
        variant,
        ALGEBRAIC_RTOL,
    );
    over_equal_contacts(&mut tally, |tally, n, s, at| {
        let zeta = effective::effective_stiffness(s, s, n)?;
        let mut worst: f64 = 0.0;
        for &(xk, xn) in POSITION_PAIRS {
            let general = match variant {
                Variant::AsStated => effective::effective_potential(zeta, n, xk, xn)?,
                Variant::NegativeControl => zeta / n * (xk - xn).max(0.0).powf(n + 0.1),
            };
            let three = effective::three_grain_effective_potential(s, n, xk, xn)?;
            worst = worst.max(relative_deviation(general, three));
        }
        tally.record(at, worst);
        Ok(())
    })?;
    Ok(tally.finish())
}

/// A random decorated chain L S L ... S L: 2..=20 large granules of radii log-uniform in
/// [0.2, 2], small radii a fraction in [0.01, 0.99] of the smaller neighbour.
fn random_chain(rng: &mut ChaCha8Rng, n: f64) -> Result<Chain, IdentityError> {
    let large = 2 + (uniform(rng, 0.0, 19.0) as usize);
    let big: Vec<f64> = (0..large).map(|_| log_uniform(rng, 0.2, 2.0)).collect();
    let mut radii = vec![big[0]];
    let mut kinds = vec![Kind::Large];
    for pair in big.windows(2) {
        radii.push(uniform(rng, 0.01, 0.99) * pair[0].min(pair[1]));
        kinds.push(Kind::Small);
        radii.push(pair[1]);
        kinds.push(Kind::Large);
    }
    Ok(Chain::custom(radii, Some(kinds), n)?)
}

/// `ma` with the exponent $1/(n-1)$ off by 0.1: the negative control of [`mass_partition`].
fn interior_mass_wrong(m_k: f64, left: SmallGranule, right: SmallGranule, n: f64) -> f64 {
    let p = 1.0 / (n - 1.0) + 0.1;
    m_k + left.mass / (1.0 + (left.left_stiffness / left.right_stiffness).powf(p))
        + right.mass / (1.0 + (right.right_stiffness / right.left_stiffness).powf(p))
}

/// Total effective mass of `chain`: [`EffectiveChain::of`] as stated, or with the wrong `ma`.
fn effective_total(chain: &Chain, variant: Variant) -> Result<f64, IdentityError> {
    let effective = EffectiveChain::of(chain, EffectiveStart::Paper)?;
    if variant == Variant::AsStated {
        return Ok(effective.total_mass());
    }
    let (m, s, n) = (chain.masses(), chain.stiffnesses(), chain.exponent());
    let small = |i: usize| SmallGranule {
        mass: m[i],
        left_stiffness: s[i - 1],
        right_stiffness: s[i],
    };
    let count = effective.len();
    let mut total = effective.masses()[0] + effective.masses()[count - 1];
    for k in 1..count - 1 {
        total += interior_mass_wrong(m[2 * k], small(2 * k - 1), small(2 * k + 1), n);
    }
    Ok(total)
}

/// `ma` + `mb` + `mc` over a whole chain sum to the decorated chain's total mass (each small
/// granule's mass is split between its two neighbours with weights summing to 1).
///
/// Chains: decorated with N in {2, 3, 5, 50} large granules, every fixed `r` and `n`; tapered
/// (N = 50) with r in {0.1, 0.3, 0.4} and S in {0.002, 0.006, 0.01, 0.019}, every fixed `n`;
/// random alternating chains (`random_chain`) at random `n`. Tolerance [`CONSERVATION_RTOL`].
///
/// Negative control: `ma` with the exponent $1/(n-1) + 0.1$ (`mb` and `mc` unchanged). It is
/// invisible where all contacts are equal (simple decorated chains) and seen on tapered and
/// random chains.
///
/// # Errors
/// [`IdentityError`] if a chain or formula rejects a test point.
pub fn mass_partition(variant: Variant) -> Result<Discrepancy, IdentityError> {
    let mut tally = Tally::new(
        "mass-5grain",
        &["ma", "mb", "mc"],
        variant,
        CONSERVATION_RTOL,
    );
    let chain_point = |tally: &mut Tally, chain: &Chain, at: &[(&'static str, f64)]| {
        let total: f64 = chain.masses().iter().sum();
        tally.record(
            at,
            relative_deviation(effective_total(chain, variant)?, total),
        );
        Ok::<(), IdentityError>(())
    };
    for &n in EXPONENTS {
        for &r in SMALL_RADII {
            for large in [2, 3, 5, 50] {
                let chain = Chain::decorated(large, r, n)?;
                let at = [("n", n), ("r", r), ("large", large as f64)];
                chain_point(&mut tally, &chain, &at)?;
            }
        }
        for r in [0.1, 0.3, 0.4] {
            for taper in [0.002, 0.006, 0.01, 0.019] {
                let chain = Chain::tapered_decorated(50, r, taper, n)?;
                chain_point(&mut tally, &chain, &[("n", n), ("r", r), ("taper", taper)])?;
            }
        }
    }
    tally.random_phase();
    let mut rng = generator();
    for i in 0..RANDOM_POINTS {
        let n = random_exponent(&mut rng);
        let chain = random_chain(&mut rng, n)?;
        let at = [("n", n), ("random_chain", i as f64)];
        chain_point(&mut tally, &chain, &at)?;
    }
    Ok(tally.finish())
}

/// Overlaps $(x_{k-1} - \bar x, \bar x - x_{k+1})$ for [`b_vs_derivative`].
pub const OVERLAPS: &[(f64, f64)] = &[
    (1e-3, 1e-3),
    (1e-3, 0.5),
    (0.1, 0.1),
    (0.5, 2.0),
    (2.0, 0.3),
];

/// `b` with the exponent $n-2$ off by 0.1: the negative control of [`b_vs_derivative`].
fn restoring_stiffness_wrong(rl: f64, rr: f64, n: f64, left: f64, right: f64) -> f64 {
    (n - 1.0) * (rl * left.powf(n - 1.9) + rr * right.powf(n - 1.9))
}

/// `b`: $m\omega^2$ equals minus the derivative of the net force on the small granule (`a`) with
/// respect to its mean position, the derivative taken by automatic differentiation
/// (`num-dual`, dual numbers through [`effective::small_granule_net_force`]).
///
/// Points: [`EXPONENTS`] x small radii [`SMALL_RADII`] x overlaps of [`OVERLAPS`], the left contact
/// with a large granule of radius 1 and the right with one of radius 0.8 (unequal contacts), and
/// random. Tolerance [`DERIVATIVE_RTOL`].
///
/// Negative control: `b` with the exponent $n - 1.9$ for $n - 2$.
///
/// # Errors
/// [`IdentityError`] if a formula rejects a test point.
pub fn b_vs_derivative(variant: Variant) -> Result<Discrepancy, IdentityError> {
    let mut tally = Tally::new(
        "linearized-frequency",
        &["b", "a"],
        variant,
        DERIVATIVE_RTOL,
    );
    let point = |tally: &mut Tally, n: f64, r: f64, left: f64, right: f64| {
        let (rl, rr) = (contact_stiffness(1.0, r), contact_stiffness(0.8, r));
        let force = |xbar| {
            effective::small_granule_net_force(rl, rr, n, left.into(), xbar, (-right).into())
        };
        let (_, derivative) = first_derivative(force, 0.0)?;
        let b = match variant {
            Variant::AsStated => {
                effective::small_granule_restoring_stiffness(rl, rr, n, left, 0.0, -right)?
            }
            Variant::NegativeControl => restoring_stiffness_wrong(rl, rr, n, left, right),
        };
        let at = [
            ("n", n),
            ("r", r),
            ("left_overlap", left),
            ("right_overlap", right),
        ];
        tally.record(&at, relative_deviation(b, -derivative));
        Ok::<(), IdentityError>(())
    };
    for &n in EXPONENTS {
        for &r in SMALL_RADII {
            for &(left, right) in OVERLAPS {
                point(&mut tally, n, r, left, right)?;
            }
        }
    }
    tally.random_phase();
    let mut rng = generator();
    for _ in 0..RANDOM_POINTS {
        let n = random_exponent(&mut rng);
        let r = random_small_radius(&mut rng);
        let left = log_uniform(&mut rng, 1e-3, 3.0);
        let right = log_uniform(&mut rng, 1e-3, 3.0);
        point(&mut tally, n, r, left, right)?;
    }
    Ok(tally.finish())
}

/// The effective chain of the three-grain chain is two granules of mass `massren` $1 + m/2$
/// with stiffness $\mathcal R/2^{n-1}$ (`effective-potential`): the general `mb`, `mc` and `lg-6`
/// of [`EffectiveChain::of`] against the three-grain formulas.
///
/// Points: [`EXPONENTS`] x [`SMALL_RADII`] and random `(n, r)`; the worst of the two masses and
/// the stiffness is recorded. Tolerance [`ALGEBRAIC_RTOL`] (measured: 0, bit for bit).
///
/// Negative control: `massren` with $m$ for $m/2$.
///
/// # Errors
/// [`IdentityError`] if a chain or formula rejects a test point.
pub fn three_grain_effective_chain(variant: Variant) -> Result<Discrepancy, IdentityError> {
    let mut tally = Tally::new(
        "mass-3grain",
        &["massren", "eq-5", "effective-potential", "mb", "mc", "lg-6"],
        variant,
        ALGEBRAIC_RTOL,
    );
    let point = |tally: &mut Tally, n: f64, r: f64| {
        let chain = EffectiveChain::of(&Chain::three_grain(r, n)?, EffectiveStart::Paper)?;
        let m = r * r * r;
        let mu = match variant {
            Variant::AsStated => effective::three_grain_mass(m)?,
            Variant::NegativeControl => 1.0 + m,
        };
        let stiffness = effective::three_grain_stiffness(r)?;
        let zeta = stiffness / 2f64.powf(n - 1.0);
        let worst = relative_deviation(chain.masses()[0], mu)
            .max(relative_deviation(chain.masses()[1], mu))
            .max(relative_deviation(chain.stiffnesses()[0], zeta));
        tally.record(&[("n", n), ("r", r)], worst);
        Ok::<(), IdentityError>(())
    };
    for &n in EXPONENTS {
        for &r in SMALL_RADII {
            point(&mut tally, n, r)?;
        }
    }
    tally.random_phase();
    let mut rng = generator();
    for _ in 0..RANDOM_POINTS {
        let n = random_exponent(&mut rng);
        let r = random_small_radius(&mut rng);
        point(&mut tally, n, r)?;
    }
    Ok(tally.finish())
}

/// `interiorrenmass` as printed ($1 + m$) against `ma` specialized to the simple decorated chain
/// (large mass 1, four equal contacts), and against the interior masses of
/// [`EffectiveChain::of`] for a simple decorated chain of 5 large granules.
///
/// Points: [`EXPONENTS`] x [`SMALL_RADII`] and random `(n, r)`. Tolerance [`ALGEBRAIC_RTOL`].
///
/// Negative control: the printed form with $m/2$ for $m$ (the edge mass `massren`).
///
/// # Errors
/// [`IdentityError`] if a chain or formula rejects a test point.
pub fn interiorrenmass_printed_vs_specialized(
    variant: Variant,
) -> Result<Discrepancy, IdentityError> {
    let mut tally = Tally::new(
        "interiorrenmass",
        &["interiorrenmass", "ma"],
        variant,
        ALGEBRAIC_RTOL,
    );
    let point = |tally: &mut Tally, n: f64, r: f64| {
        let m = r * r * r;
        let printed = match variant {
            Variant::AsStated => effective::interior_mass_simple_printed(m)?,
            Variant::NegativeControl => 1.0 + m / 2.0,
        };
        let stiffness = effective::three_grain_stiffness(r)?;
        let specialized = effective::interior_mass_simple(m, stiffness, n)?;
        let chain = EffectiveChain::of(&Chain::decorated(5, r, n)?, EffectiveStart::Paper)?;
        let worst = relative_deviation(printed, specialized)
            .max(relative_deviation(printed, chain.masses()[2]));
        tally.record(&[("n", n), ("r", r)], worst);
        Ok::<(), IdentityError>(())
    };
    for &n in EXPONENTS {
        for &r in SMALL_RADII {
            point(&mut tally, n, r)?;
        }
    }
    tally.random_phase();
    let mut rng = generator();
    for _ in 0..RANDOM_POINTS {
        let n = random_exponent(&mut rng);
        let r = random_small_radius(&mut rng);
        point(&mut tally, n, r)?;
    }
    Ok(tally.finish())
}
