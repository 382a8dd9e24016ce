//! Welch PSD, identical to `scipy.signal.welch(x, fs, window, nperseg, noverlap, nfft, detrend,
//! scaling='density', average)` (analysis.md §2), with overlap-corrected degrees of freedom and
//! χ² confidence intervals (§4).
//!
//! Segments s_j[n] = x[jD + n], D = M − O, K = ⌊(N − O)/D⌋; each is detrended, windowed, padded to
//! nfft and transformed (unnormalised forward DFT). P_j[k] = |Y_j[k]|²/(fs Σw²), doubled for
//! 1 ≤ k ≤ ⌈nfft/2⌉ − 1 (not DC, not an even-nfft Nyquist bin); averaged by mean or by
//! median/b(K). Frequencies f_k = k fs/nfft. The result is the one-sided density per Hz
//! (per cycle/m when fs is in samples per metre).

use std::sync::Arc;

use realfft::num_complex::Complex64;
use realfft::{RealFftPlanner, RealToComplex};
use statrs::distribution::{ChiSquared, ContinuousCDF};

use crate::error::{Error, Result};

/// Segment window (analysis.md §2.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Window {
    /// w[n] = 0.5 − 0.5 cos(2πn/M) (scipy `get_window('hann', M)`).
    HannPeriodic,
    /// w[n] = 0.54 − 0.46 cos(2πn/M) (scipy `get_window('hamming', M)`).
    HammingPeriodic,
    /// w[n] = 1.
    Boxcar,
}

impl Window {
    /// The metadata name (`hann_periodic`, `hamming_periodic`, `boxcar`).
    pub fn as_str(self) -> &'static str {
        match self {
            Window::HannPeriodic => "hann_periodic",
            Window::HammingPeriodic => "hamming_periodic",
            Window::Boxcar => "boxcar",
        }
    }

    /// Window coefficients w[0..M).
    pub fn coefficients(self, m: usize) -> Vec<f64> {
        let c = |a0: f64| -> Vec<f64> {
            (0..m)
                .map(|n| a0 - (1.0 - a0) * (2.0 * std::f64::consts::PI * n as f64 / m as f64).cos())
                .collect()
        };
        match self {
            Window::HannPeriodic => c(0.5),
            Window::HammingPeriodic => c(0.54),
            Window::Boxcar => vec![1.0; m],
        }
    }
}

/// Per-segment detrending.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Detrend {
    /// Subtract the segment mean.
    Constant,
    /// Subtract the least-squares line.
    Linear,
    /// Nothing.
    None,
}

impl Detrend {
    /// The metadata name.
    pub fn as_str(self) -> &'static str {
        match self {
            Detrend::Constant => "constant",
            Detrend::Linear => "linear",
            Detrend::None => "none",
        }
    }
}

/// How segment periodograms are averaged.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Average {
    /// Arithmetic mean.
    Mean,
    /// Median, bias-corrected by b(K).
    Median,
}

impl Average {
    /// The metadata name.
    pub fn as_str(self) -> &'static str {
        match self {
            Average::Mean => "mean",
            Average::Median => "median",
        }
    }
}

/// Welch parameters (analysis.md §2.1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WelchConfig {
    /// Segment length M.
    pub nperseg: usize,
    /// Overlap O, 0 ≤ O < M.
    pub noverlap: usize,
    /// FFT length ≥ M.
    pub nfft: usize,
    /// Window.
    pub window: Window,
    /// Detrending.
    pub detrend: Detrend,
    /// Averaging.
    pub average: Average,
}

impl WelchConfig {
    /// Project defaults for a record of `n_samples`: Hann, 50 % overlap, constant detrend, mean,
    /// nperseg = the largest power of 2 ≤ 2N/9 (so K ≥ 8), nfft = nperseg.
    pub fn default_for(n_samples: usize) -> Result<Self> {
        let target = 2 * n_samples / 9;
        if target < 2 {
            return Err(Error::invalid(
                "record length",
                n_samples,
                "need at least 9 samples for a default Welch estimate",
            ));
        }
        let nperseg = 1usize << target.ilog2();
        Self::new(
            n_samples,
            nperseg,
            0.5,
            None,
            Window::HannPeriodic,
            Detrend::Constant,
            Average::Mean,
        )
    }

    /// A checked configuration; `overlap_fraction` F gives O = ⌊F·M⌋ (0 ≤ F < 1).
    pub fn new(
        n_samples: usize,
        nperseg: usize,
        overlap_fraction: f64,
        nfft: Option<usize>,
        window: Window,
        detrend: Detrend,
        average: Average,
    ) -> Result<Self> {
        if nperseg < 2 || nperseg > n_samples {
            return Err(Error::invalid(
                "nperseg",
                nperseg,
                format!(
                    "must be between 2 and the record length {n_samples} (it is never silently shortened)"
                ),
            ));
        }
        if !(0.0..1.0).contains(&overlap_fraction) {
            return Err(Error::invalid(
                "overlap",
                overlap_fraction,
                "the overlap fraction must satisfy 0 ≤ F < 1",
            ));
        }
        let noverlap = (overlap_fraction * nperseg as f64).floor() as usize;
        let nfft = nfft.unwrap_or(nperseg);
        if nfft < nperseg {
            return Err(Error::invalid(
                "nfft",
                nfft,
                format!("must be ≥ nperseg = {nperseg}"),
            ));
        }
        Ok(Self {
            nperseg,
            noverlap: noverlap.min(nperseg - 1),
            nfft,
            window,
            detrend,
            average,
        })
    }

    /// Step D = M − O between segment starts.
    pub fn step(&self) -> usize {
        self.nperseg - self.noverlap
    }

    /// Number of segments K = ⌊(N − O)/D⌋ in a record of `n_samples`.
    pub fn n_segments(&self, n_samples: usize) -> usize {
        if n_samples < self.nperseg {
            0
        } else {
            (n_samples - self.noverlap) / self.step()
        }
    }

    /// Number of one-sided bins ⌊nfft/2⌋ + 1.
    pub fn n_bins(&self) -> usize {
        self.nfft / 2 + 1
    }

    /// Whether bin k is not doubled (DC, and the Nyquist bin of an even nfft): such bins carry
    /// half the degrees of freedom.
    pub fn is_edge_bin(&self, k: usize) -> bool {
        k == 0 || (self.nfft.is_multiple_of(2) && k == self.nfft / 2)
    }
}

/// Equivalent degrees of freedom of interior bins for K segments (Welch 1967):
/// ν = 2K / [1 + 2 Σ_{l=1}^{K−1} (1 − l/K) ρ(lD)²], ρ(m) = Σ_n w[n]w[n+m] / Σ_n w[n]².
pub fn edof(cfg: &WelchConfig, n_segments: usize) -> f64 {
    let w = cfg.window.coefficients(cfg.nperseg);
    let sw2: f64 = w.iter().map(|x| x * x).sum();
    let k = n_segments as f64;
    let mut denom = 1.0;
    for l in 1..n_segments {
        let lag = l * cfg.step();
        if lag >= cfg.nperseg {
            break;
        }
        let rho: f64 = (0..cfg.nperseg - lag)
            .map(|n| w[n] * w[n + lag])
            .sum::<f64>()
            / sw2;
        denom += 2.0 * (1.0 - l as f64 / k) * rho * rho;
    }
    2.0 * k / denom
}

/// Two-sided (1 − α) χ² interval of a density estimate with ν degrees of freedom:
/// [ν Ŵ / χ²_{ν;1−α/2}, ν Ŵ / χ²_{ν;α/2}] (analysis.md §4).
pub fn chi2_interval(estimate: f64, nu: f64, confidence_level: f64) -> (f64, f64) {
    let chi = ChiSquared::new(nu).expect("ν > 0");
    let alpha = 1.0 - confidence_level;
    (
        nu * estimate / chi.inverse_cdf(1.0 - alpha / 2.0),
        nu * estimate / chi.inverse_cdf(alpha / 2.0),
    )
}

/// A Welch estimate.
#[derive(Debug, Clone, PartialEq)]
pub struct PsdEstimate {
    /// f_k = k fs/nfft (or n_k in cycle/m for a spatial record).
    pub frequency: Vec<f64>,
    /// One-sided density.
    pub psd: Vec<f64>,
    /// Parameters used.
    pub config: WelchConfig,
    /// Sampling rate (Hz, or samples per metre).
    pub fs: f64,
    /// Segments K per record.
    pub n_segments: usize,
    /// Records averaged (realisations).
    pub n_records: usize,
    /// ν of interior bins summed over records (`None` for median averaging).
    pub edof: Option<f64>,
}

impl PsdEstimate {
    /// Degrees of freedom of bin k (half at DC and at an even-nfft Nyquist bin).
    pub fn edof_bin(&self, k: usize) -> Option<f64> {
        self.edof.map(|nu| {
            if self.config.is_edge_bin(k) {
                0.5 * nu
            } else {
                nu
            }
        })
    }

    /// Confidence interval of every bin at `confidence_level` (None for median averaging).
    /// The χ² quantiles are computed once for the interior ν and once for the edge bins' ν/2.
    pub fn confidence_intervals(&self, confidence_level: f64) -> Option<(Vec<f64>, Vec<f64>)> {
        let nu = self.edof?;
        let interior = chi2_interval(1.0, nu, confidence_level);
        let edge = chi2_interval(1.0, 0.5 * nu, confidence_level);
        let (lo, hi) = (0..self.psd.len())
            .map(|k| {
                let (l, h) = if self.config.is_edge_bin(k) {
                    edge
                } else {
                    interior
                };
                (l * self.psd[k], h * self.psd[k])
            })
            .unzip();
        Some((lo, hi))
    }

    /// Bin spacing fs/nfft.
    pub fn bin_spacing(&self) -> f64 {
        self.fs / self.config.nfft as f64
    }

    /// Resolution fs/nperseg.
    pub fn resolution(&self) -> f64 {
        self.fs / self.config.nperseg as f64
    }

    /// Equivalent noise bandwidth fs Σw²/(Σw)².
    pub fn enbw(&self) -> f64 {
        let w = self.config.window.coefficients(self.config.nperseg);
        let s1: f64 = w.iter().sum();
        let s2: f64 = w.iter().map(|x| x * x).sum();
        self.fs * s2 / (s1 * s1)
    }
}

/// A Welch cross-spectral matrix G(f_k) of C channels (analysis.md §3): Hermitian, positive
/// semi-definite; its diagonal is the Welch PSD of each channel.
#[derive(Debug, Clone, PartialEq)]
pub struct CsdMatrix {
    /// f_k = k fs/nfft.
    pub frequency: Vec<f64>,
    /// Number of channels C.
    pub n_channels: usize,
    /// G_cd[k] at index (k·C + c)·C + d.
    values: Vec<Complex64>,
    /// Parameters used.
    pub config: WelchConfig,
    /// Sampling rate, Hz.
    pub fs: f64,
    /// Segments K.
    pub n_segments: usize,
    /// ν of interior bins (§4).
    pub edof: f64,
}

impl CsdMatrix {
    /// The C×C matrix of bin k, row-major (element (c, d) at c·C + d).
    pub fn at(&self, k: usize) -> &[Complex64] {
        let cc = self.n_channels * self.n_channels;
        &self.values[k * cc..(k + 1) * cc]
    }

    /// P_cd over all bins (`scipy.signal.csd(x_c, x_d)`).
    pub fn csd(&self, c: usize, d: usize) -> Vec<Complex64> {
        (0..self.frequency.len())
            .map(|k| self.at(k)[c * self.n_channels + d])
            .collect()
    }
}

/// A planned Welch estimator: window, FFT plan and buffers are made once and reused.
pub struct WelchPlan {
    cfg: WelchConfig,
    window: Vec<f64>,
    sum_w2: f64,
    r2c: Arc<dyn RealToComplex<f64>>,
    seg: Vec<f64>,
    spec: Vec<Complex64>,
    scratch: Vec<Complex64>,
    per_segment: Vec<f64>,
}

impl WelchPlan {
    /// Plans the estimator for `cfg`.
    pub fn new(cfg: WelchConfig) -> Self {
        let window = cfg.window.coefficients(cfg.nperseg);
        let sum_w2 = window.iter().map(|x| x * x).sum();
        let r2c = RealFftPlanner::<f64>::new().plan_fft_forward(cfg.nfft);
        Self {
            cfg,
            window,
            sum_w2,
            seg: r2c.make_input_vec(),
            spec: r2c.make_output_vec(),
            scratch: r2c.make_scratch_vec(),
            per_segment: Vec::new(),
            r2c,
        }
    }

    /// The configuration.
    pub fn config(&self) -> &WelchConfig {
        &self.cfg
    }

    /// |Y_j[k]|² of segment j (not scaled) into `self.spec`'s magnitudes; returns nothing.
    fn transform_segment(&mut self, x: &[f64], start: usize) {
        let m = self.cfg.nperseg;
        let s = &x[start..start + m];
        match self.cfg.detrend {
            Detrend::None => {
                for ((o, v), w) in self.seg.iter_mut().zip(s).zip(&self.window) {
                    *o = v * w;
                }
            }
            Detrend::Constant => {
                let mean = s.iter().sum::<f64>() / m as f64;
                for ((o, v), w) in self.seg.iter_mut().zip(s).zip(&self.window) {
                    *o = (v - mean) * w;
                }
            }
            Detrend::Linear => {
                // Least-squares line over n = 0 … M−1.
                let nbar = 0.5 * (m as f64 - 1.0);
                let mean = s.iter().sum::<f64>() / m as f64;
                let (mut sxy, mut sxx) = (0.0, 0.0);
                for (n, &v) in s.iter().enumerate() {
                    let dn = n as f64 - nbar;
                    sxy += dn * (v - mean);
                    sxx += dn * dn;
                }
                let slope = if sxx > 0.0 { sxy / sxx } else { 0.0 };
                for (n, ((o, v), w)) in self.seg.iter_mut().zip(s).zip(&self.window).enumerate() {
                    *o = (v - mean - slope * (n as f64 - nbar)) * w;
                }
            }
        }
        self.seg[m..].fill(0.0);
        self.r2c
            .process_with_scratch(&mut self.seg, &mut self.spec, &mut self.scratch)
            .expect("buffer sizes from the plan");
    }

    /// One-sided scale of bin k: 2/(fs Σw²) inside, 1/(fs Σw²) at DC and even-nfft Nyquist.
    fn scale(&self, k: usize, fs: f64) -> f64 {
        let base = 1.0 / (fs * self.sum_w2);
        if self.cfg.is_edge_bin(k) {
            base
        } else {
            2.0 * base
        }
    }

    /// Adds Σ_j P_j[k] of record `x` to `sum` (length ⌊nfft/2⌋+1) and returns K. Mean averaging
    /// over many records streams through this: memory is independent of their number.
    pub fn accumulate(&mut self, x: &[f64], fs: f64, sum: &mut [f64]) -> Result<usize> {
        let k_seg = self.check_record(x, fs)?;
        assert_eq!(
            sum.len(),
            self.cfg.n_bins(),
            "sum buffer must hold nfft/2 + 1 bins"
        );
        for j in 0..k_seg {
            self.transform_segment(x, j * self.cfg.step());
            for (k, (acc, y)) in sum.iter_mut().zip(&self.spec).enumerate() {
                *acc += y.norm_sqr() * self.scale(k, fs);
            }
        }
        Ok(k_seg)
    }

    fn check_record(&self, x: &[f64], fs: f64) -> Result<usize> {
        if !(fs.is_finite() && fs > 0.0) {
            return Err(Error::invalid(
                "fs",
                fs,
                "the sampling rate must be positive",
            ));
        }
        if x.len() < self.cfg.nperseg {
            return Err(Error::invalid(
                "record length",
                x.len(),
                format!(
                    "is shorter than nperseg = {}; choose a smaller --nperseg",
                    self.cfg.nperseg
                ),
            ));
        }
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            return Err(Error::invalid(
                "record",
                format!("non-finite value {} at index {i}", x[i]),
                "all samples must be finite",
            ));
        }
        Ok(self.cfg.n_segments(x.len()))
    }

    /// Calls `visit(j, z)` for every segment j = 0 … K−1 of the equally long `channels`, with the
    /// scaled one-sided coefficients z[c][k] = Y_{j,c}[k] √(s_k/(fs Σw²)) (s_k = 2 inside, 1 at DC
    /// and an even-nfft Nyquist bin), so that |z[c][k]|² is the segment periodogram P_j[k] of §2.2
    /// and conj(z[c][k]) z[d][k] its cross-periodogram (analysis.md §3). Returns K.
    pub fn for_each_segment(
        &mut self,
        channels: &[&[f64]],
        fs: f64,
        mut visit: impl FnMut(usize, &[Vec<Complex64>]),
    ) -> Result<usize> {
        let Some(first) = channels.first() else {
            return Err(Error::invalid("channels", 0, "give at least one channel"));
        };
        if let Some(c) = channels.iter().position(|x| x.len() != first.len()) {
            return Err(Error::invalid(
                format!("channel {c}"),
                format!("{} samples", channels[c].len()),
                format!(
                    "all channels must have {} samples like the first",
                    first.len()
                ),
            ));
        }
        let mut k_seg = 0;
        for x in channels {
            k_seg = self.check_record(x, fs)?;
        }
        let amp: Vec<f64> = (0..self.cfg.n_bins())
            .map(|k| self.scale(k, fs).sqrt())
            .collect();
        let mut z = vec![vec![Complex64::default(); self.cfg.n_bins()]; channels.len()];
        for j in 0..k_seg {
            for (x, zc) in channels.iter().zip(z.iter_mut()) {
                self.transform_segment(x, j * self.cfg.step());
                for ((o, y), a) in zc.iter_mut().zip(&self.spec).zip(&amp) {
                    *o = y * a;
                }
            }
            visit(j, &z);
        }
        Ok(k_seg)
    }

    /// The averaged cross-spectral matrix of `channels` (mean averaging only; a median of complex
    /// spectra is an error): G_cd[k] = (1/K) Σ_j conj(z_c[k]) z_d[k], element (c, d) equal to
    /// `scipy.signal.csd(x_c, x_d)` with the same parameters (analysis.md §3).
    pub fn csd_matrix(&mut self, channels: &[&[f64]], fs: f64) -> Result<CsdMatrix> {
        if self.cfg.average != Average::Mean {
            return Err(Error::invalid(
                "average",
                self.cfg.average.as_str(),
                "cross-spectra are averaged by the mean only (a median of complex spectra is undefined)",
            ));
        }
        let n_ch = channels.len();
        let n_bins = self.cfg.n_bins();
        let mut values = vec![Complex64::default(); n_bins * n_ch * n_ch];
        let k_seg = self.for_each_segment(channels, fs, |_, z| {
            for (k, g) in values.chunks_exact_mut(n_ch * n_ch).enumerate() {
                for (c, row) in g.chunks_exact_mut(n_ch).enumerate() {
                    let zc = z[c][k].conj();
                    for (o, zd) in row.iter_mut().zip(z) {
                        *o += zc * zd[k];
                    }
                }
            }
        })?;
        values.iter_mut().for_each(|v| *v /= k_seg as f64);
        Ok(CsdMatrix {
            frequency: (0..n_bins)
                .map(|k| k as f64 * fs / self.cfg.nfft as f64)
                .collect(),
            n_channels: n_ch,
            values,
            config: self.cfg,
            fs,
            n_segments: k_seg,
            edof: edof(&self.cfg, k_seg),
        })
    }

    /// The Welch estimate of one record.
    pub fn estimate(&mut self, x: &[f64], fs: f64) -> Result<PsdEstimate> {
        let n_bins = self.cfg.n_bins();
        let mut psd = vec![0.0; n_bins];
        let k_seg = match self.cfg.average {
            Average::Mean => {
                let k_seg = self.accumulate(x, fs, &mut psd)?;
                psd.iter_mut().for_each(|p| *p /= k_seg as f64);
                k_seg
            }
            Average::Median => {
                let k_seg = self.check_record(x, fs)?;
                let mut all = std::mem::take(&mut self.per_segment);
                all.clear();
                all.resize(k_seg * n_bins, 0.0);
                for j in 0..k_seg {
                    self.transform_segment(x, j * self.cfg.step());
                    for k in 0..n_bins {
                        all[k * k_seg + j] = self.spec[k].norm_sqr() * self.scale(k, fs);
                    }
                }
                let bias = median_bias(k_seg);
                for (k, p) in psd.iter_mut().enumerate() {
                    *p = crate::numerics::median(&mut all[k * k_seg..(k + 1) * k_seg]) / bias;
                }
                self.per_segment = all;
                k_seg
            }
        };
        let frequency = (0..n_bins)
            .map(|k| k as f64 * fs / self.cfg.nfft as f64)
            .collect();
        let edof = (self.cfg.average == Average::Mean).then(|| edof(&self.cfg, k_seg));
        Ok(PsdEstimate {
            frequency,
            psd,
            config: self.cfg,
            fs,
            n_segments: k_seg,
            n_records: 1,
            edof,
        })
    }
}

/// b(K) = 1 + Σ_{i=1}^{⌊(K−1)/2⌋} [1/(2i+1) − 1/(2i)], scipy's `_median_bias`.
fn median_bias(k: usize) -> f64 {
    1.0 + (1..=(k.saturating_sub(1)) / 2)
        .map(|i| 1.0 / (2 * i + 1) as f64 - 1.0 / (2 * i) as f64)
        .sum::<f64>()
}

#[cfg(test)]
mod tests;
