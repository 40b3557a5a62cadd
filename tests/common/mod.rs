//! Shared helpers of the integration tests: reference data and small observers.
#![allow(dead_code)]

use decochain::chain::Chain;
use decochain::integrate::{Flow, Observer, Segment, State, System};

/// The canonical scene's reference velocities at t = 100 (tests/data, see PROVENANCE.md).
pub fn canonical_reference() -> Vec<f64> {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/canonical-decorated-N50-r0.3-t100-velocities.txt"
    );
    let text = std::fs::read_to_string(path).expect("tests/data reference file is missing");
    text.lines()
        .map(|l| l.trim().parse::<f64>().expect("reference value"))
        .collect()
}

/// The canonical chain: decorated, N = 50, r = 0.3, n = 5/2.
pub fn canonical_system() -> (System, State) {
    let chain = Chain::decorated(50, 0.3, 2.5).unwrap();
    let sys = System::of_chain(&chain).unwrap();
    let init = State::impact(sys.len(), 1.0);
    (sys, init)
}

pub fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// Least-squares slope of y against x.
pub fn slope(x: &[f64], y: &[f64]) -> f64 {
    decochain::stats::line_fit(x, y)
        .expect("a line through at least two distinct x")
        .slope
}

/// Records the first time the relative velocity v_a - v_b of two grains falls from > 0 to
/// <= 0 (maximum compression of their contact), by bisection on the dense output.
pub struct MaxCompression {
    pub a: usize,
    pub b: usize,
    pub time: Option<f64>,
}

impl Observer for MaxCompression {
    fn observe(&mut self, s: &Segment<'_>) -> Flow {
        if self.time.is_some() {
            return Flow::Continue;
        }
        let g = |th: f64| s.velocity(self.a, th) - s.velocity(self.b, th);
        if g(0.0) > 0.0 && g(1.0) <= 0.0 {
            let (mut lo, mut hi) = (0.0, 1.0);
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if g(mid) > 0.0 {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            self.time = Some(s.time(0.5 * (lo + hi)));
        }
        Flow::Continue
    }
}

/// Peak velocity of every grain over the run (step ends plus acceleration roots).
pub struct Peaks {
    pub v: Vec<f64>,
}

impl Observer for Peaks {
    fn observe(&mut self, s: &Segment<'_>) -> Flow {
        for i in 0..s.len() {
            let mut best = self.v[i].max(s.velocity(i, 1.0));
            let a = |th: f64| s.acceleration(i, th);
            let samples = 8;
            for k in 0..samples {
                let (t0, t1) = (k as f64 / samples as f64, (k + 1) as f64 / samples as f64);
                if a(t0) > 0.0 && a(t1) <= 0.0 {
                    let (mut lo, mut hi) = (t0, t1);
                    for _ in 0..100 {
                        let mid = 0.5 * (lo + hi);
                        if a(mid) > 0.0 {
                            lo = mid;
                        } else {
                            hi = mid;
                        }
                    }
                    best = best.max(s.velocity(i, 0.5 * (lo + hi)));
                }
            }
            self.v[i] = best;
        }
        Flow::Continue
    }
}

/// Arrival times: first t at which v_k - v_{k-1} crosses from <= 0 to > 0 with v_k > 1e-6.
pub struct Arrivals {
    pub t: Vec<Option<f64>>,
}

impl Arrivals {
    pub fn new(n: usize) -> Self {
        Arrivals { t: vec![None; n] }
    }
}

impl Observer for Arrivals {
    fn observe(&mut self, s: &Segment<'_>) -> Flow {
        for k in 1..s.len() {
            if self.t[k].is_some() {
                continue;
            }
            let g = |th: f64| s.velocity(k, th) - s.velocity(k - 1, th);
            let samples = 8;
            for i in 0..samples {
                let (a, b) = (i as f64 / samples as f64, (i + 1) as f64 / samples as f64);
                if g(a) <= 0.0 && g(b) > 0.0 && s.velocity(k, b) > 1e-6 {
                    let (mut lo, mut hi) = (a, b);
                    for _ in 0..100 {
                        let mid = 0.5 * (lo + hi);
                        if g(mid) > 0.0 {
                            hi = mid;
                        } else {
                            lo = mid;
                        }
                    }
                    self.t[k] = Some(s.time(hi));
                    break;
                }
            }
        }
        Flow::Continue
    }
}

/// Two observers at once.
pub struct Both<'a, A: Observer, B: Observer>(pub &'a mut A, pub &'a mut B);

impl<A: Observer, B: Observer> Observer for Both<'_, A, B> {
    fn observe(&mut self, s: &Segment<'_>) -> Flow {
        self.0.observe(s);
        self.1.observe(s);
        Flow::Continue
    }
}
