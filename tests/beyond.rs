//! Beyond the paper: the full-matrix reduction (its row sums are the paper's masses, its
//! kinetic energy is the constraint's, its dynamics conserve energy), the BCA on general
//! decorations, the expectations file, and a slice of the verification families (M = 2 at two
//! radii; the full families run in the report).

use decochain::bca;
use decochain::beyond::families::{measure, plan, Closer};
use decochain::beyond::full_mass_dynamics::MAX_STEP;
use decochain::beyond::{run_full_mass, Expectations, Member};
use decochain::chain::{Chain, Decoration, Kind, SmallSizes};
use decochain::effective::{EffectiveChain, EffectiveStart, FullMassChain, Reduction};
use decochain::identities::{relative_deviation, QUADRATURE_RTOL};
use decochain::prec::{
    Verdict, BEYOND_ARRIVAL, BEYOND_VALIDITY, FULL_MASS_ENERGY_TOL, REDUCTION_IDENTITY_RTOL,
};
use decochain::quadrature::residence_time_quadrature;

/// Exponents from 1.5 to 4.
const EXPONENTS: &[f64] = &[1.5, 2.0, 2.5, 3.0, 4.0];

/// Decorations of every kind the families use, and some they do not: M = 1, 2, 3 of one
/// radius, per-position radii, random radii, the L,L,S and L,S,L patterns.
fn decorations() -> Vec<Decoration> {
    let mut all = Vec::new();
    for smalls in 1..=3 {
        for r in [0.05, 0.3, 0.7] {
            all.push(Decoration {
                smalls,
                sizes: SmallSizes::One { radius: r },
                ..Decoration::simple(12, r)
            });
        }
    }
    all.push(Decoration {
        smalls: 3,
        sizes: SmallSizes::PerPosition {
            radii: vec![0.1, 0.4, 0.2],
        },
        ..Decoration::simple(9, 0.1)
    });
    for seed in 1..=3 {
        all.push(Decoration {
            smalls: 2,
            sizes: SmallSizes::Random {
                lo: 0.1,
                hi: 0.4,
                seed,
            },
            ..Decoration::simple(10, 0.1)
        });
    }
    for pattern in [
        vec![Kind::Large, Kind::Large, Kind::Small],
        vec![Kind::Large, Kind::Small, Kind::Large],
    ] {
        all.push(Decoration {
            pattern,
            ..Decoration::simple(11, 0.3)
        });
    }
    all
}

fn chains() -> Vec<Chain> {
    let mut all = Vec::new();
    for &n in EXPONENTS {
        all.push(Chain::three_grain(0.3, n).unwrap());
        for d in decorations() {
            all.push(Chain::decoration(&d, n).unwrap());
        }
    }
    all
}

/// The row sums of the full matrix are the paper's renormalized masses (`massren`, `ma`, `mb`,
/// `mc` and their generalization): the same shares, summed in another order.
#[test]
fn full_matrix_row_sums_are_the_papers_masses() {
    let mut worst = 0.0f64;
    for chain in chains() {
        let full = FullMassChain::of(&chain, EffectiveStart::Paper).unwrap();
        let paper = EffectiveChain::of(&chain, EffectiveStart::Paper).unwrap();
        for (a, b) in full.row_sums().iter().zip(paper.masses()) {
            worst = worst.max(relative_deviation(*a, *b));
        }
    }
    assert!(worst <= REDUCTION_IDENTITY_RTOL, "worst {worst:e}");
}

/// The full matrix's kinetic energy is that of the decorated chain with every small granule at
/// its mean position: each small velocity from the builder's weights, `(1 - lambda_i) v_a +
/// lambda_i v_b` (`lg-2`), and the exact chain's `sum m v^2 / 2`.
#[test]
fn full_matrix_kinetic_energy_is_the_constraints() {
    let mut worst = 0.0f64;
    for chain in chains() {
        let full = FullMassChain::of(&chain, EffectiveStart::Paper).unwrap();
        let reduction = Reduction::of(&chain).unwrap();
        // Large velocities of both signs and different sizes.
        let v_large: Vec<f64> = (0..reduction.large.len())
            .map(|k| (1.0 + k as f64).sqrt() * if k % 3 == 1 { -1.0 } else { 1.0 })
            .collect();
        let mut v = vec![0.0; chain.len()];
        for (k, &i) in reduction.large.iter().enumerate() {
            v[i] = v_large[k];
        }
        for (k, link) in reduction.links.iter().enumerate() {
            let mean = link.series.mean_positions(v_large[k], v_large[k + 1]);
            v[link.left + 1..link.right].copy_from_slice(&mean);
        }
        let exact: f64 = chain
            .masses()
            .iter()
            .zip(&v)
            .map(|(m, v)| 0.5 * m * v * v)
            .sum();
        worst = worst.max(relative_deviation(full.kinetic_energy(&v_large), exact));
    }
    assert!(worst <= REDUCTION_IDENTITY_RTOL, "worst {worst:e}");
}

/// For L S L the matrix is [[1 + m/4, m/4], [m/4, 1 + m/4]] (lambda = 1/2): with r = 0.5,
/// m = 1/8, so 1 + 1/32 on the diagonal and 1/32 off it, exactly.
#[test]
fn three_grain_full_matrix_by_hand() {
    let chain = Chain::three_grain(0.5, 2.5).unwrap();
    let full = FullMassChain::of(&chain, EffectiveStart::Paper).unwrap();
    assert_eq!(full.diagonal(), &[1.0 + 1.0 / 32.0, 1.0 + 1.0 / 32.0]);
    assert_eq!(full.off_diagonal(), &[1.0 / 32.0]);
}

/// The full-matrix dynamics conserve their energy 1/2 x'^T M x' + V (Lagrange's equations of
/// the constrained chain), to the integrator's accuracy, on a run of the families (M = 2,
/// r = 0.3, N = 50, to t = 125, about the exact pulse's arrival at granule 45).
#[test]
fn full_matrix_dynamics_conserve_energy() {
    let d = Decoration {
        smalls: 2,
        sizes: SmallSizes::One { radius: 0.3 },
        ..Decoration::simple(50, 0.3)
    };
    let chain = Chain::decoration(&d, 2.5).unwrap();
    let full = FullMassChain::of(&chain, EffectiveStart::Paper).unwrap();
    let run = run_full_mass(&full, 125.0, 1e-10, MAX_STEP).unwrap();
    assert!(
        run.energy_error <= FULL_MASS_ENERGY_TOL,
        "energy error {:e}",
        run.energy_error
    );
    assert_eq!(run.t_stop, 125.0);
    // The pulse has passed granule 40 (peak near the amplitude of the chain, about 0.7).
    assert!(run.peaks[39] > 0.5, "peak of granule 40: {}", run.peaks[39]);
}

/// The BCA on general decorations uses their masses and stiffnesses: velocities by `binary-1`
/// (the product of 2 / (1 + mu_{k+1} / mu_k), written out here), reduced masses by
/// `reducedmass`, and residence times equal to the quadrature of `TK-eq` with the chain's own
/// zeta_k (not the closed form `compress-time` that `predict` uses).
#[test]
fn bca_on_general_chains() {
    let mut worst = 0.0f64;
    for d in decorations() {
        let chain = Chain::decoration(&d, 2.5).unwrap();
        let eff = EffectiveChain::of(&chain, EffectiveStart::Paper).unwrap();
        let p = bca::predict(&eff).unwrap();
        let (mu, zeta) = (eff.masses(), eff.stiffnesses());
        let mut v = 1.0;
        let mut arrival = 0.0;
        for k in 0..eff.len() - 1 {
            worst = worst.max(relative_deviation(p.velocities[k], v));
            let reduced = mu[k] * mu[k + 1] / (mu[k] + mu[k + 1]);
            worst = worst.max(relative_deviation(p.reduced_masses[k], reduced));
            let t = residence_time_quadrature(zeta[k], reduced, 2.5, v)
                .unwrap()
                .value;
            worst = worst.max(relative_deviation(p.residence_times[k], t));
            arrival += t;
            worst = worst.max(relative_deviation(p.arrival_times[k + 1], arrival));
            v *= 2.0 / (1.0 + mu[k + 1] / mu[k]);
        }
    }
    assert!(worst <= QUADRATURE_RTOL, "worst {worst:e}");
}

/// Every family the report measures has its expectations in verification/beyond.toml, with
/// the fields its kind needs, and the file has no family the report does not measure.
#[test]
fn expectations_cover_every_family() {
    let e = Expectations::embedded().unwrap();
    let ids: Vec<String> = plan(false).into_iter().map(|p| p.0).collect();
    for id in &ids {
        let x = e.of(id).unwrap();
        assert!(!x.reason.is_empty(), "{id}: no reason");
    }
    assert_eq!(e.family.len(), ids.len());
}

/// A slice of the families: M = 2 at r = 0.2 and 0.4. The exact run reaches granule 45, the
/// full-matrix measure is stable under rtol / 10 with half the step cap, the verdicts follow the
/// rules from the measured numbers, and `closer` names the smaller measure.
#[test]
fn families_slice_two_smalls() {
    for r in [0.2, 0.4] {
        let m = measure(Member::Uniform { smalls: 2, r }).unwrap();
        assert!(m.row_sum_percent.is_finite() && m.full_matrix_percent.is_finite());
        assert!(m.uncertainty < 1e-3 * m.full_matrix_percent, "{m:?}");
        assert!(m.full_matrix_energy_error <= FULL_MASS_ENERGY_TOL, "{m:?}");
        assert_eq!(
            m.validity_row_sum,
            BEYOND_VALIDITY.verdict(m.row_sum_percent)
        );
        assert_eq!(
            m.validity_full_matrix,
            BEYOND_VALIDITY.verdict(m.full_matrix_percent)
        );
        assert_eq!(m.arrival, BEYOND_ARRIVAL.verdict(m.arrival_percent));
        let expected_closer = if m.row_sum_percent < m.full_matrix_percent {
            Closer::RowSum
        } else {
            Closer::FullMatrix
        };
        assert!(
            m.closer == expected_closer || m.closer == Closer::Tie,
            "{m:?}"
        );
        assert!(m.arrival_exact > 0.0 && m.arrival_bca > 0.0);
    }
}

/// The rules grade as stated: under 1% holds, under 2% approximate, beyond fails.
#[test]
fn beyond_validity_rule() {
    assert_eq!(BEYOND_VALIDITY.verdict(0.99), Verdict::Holds);
    assert_eq!(BEYOND_VALIDITY.verdict(1.5), Verdict::Approximate);
    assert_eq!(BEYOND_VALIDITY.verdict(2.5), Verdict::Fails);
    assert_eq!(BEYOND_VALIDITY.verdict(f64::NAN), Verdict::Fails);
}
