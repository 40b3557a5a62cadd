//! The six long-chain claims of Sec. V, each its data and its check: verdicts on the
//! measurements of [`super::chain`].
//!
//! Each measurement carries its integrator `rtol` and, in `stability`, its headline numbers
//! re-measured at rtol / 10 ([`chain::Stability`]); the stability figure of a verdict is
//! computed from the number the verdict uses.

use super::figures::{ERROR, FIGURE3, FIGURE4, FIGURE6, FIGURE7, FIGURE8};
use super::measure::worst;
use super::{chain, Claim, ClaimError, Details, Kind, Mode, Outcome};
use crate::prec::{
    self, word_bound, Rule, Verdict, PAPER_SIZE_RATIO, SHARP_RISE_FACTOR, SIZE_RATIO_MARGIN,
};
use chain::Stability;
use serde::Serialize;

/// The six long-chain claims of Sec. V, each with its check.
pub const CLAIMS: &[Claim] = &[
    Claim {
        id: "validity-limit",
        labels: &["lg-5", "lg-6", "ma", "mb", "mc"],
        figure: Some(ERROR),
        words: "The average percent difference remains under 1% up to about r = 0.4 and beyond that rises sharply.",
        kind: Kind::Approximation,
        rule: Rule::PaperNumber {
            margin: SIZE_RATIO_MARGIN,
        },
        scenes: &["error"],
        check: validity_limit,
    },
    Claim {
        id: "arrival-linear",
        labels: &["TK", "compress-time", "totaltime"],
        figure: Some(FIGURE6),
        words: "No fitting parameter are involved, and the agreement of the two results is again gratifying.",
        kind: Kind::Numeric,
        rule: Rule::Words("gratifying"),
        scenes: &["figure6-r0.1", "figure6-r0.2", "figure6-r0.3", "figure6-r0.4"],
        check: arrival_linear,
    },
    Claim {
        id: "tapered-amplitude",
        labels: &["binary-1", "ma", "mb", "mc"],
        figure: Some(FIGURE7),
        words: "the absolute value of the pulse amplitude is not captured correctly by the binary approximation, but the rate of change of the amplitude is close to that obtained from the exact results.",
        kind: Kind::Approximation,
        rule: Rule::Words("good"),
        scenes: &["figure7-S0.002", "figure7-S0.004", "figure7-S0.006"],
        check: tapered_amplitude,
    },
    Claim {
        id: "tapered-residence",
        labels: &["TK-eq", "compress-time", "lg-6"],
        figure: Some(FIGURE8),
        words: "Here the exact and approximate results disagree for large k values because the size difference between the larger and the smaller granules decreases to where the description in terms of an effective chain breaks down.",
        kind: Kind::Approximation,
        rule: Rule::PaperNumber {
            margin: SIZE_RATIO_MARGIN,
        },
        scenes: &["figure8-r0.1", "figure8-r0.2", "figure8-r0.3", "figure8-r0.4"],
        check: tapered_residence,
    },
    Claim {
        id: "small-energy",
        labels: &["eq:motion_rescaled"],
        figure: Some(FIGURE3),
        words: "The energy of the small granules is negligible compared to that of the larger ones.",
        kind: Kind::Numeric,
        rule: Rule::Words("negligible"),
        scenes: &["figure3"],
        check: small_energy,
    },
    Claim {
        id: "effective-chain",
        labels: &["lg-5", "lg-6", "ma", "mb", "mc", "interiorrenmass"],
        figure: Some(FIGURE4),
        words: "The results from the effective dynamics are in excellent agreement with the exact solution.",
        kind: Kind::Approximation,
        rule: Rule::Words("excellent"),
        scenes: &["figure4"],
        check: effective_chain,
    },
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
    // A quantity absent at both tolerances (no departure, say: NaN twice) did not move.
    let (moved_from, moved_to) = if error.is_nan() && rerun.is_nan() {
        (0.0, 0.0)
    } else {
        (error, rerun)
    };
    let stability = prec::stability(rtol, moved_from, moved_to, &rule.thresholds(tolerance));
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

/// The headline `quantity` at the tighter tolerance (NaN when it was not recorded).
fn tighter(stability: &[Stability], quantity: &str) -> f64 {
    stability
        .iter()
        .find(|s| s.quantity == quantity)
        .and_then(|s| s.headline_at_tighter_rtol)
        .unwrap_or(f64::NAN)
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
    let rerun = (tighter(&s.stability, "r1") - PAPER_SIZE_RATIO).abs();
    let ratio = s.slope_ratio.unwrap_or(f64::NAN);
    let sharp = ratio >= SHARP_RISE_FACTOR;
    let crossings: Vec<String> = s.crossings.iter().map(|c| format!("{:.4}", c.r)).collect();
    let text = format!(
        "First 1% crossing r1 = {r1:.4} (paper: about 0.4); every crossing on the grid: {}; slope ratio above/below r1 {ratio:.2} (sharp rise: >= {SHARP_RISE_FACTOR}).",
        crossings.join(", ")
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
    let error = worst(fits.iter().map(|f| rel(f.fit.slope, f.tk_specialized)));
    let rerun = worst(
        fits.iter()
            .map(|f| rel(tighter(&f.stability, "slope"), f.tk_specialized)),
    );
    let printed = worst(fits.iter().map(|f| rel(f.fit.slope, f.tk_printed)));
    let rtol = fits.first().map(|f| f.rtol).unwrap_or(f64::NAN);
    let text = format!(
        "Exact arrival slope vs compress-time specialized: worst {:.2}% over r = {:?}; vs TK as printed {:.1}%.",
        100.0 * error,
        fits.iter().map(|f| f.r).collect::<Vec<_>>(),
        100.0 * printed
    );
    Ok(outcome(
        rule, bound, error, 0.0, error, rerun, rtol, text, &fits,
    ))
}

/// `tapered-amplitude` (Fig. 11, figure7): dv/dk of the BCA against the exact one, the worst
/// relative difference over S (the rule claims.toml names); d ln v/dk and the absolute
/// amplitude beside it.
fn tapered_amplitude(_: &Mode) -> Result<Outcome, ClaimError> {
    let rows = chain::tapered_amplitude()?;
    let (rule, bound) = words("good")?;
    let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
    let error = worst(
        rows.iter()
            .map(|t| rel(t.slope_bca.slope, t.slope_exact.slope)),
    );
    let rerun = worst(
        rows.iter()
            .map(|t| rel(t.slope_bca.slope, tighter(&t.stability, "slope_exact"))),
    );
    let log = worst(
        rows.iter()
            .map(|t| rel(t.log_slope_bca.slope, t.log_slope_exact.slope)),
    );
    let rtol = rows.first().map(|t| t.rtol).unwrap_or(f64::NAN);
    let text = format!(
        "dv/dk, BCA vs exact: worst {:.1}% over S = {:?}; d ln v/dk: worst {:.1}%.",
        100.0 * error,
        rows.iter().map(|t| t.taper).collect::<Vec<_>>(),
        100.0 * log
    );
    Ok(outcome(
        rule, bound, error, 0.0, error, rerun, rtol, text, &rows,
    ))
}

/// `tapered-residence` (Fig. 12, figure8): the local size ratio r/R_k where the r = 0.4 run
/// departs, against the paper's 0.4 with [`SIZE_RATIO_MARGIN`]; no departure fails.
fn tapered_residence(_: &Mode) -> Result<Outcome, ClaimError> {
    let t = chain::tapered_residence()?;
    let rule = Rule::PaperNumber {
        margin: SIZE_RATIO_MARGIN,
    };
    let ratio = t.departure_size_ratio.unwrap_or(f64::NAN);
    let error = (ratio - PAPER_SIZE_RATIO).abs();
    let rerun = (tighter(&t.stability, "departure_size_ratio") - PAPER_SIZE_RATIO).abs();
    let found = |k: Option<usize>, ratio: Option<f64>| match (k, ratio) {
        (Some(k), Some(x)) => format!("k = {k}, r/R_k = {x:.3}"),
        _ => "no departure".to_string(),
    };
    let others: Vec<String> = t
        .alternatives
        .iter()
        .map(|d| format!("{}: {}", d.reading, found(d.k, d.size_ratio)))
        .collect();
    let tested_max = t
        .curves
        .iter()
        .find(|c| c.r == t.tested_r)
        .map_or(f64::NAN, |c| c.max_abs_deviation_percent);
    let level = format!(
        "the r = {} run's largest deviation of T_k, {:.2}%, + {} pp",
        t.reference_r, t.reference_max_deviation_percent, t.margin_pp
    );
    let departure = match (t.departure_k, t.departure_size_ratio) {
        (Some(k), Some(x)) => format!(
            "The r = {} run departs from the BCA at large granule k = {k}, where r/R_k = {x:.3} \
             (paper: roughly 0.4), by more than {level}.",
            t.tested_r
        ),
        _ => format!(
            "The r = {} run does not depart from the BCA anywhere along the chain: its largest \
             deviation of T_k, {tested_max:.2}%, stays within {level}; with no departure there \
             is no size ratio to set against the paper's roughly 0.4, and the rule fails the \
             claim.",
            t.tested_r
        ),
    };
    let text = format!("{departure} Other readings: {}.", others.join("; "));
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
        100.0 * e.max_with_contacts_fraction
    );
    Ok(outcome(
        rule,
        bound,
        e.max_kinetic_fraction,
        0.0,
        e.max_kinetic_fraction,
        tighter(&e.stability, "max_kinetic_fraction"),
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
        "max |v_exact - v_eff| / v_max over large granules {}-{}: {:.2}% (k = {}, t = {:.2}; momentum-matched start {:.2}%); peak velocities differ by up to {:.2}%, peak times by up to {:.3}.",
        c.k_from,
        c.k_to,
        100.0 * c.max_difference,
        c.max_difference_k,
        c.max_difference_t,
        100.0 * c.max_difference_momentum_matched,
        c.max_peak_difference_percent,
        c.max_peak_time_difference
    );
    Ok(outcome(
        rule,
        bound,
        c.max_difference,
        0.0,
        c.max_difference,
        tighter(&c.stability, "max_difference"),
        c.rtol,
        text,
        &c,
    ))
}
