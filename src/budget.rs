//! Budgets of a run, and lower bounds of its work decided from the scene alone, so that a run
//! that cannot finish within its budgets is refused before it starts.
//!
//! Three budgets bound a run: step attempts (`max_steps`), memory (`max_memory`) and wall time
//! (`max_seconds`). The first two are checked before the run against lower bounds of what the
//! run needs ([`WorkBounds`]); the wall time is checked during the run, through the
//! integrator's [`Halt`](crate::integrate::Halt), and a run that reaches it stops with
//! `wall_budget`. Only bounds that hold are used, each documented where it is computed; a
//! scene is refused only when a lower bound exceeds its budget, so every scene the integrator
//! can finish within its budgets runs. The test `tests/budgets.rs` runs every embedded scene
//! and checks that none is refused and each bound is at most the run's actual count.
//!
//! The tolerance floor [`TOLERANCE_FLOOR`] is the smallest rtol and atol accepted: below it
//! the integrator stops improving (measured on the canonical scene against its independent
//! reference solution, see the constant).

use crate::bca;
use crate::chain::Kind;
use crate::effective;
use crate::integrate::{Method, Settings, Until};
use crate::scene::{ChainKind, MethodName, Scene, UntilName};
use thiserror::Error;

/// The smallest `rtol` and `atol` accepted. Measured on the canonical scene (decorated, N = 50,
/// r = 0.3, to t = 100) against its reference velocities (`tests/data`, exact to about 1e-14):
/// the largest velocity error is 1.2e-12 at rtol 1e-12, 5.3e-13 at 1e-13, 5.1e-13 at 1e-14,
/// 1.3e-12 at 1e-15 and 1.5e-12 at 1e-16, while the steps grow (8366, 11751, 16734, 23916,
/// 40922). The error stops improving at 1e-13; 1e-14 is kept because the bench's ladder of
/// tolerances ends there. On a two-body collision (radii 1 and 0.5, n = 5/2, to the release),
/// whose final velocities are known exactly, the error is 3.1e-15 at rtol 1e-12, 2.7e-15 at
/// 1e-13, 6.7e-16 at 1e-14, then 6.7e-15 at 1e-15 and 4.2e-15 at 1e-16: again no gain below
/// 1e-14.
pub const TOLERANCE_FLOOR: f64 = 1e-14;

/// Default memory budget, in GiB: a third of the 24 GiB of the machines this harness runs on,
/// so that a refused run tells the user before the kernel kills it.
pub const DEFAULT_MAX_MEMORY_GIB: f64 = 8.0;

const GIB: f64 = (1u64 << 30) as f64;

/// Bytes per grain that every run allocates before it integrates: the chain (radius, kind and
/// mass: 17), the integrated system (mass and inverse mass: 16), the scene's copy of the
/// integrated kinds, radii and masses (17) and the initial state (x and v: 16). Arrays with
/// one entry per contact are left out (there is one contact fewer than grains).
pub const SCENE_BYTES_PER_GRAIN: u64 = 17 + 16 + 17 + 16;

/// Bytes per grain the DOP853 stepper allocates when it starts (`integrate::stepper`): its
/// copy of the initial state (16), reference positions and times and velocities (24), the
/// integrated list (8), slot (4), membership (1) and generation (8) of every grain, and the
/// stage vectors on two components per grain: three states (48), sixteen stages (256) and
/// seven dense-output rows (112). Its heap of gap closings and its per-contact states are
/// left out.
pub const DOP853_BYTES_PER_GRAIN: u64 = 16 + 24 + 8 + 4 + 1 + 8 + 48 + 256 + 112;

/// Bytes per grain the cluster driver allocates when it starts (`integrate::clusters`): its
/// copy of the initial state (16), seven arrays of one `f64` per grain (56), slots (4),
/// membership (1), and the sub-chain's masses and inverse masses (16) and start state (16)
/// that it hands each cluster's stepper, first sized for the whole chain. The steppers'
/// buffers grow with the largest cluster and are left out.
pub const CLUSTERS_BYTES_PER_GRAIN: u64 = 16 + 56 + 4 + 1 + 16 + 16;

/// Bytes per grain velocity Verlet allocates when it starts (`integrate::verlet`): positions,
/// velocities and accelerations at both ends of a step (48), slots (4), the zero free-flight
/// reference (8) and the grain list (8).
pub const VERLET_BYTES_PER_GRAIN: u64 = 48 + 4 + 8 + 8;

/// Upper bound of the step size times the angular frequency that an accepted DOP853 step can
/// take on an oscillation: the stability interval on the imaginary axis of an explicit
/// Runge-Kutta method with `s` stages is at most `s - 1` (Vichnevetsky 1983; Kinnmark and
/// Gray, Math. Comput. Simul. 26 (1984) 87), and DOP853 has 12 stages per step. A step beyond
/// it amplifies a linear oscillation instead of following it, an error far above any tolerance
/// the floor allows. (For the contact's nonlinear oscillation this is an argument, not a
/// proof: `tests/budgets.rs` checks the bound against the measured counts.)
pub const DOP853_MAX_PHASE_PER_STEP: f64 = 11.0;

/// The part of the first large pair's BCA residence time (`compress-time`) during which the
/// first small granule is counted as oscillating: a half, for the difference between the
/// three-grain chain of the formula and the longer chain the pair sits in.
pub const OSCILLATION_TIME_SHARE: f64 = 0.5;

/// A budget exceeded by a bound, or a budget out of range. Each message is one line with the
/// numbers and what to change.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum BudgetError {
    #[error("{field}: {value:e}, allowed: {TOLERANCE_FLOOR:e} <= {field} < 1 (below {TOLERANCE_FLOOR:e} the integrator no longer improves: README, 'When a run cannot finish')")]
    ToleranceFloor { field: &'static str, value: f64 },
    #[error("max-memory: {value}, allowed: finite and > 0 (GiB)")]
    MaxMemory { value: f64 },
    #[error("max-seconds: {value}, allowed: finite and > 0 (s)")]
    MaxSeconds { value: f64 },
    #[error("max-memory: the run needs at least {needed_gib:.3} GiB ({grains} grains x {per_grain} bytes) but the budget is {budget_gib} GiB, allowed: a larger --max-memory or fewer grains (--large)")]
    Memory {
        grains: u64,
        per_grain: u64,
        needed_gib: f64,
        budget_gib: f64,
    },
    #[error("max-steps: the run needs at least {needed} steps ({why}) but the budget is {budget}, allowed: a larger --max-steps, {change}")]
    Steps {
        needed: u64,
        why: String,
        budget: u64,
        change: &'static str,
    },
}

/// The budgets of a scene besides `max_steps` (which is in [`Settings`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Budgets {
    /// Memory budget (GiB).
    pub max_memory_gib: f64,
    /// Wall-time budget (s), if any.
    pub max_seconds: Option<f64>,
}

impl Budgets {
    /// Checks the ranges.
    ///
    /// # Errors
    /// [`BudgetError::MaxMemory`] or [`BudgetError::MaxSeconds`].
    pub fn new(
        max_memory_gib: Option<f64>,
        max_seconds: Option<f64>,
    ) -> Result<Budgets, BudgetError> {
        let memory = max_memory_gib.unwrap_or(DEFAULT_MAX_MEMORY_GIB);
        if !(memory.is_finite() && memory > 0.0) {
            return Err(BudgetError::MaxMemory { value: memory });
        }
        if let Some(s) = max_seconds {
            if !(s.is_finite() && s > 0.0) {
                return Err(BudgetError::MaxSeconds { value: s });
            }
        }
        Ok(Budgets {
            max_memory_gib: memory,
            max_seconds,
        })
    }
}

/// Refuses `rtol` and `atol` below [`TOLERANCE_FLOOR`] (only where they are given or used:
/// DOP853).
///
/// # Errors
/// [`BudgetError::ToleranceFloor`] naming the field.
pub fn check_tolerances(settings: &Settings) -> Result<(), BudgetError> {
    let Method::Dop853 { rtol, atol } = settings.method else {
        return Ok(());
    };
    for (field, value) in [("rtol", rtol), ("atol", atol)] {
        if value > 0.0 && value < TOLERANCE_FLOOR {
            return Err(BudgetError::ToleranceFloor { field, value });
        }
    }
    Ok(())
}

/// The grains a chain of `kind` with `large` large granules (or `radii` for custom) has, as
/// the builders make them, without building it; `effective` counts the effective chain's.
pub fn grains_of(kind: ChainKind, large: usize, custom_radii: usize, effective: bool) -> u64 {
    let large = large as u64;
    match kind {
        ChainKind::Monodisperse => large,
        ChainKind::ThreeGrain if effective => 2,
        ChainKind::ThreeGrain => 3,
        ChainKind::Decorated | ChainKind::Tapered if effective => large,
        ChainKind::Decorated | ChainKind::Tapered => large.saturating_mul(2).saturating_sub(1),
        ChainKind::Custom => custom_radii as u64,
    }
}

/// Bytes per grain a run of `method` allocates, at least (the scene's and the integrator's
/// per-grain arrays above). The method's name is enough: the bound does not depend on its
/// tolerances or step, and is checked before they are.
pub fn bytes_per_grain(method: MethodName, clusters: bool) -> u64 {
    SCENE_BYTES_PER_GRAIN
        + match (method, clusters) {
            (MethodName::Verlet, _) => VERLET_BYTES_PER_GRAIN,
            (MethodName::Dop853, true) => CLUSTERS_BYTES_PER_GRAIN,
            (MethodName::Dop853, false) => DOP853_BYTES_PER_GRAIN,
        }
}

/// Refuses a run whose memory lower bound, `grains` x [`bytes_per_grain`], exceeds the budget.
/// Called before the chain is built, so that a refused chain is never allocated.
///
/// # Errors
/// [`BudgetError::Memory`] with the numbers.
pub fn check_memory(
    grains: u64,
    method: MethodName,
    clusters: bool,
    budgets: &Budgets,
) -> Result<(), BudgetError> {
    let per_grain = bytes_per_grain(method, clusters);
    let needed = grains as f64 * per_grain as f64;
    if needed > budgets.max_memory_gib * GIB {
        return Err(BudgetError::Memory {
            grains,
            per_grain,
            needed_gib: needed / GIB,
            budget_gib: budgets.max_memory_gib,
        });
    }
    Ok(())
}

/// Lower bounds of a scene's work, each with the reason it holds.
#[derive(Debug, Clone, PartialEq)]
pub struct WorkBounds {
    /// Accepted steps the run needs at least (so also step attempts).
    pub steps: u64,
    /// What the step bound counts, for messages.
    pub why: String,
    /// Bytes the run allocates at least.
    pub bytes: u64,
}

/// The lower bounds of `scene`'s work.
///
/// - Verlet to `t_end`: `floor(t_end / dt)` steps, since every step but the last advances by
///   exactly `dt` (to other stops: none).
/// - DOP853: the sum of two counts, each a lower bound of accepted steps.
///   1. When the run can only end after the pulse has passed the whole chain (until
///      `last_contact_opened` or `disintegrated`: with the initial momentum positive and the
///      last grain at rest, velocities non-decreasing along the chain need the last grain to
///      move), each of the chain's contacts closes and opens, and each opening is a contact
///      event at which an accepted step ends: at least half the contacts (halved for openings
///      that coincide).
///      (The two-body closed form bounds one contact's own steps by its duration times the
///      linearised frequency at the deepest overlap, over 11: exactly pi / 11 for n = 2, where
///      a contact is half a harmonic period, and of that order for other n. That is less than
///      the one step its opening ends, so it adds nothing here.)
///   2. When granule 2 is small between equal large granules 1 and 3 (decorated and
///      three-grain chains), granule 1's impact at speed 1 makes it oscillate with the
///      frequency of `freq-1` ([`bca::frequency_three_grain`]) while the pair (1, 3) is in
///      contact, which lasts the pair's residence time `TK` ([`bca::residence_time_simple`],
///      the two-body closed form `compress-time` at the impact speed, the largest approach
///      speed of that pair), counted for [`OSCILLATION_TIME_SHARE`] of it (and at most to
///      `t_end`). No accepted step advances the phase of an oscillation by more than
///      [`DOP853_MAX_PHASE_PER_STEP`]: at least `time x 2 pi f / 11` steps.
/// - Memory: grains x [`bytes_per_grain`].
pub fn work_bounds(scene: &Scene) -> WorkBounds {
    let settings = &scene.settings;
    let grains = scene.kinds().len() as u64;
    let method = MethodName::of(settings.method);
    let bytes = grains.saturating_mul(bytes_per_grain(method, settings.clusters));
    let (steps, why) = match (settings.method, settings.until) {
        (Method::Verlet { dt }, Until::Time(t_end)) => {
            let steps = (t_end / dt).floor();
            (
                to_count(steps),
                format!("t_end / dt = {t_end} / {dt} fixed steps"),
            )
        }
        (Method::Verlet { .. }, _) => (0, "no bound before the stop".to_string()),
        (Method::Dop853 { .. }, _) => dop853_steps(scene),
    };
    WorkBounds { steps, why, bytes }
}

fn to_count(x: f64) -> u64 {
    if x.is_finite() && x > 0.0 {
        // Saturates at u64::MAX, which exceeds every budget.
        x as u64
    } else {
        0
    }
}

fn dop853_steps(scene: &Scene) -> (u64, String) {
    let contacts = scene.kinds().len().saturating_sub(1) as u64;
    let whole_chain = matches!(
        scene.observation.until,
        UntilName::LastContactOpened | UntilName::Disintegrated
    );
    let releases = if whole_chain { contacts / 2 } else { 0 };
    let oscillation = first_small_oscillation(scene).unwrap_or(0.0);
    let oscillation = to_count(oscillation.floor());
    let mut parts = Vec::new();
    if releases > 0 {
        parts.push(format!(
            "{releases} for the contact openings the pulse must pass"
        ));
    }
    if oscillation > 0 {
        parts.push(format!(
            "{oscillation} for granule 2's oscillation at the freq-1 frequency over half its \
             pair's residence time, at most 11 radians per step"
        ));
    }
    let why = if parts.is_empty() {
        "no bound before the stop".to_string()
    } else {
        parts.join(", ")
    };
    (releases.saturating_add(oscillation), why)
}

/// Steps of granule 2's oscillation (part 2 of [`work_bounds`]'s DOP853 bound), when the chain
/// starts large, small, large with equal large granules.
fn first_small_oscillation(scene: &Scene) -> Option<f64> {
    let kinds = scene.kinds();
    let system = scene.system();
    let (masses, stiffnesses, n) = (system.masses(), system.stiffnesses(), system.exponent());
    let lsl = kinds.len() >= 3 && kinds[..3] == [Kind::Large, Kind::Small, Kind::Large];
    if !lsl || masses[0] != masses[2] || stiffnesses[0] != stiffnesses[1] || masses[0] != 1.0 {
        return None;
    }
    let small = masses[1];
    let mu = effective::three_grain_mass(small).ok()?;
    let frequency = bca::frequency_three_grain(small, mu, stiffnesses[0], n).ok()?;
    let contact = bca::residence_time_simple(mu, stiffnesses[0], n, 1.0).ok()?;
    let mut time = OSCILLATION_TIME_SHARE * contact;
    if let Until::Time(t_end) = scene.settings.until {
        time = time.min(t_end);
    }
    let steps = time * 2.0 * std::f64::consts::PI * frequency / DOP853_MAX_PHASE_PER_STEP;
    steps.is_finite().then_some(steps)
}

/// Refuses a scene whose step lower bound exceeds its step budget.
///
/// # Errors
/// [`BudgetError::Steps`] with the numbers and what to change.
pub fn check_steps(scene: &Scene) -> Result<(), BudgetError> {
    let bounds = work_bounds(scene);
    let budget = scene.settings.max_steps;
    if bounds.steps > budget {
        // Neither DOP853 bound depends on the tolerance: what moves them is the chain's length
        // and the small granules' size (and t_end, which caps the oscillation's time).
        let change = match scene.settings.method {
            Method::Verlet { .. } => "a shorter --t-end or a larger --dt",
            Method::Dop853 { .. } => {
                "fewer grains (--large), a larger --small-radius or a shorter --t-end"
            }
        };
        return Err(BudgetError::Steps {
            needed: bounds.steps,
            why: bounds.why,
            budget,
            change,
        });
    }
    Ok(())
}

/// A wall-time and memory limit that a run's observer checks once per accepted step: the
/// bench's peers and timed runs stop on it, and so do the runs of the hard cases' no-missed-event
/// check under a time limit. Apart from [`Budgets`], which a scene states and the integrator
/// enforces, this one belongs to whoever drives the run.
#[derive(Debug, Clone)]
pub struct Watchdog {
    start: std::time::Instant,
    wall: Option<std::time::Duration>,
    rss: Option<u64>,
    /// When the resident set was last read.
    rss_read: std::time::Instant,
    /// Why the watchdog stopped the run, once it did.
    pub stopped: Option<StopCause>,
}

/// How often a [`Watchdog`] reads the resident set, at most: a run cannot grow by much in
/// that time, and a run of millions of steps no longer spends a third of its time reading
/// `/proc` (measured on the bench's clusters run of N = 1000: 4.1 s of system time in 14.8 s
/// when it was read every 16th step).
const RSS_READ_EVERY: std::time::Duration = std::time::Duration::from_millis(10);

/// What stopped a run before its end.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopCause {
    /// The wall-time limit.
    Wall,
    /// The memory limit (resident set).
    Memory,
}

impl StopCause {
    /// For tables.
    pub fn name(self) -> &'static str {
        match self {
            StopCause::Wall => "stopped (wall-time budget)",
            StopCause::Memory => "stopped (memory budget)",
        }
    }
}

impl Watchdog {
    /// No limit.
    pub fn unlimited() -> Watchdog {
        let now = std::time::Instant::now();
        Watchdog {
            start: now,
            wall: None,
            rss: None,
            rss_read: now,
            stopped: None,
        }
    }
    /// At most `wall` of wall time and `rss` bytes resident, from now.
    pub fn new(wall: std::time::Duration, rss: u64) -> Watchdog {
        Watchdog {
            wall: Some(wall),
            rss: Some(rss),
            ..Watchdog::unlimited()
        }
    }
    /// True once a limit is passed (and from then on).
    pub fn exceeded(&mut self) -> bool {
        if self.stopped.is_some() {
            return true;
        }
        let now = std::time::Instant::now();
        if self.wall.is_some_and(|w| now - self.start > w) {
            self.stopped = Some(StopCause::Wall);
        }
        // Reading /proc takes a few system calls, about 20 microseconds, as long as a hundred
        // steps of a small cluster: at most once per `RSS_READ_EVERY`.
        if let (Some(limit), true) = (self.rss, now - self.rss_read >= RSS_READ_EVERY) {
            self.rss_read = now;
            if resident_bytes().is_some_and(|r| r > limit) {
                self.stopped = Some(StopCause::Memory);
            }
        }
        self.stopped.is_some()
    }
}

/// The current resident set size (`VmRSS` of `/proc/self/status`), if readable.
pub fn resident_bytes() -> Option<u64> {
    proc_status_kib("VmRSS:").map(|k| k * 1024)
}

/// The peak resident set size (`VmHWM` of `/proc/self/status`), if readable.
pub fn peak_resident_bytes() -> Option<u64> {
    proc_status_kib("VmHWM:").map(|k| k * 1024)
}

fn proc_status_kib(key: &str) -> Option<u64> {
    let text = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = text.lines().find(|l| l.starts_with(key))?;
    line[key.len()..].split_whitespace().next()?.parse().ok()
}
