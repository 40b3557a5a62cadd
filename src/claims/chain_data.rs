//! The data of the six long-chain claims of Sec. V (the checks live in `chain_checks`, the
//! measurements in `claims::chain`).

use super::figures::{ERROR, FIGURE3, FIGURE4, FIGURE6, FIGURE7, FIGURE8};
use super::{Check, Claim, Kind};
use crate::prec::{Rule, SIZE_RATIO_MARGIN};

/// The ids of the six long-chain claims, in the order of their checks.
pub const IDS: [&str; 6] = [
    "validity-limit",
    "arrival-linear",
    "tapered-amplitude",
    "tapered-residence",
    "small-energy",
    "effective-chain",
];

/// The six claims with `checks` in the order validity-limit, arrival-linear,
/// tapered-amplitude, tapered-residence, small-energy, effective-chain.
pub(super) fn claims(checks: [Check; 6]) -> Vec<Claim> {
    let [validity, arrival, amplitude, residence, energy, effective] = checks;
    vec![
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
            check: validity,
        },
        Claim {
            id: "arrival-linear",
            labels: &["TK", "compress-time", "totaltime"],
            figure: Some(FIGURE6),
            words: "No fitting parameter are involved, and the agreement of the two results is again gratifying.",
            kind: Kind::Numeric,
            rule: Rule::Words("gratifying"),
            scenes: &["figure6-r0.1", "figure6-r0.2", "figure6-r0.3", "figure6-r0.4"],
            check: arrival,
        },
        Claim {
            id: "tapered-amplitude",
            labels: &["binary-1", "ma", "mb", "mc"],
            figure: Some(FIGURE7),
            words: "the absolute value of the pulse amplitude is not captured correctly by the binary approximation, but the rate of change of the amplitude is close to that obtained from the exact results.",
            kind: Kind::Approximation,
            rule: Rule::Words("good"),
            scenes: &["figure7-S0.002", "figure7-S0.004", "figure7-S0.006"],
            check: amplitude,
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
            check: residence,
        },
        Claim {
            id: "small-energy",
            labels: &["eq:motion_rescaled"],
            figure: Some(FIGURE3),
            words: "The energy of the small granules is negligible compared to that of the larger ones.",
            kind: Kind::Numeric,
            rule: Rule::Words("negligible"),
            scenes: &["figure3"],
            check: energy,
        },
        Claim {
            id: "effective-chain",
            labels: &["lg-5", "lg-6", "ma", "mb", "mc", "interiorrenmass"],
            figure: Some(FIGURE4),
            words: "The results from the effective dynamics are in excellent agreement with the exact solution.",
            kind: Kind::Approximation,
            rule: Rule::Words("excellent"),
            scenes: &["figure4"],
            check: effective,
        },
    ]
}
