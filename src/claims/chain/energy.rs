//! `small-energy` (Fig. 5, label `figure3`): the energy carried by the small granules of the
//! simple decorated chain.

use super::{checked, scene_with, tighter_rtol, ChainClaimError, Stability, RTOL};
use crate::chain::Kind;
use crate::integrate::{Flow, Observer, Segment};
use crate::observe::SAMPLES_PER_STEP;
use serde::{Deserialize, Serialize};

/// The embedded scene (decorated, N = 50, r = 0.3, to the last contact's opening).
pub const ENERGY_SCENE: &str = "figure3";

/// The energy of the small granules, as fractions of the initial energy E0.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SmallEnergy {
    /// Embedded scene.
    pub scene: String,
    /// Small radius.
    pub r: f64,
    /// Number of large granules.
    pub n_large: usize,
    /// Integrator tolerance.
    pub rtol: f64,
    /// Initial energy E0 (1/2 for v_1 = 1, m_1 = 1).
    pub initial_energy: f64,
    /// max over t of the small granules' total kinetic energy / E0.
    pub max_kinetic_fraction: f64,
    /// The time of that maximum.
    pub max_kinetic_time: f64,
    /// max over t of (small granules' kinetic energy + half the potential energy of each
    /// contact adjacent to a small granule) / E0.
    pub max_with_contacts_fraction: f64,
    /// The time of that maximum.
    pub max_with_contacts_time: f64,
    /// The small granules' kinetic energy / E0 at the end of the run.
    pub final_kinetic_fraction: f64,
    /// End of the run (the last contact's opening).
    pub t_end: f64,
    /// Both maxima at the tighter tolerance.
    pub stability: Vec<Stability>,
}

/// A maximum over time and when it was reached.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Max {
    value: f64,
    t: f64,
}

/// Tracks the maxima over time of the small granules' kinetic energy, alone and with half of
/// each adjacent contact's potential energy, on the dense output: each accepted step is
/// sampled at theta = j / [`SAMPLES_PER_STEP`] and the best sample refined by the vertex of the
/// parabola through it and its two neighbours (kept only if the energy there is higher).
#[derive(Debug, Clone)]
pub struct SmallEnergyObserver {
    small: Vec<usize>,
    kinetic: Max,
    with_contacts: Max,
}

impl SmallEnergyObserver {
    /// An observer of the small granules among `kinds` (chain order).
    pub fn new(kinds: &[Kind]) -> Self {
        let small = (0..kinds.len())
            .filter(|&i| kinds[i] == Kind::Small)
            .collect();
        let none = Max { value: 0.0, t: 0.0 };
        SmallEnergyObserver {
            small,
            kinetic: none,
            with_contacts: none,
        }
    }

    /// The largest kinetic energy of the small granules seen, and its time.
    pub fn max_kinetic(&self) -> (f64, f64) {
        (self.kinetic.value, self.kinetic.t)
    }

    /// The largest kinetic energy plus half the adjacent contacts' potential, and its time.
    pub fn max_with_contacts(&self) -> (f64, f64) {
        (self.with_contacts.value, self.with_contacts.t)
    }

    /// Kinetic energy of the small granules, and the same plus half of each adjacent contact's
    /// potential energy, at `theta` of `segment`.
    fn energies(&self, segment: &Segment<'_>, theta: f64) -> [f64; 2] {
        let system = segment.system();
        let half_potential =
            |j: usize| 0.5 * system.contact_potential(j, segment.overlap(j, theta));
        let (mut kinetic, mut potential) = (0.0, 0.0);
        for &i in &self.small {
            let v = segment.velocity(i, theta);
            kinetic += 0.5 * system.masses()[i] * v * v;
            if i > 0 {
                potential += half_potential(i - 1);
            }
            if i + 1 < segment.len() {
                potential += half_potential(i);
            }
        }
        [kinetic, kinetic + potential]
    }
}

/// The vertex of the parabola through `(-h, a)`, `(0, b)`, `(h, c)`, as an offset from 0
/// (0 when the three points are not concave).
fn vertex_offset(a: f64, b: f64, c: f64, h: f64) -> f64 {
    let curvature = a - 2.0 * b + c;
    if curvature < 0.0 {
        0.5 * h * (a - c) / curvature
    } else {
        0.0
    }
}

impl Observer for SmallEnergyObserver {
    fn observe(&mut self, segment: &Segment<'_>) -> Flow {
        let h = 1.0 / SAMPLES_PER_STEP as f64;
        let mut samples = [[0.0f64; 2]; SAMPLES_PER_STEP + 1];
        for (j, sample) in samples.iter_mut().enumerate() {
            *sample = self.energies(segment, j as f64 * h);
        }
        for which in 0..2 {
            let (j, &best) = samples
                .iter()
                .map(|s| &s[which])
                .enumerate()
                .max_by(|a, b| a.1.total_cmp(b.1))
                .unwrap_or((0, &0.0));
            let (mut theta, mut value) = (j as f64 * h, best);
            if j > 0 && j < SAMPLES_PER_STEP {
                let at =
                    theta + vertex_offset(samples[j - 1][which], best, samples[j + 1][which], h);
                let refined = self.energies(segment, at)[which];
                if refined > value {
                    (theta, value) = (at, refined);
                }
            }
            let max = if which == 0 {
                &mut self.kinetic
            } else {
                &mut self.with_contacts
            };
            if value > max.value {
                *max = Max {
                    value,
                    t: segment.time(theta),
                };
            }
        }
        Flow::Continue
    }
}

/// Paper label `figure3` (Fig. 5), claim `small-energy`: "the initial energy given to the left
/// edge of the chain is transported mainly through the larger granules. The energy of the small
/// granules is negligible compared to that of the larger ones."
///
/// Scene `figure3` (decorated, N = 50, r = 0.3): the maximum over t of the small granules'
/// kinetic energy / E0, and of the same with half of each adjacent contact's potential energy
/// added ([`SmallEnergyObserver`]).
///
/// # Errors
/// A [`ChainClaimError`] if the scene or run fails.
pub fn small_energy() -> Result<SmallEnergy, ChainClaimError> {
    let (base, tight) = rayon::join(|| measure(RTOL), || measure(tighter_rtol()));
    let (mut base, tight) = (base?, tight?);
    base.stability = vec![
        Stability::new(
            "max_kinetic_fraction",
            Some(base.max_kinetic_fraction),
            Some(tight.max_kinetic_fraction),
        ),
        Stability::new(
            "max_with_contacts_fraction",
            Some(base.max_with_contacts_fraction),
            Some(tight.max_with_contacts_fraction),
        ),
    ];
    Ok(base)
}

fn measure(rtol: f64) -> Result<SmallEnergy, ChainClaimError> {
    let scene = scene_with(ENERGY_SCENE, rtol, |f| f.observe.sample_dt = None)?;
    let mut observer = SmallEnergyObserver::new(scene.kinds());
    let outcome = checked(&scene, scene.run_observed(&mut observer)?)?;
    let initial = scene.initial();
    let e0 = scene.system().energy(&initial.x, &initial.v);
    let state = &outcome.run.state;
    let final_kinetic: f64 = observer
        .small
        .iter()
        .map(|&i| 0.5 * scene.masses()[i] * state.v[i] * state.v[i])
        .sum();
    let (kinetic, kinetic_t) = observer.max_kinetic();
    let (with_contacts, with_contacts_t) = observer.max_with_contacts();
    Ok(SmallEnergy {
        scene: ENERGY_SCENE.to_string(),
        r: scene.chain.radii()[1],
        n_large: scene.chain.large_indices().len(),
        rtol,
        initial_energy: e0,
        max_kinetic_fraction: kinetic / e0,
        max_kinetic_time: kinetic_t,
        max_with_contacts_fraction: with_contacts / e0,
        max_with_contacts_time: with_contacts_t,
        final_kinetic_fraction: final_kinetic / e0,
        t_end: state.t,
        stability: Vec::new(),
    })
}
