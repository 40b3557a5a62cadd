//! `decochain lammps`: bad input to export and compare (always), and, with the feature
//! `lammps` (LAMMPS from Debian's packages), the canonical scene and a 1999-granule chain under
//! MPI run by LAMMPS and compared with our integrator.
//!
//! Without LAMMPS the compare tests read a dump written here from our own velocity Verlet in
//! LAMMPS's format: what `lmp -in in.lammps` would write, up to its round-off.

use decochain::integrate::{integrate, Flow, Observer, Segment, Settings, Until};
use decochain::lammps::{self, compare::LammpsRun};
use decochain::scene::Scene;
use std::fmt::Write as _;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn decochain(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_decochain"))
        .args(args)
        .output()
        .unwrap()
}

fn path_str(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The short scene of the compare tests without LAMMPS: a decorated chain of 5 large granules
/// to t = 10 (the pulse reaches the last at about t = 7).
const SHORT: [&str; 8] = [
    "--chain",
    "decorated",
    "--large",
    "5",
    "--t-end",
    "10",
    "--dt",
    "1e-3",
];

/// Exports `args` into `dir` (must succeed).
fn export(dir: &Path, args: &[&str]) {
    let mut all = vec!["lammps", "export"];
    all.extend_from_slice(args);
    all.extend_from_slice(&["--out", path_str(dir)]);
    let out = decochain(&all);
    assert!(
        out.status.success(),
        "{all:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Records every K-th step of a velocity Verlet run as a LAMMPS custom dump.
struct DumpWriter {
    text: String,
    every: u64,
    steps: u64,
    dt: f64,
    centres: Vec<f64>,
    masses: Vec<f64>,
}

impl DumpWriter {
    fn sample(&mut self, step: u64, x: &[f64], v: &[f64], a: &[f64]) {
        let n = x.len();
        let _ = write!(
            self.text,
            "ITEM: TIME\n{}\nITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n{n}\n\
             ITEM: BOX BOUNDS ss ff ff\n0 1\n0 1\n0 1\nITEM: ATOMS id x vx fx\n",
            step as f64 * self.dt
        );
        for i in 0..n {
            let _ = writeln!(
                self.text,
                "{} {:e} {:e} {:e}",
                i + 1,
                self.centres[i] + x[i],
                v[i],
                a[i] * self.masses[i]
            );
        }
    }
}

impl Observer for DumpWriter {
    fn observe(&mut self, segment: &Segment<'_>) -> Flow {
        self.steps += 1;
        if self.steps % self.every == 0 {
            let n = segment.len();
            let x: Vec<f64> = (0..n).map(|i| segment.position(i, 1.0)).collect();
            let v: Vec<f64> = (0..n).map(|i| segment.velocity(i, 1.0)).collect();
            let a: Vec<f64> = (0..n).map(|i| segment.acceleration(i, 1.0)).collect();
            self.sample(self.steps, &x, &v, &a);
        }
        Flow::Continue
    }
}

/// Writes `DIR/dump.lammpstrj` as LAMMPS would for the exported scene of `dir` (rescaled
/// units), from our own velocity Verlet.
fn write_dump(dir: &Path) {
    let run = LammpsRun::load(dir).unwrap();
    let scene: &Scene = &run.scene;
    let every = 100;
    let mut writer = DumpWriter {
        text: String::new(),
        every,
        steps: 0,
        dt: run.dt,
        centres: lammps::export::initial_centres(scene),
        masses: scene.masses().to_vec(),
    };
    let init = scene.initial();
    writer.sample(0, &init.x, &init.v, &vec![0.0; init.x.len()]);
    let settings = Settings::verlet(run.dt, Until::Time(run.t_end));
    integrate(scene.system(), init, &settings, &mut writer).unwrap();
    fs::write(dir.join(lammps::DUMP_FILE), writer.text).unwrap();
}

/// Runs `decochain ARGS`, which must fail with status 2 and one line on stderr naming
/// `names`, and leave `untouched` as it was (absent files stay absent).
fn rejects(args: &[&str], names: &str, untouched: &[PathBuf]) {
    let before: Vec<Option<Vec<u8>>> = untouched.iter().map(|p| fs::read(p).ok()).collect();
    let out = decochain(args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
    let lines: Vec<&str> = stderr.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(lines.len(), 1, "{args:?}: not one line: {stderr}");
    assert!(
        lines[0].contains(names),
        "{args:?}: '{}' does not name {names}",
        lines[0]
    );
    assert!(
        lines[0].contains("allowed"),
        "{args:?}: '{}' gives no allowed",
        lines[0]
    );
    assert!(out.stdout.is_empty(), "{args:?}: wrote to stdout");
    for (p, b) in untouched.iter().zip(before) {
        assert_eq!(fs::read(p).ok(), b, "{args:?}: {} changed", p.display());
    }
}

#[test]
fn export_refuses_other_exponents_effective_chains_and_a_missing_dt() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let files = [out.join("in.lammps"), out.join("data.lammps")];
    let run = |extra: &[&str], names: &str| {
        let mut args = vec!["lammps", "export", "--chain", "decorated", "--t-end", "2"];
        args.extend_from_slice(extra);
        args.extend_from_slice(&["--out", path_str(&out)]);
        rejects(&args, names, &files);
        assert!(!out.exists(), "{extra:?}: created {}", out.display());
    };
    run(&["--exponent", "2", "--dt", "1e-3"], "exponent");
    run(&["--effective", "--dt", "1e-3"], "effective");
    run(&[], "dt");
    run(&["--dt", "3e-3"], "dt");
    run(&["--dt", "1e-3", "--sample-dt", "1.5e-3"], "sample-dt");
}

#[test]
fn run_refuses_a_directory_without_an_input() {
    let tmp = tempfile::tempdir().unwrap();
    let log = tmp.path().join("log.lammps");
    rejects(
        &["lammps", "run", path_str(tmp.path())],
        "in.lammps",
        &[log],
    );
}

#[test]
fn compare_reads_back_an_exported_scene_and_its_dump() {
    // Requirement: a dump of the exported scene's velocity Verlet compares equal to our
    // Verlet (same algorithm, same samples) and within Verlet's error of the exact dynamics.
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    export(&dir, &SHORT);
    write_dump(&dir);
    let json = tmp.path().join("c.json");
    let report = tmp.path().join("report");
    let out = decochain(&[
        "lammps",
        "compare",
        path_str(&dir),
        "--json",
        path_str(&json),
        "--report",
        path_str(&report),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_str(&fs::read_to_string(&json).unwrap()).unwrap();
    let r = &v["runs"][0];
    assert_eq!(v["scene"], "flags");
    assert!(v["observed_order"].is_null());
    assert_eq!(r["granules_compared"], 5);
    // The dump is our own Verlet's, at 17 digits: recomputing its steps gives it back to
    // round-off, below 1e-12.
    let verlet = r["verlet"]["max_rel_diff_peak_velocity"].as_f64().unwrap();
    assert!(verlet < 1e-12, "{verlet}");
    // Verlet at dt 1e-3 errs by 1.8e-7 on this short chain (LAMMPS too); 1e-5 leaves a margin
    // of 50 and still fails any wrong scaling of the dump's units.
    let exact = r["max_rel_diff_peak_velocity"].as_f64().unwrap();
    assert!(exact > 0.0 && exact < 1e-5, "{exact}");
    assert!(report.join("lammps.md").is_file());
    assert!(report.join("lammps/lammps.svg").is_file());
    assert!(report.join("lammps/lammps.csv").is_file());
}

#[test]
fn compare_refuses_bad_dumps_and_writes_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let json = tmp.path().join("c.json");
    let report = tmp.path().join("report");
    let outputs = [json.clone(), report.join("lammps.md")];
    let compare = |dir: &Path, names: &str| {
        rejects(
            &[
                "lammps",
                "compare",
                path_str(dir),
                "--json",
                path_str(&json),
                "--report",
                path_str(&report),
            ],
            names,
            &outputs,
        );
        assert!(!report.exists());
    };
    // Missing dump.
    let dir = tmp.path().join("missing");
    export(&dir, &SHORT);
    compare(&dir, "dump.lammpstrj");
    // Truncated dump: the last sample cut in the middle, then the whole last sample gone.
    let dir = tmp.path().join("truncated");
    export(&dir, &SHORT);
    write_dump(&dir);
    let dump = dir.join(lammps::DUMP_FILE);
    let text = fs::read_to_string(&dump).unwrap();
    fs::write(&dump, &text[..text.len() - 40]).unwrap();
    compare(&dir, "dump.lammpstrj");
    let last = text.rfind("ITEM: TIME").unwrap();
    fs::write(&dump, &text[..last]).unwrap();
    compare(&dir, "truncated");
    // A dump of another scene with as many granules (r = 0.4 instead of 0.3).
    let other = tmp.path().join("other");
    export(&other, &[&SHORT[..], &["--small-radius", "0.4"]].concat());
    write_dump(&other);
    fs::copy(other.join(lammps::DUMP_FILE), &dump).unwrap();
    compare(&dir, "initial centre");
    // A dump with fewer granules than the scene.
    let fewer = tmp.path().join("fewer");
    export(
        &fewer,
        &[
            "--chain",
            "decorated",
            "--large",
            "4",
            "--t-end",
            "2",
            "--dt",
            "1e-3",
        ],
    );
    write_dump(&fewer);
    fs::copy(fewer.join(lammps::DUMP_FILE), &dump).unwrap();
    compare(&dir, "granules");
    // A scene file whose exponent is not 5/2.
    let scene = dir.join(lammps::SCENE_FILE);
    let toml = fs::read_to_string(&scene).unwrap();
    fs::write(&scene, toml.replace("exponent = 2.5", "exponent = 2.0")).unwrap();
    compare(&dir, "exponent");
    // A directory that is not an export.
    compare(&tmp.path().join("nothing"), "scene.toml");
}

#[cfg(feature = "lammps")]
mod on_lammps {
    use super::*;
    use decochain::lammps::compare::{differences, dump_observables, Differences};
    use decochain::observe::Granule;

    /// The largest relative peak-velocity difference allowed at dt 1e-4: LAMMPS's velocity
    /// Verlet errs by 1.8e-9 there; 1e-7 rejects any wrong mass, radius or force constant.
    const PEAK_RTOL_AT_1E4: f64 = 1e-7;
    /// The observed order velocity Verlet must show (second order; measured 2.02).
    const ORDER: std::ops::RangeInclusive<f64> = 1.8..=2.2;
    /// Two ranks against one: the decomposition must not change the physics (measured: 0).
    const RANKS_RTOL: f64 = 1e-10;
    /// LAMMPS against our velocity Verlet at the same dt: round-off only (measured 2.2e-10).
    const VERLET_RTOL: f64 = 1e-8;

    /// One LAMMPS test at a time: the canonical study runs two LAMMPS processes and the MPI
    /// test two ranks, and on two cores side by side they would time each other.
    static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

    /// Fails (never skips) when LAMMPS is missing, naming the install command; holds the
    /// LAMMPS tests' lock.
    fn require_lammps() -> std::sync::MutexGuard<'static, ()> {
        let found = Command::new("lmp").arg("-h").output().is_ok();
        assert!(
            found,
            "the feature lammps needs LAMMPS: {}",
            lammps::LMP_INSTALL
        );
        ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner())
    }

    #[test]
    fn canonical_on_lammps_is_second_order_and_within_1e7_at_dt_1e4() {
        let _lammps = require_lammps();
        let tmp = tempfile::tempdir().unwrap();
        let c = lammps::canonical_runs(tmp.path()).unwrap();
        for r in &c.runs {
            eprintln!(
                "dt {}: peak {:e} (mean {:e}), arrival {:e}; against our Verlet {:e}, {:e}",
                r.dt,
                r.exact.max_rel_diff_peak_velocity,
                r.exact.mean_rel_diff_peak_velocity,
                r.exact.max_abs_diff_arrival_time,
                r.verlet.max_rel_diff_peak_velocity,
                r.verlet.max_abs_diff_arrival_time
            );
            // The pulse passes 46 of the 50 large granules by t = 100.
            assert!(r.exact.granules_compared >= 40, "{r:?}");
            assert_eq!(r.exact.arrivals_missing, 0, "{r:?}");
        }
        let at_1e4 = c.runs.iter().find(|r| r.dt == 1e-4).unwrap();
        assert!(
            at_1e4.exact.max_rel_diff_peak_velocity <= PEAK_RTOL_AT_1E4,
            "{:e}",
            at_1e4.exact.max_rel_diff_peak_velocity
        );
        let order = c.observed_order.unwrap();
        assert!(ORDER.contains(&order), "observed order {order}");
    }

    /// Asserts that the front observables of `d` (at least 50 large granules) agree to `tol`
    /// relative, peak velocities and arrival times.
    fn front_within(what: &str, d: &Differences, tol: f64) {
        eprintln!(
            "{what}: {} large granules, peak velocity {:e} (mean {:e}), arrival time {:e} \
             relative ({:e} absolute)",
            d.granules_compared,
            d.max_rel_diff_peak_velocity,
            d.mean_rel_diff_peak_velocity,
            d.max_rel_diff_arrival_time,
            d.max_abs_diff_arrival_time
        );
        assert!(d.granules_compared >= 50, "{what}: {d:?}");
        assert_eq!(d.arrivals_missing, 0, "{what}: {d:?}");
        assert!(d.max_rel_diff_peak_velocity <= tol, "{what}: {d:?}");
        assert!(d.max_rel_diff_arrival_time <= tol, "{what}: {d:?}");
    }

    /// The large granules' peak velocities and arrival times of `decochain run`'s JSON.
    fn run_granules(json: &Path) -> Vec<Granule> {
        let v: serde_json::Value =
            serde_json::from_str(&fs::read_to_string(json).unwrap()).unwrap();
        v["granules"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|g| g["kind"] == "large")
            .map(|g| Granule {
                index: g["index"].as_u64().unwrap() as usize,
                kind: decochain::chain::Kind::Large,
                large_index: g["large_index"].as_u64().map(|k| k as usize),
                peak_velocity: g["peak_velocity"].as_f64().unwrap(),
                peak_time: g["peak_time"].as_f64(),
                arrival_time: g["arrival_time"].as_f64(),
                residence_time: None,
                final_velocity: g["final_velocity"].as_f64().unwrap(),
            })
            .collect()
    }

    #[test]
    fn two_mpi_ranks_equal_one_and_our_verlet_on_1999_granules() {
        let _lammps = require_lammps();
        let tmp = tempfile::tempdir().unwrap();
        let scene = [
            "--chain",
            "decorated",
            "--large",
            "1000",
            "--t-end",
            "200",
            "--dt",
            "1e-3",
        ];
        let (one, two) = (tmp.path().join("one"), tmp.path().join("two"));
        export(&one, &scene);
        export(&two, &scene);
        let start = std::time::Instant::now();
        let t1 = lammps::run_lammps(&one, 1).unwrap();
        let t2 = lammps::run_lammps(&two, 2).unwrap();
        let both = start.elapsed().as_secs_f64();
        eprintln!("LAMMPS: 1 rank {t1:.1} s, 2 ranks {t2:.1} s");
        assert!(both < 90.0, "both runs took {both:.1} s");
        let g1 = dump_observables(&LammpsRun::load(&one).unwrap())
            .unwrap()
            .granules;
        let g2 = dump_observables(&LammpsRun::load(&two).unwrap())
            .unwrap()
            .granules;
        // The front: granule 1 and every large granule whose arrival the 1-rank run saw.
        front_within("2 ranks against 1", &differences(&g2, &g1), RANKS_RTOL);
        // `decochain run` of the exported scene: velocity Verlet at dt 1e-3 to t = 200.
        let json = tmp.path().join("verlet.json");
        let scene_file = one.join(lammps::SCENE_FILE);
        let out = decochain(&["run", path_str(&scene_file), "--json", path_str(&json)]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let ours = run_granules(&json);
        front_within(
            "1 rank against decochain run --method verlet",
            &differences(&g1, &ours),
            VERLET_RTOL,
        );
    }
}
