//! The files of `maglev pem`: `sigma.parquet`, `evolutionary_psd.parquet`, `exceedance.parquet`
//! (and `sigma_mc.parquet` of a Monte Carlo comparison), with their plots.

use std::path::{Path, PathBuf};

use super::PemReport;
use super::ensemble::EnsembleSigma;
use super::setup::PemSetup;
use crate::analysis::first_passage::NonStationaryGaussian;
use crate::analysis::welch::chi2_interval;
use crate::error::{Error, Result};
use crate::output::table::Table;
use crate::output::{Metadata, PER_ROW, RowTable, RunInfo};
use crate::pem::gaussian::nu0_plus_hz;
use crate::scenario::AnalysisConfig;
use crate::tasks::passage_levels::{Level, nonstationary_estimates, sigma_levels};
use crate::units::{speed_label_km_h, unit};
use crate::vehicle::ChannelSpec;

/// Confidence level of the Monte Carlo band.
pub const MC_CONFIDENCE: f64 = 0.95;

/// One row of `sigma.parquet`: a channel's mean, σ and σ_ẏ at one instant.
struct SigmaRow<'a> {
    t_s: f64,
    channel: &'a ChannelSpec,
    mean: f64,
    sigma: f64,
    sigma_dot: f64,
}

/// One row of `evolutionary_psd.parquet`: a channel's line at one instant.
struct EpsdRow<'a> {
    t_s: f64,
    channel: &'a ChannelSpec,
    frequency_hz: f64,
    bandwidth_hz: f64,
    psd: f64,
}

/// One row of the pem `exceedance.parquet`: a level of a channel with its non-stationary
/// Poisson and Vanmarcke estimates and the window's mean and σ.
struct LevelRow<'a> {
    channel: &'a ChannelSpec,
    level: Level,
    p_poisson: f64,
    p_vanmarcke: f64,
    window_mean: f64,
    window_sigma: f64,
}

/// One row of `sigma_mc.parquet`: the ensemble's mean, σ with its χ² interval (as variances)
/// and σ_ẏ² of a channel at one instant.
struct EnsembleRow<'a> {
    t_s: f64,
    channel: &'a ChannelSpec,
    mean: f64,
    variance: f64,
    interval: (f64, f64),
    rate_variance: f64,
}

fn common(md: &mut Metadata, r: &PemReport, setup: &PemSetup) {
    md.set_f64("speed_m_s", Some(r.response.speed_m_s))
        .set_f64("speed_km_h", Some(speed_label_km_h(r.response.speed_m_s)))
        .set_f64("time_step_s", Some(setup.system.guideway.dt_s()))
        .set_f64("analysis_t_start_s", Some(r.window_start_s))
        .set_f64("line_spacing_q", Some(r.spacing_q))
        .set_usize("pem_lines", Some(r.response.lines.len()))
        .set_usize("pem_cells", Some(r.cells))
        .set("spectrum_id", setup.spectrum_id.clone())
        .set(
            "vehicle_model",
            if setup.linearised {
                "maglev car linearised about the levitation equilibrium (tangent k_h, k_hdot; no current clamping)"
            } else {
                "linear"
            },
        )
        .set_f64("clamp_probability", Some(r.clamp_probability))
        .set(
            "method",
            "pseudo-excitation (methods.md §2): sigma^2(t) = sum_k [h_k^c(t)^2 + h_k^s(t)^2]",
        )
        .set(
            "mean_definition",
            "smooth passage of the scenario's (nonlinear) vehicle on the same time grid",
        );
}

/// Writes every table and plot; returns the paths.
pub(super) fn write_all(
    dir: &Path,
    r: &PemReport,
    setup: &PemSetup,
    analysis: &AnalysisConfig,
    info: &RunInfo,
    compare: Option<&Path>,
    force: bool,
) -> Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    let resp = &r.response;
    let dt = if resp.t_s.len() > 1 {
        resp.t_s[1] - resp.t_s[0]
    } else {
        1.0
    };

    // sigma.parquet: per channel and time
    let mut md = Metadata::for_run("pem_sigma", info);
    common(&mut md, r, setup);
    let mut rows = Vec::new();
    for (c, spec) in resp.channels.iter().enumerate() {
        for k in 0..resp.t_s.len() {
            rows.push(SigmaRow {
                t_s: resp.t_s[k],
                channel: spec,
                mean: r.mean[c][k],
                sigma: resp.variance[c][k].sqrt(),
                sigma_dot: resp.rate_variance[c][k].sqrt(),
            });
        }
    }
    let table = RowTable::new()
        .f64("t_s", unit::S, |r: &SigmaRow| r.t_s)
        .text("channel", |r| r.channel.name.clone())
        .text("quantity_unit", |r| r.channel.unit.to_string())
        .f64("mean", PER_ROW, |r| r.mean)
        .f64("sigma", PER_ROW, |r| r.sigma)
        .f64("sigma_dot", PER_ROW, |r| r.sigma_dot)
        .f64("nu0_plus_hz", unit::HZ, |r| {
            nu0_plus_hz(r.sigma, r.sigma_dot)
        });
    let path = dir.join("sigma.parquet");
    table.write(&path, &rows, &md, force)?;
    files.push(path);

    // evolutionary_psd.parquet
    let mut md = Metadata::for_run("evolutionary_psd", info);
    common(&mut md, r, setup);
    md.set("psd_convention", "one-sided, per Hz")
        .set("frequency_unit", unit::HZ)
        .set("frequency_column", "frequency_hz")
        .set("quantity_unit", PER_ROW)
        .set("psd_unit", PER_ROW)
        .set("estimator", "analytic")
        .set("scaling", "density")
        .set(
            "psd_definition",
            "S(t, f_k) = sigma_k^2 [h^c(t)^2 + h^s(t)^2] / df_k, line k at f_k = v n_k of width df_k = v dn_k",
        );
    let mut rows = Vec::new();
    let v = resp.speed_m_s;
    for (e, &c) in resp.epsd_channels.iter().enumerate() {
        let spec = &resp.channels[c];
        for (j, &k) in resp.epsd_t_index.iter().enumerate() {
            for (l, line) in resp.lines.iter().enumerate() {
                rows.push(EpsdRow {
                    t_s: resp.t_s[k],
                    channel: spec,
                    frequency_hz: line.frequency_hz(v),
                    bandwidth_hz: line.width_hz(v),
                    psd: resp.epsd[l][e][j],
                });
            }
        }
    }
    let table = RowTable::new()
        .f64("t_s", unit::S, |r: &EpsdRow| r.t_s)
        .text("channel", |r| r.channel.name.clone())
        .text("quantity_unit", |r| r.channel.unit.to_string())
        .text("psd_unit", |r| {
            crate::units::psd_unit(r.channel.unit, unit::HZ)
        })
        .f64("frequency_hz", unit::HZ, |r| r.frequency_hz)
        .f64("bandwidth_hz", unit::HZ, |r| r.bandwidth_hz)
        .per_row("psd", "psd_unit", |r| r.psd);
    let path = dir.join("evolutionary_psd.parquet");
    table.write(&path, &rows, &md, force)?;
    files.push(path);

    // exceedance.parquet
    let k0 = resp.t_s.partition_point(|&t| t < r.window_start_s);
    let mut md = Metadata::for_run("pem_exceedance", info);
    common(&mut md, r, setup);
    md.set(
        "estimator",
        "non-stationary Poisson and Vanmarcke (analysis.md §9.5) over the analysis window, from \
         the exact mu(t), sigma(t), sigma_dot(t); sigma-levels k sigma(t*) beyond the \
         barrier-side extreme mu(t*) of the mean, as in maglev run; Vanmarcke's delta_e from the \
         window-averaged spectral moments",
    );
    let mut rows = Vec::new();
    let duration = (resp.t_s.len() - k0) as f64 * dt;
    for (c, spec) in resp.channels.iter().enumerate() {
        let mu = &r.mean[c][k0..];
        let n = mu.len().max(1) as f64;
        let mbar = mu.iter().sum::<f64>() / n;
        // the random part's window σ (as run's `sigma`: the time average of σ²(t))
        let sbar = (resp.variance[c][k0..].iter().sum::<f64>() / n).sqrt();
        let variance = &resp.variance[c][k0..];
        let rate_variance = &resp.rate_variance[c][k0..];
        let sigma_t: Vec<f64> = variance.iter().map(|v| v.max(0.0).sqrt()).collect();
        let g = NonStationaryGaussian::new(
            dt,
            mu.to_vec(),
            sigma_t.clone(),
            rate_variance.iter().map(|v| v.max(0.0).sqrt()).collect(),
        )?;
        let delta_e = window_delta_e(variance, rate_variance, &resp.first_moment[c][k0..]);
        let mut levels = sigma_levels(
            analysis.barrier(&spec.name),
            &analysis.levels_sigma,
            mu,
            &sigma_t,
            sbar,
        );
        levels.extend(
            analysis
                .limits
                .iter()
                .filter(|l| l.channel == spec.name)
                .map(|l| Level {
                    barrier: l.barrier,
                    threshold: l.threshold,
                    level_sigma: None,
                }),
        );
        for level in levels {
            let (pp, pv) = nonstationary_estimates(&level, &g, delta_e);
            rows.push(LevelRow {
                channel: spec,
                level,
                p_poisson: pp,
                p_vanmarcke: pv,
                window_mean: mbar,
                window_sigma: sbar,
            });
        }
    }
    let table = RowTable::new()
        .text("channel", |r: &LevelRow| r.channel.name.clone())
        .text("quantity_unit", |r| r.channel.unit.to_string())
        .text("barrier", |r| r.level.barrier.as_str().to_string())
        .text("level_kind", |r| {
            if r.level.level_sigma.is_some() {
                "sigma_grid"
            } else {
                "limit"
            }
            .to_string()
        })
        .f64("threshold", PER_ROW, |r| r.level.threshold)
        .f64_opt("level_sigma", unit::ONE, |r| r.level.level_sigma)
        .f64("duration_s", unit::S, move |_| duration)
        .f64("p_poisson_nonstationary", unit::ONE, |r| r.p_poisson)
        .f64("p_vanmarcke_nonstationary", unit::ONE, |r| r.p_vanmarcke)
        .f64("window_mean", PER_ROW, |r| r.window_mean)
        .f64("window_sigma", PER_ROW, |r| r.window_sigma);
    let path = dir.join("exceedance.parquet");
    table.write(&path, &rows, &md, force)?;
    files.push(path);

    for (name, what) in [("sigma", "sigma"), ("evolutionary_psd", "evolutionary_psd")] {
        for ext in ["png", "svg"] {
            let picture = dir.join(format!("{name}.{ext}"));
            let input = dir.join(format!("{what}.parquet"));
            match (what, compare) {
                ("sigma", Some(mc)) => crate::plot::pem::plot_sigma_compare(&input, mc, &picture)?,
                _ => crate::plot::plot_file(&input, &picture)?,
            }
            files.push(picture);
        }
    }
    Ok(files)
}

/// Writes the ensemble as `sigma_mc.parquet`: t_s, channel, mean, sigma and its χ² interval.
pub fn write_ensemble(path: &Path, e: &EnsembleSigma, info: &RunInfo, force: bool) -> Result<()> {
    let mut md = Metadata::for_run("pem_sigma_mc", info);
    md.set_f64("confidence_level", Some(MC_CONFIDENCE))
        .set_f64("clamped_fraction", Some(e.clamped_fraction));
    let nu = (e.n - 1) as f64;
    let mut rows = Vec::new();
    for (c, spec) in e.channels.iter().enumerate() {
        for k in 0..e.t_s.len() {
            let v = e.variance[c][k];
            rows.push(EnsembleRow {
                t_s: e.t_s[k],
                channel: spec,
                mean: e.mean[c][k],
                variance: v,
                interval: if v > 0.0 {
                    chi2_interval(v, nu, MC_CONFIDENCE)
                } else {
                    (0.0, 0.0)
                },
                rate_variance: e.rate_variance[c][k],
            });
        }
    }
    let n = e.n as i64;
    let table = RowTable::new()
        .f64("t_s", unit::S, |r: &EnsembleRow| r.t_s)
        .text("channel", |r| r.channel.name.clone())
        .text("quantity_unit", |r| r.channel.unit.to_string())
        .f64("mean", PER_ROW, |r| r.mean)
        .f64("sigma", PER_ROW, |r| r.variance.sqrt())
        .f64("sigma_low", PER_ROW, |r| r.interval.0.sqrt())
        .f64("sigma_high", PER_ROW, |r| r.interval.1.sqrt())
        .f64("sigma_dot", PER_ROW, |r| r.rate_variance.sqrt())
        .i64("n", move |_| n);
    table.write(path, &rows, &md, force)
}

/// The `sigma_mc.parquet` of folder `dir` (checked to be one), for `--compare-run`.
pub(super) fn ensemble_file(dir: &Path) -> Result<PathBuf> {
    let path = dir.join("sigma_mc.parquet");
    let t = Table::read(&path)?;
    if t.meta("file_kind")? != "pem_sigma_mc" {
        return Err(Error::bad_file(
            &path,
            "file_kind",
            "--compare-run needs a folder with the sigma_mc.parquet of `maglev pem --monte-carlo N`",
        ));
    }
    Ok(path)
}

/// Vanmarcke's δ_e = q^1.2 of the window (analysis.md §9.2), q² = 1 − λ₁²/(λ₀λ₂) from the
/// window averages of λ₀ = σ²(t), λ₁ = Σ f_k c_k(t) and λ₂ = σ_ẏ²(t)/(2π)² (the moments of the
/// time-averaged spectrum, as `maglev run` takes them from its Welch PSD); 1 (broadband) for a
/// channel without a random part.
fn window_delta_e(variance: &[f64], rate_variance: &[f64], first_moment: &[f64]) -> f64 {
    let avg = |x: &[f64]| x.iter().sum::<f64>() / x.len().max(1) as f64;
    let (l0, l1) = (avg(variance), avg(first_moment));
    let l2 = avg(rate_variance) / std::f64::consts::TAU.powi(2);
    let q2 = 1.0 - l1 * l1 / (l0 * l2);
    if q2.is_finite() {
        q2.clamp(0.0, 1.0).sqrt().powf(1.2)
    } else {
        1.0
    }
}
