//! Small statistics shared by claims, report and tests: the least-squares line.

use serde::{Deserialize, Serialize};

/// A least-squares line `y = slope x + intercept` and how well it fits.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LineFit {
    /// The slope.
    pub slope: f64,
    /// The intercept.
    pub intercept: f64,
    /// The largest absolute residual `|y_i - (slope x_i + intercept)|`.
    pub max_residual: f64,
    /// Number of points fitted.
    pub points: usize,
}

/// The least-squares line through `(x_i, y_i)`; `None` for fewer than two points, different
/// lengths, non-finite values or all `x_i` equal.
pub fn line_fit(x: &[f64], y: &[f64]) -> Option<LineFit> {
    if x.len() != y.len() || x.len() < 2 || x.iter().chain(y).any(|v| !v.is_finite()) {
        return None;
    }
    let n = x.len() as f64;
    let mx = x.iter().sum::<f64>() / n;
    let my = y.iter().sum::<f64>() / n;
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx) * (a - mx)).sum();
    if sxx == 0.0 {
        return None;
    }
    let slope = sxy / sxx;
    let intercept = my - slope * mx;
    let max_residual = x
        .iter()
        .zip(y)
        .map(|(a, b)| (b - (slope * a + intercept)).abs())
        .fold(0.0, f64::max);
    Some(LineFit {
        slope,
        intercept,
        max_residual,
        points: x.len(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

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
}
