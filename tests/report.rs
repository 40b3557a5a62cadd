//! `decochain report`: what it writes, that it is reproducible, and that bad input writes
//! nothing.

use decochain::report::markdown::PAPER_FIGURES;
use std::fs;
use std::path::Path;
use std::process::{Command, Output};

fn decochain(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_decochain"))
        .args(args)
        .output()
        .expect("the decochain binary runs")
}

fn report_into(dir: &Path) -> String {
    let out = decochain(&["report", "--quick", "--out", dir.to_str().unwrap()]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    fs::read_to_string(dir.join("REPORT.md")).expect("REPORT.md is written")
}

fn without_volatile(md: &str) -> String {
    md.lines()
        .filter(|l| !l.contains("<!-- volatile -->"))
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn report_names_every_paper_figure_and_writes_each_drawn_one_with_its_data() {
    let dir = tempfile::tempdir().unwrap();
    let md = report_into(dir.path());
    for (label, printed, _) in PAPER_FIGURES {
        assert!(
            md.contains(&format!("## {printed} ({label})")),
            "section for {printed} ({label})"
        );
        let svg = dir.path().join("figures").join(format!("{label}.svg"));
        if md.contains(&format!("(figures/{label}.svg)")) {
            let text = fs::read_to_string(&svg).expect("a linked figure exists");
            assert!(text.starts_with("<svg"), "{label}");
            assert!(
                text.contains(&format!("{printed} ({label})")),
                "{label} names itself"
            );
            assert!(text.len() < 2_000_000, "{label} stays under 2 MB");
            let csv = fs::read_to_string(svg.with_extension("csv")).expect("its data exists");
            assert!(csv.lines().count() > 1, "{label} data has rows");
        }
    }
    for drawn in [
        "figure0",
        "figure1",
        "figure3",
        "figure4",
        "schematic1",
        "schematic2",
        "schematic3",
    ] {
        assert!(
            dir.path()
                .join("figures")
                .join(format!("{drawn}.svg"))
                .exists(),
            "{drawn}"
        );
    }
    let leftovers: Vec<_> = fs::read_dir(dir.path())
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect();
    assert!(
        leftovers.is_empty(),
        "no staging folder left: {leftovers:?}"
    );
}

#[test]
fn report_is_byte_identical_between_runs_but_for_volatile_lines() {
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let (ma, mb) = (report_into(a.path()), report_into(b.path()));
    assert_eq!(without_volatile(&ma), without_volatile(&mb));
    for f in fs::read_dir(a.path().join("figures")).unwrap() {
        let name = f.unwrap().file_name();
        let fa = fs::read(a.path().join("figures").join(&name)).unwrap();
        let fb = fs::read(b.path().join("figures").join(&name)).unwrap();
        assert!(fa == fb, "{name:?} differs between runs");
    }
}

#[test]
fn report_keeps_files_it_does_not_own() {
    let dir = tempfile::tempdir().unwrap();
    fs::write(dir.path().join("performance.md"), "bench output\n").unwrap();
    let md = report_into(dir.path());
    assert_eq!(
        fs::read_to_string(dir.path().join("performance.md")).unwrap(),
        "bench output\n"
    );
    assert!(md.contains("[performance.md](performance.md)"));
    assert!(!md.contains("performance.md)): not generated yet"));
}

#[test]
fn report_into_a_file_is_bad_input_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("not-a-dir");
    fs::write(&file, "x").unwrap();
    let out = decochain(&["report", "--out", file.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(stderr.contains("out"), "{stderr}");
    assert_eq!(fs::read_to_string(&file).unwrap(), "x");
    assert_eq!(fs::read_dir(dir.path()).unwrap().count(), 1);
}
