//! Locating contact events on the dense output of a step.

#[cfg(doc)]
use crate::integrate::dense::ContactCourse;
use crate::integrate::dense::{hull, EndJet, EventKind, Segment};
use crate::integrate::dop853 as tab;
use crate::numerics::sign_change;

/// Samples per step for the event search (interior points plus the ends).
pub(super) const EVENT_SAMPLES: usize = 8;

/// The first crossing of contact `j`'s overlap in the direction of `kind` before `bound`.
///
/// First an exact bound of the interpolant over the step (the hull of its Bernstein
/// coefficients) rules most contacts out;
/// then the overlap is sampled (on the contact's own polynomials, [`ContactCourse`]), and
/// between samples where the relative velocity changes sign
/// (an extremum of the overlap) the extremum is located, so that a grazing contact that closes
/// and reopens between two samples is not missed.
pub(super) fn find_crossing(
    seg: &Segment<'_>,
    j: usize,
    kind: EventKind,
    bound: f64,
) -> Option<f64> {
    let sign = direction(kind);
    let course = seg.contact_course(j);
    // g > 0 means "past the event".
    let g = |th: f64| sign * course.map_or_else(|| seg.overlap(j, th), |c| c.overlap_at(th));
    let g0 = g(0.0);
    let gd = |th: f64| {
        let rate = |th| seg.velocity(j, th) - seg.velocity(j + 1, th);
        sign * course.map_or_else(|| rate(th), |c| c.rate_at(th))
    };
    let d0 = gd(0.0);
    if kind == EventKind::Release && g0 > 0.0 && d0 > 0.0 {
        // A closed contact already open and opening further: a release at the very end of
        // the previous step (tied with the event that step ended at, or within round-off of
        // its end) that no step applied. It is at the current time.
        return Some(0.0);
    }
    if course.is_some_and(|c| !may_cross(&c.overlap, sign, g0)) {
        return None;
    }
    let (mut prev_th, mut prev_g, mut prev_d) = (0.0, g0, d0);
    for i in 1..=EVENT_SAMPLES {
        if prev_th >= bound {
            return None;
        }
        let th = i as f64 / EVENT_SAMPLES as f64;
        let (gi, di) = (g(th), gd(th));
        if prev_g <= 0.0 && gi > 0.0 {
            return Some(root(&g, (prev_th, prev_g), (th, gi), seg));
        }
        if prev_g <= 0.0 && gi <= 0.0 && prev_d > 0.0 && di < 0.0 {
            let peak = root(&|x| -gd(x), (prev_th, -prev_d), (th, -di), seg);
            let g_peak = g(peak);
            if g_peak > 0.0 {
                return Some(root(&g, (prev_th, prev_g), (peak, g_peak), seg));
            }
        }
        (prev_th, prev_g, prev_d) = (th, gi, di);
    }
    None
}

/// When an open contact between a grain in free flight and an integrated grain, which still
/// overlaps by round-off (a release leaves that, see `Stepper::compressed`), closes: where its
/// grains stop separating, at once if they do not separate, else at the first sign change of
/// the relative velocity before `bound`. Such a contact carries no force (`rk::rhs`): without
/// this, two grains whose separation reverses inside the round-off overlap would pass through
/// each other. (Between two integrated grains the force acts whatever the contact's state.)
pub(super) fn reapproach(seg: &Segment<'_>, j: usize, bound: f64) -> Option<f64> {
    let gd = |th: f64| seg.velocity(j, th) - seg.velocity(j + 1, th);
    let mut prev = (0.0, gd(0.0));
    if prev.1 >= 0.0 {
        return Some(0.0);
    }
    for i in 1..=EVENT_SAMPLES {
        if prev.0 >= bound {
            return None;
        }
        let th = i as f64 / EVENT_SAMPLES as f64;
        let di = gd(th);
        if di > 0.0 {
            return Some(root(&gd, prev, (th, di), seg));
        }
        prev = (th, di);
    }
    None
}

/// Whether `g0 + sign (d(theta) - d(0))`, with `rows` those of the overlap `d`, may become
/// positive during the step, from exact bounds of the interpolant: first the sum of its
/// coefficients' sizes (cheap, enough for most contacts), then the hull of its Bernstein
/// coefficients ([`hull`]), much tighter. Both are widened by `1e-12` of that sum, more than the
/// round-off of evaluating the interpolant.
fn may_cross(rows: &[f64; tab::DENSE_ROWS], sign: f64, g0: f64) -> bool {
    let f: [f64; tab::DENSE_ROWS] = std::array::from_fn(|r| sign * rows[r]);
    let size: f64 = f.iter().map(|x| x.abs()).sum();
    let slack = 1e-12 * size;
    g0 + size + slack > 0.0 && g0 + hull(&f).1 + slack > 0.0
}

/// How many times the ends' largest term [`weak_rate_bound`] allows for inside a step.
const END_WEAK_FACTOR: f64 = 1e3;

/// Whether the ends of a step rule out an event in the direction `sign` ([`direction`]) of the
/// contact whose overlap is `overlap` ([`EndJet`]): `sign * overlap` stays below zero.
pub(super) fn ends_rule_out(overlap: &EndJet, sign: f64) -> bool {
    overlap.times(sign).stays_negative()
}

/// A generous bound of a contact's relative velocity during a step of size `h`, from its
/// overlap's jet: [`END_WEAK_FACTOR`] times the largest of the ends' values, slopes and
/// curvatures, per unit of time. It decides only whether an event would be weak
/// (`Stepper::is_weak`), that is, whether its force is far below the tolerance, which at the
/// front of a pulse (overlaps of 1e-20 and far below, growing by orders of magnitude per step)
/// holds by a wide margin whatever the course inside the step.
pub(super) fn weak_rate_bound(overlap: &EndJet, h: f64) -> f64 {
    let ends = overlap
        .value
        .iter()
        .chain(&overlap.slope)
        .chain(&overlap.curvature);
    END_WEAK_FACTOR * ends.fold(0.0f64, |a, x| a.max(x.abs())) / h
}

/// The sign that makes `sign * overlap` rise through zero at an event of this kind: the overlap
/// rises through zero at an onset and falls through it at a release.
pub(super) fn direction(kind: EventKind) -> f64 {
    match kind {
        EventKind::Onset => 1.0,
        EventKind::Release => -1.0,
    }
}

/// Root of `g` in [a, b] with g(a) <= 0 < g(b), both values known, to the time resolution
/// ([`Segment::theta_tolerance`]), by [`sign_change`]. Returns the end of the final bracket past
/// the event.
pub(super) fn root(g: &dyn Fn(f64) -> f64, a: (f64, f64), b: (f64, f64), seg: &Segment<'_>) -> f64 {
    sign_change(g, a, b, seg.theta_tolerance()).after
}
