use decochain::claims::recorded::*;
use decochain::claims::registry;

#[test]
fn every_claim_has_one_recorded_verdict_with_a_reason() {
    let recorded = embedded().unwrap();
    assert_eq!(recorded.len(), registry().len());
    for c in registry() {
        assert!(
            verdict_of(&recorded, c.id).is_some(),
            "{} not recorded",
            c.id
        );
    }
}

#[test]
fn bad_files_are_refused_with_the_id() {
    let twice = "[[claim]]\nid = \"a\"\nverdict = \"holds\"\nreason = \"r\"\n".repeat(2);
    assert!(parse(&twice)
        .unwrap_err()
        .to_string()
        .contains("a repeated"));
    let empty = "[[claim]]\nid = \"b\"\nverdict = \"holds\"\nreason = \" \"\n";
    assert!(parse(empty).unwrap_err().to_string().contains("b: reason"));
    let unknown = "[[claim]]\nid = \"c\"\nverdict = \"maybe\"\nreason = \"r\"\n";
    assert!(parse(unknown).is_err());
}

#[test]
fn recording_round_trips_and_keeps_the_order() {
    let recorded = embedded().unwrap();
    let order: Vec<&str> = registry().iter().map(|c| c.id).collect();
    let text = record(&recorded, &[], "unused", &order).unwrap();
    assert!(text.starts_with(HEADER));
    assert_eq!(parse(&text).unwrap().len(), recorded.len());
    assert!(record(&recorded, &[], "  ", &order).is_err());
}
