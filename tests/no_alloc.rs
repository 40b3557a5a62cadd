//! The stepper allocates nothing per step, nor a run with clusters per interval: a counting
//! global allocator (installed here for the whole test binary; it counts per thread), read by
//! an observer between two accepted steps after warm-up.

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

impl Window {
    /// Reads the count at accepted steps `from` and `to`.
    fn between(from: u64, to: u64) -> Window {
        Window {
            from,
            to,
            seen: 0,
            at_from: None,
            at_to: None,
        }
    }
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
        let mut w = Window::between(from, to);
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

/// Requirement: with clusters, zero allocations per synchronisation interval after warm-up
/// (partition, the clusters' integrations, the boundary checks and merges, the replay), on a
/// decorated chain of 30 large granules to t = 400, which the pulse leaves while its wake
/// keeps colliding: the observer reads the count at two replayed steps far apart (of about
/// 6100). Warm-up lasts until the buffers have grown to the largest cluster and the most
/// clusters at once: measured, 626 allocations between replayed steps 2000 and 6000 before the
/// boundary checks and the replay's sort stopped allocating, 2 after, none from 2500 on.
#[test]
fn no_allocation_per_interval_with_clusters_after_warm_up() {
    let chain = decochain::chain::Chain::decorated(30, 0.3, 2.5).unwrap();
    let sys = decochain::integrate::System::of_chain(&chain).unwrap();
    let init = decochain::integrate::State::impact(sys.len(), 1.0);
    let settings = Settings {
        clusters: true,
        ..Settings::dop853(1e-10, Until::Time(400.0))
    };
    let (from, to) = (2_500, 6_000);
    let mut w = Window::between(from, to);
    let run = integrate(&sys, &init, &settings, &mut w).unwrap();
    assert_eq!(run.stop, StopReason::TimeReached);
    let (a, b) = (
        w.at_from.expect("warm-up reached"),
        w.at_to.expect("end reached"),
    );
    println!(
        "clusters, N = 30 to t = 400: {} replayed steps, {} events; allocations between \
         replayed steps {from} and {to}: {}",
        w.seen,
        run.counters.events,
        b - a
    );
    assert_eq!(
        b - a,
        0,
        "allocations between replayed steps {from} and {to}"
    );
}
