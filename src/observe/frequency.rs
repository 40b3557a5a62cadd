//! The oscillation frequency of the small granule of the three-grain chain (Sec. III A,
//! Fig. 3 (figure2)); definitions on [`FrequencyObserver`].

use super::fit::fit_sine;
use super::peaks::sample_theta;
use super::{ObserveError, SAMPLES_PER_STEP};
use crate::integrate::{EventKind, Flow, Observer, Segment};
use crate::numerics::sign_change;
use std::f64::consts::PI;

/// The fewest uniform samples of `v_2` kept on a window (see [`FrequencyObserver`]).
pub const WINDOW_MIN_SAMPLES: usize = 400;
/// The first sampling interval of `v_2` on the window.
pub const WINDOW_INITIAL_DT: f64 = 1e-6;
/// The fewest samples the fit accepts.
const MIN_FIT_SAMPLES: usize = 16;
/// The constant of the paper's fit.
const PAPER_CONSTANT: f64 = 0.5;
/// A cap on the crossings searched for in one step (u oscillates far more slowly than a
/// step; the cap only guards against a u that is zero up to round-off).
const MAX_CROSSINGS_PER_STEP: usize = 64;
/// Crossings preallocated (more are stored, with an occasional reallocation).
const CROSSINGS_CAPACITY: usize = 1024;

/// A zero crossing of `u`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Crossing {
    /// The first time known to have the new sign.
    pub t: f64,
    /// From `u <= 0` to `u > 0`.
    pub upward: bool,
}

/// The frequencies of the small granule on the window (definitions on [`FrequencyObserver`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frequencies {
    /// The window `W = (t_a, t_b)`.
    pub window: (f64, f64),
    /// `2 pi` times the full periods between the first and last upward crossing of u, over
    /// their time difference.
    pub omega_mean: f64,
    /// `pi` over the shortest interval between consecutive crossings of u.
    pub omega_max: f64,
    /// omega of the fit `0.5 + omega A cos(omega t + phi)`.
    pub omega_fit: f64,
    /// omega of the fit `c + omega A cos(omega t + phi)`, `c` free.
    pub omega_fit_free: f64,
    /// RMS residual of the fit with the constant fixed at 0.5.
    pub fit_residual: f64,
    /// `A` of the fit with the constant fixed.
    pub fit_amplitude: f64,
    /// `phi` of the fit with the constant fixed, in (-pi, pi].
    pub fit_phase: f64,
    /// The constant of the free fit.
    pub fit_constant_free: f64,
    /// Number of zero crossings of u on the window.
    pub crossings: usize,
}

/// Where the observer is in the run.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Phase {
    BeforeWindow,
    Open { start: f64 },
    Closed { start: f64, end: f64 },
}

/// Observes the three-grain chain's small granule on the window `W`; says [`Flow::Stop`] once
/// the window has closed.
///
/// # Definitions (DESIGN.md section 3)
/// Grains (left, small, right) = (0, 1, 2) (granules 1, 2, 3). With `d_1 = x_1 - x_2` and
/// `d_2 = x_2 - x_3` the overlaps of contacts 1-2 and 2-3:
/// - the window `W = [t_a, t_b]`: `t_a` the first time both contacts are closed
///   (`min(d_1, d_2) > 0`), `t_b` the first time after `t_a` that either opens (`min <= 0`, or a
///   release event of either contact ends a step);
/// - on `W`, the relative velocity
///   $$ u(t) = v_2(t) - \tfrac12 \big(v_1(t) + v_3(t)\big) $$
///   and its zero crossings (upward: from `u <= 0` to `u > 0`; downward: the reverse);
/// - `omega_mean` = `2 pi (n_up - 1) / (t_up,last - t_up,first)`, the number of full periods
///   between the first and last upward crossing over their time difference;
/// - `omega_max` = `pi / min_i (t_{i+1} - t_i)` over consecutive crossings (either direction);
/// - `omega_fit`: the least-squares fit over `W` of the paper's
///   $$ v_2(t) = 0.5 + \omega A \cos(\omega t + \phi) $$
///   in `(A, omega, phi)`, and `omega_fit_free` the same with the constant free;
///   `fit_residual` the RMS residual of the first. Minimised by variable projection: for fixed
///   omega the model is linear in the other parameters and solved exactly; the residual is
///   then minimised over omega by Brent's method inside a downhill bracket from `omega_mean`.
///
/// # Method
/// Window ends and crossings are bracketed on theta = j/8 of the part of each step inside `W`
/// and located by root finding to [`time_tolerance`](super::time_tolerance); a sign change
/// between two consecutive steps' shared point counts at the step start. `v_2` is sampled on
/// `W` on the uniform grid `t_a + k dt`; `dt` starts at [`WINDOW_INITIAL_DT`] and doubles
/// (dropping every other sample) whenever more than `2 WINDOW_MIN_SAMPLES` accumulate, so a
/// window longer than `WINDOW_MIN_SAMPLES * WINDOW_INITIAL_DT` ends with between
/// [`WINDOW_MIN_SAMPLES`] and `2 WINDOW_MIN_SAMPLES + 1` uniform samples, whatever its length.
#[derive(Debug, Clone)]
pub struct FrequencyObserver {
    phase: Phase,
    reached: Option<f64>,
    last_u: f64,
    crossings: Vec<Crossing>,
    samples: Vec<(f64, f64)>,
    sample_dt: f64,
    grains: Option<usize>,
}

impl Default for FrequencyObserver {
    fn default() -> Self {
        Self::new()
    }
}

/// `min(d_1, d_2)`: positive exactly when both contacts are closed.
fn closed(segment: &Segment<'_>, theta: f64) -> f64 {
    segment.overlap(0, theta).min(segment.overlap(1, theta))
}

/// `u = v_2 - (v_1 + v_3) / 2`.
fn u(segment: &Segment<'_>, theta: f64) -> f64 {
    let (l, s, r) = (
        segment.velocity(0, theta),
        segment.velocity(1, theta),
        segment.velocity(2, theta),
    );
    s - 0.5 * (l + r)
}

/// The first theta in `[lo, hi]` where `f` leaves the sign class it has at `lo` (classes
/// `f > 0` and `f <= 0`), from samples at `lo + (hi - lo) j / 8` and root finding.
fn first_sign_change(
    segment: &Segment<'_>,
    f: impl Fn(f64) -> f64,
    lo: f64,
    hi: f64,
) -> Option<f64> {
    let at = |j: usize| lo + (hi - lo) * sample_theta(j);
    let mut f_prev = f(lo);
    for j in 1..=SAMPLES_PER_STEP {
        let th = at(j);
        let fj = f(th);
        if (fj > 0.0) != (f_prev > 0.0) {
            let b = sign_change(&f, (at(j - 1), f_prev), (th, fj), segment.theta_tolerance());
            return Some(b.after);
        }
        f_prev = fj;
    }
    None
}

impl FrequencyObserver {
    /// An observer waiting for the window to open.
    pub fn new() -> Self {
        FrequencyObserver {
            phase: Phase::BeforeWindow,
            reached: None,
            last_u: f64::NAN,
            crossings: Vec::with_capacity(CROSSINGS_CAPACITY),
            samples: Vec::with_capacity(2 * WINDOW_MIN_SAMPLES + 2),
            sample_dt: WINDOW_INITIAL_DT,
            grains: None,
        }
    }

    /// The window, once it has opened: `(t_a, Some(t_b))` when closed, `(t_a, None)` while open.
    pub fn window(&self) -> Option<(f64, Option<f64>)> {
        match self.phase {
            Phase::BeforeWindow => None,
            Phase::Open { start } => Some((start, None)),
            Phase::Closed { start, end } => Some((start, Some(end))),
        }
    }

    /// The zero crossings of u found so far, in time order.
    pub fn crossings(&self) -> &[Crossing] {
        &self.crossings
    }

    /// The uniform samples `(t, v_2)` on the window so far.
    pub fn samples(&self) -> &[(f64, f64)] {
        &self.samples
    }

    /// The theta where the window opens in this step, if it does.
    fn find_start(segment: &Segment<'_>) -> Option<f64> {
        if closed(segment, 0.0) > 0.0 {
            return Some(0.0);
        }
        first_sign_change(segment, |th| closed(segment, th), 0.0, 1.0)
    }

    /// The theta where the window closes in this step (from `lo` on), if it does.
    fn find_end(segment: &Segment<'_>, lo: f64) -> Option<f64> {
        let released = segment
            .events()
            .iter()
            .any(|e| e.kind == EventKind::Release && e.contact <= 1);
        let by_overlap = if closed(segment, lo) <= 0.0 {
            Some(lo)
        } else {
            first_sign_change(segment, |th| closed(segment, th), lo, 1.0)
        };
        by_overlap.or(released.then_some(1.0))
    }

    /// Crossings and samples on `[lo, hi]` of a step inside the window.
    fn observe_open(&mut self, segment: &Segment<'_>, start: f64, lo: f64, hi: f64) {
        let u_lo = u(segment, lo);
        if (u_lo > 0.0) != (self.last_u > 0.0) && !self.last_u.is_nan() {
            self.crossings.push(Crossing {
                t: segment.time(lo),
                upward: u_lo > 0.0,
            });
        }
        let mut from = lo;
        for _ in 0..MAX_CROSSINGS_PER_STEP {
            let Some(th) = first_sign_change(segment, |t| u(segment, t), from, hi) else {
                break;
            };
            let upward = u(segment, th) > 0.0;
            self.crossings.push(Crossing {
                t: segment.time(th),
                upward,
            });
            if th >= hi {
                break;
            }
            from = th;
        }
        self.last_u = u(segment, hi);
        self.sample(segment, start, segment.time(hi));
    }

    /// Samples `v_2` at `start + k dt` up to `t_hi`.
    fn sample(&mut self, segment: &Segment<'_>, start: f64, t_hi: f64) {
        loop {
            let t = start + self.samples.len() as f64 * self.sample_dt;
            if t > t_hi {
                break;
            }
            self.samples
                .push((t, segment.velocity(1, segment.theta_at(t))));
            if self.samples.len() > 2 * WINDOW_MIN_SAMPLES {
                self.decimate();
            }
        }
    }

    /// Keeps every other sample and doubles `dt`.
    fn decimate(&mut self) {
        let kept = self.samples.len().div_ceil(2);
        for k in 0..kept {
            self.samples[k] = self.samples[2 * k];
        }
        self.samples.truncate(kept);
        self.sample_dt *= 2.0;
    }

    /// The frequencies of the window.
    ///
    /// # Errors
    /// [`ObserveError::TooFewGrains`], [`ObserveError::WindowNeverOpened`],
    /// [`ObserveError::WindowNotClosed`], [`ObserveError::TooFewCrossings`] (fewer than 2),
    /// [`ObserveError::TooFewUpwardCrossings`] (fewer than 2), [`ObserveError::TooFewSamples`],
    /// and the fit's [`ObserveError::FitBracket`] and [`ObserveError::FitNotConverged`].
    pub fn result(&self) -> Result<Frequencies, ObserveError> {
        if let Some(grains) = self.grains {
            return Err(ObserveError::TooFewGrains { grains });
        }
        let (start, end) = match self.phase {
            Phase::BeforeWindow => {
                return Err(ObserveError::WindowNeverOpened {
                    reached: self.reached,
                })
            }
            Phase::Open { start } => {
                return Err(ObserveError::WindowNotClosed {
                    start,
                    reached: self.reached.unwrap_or(start),
                })
            }
            Phase::Closed { start, end } => (start, end),
        };
        let omega_max = self.omega_max(start, end)?;
        let omega_mean = self.omega_mean(start, end)?;
        if self.samples.len() < MIN_FIT_SAMPLES {
            return Err(ObserveError::TooFewSamples {
                found: self.samples.len(),
                needed: MIN_FIT_SAMPLES,
            });
        }
        let fixed = fit_sine(&self.samples, Some(PAPER_CONSTANT), omega_mean)?;
        let free = fit_sine(&self.samples, None, fixed.omega)?;
        Ok(Frequencies {
            window: (start, end),
            omega_mean,
            omega_max,
            omega_fit: fixed.omega,
            omega_fit_free: free.omega,
            fit_residual: fixed.rms,
            fit_amplitude: fixed.amplitude,
            fit_phase: fixed.phase,
            fit_constant_free: free.constant,
            crossings: self.crossings.len(),
        })
    }

    fn omega_max(&self, start: f64, end: f64) -> Result<f64, ObserveError> {
        let shortest = self
            .crossings
            .windows(2)
            .map(|w| w[1].t - w[0].t)
            .fold(f64::INFINITY, f64::min);
        if self.crossings.len() < 2 {
            return Err(ObserveError::TooFewCrossings {
                found: self.crossings.len(),
                needed: 2,
                start,
                end,
            });
        }
        Ok(PI / shortest)
    }

    fn omega_mean(&self, start: f64, end: f64) -> Result<f64, ObserveError> {
        let mut up = self.crossings.iter().filter(|c| c.upward);
        let count = up.clone().count();
        match (up.next(), up.next_back()) {
            (Some(f), Some(l)) if count >= 2 => Ok(2.0 * PI * (count - 1) as f64 / (l.t - f.t)),
            _ => Err(ObserveError::TooFewUpwardCrossings {
                found: count,
                needed: 2,
                start,
                end,
            }),
        }
    }
}

impl Observer for FrequencyObserver {
    fn observe(&mut self, segment: &Segment<'_>) -> Flow {
        if segment.len() < 3 {
            self.grains = Some(segment.len());
            return Flow::Continue;
        }
        self.reached = Some(segment.t1());
        let (start, lo) = match self.phase {
            Phase::Closed { .. } => return Flow::Stop,
            Phase::Open { start } => (start, 0.0),
            Phase::BeforeWindow => match Self::find_start(segment) {
                Some(th) => (segment.time(th), th),
                None => return Flow::Continue,
            },
        };
        let end = Self::find_end(segment, lo);
        let hi = end.unwrap_or(1.0);
        self.observe_open(segment, start, lo, hi);
        self.phase = match end {
            Some(th) => Phase::Closed {
                start,
                end: segment.time(th),
            },
            None => Phase::Open { start },
        };
        if end.is_some() {
            Flow::Stop
        } else {
            Flow::Continue
        }
    }
}

#[cfg(test)]
#[path = "frequency_tests.rs"]
mod tests;
