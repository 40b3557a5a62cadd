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
/// A single rank runs as an isolated MPI singleton (`ess_singleton_isolated`): without it,
/// Open MPI forks a helper daemon inside `MPI_Init`, a launch that can fail on its own when
/// two singletons start side by side, as the canonical study starts them.
///
/// # Errors
/// [`LammpsError::Read`] when `dir` has no `in.lammps`; [`LammpsError::Lammps`] when `lmp`
/// (or `mpirun`) is missing, naming the install command, or
/// when LAMMPS fails, with the lines of its output that say why.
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
        let mut c = Command::new(LMP);
        c.env("OMPI_MCA_ess_singleton_isolated", "1");
        c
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
        return Err(LammpsError::Lammps(format!(
            "LAMMPS failed in {} ({}): {}",
            dir.display(),
            output.status,
            why_failed(&text)
        )));
    }
    Ok(seconds)
}

/// The lines of a failed run's output that say why: LAMMPS's own `ERROR` line when it wrote
/// one, else the first lines of an MPI launcher's message (its `***` block names the failed
/// call on its first line, the reason before it), else the last line written.
fn why_failed(text: &str) -> String {
    /// At most this many lines of an MPI message: enough for the reason, short enough to read.
    const MPI_LINES: usize = 12;
    if let Some(line) = text.lines().rev().find(|l| l.starts_with("ERROR")) {
        return line.to_string();
    }
    let lines: Vec<&str> = text
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect();
    if let Some(first) = lines.iter().position(|l| l.starts_with("***")) {
        let start = first.saturating_sub(MPI_LINES / 2);
        return lines[start..(start + MPI_LINES).min(lines.len())].join(" | ");
    }
    lines
        .last()
        .map_or("no output".to_string(), |l| (*l).to_string())
}

#[cfg(test)]
mod tests {
    use super::why_failed;

    #[test]
    fn a_failure_is_told_by_lammps_error_line_or_the_mpi_message_around_its_stars() {
        let lammps = "LAMMPS (2 Aug 2023)\nERROR: Unknown pair style gran/x (src/force.cpp:275)\n";
        assert_eq!(
            why_failed(lammps),
            "ERROR: Unknown pair style gran/x (src/force.cpp:275)"
        );
        let mpi = "It looks like orte_init failed for some reason\n\
                   opal_shmem_base_select failed\n\
                   *** An error occurred in MPI_Init\n\
                   *** MPI_ERRORS_ARE_FATAL (processes in this communicator will now abort,\n";
        let why = why_failed(mpi);
        assert!(why.contains("opal_shmem_base_select failed"), "{why}");
        assert!(why.contains("An error occurred in MPI_Init"), "{why}");
        assert_eq!(why_failed("\n  \n"), "no output");
        assert_eq!(why_failed("step 10\nstep 20\n"), "step 20");
    }
}
