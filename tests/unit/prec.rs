use decochain::prec::*;

#[test]
fn words_table_is_the_design_table() {
    assert_eq!(word_bound("excellent"), Some(0.01));
    assert_eq!(word_bound("good"), Some(0.05));
    assert_eq!(word_bound("gratifying"), Some(0.05));
    assert_eq!(word_bound("small"), Some(0.10));
    assert_eq!(word_bound("negligible"), Some(0.10));
    assert_eq!(word_bound("splendid"), None);
}

#[test]
fn graded_rules_and_thresholds() {
    let words = Rule::Words("good");
    assert_eq!(words.graded(0.05, 0.05), Verdict::Holds);
    assert_eq!(words.graded(0.07, 0.05), Verdict::Approximate);
    assert_eq!(words.graded(0.11, 0.05), Verdict::Fails);
    assert_eq!(words.graded(f64::NAN, 0.05), Verdict::Fails);
    assert_eq!(
        Rule::ExactAgreement.graded(1.5e-8, 1e-8),
        Verdict::Fails,
        "exact agreement has no approximate band"
    );
    for name in RULE_NAMES {
        assert!(!name.is_empty());
    }
    assert!(RULE_NAMES.contains(&words.name().as_str()));
}

#[test]
fn erratum_and_stability() {
    assert_eq!(erratum_verdict(1e-16, 1e-14, 1.0, 0.0), Verdict::Holds);
    assert_eq!(erratum_verdict(0.2, 1e-14, 0.2, 0.01), Verdict::Erratum);
    assert_eq!(erratum_verdict(0.2, 1e-14, 0.01, 0.2), Verdict::Fails);
    let s = stability(1e-10, 0.5, 0.5001, &[0.4, 0.6]);
    assert!(!s.unstable);
    let s = stability(1e-10, 0.5, 0.502, &[0.4, 0.6]);
    assert!(s.unstable);
}
