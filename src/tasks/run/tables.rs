//! The output tables of `maglev run` and `maglev merge` (analysis.md §16), derived from the
//! per-speed reductions only — so a merged run writes exactly what the single run would.

use std::path::Path;

use super::reduce::{
    ChannelReduction, PassageStatus, SPERLING_BAND_HZ, SpeedResult, comfort_point,
};
use crate::analysis::ensemble::WindowStats;
use crate::analysis::extremes::{ExtremeFit, MIN_FIT_SAMPLES};
use crate::analysis::first_passage::vanmarcke_single;
use crate::analysis::intervals::{clopper_pearson, wilson};
use crate::analysis::moments::SpectralMoments;
use crate::analysis::welch::edof;
use crate::analysis::{PsdEstimate, WelchPlan};
use crate::error::Result;
use crate::output::parquet::{ColumnData, ColumnSpec};
use crate::output::{Metadata, RunInfo, TableWriter};
use crate::scenario::{AnalysisConfig, Barrier};
use crate::units::{m_s_to_km_h, psd_unit, unit};

const PER_ROW: &str = "per_row";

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
    fn metadata(&self, file_kind: &str) -> Metadata {
        let mut md = Metadata::for_run(file_kind, &self.info);
        for (k, v) in &self.extra {
            md.set(k, v.clone());
        }
        md
    }
}

/// Ensemble statistics of one channel, computed once for every table.
struct ChannelStats {
    /// Welch PSD of the random part (or the total if one passage completed).
    psd: Vec<f64>,
    /// Degrees of freedom of that average.
    edof: f64,
    mean_handling: &'static str,
    moments: SpectralMoments,
    /// Time mean of the ensemble mean record (the reference of the σ-levels).
    mean: f64,
}

impl ChannelStats {
    /// Random-part PSD with ν = (R − 1)·ν_Welch, moments over [first bin, 0.8·fs/2]
    /// (analysis.md §6 default for a white-noise-like upper limit).
    fn of(s: &SpeedResult, c: &ChannelReduction) -> Result<Self> {
        let (cfg, fs) = s.welch;
        let ens = &c.ensemble;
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
        let moments = SpectralMoments::from_estimate(&f, &psd, f[1], 0.8 * fs / 2.0);
        let m = ens.mean_series();
        Ok(Self {
            psd,
            edof,
            mean_handling,
            moments,
            mean: m.iter().sum::<f64>() / m.len() as f64,
        })
    }
}

/// Writes psd, maxima, exceedance, summary and comfort tables into `files` (in that order).
pub fn write_all(
    files: &[std::path::PathBuf; 5],
    results: &[SpeedResult],
    ctx: &RunContext,
    force: bool,
) -> Result<()> {
    let stats: Vec<Vec<ChannelStats>> = results
        .iter()
        .map(|s| s.channels.iter().map(|c| ChannelStats::of(s, c)).collect())
        .collect::<Result<_>>()?;
    write_psd(&files[0], results, &stats, ctx, force)?;
    write_maxima(&files[1], results, ctx, force)?;
    write_exceedance(&files[2], results, &stats, ctx, force)?;
    write_summary(&files[3], &summary_rows(results, &ctx.analysis), ctx, force)?;
    write_comfort(&files[4], results, ctx, force)
}

/// Mean of per-passage values with its Student-t interval at `confidence` (`None` bounds for
/// fewer than two values): (mean, low, high).
fn mean_interval(v: &[f64], confidence: f64) -> WithInterval {
    use statrs::distribution::{ContinuousCDF, StudentsT};
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    if v.len() < 2 {
        return (mean, None, None);
    }
    let sd = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    let t = StudentsT::new(0.0, 1.0, n - 1.0)
        .expect("n ≥ 2")
        .inverse_cdf(0.5 + confidence / 2.0);
    let h = t * sd / n.sqrt();
    (mean, Some(mean - h), Some(mean + h))
}

/// A value with an optional interval: (value, low, high).
type WithInterval = (f64, Option<f64>, Option<f64>);

/// Ensemble comfort of a comfort-point channel: (W_z, a_w) means with intervals.
type ComfortSummary = [WithInterval; 2];

fn comfort_summary(c: &ChannelReduction, confidence: f64) -> Option<ComfortSummary> {
    if c.comfort.is_empty() {
        return None;
    }
    let wz: Vec<f64> = c.comfort.iter().map(|p| p.1.sperling_wz).collect();
    let aw: Vec<f64> = c.comfort.iter().map(|p| p.1.iso_aw_m_s2).collect();
    Some([
        mean_interval(&wz, confidence),
        mean_interval(&aw, confidence),
    ])
}

/// Ride comfort at the carriage floor points (analysis.md §12, §16 `comfort`): one row per
/// passage, then the ensemble mean with its Student-t interval (realization = −1).
fn write_comfort(
    path: &Path,
    results: &[SpeedResult],
    ctx: &RunContext,
    force: bool,
) -> Result<()> {
    let confidence = ctx.analysis.confidence_level;
    let mut md = ctx.metadata("comfort");
    md.set_f64("confidence_level", Some(confidence))
        .set(
            "comfort_method",
            "per passage from the Welch PSD of the total response (no mean subtraction); \
             ensemble mean with a Student-t interval",
        )
        .set(
            "comfort_points",
            "centre: carriage CG; front/rear: floor over the outermost air springs, z + s*theta",
        );
    let cols = [
        ColumnSpec::f64("speed_km_h", unit::KM_PER_H),
        ColumnSpec::f64("speed_m_s", unit::M_PER_S),
        ColumnSpec::utf8("point"),
        ColumnSpec::utf8("channel"),
        ColumnSpec::utf8("direction"),
        ColumnSpec::i64("realization"),
        ColumnSpec::i64("n_realizations"),
        ColumnSpec::f64("sperling_wz", unit::ONE),
        ColumnSpec::f64_nullable("sperling_wz_ci_low", unit::ONE),
        ColumnSpec::f64_nullable("sperling_wz_ci_high", unit::ONE),
        ColumnSpec::f64("sperling_f1_hz", unit::HZ),
        ColumnSpec::f64("sperling_f2_hz", unit::HZ),
        ColumnSpec::utf8("iso_weighting"),
        ColumnSpec::f64("iso_aw_m_s2", unit::M_PER_S2),
        ColumnSpec::f64_nullable("iso_aw_ci_low", unit::M_PER_S2),
        ColumnSpec::f64_nullable("iso_aw_ci_high", unit::M_PER_S2),
    ];
    let (f1, f2) = SPERLING_BAND_HZ;
    let mut w = TableWriter::create(path, &cols, &md, force)?;
    for s in results {
        for c in &s.channels {
            let (Some(point), Some(ens)) = (comfort_point(&c.name), comfort_summary(c, confidence))
            else {
                continue;
            };
            let mut rows: Vec<(i64, ComfortSummary)> = c
                .comfort
                .iter()
                .map(|(i, ci)| {
                    (
                        *i as i64,
                        [(ci.sperling_wz, None, None), (ci.iso_aw_m_s2, None, None)],
                    )
                })
                .collect();
            rows.push((-1, ens));
            let n = rows.len();
            let col = |k: usize, f: fn(&WithInterval) -> Option<f64>| {
                ColumnData::F64Opt(rows.iter().map(|r| f(&r.1[k])).collect())
            };
            w.write(vec![
                ColumnData::F64(vec![m_s_to_km_h(s.speed_m_s); n]),
                ColumnData::F64(vec![s.speed_m_s; n]),
                ColumnData::Utf8(vec![point.to_string(); n]),
                ColumnData::Utf8(vec![c.name.clone(); n]),
                ColumnData::Utf8(vec!["vertical".into(); n]),
                ColumnData::I64(rows.iter().map(|r| r.0).collect()),
                ColumnData::I64(vec![c.comfort.len() as i64; n]),
                ColumnData::F64(rows.iter().map(|r| r.1[0].0).collect()),
                col(0, |v| v.1),
                col(0, |v| v.2),
                ColumnData::F64(vec![f1; n]),
                ColumnData::F64(vec![f2; n]),
                ColumnData::Utf8(vec!["Wk".into(); n]),
                ColumnData::F64(rows.iter().map(|r| r.1[1].0).collect()),
                col(1, |v| v.1),
                col(1, |v| v.2),
            ])?;
        }
    }
    w.finish()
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
    stats: &[Vec<ChannelStats>],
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
        ColumnSpec::i64("realization"),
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
        ColumnSpec::f64("psd", PER_ROW),
        ColumnSpec::f64("ci_lower", PER_ROW),
        ColumnSpec::f64("ci_upper", PER_ROW),
        ColumnSpec::f64("edof_bin", unit::ONE),
    ];
    let mut rows: Vec<Vec<ColumnData>> = Vec::new();
    for (s, st) in results.iter().zip(stats) {
        let (cfg, fs) = s.welch;
        for (c, cs) in s.channels.iter().zip(st) {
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
                num(m_s_to_km_h(s.speed_m_s)),
                num(s.speed_m_s),
                text(&c.name),
                ColumnData::I64(vec![-1; n]),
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
        ColumnSpec::f64_nullable("max", PER_ROW),
        ColumnSpec::f64_nullable("t_of_max_s", unit::S),
        ColumnSpec::f64_nullable("min", PER_ROW),
        ColumnSpec::f64_nullable("t_of_min_s", unit::S),
        ColumnSpec::f64_nullable("absmax", PER_ROW),
        ColumnSpec::f64_nullable("rms", PER_ROW),
        ColumnSpec::f64_nullable("window_duration_s", unit::S),
    ];
    let mut blocks = Vec::new();
    for s in results {
        for c in &s.channels {
            let passages = c.ensemble.passages();
            let rows: Vec<(u64, &PassageStatus, Option<WindowStats>)> = s
                .status
                .iter()
                .map(|(i, st)| {
                    let w = passages
                        .binary_search_by_key(i, |p| p.0)
                        .ok()
                        .map(|k| passages[k].1);
                    (*i, st, w)
                })
                .collect();
            let n = rows.len();
            let opt = |f: fn(&WindowStats) -> f64| {
                ColumnData::F64Opt(rows.iter().map(|r| r.2.as_ref().map(f)).collect())
            };
            blocks.push(vec![
                ColumnData::F64(vec![m_s_to_km_h(s.speed_m_s); n]),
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
            ]);
        }
    }
    write_rows(path, &cols, blocks, &md, force)
}

/// One exceedance level of one channel.
#[derive(Debug, Clone, Copy)]
struct Level {
    barrier: Barrier,
    threshold: f64,
    /// k for the default σ-levels; `None` for a scenario limit.
    level_sigma: Option<f64>,
}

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
/// two barriers b and −b are taken as independent (exact for Poisson).
fn gaussian_estimates(
    level: &Level,
    mu: f64,
    m: &SpectralMoments,
    duration_s: f64,
) -> (f64, f64, f64) {
    let (nu0, sigma, de) = (m.nu0_plus_hz(), m.sigma(), m.delta_e());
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

fn write_exceedance(
    path: &Path,
    results: &[SpeedResult],
    stats: &[Vec<ChannelStats>],
    ctx: &RunContext,
    force: bool,
) -> Result<()> {
    let a = &ctx.analysis;
    let confidence = a.confidence_level;
    let mut md = ctx.metadata("exceedance");
    md.set_f64("confidence_level", Some(confidence))
        .set("barrier", PER_ROW)
        .set("moment_method", "trapezoid")
        .set(
            "upcrossing_count_method",
            "sigma levels: counted on the grid mu0 + j*sigma0/20 (|j| <= 200) anchored on the \
             pilot realisations, interpolated log-linearly; limits: counted exactly; complete \
             passages only",
        )
        .set(
            "failed_passage_handling",
            "a passage that ended early counts as exceeding every level",
        );
    let cols = [
        ColumnSpec::f64("speed_km_h", unit::KM_PER_H),
        ColumnSpec::f64("speed_m_s", unit::M_PER_S),
        ColumnSpec::utf8("channel"),
        ColumnSpec::utf8("quantity_unit"),
        ColumnSpec::utf8("barrier"),
        ColumnSpec::utf8("level_source"),
        ColumnSpec::f64("threshold", PER_ROW),
        ColumnSpec::f64_nullable("level_sigma", unit::ONE),
        ColumnSpec::f64("duration_s", unit::S),
        ColumnSpec::i64("n_runs"),
        ColumnSpec::i64("k_exceed"),
        ColumnSpec::f64("p_mc", unit::ONE),
        ColumnSpec::f64("wilson_low", unit::ONE),
        ColumnSpec::f64("wilson_high", unit::ONE),
        ColumnSpec::f64("cp_low", unit::ONE),
        ColumnSpec::f64("cp_high", unit::ONE),
        ColumnSpec::f64_nullable("upcrossing_rate_counted_hz", unit::HZ),
        ColumnSpec::f64("upcrossing_rate_rice_hz", unit::HZ),
        ColumnSpec::f64("p_poisson", unit::ONE),
        ColumnSpec::f64("p_vanmarcke", unit::ONE),
        ColumnSpec::f64_nullable("p_gev", unit::ONE),
        ColumnSpec::f64_nullable("p_gev_low", unit::ONE),
        ColumnSpec::f64_nullable("p_gev_high", unit::ONE),
        ColumnSpec::f64("mean", PER_ROW),
        ColumnSpec::f64("sigma", PER_ROW),
        ColumnSpec::f64("nu0_plus_hz", unit::HZ),
        ColumnSpec::f64("q_vanmarcke", unit::ONE),
        ColumnSpec::f64("moment_f_low_hz", unit::HZ),
        ColumnSpec::f64("moment_f_high_hz", unit::HZ),
    ];
    let mut w = TableWriter::create(path, &cols, &md, force)?;
    for (s, st) in results.iter().zip(stats) {
        let failed = s.n_failed() as u64;
        for (c, cs) in s.channels.iter().zip(st) {
            let (mu, sigma) = (cs.mean, cs.moments.sigma());
            let passages = c.ensemble.passages();
            let duration = passages[0].1.duration_s;
            let n_runs = passages.len() as u64 + failed;
            let mut levels: Vec<Level> = a
                .levels_sigma
                .iter()
                .map(|&k| Level {
                    barrier: Barrier::Upper,
                    threshold: mu + k * sigma,
                    level_sigma: Some(k),
                })
                .collect();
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
            let mut fits: Vec<(Barrier, Option<ExtremeFit>)> = Vec::new();
            let mut rows: Vec<Vec<ColumnData>> = Vec::new();
            for level in &levels {
                let sample: Vec<f64> = passages
                    .iter()
                    .map(|p| statistic(level.barrier, &p.1))
                    .collect();
                let b = oriented_level(level.barrier, level.threshold);
                let k = sample.iter().filter(|&&x| x > b).count() as u64 + failed;
                let (wl, wh) = wilson(k, n_runs, confidence);
                let (cl, ch) = clopper_pearson(k, n_runs, confidence);
                let (rice, p_poisson, p_vanmarcke) =
                    gaussian_estimates(level, mu, &cs.moments, duration);
                if !fits.iter().any(|f| f.0 == level.barrier) {
                    let fit = (sample.len() >= MIN_FIT_SAMPLES)
                        .then(|| ExtremeFit::fit(&sample).ok())
                        .flatten();
                    fits.push((level.barrier, fit));
                }
                let fit = fits
                    .iter()
                    .find(|f| f.0 == level.barrier)
                    .and_then(|f| f.1.as_ref());
                let gev = fit.map(|f| f.exceedance_interval(b, confidence));
                rows.push(vec![
                    ColumnData::F64(vec![m_s_to_km_h(s.speed_m_s)]),
                    ColumnData::F64(vec![s.speed_m_s]),
                    ColumnData::Utf8(vec![c.name.clone()]),
                    ColumnData::Utf8(vec![c.unit.clone()]),
                    ColumnData::Utf8(vec![level.barrier.as_str().into()]),
                    ColumnData::Utf8(vec![
                        if level.level_sigma.is_some() {
                            "sigma_grid"
                        } else {
                            "limit"
                        }
                        .into(),
                    ]),
                    ColumnData::F64(vec![level.threshold]),
                    ColumnData::F64Opt(vec![level.level_sigma]),
                    ColumnData::F64(vec![duration]),
                    ColumnData::I64(vec![n_runs as i64]),
                    ColumnData::I64(vec![k as i64]),
                    ColumnData::F64(vec![k as f64 / n_runs as f64]),
                    ColumnData::F64(vec![wl]),
                    ColumnData::F64(vec![wh]),
                    ColumnData::F64(vec![cl]),
                    ColumnData::F64(vec![ch]),
                    ColumnData::F64Opt(vec![counted_rate_hz(c, level, duration)]),
                    ColumnData::F64(vec![rice]),
                    ColumnData::F64(vec![p_poisson]),
                    ColumnData::F64(vec![p_vanmarcke]),
                    ColumnData::F64Opt(vec![gev.map(|g| g.0)]),
                    ColumnData::F64Opt(vec![gev.map(|g| g.1)]),
                    ColumnData::F64Opt(vec![gev.map(|g| g.2)]),
                    ColumnData::F64(vec![mu]),
                    ColumnData::F64(vec![sigma]),
                    ColumnData::F64(vec![cs.moments.nu0_plus_hz()]),
                    ColumnData::F64(vec![cs.moments.q_vanmarcke()]),
                    ColumnData::F64(vec![cs.moments.f_low_hz]),
                    ColumnData::F64(vec![cs.moments.f_high_hz]),
                ]);
            }
            for r in rows {
                w.write(r)?;
            }
        }
    }
    w.finish()
}

/// One row of the summary: per speed and channel (analysis.md §16 `summary`).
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
    /// Mean and sample standard deviation of the passage maxima.
    pub mean_max: f64,
    /// Sample standard deviation of the passage maxima.
    pub std_max: f64,
    /// Design value: the GEV return level at `design_p_exceed`, or the empirical quantile.
    pub design_value: f64,
    /// `gev_return_level` or `empirical_quantile`.
    pub design_method: &'static str,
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
        for c in &s.channels {
            let mut maxima: Vec<f64> = c.ensemble.passages().iter().map(|p| p.1.max).collect();
            let r = maxima.len() as f64;
            let mean = maxima.iter().sum::<f64>() / r;
            let sd = (maxima.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (r - 1.0).max(1.0))
                .sqrt();
            let (design_value, design_method) = match (maxima.len() >= MIN_FIT_SAMPLES)
                .then(|| ExtremeFit::fit(&maxima).ok())
                .flatten()
            {
                Some(f) => (f.gev.return_level(a.design_p_exceed), "gev_return_level"),
                None => {
                    maxima.sort_by(f64::total_cmp);
                    let q = ((1.0 - a.design_p_exceed) * r).ceil() as usize;
                    (maxima[q.clamp(1, maxima.len()) - 1], "empirical_quantile")
                }
            };
            rows.push(SummaryRow {
                speed_m_s: s.speed_m_s,
                channel: c.name.clone(),
                unit: c.unit.clone(),
                n_ok: c.ensemble.count() as u64,
                n_failed: failed,
                p_failed: (failed as f64 / total as f64, fl, fh),
                mean_max: mean,
                std_max: sd,
                design_value,
                design_method,
                // comfort at the floor points: ensemble means of the per-passage indices
                comfort: comfort_summary(c, a.confidence_level).map(|m| (m[0].0, m[1].0)),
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
        ColumnSpec::f64("mean_max", PER_ROW),
        ColumnSpec::f64("std_max", PER_ROW),
        ColumnSpec::f64("design_value", PER_ROW),
        ColumnSpec::utf8("design_method"),
        ColumnSpec::f64("design_p_exceed", unit::ONE),
        ColumnSpec::f64_nullable("sperling_wz", unit::ONE),
        ColumnSpec::f64_nullable("iso_aw_m_s2", unit::M_PER_S2),
    ];
    let f = |g: fn(&SummaryRow) -> f64| ColumnData::F64(rows.iter().map(g).collect());
    let data = vec![
        f(|r| m_s_to_km_h(r.speed_m_s)),
        f(|r| r.speed_m_s),
        ColumnData::Utf8(rows.iter().map(|r| r.channel.clone()).collect()),
        ColumnData::Utf8(rows.iter().map(|r| r.unit.clone()).collect()),
        ColumnData::I64(rows.iter().map(|r| r.n_ok as i64).collect()),
        ColumnData::I64(rows.iter().map(|r| r.n_failed as i64).collect()),
        f(|r| r.p_failed.0),
        f(|r| r.p_failed.1),
        f(|r| r.p_failed.2),
        f(|r| r.mean_max),
        f(|r| r.std_max),
        f(|r| r.design_value),
        ColumnData::Utf8(rows.iter().map(|r| r.design_method.to_string()).collect()),
        ColumnData::F64(vec![p_design; rows.len()]),
        ColumnData::F64Opt(rows.iter().map(|r| r.comfort.map(|c| c.0)).collect()),
        ColumnData::F64Opt(rows.iter().map(|r| r.comfort.map(|c| c.1)).collect()),
    ];
    crate::output::parquet::write_table(path, &cols, data, &md, force)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::moments::SpectralMoments;

    /// Student-t interval: n = 4 values 1..4, t₀.₉₇₅(3) = 3.182446, half-width t·s/√n = 2.054260.
    #[test]
    fn mean_interval_is_student_t() {
        let (m, lo, hi) = mean_interval(&[1.0, 2.0, 3.0, 4.0], 0.95);
        let h = 3.182446 * (5.0f64 / 3.0).sqrt() / 2.0;
        assert!((m - 2.5).abs() < 1e-15);
        assert!((lo.unwrap() - (2.5 - h)).abs() < 1e-6 && (hi.unwrap() - (2.5 + h)).abs() < 1e-6);
        assert_eq!(mean_interval(&[1.0], 0.95), (1.0, None, None));
    }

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
}
