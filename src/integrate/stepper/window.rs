//! The exact active window: contact states, the integrated set, free flight and the schedule of
//! gap closings between grains in free flight.

use super::{Contact, Stepper};
use crate::integrate::dense::{ContactEvent, EventKind, NO_SLOT};
use crate::integrate::Until;
use crate::numerics::ulp;
use std::cmp::Reverse;

/// A scheduled closing of a gap between two grains in free flight.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Closing {
    pub t: f64,
    pub contact: usize,
    /// The grains' activity generations when scheduled (stale entries are skipped).
    pub gen: (u64, u64),
}
impl Eq for Closing {}
impl PartialOrd for Closing {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Closing {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.t
            .total_cmp(&other.t)
            .then(self.contact.cmp(&other.contact))
    }
}

impl Stepper<'_> {
    /// Initial contact states: compressed (or touching and approaching) contacts are closed; the
    /// trailing block of touching contacts between grains at rest is dormant (ahead of the
    /// pulse); everything else is open.
    pub(super) fn classify_contacts(&mut self) -> Option<usize> {
        let nc = self.contacts.len();
        let at_rest_touching =
            |s: &Self, j: usize| s.x_ref[j] == s.x_ref[j + 1] && s.v[j] == 0.0 && s.v[j + 1] == 0.0;
        let mut front = nc;
        while front > 0 && at_rest_touching(self, front - 1) {
            front -= 1;
        }
        self.front = front;
        let mut first_onset = None;
        for j in 0..nc {
            let d = self.x_ref[j] - self.x_ref[j + 1];
            let c = if j >= front {
                Contact::Dormant
            } else if self.compressed(j) {
                if d == 0.0 && first_onset.is_none() {
                    first_onset = Some(j);
                }
                Contact::Closed
            } else {
                Contact::Open
            };
            if c == Contact::Closed {
                self.closed += 1;
            }
            self.contacts[j] = c;
        }
        self.shape += 1;
        for g in 0..self.n {
            self.refresh(g);
        }
        for j in 0..nc {
            self.schedule(j);
        }
        first_onset
    }

    /// The first dormant contact wakes when its grains are no longer both at rest and touching:
    /// ahead of the pulse, a grain joins the integrated set when the grain behind it moves.
    pub(super) fn promote_front(&mut self) {
        let j = self.front;
        if j >= self.contacts.len() {
            return;
        }
        let d = self.position_now(j) - self.position_now(j + 1);
        let dv = self.v[j] - self.v[j + 1];
        if d > 0.0 || (d == 0.0 && dv > 0.0) {
            self.wake_front(Contact::Closed);
        } else if d < 0.0 || dv < 0.0 {
            self.wake_front(Contact::Open);
        }
    }

    /// An attempt whose stages met a non-zero force across the first dormant contact is not
    /// exact (the grain ahead did not feel it): that contact wakes, closed, and the attempt is
    /// redone (counted as rejected). Dormant grains thus feel exactly zero force in every
    /// accepted step, whatever the exponent: for n < 2 the precursor ahead of the pulse does
    /// not fall below round-off within one grain.
    pub(super) fn redo_with_front_awake(&mut self) -> bool {
        if !std::mem::take(&mut self.dormant_force) {
            return false;
        }
        self.counters.rejected_steps += 1;
        self.wake_front(Contact::Closed);
        true
    }

    /// The first dormant contact takes the state `c`; the grain ahead of it joins.
    fn wake_front(&mut self, c: Contact) {
        self.inputs += 1;
        let j = self.front;
        self.contacts[j] = c;
        self.shape += 1;
        if c == Contact::Closed {
            self.closed += 1;
        }
        self.front += 1;
        if !self.window && self.slot[j + 1] == NO_SLOT {
            self.set_integrated(j + 1, true);
        }
        self.refresh(j);
        self.refresh(j + 1);
        self.schedule(j);
    }

    /// Whether grain `g` belongs to the window: one of its contacts is closed, or it takes part
    /// in a change of variable. Without event location there is no window: every grain belongs.
    fn wants_active(&self, g: usize) -> bool {
        if !self.settings.switches.events {
            return true;
        }
        let closed = |j: usize| self.contacts.get(j) == Some(&Contact::Closed);
        let pinned = self.pinned.is_some_and(|j| g == j || g == j + 1);
        pinned || (g > 0 && closed(g - 1)) || closed(g)
    }

    /// Puts grain `g` into or out of the window as its contacts require; with
    /// [`crate::integrate::Switches::active_window`] also into or out of the integrated set.
    pub(super) fn refresh(&mut self, g: usize) {
        let want = self.wants_active(g);
        if want == self.member[g] {
            return;
        }
        self.member[g] = want;
        self.shape += 1;
        self.gen[g] += 1;
        if self.window {
            self.set_integrated(g, want);
        }
        if !want {
            if g > 0 {
                self.schedule(g - 1);
            }
            if g + 1 < self.n {
                self.schedule(g);
            }
        }
    }

    /// Inserts grain `g` into the integrated set (`true`) or removes it; the slots follow.
    pub(super) fn set_integrated(&mut self, g: usize, integrated: bool) {
        self.inputs += 1;
        self.shape += 1;
        let at = self.act.partition_point(|&a| a < g);
        if integrated {
            self.x_ref[g] = self.position_now(g);
            self.t_ref[g] = self.t;
            self.act.insert(at, g);
        } else {
            self.act.remove(at);
            self.slot[g] = NO_SLOT;
        }
        for s in at..self.act.len() {
            self.slot[self.act[s]] = s as u32;
        }
        self.pairs.update(self.sys, &self.act, at);
    }

    /// Schedules the exact closing time of the gap of contact `j` if both grains are outside the
    /// window (in free flight) and approach each other.
    pub(super) fn schedule(&mut self, j: usize) {
        if !self.settings.switches.events || self.contacts[j] != Contact::Open {
            return;
        }
        let (a, b) = (j, j + 1);
        if self.member[a] || self.member[b] || self.v[a] <= self.v[b] {
            return;
        }
        // x_a(t) - x_b(t) = 0 with x = x_ref + v (t - t_ref).
        let ca = self.x_ref[a] - self.v[a] * self.t_ref[a];
        let cb = self.x_ref[b] - self.v[b] * self.t_ref[b];
        let t = ((cb - ca) / (self.v[a] - self.v[b])).max(self.t);
        self.closings.push(Reverse(Closing {
            t,
            contact: j,
            gen: (self.gen[a], self.gen[b]),
        }));
    }

    /// The next valid scheduled closing (stale entries are dropped).
    pub(super) fn next_closing(&mut self) -> Option<Closing> {
        while let Some(&Reverse(c)) = self.closings.peek() {
            let (a, b) = (c.contact, c.contact + 1);
            let valid = self.contacts[c.contact] == Contact::Open
                && self.gen[a] == c.gen.0
                && self.gen[b] == c.gen.1
                && !self.member[a]
                && !self.member[b];
            if valid {
                return Some(c);
            }
            self.closings.pop();
        }
        None
    }

    /// Flips contact `j` and updates the window; true when this is the stop
    /// `last_contact_opened`.
    pub(super) fn apply_flip(&mut self, j: usize, kind: EventKind) -> bool {
        self.counters.events += 1;
        let before = self.contacts[j];
        let after = match kind {
            EventKind::Onset => Contact::Closed,
            EventKind::Release => Contact::Open,
        };
        if before == after {
            return false;
        }
        if before == Contact::Closed {
            self.closed -= 1;
        }
        if after == Contact::Closed {
            self.closed += 1;
        }
        self.contacts[j] = after;
        self.shape += 1;
        if after == Contact::Open {
            // A weak onset skipped earlier left a neighbouring contact open while it overlaps:
            // close it now, so that no grain goes into free flight while it touches another.
            for k in [j.wrapping_sub(1), j + 1] {
                if k < self.contacts.len() && self.overlapping_open(k) {
                    self.contacts[k] = Contact::Closed;
                    self.shape += 1;
                    self.closed += 1;
                    self.counters.events += 1;
                    // Both grains of the contact join the window (one of them may be neither
                    // `j` nor `j + 1`).
                    self.refresh(k);
                    self.refresh(k + 1);
                }
            }
        }
        self.refresh(j);
        self.refresh(j + 1);
        self.schedule(j);
        kind == EventKind::Release
            && j + 2 == self.n
            && self.settings.until == Until::LastContactOpened
    }

    fn overlapping_open(&self, k: usize) -> bool {
        self.contacts[k] == Contact::Open && self.compressed(k)
    }

    /// Whether contact `j` is compressed now: a positive overlap, or touching and approaching.
    /// A positive overlap of separating grains that is round-off counts as open: one that the
    /// separation ends within the time resolution `4 ulp(t)`, or one within `4 ulp` of the
    /// positions. That is what a release located at this time leaves (of this contact, or of
    /// its neighbour releasing in the same step, or in a run started from such a state);
    /// closing it would only release it again at once.
    fn compressed(&self, j: usize) -> bool {
        let (xa, xb) = (self.position_now(j), self.position_now(j + 1));
        let d = xa - xb;
        let dv = self.v[j] - self.v[j + 1];
        if d > 0.0 && dv < 0.0 {
            let round_off = (-dv * 4.0 * ulp(self.t)).max(4.0 * ulp(xa.abs().max(xb.abs())));
            return d > round_off;
        }
        d > 0.0 || (d == 0.0 && dv > 0.0)
    }

    /// All contacts open and velocities non-decreasing along the chain: no collision can follow.
    pub(super) fn disintegrated(&self) -> bool {
        self.settings.until == Until::Disintegrated
            && self.closed == 0
            && self.front >= self.contacts.len()
            && self.v.windows(2).all(|w| w[0] <= w[1])
    }

    /// No grain is integrated: advance in exact free flight to the next closing or the end.
    pub(super) fn coast(&mut self, limit: (f64, Option<usize>)) -> (f64, Option<usize>) {
        self.events.clear();
        if let Some(j) = limit.1 {
            self.events.push(ContactEvent {
                contact: j,
                kind: EventKind::Onset,
                t: limit.0,
            });
        }
        limit
    }
}
