//! The canonical study behind `reports/lammps.md` and the `lammps` tests: the canonical scene
//! exported at three time steps, run by LAMMPS, compared with ours.

use super::compare::{compare, Comparison};
use super::{export, figure, run_lammps, LammpsError};
use crate::scene::Scene;
use std::path::{Path, PathBuf};

/// The time steps of the study: halving twice from 2e-4, where LAMMPS's peak velocities are
/// already within 1e-8 of the exact ones, to 5e-5, where they still lie above the round-off.
pub const CANONICAL_DTS: [f64; 3] = [2e-4, 1e-4, 5e-5];

/// Exports the canonical scene at each of [`CANONICAL_DTS`] into `work/dt-<dt>`, runs LAMMPS
/// on them (two at a time), and compares.
///
/// # Errors
/// As [`export()`], [`run_lammps`] and [`compare`].
pub fn canonical_runs(work: &Path) -> Result<Comparison, LammpsError> {
    let scene = Scene::named("canonical")?;
    std::fs::create_dir_all(work).map_err(|e| LammpsError::OutDir {
        path: work.to_path_buf(),
        reason: e.to_string(),
    })?;
    let dirs: Vec<PathBuf> = CANONICAL_DTS
        .iter()
        .map(|dt| work.join(format!("dt-{dt}")))
        .collect();
    for (dir, dt) in dirs.iter().zip(CANONICAL_DTS) {
        export(&scene, Some(dt), None)?.write(dir)?;
    }
    // The finest run takes longest: it starts first, beside the other two in turn.
    std::thread::scope(|s| {
        let finest = s.spawn(|| run_lammps(&dirs[2], 1));
        let others = dirs[..2]
            .iter()
            .try_for_each(|d| run_lammps(d, 1).map(|_| ()));
        let finest = finest
            .join()
            .unwrap_or_else(|_| Err(LammpsError::Lammps("LAMMPS thread panicked".into())));
        others.and(finest.map(|_| ()))
    })?;
    compare(&dirs)
}

/// [`canonical_runs`] in a temporary directory, then `out/lammps.md` and its figure: what
/// `decochain lammps report` does.
///
/// # Errors
/// As [`canonical_runs`] and [`figure::write_report`].
pub fn canonical_study(out: &Path) -> Result<Comparison, LammpsError> {
    let work = std::env::temp_dir().join(format!("decochain-lammps-{}", std::process::id()));
    let result = canonical_runs(&work);
    let _ = std::fs::remove_dir_all(&work);
    let comparison = result?;
    figure::write_report(&comparison, out)?;
    Ok(comparison)
}
