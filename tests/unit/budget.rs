use decochain::budget::*;
use decochain::integrate::{Method, Settings, Until};
use decochain::scene::{ChainKind, MethodName};

#[test]
fn grain_counts_match_the_builders() {
    assert_eq!(grains_of(ChainKind::Decorated, 50, 0, false), 99);
    assert_eq!(grains_of(ChainKind::Decorated, 50, 0, true), 50);
    assert_eq!(grains_of(ChainKind::ThreeGrain, 0, 0, false), 3);
    assert_eq!(grains_of(ChainKind::Custom, 0, 7, false), 7);
    assert_eq!(grains_of(ChainKind::Monodisperse, 4, 0, false), 4);
    let big = grains_of(ChainKind::Tapered, usize::MAX, 0, false);
    assert_eq!(big, u64::MAX - 1, "saturates instead of wrapping");
}

#[test]
fn the_memory_bound_refuses_a_chain_of_10_8_large_granules_by_default() {
    let budgets = Budgets::new(None, None).unwrap();
    let grains = grains_of(ChainKind::Decorated, 100_000_000, 0, false);
    let e = check_memory(grains, MethodName::Dop853, false, &budgets).unwrap_err();
    assert!(e.to_string().contains("--max-memory"), "{e}");
    assert!(check_memory(199, MethodName::Dop853, false, &budgets).is_ok());
}

#[test]
fn tolerances_below_the_floor_are_refused_with_their_field() {
    let mut s = Settings::dop853(1e-20, Until::Time(1.0));
    assert_eq!(
        check_tolerances(&s),
        Err(BudgetError::ToleranceFloor {
            field: "rtol",
            value: 1e-20
        })
    );
    s.method = Method::Dop853 {
        rtol: TOLERANCE_FLOOR,
        atol: 1e-20,
    };
    assert!(check_tolerances(&s).is_err(), "atol is still 1e-20");
    s.method = Method::dop853(TOLERANCE_FLOOR);
    assert_eq!(check_tolerances(&s), Ok(()));
}
