//! Independent numerical evaluation of the residence-time integral `TK-eq` (Sec. IV).
//!
//! The closed form `compress-time` ([`crate::bca::residence_time`]) is the paper's evaluation of
//! the integral
//! ```math
//! $$ T_k = \int_0^{z_k^{max}} \frac{dz}{\left(\dot z_k^2(0) - \frac{2\zeta_k(n)}{n\mathcal M_k}
//!    z^n\right)^{1/2}}. $$
//! ```
//! This module computes the integral numerically and never uses the closed form, so that the
//! two can check each other.
//!
//! Method. With $z = z^{max} u$ the integral is $(z^{max}/\dot z_k(0)) \int_0^1 du /
//! \sqrt{1-u^n}$ (exactly, since $\frac{2\zeta_k}{n\mathcal M_k}(z^{max})^n = \dot z_k^2(0)$).
//! The integrand has an inverse square-root singularity at $u = 1$ and the non-analytic term
//! $u^n$ at $u = 0$. Both are endpoint singularities, which the tanh-sinh (double-exponential)
//! rule of Takahasi and Mori (1974) integrates at a geometric rate:
//! $u = 1/(1+e^{-\pi\sinh t})$ maps $(0, 1)$ onto the real line, the transformed integrand
//! decays double-exponentially, and the trapezoidal rule with step $h$ converges like
//! $e^{-c/h}$. The complement $1 - u = 1/(1+e^{\pi\sinh t})$ is computed directly and
//! $1 - u^n = -\mathrm{expm1}(n\,\mathrm{ln1p}(-(1-u)))$, so no precision is lost near the
//! singular end.
//!
//! Error estimate. The rule is run with steps $h = 1, 1/2, 1/4, \ldots$; two successive rules
//! (step $2h$ and $h$, the second with twice the nodes) differ by about the error of the
//! coarser one, which, the convergence being geometric in $1/h$, bounds the error of the finer
//! one that is returned. To that difference a rounding floor is added:
//! [`TERM_ROUNDING_ULPS`] machine epsilons of $h\sum|F|$ (each term is a handful of correctly
//! rounded operations; the sum is compensated), plus [`PREFACTOR_ROUNDING_ULPS`] and
//! $\tfrac12|\ln z^{max}|$ epsilons for the prefactor.

use serde::Serialize;
use thiserror::Error;

/// The relative accuracy requested of [`residence_time_quadrature`] (the harness asks the
/// quadrature for 1e-13, one digit below the 1e-12 at which it checks the closed form).
pub const REQUESTED_RTOL: f64 = 1e-13;

/// Rounding floor of the estimate, in units of machine epsilon times $h\sum|F|$: a worst-case
/// bound on the relative rounding error of one term, which takes about 16 operations (`sinh`,
/// `cosh`, two `exp`, `ln_1p`, `exp_m1`, `sqrt` and the products and quotients), each within one
/// ulp. The terms are positive and the sum is compensated (Neumaier), so the sum adds nothing
/// beyond it.
pub const TERM_ROUNDING_ULPS: f64 = 16.0;

/// Rounding of the prefactor $z^{max}/\dot z_k(0)$ that does not grow with its size, in machine
/// epsilons: the base $n\mathcal M_k\dot z_k^2(0)/(2\zeta_k)$ (four operations, 2 ulp, passed
/// through the power $1/n < 1$), the power (1 ulp) and the division (half an ulp), rounded up
/// from 5.5 to 8. The rounding of the exponent $1/n$ adds $\tfrac12|\ln z^{max}|$ ulp, which the
/// estimate adds separately.
pub const PREFACTOR_ROUNDING_ULPS: f64 = 8.0;

/// The rule stops refining at this level at the earliest ($h = 1/8$): agreement of two very
/// coarse rules is not trusted.
pub const MIN_LEVEL: u32 = 3;

/// The rule gives up after this level ($h = 2^{-10}$, 12 289 nodes).
pub const MAX_LEVEL: u32 = 10;

/// Half-width of the truncated $t$ interval: at $|t| = 6$, $e^{-\pi\sinh t} \approx 10^{-275}$,
/// so the terms beyond are far below any representable contribution (the integrand may grow like
/// an inverse square root of the distance to an end).
const T_MAX: f64 = 6.0;

/// Invalid arguments or failure of the quadrature. Each variant names the argument and the
/// allowed range.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum QuadratureError {
    /// The exponent `n` of the contact law.
    #[error("exponent: n = {value}, allowed: finite and > 1")]
    InvalidExponent { value: f64 },
    /// A stiffness, mass or velocity that must be positive.
    #[error("{name}: {value}, allowed: finite and > 0")]
    NotPositive { name: &'static str, value: f64 },
    /// The requested relative tolerance.
    #[error("rtol: {value}, allowed: finite, > 0 and < 1")]
    InvalidTolerance { value: f64 },
    /// The rule did not reach the tolerance by [`MAX_LEVEL`].
    #[error(
        "quadrature did not converge: estimate {estimate:e} after level {level}, requested \
         {requested:e}"
    )]
    NotConverged {
        level: u32,
        estimate: f64,
        requested: f64,
    },
}

/// A quadrature result with its error estimate and its cost.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct QuadratureResult {
    /// The integral (of the finer of the last two rules).
    pub value: f64,
    /// Absolute error estimate: difference of the last two rules plus the rounding floor.
    pub error_estimate: f64,
    /// Integrand evaluations.
    pub evaluations: usize,
    /// Refinement level reached (step $h = 2^{-\mathrm{level}}$).
    pub level: u32,
}

/// Compensated (Neumaier) sum.
#[derive(Default)]
struct Sum {
    sum: f64,
    compensation: f64,
}

impl Sum {
    fn add(&mut self, x: f64) {
        let t = self.sum + x;
        if self.sum.abs() >= x.abs() {
            self.compensation += (self.sum - t) + x;
        } else {
            self.compensation += (x - t) + self.sum;
        }
        self.sum = t;
    }
    fn value(&self) -> f64 {
        self.sum + self.compensation
    }
}

/// The tanh-sinh term at node `t`: weight times integrand, with the integrand given both `u`
/// and `1 - u` (each computed directly, for accuracy near the ends).
fn term<F: Fn(f64, f64) -> f64>(f: &F, t: f64) -> f64 {
    let s = std::f64::consts::PI * t.sinh();
    let u = 1.0 / (1.0 + (-s).exp());
    let c = 1.0 / (1.0 + s.exp());
    let weight = std::f64::consts::PI * t.cosh() * u * c;
    if weight == 0.0 {
        0.0
    } else {
        weight * f(u, c)
    }
}

/// $\int_0^1 g(u)\,du$ by the tanh-sinh rule, `f(u, 1 - u)` giving $g(u)$, to relative
/// tolerance `rtol` (see the module documentation for the method and the error estimate).
///
/// # Errors
/// [`QuadratureError::InvalidTolerance`] for `rtol` outside (0, 1),
/// [`QuadratureError::NotConverged`] if [`MAX_LEVEL`] is reached first.
pub fn tanh_sinh_unit<F: Fn(f64, f64) -> f64>(
    f: F,
    rtol: f64,
) -> Result<QuadratureResult, QuadratureError> {
    if !(rtol.is_finite() && rtol > 0.0 && rtol < 1.0) {
        return Err(QuadratureError::InvalidTolerance { value: rtol });
    }
    let mut sum = Sum::default();
    let mut abs_sum = 0.0;
    let mut evaluations = 0;
    let reach = T_MAX as i64;
    for j in -reach..=reach {
        let value = term(&f, j as f64);
        sum.add(value);
        abs_sum += value.abs();
        evaluations += 1;
    }
    let mut previous = sum.value();
    let mut estimate = f64::INFINITY;
    for level in 1..=MAX_LEVEL {
        let h = 0.5f64.powi(level as i32);
        let odd = (T_MAX / h) as i64;
        for j in (-odd..=odd).filter(|j| j % 2 != 0) {
            let value = term(&f, j as f64 * h);
            sum.add(value);
            abs_sum += value.abs();
            evaluations += 1;
        }
        let current = h * sum.value();
        let floor = TERM_ROUNDING_ULPS * f64::EPSILON * h * abs_sum;
        estimate = (current - previous).abs() + floor;
        if level >= MIN_LEVEL && estimate <= rtol * current.abs() {
            return Ok(QuadratureResult {
                value: current,
                error_estimate: estimate,
                evaluations,
                level,
            });
        }
        previous = current;
    }
    Err(QuadratureError::NotConverged {
        level: MAX_LEVEL,
        estimate,
        requested: rtol,
    })
}

/// $1/\sqrt{1-u^n}$ from $u$ and $c = 1-u$, accurate near both ends.
#[doc(hidden)]
pub fn inverse_rate(n: f64, u: f64, c: f64) -> f64 {
    let ln_u = if c < 0.5 { (-c).ln_1p() } else { u.ln() };
    1.0 / (-(n * ln_u).exp_m1()).sqrt()
}

fn check_positive(name: &'static str, value: f64) -> Result<f64, QuadratureError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(QuadratureError::NotPositive { name, value })
    }
}

/// Paper label `TK-eq` (Sec. IV): the residence time $T_k$ as the integral of $dz/\dot z$ up to
/// the maximum compression, evaluated numerically (tanh-sinh) to [`REQUESTED_RTOL`], without
/// the closed form `compress-time`.
///
/// # Formula
/// ```math
/// $$ T_k = \int_0^{z_k^{max}} \frac{dz_k}{\dot z_k}
///    = \int_0^{z_k^{max}} \frac{dz_k}{\left(\dot z_k^2(0) -
///    \frac{2\zeta_k(n)}{n\mathcal M_k} z_k^n\right)^{1/2}},\qquad
///    z_k^{max} = \left(\frac{n\mathcal M_k}{2\zeta_k(n)}\dot z_k^2(0)\right)^{1/n} $$
/// ```
///
/// # Domain
/// `n > 1`, $\zeta_k, \mathcal M_k, \dot z_k(0) > 0$.
///
/// # Errors
/// [`QuadratureError`] naming the first argument outside its domain, or
/// [`QuadratureError::NotConverged`].
pub fn residence_time_quadrature(
    zeta: f64,
    reduced_mass: f64,
    n: f64,
    zdot0: f64,
) -> Result<QuadratureResult, QuadratureError> {
    residence_time_quadrature_to(zeta, reduced_mass, n, zdot0, REQUESTED_RTOL)
}

/// [`residence_time_quadrature`] to the relative tolerance `rtol`.
///
/// # Errors
/// As [`residence_time_quadrature`], and [`QuadratureError::InvalidTolerance`].
pub fn residence_time_quadrature_to(
    zeta: f64,
    reduced_mass: f64,
    n: f64,
    zdot0: f64,
    rtol: f64,
) -> Result<QuadratureResult, QuadratureError> {
    if !(n.is_finite() && n > 1.0) {
        return Err(QuadratureError::InvalidExponent { value: n });
    }
    let zeta = check_positive("zeta", zeta)?;
    let mass = check_positive("reduced_mass", reduced_mass)?;
    let zdot0 = check_positive("zdot0", zdot0)?;
    let z_max = (n * mass * zdot0 * zdot0 / (2.0 * zeta)).powf(1.0 / n);
    let scale = z_max / zdot0;
    let unit = tanh_sinh_unit(|u, c| inverse_rate(n, u, c), rtol)?;
    let value = scale * unit.value;
    Ok(QuadratureResult {
        value,
        error_estimate: scale * unit.error_estimate
            + (PREFACTOR_ROUNDING_ULPS + 0.5 * z_max.ln().abs()) * f64::EPSILON * value.abs(),
        evaluations: unit.evaluations,
        level: unit.level,
    })
}
