//! The paper's trajectory figures, rebuilt from the embedded scenes: Fig. 1 (figure0),
//! Fig. 2 (figure1), Fig. 5 (figure3), Fig. 6 (figure4), and the schematics Figs. 4, 7, 10
//! (schematic1, schematic2, schematic3) drawn to scale from the chain model.
//!
//! Every figure runs its scene file (`verification/scenes/<label>.toml`); the effective
//! dynamics is the same scene with `chain.effective = true`. Exact dynamics is solid, theory
//! dashed, as the captions describe.

use super::plot::{Figure, Panel, Series, Style};
use super::schematic::Schematic;
use super::ReportError;
use crate::chain::{Chain, Kind};
use crate::effective::{mean_small_position_equal, EffectiveChain, EffectiveStart};
use crate::observe::{TrajectoryRow, TrajectorySampler};
use crate::scene::{Scene, SceneFile};

/// Runs the embedded scene `name` (with `effective` switched on when asked) and returns its
/// sampled trajectory.
fn trajectory(name: &str, effective: bool) -> Result<(Scene, Vec<TrajectoryRow>), ReportError> {
    let mut file = SceneFile::embedded(name)?;
    if effective {
        file.chain.effective = Some(true);
    }
    let shown = if effective {
        format!("{name}-effective")
    } else {
        name.to_string()
    };
    let scene = file.resolve(&shown)?;
    let outcome = scene.run()?;
    if !outcome.completed() {
        return Err(ReportError::RunFailed {
            scene: shown,
            stop: outcome.run.stop.name(),
        });
    }
    let rows = outcome
        .trajectory
        .map(TrajectorySampler::into_rows)
        .ok_or(ReportError::NoTrajectory { scene: shown })?;
    Ok((scene, rows))
}

/// One series of a granule's coordinate (`x` or `v`) against t, every `stride`-th sample.
fn column(
    rows: &[TrajectoryRow],
    stride: usize,
    f: impl Fn(&TrajectoryRow) -> f64,
) -> Vec<(f64, f64)> {
    rows.iter()
        .step_by(stride.max(1))
        .map(|r| (r.t, f(r)))
        .collect()
}

fn granule_name(kinds: &[Kind], i: usize) -> String {
    format!("granule {} ({})", i + 1, kinds[i].name())
}

/// Fig. 1 (figure0): displacements of the three granules against t (solid) and the small
/// granule's mean position `eq-1aa`, (x_1 + x_3)/2 (dashed), r = 0.3.
///
/// # Errors
/// [`ReportError`] when the scene fails.
pub fn figure0() -> Result<Figure, ReportError> {
    let (scene, rows) = trajectory("figure0", false)?;
    let mut panel = Panel::new("", "t", "x_i(t)");
    for i in 0..3 {
        panel = panel.with(Series::new(
            granule_name(scene.kinds(), i),
            Style::Solid,
            i,
            column(&rows, 1, |r| r.x[i]),
        ));
    }
    let mean = rows
        .iter()
        .map(|r| Ok((r.t, mean_small_position_equal(r.x[0], r.x[2])?)))
        .collect::<Result<Vec<_>, crate::effective::EffectiveError>>()?;
    panel = panel.with(Series::new("eq-1aa: (x_1 + x_3)/2", Style::Dashed, 1, mean));
    Ok(Figure {
        label: "figure0".into(),
        printed: Some("Fig. 1".into()),
        caption: "displacements, three-grain chain, r = 0.3; dashed: eq-1aa".into(),
        panels: vec![panel],
    })
}

/// Fig. 2 (figure1): velocities of the three granules (solid) against the effective two-body
/// dynamics `eq-5` (dashed), r = 0.3.
///
/// # Errors
/// [`ReportError`] when a scene fails.
pub fn figure1() -> Result<Figure, ReportError> {
    let (scene, exact) = trajectory("figure1", false)?;
    let (_, effective) = trajectory("figure1", true)?;
    let mut panel = Panel::new("", "t", "v_i(t)");
    for i in 0..3 {
        panel = panel.with(Series::new(
            granule_name(scene.kinds(), i),
            Style::Solid,
            i,
            column(&exact, 1, |r| r.v[i]),
        ));
    }
    for (k, colour) in [(0, 0), (1, 2)] {
        let name = format!("eq-5: effective granule {}", k + 1);
        panel = panel.with(Series::new(
            name,
            Style::Dashed,
            colour,
            column(&effective, 1, |r| r.v[k]),
        ));
    }
    Ok(Figure {
        label: "figure1".into(),
        printed: Some("Fig. 2".into()),
        caption: "three-grain chain, r = 0.3: exact (solid) vs effective eq-5 (dashed)".into(),
        panels: vec![panel],
    })
}

/// The sampling interval of a trajectory.
fn sample_dt(rows: &[TrajectoryRow]) -> f64 {
    match rows {
        [a, b, ..] => b.t - a.t,
        _ => 0.0,
    }
}

/// Samples kept per series in Fig. 5, so that 99 series stay well under 2 MB of SVG.
const FIGURE3_SAMPLES: usize = 1200;

/// Fig. 5 (figure3): the velocity of every granule of the simple decorated chain (N = 50,
/// r = 0.3) against t; large granules in one colour, small in another.
///
/// # Errors
/// [`ReportError`] when the scene fails.
pub fn figure3() -> Result<Figure, ReportError> {
    let (scene, rows) = trajectory("figure3", false)?;
    let stride = rows.len().div_ceil(FIGURE3_SAMPLES);
    let kinds = scene.kinds();
    let mut panel = Panel::new("", "t", "v_i(t)");
    panel.legend = true;
    let mut named = [false; 2];
    for (i, kind) in kinds.iter().enumerate() {
        let (colour, label) = match kind {
            Kind::Large => (0, "large granules"),
            Kind::Small => (1, "small granules"),
        };
        let name = if named[colour] {
            String::new()
        } else {
            label.to_string()
        };
        named[colour] = true;
        panel = panel.with(Series::new(
            name,
            Style::Solid,
            colour,
            column(&rows, stride, |r| r.v[i]),
        ));
    }
    Ok(Figure {
        label: "figure3".into(),
        printed: Some("Fig. 5".into()),
        caption: format!(
            "every granule's velocity, N = 50, r = 0.3 (sampled every {:.2})",
            stride as f64 * sample_dt(&rows)
        ),
        panels: vec![panel],
    })
}

/// Fig. 6 (figure4): large granules 8 to 24 of the decorated chain (solid) against the
/// effective chain (dashed), r = 0.3.
///
/// # Errors
/// [`ReportError`] when a scene fails.
pub fn figure4() -> Result<Figure, ReportError> {
    let (scene, exact) = trajectory("figure4", false)?;
    let (_, effective) = trajectory("figure4", true)?;
    let large: Vec<usize> = scene
        .kinds()
        .iter()
        .enumerate()
        .filter(|(_, k)| **k == Kind::Large)
        .map(|(i, _)| i)
        .collect();
    let t_last = active_until(&exact, &large[7..24])
        .max(active_until(&effective, &(7..24).collect::<Vec<_>>()));
    let exact: Vec<TrajectoryRow> = exact.into_iter().filter(|r| r.t <= t_last).collect();
    let effective: Vec<TrajectoryRow> = effective.into_iter().filter(|r| r.t <= t_last).collect();
    let stride = exact.len().div_ceil(FIGURE3_SAMPLES);
    let mut panel = Panel::new("", "t", "v_k(t)");
    for k in 8..=24usize {
        let i = large[k - 1];
        let colour = k % 8;
        let (exact_name, eff_name) = if k == 8 {
            (
                "exact (solid)".to_string(),
                "effective chain (dashed)".to_string(),
            )
        } else {
            (String::new(), String::new())
        };
        panel = panel
            .with(Series::new(
                exact_name,
                Style::Solid,
                colour,
                column(&exact, stride, |r| r.v[i]),
            ))
            .with(Series::new(
                eff_name,
                Style::Dashed,
                colour,
                column(&effective, stride, |r| r.v[k - 1]),
            ));
    }
    Ok(Figure {
        label: "figure4".into(),
        printed: Some("Fig. 6".into()),
        caption: "large granules k = 8..24, exact (solid) vs effective chain (dashed), r = 0.3"
            .into(),
        panels: vec![panel],
    })
}

/// Fraction of a granule's peak velocity below which it counts as at rest, for cropping a
/// figure's time axis to where the drawn granules move.
const AT_REST_FRACTION: f64 = 1e-2;

/// The last sampled time at which one of `grains` moves faster than [`AT_REST_FRACTION`] of
/// its own peak, plus a tenth of that time as margin.
fn active_until(rows: &[TrajectoryRow], grains: &[usize]) -> f64 {
    let last = grains
        .iter()
        .filter_map(|&i| {
            let peak = rows.iter().map(|r| r.v[i].abs()).fold(0.0, f64::max);
            rows.iter()
                .rev()
                .find(|r| r.v[i].abs() > AT_REST_FRACTION * peak)
                .map(|r| r.t)
        })
        .fold(0.0, f64::max);
    1.1 * last
}

/// Number of large granules drawn in the schematics.
const SCHEMATIC_LARGE: usize = 5;

/// Figs. 4, 7 and 10 (schematic1, schematic2, schematic3): the decorated chain, its effective
/// chain and a tapered decorated chain, drawn to scale from the chain model (nine granules, five large
/// as in the paper, r = 0.3; tapered S = 0.1 to make the taper visible).
///
/// # Errors
/// [`ReportError`] when a chain cannot be built.
pub fn schematics() -> Result<Vec<Schematic>, ReportError> {
    let decorated = Chain::decorated(SCHEMATIC_LARGE, 0.3, 2.5)?;
    let effective = EffectiveChain::of(&decorated, EffectiveStart::Paper)?;
    let tapered = Chain::tapered_decorated(SCHEMATIC_LARGE, 0.3, 0.1, 2.5)?;
    let effective_kinds = vec![Kind::Large; effective.len()];
    Ok(vec![
        Schematic::new("schematic1", "Fig. 4", "the decorated chain, r = 0.3", decorated.radii(), decorated.kinds()),
        Schematic::new(
            "schematic2",
            "Fig. 7",
            "the effective chain: large granules only, renormalized masses mu_k, interaction zeta_k",
            effective.radii(),
            &effective_kinds,
        )
        .with_labels(
            effective
                .masses()
                .iter()
                .map(|m| format!("mu = {m:.4}"))
                .collect(),
        ),
        Schematic::new("schematic3", "Fig. 10", "a tapered decorated chain, R_k = 1 - S(k-1), S = 0.1, r = 0.3", tapered.radii(), tapered.kinds()),
    ])
}
