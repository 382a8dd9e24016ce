//! Level crossings and peaks of sampled records (analysis.md §7–8).
//!
//! - Rice: ν⁺(b) = ν0⁺ exp(−(b − μ)²/(2σ²)) for a stationary Gaussian process.
//! - Counted rate: samples with x_k < b ≤ x_{k+1}, divided by the window duration.
//! - One maximum per zero up-crossing cycle (Rayleigh: P(A > a) = e^{−a²/2σ²}), and all local
//!   maxima x_{k−1} < x_k ≥ x_{k+1} (Cartwright & Longuet-Higgins).

use statrs::distribution::{ContinuousCDF, Normal};

/// Rice's up-crossing rate of level `b`, Hz.
pub fn rice_upcrossing_rate_hz(nu0_plus_hz: f64, mean: f64, sigma: f64, b: f64) -> f64 {
    nu0_plus_hz * (-(b - mean).powi(2) / (2.0 * sigma * sigma)).exp()
}

/// Number of up-crossings of `b`: samples with x_k < b ≤ x_{k+1}.
pub fn count_upcrossings(x: &[f64], b: f64) -> usize {
    x.windows(2).filter(|w| w[0] < b && b <= w[1]).count()
}

/// Largest sample, measured from `mean`, between successive up-crossings of `mean` (one maximum
/// per cycle; the partial cycles before the first and after the last crossing are dropped).
pub fn cycle_maxima(x: &[f64], mean: f64) -> Vec<f64> {
    let mut out = Vec::new();
    let mut current: Option<f64> = None;
    for w in x.windows(2) {
        if let Some(m) = current.as_mut() {
            *m = m.max(w[0] - mean);
        }
        if w[0] < mean && mean <= w[1] {
            if let Some(m) = current {
                out.push(m);
            }
            current = Some(f64::NEG_INFINITY);
        }
    }
    out
}

/// All local maxima x_{k−1} < x_k ≥ x_{k+1}, measured from `mean`.
pub fn local_maxima(x: &[f64], mean: f64) -> Vec<f64> {
    x.windows(3)
        .filter(|w| w[0] < w[1] && w[1] >= w[2])
        .map(|w| w[1] - mean)
        .collect()
}

/// Rayleigh exceedance P(A > a) = exp(−a²/(2σ²)).
pub fn rayleigh_exceedance(a: f64, sigma: f64) -> f64 {
    (-(a * a) / (2.0 * sigma * sigma)).exp()
}

/// Cartwright–Longuet-Higgins exceedance of all maxima at standardised level h, bandwidth ε:
/// P(η > h) = Φ(−h/ε) + √(1−ε²) e^{−h²/2} Φ(h√(1−ε²)/ε).
pub fn clh_exceedance(h: f64, epsilon: f64) -> f64 {
    let phi = Normal::standard();
    let s = (1.0 - epsilon * epsilon).sqrt();
    phi.cdf(-h / epsilon) + s * (-h * h / 2.0).exp() * phi.cdf(h * s / epsilon)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counting_on_a_sinusoid() {
        let fs = 1000.0;
        let x: Vec<f64> = (0..10_000)
            .map(|k| (2.0 * std::f64::consts::PI * 3.0 * k as f64 / fs + 0.1).sin())
            .collect();
        assert_eq!(count_upcrossings(&x, 0.0), 30);
        assert_eq!(count_upcrossings(&x, 1.1), 0);
        let peaks = cycle_maxima(&x, 0.0);
        assert_eq!(peaks.len(), 29);
        assert!(peaks.iter().all(|p| (p - 1.0).abs() < 1e-4));
        assert_eq!(local_maxima(&x, 0.0).len(), 30);
    }

    /// O12: CLH at ε = 0.577: 0.9084, 0.4981, 0.1105, 0.0091 at h = 0…3; ε → 0 tends to Rayleigh.
    #[test]
    fn clh_oracle() {
        for (h, p) in [(0.0, 0.9084), (1.0, 0.4981), (2.0, 0.1105), (3.0, 0.0091)] {
            assert!(
                (clh_exceedance(h, 0.577) - p).abs() < 5e-4,
                "h={h}: {}",
                clh_exceedance(h, 0.577)
            );
        }
        assert!((clh_exceedance(2.0, 1e-6) - rayleigh_exceedance(2.0, 1.0)).abs() < 1e-9);
        assert!((rayleigh_exceedance(1.0, 1.0) - 0.6065).abs() < 1e-4);
    }
}
