//! `decochain lammps compare`: the observables of LAMMPS runs against the exact dynamics.
//!
//! # Between samples
//! LAMMPS dumps every `K` steps. Between two samples the steps LAMMPS took are recomputed by
//! our velocity Verlet at the same dt from the earlier sample's positions and velocities: the
//! same algorithm and force law (the dumped forces are checked against it in every sample), so
//! the recomputed steps are LAMMPS's up to round-off, re-anchored at every sample. The
//! observers of [`crate::observe`] ([`Recorder`]) then locate peaks and arrivals on the
//! dense output of every step (cubic Hermite interpolation of positions from positions and
//! velocities, of velocities from velocities and accelerations), exactly as for `decochain run
//! --method verlet`: the definitions of DESIGN.md section 3, at the resolution of one step
//! whatever `K` is. (Cubic Hermite interpolation between the samples themselves would not do:
//! on the canonical scene at `K dt = 0.016` it moves the peak velocities by 1.2e-9 relative,
//! as much as LAMMPS's own error at dt 1e-4.)
//!
//! # What is compared
//! The large granules the pulse has passed (granule 1, and every large granule whose arrival
//! the reference finds before the run's end): relative difference of the peak velocity,
//! absolute (and relative) difference of peak and arrival times, against two references:
//! - the exact dynamics: our DOP853 at rtol [`REFERENCE_RTOL`] on its own dense output;
//! - `decochain run` of the exported scene: our velocity Verlet at the same dt, which only
//!   round-off should separate from LAMMPS.
//!
//! The observed order is the slope of `log(max relative peak-velocity difference)` against
//! `log(dt)` over the runs (least squares).

use super::dump::{Dump, Frame};
use super::export::{initial_centres, SCENE_NAME_PREFIX};
use super::{LammpsError, DUMP_FILE, SCENE_FILE};
use crate::integrate::{integrate, Settings, State, Until};
use crate::observe::{Granule, ObserveSpec, Recorder, Selection};
use crate::scene::{Scene, SceneFile};
use crate::units::HERTZ_EXPONENT;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// The tolerance of the exact reference run: its observables are then exact to about 1e-13,
/// far below the 4e-10 that separates LAMMPS at dt 5e-5 from it (the canonical scene's
/// results are bit-identical between rtol 1e-8 and 1e-12 runs where they are compared).
pub const REFERENCE_RTOL: f64 = 1e-12;

/// How far a dumped acceleration may lie from the scene's force law at the dumped positions,
/// relative to the largest acceleration of the sample (at least 1): the round-off of LAMMPS's overlaps
/// (from absolute centres up to about 1e5 lambda, ulp 1e-11) is below 1e-9 of it; another
/// radius, exponent or a contact the model lacks moves it by order one.
pub const FORCE_LAW_RTOL: f64 = 1e-6;

/// A LAMMPS run directory: its scene, time step and sampling.
#[derive(Debug, Clone)]
pub struct LammpsRun {
    /// The directory.
    pub dir: PathBuf,
    /// The scene as exported (`scene.toml`).
    pub scene: Scene,
    /// The time step (rescaled).
    pub dt: f64,
    /// The run's length (rescaled).
    pub t_end: f64,
    /// Steps of the run.
    pub steps: u64,
}

impl LammpsRun {
    /// Reads `DIR/scene.toml`.
    ///
    /// # Errors
    /// [`LammpsError::Read`] when it is missing, a [`LammpsError::Scene`] error when it does not
    /// resolve, [`LammpsError::Exponent`] when its exponent is not 5/2.
    pub fn load(dir: &Path) -> Result<LammpsRun, LammpsError> {
        let path = dir.join(SCENE_FILE);
        let text = std::fs::read_to_string(&path).map_err(|e| LammpsError::Read {
            path: path.clone(),
            reason: e.to_string(),
        })?;
        let name = text
            .lines()
            .next()
            .and_then(|l| l.strip_prefix(SCENE_NAME_PREFIX))
            .unwrap_or("scene")
            .to_string();
        let scene = SceneFile::parse(&path.display().to_string(), &text)?.resolve(&name)?;
        let n = scene.chain.exponent();
        if n != HERTZ_EXPONENT {
            return Err(LammpsError::Exponent { value: n });
        }
        let (Some(dt), Until::Time(t_end)) = (scene.settings.method.dt(), scene.settings.until)
        else {
            return Err(LammpsError::Read {
                path,
                reason: "no [integrator] dt or [observe] t_end".to_string(),
            });
        };
        let steps = (t_end / dt).round() as u64;
        Ok(LammpsRun {
            dir: dir.to_path_buf(),
            scene,
            dt,
            t_end,
            steps,
        })
    }

    fn dump_path(&self) -> PathBuf {
        self.dir.join(DUMP_FILE)
    }
}

/// The observables of the large granules of a run sampled every `K` steps (samples fed one at
/// a time, rescaled units): from each sample our velocity Verlet at the run's dt recomputes
/// the steps to the next one, and the observers read their dense output (see the module
/// documentation).
pub struct SampledObservables<'a> {
    scene: &'a Scene,
    dt: f64,
    recorder: Recorder,
    previous: Option<State>,
}

impl<'a> SampledObservables<'a> {
    /// Observables of `scene`'s large granules, for samples of a run at time step `dt`.
    ///
    /// # Errors
    /// Not expected: the selection is valid for every scene.
    pub fn new(scene: &'a Scene, dt: f64) -> Result<Self, LammpsError> {
        let recorder = Recorder::new(scene.kinds(), observe_spec())
            .map_err(|e| LammpsError::Scene(e.into()))?;
        Ok(SampledObservables {
            scene,
            dt,
            recorder,
            previous: None,
        })
    }

    /// Takes the sample at time `t` (rescaled displacements `x` and velocities `v`).
    ///
    /// # Errors
    /// [`LammpsError::Reference`] when the steps from the previous sample fail.
    pub fn push(&mut self, t: f64, x: Vec<f64>, v: Vec<f64>) -> Result<(), LammpsError> {
        if let Some(from) = &self.previous {
            let settings = Settings::verlet(self.dt, Until::Time(t));
            let run = integrate(self.scene.system(), from, &settings, &mut self.recorder)
                .map_err(|e| LammpsError::Reference(e.to_string()))?;
            if run.stop.is_failure() {
                return Err(LammpsError::Reference(format!(
                    "steps from the sample at t = {}: {} at t = {}",
                    from.t,
                    run.stop.name(),
                    run.state.t
                )));
            }
        }
        self.previous = Some(State { t, x, v });
        Ok(())
    }

    /// The large granules' observables over the samples pushed.
    pub fn granules(&self) -> Vec<Granule> {
        let state = self
            .previous
            .clone()
            .unwrap_or_else(|| self.scene.initial().clone());
        self.recorder.granules(&state)
    }
}

fn observe_spec() -> ObserveSpec {
    ObserveSpec {
        grains: Selection::Large,
        peaks: true,
        arrivals: true,
        stop_when_arrived: false,
    }
}

/// The exact observables of the large granules over `[0, t_end]`: DOP853 at
/// [`REFERENCE_RTOL`] on its own dense output.
///
/// # Errors
/// [`LammpsError::Reference`] when the run fails.
pub fn exact_observables(scene: &Scene, t_end: f64) -> Result<Vec<Granule>, LammpsError> {
    let mut recorder =
        Recorder::new(scene.kinds(), observe_spec()).map_err(|e| LammpsError::Scene(e.into()))?;
    let settings = Settings::dop853(REFERENCE_RTOL, Until::Time(t_end));
    let run = integrate(scene.system(), scene.initial(), &settings, &mut recorder)
        .map_err(|e| LammpsError::Reference(e.to_string()))?;
    if run.stop.is_failure() {
        return Err(LammpsError::Reference(format!(
            "{} at t = {}",
            run.stop.name(),
            run.state.t
        )));
    }
    Ok(recorder.granules(&run.state))
}

/// The observables of `decochain run` of the exported scene: our velocity Verlet at the run's
/// dt, on the dense output of every step.
///
/// # Errors
/// [`LammpsError::Reference`] when the run fails.
pub fn verlet_observables(run: &LammpsRun) -> Result<Vec<Granule>, LammpsError> {
    let scene = &run.scene;
    let mut recorder =
        Recorder::new(scene.kinds(), observe_spec()).map_err(|e| LammpsError::Scene(e.into()))?;
    let result = integrate(
        scene.system(),
        scene.initial(),
        &scene.settings,
        &mut recorder,
    )
    .map_err(|e| LammpsError::Reference(e.to_string()))?;
    if result.stop.is_failure() {
        return Err(LammpsError::Reference(result.stop.name().to_string()));
    }
    Ok(recorder.granules(&result.state))
}

/// The dump's observables, and the sampling it had (`K`).
pub struct DumpObservables {
    /// The large granules' observables.
    pub granules: Vec<Granule>,
    /// Steps between samples.
    pub every: u64,
}

/// Reads `run`'s dump, checks it is a complete dump of its scene (atoms, initial state, time
/// step, the force law in every sample), and locates the observables on it.
///
/// # Errors
/// [`LammpsError::Read`] for a missing dump, [`LammpsError::DumpFormat`] or
/// [`LammpsError::Truncated`] for a malformed or incomplete one,
/// [`LammpsError::AtomCount`] and [`LammpsError::OtherScene`] for a dump of another scene.
pub fn dump_observables(run: &LammpsRun) -> Result<DumpObservables, LammpsError> {
    let path = run.dump_path();
    let scene = &run.scene;
    let mut dump = Dump::open(&path)?;
    let n = scene.kinds().len();
    let scales = scene.scales();
    let (length, time, velocity, force) = scales
        .map(|s| (s.length, s.time, s.velocity, s.force))
        .unwrap_or((1.0, 1.0, 1.0, 1.0));
    let masses = scene.masses().to_vec();
    let expected_centres = initial_centres(scene);
    let other = |step: u64, granule: usize, what: &'static str, found: f64, expected: f64| {
        LammpsError::OtherScene {
            path: path.clone(),
            step,
            granule,
            what,
            found,
            expected,
        }
    };
    let mut sink = SampledObservables::new(scene, run.dt)?;
    let mut origin: Vec<f64> = Vec::new();
    let mut every = 0;
    let mut last: Option<u64> = None;
    let mut model = vec![0.0; n];
    while let Some(frame) = dump.next_frame()? {
        let Frame {
            step,
            time: t_dump,
            x,
            v,
            f,
        } = frame;
        if x.len() != n {
            return Err(LammpsError::AtomCount {
                path: path.clone(),
                atoms: x.len(),
                granules: n,
            });
        }
        match last {
            None => {
                if step != 0 {
                    return Err(other(step, 1, "first step", step as f64, 0.0));
                }
                for i in 0..n {
                    let c = expected_centres[i];
                    if (x[i] - c).abs() > 1e-9 * (c.abs() + expected_centres[n - 1].abs()) {
                        return Err(other(step, i + 1, "initial centre", x[i], c));
                    }
                    let v0 = scene.initial().v[i] * velocity;
                    if v[i] != v0 {
                        return Err(other(step, i + 1, "initial velocity", v[i], v0));
                    }
                }
                origin = x.clone();
            }
            Some(previous) => {
                let gap = step.saturating_sub(previous);
                if every == 0 {
                    every = gap;
                }
                if gap == 0 || gap != every {
                    return Err(LammpsError::DumpFormat {
                        path: path.clone(),
                        line: 0,
                        reason: format!(
                            "step {step} after {previous}, expected samples every {every} steps"
                        ),
                    });
                }
            }
        }
        let t = step as f64 * run.dt;
        if let Some(td) = t_dump {
            let expected = t * time;
            if (td - expected).abs() > 1e-9 * expected.abs().max(run.dt * time) {
                return Err(other(step, 1, "time", td, expected));
            }
        }
        let xs: Vec<f64> = x
            .iter()
            .zip(&origin)
            .map(|(a, b)| (a - b) / length)
            .collect();
        let vs: Vec<f64> = v.iter().map(|u| u / velocity).collect();
        let a: Vec<f64> = f
            .iter()
            .zip(&masses)
            .map(|(fi, m)| fi / (force * m))
            .collect();
        scene.system().accelerations(&xs, &mut model);
        // Rescaled accelerations are of order one while contacts are closed; the floor of 1
        // keeps round-off overlaps of touching centres (1e-16 m in SI units) out at rest.
        let scale = model.iter().fold(1.0f64, |m, a| m.max(a.abs()));
        if let Some(i) = (0..n).find(|&i| (a[i] - model[i]).abs() > FORCE_LAW_RTOL * scale) {
            return Err(other(step, i + 1, "acceleration f/m", a[i], model[i]));
        }
        sink.push(t, xs, vs)?;
        last = Some(step);
    }
    match last {
        Some(l) if l == run.steps => Ok(DumpObservables {
            granules: sink.granules(),
            every,
        }),
        Some(l) => Err(LammpsError::Truncated {
            path,
            last: l,
            steps: run.steps,
        }),
        None => Err(LammpsError::Truncated {
            path,
            last: 0,
            steps: run.steps,
        }),
    }
}

/// Differences of one run's observables from a reference's, over the large granules the pulse
/// has passed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Differences {
    /// Largest relative difference of the peak velocities.
    pub max_rel_diff_peak_velocity: f64,
    /// Mean relative difference of the peak velocities.
    pub mean_rel_diff_peak_velocity: f64,
    /// Largest absolute difference of the peak times.
    pub max_abs_diff_peak_time: f64,
    /// Largest absolute difference of the arrival times.
    pub max_abs_diff_arrival_time: f64,
    /// Largest relative difference of the arrival times.
    pub max_rel_diff_arrival_time: f64,
    /// Large granules compared.
    pub granules_compared: usize,
    /// Large granules whose arrival the reference has and the run has not.
    pub arrivals_missing: usize,
    /// Per compared granule: large index, relative peak-velocity difference, absolute
    /// arrival-time difference (null for large index 1).
    #[serde(skip)]
    pub per_granule: Vec<(usize, f64, Option<f64>)>,
}

/// The differences of `run` from `reference` (both the large granules, in chain order).
pub fn differences(run: &[Granule], reference: &[Granule]) -> Differences {
    let mut d = Differences {
        max_rel_diff_peak_velocity: 0.0,
        mean_rel_diff_peak_velocity: 0.0,
        max_abs_diff_peak_time: 0.0,
        max_abs_diff_arrival_time: 0.0,
        max_rel_diff_arrival_time: 0.0,
        granules_compared: 0,
        arrivals_missing: 0,
        per_granule: Vec::new(),
    };
    let mut sum = 0.0;
    for (g, r) in run.iter().zip(reference) {
        let k = r.large_index.unwrap_or(0);
        if !(k == 1 || r.arrival_time.is_some()) {
            continue;
        }
        let rel = (g.peak_velocity - r.peak_velocity).abs() / r.peak_velocity.abs();
        d.max_rel_diff_peak_velocity = d.max_rel_diff_peak_velocity.max(rel);
        sum += rel;
        if let (Some(a), Some(b)) = (g.peak_time, r.peak_time) {
            d.max_abs_diff_peak_time = d.max_abs_diff_peak_time.max((a - b).abs());
        }
        let arrival = match (g.arrival_time, r.arrival_time) {
            (Some(a), Some(b)) => Some((a - b).abs()),
            (None, Some(_)) => {
                d.arrivals_missing += 1;
                None
            }
            _ => None,
        };
        if let (Some(diff), Some(t)) = (arrival, r.arrival_time) {
            d.max_abs_diff_arrival_time = d.max_abs_diff_arrival_time.max(diff);
            d.max_rel_diff_arrival_time = d.max_rel_diff_arrival_time.max(diff / t.abs());
        }
        d.granules_compared += 1;
        d.per_granule.push((k, rel, arrival));
    }
    if d.granules_compared > 0 {
        d.mean_rel_diff_peak_velocity = sum / d.granules_compared as f64;
    }
    d
}

/// One LAMMPS run compared.
#[derive(Debug, Clone, Serialize)]
pub struct RunComparison {
    /// The time step.
    pub dt: f64,
    /// The run's directory.
    pub dir: PathBuf,
    /// Steps between dumped samples.
    pub every: u64,
    /// Against the exact dynamics.
    #[serde(flatten)]
    pub exact: Differences,
    /// Against our velocity Verlet at the same dt (`decochain run DIR/scene.toml`).
    pub verlet: Differences,
}

/// Several runs of one scene compared.
#[derive(Debug, Clone)]
pub struct Comparison {
    /// The scene's name.
    pub scene: String,
    /// The run length.
    pub t_end: f64,
    /// The runs, by decreasing dt.
    pub runs: Vec<RunComparison>,
    /// The slope of log(max relative peak-velocity difference) against log(dt); `None` for
    /// one run.
    pub observed_order: Option<f64>,
}

/// The JSON of `compare --json`.
#[derive(Debug, Clone, Serialize)]
pub struct ComparisonJson<'a> {
    /// The scene's name.
    pub scene: &'a str,
    /// The run length (rescaled).
    pub t_end: f64,
    /// The runs.
    pub runs: &'a [RunComparison],
    /// The observed order (null for one run).
    pub observed_order: Option<f64>,
}

impl Comparison {
    /// One line per run and the observed order, for the terminal.
    pub fn summary(&self) -> Vec<String> {
        let mut lines: Vec<String> = self
            .runs
            .iter()
            .map(|r| {
                format!(
                    "{}: dt = {}, {} large granules: peak velocity max rel. diff. {:.2e} (mean \
                     {:.2e}), arrival time max abs. diff. {:.2e}; against our Verlet at this dt: \
                     {:.2e}, {:.2e}",
                    r.dir.display(),
                    r.dt,
                    r.exact.granules_compared,
                    r.exact.max_rel_diff_peak_velocity,
                    r.exact.mean_rel_diff_peak_velocity,
                    r.exact.max_abs_diff_arrival_time,
                    r.verlet.max_rel_diff_peak_velocity,
                    r.verlet.max_abs_diff_arrival_time,
                )
            })
            .collect();
        if let Some(p) = self.observed_order {
            lines.push(format!("observed order: {p:.3}"));
        }
        lines
    }

    /// The JSON.
    pub fn json(&self) -> ComparisonJson<'_> {
        ComparisonJson {
            scene: &self.scene,
            t_end: self.t_end,
            runs: &self.runs,
            observed_order: self.observed_order,
        }
    }
}

/// Compares the LAMMPS runs in `dirs` (one scene, any dt) with the exact dynamics and with our
/// velocity Verlet at each dt.
///
/// # Errors
/// As [`LammpsRun::load`] and [`dump_observables`]; [`LammpsError::MixedScenes`] for runs of
/// different scenes.
pub fn compare(dirs: &[PathBuf]) -> Result<Comparison, LammpsError> {
    let runs = dirs
        .iter()
        .map(|d| LammpsRun::load(d))
        .collect::<Result<Vec<_>, _>>()?;
    let Some(first) = runs.first() else {
        return Err(LammpsError::Read {
            path: PathBuf::from("."),
            reason: "no directory given".to_string(),
        });
    };
    for r in &runs[1..] {
        let same = r.scene.chain == first.scene.chain
            && r.scene.units == first.scene.units
            && r.t_end == first.t_end;
        if !same {
            return Err(LammpsError::MixedScenes {
                path: r.dir.clone(),
                first: first.dir.clone(),
            });
        }
    }
    let dumps = runs
        .iter()
        .map(dump_observables)
        .collect::<Result<Vec<_>, _>>()?;
    let exact = exact_observables(&first.scene, first.t_end)?;
    let mut compared = Vec::new();
    for (run, dump) in runs.iter().zip(dumps) {
        let verlet = verlet_observables(run)?;
        compared.push(RunComparison {
            dt: run.dt,
            dir: run.dir.clone(),
            every: dump.every,
            exact: differences(&dump.granules, &exact),
            verlet: differences(&dump.granules, &verlet),
        });
    }
    compared.sort_by(|a, b| b.dt.total_cmp(&a.dt));
    let (log_dt, log_diff): (Vec<f64>, Vec<f64>) = compared
        .iter()
        .map(|r| (r.dt.ln(), r.exact.max_rel_diff_peak_velocity.ln()))
        .unzip();
    let observed_order = crate::numerics::line_fit(&log_dt, &log_diff).map(|f| f.slope);
    Ok(Comparison {
        scene: first.scene.name.clone(),
        t_end: first.t_end,
        runs: compared,
        observed_order,
    })
}
