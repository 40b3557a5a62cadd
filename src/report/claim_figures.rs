//! The paper's figures drawn from the claims' measurements (`details.data` of each outcome),
//! so that a figure shows exactly the numbers its claim judged.

use super::plot::{Figure, Panel, Series, Style};
use super::ReportError;
use crate::claims::ClaimReport;
use serde_json::Value;

/// The `data` of claim `id`, if it was measured.
fn data<'a>(claims: &'a [ClaimReport], id: &str) -> Option<&'a Value> {
    claims
        .iter()
        .find(|r| r.id == id && r.verdict != "error")
        .and_then(|r| r.details.get("data"))
}

/// Field `key` of every object of an array, as numbers.
fn column(rows: &[Value], key: &str) -> Vec<f64> {
    rows.iter()
        .map(|row| row.get(key).and_then(Value::as_f64).unwrap_or(f64::NAN))
        .collect()
}

fn points(x: &[f64], y: &[f64]) -> Vec<(f64, f64)> {
    x.iter().copied().zip(y.iter().copied()).collect()
}

/// Small radii of the dense `freq-1` curve.
const CURVE_POINTS: usize = 60;

/// Fig. 3 (figure2): the small granule's angular frequency against r: the exact dynamics'
/// omega_fit, omega_mean and omega_max as separate point series (claim `frequency-vs-exact`)
/// and the `freq-1` curve, 2 pi f.
///
/// # Errors
/// [`ReportError`] outside the formulas' domains. `None` when the claim was not measured.
pub fn figure2(claims: &[ClaimReport]) -> Result<Option<Figure>, ReportError> {
    let Some(rows) = data(claims, "frequency-vs-exact").and_then(Value::as_array) else {
        return Ok(None);
    };
    let r = column(rows, "r");
    let (lo, hi) = r
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
    let curve = (0..CURVE_POINTS)
        .map(|i| {
            let x = lo + (hi - lo) * i as f64 / (CURVE_POINTS - 1) as f64;
            Ok((x, crate::claims::three_grain::freq1_angular(x, 2.5)?))
        })
        .collect::<Result<Vec<_>, crate::claims::ClaimError>>()?;
    let mut panel = Panel::new("", "r", "omega");
    for (c, (key, name)) in [
        (
            "omega_fit",
            "exact: omega_fit (constant 0.5, the paper's fit)",
        ),
        ("omega_mean", "exact: omega_mean (mean period)"),
        ("omega_max", "exact: omega_max (shortest half period)"),
    ]
    .into_iter()
    .enumerate()
    {
        panel = panel.with(Series::new(
            name,
            Style::Points,
            c,
            points(&r, &column(rows, key)),
        ));
    }
    panel = panel.with(Series::new("freq-1: 2 pi f (BCA)", Style::Dashed, 6, curve));
    Ok(Some(Figure {
        label: "figure2".into(),
        printed: Some("Fig. 3".into()),
        caption: "small-granule angular frequency, three-grain chain, n = 5/2".into(),
        panels: vec![panel],
    }))
}
