//! Unit tests of every formula of `effective`, `bca` and `quadrature` at hand-computed points
//! (the hand computation is written beside each assertion), their domains, the `LABELS` table,
//! and the identity checks with their negative controls.

use approx::assert_relative_eq;
use decochain::bca::{self, BcaError};
use decochain::chain::{Chain, Kind};
use decochain::effective::{self, EffectiveChain, EffectiveError, EffectiveStart, SmallGranule};
use decochain::identities::{self, Variant, LABELS, SPECIAL_CASES};
use decochain::quadrature::{self, QuadratureError};
use std::f64::consts::PI;

/// Hand computations are exact up to a few roundings.
const HAND: f64 = 1e-14;

// ---------------------------------------------------------------- Sec. III A (three grains)

#[test]
fn radiusren_at_hand_points() {
    // r = 1: sqrt(2 * 1 / 2) = 1. r = 1/2: sqrt(1 / 1.5) = sqrt(2/3).
    assert_eq!(effective::three_grain_stiffness(1.0).unwrap(), 1.0);
    assert_relative_eq!(
        effective::three_grain_stiffness(0.5).unwrap(),
        (2.0f64 / 3.0).sqrt(),
        max_relative = HAND
    );
}

#[test]
fn displacement_1_at_hand_point() {
    // 1 + 0.5 sin(pi/2 * 1 + 0) = 1.5.
    let x = effective::oscillating_position(1.0, 0.5, PI / 2.0, 0.0, 1.0).unwrap();
    assert_relative_eq!(x, 1.5, max_relative = HAND);
}

#[test]
fn a_net_force_at_hand_points() {
    // R = 2 both sides, n = 3: 2 * 1^2 - 2 * 0.5^2 = 1.5.
    let f = effective::small_granule_net_force(2.0, 2.0, 3.0, 1.0, 0.0, -0.5).unwrap();
    assert_relative_eq!(f, 1.5, max_relative = HAND);
    // Right contact open (x-bar - x_right = -0.5 < 0): only 2 * 1^2 = 2 remains.
    let f = effective::small_granule_net_force(2.0, 2.0, 3.0, 1.0, 0.0, 0.5).unwrap();
    assert_relative_eq!(f, 2.0, max_relative = HAND);
}

#[test]
fn b_restoring_stiffness_at_hand_point() {
    // n = 3: (n - 1) [2 * 1^1 + 2 * 0.5^1] = 2 * 3 = 6.
    let k = effective::small_granule_restoring_stiffness(2.0, 2.0, 3.0, 1.0, 0.0, -0.5).unwrap();
    assert_relative_eq!(k, 6.0, max_relative = HAND);
}

#[test]
fn eq_3_frequency_at_hand_points() {
    // n = 2: f = sqrt(2 * 1 / 0.5) / (2 pi) * R^{1/2} * F^0 = 2 / (2 pi) = 1/pi for R = 1.
    let f = effective::small_granule_frequency(0.5, 1.0, 2.0, 7.0).unwrap();
    assert_relative_eq!(f, 1.0 / PI, max_relative = HAND);
    // n = 3, m = 1, R = 4, F = 4: sqrt(4) * 4^{1/4} * 4^{1/4} = 2 * 2 = 4, f = 4 / (2 pi).
    let f = effective::small_granule_frequency(1.0, 4.0, 3.0, 4.0).unwrap();
    assert_relative_eq!(f, 2.0 / PI, max_relative = HAND);
}

#[test]
fn eq_1aa_and_eq_1aaaa_at_hand_points() {
    // (1 + 3) / 2 = 2.
    assert_eq!(effective::mean_small_position_equal(1.0, 3.0).unwrap(), 2.0);
    // 0.5 * 2 + (-1) + 0 = 0.
    assert_eq!(
        effective::three_grain_net_force(0.5, -1.0, 2.0, 0.0).unwrap(),
        0.0
    );
}

#[test]
fn massren_at_hand_point() {
    // 1 + 0.2 / 2 = 1.1.
    assert_relative_eq!(
        effective::three_grain_mass(0.2).unwrap(),
        1.1,
        max_relative = HAND
    );
}

#[test]
fn eq_5_and_effective_potential_at_hand_points() {
    // R = 2, n = 3: R / 2^{n-1} = 0.5; force 0.5 * 1^2 = 0.5; accelerations -+0.5 / 1.5.
    let (l, r) = effective::three_grain_effective_accelerations(2.0, 1.5, 3.0, 1.0, 0.0).unwrap();
    assert_relative_eq!(l, -1.0 / 3.0, max_relative = HAND);
    assert_relative_eq!(r, 1.0 / 3.0, max_relative = HAND);
    // V = R / (n 2^{n-1}) z^n = 2 / 12 * 8 = 4/3.
    let v = effective::three_grain_effective_potential(2.0, 3.0, 2.0, 0.0).unwrap();
    assert_relative_eq!(v, 4.0 / 3.0, max_relative = HAND);
    // Open contact: no potential.
    assert_eq!(
        effective::three_grain_effective_potential(2.0, 3.0, 0.0, 1.0).unwrap(),
        0.0
    );
}

// ------------------------------------------------------------- Sec. III B (five grains)

#[test]
fn lg_3_and_lg_2_at_hand_points() {
    // alpha = (4 / 1)^{1/(3-1)} = 2; x-bar = (3 + 2 * 0) / 3 = 1.
    let alpha = effective::xbar_alpha(1.0, 4.0, 3.0).unwrap();
    assert_relative_eq!(alpha, 2.0, max_relative = HAND);
    assert_relative_eq!(
        effective::mean_small_position(3.0, 0.0, alpha).unwrap(),
        1.0,
        max_relative = HAND
    );
    // Weights (1/(1+2), 2/(1+2)).
    let (wl, wr) = effective::xbar_weights(1.0, 4.0, 3.0).unwrap();
    assert_relative_eq!(wl, 1.0 / 3.0, max_relative = HAND);
    assert_relative_eq!(wr, 2.0 / 3.0, max_relative = HAND);
}

#[test]
fn ma_mb_mc_at_hand_points() {
    // n = 3, p = 1/2. Left small: 0.3 / (1 + (1/4)^{1/2}) = 0.3 / 1.5 = 0.2.
    // Right small: 0.6 / (1 + (r_{k+1}/r_k)^{1/2}) = 0.6 / (1 + (1/4)^{1/2}) = 0.4.
    let left = SmallGranule {
        mass: 0.3,
        left_stiffness: 1.0,
        right_stiffness: 4.0,
    };
    let right = SmallGranule {
        mass: 0.6,
        left_stiffness: 4.0,
        right_stiffness: 1.0,
    };
    assert_relative_eq!(
        effective::interior_mass(1.0, left, right, 3.0).unwrap(),
        1.6,
        max_relative = HAND
    );
    // mb: 1 + 0.3 / (1 + (r_{k-1}/r_{k-2})^{1/2}) = 1 + 0.3 / (1 + 2) = 1.1.
    assert_relative_eq!(
        effective::first_mass(1.0, left, 3.0).unwrap(),
        1.1,
        max_relative = HAND
    );
    // mc: 1 + 0.3 / (1 + (r_k/r_{k+1})^{1/2}) with r_k = 4, r_{k+1} = 1: 1 + 0.3 / 3 = 1.1.
    let last_small = SmallGranule {
        mass: 0.3,
        left_stiffness: 4.0,
        right_stiffness: 1.0,
    };
    assert_relative_eq!(
        effective::last_mass(1.0, last_small, 3.0).unwrap(),
        1.1,
        max_relative = HAND
    );
}

#[test]
fn lg_6_and_lg_5_at_hand_points() {
    // zeta = 1 / [1^{1/2} + (1/4)^{1/2}]^2 = 1 / 1.5^2 = 4/9, in either order.
    assert_relative_eq!(
        effective::effective_stiffness(1.0, 4.0, 3.0).unwrap(),
        4.0 / 9.0,
        max_relative = HAND
    );
    assert_relative_eq!(
        effective::effective_stiffness(4.0, 1.0, 3.0).unwrap(),
        4.0 / 9.0,
        max_relative = HAND
    );
    // Equal contacts: R / 2^{n-1}, bit for bit.
    let r = effective::three_grain_stiffness(0.3).unwrap();
    assert_eq!(
        effective::effective_stiffness(r, r, 2.5).unwrap(),
        r / 2f64.powf(1.5)
    );
    // n near 1 with very unequal contacts does not overflow: zeta -> the smaller stiffness.
    let z = effective::effective_stiffness(0.1, 1.0, 1.001).unwrap();
    assert_relative_eq!(z, 0.1, max_relative = 1e-10);
    // V = zeta / n z^n = 3 / 3 * 2^3 = 8.
    assert_relative_eq!(
        effective::effective_potential(3.0, 3.0, 2.0, 0.0).unwrap(),
        8.0,
        max_relative = HAND
    );
}

#[test]
fn interiorrenmass_printed_and_specialized() {
    // 1 + 0.027 = 1.027; ma with four equal contacts: 1 + 0.027/2 + 0.027/2.
    assert_relative_eq!(
        effective::interior_mass_simple_printed(0.027).unwrap(),
        1.027,
        max_relative = HAND
    );
    let r = effective::three_grain_stiffness(0.3).unwrap();
    assert_relative_eq!(
        effective::interior_mass_simple(0.027, r, 2.5).unwrap(),
        1.027,
        max_relative = HAND
    );
}

#[test]
fn interior_equation_printed_and_derived() {
    // R = 2, mu = 1, n = 3: coefficient R / (2^{n-1} mu) = 0.5.
    // x = (1, 0, -1): printed 0.5 (1^2 - 0) = 0.5 ignores x_{k+1}; derived 0.5 (1 - 1) = 0.
    let p = effective::interior_acceleration_printed(2.0, 1.0, 3.0, 1.0, 0.0, -1.0).unwrap();
    let d = effective::interior_acceleration(2.0, 1.0, 3.0, 1.0, 0.0, -1.0).unwrap();
    assert_relative_eq!(p, 0.5, max_relative = HAND);
    assert_eq!(d, 0.0);
    // x = (0, 1, 1): the gap behind k is open. Printed: 0.5 (0 - 1^2) = -0.5, a pull across
    // the open gap; derived: no closed contact, 0.
    let p = effective::interior_acceleration_printed(2.0, 1.0, 3.0, 0.0, 1.0, 1.0).unwrap();
    let d = effective::interior_acceleration(2.0, 1.0, 3.0, 0.0, 1.0, 1.0).unwrap();
    assert_relative_eq!(p, -0.5, max_relative = HAND);
    assert_eq!(d, 0.0);
}

// ----------------------------------------------------------------------- Sec. IV (BCA)

#[test]
fn binary_1_at_hand_point() {
    // masses 1, 3, 3, 1: v2 = 2/(1+3) = 0.5; v3 = 0.5 * 2/2 = 0.5; v4 = 0.5 * 2/(1 + 1/3) = 0.75.
    let v = bca::bca_velocities(&[1.0, 3.0, 3.0, 1.0]).unwrap();
    assert_eq!(v.len(), 4);
    for (got, want) in v.iter().zip([1.0, 0.5, 0.5, 0.75]) {
        assert_relative_eq!(*got, want, max_relative = HAND);
    }
}

#[test]
fn variable_eom_11_eq_z1_reducedmass_at_hand_points() {
    // z = 3 - 1 = 2.
    assert_eq!(bca::compression(3.0, 1.0).unwrap(), 2.0);
    // zeta = 2, mu = (1, 4), n = 3, z = 1: force 2; accelerations (-2, 2/4).
    let (a, b) = bca::pair_accelerations(2.0, 1.0, 4.0, 3.0, 1.0, 0.0).unwrap();
    assert_relative_eq!(a, -2.0, max_relative = HAND);
    assert_relative_eq!(b, 0.5, max_relative = HAND);
    // M = 1 * 4 / 5 = 0.8; z'' = -2 / 0.8 = -2.5 = a - b.
    let m = bca::reduced_mass(1.0, 4.0).unwrap();
    assert_relative_eq!(m, 0.8, max_relative = HAND);
    assert_relative_eq!(
        bca::compression_acceleration(2.0, m, 3.0, 1.0).unwrap(),
        -2.5,
        max_relative = HAND
    );
}

#[test]
fn max1_max_and_z_max_at_hand_points() {
    // 0.5 * 1 + 2 / (3 * 0.8) * 1 = 0.5 + 5/6 = 4/3.
    assert_relative_eq!(
        bca::compression_energy(2.0, 0.8, 3.0, 1.0, 1.0).unwrap(),
        4.0 / 3.0,
        max_relative = HAND
    );
    // zeta = 2, M = 1, n = 2, zdot0 = 2: zdot(1) = sqrt(4 - 2*2/2 * 1) = sqrt(2);
    // z_max = (2 * 1 / 4 * 4)^{1/2} = sqrt(2).
    assert_relative_eq!(
        bca::compression_rate(2.0, 1.0, 2.0, 2.0, 1.0).unwrap(),
        2f64.sqrt(),
        max_relative = HAND
    );
    assert_relative_eq!(
        bca::max_compression(2.0, 1.0, 2.0, 2.0).unwrap(),
        2f64.sqrt(),
        max_relative = HAND
    );
    assert!(matches!(
        bca::compression_rate(2.0, 1.0, 2.0, 2.0, 1.5),
        Err(BcaError::CompressionOutOfRange { .. })
    ));
}

#[test]
fn compress_time_and_tk_eq_harmonic_case() {
    // n = 2: T = sqrt(pi) (2M/(2 zeta))^{1/2} zdot0^0 Gamma(3/2)/Gamma(1) = (pi/2) sqrt(M/zeta),
    // a quarter period of omega = sqrt(zeta/M). M = 1, zeta = 4: pi/4, for any zdot0.
    for v in [0.01, 1.0, 7.0] {
        assert_relative_eq!(
            bca::residence_time(4.0, 1.0, 2.0, v).unwrap(),
            PI / 4.0,
            max_relative = HAND
        );
        let q = quadrature::residence_time_quadrature(4.0, 1.0, 2.0, v).unwrap();
        assert_relative_eq!(q.value, PI / 4.0, max_relative = HAND);
        assert!(q.error_estimate < 1e-13 * q.value);
    }
}

#[test]
fn compress_time_n_to_1_limit() {
    // n -> 1: int_0^1 du / sqrt(1 - u) = 2 and Gamma(2)/Gamma(3/2) sqrt(pi) = 2; with
    // M = zeta = zdot0 = 1, T -> (1/2)^{1} * 1 * 2 = 1 (n = 1.001 is within 0.2% of it).
    let t = bca::residence_time(1.0, 1.0, 1.001, 1.0).unwrap();
    assert_relative_eq!(t, 1.0, max_relative = 2e-3);
}

#[test]
fn totaltime_and_arrivals() {
    // Cumulative sums [1, 3, 6]; arrivals start at 0: [0, 1, 3, 6].
    assert_eq!(
        bca::total_times(&[1.0, 2.0, 3.0]).unwrap(),
        vec![1.0, 3.0, 6.0]
    );
    assert_eq!(
        bca::arrival_times(&[1.0, 2.0, 3.0]).unwrap(),
        vec![0.0, 1.0, 3.0, 6.0]
    );
    assert!(bca::total_times(&[1.0, -1.0]).is_err());
}

#[test]
fn max_force_general_at_hand_point() {
    // zeta = 4, M = 1, n = 2, zdot0 = 1: 4^{1/2} (2 * 1 * 1 / 2)^{1/2} = 2;
    // first line: z_max = (2 / 8)^{1/2} = 1/2, zeta z_max = 2.
    assert_relative_eq!(
        bca::max_force(4.0, 1.0, 2.0, 1.0).unwrap(),
        2.0,
        max_relative = HAND
    );
    let z = bca::max_compression(4.0, 1.0, 2.0, 1.0).unwrap();
    assert_relative_eq!(
        bca::contact_force(4.0, 2.0, z).unwrap(),
        2.0,
        max_relative = HAND
    );
}

#[test]
fn max_force_printed_and_specialized_at_hand_point() {
    // mu = 2, R = 4, n = 2: (2 * 2 / 4) (4 / (2 * 2^{-1} * 2))^{1/2} = 1 * 2^{1/2}.
    // Specialized: zeta = 4/2 = 2, M = 1: 2^{1/2} (2 * 1 / 2)^{1/2} = 2^{1/2}.
    let root2 = 2f64.sqrt();
    assert_relative_eq!(
        bca::max_force_three_grain_printed(2.0, 4.0, 2.0).unwrap(),
        root2,
        max_relative = HAND
    );
    assert_relative_eq!(
        bca::max_force_three_grain(2.0, 4.0, 2.0).unwrap(),
        root2,
        max_relative = HAND
    );
}

#[test]
fn freq_1_printed_and_specialized_at_hand_point() {
    // n = 2: f = sqrt(2 mu / m) (R/mu)^{1/2} / (2 pi) = sqrt(2 R / m) / (2 pi) = 1/pi for
    // m = 0.5, R = 1 (any mu); eq-3 at n = 2 gives the same, F^0 = 1.
    assert_relative_eq!(
        bca::frequency_three_grain_printed(0.5, 1.3, 1.0, 2.0).unwrap(),
        1.0 / PI,
        max_relative = HAND
    );
    assert_relative_eq!(
        bca::frequency_three_grain(0.5, 1.3, 1.0, 2.0).unwrap(),
        1.0 / PI,
        max_relative = HAND
    );
}

#[test]
fn tk_printed_and_specialized_at_hand_points() {
    // n = 2: printed sqrt(pi) (2 * 2^{-1} mu / R)^{1/2} Gamma(3/2) = (pi/2) sqrt(mu/R) = pi for
    // mu = 4, R = 1; specialized (pi/2) sqrt(M/zeta) = (pi/2) sqrt((mu/2)/(R/2)) = pi, any v_k.
    assert_relative_eq!(
        bca::residence_time_simple_printed(4.0, 1.0, 2.0).unwrap(),
        PI,
        max_relative = HAND
    );
    assert_relative_eq!(
        bca::residence_time_simple(4.0, 1.0, 2.0, 0.9).unwrap(),
        PI,
        max_relative = HAND
    );
    // n = 3, R = 4: printed base 3 mu / R^2, specialized base n M / (2 zeta) = 3 mu / R, so
    // printed / specialized(v = 1) = (1/R)^{1/3} = 4^{-1/3}.
    let p = bca::residence_time_simple_printed(1.5, 4.0, 3.0).unwrap();
    let s = bca::residence_time_simple(1.5, 4.0, 3.0, 1.0).unwrap();
    assert_relative_eq!(p / s, 4f64.powf(-1.0 / 3.0), max_relative = HAND);
}

// ------------------------------------------------------------------- domains and errors

#[test]
fn domains_reject_n_at_most_1_nan_and_non_positive_arguments() {
    for n in [1.0, 0.5, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            bca::residence_time(1.0, 1.0, n, 1.0),
            Err(BcaError::InvalidExponent { .. })
        ));
        assert!(matches!(
            bca::max_force(1.0, 1.0, n, 1.0),
            Err(BcaError::InvalidExponent { .. })
        ));
        assert!(matches!(
            bca::compression_energy(1.0, 1.0, n, 0.1, 1.0),
            Err(BcaError::InvalidExponent { .. })
        ));
        assert!(matches!(
            quadrature::residence_time_quadrature(1.0, 1.0, n, 1.0),
            Err(QuadratureError::InvalidExponent { .. })
        ));
        assert!(matches!(
            effective::effective_stiffness(1.0, 1.0, n),
            Err(EffectiveError::InvalidExponent { .. })
        ));
    }
    for bad in [0.0, -1.0, f64::NAN] {
        assert!(matches!(
            bca::residence_time(bad, 1.0, 2.5, 1.0),
            Err(BcaError::NotPositive { name: "zeta", .. })
        ));
        assert!(matches!(
            bca::residence_time(1.0, bad, 2.5, 1.0),
            Err(BcaError::NotPositive {
                name: "reduced_mass",
                ..
            })
        ));
        assert!(matches!(
            quadrature::residence_time_quadrature(1.0, 1.0, 2.5, bad),
            Err(QuadratureError::NotPositive { name: "zdot0", .. })
        ));
        assert!(matches!(
            effective::three_grain_stiffness(bad),
            Err(EffectiveError::NotPositive { .. })
        ));
        assert!(matches!(
            effective::three_grain_mass(bad),
            Err(EffectiveError::NotPositive { .. })
        ));
        assert!(bca::bca_velocities(&[1.0, bad]).is_err());
        assert!(bca::reduced_mass(bad, 1.0).is_err());
        assert!(effective::interior_mass_simple_printed(bad).is_err());
        assert!(bca::residence_time_simple_printed(bad, 1.0, 2.5).is_err());
    }
    assert!(effective::mean_small_position_equal(f64::NAN, 0.0).is_err());
    assert!(bca::bca_velocities(&[]).is_err());
}

#[test]
fn bca_validity_needs_n_above_2() {
    assert!(bca::bca_validity(2.5).valid);
    let v = bca::bca_validity(1.5);
    assert!(!v.valid);
    assert!(v.reason.unwrap().contains("n > 2"));
}

// -------------------------------------------------------------------- effective chain

#[test]
fn three_grain_effective_chain_is_massren_and_r_over_2_pow() {
    // r = 0.5: m = 0.125, massren 1 + 0.0625; R = sqrt(2/3), zeta = R / 2^{1.5}.
    let c = EffectiveChain::of(
        &Chain::three_grain(0.5, 2.5).unwrap(),
        EffectiveStart::Paper,
    )
    .unwrap();
    assert_eq!(c.len(), 2);
    assert_eq!(c.masses(), &[1.0625, 1.0625]);
    let r = effective::three_grain_stiffness(0.5).unwrap();
    assert_eq!(c.stiffnesses(), &[r / 2f64.powf(1.5)]);
    assert_eq!(c.radii(), &[1.0, 1.0]);
    assert_eq!(c.exponent(), 2.5);
    assert_eq!(c.initial_velocity(), 1.0);
    assert!(c.validity().valid);
}

#[test]
fn decorated_effective_chain_masses_and_momentum_start() {
    // N = 3, r = 0.5: edges 1 + 0.125/2, interior 1 + 0.125.
    let chain = Chain::decorated(3, 0.5, 2.5).unwrap();
    let c = EffectiveChain::of(&chain, EffectiveStart::MomentumMatched).unwrap();
    assert_eq!(c.masses(), &[1.0625, 1.125, 1.0625]);
    assert_relative_eq!(c.total_mass(), 3.25, max_relative = HAND);
    // Momentum m_1 * 1 = 1 on mu_1: v = 1 / 1.0625.
    assert_relative_eq!(c.initial_velocity(), 1.0 / 1.0625, max_relative = HAND);
}

#[test]
fn tapered_effective_chain_uses_actual_neighbours() {
    // Large radii 1, 0.9, 0.8 with r = 0.3: zeta_1 joins r-prime(1, 0.3) and r-prime(0.3, 0.9).
    let chain = Chain::tapered_decorated(3, 0.3, 0.1, 2.5).unwrap();
    let c = EffectiveChain::of(&chain, EffectiveStart::Paper).unwrap();
    let s = chain.stiffnesses();
    assert_eq!(
        c.stiffnesses()[0],
        effective::effective_stiffness(s[0], s[1], 2.5).unwrap()
    );
    assert_eq!(c.radii(), &[1.0, 0.9, 0.8]);
    let total: f64 = chain.masses().iter().sum();
    assert_relative_eq!(c.total_mass(), total, max_relative = HAND);
}

#[test]
fn effective_chain_rejects_chains_without_small_granules() {
    let mono = Chain::monodisperse(5, 2.5).unwrap();
    let err = EffectiveChain::of(&mono, EffectiveStart::Paper).unwrap_err();
    assert_eq!(err, EffectiveError::NoSmallGranules { field: "kinds" });
    assert!(err.to_string().starts_with("kinds:"));
    // A small granule at an end has a large neighbour on one side only.
    let kinds = vec![Kind::Large, Kind::Small, Kind::Large, Kind::Small];
    let bad = Chain::custom(vec![1.0, 0.2, 1.0, 0.2], Some(kinds), 2.5).unwrap();
    assert_eq!(
        EffectiveChain::of(&bad, EffectiveStart::Paper),
        Err(EffectiveError::SmallAtEnd { index: 4 })
    );
}

#[test]
fn effective_chain_joins_a_run_of_two_small_granules() {
    // L S S L, radii 1, 0.2, 0.2, 1: contacts c1 = sqrt(2 * 0.2 / 1.2) = sqrt(1/3) (large-small,
    // twice) and c2 = sqrt(2 * 0.04 / 0.4) = sqrt(0.2) in the middle; in series (p = 1/(n-1) =
    // 2/3) zeta = (2 c1^{-p} + c2^{-p})^{-(n-1)}. The run is symmetric: lambda_2 = 1 - lambda_1,
    // so each large granule carries m (1 - lambda_1) + m (1 - lambda_2) = m = 0.008.
    let kinds = vec![Kind::Large, Kind::Small, Kind::Small, Kind::Large];
    let chain = Chain::custom(vec![1.0, 0.2, 0.2, 1.0], Some(kinds), 2.5).unwrap();
    let c = EffectiveChain::of(&chain, EffectiveStart::Paper).unwrap();
    let p = 2.0 / 3.0;
    let (c1, c2) = ((1.0f64 / 3.0).sqrt(), 0.2f64.sqrt());
    let zeta = (2.0 * c1.powf(-p) + c2.powf(-p)).powf(-1.5);
    assert_eq!(c.len(), 2);
    assert_relative_eq!(c.stiffnesses()[0], zeta, max_relative = HAND);
    assert_relative_eq!(c.masses()[0], 1.008, max_relative = HAND);
    assert_relative_eq!(c.masses()[1], 1.008, max_relative = HAND);
}

#[test]
fn effective_theory_validity_flags_a_large_small_granule() {
    // A "small" granule as large as its neighbours: valid to compute, flagged.
    let kinds = vec![Kind::Large, Kind::Small, Kind::Large];
    let chain = Chain::custom(vec![1.0, 1.0, 1.0], Some(kinds), 2.5).unwrap();
    let c = EffectiveChain::of(&chain, EffectiveStart::Paper).unwrap();
    assert!(!c.validity().valid);
}

#[test]
fn bca_prediction_on_three_grain_chain() {
    // Two granules of mass mu: v = (1, 1); T_1 = compress-time(zeta, mu/2, n, 1); arrivals (0, T_1).
    let c = EffectiveChain::of(
        &Chain::three_grain(0.3, 2.5).unwrap(),
        EffectiveStart::Paper,
    )
    .unwrap();
    let p = bca::predict(&c).unwrap();
    let mu = c.masses()[0];
    assert_eq!(p.velocities, vec![1.0, 1.0]);
    assert_relative_eq!(p.reduced_masses[0], mu / 2.0, max_relative = HAND);
    let t = bca::residence_time(c.stiffnesses()[0], mu / 2.0, 2.5, 1.0).unwrap();
    assert_relative_eq!(p.residence_times[0], t, max_relative = HAND);
    assert_eq!(p.arrival_times, vec![0.0, p.residence_times[0]]);
    assert!(p.validity.valid);
    let invalid = EffectiveChain::of(
        &Chain::three_grain(0.3, 1.5).unwrap(),
        EffectiveStart::Paper,
    )
    .unwrap();
    assert!(!bca::predict(&invalid).unwrap().validity.valid);
}

#[test]
fn bca_prediction_scales_with_the_momentum_matched_start() {
    let chain = Chain::decorated(10, 0.3, 2.5).unwrap();
    let paper = bca::predict(&EffectiveChain::of(&chain, EffectiveStart::Paper).unwrap()).unwrap();
    let matched =
        bca::predict(&EffectiveChain::of(&chain, EffectiveStart::MomentumMatched).unwrap())
            .unwrap();
    let v1 = matched.velocities[0];
    for (a, b) in paper.velocities.iter().zip(&matched.velocities) {
        assert_relative_eq!(a * v1, *b, max_relative = HAND);
    }
}

// -------------------------------------------------------------------------- LABELS

/// The labels DESIGN.md section 4 requires.
const DESIGN_LABELS: &[&str] = &[
    "radiusren",
    "a",
    "b",
    "eq-1aa",
    "eq-1aaaa",
    "massren",
    "eq-3",
    "eq-5",
    "effective-potential",
    "lg-2",
    "lg-3",
    "ma",
    "mb",
    "mc",
    "lg-5",
    "lg-6",
    "binary-1",
    "eom-11",
    "eq-z1",
    "reducedmass",
    "max1",
    "max",
    "TK-eq",
    "compress-time",
    "totaltime",
    "max-force-general",
    "max-force",
    "freq-1",
    "interiorrenmass",
    "TK",
    "interior-eom",
];

#[test]
fn every_design_label_maps_to_exactly_one_function() {
    for label in DESIGN_LABELS {
        let hits = LABELS.iter().filter(|l| l.label == *label).count();
        assert_eq!(hits, 1, "label {label}");
    }
    let mut functions: Vec<&str> = LABELS.iter().map(|l| l.function).collect();
    functions.sort();
    functions.dedup();
    assert_eq!(
        functions.len(),
        LABELS.len(),
        "a function serves two labels"
    );
}

fn source_of(function: &str) -> &'static str {
    match function.split("::").nth(1) {
        Some("effective") => include_str!("../src/effective/mod.rs"),
        Some("bca") => include_str!("../src/bca.rs"),
        Some("quadrature") => include_str!("../src/quadrature.rs"),
        Some("chain") => include_str!("../src/chain.rs"),
        other => panic!("unknown module {other:?}"),
    }
}

/// The doc comment lines directly above `pub fn name`.
fn doc_of(source: &str, name: &str) -> Vec<String> {
    let lines: Vec<&str> = source.lines().collect();
    let at = lines
        .iter()
        .position(|l| {
            l.starts_with(&format!("pub fn {name}(")) || l.starts_with(&format!("pub fn {name}<"))
        })
        .unwrap_or_else(|| panic!("pub fn {name} not found"));
    let mut doc: Vec<String> = lines[..at]
        .iter()
        .rev()
        .take_while(|l| l.trim_start().starts_with("///"))
        .map(|l| l.trim_start().trim_start_matches("///").trim().to_string())
        .collect();
    doc.reverse();
    doc
}

#[test]
fn every_labelled_function_documents_its_label_and_formula() {
    for l in LABELS {
        let name = l
            .function
            .rsplit("::")
            .find(|s| !s.starts_with('<'))
            .unwrap_or_default();
        let doc = doc_of(source_of(l.function), name);
        let tag = format!("Paper label `{}`", l.label);
        let joined = doc.join("\n");
        assert!(joined.contains(&tag), "{} lacks {tag}", l.function);
        if !l.function.contains("::chain::") {
            assert!(
                doc[0].starts_with(&tag),
                "{}: first line {:?}",
                l.function,
                doc[0]
            );
            assert!(
                joined.contains("# Formula") && joined.contains("$$"),
                "{}",
                l.function
            );
            assert!(joined.contains("# Domain"), "{} lacks # Domain", l.function);
            assert!(joined.contains("# Errors"), "{} lacks # Errors", l.function);
            assert!(
                joined.contains(&format!("(Sec. {}", l.section)),
                "{}",
                l.function
            );
        }
    }
}

#[test]
fn special_cases_name_existing_functions() {
    for case in SPECIAL_CASES {
        for path in [case.printed, case.specialized] {
            let name = path.rsplit("::").next().unwrap_or_default();
            assert!(!doc_of(source_of(path), name).is_empty(), "{path}");
        }
        assert!(LABELS
            .iter()
            .any(|l| l.label == case.label && l.function == case.printed));
    }
}

// ------------------------------------------------- identity checks and negative controls

#[test]
fn gamma_closed_form_matches_quadrature_and_estimate_bounds_error() {
    let q = identities::compress_time_vs_quadrature(Variant::AsStated).unwrap();
    assert!(q.agreement.passes(), "{:?}", q.agreement);
    assert_eq!(q.bound_violations, 0, "{q:?}");
    assert!(q.worst_error_to_bound <= 1.0);
    // At these documented points the quadrature's estimate alone bounds the difference too.
    assert_eq!(q.strict_bound_violations, 0, "{q:?}");
    assert!(q.worst_error_to_estimate <= 1.0);
    assert_eq!(q.agreement.random_points, identities::RANDOM_POINTS);
    assert_eq!(q.agreement.seed, identities::SEED);
}

#[test]
fn gamma_closed_form_rejects_its_negative_control() {
    let q = identities::compress_time_vs_quadrature(Variant::NegativeControl).unwrap();
    assert!(!q.agreement.passes());
}

/// Each algebraic check passes as stated and rejects its negative control.
macro_rules! check_and_control {
    ($($test:ident => $check:path;)*) => {$(
        #[test]
        fn $test() {
            let d = $check(Variant::AsStated).unwrap();
            assert!(d.passes(), "{d:?}");
            assert!(d.worst.is_finite());
            let control = $check(Variant::NegativeControl).unwrap();
            assert!(!control.passes(), "negative control accepted: {control:?}");
        }
    )*};
}

check_and_control! {
    max_force_matches_general_and_rejects_control => identities::max_force_printed_vs_specialized;
    max_force_general_forms_agree_and_reject_control => identities::max_force_general_forms;
    freq_1_matches_eq_3_and_rejects_control => identities::freq1_vs_eq3;
    energy_z_conserved_and_rejects_control => identities::energy_along_max;
    reduced_mass_identity_and_control => identities::reduced_mass_identity;
    binary_1_is_elastic_and_rejects_control => identities::binary1_elastic;
    lg_2_reduces_and_rejects_control => identities::lg2_reduces_to_eq1aa;
    lg_6_reduces_and_rejects_control => identities::lg6_reduces_to_equal_contacts;
    lg_5_reduces_and_rejects_control => identities::lg5_reduces_to_effective_potential;
    mass_partition_sums_and_rejects_control => identities::mass_partition;
    b_is_derivative_of_a_and_rejects_control => identities::b_vs_derivative;
    three_grain_chain_matches_and_rejects_control => identities::three_grain_effective_chain;
    interiorrenmass_matches_and_rejects_control => identities::interiorrenmass_printed_vs_specialized;
}

#[test]
fn tk_printed_disagrees_and_two_factors_explain_it() {
    let tk = identities::tk_printed_vs_specialized(Variant::AsStated).unwrap();
    // Finding: the printed TK disagrees except at n = 2 (11 fixed points, one per radius).
    assert!(!tk.as_printed.passes());
    assert!(tk.as_printed.failures >= tk.as_printed.fixed_points - identities::SMALL_RADII.len());
    assert!(tk.explained.passes(), "{:?}", tk.explained);
    assert!(
        tk.prediction_consistent.passes(),
        "{:?}",
        tk.prediction_consistent
    );
    // At n = 5/2: R-exponent factor R^{-1/5} > 1, v_k factor v_k^{1/5} < 1.
    assert_eq!(tk.rows.len(), 4);
    for row in &tk.rows {
        assert_relative_eq!(
            row.r_exponent_factor,
            row.stiffness.powf(-0.2),
            max_relative = identities::ALGEBRAIC_RTOL
        );
        assert_relative_eq!(
            row.velocity_factor,
            row.velocity.powf(0.2),
            max_relative = identities::ALGEBRAIC_RTOL
        );
        assert!(row.r_exponent_factor > 1.0 && row.velocity_factor < 1.0);
    }
    // r = 0.1: printed 18.6% above the specialized value.
    assert_relative_eq!(
        tk.rows[0].ratio,
        1.185_808_523_754_241,
        max_relative = 1e-12
    );
}

#[test]
fn tk_explanation_rejects_its_negative_control() {
    let tk = identities::tk_printed_vs_specialized(Variant::NegativeControl).unwrap();
    assert!(!tk.explained.passes());
}

#[test]
fn printed_interior_equation_violates_conservation_derived_conserves() {
    let e = identities::interior_eom(Variant::AsStated).unwrap();
    assert!(e.derived_momentum.passes(), "{:?}", e.derived_momentum);
    assert!(e.derived_third_law.passes(), "{:?}", e.derived_third_law);
    // Finding: the printed right-hand side breaks momentum conservation at every sampled state
    // and the third law on every interior pair.
    let all = e.printed_momentum.fixed_points + e.printed_momentum.random_points;
    assert_eq!(e.printed_momentum.failures, all);
    assert!(!e.printed_third_law.passes());
}

#[test]
fn interior_equation_check_rejects_its_negative_control() {
    let e = identities::interior_eom(Variant::NegativeControl).unwrap();
    assert!(!e.derived_momentum.passes());
    assert!(!e.derived_third_law.passes());
}
