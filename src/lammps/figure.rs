//! `compare --report DIR`: `DIR/lammps.md` with a figure (the differences against the large
//! index, one curve per dt) and its CSV, `DIR/lammps/lammps.svg` and `.csv` (in a folder of
//! their own: `decochain report` replaces `DIR/figures` as a whole).

use super::compare::Comparison;
use super::LammpsError;
use crate::output::write_atomic;
use crate::report::plot::{Figure, Panel, Series, Style};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The figure's file stem.
pub const FIGURE: &str = "lammps";

/// The report's text, with `{name}` placeholders.
const REPORT_TEMPLATE: &str = "\
# LAMMPS against the exact dynamics

Scene `{scene}` exported by `decochain lammps export`, run by LAMMPS (`pair_style
gran/hertz/history` without damping, tangential stiffness or friction, `fix nve/sphere`: velocity
Verlet) to t = {t_end}, and compared by `decochain lammps compare` with our exact integrator
(DOP853 at rtol 1e-12) and with our own velocity Verlet at the same dt. Observables of the large
granules the pulse has passed (DESIGN.md section 3): between two dumped samples (every K steps)
our velocity Verlet recomputes LAMMPS's steps from the earlier sample, and peaks and arrivals are
located on the dense output of every step (cubic Hermite), as for `decochain run --method
verlet`.

Regenerate (LAMMPS from Debian's packages, `{install}`):

```
decochain lammps report --out reports
```

which exports the canonical scene at the three dt into a temporary directory, runs LAMMPS on
each (`decochain lammps run`) and writes this file as `decochain lammps compare DIR...
--report reports` does.

| dt | K | max rel. diff. peak velocity | mean rel. diff. peak velocity | max abs. diff. peak time | max abs. diff. arrival time | granules | max rel. diff. peak velocity vs our Verlet |
|---|---|---|---|---|---|---|---|
{rows}
Observed order (slope of log max rel. diff. peak velocity against log dt): {order}.

![{caption}](lammps/lammps.svg)

Data: [lammps/lammps.csv](lammps/lammps.csv).
";

/// The figure: log10 of the relative peak-velocity difference and of the absolute
/// arrival-time difference against the large index, one curve per run.
pub fn figure(c: &Comparison) -> Figure {
    let mut peaks = Panel::new(
        "peak velocity",
        "large index k",
        "log10 |v_peak LAMMPS - v_peak exact| / v_peak exact",
    );
    let mut arrivals = Panel::new(
        "arrival time",
        "large index k",
        "log10 |t_arrival LAMMPS - t_arrival exact|",
    );
    for (i, run) in c.runs.iter().enumerate() {
        let name = format!("dt = {}", run.dt);
        // Exact agreement (granule 1's peak is its initial velocity) has no logarithm.
        let log = |k: usize, x: f64| (x > 0.0).then(|| (k as f64, x.log10()));
        let p: Vec<(f64, f64)> = run
            .exact
            .per_granule
            .iter()
            .filter_map(|&(k, rel, _)| log(k, rel))
            .collect();
        let a: Vec<(f64, f64)> = run
            .exact
            .per_granule
            .iter()
            .filter_map(|&(k, _, d)| log(k, d?))
            .collect();
        peaks = peaks.with(Series::new(name.clone(), Style::Solid, i, p));
        arrivals = arrivals.with(Series::new(name, Style::Solid, i, a));
    }
    Figure {
        label: FIGURE.to_string(),
        printed: None,
        caption: format!(
            "LAMMPS against the exact dynamics, scene {}, one curve per dt",
            c.scene
        ),
        // A run too short for any arrival has no arrival panel.
        panels: if arrivals.series.iter().any(|s| !s.points.is_empty()) {
            vec![peaks, arrivals]
        } else {
            vec![peaks]
        },
    }
}

/// The report's markdown.
pub fn markdown(c: &Comparison) -> String {
    let mut rows = String::new();
    for r in &c.runs {
        let _ = writeln!(
            rows,
            "| {} | {} | {:.2e} | {:.2e} | {:.2e} | {:.2e} | {} | {:.2e} |",
            r.dt,
            r.every,
            r.exact.max_rel_diff_peak_velocity,
            r.exact.mean_rel_diff_peak_velocity,
            r.exact.max_abs_diff_peak_time,
            r.exact.max_abs_diff_arrival_time,
            r.exact.granules_compared,
            r.verlet.max_rel_diff_peak_velocity,
        );
    }
    let order = c
        .observed_order
        .map_or("none (one run)".to_string(), |p| format!("{p:.3}"));
    let fig = figure(c);
    super::export::fill(
        REPORT_TEMPLATE,
        &[
            ("scene", c.scene.clone()),
            ("t_end", c.t_end.to_string()),
            ("install", super::LMP_INSTALL.to_string()),
            ("rows", rows),
            ("order", order),
            ("caption", fig.title()),
        ],
    )
}

/// Writes `dir/lammps.md`, `dir/lammps/lammps.svg` and `dir/lammps/lammps.csv`, each
/// atomically; returns the paths.
///
/// # Errors
/// [`LammpsError::OutDir`], [`LammpsError::Plot`], [`LammpsError::Output`].
pub fn write_report(c: &Comparison, dir: &Path) -> Result<Vec<PathBuf>, LammpsError> {
    super::export::check_out_dir(dir)?;
    let figures = dir.join("lammps");
    std::fs::create_dir_all(&figures).map_err(|e| LammpsError::OutDir {
        path: figures.clone(),
        reason: e.to_string(),
    })?;
    let fig = figure(c);
    let svg = fig.svg()?;
    let files = [
        (figures.join(format!("{FIGURE}.svg")), svg),
        (figures.join(format!("{FIGURE}.csv")), fig.csv()),
        (dir.join("lammps.md"), markdown(c)),
    ];
    for (path, text) in &files {
        write_atomic("report", path, text)?;
    }
    Ok(files.into_iter().map(|(p, _)| p).collect())
}
