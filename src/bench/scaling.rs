//! Scaling with chain length (performance.md, "Scaling with chain length"). Each point (one N,
//! one method) runs in its own process, this executable re-invoked with the hidden command
//! `bench-scale-point`, because its peak memory (`VmHWM`) only grows: a shared process would
//! report the largest point's peak for every later one.

use super::peers::{self, Peer, GSL_RKF45_KEY};
use super::{pick, BenchError, BenchOptions, Row, Timing};
use crate::budget::{peak_resident_bytes, Watchdog};
use crate::chain::Chain;
use crate::integrate::{
    integrate, Counters, Flow, Observer, Segment, Settings, State, System, Until,
};
use serde::{Deserialize, Serialize};
use std::time::Duration;

/// The tolerance of every scaling run.
pub const SCALING_RTOL: f64 = 1e-10;
/// The looser tolerance at which GSL rkf45 also runs, up to N = 10^3: the comparison the
/// long-chain goal names (ours at [`SCALING_RTOL`] against it).
pub const LOOSE_GSL_RTOL: f64 = 1e-8;
/// The small radius of the scaling chains.
pub const SCALING_SMALL_RADIUS: f64 = 0.3;
/// Chain lengths (large granules); N = 300 and 10^3 are those of the long-chain counters.
pub const LENGTHS: [usize; 5] = [100, 300, 1_000, 10_000, 100_000];
/// Chain lengths with `--quick`.
pub const QUICK_LENGTHS: [usize; 3] = [100, 1_000, 10_000];
/// Wall-time limit of one of our runs up to N = 10^3 (s): they complete well within it.
pub const OURS_BUDGET_SECONDS: f64 = 300.0;
/// The longest chain that limit applies to; beyond it every run (ours and the peers') has
/// [`LONG_BUDGET_SECONDS`]: those runs stop at it and measure how far they got and, for
/// ours, the wall time per event.
pub const SHORT_BUDGET_MAX_LARGE: usize = 1_000;
/// Wall-time limit of one peer run up to N = 10^3 (s).
pub const PEER_BUDGET_SECONDS: f64 = 12.0;
/// Wall-time limit of every run beyond N = 10^3 (s).
pub const LONG_BUDGET_SECONDS: f64 = 5.0;
/// Wall-time limit of any run with `--quick` (s).
pub const QUICK_BUDGET_SECONDS: f64 = 1.5;
/// Memory budget of any run (bytes).
pub const MEMORY_BUDGET: u64 = 4 << 30;
/// Bins of the events-per-unit-time curve.
const RATE_BINS: usize = 60;
/// The chain length of the long-chain goals.
pub const GOAL_LARGE: usize = 1_000;
/// The goals at [`GOAL_LARGE`] (ours at the scaling tolerance to the last release): peer key,
/// its name, and how many times faster ours should be.
pub const LONG_CHAIN_GOALS: [(&str, &str, f64); 2] = [
    (LOOSE_GSL_KEY, LOOSE_GSL_NAME, 2.0),
    (
        "ode_solvers-dop853",
        "ode_solvers Dop853 (same tolerance)",
        4.0,
    ),
];
/// At [`GOAL_LARGE`], ours and the peers of [`LONG_CHAIN_GOALS`] run in this many interleaved
/// rounds, one run of each per round (`--quick` aside): a goal's ratio is the median of the
/// rounds' ratios, so that a drift of this machine's speed slower than one round cancels (run
/// one after the other, the same two programs gave ratios 0.48 and 0.59 on two days).
pub const GOAL_ROUNDS: usize = 3;

/// The method key of ours in the scaling table: DOP853 with clusters that advance with their
/// own step sizes ([`crate::integrate::clusters`]), which is what long chains need (with one
/// step for the whole chain every event of the wake ends every grain's step).
pub const OURS: &str = "ours-dop853-clusters";
/// The series key of GSL rkf45 at [`LOOSE_GSL_RTOL`].
pub const LOOSE_GSL_KEY: &str = "gsl-rkf45-loose";
/// Its name in the tables.
pub const LOOSE_GSL_NAME: &str = "GSL odeiv2 rkf45 at tolerance 1e-8";

/// What a child process reports.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScalePoint {
    pub method: String,
    /// The tolerance it ran at (rtol = atol).
    pub rtol: f64,
    pub large: usize,
    pub grains: usize,
    /// Wall times of the repetitions (s).
    pub wall_seconds: Vec<f64>,
    /// Time reached by the last repetition.
    pub t_reached: f64,
    pub steps: u64,
    pub rhs_evals: u64,
    /// Rejected step attempts (ours).
    pub rejected_steps: Option<u64>,
    /// Contact events (ours).
    pub events: Option<u64>,
    /// Integrated grains summed over RHS evaluations (ours).
    pub grain_stage_updates: Option<u64>,
    /// Relative energy error at the end.
    pub energy_error: f64,
    /// Why the run did not reach its end, if it did not.
    pub stopped: Option<String>,
    /// Large granules set moving when the run ended.
    pub front: usize,
    /// `(t, events per unit time)` (ours).
    pub event_rate: Vec<(f64, f64)>,
    /// Peak resident set of the child (bytes), if readable.
    pub peak_rss_bytes: Option<u64>,
    /// Where ours spent its last repetition's wall time.
    pub phases: Option<PhaseSeconds>,
    /// The interleaved rounds `wall_seconds` comes from, one run per round in order (see
    /// [`GOAL_ROUNDS`]); 0 where it holds one child's repetitions.
    #[serde(default)]
    pub rounds: usize,
}

/// Arguments of the hidden child command.
#[derive(Debug, Clone, PartialEq)]
pub struct ChildArgs {
    pub large: usize,
    /// Method key (`ours-dop853` or a peer's key).
    pub method: String,
    /// End time (peers; ours runs until the last contact opens).
    pub t_end: Option<f64>,
    /// Tolerance (rtol = atol).
    pub rtol: f64,
    pub repetitions: usize,
    /// Wall-time limit per run (s).
    pub budget_seconds: f64,
    /// The repetitions stop before they take longer than this together (s).
    pub repeat_seconds: f64,
}

/// The budget observer of our runs, counting events per unit time.
struct Watch {
    budget: Watchdog,
    bins: Vec<u64>,
    phases: Option<PhaseSeconds>,
}

/// Where ours spent the wall time of its run ([`crate::integrate::clusters::Phases`]), in s.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PhaseSeconds {
    pub sub_runs: f64,
    pub checks: f64,
    pub replay: f64,
    pub total: f64,
}

impl Observer for Watch {
    /// Only the events of each segment are read, and the budget.
    fn reads_interior(&mut self, _: &Segment<'_>) -> bool {
        false
    }

    fn observe(&mut self, segment: &Segment<'_>) -> Flow {
        for e in segment.events() {
            let b = e.t.max(0.0) as usize;
            if b >= self.bins.len() {
                self.bins.resize(b + 1, 0);
            }
            self.bins[b] += 1;
        }
        if self.budget.exceeded() {
            Flow::Stop
        } else {
            Flow::Continue
        }
    }

    /// Only the events of each segment are read.
    fn coupled_from(&self) -> usize {
        usize::MAX
    }

    fn clusters_phases(&mut self, p: &crate::integrate::clusters::Phases) {
        self.phases = Some(PhaseSeconds {
            sub_runs: p.sub_runs.as_secs_f64(),
            checks: p.checks.as_secs_f64(),
            replay: p.replay.as_secs_f64(),
            total: p.total.as_secs_f64(),
        });
    }
}

/// Events per unit time in at most `RATE_BINS` bins: `(bin centre, rate)`.
pub fn rate_curve(unit_bins: &[u64]) -> Vec<(f64, f64)> {
    if unit_bins.is_empty() {
        return Vec::new();
    }
    let width = unit_bins.len().div_ceil(RATE_BINS);
    unit_bins
        .chunks(width)
        .enumerate()
        .map(|(i, c)| {
            let t = (i * width) as f64 + 0.5 * c.len() as f64;
            (t, c.iter().sum::<u64>() as f64 / c.len() as f64)
        })
        .collect()
}

/// The child: runs one point and returns its JSON line.
///
/// # Errors
/// [`BenchError`] for an unknown method or a chain that cannot be built.
pub fn child(args: &ChildArgs) -> Result<String, BenchError> {
    let chain = Chain::decorated(args.large, SCALING_SMALL_RADIUS, 2.5)?;
    let system = System::of_chain(&chain)?;
    let state = State::impact(system.len(), 1.0);
    let wall = Duration::from_secs_f64(args.budget_seconds.max(0.0));
    let limit = || Watchdog::new(wall, MEMORY_BUDGET);
    let peer = Peer::from_key(&args.method);
    if peer.is_none() && args.method != OURS {
        return Err(BenchError::Child {
            large: args.large,
            method: args.method.clone(),
            reason: "unknown method".into(),
        });
    }
    let once = || -> Result<ScalePoint, BenchError> {
        // The run's end state, counters (the peers count steps and RHS evaluations only),
        // energy error, event bins (ours) and why it stopped early.
        let (end, c, energy_error, bins, stopped, phases) = match peer {
            Some(peer) => {
                let t_end = args.t_end.unwrap_or(1.0);
                let r = peers::run(peer, &system, &state, t_end, args.rtol, limit());
                let c = Counters {
                    steps: r.steps,
                    rhs_evals: r.rhs_evals,
                    ..Counters::default()
                };
                (r.state, c, r.energy_error, None, r.stopped, None)
            }
            None => {
                let settings = Settings {
                    clusters: true,
                    ..Settings::dop853(args.rtol, Until::LastContactOpened)
                };
                let mut watch = Watch {
                    budget: limit(),
                    bins: Vec::new(),
                    phases: None,
                };
                let run = integrate(&system, &state, &settings, &mut watch)?;
                let stopped = (watch.budget.stopped.map(|c| c.name().to_string()))
                    .or_else(|| run.stop.is_failure().then(|| run.stop.name().to_string()));
                let c = run.counters;
                (
                    run.state,
                    c,
                    run.energy_error,
                    Some(watch.bins),
                    stopped,
                    watch.phases,
                )
            }
        };
        let ours = bins.is_some();
        Ok(ScalePoint {
            method: args.method.clone(),
            rtol: args.rtol,
            large: args.large,
            grains: system.len(),
            wall_seconds: Vec::new(),
            t_reached: end.t,
            steps: c.steps,
            rhs_evals: c.rhs_evals,
            rejected_steps: ours.then_some(c.rejected_steps),
            events: ours.then_some(c.events),
            grain_stage_updates: ours.then_some(c.grain_stage_updates),
            energy_error,
            stopped,
            front: crate::hard_cases::large_moved(chain.kinds(), &end),
            event_rate: bins.map_or_else(Vec::new, |b| rate_curve(&b)),
            peak_rss_bytes: None,
            phases,
            rounds: 0,
        })
    };
    // A stopped run takes its whole limit, longer than the repetition time: it is not repeated.
    let (wall, point) = super::samples_within(args.repetitions, args.repeat_seconds, once);
    let mut point = point?;
    point.wall_seconds = wall;
    point.peak_rss_bytes = peak_resident_bytes();
    serde_json::to_string(&point).map_err(|source| {
        BenchError::Output(crate::output::OutputError::Json {
            what: "bench-scale-point",
            source,
        })
    })
}

/// The scaling measurement: rows for the table and the JSON, points for the figures.
#[derive(Debug, Clone, PartialEq)]
pub struct ScalingResult {
    /// One row per point.
    pub rows: Vec<Row>,
    /// The points as the children reported them.
    pub points: Vec<ScalePoint>,
    /// The limits per run (s): ours up to N = 10^3, the peers' there, every run beyond.
    pub budgets: (f64, f64, f64),
}

/// Runs `args` in a child process (this executable) and parses its line.
fn spawn(args: &ChildArgs) -> Result<ScalePoint, BenchError> {
    let fail = |reason: String| BenchError::Child {
        large: args.large,
        method: args.method.clone(),
        reason,
    };
    let exe = std::env::current_exe().map_err(|e| fail(format!("current executable: {e}")))?;
    let mut cmd = std::process::Command::new(exe);
    cmd.arg("bench-scale-point");
    let flags = [
        ("--large", args.large.to_string()),
        ("--method", args.method.clone()),
        ("--rtol", format!("{:e}", args.rtol)),
        ("--repetitions", args.repetitions.to_string()),
        ("--budget-seconds", args.budget_seconds.to_string()),
        ("--repeat-seconds", args.repeat_seconds.to_string()),
    ];
    let t_end = args.t_end.map(|t| ("--t-end", format!("{t:e}")));
    for (flag, value) in flags.into_iter().chain(t_end) {
        cmd.arg(flag).arg(value);
    }
    let out = cmd
        .stderr(std::process::Stdio::inherit())
        .output()
        .map_err(|e| fail(format!("cannot start: {e}")))?;
    if !out.status.success() {
        return Err(fail(format!("exit status {}", out.status)));
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let line = text.lines().last().unwrap_or("");
    serde_json::from_str(line).map_err(|e| fail(format!("unreadable output: {e}")))
}

/// The row of a point.
pub fn row_of(p: &ScalePoint, name: &str) -> Row {
    let t = Timing::of(&p.wall_seconds).unwrap_or(Timing::none(0));
    let scene = format!("scaling-N{}", p.large);
    let mut row = Row::rung(&scene, (&p.method, name), p.rtol, p.grains, t);
    row.energy_error = Some(p.energy_error);
    row.rhs_evals = Some(p.rhs_evals);
    row.steps = Some(p.steps);
    row.peak_rss_bytes = p.peak_rss_bytes;
    row.extra.grain_stage_updates = p.grain_stage_updates;
    row.extra.stopped = p.stopped.clone();
    row
}

/// Runs ours (already run once, as `ours`, with `ours_args`) and the peers of `runs` that a
/// long-chain goal names in `rounds` interleaved rounds: in each, one run of ours and then one
/// of each such peer. Their points gather the rounds' walls, in order, and say how many.
fn interleave(
    ours: &mut ScalePoint,
    ours_args: &ChildArgs,
    runs: &mut [(&str, &str, ChildArgs, Option<ScalePoint>)],
    rounds: usize,
) -> Result<(), BenchError> {
    let once = |a: &ChildArgs| ChildArgs {
        repetitions: 1,
        ..a.clone()
    };
    let named = |key: &str| LONG_CHAIN_GOALS.iter().any(|g| g.0 == key);
    ours.wall_seconds.truncate(1);
    for round in 0..rounds {
        if round > 0 {
            ours.wall_seconds
                .extend(spawn(&once(ours_args))?.wall_seconds);
        }
        for (_, _, a, done) in runs.iter_mut().filter(|r| named(r.0)) {
            let p = spawn(&once(a))?;
            match done {
                Some(q) => q.wall_seconds.extend(p.wall_seconds),
                None => *done = Some(ScalePoint { rounds, ..p }),
            }
        }
    }
    ours.rounds = rounds;
    Ok(())
}

/// Measures every point, each in its own process.
///
/// # Errors
/// [`BenchError::Child`] when a child fails.
pub fn measure(options: &BenchOptions) -> Result<ScalingResult, BenchError> {
    let lengths = pick(options.quick, &LENGTHS[..], &QUICK_LENGTHS[..]);
    let full = (
        OURS_BUDGET_SECONDS,
        PEER_BUDGET_SECONDS,
        LONG_BUDGET_SECONDS,
    );
    let quick = QUICK_BUDGET_SECONDS;
    let budgets = pick(options.quick, full, (quick, quick, quick));
    let mut rows = Vec::new();
    let mut points = Vec::new();
    for &large in lengths {
        let short = large <= SHORT_BUDGET_MAX_LARGE;
        let args = |method: &str, t_end: Option<f64>, budget: f64| ChildArgs {
            large,
            method: method.to_string(),
            t_end,
            rtol: SCALING_RTOL,
            repetitions: options.repetitions(),
            budget_seconds: if short { budget } else { budgets.2 },
            repeat_seconds: options.repeat_seconds(),
        };
        let mut ours = spawn(&args(OURS, None, budgets.0))?;
        let t_end = Some(ours.t_reached);
        // The peers in the table's order (the loose GSL rkf45 last), with their arguments.
        let loose = Peer::from_key(GSL_RKF45_KEY)
            .filter(|_| short)
            .map(|gsl| ChildArgs {
                rtol: LOOSE_GSL_RTOL,
                ..args(gsl.key(), t_end, budgets.1)
            });
        let mut runs: Vec<(&str, &str, ChildArgs, Option<ScalePoint>)> = Peer::ALL
            .iter()
            .map(|p| (p.key(), p.name(), args(p.key(), t_end, budgets.1), None))
            .chain(loose.map(|a| (LOOSE_GSL_KEY, LOOSE_GSL_NAME, a, None)))
            .collect();
        // A run of ours stopped by its limit measures no goal: it is not repeated.
        let rounds = if large == GOAL_LARGE && !options.quick && ours.stopped.is_none() {
            GOAL_ROUNDS
        } else {
            1
        };
        if rounds > 1 {
            interleave(&mut ours, &args(OURS, None, budgets.0), &mut runs, rounds)?;
        }
        let mut point = |p: ScalePoint, name: &str| {
            eprintln!(
                "  N = {large} {}: t = {:.1}, {:?} s {}",
                p.method,
                p.t_reached,
                p.wall_seconds,
                p.stopped.as_deref().unwrap_or("")
            );
            rows.push(row_of(&p, name));
            points.push(p);
        };
        point(ours, "ours (DOP853, clusters)");
        for (key, name, a, done) in runs {
            let p = match done {
                Some(p) => p,
                None => spawn(&a)?,
            };
            let method = key.to_string();
            point(ScalePoint { method, ..p }, name);
        }
    }
    Ok(ScalingResult {
        rows,
        points,
        budgets,
    })
}
