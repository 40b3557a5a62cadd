//! Work against precision, timed: the canonical scene (reference: `tests/data`), with
//! `decochain run canonical --rtol X` as a user runs it, and the hard case r = 0.05 (reference:
//! our own run at rtol 1e-13, checked against rtol 1e-12 and Richardson-extrapolated Verlet).

use super::duel::{self, Duel};
use super::peers::{self, Peer};
use super::{timed, BenchError, BenchOptions, Row, Timing};
use crate::budget::Watchdog;
use crate::chain::Chain;
use crate::integrate::{integrate, Run, Settings, State, System, Until};
use crate::scene::{Overrides, Scene as UserScene, SceneFile};
use crate::work_precision::{
    canonical_reference, canonical_system, ladder, max_abs_error, Variant, CANONICAL_T_END,
};
use std::time::Duration;

/// The error levels of the "at error <= E" tables.
pub const ERROR_LEVELS: [f64; 5] = [1e-6, 1e-8, 1e-10, 1e-11, 1e-12];

/// The hard case's small radius.
pub const HARD_SMALL_RADIUS: f64 = 0.05;
/// The tolerance of the hard case's reference run.
pub const HARD_REFERENCE_RTOL: f64 = 1e-13;
/// The tolerance it is checked against.
pub const HARD_CHECK_RTOL: f64 = 1e-12;
/// The Verlet steps of the Richardson check (dt and dt/2); `--quick`: [`QUICK_RICHARDSON_DT`].
pub const HARD_RICHARDSON_DT: f64 = 1e-4;
/// The same with `--quick`.
pub const QUICK_RICHARDSON_DT: f64 = 2e-4;

/// The wall-time budget of one peer run in the work-precision ladders.
pub const PEER_LADDER_BUDGET: Duration = Duration::from_secs(10);
/// The memory budget of every peer run.
pub const PEER_MEMORY_BUDGET: u64 = 4 << 30;

/// The limits of one peer run on the ladder ([`PEER_LADDER_BUDGET`], [`PEER_MEMORY_BUDGET`]).
pub fn peer_budget() -> Watchdog {
    Watchdog::new(PEER_LADDER_BUDGET, PEER_MEMORY_BUDGET)
}

/// The method key of `decochain run canonical` with its default observers.
pub const RUN_CANONICAL_KEY: &str = "ours-run-canonical";
/// Its legend name.
pub const RUN_CANONICAL_NAME: &str = "ours, `run canonical` with its default observers";
/// The method key of the same runs with one step for the whole chain (`--clusters false`).
pub const RUN_CANONICAL_ONE_STEP_KEY: &str = "ours-run-canonical-one-step";
/// Its legend name.
pub const RUN_CANONICAL_ONE_STEP_NAME: &str = "ours, `run canonical --clusters false`";

/// The method key of one of our variants.
pub fn variant_key(v: Variant) -> &'static str {
    match v {
        Variant::Dop853 => "ours-dop853",
        Variant::Dop853EventsOnly => "ours-dop853-events-only",
        Variant::Dop853NoEvents => "ours-dop853-no-events",
        Variant::Verlet => "verlet",
    }
}

/// How the hard case's reference was checked.
#[derive(Debug, Clone, PartialEq)]
pub struct ReferenceCheck {
    /// Max |v(rtol 1e-13) - v(rtol 1e-12)|.
    pub vs_check_rtol: f64,
    /// Max |v(rtol 1e-13) - v_R| with `v_R = (4 v(dt/2) - v(dt)) / 3` (Verlet).
    pub vs_richardson: f64,
    /// Max |v(rtol 1e-13) - v(Verlet dt/2)|, for comparison.
    pub vs_verlet_half: f64,
    /// The Verlet step dt.
    pub dt: f64,
}

/// The rows of one scene.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneResult {
    /// The scene key of the rows.
    pub scene: String,
    pub grains: usize,
    /// The hard case's reference check (None for the canonical scene).
    pub reference: Option<ReferenceCheck>,
    pub rows: Vec<Row>,
    /// The goals' compared rows timed again in interleaved pairs (canonical scene only).
    pub duels: Vec<Duel>,
}

/// One scene to measure (to [`CANONICAL_T_END`]): system, initial state, reference velocities.
struct Scene {
    key: &'static str,
    system: System,
    state: State,
    reference: Vec<f64>,
}

/// The canonical scene's ladder, timed.
///
/// # Errors
/// [`BenchError`] for invalid settings (not expected) or reference data.
pub fn canonical(options: &BenchOptions) -> Result<SceneResult, BenchError> {
    let (system, state) = canonical_system()?;
    let reference = canonical_reference()?;
    let scene = Scene {
        key: "canonical",
        system,
        state,
        reference,
    };
    let mut result = measure_scene(&scene, &bench_ladder(options.quick), options, None)?;
    // After the bare integrator's rows, before Verlet's: the tables read ours first.
    let verlet = variant_key(Variant::Verlet);
    let at = result.rows.iter().position(|r| r.method == verlet);
    let at = at.unwrap_or(result.rows.len());
    let run_canonical = run_canonical_rows(&scene, options)?;
    result.rows.splice(at..at, run_canonical);
    result.duels = duel::canonical(&scene.system, &scene.state, &result.rows, options)?;
    Ok(result)
}

/// `decochain run canonical --rtol X` over the default's rungs of the ladder, timed: as the
/// default runs it (with clusters), then with `--clusters false`.
fn run_canonical_rows(scene: &Scene, options: &BenchOptions) -> Result<Vec<Row>, BenchError> {
    let ladder = bench_ladder(options.quick);
    let rungs: Vec<f64> = ladder
        .into_iter()
        .filter(|&(v, _)| v == Variant::Dop853)
        .map(|(_, rtol)| rtol)
        .collect();
    let series = [
        (None, (RUN_CANONICAL_KEY, RUN_CANONICAL_NAME)),
        (
            Some(false),
            (RUN_CANONICAL_ONE_STEP_KEY, RUN_CANONICAL_ONE_STEP_NAME),
        ),
    ];
    let mut rows = Vec::new();
    for (clusters, method) in series {
        for &rtol in &rungs {
            let user = run_canonical(rtol, clusters)?;
            let (timing, outcome) = timed(options, || user.run());
            rows.push(ours_row(scene, method, rtol, &outcome?.run, timing));
        }
    }
    Ok(rows)
}

/// The scene of `decochain run canonical --rtol rtol` (with `--clusters false` where
/// `clusters` says so).
pub fn run_canonical(rtol: f64, clusters: Option<bool>) -> Result<UserScene, BenchError> {
    let mut flags = Overrides::default();
    flags.integrator.rtol = Some(rtol);
    flags.integrator.clusters = clusters;
    let scene = SceneFile::embedded("canonical")?
        .overridden_by(&flags)
        .resolve("canonical")?;
    Ok(scene)
}

/// The row of one of our runs of `method` (key, name) at ladder parameter `p`.
fn ours_row(scene: &Scene, method: (&str, &str), p: f64, run: &Run, timing: Timing) -> Row {
    let mut row = Row::rung(scene.key, method, p, scene.system.len(), timing);
    row = row.counted(&run.counters);
    row.error = Some(max_abs_error(&run.state.v, &scene.reference));
    row.energy_error = Some(run.energy_error);
    row.extra.stopped = run.stop.is_failure().then(|| run.stop.name().to_string());
    progress(scene.key, &row);
    row
}

/// The hard case r = 0.05 (decorated, N = 50, to t = 100): the reference, its check, the ladder.
///
/// # Errors
/// [`BenchError`] when a reference run fails.
pub fn hard_case(options: &BenchOptions) -> Result<SceneResult, BenchError> {
    let chain = Chain::decorated(50, HARD_SMALL_RADIUS, 2.5)?;
    let system = System::of_chain(&chain)?;
    let state = State::impact(system.len(), 1.0);
    let until = Until::Time(CANONICAL_T_END);
    let velocities = |settings: Settings, what: &str| -> Result<Vec<f64>, BenchError> {
        let run = integrate(&system, &state, &settings, &mut ())?;
        if run.stop.is_failure() {
            let (what, stop) = (what.to_string(), run.stop.name());
            return Err(BenchError::RunFailed { what, stop });
        }
        Ok(run.state.v)
    };
    let reference = Settings::dop853(HARD_REFERENCE_RTOL, until);
    let reference = velocities(reference, "hard-case reference")?;
    let check = velocities(Settings::dop853(HARD_CHECK_RTOL, until), "hard-case check")?;
    let dt = super::pick(options.quick, HARD_RICHARDSON_DT, QUICK_RICHARDSON_DT);
    let coarse = velocities(Settings::verlet(dt, until), "hard-case Verlet dt")?;
    let fine = velocities(Settings::verlet(dt / 2.0, until), "hard-case Verlet dt/2")?;
    let richardson: Vec<f64> = coarse
        .iter()
        .zip(&fine)
        .map(|(c, f)| (4.0 * f - c) / 3.0)
        .collect();
    let check = ReferenceCheck {
        vs_check_rtol: max_abs_error(&reference, &check),
        vs_richardson: max_abs_error(&reference, &richardson),
        vs_verlet_half: max_abs_error(&reference, &fine),
        dt,
    };
    let scene = Scene {
        key: "hard-r0.05",
        system,
        state,
        reference,
    };
    // Our default at the reference's own tolerance would measure the reference against itself.
    let mut rungs = bench_ladder(options.quick);
    rungs.retain(|&(v, p)| !(v == Variant::Dop853 && p <= HARD_REFERENCE_RTOL));
    measure_scene(&scene, &rungs, options, Some(check))
}

/// Verlet steps the bench adds to the report's ladder in full runs: down to where Verlet's
/// error stops falling (round-off, about dt = 1e-5 on the canonical scene).
pub const VERLET_EXTRA_DTS: [f64; 2] = [2.5e-5, 1e-5];

/// The report's ladder ([`ladder`]) and, in full runs, [`VERLET_EXTRA_DTS`].
pub fn bench_ladder(quick: bool) -> Vec<(Variant, f64)> {
    let mut rungs = ladder(quick);
    if !quick {
        rungs.extend(VERLET_EXTRA_DTS.iter().map(|&dt| (Variant::Verlet, dt)));
    }
    rungs
}

/// The peers' tolerances: those of our default's ladder rungs, and (full runs) one decade
/// tighter, [`PEER_EXTRA_RTOL`], to give them their best accuracy.
pub fn peer_tolerances(quick: bool) -> Vec<f64> {
    let ours = ladder(quick)
        .into_iter()
        .filter(|&(v, _)| v == Variant::Dop853);
    let extra = (!quick).then_some(PEER_EXTRA_RTOL);
    ours.map(|(_, p)| p).chain(extra).collect()
}

/// The peers' extra rung of full runs.
pub const PEER_EXTRA_RTOL: f64 = 1e-14;

/// The progress line of one measured ladder point.
fn progress(scene: &str, row: &Row) {
    eprintln!(
        "  {scene} {} {}: error {:.2e}, {:.4} s",
        row.method,
        row.setting,
        row.error.unwrap_or(f64::NAN),
        row.wall_seconds.unwrap_or(f64::NAN)
    );
}

fn measure_scene(
    scene: &Scene,
    rungs: &[(Variant, f64)],
    options: &BenchOptions,
    reference: Option<ReferenceCheck>,
) -> Result<SceneResult, BenchError> {
    let (system, state, grains) = (&scene.system, &scene.state, scene.system.len());
    let mut rows = Vec::new();
    for &(variant, p) in rungs {
        let settings = variant.settings(p);
        let (timing, run) = timed(options, || integrate(system, state, &settings, &mut ()));
        let method = (variant_key(variant), variant.name());
        rows.push(ours_row(scene, method, p, &run?, timing));
    }
    for peer in Peer::ALL {
        for tol in peer_tolerances(options.quick) {
            let (timing, run) = timed(options, || {
                peers::run(peer, system, state, CANONICAL_T_END, tol, peer_budget())
            });
            let mut row = Row::rung(scene.key, (peer.key(), peer.name()), tol, grains, timing);
            row.energy_error = Some(run.energy_error);
            row.rhs_evals = (run.rhs_evals > 0).then_some(run.rhs_evals);
            row.steps = (run.steps > 0).then_some(run.steps);
            // An error is only an error at the scene's end time.
            let at_end = run.stopped.is_none();
            row.error = at_end.then(|| max_abs_error(&run.state.v, &scene.reference));
            row.extra.stopped = run.stopped;
            progress(scene.key, &row);
            rows.push(row);
        }
    }
    Ok(SceneResult {
        scene: scene.key.to_string(),
        grains,
        reference,
        rows,
        duels: Vec::new(),
    })
}

/// The methods of `rows`, in order of first appearance: `(key, legend name)`.
pub fn methods(rows: &[Row]) -> Vec<(String, String)> {
    let mut out: Vec<(String, String)> = Vec::new();
    for r in rows {
        if !out.iter().any(|(k, _)| *k == r.method) {
            out.push((r.method.clone(), r.extra.method_name.clone()));
        }
    }
    out
}

/// The cheapest row (least median wall time) of `method` with error <= `level`, if any.
pub fn cheapest_at<'a>(rows: &'a [Row], method: &str, level: f64) -> Option<&'a Row> {
    rows.iter()
        .filter(|r| r.method == method)
        .filter(|r| r.error.is_some_and(|e| e <= level))
        .filter(|r| r.wall_seconds.is_some())
        .min_by(|a, b| {
            a.wall_seconds
                .unwrap_or(f64::INFINITY)
                .total_cmp(&b.wall_seconds.unwrap_or(f64::INFINITY))
        })
}

/// One cell of the "at error <= E" table: the cheapest row and the ratio of its time to ours.
#[derive(Debug, Clone, PartialEq)]
pub struct AtError<'a> {
    pub method: String,
    pub level: f64,
    pub row: Option<&'a Row>,
    /// Its median time over our default's at the same level (None if either never gets there).
    pub ratio: Option<f64>,
}

/// The "at error <= E" table: for each level and method, the cheapest point and the ratio of
/// its time to that of `ours` (the method key of our default).
pub fn at_error_table<'a>(rows: &'a [Row], ours: &str, levels: &[f64]) -> Vec<AtError<'a>> {
    let mut out = Vec::new();
    for &level in levels {
        let base = cheapest_at(rows, ours, level).and_then(|r| r.wall_seconds);
        for (method, _) in methods(rows) {
            let row = cheapest_at(rows, &method, level);
            let ratio = match (row.and_then(|r| r.wall_seconds), base) {
                (Some(t), Some(b)) if b > 0.0 => Some(t / b),
                _ => None,
            };
            out.push(AtError {
                method,
                level,
                row,
                ratio,
            });
        }
    }
    out
}
