//! Clusters that advance with their own step sizes (`Settings::clusters`) against the
//! reference solution and against one step for the whole chain.

use crate::common::{
    assert_conserved, canonical_reference, canonical_system, max_abs_diff, recorder,
};
use decochain::chain::Chain;
use decochain::integrate::{
    integrate, IntegrateError, Run, Settings, State, StopReason, System, Until,
};
use decochain::observe::{Granule, ObserveSpec, Recorder};

fn with_clusters(clusters: bool, settings: Settings) -> Settings {
    Settings {
        clusters,
        ..settings
    }
}

/// A decorated chain of `large` granules, small radius `r`, exponent `n`, its system and the
/// impact of the first granule at velocity 1.
fn decorated(large: usize, r: f64, n: f64) -> (Chain, System, State) {
    let chain = Chain::decorated(large, r, n).unwrap();
    let sys = System::of_chain(&chain).unwrap();
    let init = State::impact(sys.len(), 1.0);
    (chain, sys, init)
}

/// Runs `sys` from `init` with a recorder of every granule (peaks and arrivals).
fn recorded(sys: &System, init: &State, chain: &Chain, settings: &Settings) -> (Run, Vec<Granule>) {
    let mut rec: Recorder = recorder(chain.kinds(), true, true);
    let run = integrate(sys, init, settings, &mut rec).unwrap();
    let granules = rec.granules(&run.state);
    (run, granules)
}

/// The largest difference of one observable between two runs' granules.
fn worst(a: &[Granule], b: &[Granule], f: impl Fn(&Granule) -> Option<f64>) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| match (f(x), f(y)) {
            (Some(p), Some(q)) => (p - q).abs(),
            (None, None) => 0.0,
            _ => f64::INFINITY,
        })
        .fold(0.0, f64::max)
}

fn compare(label: &str, a: &[Granule], b: &[Granule], bound: f64) {
    let peaks = worst(a, b, |g| Some(g.peak_velocity));
    let peak_times = worst(a, b, |g| g.peak_time);
    let arrivals = worst(a, b, |g| g.arrival_time);
    println!(
        "{label}: with and without clusters, peak velocities differ by {peaks:.2e}, peak \
         times by {peak_times:.2e}, arrival times by {arrivals:.2e}"
    );
    for (what, d) in [
        ("peak velocity", peaks),
        ("peak time", peak_times),
        ("arrival time", arrivals),
    ] {
        assert!(d <= bound, "{label}: {what} differs by {d:e}");
    }
}

#[test]
fn canonical_scene_with_clusters_matches_the_reference() {
    let (sys, init) = canonical_system();
    let chain = crate::common::canonical_chain();
    let settings = |c| with_clusters(c, Settings::dop853(1e-12, Until::Time(100.0)));
    let (run, with) = recorded(&sys, &init, &chain, &settings(true));
    let (plain, without) = recorded(&sys, &init, &chain, &settings(false));
    let err = max_abs_diff(&run.state.v, &canonical_reference());
    println!(
        "canonical, rtol 1e-12, clusters: velocity error {err:.2e}, energy error {:.2e}, \
         counters {:?}; one step for the chain: {:?}",
        run.energy_error, run.counters, plain.counters
    );
    assert_eq!(run.state.t, 100.0);
    assert!(err <= 1e-10, "velocity error {err:e}");
    assert_conserved("canonical with clusters", &run, 1e-11);
    compare("canonical", &with, &without, 1e-10);
}

/// A longer decorated chain well past the pulse's passage, where the wake keeps colliding:
/// clusters do a fraction of the grain-stage updates, and the front observables agree.
#[test]
fn a_colliding_wake_costs_less_with_clusters() {
    let (chain, sys, init) = decorated(120, 0.3, 2.5);
    let settings = |c| with_clusters(c, Settings::dop853(1e-12, Until::Time(150.0)));
    let (run, with) = recorded(&sys, &init, &chain, &settings(true));
    let (plain, without) = recorded(&sys, &init, &chain, &settings(false));
    let ratio = run.counters.grain_stage_updates as f64 / plain.counters.grain_stage_updates as f64;
    println!(
        "decorated N = 120 to t = 150: grain-stage updates with clusters / without = {ratio:.3} \
         ({:?} against {:?}); energy errors {:.2e}, {:.2e}",
        run.counters, plain.counters, run.energy_error, plain.energy_error
    );
    assert!(ratio < 0.5, "clusters saved too little: ratio {ratio}");
    assert_conserved("decorated N = 120 with clusters", &run, 1e-11);
    compare("decorated N = 120", &with, &without, 1e-9);
}

/// The last contact's release ends a run with clusters at that release, as without.
#[test]
fn last_contact_opened_ends_a_run_with_clusters() {
    let (chain, sys, init) = decorated(20, 0.3, 2.5);
    let settings = |c| with_clusters(c, Settings::dop853(1e-12, Until::LastContactOpened));
    let (run, with) = recorded(&sys, &init, &chain, &settings(true));
    let (plain, without) = recorded(&sys, &init, &chain, &settings(false));
    println!(
        "decorated N = 20: t_end {} with clusters, {} without",
        run.state.t, plain.state.t
    );
    assert_eq!(run.stop, plain.stop);
    assert!((run.state.t - plain.state.t).abs() <= 1e-9 * plain.state.t);
    compare(
        "decorated N = 20 to the last release",
        &with,
        &without,
        1e-10,
    );
}

/// Where no gap closes, nothing needs integrating: a run with clusters coasts in one step to
/// the first closing (or the end), not one synchronisation interval at a time. A single
/// granule flies to t = 10^7 in one step; a decorated chain run far past the last collision of
/// its wake takes about as many steps to t = 10^6 as to t = 10^4, and ends with the velocities
/// of the run without clusters.
#[test]
fn free_flight_is_coasted_in_one_step() {
    let chain = Chain::monodisperse(1, 2.5).unwrap();
    let sys = System::of_chain(&chain).unwrap();
    let one = State {
        t: 0.0,
        x: vec![0.0],
        v: vec![1.0],
    };
    let settings = with_clusters(true, Settings::dop853(1e-10, Until::Time(1e7)));
    let run = integrate(&sys, &one, &settings, &mut ()).unwrap();
    assert_eq!(run.stop, StopReason::TimeReached);
    assert_eq!(run.counters.steps, 1, "{:?}", run.counters);
    assert_eq!(run.state.x[0], 1e7);
    let (_, sys, init) = decorated(10, 0.3, 2.5);
    let to = |t: f64, c: bool| {
        let settings = with_clusters(c, Settings::dop853(1e-10, Until::Time(t)));
        integrate(&sys, &init, &settings, &mut ()).unwrap()
    };
    let (near, far, plain) = (to(1e4, true), to(1e6, true), to(1e6, false));
    println!(
        "decorated N = 10: {} steps to t = 1e4, {} to t = 1e6, {} events; without clusters {} \
         steps, {} events",
        near.counters.steps,
        far.counters.steps,
        far.counters.events,
        plain.counters.steps,
        plain.counters.events
    );
    assert!(
        far.counters.steps <= near.counters.steps + 1000,
        "{} steps to 1e6 against {} to 1e4",
        far.counters.steps,
        near.counters.steps
    );
    assert_eq!(far.counters.events, plain.counters.events);
    let dv = max_abs_diff(&far.state.v, &plain.state.v);
    assert!(dv <= 1e-9, "final velocities differ by {dv:e}");
}

/// The large granules' peak velocities and arrival times, and the stop time, of two runs.
fn large_differences(a: &[Granule], b: &[Granule], ta: f64, tb: f64) -> [(&'static str, f64); 3] {
    let large = |g: &[Granule]| -> Vec<Granule> {
        g.iter()
            .filter(|g| g.large_index.is_some())
            .cloned()
            .collect()
    };
    let (a, b) = (large(a), large(b));
    [
        ("peak velocity", worst(&a, &b, |g| Some(g.peak_velocity))),
        ("arrival time", worst(&a, &b, |g| g.arrival_time)),
        ("stop time", (ta - tb).abs()),
    ]
}

/// Clusters on against off, on a decorated chain of `large` granules from `settings`: the
/// large granules' peak velocities and arrival times and the stop time agree to `bound`, or,
/// where the round-off of a different step sequence makes that unreachable, to ten times the
/// spread that a one-ulp change of the impact velocity makes in the run without clusters;
/// energy and momentum errors stay within three times those of the run without clusters
/// (1e-13 at least), and the runs stop for the same reason with the same events.
fn clusters_agree_with_one_step(large: usize, settings: Settings, bound: f64) {
    let (chain, sys, init) = decorated(large, 0.3, 2.5);
    let nudged = State::impact(sys.len(), 1.0 + f64::EPSILON);
    let (run, with) = recorded(&sys, &init, &chain, &with_clusters(true, settings.clone()));
    let (plain, without) = recorded(&sys, &init, &chain, &with_clusters(false, settings.clone()));
    let (ulp_run, ulp) = recorded(&sys, &nudged, &chain, &with_clusters(false, settings));
    let label = format!("decorated N = {large}, {:?}", run.stop);
    let spread = large_differences(&without, &ulp, plain.state.t, ulp_run.state.t);
    let diff = large_differences(&with, &without, run.state.t, plain.state.t);
    let show = |d: &[(&str, f64); 3]| {
        let parts: Vec<String> = d.iter().map(|(w, x)| format!("{w} {x:.2e}")).collect();
        parts.join(", ")
    };
    println!(
        "{label}: clusters on/off differ by {}; a one-ulp change of the impact velocity moves \
         them by {}; energy errors {:.2e} / {:.2e}, momentum errors {:.2e} / {:.2e}",
        show(&diff),
        show(&spread),
        run.energy_error,
        plain.energy_error,
        run.momentum_error,
        plain.momentum_error
    );
    for ((what, d), (_, s)) in diff.into_iter().zip(spread) {
        let allowed = bound.max(10.0 * s);
        assert!(
            d <= allowed,
            "{label}: {what} differs by {d:e} (allowed {allowed:e})"
        );
    }
    assert_eq!(run.stop, plain.stop, "{label}");
    // Grazing contacts in a long wake make the count of events sensitive to round-off: it
    // follows the same rule, with the one-ulp run's change of the count as the spread.
    let events = run.counters.events.abs_diff(plain.counters.events);
    let events_spread = plain.counters.events.abs_diff(ulp_run.counters.events);
    println!(
        "{label}: events {} with clusters, {} without, {} with the one-ulp change",
        run.counters.events, plain.counters.events, ulp_run.counters.events
    );
    assert!(
        events <= 10 * events_spread,
        "{label}: events differ by {events} (a one-ulp change: {events_spread})"
    );
    let energy = 3.0 * plain.energy_error.max(1e-13);
    let momentum = 3.0 * plain.momentum_error.max(1e-13);
    assert!(
        run.energy_error <= energy,
        "{label}: energy error {:e}",
        run.energy_error
    );
    assert!(
        run.momentum_error <= momentum,
        "{label}: momentum error {:e}",
        run.momentum_error
    );
}

/// A long wake (decorated N = 300 to t = 400, rtol 1e-12): clusters change no observable of
/// the large granules beyond 1e-10.
#[test]
fn a_long_wake_with_clusters_agrees_with_one_step_for_the_chain() {
    clusters_agree_with_one_step(300, Settings::dop853(1e-12, Until::Time(400.0)), 1e-10);
}

/// `disintegrated` ends a run with clusters at the event after which no collision can follow,
/// as without clusters, not at the end of a synchronisation interval.
#[test]
fn disintegration_ends_a_run_with_clusters_at_its_event() {
    for large in [5, 10] {
        clusters_agree_with_one_step(large, Settings::dop853(1e-12, Until::Disintegrated), 1e-10);
    }
}

/// `observable_known` ends a run with clusters at the end of the step in which the last
/// arrival became known, as without clusters, not at the end of a synchronisation interval.
#[test]
fn observable_known_ends_a_run_with_clusters_after_the_last_arrival() {
    let (chain, sys, init) = decorated(30, 0.3, 2.5);
    let settings = |c| with_clusters(c, Settings::dop853(1e-12, Until::LastContactOpened));
    let run = |c| {
        let spec = ObserveSpec {
            peaks: false,
            stop_when_arrived: true,
            ..ObserveSpec::default()
        };
        let mut rec = Recorder::new(chain.kinds(), spec).unwrap();
        let run = integrate(&sys, &init, &settings(c), &mut rec).unwrap();
        let last = rec
            .granules(&run.state)
            .iter()
            .filter_map(|g| g.arrival_time)
            .fold(0.0, f64::max);
        (run, last)
    };
    let ((with, last_with), (without, last_without)) = (run(true), run(false));
    println!(
        "decorated N = 30: the last arrival at {last_with} with clusters, {last_without} \
         without; stops at {} and {}",
        with.state.t, without.state.t
    );
    assert_eq!(with.stop, StopReason::ObservableKnown);
    assert_eq!(without.stop, StopReason::ObservableKnown);
    assert!((last_with - last_without).abs() <= 1e-10);
    // A step of the front at rtol 1e-12 is a few hundredths long; an interval is SYNC.
    for (t, last) in [(with.state.t, last_with), (without.state.t, last_without)] {
        assert!(
            t >= last && t - last <= 0.05,
            "stop at {t}, last arrival at {last}"
        );
    }
}

/// Below n = 2 the precursor crosses the chain and opens its last contact within a small
/// fraction of the first interval: the front cluster widens as soon as a step reaches its last
/// grain, and the last grain's cluster stops at the release, so the run ends there without
/// integrating the rest of the interval (before, it did not finish within 200,000 attempts).
#[test]
fn a_precursor_that_crosses_the_chain_ends_the_run_inside_the_first_interval() {
    let (_, sys, init) = decorated(50, 0.05, 1.5);
    let settings = |c| Settings {
        max_steps: 20_000,
        ..with_clusters(c, Settings::dop853(1e-10, Until::LastContactOpened))
    };
    let with = integrate(&sys, &init, &settings(true), &mut ()).unwrap();
    let without = integrate(&sys, &init, &settings(false), &mut ()).unwrap();
    println!(
        "decorated N = 50, r = 0.05, n = 1.5: last contact opens at {} with clusters ({:?}), \
         {} without ({:?})",
        with.state.t, with.counters, without.state.t, without.counters
    );
    for run in [&with, &without] {
        assert_eq!(run.stop, StopReason::LastContactOpened);
        assert!(run.state.t < 1e-3, "stop at {}", run.state.t);
    }
    assert!(with.counters.attempts() <= 5 * without.counters.attempts());
}

#[test]
fn clusters_need_dop853_with_events_and_the_window() {
    let (sys, init) = canonical_system();
    let verlet = with_clusters(true, Settings::verlet(1e-3, Until::Time(1.0)));
    let mut no_window = with_clusters(true, Settings::dop853(1e-10, Until::Time(1.0)));
    no_window.switches.active_window = false;
    for settings in [verlet, no_window] {
        let err = integrate(&sys, &init, &settings, &mut ()).unwrap_err();
        assert_eq!(err, IntegrateError::Clusters);
        assert!(err.to_string().starts_with("clusters:"), "{err}");
    }
}

/// A run with clusters tells its observer, once and at its end, where its wall time went: each
/// phase within the run's total, the sub-runs not empty; one step for the whole chain says
/// nothing.
#[test]
fn a_run_with_clusters_reports_its_phases_once() {
    use decochain::integrate::clusters::Phases;
    use decochain::integrate::{Flow, Observer, Segment};
    #[derive(Default)]
    struct Told(Vec<Phases>);
    impl Observer for Told {
        fn observe(&mut self, _: &Segment<'_>) -> Flow {
            Flow::Continue
        }
        fn coupled_from(&self) -> usize {
            usize::MAX
        }
        fn clusters_phases(&mut self, phases: &Phases) {
            self.0.push(*phases);
        }
    }
    let (_, sys, init) = decorated(20, 0.3, 2.5);
    for clusters in [true, false] {
        let settings = with_clusters(clusters, Settings::dop853(1e-10, Until::Time(30.0)));
        let mut told = Told::default();
        integrate(&sys, &init, &settings, &mut told).unwrap();
        if !clusters {
            assert!(told.0.is_empty());
            continue;
        }
        assert_eq!(told.0.len(), 1);
        let p = told.0[0];
        assert!(p.sub_runs > std::time::Duration::ZERO, "{p:?}");
        assert!(p.sub_runs + p.checks + p.replay <= p.total, "{p:?}");
    }
}
