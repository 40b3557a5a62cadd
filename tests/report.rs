//! `decochain report`: what it writes, that it is reproducible, and that bad input writes
//! nothing.

use decochain::report::markdown::PAPER_FIGURES;
use decochain::report::{self, Contents, ReportOptions};
use std::fs;
use std::path::Path;
use std::process::{Command, Output};
use std::time::Instant;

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

/// Two `report --quick` runs (each runs every claim), at the same time, shared by the checks
/// below: the first through the library on one rayon thread (so the checks can compare
/// figures with the claims' outcomes), the second through the command line on the default
/// threads, into a folder that already holds a `performance.md` the report does not own. The
/// byte-identical check between them is then also one of thread independence.
fn checked_runs() -> (
    tempfile::TempDir,
    String,
    Contents,
    tempfile::TempDir,
    String,
) {
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let options = ReportOptions {
        out: a.path().to_path_buf(),
        quick: true,
        fail_at_figure: None,
    };
    fs::write(b.path().join("performance.md"), "bench output\n").unwrap();
    let (contents, mb) = std::thread::scope(|scope| {
        let cli = scope.spawn(|| report_into(b.path()));
        let one_thread = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let contents =
            one_thread.install(|| report::contents(&options).expect("the report computes"));
        (contents, cli.join().expect("the command-line report"))
    });
    report::write_contents(&options, &contents, Instant::now()).expect("the report writes");
    let ma = fs::read_to_string(a.path().join("REPORT.md")).unwrap();
    (a, ma, contents, b, mb)
}

/// The rows of a figure's CSV (`panel,series,style,x,y`; series names may be quoted).
fn csv_rows(dir: &Path, label: &str) -> Vec<(String, String, f64, f64)> {
    let text = fs::read_to_string(dir.join("figures").join(format!("{label}.csv"))).unwrap();
    text.lines()
        .skip(1)
        .map(|line| {
            let mut fields = Vec::new();
            let (mut field, mut quoted) = (String::new(), false);
            for ch in line.chars() {
                match ch {
                    '"' => quoted = !quoted,
                    ',' if !quoted => fields.push(std::mem::take(&mut field)),
                    _ => field.push(ch),
                }
            }
            fields.push(field);
            let num = |i: usize| fields[i].parse::<f64>().unwrap();
            (fields[1].clone(), fields[2].clone(), num(3), num(4))
        })
        .collect()
}

fn series(rows: &[(String, String, f64, f64)], name: &str) -> Vec<(f64, f64)> {
    rows.iter()
        .filter(|r| r.0 == name)
        .map(|r| (r.2, r.3))
        .collect()
}

fn claim_data<'a>(contents: &'a Contents, id: &str) -> &'a serde_json::Value {
    &contents
        .claims
        .iter()
        .find(|r| r.id == id)
        .unwrap_or_else(|| panic!("claim {id}"))
        .details["data"]
}

/// Fig. 8: the least-squares slope through each plotted exact series is the slope the claim
/// `arrival-linear` judged. Fig. 9: the marked crossings are the claim's, r1 first. Fig. 3:
/// the plotted omega_fit are the claim's.
fn figures_show_the_numbers_their_claims_judged(dir: &Path, contents: &Contents) {
    let rows = csv_rows(dir, "figure6");
    for fit in claim_data(contents, "arrival-linear").as_array().unwrap() {
        let r = fit["r"].as_f64().unwrap();
        let pts = series(&rows, &format!("exact, r = {r}"));
        let (k, t): (Vec<f64>, Vec<f64>) = pts.into_iter().unzip();
        let slope = decochain::numerics::line_fit(&k, &t).unwrap().slope;
        let judged = fit["fit"]["slope"].as_f64().unwrap();
        assert!(
            (slope - judged).abs() <= 1e-12 * judged,
            "r = {r}: {slope} vs {judged}"
        );
    }
    let rows = csv_rows(dir, "error");
    let marked = series(&rows, "refined 1% crossings (r1 first)");
    let sweep = claim_data(contents, "validity-limit");
    let crossings: Vec<f64> = sweep["crossings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["r"].as_f64().unwrap())
        .collect();
    assert_eq!(marked.iter().map(|p| p.0).collect::<Vec<_>>(), crossings);
    assert_eq!(Some(crossings[0]), sweep["r1"].as_f64());
    let rows = csv_rows(dir, "figure2");
    let plotted: Vec<f64> = series(&rows, "exact: omega_fit (constant 0.5, the paper's fit)")
        .iter()
        .map(|p| p.1)
        .collect();
    let judged: Vec<f64> = claim_data(contents, "frequency-vs-exact")
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["omega_fit"].as_f64().unwrap())
        .collect();
    assert_eq!(plotted, judged);
    // Figs. 11 and 12: the plotted exact curves are the claims' measured ones.
    let rows = csv_rows(dir, "figure7");
    for t in claim_data(contents, "tapered-amplitude")
        .as_array()
        .unwrap()
    {
        let s = t["taper"].as_f64().unwrap();
        let plotted: Vec<f64> = series(&rows, &format!("exact, S = {s}"))
            .iter()
            .map(|p| p.1)
            .collect();
        let judged: Vec<f64> = t["peak_exact"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        assert_eq!(plotted, judged, "S = {s}");
    }
    let rows = csv_rows(dir, "figure8");
    for c in claim_data(contents, "tapered-residence")["curves"]
        .as_array()
        .unwrap()
    {
        let r = c["r"].as_f64().unwrap();
        let plotted: Vec<f64> = series(&rows, &format!("exact, r = {r}"))
            .iter()
            .map(|p| p.1)
            .collect();
        let judged: Vec<f64> = c["t_exact"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        assert_eq!(plotted, judged, "r = {r}");
    }
}

/// Every series of a figure's CSV that has a name is named in its SVG's legend, and every
/// curve (solid or dashed line) of the paper's data figures has at least 20 finite points.
/// Exempt from the count, by what they are: markers of measured sweeps (Fig. 3 has one
/// point per small radius, 10 like the paper's), reference lines (two points), and the
/// figures beyond the paper whose series are ladders or runs (8 tolerances, 11 runs).
fn svg_and_csv_agree_and_curves_are_dense(dir: &Path) {
    let beyond = ["work-precision", "error-decomposition"];
    for entry in fs::read_dir(dir.join("figures")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "csv") {
            continue;
        }
        let label = path.file_stem().unwrap().to_string_lossy().into_owned();
        let text = fs::read_to_string(&path).unwrap();
        if !text.starts_with("panel,series,style,x,y") {
            continue; // schematics and heat maps: not series
        }
        let svg = fs::read_to_string(path.with_extension("svg")).unwrap();
        let rows = csv_rows(dir, &label);
        let mut names: Vec<(&str, &str)> =
            rows.iter().map(|r| (r.0.as_str(), r.1.as_str())).collect();
        names.sort();
        names.dedup();
        for (name, style) in names {
            if !name.is_empty() {
                let escaped = name.replace('&', "&amp;").replace('\'', "&apos;");
                assert!(
                    svg.contains(&escaped),
                    "{label}: series {name:?} not in the SVG"
                );
            }
            let curve = style == "Solid" || style == "Dashed";
            if curve && !beyond.contains(&label.as_str()) {
                let finite = rows
                    .iter()
                    .filter(|r| r.0 == name && r.1 == style && r.2.is_finite() && r.3.is_finite())
                    .count();
                assert!(finite >= 20, "{label}: {name:?} has {finite} finite points");
            }
        }
    }
}

/// A report that fails half way (one figure made to fail on purpose, after others were
/// staged) leaves the previous report as it was and no staging folder.
fn a_failed_report_leaves_the_old_one(dir: &Path, contents: &Contents) {
    let before = fs::read(dir.join("REPORT.md")).unwrap();
    let figure = fs::read(dir.join("figures").join("figure3.svg")).unwrap();
    let failing = ReportOptions {
        out: dir.to_path_buf(),
        quick: true,
        fail_at_figure: Some("figure4".into()),
    };
    let err = report::write_contents(&failing, contents, Instant::now())
        .expect_err("the injected failure");
    assert!(err.to_string().contains("figure4"), "{err}");
    assert_eq!(fs::read(dir.join("REPORT.md")).unwrap(), before);
    assert_eq!(
        fs::read(dir.join("figures").join("figure3.svg")).unwrap(),
        figure
    );
    let leftovers = fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().starts_with('.'))
        .count();
    assert_eq!(leftovers, 0);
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
        "figure6",
        "error",
        "figure7",
        "figure8",
        "schematic1",
        "schematic2",
        "schematic3",
        "validity-map-taper",
        "validity-map-exponent",
        "error-decomposition",
        "work-precision",
        "energy-error",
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

/// The report a reviewer reads has no debug text, no printed non-numbers, no tracker numbers.
fn reads_as_prose(md: &str) {
    let faults = crate::common::reviewer_text_faults(md);
    assert!(faults.is_empty(), "REPORT.md:\n{}", faults.join("\n"));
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
    let (a, ma, contents, b, mb) = checked_runs();
    names_every_paper_figure_and_writes_each_drawn_one_with_its_data(a.path(), &ma);
    figures_show_the_numbers_their_claims_judged(a.path(), &contents);
    svg_and_csv_agree_and_curves_are_dense(a.path());
    lists_every_claim_with_a_verdict(&ma);
    reads_as_prose(&ma);
    byte_identical_but_for_volatile_lines(a.path(), &ma, b.path(), &mb);
    keeps_files_it_does_not_own(b.path(), &mb);
    a_failed_report_leaves_the_old_one(b.path(), &contents);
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
