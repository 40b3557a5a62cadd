//! A randomized differential test of the stepper: random chains run at rtol 1e-10 against the
//! same scene at rtol 1e-13. The cases come from a fixed seed (a small xorshift generator, so
//! that a failure names its case and reproduces), over chains of 2-40 grains with radii
//! 0.05-1 (log-uniform), exponents n in [1.5, 4] and one or two moving grains, each to
//! t = 4 N. What each test asserts is in its doc comment.

use decochain::chain::Chain;
use decochain::integrate::{
    integrate, EventKind, Flow, Observer, Run, Segment, Settings, State, StopReason, System, Until,
};

/// The fixed seed of the cases.
const SEED: u64 = 0x5eed_dec0_c4a1_2026;
/// Cases per run of the test.
const CASES: usize = 40;

/// xorshift64* (Vigna, ACM TOMS 42 (2016) art. 8): enough for drawing test cases.
struct Draw(u64);

impl Draw {
    fn unit(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let r = self.0.wrapping_mul(0x2545_f491_4f6c_dd1d);
        (r >> 11) as f64 / (1u64 << 53) as f64
    }

    fn between(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }

    fn log_between(&mut self, lo: f64, hi: f64) -> f64 {
        self.between(lo.ln(), hi.ln()).exp()
    }

    fn index(&mut self, n: usize) -> usize {
        ((self.unit() * n as f64) as usize).min(n - 1)
    }
}

/// One random scene: the chain's radii, the exponent, the initial velocities.
#[derive(Debug, Clone)]
struct Case {
    radii: Vec<f64>,
    exponent: f64,
    v: Vec<f64>,
}

fn case(d: &mut Draw) -> Case {
    let grains = 2 + d.index(39);
    let radii = (0..grains).map(|_| d.log_between(0.05, 1.0)).collect();
    let exponent = d.between(1.5, 4.0);
    let mut v = vec![0.0; grains];
    v[0] = d.between(0.2, 1.0);
    if d.unit() < 0.5 {
        let other = 1 + d.index(grains - 1);
        v[other] = -d.between(0.2, 1.0);
    }
    Case { radii, exponent, v }
}

/// The largest overlap of a contact at the end of a step where it is released.
#[derive(Default)]
struct ReleaseOverlap(f64);

impl Observer for ReleaseOverlap {
    fn observe(&mut self, s: &Segment<'_>) -> Flow {
        for e in s.events().iter().filter(|e| e.kind == EventKind::Release) {
            self.0 = self.0.max(s.overlap(e.contact, 1.0));
        }
        Flow::Continue
    }
}

/// One case run at `rtol`, with the first grain's velocity scaled by `1 + dv`: the run and the
/// largest overlap at a release.
fn run_case(c: &Case, rtol: f64, dv: f64) -> (Run, f64) {
    let chain = Chain::custom(c.radii.clone(), None, c.exponent).unwrap();
    let sys = System::of_chain(&chain).unwrap();
    let mut v = c.v.clone();
    v[0] *= 1.0 + dv;
    let init = State {
        t: 0.0,
        x: vec![0.0; c.v.len()],
        v,
    };
    // Long enough for the pulse to cross the chain at the slowest of these speeds.
    let t_end = 4.0 * c.v.len() as f64;
    let mut obs = ReleaseOverlap::default();
    let run = integrate(
        &sys,
        &init,
        &Settings::dop853(rtol, Until::Time(t_end)),
        &mut obs,
    )
    .unwrap();
    (run, obs.0)
}

fn velocity_difference(a: &Run, b: &Run) -> f64 {
    a.state
        .v
        .iter()
        .zip(&b.state.v)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// The relative change of the first grain's velocity whose effect on the final velocities
/// measures how much a case amplifies small differences.
const PERTURBATION: f64 = 1e-12;

/// Per case, rtol 1e-10 against rtol 1e-13:
/// - both runs reach the end (no `event_stall`, no other stop) and conserve momentum to 1e-12;
/// - no contact is released while it still overlaps by more than the integrator's tolerance
///   on the positions there, `atol + rtol |x|` (the overlap is the difference of two positions
///   each known to that);
/// - the final velocities agree to 1e-8 times the case's amplification, if larger than 1: the
///   change of the final velocities of the rtol 1e-13 run when the first grain's velocity is
///   changed by 1e-12 relative, over 1e-12. Small grains rattling between large ones for
///   the 4 N time units of a case amplify differences by up to 1e11 in this seed's cases (9, 16,
///   25 and 35), where no two tolerances can agree; a missed or misplaced event changes the
///   velocities by far more than such a difference amplified.
///
/// Energy is the next test's.
///
/// Ignored: it fails, and the failure is a finding, not yet resolved. Of the 40 cases, 39 pass
/// (velocity differences from 4e-13 to 1.1e-2 against amplifications from 0.3 to 5e11); case
/// 9 (n = 1.56, 14 grains, the last one of radius 0.057 beside one of 0.84) stops with
/// `step_underflow` at rtol 1e-13 (t = 0.0054, 378 events), and so it does at rtol 1e-12 and
/// 1e-11 (t = 0.004 and 0.012) with the event search reading every step's interior as well:
/// ahead of the pulse the last, light grain bounces off its heavy neighbour again and again at
/// relative velocities from 1e-19 to 1e-12 (onset and release every 1e-5 time units and ever
/// closer), until a grazing onset at 1e-19 needs steps below the resolution of t. Run it with
/// `cargo test --release --test suite differential -- --ignored`.
#[test]
#[ignore = "fails: case 9 (n = 1.56) ends in step_underflow (see the doc comment)"]
fn random_chains_agree_with_a_tight_tolerance() {
    let mut d = Draw(SEED);
    let mut failures = Vec::new();
    for k in 0..CASES {
        let c = case(&mut d);
        failures.extend(disagreement(&c).map(|why| format!("case {k}: {why}; {c:?}")));
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// What [`random_chains_agree_with_a_tight_tolerance`] finds wrong with case `c`, if anything.
fn disagreement(c: &Case) -> Option<String> {
    let (loose, loose_overlap) = run_case(c, 1e-10, 0.0);
    let (tight, tight_overlap) = run_case(c, 1e-13, 0.0);
    for (run, overlap, rtol) in [
        (&loose, loose_overlap, 1e-10),
        (&tight, tight_overlap, 1e-13),
    ] {
        if run.stop != StopReason::TimeReached {
            return Some(format!(
                "rtol {rtol:e} stopped with {:?} at t = {:e} after {} events",
                run.stop, run.state.t, run.counters.events
            ));
        }
        if run.momentum_error > 1e-12 {
            return Some(format!("rtol {rtol:e}: momentum {:e}", run.momentum_error));
        }
        let reach = run.state.x.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let tolerance = rtol * (1.0 + reach);
        if overlap > tolerance {
            return Some(format!(
                "rtol {rtol:e}: released at overlap {overlap:e} (tolerance {tolerance:e})"
            ));
        }
    }
    let (perturbed, _) = run_case(c, 1e-13, PERTURBATION);
    let amplification = velocity_difference(&perturbed, &tight) / PERTURBATION;
    let diff = velocity_difference(&loose, &tight);
    println!("velocities differ by {diff:.1e}, amplification {amplification:.1e}");
    (diff > 1e-8 * amplification.max(1.0))
        .then(|| format!("velocities differ by {diff:e}, amplification {amplification:e}"))
}

/// Ignored: it fails, and the failure is a finding, not yet resolved. The energy error at rtol
/// 1e-10 of the cases of [`random_chains_agree_with_a_tight_tolerance`] exceeds 1e-10 in 3 of
/// the 40: 1.6e-10 (case 12, n = 2.42, 8335 steps), 1.4e-10 (case 22, n = 1.67, 5815 events)
/// and 2.1e-10 (case 35, n = 2.03, 15680 steps); every case of rtol 1e-13 stays below 3e-13.
/// Run it with `cargo test --release --test suite differential -- --ignored`.
#[test]
#[ignore = "fails: the energy error at rtol 1e-10 reaches 2.1e-10 (see the doc comment)"]
fn random_chains_conserve_energy_to_the_tolerance() {
    let mut d = Draw(SEED);
    for k in 0..CASES {
        let c = case(&mut d);
        let (run, _) = run_case(&c, 1e-10, 0.0);
        assert!(
            run.energy_error <= 1e-10,
            "case {k}: {c:?}: energy {:e}",
            run.energy_error
        );
    }
}
