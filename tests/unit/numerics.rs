use decochain::numerics::*;

#[test]
fn an_exact_line_is_recovered() {
    // y = 3x - 2 at x = 0, 1, 2, 5: slope 3, intercept -2, no residual.
    let fit = line_fit(&[0.0, 1.0, 2.0, 5.0], &[-2.0, 1.0, 4.0, 13.0]).unwrap();
    assert!((fit.slope - 3.0).abs() < 1e-14);
    assert!((fit.intercept + 2.0).abs() < 1e-14);
    assert!(fit.max_residual < 1e-14);
}

#[test]
fn residual_of_a_symmetric_scatter() {
    // (0, 0), (1, 1), (2, 0): mean x 1, mean y 1/3, slope 0; residuals 1/3, 2/3, 1/3.
    let fit = line_fit(&[0.0, 1.0, 2.0], &[0.0, 1.0, 0.0]).unwrap();
    assert!(fit.slope.abs() < 1e-15);
    assert!((fit.max_residual - 2.0 / 3.0).abs() < 1e-15);
}

#[test]
fn degenerate_input_has_no_line() {
    assert!(line_fit(&[1.0], &[1.0]).is_none());
    assert!(line_fit(&[1.0, 1.0], &[0.0, 2.0]).is_none());
    assert!(line_fit(&[0.0, 1.0], &[0.0, f64::NAN]).is_none());
    assert!(line_fit(&[0.0, 1.0], &[0.0]).is_none());
}
#[test]
fn time_tolerance_is_the_floor_or_four_ulp() {
    // ulp(1) = 2^-52 = 2.2e-16, so 4 ulp is far below the 1e-12 floor.
    assert_eq!(time_tolerance(1.0), 1e-12);
    // ulp(2^17 = 131072) = 2^(17-52) = 2^-35 = 2.91e-11; 4 ulp = 2^-33 = 1.164e-10.
    assert_eq!(time_tolerance(131072.0), 2f64.powi(-33));
    assert_eq!(ulp(1.0), f64::EPSILON);
}

#[test]
fn brent_finds_roots_to_the_tolerance() {
    let mut count = 0;
    let f = |x: f64| -> Result<f64, NoBracket> {
        count += 1;
        Ok(x * x * x - 2.0 * x - 5.0)
    };
    let root = brent_root(f, (2.0, -1.0), (3.0, 16.0), 1e-12).unwrap();
    assert!((root.x - 2.094_551_481_542_327).abs() < 1e-12);
    assert!(root.upper - root.lower <= 1e-12 + 1e-15);
    assert!(count < 15);
    let step = |x: f64| -> Result<f64, NoBracket> { Ok(if x < 0.3 { -1.0 } else { 1.0 }) };
    let r = brent_root(step, (0.0, -1.0), (1.0, 1.0), 0.002).unwrap();
    assert!(r.lower <= 0.3 && 0.3 <= r.upper && r.upper - r.lower <= 0.002 + 1e-15);
    assert!(brent_root(step, (0.5, 1.0), (1.0, 1.0), 0.002).is_err());
}

#[test]
fn sign_change_of_a_cubic_meets_the_tolerance() {
    // f = x^3 - 0.2: root 0.2^(1/3).
    let root = 0.2f64.cbrt();
    let f = |x: f64| x * x * x - 0.2;
    let b = sign_change(f, (0.0, f(0.0)), (1.0, f(1.0)), 1e-12);
    assert!(b.before <= root && root <= b.after, "{b:?}");
    assert!(b.after - b.before <= 1e-12 + 1e-15);
    assert!(f(b.before) <= 0.0 && f(b.after) > 0.0);
}

#[test]
fn sign_change_leaves_a_zero_plateau_at_its_end() {
    // f = 0 on [0, 0.4], x - 0.4 after: the class (f > 0) changes at 0.4, not at 0.
    let f = |x: f64| (x - 0.4).max(0.0);
    let b = sign_change(f, (0.0, f(0.0)), (1.0, f(1.0)), 1e-12);
    assert!((b.after - 0.4).abs() <= 1e-12, "{b:?}");
    assert!(f(b.before) <= 0.0 && f(b.after) > 0.0);
}

#[test]
fn sign_change_works_from_positive_to_non_positive() {
    // f = cos(3 x): root at x = pi / 6; NaN counts as non-positive.
    let f = |x: f64| (3.0 * x).cos();
    let b = sign_change(f, (0.0, f(0.0)), (1.0, f(1.0)), 1e-12);
    assert!(f(b.before) > 0.0 && f(b.after) <= 0.0);
    assert!((b.after - std::f64::consts::PI / 6.0).abs() <= 1e-12);
    let nan_after = |x: f64| if x < 0.5 { 1.0 } else { f64::NAN };
    let b = sign_change(nan_after, (0.0, 1.0), (1.0, f64::NAN), 1e-9);
    assert!(b.before < 0.5 && b.after >= 0.5 && b.after - b.before <= 1e-9 + 1e-15);
    // No change of class: the given ends.
    let same = sign_change(|_| 1.0, (0.0, 1.0), (1.0, 1.0), 1e-9);
    assert_eq!((same.before, same.after), (0.0, 1.0));
}

#[test]
fn median_of_odd_and_even_counts() {
    assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
    assert_eq!(median(&[4.0, 1.0, 2.0, 3.0]), 2.5);
    assert!(median(&[]).is_nan());
}
