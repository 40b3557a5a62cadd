//! Running LAMMPS on an exported directory: `lmp -in in.lammps` inside it, or under
//! `mpirun -np N` for N ranks.

use super::{LammpsError, INPUT_FILE};
use std::path::Path;
use std::process::Command;

/// How to install LAMMPS (and the MPI launcher) from Debian's packages.
pub const LMP_INSTALL: &str =
    "DEBIAN_FRONTEND=noninteractive apt-get install -y lammps openmpi-bin";

/// The LAMMPS binary Debian's package installs.
pub const LMP: &str = "lmp";

/// Whether `program` is on the PATH.
fn on_path(program: &str) -> bool {
    std::env::var_os("PATH")
        .is_some_and(|paths| std::env::split_paths(&paths).any(|dir| dir.join(program).is_file()))
}

/// Runs LAMMPS on `dir` (written by `decochain lammps export`) with `ranks` MPI ranks
/// (1: no MPI launcher), writing its log to `DIR/log.lammps`; returns the wall time (s).
///
/// Under root, Open MPI's `mpirun` refuses to start without `--allow-run-as-root`; with more
/// ranks than cores it needs `--oversubscribe`. Both are passed: they change nothing else.
///
/// # Errors
/// [`LammpsError::Read`] when `dir` has no `in.lammps`; [`LammpsError::Lammps`] when `lmp`
/// (or `mpirun`) is missing, naming the install command, or
/// when LAMMPS fails, with the last line of its output.
pub fn run_lammps(dir: &Path, ranks: usize) -> Result<f64, LammpsError> {
    let input = dir.join(INPUT_FILE);
    if !input.is_file() {
        return Err(LammpsError::Read {
            path: input,
            reason: "no such file".to_string(),
        });
    }
    for program in std::iter::once(LMP).chain((ranks > 1).then_some("mpirun")) {
        if !on_path(program) {
            return Err(LammpsError::Lammps(format!(
                "{program}: not found on PATH, install it with: {LMP_INSTALL}"
            )));
        }
    }
    let mut command = if ranks > 1 {
        let mut c = Command::new("mpirun");
        c.args(["--allow-run-as-root", "--oversubscribe", "-np"])
            .arg(ranks.to_string())
            .arg(LMP);
        c
    } else {
        Command::new(LMP)
    };
    command
        .args([
            "-in",
            INPUT_FILE,
            "-log",
            "log.lammps",
            "-screen",
            "none",
            "-nocite",
        ])
        .current_dir(dir);
    let start = std::time::Instant::now();
    let output = command
        .output()
        .map_err(|e| LammpsError::Lammps(format!("{LMP}: cannot start: {e}")))?;
    let seconds = start.elapsed().as_secs_f64();
    if !output.status.success() {
        let log = std::fs::read_to_string(dir.join("log.lammps")).unwrap_or_default();
        let text = format!(
            "{}{}{log}",
            String::from_utf8_lossy(&output.stdout),
            String::from_utf8_lossy(&output.stderr)
        );
        let last = text
            .lines()
            .rev()
            .find(|l| l.contains("ERROR"))
            .or_else(|| text.lines().rev().find(|l| !l.trim().is_empty()))
            .unwrap_or("no output");
        return Err(LammpsError::Lammps(format!(
            "LAMMPS failed in {} ({}): {last}",
            dir.display(),
            output.status
        )));
    }
    Ok(seconds)
}
