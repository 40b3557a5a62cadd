//! The long-chain measurements: Sec. V of the paper, Figs. 5, 6, 8, 9, 11
//! and 12 (labels `figure3`, `figure4`, `figure6`, `error`, `figure7`, `figure8`).
//!
//! Each function runs the exact integrator on the paper's chains (the embedded scenes of
//! `verification/scenes/`, edited where a sweep needs other parameters), compares with the
//! effective chain of Sec. III B and the binary collision approximation (BCA) of Sec. IV, and
//! returns every number the claim and the report's figures need, per-k curves included. There
//! are no verdicts here: the claims registry judges these numbers.
//!
//! | function | claim id | paper |
//! |---|---|---|
//! | [`validity_limit`] | `validity-limit` | Fig. 9 (`error`) |
//! | [`arrival_linear`] | `arrival-linear` | Fig. 8 (`figure6`), `TK`, `totaltime` |
//! | [`tapered_amplitude`] | `tapered-amplitude` | Fig. 11 (`figure7`) |
//! | [`tapered_residence`] | `tapered-residence` | Fig. 12 (`figure8`), `TK-eq` |
//! | [`small_energy`] | `small-energy` | Fig. 5 (`figure3`) |
//! | [`effective_chain`] | `effective-chain` | Fig. 6 (`figure4`) |
//! | [`error_decomposition`] | all of the above | the runs of Figs. 8, 11, 12 |
//!
//! Every result records the integrator tolerance [`RTOL`] and, in its `stability` list, its
//! headline numbers recomputed at [`RTOL`] / [`TIGHTER_RTOL_FACTOR`] (DESIGN.md section 5).
//! Independent runs go through rayon; results are collected in a fixed order, so they are
//! bit-identical whatever the number of threads.
//!
//! Large granules are numbered by their large index `k = 1..N`, as in the paper.

pub mod arrival;
pub mod decomposition;
pub mod effective;
pub mod energy;
pub mod numerics;
pub mod residence;
pub mod tapered;
pub mod validity;

pub use arrival::{arrival_linear, ArrivalFit};
pub use decomposition::{
    error_decomposition, Decomposed, ErrorDecomposition, StartSensitivity, MONODISPERSE_SCENE,
};
pub use effective::{effective_chain, EffectiveChainComparison, GranuleComparison, VelocityCurves};
pub use energy::{small_energy, SmallEnergy, SmallEnergyObserver};
pub use numerics::{brent_root, line_fit, median, LineFit, Root};
pub use residence::{tapered_residence, Departure, ResidenceCurve, TaperedResidence};
pub use tapered::{tapered_amplitude, TaperedAmplitude};
pub use validity::{
    below_two, mean_amplitude_difference, validity_limit, BelowTwo, Crossing, MapPoint,
    OtherMeasures, SlopeWindow, ValidityPoint, ValiditySweep,
};

use crate::bca::BcaError;
use crate::chain::ChainError;
use crate::effective::EffectiveError;
use crate::integrate::SystemError;
use crate::scene::{GranuleRecord, Outcome, Scene, SceneError, SceneFile};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// The integrator tolerance of every measurement here (rtol = atol): adequate for amplitudes
/// and times, checked by [`Stability`].
pub const RTOL: f64 = 1e-10;

/// The stability figure of DESIGN.md section 5: headlines are recomputed at
/// `RTOL / TIGHTER_RTOL_FACTOR`.
pub const TIGHTER_RTOL_FACTOR: f64 = 10.0;

/// The harness failed (not a claim failing): a scene, formula or run that did not give what a
/// measurement needs.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ChainClaimError {
    /// A scene did not load or resolve, or its run was rejected.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// A BCA formula rejected its input.
    #[error(transparent)]
    Bca(#[from] BcaError),
    /// The effective chain could not be built.
    #[error(transparent)]
    Effective(#[from] EffectiveError),
    /// A chain could not be built.
    #[error(transparent)]
    Chain(#[from] ChainError),
    /// A system could not be built.
    #[error(transparent)]
    System(#[from] SystemError),
    /// A run stopped on a failure (`step_underflow`, `step_budget`, `event_stall`).
    #[error("scene {scene} ({chain}, rtol {rtol}): the run failed with {stop} at t = {t}")]
    RunFailed {
        scene: String,
        chain: String,
        rtol: f64,
        stop: &'static str,
        t: f64,
    },
    /// A run did not determine an observable the measurement needs.
    #[error("scene {scene}: {quantity} of large granule {k} was not determined")]
    Missing {
        scene: String,
        quantity: &'static str,
        k: usize,
    },
    /// A fit or root search got input it cannot work with.
    #[error("{what}: {reason}")]
    Numerics { what: &'static str, reason: String },
}

/// One headline number at the measurement's tolerance and at a tenth of it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Stability {
    /// What the number is (a field name of the result).
    pub quantity: String,
    /// The tolerance of the measurement.
    pub rtol: f64,
    /// The headline at `rtol` (`None` when it does not exist, e.g. no crossing).
    pub headline: Option<f64>,
    /// The tighter tolerance, `rtol / TIGHTER_RTOL_FACTOR`.
    pub tighter_rtol: f64,
    /// The same headline at `tighter_rtol`.
    pub headline_at_tighter_rtol: Option<f64>,
    /// `|headline_at_tighter_rtol - headline|`, when both exist.
    pub shift: Option<f64>,
}

impl Stability {
    /// The record of `quantity`, measured as `headline` at [`RTOL`] and `tighter` at the tighter
    /// tolerance.
    pub fn new(quantity: impl Into<String>, headline: Option<f64>, tighter: Option<f64>) -> Self {
        Stability {
            quantity: quantity.into(),
            rtol: RTOL,
            headline,
            tighter_rtol: tighter_rtol(),
            headline_at_tighter_rtol: tighter,
            shift: headline.zip(tighter).map(|(a, b)| (b - a).abs()),
        }
    }
}

/// `RTOL / TIGHTER_RTOL_FACTOR`.
pub fn tighter_rtol() -> f64 {
    RTOL / TIGHTER_RTOL_FACTOR
}

/// The embedded scene `name` with its tolerance set to `rtol` (atol follows) and `edit` applied
/// to the file before it is resolved.
pub(crate) fn scene_with(
    name: &str,
    rtol: f64,
    edit: impl FnOnce(&mut SceneFile),
) -> Result<Scene, ChainClaimError> {
    let mut file = SceneFile::embedded(name)?;
    file.integrator.rtol = Some(rtol);
    file.integrator.atol = None;
    edit(&mut file);
    Ok(file.resolve(name)?)
}

/// Runs `scene`; a failed run is an error (no measurement can use it).
pub(crate) fn run(scene: &Scene) -> Result<Outcome, ChainClaimError> {
    checked(scene, scene.run()?)
}

/// `outcome` if its run completed.
pub(crate) fn checked(scene: &Scene, outcome: Outcome) -> Result<Outcome, ChainClaimError> {
    if outcome.completed() {
        Ok(outcome)
    } else {
        Err(ChainClaimError::RunFailed {
            scene: scene.name.clone(),
            chain: format!(
                "{:?}{}",
                scene.chain.recipe(),
                if scene.effective.is_some() {
                    ", effective"
                } else {
                    ""
                }
            ),
            rtol: scene.settings.method.rtol().unwrap_or(f64::NAN),
            stop: outcome.run.stop.name(),
            t: outcome.run.state.t,
        })
    }
}

/// One observable of the large granules `k = 1..=N`, in order (exact runs observe large
/// granules by their large index; effective runs have only large granules).
pub(crate) fn large_column(
    scene: &Scene,
    outcome: &Outcome,
    quantity: &'static str,
    field: impl Fn(&GranuleRecord) -> Option<f64>,
    ks: std::ops::RangeInclusive<usize>,
) -> Result<Vec<f64>, ChainClaimError> {
    ks.map(|k| {
        outcome
            .granules
            .iter()
            .find(|g| g.large_index == Some(k))
            .and_then(&field)
            .ok_or_else(|| ChainClaimError::Missing {
                scene: scene.name.clone(),
                quantity,
                k,
            })
    })
    .collect()
}

/// Peak velocities of the large granules `k = 1..=N`.
pub(crate) fn large_peaks(scene: &Scene, outcome: &Outcome) -> Result<Vec<f64>, ChainClaimError> {
    let n = large_count(scene);
    large_column(scene, outcome, "peak_velocity", |g| g.peak_velocity, 1..=n)
}

/// Residence times `T_k` of the large granules `k = 1..=N-1`.
pub(crate) fn large_residence(
    scene: &Scene,
    outcome: &Outcome,
) -> Result<Vec<f64>, ChainClaimError> {
    let n = large_count(scene);
    large_column(
        scene,
        outcome,
        "residence_time",
        |g| g.residence_time,
        1..=n - 1,
    )
}

/// An error unless the scene's chain has at least `min` large granules (the measurements index
/// fixed ranges of k).
pub(crate) fn require_large(scene: &Scene, min: usize) -> Result<usize, ChainClaimError> {
    let n = large_count(scene);
    if n >= min {
        Ok(n)
    } else {
        Err(ChainClaimError::Numerics {
            what: "large granules",
            reason: format!("scene {} has N = {n}, allowed: N >= {min}", scene.name),
        })
    }
}

/// Number N of large granules of a scene's chain.
pub(crate) fn large_count(scene: &Scene) -> usize {
    scene.chain.large_indices().len()
}

/// `100 |a - b| / a`, elementwise.
pub(crate) fn percent_differences(reference: &[f64], other: &[f64]) -> Vec<f64> {
    reference
        .iter()
        .zip(other)
        .map(|(a, b)| 100.0 * (a - b).abs() / a)
        .collect()
}

/// The arithmetic mean (NaN for no values).
pub(crate) fn mean(values: &[f64]) -> f64 {
    values.iter().sum::<f64>() / values.len() as f64
}
