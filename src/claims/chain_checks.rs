//! The checks of the six long-chain claims of Sec. V: verdicts on the measurements of
//! [`super::chain`] (part B of issue 5).
//!
//! # The interface the measurements provide
//! Each function returns `Result<_, E>` with `ClaimError: From<E>` (or `E = ClaimError`), and
//! each struct derives `serde::Serialize` (it becomes the claim's `details.data`, so the error
//! decomposition and the momentum-matched start are reported by including them in it). Every
//! struct carries the integrator `rtol` and the verdict-deciding number re-measured at
//! rtol / 10 (`*_rerun`, for the stability figure). Fields read here:
//! - `validity_limit(quick: bool) -> ValiditySweep { rtol: f64, r1: Option<f64>,
//!   r1_rerun: Option<f64>, sharp_rise_ratio: f64, .. }` (r1 the first 1% crossing refined by
//!   Brent to 0.002; the ratio of the mean slopes over [r1, r1 + 0.15] and [0.1, r1]);
//! - `arrival_linear() -> Vec<ArrivalFit { r: f64, slope: f64, slope_rerun: f64,
//!   max_residual: f64, tk_printed: f64, tk_specialized: f64, rtol: f64, .. }>`;
//! - `tapered_amplitude() -> Vec<TaperedAmplitude { taper: f64, slope_exact: f64,
//!   slope_exact_rerun: f64, slope_bca: f64, log_slope_exact: f64, log_slope_bca: f64,
//!   rtol: f64, .. }>` (dv/dk and d ln v/dk by least squares over 10 <= k <= N-1);
//! - `tapered_residence() -> TaperedResidence { rtol: f64, departure_k: Option<usize>,
//!   size_ratio_at_departure: Option<f64>, size_ratio_at_departure_rerun: Option<f64>, .. }`;
//! - `small_energy() -> SmallEnergy { rtol: f64, max_kinetic_fraction: f64,
//!   max_kinetic_fraction_rerun: f64, max_with_potential_fraction: f64, .. }`;
//! - `effective_chain() -> EffectiveChainComparison { rtol: f64, max_velocity_deviation: f64,
//!   max_velocity_deviation_rerun: f64, max_peak_velocity_difference: f64,
//!   max_peak_time_difference: f64, .. }`.

use super::measure::worst;
use super::{chain, Check, ClaimError, Details, Mode, Outcome};
use crate::prec::{
    self, word_bound, Rule, Verdict, PAPER_SIZE_RATIO, SHARP_RISE_FACTOR, SIZE_RATIO_MARGIN,
};
use serde::Serialize;

/// The checks, in the order of `chain_data::claims`.
pub(super) const CHECKS: [Check; 6] = [
    validity_limit,
    arrival_linear,
    tapered_amplitude,
    tapered_residence,
    small_energy,
    effective_chain,
];

/// The graded outcome of a long-chain measurement: `error` at `rtol` and `rerun` at rtol / 10.
#[allow(clippy::too_many_arguments)]
fn outcome(
    rule: Rule,
    tolerance: f64,
    measured: f64,
    reference: f64,
    error: f64,
    rerun: f64,
    rtol: f64,
    text: String,
    data: &impl Serialize,
) -> Outcome {
    let stability = prec::stability(rtol, error, rerun, &rule.thresholds(tolerance));
    Outcome {
        measured,
        reference,
        error,
        tolerance,
        verdict: rule.graded(error, tolerance),
        details: Details {
            text,
            data: serde_json::to_value(data).unwrap_or_default(),
            rtol: Some(rtol),
            stability: Some(stability),
            unstable: stability.unstable,
        },
    }
}

fn words(word: &'static str) -> Result<(Rule, f64), ClaimError> {
    let bound = word_bound(word)
        .ok_or_else(|| ClaimError::Measurement(format!("word {word} not in the table")))?;
    Ok((Rule::Words(word), bound))
}

/// `validity-limit` (Fig. 9, error): the first 1% crossing r1 of the average amplitude
/// difference, graded against the paper's r = 0.4 with [`SIZE_RATIO_MARGIN`]; without a sharp
/// rise (slope ratio below [`SHARP_RISE_FACTOR`]) or without a crossing it fails.
fn validity_limit(mode: &Mode) -> Result<Outcome, ClaimError> {
    let s = chain::validity_limit(mode.quick())?;
    let rule = Rule::PaperNumber {
        margin: SIZE_RATIO_MARGIN,
    };
    let r1 = s.r1.unwrap_or(f64::NAN);
    let error = (r1 - PAPER_SIZE_RATIO).abs();
    let rerun = (s.r1_rerun.unwrap_or(f64::NAN) - PAPER_SIZE_RATIO).abs();
    let sharp = s.sharp_rise_ratio >= SHARP_RISE_FACTOR;
    let text = format!(
        "First 1% crossing r1 = {r1:.3} (paper: about 0.4); slope ratio above/below r1 {:.1} (sharp rise: >= {SHARP_RISE_FACTOR}).",
        s.sharp_rise_ratio
    );
    let mut o = outcome(
        rule,
        SIZE_RATIO_MARGIN,
        r1,
        PAPER_SIZE_RATIO,
        error,
        rerun,
        s.rtol,
        text,
        &s,
    );
    if !sharp {
        o.verdict = Verdict::Fails;
    }
    Ok(o)
}

/// `arrival-linear` (Fig. 8, figure6): the least-squares slope of the exact arrival times over
/// 20 < k < 50 against `compress-time` specialized (no fitted parameter), the worst relative
/// difference over r; `TK` as printed beside it.
fn arrival_linear(_: &Mode) -> Result<Outcome, ClaimError> {
    let fits = chain::arrival_linear()?;
    let (rule, bound) = words("gratifying")?;
    let rel = |slope: f64, t: f64| (slope - t).abs() / t;
    let error = worst(fits.iter().map(|f| rel(f.slope, f.tk_specialized)));
    let rerun = worst(fits.iter().map(|f| rel(f.slope_rerun, f.tk_specialized)));
    let printed = worst(fits.iter().map(|f| rel(f.slope, f.tk_printed)));
    let rtol = fits.first().map(|f| f.rtol).unwrap_or(f64::NAN);
    let text = format!(
        "Exact arrival slope vs compress-time specialized: worst {:.2}% over r = {:?}; vs TK as printed {:.1}%.",
        100.0 * error,
        fits.iter().map(|f| f.r).collect::<Vec<_>>(),
        100.0 * printed
    );
    Ok(outcome(rule, bound, error, 0.0, error, rerun, rtol, text, &fits))
}

/// `tapered-amplitude` (Fig. 11, figure7): dv/dk of the BCA against the exact one, the worst
/// relative difference over S (the rule claims.toml names); d ln v/dk and the absolute
/// amplitude beside it.
fn tapered_amplitude(_: &Mode) -> Result<Outcome, ClaimError> {
    let rows = chain::tapered_amplitude()?;
    let (rule, bound) = words("good")?;
    let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
    let error = worst(rows.iter().map(|t| rel(t.slope_bca, t.slope_exact)));
    let rerun = worst(rows.iter().map(|t| rel(t.slope_bca, t.slope_exact_rerun)));
    let log = worst(rows.iter().map(|t| rel(t.log_slope_bca, t.log_slope_exact)));
    let rtol = rows.first().map(|t| t.rtol).unwrap_or(f64::NAN);
    let text = format!(
        "dv/dk, BCA vs exact: worst {:.1}% over S = {:?}; d ln v/dk: worst {:.1}%.",
        100.0 * error,
        rows.iter().map(|t| t.taper).collect::<Vec<_>>(),
        100.0 * log
    );
    Ok(outcome(rule, bound, error, 0.0, error, rerun, rtol, text, &rows))
}

/// `tapered-residence` (Fig. 12, figure8): the local size ratio r/R_k where the r = 0.4 run
/// departs, against the paper's 0.4 with [`SIZE_RATIO_MARGIN`]; no departure fails.
fn tapered_residence(_: &Mode) -> Result<Outcome, ClaimError> {
    let t = chain::tapered_residence()?;
    let rule = Rule::PaperNumber {
        margin: SIZE_RATIO_MARGIN,
    };
    let ratio = t.size_ratio_at_departure.unwrap_or(f64::NAN);
    let error = (ratio - PAPER_SIZE_RATIO).abs();
    let rerun = (t.size_ratio_at_departure_rerun.unwrap_or(f64::NAN) - PAPER_SIZE_RATIO).abs();
    let text = format!(
        "r = 0.4 departs at large index {:?}, where r/R_k = {ratio:.3} (paper: roughly 0.4).",
        t.departure_k
    );
    Ok(outcome(
        rule,
        SIZE_RATIO_MARGIN,
        ratio,
        PAPER_SIZE_RATIO,
        error,
        rerun,
        t.rtol,
        text,
        &t,
    ))
}

/// `small-energy` (Fig. 5, figure3): the largest fraction of E0 in the small granules' kinetic
/// energy; with half of each adjacent contact's potential beside it.
fn small_energy(_: &Mode) -> Result<Outcome, ClaimError> {
    let e = chain::small_energy()?;
    let (rule, bound) = words("negligible")?;
    let text = format!(
        "Small granules' kinetic energy: at most {:.2}% of E0; with half of the adjacent contacts' potential {:.2}%.",
        100.0 * e.max_kinetic_fraction,
        100.0 * e.max_with_potential_fraction
    );
    Ok(outcome(
        rule,
        bound,
        e.max_kinetic_fraction,
        0.0,
        e.max_kinetic_fraction,
        e.max_kinetic_fraction_rerun,
        e.rtol,
        text,
        &e,
    ))
}

/// `effective-chain` (Fig. 6, figure4): the `effective-3grain` measure over large granules 8 to
/// 24 at r = 0.3; peak-velocity and peak-time differences beside it.
fn effective_chain(_: &Mode) -> Result<Outcome, ClaimError> {
    let c = chain::effective_chain()?;
    let (rule, bound) = words("excellent")?;
    let text = format!(
        "max |v_exact - v_eff| / v_max over large granules 8-24: {:.2}%; peak velocities differ by up to {:.2e}, peak times by up to {:.2e}.",
        100.0 * c.max_velocity_deviation,
        c.max_peak_velocity_difference,
        c.max_peak_time_difference
    );
    Ok(outcome(
        rule,
        bound,
        c.max_velocity_deviation,
        0.0,
        c.max_velocity_deviation,
        c.max_velocity_deviation_rerun,
        c.rtol,
        text,
        &c,
    ))
}
