//! Claims where two exact computations of the same thing must agree: the rescaling of Sec. II
//! and the first integral `max1` of Sec. IV.

use super::measure::{numeric_outcome, scene_at, system_trajectory, worst, Numeric};
use super::{identity, Claim, ClaimError, Kind, Mode, Outcome};
use crate::bca;
use crate::chain::Chain;
use crate::effective::{self, EffectiveChain, EffectiveStart};
use crate::identities;
use crate::integrate::{integrate, Method, Settings, State, System, Until};
use crate::prec::{Rule, Verdict, EXACT_AGREEMENT_RTOL};
use crate::units::HERTZ_EXPONENT;
use serde_json::json;

/// The integrator tolerance of the exact-agreement claims.
pub const RTOL: f64 = 1e-12;

/// The small radius of the two-body collision and the effective chain of `energy-z`.
pub const ENERGY_Z_RADIUS: f64 = 0.3;

/// Large granules of the effective chain whose pair energies `energy-z` reports.
pub const ENERGY_Z_CHAIN: usize = 10;

/// Sampling interval of the trajectories of `energy-z`.
pub const ENERGY_Z_SAMPLE_DT: f64 = 2e-3;

/// `rescaling` (first in the registry) and `energy-z`.
pub const CLAIMS: &[Claim] = &[
    Claim {
        id: "rescaling",
        labels: &["hertz-1", "EOM-1", "eq:motion_rescaled", "r-prime"],
        figure: None,
        words: "Equation (EOM-1) can then be rewritten as ... The velocity of the k-th granule in unscaled variables is simply V_1 times its velocity in the scaled variables.",
        kind: Kind::Numeric,
        rule: Rule::ExactAgreement,
        scenes: &["steel-beads"],
        check: rescaling,
    },
    Claim {
        id: "energy-z",
        labels: &["max1", "max", "eq-z1"],
        figure: None,
        words: "The energy conservation condition ... leads to",
        kind: Kind::Numeric,
        rule: Rule::ExactAgreement,
        scenes: &[],
        check: energy_z,
    },
];

/// `rescaling` (labels `hertz-1`, `EOM-1` -> `eq:motion_rescaled`): the steel-beads chain
/// integrated in SI units (masses $(4/3)\pi\rho R'^3$, stiffnesses $a r'_k$, impact $V_1$)
/// against the rescaled run mapped back: at the rescaled run's `t_end` (mapped to physical
/// time), the largest $|v^{SI}_k/V_1 - v_k|$ and $|y_k/(R'_1\alpha^{1/n}) - x_k|$ relative to
/// the largest $|v_k|$ and $|x_k|$.
fn rescaling(_: &Mode) -> Result<Outcome, ClaimError> {
    numeric_outcome(
        Rule::ExactAgreement,
        EXACT_AGREEMENT_RTOL,
        RTOL,
        measure_rescaling,
    )
}

fn measure_rescaling(rtol: f64) -> Result<Numeric, ClaimError> {
    let scene = scene_at("steel-beads", rtol, None)?;
    let units = scene
        .units
        .ok_or_else(|| ClaimError::Measurement("steel-beads has no [units]".into()))?;
    let scales = units.scales();
    let rescaled = super::measure::run(&scene)?.run;
    let system = units.system(&scene.chain)?;
    let mut settings = Settings::dop853(rtol, Until::Time(scales.physical_time(rescaled.state.t)));
    let atol = rtol * scales.physical_position(1.0).min(units.impact_velocity);
    settings.method = Method::Dop853 { rtol, atol };
    let initial = State::impact(system.len(), units.impact_velocity);
    let si = integrate(&system, &initial, &settings, &mut ())?;
    if si.stop.is_failure() {
        return Err(ClaimError::Measurement(format!(
            "SI run stopped with {}",
            si.stop.name()
        )));
    }
    let scale_v = worst(rescaled.state.v.iter().map(|v| v.abs()));
    let scale_x = worst(rescaled.state.x.iter().map(|x| x.abs()));
    let dv = worst(
        si.state
            .v
            .iter()
            .zip(&rescaled.state.v)
            .map(|(u, v)| (scales.rescaled_velocity(*u) - v).abs() / scale_v),
    );
    let dx = worst(
        si.state
            .x
            .iter()
            .zip(&rescaled.state.x)
            .map(|(y, x)| (scales.rescaled_position(*y) - x).abs() / scale_x),
    );
    let error = dv.max(dx);
    Ok(Numeric {
        measured: error,
        reference: 0.0,
        error,
        data: json!({
            "t_end": rescaled.state.t,
            "t_end_si": si.state.t,
            "velocity_deviation": dv,
            "position_deviation": dx,
            "si_energy_error": si.energy_error,
            "rescaled_energy_error": rescaled.energy_error,
            "si_atol": atol,
        }),
        text: format!(
            "SI run (EOM-1) vs rescaled run mapped back at t_end = {:.4}: velocities {dv:.2e}, positions {dx:.2e} (relative to the largest).",
            rescaled.state.t
        ),
    })
}

/// Along the sampled trajectory of contact `k` (samples with the contact closed): the largest
/// relative deviation of `max1` from $\tfrac12 v_0^2$, and the largest ratio of `max1` to it.
fn pair_energy(
    rows: &[crate::observe::TrajectoryRow],
    k: usize,
    zeta: f64,
    reduced: f64,
    n: f64,
    v0: f64,
) -> Result<(f64, f64), ClaimError> {
    let e0 = 0.5 * v0 * v0;
    let (mut deviation, mut peak): (f64, f64) = (0.0, 0.0);
    for row in rows {
        let z = row.x[k] - row.x[k + 1];
        if z > 0.0 {
            let zdot = row.v[k] - row.v[k + 1];
            let e = bca::compression_energy(zeta, reduced, n, z, zdot)?;
            deviation = deviation.max((e - e0).abs() / e0);
            peak = peak.max(e / e0);
        }
    }
    Ok((deviation, peak))
}

/// `energy-z` (labels `max1`, `max`): `max1` along `max` at the identity test points; along an
/// exact isolated two-body collision of the effective pair of the three-grain chain
/// ($\mu = 1 + m/2$, $\zeta = \mathcal R/2^{n-1}$, r = [`ENERGY_Z_RADIUS`]) it must be constant
/// to integrator accuracy (the verdict); along each pair collision of the effective chain of a
/// simple decorated chain ([`ENERGY_Z_CHAIN`] granules) the deviation of the pair's `max1` from
/// the BCA's $\tfrac12 v_k^2$ is reported beside it (how far the chain is from binary
/// collisions).
fn energy_z(_: &Mode) -> Result<Outcome, ClaimError> {
    let formula = identity::with_control(identities::energy_along_max)?;
    let chain_pairs = effective_chain_pair_energies(RTOL)?;
    let mut o = numeric_outcome(
        Rule::ExactAgreement,
        EXACT_AGREEMENT_RTOL,
        RTOL,
        measure_two_body_energy,
    )?;
    if !formula.passes() {
        o.verdict = Verdict::Fails;
    }
    o.details.text.push_str(&format!(
        " Formula check: worst {:.2e} over {} points. Effective chain (N = {ENERGY_Z_CHAIN}, r = {ENERGY_Z_RADIUS}): a pair's max1 reaches at most {:.3} of the BCA's v_k^2/2 (interior contacts {:.3} to {:.3}); it starts from 0, the BCA's collisions are instantaneous.",
        formula.worst,
        formula.fixed_points + formula.random_points,
        worst(chain_pairs.iter().map(|p| p.1)),
        chain_pairs[1..chain_pairs.len() - 1].iter().map(|p| p.1).fold(f64::INFINITY, f64::min),
        worst(chain_pairs[1..chain_pairs.len() - 1].iter().map(|p| p.1)),
    ));
    o.details.data = json!({
        "two_body": o.details.data,
        "formula": formula,
        "effective_chain_pairs": chain_pairs
            .iter()
            .enumerate()
            .map(|(k, p)| json!({ "contact": k + 1, "worst_deviation": p.0, "peak_ratio": p.1 }))
            .collect::<Vec<_>>(),
    });
    Ok(o)
}

fn measure_two_body_energy(rtol: f64) -> Result<Numeric, ClaimError> {
    let n = HERTZ_EXPONENT;
    let m = ENERGY_Z_RADIUS.powi(3);
    let mu = effective::three_grain_mass(m)?;
    let zeta = effective::three_grain_stiffness(ENERGY_Z_RADIUS)? / 2f64.powf(n - 1.0);
    let system = System::new(vec![mu, mu], vec![zeta], n)?;
    let (run, rows) = system_trajectory(
        &system,
        1.0,
        rtol,
        Until::LastContactOpened,
        ENERGY_Z_SAMPLE_DT,
    )?;
    let reduced = bca::reduced_mass(mu, mu)?;
    let (deviation, _) = pair_energy(&rows, 0, zeta, reduced, n, 1.0)?;
    Ok(Numeric {
        measured: deviation,
        reference: 0.0,
        error: deviation,
        data: json!({ "samples": rows.len(), "t_end": run.state.t, "energy_error": run.energy_error }),
        text: format!(
            "max1 along an exact two-body collision (mu = 1 + m/2, r = {ENERGY_Z_RADIUS}): worst relative deviation {deviation:.2e} over {} samples.",
            rows.len()
        ),
    })
}

/// Per contact of the effective chain: (largest deviation of `max1` from the BCA's
/// $\tfrac12 v_k^2$, largest ratio of `max1` to it).
fn effective_chain_pair_energies(rtol: f64) -> Result<Vec<(f64, f64)>, ClaimError> {
    let chain = EffectiveChain::of(
        &Chain::decorated(ENERGY_Z_CHAIN, ENERGY_Z_RADIUS, HERTZ_EXPONENT)?,
        EffectiveStart::Paper,
    )?;
    let system = System::new(
        chain.masses().to_vec(),
        chain.stiffnesses().to_vec(),
        chain.exponent(),
    )?;
    let (_, rows) = system_trajectory(
        &system,
        chain.initial_velocity(),
        rtol,
        Until::LastContactOpened,
        ENERGY_Z_SAMPLE_DT,
    )?;
    let prediction = bca::predict(&chain)?;
    (0..chain.len() - 1)
        .map(|k| {
            pair_energy(
                &rows,
                k,
                chain.stiffnesses()[k],
                prediction.reduced_masses[k],
                chain.exponent(),
                prediction.velocities[k],
            )
        })
        .collect()
}
