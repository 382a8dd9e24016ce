//! `maglev run`: Monte Carlo over random guideways — N passages per speed, each over a fresh
//! irregularity realisation, streamed into mergeable reductions (analysis.md §1, §10–11, §16).
//!
//! Realisation i of seed S draws its profile (and any mass excitation) from
//! `realization_rng(S, i)` at every speed (common random numbers). Passages run in parallel in
//! chunks and are reduced in realisation order, so every output is identical for any thread
//! count. A passage that ends in magnet contact or divergence is recorded with its status and
//! counted, never dropped; PSDs use complete passages only.

use std::path::{Path, PathBuf};

use rayon::prelude::*;
use serde::Serialize;

use super::Progress;
use super::simulate::PreparedPassage;
use crate::analysis::ensemble::{EnsembleChannel, WindowStats};
use crate::analysis::extremes::{ExtremeFit, MIN_FIT_SAMPLES};
use crate::analysis::first_passage::{poisson_single, vanmarcke_single};
use crate::analysis::intervals::{clopper_pearson, wilson};
use crate::analysis::moments::SpectralMoments;
use crate::analysis::{WelchConfig, WelchPlan};
use crate::coupled::PassageResult;
use crate::error::{Error, Result};
use crate::output::parquet::{ColumnData, ColumnSpec, check_output_path};
use crate::output::{Metadata, RunInfo};
use crate::scenario::Scenario;
use crate::spectra::Catalogue;
use crate::units::{m_s_to_km_h, psd_unit, unit};

/// The bundled default scenario, embedded so that `maglev run` works from any folder.
pub const DEFAULT_SCENARIO: &str = include_str!("../../scenarios/lowspeed-tongji-5span.toml");
/// Its name as a path in messages.
pub const DEFAULT_SCENARIO_PATH: &str = "bundled:scenarios/lowspeed-tongji-5span.toml";

/// Standardised levels k·σ (above the ensemble mean) of the default exceedance grid.
const LEVELS_SIGMA: [f64; 9] = [1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0, 4.5, 5.0];
/// Passages simulated together before being reduced (bounds memory).
const CHUNK: usize = 8;
/// Exceedance probability of the design value (analysis.md §16 `design_p_exceed`).
const DESIGN_P_EXCEED: f64 = 0.05;
const CONFIDENCE: f64 = 0.95;

/// A `maglev run` request.
#[derive(Debug, Clone, PartialEq)]
pub struct RunRequest {
    /// Scenario file; `None` runs the bundled default.
    pub scenario: Option<PathBuf>,
    /// Passages per speed N.
    pub realizations: u64,
    /// First realisation index K (the run covers [K, K + N)).
    pub first_realization: u64,
    /// Seed of the realisation family.
    pub seed: u64,
    /// Output folder.
    pub out_dir: PathBuf,
    /// Overwrite existing outputs.
    pub force: bool,
}

/// How a passage ended.
#[derive(Debug, Clone, PartialEq)]
pub enum PassageStatus {
    /// Completed.
    Ok,
    /// Ended early in magnet contact (gap ≤ 0), with the model's message.
    Contact(String),
    /// Ended early with a non-finite state, with the model's message.
    Diverged(String),
}

impl PassageStatus {
    fn as_str(&self) -> &'static str {
        match self {
            PassageStatus::Ok => "ok",
            PassageStatus::Contact(_) => "contact",
            PassageStatus::Diverged(_) => "diverged",
        }
    }
}

/// The reductions of one speed.
#[derive(Debug, Clone)]
pub struct SpeedResult {
    /// Speed, m/s.
    pub speed_m_s: f64,
    /// Analysed channels (name, unit) and their ensembles.
    pub channels: Vec<(String, &'static str, EnsembleChannel)>,
    /// Status of every passage, in realisation order.
    pub status: Vec<(u64, PassageStatus)>,
    /// Welch configuration and sampling rate of the window.
    pub welch: (WelchConfig, f64),
    /// Window start, s (after the rearmost magnet has left the lead-in taper).
    pub window_start_s: f64,
}

/// Result of a run.
#[derive(Debug, Clone)]
pub struct RunReport {
    /// Scenario name.
    pub scenario_name: String,
    /// Per speed.
    pub speeds: Vec<SpeedResult>,
    /// Files written.
    pub files: Vec<PathBuf>,
}

#[derive(Serialize)]
struct Resolved<'a> {
    scenario: &'a Scenario,
    channels: &'a [String],
    levels_sigma: &'a [f64],
    design_p_exceed: f64,
    confidence_level: f64,
}

/// Channels analysed by default: the middle span's mid-span displacement and acceleration, the
/// carriage displacement and acceleration, and the leading magnet's gap deviation and force —
/// those of them the scenario's vehicle has.
fn default_channels(scenario: &Scenario, available: &[String]) -> Vec<String> {
    let mid = scenario.guideway.spans.div_ceil(2);
    [
        format!("span{mid}_mid_disp_m"),
        format!("span{mid}_mid_accel_m_s2"),
        "car_disp_m".into(),
        "car_accel_m_s2".into(),
        "magnet1_gap_dev_m".into(),
        "magnet1_force_n".into(),
    ]
    .into_iter()
    .filter(|c| available.contains(c))
    .collect()
}

/// One passage of realisation `i` at `speed_m_s` (the same set-up as `maglev simulate
/// --irregularity-seed S --realization i`).
fn passage(
    scenario: &Scenario,
    catalogue: &Catalogue,
    seed: u64,
    i: u64,
    speed_m_s: f64,
) -> Result<PassageResult> {
    if scenario.irregularity.is_none() {
        return Err(Error::bad_file(
            &scenario.path,
            "irregularity",
            "maglev run needs an [irregularity] section (the random input)",
        ));
    }
    PreparedPassage::new(scenario, catalogue, speed_m_s, Some((seed, i)))?.run()
}

fn classify(e: Error) -> Result<PassageStatus> {
    match e {
        Error::Numerical(m) if m.contains("contact") => Ok(PassageStatus::Contact(m)),
        Error::Numerical(m) => Ok(PassageStatus::Diverged(m)),
        other => Err(other),
    }
}

impl RunRequest {
    /// Runs every speed of the scenario and writes the outputs.
    pub fn run(&self, catalogue: &Catalogue, progress: &dyn Progress) -> Result<RunReport> {
        let scenario = match &self.scenario {
            Some(p) => Scenario::load(p)?,
            None => Scenario::parse(DEFAULT_SCENARIO, Path::new(DEFAULT_SCENARIO_PATH))?,
        };
        if self.realizations < 2 {
            return Err(Error::invalid(
                "--realizations",
                self.realizations,
                "a Monte Carlo run needs at least 2 passages per speed",
            ));
        }
        let files: Vec<PathBuf> = ["psd", "maxima", "exceedance", "summary"]
            .iter()
            .map(|f| self.out_dir.join(format!("{f}.parquet")))
            .collect();
        std::fs::create_dir_all(&self.out_dir).map_err(|e| Error::io(&self.out_dir, e))?;
        for f in &files {
            check_output_path(f, self.force)?;
        }
        let speeds = scenario.simulation.speeds_m_s.clone();
        progress.start(self.realizations * speeds.len() as u64);
        let mut results = Vec::new();
        for &v in &speeds {
            results.push(self.run_speed(&scenario, catalogue, v, progress)?);
        }
        progress.finish();
        let channels: Vec<String> = results[0].channels.iter().map(|c| c.0.clone()).collect();
        let resolved = Resolved {
            scenario: &scenario,
            channels: &channels,
            levels_sigma: &LEVELS_SIGMA,
            design_p_exceed: DESIGN_P_EXCEED,
            confidence_level: CONFIDENCE,
        };
        let info = RunInfo::new(
            &scenario.name,
            &resolved,
            Some(self.seed),
            self.realizations,
        );
        let extra = |md: &mut Metadata| {
            md.set("first_realization", self.first_realization.to_string());
            md.set(
                "realization_range",
                format!(
                    "{}..{}",
                    self.first_realization,
                    self.first_realization + self.realizations
                ),
            );
            if let Some(p) = scenario
                .irregularity
                .as_ref()
                .and_then(|i| i.placeholder_for.as_ref())
            {
                md.set(
                    "spectrum_note",
                    format!(
                        "placeholder: {} used for a {p}",
                        scenario
                            .irregularity
                            .as_ref()
                            .map_or("", |i| i.spectrum.as_str())
                    ),
                );
            }
        };
        write_psd(&files[0], &results, &info, self.force, &extra)?;
        write_maxima(&files[1], &results, &info, self.force, &extra)?;
        write_exceedance(&files[2], &results, &info, self.force, &extra)?;
        write_summary(&files[3], &results, &info, self.force, &extra)?;
        let mut all = files.clone();
        for (name, file) in [
            ("psd", &files[0]),
            ("maxima", &files[1]),
            ("exceedance", &files[2]),
        ] {
            let png = self.out_dir.join(format!("{name}.png"));
            crate::plot::plot_file(file, &png)?;
            all.push(png);
        }
        Ok(RunReport {
            scenario_name: scenario.name.clone(),
            speeds: results,
            files: all,
        })
    }

    fn run_speed(
        &self,
        scenario: &Scenario,
        catalogue: &Catalogue,
        v: f64,
        progress: &dyn Progress,
    ) -> Result<SpeedResult> {
        let indices: Vec<u64> =
            (self.first_realization..self.first_realization + self.realizations).collect();
        let mut state: Option<SpeedResult> = None;
        let mut plan: Option<WelchPlan> = None;
        for chunk in indices.chunks(CHUNK) {
            let done: Vec<(u64, Result<PassageResult>)> = chunk
                .par_iter()
                .map(|&i| {
                    let r = passage(scenario, catalogue, self.seed, i, v);
                    progress.advance(1);
                    (i, r)
                })
                .collect();
            for (i, r) in done {
                let result = match r {
                    Ok(res) => res,
                    Err(e) => {
                        let status = classify(e)?;
                        let s = state.as_mut().ok_or_else(|| {
                            Error::Numerical(format!(
                                "the first passage at {:.1} km/h already failed: {status:?}",
                                m_s_to_km_h(v)
                            ))
                        })?;
                        s.status.push((i, status));
                        continue;
                    }
                };
                let s = match &mut state {
                    Some(s) => s,
                    None => {
                        let (st, p) = self.new_speed(scenario, v, &result)?;
                        plan = Some(p);
                        state.insert(st)
                    }
                };
                let plan = plan.as_mut().expect("made with the state");
                let k0 = result.t_s.partition_point(|&t| t < s.window_start_s);
                let t = &result.t_s[k0..];
                for (name, _, ens) in s.channels.iter_mut() {
                    let x = &result
                        .channel(name)
                        .expect("channel present in every passage")[k0..];
                    let stats = WindowStats::of(t, x)?;
                    let psd = plan.estimate(x, s.welch.1)?.psd;
                    ens.add(i, x, &psd, stats)?;
                }
                s.status.push((i, PassageStatus::Ok));
            }
        }
        state.ok_or_else(|| {
            Error::Numerical(format!(
                "no passage completed at {:.1} km/h",
                m_s_to_km_h(v)
            ))
        })
    }

    fn new_speed(
        &self,
        scenario: &Scenario,
        v: f64,
        first: &PassageResult,
    ) -> Result<(SpeedResult, WelchPlan)> {
        let names: Vec<String> = first.channels.iter().map(|c| c.name.clone()).collect();
        let wanted = default_channels(scenario, &names);
        let taper = scenario
            .irregularity
            .as_ref()
            .map_or(0.0, |c| 2.0 * c.lambda_max_m);
        let window_start_s = taper / v;
        let k0 = first.t_s.partition_point(|&t| t < window_start_s);
        let n = first.t_s.len() - k0;
        let fs = 1.0 / scenario.simulation.output_interval_s;
        let cfg = WelchConfig::default_for(n)?;
        let channels = wanted
            .iter()
            .map(|w| {
                let spec = first
                    .channels
                    .iter()
                    .find(|c| &c.name == w)
                    .expect("filtered on presence");
                (w.clone(), spec.unit, EnsembleChannel::new(n, cfg.n_bins()))
            })
            .collect();
        Ok((
            SpeedResult {
                speed_m_s: v,
                channels,
                status: Vec::new(),
                welch: (cfg, fs),
                window_start_s,
            },
            WelchPlan::new(cfg),
        ))
    }
}

impl SpeedResult {
    /// Frequencies of the Welch bins, Hz.
    fn frequencies_hz(&self) -> Vec<f64> {
        let (cfg, fs) = self.welch;
        (0..cfg.n_bins())
            .map(|k| k as f64 * fs / cfg.nfft as f64)
            .collect()
    }

    /// Passages that ended early.
    fn n_failed(&self) -> usize {
        self.status
            .iter()
            .filter(|(_, st)| *st != PassageStatus::Ok)
            .count()
    }
}

/// Window maxima of the complete passages, with their mean and sample standard deviation.
fn maxima_mean_sd(ens: &EnsembleChannel) -> (Vec<f64>, f64, f64) {
    let maxima: Vec<f64> = ens.passages().iter().map(|p| p.1.max).collect();
    let r = maxima.len() as f64;
    let mean = maxima.iter().sum::<f64>() / r;
    let sd = (maxima.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (r - 1.0).max(1.0)).sqrt();
    (maxima, mean, sd)
}

/// Ensemble PSD of one channel: the random part when two or more passages completed, with
/// ν = (R − 1)·ν_Welch; `(psd, edof, mean_handling)`.
fn ensemble_psd(s: &SpeedResult, ens: &EnsembleChannel) -> Result<(Vec<f64>, f64, &'static str)> {
    let (cfg, fs) = s.welch;
    let k = cfg.n_segments(ens.mean_series().len());
    let nu = crate::analysis::welch::edof(&cfg, k);
    let r = ens.count() as f64;
    if ens.count() >= 2 {
        Ok((
            ens.random_part_psd(&mut WelchPlan::new(cfg), fs)?,
            (r - 1.0) * nu,
            "ensemble_mean_subtracted",
        ))
    } else {
        Ok((ens.total_psd(), r * nu, "none"))
    }
}

fn write_psd(
    path: &Path,
    results: &[SpeedResult],
    info: &RunInfo,
    force: bool,
    extra: &dyn Fn(&mut Metadata),
) -> Result<()> {
    let mut md = Metadata::for_run("psd", info);
    md.fill_missing_psd_keys();
    extra(&mut md);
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
        .set_f64("confidence_level", Some(CONFIDENCE));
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
        md.set(k, "per_row");
    }
    let per_row = "per_row";
    let cols = [
        ColumnSpec::f64("speed_km_h", unit::KM_PER_H),
        ColumnSpec::f64("speed_m_s", unit::M_PER_S),
        ColumnSpec::utf8("channel"),
        ColumnSpec::utf8("quantity"),
        ColumnSpec::utf8("quantity_unit"),
        ColumnSpec::utf8("psd_unit"),
        ColumnSpec::utf8("mean_handling"),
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
        ColumnSpec::f64("psd", per_row),
        ColumnSpec::f64("ci_lower", per_row),
        ColumnSpec::f64("ci_upper", per_row),
        ColumnSpec::f64("edof_bin", unit::ONE),
    ];
    let mut rows: Vec<Vec<ColumnData>> = Vec::new();
    for s in results {
        let (cfg, fs) = s.welch;
        for (name, u, ens) in &s.channels {
            let (psd, nu, handling) = ensemble_psd(s, ens)?;
            let n = psd.len();
            let n_samples = ens.mean_series().len();
            let est = crate::analysis::PsdEstimate {
                frequency: s.frequencies_hz(),
                psd,
                config: cfg,
                fs,
                n_segments: cfg.n_segments(n_samples),
                n_records: ens.count(),
                edof: Some(nu),
            };
            let (lo, hi) = est
                .confidence_intervals(CONFIDENCE)
                .expect("mean averaging");
            let text = |v: &str| ColumnData::Utf8(vec![v.to_string(); n]);
            let num = |v: f64| ColumnData::F64(vec![v; n]);
            let int = |v: usize| ColumnData::I64(vec![v as i64; n]);
            rows.push(vec![
                num(m_s_to_km_h(s.speed_m_s)),
                num(s.speed_m_s),
                text(name),
                text(name),
                text(u),
                text(&psd_unit(u, unit::HZ)),
                text(handling),
                int(n_samples),
                int(cfg.nperseg),
                int(cfg.noverlap),
                int(cfg.nfft),
                int(est.n_segments),
                num(est.resolution()),
                num(est.bin_spacing()),
                num(est.enbw()),
                num(nu),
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

/// Writes row blocks (each a full set of columns) as one table.
fn write_rows(
    path: &Path,
    cols: &[ColumnSpec],
    blocks: Vec<Vec<ColumnData>>,
    md: &Metadata,
    force: bool,
) -> Result<()> {
    let mut w = crate::output::TableWriter::create(path, cols, md, force)?;
    for b in blocks {
        w.write(b)?;
    }
    w.finish()
}

fn write_maxima(
    path: &Path,
    results: &[SpeedResult],
    info: &RunInfo,
    force: bool,
    extra: &dyn Fn(&mut Metadata),
) -> Result<()> {
    let mut md = Metadata::for_run("maxima", info);
    extra(&mut md);
    let per_row = "per_row";
    let cols = [
        ColumnSpec::f64("speed_km_h", unit::KM_PER_H),
        ColumnSpec::f64("speed_m_s", unit::M_PER_S),
        ColumnSpec::i64("realization"),
        ColumnSpec::utf8("channel"),
        ColumnSpec::utf8("quantity_unit"),
        ColumnSpec::utf8("status"),
        ColumnSpec::utf8("status_detail"),
        ColumnSpec::f64_nullable("max", per_row),
        ColumnSpec::f64_nullable("t_of_max_s", unit::S),
        ColumnSpec::f64_nullable("min", per_row),
        ColumnSpec::f64_nullable("t_of_min_s", unit::S),
        ColumnSpec::f64_nullable("absmax", per_row),
        ColumnSpec::f64_nullable("rms", per_row),
        ColumnSpec::f64_nullable("window_duration_s", unit::S),
    ];
    let mut blocks = Vec::new();
    for s in results {
        for (name, u, ens) in &s.channels {
            let mut stats = ens.passages().iter().peekable();
            let mut rows: Vec<(u64, &PassageStatus, Option<WindowStats>)> = Vec::new();
            for (i, st) in &s.status {
                let w = if *st == PassageStatus::Ok {
                    stats.next().map(|p| p.1)
                } else {
                    None
                };
                rows.push((*i, st, w));
            }
            let n = rows.len();
            let opt = |f: fn(&WindowStats) -> f64| {
                ColumnData::F64Opt(rows.iter().map(|r| r.2.as_ref().map(f)).collect())
            };
            blocks.push(vec![
                ColumnData::F64(vec![m_s_to_km_h(s.speed_m_s); n]),
                ColumnData::F64(vec![s.speed_m_s; n]),
                ColumnData::I64(rows.iter().map(|r| r.0 as i64).collect()),
                ColumnData::Utf8(vec![name.clone(); n]),
                ColumnData::Utf8(vec![u.to_string(); n]),
                ColumnData::Utf8(rows.iter().map(|r| r.1.as_str().to_string()).collect()),
                ColumnData::Utf8(
                    rows.iter()
                        .map(|r| match r.1 {
                            PassageStatus::Ok => String::new(),
                            PassageStatus::Contact(m) | PassageStatus::Diverged(m) => m.clone(),
                        })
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

/// Ensemble moments of the random part over [first bin, 0.8·fs/2] (analysis.md §6 default for a
/// white-noise-like upper limit; the irregularity band limit is applied by the spectrum itself).
fn moments(s: &SpeedResult, ens: &EnsembleChannel) -> Result<SpectralMoments> {
    let fs = s.welch.1;
    let (psd, _, _) = ensemble_psd(s, ens)?;
    let f = s.frequencies_hz();
    Ok(SpectralMoments::from_estimate(
        &f,
        &psd,
        f[1],
        0.8 * fs / 2.0,
    ))
}

/// Ensemble mean over time and realisations of a channel (the reference of the σ-levels).
fn ensemble_mean(ens: &EnsembleChannel) -> f64 {
    let m = ens.mean_series();
    m.iter().sum::<f64>() / m.len() as f64
}

fn write_exceedance(
    path: &Path,
    results: &[SpeedResult],
    info: &RunInfo,
    force: bool,
    extra: &dyn Fn(&mut Metadata),
) -> Result<()> {
    let mut md = Metadata::for_run("exceedance", info);
    extra(&mut md);
    md.set_f64("confidence_level", Some(CONFIDENCE))
        .set("barrier", "upper")
        .set("moment_method", "trapezoid");
    let per_row = "per_row";
    let cols = [
        ColumnSpec::f64("speed_km_h", unit::KM_PER_H),
        ColumnSpec::f64("speed_m_s", unit::M_PER_S),
        ColumnSpec::utf8("channel"),
        ColumnSpec::utf8("quantity_unit"),
        ColumnSpec::utf8("barrier"),
        ColumnSpec::f64("threshold", per_row),
        ColumnSpec::f64("level_sigma", unit::ONE),
        ColumnSpec::f64("duration_s", unit::S),
        ColumnSpec::i64("n_runs"),
        ColumnSpec::i64("k_exceed"),
        ColumnSpec::f64("p_mc", unit::ONE),
        ColumnSpec::f64("wilson_low", unit::ONE),
        ColumnSpec::f64("wilson_high", unit::ONE),
        ColumnSpec::f64("cp_low", unit::ONE),
        ColumnSpec::f64("cp_high", unit::ONE),
        ColumnSpec::f64("upcrossing_rate_rice_hz", unit::HZ),
        ColumnSpec::f64("p_poisson", unit::ONE),
        ColumnSpec::f64("p_vanmarcke", unit::ONE),
        ColumnSpec::f64_nullable("p_gev", unit::ONE),
        ColumnSpec::f64_nullable("p_gev_low", unit::ONE),
        ColumnSpec::f64_nullable("p_gev_high", unit::ONE),
        ColumnSpec::f64("mean", per_row),
        ColumnSpec::f64("sigma", per_row),
        ColumnSpec::f64("nu0_plus_hz", unit::HZ),
        ColumnSpec::f64("q_vanmarcke", unit::ONE),
        ColumnSpec::f64("moment_f_low_hz", unit::HZ),
        ColumnSpec::f64("moment_f_high_hz", unit::HZ),
    ];
    let mut blocks = Vec::new();
    for s in results {
        // a passage that ended early exceeds every level (analysis.md §11)
        let failed = s.n_failed() as u64;
        for (name, u, ens) in &s.channels {
            let m = moments(s, ens)?;
            let (mu, sigma) = (ensemble_mean(ens), m.sigma());
            let maxima: Vec<f64> = ens.passages().iter().map(|p| p.1.max).collect();
            let duration = ens.passages()[0].1.duration_s;
            let fit = (maxima.len() >= MIN_FIT_SAMPLES)
                .then(|| ExtremeFit::fit(&maxima).ok())
                .flatten();
            let n_runs = maxima.len() as u64 + failed;
            let mut row: Vec<Vec<f64>> = vec![Vec::new(); 20];
            let mut gev: [Vec<Option<f64>>; 3] = Default::default();
            for &k_sigma in &LEVELS_SIGMA {
                let b = mu + k_sigma * sigma;
                let k = maxima.iter().filter(|&&x| x > b).count() as u64 + failed;
                let (wl, wh) = wilson(k, n_runs, CONFIDENCE);
                let (cl, ch) = clopper_pearson(k, n_runs, CONFIDENCE);
                let rice = crate::analysis::crossings::rice_upcrossing_rate_hz(
                    m.nu0_plus_hz(),
                    mu,
                    sigma,
                    b,
                );
                let values = [
                    b,
                    k_sigma,
                    duration,
                    k as f64 / n_runs as f64,
                    wl,
                    wh,
                    cl,
                    ch,
                    rice,
                    poisson_single(m.nu0_plus_hz(), duration, k_sigma),
                    vanmarcke_single(m.nu0_plus_hz(), duration, k_sigma, m.delta_e()),
                    mu,
                    sigma,
                    m.nu0_plus_hz(),
                    m.q_vanmarcke(),
                    m.f_low_hz,
                    m.f_high_hz,
                    k as f64,
                ];
                for (col, v) in row.iter_mut().zip(values) {
                    col.push(v);
                }
                let (p, lo, hi) = match &fit {
                    Some(f) => {
                        let (p, lo, hi) = f.exceedance_interval(b, CONFIDENCE);
                        (Some(p), Some(lo), Some(hi))
                    }
                    None => (None, None, None),
                };
                gev[0].push(p);
                gev[1].push(lo);
                gev[2].push(hi);
            }
            let n = LEVELS_SIGMA.len();
            let c = |i: usize| ColumnData::F64(row[i].clone());
            blocks.push(vec![
                ColumnData::F64(vec![m_s_to_km_h(s.speed_m_s); n]),
                ColumnData::F64(vec![s.speed_m_s; n]),
                ColumnData::Utf8(vec![name.clone(); n]),
                ColumnData::Utf8(vec![u.to_string(); n]),
                ColumnData::Utf8(vec!["upper".into(); n]),
                c(0),
                c(1),
                c(2),
                ColumnData::I64(vec![n_runs as i64; n]),
                ColumnData::I64(row[17].iter().map(|&k| k as i64).collect()),
                c(3),
                c(4),
                c(5),
                c(6),
                c(7),
                c(8),
                c(9),
                c(10),
                ColumnData::F64Opt(gev[0].clone()),
                ColumnData::F64Opt(gev[1].clone()),
                ColumnData::F64Opt(gev[2].clone()),
                c(11),
                c(12),
                c(13),
                c(14),
                c(15),
                c(16),
            ]);
        }
    }
    write_rows(path, &cols, blocks, &md, force)
}

fn write_summary(
    path: &Path,
    results: &[SpeedResult],
    info: &RunInfo,
    force: bool,
    extra: &dyn Fn(&mut Metadata),
) -> Result<()> {
    use crate::analysis::comfort::{Direction, iso2631_aw, sperling_index};
    let mut md = Metadata::for_run("summary", info);
    extra(&mut md);
    md.set_f64("design_p_exceed", Some(DESIGN_P_EXCEED))
        .set("sperling_band_hz", "0.5..30");
    let per_row = "per_row";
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
        ColumnSpec::f64("mean_max", per_row),
        ColumnSpec::f64("std_max", per_row),
        ColumnSpec::f64("design_value", per_row),
        ColumnSpec::utf8("design_method"),
        ColumnSpec::f64("design_p_exceed", unit::ONE),
        ColumnSpec::f64_nullable("sperling_wz", unit::ONE),
        ColumnSpec::f64_nullable("iso_aw_m_s2", unit::M_PER_S2),
    ];
    let mut blocks = Vec::new();
    for s in results {
        let failed = s.n_failed() as u64;
        let total = s.status.len() as u64;
        let (fl, fh) = clopper_pearson(failed, total, CONFIDENCE);
        for (name, u, ens) in &s.channels {
            let (mut maxima, mean, sd) = maxima_mean_sd(ens);
            let r = maxima.len() as f64;
            let (design, method) = match (maxima.len() >= MIN_FIT_SAMPLES)
                .then(|| ExtremeFit::fit(&maxima).ok())
                .flatten()
            {
                Some(f) => (f.gev.return_level(DESIGN_P_EXCEED), "gev_return_level"),
                None => {
                    maxima.sort_by(f64::total_cmp);
                    let idx =
                        (((1.0 - DESIGN_P_EXCEED) * r).ceil() as usize).clamp(1, maxima.len()) - 1;
                    (maxima[idx], "empirical_quantile")
                }
            };
            let (wz, aw) = if name == "car_accel_m_s2" {
                // comfort concerns the total response (analysis.md §12.1)
                let psd = ens.total_psd();
                let f = s.frequencies_hz();
                (
                    Some(sperling_index(&f, &psd, 0.5, 30.0, Direction::Vertical)),
                    Some(iso2631_aw(&f, &psd, Direction::Vertical)),
                )
            } else {
                (None, None)
            };
            blocks.push(vec![
                ColumnData::F64(vec![m_s_to_km_h(s.speed_m_s)]),
                ColumnData::F64(vec![s.speed_m_s]),
                ColumnData::Utf8(vec![name.clone()]),
                ColumnData::Utf8(vec![u.to_string()]),
                ColumnData::I64(vec![ens.count() as i64]),
                ColumnData::I64(vec![failed as i64]),
                ColumnData::F64(vec![failed as f64 / total as f64]),
                ColumnData::F64(vec![fl]),
                ColumnData::F64(vec![fh]),
                ColumnData::F64(vec![mean]),
                ColumnData::F64(vec![sd]),
                ColumnData::F64(vec![design]),
                ColumnData::Utf8(vec![method.into()]),
                ColumnData::F64(vec![DESIGN_P_EXCEED]),
                ColumnData::F64Opt(vec![wz]),
                ColumnData::F64Opt(vec![aw]),
            ]);
        }
    }
    write_rows(path, &cols, blocks, &md, force)
}

impl RunReport {
    /// The printed table: per speed and channel, mean ± σ of the maxima, design value, comfort.
    pub fn render(&self) -> String {
        let mut out = format!(
            "{}: Monte Carlo over random guideways\n",
            self.scenario_name
        );
        out += &format!(
            "{:>8} {:<22} {:>5} {:>6} {:>14} {:>14}\n",
            "km/h", "channel", "ok", "failed", "mean max", "std max"
        );
        for s in &self.speeds {
            let failed = s.n_failed();
            for (name, _, ens) in &s.channels {
                let (_, mean, sd) = maxima_mean_sd(ens);
                out += &format!(
                    "{:>8.1} {:<22} {:>5} {:>6} {:>14.5e} {:>14.5e}\n",
                    m_s_to_km_h(s.speed_m_s),
                    name,
                    ens.count(),
                    failed,
                    mean,
                    sd
                );
            }
        }
        for f in &self.files {
            out += &format!("wrote {}\n", f.display());
        }
        out
    }
}
