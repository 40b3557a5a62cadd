use decochain::claims::chain::numerics::*;

#[test]
fn line_fit_recovers_a_line_and_its_residual() {
    let x: Vec<f64> = (21..50).map(f64::from).collect();
    let y: Vec<f64> = x.iter().map(|x| 2.5 * x - 3.0).collect();
    let fit = line_fit(&x, &y).unwrap();
    assert!((fit.slope - 2.5).abs() < 1e-13 && (fit.intercept + 3.0).abs() < 1e-11);
    assert!(fit.max_residual < 1e-11);
    assert!(line_fit(&[1.0, 1.0], &[0.0, 1.0]).is_err());
    assert!(line_fit(&[1.0], &[0.0]).is_err());
}
