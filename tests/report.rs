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

/// Two full `report --quick` runs (each runs every claim), shared by the checks below: the
/// second into a folder that already holds a `performance.md` the report does not own.
fn checked_runs() -> (tempfile::TempDir, String, tempfile::TempDir, String) {
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    fs::write(b.path().join("performance.md"), "bench output\n").unwrap();
    let (ma, mb) = (report_into(a.path()), report_into(b.path()));
    (a, ma, b, mb)
}

fn names_every_paper_figure_and_writes_each_drawn_one_with_its_data(dir: &Path, md: &str) {
    for (label, printed, _) in PAPER_FIGURES {
        assert!(
            md.contains(&format!("## {printed} ({label})")),
            "section for {printed} ({label})"
        );
        let svg = dir.join("figures").join(format!("{label}.svg"));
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
        "figure2",
        "figure3",
        "figure4",
        "schematic1",
        "schematic2",
        "schematic3",
    ] {
        assert!(
            dir.join("figures").join(format!("{drawn}.svg")).exists(),
            "{drawn}"
        );
    }
    let leftovers: Vec<_> = fs::read_dir(dir)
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

fn lists_every_claim_with_a_verdict(md: &str) {
    for claim in decochain::claims::registry() {
        let row = md
            .lines()
            .find(|l| l.starts_with(&format!("| `{}` |", claim.id)))
            .unwrap_or_else(|| panic!("claims table row for {}", claim.id));
        assert!(
            ["**holds**", "**approximate**", "**erratum**", "**fails**"]
                .iter()
                .any(|v| row.contains(v)),
            "{}: {row}",
            claim.id
        );
    }
    assert!(md.contains("## Errata"));
}

fn byte_identical_but_for_volatile_lines(a: &Path, ma: &str, b: &Path, mb: &str) {
    assert_eq!(without_volatile(ma), without_volatile(mb).replace(
        "Wall-time measurements: [performance.md](performance.md).",
        "Wall-time measurements (`decochain bench`, [performance.md](performance.md)): not generated yet.",
    ));
    for f in fs::read_dir(a.join("figures")).unwrap() {
        let name = f.unwrap().file_name();
        let fa = fs::read(a.join("figures").join(&name)).unwrap();
        let fb = fs::read(b.join("figures").join(&name)).unwrap();
        assert!(fa == fb, "{name:?} differs between runs");
    }
}

fn keeps_files_it_does_not_own(dir: &Path, md: &str) {
    assert_eq!(
        fs::read_to_string(dir.join("performance.md")).unwrap(),
        "bench output\n"
    );
    assert!(md.contains("Wall-time measurements: [performance.md](performance.md)."));
}

#[test]
fn report_is_complete_reproducible_and_leaves_other_files_alone() {
    let (a, ma, b, mb) = checked_runs();
    names_every_paper_figure_and_writes_each_drawn_one_with_its_data(a.path(), &ma);
    lists_every_claim_with_a_verdict(&ma);
    byte_identical_but_for_volatile_lines(a.path(), &ma, b.path(), &mb);
    keeps_files_it_does_not_own(b.path(), &mb);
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
