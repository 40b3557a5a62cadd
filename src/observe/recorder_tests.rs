//! Recorder tests on analytic motions with known peaks and crossings.

use super::super::peaks::EveryPeak;
use super::super::testkit::{
    first_root, grid, linear_system, linear_three, release, two_body, Analytic, CountAllocations,
};
use super::*;
use crate::integrate::System;
use std::f64::consts::PI;

const L: Kind = Kind::Large;
const S: Kind = Kind::Small;

fn spec(grains: Selection) -> ObserveSpec {
    ObserveSpec {
        grains,
        peaks: true,
        arrivals: true,
        stop_when_arrived: false,
    }
}

fn state_at(motion: &dyn Fn(usize, f64) -> [f64; 3], grains: usize, t: f64) -> State {
    State {
        t,
        x: (0..grains).map(|i| motion(i, t)[0]).collect(),
        v: (0..grains).map(|i| motion(i, t)[1]).collect(),
    }
}

fn recorder(kinds: &[Kind], spec: ObserveSpec) -> Recorder {
    match Recorder::new(kinds, spec) {
        Ok(r) => r,
        Err(e) => panic!("valid spec rejected: {e}"),
    }
}

fn close(a: Option<f64>, b: f64, tol: f64) -> bool {
    a.is_some_and(|a| (a - b).abs() <= tol)
}

#[test]
fn linear_chain_arrivals_residence_times_and_peaks() {
    // Three equal grains on linear springs: v_2 - v_1 = -(cos t + cos(sqrt3 t))/2 first turns
    // positive at sqrt3 t = pi - t, i.e. t = pi/(1+sqrt3); v_3 - v_2 = (cos(sqrt3 t) - cos t)/2
    // = -sin((sqrt3+1)t/2) sin((sqrt3-1)t/2) at t = 2 pi/(1+sqrt3) = 2.2998 < 2.5 (both
    // contacts stay closed on (0, 2.5], so the closed form is the exact motion).
    let motion = Analytic::new(linear_system(3), &linear_three);
    let mut rec = recorder(&[L, L, L], spec(Selection::All));
    let times = grid(0.0, 2.5, 1e-3, &[]);
    motion.feed(&mut rec, &times, &[]);
    let g = rec.granules(&state_at(&linear_three, 3, 2.5));
    let (a2, a3) = (PI / (1.0 + 3f64.sqrt()), 2.0 * PI / (1.0 + 3f64.sqrt()));
    assert_eq!(g[0].arrival_time, None);
    assert!(close(g[1].arrival_time, a2, 1e-9), "{:?}", g[1]);
    assert!(close(g[2].arrival_time, a3, 1e-9), "{:?}", g[2]);
    assert!(close(g[0].residence_time, a2, 1e-9));
    assert!(close(g[1].residence_time, a3 - a2, 1e-9));
    assert_eq!(g[2].residence_time, None);
    // v_2 = 1/3 - cos(sqrt3 t)/3: peak 2/3 at pi/sqrt3; v_1 peaks at t = 0.
    assert!((g[1].peak_velocity - 2.0 / 3.0).abs() < 1e-12);
    assert!(close(g[1].peak_time, PI / 3f64.sqrt(), 1e-9));
    let v0 = linear_three(0, 0.0)[1]; // 1/3 + 1/2 + 1/6 = 1 - 1 ulp
    assert_eq!((g[0].peak_velocity, g[0].peak_time), (v0, Some(0.0)));
    assert_eq!(g[2].final_velocity, linear_three(2, 2.5)[1]);
    assert_eq!(
        (g[1].index, g[1].kind, g[1].large_index),
        (2, Kind::Large, Some(2))
    );
}

#[test]
fn large_indices_skip_the_small_granule() {
    // Same motion read as L S L: large 2 is granule 3, v_3 - v_1 = -cos t crosses 0 upwards at
    // t = pi/2 with v_3 = 1/3 + cos(sqrt3 pi/2)/6 = 0.181 > 1e-6.
    let motion = Analytic::new(linear_system(3), &linear_three);
    let mut rec = recorder(&[L, S, L], spec(Selection::All));
    motion.feed(&mut rec, &grid(0.0, 2.5, 1e-3, &[]), &[]);
    let g = rec.granules(&state_at(&linear_three, 3, 2.5));
    assert_eq!((g[1].kind, g[1].large_index), (Kind::Small, None));
    assert_eq!((g[1].arrival_time, g[1].residence_time), (None, None));
    assert_eq!(g[2].large_index, Some(2));
    assert!(close(g[2].arrival_time, PI / 2.0, 1e-9));
    assert!(close(g[0].residence_time, PI / 2.0, 1e-9));
}

#[test]
fn granule_at_rest_has_peak_zero_and_no_peak_time() {
    // A fourth grain at rest at x = 10, handed over as free flight (not integrated): its gap to
    // grain 3 never closes, so it never moves and never arrives.
    let motion = |i: usize, t: f64| {
        if i < 3 {
            linear_three(i, t)
        } else {
            [10.0, 0.0, 0.0]
        }
    };
    let system = System::new(vec![1.0; 4], vec![1.0; 3], 2.0);
    let Ok(system) = system else {
        panic!("valid system rejected")
    };
    let mut analytic = Analytic::new(system, &motion);
    analytic.free[3] = true;
    let mut rec = recorder(&[L, L, L, L], spec(Selection::Large));
    analytic.feed(&mut rec, &grid(0.0, 2.5, 1e-3, &[]), &[]);
    let g = rec.granules(&state_at(&motion, 4, 2.5));
    assert_eq!((g[3].peak_velocity, g[3].peak_time), (0.0, None));
    assert_eq!((g[3].arrival_time, g[2].residence_time), (None, None));
    assert_eq!(g[3].final_velocity, 0.0);
}

#[test]
fn peak_reached_as_the_contact_opens_counts() {
    // Two grains on a linear spring: v_2 = (1 - cos(sqrt2 t))/2 rises to 1 at the release
    // t = pi/sqrt2, where the force (and a_2) falls to 0; afterwards both fly freely.
    // v_2 - v_1 = -cos(sqrt2 t) crosses 0 at t = pi/(2 sqrt2).
    let t_release = PI / 2f64.sqrt();
    let contact = Analytic::new(linear_system(2), &two_body);
    let mut flight = Analytic::new(linear_system(2), &two_body);
    flight.free = vec![true, true];
    let mut rec = recorder(&[L, L], spec(Selection::All));
    let times = grid(0.0, t_release, 1e-3, &[]);
    contact.feed(&mut rec, &times, &[release(0, t_release)]);
    flight.feed(&mut rec, &grid(t_release, 3.0, 0.1, &[]), &[]);
    let g = rec.granules(&state_at(&two_body, 2, 3.0));
    assert!((g[1].peak_velocity - 1.0).abs() < 1e-15, "{:?}", g[1]);
    assert!(close(g[1].peak_time, t_release, 1e-9), "{:?}", g[1]);
    assert!(close(g[1].arrival_time, PI / (2.0 * 2f64.sqrt()), 1e-9));
    assert_eq!(g[1].final_velocity, 1.0);
}

#[test]
fn stop_when_arrived_stops_at_the_last_needed_arrival() {
    let motion = Analytic::new(linear_system(3), &linear_three);
    let times = grid(0.0, 2.5, 1e-2, &[]);
    let a2 = PI / (1.0 + 3f64.sqrt());
    for (selection, last_needed) in [
        (Selection::Large, 2.0 * a2),
        // Large 1 alone still waits for large 2: its residence time T_1 needs it.
        (Selection::List(vec![0]), a2),
    ] {
        let mut stop_spec = spec(selection);
        stop_spec.stop_when_arrived = true;
        let mut rec = recorder(&[L, L, L], stop_spec);
        let flows = motion.feed(&mut rec, &times, &[]);
        let k = flows.iter().position(|f| *f == Flow::Stop);
        let Some(k) = k else { panic!("never stopped") };
        assert!(times[k] < last_needed && last_needed <= times[k + 1] + 1e-9);
        assert!(flows[k..].iter().all(|f| *f == Flow::Stop));
        assert!(rec.arrivals_known());
    }
}

#[test]
fn selection_of_no_arrival_never_stops() {
    // Only large granule 1 of a one-large chain: no arrival to wait for.
    let mut stop_spec = spec(Selection::Large);
    stop_spec.stop_when_arrived = true;
    let mut rec = recorder(&[L, S, S], stop_spec);
    let motion = Analytic::new(linear_system(3), &linear_three);
    let flows = motion.feed(&mut rec, &grid(0.0, 1.0, 0.1, &[]), &[]);
    assert!(flows.iter().all(|f| *f == Flow::Continue));
    assert!(!rec.arrivals_known());
}

/// Round-off-sized motion (1e-9) ahead of a pulse that reaches grain 1 at t = 1 and grain 2 at
/// t = 2: `v_1 = 1e-9 sin 7t + (t-1)_+^2`, `v_2 = 1e-9 cos 5t + 2 (t-2)_+^2`.
fn noisy_pulse(i: usize, t: f64) -> [f64; 3] {
    let (s1, s2) = ((t - 1.0).max(0.0), (t - 2.0).max(0.0));
    if i == 0 {
        let x = 1e-9 * (1.0 - (7.0 * t).cos()) / 7.0 + s1.powi(3) / 3.0;
        [
            x,
            1e-9 * (7.0 * t).sin() + s1 * s1,
            7e-9 * (7.0 * t).cos() + 2.0 * s1,
        ]
    } else {
        let x = 1e-9 * (5.0 * t).sin() / 5.0 + 2.0 * s2.powi(3) / 3.0;
        [
            x,
            1e-9 * (5.0 * t).cos() + 2.0 * s2 * s2,
            -5e-9 * (5.0 * t).sin() + 4.0 * s2,
        ]
    }
}

#[test]
fn arrival_guard_skips_round_off_crossings() {
    // Requirement: crossings of v_2 - v_1 where v_2 <= 1e-6 do not count; the arrival is the
    // pulse's crossing near t = 3 + sqrt2 (where 2 (t-2)^2 = (t-1)^2), shifted by the noise.
    let g = |t: f64| noisy_pulse(1, t)[1] - noisy_pulse(0, t)[1];
    let early = first_root(|t| -g(t), 0.05, 1.0, 1e-3);
    let early_up = early.and_then(|t0| first_root(g, t0 + 1e-6, 1.0, 1e-3));
    assert!(early_up.is_some_and(|t| noisy_pulse(1, t)[1] < 1e-6));
    let Some(expected) = first_root(g, 3.0, 6.0, 1e-3) else {
        panic!("the reference crossing exists")
    };
    assert!((expected - (3.0 + 2f64.sqrt())).abs() < 1e-8);
    let motion = Analytic::new(linear_system(2), &noisy_pulse);
    let mut no_peaks = spec(Selection::All);
    no_peaks.peaks = false;
    let mut rec = recorder(&[L, L], no_peaks);
    motion.feed(&mut rec, &grid(0.0, 6.0, 1e-2, &[1.0, 2.0]), &[]);
    let out = rec.granules(&state_at(&noisy_pulse, 2, 6.0));
    assert!(close(out[1].arrival_time, expected, 1e-9), "{:?}", out[1]);
    assert!(out[1].peak_velocity.is_nan() && out[1].peak_time.is_none());
}

#[test]
fn crossing_hidden_in_a_step_boundary_jump_is_found() {
    // Requirement: when two consecutive interpolants disagree in sign at their shared point
    // (round-off), the crossing is placed at the step start. Step [0, 1]: v_2 - v_1 = t - 1 -
    // 1e-15 < 0; step [1, 2]: t - 1 + 1e-15 > 0. Neither step has a sign change inside.
    let before = |i: usize, t: f64| {
        if i == 0 {
            [t, 1.0, 0.0]
        } else {
            [0.5 * t * t - 1e-15 * t, t - 1e-15, 1.0]
        }
    };
    let after = |i: usize, t: f64| {
        if i == 0 {
            [t, 1.0, 0.0]
        } else {
            [0.5 * t * t + 1e-15 * t, t + 1e-15, 1.0]
        }
    };
    let mut no_peaks = spec(Selection::All);
    no_peaks.peaks = false;
    let mut rec = recorder(&[L, L], no_peaks);
    Analytic::new(linear_system(2), &before).feed(&mut rec, &[0.0, 0.5, 1.0], &[]);
    Analytic::new(linear_system(2), &after).feed(&mut rec, &[1.0, 1.5, 2.0], &[]);
    let out = rec.granules(&state_at(&after, 2, 2.0));
    assert_eq!(out[1].arrival_time, Some(1.0));
}

#[test]
fn invalid_specs_are_errors() {
    let bad_list = Recorder::new(&[L, S, L], spec(Selection::List(vec![0, 3])));
    assert!(matches!(
        bad_list,
        Err(ObserveError::GrainOutOfRange {
            index: 3,
            grains: 3
        })
    ));
    let mut no_arrivals = spec(Selection::All);
    no_arrivals.arrivals = false;
    no_arrivals.stop_when_arrived = true;
    assert!(matches!(
        Recorder::new(&[L, L], no_arrivals),
        Err(ObserveError::StopWithoutArrivals)
    ));
}

#[test]
fn list_is_reported_in_chain_order_once() {
    let motion = Analytic::new(linear_system(3), &linear_three);
    let mut rec = recorder(&[L, S, L], spec(Selection::List(vec![2, 0, 2])));
    motion.feed(&mut rec, &grid(0.0, 1.0, 0.1, &[]), &[]);
    let g = rec.granules(&state_at(&linear_three, 3, 1.0));
    let idx: Vec<usize> = g.iter().map(|g| g.index).collect();
    assert_eq!(idx, vec![1, 3]);
}

#[test]
fn observe_allocates_nothing() {
    let motion = Analytic::new(linear_system(3), &linear_three);
    let mut rec = recorder(&[L, S, L], spec(Selection::All));
    let mut counted = CountAllocations {
        inner: &mut rec,
        allocations: 0,
    };
    motion.feed(&mut counted, &grid(0.0, 2.5, 1e-2, &[]), &[]);
    assert_eq!(counted.allocations, 0);
}

#[test]
fn granule_serializes_as_a_json_row() {
    let row = Granule {
        index: 2,
        kind: Kind::Small,
        large_index: None,
        peak_velocity: 0.5,
        peak_time: Some(1.25),
        arrival_time: None,
        residence_time: None,
        final_velocity: 0.25,
    };
    let json = serde_json::to_string(&row).unwrap_or_default();
    assert_eq!(
        json,
        "{\"index\":2,\"kind\":\"small\",\"large_index\":null,\"peak_velocity\":0.5,\
         \"peak_time\":1.25,\"arrival_time\":null,\"residence_time\":null,\
         \"final_velocity\":0.25}"
    );
}

#[test]
fn arrival_on_a_step_whose_variable_is_not_time() {
    // One DOP853-style step (7-row continuous extension, components [x_1, x_2, v_1, v_2, t])
    // whose independent variable is not time: t(theta) = t0 + h (theta + 0.3 theta (1 -
    // theta)), v_1 = 1 - theta, v_2 = theta. v_2 - v_1 = 2 theta - 1 turns positive at
    // theta = 1/2, i.e. at t = t0 + 0.575 h.
    use crate::integrate::{Cover, FreeFlight, Interpolant};
    let (t0, h) = (2.0, 0.4);
    let system = linear_system(2);
    let y0 = [0.0, 0.0, 1.0, 0.0, t0];
    let mut coeffs = [0.0; 35];
    coeffs[..5].copy_from_slice(&[0.0, 0.0, -1.0, 1.0, h]);
    coeffs[9] = 0.3 * h;
    let zeros = [0.0; 2];
    let segment = Segment {
        system: &system,
        t0,
        t1: t0 + h,
        time_linear: false,
        interp: Interpolant::Rk {
            y0: &y0,
            coeffs: &coeffs,
            ncomp: 5,
        },
        slot: &[0, 1],
        integrated: &[0, 1],
        free: FreeFlight {
            x_ref: &zeros,
            v: &zeros,
            t_ref: &zeros,
        },
        events: &[],
        cover: Cover::All,
        interior: true,
    };
    let mut rec = recorder(&[L, L], spec(Selection::All));
    rec.observe(&segment);
    let out = rec.granules(&State::impact(2, 1.0));
    assert!(
        close(out[1].arrival_time, t0 + 0.575 * h, 1e-12),
        "{:?}",
        out[1]
    );
    // Peaks: v_1 is largest at the start, v_2 at the end (theta = 1, t = t0 + h).
    assert_eq!(out[0].peak_time, Some(t0));
    assert_eq!(out[1].peak_time, Some(t0 + h));
}

/// The recorder's bookkeeping without the shortcut: every peak and every arrival every step.
struct EveryGrain {
    peaks: EveryPeak,
    arrivals: Vec<Arrival>,
}

impl Observer for EveryGrain {
    fn observe(&mut self, segment: &Segment<'_>) -> Flow {
        self.peaks.observe(segment);
        for a in &mut self.arrivals {
            a.update(segment);
        }
        Flow::Continue
    }
}

/// What a peak reports: grain, velocity, time.
fn observed(peaks: &[Peak]) -> Vec<(usize, f64, Option<f64>)> {
    peaks
        .iter()
        .map(|p| (p.grain, p.velocity, p.time))
        .collect()
}

#[test]
fn taking_only_the_integrated_grains_changes_no_observable() {
    // A decorated chain long enough that most grains wait at rest, and long enough in time
    // that the wake has grains in free flight: the recorder, which visits only the grains a
    // step integrates (and those of the step before), must give bit-identical peaks and
    // arrivals to visiting every grain in every step.
    use crate::chain::Chain;
    use crate::integrate::{integrate, Settings, Until};
    let Ok(chain) = Chain::decorated(60, 0.3, 2.5) else {
        panic!("valid chain rejected")
    };
    let Ok(system) = System::of_chain(&chain) else {
        panic!("valid system rejected")
    };
    let init = State::impact(system.len(), 1.0);
    let settings = Settings::dop853(1e-10, Until::Time(80.0));
    let mut rec = recorder(chain.kinds(), spec(Selection::All));
    let Ok(run) = integrate(&system, &init, &settings, &mut rec) else {
        panic!("run failed")
    };
    let large = chain.large_indices();
    let mut every = EveryGrain {
        peaks: EveryPeak::new(system.len()),
        arrivals: large.windows(2).map(|w| Arrival::new(w[0], w[1])).collect(),
    };
    let Ok(again) = integrate(&system, &init, &settings, &mut every) else {
        panic!("run failed")
    };
    assert_eq!(run.counters, again.counters);
    let peaks = observed(rec.peaks.as_deref().unwrap_or(&[]));
    assert_eq!(peaks, observed(&every.peaks.peaks));
    // Skipping the steps in which a velocity cannot have risen to its peak changes nothing.
    let mut bounded = recorder(chain.kinds(), spec(Selection::All));
    bounded.bound_rises(&system, &init);
    let Ok(third) = integrate(&system, &init, &settings, &mut bounded) else {
        panic!("run failed")
    };
    assert_eq!(run.counters, third.counters);
    let held = bounded.peaks.as_deref().unwrap_or(&[]);
    assert_eq!(peaks, observed(held));
    // The test is a real one: some grains are held off past the end of the run.
    let past_end = held.iter().filter(|p| p.quiet_until > 80.0).count();
    assert!(past_end > 10, "held off past the end: {past_end}");
    let arrivals = rec.arrivals.as_deref().unwrap_or(&[]);
    assert_eq!(arrivals, every.arrivals.as_slice());
    // The scene is a real test: the pulse passed some grains, not all.
    let moved = every
        .peaks
        .peaks
        .iter()
        .filter(|p| p.time.is_some())
        .count();
    let arrived = every.arrivals.iter().filter(|a| a.time.is_some()).count();
    assert!(moved > 20 && moved < system.len(), "moved {moved}");
    assert!(
        arrived > 10 && arrived < large.len() - 1,
        "arrived {arrived}"
    );
}
