//! The numerical tools shared by the integrator, the observers, the claims, the report and the
//! bench, each written once: the spacing of doubles and the time resolution of located events,
//! the median, the least-squares line, and Brent's bracketed root finder (with its form for a
//! change of sign class, [`sign_change`], which the event search, the observers and the
//! inversion of a step's time use).

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// A least-squares line `y = slope x + intercept` and how well it fits.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LineFit {
    /// The slope.
    pub slope: f64,
    /// The intercept.
    pub intercept: f64,
    /// The largest absolute residual `|y_i - (slope x_i + intercept)|`.
    pub max_residual: f64,
    /// Number of points fitted.
    pub points: usize,
}

/// The least-squares line through `(x_i, y_i)`; `None` for fewer than two points, different
/// lengths, non-finite values or all `x_i` equal.
pub fn line_fit(x: &[f64], y: &[f64]) -> Option<LineFit> {
    if x.len() != y.len() || x.len() < 2 || x.iter().chain(y).any(|v| !v.is_finite()) {
        return None;
    }
    let n = x.len() as f64;
    let mx = x.iter().sum::<f64>() / n;
    let my = y.iter().sum::<f64>() / n;
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx) * (a - mx)).sum();
    if sxx == 0.0 {
        return None;
    }
    let slope = sxy / sxx;
    let intercept = my - slope * mx;
    let max_residual = x
        .iter()
        .zip(y)
        .map(|(a, b)| (b - (slope * a + intercept)).abs())
        .fold(0.0, f64::max);
    Some(LineFit {
        slope,
        intercept,
        max_residual,
        points: x.len(),
    })
}

/// The absolute floor of the time resolution of located events and peaks (DESIGN.md sec. 3).
pub const TIME_RESOLUTION: f64 = 1e-12;

/// The spacing between `|t|` and the next larger `f64` (NaN for non-finite `t`).
pub fn ulp(t: f64) -> f64 {
    let a = t.abs();
    if !a.is_finite() {
        return f64::NAN;
    }
    f64::from_bits(a.to_bits() + 1) - a
}

/// The resolution in time to which contact events, peaks and arrivals are located near time
/// `t`.
///
/// # Formula
/// $$ \delta t = \max(10^{-12}, 4\,\mathrm{ulp}(t)) $$
pub fn time_tolerance(t: f64) -> f64 {
    TIME_RESOLUTION.max(4.0 * ulp(t))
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

/// The bracket given to [`brent_root`] holds no sign change, or its tolerance is not > 0.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("f({a}) = {fa}, f({b}) = {fb}, tol = {tol}: allowed: a sign change and tol > 0")]
pub struct NoBracket {
    /// Lower end.
    pub a: f64,
    /// `f(a)`.
    pub fa: f64,
    /// Upper end.
    pub b: f64,
    /// `f(b)`.
    pub fb: f64,
    /// The tolerance asked for.
    pub tol: f64,
}

/// Brent's root finder (R. P. Brent, *Algorithms for Minimization without Derivatives*, 1973,
/// ch. 4: inverse quadratic interpolation, secant and bisection steps) on the bracket `[a, b]`
/// with known values `fa`, `fb` of opposite signs, until the bracket is at most `tol` wide
/// (or `f` is exactly 0). `f` may fail; its error ends the search.
///
/// # Errors
/// [`NoBracket`] (converted into `E`) if `fa` and `fb` do not bracket a root or `tol` is not
/// > 0; any error of `f`.
pub fn brent_root<E: From<NoBracket>>(
    mut f: impl FnMut(f64) -> Result<f64, E>,
    (a, fa): (f64, f64),
    (b, fb): (f64, f64),
    tol: f64,
) -> Result<Root, E> {
    if !(fa * fb <= 0.0 && tol > 0.0) {
        return Err(NoBracket { a, fa, b, fb, tol }.into());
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
    // Out of iterations: `c` must again be the end of the other sign.
    if (fb > 0.0 && fc > 0.0) || (fb < 0.0 && fc < 0.0) {
        c = a;
    }
    Ok(Root {
        x: b,
        fx: fb,
        lower: b.min(c),
        upper: b.max(c),
        evaluations,
    })
}

/// The final bracket of a change of sign class ([`sign_change`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SignChange {
    /// The end in the class of the bracket's start.
    pub before: f64,
    /// The end in the class of the bracket's end.
    pub after: f64,
}

/// Where `f` changes from the sign class of `f(lo)` to that of `f(hi)`, the classes being
/// `f > 0` and `f <= 0` (NaN in the second), for `lo < hi`: Brent's method ([`brent_root`])
/// on `f` with its values `<= 0` moved just below zero, so that a function exactly zero on a
/// stretch (a grain at rest) converges to the end of the stretch, where the class really
/// changes, and the final bracket has one end in each class, at most `tol` (and a few ulp)
/// apart. Without a change of class between the given ends, or with `tol` not > 0, the given
/// ends.
pub fn sign_change(
    mut f: impl FnMut(f64) -> f64,
    (lo, flo): (f64, f64),
    (hi, fhi): (f64, f64),
    tol: f64,
) -> SignChange {
    let lifted = |v: f64| {
        if v > 0.0 {
            v
        } else {
            v.min(-f64::MIN_POSITIVE)
        }
    };
    let found = brent_root::<NoBracket>(
        |x| Ok(lifted(f(x))),
        (lo, lifted(flo)),
        (hi, lifted(fhi)),
        tol,
    );
    let Ok(r) = found else {
        return SignChange {
            before: lo,
            after: hi,
        };
    };
    let other = if r.x == r.lower { r.upper } else { r.lower };
    let (positive, other_class) = if r.fx > 0.0 {
        (r.x, other)
    } else {
        (other, r.x)
    };
    if flo > 0.0 {
        SignChange {
            before: positive,
            after: other_class,
        }
    } else {
        SignChange {
            before: other_class,
            after: positive,
        }
    }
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
