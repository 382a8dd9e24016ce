//! The output tables of `maglev run` and `maglev merge` (analysis.md §16), derived from the
//! per-speed reductions only — so a merged run writes exactly what the single run would. The
//! estimates come as rows from [`super::estimates`], [`super::exceedance`] and [`super::comfort`]
//! (the PSD and maxima rows from the reductions directly); this module only maps rows to
//! columns, each declared once with its unit ([`RowTable`]).

use std::path::{Path, PathBuf};

use super::comfort::{ComfortRow, comfort_rows};
use super::context::{ChannelStats, RunContext};
use super::estimates::{SummaryRow, summary_rows};
use super::exceedance::{ExceedanceRow, exceedance_rows};
use super::reduce::{ChannelReduction, ClampCount, PassageStatus, SPERLING_BAND_HZ, SpeedResult};
use crate::analysis::PsdEstimate;
use crate::analysis::ensemble::WindowStats;
use crate::error::Result;
use crate::output::{PER_ROW, PsdAxis, RowTable};
use crate::units::{psd_unit, speed_label_km_h, unit};

/// Where the tables of a run go.
#[derive(Debug, Clone, PartialEq)]
pub struct RunFiles {
    /// `psd.parquet`.
    pub psd: PathBuf,
    /// `maxima.parquet`.
    pub maxima: PathBuf,
    /// `exceedance.parquet`.
    pub exceedance: PathBuf,
    /// `summary.parquet`.
    pub summary: PathBuf,
    /// `comfort.parquet`.
    pub comfort: PathBuf,
}

impl RunFiles {
    /// The tables' paths given by `path_of(name)` for each table name of [`super::TABLES`].
    pub fn named(path_of: impl Fn(&str) -> PathBuf) -> Self {
        let [psd, maxima, exceedance, summary, comfort] =
            super::TABLES.map(|t| path_of(&format!("{t}.parquet")));
        Self {
            psd,
            maxima,
            exceedance,
            summary,
            comfort,
        }
    }
}

/// Writes the psd, maxima, exceedance, summary and comfort tables of `results`.
pub fn write_all(
    files: &RunFiles,
    results: &[SpeedResult],
    ctx: &RunContext,
    force: bool,
) -> Result<()> {
    let stats: Vec<Vec<Option<ChannelStats>>> = results
        .iter()
        .map(|s| s.channels.iter().map(|c| ChannelStats::of(s, c)).collect())
        .collect::<Result<_>>()?;
    write_psd(&files.psd, results, &stats, ctx, force)?;
    write_maxima(&files.maxima, results, ctx, force)?;
    write_exceedance(
        &files.exceedance,
        &exceedance_rows(results, &stats, &ctx.analysis),
        ctx,
        force,
    )?;
    write_summary(
        &files.summary,
        &summary_rows(results, &ctx.analysis),
        ctx,
        force,
    )?;
    write_comfort(
        &files.comfort,
        &comfort_rows(results, ctx.analysis.confidence_level),
        ctx,
        force,
    )
}

/// The two speed columns every run table starts with.
fn with_speed<'a, R>(get: impl Fn(&R) -> f64 + Copy + 'a) -> RowTable<'a, R> {
    RowTable::new()
        .f64("speed_km_h", unit::KM_PER_H, move |r| {
            speed_label_km_h(get(r))
        })
        .f64("speed_m_s", unit::M_PER_S, get)
}

/// The ensemble PSD of one channel at one speed with its χ² interval, and what its rows share
/// (computed once: the ENBW sums the window).
struct ChannelPsd<'a> {
    speed: &'a SpeedResult,
    channel: &'a ChannelReduction,
    stats: &'a ChannelStats,
    estimate: PsdEstimate,
    interval: (Vec<f64>, Vec<f64>),
    psd_unit: String,
    enbw_hz: f64,
}

/// One row of `psd.parquet`: frequency bin `k` of a channel's PSD.
type PsdBin<'a> = (&'a ChannelPsd<'a>, usize);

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
    md.set_psd_convention(PsdAxis::PerHz, "welch")
        .set_f64("fs_hz", Some(results[0].welch.1))
        .set_welch_shape(&cfg0)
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
    let mut channels = Vec::new();
    for (s, st) in results.iter().zip(stats) {
        let (config, fs) = s.welch;
        for (c, cs) in s.channels.iter().zip(st) {
            let Some(cs) = cs else { continue };
            let n_samples = c.ensemble.n_samples();
            let estimate = PsdEstimate {
                frequency: s.frequencies_hz(),
                psd: cs.psd.clone(),
                config,
                fs,
                n_segments: config.n_segments(n_samples),
                n_records: c.ensemble.count(),
                edof: Some(cs.edof),
            };
            let interval = estimate
                .confidence_intervals(confidence)
                .expect("mean averaging");
            channels.push(ChannelPsd {
                speed: s,
                channel: c,
                stats: cs,
                psd_unit: psd_unit(&c.unit, unit::HZ),
                enbw_hz: estimate.enbw(),
                estimate,
                interval,
            });
        }
    }
    let table = with_speed(|b: &PsdBin| b.0.speed.speed_m_s)
        .text("channel", |b| b.0.channel.name.clone())
        // an ensemble row belongs to no realisation
        .i64_opt("realization", |_| None)
        .text("quantity", |b| b.0.channel.name.clone())
        .text("quantity_unit", |b| b.0.channel.unit.clone())
        .text("psd_unit", |b| b.0.psd_unit.clone())
        .text("mean_handling", |b| b.0.stats.mean_handling.to_string())
        .i64("n_realizations", |b| b.0.channel.ensemble.count() as i64)
        .i64("n_samples", |b| b.0.channel.ensemble.n_samples() as i64)
        .i64("nperseg", |b| b.0.estimate.config.nperseg as i64)
        .i64("noverlap", |b| b.0.estimate.config.noverlap as i64)
        .i64("nfft", |b| b.0.estimate.config.nfft as i64)
        .i64("n_segments", |b| b.0.estimate.n_segments as i64)
        .f64("frequency_resolution", unit::HZ, |b| {
            b.0.estimate.resolution()
        })
        .f64("bin_spacing", unit::HZ, |b| b.0.estimate.bin_spacing())
        .f64("enbw", unit::HZ, |b| b.0.enbw_hz)
        .f64("edof", unit::ONE, |b| b.0.stats.edof)
        .f64("analysis_t_start_s", unit::S, |b| b.0.speed.window_start_s)
        .f64("frequency_hz", unit::HZ, |b| b.0.estimate.frequency[b.1])
        .per_row("psd", "psd_unit", |b| b.0.estimate.psd[b.1])
        .per_row("ci_lower", "psd_unit", |b| b.0.interval.0[b.1])
        .per_row("ci_upper", "psd_unit", |b| b.0.interval.1[b.1])
        .f64("edof_bin", unit::ONE, |b| {
            b.0.estimate.edof_bin(b.1).expect("mean")
        });
    let mut w = table.create(path, &md, force)?;
    for c in &channels {
        let bins: Vec<PsdBin> = (0..c.estimate.psd.len()).map(|k| (c, k)).collect();
        w.write(table.batch(&bins))?;
    }
    w.finish()
}

/// One row of `maxima.parquet`: a passage's window statistics of one channel (`None` for a
/// failed passage).
struct MaximumRow<'a> {
    speed_m_s: f64,
    channel: &'a ChannelReduction,
    realization: u64,
    status: &'a PassageStatus,
    window: Option<WindowStats>,
    clamps: Option<ClampCount>,
}

/// One row per passage and channel, in realisation order; a failed passage has null statistics.
fn write_maxima(path: &Path, results: &[SpeedResult], ctx: &RunContext, force: bool) -> Result<()> {
    let window = |get: fn(&WindowStats) -> f64| move |r: &MaximumRow| r.window.as_ref().map(get);
    let table = with_speed(|r: &MaximumRow| r.speed_m_s)
        .i64("realization", |r| r.realization as i64)
        .text("channel", |r| r.channel.name.clone())
        .text("quantity_unit", |r| r.channel.unit.clone())
        .text("status", |r| r.status.as_str().to_string())
        .text("status_detail", |r| r.status.detail().to_string())
        .f64_opt("contact_t_s", unit::S, |r| r.status.end().map(|e| e.t_s))
        .i64_opt("contact_magnet", |r| {
            r.status.end().map(|e| e.magnet as i64)
        })
        .f64_opt("contact_station_m", unit::M, |r| {
            r.status.end().map(|e| e.station_m)
        })
        .per_row_opt("max", "quantity_unit", window(|w| w.max))
        .f64_opt("t_of_max_s", unit::S, window(|w| w.t_of_max_s))
        .per_row_opt("min", "quantity_unit", window(|w| w.min))
        .f64_opt("t_of_min_s", unit::S, window(|w| w.t_of_min_s))
        .per_row_opt("absmax", "quantity_unit", window(WindowStats::absmax))
        .per_row_opt("rms", "quantity_unit", window(|w| w.rms))
        .f64_opt("window_duration_s", unit::S, window(|w| w.duration_s))
        .i64_opt("clamp_events", |r| r.clamps.map(|c| c.events as i64))
        .i64_opt("clamped_magnets", |r| r.clamps.map(|c| c.magnets as i64));
    let mut w = table.create(path, &ctx.metadata("maxima"), force)?;
    for s in results {
        for c in &s.channels {
            let passages = c.ensemble.passages();
            let rows: Vec<MaximumRow> = s
                .status
                .iter()
                .map(|(i, status)| MaximumRow {
                    speed_m_s: s.speed_m_s,
                    channel: c,
                    realization: *i,
                    status,
                    window: passages
                        .binary_search_by_key(i, |p| p.0)
                        .ok()
                        .map(|k| passages[k].1),
                    clamps: s
                        .clamps
                        .binary_search_by_key(i, |c| c.0)
                        .ok()
                        .map(|k| s.clamps[k].1),
                })
                .collect();
            w.write(table.batch(&rows))?;
        }
    }
    w.finish()
}

fn write_exceedance(
    path: &Path,
    rows: &[ExceedanceRow],
    ctx: &RunContext,
    force: bool,
) -> Result<()> {
    let confidence = ctx.analysis.confidence_level;
    let mut md = ctx.metadata("exceedance");
    md.set_f64("confidence_level", Some(confidence))
        .set("barrier", PER_ROW)
        .set("moment_method", "trapezoid")
        .set(
            "upcrossing_count_method",
            "sigma levels: counted on the grid mu0 + j*sigma0/20 (|j| <= 200) anchored on the \
             pilot realisations, interpolated log-linearly (null outside it); limits: counted \
             exactly; complete passages only",
        )
        .set(
            "lowpass",
            "acceleration channels: every statistic of the record after a zero-phase order-4 \
             Butterworth low-pass (analysis.md 1.1), cut-offs in analysis_json lowpass_hz",
        )
        .set(
            "sigma_levels",
            "k*sigma(t*) beyond the barrier-side extreme mu(t*) of the ensemble mean, sigma(t*) the \
             ensemble standard deviation of the random part at that instant",
        )
        .set(
            "failed_passage_handling",
            "p_mc counts a passage that ended early (contact, divergence) as exceeding every level: \
             the estimate for gap channels (a contact is the exceedance), an upper bound for the \
             others (failed_as_exceedance = false), whose estimate among completed passages is \
             p_mc_completed",
        )
        .set(
            "stationary_estimates",
            "upcrossing_rate_rice_stationary_hz, p_poisson_stationary, p_vanmarcke_stationary \
             assume a stationary Gaussian response with the window's time-mean and the random \
             part's spectral moments; for a passage (transient) they can be far off: trust \
             p_mc, then the *_nonstationary estimates",
        )
        .set(
            "nonstationary_estimates",
            "p_poisson_nonstationary, p_vanmarcke_nonstationary (analysis.md 9.5): Gaussian \
             crossing rates of the level from the ensemble mu(t), sigma(t), sigma_xdot(t) of the \
             window (exact Rice rate with the moving mean and sigma), integrated over the \
             window; Vanmarcke's bandwidth factor from the random part's stationary q; never \
             below max_t P(x(t) beyond the level)",
        );
    let table = with_speed(|r: &ExceedanceRow| r.speed_m_s)
        .text("channel", |r| r.channel.clone())
        .text("quantity_unit", |r| r.unit.clone())
        .text("barrier", |r| r.level.barrier.as_str().into())
        .text("level_source", |r| {
            if r.level.level_sigma.is_some() {
                "sigma_grid"
            } else {
                "limit"
            }
            .into()
        })
        .per_row("threshold", "quantity_unit", |r| r.level.threshold)
        .f64_opt("level_sigma", unit::ONE, |r| r.level.level_sigma)
        .f64("duration_s", unit::S, |r| r.duration_s)
        .i64("n_runs", |r| r.n_runs as i64)
        .i64("n_failed", |r| r.n_failed as i64)
        .i64("k_exceed", |r| r.k_exceed as i64)
        .f64("p_mc", unit::ONE, ExceedanceRow::p_mc)
        .f64("wilson_low", unit::ONE, |r| r.wilson.0)
        .f64("wilson_high", unit::ONE, |r| r.wilson.1)
        .f64("cp_low", unit::ONE, |r| r.clopper_pearson.0)
        .f64("cp_high", unit::ONE, |r| r.clopper_pearson.1)
        .bool("failed_as_exceedance", |r| r.failed_as_exceedance)
        .i64("n_completed", |r| r.n_completed as i64)
        .i64("k_exceed_completed", |r| r.k_exceed_completed as i64)
        .f64_opt("p_mc_completed", unit::ONE, |r| r.completed.map(|c| c.0))
        .f64_opt("wilson_low_completed", unit::ONE, |r| {
            r.completed.map(|c| c.1)
        })
        .f64_opt("wilson_high_completed", unit::ONE, |r| {
            r.completed.map(|c| c.2)
        })
        .f64_opt("upcrossing_rate_counted_hz", unit::HZ, |r| {
            r.counted_rate_hz
        })
        .f64("upcrossing_rate_rice_stationary_hz", unit::HZ, |r| {
            r.stationary.0
        })
        .f64("p_poisson_stationary", unit::ONE, |r| r.stationary.1)
        .f64("p_vanmarcke_stationary", unit::ONE, |r| r.stationary.2)
        .f64_opt("p_poisson_nonstationary", unit::ONE, |r| {
            r.nonstationary.map(|p| p.0)
        })
        .f64_opt("p_vanmarcke_nonstationary", unit::ONE, |r| {
            r.nonstationary.map(|p| p.1)
        })
        .f64_opt("p_gev", unit::ONE, |r| r.gev.map(|g| g.0))
        .f64_opt("p_gev_low", unit::ONE, |r| r.gev.map(|g| g.1))
        .f64_opt("p_gev_high", unit::ONE, |r| r.gev.map(|g| g.2))
        .text_opt("gev_note", |r| r.gev_note.clone())
        .per_row("mean", "quantity_unit", |r| r.mean)
        .per_row("sigma", "quantity_unit", |r| r.sigma)
        .f64_opt("nu0_plus_hz", unit::HZ, |r| r.nu0_plus_hz)
        .f64_opt("q_vanmarcke", unit::ONE, |r| r.q_vanmarcke)
        .f64("moment_f_low_hz", unit::HZ, |r| r.moment_band_hz.0)
        .f64("moment_f_high_hz", unit::HZ, |r| r.moment_band_hz.1);
    table.write(path, rows, &md, force)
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
    let table = with_speed(|r: &SummaryRow| r.speed_m_s)
        .text("channel", |r| r.channel.clone())
        .text("quantity_unit", |r| r.unit.clone())
        .i64("n_ok", |r| r.n_ok as i64)
        .i64("n_failed", |r| r.n_failed as i64)
        .f64("p_failed", unit::ONE, |r| r.p_failed.0)
        .f64("p_failed_low", unit::ONE, |r| r.p_failed.1)
        .f64("p_failed_high", unit::ONE, |r| r.p_failed.2)
        .text("barrier", |r| r.barrier.as_str().to_string())
        .per_row_opt("mean_extreme", "quantity_unit", |r| r.mean_extreme)
        .per_row_opt("std_extreme", "quantity_unit", |r| r.std_extreme)
        .per_row_opt("design_value", "quantity_unit", |r| r.design_value)
        .text("design_method", |r| r.design_method.to_string())
        .f64("design_p_exceed", unit::ONE, move |_| p_design)
        .i64("n_clamped_passages", |r| r.clamping.0 as i64)
        .f64("mean_clamp_events", unit::ONE, |r| r.clamping.1)
        .f64_opt("sperling_wz", unit::ONE, |r| r.comfort.map(|c| c.0))
        .f64_opt("iso_aw_m_s2", unit::M_PER_S2, |r| r.comfort.map(|c| c.1));
    table.write(path, rows, &md, force)
}

/// Ride comfort at the carriage floor points (analysis.md §12, §16 `comfort`): one row per
/// passage, then the ensemble mean with its Student-t interval (realization = null).
fn write_comfort(path: &Path, rows: &[ComfortRow], ctx: &RunContext, force: bool) -> Result<()> {
    let mut md = ctx.metadata("comfort");
    md.set_f64("confidence_level", Some(ctx.analysis.confidence_level))
        .set(
            "comfort_method",
            "per passage from the Welch PSD of the total response (no mean subtraction); \
             ensemble mean with a Student-t interval",
        )
        .set(
            "comfort_points",
            "centre: carriage CG; front/rear: floor over the outermost air springs, z + s*theta",
        );
    let (f1, f2) = SPERLING_BAND_HZ;
    let table = with_speed(|r: &ComfortRow| r.speed_m_s)
        .text("point", |r| r.point.clone())
        .text("channel", |r| r.channel.clone())
        .text("direction", |_| "vertical".into())
        .i64_opt("realization", |r| r.realization)
        .i64("n_realizations", |r| r.n_realizations as i64)
        .f64("sperling_wz", unit::ONE, |r| r.sperling_wz.0)
        .f64_opt("sperling_wz_ci_low", unit::ONE, |r| r.sperling_wz.1)
        .f64_opt("sperling_wz_ci_high", unit::ONE, |r| r.sperling_wz.2)
        .f64("sperling_f1_hz", unit::HZ, move |_| f1)
        .f64("sperling_f2_hz", unit::HZ, move |_| f2)
        .text("iso_weighting", |_| "Wk".into())
        .f64("iso_aw_m_s2", unit::M_PER_S2, |r| r.iso_aw_m_s2.0)
        .f64_opt("iso_aw_ci_low", unit::M_PER_S2, |r| r.iso_aw_m_s2.1)
        .f64_opt("iso_aw_ci_high", unit::M_PER_S2, |r| r.iso_aw_m_s2.2);
    table.write(path, rows, &md, force)
}
