//! `decochain run` outputs: the JSON of DESIGN.md section 6, the granules CSV, the trajectory
//! CSV, the atomic write, a failed run, and every embedded scene.

use decochain::cli::{scene_of, Cli, Command as Sub};
use decochain::scene::SCENES;
use serde_json::Value;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn decochain(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_decochain"))
        .args(args)
        .output()
        .unwrap()
}

fn scene_path(name: &str) -> String {
    format!(
        "{}/verification/scenes/{name}.toml",
        env!("CARGO_MANIFEST_DIR")
    )
}

fn path_str(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn read_json(path: &Path) -> Value {
    serde_json::from_str(&fs::read_to_string(path).unwrap()).unwrap()
}

/// The top-level fields of DESIGN.md section 6 and their JSON types ("number?" may be null).
const RUN_FIELDS: [(&str, &str); 18] = [
    ("version", "string"),
    ("chain", "object"),
    ("effective", "bool"),
    ("method", "string"),
    ("rtol", "number?"),
    ("atol", "number?"),
    ("dt", "number?"),
    ("t_end", "number"),
    ("stop_reason", "string"),
    ("completed", "bool"),
    ("energy_error", "number"),
    ("momentum_error", "number"),
    ("steps", "integer"),
    ("rejected_steps", "integer"),
    ("rhs_evals", "integer"),
    ("events", "integer"),
    ("wall_seconds", "number"),
    ("granules", "array"),
];

const GRANULE_FIELDS: [(&str, &str); 10] = [
    ("index", "integer"),
    ("kind", "string"),
    ("large_index", "integer?"),
    ("radius", "number"),
    ("mass", "number"),
    ("peak_velocity", "number?"),
    ("peak_time", "number?"),
    ("arrival_time", "number?"),
    ("residence_time", "number?"),
    ("final_velocity", "number?"),
];

const CHAIN_FIELDS: [(&str, &str); 6] = [
    ("kind", "string"),
    ("large", "integer"),
    ("small_radius", "number?"),
    ("taper", "number?"),
    ("exponent", "number"),
    ("granules", "integer"),
];

fn has_type(v: &Value, ty: &str) -> bool {
    match ty.strip_suffix('?') {
        Some(t) => v.is_null() || has_type(v, t),
        None => match ty {
            "string" => v.is_string(),
            "object" => v.is_object(),
            "array" => v.is_array(),
            "bool" => v.is_boolean(),
            "number" => v.is_number(),
            "integer" => v.is_u64(),
            _ => false,
        },
    }
}

fn check_fields(object: &Value, fields: &[(&str, &str)], what: &str) {
    for (name, ty) in fields {
        let v = object
            .get(name)
            .unwrap_or_else(|| panic!("{what}: no field {name}"));
        assert!(has_type(v, ty), "{what}.{name} = {v} is not {ty}");
    }
}

/// Checks a run JSON against section 6; returns its granules.
fn check_run_json(json: &Value, what: &str) -> Vec<Value> {
    check_fields(json, &RUN_FIELDS, what);
    check_fields(&json["chain"], &CHAIN_FIELDS, what);
    assert_eq!(json["version"], env!("CARGO_PKG_VERSION"));
    let granules = json["granules"].as_array().unwrap().clone();
    assert!(!granules.is_empty(), "{what}: no granules");
    for g in &granules {
        check_fields(g, &GRANULE_FIELDS, what);
        let kind = g["kind"].as_str().unwrap();
        assert!(kind == "large" || kind == "small");
        assert_eq!(g["large_index"].is_null(), kind == "small", "{what}: {g}");
    }
    granules
}

/// The reference velocities of the canonical scene at t = 100 (tests/data, exact to ~1e-14).
fn reference_velocities() -> Vec<f64> {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/canonical-decorated-N50-r0.3-t100-velocities.txt"
    );
    fs::read_to_string(path)
        .unwrap()
        .lines()
        .filter(|l| !l.trim().is_empty() && !l.starts_with('#'))
        .map(|l| l.trim().parse().unwrap())
        .collect()
}

#[test]
fn json_of_the_canonical_scene_has_every_field() {
    let dir = tempfile::tempdir().unwrap();
    let json_path = dir.path().join("canonical.json");
    let out = decochain(&[
        "run",
        &scene_path("canonical"),
        "--json",
        path_str(&json_path),
    ]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json = read_json(&json_path);
    let granules = check_run_json(&json, "canonical");
    assert_eq!(json["chain"]["kind"], "decorated");
    assert_eq!(json["chain"]["large"], 50);
    assert_eq!(json["chain"]["small_radius"], 0.3);
    assert_eq!(json["chain"]["granules"], 99);
    assert_eq!(json["method"], "dop853");
    assert_eq!(json["rtol"], 1e-10);
    assert_eq!(json["atol"], 1e-10);
    assert_eq!(json["t_end"], 100.0);
    assert_eq!(json["stop_reason"], "time_reached");
    assert_eq!(json["completed"], true);
    assert_eq!(granules.len(), 99);
    for (i, g) in granules.iter().enumerate() {
        assert_eq!(g["index"], i + 1);
    }
    // The velocities are the run's, granule by granule: against the reference solution, far
    // looser than the integrator's own accuracy tests.
    for (g, v_ref) in granules.iter().zip(reference_velocities()) {
        let v = g["final_velocity"].as_f64().unwrap();
        assert!(
            (v - v_ref).abs() < 1e-6,
            "granule {}: {v} vs {v_ref}",
            g["index"]
        );
    }
}

#[test]
fn done_when_command_writes_the_json() {
    let dir = tempfile::tempdir().unwrap();
    let json_path = dir.path().join("out.json");
    let out = decochain(&[
        "run",
        "--chain",
        "decorated",
        "--large",
        "50",
        "--small-radius",
        "0.3",
        "--json",
        path_str(&json_path),
    ]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json = read_json(&json_path);
    check_run_json(&json, "flags");
    assert_eq!(json["stop_reason"], "last_contact_opened");
    assert_eq!(json["until"], "last_contact_opened");
}

fn csv_rows(text: &str) -> (Vec<String>, Vec<Vec<String>>) {
    let mut lines = text.lines();
    let header = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    (header, rows)
}

#[test]
fn csv_has_the_json_columns_and_values() {
    let dir = tempfile::tempdir().unwrap();
    let (json_path, csv_path) = (dir.path().join("a.json"), dir.path().join("a.csv"));
    let out = decochain(&[
        "run",
        &scene_path("three-grain"),
        "--json",
        path_str(&json_path),
        "--csv",
        path_str(&csv_path),
    ]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json = read_json(&json_path);
    let granules = check_run_json(&json, "three-grain");
    let (header, rows) = csv_rows(&fs::read_to_string(&csv_path).unwrap());
    let names: Vec<String> = GRANULE_FIELDS.iter().map(|(n, _)| n.to_string()).collect();
    assert_eq!(header, names);
    assert_eq!(rows.len(), granules.len());
    for (row, g) in rows.iter().zip(&granules) {
        assert_eq!(row.len(), header.len());
        for (cell, name) in row.iter().zip(&header) {
            let v = &g[name.as_str()];
            match v {
                Value::Null => assert!(cell.is_empty(), "{name}: {cell}"),
                Value::String(s) => assert_eq!(cell, s),
                // serde_json's default parser may be one ulp off the written shortest form.
                Value::Number(n) => {
                    let (c, j) = (cell.parse::<f64>().unwrap(), n.as_f64().unwrap());
                    assert!(
                        (c - j).abs() <= 4.0 * f64::EPSILON * j.abs(),
                        "{name}: {c} {j}"
                    )
                }
                other => panic!("{name}: unexpected {other}"),
            }
        }
    }
}

#[test]
fn trajectory_has_the_requested_sampling() {
    let dir = tempfile::tempdir().unwrap();
    let (json_path, traj_path) = (dir.path().join("a.json"), dir.path().join("t.csv"));
    let dt = 0.05;
    let out = decochain(&[
        "run",
        &scene_path("three-grain"),
        "--json",
        path_str(&json_path),
        "--trajectory",
        path_str(&traj_path),
        "--sample-dt",
        "0.05",
    ]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let t_end = read_json(&json_path)["t_end"].as_f64().unwrap();
    let (header, rows) = csv_rows(&fs::read_to_string(&traj_path).unwrap());
    assert_eq!(header, ["t", "x_1", "x_2", "x_3", "v_1", "v_2", "v_3"]);
    let values: Vec<Vec<f64>> = rows
        .iter()
        .map(|r| r.iter().map(|c| c.parse().unwrap()).collect())
        .collect();
    for (k, row) in values.iter().enumerate() {
        assert_eq!(row.len(), 7);
        assert!(
            (row[0] - k as f64 * dt).abs() < 1e-12,
            "row {k}: t = {}",
            row[0]
        );
    }
    let last = values.last().unwrap()[0];
    assert!(
        last <= t_end && t_end < last + dt,
        "last sample {last}, t_end {t_end}"
    );
    // The first sample is the initial state: touching, at rest, v_1 = 1.
    assert_eq!(values[0][1..], [0.0, 0.0, 0.0, 1.0, 0.0, 0.0]);
}

fn dir_names(dir: &Path) -> Vec<PathBuf> {
    let mut names: Vec<PathBuf> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    names.sort();
    names
}

#[test]
fn json_is_replaced_atomically() {
    let dir = tempfile::tempdir().unwrap();
    let json_path = dir.path().join("out.json");
    fs::write(&json_path, "old").unwrap();
    let out = decochain(&[
        "run",
        &scene_path("three-grain"),
        "--json",
        path_str(&json_path),
    ]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    check_run_json(&read_json(&json_path), "three-grain");
    // Nothing but the target: the temporary file beside it was renamed over it.
    assert_eq!(dir_names(dir.path()), vec![json_path]);
}

/// A run out of step attempts writes the state it reached: with one step for the chain, the
/// last step's end; with clusters (the default), the last synchronisation point, where every
/// grain's state is known (here the start: the first interval needs more than 5 attempts).
#[test]
fn failed_run_writes_what_was_reached_and_exits_1() {
    for (clusters, reached_past_start) in [("false", true), ("true", false)] {
        let dir = tempfile::tempdir().unwrap();
        let json_path = dir.path().join("out.json");
        let out = decochain(&[
            "run",
            &scene_path("three-grain"),
            "--max-steps",
            "5",
            "--clusters",
            clusters,
            "--json",
            path_str(&json_path),
        ]);
        assert_eq!(out.status.code(), Some(1));
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(stderr.lines().count(), 1, "{stderr}");
        assert!(stderr.contains("step_budget"), "{stderr}");
        let json = read_json(&json_path);
        check_run_json(&json, "three-grain");
        assert_eq!(json["completed"], false);
        assert_eq!(json["stop_reason"], "step_budget");
        assert_eq!(json["clusters"], clusters == "true");
        let t_end = json["t_end"].as_f64().unwrap();
        assert_eq!(
            t_end > 0.0,
            reached_past_start,
            "clusters {clusters}: t_end {t_end}"
        );
    }
}

#[test]
fn effective_run_lists_the_large_granules() {
    let dir = tempfile::tempdir().unwrap();
    let json_path = dir.path().join("eff.json");
    let out = decochain(&[
        "run",
        "--chain",
        "decorated",
        "--large",
        "10",
        "--effective",
        "--json",
        path_str(&json_path),
    ]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json = read_json(&json_path);
    let granules = check_run_json(&json, "effective");
    assert_eq!(json["effective"], true);
    assert_eq!(granules.len(), 10);
    for g in &granules {
        assert_eq!(g["kind"], "large");
        assert_eq!(g["index"], g["large_index"]);
        assert_eq!(g["radius"], 1.0);
    }
}

#[test]
fn physical_units_are_reported_in_both_units() {
    let dir = tempfile::tempdir().unwrap();
    let json_path = dir.path().join("steel.json");
    let out = decochain(&[
        "run",
        &scene_path("steel-beads"),
        "--json",
        path_str(&json_path),
    ]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json = read_json(&json_path);
    let granules = check_run_json(&json, "steel-beads");
    let units = &json["chain"]["units"];
    assert_eq!(units["radius"], 4.76e-3);
    let scales = &units["scales"];
    let time = scales["time"].as_f64().unwrap();
    let t_end_si = json["t_end_si"].as_f64().unwrap();
    assert!((t_end_si / (json["t_end"].as_f64().unwrap() * time) - 1.0).abs() < 1e-15);
    for g in &granules {
        let si = &g["si"];
        let v = g["final_velocity"].as_f64().unwrap();
        let si_v = si["final_velocity"].as_f64().unwrap();
        assert!((si_v - 0.1 * v).abs() <= 1e-15 * v.abs(), "{si_v} vs {v}");
        let ratio = si["radius"].as_f64().unwrap() / g["radius"].as_f64().unwrap();
        assert!((ratio / 4.76e-3 - 1.0).abs() < 1e-15);
    }
}

#[test]
fn every_scene_file_produces_the_json() {
    let dir = tempfile::tempdir().unwrap();
    for (name, _) in SCENES {
        let json_path = dir.path().join(format!("{name}.json"));
        let out = decochain(&["run", &scene_path(name), "--json", path_str(&json_path)]);
        assert_eq!(
            out.status.code(),
            Some(0),
            "{name}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let json = read_json(&json_path);
        check_run_json(&json, name);
        assert_eq!(json["completed"], true, "{name}");
    }
}

#[test]
fn scenes_that_ask_for_it_stop_when_the_observable_is_known() {
    for name in ["figure6-r0.3", "figure8-r0.3"] {
        let scene = decochain::scene::Scene::named(name).unwrap();
        let outcome = scene.run().unwrap();
        assert_eq!(outcome.run.stop.name(), "observable_known", "{name}");
        let large: Vec<_> = outcome.granules.iter().collect();
        assert_eq!(large.len(), 50, "{name}");
        for g in &large[1..] {
            assert!(g.arrival_time.is_some(), "{name}: granule {}", g.index);
            assert!(
                g.peak_velocity.is_none(),
                "{name}: peaks were not asked for"
            );
        }
    }
}

fn parse_run(args: &[&str]) -> decochain::cli::RunArgs {
    let mut argv = vec!["decochain", "run"];
    argv.extend_from_slice(args);
    match <Cli as clap::Parser>::try_parse_from(argv).unwrap().command {
        Sub::Run(run) => *run,
        other => panic!("{other:?}"),
    }
}

#[test]
fn without_scene_or_chain_the_canonical_scene_runs() {
    let scene = scene_of(&parse_run(&[])).unwrap();
    assert_eq!(scene.name, "canonical");
    assert_eq!(scene.chain.len(), 99);
    // Flags override it.
    let scene = scene_of(&parse_run(&["--small-radius", "0.2", "--t-end", "10"])).unwrap();
    assert_eq!(scene.chain.radii()[1], 0.2);
    assert_eq!(
        scene.settings.until,
        decochain::integrate::Until::Time(10.0)
    );
    // With --chain, the documented defaults instead.
    let scene = scene_of(&parse_run(&["--chain", "tapered"])).unwrap();
    assert_eq!(scene.name, "flags");
    assert_eq!(scene.chain.len(), 99);
    assert_eq!(
        scene.settings.until,
        decochain::integrate::Until::LastContactOpened
    );
    // An embedded scene by name.
    let scene = scene_of(&parse_run(&["figure6-r0.4"])).unwrap();
    assert_eq!(scene.chain.radii()[1], 0.4);
}

/// This effective-chain run at the validity sweep's crossing radius was reported as ending in
/// `step_underflow` (by the chain claims, worked around in the sweep). It does not reproduce
/// on the command line, neither at commit 0a825a1 nor now (it completes in 1399 steps): kept
/// so that the command the report names keeps completing.
#[test]
fn the_effective_chain_at_the_crossing_radius_completes() {
    let out = decochain(&[
        "run",
        "error",
        "--small-radius",
        "0.4205964467849784",
        "--effective",
        "--effective-start",
        "momentum_matched",
        "--rtol",
        "1.0000000000000001e-11",
    ]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{text}");
    assert!(text.contains("(last_contact_opened)"), "{text}");
}

/// Clusters are the default wherever they are allowed (DOP853), and off without error where
/// they are not (Verlet).
#[test]
fn clusters_are_on_by_default_with_dop853_and_off_with_verlet() {
    for (method, clusters, step) in [
        ("dop853", true, &[][..]),
        ("verlet", false, &["--dt", "1e-3"]),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let json_path = dir.path().join("out.json");
        let mut args = vec!["run", "canonical", "--method", method, "--t-end", "1"];
        args.extend_from_slice(step);
        args.extend_from_slice(&["--json", path_str(&json_path)]);
        let out = decochain(&args);
        assert_eq!(out.status.code(), Some(0), "{method}");
        assert_eq!(read_json(&json_path)["clusters"], clusters, "{method}");
    }
}

#[test]
fn two_small_granules_per_gap_run_exact_and_effective() {
    // N = 10 large granules, M = 2 small of radius 0.2 per gap: 10 + 9 * 2 = 28 granules
    // exact, 10 effective ones.
    let dir = tempfile::tempdir().unwrap();
    for (effective, granules) in [(false, 28), (true, 10)] {
        let json_path = dir.path().join(format!("out-{effective}.json"));
        let mut args = vec![
            "run",
            "--chain",
            "decorated",
            "--large",
            "10",
            "--smalls",
            "2",
            "--small-radius",
            "0.2",
            "--json",
            path_str(&json_path),
        ];
        if effective {
            args.push("--effective");
        }
        let out = decochain(&args);
        assert_eq!(
            out.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let json = read_json(&json_path);
        let rows = check_run_json(&json, "flags");
        assert_eq!(json["effective"], effective);
        assert_eq!(json["chain"]["granules"], 28);
        assert_eq!(json["chain"]["decoration"]["smalls"], 2);
        assert_eq!(rows.len(), granules);
        assert_eq!(json["completed"], true);
    }
}

#[test]
fn decoration_flags_in_a_scene_file() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("scene.toml");
    fs::write(
        &scene,
        "[chain]\nkind = \"decorated\"\nlarge = 6\nsmalls = 3\n\
         small_radius_range = [0.1, 0.4]\nseed = 5\npattern = [\"L\", \"L\", \"S\"]\n",
    )
    .unwrap();
    let json_path = dir.path().join("out.json");
    let out = decochain(&["run", path_str(&scene), "--json", path_str(&json_path)]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // L L S L L S L L: 6 large granules, 2 gaps of 3 small ones.
    let chain = &read_json(&json_path)["chain"];
    assert_eq!(chain["granules"], 12);
    // The JSON carries the recipe, enough to build the same chain again.
    let decoration = &chain["decoration"];
    assert_eq!(decoration["smalls"], 3);
    assert_eq!(
        decoration["sizes"],
        serde_json::json!({"kind": "random", "lo": 0.1, "hi": 0.4, "seed": 5})
    );
    assert_eq!(
        decoration["pattern"],
        serde_json::json!(["large", "large", "small"])
    );
}

#[test]
fn smalls_1_runs_exactly_the_default_decorated_chain() {
    // Same chain, same run: the JSON differs only in wall_seconds.
    let dir = tempfile::tempdir().unwrap();
    let run = |extra: &[&str], name: &str| {
        let json_path = dir.path().join(name);
        let mut args = vec!["run", "--chain", "decorated", "--large", "12", "--json"];
        args.push(path_str(&json_path));
        args.extend_from_slice(extra);
        let out = decochain(&args);
        assert_eq!(out.status.code(), Some(0));
        let mut json = read_json(&json_path);
        json.as_object_mut().unwrap().remove("wall_seconds");
        json
    };
    let today = run(&[], "today.json");
    assert_eq!(run(&["--smalls", "1"], "smalls.json"), today);
    assert_eq!(
        run(&["--smalls", "1", "--small-radius", "0.3"], "r.json"),
        today
    );
}
