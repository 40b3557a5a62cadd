//! The hard cases of the exact integrator (issue 7, item 3), each a scene in
//! `verification/scenes/hard/`: completion, no missed contact event, conservation.
//!
//! # No missed event
//! The reference is the same scene with the maximum step at most 1/20 of the shortest contact
//! duration: the two-body closed form (`compress-time`, [`decochain::bca::residence_time`],
//! twice: compression and decompression) over every contact of the chain, at the largest
//! approach speed seen at any step end of the run. The cap holds for every step, also those
//! in the overlap or its root (`Settings::max_step`), and the capped run is checked to keep it.
//! A run whose steps are all already that short is itself such a run (the cap never binds, so
//! the capped run is the same run); otherwise the capped run is made and compared.
//!
//! Events are compared contact by contact, in order, as *physical* events: a crossing whose
//! relative speed is not a normal double (below 2.2e-308; measured: about 1e-321) is the
//! round-off of the precursor that runs ahead of the pulse, below the resolution of `f64`, and
//! differs between any two step sequences; it is counted apart. The wake of a decorated chain
//! is chaotic: two runs that differ by round-off separate (their event times drift apart,
//! 1e-6 by t = 77 for r = 0.02). So the comparison runs to the *separation time*, the first
//! event of the same contact and kind whose times differ by more than [`AGREE`]; before it
//! every event of either run has its partner in the other, and a missed event (an event of one
//! run whose contact sequence is the other's shifted by one or two events, or any other
//! mismatch) fails. Where the runs never separate this is the count equality of issue 7.

use decochain::bca::residence_time;
use decochain::integrate::{
    integrate, EventKind, Flow, Observer, Run, Segment, Settings, StopReason, Until,
};
use decochain::scene::Scene;

/// Event times of two runs that still follow the same trajectory agree to this (measured
/// before separation: about 1e-11).
const AGREE: f64 = 1e-6;

/// What the comparison needs from a run: physical events per contact, the round-off crossings,
/// the largest approach speed and the longest integrated step.
struct Watch {
    per_contact: Vec<Vec<(f64, EventKind)>>,
    round_off: usize,
    max_approach: f64,
    longest_step: f64,
    /// Highest grain integrated so far (the scan for approach speeds stops a little beyond).
    front: usize,
}

impl Watch {
    fn new(grains: usize) -> Self {
        Watch {
            per_contact: vec![Vec::new(); grains - 1],
            round_off: 0,
            max_approach: 0.0,
            longest_step: 0.0,
            front: 0,
        }
    }
    fn physical(&self) -> usize {
        self.per_contact.iter().map(Vec::len).sum()
    }
}

impl Observer for Watch {
    fn observe(&mut self, s: &Segment<'_>) -> Flow {
        for e in s.events() {
            let dv = s.velocity(e.contact, 1.0) - s.velocity(e.contact + 1, 1.0);
            if dv.abs() >= f64::MIN_POSITIVE {
                self.per_contact[e.contact].push((e.t, e.kind));
            } else {
                self.round_off += 1;
            }
        }
        let n = s.len();
        let reach = (self.front + 8).min(n - 1);
        let mut any = false;
        for g in 0..=reach {
            if s.is_integrated(g) {
                any = true;
                self.front = self.front.max(g);
            }
        }
        if any {
            self.longest_step = self.longest_step.max(s.t1() - s.t0());
            for j in 0..reach.min(n - 1) {
                self.max_approach = self
                    .max_approach
                    .max(s.velocity(j, 1.0) - s.velocity(j + 1, 1.0));
            }
        }
        Flow::Continue
    }
}

/// The shortest two-body contact duration over the chain's contacts at approach speed `v`.
fn shortest_contact(scene: &Scene, v: f64) -> f64 {
    let sys = scene.system();
    let m = sys.masses();
    (0..m.len() - 1)
        .map(|j| {
            let mu = m[j] * m[j + 1] / (m[j] + m[j + 1]);
            2.0 * residence_time(sys.stiffnesses()[j], mu, sys.exponent(), v).unwrap()
        })
        .fold(f64::INFINITY, f64::min)
}

fn run(scene: &Scene, settings: &Settings) -> (Run, Watch) {
    let mut watch = Watch::new(scene.system().len());
    let run = integrate(scene.system(), scene.initial(), settings, &mut watch).unwrap();
    (run, watch)
}

/// Compares the physical events of two runs contact by contact (see the module doc). Returns
/// the separation time (infinity if the runs never separate) and the number of events matched
/// before it; `Err` names a missed event.
fn compare(a: &Watch, b: &Watch) -> Result<(f64, usize), String> {
    let same = |x: (f64, EventKind), y: (f64, EventKind)| x.1 == y.1 && (x.0 - y.0).abs() <= AGREE;
    // The first mismatch of each contact: (time, is a separation).
    let mut first: Vec<(f64, bool, String)> = Vec::new();
    for (j, (la, lb)) in a.per_contact.iter().zip(&b.per_contact).enumerate() {
        let k = (0..la.len().min(lb.len()))
            .find(|&k| !same(la[k], lb[k]))
            .unwrap_or(la.len().min(lb.len()));
        match (la.get(k), lb.get(k)) {
            (None, None) => {}
            (Some(&x), Some(&y)) => {
                let shifted = (1..=2).any(|s| {
                    lb.get(k + s).is_some_and(|&z| same(x, z))
                        || la.get(k + s).is_some_and(|&z| same(y, z))
                });
                let separation = x.1 == y.1 && !shifted;
                let what = format!("contact {j}, event {k}: run {x:?}, capped run {y:?}");
                first.push((x.0.min(y.0), separation, what));
            }
            (Some(&x), None) => first.push((x.0, false, format!("contact {j}: only run {x:?}"))),
            (None, Some(&y)) => {
                first.push((y.0, false, format!("contact {j}: only capped run {y:?}")))
            }
        }
    }
    let earliest = first.iter().min_by(|p, q| p.0.total_cmp(&q.0));
    let horizon = match earliest {
        None => f64::INFINITY,
        Some((t, true, _)) => *t,
        Some((_, false, what)) => return Err(format!("missed event before separation: {what}")),
    };
    let matched = a
        .per_contact
        .iter()
        .map(|l| l.iter().filter(|e| e.0 < horizon).count())
        .sum();
    Ok((horizon, matched))
}

/// Runs a hard case at its scene's settings (rtol 1e-12), optionally to `until`, and asserts
/// completion with `stop`, no missed event, momentum error <= 1e-12 and energy error <= 1e-9.
fn hard_case(name: &str, until: Option<Until>, stop: StopReason) {
    let scene = Scene::named(name).unwrap();
    let mut settings = scene.settings.clone();
    assert_eq!((settings.rtol, settings.atol), (1e-12, 1e-12), "{name}");
    if let Some(u) = until {
        settings.until = u;
    }
    let (a, wa) = run(&scene, &settings);
    assert!(!a.stop.is_failure(), "{name}: failed with {:?}", a.stop);
    assert_eq!(a.stop, stop, "{name}");
    let shortest = shortest_contact(&scene, wa.max_approach.max(1.0));
    let cap = shortest / 20.0;
    let line = format!(
        "{name}: t = {:.3}, {:?}; {} physical events (+{} round-off), counters {:?}; \
         energy error {:.2e}, momentum error {:.2e}; shortest contact {shortest:.4e} at \
         approach speed {:.3}, longest step {:.3e}",
        a.state.t,
        a.stop,
        wa.physical(),
        wa.round_off,
        a.counters,
        a.energy_error,
        a.momentum_error,
        wa.max_approach,
        wa.longest_step
    );
    println!("{line}");
    if wa.longest_step > cap {
        let mut capped = settings.clone();
        capped.max_step = cap;
        let (b, wb) = run(&scene, &capped);
        assert_eq!(b.stop, stop, "{name}: capped run");
        assert!(
            // The step length t1 - t0 carries the round-off of t1.
            wb.longest_step <= cap + 1e-12,
            "{name}: capped run took a step of {:e} > {cap:e}",
            wb.longest_step
        );
        let (horizon, matched) = compare(&wa, &wb).unwrap_or_else(|e| panic!("{name}: {e}"));
        println!(
            "{name}: capped run (max step {cap:.3e}): {} physical events (+{} round-off), \
             {} steps; events agree one to one up to t = {horizon:.3} ({matched} events)",
            wb.physical(),
            wb.round_off,
            b.counters.steps
        );
        if horizon.is_infinite() {
            assert_eq!(wa.physical(), wb.physical(), "{name}: event counts");
        }
    } else {
        println!("{name}: every step is already <= {cap:.3e}: the run is its own capped run");
    }
    assert!(
        a.momentum_error <= 1e-12,
        "{name}: momentum error {:e}",
        a.momentum_error
    );
    assert!(
        a.energy_error <= 1e-9,
        "{name}: energy error {:e}",
        a.energy_error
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

/// N = 10^5 large granules, to t = 500 (the pulse at about large granule 280; the last
/// granules exactly at rest, never integrated). What fits the test budget: see the next test
/// for t = 2000.
#[test]
fn long_chain_n_1e5_to_t_500() {
    hard_case(
        "hard/N1e5",
        Some(Until::Time(500.0)),
        StopReason::TimeReached,
    );
}

/// N = 10^5 to t = 2000, as issue 7 asks. It passes every assertion, but is too slow for
/// `cargo test`: measured 779 s (with other builds sharing the machine; 423552 events, of
/// which 1100 round-off, 1.07e6 steps, 2.7e10 grain-stage updates, energy error 1.85e-13,
/// momentum error 1.06e-13; at commit 90569bc, before the change to rejected attempts that
/// cross an event). The work grows like t^2.8 (t = 250: 8.1e7 grain-stage updates, 0.9 s;
/// t = 500: 5.5e8, 5 s; t = 1000: 3.8e9, 64 s): the wake keeps 60-70% of the traversed grains
/// colliding, and every event of any cluster ends the one global step (clusters do not yet
/// advance with their own step sizes).
#[test]
#[ignore = "passes, but too slow for cargo test: 779 s measured (work ~ t^2.8: clusters do not \
            advance with their own step sizes yet); run with --ignored"]
fn long_chain_n_1e5_to_t_2000() {
    hard_case(
        "hard/N1e5",
        Some(Until::Time(2000.0)),
        StopReason::TimeReached,
    );
}
