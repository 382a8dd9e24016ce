//! Confidence intervals of peak-based estimates (analysis.md §13.4): a moving-block bootstrap over
//! Welch segments at full resolution, never short sub-records.

use std::ops::Range;

use rand::{Rng, RngExt};
use realfft::num_complex::Complex64;

use crate::analysis::WelchPlan;
use crate::error::Result;

/// What the bootstrap keeps of every Welch segment j and channel c: the scaled coefficients
/// z_{j,c}[k] (`WelchPlan::for_each_segment`) on the bins `bins` around the full-record peak, and
/// the band power I_{j,c} = ∫_band |z_{j,c}|² df (trapezoid over the band bins). Resampled
/// averages are then weighted sums over j: memory is K·C·(bins + 1).
#[derive(Debug, Clone, PartialEq)]
pub struct SegmentSample {
    /// First bin kept.
    pub first_bin: usize,
    /// Number of bins kept.
    pub n_bins: usize,
    /// Channels C.
    pub n_channels: usize,
    /// Segments K.
    pub n_segments: usize,
    /// z at index (j·C + c)·n_bins + (k − first_bin).
    z: Vec<Complex64>,
    /// I_{j,c} at index j·C + c.
    band_power: Vec<f64>,
}

/// ∫ S df by the trapezoid rule over bins `band` of spacing `bin_hz` (analysis.md §6).
pub fn trapezoid(s: &[f64], band: Range<usize>, bin_hz: f64) -> f64 {
    let v = &s[band];
    match v.len() {
        0 | 1 => 0.0,
        n => bin_hz * (v.iter().sum::<f64>() - 0.5 * (v[0] + v[n - 1])),
    }
}

impl SegmentSample {
    /// Runs `plan` over `channels` and keeps bins `bins` and the band powers over `band`.
    pub fn collect(
        plan: &mut WelchPlan,
        channels: &[&[f64]],
        fs: f64,
        band: Range<usize>,
        bins: Range<usize>,
    ) -> Result<Self> {
        let bin_hz = fs / plan.config().nfft as f64;
        let (mut z, mut band_power) = (Vec::new(), Vec::new());
        let mut power = vec![0.0; plan.config().n_bins()];
        let n_segments = plan.for_each_segment(channels, fs, |_, zj| {
            for zc in zj {
                z.extend_from_slice(&zc[bins.clone()]);
                for (p, v) in power.iter_mut().zip(zc) {
                    *p = v.norm_sqr();
                }
                band_power.push(trapezoid(&power, band.clone(), bin_hz));
            }
        })?;
        Ok(Self {
            first_bin: bins.start,
            n_bins: bins.len(),
            n_channels: channels.len(),
            n_segments,
            z,
            band_power,
        })
    }

    /// z_{j,c} on the kept bins.
    pub fn coefficients(&self, j: usize, c: usize) -> &[Complex64] {
        let start = (j * self.n_channels + c) * self.n_bins;
        &self.z[start..start + self.n_bins]
    }

    /// Σ_j w_j I_{j,c}.
    pub fn weighted_band_power(&self, weights: &[f64], c: usize) -> f64 {
        weights
            .iter()
            .enumerate()
            .map(|(j, w)| w * self.band_power[j * self.n_channels + c])
            .sum()
    }
}

/// Block length b = ⌈nperseg/(nperseg − noverlap)⌉ (b = 2 at 50 % overlap): blocks of b
/// consecutive segments keep the overlap correlation inside a block.
pub fn block_length(nperseg: usize, noverlap: usize) -> usize {
    nperseg.div_ceil(nperseg - noverlap)
}

/// One moving-block resample of K segments: block starts uniform in 0 … K−b, blocks of b
/// consecutive segments appended until K are drawn; `counts[j]` = how often segment j was drawn.
pub fn block_resample<R: Rng>(counts: &mut [f64], block: usize, rng: &mut R) {
    let k = counts.len();
    let b = block.clamp(1, k);
    counts.fill(0.0);
    let mut drawn = 0;
    while drawn < k {
        let start = rng.random_range(0..=k - b);
        for c in &mut counts[start..start + b.min(k - drawn)] {
            *c += 1.0;
        }
        drawn += b;
    }
}

/// Percentile interval of the bootstrap replicates at `confidence_level`: the order statistics of
/// rank r = round((B+1)α/2) and B+1−r (the 25th and 975th of B = 999 at 95 %). Sorts `values`.
pub fn percentile_interval(values: &mut [f64], confidence_level: f64) -> (f64, f64) {
    values.sort_unstable_by(f64::total_cmp);
    let b = values.len();
    let alpha = 1.0 - confidence_level;
    let r = ((((b + 1) as f64) * alpha / 2.0).round() as usize).clamp(1, b);
    (values[r - 1], values[b - r])
}

/// Moving-block bootstrap: `n_resamples` resamples of K segments in blocks of `block`, each
/// mapped to an estimate by `estimate(counts)`; returns the percentile interval.
pub fn bootstrap_interval<R: Rng>(
    n_segments: usize,
    block: usize,
    n_resamples: usize,
    confidence_level: f64,
    rng: &mut R,
    mut estimate: impl FnMut(&[f64]) -> f64,
) -> (f64, f64) {
    let mut counts = vec![0.0; n_segments];
    let mut values: Vec<f64> = (0..n_resamples)
        .map(|_| {
            block_resample(&mut counts, block, rng);
            estimate(&counts)
        })
        .collect();
    percentile_interval(&mut values, confidence_level)
}

#[cfg(test)]
#[allow(clippy::float_cmp)] // exact values are intended (integers, clamped values)
mod tests {
    use super::*;

    #[test]
    fn resample_draws_k_segments_in_blocks() {
        let mut rng = crate::rng::analysis_rng(1, 0).unwrap();
        let mut counts = vec![0.0; 15];
        for _ in 0..100 {
            block_resample(&mut counts, 2, &mut rng);
            assert_eq!(counts.iter().sum::<f64>(), 15.0);
        }
        assert_eq!(block_length(8192, 4096), 2);
        assert_eq!(block_length(100, 75), 4);
        assert_eq!(block_length(100, 0), 1);
    }

    #[test]
    fn percentiles_of_999_are_the_25th_and_975th() {
        let mut v: Vec<f64> = (1..=999).rev().map(f64::from).collect();
        assert_eq!(percentile_interval(&mut v, 0.95), (25.0, 975.0));
    }

    #[test]
    fn bootstrap_of_a_mean_matches_its_standard_error() {
        // i.i.d. segments (block 1): the bootstrap 95 % interval of a mean of K = 400 unit-variance
        // values has half-width ≈ 1.96/√K = 0.098; its Monte Carlo error with B = 999 is a few %.
        use rand_distr::StandardNormal;
        let mut rng = crate::rng::analysis_rng(3, 0).unwrap();
        let x: Vec<f64> = (0..400).map(|_| rng.sample(StandardNormal)).collect();
        let (lo, hi) = bootstrap_interval(400, 1, 999, 0.95, &mut rng, |w| {
            w.iter().zip(&x).map(|(w, x)| w * x).sum::<f64>() / 400.0
        });
        let sd = (x.iter().map(|v| v * v).sum::<f64>() / 400.0).sqrt();
        let half = 0.5 * (hi - lo);
        let expected = 1.959964 * sd / 20.0;
        assert!((half / expected - 1.0).abs() < 0.1, "{half} vs {expected}");
    }
}
