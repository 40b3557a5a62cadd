//! Physical units and the rescaled units of the paper (Sec. II), both directions.
//!
//! # The model in physical units
//! Granules of one material (density `rho`, Young's modulus `E`, Poisson ratio `nu`) with
//! radii `R'_k` repel, while they overlap, through the pair potential `hertz-1`
//! $$ V = \frac{a}{n} r'_k |y_k - y_{k+1}|^n, \qquad
//!    r'_k = \left(\frac{2 R'_k R'_{k+1}}{R'_k + R'_{k+1}}\right)^{1/2}, $$
//! so that the equations of motion are `EOM-1`,
//! $$ M_k \frac{d^2 y_k}{d\tau^2} = a r'_{k-1} (y_{k-1}-y_k)^{n-1} \theta(y_{k-1}-y_k)
//!    {} - a r'_k (y_k-y_{k+1})^{n-1} \theta(y_k-y_{k+1}), \qquad
//!    M_k = \tfrac{4}{3}\pi \rho (R'_k)^3 . $$
//!
//! # The constant `a` (Hertz, n = 5/2)
//! Hertz's law for two spheres of radii `R'_k`, `R'_{k+1}` of the same material is
//! `F = (4/3) E* sqrt(R_eff) delta^{3/2}` with `R_eff = R'_k R'_{k+1} / (R'_k + R'_{k+1})` and
//! `1/E* = 2 (1 - nu^2) / E` (Landau and Lifshitz, *Theory of Elasticity*, Sec. 9). The paper
//! writes the same force as `a r'_k delta^{3/2}` with `r'_k = sqrt(2 R_eff)`, hence
//! $$ a = \frac{4}{3} E^* \frac{\sqrt{R_\mathrm{eff}}}{r'_k}
//!      = \frac{4}{3}\,\frac{E}{2(1-\nu^2)}\,\frac{1}{\sqrt 2}
//!      = \frac{\sqrt 2\, E}{3 (1-\nu^2)} \qquad \text{(units: Pa)} . $$
//!
//! # The rescaling (Sec. II)
//! With the impact velocity `V_1` of granule 1 (mass `M_1`, radius `R'_1`),
//! $$ \alpha = \frac{M_1 V_1^2}{a (R'_1)^{n + 1/2}}, \quad
//!    y_k = R'_1 \alpha^{1/n} x_k, \quad \tau = \frac{R'_1}{V_1}\alpha^{1/n} t, \quad
//!    R'_k = R'_1 R_k, \quad M_k = M_1 m_k , $$
//! turns `EOM-1` into `eq:motion_rescaled` with `r_k` of `r-prime` and `v_1(0) = 1`.
//! Check: the left side becomes `M_1 m_k V_1^2 alpha^{-1/n} / R'_1 * x''`; the right side,
//! with `r'_k = sqrt(R'_1) r_k`, becomes `a (R'_1)^{n-1/2} alpha^{(n-1)/n} r_k (dx)^{n-1}`; their
//! ratio is `a (R'_1)^{n+1/2} alpha / (M_1 V_1^2) = 1`. Hence the scales of [`Scales`]:
//! length `R'_1 alpha^{1/n}`, time `R'_1 alpha^{1/n} / V_1`, velocity `V_1`, mass `M_1`, energy
//! `M_1 V_1^2` (kinetic `M_1 V_1^2 m v^2/2`; potential `(a/n) r' y^n = M_1 V_1^2 r dx^n / n`),
//! momentum `M_1 V_1`, force `M_1 V_1^2 / (R'_1 alpha^{1/n})`.

use crate::chain::{contact_stiffness, Chain};
use crate::integrate::{System, SystemError};
use serde::Serialize;
use std::f64::consts::PI;
use thiserror::Error;

/// The exponent of Hertz's law, the only one physical units are defined for.
pub const HERTZ_EXPONENT: f64 = 2.5;

/// The constant of Hertz's classical contact-time formula as usually quoted (three digits;
/// the exact value is [`hertz_contact_time_constant`], 2.8682...).
pub const HERTZ_CONTACT_TIME_CONSTANT: f64 = 2.87;

/// Invalid physical parameters. Each variant names the field and the allowed range.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum UnitsError {
    #[error("units.radius: {value} m, allowed: finite and > 0")]
    Radius { value: f64 },
    #[error("units.density: {value} kg/m^3, allowed: finite and > 0")]
    Density { value: f64 },
    #[error("units.youngs_modulus: {value} Pa, allowed: finite and > 0")]
    YoungsModulus { value: f64 },
    #[error("units.poisson_ratio: {value}, allowed: -1 < nu <= 0.5")]
    PoissonRatio { value: f64 },
    #[error("units.impact_velocity: {value} m/s, allowed: finite and > 0")]
    ImpactVelocity { value: f64 },
}

/// A chain in physical units: the radius of granule 1, the material, and the impact velocity.
/// Radii of the other granules are `R'_k = R'_1 R_k` with the chain's rescaled `R_k`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PhysicalUnits {
    /// Radius `R'_1` of granule 1 (m).
    pub radius: f64,
    /// Density `rho` of every granule (kg/m^3).
    pub density: f64,
    /// Young's modulus `E` (Pa).
    pub youngs_modulus: f64,
    /// Poisson ratio `nu` (dimensionless).
    pub poisson_ratio: f64,
    /// Impact velocity `V_1` of granule 1 (m/s).
    pub impact_velocity: f64,
}

fn positive(x: f64) -> bool {
    x.is_finite() && x > 0.0
}

impl PhysicalUnits {
    /// Validates the parameters.
    ///
    /// # Errors
    /// A [`UnitsError`] naming the first field out of range.
    pub fn new(
        radius: f64,
        density: f64,
        youngs_modulus: f64,
        poisson_ratio: f64,
        impact_velocity: f64,
    ) -> Result<Self, UnitsError> {
        if !positive(radius) {
            return Err(UnitsError::Radius { value: radius });
        }
        if !positive(density) {
            return Err(UnitsError::Density { value: density });
        }
        if !positive(youngs_modulus) {
            return Err(UnitsError::YoungsModulus {
                value: youngs_modulus,
            });
        }
        if !(poisson_ratio > -1.0 && poisson_ratio <= 0.5) {
            return Err(UnitsError::PoissonRatio {
                value: poisson_ratio,
            });
        }
        if !positive(impact_velocity) {
            return Err(UnitsError::ImpactVelocity {
                value: impact_velocity,
            });
        }
        Ok(PhysicalUnits {
            radius,
            density,
            youngs_modulus,
            poisson_ratio,
            impact_velocity,
        })
    }

    /// Hertz's constant `a` of this material (Pa), see [`hertz_a`].
    pub fn hertz_a(&self) -> f64 {
        hertz_a(self.youngs_modulus, self.poisson_ratio)
    }

    /// Mass `M_1` of granule 1 (kg).
    pub fn first_mass(&self) -> f64 {
        sphere_mass(self.density, self.radius)
    }

    /// The scales between rescaled and physical units (n = 5/2).
    pub fn scales(&self) -> Scales {
        Scales::new(
            self.first_mass(),
            self.impact_velocity,
            self.hertz_a(),
            self.radius,
            HERTZ_EXPONENT,
        )
    }

    /// Radii `R'_k = R'_1 R_k` of the chain's granules (m).
    pub fn radii(&self, chain: &Chain) -> Vec<f64> {
        chain.radii().iter().map(|r| self.radius * r).collect()
    }

    /// The system of `EOM-1` in SI units, built from physical radii (not by converting the
    /// rescaled masses and stiffnesses): masses `(4/3) pi rho R'^3` (kg), stiffnesses
    /// `a r'_k` with `r'_k` of the physical radii (N m^{-3/2}), exponent 5/2.
    ///
    /// # Errors
    /// A [`SystemError`] if a mass or stiffness is not finite and positive.
    pub fn system(&self, chain: &Chain) -> Result<System, SystemError> {
        let radii = self.radii(chain);
        let a = self.hertz_a();
        let masses = radii
            .iter()
            .map(|&r| sphere_mass(self.density, r))
            .collect();
        let stiffnesses = radii
            .windows(2)
            .map(|w| a * contact_stiffness(w[0], w[1]))
            .collect();
        System::new(masses, stiffnesses, HERTZ_EXPONENT)
    }
}

/// Hertz's constant in the paper's form of the potential (`hertz-1`), for identical material:
/// $$ a = \frac{\sqrt 2\, E}{3 (1 - \nu^2)} $$
/// (Pa; derivation in the [module documentation](self)). Domain: `E > 0`, `-1 < nu <= 1/2`.
pub fn hertz_a(youngs_modulus: f64, poisson_ratio: f64) -> f64 {
    std::f64::consts::SQRT_2 * youngs_modulus / (3.0 * (1.0 - poisson_ratio * poisson_ratio))
}

/// The contact modulus `E* = E / (2 (1 - nu^2))` of two spheres of the same material (Pa).
pub fn contact_modulus(youngs_modulus: f64, poisson_ratio: f64) -> f64 {
    youngs_modulus / (2.0 * (1.0 - poisson_ratio * poisson_ratio))
}

/// Mass of a sphere, `M = (4/3) pi rho R^3` (kg for kg/m^3 and m).
pub fn sphere_mass(density: f64, radius: f64) -> f64 {
    4.0 / 3.0 * PI * density * radius.powi(3)
}

/// The paper's dimensionless `alpha` (Sec. II):
/// $$ \alpha = \frac{M_1 V_1^2}{a (R'_1)^{n+1/2}} $$
pub fn alpha(first_mass: f64, impact_velocity: f64, a: f64, first_radius: f64, n: f64) -> f64 {
    first_mass * impact_velocity * impact_velocity / (a * first_radius.powf(n + 0.5))
}

/// Hertz's classical duration of a collision of two elastic spheres (Landau and Lifshitz,
/// *Theory of Elasticity*, Sec. 9, problem 1; Johnson, *Contact Mechanics*, Sec. 11.1):
/// $$ \tau_c = 2.87 \left(\frac{\mu^2}{R_\mathrm{eff} E^{*2} v}\right)^{1/5} $$
/// with the reduced mass `mu` (kg), `R_eff = R_1 R_2/(R_1+R_2)` (m), the contact modulus `E*`
/// ([`contact_modulus`], Pa) and the relative impact velocity `v` (m/s). The printed constant has
/// three digits; [`hertz_contact_time_constant`] is the exact one.
pub fn hertz_contact_time(
    reduced_mass: f64,
    effective_radius: f64,
    contact_modulus: f64,
    velocity: f64,
) -> f64 {
    HERTZ_CONTACT_TIME_CONSTANT
        * (reduced_mass * reduced_mass
            / (effective_radius * contact_modulus * contact_modulus * velocity))
            .powf(0.2)
}

/// The exact constant of Hertz's contact time,
/// $$ 2 \sqrt{\pi}\, \frac{\Gamma(7/5)}{\Gamma(9/10)} \left(\frac{15}{16}\right)^{2/5}
///    = 2.8682\ldots $$
/// From `mu delta'' = -K delta^{3/2}`, `K = (4/3) E* sqrt(R_eff)`: the maximum compression is
/// `delta_m = (15 mu v^2 / (16 E* sqrt(R_eff)))^{2/5}` and the duration
/// `2 (delta_m / v) int_0^1 du / sqrt(1 - u^{5/2})`, the integral being
/// `sqrt(pi) Gamma(7/5) / Gamma(9/10)`.
pub fn hertz_contact_time_constant() -> f64 {
    use statrs::function::gamma::gamma;
    2.0 * PI.sqrt() * gamma(1.4) / gamma(0.9) * (15.0f64 / 16.0).powf(0.4)
}

/// The scales of Sec. II: a rescaled quantity times its scale is the physical one (SI).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Scales {
    /// The exponent `n`.
    pub exponent: f64,
    /// The potential's constant `a` (Pa for n = 5/2).
    pub hertz_a: f64,
    /// The dimensionless `alpha`.
    pub alpha: f64,
    /// Length `R'_1 alpha^{1/n}` (m): `y = length * x`.
    pub length: f64,
    /// Time `R'_1 alpha^{1/n} / V_1` (s): `tau = time * t`.
    pub time: f64,
    /// Velocity `V_1` (m/s).
    pub velocity: f64,
    /// Mass `M_1` (kg).
    pub mass: f64,
    /// Energy `M_1 V_1^2` (J).
    pub energy: f64,
    /// Momentum `M_1 V_1` (kg m/s).
    pub momentum: f64,
    /// Force `M_1 V_1^2 / (R'_1 alpha^{1/n})` (N).
    pub force: f64,
    /// Radius `R'_1` (m): `R' = radius * R`.
    pub radius: f64,
}

impl Scales {
    /// The scales for granule 1 of mass `M_1`, radius `R'_1`, impact velocity `V_1`, and the
    /// potential `(a/n) r' |y|^n`.
    pub fn new(first_mass: f64, impact_velocity: f64, a: f64, first_radius: f64, n: f64) -> Scales {
        let alpha = alpha(first_mass, impact_velocity, a, first_radius, n);
        let length = first_radius * alpha.powf(1.0 / n);
        Scales {
            exponent: n,
            hertz_a: a,
            alpha,
            length,
            time: length / impact_velocity,
            velocity: impact_velocity,
            mass: first_mass,
            energy: first_mass * impact_velocity * impact_velocity,
            momentum: first_mass * impact_velocity,
            force: first_mass * impact_velocity * impact_velocity / length,
            radius: first_radius,
        }
    }

    /// Physical displacement `y` (m) of a rescaled one `x`.
    pub fn physical_position(&self, x: f64) -> f64 {
        self.length * x
    }
    /// Rescaled displacement `x` of a physical one `y` (m).
    pub fn rescaled_position(&self, y: f64) -> f64 {
        y / self.length
    }
    /// Physical time `tau` (s) of a rescaled one `t`.
    pub fn physical_time(&self, t: f64) -> f64 {
        self.time * t
    }
    /// Rescaled time `t` of a physical one `tau` (s).
    pub fn rescaled_time(&self, tau: f64) -> f64 {
        tau / self.time
    }
    /// Physical velocity (m/s) of a rescaled one.
    pub fn physical_velocity(&self, v: f64) -> f64 {
        self.velocity * v
    }
    /// Rescaled velocity of a physical one (m/s).
    pub fn rescaled_velocity(&self, u: f64) -> f64 {
        u / self.velocity
    }
    /// Physical mass `M = M_1 m` (kg) of a rescaled one.
    pub fn physical_mass(&self, m: f64) -> f64 {
        self.mass * m
    }
    /// Rescaled mass of a physical one (kg).
    pub fn rescaled_mass(&self, mass: f64) -> f64 {
        mass / self.mass
    }
    /// Physical radius `R' = R'_1 R` (m) of a rescaled one.
    pub fn physical_radius(&self, r: f64) -> f64 {
        self.radius * r
    }
    /// Rescaled radius of a physical one (m).
    pub fn rescaled_radius(&self, r: f64) -> f64 {
        r / self.radius
    }
    /// Physical energy (J) of a rescaled one.
    pub fn physical_energy(&self, e: f64) -> f64 {
        self.energy * e
    }
    /// Rescaled energy of a physical one (J).
    pub fn rescaled_energy(&self, e: f64) -> f64 {
        e / self.energy
    }
}
