//! `verification/beyond.toml`: the expectations of the families beyond the paper, written
//! before they were measured, and their comparison with what was measured.

use super::families::{Family, FamilyKind, ReductionKind};
use super::BeyondError;
use serde::Deserialize;

/// The file, embedded (the report reads no file at run time).
pub const BEYOND_TOML: &str = include_str!("../../verification/beyond.toml");

/// One family's expectations (the file's comment says what each field means).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Expectation {
    /// The family's id.
    pub id: String,
    /// Sweeps: the largest r up to which the row-sum reduction holds (absent: none).
    pub largest_r_row_sum: Option<f64>,
    /// Sweeps: the same for the full-matrix reduction.
    pub largest_r_full_matrix: Option<f64>,
    /// Other families: the worst `beyond-validity` verdict, row-sum.
    pub validity_row_sum: Option<String>,
    /// Other families: the same, full matrix.
    pub validity_full_matrix: Option<String>,
    /// `row-sum`, `full-matrix` or `mixed`.
    pub closer: String,
    /// The worst `beyond-arrival` verdict.
    pub arrival: String,
    /// What the expectation rests on.
    pub reason: String,
}

/// Every family's expectations.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Expectations {
    /// In file order.
    pub family: Vec<Expectation>,
}

/// One expected and measured value of a family.
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    /// What is compared (a field name of beyond.toml).
    pub quantity: &'static str,
    /// As written before measuring.
    pub expected: String,
    /// As measured.
    pub measured: String,
}

impl Comparison {
    /// Whether the measurement came out as expected.
    pub fn as_expected(&self) -> bool {
        self.expected == self.measured
    }
}

fn radius_text(r: Option<f64>) -> String {
    r.map_or_else(|| "none".into(), |r| format!("{r}"))
}

impl Expectations {
    /// The embedded file.
    ///
    /// # Errors
    /// [`BeyondError::Expectations`] when it does not parse.
    pub fn embedded() -> Result<Self, BeyondError> {
        toml::from_str(BEYOND_TOML).map_err(|e| BeyondError::Expectations {
            reason: e.to_string(),
        })
    }

    /// The expectations of family `id`.
    ///
    /// # Errors
    /// [`BeyondError::Expectations`] when the file has none.
    pub fn of(&self, id: &str) -> Result<&Expectation, BeyondError> {
        self.family
            .iter()
            .find(|e| e.id == id)
            .ok_or_else(|| BeyondError::Expectations {
                reason: format!("no [[family]] with id = {id:?}"),
            })
    }

    /// Each expected value of `family` beside the measured one.
    ///
    /// # Errors
    /// [`BeyondError::Expectations`] when the file has no entry for the family, or misses a
    /// field its kind needs.
    pub fn compare(&self, family: &Family) -> Result<Vec<Comparison>, BeyondError> {
        let e = self.of(&family.id)?;
        let needed = |v: &Option<String>, field: &str| {
            v.clone().ok_or_else(|| BeyondError::Expectations {
                reason: format!("family {}: {field} missing", family.id),
            })
        };
        let row = family.measure(ReductionKind::RowSum);
        let full = family.measure(ReductionKind::FullMatrix);
        let mut rows = match family.kind {
            FamilyKind::Sweep { .. } => vec![
                Comparison {
                    quantity: "largest_r_row_sum",
                    expected: radius_text(e.largest_r_row_sum),
                    measured: radius_text(row.largest_r()),
                },
                Comparison {
                    quantity: "largest_r_full_matrix",
                    expected: radius_text(e.largest_r_full_matrix),
                    measured: radius_text(full.largest_r()),
                },
            ],
            FamilyKind::Random | FamilyKind::Pattern => vec![
                Comparison {
                    quantity: "validity_row_sum",
                    expected: needed(&e.validity_row_sum, "validity_row_sum")?,
                    measured: row.worst().name().into(),
                },
                Comparison {
                    quantity: "validity_full_matrix",
                    expected: needed(&e.validity_full_matrix, "validity_full_matrix")?,
                    measured: full.worst().name().into(),
                },
            ],
        };
        rows.push(Comparison {
            quantity: "closer",
            expected: e.closer.clone(),
            measured: family.closer().into(),
        });
        rows.push(Comparison {
            quantity: "arrival",
            expected: e.arrival.clone(),
            measured: family.arrival().name().into(),
        });
        Ok(rows)
    }
}
