//! `decochain verify`: every claim measured against the verdict recorded for this version of
//! the harness (exit 0 when all agree, 1 when one differs or cannot be measured, 2 on bad
//! input), and `--record`, the only way a recorded verdict changes.

use super::{check_target, CliError, VerifyArgs};
use crate::claims::{self, recorded, Claim, ClaimReport, Mode};
use crate::output::{self, OutputError};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};

/// Runs `verify`, or records verdicts with `--record`.
pub(super) fn verify(args: &VerifyArgs) -> Result<(), CliError> {
    if let Some(path) = &args.json {
        check_target("json", path)?;
    }
    if args.record.is_empty() {
        check(args)
    } else {
        record(args)
    }
}

/// Measures the selected claims and compares each with its recorded verdict.
fn check(args: &VerifyArgs) -> Result<(), CliError> {
    let recorded = match &args.recorded {
        Some(path) => read_recorded(path)?,
        None => recorded::embedded()?,
    };
    let selected = select("claim", &args.claim)?;
    let mut reports = measure(&selected, args.quick)?;
    claims::apply_recorded(&mut reports, &recorded);
    let source = args
        .recorded
        .as_deref()
        .unwrap_or(Path::new(recorded::VERDICTS_PATH))
        .display()
        .to_string();
    let summary = claims::summary_line(&reports, &source);
    println!(
        "{}{summary}\n\nWhat each row measured:\n{}",
        claims::table(&reports),
        claims::readings(&reports)
    );
    write_json(args.json.as_deref(), &reports)?;
    if reports.iter().all(ClaimReport::as_recorded) {
        return Ok(());
    }
    Err(CliError::Unrecorded(summary))
}

/// Measures the claims of `--record` and writes their verdicts, with `--reason`, into the
/// recorded verdicts (atomically; nothing is written when a claim cannot be measured).
fn record(args: &VerifyArgs) -> Result<(), CliError> {
    let reason = args.reason.as_deref().unwrap_or("");
    if reason.trim().is_empty() {
        return Err(CliError::VerifyInput {
            field: "reason",
            value: format!("{reason:?}"),
            reason: "is empty".into(),
            allowed: "why the verdicts are recorded".into(),
        });
    }
    let path = args
        .recorded
        .clone()
        .unwrap_or_else(|| PathBuf::from(recorded::VERDICTS_PATH));
    let previous = read_recorded(&path)?;
    let selected = select("record", &args.record)?;
    let reports = measure(&selected, args.quick)?;
    let order: Vec<&str> = claims::registry().iter().map(|c| c.id).collect();
    let text = recorded::record(&previous, &reports, reason, &order)?;
    output::write_atomic("recorded", &path, &text)?;
    let mut shown = reports;
    claims::apply_recorded(&mut shown, &recorded::parse(&text)?);
    let summary = claims::summary_line(&shown, &path.display().to_string());
    println!("{}{summary}", claims::table(&shown));
    write_json(args.json.as_deref(), &shown)?;
    eprintln!(
        "decochain: recorded {} verdict(s) in {}",
        shown.len(),
        path.display()
    );
    Ok(())
}

/// The recorded verdicts of the file at `path`; bad input (status 2) when it cannot be read or
/// parsed.
fn read_recorded(path: &Path) -> Result<Vec<recorded::Recorded>, CliError> {
    let bad = |reason: String| CliError::VerifyInput {
        field: "recorded",
        value: path.display().to_string(),
        reason,
        allowed: "a verdicts file as verification/verdicts.toml (run from the checkout's root)"
            .into(),
    };
    let text = std::fs::read_to_string(path).map_err(|e| bad(e.to_string()))?;
    recorded::parse(&text).map_err(|e| bad(e.to_string()))
}

/// The claims named in `ids` (every claim when empty or `all`), in the registry's order.
fn select(field: &'static str, ids: &[String]) -> Result<Vec<Claim>, CliError> {
    let registry = claims::registry();
    if ids.is_empty() || ids.iter().any(|i| i == "all") {
        return Ok(registry);
    }
    if let Some(unknown) = ids.iter().find(|i| !registry.iter().any(|c| c.id == *i)) {
        return Err(CliError::VerifyInput {
            field,
            value: unknown.clone(),
            reason: "no such claim".into(),
            allowed: format!(
                "all, or ids of {}",
                registry.iter().map(|c| c.id).collect::<Vec<_>>().join(", ")
            ),
        });
    }
    Ok(registry
        .into_iter()
        .filter(|c| ids.iter().any(|i| i == c.id))
        .collect())
}

/// Runs `claims` in parallel, with a progress bar on a terminal.
fn measure(claims: &[Claim], quick: bool) -> Result<Vec<ClaimReport>, CliError> {
    let bar = std::io::stderr().is_terminal().then(|| {
        let bar = ProgressBar::new(claims.len() as u64);
        if let Ok(style) = ProgressStyle::with_template("{bar:40} {pos}/{len} claims {msg}") {
            bar.set_style(style);
        }
        bar
    });
    let mode = if quick { Mode::Quick } else { Mode::Full };
    let reports = claims::run_claims(claims, mode, &|id| {
        if let Some(bar) = &bar {
            bar.inc(1);
            bar.set_message(id.to_string());
        }
    })?;
    if let Some(bar) = &bar {
        bar.finish_and_clear();
    }
    Ok(reports)
}

/// Writes the claims JSON to `path` (atomically; `-` is stdout).
fn write_json(path: Option<&Path>, reports: &[ClaimReport]) -> Result<(), CliError> {
    let Some(path) = path else {
        return Ok(());
    };
    let text = claims::json(reports).map_err(|e| CliError::Json(e.to_string()))?;
    if path == Path::new("-") {
        return std::io::stdout()
            .lock()
            .write_all(text.as_bytes())
            .map_err(|source| {
                OutputError::Write {
                    what: "json",
                    path: path.to_path_buf(),
                    source,
                }
                .into()
            });
    }
    output::write_atomic("json", path, &text)?;
    Ok(())
}
