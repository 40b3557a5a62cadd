//! Predicting the next step's contact event, so that the change of variable starts without a
//! wasted attempt.
//!
//! Without a prediction, the step that contains an onset or a release is first attempted in
//! time, its event found on that attempt's dense output, and the attempt thrown away for a
//! step in the overlap (or its root) that lands on the event. After an accepted step in time,
//! the step's interpolant, extrapolated over the next step, usually shows that event already:
//! the next step then starts in the treatment's variable at once. The prediction only chooses
//! the independent variable of the next attempt; the attempt's own error estimate, the guard
//! of the change of variable and the event search on its dense output decide as for any other
//! attempt, so a wrong prediction costs at most a rejected attempt and changes no result's
//! exactness.

use super::events::direction;
use super::{Contact, Stepper};
use crate::integrate::dense::{horner7, EventKind, NO_SLOT};

/// How far the interpolant is extrapolated, in units of the step it describes: as far as the
/// controller lets the next step grow (2 steps, measured, left a third of the retakes on the
/// canonical scene at rtol 1e-8).
const PREDICT_REACH: f64 = 5.0;
/// Samples over the extrapolated range (as many as the event search uses within a step).
const PREDICT_SAMPLES: usize = 8;
/// Bisections that narrow a predicted crossing down (its time need not be precise: the
/// treatment's step lands on the event by construction).
const PREDICT_BISECTIONS: usize = 12;
/// A contact is looked at only if its overlap, moving on at its present relative velocity for
/// this many times the extrapolated range, would cross: a cheap filter that leaves the
/// polynomial to the few contacts near an event (one it misses is found as without a
/// prediction).
const PREDICT_LINEAR_MARGIN: f64 = 2.0;

/// The accepted step's interpolant, read at `theta >= 1`. Valid until the integrated set or
/// the step's arrays change (the next `gather`).
struct Extrapolation<'s, 'a> {
    s: &'s Stepper<'a>,
    t0: f64,
    h: f64,
    nc: usize,
}

impl Extrapolation<'_, '_> {
    fn position(&self, g: usize, th: f64) -> f64 {
        let s = self.s;
        match s.slot[g] {
            NO_SLOT => s.x_ref[g] + s.v[g] * (self.t0 + th * self.h - s.t_ref[g]),
            sl => s.y0[sl as usize] + horner7(&s.coeffs, self.nc, sl as usize, th),
        }
    }

    fn velocity(&self, g: usize, th: f64) -> f64 {
        let s = self.s;
        let m = (self.nc - 1) / 2;
        match s.slot[g] {
            NO_SLOT => s.v[g],
            sl => {
                let k = m + sl as usize;
                s.y0[k] + horner7(&s.coeffs, self.nc, k, th)
            }
        }
    }

    /// `sign * overlap`, positive past the event.
    fn past(&self, j: usize, sign: f64, th: f64) -> f64 {
        sign * (self.position(j, th) - self.position(j + 1, th))
    }

    fn relative_velocity(&self, j: usize, th: f64) -> f64 {
        self.velocity(j, th) - self.velocity(j + 1, th)
    }

    /// The first crossing of contact `j` in the direction `sign` on `(1, th_max]`, sampled.
    fn crossing(&self, j: usize, sign: f64, th_max: f64) -> Option<f64> {
        let at = |i: usize| 1.0 + (th_max - 1.0) * i as f64 / PREDICT_SAMPLES as f64;
        let mut prev = (1.0, self.past(j, sign, 1.0));
        if prev.1 > 0.0 {
            return None;
        }
        for i in 1..=PREDICT_SAMPLES {
            let th = at(i);
            let g = self.past(j, sign, th);
            if g > 0.0 {
                let (mut lo, mut hi) = (prev.0, th);
                for _ in 0..PREDICT_BISECTIONS {
                    let mid = 0.5 * (lo + hi);
                    if self.past(j, sign, mid) > 0.0 {
                        hi = mid;
                    } else {
                        lo = mid;
                    }
                }
                return Some(hi);
            }
            prev = (th, g);
        }
        None
    }
}

impl Stepper<'_> {
    /// After an accepted step in time from `t0` (no event at its end, the integrated set
    /// unchanged): the earliest contact event the extrapolated interpolant shows within the
    /// next step. When it is one the change of variable treats, the next step is taken in
    /// that variable. Returns whether it is.
    pub(super) fn predict_treatment(&mut self, t0: f64) -> bool {
        // With the window off (the debug switch), grains outside it are read from the
        // interpolant rather than from their exact free flight: an ulp there would change the
        // decisions the two modes must share, so that run finds its events without prediction.
        if !self.window {
            return false;
        }
        let h_old = self.t - t0;
        let h_next = self
            .h
            .min(self.settings.max_step)
            .min(self.limit().0 - self.t);
        if !(h_old > 0.0 && h_next > 0.0) {
            return false;
        }
        let th_max = 1.0 + (h_next / h_old).min(PREDICT_REACH);
        let reach = (th_max - 1.0) * h_old;
        // The linear filter first: the interior of the step's continuous extension is built
        // only when some contact is left for the polynomial.
        let mut suspects = std::mem::take(&mut self.suspects);
        suspects.clear();
        self.refresh_searched();
        self.searched_contacts(None, |j, kind| {
            let sign = direction(kind);
            let d = self.position_now(j) - self.position_now(j + 1);
            let dv = self.v[j] - self.v[j + 1];
            if sign * d + PREDICT_LINEAR_MARGIN * (sign * dv).max(0.0) * reach > 0.0 {
                suspects.push(j);
            }
        });
        if suspects.is_empty() {
            self.suspects = suspects;
            return false;
        }
        self.interior();
        let ex = Extrapolation {
            s: self,
            t0,
            h: h_old,
            nc: 2 * self.act.len() + 1,
        };
        let mut best: Option<(usize, EventKind, f64)> = None;
        // The earliest crossing among the others, to tell a tie.
        let mut runner_up = f64::INFINITY;
        for &j in &suspects {
            let kind = match self.contacts[j] {
                Contact::Closed => EventKind::Release,
                _ => EventKind::Onset,
            };
            let sign = direction(kind);
            // Every contact is sampled over the same range, so that two crossings that are mirror
            // images (tied releases) are found at the same theta and seen as a tie.
            let Some(th) = ex.crossing(j, sign, th_max) else {
                continue;
            };
            // The event search skips a weak crossing between two grains of the window, and a
            // weak release: no step ends there, so it predicts nothing either.
            let both = self.both_members(j);
            let dv = ex.relative_velocity(j, th);
            let skipped = (kind == EventKind::Release || both) && self.is_weak(j, dv, h_next);
            if skipped {
                continue;
            }
            match best {
                Some(b) if th >= b.2 => runner_up = runner_up.min(th),
                _ => {
                    runner_up = runner_up.min(best.map_or(f64::INFINITY, |b| b.2));
                    best = Some((j, kind, th));
                }
            }
        }
        let resolution =
            (th_max - 1.0) / (PREDICT_SAMPLES as f64 * (1u64 << PREDICT_BISECTIONS) as f64);
        let chosen = best.filter(|&(j, kind, th)| {
            // Two events closer than the prediction resolves (tied releases of a symmetric
            // collision): which comes first is for the event search on the attempt's own
            // dense output to say.
            if runner_up - th <= 2.0 * resolution {
                return false;
            }
            let sign = direction(kind);
            let monotone = (0..=PREDICT_SAMPLES)
                .map(|i| 1.0 + (th - 1.0) * i as f64 / PREDICT_SAMPLES as f64)
                .all(|x| sign * ex.relative_velocity(j, x) > 0.0);
            monotone && !self.is_weak(j, ex.relative_velocity(j, th), h_next)
        });
        self.suspects = suspects;
        let Some((j, kind, _)) = chosen else {
            return false;
        };
        let d0 = self.position_now(j) - self.position_now(j + 1);
        self.enter_treatment(j, kind, d0)
    }
}
