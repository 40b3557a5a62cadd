use decochain::claims::*;
use decochain::prec::RULE_NAMES;

/// The claim ids of DESIGN.md section 5 (a contract).
const DESIGN_IDS: &[&str] = &[
    "rescaling",
    "xbar-equal",
    "xbar-weights",
    "linearized-frequency",
    "mass-3grain",
    "mass-5grain",
    "bca-velocity",
    "reduced-mass",
    "energy-z",
    "gamma-closed-form",
    "max-force",
    "frequency-formula",
    "frequency-vs-exact",
    "small-amplitude",
    "effective-3grain",
    "small-energy",
    "effective-chain",
    "arrival-linear",
    "validity-limit",
    "tapered-amplitude",
    "tapered-residence",
    "tk-printed",
    "interior-eom-printed",
    "interiorrenmass",
];

#[test]
fn registry_is_complete() {
    let claims = registry();
    let mut ids: Vec<_> = claims.iter().map(|c| c.id).collect();
    let mut design = DESIGN_IDS.to_vec();
    ids.sort_unstable();
    design.sort_unstable();
    assert_eq!(
        ids, design,
        "registry ids = DESIGN.md section 5 ids, each once"
    );
    for c in &claims {
        assert!(!c.words.trim().is_empty(), "{}: no quoted words", c.id);
        assert!(!c.labels.is_empty(), "{}: no labels", c.id);
        assert!(
            RULE_NAMES.contains(&c.rule.name().as_str()),
            "{}: rule {} not in prec",
            c.id,
            c.rule.name()
        );
        if let Some(b) = c.rule.bound() {
            assert!(b.is_finite() && b > 0.0, "{}: tolerance {b}", c.id);
        }
        for s in c.scenes {
            decochain::scene::Scene::named(s).unwrap_or_else(|e| panic!("{}: {s}: {e}", c.id));
        }
    }
}

#[test]
fn every_claim_has_one_expectation_with_its_rule() {
    let expected = expectations().unwrap();
    assert_eq!(expected.len(), registry().len());
    for c in registry() {
        let e = expected.iter().find(|e| e.id == c.id).unwrap();
        assert_eq!(e.rule, c.rule.name(), "{}", c.id);
        assert!(!e.reason.trim().is_empty(), "{}", c.id);
    }
}

mod chain {
    mod numerics;
}
mod reading;
mod recorded;
