//! The most probable failing realisation of a target (methods.md §3): its guideway profile, the
//! line spectrum of that profile against the target spectrum, and the passage's time series.
//!
//! The profile is one period of harmonics, so its exact spectrum is a line spectrum: harmonic k
//! (the m-th with σ_k² > 0) carries the variance σ_k²(u_{2m}² + u_{2m+1}²)/2, a density
//! σ_k²(u_{2m}² + u_{2m+1}²)/(2Δn) per cycle/m at n_k = k/L (Δn = 1/L) against the target σ_k²/Δn;
//! their ratio (u_{2m}² + u_{2m+1}²)/2 (mean 1, Exp(1) over realisations) says which
//! wavelengths the failing guideway amplifies.

use std::path::{Path, PathBuf};

use super::{PassageOfNormals, TargetResult};
use crate::error::Result;
use crate::output::{Metadata, PsdAxis, RowTable, RunInfo};
use crate::units::unit;

/// One line of the design point's line spectrum: harmonic k at n_k = k/L.
struct SpectralLine {
    n_cyc_m: f64,
    psd: f64,
    target_psd: f64,
    ratio: f64,
}

/// The files of target `i`'s design point (none if no sample failed).
pub(super) fn write(
    dir: &Path,
    i: usize,
    t: &TargetResult,
    model: &PassageOfNormals,
    info: &RunInfo,
    force: bool,
) -> Result<Vec<PathBuf>> {
    let (Some(design), Some(dp)) = (&t.design, &t.result.design_point) else {
        return Ok(Vec::new());
    };
    let name = |what: &str| dir.join(format!("design_point_{i}_{what}.parquet"));
    let common = |kind: &str| {
        let mut md = Metadata::for_run(kind, info);
        md.set("target_channel", &t.limit.channel)
            .set("target_barrier", t.limit.barrier.as_str())
            .set_f64("target_threshold", Some(t.limit.threshold))
            .set_f64("design_point_norm", Some(dp.norm))
            .set_f64("design_point_g", Some(dp.g))
            .set_usize("design_point_level", Some(dp.level))
            .set_f64("speed_m_s", Some(model.speed_m_s))
            .set(
                "design_point",
                "the failing sample of smallest |u| (highest likelihood) among all levels",
            );
        md
    };
    let mut files = Vec::new();

    // the profile, as the passage saw it (with its lead-in taper)
    let p = &design.profile;
    let grid = *p.grid();
    let path = name("profile");
    let mut md = common("irregularity");
    md.set("srm_amplitudes", "random")
        .set_f64("profile_length_m", Some(grid.length_m()))
        .set_f64("profile_dx_m", Some(grid.dx_m));
    // one row per sample j of the profile grid
    let samples: Vec<usize> = (0..grid.n).collect();
    RowTable::new()
        .f64("x_m", unit::M, |&j: &usize| {
            grid.x_start_m + j as f64 * grid.dx_m
        })
        .f64("irregularity_m", unit::M, |&j| p.values()[j])
        .f64("slope", unit::ONE, |&j| p.slopes()[j])
        .write(&path, &samples, &md, force)?;
    files.push(path);

    // its line spectrum against the target
    let dn = 1.0 / grid.length_m();
    let mut lines = Vec::new();
    let mut pairs = dp.u.chunks_exact(2);
    for (k, &s2) in design.harmonic_variances_m2.iter().enumerate() {
        if s2 > 0.0 {
            let ab = pairs.next().expect("one pair per harmonic");
            let r = 0.5 * (ab[0] * ab[0] + ab[1] * ab[1]);
            lines.push(SpectralLine {
                n_cyc_m: k as f64 * dn,
                psd: s2 * r / dn,
                target_psd: s2 / dn,
                ratio: r,
            });
        }
    }
    let path = name("spectrum");
    let mut md = common("psd");
    md.set_psd_convention(PsdAxis::PerCycleM, "periodogram")
        .set(
            "quantity",
            "vertical irregularity of the most probable failing guideway (one period, untapered)",
        )
        .set("quantity_unit", unit::M)
        .set(
            "psd_unit",
            crate::units::psd_unit(unit::M, unit::CYCLE_PER_M),
        )
        .set_f64("dx_m", Some(grid.dx_m))
        .set_usize("n_samples", Some(grid.n))
        .set_f64("analysis_x_start_m", Some(grid.x_start_m))
        .set_f64("analysis_x_end_m", Some(grid.x_start_m + grid.length_m()))
        .set("window", "boxcar")
        .set_usize("nperseg", Some(grid.n))
        .set_usize("noverlap", Some(0))
        .set_f64("overlap_fraction", Some(0.0))
        .set_usize("nfft", Some(grid.n))
        .set("detrend", "none")
        .set("average", "none")
        .set_usize("n_segments", Some(1))
        .set_f64("frequency_resolution", Some(dn))
        .set_f64("bin_spacing", Some(dn))
        .set_f64("enbw", Some(dn))
        .set_f64("edof", Some(2.0))
        .set("mean_handling", "none")
        .set(
            "line_spectrum",
            "exact: harmonic k carries sigma_k^2*(u_a^2+u_b^2)/2; target_psd = sigma_k^2/dn; \
             ratio = (u_a^2+u_b^2)/2",
        )
        .fill_missing_psd_keys();
    let psd_unit = md.get("psd_unit").expect("set");
    RowTable::new()
        .f64("n_cyc_m", unit::CYCLE_PER_M, |l: &SpectralLine| l.n_cyc_m)
        .f64("wavelength_m", unit::M, |l| 1.0 / l.n_cyc_m)
        .f64("psd", psd_unit, |l| l.psd)
        .f64("target_psd", psd_unit, |l| l.target_psd)
        .f64("ratio", unit::ONE, |l| l.ratio)
        .write(&path, &lines, &md, force)?;
    files.push(path.clone());
    let picture = dir.join(format!("design_point_{i}_spectrum.png"));
    crate::plot::plot_file(&path, &picture)?;
    files.push(picture);

    // the passage
    if let Ok(r) = &design.passage {
        let path = name("timeseries");
        let mut md = common("time_series");
        md.set_f64("time_step_s", Some(r.dt_s))
            .set_f64("analysis_t_start_s", Some(model.window_start_s));
        // one row per sample k, one column per channel (`data[c][k]`)
        let samples: Vec<usize> = (0..r.t_s.len()).collect();
        let table = RowTable::new().f64("t_s", unit::S, |&k: &usize| r.t_s[k]);
        r.channels
            .iter()
            .zip(&r.data)
            .fold(table, |table, (c, x)| table.f64(&c.name, c.unit, |&k| x[k]))
            .write(&path, &samples, &md, force)?;
        files.push(path);
    }
    Ok(files)
}
