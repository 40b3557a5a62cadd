use decochain::scene::*;

#[test]
fn locate_finds_table_and_key() {
    let text = "description = \"x\"\n[chain]\nkind = \"foo\"\n";
    let offset = text.find("\"foo\"").unwrap();
    assert_eq!(locate(text, offset), (3, Some("chain.kind".to_string())));
    assert_eq!(locate(text, 2), (1, Some("description".to_string())));
}

#[test]
fn grains_parse() {
    assert_eq!("large".parse::<GrainsSpec>(), Ok(GrainsSpec::Large));
    assert_eq!(
        "1, 5,10".parse::<GrainsSpec>(),
        Ok(GrainsSpec::List(vec![1, 5, 10]))
    );
    assert!("1,x".parse::<GrainsSpec>().is_err());
}

#[test]
fn kind_flag_drops_inapplicable_file_values() {
    let file = SceneFile {
        chain: ChainSection {
            kind: Some(ChainKind::Decorated),
            large: Some(50),
            small_radius: Some(0.3),
            ..Default::default()
        },
        ..Default::default()
    };
    let flags = Overrides {
        chain: ChainSection {
            kind: Some(ChainKind::Monodisperse),
            ..Default::default()
        },
        ..Default::default()
    };
    let merged = file.overridden_by(&flags);
    assert_eq!(merged.chain.large, Some(50));
    assert_eq!(merged.chain.small_radius, None);
}

#[test]
fn t_end_flag_means_until_time() {
    let file = SceneFile {
        observe: ObserveSection {
            until: Some(UntilName::Disintegrated),
            ..Default::default()
        },
        ..Default::default()
    };
    let flags = Overrides {
        observe: ObserveSection {
            t_end: Some(5.0),
            ..Default::default()
        },
        ..Default::default()
    };
    assert_eq!(
        file.overridden_by(&flags).observe.until,
        Some(UntilName::Time)
    );
}
