//! `arrival_time` of one large granule.
//!
//! # Definition
//! For large index `k >= 2` (large granules counted from 1), with
//! $$ g_k(t) = v_{L_k}(t) - v_{L_{k-1}}(t), $$
//! the arrival time is the first `t > 0` at which `g_k` crosses from `g_k <= 0` to `g_k > 0`
//! with `v_{L_k}(t) > 10^{-6}` ([`ARRIVAL_GUARD`]) at the crossing. The guard is checked at
//! each crossing: a crossing below it (round-off ahead of the pulse) is skipped and the search
//! goes on. None for `k = 1`, and None while no such crossing has happened.
//!
//! # Method
//! `g_k` is sampled at theta = j/8 of every step in which either granule is integrated; a
//! sample pair with `g <= 0` then `g > 0` is refined by [`sign_change`], and the
//! arrival is the final bracket's `after` end (the first time known to have `g > 0`). A sign
//! change between the end of one step and the start of the next (two interpolants that differ
//! by round-off at the shared point) counts as a crossing at the step start. A step whose exact
//! bounds rule a crossing out (`Arrival::may_cross`) is not sampled.

use super::peaks::sample_theta;
use super::{ARRIVAL_GUARD, SAMPLES_PER_STEP};
use crate::integrate::Segment;
use crate::numerics::sign_change;

/// The first theta in `(0, 1]` at which `g` (with `g(0) = g0`) crosses from `<= 0` to `> 0`
/// and `passes` holds: `g` sampled at theta = j/8, a sample pair with `g <= 0` then `g > 0`
/// refined by [`sign_change`] to `tol`, the final bracket's `after` end tested (a crossing
/// that fails the test is skipped and the search goes on). None without such a crossing.
pub(crate) fn first_guarded_rise(
    g: impl Fn(f64) -> f64,
    g0: f64,
    tol: f64,
    passes: impl Fn(f64) -> bool,
) -> Option<f64> {
    let mut g_prev = g0;
    for j in 1..=SAMPLES_PER_STEP {
        let gj = g(sample_theta(j));
        if g_prev <= 0.0 && gj > 0.0 {
            let b = sign_change(
                &g,
                (sample_theta(j - 1), g_prev),
                (sample_theta(j), gj),
                tol,
            );
            if passes(b.after) {
                return Some(b.after);
            }
        }
        g_prev = gj;
    }
    None
}

/// The arrival of one large granule.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Arrival {
    /// The previous large granule (from 0).
    pub previous: usize,
    /// The arriving large granule (from 0).
    pub grain: usize,
    /// The arrival time, once known.
    pub time: Option<f64>,
    /// `g` at the end of the last step (NaN before the first).
    last_g: f64,
}

impl Arrival {
    pub fn new(previous: usize, grain: usize) -> Self {
        Arrival {
            previous,
            grain,
            time: None,
            last_g: f64::NAN,
        }
    }

    fn g(&self, segment: &Segment<'_>, theta: f64) -> f64 {
        segment.velocity(self.grain, theta) - segment.velocity(self.previous, theta)
    }

    fn guard_passed(&self, segment: &Segment<'_>, theta: f64) -> bool {
        segment.velocity(self.grain, theta) > ARRIVAL_GUARD
    }

    /// Whether `g` may cross from `<= 0` to `> 0` inside the step with the arriving granule
    /// above the guard: false when neither granule is integrated (both velocities are then
    /// constant), and, from exact bounds of the interpolants
    /// ([`Segment::velocity_difference_range`], [`Segment::velocity_bound`]), when `g` stays
    /// `<= 0`, when it starts and stays `> 0`, or when the arriving granule stays at or below
    /// the guard. The samples would find no crossing there either.
    fn may_cross(&self, segment: &Segment<'_>, g0: f64) -> bool {
        if !(segment.is_integrated(self.grain) || segment.is_integrated(self.previous)) {
            return false;
        }
        // The guard first: ahead of the pulse it decides alone, from the cheaper bound.
        if !segment.velocity_may_exceed(self.grain, ARRIVAL_GUARD) {
            return false;
        }
        let (lo, hi) = segment.velocity_difference_range(self.grain, self.previous);
        hi > 0.0 && !(g0 > 0.0 && lo > 0.0)
    }

    /// Takes one step into account (nothing once the arrival is known).
    pub fn update(&mut self, segment: &Segment<'_>) {
        if self.time.is_some() || self.grain.max(self.previous) >= segment.len() {
            return;
        }
        let g0 = self.g(segment, 0.0);
        if self.last_g <= 0.0 && g0 > 0.0 && self.guard_passed(segment, 0.0) {
            self.time = Some(segment.t0());
            return;
        }
        if self.may_cross(segment, g0) {
            let crossing = first_guarded_rise(
                |th| self.g(segment, th),
                g0,
                segment.theta_tolerance(),
                |th| self.guard_passed(segment, th),
            );
            if let Some(th) = crossing {
                self.time = Some(segment.time(th));
                return;
            }
        }
        self.last_g = self.g(segment, 1.0);
    }
}
