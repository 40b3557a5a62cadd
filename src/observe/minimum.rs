//! One-dimensional minimisation for the observables (their roots are located by
//! [`crate::numerics::sign_change`]).
//!
//! - [`minimize`]: Brent's minimiser (R. P. Brent, *Algorithms for Minimization without
//!   Derivatives*, Prentice-Hall 1973, ch. 5: golden section with parabolic interpolation), as
//!   transcribed in W. H. Press et al., *Numerical Recipes*, 3rd ed., Sec. 10.3.
//! - [`bracket_minimum`]: a downhill search with golden-ratio expansion producing a bracket
//!   `a < b < c`, `f(b) <= f(a), f(c)` for [`minimize`] (Numerical Recipes Sec. 10.1, without
//!   the parabolic extrapolation).

/// The golden ratio, the expansion factor of [`bracket_minimum`].
const GOLDEN: f64 = 1.618_033_988_749_895;

/// `(3 - sqrt 5) / 2`, the golden-section fraction of [`minimize`].
const GOLDEN_SECTION: f64 = 0.381_966_011_250_105_1;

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
