//! Method C (analysis.md §13.5): free-decay fit of
//! y(τ) = c + Σ_{m=1}^{M} e^{−ζ_m ω_m τ} (a_m cos ω_{d,m}τ + b_m sin ω_{d,m}τ),
//! ω_m = 2π f_{n,m}, ω_{d,m} = ω_m √(1 − ζ_m²) (so A_m cos(ω_d τ + φ_m) with a = A cos φ,
//! b = −A sin φ), fitted unfiltered by Levenberg–Marquardt from FFT, log-decrement and linear
//! least-squares guesses; standard errors from s²(JᵀJ)⁻¹ inflated by √(N/N_eff).

use nalgebra::{DMatrix, DVector};
use realfft::RealFftPlanner;
use statrs::distribution::{ContinuousCDF, StudentsT};
use std::f64::consts::PI;

use super::peak::local_maxima;
use crate::analysis::Window;
use crate::error::{Error, Result};
use crate::numerics::lm::{Model, levenberg_marquardt};

/// Settings of a free-decay fit.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct DecaySettings {
    /// Modes M fitted together (1–3, default 2); modes whose amplitude is not significant are
    /// dropped and the fit repeated.
    pub n_modes: usize,
    /// Level of the t intervals (default 0.95).
    pub confidence_level: f64,
}

/// One fitted mode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DecayMode {
    /// Undamped natural frequency f_n, Hz.
    pub f_n_hz: f64,
    /// Damped frequency f_d = f_n √(1 − ζ²), Hz.
    pub f_d_hz: f64,
    /// Damping ratio ζ.
    pub zeta: f64,
    /// Amplitude A at τ = 0.
    pub amplitude: f64,
    /// Phase φ, rad.
    pub phase_rad: f64,
    /// Inflated standard error of f_n, Hz.
    pub se_f_n_hz: f64,
    /// Inflated standard error of f_d, Hz (delta method).
    pub se_f_d_hz: f64,
    /// Inflated standard error of ζ.
    pub se_zeta: f64,
}

/// A free-decay fit; `modes` in ascending frequency, the first being f1.
#[derive(Debug, Clone, PartialEq)]
pub struct DecayFit {
    /// Fitted modes.
    pub modes: Vec<DecayMode>,
    /// Constant offset c.
    pub offset: f64,
    /// Fit window length T_fit, s.
    pub t_fit_s: f64,
    /// Samples N in the window.
    pub n_samples: usize,
    /// Cycles of mode 1 in the window, f_d,1 T_fit.
    pub n_cycles: f64,
    /// Lag-1 autocorrelation ρ1 of the residuals.
    pub residual_rho1: f64,
    /// √(N/N_eff) = √((1 + ρ1)/(1 − ρ1)), ρ1 clipped to ≥ 0 (never deflates).
    pub inflation: f64,
    /// Residual degrees of freedom N − P.
    pub dof: usize,
    /// t interval of f_n,1, Hz.
    pub ci_f_n_hz: (f64, f64),
    /// t interval of ζ1.
    pub ci_zeta: (f64, f64),
    /// Level of the intervals.
    pub confidence_level: f64,
}

/// Cycles in the default window: T_fit = min(remaining record, 30/f_guess) (§13.5 step 1).
const DEFAULT_CYCLES: f64 = 30.0;

/// Zero-padding factor of the guess FFT.
const PAD: usize = 8;

/// Candidate frequencies for the initial guess: local maxima of a zero-padded Hann FFT of the
/// window (mean removed), strongest first, at least 2/T apart (the Hann main-lobe half-width)
/// and at least 1/10 of the strongest amplitude; at most `m`.
fn fft_candidates(y: &[f64], fs: f64, m: usize) -> Vec<f64> {
    let n = y.len();
    let nfft = (PAD * n).next_power_of_two();
    let r2c = RealFftPlanner::<f64>::new().plan_fft_forward(nfft);
    let mean = y.iter().sum::<f64>() / n as f64;
    let mut buf = r2c.make_input_vec();
    for ((b, v), w) in buf
        .iter_mut()
        .zip(y)
        .zip(Window::HannPeriodic.coefficients(n))
    {
        *b = (v - mean) * w;
    }
    let mut spec = r2c.make_output_vec();
    r2c.process(&mut buf, &mut spec).expect("plan sizes");
    let mag: Vec<f64> = spec.iter().map(|c| c.norm()).collect();
    let mut peaks = local_maxima(&mag);
    peaks.sort_unstable_by(|&a, &b| mag[b].total_cmp(&mag[a]));
    let bin_hz = fs / nfft as f64;
    let min_sep_hz = 2.0 * fs / n as f64;
    let mut chosen: Vec<usize> = Vec::new();
    for p in peaks {
        if chosen.len() == m || mag[p] < 0.1 * mag[chosen.first().copied().unwrap_or(p)] {
            break;
        }
        if chosen
            .iter()
            .all(|&c| (c.abs_diff(p) as f64) * bin_hz >= min_sep_hz)
        {
            chosen.push(p);
        }
    }
    chosen.iter().map(|&p| p as f64 * bin_hz).collect()
}

/// ζ guess from the logarithmic decrement: the maxima of |y − ȳ| over successive cycles of the
/// strongest frequency `f_hz` decay as e^{−ζ 2π f t}; the least-squares slope of their logarithm
/// gives ζ (clipped to [1e-4, 0.3]; 0.01 when the record does not decay).
fn log_decrement_zeta(y: &[f64], fs: f64, f_hz: f64) -> f64 {
    let mean = y.iter().sum::<f64>() / y.len() as f64;
    let per_cycle = ((fs / f_hz).round() as usize).max(2);
    let pts: Vec<(f64, f64)> = y
        .chunks(per_cycle)
        .enumerate()
        .filter(|(_, c)| c.len() == per_cycle)
        .map(|(i, c)| {
            let peak = c.iter().map(|v| (v - mean).abs()).fold(0.0, f64::max);
            (
                (i as f64 + 0.5) * per_cycle as f64 / fs,
                peak.max(1e-300).ln(),
            )
        })
        .collect();
    if pts.len() < 2 {
        return 0.01;
    }
    let n = pts.len() as f64;
    let (tm, lm) = (
        pts.iter().map(|p| p.0).sum::<f64>() / n,
        pts.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let slope = pts.iter().map(|(t, l)| (t - tm) * (l - lm)).sum::<f64>()
        / pts.iter().map(|(t, _)| (t - tm) * (t - tm)).sum::<f64>();
    if slope < 0.0 {
        (-slope / (2.0 * PI * f_hz)).clamp(1e-4, 0.3)
    } else {
        0.01
    }
}

/// The decay model on samples τ_i = i/fs; parameters [c, f_1, ζ_1, a_1, b_1, f_2, …].
struct Decay<'a> {
    y: &'a [f64],
    fs: f64,
}

impl Decay<'_> {
    fn modes(p: &[f64]) -> impl Iterator<Item = &[f64]> {
        p[1..].chunks_exact(4)
    }
}

impl Model for Decay<'_> {
    fn n_obs(&self) -> usize {
        self.y.len()
    }

    fn residuals(&self, p: &[f64], r: &mut [f64]) {
        for (i, (r, y)) in r.iter_mut().zip(self.y).enumerate() {
            let tau = i as f64 / self.fs;
            let mut m = p[0];
            for q in Self::modes(p) {
                let (w, z) = (2.0 * PI * q[0], q[1]);
                let wd = w * (1.0 - z * z).sqrt();
                m += (-z * w * tau).exp() * (q[2] * (wd * tau).cos() + q[3] * (wd * tau).sin());
            }
            *r = y - m;
        }
    }

    /// ∂m/∂a = E cos, ∂m/∂b = E sin, with E = e^{−ζωτ}, D = E(−a sin + b cos):
    /// ∂m/∂ω = −ζτ m_m + τ√(1−ζ²) D, ∂m/∂ζ = −ωτ m_m − τ ωζ/√(1−ζ²) D, ∂/∂f = 2π ∂/∂ω.
    fn jacobian(&self, p: &[f64], j: &mut DMatrix<f64>) {
        for i in 0..self.y.len() {
            let tau = i as f64 / self.fs;
            j[(i, 0)] = 1.0;
            for (m, q) in Self::modes(p).enumerate() {
                let (w, z, a, b) = (2.0 * PI * q[0], q[1], q[2], q[3]);
                let sq = (1.0 - z * z).sqrt();
                let wd = w * sq;
                let e = (-z * w * tau).exp();
                let (c, s) = ((wd * tau).cos(), (wd * tau).sin());
                let ym = e * (a * c + b * s);
                let d = e * (-a * s + b * c);
                j[(i, 1 + 4 * m)] = 2.0 * PI * (-z * tau * ym + tau * sq * d);
                j[(i, 2 + 4 * m)] = -w * tau * ym - tau * w * z / sq * d;
                j[(i, 3 + 4 * m)] = e * c;
                j[(i, 4 + 4 * m)] = e * s;
            }
        }
    }

    fn admissible(&self, p: &[f64]) -> bool {
        Self::modes(p).all(|q| q[0] > 0.0 && q[1] > 0.0 && q[1] < 1.0)
    }
}

/// c, a_m, b_m by linear least squares with the frequencies and dampings fixed (§13.5 step 3).
fn linear_amplitudes(y: &[f64], fs: f64, freqs: &[f64], zeta: f64) -> Vec<f64> {
    let cols = 1 + 2 * freqs.len();
    let x = DMatrix::from_fn(y.len(), cols, |i, k| {
        let tau = i as f64 / fs;
        if k == 0 {
            return 1.0;
        }
        let w = 2.0 * PI * freqs[(k - 1) / 2];
        let wd = w * (1.0 - zeta * zeta).sqrt();
        let e = (-zeta * w * tau).exp();
        if k % 2 == 1 {
            e * (wd * tau).cos()
        } else {
            e * (wd * tau).sin()
        }
    });
    let coef = x
        .svd(true, true)
        .solve(&DVector::from_column_slice(y), 1e-12)
        .expect("SVD with U and V");
    let mut p = vec![coef[0]];
    for (m, f) in freqs.iter().enumerate() {
        p.extend([*f, zeta, coef[1 + 2 * m], coef[2 + 2 * m]]);
    }
    p
}

/// Fits `y` (a free decay sampled at `fs` Hz from its first sample; the caller chooses the start
/// t_exit + t_settle) over T_fit = min(record, 30/f_guess), f_guess the lowest FFT candidate.
pub fn fit_free_decay(y: &[f64], fs: f64, settings: &DecaySettings) -> Result<DecayFit> {
    if !(1..=3).contains(&settings.n_modes) {
        return Err(Error::invalid(
            "--modes",
            settings.n_modes,
            "a free-decay fit takes 1 to 3 modes",
        ));
    }
    let too_short = || {
        Error::invalid(
            "decay window",
            format!("{} samples", y.len()),
            "a free-decay fit needs at least a few cycles of the first mode after the start",
        )
    };
    if y.len() < 16 {
        return Err(too_short());
    }
    if !(settings.confidence_level > 0.0 && settings.confidence_level < 1.0) {
        return Err(Error::invalid(
            "confidence level",
            settings.confidence_level,
            "must lie strictly between 0 and 1",
        ));
    }
    let all = fft_candidates(y, fs, settings.n_modes);
    let f_guess = all.iter().copied().fold(f64::INFINITY, f64::min);
    if !f_guess.is_finite() || f_guess <= 0.0 {
        return Err(too_short());
    }
    let n = ((DEFAULT_CYCLES / f_guess * fs).round() as usize).min(y.len());
    let y = &y[..n];
    let mut freqs = fft_candidates(y, fs, settings.n_modes);
    if freqs.is_empty() || n < 4 * (1 + 4 * freqs.len()) {
        return Err(too_short());
    }
    let zeta0 = log_decrement_zeta(y, fs, freqs[0]);
    let model = Decay { y, fs };
    loop {
        let p0 = linear_amplitudes(y, fs, &freqs, zeta0);
        let fit = levenberg_marquardt(&model, &p0, 500);
        let np = p0.len();
        let dof = n - np;
        let weakest = fit.as_ref().map(|fit| {
            let s2 = fit.rss / dof as f64;
            // amplitude significance: A / se(A), se by the delta method on (a, b)
            (0..freqs.len())
                .map(|m| {
                    let (ia, ib) = (3 + 4 * m, 4 + 4 * m);
                    let (a, b) = (fit.params[ia], fit.params[ib]);
                    let c = &fit.jtj_inverse;
                    let amp = a.hypot(b);
                    let var = s2
                        * (a * a * c[(ia, ia)] + b * b * c[(ib, ib)] + 2.0 * a * b * c[(ia, ib)])
                        / (amp * amp);
                    (m, amp / var.sqrt())
                })
                .min_by(|x, y| x.1.total_cmp(&y.1))
                .expect("at least one mode")
        });
        match (fit, weakest) {
            (Some(fit), Some((_, t))) if t >= 3.0 || freqs.len() == 1 => {
                return Ok(summarise(&fit, &freqs, n, fs, dof, settings));
            }
            (_, w) if freqs.len() > 1 => {
                // drop the least significant mode (or the weakest FFT candidate if LM failed)
                let drop = w.map_or(freqs.len() - 1, |(m, _)| m);
                freqs.remove(drop);
            }
            _ => {
                return Err(Error::Numerical(
                    "free-decay fit did not converge (singular JᵀJ); check the window".into(),
                ));
            }
        }
    }
}

fn summarise(
    fit: &crate::numerics::lm::Fit,
    freqs: &[f64],
    n: usize,
    fs: f64,
    dof: usize,
    settings: &DecaySettings,
) -> DecayFit {
    let r = &fit.residuals;
    let rho1 =
        r.windows(2).map(|w| w[0] * w[1]).sum::<f64>() / r.iter().map(|v| v * v).sum::<f64>();
    let rho = rho1.clamp(0.0, 0.99);
    let inflation = ((1.0 + rho) / (1.0 - rho)).sqrt();
    let s2 = fit.rss / dof as f64;
    let se = |i: usize| (s2 * fit.jtj_inverse[(i, i)]).sqrt() * inflation;
    let mut modes: Vec<DecayMode> = (0..freqs.len())
        .map(|m| {
            let (i_f, i_z) = (1 + 4 * m, 2 + 4 * m);
            let (f, z, a, b) = (
                fit.params[i_f],
                fit.params[i_z],
                fit.params[3 + 4 * m],
                fit.params[4 + 4 * m],
            );
            let sq = (1.0 - z * z).sqrt();
            // f_d = f √(1−ζ²): gradient (√(1−ζ²), −fζ/√(1−ζ²))
            let g = (sq, -f * z / sq);
            let c = &fit.jtj_inverse;
            let var_fd = s2
                * (g.0 * g.0 * c[(i_f, i_f)]
                    + g.1 * g.1 * c[(i_z, i_z)]
                    + 2.0 * g.0 * g.1 * c[(i_f, i_z)]);
            DecayMode {
                f_n_hz: f,
                f_d_hz: f * sq,
                zeta: z,
                amplitude: a.hypot(b),
                phase_rad: (-b).atan2(a),
                se_f_n_hz: se(i_f),
                se_f_d_hz: var_fd.sqrt() * inflation,
                se_zeta: se(i_z),
            }
        })
        .collect();
    modes.sort_by(|a, b| a.f_n_hz.total_cmp(&b.f_n_hz));
    let t = StudentsT::new(0.0, 1.0, dof as f64)
        .expect("dof > 0")
        .inverse_cdf(0.5 + 0.5 * settings.confidence_level);
    let m1 = modes[0];
    let t_fit_s = n as f64 / fs;
    DecayFit {
        offset: fit.params[0],
        t_fit_s,
        n_samples: n,
        n_cycles: m1.f_d_hz * t_fit_s,
        residual_rho1: rho1,
        inflation,
        dof,
        ci_f_n_hz: (m1.f_n_hz - t * m1.se_f_n_hz, m1.f_n_hz + t * m1.se_f_n_hz),
        ci_zeta: (m1.zeta - t * m1.se_zeta, m1.zeta + t * m1.se_zeta),
        confidence_level: settings.confidence_level,
        modes,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::RngExt;
    use rand_distr::StandardNormal;

    /// A damped cosine of f_n, ζ plus white noise at `snr_db` (signal power over the window / noise
    /// variance).
    fn decay(modes: &[(f64, f64, f64, f64)], fs: f64, t: f64, snr_db: f64, seed: u64) -> Vec<f64> {
        let n = (t * fs) as usize;
        let clean: Vec<f64> = (0..n)
            .map(|i| {
                let tau = i as f64 / fs;
                modes
                    .iter()
                    .map(|&(f, z, a, phi)| {
                        let w = 2.0 * PI * f;
                        a * (-z * w * tau).exp() * (w * (1.0 - z * z).sqrt() * tau + phi).cos()
                    })
                    .sum()
            })
            .collect();
        let power = clean.iter().map(|v| v * v).sum::<f64>() / n as f64;
        let sigma = (power / 10f64.powf(snr_db / 10.0)).sqrt();
        let mut rng = crate::rng::realization_rng(seed, 0).unwrap();
        clean
            .iter()
            .map(|v| v + sigma * rng.sample::<f64, _>(StandardNormal))
            .collect()
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        let y = vec![0.0; 200];
        let model = Decay { y: &y, fs: 50.0 };
        let p = [0.1, 2.0, 0.03, 1.0, -0.4, 5.3, 0.05, 0.3, 0.2];
        let mut j = DMatrix::zeros(200, 9);
        model.jacobian(&p, &mut j);
        let (mut r0, mut r1) = (vec![0.0; 200], vec![0.0; 200]);
        for k in 0..9 {
            let h = 1e-6 * p[k].abs().max(1e-3);
            let (mut lo, mut hi) = (p, p);
            lo[k] -= h;
            hi[k] += h;
            model.residuals(&lo, &mut r0);
            model.residuals(&hi, &mut r1);
            for i in 0..200 {
                // r = y − m, so ∂m/∂p = −∂r/∂p
                let fd = -(r1[i] - r0[i]) / (2.0 * h);
                assert!(
                    (fd - j[(i, k)]).abs() <= 1e-6 * (1.0 + fd.abs()),
                    "p{k} row {i}"
                );
            }
        }
    }

    /// §13.5 oracle: a damped sinusoid plus white noise at 20 dB SNR; f and ζ recovered within 3
    /// inflated standard errors, on each of 10 records.
    #[test]
    fn recovers_f_and_zeta_of_a_noisy_decay() {
        let (f, z) = (2.0, 0.02);
        let settings = DecaySettings {
            n_modes: 2,
            confidence_level: 0.95,
        };
        for seed in 0..10 {
            let y = decay(&[(f, z, 1.0, 0.7)], 100.0, 30.0, 20.0, seed);
            let fit = fit_free_decay(&y, 100.0, &settings).unwrap();
            let m = fit.modes[0];
            eprintln!(
                "seed {seed}: f_n error {:+.2e} Hz (se {:.2e}), ζ error {:+.2e} (se {:.2e}), \
                 ρ1 {:.3}, modes {}",
                m.f_n_hz - f,
                m.se_f_n_hz,
                m.zeta - z,
                m.se_zeta,
                fit.residual_rho1,
                fit.modes.len()
            );
            assert!(
                (m.f_n_hz - f).abs() <= 3.0 * m.se_f_n_hz,
                "seed {seed}: f {} ± {}",
                m.f_n_hz,
                m.se_f_n_hz
            );
            assert!(
                (m.zeta - z).abs() <= 3.0 * m.se_zeta,
                "seed {seed}: ζ {} ± {}",
                m.zeta,
                m.se_zeta
            );
            // T_fit = 30/f_guess = 15 s, about 30 cycles
            assert!((fit.n_cycles - 30.0).abs() < 1.0, "{}", fit.n_cycles);
            assert!(fit.ci_f_n_hz.0 < m.f_n_hz && m.f_n_hz < fit.ci_f_n_hz.1);
        }
    }

    /// Two modes fitted together, unfiltered: the first is the lower one even when weaker.
    #[test]
    fn two_mode_decay_reports_the_lower_mode_first() {
        let settings = DecaySettings {
            n_modes: 2,
            confidence_level: 0.95,
        };
        let y = decay(
            &[(1.5, 0.02, 0.5, 0.0), (4.2, 0.01, 1.0, 1.0)],
            100.0,
            30.0,
            20.0,
            1,
        );
        let fit = fit_free_decay(&y, 100.0, &settings).unwrap();
        assert_eq!(fit.modes.len(), 2);
        let (m1, m2) = (fit.modes[0], fit.modes[1]);
        eprintln!("{m1:?}\n{m2:?}");
        assert!((m1.f_n_hz - 1.5).abs() <= 3.0 * m1.se_f_n_hz, "{m1:?}");
        assert!((m1.zeta - 0.02).abs() <= 3.0 * m1.se_zeta, "{m1:?}");
        assert!((m2.f_n_hz - 4.2).abs() <= 3.0 * m2.se_f_n_hz, "{m2:?}");
    }
}
