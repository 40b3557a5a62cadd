//! `arrival-linear` (Fig. 8, label `figure6`; `TK`, `totaltime`): the time for the pulse to
//! reach large granule k in the simple decorated chain.

use super::numerics::{line_fit, LineFit};
use super::{
    large_column, require_large, run, scene_with, tighter_rtol, ChainClaimError, Stability, RTOL,
};
use crate::bca;
use crate::effective::{self, EffectiveChain, EffectiveStart};
use crate::scene::Scene;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// The small radii of Fig. 8.
pub const RADII: [f64; 4] = [0.1, 0.2, 0.3, 0.4];
/// The fitted range 20 < k < 50 (the paper shows "the restricted range 20 < k < 50"), lower end.
pub const FIT_FROM: usize = 21;
/// Upper end of the fitted range.
pub const FIT_TO: usize = 49;

/// The arrival times of one Fig. 8 run and their slope.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ArrivalFit {
    /// Embedded scene.
    pub scene: String,
    /// Small radius.
    pub r: f64,
    /// Integrator tolerance.
    pub rtol: f64,
    /// Large indices k = 2..N of the curves.
    pub k: Vec<usize>,
    /// Exact arrival time at large granule k.
    pub arrival_exact: Vec<f64>,
    /// The BCA's arrival time (`totaltime`: the sum of `compress-time` T_k' for k' < k) on the
    /// effective chain with the paper's start, at the same k.
    pub arrival_bca: Vec<f64>,
    /// Fitted range, first k.
    pub fit_from: usize,
    /// Fitted range, last k.
    pub fit_to: usize,
    /// Least-squares line of the exact arrival times over the fitted range.
    pub fit: LineFit,
    /// Least-squares line of the BCA arrival times over the same range.
    pub fit_bca: LineFit,
    /// `TK` as printed, with `interiorrenmass` mu = 1 + m and `radiusren` R.
    pub tk_printed: f64,
    /// `compress-time` specialized: M = mu/2, zeta = R/2^(n-1), zdot(0) = v_k of `binary-1`
    /// on an interior granule (mu of `ma`).
    pub tk_specialized: f64,
    /// 100 (slope - tk_printed) / tk_printed.
    pub slope_vs_printed_percent: f64,
    /// 100 (slope - tk_specialized) / tk_specialized.
    pub slope_vs_specialized_percent: f64,
    /// max over the fitted range of |arrival_exact - arrival_bca| (the lines of Fig. 8,
    /// offsets included: no fitted parameter).
    pub max_arrival_difference: f64,
    /// The same relative to arrival_exact, percent.
    pub max_arrival_difference_percent: f64,
    /// `slope` at the tighter tolerance.
    pub stability: Vec<Stability>,
}

/// Paper labels `figure6` (Fig. 8), `TK`, `totaltime`, claim `arrival-linear`: "The time t
/// defined in Eq. (totaltime) therefore varies linearly with k. The slope of the line is
/// determined by T_k ... No fitting parameter are involved, and the agreement of the two
/// results is again gratifying."
///
/// Scenes `figure6-r0.1` .. `figure6-r0.4` (decorated, N = 50): exact arrival times, their
/// least-squares slope over 20 < k < 50 with its largest residual, `TK` printed and
/// `compress-time` specialized, and the BCA arrival lines.
///
/// # Errors
/// A [`ChainClaimError`] if a scene, formula or run fails.
pub fn arrival_linear() -> Result<Vec<ArrivalFit>, ChainClaimError> {
    RADII
        .par_iter()
        .map(|&r| {
            let (fit, tighter) = rayon::join(|| measure(r, RTOL), || measure(r, tighter_rtol()));
            let (mut fit, tighter) = (fit?, tighter?);
            fit.stability = vec![Stability::new(
                "slope",
                Some(fit.fit.slope),
                Some(tighter.fit.slope),
            )];
            Ok(fit)
        })
        .collect()
}

fn scene_name(r: f64) -> String {
    format!("figure6-r{r}")
}

fn measure(r: f64, rtol: f64) -> Result<ArrivalFit, ChainClaimError> {
    let name = scene_name(r);
    let scene = scene_with(&name, rtol, |_| {})?;
    let outcome = run(&scene)?;
    let n = require_large(&scene, FIT_TO + 1)?;
    let arrival_exact = large_column(&scene, &outcome, "arrival_time", |g| g.arrival_time, 2..=n)?;
    let eff = EffectiveChain::of(&scene.chain, EffectiveStart::Paper)?;
    let prediction = bca::predict(&eff)?;
    let arrival_bca = prediction.arrival_times[1..].to_vec();
    let k: Vec<usize> = (2..=n).collect();
    let range = |values: &[f64]| -> Vec<f64> {
        k.iter()
            .zip(values)
            .filter(|(k, _)| (FIT_FROM..=FIT_TO).contains(*k))
            .map(|(_, v)| *v)
            .collect()
    };
    let ks = range(&k.iter().map(|&k| k as f64).collect::<Vec<_>>());
    let (exact_in, bca_in) = (range(&arrival_exact), range(&arrival_bca));
    let fit = line_fit(&ks, &exact_in)?;
    let fit_bca = line_fit(&ks, &bca_in)?;
    let (tk_printed, tk_specialized) = tk_forms(&scene, &eff)?;
    let (max_diff, max_diff_percent) = exact_in
        .iter()
        .zip(&bca_in)
        .map(|(e, b)| ((e - b).abs(), 100.0 * (e - b).abs() / e))
        .fold((0.0f64, 0.0f64), |acc, d| (acc.0.max(d.0), acc.1.max(d.1)));
    Ok(ArrivalFit {
        scene: name,
        r,
        rtol,
        k,
        arrival_exact,
        arrival_bca,
        fit_from: FIT_FROM,
        fit_to: FIT_TO,
        fit,
        fit_bca,
        tk_printed,
        tk_specialized,
        slope_vs_printed_percent: 100.0 * (fit.slope - tk_printed) / tk_printed,
        slope_vs_specialized_percent: 100.0 * (fit.slope - tk_specialized) / tk_specialized,
        max_arrival_difference: max_diff,
        max_arrival_difference_percent: max_diff_percent,
        stability: Vec::new(),
    })
}

/// `TK` as printed and specialized for the scene's simple decorated chain; the specialized form
/// uses the interior granule k = 3 (mass `ma`, velocity `binary-1`).
fn tk_forms(scene: &Scene, eff: &EffectiveChain) -> Result<(f64, f64), ChainClaimError> {
    let n = scene.chain.exponent();
    let r = scene.chain.radii()[1];
    let stiffness = effective::three_grain_stiffness(r)?;
    let mu = effective::interior_mass_simple_printed(r * r * r)?;
    let printed = bca::residence_time_simple_printed(mu, stiffness, n)?;
    let velocity = bca::bca_velocities(eff.masses())?[2];
    let specialized = bca::residence_time_simple(eff.masses()[2], stiffness, n, velocity)?;
    Ok((printed, specialized))
}
