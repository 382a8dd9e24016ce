//! Method A (analysis.md §13.2): lowest prominent peak of the averaged normalised PSD,
//! A(f) = (1/C) Σ_c P_c(f) / ∫_band P_c df, which makes channels of different quantities and
//! units comparable.

use super::estimate::{
    PeakEstimate, PeakSettings, assemble, is_harmonic_line, peak_test, pick, window_bins,
};
use super::uncertainty::{SegmentSample, trapezoid};
use crate::analysis::{Average, WelchConfig, WelchPlan};
use crate::error::{Error, Result};

/// A(f_k) for all bins from the channels' Welch PSDs (same parameters), normalised over `band`.
pub fn anpsd(psds: &[&[f64]], band: std::ops::Range<usize>, bin_hz: f64) -> Vec<f64> {
    let mut a = vec![0.0; psds[0].len()];
    for p in psds {
        let norm = 1.0 / (trapezoid(p, band.clone(), bin_hz) * psds.len() as f64);
        for (o, v) in a.iter_mut().zip(p.iter()) {
            *o += v * norm;
        }
    }
    a
}

/// First-mode frequency of `channels` (equally long, sampled at `fs` Hz) by Method A: Welch PSDs
/// with `cfg` (mean averaging), A(f), its lowest credible peak (§13.2 step 3 and
/// [`super::peak::accepted_peaks`]),
/// parabolic sub-bin interpolation, and the segment bootstrap interval of §13.4.
pub fn identify_anpsd(
    channels: &[&[f64]],
    fs: f64,
    cfg: WelchConfig,
    settings: &PeakSettings,
) -> Result<PeakEstimate> {
    if cfg.average != Average::Mean {
        return Err(Error::invalid(
            "average",
            cfg.average.as_str(),
            "the peak method needs mean averaging (degrees of freedom, bootstrap)",
        ));
    }
    let mut plan = WelchPlan::new(cfg);
    let psds = channels
        .iter()
        .map(|x| plan.estimate(x, fs))
        .collect::<Result<Vec<_>>>()?;
    let first = &psds[0];
    let bin_hz = first.bin_spacing();
    let band = settings.band_bins(bin_hz, cfg.n_bins())?;
    let nu = first.edof.expect("mean averaging");
    let test = peak_test(settings, nu, band.len());
    let a = anpsd(
        &psds.iter().map(|p| p.psd.as_slice()).collect::<Vec<_>>(),
        band.clone(),
        bin_hz,
    );
    // the channel that holds most of the normalised spectrum at bin k is tested for a line
    let band_power: Vec<f64> = psds
        .iter()
        .map(|p| trapezoid(&p.psd, band.clone(), bin_hz))
        .collect();
    let dominant = |k: usize| {
        let share = |c: usize| psds[c].psd[k] / band_power[c];
        (0..psds.len())
            .max_by(|&c, &d| share(c).total_cmp(&share(d)))
            .expect("at least one channel")
    };
    let peaks = pick(&a, &band, settings, &test, "averaged normalised PSD", |k| {
        is_harmonic_line(channels[dominant(k)], fs, k, bin_hz)
    })?;
    let window = window_bins(peaks.peaks[0].0, a.len());
    let sample = SegmentSample::collect(&mut plan, channels, fs, band.clone(), window.clone())?;
    let n_ch = channels.len();
    assemble(
        &a,
        &band,
        &peaks,
        &cfg,
        fs,
        first.n_segments,
        nu,
        settings,
        &test,
        window,
        |w, out| {
            out.fill(0.0);
            for c in 0..n_ch {
                let norm = 1.0 / (sample.weighted_band_power(w, c) * n_ch as f64);
                for (j, wj) in w.iter().enumerate().filter(|(_, wj)| **wj > 0.0) {
                    for (o, z) in out.iter_mut().zip(sample.coefficients(j, c)) {
                        *o += wj * z.norm_sqr() * norm;
                    }
                }
            }
        },
    )
}
