//! Properties of the formulas over physically valid generators (quickcheck). Each property makes
//! a real assertion; any counterexample quickcheck finds becomes a named regression test at the
//! end of this file.

use decochain::bca;
use decochain::chain::{Chain, Kind};
use decochain::effective::{self, EffectiveChain, EffectiveStart};
use decochain::identities::{relative_deviation, ALGEBRAIC_RTOL, CONSERVATION_RTOL};
use decochain::quadrature;
use quickcheck::{Arbitrary, Gen, QuickCheck, TestResult};

/// Property runs per property (each is cheap; the quadrature one costs ~200 integrand calls).
const TESTS: u64 = 300;

/// The closed form against the quadrature, as the issue states it: 1e-12 relative.
const CLOSED_VS_QUADRATURE: f64 = 1e-12;

/// A number in [0, 1], with 0 and 1 themselves among quickcheck's problem values.
fn unit(g: &mut Gen) -> f64 {
    u32::arbitrary(g) as f64 / u32::MAX as f64
}

fn log_between(g: &mut Gen, lo: f64, hi: f64) -> f64 {
    (lo.ln() + (hi.ln() - lo.ln()) * unit(g)).exp()
}

/// An exponent n in [1.001, 6], log-uniform in n - 1.
#[derive(Clone, Copy, Debug)]
struct Exponent(f64);

impl Arbitrary for Exponent {
    fn arbitrary(g: &mut Gen) -> Self {
        Exponent(1.0 + log_between(g, 1e-3, 5.0))
    }
}

/// A positive scale in [1e-6, 1e6], log-uniform (stiffness, mass or velocity of a collision).
#[derive(Clone, Copy, Debug)]
struct Scale(f64);

impl Arbitrary for Scale {
    fn arbitrary(g: &mut Gen) -> Self {
        Scale(log_between(g, 1e-6, 1e6))
    }
}

/// A small radius in [0.01, 0.999] (mass ratio 1e-6..1 against a large granule of radius 1).
#[derive(Clone, Copy, Debug)]
struct SmallRadius(f64);

impl Arbitrary for SmallRadius {
    fn arbitrary(g: &mut Gen) -> Self {
        SmallRadius(log_between(g, 0.01, 0.999))
    }
}

/// A decorated chain L S L ... S L: 2..=30 large granules of radii in [0.2, 2], each small
/// granule a fraction in [0.01, 0.99] of its smaller neighbour.
#[derive(Clone, Debug)]
struct Decorated(Chain);

impl Arbitrary for Decorated {
    fn arbitrary(g: &mut Gen) -> Self {
        let n = Exponent::arbitrary(g).0;
        let large = 2 + (unit(g) * 28.0) as usize;
        let big: Vec<f64> = (0..large).map(|_| log_between(g, 0.2, 2.0)).collect();
        let mut radii = vec![big[0]];
        let mut kinds = vec![Kind::Large];
        for pair in big.windows(2) {
            radii.push((0.01 + 0.98 * unit(g)) * pair[0].min(pair[1]));
            kinds.push(Kind::Small);
            radii.push(pair[1]);
            kinds.push(Kind::Large);
        }
        match Chain::custom(radii, Some(kinds), n) {
            Ok(chain) => Decorated(chain),
            Err(e) => panic!("generator built an invalid chain: {e}"),
        }
    }
}

/// A mass sequence of 2..=20 effective masses in [1e-3, 1e3].
#[derive(Clone, Debug)]
struct Masses(Vec<f64>);

impl Arbitrary for Masses {
    fn arbitrary(g: &mut Gen) -> Self {
        let count = 2 + (unit(g) * 18.0) as usize;
        Masses((0..count).map(|_| log_between(g, 1e-3, 1e3)).collect())
    }
}

fn check<A: quickcheck::Testable>(property: A) {
    QuickCheck::new().tests(TESTS).quickcheck(property);
}

/// T_k scales as zdot0^{2/n - 1}: T(c zdot0) / T(zdot0) = c^{2/n - 1}.
fn residence_time_scales_with_velocity(n: Exponent, zeta: Scale, mass: Scale, v: Scale) -> bool {
    let (n, c) = (n.0, 3.7);
    let (Ok(a), Ok(b)) = (
        bca::residence_time(zeta.0, mass.0, n, v.0),
        bca::residence_time(zeta.0, mass.0, n, c * v.0),
    ) else {
        return false;
    };
    relative_deviation(b / a, c.powf(2.0 / n - 1.0)) <= ALGEBRAIC_RTOL
}

#[test]
fn property_residence_time_scales_as_zdot0_pow_2_over_n_minus_1() {
    check(residence_time_scales_with_velocity as fn(Exponent, Scale, Scale, Scale) -> bool);
}

/// Passes, or fails with `what` (quickcheck 1.1 does not always print the arguments).
fn verdict(ok: bool, what: impl FnOnce() -> String) -> TestResult {
    if ok {
        TestResult::passed()
    } else {
        TestResult::error(what())
    }
}

/// The closed form equals the quadrature to 1e-12, and their difference is within the
/// quadrature's error estimate plus the closed form's own rounding bound (statrs' Gamma alone can
/// be 33 ulp off; see the regression tests below for points where the estimate alone is short).
fn closed_form_equals_quadrature(n: Exponent, zeta: Scale, mass: Scale, v: Scale) -> TestResult {
    let closed = bca::residence_time(zeta.0, mass.0, n.0, v.0);
    let quad = quadrature::residence_time_quadrature(zeta.0, mass.0, n.0, v.0);
    let rounding = bca::residence_time_rounding(zeta.0, mass.0, n.0, v.0);
    let ok = match (&closed, &quad, &rounding) {
        (Ok(c), Ok(q), Ok(rounding)) => {
            relative_deviation(*c, q.value) <= CLOSED_VS_QUADRATURE
                && (c - q.value).abs() <= q.error_estimate + rounding * c.abs()
        }
        _ => false,
    };
    verdict(ok, || {
        format!(
            "n = {:e}, zeta = {:e}, M = {:e}, zdot0 = {:e}: closed {closed:?}, quadrature {quad:?}",
            n.0, zeta.0, mass.0, v.0
        )
    })
}

#[test]
fn property_closed_form_equals_quadrature() {
    check(closed_form_equals_quadrature as fn(Exponent, Scale, Scale, Scale) -> TestResult);
}

fn mass_partition_sums_to_total(chain: Decorated) -> bool {
    let Ok(effective) = EffectiveChain::of(&chain.0, EffectiveStart::Paper) else {
        return false;
    };
    let total: f64 = chain.0.masses().iter().sum();
    relative_deviation(effective.total_mass(), total) <= CONSERVATION_RTOL
}

#[test]
fn property_mass_partition_sums_to_total() {
    check(mass_partition_sums_to_total as fn(Decorated) -> bool);
}

fn xbar_weights_are_a_partition(n: Exponent, a: SmallRadius, b: SmallRadius) -> bool {
    // Contacts of a small granule of radius a/2 with large granules 1 and 1 - b/2 (<= 1).
    let small = 0.5 * a.0;
    let left = decochain::chain::contact_stiffness(1.0, small);
    let right = decochain::chain::contact_stiffness(1.0 - 0.5 * b.0, small);
    let (Ok((wl, wr)), Ok((el, er))) = (
        effective::xbar_weights(left, right, n.0),
        effective::xbar_weights(left, left, n.0),
    ) else {
        return false;
    };
    let inside = |w: f64| (0.0..=1.0).contains(&w);
    inside(wl)
        && inside(wr)
        && (wl + wr - 1.0).abs() <= 4.0 * f64::EPSILON
        && el == 0.5
        && er == 0.5
}

#[test]
fn property_xbar_weights_in_unit_interval_and_half_for_equal_contacts() {
    check(xbar_weights_are_a_partition as fn(Exponent, SmallRadius, SmallRadius) -> bool);
}

fn zeta_for_equal_radii(n: Exponent, r: SmallRadius, large: u8) -> bool {
    let large = 2 + (large as usize % 20);
    let Ok(chain) = Chain::decorated(large, r.0, n.0) else {
        return false;
    };
    let Ok(effective) = EffectiveChain::of(&chain, EffectiveStart::Paper) else {
        return false;
    };
    let Ok(stiffness) = effective::three_grain_stiffness(r.0) else {
        return false;
    };
    let expected = stiffness / 2f64.powf(n.0 - 1.0);
    effective
        .stiffnesses()
        .iter()
        .all(|&z| relative_deviation(z, expected) <= ALGEBRAIC_RTOL)
}

#[test]
fn property_zeta_for_equal_radii_is_r_over_2_pow_n_minus_1() {
    check(zeta_for_equal_radii as fn(Exponent, SmallRadius, u8) -> bool);
}

fn bca_velocity_follows_mass_steps(masses: Masses) -> bool {
    let Ok(v) = bca::bca_velocities(&masses.0) else {
        return false;
    };
    let equal = vec![masses.0[0]; masses.0.len()];
    let Ok(flat) = bca::bca_velocities(&equal) else {
        return false;
    };
    let steps_ok = masses.0.windows(2).zip(v.windows(2)).all(|(m, v)| {
        let ratio = v[1] / v[0];
        if m[1] > m[0] {
            ratio < 1.0
        } else if m[1] < m[0] {
            ratio > 1.0
        } else {
            ratio == 1.0
        }
    });
    steps_ok && flat.iter().all(|&x| x == 1.0)
}

#[test]
fn property_bca_velocity_is_1_for_equal_masses_and_drops_where_mass_grows() {
    check(bca_velocity_follows_mass_steps as fn(Masses) -> bool);
}

fn freq_1_equals_eq_3_of_max_force(n: Exponent, r: SmallRadius) -> TestResult {
    let (n, r) = (n.0, r.0);
    let m = r * r * r;
    let (Ok(stiffness), Ok(mu)) = (
        effective::three_grain_stiffness(r),
        effective::three_grain_mass(m),
    ) else {
        return TestResult::failed();
    };
    let (Ok(printed), Ok(composed)) = (
        bca::frequency_three_grain_printed(m, mu, stiffness, n),
        bca::frequency_three_grain(m, mu, stiffness, n),
    ) else {
        return TestResult::failed();
    };
    // eq-3 amplifies rounding by its condition number near n = 1 (see identities::freq1_vs_eq3).
    let tolerance = ALGEBRAIC_RTOL * decochain::identities::eq3_condition(n);
    TestResult::from_bool(relative_deviation(printed, composed) <= tolerance)
}

#[test]
fn property_freq_1_equals_eq_3_composed_with_max_force() {
    check(freq_1_equals_eq_3_of_max_force as fn(Exponent, SmallRadius) -> TestResult);
}

// ------------------------------------------------------------------ regression tests
// Counterexamples found by the properties above, kept by name.

/// A counterexample of `property_closed_form_equals_quadrature` as first written, when it asked
/// the quadrature's estimate alone to bound |closed - quadrature|: (n, zeta, M, zdot0) and the
/// exact T_k from 40-digit arithmetic (mpmath, the closed form evaluated with 40 digits),
/// rounded to the nearest f64.
/// At each, the closed form in f64 was 6e-15 off (statrs' Gamma) and the quadrature 1e-15.
const ESTIMATE_ALONE_COUNTEREXAMPLES: &[(f64, f64, f64, f64, f64)] = &[
    (
        1.008_246_827_084_975_6,
        3.333_098_186_248_8e-5,
        1.274_719_239_628_103_8e-5,
        2.078_921_416_799_858_5e-4,
        9.304_175_339_854_813e-5,
    ),
    (
        1.001_736_910_130_671_7,
        814_659.476_381_077_4,
        999_999.999_999_999_5,
        999_999.999_999_999_5,
        1_172_319.510_534_863_7,
    ),
    (
        1.001_004_229_041_140_7,
        2.640_962_493_445_330_8e-3,
        0.161_455_812_028_588_89,
        19_955.508_314_237_584,
        1_192_623.800_997_617_7,
    ),
];

#[test]
fn regression_quadrature_estimate_bounds_its_true_error_near_n_1() {
    for &(n, zeta, mass, v, exact) in ESTIMATE_ALONE_COUNTEREXAMPLES {
        let q = quadrature::residence_time_quadrature(zeta, mass, n, v).unwrap();
        assert!(
            (q.value - exact).abs() <= q.error_estimate,
            "n = {n}: {q:?}"
        );
        let closed = bca::residence_time(zeta, mass, n, v).unwrap();
        let rounding = bca::residence_time_rounding(zeta, mass, n, v).unwrap();
        assert!(
            (closed - exact).abs() <= rounding * exact,
            "n = {n}: closed {closed}"
        );
        assert!((closed - q.value).abs() <= q.error_estimate + rounding * closed);
    }
}
