//! `tapered-residence` (Fig. 12, label `figure8`; `TK-eq`): the residence time of the pulse on
//! each large granule of a tapered decorated chain, exact against the BCA.

use super::{large_residence, run, scene_with, tighter_rtol, ChainClaimError, Stability, RTOL};
use crate::bca;
use crate::effective::{EffectiveChain, EffectiveStart};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// The small radii of Fig. 12 (r = 0.4 is its inset); S = 0.01, N = 50.
pub const RADII: [f64; 4] = [0.1, 0.2, 0.3, 0.4];
/// The radius whose deviations set the reference level.
pub const REFERENCE_R: f64 = 0.3;
/// The radius tested for a departure.
pub const TESTED_R: f64 = 0.4;
/// The margin above the reference level, percentage points.
pub const MARGIN_PP: f64 = 1.0;

/// The residence times of one Fig. 12 run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ResidenceCurve {
    /// Embedded scene.
    pub scene: String,
    /// Small radius.
    pub r: f64,
    /// Taper S.
    pub taper: f64,
    /// Large indices k = 1..N-1 (T_N is not defined: no granule N + 1).
    pub k: Vec<usize>,
    /// Exact T_k = arrival_{k+1} - arrival_k (arrival_1 = 0).
    pub t_exact: Vec<f64>,
    /// BCA T_k (`compress-time`, `TK-eq`) on the effective chain, paper start.
    pub t_bca: Vec<f64>,
    /// 100 (T_BCA - T_exact) / T_exact per k.
    pub deviation_percent: Vec<f64>,
    /// Local size ratio r / R_k with R_k = 1 - S (k - 1).
    pub size_ratio: Vec<f64>,
    /// Largest |deviation_percent| over k.
    pub max_abs_deviation_percent: f64,
}

/// A departure of the r = 0.4 deviations from the r = 0.3 ones by one reading of the rule.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Departure {
    /// The reading: `pointwise` (|dev_0.4(k)| > |dev_0.3(k)| + 1 at the same k) or `interior`
    /// (the rule with the first and last [`EDGE`] k left out of both the level and the search,
    /// where the edge effects sit).
    pub reading: String,
    /// The first k found.
    pub k: Option<usize>,
    /// The r = 0.4 |deviation| there, percent.
    pub deviation_percent: Option<f64>,
    /// The level it exceeds there (before the margin), percent.
    pub level_percent: Option<f64>,
    /// r / R_k there.
    pub size_ratio: Option<f64>,
}

/// Residence times left out at each end by the `interior` reading (k = 1, 2 and N-2, N-1).
pub const EDGE: usize = 2;

impl Departure {
    fn new(reading: &str, tested: &ResidenceCurve, found: Option<(usize, f64)>) -> Self {
        Departure {
            reading: reading.to_string(),
            k: found.map(|(i, _)| tested.k[i]),
            deviation_percent: found.map(|(i, _)| tested.deviation_percent[i].abs()),
            level_percent: found.map(|(_, level)| level),
            size_ratio: found.map(|(i, _)| tested.size_ratio[i]),
        }
    }
}

/// The departure by the `pointwise` and `interior` readings.
fn alternatives(reference: &ResidenceCurve, tested: &ResidenceCurve) -> Vec<Departure> {
    let abs = |c: &ResidenceCurve, i: usize| c.deviation_percent[i].abs();
    let count = tested.deviation_percent.len();
    let pointwise = (0..count)
        .map(|i| (i, abs(reference, i)))
        .find(|&(i, level)| abs(tested, i) > level + MARGIN_PP);
    let interior: Vec<usize> = (EDGE..count.saturating_sub(EDGE)).collect();
    let level = interior
        .iter()
        .map(|&i| abs(reference, i))
        .fold(0.0, f64::max);
    let inside = interior
        .iter()
        .find(|&&i| abs(tested, i) > level + MARGIN_PP)
        .map(|&i| (i, level));
    vec![
        Departure::new("pointwise", tested, pointwise),
        Departure::new("interior", tested, inside),
    ]
}

/// Fig. 12: the curves and where r = 0.4 departs from the r = 0.3 level.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TaperedResidence {
    /// Taper S.
    pub taper: f64,
    /// Integrator tolerance.
    pub rtol: f64,
    /// One curve per radius of [`RADII`], in that order.
    pub curves: Vec<ResidenceCurve>,
    /// The reference radius (0.3).
    pub reference_r: f64,
    /// The tested radius (0.4).
    pub tested_r: f64,
    /// The margin, percentage points.
    pub margin_pp: f64,
    /// The reference level: the r = 0.3 run's largest |deviation| over all k = 1..N-1.
    pub reference_max_deviation_percent: f64,
    /// The first k where the r = 0.4 run's |deviation| exceeds the reference level by the
    /// margin.
    pub departure_k: Option<usize>,
    /// The r = 0.4 |deviation| there, percent.
    pub departure_deviation_percent: Option<f64>,
    /// r / R_k there.
    pub departure_size_ratio: Option<f64>,
    /// The departure by other readings of the rule, beside it (no verdict uses them).
    pub alternatives: Vec<Departure>,
    /// `departure_k`, `departure_size_ratio` and the reference level at the tighter tolerance.
    pub stability: Vec<Stability>,
}

/// Paper label `figure8` (Fig. 12), `TK-eq`, claim `tapered-residence`: "Excellent agreement
/// is again obtained between the two results. The small initial disagreement is due to an edge
/// effect ... [for r = 0.4] the exact and approximate results disagree for large k values
/// because the size difference between the larger and the smaller granules decreases to where
/// the description in terms of an effective chain breaks down."
///
/// Scenes `figure8-r0.1` .. `figure8-r0.4` (tapered decorated, N = 50, S = 0.01): per k the
/// exact and BCA residence times, 100 (T_BCA - T_exact) / T_exact and r / R_k. The departure is
/// the first k where |deviation| of r = 0.4 exceeds the largest |deviation| of r = 0.3 over all
/// k by 1 percentage point; two other readings of that rule are reported beside it
/// ([`Departure`]).
///
/// # Errors
/// A [`ChainClaimError`] if a scene, formula or run fails.
pub fn tapered_residence() -> Result<TaperedResidence, ChainClaimError> {
    let (base, tight) = rayon::join(|| measure(RTOL), || measure(tighter_rtol()));
    let (mut base, tight) = (base?, tight?);
    base.stability = vec![
        Stability::new(
            "departure_k",
            base.departure_k.map(|k| k as f64),
            tight.departure_k.map(|k| k as f64),
        ),
        Stability::new(
            "departure_size_ratio",
            base.departure_size_ratio,
            tight.departure_size_ratio,
        ),
        Stability::new(
            "reference_max_deviation_percent",
            Some(base.reference_max_deviation_percent),
            Some(tight.reference_max_deviation_percent),
        ),
    ];
    for (a, b) in base.alternatives.iter().zip(&tight.alternatives) {
        base.stability.push(Stability::new(
            format!("alternatives.{}.k", a.reading),
            a.k.map(|k| k as f64),
            b.k.map(|k| k as f64),
        ));
    }
    Ok(base)
}

fn measure(rtol: f64) -> Result<TaperedResidence, ChainClaimError> {
    let curves = RADII
        .par_iter()
        .map(|&r| curve(r, rtol))
        .collect::<Result<Vec<_>, _>>()?;
    let find = |r: f64| curves.iter().find(|c| c.r == r);
    let (Some(reference), Some(tested)) = (find(REFERENCE_R), find(TESTED_R)) else {
        return Err(ChainClaimError::Numerics {
            what: "tapered residence",
            reason: "the reference and tested radii must be among RADII".into(),
        });
    };
    let level = reference.max_abs_deviation_percent;
    let departure = tested
        .deviation_percent
        .iter()
        .position(|d| d.abs() > level + MARGIN_PP);
    Ok(TaperedResidence {
        taper: tested.taper,
        rtol,
        reference_r: REFERENCE_R,
        tested_r: TESTED_R,
        margin_pp: MARGIN_PP,
        reference_max_deviation_percent: level,
        departure_k: departure.map(|i| tested.k[i]),
        departure_deviation_percent: departure.map(|i| tested.deviation_percent[i].abs()),
        departure_size_ratio: departure.map(|i| tested.size_ratio[i]),
        alternatives: alternatives(reference, tested),
        curves,
        stability: Vec::new(),
    })
}

fn curve(r: f64, rtol: f64) -> Result<ResidenceCurve, ChainClaimError> {
    let name = format!("figure8-r{r}");
    let scene = scene_with(&name, rtol, |_| {})?;
    let outcome = run(&scene)?;
    let t_exact = large_residence(&scene, &outcome)?;
    let eff = EffectiveChain::of(&scene.chain, EffectiveStart::Paper)?;
    let t_bca = bca::predict(&eff)?.residence_times;
    let k: Vec<usize> = (1..=t_exact.len()).collect();
    let deviation_percent: Vec<f64> = t_exact
        .iter()
        .zip(&t_bca)
        .map(|(e, b)| 100.0 * (b - e) / e)
        .collect();
    let size_ratio = eff.radii()[..t_exact.len()]
        .iter()
        .map(|rk| r / rk)
        .collect();
    let max_abs_deviation_percent = deviation_percent
        .iter()
        .map(|d| d.abs())
        .fold(0.0, f64::max);
    let taper = match scene.chain.recipe() {
        crate::chain::Recipe::Tapered { taper, .. } => *taper,
        _ => 0.0,
    };
    Ok(ResidenceCurve {
        scene: name,
        r,
        taper,
        k,
        t_exact,
        t_bca,
        deviation_percent,
        size_ratio,
        max_abs_deviation_percent,
    })
}
