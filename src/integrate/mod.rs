//! The exact integrator of a chain of granules with one-sided power-law contacts.
//!
//! It integrates, for `i = 0..N-1` (grains in chain order),
//!
//! $$ m_i \ddot x_i = c_{i-1} (x_{i-1}-x_i)^{n-1} \theta(x_{i-1}-x_i)
//!                   - c_i (x_i-x_{i+1})^{n-1} \theta(x_i-x_{i+1}) $$
//!
//! which is the paper's `eq:motion_rescaled` (and, with other coefficients, `hertz-1`/`EOM-1`
//! in physical units, the three-grain system `eqa`-`eqc`, the five-grain system `lg-1`, and the
//! effective chains `eq-4`/`eq-5`/`eom-11`). The integrator sees only masses `m_i`, contact
//! stiffnesses `c_i` and the exponent `n` ([`System`]); it knows nothing of the paper.
//!
//! Two methods sit behind one interface ([`integrate`]):
//! - [`Method::Dop853`]: the explicit Runge-Kutta pair of Dormand and Prince, order 8 with a
//!   7th-order dense output (Hairer, Nørsett, Wanner, *Solving Ordinary Differential Equations
//!   I*, 2nd ed., Sec. II.5 and II.6), with the plain 5th-order error estimate in the max norm,
//!   contact events located on the dense output and steps ending there, a change of independent
//!   variable at contact onset and release that restores the method's order (see
//!   [`stepper`]), and an exact active window;
//! - [`Method::Verlet`]: velocity Verlet with a fixed step, the DEM baseline.
//!
//! Tolerance convention: `rtol = atol = X` unless `atol` is given; the error norm is
//! `max_i |err_i| / (atol + rtol max(|y_i|, |y_i,new|))` over positions and velocities of the
//! integrated grains.

pub mod clusters;
mod dense;
mod dop853;
mod halt;
pub mod stepper;
mod system;
mod verlet;

pub(crate) use dense::Screen;
pub use dense::{ContactEvent, EventKind, Segment};
/// For the observers' unit tests, which build segments from analytic motions.
#[cfg(test)]
pub(crate) use dense::{Cover, FreeFlight, Interpolant, NO_SLOT};
pub use halt::{Halt, CLOCK_EVERY};
/// For `decochain bench` and the criterion benches only: the stepper's right-hand side and stage
/// combination at a state, timed against the cost of the contact forces.
#[doc(hidden)]
#[doc(hidden)]
pub use stepper::RhsProbe;
pub use system::{System, SystemError};

use serde::Serialize;
use thiserror::Error;

/// A state of the whole chain at time `t`.
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    /// Time.
    pub t: f64,
    /// Displacements `x_i` from the initial (touching) positions.
    pub x: Vec<f64>,
    /// Velocities.
    pub v: Vec<f64>,
}

impl State {
    /// The paper's initial condition: all grains touching at rest (`x = 0`), the first with
    /// velocity `v0` (1 in rescaled units).
    pub fn impact(grains: usize, v0: f64) -> State {
        let mut v = vec![0.0; grains];
        if let Some(first) = v.first_mut() {
            *first = v0;
        }
        State {
            t: 0.0,
            x: vec![0.0; grains],
            v,
        }
    }
}

/// The integration method, with the parameters it takes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Method {
    /// Adaptive Dormand-Prince 8(5,3) with dense output.
    Dop853 {
        /// Relative tolerance, in (0, 1).
        rtol: f64,
        /// Absolute tolerance, in (0, 1); [`Method::dop853`] and a scene that gives none set it
        /// to `rtol` (the module's tolerance convention).
        atol: f64,
    },
    /// Velocity Verlet with a fixed step.
    Verlet {
        /// The fixed step, finite and > 0.
        dt: f64,
    },
}

impl Method {
    /// DOP853 with `rtol = atol = tol`.
    pub fn dop853(tol: f64) -> Method {
        Method::Dop853 {
            rtol: tol,
            atol: tol,
        }
    }

    /// The name used on the command line and in JSON.
    pub fn name(self) -> &'static str {
        match self {
            Method::Dop853 { .. } => "dop853",
            Method::Verlet { .. } => "verlet",
        }
    }

    /// The relative tolerance of DOP853 (none for Verlet).
    pub fn rtol(self) -> Option<f64> {
        match self {
            Method::Dop853 { rtol, .. } => Some(rtol),
            Method::Verlet { .. } => None,
        }
    }

    /// The absolute tolerance of DOP853 (none for Verlet).
    pub fn atol(self) -> Option<f64> {
        match self {
            Method::Dop853 { atol, .. } => Some(atol),
            Method::Verlet { .. } => None,
        }
    }

    /// The fixed step of Verlet (none for DOP853).
    pub fn dt(self) -> Option<f64> {
        match self {
            Method::Verlet { dt } => Some(dt),
            Method::Dop853 { .. } => None,
        }
    }

    /// Checks the parameters' ranges: `rtol`, then `atol`, or `dt`; the error names the field.
    pub fn validate(self) -> Result<(), IntegrateError> {
        let in_unit = |x: f64| x.is_finite() && x > 0.0 && x < 1.0;
        match self {
            Method::Dop853 { rtol, .. } if !in_unit(rtol) => {
                Err(IntegrateError::Rtol { value: rtol })
            }
            Method::Dop853 { atol, .. } if !in_unit(atol) => {
                Err(IntegrateError::Atol { value: atol })
            }
            Method::Verlet { dt } if !(dt.is_finite() && dt > 0.0) => {
                Err(IntegrateError::Dt { value: dt })
            }
            Method::Dop853 { .. } | Method::Verlet { .. } => Ok(()),
        }
    }
}

/// When a run ends (besides an observer saying it knows what it needs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Until {
    /// At this time.
    Time(f64),
    /// When the contact between the last two grains opens (after having been closed).
    LastContactOpened,
    /// When all contacts are open and velocities are non-decreasing along the chain.
    Disintegrated,
}

/// Why a run stopped. The first four are physical stops; the last five are failures (the last
/// two asked for from outside, through [`Settings::halt`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// The requested end time was reached.
    TimeReached,
    /// The last grain's contact with its neighbour opened.
    LastContactOpened,
    /// All contacts open and velocities non-decreasing along the chain: no collision can follow.
    Disintegrated,
    /// The observer knows everything it asked for.
    ObservableKnown,
    /// The step size fell below 4 ulp(t).
    StepUnderflow,
    /// The step budget ([`Settings::max_steps`]) was exhausted.
    StepBudget,
    /// Contact events stopped the time from advancing.
    EventStall,
    /// The wall-clock deadline ([`Halt::deadline`]) was reached.
    WallBudget,
    /// The run was interrupted ([`Halt::interrupt`] was set).
    Interrupted,
}

impl StopReason {
    /// True for `step_underflow`, `step_budget`, `event_stall`, `wall_budget` and
    /// `interrupted`: the run did not reach the end it was asked for.
    pub fn is_failure(self) -> bool {
        matches!(
            self,
            StopReason::StepUnderflow
                | StopReason::StepBudget
                | StopReason::EventStall
                | StopReason::WallBudget
                | StopReason::Interrupted
        )
    }
    /// The name used in JSON (`time_reached`, ...).
    pub fn name(self) -> &'static str {
        match self {
            StopReason::TimeReached => "time_reached",
            StopReason::LastContactOpened => "last_contact_opened",
            StopReason::Disintegrated => "disintegrated",
            StopReason::ObservableKnown => "observable_known",
            StopReason::StepUnderflow => "step_underflow",
            StopReason::StepBudget => "step_budget",
            StopReason::EventStall => "event_stall",
            StopReason::WallBudget => "wall_budget",
            StopReason::Interrupted => "interrupted",
        }
    }
}

/// The parts of DOP853's stepper that can be turned off, one by one, to measure what each
/// contributes: the bench's variants and the exactness tests do. Every run a scene describes
/// has all of them on (the default); Verlet reads none.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Switches {
    /// Locate contact events on the dense output and end steps there (default true).
    pub events: bool,
    /// Change the independent variable at contact onset and release (default true; needs
    /// `events`).
    pub onset_treatment: bool,
    /// Integrate only the grains of the active window, those that touch or are about to
    /// (default true); the others move in exact free flight, and grains ahead of the pulse
    /// are exactly at rest. With `false` (for the exactness test) every grain the pulse has
    /// reached is integrated in every step (the grains ahead join as the front reaches them)
    /// and no grain is in exact free flight, while every decision of the stepper (which
    /// contact events are searched or treated as weak, which gap closings are scheduled, the
    /// error norm that sets the step size) is still taken from the window exactly as with
    /// `true`: the two runs then differ only by what the window leaves out. (They still do not
    /// take identical steps: an ulp between a free grain's exact and integrated position can
    /// change an error estimate, see `tests/active_window.rs`.) Without `events` there is no
    /// window and every grain is integrated either way.
    pub active_window: bool,
}

impl Default for Switches {
    /// Everything on, as in every run users start.
    fn default() -> Switches {
        Switches {
            events: true,
            onset_treatment: true,
            active_window: true,
        }
    }
}

/// What the integrator is asked to do.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// The method, with its tolerances or its step.
    pub method: Method,
    /// When to stop.
    pub until: Until,
    /// A safety horizon for `Until::LastContactOpened` and `Until::Disintegrated`.
    pub t_max: f64,
    /// Maximum number of step attempts before `step_budget`.
    pub max_steps: u64,
    /// Maximum step size in time (default infinity), for every step: also a step in the
    /// overlap or its square root (onset and release) is shortened until the time it spans is
    /// at most this.
    pub max_step: f64,
    /// Clusters that do not touch advance with their own step sizes (default false; DOP853
    /// with events and the active window only). See [`clusters`] for what changes.
    pub clusters: bool,
    /// Ends the run early on a deadline or an interruption (default: never).
    pub halt: Halt,
    /// The stepper's debug switches (default: all on).
    pub switches: Switches,
}

impl Settings {
    /// `method` to the given end, every other field at its default.
    pub fn new(method: Method, until: Until) -> Settings {
        Settings {
            method,
            until,
            t_max: 1e7,
            max_steps: 50_000_000,
            max_step: f64::INFINITY,
            clusters: false,
            halt: Halt::default(),
            switches: Switches::default(),
        }
    }

    /// DOP853 with `rtol = atol = tol`, to the given end.
    pub fn dop853(tol: f64, until: Until) -> Settings {
        Settings::new(Method::dop853(tol), until)
    }

    /// Velocity Verlet with step `dt`, to the given end.
    pub fn verlet(dt: f64, until: Until) -> Settings {
        Settings::new(Method::Verlet { dt }, until)
    }

    /// Checks every field's range.
    pub fn validate(&self) -> Result<(), IntegrateError> {
        self.method.validate()?;
        if let Until::Time(t) = self.until {
            if !(t.is_finite() && t > 0.0) {
                return Err(IntegrateError::TEnd { value: t });
            }
        }
        let Switches {
            events,
            active_window,
            ..
        } = self.switches;
        let dop853 = matches!(self.method, Method::Dop853 { .. });
        if self.clusters && !(dop853 && events && active_window) {
            return Err(IntegrateError::Clusters);
        }
        if self.max_step.is_nan() || self.max_step <= 0.0 {
            return Err(IntegrateError::MaxStep {
                value: self.max_step,
            });
        }
        Ok(())
    }
}

/// Public work counters, pinned in tests.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct Counters {
    /// Accepted steps.
    pub steps: u64,
    /// Rejected step attempts: error too large, the change of variable turned singular, a step
    /// in the overlap or its root spanning more than the maximum step, or the front woke.
    pub rejected_steps: u64,
    /// Step attempts cut back at a contact event found inside them: the step is retaken to end
    /// there (or in the overlap or its root as independent variable).
    pub retakes: u64,
    /// Right-hand-side evaluations (each over the integrated grains only).
    pub rhs_evals: u64,
    /// Contact events (onsets and releases) handled.
    pub events: u64,
    /// Integrated grains summed over all right-hand-side evaluations.
    pub grain_stage_updates: u64,
}

impl Counters {
    /// Every step attempt: accepted, rejected or retaken.
    pub fn attempts(&self) -> u64 {
        self.steps + self.rejected_steps + self.retakes
    }
}

/// The work of two runs (or of two pieces of one) together.
impl std::ops::AddAssign for Counters {
    fn add_assign(&mut self, c: Counters) {
        self.steps += c.steps;
        self.rejected_steps += c.rejected_steps;
        self.retakes += c.retakes;
        self.rhs_evals += c.rhs_evals;
        self.events += c.events;
        self.grain_stage_updates += c.grain_stage_updates;
    }
}

/// What an observer tells the integrator after each step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Flow {
    /// Go on.
    Continue,
    /// Everything observed is known: stop with `observable_known`.
    Stop,
}

/// Receives the dense output of every accepted step.
pub trait Observer {
    /// Called once per accepted step, in order. An event applied at the current time without a
    /// step comes as a step of length zero (`t0 == t1`, the state unchanged) with that event.
    fn observe(&mut self, segment: &Segment<'_>) -> Flow;

    /// Whether [`Observer::observe`] will read `segment` anywhere but at its ends (theta = 0
    /// and 1). Asked for each step attempt that passed its error test, before its event search
    /// (the attempt may still be cut back at an event, and then is not observed); `segment` is
    /// then exact at its ends and the cubic Hermite interpolant of the ends' values and slopes
    /// between them. Answering false lets the integrator skip the three stages of the interior
    /// of its continuous extension where its own event search does not need them, and
    /// `observe` gets that same segment. The default, true, is always right.
    fn reads_interior(&mut self, segment: &Segment<'_>) -> bool {
        let _ = segment;
        true
    }

    /// With clusters ([`Settings::clusters`]): the first grain from which this observer needs
    /// every grain in every segment. The grains from there to the front then advance as one
    /// cluster. The default, 0, keeps the whole chain in one cluster, so that every segment
    /// describes every grain, as without clusters. An observer that looks only at the grains
    /// a segment covers ([`Segment::covers`]) says `usize::MAX`.
    fn coupled_from(&self) -> usize {
        0
    }

    /// With clusters: called once, at the end of the run, with the wall time it spent in each
    /// of its phases. The default ignores it.
    fn clusters_phases(&mut self, phases: &clusters::Phases) {
        let _ = phases;
    }
}

/// An observer that observes nothing.
impl Observer for () {
    fn observe(&mut self, _: &Segment<'_>) -> Flow {
        Flow::Continue
    }

    fn reads_interior(&mut self, _: &Segment<'_>) -> bool {
        false
    }

    /// It needs no grain in any segment.
    fn coupled_from(&self) -> usize {
        usize::MAX
    }
}

/// The result of a run (also of a failed one: `stop` says which).
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    /// The state reached.
    pub state: State,
    /// Why the run stopped.
    pub stop: StopReason,
    /// Work counters.
    pub counters: Counters,
    /// Relative total-energy error `|E(t) - E(0)| / E(0)` at the end.
    pub energy_error: f64,
    /// Total-momentum error `|P(t) - P(0)| / max(|P(0)|, sum m|v|(0))` at the end.
    pub momentum_error: f64,
}

impl Run {
    /// The run that reached `state` from `initial`, with its conservation errors.
    pub(crate) fn reached(
        system: &System,
        initial: &State,
        state: State,
        stop: StopReason,
        counters: Counters,
    ) -> Run {
        let (energy_error, momentum_error) = conservation_errors(system, initial, &state);
        Run {
            state,
            stop,
            counters,
            energy_error,
            momentum_error,
        }
    }
}

/// Invalid integrator input. Each variant names the field and the allowed range.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum IntegrateError {
    #[error("rtol: {value}, allowed: 0 < rtol < 1")]
    Rtol { value: f64 },
    #[error("atol: {value}, allowed: 0 < atol < 1")]
    Atol { value: f64 },
    #[error("dt: {value}, allowed: finite and > 0")]
    Dt { value: f64 },
    #[error("t-end: {value}, allowed: finite and > 0")]
    TEnd { value: f64 },
    #[error(
        "clusters: needs method dop853 with events and the active window, allowed: false otherwise"
    )]
    Clusters,
    #[error("max-step: {value}, allowed: > 0")]
    MaxStep { value: f64 },
    #[error("initial state: {what} has {len} entries, allowed: exactly {grains} (one per grain)")]
    StateLength {
        what: &'static str,
        len: usize,
        grains: usize,
    },
    #[error("initial state: grain {index} has a non-finite position or velocity")]
    StateNotFinite { index: usize },
    #[error("method: verlet, allowed: dop853 (the adaptive stepper steps DOP853 only)")]
    StepperMethod,
}

/// Integrates `system` from `initial` as `settings` say, handing the dense output of every
/// accepted step to `observer`.
///
/// A physical stop or a failure is an `Ok(Run)` whose `stop` says which; `Err` means the input
/// was invalid.
pub fn integrate(
    system: &System,
    initial: &State,
    settings: &Settings,
    observer: &mut dyn Observer,
) -> Result<Run, IntegrateError> {
    settings.validate()?;
    check_state(system, initial)?;
    let run = match settings.method {
        Method::Dop853 { .. } if settings.clusters => {
            clusters::Driver::new(system, initial, settings).run(observer)
        }
        Method::Dop853 { .. } => stepper::Stepper::new(system, initial, settings)?.run(observer),
        Method::Verlet { dt } => verlet::run(system, initial, dt, settings, observer),
    };
    Ok(run)
}

pub(crate) fn check_state(system: &System, s: &State) -> Result<(), IntegrateError> {
    let grains = system.len();
    for (what, len) in [("x", s.x.len()), ("v", s.v.len())] {
        if len != grains {
            return Err(IntegrateError::StateLength { what, len, grains });
        }
    }
    if let Some(index) = (0..grains).find(|&i| !(s.x[i].is_finite() && s.v[i].is_finite())) {
        return Err(IntegrateError::StateNotFinite { index });
    }
    Ok(())
}

/// Energy and momentum errors of `state` against `initial`.
pub(crate) fn conservation_errors(system: &System, initial: &State, state: &State) -> (f64, f64) {
    let e0 = system.energy(&initial.x, &initial.v);
    let e = system.energy(&state.x, &state.v);
    let p0 = system.momentum(&initial.v);
    let p = system.momentum(&state.v);
    let scale: f64 = initial
        .v
        .iter()
        .zip(system.masses())
        .map(|(v, m)| (m * v).abs())
        .sum::<f64>()
        .max(p0.abs());
    let energy_error = if e0 > 0.0 {
        (e - e0).abs() / e0
    } else {
        (e - e0).abs()
    };
    let momentum_error = if scale > 0.0 {
        (p - p0).abs() / scale
    } else {
        (p - p0).abs()
    };
    (energy_error, momentum_error)
}
