//! Dense output of one accepted step: positions, velocities and accelerations of every grain
//! at any point of the step.
//!
//! A step is parametrized by `theta` in [0, 1], the fraction of the step in its independent
//! variable. For ordinary steps that is time; at contact onsets and releases the stepper uses
//! the overlap or its square root as independent variable (see [`super::stepper`]), and time is
//! then one of the interpolated components. [`Segment::time`] gives `t(theta)` and
//! [`Segment::theta_at`] inverts it.

use super::dop853::DENSE_ROWS;
use super::system::System;
use crate::numerics::{brent_root, time_tolerance, NoBracket};
use serde::Serialize;

/// The kind of a contact event.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum EventKind {
    /// The overlap became positive: the contact closed.
    Onset,
    /// The overlap returned to zero after being positive: the contact opened.
    Release,
}

/// A contact event at the end of a step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ContactEvent {
    /// The contact (between grains `contact` and `contact + 1`, from 0).
    pub contact: usize,
    /// Onset or release.
    pub kind: EventKind,
    /// The time of the event (the step's end).
    pub t: f64,
}

/// Free flight of grains that are not integrated in a step: `x = x_ref + v (t - t_ref)`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct FreeFlight<'a> {
    pub x_ref: &'a [f64],
    pub v: &'a [f64],
    pub t_ref: &'a [f64],
}

/// Interpolant of the integrated grains.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Interpolant<'a> {
    /// DOP853's 7th-order continuous extension. Components: `[x_0.., v_0.., t]` over the
    /// integrated grains (slots); `coeffs` holds 7 rows of `ncomp`.
    Rk {
        y0: &'a [f64],
        coeffs: &'a [f64],
        ncomp: usize,
    },
    /// Cubic Hermite interpolation of x (from x, v) and of v (from v, a) at both ends, for
    /// fixed-step methods. All grains are slots.
    Hermite {
        x0: &'a [f64],
        v0: &'a [f64],
        a0: &'a [f64],
        x1: &'a [f64],
        v1: &'a [f64],
        a1: &'a [f64],
    },
}

/// The dense output of one accepted step.
#[derive(Debug, Clone, Copy)]
pub struct Segment<'a> {
    pub(crate) system: &'a System,
    pub(crate) t0: f64,
    pub(crate) t1: f64,
    /// True when the step's independent variable is time (then `t` is linear in theta).
    pub(crate) time_linear: bool,
    pub(crate) interp: Interpolant<'a>,
    /// Grain -> slot in the interpolant, `NO_SLOT` for grains in free flight.
    pub(crate) slot: &'a [u32],
    /// The integrated grains, in chain order (grain `integrated[s]` has slot `s`).
    pub(crate) integrated: &'a [usize],
    pub(crate) free: FreeFlight<'a>,
    pub(crate) events: &'a [ContactEvent],
    /// The grains this segment describes (see [`Segment::covers`]).
    pub(crate) cover: Cover<'a>,
    /// False when only the ends of DOP853's continuous extension were built (see
    /// [`Segment::has_interior`]).
    pub(crate) interior: bool,
}

/// The grains a segment describes.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Cover<'a> {
    /// Every grain (one step of the whole chain).
    All,
    /// A step of one cluster (`crate::integrate::clusters`): the grains `lo..=hi`, and every
    /// grain that no cluster integrates in this synchronisation interval (`clustered[g]`
    /// false), which is in exact free flight or at rest throughout it.
    Cluster {
        lo: usize,
        hi: usize,
        clustered: &'a [bool],
        /// The velocity of the cluster's centre of mass and, for each of its grains from `lo`,
        /// the most the grain's velocity differs from it over the interval (conserved energy
        /// bounds it): what bounds the velocities of a step offered without its interior.
        drift: f64,
        room: &'a [f64],
    },
}

/// The overlap of one contact and its rate over a step of DOP853's continuous extension, as
/// polynomials in theta in the nested form of [`horner7`]: the two grains' rows subtracted once,
/// so that each sample is one evaluation over contiguous coefficients rather than two over the
/// step's strided ones (with a time evaluation for a grain in free flight).
#[derive(Debug, Clone, Copy)]
pub(crate) struct ContactCourse {
    /// The overlap at the step start, as [`Segment::overlap`] gives it.
    pub overlap0: f64,
    /// The overlap's rows.
    pub overlap: [f64; DENSE_ROWS],
    /// The relative velocity `v_j - v_{j+1}` at the step start.
    pub rate0: f64,
    /// The relative velocity's rows.
    pub rate: [f64; DENSE_ROWS],
}

impl ContactCourse {
    /// The overlap at `theta`.
    pub fn overlap_at(&self, theta: f64) -> f64 {
        self.overlap0 + horner7(&self.overlap, 1, 0, theta)
    }

    /// The relative velocity at `theta`.
    pub fn rate_at(&self, theta: f64) -> f64 {
        self.rate0 + horner7(&self.rate, 1, 0, theta)
    }
}

/// What a step's velocity of one grain can hold against a running maximum (see
/// [`Segment::velocity_screen`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Screen {
    /// Never above the maximum during the step: the velocity stays at or below the bound held
    /// (itself at most the maximum).
    Below(f64),
    /// Strictly increasing: its maximum over the step is at the end.
    Rising,
    /// Strictly decreasing: its maximum over the step is at the start.
    Falling,
    /// Neither shown: a maximum may lie inside. It holds an upper bound of the velocity over
    /// the step, above the maximum: that of [`Segment::velocity_range`], or the cheaper one
    /// where [`Segment::velocity_screen`] was told the trend below it does not matter.
    Mixed(f64),
}

/// How many times the distance between the quintic and the cubic Hermite interpolants of a
/// quantity ([`EndJet`]) the quintic's bounds are widened by.
const END_MARGIN: f64 = 4.0;

/// A smooth quantity over a step known from the step's ends alone: its value, slope and
/// curvature (first and second derivatives in the step's fraction theta) at theta = 0 and 1.
/// For a contact's overlap those come from the positions, velocities and accelerations of its
/// grains at the ends.
///
/// The continuous extension of a step matches value and slope at both ends and, to the
/// method's order, the curvature: it is close to the quintic Hermite interpolant of the six
/// numbers, which its Bernstein coefficients bound (the hull property). How far the extension
/// may be from the quintic is estimated by how far the quintic is from the cubic Hermite
/// interpolant of values and slopes alone, which ignores the curvature: an error one order
/// lower. The bounds below widen the quintic's interior by [`END_MARGIN`] times that distance
/// (the ends are exact). In a step that resolves the motion the two interpolants are close and
/// the bounds tight; near a grazing contact or a turning point, or in a step that barely
/// resolves the motion, they are wide and leave the decision to the interior. They are an
/// estimate, not a proof: the event search uses them only to decide whether it needs the
/// interior of a step at all. (Checked over the whole test suite with every step's interior
/// also searched: the only crossings the ends ruled out were weak ones and, at n = 1.5,
/// crossings of overlaps of 1e-22 that are the interpolant's round-off.)
#[derive(Debug, Clone, Copy)]
pub(crate) struct EndJet {
    pub value: [f64; 2],
    pub slope: [f64; 2],
    pub curvature: [f64; 2],
}

impl EndJet {
    /// The jet scaled by `sign` (`-1` turns bounds from above into bounds from below).
    #[inline(always)]
    pub fn times(&self, sign: f64) -> EndJet {
        EndJet {
            value: self.value.map(|x| sign * x),
            slope: self.slope.map(|x| sign * x),
            curvature: self.curvature.map(|x| sign * x),
        }
    }

    /// The interior Bernstein coefficients (1 to 4) of the quintic Hermite interpolant, and the
    /// widening of [`EndJet`]: [`END_MARGIN`] times their largest distance from those of the
    /// cubic Hermite interpolant raised to degree five, plus 1e-12 of the terms' size
    /// (round-off).
    #[inline(always)]
    fn interior(&self) -> ([f64; 4], f64) {
        let ([d0, d1], [p0, p1], [q0, q1]) = (self.value, self.slope, self.curvature);
        let quintic = [
            d0 + 0.2 * p0,
            d0 + 0.4 * p0 + 0.05 * q0,
            d1 - 0.4 * p1 + 0.05 * q1,
            d1 - 0.2 * p1,
        ];
        let (c1, c2) = (d0 + p0 / 3.0, d1 - p1 / 3.0);
        let cubic = [
            0.4 * d0 + 0.6 * c1,
            0.1 * d0 + 0.6 * c1 + 0.3 * c2,
            0.3 * c1 + 0.6 * c2 + 0.1 * d1,
            0.6 * c2 + 0.4 * d1,
        ];
        let distance = (0..4).fold(0.0f64, |m, i| m.max((quintic[i] - cubic[i]).abs()));
        let size = d0.abs() + d1.abs() + p0.abs() + p1.abs() + q0.abs() + q1.abs();
        (quintic, END_MARGIN * distance + 1e-12 * size)
    }

    /// Whether the quantity stays below zero inside the step and at its end, from at most zero
    /// at its start (so that it cannot cross zero upward during the step). Every comparison is
    /// made (`&`, not `&&`), so that a pass over many contacts ([`rule_out_run`]) vectorizes.
    #[inline(always)]
    pub fn stays_negative(&self) -> bool {
        let (b, margin) = self.interior();
        (self.value[0] <= 0.0)
            & (self.value[1] < 0.0)
            & b.iter().fold(true, |all, &x| all & (x + margin < 0.0))
    }

    /// The overlap `x_a - x_b` of grains `a` and `b` of a run over a time step of size `h`.
    #[inline(always)]
    pub fn overlap(ends: &RunEnds<'_>, a: usize, b: usize, h: f64) -> EndJet {
        let diff = |q: &[&[f64]; 2], end: usize| q[end][a] - q[end][b];
        EndJet {
            value: [diff(&ends.x, 0), diff(&ends.x, 1)],
            slope: [h * diff(&ends.v, 0), h * diff(&ends.v, 1)],
            curvature: [h * h * diff(&ends.a, 0), h * h * diff(&ends.a, 1)],
        }
    }
}

/// The ends of a time step for the integrated grains, by slot: positions, velocities and
/// accelerations at the start (`[0]`) and the end (`[1]`).
#[derive(Debug, Clone, Copy)]
pub(crate) struct RunEnds<'a> {
    pub x: [&'a [f64]; 2],
    pub v: [&'a [f64]; 2],
    pub a: [&'a [f64]; 2],
}

/// For each contact `s` between slots `s` and `s + 1` of `ends`: whether `sign[s]` times its
/// overlap stays below zero over the step ([`EndJet::stays_negative`]), into `out[s]`. A sign
/// of zero rules nothing out. One pass over contiguous memory: the event search's screen of
/// every contact of the window, each step.
#[multiversion::multiversion(targets("x86_64+avx512f+avx512vl+avx512dq+avx2", "x86_64+avx2"))]
pub(crate) fn rule_out_run<'a>(ends: &RunEnds<'a>, h: f64, sign: &[f64], out: &mut [bool]) {
    for (s, (o, &sg)) in out.iter_mut().zip(sign).enumerate() {
        *o = EndJet::overlap(ends, s, s + 1, h)
            .times(sg)
            .stays_negative();
    }
}

/// Marks a grain in free flight during a step.
pub(crate) const NO_SLOT: u32 = u32::MAX;

#[inline(always)]
pub(crate) fn horner7(c: &[f64], ncomp: usize, k: usize, th: f64) -> f64 {
    // y = th (F0 + (1-th)(F1 + th (F2 + (1-th)(F3 + th (F4 + (1-th)(F5 + th F6))))))
    let u = 1.0 - th;
    let f = |r: usize| c[r * ncomp + k];
    th * (f(0) + u * (f(1) + th * (f(2) + u * (f(3) + th * (f(4) + u * (f(5) + th * f(6)))))))
}

/// Lower and upper bounds over `theta` in [0, 1] of `sum_r f_r m_r(theta)`, the nested form of
/// [`horner7`] without its constant: the smallest and largest of its coefficients in the
/// Bernstein basis of degree 7 and 0 (its value at `theta = 0`), since the polynomial lies in
/// the convex hull of those. Exact up to the round-off of the sums.
pub(crate) fn hull(f: &[f64; DENSE_ROWS]) -> (f64, f64) {
    coefficient_hull(&bernstein(f))
}

/// [`hull`] from the Bernstein coefficients `c` already computed.
fn coefficient_hull(c: &[f64; DENSE_ROWS + 1]) -> (f64, f64) {
    c.iter()
        .fold((0.0f64, 0.0f64), |(lo, hi), &c| (lo.min(c), hi.max(c)))
}

/// The coefficients of `sum_r f_r m_r(theta)` (see [`hull`]) in the Bernstein basis of degree 7.
fn bernstein(f: &[f64; DENSE_ROWS]) -> [f64; DENSE_ROWS + 1] {
    std::array::from_fn(|i| (0..DENSE_ROWS).map(|r| f[r] * BERNSTEIN[r][i]).sum())
}

/// The rows of component `k` of DOP853's continuous extension (`coeffs`: rows of `ncomp`).
fn rows(coeffs: &[f64], ncomp: usize, k: usize) -> [f64; DENSE_ROWS] {
    std::array::from_fn(|r| coeffs[r * ncomp + k])
}

/// DOP853's velocity of slot `s` over a step: its value at the start, the coefficients of its
/// nested form, and the widening of its bounds, 1e-13 of the terms' size (the value and the sum
/// of the coefficients' sizes), more than the round-off of evaluating the interpolant.
fn velocity_terms(
    y0: &[f64],
    coeffs: &[f64],
    ncomp: usize,
    s: usize,
) -> (f64, [f64; DENSE_ROWS], f64, f64) {
    let k = (ncomp - 1) / 2 + s;
    let f = rows(coeffs, ncomp, k);
    let size: f64 = f.iter().map(|c| c.abs()).sum();
    (y0[k], f, size, 1e-13 * (y0[k].abs() + size))
}

/// `BERNSTEIN[r][i]`: the coefficient of the Bernstein polynomial
/// `B_i(theta) = C(7, i) theta^i (1 - theta)^{7-i}` in the term of row `r` of the nested form
/// `theta (F0 + (1-theta)(F1 + theta (F2 + ...)))`, which is `theta^a (1-theta)^b` with
/// `a = r / 2 + 1`, `b = (r + 1) / 2`: `C(7-a-b, i-a) / C(7, i)` for `a <= i <= 7 - b`.
const BERNSTEIN: [[f64; DENSE_ROWS + 1]; DENSE_ROWS] = bernstein_weights();

const fn bernstein_weights() -> [[f64; DENSE_ROWS + 1]; DENSE_ROWS] {
    const fn choose(n: usize, k: usize) -> f64 {
        let mut c = 1.0;
        let mut i = 0;
        while i < k {
            c = c * (n - i) as f64 / (i + 1) as f64;
            i += 1;
        }
        c
    }
    let deg = DENSE_ROWS;
    let mut w = [[0.0; DENSE_ROWS + 1]; DENSE_ROWS];
    let mut r = 0;
    while r < deg {
        let (a, b) = (r / 2 + 1, r.div_ceil(2));
        let mut i = a;
        while i + b <= deg {
            w[r][i] = choose(deg - a - b, i - a) / choose(deg, i);
            i += 1;
        }
        r += 1;
    }
    w
}

impl<'a> Segment<'a> {
    /// The system integrated.
    pub fn system(&self) -> &System {
        self.system
    }
    /// Number of grains.
    pub fn len(&self) -> usize {
        self.system.len()
    }
    /// Always false.
    pub fn is_empty(&self) -> bool {
        false
    }
    /// Time at the start of the step.
    pub fn t0(&self) -> f64 {
        self.t0
    }
    /// Time at the end of the step.
    pub fn t1(&self) -> f64 {
        self.t1
    }
    /// Contact events at the end of this step.
    pub fn events(&self) -> &[ContactEvent] {
        self.events
    }
    /// Whether the segment interpolates the whole step. False when the observer said it reads
    /// only the ends ([`crate::integrate::Observer::reads_interior`]) and nothing else needed
    /// the interior: the segment is then exact at theta = 0 and 1 and a cubic Hermite
    /// interpolant between.
    pub fn has_interior(&self) -> bool {
        self.interior
    }

    /// Whether the segment is a cluster's step offered without its interior, with a bound of
    /// its grains' velocities ([`Cover::Cluster`]) that [`Segment::velocity_screen`] gives.
    pub(crate) fn bounds_velocities(&self) -> bool {
        !self.interior && matches!(self.cover, Cover::Cluster { .. })
    }

    /// Whether grain `i` was integrated in this step (false: free flight or at rest).
    pub fn is_integrated(&self, i: usize) -> bool {
        self.slot[i] != NO_SLOT
    }
    /// The grains integrated in this step, in chain order; every other grain keeps its
    /// velocity over the step.
    pub fn integrated(&self) -> &[usize] {
        self.integrated
    }
    /// Whether this segment describes grain `i`. Always true for a step of the whole chain.
    /// With clusters ([`crate::integrate::Settings::clusters`]) a segment is the step of one
    /// cluster: it describes that cluster's grains and the grains in free flight or at rest,
    /// not the grains of other clusters, which advance with their own steps (their segments
    /// come separately, each grain's in time order).
    pub fn covers(&self, i: usize) -> bool {
        match self.cover {
            Cover::All => true,
            Cover::Cluster {
                lo, hi, clustered, ..
            } => (lo..=hi).contains(&i) || !clustered[i],
        }
    }

    fn rk_component(&self, k: usize, th: f64) -> f64 {
        match self.interp {
            // At the ends the nested form reduces to its first row (for finite rows, the same
            // value as the full evaluation): the observers read the ends of every step.
            Interpolant::Rk { y0, .. } if th == 0.0 => y0[k],
            Interpolant::Rk { y0, coeffs, .. } if th == 1.0 => y0[k] + coeffs[k],
            Interpolant::Rk { y0, coeffs, ncomp } => y0[k] + horner7(coeffs, ncomp, k, th),
            Interpolant::Hermite { .. } => unreachable!("Hermite segments have no components"),
        }
    }

    /// Time at `theta`.
    pub fn time(&self, theta: f64) -> f64 {
        if theta <= 0.0 {
            return self.t0;
        }
        if theta >= 1.0 {
            return self.t1;
        }
        if self.time_linear {
            return self.t0 + theta * (self.t1 - self.t0);
        }
        match self.interp {
            // Time is monotone over a step: the interpolant stays within its ends (round-off of
            // a step shorter than an ulp of t could otherwise take it outside).
            Interpolant::Rk { ncomp, .. } => self
                .rk_component(ncomp - 1, theta)
                .clamp(self.t0.min(self.t1), self.t0.max(self.t1)),
            Interpolant::Hermite { .. } => self.t0 + theta * (self.t1 - self.t0),
        }
    }

    /// The resolution of a located time in this step, in theta: [`time_tolerance`] at its end
    /// over its span (at least 4 ulp of theta).
    pub(crate) fn theta_tolerance(&self) -> f64 {
        let span = (self.t1 - self.t0).abs().max(f64::MIN_POSITIVE);
        (time_tolerance(self.t1) / span).max(4.0 * f64::EPSILON)
    }

    /// The theta at which `time(theta) = t` (t clamped to the step). Time is monotone over a
    /// step; the inverse is found by safeguarded Newton iteration on the interpolant.
    pub fn theta_at(&self, t: f64) -> f64 {
        let h = self.t1 - self.t0;
        if t <= self.t0 || h <= 0.0 {
            return 0.0;
        }
        if t >= self.t1 {
            return 1.0;
        }
        let lin = (t - self.t0) / h;
        if self.time_linear {
            return lin;
        }
        crate::integrate::dense::invert_monotone(|th| self.time(th) - t, lin)
    }

    /// Position of grain `i` at `theta`.
    pub fn position(&self, i: usize, theta: f64) -> f64 {
        let s = self.slot[i];
        if s == NO_SLOT {
            return self.free.x_ref[i] + self.free.v[i] * (self.time(theta) - self.free.t_ref[i]);
        }
        let s = s as usize;
        match self.interp {
            Interpolant::Rk { .. } => self.rk_component(s, theta),
            Interpolant::Hermite { x0, v0, x1, v1, .. } => {
                hermite(x0[s], v0[s], x1[s], v1[s], self.t1 - self.t0, theta)
            }
        }
    }

    /// Velocity of grain `i` at `theta`.
    pub fn velocity(&self, i: usize, theta: f64) -> f64 {
        let s = self.slot[i];
        if s == NO_SLOT {
            return self.free.v[i];
        }
        let s = s as usize;
        match self.interp {
            Interpolant::Rk { ncomp, .. } => self.rk_component((ncomp - 1) / 2 + s, theta),
            Interpolant::Hermite { v0, a0, v1, a1, .. } => {
                hermite(v0[s], a0[s], v1[s], a1[s], self.t1 - self.t0, theta)
            }
        }
    }

    /// An upper bound of grain `i`'s velocity over the whole step (see
    /// [`Segment::velocity_range`]).
    pub fn velocity_bound(&self, i: usize) -> f64 {
        self.velocity_range(i).1
    }

    /// Whether [`Segment::velocity_bound`] exceeds `v`, decided by the cheap bound of
    /// [`Segment::velocity_screen`] where that suffices (a NaN bound exceeds nothing).
    pub(crate) fn velocity_may_exceed(&self, i: usize, v: f64) -> bool {
        !matches!(self.velocity_screen(i, v, v), Screen::Below(_))
    }

    /// Grain `i`'s velocity during the step against `v`, each coefficient computed once:
    ///
    /// - [`Screen::Below`] (with the bound that decided) exactly when the upper bound of [`Segment::velocity_range`] does
    ///   not exceed `v`, found with the sum of the coefficients' sizes first (cheap, enough for
    ///   most grains) and the Bernstein hull only when that does not decide;
    /// - otherwise [`Screen::Rising`] or [`Screen::Falling`] where the velocity rises or falls
    ///   throughout the step by more than the round-off of evaluating its interpolant: the
    ///   differences of consecutive Bernstein coefficients of DOP853's continuous extension are
    ///   the derivative's coefficients (up to the degree), so when they all exceed the widening
    ///   of [`Segment::velocity_range`] the interpolant is strictly increasing, and when they
    ///   all fall below its negative, strictly decreasing;
    /// - [`Screen::Mixed`] (with the upper bound) otherwise, for a grain in free flight above `v`
    ///   (its velocity is constant) and for the cubic Hermite interpolant;
    /// - for a step of a cluster, first the bound that the cluster's energy gives
    ///   (`Cover::Cluster`): [`Screen::Below`] with it where it does not exceed `v`, and where
    ///   only the step's ends are offered, [`Screen::Mixed`] with it otherwise;
    /// - [`Screen::Mixed`] with the cheap bound (the value plus the coefficients' sizes, at least
    ///   that of [`Segment::velocity_range`]) where that bound exceeds `v` but not `resolved`:
    ///   below `resolved` the caller takes no interest in the trend, so the hull is not
    ///   computed.
    pub(crate) fn velocity_screen(&self, i: usize, v: f64, resolved: f64) -> Screen {
        let s = self.slot[i];
        let above = |bound: f64| {
            if bound > v {
                Screen::Mixed(bound)
            } else {
                Screen::Below(bound)
            }
        };
        let Interpolant::Rk { y0, coeffs, ncomp } = self.interp else {
            return above(self.velocity_range(i).1);
        };
        if s == NO_SLOT {
            return above(self.free.v[i]);
        }
        if let Cover::Cluster {
            lo, drift, room, ..
        } = self.cover
        {
            // The cluster's energy bounds the velocity: all there is where only the ends are
            // offered, and a cheap first screen where the interior is.
            let bound = drift + room[i - lo];
            if !self.interior || bound <= v {
                return above(bound);
            }
        }
        let (v0, f, size, widen) = velocity_terms(y0, coeffs, ncomp, s as usize);
        // A bound that is NaN does not exceed `v` either.
        let exceeds = |bound: f64| bound > v;
        let cheap = v0 + size + widen;
        if !exceeds(cheap) {
            return Screen::Below(cheap);
        }
        if cheap <= resolved {
            return Screen::Mixed(cheap);
        }
        let c = bernstein(&f);
        let hull = v0 + coefficient_hull(&c).1 + widen;
        if !exceeds(hull) {
            return Screen::Below(hull);
        }
        let rises = c.windows(2).all(|w| w[1] - w[0] > widen);
        let falls = c.windows(2).all(|w| w[1] - w[0] < -widen);
        match (rises, falls) {
            (true, _) => Screen::Rising,
            (_, true) => Screen::Falling,
            _ => Screen::Mixed(hull),
        }
    }

    /// Lower and upper bounds of `v_i - v_j` over the whole step: for DOP853's continuous
    /// extension the hull of the Bernstein coefficients of the difference of the two
    /// interpolants (tighter than the difference of the two ranges), widened as in
    /// [`Segment::velocity_range`]; otherwise the difference of the two ranges.
    pub(crate) fn velocity_difference_range(&self, i: usize, j: usize) -> (f64, f64) {
        let Interpolant::Rk { y0, coeffs, ncomp } = self.interp else {
            let ((ilo, ihi), (jlo, jhi)) = (self.velocity_range(i), self.velocity_range(j));
            return (ilo - jhi, ihi - jlo);
        };
        let terms = |g: usize| match self.slot[g] {
            NO_SLOT => (self.free.v[g], [0.0; DENSE_ROWS], 0.0, 0.0),
            s => velocity_terms(y0, coeffs, ncomp, s as usize),
        };
        let ((vi, fi, _, wi), (vj, fj, _, wj)) = (terms(i), terms(j));
        let f: [f64; DENSE_ROWS] = std::array::from_fn(|r| fi[r] - fj[r]);
        let (lo, hi) = hull(&f);
        let widen = wi + wj;
        (vi - vj + lo - widen, vi - vj + hi + widen)
    }

    /// Lower and upper bounds of grain `i`'s velocity over the whole step, from the
    /// interpolant's coefficients: the hull of its Bernstein coefficients for DOP853's
    /// continuous extension, and
    /// `min(v0, v1) - 4/27 h (|a0| + |a1|)`, `max(v0, v1) + 4/27 h (|a0| + |a1|)` for the cubic
    /// Hermite (its weights of the end values are a convex pair, those of the derivatives at
    /// most 4/27 in size). The bounds are widened by 1e-13 of the terms' size (for DOP853, the
    /// sum of the coefficients' sizes), more than the round-off of evaluating the interpolant,
    /// so that no evaluated velocity lies outside.
    pub fn velocity_range(&self, i: usize) -> (f64, f64) {
        let s = self.slot[i];
        if s == NO_SLOT {
            return (self.free.v[i], self.free.v[i]);
        }
        let s = s as usize;
        match self.interp {
            Interpolant::Rk { y0, coeffs, ncomp } => {
                let (v0, f, _, widen) = velocity_terms(y0, coeffs, ncomp, s);
                let (lo, hi) = hull(&f);
                (v0 + lo - widen, v0 + hi + widen)
            }
            Interpolant::Hermite { v0, a0, v1, a1, .. } => {
                let h = (self.t1 - self.t0).abs();
                let (low, high) = (v0[s].min(v1[s]), v0[s].max(v1[s]));
                let spread = 4.0 / 27.0 * h * (a0[s].abs() + a1[s].abs());
                let widen = |base: f64| spread + 1e-13 * (base.abs() + spread);
                (low - widen(low), high + widen(high))
            }
        }
    }

    /// The overlap of contact `j` and its rate as polynomials ([`ContactCourse`]); `None` for
    /// the cubic Hermite interpolant.
    pub(crate) fn contact_course(&self, j: usize) -> Option<ContactCourse> {
        let Interpolant::Rk { y0, coeffs, ncomp } = self.interp else {
            return None;
        };
        let (m, tcomp) = ((ncomp - 1) / 2, ncomp - 1);
        // A grain's position and velocity at the start and their rows (the values of
        // `position` and `velocity` at theta = 0): a grain in free flight moves with the time
        // component at its constant velocity.
        let course = |g: usize| -> (f64, [f64; DENSE_ROWS], f64, [f64; DENSE_ROWS]) {
            match self.slot[g] {
                NO_SLOT => {
                    let (x, v) = (self.free.x_ref[g], self.free.v[g]);
                    let x0 = x + v * (self.t0 - self.free.t_ref[g]);
                    let moved = rows(coeffs, ncomp, tcomp).map(|dt| v * dt);
                    (x0, moved, v, [0.0; DENSE_ROWS])
                }
                s => {
                    let s = s as usize;
                    let (x, v) = (rows(coeffs, ncomp, s), rows(coeffs, ncomp, m + s));
                    (y0[s], x, y0[m + s], v)
                }
            }
        };
        let ((xa, fa, va, ga), (xb, fb, vb, gb)) = (course(j), course(j + 1));
        Some(ContactCourse {
            overlap0: xa - xb,
            overlap: std::array::from_fn(|r| fa[r] - fb[r]),
            rate0: va - vb,
            rate: std::array::from_fn(|r| ga[r] - gb[r]),
        })
    }

    /// Overlap `x_j - x_{j+1}` of contact `j` at `theta`.
    pub fn overlap(&self, j: usize, theta: f64) -> f64 {
        self.position(j, theta) - self.position(j + 1, theta)
    }

    /// Acceleration of grain `i` at `theta`, from the force law at interpolated positions.
    pub fn acceleration(&self, i: usize, theta: f64) -> f64 {
        let sys = self.system;
        let xi = self.position(i, theta);
        // Grain i's position is interpolated once, for both of its contacts.
        sys.net_acceleration(i, |j| {
            let d = if j < i {
                self.position(j, theta) - xi
            } else {
                xi - self.position(j + 1, theta)
            };
            sys.contact_force(j, d)
        })
    }
}

/// Cubic Hermite interpolation of `y` on a step of length `h` from values and derivatives.
fn hermite(y0: f64, d0: f64, y1: f64, d1: f64, h: f64, th: f64) -> f64 {
    let th2 = th * th;
    let th3 = th2 * th;
    let h00 = 2.0 * th3 - 3.0 * th2 + 1.0;
    let h10 = th3 - 2.0 * th2 + th;
    let h01 = -2.0 * th3 + 3.0 * th2;
    let h11 = th3 - th2;
    h00 * y0 + h10 * h * d0 + h01 * y1 + h11 * h * d1
}

/// Root of an increasing function `g` on [0, 1] with g(0) <= 0 <= g(1), to the resolution of
/// theta, by Brent's method ([`brent_root`]); `guess` where the ends do not bracket a root
/// (round-off of a time outside the step).
pub(crate) fn invert_monotone(mut g: impl FnMut(f64) -> f64, guess: f64) -> f64 {
    let ends = ((0.0, g(0.0)), (1.0, g(1.0)));
    let found = brent_root::<NoBracket>(|x| Ok(g(x)), ends.0, ends.1, 4.0 * f64::EPSILON);
    found.map_or(guess.clamp(0.0, 1.0), |r| r.x)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A two-grain DOP853 segment whose velocity rows are `f0` and `f1` (positions and time
    /// unused), both grains integrated.
    fn two_grain_check(f0: [f64; DENSE_ROWS], f1: [f64; DENSE_ROWS], check: impl Fn(&Segment)) {
        let system = match System::new(vec![1.0; 2], vec![1.0], 2.0) {
            Ok(s) => s,
            Err(e) => panic!("test system: {e}"),
        };
        let ncomp = 5;
        let y0 = [0.0, 0.0, 0.5, 0.25, 0.0];
        let mut coeffs = vec![0.0; DENSE_ROWS * ncomp];
        for r in 0..DENSE_ROWS {
            coeffs[r * ncomp + 2] = f0[r];
            coeffs[r * ncomp + 3] = f1[r];
        }
        let (x, v, t_ref) = ([0.0; 2], [0.0; 2], [0.0; 2]);
        let seg = Segment {
            system: &system,
            t0: 0.0,
            t1: 1.0,
            time_linear: true,
            interp: Interpolant::Rk {
                y0: &y0,
                coeffs: &coeffs,
                ncomp,
            },
            slot: &[0, 1],
            integrated: &[0, 1],
            free: FreeFlight {
                x_ref: &x,
                v: &v,
                t_ref: &t_ref,
            },
            events: &[],
            cover: Cover::All,
            interior: true,
        };
        check(&seg);
    }

    /// A trend is claimed only where the sampled interpolant is monotone, and the range of a
    /// difference contains every sampled difference.
    #[test]
    fn velocity_screen_and_difference_range_hold_on_samples() {
        // theta (1 + (1 - theta) 0.5): rising (derivative 1.5 - theta > 0); its negative falls;
        // theta (0 + (1 - theta) 2): a maximum inside, no trend.
        let rising = [1.0, 0.5, 0.0, 0.0, 0.0, 0.0, 0.0];
        let falling = rising.map(|c| -c);
        let bump = [0.0, 2.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        two_grain_check(rising, bump, |seg| {
            assert_eq!(
                seg.velocity_screen(0, f64::NEG_INFINITY, f64::NEG_INFINITY),
                Screen::Rising
            );
            assert!(matches!(
                seg.velocity_screen(1, f64::NEG_INFINITY, f64::NEG_INFINITY),
                Screen::Mixed(_)
            ));
            let (lo, hi) = seg.velocity_difference_range(0, 1);
            for k in 0..=100 {
                let th = k as f64 / 100.0;
                let g = seg.velocity(0, th) - seg.velocity(1, th);
                assert!(g >= lo && g <= hi, "theta {th}: {g} outside [{lo}, {hi}]");
            }
            // The two ranges, [0.5, 1.5] and [0.25, 0.75], would give a width of 1.5.
            assert!(
                hi - lo < 1.3,
                "no tighter than the two ranges: [{lo}, {hi}]"
            );
        });
        two_grain_check(falling, rising, |seg| {
            assert_eq!(
                seg.velocity_screen(0, f64::NEG_INFINITY, f64::NEG_INFINITY),
                Screen::Falling
            );
        });
    }

    /// The Bernstein coefficients reproduce the nested form: `sum_i c_i B_i(theta)` equals the
    /// interpolant at every theta, and the hull contains it.
    #[test]
    fn bernstein_weights_reproduce_the_nested_form() {
        let f = [0.3, -1.7, 2.9, 0.45, -3.2, 1.1, -0.6];
        let c = bernstein(&f);
        let (lo, hi) = hull(&f);
        let binom = [1.0, 7.0, 21.0, 35.0, 35.0, 21.0, 7.0, 1.0];
        for k in 0..=100 {
            let th = k as f64 / 100.0;
            let nested = horner7(&f, 1, 0, th);
            let bern: f64 = (0..=7)
                .map(|i| c[i] * binom[i] * th.powi(i as i32) * (1.0 - th).powi(7 - i as i32))
                .sum();
            assert!(
                (nested - bern).abs() < 1e-13,
                "theta {th}: {nested} vs {bern}"
            );
            assert!(nested >= lo - 1e-13 && nested <= hi + 1e-13);
        }
    }
}
