//! Checks of the printed special cases of Sec. V A that disagree with the general formulas:
//! `TK` and the interior equation of motion. They measure and decompose the disagreement.

use super::{
    generator, random_exponent, random_small_radius, relative_deviation, uniform, Discrepancy,
    IdentityError, Point, Tally, Variant, ALGEBRAIC_RTOL, CONSERVATION_RTOL, EXPONENTS,
    RANDOM_POINTS, SMALL_RADII,
};
use crate::bca;
use crate::chain::Chain;
use crate::effective::{self, EffectiveChain, EffectiveStart};
use serde::Serialize;

/// One row of the `TK` comparison at a given `(n, r)`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TkRow {
    /// Exponent.
    pub n: f64,
    /// Small radius.
    pub r: f64,
    /// $\mathcal R$ of `radiusren`.
    pub stiffness: f64,
    /// Interior mass: `interiorrenmass` as printed (equal to `ma` to rounding).
    pub mu: f64,
    /// $v_k$ of `binary-1` on an interior granule of the simple decorated chain.
    pub velocity: f64,
    /// `TK` as printed.
    pub printed: f64,
    /// `compress-time` with $\mathcal M = \mu/2$, $\zeta = \mathcal R/2^{n-1}$, $\dot z(0) = v_k$.
    pub specialized: f64,
    /// printed / specialized with $\dot z(0) = 1$: the effect of $\mathcal R^{n-1}$ for
    /// $\mathcal R$ (expected $\mathcal R^{(2-n)/n}$).
    pub r_exponent_factor: f64,
    /// specialized with $\dot z(0) = 1$ / specialized: the $v_k$ factor the printed form leaves
    /// out (expected $v_k^{(n-2)/n}$).
    pub velocity_factor: f64,
    /// printed / specialized (the product of the two factors).
    pub ratio: f64,
}

/// `TK` as printed against `compress-time` specialized.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TkCheck {
    /// Printed against specialized, as they stand: expected not to pass (an erratum).
    pub as_printed: Discrepancy,
    /// Printed against specialized times $\mathcal R^{(2-n)/n} v_k^{(n-2)/n}$: passes if the two
    /// factors explain the whole disagreement.
    pub explained: Discrepancy,
    /// Specialized against the interior $T_k$ of [`bca::predict`] on the same chain.
    pub prediction_consistent: Discrepancy,
    /// The comparison at n = 5/2 and r = 0.1, 0.2, 0.3, 0.4 (the radii of Fig. 8, figure6).
    pub rows: Vec<TkRow>,
}

/// Large granules of the simple decorated chain used for `v_k` (the interior granule is the
/// third, whose collision partner is also interior).
pub const TK_CHAIN_LARGE: usize = 5;

fn tk_row(n: f64, r: f64) -> Result<TkRow, IdentityError> {
    let m = r * r * r;
    let stiffness = effective::three_grain_stiffness(r)?;
    let mu = effective::interior_mass_simple_printed(m)?;
    let chain = EffectiveChain::of(
        &Chain::decorated(TK_CHAIN_LARGE, r, n)?,
        EffectiveStart::Paper,
    )?;
    let velocity = bca::bca_velocities(chain.masses())?[2];
    let mu_specialized = chain.masses()[2];
    let printed = bca::residence_time_simple_printed(mu, stiffness, n)?;
    let specialized = bca::residence_time_simple(mu_specialized, stiffness, n, velocity)?;
    let unit = bca::residence_time_simple(mu_specialized, stiffness, n, 1.0)?;
    Ok(TkRow {
        n,
        r,
        stiffness,
        mu,
        velocity,
        printed,
        specialized,
        r_exponent_factor: printed / unit,
        velocity_factor: unit / specialized,
        ratio: printed / specialized,
    })
}

/// `TK` as printed against `compress-time` specialized (`M = mu/2`,
/// `zeta = R/2^(n-1)`, `zdot(0) = v_k` of `binary-1` on the interior granule of a simple
/// decorated chain), at [`EXPONENTS`] x [`SMALL_RADII`] and random `(n, r)`.
///
/// The printed form differs in two ways, reported separately per row: $\mathcal R^{n-1}$ where
/// the general formula gives $\mathcal R$ (a factor $\mathcal R^{(2-n)/n}$) and the missing
/// $v_k^{2/n-1}$ (a factor $v_k^{(n-2)/n}$). Both are 1 at n = 2. `explained` checks that the
/// two factors account for the whole difference, to [`ALGEBRAIC_RTOL`].
///
/// Negative control (of `explained`): the $\mathcal R$ factor with its exponent off by 0.1.
///
/// # Errors
/// [`IdentityError`] if a chain or formula rejects a test point.
pub fn tk_printed_vs_specialized(variant: Variant) -> Result<TkCheck, IdentityError> {
    let labels = &["TK", "compress-time", "binary-1", "interiorrenmass"];
    let mut tallies = [
        Tally::new("tk-printed", labels, variant, ALGEBRAIC_RTOL),
        Tally::new("tk-explained", labels, variant, ALGEBRAIC_RTOL),
        Tally::new("tk-prediction", labels, variant, ALGEBRAIC_RTOL),
    ];
    let extra = match variant {
        Variant::AsStated => 0.0,
        Variant::NegativeControl => 0.1,
    };
    let point = |tallies: &mut [Tally; 3], n: f64, r: f64| {
        let row = tk_row(n, r)?;
        let at = [("n", n), ("r", r)];
        tallies[0].record(&at, relative_deviation(row.printed, row.specialized));
        let factors = row.stiffness.powf((2.0 - n) / n + extra) * row.velocity.powf((n - 2.0) / n);
        tallies[1].record(
            &at,
            relative_deviation(row.printed, row.specialized * factors),
        );
        let chain = EffectiveChain::of(
            &Chain::decorated(TK_CHAIN_LARGE, r, n)?,
            EffectiveStart::Paper,
        )?;
        let predicted = bca::predict(&chain)?.residence_times[2];
        tallies[2].record(&at, relative_deviation(row.specialized, predicted));
        Ok::<(), IdentityError>(())
    };
    for &n in EXPONENTS {
        for &r in SMALL_RADII {
            point(&mut tallies, n, r)?;
        }
    }
    for t in tallies.iter_mut() {
        t.random_phase();
    }
    let mut rng = generator();
    for _ in 0..RANDOM_POINTS {
        let n = random_exponent(&mut rng);
        let r = random_small_radius(&mut rng);
        point(&mut tallies, n, r)?;
    }
    let rows = [0.1, 0.2, 0.3, 0.4]
        .iter()
        .map(|&r| tk_row(2.5, r))
        .collect::<Result<Vec<_>, _>>()?;
    let [as_printed, explained, prediction_consistent] = tallies.map(Tally::finish);
    Ok(TkCheck {
        as_printed,
        explained,
        prediction_consistent,
        rows,
    })
}

/// The printed interior equation of Sec. V A against the one that follows from `eq-5`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct InteriorEomCheck {
    /// Net internal force $|\sum_k \mu_k\ddot x_k| / \sum_k|\mu_k\ddot x_k|$ (the rate of change
    /// of the total momentum) with the derived interior equation: must pass.
    pub derived_momentum: Discrepancy,
    /// The same with the printed interior equation: expected to fail.
    pub printed_momentum: Discrepancy,
    /// Newton's third law on isolated pairs (one contact closed, all others exactly touching):
    /// $|F_j + F_{j+1}| / (|F_j| + |F_{j+1}|)$ with the derived equation: must pass.
    pub derived_third_law: Discrepancy,
    /// The same with the printed equation: expected to fail wherever the pair is interior.
    pub printed_third_law: Discrepancy,
}

/// Granules of the effective chain whose states are sampled (two edge granules, four interior).
pub const EOM_GRANULES: usize = 6;

/// Fixed compression patterns $z_k = x_k - x_{k+1}$ (negative: open contact).
pub const COMPRESSION_PATTERNS: &[[f64; EOM_GRANULES - 1]] = &[
    [0.1, 0.1, 0.1, 0.1, 0.1],
    [1.0, 0.5, 0.2, 0.05, 0.01],
    [0.01, 0.05, 0.2, 0.5, 1.0],
    [0.3, -0.2, 0.5, 0.1, -0.4],
    [-0.1, 0.8, -0.3, 0.0, 0.6],
    [0.0, 0.0, 0.7, 0.0, 0.0],
];

/// Which interior right-hand side to use.
#[derive(Clone, Copy)]
enum Interior {
    Printed,
    Derived,
    /// Derived with the force from the left contact doubled (the negative control).
    DerivedWrong,
}

/// Forces $\mu_k\ddot x_k$ on the effective chain of the simple decorated chain
/// (edges from `eq-5` with their masses `mb`, `mc`; interior from `interior`).
fn forces(
    stiffness: f64,
    masses: &[f64],
    n: f64,
    x: &[f64],
    interior: Interior,
) -> Result<Vec<f64>, IdentityError> {
    let last = x.len() - 1;
    let mut f = Vec::with_capacity(x.len());
    let (a_first, _) =
        effective::three_grain_effective_accelerations(stiffness, masses[0], n, x[0], x[1])?;
    f.push(masses[0] * a_first);
    for k in 1..last {
        let mu = masses[k];
        let a = match interior {
            Interior::Printed => effective::interior_acceleration_printed(
                stiffness,
                mu,
                n,
                x[k - 1],
                x[k],
                x[k + 1],
            )?,
            Interior::Derived => {
                effective::interior_acceleration(stiffness, mu, n, x[k - 1], x[k], x[k + 1])?
            }
            Interior::DerivedWrong => {
                let (_, from_left) = effective::three_grain_effective_accelerations(
                    stiffness,
                    mu,
                    n,
                    x[k - 1],
                    x[k],
                )?;
                effective::interior_acceleration(stiffness, mu, n, x[k - 1], x[k], x[k + 1])?
                    + from_left
            }
        };
        f.push(mu * a);
    }
    let (_, a_last) = effective::three_grain_effective_accelerations(
        stiffness,
        masses[last],
        n,
        x[last - 1],
        x[last],
    )?;
    f.push(masses[last] * a_last);
    Ok(f)
}

/// $|\sum F| / \sum |F|$ (0 when no force acts).
fn net_fraction(f: &[f64]) -> f64 {
    let total: f64 = f.iter().map(|v| v.abs()).sum();
    if total == 0.0 {
        0.0
    } else {
        f.iter().sum::<f64>().abs() / total
    }
}

/// Positions from compressions, $x_N = 0$.
fn positions(z: &[f64]) -> Vec<f64> {
    let mut x = vec![0.0; z.len() + 1];
    for k in (0..z.len()).rev() {
        x[k] = x[k + 1] + z[k];
    }
    x
}

/// The printed interior equation of motion of Sec. V A against the one that follows from
/// `eq-5`, on the effective chain of a simple decorated chain of [`EOM_GRANULES`] large
/// granules (edge masses `mb`/`mc`, interior `ma`, stiffness $\mathcal R/2^{n-1}$).
///
/// States: for every fixed `(n, r)` in [`EXPONENTS`] x [`SMALL_RADII`], the compression
/// patterns [`COMPRESSION_PATTERNS`], then random states (compressions uniform in [-0.5, 1]) at
/// random `(n, r)`. Third law: for every pair `j` and compression in {1e-3, 0.1, 1}, the state
/// with that one contact closed and all others exactly touching. Tolerance
/// [`CONSERVATION_RTOL`].
///
/// Negative control (of the derived equation): the force from the left contact doubled.
///
/// # Errors
/// [`IdentityError`] if a chain or formula rejects a test point.
pub fn interior_eom(variant: Variant) -> Result<InteriorEomCheck, IdentityError> {
    let labels = &["interior-eom", "eq-5", "interiorrenmass"];
    let derived_kind = match variant {
        Variant::AsStated => Interior::Derived,
        Variant::NegativeControl => Interior::DerivedWrong,
    };
    let mut tallies = [
        Tally::new(
            "interior-eom-derived-momentum",
            labels,
            variant,
            CONSERVATION_RTOL,
        ),
        Tally::new(
            "interior-eom-printed-momentum",
            labels,
            variant,
            CONSERVATION_RTOL,
        ),
        Tally::new(
            "interior-eom-derived-third-law",
            labels,
            variant,
            CONSERVATION_RTOL,
        ),
        Tally::new(
            "interior-eom-printed-third-law",
            labels,
            variant,
            CONSERVATION_RTOL,
        ),
    ];
    let setup = |n: f64, r: f64| -> Result<(f64, Vec<f64>), IdentityError> {
        let chain = EffectiveChain::of(
            &Chain::decorated(EOM_GRANULES, r, n)?,
            EffectiveStart::Paper,
        )?;
        Ok((
            effective::three_grain_stiffness(r)?,
            chain.masses().to_vec(),
        ))
    };
    let state = |tallies: &mut [Tally; 4], n: f64, r: f64, z: &[f64], at: &Point| {
        let (stiffness, masses) = setup(n, r)?;
        let x = positions(z);
        let derived = forces(stiffness, &masses, n, &x, derived_kind)?;
        let printed = forces(stiffness, &masses, n, &x, Interior::Printed)?;
        tallies[0].record(at, net_fraction(&derived));
        tallies[1].record(at, net_fraction(&printed));
        Ok::<(), IdentityError>(())
    };
    for &n in EXPONENTS {
        for &r in SMALL_RADII {
            for (i, z) in COMPRESSION_PATTERNS.iter().enumerate() {
                state(
                    &mut tallies,
                    n,
                    r,
                    z,
                    &vec![("n", n), ("r", r), ("pattern", i as f64)],
                )?;
            }
            for j in 0..EOM_GRANULES - 1 {
                for c in [1e-3, 0.1, 1.0] {
                    let (stiffness, masses) = setup(n, r)?;
                    let mut z = [0.0; EOM_GRANULES - 1];
                    z[j] = c;
                    let x = positions(&z);
                    let at = [("n", n), ("r", r), ("pair", j as f64 + 1.0), ("z", c)];
                    let derived = forces(stiffness, &masses, n, &x, derived_kind)?;
                    let printed = forces(stiffness, &masses, n, &x, Interior::Printed)?;
                    tallies[2].record(&at, net_fraction(&derived[j..j + 2]));
                    tallies[3].record(&at, net_fraction(&printed[j..j + 2]));
                }
            }
        }
    }
    for t in tallies.iter_mut() {
        t.random_phase();
    }
    let mut rng = generator();
    for i in 0..RANDOM_POINTS {
        let n = random_exponent(&mut rng);
        let r = random_small_radius(&mut rng);
        let z: Vec<f64> = (0..EOM_GRANULES - 1)
            .map(|_| uniform(&mut rng, -0.5, 1.0))
            .collect();
        state(
            &mut tallies,
            n,
            r,
            &z,
            &vec![("n", n), ("r", r), ("random_state", i as f64)],
        )?;
    }
    let [derived_momentum, printed_momentum, derived_third_law, printed_third_law] =
        tallies.map(Tally::finish);
    Ok(InteriorEomCheck {
        derived_momentum,
        printed_momentum,
        derived_third_law,
        printed_third_law,
    })
}
