//! The estimates `maglev run` reports per speed and channel, as plain rows (unit-testable
//! without Parquet): the summary's passage counts, failure probability, extremes on the design
//! barrier and design value (analysis.md §10, §16 `summary`).

use super::reduce::SpeedResult;
use crate::analysis::extremes::{ExtremeFit, MIN_FIT_SAMPLES};
use crate::analysis::intervals::clopper_pearson;
use crate::scenario::{AnalysisConfig, Barrier};

/// One row of the summary: per speed and channel (analysis.md §16 `summary`), about the
/// channel's design barrier.
#[derive(Debug, Clone, PartialEq)]
pub struct SummaryRow {
    /// Speed, m/s.
    pub speed_m_s: f64,
    /// Channel and its unit.
    pub channel: String,
    /// Unit of the channel.
    pub unit: String,
    /// Complete and failed passages.
    pub n_ok: u64,
    /// Passages that ended early.
    pub n_failed: u64,
    /// Failure probability with its Clopper–Pearson interval.
    pub p_failed: (f64, f64, f64),
    /// The channel's design barrier (`[analysis.barriers]` or its physics).
    pub barrier: Barrier,
    /// Mean of the passage extremes on that barrier, signed: the maxima (upper), the minima
    /// (lower, e.g. a downward deflection is negative), the absolute maxima (abs); `None` without
    /// a complete passage.
    pub mean_extreme: Option<f64>,
    /// Sample standard deviation of those extremes (`None` with fewer than two).
    pub std_extreme: Option<f64>,
    /// Design value on the barrier, signed like the extremes: the level exceeded with probability
    /// `design_p_exceed` per passage (the GEV return level, or the empirical quantile); `None`
    /// without a complete passage.
    pub design_value: Option<f64>,
    /// `gev_return_level`, `empirical_quantile` or `none` (no complete passage).
    pub design_method: &'static str,
    /// Passages with current clamping, and the mean clamped magnet-steps per passage.
    pub clamping: (u64, f64),
    /// Ensemble Sperling W_z and ISO a_w at a comfort point.
    pub comfort: Option<(f64, f64)>,
}

/// The summary rows of `results`.
pub fn summary_rows(results: &[SpeedResult], a: &AnalysisConfig) -> Vec<SummaryRow> {
    let mut rows = Vec::new();
    for s in results {
        let failed = s.n_failed() as u64;
        let total = s.status.len() as u64;
        let (fl, fh) = clopper_pearson(failed, total, a.confidence_level);
        let clamped = s.clamps.iter().filter(|c| c.1.events > 0).count() as u64;
        let clamp_mean = s.clamps.iter().map(|c| c.1.events as f64).sum::<f64>()
            / (s.clamps.len().max(1)) as f64;
        for c in &s.channels {
            let barrier = a.barrier(&c.name);
            // the extreme on the barrier, oriented so that larger is worse
            let sign = if barrier == Barrier::Lower { -1.0 } else { 1.0 };
            let mut oriented: Vec<f64> = c
                .ensemble
                .passages()
                .iter()
                .map(|p| match barrier {
                    Barrier::Upper => p.1.max,
                    Barrier::Lower => -p.1.min,
                    Barrier::Abs => p.1.absmax(),
                })
                .collect();
            let r = oriented.len() as f64;
            let mean = (!oriented.is_empty()).then(|| oriented.iter().sum::<f64>() / r);
            let sd = mean.filter(|_| oriented.len() >= 2).map(|mean| {
                (oriented.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (r - 1.0)).sqrt()
            });
            let (design, design_method) = match (oriented.len() >= MIN_FIT_SAMPLES)
                .then(|| ExtremeFit::fit(&oriented).ok())
                .flatten()
            {
                Some(f) => (
                    Some(f.gev.return_level(a.design_p_exceed)),
                    "gev_return_level",
                ),
                None if oriented.is_empty() => (None, "none"),
                None => {
                    oriented.sort_by(f64::total_cmp);
                    let q = ((1.0 - a.design_p_exceed) * r).ceil() as usize;
                    (
                        Some(oriented[q.clamp(1, oriented.len()) - 1]),
                        "empirical_quantile",
                    )
                }
            };
            rows.push(SummaryRow {
                speed_m_s: s.speed_m_s,
                channel: c.name.clone(),
                unit: c.unit.clone(),
                n_ok: c.ensemble.count() as u64,
                n_failed: failed,
                p_failed: (failed as f64 / total as f64, fl, fh),
                barrier,
                mean_extreme: mean.map(|m| sign * m),
                std_extreme: sd,
                design_value: design.map(|d| sign * d),
                design_method,
                clamping: (clamped, clamp_mean),
                // comfort at the floor points: ensemble means of the per-passage indices
                comfort: super::comfort::comfort_summary(c, a.confidence_level)
                    .map(|m| (m[0].0, m[1].0)),
            });
        }
    }
    rows
}
