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
