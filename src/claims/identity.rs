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
/// specialized and the effective chain's interior masses (the verdict). Exact-dynamics
/// evidence beside it: the mean interior residence time of the exact decorated chain (scene
/// figure6-r0.3) against that of the exact effective chain with interior masses $1 + m$
/// (`interiorrenmass`), $1 + m/2$ (`massren`) and 1 (edges `mb`, `mc`, stiffness `lg-6` in
/// all three): which interior mass reproduces the decorated chain.
fn interiorrenmass(_: &Mode) -> Result<Outcome, ClaimError> {
    let mut o = plain(&[identities::interiorrenmass_printed_vs_specialized])?;
    let evidence = interior_mass_evidence()?;
    o.details.text.push_str(&format!(
        " Exact interior T_k (N = 50, r = 0.3), exact effective chain vs decorated: interior mass 1 + m {:.2}% off; 1 + m/2 {:.2}%; 1 {:.2}%.",
        100.0 * evidence[0].1,
        100.0 * evidence[1].1,
        100.0 * evidence[2].1
    ));
    o.details.data = serde_json::json!({
        "identity": o.details.data,
        "exact_effective_vs_decorated_interior_residence": evidence
            .iter()
            .map(|(mu, d)| serde_json::json!({ "interior_mass": mu, "relative_distance": d }))
            .collect::<Vec<_>>(),
    });
    o.details.rtol = Some(crate::scene::DEFAULT_RTOL);
    Ok(o)
}

/// The relative distance of the exact effective chain's mean interior residence time to the
/// exact decorated chain's, for interior masses $1 + m$, $1 + m/2$, 1.
fn interior_mass_evidence() -> Result<Vec<(f64, f64)>, ClaimError> {
    use crate::chain::{Chain, Kind as GrainKind};
    use crate::effective::{EffectiveChain, EffectiveStart};
    use crate::integrate::{integrate, Settings, Until};
    use crate::observe::{ObserveSpec, Recorder, Selection};
    let rtol = crate::scene::DEFAULT_RTOL;
    let scene = super::measure::scene_at("figure6-r0.3", rtol, None)?;
    let exact = super::errata::exact_interior_residence(&scene)?;
    let (large, n) = (scene.chain.large_indices().len(), scene.chain.exponent());
    let r = scene.radii()[1];
    let chain = EffectiveChain::of(&Chain::decorated(large, r, n)?, EffectiveStart::Paper)?;
    let m = r * r * r;
    [1.0 + m, 1.0 + m / 2.0, 1.0]
        .iter()
        .map(|&mu| {
            let mut masses = chain.masses().to_vec();
            let last = masses.len() - 1;
            masses[1..last].iter_mut().for_each(|x| *x = mu);
            let system = crate::integrate::System::new(masses, chain.stiffnesses().to_vec(), n)?;
            let kinds = vec![GrainKind::Large; system.len()];
            let spec = ObserveSpec {
                grains: Selection::All,
                peaks: false,
                arrivals: true,
                stop_when_arrived: true,
            };
            let mut recorder = Recorder::new(&kinds, spec)?;
            let run = integrate(
                &system,
                &crate::integrate::State::impact(system.len(), chain.initial_velocity()),
                &Settings::dop853(rtol, Until::LastContactOpened),
                &mut recorder,
            )?;
            let range = super::errata::TK_RANGE;
            let times: Vec<f64> = recorder
                .granules(&run.state)
                .iter()
                .filter(|g| {
                    g.large_index
                        .is_some_and(|k| (range.0..=range.1).contains(&k))
                })
                .filter_map(|g| g.residence_time)
                .collect();
            if times.len() != range.1 - range.0 + 1 {
                return Err(ClaimError::Measurement(format!(
                    "effective chain with interior mass {mu}: {} residence times",
                    times.len()
                )));
            }
            let t = times.iter().sum::<f64>() / times.len() as f64;
            Ok((mu, (t - exact).abs() / exact))
        })
        .collect()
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
