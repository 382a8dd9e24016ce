//! Method B (analysis.md §13.3): frequency domain decomposition. The channels are standardised to
//! unit variance over the band, G̃_cd(f) = G_cd(f)/(σ_c σ_d) with σ_c² = ∫_band G_cc df; the first
//! singular value s1(f) of the Hermitian G̃ (its largest eigenvalue) is peak-picked like the
//! ANPSD, and the first singular vector u1 gives the MAC mode check (Brincker et al. 2001).

use nalgebra::DMatrix;
use realfft::num_complex::Complex64;

use super::estimate::{
    ModeCheck, PeakEstimate, PeakSettings, assemble, is_harmonic_line, peak_test, pick, window_bins,
};
use super::uncertainty::{SegmentSample, trapezoid};
use crate::analysis::{WelchConfig, WelchPlan};
use crate::error::{Error, Result};

/// Modal assurance criterion MAC(u, v) = |uᴴv|² / ((uᴴu)(vᴴv)) ∈ [0, 1].
pub fn mac(u: &[Complex64], v: &[Complex64]) -> f64 {
    let dot: Complex64 = u.iter().zip(v).map(|(a, b)| a.conj() * b).sum();
    let nu: f64 = u.iter().map(|a| a.norm_sqr()).sum();
    let nv: f64 = v.iter().map(|a| a.norm_sqr()).sum();
    dot.norm_sqr() / (nu * nv)
}

/// Singular values s1 ≥ s2 (s2 = 0 for one channel) and the first singular vector of a Hermitian
/// positive semi-definite C×C matrix given row-major in `g`; for such a matrix they are its
/// largest eigenvalues and eigenvector.
pub fn first_singular(g: &DMatrix<Complex64>) -> (f64, f64, Vec<Complex64>) {
    let eig = g.clone().symmetric_eigen();
    let mut order: Vec<usize> = (0..eig.eigenvalues.len()).collect();
    order.sort_unstable_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
    let s2 = order.get(1).map_or(0.0, |&i| eig.eigenvalues[i].max(0.0));
    (
        eig.eigenvalues[order[0]],
        s2,
        eig.eigenvectors.column(order[0]).iter().copied().collect(),
    )
}

/// The first singular value spectrum of the standardised CSD matrix and what goes with it.
#[derive(Debug, Clone, PartialEq)]
pub struct FddSpectrum {
    /// Bin spacing fs/nfft, Hz.
    pub bin_hz: f64,
    /// s1 at every bin.
    pub s1: Vec<f64>,
    /// First singular vector u1 at every bin, in channel units (u1 of the standardised matrix
    /// times σ_c), unit norm.
    pub u1: Vec<Vec<Complex64>>,
}

/// First-mode frequency of `channels` (at least 2, equally long, sampled at `fs` Hz) by FDD:
/// the Welch CSD matrix with `cfg` (analysis.md §3), standardised over the band, its first
/// singular value peak-picked as in §13.2 steps 3–5 with the same threshold, the MAC of u1 at the
/// peak against ±1 bin, s2/s1, and the segment bootstrap interval of §13.4.
pub fn identify_fdd(
    channels: &[&[f64]],
    fs: f64,
    cfg: WelchConfig,
    settings: &PeakSettings,
) -> Result<PeakEstimate> {
    fdd_with_spectrum(channels, fs, cfg, settings).map(|(e, _)| e)
}

/// [`identify_fdd`] and the s1 spectrum with its singular vectors.
pub fn fdd_with_spectrum(
    channels: &[&[f64]],
    fs: f64,
    cfg: WelchConfig,
    settings: &PeakSettings,
) -> Result<(PeakEstimate, FddSpectrum)> {
    let n_ch = channels.len();
    if n_ch < 2 {
        return Err(Error::invalid(
            "--columns",
            format!("{n_ch} channel"),
            "frequency domain decomposition needs at least 2 channels",
        ));
    }
    let mut plan = WelchPlan::new(cfg);
    let g = plan.csd_matrix(channels, fs)?;
    let bin_hz = fs / cfg.nfft as f64;
    let band = settings.band_bins(bin_hz, cfg.n_bins())?;
    let sigma: Vec<f64> = (0..n_ch)
        .map(|c| {
            let pcc: Vec<f64> = g.csd(c, c).iter().map(|v| v.re).collect();
            trapezoid(&pcc, band.clone(), bin_hz).sqrt()
        })
        .collect();
    let mut m = DMatrix::<Complex64>::zeros(n_ch, n_ch);
    let mut standardised = |gk: &[Complex64], sigma: &[f64]| {
        for c in 0..n_ch {
            for d in 0..n_ch {
                m[(c, d)] = gk[c * n_ch + d] / (sigma[c] * sigma[d]);
            }
        }
        first_singular(&m)
    };
    let decomposed: Vec<_> = (0..cfg.n_bins())
        .map(|k| standardised(g.at(k), &sigma))
        .collect();
    let s1: Vec<f64> = decomposed.iter().map(|d| d.0).collect();
    let nu = g.edof;
    let test = peak_test(settings, nu, band.len());
    // the channel of the largest standardised u1 component at bin k is tested for a line
    let dominant = |k: usize| {
        let u = &decomposed[k].2;
        (0..n_ch)
            .max_by(|&c, &d| u[c].norm().total_cmp(&u[d].norm()))
            .expect("at least two channels")
    };
    let peaks = pick(
        &s1,
        &band,
        settings,
        &test,
        "first singular value of the CSD",
        |k| is_harmonic_line(channels[dominant(k)], fs, k, bin_hz),
    )?;
    let k0 = peaks.peaks[0].0;
    let u0 = &decomposed[k0].2;
    let mode_check = ModeCheck {
        mac: mac(u0, &decomposed[k0 - 1].2).min(mac(u0, &decomposed[k0 + 1].2)),
        s2_over_s1: decomposed[k0].1 / decomposed[k0].0,
    };
    let window = window_bins(k0, s1.len());
    let sample = SegmentSample::collect(&mut plan, channels, fs, band.clone(), window.clone())?;
    let mut gk = vec![Complex64::default(); n_ch * n_ch];
    let mut sig = vec![0.0; n_ch];
    let mut est = assemble(
        &s1,
        &band,
        &peaks,
        &cfg,
        fs,
        g.n_segments,
        nu,
        settings,
        &test,
        window,
        |w, out| {
            for (c, s) in sig.iter_mut().enumerate() {
                *s = sample.weighted_band_power(w, c).sqrt();
            }
            for (i, o) in out.iter_mut().enumerate() {
                gk.fill(Complex64::default());
                for (j, wj) in w.iter().enumerate().filter(|(_, wj)| **wj > 0.0) {
                    for c in 0..n_ch {
                        let zc = sample.coefficients(j, c)[i].conj() * wj;
                        for d in 0..n_ch {
                            gk[c * n_ch + d] += zc * sample.coefficients(j, d)[i];
                        }
                    }
                }
                *o = standardised(&gk, &sig).0;
            }
        },
    )?;
    est.mode_check = Some(mode_check);
    let u1 = decomposed
        .into_iter()
        .map(|(_, _, u)| {
            let mut v: Vec<Complex64> = u.iter().zip(&sigma).map(|(z, s)| z * s).collect();
            let norm = v.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt();
            for z in &mut v {
                *z /= norm;
            }
            v
        })
        .collect();
    Ok((est, FddSpectrum { bin_hz, s1, u1 }))
}
