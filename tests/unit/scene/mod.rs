use decochain::scene::*;

#[test]
fn every_scene_file_is_embedded_and_resolves() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/verification/scenes");
    let mut on_disk: Vec<String> = ["", "hard/"]
        .iter()
        .flat_map(|sub| {
            std::fs::read_dir(format!("{dir}/{sub}"))
                .unwrap()
                .filter_map(move |e| {
                    let name = e.unwrap().file_name().into_string().unwrap();
                    name.strip_suffix(".toml").map(|n| format!("{sub}{n}"))
                })
        })
        .collect();
    on_disk.sort();
    let mut embedded: Vec<String> = SCENES
        .iter()
        .chain(HARD_SCENES)
        .map(|(n, _)| n.to_string())
        .collect();
    embedded.sort();
    assert_eq!(on_disk, embedded);
    for (name, _) in SCENES.iter().chain(HARD_SCENES) {
        let scene = Scene::named(name).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(scene.description.is_some(), "{name} has no description");
    }
}

#[test]
fn canonical_scene_is_the_reference_scene() {
    let s = Scene::named("canonical").unwrap();
    assert_eq!(s.chain.len(), 99);
    assert_eq!(s.settings.method.rtol(), Some(1e-10));
    assert_eq!(s.settings.until, decochain::integrate::Until::Time(100.0));
}

#[test]
fn every_parameter_documents_unit_and_default() {
    let params = parameters();
    assert!(params.len() >= 24);
    for p in params {
        for word in ["Unit:", "Default:", "Allowed:"] {
            assert!(
                p.doc.contains(word),
                "{}.{} lacks {word}: {}",
                p.table,
                p.key,
                p.doc
            );
        }
    }
}

#[test]
fn unknown_field_is_rejected_with_its_line() {
    let e = SceneFile::parse("t", "[chain]\nkind = \"decorated\"\nbogus = 1\n").unwrap_err();
    match e {
        SceneError::Toml { line, key, .. } => {
            assert_eq!(line, 3);
            assert_eq!(key.as_deref(), Some("chain.bogus"));
        }
        other => panic!("{other}"),
    }
}

#[test]
fn observable_known_needs_early_quantities() {
    let text = "[observe]\nuntil = \"observable_known\"\nquantities = [\"peak_velocity\"]\n";
    let e = SceneFile::parse("t", text)
        .unwrap()
        .resolve("t")
        .unwrap_err();
    assert_eq!(e, SceneError::ObservableNeverKnown);
}

#[test]
fn dt_is_checked_against_the_method_after_the_tolerances() {
    let resolve = |integrator: &str| {
        let text = format!("[integrator]\n{integrator}\n");
        SceneFile::parse("t", &text).unwrap().resolve("t")
    };
    let e = resolve("dt = 1e-3").unwrap_err();
    assert_eq!(e, SceneError::DtWithDop853);
    let e = resolve("rtol = 2.0\ndt = 1e-3").unwrap_err();
    assert_eq!(e.to_string(), "rtol: 2, allowed: 0 < rtol < 1");
    let e = resolve("method = \"verlet\"").unwrap_err();
    assert_eq!(e, SceneError::VerletWithoutDt);
    let s = resolve("method = \"verlet\"\ndt = 1e-3").unwrap();
    assert_eq!(
        s.settings.method,
        decochain::integrate::Method::Verlet { dt: 1e-3 }
    );
}

#[test]
fn effective_scene_simulates_large_granules() {
    let text = "[chain]\nkind = \"decorated\"\nlarge = 5\neffective = true\n";
    let s = SceneFile::parse("t", text).unwrap().resolve("t").unwrap();
    assert_eq!(s.kinds().len(), 5);
    assert_eq!(s.radii(), &[1.0; 5]);
}

mod file;
