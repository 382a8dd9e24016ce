//! Binomial confidence intervals for Monte Carlo exceedance probabilities (analysis.md §11).

use statrs::distribution::{Beta, ContinuousCDF, Normal};

/// Wilson score interval for k successes in n trials at `confidence_level`:
/// centre (p̂ + z²/2n)/(1 + z²/n), half-width z√(p̂(1 − p̂)/n + z²/4n²)/(1 + z²/n).
pub fn wilson(k: u64, n: u64, confidence_level: f64) -> (f64, f64) {
    let z = Normal::standard().inverse_cdf(1.0 - (1.0 - confidence_level) / 2.0);
    let (kf, nf) = (k as f64, n as f64);
    let p = kf / nf;
    let denom = 1.0 + z * z / nf;
    let centre = (p + z * z / (2.0 * nf)) / denom;
    let half = z * (p * (1.0 - p) / nf + z * z / (4.0 * nf * nf)).sqrt() / denom;
    ((centre - half).max(0.0), (centre + half).min(1.0))
}

/// Clopper–Pearson (exact) interval: [B⁻¹(α/2; k, n−k+1), B⁻¹(1−α/2; k+1, n−k)], 0 at k = 0 and 1 at k = n.
pub fn clopper_pearson(k: u64, n: u64, confidence_level: f64) -> (f64, f64) {
    let alpha = 1.0 - confidence_level;
    let (kf, nf) = (k as f64, n as f64);
    let lo = if k == 0 {
        0.0
    } else {
        Beta::new(kf, nf - kf + 1.0)
            .expect("k ≥ 1")
            .inverse_cdf(alpha / 2.0)
    };
    let hi = if k == n {
        1.0
    } else {
        Beta::new(kf + 1.0, nf - kf)
            .expect("k < n")
            .inverse_cdf(1.0 - alpha / 2.0)
    };
    (lo, hi)
}

#[cfg(test)]
#[allow(clippy::float_cmp)] // the interval ends are exactly 0 and 1 by definition
mod tests {
    use super::*;

    /// O15: k = 3, n = 200: Wilson [0.00511, 0.04317], Clopper–Pearson [0.00310, 0.04321];
    /// k = 0: CP upper 0.018275 = 1 − 0.025^{1/200}.
    #[test]
    fn worked_checks() {
        let (a, b) = wilson(3, 200, 0.95);
        assert!(
            (a - 0.00511).abs() < 1e-5 && (b - 0.04317).abs() < 1e-5,
            "{a} {b}"
        );
        let (a, b) = clopper_pearson(3, 200, 0.95);
        assert!(
            (a - 0.00310).abs() < 1e-5 && (b - 0.04321).abs() < 1e-5,
            "{a} {b}"
        );
        let (a, b) = clopper_pearson(0, 200, 0.95);
        assert!(
            a == 0.0
                && (b - 0.018275).abs() < 1e-5
                && (b - (1.0 - 0.025f64.powf(1.0 / 200.0))).abs() < 1e-9
        );
        let (_, b) = clopper_pearson(200, 200, 0.95);
        assert!(b == 1.0);
    }
}
