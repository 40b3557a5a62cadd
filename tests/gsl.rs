//! GSL odeiv2 as a bench peer (feature `gsl`): it integrates our right-hand side to the accuracy
//! its tolerance promises, against our integrator and against the independent reference of the
//! canonical scene, and its work counters follow GSL's own accounting.
//!
//! The bounds were measured with GSL 2.7 (Debian's `libgsl-dev`) and the first trial step
//! `bench::peers::GSL_INITIAL_STEP` = 1e-6. Without event location, a step that straddles a
//! contact change lands differently when anything in the step sequence changes: over first
//! trial steps from 1e-9 to 0.1 the errors below scatter as given beside each bound, while the
//! steps and RHS evaluations change by under 5 %. The bounds leave room for that scatter (a
//! different GSL or libm build changes the step sequence the same way), not for a wrong
//! right-hand side, which would miss them by orders of magnitude.

use decochain::bench::peers::{run, Peer, PeerRun};
use decochain::budget::Watchdog;
use decochain::chain::Chain;
use decochain::integrate::{integrate, Settings, State, System, Until};
use decochain::work_precision::{
    canonical_reference, canonical_system, max_abs_error, CANONICAL_T_END,
};

/// End time of the three-grain runs: both contacts have opened and the grains fly apart.
const THREE_GRAIN_T_END: f64 = 10.0;
/// Max |v_GSL - v_ours| on the three-grain chain, rk8pd at tol 1e-12 against ours at rtol
/// 1e-13. Measured 1.42e-12 (0.94e-12 to 2.69e-12 over first trial steps); ours at 1e-13 is
/// within 3.2e-14 of ours at 1e-12 and 1e-14, so the difference is GSL's own error. Bound:
/// 3.5x the measured value.
const THREE_GRAIN_RK8PD_BOUND: f64 = 5e-12;
/// Relative energy error of that run: measured 6.3e-14 (7.9e-14 to 1.25e-13 over first trial
/// steps). Bound: 8x the largest.
const THREE_GRAIN_RK8PD_ENERGY_BOUND: f64 = 1e-12;
/// rkf45 at tol 1e-8 on the canonical scene, max velocity error against the reference:
/// measured 1.81e-6 (1.0e-6 to 1.8e-6 over first trial steps), two orders of magnitude above
/// the tolerance (the steps across contact changes, which no event location shortens). The
/// range: about a decade either side.
const CANONICAL_RKF45_1E8_RANGE: (f64, f64) = (1e-7, 1e-5);
/// rkf45 at tol 1e-10: measured 4.60e-8 (6.7e-9 to 4.6e-8 over first trial steps; the
/// reference's provenance reports 7e-9 from an independent GSL run). The range: about a
/// decade either side of that spread.
const CANONICAL_RKF45_1E10_RANGE: (f64, f64) = (5e-10, 5e-7);
/// rk8pd at tol 1e-14: measured 4.74e-12 (1.75e-12 to 1.67e-11 over first trial steps; the
/// provenance reports 4e-12). The range: about a decade either side of that spread.
const CANONICAL_RK8PD_1E14_RANGE: (f64, f64) = (2e-13, 2e-10);

/// RHS evaluations per step attempt, rejected attempts included: rkf45's 6 stages reuse the
/// derivative at the end of the previous step (GSL evaluates it as `dydt_out`) as the first,
/// so 5 stages plus `dydt_out`; rk8pd's 13 stages likewise 12 plus `dydt_out`. One more
/// evaluation starts the run.
fn evals_per_attempt(peer: Peer) -> u64 {
    match peer {
        Peer::GslRkf45 => 6,
        Peer::GslRk8pd => 13,
        other => panic!("{other:?} is not a GSL peer"),
    }
}

fn gsl(peer: Peer, system: &System, state: &State, t_end: f64, tol: f64) -> PeerRun {
    let r = run(peer, system, state, t_end, tol, Watchdog::unlimited());
    assert_eq!(r.stopped, None, "{peer:?} at {tol:e}");
    assert_eq!(
        r.state.t, t_end,
        "{peer:?} at {tol:e}: GSL ends exactly at t_end"
    );
    let per = evals_per_attempt(peer);
    assert!(r.steps > 0, "{peer:?} at {tol:e}: no step counted");
    assert_eq!(
        (r.rhs_evals - 1) % per,
        0,
        "{peer:?} at {tol:e}: {} evaluations are not 1 + {per} per attempt",
        r.rhs_evals
    );
    assert!(
        (r.rhs_evals - 1) / per >= r.steps,
        "{peer:?} at {tol:e}: fewer attempts than accepted steps"
    );
    r
}

fn assert_in(label: &str, value: f64, (low, high): (f64, f64)) {
    assert!(
        (low..=high).contains(&value),
        "{label}: {value:.3e} outside [{low:e}, {high:e}]"
    );
}

#[test]
fn rk8pd_at_1e12_agrees_with_ours_at_1e13_on_the_three_grain_chain() {
    let chain = Chain::three_grain(0.3, 2.5).unwrap();
    let system = System::of_chain(&chain).unwrap();
    let state = State::impact(system.len(), 1.0);
    let until = Until::Time(THREE_GRAIN_T_END);
    let ours = integrate(&system, &state, &Settings::dop853(1e-13, until), &mut ()).unwrap();
    assert!(!ours.stop.is_failure(), "{}", ours.stop.name());
    let r = gsl(Peer::GslRk8pd, &system, &state, THREE_GRAIN_T_END, 1e-12);
    let diff = max_abs_error(&r.state.v, &ours.state.v);
    assert!(
        diff <= THREE_GRAIN_RK8PD_BOUND,
        "rk8pd at 1e-12 differs from ours at 1e-13 by {diff:.3e}"
    );
    assert!(
        r.energy_error <= THREE_GRAIN_RK8PD_ENERGY_BOUND,
        "energy error {:.3e}",
        r.energy_error
    );
}

#[test]
fn rkf45_and_rk8pd_reach_the_errors_gsl_gives_on_the_canonical_scene() {
    let (system, state) = canonical_system().unwrap();
    let reference = canonical_reference().unwrap();
    for (peer, tol, range) in [
        (Peer::GslRkf45, 1e-8, CANONICAL_RKF45_1E8_RANGE),
        (Peer::GslRkf45, 1e-10, CANONICAL_RKF45_1E10_RANGE),
        (Peer::GslRk8pd, 1e-14, CANONICAL_RK8PD_1E14_RANGE),
    ] {
        let r = gsl(peer, &system, &state, CANONICAL_T_END, tol);
        let error = max_abs_error(&r.state.v, &reference);
        assert_in(&format!("{peer:?} at {tol:e}"), error, range);
    }
}

#[test]
fn the_gsl_peers_are_registered_with_their_keys() {
    for (peer, key) in [(Peer::GslRkf45, "gsl-rkf45"), (Peer::GslRk8pd, "gsl-rk8pd")] {
        assert!(Peer::ALL.contains(&peer));
        assert_eq!(peer.key(), key);
        assert_eq!(Peer::from_key(key), Some(peer));
    }
}

/// The GSL loop itself (`bench::gsl::run`): budget, end time, bad input.
mod raw {
    use decochain::bench::gsl::*;
    use decochain::budget::Watchdog;
    use decochain::integrate::State;
    use decochain::integrate::System;
    use decochain::work_precision::canonical_system;
    use std::cell::RefCell;
    use std::time::Duration;

    fn impact_state(system: &System) -> Vec<f64> {
        let s = State::impact(system.len(), 1.0);
        s.x.iter().chain(&s.v).copied().collect()
    }

    #[test]
    fn a_spent_budget_stops_after_the_first_step() {
        let (system, _) = canonical_system().unwrap();
        let budget = RefCell::new(Watchdog::new(Duration::ZERO, u64::MAX));
        let y0 = impact_state(&system);
        let r = run(Stepper::Rk8pd, &system, &budget, 0.0, 100.0, 1e-10, y0);
        assert_eq!(r.steps, 1);
        // One evaluation to start, 13 per attempt (a rejected first attempt adds 13).
        assert!(
            r.rhs_evals >= 14 && (r.rhs_evals - 1) % 13 == 0,
            "{}",
            r.rhs_evals
        );
        assert!(r.t > 0.0 && r.t < 100.0 && r.error.is_none());
        assert!(budget.borrow().stopped.is_some());
    }

    #[test]
    fn each_stepper_reaches_the_end_time_exactly() {
        let (system, _) = canonical_system().unwrap();
        for stepper in [Stepper::Rkf45, Stepper::Rk8pd] {
            let budget = RefCell::new(Watchdog::unlimited());
            let y0 = impact_state(&system);
            let r = run(stepper, &system, &budget, 0.0, 2.0, 1e-8, y0);
            assert_eq!((r.t, r.error.as_deref()), (2.0, None), "{stepper:?}");
            assert!(r.steps > 10 && r.rhs_evals >= 6 * r.steps, "{stepper:?}");
            assert_eq!(r.y.len(), 2 * system.len());
        }
    }

    #[test]
    fn a_state_of_the_wrong_length_is_an_error_before_gsl_sees_it() {
        let (system, _) = canonical_system().unwrap();
        let budget = RefCell::new(Watchdog::unlimited());
        let r = run(
            Stepper::Rk8pd,
            &system,
            &budget,
            0.0,
            1.0,
            1e-8,
            vec![0.0; 3],
        );
        assert_eq!((r.steps, r.rhs_evals, r.t), (0, 0, 0.0));
        assert!(r
            .error
            .is_some_and(|e| e.contains("3 components for 99 grains")));
    }

    #[test]
    fn a_tolerance_gsl_rejects_is_an_error_not_an_abort() {
        let (system, _) = canonical_system().unwrap();
        let budget = RefCell::new(Watchdog::unlimited());
        let y0 = impact_state(&system);
        let r = run(Stepper::Rkf45, &system, &budget, 0.0, 1.0, -1.0, y0);
        assert!(r.error.is_some_and(|e| e.starts_with("failed")));
    }
}
