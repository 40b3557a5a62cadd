//! Error decomposition of the chain claims: exact decorated -> exact effective
//! chain (the effective theory's error) -> BCA (the BCA's own error), with the BCA on a
//! monodisperse chain as the baseline of that own error, and the effective chain's start.

use super::{
    checked, large_count, large_peaks, large_residence, mean, percent_differences, tighter_rtol,
    ChainClaimError, Stability, RTOL,
};
use crate::bca;
use crate::chain::Recipe;
use crate::effective::{EffectiveChain, EffectiveStart};
use crate::scene::{
    ChainKind, ChainSection, GrainsSpec, IntegratorSection, ObserveSection, Quantity, Scene,
    SceneFile, StartName, UntilName,
};
use rayon::prelude::*;
use serde::Serialize;

/// The runs decomposed: the scenes of Fig. 8 (figure6), Fig. 11 (figure7) and Fig. 12
/// (figure8).
pub const SCENES: [&str; 11] = [
    "figure6-r0.1",
    "figure6-r0.2",
    "figure6-r0.3",
    "figure6-r0.4",
    "figure7-S0.002",
    "figure7-S0.004",
    "figure7-S0.006",
    "figure8-r0.1",
    "figure8-r0.2",
    "figure8-r0.3",
    "figure8-r0.4",
];

/// Name of the baseline scene: a monodisperse chain with as many granules as the decorated
/// chains have large ones (N = 50).
pub const MONODISPERSE_SCENE: &str = "monodisperse-50";

/// One quantity's error, split in two steps. Every percentage is a mean over large granules of
/// 100 |reference - other| / reference.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Decomposed {
    /// `peak_velocity` (k = 1..N; BCA: v_k of `binary-1`) or `residence_time` (k = 1..N-1; BCA:
    /// T_k of `compress-time`).
    pub quantity: &'static str,
    /// Exact decorated vs exact effective chain (paper start): the effective theory's error.
    pub effective_theory_percent: f64,
    /// Exact effective chain vs BCA on it: the BCA's own error.
    pub bca_own_percent: f64,
    /// Exact decorated vs BCA: the whole error.
    pub total_percent: f64,
    /// Exact monodisperse chain vs BCA on it: the baseline of the BCA's own error.
    pub monodisperse_baseline_percent: f64,
    /// Per k, the effective theory's percentages.
    pub effective_theory_per_k: Vec<f64>,
    /// Per k, the BCA's own percentages.
    pub bca_own_per_k: Vec<f64>,
}

/// The same comparisons with the momentum-matched start (v = m_1/mu_1 on the first effective
/// granule) instead of the paper's v = 1 (which carries momentum mu_1 instead of 1).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StartSensitivity {
    /// mu_1 of the effective chain.
    pub mu_1: f64,
    /// The momentum-matched initial velocity.
    pub initial_velocity: f64,
    /// Exact decorated vs exact effective (momentum-matched), peak velocities, percent.
    pub amplitude_effective_theory_percent: f64,
    /// Exact decorated vs exact effective (momentum-matched), residence times, percent.
    pub residence_effective_theory_percent: f64,
    /// Exact decorated vs BCA (momentum-matched), peak velocities, percent.
    pub amplitude_total_percent: f64,
    /// Exact decorated vs BCA (momentum-matched), residence times, percent.
    pub residence_total_percent: f64,
}

/// The decomposition for one run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ErrorDecomposition {
    /// Embedded scene.
    pub scene: String,
    /// Its paper figure label.
    pub figure: Option<String>,
    /// Small radius.
    pub r: f64,
    /// Taper S (0 for the simple decorated chain).
    pub taper: f64,
    /// Number of large granules.
    pub n_large: usize,
    /// Integrator tolerance.
    pub rtol: f64,
    /// Peak velocities.
    pub amplitude: Decomposed,
    /// Residence times.
    pub residence: Decomposed,
    /// The momentum-matched start.
    pub momentum_matched: StartSensitivity,
    /// Both effective-theory percentages at the tighter tolerance.
    pub stability: Vec<Stability>,
}

/// Error decomposition of the runs of the chain claims `arrival-linear`
/// (Fig. 8, `figure6`), `tapered-amplitude` (Fig. 11, `figure7`) and `tapered-residence`
/// (Fig. 12, `figure8`): for peak velocities and residence times, exact decorated -> exact
/// effective chain -> BCA, the BCA on a monodisperse chain of N = 50 as baseline, and the
/// momentum-matched start of the effective chain beside the paper's ([`SCENES`]).
///
/// # Errors
/// A [`ChainClaimError`] if a scene, formula or run fails.
pub fn error_decomposition() -> Result<Vec<ErrorDecomposition>, ChainClaimError> {
    let baseline = monodisperse_baseline(RTOL)?;
    SCENES
        .par_iter()
        .map(|name| {
            let (row, tight) = rayon::join(
                || row(name, RTOL, &baseline),
                || effective_theory(name, tighter_rtol()),
            );
            let (mut row, (amplitude, residence)) = (row?, tight?);
            row.stability = vec![
                Stability::new(
                    "amplitude.effective_theory_percent",
                    Some(row.amplitude.effective_theory_percent),
                    Some(amplitude),
                ),
                Stability::new(
                    "residence.effective_theory_percent",
                    Some(row.residence.effective_theory_percent),
                    Some(residence),
                ),
            ];
            Ok(row)
        })
        .collect()
}

/// Peak velocities and residence times of one run.
struct Measured {
    peaks: Vec<f64>,
    residence: Vec<f64>,
}

fn measured(scene: &Scene) -> Result<Measured, ChainClaimError> {
    let outcome = checked(scene, scene.run()?)?;
    Ok(Measured {
        peaks: large_peaks(scene, &outcome)?,
        residence: large_residence(scene, &outcome)?,
    })
}

/// What every decomposed run observes: large granules, peaks and residence times, to the
/// last contact's opening.
fn observe_all(o: &mut ObserveSection) {
    o.grains = Some(GrainsSpec::Large);
    o.quantities = Some(vec![
        Quantity::PeakVelocity,
        Quantity::ArrivalTime,
        Quantity::ResidenceTime,
    ]);
    o.until = Some(UntilName::LastContactOpened);
    o.sample_dt = None;
}

/// The embedded scene `name` at `rtol`, exact or effective with the given start.
fn decorated(name: &str, rtol: f64, start: Option<StartName>) -> Result<Scene, ChainClaimError> {
    super::scene_with(name, rtol, |f| {
        observe_all(&mut f.observe);
        f.chain.effective = start.map(|_| true);
        f.chain.effective_start = start;
    })
}

/// The exact decorated run and both effective runs of a scene.
fn three_runs(name: &str, rtol: f64) -> Result<(Scene, [Measured; 3]), ChainClaimError> {
    let exact = decorated(name, rtol, None)?;
    let paper = decorated(name, rtol, Some(StartName::Paper))?;
    let matched = decorated(name, rtol, Some(StartName::MomentumMatched))?;
    let (e, (p, m)) = rayon::join(
        || measured(&exact),
        || rayon::join(|| measured(&paper), || measured(&matched)),
    );
    Ok((exact, [e?, p?, m?]))
}

/// The two effective-theory percentages (paper start) at `rtol`.
fn effective_theory(name: &str, rtol: f64) -> Result<(f64, f64), ChainClaimError> {
    let exact = decorated(name, rtol, None)?;
    let paper = decorated(name, rtol, Some(StartName::Paper))?;
    let (e, p) = rayon::join(|| measured(&exact), || measured(&paper));
    let (e, p) = (e?, p?);
    Ok((
        mean(&percent_differences(&e.peaks, &p.peaks)),
        mean(&percent_differences(&e.residence, &p.residence)),
    ))
}

/// The monodisperse chain's BCA error: (peak velocities, residence times), percent.
fn monodisperse_baseline(rtol: f64) -> Result<(f64, f64), ChainClaimError> {
    let file = SceneFile {
        description: Some("monodisperse baseline of the BCA's own error, N = 50".into()),
        chain: ChainSection {
            kind: Some(ChainKind::Monodisperse),
            large: Some(50),
            ..ChainSection::default()
        },
        integrator: IntegratorSection {
            rtol: Some(rtol),
            ..IntegratorSection::default()
        },
        ..SceneFile::default()
    };
    let mut file = file;
    observe_all(&mut file.observe);
    let scene = file.resolve(MONODISPERSE_SCENE)?;
    let exact = measured(&scene)?;
    let chain = &scene.chain;
    let itself = EffectiveChain::from_parts(
        chain.masses().to_vec(),
        chain.stiffnesses().to_vec(),
        chain.radii().to_vec(),
        chain.exponent(),
        1.0,
    )?;
    let p = bca::predict(&itself)?;
    Ok((
        mean(&percent_differences(&exact.peaks, &p.velocities)),
        mean(&percent_differences(&exact.residence, &p.residence_times)),
    ))
}

fn row(
    name: &str,
    rtol: f64,
    baseline: &(f64, f64),
) -> Result<ErrorDecomposition, ChainClaimError> {
    let (scene, [exact, paper, matched]) = three_runs(name, rtol)?;
    let eff_paper = EffectiveChain::of(&scene.chain, EffectiveStart::Paper)?;
    let eff_matched = EffectiveChain::of(&scene.chain, EffectiveStart::MomentumMatched)?;
    let (bp, bm) = (bca::predict(&eff_paper)?, bca::predict(&eff_matched)?);
    let split = |quantity, e: &[f64], p: &[f64], b: &[f64], base: f64| {
        let effective_theory_per_k = percent_differences(e, p);
        let bca_own_per_k = percent_differences(p, b);
        Decomposed {
            quantity,
            effective_theory_percent: mean(&effective_theory_per_k),
            bca_own_percent: mean(&bca_own_per_k),
            total_percent: mean(&percent_differences(e, b)),
            monodisperse_baseline_percent: base,
            effective_theory_per_k,
            bca_own_per_k,
        }
    };
    let m = |a: &[f64], b: &[f64]| mean(&percent_differences(a, b));
    let taper = match scene.chain.recipe() {
        Recipe::Tapered { taper, .. } => *taper,
        _ => 0.0,
    };
    Ok(ErrorDecomposition {
        scene: name.to_string(),
        figure: scene.figure.clone(),
        r: scene.chain.radii()[1],
        taper,
        n_large: large_count(&scene),
        rtol,
        amplitude: split(
            "peak_velocity",
            &exact.peaks,
            &paper.peaks,
            &bp.velocities,
            baseline.0,
        ),
        residence: split(
            "residence_time",
            &exact.residence,
            &paper.residence,
            &bp.residence_times,
            baseline.1,
        ),
        momentum_matched: StartSensitivity {
            mu_1: eff_matched.masses()[0],
            initial_velocity: eff_matched.initial_velocity(),
            amplitude_effective_theory_percent: m(&exact.peaks, &matched.peaks),
            residence_effective_theory_percent: m(&exact.residence, &matched.residence),
            amplitude_total_percent: m(&exact.peaks, &bm.velocities),
            residence_total_percent: m(&exact.residence, &bm.residence_times),
        },
        stability: Vec::new(),
    })
}
