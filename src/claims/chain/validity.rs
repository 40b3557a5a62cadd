//! `validity-limit` (Fig. 9, label `error`): the average amplitude difference between the
//! exact decorated chain and its effective chain, as a function of the small radius r.

use super::numerics::{brent_root, median};
use super::{
    large_peaks, mean, percent_differences, run, scene_with, tighter_rtol, ChainClaimError,
    Stability, RTOL,
};
use crate::scene::StartName;
use crate::units::HERTZ_EXPONENT;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// The embedded scene swept (decorated, N = 50, peak velocities of the large granules).
pub const VALIDITY_SCENE: &str = "error";
/// The paper's threshold: "remains under 1% up to about r = 0.4".
pub const THRESHOLD_PERCENT: f64 = 1.0;
/// Spacing of the grid on which crossings are bracketed (the same in quick and full mode).
pub const GRID_STEP: f64 = 0.05;
/// Number of grid points: r = 0.05, 0.10, ..., 0.70.
pub const GRID_POINTS: usize = 14;
/// Spacing of the quick-mode curve (grid points and their midpoints).
pub const QUICK_CURVE_STEP: f64 = 0.025;
/// Spacing of the full-mode curve: r = 0.05, 0.06, ..., 0.70 (the grid is every fifth point).
/// Fine enough to see the bump of D above 1% near r = 0.36-0.37 that the grid steps over.
pub const CURVE_STEP: f64 = 0.01;
/// The accuracy in r the claim asks of every crossing (the claim's specification: crossings "refined by Brent's method
/// on r to 0.002"); every reported bracket is at most this wide.
pub const R_TOLERANCE: f64 = 0.002;
/// The bracket width at which Brent's method actually stops: well inside [`R_TOLERANCE`], for
/// a few more evaluations (its convergence is superlinear), so that D at the estimate is 1% to
/// about 1e-4 percentage points (D rises by about 30 percentage points per unit of r near r1)
/// and the stability figure of r1 measures the integrator, not the search.
pub const BRENT_XTOL: f64 = 1e-6;
/// Width of the window above r1 for the "sharp rise": [r1, r1 + 0.15].
pub const RISE_WINDOW: f64 = 0.15;
/// Lower end of the window below r1: [0.1, r1].
pub const BELOW_FROM: f64 = 0.1;
/// Granules left out at each end for the trimmed mean.
pub const TRIMMED: usize = 2;

/// The amplitude difference at one small radius.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ValidityPoint {
    /// Small radius r.
    pub r: f64,
    /// Whether r is on the crossing grid (false: an extra point of the full-mode curve).
    pub on_grid: bool,
    /// The claim's measure: mean over the large granules of
    /// 100 |vpeak_exact - vpeak_effective| / vpeak_exact (effective start `paper`, v = 1).
    pub mean_percent: f64,
    /// The median over the large granules of the same percentages.
    pub median_percent: f64,
    /// The mean without the first and last [`TRIMMED`] large granules.
    pub trimmed_mean_percent: f64,
    /// The mean with the momentum-matched effective start (v = 1/mu_1) instead; computed on
    /// the curve's points only (not at refinement and slope points).
    pub mean_percent_momentum_matched: Option<f64>,
    /// Per large granule k = 1..N, the percentages (paper start).
    pub per_granule_percent: Vec<f64>,
}

/// A crossing of 1% between two grid points, refined by Brent's method.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Crossing {
    /// The grid point below the crossing.
    pub grid_lower: f64,
    /// The grid point above it.
    pub grid_upper: f64,
    /// True when the difference rises through 1% with r.
    pub rising: bool,
    /// The refined crossing (Brent's estimate).
    pub r: f64,
    /// The final bracket, at most [`BRENT_XTOL`] (so at most [`R_TOLERANCE`]) wide.
    pub bracket: [f64; 2],
    /// Evaluations (pairs of runs) of the refinement.
    pub evaluations: usize,
    /// The amplitude difference at `r` (its `mean_percent` is 1% to the refinement's accuracy).
    pub point: ValidityPoint,
}

/// The mean slope of the difference over a window of r: (D(to) - D(from)) / (to - from), the
/// mean of dD/dr over [from, to].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SlopeWindow {
    /// Lower end of the window.
    pub from: f64,
    /// Upper end.
    pub to: f64,
    /// D(from), percent.
    pub value_from: f64,
    /// D(to), percent.
    pub value_to: f64,
    /// The mean slope, percent per unit of r.
    pub slope: f64,
}

impl SlopeWindow {
    fn new(from: (f64, f64), to: (f64, f64)) -> Self {
        SlopeWindow {
            from: from.0,
            to: to.0,
            value_from: from.1,
            value_to: to.1,
            slope: (to.1 - from.1) / (to.0 - from.0),
        }
    }
}

/// The Fig. 9 sweep and its crossings of 1%.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ValiditySweep {
    /// Quick mode: the curve has spacing [`QUICK_CURVE_STEP`] (full: [`CURVE_STEP`]).
    pub quick: bool,
    /// Integrator tolerance.
    pub rtol: f64,
    /// The threshold, percent.
    pub threshold_percent: f64,
    /// The crossing grid's spacing.
    pub grid_step: f64,
    /// The accuracy in r asked of the crossings.
    pub r_tolerance: f64,
    /// The bracket width at which Brent's method stopped.
    pub brent_xtol: f64,
    /// The curve (grid points, plus midpoints in full mode), increasing r.
    pub curve: Vec<ValidityPoint>,
    /// Every crossing of 1% on the grid, increasing r.
    pub crossings: Vec<Crossing>,
    /// The first crossing.
    pub r1: Option<f64>,
    /// Mean slope over [r1, r1 + 0.15].
    pub slope_above: Option<SlopeWindow>,
    /// Mean slope over [0.1, r1].
    pub slope_below: Option<SlopeWindow>,
    /// slope_above / slope_below (the claim's "sharp rise").
    pub slope_ratio: Option<f64>,
    /// Where the other measures first cross 1% (grid, linear interpolation; not refined).
    pub other_measures: OtherMeasures,
    /// Full mode: every pair of consecutive curve points (spacing [`CURVE_STEP`]) between
    /// which the mean crosses 1%; empty in quick mode. No verdict uses it.
    pub curve_brackets: Vec<[f64; 2]>,
    /// Full mode: the first of `curve_brackets` refined like the grid's crossings (a crossing
    /// the grid may step over); `None` in quick mode. No verdict uses it.
    pub first_curve_crossing: Option<Crossing>,
    /// `r1` and `slope_ratio` at the tighter tolerance (the first grid bracket refined again).
    pub stability: Vec<Stability>,
}

/// Paper label `error` (Fig. 9), claim `validity-limit`: "The average percent difference
/// remains under 1% up to about r = 0.4 and beyond that rises sharply."
///
/// Decorated chain, N = 50 (scene `error`), r = 0.05, 0.10, ..., 0.70 ([`GRID_POINTS`]):
/// the mean over large granules of 100 |vpeak_exact - vpeak_effective| / vpeak_exact (also
/// median, trimmed mean and the momentum-matched start). Every grid interval where the mean
/// crosses 1% is refined by Brent's method to [`BRENT_XTOL`] (the claim asks for
/// [`R_TOLERANCE`]); r1 is the first. The slopes are
/// mean slopes over [r1, r1 + 0.15] and [0.1, r1], computed from D at the window ends.
/// `quick` only leaves out the full curve's points between grid points (spacing
/// [`CURVE_STEP`], and the refinement of its first crossing, which the grid may step over);
/// the grid, the refinement of its crossings, r1 and the slopes are the same in both modes.
///
/// # Errors
/// A [`ChainClaimError`] if a scene or run fails.
pub fn validity_limit(quick: bool) -> Result<ValiditySweep, ChainClaimError> {
    let radii: Vec<(f64, bool)> = if quick {
        // The grid points (computed exactly as in full mode) and the midpoints between them:
        // 27 curve points, enough to draw Fig. 9, at spacing [`QUICK_CURVE_STEP`].
        (1..=GRID_POINTS)
            .flat_map(|i| {
                let grid = ((5 * i) as f64 / 100.0, true);
                let mid = ((5 * i) as f64 + 2.5) / 100.0;
                std::iter::once(grid).chain((i < GRID_POINTS).then_some((mid, false)))
            })
            .collect()
    } else {
        (5..=5 * GRID_POINTS)
            .map(|i| (i as f64 / 100.0, i % 5 == 0))
            .collect()
    };
    let curve = radii
        .par_iter()
        .map(|&(r, on_grid)| point(r, on_grid, true, RTOL))
        .collect::<Result<Vec<_>, _>>()?;
    let on_grid: Vec<&ValidityPoint> = curve.iter().filter(|p| p.on_grid).collect();
    let brackets = sign_changes(&on_grid);
    let all: Vec<&ValidityPoint> = curve.iter().collect();
    let curve_brackets = if quick {
        Vec::new()
    } else {
        sign_changes(&all)
    };
    let below = on_grid
        .iter()
        .find(|p| p.r == BELOW_FROM)
        .map(|p| (p.r, p.mean_percent));
    let ((crossings, first_on_curve), tighter) = rayon::join(
        || {
            rayon::join(
                || {
                    brackets
                        .par_iter()
                        .map(|(a, b)| refine(a, b, RTOL))
                        .collect::<Result<Vec<_>, _>>()
                },
                || {
                    curve_brackets
                        .first()
                        .map(|(a, b)| refine(a, b, RTOL))
                        .transpose()
                },
            )
        },
        || tighter_headlines(brackets.first().copied()),
    );
    let (crossings, first_curve_crossing) = (crossings?, first_on_curve?);
    let (tight_r1, tight_ratio) = tighter?;
    let (slope_below, slope_above) = match crossings.first() {
        Some(c) => slopes(c, below, RTOL)?,
        None => (None, None),
    };
    let slope_ratio = ratio(slope_above, slope_below);
    let r1 = crossings.first().map(|c| c.r);
    Ok(ValiditySweep {
        quick,
        rtol: RTOL,
        threshold_percent: THRESHOLD_PERCENT,
        grid_step: GRID_STEP,
        r_tolerance: R_TOLERANCE,
        brent_xtol: BRENT_XTOL,
        other_measures: OtherMeasures::of(&on_grid),
        curve_brackets: curve_brackets.iter().map(|(a, b)| [a.r, b.r]).collect(),
        first_curve_crossing,
        curve,
        crossings,
        r1,
        slope_above,
        slope_below,
        slope_ratio,
        stability: vec![
            Stability::new("r1", r1, tight_r1),
            Stability::new("slope_ratio", slope_ratio, tight_ratio),
        ],
    })
}

/// Consecutive pairs of `points` between which the mean crosses the threshold.
fn sign_changes<'a>(points: &[&'a ValidityPoint]) -> Vec<(&'a ValidityPoint, &'a ValidityPoint)> {
    points
        .windows(2)
        .map(|w| (w[0], w[1]))
        .filter(|(a, b)| {
            (a.mean_percent - THRESHOLD_PERCENT) * (b.mean_percent - THRESHOLD_PERCENT) <= 0.0
        })
        .collect()
}

/// The first 1% crossing of the other measures of the curve, by linear interpolation between
/// the grid points that bracket it (informative: no verdict uses them, so they are not refined).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OtherMeasures {
    /// The median over granules.
    pub median_r1: Option<f64>,
    /// The mean without the first and last two granules.
    pub trimmed_mean_r1: Option<f64>,
    /// The mean with the momentum-matched effective start.
    pub momentum_matched_r1: Option<f64>,
}

impl OtherMeasures {
    fn of(grid: &[&ValidityPoint]) -> Self {
        let first = |value: fn(&ValidityPoint) -> Option<f64>| {
            grid.windows(2).find_map(|w| {
                let a = value(w[0])? - THRESHOLD_PERCENT;
                let b = value(w[1])? - THRESHOLD_PERCENT;
                (a * b <= 0.0 && a != b).then(|| w[0].r + (w[1].r - w[0].r) * a / (a - b))
            })
        };
        OtherMeasures {
            median_r1: first(|p| Some(p.median_percent)),
            trimmed_mean_r1: first(|p| Some(p.trimmed_mean_percent)),
            momentum_matched_r1: first(|p| p.mean_percent_momentum_matched),
        }
    }
}

/// The amplitude differences at small radius `r`: the exact run and the effective run (paper
/// start), and on curve points (`on_grid` or a full-mode midpoint: `curve`) also the
/// momentum-matched effective run.
fn point(r: f64, on_grid: bool, curve: bool, rtol: f64) -> Result<ValidityPoint, ChainClaimError> {
    let at = MapPoint {
        r,
        taper: 0.0,
        exponent: HERTZ_EXPONENT,
    };
    let exact = sweep_scene(at, None, rtol)?;
    let paper = sweep_scene(at, Some(StartName::Paper), rtol)?;
    let matched = curve
        .then(|| sweep_scene(at, Some(StartName::MomentumMatched), rtol))
        .transpose()?;
    let (e, (p, m)) = rayon::join(
        || run(&exact),
        || rayon::join(|| run(&paper), || matched.as_ref().map(run).transpose()),
    );
    let ve = large_peaks(&exact, &e?)?;
    let per = percent_differences(&ve, &large_peaks(&paper, &p?)?);
    let matched_mean = match (matched.as_ref(), m?) {
        (Some(scene), Some(outcome)) => Some(mean(&percent_differences(
            &ve,
            &large_peaks(scene, &outcome)?,
        ))),
        _ => None,
    };
    let trimmed = &per[TRIMMED.min(per.len())..per.len().saturating_sub(TRIMMED)];
    Ok(ValidityPoint {
        r,
        on_grid,
        mean_percent: mean(&per),
        median_percent: median(&per),
        trimmed_mean_percent: mean(trimmed),
        mean_percent_momentum_matched: matched_mean,
        per_granule_percent: per,
    })
}

/// The chain of the validity map: the `error` scene (decorated, N = 50) with small radius `r`,
/// taper `S` (tapered decorated when S > 0) and exponent `n`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MapPoint {
    /// Small radius.
    pub r: f64,
    /// Taper S (0: the simple decorated chain).
    pub taper: f64,
    /// Exponent n.
    pub exponent: f64,
}

/// The swept scene at `at`: the exact decorated chain (`start` = `None`) or its effective
/// chain with the given start.
fn sweep_scene(
    at: MapPoint,
    start: Option<StartName>,
    rtol: f64,
) -> Result<crate::scene::Scene, ChainClaimError> {
    scene_with(VALIDITY_SCENE, rtol, |f| {
        if at.taper > 0.0 {
            f.chain.kind = Some(crate::scene::ChainKind::Tapered);
            f.chain.taper = Some(at.taper);
        }
        f.chain.small_radius = Some(at.r);
        f.chain.exponent = Some(at.exponent);
        if let Some(start) = start {
            f.chain.effective = Some(true);
            f.chain.effective_start = Some(start);
        }
    })
}

/// Why the validity map over the exponent stops at n = 2, measured on its smallest radius: the
/// map's own run (to the last contact's opening) at an exponent below 2 and at n = 2, and the
/// run below 2 to the time the run at n = 2 ends, under a budget of step attempts.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BelowTwo {
    /// The radius and the exponent below 2 probed.
    pub at: MapPoint,
    /// When the map's run below 2 stops: the last contact opens by the precursor, before the
    /// pulse has travelled.
    pub stop_time: f64,
    /// When the map's run at n = 2 stops (the pulse has left the chain).
    pub end_at_two: f64,
    /// The budget of step attempts of the run below 2 to `end_at_two`.
    pub budget: u64,
    /// The time that run reached within its budget.
    pub reached: f64,
    /// Contact events it handled on the way.
    pub events: u64,
}

/// Measures [`BelowTwo`] at `at` (exponent below 2) with a budget of `budget` step attempts.
///
/// # Errors
/// A [`ChainClaimError`] if a scene does not resolve or the run at n = 2 fails.
pub fn below_two(at: MapPoint, rtol: f64, budget: u64) -> Result<BelowTwo, ChainClaimError> {
    let two = MapPoint {
        exponent: 2.0,
        ..at
    };
    let end_at_two = run(&sweep_scene(two, None, rtol)?)?.run.state.t;
    let stop_time = sweep_scene(at, None, rtol)?.run()?.run.state.t;
    let capped = scene_with(VALIDITY_SCENE, rtol, |f| {
        f.chain.small_radius = Some(at.r);
        f.chain.exponent = Some(at.exponent);
        f.observe.until = Some(crate::scene::UntilName::Time);
        f.observe.t_end = Some(end_at_two);
        f.integrator.max_steps = Some(budget);
        // How far a budget of step attempts goes: with clusters a run stopped inside a
        // synchronisation interval keeps only the state at its start, which would hide the
        // progress made in it.
        f.integrator.clusters = Some(false);
    })?
    .run()?;
    Ok(BelowTwo {
        at,
        stop_time,
        end_at_two,
        budget,
        reached: capped.run.state.t,
        events: capped.run.counters.events,
    })
}

/// The average amplitude difference (DESIGN.md section 3: mean over large granules of
/// 100 |vpeak_exact - vpeak_effective| / vpeak_exact, paper start) of the chain `at`, at
/// tolerance `rtol`: one point of the validity map beyond the paper (r-S and r-n planes).
///
/// # Errors
/// A [`ChainClaimError`] if a scene does not resolve or a run fails.
pub fn mean_amplitude_difference(at: MapPoint, rtol: f64) -> Result<f64, ChainClaimError> {
    let exact = sweep_scene(at, None, rtol)?;
    let paper = sweep_scene(at, Some(StartName::Paper), rtol)?;
    let (e, p) = rayon::join(|| run(&exact), || run(&paper));
    let per = percent_differences(&large_peaks(&exact, &e?)?, &large_peaks(&paper, &p?)?);
    Ok(mean(&per))
}

/// Refines the crossing between grid points `lo` and `hi` at tolerance `rtol`.
fn refine(lo: &ValidityPoint, hi: &ValidityPoint, rtol: f64) -> Result<Crossing, ChainClaimError> {
    let mut evaluated: Vec<ValidityPoint> = vec![lo.clone(), hi.clone()];
    let root = brent_root::<ChainClaimError>(
        |r| {
            let p = point(r, false, false, rtol)?;
            let value = p.mean_percent - THRESHOLD_PERCENT;
            evaluated.push(p);
            Ok(value)
        },
        (lo.r, lo.mean_percent - THRESHOLD_PERCENT),
        (hi.r, hi.mean_percent - THRESHOLD_PERCENT),
        BRENT_XTOL.min(R_TOLERANCE),
    )?;
    let at = evaluated
        .iter()
        .find(|p| p.r == root.x)
        .cloned()
        .ok_or_else(|| ChainClaimError::Numerics {
            what: "validity crossing",
            reason: format!("the estimate r = {} was never evaluated", root.x),
        })?;
    Ok(Crossing {
        grid_lower: lo.r,
        grid_upper: hi.r,
        rising: hi.mean_percent > lo.mean_percent,
        r: root.x,
        bracket: [root.lower, root.upper],
        evaluations: root.evaluations,
        point: ValidityPoint {
            on_grid: false,
            ..at
        },
    })
}

/// The slope windows below and above the first crossing `c` (`below`: r = 0.1 and D there).
fn slopes(
    c: &Crossing,
    below: Option<(f64, f64)>,
    rtol: f64,
) -> Result<(Option<SlopeWindow>, Option<SlopeWindow>), ChainClaimError> {
    let at = (c.r, c.point.mean_percent);
    let top = point(c.r + RISE_WINDOW, false, false, rtol)?;
    let above = SlopeWindow::new(at, (top.r, top.mean_percent));
    let below = below.filter(|b| b.0 < c.r).map(|b| SlopeWindow::new(b, at));
    Ok((below, Some(above)))
}

fn ratio(above: Option<SlopeWindow>, below: Option<SlopeWindow>) -> Option<f64> {
    above.zip(below).map(|(a, b)| a.slope / b.slope)
}

/// r1 and the slope ratio at the tighter tolerance: the first grid bracket's ends evaluated
/// again, refined, and the slope windows recomputed.
fn tighter_headlines(
    bracket: Option<(&ValidityPoint, &ValidityPoint)>,
) -> Result<(Option<f64>, Option<f64>), ChainClaimError> {
    let Some((lo, hi)) = bracket else {
        return Ok((None, None));
    };
    let rtol = tighter_rtol();
    let (a, (b, base)) = rayon::join(
        || point(lo.r, true, false, rtol),
        || {
            rayon::join(
                || point(hi.r, true, false, rtol),
                || point(BELOW_FROM, true, false, rtol),
            )
        },
    );
    let (a, b, base) = (a?, b?, base?);
    if (a.mean_percent - THRESHOLD_PERCENT) * (b.mean_percent - THRESHOLD_PERCENT) > 0.0 {
        return Ok((None, None));
    }
    let c = refine(&a, &b, rtol)?;
    let (below, above) = slopes(&c, Some((base.r, base.mean_percent)), rtol)?;
    Ok((Some(c.r), ratio(above, below)))
}
