//! `tapered-amplitude` (Fig. 11, label `figure7`): the pulse amplitude along a tapered
//! decorated chain, exact against the BCA.

use super::numerics::{line_fit, LineFit};
use super::{
    large_peaks, mean, require_large, run, scene_with, tighter_rtol, ChainClaimError, Stability,
    RTOL,
};
use crate::bca;
use crate::effective::{EffectiveChain, EffectiveStart};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// The tapers of Fig. 11 (r = 0.3, N = 50).
pub const TAPERS: [f64; 3] = [0.002, 0.004, 0.006];
/// The fitted range 10 <= k <= N - 1, lower end.
pub const FIT_FROM: usize = 10;

/// Peak amplitudes of one Fig. 11 run, exact and BCA, and their rates of change.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TaperedAmplitude {
    /// Embedded scene.
    pub scene: String,
    /// Taper S.
    pub taper: f64,
    /// Small radius.
    pub r: f64,
    /// Integrator tolerance.
    pub rtol: f64,
    /// Large indices k = 1..N.
    pub k: Vec<usize>,
    /// Exact peak velocity of large granule k.
    pub peak_exact: Vec<f64>,
    /// The BCA velocity v_k (`binary-1`, paper start v_1 = 1) on the effective chain.
    pub peak_bca: Vec<f64>,
    /// |peak_exact - peak_bca| per k.
    pub abs_difference: Vec<f64>,
    /// Fitted range, first k.
    pub fit_from: usize,
    /// Fitted range, last k (N - 1).
    pub fit_to: usize,
    /// Least-squares dv/dk of the exact peaks over the fitted range.
    pub slope_exact: LineFit,
    /// Least-squares dv/dk of the BCA velocities.
    pub slope_bca: LineFit,
    /// 100 (slope_bca - slope_exact) / slope_exact.
    pub slope_difference_percent: f64,
    /// Least-squares d ln v / dk of the exact peaks.
    pub log_slope_exact: LineFit,
    /// Least-squares d ln v / dk of the BCA velocities.
    pub log_slope_bca: LineFit,
    /// 100 (log_slope_bca - log_slope_exact) / log_slope_exact.
    pub log_slope_difference_percent: f64,
    /// Mean of abs_difference over the fitted range.
    pub mean_abs_difference: f64,
    /// Largest abs_difference over the fitted range.
    pub max_abs_difference: f64,
    /// Mean over the fitted range of 100 |exact - bca| / exact.
    pub mean_relative_difference_percent: f64,
    /// `slope_exact` and `log_slope_exact` slopes at the tighter tolerance.
    pub stability: Vec<Stability>,
}

/// Paper label `figure7` (Fig. 11), claim `tapered-amplitude`: "the absolute value of the pulse
/// amplitude is not captured correctly by the binary approximation, but the rate of change of
/// the amplitude is close to that obtained from the exact results."
///
/// Scenes `figure7-S0.002`, `-S0.004`, `-S0.006` (tapered decorated, N = 50, r = 0.3): exact
/// peak velocity per large granule against the BCA's v_k, absolute differences, and both the
/// least-squares dv/dk and d ln v/dk over 10 <= k <= N - 1, exact and BCA.
///
/// # Errors
/// A [`ChainClaimError`] if a scene, formula or run fails.
pub fn tapered_amplitude() -> Result<Vec<TaperedAmplitude>, ChainClaimError> {
    TAPERS
        .par_iter()
        .map(|&s| {
            let (base, tight) = rayon::join(|| measure(s, RTOL), || measure(s, tighter_rtol()));
            let (mut base, tight) = (base?, tight?);
            base.stability = vec![
                Stability::new(
                    "slope_exact",
                    Some(base.slope_exact.slope),
                    Some(tight.slope_exact.slope),
                ),
                Stability::new(
                    "log_slope_exact",
                    Some(base.log_slope_exact.slope),
                    Some(tight.log_slope_exact.slope),
                ),
            ];
            Ok(base)
        })
        .collect()
}

fn measure(taper: f64, rtol: f64) -> Result<TaperedAmplitude, ChainClaimError> {
    let name = format!("figure7-S{taper}");
    let scene = scene_with(&name, rtol, |_| {})?;
    require_large(&scene, FIT_FROM + 2)?;
    let outcome = run(&scene)?;
    let peak_exact = large_peaks(&scene, &outcome)?;
    let peak_bca =
        bca::predict(&EffectiveChain::of(&scene.chain, EffectiveStart::Paper)?)?.velocities;
    let n = peak_exact.len();
    let k: Vec<usize> = (1..=n).collect();
    let abs_difference: Vec<f64> = peak_exact
        .iter()
        .zip(&peak_bca)
        .map(|(e, b)| (e - b).abs())
        .collect();
    let fit_to = n - 1;
    let range = FIT_FROM - 1..fit_to;
    let ks: Vec<f64> = k[range.clone()].iter().map(|&k| k as f64).collect();
    let ln = |v: &[f64]| v.iter().map(|v| v.ln()).collect::<Vec<_>>();
    let (e, b) = (&peak_exact[range.clone()], &peak_bca[range.clone()]);
    let slope_exact = line_fit(&ks, e)?;
    let slope_bca = line_fit(&ks, b)?;
    let log_slope_exact = line_fit(&ks, &ln(e))?;
    let log_slope_bca = line_fit(&ks, &ln(b))?;
    let in_range = &abs_difference[range];
    let relative: Vec<f64> = in_range.iter().zip(e).map(|(d, e)| 100.0 * d / e).collect();
    let percent = |a: f64, b: f64| 100.0 * (b - a) / a;
    Ok(TaperedAmplitude {
        scene: name,
        taper,
        r: scene.chain.radii()[1],
        rtol,
        k,
        slope_difference_percent: percent(slope_exact.slope, slope_bca.slope),
        log_slope_difference_percent: percent(log_slope_exact.slope, log_slope_bca.slope),
        mean_abs_difference: mean(in_range),
        max_abs_difference: in_range.iter().copied().fold(0.0, f64::max),
        mean_relative_difference_percent: mean(&relative),
        peak_exact,
        peak_bca,
        abs_difference,
        fit_from: FIT_FROM,
        fit_to,
        slope_exact,
        slope_bca,
        log_slope_exact,
        log_slope_bca,
        stability: Vec::new(),
    })
}
