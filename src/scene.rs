//! Scenes: a chain, how it is integrated, and what is observed; TOML in, results out.
//!
//! A scene file (`verification/scenes/*.toml`, embedded here as [`SCENES`] so that tests,
//! claims, benches and `decochain run` read the same text) has four tables, each field
//! optional with the default its doc comment states. The section structs below document every
//! field (meaning, unit, default, allowed range); the same doc comments are
//! `decochain run --help` and the report's parameter tables, via [`parameters`]:
//!
//! - `[chain]` ([`ChainSection`]): `kind`, `large`, `small_radius`, `smalls`, `small_radii`,
//!   `small_radius_range`, `seed`, `pattern`, `taper`, `exponent`,
//!   `radii`, `kinds`, `effective`, `effective_start`;
//! - `[integrator]` ([`IntegratorSection`]): `method`, `rtol`, `atol`, `dt`, `max_steps`,
//!   `clusters`, `max_memory`, `max_seconds`;
//! - `[observe]` ([`ObserveSection`]): `grains`, `quantities`, `until`, `t_end`, `sample_dt`;
//! - `[units]` ([`UnitsSection`], optional): `radius`, `density`, `youngs_modulus`,
//!   `poisson_ratio`, `impact_velocity` (physical units, n = 5/2);
//!
//! plus top-level `description` and `figure`. Unknown fields are errors. A scene observes only
//! what `[observe]` names and stops as soon as that is known (`until = "observable_known"`,
//! stop reason `observable_known`) or at the stop it names.

mod file;
mod resolve;

#[doc(hidden)]
pub use file::locate;
pub use file::{
    ChainField, ChainKind, ChainSection, GrainsSpec, IntegratorSection, KindName, MethodName,
    ObserveSection, Overrides, Quantity, SceneFile, StartName, UnitsSection, UntilName,
};
pub use resolve::{
    DEFAULT_EXPONENT, DEFAULT_HORIZON, DEFAULT_LARGE, DEFAULT_MAX_STEPS, DEFAULT_RTOL,
    DEFAULT_SMALL_RADIUS, DEFAULT_TAPER,
};

use crate::budget::{BudgetError, Budgets};
use crate::chain::{Chain, ChainError, Kind};
use crate::effective::{EffectiveError, EffectiveStart};
use crate::integrate::{
    integrate, Halt, IntegrateError, Observer, Run, Settings, State, System, SystemError,
};
use crate::observe::{ObserveSpec, Recorder, Selection, Tee, TrajectorySampler};
use crate::units::{PhysicalUnits, Scales, UnitsError};
use clap::{Args, Command};
use serde::Serialize;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::{Duration, Instant};
use thiserror::Error;

/// The canonical scenes, name (file stem) -> TOML text, embedded from `verification/scenes/`.
pub const SCENES: &[(&str, &str)] = &[
    (
        "canonical",
        include_str!("../verification/scenes/canonical.toml"),
    ),
    (
        "three-grain",
        include_str!("../verification/scenes/three-grain.toml"),
    ),
    (
        "steel-beads",
        include_str!("../verification/scenes/steel-beads.toml"),
    ),
    (
        "figure0",
        include_str!("../verification/scenes/figure0.toml"),
    ),
    (
        "figure1",
        include_str!("../verification/scenes/figure1.toml"),
    ),
    (
        "figure2-r0.05",
        include_str!("../verification/scenes/figure2-r0.05.toml"),
    ),
    (
        "figure2-r0.1",
        include_str!("../verification/scenes/figure2-r0.1.toml"),
    ),
    (
        "figure2-r0.15",
        include_str!("../verification/scenes/figure2-r0.15.toml"),
    ),
    (
        "figure2-r0.2",
        include_str!("../verification/scenes/figure2-r0.2.toml"),
    ),
    (
        "figure2-r0.25",
        include_str!("../verification/scenes/figure2-r0.25.toml"),
    ),
    (
        "figure2-r0.3",
        include_str!("../verification/scenes/figure2-r0.3.toml"),
    ),
    (
        "figure2-r0.35",
        include_str!("../verification/scenes/figure2-r0.35.toml"),
    ),
    (
        "figure2-r0.4",
        include_str!("../verification/scenes/figure2-r0.4.toml"),
    ),
    (
        "figure3",
        include_str!("../verification/scenes/figure3.toml"),
    ),
    (
        "figure4",
        include_str!("../verification/scenes/figure4.toml"),
    ),
    (
        "figure6-r0.1",
        include_str!("../verification/scenes/figure6-r0.1.toml"),
    ),
    (
        "figure6-r0.2",
        include_str!("../verification/scenes/figure6-r0.2.toml"),
    ),
    (
        "figure6-r0.3",
        include_str!("../verification/scenes/figure6-r0.3.toml"),
    ),
    (
        "figure6-r0.4",
        include_str!("../verification/scenes/figure6-r0.4.toml"),
    ),
    ("error", include_str!("../verification/scenes/error.toml")),
    (
        "figure7-S0.002",
        include_str!("../verification/scenes/figure7-S0.002.toml"),
    ),
    (
        "figure7-S0.004",
        include_str!("../verification/scenes/figure7-S0.004.toml"),
    ),
    (
        "figure7-S0.006",
        include_str!("../verification/scenes/figure7-S0.006.toml"),
    ),
    (
        "figure8-r0.1",
        include_str!("../verification/scenes/figure8-r0.1.toml"),
    ),
    (
        "figure8-r0.2",
        include_str!("../verification/scenes/figure8-r0.2.toml"),
    ),
    (
        "figure8-r0.3",
        include_str!("../verification/scenes/figure8-r0.3.toml"),
    ),
    (
        "figure8-r0.4",
        include_str!("../verification/scenes/figure8-r0.4.toml"),
    ),
];

/// The hard cases of the integrator (`verification/scenes/hard/`, named `hard/<file stem>`),
/// embedded like [`SCENES`]; not among the paper's scenes, and some are long (the full-length
/// `hard/N1e5` belongs to `decochain bench`).
pub const HARD_SCENES: &[(&str, &str)] = &[
    (
        "hard/r0.02",
        include_str!("../verification/scenes/hard/r0.02.toml"),
    ),
    (
        "hard/r0.7",
        include_str!("../verification/scenes/hard/r0.7.toml"),
    ),
    (
        "hard/n2.05",
        include_str!("../verification/scenes/hard/n2.05.toml"),
    ),
    (
        "hard/n4.0",
        include_str!("../verification/scenes/hard/n4.0.toml"),
    ),
    (
        "hard/tapered-below-r",
        include_str!("../verification/scenes/hard/tapered-below-r.toml"),
    ),
    (
        "hard/N1e5",
        include_str!("../verification/scenes/hard/N1e5.toml"),
    ),
    (
        "hard/three-grain-long",
        include_str!("../verification/scenes/hard/three-grain-long.toml"),
    ),
];

/// The embedded TOML text of a scene, by name (with or without `.toml`).
pub fn embedded(name: &str) -> Option<&'static str> {
    let name = name.strip_suffix(".toml").unwrap_or(name);
    SCENES
        .iter()
        .chain(HARD_SCENES)
        .find(|(n, _)| *n == name)
        .map(|(_, text)| *text)
}

/// A scene that cannot be read, or a value out of range. Each message is one line naming the
/// field and the allowed range.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SceneError {
    #[error(
        "scene: cannot read {path}: {reason}, allowed: a TOML file or an embedded scene ({names})"
    )]
    Read {
        path: String,
        reason: String,
        names: String,
    },
    #[error("scene {scene}, line {line}: {}{message}", key.as_ref().map(|k| format!("{k}: ")).unwrap_or_default())]
    Toml {
        scene: String,
        line: usize,
        key: Option<String>,
        message: String,
    },
    #[error("{field}: does not apply to {to}, allowed: {allowed}")]
    NotApplicable {
        field: &'static str,
        to: String,
        allowed: String,
    },
    #[error("radii: missing, allowed: a list of at least 2 radii, required for a custom chain")]
    MissingRadii,
    #[error(
        "{second}: given with {first}, allowed: one of small-radius, small-radii, \
         small-radius-range"
    )]
    SmallSizesTwice {
        first: &'static str,
        second: &'static str,
    },
    #[error("small-radius-range: {count} numbers given, allowed: two, lo,hi")]
    SmallRadiusRangeLength { count: usize },
    #[error("units.{field}: missing, allowed: [units] gives all of radius, density, youngs_modulus, poisson_ratio, impact_velocity")]
    MissingUnit { field: &'static str },
    #[error("exponent: n = {value}, allowed: 2.5 (Hertz) with [units]")]
    UnitsExponent { value: f64 },
    #[error("grains: granule {index} does not exist, allowed: 1..={count}")]
    NoSuchGranule { index: usize, count: usize },
    #[error("until: observable_known, allowed: only with quantities among arrival_time, residence_time (peaks and final values are known only at the end)")]
    ObservableNeverKnown,
    #[error("t-end: until = time needs t_end, allowed: finite and > 0")]
    TimeWithoutTEnd,
    #[error("sample-dt: {value}, allowed: finite and > 0")]
    SampleDt { value: f64 },
    #[error("max-steps: 0, allowed: >= 1")]
    MaxSteps,
    #[error("dt: --method verlet needs --dt (allowed: finite and > 0)")]
    VerletWithoutDt,
    #[error("dt: only --method verlet takes --dt (allowed: absent with dop853)")]
    DtWithDop853,
    #[error(transparent)]
    Budget(#[from] BudgetError),
    #[error(transparent)]
    Chain(#[from] ChainError),
    #[error(transparent)]
    Units(#[from] UnitsError),
    #[error(transparent)]
    Effective(#[from] EffectiveError),
    #[error(transparent)]
    System(#[from] SystemError),
    #[error(transparent)]
    Integrate(#[from] IntegrateError),
    #[error(transparent)]
    Observe(#[from] crate::observe::ObserveError),
}

/// What a scene observes, decided.
#[derive(Debug, Clone, PartialEq)]
pub struct Observation {
    /// The granules (indices from 1 in a list).
    pub grains: GrainsSpec,
    /// The quantities, sorted, without repetitions.
    pub quantities: Vec<Quantity>,
    /// The stop.
    pub until: UntilName,
    /// Trajectory sampling period, if a trajectory is observed.
    pub sample_dt: Option<f64>,
}

impl Observation {
    /// Whether `q` is observed.
    pub fn has(&self, q: Quantity) -> bool {
        self.quantities.contains(&q)
    }
}

/// What is integrated: the chain itself or its effective chain.
#[derive(Debug, Clone, PartialEq)]
struct Simulated {
    system: System,
    initial: State,
    kinds: Vec<Kind>,
    radii: Vec<f64>,
    masses: Vec<f64>,
}

/// A validated scene, ready to run.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// Its name (file stem, embedded name, or `flags`).
    pub name: String,
    /// What it is.
    pub description: Option<String>,
    /// The paper figure it reproduces.
    pub figure: Option<String>,
    /// The chain kind.
    pub kind: ChainKind,
    /// The chain (decorated, when the effective chain is simulated).
    pub chain: Chain,
    /// `Some` when the effective chain is simulated.
    pub effective: Option<EffectiveStart>,
    /// The integrator settings.
    pub settings: Settings,
    /// The memory and wall-time budgets (the step budget is `settings.max_steps`).
    pub budgets: Budgets,
    /// What is observed.
    pub observation: Observation,
    /// Physical units, if given.
    pub units: Option<PhysicalUnits>,
    simulated: Simulated,
}

/// One row of the granules table (the JSON and CSV of `decochain run`). Unobserved quantities
/// are `None` (JSON `null`, an empty CSV field).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GranuleRecord {
    /// Index from 1 (in an effective run, the large index).
    pub index: usize,
    /// `large` or `small`.
    pub kind: Kind,
    /// Index among the large granules, from 1; `None` for small granules.
    pub large_index: Option<usize>,
    /// Radius (rescaled).
    pub radius: f64,
    /// Mass (rescaled; in an effective run the renormalized mass `mu_k`).
    pub mass: f64,
    /// Peak velocity over [0, t_end].
    pub peak_velocity: Option<f64>,
    /// First time of the peak.
    pub peak_time: Option<f64>,
    /// Arrival time of the pulse (large granules, large index >= 2).
    pub arrival_time: Option<f64>,
    /// Residence time `T_k`.
    pub residence_time: Option<f64>,
    /// Velocity at t_end.
    pub final_velocity: Option<f64>,
    /// The same in SI units, when the scene gives physical units.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub si: Option<GranuleSi>,
}

/// A granule's row in SI units.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GranuleSi {
    /// Radius (m).
    pub radius: f64,
    /// Mass (kg).
    pub mass: f64,
    /// Peak velocity (m/s).
    pub peak_velocity: Option<f64>,
    /// Peak time (s).
    pub peak_time: Option<f64>,
    /// Arrival time (s).
    pub arrival_time: Option<f64>,
    /// Residence time (s).
    pub residence_time: Option<f64>,
    /// Final velocity (m/s).
    pub final_velocity: Option<f64>,
}

/// The result of running a scene.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// The integrator's result (final state, stop reason, counters, conservation errors).
    pub run: Run,
    /// The observed granules.
    pub granules: Vec<GranuleRecord>,
    /// The trajectory samples, when `sample_dt` is given.
    pub trajectory: Option<TrajectorySampler>,
    /// Wall time of the integration (s).
    pub wall_seconds: f64,
}

impl Outcome {
    /// False when the run stopped on a failure (`step_underflow`, `step_budget`, `event_stall`)
    /// or was stopped from outside (`wall_budget`, `interrupted`).
    pub fn completed(&self) -> bool {
        !self.run.stop.is_failure()
    }
}

/// One row of a parameter table: a scene field, its flag (if it has one) and its doc comment.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Parameter {
    /// The TOML table.
    pub table: &'static str,
    /// The TOML key.
    pub key: String,
    /// The flag of `decochain run`, if the field has one.
    pub flag: Option<String>,
    /// The doc comment: meaning, unit, default, allowed range.
    pub doc: String,
}

/// Every scene field with its doc comment (the source of `--help`), for parameter tables.
pub fn parameters() -> Vec<Parameter> {
    let tables: [(&'static str, Command, bool); 4] = [
        (
            "chain",
            ChainSection::augment_args(Command::new("chain")),
            true,
        ),
        (
            "integrator",
            IntegratorSection::augment_args(Command::new("i")),
            true,
        ),
        (
            "observe",
            ObserveSection::augment_args(Command::new("o")),
            true,
        ),
        (
            "units",
            UnitsSection::augment_args(Command::new("units")),
            false,
        ),
    ];
    tables
        .into_iter()
        .flat_map(|(table, cmd, is_flag)| {
            cmd.get_arguments()
                .map(|a| Parameter {
                    table,
                    key: a.get_id().to_string(),
                    flag: a.get_long().filter(|_| is_flag).map(|l| format!("--{l}")),
                    doc: a.get_help().map(|h| h.to_string()).unwrap_or_default(),
                })
                .collect::<Vec<_>>()
        })
        .collect()
}

impl SceneFile {
    /// Parses a scene from TOML; `name` is used in error messages.
    ///
    /// # Errors
    /// [`SceneError::Toml`] with the line and key, for malformed TOML, unknown fields and
    /// values of the wrong type.
    pub fn parse(name: &str, text: &str) -> Result<SceneFile, SceneError> {
        toml::from_str(text).map_err(|e: toml::de::Error| {
            let (line, key) = e
                .span()
                .map(|s| file::locate(text, s.start))
                .unwrap_or((1, None));
            SceneError::Toml {
                scene: name.to_string(),
                line,
                key,
                message: e.message().replace('\n', " ").trim().to_string(),
            }
        })
    }

    /// An embedded scene by name.
    ///
    /// # Errors
    /// [`SceneError::Read`] for an unknown name.
    pub fn embedded(name: &str) -> Result<SceneFile, SceneError> {
        let text = embedded(name).ok_or_else(|| SceneError::Read {
            path: name.to_string(),
            reason: "no such embedded scene".to_string(),
            names: scene_names(),
        })?;
        SceneFile::parse(name, text)
    }

    /// Reads a scene from a file; a path that does not exist but names an embedded scene
    /// (`canonical`, `figure6-r0.3.toml`) reads the embedded one.
    ///
    /// # Errors
    /// [`SceneError::Read`] or [`SceneError::Toml`].
    pub fn load(path: &std::path::Path) -> Result<SceneFile, SceneError> {
        let shown = path.display().to_string();
        match std::fs::read_to_string(path) {
            Ok(text) => SceneFile::parse(&shown, &text),
            Err(e) => match path.file_name().and_then(|f| f.to_str()).and_then(embedded) {
                Some(text) if !path.exists() => SceneFile::parse(&shown, text),
                _ => Err(SceneError::Read {
                    path: shown,
                    reason: e.to_string(),
                    names: scene_names(),
                }),
            },
        }
    }

    /// Validates and decides every default.
    ///
    /// # Errors
    /// A [`SceneError`] naming the field out of range.
    pub fn resolve(self, name: &str) -> Result<Scene, SceneError> {
        resolve::resolve(name, self)
    }
}

fn scene_names() -> String {
    SCENES
        .iter()
        .chain(HARD_SCENES)
        .map(|(n, _)| *n)
        .collect::<Vec<_>>()
        .join(", ")
}

impl Scene {
    /// An embedded scene, resolved.
    ///
    /// # Errors
    /// A [`SceneError`] (an embedded scene that fails is a bug caught by the tests).
    pub fn named(name: &str) -> Result<Scene, SceneError> {
        SceneFile::embedded(name)?.resolve(name.strip_suffix(".toml").unwrap_or(name))
    }

    /// The system integrated (the chain's or the effective chain's).
    pub fn system(&self) -> &System {
        &self.simulated.system
    }
    /// The initial state (rest, touching; velocity on granule 1).
    pub fn initial(&self) -> &State {
        &self.simulated.initial
    }
    /// Kinds of the integrated granules.
    pub fn kinds(&self) -> &[Kind] {
        &self.simulated.kinds
    }
    /// Radii of the integrated granules.
    pub fn radii(&self) -> &[f64] {
        &self.simulated.radii
    }
    /// Masses of the integrated granules.
    pub fn masses(&self) -> &[f64] {
        &self.simulated.masses
    }
    /// The scales between rescaled and SI units, when physical units are given.
    pub fn scales(&self) -> Option<Scales> {
        self.units.map(|u| u.scales())
    }

    /// The observer specification of [`crate::observe`].
    pub fn observe_spec(&self) -> ObserveSpec {
        let o = &self.observation;
        let grains = match &o.grains {
            GrainsSpec::All => Selection::All,
            GrainsSpec::Large => Selection::Large,
            GrainsSpec::Small => Selection::List(
                (0..self.kinds().len())
                    .filter(|&i| self.kinds()[i] == Kind::Small)
                    .collect(),
            ),
            GrainsSpec::List(list) => Selection::List(list.iter().map(|i| i - 1).collect()),
        };
        ObserveSpec {
            grains,
            peaks: o.has(Quantity::PeakVelocity) || o.has(Quantity::PeakTime),
            arrivals: o.has(Quantity::ArrivalTime) || o.has(Quantity::ResidenceTime),
            stop_when_arrived: o.until == UntilName::ObservableKnown,
        }
    }

    /// Runs the scene.
    ///
    /// # Errors
    /// [`SceneError::Integrate`] if the integrator rejects its input (a validated scene does
    /// not); a failed run is an `Ok` whose stop reason says which failure.
    pub fn run(&self) -> Result<Outcome, SceneError> {
        self.run_observed(&mut ())
    }

    /// Runs the scene, handing every step also to `extra` (a progress display, say).
    ///
    /// # Errors
    /// As [`Scene::run`].
    pub fn run_observed(&self, extra: &mut dyn Observer) -> Result<Outcome, SceneError> {
        self.run_halted(extra, None)
    }

    /// Runs the scene as [`Scene::run_observed`] does, ending it with `interrupted` once
    /// `interrupt` is set (by a signal handler, say), and with `wall_budget` once
    /// `budgets.max_seconds` have passed since the call.
    ///
    /// # Errors
    /// As [`Scene::run`].
    pub fn run_halted(
        &self,
        extra: &mut dyn Observer,
        interrupt: Option<Arc<AtomicBool>>,
    ) -> Result<Outcome, SceneError> {
        let start = Instant::now();
        let mut settings = self.settings.clone();
        settings.halt = Halt {
            interrupt,
            // A budget beyond what an Instant can hold is no deadline.
            deadline: self
                .budgets
                .max_seconds
                .and_then(|s| Duration::try_from_secs_f64(s).ok())
                .and_then(|d| start.checked_add(d)),
        };
        let mut recorder = Recorder::new(self.kinds(), self.observe_spec())?;
        recorder.bound_rises(self.system(), self.initial());
        let grains = self.kinds().len();
        let mut sampler = self
            .observation
            .sample_dt
            .map(|dt| TrajectorySampler::new(grains, dt))
            .transpose()?;
        let run = {
            let mut watchers: Vec<&mut dyn Observer> = vec![extra];
            if let Some(s) = sampler.as_mut() {
                watchers.push(s);
            }
            let mut tee = Tee::new(vec![&mut recorder], watchers);
            integrate(self.system(), self.initial(), &settings, &mut tee)?
        };
        let wall_seconds = start.elapsed().as_secs_f64();
        let granules = recorder
            .granules(&run.state)
            .iter()
            .map(|g| self.record(g))
            .collect();
        Ok(Outcome {
            run,
            granules,
            trajectory: sampler,
            wall_seconds,
        })
    }

    fn record(&self, g: &crate::observe::Granule) -> GranuleRecord {
        let o = &self.observation;
        let keep = |q: Quantity, value: Option<f64>| value.filter(|_| o.has(q));
        let i = g.index - 1;
        let mut row = GranuleRecord {
            index: g.index,
            kind: g.kind,
            large_index: g.large_index,
            radius: self.radii()[i],
            mass: self.masses()[i],
            peak_velocity: keep(Quantity::PeakVelocity, Some(g.peak_velocity)),
            peak_time: keep(Quantity::PeakTime, g.peak_time),
            arrival_time: keep(Quantity::ArrivalTime, g.arrival_time),
            residence_time: keep(Quantity::ResidenceTime, g.residence_time),
            final_velocity: keep(Quantity::FinalVelocity, Some(g.final_velocity)),
            si: None,
        };
        row.si = self.scales().map(|s| GranuleSi {
            radius: s.physical_radius(row.radius),
            mass: s.physical_mass(row.mass),
            peak_velocity: row.peak_velocity.map(|v| s.physical_velocity(v)),
            peak_time: row.peak_time.map(|t| s.physical_time(t)),
            arrival_time: row.arrival_time.map(|t| s.physical_time(t)),
            residence_time: row.residence_time.map(|t| s.physical_time(t)),
            final_velocity: row.final_velocity.map(|v| s.physical_velocity(v)),
        });
        row
    }
}
