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

use super::SAMPLES_PER_STEP;
use crate::integrate::{Screen, Segment};
use crate::numerics::sign_change;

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

/// The running peak of one grain's velocity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Peak {
    /// The grain (from 0).
    pub grain: usize,
    /// The largest velocity so far (0 until the velocity exceeds 0).
    pub velocity: f64,
    /// The first time it was reached (`None` while the velocity never exceeded 0).
    pub time: Option<f64>,
}

impl Peak {
    pub fn new(grain: usize) -> Self {
        Peak {
            grain,
            velocity: 0.0,
            time: None,
        }
    }

    fn offer(&mut self, t: f64, v: f64) {
        if v > self.velocity {
            self.velocity = v;
            self.time = Some(t);
        }
    }

    /// Takes one step into account; `positions` must have been started for this step
    /// ([`StepPositions::next_step`]).
    pub fn update(&mut self, segment: &Segment<'_>, positions: &mut StepPositions) {
        let i = self.grain;
        // A step whose velocity bound does not exceed the running peak holds no candidate that
        // could replace it (a candidate must be strictly larger).
        if i >= segment.len() {
            return;
        }
        let screen = segment.velocity_screen(i, self.velocity);
        if screen == Screen::Below {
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
            Screen::Below | Screen::Mixed => {}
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
