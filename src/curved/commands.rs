//! The library side of `maglev stability` and `maglev curve-response`: plain result structs,
//! a printable report, and the Parquet writers (conventions.md §8, analysis.md §16,
//! model-curved.md §9).

use std::path::Path;

use rayon::prelude::*;

use super::critical::{AxisReport, CriticalEvent, critical_speeds};
use super::exceedance::{
    self, AxisExceedance, GapLevel, GapTally, StationaryGap, exceedance_columns, exceedance_rows,
};
use super::params::{Axis, CurvedModel};
use super::scenario::CurvedScenario;
use super::state_matrix::{AxisBlock, state_names};
use super::stochastic::{
    AxisSde, CovarianceEstimate, MAX_STATES, PathStepper, Scheme, Stationary, burn_in_s,
};
use crate::analysis::{WelchConfig, WelchPlan};
use crate::error::{Error, Result};
use crate::output::TableWriter;
use crate::output::parquet::{ColumnData, ColumnSpec, write_table};
use crate::output::{Metadata, OutputDir, RunInfo};
use crate::units::{m_s_to_km_h, psd_unit, unit};

/// One eigenvalue of one axis at one grid speed.
#[derive(Debug, Clone, PartialEq)]
pub struct EigenRow {
    /// Swept parameter value, if the scenario sweeps.
    pub sweep_value: Option<f64>,
    /// Grid speed label \[km/h\].
    pub speed_km_h: f64,
    /// Axis.
    pub axis: Axis,
    /// 1-based, by descending Re λ then descending Im λ.
    pub eig_index: i64,
    /// Re λ \[1/s\].
    pub re: f64,
    /// Im λ \[1/s\].
    pub im: f64,
}

/// The critical-speed report of one axis for one sweep value.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepReport {
    /// Swept parameter value, if any.
    pub sweep_value: Option<f64>,
    /// The axis report.
    pub report: AxisReport,
}

/// Result of `maglev stability`.
#[derive(Debug, Clone, PartialEq)]
pub struct StabilityResult {
    /// Every eigenvalue on the grid (grid points without equilibrium have no rows).
    pub eigenvalues: Vec<EigenRow>,
    /// One report per sweep value and axis.
    pub reports: Vec<SweepReport>,
}

/// Eigenvalue scan and critical speeds of every (sweep value, axis) of `scenario`.
pub fn stability(scenario: &CurvedScenario) -> Result<StabilityResult> {
    let models = scenario.models()?;
    let mut eigenvalues = Vec::new();
    let mut reports = Vec::new();
    for (value, model) in &models {
        for axis in Axis::BOTH {
            for k in 0..scenario.grid.len() {
                let v = scenario.grid.point(k);
                if let Some(block) = AxisBlock::at(model, axis, v) {
                    for (i, l) in block.eigenvalues().as_slice().iter().enumerate() {
                        eigenvalues.push(EigenRow {
                            sweep_value: *value,
                            speed_km_h: m_s_to_km_h(v),
                            axis,
                            eig_index: i as i64 + 1,
                            re: l.re,
                            im: l.im,
                        });
                    }
                }
            }
            reports.push(SweepReport {
                sweep_value: *value,
                report: critical_speeds(model, axis, &scenario.grid),
            });
        }
    }
    Ok(StabilityResult {
        eigenvalues,
        reports,
    })
}

fn arrow(e: &CriticalEvent) -> &'static str {
    use super::critical::Direction::*;
    match e.direction {
        StableToUnstable => "stable->unstable",
        UnstableToStable => "unstable->stable",
        Lost => "lost",
        Appears => "appears",
        Touches => "touches",
    }
}

impl StabilityResult {
    /// A table like the paper's Tables 3–8: one line per (sweep value, axis) with the status at
    /// V = 0 and every event (km/h, 3 decimals).
    pub fn render(&self, scenario: &CurvedScenario) -> String {
        let sweep_key = scenario.sweep.as_ref().map(|s| s.parameter.as_str());
        let mut out = format!(
            "scenario {} ({} mode), scan 0-{:.1} km/h step {:.3} km/h\n",
            scenario.name,
            scenario.model.mode.name(),
            m_s_to_km_h(scenario.grid.v_max_m_s()),
            m_s_to_km_h(scenario.grid.dv_m_s())
        );
        out += &format!(
            "{:>12} | {:<8} | {:<15} | events (speed km/h)\n",
            sweep_key.unwrap_or("-"),
            "axis",
            "at V = 0"
        );
        for r in &self.reports {
            let events: Vec<String> = r
                .report
                .events
                .iter()
                .map(|e| {
                    let omega = e
                        .omega_rad_s
                        .map(|w| format!(", omega {w:.3} rad/s"))
                        .unwrap_or_default();
                    format!(
                        "{} {} {:.3}{omega}",
                        e.kind.name(),
                        arrow(e),
                        m_s_to_km_h(e.speed_m_s)
                    )
                })
                .collect();
            out += &format!(
                "{:>12} | {:<8} | {:<15} | {}\n",
                r.sweep_value.map_or("-".into(), |v| format!("{v}")),
                r.report.axis.name(),
                r.report.status_at_v0.name(),
                if events.is_empty() {
                    "no crossing in the scanned range".to_string()
                } else {
                    events.join("; ")
                }
            );
            for note in &r.report.notes {
                out += &format!("{:>12} | note: {note}\n", "");
            }
        }
        out
    }
}

/// Unit of a swept key's column.
fn sweep_unit(parameter: &str) -> &'static str {
    match parameter {
        "bank_deg" | "slope_deg" => "deg",
        "kp_v_m" => "V/m",
        "horizontal_radius_m" | "vertical_radius_m" => unit::M,
        _ => unit::ONE,
    }
}

fn run_info(scenario: &CurvedScenario, seed: Option<u64>, n: u64) -> RunInfo {
    RunInfo::new(&scenario.name, scenario, seed, n)
}

/// Writes `eigenvalues.parquet` and `critical_speeds.parquet` into `out_dir`.
///
/// An axis without any event gets one row with `kind` = `direction` = `none` and null speeds, so
/// its `status_at_v0` is recorded.
pub fn write_stability(
    result: &StabilityResult,
    scenario: &CurvedScenario,
    out_dir: &Path,
    force: bool,
) -> Result<()> {
    let mode = scenario.model.mode.name().to_string();
    let sweep = scenario.sweep.as_ref();
    let info = run_info(scenario, None, 0);

    let e = &result.eigenvalues;
    let mut cols = vec![
        ColumnSpec::f64("speed_km_h", unit::KM_PER_H),
        ColumnSpec::utf8("axis"),
        ColumnSpec::utf8("mode"),
        ColumnSpec::i64("eig_index"),
        ColumnSpec::f64("re", "1/s"),
        ColumnSpec::f64("im", "1/s"),
    ];
    let mut data = vec![
        ColumnData::F64(e.iter().map(|r| r.speed_km_h).collect()),
        ColumnData::Utf8(e.iter().map(|r| r.axis.name().to_string()).collect()),
        ColumnData::Utf8(vec![mode.clone(); e.len()]),
        ColumnData::I64(e.iter().map(|r| r.eig_index).collect()),
        ColumnData::F64(e.iter().map(|r| r.re).collect()),
        ColumnData::F64(e.iter().map(|r| r.im).collect()),
    ];
    if let Some(s) = sweep {
        cols.push(ColumnSpec::f64(&s.parameter, sweep_unit(&s.parameter)));
        data.push(ColumnData::F64(
            e.iter()
                .map(|r| r.sweep_value.unwrap_or(f64::NAN))
                .collect(),
        ));
    }
    write_table(
        &out_dir.join("eigenvalues.parquet"),
        &cols,
        data,
        &Metadata::for_run("eigenvalues", &info),
        force,
    )?;

    let rows: Vec<(&SweepReport, Option<&CriticalEvent>)> = result
        .reports
        .iter()
        .flat_map(|r| {
            if r.report.events.is_empty() {
                vec![(r, None)]
            } else {
                r.report.events.iter().map(|e| (r, Some(e))).collect()
            }
        })
        .collect();
    let speed = |f: fn(&CriticalEvent) -> Option<f64>| {
        ColumnData::F64Opt(rows.iter().map(|(_, e)| e.and_then(f)).collect())
    };
    let mut cols = vec![
        ColumnSpec::utf8("axis"),
        ColumnSpec::utf8("mode"),
        ColumnSpec::utf8("kind"),
        ColumnSpec::utf8("direction"),
        ColumnSpec::f64_nullable("speed_km_h", unit::KM_PER_H),
        ColumnSpec::f64_nullable("speed_m_s", unit::M_PER_S),
        ColumnSpec::f64_nullable("omega_rad_s", unit::RAD_PER_S),
        ColumnSpec::f64_nullable("closed_form_speed_km_h", unit::KM_PER_H),
        ColumnSpec::utf8("status_at_v0"),
    ];
    let mut data = vec![
        ColumnData::Utf8(
            rows.iter()
                .map(|(r, _)| r.report.axis.name().into())
                .collect(),
        ),
        ColumnData::Utf8(vec![mode; rows.len()]),
        ColumnData::Utf8(
            rows.iter()
                .map(|(_, e)| e.map_or("none", |e| e.kind.name()).into())
                .collect(),
        ),
        ColumnData::Utf8(
            rows.iter()
                .map(|(_, e)| e.map_or("none", |e| e.direction.name()).into())
                .collect(),
        ),
        speed(|e| Some(m_s_to_km_h(e.speed_m_s))),
        speed(|e| Some(e.speed_m_s)),
        speed(|e| e.omega_rad_s),
        speed(|e| e.closed_form_speed_m_s.map(m_s_to_km_h)),
        ColumnData::Utf8(
            rows.iter()
                .map(|(r, _)| r.report.status_at_v0.name().into())
                .collect(),
        ),
    ];
    if let Some(s) = sweep {
        cols.push(ColumnSpec::f64(&s.parameter, sweep_unit(&s.parameter)));
        data.push(ColumnData::F64(
            rows.iter()
                .map(|(r, _)| r.sweep_value.unwrap_or(f64::NAN))
                .collect(),
        ));
    }
    write_table(
        &out_dir.join("critical_speeds.parquet"),
        &cols,
        data,
        &Metadata::for_run("critical_speeds", &info),
        force,
    )
}

/// Channels whose PSD is estimated: gap deviation and gap rate of each axis.
const PSD_STATES: [usize; 2] = [0, 1];

/// Paths per reduction block: blocks run in parallel, paths inside a block in order, and blocks
/// are summed in block order, so results do not depend on the thread count.
const BLOCK_PATHS: u64 = 32;

/// Covariance of one axis: Lyapunov, EM chain (if EM) and Monte Carlo.
#[derive(Debug, Clone, PartialEq)]
pub struct AxisCovariance {
    /// Axis.
    pub axis: Axis,
    /// Scheme used for the paths.
    pub scheme: Scheme,
    /// Continuous stationary covariance (generalised Lyapunov).
    pub lyapunov: DMatrixF,
    /// EM-chain covariance (the correct target for EM paths), if EM.
    pub em_chain: Option<DMatrixF>,
    /// Monte Carlo estimate from the final states.
    pub monte_carlo: CovarianceEstimate,
    /// Welch frequencies \[Hz\].
    pub frequency_hz: Vec<f64>,
    /// Welch PSD W(f) of the gap deviation and the gap rate, averaged over paths.
    pub psd_welch: Vec<Vec<f64>>,
    /// Analytic W(f) = 2[H Q Hᴴ]_ii at the same frequencies.
    pub psd_analytic: Vec<Vec<f64>>,
    /// Exact stationary moments of the gap deviation.
    pub gap: StationaryGap,
    /// Exceedance levels of the gap deviation.
    pub levels: Vec<GapLevel>,
    /// Per-path window extremes and level crossings of the gap deviation.
    pub tally: GapTally,
}

type DMatrixF = nalgebra::DMatrix<f64>;

/// Result of `maglev curve-response`.
#[derive(Debug, Clone, PartialEq)]
pub struct ResponseResult {
    /// Speed \[m/s\].
    pub speed_m_s: f64,
    /// Paths.
    pub n_paths: u64,
    /// Seed.
    pub seed: u64,
    /// The Welch configuration of every path's record (the same for every axis).
    pub welch: WelchConfig,
    /// Welch segments per path.
    pub n_segments: usize,
    /// Samples per recorded path.
    pub n_record: usize,
    /// Axes with a result.
    pub axes: Vec<AxisCovariance>,
    /// Axes without (no equilibrium, not mean-square stable, no noise), with the reason.
    pub skipped: Vec<(Axis, String)>,
}

struct Block {
    finals: Vec<[f64; MAX_STATES]>,
    psd_sums: Vec<Vec<f64>>,
    tally: GapTally,
}

fn run_block(
    stepper: &PathStepper,
    (cfg, fs): (WelchConfig, f64),
    levels: &[GapLevel],
    (seed, first, last): (u64, u64, u64),
    (burn, record): (usize, usize),
) -> Result<Block> {
    let mut plan = WelchPlan::new(cfg);
    let mut records = vec![vec![0.0; record]; PSD_STATES.len()];
    let mut psd_sums = vec![vec![0.0; cfg.n_bins()]; PSD_STATES.len()];
    let mut finals = Vec::with_capacity((last - first) as usize);
    let mut tally = GapTally::new(levels.len());
    for p in first..last {
        let fin = stepper.run_path(seed, p, burn + record, |k, x| {
            if k > burn {
                for (c, &s) in PSD_STATES.iter().enumerate() {
                    records[c][k - burn - 1] = x[s];
                }
            }
        })?;
        finals.push(fin);
        tally.add(levels, &records[0]);
        for (rec, sum) in records.iter().zip(psd_sums.iter_mut()) {
            plan.accumulate(rec, fs, sum)?;
        }
    }
    Ok(Block {
        finals,
        psd_sums,
        tally,
    })
}

/// Lyapunov and Monte Carlo covariances and response PSDs of both axes at `speed_m_s`
/// (model-curved.md §8; O19 design of analysis.md §14).
pub fn curve_response(
    scenario: &CurvedScenario,
    speed_m_s: f64,
    n_paths: u64,
    seed: u64,
) -> Result<ResponseResult> {
    let max_km_h = crate::limits::MAX_SPEED_KM_H;
    if !(speed_m_s.is_finite() && speed_m_s >= 0.0 && m_s_to_km_h(speed_m_s) <= max_km_h) {
        return Err(Error::invalid(
            "--speed-km-h",
            m_s_to_km_h(speed_m_s),
            format!("must be ≥ 0 and at most {max_km_h} km/h"),
        ));
    }
    if n_paths < 2 {
        return Err(Error::invalid("--paths", n_paths, "at least 2 paths"));
    }
    let model: &CurvedModel = &scenario.model;
    let dt = scenario.simulation.dt_s;
    let fs = 1.0 / dt;
    // The record and its Welch settings depend on the scenario only, not on which axes respond.
    let record = (scenario.simulation.record_s / dt).round() as usize;
    let cfg = WelchConfig::default_for(record)?;
    let mut axes = Vec::new();
    let mut skipped = Vec::new();
    for axis in Axis::BOTH {
        let noise = scenario.noise(axis);
        let offset_noise = noise.parametric_absolute_gap && noise.parametric_n2_s_m2 > 0.0;
        if noise.additive_n2_s <= 0.0 && !offset_noise {
            skipped.push((
                axis,
                "no additive noise: the stationary response is zero".into(),
            ));
            continue;
        }
        let sde = match AxisSde::new(model, axis, speed_m_s, noise) {
            Ok(s) => s,
            Err(e) => {
                skipped.push((axis, e.to_string()));
                continue;
            }
        };
        let Stationary {
            covariance: Some(lyapunov),
            ..
        } = sde.stationary_covariance()?
        else {
            skipped.push((
                axis,
                "not mean-square stable at this speed (generalised Lyapunov operator not Hurwitz)"
                    .into(),
            ));
            continue;
        };
        let scheme = scenario
            .simulation
            .scheme
            .resolve(sde.parametric_weight > 0.0);
        let em_chain = match scheme {
            Scheme::VanLoan => None,
            Scheme::EulerMaruyama => Some(sde.euler_maruyama_covariance(dt)?.covariance.ok_or_else(|| {
                Error::invalid(
                    "simulation.dt_s",
                    dt,
                    "the Euler-Maruyama chain is not mean-square stable at this step; reduce dt_s",
                )
            })?),
        };
        let stepper = PathStepper::new(&sde, scheme, dt)?;
        let burn = (burn_in_s(&sde) / dt).ceil() as usize;
        let gap = StationaryGap::new(&sde, &lyapunov)?;
        let levels = GapLevel::for_axis(axis, gap.sigma, &scenario.analysis);
        let n_blocks = n_paths.div_ceil(BLOCK_PATHS);
        let blocks: Vec<Block> = (0..n_blocks)
            .into_par_iter()
            .map(|b| {
                let first = b * BLOCK_PATHS;
                let last = (first + BLOCK_PATHS).min(n_paths);
                run_block(
                    &stepper,
                    (cfg, fs),
                    &levels,
                    (seed, first, last),
                    (burn, record),
                )
            })
            .collect::<Result<_>>()?;
        let mut finals = Vec::with_capacity(n_paths as usize);
        let mut psd_welch = vec![vec![0.0; cfg.n_bins()]; PSD_STATES.len()];
        let mut tally = GapTally::new(levels.len());
        for b in blocks {
            finals.extend(b.finals);
            tally.append(b.tally);
            for (acc, s) in psd_welch.iter_mut().zip(&b.psd_sums) {
                acc.iter_mut().zip(s).for_each(|(a, v)| *a += v);
            }
        }
        let norm = (cfg.n_segments(record) as f64) * n_paths as f64;
        psd_welch
            .iter_mut()
            .for_each(|c| c.iter_mut().for_each(|v| *v /= norm));
        let frequency_hz: Vec<f64> = (0..cfg.n_bins())
            .map(|k| k as f64 * fs / cfg.nfft as f64)
            .collect();
        let analytic = sde.analytic_psd(&lyapunov, &frequency_hz)?;
        let psd_analytic = PSD_STATES
            .iter()
            .map(|&s| analytic.column(s).iter().copied().collect())
            .collect();
        axes.push(AxisCovariance {
            axis,
            scheme,
            lyapunov,
            em_chain,
            monte_carlo: CovarianceEstimate::from_samples(&finals, sde.dim()),
            frequency_hz,
            psd_welch,
            psd_analytic,
            gap,
            levels,
            tally,
        });
    }
    Ok(ResponseResult {
        speed_m_s,
        n_paths,
        seed,
        welch: cfg,
        n_segments: cfg.n_segments(record),
        n_record: record,
        axes,
        skipped,
    })
}

/// Unit of the product of two states' units.
fn product_unit(a: &str, b: &str) -> String {
    let wrap = |u: &str| {
        if u.contains('/') {
            format!("({u})")
        } else {
            u.to_string()
        }
    };
    if a == b {
        format!("{}^2", wrap(a))
    } else {
        format!("{}*{}", wrap(a), wrap(b))
    }
}

impl ResponseResult {
    /// Lyapunov vs Monte Carlo table with z-scores (z against the EM chain for EM paths).
    pub fn render(&self) -> String {
        let mut out = format!(
            "speed {:.3} km/h, {} paths, seed {}\n{:<9} {:<14} {:<14} {:>13} {:>13} {:>13} {:>7}\n",
            m_s_to_km_h(self.speed_m_s),
            self.n_paths,
            self.seed,
            "axis",
            "row",
            "col",
            "lyapunov",
            "target",
            "monte_carlo",
            "z"
        );
        for a in &self.axes {
            let target = a.em_chain.as_ref().unwrap_or(&a.lyapunov);
            let z = a.monte_carlo.z_scores(target);
            let names = state_names(a.lyapunov.nrows());
            for i in 0..a.lyapunov.nrows() {
                for j in i..a.lyapunov.nrows() {
                    out += &format!(
                        "{:<9} {:<14} {:<14} {:>13.6e} {:>13.6e} {:>13.6e} {:>7.2}\n",
                        a.axis.name(),
                        names[i].0,
                        names[j].0,
                        a.lyapunov[(i, j)],
                        target[(i, j)],
                        a.monte_carlo.mean[(i, j)],
                        z[(i, j)]
                    );
                }
            }
        }
        for (axis, why) in &self.skipped {
            out += &format!("{}: skipped: {why}\n", axis.name());
        }
        out
    }
}

/// One table of a set written together.
struct Pending {
    path: std::path::PathBuf,
    cols: Vec<ColumnSpec>,
    data: Vec<ColumnData>,
    md: Metadata,
}

/// Writes the tables as a set: every writer is created first (paths and metadata checked), so a
/// refused table leaves no other file of the set behind.
fn write_all(tables: Vec<Pending>, force: bool) -> Result<()> {
    let writers = tables
        .iter()
        .map(|t| TableWriter::create(&t.path, &t.cols, &t.md, force))
        .collect::<Result<Vec<_>>>()?;
    let mut written = Vec::with_capacity(writers.len());
    for (mut w, t) in writers.into_iter().zip(tables) {
        w.write(t.data)?;
        written.push(w);
    }
    written.into_iter().try_for_each(TableWriter::finish)
}

/// `axis: reason; …` of the skipped axes, or `none` (metadata `axes_skipped` of every file).
fn skipped_note(result: &ResponseResult) -> String {
    if result.skipped.is_empty() {
        return "none".into();
    }
    result
        .skipped
        .iter()
        .map(|(a, why)| format!("{}: {why}", a.name()))
        .collect::<Vec<_>>()
        .join("; ")
}

/// Writes `covariance.parquet`, `psd.parquet` (Monte Carlo, Welch), `target_psd.parquet`
/// (analytic) and `exceedance.parquet` into `out_dir`, all or none. Axes without a result have
/// no rows; every file names them with the reason in its `axes_skipped` metadata.
pub fn write_curve_response(
    result: &ResponseResult,
    scenario: &CurvedScenario,
    out_dir: &Path,
    force: bool,
) -> Result<()> {
    let info = run_info(scenario, Some(result.seed), result.n_paths);
    let skipped = skipped_note(result);
    let mut tables = Vec::new();
    // Covariance table (analysis.md §16).
    let mut rows: Vec<(Axis, usize, usize, &AxisCovariance)> = Vec::new();
    for a in &result.axes {
        let n = a.lyapunov.nrows();
        for i in 0..n {
            for j in i..n {
                rows.push((a.axis, i, j, a));
            }
        }
    }
    let name = |a: &AxisCovariance, i: usize| state_names(a.lyapunov.nrows())[i];
    let cols = [
        ColumnSpec::utf8("axis"),
        ColumnSpec::utf8("row"),
        ColumnSpec::utf8("col"),
        ColumnSpec::utf8("unit"),
        ColumnSpec::f64("lyapunov", "per_row"),
        ColumnSpec::f64_nullable("em_chain", "per_row"),
        ColumnSpec::f64("monte_carlo", "per_row"),
        ColumnSpec::f64("mc_std_error", "per_row"),
        ColumnSpec::f64_nullable("z", unit::ONE),
        ColumnSpec::utf8("white_noise_discretisation"),
        ColumnSpec::i64("n_paths"),
    ];
    let data = vec![
        ColumnData::Utf8(rows.iter().map(|r| r.0.name().into()).collect()),
        ColumnData::Utf8(rows.iter().map(|r| name(r.3, r.1).0.into()).collect()),
        ColumnData::Utf8(rows.iter().map(|r| name(r.3, r.2).0.into()).collect()),
        ColumnData::Utf8(
            rows.iter()
                .map(|r| product_unit(name(r.3, r.1).1, name(r.3, r.2).1))
                .collect(),
        ),
        ColumnData::F64(rows.iter().map(|r| r.3.lyapunov[(r.1, r.2)]).collect()),
        ColumnData::F64Opt(
            rows.iter()
                .map(|r| r.3.em_chain.as_ref().map(|p| p[(r.1, r.2)]))
                .collect(),
        ),
        ColumnData::F64(
            rows.iter()
                .map(|r| r.3.monte_carlo.mean[(r.1, r.2)])
                .collect(),
        ),
        ColumnData::F64(
            rows.iter()
                .map(|r| r.3.monte_carlo.std_error[(r.1, r.2)])
                .collect(),
        ),
        // z is null where the sample fourth moment vanishes (an identically zero entry).
        ColumnData::F64Opt(
            rows.iter()
                .map(|r| {
                    let t = r.3.em_chain.as_ref().unwrap_or(&r.3.lyapunov)[(r.1, r.2)];
                    let z = (r.3.monte_carlo.mean[(r.1, r.2)] - t)
                        / r.3.monte_carlo.std_error[(r.1, r.2)];
                    z.is_finite().then_some(z)
                })
                .collect(),
        ),
        ColumnData::Utf8(rows.iter().map(|r| r.3.scheme.name().into()).collect()),
        ColumnData::I64(rows.iter().map(|_| result.n_paths as i64).collect()),
    ];
    let mut md = Metadata::for_run("covariance", &info);
    md.set(
        "white_noise_convention",
        "R(tau)=2*pi*S0*delta(tau), S0 two-sided per rad/s",
    );
    // Paper 003 noise labels (model-curved.md §8.1): ξ₁/ξ₂ additive force noise k_δ ξ [N²·s],
    // ξ₃/ξ₄ parametric stiffness noise k_mc ξ [N²·s/m²], lateral/vertical; q_w = 2πS0 or 2D.
    let (lat, ver) = (
        scenario.noise(Axis::Lateral),
        scenario.noise(Axis::Vertical),
    );
    for (key, q) in [
        ("white_noise_q_w_xi1", lat.additive_n2_s),
        ("white_noise_q_w_xi2", ver.additive_n2_s),
        ("white_noise_q_w_xi3", lat.parametric_n2_s_m2),
        ("white_noise_q_w_xi4", ver.parametric_n2_s_m2),
    ] {
        md.set_f64(key, Some(q));
    }
    md.set(
        "parametric_absolute_gap_lateral",
        lat.parametric_absolute_gap.to_string(),
    );
    md.set(
        "parametric_absolute_gap_vertical",
        ver.parametric_absolute_gap.to_string(),
    );
    md.set_f64("speed_m_s", Some(result.speed_m_s));
    md.set_f64("dt_s", Some(scenario.simulation.dt_s));
    md.set("axes_skipped", &skipped);
    tables.push(Pending {
        path: out_dir.join("covariance.parquet"),
        cols: cols.to_vec(),
        data,
        md,
    });

    // PSD tables: one row per (channel, bin).
    struct PsdRow<'a> {
        channel: String,
        quantity_unit: &'static str,
        a: &'a AxisCovariance,
        c: usize,
        k: usize,
    }
    let mut prow = Vec::new();
    for a in &result.axes {
        for (c, &s) in PSD_STATES.iter().enumerate() {
            let (state, qunit) = state_names(a.lyapunov.nrows())[s];
            for k in 0..a.frequency_hz.len() {
                prow.push(PsdRow {
                    channel: format!("{}.{state}", a.axis.name()),
                    quantity_unit: qunit,
                    a,
                    c,
                    k,
                });
            }
        }
    }
    let base = |kind: &str, estimator: &str| {
        let mut md = Metadata::for_run(kind, &info);
        md.fill_missing_psd_keys()
            .set("psd_convention", "one-sided, per Hz")
            .set("frequency_unit", unit::HZ)
            .set("frequency_column", "frequency_hz")
            .set("quantity", "per_row")
            .set("quantity_unit", "per_row")
            .set("psd_unit", "per_row")
            .set("estimator", estimator)
            .set("scaling", "density")
            .set_f64("speed_m_s", Some(result.speed_m_s))
            .set(
                "white_noise_convention",
                "R(tau)=2*pi*S0*delta(tau), S0 two-sided per rad/s",
            )
            .set("axes_skipped", &skipped);
        md
    };
    // The Welch settings are the scenario's (record length and Δt), known whether or not an
    // axis responds, so the metadata is complete even for a table without rows.
    let mut md = base("psd", "welch");
    {
        let (cfg, segments) = (result.welch, result.n_segments);
        let edof = crate::analysis::welch::edof(&cfg, segments) * result.n_paths as f64;
        let fs = 1.0 / scenario.simulation.dt_s;
        md.set_f64("fs_hz", Some(fs))
            .set_usize("n_samples", Some(result.n_record))
            .set("window", cfg.window.as_str())
            .set_usize("nperseg", Some(cfg.nperseg))
            .set_usize("noverlap", Some(cfg.noverlap))
            .set_f64(
                "overlap_fraction",
                Some(cfg.noverlap as f64 / cfg.nperseg as f64),
            )
            .set_usize("nfft", Some(cfg.nfft))
            .set("detrend", cfg.detrend.as_str())
            .set("average", cfg.average.as_str())
            .set_usize("n_segments", Some(segments))
            .set_f64("frequency_resolution", Some(fs / cfg.nperseg as f64))
            .set_f64("bin_spacing", Some(fs / cfg.nfft as f64))
            .set_f64("edof", Some(edof))
            .set("edof_method", "welch1967_overlap_corrected")
            .set("mean_handling", "none");
    }
    let freq =
        |rows: &[PsdRow]| ColumnData::F64(rows.iter().map(|r| r.a.frequency_hz[r.k]).collect());
    let common = |rows: &[PsdRow]| {
        vec![
            ColumnData::Utf8(rows.iter().map(|r| r.channel.clone()).collect()),
            ColumnData::Utf8(rows.iter().map(|r| r.quantity_unit.into()).collect()),
            ColumnData::Utf8(
                rows.iter()
                    .map(|r| psd_unit(r.quantity_unit, unit::HZ))
                    .collect(),
            ),
            freq(rows),
        ]
    };
    let common_cols = [
        ColumnSpec::utf8("channel"),
        ColumnSpec::utf8("quantity_unit"),
        ColumnSpec::utf8("psd_unit"),
        ColumnSpec::f64("frequency_hz", unit::HZ),
    ];
    let mut cols = vec![
        ColumnSpec::f64("speed_m_s", unit::M_PER_S),
        ColumnSpec::i64("realization"),
    ];
    cols.extend(common_cols.iter().cloned());
    cols.push(ColumnSpec::f64("psd", "per_row"));
    let mut data = vec![
        ColumnData::F64(vec![result.speed_m_s; prow.len()]),
        ColumnData::I64(vec![-1; prow.len()]),
    ];
    data.extend(common(&prow));
    data.push(ColumnData::F64(
        prow.iter().map(|r| r.a.psd_welch[r.c][r.k]).collect(),
    ));
    tables.push(Pending {
        path: out_dir.join("psd.parquet"),
        cols,
        data,
        md,
    });

    let mut cols = common_cols.to_vec();
    cols.push(ColumnSpec::f64("psd", "per_row"));
    let mut data = common(&prow);
    data.push(ColumnData::F64(
        prow.iter().map(|r| r.a.psd_analytic[r.c][r.k]).collect(),
    ));
    tables.push(Pending {
        path: out_dir.join("target_psd.parquet"),
        cols,
        data,
        md: base("target_psd", "analytic"),
    });
    let (cols, data, mut md) = exceedance_table(result, scenario, &info);
    md.set("axes_skipped", &skipped);
    tables.push(Pending {
        path: out_dir.join("exceedance.parquet"),
        cols,
        data,
        md,
    });
    write_all(tables, force)
}

/// `exceedance.parquet` of the gap deviations (analysis.md §11, the columns of `maglev run`).
fn exceedance_table(
    result: &ResponseResult,
    scenario: &CurvedScenario,
    info: &RunInfo,
) -> (Vec<ColumnSpec>, Vec<ColumnData>, Metadata) {
    let a = &scenario.analysis;
    let duration_s = result.n_record as f64 * scenario.simulation.dt_s;
    let axes: Vec<AxisExceedance> = result
        .axes
        .iter()
        .map(|c| AxisExceedance {
            axis: c.axis,
            gap: &c.gap,
            rows: exceedance_rows(&c.levels, &c.tally, &c.gap, duration_s, a.confidence_level),
        })
        .collect();
    let (cols, data) = exceedance_columns(result.speed_m_s, duration_s, &axes);
    let mut md = Metadata::for_run("exceedance", info);
    md.set_f64("confidence_level", Some(a.confidence_level))
        .set("barrier", "per_row")
        .set("notes", exceedance::NOTES)
        .set("moment_method", exceedance::MOMENT_METHOD)
        .set(
            "upcrossing_count_method",
            "counted in every path's recorded window: up-crossings of b (upper), down-crossings \
             of b (lower), both out of [-b, b] (abs); total over n_runs * duration_s",
        )
        .set(
            "failed_passage_handling",
            "none: a diverging path stops the command with an error",
        )
        .set_f64("speed_m_s", Some(result.speed_m_s));
    (cols, data, md)
}

/// Writes a command's whole set through an [`OutputDir`] (checked before the work by `check`).
fn write_transactionally(
    dir: &Path,
    force: bool,
    names: &[&str],
    write: impl FnOnce(&Path) -> Result<()>,
) -> Result<()> {
    let names: Vec<String> = names.iter().map(|n| n.to_string()).collect();
    let out = OutputDir::begin("--out", dir, force, &names)?;
    write(out.staging())?;
    out.commit().map(|_| ())
}

const STABILITY_FILES: [&str; 2] = ["eigenvalues.parquet", "critical_speeds.parquet"];
const RESPONSE_FILES: [&str; 3] = ["covariance.parquet", "psd.parquet", "target_psd.parquet"];

fn check_out_dir(dir: Option<&Path>, force: bool, names: &[&str]) -> Result<()> {
    let names: Vec<String> = names.iter().map(|n| n.to_string()).collect();
    dir.map_or(Ok(()), |d| OutputDir::check("--out", d, force, &names))
}

/// `maglev stability SCENARIO [--out DIR] [--force]`: prints the table, writes the two tables
/// when `out_dir` is given.
pub fn run_stability(scenario_path: &Path, out_dir: Option<&Path>, force: bool) -> Result<String> {
    let scenario = CurvedScenario::load(scenario_path)?;
    check_out_dir(out_dir, force, &STABILITY_FILES)?;
    let result = stability(&scenario)?;
    if let Some(dir) = out_dir {
        write_transactionally(dir, force, &STABILITY_FILES, |d| {
            write_stability(&result, &scenario, d, false)
        })?;
    }
    Ok(result.render(&scenario))
}

/// `maglev curve-response SCENARIO --speed-km-h V [--paths N] [--seed S] [--out DIR] [--force]`:
/// `paths` and `seed` override the scenario's `[simulation]` values.
pub fn run_curve_response(
    scenario_path: &Path,
    speed_km_h: f64,
    paths: Option<u64>,
    seed: Option<u64>,
    out_dir: Option<&Path>,
    force: bool,
) -> Result<String> {
    let scenario = CurvedScenario::load(scenario_path)?;
    check_out_dir(out_dir, force, &RESPONSE_FILES)?;
    let result = curve_response(
        &scenario,
        crate::units::km_h_to_m_s(speed_km_h),
        paths.unwrap_or(scenario.simulation.paths),
        seed.unwrap_or(scenario.simulation.seed),
    )?;
    if let Some(dir) = out_dir {
        write_transactionally(dir, force, &RESPONSE_FILES, |d| {
            write_curve_response(&result, &scenario, d, false)
        })?;
    }
    Ok(result.render())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::curved::stochastic::AxisNoise;
    use crate::output::column_names;

    fn scenario(name: &str) -> CurvedScenario {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("scenarios")
            .join(name);
        CurvedScenario::load(&path).unwrap()
    }

    #[test]
    fn stability_writes_both_tables_with_the_sweep_column() {
        let s = scenario("curved_vertical_downforce_sweep.toml");
        let result = stability(&s).unwrap();
        // 5 sweep values × 2 axes; the lateral single magnet has no equilibrium (no eigen rows).
        assert_eq!(result.reports.len(), 10);
        assert_eq!(result.eigenvalues.len(), 5 * s.grid.len() * 2);
        assert!(
            result
                .render(&s)
                .contains("static stable->unstable 283.540")
        );
        let dir = tempfile::tempdir().unwrap();
        write_stability(&result, &s, dir.path(), false).unwrap();
        let cols = column_names(&dir.path().join("critical_speeds.parquet")).unwrap();
        for c in [
            "axis",
            "kind",
            "direction",
            "speed_km_h",
            "speed_m_s",
            "omega_rad_s",
            "closed_form_speed_km_h",
            "status_at_v0",
            "c_z",
        ] {
            assert!(cols.iter().any(|x| x == c), "{c} missing from {cols:?}");
        }
        let cols = column_names(&dir.path().join("eigenvalues.parquet")).unwrap();
        assert_eq!(
            cols,
            ["speed_km_h", "axis", "mode", "eig_index", "re", "im", "c_z"]
        );
        // Existing outputs need --force.
        assert!(write_stability(&result, &s, dir.path(), false).is_err());
    }

    /// Defect 6 (issue 11): with no axis responding (no noise, or no equilibrium at the speed)
    /// the Welch metadata used to be missing ("metadata check failed: edof") after
    /// covariance.parquet had been written. Now every table is written, complete and empty, and
    /// names the skipped axes.
    #[test]
    fn no_responding_axis_writes_every_table_with_its_metadata() {
        let mut s = scenario("curved_vertical_crest_coil.toml");
        s.noise_vertical = AxisNoise::default();
        s.simulation.record_s = 1.0;
        let r = curve_response(&s, 50.0, 4, 1).unwrap();
        assert!(r.axes.is_empty() && r.skipped.len() == 2);
        let dir = tempfile::tempdir().unwrap();
        write_curve_response(&r, &s, dir.path(), false).unwrap();
        for f in ["covariance", "psd", "target_psd", "exceedance"] {
            let t = crate::output::table::Table::read(&dir.path().join(format!("{f}.parquet")))
                .unwrap();
            assert!(
                t.meta("axes_skipped")
                    .unwrap()
                    .contains("vertical: no additive noise")
            );
        }
        let psd = crate::output::table::Table::read(&dir.path().join("psd.parquet")).unwrap();
        assert_ne!(psd.meta("edof").unwrap(), "none");
        // a refused set leaves nothing behind: the existing files block a second write
        let other = tempfile::tempdir().unwrap();
        std::fs::write(other.path().join("exceedance.parquet"), b"x").unwrap();
        assert!(write_curve_response(&r, &s, other.path(), false).is_err());
        assert!(!other.path().join("covariance.parquet").exists());
    }

    #[test]
    fn curve_response_writes_covariance_and_psds_independent_of_threads() {
        let mut s = scenario("curved_lateral_bank_quasi_static.toml");
        s.simulation.record_s = 1.0;
        let speed = crate::units::km_h_to_m_s(250.0);
        let run = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| curve_response(&s, speed, 70, 5).unwrap())
        };
        let (one, two) = (run(1), run(2));
        assert_eq!(one, two);
        assert_eq!(one.axes.len(), 2);
        assert_eq!(one.axes[0].scheme, Scheme::EulerMaruyama); // lateral has parametric noise
        assert_eq!(one.axes[1].scheme, Scheme::VanLoan);
        let dir = tempfile::tempdir().unwrap();
        write_curve_response(&one, &s, dir.path(), false).unwrap();
        for f in [
            "covariance.parquet",
            "psd.parquet",
            "target_psd.parquet",
            "exceedance.parquet",
        ] {
            assert!(dir.path().join(f).exists());
        }
        // Below the existence boundary the lateral axis is skipped with the reason.
        let low = curve_response(&s, crate::units::km_h_to_m_s(100.0), 4, 5).unwrap();
        assert_eq!(low.axes.len(), 1);
        assert!(
            low.skipped[0].1.contains("no equilibrium"),
            "{:?}",
            low.skipped
        );
    }
}
