use decochain::bench::scaling::*;

#[test]
fn the_rate_curve_averages_unit_bins() {
    let bins = vec![2u64; 120];
    let c = rate_curve(&bins);
    assert_eq!(c.len(), 60);
    assert_eq!(c[0], (1.0, 2.0));
    assert!(rate_curve(&[]).is_empty());
}
