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

/// Ensemble sums of one channel: Welch sums, the summed record, and per-passage statistics.
///
/// The two sums are one [`DyadicSum`] of the concatenation [x_r(t) | Welch(x_r)], so runs over
/// disjoint realisation ranges merge bit-identically into the run over their union.
#[derive(Debug, Clone, PartialEq)]
pub struct EnsembleChannel {
    n_samples: usize,
    /// Σ_r [x_r(t) | Welch(x_r)] over complete passages; failed ones cover their index only.
    sums: DyadicSum,
    /// (realisation, statistics) of complete passages, in realisation order.
    passages: Vec<(u64, WindowStats)>,
}

impl EnsembleChannel {
    /// An empty accumulator for records of `n_samples` and Welch estimates of `n_bins`.
    pub fn new(n_samples: usize, n_bins: usize) -> Self {
        Self {
            n_samples,
            sums: DyadicSum::new(n_samples + n_bins),
            passages: Vec::new(),
        }
    }

    /// Rebuilds an accumulator from stored sums and statistics (the inverse of
    /// [`sums`](Self::sums) and [`passages`](Self::passages)).
    pub fn from_parts(
        n_samples: usize,
        sums: DyadicSum,
        mut passages: Vec<(u64, WindowStats)>,
    ) -> Result<Self> {
        passages.sort_by_key(|p| p.0);
        if sums.width() < n_samples || sums.n_contributed() != passages.len() as u64 {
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
        if x.len() != self.n_samples || psd.len() + x.len() != self.sums.width() {
            return Err(Error::Numerical(format!(
                "passage {realization}: {} samples / {} bins, the ensemble has {} / {}",
                x.len(),
                psd.len(),
                self.n_samples,
                self.sums.width() - self.n_samples
            )));
        }
        let mut leaf = Vec::with_capacity(self.sums.width());
        leaf.extend_from_slice(x);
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

    /// Welch average of the total response, mean_r Welch(x_r).
    pub fn total_psd(&self) -> Vec<f64> {
        let r = self.count().max(1) as f64;
        self.sums.total()[self.n_samples..]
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
