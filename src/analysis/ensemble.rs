//! Mergeable reductions of an ensemble of passages (analysis.md §1, §10–11).
//!
//! Each passage (realisation) of a channel is reduced to a few numbers (window extremes, RMS)
//! and two sums kept per channel: Σ_r Welch(x_r) and Σ_r x_r(t). Since detrend, window and FFT
//! are linear, the Welch average of the mean-subtracted records is
//! R/(R − 1) · [mean_r Welch(x_r) − Welch(x̄)], x̄ = (1/R) Σ_r x_r (analysis.md §1), so memory does
//! not grow with R. The sums are pairwise on the dyadic tree of realisation indices
//! ([`DyadicSum`]), so they are independent of the thread count and of the order of arrival, and
//! accumulators over disjoint realisation ranges merge bit-identically.

use super::dyadic::DyadicSum;
use super::welch::WelchPlan;
use crate::error::{Error, Result};

/// Series per passage in an [`EnsembleChannel`]'s sums before the Welch bins: x, x², d².
const SERIES: usize = 3;

/// Central differences (x_{k+1} − x_{k−1})/2 of `x` (at least 2 samples), one-sided at the ends
/// (x₁ − x₀, x_{n−1} − x_{n−2}), as `numpy.gradient` with unit spacing.
fn central_difference(x: &[f64]) -> impl Iterator<Item = f64> + '_ {
    let n = x.len();
    (0..n).map(move |k| match k {
        0 => x[1] - x[0],
        k if k == n - 1 => x[n - 1] - x[n - 2],
        k => 0.5 * (x[k + 1] - x[k - 1]),
    })
}

/// Extremes and RMS of one channel over the analysis window of one passage.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindowStats {
    /// Largest sample.
    pub max: f64,
    /// Its time, s.
    pub t_of_max_s: f64,
    /// Smallest sample.
    pub min: f64,
    /// Its time, s.
    pub t_of_min_s: f64,
    /// Root mean square.
    pub rms: f64,
    /// Window duration, s.
    pub duration_s: f64,
}

impl WindowStats {
    /// Statistics of `x` sampled at `t_s` (equal lengths, at least 2 samples).
    pub fn of(t_s: &[f64], x: &[f64]) -> Result<Self> {
        if x.len() < 2 || t_s.len() != x.len() {
            return Err(Error::invalid(
                "analysis window",
                x.len(),
                "needs at least 2 samples and one time per sample",
            ));
        }
        let (mut imax, mut imin) = (0, 0);
        let mut ss = 0.0;
        for (i, &v) in x.iter().enumerate() {
            if v > x[imax] {
                imax = i;
            }
            if v < x[imin] {
                imin = i;
            }
            ss += v * v;
        }
        Ok(Self {
            max: x[imax],
            t_of_max_s: t_s[imax],
            min: x[imin],
            t_of_min_s: t_s[imin],
            rms: (ss / x.len() as f64).sqrt(),
            duration_s: t_s[t_s.len() - 1] - t_s[0],
        })
    }

    /// max |x|.
    pub fn absmax(&self) -> f64 {
        self.max.abs().max(self.min.abs())
    }
}

/// Ensemble sums of one channel: Welch sums, the summed record and its second moments, and
/// per-passage statistics.
///
/// The sums are one [`DyadicSum`] of the concatenation [x_r(t) | x_r(t)² | d_r(t)² | Welch(x_r)],
/// d_r the central difference of x_r (x_{k+1} − x_{k−1})/2, one-sided at the ends — the time-wise
/// ensemble μ(t), σ(t) and σ_ẋ(t) of the random part follow (analysis.md §9.5) — so runs over
/// disjoint realisation ranges merge bit-identically into the run over their union.
#[derive(Debug, Clone, PartialEq)]
pub struct EnsembleChannel {
    n_samples: usize,
    /// Σ_r [x_r | x_r² | d_r² | Welch(x_r)] over complete passages; failed ones cover their index
    /// only.
    sums: DyadicSum,
    /// (realisation, statistics) of complete passages, in realisation order.
    passages: Vec<(u64, WindowStats)>,
}

impl EnsembleChannel {
    /// An empty accumulator for records of `n_samples` and Welch estimates of `n_bins`.
    pub fn new(n_samples: usize, n_bins: usize) -> Self {
        Self {
            n_samples,
            sums: DyadicSum::new(Self::sums_width(n_samples, n_bins)),
            passages: Vec::new(),
        }
    }

    /// Width of the dyadic sums of records of `n_samples` and Welch estimates of `n_bins`.
    pub fn sums_width(n_samples: usize, n_bins: usize) -> usize {
        SERIES * n_samples + n_bins
    }

    /// Rebuilds an accumulator from stored sums and statistics (the inverse of
    /// [`sums`](Self::sums) and [`passages`](Self::passages)).
    pub fn from_parts(
        n_samples: usize,
        sums: DyadicSum,
        mut passages: Vec<(u64, WindowStats)>,
    ) -> Result<Self> {
        passages.sort_by_key(|p| p.0);
        if sums.width() < SERIES * n_samples || sums.n_contributed() != passages.len() as u64 {
            return Err(Error::invalid(
                "stored ensemble",
                format!(
                    "{} contributed passages, {} statistics rows",
                    sums.n_contributed(),
                    passages.len()
                ),
                "the sums and the per-passage rows must describe the same passages",
            ));
        }
        Ok(Self {
            n_samples,
            sums,
            passages,
        })
    }

    /// Adds one passage: its record `x` (analysis window), its Welch estimate and statistics.
    pub fn add(
        &mut self,
        realization: u64,
        x: &[f64],
        psd: &[f64],
        stats: WindowStats,
    ) -> Result<()> {
        let n = self.n_samples;
        if x.len() != n || n < 2 || psd.len() + SERIES * n != self.sums.width() {
            return Err(Error::Numerical(format!(
                "passage {realization}: {} samples / {} bins, the ensemble has {} / {}",
                x.len(),
                psd.len(),
                n,
                self.sums.width() - SERIES * n
            )));
        }
        let mut leaf = Vec::with_capacity(self.sums.width());
        leaf.extend_from_slice(x);
        leaf.extend(x.iter().map(|v| v * v));
        leaf.extend(central_difference(x).map(|d| d * d));
        leaf.extend_from_slice(psd);
        self.sums.add(realization, Some(&leaf))?;
        let at = self.passages.partition_point(|p| p.0 < realization);
        self.passages.insert(at, (realization, stats));
        Ok(())
    }

    /// Records that realisation `realization` ended early: it covers its index, adds nothing.
    pub fn add_failed(&mut self, realization: u64) -> Result<()> {
        self.sums.add(realization, None)
    }

    /// Adds the sums of an accumulator over a disjoint realisation range.
    pub fn merge(&mut self, other: &EnsembleChannel) -> Result<()> {
        if other.n_samples != self.n_samples {
            return Err(Error::invalid(
                "merged runs",
                "different windows",
                "runs merge only with the same analysis window and Welch settings",
            ));
        }
        self.sums.merge(&other.sums)?;
        self.passages.extend_from_slice(&other.passages);
        self.passages.sort_by_key(|p| p.0);
        Ok(())
    }

    /// The stored sums.
    pub fn sums(&self) -> &DyadicSum {
        &self.sums
    }

    /// Samples per record.
    pub fn n_samples(&self) -> usize {
        self.n_samples
    }

    /// Number of passages R.
    pub fn count(&self) -> usize {
        self.passages.len()
    }

    /// Per-passage statistics in realisation order.
    pub fn passages(&self) -> &[(u64, WindowStats)] {
        &self.passages
    }

    /// Ensemble mean record x̄(t).
    pub fn mean_series(&self) -> Vec<f64> {
        let r = self.count().max(1) as f64;
        let mut t = self.sums.total();
        t.truncate(self.n_samples);
        t.iter_mut().for_each(|s| *s /= r);
        t
    }

    /// Unbiased ensemble standard deviations of the random part at every sample, (σ(t), σ_ẋ(t)):
    /// σ² = (Σx² − (Σx)²/R)/(R − 1), and likewise for the central-difference derivative (whose
    /// ensemble sum is the difference of Σx), divided by the sample interval `dt_s`. Needs R ≥ 2.
    pub fn sigma_series(&self, dt_s: f64) -> Result<(Vec<f64>, Vec<f64>)> {
        let r = self.count();
        if r < 2 {
            return Err(Error::invalid(
                "realizations",
                r,
                "the ensemble standard deviation needs at least 2 passages",
            ));
        }
        let n = self.n_samples;
        let total = self.sums.total();
        let (sum, rest) = total.split_at(n);
        let (sum_sq, rest) = rest.split_at(n);
        let sum_d_sq = &rest[..n];
        let rf = r as f64;
        let var = |s: f64, s2: f64| ((s2 - s * s / rf) / (rf - 1.0)).max(0.0);
        let sigma = sum.iter().zip(sum_sq).map(|(&s, &s2)| var(s, s2).sqrt());
        let sigma_dot = central_difference(sum)
            .zip(sum_d_sq)
            .map(|(s, &s2)| var(s, s2).sqrt() / dt_s);
        Ok((sigma.collect(), sigma_dot.collect()))
    }

    /// Welch average of the total response, mean_r Welch(x_r).
    pub fn total_psd(&self) -> Vec<f64> {
        let r = self.count().max(1) as f64;
        self.sums.total()[SERIES * self.n_samples..]
            .iter()
            .map(|s| s / r)
            .collect()
    }

    /// Welch average of the random part (ensemble mean subtracted), unbiased:
    /// R/(R − 1) · [mean_r Welch(x_r) − Welch(x̄)]; needs R ≥ 2. `plan` and `fs` must be the ones
    /// the passages were estimated with.
    pub fn random_part_psd(&self, plan: &mut WelchPlan, fs: f64) -> Result<Vec<f64>> {
        let r = self.count();
        if r < 2 {
            return Err(Error::invalid(
                "realizations",
                r,
                "the random part needs at least 2 passages",
            ));
        }
        let mean_psd = plan.estimate(&self.mean_series(), fs)?.psd;
        let scale = r as f64 / (r as f64 - 1.0);
        Ok(self
            .total_psd()
            .iter()
            .zip(&mean_psd)
            .map(|(t, m)| (scale * (t - m)).max(0.0))
            .collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::{Average, Detrend, WelchConfig, Window};
    use crate::rng::realization_rng;
    use rand::RngExt;
    use rand_distr::StandardNormal;

    fn record(i: u64, n: usize) -> Vec<f64> {
        let mut rng = realization_rng(4, i).unwrap();
        // a deterministic line shared by all passages plus independent noise
        (0..n)
            .map(|k| (k as f64 * 0.07).sin() + rng.sample::<f64, _>(StandardNormal))
            .collect()
    }

    /// The streaming random-part PSD equals the direct estimate: subtract x̄ from every record,
    /// average their Welch estimates and scale by R/(R − 1).
    #[test]
    fn streaming_mean_subtraction_equals_direct() {
        let (n, r) = (4096, 12);
        let cfg = WelchConfig::new(
            n,
            256,
            0.5,
            None,
            Window::HannPeriodic,
            Detrend::Constant,
            Average::Mean,
        )
        .unwrap();
        let mut plan = WelchPlan::new(cfg);
        let t: Vec<f64> = (0..n).map(|k| k as f64 * 0.01).collect();
        let mut acc = EnsembleChannel::new(n, cfg.n_bins());
        let records: Vec<Vec<f64>> = (0..r).map(|i| record(i, n)).collect();
        for (i, x) in records.iter().enumerate() {
            let psd = plan.estimate(x, 100.0).unwrap().psd;
            acc.add(i as u64, x, &psd, WindowStats::of(&t, x).unwrap())
                .unwrap();
        }
        let streamed = acc.random_part_psd(&mut plan, 100.0).unwrap();
        let mean = acc.mean_series();
        let mut direct = vec![0.0; cfg.n_bins()];
        for x in &records {
            let d: Vec<f64> = x.iter().zip(&mean).map(|(a, b)| a - b).collect();
            let p = plan.estimate(&d, 100.0).unwrap().psd;
            direct
                .iter_mut()
                .zip(&p)
                .for_each(|(s, v)| *s += v / (r as f64 - 1.0));
        }
        let peak = direct.iter().cloned().fold(0.0, f64::max);
        for (a, b) in streamed.iter().zip(&direct) {
            assert!((a - b).abs() <= 1e-12 * peak, "{a} vs {b}");
        }
        // the shared line is gone from the random part but present in the total
        let k_line =
            (0.07 / (2.0 * std::f64::consts::PI) * 100.0 / (100.0 / 256.0)).round() as usize;
        assert!(acc.total_psd()[k_line] > 20.0 * streamed[k_line]);
    }

    /// σ(t) and σ_ẋ(t) from the streamed sums equal the direct sample standard deviations of the
    /// records and of their central differences at every sample.
    #[test]
    fn ensemble_sigma_series_equal_direct() {
        let (n, r, dt) = (300, 9, 0.01);
        let cfg = WelchConfig::new(
            n,
            64,
            0.5,
            None,
            Window::HannPeriodic,
            Detrend::Constant,
            Average::Mean,
        )
        .unwrap();
        let mut plan = WelchPlan::new(cfg);
        let t: Vec<f64> = (0..n).map(|k| k as f64 * dt).collect();
        let records: Vec<Vec<f64>> = (0..r).map(|i| record(i, n)).collect();
        let mut acc = EnsembleChannel::new(n, cfg.n_bins());
        for (i, x) in records.iter().enumerate() {
            let psd = plan.estimate(x, 1.0 / dt).unwrap().psd;
            acc.add(i as u64, x, &psd, WindowStats::of(&t, x).unwrap())
                .unwrap();
        }
        let (sigma, sigma_dot) = acc.sigma_series(dt).unwrap();
        let sd = |v: &[f64]| {
            let m = v.iter().sum::<f64>() / v.len() as f64;
            (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() as f64 - 1.0)).sqrt()
        };
        for k in [0, 1, 150, n - 1] {
            let xs: Vec<f64> = records.iter().map(|x| x[k]).collect();
            let ds: Vec<f64> = records
                .iter()
                .map(|x| {
                    let (a, b) = (k.saturating_sub(1), (k + 1).min(n - 1));
                    (x[b] - x[a]) / ((b - a) as f64 * dt)
                })
                .collect();
            assert!((sigma[k] - sd(&xs)).abs() < 1e-12, "σ at {k}");
            assert!(
                (sigma_dot[k] - sd(&ds)).abs() < 1e-9 * sd(&ds),
                "σ_ẋ at {k}"
            );
        }
        assert!(
            EnsembleChannel::new(n, cfg.n_bins())
                .sigma_series(dt)
                .is_err()
        );
    }

    /// Merging accumulators over [0, 5) and [5, 12) equals one accumulator over [0, 12).
    #[test]
    fn merge_equals_single_run() {
        let n = 1024;
        let cfg = WelchConfig::new(
            n,
            128,
            0.5,
            None,
            Window::HannPeriodic,
            Detrend::Constant,
            Average::Mean,
        )
        .unwrap();
        let mut plan = WelchPlan::new(cfg);
        let t: Vec<f64> = (0..n).map(|k| k as f64).collect();
        // realisation 7 ended early: it covers its index and adds nothing
        let run = |range: std::ops::Range<u64>, plan: &mut WelchPlan| {
            let mut acc = EnsembleChannel::new(n, cfg.n_bins());
            for i in range {
                if i == 7 {
                    acc.add_failed(i).unwrap();
                    continue;
                }
                let x = record(i, n);
                let psd = plan.estimate(&x, 1.0).unwrap().psd;
                acc.add(i, &x, &psd, WindowStats::of(&t, &x).unwrap())
                    .unwrap();
            }
            acc
        };
        let whole = run(0..12, &mut plan);
        let mut first = run(0..5, &mut plan);
        let second = run(5..12, &mut plan);
        first.merge(&second).unwrap();
        assert_eq!(first, whole, "bit-identical");
        assert_eq!(whole.count(), 11);
        let mut reversed = second.clone();
        reversed.merge(&run(0..5, &mut plan)).unwrap();
        assert_eq!(reversed, whole, "order of merging does not matter");
        assert!(
            second.clone().merge(&run(4..6, &mut plan)).is_err(),
            "ranges must be disjoint"
        );
        let back = EnsembleChannel::from_parts(n, whole.sums().clone(), whole.passages().to_vec());
        assert_eq!(back.unwrap(), whole);
        assert!(EnsembleChannel::from_parts(n, whole.sums().clone(), vec![]).is_err());
    }

    #[test]
    fn window_stats() {
        let t = [0.0, 0.5, 1.0, 1.5];
        let s = WindowStats::of(&t, &[1.0, -3.0, 2.0, 0.0]).unwrap();
        assert!(
            s.max > 1.99
                && s.t_of_max_s > 0.99
                && s.min < -2.99
                && s.t_of_min_s > 0.49
                && s.t_of_min_s < 0.51
        );
        assert!((s.absmax() - 3.0).abs() < 1e-15 && (s.rms - (14.0f64 / 4.0).sqrt()).abs() < 1e-15);
        assert!((s.duration_s - 1.5).abs() < 1e-15);
        assert!(WindowStats::of(&[0.0], &[1.0]).is_err());
    }
}
