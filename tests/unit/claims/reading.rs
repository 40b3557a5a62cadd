use decochain::claims::reading::*;
use decochain::claims::registry;

#[test]
fn every_claim_has_one_quantity_in_words() {
    let quantities = quantities().unwrap();
    assert_eq!(quantities.len(), registry().len());
    for c in registry() {
        let q = quantities.iter().filter(|q| q.id == c.id).count();
        assert_eq!(q, 1, "{}: {q} entries in quantities.toml", c.id);
    }
    for q in &quantities {
        assert!(
            !q.quantity.trim().is_empty() && q.quantity.len() <= 160,
            "{}",
            q.id
        );
        assert!(!q.reference.trim().is_empty() && !q.graded.trim().is_empty());
    }
}

#[test]
fn numbers_are_written_in_their_unit() {
    assert_eq!(Unit::Fraction.show(0.0519), "5.19%");
    assert_eq!(Unit::Fraction.show(0.1), "10.0%");
    assert_eq!(Unit::Fraction.show(3.274e-13), "3.27e-13");
    assert_eq!(Unit::Fraction.show(f64::NAN), "not found");
    assert_eq!(Unit::Percent.show(3.8917), "3.89%");
    assert_eq!(Unit::Percent.show_difference(3.0), "3.00 percentage points");
    assert_eq!(Unit::SizeRatio.show(0.4206), "0.421");
    assert_eq!(significant(123456.0), "1.23e5");
}
