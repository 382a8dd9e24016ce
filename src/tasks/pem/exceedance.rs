//! Non-stationary first-passage estimates of analysis.md §9.5 from the exact μ(t), σ(t), σ_ẏ(t)
//! and the first spectral moment: Poisson P = 1 − exp(−∫ν⁺(b, t)dt) with
//! ν⁺(b, t) = ν₀⁺(t) exp(−(b − μ(t))²/2σ²(t)), and Vanmarcke's clump-corrected rate with
//! δ_e = q(t)^1.2, q² = 1 − λ₁²/(λ₀λ₂) from the time-varying moments.

use crate::pem::gaussian::nu0_plus_hz;
use crate::scenario::Barrier;

/// One channel's time-varying moments over the analysis window (uniform spacing `dt_s`).
pub(super) struct Moments<'a> {
    pub dt_s: f64,
    pub mean: &'a [f64],
    pub variance: &'a [f64],
    pub rate_variance: &'a [f64],
    /// Σ f_k c_k(t) [unit²·Hz].
    pub first_moment: &'a [f64],
}

/// (Poisson, Vanmarcke) probabilities that the window's statistic of `barrier` exceeds `b`
/// (upper: up-crossings of b; lower: down-crossings of b; abs: both of ±b).
pub(super) fn nonstationary_first_passage(m: &Moments, barrier: Barrier, b: f64) -> (f64, f64) {
    let (mut poisson, mut vanmarcke) = (0.0, 0.0);
    for t in 0..m.mean.len() {
        let var = m.variance[t];
        if var <= 0.0 {
            continue;
        }
        let sigma = var.sqrt();
        let nu0 = nu0_plus_hz(sigma, m.rate_variance[t].sqrt());
        // Hz moments: λ₀ = σ², λ₁ = Σ f c, λ₂ = σ_ẏ²/(2π)²
        let l2 = m.rate_variance[t] / (std::f64::consts::TAU).powi(2);
        let q2 = 1.0 - m.first_moment[t].powi(2) / (var * l2);
        let delta_e = q2.clamp(0.0, 1.0).sqrt().powf(1.2);
        let levels: &[f64] = match barrier {
            Barrier::Upper | Barrier::Lower => &[b],
            Barrier::Abs => &[b, -b],
        };
        for &level in levels {
            let r = (level - m.mean[t]).abs() / sigma;
            let e = (-0.5 * r * r).exp();
            poisson += nu0 * e * m.dt_s;
            // single-barrier Vanmarcke rate (√(2π) δ_e r), analysis.md §9.2, at most Poisson's
            let clump = if e < 1.0 {
                (1.0 - (-(2.0 * std::f64::consts::PI).sqrt() * delta_e * r).exp()) / (1.0 - e)
            } else {
                1.0
            };
            vanmarcke += nu0 * e * clump.min(1.0) * m.dt_s;
        }
    }
    (1.0 - (-poisson).exp(), 1.0 - (-vanmarcke).exp())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A stationary window (μ = 0, σ = 1, ν₀⁺ = 1 Hz) gives the stationary Poisson forms of
    /// analysis.md §9.1; a narrow band (q → 0) lowers Vanmarcke's estimate well below Poisson's;
    /// a broad one (q = 1) leaves it at Poisson's; a mean shifts the barrier.
    #[test]
    fn stationary_window_gives_the_stationary_forms() {
        let (n, dt) = (10_000, 1e-3);
        let (t, r) = (n as f64 * dt, 2.5);
        let (zero, one) = (vec![0.0; n], vec![1.0; n]);
        let rate = vec![std::f64::consts::TAU.powi(2); n];
        let narrow = vec![0.999; n];
        let m = Moments {
            dt_s: dt,
            mean: &zero,
            variance: &one,
            rate_variance: &rate,
            first_moment: &narrow,
        };
        let (pu, vu) = nonstationary_first_passage(&m, Barrier::Upper, r);
        let (pa, _) = nonstationary_first_passage(&m, Barrier::Abs, r);
        let want = 1.0 - (-t * (-0.5 * r * r).exp()).exp();
        assert!((pu - want).abs() < 1e-12, "{pu} {want}");
        let want2 = 1.0 - (-2.0 * t * (-0.5 * r * r).exp()).exp();
        assert!((pa - want2).abs() < 1e-12);
        assert!(vu < 0.5 * pu, "narrow band: {vu} vs {pu}");
        let broad = Moments {
            first_moment: &zero,
            ..m
        };
        let (pb, vb) = nonstationary_first_passage(&broad, Barrier::Upper, r);
        assert!(
            (pb - pu).abs() < 1e-15 && (vb - pb).abs() < 1e-15,
            "{vb} {pb}"
        );
        let shifted = Moments { mean: &one, ..m };
        let (ps, _) = nonstationary_first_passage(&shifted, Barrier::Upper, r + 1.0);
        assert!((ps - pu).abs() < 1e-12);
    }
}
