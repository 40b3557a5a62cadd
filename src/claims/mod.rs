//! The claims of the paper as checks (DESIGN.md section 5): a registry in which each claim is
//! data (id, paper labels, figure, the paper's words, kind, rule, scenes) plus one check
//! function.
//!
//! A check returns an [`Outcome`]: measured value, reference, error, tolerance, verdict and
//! details (structured and text; numeric claims also their integrator rtol and the stability
//! figure of [`crate::prec::stability`]). A claim that fails is an `Ok` outcome with verdict
//! [`Verdict::Fails`]; `Err` means the harness broke (a formula rejected a point inside its
//! domain, a run did not complete, an observable was not determined).
//!
//! The expected verdicts live in `verification/claims.toml` ([`expectations`]), written before
//! each claim was first measured; the verdicts this version of the harness measures, each with
//! the reason it was recorded, in `verification/verdicts.toml` ([`recorded`]). [`run_claims`]
//! runs the registry in parallel (rayon; the numbers do not depend on the number of threads)
//! and [`ClaimReport`] is one row of the JSON of `decochain verify --json` (DESIGN.md section
//! 6).
//!
//! Groups: [`identity`] (formula against formula), [`exact`] (exact against exact),
//! [`three_grain`] (Sec. III A against the exact three- and five-grain dynamics), [`errata`]
//! (printed special cases of Sec. V A), and `chain_checks` (the long chains of Sec. V, measured
//! by [`chain`]).

pub mod errata;
pub mod exact;
pub mod identity;
mod measure;
pub mod reading;
pub mod recorded;
pub mod three_grain;

pub mod chain;
mod chain_checks;

pub use measure::{numeric_outcome, Numeric};

use crate::identities::IdentityError;
use crate::prec::{Rule, Stability, Verdict, RULE_NAMES};
use crate::scene::SceneError;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// How much of each sweep to run. `Quick` changes only the number of points on curves no
/// verdict depends on: every verdict-deciding number is computed the same way in both modes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// Every point.
    Full,
    /// Fewer points on curves no verdict depends on.
    Quick,
}

impl Mode {
    /// True for [`Mode::Quick`].
    pub fn quick(self) -> bool {
        self == Mode::Quick
    }
}

/// The kind of a claim.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Kind {
    /// One formula of the paper checks another.
    Identity,
    /// A number or statement checked against the exact integrator.
    Numeric,
    /// An approximation of the paper checked against the exact integrator.
    Approximation,
}

/// A figure of the paper: its LaTeX label and printed number.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Figure {
    /// The `\label` (`figure2`).
    pub label: &'static str,
    /// The printed number (`Fig. 3`).
    pub printed: &'static str,
}

/// The check function of a claim.
pub type Check = fn(&Mode) -> Result<Outcome, ClaimError>;

/// A claim: data plus one check function.
#[derive(Clone, Copy)]
pub struct Claim {
    /// The id (a contract, DESIGN.md section 5).
    pub id: &'static str,
    /// The paper labels it concerns.
    pub labels: &'static [&'static str],
    /// The figure, if the claim is about one.
    pub figure: Option<Figure>,
    /// The paper's words, quoted.
    pub words: &'static str,
    /// Identity, numeric or approximation.
    pub kind: Kind,
    /// The verdict rule.
    pub rule: Rule,
    /// The embedded scenes it runs (names of [`crate::scene::SCENES`]).
    pub scenes: &'static [&'static str],
    /// The check.
    pub check: Check,
}

/// Details of an outcome: a text for the table and report, and structured data.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Details {
    /// One or a few sentences a reviewer with the paper open can read.
    pub text: String,
    /// Everything measured, structured.
    pub data: serde_json::Value,
    /// The integrator's rtol (numeric claims).
    pub rtol: Option<f64>,
    /// The stability figure (numeric claims).
    pub stability: Option<Stability>,
    /// `unstable` when the stability figure says so (DESIGN.md section 5).
    pub unstable: bool,
}

/// What a check measured.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Outcome {
    /// The measured value the verdict depends on.
    pub measured: f64,
    /// What it is compared with.
    pub reference: f64,
    /// The discrepancy the rule grades.
    pub error: f64,
    /// The rule's bound.
    pub tolerance: f64,
    /// The verdict.
    pub verdict: Verdict,
    /// Details.
    pub details: Details,
}

/// The harness broke (not: the claim failed).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ClaimError {
    /// A long-chain measurement failed.
    #[error(transparent)]
    Chain(#[from] chain::ChainClaimError),
    /// A scene could not be built or run.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// An identity check rejected a point inside its domain.
    #[error(transparent)]
    Identity(#[from] IdentityError),
    /// A measurement could not be made (a run stopped on a failure, an observable missing).
    #[error("measurement: {0}")]
    Measurement(String),
    /// `verification/claims.toml` is malformed or incomplete.
    #[error("claims.toml: {0}")]
    Expectations(String),
    /// `verification/quantities.toml` is malformed.
    #[error("quantities.toml: {0}")]
    Quantities(String),
    /// A file of recorded verdicts is malformed, or a verdict could not be recorded.
    #[error("verdicts.toml: {0}")]
    Recorded(String),
}

macro_rules! from_via_measurement {
    ($($t:ty),*) => {$(
        impl From<$t> for ClaimError {
            fn from(e: $t) -> Self {
                ClaimError::Measurement(e.to_string())
            }
        }
    )*};
}
from_via_measurement!(
    crate::effective::EffectiveError,
    crate::bca::BcaError,
    crate::chain::ChainError,
    crate::integrate::IntegrateError,
    crate::integrate::SystemError,
    crate::observe::ObserveError,
    crate::quadrature::QuadratureError
);

/// The paper's figures as DESIGN.md's table numbers them.
pub mod figures {
    use super::Figure;
    /// Fig. 1 (figure0).
    pub const FIGURE0: Figure = Figure {
        label: "figure0",
        printed: "Fig. 1",
    };
    /// Fig. 2 (figure1).
    pub const FIGURE1: Figure = Figure {
        label: "figure1",
        printed: "Fig. 2",
    };
    /// Fig. 3 (figure2).
    pub const FIGURE2: Figure = Figure {
        label: "figure2",
        printed: "Fig. 3",
    };
    /// Fig. 5 (figure3).
    pub const FIGURE3: Figure = Figure {
        label: "figure3",
        printed: "Fig. 5",
    };
    /// Fig. 6 (figure4).
    pub const FIGURE4: Figure = Figure {
        label: "figure4",
        printed: "Fig. 6",
    };
    /// Fig. 8 (figure6).
    pub const FIGURE6: Figure = Figure {
        label: "figure6",
        printed: "Fig. 8",
    };
    /// Fig. 9 (error).
    pub const ERROR: Figure = Figure {
        label: "error",
        printed: "Fig. 9",
    };
    /// Fig. 11 (figure7).
    pub const FIGURE7: Figure = Figure {
        label: "figure7",
        printed: "Fig. 11",
    };
    /// Fig. 12 (figure8).
    pub const FIGURE8: Figure = Figure {
        label: "figure8",
        printed: "Fig. 12",
    };
}

/// Every claim: the exact-agreement, three-grain, identity, long-chain and errata groups.
pub fn registry() -> Vec<Claim> {
    let mut claims = Vec::new();
    claims.extend(exact::CLAIMS.iter().copied());
    claims.extend(three_grain::CLAIMS.iter().copied());
    claims.extend(identity::CLAIMS.iter().copied());
    claims.extend(chain_checks::CLAIMS.iter().copied());
    claims.extend(errata::CLAIMS.iter().copied());
    claims
}

/// A claim by id.
pub fn find(id: &str) -> Option<Claim> {
    registry().into_iter().find(|c| c.id == id)
}

/// One expectation of `verification/claims.toml`.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Expectation {
    /// The claim id.
    pub id: String,
    /// The expected verdict.
    pub expected: Verdict,
    /// The rule's name (one of [`RULE_NAMES`]).
    pub rule: String,
    /// Why.
    pub reason: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ExpectationsFile {
    claim: Vec<Expectation>,
}

/// The text of `verification/claims.toml`, embedded.
pub const CLAIMS_TOML: &str = include_str!("../../verification/claims.toml");

/// The expectations of `verification/claims.toml`.
///
/// # Errors
/// [`ClaimError::Expectations`] if the file does not parse, repeats an id, or names an unknown
/// rule.
pub fn expectations() -> Result<Vec<Expectation>, ClaimError> {
    let file: ExpectationsFile =
        toml::from_str(CLAIMS_TOML).map_err(|e| ClaimError::Expectations(e.to_string()))?;
    for (i, e) in file.claim.iter().enumerate() {
        if file.claim[..i].iter().any(|o| o.id == e.id) {
            return Err(ClaimError::Expectations(format!("id {} repeated", e.id)));
        }
        if !RULE_NAMES.contains(&e.rule.as_str()) {
            return Err(ClaimError::Expectations(format!(
                "{}: rule {} unknown, allowed: {}",
                e.id,
                e.rule,
                RULE_NAMES.join(", ")
            )));
        }
    }
    Ok(file.claim)
}

/// One row of `decochain verify --json` (DESIGN.md section 6).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ClaimReport {
    /// The id.
    pub id: &'static str,
    /// The paper labels.
    pub labels: &'static [&'static str],
    /// The figure.
    pub figure: Option<Figure>,
    /// The kind.
    pub kind: Kind,
    /// The rule's name.
    pub rule: String,
    /// The verdict, or `error` when the harness broke.
    pub verdict: String,
    /// The verdict of claims.toml.
    pub expected_verdict: String,
    /// The verdict recorded for this version of the harness (verdicts.toml); null when none is.
    pub recorded_verdict: Option<String>,
    /// The measured value (null on error).
    pub measured: Option<f64>,
    /// The reference (null on error).
    pub reference: Option<f64>,
    /// The graded error (null on error).
    pub error: Option<f64>,
    /// The rule's bound (null on error).
    pub tolerance: Option<f64>,
    /// The details (on error: the error message as text).
    pub details: serde_json::Value,
    /// The stability figure of the graded number, as the check measured it (also in
    /// `details`, where the JSON carries it).
    #[serde(skip)]
    pub stability: Option<Stability>,
    /// The row in words: what was measured, its unit, the rule's thresholds, the uncertainty.
    pub reading: Option<reading::Reading>,
}

impl ClaimReport {
    /// True when the verdict is the expected one.
    pub fn as_expected(&self) -> bool {
        self.verdict == self.expected_verdict
    }

    /// True when the verdict is the recorded one (never for a harness error).
    pub fn as_recorded(&self) -> bool {
        self.recorded_verdict.as_deref() == Some(self.verdict.as_str())
    }
}

/// Sets the recorded verdict of each of `reports` from `recorded` (none where it has none).
pub fn apply_recorded(reports: &mut [ClaimReport], recorded: &[recorded::Recorded]) {
    for r in reports {
        r.recorded_verdict = recorded::verdict_of(recorded, r.id).map(str::to_string);
    }
}

fn report(claim: &Claim, expected: &str, result: Result<Outcome, ClaimError>) -> ClaimReport {
    let base = ClaimReport {
        id: claim.id,
        labels: claim.labels,
        figure: claim.figure,
        kind: claim.kind,
        rule: claim.rule.name(),
        verdict: "error".into(),
        expected_verdict: expected.into(),
        recorded_verdict: None,
        measured: None,
        reference: None,
        error: None,
        tolerance: None,
        details: serde_json::json!({ "text": "" }),
        stability: None,
        reading: None,
    };
    match result {
        Ok(o) => ClaimReport {
            verdict: o.verdict.name().into(),
            measured: Some(o.measured),
            reference: Some(o.reference),
            error: Some(o.error),
            tolerance: Some(o.tolerance),
            details: serde_json::to_value(&o.details)
                .unwrap_or_else(|e| serde_json::json!({ "text": e.to_string() })),
            stability: o.details.stability,
            ..base
        },
        Err(e) => ClaimReport {
            details: serde_json::json!({ "text": format!("harness error: {e}") }),
            ..base
        },
    }
}

/// Runs `claims` in parallel (on the current rayon pool) and reports each against its
/// expectation and its verdict recorded in the embedded verdicts.toml, in the order given.
/// `progress` is called once per finished claim.
///
/// # Errors
/// [`ClaimError::Expectations`] if claims.toml is malformed or lacks one of `claims`;
/// [`ClaimError::Recorded`] if the embedded verdicts.toml is malformed.
pub fn run_claims(
    claims: &[Claim],
    mode: Mode,
    progress: &(dyn Fn(&str) + Sync),
) -> Result<Vec<ClaimReport>, ClaimError> {
    let expected = expectations()?;
    let recorded = recorded::embedded()?;
    let expected_of = |id: &str| {
        expected
            .iter()
            .find(|e| e.id == id)
            .map(|e| e.expected.name())
            .ok_or_else(|| ClaimError::Expectations(format!("no expectation for {id}")))
    };
    for c in claims {
        let e = expected.iter().find(|e| e.id == c.id);
        match e {
            None => {
                return Err(ClaimError::Expectations(format!(
                    "no expectation for {}",
                    c.id
                )))
            }
            Some(e) if e.rule != c.rule.name() => {
                return Err(ClaimError::Expectations(format!(
                    "{}: rule {} in claims.toml, {} in the registry",
                    c.id,
                    e.rule,
                    c.rule.name()
                )))
            }
            _ => {}
        }
    }
    let mut reports = claims
        .par_iter()
        .map(|c| {
            let expected = expected_of(c.id)?;
            let result = (c.check)(&mode);
            progress(c.id);
            Ok(report(c, expected, result))
        })
        .collect::<Result<Vec<_>, ClaimError>>()?;
    apply_recorded(&mut reports, &recorded);
    let quantities = reading::quantities().map_err(ClaimError::Quantities)?;
    for r in &mut reports {
        r.reading = quantities
            .iter()
            .find(|q| q.id == r.id)
            .map(|q| reading::reading(r, q));
    }
    Ok(reports)
}

/// A short text of the measured value against the reference, for the table.
pub fn summary(r: &ClaimReport) -> String {
    match (r.measured, r.reference, &r.reading) {
        (Some(m), Some(x), Some(reading)) => {
            format!("{} vs {}", reading.unit.show(m), reading.unit.show(x))
        }
        (Some(m), Some(x), None) => format!("{} vs {}", short(m), short(x)),
        _ => "-".into(),
    }
}

/// One paragraph per claim: what its row measured, in words with units, the rule's thresholds
/// and the uncertainty ([`reading`]).
pub fn readings(reports: &[ClaimReport]) -> String {
    reports
        .iter()
        .map(|r| {
            let text = r
                .reading
                .as_ref()
                .map_or_else(|| r.details["text"].to_string(), |g| g.text.clone());
            format!("- {}: {text}\n", r.id)
        })
        .collect()
}

/// `x` in four significant digits; a quantity the measurement did not find (NaN) in words.
fn short(x: f64) -> String {
    if x.is_nan() {
        "not found".into()
    } else if x == 0.0 || (1e-3..1e4).contains(&x.abs()) {
        format!("{x:.4}")
    } else {
        format!("{x:.3e}")
    }
}

/// The table printed by `decochain verify`: id, labels (and figure), the measured verdict, the
/// verdict recorded for this version of the harness, the expectation written before measuring,
/// and measured vs reference; columns as wide as their widest cell.
pub fn table(reports: &[ClaimReport]) -> String {
    let header = [
        "id",
        "labels",
        "verdict",
        "recorded",
        "expected",
        "measured vs reference",
    ]
    .map(String::from);
    let rows: Vec<[String; 6]> = reports
        .iter()
        .map(|r| {
            let mut labels = r.labels.join(", ");
            if let Some(f) = r.figure {
                labels = format!("{labels}; {} ({})", f.printed, f.label);
            }
            let recorded = r.recorded_verdict.as_deref().unwrap_or("none");
            [
                r.id.to_string(),
                labels,
                r.verdict.clone(),
                recorded.to_string(),
                r.expected_verdict.clone(),
                summary(r),
            ]
        })
        .collect();
    let width = |c: usize| {
        rows.iter()
            .chain(std::iter::once(&header))
            .map(|r| r[c].chars().count())
            .max()
            .unwrap_or(0)
    };
    let widths: Vec<usize> = (0..header.len() - 1).map(width).collect();
    std::iter::once(&header)
        .chain(&rows)
        .map(|r| {
            let mut line: String = r[..widths.len()]
                .iter()
                .zip(&widths)
                .map(|(cell, &w)| format!("{cell:<w$}  "))
                .collect();
            line.push_str(&r[widths.len()]);
            line + "\n"
        })
        .collect()
}

/// One line: how many claims ran, how many measured the verdict recorded in `recorded_in` (the
/// others named), and how many differ from the expectation written before measuring.
pub fn summary_line(reports: &[ClaimReport], recorded_in: &str) -> String {
    let differ = |n: usize| if n == 1 { "differs" } else { "differ" };
    let off: Vec<String> = reports
        .iter()
        .filter(|r| !r.as_recorded())
        .map(|r| {
            format!(
                "{} (measured {}, recorded {})",
                r.id,
                r.verdict,
                r.recorded_verdict.as_deref().unwrap_or("none")
            )
        })
        .collect();
    let recorded = if off.is_empty() {
        format!("all {} as recorded in {recorded_in}", reports.len())
    } else {
        format!(
            "{} {} from the verdict recorded in {recorded_in}: {}",
            off.len(),
            differ(off.len()),
            off.join(", ")
        )
    };
    let unexpected = reports.iter().filter(|r| !r.as_expected()).count();
    let claims = if reports.len() == 1 {
        "claim"
    } else {
        "claims"
    };
    format!(
        "{} {claims}: {recorded}; {unexpected} {} from the expectation written before measuring \
         (verification/claims.toml).",
        reports.len(),
        differ(unexpected)
    )
}

/// The JSON of `decochain verify --json`: `{ "claims": [ ... ] }`.
pub fn json(reports: &[ClaimReport]) -> Result<String, serde_json::Error> {
    serde_json::to_string_pretty(&serde_json::json!({ "claims": reports })).map(|s| s + "\n")
}
