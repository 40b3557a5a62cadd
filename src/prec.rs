//! Tolerance and verdict policy (DESIGN.md section 5): every threshold a claim's verdict
//! depends on lives here, named and documented. The claims name a [`Rule`] by its
//! [`Rule::name`] in `verification/claims.toml`, chosen before the claim was first measured.
//!
//! - identity: `holds` if the worst relative deviation over the test points is within the
//!   identity check's own tolerance (the `*_RTOL` constants of [`crate::identities`], restated
//!   here by [`identity_tolerance`]), else `fails`;
//! - a number stated by the paper: `holds` within the paper's number plus [`Rule::PaperNumber`]'s
//!   stated margin, `approximate` within twice it, `fails` beyond;
//! - words: one table for every claim ([`WORDS`]): "excellent" <= 1%, "good"/"gratifying"
//!   <= 5%, "small"/"negligible" <= 10%; `approximate` within twice the word's bound;
//! - erratum: printed form and specialized general formula differ by more than the identity
//!   tolerance, and against the exact dynamics the specialized form is the closer one;
//! - exact agreement: two exact computations of the same thing (an SI run and a rescaled run, a
//!   first integral along an exact trajectory) agree to [`EXACT_AGREEMENT_RTOL`].
//!
//! Stability: every numeric claim is measured again at rtol / [`STABILITY_RTOL_DIVISOR`]; if
//! its measured value moves by more than [`STABILITY_FRACTION`] of the distance to the nearest
//! verdict threshold, its details say `unstable` ([`stability`]).

use serde::Serialize;

/// A verdict (DESIGN.md section 5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Verdict {
    /// The claim holds under its rule.
    Holds,
    /// Within twice the rule's bound.
    Approximate,
    /// A printed formula disagrees with the general one, and the exact dynamics side with the
    /// general one.
    Erratum,
    /// Beyond the rule's bounds.
    Fails,
}

impl Verdict {
    /// The name used in JSON and claims.toml.
    pub fn name(self) -> &'static str {
        match self {
            Verdict::Holds => "holds",
            Verdict::Approximate => "approximate",
            Verdict::Erratum => "erratum",
            Verdict::Fails => "fails",
        }
    }

    /// The verdict of a [`Verdict::name`], or `None` for any other text.
    pub fn from_name(name: &str) -> Option<Verdict> {
        [
            Verdict::Holds,
            Verdict::Approximate,
            Verdict::Erratum,
            Verdict::Fails,
        ]
        .into_iter()
        .find(|v| v.name() == name)
    }
}

/// The relative tolerance of two exact computations of the same quantity (an SI-units run
/// against the rescaled run mapped back; `max1` along an exact two-body collision). The runs
/// use rtol <= 1e-10; their global errors stay below 1e-9 relative on these short runs, so
/// 1e-8 leaves a margin of 10 while still rejecting any wrong scale (which would be O(1)).
pub const EXACT_AGREEMENT_RTOL: f64 = 1e-8;

/// The relative tolerance of the general effective-chain builder against the paper's forms for
/// one small granule per gap (`lg-2`, `lg-3`, `lg-5`, `lg-6`, `ma`, `mb`, `mc`, `massren`,
/// `interiorrenmass`): both sides rearrange the same powers and sums, so they agree to a few
/// rounding errors. Set to 1e-13, the agreement the builder is required to show; measured worst
/// 4.2e-16 (n from 1.5 to 4, small radii 0.05 to 0.9, three-grain, simple and tapered chains).
pub const REDUCTION_IDENTITY_RTOL: f64 = 1e-13;

/// The tolerance of the builder's mean positions (relative to the total compression) and
/// effective force (relative) against a numerical minimum of a run's potential energy. Newton's
/// method converges to rounding: measured worst 2.3e-15 (runs of 2 and 3 small granules, n from
/// 1.5 to 4, total compressions 0.003 to 0.4). Set to 1e-10, the agreement the builder is
/// required to show.
pub const STATIC_BALANCE_TOL: f64 = 1e-10;

/// The stated margin of a two-digit percentage read off a figure ("14%", "20%"): 3 percentage
/// points (the printed numbers have two significant digits, and the dots of Fig. 3 (figure2)
/// are read by eye).
pub const PERCENT_MARGIN: f64 = 3.0;

/// The stated margin of "about r = 0.4" / "roughly less than 40%": 0.05 in the size ratio
/// (the window [0.35, 0.45] around the paper's 0.4).
pub const SIZE_RATIO_MARGIN: f64 = 0.05;

/// The paper's size ratio of the effective theory's limit: "up to about r = 0.4" (Fig. 9,
/// error), "roughly less than 40% of the size of the larger granules" (Sec. V B). Graded with
/// [`SIZE_RATIO_MARGIN`].
pub const PAPER_SIZE_RATIO: f64 = 0.4;

/// "Rises sharply" (Fig. 9, error): the mean slope of the average amplitude difference over
/// [r1, r1 + [`SHARP_RISE_WINDOW`]] is at least this many times its mean slope over
/// [[`SHARP_RISE_START`], r1].
pub const SHARP_RISE_FACTOR: f64 = 5.0;

/// The width of the window above r1 of the sharp-rise test.
pub const SHARP_RISE_WINDOW: f64 = 0.15;

/// The start of the window below r1 of the sharp-rise test.
pub const SHARP_RISE_START: f64 = 0.1;

/// The average amplitude difference (percent) whose first crossing defines r1 (Fig. 9, error:
/// "remains under 1%").
pub const VALIDITY_PERCENT: f64 = 1.0;

/// The margin (percentage points) of the departure of `tapered-residence`: the first k where the
/// r = 0.4 deviation exceeds the r = 0.3 run's largest deviation by this much.
pub const DEPARTURE_MARGIN_PP: f64 = 1.0;

/// The rtol divisor of the stability re-run.
pub const STABILITY_RTOL_DIVISOR: f64 = 10.0;

/// A numeric claim is `unstable` when its value moves by more than this fraction of the
/// distance to the nearest verdict threshold under the stability re-run.
pub const STABILITY_FRACTION: f64 = 0.01;

/// A qualitative word of the paper and its bound (relative, 0.01 = 1%).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Word {
    /// The word as the paper writes it.
    pub word: &'static str,
    /// The bound on the relative discrepancy for `holds`.
    pub bound: f64,
}

/// The one table of words (DESIGN.md section 5).
pub const WORDS: &[Word] = &[
    Word {
        word: "excellent",
        bound: 0.01,
    },
    Word {
        word: "good",
        bound: 0.05,
    },
    Word {
        word: "gratifying",
        bound: 0.05,
    },
    Word {
        word: "small",
        bound: 0.10,
    },
    Word {
        word: "negligible",
        bound: 0.10,
    },
];

/// The bound of a word of [`WORDS`], `None` for a word not in the table.
pub fn word_bound(word: &str) -> Option<f64> {
    WORDS.iter().find(|w| w.word == word).map(|w| w.bound)
}

/// The identity tolerances of [`crate::identities`], by the name the claims use.
pub fn identity_tolerance(kind: IdentityTolerance) -> f64 {
    match kind {
        IdentityTolerance::Quadrature => crate::identities::QUADRATURE_RTOL,
        IdentityTolerance::Algebraic => crate::identities::ALGEBRAIC_RTOL,
        IdentityTolerance::Conservation => crate::identities::CONSERVATION_RTOL,
        IdentityTolerance::Derivative => crate::identities::DERIVATIVE_RTOL,
    }
}

/// Which identity tolerance (documented on the constants of [`crate::identities`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum IdentityTolerance {
    /// `compress-time` against quadrature.
    Quadrature,
    /// Rearranged powers and products.
    Algebraic,
    /// Sums that cancel.
    Conservation,
    /// Automatic derivatives.
    Derivative,
}

/// A verdict rule, named in claims.toml.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum Rule {
    /// `identity`: holds if every point is within the identity's tolerance.
    Identity,
    /// `exact-agreement`: holds within [`EXACT_AGREEMENT_RTOL`], fails beyond.
    ExactAgreement,
    /// `paper-number`: holds when the measured value is within the stated margin of the
    /// paper's number (the claim's check grades `|measured - number|`, the worst over the
    /// paper's numbers), approximate within twice the margin.
    PaperNumber {
        /// The stated margin.
        margin: f64,
    },
    /// `words-<word>`: holds within the word's bound, approximate within twice it.
    Words(&'static str),
    /// `erratum`: printed differs from specialized beyond the identity tolerance and the exact
    /// dynamics side with the specialized form.
    Erratum,
}

/// Every rule name claims.toml may use.
pub const RULE_NAMES: &[&str] = &[
    "identity",
    "exact-agreement",
    "paper-number",
    "words-excellent",
    "words-good",
    "words-gratifying",
    "words-small",
    "words-negligible",
    "erratum",
];

impl Rule {
    /// The rule's name in claims.toml.
    pub fn name(&self) -> String {
        match self {
            Rule::Identity => "identity".into(),
            Rule::ExactAgreement => "exact-agreement".into(),
            Rule::PaperNumber { .. } => "paper-number".into(),
            Rule::Words(w) => format!("words-{w}"),
            Rule::Erratum => "erratum".into(),
        }
    }

    /// The bound for `holds` (the margin for [`Rule::PaperNumber`]); `None` for rules whose
    /// tolerance is the identity check's own ([`Rule::Identity`], [`Rule::Erratum`]).
    pub fn bound(&self) -> Option<f64> {
        match self {
            Rule::ExactAgreement => Some(EXACT_AGREEMENT_RTOL),
            Rule::PaperNumber { margin } => Some(*margin),
            Rule::Words(w) => word_bound(w),
            Rule::Identity | Rule::Erratum => None,
        }
    }

    /// The verdict of a discrepancy `error` (>= 0, NaN counts as failing) under a bound-type
    /// rule: `holds` within the bound, `approximate` within twice it (not for
    /// [`Rule::ExactAgreement`], which is all or nothing), `fails` beyond. For
    /// [`Rule::PaperNumber`] pass `|measured - number|`.
    pub fn graded(&self, error: f64, tolerance: f64) -> Verdict {
        if !error.is_finite() {
            return Verdict::Fails;
        }
        let twice = !matches!(self, Rule::ExactAgreement | Rule::Identity);
        if error <= tolerance {
            Verdict::Holds
        } else if twice && error <= 2.0 * tolerance {
            Verdict::Approximate
        } else {
            Verdict::Fails
        }
    }

    /// The verdict thresholds of the graded error under this rule (for the stability figure):
    /// the bound, and twice it where the rule has an `approximate` band.
    pub fn thresholds(&self, tolerance: f64) -> Vec<f64> {
        match self {
            Rule::ExactAgreement | Rule::Identity | Rule::Erratum => vec![tolerance],
            Rule::PaperNumber { .. } | Rule::Words(_) => vec![tolerance, 2.0 * tolerance],
        }
    }
}

/// The `erratum` rule: printed and specialized differ by `printed_deviation` (relative) against
/// `tolerance`; `printed_distance` and `specialized_distance` are their distances to the exact
/// dynamics. `holds` when printed and specialized agree, `erratum` when they differ and the
/// specialized form is the closer to the exact dynamics, `fails` when the printed one is.
pub fn erratum_verdict(
    printed_deviation: f64,
    tolerance: f64,
    printed_distance: f64,
    specialized_distance: f64,
) -> Verdict {
    if printed_deviation.is_finite() && printed_deviation <= tolerance {
        Verdict::Holds
    } else if specialized_distance < printed_distance {
        Verdict::Erratum
    } else {
        Verdict::Fails
    }
}

/// The stability figure of a numeric claim.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
pub struct Stability {
    /// The rtol of the measurement.
    pub rtol: f64,
    /// The rtol of the re-run (rtol / [`STABILITY_RTOL_DIVISOR`]).
    pub rerun_rtol: f64,
    /// `|value(rtol/10) - value(rtol)|`.
    pub moved: f64,
    /// Distance of the value to the nearest verdict threshold.
    pub distance_to_threshold: f64,
    /// `moved > STABILITY_FRACTION * distance_to_threshold`.
    pub unstable: bool,
}

/// The stability figure of `value` (at `rtol`) against `rerun` (at rtol / 10) for the verdict
/// `thresholds`.
pub fn stability(rtol: f64, value: f64, rerun: f64, thresholds: &[f64]) -> Stability {
    let distance = thresholds
        .iter()
        .map(|t| (value - t).abs())
        .fold(f64::INFINITY, f64::min);
    let moved = (rerun - value).abs();
    Stability {
        rtol,
        rerun_rtol: rtol / STABILITY_RTOL_DIVISOR,
        moved,
        distance_to_threshold: distance,
        // NaN (a value that cannot be compared) counts as unstable.
        unstable: moved.is_nan() || moved > STABILITY_FRACTION * distance,
    }
}

/// A rule of the verification families beyond the paper (`verification/beyond.toml`): a bound
/// on a percentage, `holds` within it, `approximate` within twice it, `fails` beyond. These
/// chains are extensions, not claims of the paper; their bounds are the paper's own numbers for
/// the chains it covers.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BeyondRule {
    /// The rule's name in beyond.toml.
    pub name: &'static str,
    /// The bound for `holds`, percent.
    pub bound_percent: f64,
}

impl BeyondRule {
    /// The verdict of a measured percentage (NaN fails), graded as a paper number's margin.
    pub fn verdict(&self, percent: f64) -> Verdict {
        Rule::PaperNumber {
            margin: self.bound_percent,
        }
        .graded(percent, self.bound_percent)
    }
}

/// `beyond-validity`: the measure of Fig. 9 (mean over the large granules the pulse has passed
/// of the peak-velocity percent difference) under [`VALIDITY_PERCENT`], the paper's threshold
/// of Fig. 9 (error).
pub const BEYOND_VALIDITY: BeyondRule = BeyondRule {
    name: "beyond-validity",
    bound_percent: VALIDITY_PERCENT,
};

/// `beyond-arrival`: the BCA's arrival time at the last measured large granule within 5% of
/// the exact one: the bound of the word the paper uses for its arrival times ("gratifying",
/// Fig. 8 (figure6)) in [`WORDS`].
pub const BEYOND_ARRIVAL: BeyondRule = BeyondRule {
    name: "beyond-arrival",
    bound_percent: 5.0,
};

/// `beyond-closer`: one reduction is closer to the exact dynamics than the other when their
/// measures differ by more than this many times the numerical uncertainty of the full-matrix
/// run (its move from rtol to rtol / 10); otherwise they tie.
pub const BEYOND_CLOSER_FACTOR: f64 = 2.0;

/// The relative energy error allowed to a run of the full-matrix effective chain (energy
/// $\tfrac12\dot x^{\mathsf T}\mathsf M\dot x + V$, rtol 1e-10, steps capped at 0.01, N = 50, to
/// the pulse's arrival at large granule 45). Measured worst 3.3e-9 over the families (random
/// radii, seed 2; the contact onsets, where the force is only C^1, dominate); 2e-8 leaves a
/// margin of 6 and still catches a wrong mass matrix or force (an error of order the small
/// mass, 1e-4 and more).
pub const FULL_MASS_ENERGY_TOL: f64 = 2e-8;
