//! The hard cases of the exact integrator, each a scene in `verification/scenes/hard/`, run at
//! rtol = atol = [`HARD_RTOL`]: completion, no missed contact event ([`no_missed_event`]),
//! conservation. `tests/hard_cases.rs` asserts on what [`measure_case`] returns;
//! `decochain bench` times the same runs and tables them.

pub mod no_missed_event;

pub use no_missed_event::{check_events, run_watched, CappedRun, EventCheck, Watch};

use crate::budget::Watchdog;
use crate::chain::Kind;
use crate::integrate::{Counters, Method, Run, Settings, State, Until};
use crate::scene::Scene;
use serde::Serialize;
use std::time::Duration;

/// The tolerance of every hard case (rtol = atol).
pub const HARD_RTOL: f64 = 1e-12;
/// The hard-case scenes, in table order.
pub const HARD_SCENES: [&str; 7] = [
    "hard/r0.02",
    "hard/r0.7",
    "hard/n2.05",
    "hard/n4.0",
    "hard/tapered-below-r",
    "hard/three-grain-long",
    LONG_CHAIN,
];
/// The long chain (N = 10^5), which the bench runs under a wall-time limit.
pub const LONG_CHAIN: &str = "hard/N1e5";

/// Errors of a hard case: the harness failed, not the integrator (a failed run is an `Ok` with
/// its stop reason).
#[derive(Debug, thiserror::Error)]
pub enum HardCaseError {
    /// The scene could not be loaded.
    #[error(transparent)]
    Scene(#[from] crate::scene::SceneError),
    /// The integrator rejected its input.
    #[error(transparent)]
    Integrate(#[from] crate::integrate::IntegrateError),
    /// A contact outside the closed form's domain.
    #[error(transparent)]
    Bca(#[from] crate::bca::BcaError),
}

/// One hard case as run and checked.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HardCase {
    /// The scene name (`hard/r0.02`, ...).
    pub scene: String,
    /// Its description.
    pub description: Option<String>,
    /// Grains.
    pub grains: usize,
    /// rtol of the run.
    pub rtol: f64,
    /// atol of the run.
    pub atol: f64,
    /// The stop reason.
    pub stop: String,
    /// The limit that stopped the run, if one did.
    pub stopped: Option<String>,
    /// The wall-time limit per run (s), if there was one.
    pub budget_seconds: Option<f64>,
    /// The time reached.
    pub t_reached: f64,
    /// Large granules set moving by then.
    pub front: usize,
    /// Large granules of the chain.
    pub large: usize,
    /// Work counters.
    pub counters: Counters,
    /// Relative energy error at the end.
    pub energy_error: f64,
    /// Momentum error at the end.
    pub momentum_error: f64,
    /// The no-missed-event check.
    pub events: EventCheck,
}

impl HardCase {
    /// True when the run reached its end: no limit stopped it and it did not fail.
    pub fn completed(&self) -> bool {
        self.stopped.is_none()
            && !["step_underflow", "step_budget", "event_stall"].contains(&self.stop.as_str())
    }
}

/// Large granules among grains `0..=last moved` of `state` (the last grain that left rest).
pub fn large_moved(kinds: &[Kind], state: &State) -> usize {
    let last = (0..state.x.len())
        .rev()
        .find(|&i| state.x[i] != 0.0 || state.v[i] != 0.0);
    last.map_or(0, |last| {
        kinds[..=last].iter().filter(|k| **k == Kind::Large).count()
    })
}

/// Hard case `name` and its settings: rtol = atol = [`HARD_RTOL`], to `until` if given, else to
/// the scene's end.
///
/// # Errors
/// [`HardCaseError::Scene`] for an unknown scene.
pub fn prepare(name: &str, until: Option<Until>) -> Result<(Scene, Settings), HardCaseError> {
    let scene = Scene::named(name)?;
    let mut settings = scene.settings.clone();
    settings.method = Method::dop853(HARD_RTOL);
    if let Some(u) = until {
        settings.until = u;
    }
    Ok((scene, settings))
}

/// The watchdog of one run under `limit` (none: unlimited).
pub fn watchdog(limit: Option<Duration>) -> Watchdog {
    limit.map_or_else(Watchdog::unlimited, |b| {
        Watchdog::new(b, no_missed_event::MEMORY_LIMIT)
    })
}

/// The hard case of `run` (watched by `watch`, made from [`prepare`]'s `scene` and `settings`
/// under `limit`), with its no-missed-event check.
///
/// # Errors
/// [`HardCaseError`] for a contact outside the closed form's domain or invalid settings.
pub fn assess(
    name: &str,
    scene: &Scene,
    settings: &Settings,
    (run, watch): (&Run, &Watch),
    limit: Option<Duration>,
) -> Result<HardCase, HardCaseError> {
    let events = check_events(scene, settings, run, watch, limit)?;
    let kinds = scene.kinds();
    Ok(HardCase {
        scene: name.to_string(),
        description: scene.description.clone(),
        grains: scene.system().len(),
        rtol: settings.method.rtol().unwrap_or(f64::NAN),
        atol: settings.method.atol().unwrap_or(f64::NAN),
        stop: run.stop.name().to_string(),
        stopped: watch.stopped().map(|c| c.name().to_string()),
        budget_seconds: limit.map(|b| b.as_secs_f64()),
        t_reached: run.state.t,
        front: large_moved(kinds, &run.state),
        large: kinds.iter().filter(|k| **k == Kind::Large).count(),
        counters: run.counters,
        energy_error: run.energy_error,
        momentum_error: run.momentum_error,
        events,
    })
}

/// Runs hard case `name` once ([`prepare`], under `limit` per run if given) and checks it for
/// missed events.
///
/// # Errors
/// [`HardCaseError`] for an unknown scene, invalid settings or a contact outside the closed
/// form's domain. A failed run is not an error: its stop reason is in the result.
pub fn measure_case(
    name: &str,
    until: Option<Until>,
    limit: Option<Duration>,
) -> Result<HardCase, HardCaseError> {
    let (scene, settings) = prepare(name, until)?;
    let (run, watch) = run_watched(&scene, &settings, watchdog(limit))?;
    assess(name, &scene, &settings, (&run, &watch), limit)
}
