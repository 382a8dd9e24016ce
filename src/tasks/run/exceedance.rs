//! The rows of `exceedance.parquet` (written by `tables`): per speed, channel and level, the
//! Monte Carlo exceedance probability with its intervals beside the counted and Rice crossing
//! rates and the Poisson, Vanmarcke and GEV estimates (analysis.md §7, §9–11).

use rayon::prelude::*;

use super::context::ChannelStats;
use super::reduce::{ChannelReduction, SpeedResult};
use crate::analysis::ensemble::WindowStats;
use crate::analysis::extremes::{ExtremeFit, MIN_FIT_SAMPLES};
use crate::analysis::first_passage::vanmarcke_single;
use crate::analysis::intervals::{clopper_pearson, wilson};
use crate::analysis::moments::SpectralMoments;
use crate::scenario::{AnalysisConfig, Barrier};
use crate::tasks::passage_levels::{Level, nonstationary_estimates, sigma_levels};

/// The window statistic a barrier is about: max (upper), −min (lower), |x|max (abs), so that
/// "exceeds" is always "statistic > level" with level b, −b, b.
fn statistic(barrier: Barrier, w: &WindowStats) -> f64 {
    match barrier {
        Barrier::Upper => w.max,
        Barrier::Lower => -w.min,
        Barrier::Abs => w.absmax(),
    }
}

fn oriented_level(barrier: Barrier, b: f64) -> f64 {
    if barrier == Barrier::Lower { -b } else { b }
}

/// Counted crossing rate [Hz] of a level: up-crossings of b (upper), down-crossings of b
/// (lower), both out of [−b, b] (abs); the σ-levels interpolate the pilot grid, the limits are
/// counted exactly. `None` if a σ-level falls outside the grid.
fn counted_rate_hz(c: &ChannelReduction, level: &Level, duration_s: f64) -> Option<f64> {
    let counter = if level.level_sigma.is_some() {
        &c.grid
    } else {
        &c.limits
    };
    let b = level.threshold;
    let count = match level.barrier {
        Barrier::Upper => counter.interpolated(b, true)?,
        Barrier::Lower => counter.interpolated(b, false)?,
        Barrier::Abs => counter.interpolated(b, true)? + counter.interpolated(-b, false)?,
    };
    let records = counter.records();
    (records > 0).then(|| count / (records as f64 * duration_s))
}

/// Rice rate and first-passage estimates of a level for a stationary Gaussian response of mean
/// μ and the given moments (analysis.md §7, §9): `(ν_rice, p_poisson, p_vanmarcke)`. For abs the
/// two barriers b and −b are taken as independent (exact for Poisson). A channel without a random
/// part (σ = 0, e.g. the guideway under moving forces, which do not feel the irregularity) is the
/// deterministic limit: no crossings, and the level is exceeded exactly when the mean reaches it.
fn gaussian_estimates(
    level: &Level,
    mu: f64,
    m: &SpectralMoments,
    duration_s: f64,
) -> (f64, f64, f64) {
    let (nu0, sigma, de) = (m.nu0_plus_hz(), m.sigma(), m.delta_e());
    if !(sigma > 0.0 && nu0.is_finite()) {
        let b = level.threshold;
        let reached = match level.barrier {
            Barrier::Upper => mu >= b,
            Barrier::Lower => mu <= b,
            Barrier::Abs => mu.abs() >= b,
        };
        let p = if reached { 1.0 } else { 0.0 };
        return (0.0, p, p);
    }
    let rice = |r: f64| nu0 * (-r * r / 2.0).exp();
    // a level at or below the mean is exceeded almost surely
    let vanmarcke = |r: f64| {
        if r > 0.0 {
            vanmarcke_single(nu0, duration_s, r, de)
        } else {
            1.0
        }
    };
    let b = level.threshold;
    let rs: Vec<f64> = match level.barrier {
        Barrier::Upper => vec![(b - mu) / sigma],
        Barrier::Lower => vec![(mu - b) / sigma],
        Barrier::Abs => vec![(b - mu) / sigma, (b + mu) / sigma],
    };
    let nu: f64 = rs.iter().map(|&r| rice(r)).sum();
    let survive: f64 = rs.iter().map(|&r| 1.0 - vanmarcke(r)).product();
    (nu, -(-nu * duration_s).exp_m1(), 1.0 - survive)
}

/// Vanmarcke's δ_e of the stationary moments; 1 (broadband: Vanmarcke = Poisson) where it is
/// undefined because the channel has no random part.
fn delta_e_or_broadband(m: &SpectralMoments) -> f64 {
    Some(m.delta_e()).filter(|d| d.is_finite()).unwrap_or(1.0)
}

/// Whether a failed passage (magnet contact, divergence) exceeds every level of `channel`: for
/// the gap channels a contact is the exceedance itself; for the others the record after the end
/// is unknown (censored), so counting it gives an upper bound.
pub(super) fn failure_exceeds(channel: &str) -> bool {
    channel.contains("gap")
}

/// One row of `exceedance.parquet`: a level of a channel at a speed, with the Monte Carlo
/// estimate of its exceedance probability per passage, its intervals and the Gaussian and GEV
/// estimates beside it (analysis.md §7, §9–11).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ExceedanceRow {
    /// Speed, m/s.
    pub speed_m_s: f64,
    /// Channel name.
    pub channel: String,
    /// Unit of the channel.
    pub unit: String,
    /// The level: barrier, threshold, and its σ multiple for a σ-grid level (`None`: a limit).
    pub level: Level,
    /// Analysis-window duration, s.
    pub duration_s: f64,
    /// Passages run (completed + failed).
    pub n_runs: u64,
    /// Passages that ended early.
    pub n_failed: u64,
    /// Passages exceeding the level (failed ones counted as exceeding).
    pub k_exceed: u64,
    /// Wilson interval of k/n.
    pub wilson: (f64, f64),
    /// Clopper–Pearson interval of k/n.
    pub clopper_pearson: (f64, f64),
    /// Whether a failed passage is the exceedance itself ([`failure_exceeds`]).
    pub failed_as_exceedance: bool,
    /// Completed passages.
    pub n_completed: u64,
    /// Completed passages exceeding the level.
    pub k_exceed_completed: u64,
    /// Estimate among completed passages with its Wilson interval (`None` without any).
    pub completed: Option<(f64, f64, f64)>,
    /// Counted crossing rate, Hz (`None` outside the pilot grid).
    pub counted_rate_hz: Option<f64>,
    /// Stationary Gaussian estimates: (Rice rate [Hz], Poisson, Vanmarcke).
    pub stationary: (f64, f64, f64),
    /// Non-stationary Gaussian estimates: (Poisson, Vanmarcke).
    pub nonstationary: Option<(f64, f64)>,
    /// GEV exceedance probability with its profile-likelihood interval.
    pub gev: Option<(f64, f64, f64)>,
    /// Why there is no GEV estimate.
    pub gev_note: Option<String>,
    /// Window time-mean of the channel.
    pub mean: f64,
    /// Standard deviation of the random part.
    pub sigma: f64,
    /// Mean up-crossing rate of the random part, Hz (`None` without a random part).
    pub nu0_plus_hz: Option<f64>,
    /// Vanmarcke's bandwidth q (`None` without a random part).
    pub q_vanmarcke: Option<f64>,
    /// Band of the spectral moments, Hz.
    pub moment_band_hz: (f64, f64),
}

impl ExceedanceRow {
    /// Monte Carlo estimate k/n of the exceedance probability per passage.
    pub fn p_mc(&self) -> f64 {
        self.k_exceed as f64 / self.n_runs as f64
    }
}

/// The exceedance rows of every speed and channel with statistics, in speed, channel, level order
/// whatever the thread count (one job per speed and channel: the GEV fits and profile-likelihood
/// intervals dominate).
pub(super) fn exceedance_rows(
    results: &[SpeedResult],
    stats: &[Vec<Option<ChannelStats>>],
    a: &AnalysisConfig,
) -> Vec<ExceedanceRow> {
    let jobs: Vec<(&SpeedResult, &ChannelReduction, &ChannelStats)> = results
        .iter()
        .zip(stats)
        .flat_map(|(s, st)| {
            s.channels
                .iter()
                .zip(st)
                .filter_map(move |(c, cs)| cs.as_ref().map(|cs| (s, c, cs)))
        })
        .collect();
    let per_channel: Vec<Vec<ExceedanceRow>> = jobs
        .par_iter()
        .map(|&(s, c, cs)| channel_rows(s, c, cs, a))
        .collect();
    per_channel.into_iter().flatten().collect()
}

/// The GEV fit of a barrier statistic, or why there is none.
fn gev_fit(sample: &[f64]) -> std::result::Result<ExtremeFit, String> {
    if sample.len() < MIN_FIT_SAMPLES {
        return Err(format!(
            "no GEV fit: {} complete passages, at least {MIN_FIT_SAMPLES} needed",
            sample.len()
        ));
    }
    ExtremeFit::fit(sample).map_err(|e| format!("no GEV fit: {e}"))
}

/// The exceedance rows of channel `c` at speed `s`: the σ-levels on the channel's design
/// barrier, then the channel's limits; one GEV/Gumbel fit per barrier.
fn channel_rows(
    s: &SpeedResult,
    c: &ChannelReduction,
    cs: &ChannelStats,
    a: &AnalysisConfig,
) -> Vec<ExceedanceRow> {
    let confidence = a.confidence_level;
    let failed = s.n_failed() as u64;
    let failure_counts = failure_exceeds(&c.name);
    let (mu, sigma) = (cs.mean, cs.moments.sigma());
    let passages = c.ensemble.passages();
    let duration = passages[0].1.duration_s;
    let n_completed = passages.len() as u64;
    let n_runs = n_completed + failed;
    let mut levels = sigma_levels(
        a.barrier(&c.name),
        &a.levels_sigma,
        &cs.mean_series,
        &cs.sigma_series,
        cs.moments.sigma(),
    );
    levels.extend(
        a.limits
            .iter()
            .filter(|l| l.channel == c.name)
            .map(|l| Level {
                barrier: l.barrier,
                threshold: l.threshold,
                level_sigma: None,
            }),
    );
    let mut fits: Vec<(Barrier, std::result::Result<ExtremeFit, String>)> = Vec::new();
    let mut rows = Vec::new();
    for level in &levels {
        let sample: Vec<f64> = passages
            .iter()
            .map(|p| statistic(level.barrier, &p.1))
            .collect();
        let b = oriented_level(level.barrier, level.threshold);
        let k_completed = sample.iter().filter(|&&x| x > b).count() as u64;
        let k = k_completed + failed;
        let (wl, wh) = wilson(k, n_runs, confidence);
        let (cl, ch) = clopper_pearson(k, n_runs, confidence);
        let completed = (n_completed > 0).then(|| {
            let (l, h) = wilson(k_completed, n_completed, confidence);
            (k_completed as f64 / n_completed as f64, l, h)
        });
        let (rice, p_poisson, p_vanmarcke) = gaussian_estimates(level, mu, &cs.moments, duration);
        let nonstationary = cs
            .nonstationary
            .as_ref()
            .map(|g| nonstationary_estimates(level, g, delta_e_or_broadband(&cs.moments)));
        if !fits.iter().any(|f| f.0 == level.barrier) {
            fits.push((level.barrier, gev_fit(&sample)));
        }
        let fit = &fits
            .iter()
            .find(|f| f.0 == level.barrier)
            .expect("fitted above")
            .1;
        let gev = fit
            .as_ref()
            .ok()
            .map(|f| f.exceedance_interval(b, confidence));
        let gev_note = fit.as_ref().err().cloned();
        rows.push(ExceedanceRow {
            speed_m_s: s.speed_m_s,
            channel: c.name.clone(),
            unit: c.unit.clone(),
            level: *level,
            duration_s: duration,
            n_runs,
            n_failed: failed,
            k_exceed: k,
            wilson: (wl, wh),
            clopper_pearson: (cl, ch),
            failed_as_exceedance: failure_counts,
            n_completed,
            k_exceed_completed: k_completed,
            completed,
            counted_rate_hz: counted_rate_hz(c, level, duration),
            stationary: (rice, p_poisson, p_vanmarcke),
            nonstationary,
            gev,
            gev_note,
            mean: mu,
            sigma,
            // undefined (null) for a channel without a random part
            nu0_plus_hz: Some(cs.moments.nu0_plus_hz()).filter(|v| v.is_finite()),
            q_vanmarcke: Some(cs.moments.q_vanmarcke()).filter(|v| v.is_finite()),
            moment_band_hz: (cs.moments.f_low_hz, cs.moments.f_high_hz),
        });
    }
    rows
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rice/Poisson for the three barriers against the closed forms, zero-mean unit σ, ν0 = 1 Hz.
    #[test]
    fn gaussian_estimates_per_barrier() {
        // flat one-sided PSD on [0.5, 1.5] Hz with m0 = 1: ν0 = √(m2/m0)
        let m = SpectralMoments::from_density(|_| 1.0, 0.5, 1.5);
        let nu0 = m.nu0_plus_hz();
        let t = 10.0;
        let at = |barrier, b| Level {
            barrier,
            threshold: b,
            level_sigma: None,
        };
        let (up, pu, _) = gaussian_estimates(&at(Barrier::Upper, 2.0), 0.0, &m, t);
        let (lo, pl, _) = gaussian_estimates(&at(Barrier::Lower, -2.0), 0.0, &m, t);
        let (ab, pa, va) = gaussian_estimates(&at(Barrier::Abs, 2.0), 0.0, &m, t);
        let rice = nu0 * (-2.0f64).exp();
        assert!((up - rice).abs() < 1e-15 && (lo - rice).abs() < 1e-15);
        assert!((ab - 2.0 * rice).abs() < 1e-15);
        assert!((pu - (1.0 - (-rice * t).exp())).abs() < 1e-15 && (pl - pu).abs() < 1e-15);
        assert!((pa - (1.0 - (-2.0 * rice * t).exp())).abs() < 1e-15);
        assert!(va < pa, "clumping lowers the Vanmarcke estimate");
        // with a mean, abs is asymmetric: the nearer barrier dominates
        let (ab_shift, _, _) = gaussian_estimates(&at(Barrier::Abs, 2.0), 1.0, &m, t);
        assert!((ab_shift - nu0 * ((-0.5f64).exp() + (-4.5f64).exp())).abs() < 1e-15);
    }

    /// The rows are plain values, checked here without Parquet against a direct count: 40
    /// passages of a sinusoid of amplitude 1 + i/40, a limit at 1.5 exceeded by those with
    /// amplitude > 1.5 (exactly 19), p_mc = k/n inside its Wilson and Clopper–Pearson intervals.
    #[test]
    fn limit_rows_count_the_passages_beyond_the_limit() {
        use crate::coupled::PassageResult;
        use crate::scenario::Limit;
        let n = 40;
        let passages: Vec<PassageResult> = (0..n)
            .map(|i| crate::tasks::run::reduce::sine_passage("x_m", "m", 1.0 + i as f64 / n as f64))
            .collect();
        let analysis = AnalysisConfig {
            channels: Some(vec!["x_m".into()]),
            limits: vec![Limit {
                channel: "x_m".into(),
                barrier: Barrier::Upper,
                threshold: 1.5,
            }],
            psd_resolution_hz: 0.5,
            ..AnalysisConfig::default()
        };
        let s = SpeedResult::of_passages(&analysis, &passages, 0..n);
        let stats = vec![vec![ChannelStats::of(&s, &s.channels[0]).unwrap()]];
        let rows = exceedance_rows(std::slice::from_ref(&s), &stats, &analysis);
        let limit: Vec<&ExceedanceRow> = rows
            .iter()
            .filter(|r| r.level.level_sigma.is_none())
            .collect();
        assert_eq!(limit.len(), 1);
        let r = limit[0];
        let beyond = passages
            .iter()
            .filter(|p| p.data[0].iter().copied().fold(f64::MIN, f64::max) > 1.5)
            .count() as u64;
        assert_eq!(beyond, 19);
        assert_eq!((r.k_exceed, r.n_runs, r.n_failed), (beyond, n, 0));
        let p = r.p_mc();
        assert!(r.wilson.0 < p && p < r.wilson.1, "{:?}", r.wilson);
        assert!(r.clopper_pearson.0 < p && p < r.clopper_pearson.1);
        assert_eq!(r.completed.map(|c| c.0), Some(p));
        // the σ-levels are there too, one per configured k, on the channel's design barrier
        assert_eq!(rows.len() - 1, analysis.levels_sigma.len());
    }
}
