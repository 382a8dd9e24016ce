//! The files of `maglev pem`: `sigma.parquet`, `evolutionary_psd.parquet`, `exceedance.parquet`
//! (and `sigma_mc.parquet` of a Monte Carlo comparison), with their plots.

use std::path::{Path, PathBuf};

use super::PemReport;
use super::ensemble::EnsembleSigma;
use super::setup::PemSetup;
use crate::analysis::first_passage::NonStationaryGaussian;
use crate::analysis::welch::chi2_interval;
use crate::error::{Error, Result};
use crate::output::parquet::{ColumnData, ColumnSpec, write_table};
use crate::output::table::Table;
use crate::output::{Metadata, RunInfo};
use crate::pem::gaussian::nu0_plus_hz;
use crate::scenario::{AnalysisConfig, Barrier};
use crate::tasks::passage_levels::{Level, nonstationary_estimates, sigma_levels};
use crate::units::{m_s_to_km_h, unit};

/// Unit of a column whose unit is the row's channel's (`quantity_unit`).
pub(crate) const PER_ROW: &str = "per_row";

/// Confidence level of the Monte Carlo band.
pub const MC_CONFIDENCE: f64 = 0.95;

fn common(md: &mut Metadata, r: &PemReport, setup: &PemSetup) {
    md.set_f64("speed_m_s", Some(r.response.speed_m_s))
        .set_f64("speed_km_h", Some(m_s_to_km_h(r.response.speed_m_s)))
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
    let cols = [
        ColumnSpec::f64("t_s", unit::S),
        ColumnSpec::utf8("channel"),
        ColumnSpec::utf8("quantity_unit"),
        ColumnSpec::f64("mean", PER_ROW),
        ColumnSpec::f64("sigma", PER_ROW),
        ColumnSpec::f64("sigma_dot", PER_ROW),
        ColumnSpec::f64("nu0_plus_hz", unit::HZ),
    ];
    let (mut t, mut ch, mut qu, mut mean, mut sig, mut sigd, mut nu) =
        (vec![], vec![], vec![], vec![], vec![], vec![], vec![]);
    for (c, spec) in resp.channels.iter().enumerate() {
        for k in 0..resp.t_s.len() {
            let (s, sd) = (resp.variance[c][k].sqrt(), resp.rate_variance[c][k].sqrt());
            t.push(resp.t_s[k]);
            ch.push(spec.name.clone());
            qu.push(spec.unit.to_string());
            mean.push(r.mean[c][k]);
            sig.push(s);
            sigd.push(sd);
            nu.push(nu0_plus_hz(s, sd));
        }
    }
    let path = dir.join("sigma.parquet");
    write_table(
        &path,
        &cols,
        vec![
            ColumnData::F64(t),
            ColumnData::Utf8(ch),
            ColumnData::Utf8(qu),
            ColumnData::F64(mean),
            ColumnData::F64(sig),
            ColumnData::F64(sigd),
            ColumnData::F64(nu),
        ],
        &md,
        force,
    )?;
    files.push(path);

    // evolutionary_psd.parquet
    let mut md = Metadata::for_run("evolutionary_psd", info);
    common(&mut md, r, setup);
    md.set("psd_convention", "one-sided, per Hz")
        .set("frequency_unit", unit::HZ)
        .set(
            "psd_definition",
            "S(t, f_k) = sigma_k^2 [h^c(t)^2 + h^s(t)^2] / df_k, line k at f_k = v n_k of width df_k = v dn_k",
        );
    let cols = [
        ColumnSpec::f64("t_s", unit::S),
        ColumnSpec::utf8("channel"),
        ColumnSpec::utf8("quantity_unit"),
        ColumnSpec::f64("frequency_hz", unit::HZ),
        ColumnSpec::f64("bandwidth_hz", unit::HZ),
        ColumnSpec::f64("psd", PER_ROW),
    ];
    let (mut t, mut ch, mut qu, mut f, mut bw, mut p) =
        (vec![], vec![], vec![], vec![], vec![], vec![]);
    let v = resp.speed_m_s;
    for (e, &c) in resp.epsd_channels.iter().enumerate() {
        let spec = &resp.channels[c];
        for (j, &k) in resp.epsd_t_index.iter().enumerate() {
            for (l, line) in resp.lines.iter().enumerate() {
                t.push(resp.t_s[k]);
                ch.push(spec.name.clone());
                qu.push(crate::units::psd_unit(spec.unit, unit::HZ));
                f.push(line.frequency_hz(v));
                bw.push(line.width_hz(v));
                p.push(resp.epsd[l][e][j]);
            }
        }
    }
    let path = dir.join("evolutionary_psd.parquet");
    write_table(
        &path,
        &cols,
        vec![
            ColumnData::F64(t),
            ColumnData::Utf8(ch),
            ColumnData::Utf8(qu),
            ColumnData::F64(f),
            ColumnData::F64(bw),
            ColumnData::F64(p),
        ],
        &md,
        force,
    )?;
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
    let cols = [
        ColumnSpec::utf8("channel"),
        ColumnSpec::utf8("quantity_unit"),
        ColumnSpec::utf8("barrier"),
        ColumnSpec::utf8("level_kind"),
        ColumnSpec::f64("threshold", PER_ROW),
        ColumnSpec::f64_nullable("level_sigma", unit::ONE),
        ColumnSpec::f64("duration_s", unit::S),
        ColumnSpec::f64("p_poisson_nonstationary", unit::ONE),
        ColumnSpec::f64("p_vanmarcke_nonstationary", unit::ONE),
        ColumnSpec::f64("window_mean", PER_ROW),
        ColumnSpec::f64("window_sigma", PER_ROW),
    ];
    #[allow(clippy::type_complexity)]
    let mut rows: Vec<(
        String,
        String,
        Barrier,
        bool,
        f64,
        Option<f64>,
        f64,
        f64,
        f64,
        f64,
    )> = Vec::new();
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
            let (barrier, b, k) = (level.barrier, level.threshold, level.level_sigma);
            rows.push((
                spec.name.clone(),
                spec.unit.to_string(),
                barrier,
                k.is_some(),
                b,
                k,
                pp,
                pv,
                mbar,
                sbar,
            ));
        }
    }
    let path = dir.join("exceedance.parquet");
    write_table(
        &path,
        &cols,
        vec![
            ColumnData::Utf8(rows.iter().map(|r| r.0.clone()).collect()),
            ColumnData::Utf8(rows.iter().map(|r| r.1.clone()).collect()),
            ColumnData::Utf8(rows.iter().map(|r| r.2.as_str().to_string()).collect()),
            ColumnData::Utf8(
                rows.iter()
                    .map(|r| if r.3 { "sigma_grid" } else { "limit" }.to_string())
                    .collect(),
            ),
            ColumnData::F64(rows.iter().map(|r| r.4).collect()),
            ColumnData::F64Opt(rows.iter().map(|r| r.5).collect()),
            ColumnData::F64(vec![duration; rows.len()]),
            ColumnData::F64(rows.iter().map(|r| r.6).collect()),
            ColumnData::F64(rows.iter().map(|r| r.7).collect()),
            ColumnData::F64(rows.iter().map(|r| r.8).collect()),
            ColumnData::F64(rows.iter().map(|r| r.9).collect()),
        ],
        &md,
        force,
    )?;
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
    let cols = [
        ColumnSpec::f64("t_s", unit::S),
        ColumnSpec::utf8("channel"),
        ColumnSpec::utf8("quantity_unit"),
        ColumnSpec::f64("mean", PER_ROW),
        ColumnSpec::f64("sigma", PER_ROW),
        ColumnSpec::f64("sigma_low", PER_ROW),
        ColumnSpec::f64("sigma_high", PER_ROW),
        ColumnSpec::f64("sigma_dot", PER_ROW),
        ColumnSpec::i64("n"),
    ];
    let (mut t, mut ch, mut qu, mut mean, mut s, mut lo, mut hi, mut sd) = (
        vec![],
        vec![],
        vec![],
        vec![],
        vec![],
        vec![],
        vec![],
        vec![],
    );
    let nu = (e.n - 1) as f64;
    for (c, spec) in e.channels.iter().enumerate() {
        for k in 0..e.t_s.len() {
            let v = e.variance[c][k];
            let (l, h) = if v > 0.0 {
                chi2_interval(v, nu, MC_CONFIDENCE)
            } else {
                (0.0, 0.0)
            };
            t.push(e.t_s[k]);
            ch.push(spec.name.clone());
            qu.push(spec.unit.to_string());
            mean.push(e.mean[c][k]);
            s.push(v.sqrt());
            lo.push(l.sqrt());
            hi.push(h.sqrt());
            sd.push(e.rate_variance[c][k].sqrt());
        }
    }
    let rows = t.len();
    write_table(
        path,
        &cols,
        vec![
            ColumnData::F64(t),
            ColumnData::Utf8(ch),
            ColumnData::Utf8(qu),
            ColumnData::F64(mean),
            ColumnData::F64(s),
            ColumnData::F64(lo),
            ColumnData::F64(hi),
            ColumnData::F64(sd),
            ColumnData::I64(vec![e.n as i64; rows]),
        ],
        &md,
        force,
    )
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
