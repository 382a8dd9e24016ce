//! First-passage probabilities and peak factors of a stationary Gaussian process (analysis.md §9).
//! r = b/σ (zero mean), duration T, zero up-crossing rate ν0⁺.

/// Poisson, single barrier x > b: P_f = 1 − exp(−ν0⁺ T e^{−r²/2}).
pub fn poisson_single(nu0_plus_hz: f64, duration_s: f64, r: f64) -> f64 {
    -(-nu0_plus_hz * duration_s * (-r * r / 2.0).exp()).exp_m1()
}

/// Poisson, symmetric double barrier |x| > b: P_f = 1 − exp(−2ν0⁺ T e^{−r²/2}).
pub fn poisson_double(nu0_plus_hz: f64, duration_s: f64, r: f64) -> f64 {
    poisson_single(2.0 * nu0_plus_hz, duration_s, r)
}

/// Vanmarcke (1975), double barrier, δ_e = q^1.2:
/// P_f = 1 − (1 − e^{−r²/2}) exp[−2ν0⁺T (1 − e^{−√(π/2) δ_e r}) / (e^{r²/2} − 1)].
pub fn vanmarcke_double(nu0_plus_hz: f64, duration_s: f64, r: f64, delta_e: f64) -> f64 {
    let a = (-r * r / 2.0).exp();
    let clump = 1.0 - (-(std::f64::consts::PI / 2.0).sqrt() * delta_e * r).exp();
    1.0 - (1.0 - a) * (-2.0 * nu0_plus_hz * duration_s * clump / (r * r / 2.0).exp_m1()).exp()
}

/// Vanmarcke, single barrier x > b (the literature's variant of the double-barrier form, with
/// √(2π) in the clump factor and ν0⁺T; analysis.md §9.2 asks to verify it against Vanmarcke 1975):
/// P_f = 1 − (1 − e^{−r²/2}) exp[−ν0⁺T (1 − e^{−√(2π) δ_e r}) / (e^{r²/2} − 1)].
pub fn vanmarcke_single(nu0_plus_hz: f64, duration_s: f64, r: f64, delta_e: f64) -> f64 {
    let a = (-r * r / 2.0).exp();
    let clump = 1.0 - (-(2.0 * std::f64::consts::PI).sqrt() * delta_e * r).exp();
    1.0 - (1.0 - a) * (-nu0_plus_hz * duration_s * clump / (r * r / 2.0).exp_m1()).exp()
}

/// Davenport (1964) peak factor of the maximum over N = ν T cycles: (mean, standard deviation) in
/// units of σ: √(2 ln N) + 0.5772/√(2 ln N) and (π/√6)/√(2 ln N).
pub fn davenport_peak_factor(n_cycles: f64) -> (f64, f64) {
    let s = (2.0 * n_cycles.ln()).sqrt();
    (s + 0.5772 / s, std::f64::consts::PI / 6f64.sqrt() / s)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// O13: f_n = 2 Hz, ζ = 0.02 (q = 0.1578), T = 60 s: Poisson 0.930/0.408/0.077 and Vanmarcke
    /// 0.601/0.183/0.034 at r = 3, 3.5, 4 (10⁻³ absolute); Vanmarcke ≤ Poisson; Davenport 3.485, 0.387.
    #[test]
    fn regression_oracle() {
        let q: f64 = 0.1578;
        for (r, p, v) in [
            (3.0, 0.930, 0.601),
            (3.5, 0.408, 0.183),
            (4.0, 0.077, 0.034),
        ] {
            let pp = poisson_double(2.0, 60.0, r);
            let vv = vanmarcke_double(2.0, 60.0, r, q.powf(1.2));
            assert!((pp - p).abs() < 1e-3, "r={r}: Poisson {pp}");
            assert!((vv - v).abs() < 1e-3, "r={r}: Vanmarcke {vv}");
            assert!(vv <= pp);
        }
        // the single barrier is crossed less often than the double one, and clumping helps it too
        for r in [3.0, 3.5, 4.0] {
            let single = vanmarcke_single(2.0, 60.0, r, q.powf(1.2));
            assert!(
                single < vanmarcke_double(2.0, 60.0, r, q.powf(1.2))
                    && single < poisson_single(2.0, 60.0, r)
            );
        }
        let (m, s) = davenport_peak_factor(2.0 * 2.0 * 60.0);
        assert!(
            (m - 3.485).abs() < 1e-3 && (s - 0.387).abs() < 1e-3,
            "{m} {s}"
        );
    }
}
