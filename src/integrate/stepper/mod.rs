//! The adaptive DOP853 stepper with contact events and an exact active window.
//!
//! # Contact events
//! The force `c d^{n-1} θ(d)` is only C^1 where a contact opens or closes. After every accepted
//! step the overlap of each contact next to an integrated grain is searched for a sign change
//! on the dense output (an exact bound on the interpolant first, then samples, then the extrema
//! of the overlap between samples, so that grazing contacts are not missed), and the step is
//! cut back to end at the earliest one (`events`). The three stages of the interior of the
//! dense output are evaluated only when something reads it: an observer
//! ([`Observer::reads_interior`]), or the event search for a contact whose crossing the step's
//! ends (the quintic Hermite interpolant of its overlap, `dense::EndJet`) do not rule out, or
//! the prediction of the next event. A closed contact found already open and
//! opening at the start of a step (its release tied with the event the last step ended at) is
//! released at once. An event applied at the current time, without a step, reaches the
//! observer as a step of length zero. After an accepted time step the next event is predicted
//! from the step's interpolant (`predict`), so that a treated onset or release starts in its
//! own variable without an attempt in time thrown away; such an attempt is a retake
//! (`Counters::retakes`), apart from the rejections.
//!
//! # Restoring the order at onset and release
//! Ending a step at an event is not enough: from an onset the force grows like `s^{n-1}` (s the
//! time since onset), which caps the order of any Runge-Kutta method near 4.5. With
//! `onset_treatment`, the step before an onset is taken with the overlap `d` of that contact as
//! independent variable (Hénon's trick: the step lands exactly on `d = 0`), the steps after it
//! and the last steps before a release with `sigma = sqrt(d)` as independent variable, in which
//! that contact's force `c sigma^{2(n-1)}` is computed from the variable itself: the equations
//! are then smooth in the independent variable (`rk::rhs`). Time becomes one of the
//! integrated components. Events met during such a step, and events whose geometry does not
//! allow the change of variable (an overlap that is not monotone up to the event), fall back to
//! plain location in time.
//!
//! # Active window, exact
//! A grain is integrated only while one of its contacts is closed or it takes part in an onset
//! or release step (`window`). Grains ahead of the pulse are exactly at rest and join when the
//! grain behind them starts to move; a grain whose contacts are all open moves in exact free
//! flight `x = x_ref + v (t - t_ref)`, and the closing time of every gap between two free
//! grains is computed exactly and scheduled. No grain is frozen or dropped by a threshold.

mod buffers;
mod controller;
mod events;
mod predict;
mod probe;
mod rk;
mod window;

#[doc(hidden)]
pub use probe::RhsProbe;

use super::dense::{
    rule_out_run, ContactEvent, Cover, EndJet, EventKind, FreeFlight, Interpolant, RunEnds,
    Segment, NO_SLOT,
};
use super::dop853 as tab;
use super::{check_state, IntegrateError, System, Until};
use super::{Counters, Flow, Method, Observer, Run, Settings, State, StopReason};
use crate::numerics::{time_tolerance, ulp};
pub(crate) use buffers::Buffers;
use buffers::{copied, emptied, filled};
use controller::{SigmaModel, CONTROL_EXPONENT, SAFETY};
use events::{direction, ends_rule_out, find_crossing, reapproach, weak_rate_bound, EVENT_SAMPLES};
use rk::{rhs, row_sum, stage_stride, stages, Ctx, SlotPairs};
use std::cmp::Reverse;
use std::collections::BinaryHeap;
use window::Closing;

/// The state of one contact.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Contact {
    /// Not touching (or just released): no force unless the overlap becomes positive.
    Open,
    /// Compressed.
    Closed,
    /// Touching with both grains exactly at rest, ahead of the pulse.
    Dormant,
}

/// The independent variable of a step.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Mode {
    /// Time.
    Time,
    /// The overlap `d_j` (negative, rising to 0): the steps before an onset.
    Gap(usize),
    /// `sigma = sqrt(d_j)`: the steps after an onset (`release = false`, while the relative
    /// velocity stays above half its value `dv_ref` at the onset) or the steps before a release
    /// (`release = true`, down to `sigma = 0`).
    Root {
        contact: usize,
        release: bool,
        dv_ref: f64,
    },
}

impl Mode {
    fn special_contact(self) -> Option<usize> {
        match self {
            Mode::Time => None,
            Mode::Gap(j) => Some(j),
            Mode::Root { contact, .. } => Some(contact),
        }
    }
}

/// What a run hands a later run of the same scene ([`Stepper::resume`]): the step size its
/// controller proposed next (NaN: none) and its error model of the steps in sigma.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Resume {
    h: f64,
    sigma: SigmaModel,
}

impl Resume {
    /// The step size proposed next (NaN: none).
    pub(crate) fn step(&self) -> f64 {
        self.h
    }

    /// The same error model with step size `h` to start from.
    pub(crate) fn with_step(self, h: f64) -> Resume {
        Resume { h, ..self }
    }
}

impl Default for Resume {
    fn default() -> Self {
        Resume {
            h: f64::NAN,
            sigma: SigmaModel::default(),
        }
    }
}

/// The right-hand side's view ([`Ctx`]) of the stepper's integrated grains in the variable of
/// `mode`: a macro rather than a method, so that the stage workspace can still be borrowed
/// mutably beside it.
macro_rules! stage_view {
    ($stepper:expr, $mode:expr) => {
        Ctx::new(
            $stepper.sys,
            &$stepper.act,
            &$stepper.slot,
            &$stepper.pairs,
            &$stepper.x_ref,
            $mode,
            $stepper.front,
        )
    };
}

/// A resumed run starts in an event's treatment only for an event predicted within this share
/// of the time to its limit ([`Stepper::start_mid_collision`]).
const LIMIT_SHARE: f64 = 0.5;

/// The first time at which `p + q t + r t^2 / 2`, negative now (`p < 0`) and rising
/// (`q > 0`), reaches 0 while still rising, infinite when it turns back first or is not
/// negative and rising now. (`-2 p / (q + sqrt(q^2 - 2 r p))` is the root without
/// cancellation; a straight line, `r = 0`, crosses at `-p / q`.)
fn first_crossing(p: f64, q: f64, r: f64) -> f64 {
    if !(p < 0.0 && q > 0.0) {
        return f64::INFINITY;
    }
    if r == 0.0 {
        return -p / q;
    }
    let disc = q * q - 2.0 * r * p;
    if disc >= 0.0 {
        -2.0 * p / (q + disc.sqrt())
    } else {
        f64::INFINITY
    }
}

/// What one call of [`Stepper::step`] did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// A step was accepted; its dense output went to the observer.
    Accepted,
    /// A contact event was applied at the current time without a step (the observer saw a step
    /// of length zero).
    EventApplied,
    /// The attempt was rejected; the next one retries from the same state.
    Rejected(Rejection),
    /// The attempt contained a contact event; it is retaken to end there.
    CutAtEvent,
    /// The run is over.
    Stopped(StopReason),
}

/// Why an attempt was rejected.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rejection {
    /// The error norm exceeded 1 (or was not a number).
    Error,
    /// The change of variable turned singular: the relative velocity of its contact came
    /// near zero or changed sign.
    Singular,
    /// A step in the overlap or its root spanned more time than the maximum step.
    TooLong,
    /// A stage met a force across the first dormant contact: the grain ahead joins first.
    FrontWoke,
}

/// An event found in an attempted step.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Found {
    contact: usize,
    kind: EventKind,
    theta: f64,
    /// False for the end of the run met by a step in the overlap or its root: the step is cut
    /// back to end there, and no contact flips.
    flip: bool,
}

/// A contact event is weak when its force over a step changes no velocity by more than this
/// fraction of the absolute tolerance (see `Stepper::is_weak`).
const WEAK_FRACTION: f64 = 1e-3;
/// The shortest step of a special mode toward its target, as a fraction of the distance left.
const MIN_SPECIAL_FRACTION: f64 = 1e-3;
/// After an onset, sigma steps continue while their error norm stays below this.
const ROOT_LEAVE_ERROR: f64 = 0.1;
/// The step resumed after a release ends at most this fraction of the way to the next
/// contact event as the present relative velocities predict it, so that the prediction after
/// that step, rather than a retake, finds the event.
const RESUME_REACH: f64 = 0.9;
/// Zero-length event applications in a row before `event_stall`.
const STALL_LIMIT: u32 = 64;

/// The adaptive stepper. Construct with [`Stepper::new`]; run with [`Stepper::run`], or one
/// attempt at a time with [`Stepper::step`].
#[derive(Clone)]
pub struct Stepper<'a> {
    sys: &'a System,
    settings: &'a Settings,
    initial: State,
    n: usize,
    /// Grains outside the window are left out of the integration (free flight, exact); false
    /// with the debug switch `Switches::active_window = false`.
    window: bool,
    treat: bool,
    /// The tolerances of the error norm, from `settings.method`.
    rtol: f64,
    atol: f64,
    // Grain state: integrated grains have t_ref = t.
    x_ref: Vec<f64>,
    t_ref: Vec<f64>,
    v: Vec<f64>,
    t: f64,
    contacts: Vec<Contact>,
    closed: usize,
    front: usize,
    /// The integrated grains, in chain order (the window's members, or all grains).
    act: Vec<usize>,
    slot: Vec<u32>,
    /// Membership of the window (see `window::wants_active`); every decision of the stepper
    /// (events searched, weak events, scheduled closings) depends on it, never on `act`.
    member: Vec<bool>,
    /// The integrated grains' contacts and masses by slot, for the force kernel.
    pairs: SlotPairs,
    pinned: Option<usize>,
    treat_blocked: Option<usize>,
    gen: Vec<u64>,
    closings: BinaryHeap<Reverse<Closing>>,
    // Workspace, sized for all grains.
    y0: Vec<f64>,
    ys: Vec<f64>,
    y1: Vec<f64>,
    k: Vec<f64>,
    coeffs: Vec<f64>,
    /// The last attempt, `(s0, hs, mode)`, whose continuous extension `coeffs` describes.
    described: (f64, f64, Mode),
    /// Whether `coeffs` holds the whole continuous extension of that attempt (rows 3-6, from
    /// three more stages), or only its ends (rows 0-2: the cubic Hermite interpolant of the
    /// step's ends and slopes, rows 3-6 zero). The rest is built when an event search, an
    /// observer or a prediction needs it ([`Stepper::interior`]).
    interior: bool,
    /// The component count `nc` for which rows 3-6 of `coeffs` are known to be zero (the
    /// ends-only extension of the last attempt that did not build its interior): `ends` then
    /// need not clear them again.
    zero_rows: Option<usize>,
    /// Counts the changes of what the event search visits (the integrated grains, the window's
    /// members, the contacts' states).
    shape: u64,
    /// The contacts the event search visits, with the event each would be, in chain order
    /// ([`Stepper::refresh_searched`]), as they were at `searched_shape`.
    searched: Vec<(usize, EventKind)>,
    /// The `shape` at which `searched` and `end_signs` were built.
    searched_shape: u64,
    /// Contacts whose crossing the step's ends do not rule out (see `events::ends_rule_out`).
    suspects: Vec<usize>,
    /// Of `rule_out_by_ends`: each contact's sign ([`direction`]), built with `searched`, and
    /// verdict (scratch), by slot.
    end_signs: Vec<f64>,
    ruled_out: Vec<bool>,
    /// Scratch of `rule_out_by_ends`: the accelerations at the step's start and end, by slot,
    /// in a step whose variable is not time.
    end_acc: Vec<f64>,
    events: Vec<ContactEvent>,
    counters: Counters,
    h: f64,
    hs_special: f64,
    /// The error of steps in the root of an overlap, learned from those taken.
    sigma: SigmaModel,
    /// The time step in use when the steps toward a release began, to resume with when they
    /// end. (Not after an onset: the contact is then closed, and its force, still growing like
    /// a power of the time since onset, needs the short steps the controller grows out of;
    /// resuming there cost accuracy, 1.6e-11 against 1.3e-12 on the canonical scene at rtol
    /// 1e-12.)
    h_resume: Option<f64>,
    mode: Mode,
    /// Whether a stage of the last attempt met a non-zero force across the first dormant
    /// contact (see `rk::rhs`): the attempt is then redone with that contact awake.
    dormant_force: bool,
    /// Bumped whenever an input of the right-hand side other than the step changes: the
    /// integrated grains' state, the integrated set, the front.
    inputs: u64,
    /// The inputs (with the mode) at which `k[..nc]` holds the first stage, if it does: a
    /// retry after a rejection or a retake, and the step after an accepted time step (first
    /// same as last), start from it without evaluating it again.
    first_stage: Option<(u64, Mode)>,
    /// The step size and event an attempt is cut back to, after a retake.
    forced: Option<(f64, Found)>,
    /// Events applied without a step, in a row.
    stalls: u32,
    /// The reason the run stopped, once it did.
    stopped: Option<StopReason>,
}

impl<'a> Stepper<'a> {
    /// Prepares a run of `system` from `initial`, at the tolerances of `settings.method`.
    ///
    /// # Errors
    /// [`IntegrateError`] when the settings or the state are invalid (as for
    /// [`crate::integrate::integrate`]), or the method is not DOP853
    /// ([`IntegrateError::StepperMethod`]).
    pub fn new(
        system: &'a System,
        initial: &State,
        settings: &'a Settings,
    ) -> Result<Self, IntegrateError> {
        settings.validate()?;
        check_state(system, initial)?;
        if !matches!(settings.method, Method::Dop853 { .. }) {
            return Err(IntegrateError::StepperMethod);
        }
        Ok(Stepper::new_in(
            system,
            initial,
            settings,
            Buffers::default(),
        ))
    }

    /// [`Stepper::new`] in the buffers an earlier run gave back ([`Stepper::into_buffers`]).
    pub(crate) fn new_in(
        system: &'a System,
        initial: &State,
        settings: &'a Settings,
        b: Buffers,
    ) -> Self {
        let n = system.len();
        let cap = stage_stride(2 * n + 1);
        // The callers give DOP853 settings (`Stepper::new` checks them); Verlet has no
        // tolerances, and NaN ones would reject every step.
        let (rtol, atol) = match settings.method {
            Method::Dop853 { rtol, atol } => (rtol, atol),
            Method::Verlet { .. } => (f64::NAN, f64::NAN),
        };
        let mut s = Stepper {
            sys: system,
            settings,
            initial: State {
                t: initial.t,
                x: copied(b.initial_x, &initial.x),
                v: copied(b.initial_v, &initial.v),
            },
            n,
            window: settings.switches.active_window && settings.switches.events,
            treat: settings.switches.onset_treatment && settings.switches.events,
            rtol,
            atol,
            x_ref: copied(b.x_ref, &initial.x),
            t_ref: filled(b.t_ref, n, initial.t),
            v: copied(b.v, &initial.v),
            t: initial.t,
            contacts: filled(b.contacts, n.saturating_sub(1), Contact::Open),
            closed: 0,
            front: 0,
            act: emptied(b.act, n),
            slot: filled(b.slot, n, NO_SLOT),
            member: filled(b.member, n, false),
            pairs: b.pairs.emptied(n),
            pinned: None,
            treat_blocked: None,
            gen: filled(b.gen, n, 0),
            closings: {
                let mut heap = b.closings;
                heap.clear();
                heap.reserve(n);
                heap
            },
            y0: filled(b.y0, cap, 0.0),
            ys: filled(b.ys, cap, 0.0),
            y1: filled(b.y1, cap, 0.0),
            k: filled(b.k, tab::STAGES_DENSE * cap, 0.0),
            coeffs: filled(b.coeffs, tab::DENSE_ROWS * cap, 0.0),
            described: (0.0, 0.0, Mode::Time),
            interior: false,
            zero_rows: None,
            shape: 0,
            searched: emptied(b.searched, 2 * n),
            searched_shape: u64::MAX,
            suspects: emptied(b.suspects, n),
            end_signs: emptied(b.end_signs, n),
            ruled_out: emptied(b.ruled_out, n),
            end_acc: emptied(b.end_acc, 2 * n),
            events: emptied(b.events, 4),
            counters: Counters::default(),
            h: (1e-2 * rtol.powf(CONTROL_EXPONENT)).min(settings.max_step),
            hs_special: 0.0,
            sigma: SigmaModel::default(),
            h_resume: None,
            mode: Mode::Time,
            dormant_force: false,
            inputs: 0,
            first_stage: None,
            forced: None,
            stalls: 0,
            stopped: None,
        };
        let first_onset = s.classify_contacts();
        if !s.window {
            // Without the window every grain the pulse has reached is integrated (without
            // events: every grain); the grains ahead join as the front passes them.
            let reached = if settings.switches.events {
                s.front + 1
            } else {
                n
            };
            for g in 0..reached.min(n) {
                s.set_integrated(g, true);
            }
        }
        if let (true, Some(j)) = (s.treat, first_onset) {
            s.enter_root_after_onset(j);
        }
        s
    }

    /// Runs to the end and returns what was reached.
    pub fn run(mut self, observer: &mut dyn Observer) -> Run {
        let stop = self.main_loop(observer);
        self.finish(stop)
    }

    /// Starts where an earlier run of the same scene left off: with its proposed step size
    /// (in time) instead of the default first guess, and with its learned error model of the
    /// steps in sigma (which holds for the whole scene, see [`SigmaModel`]).
    pub(crate) fn resume(mut self, from: Resume) -> Self {
        if from.h.is_finite() && from.h > 0.0 {
            self.h = from.h.min(self.settings.max_step);
        }
        self.sigma = from.sigma;
        if self.treat && self.mode == Mode::Time {
            self.start_mid_collision();
        }
        self
    }

    /// A resumed run starts where a cluster's interval ended, often in the middle of a
    /// collision, and without the step before it from which `predict` would see the next
    /// event. Started in time, a first step that crosses an onset or a release is rejected: on
    /// decorated N = 300 to t = 400 at rtol 1e-10, of the sub-runs whose first step the present
    /// velocities put within one step of both a gap closing and a closed contact's onset or
    /// release, 2736 first attempts were rejected and none accepted. So when the present
    /// velocities and accelerations put an onset or a release within the first step (the
    /// overlap's parabola reaches the event still moving toward it), the run starts in that
    /// event's treatment, toward the first of them. A wrong guess costs at most a rejected
    /// attempt, as for the prediction. Measured (canonical scene with clusters, rtol 1e-6 to
    /// 1e-12): 1-4% fewer RHS evaluations, the same errors; the straight line instead of the
    /// parabola did slightly worse; also starting in sigma after a contact that closed less
    /// than a step ago took more rejections at loose tolerances (1537 against 617 at 1e-6).
    fn start_mid_collision(&mut self) {
        self.refresh_searched();
        // An event predicted near the run's limit may be the event the run was cut to end at
        // (a cluster integrated again to a stop): which of the two comes first is for the steps
        // to find, not for a prediction at the present velocities.
        let room = self.limit().0 - self.t;
        let h = self.h.min(LIMIT_SHARE * room);
        if let Some((_, j, kind)) = self.first_event(true).filter(|e| e.0 < h) {
            let d = self.position_now(j) - self.position_now(j + 1);
            let dv = self.v[j] - self.v[j + 1];
            if !self.is_weak(j, dv, h) {
                self.enter_treatment(j, kind, d);
            }
        }
    }

    /// Runs to the end in place: the stepper stays, for [`Stepper::counters`],
    /// [`Stepper::resume_point`], [`Stepper::state_into`] and [`Stepper::into_buffers`].
    pub(crate) fn run_in_place(&mut self, observer: &mut dyn Observer) -> StopReason {
        self.main_loop(observer)
    }

    /// The work done so far.
    pub(crate) fn counters(&self) -> Counters {
        self.counters
    }

    /// What a later run can resume from ([`Stepper::resume`]).
    pub(crate) fn resume_point(&self) -> Resume {
        Resume {
            h: self.h,
            sigma: self.sigma,
        }
    }

    /// Writes every grain's position and velocity now into `x` and `v` (their buffers reused).
    pub(crate) fn state_into(&self, x: &mut Vec<f64>, v: &mut Vec<f64>) {
        x.clear();
        x.extend((0..self.n).map(|g| self.position_now(g)));
        v.clear();
        v.extend_from_slice(&self.v);
    }

    fn finish(&self, stop: StopReason) -> Run {
        Run::reached(
            self.sys,
            &self.initial,
            self.full_state(),
            stop,
            self.counters,
        )
    }

    fn full_state(&self) -> State {
        State {
            t: self.t,
            x: (0..self.n).map(|g| self.position_now(g)).collect(),
            v: self.v.clone(),
        }
    }

    fn position_now(&self, g: usize) -> f64 {
        self.x_ref[g] + self.v[g] * (self.t - self.t_ref[g])
    }

    fn t_stop(&self) -> f64 {
        match self.settings.until {
            Until::Time(t) => t,
            _ => self.settings.t_max,
        }
    }

    fn main_loop(&mut self, observer: &mut dyn Observer) -> StopReason {
        loop {
            if let Outcome::Stopped(r) = self.step(observer) {
                return r;
            }
        }
    }

    /// One attempt (or one event applied without a step): what the controller proposes, the
    /// workspace computes, the events cut, the window updates and the observer reads. After
    /// [`Outcome::Stopped`] the run is over and further calls return it again.
    pub fn step(&mut self, observer: &mut dyn Observer) -> Outcome {
        if let Some(r) = self.stopped {
            return Outcome::Stopped(r);
        }
        let outcome = self.step_once(observer);
        if let Outcome::Stopped(r) = outcome {
            if r == StopReason::LastContactOpened {
                self.release_tied(observer);
            }
            self.stopped = Some(r);
        }
        outcome
    }

    /// At the stop `last_contact_opened`: releases every closed contact that is opening and
    /// whose overlap it crosses within the time resolution of event location
    /// (`numerics::time_tolerance`), that is, whose release is tied with the last contact's. Without
    /// this, which of two tied releases the run sees would depend on which one the round-off
    /// put first.
    fn release_tied(&mut self, observer: &mut dyn Observer) {
        let resolution = time_tolerance(self.t);
        for j in 0..self.contacts.len() {
            let d = self.position_now(j) - self.position_now(j + 1);
            let opening = self.v[j + 1] - self.v[j];
            if self.contacts[j] == Contact::Closed && opening > 0.0 && d <= opening * resolution {
                // The run stops anyway: an observer's stop changes nothing.
                let _ = self.flip_now(j, EventKind::Release, observer);
            }
        }
    }

    fn step_once(&mut self, observer: &mut dyn Observer) -> Outcome {
        if self.t >= self.t_stop() {
            return Outcome::Stopped(StopReason::TimeReached);
        }
        if self.counters.attempts() >= self.settings.max_steps {
            return Outcome::Stopped(StopReason::StepBudget);
        }
        if let Some(r) = self.settings.halt.reached(self.counters.attempts()) {
            return Outcome::Stopped(r);
        }
        self.promote_front();
        // Also before any step: an event applied without a step, or the initial state, may
        // leave the chain disintegrated (no coasting to the horizon first).
        if self.disintegrated() {
            return Outcome::Stopped(StopReason::Disintegrated);
        }
        let limit = self.limit();
        if let (Some(j), true) = (limit.1, limit.0 <= self.t) {
            // A gap closes now: no step is needed.
            if let Some(r) = self.flip_now(j, EventKind::Onset, observer) {
                return Outcome::Stopped(r);
            }
            self.enter_root_after_onset(j);
            return Outcome::EventApplied;
        }
        if self.act.is_empty() {
            if let Some(r) = self.coast_step(limit, observer) {
                return Outcome::Stopped(r);
            }
            return Outcome::Accepted;
        }
        let s0 = self.independent_start();
        if let Some((j, kind)) = self.target_reached(s0) {
            // Round-off of the positions already closed the gap or ended the overlap that
            // the change of variable steps to: apply the event without a (zero) step.
            self.leave_special_mode();
            if let Some(r) = self.flip_now(j, kind, observer) {
                return Outcome::Stopped(r);
            }
            if kind == EventKind::Onset {
                self.enter_root_after_onset(j);
            }
            self.forced = None;
            return Outcome::EventApplied;
        }
        let hs = match self.forced {
            Some((hs, _)) => hs,
            None => match self.next_step_size(s0, limit.0) {
                Some(h) => h,
                None => return Outcome::Stopped(StopReason::StepUnderflow),
            },
        };
        self.gather();
        let err = self.attempt(s0, hs);
        if let Some(dv) = self.root_velocity() {
            self.sigma.learn(err, hs, dv);
        }
        if self.redo_with_front_awake() {
            return Outcome::Rejected(Rejection::FrontWoke);
        }
        let m = self.act.len();
        if self.mode != Mode::Time {
            // Time is monotone: a step in the overlap or its root whose time increment is
            // below an ulp of t must not end before it began by round-off of the time
            // component (a grain in free flight would then move backward and cross a gap).
            self.y1[2 * m] = self.y1[2 * m].max(self.t);
        }
        let span = self.y1[2 * m] - self.t;
        if self.mode != Mode::Time && span > self.settings.max_step {
            // A step in the overlap or its root spans more time than the maximum step:
            // shorten it in its own variable (the cap is in time, for every step).
            self.counters.rejected_steps += 1;
            self.forced = None;
            self.hs_special *= SAFETY * self.settings.max_step / span;
            return Outcome::Rejected(Rejection::TooLong);
        }
        let at_end = matches!(self.forced, Some((_, Found { flip: false, .. })));
        if (self.mode == Mode::Time && hs == limit.0 - self.t) || at_end {
            // The step was sized to end at the limit: it ends there exactly (a step cut
            // back in its own variable lands on the limit to round-off of the inverted
            // dense time).
            self.y1[2 * m] = limit.0;
        }
        if err.is_nan() || err > 1.0 {
            self.counters.rejected_steps += 1;
            self.forced = None;
            if self.at_special_floor(s0, hs) {
                // The change of variable cannot take a shorter step: give it up for this
                // contact until the next accepted step (the event is then located in time).
                self.treat_blocked = self.mode.special_contact();
                self.abandon_special_mode();
                return Outcome::Rejected(Rejection::Error);
            }
            let proposed = self.h;
            self.shrink(err, hs);
            // The attempt failed, but its dense output still predicts the events it
            // crossed: handle them now instead of discovering them step by step. Its error
            // then measures the kink at the event (and, with the active window, forces that
            // grains outside the window did not feel past it), not the step the smooth
            // motion before the event allows: step to the event first, and let that
            // attempt's own error decide.
            if self.mode == Mode::Time && err.is_finite() && self.settings.switches.events {
                self.ends(s0, hs);
                let t1 = self.y1[2 * m];
                if let Some(f) = self.earliest_event(None, t1, limit) {
                    self.h = proposed;
                    if !self.try_treatment(f) {
                        self.forced = Some((f.theta * hs, f));
                    }
                }
            }
            return Outcome::Rejected(Rejection::Error);
        }
        if !self.mode_guard_ok() {
            // The change of variable turned singular: give it up for this contact until
            // the next accepted step.
            self.counters.rejected_steps += 1;
            self.forced = None;
            self.treat_blocked = self.mode.special_contact();
            self.abandon_special_mode();
            return Outcome::Rejected(Rejection::Singular);
        }
        self.ends(s0, hs);
        let t1 = self.y1[2 * m];
        // The observer says first whether it reads the step's interior (the event search then
        // finds it built).
        if observer.reads_interior(&self.step_segment(t1)) {
            self.interior();
        }
        let pending = self.forced.map(|(_, f)| f);
        let found = self.earliest_event(pending.map(|f| f.contact), t1, limit);
        if self.redo_with_front_awake() {
            return Outcome::Rejected(Rejection::FrontWoke);
        }
        if let Some(f) = found {
            self.counters.retakes += 1;
            if f.theta * (t1 - self.t) <= 4.0 * ulp(self.t) {
                // The event is at the current time: apply it without a step (a release
                // there may be the stop `last_contact_opened`).
                if let Some(r) = self.flip_now(f.contact, f.kind, observer) {
                    return Outcome::Stopped(r);
                }
                self.leave_special_mode();
                self.forced = None;
                self.stalls += 1;
                if self.stalls > STALL_LIMIT {
                    return Outcome::Stopped(StopReason::EventStall);
                }
                return Outcome::EventApplied;
            }
            if !(self.mode == Mode::Time && self.try_treatment(f)) {
                self.forced = Some((f.theta * hs, f));
            }
            return Outcome::CutAtEvent;
        }
        self.stalls = 0;
        self.forced = None;
        match self.accept(err, s0, hs, t1, pending, limit, observer) {
            Some(r) => Outcome::Stopped(r),
            None => Outcome::Accepted,
        }
    }

    /// In a step in the root of an overlap, the relative velocity of its contact at the step's
    /// start.
    fn root_velocity(&self) -> Option<f64> {
        let Mode::Root { contact: j, .. } = self.mode else {
            return None;
        };
        Some(self.relative_velocity(&self.y0, j))
    }

    /// `v_j - v_{j+1}` in the state `y = [x.., v.., t]` of the integrated grains (both grains
    /// of contact `j` integrated).
    fn relative_velocity(&self, y: &[f64], j: usize) -> f64 {
        let m = self.act.len();
        y[m + self.slot[j] as usize] - y[m + self.slot[j + 1] as usize]
    }

    /// The value of the independent variable at the current state.
    fn independent_start(&self) -> f64 {
        match self.mode {
            Mode::Time => self.t,
            Mode::Gap(j) => self.position_now(j) - self.position_now(j + 1),
            Mode::Root { contact: j, .. } => (self.position_now(j) - self.position_now(j + 1))
                .max(0.0)
                .sqrt(),
        }
    }

    /// The event a special mode steps to, if the state at `s0` has already reached it: the gap
    /// is closed (`d >= 0` in `Gap`) or the overlap is gone (`sigma <= 0` before a release).
    fn target_reached(&self, s0: f64) -> Option<(usize, EventKind)> {
        match self.mode {
            Mode::Gap(j) if s0 >= 0.0 => Some((j, EventKind::Onset)),
            Mode::Root {
                contact,
                release: true,
                ..
            } if s0 <= 0.0 => Some((contact, EventKind::Release)),
            _ => None,
        }
    }

    /// The remaining distance of a special mode to its target (onset or release), if any.
    fn remaining(&self, s0: f64) -> Option<f64> {
        match self.mode {
            Mode::Gap(_) | Mode::Root { release: true, .. } => Some(-s0),
            _ => None,
        }
    }

    /// Whether a step of a special mode toward its target is already the shortest allowed.
    fn at_special_floor(&self, s0: f64, hs: f64) -> bool {
        self.remaining(s0)
            .is_some_and(|rem| hs.abs() <= MIN_SPECIAL_FRACTION * rem.abs())
    }

    /// Step size for the next attempt in the current mode's independent variable.
    fn next_step_size(&mut self, s0: f64, t_lim: f64) -> Option<f64> {
        if let Some(rem) = self.remaining(s0) {
            // Go the whole way if the controller allows it, never a negligible fraction.
            let h = self.hs_special;
            let h = if h.abs() >= rem.abs() { rem } else { h };
            return Some(if h.abs() < MIN_SPECIAL_FRACTION * rem.abs() {
                MIN_SPECIAL_FRACTION * rem
            } else {
                h
            });
        }
        if self.mode != Mode::Time {
            return Some(self.hs_special);
        }
        let room = t_lim - self.t;
        let h = self.h.min(self.settings.max_step);
        if h < 4.0 * ulp(self.t) && h < room {
            return None;
        }
        Some(h.min(room))
    }

    /// The earliest of: the end time and the next scheduled gap closing.
    fn limit(&mut self) -> (f64, Option<usize>) {
        let t_end = self.t_stop();
        match self.next_closing() {
            Some(c) if c.t < t_end => (c.t, Some(c.contact)),
            _ => (t_end, None),
        }
    }

    /// After a rejected attempt of size `hs`: the next one is smaller than that attempt by the
    /// controller's factor. Shrinking only the proposed size would repeat the same attempt
    /// where it was cut shorter than the proposal (to a limit in time, or the whole way to the
    /// target of a change of variable) while the shrunk proposal still exceeds the cut.
    fn shrink(&mut self, err: f64, hs: f64) {
        let fac = controller::factor(err).min(1.0);
        match self.mode {
            Mode::Time => self.h = self.h.min(hs) * fac,
            _ if hs.abs() < self.hs_special.abs() => self.hs_special = hs * fac,
            _ => self.hs_special *= fac,
        }
    }

    /// Where stage `s` of the current integrated set starts in `k` (stages lie
    /// [`stage_stride`] apart).
    fn stage_offset(&self, s: usize) -> usize {
        s * stage_stride(2 * self.act.len() + 1)
    }

    /// Gathers the integrated grains into `y0 = [x.., v.., t]`.
    fn gather(&mut self) {
        let m = self.act.len();
        for (s, &g) in self.act.iter().enumerate() {
            self.y0[s] = self.x_ref[g];
            self.y0[m + s] = self.v[g];
        }
        self.y0[2 * m] = self.t;
    }

    /// One step attempt of size `hs` in the current mode; returns the error norm.
    fn attempt(&mut self, s0: f64, hs: f64) -> f64 {
        let m = self.act.len();
        let nc = 2 * m + 1;
        let ctx = stage_view!(self, self.mode);
        let ns = stage_stride(nc);
        let (y0, ys, k) = (&self.y0[..ns], &mut self.ys[..ns], &mut self.k);
        let key = (self.inputs, self.mode);
        let mut evaluated = tab::STAGES;
        let mut first = false;
        if self.first_stage != Some(key) {
            first = rhs(ctx, s0, y0, &mut k[..ns]);
            evaluated += 1;
            self.first_stage = Some(key);
        }
        self.dormant_force = stages(ctx, s0, hs, y0, ys, k, ns, 1..tab::STAGES + 1) || first;
        // Row STAGES of the tableau is the 8th-order solution (first same as last).
        self.y1[..nc].copy_from_slice(&ys[..nc]);
        if self.mode == Mode::Time {
            self.y1[2 * m] = s0 + hs;
        }
        self.counters.rhs_evals += evaluated as u64;
        self.counters.grain_stage_updates += (evaluated * m) as u64;
        // The stage workspace is free again: it takes the error estimate.
        row_sum(None, hs, tab::E5, &self.k, ns, &mut self.ys[..ns]);
        self.error_norm(nc)
    }

    /// Max norm of the plain 5th-order estimate (in `ys`, see `attempt`) over positions and
    /// velocities of the window's grains (and time, when time is integrated).
    fn error_norm(&self, nc: usize) -> f64 {
        let (rtol, atol) = (self.rtol, self.atol);
        let last = if self.mode == Mode::Time { nc - 1 } else { nc };
        let m = self.act.len();
        let ratio =
            |((e, a), b): ((&f64, &f64), &f64)| e.abs() / (atol + rtol * a.abs().max(b.abs()));
        let ratios = self.ys[..last]
            .iter()
            .zip(&self.y0[..last])
            .zip(&self.y1[..last]);
        if self.window {
            return nan_or_max(ratios.map(ratio));
        }
        // Without the window, grains outside it are integrated but do not steer the step size:
        // with it they are in exact free flight, and the step sizes are the same.
        let steers = |i: usize| i >= 2 * m || self.member[self.act[i % m]];
        nan_or_max(
            ratios
                .enumerate()
                .filter(|&(i, _)| steers(i))
                .map(|(_, r)| ratio(r)),
        )
    }

    /// The change of variable stays regular: the relative velocity of the special contact keeps
    /// its sign and stays away from zero during the step.
    fn mode_guard_ok(&self) -> bool {
        let Some(j) = self.mode.special_contact() else {
            return true;
        };
        let (dv0, dv1) = (
            self.relative_velocity(&self.y0, j),
            self.relative_velocity(&self.y1, j),
        );
        match self.mode {
            Mode::Gap(_) => dv0 > 0.0 && dv1 > 0.25 * dv0,
            Mode::Root {
                release: false,
                dv_ref,
                ..
            } => dv0 > 0.0 && dv1 > 0.25 * dv_ref,
            _ => dv0 < 0.0 && dv1 < 0.0,
        }
    }

    /// The ends of the continuous extension of the attempt `(s0, hs)` just made: rows 0-2 from
    /// the step's ends and its first and last stages, rows 3-6 zero (the cubic Hermite
    /// interpolant, exact at theta = 0 and 1). No stage is evaluated.
    fn ends(&mut self, s0: f64, hs: f64) {
        let nc = 2 * self.act.len() + 1;
        let last = self.stage_offset(tab::STAGES);
        let k = &self.k;
        for i in 0..nc {
            let f0 = self.y1[i] - self.y0[i];
            let (k0, k12) = (k[i], k[last + i]);
            self.coeffs[i] = f0;
            self.coeffs[nc + i] = hs * k0 - f0;
            self.coeffs[2 * nc + i] = 2.0 * f0 - hs * (k12 + k0);
        }
        if self.zero_rows != Some(nc) {
            self.coeffs[3 * nc..tab::DENSE_ROWS * nc].fill(0.0);
            self.zero_rows = Some(nc);
        }
        self.described = (s0, hs, self.mode);
        self.interior = false;
    }

    /// Completes the continuous extension of the attempt described by `ends`: three more
    /// stages and rows 3-6. Valid until the next attempt overwrites the stages (the first
    /// stage is kept until then, see `accept`). Called at most once per attempt.
    fn interior(&mut self) {
        if self.interior {
            return;
        }
        self.interior = true;
        let (s0, hs, mode) = self.described;
        let m = self.act.len();
        let nc = 2 * m + 1;
        let ctx = stage_view!(self, mode);
        let ns = stage_stride(nc);
        let (y0, ys, k) = (&self.y0[..ns], &mut self.ys[..ns], &mut self.k);
        let rows = tab::STAGES + 1..tab::STAGES_DENSE;
        self.dormant_force |= stages(ctx, s0, hs, y0, ys, k, ns, rows);
        let extra = tab::STAGES_DENSE - tab::STAGES - 1;
        self.counters.rhs_evals += extra as u64;
        self.counters.grain_stage_updates += (extra * m) as u64;
        self.zero_rows = None;
        // Each row is summed over whole blocks (`ns` components, no scalar tail): its padding
        // lanes spill into the start of the next row, which is written after it, and past the
        // last row into room nobody reads (the buffer holds `DENSE_ROWS` padded rows).
        for (r, row) in tab::D.iter().enumerate() {
            let out = &mut self.coeffs[(3 + r) * nc..(3 + r) * nc + ns];
            row_sum(None, hs, row, &self.k, ns, out);
        }
    }

    fn segment(&self, t1: f64, ncomp: usize) -> Segment<'_> {
        Segment {
            system: self.sys,
            t0: self.t,
            t1,
            time_linear: self.mode == Mode::Time,
            interp: Interpolant::Rk {
                y0: &self.y0[..ncomp],
                coeffs: &self.coeffs[..tab::DENSE_ROWS * ncomp],
                ncomp,
            },
            slot: &self.slot,
            integrated: &self.act,
            free: FreeFlight {
                x_ref: &self.x_ref,
                v: &self.v,
                t_ref: &self.t_ref,
            },
            events: &self.events,
            cover: Cover::All,
            interior: self.interior,
        }
    }

    fn step_segment(&self, t1: f64) -> Segment<'_> {
        self.segment(t1, 2 * self.act.len() + 1)
    }

    /// The contacts the event search looks at, in chain order: each contact of a grain of the
    /// window, except the special mode's own, the one the step was cut back to (`pending`) and
    /// dormant ones. Reads the list of [`Stepper::refresh_searched`], which the caller brings up
    /// to date.
    fn searched_contacts(&self, pending: Option<usize>, mut visit: impl FnMut(usize, EventKind)) {
        debug_assert_eq!(self.searched_shape, self.shape, "searched list out of date");
        let special = self.mode.special_contact();
        for &(j, kind) in &self.searched {
            if Some(j) != special && Some(j) != pending {
                visit(j, kind);
            }
        }
    }

    /// Rebuilds the list of [`Stepper::searched_contacts`] and the ends test's directions
    /// ([`Stepper::end_signs_now`]) if the window, the integrated set or a contact's state
    /// changed since they were built (they change only at events and window updates, so most
    /// steps reuse them).
    fn refresh_searched(&mut self) {
        if self.searched_shape == self.shape {
            return;
        }
        let mut list = std::mem::take(&mut self.searched);
        list.clear();
        let mut consider = |j: usize| match self.contacts[j] {
            Contact::Closed => list.push((j, EventKind::Release)),
            Contact::Open => list.push((j, EventKind::Onset)),
            Contact::Dormant => {}
        };
        for &g in self.act.iter().filter(|&&g| self.member[g]) {
            if g > 0 && !self.member[g - 1] {
                consider(g - 1);
            }
            if g + 1 < self.n {
                consider(g);
            }
        }
        self.searched = list;
        let signs = std::mem::take(&mut self.end_signs);
        self.end_signs = self.end_signs_now(signs);
        self.searched_shape = self.shape;
    }

    /// Contact `j`'s overlap over the step just attempted, which spans the time `h`, from the
    /// step's ends: positions, velocities and accelerations, as functions of the time across
    /// the step. Valid after [`Stepper::rule_out_by_ends`] for the attempt.
    fn overlap_jet(&self, j: usize, h: f64) -> EndJet {
        let ends = self.run_ends();
        let (sa, sb) = (self.slot[j], self.slot[j + 1]);
        if sa != NO_SLOT && sb != NO_SLOT {
            return EndJet::overlap(&ends, sa as usize, sb as usize, h);
        }
        let grain = |g: usize| match self.slot[g] {
            NO_SLOT => {
                let x0 = self.position_now(g);
                ([x0, x0 + self.v[g] * h], [self.v[g]; 2], [0.0; 2])
            }
            s => {
                let s = s as usize;
                let at = |q: &[&[f64]; 2]| [q[0][s], q[1][s]];
                (at(&ends.x), at(&ends.v), at(&ends.a))
            }
        };
        let (a, b) = (grain(j), grain(j + 1));
        EndJet {
            value: [a.0[0] - b.0[0], a.0[1] - b.0[1]],
            slope: [h * (a.1[0] - b.1[0]), h * (a.1[1] - b.1[1])],
            curvature: [h * h * (a.2[0] - b.2[0]), h * h * (a.2[1] - b.2[1])],
        }
    }

    /// The ends of the step just attempted, by slot: in a time step the accelerations are the
    /// first and last stages' `dv/dt`; otherwise those [`Stepper::rule_out_by_ends`] gathered.
    fn run_ends(&self) -> RunEnds<'_> {
        let m = self.act.len();
        let nc = 2 * m + 1;
        let last = &self.k[self.stage_offset(tab::STAGES)..][..nc];
        let a = match self.mode {
            Mode::Time => [&self.k[m..2 * m], &last[m..2 * m]],
            _ => [&self.end_acc[..m], &self.end_acc[m..2 * m]],
        };
        RunEnds {
            x: [&self.y0[..m], &self.y1[..m]],
            v: [&self.y0[m..2 * m], &self.y1[m..2 * m]],
            a,
        }
    }

    /// The ends test of every contact between two grains of the window next to each other in
    /// the integration (nearly all the contacts searched), in one pass: `ruled_out[s]` for the
    /// contact between slots `s` and `s + 1`, false where that is not such a contact. In a step
    /// whose variable is not time, it first gathers the accelerations at the ends
    /// ([`Stepper::push_end_accelerations`]); the searched list and the directions are
    /// refreshed first ([`Stepper::refresh_searched`]).
    fn rule_out_by_ends(&mut self, h: f64) {
        let m = self.act.len();
        if self.mode != Mode::Time {
            let mut acc = std::mem::take(&mut self.end_acc);
            acc.clear();
            for end in 0..2 {
                self.push_end_accelerations(end, &mut acc);
            }
            self.end_acc = acc;
        }
        self.refresh_searched();
        let signs = std::mem::take(&mut self.end_signs);
        let mut out = std::mem::take(&mut self.ruled_out);
        out.clear();
        out.resize(m.saturating_sub(1), false);
        let ends = self.run_ends();
        rule_out_run(&ends, h, &signs, &mut out);
        // The event search skips a weak crossing between two grains of the window: the rest of
        // its test, for the few the ends leave. (The special mode's contact and the one the
        // step was cut back to are screened too, though the search never visits them: their
        // verdicts go unread.)
        for (s, o) in out.iter_mut().enumerate() {
            if !*o && signs[s] != 0.0 {
                let overlap = EndJet::overlap(&ends, s, s + 1, h);
                *o = self.is_weak(self.act[s], weak_rate_bound(&overlap, h), h);
            }
        }
        self.end_signs = signs;
        self.ruled_out = out;
    }

    /// The direction ([`direction`]) in which the ends test screens each contact between slots
    /// `s` and `s + 1`, into `signs`: contacts between two grains of the window next to each
    /// other in the integration, zero elsewhere.
    fn end_signs_now(&self, mut signs: Vec<f64>) -> Vec<f64> {
        signs.clear();
        signs.extend(self.act.windows(2).map(|w| {
            let j = w[0];
            let screened = w[1] == j + 1 && self.both_members(j);
            match self.contacts[j] {
                Contact::Closed if screened => direction(EventKind::Release),
                Contact::Open if screened => direction(EventKind::Onset),
                _ => 0.0,
            }
        }));
        signs
    }

    /// Appends the accelerations of every integrated grain, in slot order, at the start
    /// (`end` 0) or the end (1) of the step just attempted, in a step whose variable is not
    /// time: the first or last stage's `dv/ds` over its `dt/ds`. Where `dt/ds` is zero
    /// (`sigma = 0` of a step in the root of an overlap, where that contact's force is zero
    /// too), from the forces of the grains' integrated neighbours.
    fn push_end_accelerations(&self, end: usize, acc: &mut Vec<f64>) {
        let m = self.act.len();
        let stage = &self.k[self.stage_offset(end * tab::STAGES)..][..2 * m + 1];
        let w = stage[2 * m];
        if w != 0.0 {
            acc.extend(stage[m..2 * m].iter().map(|a| a / w));
            return;
        }
        // `sigma = 0`: the force kernel on the positions at that end (a contact with a grain
        // outside the integration carries no force, as in the right-hand side).
        let y = if end == 0 { &self.y0 } else { &self.y1 };
        let from = acc.len();
        acc.resize(from + m, 0.0);
        self.sys.row_accelerations(
            self.pairs.contacts(m),
            self.pairs.inverse_masses(m),
            &y[..m],
            &mut acc[from..],
            None,
        );
    }

    /// The earliest contact event inside the attempted step, if any. Events at its very end
    /// belong to it and are applied on acceptance; `pending` is the contact the step was cut
    /// back to. A step whose independent variable is not time and whose end passed the next
    /// scheduled closing is cut back to it.
    ///
    /// Contacts whose crossing the step's ends rule out (`events::ends_rule_out`), or whose
    /// event would be weak and skipped, are not searched (that test is cheaper than the search
    /// on the interior, even where the interior is built), and the continuous extension's
    /// interior is built only when some contact is left to search on it.
    fn earliest_event(
        &mut self,
        pending: Option<usize>,
        t1: f64,
        limit: (f64, Option<usize>),
    ) -> Option<Found> {
        if !self.settings.switches.events {
            return None;
        }
        let h = t1 - self.t;
        let special = self.mode.special_contact();
        // The searched list is refreshed with the ends test's directions there.
        self.rule_out_by_ends(h);
        let mut suspects = std::mem::take(&mut self.suspects);
        suspects.clear();
        self.searched_contacts(pending, |j, kind| {
            let s = self.slot[j] as usize;
            if self.ruled_out.get(s).copied().unwrap_or(false) {
                return;
            }
            if self.end_signs.get(s).is_some_and(|&sign| sign != 0.0) {
                // Screened by `rule_out_by_ends` with this very test, ends and weakness, and
                // not ruled out.
                suspects.push(j);
                return;
            }
            let overlap = self.overlap_jet(j, h);
            // The event search skips a weak crossing between two grains of the window, and a
            // weak release.
            let skipped_if_weak = kind == EventKind::Release || self.both_members(j);
            let ruled_out = ends_rule_out(&overlap, direction(kind))
                || (skipped_if_weak && self.is_weak(j, weak_rate_bound(&overlap, h), h));
            if !ruled_out {
                suspects.push(j);
            }
        });
        let cut_to_limit = special.is_some() && t1 > limit.0;
        if suspects.is_empty() && !cut_to_limit {
            self.suspects = suspects;
            return None;
        }
        self.interior();
        let seg = self.step_segment(t1);
        let mut best: Option<Found> = None;
        for &j in &suspects {
            let kind = match self.contacts[j] {
                Contact::Closed => EventKind::Release,
                _ => EventKind::Onset,
            };
            let bound = best.map_or(1.0, |b| b.theta);
            let both = self.both_members(j);
            let crossing = if kind == EventKind::Onset && !both && seg.overlap(j, 0.0) > 0.0 {
                reapproach(&seg, j, bound)
            } else {
                find_crossing(&seg, j, kind, bound)
            };
            if let Some(theta) = crossing {
                // A weak crossing (see `is_weak`) between two grains of the window, or a weak
                // release, needs no step to end there: the force law stays exact through
                // θ(d) while both grains are integrated, and its kink is below the tolerance.
                let dv = seg.velocity(j, theta) - seg.velocity(j + 1, theta);
                let skip = (kind == EventKind::Release || both) && self.is_weak(j, dv, h);
                if !skip && theta < 1.0 - 1e-12 && best.is_none_or(|b| theta < b.theta) {
                    best = Some(Found {
                        contact: j,
                        kind,
                        theta,
                        flip: true,
                    });
                }
            }
        }
        if let (Some(special), true) = (special, cut_to_limit) {
            // The next scheduled closing, or the end of the run: a step whose independent
            // variable is not time cannot be sized to it, so it is cut back to end there.
            let (contact, flip) = limit.1.map_or((special, false), |c| (c, true));
            if !(flip && Some(contact) == pending) {
                let theta = seg.theta_at(limit.0);
                if best.is_none_or(|b| theta < b.theta) {
                    best = Some(Found {
                        contact,
                        kind: EventKind::Onset,
                        theta,
                        flip,
                    });
                }
            }
        }
        self.suspects = suspects;
        best
    }

    /// Switches to a change of variable for the event `f` found in a time step; false when the
    /// geometry does not allow it (then the step is cut back in time).
    fn try_treatment(&mut self, f: Found) -> bool {
        if !self.treat || self.treat_blocked == Some(f.contact) {
            return false;
        }
        let (j, d0, ok) = {
            let seg = self.step_segment(self.y1[2 * self.act.len()]);
            let j = f.contact;
            let rel = |th: f64| seg.velocity(j, th) - seg.velocity(j + 1, th);
            let sign = direction(f.kind);
            let monotone = (0..=EVENT_SAMPLES)
                .map(|i| f.theta * i as f64 / EVENT_SAMPLES as f64)
                .all(|th| sign * rel(th) > 0.0);
            let h = seg.t1() - seg.t0();
            (
                j,
                seg.overlap(j, 0.0),
                monotone && !self.is_weak(j, rel(f.theta), h),
            )
        };
        ok && self.enter_treatment(j, f.kind, d0)
    }

    /// Takes the next step toward the event `kind` of contact `j`, whose overlap is `d0` now,
    /// in the overlap (onset) or its root (release); false when the overlap is on the wrong
    /// side for that.
    fn enter_treatment(&mut self, j: usize, kind: EventKind, d0: f64) -> bool {
        match kind {
            EventKind::Onset if d0 < 0.0 => {
                self.mode = Mode::Gap(j);
                self.hs_special = -d0;
            }
            EventKind::Release if d0 > 0.0 => {
                self.mode = Mode::Root {
                    contact: j,
                    release: true,
                    dv_ref: 0.0,
                };
                // The whole way, unless the steps in sigma so far say it is too long.
                let dv = self.v[j] - self.v[j + 1];
                self.hs_special = -self.sigma.step(dv).map_or(d0.sqrt(), |h| h.min(d0.sqrt()));
            }
            _ => return false,
        }
        self.h_resume = (kind == EventKind::Release).then_some(self.h);
        self.pin(j);
        true
    }

    /// The first contact event of a searched contact, each overlap moving on with its present
    /// relative velocity (and, when `accelerated`, its present relative acceleration, see
    /// [`first_crossing`]): the time until it, the contact and the event; none when no
    /// contact moves toward its event.
    fn first_event(&mut self, accelerated: bool) -> Option<(f64, usize, EventKind)> {
        self.refresh_searched();
        let mut first: Option<(f64, usize, EventKind)> = None;
        self.searched_contacts(None, |j, kind| {
            let sign = direction(kind);
            let d = self.position_now(j) - self.position_now(j + 1);
            let dv = self.v[j] - self.v[j + 1];
            let da = if accelerated {
                self.acceleration_now(j) - self.acceleration_now(j + 1)
            } else {
                0.0
            };
            let ahead = first_crossing(sign * d, sign * dv, sign * da);
            if ahead < f64::INFINITY && first.is_none_or(|f| ahead < f.0) {
                first = Some((ahead, j, kind));
            }
        });
        first
    }

    /// The time until the first contact event, each moving on at its present relative
    /// velocity (infinite when none is moving toward its event).
    fn next_crossing_linear(&mut self) -> f64 {
        self.first_event(false).map_or(f64::INFINITY, |e| e.0)
    }

    /// Grain `g`'s acceleration now, from the force law at the present positions.
    fn acceleration_now(&self, g: usize) -> f64 {
        let force = |c: usize| {
            let d = self.position_now(c) - self.position_now(c + 1);
            self.sys.contact_force(c, d)
        };
        self.sys.net_acceleration(g, force)
    }

    /// Whether both grains of contact `j` are in the window.
    pub(super) fn both_members(&self, j: usize) -> bool {
        self.member[j] && self.member[j + 1]
    }

    /// A contact whose force over a step of the current size changes no velocity by more than
    /// the absolute tolerance gains nothing from a change of variable (its non-smoothness is
    /// below the error being controlled): its events are located plainly in time.
    fn is_weak(&self, j: usize, dv: f64, h: f64) -> bool {
        let d = dv.abs() * h;
        let m = self.sys.masses()[j].min(self.sys.masses()[j + 1]);
        self.sys.contact_force(j, d) * h / m < WEAK_FRACTION * self.atol
    }

    fn enter_root_after_onset(&mut self, j: usize) {
        let dv = self.v[j] - self.v[j + 1];
        if !self.treat || dv <= 0.0 || self.is_weak(j, dv, self.h) {
            return;
        }
        self.mode = Mode::Root {
            contact: j,
            release: false,
            dv_ref: dv,
        };
        // Before any step in sigma: the step that spans about the time step in time.
        self.hs_special = self.sigma.step(dv).unwrap_or_else(|| (dv * self.h).sqrt());
        self.pin(j);
    }

    fn pin(&mut self, j: usize) {
        self.unpin();
        self.pinned = Some(j);
        self.refresh(j);
        self.refresh(j + 1);
    }

    fn unpin(&mut self) {
        if let Some(j) = self.pinned.take() {
            self.refresh(j);
            self.refresh(j + 1);
        }
    }

    fn leave_special_mode(&mut self) {
        self.mode = Mode::Time;
        self.unpin();
    }

    /// Gives the change of variable up before it reached its event: the steps in time go on
    /// from the controller's present size.
    fn abandon_special_mode(&mut self) {
        self.h_resume = None;
        self.leave_special_mode();
    }

    /// Accepts the attempted step: the events that end it, the observer, the state update and
    /// the next mode.
    #[allow(clippy::too_many_arguments)]
    fn accept(
        &mut self,
        err: f64,
        s0: f64,
        hs: f64,
        t1: f64,
        pending: Option<Found>,
        limit: (f64, Option<usize>),
        observer: &mut dyn Observer,
    ) -> Option<StopReason> {
        self.counters.steps += 1;
        self.treat_blocked = None;
        let stepped_in_time = self.mode == Mode::Time;
        let m = self.act.len();
        let t0 = self.t;
        let reached = self.remaining(s0).is_some_and(|r| hs == r);
        let released = reached && matches!(self.mode, Mode::Root { release: true, .. });
        self.events.clear();
        let mut flips: [Option<(usize, EventKind)>; 3] = [None; 3];
        flips[0] = pending.filter(|f| f.flip).map(|f| (f.contact, f.kind));
        if reached {
            flips[1] = match self.mode {
                Mode::Gap(j) => Some((j, EventKind::Onset)),
                Mode::Root { contact, .. } => Some((contact, EventKind::Release)),
                Mode::Time => None,
            };
        }
        if let (Mode::Time, Some(j)) = (self.mode, limit.1) {
            if t1 == limit.0 {
                flips[2] = Some((j, EventKind::Onset));
            }
        }
        for &(contact, kind) in flips.iter().flatten() {
            self.events.push(ContactEvent {
                contact,
                kind,
                t: t1,
            });
        }
        let flow = observer.observe(&self.step_segment(t1));
        for (s, &g) in self.act.iter().enumerate() {
            self.x_ref[g] = self.y1[s];
            self.v[g] = self.y1[m + s];
            self.t_ref[g] = t1;
        }
        self.t = t1;
        self.inputs += 1;
        // First same as last: the last stage was evaluated at the new state. In time the
        // right-hand side does not depend on the time component, so it is the next step's
        // first stage as long as nothing else changes (any change bumps `inputs`). It moves
        // into place at the end (`reuse_last_stage`): until then the step's first stage may
        // still be needed for the interior of its continuous extension (the prediction).
        let last_stage = (self.mode == Mode::Time).then_some(self.inputs);
        let fac = controller::factor(err);
        let leave = match self.mode {
            Mode::Time => {
                // A step shortened to an event or a limit says nothing against the step size
                // the controller had proposed.
                self.h = if hs < self.h {
                    self.h.max(hs * fac)
                } else {
                    hs * fac
                };
                false
            }
            Mode::Root {
                release: false,
                contact,
                dv_ref,
            } => {
                // Leave sigma once the step has grown to what the controller accepts (the
                // onset's singularity is then resolved) or the approach slows down.
                self.hs_special = hs * fac;
                self.h = (t1 - t0) * fac;
                pending.is_some()
                    || err >= ROOT_LEAVE_ERROR
                    || self.v[contact] - self.v[contact + 1] < 0.5 * dv_ref
            }
            _ => {
                self.hs_special = hs * fac;
                self.h = (t1 - t0) * fac;
                reached || pending.is_some()
            }
        };
        if leave {
            self.leave_special_mode();
        }
        let mut stop = None;
        let no_flips = flips.iter().all(Option::is_none);
        for &(j, kind) in flips.iter().flatten() {
            if self.apply_flip(j, kind) {
                stop = Some(StopReason::LastContactOpened);
            }
        }
        let onset = flips
            .iter()
            .flatten()
            .find(|(_, kind)| *kind == EventKind::Onset);
        if let (Some(&(j, _)), true, Mode::Time) = (onset, self.treat, self.mode) {
            self.enter_root_after_onset(j);
        }
        if !stepped_in_time && self.mode == Mode::Time {
            // Back in time after a release: the contact is open, the motion as smooth as
            // before the release, so the steps resume at the size they had then. (Back in
            // time for another reason, the size saved is dropped.)
            if let (Some(h), true) = (self.h_resume.take(), released) {
                self.h = self
                    .h
                    .max(h.min(RESUME_REACH * self.next_crossing_linear()));
            }
        }
        if stepped_in_time && no_flips && self.treat && flow == Flow::Continue {
            self.predict_treatment(t0);
        }
        if let Some(inputs) = last_stage {
            self.reuse_last_stage(inputs);
        }
        // The observer asked to stop: that is the reason even when a physical stop falls in
        // the same step.
        if flow == Flow::Stop {
            return Some(StopReason::ObservableKnown);
        }
        if stop.is_some() {
            return stop;
        }
        self.disintegrated().then_some(StopReason::Disintegrated)
    }

    /// The last stage of the accepted time step becomes the next attempt's first stage, valid
    /// while the right-hand side's inputs stay at `inputs` (a change since the step, which also
    /// covers a change of the integrated set, leaves nothing to reuse).
    fn reuse_last_stage(&mut self, inputs: u64) {
        if self.inputs != inputs {
            return;
        }
        let nc = 2 * self.act.len() + 1;
        let last = self.stage_offset(tab::STAGES);
        self.k.copy_within(last..last + nc, 0);
        self.first_stage = Some((inputs, Mode::Time));
    }

    /// Applies the event `kind` of contact `j` at the current time, without a step, and shows
    /// it to the observer as a step of length zero: the state unchanged, the event at its end.
    /// Returns the stop it causes: `observable_known` if the observer asks (that is the reason
    /// even when the release is also the stop `last_contact_opened`).
    fn flip_now(
        &mut self,
        j: usize,
        kind: EventKind,
        observer: &mut dyn Observer,
    ) -> Option<StopReason> {
        let last = self.apply_flip(j, kind);
        self.gather();
        let nc = 2 * self.act.len() + 1;
        self.coeffs[..tab::DENSE_ROWS * nc].fill(0.0);
        self.zero_rows = Some(nc);
        self.interior = true;
        self.events.clear();
        self.events.push(ContactEvent {
            contact: j,
            kind,
            t: self.t,
        });
        if observer.observe(&self.step_segment(self.t)) == Flow::Stop {
            return Some(StopReason::ObservableKnown);
        }
        last.then_some(StopReason::LastContactOpened)
    }

    /// No grain is integrated: advance in exact free flight to the next closing or the end.
    fn coast_step(
        &mut self,
        limit: (f64, Option<usize>),
        observer: &mut dyn Observer,
    ) -> Option<StopReason> {
        let (t1, closing) = self.coast(limit);
        self.y0[0] = self.t;
        self.coeffs[..tab::DENSE_ROWS].fill(0.0);
        self.coeffs[0] = t1 - self.t;
        self.interior = true;
        let flow = observer.observe(&self.segment(t1, 1));
        self.counters.steps += 1;
        self.t = t1;
        self.inputs += 1;
        if let Some(j) = closing {
            self.apply_flip(j, EventKind::Onset);
            if self.treat {
                self.enter_root_after_onset(j);
            }
        }
        if self.disintegrated() {
            return Some(StopReason::Disintegrated);
        }
        (flow == Flow::Stop).then_some(StopReason::ObservableKnown)
    }
}

/// The largest of `ratios` (0 for none), or NaN if any is NaN: a failed stage must reject the
/// step. The maximum and the NaN test are separate passes of one loop, so that it vectorizes.
fn nan_or_max(ratios: impl Iterator<Item = f64>) -> f64 {
    let (worst, nan) = ratios.fold((0.0f64, false), |(w, nan), r| (w.max(r), nan | r.is_nan()));
    if nan {
        f64::NAN
    } else {
        worst
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrate::Until;

    /// A rejected attempt cut shorter than the proposed size (here: the whole way to the
    /// target of a step in the overlap) is followed by a smaller one, not by the same attempt
    /// again, however large the proposal was.
    #[test]
    fn a_rejected_attempt_is_followed_by_a_smaller_one() {
        let system = match System::new(vec![1.0, 0.5], vec![1.0], 2.5) {
            Ok(s) => s,
            Err(e) => panic!("{e}"),
        };
        let initial = State {
            t: 0.0,
            x: vec![0.0, 2.5],
            v: vec![1.0, 0.0],
        };
        let settings = Settings::dop853(1e-10, Until::Time(10.0));
        let mut stepper = match Stepper::new(&system, &initial, &settings) {
            Ok(s) => s,
            Err(e) => panic!("{e}"),
        };
        let s0 = -1e-4;
        stepper.mode = Mode::Gap(0);
        stepper.hs_special = 3e-4;
        for _ in 0..3 {
            let hs = stepper.next_step_size(s0, 10.0).unwrap_or(f64::NAN);
            stepper.shrink(1.1, hs);
            let next = stepper.next_step_size(s0, 10.0).unwrap_or(f64::NAN);
            assert!(next < hs, "attempt {hs} followed by {next}");
        }
        stepper.mode = Mode::Time;
        stepper.h = 0.5;
        let hs = stepper.next_step_size(0.0, 0.1).unwrap_or(f64::NAN);
        assert_eq!(hs, 0.1, "the step is cut to the limit");
        stepper.shrink(1.1, hs);
        let next = stepper.next_step_size(0.0, 0.1).unwrap_or(f64::NAN);
        assert!(next < hs, "attempt {hs} followed by {next}");
    }
}
