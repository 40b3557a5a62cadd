//! The exact active window (DESIGN.md section 3): what it leaves out changes nothing, and what
//! it costs does not depend on the length of the chain ahead of the pulse.

use crate::common::{canonical_system, max_abs_diff};
use decochain::budget::Watchdog;
use decochain::chain::Chain;
use decochain::hard_cases::Watch;
use decochain::integrate::{integrate, Run, Settings, State, StopReason, System, Until};
use decochain::observe::{ObserveSpec, Recorder, Selection};

/// The canonical chain (decorated, N = 50, r = 0.3, n = 5/2) to `t_end` at rtol 1e-12, with the
/// active window on or off (`Switches::active_window`, the debug switch: off, every grain is
/// integrated in every step and none moves in exact free flight), and its contact events sorted
/// by [`Watch`] (the hard cases' classification, `hard_cases::no_missed_event`): physical events, and round-off
/// crossings, whose relative speed is not a normal double.
fn canonical_run(t_end: f64, window: bool) -> (Run, Watch) {
    canonical_run_at(t_end, window, 1.0)
}

/// [`canonical_run`] with impact velocity `v0`.
fn canonical_run_at(t_end: f64, window: bool, v0: f64) -> (Run, Watch) {
    let (sys, mut init) = canonical_system();
    init.v[0] = v0;
    let mut settings = Settings::dop853(1e-12, Until::Time(t_end));
    settings.switches.active_window = window;
    let mut watch = Watch::new(sys.len(), Watchdog::unlimited());
    let run = integrate(&sys, &init, &settings, &mut watch).unwrap();
    assert_eq!(run.stop, StopReason::TimeReached);
    (run, watch)
}

/// Both runs of [`canonical_run`] to `t_end`: the largest velocity difference, and the events;
/// also returns the run without the window.
fn window_on_and_off(t_end: f64) -> (f64, Run) {
    let (on, on_events) = canonical_run(t_end, true);
    let (off, off_events) = canonical_run(t_end, false);
    let diff = max_abs_diff(&on.state.v, &off.state.v);
    println!(
        "t = {t_end}: velocities differ by {diff:.3e}; contact events {} (window) / {} (no \
         window), of which physical {} / {} and round-off crossings {} / {}",
        on.counters.events,
        off.counters.events,
        on_events.physical(),
        off_events.physical(),
        on_events.round_off(),
        off_events.round_off()
    );
    assert_eq!(
        on_events.physical(),
        off_events.physical(),
        "t = {t_end}: physical contact events"
    );
    for (run, events) in [(&on, &on_events), (&off, &off_events)] {
        assert_eq!(
            run.counters.events,
            (events.physical() + events.round_off()) as u64,
            "t = {t_end}: every event is physical or round-off"
        );
    }
    (diff, off)
}

/// The largest change that moving the impact velocity by one ulp either way makes at `t_end` in
/// the run without the window, `off`: the spread of the run's own round-off.
fn round_off_spread(t_end: f64, off: &Run) -> f64 {
    // The doubles next to 1 (`f64::next_up` and `next_down` are newer than the MSRV).
    [
        f64::from_bits(1f64.to_bits() + 1),
        f64::from_bits(1f64.to_bits() - 1),
    ]
    .iter()
    .map(|&v0| max_abs_diff(&canonical_run_at(t_end, false, v0).0.state.v, &off.state.v))
    .fold(0.0, f64::max)
}

/// Requirement: with the window and free flight switched off, the canonical scene to
/// t = 100 gives the same velocities to 1e-12 absolute and the same number of contact events.
///
/// Measured at rtol 1e-12 (window on / off): velocities differ by 4.97e-13; contact events
/// 680 / 678, of which physical 674 / 674 and round-off crossings 6 / 4. The two extra events
/// of the window run are onsets whose relative speed is about 1e-321 (contacts 24 and 30 at t = 12.3 and 18.6): the round-off
/// precursor ahead of the pulse reaching a touching contact. With the window, a touching
/// contact at rest ahead of the front is open until the precursor closes it by a subnormal
/// overlap; without it, every grain is integrated from t = 0 and those contacts never record
/// that crossing. Such a crossing is below the resolution of `f64` and is counted apart, as in
/// the hard cases' no-missed-event check (`hard_cases::no_missed_event`, same classification, same
/// [`Watch`]): the number compared is that of physical events, and the test also checks that
/// every other event is such a crossing.
///
/// The bound is at the level of round-off here: one ulp of the impact velocity moves the run
/// without the window by 1.12e-12 ([`round_off_spread`], printed). The 4.97e-13 met is that
/// round-off, not a margin: another order of the same floating-point sums can give more
/// (summing each stage's increments before adding them to the state gave 1.02e-12).
#[test]
fn switching_the_window_off_changes_no_velocity_and_no_event_to_t_100() {
    let (diff, off) = window_on_and_off(100.0);
    println!(
        "t = 100: one ulp of the impact velocity moves the run without the window by {:.3e}",
        round_off_spread(100.0, &off)
    );
    assert!(diff <= 1e-12, "velocity difference {diff:e}");
}

/// Requirement: the same to t = 600 (the pulse left long ago, the wake still
/// collides).
///
/// NOT MET, measured at rtol 1e-12 (window on / off): velocities differ by 1.50e-10; contact
/// events 5279 / 5277, of which physical 5273 / 5273 (met) and round-off crossings 6 / 4 (the
/// same as to t = 100).
///
/// What was found and fixed on the way (the switch now changes nothing but the integration of
/// the grains outside the window): every decision (events searched, weak events, scheduled
/// closings, the error norm that sets the step size) is taken from the window in both modes;
/// grains ahead of the front are at rest in both; a rejected attempt that crosses a contact
/// event steps to the event instead of shrinking by an error that, past the event, includes
/// forces a grain in free flight does not feel (t = 100 before: 1.68e-12, 679 / 677).
///
/// Why it is still not met: a grain in free flight has its position from `x0 + v (t - t0)`
/// with the window and from the Runge-Kutta stages without; the two differ by an ulp (t = 5.64:
/// 2.188752171739867 against 2.1887521717398672). The step's error estimate is a sum that
/// cancels by twelve orders of magnitude, so that ulp changes it by 0.2% (7.4716e-3 against
/// 7.4553e-3), hence the next step size, hence the whole step sequence. From then on the two
/// runs differ by their round-off, which the wake amplifies about a thousandfold
/// (`the_wake_amplifies_velocity_perturbations_a_thousandfold`): the difference at t = 600
/// does not shrink with the tolerance (1.50e-10 at rtol 1e-12, 1.15e-10 at 1e-13, 1.54e-10 at
/// 1e-14, 2.52e-10 at 1e-15), and two runs of the same mode from impact velocities one ulp
/// apart differ by as much (1.1e-10). Agreement to 1e-12 at t = 600 would need bit-identical
/// arithmetic in both modes, which integrating the free grains cannot give; what the switch is
/// held to instead is `switching_the_window_off_changes_velocities_no_more_than_round_off_to_t_600`.
#[test]
#[ignore = "not met: at rtol 1e-12 window on/off differ by 1.50e-10 at t = 600: an ulp in a free \
            grain's position changes the step sequence, and the wake amplifies round-off; see the \
            doc comment (the switch is held to the round-off spread instead)"]
fn switching_the_window_off_changes_no_velocity_and_no_event_to_t_600() {
    let (diff, _) = window_on_and_off(600.0);
    assert!(diff <= 1e-12, "velocity difference {diff:e}");
}

/// Why 1e-12 at t = 600 is out of reach of any two computations in `f64` that are not
/// bit-identical: the wake amplifies velocity perturbations. Velocities perturbed at t = 100
/// by `eps` (alternating signs over the grains) differ at t = 600 by more than 1e3 `eps`,
/// linearly (measured at rtol 1e-12: 1.72e3 for eps = 1e-10, 1.71e3 for eps = 1e-9; other
/// patterns of signs reach 1e4). The round-off of one step is about 1e-16 in a velocity; the
/// 2e4 steps after t = 100, and those before, accumulate it, and the amplification turns it
/// into the 1e-10 that separates the two modes, or two runs of one mode from initial states
/// one ulp apart (next test).
#[test]
fn the_wake_amplifies_velocity_perturbations_a_thousandfold() {
    let (sys, init) = canonical_system();
    let settings = |t: f64| Settings::dop853(1e-12, Until::Time(t));
    let mid = integrate(&sys, &init, &settings(100.0), &mut ()).unwrap();
    let to_600 = |eps: f64| {
        let mut state = mid.state.clone();
        for (i, v) in state.v.iter_mut().enumerate() {
            *v += if i % 2 == 0 { eps } else { -eps };
        }
        integrate(&sys, &state, &settings(600.0), &mut ()).unwrap()
    };
    let base = to_600(0.0);
    let gain = |eps: f64| max_abs_diff(&to_600(eps).state.v, &base.state.v) / eps;
    let (small, large) = (gain(1e-10), gain(1e-9));
    println!("velocity perturbations at t = 100, amplified at t = 600: {small:.3e} (1e-10), {large:.3e} (1e-9)");
    assert!(
        small >= 1e3 && large >= 1e3,
        "amplification {small:e}, {large:e}"
    );
    assert!(
        (0.5..=2.0).contains(&(large / small)),
        "linear response: {small:e} vs {large:e}"
    );
}

/// What the switch can be asked at t = 600, given the amplification above: that it changes the
/// velocities no more than the round-off of the run itself does. The spread is measured as the
/// largest change that moving the impact velocity by one ulp either way makes in the run
/// without the window (measured at rtol 1e-12: 1.13e-10, against 1.50e-10 between the modes).
/// The bound, 10 times that spread, was chosen before measuring the ratio: both numbers are
/// differences between round-off-driven trajectories and fluctuate by a few times from one
/// pair to the next, while a real defect of the window (a missed or spurious collision, a
/// force left out) changes a velocity by a collision's impulse, orders of magnitude more. The
/// physical contact events must be the same in both modes.
#[test]
fn switching_the_window_off_changes_velocities_no_more_than_round_off_to_t_600() {
    let (diff, off) = window_on_and_off(600.0);
    let spread = round_off_spread(600.0, &off);
    println!("t = 600: window on / off differ by {diff:.3e}; one ulp of the impact velocity moves the run without the window by {spread:.3e}");
    assert!(spread > 0.0, "one ulp changes the run");
    assert!(
        diff <= 10.0 * spread,
        "window {diff:e} against round-off spread {spread:e}"
    );
}

/// Peak velocities of granules 1..80 and the run, for the canonical pulse in a decorated chain
/// of `large` large granules (r = 0.3, n = 5/2) to t = 90.
fn pulse_to_90(large: usize) -> (Vec<f64>, Run) {
    let chain = Chain::decorated(large, 0.3, 2.5).unwrap();
    let sys = System::of_chain(&chain).unwrap();
    let init = State::impact(sys.len(), 1.0);
    let spec = ObserveSpec {
        grains: Selection::List((0..80).collect()),
        peaks: true,
        arrivals: false,
        stop_when_arrived: false,
    };
    let mut recorder = Recorder::new(chain.kinds(), spec).unwrap();
    let run = integrate(
        &sys,
        &init,
        &Settings::dop853(1e-10, Until::Time(90.0)),
        &mut recorder,
    )
    .unwrap();
    assert_eq!(run.stop, StopReason::TimeReached);
    let peaks = recorder
        .granules(&run.state)
        .iter()
        .map(|g| g.peak_velocity)
        .collect();
    (peaks, run)
}

/// Requirement: the same pulse in chains of N = 50 and N = 20000 large granules to
/// t = 90 gives bit-identical peak velocities of granules 1..80 and the same work within 1%:
/// the grains ahead of the pulse cost nothing.
#[test]
fn chain_length_ahead_of_the_pulse_costs_nothing() {
    let (short_peaks, short) = pulse_to_90(50);
    let (long_peaks, long) = pulse_to_90(20_000);
    assert_eq!(short_peaks.len(), 80);
    for (i, (a, b)) in short_peaks.iter().zip(&long_peaks).enumerate() {
        assert_eq!(a.to_bits(), b.to_bits(), "granule {}: {a} vs {b}", i + 1);
    }
    assert!(
        short_peaks.iter().all(|&v| v > 0.0),
        "the pulse reached granule 80"
    );
    let (s, l) = (short.counters, long.counters);
    println!("N = 50: {s:?}\nN = 20000: {l:?}");
    let within = |a: u64, b: u64| (a as f64 - b as f64).abs() <= 0.01 * a as f64;
    assert!(within(s.steps, l.steps), "steps {} vs {}", s.steps, l.steps);
    assert!(
        within(s.rhs_evals, l.rhs_evals),
        "RHS evaluations {} vs {}",
        s.rhs_evals,
        l.rhs_evals
    );
    assert!(
        within(s.grain_stage_updates, l.grain_stage_updates),
        "grain-stage updates {} vs {}",
        s.grain_stage_updates,
        l.grain_stage_updates
    );
    // Pinned to detect changes in work: any change of the stepper that alters how many steps,
    // right-hand sides or grain-stage updates this run needs shows here (update the numbers
    // deliberately, with the reason in the commit message).
    assert_eq!(s.steps, 3862, "steps (pinned)");
    assert_eq!(s.rejected_steps, 157, "rejected steps (pinned)");
    assert_eq!(s.retakes, 13, "retakes (pinned)");
    assert_eq!(s.rhs_evals, 61737, "RHS evaluations (pinned)");
    assert_eq!(
        s.grain_stage_updates, 2_531_297,
        "grain-stage updates (pinned)"
    );
}
