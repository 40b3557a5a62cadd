use decochain::chain::*;

#[test]
fn decorated_chain_layout() {
    let c = Chain::decorated(3, 0.5, 2.5).unwrap();
    assert_eq!(c.len(), 5);
    assert_eq!(
        c.kinds(),
        &[
            Kind::Large,
            Kind::Small,
            Kind::Large,
            Kind::Small,
            Kind::Large
        ]
    );
    // m = r^3 = 0.125; stiffness sqrt(2 * 1 * 0.5 / 1.5) = sqrt(2/3).
    assert_eq!(c.masses()[1], 0.125);
    assert!((c.stiffnesses()[0] - (2.0f64 / 3.0).sqrt()).abs() < 1e-15);
}

#[test]
fn tapered_radii_decrease_linearly() {
    let c = Chain::tapered_decorated(4, 0.3, 0.1, 2.5).unwrap();
    let large: Vec<f64> = c.large_indices().iter().map(|&i| c.radii()[i]).collect();
    assert_eq!(large.len(), 4);
    for (k, r) in large.iter().enumerate() {
        assert!((r - (1.0 - 0.1 * k as f64)).abs() < 1e-15);
    }
}

#[test]
fn equal_radii_stiffness_is_sqrt_radius() {
    // r-prime with R_k = R_{k+1} = 1: sqrt(2 * 1 / 2) = 1.
    assert_eq!(contact_stiffness(1.0, 1.0), 1.0);
}

#[test]
fn validation_names_the_field() {
    assert!(matches!(
        Chain::decorated(1, 0.3, 2.5),
        Err(ChainError::TooFewLarge { .. })
    ));
    assert!(matches!(
        Chain::decorated(50, 0.3, 1.0),
        Err(ChainError::InvalidExponent { .. })
    ));
    assert!(matches!(
        Chain::tapered_decorated(50, 0.3, 0.03, 2.5),
        Err(ChainError::TaperTooLarge { .. })
    ));
    assert!(matches!(
        Chain::custom(vec![1.0, f64::NAN], None, 2.5),
        Err(ChainError::InvalidRadius { index: 2, .. })
    ));
    assert!(matches!(
        Chain::custom(vec![1.0, 0.2, 1.0], Some(vec![Kind::Large]), 2.5),
        Err(ChainError::KindsLength { .. })
    ));
    assert!(matches!(
        Chain::monodisperse(0, 2.5),
        Err(ChainError::TooFewLarge { .. })
    ));
}

#[test]
fn custom_infers_small_granules() {
    let c = Chain::custom(vec![1.0, 0.2, 0.9, 0.3, 0.8], None, 2.5).unwrap();
    assert_eq!(c.kinds()[1], Kind::Small);
    assert_eq!(c.kinds()[2], Kind::Large);
    assert_eq!(c.kinds()[3], Kind::Small);
    assert!(c.theory_invalid_reason().is_none());
    let bad = Chain::custom(
        vec![1.0, 0.2, 0.1],
        Some(vec![Kind::Large, Kind::Small, Kind::Large]),
        2.5,
    )
    .unwrap();
    assert!(bad.theory_invalid_reason().is_some());
}

/// A chain's geometry, everything the integrator and the effective chain read.
fn geometry(c: &Chain) -> (Vec<f64>, Vec<Kind>, Vec<f64>, Vec<f64>) {
    (
        c.radii().to_vec(),
        c.kinds().to_vec(),
        c.masses().to_vec(),
        c.stiffnesses().to_vec(),
    )
}

#[test]
fn one_small_per_gap_is_todays_decorated_chain() {
    let recipe = Decoration::simple(50, 0.3);
    let general = Chain::decoration(&recipe, 2.5).unwrap();
    let today = Chain::decorated(50, 0.3, 2.5).unwrap();
    assert_eq!(geometry(&general), geometry(&today));
    assert_eq!(general.recipe(), today.recipe());
    // The same with the radius given per position (one position).
    let per_position = Decoration {
        sizes: SmallSizes::PerPosition { radii: vec![0.3] },
        ..recipe
    };
    let general = Chain::decoration(&per_position, 2.5).unwrap();
    assert_eq!(geometry(&general), geometry(&today));
}

#[test]
fn kinds_come_from_the_recipe_not_the_radii() {
    // Two small granules per gap, radii 0.2 then 0.3: the inference from radii would call the
    // 0.3 granule large (it is larger than its left neighbour).
    let recipe = Decoration {
        smalls: 2,
        sizes: SmallSizes::PerPosition {
            radii: vec![0.2, 0.3],
        },
        ..Decoration::simple(3, 0.3)
    };
    let c = Chain::decoration(&recipe, 2.5).unwrap();
    use Kind::{Large as L, Small as S};
    assert_eq!(c.kinds(), &[L, S, S, L, S, S, L]);
    assert_eq!(c.radii(), &[1.0, 0.2, 0.3, 1.0, 0.2, 0.3, 1.0]);
    assert_eq!(recipe.granules(), 7);
    assert!(c.theory_invalid_reason().is_none());
}

#[test]
fn patterns_repeat_until_the_last_large_granule() {
    use Kind::{Large as L, Small as S};
    let recipe = |large, pattern: Vec<Kind>| Decoration {
        pattern,
        ..Decoration::simple(large, 0.2)
    };
    let c = Chain::decoration(&recipe(5, vec![L, L, S]), 2.5).unwrap();
    assert_eq!(c.kinds(), &[L, L, S, L, L, S, L]);
    for (large, pattern) in [
        (4, vec![L, L, S]),
        (3, vec![L, S, L]),
        (6, vec![L, S, L, L, S]),
    ] {
        let r = recipe(large, pattern);
        let c = Chain::decoration(&r, 2.5).unwrap();
        assert_eq!(c.len() as u64, r.granules(), "{:?}", r.pattern);
        assert_eq!(c.large_indices().len(), large);
        assert_eq!(c.kinds().last(), Some(&L));
    }
}

#[test]
fn random_small_radii_are_reproducible_and_in_range() {
    let recipe = |seed| Decoration {
        smalls: 2,
        sizes: SmallSizes::Random {
            lo: 0.1,
            hi: 0.4,
            seed,
        },
        ..Decoration::simple(20, 0.3)
    };
    let a = Chain::decoration(&recipe(7), 2.5).unwrap();
    let b = Chain::decoration(&recipe(7), 2.5).unwrap();
    let other = Chain::decoration(&recipe(8), 2.5).unwrap();
    assert_eq!(a.radii(), b.radii());
    assert_ne!(a.radii(), other.radii());
    let smalls: Vec<f64> = (0..a.len())
        .filter(|&i| a.kinds()[i] == Kind::Small)
        .map(|i| a.radii()[i])
        .collect();
    assert_eq!(smalls.len(), 38);
    assert!(smalls.iter().all(|&r| (0.1..=0.4).contains(&r)));
}

#[test]
fn decoration_errors_name_the_field_and_range() {
    use Kind::{Large as L, Small as S};
    let base = Decoration::simple(5, 0.2);
    let cases = [
        (
            Decoration {
                smalls: 0,
                ..base.clone()
            },
            "smalls:",
        ),
        (
            Decoration {
                smalls: 2,
                sizes: SmallSizes::PerPosition { radii: vec![0.2] },
                ..base.clone()
            },
            "small-radii:",
        ),
        (
            Decoration {
                sizes: SmallSizes::PerPosition { radii: vec![-0.2] },
                ..base.clone()
            },
            "small-radii:",
        ),
        (
            Decoration {
                sizes: SmallSizes::Random {
                    lo: 0.4,
                    hi: 0.1,
                    seed: 0,
                },
                ..base.clone()
            },
            "small-radius-range:",
        ),
        (
            Decoration {
                pattern: vec![L, S, S],
                ..base.clone()
            },
            "pattern:",
        ),
        (
            Decoration {
                pattern: vec![S, L],
                ..base.clone()
            },
            "pattern:",
        ),
        (
            Decoration {
                pattern: vec![L],
                ..base.clone()
            },
            "pattern:",
        ),
        (
            Decoration {
                large: 1,
                ..base.clone()
            },
            "large:",
        ),
    ];
    for (recipe, field) in cases {
        let err = Chain::decoration(&recipe, 2.5).unwrap_err().to_string();
        assert!(err.starts_with(field), "{err}");
        assert!(err.contains("allowed"), "{err}");
    }
}
