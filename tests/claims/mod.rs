//! The claims through the library and the command line: every verdict is its expectation in
//! `verification/claims.toml` (or, for a measured discrepancy, the verdict pinned in
//! `tests/data/claims-measured.toml`), quick and full agree, the numbers do not depend on the
//! number of rayon threads, and `verification/errata.md` is generated from the outcomes.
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

#[test]
fn every_verdict_is_its_expectation_or_a_pinned_discrepancy() {
    let pins = pinned();
    let mut unexpected = Vec::new();
    for r in full() {
        assert_ne!(
            r.verdict, "error",
            "{}: harness error: {}",
            r.id, r.details["text"]
        );
        let pin = pins.iter().find(|p| p.id == r.id);
        match pin {
            Some(p) if p.discrepancy => {
                assert_eq!(
                    r.verdict, p.verdict,
                    "{}: measured verdict changed from the pinned discrepancy",
                    r.id
                );
                assert_ne!(
                    r.verdict, r.expected_verdict,
                    "{}: now as expected; remove its discrepancy pin",
                    r.id
                );
                unexpected.push(r.id);
            }
            _ => assert_eq!(
                r.verdict, r.expected_verdict,
                "{}: verdict differs from verification/claims.toml: {}",
                r.id, r.details["text"]
            ),
        }
    }
    // Every pinned discrepancy is a claim that ran.
    for p in pins.iter().filter(|p| p.discrepancy) {
        assert!(unexpected.contains(&p.id.as_str()), "{} did not run", p.id);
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
            "measured",
            "reference",
            "error",
            "tolerance",
            "details",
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

/// `decochain verify --json FILE` on a pipe: the table on stdout, no progress bar, the JSON
/// written atomically with every claim, and exit status 1 exactly when some verdict differs
/// from its expectation (the pinned discrepancies, or the long-chain claims without their
/// measurements).
#[test]
fn verify_command_writes_the_json_and_exits_1_on_unexpected_verdicts() {
    let run = quick_cli();
    let rows = run.rows();
    assert_eq!(rows.len(), claims::registry().len());
    let unexpected = rows
        .iter()
        .filter(|r| r["verdict"] != r["expected_verdict"])
        .count();
    let expected_status = if unexpected == 0 { 0 } else { 1 };
    assert_eq!(run.status, Some(expected_status), "{}", run.stderr);
    for r in rows {
        assert!(
            run.stdout.contains(r["id"].as_str().unwrap()),
            "table lacks {}",
            r["id"]
        );
    }
    assert!(
        run.stderr.lines().count() <= 1,
        "not quiet off a terminal: {}",
        run.stderr
    );
    assert_eq!(run.entries, 1, "temporary files left beside the JSON");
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
