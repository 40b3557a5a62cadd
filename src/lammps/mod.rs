//! A scene on LAMMPS: export it, read the dumps of LAMMPS's runs, compare them with ours.
//!
//! LAMMPS's granular package integrates the same chain with velocity Verlet (`fix nve/sphere`)
//! and the Hertz force of `pair_style gran/hertz/history`,
//! $$ F = k_n\, d \sqrt{d\, \frac{R_i R_j}{R_i + R_j}} , $$
//! which is the paper's `r_k d^{3/2}` (`eq:motion_rescaled`, `r-prime`) for `k_n = sqrt 2`
//! (times Hertz's `a` of `hertz-1` in SI units). Three facts shape the export ([`mod@export`]):
//! - in rescaled units the overlaps are of the order of the radii, so with the scene's radii
//!   the two large neighbours of a small granule would overlap each other and LAMMPS, which
//!   finds contacts geometrically, would add a contact the model does not have. The radii are
//!   therefore scaled by [`RADIUS_SCALE`] `= lambda` (positions stay displacements in the
//!   scene's units), and `k_n = a sqrt(2 / lambda)` keeps the force law exact;
//! - masses are set per atom type (one type per distinct radius) to `m = R^3` (`(4/3) pi rho
//!   R'^3` in SI units), not derived by LAMMPS from a density and the scaled radius;
//! - tangential stiffness, damping and friction are zero: the paper's contacts are elastic and
//!   frictionless.
//!
//! A dump ([`dump`]) holds every granule's position, velocity and force every `K` steps at 17
//! significant digits. [`mod@compare`] recomputes LAMMPS's steps between two samples with our
//! velocity Verlet (the same algorithm, re-anchored at every sample) and locates peak velocity,
//! peak time and arrival time on the dense output of every step with the observers of
//! [`crate::observe`]: the definitions of DESIGN.md section 3, not a second implementation of
//! them.

pub mod compare;
pub mod dump;
pub mod export;
pub mod figure;
pub mod runner;
pub mod study;

pub use compare::{compare, Comparison, ComparisonJson, RunComparison};
pub use dump::{Dump, Frame};
pub use export::{export, Export};
pub use runner::{run_lammps, LMP_INSTALL};
pub use study::{canonical_runs, canonical_study, CANONICAL_DTS};

use std::path::PathBuf;
use thiserror::Error;

/// The factor `lambda` by which radii (not positions) are scaled in LAMMPS, for a rescaled
/// scene (in SI units: this many rescaled length units, `R'_1 alpha^{1/n}` each): two large
/// neighbours of a small granule of radius `r` stay `2 lambda r` apart at rest, far more than
/// the overlaps of order one the pulse makes (100 left nearest-neighbour contacts only in an
/// independent cross-check; the force check of `compare` would see any other contact).
pub const RADIUS_SCALE: f64 = 100.0;

/// The LAMMPS input script export writes.
pub const INPUT_FILE: &str = "in.lammps";
/// The LAMMPS data file (atoms, radii, initial velocities).
pub const DATA_FILE: &str = "data.lammps";
/// The scene as exported (the chain as a custom chain, the time step, the run length):
/// `decochain run DIR/scene.toml` runs its velocity Verlet twin, `compare` reads it.
pub const SCENE_FILE: &str = "scene.toml";
/// The dump LAMMPS writes.
pub const DUMP_FILE: &str = "dump.lammpstrj";

/// The shortest default time between two dumped samples (rescaled time); export takes the
/// shortest multiple of it that keeps the dump within [`MAX_DUMP_BYTES`]. The observables do
/// not depend on it beyond round-off ([`compare()`] recomputes the steps between samples): it
/// sets how often LAMMPS's state re-anchors ours, and the dump's size.
pub const SAMPLE_INTERVAL: f64 = 0.01;

/// The largest dump export allows (bytes, estimated as [`BYTES_PER_ATOM_LINE`] per granule
/// and sample): a larger one would be slow to write and to read for what it adds.
pub const MAX_DUMP_BYTES: f64 = 50e6;

/// The size of one atom's line of the dump: an id and three numbers of 17 significant digits
/// with sign and exponent (`-1.2345678901234567e-05`, 23 characters) and their separators.
pub const BYTES_PER_ATOM_LINE: f64 = 80.0;

/// What went wrong with an export, a dump or a comparison. Each message is one line naming the
/// field or file and what is allowed.
#[derive(Debug, Error)]
pub enum LammpsError {
    /// A scene that cannot be read or is out of range.
    #[error(transparent)]
    Scene(#[from] crate::scene::SceneError),
    /// LAMMPS's Hertz law is the exponent 5/2 only.
    #[error("exponent: n = {value}, allowed: 2.5 (LAMMPS's gran/hertz/history is Hertz's law)")]
    Exponent { value: f64 },
    /// The effective chain has stiffnesses no radius gives.
    #[error("effective: does not apply to a LAMMPS export, allowed: the exact chain (its stiffnesses zeta_k follow from no radii)")]
    Effective,
    /// No time step, or a bad one.
    #[error(
        "dt: {value:?}, allowed: finite and > 0 (the LAMMPS time step, rescaled time; required)"
    )]
    Dt { value: Option<f64> },
    /// The run length is not a whole number of steps.
    #[error("dt: t_end = {t_end} is {ratio} steps of {dt}, allowed: a dt that divides t_end")]
    StepsNotWhole { t_end: f64, dt: f64, ratio: f64 },
    /// A sample interval that is not a whole number of steps, or out of range.
    #[error("sample-dt: {value}, allowed: a whole multiple of dt = {dt}, at most t_end")]
    SampleInterval { value: f64, dt: f64 },
    /// The dump would be too large.
    #[error("sample-dt: {samples} samples of {granules} granules make a dump of about {megabytes:.0} MB, allowed: at most 50 MB (a larger --sample-dt)")]
    DumpTooLarge {
        samples: u64,
        granules: usize,
        megabytes: f64,
    },
    /// The output directory.
    #[error("out: {path}: {reason}, allowed: a directory (created if missing) in an existing one")]
    OutDir { path: PathBuf, reason: String },
    /// A file of a LAMMPS directory that cannot be read.
    #[error("{path}: cannot read: {reason}, allowed: a directory written by `decochain lammps export` (and run by LAMMPS)")]
    Read { path: PathBuf, reason: String },
    /// A dump that does not follow LAMMPS's custom dump format, or ends early.
    #[error("{path}: line {line}: {reason}, allowed: the complete dump of `lmp -in in.lammps` run in its directory")]
    DumpFormat {
        path: PathBuf,
        line: usize,
        reason: String,
    },
    /// A dump that ends before the run's last step.
    #[error("{path}: truncated: last complete sample at step {last} of {steps}, allowed: the complete dump of the run (rerun LAMMPS)")]
    Truncated {
        path: PathBuf,
        last: u64,
        steps: u64,
    },
    /// A dump with another number of atoms than the scene's granules.
    #[error(
        "{path}: {atoms} atoms, the scene has {granules} granules, allowed: a dump of this scene"
    )]
    AtomCount {
        path: PathBuf,
        atoms: usize,
        granules: usize,
    },
    /// A dump whose atoms start elsewhere, move otherwise, or feel other forces than the
    /// scene's.
    #[error("{path}: step {step}, granule {granule}: {what} {found} where the scene gives {expected}, allowed: a dump of this scene")]
    OtherScene {
        path: PathBuf,
        step: u64,
        granule: usize,
        what: &'static str,
        found: f64,
        expected: f64,
    },
    /// Runs of different scenes given to one comparison.
    #[error("{path}: another scene than {first}, allowed: runs of one scene (different dt)")]
    MixedScenes { path: PathBuf, first: PathBuf },
    /// LAMMPS is missing or failed.
    #[error("{0}")]
    Lammps(String),
    /// A write failed.
    #[error(transparent)]
    Output(#[from] crate::output::OutputError),
    /// The figure could not be drawn.
    #[error(transparent)]
    Plot(#[from] crate::report::plot::PlotError),
    /// Our integrator failed on the scene.
    #[error("reference run: {0}")]
    Reference(String),
}

impl LammpsError {
    /// Whether the error is the user's input (exit status 2) rather than a failed run or write
    /// (exit status 1).
    pub fn is_bad_input(&self) -> bool {
        !matches!(
            self,
            LammpsError::Lammps(_)
                | LammpsError::Output(_)
                | LammpsError::Plot(_)
                | LammpsError::Reference(_)
        )
    }
}
