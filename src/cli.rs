//! The command-line tool `decochain` (DESIGN.md section 6).
//!
//! Exit status: 0 success, 1 a run (or check) failed, 2 bad input. Bad input is reported as
//! one line on stderr naming the field and the allowed range, before any output is written.

use crate::integrate::{Flow, Observer, Segment, StopReason, Until};
use crate::output::{self, OutputError, RunJson};
use crate::scene::{Outcome, Overrides, Scene, SceneError, SceneFile};
use clap::error::{ContextKind, ContextValue, ErrorKind};
use clap::{Args, CommandFactory, Parser, Subcommand};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::ffi::OsString;
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};
use std::time::{Duration, Instant};
use thiserror::Error;

mod verify;

/// The command line.
#[derive(Debug, Parser)]
#[command(
    name = "decochain",
    version,
    about = "Verification harness for 'Pulse propagation in decorated granular chains: An \
             analytical approach'"
)]
pub struct Cli {
    /// The command.
    #[command(subcommand)]
    pub command: Command,
}

/// The commands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Integrate one scene and report what it observes.
    Run(Box<RunArgs>),
    /// Check every claim of the paper: exit 0 when each measures the verdict recorded in
    /// verification/verdicts.toml; the expectations of verification/claims.toml are shown beside.
    Verify(VerifyArgs),
    /// Regenerate REPORT.md and its figures (SVG + CSV) in --out (default reports/).
    Report(ReportArgs),
    /// Time the integrator against its peers: DIR/performance.md and DIR/figures/perf-*.
    Bench(BenchArgs),
    /// Take a scene to LAMMPS: export it, run LAMMPS, compare its dumps with ours.
    #[command(subcommand)]
    Lammps(LammpsCommand),
    /// One scaling point of `bench`, in its own process (internal).
    #[command(name = "bench-scale-point", hide = true)]
    BenchScalePoint(BenchScalePointArgs),
}

/// `decochain run`.
#[derive(Debug, Args)]
#[command(after_long_help = RUN_AFTER_HELP)]
pub struct RunArgs {
    /// Scene file (TOML), or the name of an embedded scene (canonical, three-grain,
    /// figure6-r0.3, ...). Without it: the canonical scene when --chain is absent, otherwise a
    /// scene made of the flags and the defaults below. Flags override the scene's values.
    #[arg(value_name = "SCENE.toml")]
    pub scene: Option<PathBuf>,
    /// Scene fields given as flags.
    #[command(flatten)]
    pub overrides: Overrides,
    /// Write the run JSON (DESIGN.md section 6) to FILE ('-': standard output).
    #[arg(long, value_name = "FILE", help_heading = "Output")]
    pub json: Option<PathBuf>,
    /// Write the granules table as CSV (the JSON field names as header) to FILE.
    #[arg(long, value_name = "FILE", help_heading = "Output")]
    pub csv: Option<PathBuf>,
    /// Write t, x_1..x_N, v_1..v_N every --sample-dt (on the dense output) as CSV to FILE.
    #[arg(long, value_name = "FILE", help_heading = "Output")]
    pub trajectory: Option<PathBuf>,
    /// Without a terminal on stderr: print a progress line (simulated time, steps, wall time)
    /// on stderr every S seconds (default 10), so that a batch job's log shows the run is alive.
    /// On a terminal a progress bar is shown anyway.
    #[arg(
        long,
        value_name = "S",
        num_args = 0..=1,
        default_missing_value = "10",
        help_heading = "Output"
    )]
    pub progress: Option<f64>,
}

const RUN_AFTER_HELP: &str = "\
Scene files have the tables [chain], [integrator], [observe] and [units] (physical units,
TOML only: radius, density, youngs_modulus, poisson_ratio, impact_velocity); their keys are
the flags above with '_' for '-' (--chain is [chain] kind). Unknown keys are errors. Where a
flag changes the chain kind (or the method), the scene's values that do not apply to the new
kind are dropped; a flag that does not apply is an error.

Before the run, lower bounds of its steps and memory are computed from the scene; a run whose
bound exceeds --max-steps or --max-memory is refused (README: 'When a run cannot finish').

Exit status: 0 success, 1 the run failed (step_underflow, step_budget, event_stall,
wall_budget; the outputs are still written, with completed = false), 2 bad input or a run
refused by its budgets (one line on stderr, nothing written), 130 interrupted by SIGINT or
SIGTERM (the outputs are written with stop_reason interrupted, completed = false).";

/// `decochain lammps ...`.
#[derive(Debug, Subcommand)]
pub enum LammpsCommand {
    /// Write DIR/in.lammps, DIR/data.lammps and DIR/scene.toml: the scene on LAMMPS's
    /// gran/hertz/history with velocity Verlet at --dt (n = 5/2 only), dumping every granule
    /// every --sample-dt (default 0.01, larger when the dump would exceed 50 MB).
    Export(Box<LammpsExportArgs>),
    /// Run `lmp -in in.lammps` in each DIR (under `mpirun -np RANKS` for RANKS > 1).
    Run(LammpsRunArgs),
    /// Compare the dumps of LAMMPS runs of one scene (any dt) with our integrator.
    Compare(LammpsCompareArgs),
    /// Export the canonical scene at dt 2e-4, 1e-4 and 5e-5, run LAMMPS, and write
    /// OUT/lammps.md with its figure.
    Report(LammpsReportArgs),
}

/// `decochain lammps export`.
#[derive(Debug, Args)]
pub struct LammpsExportArgs {
    /// Scene file (TOML) or embedded scene name, as for `run`.
    #[arg(value_name = "SCENE.toml")]
    pub scene: Option<PathBuf>,
    /// Scene fields given as flags, as for `run`; --dt is LAMMPS's time step (rescaled time,
    /// required unless the scene gives one), --sample-dt the time between dumped samples.
    #[command(flatten)]
    pub overrides: Overrides,
    /// The directory to write into (created if missing).
    #[arg(long, value_name = "DIR", help_heading = "Output")]
    pub out: PathBuf,
}

/// `decochain lammps run`.
#[derive(Debug, Args)]
pub struct LammpsRunArgs {
    /// Directories written by `lammps export`.
    #[arg(value_name = "DIR", required = true)]
    pub dirs: Vec<PathBuf>,
    /// MPI ranks (1: plain `lmp`).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u16).range(1..))]
    pub ranks: u16,
}

/// `decochain lammps compare`.
#[derive(Debug, Args)]
pub struct LammpsCompareArgs {
    /// Directories of LAMMPS runs of one scene (written by `lammps export`, run by LAMMPS).
    #[arg(value_name = "DIR", required = true)]
    pub dirs: Vec<PathBuf>,
    /// Write the comparison as JSON to FILE ('-': standard output).
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Write DIR/lammps.md and DIR/lammps/lammps.{svg,csv}.
    #[arg(long, value_name = "DIR")]
    pub report: Option<PathBuf>,
}

/// `decochain lammps report`.
#[derive(Debug, Args)]
pub struct LammpsReportArgs {
    /// Output directory of lammps.md and lammps/lammps.*.
    #[arg(long, value_name = "DIR", default_value = "reports")]
    pub out: PathBuf,
}

/// `decochain verify`.
#[derive(Debug, Args)]
pub struct VerifyArgs {
    /// Fewer points on curves no verdict depends on.
    #[arg(long)]
    pub quick: bool,
    /// Write the claims JSON to FILE.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Only these claims (ids, comma-separated; default: every claim). Not with --record,
    /// which names its own claims.
    #[arg(
        long,
        value_name = "ID,...",
        value_delimiter = ',',
        conflicts_with = "record"
    )]
    pub claim: Vec<String>,
    /// The recorded verdicts to compare with (default: verification/verdicts.toml as built
    /// in); with --record, the file rewritten (default: verification/verdicts.toml).
    #[arg(long, value_name = "FILE")]
    pub recorded: Option<PathBuf>,
    /// Measure these claims (ids, comma-separated, or `all`) and record the verdicts they
    /// measure, with --reason, in the recorded verdicts: the only way a recorded verdict changes.
    #[arg(
        long,
        value_name = "ID,...|all",
        value_delimiter = ',',
        requires = "reason"
    )]
    pub record: Vec<String>,
    /// Why the verdicts of --record are recorded (stored beside them).
    #[arg(long, value_name = "TEXT", requires = "record")]
    pub reason: Option<String>,
}

/// `decochain report`.
#[derive(Debug, Args)]
pub struct ReportArgs {
    /// Fewer points on curves no verdict depends on.
    #[arg(long)]
    pub quick: bool,
    /// Output directory.
    #[arg(long, value_name = "DIR", default_value = "reports")]
    pub out: PathBuf,
}

/// `decochain bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Fewer rungs, at most 3 repetitions instead of 5, smaller budgets, N up to 10^4.
    #[arg(long)]
    pub quick: bool,
    /// Write the rows as JSON (DESIGN.md section 6) to FILE.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Output directory of performance.md and figures/perf-*.
    #[arg(long, value_name = "DIR", default_value = "reports")]
    pub out: PathBuf,
}

/// `decochain bench-scale-point` (internal: one scaling point of `bench`).
#[derive(Debug, Args)]
pub struct BenchScalePointArgs {
    /// Large granules.
    #[arg(long)]
    pub large: usize,
    /// Method key.
    #[arg(long)]
    pub method: String,
    /// End time (peers).
    #[arg(long)]
    pub t_end: Option<f64>,
    /// Tolerance (rtol = atol).
    #[arg(long, default_value_t = crate::bench::scaling::SCALING_RTOL)]
    pub rtol: f64,
    /// Repetitions.
    #[arg(long, default_value_t = 1)]
    pub repetitions: usize,
    /// Wall-time budget (s).
    #[arg(long, default_value_t = 60.0)]
    pub budget_seconds: f64,
    /// The repetitions stop before they take longer than this together (s).
    #[arg(long, default_value_t = 1.0)]
    pub repeat_seconds: f64,
}

/// Why a command did not succeed, with its exit status.
#[derive(Debug, Error)]
pub enum CliError {
    #[error("{0}")]
    Usage(String),
    #[error(transparent)]
    Scene(#[from] SceneError),
    #[error("{what}: {path}: {reason}, allowed: a file in an existing directory")]
    OutputPath {
        what: &'static str,
        path: PathBuf,
        reason: &'static str,
    },
    #[error("sample-dt: --trajectory needs --sample-dt (or sample_dt in the scene), allowed: finite and > 0")]
    TrajectoryWithoutSampleDt,
    #[error("{0} (written: what was reached)")]
    RunFailed(String),
    #[error("{0} (written: what was reached)")]
    Interrupted(String),
    #[error("progress: {value}, allowed: finite and > 0 (seconds between lines)")]
    ProgressPeriod { value: f64 },
    #[error(transparent)]
    Output(#[from] OutputError),
    #[error("out: {0}: exists and is not a directory, allowed: a directory (created if missing)")]
    OutNotDirectory(PathBuf),
    #[error("report failed: {0}")]
    Report(#[from] crate::report::ReportError),
    #[error("bench failed: {0}")]
    Bench(#[from] crate::bench::BenchError),
    #[error("verify: {0}")]
    Claims(#[from] crate::claims::ClaimError),
    #[error("json: {0}")]
    Json(String),
    #[error("verify: {0}")]
    Unrecorded(String),
    #[error("{field}: {value}: {reason}, allowed: {allowed}")]
    VerifyInput {
        field: &'static str,
        value: String,
        reason: String,
        allowed: String,
    },
    #[error(transparent)]
    Lammps(#[from] crate::lammps::LammpsError),
}

impl CliError {
    /// The exit status: 1 for a failed run or a failed write after it, 2 for bad input, 130
    /// (128 + SIGINT, as shells report it) for an interrupted run.
    pub fn status(&self) -> u8 {
        match self {
            CliError::Interrupted(_) => INTERRUPTED_STATUS,
            CliError::RunFailed(_)
            | CliError::Output(_)
            | CliError::Report(_)
            | CliError::Unrecorded(_)
            | CliError::Claims(_)
            | CliError::Json(_)
            | CliError::Bench(_) => 1,
            CliError::Lammps(e) if !e.is_bad_input() => 1,
            _ => 2,
        }
    }
}

/// Exit status of an interrupted command: 128 + SIGINT, as shells report it.
pub const INTERRUPTED_STATUS: u8 = 130;

/// The flag the SIGINT/SIGTERM handler of `run` sets; `None` when no handler could be installed
/// (another one already is: then the signals keep their default action). The run stops at its
/// next step attempt and writes its outputs; a second signal, for a user who will not wait for
/// that, ends the process at once with [`INTERRUPTED_STATUS`] (outputs not written).
fn interrupt_flag() -> Option<Arc<AtomicBool>> {
    static FLAG: OnceLock<Option<Arc<AtomicBool>>> = OnceLock::new();
    FLAG.get_or_init(|| {
        let flag = Arc::new(AtomicBool::new(false));
        let set = flag.clone();
        ctrlc::set_handler(move || {
            if set.swap(true, Ordering::Relaxed) {
                eprintln!("decochain: interrupted twice: stopped without writing the outputs");
                std::process::exit(i32::from(INTERRUPTED_STATUS));
            }
        })
        .ok()
        .map(|()| flag)
    })
    .clone()
}

/// For `report` and `bench`, whose outputs are replaced only once everything is computed: on
/// SIGINT or SIGTERM, says on stderr that the old outputs in `out` were kept, removes the
/// report's staging folder and exits with [`INTERRUPTED_STATUS`].
fn keep_old_outputs_on_interrupt(command: &'static str, out: &Path) {
    let out = out.to_path_buf();
    // Without a handler (one is installed already) the signals keep their default action,
    // which leaves the old outputs as they are too.
    let _ = ctrlc::set_handler(move || {
        let _ =
            std::fs::remove_dir_all(out.join(format!(".report-staging-{}", std::process::id())));
        eprintln!(
            "decochain: {command} interrupted: the old outputs in {} were kept (nothing was replaced)",
            out.display()
        );
        std::process::exit(i32::from(INTERRUPTED_STATUS));
    });
}

/// `decochain report`: regenerates the report in `--out`.
fn report(args: &ReportArgs) -> Result<(), CliError> {
    check_out_dir(&args.out)?;
    keep_old_outputs_on_interrupt("report", &args.out);
    let options = crate::report::ReportOptions {
        out: args.out.clone(),
        quick: args.quick,
        fail_at_figure: None,
    };
    let summary = crate::report::write(&options)?;
    print_written(
        "report",
        summary.files.len(),
        &args.out,
        summary.wall_seconds,
    );
    Ok(())
}

/// The closing line of `report` and `bench`.
fn print_written(command: &str, files: usize, out: &std::path::Path, seconds: f64) {
    println!(
        "{command}: {files} files written to {} in {seconds:.1} s",
        out.display()
    );
}

/// `out` of `report` and `bench`: a directory, created if missing.
fn check_out_dir(out: &std::path::Path) -> Result<(), CliError> {
    if out.exists() && !out.is_dir() {
        return Err(CliError::OutNotDirectory(out.to_path_buf()));
    }
    Ok(())
}

/// `decochain bench`: measures and writes `performance.md`, its figures and the JSON rows.
fn bench(args: &BenchArgs) -> Result<(), CliError> {
    check_out_dir(&args.out)?;
    keep_old_outputs_on_interrupt("bench", &args.out);
    if let Some(json) = &args.json {
        check_target("json", json)?;
    }
    let options = crate::bench::BenchOptions {
        quick: args.quick,
        out: args.out.clone(),
        json: args.json.clone(),
    };
    let summary = crate::bench::run(&options)?;
    for line in &summary.headline {
        println!("{line}");
    }
    print_written(
        "bench",
        summary.files.len(),
        &args.out,
        summary.wall_seconds,
    );
    Ok(())
}

/// The hidden child of `bench`: one scaling point, one JSON line on stdout.
fn bench_scale_point(args: &BenchScalePointArgs) -> Result<(), CliError> {
    let line = crate::bench::scaling::child(&crate::bench::scaling::ChildArgs {
        large: args.large,
        method: args.method.clone(),
        t_end: args.t_end,
        rtol: args.rtol,
        repetitions: args.repetitions,
        budget_seconds: args.budget_seconds,
        repeat_seconds: args.repeat_seconds,
    })?;
    println!("{line}");
    Ok(())
}

/// Runs the command line `args` (the program name first) and returns the exit status.
pub fn main_with(args: impl IntoIterator<Item = OsString>) -> ExitCode {
    let cli = match Cli::try_parse_from(args) {
        Ok(cli) => cli,
        Err(e) => return clap_exit(e),
    };
    let result = match cli.command {
        Command::Run(args) => run(&args),
        Command::Verify(args) => verify::verify(&args),
        Command::Report(args) => report(&args),
        Command::Bench(args) => bench(&args),
        Command::BenchScalePoint(args) => bench_scale_point(&args),
        Command::Lammps(command) => lammps(command),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("decochain: {e}");
            ExitCode::from(e.status())
        }
    }
}

/// Help and version go to stdout with status 0; every other clap error becomes one line.
fn clap_exit(e: clap::Error) -> ExitCode {
    match e.kind() {
        ErrorKind::DisplayHelp | ErrorKind::DisplayVersion => {
            let _ = e.print();
            ExitCode::SUCCESS
        }
        ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
            let _ = e.print();
            ExitCode::from(2)
        }
        _ => {
            eprintln!("decochain: {}", one_line(&e));
            ExitCode::from(2)
        }
    }
}

fn context(e: &clap::Error, kind: ContextKind) -> Option<String> {
    match e.get(kind)? {
        ContextValue::String(s) => Some(s.clone()),
        ContextValue::Strings(v) => Some(v.join(", ")),
        _ => None,
    }
}

/// The flag name of a clap argument display (`--rtol <X>` -> `rtol`).
fn flag_name(arg: &str) -> String {
    let first = arg.split_whitespace().next().unwrap_or(arg);
    first.trim_start_matches('-').to_string()
}

/// The "Allowed: ..." sentence of a flag's doc comment.
fn allowed_of(flag: &str) -> Option<String> {
    let cmd = Cli::command();
    let run = cmd.find_subcommand("run")?;
    let arg = run.get_arguments().find(|a| a.get_long() == Some(flag))?;
    let help = arg.get_help()?.to_string();
    let (_, allowed) = help.split_once("Allowed:")?;
    Some(allowed.trim().trim_end_matches('.').to_string())
}

/// A clap error as one line naming the flag and its allowed values.
fn one_line(e: &clap::Error) -> String {
    let invalid = context(e, ContextKind::InvalidArg);
    let value = context(e, ContextKind::InvalidValue);
    match (e.kind(), invalid, value) {
        (ErrorKind::InvalidValue | ErrorKind::ValueValidation, Some(arg), Some(value)) => {
            let flag = flag_name(&arg);
            // A flag given without its value comes with an empty value and an empty list of
            // valid values.
            let allowed = context(e, ContextKind::ValidValue)
                .filter(|v| !v.is_empty())
                .or_else(|| allowed_of(&flag))
                .unwrap_or_else(|| "see decochain run --help".to_string());
            if value.is_empty() {
                format!("{flag}: a value is required, allowed: {allowed}")
            } else {
                format!("{flag}: invalid value '{value}', allowed: {allowed}")
            }
        }
        (ErrorKind::MissingRequiredArgument, Some(args), _) => {
            let flags: Vec<String> = args.split(", ").map(flag_name).collect();
            format!(
                "{}: required with the flags given, allowed: see --help",
                flags.join(", ")
            )
        }
        (ErrorKind::UnknownArgument, Some(arg), _) => {
            let hint = context(e, ContextKind::SuggestedArg)
                .map(|s| format!(" (did you mean {s}?)"))
                .unwrap_or_default();
            format!("{arg}: unknown argument{hint}, allowed: the flags of --help")
        }
        _ => {
            let text = e.render().to_string();
            let first = text.lines().next().unwrap_or("invalid command line");
            format!(
                "{}, allowed: see --help",
                first.trim_start_matches("error: ")
            )
        }
    }
}

/// Reads the scene `args` name (or the default one) and applies the flags.
pub fn scene_of(args: &RunArgs) -> Result<Scene, CliError> {
    scene_from(args.scene.as_deref(), &args.overrides)
}

/// Reads the scene `scene` names (a file or an embedded name; without it the canonical scene,
/// or a scene of the flags alone when they give a chain kind) and applies the flags.
pub fn scene_from(scene: Option<&Path>, overrides: &Overrides) -> Result<Scene, CliError> {
    let (name, file) = match scene {
        Some(path) => {
            // The file name without `.toml` (a scene name may contain dots: figure6-r0.3).
            let file_name = path
                .file_name()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| path.display().to_string());
            let name = file_name
                .strip_suffix(".toml")
                .unwrap_or(&file_name)
                .to_string();
            (name, SceneFile::load(path)?)
        }
        None if overrides.chain.kind.is_none() => {
            ("canonical".to_string(), SceneFile::embedded("canonical")?)
        }
        None => ("flags".to_string(), SceneFile::default()),
    };
    Ok(file.overridden_by(overrides).resolve(&name)?)
}

/// Checks an output target before the run: its directory exists and it is not a directory.
fn check_target(what: &'static str, path: &Path) -> Result<(), CliError> {
    if path == Path::new("-") && what == "json" {
        return Ok(());
    }
    let bad = |reason| CliError::OutputPath {
        what,
        path: path.to_path_buf(),
        reason,
    };
    if path.is_dir() {
        return Err(bad("is a directory"));
    }
    let parent = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    if !parent.is_dir() {
        return Err(bad("its directory does not exist"));
    }
    Ok(())
}

fn check_outputs(args: &RunArgs, scene: &Scene) -> Result<(), CliError> {
    let targets = [
        ("json", &args.json),
        ("csv", &args.csv),
        ("trajectory", &args.trajectory),
    ];
    for (i, (what, path)) in targets.iter().enumerate() {
        if let Some(path) = path {
            check_target(what, path)?;
            let same = targets[..i].iter().any(|(_, p)| p.as_ref() == Some(path));
            if same {
                return Err(CliError::OutputPath {
                    what,
                    path: path.clone(),
                    reason: "is also another output",
                });
            }
        }
    }
    if args.trajectory.is_some() && scene.observation.sample_dt.is_none() {
        return Err(CliError::TrajectoryWithoutSampleDt);
    }
    Ok(())
}

/// `decochain run`.
fn run(args: &RunArgs) -> Result<(), CliError> {
    let mut scene = scene_of(args)?;
    check_outputs(args, &scene)?;
    let period = match args.progress {
        Some(value) if value.is_finite() && value > 0.0 => {
            Some(Duration::try_from_secs_f64(value).unwrap_or(Duration::MAX))
        }
        Some(value) => return Err(CliError::ProgressPeriod { value }),
        None => None,
    };
    if args.trajectory.is_none() {
        scene.observation.sample_dt = None;
    }
    let outcome = {
        let mut progress = Progress::new(&scene, period);
        scene.run_halted(&mut progress, interrupt_flag())?
    };
    write_outputs(args, &scene, &outcome)?;
    if args.json.as_deref() != Some(Path::new("-")) {
        print_summary(&scene, &outcome);
    }
    let failure = format!(
        "run failed: {} at t = {}",
        outcome.run.stop.name(),
        outcome.run.state.t
    );
    match outcome.run.stop {
        _ if outcome.completed() => Ok(()),
        StopReason::Interrupted => Err(CliError::Interrupted(failure)),
        _ => Err(CliError::RunFailed(failure)),
    }
}

fn write_outputs(args: &RunArgs, scene: &Scene, outcome: &Outcome) -> Result<(), CliError> {
    if let Some(path) = &args.json {
        let text = RunJson::new(scene, outcome).to_text()?;
        if path == Path::new("-") {
            let mut out = std::io::stdout().lock();
            out.write_all(text.as_bytes())
                .map_err(|source| OutputError::Write {
                    what: "json",
                    path: path.clone(),
                    source,
                })?;
        } else {
            output::write_atomic("json", path, &text)?;
        }
    }
    if let Some(path) = &args.csv {
        output::write_atomic("csv", path, &output::granules_csv(&outcome.granules))?;
    }
    if let (Some(path), Some(sampler)) = (&args.trajectory, &outcome.trajectory) {
        let mut text = Vec::new();
        // Writing into memory cannot fail.
        let _ = sampler.write_csv(&mut text);
        output::write_atomic("trajectory", path, &String::from_utf8_lossy(&text))?;
    }
    Ok(())
}

fn print_summary(scene: &Scene, outcome: &Outcome) {
    let run = &outcome.run;
    let c = run.counters;
    let what = if scene.effective.is_some() {
        "effective chain of a"
    } else {
        "exact"
    };
    println!(
        "scene {}: {what} {} chain, {} granules, n = {}",
        scene.name,
        scene.kind.name(),
        scene.chain.len(),
        scene.chain.exponent()
    );
    println!(
        "stopped at t = {} ({}){}",
        run.state.t,
        run.stop.name(),
        if outcome.completed() { "" } else { ": FAILED" }
    );
    println!(
        "energy error {:.3e}, momentum error {:.3e}; {} steps ({} rejected, {} retaken at events), \
         {} RHS evaluations, \
         {} events, {:.3} s",
        run.energy_error,
        run.momentum_error,
        c.steps,
        c.rejected_steps,
        c.retakes,
        c.rhs_evals,
        c.events,
        outcome.wall_seconds
    );
}

/// `decochain lammps ...`.
fn lammps(command: LammpsCommand) -> Result<(), CliError> {
    use crate::lammps;
    match command {
        LammpsCommand::Export(args) => {
            // --dt is LAMMPS's time step here, not our Verlet's: the scene is resolved without it.
            let mut overrides = args.overrides.clone();
            let dt = overrides.integrator.dt.take();
            let scene = scene_from(args.scene.as_deref(), &overrides)?;
            lammps::export::check_out_dir(&args.out)?;
            let sample_dt = scene.observation.sample_dt;
            let export = lammps::export(&scene, dt.or(scene.settings.method.dt()), sample_dt)?;
            export.write(&args.out)?;
            println!(
                "lammps export: scene {}, {} steps of dt = {}, a sample every {} steps (dump \
                 about {:.1} MB), written to {}",
                export.scene,
                export.steps,
                export.dt,
                export.every,
                export.dump_bytes / 1e6,
                args.out.display()
            );
        }
        LammpsCommand::Run(args) => {
            for dir in &args.dirs {
                let seconds = lammps::run_lammps(dir, usize::from(args.ranks))?;
                println!(
                    "lammps run: {} on {} rank(s) in {seconds:.2} s",
                    dir.display(),
                    args.ranks
                );
            }
        }
        LammpsCommand::Compare(args) => {
            if let Some(json) = &args.json {
                check_target("json", json)?;
            }
            if let Some(dir) = &args.report {
                lammps::export::check_out_dir(dir)?;
            }
            let comparison = lammps::compare(&args.dirs)?;
            let to_stdout = args.json.as_deref() == Some(Path::new("-"));
            if !to_stdout {
                for line in comparison.summary() {
                    println!("{line}");
                }
            }
            if let Some(path) = &args.json {
                let text = serde_json::to_string_pretty(&comparison.json())
                    .map_err(|e| CliError::Json(e.to_string()))?
                    + "\n";
                if to_stdout {
                    print!("{text}");
                } else {
                    output::write_atomic("json", path, &text)?;
                }
            }
            if let Some(dir) = &args.report {
                lammps::figure::write_report(&comparison, dir)?;
            }
        }
        LammpsCommand::Report(args) => {
            lammps::export::check_out_dir(&args.out)?;
            let comparison = lammps::canonical_study(&args.out)?;
            for line in comparison.summary() {
                println!("{line}");
            }
        }
    }
    Ok(())
}

/// A progress bar on stderr, shown only on a terminal and only once a run has lasted a second:
/// simulated time against t_end, or the pulse front (the furthest granule set moving) against N.
/// Without a terminal, with `--progress`, a line every period instead.
struct Progress {
    bar: Option<ProgressBar>,
    start: Instant,
    shown: bool,
    t_end: Option<f64>,
    front: usize,
    steps: u64,
    /// The period of the progress lines, without a terminal.
    lines: Option<Duration>,
    next_line: Duration,
}

const PROGRESS_DELAY: Duration = Duration::from_secs(1);

impl Progress {
    fn new(scene: &Scene, lines: Option<Duration>) -> Progress {
        let grains = scene.kinds().len();
        let t_end = match scene.settings.until {
            Until::Time(t) => Some(t),
            _ => None,
        };
        let bar = std::io::stderr().is_terminal().then(|| {
            let (len, template) = match t_end {
                Some(_) => (1000, "{bar:40} t = {msg} [{elapsed_precise}]"),
                None => (
                    grains as u64,
                    "{bar:40} pulse at granule {pos}/{len} [{elapsed_precise}]",
                ),
            };
            let bar = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::hidden());
            if let Ok(style) = ProgressStyle::with_template(template) {
                bar.set_style(style);
            }
            bar
        });
        Progress {
            bar,
            start: Instant::now(),
            shown: false,
            t_end,
            front: 0,
            steps: 0,
            lines: lines.filter(|_| !std::io::stderr().is_terminal()),
            next_line: lines.unwrap_or(Duration::MAX),
        }
    }

    /// The line without a terminal: how far the run is and how long it has taken.
    fn print_line(&mut self, segment: &Segment<'_>, period: Duration) {
        let elapsed = self.start.elapsed();
        if elapsed < self.next_line {
            return;
        }
        while self.next_line <= elapsed {
            self.next_line = self.next_line.saturating_add(period);
        }
        let t = segment.t1();
        let place = match self.t_end {
            Some(t_end) => format!("t = {t:.6} of {t_end} ({:.1}%)", 100.0 * t / t_end),
            None => format!("t = {t:.6}, pulse at granule {}", self.front + 1),
        };
        eprintln!(
            "decochain: running: {place}, {} steps, {:.1} s",
            self.steps,
            elapsed.as_secs_f64()
        );
    }

    fn advance_front(&mut self, segment: &Segment<'_>) {
        while self.front + 1 < segment.len()
            && segment.covers(self.front + 1)
            && (segment.is_integrated(self.front + 1)
                || segment.velocity(self.front + 1, 1.0) != 0.0)
        {
            self.front += 1;
        }
    }
}

impl Observer for Progress {
    /// The progress shown is read at the ends of steps.
    fn reads_interior(&mut self, _: &Segment<'_>) -> bool {
        false
    }

    fn observe(&mut self, segment: &Segment<'_>) -> Flow {
        if self.bar.is_none() && self.lines.is_none() {
            return Flow::Continue;
        }
        self.steps += 1;
        if self.t_end.is_none() {
            self.advance_front(segment);
        }
        if self.steps % 64 != 0 {
            return Flow::Continue;
        }
        if let Some(period) = self.lines {
            self.print_line(segment, period);
        }
        let Some(bar) = self.bar.clone() else {
            return Flow::Continue;
        };
        if !self.shown && self.start.elapsed() >= PROGRESS_DELAY {
            bar.set_draw_target(ProgressDrawTarget::stderr());
            self.shown = true;
        }
        match self.t_end {
            Some(t_end) => {
                bar.set_position((segment.t1() / t_end * 1000.0).clamp(0.0, 1000.0) as u64);
                bar.set_message(format!("{:.3} / {t_end}", segment.t1()));
            }
            None => bar.set_position(self.front as u64 + 1),
        }
        Flow::Continue
    }

    /// The progress bar reads only the grains a segment covers.
    fn coupled_from(&self) -> usize {
        usize::MAX
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}
