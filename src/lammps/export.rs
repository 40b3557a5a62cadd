//! `decochain lammps export`: a scene as a LAMMPS input script, data file, and the scene file
//! `compare` reads back.
//!
//! Every number of the input script follows from the scene; its comments say how (the
//! template [`INPUT_TEMPLATE`]). Rescaled scenes use `units lj` (the rescaled units are
//! dimensionless); scenes with physical units use `units si` (m, kg, s, N).

use super::{
    LammpsError, BYTES_PER_ATOM_LINE, DATA_FILE, DUMP_FILE, INPUT_FILE, MAX_DUMP_BYTES,
    RADIUS_SCALE, SAMPLE_INTERVAL, SCENE_FILE,
};
use crate::chain::Kind;
use crate::integrate::Until;
use crate::output;
use crate::scene::Scene;
use crate::units::{PhysicalUnits, Scales, HERTZ_EXPONENT};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;

/// The input script, with `{name}` placeholders filled by [`Export::input`].
pub const INPUT_TEMPLATE: &str = "\
# LAMMPS input written by decochain {version} (`decochain lammps export`) for the scene
# \"{scene}\": {description}
# Run it in this directory: lmp -in in.lammps (or mpirun -np 2 lmp -in in.lammps).
#
# The model is the paper's eq:motion_rescaled: nearest neighbours only, the one-sided Hertz
# force F = a r_k d^{3/2} with r_k = sqrt(2 R_k R_{k+1} / (R_k + R_{k+1})), d the overlap.
# {units_note}
units {units}
atom_style sphere
dimension 3
# x is the chain's axis, shrink-wrapped so that no granule leaves the box however far the
# chain moves; every centre has y = z = 0.
boundary s f f
# gran/hertz/history needs the velocities of ghost atoms and newton off for its contacts.
newton off
comm_modify vel yes
# Under MPI the chain is cut along its axis only.
processors * 1 1
read_data data.lammps
# Masses per atom type (one type per distinct radius): {mass_note}. Set here rather than
# from a density and the scaled radius, which would give other masses.
{masses}
# LAMMPS's Hertz force is kn d sqrt(d R_i R_j / (R_i + R_j)). The radii of data.lammps are
# the scene's times lambda = {lambda}
# (100 rescaled length units; positions are not scaled: overlaps stay the scene's), so that
# the two large neighbours of a small granule, 2 lambda r apart at contact, never touch. kn = a sqrt(2 / lambda) = {kn} with a = {a} then gives a r_k d^{3/2}.
# Tangential stiffness, damping and friction are zero: elastic, frictionless contacts.
pair_style gran/hertz/history {kn} 0.0 0.0 0.0 0.0 0
pair_coeff * *
# Skin: half the smallest scaled radius; the lists are checked every step.
neighbor {skin} bin
neigh_modify delay 0 every 1 check yes
# Velocity Verlet: the scheme of `decochain run --method verlet --dt {dt}` (scene.toml).
fix integrate all nve/sphere
# dt = {dt} in rescaled time{dt_note}.
timestep {timestep}
# Every granule's position, velocity and force every K = {every} steps (a sample every
# {sample_interval} in rescaled time, the finest from 0.01 on that keeps the dump under 50 MB:
# at most {megabytes} MB), at 17 significant digits: the default 6 would hide the differences
# `decochain lammps compare` measures. It recomputes the K steps between two samples with
# velocity Verlet, so K sets only how often LAMMPS re-anchors that, not the accuracy.
dump trajectory all custom {every} dump.lammpstrj id x vx fx
dump_modify trajectory sort id time yes format float %.17g
thermo {thermo}
# t_end = {t_end} (rescaled) is {steps} steps of dt.
run {steps}
";

/// An export: the three files' texts, and the numbers they follow from.
#[derive(Debug, Clone)]
pub struct Export {
    /// The scene's name.
    pub scene: String,
    /// Time step (rescaled).
    pub dt: f64,
    /// Run length (rescaled).
    pub t_end: f64,
    /// Number of steps.
    pub steps: u64,
    /// Steps between two dumped samples (`K`).
    pub every: u64,
    /// The estimated size of the dump (bytes).
    pub dump_bytes: f64,
    /// `in.lammps`.
    pub input: String,
    /// `data.lammps`.
    pub data: String,
    /// `scene.toml`.
    pub scene_toml: String,
}

/// The numbers that differ between rescaled and SI units.
struct UnitSystem {
    /// `lj` or `si`.
    name: &'static str,
    /// Hertz's `a` (1 rescaled, Pa in SI).
    a: f64,
    /// Time of one rescaled unit (1, or s).
    time: f64,
    /// Velocity of one rescaled unit.
    velocity: f64,
    /// The factor `lambda` of the radii: [`RADIUS_SCALE`] rescaled length units of the
    /// scene, whatever the units (in SI units `RADIUS_SCALE` times the length scale over
    /// `R'_1`), so that the gap between two large neighbours of a small granule measured in
    /// overlaps is the same in both, and the centres are no larger than that needs (their
    /// round-off is the round-off of LAMMPS's overlaps).
    lambda: f64,
    /// The radii (rescaled, or m) and masses (rescaled, or kg).
    radii: Vec<f64>,
    masses: Vec<f64>,
}

impl UnitSystem {
    fn of(scene: &Scene, scales: Option<(PhysicalUnits, Scales)>) -> UnitSystem {
        let chain = &scene.chain;
        match scales {
            None => UnitSystem {
                name: "lj",
                a: 1.0,
                time: 1.0,
                velocity: 1.0,
                lambda: RADIUS_SCALE,
                radii: chain.radii().to_vec(),
                masses: chain.masses().to_vec(),
            },
            Some((units, s)) => UnitSystem {
                name: "si",
                a: s.hertz_a,
                time: s.time,
                velocity: s.velocity,
                lambda: RADIUS_SCALE * s.length / units.radius,
                radii: units.radii(chain),
                masses: units
                    .radii(chain)
                    .iter()
                    .map(|&r| crate::units::sphere_mass(units.density, r))
                    .collect(),
            },
        }
    }
}

/// The scene file written beside the LAMMPS files: the chain as a custom chain of its radii
/// and kinds (the exact radii, whatever recipe made them), velocity Verlet at the LAMMPS time
/// step, until the LAMMPS run's end.
#[derive(Serialize)]
struct SceneToml {
    description: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    figure: Option<String>,
    chain: ChainToml,
    integrator: IntegratorToml,
    observe: ObserveToml,
    #[serde(skip_serializing_if = "Option::is_none")]
    units: Option<PhysicalUnits>,
}

#[derive(Serialize)]
struct ChainToml {
    kind: &'static str,
    exponent: f64,
    radii: Vec<f64>,
    kinds: Vec<&'static str>,
}

#[derive(Serialize)]
struct IntegratorToml {
    method: &'static str,
    dt: f64,
}

#[derive(Serialize)]
struct ObserveToml {
    until: &'static str,
    t_end: f64,
}

/// The scene name's first line in `scene.toml`: `# scene: NAME`.
pub const SCENE_NAME_PREFIX: &str = "# scene: ";

/// Whether `a` is a whole multiple of `b` to 1e-9 relative; the multiple.
fn whole_multiple(a: f64, b: f64) -> Option<u64> {
    let ratio = a / b;
    let n = ratio.round();
    ((ratio - n).abs() <= 1e-9 * ratio.max(1.0) && n >= 1.0).then_some(n as u64)
}

/// The export of `scene` at time step `dt` with a sample every `sample_dt` (default
/// [`SAMPLE_INTERVAL`]), both in rescaled time.
///
/// # Errors
/// [`LammpsError::Exponent`] for an exponent other than 5/2, [`LammpsError::Effective`] for
/// an effective chain, [`LammpsError::Dt`] and [`LammpsError::StepsNotWhole`] for a time step
/// that is missing, not positive or does not divide the run, [`LammpsError::SampleInterval`]
/// and [`LammpsError::DumpTooLarge`] for the sampling, and [`LammpsError::Reference`] when the
/// scene ends on an event and our run to find its end fails.
pub fn export(
    scene: &Scene,
    dt: Option<f64>,
    sample_dt: Option<f64>,
) -> Result<Export, LammpsError> {
    let n = scene.chain.exponent();
    if n != HERTZ_EXPONENT {
        return Err(LammpsError::Exponent { value: n });
    }
    if scene.effective.is_some() {
        return Err(LammpsError::Effective);
    }
    let dt = match dt {
        Some(dt) if dt.is_finite() && dt > 0.0 => dt,
        other => return Err(LammpsError::Dt { value: other }),
    };
    let t_end = run_length(scene, sample_dt.unwrap_or(SAMPLE_INTERVAL).max(dt))?;
    let steps = whole_multiple(t_end, dt).ok_or(LammpsError::StepsNotWhole {
        t_end,
        dt,
        ratio: t_end / dt,
    })?;
    let granules = scene.chain.len();
    let bytes = |every: u64| (steps / every + 1) as f64 * granules as f64 * BYTES_PER_ATOM_LINE;
    let every = match sample_dt {
        Some(sample) => whole_multiple(sample, dt)
            .filter(|k| steps % k == 0)
            .ok_or(LammpsError::SampleInterval { value: sample, dt })?,
        // The finest sampling from SAMPLE_INTERVAL on that divides the run and keeps the dump
        // within MAX_DUMP_BYTES.
        None => {
            let first = (SAMPLE_INTERVAL / dt).round().max(1.0) as u64;
            (first..=steps)
                .find(|&k| steps % k == 0 && bytes(k) <= MAX_DUMP_BYTES)
                .unwrap_or(steps)
        }
    };
    let sample = every as f64 * dt;
    let samples = steps / every + 1;
    let dump_bytes = bytes(every);
    if dump_bytes > MAX_DUMP_BYTES {
        return Err(LammpsError::DumpTooLarge {
            samples,
            granules,
            megabytes: dump_bytes / 1e6,
        });
    }
    let units = scene.units.map(|u| (u, u.scales()));
    let system = UnitSystem::of(scene, units);
    let export = Export {
        scene: scene.name.clone(),
        dt,
        t_end,
        steps,
        every,
        dump_bytes,
        input: String::new(),
        data: data_file(scene, &system),
        scene_toml: scene_toml(scene, dt, t_end)?,
    };
    let input = input_file(scene, &system, &export, sample);
    Ok(Export { input, ..export })
}

/// The run's length: the scene's end time, or, for a scene that ends on an event, the time
/// our integrator finds for it, rounded up to a whole sample.
fn run_length(scene: &Scene, sample: f64) -> Result<f64, LammpsError> {
    if let Until::Time(t) = scene.settings.until {
        return Ok(t);
    }
    let outcome = scene.run()?;
    if !outcome.completed() {
        return Err(LammpsError::Reference(format!(
            "finding the scene's end: {} at t = {}",
            outcome.run.stop.name(),
            outcome.run.state.t
        )));
    }
    Ok((outcome.run.state.t / sample).ceil() * sample)
}

/// Replaces every `{key}` of `template` by its value.
pub(crate) fn fill(template: &str, values: &[(&str, String)]) -> String {
    values
        .iter()
        .fold(template.to_string(), |text, (key, value)| {
            text.replace(&format!("{{{key}}}"), value)
        })
}

/// The atom types: one per distinct radius, in order of first appearance; type of each
/// granule (from 1).
fn atom_types(radii: &[f64]) -> (Vec<f64>, Vec<usize>) {
    let mut distinct: Vec<f64> = Vec::new();
    let types = radii
        .iter()
        .map(|&r| match distinct.iter().position(|&d| d == r) {
            Some(t) => t + 1,
            None => {
                distinct.push(r);
                distinct.len()
            }
        })
        .collect();
    (distinct, types)
}

fn input_file(scene: &Scene, system: &UnitSystem, export: &Export, sample: f64) -> String {
    let (distinct, types) = atom_types(&system.radii);
    let mut masses = String::new();
    for t in 1..=distinct.len() {
        let i = types.iter().position(|&x| x == t).unwrap_or(0);
        let _ = writeln!(masses, "set type {t} mass {:e}", system.masses[i]);
    }
    let min_radius = system.radii.iter().copied().fold(f64::INFINITY, f64::min);
    let (units_note, mass_note, dt_note) = if system.name == "si" {
        (
            "Physical units (units si: m, kg, s, N): a is Hertz's constant sqrt(2) E / (3 (1 - nu^2)) of [units].".to_string(),
            "(4/3) pi rho R'^3 (kg)".to_string(),
            format!(", times the time scale {:e} s", system.time),
        )
    } else {
        (
            "Rescaled units (units lj, every quantity dimensionless): a = 1, R_1 = 1, v_1(0) = 1."
                .to_string(),
            "m = R^3".to_string(),
            String::new(),
        )
    };
    fill(
        INPUT_TEMPLATE,
        &[
            ("version", env!("CARGO_PKG_VERSION").to_string()),
            ("scene", scene.name.clone()),
            ("description", scene.description.clone().unwrap_or_default()),
            ("units_note", units_note),
            ("units", system.name.to_string()),
            ("mass_note", mass_note),
            ("masses", masses.trim_end().to_string()),
            ("lambda", format!("{:e}", system.lambda)),
            (
                "kn",
                format!("{:e}", system.a * (2.0 / system.lambda).sqrt()),
            ),
            ("a", format!("{:e}", system.a)),
            ("skin", format!("{:e}", 0.5 * system.lambda * min_radius)),
            ("dt", format!("{}", export.dt)),
            ("dt_note", dt_note),
            ("timestep", format!("{:e}", export.dt * system.time)),
            ("every", export.every.to_string()),
            ("sample_interval", format!("{sample}")),
            ("megabytes", format!("{:.0}", export.dump_bytes / 1e6)),
            ("thermo", (export.steps / 10).max(1).to_string()),
            ("t_end", format!("{}", export.t_end)),
            ("steps", export.steps.to_string()),
        ],
    )
}

/// The data file: one atom per granule on the x axis, touching its neighbours, granule 1
/// moving with the impact velocity.
fn data_file(scene: &Scene, system: &UnitSystem) -> String {
    let radii = &system.radii;
    let (distinct, types) = atom_types(radii);
    let scaled: Vec<f64> = radii.iter().map(|r| r * system.lambda).collect();
    let centres = touching_centres(&scaled);
    let max_radius = scaled.iter().copied().fold(0.0, f64::max);
    let last = centres.len() - 1;
    let mut text = format!(
        "LAMMPS data file written by decochain: scene \"{}\", radii times lambda = {:e}, \
         units {}\n\n{} atoms\n{} atom types\n\n{:e} {:e} xlo xhi\n{:e} {:e} ylo yhi\n{:e} {:e} zlo zhi\n\n\
         Atoms # sphere\n\n",
        scene.name,
        system.lambda,
        system.name,
        radii.len(),
        distinct.len(),
        -scaled[0],
        centres[last] + scaled[last],
        -max_radius,
        max_radius,
        -max_radius,
        max_radius,
    );
    // The density column is a placeholder: the input script sets the masses per type.
    for (i, (&c, &d)) in centres.iter().zip(&scaled).enumerate() {
        let _ = writeln!(text, "{} {} {:e} 1 {:e} 0 0", i + 1, types[i], 2.0 * d, c);
    }
    text.push_str("\nVelocities\n\n");
    for i in 0..radii.len() {
        let v = if i == 0 { system.velocity } else { 0.0 };
        let _ = writeln!(text, "{} {:e} 0 0 0 0 0", i + 1, v);
    }
    text
}

/// Centres of touching spheres of these radii on the x axis, the first at 0.
fn touching_centres(radii: &[f64]) -> Vec<f64> {
    let mut x = 0.0;
    radii
        .iter()
        .enumerate()
        .map(|(i, r)| {
            if i > 0 {
                x += radii[i - 1] + r;
            }
            x
        })
        .collect()
}

/// The granules' centres at rest in the data file of `scene`'s export (LAMMPS's units).
pub fn initial_centres(scene: &Scene) -> Vec<f64> {
    let system = UnitSystem::of(scene, scene.units.map(|u| (u, u.scales())));
    let scaled: Vec<f64> = system.radii.iter().map(|r| r * system.lambda).collect();
    touching_centres(&scaled)
}

fn scene_toml(scene: &Scene, dt: f64, t_end: f64) -> Result<String, LammpsError> {
    let toml = SceneToml {
        description: format!(
            "the scene {} as exported to LAMMPS: {}",
            scene.name,
            scene.description.clone().unwrap_or_default()
        ),
        figure: scene.figure.clone(),
        chain: ChainToml {
            kind: "custom",
            exponent: scene.chain.exponent(),
            radii: scene.chain.radii().to_vec(),
            kinds: scene
                .chain
                .kinds()
                .iter()
                .map(|k| match k {
                    Kind::Large => "L",
                    Kind::Small => "S",
                })
                .collect(),
        },
        integrator: IntegratorToml {
            method: "verlet",
            dt,
        },
        observe: ObserveToml {
            until: "time",
            t_end,
        },
        units: scene.units,
    };
    let body = toml::to_string(&toml).map_err(|e| LammpsError::Reference(e.to_string()))?;
    Ok(format!("{SCENE_NAME_PREFIX}{}\n{body}", scene.name))
}

impl Export {
    /// Writes `in.lammps`, `data.lammps` and `scene.toml` into `dir` (created if missing), each
    /// atomically; a dump left from an earlier export is removed, so that `compare` never
    /// reads a dump of another run.
    ///
    /// # Errors
    /// [`LammpsError::OutDir`] when `dir` is a file or its parent does not exist,
    /// [`LammpsError::Output`] for a failed write.
    pub fn write(&self, dir: &Path) -> Result<(), LammpsError> {
        check_out_dir(dir)?;
        std::fs::create_dir_all(dir).map_err(|e| LammpsError::OutDir {
            path: dir.to_path_buf(),
            reason: e.to_string(),
        })?;
        output::write_atomic("out", &dir.join(DATA_FILE), &self.data)?;
        output::write_atomic("out", &dir.join(SCENE_FILE), &self.scene_toml)?;
        output::write_atomic("out", &dir.join(INPUT_FILE), &self.input)?;
        let stale = dir.join(DUMP_FILE);
        if stale.exists() {
            std::fs::remove_file(&stale).map_err(|e| LammpsError::OutDir {
                path: stale,
                reason: e.to_string(),
            })?;
        }
        Ok(())
    }
}

/// `dir` is a directory or can be made one: it is not a file, and its parent exists.
///
/// # Errors
/// [`LammpsError::OutDir`].
pub fn check_out_dir(dir: &Path) -> Result<(), LammpsError> {
    let bad = |reason: &str| LammpsError::OutDir {
        path: dir.to_path_buf(),
        reason: reason.to_string(),
    };
    if dir.exists() && !dir.is_dir() {
        return Err(bad("exists and is not a directory"));
    }
    let parent = match dir.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    if !dir.exists() && !parent.is_dir() {
        return Err(bad("its parent directory does not exist"));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn canonical_export_maps_the_force_law_and_the_run() {
        let scene = Scene::named("canonical").unwrap();
        let e = export(&scene, Some(1e-4), None).unwrap();
        // t_end = 100 at dt = 1e-4: 10^6 steps. A sample every 0.01 (100 steps) would make
        // 10001 samples of 99 granules, 79 MB at 80 bytes a line; the first divisor of 10^6
        // from 100 on within 50 MB is 160: 6251 samples, 49.5 MB.
        assert_eq!((e.steps, e.every), (1_000_000, 160));
        // kn = sqrt(2 / 100) = 0.1414213562373095.
        assert!(e
            .input
            .contains("pair_style gran/hertz/history 1.414213562373095e-1 "));
        assert!(e.input.contains("set type 2 mass 2.7e-2"), "{}", e.input);
        assert!(e.input.contains("run 1000000\n"));
        // Every placeholder is filled (the comments' own braces, d^{3/2}, stay).
        for key in INPUT_TEMPLATE
            .split('{')
            .skip(1)
            .filter_map(|p| p.split_once('}'))
        {
            let key = key.0;
            if key.chars().all(|c| c.is_ascii_lowercase() || c == '_') {
                assert!(!e.input.contains(&format!("{{{key}}}")), "{key} unfilled");
            }
        }
        // Granule 2 (small, r = 0.3) touches granule 1: centre at 100 + 30.
        assert!(e.data.contains("\n2 2 6e1 1 1.3e2 0 0\n"), "{}", e.data);
        assert!(e.scene_toml.starts_with("# scene: canonical\n"));
    }

    #[test]
    fn other_exponents_and_effective_chains_are_refused() {
        let scene = |chain: &str| {
            let text = format!("[chain]\n{chain}\n[observe]\nt_end = 1.0\n");
            crate::scene::SceneFile::parse("t", &text)
                .unwrap()
                .resolve("t")
                .unwrap()
        };
        assert!(matches!(
            export(&scene("exponent = 2.0"), Some(1e-3), None),
            Err(LammpsError::Exponent { value }) if value == 2.0
        ));
        assert!(matches!(
            export(&scene("effective = true"), Some(1e-3), None),
            Err(LammpsError::Effective)
        ));
    }
}
