//! Equilibrium current and linearised magnet stiffness/damping (model-curved.md §4, §5.3).

use super::params::{Electromagnet, Gains};

/// One magnet linearised at its equilibrium (δ₀, i₀) under load P > 0 (§4.2, §4.4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MagnetPoint {
    /// The load the magnet carries, P = F(i₀, δ₀) > 0 \[N\].
    pub load_n: f64,
    /// Equilibrium current i₀ = δ₀√(P/k_m) \[A\].
    pub current_a: f64,
    /// Linearised stiffness k_ep = (2k_m i₀/δ₀²)(k_p/R − i₀/δ₀) \[N/m\].
    pub stiffness_n_m: f64,
    /// Linearised damping k_ed = 2k_m i₀ k_d/(R δ₀²) \[N·s/m\].
    pub damping_n_s_m: f64,
}

impl MagnetPoint {
    /// Linearises one magnet carrying `load_n`; `None` when no equilibrium exists (P ≤ 0 or P not
    /// finite: an attracting magnet cannot push, §4.2).
    pub fn new(magnet: &Electromagnet, gains: Gains, load_n: f64) -> Option<Self> {
        if !(load_n.is_finite() && load_n > 0.0) {
            return None;
        }
        let k_m = magnet.force_constant_n_m2_a2();
        let d0 = magnet.nominal_gap_m;
        let r = magnet.resistance_ohm;
        let i0 = d0 * (load_n / k_m).sqrt();
        let factor = 2.0 * k_m * i0 / (d0 * d0);
        Some(MagnetPoint {
            load_n,
            current_a: i0,
            stiffness_n_m: factor * (gains.kp_v_m / r - i0 / d0),
            damping_n_s_m: factor * gains.kd_v_s_m / r,
        })
    }
}

/// Static threshold K(k_p) = k_m k_p²/R² \[N\]: k_ep = 0 when P = K (§6).
pub fn static_threshold_n(magnet: &Electromagnet, gains: Gains) -> f64 {
    let r = magnet.resistance_ohm;
    magnet.force_constant_n_m2_a2() * gains.kp_v_m * gains.kp_v_m / (r * r)
}

/// Hopf threshold K_H = k_m·max(0, k_p − k_d/τ)²/R² \[N\]: k_ep = k_ed/τ when P = K_H (§5.3).
pub fn hopf_threshold_n(magnet: &Electromagnet, gains: Gains) -> f64 {
    let r = magnet.resistance_ohm;
    let excess = (gains.kp_v_m - gains.kd_v_s_m / magnet.time_constant_s()).max(0.0);
    magnet.force_constant_n_m2_a2() * excess * excess / (r * r)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn gains(kp: f64) -> Gains {
        Gains {
            kp_v_m: kp,
            kd_v_s_m: 500.0,
        }
    }

    /// model-curved.md §10: i₀, k_ep, k_ed at V = 0 (mg = 206 010 N), against the closed forms
    /// recomputed here to 1e-10 and the printed digits to their rounding.
    #[test]
    fn linearisation_matches_section_10() {
        let magnet = Electromagnet::paper_table1();
        let k_m = 4.0e-7 * std::f64::consts::PI * 320.0 * 320.0 * 2.0 / 4.0;
        let mg = 2.1e4 * 9.81;
        let i0 = 0.01 * (mg / k_m).sqrt();
        for (kp, k_ep_printed) in [(20_000.0, 4.849529e6), (18_000.0, 2.443762e5)] {
            let p = MagnetPoint::new(&magnet, gains(kp), mg).unwrap();
            let k_ep = 2.0 * k_m * i0 / 1e-4 * (kp / 10.0 - i0 / 0.01);
            let k_ed = 2.0 * k_m * i0 * 500.0 / (10.0 * 1e-4);
            assert_relative_eq!(p.current_a, i0, max_relative = 1e-10);
            assert_relative_eq!(p.stiffness_n_m, k_ep, max_relative = 1e-10);
            assert_relative_eq!(p.damping_n_s_m, k_ed, max_relative = 1e-10);
            assert_relative_eq!(p.current_a, 17.893868, max_relative = 1e-7);
            assert_relative_eq!(p.stiffness_n_m, k_ep_printed, max_relative = 1e-6);
            assert_relative_eq!(p.damping_n_s_m, 1.151288e6, max_relative = 1e-6);
            assert_relative_eq!(p.stiffness_n_m / 2.1e4, k_ep / 2.1e4, max_relative = 1e-10);
        }
    }

    /// §10 threshold table.
    #[test]
    fn thresholds_match_section_10() {
        let magnet = Electromagnet::paper_table1();
        for (kp, k, k_h) in [
            (2_000.0, 2_573.59, 1_670.73),
            (5_000.0, 16_084.95, 13_682.09),
            (18_000.0, 208_461.01, 199_558.15),
            (20_000.0, 257_359.27, 247_456.41),
        ] {
            assert_relative_eq!(
                static_threshold_n(&magnet, gains(kp)),
                k,
                max_relative = 5e-6
            );
            assert_relative_eq!(
                hopf_threshold_n(&magnet, gains(kp)),
                k_h,
                max_relative = 5e-6
            );
            // k_ep vanishes at P = K and k_ep = k_ed/τ at P = K_H.
            let at_k = MagnetPoint::new(&magnet, gains(kp), static_threshold_n(&magnet, gains(kp)))
                .unwrap();
            assert!(at_k.stiffness_n_m.abs() < 1e-9 * at_k.damping_n_s_m);
            let at_kh =
                MagnetPoint::new(&magnet, gains(kp), hopf_threshold_n(&magnet, gains(kp))).unwrap();
            assert_relative_eq!(
                at_kh.stiffness_n_m,
                at_kh.damping_n_s_m / magnet.time_constant_s(),
                max_relative = 1e-10
            );
        }
        assert!(hopf_threshold_n(&magnet, gains(300.0)).abs() <= 0.0);
    }

    #[test]
    fn no_equilibrium_for_non_positive_load() {
        let magnet = Electromagnet::paper_table1();
        assert!(MagnetPoint::new(&magnet, gains(20_000.0), 0.0).is_none());
        assert!(MagnetPoint::new(&magnet, gains(20_000.0), -5.0).is_none());
        assert!(MagnetPoint::new(&magnet, gains(20_000.0), f64::NAN).is_none());
    }
}
