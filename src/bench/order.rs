//! Effective order of our three DOP853 configurations on the canonical ladder this bench
//! measured ([`crate::work_precision::fit_order`], the same fit as the report's).

use super::markdown::{self, met};
use super::precision::variant_key;
use super::Row;
use crate::work_precision::{fit_order, OrderSample, Variant, ORDER_RTOLS};
use serde::Serialize;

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
    let fit = fit_order(&samples);
    let fitted = fit.as_ref().ok();
    EffectiveOrder {
        method: method.to_string(),
        name: name.to_string(),
        slope: fitted.map(|f| f.slope),
        order: fitted.map(|f| -f.slope),
        max_residual: fitted.map(|f| f.max_residual),
        rtols,
        reason: fit.err().map(|e| e.to_string()),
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
    let measured = match orders.iter().find(|o| o.method == ours) {
        Some(EffectiveOrder { order: Some(p), .. }) => format!("{p:.2}: {}", met(*p >= ORDER_GOAL)),
        Some(o) => format!("not fitted ({}): NOT met", reason(o)),
        None => "the default is not in the ladder: NOT met".into(),
    };
    format!(
        "Goal, effective order >= {ORDER_GOAL} for the default on the canonical scene: {measured}"
    )
}

fn reason(o: &EffectiveOrder) -> &str {
    o.reason.as_deref().unwrap_or("no fit")
}

/// The table of the fitted orders and the goal line.
pub fn table(orders: &[EffectiveOrder]) -> String {
    let fixed = |x: Option<f64>, digits: usize| x.map_or("-".into(), |x| format!("{x:.digits$}"));
    let rtols = |o: &EffectiveOrder| {
        let rtols: Vec<String> = o.rtols.iter().map(|r| format!("{r:.0e}")).collect();
        rtols.join(", ")
    };
    let text = markdown::table(
        orders,
        &[
            ("method", &|o| o.name.clone()),
            ("rungs (rtol)", &|o| rtols(o)),
            ("slope", &|o| fixed(o.slope, 3)),
            ("effective order", &|o| {
                o.order.map_or_else(
                    || format!("not fitted: {}", reason(o)),
                    |p| format!("{p:.2}"),
                )
            }),
            ("max residual (ln error)", &|o| fixed(o.max_residual, 2)),
        ],
        |_| false,
    );
    format!("{text}\n{}\n", goal_line(orders))
}
