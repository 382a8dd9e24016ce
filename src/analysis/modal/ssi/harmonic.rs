//! Harmonics (rotating machinery, mains) among the identified modes (methods.md §1): a forced
//! sinusoid gives a pole of almost zero damping and a band-passed signal whose kurtosis is near
//! 1.5 (a sinusoid), where a structural mode under broadband excitation is Gaussian (kurtosis 3).

use realfft::RealFftPlanner;

use crate::numerics::next_5_smooth;

/// Kurtosis E[x⁴]/E[x²]² of `y` (at `fs` Hz, `duration_s` long) band-passed by FFT to
/// f ± max(4ζf, 4/T): the mode's half-power band widened fourfold, and at least four frequency
/// bins of the record, so that a line (all its power within ±1/T) is caught whole.
pub fn band_kurtosis(y: &[f64], fs: f64, f: f64, zeta: f64, duration_s: f64) -> f64 {
    let n = y.len();
    let m = next_5_smooth(n);
    let mut planner = RealFftPlanner::<f64>::new();
    let fwd = planner.plan_fft_forward(m);
    let inv = planner.plan_fft_inverse(m);
    let mut buf = vec![0.0; m];
    buf[..n].copy_from_slice(y);
    let mut spec = fwd.make_output_vec();
    fwd.process(&mut buf, &mut spec).expect("plan lengths");
    let half = (4.0 * zeta * f).max(4.0 / duration_s);
    let bin = fs / m as f64;
    for (k, z) in spec.iter_mut().enumerate() {
        let fk = k as f64 * bin;
        if (fk - f).abs() > half {
            *z = Default::default();
        }
    }
    let last = spec.len() - 1;
    spec[0].im = 0.0;
    if m.is_multiple_of(2) {
        spec[last].im = 0.0;
    }
    inv.process(&mut spec, &mut buf).expect("plan lengths");
    let x = &buf[n / 20..n - n / 20]; // away from the ends, where the padding leaks in
    let m2 = x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64;
    let m4 = x.iter().map(|v| v.powi(4)).sum::<f64>() / x.len() as f64;
    if m2 > 0.0 { m4 / (m2 * m2) } else { 3.0 }
}

/// Kurtosis below which, with ζ < 10 ζ_h, a mode is taken for a harmonic: midway between a
/// sinusoid (1.5) and a Gaussian process (3), more than two standard errors √(24/N_eff) below 3
/// for the N_eff = 2·B·T ≥ 2·8/T·T = 16 … independent values of the band-passed record once
/// T ≥ 100 periods (N_eff ≥ 64 at ζ = 1 %).
pub const KURTOSIS_SINUSOID: f64 = 2.0;

/// A harmonic: ζ < `zeta_h` (default 0.1 %, far below structural damping), or a kurtosis below
/// [`KURTOSIS_SINUSOID`] with ζ < 10 ζ_h.
pub fn is_harmonic(zeta: f64, kurtosis: f64, zeta_h: f64) -> bool {
    zeta < zeta_h || (kurtosis < KURTOSIS_SINUSOID && zeta < 10.0 * zeta_h)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::RngExt;
    use rand_distr::StandardNormal;

    #[test]
    fn a_sinusoid_has_kurtosis_one_and_a_half_and_noise_three() {
        let fs = 50.0;
        let n = 60_000;
        let t = n as f64 / fs;
        let sine: Vec<f64> = (0..n)
            .map(|k| (2.0 * std::f64::consts::PI * 3.1 * k as f64 / fs).sin())
            .collect();
        let k = band_kurtosis(&sine, fs, 3.1, 0.0, t);
        assert!((k - 1.5).abs() < 0.05, "{k}");
        let mut rng = crate::rng::analysis_rng(5, 0).unwrap();
        let noise: Vec<f64> = (0..n).map(|_| rng.sample(StandardNormal)).collect();
        let k = band_kurtosis(&noise, fs, 3.1, 0.02, t);
        assert!((k - 3.0).abs() < 0.5, "{k}");
        assert!(is_harmonic(0.0005, 3.0, 0.001));
        assert!(is_harmonic(0.005, 1.6, 0.001));
        assert!(!is_harmonic(0.02, 1.6, 0.001));
        assert!(!is_harmonic(0.005, 2.9, 0.001));
    }
}
