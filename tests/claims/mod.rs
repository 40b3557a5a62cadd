//! The claims through the library and the command line: every verdict is the one recorded in
//! `verification/verdicts.toml`, and differs from its expectation in `verification/claims.toml`
//! exactly for the discrepancies pinned in `tests/data/claims-measured.toml`; quick and full
//! agree, the numbers do not depend on the number of rayon threads, `verify` exits 0, 1 or 2 as
//! its contract says, and `verification/errata.md` is generated from the outcomes.
//!
//! Two runs of every claim serve every test of this module (the chain measurements of
//! [`chain`] included): the full run through the library on two threads, and
//! `decochain verify --quick --json` on one thread.

mod chain;

use decochain::claims::{self, ClaimReport, Mode};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::sync::OnceLock;

/// Relative tolerance of the pinned headline numbers: the runs are deterministic, so the pins
/// move only when the code does; 1e-9 leaves room for a different libm.
const PIN_RTOL: f64 = 1e-9;

/// The full run through the library on two threads, shared by the tests.
fn full() -> &'static [ClaimReport] {
    static FULL: OnceLock<Vec<ClaimReport>> = OnceLock::new();
    FULL.get_or_init(|| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .expect("thread pool");
        pool.install(|| claims::run_claims(&claims::registry(), Mode::Full, &|_| {}))
            .expect("claims.toml covers the registry")
    })
}

/// One run of `decochain verify --quick --json FILE` on one rayon thread, off a terminal.
struct QuickCli {
    status: Option<i32>,
    stdout: String,
    stderr: String,
    json: serde_json::Value,
    /// Entries of the JSON's folder after the run (1: no temporary file left).
    entries: usize,
}

impl QuickCli {
    fn rows(&self) -> &[serde_json::Value] {
        self.json["claims"].as_array().expect("claims array")
    }

    /// The structured data of claim `id`.
    fn data(&self, id: &str) -> &serde_json::Value {
        data_of(self.rows(), id)
    }
}

fn quick_cli() -> &'static QuickCli {
    static QUICK: OnceLock<QuickCli> = OnceLock::new();
    QUICK.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let json = dir.path().join("v.json");
        let output = std::process::Command::new(env!("CARGO_BIN_EXE_decochain"))
            .env("RAYON_NUM_THREADS", "1")
            .args(["verify", "--quick", "--json"])
            .arg(&json)
            .output()
            .unwrap();
        let text = std::fs::read_to_string(&json).expect("verify wrote its JSON");
        QuickCli {
            status: output.status.code(),
            stdout: String::from_utf8_lossy(&output.stdout).into_owned(),
            stderr: String::from_utf8_lossy(&output.stderr).into_owned(),
            json: serde_json::from_str(&text).unwrap(),
            entries: std::fs::read_dir(dir.path()).unwrap().count(),
        }
    })
}

/// The `details.data` of claim `id` among JSON rows.
fn data_of<'a>(rows: &'a [serde_json::Value], id: &str) -> &'a serde_json::Value {
    let row = rows
        .iter()
        .find(|r| r["id"] == id)
        .unwrap_or_else(|| panic!("no claim {id}"));
    &row["details"]["data"]
}

/// The structured data of claim `id` in the full run, as JSON.
fn full_data(id: &str) -> serde_json::Value {
    let row = full().iter().find(|r| r.id == id).expect("claim ran");
    row.details["data"].clone()
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Pinned {
    id: String,
    verdict: String,
    measured: f64,
    #[serde(default)]
    discrepancy: bool,
}

#[derive(Deserialize)]
struct PinnedFile {
    claim: Vec<Pinned>,
}

fn pinned() -> Vec<Pinned> {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/claims-measured.toml"
    );
    let text = std::fs::read_to_string(path).expect("tests/data/claims-measured.toml is missing");
    toml::from_str::<PinnedFile>(&text)
        .expect("claims-measured.toml parses")
        .claim
}

/// Every claim measures the verdict recorded for this version of the harness
/// (verification/verdicts.toml), and the claims whose verdict differs from the expectation
/// written before measuring are exactly the discrepancies pinned in claims-measured.toml.
#[test]
fn every_verdict_is_its_recorded_verdict_and_the_discrepancies_are_pinned() {
    let pins = pinned();
    for r in full() {
        assert_ne!(
            r.verdict, "error",
            "{}: harness error: {}",
            r.id, r.details["text"]
        );
        assert!(
            r.as_recorded(),
            "{}: measured {}, recorded {:?}: {}",
            r.id,
            r.verdict,
            r.recorded_verdict,
            r.details["text"]
        );
        let pinned_discrepancy = pins.iter().any(|p| p.id == r.id && p.discrepancy);
        assert_eq!(
            !r.as_expected(),
            pinned_discrepancy,
            "{}: measured {}, expected {} (verification/claims.toml), pinned as a discrepancy: \
             {pinned_discrepancy}",
            r.id,
            r.verdict,
            r.expected_verdict
        );
    }
    for p in pins.iter().filter(|p| p.discrepancy) {
        assert!(full().iter().any(|r| r.id == p.id), "{} did not run", p.id);
    }
}

/// The expectations of verification/claims.toml were written before measuring and are never
/// edited: their verdicts are kept here, so that changing one fails a test.
#[test]
fn the_expectations_written_before_measuring_are_unchanged() {
    const EXPECTED: &[(&str, &str)] = &[
        ("rescaling", "holds"),
        ("xbar-equal", "holds"),
        ("xbar-weights", "holds"),
        ("linearized-frequency", "holds"),
        ("mass-3grain", "approximate"),
        ("mass-5grain", "holds"),
        ("bca-velocity", "holds"),
        ("reduced-mass", "holds"),
        ("energy-z", "holds"),
        ("gamma-closed-form", "holds"),
        ("max-force", "holds"),
        ("frequency-formula", "holds"),
        ("frequency-vs-exact", "holds"),
        ("small-amplitude", "holds"),
        ("effective-3grain", "holds"),
        ("small-energy", "holds"),
        ("effective-chain", "approximate"),
        ("arrival-linear", "holds"),
        ("validity-limit", "holds"),
        ("tapered-amplitude", "approximate"),
        ("tapered-residence", "holds"),
        ("tk-printed", "erratum"),
        ("interior-eom-printed", "erratum"),
        ("interiorrenmass", "holds"),
    ];
    let expectations = claims::expectations().unwrap();
    assert_eq!(expectations.len(), EXPECTED.len());
    for (id, verdict) in EXPECTED {
        let e = expectations
            .iter()
            .find(|e| e.id == *id)
            .unwrap_or_else(|| panic!("{id} missing from claims.toml"));
        assert_eq!(e.expected.name(), *verdict, "{id}: claims.toml edited");
    }
}

#[test]
fn headline_numbers_are_pinned() {
    for p in pinned() {
        let r = full()
            .iter()
            .find(|r| r.id == p.id)
            .unwrap_or_else(|| panic!("{} not in the registry", p.id));
        assert_eq!(r.verdict, p.verdict, "{}", p.id);
        let m = r.measured.expect("measured");
        // A claim without its quantity (no departure, say) measures NaN, pinned as nan.
        let both_nan = m.is_nan() && p.measured.is_nan();
        assert!(
            both_nan || (m - p.measured).abs() <= PIN_RTOL * p.measured.abs(),
            "{}: measured {m}, pinned {}",
            p.id,
            p.measured
        );
    }
}

#[test]
fn numeric_claims_record_rtol_and_stability() {
    for r in full() {
        let tolerance = r.tolerance.expect("tolerance");
        assert!(
            tolerance.is_finite() && tolerance > 0.0,
            "{}: {tolerance}",
            r.id
        );
        let kind = serde_json::to_value(r.kind).unwrap();
        if kind == "identity" {
            continue;
        }
        let d = &r.details;
        assert!(d["rtol"].as_f64().is_some_and(|x| x > 0.0), "{}", r.id);
        let s = &d["stability"];
        assert!(
            s["moved"].as_f64().is_some(),
            "{}: no stability figure",
            r.id
        );
        assert_eq!(d["unstable"], s["unstable"], "{}", r.id);
    }
}

/// The claims whose checks read the mode: `--quick` leaves out points of curves no verdict
/// depends on (`claims::chain::validity_limit`, `three_grain::frequency_vs_exact`), so their
/// details differ between the modes and their verdict-deciding numbers do not.
const MODE_DEPENDENT: [&str; 2] = ["validity-limit", "frequency-vs-exact"];

/// Stronger than the issue asks ("every claim whose full run takes under 10 s"): every claim,
/// however long its full run, gives the same verdict and the same numbers, bit for bit, in
/// quick mode on one thread (the command line) and in full mode on two (the library); every
/// claim but [`MODE_DEPENDENT`] the same details too. JSON floats round-trip exactly
/// (`serde_json`'s `float_roundtrip`).
#[test]
fn quick_on_one_thread_and_full_on_two_give_bit_identical_numbers() {
    let quick = quick_cli().rows();
    assert_eq!(quick.len(), full().len());
    for (q, f) in quick.iter().zip(full()) {
        let f = serde_json::to_value(f).unwrap();
        for field in [
            "id",
            "verdict",
            "measured",
            "reference",
            "error",
            "tolerance",
        ] {
            assert_eq!(q[field], f[field], "{}: {field}", f["id"]);
        }
        if !MODE_DEPENDENT.contains(&f["id"].as_str().unwrap()) {
            assert_eq!(q["details"], f["details"], "{}: details", f["id"]);
        }
    }
    let ids: Vec<&str> = full().iter().map(|r| r.id).collect();
    assert!(MODE_DEPENDENT.iter().all(|id| ids.contains(id)));
}

#[test]
fn verify_json_has_every_field_of_the_contract() {
    let text = claims::json(full()).unwrap();
    let json: serde_json::Value = serde_json::from_str(&text).unwrap();
    let rows = json["claims"].as_array().unwrap();
    assert_eq!(rows.len(), full().len());
    let mut ids = BTreeMap::new();
    for row in rows {
        for field in [
            "id",
            "labels",
            "figure",
            "kind",
            "rule",
            "verdict",
            "expected_verdict",
            "recorded_verdict",
            "measured",
            "reference",
            "error",
            "tolerance",
            "details",
            "reading",
        ] {
            assert!(row.get(field).is_some(), "{} lacks {field}", row["id"]);
        }
        *ids.entry(row["id"].as_str().unwrap().to_string())
            .or_insert(0) += 1;
    }
    assert!(ids.values().all(|&n| n == 1));
}

#[test]
fn errata_md_is_generated_from_the_outcomes() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/verification/errata.md");
    let generated = claims::errata::errata_markdown(full());
    assert!(generated.contains("## tk-printed"));
    assert!(generated.contains("## interior-eom-printed"));
    if std::env::var_os("DECOCHAIN_WRITE_ERRATA").is_some() {
        std::fs::write(path, &generated).expect("write errata.md");
    }
    let on_disk = std::fs::read_to_string(path).expect("verification/errata.md is missing");
    assert_eq!(
        on_disk, generated,
        "verification/errata.md drifted from the outcomes; regenerate with \
         DECOCHAIN_WRITE_ERRATA=1 cargo test --release --test suite claims::"
    );
}

/// `decochain verify --json FILE` on a pipe: the table on stdout with its summary line, no
/// progress bar, the JSON written atomically with every claim, and exit status 0: every claim
/// measures its recorded verdict, whether or not the paper's claim holds.
#[test]
fn verify_command_writes_the_json_and_exits_0_when_every_verdict_is_recorded() {
    let run = quick_cli();
    let rows = run.rows();
    assert_eq!(rows.len(), claims::registry().len());
    assert!(rows.iter().all(|r| r["verdict"] == r["recorded_verdict"]));
    assert_eq!(run.status, Some(0), "{}", run.stderr);
    for r in rows {
        assert!(
            run.stdout.contains(r["id"].as_str().unwrap()),
            "table lacks {}",
            r["id"]
        );
    }
    let unexpected = rows
        .iter()
        .filter(|r| r["verdict"] != r["expected_verdict"])
        .count();
    let summary = format!(
        "{n} claims: all {n} as recorded in verification/verdicts.toml; {unexpected} differ",
        n = rows.len()
    );
    assert!(run.stdout.contains(&summary), "{}", run.stdout);
    assert!(
        run.stderr.lines().count() <= 1,
        "not quiet off a terminal: {}",
        run.stderr
    );
    assert_eq!(run.entries, 1, "temporary files left beside the JSON");
}

/// What a reviewer reads (the table of `verify`, the committed REPORT.md, errata.md and
/// performance.md, each regenerated by its command) has no debug text, no printed
/// non-numbers and no tracker numbers.
#[test]
fn what_a_reviewer_reads_has_no_debug_text_and_no_tracker_numbers() {
    let root = env!("CARGO_MANIFEST_DIR");
    let mut faults = Vec::new();
    let files = [
        "reports/REPORT.md",
        "reports/performance.md",
        "verification/errata.md",
    ];
    for file in files {
        let text = std::fs::read_to_string(format!("{root}/{file}"))
            .unwrap_or_else(|e| panic!("{file}: {e}"));
        faults.extend(
            crate::common::reviewer_text_faults(&text)
                .into_iter()
                .map(|f| format!("{file}: {f}")),
        );
    }
    faults.extend(
        crate::common::reviewer_text_faults(&quick_cli().stdout)
            .into_iter()
            .map(|f| format!("verify: {f}")),
    );
    assert!(faults.is_empty(), "{}", faults.join("\n"));
}

/// Every row says in words what was measured, its value in its unit, what it is compared
/// with, the thresholds of its rule, and (for a measurement through the integrator) how far
/// the graded number moves at rtol/10; `verify` prints the same paragraph for each claim.
#[test]
fn every_row_says_what_was_measured_with_its_rule_and_uncertainty() {
    for r in full() {
        let g = r
            .reading
            .as_ref()
            .unwrap_or_else(|| panic!("{}: no reading", r.id));
        assert!(g.text.starts_with(&g.quantity), "{}: {}", r.id, g.text);
        assert!(g.text.contains(&format!("Rule {}", r.rule)), "{}", g.text);
        assert!(
            g.text.contains("holds"),
            "{}: no thresholds: {}",
            r.id,
            g.text
        );
        let found = r.measured.is_some_and(|m| !m.is_nan());
        if found {
            assert!(g.text.contains(&g.value), "{}", g.text);
        } else {
            assert!(g.text.contains("not found"), "{}", g.text);
        }
        if found && r.details.get("stability").is_some_and(|s| !s.is_null()) {
            assert!(g.text.contains("moves by"), "{}: {}", r.id, g.text);
        }
        assert!(
            quick_cli()
                .stdout
                .contains(&format!("- {}: {}", r.id, g.quantity)),
            "verify does not print the reading of {}",
            r.id
        );
    }
}

/// `decochain` with `args`, off a terminal: status, stdout, stderr.
fn decochain(args: &[&str]) -> (Option<i32>, String, String) {
    let output = std::process::Command::new(env!("CARGO_BIN_EXE_decochain"))
        .args(args)
        .output()
        .unwrap();
    (
        output.status.code(),
        String::from_utf8_lossy(&output.stdout).into_owned(),
        String::from_utf8_lossy(&output.stderr).into_owned(),
    )
}

/// A recorded verdict edited by hand makes `verify` exit 1 and name the claim, with what it
/// measured and what was recorded.
#[test]
fn verify_exits_1_and_names_the_claim_whose_recorded_verdict_was_edited() {
    let dir = tempfile::tempdir().unwrap();
    let edited = dir.path().join("verdicts.toml");
    let text = claims::recorded::VERDICTS_TOML.replacen(
        "id = \"mass-5grain\"\nverdict = \"holds\"",
        "id = \"mass-5grain\"\nverdict = \"fails\"",
        1,
    );
    assert_ne!(
        text,
        claims::recorded::VERDICTS_TOML,
        "mass-5grain is recorded as holds"
    );
    std::fs::write(&edited, text).unwrap();
    let path = edited.to_str().unwrap();
    let (status, stdout, stderr) = decochain(&[
        "verify",
        "--quick",
        "--claim",
        "mass-5grain,bca-velocity",
        "--recorded",
        path,
    ]);
    assert_eq!(status, Some(1), "{stderr}");
    assert!(
        stderr.contains("mass-5grain (measured holds, recorded fails)"),
        "{stderr}"
    );
    assert!(!stderr.contains("bca-velocity"), "{stderr}");
    assert!(
        stdout.contains("1 differs from the verdict recorded in"),
        "{stdout}"
    );
}

/// `--record` measures the claims and writes their verdicts with the reason into the file;
/// without a reason, with an unknown claim, or with `--claim` beside it, it is bad input and
/// the file is unchanged.
#[test]
fn record_writes_the_measured_verdict_with_its_reason() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("verdicts.toml");
    let stale = claims::recorded::VERDICTS_TOML.replacen(
        "id = \"bca-velocity\"\nverdict = \"holds\"",
        "id = \"bca-velocity\"\nverdict = \"fails\"",
        1,
    );
    std::fs::write(&file, &stale).unwrap();
    let path = file.to_str().unwrap();
    for bad in [
        vec!["verify", "--record", "bca-velocity", "--recorded", path],
        vec![
            "verify",
            "--record",
            "bca-velocity",
            "--reason",
            " ",
            "--recorded",
            path,
        ],
        vec![
            "verify",
            "--record",
            "no-such",
            "--reason",
            "r",
            "--recorded",
            path,
        ],
        vec![
            "verify",
            "--record",
            "bca-velocity",
            "--claim",
            "rescaling",
            "--reason",
            "r",
            "--recorded",
            path,
        ],
    ] {
        let (status, stdout, stderr) = decochain(&bad);
        assert_eq!(status, Some(2), "{bad:?}: {stderr}");
        assert_eq!(stderr.lines().count(), 1, "{stderr}");
        assert!(stderr.contains("allowed"), "{stderr}");
        assert!(stdout.is_empty());
        assert_eq!(std::fs::read_to_string(&file).unwrap(), stale);
    }
    let reason = "binary-1 measured against the exact two-body collision";
    let (status, _, stderr) = decochain(&[
        "verify",
        "--record",
        "bca-velocity",
        "--reason",
        reason,
        "--recorded",
        path,
    ]);
    assert_eq!(status, Some(0), "{stderr}");
    let recorded = claims::recorded::parse(&std::fs::read_to_string(&file).unwrap()).unwrap();
    let entry = recorded.iter().find(|r| r.id == "bca-velocity").unwrap();
    assert_eq!(entry.verdict.name(), "holds");
    assert_eq!(entry.reason, reason);
    let others = claims::recorded::embedded().unwrap();
    assert_eq!(recorded.len(), others.len());
    for (a, b) in recorded.iter().zip(&others) {
        assert_eq!(a.id, b.id, "order kept");
        if a.id != "bca-velocity" {
            assert_eq!(a, b, "{} changed", a.id);
        }
    }
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}

/// Bad input to `verify`: status 2, one line naming the flag, nothing run or written.
#[test]
fn verify_rejects_a_json_target_in_a_missing_directory() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("no/such/v.json");
    let output = std::process::Command::new(env!("CARGO_BIN_EXE_decochain"))
        .args(["verify", "--json"])
        .arg(&json)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(
        stderr.contains("json") && stderr.contains("allowed"),
        "{stderr}"
    );
    assert!(output.stdout.is_empty());
    let bad = std::process::Command::new(env!("CARGO_BIN_EXE_decochain"))
        .args(["verify", "--quick=maybe"])
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
}
