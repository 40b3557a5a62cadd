use decochain::output::*;
use decochain::scene::GranuleRecord;
use std::fs;

#[test]
fn atomic_write_replaces_and_leaves_no_temporary() {
    let dir = std::env::temp_dir().join(format!("decochain-out-{}", std::process::id()));
    fs::create_dir_all(&dir).unwrap();
    let target = dir.join("a.json");
    write_atomic("json", &target, "one").unwrap();
    write_atomic("json", &target, "two").unwrap();
    assert_eq!(fs::read_to_string(&target).unwrap(), "two");
    let names: Vec<_> = fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names.len(), 1, "{names:?}");
    // A target in a missing directory: an error, nothing written anywhere.
    assert!(write_atomic("json", &dir.join("no/such/b.json"), "x").is_err());
    fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn csv_writes_nulls_as_empty_fields() {
    let row = GranuleRecord {
        index: 2,
        kind: decochain::chain::Kind::Small,
        large_index: None,
        radius: 0.3,
        mass: 0.027,
        peak_velocity: Some(0.5),
        peak_time: None,
        arrival_time: None,
        residence_time: None,
        final_velocity: Some(-0.25),
        si: None,
    };
    let csv = granules_csv(&[row]);
    assert_eq!(csv.lines().nth(1), Some("2,small,,0.3,0.027,0.5,,,,-0.25"));
}
