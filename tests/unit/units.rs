use decochain::chain::{contact_stiffness, Chain};
use decochain::units::*;

#[test]
fn hertz_a_of_steel() {
    // sqrt(2) * 200e9 / (3 * (1 - 0.09)) = 282.8427e9 / 2.73 = 1.036054e11 Pa.
    let a = hertz_a(200e9, 0.3);
    assert!((a / 1.036_054e11 - 1.0).abs() < 1e-6, "{a}");
}

#[test]
fn hertz_a_matches_hertz_law() {
    // (4/3) E* sqrt(R_eff) = a r' for any two radii of the same material.
    let (e, nu, r1, r2): (f64, f64, f64, f64) = (70e9, 0.25, 2e-3, 0.5e-3);
    let hertz = 4.0 / 3.0 * contact_modulus(e, nu) * (r1 * r2 / (r1 + r2)).sqrt();
    let paper = hertz_a(e, nu) * contact_stiffness(r1, r2);
    assert!((hertz / paper - 1.0).abs() < 1e-14);
}

#[test]
fn exact_constant_rounds_to_printed() {
    // 2 sqrt(pi) Gamma(1.4)/Gamma(0.9) = 2.94327; (15/16)^0.4 = 0.974519; product 2.86827.
    let c = hertz_contact_time_constant();
    assert!((c - 2.86827).abs() < 1e-5, "{c}");
    assert_eq!((c * 100.0).round() / 100.0, HERTZ_CONTACT_TIME_CONSTANT);
}

#[test]
fn scales_invert() {
    let u = PhysicalUnits::new(4.76e-3, 7850.0, 200e9, 0.3, 0.1).unwrap();
    let s = u.scales();
    // alpha = M1 V1^2 / (a R^3): M1 = 4/3 pi 7850 (4.76e-3)^3 = 3.54633e-3 kg.
    assert!((s.mass / 3.54633e-3 - 1.0).abs() < 1e-5);
    let expected_alpha = s.mass * 0.01 / (hertz_a(200e9, 0.3) * 4.76e-3f64.powi(3));
    assert!((s.alpha / expected_alpha - 1.0).abs() < 1e-14);
    assert!((s.rescaled_time(s.physical_time(3.7)) - 3.7).abs() < 1e-14);
    assert!((s.rescaled_position(s.physical_position(0.2)) - 0.2).abs() < 1e-15);
    assert!((s.rescaled_velocity(s.physical_velocity(0.5)) - 0.5).abs() < 1e-15);
    assert!((s.time - s.length / 0.1).abs() < 1e-20);
}

#[test]
fn validation_names_the_field() {
    assert!(matches!(
        PhysicalUnits::new(-1.0, 7850.0, 200e9, 0.3, 0.1),
        Err(UnitsError::Radius { .. })
    ));
    assert!(matches!(
        PhysicalUnits::new(1e-3, 7850.0, 200e9, 0.6, 0.1),
        Err(UnitsError::PoissonRatio { .. })
    ));
    assert!(matches!(
        PhysicalUnits::new(1e-3, 7850.0, 200e9, 0.3, f64::NAN),
        Err(UnitsError::ImpactVelocity { .. })
    ));
}

#[test]
fn si_system_is_the_rescaled_system_scaled() {
    // m_k = M_k / M_1 and, per EOM-1 / eq:motion_rescaled, a r'_k = r_k * a sqrt(R'_1).
    let chain = Chain::decorated(3, 0.3, 2.5).unwrap();
    let u = PhysicalUnits::new(4.76e-3, 7850.0, 200e9, 0.3, 0.1).unwrap();
    let sys = u.system(&chain).unwrap();
    let m1 = u.first_mass();
    for (m_si, m) in sys.masses().iter().zip(chain.masses()) {
        assert!((m_si / m1 / m - 1.0).abs() < 1e-14);
    }
    let scale = u.hertz_a() * u.radius.sqrt();
    for (c_si, c) in sys.stiffnesses().iter().zip(chain.stiffnesses()) {
        assert!((c_si / scale / c - 1.0).abs() < 1e-14);
    }
}
