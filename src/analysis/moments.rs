//! Spectral moments and bandwidth parameters (analysis.md §6, conventions.md §5).
//!
//! Hz-based moments of a one-sided density W(f): M_k = ∫_{f_lo}^{f_hi} f^k W(f) df. From an
//! estimate they are the trapezoid rule over the bins with f_lo ≤ f_k ≤ f_hi; from an analytic
//! density adaptive quadrature over the same limits. The limits are part of the result: M4 (and
//! often M2) depend strongly on f_hi.

use crate::numerics::quadrature::adaptive_gauss_kronrod;

/// How a set of moments was integrated (metadata `moment_method`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MomentMethod {
    /// Trapezoid rule over estimated bins.
    Trapezoid,
    /// Adaptive Gauss–Kronrod on an analytic density.
    AdaptiveQuadrature,
}

impl MomentMethod {
    /// The metadata name.
    pub fn as_str(self) -> &'static str {
        match self {
            MomentMethod::Trapezoid => "trapezoid",
            MomentMethod::AdaptiveQuadrature => "adaptive_quadrature",
        }
    }
}

/// Hz-based spectral moments M0, M1, M2, M4 with their integration limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpectralMoments {
    /// M0 = σ².
    pub m0: f64,
    /// M1.
    pub m1: f64,
    /// M2 = σ_ẋ²/(2π)².
    pub m2: f64,
    /// M4 = σ_ẍ²/(2π)⁴.
    pub m4: f64,
    /// Lower limit, Hz.
    pub f_low_hz: f64,
    /// Upper limit, Hz.
    pub f_high_hz: f64,
    /// Integration method.
    pub method: MomentMethod,
}

impl SpectralMoments {
    /// Moments of an estimated density by the trapezoid rule over bins in [f_lo, f_hi].
    pub fn from_estimate(frequency_hz: &[f64], psd: &[f64], f_low_hz: f64, f_high_hz: f64) -> Self {
        let mut m = [0.0; 4];
        let pts: Vec<(f64, f64)> = frequency_hz
            .iter()
            .zip(psd)
            .filter(|(f, _)| **f >= f_low_hz && **f <= f_high_hz)
            .map(|(f, p)| (*f, *p))
            .collect();
        for w in pts.windows(2) {
            let ((f0, p0), (f1, p1)) = (w[0], w[1]);
            for (j, k) in [0, 1, 2, 4].into_iter().enumerate() {
                m[j] += 0.5 * (f1 - f0) * (f0.powi(k) * p0 + f1.powi(k) * p1);
            }
        }
        Self {
            m0: m[0],
            m1: m[1],
            m2: m[2],
            m4: m[3],
            f_low_hz,
            f_high_hz,
            method: MomentMethod::Trapezoid,
        }
    }

    /// Moments of an analytic one-sided density per Hz by adaptive quadrature.
    pub fn from_density(density: impl Fn(f64) -> f64, f_low_hz: f64, f_high_hz: f64) -> Self {
        let m =
            |k: i32| adaptive_gauss_kronrod(|f| f.powi(k) * density(f), f_low_hz, f_high_hz, 1e-11);
        Self {
            m0: m(0),
            m1: m(1),
            m2: m(2),
            m4: m(4),
            f_low_hz,
            f_high_hz,
            method: MomentMethod::AdaptiveQuadrature,
        }
    }

    /// The same spectral shape at variance `variance`: every moment times variance/M0 (ν0⁺,
    /// ν_max, α1, α2, q, ε unchanged). For a transient in a tapered Welch segment the shape is
    /// the estimate's, the level is not: the taper weights a burst at the segment centre by up to
    /// 1/mean(w²) (2.67 for Hann), so the time-domain variance sets it. Unchanged if M0 or
    /// `variance` is not positive.
    pub fn at_variance(self, variance: f64) -> Self {
        if !(self.m0 > 0.0 && variance > 0.0 && variance.is_finite()) {
            return self;
        }
        let k = variance / self.m0;
        Self {
            m0: variance,
            m1: self.m1 * k,
            m2: self.m2 * k,
            m4: self.m4 * k,
            ..self
        }
    }

    /// σ = √M0.
    pub fn sigma(&self) -> f64 {
        self.m0.sqrt()
    }

    /// Zero up-crossing rate ν0⁺ = √(M2/M0), Hz.
    pub fn nu0_plus_hz(&self) -> f64 {
        (self.m2 / self.m0).sqrt()
    }

    /// Rate of maxima ν_max = √(M4/M2), Hz.
    pub fn nu_max_hz(&self) -> f64 {
        (self.m4 / self.m2).sqrt()
    }

    /// α1 = M1/√(M0 M2).
    pub fn alpha1(&self) -> f64 {
        self.m1 / (self.m0 * self.m2).sqrt()
    }

    /// α2 = M2/√(M0 M4) (irregularity factor).
    pub fn alpha2(&self) -> f64 {
        self.m2 / (self.m0 * self.m4).sqrt()
    }

    /// Bandwidth ε = √(1 − α2²).
    pub fn epsilon(&self) -> f64 {
        (1.0 - self.alpha2().powi(2)).max(0.0).sqrt()
    }

    /// Vanmarcke's bandwidth q = √(1 − α1²).
    pub fn q_vanmarcke(&self) -> f64 {
        (1.0 - self.alpha1().powi(2)).max(0.0).sqrt()
    }

    /// Vanmarcke's modified bandwidth δ_e = q^1.2.
    pub fn delta_e(&self) -> f64 {
        self.q_vanmarcke().powf(1.2)
    }
}

/// Cut-off sensitivity of M4: |M4(f_hi) − M4(0.75 f_hi)| / M4(f_hi) (analysis.md §6; warn above 0.1).
pub fn m4_cutoff_sensitivity(
    frequency_hz: &[f64],
    psd: &[f64],
    f_low_hz: f64,
    f_high_hz: f64,
) -> f64 {
    let full = SpectralMoments::from_estimate(frequency_hz, psd, f_low_hz, f_high_hz).m4;
    let cut = SpectralMoments::from_estimate(frequency_hz, psd, f_low_hz, 0.75 * f_high_hz).m4;
    ((full - cut) / full).abs()
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use std::f64::consts::PI;

    /// One-sided per-Hz PSD of an SDOF ẍ + 2ζω_n ẋ + ω_n² x = w, W_w = W0: W0 |H|².
    pub(crate) fn sdof_psd(f: f64, fn_hz: f64, zeta: f64, w0: f64) -> f64 {
        let (w, wn) = (2.0 * PI * f, 2.0 * PI * fn_hz);
        w0 / ((wn * wn - w * w).powi(2) + (2.0 * zeta * wn * w).powi(2))
    }

    /// O1 (σ² = W0/(8ζω_n³)), O5 (ν0⁺ = f_n) and O14 (q = 0.15784 at ζ = 0.02).
    #[test]
    fn sdof_moments_oracles() {
        let (fn_hz, zeta, w0) = (2.0, 0.02, 1.0);
        let wn = 2.0 * PI * fn_hz;
        // moments over [0, ∞): split at the resonance, tail beyond 2000 Hz is below 1e-13 of M0, M1 and M2
        let m = SpectralMoments::from_density(|f| sdof_psd(f, fn_hz, zeta, w0), 0.0, 2000.0);
        assert_relative_eq!(m.m0, w0 / (8.0 * zeta * wn.powi(3)), max_relative = 1e-9);
        // σ_ẋ² = W0/(8ζω_n) → M2 = σ_ẋ²/(2π)², less the tail ∫_F^∞ f² W0/((2π)⁴f⁴) df = W0/((2π)⁴F)
        // beyond F = 2000 Hz (relative correction O((f_n/F)²) ≈ 1e-6 of the tail)
        let tail = w0 / ((2.0 * PI).powi(4) * 2000.0);
        assert_relative_eq!(
            m.m2,
            w0 / (8.0 * zeta * wn) / (2.0 * PI).powi(2) - tail,
            max_relative = 1e-9
        );
        let m_wide = SpectralMoments::from_density(|f| sdof_psd(f, fn_hz, zeta, w0), 0.0, 1e7);
        assert_relative_eq!(m_wide.nu0_plus_hz(), fn_hz, max_relative = 1e-7);
        let alpha1 = (1.0 - (2.0 / PI) * (zeta / (1.0 - zeta * zeta).sqrt()).atan())
            / (1.0 - zeta * zeta).sqrt();
        let m_inf = SpectralMoments::from_density(|f| sdof_psd(f, fn_hz, zeta, w0), 0.0, 1e6);
        assert_relative_eq!(m_inf.alpha1(), alpha1, max_relative = 1e-6);
        assert!(
            (m_inf.q_vanmarcke() - 0.15784).abs() < 1e-4,
            "q = {}",
            m_inf.q_vanmarcke()
        );
    }

    #[test]
    fn trapezoid_moments_of_a_flat_band() {
        let f: Vec<f64> = (0..=1000).map(|k| k as f64 * 0.01).collect();
        let p = vec![2.0; f.len()];
        let m = SpectralMoments::from_estimate(&f, &p, 1.0, 5.0);
        assert_relative_eq!(m.m0, 8.0, max_relative = 1e-12);
        assert_relative_eq!(m.m1, 24.0, max_relative = 1e-12);
        assert_relative_eq!(m.m2, 2.0 * (125.0 - 1.0) / 3.0, max_relative = 1e-4);
        let s = m4_cutoff_sensitivity(&f, &p, 1.0, 5.0);
        assert_relative_eq!(
            s,
            1.0 - (3.75f64.powi(5) - 1.0) / (5f64.powi(5) - 1.0),
            max_relative = 1e-3
        );
    }
}
