//! What `decochain run` writes: the JSON of DESIGN.md section 6, the granules CSV, the
//! trajectory CSV, and the atomic write they all go through.

use crate::scene::{GranuleRecord, Outcome, Scene};
use crate::units::{PhysicalUnits, Scales};
use serde::Serialize;
use std::fs;
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use thiserror::Error;

/// A failed write. Nothing is left at the target (nor a temporary file beside it).
#[derive(Debug, Error)]
pub enum OutputError {
    #[error("{what}: cannot write {path}: {source}")]
    Write {
        what: &'static str,
        path: PathBuf,
        source: io::Error,
    },
    #[error("{what}: cannot serialize: {source}")]
    Json {
        what: &'static str,
        source: serde_json::Error,
    },
}

/// The `chain` object of the run JSON.
#[derive(Debug, Clone, Serialize)]
pub struct ChainJson {
    /// `monodisperse`, `three-grain`, `decorated`, `tapered` or `custom`.
    pub kind: &'static str,
    /// Number of large granules.
    pub large: usize,
    /// Small radius (null for monodisperse and custom chains).
    pub small_radius: Option<f64>,
    /// Taper S (null unless tapered).
    pub taper: Option<f64>,
    /// Exponent n.
    pub exponent: f64,
    /// Number of granules of the chain (an effective run integrates `large` of them).
    pub granules: usize,
    /// The recipe of a decorated chain beyond the paper's (small granules per gap, their
    /// sizes, the pattern), enough to build the same chain again; absent for the others.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub decoration: Option<crate::chain::Decoration>,
    /// Physical units and scales, when the scene gives them.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub units: Option<UnitsJson>,
}

/// Physical inputs and the scales of Sec. II (SI).
#[derive(Debug, Clone, Serialize)]
pub struct UnitsJson {
    /// The inputs (m, kg/m^3, Pa, -, m/s).
    #[serde(flatten)]
    pub input: PhysicalUnits,
    /// The scales: a rescaled value times its scale is the SI value.
    pub scales: Scales,
}

/// The run JSON (DESIGN.md section 6), plus `scene`, `until`, `grain_stage_updates` and, with
/// physical units, `t_end_si` (s).
#[derive(Debug, Clone, Serialize)]
pub struct RunJson<'a> {
    /// The crate version.
    pub version: &'static str,
    /// The scene's name.
    pub scene: &'a str,
    /// The chain.
    pub chain: ChainJson,
    /// Whether the effective chain was simulated.
    pub effective: bool,
    /// `dop853` or `verlet`.
    pub method: &'static str,
    /// Relative tolerance (null for verlet).
    pub rtol: Option<f64>,
    /// Absolute tolerance (null for verlet).
    pub atol: Option<f64>,
    /// Fixed step (null for dop853).
    pub dt: Option<f64>,
    /// Whether clusters advanced with their own step sizes (`[integrator] clusters`).
    pub clusters: bool,
    /// The stop asked for.
    pub until: &'static str,
    /// The time the run ended (rescaled).
    pub t_end: f64,
    /// The same in seconds, with physical units.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub t_end_si: Option<f64>,
    /// Why it stopped.
    pub stop_reason: &'static str,
    /// False when the stop reason is a failure.
    pub completed: bool,
    /// Relative total-energy error at the end.
    pub energy_error: f64,
    /// Total-momentum error at the end.
    pub momentum_error: f64,
    /// Accepted steps.
    pub steps: u64,
    /// Rejected step attempts.
    pub rejected_steps: u64,
    /// Step attempts cut back at a contact event and retaken.
    pub retakes: u64,
    /// Right-hand-side evaluations.
    pub rhs_evals: u64,
    /// Contact events.
    pub events: u64,
    /// Integrated grains summed over right-hand-side evaluations.
    pub grain_stage_updates: u64,
    /// Wall time of the integration (s).
    pub wall_seconds: f64,
    /// The observed granules.
    pub granules: &'a [GranuleRecord],
}

fn until_name(scene: &Scene) -> &'static str {
    use crate::scene::UntilName::*;
    match scene.observation.until {
        Time => "time",
        LastContactOpened => "last_contact_opened",
        Disintegrated => "disintegrated",
        ObservableKnown => "observable_known",
    }
}

fn chain_json(scene: &Scene) -> ChainJson {
    use crate::chain::Recipe;
    let chain = &scene.chain;
    let (small_radius, taper) = match chain.recipe() {
        Recipe::ThreeGrain { small_radius } | Recipe::Decorated { small_radius, .. } => {
            (Some(*small_radius), None)
        }
        Recipe::Tapered {
            small_radius,
            taper,
            ..
        } => (Some(*small_radius), Some(*taper)),
        Recipe::Decoration(d) => match d.sizes {
            crate::chain::SmallSizes::One { radius } => (Some(radius), None),
            _ => (None, None),
        },
        Recipe::Monodisperse { .. } | Recipe::Custom => (None, None),
    };
    ChainJson {
        kind: scene.kind.name(),
        large: chain.large_indices().len(),
        small_radius,
        taper,
        exponent: chain.exponent(),
        granules: chain.len(),
        decoration: match chain.recipe() {
            Recipe::Decoration(d) => Some(d.clone()),
            _ => None,
        },
        units: scene.units.map(|u| UnitsJson {
            input: u,
            scales: u.scales(),
        }),
    }
}

impl<'a> RunJson<'a> {
    /// The JSON of a run of `scene`.
    pub fn new(scene: &'a Scene, outcome: &'a Outcome) -> RunJson<'a> {
        let s = &scene.settings;
        let c = outcome.run.counters;
        RunJson {
            version: env!("CARGO_PKG_VERSION"),
            scene: &scene.name,
            chain: chain_json(scene),
            effective: scene.effective.is_some(),
            method: s.method.name(),
            rtol: s.method.rtol(),
            atol: s.method.atol(),
            dt: s.method.dt(),
            clusters: s.clusters,
            until: until_name(scene),
            t_end: outcome.run.state.t,
            t_end_si: scene
                .scales()
                .map(|sc| sc.physical_time(outcome.run.state.t)),
            stop_reason: outcome.run.stop.name(),
            completed: outcome.completed(),
            energy_error: outcome.run.energy_error,
            momentum_error: outcome.run.momentum_error,
            steps: c.steps,
            rejected_steps: c.rejected_steps,
            retakes: c.retakes,
            rhs_evals: c.rhs_evals,
            events: c.events,
            grain_stage_updates: c.grain_stage_updates,
            wall_seconds: outcome.wall_seconds,
            granules: &outcome.granules,
        }
    }

    /// Pretty-printed JSON text, ending with a newline.
    ///
    /// # Errors
    /// [`OutputError::Json`] (not expected: every field serializes).
    pub fn to_text(&self) -> Result<String, OutputError> {
        serde_json::to_string_pretty(self)
            .map(|t| t + "\n")
            .map_err(|source| OutputError::Json {
                what: "json",
                source,
            })
    }
}

/// The granules CSV columns: the JSON field names.
pub const GRANULE_COLUMNS: [&str; 10] = [
    "index",
    "kind",
    "large_index",
    "radius",
    "mass",
    "peak_velocity",
    "peak_time",
    "arrival_time",
    "residence_time",
    "final_velocity",
];

fn field<T: ToString>(x: Option<T>) -> String {
    x.map(|v| v.to_string()).unwrap_or_default()
}

/// The granules table as CSV: header [`GRANULE_COLUMNS`], one row per granule, `null` as an
/// empty field, numbers in the shortest form that reads back exactly.
pub fn granules_csv(rows: &[GranuleRecord]) -> String {
    let mut text = GRANULE_COLUMNS.join(",") + "\n";
    for g in rows {
        let cells = [
            g.index.to_string(),
            g.kind.name().to_string(),
            field(g.large_index),
            g.radius.to_string(),
            g.mass.to_string(),
            field(g.peak_velocity),
            field(g.peak_time),
            field(g.arrival_time),
            field(g.residence_time),
            field(g.final_velocity),
        ];
        text += &cells.join(",");
        text.push('\n');
    }
    text
}

static TEMP_COUNTER: AtomicU64 = AtomicU64::new(0);

/// The temporary file beside `target` that [`write_atomic`] writes first.
fn temporary_beside(target: &Path) -> PathBuf {
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "output".to_string());
    let unique = TEMP_COUNTER.fetch_add(1, Ordering::Relaxed);
    target.with_file_name(format!(".{name}.{}.{unique}.tmp", std::process::id()))
}

/// Writes `text` to `target` atomically: into a temporary file beside it, flushed to disk, then
/// renamed over it. On error the temporary file is removed and `target` is untouched.
///
/// # Errors
/// [`OutputError::Write`] naming `what` (the flag) and the path.
pub fn write_atomic(what: &'static str, target: &Path, text: &str) -> Result<(), OutputError> {
    let temp = temporary_beside(target);
    let result = (|| {
        let mut f = fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&temp)?;
        f.write_all(text.as_bytes())?;
        f.sync_all()?;
        fs::rename(&temp, target)
    })();
    result.map_err(|source| {
        let _ = fs::remove_file(&temp);
        OutputError::Write {
            what,
            path: target.to_path_buf(),
            source,
        }
    })
}
