//! Beyond the paper: where the effective chain holds. The average amplitude difference (exact
//! decorated chain against its effective chain, paper start; the measure of Fig. 9) over the
//! plane of small radius r and taper S, and over r and the exponent n, as heat maps with the
//! 1% contour; and the error decomposition of the chain claims as a figure.

use super::heatmap::Heatmap;
use super::plot::{Figure, Panel, Series, Style};
use super::ReportError;
use crate::claims::chain::{self, BelowTwo, ErrorDecomposition, MapPoint};
use rayon::prelude::*;

/// Integrator tolerance of the map (that of the chain claims).
const MAP_RTOL: f64 = chain::RTOL;

/// The grids, full mode: r = 0.05..0.60 by 0.05; S = 0..0.01 by 0.002; n = 2..4 by 0.5.
///
/// n starts at 2: below it the force d^{n-1} has an infinite slope at contact, and the map's
/// runs do not measure the pulse there ([`BELOW_TWO`], measured in every report); the BCA
/// itself needs n > 2.
fn grids(quick: bool) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let r: Vec<f64> = (1..=12).map(|i| 0.05 * i as f64).collect();
    let s: Vec<f64> = (0..=5).map(|i| 0.002 * i as f64).collect();
    let n: Vec<f64> = (0..=4).map(|i| 2.0 + 0.5 * i as f64).collect();
    if quick {
        let every_other = |v: Vec<f64>| v.into_iter().step_by(2).collect();
        (every_other(r), every_other(s), every_other(n))
    } else {
        (r, s, n)
    }
}

/// The chain below n = 2 whose runs say why the map starts at 2: the smallest radius of the
/// map at n = 3/2.
const BELOW_TWO: MapPoint = MapPoint {
    r: 0.05,
    taper: 0.0,
    exponent: 1.5,
};

/// Step attempts allowed to the run of [`BELOW_TWO`] to the time its chain at n = 2 ends
/// (`--quick`: a fifth): enough to show its pace, a few seconds.
const BELOW_TWO_BUDGET: u64 = 100_000;

/// The heat maps and how many of their runs failed.
pub struct ValidityMaps {
    /// Over r and S at n = 5/2.
    pub taper: Heatmap,
    /// Over r and n, untapered.
    pub exponent: Heatmap,
    /// Grid points whose runs failed (drawn grey), with the reason.
    pub failures: Vec<(MapPoint, String)>,
    /// Why the map over n starts at 2, measured (or why that measurement failed).
    pub below_two: Result<BelowTwo, String>,
}

type Cell = (MapPoint, Result<f64, String>);

fn measure(points: Vec<MapPoint>) -> Vec<Cell> {
    points
        .into_par_iter()
        .map(|p| {
            (
                p,
                chain::mean_amplitude_difference(p, MAP_RTOL).map_err(|e| e.to_string()),
            )
        })
        .collect()
}

fn grid(cells: &[Cell], rows: usize, cols: usize) -> Vec<Vec<f64>> {
    (0..rows)
        .map(|j| {
            (0..cols)
                .map(|i| cells[j * cols + i].1.as_ref().copied().unwrap_or(f64::NAN))
                .collect()
        })
        .collect()
}

/// Measures both maps (in parallel; the result does not depend on the thread count).
pub fn validity_maps(quick: bool) -> ValidityMaps {
    let (r, s, n) = grids(quick);
    let plane = |ys: &[f64], at: &dyn Fn(f64, f64) -> MapPoint| -> Vec<MapPoint> {
        ys.iter()
            .flat_map(|&y| r.iter().map(move |&x| at(x, y)))
            .collect::<Vec<_>>()
    };
    let taper_cells = measure(plane(&s, &|r, taper| MapPoint {
        r,
        taper,
        exponent: 2.5,
    }));
    let exponent_cells = measure(plane(&n, &|r, exponent| MapPoint {
        r,
        taper: 0.0,
        exponent,
    }));
    let failures = taper_cells
        .iter()
        .chain(&exponent_cells)
        .filter_map(|(p, v)| v.as_ref().err().map(|e| (*p, e.clone())))
        .collect();
    let heatmap = |label: &str, caption: &str, y_label: &str, y: &[f64], cells: &[Cell]| Heatmap {
        label: label.into(),
        caption: caption.into(),
        x_label: "r (small radius)".into(),
        y_label: y_label.into(),
        z_label: "average amplitude difference (%)".into(),
        x: r.clone(),
        y: y.to_vec(),
        z: grid(cells, y.len(), r.len()),
        level: 1.0,
    };
    ValidityMaps {
        taper: heatmap(
            "validity-map-taper",
            "exact vs effective chain over r and the taper S (n = 5/2, N = 50)",
            "S (taper)",
            &s,
            &taper_cells,
        ),
        exponent: heatmap(
            "validity-map-exponent",
            "exact vs effective chain over r and the exponent n (N = 50)",
            "n (exponent)",
            &n,
            &exponent_cells,
        ),
        failures,
        below_two: chain::below_two(
            BELOW_TWO,
            MAP_RTOL,
            if quick {
                BELOW_TWO_BUDGET / 5
            } else {
                BELOW_TWO_BUDGET
            },
        )
        .map_err(|e| e.to_string()),
    }
}

/// The error decomposition of the chain claims' runs, as a figure: per run, the effective
/// theory's error (exact decorated -> exact effective chain) and the BCA's own error (exact
/// effective chain -> BCA), for amplitudes and residence times, with the monodisperse BCA
/// baseline.
///
/// # Errors
/// [`ReportError`] when a run fails.
pub fn decomposition() -> Result<(Vec<ErrorDecomposition>, Figure), ReportError> {
    let rows = chain::error_decomposition().map_err(crate::claims::ClaimError::from)?;
    let x: Vec<f64> = (1..=rows.len()).map(|i| i as f64).collect();
    let panel = |title: &str, pick: &dyn Fn(&ErrorDecomposition) -> &chain::Decomposed| {
        let series =
            |name: &str, colour: usize, style: Style, f: &dyn Fn(&chain::Decomposed) -> f64| {
                let pts = rows
                    .iter()
                    .zip(&x)
                    .map(|(r, &i)| (i, f(pick(r)).max(1e-6).log10()))
                    .collect();
                Series::new(name, style, colour, pts)
            };
        Panel::new(title, "run (see the table)", "log10 mean difference (%)")
            .with(series(
                "effective theory: exact decorated vs exact effective",
                0,
                Style::Points,
                &|d| d.effective_theory_percent,
            ))
            .with(series(
                "BCA's own: exact effective vs BCA",
                1,
                Style::Points,
                &|d| d.bca_own_percent,
            ))
            .with(series(
                "BCA on a monodisperse chain (baseline)",
                6,
                Style::Dashed,
                &|d| d.monodisperse_baseline_percent,
            ))
    };
    let figure = Figure {
        label: "error-decomposition".into(),
        printed: None,
        caption: "where the theory's error comes from, per chain-claim run".into(),
        panels: vec![
            panel("peak amplitudes", &|r| &r.amplitude),
            panel("residence times", &|r| &r.residence),
        ],
    };
    Ok((rows, figure))
}
