//! Least-squares lines: the timing model's `TExec = TSetup + n * c` fitted to jobs, and any
//! plot's `fit`.

/// A least-squares line `y = intercept + slope * x`, and how well it fits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fit {
    /// The intercept.
    pub intercept: f64,
    /// The slope.
    pub slope: f64,
    /// Coefficient of determination.
    pub r2: f64,
    /// Points fitted.
    pub points: usize,
}

/// Returns the least-squares line through the (x, y) points.
pub fn fit(points: &[(f64, f64)]) -> Fit {
    let n = points.len() as f64;
    let (mx, my) = points
        .iter()
        .fold((0.0, 0.0), |(a, b), &(x, y)| (a + x / n, b + y / n));
    let sxx: f64 = points.iter().map(|&(x, _)| (x - mx).powi(2)).sum();
    let sxy: f64 = points.iter().map(|&(x, y)| (x - mx) * (y - my)).sum();
    let syy: f64 = points.iter().map(|&(_, y)| (y - my).powi(2)).sum();
    let slope = if sxx > 0.0 { sxy / sxx } else { 0.0 };
    let intercept = my - slope * mx;
    Fit {
        intercept,
        slope,
        r2: r2_of(points, |x| intercept + slope * x, syy),
        points: points.len(),
    }
}

/// Returns the coefficient of determination of `line` on the (x, y) points whose y have the
/// summed squared deviation `syy` from their mean.
fn r2_of(points: &[(f64, f64)], line: impl Fn(f64) -> f64, syy: f64) -> f64 {
    let residual: f64 = points.iter().map(|&(x, y)| (y - line(x)).powi(2)).sum();
    if syy > 0.0 { 1.0 - residual / syy } else { 1.0 }
}

/// Returns the coefficient of determination of the line `intercept + slope * x` (fitted
/// elsewhere) on the (x, y) points.
pub fn r2_of_line(points: &[(f64, f64)], intercept: f64, slope: f64) -> f64 {
    let n = points.len().max(1) as f64;
    let my = points.iter().map(|&(_, y)| y).sum::<f64>() / n;
    let syy: f64 = points.iter().map(|&(_, y)| (y - my).powi(2)).sum();
    r2_of(points, |x| intercept + slope * x, syy)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_line_fits_itself_exactly() {
        let points: Vec<(f64, f64)> = (0..10).map(|i| (i as f64, 2.0 + 0.5 * i as f64)).collect();
        let f = fit(&points);
        assert!((f.intercept - 2.0).abs() < 1e-12 && (f.slope - 0.5).abs() < 1e-12);
        assert!((f.r2 - 1.0).abs() < 1e-12);
        let noisy = [(0.0, 0.0), (1.0, 2.0), (2.0, 1.0), (3.0, 3.0)];
        assert!(fit(&noisy).r2 < 1.0);
    }
}
