//! `maglev curve-response`: the random response of a curved-track scenario at one speed
//! ([`crate::curved::response`]), printed as Lyapunov vs Monte Carlo covariances with z-scores and
//! written to `covariance.parquet`, `psd.parquet`, `target_psd.parquet` and `exceedance.parquet`
//! (analysis.md §16, model-curved.md §9).

use std::path::{Path, PathBuf};

use crate::curved::exceedance::{self, AxisExceedance, ExceedanceRow, exceedance_rows};
use crate::curved::params::Axis;
use crate::curved::response::{AxisCovariance, PSD_STATES, ResponseResult, curve_response};
use crate::curved::scenario::CurvedScenario;
use crate::curved::scenario::gap_channel;
use crate::curved::state_matrix::state_names;
use crate::error::{Error, Result};
use crate::output::parquet::{ColumnData, ColumnSpec};
use crate::output::{Metadata, OutputDir, PER_ROW, PsdAxis, RowTable, RunInfo, TableWriter};
use crate::units::{km_h_to_m_s, m_s_to_km_h, psd_unit, speed_label_km_h, unit};

/// The files of a curve-response folder.
const RESPONSE_FILES: [&str; 4] = [
    "covariance.parquet",
    "psd.parquet",
    "target_psd.parquet",
    "exceedance.parquet",
];

/// A `maglev curve-response` request.
#[derive(Debug, Clone, PartialEq)]
pub struct CurveResponseRequest {
    /// Curved-track scenario file.
    pub scenario: PathBuf,
    /// Vehicle speed, km/h.
    pub speed_km_h: f64,
    /// Monte Carlo paths (default: the scenario's `simulation.paths`).
    pub paths: Option<u64>,
    /// Base seed (default: the scenario's `simulation.seed`).
    pub seed: Option<u64>,
    /// Output folder of the tables (none: print only).
    pub out_dir: Option<PathBuf>,
    /// Overwrite an existing output folder.
    pub force: bool,
}

/// The response found by `maglev curve-response`.
#[derive(Debug, Clone, PartialEq)]
pub struct CurveResponseReport {
    /// Covariances, PSDs and gap tallies of the responding axes.
    pub result: ResponseResult,
}

impl CurveResponseRequest {
    /// Loads the scenario, checks the flags and the output folder, estimates and writes.
    pub fn run(&self) -> Result<CurveResponseReport> {
        let scenario = CurvedScenario::load(&self.scenario)?;
        let max_km_h = crate::limits::MAX_SPEED_KM_H;
        if !(self.speed_km_h.is_finite() && (0.0..=max_km_h).contains(&self.speed_km_h)) {
            return Err(Error::invalid(
                "--speed-km-h",
                crate::error::tidy_f64(self.speed_km_h),
                format!("must be ≥ 0 and at most {max_km_h} km/h"),
            ));
        }
        let paths = self.paths.unwrap_or(scenario.simulation.paths);
        if paths < 2 {
            return Err(Error::invalid("--paths", paths, "at least 2 paths"));
        }
        let names = RESPONSE_FILES.map(String::from);
        if let Some(dir) = &self.out_dir {
            OutputDir::check("--out", dir, self.force, &names)?;
        }
        let result = curve_response(
            &scenario,
            km_h_to_m_s(self.speed_km_h),
            paths,
            self.seed.unwrap_or(scenario.simulation.seed),
        )?;
        if let Some(dir) = &self.out_dir {
            OutputDir::write_with("--out", dir, self.force, &names, |d| {
                write_curve_response(&result, &scenario, d, false)
            })?;
        }
        Ok(CurveResponseReport { result })
    }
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

impl CurveResponseReport {
    /// Lyapunov vs Monte Carlo table with z-scores (z against the EM chain for EM paths).
    pub fn render(&self) -> String {
        let r = &self.result;
        let mut out = format!(
            "speed {:.3} km/h, {} paths, seed {}\n{:<9} {:<14} {:<14} {:>13} {:>13} {:>13} {:>7}\n",
            m_s_to_km_h(r.speed_m_s),
            r.n_paths,
            r.seed,
            "axis",
            "row",
            "col",
            "lyapunov",
            "target",
            "monte_carlo",
            "z"
        );
        for a in &r.axes {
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
        for (axis, why) in &r.skipped {
            out += &format!("{}: skipped: {why}\n", axis.name());
        }
        out
    }
}

/// One entry (i, j) of an axis' state covariance: a row of `covariance.parquet`.
type CovarianceEntry<'a> = (&'a AxisCovariance, usize, usize);

/// One row of the PSD tables: bin k of state c of an axis.
struct PsdRow<'a> {
    channel: String,
    quantity_unit: &'static str,
    a: &'a AxisCovariance,
    c: usize,
    k: usize,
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
pub fn write_curve_response<'a>(
    result: &'a ResponseResult,
    scenario: &CurvedScenario,
    out_dir: &Path,
    force: bool,
) -> Result<()> {
    let info = RunInfo::new(&scenario.name, scenario, Some(result.seed), result.n_paths);
    let skipped = skipped_note(result);
    let mut tables = Vec::new();
    // Covariance table (analysis.md §16): the upper triangle of each axis' state covariance.
    let mut rows: Vec<CovarianceEntry> = Vec::new();
    for a in &result.axes {
        let n = a.lyapunov.nrows();
        for i in 0..n {
            for j in i..n {
                rows.push((a, i, j));
            }
        }
    }
    let name = |a: &AxisCovariance, i: usize| state_names(a.lyapunov.nrows())[i];
    let n_paths = result.n_paths as i64;
    let table = RowTable::new()
        .text("axis", |r: &CovarianceEntry| r.0.axis.name().into())
        .text("row", move |r| name(r.0, r.1).0.into())
        .text("col", move |r| name(r.0, r.2).0.into())
        .text("unit", move |r| {
            product_unit(name(r.0, r.1).1, name(r.0, r.2).1)
        })
        .f64("lyapunov", PER_ROW, |r| r.0.lyapunov[(r.1, r.2)])
        .f64_opt("em_chain", PER_ROW, |r| {
            r.0.em_chain.as_ref().map(|p| p[(r.1, r.2)])
        })
        .f64("monte_carlo", PER_ROW, |r| r.0.monte_carlo.mean[(r.1, r.2)])
        .f64("mc_std_error", PER_ROW, |r| {
            r.0.monte_carlo.std_error[(r.1, r.2)]
        })
        // z is null where the sample fourth moment vanishes (an identically zero entry).
        .f64_opt("z", unit::ONE, |r| {
            let t = r.0.em_chain.as_ref().unwrap_or(&r.0.lyapunov)[(r.1, r.2)];
            let z = (r.0.monte_carlo.mean[(r.1, r.2)] - t) / r.0.monte_carlo.std_error[(r.1, r.2)];
            z.is_finite().then_some(z)
        })
        .text("white_noise_discretisation", |r| r.0.scheme.name().into())
        .i64("n_paths", move |_| n_paths);
    let (cols, data) = (table.columns().to_vec(), table.batch(&rows));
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
        cols,
        data,
        md,
    });

    // PSD tables: one row per (channel, bin).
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
            .set_psd_convention(PsdAxis::PerHz, estimator)
            .set("quantity", PER_ROW)
            .set("quantity_unit", PER_ROW)
            .set("psd_unit", PER_ROW)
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
            .set_welch(
                &cfg,
                result.n_record,
                segments,
                fs / cfg.nperseg as f64,
                Some(edof),
            )
            .set_welch_spacing(&cfg, fs)
            .set("mean_handling", "none");
    }
    // both PSD tables: channel, units and frequency, then the estimate
    let bins = |head: RowTable<'a, PsdRow<'a>>| {
        head.text("channel", |r: &PsdRow| r.channel.clone())
            .text("quantity_unit", |r| r.quantity_unit.into())
            .text("psd_unit", |r| psd_unit(r.quantity_unit, unit::HZ))
            .f64("frequency_hz", unit::HZ, |r| r.a.frequency_hz[r.k])
    };
    let speed_m_s = result.speed_m_s;
    let welch = bins(
        RowTable::new()
            .f64("speed_m_s", unit::M_PER_S, move |_: &PsdRow| speed_m_s)
            // an ensemble row belongs to no realisation
            .i64("realization", |_| -1),
    )
    .per_row("psd", "psd_unit", |r| r.a.psd_welch[r.c][r.k]);
    tables.push(Pending {
        path: out_dir.join("psd.parquet"),
        cols: welch.columns().to_vec(),
        data: welch.batch(&prow),
        md,
    });
    let analytic = bins(RowTable::new()).per_row("psd", "psd_unit", |r| r.a.psd_analytic[r.c][r.k]);
    tables.push(Pending {
        path: out_dir.join("target_psd.parquet"),
        cols: analytic.columns().to_vec(),
        data: analytic.batch(&prow),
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
    let rows: Vec<(&AxisExceedance, &ExceedanceRow)> = axes
        .iter()
        .flat_map(|a| a.rows.iter().map(move |r| (a, r)))
        .collect();
    let table = exceedance_columns(result.speed_m_s, duration_s);
    let (cols, data) = (table.columns().to_vec(), table.batch(&rows));
    let mut md = Metadata::for_run("exceedance", info);
    md.set_f64("confidence_level", Some(a.confidence_level))
        .set("barrier", PER_ROW)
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

/// The columns of `exceedance.parquet` (those of `maglev run`'s table) for the rows of every
/// axis at one speed: the gap deviations are stationary, with zero mean and no failed paths.
fn exceedance_columns<'a>(
    speed_m_s: f64,
    duration_s: f64,
) -> RowTable<'a, (&'a AxisExceedance<'a>, &'a ExceedanceRow)> {
    let m = unit::M;
    let gev = |i: usize| {
        move |r: &(&AxisExceedance, &ExceedanceRow)| {
            r.1.gev.as_ref().ok().map(|g| [g.0, g.1, g.2][i])
        }
    };
    RowTable::new()
        .f64(
            "speed_km_h",
            unit::KM_PER_H,
            move |_: &(&AxisExceedance, &ExceedanceRow)| speed_label_km_h(speed_m_s),
        )
        .f64("speed_m_s", unit::M_PER_S, move |_| speed_m_s)
        .text("channel", |r| gap_channel(r.0.axis))
        .text("quantity_unit", move |_| m.to_string())
        .text("barrier", |r| r.1.level.barrier.as_str().into())
        .text("level_source", |r| {
            if r.1.level.level_sigma.is_some() {
                "sigma_grid"
            } else {
                "limit"
            }
            .into()
        })
        .f64("threshold", m, |r| r.1.level.threshold)
        .f64_opt("level_sigma", unit::ONE, |r| r.1.level.level_sigma)
        .f64("duration_s", unit::S, move |_| duration_s)
        .i64("n_runs", |r| r.1.n_runs as i64)
        .i64("n_failed", |_| 0)
        .i64("k_exceed", |r| r.1.k_exceed as i64)
        .f64("p_mc", unit::ONE, |r| {
            r.1.k_exceed as f64 / r.1.n_runs as f64
        })
        .f64("wilson_low", unit::ONE, |r| r.1.wilson.0)
        .f64("wilson_high", unit::ONE, |r| r.1.wilson.1)
        .f64("cp_low", unit::ONE, |r| r.1.clopper_pearson.0)
        .f64("cp_high", unit::ONE, |r| r.1.clopper_pearson.1)
        .f64_opt("upcrossing_rate_counted_hz", unit::HZ, |r| {
            Some(r.1.counted_rate_hz)
        })
        .f64("upcrossing_rate_rice_stationary_hz", unit::HZ, |r| {
            r.1.rice_rate_hz
        })
        .f64("p_poisson_stationary", unit::ONE, |r| r.1.p_poisson)
        .f64("p_vanmarcke_stationary", unit::ONE, |r| r.1.p_vanmarcke)
        // stationary response: the non-stationary estimates are the stationary ones
        .f64("p_poisson_nonstationary", unit::ONE, |r| r.1.p_poisson)
        .f64("p_vanmarcke_nonstationary", unit::ONE, |r| r.1.p_vanmarcke)
        .f64_opt("p_gev", unit::ONE, gev(0))
        .f64_opt("p_gev_low", unit::ONE, gev(1))
        .f64_opt("p_gev_high", unit::ONE, gev(2))
        .text_opt("gev_note", |r| r.1.gev.as_ref().err().cloned())
        .f64("mean", m, |_| 0.0)
        .f64("sigma", m, |r| r.0.gap.sigma)
        .f64("nu0_plus_hz", unit::HZ, |r| r.0.gap.nu0_plus_hz())
        .f64("q_vanmarcke", unit::ONE, |r| r.0.gap.q_vanmarcke())
        .f64("moment_f_low_hz", unit::HZ, |_| 0.0)
        .f64("moment_f_high_hz", unit::HZ, |r| r.0.gap.f_high_hz)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::curved::scenario::bundled as scenario;
    use crate::curved::stochastic::{AxisNoise, Scheme};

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
