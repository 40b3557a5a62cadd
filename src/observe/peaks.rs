//! `peak_velocity` and `peak_time` of one granule.
//!
//! # Definition
//! The maximum of the granule's velocity over `[0, t_end]` and the first time it is reached:
//! $$ v_\mathrm{peak} = \max\big(0, \max_{0 \le t \le t_\mathrm{end}} v(t)\big), \qquad
//!    t_\mathrm{peak} = \min\{ t : v(t) = v_\mathrm{peak} \} $$
//! A maximum reached as a contact opens counts (the velocity is then maximal at the release,
//! where the acceleration falls to zero). A granule whose velocity never exceeds 0 (one that
//! never moved) has `peak_velocity = 0` and `peak_time = None`. A small granule's peak is its
//! highest oscillation maximum.
//!
//! # Method
//! Per step the candidates are, in time order: the velocity at the step start, the velocity at
//! every interior maximum, and the velocity at the step end. An interior maximum is where the
//! acceleration (the force law at the interpolated positions, [`Segment::acceleration`])
//! changes from `a > 0` to `a <= 0` between two of the samples theta = j/8; it is located by
//! [`sign_change`] to the time resolution ([`Segment::theta_tolerance`]), and the larger velocity of the final
//! bracket's two ends is the candidate. A candidate replaces the running peak only if strictly
//! larger, so the first time is kept. The sampled positions are computed once per grain and
//! step, for the grains whose acceleration is sampled ([`StepPositions`]). A grain not
//! integrated in a step (at rest or in free flight) has a constant velocity there and is
//! checked at the step start only. A grain whose velocity rises or falls throughout the step
//! ([`Segment::velocity_screen`]) has no interior maximum: its candidates are the step's ends,
//! and the acceleration is not sampled. A step whose velocity bound (the same screen) does not
//! exceed the running peak is skipped: none of its candidates could replace the peak.
//!
//! A step in which the grain's velocity bound stays at or below 1e-6 ([`ARRIVAL_GUARD`], as for
//! arrivals) has its end as its only candidate besides its start: below that the velocities
//! ahead of the pulse are the interpolant's noise, not motion its maxima could resolve. A
//! granule whose peak exceeds 1e-6 has the same peak and peak time as with every interior
//! maximum located (its steps above the floor are read in full, and a running peak at or
//! below 1e-6 decides nothing above it); one that never exceeds 1e-6 reports its largest
//! velocity at a step's start or end.
//!
//! A grain's velocity rises at most as fast as its left contact can push it, and no contact
//! can push harder than the force at which its potential would hold the whole energy
//! ([`rise_bounds`]). So after a step whose bound `b` lies below the running peak `P`, the
//! velocity stays below `P` for `(P - b) / rise` more: the steps inside that span are skipped
//! without reading their interpolant. The bound holds for the exact motion; it is taken twice
//! over so that the interpolant's departure from it (at the integrator's tolerance) and the
//! energy error cannot reach it.

use super::{ARRIVAL_GUARD, SAMPLES_PER_STEP};
use crate::integrate::{Screen, Segment, State, System};
use crate::numerics::sign_change;

/// The velocity at or below which a step's interior maxima are not located (its ends are the
/// candidates): the arrival's guard, the same floor for the same reason. Ahead of the pulse the
/// velocities are far below what the dense output resolves: on the canonical scene a grain's
/// velocity goes from 4.9e-80 to 1.6e-44 over a step while the interpolant swings through
/// +-1e-42 inside it, and locating those swings took a fifth of `run canonical`'s time.
const RESOLVED_VELOCITY: f64 = ARRIVAL_GUARD;

/// The sample points theta = j / 8, j = 0..=8.
pub(crate) fn sample_theta(j: usize) -> f64 {
    j as f64 / SAMPLES_PER_STEP as f64
}

/// Positions of grains at the sample points theta = j/8 of the current step, computed on first
/// use: row `j` holds `x_i(theta_j)` for the grains filled in this step. Preallocated once.
#[derive(Debug, Clone)]
pub(crate) struct StepPositions {
    grains: usize,
    x: Vec<f64>,
    /// The step for which grain `i`'s column is filled.
    filled: Vec<u64>,
    step: u64,
}

impl StepPositions {
    pub fn new(grains: usize) -> Self {
        StepPositions {
            grains,
            x: vec![0.0; (SAMPLES_PER_STEP + 1) * grains],
            filled: vec![0; grains],
            step: 0,
        }
    }

    /// Starts a new step: every column is stale.
    pub fn next_step(&mut self) {
        self.step += 1;
    }

    fn ensure(&mut self, segment: &Segment<'_>, i: usize) {
        if self.filled[i] == self.step {
            return;
        }
        self.filled[i] = self.step;
        for j in 0..=SAMPLES_PER_STEP {
            self.x[j * self.grains + i] = segment.position(i, sample_theta(j));
        }
    }

    /// The acceleration of grain `i` at sample `j`, from the force law at the interpolated
    /// positions (the same value as [`Segment::acceleration`] at `theta_j`).
    pub fn acceleration(&mut self, segment: &Segment<'_>, j: usize, i: usize) -> f64 {
        let n = self.grains.min(segment.len());
        for g in i.saturating_sub(1)..(i + 2).min(n) {
            self.ensure(segment, g);
        }
        let row = &self.x[j * self.grains..(j + 1) * self.grains];
        segment.system().acceleration(row, i)
    }
}

/// How many times the largest possible rate of rise the hold-off assumes.
const RISE_SAFETY: f64 = 2.0;

/// For each grain of `system` started at `state`, [`RISE_SAFETY`] times an upper bound of
/// `dv_i/dt` over the whole motion: `m_i dv_i/dt = F_{i-1} - F_i <= F_{i-1}`, and contact `j`
/// holds at most the whole energy `E`, `c_j d^n / n <= E`, so
/// `F_{i-1} <= c_{i-1} (n E / c_{i-1})^{(n-1)/n}`. The first grain has no left contact: its
/// velocity never rises.
pub(crate) fn rise_bounds(system: &System, state: &State) -> Vec<f64> {
    let energy = system.energy(&state.x, &state.v);
    let n = system.exponent();
    let push = |c: f64| c * (n * energy / c).powf((n - 1.0) / n);
    let (c, m) = (system.stiffnesses(), system.masses());
    (0..m.len())
        .map(|i| match i.checked_sub(1) {
            Some(j) => RISE_SAFETY * push(c[j]) / m[i],
            None => 0.0,
        })
        .collect()
}

/// The running peak of one grain's velocity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Peak {
    /// The grain (from 0).
    pub grain: usize,
    /// The largest velocity so far (0 until the velocity exceeds 0).
    pub velocity: f64,
    /// The first time it was reached (`None` while the velocity never exceeded 0).
    pub time: Option<f64>,
    /// An upper bound of the velocity's rate of rise (infinite where none is known).
    rise: f64,
    /// Until this time the velocity cannot exceed the running peak.
    pub(crate) quiet_until: f64,
}

impl Peak {
    pub fn new(grain: usize) -> Self {
        Peak {
            grain,
            velocity: 0.0,
            time: None,
            rise: f64::INFINITY,
            quiet_until: f64::NEG_INFINITY,
        }
    }

    /// Bounds the velocity's rate of rise by `rise` (see [`rise_bounds`]).
    pub fn rising_at_most(&mut self, rise: f64) {
        self.rise = rise;
    }

    fn offer(&mut self, t: f64, v: f64) {
        if v > self.velocity {
            self.velocity = v;
            self.time = Some(t);
        }
    }

    /// Whether [`Peak::update`] would read the interior of `segment`'s continuous extension:
    /// not where the step is quiet or its velocity bound does not exceed the running peak.
    pub fn reads_interior(&self, segment: &Segment<'_>) -> bool {
        let i = self.grain;
        i < segment.len()
            && segment.is_integrated(i)
            && segment.t1() > self.quiet_until
            && !matches!(
                segment.velocity_screen(i, self.velocity, RESOLVED_VELOCITY),
                Screen::Below(_)
            )
    }

    /// Takes one step into account; `positions` must have been started for this step
    /// ([`StepPositions::next_step`]).
    pub fn update(&mut self, segment: &Segment<'_>, positions: &mut StepPositions) {
        let i = self.grain;
        // A step whose velocity bound does not exceed the running peak holds no candidate that
        // could replace it (a candidate must be strictly larger).
        if i >= segment.len() || segment.t1() <= self.quiet_until {
            return;
        }
        let screen = segment.velocity_screen(i, self.velocity, RESOLVED_VELOCITY);
        if let Screen::Below(bound) = screen {
            // A NaN (a NaN bound, or no margin over a rate of zero) skips nothing.
            self.quiet_until = segment.t1() + (self.velocity - bound) / self.rise;
            return;
        }
        self.offer(segment.t0(), segment.velocity(i, 0.0));
        if !segment.is_integrated(i) {
            return;
        }
        match screen {
            // Every interior candidate lies below the end the velocity rises to, or below the
            // start it falls from: those decide alone.
            Screen::Rising => return self.offer(segment.t1(), segment.velocity(i, 1.0)),
            Screen::Falling => return,
            // Below what the dense output resolves: the step's end is the only candidate.
            Screen::Mixed(bound) if bound <= RESOLVED_VELOCITY => {
                return self.offer(segment.t1(), segment.velocity(i, 1.0))
            }
            Screen::Below(_) | Screen::Mixed(_) => {}
        }
        let mut a_prev = positions.acceleration(segment, 0, i);
        for j in 1..=SAMPLES_PER_STEP {
            let a = positions.acceleration(segment, j, i);
            if a_prev > 0.0 && a <= 0.0 {
                self.offer_interior(segment, sample_theta(j - 1), sample_theta(j), a_prev, a);
            }
            a_prev = a;
        }
        self.offer(segment.t1(), segment.velocity(i, 1.0));
    }

    fn offer_interior(&mut self, segment: &Segment<'_>, lo: f64, hi: f64, alo: f64, ahi: f64) {
        let i = self.grain;
        let b = sign_change(
            |th| segment.acceleration(i, th),
            (lo, alo),
            (hi, ahi),
            segment.theta_tolerance(),
        );
        let (vb, va) = (segment.velocity(i, b.before), segment.velocity(i, b.after));
        if vb >= va {
            self.offer(segment.time(b.before), vb);
        } else {
            self.offer(segment.time(b.after), va);
        }
    }
}

/// Every grain's peak, updated in every step (without the recorder's choice of grains): for
/// tests.
#[cfg(test)]
pub(crate) struct EveryPeak {
    pub peaks: Vec<Peak>,
    positions: StepPositions,
}

#[cfg(test)]
impl EveryPeak {
    pub fn new(grains: usize) -> Self {
        EveryPeak {
            peaks: (0..grains).map(Peak::new).collect(),
            positions: StepPositions::new(grains),
        }
    }
}

#[cfg(test)]
impl crate::integrate::Observer for EveryPeak {
    fn observe(&mut self, segment: &Segment<'_>) -> crate::integrate::Flow {
        self.positions.next_step();
        for p in &mut self.peaks {
            p.update(segment, &mut self.positions);
        }
        crate::integrate::Flow::Continue
    }
}

#[cfg(test)]
mod tests {
    use super::super::testkit::{grid, linear_system, linear_three, Analytic};
    use super::*;

    /// The rate of rise that the hold-off assumes is never reached: at every step end of a
    /// decorated chain's run, each grain's acceleration stays below its bound over
    /// `RISE_SAFETY`, with room to spare for the grains that were pushed hardest.
    #[test]
    fn no_velocity_rises_faster_than_its_bound() {
        use crate::chain::Chain;
        use crate::integrate::{integrate, Flow, Observer, Settings, Until};
        struct Fastest(Vec<f64>);
        impl Observer for Fastest {
            fn observe(&mut self, segment: &Segment<'_>) -> Flow {
                for &i in segment.integrated() {
                    let a = segment.acceleration(i, 1.0);
                    self.0[i] = self.0[i].max(a);
                }
                Flow::Continue
            }
        }
        let Ok(chain) = Chain::decorated(30, 0.2, 2.5) else {
            panic!("valid chain rejected")
        };
        let Ok(system) = System::of_chain(&chain) else {
            panic!("valid system rejected")
        };
        let init = State::impact(system.len(), 1.0);
        let bounds = rise_bounds(&system, &init);
        assert_eq!(bounds[0], 0.0);
        let mut fastest = Fastest(vec![0.0; system.len()]);
        let settings = Settings::dop853(1e-10, Until::Time(60.0));
        assert!(integrate(&system, &init, &settings, &mut fastest).is_ok());
        let worst = fastest
            .0
            .iter()
            .zip(&bounds)
            .skip(1)
            .map(|(a, b)| a * RISE_SAFETY / b)
            .fold(0.0, f64::max);
        assert!(
            worst > 0.05 && worst < 1.0,
            "largest share of its bound: {worst}"
        );
    }

    /// Below the resolved velocity the interior maximum is not located: the same motion scaled
    /// down to velocities of 1e-7 peaks at a step's end, and at the largest end velocity.
    #[test]
    fn an_unresolved_velocity_peaks_at_a_step_end() {
        let tiny = |i: usize, t: f64| linear_three(i, t).map(|c| 1e-7 * c);
        let motion = Analytic::new(linear_system(3), &tiny);
        let steps = grid(0.0, 2.5, 1e-3, &[]);
        let mut obs = EveryPeak::new(3);
        motion.feed(&mut obs, &steps, &[]);
        let p = obs.peaks[1];
        let ends = steps.iter().map(|&t| (tiny(1, t)[1], t));
        let (v, t) = ends.fold(
            (f64::NEG_INFINITY, f64::NAN),
            |a, b| if b.0 > a.0 { b } else { a },
        );
        assert_eq!(p.velocity, v, "{p:?}");
        assert_eq!(p.time, Some(t), "{p:?}");
        let t_star = std::f64::consts::PI / 3f64.sqrt();
        assert!((t - t_star).abs() < 1e-3 && p.velocity < 1e-7 * 2.0 / 3.0);
    }

    #[test]
    fn interior_maximum_of_the_middle_grain_is_located() {
        // Linear three-grain chain: v_2(t) = 1/3 - cos(sqrt3 t)/3 has its maximum 2/3 at
        // t = pi/sqrt3 = 1.8137993642..., where a_2 = d_1 - d_2 changes from + to -.
        let motion = Analytic::new(linear_system(3), &linear_three);
        let mut obs = EveryPeak::new(3);
        motion.feed(&mut obs, &grid(0.0, 2.5, 1e-3, &[]), &[]);
        let p = obs.peaks[1];
        let t_star = std::f64::consts::PI / 3f64.sqrt();
        assert!((p.velocity - 2.0 / 3.0).abs() < 1e-12, "{p:?}");
        assert!((p.time.unwrap_or(f64::NAN) - t_star).abs() < 1e-9, "{p:?}");
        // The first grain is fastest at t = 0 (v = 1 up to the round-off of 1/3 + 1/2 + 1/6),
        // then decelerates.
        assert_eq!(obs.peaks[0].velocity, linear_three(0, 0.0)[1]);
        assert_eq!(obs.peaks[0].time, Some(0.0));
        // The third grain accelerates throughout (a_3 = d_2 > 0): its peak is at the end.
        assert_eq!(obs.peaks[2].time, Some(2.5));
        assert!((obs.peaks[2].velocity - linear_three(2, 2.5)[1]).abs() < 1e-12);
    }
}
