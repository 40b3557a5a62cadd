//! The printed special cases of Sec. V A that disagree with the general formulas (`TK`, the
//! interior equation of motion), judged by the `erratum` rule against the exact dynamics, and
//! `verification/errata.md`, generated from the outcomes.

use super::figures::FIGURE6;
use super::measure::{run, scene_at, worst};
use super::{ClaimError, ClaimReport, Details, Kind, Mode, Outcome};
use crate::identities::{self, Discrepancy, Variant};
use crate::integrate::Method;
use crate::prec::{self, erratum_verdict, Rule};
use crate::scene::{Scene, DEFAULT_RTOL};
use serde_json::json;

/// The small radii at which `TK` is compared with the exact residence times (those of Fig. 8,
/// figure6), with their scenes.
pub const TK_SCENES: &[(f64, &str)] = &[
    (0.1, "figure6-r0.1"),
    (0.2, "figure6-r0.2"),
    (0.3, "figure6-r0.3"),
    (0.4, "figure6-r0.4"),
];

/// Large indices whose exact residence times are averaged: $20 < k < 50$ (the range of Fig. 8),
/// where $T_k$ no longer depends on k.
pub const TK_RANGE: (usize, usize) = (21, 49);

/// The errata claims.
pub const CLAIMS: &[super::Claim] = &[
    super::Claim {
        id: "tk-printed",
        labels: &["TK", "compress-time", "interiorrenmass", "binary-1"],
        figure: Some(FIGURE6),
        words: "For a simple decorated chain, T_k is independent of k ... and is given by T_k = sqrt(pi) (n 2^{n-3} mu / R^{n-1})^{1/n} Gamma(1+1/n)/Gamma(1/n+1/2)",
        kind: Kind::Identity,
        rule: Rule::Erratum,
        scenes: &["figure6-r0.1", "figure6-r0.2", "figure6-r0.3", "figure6-r0.4"],
        check: tk_printed,
    },
    super::Claim {
        id: "interior-eom-printed",
        labels: &["interior-eom", "eq-5", "interiorrenmass"],
        figure: None,
        words: "The interior masses satisfy the dynamical equation (with theta-functions omitted) x_k'' = R/(2^{n-1} mu) [(x_{k-1}-x_k)^{n-1} - (x_k-x_{k-1})^{n-1}]",
        kind: Kind::Identity,
        rule: Rule::Erratum,
        scenes: &["figure4"],
        check: interior_eom_printed,
    },
];

/// The printed and the corrected formula of each erratum, for errata.md.
pub const FORMULAS: &[(&str, &str, &str)] = &[
    (
        "tk-printed",
        "T_k = sqrt(pi) (n 2^(n-3) mu / R^(n-1))^(1/n) Gamma(1+1/n) / Gamma(1/n+1/2)",
        "T_k = sqrt(pi) (n 2^(n-3) mu / R)^(1/n) v_k^(2/n-1) Gamma(1+1/n) / Gamma(1/n+1/2) (compress-time with M = mu/2, zeta = R/2^(n-1), zdot(0) = v_k of binary-1)",
    ),
    (
        "interior-eom-printed",
        "x_k'' = R/(2^(n-1) mu) [(x_{k-1}-x_k)^(n-1) - (x_k-x_{k-1})^(n-1)]",
        "x_k'' = R/(2^(n-1) mu) [(x_{k-1}-x_k)^(n-1) - (x_k-x_{k+1})^(n-1)] (eq-5 applied to both contacts)",
    ),
];

/// The mean exact residence time over [`TK_RANGE`] of a figure6 scene.
pub(super) fn exact_interior_residence(scene: &Scene) -> Result<f64, ClaimError> {
    let outcome = run(scene)?;
    let times: Vec<f64> = outcome
        .granules
        .iter()
        .filter(|g| {
            g.large_index
                .is_some_and(|k| (TK_RANGE.0..=TK_RANGE.1).contains(&k))
        })
        .filter_map(|g| g.residence_time)
        .collect();
    if times.len() != TK_RANGE.1 - TK_RANGE.0 + 1 {
        return Err(ClaimError::Measurement(format!(
            "{}: {} residence times in large indices {}..={}",
            scene.name,
            times.len(),
            TK_RANGE.0,
            TK_RANGE.1
        )));
    }
    Ok(times.iter().sum::<f64>() / times.len() as f64)
}

fn controlled(stated: &Discrepancy, control: &Discrepancy) -> Result<(), ClaimError> {
    if control.passes() {
        return Err(ClaimError::Measurement(format!(
            "{}: the negative control passes",
            stated.check
        )));
    }
    Ok(())
}

/// `tk-printed` (labels `TK`, `compress-time`; Fig. 8, figure6): `TK` as printed against
/// `compress-time` specialized (the identity check of [`identities::tk_printed_vs_specialized`]),
/// and both against the exact interior residence time of the decorated chain (N = 50, mean over
/// large indices [`TK_RANGE`]) at r = 0.1 .. 0.4: the largest relative distance of each form
/// to the exact one decides which is the closer.
fn tk_printed(_: &Mode) -> Result<Outcome, ClaimError> {
    let check = identities::tk_printed_vs_specialized(Variant::AsStated)?;
    let control = identities::tk_printed_vs_specialized(Variant::NegativeControl)?;
    controlled(&check.explained, &control.explained)?;
    let mut rows = Vec::new();
    for (row, (r, name)) in check.rows.iter().zip(TK_SCENES) {
        if (row.r - r).abs() > 0.0 {
            return Err(ClaimError::Measurement(format!(
                "TK rows at r = {}, scenes at r = {r}",
                row.r
            )));
        }
        let exact = exact_interior_residence(&scene_at(name, DEFAULT_RTOL, None)?)?;
        let fine = exact_interior_residence(&scene_at(name, DEFAULT_RTOL / 10.0, None)?)?;
        rows.push(json!({
            "r": r,
            "exact": exact,
            "exact_at_rtol_over_10": fine,
            "printed": row.printed,
            "specialized": row.specialized,
            "printed_distance": (row.printed - exact).abs() / exact,
            "specialized_distance": (row.specialized - exact).abs() / exact,
            "printed_distance_rerun": (row.printed - fine).abs() / fine,
            "specialized_distance_rerun": (row.specialized - fine).abs() / fine,
        }));
    }
    let field = |k: &str| worst(rows.iter().map(|v| v[k].as_f64().unwrap_or(f64::NAN)));
    let (printed_distance, specialized_distance) =
        (field("printed_distance"), field("specialized_distance"));
    let rerun_margin = field("printed_distance_rerun") - field("specialized_distance_rerun");
    // The verdict turns on which form is closer: the margin printed - specialized against 0.
    let stability = prec::stability(
        DEFAULT_RTOL,
        printed_distance - specialized_distance,
        rerun_margin,
        &[0.0],
    );
    let deviation = check.as_printed.worst;
    let verdict = erratum_verdict(
        deviation,
        check.as_printed.tolerance,
        printed_distance,
        specialized_distance,
    );
    Ok(Outcome {
        measured: deviation,
        reference: 0.0,
        error: deviation,
        tolerance: check.as_printed.tolerance,
        verdict,
        details: Details {
            text: format!(
                "TK printed vs compress-time specialized: worst relative deviation {:.3} (the R-exponent and v_k factors explain it to {:.1e}). Against the exact interior T_k (N = 50, r = 0.1-0.4): printed off by up to {:.1}%, specialized by up to {:.1}%.",
                deviation,
                check.explained.worst,
                100.0 * printed_distance,
                100.0 * specialized_distance
            ),
            data: json!({ "check": check, "exact": rows }),
            rtol: Some(DEFAULT_RTOL),
            stability: Some(stability),
            unstable: stability.unstable,
        },
    })
}

/// `interior-eom-printed` (labels `interior-eom`, `eq-5`): the printed interior equation
/// against the one that follows from `eq-5` ([`identities::interior_eom`]): net internal force
/// (momentum conservation) and Newton's third law on isolated pairs. The exact dynamics of the
/// effective chain (scene figure4 with `effective`, N = 50, r = 0.3) conserve momentum; the
/// form whose net internal force is closer to the exact run's momentum error is the closer.
fn interior_eom_printed(_: &Mode) -> Result<Outcome, ClaimError> {
    let check = identities::interior_eom(Variant::AsStated)?;
    let control = identities::interior_eom(Variant::NegativeControl)?;
    controlled(&check.derived_momentum, &control.derived_momentum)?;
    let exact_momentum = |rtol: f64| -> Result<(f64, f64), ClaimError> {
        let mut file = crate::scene::SceneFile::embedded("figure4")?;
        file.chain.effective = Some(true);
        file.observe.sample_dt = None;
        let mut scene = file.resolve("figure4-effective")?;
        scene.settings.method = Method::dop853(rtol);
        let run = run(&scene)?.run;
        Ok((run.momentum_error, run.energy_error))
    };
    let rtol = Scene::named("figure4")?
        .settings
        .method
        .rtol()
        .unwrap_or(f64::NAN);
    let (momentum_error, energy_error) = exact_momentum(rtol)?;
    let (momentum_rerun, _) = exact_momentum(rtol / prec::STABILITY_RTOL_DIVISOR)?;
    let printed = check
        .printed_momentum
        .worst
        .max(check.printed_third_law.worst);
    let derived = check
        .derived_momentum
        .worst
        .max(check.derived_third_law.worst);
    let tolerance = check.printed_momentum.tolerance;
    let margin = |exact: f64| (printed - exact).abs() - (derived - exact).abs();
    // The verdict turns on which form is closer: the margin printed - derived against 0.
    let stability = prec::stability(rtol, margin(momentum_error), margin(momentum_rerun), &[0.0]);
    let verdict = erratum_verdict(
        printed,
        tolerance,
        (printed - momentum_error).abs(),
        (derived - momentum_error).abs(),
    );
    Ok(Outcome {
        measured: printed,
        reference: derived,
        error: printed,
        tolerance,
        verdict,
        details: Details {
            text: format!(
                "Net internal force / sum of |forces|: printed {:.3} (third law on isolated pairs {:.3}), derived from eq-5 {:.1e}; the exact effective chain (N = 50, r = 0.3) conserves momentum to {:.1e}.",
                check.printed_momentum.worst,
                check.printed_third_law.worst,
                derived,
                momentum_error
            ),
            data: json!({ "check": check, "exact_momentum_error": momentum_error, "exact_energy_error": energy_error }),
            rtol: Some(rtol),
            stability: Some(stability),
            unstable: stability.unstable,
        },
    })
}

/// `verification/errata.md` generated from the claims' reports: every claim whose verdict is
/// `erratum`, with the printed and the corrected formula and the evidence; then every claim
/// whose verdict is `fails`, with the paper's words and the evidence.
pub fn errata_markdown(reports: &[ClaimReport]) -> String {
    let mut out = String::from(
        "# Errata\n\nGenerated from the outcomes of `decochain verify` (checked by \
         `tests/claims/`; regenerate with `DECOCHAIN_WRITE_ERRATA=1 cargo test --release \
         --test suite claims::`). Each entry: the printed formula, the corrected one, and the measured \
         evidence.\n",
    );
    for r in reports.iter().filter(|r| r.verdict == "erratum") {
        let (printed, corrected) = FORMULAS
            .iter()
            .find(|f| f.0 == r.id)
            .map(|f| (f.1, f.2))
            .unwrap_or(("(not recorded)", "(not recorded)"));
        let evidence = r.details["text"].as_str().unwrap_or("");
        out.push_str(&format!(
            "\n## {} ({})\n\n- Printed: `{printed}`\n- Corrected: `{corrected}`\n- Evidence: {evidence}\n",
            r.id,
            r.labels.join(", ")
        ));
    }
    let failing: Vec<&ClaimReport> = reports.iter().filter(|r| r.verdict == "fails").collect();
    if !failing.is_empty() {
        out.push_str(
            "\n# Statements the measurements contradict\n\nClaims whose verdict is `fails` \
             under the rule named in verification/claims.toml (no printed formula to correct; \
             the paper's statement is not borne out by the exact dynamics).\n",
        );
    }
    for r in failing {
        let figure = r
            .figure
            .map(|f| format!("; {} ({})", f.printed, f.label))
            .unwrap_or_default();
        out.push_str(&format!(
            "\n## {} ({}{figure})\n\n- Paper: \"{}\"\n- Rule: {}, expected verdict {}\n- Evidence: {}\n",
            r.id,
            r.labels.join(", "),
            super::find(r.id).map(|c| c.words).unwrap_or(""),
            r.rule,
            r.expected_verdict,
            r.details["text"].as_str().unwrap_or("")
        ));
    }
    out
}
