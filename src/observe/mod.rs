//! Observables located on the integrator's dense output (DESIGN.md section 3).
//!
//! Every observer here implements [`Observer`]: the integrator hands it the dense output
//! ([`Segment`]) of each accepted step, in order. Nothing is read off a time grid: sign
//! changes are bracketed on a few interior points of every step (theta = j/8, j = 0..8, see
//! [`SAMPLES_PER_STEP`]) and at the step ends, then located by root finding on the dense output
//! to [`time_tolerance`] = max(1e-12, 4 ulp(t)) in time (Brent's method,
//! [`crate::numerics::sign_change`]; the frequency fit uses Brent's minimiser).
//!
//! - [`Recorder`]: per granule `peak_velocity`, `peak_time`, `arrival_time`, `residence_time`,
//!   `final_velocity`, collected as [`Granule`] rows.
//! - [`FrequencyObserver`]: the oscillation frequency of the small granule of the three-grain
//!   chain (Sec. III A, Fig. 3 (figure2)): `omega_mean`, `omega_max`, `omega_fit`.
//! - [`TrajectorySampler`]: `t`, `x` and `v` of every granule every `dt`, for figures and CSV.
//! - [`Tee`]: several observers in one run.
//!
//! Granules are indexed from 0 inside the crate and numbered from 1 in every output, as in the
//! paper; a "large index" counts large granules only, from 1.
//!
//! Precision: located times are as exact as the dense output they are located on; the
//! observers add at most [`time_tolerance`] to that.

mod arrivals;
pub(crate) use arrivals::first_guarded_rise;
mod fit;
mod frequency;
mod minimum;
mod peaks;
mod recorder;
mod trajectory;

#[cfg(test)]
mod testkit;

pub use crate::numerics::{time_tolerance, ulp, TIME_RESOLUTION};
pub use frequency::{
    Crossing, Frequencies, FrequencyObserver, WINDOW_INITIAL_DT, WINDOW_MIN_SAMPLES,
};
pub use recorder::{Granule, ObserveSpec, Recorder, Selection};
pub use trajectory::{TrajectoryRow, TrajectorySampler};

use crate::integrate::{Flow, Observer, Segment};
use thiserror::Error;

/// Sub-intervals per step on which sign changes are bracketed before root finding: each step
/// is sampled at theta = j / 8, j = 0..=8 (both ends included).
pub const SAMPLES_PER_STEP: usize = 8;

/// The velocity guard of `arrival_time`: a crossing counts only where the arriving granule's
/// velocity exceeds it, which keeps round-off ahead of the pulse out (DESIGN.md section 3).
pub const ARRIVAL_GUARD: f64 = 1e-6;

/// Invalid observer input, or an observable that the run did not determine. Contacts and
/// granules are numbered from 1 in the messages.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ObserveError {
    /// A [`Selection::List`] index outside the chain.
    #[error("grains: index {index} (from 0) selected, allowed: below {grains} (the chain's size)")]
    GrainOutOfRange { index: usize, grains: usize },
    /// `stop_when_arrived` without `arrivals`: nothing to wait for.
    #[error("stop_when_arrived: needs arrivals = true (allowed: false when arrivals is false)")]
    StopWithoutArrivals,
    /// A trajectory sampling interval that is not a positive finite number.
    #[error("sample-dt: {value}, allowed: finite and > 0")]
    SampleDt { value: f64 },
    /// The frequency observer needs granules 1, 2 and 3.
    #[error("frequency: the chain has {grains} granules, allowed: at least 3")]
    TooFewGrains { grains: usize },
    /// Contacts 1-2 and 2-3 were never closed at the same time.
    #[error(
        "frequency window: contacts 1-2 and 2-3 were never closed at the same time \
         (observed up to t = {reached:?})"
    )]
    WindowNeverOpened { reached: Option<f64> },
    /// The run ended before either contact opened again.
    #[error(
        "frequency window: opened at t = {start} and still open when the run ended at \
         t = {reached}; run until a contact opens"
    )]
    WindowNotClosed { start: f64, reached: f64 },
    /// Too few zero crossings of u for omega_max.
    #[error(
        "frequency window [{start}, {end}]: {found} zero crossings of u, allowed: at least \
         {needed}"
    )]
    TooFewCrossings {
        found: usize,
        needed: usize,
        start: f64,
        end: f64,
    },
    /// Too few upward zero crossings of u for omega_mean (one full period needs two).
    #[error(
        "frequency window [{start}, {end}]: {found} upward zero crossings of u, allowed: at \
         least {needed}"
    )]
    TooFewUpwardCrossings {
        found: usize,
        needed: usize,
        start: f64,
        end: f64,
    },
    /// Too few velocity samples on the window for a three-parameter fit.
    #[error("frequency fit: {found} samples on the window, allowed: at least {needed}")]
    TooFewSamples { found: usize, needed: usize },
    /// The downhill search from omega_mean found no minimum of the fit residual.
    #[error("frequency fit: no minimum of the residual bracketed from omega = {start}")]
    FitBracket { start: f64 },
    /// Brent's minimiser hit its iteration cap.
    #[error("frequency fit: not converged after {iterations} iterations (omega = {omega})")]
    FitNotConverged { omega: f64, iterations: usize },
}

/// Several observers in one run.
///
/// Every observer sees every segment, also after it has said [`Flow::Stop`] (a [`Recorder`]
/// that knows its arrivals keeps tracking peaks). Observers are of two sorts: *deciders*,
/// whose `Stop` counts, and *watchers* (a progress display, a [`TrajectorySampler`]), whose
/// flow is ignored. The tee says `Stop` as soon as every decider has returned `Stop` at least
/// once; a tee without deciders never stops.
pub struct Tee<'a> {
    deciders: Vec<&'a mut dyn Observer>,
    watchers: Vec<&'a mut dyn Observer>,
    stopped: Vec<bool>,
}

impl<'a> Tee<'a> {
    /// A tee of `deciders` and `watchers`, called in that order.
    pub fn new(deciders: Vec<&'a mut dyn Observer>, watchers: Vec<&'a mut dyn Observer>) -> Self {
        let stopped = vec![false; deciders.len()];
        Tee {
            deciders,
            watchers,
            stopped,
        }
    }
}

impl Observer for Tee<'_> {
    fn observe(&mut self, segment: &Segment<'_>) -> Flow {
        for (observer, stopped) in self.deciders.iter_mut().zip(self.stopped.iter_mut()) {
            if observer.observe(segment) == Flow::Stop {
                *stopped = true;
            }
        }
        for watcher in &mut self.watchers {
            watcher.observe(segment);
        }
        if !self.stopped.is_empty() && self.stopped.iter().all(|&s| s) {
            Flow::Stop
        } else {
            Flow::Continue
        }
    }

    fn reads_interior(&mut self, segment: &Segment<'_>) -> bool {
        // Every observer is asked (no short cut): each may prepare for the segment.
        let mut reads = false;
        for observer in self.deciders.iter_mut().chain(self.watchers.iter_mut()) {
            reads |= observer.reads_interior(segment);
        }
        reads
    }

    fn coupled_from(&self) -> usize {
        let deciders = self.deciders.iter().map(|o| o.coupled_from());
        let watchers = self.watchers.iter().map(|o| o.coupled_from());
        deciders.chain(watchers).min().unwrap_or(usize::MAX)
    }

    fn clusters_phases(&mut self, phases: &crate::integrate::clusters::Phases) {
        for observer in self.deciders.iter_mut().chain(self.watchers.iter_mut()) {
            observer.clusters_phases(phases);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::testkit::{grid, linear_system, linear_three, Analytic};
    use super::*;

    /// Says `Stop` from its `after`-th segment on; counts the segments it saw.
    struct StopAfter {
        after: usize,
        seen: usize,
    }

    impl Observer for StopAfter {
        fn observe(&mut self, _: &Segment<'_>) -> Flow {
            self.seen += 1;
            if self.seen >= self.after {
                Flow::Stop
            } else {
                Flow::Continue
            }
        }
    }

    #[test]
    fn tee_stops_when_every_observer_has_stopped_and_feeds_all_to_the_end() {
        // Requirement: the tee stops at the step where the last observer first says Stop,
        // and observers that stopped earlier keep receiving segments.
        let motion = Analytic::new(linear_system(3), &linear_three);
        let times = grid(0.0, 1.0, 0.1, &[]);
        let (mut early, mut late) = (
            StopAfter { after: 2, seen: 0 },
            StopAfter { after: 5, seen: 0 },
        );
        let flows = {
            let mut tee = Tee::new(vec![&mut early, &mut late], vec![]);
            motion.feed(&mut tee, &times[..8], &[])
        };
        let first_stop = flows.iter().position(|f| *f == Flow::Stop);
        assert_eq!(first_stop, Some(4));
        assert_eq!((early.seen, late.seen), (7, 7));
    }

    #[test]
    fn tee_stops_on_its_deciders_only() {
        let motion = Analytic::new(linear_system(3), &linear_three);
        let times = grid(0.0, 1.0, 0.1, &[]);
        let mut stopper = StopAfter { after: 1, seen: 0 };
        let mut watcher = ();
        let mut watched = Tee::new(vec![&mut stopper], vec![&mut watcher]);
        let flows = motion.feed(&mut watched, &times, &[]);
        assert_eq!(flows.iter().position(|f| *f == Flow::Stop), Some(0));
        let mut unled = Tee::new(vec![], vec![&mut watcher]);
        assert!(motion
            .feed(&mut unled, &times, &[])
            .iter()
            .all(|f| *f == Flow::Continue));
        let mut empty = Tee::new(vec![], vec![]);
        assert!(motion
            .feed(&mut empty, &times, &[])
            .iter()
            .all(|f| *f == Flow::Continue));
    }
}
