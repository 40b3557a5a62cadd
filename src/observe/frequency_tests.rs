//! Frequency observer tests on a three-grain motion with a known sinusoidal small granule.

use super::super::testkit::{first_root, grid, linear_system, release, Analytic, CountAllocations};
use super::*;

/// Three grains: the small one (grain 1) moves with `v = c + B cos(omega t + phi)`, the outer
/// ones with `v = c -+ e (t - t_m)`, so `v_0 + v_2 = 2c` and `u = B cos(omega t + phi)` exactly.
/// The overlaps `d_{1,2} = delta - P(t) -+ (B/omega) (sin(omega t + phi) - sin phi)`, with
/// `P = e ((t - t_m)^2 - t_m^2) / 2`, start negative, close as `-P` grows and open again near
/// `t = 2 t_m`: a window of about 3.8 time units (six periods for omega = 10).
#[derive(Debug, Clone, Copy)]
struct Sine {
    center: f64,
    omega: f64,
    phase: f64,
    amp_v: f64,
    e: f64,
    t_m: f64,
    delta: f64,
}

const PAPER_LIKE: Sine = Sine {
    center: 0.5,
    omega: 10.0,
    phase: 0.3,
    amp_v: 0.2,
    e: 0.4,
    t_m: 2.0,
    delta: -0.05,
};

impl Sine {
    fn state(&self, i: usize, t: f64) -> [f64; 3] {
        let Sine {
            center: c,
            omega: w,
            phase: phi,
            amp_v: b,
            e,
            t_m,
            delta,
        } = *self;
        let big_p = 0.5 * e * ((t - t_m).powi(2) - t_m * t_m);
        let p = e * (t - t_m);
        let arg = w * t + phi;
        match i {
            0 => [c * t - big_p + delta, c - p, -e],
            1 => [
                c * t + b / w * (arg.sin() - phi.sin()),
                c + b * arg.cos(),
                -b * w * arg.sin(),
            ],
            _ => [c * t + big_p - delta, c + p, e],
        }
    }

    fn closed(&self, t: f64) -> f64 {
        let x: Vec<f64> = (0..3).map(|i| self.state(i, t)[0]).collect();
        (x[0] - x[1]).min(x[1] - x[2])
    }

    /// The window from the closed form: first root of min(d_1, d_2), then the next.
    fn window(&self) -> (f64, f64) {
        let start = first_root(|t| self.closed(t), 0.0, 10.0, 1e-3);
        let Some(start) = start else {
            panic!("window never opens")
        };
        let end = first_root(|t| self.closed(t), start + 1e-9, 10.0, 1e-3);
        let Some(end) = end else {
            panic!("window never closes")
        };
        (start, end)
    }

    /// The zero crossings of u = B cos(omega t + phi) in (start, end): omega t + phi =
    /// pi/2 + m pi, upward for odd m.
    fn crossings(&self, start: f64, end: f64) -> Vec<Crossing> {
        (0..1000)
            .map(|m| Crossing {
                t: (PI / 2.0 + m as f64 * PI - self.phase) / self.omega,
                upward: m % 2 == 1,
            })
            .filter(|c| c.t > start && c.t < end)
            .collect()
    }
}

fn run(
    sine: Sine,
    t_end: f64,
    breaks: &[f64],
    events: &[crate::integrate::ContactEvent],
) -> (FrequencyObserver, Vec<Flow>) {
    let motion = |i: usize, t: f64| sine.state(i, t);
    let analytic = Analytic::new(linear_system(3), &motion);
    let mut obs = FrequencyObserver::new();
    let flows = analytic.feed(&mut obs, &grid(0.0, t_end, 2e-3, breaks), events);
    (obs, flows)
}

fn relative(a: f64, b: f64) -> f64 {
    (a / b - 1.0).abs()
}

#[test]
fn pure_sinusoid_gives_its_frequency() {
    // Requirement: on u = B cos(omega t + phi), every frequency estimate returns omega; the
    // fit to 1e-8 relative, the crossing-based ones to 1e-9 (crossings located to 1e-9).
    let sine = PAPER_LIKE;
    let (start, end) = sine.window();
    assert!(end - start > 3.5, "window [{start}, {end}]");
    let (obs, flows) = run(sine, 5.0, &[], &[]);
    let f = match obs.result() {
        Ok(f) => f,
        Err(e) => panic!("{e}"),
    };
    assert!(
        (f.window.0 - start).abs() < 1e-9 && (f.window.1 - end).abs() < 1e-9,
        "{f:?}"
    );
    let expected = sine.crossings(start, end);
    assert_eq!(obs.crossings().len(), expected.len());
    assert_eq!(f.crossings, expected.len());
    for (got, want) in obs.crossings().iter().zip(&expected) {
        assert!(
            (got.t - want.t).abs() < 1e-9 && got.upward == want.upward,
            "{got:?} {want:?}"
        );
    }
    assert!(relative(f.omega_mean, 10.0) < 1e-9, "{f:?}");
    assert!(relative(f.omega_max, 10.0) < 1e-9, "{f:?}");
    assert!(relative(f.omega_fit, 10.0) < 1e-8, "{f:?}");
    assert!(relative(f.omega_fit_free, 10.0) < 1e-8, "{f:?}");
    assert!(f.fit_residual < 1e-9);
    assert!((f.fit_amplitude - 0.02).abs() < 1e-9 && (f.fit_phase - 0.3).abs() < 1e-7);
    // The observer stops at the step where the window closes.
    let k = flows.iter().position(|x| *x == Flow::Stop);
    let times = grid(0.0, 5.0, 2e-3, &[]);
    assert!(k.is_some_and(|k| times[k] < end && end <= times[k + 1] + 1e-9));
}

#[test]
fn samples_are_uniform_and_between_the_bounds() {
    let (obs, _) = run(PAPER_LIKE, 5.0, &[], &[]);
    let s = obs.samples();
    assert!(
        s.len() >= WINDOW_MIN_SAMPLES && s.len() <= 2 * WINDOW_MIN_SAMPLES + 1,
        "{}",
        s.len()
    );
    let dt = s[1].0 - s[0].0;
    // dt = 1e-6 * 2^k after k decimations.
    let k = (dt / WINDOW_INITIAL_DT).log2();
    assert!((k - k.round()).abs() < 1e-9);
    for w in s.windows(2) {
        assert!(((w[1].0 - w[0].0) / dt - 1.0).abs() < 1e-6);
    }
}

#[test]
fn offset_sinusoid_is_fitted_exactly_only_with_the_constant_free() {
    // v_2 = 0.6 + B cos: the paper's fit (constant 0.5) leaves a residual of order 0.1; the
    // free fit recovers omega and the constant.
    let sine = Sine {
        center: 0.6,
        ..PAPER_LIKE
    };
    let (obs, _) = run(sine, 5.0, &[], &[]);
    let Ok(f) = obs.result() else {
        panic!("{:?}", obs.result())
    };
    assert!(relative(f.omega_fit_free, 10.0) < 1e-8, "{f:?}");
    assert!((f.fit_constant_free - 0.6).abs() < 1e-9);
    assert!(f.fit_residual > 0.05, "{f:?}");
    assert!(relative(f.omega_mean, 10.0) < 1e-9);
}

#[test]
fn window_closes_at_a_release_event() {
    // A release of contact 2-3 ending the step at t = 2 closes the window there, although the
    // interpolated overlaps are still positive.
    let (start, _) = PAPER_LIKE.window();
    let (obs, _) = run(PAPER_LIKE, 2.0, &[], &[release(1, 2.0)]);
    let Ok(f) = obs.result() else {
        panic!("{:?}", obs.result())
    };
    assert!((f.window.0 - start).abs() < 1e-9);
    assert_eq!(f.window.1, 2.0);
}

#[test]
fn window_still_open_at_the_end_is_an_error() {
    let (obs, _) = run(PAPER_LIKE, 2.0, &[], &[]);
    assert!(matches!(
        obs.result(),
        Err(ObserveError::WindowNotClosed { reached, .. }) if reached == 2.0
    ));
}

#[test]
fn window_that_never_opens_is_an_error() {
    let apart = Sine {
        delta: -1.0,
        ..PAPER_LIKE
    };
    let (obs, flows) = run(apart, 5.0, &[], &[]);
    assert!(matches!(
        obs.result(),
        Err(ObserveError::WindowNeverOpened { reached: Some(t) }) if t == 5.0
    ));
    assert!(flows.iter().all(|f| *f == Flow::Continue));
}

#[test]
fn short_window_has_too_few_crossings() {
    // Window [0.08.., 0.2]: omega t + phi runs over [1.1, 2.3], crossing pi/2 once.
    let (obs, _) = run(PAPER_LIKE, 0.2, &[], &[release(0, 0.2)]);
    assert!(matches!(
        obs.result(),
        Err(ObserveError::TooFewCrossings {
            found: 1,
            needed: 2,
            ..
        })
    ));
}

#[test]
fn two_grains_are_too_few() {
    let motion = |i: usize, t: f64| PAPER_LIKE.state(i, t);
    let analytic = Analytic::new(linear_system(2), &motion);
    let mut obs = FrequencyObserver::new();
    analytic.feed(&mut obs, &[0.0, 0.1], &[]);
    assert_eq!(obs.result(), Err(ObserveError::TooFewGrains { grains: 2 }));
}

#[test]
fn observe_allocates_nothing() {
    let motion = |i: usize, t: f64| PAPER_LIKE.state(i, t);
    let analytic = Analytic::new(linear_system(3), &motion);
    let mut obs = FrequencyObserver::new();
    let mut counted = CountAllocations {
        inner: &mut obs,
        allocations: 0,
    };
    analytic.feed(&mut counted, &grid(0.0, 5.0, 2e-3, &[]), &[]);
    assert_eq!(counted.allocations, 0);
}
