//! Effective order of our three DOP853 configurations, from the canonical work-precision
//! ladder this bench measured ([`super::precision::canonical`]): minus the slope of ln(error)
//! against ln(RHS evaluations) over the rungs with rtol in
//! [`crate::work_precision::ORDER_RTOLS`] ([`crate::work_precision::fit_order`], the same fit
//! as the report's), with the goal >= [`ORDER_GOAL`] for the default.

use super::precision::variant_key;
use super::Row;
use crate::work_precision::{fit_order, OrderSample, Variant, ORDER_RTOLS};
use serde::Serialize;
use std::fmt::Write as _;

/// The goal of the effective order for the default on the canonical scene.
pub const ORDER_GOAL: f64 = 6.0;

/// Our configurations whose order is fitted, the default first.
pub const ORDER_VARIANTS: [Variant; 3] = [
    Variant::Dop853,
    Variant::Dop853EventsOnly,
    Variant::Dop853NoEvents,
];

/// The fitted order of one configuration.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EffectiveOrder {
    /// The method key (`ours-dop853`, ...).
    pub method: String,
    /// Its legend name.
    pub name: String,
    /// The slope of ln(error) against ln(RHS evaluations) (`None`: not fitted, see `reason`).
    pub slope: Option<f64>,
    /// Minus the slope.
    pub order: Option<f64>,
    /// The largest residual of the fit in ln(error).
    pub max_residual: Option<f64>,
    /// The rtols of the rungs fitted.
    pub rtols: Vec<f64>,
    /// Why no order was fitted, if none was.
    pub reason: Option<String>,
}

/// The samples of `method` among `rows`: rows with a ladder parameter, an error and an RHS
/// count (others are left out; [`fit_order`] keeps those in its rtol range).
pub fn samples(rows: &[Row], method: &str) -> Vec<OrderSample> {
    rows.iter()
        .filter(|r| r.method == method)
        .filter_map(|r| {
            Some(OrderSample {
                rtol: r.extra.parameter?,
                rhs_evals: r.rhs_evals?,
                error: r.error?,
            })
        })
        .collect()
}

/// The fitted order of `method` among `rows` (a failed fit is an entry with its reason).
pub fn effective_order(rows: &[Row], method: &str, name: &str) -> EffectiveOrder {
    let samples = samples(rows, method);
    let rtols = samples
        .iter()
        .map(|s| s.rtol)
        .filter(|&r| r >= ORDER_RTOLS.0 * 0.999 && r <= ORDER_RTOLS.1 * 1.001)
        .collect();
    match fit_order(&samples) {
        Ok(fit) => EffectiveOrder {
            method: method.to_string(),
            name: name.to_string(),
            slope: Some(fit.slope),
            order: Some(-fit.slope),
            max_residual: Some(fit.max_residual),
            rtols,
            reason: None,
        },
        Err(e) => EffectiveOrder {
            method: method.to_string(),
            name: name.to_string(),
            slope: None,
            order: None,
            max_residual: None,
            rtols,
            reason: Some(e.to_string()),
        },
    }
}

/// The orders of [`ORDER_VARIANTS`] on the canonical ladder's rows.
pub fn effective_orders(canonical_rows: &[Row]) -> Vec<EffectiveOrder> {
    ORDER_VARIANTS
        .iter()
        .map(|&v| effective_order(canonical_rows, variant_key(v), v.name()))
        .collect()
}

/// The goal line: the default's order against [`ORDER_GOAL`].
pub fn goal_line(orders: &[EffectiveOrder]) -> String {
    let ours = variant_key(Variant::Dop853);
    match orders.iter().find(|o| o.method == ours) {
        Some(EffectiveOrder { order: Some(p), .. }) => format!(
            "Goal, effective order >= {ORDER_GOAL} for the default on the canonical \
             scene: {p:.2}: {}",
            if *p >= ORDER_GOAL { "met" } else { "NOT met" }
        ),
        Some(EffectiveOrder { reason, .. }) => format!(
            "Goal, effective order >= {ORDER_GOAL} for the default on the canonical \
             scene: not fitted ({}): NOT met",
            reason.as_deref().unwrap_or("no fit")
        ),
        None => format!(
            "Goal, effective order >= {ORDER_GOAL} for the default on the canonical \
             scene: the default is not in the ladder: NOT met"
        ),
    }
}

/// The `performance.md` section (without its heading).
pub fn section(out: &mut String, orders: &[EffectiveOrder], quick: bool) {
    let _ = writeln!(
        out,
        "From the canonical ladder above (this run): the least-squares slope of ln(max velocity \
         error) against ln(RHS evaluations) over the rungs with rtol in [{:e}, {:e}]{}; the \
         effective order is minus the slope. RHS evaluations are deterministic, so these numbers \
         do not vary between runs.\n",
        ORDER_RTOLS.0,
        ORDER_RTOLS.1,
        if quick {
            " (`--quick`: rtol 1e-8, 1e-10, 1e-12 only)"
        } else {
            ""
        }
    );
    out.push_str(
        "| method | rungs (rtol) | slope | effective order | max residual (ln error) |\n\
         |---|---|---|---|---|\n",
    );
    for o in orders {
        let rtols = o
            .rtols
            .iter()
            .map(|r| format!("{r:.0e}"))
            .collect::<Vec<_>>()
            .join(", ");
        match (o.slope, o.order, o.max_residual) {
            (Some(s), Some(p), Some(res)) => {
                let _ = writeln!(out, "| {} | {rtols} | {s:.3} | {p:.2} | {res:.2} |", o.name);
            }
            _ => {
                let _ = writeln!(
                    out,
                    "| {} | {rtols} | - | not fitted: {} | - |",
                    o.name,
                    o.reason.as_deref().unwrap_or("no fit")
                );
            }
        }
    }
    out.push('\n');
    let _ = writeln!(out, "{}\n", goal_line(orders));
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bench::Timing;

    fn row(method: &str, rtol: f64, rhs: u64, error: f64) -> Row {
        let t = Timing::of(&[0.01]).unwrap();
        let mut r = Row::timed("canonical", method, format!("rtol={rtol:e}"), 99, t);
        r.rhs_evals = Some(rhs);
        r.error = Some(error);
        r.extra.parameter = Some(rtol);
        r
    }

    /// Rows of `method` with error = C rhs^-p exactly, at rtol 1e-6..1e-13.
    fn synthetic(method: &str, p: f64) -> Vec<Row> {
        (6..=13)
            .map(|e| {
                let rhs = 1000u64 * (1 << (e - 6));
                row(method, 10f64.powi(-e), rhs, 3.0 * (rhs as f64).powf(-p))
            })
            .collect()
    }

    #[test]
    fn the_slope_of_a_power_law_is_its_order_over_the_fit_range_only() {
        let mut rows = synthetic("ours-dop853", 8.0);
        rows.extend(synthetic("ours-dop853-events-only", 5.5));
        // Outside the range, points that would spoil the fit: left out.
        rows.push(row("ours-dop853", 1e-5, 10, 1.0));
        rows.push(row("ours-dop853", 1e-14, 1 << 30, 1.0));
        let orders = effective_orders(&rows);
        assert_eq!(orders.len(), 3);
        let o = &orders[0];
        assert_eq!(o.method, "ours-dop853");
        assert!((o.order.unwrap() - 8.0).abs() < 1e-10, "{o:?}");
        assert!((o.slope.unwrap() + 8.0).abs() < 1e-10);
        assert!(o.max_residual.unwrap() < 1e-9);
        assert_eq!(o.rtols.len(), 6, "rtol 1e-7..1e-12");
        assert!((orders[1].order.unwrap() - 5.5).abs() < 1e-10);
        // No rows: not fitted, with the reason, no panic.
        assert!(orders[2].order.is_none());
        assert!(orders[2].reason.as_deref().unwrap().contains("0 rungs"));
        assert!(goal_line(&orders).ends_with(": met"));
        let mut text = String::new();
        section(&mut text, &orders, false);
        assert!(text.contains("| 8.00 |"), "{text}");
        assert!(text.contains("not fitted"));
    }

    #[test]
    fn bad_rows_give_a_reason_not_a_panic() {
        // A zero error has no logarithm.
        let mut rows = synthetic("ours-dop853", 6.0);
        rows[3].error = Some(0.0);
        let o = effective_order(&rows, "ours-dop853", "ours");
        assert!(o.order.is_none());
        assert!(o.reason.unwrap().contains("allowed: both finite and > 0"));
        // Equal costs: no slope.
        let rows: Vec<Row> = (7..=10)
            .map(|e| row("ours-dop853", 10f64.powi(-e), 500, 10f64.powi(-e)))
            .collect();
        let o = effective_order(&rows, "ours-dop853", "ours");
        assert!(o.reason.unwrap().contains("same RHS"));
        // Missing error (a stopped row): left out, too few remain.
        let mut rows = synthetic("ours-dop853", 6.0);
        for r in rows.iter_mut().skip(2) {
            r.error = None;
        }
        let o = effective_order(&rows, "ours-dop853", "ours");
        assert!(o.reason.unwrap().contains("1 rungs"));
        // An order below the goal is NOT met.
        let orders = vec![effective_order(
            &synthetic("ours-dop853", 4.0),
            "ours-dop853",
            "ours",
        )];
        assert!(goal_line(&orders).ends_with("NOT met"));
    }
}
