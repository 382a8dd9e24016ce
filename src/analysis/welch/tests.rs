//! Exact comparisons below are intended (exact zeros, bit-identical reruns).
#![allow(clippy::float_cmp)]

use super::*;
use approx::assert_relative_eq;
use rand::RngExt;
use rand_distr::StandardNormal;
use std::f64::consts::PI;

fn noise(n: usize, seed: u64) -> Vec<f64> {
    let mut rng = crate::rng::realization_rng(seed, 0).unwrap();
    (0..n)
        .map(|_| rng.sample::<f64, _>(StandardNormal))
        .collect()
}

/// Straightforward re-implementation with an O(N²) DFT (analysis.md O18).
fn naive_welch(x: &[f64], fs: f64, cfg: &WelchConfig) -> Vec<f64> {
    let w = cfg.window.coefficients(cfg.nperseg);
    let sw2: f64 = w.iter().map(|v| v * v).sum();
    let k_seg = cfg.n_segments(x.len());
    let nb = cfg.nfft / 2 + 1;
    let mut out = vec![0.0; nb];
    for j in 0..k_seg {
        let s = &x[j * cfg.step()..j * cfg.step() + cfg.nperseg];
        let m = cfg.nperseg as f64;
        let mean = s.iter().sum::<f64>() / m;
        let nbar = (m - 1.0) / 2.0;
        let slope = s
            .iter()
            .enumerate()
            .map(|(n, v)| (n as f64 - nbar) * (v - mean))
            .sum::<f64>()
            / (0..cfg.nperseg)
                .map(|n| (n as f64 - nbar).powi(2))
                .sum::<f64>();
        let d: Vec<f64> = s
            .iter()
            .enumerate()
            .map(|(n, &v)| match cfg.detrend {
                Detrend::None => v,
                Detrend::Constant => v - mean,
                Detrend::Linear => v - mean - slope * (n as f64 - nbar),
            })
            .collect();
        for (k, o) in out.iter_mut().enumerate() {
            let (mut re, mut im) = (0.0, 0.0);
            for n in 0..cfg.nperseg {
                let ph = -2.0 * PI * (k * n) as f64 / cfg.nfft as f64;
                re += w[n] * d[n] * ph.cos();
                im += w[n] * d[n] * ph.sin();
            }
            let dbl = if cfg.is_edge_bin(k) { 1.0 } else { 2.0 };
            *o += dbl * (re * re + im * im) / (fs * sw2) / k_seg as f64;
        }
    }
    out
}

#[test]
fn matches_naive_dft_for_small_sizes() {
    for &(n, m, ov, nfft, win, det) in &[
        (64, 16, 0.5, None, Window::HannPeriodic, Detrend::Constant),
        (
            63,
            15,
            0.0,
            Some(17),
            Window::HammingPeriodic,
            Detrend::Linear,
        ),
        (50, 20, 0.75, Some(32), Window::Boxcar, Detrend::None),
        (61, 61, 0.0, None, Window::Boxcar, Detrend::Constant),
    ] {
        let x = noise(n, 5);
        let cfg = WelchConfig::new(n, m, ov, nfft, win, det, Average::Mean).unwrap();
        let est = WelchPlan::new(cfg).estimate(&x, 10.0).unwrap();
        let reference = naive_welch(&x, 10.0, &cfg);
        let scale = reference.iter().cloned().fold(0.0, f64::max);
        for (a, b) in est.psd.iter().zip(&reference) {
            assert!((a - b).abs() <= 1e-12 * scale, "{a} vs {b}");
        }
        assert_relative_eq!(
            est.frequency[1],
            10.0 / cfg.nfft as f64,
            max_relative = 1e-15
        );
    }
}

/// O7: boxcar periodogram, constant detrend, one-sided: Σ P_k Δf = var(x) (ddof 0), any N.
#[test]
fn periodogram_parseval() {
    for n in [1000, 1001] {
        let x = noise(n, 9);
        let cfg = WelchConfig::new(
            n,
            n,
            0.0,
            None,
            Window::Boxcar,
            Detrend::Constant,
            Average::Mean,
        )
        .unwrap();
        let fs = 50.0;
        let est = WelchPlan::new(cfg).estimate(&x, fs).unwrap();
        let mean = x.iter().sum::<f64>() / n as f64;
        let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n as f64;
        assert_relative_eq!(
            est.psd.iter().sum::<f64>() * fs / n as f64,
            var,
            max_relative = 1e-12
        );
    }
}

/// O8: N(0,1) samples at fs have W = 2/fs in interior bins; tolerance from the estimator variance.
#[test]
fn white_noise_level() {
    let fs = 100.0;
    let x = noise(1 << 18, 21);
    let cfg = WelchConfig::new(
        x.len(),
        1024,
        0.5,
        None,
        Window::HannPeriodic,
        Detrend::Constant,
        Average::Mean,
    )
    .unwrap();
    let est = WelchPlan::new(cfg).estimate(&x, fs).unwrap();
    let interior = &est.psd[1..est.psd.len() - 1];
    let mean = interior.iter().sum::<f64>() / interior.len() as f64;
    let nu = est.edof.unwrap();
    let tol = 3.0 * (2.0 / nu).sqrt() / (interior.len() as f64).sqrt();
    assert!(
        (mean * fs / 2.0 - 1.0).abs() < tol,
        "mean {mean} vs {}",
        2.0 / fs
    );
    // even-nfft Nyquist bin is not doubled: about 1/fs
    assert!(est.psd[est.psd.len() - 1] < 1.5 / fs);
}

/// O9: Hann Welch of A cos(2πf0 t + φ) at a bin frequency: Σ P_k Δf = A²/2 to 1e-12.
#[test]
fn sinusoid_power() {
    let (fs, m, a) = (256.0, 256, 1.7);
    let f0 = 10.0 * fs / m as f64;
    let x: Vec<f64> = (0..m * 16)
        .map(|n| a * (2.0 * PI * f0 * n as f64 / fs + 0.3).cos())
        .collect();
    let cfg = WelchConfig::new(
        x.len(),
        m,
        0.5,
        None,
        Window::HannPeriodic,
        Detrend::Constant,
        Average::Mean,
    )
    .unwrap();
    let est = WelchPlan::new(cfg).estimate(&x, fs).unwrap();
    assert_relative_eq!(
        est.psd.iter().sum::<f64>() * est.bin_spacing(),
        a * a / 2.0,
        max_relative = 1e-12
    );
}

/// Periodic Hann at 50 %: ρ(D) = 1/6, ρ(2D) = 0, so ν = 2K/(1 + (1 − 1/K)/18) (analysis.md §4).
#[test]
fn edof_hann_half_overlap() {
    let cfg = WelchConfig::new(
        60000,
        4096,
        0.5,
        None,
        Window::HannPeriodic,
        Detrend::Constant,
        Average::Mean,
    )
    .unwrap();
    let k = cfg.n_segments(60000);
    assert_eq!(k, 28);
    let nu = edof(&cfg, k);
    assert_relative_eq!(
        nu,
        2.0 * 28.0 / (1.0 + (1.0 - 1.0 / 28.0) / 18.0),
        max_relative = 1e-12
    );
    assert_relative_eq!(nu, 53.1525, max_relative = 1e-5);
    let nov = WelchConfig::new(
        60000,
        4096,
        0.0,
        None,
        Window::HannPeriodic,
        Detrend::Constant,
        Average::Mean,
    )
    .unwrap();
    assert_relative_eq!(edof(&nov, 14), 28.0, max_relative = 1e-15);
}

#[test]
fn median_bias_and_median_average() {
    assert_relative_eq!(median_bias(1), 1.0);
    assert_relative_eq!(median_bias(3), 1.0 + 1.0 / 3.0 - 0.5, max_relative = 1e-15);
    let x = noise(1 << 16, 2);
    let cfg = WelchConfig::new(
        x.len(),
        512,
        0.5,
        None,
        Window::HannPeriodic,
        Detrend::Constant,
        Average::Median,
    )
    .unwrap();
    let est = WelchPlan::new(cfg).estimate(&x, 1.0).unwrap();
    assert!(est.edof.is_none() && est.confidence_intervals(0.95).is_none());
    let interior = &est.psd[1..256];
    let mean = interior.iter().sum::<f64>() / interior.len() as f64;
    assert!((mean / 2.0 - 1.0).abs() < 0.05, "{mean}");
}

#[test]
fn chi2_interval_brackets_and_narrows() {
    let (lo, hi) = chi2_interval(1.0, 50.0, 0.95);
    assert!(lo < 1.0 && hi > 1.0);
    let (lo2, hi2) = chi2_interval(1.0, 5000.0, 0.95);
    assert!(lo2 > lo && hi2 < hi);
    // ν = 2: exact quantiles of χ²₂ (exponential): −2 ln(1 − p)
    let (l, h) = chi2_interval(1.0, 2.0, 0.9);
    assert_relative_eq!(l, 2.0 / (-2.0 * 0.05f64.ln()), max_relative = 1e-9);
    assert_relative_eq!(h, 2.0 / (-2.0 * 0.95f64.ln()), max_relative = 1e-9);
}

#[test]
fn bad_parameters_are_refused() {
    assert!(
        WelchConfig::new(
            100,
            101,
            0.5,
            None,
            Window::Boxcar,
            Detrend::None,
            Average::Mean
        )
        .is_err()
    );
    assert!(
        WelchConfig::new(
            100,
            10,
            1.0,
            None,
            Window::Boxcar,
            Detrend::None,
            Average::Mean
        )
        .is_err()
    );
    assert!(
        WelchConfig::new(
            100,
            10,
            0.5,
            Some(8),
            Window::Boxcar,
            Detrend::None,
            Average::Mean
        )
        .is_err()
    );
    let cfg = WelchConfig::new(
        100,
        10,
        0.5,
        None,
        Window::Boxcar,
        Detrend::None,
        Average::Mean,
    )
    .unwrap();
    let mut x = noise(100, 1);
    x[7] = f64::NAN;
    let e = WelchPlan::new(cfg)
        .estimate(&x, 1.0)
        .unwrap_err()
        .to_string();
    assert!(e.contains("index 7"), "{e}");
    assert_eq!(WelchConfig::default_for(9000).unwrap().nperseg, 1024);
}

/// Repeated use of one plan gives identical results (buffers are reset per segment).
#[test]
fn plan_reuse_is_stateless() {
    let x = noise(5000, 4);
    let y = noise(3000, 8);
    let cfg = WelchConfig::new(
        3000,
        256,
        0.5,
        Some(300),
        Window::HannPeriodic,
        Detrend::Linear,
        Average::Mean,
    )
    .unwrap();
    let mut plan = WelchPlan::new(cfg);
    let a = plan.estimate(&y, 3.0).unwrap();
    plan.estimate(&x, 3.0).unwrap();
    let b = plan.estimate(&y, 3.0).unwrap();
    assert_eq!(a, b);
}

/// CSD (analysis.md §3): G_cd = (1/K) Σ_j conj(X_j) Y_j / (fs Σw²), doubled inside, against an
/// O(N²) DFT; its diagonal is the Welch PSD; Hermitian.
#[test]
fn csd_matrix_matches_naive_dft_and_psd() {
    let fs = 10.0;
    let x = noise(300, 11);
    let y: Vec<f64> = x
        .iter()
        .zip(noise(300, 12))
        .enumerate()
        .map(|(n, (a, b))| 0.7 * a + b + (0.3 * n as f64).sin())
        .collect();
    for (nfft, detrend) in [(64, Detrend::Constant), (81, Detrend::Linear)] {
        let cfg = WelchConfig::new(
            300,
            64,
            0.5,
            Some(nfft),
            Window::HannPeriodic,
            detrend,
            Average::Mean,
        )
        .unwrap();
        let mut plan = WelchPlan::new(cfg);
        let g = plan.csd_matrix(&[&x, &y], fs).unwrap();
        let w = cfg.window.coefficients(64);
        let sw2: f64 = w.iter().map(|v| v * v).sum();
        let dft = |s: &[f64], k: usize| -> Complex64 {
            let m = 64.0;
            let mean = s.iter().sum::<f64>() / m;
            let nbar = (m - 1.0) / 2.0;
            let slope = s
                .iter()
                .enumerate()
                .map(|(n, v)| (n as f64 - nbar) * (v - mean))
                .sum::<f64>()
                / (0..64).map(|n| (n as f64 - nbar).powi(2)).sum::<f64>();
            (0..64)
                .map(|n| {
                    let d = match detrend {
                        Detrend::Linear => s[n] - mean - slope * (n as f64 - nbar),
                        _ => s[n] - mean,
                    };
                    Complex64::from_polar(w[n] * d, -2.0 * PI * (k * n) as f64 / nfft as f64)
                })
                .sum()
        };
        let k_seg = cfg.n_segments(300);
        let pxy = g.csd(0, 1);
        let scale = pxy.iter().map(|v| v.norm()).fold(0.0, f64::max);
        for (k, pk) in pxy.iter().enumerate() {
            let mut acc = Complex64::default();
            for j in 0..k_seg {
                let s = j * cfg.step();
                acc += dft(&x[s..s + 64], k).conj() * dft(&y[s..s + 64], k);
            }
            let dbl = if cfg.is_edge_bin(k) { 1.0 } else { 2.0 };
            let naive = acc * dbl / (fs * sw2 * k_seg as f64);
            assert!((pk - naive).norm() <= 1e-12 * scale, "bin {k}");
            assert!((g.at(k)[2] - pk.conj()).norm() <= 1e-15 * scale);
        }
        let psd = plan.estimate(&y, fs).unwrap().psd;
        for (k, p) in psd.iter().enumerate() {
            assert_relative_eq!(g.at(k)[3].re, *p, max_relative = 1e-12);
            assert!(g.at(k)[3].im.abs() <= 1e-15 * p);
        }
    }
    let median = WelchConfig {
        average: Average::Median,
        ..WelchConfig::default_for(300).unwrap()
    };
    assert!(WelchPlan::new(median).csd_matrix(&[&x, &y], fs).is_err());
}
