//! Mergeable reductions of an ensemble of passages (analysis.md §1, §10–11).
//!
//! Each passage (realisation) of a channel is reduced to a few numbers (window extremes, RMS)
//! and two sums kept per channel: Σ_r Welch(x_r) and Σ_r x_r(t). Since detrend, window and FFT
//! are linear, the Welch average of the mean-subtracted records is
//! R/(R − 1) · [mean_r Welch(x_r) − Welch(x̄)], x̄ = (1/R) Σ_r x_r (analysis.md §1), so memory does
//! not grow with R. Adding passages in realisation order makes the sums independent of the
//! thread count; accumulators over disjoint realisation ranges merge by adding their sums.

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
#[derive(Debug, Clone, PartialEq)]
pub struct EnsembleChannel {
    /// Σ_r of the per-passage Welch estimates (mean over segments).
    psd_sum: Vec<f64>,
    /// Σ_r x_r(t) over the common analysis window.
    series_sum: Vec<f64>,
    /// (realisation, statistics), in realisation order.
    passages: Vec<(u64, WindowStats)>,
}

impl EnsembleChannel {
    /// An empty accumulator for records of `n_samples` and Welch estimates of `n_bins`.
    pub fn new(n_samples: usize, n_bins: usize) -> Self {
        Self {
            psd_sum: vec![0.0; n_bins],
            series_sum: vec![0.0; n_samples],
            passages: Vec::new(),
        }
    }

    /// Adds one passage: its record `x` (analysis window), its Welch estimate and statistics.
    /// Realisations must arrive in ascending order.
    pub fn add(
        &mut self,
        realization: u64,
        x: &[f64],
        psd: &[f64],
        stats: WindowStats,
    ) -> Result<()> {
        if x.len() != self.series_sum.len() || psd.len() != self.psd_sum.len() {
            return Err(Error::Numerical(format!(
                "passage {realization}: {} samples / {} bins, the ensemble has {} / {}",
                x.len(),
                psd.len(),
                self.series_sum.len(),
                self.psd_sum.len()
            )));
        }
        if self.passages.last().is_some_and(|(r, _)| *r >= realization) {
            return Err(Error::Numerical(format!(
                "passage {realization} added out of order"
            )));
        }
        self.series_sum.iter_mut().zip(x).for_each(|(s, v)| *s += v);
        self.psd_sum.iter_mut().zip(psd).for_each(|(s, v)| *s += v);
        self.passages.push((realization, stats));
        Ok(())
    }

    /// Adds the sums of an accumulator over a later, disjoint realisation range.
    pub fn merge(&mut self, later: &EnsembleChannel) -> Result<()> {
        if let (Some((a, _)), Some((b, _))) = (self.passages.last(), later.passages.first())
            && a >= b
        {
            return Err(Error::invalid(
                "realisation ranges",
                format!("{a} ≥ {b}"),
                "merged runs must cover disjoint, ascending ranges",
            ));
        }
        if later.series_sum.len() != self.series_sum.len()
            || later.psd_sum.len() != self.psd_sum.len()
        {
            return Err(Error::invalid(
                "merged runs",
                "different windows",
                "runs merge only with the same analysis window and Welch settings",
            ));
        }
        self.series_sum
            .iter_mut()
            .zip(&later.series_sum)
            .for_each(|(s, v)| *s += v);
        self.psd_sum
            .iter_mut()
            .zip(&later.psd_sum)
            .for_each(|(s, v)| *s += v);
        self.passages.extend_from_slice(&later.passages);
        Ok(())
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
        self.series_sum.iter().map(|s| s / r).collect()
    }

    /// Welch average of the total response, mean_r Welch(x_r).
    pub fn total_psd(&self) -> Vec<f64> {
        let r = self.count().max(1) as f64;
        self.psd_sum.iter().map(|s| s / r).collect()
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
        let run = |range: std::ops::Range<u64>, plan: &mut WelchPlan| {
            let mut acc = EnsembleChannel::new(n, cfg.n_bins());
            for i in range {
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
        assert_eq!(first.passages(), whole.passages());
        for (a, b) in first.total_psd().iter().zip(whole.total_psd()) {
            assert!((a - b).abs() <= 1e-12 * b.abs().max(1e-300));
        }
        assert!(
            second.clone().merge(&run(0..5, &mut plan)).is_err(),
            "ranges must ascend"
        );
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
