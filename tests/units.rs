//! Physical units (Sec. II): the unscaled equations of motion `EOM-1`, integrated directly in
//! SI units, against the rescaled run (`eq:motion_rescaled`) mapped back; and a two-bead
//! collision against Hertz's classical contact time.

use decochain::chain::Chain;
use decochain::integrate::{integrate, Method, Settings, State, Until};
use decochain::scene::Scene;
use decochain::units::{
    contact_modulus, hertz_contact_time, PhysicalUnits, HERTZ_CONTACT_TIME_CONSTANT,
};
use statrs::function::gamma::gamma;

/// Steel beads: radius 4.76 mm, 7850 kg/m^3, E = 200 GPa, nu = 0.3, struck at 0.1 m/s.
fn steel() -> PhysicalUnits {
    PhysicalUnits::new(4.76e-3, 7850.0, 200e9, 0.3, 0.1).unwrap()
}

/// Tolerance of both runs; the comparison asks for 1e-9, two orders above it.
const TOL: f64 = 1e-12;
/// Agreement asked between the SI run and the rescaled run mapped back (relative).
const AGREEMENT: f64 = 1e-9;

/// DOP853 settings for the SI system: rtol as rescaled, atol scaled by the length scale so
/// that positions (m) are controlled as in the rescaled run (velocities, in m/s, are then
/// controlled more tightly).
fn si_settings(until: Until, length: f64) -> Settings {
    let mut s = Settings::dop853(TOL, until);
    s.method = Method::Dop853 {
        rtol: TOL,
        atol: TOL * length,
    };
    s
}

#[test]
fn steel_chain_in_si_units_maps_onto_the_rescaled_run() {
    let scene = Scene::named("steel-beads").unwrap();
    let units = scene.units.unwrap();
    assert_eq!(units, steel());
    let scales = units.scales();
    let t = 15.0;

    // Rescaled: m_k = R_k^3, r_k, v_1 = 1.
    let rescaled = integrate(
        scene.system(),
        scene.initial(),
        &Settings::dop853(TOL, Until::Time(t)),
        &mut (),
    )
    .unwrap();

    // SI: M_k = (4/3) pi rho R'^3, a r'_k, V_1 = 0.1 m/s, to tau = t * time scale.
    let system = units.system(&scene.chain).unwrap();
    let initial = State::impact(system.len(), units.impact_velocity);
    let settings = si_settings(Until::Time(scales.physical_time(t)), scales.length);
    let si = integrate(&system, &initial, &settings, &mut ()).unwrap();

    assert_eq!(rescaled.stop.name(), "time_reached");
    assert_eq!(si.stop.name(), "time_reached");
    assert!((scales.rescaled_time(si.state.t) - t).abs() < 1e-12 * t);
    let v_max = rescaled.state.v.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let x_max = rescaled.state.x.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    for i in 0..system.len() {
        let v = scales.rescaled_velocity(si.state.v[i]);
        let x = scales.rescaled_position(si.state.x[i]);
        assert!(
            (v - rescaled.state.v[i]).abs() <= AGREEMENT * v_max,
            "granule {}: v {v} vs {}",
            i + 1,
            rescaled.state.v[i]
        );
        assert!(
            (x - rescaled.state.x[i]).abs() <= AGREEMENT * x_max,
            "granule {}: x {x} vs {}",
            i + 1,
            rescaled.state.x[i]
        );
    }
    // Energy maps with M_1 V_1^2.
    let e_si = system.energy(&si.state.x, &si.state.v);
    let e = scene.system().energy(&rescaled.state.x, &rescaled.state.v);
    assert!((scales.rescaled_energy(e_si) / e - 1.0).abs() < AGREEMENT);
}

/// The paper's `compress-time`, typed from the paper (independent of `bca`):
/// `T = sqrt(pi) (n M / (2 zeta))^{1/n} zdot0^{2/n - 1} Gamma(1 + 1/n) / Gamma(1/n + 1/2)`.
fn compress_time(n: f64, reduced_mass: f64, zeta: f64, zdot0: f64) -> f64 {
    std::f64::consts::PI.sqrt()
        * (n * reduced_mass / (2.0 * zeta)).powf(1.0 / n)
        * zdot0.powf(2.0 / n - 1.0)
        * gamma(1.0 + 1.0 / n)
        / gamma(1.0 / n + 0.5)
}

#[test]
fn two_bead_contact_time_is_hertz() {
    let units = steel();
    let scales = units.scales();
    let pair = Chain::monodisperse(2, 2.5).unwrap();
    let system = units.system(&pair).unwrap();
    let initial = State::impact(2, units.impact_velocity);
    let settings = si_settings(Until::LastContactOpened, scales.length);
    let run = integrate(&system, &initial, &settings, &mut ()).unwrap();
    assert_eq!(run.stop.name(), "last_contact_opened");
    let duration = run.state.t;

    // Hertz: 2.87 (mu^2 / (R_eff E*^2 v))^{1/5}, mu = M/2, R_eff = R/2.
    let mass = units.first_mass();
    let hertz = hertz_contact_time(
        mass / 2.0,
        units.radius / 2.0,
        contact_modulus(units.youngs_modulus, units.poisson_ratio),
        units.impact_velocity,
    );
    // Agreement to the constant's three digits: within half a unit of its last digit.
    let digits = 0.005 / HERTZ_CONTACT_TIME_CONSTANT;
    assert!(
        (duration / hertz - 1.0).abs() < digits,
        "{duration} s vs Hertz {hertz} s"
    );

    // Our closed form: twice compress-time with M = 1/2, zeta = r_1 = 1, zdot(0) = 1, in
    // rescaled time, mapped back; exact to the integrator's accuracy.
    let closed = scales.physical_time(2.0 * compress_time(2.5, 0.5, 1.0, 1.0));
    assert!(
        (duration / closed - 1.0).abs() < AGREEMENT,
        "{duration} s vs closed form {closed} s"
    );
}

#[test]
fn steel_scales_by_hand() {
    // M_1 = (4/3) pi 7850 (4.76e-3)^3 = 4.18879 * 7850 * 1.078502e-7 = 3.546330e-3 kg;
    // a = sqrt(2) 200e9 / (3 * 0.91) = 1.036054e11 Pa;
    // alpha = M_1 V_1^2 / (a R^3) = 3.546330e-5 / (1.036054e11 * 1.078502e-7) = 3.173773e-9;
    // length = R alpha^{2/5} = 4.76e-3 * 3.986854e-4 = 1.897743e-6 m; time = length / V_1.
    let s = steel().scales();
    assert!((s.mass / 3.546330e-3 - 1.0).abs() < 1e-6, "{}", s.mass);
    assert!(
        (s.hertz_a / 1.036054e11 - 1.0).abs() < 1e-6,
        "{}",
        s.hertz_a
    );
    assert!((s.alpha / 3.173773e-9 - 1.0).abs() < 1e-6, "{}", s.alpha);
    assert!((s.length / 1.897743e-6 - 1.0).abs() < 1e-6, "{}", s.length);
    assert!((s.time / 1.897743e-5 - 1.0).abs() < 1e-6, "{}", s.time);
}
