//! `decochain bench`: speed against error, measured in one run on one machine, written to
//! `DIR/performance.md` (whose template, `performance.md` beside this file, says what each
//! section measures) with SVG figures and their CSV in `DIR/figures/perf-*`. It measures and
//! writes, nothing else: what the tests check lives in the library ([`crate::hard_cases`],
//! [`crate::work_precision`]), and nothing is asserted about speed in tests.
//!
//! Each section has a wall-time budget ([`SECTION_BUDGETS`]), met by repeating less, not by
//! measuring less: a point is timed at most [`REPETITIONS`] times, and stops before its runs
//! would take [`REPEAT_SECONDS`] together, so a long run is timed once.

pub mod duel;
#[cfg(feature = "gsl")]
pub mod gsl;
pub mod hard;
pub mod markdown;
pub mod order;
pub mod peers;
pub mod precision;
pub mod scaling;

use serde::Serialize;
use std::fs;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Repetitions of a timed point at most.
pub const REPETITIONS: usize = 5;
/// The same with `--quick`.
pub const QUICK_REPETITIONS: usize = 3;
/// The repetitions of one point stop before they take longer than this together (s); the
/// first run is always made.
pub const REPEAT_SECONDS: f64 = 1.0;
/// The same with `--quick`.
pub const QUICK_REPEAT_SECONDS: f64 = 0.3;

/// The sections and their wall-time budgets (s), in the order they run: full, `--quick`.
pub const SECTION_BUDGETS: [(&str, f64, f64); 4] = [
    (
        "work-precision (canonical, run canonical, hard case r = 0.05)",
        180.0,
        30.0,
    ),
    ("hard cases", 180.0, 25.0),
    ("scaling with chain length", 180.0, 30.0),
    ("the rest (effective order, figures, writing)", 60.0, 5.0),
];

/// The wall time a section took against its budget.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SectionTime {
    pub section: String,
    pub budget_seconds: f64,
    pub wall_seconds: f64,
}

/// Errors of `bench`.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    #[error(transparent)]
    WorkPrecision(#[from] crate::work_precision::WorkPrecisionError),
    #[error(transparent)]
    Integrate(#[from] crate::integrate::IntegrateError),
    #[error(transparent)]
    Chain(#[from] crate::chain::ChainError),
    #[error(transparent)]
    System(#[from] crate::integrate::SystemError),
    #[error(transparent)]
    Scene(#[from] crate::scene::SceneError),
    #[error(transparent)]
    HardCase(#[from] crate::hard_cases::HardCaseError),
    #[error(transparent)]
    Plot(#[from] crate::report::plot::PlotError),
    #[error(transparent)]
    Output(#[from] crate::output::OutputError),
    /// A scaling child process failed.
    #[error("bench: scale point N = {large}, {method}: {reason}")]
    Child {
        large: usize,
        method: String,
        reason: String,
    },
    /// A directory could not be made or a file moved.
    #[error("bench: {path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A run that the bench relies on (a reference) did not complete.
    #[error("bench: {what}: the run failed ({stop})")]
    RunFailed { what: String, stop: &'static str },
}

/// Median, min and max of repeated wall times.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Timing {
    /// Median (the mean of the two middle values for an even count).
    pub median: f64,
    pub min: f64,
    pub max: f64,
    pub repetitions: usize,
}

impl Timing {
    /// No usable timing of `repetitions` runs (a sample was not finite).
    pub fn none(repetitions: usize) -> Timing {
        Timing {
            median: f64::NAN,
            min: f64::NAN,
            max: f64::NAN,
            repetitions,
        }
    }

    /// The timing of `samples`; `None` when empty or a sample is not finite.
    pub fn of(samples: &[f64]) -> Option<Timing> {
        if samples.is_empty() || samples.iter().any(|s| !s.is_finite()) {
            return None;
        }
        let (min, max) = range(samples);
        Some(Timing {
            median: crate::numerics::median(samples),
            min,
            max,
            repetitions: samples.len(),
        })
    }
}

/// The smallest and the largest of `values` (infinite for none).
pub fn range(values: &[f64]) -> (f64, f64) {
    values
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        })
}

/// Runs `f` at most [`BenchOptions::repetitions`] times (at least once), timing each run,
/// and stops before the runs would take [`BenchOptions::repeat_seconds`] together (the next
/// run is expected to take as long as the last); returns the timing and the last result.
pub fn timed<T>(options: &BenchOptions, f: impl FnMut() -> T) -> (Timing, T) {
    timed_within(options.repetitions(), options.repeat_seconds(), f)
}

/// [`timed`] with its two limits given.
pub fn timed_within<T>(repetitions: usize, seconds: f64, f: impl FnMut() -> T) -> (Timing, T) {
    let (samples, out) = samples_within(repetitions, seconds, f);
    let timing = Timing::of(&samples).unwrap_or(Timing::none(samples.len()));
    (timing, out)
}

/// The wall times of the runs [`timed_within`] makes, and the last result.
pub fn samples_within<T>(
    repetitions: usize,
    seconds: f64,
    mut f: impl FnMut() -> T,
) -> (Vec<f64>, T) {
    let mut samples = Vec::new();
    loop {
        let start = Instant::now();
        let out = f();
        samples.push(start.elapsed().as_secs_f64());
        let spent: f64 = samples.iter().sum();
        if samples.len() >= repetitions || spent + samples[samples.len() - 1] > seconds {
            return (samples, out);
        }
    }
}

/// One row of `bench --json` (DESIGN.md section 6); `None` is `null`.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct Row {
    /// The scene (`canonical`, `hard-r0.05`, `scaling-N1000`, ...).
    pub scene: String,
    /// The method key (`ours-dop853`, `verlet`, `ode_solvers-dop853`, ...).
    pub method: String,
    /// The setting (`rtol=1e-10`, `dt=1e-4`).
    pub setting: String,
    /// Max absolute velocity error against the scene's reference.
    pub error: Option<f64>,
    /// Relative energy error at the end.
    pub energy_error: Option<f64>,
    /// Median wall time (s).
    pub wall_seconds: Option<f64>,
    /// Fastest repetition (s).
    pub wall_seconds_min: Option<f64>,
    /// Slowest repetition (s).
    pub wall_seconds_max: Option<f64>,
    /// Repetitions timed.
    pub repetitions: usize,
    /// Right-hand-side evaluations (as each method counts them).
    pub rhs_evals: Option<u64>,
    pub steps: Option<u64>,
    pub grains: usize,
    /// Peak resident set of the process that ran it (scaling points only).
    pub peak_rss_bytes: Option<u64>,
    /// What the table shows beyond the JSON contract.
    #[serde(skip)]
    pub extra: Extra,
}

/// Per-row details that are not part of the JSON contract.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Extra {
    /// The legend name of the method.
    pub method_name: String,
    /// The ladder parameter of the row (rtol, or dt for Verlet), where there is one.
    pub parameter: Option<f64>,
    /// Integrated grains summed over RHS evaluations (ours only).
    pub grain_stage_updates: Option<u64>,
    /// Why a run did not reach its end (budget, crate error), if it did not.
    pub stopped: Option<String>,
}

impl Row {
    /// A row with a timing and no measurement yet.
    pub fn timed(scene: &str, method: &str, setting: String, grains: usize, t: Timing) -> Row {
        Row {
            scene: scene.to_string(),
            method: method.to_string(),
            setting,
            wall_seconds: Some(t.median),
            wall_seconds_min: Some(t.min),
            wall_seconds_max: Some(t.max),
            repetitions: t.repetitions,
            grains,
            ..Row::default()
        }
    }

    /// The timed row of `method` (legend name `name`) at ladder parameter `p`: `rtol=p`, or
    /// `dt=p` for Verlet.
    pub fn rung(
        scene: &str,
        (method, name): (&str, &str),
        p: f64,
        grains: usize,
        t: Timing,
    ) -> Row {
        let verlet = method == precision::variant_key(crate::work_precision::Variant::Verlet);
        let setting = format!("{}={p:e}", if verlet { "dt" } else { "rtol" });
        let mut row = Row::timed(scene, method, setting, grains, t);
        row.extra.method_name = name.to_string();
        row.extra.parameter = Some(p);
        row
    }

    /// This row with the counters of one of our runs.
    pub fn counted(mut self, c: &crate::integrate::Counters) -> Row {
        self.rhs_evals = Some(c.rhs_evals);
        self.steps = Some(c.steps);
        self.extra.grain_stage_updates = Some(c.grain_stage_updates);
        self
    }
}

/// Everything `bench --json` writes: `{ "rows": [...], "hard_cases": [...],
/// "effective_order": [...], "sections": [...], "duels": [...] }`. The rows keep the contract
/// of DESIGN.md section 6 (the hard cases among them as scenes `hard-<name>`); the other keys
/// hold what the rows cannot (momentum errors, the no-missed-event check, the fitted orders,
/// each section's wall time against its budget, the goals' interleaved timings).
///
/// # Errors
/// Not expected (every field serializes); a serde error otherwise.
pub fn measured_json(m: &Measured) -> Result<String, crate::output::OutputError> {
    #[derive(Serialize)]
    struct Doc<'a> {
        rows: &'a [Row],
        hard_cases: &'a [hard::TimedCase],
        effective_order: &'a [order::EffectiveOrder],
        sections: &'a [SectionTime],
        duels: &'a [duel::Duel],
    }
    pretty(&Doc {
        rows: &m.rows(),
        hard_cases: &m.hard_cases,
        effective_order: &m.orders,
        sections: &m.sections,
        duels: &m.canonical.duels,
    })
}

/// `doc` as pretty-printed JSON text ending with a newline.
fn pretty(doc: &impl Serialize) -> Result<String, crate::output::OutputError> {
    serde_json::to_string_pretty(doc)
        .map(|t| t + "\n")
        .map_err(|source| crate::output::OutputError::Json {
            what: "json",
            source,
        })
}

/// Options of `decochain bench`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BenchOptions {
    /// Fewer rungs, fewer repetitions, smaller budgets, N up to 10^4.
    pub quick: bool,
    /// Output directory (`reports/` by default).
    pub out: PathBuf,
    /// Where to write the JSON rows, if anywhere.
    pub json: Option<PathBuf>,
}

impl BenchOptions {
    /// Repetitions per point at most.
    pub fn repetitions(&self) -> usize {
        pick(self.quick, REPETITIONS, QUICK_REPETITIONS)
    }
    /// The wall time the repetitions of one point may take together (s).
    pub fn repeat_seconds(&self) -> f64 {
        pick(self.quick, REPEAT_SECONDS, QUICK_REPEAT_SECONDS)
    }
}

/// `full`, or `quick` in a `--quick` run.
pub fn pick<T>(quick_run: bool, full: T, quick: T) -> T {
    if quick_run {
        quick
    } else {
        full
    }
}

/// Everything measured.
#[derive(Debug, Clone)]
pub struct Measured {
    /// Canonical work-precision rows (the bare integrator, `run canonical`, Verlet, peers).
    pub canonical: precision::SceneResult,
    /// Hard case r = 0.05.
    pub hard: precision::SceneResult,
    pub scaling: scaling::ScalingResult,
    pub hard_cases: Vec<hard::TimedCase>,
    /// The effective orders on the canonical ladder.
    pub orders: Vec<order::EffectiveOrder>,
    /// Each section's wall time against its budget, in the order they ran.
    pub sections: Vec<SectionTime>,
    /// Wall time of the whole bench (s).
    pub wall_seconds: f64,
}

impl Measured {
    /// Every row, in table order.
    pub fn rows(&self) -> Vec<Row> {
        let mut rows = self.canonical.rows.clone();
        rows.extend(self.hard.rows.iter().cloned());
        rows.extend(self.scaling.rows.iter().cloned());
        rows.extend(self.hard_cases.iter().map(hard::TimedCase::row));
        rows
    }
}

/// What was written.
#[derive(Debug, Clone)]
pub struct BenchSummary {
    /// Files written, relative to the output folder (and the JSON path).
    pub files: Vec<String>,
    /// Headline lines for the terminal.
    pub headline: Vec<String>,
    /// Wall time (s).
    pub wall_seconds: f64,
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> BenchError + '_ {
    move |source| BenchError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Measures everything and writes `performance.md`, its figures and (with `json`) the rows.
///
/// # Errors
/// [`BenchError`]; files are written only after every measurement succeeded, each atomically.
pub fn run(options: &BenchOptions) -> Result<BenchSummary, BenchError> {
    let start = Instant::now();
    let mut sections = Vec::new();
    let mut section = |i: usize, started: Instant| {
        let (name, full, quick) = SECTION_BUDGETS[i];
        sections.push(SectionTime {
            section: name.to_string(),
            budget_seconds: pick(options.quick, full, quick),
            wall_seconds: started.elapsed().as_secs_f64(),
        });
        eprintln!("bench: {name}: {:.1} s", started.elapsed().as_secs_f64());
    };
    let t = Instant::now();
    eprintln!("bench: canonical work-precision");
    let canonical = precision::canonical(options)?;
    eprintln!("bench: hard case r = 0.05");
    let hard = precision::hard_case(options)?;
    section(0, t);
    let t = Instant::now();
    eprintln!("bench: hard cases at rtol 1e-12");
    let hard_cases = hard::measure(options)?;
    section(1, t);
    let t = Instant::now();
    eprintln!("bench: scaling (one process per point)");
    let scaling = scaling::measure(options)?;
    section(2, t);
    let t = Instant::now();
    let orders = order::effective_orders(&canonical.rows);
    let mut measured = Measured {
        canonical,
        hard,
        scaling,
        hard_cases,
        orders,
        sections: Vec::new(),
        wall_seconds: 0.0,
    };
    // The last section's time includes rendering the figures; the writing after it is not
    // counted in any section.
    let _ = markdown::figures(&measured);
    section(3, t);
    measured.sections = sections;
    measured.wall_seconds = start.elapsed().as_secs_f64();
    write(options, &measured)
}

/// Writes what `measured` holds (figures first, then `performance.md`, then the JSON).
///
/// # Errors
/// [`BenchError`] for a figure or a write.
pub fn write(options: &BenchOptions, measured: &Measured) -> Result<BenchSummary, BenchError> {
    let figures = markdown::figures(measured);
    let mut rendered = Vec::new();
    for f in &figures {
        rendered.push((f.label.clone(), f.svg()?, f.csv()));
    }
    let machine = markdown::Machine::this();
    let md = markdown::render(measured, options, &machine, &figures);
    let dir = options.out.join("figures");
    fs::create_dir_all(&dir).map_err(io_err(&dir))?;
    let mut files = Vec::new();
    for (label, svg, csv) in &rendered {
        crate::output::write_atomic("out", &dir.join(format!("{label}.svg")), svg)?;
        crate::output::write_atomic("out", &dir.join(format!("{label}.csv")), csv)?;
        files.push(format!("figures/{label}.svg"));
        files.push(format!("figures/{label}.csv"));
    }
    crate::output::write_atomic("out", &options.out.join("performance.md"), &md)?;
    files.push("performance.md".into());
    if let Some(path) = &options.json {
        crate::output::write_atomic("json", path, &measured_json(measured)?)?;
        files.push(path.display().to_string());
    }
    Ok(BenchSummary {
        files,
        headline: markdown::headline(measured),
        wall_seconds: measured.wall_seconds,
    })
}
