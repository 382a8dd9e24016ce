//! What every table of a run shares: the run's identity and analysis settings
//! ([`RunContext`]), and the ensemble statistics of each channel computed once for all tables
//! ([`ChannelStats`]).

use super::reduce::{ChannelReduction, SpeedResult};
use crate::analysis::WelchPlan;
use crate::analysis::first_passage::NonStationaryGaussian;
use crate::analysis::moments::SpectralMoments;
use crate::analysis::welch::edof;
use crate::error::Result;
use crate::output::{Metadata, RunInfo};
use crate::scenario::AnalysisConfig;

/// What every output file of a run says about the run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunContext {
    /// Scenario identity, seed and realisation count.
    pub info: RunInfo,
    /// Resolved analysis settings (channels listed).
    pub analysis: AnalysisConfig,
    /// Further metadata (realisation ranges, spectrum note), the same in every file.
    pub extra: Vec<(String, String)>,
}

impl RunContext {
    pub(super) fn metadata(&self, file_kind: &str) -> Metadata {
        let mut md = Metadata::for_run(file_kind, &self.info);
        for (k, v) in &self.extra {
            md.set(k, v.clone());
        }
        // analysis.md §1.1: the acceleration channels' zero-phase low-pass
        md.set(
            "lowpass_hz",
            serde_json::to_string(&self.analysis.lowpass_hz).expect("serialisable"),
        )
        .set("lowpass_order", "4");
        md
    }
}

/// Ensemble statistics of one channel, computed once for every table.
pub(super) struct ChannelStats {
    /// Welch PSD of the random part (or the total if one passage completed).
    pub(super) psd: Vec<f64>,
    /// Degrees of freedom of that average.
    pub(super) edof: f64,
    pub(super) mean_handling: &'static str,
    pub(super) moments: SpectralMoments,
    /// Time mean of the ensemble mean record (the stationary estimates' mean).
    pub(super) mean: f64,
    /// Ensemble μ(t), σ(t), σ_ẋ(t) of the window (analysis.md §9.5); `None` with fewer than two
    /// complete passages.
    pub(super) nonstationary: Option<NonStationaryGaussian>,
    /// Ensemble mean record μ(t).
    pub(super) mean_series: Vec<f64>,
    /// Ensemble standard deviation σ(t) of the random part (empty with fewer than 2 passages).
    pub(super) sigma_series: Vec<f64>,
}

impl ChannelStats {
    /// Random-part PSD with ν = (R − 1)·ν_Welch, moments over [first bin, 0.8·fs/2]
    /// (analysis.md §6 default for a white-noise-like upper limit); `None` where no passage
    /// completed (the speed then has summary and maxima rows only).
    pub(super) fn of(s: &SpeedResult, c: &ChannelReduction) -> Result<Option<Self>> {
        let (cfg, fs) = s.welch;
        let ens = &c.ensemble;
        if ens.count() == 0 {
            return Ok(None);
        }
        let nu = edof(&cfg, cfg.n_segments(ens.n_samples()));
        let r = ens.count() as f64;
        let (psd, edof, mean_handling) = if ens.count() >= 2 {
            (
                ens.random_part_psd(&mut WelchPlan::new(cfg), fs)?,
                (r - 1.0) * nu,
                "ensemble_mean_subtracted",
            )
        } else {
            (ens.total_psd(), r * nu, "none")
        };
        let f = s.frequencies_hz();
        let mut moments = SpectralMoments::from_estimate(&f, &psd, f[1], 0.8 * fs / 2.0);
        let m = ens.mean_series();
        let (nonstationary, sigma_series) = if ens.count() >= 2 {
            let (sigma, sigma_dot) = ens.sigma_series(1.0 / fs)?;
            // the stationary-equivalent level: the time average of the ensemble variance σ²(t)
            // over the window (the Welch taper misweights a transient; its shape is kept)
            let variance = sigma.iter().map(|s| s * s).sum::<f64>() / sigma.len().max(1) as f64;
            moments = moments.at_variance(variance);
            let g = NonStationaryGaussian::new(1.0 / fs, m.clone(), sigma.clone(), sigma_dot)?;
            (Some(g), sigma)
        } else {
            (None, Vec::new())
        };
        Ok(Some(Self {
            psd,
            edof,
            mean_handling,
            moments,
            mean: m.iter().sum::<f64>() / m.len() as f64,
            nonstationary,
            mean_series: m,
            sigma_series,
        }))
    }
}
