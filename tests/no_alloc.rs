//! The stepper allocates nothing per step: a counting global allocator (installed
//! here for the whole test binary; it counts per thread), read by an observer between two
//! accepted steps after warm-up.

use crate::common::canonical_system;
use decochain::alloc_count::{allocations, Counting};
use decochain::integrate::{integrate, Flow, Observer, Segment, Settings, StopReason, Until};

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Observes nothing; reads the allocation count of this thread after accepted steps `from` and
/// `to` (counted from 1).
struct Window {
    from: u64,
    to: u64,
    seen: u64,
    at_from: Option<u64>,
    at_to: Option<u64>,
}

impl Observer for Window {
    fn observe(&mut self, _: &Segment<'_>) -> Flow {
        self.seen += 1;
        if self.seen == self.from {
            self.at_from = Some(allocations());
        }
        if self.seen == self.to {
            self.at_to = Some(allocations());
        }
        Flow::Continue
    }
}

/// Requirement: zero allocations per step after warm-up, on the canonical scene (decorated,
/// N = 50, r = 0.3, n = 5/2, to t = 100, about 9000 steps at rtol 1e-12) and on the same
/// chain to t = 600, where the wake's contact events and scheduled gap closings dominate.
#[test]
fn no_allocation_per_step_after_warm_up() {
    let (sys, init) = canonical_system();
    for (t_end, from, to) in [(100.0, 200, 2000), (600.0, 2000, 25_000)] {
        let mut w = Window {
            from,
            to,
            seen: 0,
            at_from: None,
            at_to: None,
        };
        let before = allocations();
        let run = integrate(
            &sys,
            &init,
            &Settings::dop853(1e-12, Until::Time(t_end)),
            &mut w,
        )
        .unwrap();
        assert_eq!(run.stop, StopReason::TimeReached);
        let (a, b) = (
            w.at_from.expect("warm-up reached"),
            w.at_to.expect("end reached"),
        );
        println!(
            "t_end {t_end}: {} steps, {} events; allocations before step {from}: {}, \
             between steps {from} and {to}: {}",
            run.counters.steps,
            run.counters.events,
            a - before,
            b - a
        );
        assert!(
            a > before,
            "the counting allocator is installed (set-up allocates)"
        );
        assert_eq!(b - a, 0, "allocations between steps {from} and {to}");
    }
}
