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

/// A numeric array field of an object.
fn numbers(row: &Value, key: &str) -> Vec<f64> {
    row.get(key)
        .and_then(Value::as_array)
        .map(|a| a.iter().map(|x| x.as_f64().unwrap_or(f64::NAN)).collect())
        .unwrap_or_default()
}

fn number(row: &Value, key: &str) -> f64 {
    row.get(key).and_then(Value::as_f64).unwrap_or(f64::NAN)
}

/// Fig. 8 (figure6): arrival time against k for r = 0.1, 0.2, 0.3, 0.4, 20 < k < 50: exact
/// (symbols) and the BCA (dashed lines), from claim `arrival-linear`.
pub fn figure6(claims: &[ClaimReport]) -> Option<Figure> {
    let rows = data(claims, "arrival-linear")?.as_array()?;
    let mut panel = Panel::new("", "k (large index)", "arrival time t_k");
    for (c, row) in rows.iter().enumerate() {
        let r = number(row, "r");
        let k = numbers(row, "k");
        let keep = |ys: Vec<f64>| -> Vec<(f64, f64)> {
            points(&k, &ys)
                .into_iter()
                .filter(|(k, _)| *k > 20.0 && *k < 50.0)
                .collect()
        };
        panel = panel
            .with(Series::new(
                format!("exact, r = {r}"),
                Style::Points,
                c,
                keep(numbers(row, "arrival_exact")),
            ))
            .with(Series::new(
                format!("BCA, r = {r}"),
                Style::Dashed,
                c,
                keep(numbers(row, "arrival_bca")),
            ));
    }
    Some(Figure {
        label: "figure6".into(),
        printed: Some("Fig. 8".into()),
        caption: "arrival time of the pulse at large granule k, N = 50".into(),
        panels: vec![panel],
    })
}

/// Fig. 9 (error): the average amplitude difference (%) against r, the 1% line, and the
/// refined crossings (r1 first), from claim `validity-limit`.
pub fn error(claims: &[ClaimReport]) -> Option<Figure> {
    let sweep = data(claims, "validity-limit")?;
    let curve = sweep.get("curve")?.as_array()?;
    let r = column(curve, "r");
    let mut panel = Panel::new("", "r", "average amplitude difference (%)")
        .with(Series::new(
            "exact vs effective (mean over large granules)",
            Style::Solid,
            0,
            points(&r, &column(curve, "mean_percent")),
        ))
        .with(Series::new(
            "median over granules",
            Style::Dashed,
            1,
            points(&r, &column(curve, "median_percent")),
        ))
        .with(Series::new(
            "mean without the first and last two",
            Style::Dashed,
            2,
            points(&r, &column(curve, "trimmed_mean_percent")),
        ));
    let (lo, hi) = (r.first().copied()?, r.last().copied()?);
    let threshold = number(sweep, "threshold_percent");
    panel = panel.with(Series::new(
        format!("{threshold}% line"),
        Style::Reference,
        6,
        vec![(lo, threshold), (hi, threshold)],
    ));
    let crossings: Vec<(f64, f64)> = sweep
        .get("crossings")
        .and_then(Value::as_array)
        .map(|cs| cs.iter().map(|c| (number(c, "r"), threshold)).collect())
        .unwrap_or_default();
    panel = panel.with(Series::new(
        "refined 1% crossings (r1 first)",
        Style::Points,
        3,
        crossings,
    ));
    Some(Figure {
        label: "error".into(),
        printed: Some("Fig. 9".into()),
        caption: "exact vs effective dynamics, decorated chain N = 50".into(),
        panels: vec![panel],
    })
}

/// Fig. 11 (figure7): peak amplitude against k in tapered chains S = 0.002, 0.004, 0.006,
/// r = 0.3: exact (solid) and BCA (dashed), from claim `tapered-amplitude`.
pub fn figure7(claims: &[ClaimReport]) -> Option<Figure> {
    let rows = data(claims, "tapered-amplitude")?.as_array()?;
    let mut panel = Panel::new("", "k (large index)", "pulse amplitude (peak velocity)");
    for (c, row) in rows.iter().enumerate() {
        let s = number(row, "taper");
        let k = numbers(row, "k");
        panel = panel
            .with(Series::new(
                format!("exact, S = {s}"),
                Style::Solid,
                c,
                points(&k, &numbers(row, "peak_exact")),
            ))
            .with(Series::new(
                format!("BCA, S = {s}"),
                Style::Dashed,
                c,
                points(&k, &numbers(row, "peak_bca")),
            ));
    }
    Some(Figure {
        label: "figure7".into(),
        printed: Some("Fig. 11".into()),
        caption: "tapered decorated chains, r = 0.3, N = 50".into(),
        panels: vec![panel],
    })
}

/// Fig. 12 (figure8): residence time T_k against k, S = 0.01: r = 0.1, 0.2, 0.3 in the first
/// panel, r = 0.4 (the paper's inset) in the second; exact solid, BCA dashed; from claim
/// `tapered-residence`.
pub fn figure8(claims: &[ClaimReport]) -> Option<Figure> {
    let curves = data(claims, "tapered-residence")?
        .get("curves")?
        .as_array()?;
    let mut main = Panel::new("r = 0.1, 0.2, 0.3", "k (large index)", "residence time T_k");
    let mut inset = Panel::new(
        "r = 0.4 (the paper's inset)",
        "k (large index)",
        "residence time T_k",
    );
    for (c, row) in curves.iter().enumerate() {
        let r = number(row, "r");
        let k = numbers(row, "k");
        let exact = Series::new(
            format!("exact, r = {r}"),
            Style::Solid,
            c,
            points(&k, &numbers(row, "t_exact")),
        );
        let bca = Series::new(
            format!("BCA, r = {r}"),
            Style::Dashed,
            c,
            points(&k, &numbers(row, "t_bca")),
        );
        let panel = if (r - 0.4).abs() < 1e-9 {
            &mut inset
        } else {
            &mut main
        };
        panel.series.push(exact);
        panel.series.push(bca);
    }
    Some(Figure {
        label: "figure8".into(),
        printed: Some("Fig. 12".into()),
        caption: "residence time, tapered decorated chain, S = 0.01, N = 50".into(),
        panels: vec![main, inset],
    })
}
