//! The leaving-out itself, done and checked against the full run.
//!
//! The front-observing scene (peak velocities and arrival times of the large granules, the
//! decorated chain of [`super::measure_scene`]) is run two ways, and a control (below):
//! - **full**: the whole chain from the impact to `t_end`;
//! - **left out**: the whole chain to the cut `T`, then only grains `j + 1..` (a chain of their
//!   own, started from their state at `T`) to `t_end`. The block `0..=j` is not integrated
//!   after `T`.
//!
//! The second run certifies itself: on every step after `T` it checks that grain `j + 1` stays
//! above the block's line `x_j(T) + s (t - T)` ([`super::block_bound`]). Each step is cut into
//! [`PIECES`] pieces; on a piece `[ta, tb]` grain `j + 1` is at least at
//! `x(ta) + min(0, v_low) (tb - ta)`, with `v_low` the step's lower velocity bound
//! ([`decochain::integrate::Segment::velocity_range`]), and the line at most at the larger of its
//! values at `ta` and `tb`.
//! If that margin stays positive, the block never touched grain `j + 1` (its last grain stays
//! under the line as long as it is isolated, and it is isolated until it touches grain `j + 1`),
//! so grains `j + 1..` moved as in the full chain: the proof holds up to the dense output's
//! error (which the margins, printed in performance.md, exceed by many orders). If it fails,
//! the run stops and says so (a real use would go back to `T` with the block).
//!
//! The observables of granules ahead of the block combine the two pieces: the peak is the
//! larger of the peaks before and after `T`, the arrival the first known. The block's own
//! granules are compared only where their peak is provably final at `T` (no larger than the
//! bound on their speed from `T` on, which caps every later velocity).
//!
//! A third run is the control: the whole chain to `T`, then the whole chain again from its
//! state at `T`, nothing left out. It differs from the full run only by its step sequence
//! after `T`, so its differences are those any change of the step sequence makes at this
//! tolerance: the yardstick of the left-out run's.

use super::Error;
use super::{block_bound, relative_speed_cap, BlockBound, EXPONENT, R};
use decochain::bench::{timed_within, Timing};
use decochain::chain::Chain;
use decochain::integrate::{
    integrate, Counters, Flow, Observer, Run, Segment, Settings, State, System, Until,
};
use decochain::observe::{Granule, ObserveSpec, Recorder, Selection, Tee};
use serde::Serialize;

/// Pieces per step of the certificate's check.
pub const PIECES: usize = 8;
/// Tolerance of both runs in the bench (the goal: every observable unchanged to 1e-12).
pub const LEAVE_OUT_RTOL: f64 = 1e-12;
/// The goal: every compared peak velocity unchanged to this (absolute), every arrival time to
/// this relative to itself. Arrival times are compared relatively because they are located
/// only to `max(1e-12, 4 ulp(t))` absolute ([`decochain::observe::time_tolerance`], DESIGN.md
/// section 3): two runs of the same motion may place them up to twice that apart.
pub const UNCHANGED: f64 = 1e-12;

/// The certificate of the left-out run: grain 0 of the reduced chain (grain `j + 1` of the
/// whole chain) against the block's line.
#[derive(Debug, Clone, Copy)]
struct Certificate {
    /// `x_j(T)`.
    x_j: f64,
    /// `T`.
    cut: f64,
    /// `s`.
    speed: f64,
    /// The smallest margin seen (positive while the proof holds).
    closest: f64,
}

impl Observer for Certificate {
    fn observe(&mut self, seg: &Segment<'_>) -> Flow {
        let (t0, t1) = (seg.t0(), seg.t1());
        let slope = seg.velocity_range(0).0.min(0.0);
        for p in 0..PIECES {
            let ta = t0 + (t1 - t0) * p as f64 / PIECES as f64;
            let tb = t0 + (t1 - t0) * (p + 1) as f64 / PIECES as f64;
            let lowest = seg.position(0, seg.theta_at(ta)) + slope * (tb - ta);
            // The line's highest point on the piece: its end, or its start when s < 0.
            let line = self.x_j + (self.speed * (ta - self.cut)).max(self.speed * (tb - self.cut));
            self.closest = self.closest.min(lowest - line);
        }
        if self.closest > 0.0 {
            Flow::Continue
        } else {
            Flow::Stop
        }
    }
}

/// Work and wall time of one way of running the scene.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Work {
    /// Wall time over the repetitions.
    pub timing: Timing,
    /// Work counters (both pieces for the left-out run).
    pub counters: Counters,
    /// Relative energy error of the last piece.
    pub energy_error: f64,
}

/// The comparison of the left-out run with the full run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LeaveOut {
    /// Large granules of the decorated chain.
    pub large: usize,
    /// End of the scene.
    pub t_end: f64,
    /// Tolerance of both runs.
    pub rtol: f64,
    /// The cut `T`.
    pub cut: f64,
    /// The block's bound at `T` in the left-out run's own state.
    pub bound: BlockBound,
    /// The smallest margin of the certificate; positive: the proof holds.
    pub closest: f64,
    /// Whether the certificate held to `t_end`.
    pub certified: bool,
    /// The full run.
    pub full: Work,
    /// The left-out run.
    pub left_out: Work,
    /// The left-out run's observables against the full run's.
    pub compared: Differences,
    /// The control's (restarted at `T`, nothing left out) against the full run's.
    pub restarted: Differences,
}

/// Observables of one run against the full run's.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct Differences {
    /// Large granules ahead of the block (every granule for the control), every observable
    /// compared.
    pub ahead: usize,
    /// Large granules of the block whose peak is provably final at `T` (compared too).
    pub final_in_block: usize,
    /// Large granules of the block whose peak is not provably final (not compared).
    pub open_in_block: usize,
    /// Largest difference of a compared peak velocity.
    pub peak: f64,
    /// Largest difference of a compared arrival time.
    pub arrival: f64,
    /// Largest difference of a compared arrival time relative to it.
    pub arrival_relative: f64,
    /// Granules whose arrival is known in one run and not in the other.
    pub arrival_mismatches: usize,
}

/// What the scene observes: peaks and arrivals of the large granules, to the end.
fn front_spec() -> ObserveSpec {
    ObserveSpec {
        grains: Selection::Large,
        peaks: true,
        arrivals: true,
        stop_when_arrived: false,
    }
}

/// Runs `chain` from `init` with the recorder of [`front_spec`] and `decider`, which may stop
/// the run.
fn recorded(
    chain: &Chain,
    init: &State,
    settings: &Settings,
    decider: &mut dyn Observer,
) -> Result<(Run, Vec<Granule>), Error> {
    let sys = System::of_chain(chain)?;
    let mut recorder = Recorder::new(chain.kinds(), front_spec())?;
    let run = {
        let mut tee = Tee::new(vec![decider], vec![&mut recorder]);
        integrate(&sys, init, settings, &mut tee)?
    };
    if run.stop.is_failure() {
        return Err(format!("the wake leave-out's run failed ({})", run.stop.name()).into());
    }
    let granules = recorder.granules(&run.state);
    Ok((run, granules))
}

/// A run cut at `T`: observables of the whole chain's large granules before `T`, and of
/// grains `first..` after it (in whole-chain indices), the block's bound and the certificate
/// (none for the control), the counters of both pieces and the last piece's energy error.
struct CutRun {
    before: Vec<Granule>,
    after: Vec<Granule>,
    bound: Option<BlockBound>,
    closest: f64,
    counters: Counters,
    energy_error: f64,
}

/// The whole chain to `cut`, then grains `first..` alone to `t_end`, from their state at
/// `cut`: the left-out run for `first = j + 1` (certified), the control for `first = 0`.
fn run_from_cut(
    chain: &Chain,
    t_end: f64,
    cut: f64,
    first: usize,
    rtol: f64,
) -> Result<CutRun, Error> {
    let init = State::impact(chain.len(), 1.0);
    let (head, before) = recorded(
        chain,
        &init,
        &Settings::dop853(rtol, Until::Time(cut)),
        &mut (),
    )?;
    let s = &head.state;
    let bound = match first.checked_sub(1) {
        None => None,
        Some(j) => Some(
            block_bound(&System::of_chain(chain)?, &s.x, &s.v, j)
                .ok_or_else(|| format!("the wake leave-out: contact {j} is closed at T = {cut}"))?,
        ),
    };
    let rest = Chain::custom(
        chain.radii()[first..].to_vec(),
        Some(chain.kinds()[first..].to_vec()),
        chain.exponent(),
    )?;
    let rest_init = State {
        t: s.t,
        x: s.x[first..].to_vec(),
        v: s.v[first..].to_vec(),
    };
    let mut certificate = bound.map(|b| Certificate {
        x_j: s.x[b.j],
        cut: s.t,
        speed: b.speed,
        closest: f64::INFINITY,
    });
    let decider: &mut dyn Observer = match certificate.as_mut() {
        Some(c) => c,
        None => &mut (),
    };
    let settings = Settings::dop853(rtol, Until::Time(t_end));
    let (tail, after) = recorded(&rest, &rest_init, &settings, decider)?;
    let mut counters = head.counters;
    counters += tail.counters;
    Ok(CutRun {
        before,
        after: after
            .into_iter()
            .map(|g| Granule {
                index: g.index + first,
                ..g
            })
            .collect(),
        bound,
        closest: certificate.map_or(f64::INFINITY, |c| c.closest),
        counters,
        energy_error: tail.energy_error,
    })
}

/// The speed bound of grain `i` of the block (`u_i` of the module doc of [`super`]).
fn grain_bound(sys: &System, bound: &BlockBound, i: usize) -> f64 {
    let m = sys.masses();
    let mass: f64 = m[..=bound.j].iter().sum();
    bound.centre_velocity.abs() + relative_speed_cap(bound.internal_energy, mass, m[i])
}

/// The observables of `cut` against the full run's `full` (module doc); `sys` is the whole
/// chain's.
fn differences(sys: &System, full: &[Granule], cut: &CutRun) -> Differences {
    let mut d = Differences::default();
    let first = cut.bound.map_or(0, |b| b.j + 1);
    for (whole, before) in full.iter().zip(&cut.before) {
        let (peak, arrival) = if whole.index >= first {
            let Some(after) = cut.after.iter().find(|g| g.index == whole.index) else {
                continue;
            };
            d.ahead += 1;
            (
                before.peak_velocity.max(after.peak_velocity),
                before.arrival_time.or(after.arrival_time),
            )
        } else if cut
            .bound
            .is_some_and(|b| before.peak_velocity >= grain_bound(sys, &b, whole.index))
        {
            d.final_in_block += 1;
            (before.peak_velocity, before.arrival_time)
        } else {
            d.open_in_block += 1;
            continue;
        };
        d.peak = d.peak.max((peak - whole.peak_velocity).abs());
        match (arrival, whole.arrival_time) {
            (Some(a), Some(b)) => {
                d.arrival = d.arrival.max((a - b).abs());
                d.arrival_relative = d.arrival_relative.max((a - b).abs() / b.abs());
            }
            (None, None) => {}
            _ => d.arrival_mismatches += 1,
        }
    }
    d
}

/// Runs the full and the left-out run, each `repetitions` times, and the control once, and
/// compares (module doc). `cut` and `j` are the cut and the block's last grain, typically from
/// [`super::measure_scene`]'s best row ([`super::WakeMeasurement::best_cut`]).
pub fn compare(
    large: usize,
    t_end: f64,
    cut: f64,
    j: usize,
    rtol: f64,
    repetitions: usize,
) -> Result<LeaveOut, Error> {
    let chain = Chain::decorated(large, R, EXPONENT)?;
    let sys = System::of_chain(&chain)?;
    let init = State::impact(chain.len(), 1.0);
    let full_settings = Settings::dop853(rtol, Until::Time(t_end));
    let (full_timing, full) = timed_within(repetitions, f64::INFINITY, || {
        recorded(&chain, &init, &full_settings, &mut ())
    });
    let (full_run, full_granules) = full?;
    let (left_timing, left) = timed_within(repetitions, f64::INFINITY, || {
        run_from_cut(&chain, t_end, cut, j + 1, rtol)
    });
    let left = left?;
    let control = run_from_cut(&chain, t_end, cut, 0, rtol)?;
    Ok(LeaveOut {
        large,
        t_end,
        rtol,
        cut,
        bound: left.bound.expect("the left-out run has a block"),
        closest: left.closest,
        certified: left.closest > 0.0,
        full: Work {
            timing: full_timing,
            counters: full_run.counters,
            energy_error: full_run.energy_error,
        },
        left_out: Work {
            timing: left_timing,
            counters: left.counters,
            energy_error: left.energy_error,
        },
        compared: differences(&sys, &full_granules, &left),
        restarted: differences(&sys, &full_granules, &control),
    })
}

impl LeaveOut {
    /// Whether every compared observable is unchanged to [`UNCHANGED`] (and the proof held).
    pub fn unchanged(&self) -> bool {
        let c = &self.compared;
        self.certified
            && c.arrival_mismatches == 0
            && c.peak <= UNCHANGED
            && c.arrival_relative <= UNCHANGED
    }
}

/// The part of performance.md's wake section on the run that leaves the block out.
pub fn section(out: &mut String, l: &LeaveOut) {
    use super::{sci, secs, VOLATILE};
    use std::fmt::Write;
    let b = &l.bound;
    let _ = writeln!(
        out,
        "### The leaving-out, run and compared with the full run\n\n\
         At the cut that leaves out the most grain-time, T = {}, the block is grains 0..={} \
         ({} grains), s = {:.4}. The left-out run integrates the whole chain to T, then grains \
         {}.. alone, from their state at T, to t = {}; it certifies itself on every step \
         (grain {} above the line, {} pieces per step, bounds from the dense output: \
         `examples/wake_leave_out/leave_out.rs`). Smallest margin: {} ({}). Both runs at rtol {:e}, each \
         timed {} times.\n",
        l.cut,
        b.j,
        b.j + 1,
        b.speed,
        b.j + 1,
        l.t_end,
        b.j + 1,
        PIECES,
        sci(Some(l.closest)),
        if l.certified {
            "the proof holds"
        } else {
            "the proof FAILED, the run stopped"
        },
        l.rtol,
        l.full.timing.repetitions
    );
    out.push_str(
        "| run | wall (median) | min | max | steps | RHS evals | grain-stage updates | energy error |\n\
         |---|---|---|---|---|---|---|---|\n",
    );
    for (name, w) in [("full", &l.full), ("left out", &l.left_out)] {
        let _ = writeln!(
            out,
            "| {name} | {} | {} | {} | {} | {} | {} | {} {VOLATILE} |",
            secs(Some(w.timing.median)),
            secs(Some(w.timing.min)),
            secs(Some(w.timing.max)),
            w.counters.steps,
            w.counters.rhs_evals,
            w.counters.grain_stage_updates,
            sci(Some(w.energy_error))
        );
    }
    let saved = |full: f64, left: f64| 100.0 * (full - left) / full;
    let verdict = |ok: bool| if ok { "met" } else { "NOT met" };
    let (c, r) = (&l.compared, &l.restarted);
    let _ = writeln!(
        out,
        "\nSaving: {:.3}% of the grain-stage updates, {:.1}% of the median wall time. \
         {VOLATILE}\n\n\
         Compared: peak velocities and arrival times of the {} large granules ahead of the \
         block, and of the {} of the block whose peak is provably final at T (at least the \
         bound on their speed); {} of the block are not provably final and not compared. Peak \
         velocities differ by at most {}, arrival times by at most {} ({} relative; arrival \
         times are located to max(1e-12, 4 ulp(t)) absolute, so they are compared relative to \
         themselves), {} arrivals known in one run only. Goal, every observable unchanged to \
         1e-12: {}.\n\n\
         The control, restarted at T with nothing left out (the whole chain to T, then the \
         whole chain again from its state at T: only the step sequence after T differs from \
         the full run's), differs from the full run by at most {} in the peak velocities and \
         {} ({} relative) in the arrival times of all {} large granules, {} arrivals known in \
         one run only: what any change of the step sequence makes at rtol {:e}.\n",
        saved(
            l.full.counters.grain_stage_updates as f64,
            l.left_out.counters.grain_stage_updates as f64
        ),
        saved(l.full.timing.median, l.left_out.timing.median),
        c.ahead,
        c.final_in_block,
        c.open_in_block,
        sci(Some(c.peak)),
        sci(Some(c.arrival)),
        sci(Some(c.arrival_relative)),
        c.arrival_mismatches,
        verdict(l.unchanged()),
        sci(Some(r.peak)),
        sci(Some(r.arrival)),
        sci(Some(r.arrival_relative)),
        r.ahead,
        r.arrival_mismatches,
        l.rtol
    );
}
