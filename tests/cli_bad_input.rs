//! Bad input to `decochain run`: each case exits with status 2, prints exactly one line on
//! stderr naming the field and the allowed range, does not panic, and writes no output file
//! (not even a partial or temporary one). None of these runs reaches the integrator.

use std::fs;
use std::path::Path;
use std::process::Command;

/// Runs `decochain run ARGS --json D/out.json --csv D/out.csv` with D an empty directory and
/// checks the contract; `field` must appear in the message.
pub(crate) fn rejects(args: &[&str], field: &str) {
    let out_dir = tempfile::tempdir().unwrap();
    let json = out_dir.path().join("out.json");
    let csv = out_dir.path().join("out.csv");
    let output = Command::new(env!("CARGO_BIN_EXE_decochain"))
        .arg("run")
        .args(args)
        .arg("--json")
        .arg(&json)
        .arg("--csv")
        .arg(&csv)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "{args:?}: {stderr}");
    let lines: Vec<&str> = stderr.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(lines.len(), 1, "{args:?}: not one line: {stderr}");
    let line = lines[0];
    assert!(
        line.contains(field),
        "{args:?}: '{line}' does not name {field}"
    );
    let range = line
        .split_once("allowed")
        .or_else(|| line.split_once("expected"))
        .map(|(_, rest)| rest.trim_start_matches(':').trim());
    assert!(
        range.is_some_and(|r| !r.is_empty()),
        "{args:?}: '{line}' gives no allowed range"
    );
    assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
    assert!(output.stdout.is_empty(), "{args:?}: wrote to stdout");
    let left: Vec<_> = fs::read_dir(out_dir.path()).unwrap().collect();
    assert!(left.is_empty(), "{args:?}: left files {left:?}");
}

/// As [`rejects`], for a scene file with this TOML text.
pub(crate) fn rejects_scene(toml: &str, extra: &[&str], field: &str) {
    let scene_dir = tempfile::tempdir().unwrap();
    let scene = scene_dir.path().join("scene.toml");
    fs::write(&scene, toml).unwrap();
    let mut args = vec![scene.to_str().unwrap()];
    args.extend_from_slice(extra);
    rejects(&args, field);
}

#[test]
fn negative_radius() {
    rejects(&["--chain", "custom", "--radii", "1,-0.2,1"], "radius");
    rejects(
        &["--chain", "decorated", "--small-radius", "-0.3"],
        "small-radius",
    );
    rejects(&["--chain", "custom", "--radii", "-1,0.2,1"], "radius");
}

#[test]
fn zero_radius() {
    rejects(
        &["--chain", "decorated", "--small-radius", "0"],
        "small-radius",
    );
    rejects(&["--chain", "custom", "--radii", "1,0,1"], "radius");
}

#[test]
fn nan_radius() {
    rejects(
        &["--chain", "three-grain", "--small-radius", "NaN"],
        "small-radius",
    );
    rejects(&["--chain", "custom", "--radii", "1,NaN,1"], "radius");
}

#[test]
fn taper_too_large_for_n() {
    // 1 - S (N - 1) = 1 - 0.03 * 49 < 0.
    rejects(
        &["--chain", "tapered", "--large", "50", "--taper", "0.03"],
        "taper",
    );
    rejects(&["--chain", "tapered", "--taper", "-0.01"], "taper");
}

#[test]
fn exponent_not_above_one() {
    rejects(&["--chain", "decorated", "--exponent", "1"], "exponent");
    rejects(&["--chain", "decorated", "--exponent", "0.5"], "exponent");
    rejects(&["--chain", "decorated", "--exponent", "NaN"], "exponent");
}

#[test]
fn no_granules() {
    rejects(&["--chain", "decorated", "--large", "0"], "large");
    rejects(&["--chain", "monodisperse", "--large", "0"], "large");
    rejects(&["--chain", "decorated", "--large", "-3"], "large");
}

#[test]
fn unknown_chain_kind() {
    rejects(&["--chain", "hexagonal"], "chain");
    rejects_scene("[chain]\nkind = \"hexagonal\"\n", &[], "chain.kind");
}

#[test]
fn malformed_toml() {
    rejects_scene("[chain\nkind = \"decorated\"\n", &[], "line 1");
    rejects_scene("[chain]\nlarge = = 5\n", &[], "line 2");
}

#[test]
fn unknown_toml_field() {
    rejects_scene("[chain]\nkind = \"decorated\"\nbogus = 3\n", &[], "bogus");
    rejects_scene("[chaim]\nkind = \"decorated\"\n", &[], "chaim");
    rejects_scene("[units]\nradius = 1e-3\ncolour = 1\n", &[], "colour");
}

#[test]
fn wrong_toml_type() {
    rejects_scene("[chain]\nlarge = \"many\"\n", &[], "chain.large");
    rejects_scene("[chain]\nlarge = -5\n", &[], "chain.large");
}

#[test]
fn rtol_outside_unit_interval() {
    for rtol in ["0", "1", "1.5", "-1e-3", "NaN"] {
        rejects(&["--chain", "decorated", "--rtol", rtol], "rtol");
    }
    rejects(&["--chain", "decorated", "--atol", "2"], "atol");
    rejects_scene("[integrator]\nrtol = 0.0\n", &[], "rtol");
}

#[test]
fn negative_t_end() {
    rejects(&["--chain", "decorated", "--t-end", "-5"], "t-end");
    rejects(&["--chain", "decorated", "--t-end=-5"], "t-end");
    rejects(&["--chain", "decorated", "--t-end", "0"], "t-end");
    rejects_scene("[observe]\nt_end = -1.0\n", &[], "t-end");
    rejects_scene("[observe]\nuntil = \"time\"\n", &[], "t-end");
}

#[test]
fn unparseable_radii_list() {
    rejects(&["--chain", "custom", "--radii", "1,abc,1"], "radii");
    rejects(&["--chain", "custom", "--radii", "1,,1"], "radii");
    rejects(&["--chain", "custom", "--radii", "1"], "radii");
    rejects(&["--chain", "custom"], "radii");
}

#[test]
fn kinds_of_another_length() {
    rejects(
        &["--chain", "custom", "--radii", "1,0.2,1", "--kinds", "L,S"],
        "kinds",
    );
    rejects(
        &[
            "--chain", "custom", "--radii", "1,0.2,1", "--kinds", "L,X,L",
        ],
        "kinds",
    );
}

#[test]
fn flag_that_does_not_apply() {
    rejects(
        &["--chain", "monodisperse", "--small-radius", "0.3"],
        "small-radius",
    );
    rejects(&["--chain", "decorated", "--taper", "0.01"], "taper");
    rejects(&["--chain", "three-grain", "--large", "5"], "large");
    rejects(&["--chain", "decorated", "--radii", "1,0.3,1"], "radii");
    rejects(&["--chain", "decorated", "--dt", "0.01"], "dt");
    rejects(
        &[
            "--chain",
            "decorated",
            "--method",
            "verlet",
            "--dt",
            "0.01",
            "--rtol",
            "1e-8",
        ],
        "rtol",
    );
    rejects(&["--chain", "monodisperse", "--effective"], "effective");
    rejects(
        &["--chain", "decorated", "--effective-start", "paper"],
        "effective-start",
    );
    rejects_scene(
        "[chain]\nkind = \"monodisperse\"\nsmall_radius = 0.3\n",
        &[],
        "small-radius",
    );
}

#[test]
fn verlet_without_dt() {
    rejects(&["--chain", "decorated", "--method", "verlet"], "dt");
    rejects(
        &["--chain", "decorated", "--method", "verlet", "--dt", "-0.1"],
        "dt",
    );
}

#[test]
fn trajectory_needs_a_positive_sampling_period() {
    let dir = tempfile::tempdir().unwrap();
    let traj = dir.path().join("t.csv");
    let traj = traj.to_str().unwrap();
    rejects(&["--chain", "decorated", "--trajectory", traj], "sample-dt");
    rejects(
        &[
            "--chain",
            "decorated",
            "--trajectory",
            traj,
            "--sample-dt",
            "0",
        ],
        "sample-dt",
    );
    assert!(!Path::new(traj).exists());
}

#[test]
fn observation_out_of_range() {
    rejects(&["--chain", "decorated", "--grains", "0,5"], "grains");
    rejects(
        &["--chain", "decorated", "--large", "5", "--grains", "10"],
        "grains",
    );
    rejects(&["--chain", "decorated", "--grains", "1,x"], "grains");
    rejects(
        &["--chain", "decorated", "--until", "observable_known"],
        "until",
    );
    rejects(
        &["--chain", "decorated", "--quantities", "speed"],
        "quantities",
    );
    rejects(&["--chain", "decorated", "--max-steps", "0"], "max-steps");
}

#[test]
fn physical_units_out_of_range() {
    let units = |field: &str, value: &str| {
        let mut text = String::from("[units]\n");
        for (k, v) in [
            ("radius", "4.76e-3"),
            ("density", "7850.0"),
            ("youngs_modulus", "200e9"),
            ("poisson_ratio", "0.3"),
            ("impact_velocity", "0.1"),
        ] {
            let v = if k == field { value } else { v };
            if !v.is_empty() {
                text += &format!("{k} = {v}\n");
            }
        }
        text
    };
    rejects_scene(&units("radius", "-1e-3"), &[], "units.radius");
    rejects_scene(&units("density", "0.0"), &[], "units.density");
    rejects_scene(&units("youngs_modulus", "nan"), &[], "units.youngs_modulus");
    rejects_scene(&units("poisson_ratio", "0.7"), &[], "units.poisson_ratio");
    rejects_scene(
        &units("impact_velocity", "-0.1"),
        &[],
        "units.impact_velocity",
    );
    rejects_scene(&units("density", ""), &[], "units.density");
    rejects_scene(
        &(units("radius", "1e-3") + "[chain]\nexponent = 2.0\n"),
        &[],
        "exponent",
    );
}

#[test]
fn unreadable_scene_and_bad_targets() {
    rejects(&["/no/such/scene.toml"], "scene");
    rejects(&["--bogus-flag"], "bogus-flag");
    let out = Command::new(env!("CARGO_BIN_EXE_decochain"))
        .args([
            "run",
            "--chain",
            "decorated",
            "--json",
            "/no/such/dir/out.json",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(stderr.contains("json"), "{stderr}");
}

#[test]
fn decoration_out_of_range() {
    rejects(&["--chain", "decorated", "--smalls", "0"], "smalls");
    rejects(
        &[
            "--chain",
            "decorated",
            "--smalls",
            "2",
            "--small-radii",
            "0.2",
        ],
        "small-radii",
    );
    rejects(
        &[
            "--chain",
            "decorated",
            "--small-radii",
            "0.2,-0.1",
            "--smalls",
            "2",
        ],
        "small-radii",
    );
    rejects(
        &["--chain", "decorated", "--small-radius-range", "0.4,0.1"],
        "small-radius-range",
    );
    rejects(
        &[
            "--chain",
            "decorated",
            "--small-radius-range",
            "0.1,0.2,0.3",
        ],
        "small-radius-range",
    );
    rejects(&["--chain", "decorated", "--seed", "3"], "seed");
    rejects(&["--chain", "decorated", "--pattern", "L,S,S"], "pattern");
    rejects(&["--chain", "decorated", "--pattern", "S,L"], "pattern");
    rejects(
        &[
            "--chain",
            "decorated",
            "--small-radius",
            "0.2",
            "--small-radii",
            "0.2",
        ],
        "small-radii",
    );
    rejects(&["--chain", "tapered", "--smalls", "2"], "smalls");
    rejects_scene(
        "[chain]\nkind = \"decorated\"\npattern = [\"L\", \"S\", \"S\"]\n",
        &[],
        "pattern",
    );
}

/// A flag given last without its value says that a value is required and what it may be.
#[test]
fn flag_without_value() {
    for (flag, message) in [
        ("--rtol", "rtol: a value is required, allowed: 0 < rtol < 1"),
        (
            "--chain",
            "chain: a value is required, allowed: monodisperse, three-grain",
        ),
        (
            "--json",
            "json: a value is required, allowed: see decochain run --help",
        ),
    ] {
        let out = Command::new(env!("CARGO_BIN_EXE_decochain"))
            .args(["run", flag])
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{flag}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(stderr.lines().count(), 1, "{flag}: {stderr}");
        assert!(stderr.contains(message), "{flag}: {stderr}");
        assert!(out.stdout.is_empty(), "{flag}: wrote to stdout");
    }
}
