//! The verdicts this version of the harness measures, recorded in `verification/verdicts.toml`.
//!
//! Two files say what a claim's verdict should be, and they answer different questions.
//! `verification/claims.toml` holds the expectations written before each claim was first
//! measured: where a measurement disagrees with it, that is a finding about the paper, reported
//! and kept. `verification/verdicts.toml` holds what the harness measured when it was last
//! reviewed, each verdict with the reason it was recorded: where a measurement disagrees with
//! it, the harness no longer reproduces its own findings, which is a regression. `decochain
//! verify` exits 0 exactly when every verdict is its recorded one.
//!
//! A recorded verdict changes only through `decochain verify --record ID --reason TEXT`, which
//! measures the claim and stores the verdict it finds with the reason beside it, so that the
//! change is reviewed in the diff like any data.

use super::{ClaimError, ClaimReport};
use crate::prec::Verdict;
use serde::{Deserialize, Serialize};

/// The text of `verification/verdicts.toml`, embedded.
pub const VERDICTS_TOML: &str = include_str!("../../verification/verdicts.toml");

/// The path of the recorded verdicts in a checkout, relative to its root.
pub const VERDICTS_PATH: &str = "verification/verdicts.toml";

/// The comment that opens the file; kept when the file is rewritten.
#[doc(hidden)]
pub const HEADER: &str = "\
# The verdict each claim measures with this version of the harness, and why it was recorded.
# `decochain verify` exits 0 when every measured verdict is the one below, 1 when one differs.
# The expectations written before measuring are verification/claims.toml, which this file
# does not replace: where the two differ, the paper's claim was found not to hold as expected.
# Changed only by `decochain verify --record ID --reason TEXT`, which measures the claim.
";

/// One recorded verdict.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Recorded {
    /// The claim id.
    pub id: String,
    /// The verdict the harness measured.
    pub verdict: Verdict,
    /// Why it was recorded (what was measured, what changed).
    pub reason: String,
}

#[derive(Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct RecordedFile {
    claim: Vec<Recorded>,
}

/// The recorded verdicts of `text` (the contents of a `verdicts.toml`).
///
/// # Errors
/// [`ClaimError::Recorded`] if the text does not parse, repeats an id, or has an empty reason.
pub fn parse(text: &str) -> Result<Vec<Recorded>, ClaimError> {
    let file: RecordedFile =
        toml::from_str(text).map_err(|e| ClaimError::Recorded(e.to_string()))?;
    for (i, r) in file.claim.iter().enumerate() {
        if file.claim[..i].iter().any(|o| o.id == r.id) {
            return Err(ClaimError::Recorded(format!("id {} repeated", r.id)));
        }
        if r.reason.trim().is_empty() {
            return Err(ClaimError::Recorded(format!(
                "{}: reason is empty, allowed: why the verdict was recorded",
                r.id
            )));
        }
    }
    Ok(file.claim)
}

/// The recorded verdicts embedded in this build.
///
/// # Errors
/// As [`parse`].
pub fn embedded() -> Result<Vec<Recorded>, ClaimError> {
    parse(VERDICTS_TOML)
}

/// The recorded verdict of claim `id`, by name, or `None` when none is recorded.
pub fn verdict_of<'a>(recorded: &'a [Recorded], id: &str) -> Option<&'a str> {
    recorded
        .iter()
        .find(|r| r.id == id)
        .map(|r| r.verdict.name())
}

/// `recorded` with the measured verdicts of `reports` recorded for `reason`, in the registry's
/// order of `order` (ids not in it keep their place at the end), as the text of the file.
///
/// # Errors
/// [`ClaimError::Recorded`] if a report is a harness error (no verdict to record) or the
/// reason is empty; [`ClaimError::Recorded`] also if serialization fails.
pub fn record(
    recorded: &[Recorded],
    reports: &[ClaimReport],
    reason: &str,
    order: &[&str],
) -> Result<String, ClaimError> {
    if reason.trim().is_empty() {
        return Err(ClaimError::Recorded(
            "reason is empty, allowed: why the verdict is recorded".into(),
        ));
    }
    let mut claims = recorded.to_vec();
    for r in reports {
        let verdict = Verdict::from_name(&r.verdict).ok_or_else(|| {
            ClaimError::Recorded(format!(
                "{}: not measured ({}), nothing recorded",
                r.id, r.details["text"]
            ))
        })?;
        let entry = Recorded {
            id: r.id.to_string(),
            verdict,
            reason: reason.trim().to_string(),
        };
        match claims.iter_mut().find(|c| c.id == r.id) {
            Some(c) => *c = entry,
            None => claims.push(entry),
        }
    }
    let rank = |id: &str| order.iter().position(|o| *o == id).unwrap_or(order.len());
    claims.sort_by_key(|c| rank(&c.id));
    let body = toml::to_string(&RecordedFile { claim: claims })
        .map_err(|e| ClaimError::Recorded(e.to_string()))?;
    Ok(format!("{HEADER}\n{body}"))
}
