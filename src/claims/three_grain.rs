//! Claims of Sec. III A (and the five-grain chain of Sec. III B) against the exact dynamics:
//! the mean small-granule position, the size of the oscillation, the effective pair, and the
//! small granule's frequency (Fig. 1-3).

use super::figures::{FIGURE0, FIGURE1, FIGURE2};
use super::measure::{
    numeric_outcome, run, scene_at, scene_with_radius, system_trajectory, trajectory, worst,
    Numeric,
};
use super::{Claim, ClaimError, Kind, Mode, Outcome};
use crate::bca;
use crate::chain::Chain;
use crate::effective;
use crate::integrate::{integrate, Method, Settings, State, System, Until};
use crate::observe::{FrequencyObserver, TrajectoryRow};
use crate::prec::{word_bound, Rule, PERCENT_MARGIN};
use crate::scene::StartName;
use crate::units::HERTZ_EXPONENT;
use rayon::prelude::*;
use serde::Serialize;
use serde_json::json;
use std::f64::consts::PI;

/// Sampling interval of the trajectories the mean-position claims read (the oscillation period
/// at r = 0.3 is about 1.1, so a period has about 1000 samples).
pub const XBAR_SAMPLE_DT: f64 = 1e-3;

/// The five-grain chain of `xbar-weights`: tapered decorated, N = 3 large granules
/// (radii 1, 0.9, 0.8), small radius 0.3.
pub const FIVE_GRAIN: (usize, f64, f64) = (3, 0.3, 0.1);

/// The small radii of `frequency-vs-exact` (Fig. 3, figure2): 0.05 to 0.5 in steps of 0.05.
pub const FREQUENCY_RADII: &[f64] = &[0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5];

/// The radii of the quick sweep: the two ends (which the verdict reads) and the middle.
pub const FREQUENCY_RADII_QUICK: &[f64] = &[0.05, 0.25, 0.5];

/// The integrator tolerance of `frequency-vs-exact` (that of the figure2 scenes).
pub const FREQUENCY_RTOL: f64 = 1e-11;

/// The largest radius of the embedded figure2 scenes (reported beside the verdict's r = 0.5).
pub const FIGURE2_LARGEST_SCENE: f64 = 0.4;

/// The paper's percent differences: 14% for the smallest granules, 20% for the largest.
pub const PAPER_PERCENTS: (f64, f64) = (14.0, 20.0);

/// The three-grain claims.
pub const CLAIMS: &[Claim] = &[
    Claim {
        id: "xbar-equal",
        labels: &["eq-1aa", "displacement-1", "a"],
        figure: Some(FIGURE0),
        words: "At the time when the small particle executes oscillations with maximum frequency, we have xbar_k'' = 0. From Eq. (a), this implies that xbar_k = (x_{k+1} + x_{k-1})/2.",
        kind: Kind::Approximation,
        rule: Rule::Words("small"),
        scenes: &["figure0"],
        check: xbar_equal,
    },
    Claim {
        id: "xbar-weights",
        labels: &["lg-2", "lg-3"],
        figure: None,
        words: "Following the same steps that led from Eq. (displacement-1) to Eq. (eq-1aa), we now obtain for the smaller granules xbar_i = (x_{i-1} + alpha_i x_{i+1})/(1 + alpha_i)",
        kind: Kind::Approximation,
        rule: Rule::Words("small"),
        scenes: &[],
        check: xbar_weights,
    },
    Claim {
        id: "mass-3grain",
        labels: &["massren", "eq-5", "effective-potential", "eq-1aaaa"],
        figure: Some(FIGURE1),
        words: "As we see from the figure, the behavior of the large particles is captured very accurately by the effective interaction given by Eq. (effective-potential).",
        kind: Kind::Approximation,
        rule: Rule::Words("excellent"),
        scenes: &["three-grain"],
        check: mass_3grain,
    },
    Claim {
        id: "frequency-vs-exact",
        labels: &["freq-1", "eq-3", "displacement-1"],
        figure: Some(FIGURE2),
        words: "the percent difference between the two is 14% for the smallest granules and 20% for the largest granules shown in the figure.",
        kind: Kind::Numeric,
        rule: Rule::PaperNumber {
            margin: PERCENT_MARGIN,
        },
        scenes: &["figure2-r0.05"],
        check: frequency_vs_exact,
    },
    Claim {
        id: "small-amplitude",
        labels: &["displacement-1", "eq-1aa", "a", "b"],
        figure: Some(FIGURE0),
        words: "The \"small amplitude\" in question is the difference between the oscillatory curve and the dashed curve compared to the differences between the dashed curve and the two large-granule displacement curves.",
        kind: Kind::Approximation,
        rule: Rule::Words("small"),
        scenes: &["figure0"],
        check: small_amplitude,
    },
    Claim {
        id: "effective-3grain",
        labels: &["eq-5", "effective-potential", "massren"],
        figure: Some(FIGURE1),
        words: "As we see from the figure, the behavior of the large particles is captured very accurately by the effective interaction given by Eq. (effective-potential).",
        kind: Kind::Approximation,
        rule: Rule::Words("excellent"),
        scenes: &["figure1"],
        check: effective_3grain,
    },
];

fn bound(rule: Rule) -> Result<f64, ClaimError> {
    match rule {
        Rule::Words(w) => word_bound(w)
            .ok_or_else(|| ClaimError::Measurement(format!("word {w} not in the table"))),
        other => other
            .bound()
            .ok_or_else(|| ClaimError::Measurement(format!("rule {} has no bound", other.name()))),
    }
}

/// One oscillation period of a small granule (between consecutive maxima of
/// $w = x_s - \bar x_s$) and the mean of $w$ over it, as a fraction of the mean compression
/// $x_{left} - x_{right}$ of the pair over it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Period {
    /// Start (a maximum of w).
    pub start: f64,
    /// End (the next maximum).
    pub end: f64,
    /// Mean of w over the period / mean compression over it.
    pub offset_fraction: f64,
}

/// The mean-position analysis of one small granule on the window W when both its contacts are
/// closed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MeanPosition {
    /// The small granule (from 1).
    pub granule: usize,
    /// The window W (first contiguous run of samples with both contacts closed).
    pub window: (f64, f64),
    /// The periods on W.
    pub periods: Vec<Period>,
    /// |offset fraction| of the shortest period (the time of maximum frequency).
    pub at_max_frequency: f64,
    /// Largest |offset fraction| over all periods (the whole transfer).
    pub whole_transfer: f64,
    /// max over W of |x_s - xbar_s| / max over W of the pair's compression.
    pub amplitude_fraction: f64,
}

/// Analyses the small granule `s` (from 0) of a sampled trajectory with the mean position
/// `xbar(x_left, x_right)`.
///
/// A contact counts as closed on a sample when its overlap exceeds `resolution`, the run's
/// absolute tolerance: below it the integration does not resolve the sign of an overlap. (Ahead
/// of the pulse the exact precursor overlaps are real but tiny, about 1e-37 three contacts
/// ahead in the five-grain chain, and the dense output gives them either sign; counted as
/// contact, they would end W at once.)
///
/// # Errors
/// [`ClaimError::Measurement`] if the contacts are never closed together or W holds fewer than
/// two full periods.
pub fn mean_position(
    rows: &[TrajectoryRow],
    s: usize,
    resolution: f64,
    xbar: impl Fn(f64, f64) -> Result<f64, ClaimError>,
) -> Result<MeanPosition, ClaimError> {
    let closed =
        |r: &TrajectoryRow| r.x[s - 1] - r.x[s] > resolution && r.x[s] - r.x[s + 1] > resolution;
    let first = rows.iter().position(closed).ok_or_else(|| {
        ClaimError::Measurement(format!("granule {}: contacts never closed together", s + 1))
    })?;
    let len = rows[first..].iter().take_while(|r| closed(r)).count();
    let w_rows = &rows[first..first + len];
    let mut w = Vec::with_capacity(len);
    let mut c = Vec::with_capacity(len);
    for r in w_rows {
        w.push(r.x[s] - xbar(r.x[s - 1], r.x[s + 1])?);
        c.push(r.x[s - 1] - r.x[s + 1]);
    }
    let maxima: Vec<usize> = (1..len.saturating_sub(1))
        .filter(|&i| w[i - 1] < w[i] && w[i] >= w[i + 1])
        .collect();
    if maxima.len() < 3 {
        return Err(ClaimError::Measurement(format!(
            "granule {}: {} oscillation maxima on W, allowed: at least 3",
            s + 1,
            maxima.len()
        )));
    }
    let t = |i: usize| w_rows[i].t;
    let periods: Vec<Period> = maxima
        .windows(2)
        .map(|p| Period {
            start: t(p[0]),
            end: t(p[1]),
            offset_fraction: trapezoid(&w_rows[p[0]..=p[1]], &w[p[0]..=p[1]])
                / trapezoid(&w_rows[p[0]..=p[1]], &c[p[0]..=p[1]]),
        })
        .collect();
    let shortest = periods
        .iter()
        .min_by(|a, b| (a.end - a.start).total_cmp(&(b.end - b.start)))
        .copied()
        .ok_or_else(|| ClaimError::Measurement("no period".into()))?;
    Ok(MeanPosition {
        granule: s + 1,
        window: (w_rows[0].t, w_rows[len - 1].t),
        at_max_frequency: shortest.offset_fraction.abs(),
        whole_transfer: worst(periods.iter().map(|p| p.offset_fraction.abs())),
        amplitude_fraction: worst(w.iter().map(|v| v.abs())) / worst(c.iter().copied()),
        periods,
    })
}

/// $\int y\,dt$ by the trapezoid rule on the rows' times.
fn trapezoid(rows: &[TrajectoryRow], y: &[f64]) -> f64 {
    rows.windows(2)
        .zip(y.windows(2))
        .map(|(r, y)| 0.5 * (y[0] + y[1]) * (r[1].t - r[0].t))
        .sum()
}

/// `eq-1aa` as a closure for [`mean_position`].
fn midpoint(xl: f64, xr: f64) -> Result<f64, ClaimError> {
    Ok(effective::mean_small_position_equal(xl, xr)?)
}

/// The figure0 scene's trajectory, and the small granule's [`MeanPosition`] against `eq-1aa`.
fn three_grain_mean_position(rtol: f64) -> Result<MeanPosition, ClaimError> {
    let scene = scene_at("figure0", rtol, Some(XBAR_SAMPLE_DT))?;
    let (_, rows) = trajectory(&scene)?;
    // The scene's atol is its rtol.
    mean_position(&rows, 1, rtol, midpoint)
}

/// `xbar-equal` (label `eq-1aa`; Fig. 1 (figure0)): on the exact three-grain trajectory
/// (r = 0.3), the small granule's position averaged over one oscillation period minus the
/// midpoint `eq-1aa`, as a fraction of the compression, in the shortest period (maximum
/// frequency: the verdict) and the largest over the whole transfer (beside it).
fn xbar_equal(_: &Mode) -> Result<Outcome, ClaimError> {
    let rule = Rule::Words("small");
    numeric_outcome(rule, bound(rule)?, crate::scene::DEFAULT_RTOL, |rtol| {
        let a = three_grain_mean_position(rtol)?;
        Ok(Numeric {
            measured: a.at_max_frequency,
            reference: 0.0,
            error: a.at_max_frequency,
            text: format!(
                "Period-averaged x_2 - eq-1aa over the compression: {:.2e} at maximum frequency, {:.2e} worst over {} periods of W = [{:.3}, {:.3}].",
                a.at_max_frequency, a.whole_transfer, a.periods.len(), a.window.0, a.window.1
            ),
            data: serde_json::to_value(&a).unwrap_or_default(),
        })
    })
}

/// `xbar-weights` (labels `lg-2`, `lg-3`): as `xbar-equal` on the five-grain tapered chain
/// [`FIVE_GRAIN`] (unequal contacts on each small granule), for both small granules against
/// `lg-2` with $\alpha_i$ of `lg-3`; the verdict takes the worse of the two.
fn xbar_weights(_: &Mode) -> Result<Outcome, ClaimError> {
    let rule = Rule::Words("small");
    numeric_outcome(rule, bound(rule)?, crate::scene::DEFAULT_RTOL, |rtol| {
        let (large, r, taper) = FIVE_GRAIN;
        let chain = Chain::tapered_decorated(large, r, taper, HERTZ_EXPONENT)?;
        let system = System::of_chain(&chain)?;
        let (_, rows) =
            system_trajectory(&system, 1.0, rtol, Until::LastContactOpened, XBAR_SAMPLE_DT)?;
        let k = chain.stiffnesses();
        let analyses = [1usize, 3]
            .iter()
            .map(|&s| {
                let alpha = effective::xbar_alpha(k[s - 1], k[s], chain.exponent())?;
                mean_position(&rows, s, rtol, |xl, xr| {
                    Ok(effective::mean_small_position(xl, xr, alpha)?)
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let at_max = worst(analyses.iter().map(|a| a.at_max_frequency));
        Ok(Numeric {
            measured: at_max,
            reference: 0.0,
            error: at_max,
            text: format!(
                "Five-grain tapered chain (radii {:?}): period-averaged x_s - lg-2 over the compression at maximum frequency {:.2e} (granule 2), {:.2e} (granule 4); worst over the transfer {:.2e}.",
                chain.radii(),
                analyses[0].at_max_frequency,
                analyses[1].at_max_frequency,
                worst(analyses.iter().map(|a| a.whole_transfer))
            ),
            data: serde_json::to_value(&analyses).unwrap_or_default(),
        })
    })
}

/// `small-amplitude` (Fig. 1, figure0): max over W of $|x_s - \bar x_s|$ (`eq-1aa`) over the
/// largest compression of the pair on W, r = 0.3.
fn small_amplitude(_: &Mode) -> Result<Outcome, ClaimError> {
    let rule = Rule::Words("small");
    numeric_outcome(rule, bound(rule)?, crate::scene::DEFAULT_RTOL, |rtol| {
        let a = three_grain_mean_position(rtol)?;
        Ok(Numeric {
            measured: a.amplitude_fraction,
            reference: 0.0,
            error: a.amplitude_fraction,
            text: format!(
                "max over W of |x_2 - eq-1aa| / max compression x_1 - x_3 = {:.3} (r = 0.3, W = [{:.3}, {:.3}]).",
                a.amplitude_fraction, a.window.0, a.window.1
            ),
            data: json!({ "amplitude_fraction": a.amplitude_fraction, "window": a.window }),
        })
    })
}

/// Final velocities and duration of a two-body collision of masses `masses` and stiffness
/// `zeta` from the paper's impact, exactly integrated until it disintegrates.
fn pair_collision(masses: [f64; 2], zeta: f64, rtol: f64) -> Result<[f64; 3], ClaimError> {
    let system = System::new(masses.to_vec(), vec![zeta], HERTZ_EXPONENT)?;
    let run = integrate(
        &system,
        &State::impact(2, 1.0),
        &Settings::dop853(rtol, Until::Disintegrated),
        &mut (),
    )?;
    if run.stop.is_failure() {
        return Err(ClaimError::Measurement(format!(
            "pair run: {}",
            run.stop.name()
        )));
    }
    Ok([run.state.v[0], run.state.v[1], run.state.t])
}

/// `mass-3grain` (labels `massren`, `eq-5`, `effective-potential`): the exact three-grain chain
/// (scene three-grain, r = 0.3, until it disintegrates) against the effective pair of
/// renormalized masses $\mu = 1 + m/2$ and stiffness $\mathcal R/2^{n-1}$: the largest of the
/// final-velocity differences of the large granules (relative to the impact velocity 1) and
/// the relative difference of the collision durations (the verdict); the same pair with
/// $\mu = 1$ beside it (does the renormalization help?).
fn mass_3grain(_: &Mode) -> Result<Outcome, ClaimError> {
    let rule = Rule::Words("excellent");
    numeric_outcome(rule, bound(rule)?, crate::scene::DEFAULT_RTOL, |rtol| {
        let scene = scene_at("three-grain", rtol, None)?;
        let exact = run(&scene)?.run;
        let r = scene.radii()[1];
        let n = scene.chain.exponent();
        let mu = effective::three_grain_mass(r.powi(3))?;
        let zeta = effective::three_grain_stiffness(r)? / 2f64.powf(n - 1.0);
        let (v1, v3, t) = (exact.state.v[0], exact.state.v[2], exact.state.t);
        let compare = |p: [f64; 3]| {
            let velocities = (p[0] - v1).abs().max((p[1] - v3).abs());
            let duration = (p[2] - t).abs() / t;
            (velocities, duration)
        };
        let renormalized = pair_collision([mu, mu], zeta, rtol)?;
        let bare = pair_collision([1.0, 1.0], zeta, rtol)?;
        let (dv, dt) = compare(renormalized);
        let (dv1, dt1) = compare(bare);
        let error = dv.max(dt);
        Ok(Numeric {
            measured: error,
            reference: 0.0,
            error,
            text: format!(
                "Exact: v_1 = {v1:.4}, v_3 = {v3:.4}, duration {t:.4}. Pair mu = 1 + m/2: velocity difference {dv:.2e}, duration {:.4} ({dt:.2e} relative). Pair mu = 1: {dv1:.2e}, duration {:.4} ({dt1:.2e}).",
                renormalized[2], bare[2]
            ),
            data: json!({
                "exact": { "v1": v1, "v3": v3, "duration": t },
                "renormalized": { "mu": mu, "v1": renormalized[0], "v2": renormalized[1], "duration": renormalized[2], "velocity_difference": dv, "duration_difference": dt },
                "bare": { "mu": 1.0, "v1": bare[0], "v2": bare[1], "duration": bare[2], "velocity_difference": dv1, "duration_difference": dt1 },
                "renormalization_helps": error < dv1.max(dt1),
            }),
        })
    })
}

/// The largest $|v_{exact} - v_{eff}| / v_{max}$ over the large granules on the exact run's
/// sampling grid, and the time where it occurs, for the effective pair started as `start`
/// (run to the exact run's t_end); also when the effective pair separates.
fn effective_pair_deviation(
    rows: &[TrajectoryRow],
    t_end: f64,
    start: StartName,
    rtol: f64,
) -> Result<(f64, f64, f64), ClaimError> {
    let mut file = crate::scene::SceneFile::embedded("figure1")?;
    file.chain.effective = Some(true);
    file.chain.effective_start = Some(start);
    let mut eff = file.resolve("figure1-effective")?;
    eff.settings.method = Method::dop853(rtol);
    eff.settings.until = Until::Time(t_end);
    let (_, eff_rows) = trajectory(&eff)?;
    let mut separation = eff.clone();
    separation.settings.until = Until::LastContactOpened;
    let separates = run(&separation)?.run.state.t;
    let v_max = worst(rows.iter().flat_map(|r| [r.v[0].abs(), r.v[2].abs()]));
    let (at_time, deviation) = rows
        .iter()
        .zip(&eff_rows)
        .map(|(a, b)| {
            let d = (a.v[0] - b.v[0]).abs().max((a.v[2] - b.v[1]).abs()) / v_max;
            (a.t, if d.is_nan() { f64::INFINITY } else { d })
        })
        .fold((0.0, 0.0), |best, p| if p.1 > best.1 { p } else { best });
    Ok((deviation, at_time, separates))
}

/// `effective-3grain` (Fig. 2, figure1): max over the grid t = 0, 0.01, ..., t_end of
/// $|v_{exact} - v_{eff}| / v_{max}$ over the two large granules, the effective run (`eq-5`,
/// `massren`, the paper's start v = 1 on $\mu_1$) continued to the exact run's t_end;
/// $v_{max}$ the largest exact large-granule velocity. The momentum-matched start
/// ($v = 1/\mu_1$) beside it.
fn effective_3grain(_: &Mode) -> Result<Outcome, ClaimError> {
    let rule = Rule::Words("excellent");
    numeric_outcome(rule, bound(rule)?, crate::scene::DEFAULT_RTOL, |rtol| {
        let scene = scene_at("figure1", rtol, None)?;
        let (exact, rows) = trajectory(&scene)?;
        let t_end = exact.run.state.t;
        let (deviation, at_time, separates) =
            effective_pair_deviation(&rows, t_end, StartName::Paper, rtol)?;
        let (matched, matched_at, _) =
            effective_pair_deviation(&rows, t_end, StartName::MomentumMatched, rtol)?;
        Ok(Numeric {
            measured: deviation,
            reference: 0.0,
            error: deviation,
            text: format!(
                "max over {} grid times in [0, {t_end:.3}] of |v_exact - v_eff| / v_max over the large granules: {deviation:.2e} (at t = {at_time:.2}; the effective pair separates at t = {separates:.3}). Momentum-matched start: {matched:.2e} (at t = {matched_at:.2}).",
                rows.len()
            ),
            data: json!({
                "deviation": deviation,
                "at_time": at_time,
                "t_end": t_end,
                "effective_separation": separates,
                "grid_points": rows.len(),
                "momentum_matched": { "deviation": matched, "at_time": matched_at },
            }),
        })
    })
}

/// The frequencies at one small radius (Fig. 3, figure2).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FrequencyPoint {
    /// Small radius.
    pub r: f64,
    /// $2\pi f$ of `freq-1` (f is a frequency; the fit gives an angular frequency).
    pub omega_theory: f64,
    /// The paper's fit, constant fixed at 0.5.
    pub omega_fit: f64,
    /// The fit with the constant free.
    pub omega_fit_free: f64,
    /// From the mean period.
    pub omega_mean: f64,
    /// From the shortest half period.
    pub omega_max: f64,
    /// 100 (omega_theory - omega_fit) / omega_fit.
    pub percent_vs_fit: f64,
    /// The same against omega_mean, omega_max and omega_fit_free.
    pub percent_vs_mean: f64,
    /// Against omega_max.
    pub percent_vs_max: f64,
    /// Against the free fit.
    pub percent_vs_fit_free: f64,
    /// 100 (f - omega_fit) / omega_fit with f of `freq-1` taken as if it were an angular
    /// frequency (the f-versus-omega confusion, shown to rule it out).
    pub percent_f_unconverted: f64,
}

/// `freq-1` as an angular frequency, $2\pi f$, for the three-grain chain of small radius `r`
/// (masses $m = r^3$, $\mu$ of `massren`, stiffness of `radiusren`) and exponent `n`.
///
/// # Errors
/// [`ClaimError`] outside the formulas' domains.
pub fn freq1_angular(r: f64, n: f64) -> Result<f64, ClaimError> {
    let m = r.powi(3);
    let mu = effective::three_grain_mass(m)?;
    let stiffness = effective::three_grain_stiffness(r)?;
    Ok(2.0 * PI * bca::frequency_three_grain_printed(m, mu, stiffness, n)?)
}

fn frequency_point(r: f64, rtol: f64) -> Result<FrequencyPoint, ClaimError> {
    let scene = scene_with_radius("figure2-r0.05", r, rtol, false)?;
    let mut observer = FrequencyObserver::new();
    let outcome = scene.run_observed(&mut observer)?;
    if !outcome.completed() {
        return Err(ClaimError::Measurement(format!(
            "{}: {}",
            scene.name,
            outcome.run.stop.name()
        )));
    }
    let f = observer.result()?;
    let omega_theory = freq1_angular(r, scene.chain.exponent())?;
    let pct = |omega: f64| 100.0 * (omega_theory - omega) / omega;
    Ok(FrequencyPoint {
        r,
        omega_theory,
        omega_fit: f.omega_fit,
        omega_fit_free: f.omega_fit_free,
        omega_mean: f.omega_mean,
        omega_max: f.omega_max,
        percent_vs_fit: pct(f.omega_fit),
        percent_vs_mean: pct(f.omega_mean),
        percent_vs_max: pct(f.omega_max),
        percent_vs_fit_free: pct(f.omega_fit_free),
        percent_f_unconverted: 100.0 * (omega_theory / (2.0 * PI) - f.omega_fit) / f.omega_fit,
    })
}

/// `frequency-vs-exact` (labels `freq-1`, `eq-3`; Fig. 3, figure2): the three-grain chain at
/// r = 0.05 .. 0.5; $2\pi f$ of `freq-1` against omega_fit (the paper's fit, constant 0.5).
/// The graded error is the larger of $||d(0.05)| - 14|$ and $||d(0.5)| - 20|$, d the percent
/// difference; omega_mean, omega_max and the free fit beside it. `--quick` drops the interior
/// radii (no verdict depends on them).
fn frequency_vs_exact(mode: &Mode) -> Result<Outcome, ClaimError> {
    let radii = if mode.quick() {
        FREQUENCY_RADII_QUICK
    } else {
        FREQUENCY_RADII
    };
    let rule = Rule::PaperNumber {
        margin: PERCENT_MARGIN,
    };
    numeric_outcome(rule, PERCENT_MARGIN, FREQUENCY_RTOL, |rtol| {
        let points = radii
            .par_iter()
            .map(|&r| frequency_point(r, rtol))
            .collect::<Result<Vec<_>, _>>()?;
        let (first, last) = match (points.first(), points.last()) {
            (Some(a), Some(b)) => (*a, *b),
            _ => return Err(ClaimError::Measurement("no radii".into())),
        };
        let (small, large) = (first.percent_vs_fit.abs(), last.percent_vs_fit.abs());
        let beside = points
            .iter()
            .find(|p| p.r == FIGURE2_LARGEST_SCENE)
            .map(|p| {
                format!(
                    " At r = {} (the largest figure2 scene): {:+.1}%.",
                    p.r, p.percent_vs_fit
                )
            })
            .unwrap_or_default();
        let error = (small - PAPER_PERCENTS.0)
            .abs()
            .max((large - PAPER_PERCENTS.1).abs());
        let measured = if (small - PAPER_PERCENTS.0).abs() >= (large - PAPER_PERCENTS.1).abs() {
            small
        } else {
            large
        };
        let reference = if measured == small {
            PAPER_PERCENTS.0
        } else {
            PAPER_PERCENTS.1
        };
        Ok(Numeric {
            measured,
            reference,
            error,
            text: format!(
                "2 pi f (freq-1) vs omega_fit (constant 0.5): {:+.1}% at r = {} (paper 14%), {:+.1}% at r = {} (paper 20%); vs omega_mean {:+.1}% / {:+.1}%, vs omega_max {:+.1}% / {:+.1}%, vs the free fit {:+.1}% / {:+.1}%.",
                first.percent_vs_fit, first.r, last.percent_vs_fit, last.r,
                first.percent_vs_mean, last.percent_vs_mean,
                first.percent_vs_max, last.percent_vs_max,
                first.percent_vs_fit_free, last.percent_vs_fit_free
            ) + &beside + &format!(
                " Taking f for omega would give {:+.0}% / {:+.0}%.",
                first.percent_f_unconverted, last.percent_f_unconverted
            ),
            data: serde_json::to_value(&points).unwrap_or_default(),
        })
    })
}
