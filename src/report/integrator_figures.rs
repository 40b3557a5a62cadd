//! Figures about the exact integrator itself, beyond the paper: work against precision on the
//! canonical scene in RHS evaluations (deterministic), and the relative energy error against t.

use super::plot::{Figure, Panel, Series, Style};
use super::ReportError;
use crate::work_precision::{
    fit_order, measure, measure_ladder, EnergyTrace, OrderSample, Point, Variant,
};

/// The measured ladder and the figures made from it.
pub struct IntegratorEvidence {
    /// Every rung, in ladder order.
    pub points: Vec<Point>,
    /// Fitted order per DOP853 variant: minus the slope of log(error) against log(RHS
    /// evaluations) over rtol 1e-7..1e-12 (`None` when the ladder lacks those rungs).
    pub orders: Vec<(Variant, Option<f64>)>,
    /// The work-precision figure.
    pub work_precision: Figure,
    /// The energy-error figure.
    pub energy: Figure,
}

/// Minus the slope of [`fit_order`] over `variant`'s points (`None` when it cannot be fitted).
fn fitted_order(points: &[Point], variant: Variant) -> Option<f64> {
    let samples: Vec<OrderSample> = points
        .iter()
        .filter(|p| p.variant == variant)
        .map(|p| OrderSample {
            rtol: p.parameter,
            rhs_evals: p.counters.rhs_evals,
            error: p.error,
        })
        .collect();
    fit_order(&samples).ok().map(|f| -f.slope)
}

fn log_series(
    points: &[Point],
    variant: Variant,
    colour: usize,
    y: impl Fn(&Point) -> f64,
) -> Series {
    let pts = points
        .iter()
        .filter(|p| p.variant == variant)
        .map(|p| {
            (
                (p.counters.rhs_evals as f64).log10(),
                y(p).max(f64::MIN_POSITIVE).log10(),
            )
        })
        .collect();
    let style = if variant == Variant::Verlet {
        Style::Dashed
    } else {
        Style::Solid
    };
    Series::new(variant.name(), style, colour, pts)
}

/// Measures the ladder and the energy trace, and draws both figures.
///
/// # Errors
/// [`ReportError`] when a run fails.
pub fn integrator_evidence(quick: bool) -> Result<IntegratorEvidence, ReportError> {
    let points = measure_ladder(&crate::work_precision::ladder(quick))?;
    let mut error_panel = Panel::new(
        "max |v - v_ref| at t = 100",
        "log10 RHS evaluations",
        "log10 max velocity error",
    );
    let mut energy_panel = Panel::new(
        "energy error at t = 100",
        "log10 RHS evaluations",
        "log10 |E - E0| / E0",
    );
    for (c, v) in Variant::ALL.iter().enumerate() {
        error_panel = error_panel.with(log_series(&points, *v, c, |p| p.error));
        energy_panel = energy_panel.with(log_series(&points, *v, c, |p| p.energy_error));
    }
    let orders = Variant::ALL[..3]
        .iter()
        .map(|&v| (v, fitted_order(&points, v)))
        .collect();
    let work_precision = Figure {
        label: "work-precision".into(),
        printed: None,
        caption: "canonical scene (N = 50, r = 0.3, t = 100): error against work".into(),
        panels: vec![error_panel, energy_panel],
    };
    let mut energy_panel = Panel::new("", "t", "log10 |E(t) - E0| / E0");
    for (c, rtol) in [1e-10, 1e-12].into_iter().enumerate() {
        let mut trace = EnergyTrace::default();
        measure(Variant::Dop853, rtol, &mut trace)?;
        let pts = trace
            .points
            .iter()
            .filter(|(_, e)| *e > 0.0)
            .map(|&(t, e)| (t, e.log10()))
            .collect();
        energy_panel = energy_panel.with(Series::new(
            format!("DOP853, rtol {rtol:e}"),
            Style::Solid,
            c,
            pts,
        ));
    }
    let energy = Figure {
        label: "energy-error".into(),
        printed: None,
        caption: "canonical scene: relative energy error at every step end".into(),
        panels: vec![energy_panel],
    };
    Ok(IntegratorEvidence {
        points,
        orders,
        work_precision,
        energy,
    })
}
