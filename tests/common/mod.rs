//! Shared helpers of the integration tests: reference data and small observers.
#![allow(dead_code)]

use decochain::chain::{Chain, Kind};
use decochain::integrate::{Flow, Observer, Segment, State, System};
use decochain::observe::{ObserveSpec, Recorder, Selection};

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
pub fn canonical_chain() -> Chain {
    Chain::decorated(50, 0.3, 2.5).unwrap()
}

/// The canonical chain's system and the paper's initial state (v = 1 on granule 1).
pub fn canonical_system() -> (System, State) {
    let chain = canonical_chain();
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
    decochain::numerics::line_fit(x, y)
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

/// A [`Recorder`] of every granule of a chain of `kinds`, with peaks and/or arrivals.
pub fn recorder(kinds: &[Kind], peaks: bool, arrivals: bool) -> Recorder {
    let spec = ObserveSpec {
        grains: Selection::All,
        peaks,
        arrivals,
        stop_when_arrived: false,
    };
    Recorder::new(kinds, spec).unwrap()
}

/// Two grains, the first hitting the second at rest with velocity `v`: the force law of the
/// integrator with stiffness `zeta`.
pub fn two_body(m1: f64, m2: f64, n: f64, zeta: f64, v: f64) -> (System, State) {
    let sys = System::new(vec![m1, m2], vec![zeta], n).unwrap();
    (sys, State::impact(2, v))
}

/// The exact velocities after a two-body collision of `m1` at `v` with `m2` at rest.
pub fn two_body_final_velocities(m1: f64, m2: f64, v: f64) -> [f64; 2] {
    [v * (m1 - m2) / (m1 + m2), v * 2.0 * m1 / (m1 + m2)]
}

/// The exact time from contact to maximum compression of a two-body collision at relative
/// speed `v` (the integrator's own equations, solved in closed form: `compress-time` of
/// [`decochain::bca::residence_time`] with the reduced mass). The contact lasts twice as long.
pub fn exact_compression_time(m1: f64, m2: f64, n: f64, zeta: f64, v: f64) -> f64 {
    let mu = m1 * m2 / (m1 + m2);
    decochain::bca::residence_time(zeta, mu, n, v).unwrap()
}

/// Asserts the conservation bounds of the integrator issue: relative energy error at most
/// `energy`, momentum error at most 1e-12.
pub fn assert_conserved(label: &str, run: &decochain::integrate::Run, energy: f64) {
    assert!(
        run.energy_error <= energy,
        "{label}: energy error {:e}",
        run.energy_error
    );
    assert!(
        run.momentum_error <= 1e-12,
        "{label}: momentum error {:e}",
        run.momentum_error
    );
}

/// What a reviewer should never read in the harness's outputs: Rust's debug text of an
/// optional value (`Some(`, `None`), a non-number printed as such (`NaN`, `inf` as words), or a
/// reference to a tracker that is not in the repository (the word issue and a number). Returns one line per
/// finding, with the line of `text` it is on.
pub fn reviewer_text_faults(text: &str) -> Vec<String> {
    let is_word = |line: &str, word: &str| {
        line.split(|c: char| !c.is_alphanumeric() && c != '_')
            .any(|w| w == word)
    };
    let tracker = |line: &str| {
        let lower = line.to_lowercase();
        lower.match_indices("issue ").any(|(i, m)| {
            lower[i + m.len()..]
                .trim_start_matches('#')
                .starts_with(|c: char| c.is_ascii_digit())
        })
    };
    text.lines()
        .enumerate()
        .filter_map(|(n, line)| {
            let found: Vec<&str> = [
                ("Some(", line.contains("Some(")),
                ("None", is_word(line, "None")),
                ("NaN", is_word(line, "NaN")),
                ("inf", is_word(line, "inf")),
                ("a tracker number", tracker(line)),
            ]
            .into_iter()
            .filter_map(|(what, hit)| hit.then_some(what))
            .collect();
            (!found.is_empty()).then(|| format!("line {}: {}: {line}", n + 1, found.join(", ")))
        })
        .collect()
}
