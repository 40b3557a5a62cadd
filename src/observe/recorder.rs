//! The per-granule observables of a run: peaks, arrivals, residence times, final velocities.

use super::arrivals::Arrival;
use super::peaks::{rise_bounds, Peak, StepPositions};
use super::ObserveError;
use crate::chain::Kind;
use crate::integrate::{Flow, Observer, Segment, State, System};
use serde::Serialize;

/// Which granules a [`Recorder`] reports.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Selection {
    /// Every granule.
    All,
    /// The large granules.
    Large,
    /// These granules (indices from 0, in any order; duplicates are ignored).
    List(Vec<usize>),
}

/// What a [`Recorder`] observes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ObserveSpec {
    /// The granules reported by [`Recorder::granules`].
    pub grains: Selection,
    /// Track `peak_velocity` and `peak_time`.
    pub peaks: bool,
    /// Track `arrival_time` (hence `residence_time`) of the large granules.
    pub arrivals: bool,
    /// Say [`Flow::Stop`] once every arrival the selection needs is known (needs `arrivals`).
    pub stop_when_arrived: bool,
}

impl Default for ObserveSpec {
    /// Every granule, peaks and arrivals, no stop.
    fn default() -> Self {
        ObserveSpec {
            grains: Selection::All,
            peaks: true,
            arrivals: true,
            stop_when_arrived: false,
        }
    }
}

/// One granule's observables, as in the `granules` rows of `run --json` (radius and mass are
/// added by the caller).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Granule {
    /// Position in the chain, from 1.
    pub index: usize,
    /// Large or small.
    pub kind: Kind,
    /// Position among the large granules, from 1 (`None` for small granules).
    pub large_index: Option<usize>,
    /// `max(0, max v)` over the observed time (see [`Recorder`]); NaN (JSON null) when peaks
    /// were not asked for.
    pub peak_velocity: f64,
    /// The first time the peak was reached; `None` when the velocity never exceeded 0.
    pub peak_time: Option<f64>,
    /// The arrival time (large index >= 2 only).
    pub arrival_time: Option<f64>,
    /// `T_k = arrival_{k+1} - arrival_k` with `arrival_1 = 0` (large granules with both known).
    pub residence_time: Option<f64>,
    /// The velocity in the final state (at `t_end`, not necessarily the asymptotic one).
    pub final_velocity: f64,
}

/// Records, for each selected granule, the observables of DESIGN.md section 3.
///
/// - `peak_velocity`, `peak_time`: the maximum of the velocity over the observed time
///   `[0, t_end]` and the first time it is reached; a maximum reached as a contact opens
///   counts; a granule whose velocity never exceeds 0 (one that never moved) has peak 0 and
///   peak time `None`. Details: the `peaks` module.
/// - `arrival_time` (large index `k >= 2`; `None` for `k = 1`): the first `t > 0` at which
///   `v(large k) - v(large k-1)` crosses from `<= 0` to `> 0` with `v(large k) > 1e-6` at the
///   crossing. Details: the `arrivals` module.
/// - `residence_time`: `T_k = arrival_{k+1} - arrival_k` with `arrival_1 := 0`; `None` unless
///   both are known (so always `None` for the last large granule and for small granules).
/// - `final_velocity`: the velocity in the state handed to [`Recorder::granules`].
///
/// Arrivals are tracked for every large granule, whatever the selection. With
/// `stop_when_arrived`, [`Observer::observe`] says [`Flow::Stop`] once the arrival of every
/// selected large granule with `k >= 2` and of the successor `k + 1` of every selected large
/// granule is known (so the selected residence times are final too). Peaks are only final at
/// `t_end`: after such a stop a granule's velocity may still have grown. A selection needing no
/// arrival (only large granule 1, or small granules only) never stops the run.
///
/// All storage is allocated in [`Recorder::new`]; [`Observer::observe`] allocates nothing.
///
/// A step costs in proportion to the grains it integrates, not to the chain: a grain that is
/// not integrated keeps its velocity over the step ([`Segment::integrated`]), so its peak and
/// the arrivals it takes part in can only change in the step after the last one that
/// integrated it (whose end values the dense output gives up to round-off, while the next step
/// starts from the exact ones). The first step is taken into account for every grain.
#[derive(Debug, Clone)]
pub struct Recorder {
    kinds: Vec<Kind>,
    large_index: Vec<Option<usize>>,
    selected: Vec<usize>,
    peaks: Option<Vec<Peak>>,
    /// Grain -> its entry in `peaks` (`NO_ENTRY` when not selected).
    peak_of: Vec<u32>,
    arrivals: Option<Vec<Arrival>>,
    wait_for: Vec<bool>,
    /// Arrivals that `stop_when_arrived` waits for.
    awaited: usize,
    /// Awaited arrivals still unknown.
    waiting: usize,
    stop_when_arrived: bool,
    /// The grains integrated in the last step (every grain before the first).
    previous: Vec<usize>,
    /// The grains of this step: `previous` merged with the step's integrated grains.
    touched: Vec<usize>,
    /// The first arrival entry still unknown (the entries before it are known).
    first_unknown: usize,
    positions: StepPositions,
}

/// No entry for this grain.
const NO_ENTRY: u32 = u32::MAX;

impl Recorder {
    /// A recorder for a chain of granules of `kinds` (in chain order).
    ///
    /// # Errors
    /// [`ObserveError::GrainOutOfRange`] for a listed index outside the chain,
    /// [`ObserveError::StopWithoutArrivals`] for `stop_when_arrived` without `arrivals`.
    pub fn new(kinds: &[Kind], spec: ObserveSpec) -> Result<Recorder, ObserveError> {
        if spec.stop_when_arrived && !spec.arrivals {
            return Err(ObserveError::StopWithoutArrivals);
        }
        let selected = select(kinds, &spec.grains)?;
        let large: Vec<usize> = (0..kinds.len())
            .filter(|&i| kinds[i] == Kind::Large)
            .collect();
        let mut large_index = vec![None; kinds.len()];
        for (k, &i) in large.iter().enumerate() {
            large_index[i] = Some(k + 1);
        }
        let arrivals: Vec<Arrival> = large.windows(2).map(|w| Arrival::new(w[0], w[1])).collect();
        let mut wait_for = vec![false; arrivals.len()];
        for k in selected.iter().filter_map(|&i| large_index[i]) {
            // Arrival of large k is entry k - 2; its successor's is entry k - 1.
            for entry in [k.checked_sub(2), Some(k - 1)].into_iter().flatten() {
                if let Some(w) = wait_for.get_mut(entry) {
                    *w = true;
                }
            }
        }
        let mut peak_of = vec![NO_ENTRY; kinds.len()];
        for (e, &i) in selected.iter().enumerate() {
            peak_of[i] = e as u32;
        }
        let awaited = wait_for.iter().filter(|&&w| w).count();
        Ok(Recorder {
            kinds: kinds.to_vec(),
            large_index,
            peaks: spec
                .peaks
                .then(|| selected.iter().map(|&i| Peak::new(i)).collect()),
            peak_of,
            selected,
            arrivals: spec.arrivals.then_some(arrivals),
            wait_for,
            awaited,
            waiting: awaited,
            stop_when_arrived: spec.stop_when_arrived,
            previous: (0..kinds.len()).collect(),
            touched: Vec::with_capacity(kinds.len()),
            first_unknown: 0,
            positions: StepPositions::new(kinds.len()),
        })
    }

    /// Lets the peaks skip the steps in which their grain's velocity cannot have reached them,
    /// from how fast the velocities of `system` started at `state` can rise at most (the
    /// peaks' module says why that bound holds). Without it every step is read.
    pub fn bound_rises(&mut self, system: &System, state: &State) {
        let rises = rise_bounds(system, state);
        for peak in self.peaks.iter_mut().flatten() {
            if let Some(&rise) = rises.get(peak.grain) {
                peak.rising_at_most(rise);
            }
        }
    }

    /// Whether every arrival that `stop_when_arrived` waits for is known (false when it waits
    /// for none).
    pub fn arrivals_known(&self) -> bool {
        let Some(arrivals) = &self.arrivals else {
            return false;
        };
        debug_assert_eq!(
            self.waiting,
            arrivals
                .iter()
                .zip(&self.wait_for)
                .filter(|(a, w)| **w && a.time.is_none())
                .count()
        );
        self.awaited > 0 && self.waiting == 0
    }

    /// The arrival time of large granule `k` (from 1): `None` for `k = 1`, unknown, or not
    /// tracked.
    fn arrival(&self, k: usize) -> Option<f64> {
        let arrivals = self.arrivals.as_ref()?;
        arrivals.get(k.checked_sub(2)?)?.time
    }

    /// `T_k = arrival_{k+1} - arrival_k`, `arrival_1 = 0`.
    fn residence(&self, k: usize) -> Option<f64> {
        let this = if k == 1 { Some(0.0) } else { self.arrival(k) };
        Some(self.arrival(k + 1)? - this?)
    }

    /// The selected granules' observables, in chain order. `final_state` supplies the final
    /// velocities (NaN for a granule it does not contain).
    pub fn granules(&self, final_state: &State) -> Vec<Granule> {
        self.selected
            .iter()
            .enumerate()
            .map(|(pos, &i)| {
                let large_index = self.large_index[i];
                let peak = self.peaks.as_ref().map(|p| p[pos]);
                Granule {
                    index: i + 1,
                    kind: self.kinds[i],
                    large_index,
                    peak_velocity: peak.map_or(f64::NAN, |p| p.velocity),
                    peak_time: peak.and_then(|p| p.time),
                    arrival_time: large_index.and_then(|k| self.arrival(k)),
                    residence_time: large_index.and_then(|k| self.residence(k)),
                    final_velocity: final_state.v.get(i).copied().unwrap_or(f64::NAN),
                }
            })
            .collect()
    }
}

/// `out` = the union of the sorted lists `a` and `b`, sorted, without duplicates.
fn merge_sorted(a: &[usize], b: &[usize], out: &mut Vec<usize>) {
    out.clear();
    let (mut i, mut j) = (0, 0);
    while i < a.len() && j < b.len() {
        let (x, y) = (a[i], b[j]);
        out.push(x.min(y));
        i += usize::from(x <= y);
        j += usize::from(y <= x);
    }
    out.extend_from_slice(&a[i..]);
    out.extend_from_slice(&b[j..]);
}

/// The selected indices, sorted, without duplicates.
fn select(kinds: &[Kind], selection: &Selection) -> Result<Vec<usize>, ObserveError> {
    let grains = kinds.len();
    match selection {
        Selection::All => Ok((0..grains).collect()),
        Selection::Large => Ok((0..grains).filter(|&i| kinds[i] == Kind::Large).collect()),
        Selection::List(list) => {
            if let Some(&index) = list.iter().find(|&&i| i >= grains) {
                return Err(ObserveError::GrainOutOfRange { index, grains });
            }
            let mut list = list.clone();
            list.sort_unstable();
            list.dedup();
            Ok(list)
        }
    }
}

/// The arrival entries that large granule `k` (from 1) takes part in, of `count`: `k - 2` and
/// `k - 1`.
fn arrival_entries(k: usize, count: usize) -> std::ops::Range<usize> {
    k.saturating_sub(2)..k.min(count)
}

impl Recorder {
    /// Whether an arrival that large granule `g` takes part in is still unknown, with both of
    /// its granules in `segment` (the entries [`Observer::observe`] updates).
    fn arrival_pending(&self, segment: &Segment<'_>, g: usize) -> bool {
        let (Some(arrivals), Some(k)) = (&self.arrivals, self.large_index[g]) else {
            return false;
        };
        arrivals[arrival_entries(k, arrivals.len())]
            .iter()
            .any(|a| a.time.is_none() && segment.covers(a.previous) && segment.covers(a.grain))
    }
}

impl Observer for Recorder {
    /// Peaks and arrivals are located inside steps; the final velocity needs no step's
    /// interior (it is read from the state the run reaches). Where a step is offered with a
    /// bound of its velocities (a cluster's step recorded without its interior), only a peak
    /// that the bound may exceed, or an arrival still to be found, reads its interior.
    fn reads_interior(&mut self, segment: &Segment<'_>) -> bool {
        if self.peaks.is_none() && self.arrivals.is_none() {
            return false;
        }
        if !segment.bounds_velocities() {
            return true;
        }
        segment.integrated().iter().any(|&g| {
            let peak = self
                .peaks
                .as_ref()
                .and_then(|p| p.get(self.peak_of[g] as usize));
            peak.is_some_and(|p| p.reads_interior(segment)) || self.arrival_pending(segment, g)
        })
    }

    /// Updates peaks and arrivals from one step. A segment of a chain of another size than the
    /// recorder's `kinds` is a caller's bug: it is ignored (and asserted against in debug
    /// builds).
    fn observe(&mut self, segment: &Segment<'_>) -> Flow {
        debug_assert_eq!(
            segment.len(),
            self.kinds.len(),
            "recorder built for another chain"
        );
        if segment.len() != self.kinds.len() || (self.peaks.is_none() && self.arrivals.is_none()) {
            // Nothing is located inside steps (only final velocities are recorded).
            return Flow::Continue;
        }
        merge_sorted(&self.previous, segment.integrated(), &mut self.touched);
        // With clusters a segment describes only some grains: the others are skipped here
        // and seen in their own cluster's segments.
        self.touched.retain(|&g| segment.covers(g));
        if let Some(peaks) = &mut self.peaks {
            self.positions.next_step();
            for &g in &self.touched {
                if let Some(peak) = peaks.get_mut(self.peak_of[g] as usize) {
                    peak.update(segment, &mut self.positions);
                }
            }
        }
        if let Some(arrivals) = &mut self.arrivals {
            // Large granule k (from 1) takes part in arrival entries k - 2 and k - 1; the
            // grains are in chain order, so the entries come in increasing order.
            let mut next = 0;
            for k in self.touched.iter().filter_map(|&g| self.large_index[g]) {
                let from = next;
                for e in arrival_entries(k, arrivals.len()).filter(|&e| e >= from) {
                    next = e + 1;
                    if !(segment.covers(arrivals[e].previous) && segment.covers(arrivals[e].grain))
                    {
                        continue;
                    }
                    let known = arrivals[e].time.is_some();
                    arrivals[e].update(segment);
                    if !known && arrivals[e].time.is_some() && self.wait_for[e] {
                        self.waiting -= 1;
                    }
                }
            }
            while arrivals
                .get(self.first_unknown)
                .is_some_and(|a| a.time.is_some())
            {
                self.first_unknown += 1;
            }
        }
        self.previous.clear();
        self.previous.extend_from_slice(segment.integrated());
        if self.stop_when_arrived && self.arrivals_known() {
            Flow::Stop
        } else {
            Flow::Continue
        }
    }

    /// Peaks need no other grain than their own; an arrival needs both of its large granules
    /// in one segment: every grain from the first granule of the first unknown arrival on.
    fn coupled_from(&self) -> usize {
        self.arrivals
            .as_ref()
            .and_then(|a| a.get(self.first_unknown))
            .map_or(usize::MAX, |a| a.previous)
    }
}

#[cfg(test)]
#[path = "recorder_tests.rs"]
mod tests;
