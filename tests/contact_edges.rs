//! Contact edge cases, named by geometry: a contact opening exactly at a step end,
//! two contacts opening in the same step, a grazing contact, and a chain continued long after
//! it disintegrates. Exact answers come from the two-body closed form (tests/common).

use crate::common::{exact_compression_time, max_abs_diff, two_body, two_body_final_velocities};
use decochain::chain::Chain;
use decochain::integrate::{
    integrate, EventKind, Flow, Method, Observer, Run, Segment, Settings, State, StopReason,
    System, Until,
};

/// The contact events at the ends of the accepted steps, in order.
#[derive(Default)]
struct Events(Vec<(f64, usize, EventKind)>);

impl Observer for Events {
    fn observe(&mut self, s: &Segment<'_>) -> Flow {
        self.0
            .extend(s.events().iter().map(|e| (e.t, e.contact, e.kind)));
        Flow::Continue
    }
}

fn run(sys: &System, init: &State, settings: &Settings) -> (Run, Events) {
    let mut events = Events::default();
    let run = integrate(sys, init, settings, &mut events).unwrap();
    (run, events)
}

/// A contact that opens exactly where a step ends: the release time of a first run is the end
/// time of a second. The second ends exactly there with the same velocities, and a run
/// started from its final state (touching, separating) sees no contact event at all.
#[test]
fn contact_opening_exactly_at_a_step_end() {
    let (m1, m2, n) = (1.0, 0.3, 2.5);
    let (sys, init) = two_body(m1, m2, n, 1.0, 1.0);
    let exact = two_body_final_velocities(m1, m2, 1.0);
    let (released, _) = run(
        &sys,
        &init,
        &Settings::dop853(1e-12, Until::LastContactOpened),
    );
    assert_eq!(released.stop, StopReason::LastContactOpened);
    assert_eq!(released.counters.events, 1);
    let t_r = released.state.t;
    let duration = 2.0 * exact_compression_time(m1, m2, n, 1.0, 1.0);
    assert!(
        ((t_r - duration) / duration).abs() <= 1e-10,
        "release at {t_r} vs {duration}"
    );

    let (at_end, _) = run(&sys, &init, &Settings::dop853(1e-12, Until::Time(t_r)));
    assert_eq!(at_end.stop, StopReason::TimeReached);
    assert_eq!(
        at_end.state.t, t_r,
        "the run ends exactly at the release time"
    );
    let diff = max_abs_diff(&at_end.state.v, &released.state.v);
    assert!(
        diff <= 1e-12,
        "velocities at the release differ by {diff:e}"
    );
    assert!(max_abs_diff(&at_end.state.v, &exact) <= 1e-10);

    // Continued from exactly there: the overlap left is round-off of a separating pair.
    for until in [Until::Time(t_r + 10.0), Until::Disintegrated] {
        let (cont, events) = run(&sys, &at_end.state, &Settings::dop853(1e-12, until));
        assert_eq!(cont.counters.events, 0, "{until:?}: events {:?}", events.0);
        assert_eq!(cont.state.v, at_end.state.v, "{until:?}: free flight");
        match until {
            Until::Time(t) => {
                assert_eq!(cont.stop, StopReason::TimeReached);
                assert_eq!(cont.state.t, t);
            }
            _ => {
                assert_eq!(cont.stop, StopReason::Disintegrated);
                assert_eq!(
                    cont.state.t, t_r,
                    "disintegrated from the start: no coasting"
                );
            }
        }
    }
}

/// Two contacts opening in the same step: L S L with the outer grains moving inward at equal
/// speed. By symmetry the small grain never moves, each outer grain bounces off it as off a
/// wall (reduced mass m_L = 1), so both contacts open together at twice the compression time
/// of that collision, and the outer grains leave at -1 and +1.
#[test]
fn two_contacts_opening_in_the_same_step() {
    let chain = Chain::three_grain(0.3, 2.5).unwrap();
    let sys = System::of_chain(&chain).unwrap();
    let init = State {
        t: 0.0,
        x: vec![0.0; 3],
        v: vec![1.0, 0.0, -1.0],
    };
    let zeta = sys.stiffnesses()[0];
    let mu = sys.masses()[0];
    let duration = 2.0 * decochain::bca::residence_time(zeta, mu, 2.5, 1.0).unwrap();
    for (until, stop) in [
        (Until::Disintegrated, StopReason::Disintegrated),
        (Until::LastContactOpened, StopReason::LastContactOpened),
    ] {
        let mut settings = Settings::dop853(1e-12, until);
        settings.t_max = 100.0;
        let (r, events) = run(&sys, &init, &settings);
        assert_eq!(r.stop, stop, "{until:?}");
        assert_eq!(
            r.counters.events, 2,
            "{until:?}: both releases, nothing else"
        );
        assert!(
            events.0.iter().all(|e| e.2 == EventKind::Release),
            "{until:?}: {:?}",
            events.0
        );
        let t = r.state.t;
        assert!(
            ((t - duration) / duration).abs() <= 1e-10,
            "{until:?}: {t} vs {duration}"
        );
        let exact = [-1.0, 0.0, 1.0];
        let err = max_abs_diff(&r.state.v, &exact);
        assert!(err <= 1e-10, "{until:?}: velocities {:?}", r.state.v);
        assert!(r.momentum_error <= 1e-12 && r.energy_error <= 1e-12);
    }
}

/// Two contacts opening in the same step, over a grid of geometries: L S L, the outer grains
/// moving inward at `v` and `-v`, for small radii 0.3 and 0.5, exponents 1.5, 2.5 and 3, speeds
/// 0.2..2 and the onset treatment on and off (120 runs). Both contacts open within round-off
/// of each other. Every run must see both releases and stop `disintegrated`.
///
/// Before the fix 36 of these 120 runs lost the second release and ran to `t_max` with one
/// event. The two releases fall in the same step; the step is cut back to the
/// first, and the second lies within round-off of that step's end, where no event is taken.
/// The next step began with that contact already open, and a crossing was only looked for
/// between samples. Now a closed contact found open and opening at the start of a step is
/// released at once (`events::find_crossing`). With the treatment, a second fault showed:
/// the last step before a release, in `sigma`, whose time increment is below an ulp of t,
/// ended an ulp before it began. The grain in free flight then moved backward and crossed its
/// gap: a spurious onset, released again at once, 64 times (`event_stall`). Time is now
/// monotone over every step. A release applied without a step reaches the observer as a step
/// of length zero, which is how this test sees it.
#[test]
fn tied_releases_are_both_seen() {
    let mut runs = 0;
    for r in [0.3, 0.5] {
        for n in [1.5, 2.5, 3.0] {
            let sys = System::of_chain(&Chain::three_grain(r, n).unwrap()).unwrap();
            for i in 1..=10 {
                let v = 0.2 * i as f64;
                let init = State {
                    t: 0.0,
                    x: vec![0.0; 3],
                    v: vec![v, 0.0, -v],
                };
                for treatment in [true, false] {
                    let mut settings = Settings::dop853(1e-12, Until::Disintegrated);
                    settings.switches.onset_treatment = treatment;
                    settings.t_max = 1000.0;
                    let (run, events) = run(&sys, &init, &settings);
                    let label = format!("r {r} n {n} v {v} treatment {treatment}");
                    assert_eq!(run.stop, StopReason::Disintegrated, "{label}");
                    let releases = |j| {
                        events
                            .0
                            .iter()
                            .filter(|e| e.1 == j && e.2 == EventKind::Release)
                            .count()
                    };
                    assert!(
                        releases(0) >= 1 && releases(1) >= 1,
                        "{label}: {:?}",
                        events.0
                    );
                    runs += 1;
                }
            }
        }
    }
    assert_eq!(runs, 120);
}

/// A grazing contact: relative speed 1e-9. Its duration (`v^{2/n-1}`: 63 times longer than at
/// speed 1) and final velocities against the two-body exact solution: with the absolute
/// tolerance scaled to the speed (atol = rtol 1e-9) as accurate as a hard collision; with
/// atol = rtol, within what that absolute tolerance allows.
#[test]
fn grazing_contact() {
    let (m1, m2, n, v) = (1.0, 0.3, 2.5, 1e-9);
    let (sys, init) = two_body(m1, m2, n, 1.0, v);
    let exact_v = two_body_final_velocities(m1, m2, v);
    let duration = 2.0 * exact_compression_time(m1, m2, n, 1.0, v);
    // The largest overlap, from energy conservation (the scale of the positions' error).
    let mu = m1 * m2 / (m1 + m2);
    let z_max = decochain::bca::max_compression(1.0, mu, n, v).unwrap();
    for (atol, rel_t, abs_v) in [(1e-21, 1e-10, 1e-10 * v), (1e-12, 1e-12 / z_max, 1e-12)] {
        let mut settings = Settings::dop853(1e-12, Until::LastContactOpened);
        settings.method = Method::Dop853 { rtol: 1e-12, atol };
        let (r, _) = run(&sys, &init, &settings);
        assert_eq!(r.stop, StopReason::LastContactOpened, "atol {atol:e}");
        assert_eq!(r.counters.events, 1, "atol {atol:e}: the release only");
        let dt = ((r.state.t - duration) / duration).abs();
        let dv = max_abs_diff(&r.state.v, &exact_v);
        println!("atol {atol:e}: duration error {dt:.2e} (relative), velocity error {dv:.2e}");
        assert!(
            dt <= rel_t,
            "atol {atol:e}: duration {} vs {duration}",
            r.state.t
        );
        assert!(
            dv <= abs_v,
            "atol {atol:e}: velocities {:?} vs {exact_v:?}",
            r.state.v
        );
    }
}

/// A three-grain chain (L S L, r = 0.3) continued long after it disintegrates, to t = 1e4: no
/// spurious contact event, the velocities are exactly those at disintegration, the stop
/// reasons are right.
#[test]
fn three_grain_chain_long_after_it_disintegrates() {
    let chain = Chain::three_grain(0.3, 2.5).unwrap();
    let sys = System::of_chain(&chain).unwrap();
    let init = State::impact(3, 1.0);
    let (dis, dis_events) = run(&sys, &init, &Settings::dop853(1e-12, Until::Disintegrated));
    assert_eq!(dis.stop, StopReason::Disintegrated);
    assert_eq!(dis.counters.events, 2, "{:?}", dis_events.0);
    assert!(dis.state.v.windows(2).all(|w| w[0] <= w[1]));
    let (long, long_events) = run(&sys, &init, &Settings::dop853(1e-12, Until::Time(1e4)));
    assert_eq!(long.stop, StopReason::TimeReached);
    assert_eq!(long.state.t, 1e4);
    assert_eq!(
        long_events.0, dis_events.0,
        "no contact event after disintegration"
    );
    assert_eq!(long.counters.events, dis.counters.events);
    assert_eq!(
        long.state.v, dis.state.v,
        "velocities unchanged after disintegration"
    );
    for i in 0..3 {
        let x = dis.state.x[i] + dis.state.v[i] * (1e4 - dis.state.t);
        assert!(
            (long.state.x[i] - x).abs() <= 1e-9,
            "grain {i}: free flight"
        );
    }
    assert!(long.energy_error <= 1e-10 && long.momentum_error <= 1e-12);
    // Continued from the disintegrated state: nothing happens at all.
    let (cont, cont_events) = run(&sys, &dis.state, &Settings::dop853(1e-12, Until::Time(1e4)));
    assert_eq!(cont.stop, StopReason::TimeReached);
    assert!(cont_events.0.is_empty() && cont.counters.events == 0);
    assert_eq!(cont.state.v, dis.state.v);
    let (again, _) = run(
        &sys,
        &dis.state,
        &Settings::dop853(1e-12, Until::Disintegrated),
    );
    assert_eq!(again.stop, StopReason::Disintegrated);
    assert_eq!(
        again.state.t, dis.state.t,
        "already disintegrated: stops at once"
    );
}

/// A release that leaves a neighbouring contact open while it overlaps closes that contact at
/// once; both of its grains then join the window, also the one beyond the released pair. On a
/// decorated chain with n = 1.5 the round-off precursor ahead of the pulse chatters through
/// such releases; if the grain beyond stayed out, the pulse would run through the last grain
/// (energy error 17.8 on this scene) instead of moving it.
#[test]
fn a_contact_closed_by_a_neighbouring_release_moves_both_its_grains() {
    let chain = Chain::decorated(10, 0.3, 1.5).unwrap();
    let sys = System::of_chain(&chain).unwrap();
    let init = State::impact(sys.len(), 1.0);
    let (run, _) = run(&sys, &init, &Settings::dop853(1e-12, Until::Time(20.0)));
    assert_eq!(run.stop, StopReason::TimeReached);
    assert!(
        run.energy_error <= 1e-12,
        "energy error {:e}",
        run.energy_error
    );
    let last = init.v.len() - 1;
    assert!(
        run.state.v[last] > 0.1,
        "the last grain moves: v = {}",
        run.state.v[last]
    );
}
