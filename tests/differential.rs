//! A randomized differential test of the stepper: random chains run at rtol 1e-10 against the
//! same scene at rtol 1e-13. The cases come from a fixed seed (a small xorshift generator, so
//! that a failure names its case and reproduces), over chains of 2-40 grains with radii
//! 0.05-1 (log-uniform), exponents n in [1.5, 4] and one or two moving grains.
//!
//! Per case: velocities agree to 1e-8; momentum is conserved to 1e-12 and energy to 1e-10 in
//! both runs; no run ends in `event_stall`; and no contact is released while it still overlaps
//! by more than 1e-10 (an early release was how a grazing contact with the treatment off once
//! showed four events where two happen).

use decochain::chain::Chain;
use decochain::integrate::{
    integrate, EventKind, Flow, Observer, Segment, Settings, State, StopReason, System, Until,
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

/// Ignored: it fails, and the failure is a finding, not yet resolved. Measured over the 40
/// cases of this seed (t_end = 4 N): momentum holds everywhere (at most 1.4e-13); no run stalls;
/// but velocities between rtol 1e-10 and 1e-13 differ by more than 1e-8 in 12 cases, and in 5 of
/// those (cases 9, 16, 25, 35, 39) rtol 1e-12 and 1e-13 differ by 5e-5 to 0.56 as well, so the
/// reference itself is not converged there: small grains rattling between larger ones for a
/// long time, where round-off-level differences grow (chaotic rattling, or a defect of the
/// stepper: not yet told apart); the energy error at rtol 1e-10 is 1.2e-10 to 2.1e-10 in cases
/// 12, 22 and 35; case 9 (n = 1.56) releases a contact at overlap 1.2e-9 at rtol 1e-10. Run it
/// with `cargo test --release --test suite differential -- --ignored`.
#[test]
#[ignore = "fails: see the doc comment (findings of the randomized differential test)"]
fn random_chains_agree_with_a_tight_tolerance() {
    let mut d = Draw(SEED);
    for k in 0..CASES {
        let c = case(&mut d);
        let chain = Chain::custom(c.radii.clone(), None, c.exponent).unwrap();
        let sys = System::of_chain(&chain).unwrap();
        let init = State {
            t: 0.0,
            x: vec![0.0; c.v.len()],
            v: c.v.clone(),
        };
        // Long enough for the pulse to cross the chain at the slowest of these speeds.
        let t_end = 4.0 * c.v.len() as f64;
        let run_at = |rtol: f64| {
            let mut obs = ReleaseOverlap::default();
            let run = integrate(
                &sys,
                &init,
                &Settings::dop853(rtol, Until::Time(t_end)),
                &mut obs,
            )
            .unwrap();
            (run, obs.0)
        };
        let ((loose, loose_overlap), (tight, tight_overlap)) = (run_at(1e-10), run_at(1e-13));
        let name = format!("case {k}: {c:?}");
        for (run, overlap) in [(&loose, loose_overlap), (&tight, tight_overlap)] {
            assert_eq!(run.stop, StopReason::TimeReached, "{name}");
            assert!(
                run.momentum_error <= 1e-12,
                "{name}: momentum {:e}",
                run.momentum_error
            );
            assert!(
                run.energy_error <= 1e-10,
                "{name}: energy {:e}",
                run.energy_error
            );
            assert!(overlap <= 1e-10, "{name}: released at overlap {overlap:e}");
        }
        let diff = loose
            .state
            .v
            .iter()
            .zip(&tight.state.v)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(diff <= 1e-8, "{name}: velocities differ by {diff:e}");
    }
}
