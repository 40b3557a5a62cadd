//! Root finding and one-dimensional minimisation for the observables.
//!
//! - [`sign_boundary`]: where a function changes sign inside one step of dense output, by the
//!   Illinois variant of regula falsi (M. Dowell and P. Jarratt, "A modified regula falsi
//!   method for computing the root of an equation", BIT 11 (1971) 168-174), safeguarded by
//!   bisection whenever an iteration fails to halve the bracket. The bracket is kept as a
//!   *sign* bracket (`f > 0` on one side, `f <= 0` on the other), so a function that is exactly
//!   zero on a stretch (a grain at rest) converges to the end of the stretch, where the sign
//!   really changes. Converged when the bracket spans at most [`time_tolerance`] in time.
//! - [`minimize`]: Brent's minimiser (R. P. Brent, *Algorithms for Minimization without
//!   Derivatives*, Prentice-Hall 1973, ch. 5: golden section with parabolic interpolation), as
//!   transcribed in W. H. Press et al., *Numerical Recipes*, 3rd ed., Sec. 10.3.
//! - [`bracket_minimum`]: a downhill search with golden-ratio expansion producing a bracket
//!   `a < b < c`, `f(b) <= f(a), f(c)` for [`minimize`] (Numerical Recipes Sec. 10.1, without
//!   the parabolic extrapolation).

use crate::numerics::time_tolerance;

/// Iteration cap of [`sign_boundary`]; with forced bisection every other iteration at worst,
/// 200 iterations shrink any bracket of theta in [0, 1] below the resolution of `f64`.
const MAX_BOUNDARY_ITERATIONS: usize = 200;

/// The golden ratio, the expansion factor of [`bracket_minimum`].
const GOLDEN: f64 = 1.618_033_988_749_895;

/// `(3 - sqrt 5) / 2`, the golden-section fraction of [`minimize`].
const GOLDEN_SECTION: f64 = 0.381_966_011_250_105_1;

/// The final bracket of a sign change: `before` is on the side of the starting `lo`, `after`
/// on the side of the starting `hi` (both in theta).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Boundary {
    /// Theta on the side where `f` has the sign it had at the start of the bracket.
    pub before: f64,
    /// Theta on the side where `f` has the sign it had at the end of the bracket.
    pub after: f64,
}

/// Locates where `f` changes from the sign class of `f(lo)` to that of `f(hi)` (classes
/// `f > 0` and `f <= 0`), for `lo < hi` in theta with `(flo > 0) != (fhi > 0)`.
///
/// `time` maps theta to time (increasing); the search stops when the bracket spans at most
/// [`time_tolerance`] in time, or cannot shrink any further in theta.
pub(crate) fn sign_boundary(
    time: impl Fn(f64) -> f64,
    f: impl Fn(f64) -> f64,
    lo: f64,
    hi: f64,
    flo: f64,
    fhi: f64,
) -> Boundary {
    let lo_positive = flo > 0.0;
    let (mut a, mut b, mut fa, mut fb) = (lo, hi, flo, fhi);
    let mut kept = Kept::Neither;
    let mut bisect = false;
    for _ in 0..MAX_BOUNDARY_ITERATIONS {
        let (ta, tb) = (time(a), time(b));
        if tb - ta <= time_tolerance(tb) {
            break;
        }
        let mid = 0.5 * (a + b);
        if mid <= a || mid >= b {
            break;
        }
        let secant = a - fa * (b - a) / (fb - fa);
        let x = if !bisect && secant > a && secant < b {
            secant
        } else {
            mid
        };
        let width = b - a;
        let fx = f(x);
        if (fx > 0.0) == lo_positive {
            a = x;
            fa = fx;
            if kept == Kept::B {
                fb *= 0.5;
            }
            kept = Kept::B;
        } else {
            b = x;
            fb = fx;
            if kept == Kept::A {
                fa *= 0.5;
            }
            kept = Kept::A;
        }
        bisect = b - a > 0.5 * width;
    }
    Boundary {
        before: a,
        after: b,
    }
}

/// Which end of the bracket the last Illinois iteration kept.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kept {
    Neither,
    A,
    B,
}

/// A bracket of a minimum: `a < b < c` (or `a > b > c`) with `f(b) <= f(a)` and `f(b) < f(c)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct MinBracket {
    pub a: f64,
    pub b: f64,
    pub c: f64,
    pub fb: f64,
}

/// Searches downhill from `x0` with first step `step`, expanding by the golden ratio, until
/// the function rises. Returns `None` when no rise is found within `max_expansions`, when a
/// point leaves `(lower, +inf)`, or when a value is not finite.
pub(crate) fn bracket_minimum(
    mut f: impl FnMut(f64) -> Option<f64>,
    x0: f64,
    step: f64,
    lower: f64,
    max_expansions: usize,
) -> Option<MinBracket> {
    let (mut a, mut b) = (x0, x0 + step);
    let (mut fa, mut fb) = (f(a)?, f(b)?);
    if fb > fa {
        std::mem::swap(&mut a, &mut b);
        std::mem::swap(&mut fa, &mut fb);
    }
    let mut c = b + GOLDEN * (b - a);
    if c <= lower {
        return None;
    }
    let mut fc = f(c)?;
    for _ in 0..max_expansions {
        if fc > fb {
            return Some(MinBracket { a, b, c, fb });
        }
        (a, b, fb) = (b, c, fc);
        c = b + GOLDEN * (b - a);
        if c <= lower {
            return None;
        }
        fc = f(c)?;
    }
    None
}

/// The result of [`minimize`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Minimum {
    pub x: f64,
    pub fx: f64,
    pub iterations: usize,
    pub converged: bool,
}

/// Brent's minimisation of `f` inside a bracket, to `|x - x*| <~ rel_tol |x| + abs_tol`.
pub(crate) fn minimize(
    mut f: impl FnMut(f64) -> f64,
    bracket: MinBracket,
    rel_tol: f64,
    abs_tol: f64,
    max_iterations: usize,
) -> Minimum {
    let (mut a, mut b) = (bracket.a.min(bracket.c), bracket.a.max(bracket.c));
    let (mut x, mut w, mut v) = (bracket.b, bracket.b, bracket.b);
    let (mut fx, mut fw, mut fv) = (bracket.fb, bracket.fb, bracket.fb);
    let (mut d, mut e) = (0.0f64, 0.0f64);
    for iteration in 0..max_iterations {
        let xm = 0.5 * (a + b);
        let tol1 = rel_tol * x.abs() + abs_tol;
        let tol2 = 2.0 * tol1;
        if (x - xm).abs() <= tol2 - 0.5 * (b - a) {
            return Minimum {
                x,
                fx,
                iterations: iteration,
                converged: true,
            };
        }
        let mut golden = true;
        if e.abs() > tol1 {
            let r = (x - w) * (fx - fv);
            let mut q = (x - v) * (fx - fw);
            let mut p = (x - v) * q - (x - w) * r;
            q = 2.0 * (q - r);
            if q > 0.0 {
                p = -p;
            }
            q = q.abs();
            let e_old = e;
            e = d;
            if !(p.abs() >= (0.5 * q * e_old).abs() || p <= q * (a - x) || p >= q * (b - x)) {
                d = p / q;
                let u = x + d;
                if u - a < tol2 || b - u < tol2 {
                    d = tol1.copysign(xm - x);
                }
                golden = false;
            }
        }
        if golden {
            e = if x >= xm { a - x } else { b - x };
            d = GOLDEN_SECTION * e;
        }
        let u = if d.abs() >= tol1 {
            x + d
        } else {
            x + tol1.copysign(d)
        };
        let fu = f(u);
        if fu <= fx {
            if u >= x {
                a = x;
            } else {
                b = x;
            }
            (v, fv, w, fw, x, fx) = (w, fw, x, fx, u, fu);
        } else {
            if u < x {
                a = u;
            } else {
                b = u;
            }
            if fu <= fw || w == x {
                (v, fv, w, fw) = (w, fw, u, fu);
            } else if fu <= fv || v == x || v == w {
                (v, fv) = (u, fu);
            }
        }
    }
    Minimum {
        x,
        fx,
        iterations: max_iterations,
        converged: false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sign_boundary_of_a_cubic_meets_the_tolerance() {
        // f = theta^3 - 0.2 on a step of length 1 starting at t = 3: root 0.2^(1/3).
        let root = 0.2f64.cbrt();
        let f = |th: f64| th * th * th - 0.2;
        let b = sign_boundary(|th| 3.0 + th, f, 0.0, 1.0, f(0.0), f(1.0));
        assert!(b.before <= root && root <= b.after, "{b:?}");
        assert!(b.after - b.before <= 1e-12);
    }

    #[test]
    fn sign_boundary_leaves_a_zero_plateau_at_its_end() {
        // f = 0 on [0, 0.4], (theta - 0.4) after: the sign (f > 0) changes at 0.4, not at 0.
        let f = |th: f64| (th - 0.4).max(0.0);
        let b = sign_boundary(|th| th, f, 0.0, 1.0, f(0.0), f(1.0));
        assert!((b.after - 0.4).abs() <= 1e-12, "{b:?}");
        assert!(f(b.before) <= 0.0 && f(b.after) > 0.0);
    }

    #[test]
    fn sign_boundary_works_from_positive_to_non_positive() {
        // f = cos(3 theta) on a step of length 2 (t = 2 theta): root at theta = pi / 6.
        let f = |th: f64| (3.0 * th).cos();
        let b = sign_boundary(|th| 2.0 * th, f, 0.0, 1.0, f(0.0), f(1.0));
        assert!(f(b.before) > 0.0 && f(b.after) <= 0.0);
        assert!((b.after - std::f64::consts::PI / 6.0).abs() <= 1e-12);
    }

    #[test]
    fn brent_finds_the_minimum_of_a_cosine() {
        // -cos(x - 1.3) has its minimum at x = 1.3.
        let f = |x: f64| -(x - 1.3).cos();
        let br = bracket_minimum(|x| Some(f(x)), 0.5, 0.1, f64::NEG_INFINITY, 50);
        let br = br.expect("a bracket exists");
        let m = minimize(f, br, 1e-10, 1e-14, 200);
        assert!(m.converged);
        // Near a minimum f has no slope: x is found to about sqrt(eps) = 1.5e-8.
        assert!((m.x - 1.3).abs() < 1e-7, "{m:?}");
    }

    #[test]
    fn bracket_refuses_to_cross_the_lower_bound() {
        // x^2 + 10 x decreases towards x = -5, beyond the lower bound 0.
        let br = bracket_minimum(|x| Some(x * x + 10.0 * x), 1.0, 0.1, 0.0, 50);
        assert!(br.is_none());
    }
}
