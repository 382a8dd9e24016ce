//! What Methods A and B share (analysis.md §13.2–§13.4): the band, the settings, the lowest
//! prominent peak of a spectrum, its resolution check and its bootstrap interval.

use std::ops::Range;

use super::harmonic::{band_kurtosis, sinusoidal};
use super::peak::{
    Peak, PeakTest, accepted_peaks, background_threshold, half_power_bandwidth, interpolated_max,
    prominence_threshold_db,
};
use super::uncertainty::{block_length, bootstrap_interval};
use crate::analysis::WelchConfig;
use crate::error::{Error, Result};

/// Frequency band [f_min, f_max] of the search and of the normalisation, Hz.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Band {
    /// Lower edge f_min, Hz (must exclude DC and drift).
    pub f_min_hz: f64,
    /// Upper edge f_max, Hz.
    pub f_max_hz: f64,
}

impl Band {
    /// The default band of §13.2 step 2: f_min = 5 fs/nperseg, f_max = 0.8 fs/2.
    pub fn default_for(fs: f64, nperseg: usize) -> Self {
        Self {
            f_min_hz: 5.0 * fs / nperseg as f64,
            f_max_hz: 0.4 * fs,
        }
    }

    /// The default band of measured records: [`Band::default_for`] with f_min raised to at least
    /// [`DRIFT_LIMIT_HZ`], since long records make 5 fs/nperseg reach into drift.
    pub fn measured_default(fs: f64, nperseg: usize) -> Self {
        let b = Self::default_for(fs, nperseg);
        Self {
            f_min_hz: b.f_min_hz.max(DRIFT_LIMIT_HZ.min(0.5 * b.f_max_hz)),
            ..b
        }
    }

    /// Bins k with f_min ≤ k·`bin_hz` ≤ f_max among 0 … `n_bins`−1.
    pub fn bins(&self, bin_hz: f64, n_bins: usize) -> Range<usize> {
        let lo = (self.f_min_hz / bin_hz).ceil().max(0.0) as usize;
        let hi = ((self.f_max_hz / bin_hz).floor() as usize + 1).min(n_bins);
        lo.min(hi)..hi
    }
}

/// Lowest frequency of the default band of measured records, Hz: the first modes of structures
/// lie above 0.1 Hz (the tallest buildings); below 0.05 Hz (periods over 20 s) a record holds
/// drift, tilt and thermal effects.
pub const DRIFT_LIMIT_HZ: f64 = 0.05;

/// Default smallest height of a candidate peak relative to the band's largest value (−30 dB):
/// far below what a structure's first mode shows even in acceleration, where a higher mode at
/// 3·f1 is weighted 3⁴ (19 dB) more for the same displacement, yet above leakage and noise lines.
pub const MIN_PEAK_SHARE: f64 = 1e-3;

/// Settings of a peak-based identification.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct PeakSettings {
    /// Search and normalisation band.
    pub band: Band,
    /// User prominence floor p_user, dB (default 3).
    pub prominence_user_db: f64,
    /// Smallest peak height relative to the band's largest value ([`MIN_PEAK_SHARE`]).
    pub min_peak_share: f64,
    /// Level of the PSD band in the threshold and of the bootstrap interval (default 0.95).
    pub confidence_level: f64,
    /// Bootstrap resamples B (default 999).
    pub n_bootstrap: usize,
    /// Seed of the analysis stream used by the bootstrap.
    pub seed: u64,
}

/// Mode check of FDD (analysis.md §13.3 step 5).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModeCheck {
    /// min over ±1 bin of MAC(u1(f_peak), u1(f_peak ± 1 bin)); ≥ 0.9 means one dominant mode.
    pub mac: f64,
    /// s2/s1 at the peak bin (close modes when not small).
    pub s2_over_s1: f64,
}

/// A first-mode estimate from the lowest prominent peak of a spectrum (Methods A and B).
#[derive(Debug, Clone, PartialEq)]
pub struct PeakEstimate {
    /// Interpolated frequency f̂1 = (k + δ) fs/nfft, Hz.
    pub frequency_hz: f64,
    /// Frequency of the peak bin k, Hz.
    pub f_bin_hz: f64,
    /// Prominence of the peak, dB.
    pub prominence_db: f64,
    /// Threshold p_min it passed, dB.
    pub prominence_threshold_db: f64,
    /// Smallest ratio to the local background it passed ([`background_threshold`]).
    pub background_ratio_threshold: f64,
    /// Frequencies of every credible peak of the band, ascending (the first is the estimate's),
    /// Hz.
    pub candidates_hz: Vec<f64>,
    /// The estimate's peak over its local background (≥ `background_ratio_threshold`).
    pub background_ratio: f64,
    /// Credible peaks left out as harmonic lines (frequency of the peak bin), Hz.
    pub harmonic_lines_hz: Vec<f64>,
    /// Resolution fs/nperseg, Hz.
    pub resolution_hz: f64,
    /// Bootstrap percentile interval of f̂1, Hz.
    pub ci_hz: (f64, f64),
    /// Level of `ci_hz`.
    pub confidence_level: f64,
    /// Welch segments K.
    pub n_segments: usize,
    /// ν of interior bins.
    pub edof: f64,
    /// Interpolated half-power bandwidth B̂_r, Hz, when both half-power points exist.
    pub half_power_bandwidth_hz: Option<f64>,
    /// Δf ≤ B̂_r/4 (analysis.md §5); false when B̂_r is unknown.
    pub resolution_ok: bool,
    /// ζ = B̂_r/(2 f̂1), only when `resolution_ok` and ν ≥ 50 (analysis.md §5).
    pub damping_ratio: Option<f64>,
    /// FDD mode check (Method B only).
    pub mode_check: Option<ModeCheck>,
    /// Bootstrap block length b.
    pub bootstrap_block: usize,
}

/// Half-width in bins of the bootstrap search around the full-record peak (analysis.md §13.4).
const TRACK_BINS: usize = 3;

/// The test a peak of a spectrum of ν degrees of freedom over the `n_bins` bins of the band
/// must pass (analysis.md §13.2 step 3, with the background margin of
/// [`super::peak::accepted_peaks`]).
pub(super) fn peak_test(settings: &PeakSettings, nu: f64, n_bins: usize) -> PeakTest {
    PeakTest {
        min_prominence_db: prominence_threshold_db(
            settings.prominence_user_db,
            nu,
            settings.confidence_level,
        ),
        min_share: settings.min_peak_share,
        min_background_ratio: background_threshold(nu, n_bins, settings.confidence_level),
    }
}

/// The credible peaks of a spectrum ([`pick`]).
pub(super) struct Picked {
    /// Absolute bin and peak, lowest first.
    pub peaks: Vec<(usize, Peak)>,
    /// Absolute bins of the credible peaks left out as harmonic lines.
    pub lines: Vec<usize>,
}

/// The credible peaks of `spectrum` (all bins) within `band` (absolute bins), lowest first,
/// without those `is_line` (given the absolute bin) takes for a harmonic, whose bins are
/// returned apart; an error naming the spectrum (`what`) and the test when no peak is left.
pub(super) fn pick(
    spectrum: &[f64],
    band: &Range<usize>,
    settings: &PeakSettings,
    test: &PeakTest,
    what: &str,
    is_line: impl Fn(usize) -> bool,
) -> Result<Picked> {
    let mut peaks = Vec::new();
    let mut lines = Vec::new();
    for p in accepted_peaks(&spectrum[band.clone()], band.start, test) {
        let k = band.start + p.bin;
        if is_line(k) {
            lines.push(k);
        } else {
            peaks.push((k, p));
        }
    }
    if peaks.is_empty() {
        return Err(Error::invalid(
            "--method",
            format!(
                "{what} over {}–{} Hz",
                settings.band.f_min_hz, settings.band.f_max_hz
            ),
            format!(
                "not identified: no peak in this band with prominence ≥ {:.2} dB, \
                 ≥ {} of the largest value, and {:.2} dB above its local background (the level \
                 noise alone reaches with probability {:.2} over the band){}; lengthen the \
                 record, widen --band or lower --prominence-db or --min-peak-share",
                test.min_prominence_db,
                settings.min_peak_share,
                10.0 * test.min_background_ratio.log10(),
                1.0 - settings.confidence_level,
                if lines.is_empty() {
                    String::new()
                } else {
                    format!(
                        " other than {} harmonic line(s) (sinusoidal kurtosis)",
                        lines.len()
                    )
                }
            ),
        ));
    }
    Ok(Picked { peaks, lines })
}

/// The peak at bin `k` (of spacing `bin_hz`) of a record of `channel` at `fs` Hz is a harmonic
/// line, not a mode (methods.md §1): the channel band-passed around it to
/// ±max(2·bin_hz, [`LINE_TEST_BINS`]/T) has a [`sinusoidal`] kurtosis. The band is wide enough
/// (N_eff ≥ 4·60 = 240 independent values) for the kurtosis to tell a line from a mode, and
/// holds the whole Welch peak.
pub(super) fn is_harmonic_line(channel: &[f64], fs: f64, k: usize, bin_hz: f64) -> bool {
    let duration_s = channel.len() as f64 / fs;
    let half = (2.0 * bin_hz).max(LINE_TEST_BINS / duration_s);
    sinusoidal(&band_kurtosis(channel, fs, k as f64 * bin_hz, half))
}

/// Half-width of the band of the line test in record bins 1/T.
pub const LINE_TEST_BINS: f64 = 60.0;

/// Bins kept for the bootstrap: the peak bin ± (3 + 1), clipped to the spectrum.
pub(super) fn window_bins(k0: usize, n_bins: usize) -> Range<usize> {
    k0.saturating_sub(TRACK_BINS + 1)..(k0 + TRACK_BINS + 2).min(n_bins)
}

/// Bins within ±`reach` of the peak `k0` that belong to it in the sense of prominence: the walk
/// from k0 stops before the first bin higher than s[k0] (a stronger neighbouring mode).
fn own_range(s: &[f64], k0: usize, reach: usize) -> (usize, usize) {
    let mut left = k0;
    while left > k0.saturating_sub(reach) && left > 0 && s[left - 1] <= s[k0] {
        left -= 1;
    }
    let mut right = k0;
    while right < k0 + reach && right + 1 < s.len() && s[right + 1] <= s[k0] {
        right += 1;
    }
    (left, right)
}

/// Assembles the estimate of the lowest of the credible `peaks` (absolute bins, ascending):
/// interpolated frequency, resolution check, and the moving-block bootstrap interval, where
/// `resampled(counts, out)` writes the resampled spectrum on
/// `window` and the resample's peak is searched within ±3 bins of `k0` (analysis.md §13.4), short
/// of any bin higher than the full-record peak.
#[allow(clippy::too_many_arguments)]
pub(super) fn assemble(
    spectrum: &[f64],
    band: &Range<usize>,
    Picked { peaks, lines }: &Picked,
    cfg: &WelchConfig,
    fs: f64,
    n_segments: usize,
    nu: f64,
    settings: &PeakSettings,
    test: &PeakTest,
    window: Range<usize>,
    mut resampled: impl FnMut(&[f64], &mut [f64]),
) -> Result<PeakEstimate> {
    let (k0, peak) = &peaks[0];
    let k0 = *k0;
    let bin_hz = fs / cfg.nfft as f64;
    let resolution_hz = fs / cfg.nperseg as f64;
    let frequency_hz = (k0 as f64 + peak.delta) * bin_hz;
    let half_power_bandwidth_hz =
        half_power_bandwidth(&spectrum[band.clone()], peak.bin, peak.peak_value, bin_hz);
    let resolution_ok = half_power_bandwidth_hz.is_some_and(|b| resolution_hz <= b / 4.0);
    let damping_ratio = half_power_bandwidth_hz
        .filter(|_| resolution_ok && nu >= 50.0)
        .map(|b| b / (2.0 * frequency_hz));
    let block = block_length(cfg.nperseg, cfg.noverlap);
    let mut rng = crate::rng::analysis_rng(settings.seed, 0)?;
    // The ±3-bin search stops before any bin higher than the full-record peak: at coarse
    // resolution a stronger neighbouring mode can lie within 3 bins.
    let (left, right) = own_range(spectrum, k0, TRACK_BINS);
    let lo = left.max(window.start + 1) - window.start;
    let hi = right.min(window.end - 2) - window.start;
    let mut local = vec![0.0; window.len()];
    let ci_hz = bootstrap_interval(
        n_segments,
        block,
        settings.n_bootstrap,
        settings.confidence_level,
        &mut rng,
        |counts| {
            resampled(counts, &mut local);
            (window.start as f64 + interpolated_max(&local, lo, hi)) * bin_hz
        },
    );
    Ok(PeakEstimate {
        frequency_hz,
        f_bin_hz: k0 as f64 * bin_hz,
        prominence_db: peak.prominence_db,
        prominence_threshold_db: test.min_prominence_db,
        background_ratio_threshold: test.min_background_ratio,
        background_ratio: peak.background_ratio,
        candidates_hz: peaks
            .iter()
            .map(|(k, p)| (*k as f64 + p.delta) * bin_hz)
            .collect(),
        harmonic_lines_hz: lines.iter().map(|&k| k as f64 * bin_hz).collect(),
        resolution_hz,
        ci_hz,
        confidence_level: settings.confidence_level,
        n_segments,
        edof: nu,
        half_power_bandwidth_hz,
        resolution_ok,
        damping_ratio,
        mode_check: None,
        bootstrap_block: block,
    })
}

impl PeakSettings {
    /// Checks the settings against a spectrum of `n_bins` bins of spacing `bin_hz` and returns the
    /// band's bins (at least 3, so that a peak has two neighbours).
    pub(super) fn band_bins(&self, bin_hz: f64, n_bins: usize) -> Result<Range<usize>> {
        if !(self.confidence_level > 0.0 && self.confidence_level < 1.0) {
            return Err(Error::invalid(
                "confidence level",
                self.confidence_level,
                "must lie strictly between 0 and 1",
            ));
        }
        if self.n_bootstrap == 0 {
            return Err(Error::invalid(
                "bootstrap resamples",
                0,
                "need at least 1 (999 recommended)",
            ));
        }
        if !(0.0..1.0).contains(&self.min_peak_share) {
            return Err(Error::invalid(
                "--min-peak-share",
                self.min_peak_share,
                "must satisfy 0 ≤ share < 1 (a fraction of the band's largest value)",
            ));
        }
        let bins = self.band.bins(bin_hz, n_bins);
        if bins.len() < 3 || bins.start == 0 {
            return Err(Error::invalid(
                "--band",
                format!("{},{} Hz", self.band.f_min_hz, self.band.f_max_hz),
                format!(
                    "must exclude DC and hold at least 3 bins of {bin_hz} Hz below the Nyquist frequency {} Hz",
                    bin_hz * (n_bins - 1) as f64
                ),
            ));
        }
        Ok(bins)
    }
}
