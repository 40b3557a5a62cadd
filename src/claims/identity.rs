//! Identity claims: one formula of the paper checks another, on the test points of
//! [`crate::identities`]. Each runs the identity check as stated and its negative control; a
//! control that passes means the check proves nothing, which is a harness error.

use super::{Claim, ClaimError, Details, Kind, Mode, Outcome};
use crate::identities::{self, Discrepancy, IdentityError, Variant};
use crate::prec::{Rule, Verdict};

/// An identity check: the paper's formulas or the negative control.
pub type IdentityFn = fn(Variant) -> Result<Discrepancy, IdentityError>;

/// The identity claims of Sec. III and IV.
pub const CLAIMS: &[Claim] = &[
    Claim {
        id: "linearized-frequency",
        labels: &["b", "eq-3", "a"],
        figure: None,
        words: "from the lowest two orders we obtain ... m omega^2 = R (n-1) [(x_{k-1}-xbar_k)^{n-2} + (xbar_k-x_{k+1})^{n-2}]",
        kind: Kind::Identity,
        rule: Rule::Identity,
        scenes: &[],
        check: linearized_frequency,
    },
    Claim {
        id: "mass-5grain",
        labels: &["ma", "mb", "mc", "lg-5", "lg-6"],
        figure: None,
        words: "For the special case, R_k = R_{k+-2} in the five-granule decorated chain, Eqs. (lg-2) and (lg-5) reduce to Eqs. (eq-1aa) and (effective-potential), respectively.",
        kind: Kind::Identity,
        rule: Rule::Identity,
        scenes: &[],
        check: mass_5grain,
    },
    Claim {
        id: "bca-velocity",
        labels: &["binary-1"],
        figure: None,
        words: "Using energy and momentum conservation ... it can easily be shown that the velocity v_k of the kth granule is given by",
        kind: Kind::Identity,
        rule: Rule::Identity,
        scenes: &[],
        check: bca_velocity,
    },
    Claim {
        id: "reduced-mass",
        labels: &["eq-z1", "reducedmass", "eom-11", "variable"],
        figure: None,
        words: "Equation (eom-11) with (variable) immediately leads to ... the reduced mass of the coupled system.",
        kind: Kind::Identity,
        rule: Rule::Identity,
        scenes: &[],
        check: reduced_mass,
    },
    Claim {
        id: "gamma-closed-form",
        labels: &["TK-eq", "compress-time"],
        figure: None,
        words: "The integral can be performed exactly to yield",
        kind: Kind::Identity,
        rule: Rule::Identity,
        scenes: &[],
        check: gamma_closed_form,
    },
    Claim {
        id: "max-force",
        labels: &["max-force", "max-force-general"],
        figure: None,
        words: "The explicit formulas for the three-grain configuration ... correspond to using Eq. (reducedmass) with mu_k = mu_{k+1} = mu and hence M_k = mu/2, zeta_k(n) = R/2^{n-1}, and zdot_k^2(0) = 1.",
        kind: Kind::Identity,
        rule: Rule::Identity,
        scenes: &[],
        check: max_force,
    },
    Claim {
        id: "frequency-formula",
        labels: &["freq-1", "eq-3", "max-force"],
        figure: None,
        words: "Substituting this in Eq. (eq-3), we obtain",
        kind: Kind::Identity,
        rule: Rule::Identity,
        scenes: &[],
        check: frequency_formula,
    },
    Claim {
        id: "interiorrenmass",
        labels: &["interiorrenmass", "ma"],
        figure: None,
        words: "with the effective mass (ma), which for the simple decorated chain reduces to mu_k = mu = 1 + m.",
        kind: Kind::Identity,
        rule: Rule::Identity,
        scenes: &[],
        check: interiorrenmass,
    },
];

/// A check as stated and its negative control.
///
/// # Errors
/// [`ClaimError::Identity`] if a formula rejects a point; [`ClaimError::Measurement`] if the
/// negative control passes.
pub fn with_control(check: IdentityFn) -> Result<Discrepancy, ClaimError> {
    let stated = check(Variant::AsStated)?;
    let control = check(Variant::NegativeControl)?;
    if control.passes() {
        return Err(ClaimError::Measurement(format!(
            "{}: the negative control passes, so the check proves nothing",
            stated.check
        )));
    }
    Ok(stated)
}

/// The outcome of identity checks: `holds` if every check passes at every point. The measured
/// value is the worst deviation of the check closest to (or furthest beyond) its tolerance.
///
/// # Errors
/// [`ClaimError::Measurement`] for an empty list.
pub fn outcome(checks: &[Discrepancy], extra_text: &str) -> Result<Outcome, ClaimError> {
    let decisive = checks
        .iter()
        .max_by(|a, b| (a.worst / a.tolerance).total_cmp(&(b.worst / b.tolerance)))
        .ok_or_else(|| ClaimError::Measurement("no identity checks".into()))?;
    let holds = checks.iter().all(Discrepancy::passes);
    let points: usize = checks
        .iter()
        .map(|d| d.fixed_points + d.random_points)
        .sum();
    let text = format!(
        "{} checks over {points} points; worst relative deviation {:.2e} ({}) against tolerance {:.0e}.{extra_text}",
        checks.len(),
        decisive.worst,
        decisive.check,
        decisive.tolerance
    );
    Ok(Outcome {
        measured: decisive.worst,
        reference: 0.0,
        error: decisive.worst,
        tolerance: decisive.tolerance,
        verdict: if holds {
            Verdict::Holds
        } else {
            Verdict::Fails
        },
        details: Details {
            text,
            data: serde_json::to_value(checks).unwrap_or_default(),
            rtol: None,
            stability: None,
            unstable: false,
        },
    })
}

fn plain(checks: &[IdentityFn]) -> Result<Outcome, ClaimError> {
    let results = checks
        .iter()
        .map(|&c| with_control(c))
        .collect::<Result<Vec<_>, _>>()?;
    outcome(&results, "")
}

/// `linearized-frequency` (labels `b`, `eq-3`): $m\omega^2$ of `b` is minus the derivative of
/// the net force `a` with respect to $\bar x_k$ (automatic differentiation).
fn linearized_frequency(_: &Mode) -> Result<Outcome, ClaimError> {
    plain(&[identities::b_vs_derivative])
}

/// `mass-5grain` (labels `ma`, `mb`, `mc`, `lg-5`, `lg-6`): the masses partition the chain's
/// mass, and `lg-6`/`lg-5` reduce to the three-grain forms for equal contacts.
fn mass_5grain(_: &Mode) -> Result<Outcome, ClaimError> {
    plain(&[
        identities::mass_partition,
        identities::lg6_reduces_to_equal_contacts,
        identities::lg5_reduces_to_effective_potential,
    ])
}

/// `bca-velocity` (label `binary-1`): every collision of the sequence conserves momentum and
/// energy.
fn bca_velocity(_: &Mode) -> Result<Outcome, ClaimError> {
    plain(&[identities::binary1_elastic])
}

/// `reduced-mass` (labels `eq-z1`, `reducedmass`): the relative acceleration of the pair.
fn reduced_mass(_: &Mode) -> Result<Outcome, ClaimError> {
    plain(&[identities::reduced_mass_identity])
}

/// `max-force` (labels `max-force`, `max-force-general`): the printed three-grain form against
/// the general formula specialized, and the general formula's two lines.
fn max_force(_: &Mode) -> Result<Outcome, ClaimError> {
    plain(&[
        identities::max_force_printed_vs_specialized,
        identities::max_force_general_forms,
    ])
}

/// `frequency-formula` (labels `freq-1`, `eq-3`): `freq-1` is `eq-3` with `max-force`.
fn frequency_formula(_: &Mode) -> Result<Outcome, ClaimError> {
    plain(&[identities::freq1_vs_eq3])
}

/// `interiorrenmass` (labels `interiorrenmass`, `ma`): printed $1 + m$ against `ma`
/// specialized and the effective chain's interior masses.
fn interiorrenmass(_: &Mode) -> Result<Outcome, ClaimError> {
    plain(&[identities::interiorrenmass_printed_vs_specialized])
}

/// `gamma-closed-form` (labels `TK-eq`, `compress-time`): the closed form against quadrature;
/// it holds only if, besides agreeing to the tolerance, the quadrature's error estimate plus
/// the closed form's rounding bound the difference at every point.
fn gamma_closed_form(_: &Mode) -> Result<Outcome, ClaimError> {
    let stated = identities::compress_time_vs_quadrature(Variant::AsStated)?;
    let control = identities::compress_time_vs_quadrature(Variant::NegativeControl)?;
    if control.agreement.passes() {
        return Err(ClaimError::Measurement(
            "compress-time: the negative control passes".into(),
        ));
    }
    let mut o = outcome(
        std::slice::from_ref(&stated.agreement),
        &format!(
            " Error bound violated at {} points (worst difference/bound {:.2}).",
            stated.bound_violations, stated.worst_error_to_bound
        ),
    )?;
    if stated.bound_violations > 0 {
        o.verdict = Verdict::Fails;
    }
    o.details.data = serde_json::to_value(&stated).unwrap_or_default();
    Ok(o)
}
