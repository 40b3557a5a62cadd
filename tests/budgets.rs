//! Runs that cannot finish are refused before they start, or bounded while they run, and an
//! interrupted run keeps what it reached: the tolerance floor, the step and memory lower bounds
//! of `decochain::budget`, the wall-time budget, SIGINT and SIGTERM, the progress lines, and a
//! property over random well-formed flags.

use crate::cli_bad_input::{rejects, rejects_scene};
use decochain::alloc_count::{live_bytes, peak_bytes, reset_peak};
use decochain::budget::{work_bounds, TOLERANCE_FLOOR};
use decochain::integrate::{Flow, Observer, Segment};
use decochain::scene::{Scene, SceneError, SceneFile, HARD_SCENES, SCENES};
use quickcheck::{Arbitrary, Gen, QuickCheck, TestResult};
use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Every refusal and every budget stop of the table below is told within this time.
const PROMPT: Duration = Duration::from_secs(5);

/// `decochain run ARGS --json DIR/o.json --csv DIR/o.csv`, timed.
fn run_timed(args: &[&str], dir: &Path) -> (Output, Duration) {
    let start = Instant::now();
    let output = Command::new(env!("CARGO_BIN_EXE_decochain"))
        .arg("run")
        .args(args)
        .arg("--json")
        .arg(dir.join("o.json"))
        .arg("--csv")
        .arg(dir.join("o.csv"))
        .output()
        .unwrap();
    (output, start.elapsed())
}

/// The run JSON left in `dir`.
fn json_in(dir: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("o.json")).expect("the JSON is written");
    serde_json::from_str(&text).expect("the JSON is complete")
}

/// As [`rejects`], and within [`PROMPT`].
fn refused_promptly(args: &[&str], field: &str) {
    let start = Instant::now();
    rejects(args, field);
    assert!(start.elapsed() < PROMPT, "{args:?}: {:?}", start.elapsed());
}

#[test]
fn a_tolerance_below_the_floor_is_refused_naming_the_field_and_the_range() {
    refused_promptly(&["--rtol", "1e-20"], "rtol");
    refused_promptly(&["--rtol", "1e-10", "--atol", "1e-15"], "atol");
    rejects_scene("[integrator]\nrtol = 1e-16\n", &[], "rtol");
    // The floor itself is allowed (the bench's ladder ends there).
    let dir = tempfile::tempdir().unwrap();
    let floor = format!("{TOLERANCE_FLOOR:e}");
    let (out, _) = run_timed(&["--chain", "three-grain", "--rtol", &floor], dir.path());
    assert_eq!(out.status.code(), Some(0), "{out:?}");
}

#[test]
fn verlet_steps_beyond_the_step_budget_are_refused() {
    refused_promptly(
        &["--method", "verlet", "--dt", "1e-9", "--t-end", "1"],
        "max-steps",
    );
}

#[test]
fn a_chain_beyond_the_memory_budget_is_refused_before_it_is_built() {
    refused_promptly(&["--large", "100000000", "--t-end", "1"], "max-memory");
    // The budget is the user's to change: a small one refuses the canonical chain.
    refused_promptly(&["--max-memory", "0.00001"], "max-memory");
    refused_promptly(&["--max-memory", "0"], "max-memory");
}

#[test]
fn a_small_granule_of_radius_1e_9_is_refused_by_its_oscillation_bound() {
    refused_promptly(&["--small-radius", "1e-9", "--t-end", "5"], "max-steps");
}

#[test]
fn an_exponent_near_1_still_ends_in_step_underflow_with_its_json() {
    let dir = tempfile::tempdir().unwrap();
    let (out, took) = run_timed(&["--exponent", "1.0001", "--t-end", "5"], dir.path());
    assert_eq!(out.status.code(), Some(1), "{out:?}");
    assert!(took < PROMPT, "{took:?}");
    let json = json_in(dir.path());
    assert_eq!(json["stop_reason"], "step_underflow");
    assert_eq!(json["completed"], false);
}

/// Requirement: a run that reaches `--max-seconds` (or `[integrator] max_seconds`) stops with
/// `wall_budget`, writes its JSON with `completed: false` and exits 1, within the budget plus
/// the time to write its outputs.
#[test]
fn a_run_that_reaches_its_wall_budget_stops_with_its_json() {
    let scene_dir = tempfile::tempdir().unwrap();
    let scene = scene_dir.path().join("long.toml");
    std::fs::write(
        &scene,
        "[chain]\nlarge = 20000\n[integrator]\nmax_seconds = 0.5\n",
    )
    .unwrap();
    let long = ["--chain", "decorated", "--large", "20000"];
    let from_flag = [&long[..], &["--max-seconds", "0.5"]].concat();
    let from_file = [scene.to_str().unwrap()];
    for args in [&from_flag[..], &from_file[..]] {
        let dir = tempfile::tempdir().unwrap();
        let (out, took) = run_timed(args, dir.path());
        assert_eq!(out.status.code(), Some(1), "{args:?}: {out:?}");
        assert!(
            took < Duration::from_millis(1500),
            "{args:?}: {took:?} for a budget of 0.5 s"
        );
        let json = json_in(dir.path());
        assert_eq!(json["stop_reason"], "wall_budget");
        assert_eq!(json["completed"], false);
        assert!(json["steps"].as_u64().unwrap() > 0);
        assert!(dir.path().join("o.csv").exists());
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains("wall_budget"), "{stderr}");
    }
}

/// Sends `signal` to a child `decochain run` of a long chain after `after`, checks that it
/// stopped promptly with `interrupted`, exit 130 and `completed: false` in its JSON, and
/// returns its stderr and the time it reached.
fn signalled(signal: &str, extra: &[&str], after: Duration) -> (String, f64) {
    let dir = tempfile::tempdir().unwrap();
    let child = Command::new(env!("CARGO_BIN_EXE_decochain"))
        .args(["run", "--chain", "decorated", "--large", "20000"])
        .args(extra)
        .arg("--json")
        .arg(dir.path().join("o.json"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(after);
    let sent = Command::new("kill")
        .arg(format!("-{signal}"))
        .arg(child.id().to_string())
        .status()
        .unwrap();
    assert!(sent.success(), "kill -{signal} failed");
    let start = Instant::now();
    let out = child.wait_with_output().unwrap();
    assert!(
        start.elapsed() < Duration::from_secs(2),
        "the run took {:?} to stop after {signal}",
        start.elapsed()
    );
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(130), "{signal}: {stderr}");
    let json = json_in(dir.path());
    assert_eq!(json["stop_reason"], "interrupted");
    assert_eq!(json["completed"], false);
    let t = json["t_end"].as_f64().unwrap();
    assert!(t > 0.0, "the run had advanced: t = {t}");
    (stderr, t)
}

/// Requirement: SIGINT mid-run stops at the next step with `interrupted`, writes the JSON with
/// `completed: false` and exits 130; `--progress 0.5` without a terminal printed a line every
/// half second on the way.
#[test]
fn sigint_mid_run_exits_130_and_keeps_the_json() {
    let (stderr, _) = signalled("INT", &["--progress", "0.5"], Duration::from_secs(2));
    let lines = stderr
        .lines()
        .filter(|l| l.contains("running: t = "))
        .count();
    assert!(
        (2..=5).contains(&lines),
        "{lines} progress lines in 2 s: {stderr}"
    );
}

/// Requirement: with clusters, SIGTERM ends the run at a synchronisation point, where the
/// state of every grain is known: the time reached is a multiple of the interval 0.5.
#[test]
fn sigterm_with_clusters_stops_at_a_synchronisation_point() {
    let (_, t) = signalled("TERM", &["--clusters", "true"], Duration::from_millis(1000));
    assert!((2.0 * t).fract() == 0.0, "t = {t}");
}

/// Sets its flag once it has seen `steps` steps of positive length, so that a run whose bound
/// is already met stops early.
struct StopAfter {
    steps: u64,
    seen: u64,
    flag: Arc<AtomicBool>,
}

impl Observer for StopAfter {
    fn observe(&mut self, segment: &Segment<'_>) -> Flow {
        if segment.t1() > segment.t0() {
            self.seen += 1;
        }
        if self.seen >= self.steps {
            self.flag.store(true, Ordering::Relaxed);
        }
        Flow::Continue
    }

    fn coupled_from(&self) -> usize {
        usize::MAX
    }
}

/// Checks that `scene` is not refused and that each of its lower bounds is at most the run's
/// actual count: accepted steps, and the bytes this thread held at its peak from resolving the
/// scene to the end of the run (the test binary's counting allocator). The run stops as soon
/// as its step bound is met (steps only grow), so a long scene costs only its bound.
fn bounds_hold(name: &str, resolve: impl FnOnce() -> Result<Scene, SceneError>) {
    let before = live_bytes();
    reset_peak();
    let scene = resolve().unwrap_or_else(|e| panic!("{name} refused: {e}"));
    let bounds = work_bounds(&scene);
    let flag = Arc::new(AtomicBool::new(false));
    let mut stop = StopAfter {
        steps: bounds.steps.max(1),
        seen: 0,
        flag: flag.clone(),
    };
    let outcome = scene.run_halted(&mut stop, Some(flag)).unwrap();
    let held = peak_bytes() - before;
    let steps = outcome.run.counters.steps;
    println!(
        "{name}: steps bound {} <= {steps} ({}), memory bound {} <= {held} bytes",
        bounds.steps,
        outcome.run.stop.name(),
        bounds.bytes
    );
    assert!(
        bounds.steps <= steps,
        "{name}: {} > {steps} steps",
        bounds.steps
    );
    assert!(
        bounds.bytes as i64 <= held,
        "{name}: {} > {held} bytes",
        bounds.bytes
    );
}

/// Requirement: no embedded scene (the paper's and the hard cases) is refused, and each bound
/// is at most the run's actual count; also for the two methods and the cluster driver that no
/// embedded scene uses (Verlet, whose step bound is t_end / dt; clusters).
#[test]
fn no_embedded_scene_is_refused_and_every_bound_is_below_the_actual_count() {
    for (name, _) in SCENES.iter().chain(HARD_SCENES) {
        bounds_hold(name, || Scene::named(name));
    }
    let others = [
        (
            "verlet",
            "[integrator]\nmethod = \"verlet\"\ndt = 1e-3\n[observe]\nt_end = 20\n",
        ),
        (
            "clusters",
            "[chain]\nlarge = 300\n[integrator]\nclusters = true\n[observe]\nt_end = 50\n",
        ),
        ("to the end", "[chain]\nlarge = 1000\n"),
    ];
    for (name, text) in others {
        bounds_hold(name, || SceneFile::parse(name, text)?.resolve(name));
    }
}

/// The oscillation bound against the whole run where it is the largest part: the three-grain
/// chain with r = 0.01, where granule 2 oscillates fastest among the runs that finish in a
/// second; the margin is printed.
#[test]
fn the_oscillation_bound_is_below_a_whole_run_of_a_light_small_granule() {
    for r in ["0.05", "0.01"] {
        let text = format!("[chain]\nkind = \"three-grain\"\nsmall_radius = {r}\n");
        let scene = SceneFile::parse("t", &text).unwrap().resolve("t").unwrap();
        let bound = work_bounds(&scene).steps;
        let run = scene.run().unwrap().run;
        println!(
            "three-grain r = {r}: bound {bound}, actual {} steps (margin {:.1})",
            run.counters.steps,
            run.counters.steps as f64 / bound as f64
        );
        assert!(bound > 0, "r = {r}: the oscillation is counted");
        assert!(bound <= run.counters.steps);
    }
}

/// Well-formed flags of `decochain run`, across their allowed ranges.
#[derive(Debug, Clone)]
struct Flags(Vec<String>);

/// A number log-uniform in [lo, hi].
fn log_uniform(g: &mut Gen, lo: f64, hi: f64) -> f64 {
    let u = (u32::arbitrary(g) as f64) / (u32::MAX as f64);
    (lo.ln() + u * (hi.ln() - lo.ln())).exp()
}

fn pick<'a>(g: &mut Gen, from: &[&'a str]) -> &'a str {
    g.choose(from).copied().unwrap_or(from[0])
}

impl Arbitrary for Flags {
    fn arbitrary(g: &mut Gen) -> Flags {
        let kind = pick(g, &["monodisperse", "three-grain", "decorated", "tapered"]);
        let mut f = vec!["--chain".to_string(), kind.to_string()];
        // Up to 10^4: the budget bounds the integration, not the writing of the outputs after
        // it (about 270 bytes of JSON per granule, flushed to disk), which for 2 x 10^5
        // granules on this shared machine alone took more than a second.
        let large = log_uniform(g, 2.0, 10_000.0).round() as usize;
        if kind != "three-grain" {
            f.extend(["--large".to_string(), large.to_string()]);
        }
        if kind != "monodisperse" {
            f.extend([
                "--small-radius".into(),
                format!("{:e}", log_uniform(g, 1e-6, 3.0)),
            ]);
        }
        if kind == "tapered" {
            let taper = log_uniform(g, 1e-9, 1.0) / large as f64;
            f.extend(["--taper".into(), format!("{taper:e}")]);
        }
        f.extend([
            "--exponent".into(),
            format!("{}", 1.0 + log_uniform(g, 1e-4, 4.0)),
        ]);
        if bool::arbitrary(g) {
            f.extend(["--method".into(), "verlet".into()]);
            f.extend(["--dt".into(), format!("{:e}", log_uniform(g, 1e-7, 0.1))]);
        } else {
            f.extend([
                "--rtol".into(),
                format!("{:e}", log_uniform(g, 1e-16, 1e-2)),
            ]);
        }
        if bool::arbitrary(g) {
            f.extend(["--t-end".into(), format!("{:e}", log_uniform(g, 1e-3, 1e5))]);
        }
        f.extend(["--max-seconds".into(), "0.2".into()]);
        Flags(f)
    }
}

/// Cases of the property by exit status 0, 1, 2, so that it is seen to cover each.
static BY_STATUS: [AtomicUsize; 3] = [
    AtomicUsize::new(0),
    AtomicUsize::new(0),
    AtomicUsize::new(0),
];

/// One case of the property: the exit status, the time, and what was written.
fn well_formed_flags_end_as_documented(flags: Flags) -> TestResult {
    let dir = tempfile::tempdir().unwrap();
    let args: Vec<&str> = flags.0.iter().map(String::as_str).collect();
    let (out, took) = run_timed(&args, dir.path());
    let stderr = String::from_utf8_lossy(&out.stderr);
    let fail = |what: String| TestResult::error(format!("{args:?}: {what}; stderr: {stderr}"));
    if stderr.contains("panicked") {
        return fail("panicked".into());
    }
    if took > Duration::from_millis(1200) {
        return fail(format!("took {took:?} with --max-seconds 0.2"));
    }
    let written = dir.path().join("o.json").exists() || dir.path().join("o.csv").exists();
    if let Some(code @ 0..=2) = out.status.code() {
        BY_STATUS[code as usize].fetch_add(1, Ordering::Relaxed);
    }
    match out.status.code() {
        Some(2) if written => fail("refused but wrote output".into()),
        Some(2) => TestResult::passed(),
        Some(code @ (0 | 1)) => {
            if !dir.path().join("o.csv").exists() {
                return fail("no CSV".into());
            }
            let json = json_in(dir.path());
            let completed = json["completed"].as_bool();
            if completed != Some(code == 0) {
                return fail(format!("exit {code} with completed = {completed:?}"));
            }
            TestResult::passed()
        }
        other => fail(format!("exit status {other:?}")),
    }
}

/// Requirement: random well-formed flags (50 cases, seeded) never panic, never run past their
/// budget of 0.2 s plus 1 s, exit 0, 1 or 2, and write their outputs only as documented (none
/// on 2; the JSON and CSV on 0 and 1, `completed` true exactly on 0).
#[test]
fn random_well_formed_flags_end_within_their_budget_as_documented() {
    let start = Instant::now();
    QuickCheck::new()
        .rng(Gen::from_size_and_seed(100, 20_261_220))
        .tests(50)
        .max_tests(50)
        .quickcheck(well_formed_flags_end_as_documented as fn(Flags) -> TestResult);
    let counts: Vec<usize> = BY_STATUS
        .iter()
        .map(|c| c.load(Ordering::Relaxed))
        .collect();
    println!("50 cases in {:?}, exit 0/1/2: {counts:?}", start.elapsed());
    assert!(start.elapsed() < Duration::from_secs(60));
    assert!(counts[2] > 0, "some cases are refused: {counts:?}");
    assert!(counts[0] + counts[1] > 0, "some cases run: {counts:?}");
}

/// Requirement: `report` and `bench`, interrupted as a terminal's Ctrl-C does (SIGINT to the
/// whole process group, so also to the bench's child runs), exit 130, say on stderr that the
/// old outputs were kept, and leave them as they were, with no staging folder.
#[test]
fn an_interrupted_report_or_bench_keeps_the_old_outputs() {
    use std::os::unix::process::CommandExt;
    for (command, old) in [("report", "REPORT.md"), ("bench", "performance.md")] {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join(old), "old").unwrap();
        let child = Command::new(env!("CARGO_BIN_EXE_decochain"))
            .args([command, "--quick", "--out"])
            .arg(dir.path())
            .process_group(0)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        std::thread::sleep(Duration::from_millis(800));
        let group = format!("-{}", child.id());
        let sent = Command::new("kill")
            .args(["-INT", "--", &group])
            .status()
            .unwrap();
        assert!(sent.success());
        let out = child.wait_with_output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(130), "{command}: {stderr}");
        assert!(
            stderr.contains("the old outputs in") && stderr.contains("were kept"),
            "{command}: {stderr}"
        );
        let kept = std::fs::read_to_string(dir.path().join(old)).unwrap();
        assert_eq!(kept, "old", "{command} replaced {old}");
        let staged: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name().to_string_lossy().contains("staging"))
            .collect();
        assert!(staged.is_empty(), "{command} left {staged:?}");
    }
}
