//! The output tables of `maglev run` and `maglev merge` (analysis.md §16), derived from the
//! per-speed reductions only — so a merged run writes exactly what the single run would: psd,
//! maxima and summary here, exceedance and comfort in their modules.

use std::path::Path;

use super::reduce::{ChannelReduction, ClampCount, PassageStatus, SpeedResult};
use crate::analysis::ensemble::WindowStats;
use crate::analysis::extremes::{ExtremeFit, MIN_FIT_SAMPLES};
use crate::analysis::first_passage::NonStationaryGaussian;
use crate::analysis::intervals::clopper_pearson;
use crate::analysis::moments::SpectralMoments;
use crate::analysis::welch::edof;
use crate::analysis::{PsdEstimate, WelchPlan};
use crate::error::Result;
use crate::output::parquet::{ColumnData, ColumnSpec};
use crate::output::{Metadata, RunInfo, TableWriter};
use crate::scenario::{AnalysisConfig, Barrier};
use crate::units::{psd_unit, speed_label_km_h, unit};

pub(super) const PER_ROW: &str = "per_row";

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
    fn of(s: &SpeedResult, c: &ChannelReduction) -> Result<Option<Self>> {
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

/// Writes psd, maxima, exceedance, summary and comfort tables into `files` (in that order).
pub fn write_all(
    files: &[std::path::PathBuf; 5],
    results: &[SpeedResult],
    ctx: &RunContext,
    force: bool,
) -> Result<()> {
    let stats: Vec<Vec<Option<ChannelStats>>> = results
        .iter()
        .map(|s| s.channels.iter().map(|c| ChannelStats::of(s, c)).collect())
        .collect::<Result<_>>()?;
    write_psd(&files[0], results, &stats, ctx, force)?;
    write_maxima(&files[1], results, ctx, force)?;
    super::exceedance::write_exceedance(&files[2], results, &stats, ctx, force)?;
    write_summary(&files[3], &summary_rows(results, &ctx.analysis), ctx, force)?;
    super::comfort::write_comfort(&files[4], results, ctx, force)
}

/// Writes row blocks (each a full set of columns) as one table.
fn write_rows(
    path: &Path,
    cols: &[ColumnSpec],
    blocks: Vec<Vec<ColumnData>>,
    md: &Metadata,
    force: bool,
) -> Result<()> {
    let mut w = TableWriter::create(path, cols, md, force)?;
    for b in blocks {
        w.write(b)?;
    }
    w.finish()
}

fn write_psd(
    path: &Path,
    results: &[SpeedResult],
    stats: &[Vec<Option<ChannelStats>>],
    ctx: &RunContext,
    force: bool,
) -> Result<()> {
    let confidence = ctx.analysis.confidence_level;
    let mut md = ctx.metadata("psd");
    md.fill_missing_psd_keys();
    let cfg0 = results[0].welch.0;
    md.set("psd_convention", "one-sided, per Hz")
        .set("frequency_unit", unit::HZ)
        .set("frequency_column", "frequency_hz")
        .set("estimator", "welch")
        .set("scaling", "density")
        .set_f64("fs_hz", Some(results[0].welch.1))
        .set("window", cfg0.window.as_str())
        .set("detrend", cfg0.detrend.as_str())
        .set("average", cfg0.average.as_str())
        .set_f64("overlap_fraction", Some(0.5))
        .set("edof_method", "welch1967_overlap_corrected")
        .set_f64("confidence_level", Some(confidence));
    for k in [
        "speed_m_s",
        "quantity",
        "quantity_unit",
        "psd_unit",
        "n_samples",
        "nperseg",
        "noverlap",
        "nfft",
        "n_segments",
        "frequency_resolution",
        "bin_spacing",
        "enbw",
        "edof",
        "mean_handling",
        "analysis_t_start_s",
    ] {
        md.set(k, PER_ROW);
    }
    let cols = [
        ColumnSpec::f64("speed_km_h", unit::KM_PER_H),
        ColumnSpec::f64("speed_m_s", unit::M_PER_S),
        ColumnSpec::utf8("channel"),
        ColumnSpec::i64("realization").nullable(),
        ColumnSpec::utf8("quantity"),
        ColumnSpec::utf8("quantity_unit"),
        ColumnSpec::utf8("psd_unit"),
        ColumnSpec::utf8("mean_handling"),
        ColumnSpec::i64("n_realizations"),
        ColumnSpec::i64("n_samples"),
        ColumnSpec::i64("nperseg"),
        ColumnSpec::i64("noverlap"),
        ColumnSpec::i64("nfft"),
        ColumnSpec::i64("n_segments"),
        ColumnSpec::f64("frequency_resolution", unit::HZ),
        ColumnSpec::f64("bin_spacing", unit::HZ),
        ColumnSpec::f64("enbw", unit::HZ),
        ColumnSpec::f64("edof", unit::ONE),
        ColumnSpec::f64("analysis_t_start_s", unit::S),
        ColumnSpec::f64("frequency_hz", unit::HZ),
        ColumnSpec::f64("psd", PER_ROW).unit_in("psd_unit"),
        ColumnSpec::f64("ci_lower", PER_ROW).unit_in("psd_unit"),
        ColumnSpec::f64("ci_upper", PER_ROW).unit_in("psd_unit"),
        ColumnSpec::f64("edof_bin", unit::ONE),
    ];
    let mut rows: Vec<Vec<ColumnData>> = Vec::new();
    for (s, st) in results.iter().zip(stats) {
        let (cfg, fs) = s.welch;
        for (c, cs) in s.channels.iter().zip(st) {
            let Some(cs) = cs else { continue };
            let n = cs.psd.len();
            let n_samples = c.ensemble.n_samples();
            let est = PsdEstimate {
                frequency: s.frequencies_hz(),
                psd: cs.psd.clone(),
                config: cfg,
                fs,
                n_segments: cfg.n_segments(n_samples),
                n_records: c.ensemble.count(),
                edof: Some(cs.edof),
            };
            let (lo, hi) = est
                .confidence_intervals(confidence)
                .expect("mean averaging");
            let text = |v: &str| ColumnData::Utf8(vec![v.to_string(); n]);
            let num = |v: f64| ColumnData::F64(vec![v; n]);
            let int = |v: usize| ColumnData::I64(vec![v as i64; n]);
            rows.push(vec![
                num(speed_label_km_h(s.speed_m_s)),
                num(s.speed_m_s),
                text(&c.name),
                // an ensemble row belongs to no realisation
                ColumnData::I64Opt(vec![None; n]),
                text(&c.name),
                text(&c.unit),
                text(&psd_unit(&c.unit, unit::HZ)),
                text(cs.mean_handling),
                int(c.ensemble.count()),
                int(n_samples),
                int(cfg.nperseg),
                int(cfg.noverlap),
                int(cfg.nfft),
                int(est.n_segments),
                num(est.resolution()),
                num(est.bin_spacing()),
                num(est.enbw()),
                num(cs.edof),
                num(s.window_start_s),
                ColumnData::F64(est.frequency.clone()),
                ColumnData::F64(est.psd.clone()),
                ColumnData::F64(lo),
                ColumnData::F64(hi),
                ColumnData::F64((0..n).map(|k| est.edof_bin(k).expect("mean")).collect()),
            ]);
        }
    }
    write_rows(path, &cols, rows, &md, force)
}

/// One row per passage and channel, in realisation order; a failed passage has null statistics.
fn write_maxima(path: &Path, results: &[SpeedResult], ctx: &RunContext, force: bool) -> Result<()> {
    let md = ctx.metadata("maxima");
    let cols = [
        ColumnSpec::f64("speed_km_h", unit::KM_PER_H),
        ColumnSpec::f64("speed_m_s", unit::M_PER_S),
        ColumnSpec::i64("realization"),
        ColumnSpec::utf8("channel"),
        ColumnSpec::utf8("quantity_unit"),
        ColumnSpec::utf8("status"),
        ColumnSpec::utf8("status_detail"),
        ColumnSpec::f64_nullable("contact_t_s", unit::S),
        ColumnSpec::i64("contact_magnet").nullable(),
        ColumnSpec::f64_nullable("contact_station_m", unit::M),
        ColumnSpec::f64_nullable("max", PER_ROW).unit_in("quantity_unit"),
        ColumnSpec::f64_nullable("t_of_max_s", unit::S),
        ColumnSpec::f64_nullable("min", PER_ROW).unit_in("quantity_unit"),
        ColumnSpec::f64_nullable("t_of_min_s", unit::S),
        ColumnSpec::f64_nullable("absmax", PER_ROW).unit_in("quantity_unit"),
        ColumnSpec::f64_nullable("rms", PER_ROW).unit_in("quantity_unit"),
        ColumnSpec::f64_nullable("window_duration_s", unit::S),
        ColumnSpec::i64("clamp_events").nullable(),
        ColumnSpec::i64("clamped_magnets").nullable(),
    ];
    let mut blocks = Vec::new();
    for s in results {
        for c in &s.channels {
            let passages = c.ensemble.passages();
            let rows: Vec<(u64, &PassageStatus, Option<WindowStats>, Option<ClampCount>)> = s
                .status
                .iter()
                .map(|(i, st)| {
                    let w = passages
                        .binary_search_by_key(i, |p| p.0)
                        .ok()
                        .map(|k| passages[k].1);
                    let clamps = s
                        .clamps
                        .binary_search_by_key(i, |c| c.0)
                        .ok()
                        .map(|k| s.clamps[k].1);
                    (*i, st, w, clamps)
                })
                .collect();
            let n = rows.len();
            let opt = |f: fn(&WindowStats) -> f64| {
                ColumnData::F64Opt(rows.iter().map(|r| r.2.as_ref().map(f)).collect())
            };
            blocks.push(vec![
                ColumnData::F64(vec![speed_label_km_h(s.speed_m_s); n]),
                ColumnData::F64(vec![s.speed_m_s; n]),
                ColumnData::I64(rows.iter().map(|r| r.0 as i64).collect()),
                ColumnData::Utf8(vec![c.name.clone(); n]),
                ColumnData::Utf8(vec![c.unit.clone(); n]),
                ColumnData::Utf8(rows.iter().map(|r| r.1.as_str().to_string()).collect()),
                ColumnData::Utf8(rows.iter().map(|r| r.1.detail().to_string()).collect()),
                ColumnData::F64Opt(rows.iter().map(|r| r.1.end().map(|e| e.t_s)).collect()),
                ColumnData::I64Opt(
                    rows.iter()
                        .map(|r| r.1.end().map(|e| e.magnet as i64))
                        .collect(),
                ),
                ColumnData::F64Opt(
                    rows.iter()
                        .map(|r| r.1.end().map(|e| e.station_m))
                        .collect(),
                ),
                opt(|w| w.max),
                opt(|w| w.t_of_max_s),
                opt(|w| w.min),
                opt(|w| w.t_of_min_s),
                opt(|w| w.absmax()),
                opt(|w| w.rms),
                opt(|w| w.duration_s),
                ColumnData::I64Opt(rows.iter().map(|r| r.3.map(|c| c.events as i64)).collect()),
                ColumnData::I64Opt(rows.iter().map(|r| r.3.map(|c| c.magnets as i64)).collect()),
            ]);
        }
    }
    write_rows(path, &cols, blocks, &md, force)
}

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

fn write_summary(path: &Path, rows: &[SummaryRow], ctx: &RunContext, force: bool) -> Result<()> {
    let p_design = ctx.analysis.design_p_exceed;
    let mut md = ctx.metadata("summary");
    md.set_f64("design_p_exceed", Some(p_design))
        .set_f64("confidence_level", Some(ctx.analysis.confidence_level))
        .set("sperling_band_hz", "0.5..30")
        .set(
            "barrier_convention",
            "each channel on its design barrier (z up): span deflections and absolute gaps \
             lower (minima, negative downward), forces and currents upper (maxima), everything \
             else abs (|x| maxima); [analysis.barriers] overrides; mean_extreme and design_value \
             are signed values of the channel in quantity_unit",
        )
        .set(
            "clamping",
            "n_clamped_passages: complete passages in which a magnet current clamped (at 0 A or \
             I_max); mean_clamp_events: clamped magnet-steps per complete passage",
        )
        .set(
            "comfort_method",
            "ensemble mean of per-passage indices (see comfort.parquet)",
        );
    let cols = [
        ColumnSpec::f64("speed_km_h", unit::KM_PER_H),
        ColumnSpec::f64("speed_m_s", unit::M_PER_S),
        ColumnSpec::utf8("channel"),
        ColumnSpec::utf8("quantity_unit"),
        ColumnSpec::i64("n_ok"),
        ColumnSpec::i64("n_failed"),
        ColumnSpec::f64("p_failed", unit::ONE),
        ColumnSpec::f64("p_failed_low", unit::ONE),
        ColumnSpec::f64("p_failed_high", unit::ONE),
        ColumnSpec::utf8("barrier"),
        ColumnSpec::f64_nullable("mean_extreme", PER_ROW).unit_in("quantity_unit"),
        ColumnSpec::f64_nullable("std_extreme", PER_ROW).unit_in("quantity_unit"),
        ColumnSpec::f64_nullable("design_value", PER_ROW).unit_in("quantity_unit"),
        ColumnSpec::utf8("design_method"),
        ColumnSpec::f64("design_p_exceed", unit::ONE),
        ColumnSpec::i64("n_clamped_passages"),
        ColumnSpec::f64("mean_clamp_events", unit::ONE),
        ColumnSpec::f64_nullable("sperling_wz", unit::ONE),
        ColumnSpec::f64_nullable("iso_aw_m_s2", unit::M_PER_S2),
    ];
    let f = |g: fn(&SummaryRow) -> f64| ColumnData::F64(rows.iter().map(g).collect());
    let opt = |g: fn(&SummaryRow) -> Option<f64>| ColumnData::F64Opt(rows.iter().map(g).collect());
    let data = vec![
        f(|r| speed_label_km_h(r.speed_m_s)),
        f(|r| r.speed_m_s),
        ColumnData::Utf8(rows.iter().map(|r| r.channel.clone()).collect()),
        ColumnData::Utf8(rows.iter().map(|r| r.unit.clone()).collect()),
        ColumnData::I64(rows.iter().map(|r| r.n_ok as i64).collect()),
        ColumnData::I64(rows.iter().map(|r| r.n_failed as i64).collect()),
        f(|r| r.p_failed.0),
        f(|r| r.p_failed.1),
        f(|r| r.p_failed.2),
        ColumnData::Utf8(
            rows.iter()
                .map(|r| r.barrier.as_str().to_string())
                .collect(),
        ),
        opt(|r| r.mean_extreme),
        opt(|r| r.std_extreme),
        opt(|r| r.design_value),
        ColumnData::Utf8(rows.iter().map(|r| r.design_method.to_string()).collect()),
        ColumnData::F64(vec![p_design; rows.len()]),
        ColumnData::I64(rows.iter().map(|r| r.clamping.0 as i64).collect()),
        f(|r| r.clamping.1),
        ColumnData::F64Opt(rows.iter().map(|r| r.comfort.map(|c| c.0)).collect()),
        ColumnData::F64Opt(rows.iter().map(|r| r.comfort.map(|c| c.1)).collect()),
    ];
    crate::output::parquet::write_table(path, &cols, data, &md, force)
}
