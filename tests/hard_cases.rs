//! The hard cases of the exact integrator, each a scene in
//! `verification/scenes/hard/`: completion, no missed contact event, conservation.
//!
//! The run and the no-missed-event check (a capped run with maximum step at most 1/20 of the
//! shortest contact duration, its events compared one to one up to the separation time of the
//! chaotic wakes) are library code, [`decochain::hard_cases`], shared with `decochain bench`,
//! which times and tables the same cases; [`decochain::hard_cases::no_missed_event`] states the
//! check in full. These tests assert on what it measures.

use decochain::hard_cases::{measure_case, HARD_RTOL};
use decochain::integrate::{StopReason, Until};
use decochain::scene::Scene;

/// Runs a hard case at rtol 1e-12 (the scene's own settings, checked), optionally to `until`,
/// and asserts completion with `stop`, no missed event, momentum error <= 1e-12 and energy
/// error <= 1e-9.
fn hard_case(name: &str, until: Option<Until>, stop: StopReason) {
    let scene = Scene::named(name).unwrap();
    assert_eq!(
        (scene.settings.method.rtol(), scene.settings.method.atol()),
        (Some(HARD_RTOL), Some(HARD_RTOL)),
        "{name}: the scene file's tolerance"
    );
    let c = measure_case(name, until, None).unwrap_or_else(|e| panic!("{name}: {e}"));
    let e = &c.events;
    println!(
        "{name}: t = {:.3}, {}; {} physical events (+{} round-off), counters {:?}; energy error \
         {:.2e}, momentum error {:.2e}; shortest contact {:.4e} at approach speed {:.3}, longest \
         step {:.3e}",
        c.t_reached,
        c.stop,
        e.physical_events,
        e.round_off,
        c.counters,
        c.energy_error,
        c.momentum_error,
        e.shortest_contact,
        e.max_approach,
        e.longest_step
    );
    match &e.capped {
        Some(k) => println!(
            "{name}: capped run (max step {:.3e}): {}, {} physical events (+{} round-off), {} \
             steps; events agree one to one up to {} ({} events)",
            e.cap,
            k.stop,
            k.physical_events,
            k.round_off,
            k.steps,
            k.agree_until
                .map_or("the end".to_string(), |t| format!("t = {t:.3}")),
            k.matched
        ),
        None => println!(
            "{name}: every step is already <= {:.3e}: the run is its own capped run",
            e.cap
        ),
    }
    assert!(c.completed(), "{name}: failed with {}", c.stop);
    assert_eq!(c.stop, stop.name(), "{name}");
    if let Some(k) = &e.capped {
        if k.stopped.is_none() {
            assert_eq!(k.stop, stop.name(), "{name}: capped run");
        }
    }
    e.verdict().unwrap_or_else(|why| panic!("{name}: {why}"));
    assert!(
        c.momentum_error <= 1e-12,
        "{name}: momentum error {:e}",
        c.momentum_error
    );
    assert!(
        c.energy_error <= 1e-9,
        "{name}: energy error {:e}",
        c.energy_error
    );
}

#[test]
fn very_light_small_granules_r_0_02() {
    hard_case("hard/r0.02", None, StopReason::LastContactOpened);
}

#[test]
fn small_granules_outside_the_validity_range_r_0_7() {
    hard_case("hard/r0.7", None, StopReason::LastContactOpened);
}

#[test]
fn exponent_near_linear_n_2_05() {
    hard_case("hard/n2.05", None, StopReason::LastContactOpened);
}

#[test]
fn stiff_exponent_n_4() {
    hard_case("hard/n4.0", None, StopReason::LastContactOpened);
}

#[test]
fn taper_below_the_small_radius() {
    hard_case("hard/tapered-below-r", None, StopReason::LastContactOpened);
}

#[test]
fn three_grain_chain_long_after_it_disintegrates() {
    hard_case("hard/three-grain-long", None, StopReason::TimeReached);
}

/// N = 10^5 large granules to t = 2000 (a very long chain: the last granules exactly at rest,
/// never integrated), with clusters that advance with their own step sizes (the scene says
/// so). With one step for the whole chain the run took 779 s in an earlier session (work ~
/// t^2.8: every event of the wake ended every grain's step); with clusters 56 s on a machine
/// 4.5x slower than that one (CHANGELOG). The capped run of the no-missed-event check stops 20
/// time units after its events separate from the run's.
#[test]
fn long_chain_n_1e5_to_t_2000() {
    hard_case(
        "hard/N1e5",
        Some(Until::Time(2000.0)),
        StopReason::TimeReached,
    );
}
