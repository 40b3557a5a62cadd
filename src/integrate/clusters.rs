//! Clusters that advance with their own step sizes (DESIGN.md section 3).
//!
//! With one step for the whole chain, every contact event anywhere ends the step of every
//! integrated grain: in a long wake, where contacts open and close everywhere, the work per
//! event grows with the wake. A cluster is a run of grains joined by closed contacts. Two
//! clusters whose contact is open exert no force on each other until that gap closes, so each
//! can be integrated alone, by the adaptive stepper of [`super::stepper`] on its own sub-chain
//! (free ends), with its own steps, events and onset treatment.
//!
//! The run advances in synchronisation intervals `[T, T + SYNC]` (where no grain touches
//! another and no gap closes within one, the interval runs on to half an interval before the
//! first gap closes: free flight is coasted in one step):
//! 1. At `T` the grains are partitioned into clusters (runs of closed contacts, and of open
//!    contacts that their grains' present velocities would close within the interval: joined
//!    now, they need no merge and second integration later). Grains outside
//!    every cluster are in exact free flight or at rest. The cluster at the front carries
//!    `MARGIN` grains of the resting chain ahead (the stepper's exact window wakes them); the
//!    observer may ask for every grain from some index on to be one cluster
//!    ([`Observer::coupled_from`]): the [`crate::observe::Recorder`] does so for the large
//!    granules whose arrival is still unknown, so that both grains of an arrival are always
//!    in one segment.
//! 2. Each cluster is integrated to the end of the interval; its steps are recorded. A step's
//!    continuous extension is recorded whole only where the stepper built it anyway (for its
//!    event search) and at the front; elsewhere only its ends are (the three stages of its
//!    interior are not evaluated), and the step is bounded by the cluster's energy instead:
//!    while a cluster touches nothing outside it, its energy about its centre of mass is
//!    conserved and bounds each grain's velocity about the centre's.
//! 3. Every open contact between two clusters, or between a cluster and a grain in free
//!    flight, or between two grains in free flight, is checked over the interval on the
//!    recorded trajectories: if its overlap may have become positive, the two are merged and
//!    the merged cluster is integrated again from `T` (a rollback: nothing was committed). The
//!    check is conservative (a bound, never a sample alone), so no onset between clusters is
//!    missed; a false alarm only costs a merge. Where a step recorded without its interior
//!    meets the other track's bounds, the overlap is positive for sure if an end of one step
//!    lies beyond the other's bounds (clusters integrated apart pass through each other once
//!    their gap closes); otherwise the clusters are integrated again from `T`, the same
//!    steps, now recording every interior, and checked again before any merge. The merges are
//!    then those that checks on every step's interior make, but where those raise a false
//!    alarm that the energy's bounds rule out (the bounds of a step's interpolant are wider
//!    there): those clusters stay apart, which changes the run's results by round-off.
//! 4. When no contact between clusters can close, the recorded steps are handed to the
//!    observer in order of their end times (each grain's in time order), and the state at
//!    the interval's end is committed. A step recorded without its interior is offered as
//!    its ends, with the energy's bound of its velocities ([`Observer::reads_interior`]);
//!    where the observer reads the interior, the cluster is integrated again from `T`, the
//!    same steps, now recording every interior.
//!
//! The stops fall where they fall with one step for the whole chain: when the tapes of an
//! interval hold the last contact's release or the event after which the chain is
//! disintegrated, or when the observer says it knows what it needs at the end of a recorded
//! step, every cluster is integrated again to that time and the run ends there. Differences
//! from one step for the whole chain, all documented in the run's semantics: a segment
//! describes only its cluster's grains and the grains outside every cluster
//! ([`Segment::covers`]); an observer that says [`Flow::Stop`] has seen every step that ends
//! by then, but not the part before the stop of a step of another cluster that ends after it.
//!
//! Nothing is allocated per interval once the buffers have grown to the largest cluster and
//! the most clusters at once: the sub-chain, the start state and the stepper's buffers
//! (`Buffers`) pass from one cluster's integration to the next, the tapes return to a pool,
//! and the bookkeeping of partition, checks, merges and replay keeps its buffers.

use super::dense::{
    horner7, invert_monotone, ContactEvent, Cover, FreeFlight, Interpolant, NO_SLOT,
};
use super::dop853::DENSE_ROWS;
use super::stepper::{Buffers, Resume, Stepper};
use super::{Counters, EventKind, Flow, Observer, Run, Segment, Settings};
use super::{Halt, Method, State, StopReason, System, Until};
use std::time::{Duration, Instant};

/// Length of one synchronisation interval, in rescaled time. Measured on decorated N = 300,
/// r = 0.3, to t = 400 (right-hand-side evaluations, grain-stage updates): at rtol 1e-10,
/// 2.73M and 11.0M for 0.25, 2.53M and 10.6M for 0.5, 2.26M and 10.3M for 1, 2.38M and 11.8M
/// for 2, 2.43M and 106M for 4; at rtol 1e-12, 4.07M and 18.4M for 0.5, 3.97M and 18.8M for 1,
/// 4.28M and 21.8M for 2. Shorter intervals restart every cluster's stepper more often; longer
/// ones merge more clusters before they are checked.
pub const SYNC: f64 = 1.0;
/// Grains at rest ahead of the front carried by the front cluster (doubled while the pulse
/// reaches the last of them within an interval).
const MARGIN: usize = 16;
/// Samples per common interval of two trajectories in a boundary check.
const CHECK_SAMPLES: usize = 16;

/// Where a run with clusters spent its wall time, handed to the observer at the end of the
/// run ([`Observer::clusters_phases`]). Measured at the phases' boundaries, a few clock reads
/// per interval, never per step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Phases {
    /// Integrating the clusters: their sub-runs (the stepper, and the tape that records
    /// their steps), also those a merge discards.
    pub sub_runs: Duration,
    /// Checking the contacts between clusters over the recorded steps, and merging.
    pub checks: Duration,
    /// Handing the recorded steps to the observer, in time order.
    pub replay: Duration,
    /// The whole run, the phases above and the rest (partition, commit, stops).
    pub total: Duration,
}

/// One recorded step of a cluster, in chain indices.
#[derive(Debug, Clone, Copy)]
struct Record {
    t0: f64,
    t1: f64,
    time_linear: bool,
    ncomp: usize,
    /// Offset of `y0` (`ncomp` values) and then the coefficient rows in `Tape::comps`.
    comps: usize,
    act: (usize, usize),
    events: (usize, usize),
    /// Offset of the free-flight triples (x_ref, v, t_ref) of grains `lo..=hi` in `Tape::free`.
    free: usize,
    /// Whether the step's continuous extension is recorded whole; otherwise its rows 3-6 are
    /// zero (the cubic Hermite interpolant of the step's ends, see
    /// [`Observer::reads_interior`]) and the step is bounded by [`Tape::envelope`].
    interior: bool,
}

/// The recorded steps of one cluster over one interval.
#[derive(Debug, Default)]
struct Tape {
    lo: usize,
    hi: usize,
    records: Vec<Record>,
    comps: Vec<f64>,
    act: Vec<usize>,
    events: Vec<ContactEvent>,
    free: Vec<f64>,
    /// Positions and velocities of `lo..=hi` at the interval's end, once integrated.
    end_x: Vec<f64>,
    end_v: Vec<f64>,
    /// The cluster ends at a free end that the chain does not have (the front cluster's last
    /// grain has a resting neighbour beyond it): the tape stops its sub-run as soon as a step
    /// integrates that grain, since the cluster must then be widened.
    stop_at_last: bool,
    /// Whether every step's interior is recorded (else only where the stepper built it for
    /// its own event search).
    full: bool,
    /// The velocity of the cluster's centre of mass, and for each of its grains the most its
    /// velocity can differ from it (`room`): while the cluster touches nothing outside it, a
    /// grain's kinetic energy about the centre is at most the cluster's energy about the
    /// centre (kinetic plus the potential of its contacts), which is conserved.
    drift: f64,
    room: Vec<f64>,
    /// For each grain, the most its acceleration can be: its contacts' forces at the most
    /// overlap the cluster's energy allows (a contact's potential is at most that energy).
    accel: Vec<f64>,
    /// The stepper's tolerances (rtol, atol): how far the continuous extension of a step may
    /// stray from the motion through the step's ends.
    tol: (f64, f64),
}

impl Observer for Tape {
    fn reads_interior(&mut self, _: &Segment<'_>) -> bool {
        self.full
    }

    fn observe(&mut self, seg: &Segment<'_>) -> Flow {
        let Interpolant::Rk { y0, coeffs, ncomp } = seg.interp else {
            unreachable!("clusters run DOP853 only");
        };
        let comps = self.comps.len();
        self.comps.extend_from_slice(y0);
        self.comps.extend_from_slice(&coeffs[..DENSE_ROWS * ncomp]);
        let act = self.act.len();
        self.act.extend(seg.integrated.iter().map(|&g| g + self.lo));
        let events = self.events.len();
        self.events.extend(seg.events.iter().map(|e| ContactEvent {
            contact: e.contact + self.lo,
            ..*e
        }));
        let free = self.free.len();
        let f = seg.free;
        // Grown once per step, then filled: a growth check per grain cost more than the copy.
        let grains = self.hi - self.lo + 1;
        self.free.resize(free + 3 * grains, 0.0);
        for (g, triple) in self.free[free..].chunks_exact_mut(3).enumerate() {
            triple.copy_from_slice(&[f.x_ref[g], f.v[g], f.t_ref[g]]);
        }
        self.records.push(Record {
            t0: seg.t0,
            t1: seg.t1,
            time_linear: seg.time_linear,
            ncomp,
            comps,
            act: (act, self.act.len()),
            events: (events, self.events.len()),
            free,
            interior: seg.interior,
        });
        let last = self.hi - self.lo;
        if self.stop_at_last && seg.integrated.last() == Some(&last) {
            return Flow::Stop;
        }
        Flow::Continue
    }
}

impl Tape {
    fn clear(&mut self, lo: usize, hi: usize) {
        self.lo = lo;
        self.hi = hi;
        self.records.clear();
        self.comps.clear();
        self.act.clear();
        self.events.clear();
        self.free.clear();
    }

    fn act(&self, r: &Record) -> &[usize] {
        &self.act[r.act.0..r.act.1]
    }

    /// `theta` of record `r` at time `t` (inside the record).
    fn theta(&self, r: &Record, t: f64) -> f64 {
        let h = r.t1 - r.t0;
        if h <= 0.0 {
            return 0.0;
        }
        let lin = ((t - r.t0) / h).clamp(0.0, 1.0);
        if r.time_linear {
            return lin;
        }
        let k = r.ncomp - 1;
        invert_monotone(|th| self.component(r, k, th) - t, lin)
    }

    fn component(&self, r: &Record, k: usize, th: f64) -> f64 {
        let y0 = self.comps[r.comps + k];
        y0 + horner7(&self.comps[r.comps + r.ncomp..], r.ncomp, k, th)
    }

    /// Grain `g`'s slot in record `r`, if integrated there.
    fn slot(&self, r: &Record, g: usize) -> Option<usize> {
        self.act(r).binary_search(&g).ok()
    }

    fn free_triple(&self, r: &Record, g: usize) -> (f64, f64, f64) {
        let o = r.free + 3 * (g - self.lo);
        (self.free[o], self.free[o + 1], self.free[o + 2])
    }

    /// Position of grain `g` at time `t` in record `r`.
    fn position(&self, r: &Record, g: usize, t: f64) -> f64 {
        match self.slot(r, g) {
            Some(s) => self.component(r, s, self.theta(r, t)),
            None => {
                let (x, v, tr) = self.free_triple(r, g);
                x + v * (t - tr)
            }
        }
    }

    /// Grain `g`'s positions at the ends of record `r`, as the stepper reached them.
    fn ends(&self, r: &Record, g: usize) -> (f64, f64) {
        match self.slot(r, g) {
            Some(s) => self.component_ends(r, s),
            None => self.free_ends(r, g),
        }
    }

    /// Component `k`'s values at the ends of record `r` (for `k` below the integrated grains'
    /// count, the position of the grain in slot `k`: [`Tape::ends`]).
    fn component_ends(&self, r: &Record, k: usize) -> (f64, f64) {
        let y0 = self.comps[r.comps + k];
        (y0, y0 + self.comps[r.comps + r.ncomp + k])
    }

    /// [`Tape::ends`] of grain `g` in free flight over record `r`.
    fn free_ends(&self, r: &Record, g: usize) -> (f64, f64) {
        let (x, v, tr) = self.free_triple(r, g);
        (x + v * (r.t0 - tr), x + v * (r.t1 - tr))
    }

    /// Bounds over the whole record of grain `g`'s position and of the size of its velocity.
    /// DOP853's continuous extension is `y0 + theta (F0 + (1 - theta) (F1 + ...))`, with every
    /// nested factor in [0, 1] and `theta (1 - theta) <= 1/4`: the position stays within the
    /// hull of its end values widened by a quarter of `sum_{r >= 1} |F_r|`. Also the
    /// positions at the record's ends ([`Tape::ends`]).
    fn bounds(&self, r: &Record, g: usize) -> ((f64, f64), f64, (f64, f64)) {
        let Some(s) = self.slot(r, g) else {
            let (a, b) = self.free_ends(r, g);
            return ((a.min(b), a.max(b)), self.free_triple(r, g).1.abs(), (a, b));
        };
        let ends = self.component_ends(r, s);
        if !r.interior {
            let (x, speed) = self.envelope(r, g, s, ends);
            return (x, speed, ends);
        }
        let hull = |k: usize| {
            let y0 = self.comps[r.comps + k];
            let row = |i: usize| self.comps[r.comps + r.ncomp * (1 + i) + k];
            let rest: f64 = (1..DENSE_ROWS).map(|i| row(i).abs()).sum();
            let y1 = y0 + row(0);
            let pad = 0.25 * rest + 1e-13 * (y0.abs() + y1.abs() + rest) + 1e-300;
            (y0.min(y1) - pad, y0.max(y1) + pad)
        };
        let (v_lo, v_hi) = hull(r.ncomp / 2 + s);
        (hull(s), v_lo.abs().max(v_hi.abs()), ends)
    }

    /// Bounds over record `r` (recorded without its interior) of grain `g`'s position (slot
    /// `s`) and of the size of its velocity, from the step's exact ends (positions `(x0, x1)`,
    /// velocities `v0`, `v1`) and what the cluster's energy allows: its velocity within
    /// `drift ± room` puts it between the lines of those slopes through both ends, and its
    /// acceleration of at most `accel` within `accel t^2 / 2` of its tangent at the nearer end
    /// (over each half of the step, a convex bound, extreme at the half's ends). The tighter of
    /// the two holds, widened by ten times the step's error tolerance, since the continuous
    /// extension that the observers and the checks read differs from the motion by up to its
    /// local error.
    fn envelope(&self, r: &Record, g: usize, s: usize, (x0, x1): (f64, f64)) -> ((f64, f64), f64) {
        let (v0, v1) = self.component_ends(r, r.ncomp / 2 + s);
        let h = r.t1 - r.t0;
        let w = self.room[g - self.lo];
        let (slow, fast) = (self.drift - w, self.drift + w);
        let above = |tau: f64| (x0 + fast * tau).min(x1 - slow * (h - tau));
        let below = |tau: f64| (x0 + slow * tau).max(x1 - fast * (h - tau));
        // Each line bound is extreme at an end of the step or where its two lines cross.
        let crossing = |at: f64| (at / (fast - slow)).clamp(0.0, h);
        let (up, down) = (crossing(x1 - x0 - slow * h), crossing(x0 - x1 + fast * h));
        let mut hi = above(0.0).max(above(h));
        let mut lo = below(0.0).min(below(h));
        if fast > slow {
            hi = hi.max(above(up));
            lo = lo.min(below(down));
        }
        let bend = self.accel[g - self.lo] * h * h / 8.0;
        let (mid0, mid1) = (x0 + 0.5 * h * v0, x1 - 0.5 * h * v1);
        hi = hi.min(x0.max(x1).max(mid0.max(mid1) + bend));
        lo = lo.max(x0.min(x1).min(mid0.min(mid1) - bend));
        let (rtol, atol) = self.tol;
        let pad = 10.0 * (atol + rtol * x0.abs().max(x1.abs())) + 1e-13 * (x0.abs() + x1.abs());
        ((lo - pad, hi + pad), slow.abs().max(fast.abs()))
    }
}

/// The trajectory of one grain over an interval: exact free flight, or a cluster's steps.
#[derive(Clone, Copy)]
enum Track<'t> {
    Free { x_ref: f64, v: f64, t_ref: f64 },
    Tape(&'t Tape, usize),
}

/// One piece of a track: a time span with bounds of the position and of `|v|` over it.
struct Piece {
    t0: f64,
    t1: f64,
    x: (f64, f64),
    speed: f64,
    /// Whether the track's position is known inside the piece (free flight, or a step
    /// recorded with its interior), so that it can be sampled.
    exact: bool,
    /// The positions at `t0` and `t1`, exact (the step's ends).
    ends: (f64, f64),
}

impl Piece {
    /// Whether an end of one piece, where the other spans it, lies beyond the other's bounds:
    /// the overlap `x_a - x_b` of the two is then positive there, whatever either does inside.
    fn overlap_at_an_end(a: &Piece, b: &Piece) -> bool {
        let within = |t: f64, p: &Piece| p.t0 <= t && t <= p.t1;
        (within(a.t0, b) && a.ends.0 > b.x.1)
            || (within(a.t1, b) && a.ends.1 > b.x.1)
            || (within(b.t0, a) && b.ends.0 < a.x.0)
            || (within(b.t1, a) && b.ends.1 < a.x.0)
    }
}

impl Track<'_> {
    /// How many pieces the track has over the interval: one in free flight, one per recorded
    /// step.
    fn len(&self) -> usize {
        match *self {
            Track::Free { .. } => 1,
            Track::Tape(tape, _) => tape.records.len(),
        }
    }

    /// Piece `k` of the track over `[t0, t1]`.
    fn piece(&self, k: usize, t0: f64, t1: f64) -> Piece {
        match *self {
            Track::Free { x_ref, v, t_ref } => {
                let (a, b) = (x_ref + v * (t0 - t_ref), x_ref + v * (t1 - t_ref));
                Piece {
                    t0,
                    t1,
                    x: (a.min(b), a.max(b)),
                    speed: v.abs(),
                    exact: true,
                    ends: (a, b),
                }
            }
            Track::Tape(tape, g) => {
                let r = &tape.records[k];
                let (x, speed, ends) = tape.bounds(r, g);
                Piece {
                    t0: r.t0,
                    t1: r.t1,
                    x,
                    speed,
                    exact: r.interior,
                    ends,
                }
            }
        }
    }

    /// The end of the track (of its last piece, over `[t0, t1]`) and the position there; none
    /// for a tape without steps.
    fn end(&self, t1: f64) -> Option<(f64, f64)> {
        match *self {
            Track::Free { x_ref, v, t_ref } => Some((t1, x_ref + v * (t1 - t_ref))),
            Track::Tape(tape, g) => tape.records.last().map(|r| (r.t1, tape.ends(r, g).1)),
        }
    }

    fn position(&self, piece: usize, t: f64) -> f64 {
        match *self {
            Track::Free { x_ref, v, t_ref } => x_ref + v * (t - t_ref),
            Track::Tape(tape, g) => tape.position(&tape.records[piece], g, t),
        }
    }
}

/// What a check of a contact between two tracks finds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Verdict {
    /// The overlap stays negative.
    Apart,
    /// The overlap may become positive.
    Touch,
    /// The bounds of a step recorded without its interior meet the other track's: the step
    /// must be recorded whole to be sampled.
    Unresolved,
}

/// Whether the overlap `x_a - x_b` of two tracks may become positive on `[t0, t1]`: on each
/// common span of their pieces, the hulls are compared first; where they meet, the overlap is
/// sampled and bounded between samples by the sum of the speed bounds (a Lipschitz bound),
/// where both pieces can be sampled. Where one of them is a step recorded without its
/// interior, the overlap is positive for sure where an end of one piece lies beyond the
/// other's bounds (the two clusters, integrated apart, pass through each other once their gap
/// closes, so most closings show so at a later step's end); otherwise the check cannot decide.
fn may_touch(a: Track<'_>, b: Track<'_>, t0: f64, t1: f64) -> Verdict {
    let (na, nb) = (a.len(), b.len());
    if na == 0 || nb == 0 {
        return Verdict::Apart;
    }
    // Clusters integrated apart pass through each other once their gap closes: most closings
    // show as an overlap where both tracks end, which the samples of the last span would find.
    if let (Some((ta, xa)), Some((tb, xb))) = (a.end(t1), b.end(t1)) {
        if ta == tb && xa - xb > 0.0 {
            return Verdict::Touch;
        }
    }
    let mut undecided = false;
    let (mut i, mut j) = (0, 0);
    let (mut pa, mut pb) = (a.piece(0, t0, t1), b.piece(0, t0, t1));
    loop {
        let (s, e) = (pa.t0.max(pb.t0), pa.t1.min(pb.t1));
        if e >= s && pa.x.1 - pb.x.0 >= 0.0 {
            if !(pa.exact && pb.exact) {
                if Piece::overlap_at_an_end(&pa, &pb) {
                    return Verdict::Touch;
                }
                undecided = true;
            } else if sampled_touch((a, &pa, i), (b, &pb, j), (s, e)) {
                return Verdict::Touch;
            }
        }
        if pa.t1 <= pb.t1 {
            i += 1;
            if i == na {
                return undecided_or_apart(undecided);
            }
            pa = a.piece(i, t0, t1);
        } else {
            j += 1;
            if j == nb {
                return undecided_or_apart(undecided);
            }
            pb = b.piece(j, t0, t1);
        }
    }
}

/// The verdict of a check that found no closing: [`Verdict::Unresolved`] where it met a step
/// it could not sample.
fn undecided_or_apart(undecided: bool) -> Verdict {
    if undecided {
        Verdict::Unresolved
    } else {
        Verdict::Apart
    }
}

/// Whether the overlap of pieces `pa` (piece `i` of track `a`) and `pb` (piece `j` of `b`)
/// may become positive on their common span `(s, e)`: sampled, and bounded between samples by
/// the sum of their speed bounds.
fn sampled_touch(
    (a, pa, i): (Track<'_>, &Piece, usize),
    (b, pb, j): (Track<'_>, &Piece, usize),
    (s, e): (f64, f64),
) -> bool {
    let slack = 0.5 * (pa.speed + pb.speed) * (e - s) / CHECK_SAMPLES as f64;
    let worst = (0..=CHECK_SAMPLES)
        .map(|k| {
            let t = s + (e - s) * k as f64 / CHECK_SAMPLES as f64;
            a.position(i, t) - b.position(j, t)
        })
        .fold(f64::NEG_INFINITY, f64::max);
    worst.is_nan() || worst + slack * (1.0 + 1e-12) + 1e-15 >= 0.0
}

/// A cluster of one interval: the grains `lo..=hi`, and the outcome of integrating it.
#[derive(Debug)]
struct Cluster {
    lo: usize,
    hi: usize,
    tape: Tape,
    /// Whether it is integrated over the interval (its tape then holds its steps and its state
    /// at the end).
    integrated: bool,
    /// Whether its contacts with its neighbours were checked over its present integration
    /// (none could close, or it would have been merged): a contact between two such clusters,
    /// or between one and a grain in free flight, would be checked again to the same verdict.
    checked: bool,
    /// The step size its stepper proposed next.
    h: f64,
    /// Whether its tape records every step's interior: for the front cluster, and once a check
    /// or the observer needed an interior it had not recorded.
    full: bool,
    /// Whether it is to be integrated again only to record every step's interior
    /// ([`Driver::refill`]).
    refill: bool,
    /// Where its stepper started from in its present integration.
    start: Resume,
}

impl Cluster {
    fn new(lo: usize, hi: usize) -> Self {
        Cluster {
            lo,
            hi,
            tape: Tape::default(),
            integrated: false,
            checked: false,
            h: f64::NAN,
            full: false,
            refill: false,
            start: Resume::default(),
        }
    }
}

/// The buffers of one interval's bookkeeping (each filled anew in every interval), kept so
/// that an interval allocates nothing once they have grown.
#[derive(Debug, Default)]
struct Scratch {
    /// The interval's clusters.
    clusters: Vec<Cluster>,
    /// The clusters before a merge.
    before: Vec<Cluster>,
    /// The contacts in conflict (`conflicts`), and those found before the clusters whose steps
    /// a check could not decide were integrated again with their interiors.
    conflicts: Vec<usize>,
    found: Vec<usize>,
    /// The clusters to be integrated again with their interiors (`conflicts`).
    refills: Vec<usize>,
    /// A merge's spans `(lo, hi, changed)`, before and after joining.
    spans: Vec<(usize, usize, bool)>,
    merged: Vec<(usize, usize, bool)>,
    /// The replay's order of the recorded steps (start time, cluster, record).
    order: Vec<(f64, usize, usize)>,
}

/// The run with clusters. Construct with [`Driver::new`], run with [`Driver::run`].
pub(crate) struct Driver<'a> {
    sys: &'a System,
    settings: &'a Settings,
    initial: State,
    n: usize,
    /// Every grain in free-flight form `x = x_ref + v (t - t_ref)` (exact for grains outside
    /// the clusters; the clusters' grains have `t_ref = t`).
    x_ref: Vec<f64>,
    v: Vec<f64>,
    t_ref: Vec<f64>,
    t: f64,
    /// The step size last proposed for each grain's cluster (NaN: none yet).
    h_last: Vec<f64>,
    /// The sub-chain, start state and stepper buffers of the cluster being integrated, kept
    /// for the next cluster's.
    sub: System,
    start: State,
    buffers: Buffers,
    /// Tapes of past intervals' clusters, kept with their buffers for the next ones (a tape
    /// grows to its cluster's steps once, not in every interval).
    spare: Vec<Tape>,
    /// The buffers of an interval's bookkeeping, kept for the next interval's.
    scratch: Scratch,
    /// What the last sub-run learned of the steps in sigma, for the next (the error model
    /// holds for the whole chain: the clusters' steps teach it together).
    carried: Resume,
    /// The first grain of the resting block ahead of the pulse (see `resting_from`), for the
    /// current interval.
    rest: usize,
    counters: Counters,
    phases: Phases,
    // Replay workspace: the free-flight triples as a record sees them, slots, membership.
    fx: Vec<f64>,
    fv: Vec<f64>,
    ft: Vec<f64>,
    slot: Vec<u32>,
    clustered: Vec<bool>,
}

impl<'a> Driver<'a> {
    pub(crate) fn new(sys: &'a System, initial: &State, settings: &'a Settings) -> Self {
        let n = sys.len();
        Driver {
            sys,
            settings,
            initial: initial.clone(),
            n,
            x_ref: initial.x.clone(),
            v: initial.v.clone(),
            t_ref: vec![initial.t; n],
            t: initial.t,
            h_last: vec![f64::NAN; n],
            carried: Resume::default(),
            sub: sys.clone(),
            start: initial.clone(),
            buffers: Buffers::default(),
            spare: Vec::new(),
            scratch: Scratch::default(),
            rest: 0,
            counters: Counters::default(),
            phases: Phases::default(),
            fx: initial.x.clone(),
            fv: initial.v.clone(),
            ft: vec![initial.t; n],
            slot: vec![NO_SLOT; n],
            clustered: vec![false; n],
        }
    }

    pub(crate) fn run(mut self, observer: &mut dyn Observer) -> Run {
        let start = Instant::now();
        let stop = self.main_loop(observer);
        self.phases.total = start.elapsed();
        observer.clusters_phases(&self.phases);
        let state = State {
            t: self.t,
            x: (0..self.n).map(|g| self.position(g, self.t)).collect(),
            v: self.v.clone(),
        };
        Run::reached(self.sys, &self.initial, state, stop, self.counters)
    }

    fn position(&self, g: usize, t: f64) -> f64 {
        self.x_ref[g] + self.v[g] * (t - self.t_ref[g])
    }

    fn t_stop(&self) -> f64 {
        match self.settings.until {
            Until::Time(t) => t,
            _ => self.settings.t_max,
        }
    }

    fn main_loop(&mut self, observer: &mut dyn Observer) -> StopReason {
        loop {
            if self.t >= self.t_stop() {
                return StopReason::TimeReached;
            }
            if self.counters.attempts() >= self.settings.max_steps {
                return StopReason::StepBudget;
            }
            // At a synchronisation point (the sub-runs, which share the halt, end the run at
            // the last one too: a failed interval is not committed).
            if let Some(r) = self.settings.halt.reached(0) {
                return r;
            }
            if self.settings.until == Until::Disintegrated && self.disintegrated() {
                return StopReason::Disintegrated;
            }
            let mut t_end = (self.t + SYNC).min(self.t_stop());
            self.rest = self.resting_from();
            let mut clusters = std::mem::take(&mut self.scratch.clusters);
            self.partition(observer.coupled_from(), t_end, &mut clusters);
            if clusters.is_empty() {
                // Every grain is in free flight or at rest, and no gap closes within the
                // interval: nothing interacts before the first gap closes, so the interval
                // runs to half an interval before that (one coasting step, not one per
                // interval; the next partition then finds the closing well inside).
                let quiet = self.first_free_closing() - 0.5 * SYNC;
                t_end = t_end.max(quiet.min(self.t_stop()));
            }
            if let Err(stop) = self.settle(&mut clusters, t_end) {
                return stop;
            }
            let inside = self.stop_inside(&clusters, t_end);
            if let Some((event, _)) = inside {
                // The run ends inside the interval: integrate every cluster to that time.
                t_end = event.t;
                if let Err(stop) = self.settle_again(&mut clusters, t_end) {
                    return stop;
                }
                Self::end_with(&mut clusters, event);
            }
            let replay = Instant::now();
            let known = self.replay(&mut clusters, t_end, observer);
            self.phases.replay += replay.elapsed();
            let known = match known {
                Ok(known) => known,
                Err(stop) => return stop,
            };
            if let Some(t_known) = known.filter(|&t| t < t_end) {
                // The observer knows what it needs at the end of a step inside the interval:
                // the run ends there, as it does without clusters at the end of that step.
                t_end = t_known;
                if let Err(stop) = self.settle_again(&mut clusters, t_end) {
                    return stop;
                }
            }
            self.commit(&clusters, t_end);
            self.spare.extend(clusters.drain(..).map(|c| c.tape));
            self.scratch.clusters = clusters;
            if known.is_some() {
                // The observer asked to stop: that is the reason even when a physical stop
                // falls in the same interval.
                return StopReason::ObservableKnown;
            }
            if let Some((_, stop)) = inside {
                return stop;
            }
        }
    }

    /// Whether contact `j` joins its grains into one cluster at the current time: overlapping,
    /// or touching and approaching (a superset of the stepper's closed contacts).
    fn joined(&self, j: usize) -> bool {
        let d = self.position(j, self.t) - self.position(j + 1, self.t);
        d > 0.0 || (d == 0.0 && self.v[j] > self.v[j + 1])
    }

    /// The first grain of the resting block at the end of the chain: from it on, grains touch
    /// and are exactly at rest (`n - 1` when there is no such block). A grain that has moved
    /// never rests touching again, so the block only shrinks: the search starts from the last
    /// value.
    fn resting_from(&self) -> usize {
        let resting = |j: usize| {
            self.v[j] == 0.0 && self.v[j + 1] == 0.0 && self.x_ref[j] == self.x_ref[j + 1]
        };
        let mut f = self.rest;
        while f + 1 < self.n && !resting(f) {
            f += 1;
        }
        if self.rest == 0 {
            // The first search: the block is the longest resting tail.
            f = self.n - 1;
            while f > 0 && resting(f - 1) {
                f -= 1;
            }
        }
        f
    }

    /// The clusters at the current time, in chain order.
    fn partition(&self, coupled_from: usize, t_end: f64, clusters: &mut Vec<Cluster>) {
        let rest = self.rest;
        clusters.clear();
        let mut start = None;
        for j in 0..rest {
            match (self.joined(j) || self.free_closing(j, t_end), start) {
                (true, None) => start = Some(j),
                (false, Some(lo)) => {
                    clusters.push(Cluster::new(lo, j));
                    start = None;
                }
                _ => {}
            }
        }
        if let Some(lo) = start {
            clusters.push(Cluster::new(lo, rest));
        }
        if let Some(first) = clusters.iter().position(|c| c.hi >= coupled_from) {
            let lo = clusters[first].lo.min(coupled_from);
            let hi = clusters.last().map_or(lo, |c| c.hi);
            clusters.truncate(first);
            clusters.push(Cluster::new(lo, hi));
        }
        for c in clusters.iter_mut() {
            c.hi = self.with_margin(c.hi, MARGIN);
        }
    }

    /// A cluster reaching the resting block carries `margin` resting grains ahead.
    fn with_margin(&self, hi: usize, margin: usize) -> usize {
        let rest = self.rest;
        if hi >= rest {
            (rest + margin).max(hi).min(self.n - 1)
        } else {
            hi
        }
    }

    /// Integrates every cluster not yet integrated and merges clusters until no contact
    /// between two of them (or a cluster and a grain in free flight, or two such grains) can
    /// close in the interval.
    fn settle(&mut self, clusters: &mut Vec<Cluster>, t_end: f64) -> Result<(), StopReason> {
        loop {
            let sub_runs = Instant::now();
            let integrated = clusters
                .iter_mut()
                .filter(|c| !c.integrated)
                .try_for_each(|c| self.integrate_or_refill(c, t_end));
            let checks = Instant::now();
            self.phases.sub_runs += checks - sub_runs;
            integrated?;
            let mut conflicts = std::mem::take(&mut self.scratch.conflicts);
            let mut refills = std::mem::take(&mut self.scratch.refills);
            // Grown with the clusters (it holds at most one entry each), not when the first
            // refill comes, late in a run.
            refills.clear();
            refills.reserve(clusters.len());
            self.conflicts(clusters, t_end, &mut conflicts, &mut refills);
            // The clusters a merge keeps keep their integration, and their contacts with one
            // another their verdict.
            clusters.iter_mut().for_each(|c| c.checked = true);
            self.scratch.found.append(&mut conflicts);
            let refilled = !refills.is_empty();
            for &i in &refills {
                // Its steps again, with their interiors; then its contacts are checked again.
                let c = &mut clusters[i];
                (c.refill, c.integrated, c.checked) = (true, false, false);
            }
            self.scratch.refills = refills;
            // The merges wait for the verdicts on those interiors, so that the clusters merged
            // and the order of their integrations are those of checks on every interior (a
            // refill leaves `carried` as it was).
            let settled = !refilled && {
                std::mem::swap(&mut conflicts, &mut self.scratch.found);
                conflicts.sort_unstable();
                conflicts.dedup();
                let none = conflicts.is_empty();
                if !none {
                    self.merge(clusters, &conflicts);
                }
                conflicts.clear();
                none
            };
            self.scratch.conflicts = conflicts;
            self.phases.checks += checks.elapsed();
            if settled {
                return Ok(());
            }
        }
    }

    /// Integrates every cluster of the interval again, from its start to `t_end` (a stop inside
    /// it), and settles them as [`Self::settle`] does.
    fn settle_again(&mut self, clusters: &mut Vec<Cluster>, t_end: f64) -> Result<(), StopReason> {
        clusters.iter_mut().for_each(|c| {
            c.integrated = false;
            c.checked = false;
        });
        self.settle(clusters, t_end)
    }

    /// Integrates `c` over the interval ([`Self::integrate`]), or refills it where it is to
    /// be ([`Self::refill`]).
    fn integrate_or_refill(&mut self, c: &mut Cluster, t_end: f64) -> Result<(), StopReason> {
        if c.refill {
            self.refill(c, t_end)
        } else {
            self.integrate(c, t_end, None)
        }
    }

    /// Integrates `c` again from where its present integration started, with the same steps,
    /// now recording every step's interior (from then on, too). A refill leaves what the next
    /// sub-run starts from as it was, and neither halts nor runs out of steps: it repeats a
    /// sub-run that completed.
    fn refill(&mut self, c: &mut Cluster, t_end: f64) -> Result<(), StopReason> {
        (c.full, c.refill) = (true, false);
        let carried = self.carried;
        let done = self.integrate(c, t_end, Some(c.start));
        self.carried = carried;
        done
    }

    /// Integrates one cluster over the interval, from `from` where it is given (else from what
    /// the last sub-run learned); the front cluster is widened and integrated again while the
    /// pulse reaches its last grain.
    fn integrate(
        &mut self,
        c: &mut Cluster,
        t_end: f64,
        from: Option<Resume>,
    ) -> Result<(), StopReason> {
        loop {
            let (lo, hi) = (c.lo, c.hi);
            self.sys.sub_chain_into(lo, hi, &mut self.sub);
            self.start.t = self.t;
            let mut x = std::mem::take(&mut self.start.x);
            x.clear();
            x.extend((lo..=hi).map(|g| self.position(g, self.t)));
            self.start.x = x;
            self.start.v.clear();
            self.start.v.extend_from_slice(&self.v[lo..=hi]);
            let used = self.counters.attempts();
            // The cluster of the last grain stops at the last contact's release when the run
            // does: the interval then ends there, and no time after it is integrated.
            let last_opens = hi + 1 == self.n && self.settings.until == Until::LastContactOpened;
            let repeat = from.is_some();
            let settings = Settings {
                until: if last_opens {
                    Until::LastContactOpened
                } else {
                    Until::Time(t_end)
                },
                t_max: t_end,
                clusters: false,
                max_steps: if repeat {
                    u64::MAX
                } else {
                    self.settings.max_steps.saturating_sub(used).max(1)
                },
                halt: if repeat {
                    Halt::default()
                } else {
                    self.settings.halt.clone()
                },
                ..self.settings.clone()
            };
            if c.tape.comps.capacity() == 0 {
                if let Some(tape) = self.spare.pop() {
                    c.tape = tape;
                }
            }
            c.tape.clear(lo, hi);
            let widens = hi + 1 < self.n && hi >= self.rest;
            c.tape.stop_at_last = widens;
            // At the front the arrivals still to be found read every step's interior: recorded
            // from the start, they need no second integration.
            c.full |= hi >= self.rest;
            c.tape.full = c.full;
            self.speed_room(&mut c.tape);
            // The first step: the smallest step size the grains' clusters proposed last.
            let h0 = self.h_last[lo..=hi]
                .iter()
                .copied()
                .fold(f64::NAN, f64::min);
            c.start = from.unwrap_or(self.carried.with_step(h0));
            let buffers = std::mem::take(&mut self.buffers);
            let mut stepper =
                Stepper::new_in(&self.sub, &self.start, &settings, buffers).resume(c.start);
            let stop = stepper.run_in_place(&mut c.tape);
            let counters = stepper.counters();
            self.carried = stepper.resume_point();
            stepper.state_into(&mut c.tape.end_x, &mut c.tape.end_v);
            self.buffers = stepper.into_buffers();
            // The work of every sub-run counts, also of one a merge discards; its events count
            // only once committed (`commit`): they are the run's events.
            self.counters += Counters {
                events: 0,
                ..counters
            };
            if stop.is_failure() {
                return Err(stop);
            }
            let last = hi - lo;
            let reached = stop == StopReason::ObservableKnown
                || c.tape.end_v[last] != 0.0
                || c.tape.end_x[last] != self.start.x[last];
            if widens && reached {
                c.hi = self.with_margin(hi, 2 * (hi - self.rest).max(MARGIN));
                continue;
            }
            c.integrated = true;
            c.h = self.carried.step();
            return Ok(());
        }
    }

    /// The tape's record of what bounds its cluster's grains where a step's interior is not recorded
    /// (see [`Tape::envelope`]), from the start state of its sub-run.
    fn speed_room(&self, tape: &mut Tape) {
        let (sub, start) = (&self.sub, &self.start);
        let masses = sub.masses();
        let mass: f64 = masses.iter().sum();
        let momentum: f64 = masses.iter().zip(&start.v).map(|(m, v)| m * v).sum();
        let drift = momentum / mass;
        let kinetic: f64 = masses
            .iter()
            .zip(&start.v)
            .map(|(m, v)| 0.5 * m * (v - drift) * (v - drift))
            .sum();
        let energy = kinetic + sub.potential(&start.x);
        tape.drift = drift;
        tape.room.clear();
        // Widened for the round-off of the sums and the integrator's energy error.
        tape.room.extend(
            masses
                .iter()
                .map(|m| (2.0 * energy / m).sqrt() * (1.0 + 1e-6)),
        );
        let (c, n) = (sub.stiffnesses(), sub.exponent());
        // The most force contact j can carry: c d^(n-1) at the overlap where its potential
        // c d^n / n is the whole energy.
        let force = |j: usize| c[j] * (n * energy / c[j]).powf((n - 1.0) / n);
        tape.accel.clear();
        tape.accel.extend(masses.iter().enumerate().map(|(i, m)| {
            let left = if i > 0 { force(i - 1) } else { 0.0 };
            let right = if i + 1 < masses.len() { force(i) } else { 0.0 };
            (left + right) / m * (1.0 + 1e-6)
        }));
        tape.tol = match self.settings.method {
            Method::Dop853 { rtol, atol } => (rtol, atol),
            Method::Verlet { .. } => unreachable!("clusters run DOP853 only"),
        };
    }

    /// The track of grain `g` over the interval.
    fn track<'t>(&self, clusters: &'t [Cluster], owner: Option<usize>, g: usize) -> Track<'t> {
        match owner {
            Some(i) => Track::Tape(&clusters[i].tape, g),
            None => Track::Free {
                x_ref: self.x_ref[g],
                v: self.v[g],
                t_ref: self.t_ref[g],
            },
        }
    }

    /// The contacts between different clusters (or grains outside the clusters) that may
    /// close in the interval, into `out`, and into `refills` the clusters whose steps must be
    /// recorded with their interiors for a check to decide (a check that cannot decide between
    /// clusters that record every interior, which does not happen, takes the contact to close).
    fn conflicts(
        &self,
        clusters: &[Cluster],
        t_end: f64,
        out: &mut Vec<usize>,
        refills: &mut Vec<usize>,
    ) {
        out.clear();
        refills.clear();
        let Some(first) = (0..self.n).find(|&g| self.v[g] != 0.0) else {
            return;
        };
        let first = first.min(clusters.first().map_or(first, |c| c.lo));
        let last = clusters.last().map_or(first, |c| c.hi).max(self.rest);
        let mut c = 0;
        let owner_of = |g: usize, c: &mut usize| {
            while *c < clusters.len() && clusters[*c].hi < g {
                *c += 1;
            }
            (*c < clusters.len() && clusters[*c].lo <= g).then_some(*c)
        };
        for j in first.saturating_sub(1)..last.min(self.n - 1) {
            let (oa, ob) = (owner_of(j, &mut c), owner_of(j + 1, &mut c));
            if oa.is_some() && oa == ob {
                continue;
            }
            let checked = |o: Option<usize>| o.is_none_or(|o| clusters[o].checked);
            if (oa.is_some() || ob.is_some()) && checked(oa) && checked(ob) {
                continue;
            }
            let verdict = match (oa, ob) {
                (None, None) if self.free_closing(j, t_end) => Verdict::Touch,
                (None, None) => Verdict::Apart,
                _ => may_touch(
                    self.track(clusters, oa, j),
                    self.track(clusters, ob, j + 1),
                    self.t,
                    t_end,
                ),
            };
            let partial = [oa, ob]
                .into_iter()
                .flatten()
                .filter(|&o| !clusters[o].full);
            match verdict {
                Verdict::Apart => {}
                Verdict::Unresolved if partial.clone().next().is_some() => {
                    for o in partial {
                        if !refills.contains(&o) {
                            refills.push(o);
                        }
                    }
                }
                Verdict::Touch | Verdict::Unresolved => out.push(j),
            }
        }
    }

    /// The earliest time at which a gap between two grains in free flight (or at rest)
    /// closes, each moving on at its present velocity; infinite when none closes.
    fn first_free_closing(&self) -> f64 {
        (0..self.n.saturating_sub(1))
            .filter(|&j| self.v[j] > self.v[j + 1])
            .map(|j| {
                let gap = self.position(j + 1, self.t) - self.position(j, self.t);
                self.t + gap.max(0.0) / (self.v[j] - self.v[j + 1])
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// Whether two grains in free flight close their gap by `t_end`.
    fn free_closing(&self, j: usize, t_end: f64) -> bool {
        let (a, b) = (j, j + 1);
        a + 1 < self.n
            && self.v[a] > self.v[b]
            && self.position(a, t_end) >= self.position(b, t_end)
    }

    /// Merges the units on both sides of each conflicting contact; merged clusters are to be
    /// integrated again.
    fn merge(&mut self, clusters: &mut Vec<Cluster>, conflicts: &[usize]) {
        let mut spans = std::mem::take(&mut self.scratch.spans);
        spans.clear();
        spans.extend(clusters.iter().map(|c| (c.lo, c.hi, false)));
        spans.extend(conflicts.iter().map(|&j| (j, j + 1, true)));
        spans.sort_unstable();
        let mut merged = std::mem::take(&mut self.scratch.merged);
        merged.clear();
        for &(lo, hi, new) in &spans {
            match merged.last_mut() {
                Some(last) if lo <= last.1 => {
                    last.1 = last.1.max(hi);
                    last.2 = true;
                }
                _ => merged.push((lo, hi, new)),
            }
        }
        let mut before = std::mem::take(&mut self.scratch.before);
        std::mem::swap(clusters, &mut before);
        let mut old = before.drain(..).peekable();
        for &(lo, hi, changed) in &merged {
            // Unchanged spans keep their integration.
            while let Some(c) = old.next_if(|c| c.hi < lo) {
                self.spare.push(c.tape);
            }
            match old.peek() {
                Some(c) if !changed && c.lo == lo && c.hi == hi => {
                    clusters.push(old.next().expect("peeked"));
                }
                _ => clusters.push(Cluster::new(lo, self.with_margin(hi, MARGIN))),
            }
        }
        self.spare.extend(old.map(|c| c.tape));
        (self.scratch.spans, self.scratch.merged) = (spans, merged);
        self.scratch.before = before;
        // Margins may make neighbours overlap: join them.
        let mut i = 1;
        while i < clusters.len() {
            if clusters[i].lo <= clusters[i - 1].hi {
                let c = clusters.remove(i);
                let prev = &mut clusters[i - 1];
                let joined = Cluster::new(prev.lo, prev.hi.max(c.hi));
                let old = std::mem::replace(prev, joined);
                self.spare.extend([c.tape, old.tape]);
            } else {
                i += 1;
            }
        }
    }

    /// A physical stop inside the interval ending at `t_end`, found on the recorded tapes, and
    /// the event that makes it, at its exact time: the last contact's release
    /// (`last_contact_opened`), or the event after which the chain is disintegrated
    /// (`disintegrated`).
    fn stop_inside(&self, clusters: &[Cluster], t_end: f64) -> Option<(ContactEvent, StopReason)> {
        match self.settings.until {
            Until::LastContactOpened => self
                .last_release(clusters)
                .map(|e| (e, StopReason::LastContactOpened)),
            Until::Disintegrated => self
                .disintegration(clusters, t_end)
                .map(|e| (e, StopReason::Disintegrated)),
            Until::Time(_) => None,
        }
    }

    /// When the chain is disintegrated at `t_end`: the event that made it so. Velocities change
    /// only while a contact is closed, so from the interval's last event on (a release) every
    /// grain is in free flight: the run ends at that event, as it does without clusters, where
    /// the step cut there ends the run.
    fn disintegration(&self, clusters: &[Cluster], t_end: f64) -> Option<ContactEvent> {
        if !self.disintegrated_at(clusters, t_end) {
            return None;
        }
        let events = clusters.iter().flat_map(|c| c.tape.events.iter().copied());
        events.max_by(|a, b| a.t.total_cmp(&b.t))
    }

    /// The release of the last contact in this interval, if it happened.
    fn last_release(&self, clusters: &[Cluster]) -> Option<ContactEvent> {
        if self.n < 2 {
            return None;
        }
        let c = clusters.last().filter(|c| c.hi + 1 == self.n)?;
        c.tape
            .events
            .iter()
            .find(|e| e.contact + 2 == self.n && e.kind == EventKind::Release)
            .copied()
    }

    /// After the clusters were integrated again to the time of the stop event `e`: the event
    /// ends its cluster's last step, where the stepper, which reached that time as its end,
    /// did not locate it.
    fn end_with(clusters: &mut [Cluster], e: ContactEvent) {
        let Some(c) = clusters
            .iter_mut()
            .find(|c| c.lo <= e.contact && e.contact < c.hi)
        else {
            return;
        };
        let tape = &mut c.tape;
        let Some(last) = tape.records.last_mut() else {
            return;
        };
        let seen = tape.events[last.events.0..last.events.1]
            .iter()
            .any(|x| x.contact == e.contact && x.kind == e.kind);
        if !seen {
            tape.events.push(e);
            last.events.1 = tape.events.len();
        }
    }

    /// Hands the recorded steps to the observer, in order of their end times, until it says
    /// [`Flow::Stop`]; returns the end of the step at which it did. Each grain's steps come in
    /// time order, and when the observer stops, every step it has seen ends by that time. A
    /// step recorded without its interior is first offered as its ends
    /// ([`Observer::reads_interior`]); where the observer reads the interior, the cluster's
    /// steps are integrated again with theirs ([`Self::refill`]).
    fn replay(
        &mut self,
        clusters: &mut [Cluster],
        t_end: f64,
        observer: &mut dyn Observer,
    ) -> Result<Option<f64>, StopReason> {
        let mut order = std::mem::take(&mut self.scratch.order);
        order.clear();
        order.extend(
            clusters
                .iter()
                .enumerate()
                .flat_map(|(c, cl)| (0..cl.tape.records.len()).map(move |r| (c, r)))
                .map(|(c, r)| (clusters[c].tape.records[r].t1, c, r)),
        );
        // Unique keys (a cluster's records differ): the unstable sort orders as a stable one
        // would, without its scratch buffer.
        order.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
        for c in clusters.iter() {
            self.clustered[c.lo..=c.hi].fill(true);
        }
        let mut stop = None;
        if clusters.is_empty() && self.coast(t_end, observer) == Flow::Stop {
            stop = Some(t_end);
        }
        let mut refilled = Ok(());
        for &(_, c, r) in &order {
            let (tape, rec) = (&clusters[c].tape, &clusters[c].tape.records[r]);
            for g in tape.lo..=tape.hi {
                (self.fx[g], self.fv[g], self.ft[g]) = tape.free_triple(rec, g);
            }
            for (s, &g) in tape.act(rec).iter().enumerate() {
                self.slot[g] = s as u32;
            }
            if !rec.interior && observer.reads_interior(&self.recorded(&clusters[c].tape, r)) {
                refilled = self.refill(&mut clusters[c], t_end);
                if refilled.is_err() {
                    break;
                }
            }
            let tape = &clusters[c].tape;
            let flow = observer.observe(&self.recorded(tape, r));
            for &g in tape.act(&tape.records[r]) {
                self.slot[g] = NO_SLOT;
            }
            if flow == Flow::Stop {
                stop = Some(tape.records[r].t1);
                break;
            }
        }
        for c in clusters.iter() {
            self.clustered[c.lo..=c.hi].fill(false);
        }
        self.scratch.order = order;
        refilled.map(|()| stop)
    }

    /// The segment of record `r` of `tape` (its free grains' triples and slots set).
    fn recorded<'t>(&'t self, tape: &'t Tape, r: usize) -> Segment<'t> {
        let rec = &tape.records[r];
        let comps = &tape.comps[rec.comps..rec.comps + (1 + DENSE_ROWS) * rec.ncomp];
        Segment {
            system: self.sys,
            t0: rec.t0,
            t1: rec.t1,
            time_linear: rec.time_linear,
            interp: Interpolant::Rk {
                y0: &comps[..rec.ncomp],
                coeffs: &comps[rec.ncomp..],
                ncomp: rec.ncomp,
            },
            slot: &self.slot,
            integrated: tape.act(rec),
            free: FreeFlight {
                x_ref: &self.fx,
                v: &self.fv,
                t_ref: &self.ft,
            },
            events: &tape.events[rec.events.0..rec.events.1],
            cover: Cover::Cluster {
                lo: tape.lo,
                hi: tape.hi,
                clustered: &self.clustered,
                drift: tape.drift,
                room: &tape.room,
            },
            interior: rec.interior,
        }
    }

    /// No cluster: every grain is in free flight or at rest over the interval.
    fn coast(&mut self, t_end: f64, observer: &mut dyn Observer) -> Flow {
        let mut coeffs = [0.0; DENSE_ROWS];
        coeffs[0] = t_end - self.t;
        self.counters.steps += 1;
        observer.observe(&Segment {
            system: self.sys,
            t0: self.t,
            t1: t_end,
            time_linear: true,
            interp: Interpolant::Rk {
                y0: &[self.t],
                coeffs: &coeffs,
                ncomp: 1,
            },
            slot: &self.slot,
            integrated: &[],
            free: FreeFlight {
                x_ref: &self.fx,
                v: &self.fv,
                t_ref: &self.ft,
            },
            events: &[],
            cover: Cover::All,
            interior: true,
        })
    }

    /// The state at the interval's end becomes the current one.
    fn commit(&mut self, clusters: &[Cluster], t_end: f64) {
        for c in clusters {
            self.counters.events += c.tape.events.len() as u64;
            debug_assert!(c.integrated, "every cluster is integrated");
            let (x, v) = (&c.tape.end_x, &c.tape.end_v);
            self.h_last[c.lo..=c.hi].fill(c.h);
            for g in c.lo..=c.hi {
                let (xg, vg) = (x[g - c.lo], v[g - c.lo]);
                (self.x_ref[g], self.v[g], self.t_ref[g]) = (xg, vg, t_end);
                (self.fx[g], self.fv[g], self.ft[g]) = (xg, vg, t_end);
            }
        }
        self.t = t_end;
    }

    /// All contacts open, none resting, and velocities non-decreasing along the chain.
    fn disintegrated(&self) -> bool {
        disintegrated((0..self.n).map(|g| (self.position(g, self.t), self.v[g])))
    }

    /// [`Self::disintegrated`] at `t_end` of an interval integrated but not committed: the
    /// clusters' grains at the ends of their tapes, the others in free flight.
    fn disintegrated_at(&self, clusters: &[Cluster], t_end: f64) -> bool {
        let mut next = clusters.iter().peekable();
        disintegrated((0..self.n).map(|g| {
            while next.peek().is_some_and(|c| c.hi < g) {
                next.next();
            }
            match next.peek() {
                Some(c) if c.lo <= g => (c.tape.end_x[g - c.lo], c.tape.end_v[g - c.lo]),
                _ => (self.position(g, t_end), self.v[g]),
            }
        }))
    }
}

/// Whether grains with these positions and velocities, in chain order, have every contact open
/// and velocities non-decreasing along the chain.
fn disintegrated(grains: impl Iterator<Item = (f64, f64)>) -> bool {
    let mut previous: Option<(f64, f64)> = None;
    for (x, v) in grains {
        if let Some((xp, vp)) = previous {
            let d = xp - x;
            let open = d < 0.0 || (d == 0.0 && vp < v);
            if !open || vp > v {
                return false;
            }
        }
        previous = Some((x, v));
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    fn free(x_ref: f64, v: f64) -> Track<'static> {
        Track::Free {
            x_ref,
            v,
            t_ref: 0.0,
        }
    }

    #[test]
    fn free_tracks_touch_exactly_when_their_gap_closes_in_the_interval() {
        // Overlap x_a - x_b = -0.7 + t: it reaches 0 at t = 0.7.
        assert_eq!(
            may_touch(free(-0.7, 1.0), free(0.0, 0.0), 0.0, 1.0),
            Verdict::Touch
        );
        assert_eq!(
            may_touch(free(-1.3, 1.0), free(0.0, 0.0), 0.0, 1.0),
            Verdict::Apart
        );
        // Separating grains never touch.
        assert_eq!(
            may_touch(free(-0.1, -1.0), free(0.0, 0.0), 0.0, 1.0),
            Verdict::Apart
        );
    }

    /// A tape of one grain (components x, v, t) with one time-linear record over [0, 1]: its
    /// start `y0`, its first row `row0` (the change over the step), and whether its interior
    /// is recorded (the other rows are zero), at rtol = atol = 1e-10, with no velocity room.
    fn one_step(y0: [f64; 3], row0: [f64; 3], interior: bool) -> Tape {
        let mut tape = Tape::default();
        tape.clear(0, 0);
        tape.tol = (1e-10, 1e-10);
        tape.comps.extend_from_slice(&y0);
        let mut rows = vec![0.0; DENSE_ROWS * 3];
        rows[..3].copy_from_slice(&row0);
        tape.comps.extend_from_slice(&rows);
        tape.act.push(0);
        tape.free.extend_from_slice(&[0.0, 0.0, 0.0]);
        tape.records.push(Record {
            t0: 0.0,
            t1: 1.0,
            time_linear: true,
            ncomp: 3,
            comps: 0,
            act: (0, 1),
            events: (0, 0),
            free: 0,
            interior,
        });
        tape
    }

    #[test]
    fn a_recorded_track_is_bounded_by_its_hull_and_samples() {
        // One record of a grain moving as x = -0.5 + t (F0 of x: x(1) - x(0) = 1).
        let tape = one_step([-0.5, 1.0, 0.0], [1.0, 0.0, 0.0], true);
        let track = Track::Tape(&tape, 0);
        assert_eq!(tape.position(&tape.records[0], 0, 0.25), -0.25);
        let ((lo, hi), speed, _) = tape.bounds(&tape.records[0], 0);
        assert!(lo <= -0.5 && hi >= 0.5 && speed >= 1.0);
        // A resting grain at 0.6 is reached at t = 1.1: not within [0, 1]; one at 0.4 is.
        assert_eq!(may_touch(track, free(0.6, 0.0), 0.0, 1.0), Verdict::Apart);
        assert_eq!(may_touch(track, free(0.4, 0.0), 0.0, 1.0), Verdict::Touch);
    }

    /// A step recorded without its interior: a grain at -0.5 and -0.3 at its ends, with its
    /// velocity within 0 ± 1 (the cluster's energy), lies between -0.9 and 0.1 (the lines of
    /// slopes ±1 through both ends cross there), widened by the tolerance's pad; a check whose
    /// other track enters those bounds cannot decide, one that stays out finds them apart.
    #[test]
    fn a_step_without_its_interior_is_bounded_by_the_clusters_energy() {
        let mut tape = one_step([-0.5, 0.1, 0.0], [0.2, 0.0, 0.0], false);
        tape.room.push(1.0);
        // So large an acceleration that the tangents bound nothing here.
        tape.accel.push(1e3);
        let ((lo, hi), speed, _) = tape.bounds(&tape.records[0], 0);
        assert!((lo + 0.9).abs() < 1e-8 && lo <= -0.9, "lower bound {lo}");
        assert!((hi - 0.1).abs() < 1e-8 && hi >= 0.1, "upper bound {hi}");
        assert_eq!(speed, 1.0);
        let track = Track::Tape(&tape, 0);
        assert_eq!(may_touch(track, free(0.15, 0.0), 0.0, 1.0), Verdict::Apart);
        // Within the bounds, though far from the ends: the step must be recorded whole.
        assert_eq!(
            may_touch(track, free(0.05, 0.0), 0.0, 1.0),
            Verdict::Unresolved
        );
    }

    /// The same step with the velocity 0.1 at its start and 0.3 at its end (rows: x, v, t) and
    /// an acceleration of at most 0.5: within 0.5 t^2 / 2 of the tangent at the nearer end
    /// (both tangents reach -0.45 half-way, bent by at most 0.5 / 8 there), the grain stays
    /// within [-0.5125, -0.3] over the step (widened by the pad), well inside the lines of
    /// slopes ±1, which allow [-0.9, 0.1].
    #[test]
    fn a_bounded_acceleration_keeps_a_step_near_its_tangents() {
        let mut tape = one_step([-0.5, 0.1, 0.0], [0.2, 0.2, 1.0], false);
        tape.room.push(1.0);
        tape.accel.push(0.5);
        let ((lo, hi), _, _) = tape.bounds(&tape.records[0], 0);
        assert!(
            (lo + 0.5125).abs() < 1e-8 && lo <= -0.5125,
            "lower bound {lo}"
        );
        assert!((hi + 0.3).abs() < 1e-8 && hi >= -0.3, "upper bound {hi}");
    }

    /// Records every observed segment's interior flag; reads the interior or not.
    struct Interiors {
        reads: bool,
        seen: Vec<bool>,
    }

    impl Observer for Interiors {
        fn reads_interior(&mut self, _: &Segment<'_>) -> bool {
            self.reads
        }

        fn observe(&mut self, segment: &Segment<'_>) -> Flow {
            self.seen.push(segment.interior);
            Flow::Continue
        }

        fn coupled_from(&self) -> usize {
            usize::MAX
        }
    }

    /// The wake of a decorated chain: an observer that reads no interior gets steps without
    /// theirs; one that reads every interior gets each step whole, the clusters integrated
    /// again for it with the same steps, so that both runs end in the same state, bit for bit,
    /// and see as many steps.
    #[test]
    fn an_observer_that_reads_interiors_gets_every_step_whole() {
        let chain = crate::chain::Chain::decorated(12, 0.3, 2.5).expect("chain");
        let sys = System::of_chain(&chain).expect("system");
        let initial = State::impact(sys.len(), 1.0);
        let settings = Settings {
            clusters: true,
            ..Settings::dop853(1e-10, Until::Time(60.0))
        };
        let mut runs = [true, false].map(|reads| {
            let mut observer = Interiors {
                reads,
                seen: Vec::new(),
            };
            let run =
                crate::integrate::integrate(&sys, &initial, &settings, &mut observer).expect("run");
            (run, observer.seen)
        });
        let [(whole, whole_seen), (ends, ends_seen)] = &mut runs;
        assert!(whole_seen.iter().all(|&interior| interior));
        assert!(ends_seen.iter().any(|&interior| !interior));
        assert_eq!(whole_seen.len(), ends_seen.len());
        assert_eq!(whole.state, ends.state);
        assert!(whole.counters.rhs_evals > ends.counters.rhs_evals);
        // The work without the interiors nobody reads (deterministic; pinned, so that a change
        // of it is seen): 2973 steps and 46923 right-hand sides with every interior read.
        assert_eq!(
            (ends.counters.steps, ends.counters.rhs_evals),
            (1971, 30262),
            "work (pinned)"
        );
    }
}
