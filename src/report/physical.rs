//! What the rescaled numbers mean for steel beads (Sec. II rescaling): the scales of the
//! `steel-beads` scene's material and the pulse of Fig. 8 (figure6-r0.3) in SI units.

use super::ReportError;
use crate::scene::{Scene, SceneFile};
use crate::units::{PhysicalUnits, Scales};

/// The steady pulse of the decorated chain r = 0.3 (Fig. 8, figure6-r0.3) in both units.
#[derive(Debug, Clone, PartialEq)]
pub struct SteelPulse {
    /// The material and impact velocity of the `steel-beads` scene.
    pub units: PhysicalUnits,
    /// Its scales.
    pub scales: Scales,
    /// The small radius ratio r.
    pub small_radius: f64,
    /// Mean residence time over 20 < k < 50 (rescaled).
    pub residence_time: f64,
    /// Large granules crossed per unit rescaled time (1 / residence time).
    pub granules_per_time: f64,
    /// Centre-to-centre distance of two large granules through a small one (rescaled: 2 + 2r).
    pub spacing: f64,
    /// Time for the pulse to cross 50 large granules (rescaled): the arrival at granule 50.
    pub crossing_time: f64,
}

/// Large-index range of the steady part of the pulse (as `arrival-linear`).
const STEADY: std::ops::Range<usize> = 21..50;

/// Runs Fig. 8's r = 0.3 scene and reads the material of the `steel-beads` scene.
///
/// # Errors
/// [`ReportError`] when a scene fails or lacks physical units.
pub fn steel_pulse() -> Result<SteelPulse, ReportError> {
    let steel = SceneFile::embedded("steel-beads")?.resolve("steel-beads")?;
    let units = steel.units.ok_or(ReportError::NoUnits {
        scene: "steel-beads".into(),
    })?;
    let scene = Scene::named("figure6-r0.3")?;
    let small_radius = scene.radii().get(1).copied().unwrap_or(f64::NAN);
    let outcome = scene.run()?;
    let residences: Vec<f64> = outcome
        .granules
        .iter()
        .filter(|g| g.large_index.is_some_and(|k| STEADY.contains(&k)))
        .filter_map(|g| g.residence_time)
        .collect();
    let residence_time = residences.iter().sum::<f64>() / residences.len() as f64;
    let crossing_time = outcome
        .granules
        .iter()
        .filter_map(|g| g.arrival_time)
        .fold(f64::NAN, f64::max);
    Ok(SteelPulse {
        units,
        scales: units.scales(),
        small_radius,
        residence_time,
        granules_per_time: 1.0 / residence_time,
        spacing: 2.0 + 2.0 * small_radius,
        crossing_time,
    })
}

impl SteelPulse {
    /// The markdown section.
    pub fn markdown(&self) -> String {
        let s = &self.scales;
        let u = &self.units;
        let us = 1e6;
        let speed = self.spacing * self.granules_per_time;
        let mut md = String::from("## What the numbers mean for steel beads\n\n");
        md.push_str(&format!(
            "With the material of the `steel-beads` scene (large radius R'_1 = {:.2} mm, density \
             {:.0} kg/m^3, E = {:.0} GPa, nu = {}, impact velocity V_1 = {} m/s) the rescaling of \
             Sec. II gives alpha = {:.3e}, a length unit of {:.3e} m (a rescaled displacement of 1 is \
             {:.2} um: overlaps are microns where radii are millimetres), a time unit of {:.3} us and a force \
             unit of {:.3} N.\n\n",
            u.radius * 1e3,
            u.density,
            u.youngs_modulus / 1e9,
            u.poisson_ratio,
            u.impact_velocity,
            s.alpha,
            s.length,
            s.length * 1e6,
            s.time * us,
            s.force
        ));
        md.push_str(&format!(
            "In the decorated chain with r = {} (small beads of {:.2} mm), the steady pulse (Fig. 8, \
             large granules 20 < k < 50) spends T = {:.4} time units on each large granule, that is \
             {:.2} us; it crosses the 50 large granules in {:.1} us, moving at {:.0} m/s \
             (centre-to-centre spacing {:.2} mm per T; measured in rescaled units and converted \
             with the scales above).\n\n",
            self.small_radius,
            self.small_radius * u.radius * 1e3,
            self.residence_time,
            self.residence_time * s.time * us,
            self.crossing_time * s.time * us,
            speed * s.radius / s.time,
            self.spacing * u.radius * 1e3
        ));
        md
    }
}
