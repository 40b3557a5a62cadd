//! Requests from outside the arithmetic to end a run early: a wall-clock deadline and an
//! interruption flag (set by a signal handler, say).
//!
//! The run loops ask [`Halt::reached`] once per step attempt, before the attempt, where the
//! state of every integrated grain is known; with clusters, the sub-runs ask it and the run
//! ends at the last synchronisation point. The flag is one relaxed atomic load; the clock is
//! read only every [`CLOCK_EVERY`] attempts, so that the check costs nothing measurable even
//! on a three-grain chain, whose steps take about a microsecond.

use super::StopReason;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

/// The clock is read on every attempt count divisible by this (a step attempt takes at least
/// about a microsecond, so a deadline is overrun by well under a millisecond).
pub const CLOCK_EVERY: u64 = 64;

/// When a run must end whatever it has reached. The default never halts.
#[derive(Debug, Clone, Default)]
pub struct Halt {
    /// Set (by anyone holding a clone) to end the run with `interrupted`.
    pub interrupt: Option<Arc<AtomicBool>>,
    /// Reaching it ends the run with `wall_budget`.
    pub deadline: Option<Instant>,
}

impl Halt {
    /// The stop due before step attempt number `attempts` (counted from 0 in each run), if any.
    #[inline]
    pub fn reached(&self, attempts: u64) -> Option<StopReason> {
        if let Some(flag) = &self.interrupt {
            if flag.load(Ordering::Relaxed) {
                return Some(StopReason::Interrupted);
            }
        }
        match self.deadline {
            Some(deadline) if attempts % CLOCK_EVERY == 0 && Instant::now() >= deadline => {
                Some(StopReason::WallBudget)
            }
            _ => None,
        }
    }
}

/// Two halts are equal when they share the same flag (or both have none) and deadline.
impl PartialEq for Halt {
    fn eq(&self, other: &Halt) -> bool {
        let same_flag = match (&self.interrupt, &other.interrupt) {
            (Some(a), Some(b)) => Arc::ptr_eq(a, b),
            (None, None) => true,
            _ => false,
        };
        same_flag && self.deadline == other.deadline
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn the_default_never_halts() {
        assert_eq!(Halt::default().reached(0), None);
    }

    #[test]
    fn a_set_flag_halts_at_once_and_a_past_deadline_at_the_next_clock_reading() {
        let flag = Arc::new(AtomicBool::new(false));
        let halt = Halt {
            interrupt: Some(flag.clone()),
            deadline: Some(Instant::now() - Duration::from_millis(1)),
        };
        assert_eq!(halt.reached(1), None, "the clock is not read at attempt 1");
        assert_eq!(halt.reached(CLOCK_EVERY), Some(StopReason::WallBudget));
        flag.store(true, Ordering::Relaxed);
        assert_eq!(halt.reached(1), Some(StopReason::Interrupted));
    }
}
