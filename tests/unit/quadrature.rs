use decochain::quadrature::*;

#[test]
fn integrates_inverse_sqrt_exactly() {
    // int_0^1 du / sqrt(1 - u) = 2 (the n -> 1 limit), a pure endpoint singularity.
    let r = tanh_sinh_unit(|_, c| 1.0 / c.sqrt(), 1e-14).unwrap();
    assert!((r.value - 2.0).abs() < 1e-14, "{r:?}");
    assert!(r.error_estimate >= (r.value - 2.0).abs());
}

#[test]
fn harmonic_case_is_a_quarter_circle() {
    // n = 2: int_0^1 du / sqrt(1 - u^2) = pi / 2.
    let r = tanh_sinh_unit(|u, c| inverse_rate(2.0, u, c), 1e-14).unwrap();
    assert!(
        (r.value - std::f64::consts::FRAC_PI_2).abs() < 1e-15,
        "{r:?}"
    );
}

#[test]
fn rejects_bad_tolerance() {
    assert!(matches!(
        tanh_sinh_unit(|_, _| 1.0, 0.0),
        Err(QuadratureError::InvalidTolerance { .. })
    ));
}
