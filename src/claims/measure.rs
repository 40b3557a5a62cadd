//! What the numeric claims share: running a scene at a given rtol, and the outcome with its
//! stability figure.

use super::{ClaimError, Details, Outcome};
use crate::integrate::{integrate, Method, Settings, State, System, Until};
use crate::observe::{TrajectoryRow, TrajectorySampler};
use crate::prec::{self, Rule, STABILITY_RTOL_DIVISOR};
use crate::scene::{self, Scene};

/// One numeric measurement at one rtol: the value the verdict depends on, its reference, the
/// discrepancy the rule grades, and everything else measured.
#[derive(Debug, Clone, PartialEq)]
pub struct Numeric {
    /// The measured value.
    pub measured: f64,
    /// The reference it is compared with.
    pub reference: f64,
    /// The discrepancy graded by the rule (relative, or `|measured - number|` for
    /// `paper-number`).
    pub error: f64,
    /// Everything measured.
    pub data: serde_json::Value,
    /// A sentence or two for the table.
    pub text: String,
}

/// Measures at `rtol` and at rtol / [`STABILITY_RTOL_DIVISOR`], grades the first under `rule`
/// with bound `tolerance`, and records the stability figure.
///
/// # Errors
/// Whatever `measure` returns.
pub fn numeric_outcome(
    rule: Rule,
    tolerance: f64,
    rtol: f64,
    measure: impl Fn(f64) -> Result<Numeric, ClaimError>,
) -> Result<Outcome, ClaimError> {
    let m = measure(rtol)?;
    let rerun = measure(rtol / STABILITY_RTOL_DIVISOR)?;
    let stability = prec::stability(rtol, m.error, rerun.error, &rule.thresholds(tolerance));
    let mut text = m.text;
    if stability.unstable {
        text.push_str(" unstable: the value moves by more than 1% of its distance to the nearest threshold at rtol/10.");
    }
    Ok(Outcome {
        measured: m.measured,
        reference: m.reference,
        error: m.error,
        tolerance,
        verdict: rule.graded(m.error, tolerance),
        details: Details {
            text,
            data: m.data,
            rtol: Some(rtol),
            stability: Some(stability),
            unstable: stability.unstable,
        },
    })
}

/// An embedded scene with `rtol = atol = rtol` (and a trajectory every `sample_dt`, if given).
///
/// # Errors
/// [`ClaimError::Scene`] for an unknown scene.
pub fn scene_at(name: &str, rtol: f64, sample_dt: Option<f64>) -> Result<Scene, ClaimError> {
    let mut scene = Scene::named(name)?;
    scene.settings.method = Method::dop853(rtol);
    if sample_dt.is_some() {
        scene.observation.sample_dt = sample_dt;
    }
    Ok(scene)
}

/// An embedded scene file with its small radius replaced, resolved, at `rtol`.
///
/// # Errors
/// [`ClaimError::Scene`] if the scene is unknown or the radius out of range.
pub fn scene_with_radius(
    name: &str,
    small_radius: f64,
    rtol: f64,
    effective: bool,
) -> Result<Scene, ClaimError> {
    let mut file = scene::SceneFile::embedded(name)?;
    file.chain.small_radius = Some(small_radius);
    if effective {
        file.chain.effective = Some(true);
    }
    let mut scene = file.resolve(&format!("{name}@r={small_radius}"))?;
    scene.settings.method = Method::dop853(rtol);
    Ok(scene)
}

/// Runs a scene and insists that it completed.
///
/// # Errors
/// [`ClaimError::Measurement`] if the run stopped on a failure.
pub fn run(scene: &Scene) -> Result<scene::Outcome, ClaimError> {
    let outcome = scene.run()?;
    if !outcome.completed() {
        return Err(ClaimError::Measurement(format!(
            "scene {} stopped with {}",
            scene.name,
            outcome.run.stop.name()
        )));
    }
    Ok(outcome)
}

/// The trajectory of a completed scene run.
///
/// # Errors
/// [`ClaimError::Measurement`] if the scene samples no trajectory or the run failed.
pub fn trajectory(scene: &Scene) -> Result<(scene::Outcome, Vec<TrajectoryRow>), ClaimError> {
    let outcome = run(scene)?;
    let rows = outcome
        .trajectory
        .as_ref()
        .map(|t| t.rows().to_vec())
        .ok_or_else(|| ClaimError::Measurement(format!("scene {}: no trajectory", scene.name)))?;
    Ok((outcome, rows))
}

/// Integrates `system` from the paper's impact (velocity `v0` on grain 1) until `until` at
/// `rtol`, sampling every `sample_dt`.
///
/// # Errors
/// [`ClaimError::Measurement`] if the integrator rejects the input or the run fails.
pub fn system_trajectory(
    system: &System,
    v0: f64,
    rtol: f64,
    until: Until,
    sample_dt: f64,
) -> Result<(crate::integrate::Run, Vec<TrajectoryRow>), ClaimError> {
    let mut sampler = TrajectorySampler::new(system.len(), sample_dt)?;
    let run = integrate(
        system,
        &State::impact(system.len(), v0),
        &Settings::dop853(rtol, until),
        &mut sampler,
    )?;
    if run.stop.is_failure() {
        return Err(ClaimError::Measurement(format!(
            "run stopped with {}",
            run.stop.name()
        )));
    }
    Ok((run, sampler.rows().to_vec()))
}

/// The largest of `values` (NaN propagates as infinity; empty gives 0).
pub fn worst(values: impl IntoIterator<Item = f64>) -> f64 {
    values.into_iter().fold(
        0.0,
        |a: f64, b| {
            if b.is_nan() {
                f64::INFINITY
            } else {
                a.max(b)
            }
        },
    )
}
