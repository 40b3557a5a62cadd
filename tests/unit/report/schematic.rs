use decochain::chain::Kind;
use decochain::report::schematic::*;

#[test]
fn granules_touch_in_chain_order() {
    let s = Schematic::new(
        "s",
        "Fig. 0",
        "",
        &[1.0, 0.3, 1.0],
        &[Kind::Large, Kind::Small, Kind::Large],
    );
    let expected = [1.0, 2.3, 3.6];
    for (c, e) in s.centres().iter().zip(expected) {
        assert!((c - e).abs() < 1e-12, "{c} vs {e}");
    }
    assert!(s.svg().unwrap().matches("<circle").count() >= 6);
    assert_eq!(s.csv().lines().nth(2), Some("2,small,2.3e0,3e-1"));
}
