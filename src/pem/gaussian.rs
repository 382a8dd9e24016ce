//! What σ(t) gives for a Gaussian response: the zero up-crossing rate and the probability that a
//! linear current leaves the range a PD magnet can apply (the clamping PEM cannot represent).

use statrs::function::erf::erfc;

/// Standard normal upper tail Q(z) = P(Z > z) = erfc(z/√2)/2.
pub fn normal_upper_tail(z: f64) -> f64 {
    0.5 * erfc(z / std::f64::consts::SQRT_2)
}

/// Rice's zero up-crossing rate of a Gaussian process with rate, ν₀⁺ = σ_ẏ/(2πσ_y) [Hz]
/// (analysis.md §7); 0 where σ_y = 0.
pub fn nu0_plus_hz(sigma: f64, sigma_dot: f64) -> f64 {
    if sigma > 0.0 {
        sigma_dot / (std::f64::consts::TAU * sigma)
    } else {
        0.0
    }
}

/// P(I < 0) + P(I > I_max) for a Gaussian current with mean `mean_a` and deviation `sigma_a`:
/// the probability that the PD law would clamp (conventions: I_max optional).
pub fn clamp_probability(mean_a: f64, sigma_a: f64, max_current_a: Option<f64>) -> f64 {
    if sigma_a <= 0.0 {
        let out = mean_a < 0.0 || max_current_a.is_some_and(|m| mean_a > m);
        return if out { 1.0 } else { 0.0 };
    }
    let low = normal_upper_tail(mean_a / sigma_a);
    let high = max_current_a.map_or(0.0, |m| normal_upper_tail((m - mean_a) / sigma_a));
    low + high
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tails_and_rates() {
        assert!((normal_upper_tail(0.0) - 0.5).abs() < 1e-15);
        assert!((normal_upper_tail(1.959963984540054) - 0.025).abs() < 1e-9);
        assert!((nu0_plus_hz(2.0, 4.0 * std::f64::consts::PI) - 1.0).abs() < 1e-15);
        assert!(nu0_plus_hz(0.0, 1.0).abs() < f64::MIN_POSITIVE);
        let p = clamp_probability(25.74, 25.74 / 3.0, Some(2.0 * 25.74));
        assert!((p - 2.0 * normal_upper_tail(3.0)).abs() < 1e-15 * p.max(1.0));
        assert!((clamp_probability(-1.0, 0.0, None) - 1.0).abs() < 1e-15);
    }
}
