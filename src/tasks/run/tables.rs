//! The output tables of `maglev run` and `maglev merge` (analysis.md §16), derived from the
//! per-speed reductions only — so a merged run writes exactly what the single run would: psd,
//! maxima and summary here (the summary's rows from [`super::estimates`]), exceedance and comfort
//! in their modules, all from the shared [`super::context`].

use std::path::{Path, PathBuf};

use super::context::{ChannelStats, PER_ROW, RunContext};
use super::estimates::{SummaryRow, summary_rows};
use super::reduce::{ClampCount, PassageStatus, SpeedResult};
use crate::analysis::PsdEstimate;
use crate::analysis::ensemble::WindowStats;
use crate::error::Result;
use crate::output::parquet::{ColumnData, ColumnSpec};
use crate::output::{Metadata, TableWriter};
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
    super::exceedance::write_exceedance(&files.exceedance, results, &stats, ctx, force)?;
    write_summary(
        &files.summary,
        &summary_rows(results, &ctx.analysis),
        ctx,
        force,
    )?;
    super::comfort::write_comfort(&files.comfort, results, ctx, force)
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
