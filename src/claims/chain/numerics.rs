//! Small numerical tools of the measurements: a least-squares line, Brent's root finder, the
//! median.

use super::ChainClaimError;
use serde::Serialize;

pub use crate::stats::LineFit;

/// The least-squares line through `(x_i, y_i)` ([`crate::stats::line_fit`]) as a measurement
/// step.
///
/// # Errors
/// [`ChainClaimError::Numerics`] for fewer than two points, lengths that differ, non-finite
/// values, or all `x` equal.
pub fn line_fit(x: &[f64], y: &[f64]) -> Result<LineFit, ChainClaimError> {
    crate::stats::line_fit(x, y).ok_or_else(|| ChainClaimError::Numerics {
        what: "line fit",
        reason: format!(
            "{} x and {} y values, allowed: equal lengths >= 2, finite, at least two distinct x",
            x.len(),
            y.len()
        ),
    })
}

/// The median (mean of the two middle values for an even count; NaN for no values).
pub fn median(values: &[f64]) -> f64 {
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    let n = sorted.len();
    match n {
        0 => f64::NAN,
        _ if n % 2 == 1 => sorted[n / 2],
        _ => 0.5 * (sorted[n / 2 - 1] + sorted[n / 2]),
    }
}

/// A root located by [`brent_root`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Root {
    /// The estimate: the evaluated point of smallest `|f|` in the final bracket.
    pub x: f64,
    /// `f(x)`.
    pub fx: f64,
    /// The final bracket (a sign change of `f`), lower end.
    pub lower: f64,
    /// The final bracket, upper end.
    pub upper: f64,
    /// Evaluations of `f` made by the search (the two given end values not counted).
    pub evaluations: usize,
}

/// Iteration cap of [`brent_root`] (bisection alone halves the bracket 200 times).
const MAX_ITERATIONS: usize = 200;

/// Brent's root finder (R. P. Brent, *Algorithms for Minimization without Derivatives*, 1973,
/// ch. 4: inverse quadratic interpolation, secant and bisection steps) on the bracket `[a, b]`
/// with known values `fa`, `fb` of opposite signs, until the bracket is at most `tol` wide
/// (or `f` is exactly 0). `f` may fail; its error ends the search.
///
/// # Errors
/// [`ChainClaimError::Numerics`] if `fa` and `fb` do not bracket a root or `tol` is not > 0;
/// any error of `f`.
pub fn brent_root(
    mut f: impl FnMut(f64) -> Result<f64, ChainClaimError>,
    (a, fa): (f64, f64),
    (b, fb): (f64, f64),
    tol: f64,
) -> Result<Root, ChainClaimError> {
    if !(fa * fb <= 0.0 && tol > 0.0) {
        return Err(ChainClaimError::Numerics {
            what: "brent root",
            reason: format!(
                "f({a}) = {fa}, f({b}) = {fb}, tol = {tol}: allowed: a sign change and tol > 0"
            ),
        });
    }
    let (mut a, mut fa, mut b, mut fb) = (a, fa, b, fb);
    let (mut c, mut fc) = (b, fb);
    let (mut d, mut e) = (b - a, b - a);
    let mut evaluations = 0;
    for _ in 0..MAX_ITERATIONS {
        if (fb > 0.0 && fc > 0.0) || (fb < 0.0 && fc < 0.0) {
            (c, fc) = (a, fa);
            d = b - a;
            e = d;
        }
        if fc.abs() < fb.abs() {
            (a, fa) = (b, fb);
            (b, fb) = (c, fc);
            (c, fc) = (a, fa);
        }
        let tol1 = 2.0 * f64::EPSILON * b.abs() + 0.5 * tol;
        let xm = 0.5 * (c - b);
        if xm.abs() <= tol1 || fb == 0.0 {
            break;
        }
        if e.abs() >= tol1 && fa.abs() > fb.abs() {
            let (p, q) = interpolation_step(a, fa, b, fb, c, fc, xm);
            if 2.0 * p < (3.0 * xm * q - (tol1 * q).abs()).min((e * q).abs()) {
                e = d;
                d = p / q;
            } else {
                d = xm;
                e = d;
            }
        } else {
            d = xm;
            e = d;
        }
        (a, fa) = (b, fb);
        b += if d.abs() > tol1 { d } else { tol1.copysign(xm) };
        fb = f(b)?;
        evaluations += 1;
    }
    Ok(Root {
        x: b,
        fx: fb,
        lower: b.min(c),
        upper: b.max(c),
        evaluations,
    })
}

/// The step `p / q` (with `p >= 0`) of Brent's method: inverse quadratic interpolation through
/// `a`, `b`, `c`, or the secant through `a`, `b` when `a == c`.
fn interpolation_step(a: f64, fa: f64, b: f64, fb: f64, c: f64, fc: f64, xm: f64) -> (f64, f64) {
    let s = fb / fa;
    let (p, q) = if a == c {
        (2.0 * xm * s, 1.0 - s)
    } else {
        let (q, r) = (fa / fc, fb / fc);
        (
            s * (2.0 * xm * q * (q - r) - (b - a) * (r - 1.0)),
            (q - 1.0) * (r - 1.0) * (s - 1.0),
        )
    };
    if p > 0.0 {
        (p, -q)
    } else {
        (-p, q)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_fit_recovers_a_line_and_its_residual() {
        let x: Vec<f64> = (21..50).map(f64::from).collect();
        let y: Vec<f64> = x.iter().map(|x| 2.5 * x - 3.0).collect();
        let fit = line_fit(&x, &y).unwrap();
        assert!((fit.slope - 2.5).abs() < 1e-13 && (fit.intercept + 3.0).abs() < 1e-11);
        assert!(fit.max_residual < 1e-11);
        assert!(line_fit(&[1.0, 1.0], &[0.0, 1.0]).is_err());
        assert!(line_fit(&[1.0], &[0.0]).is_err());
    }

    #[test]
    fn brent_finds_roots_to_the_tolerance() {
        let mut count = 0;
        let f = |x: f64| -> Result<f64, ChainClaimError> {
            count += 1;
            Ok(x * x * x - 2.0 * x - 5.0)
        };
        let root = brent_root(f, (2.0, -1.0), (3.0, 16.0), 1e-12).unwrap();
        assert!((root.x - 2.094_551_481_542_327).abs() < 1e-12);
        assert!(root.upper - root.lower <= 1e-12 + 1e-15);
        assert!(count < 15);
        let step =
            |x: f64| -> Result<f64, ChainClaimError> { Ok(if x < 0.3 { -1.0 } else { 1.0 }) };
        let r = brent_root(step, (0.0, -1.0), (1.0, 1.0), 0.002).unwrap();
        assert!(r.lower <= 0.3 && 0.3 <= r.upper && r.upper - r.lower <= 0.002 + 1e-15);
        assert!(brent_root(step, (0.5, 1.0), (1.0, 1.0), 0.002).is_err());
    }

    #[test]
    fn median_of_odd_and_even_counts() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 2.0, 3.0]), 2.5);
        assert!(median(&[]).is_nan());
    }
}
