//! Harmonics (rotating machinery, mains) among the identified modes and spectral peaks
//! (methods.md §1): a forced sinusoid gives a pole of almost zero damping and a band-passed signal
//! whose kurtosis is near 1.5 (a sinusoid), where a structural mode under broadband excitation is
//! Gaussian (kurtosis 3). The kurtosis counts only when it is significantly below 3 for the
//! independent values the band holds: a short record's narrow band (N_eff = 16 for ±4/T) cannot
//! tell a mode from a line by its kurtosis.

use realfft::RealFftPlanner;

use crate::numerics::next_5_smooth;

/// Kurtosis of a band-passed record and the number of independent values it rests on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BandKurtosis {
    /// E[x⁴]/E[x²]² of the band-passed record (3 for a Gaussian process, 1.5 for a sinusoid).
    pub kurtosis: f64,
    /// Independent values of the band-passed record, N_eff = 2·(2·half-width)·T.
    pub n_eff: f64,
}

thread_local! {
    static PLANNER: std::cell::RefCell<RealFftPlanner<f64>> =
        std::cell::RefCell::new(RealFftPlanner::new());
}

/// Kurtosis of `y` (at `fs` Hz) band-passed by FFT to f ± `half_width_hz`, away from the ends
/// where the padding leaks in.
pub fn band_kurtosis(y: &[f64], fs: f64, f: f64, half_width_hz: f64) -> BandKurtosis {
    let n = y.len();
    let m = next_5_smooth(n);
    // one planner per thread: a record's candidates and modes share its length, and planning
    // (the twiddles) costs more than the transform
    let (fwd, inv) = PLANNER.with_borrow_mut(|p| (p.plan_fft_forward(m), p.plan_fft_inverse(m)));
    let mut buf = vec![0.0; m];
    buf[..n].copy_from_slice(y);
    let mut spec = fwd.make_output_vec();
    fwd.process(&mut buf, &mut spec).expect("plan lengths");
    let bin = fs / m as f64;
    for (k, z) in spec.iter_mut().enumerate() {
        let fk = k as f64 * bin;
        if (fk - f).abs() > half_width_hz {
            *z = Default::default();
        }
    }
    let last = spec.len() - 1;
    spec[0].im = 0.0;
    if m.is_multiple_of(2) {
        spec[last].im = 0.0;
    }
    inv.process(&mut spec, &mut buf).expect("plan lengths");
    let x = &buf[n / 20..n - n / 20];
    let m2 = x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64;
    let m4 = x.iter().map(|v| v.powi(4)).sum::<f64>() / x.len() as f64;
    BandKurtosis {
        kurtosis: if m2 > 0.0 { m4 / (m2 * m2) } else { 3.0 },
        n_eff: 4.0 * half_width_hz * x.len() as f64 / fs,
    }
}

/// The band-passed kurtosis of an SSI mode (f, ζ) in `y` of `duration_s`: the band is
/// f ± max(4ζf, 4/T), the mode's half-power band widened fourfold, and at least four frequency
/// bins of the record, so that a line (all its power within ±1/T) is caught whole.
pub fn mode_kurtosis(y: &[f64], fs: f64, f: f64, zeta: f64, duration_s: f64) -> BandKurtosis {
    band_kurtosis(y, fs, f, (4.0 * zeta * f).max(4.0 / duration_s))
}

/// Kurtosis below which a band-passed record is taken for a sinusoid: midway between a
/// sinusoid (1.5) and a Gaussian process (3).
pub const KURTOSIS_SINUSOID: f64 = 2.0;

/// Standard errors of a Gaussian record's kurtosis (√(24/N_eff)) by which a harmonic's must lie
/// below 3: a mode of a short record, whose band holds few independent values, is not taken for
/// a line by chance (P ≈ 0.1 %).
pub const KURTOSIS_SIGNIFICANCE: f64 = 3.0;

/// The kurtosis is that of a sinusoid: below [`KURTOSIS_SINUSOID`] and below 3 by
/// [`KURTOSIS_SIGNIFICANCE`] standard errors √(24/N_eff).
pub fn sinusoidal(k: &BandKurtosis) -> bool {
    let significant = 3.0 - KURTOSIS_SIGNIFICANCE * (24.0 / k.n_eff.max(1.0)).sqrt();
    k.kurtosis < KURTOSIS_SINUSOID.min(significant)
}

/// A harmonic: ζ < `zeta_h` (default 0.1 %, far below structural damping), or, with
/// ζ < 10 ζ_h, a band-passed kurtosis that is [`sinusoidal`].
pub fn is_harmonic(zeta: f64, kurtosis: &BandKurtosis, zeta_h: f64) -> bool {
    zeta < zeta_h || (sinusoidal(kurtosis) && zeta < 10.0 * zeta_h)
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
        let k = mode_kurtosis(&sine, fs, 3.1, 0.0, t);
        assert!((k.kurtosis - 1.5).abs() < 0.05, "{k:?}");
        let mut rng = crate::rng::analysis_rng(5, 0).unwrap();
        let noise: Vec<f64> = (0..n).map(|_| rng.sample(StandardNormal)).collect();
        let k = mode_kurtosis(&noise, fs, 3.1, 0.02, t);
        assert!((k.kurtosis - 3.0).abs() < 0.5, "{k:?}");
        let of = |kurtosis, n_eff| BandKurtosis { kurtosis, n_eff };
        assert!(is_harmonic(0.0005, &of(3.0, 1000.0), 0.001));
        assert!(is_harmonic(0.005, &of(1.6, 1000.0), 0.001));
        assert!(!is_harmonic(0.02, &of(1.6, 1000.0), 0.001));
        assert!(!is_harmonic(0.005, &of(2.9, 1000.0), 0.001));
        // 16 independent values (a ±4/T band): a kurtosis of 1.6 is within chance of 3
        assert!(!is_harmonic(0.005, &of(1.6, 16.0), 0.001));
    }

    /// A narrow-band Gaussian mode of a short record (147 cycles, ±4/T band, N_eff = 16) has a
    /// kurtosis below 2 in a fair share of records; the significance rule never takes it for a
    /// line, and still takes a sinusoid in noise of a long record for one.
    #[test]
    fn short_records_of_a_mode_are_not_lines() {
        let fs = 20.0;
        let (f, zeta) = (0.627, 0.0103);
        let n = (234.0 * fs) as usize;
        let spec = crate::analysis::modal::synthetic::RecordSpec {
            fs_hz: fs,
            n_samples: n,
            n_channels: 1,
            modes: vec![crate::analysis::modal::synthetic::SyntheticMode {
                f_hz: f,
                damping_ratio: zeta,
                shape: vec![1.0],
                innovation_sd: 1.0,
            }],
            quantity: crate::analysis::modal::synthetic::Quantity::Displacement,
            noise_fraction: 0.05,
            drift_fraction: 0.0,
            harmonics: Vec::new(),
        };
        let mut below_two = 0;
        for seed in 0..40 {
            let mut rng = crate::rng::realization_rng(seed, 0).unwrap();
            let rec = spec.generate(&mut rng);
            let k = mode_kurtosis(&rec.channels[0], fs, f, 0.005, n as f64 / fs);
            below_two += usize::from(k.kurtosis < KURTOSIS_SINUSOID);
            assert!(!is_harmonic(0.005, &k, 0.001), "seed {seed}: {k:?}");
        }
        assert!(
            below_two > 0,
            "the trap this test guards against did not occur"
        );
        let t = 1800.0;
        let mut rng = crate::rng::analysis_rng(6, 0).unwrap();
        let line: Vec<f64> = (0..(t * fs) as usize)
            .map(|k| {
                (2.0 * std::f64::consts::PI * 3.1 * k as f64 / fs).sin()
                    + 0.3 * rng.sample::<f64, _>(StandardNormal)
            })
            .collect();
        assert!(is_harmonic(
            0.005,
            &mode_kurtosis(&line, fs, 3.1, 0.005, t),
            0.001
        ));
    }
}
