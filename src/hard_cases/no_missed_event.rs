//! The no-missed-event check of a hard case: its watch ([`Watch`]), the capped run and the
//! comparison of the two runs' events ([`check_events`]).
//!
//! The reference is the same scene with the maximum step at most 1/[`CAP_DIVISOR`] of the
//! shortest contact duration: the two-body closed form (`compress-time`,
//! [`crate::bca::residence_time`], twice: compression and decompression) over every contact of
//! the chain, at the largest approach speed seen at any step end of the run. The cap holds for
//! every step, also those in the overlap or its root (`Settings::max_step`), and the capped run
//! is checked to keep it. A run whose steps are all already that short is itself such a run (the
//! cap never binds, so the capped run is the same run); otherwise the capped run is made and
//! compared.
//!
//! Events are compared contact by contact, in order, as *physical* events: a crossing whose
//! relative speed is not a normal double (below 2.2e-308; measured: about 1e-321) is the
//! round-off of the precursor that runs ahead of the pulse, below the resolution of `f64`, and
//! differs between any two step sequences; it is counted apart. The wake of a decorated chain
//! is chaotic: two runs that differ by round-off separate (their event times drift apart,
//! 1e-6 by t = 77 for r = 0.02). So the comparison runs to the *separation time*, the first
//! event of the same contact and kind whose times differ by more than [`AGREE`]; before it
//! every event of either run has its partner in the other, and a missed event (an event of one
//! run whose contact sequence is the other's shifted by one or two events, or any other
//! mismatch) fails. Where the runs never separate this is the equality of the two runs' event counts.
//!
//! A run under a wall-time budget (N = 10^5 in the bench) is compared to a capped run to the
//! time it reached, under the same budget, up to the earlier of the two end times (the *cut*).
//!
//! The capped run watches its own events against the run's as it goes, and stops
//! [`SEPARATION_TAIL`] after the first separation it sees (at the end of that step, or with
//! clusters of that synchronisation interval): nothing after the separation is compared, and
//! the tail gives each contact the next events that the check of shifted sequences reads. The
//! cut is then the time the capped run reached.

use super::HardCaseError;
use crate::bca::residence_time;
use crate::budget::{StopCause, Watchdog};
use crate::integrate::{integrate, EventKind, Flow, Observer, Run, Segment, Settings, Until};
use crate::scene::Scene;
use serde::Serialize;
use std::time::Duration;

/// The capped run's maximum step is the shortest contact duration over this.
pub const CAP_DIVISOR: f64 = 20.0;
/// Event times of two runs that still follow the same trajectory agree to this (measured
/// before separation: about 1e-11).
pub const AGREE: f64 = 1e-6;
/// The memory limit of a run under a wall-time limit (bytes).
pub const MEMORY_LIMIT: u64 = 4 << 30;

/// What the comparison needs from a run: physical events per contact, the round-off crossings,
/// the largest approach speed and the longest integrated step; and a wall-time budget.
#[derive(Debug, Clone)]
pub struct Watch {
    #[doc(hidden)]
    pub per_contact: Vec<Vec<(f64, EventKind)>>,
    round_off: usize,
    max_approach: f64,
    longest_step: f64,
    /// Highest grain integrated so far (the scan for approach speeds stops a little beyond).
    front: usize,
    budget: Watchdog,
    /// For a capped run: the run's events it is compared with (see [`Watch::against`]).
    reference: Option<Vec<Vec<(f64, EventKind)>>>,
    /// The earliest time at which an event of the same contact and kind was seen more than
    /// [`AGREE`] away from the reference's.
    separated: Option<f64>,
    /// Whether this watch stopped the run [`SEPARATION_TAIL`] after the separation.
    stopped_at_tail: bool,
}

/// A capped run stops this long (rescaled time) after its events separated from the run's:
/// the comparison ends at the separation, and the tail leaves each contact's next events for
/// the check of shifted sequences.
pub const SEPARATION_TAIL: f64 = 20.0;

impl Watch {
    /// A watch of a chain of `grains` grains under `budget`.
    pub fn new(grains: usize, budget: Watchdog) -> Self {
        Watch {
            per_contact: vec![Vec::new(); grains.saturating_sub(1)],
            round_off: 0,
            max_approach: 0.0,
            longest_step: 0.0,
            front: 0,
            budget,
            reference: None,
            separated: None,
            stopped_at_tail: false,
        }
    }

    /// A watch for the capped run compared with `run`: it stops the run [`SEPARATION_TAIL`]
    /// after the events separated (the chaotic wake makes everything later incomparable).
    pub fn against(run: &Watch, budget: Watchdog) -> Self {
        Watch {
            reference: Some(run.per_contact.clone()),
            ..Watch::new(run.per_contact.len() + 1, budget)
        }
    }

    /// Whether the run stopped after its events separated from the reference's.
    pub fn stopped_after_separation(&self) -> bool {
        self.stopped_at_tail
    }
    /// Physical contact events seen.
    pub fn physical(&self) -> usize {
        self.per_contact.iter().map(Vec::len).sum()
    }
    /// Round-off crossings seen (relative speed not a normal double).
    pub fn round_off(&self) -> usize {
        self.round_off
    }
    /// The largest approach speed of neighbours at any step end where a grain was integrated.
    pub fn max_approach(&self) -> f64 {
        self.max_approach
    }
    /// The longest step in which a grain was integrated.
    pub fn longest_step(&self) -> f64 {
        self.longest_step
    }
    /// Why the budget stopped the run, if it did.
    pub fn stopped(&self) -> Option<StopCause> {
        self.budget.stopped
    }
}

impl Observer for Watch {
    fn observe(&mut self, s: &Segment<'_>) -> Flow {
        for e in s.events() {
            let dv = s.velocity(e.contact, 1.0) - s.velocity(e.contact + 1, 1.0);
            match self.per_contact.get_mut(e.contact) {
                Some(list) if dv.abs() >= f64::MIN_POSITIVE => {
                    list.push((e.t, e.kind));
                    let theirs = self
                        .reference
                        .as_ref()
                        .and_then(|r| r[e.contact].get(list.len() - 1));
                    if let Some(&(t, kind)) = theirs {
                        if kind == e.kind && (t - e.t).abs() > AGREE {
                            let at = t.min(e.t);
                            self.separated = Some(self.separated.map_or(at, |s| s.min(at)));
                        }
                    }
                }
                _ => self.round_off += 1,
            }
        }
        let n = s.len();
        if n >= 2 {
            let reach = (self.front + 8).min(n - 1);
            let mut any = false;
            for g in 0..=reach {
                if s.is_integrated(g) {
                    any = true;
                    self.front = self.front.max(g);
                }
            }
            if any {
                self.longest_step = self.longest_step.max(s.t1() - s.t0());
                for j in (0..reach).filter(|&j| s.covers(j) && s.covers(j + 1)) {
                    self.max_approach = self
                        .max_approach
                        .max(s.velocity(j, 1.0) - s.velocity(j + 1, 1.0));
                }
            }
        }
        if self.budget.exceeded() {
            Flow::Stop
        } else if self.separated.is_some_and(|t| s.t0() > t + SEPARATION_TAIL) {
            self.stopped_at_tail = true;
            Flow::Stop
        } else {
            Flow::Continue
        }
    }

    /// Events and approach speeds are read from the grains a segment covers.
    fn coupled_from(&self) -> usize {
        usize::MAX
    }
}

/// The shortest two-body contact duration (compression and decompression) over the chain's
/// contacts at approach speed `v`.
///
/// # Errors
/// [`HardCaseError::Bca`] for a speed or contact outside the closed form's domain.
pub fn shortest_contact(scene: &Scene, v: f64) -> Result<f64, HardCaseError> {
    let sys = scene.system();
    let m = sys.masses();
    let mut shortest = f64::INFINITY;
    for j in 0..m.len().saturating_sub(1) {
        let mu = m[j] * m[j + 1] / (m[j] + m[j + 1]);
        let t = 2.0 * residence_time(sys.stiffnesses()[j], mu, sys.exponent(), v)?;
        shortest = shortest.min(t);
    }
    Ok(shortest)
}

/// Runs `scene` with `settings`, watched, under `budget`.
///
/// # Errors
/// [`HardCaseError::Integrate`] for invalid settings.
pub fn run_watched(
    scene: &Scene,
    settings: &Settings,
    budget: Watchdog,
) -> Result<(Run, Watch), HardCaseError> {
    let mut watch = Watch::new(scene.system().len(), budget);
    let run = integrate(scene.system(), scene.initial(), settings, &mut watch)?;
    Ok((run, watch))
}

/// How two runs' events agree.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Agreement {
    /// The separation time, or the cut if the runs did not separate before it (infinity: the
    /// runs never separate).
    pub horizon: f64,
    /// Events of the first run before the horizon (each with its partner in the other).
    pub matched: usize,
}

/// Compares the physical events of two runs contact by contact (see the module doc), up to
/// `cut` (infinity: the whole runs; otherwise the earlier end time of two stopped runs).
///
/// # Errors
/// A description of the first missed event before the separation time.
pub fn compare(a: &Watch, b: &Watch, cut: f64) -> Result<Agreement, String> {
    let same = |x: (f64, EventKind), y: (f64, EventKind)| x.1 == y.1 && (x.0 - y.0).abs() <= AGREE;
    // The first mismatch of each contact: (time, is a separation, what).
    let mut first: Vec<(f64, bool, String)> = Vec::new();
    for (j, (la, lb)) in a.per_contact.iter().zip(&b.per_contact).enumerate() {
        let k = (0..la.len().min(lb.len()))
            .find(|&k| !same(la[k], lb[k]))
            .unwrap_or(la.len().min(lb.len()));
        match (la.get(k), lb.get(k)) {
            (None, None) => {}
            (Some(&x), Some(&y)) => {
                let shifted = (1..=2).any(|s| {
                    lb.get(k + s).is_some_and(|&z| same(x, z))
                        || la.get(k + s).is_some_and(|&z| same(y, z))
                });
                let separation = x.1 == y.1 && !shifted;
                let what = format!("contact {j}, event {k}: run {x:?}, capped run {y:?}");
                first.push((x.0.min(y.0), separation, what));
            }
            (Some(&x), None) => first.push((x.0, false, format!("contact {j}: only run {x:?}"))),
            (None, Some(&y)) => {
                first.push((y.0, false, format!("contact {j}: only capped run {y:?}")))
            }
        }
    }
    // Past the cut (within AGREE of it), a mismatch is the end of one run, not a missed event.
    let earliest = first
        .iter()
        .filter(|m| m.0 < cut - AGREE)
        .min_by(|p, q| p.0.total_cmp(&q.0));
    let horizon = match earliest {
        None => cut,
        Some((t, true, _)) => *t,
        Some((_, false, what)) => return Err(format!("missed event before separation: {what}")),
    };
    let matched = a
        .per_contact
        .iter()
        .map(|l| l.iter().filter(|e| e.0 < horizon).count())
        .sum();
    Ok(Agreement { horizon, matched })
}

/// The capped run of the no-missed-event check and how it compared.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CappedRun {
    /// Its stop reason.
    pub stop: String,
    /// The budget that stopped it, if one did.
    pub stopped: Option<String>,
    /// The time it reached.
    pub t_reached: f64,
    /// Its accepted steps.
    pub steps: u64,
    /// Its longest step with an integrated grain.
    pub longest_step: f64,
    /// Its physical events.
    pub physical_events: usize,
    /// Its round-off crossings.
    pub round_off: usize,
    /// Where the events were compared to: the separation time or the cut (`None`: the whole
    /// runs, which never separate).
    pub agree_until: Option<f64>,
    /// Events of the run matched one to one before `agree_until`.
    pub matched: usize,
    /// The first missed event, if any.
    pub missed: Option<String>,
}

/// The no-missed-event check of one run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EventCheck {
    /// The largest approach speed seen (the contact durations are taken at max(this, 1)).
    pub max_approach: f64,
    /// The shortest contact duration at that speed.
    pub shortest_contact: f64,
    /// The capped run's maximum step: `shortest_contact / CAP_DIVISOR`.
    pub cap: f64,
    /// The run's longest step with an integrated grain.
    pub longest_step: f64,
    /// The run's physical events.
    pub physical_events: usize,
    /// The run's round-off crossings.
    pub round_off: usize,
    /// The capped run (`None`: every step of the run was already <= cap: it is its own capped
    /// run).
    pub capped: Option<CappedRun>,
    /// The run's stop reason (what the capped run must repeat, unless a budget stopped either).
    pub stop: String,
    /// The run was stopped by its budget.
    pub budget_stopped: bool,
}

impl EventCheck {
    /// `Ok` when no event was missed; otherwise why not.
    ///
    /// # Errors
    /// The reason the check fails: a capped step longer than the cap, a failed or different
    /// stop of the capped run, a missed event, or different event counts of runs that never
    /// separate.
    pub fn verdict(&self) -> Result<(), String> {
        let Some(c) = &self.capped else {
            return Ok(());
        };
        // The step length t1 - t0 carries the round-off of t1.
        if c.longest_step > self.cap + 1e-12 {
            return Err(format!(
                "the capped run took a step of {:e} > {:e}",
                c.longest_step, self.cap
            ));
        }
        if !self.budget_stopped && c.stopped.is_none() && c.stop != self.stop {
            return Err(format!(
                "the capped run stopped with {}, the run with {}",
                c.stop, self.stop
            ));
        }
        if ["step_underflow", "step_budget", "event_stall"].contains(&c.stop.as_str()) {
            return Err(format!("the capped run failed: {}", c.stop));
        }
        if let Some(m) = &c.missed {
            return Err(m.clone());
        }
        if c.agree_until.is_none() && c.physical_events != self.physical_events {
            return Err(format!(
                "event counts: run {}, capped run {}",
                self.physical_events, c.physical_events
            ));
        }
        Ok(())
    }
}

/// The no-missed-event check of `run` (watched by `watch`, made with `settings`): makes the
/// capped run where the run's longest step exceeds the cap, under a budget of `budget` if the
/// run had one, and compares the events.
///
/// # Errors
/// [`HardCaseError`] for a contact outside the closed form's domain or invalid settings.
pub fn check_events(
    scene: &Scene,
    settings: &Settings,
    run: &Run,
    watch: &Watch,
    budget: Option<Duration>,
) -> Result<EventCheck, HardCaseError> {
    let shortest = shortest_contact(scene, watch.max_approach.max(1.0))?;
    let cap = shortest / CAP_DIVISOR;
    let budget_stopped = watch.stopped().is_some();
    let mut check = EventCheck {
        max_approach: watch.max_approach,
        shortest_contact: shortest,
        cap,
        longest_step: watch.longest_step,
        physical_events: watch.physical(),
        round_off: watch.round_off,
        capped: None,
        stop: run.stop.name().to_string(),
        budget_stopped,
    };
    if watch.longest_step <= cap {
        return Ok(check);
    }
    let mut capped = settings.clone();
    capped.max_step = cap;
    if budget_stopped {
        capped.until = Until::Time(run.state.t);
    }
    let budget = super::watchdog(budget);
    let mut wb = Watch::against(watch, budget);
    let b = integrate(scene.system(), scene.initial(), &capped, &mut wb)?;
    let cut = if budget_stopped || wb.stopped().is_some() || wb.stopped_after_separation() {
        run.state.t.min(b.state.t)
    } else {
        f64::INFINITY
    };
    let (agree_until, matched, missed) = match compare(watch, &wb, cut) {
        Ok(a) => (a.horizon.is_finite().then_some(a.horizon), a.matched, None),
        Err(e) => (None, 0, Some(e)),
    };
    check.capped = Some(CappedRun {
        stop: b.stop.name().to_string(),
        stopped: wb.stopped().map(|c| c.name().to_string()).or_else(|| {
            wb.stopped_after_separation()
                .then(|| format!("stopped {SEPARATION_TAIL} time units after the separation"))
        }),
        t_reached: b.state.t,
        steps: b.counters.steps,
        longest_step: wb.longest_step,
        physical_events: wb.physical(),
        round_off: wb.round_off,
        agree_until,
        matched,
        missed,
    });
    Ok(check)
}
