//! Segments built from analytic motions, for the observers' unit tests.
//!
//! Each step is a cubic Hermite segment (as velocity Verlet's dense output) from the exact
//! positions, velocities and accelerations at its two ends, so the observers run on real
//! [`Segment`]s. Grains flagged `free` are handed over as free flight (not integrated), as the
//! integrator's active window does.

use crate::integrate::Flow;
use crate::integrate::{
    ContactEvent, Cover, EventKind, FreeFlight, Interpolant, Observer, Segment, System, NO_SLOT,
};

/// `(x, v, a)` of grain `i` at time `t`.
pub(crate) type Motion<'f> = &'f dyn Fn(usize, f64) -> [f64; 3];

/// An analytic motion of a system, cut into Hermite segments.
pub(crate) struct Analytic<'f> {
    pub system: System,
    pub motion: Motion<'f>,
    /// Grains handed over as free flight (their velocity must be constant).
    pub free: Vec<bool>,
}

impl<'f> Analytic<'f> {
    /// All grains integrated.
    pub fn new(system: System, motion: Motion<'f>) -> Self {
        let free = vec![false; system.len()];
        Analytic {
            system,
            motion,
            free,
        }
    }

    /// Hands one segment per interval of `times` to `observer`; an event of `events` ends the
    /// step whose end time equals its time. Returns the observer's answers.
    pub fn feed(
        &self,
        observer: &mut dyn Observer,
        times: &[f64],
        events: &[ContactEvent],
    ) -> Vec<Flow> {
        times
            .windows(2)
            .map(|w| self.step(observer, w[0], w[1], events))
            .collect()
    }

    fn step(&self, observer: &mut dyn Observer, t0: f64, t1: f64, events: &[ContactEvent]) -> Flow {
        let n = self.system.len();
        let mut slot = vec![NO_SLOT; n];
        let mut ends: [Vec<f64>; 6] = Default::default();
        let (mut x_ref, mut v_ref) = (vec![0.0; n], vec![0.0; n]);
        let mut next = 0u32;
        let mut integrated = Vec::new();
        for i in 0..n {
            let s0 = (self.motion)(i, t0);
            let s1 = (self.motion)(i, t1);
            x_ref[i] = s0[0];
            v_ref[i] = s0[1];
            if !self.free[i] {
                slot[i] = next;
                next += 1;
                integrated.push(i);
                for (k, value) in s0.iter().chain(s1.iter()).enumerate() {
                    ends[k].push(*value);
                }
            }
        }
        let t_ref = vec![t0; n];
        let ev: Vec<ContactEvent> = events.iter().filter(|e| e.t == t1).copied().collect();
        let segment = Segment {
            system: &self.system,
            t0,
            t1,
            time_linear: true,
            interp: Interpolant::Hermite {
                x0: &ends[0],
                v0: &ends[1],
                a0: &ends[2],
                x1: &ends[3],
                v1: &ends[4],
                a1: &ends[5],
            },
            slot: &slot,
            integrated: &integrated,
            free: FreeFlight {
                x_ref: &x_ref,
                v: &v_ref,
                t_ref: &t_ref,
            },
            events: &ev,
            cover: Cover::All,
            interior: true,
        };
        observer.observe(&segment)
    }
}

/// Step ends from `start` to `end` through every breakpoint, with irregular steps of about
/// `h` (between 0.7 h and 1.3 h) so that no located time sits on a regular grid.
pub(crate) fn grid(start: f64, end: f64, h: f64, breaks: &[f64]) -> Vec<f64> {
    let mut knots = vec![start];
    knots.extend(breaks.iter().copied().filter(|&b| b > start && b < end));
    knots.push(end);
    let mut times = vec![start];
    for w in knots.windows(2) {
        let (p, q) = (w[0], w[1]);
        let m = ((q - p) / h).ceil().max(1.0) as usize;
        let weights: Vec<f64> = (0..m)
            .map(|k| 1.0 + 0.3 * (1.7 * k as f64 + 3.1 * p).sin())
            .collect();
        let total: f64 = weights.iter().sum();
        let mut acc = 0.0;
        for (k, wk) in weights.iter().enumerate() {
            acc += wk;
            times.push(if k + 1 == m {
                q
            } else {
                p + (q - p) * acc / total
            });
        }
    }
    times
}

/// A release of contact `contact` at time `t`.
pub(crate) fn release(contact: usize, t: f64) -> ContactEvent {
    ContactEvent {
        contact,
        kind: EventKind::Release,
        t,
    }
}

/// The first root of `f` in `(start, end)` from a scan with step `h` refined by bisection to
/// 1e-15: the tests' independent reference (only on analytic functions, never as an answer of
/// the library).
pub(crate) fn first_root(f: impl Fn(f64) -> f64, start: f64, end: f64, h: f64) -> Option<f64> {
    let mut a = start;
    let mut fa = f(a);
    while a < end {
        let b = (a + h).min(end);
        let fb = f(b);
        if (fa > 0.0) != (fb > 0.0) {
            let (mut lo, mut hi) = (a, b);
            while hi - lo > 1e-15 {
                let mid = 0.5 * (lo + hi);
                if (f(mid) > 0.0) == (fa > 0.0) {
                    lo = mid;
                } else {
                    hi = mid;
                }
                if mid == lo && mid == hi {
                    break;
                }
            }
            return Some(hi);
        }
        a = b;
        fa = fb;
    }
    None
}

/// Unit masses and stiffnesses, linear force (`n = 2`): the chain whose motion is known in
/// closed form while every contact is closed.
pub(crate) fn linear_system(grains: usize) -> System {
    match System::new(vec![1.0; grains], vec![1.0; grains - 1], 2.0) {
        Ok(system) => system,
        Err(e) => panic!("test system: {e}"),
    }
}

/// Three unit masses on linear springs (`n = 2`, `c = 1`), `v(0) = (1, 0, 0)`, `x(0) = 0`:
/// normal modes `omega = 0, 1, sqrt 3`, exact while both overlaps are positive (t in (0, 2.5]):
///
/// `v = 1/3 + c1 cos t + c2 cos(sqrt3 t)` with `c1 = (1/2, 0, -1/2)`, `c2 = (1/6, -1/3, 1/6)`.
pub(crate) fn linear_three(i: usize, t: f64) -> [f64; 3] {
    let s3 = 3f64.sqrt();
    let c1 = [0.5, 0.0, -0.5][i];
    let c2 = [1.0 / 6.0, -1.0 / 3.0, 1.0 / 6.0][i];
    let x = t / 3.0 + c1 * t.sin() + c2 * (s3 * t).sin() / s3;
    let v = 1.0 / 3.0 + c1 * t.cos() + c2 * (s3 * t).cos();
    let a = -c1 * t.sin() - c2 * s3 * (s3 * t).sin();
    [x, v, a]
}

/// Two unit masses on a linear spring, `v(0) = (1, 0)`: in contact for `t < pi / sqrt 2`,
/// `v = (1 +- cos(sqrt2 t)) / 2`; afterwards free flight with `v = (0, 1)`.
pub(crate) fn two_body(i: usize, t: f64) -> [f64; 3] {
    let w = 2f64.sqrt();
    let release = std::f64::consts::PI / w;
    let sign = if i == 0 { 1.0 } else { -1.0 };
    if t <= release {
        let x = 0.5 * t + sign * (w * t).sin() / (2.0 * w);
        let v = 0.5 + sign * 0.5 * (w * t).cos();
        let a = -sign * 0.5 * w * (w * t).sin();
        [x, v, a]
    } else {
        let x0 = 0.5 * release;
        [x0 + i as f64 * (t - release), i as f64, 0.0]
    }
}

/// Counts heap allocations per thread, so tests can pin "observe allocates nothing".
mod counting {
    pub use crate::alloc_count::allocations;

    #[global_allocator]
    static GLOBAL: crate::alloc_count::Counting = crate::alloc_count::Counting;
}

/// Passes segments to `inner`, counting the heap allocations made inside its `observe`.
pub(crate) struct CountAllocations<'o> {
    pub inner: &'o mut dyn Observer,
    pub allocations: u64,
}

impl Observer for CountAllocations<'_> {
    fn observe(&mut self, segment: &Segment<'_>) -> Flow {
        let before = counting::allocations();
        let flow = self.inner.observe(segment);
        self.allocations += counting::allocations() - before;
        flow
    }
}
