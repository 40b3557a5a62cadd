//! Least-squares fit of a sinusoid to velocity samples, by variable projection.
//!
//! # Model
//! $$ v(t) = c + \omega A \cos(\omega t + \phi)
//!         = c + a \cos(\omega \tau) + b \sin(\omega \tau), \qquad \tau = t - t_\mathrm{mid} $$
//! with `c = 0.5` fixed (the paper's fit, Sec. III A) or free. For fixed `omega` the model is
//! linear in `(c, a, b)` (or `(a, b)`), solved exactly by the normal equations (Cholesky; the
//! time origin at the middle of the samples keeps them well conditioned); the residual sum of
//! squares `R(omega)` of that solution (computed from the explicit residuals, so it stays
//! accurate down to round-off near a perfect fit) is minimised over `omega` by Brent's method
//! inside a bracket found by a downhill search from a starting frequency (G. H. Golub and V.
//! Pereyra, "The differentiation of pseudo-inverses and nonlinear least squares problems whose
//! variables separate", SIAM J. Numer. Anal. 10 (1973) 413-432).

use super::minimum::{bracket_minimum, minimize};
use super::ObserveError;

/// Relative tolerance of omega in Brent's minimiser.
const OMEGA_REL_TOL: f64 = 1e-10;
/// Absolute tolerance of omega in Brent's minimiser.
const OMEGA_ABS_TOL: f64 = 1e-14;
/// Iteration cap of Brent's minimiser.
const MAX_ITERATIONS: usize = 200;
/// Expansion cap of the downhill bracket search.
const MAX_EXPANSIONS: usize = 60;
/// First step of the bracket search, as a fraction of the spacing `2 pi / W` of the side lobes
/// of `R(omega)` (W the sampled span): small enough to stay in the main lobe.
const FIRST_STEP_OF_LOBE: f64 = 0.1;

/// A fitted sinusoid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct SineFit {
    /// The angular frequency.
    pub omega: f64,
    /// The constant `c` (0.5 when fixed).
    pub constant: f64,
    /// `A` of `omega A cos(omega t + phi)`.
    pub amplitude: f64,
    /// `phi`, in (-pi, pi].
    pub phase: f64,
    /// Root-mean-square residual over the samples.
    pub rms: f64,
}

/// The linear part of the fit at a fixed omega: parameters and residual sum of squares.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Linear {
    c: f64,
    a: f64,
    b: f64,
    ssr: f64,
}

/// Fits the model to `samples` `(t, v)`, `constant = Some(c)` fixing the constant, starting the
/// search for omega at `omega0 > 0`.
pub(crate) fn fit_sine(
    samples: &[(f64, f64)],
    constant: Option<f64>,
    omega0: f64,
) -> Result<SineFit, ObserveError> {
    let (Some(&(first, _)), Some(&(last, _))) = (samples.first(), samples.last()) else {
        return Err(ObserveError::TooFewSamples {
            found: 0,
            needed: 4,
        });
    };
    let t_mid = 0.5 * (first + last);
    let span = last - first;
    let ssr = |omega: f64| linear_fit(samples, t_mid, constant, omega).map(|l| l.ssr);
    let step = FIRST_STEP_OF_LOBE * 2.0 * std::f64::consts::PI / span;
    let bracket = bracket_minimum(ssr, omega0, step, 0.0, MAX_EXPANSIONS)
        .ok_or(ObserveError::FitBracket { start: omega0 })?;
    let min = minimize(
        |w| ssr(w).unwrap_or(f64::INFINITY),
        bracket,
        OMEGA_REL_TOL,
        OMEGA_ABS_TOL,
        MAX_ITERATIONS,
    );
    if !min.converged {
        return Err(ObserveError::FitNotConverged {
            omega: min.x,
            iterations: min.iterations,
        });
    }
    let omega = min.x;
    let lin = linear_fit(samples, t_mid, constant, omega)
        .ok_or(ObserveError::FitBracket { start: omega0 })?;
    let psi = lin.b.atan2(lin.a);
    let phase = wrap_phase(-(omega * t_mid) - psi);
    Ok(SineFit {
        omega,
        constant: lin.c,
        amplitude: lin.a.hypot(lin.b) / omega,
        phase,
        rms: (lin.ssr / samples.len() as f64).sqrt(),
    })
}

/// `a cos(w tau) + b sin(w tau) = R cos(w tau - psi)`, `psi = atan2(b, a)`; with
/// `tau = t - t_mid` the phase of `cos(w t + phi)` is `phi = -w t_mid - psi`, wrapped here.
fn wrap_phase(phi: f64) -> f64 {
    let two_pi = 2.0 * std::f64::consts::PI;
    let r = phi.rem_euclid(two_pi);
    if r > std::f64::consts::PI {
        r - two_pi
    } else {
        r
    }
}

/// The exact linear least-squares fit at `omega` (`None` if the normal equations are singular
/// or a value is not finite).
fn linear_fit(
    samples: &[(f64, f64)],
    t_mid: f64,
    constant: Option<f64>,
    omega: f64,
) -> Option<Linear> {
    let basis = |t: f64| {
        let (s, c) = (omega * (t - t_mid)).sin_cos();
        [1.0, c, s]
    };
    let (c, a, b) = match constant {
        Some(c0) => {
            let [a, b] = solve_normal::<2>(
                samples,
                |t| {
                    let [_, c, s] = basis(t);
                    [c, s]
                },
                c0,
            )?;
            (c0, a, b)
        }
        None => {
            let [c, a, b] = solve_normal::<3>(samples, basis, 0.0)?;
            (c, a, b)
        }
    };
    let ssr = samples
        .iter()
        .map(|&(t, v)| {
            let [_, cs, sn] = basis(t);
            let r = v - c - a * cs - b * sn;
            r * r
        })
        .sum::<f64>();
    ssr.is_finite().then_some(Linear { c, a, b, ssr })
}

/// Solves the normal equations of `v - offset ~ sum_k p_k phi_k(t)` by Cholesky.
fn solve_normal<const K: usize>(
    samples: &[(f64, f64)],
    phi: impl Fn(f64) -> [f64; K],
    offset: f64,
) -> Option<[f64; K]> {
    let mut g = [[0.0f64; K]; K];
    let mut r = [0.0f64; K];
    for &(t, v) in samples {
        let f = phi(t);
        for i in 0..K {
            r[i] += f[i] * (v - offset);
            for j in 0..=i {
                g[i][j] += f[i] * f[j];
            }
        }
    }
    cholesky_solve(g, r)
}

/// Solves `G p = r` for symmetric positive definite `G` (lower triangle used).
fn cholesky_solve<const K: usize>(mut g: [[f64; K]; K], mut r: [f64; K]) -> Option<[f64; K]> {
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    for j in 0..K {
        let d = g[j][j] - dot(&g[j][..j], &g[j][..j]);
        if !(d > 0.0 && d.is_finite()) {
            return None;
        }
        let d = d.sqrt();
        g[j][j] = d;
        for i in j + 1..K {
            let s = g[i][j] - dot(&g[i][..j], &g[j][..j]);
            g[i][j] = s / d;
        }
    }
    for i in 0..K {
        r[i] = (r[i] - dot(&g[i][..i], &r[..i])) / g[i][i];
    }
    for i in (0..K).rev() {
        let s: f64 = (i + 1..K).map(|k| g[k][i] * r[k]).sum();
        r[i] = (r[i] - s) / g[i][i];
    }
    Some(r)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sine(c: f64, omega: f64, amp: f64, phi: f64, n: usize, t0: f64, t1: f64) -> Vec<(f64, f64)> {
        (0..n)
            .map(|k| {
                let t = t0 + (t1 - t0) * k as f64 / (n - 1) as f64;
                (t, c + omega * amp * (omega * t + phi).cos())
            })
            .collect()
    }

    #[test]
    fn exact_sinusoid_is_recovered_from_a_start_five_percent_off() {
        // v = 0.5 + 7.3 * 0.03 cos(7.3 t - 1.1) on [1, 5] (4.6 periods), start omega = 7.0.
        let s = sine(0.5, 7.3, 0.03, -1.1, 500, 1.0, 5.0);
        let fit = fit_sine(&s, Some(0.5), 7.0);
        let Ok(fit) = fit else { panic!("{fit:?}") };
        assert!((fit.omega / 7.3 - 1.0).abs() < 1e-10, "{fit:?}");
        assert!((fit.amplitude - 0.03).abs() < 1e-10);
        assert!((fit.phase + 1.1).abs() < 1e-9);
        // omega is found to ~1e-12 relative, which leaves an RMS residual of about
        // omega A * d_omega * t ~ 0.22 * 1e-11 * 3 ~ 1e-12.
        assert!(fit.rms < 1e-11, "{fit:?}");
    }

    #[test]
    fn free_constant_is_recovered() {
        let s = sine(0.62, 12.0, 0.01, 0.4, 400, 0.0, 2.0);
        let Ok(free) = fit_sine(&s, None, 11.5) else {
            panic!("free fit failed")
        };
        assert!((free.omega / 12.0 - 1.0).abs() < 1e-10, "{free:?}");
        assert!((free.constant - 0.62).abs() < 1e-10);
        // With the constant wrongly fixed at 0.5 the residual is about the 0.12 offset.
        let Ok(fixed) = fit_sine(&s, Some(0.5), 11.5) else {
            panic!("fixed fit failed")
        };
        assert!(fixed.rms > 0.1 && fixed.rms < 0.13, "{fixed:?}");
    }

    #[test]
    fn cholesky_solves_a_known_system() {
        // [[4, 2], [2, 3]] p = [2, 1]  =>  p = [0.5, 0] ... check: 4*0.5 + 2*0 = 2, 2*0.5 = 1.
        let p = cholesky_solve([[4.0, 0.0], [2.0, 3.0]], [2.0, 1.0]);
        assert_eq!(p, Some([0.5, 0.0]));
        assert_eq!(cholesky_solve([[0.0]], [1.0]), None);
    }
}
