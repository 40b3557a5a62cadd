//! Each claim's row in words: what was measured, with its unit; what it is compared with; the
//! thresholds of the rule that decided the verdict; and how far the graded number moves when
//! the integrator's tolerance is divided by ten.
//!
//! What each claim measures is data, `verification/quantities.toml` (read from the check
//! functions, one entry per claim); the thresholds come from the rule and the tolerance of
//! the outcome ([`crate::prec`]), the uncertainty from its stability figure, so that no
//! number is written twice.

use super::ClaimReport;
use serde::{Deserialize, Serialize};

/// The text of `verification/quantities.toml`, embedded.
pub const QUANTITIES_TOML: &str = include_str!("../../verification/quantities.toml");

/// The unit of a measured quantity, which sets how its numbers are written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
pub enum Unit {
    /// A relative difference: written in percent, or in powers of ten below 0.001%.
    #[serde(rename = "fraction")]
    Fraction,
    /// A number already in percent; differences of it are percentage points.
    #[serde(rename = "percent")]
    Percent,
    /// A ratio of radii.
    #[serde(rename = "size ratio")]
    SizeRatio,
}

impl Unit {
    /// `x` in this unit, three significant digits; a quantity not found (NaN) in words.
    pub fn show(self, x: f64) -> String {
        if x.is_nan() {
            return "not found".into();
        }
        match self {
            Unit::Fraction if x == 0.0 => "0".into(),
            Unit::Fraction if x.abs() >= 1e-5 => format!("{}%", significant(100.0 * x)),
            Unit::Fraction => format!("{x:.2e}"),
            Unit::Percent => format!("{}%", significant(x)),
            Unit::SizeRatio => significant(x),
        }
    }

    /// A difference `x` of two numbers in this unit (what a rule grades).
    pub fn show_difference(self, x: f64) -> String {
        match self {
            Unit::Percent if x.is_finite() => format!("{} percentage points", significant(x)),
            _ => self.show(x),
        }
    }
}

/// `x` with three significant digits, without an exponent between 1e-4 and 1e5.
#[doc(hidden)]
pub fn significant(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let magnitude = x.abs().log10().floor();
    if !(-4.0..5.0).contains(&magnitude) {
        return format!("{x:.2e}");
    }
    let decimals = (2.0 - magnitude).max(0.0) as usize;
    format!("{x:.decimals$}")
}

/// What one claim measures, as `verification/quantities.toml` describes it.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Quantity {
    /// The claim id.
    pub id: String,
    /// What the measured number is, in words.
    pub quantity: String,
    /// Its unit.
    pub unit: Unit,
    /// What it is compared with, in words (the paper's number where it gives one).
    pub reference: String,
    /// What the rule grades ("measured itself", or a difference from the paper's number), and
    /// any further condition of the verdict.
    pub graded: String,
    /// What a measurement that finds nothing means, and the verdict it then gets; empty when
    /// the measurement always finds its quantity.
    pub none_case: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct QuantitiesFile {
    claim: Vec<Quantity>,
}

/// The quantities of `verification/quantities.toml`.
///
/// # Errors
/// The parse error, as text.
pub fn quantities() -> Result<Vec<Quantity>, String> {
    toml::from_str::<QuantitiesFile>(QUANTITIES_TOML)
        .map(|f| f.claim)
        .map_err(|e| e.to_string())
}

/// A claim's row in words (the `reading` of `decochain verify --json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Reading {
    /// What was measured.
    pub quantity: String,
    /// Its unit.
    pub unit: Unit,
    /// The measured value in its unit (`not found` when the measurement found nothing).
    pub value: String,
    /// What it is compared with.
    pub reference: String,
    /// The rule and its thresholds, in the unit of what it grades.
    pub rule: String,
    /// How far the graded number moves from the integrator's rtol to rtol/10, or why there is
    /// no such figure.
    pub uncertainty: String,
    /// All of it in one paragraph.
    pub text: String,
}

/// The thresholds of rule `rule` (a name of [`crate::prec::RULE_NAMES`]) with bound
/// `tolerance`, in words, in the unit of the graded number.
fn thresholds(rule: &str, tolerance: f64, unit: Unit) -> String {
    let t = unit.show_difference(tolerance);
    let twice = unit.show_difference(2.0 * tolerance);
    match rule {
        "paper-number" => format!(
            "holds within {t} of the paper's number, approximate within {twice}, fails beyond"
        ),
        "exact-agreement" => format!("holds at most {t} (two exact computations), fails beyond"),
        "identity" => format!("holds at most {t} (the identity's tolerance), fails beyond"),
        "erratum" => format!(
            "holds at most {t}; beyond, an erratum when the exact dynamics side with the \
             specialized formula"
        ),
        words => format!(
            "holds at most {t}, approximate at most {twice}, fails beyond (the bound of the \
             paper's word \"{}\")",
            words.trim_start_matches("words-")
        ),
    }
}

/// The uncertainty of a report's graded number, from its stability figure.
fn uncertainty(r: &ClaimReport, unit: Unit) -> String {
    match r.stability {
        Some(s) => {
            let mut text = format!(
                "the graded number moves by {} from rtol {:.0e} to {:.0e}",
                unit.show_difference(s.moved),
                s.rtol,
                s.rerun_rtol
            );
            if s.unstable {
                text.push_str(", more than 1% of its distance to the nearest threshold: unstable");
            }
            text
        }
        None => "no integrator tolerance enters the graded number (formulas at fixed and \
                 seeded random points, or exact runs compared with each other)"
            .into(),
    }
}

/// The row of report `r` in words, as `q` describes its quantity.
pub fn reading(r: &ClaimReport, q: &Quantity) -> Reading {
    let value = r.measured.map_or("not measured".into(), |m| q.unit.show(m));
    let rule = match r.tolerance {
        Some(t) => thresholds(&r.rule, t, q.unit),
        None => format!("rule {}", r.rule),
    };
    let uncertainty = uncertainty(r, q.unit);
    let found = r.measured.is_some_and(|m| !m.is_nan());
    // "what the rule grades; further conditions": the first part names the graded number
    // unless it is the measured value itself.
    let (what, further) = q.graded.split_once("; ").unwrap_or((&q.graded, ""));
    let on = if what == "measured itself" {
        String::new()
    } else {
        format!(" on {what}")
    };
    let further = if further.is_empty() {
        String::new()
    } else {
        format!("; {further}")
    };
    let decided = format!("Rule {}{on}: {rule}{further}.", r.rule);
    let text = if found || q.none_case.is_empty() {
        format!(
            "{}: {value}. Compared with {}. {decided} Uncertainty: {uncertainty}.",
            q.quantity, q.reference
        )
    } else {
        format!(
            "{}: not found: {}. Compared with {}. {decided}",
            q.quantity, q.none_case, q.reference
        )
    };
    Reading {
        quantity: q.quantity.clone(),
        unit: q.unit,
        value,
        reference: q.reference.clone(),
        rule,
        uncertainty,
        text,
    }
}
