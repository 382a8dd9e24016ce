//! Ride comfort of the carriage from an acceleration PSD (analysis.md §12).
//!
//! - Sperling W_z, weighting-filter form: W_z = [2 ∫_{f1}^{f2} B(f)² W_a(f) df]^{0.15} with W_a in
//!   (cm/s²)²/Hz (×10⁴ applied only here), B_z(f) = 0.588 √[(1.911f² + (0.25f²)²) /
//!   ((1 − 0.277f²)² + (1.563f − 0.0368f³)²)], B_y = 1.25 B_z.
//! - ISO 2631-1 weighted RMS a_w = [∫_{0.5}^{80} |H(f)|² W_a(f) df]^{1/2} with W_k (vertical) or
//!   W_d (horizontal), H = H_h H_l H_t H_s.

use realfft::num_complex::Complex64;

use crate::numerics::quadrature::gauss_legendre_8;

/// Direction of a comfort evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// Vertical (Sperling B_z, ISO W_k).
    Vertical,
    /// Lateral (Sperling B_y, ISO W_d).
    Lateral,
}

/// Sperling weighting B(f) of the filter form.
pub fn sperling_weight(f_hz: f64, direction: Direction) -> f64 {
    let f2 = f_hz * f_hz;
    let bz = 0.588
        * ((1.911 * f2 + (0.25 * f2).powi(2))
            / ((1.0 - 0.277 * f2).powi(2) + (1.563 * f_hz - 0.0368 * f2 * f_hz).powi(2)))
        .sqrt();
    match direction {
        Direction::Vertical => bz,
        Direction::Lateral => 1.25 * bz,
    }
}

/// Sperling index of a single sinusoid of amplitude `a_m_s2` at `f_hz`:
/// W = 0.896 (a³ F(f)/f)^{1/10}, a in cm/s².
pub fn sperling_sinusoid(a_m_s2: f64, f_hz: f64, direction: Direction) -> f64 {
    let a_cm = a_m_s2 * 100.0;
    let (low, mid_top, k_low, k_mid) = match direction {
        Direction::Vertical => (5.9, 20.0, 0.325, 400.0),
        Direction::Lateral => (5.4, 26.0, 0.8, 650.0),
    };
    let ff = if f_hz < low {
        k_low * f_hz * f_hz
    } else if f_hz < mid_top {
        k_mid / (f_hz * f_hz)
    } else {
        1.0
    };
    0.896 * (a_cm.powi(3) * ff / f_hz).powf(0.1)
}

/// Sperling W_z of a one-sided acceleration PSD in (m/s²)²/Hz (trapezoid over bins in [f1, f2]).
pub fn sperling_index(
    frequency_hz: &[f64],
    psd_m2_s4_hz: &[f64],
    f1_hz: f64,
    f2_hz: f64,
    direction: Direction,
) -> f64 {
    let g: Vec<(f64, f64)> = frequency_hz
        .iter()
        .zip(psd_m2_s4_hz)
        .filter(|(f, _)| **f >= f1_hz && **f <= f2_hz)
        .map(|(&f, &p)| (f, sperling_weight(f, direction).powi(2) * p * 1e4))
        .collect();
    let integral: f64 = g
        .windows(2)
        .map(|w| 0.5 * (w[1].0 - w[0].0) * (w[0].1 + w[1].1))
        .sum();
    (2.0 * integral).powf(0.15)
}

/// ISO 2631-1 frequency weighting H(f) as a complex gain.
pub fn iso2631_weighting(f_hz: f64, direction: Direction) -> Complex64 {
    let s = Complex64::new(0.0, 2.0 * std::f64::consts::PI * f_hz);
    let w = |f: f64| 2.0 * std::f64::consts::PI * f;
    let q1 = std::f64::consts::FRAC_1_SQRT_2;
    let (f3, f4, q4) = match direction {
        Direction::Vertical => (12.5, 12.5, 0.63),
        Direction::Lateral => (2.0, 2.0, 0.63),
    };
    let (w1, w2, w3, w4) = (w(0.4), w(100.0), w(f3), w(f4));
    let hh = s * s / (s * s + s * w1 / q1 + w1 * w1);
    let hl = w2 * w2 / (s * s + s * w2 / q1 + w2 * w2);
    let ht = (1.0 + s / w3) / (1.0 + s / (q4 * w4) + s * s / (w4 * w4));
    let hs = match direction {
        Direction::Vertical => {
            let (w5, q5, w6, q6) = (w(2.37), 0.91, w(3.35), 0.91);
            (s * s + s * w5 / q5 + w5 * w5) / (s * s + s * w6 / q6 + w6 * w6)
        }
        Direction::Lateral => Complex64::new(1.0, 0.0),
    };
    hh * hl * ht * hs
}

/// ISO 2631-1 weighted RMS a_w from a one-sided acceleration PSD in (m/s²)²/Hz (trapezoid over
/// the bins in [0.5, 80] Hz), m/s².
pub fn iso2631_aw(frequency_hz: &[f64], psd_m2_s4_hz: &[f64], direction: Direction) -> f64 {
    let g: Vec<(f64, f64)> = frequency_hz
        .iter()
        .zip(psd_m2_s4_hz)
        .filter(|(f, _)| **f >= 0.5 && **f <= 80.0)
        .map(|(&f, &p)| (f, iso2631_weighting(f, direction).norm_sqr() * p))
        .collect();
    g.windows(2)
        .map(|w| 0.5 * (w[1].0 - w[0].0) * (w[0].1 + w[1].1))
        .sum::<f64>()
        .sqrt()
}

/// ∫ B(f)² over [a, b] (used to check the filter form against the sinusoid formula).
pub fn sperling_weight_energy(a_hz: f64, b_hz: f64, direction: Direction) -> f64 {
    gauss_legendre_8(|f| sperling_weight(f, direction).powi(2), a_hz, b_hz)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Check values: B_z = 0.4891, 0.6101, 0.8128, 0.4930 at 1, 2, 5, 10 Hz.
    #[test]
    fn sperling_filter_check_values() {
        for (f, b) in [(1.0, 0.4891), (2.0, 0.6101), (5.0, 0.8128), (10.0, 0.4930)] {
            assert!(
                (sperling_weight(f, Direction::Vertical) - b).abs() < 1e-4,
                "{f}: {}",
                sperling_weight(f, Direction::Vertical)
            );
        }
    }

    /// A sinusoid of amplitude a has mean square a²/2: a PSD line of area a²/2 in one bin.
    fn line_psd(a: f64, f0: f64, df: f64) -> (Vec<f64>, Vec<f64>) {
        let f: Vec<f64> = (0..4000).map(|k| k as f64 * df).collect();
        let k0 = (f0 / df).round() as usize;
        let mut p = vec![0.0; f.len()];
        p[k0] = a * a / 2.0 / df; // trapezoid over the neighbours gives area a²/2
        (f, p)
    }

    /// a = 10 cm/s² at 2 Hz: 1.712 (formula) vs 1.720 (filter form); agreement within 6 % over
    /// 0.5–20 Hz vertical and 0.5–26 Hz lateral (analysis.md §12.2, required test). The lowest
    /// line sits one bin above f1 = 0.5 Hz: a line exactly at an integration limit counts half.
    #[test]
    fn filter_form_reproduces_sinusoid_formula() {
        assert!((sperling_sinusoid(0.1, 2.0, Direction::Vertical) - 1.712).abs() < 1e-3);
        let (f, p) = line_psd(0.1, 2.0, 0.01);
        assert!((sperling_index(&f, &p, 0.5, 30.0, Direction::Vertical) - 1.720).abs() < 1e-3);
        for (dir, top) in [(Direction::Vertical, 20.0), (Direction::Lateral, 26.0)] {
            for k in 0..=38 {
                let f0 = 0.51 + k as f64 * (top - 0.51) / 38.0;
                let (f, p) = line_psd(0.1, f0, 0.01);
                let w_filter = sperling_index(&f, &p, 0.5, 30.0, dir);
                let w_sin = sperling_sinusoid(0.1, f0, dir);
                assert!(
                    (w_filter / w_sin - 1.0).abs() < 0.06,
                    "{dir:?} {f0} Hz: {w_filter} vs {w_sin}"
                );
            }
        }
    }

    /// |W_k| = 0.4825, 1.0388, 0.7687 at 1, 5, 16 Hz; |W_d| = 1.0110, 0.8902, 0.2531 at 1, 2, 8 Hz.
    #[test]
    fn iso_weighting_check_values() {
        for (f, v) in [(1.0, 0.4825), (5.0, 1.0388), (16.0, 0.7687)] {
            assert!(
                (iso2631_weighting(f, Direction::Vertical).norm() - v).abs() < 1e-3,
                "Wk {f}"
            );
        }
        for (f, v) in [(1.0, 1.0110), (2.0, 0.8902), (8.0, 0.2531)] {
            assert!(
                (iso2631_weighting(f, Direction::Lateral).norm() - v).abs() < 1e-3,
                "Wd {f}"
            );
        }
        // a weighted RMS of a 5 Hz line of RMS 1 m/s² is |W_k(5)|
        let (f, p) = line_psd(2f64.sqrt(), 5.0, 0.01);
        assert!(
            (iso2631_aw(&f, &p, Direction::Vertical)
                - iso2631_weighting(5.0, Direction::Vertical).norm())
            .abs()
                < 1e-9
        );
    }
}
