//! `effective-chain` (Fig. 6, label `figure4`): the large granules of the decorated chain
//! against the effective undecorated chain, k = 8..24.

use super::{
    checked, large_column, require_large, scene_with, tighter_rtol, ChainClaimError, Stability,
    RTOL,
};
use crate::observe::TrajectoryRow;
use crate::scene::{Outcome, Scene, StartName, UntilName};
use serde::{Deserialize, Serialize};

/// The embedded scene (decorated, N = 50, r = 0.3; `effective = true` for the effective chain).
pub const EFFECTIVE_SCENE: &str = "figure4";
/// The first large granule compared (the paper shows k = 8..24).
pub const K_FROM: usize = 8;
/// The last large granule compared.
pub const K_TO: usize = 24;
/// The comparison grid's spacing in time.
pub const GRID_DT: f64 = 0.01;
/// Every how many grid points the curves for the figure keep one (plot spacing 0.1).
pub const PLOT_EVERY: usize = 10;

/// One large granule of the comparison.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GranuleComparison {
    /// Large index.
    pub k: usize,
    /// max over the grid of |v_exact - v_eff| / v_max.
    pub max_difference: f64,
    /// Exact peak velocity.
    pub peak_exact: f64,
    /// Effective-chain peak velocity.
    pub peak_effective: f64,
    /// 100 (peak_effective - peak_exact) / peak_exact.
    pub peak_difference_percent: f64,
    /// Exact peak time.
    pub peak_time_exact: f64,
    /// Effective-chain peak time.
    pub peak_time_effective: f64,
    /// peak_time_effective - peak_time_exact.
    pub peak_time_difference: f64,
}

/// Velocity curves of the compared granules for Fig. 6, every [`PLOT_EVERY`] grid points.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VelocityCurves {
    /// Times.
    pub t: Vec<f64>,
    /// Large indices of the curves.
    pub k: Vec<usize>,
    /// Exact velocities, one vector per k.
    pub exact: Vec<Vec<f64>>,
    /// Effective-chain velocities, one vector per k.
    pub effective: Vec<Vec<f64>>,
}

/// Fig. 6: exact against effective dynamics of the large granules.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EffectiveChainComparison {
    /// Small radius.
    pub r: f64,
    /// Integrator tolerance.
    pub rtol: f64,
    /// First large granule compared.
    pub k_from: usize,
    /// Last large granule compared.
    pub k_to: usize,
    /// Grid spacing.
    pub grid_dt: f64,
    /// t_end of the exact run (the last contact's opening); the effective run goes to it too.
    pub t_end: f64,
    /// v_max: the largest exact velocity of the compared granules on the grid.
    pub v_max: f64,
    /// The claim's measure: max over t and k of |v_exact - v_eff| / v_max.
    pub max_difference: f64,
    /// Where it is reached: large index.
    pub max_difference_k: usize,
    /// Where it is reached: time.
    pub max_difference_t: f64,
    /// The same measure with the momentum-matched start (v = 1/mu_1) of the effective chain.
    pub max_difference_momentum_matched: f64,
    /// Largest |peak_difference_percent| over the compared granules.
    pub max_peak_difference_percent: f64,
    /// Largest |peak_time_difference| over the compared granules.
    pub max_peak_time_difference: f64,
    /// Per granule.
    pub granules: Vec<GranuleComparison>,
    /// Curves for the figure.
    pub curves: VelocityCurves,
    /// `max_difference` at the tighter tolerance.
    pub stability: Vec<Stability>,
}

/// Paper label `figure4` (Fig. 6), claim `effective-chain`: "The results from the effective
/// dynamics are in excellent agreement with the exact solution."
///
/// Scene `figure4` (decorated, N = 50, r = 0.3) and its effective chain (paper start), large
/// granules 8 to 24: max over t in [0, t_end] on a grid of spacing 0.01 of
/// |v_exact - v_eff| / v_max, with v_max the largest exact velocity of those granules on the
/// grid; plus their peak-velocity and peak-time differences, and the same measure with the
/// momentum-matched start beside it.
///
/// # Errors
/// A [`ChainClaimError`] if a scene or run fails.
pub fn effective_chain() -> Result<EffectiveChainComparison, ChainClaimError> {
    let (base, tight) = rayon::join(|| measure(RTOL), || measure(tighter_rtol()));
    let (mut base, tight) = (base?, tight?);
    base.stability = vec![Stability::new(
        "max_difference",
        Some(base.max_difference),
        Some(tight.max_difference),
    )];
    Ok(base)
}

fn measure(rtol: f64) -> Result<EffectiveChainComparison, ChainClaimError> {
    let exact_scene = scene_with(EFFECTIVE_SCENE, rtol, |f| {
        f.observe.sample_dt = Some(GRID_DT)
    })?;
    require_large(&exact_scene, K_TO)?;
    let exact = checked(&exact_scene, exact_scene.run()?)?;
    let t_end = exact.run.state.t;
    let (paper, matched) = rayon::join(
        || effective_run(rtol, t_end, StartName::Paper),
        || effective_run(rtol, t_end, StartName::MomentumMatched),
    );
    let ((eff_scene, eff), (_, matched)) = (paper?, matched?);
    let (exact_rows, eff_rows, matched_rows) = (rows(&exact), rows(&eff), rows(&matched));
    let count = exact_rows.len().min(eff_rows.len()).min(matched_rows.len());
    let exact_index: Vec<usize> = exact_scene.chain.large_indices()[K_FROM - 1..K_TO].to_vec();
    let ks: Vec<usize> = (K_FROM..=K_TO).collect();
    let eff_index: Vec<usize> = ks.iter().map(|k| k - 1).collect();
    let exact_v = velocities(&exact_rows[..count], &exact_index);
    let eff_v = velocities(&eff_rows[..count], &eff_index);
    let t: Vec<f64> = exact_rows[..count].iter().map(|row| row.t).collect();
    let v_max = exact_v.iter().flatten().copied().fold(0.0, f64::max);
    let (worst, per_k_max) = largest_difference(&exact_v, &eff_v, &t, v_max);
    let matched_v = velocities(&matched_rows[..count], &eff_index);
    let (worst_matched, _) = largest_difference(&exact_v, &matched_v, &t, v_max);
    let granules = compare_peaks(&exact_scene, &exact, &eff_scene, &eff, &per_k_max)?;
    let pick = |curves: &[Vec<f64>]| -> Vec<Vec<f64>> {
        curves
            .iter()
            .map(|c| c.iter().step_by(PLOT_EVERY).copied().collect())
            .collect()
    };
    Ok(EffectiveChainComparison {
        r: exact_scene.chain.radii()[1],
        rtol,
        k_from: K_FROM,
        k_to: K_TO,
        grid_dt: GRID_DT,
        t_end,
        v_max,
        max_difference: worst.0,
        max_difference_k: K_FROM + worst.1,
        max_difference_t: worst.2,
        max_difference_momentum_matched: worst_matched.0,
        max_peak_difference_percent: granules
            .iter()
            .map(|g| g.peak_difference_percent.abs())
            .fold(0.0, f64::max),
        max_peak_time_difference: granules
            .iter()
            .map(|g| g.peak_time_difference.abs())
            .fold(0.0, f64::max),
        granules,
        curves: VelocityCurves {
            t: t.iter().step_by(PLOT_EVERY).copied().collect(),
            k: ks,
            exact: pick(&exact_v),
            effective: pick(&eff_v),
        },
        stability: Vec::new(),
    })
}

/// The effective chain of the scene (start `start`), run to `t_end` on the grid.
fn effective_run(
    rtol: f64,
    t_end: f64,
    start: StartName,
) -> Result<(Scene, Outcome), ChainClaimError> {
    let scene = scene_with(EFFECTIVE_SCENE, rtol, |f| {
        f.chain.effective = Some(true);
        f.chain.effective_start = Some(start);
        f.observe.sample_dt = Some(GRID_DT);
        f.observe.until = Some(UntilName::Time);
        f.observe.t_end = Some(t_end);
    })?;
    let outcome = checked(&scene, scene.run()?)?;
    Ok((scene, outcome))
}

/// The trajectory rows of a run on the grid.
fn rows(o: &Outcome) -> Vec<TrajectoryRow> {
    o.trajectory
        .as_ref()
        .map(|t| t.rows().to_vec())
        .unwrap_or_default()
}

/// Velocities of the granules `indices` (chain order, from 0) on `rows`, one vector each.
fn velocities(rows: &[TrajectoryRow], indices: &[usize]) -> Vec<Vec<f64>> {
    indices
        .iter()
        .map(|&i| rows.iter().map(|row| row.v[i]).collect())
        .collect()
}

/// max over granules j and grid times of |a - b| / v_max, as (value, j, t), and per granule.
fn largest_difference(
    a: &[Vec<f64>],
    b: &[Vec<f64>],
    t: &[f64],
    v_max: f64,
) -> ((f64, usize, f64), Vec<f64>) {
    let mut worst = (0.0f64, 0, 0.0f64);
    let per_granule = a
        .iter()
        .zip(b)
        .enumerate()
        .map(|(j, (a, b))| {
            let mut best = 0.0f64;
            for (i, (x, y)) in a.iter().zip(b).enumerate() {
                let d = (x - y).abs() / v_max;
                best = best.max(d);
                if d > worst.0 {
                    worst = (d, j, t[i]);
                }
            }
            best
        })
        .collect();
    (worst, per_granule)
}

/// Peak velocities and times of the compared granules, exact against effective.
fn compare_peaks(
    exact_scene: &Scene,
    exact: &Outcome,
    eff_scene: &Scene,
    eff: &Outcome,
    per_k_max: &[f64],
) -> Result<Vec<GranuleComparison>, ChainClaimError> {
    let column = |s: &Scene, o: &Outcome, q: &'static str, peak: bool| {
        large_column(
            s,
            o,
            q,
            |g| if peak { g.peak_velocity } else { g.peak_time },
            K_FROM..=K_TO,
        )
    };
    let (pe, te) = (
        column(exact_scene, exact, "peak_velocity", true)?,
        column(exact_scene, exact, "peak_time", false)?,
    );
    let (pf, tf) = (
        column(eff_scene, eff, "peak_velocity", true)?,
        column(eff_scene, eff, "peak_time", false)?,
    );
    Ok((0..pe.len())
        .map(|j| GranuleComparison {
            k: K_FROM + j,
            max_difference: per_k_max[j],
            peak_exact: pe[j],
            peak_effective: pf[j],
            peak_difference_percent: 100.0 * (pf[j] - pe[j]) / pe[j],
            peak_time_exact: te[j],
            peak_time_effective: tf[j],
            peak_time_difference: tf[j] - te[j],
        })
        .collect())
}
