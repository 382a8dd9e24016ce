//! `maglev pem`: the non-stationary random response of a passage by the pseudo-excitation method
//! (methods.md §2) — σ(t), σ_ẏ(t), ν₀⁺(t), the evolutionary PSD and the non-stationary
//! first-passage estimates, with no sampling error, for the linear(ised) system.

mod ensemble;
mod setup;
mod tables;

use std::path::PathBuf;
use std::time::Instant;

use serde::Serialize;

pub use ensemble::{EnsembleSigma, monte_carlo_sigma};
pub use setup::PemSetup;

use super::Progress;
use crate::error::{Error, Result};
use crate::output::RunInfo;
use crate::output::parquet::check_output_path;
use crate::pem::gaussian::clamp_probability;
use crate::pem::{Line, PemOptions, PemResponse, pseudo_excitation};
use crate::scenario::Scenario;
use crate::spectra::Catalogue;
use crate::units::m_s_to_km_h;

/// Default number of lines (at most; all cells when there are fewer).
pub const DEFAULT_LINES: usize = 160;

/// Evolutionary-PSD times kept per passage (at most).
const EPSD_TIMES: usize = 400;

/// A `maglev pem` request.
#[derive(Debug, Clone, PartialEq)]
pub struct PemRequest {
    /// Scenario file.
    pub scenario: PathBuf,
    /// Speed [m/s].
    pub speed_m_s: f64,
    /// Lines (at most).
    pub lines: usize,
    /// Output folder.
    pub out_dir: PathBuf,
    /// Overwrite existing outputs.
    pub force: bool,
    /// A folder with a Monte Carlo `sigma_mc.parquet` whose band the σ(t) plot shows.
    pub compare_run: Option<PathBuf>,
    /// Also run this many Monte Carlo passages (realisations 0…N−1 of `seed`, as `maglev run`)
    /// and write their σ(t) as `sigma_mc.parquet` (the band of the plot).
    pub monte_carlo: Option<u64>,
    /// Seed of those passages.
    pub seed: u64,
}

/// What `maglev pem` computed.
#[derive(Debug, Clone)]
pub struct PemReport {
    /// Scenario name.
    pub scenario_name: String,
    /// The response.
    pub response: PemResponse,
    /// The mean μ(t) per channel (smooth passage of the scenario's own vehicle).
    pub mean: Vec<Vec<f64>>,
    /// Cells of the synthesiser in the band (the lines of an exact PEM).
    pub cells: usize,
    /// Line spacing q of the grouping (0: one line per cell).
    pub spacing_q: f64,
    /// Largest time average over the analysis window, over the magnets, of the probability that
    /// the PD law would clamp the current (0 for a sprung mass).
    pub clamp_probability: f64,
    /// Start of the analysis window [s].
    pub window_start_s: f64,
    /// Wall time of the passages [s].
    pub elapsed_s: f64,
    /// Wall time of the Monte Carlo passages, if run [s].
    pub monte_carlo_elapsed_s: Option<f64>,
    /// Fraction of magnet-steps the Monte Carlo passages spent clamped, if run.
    pub monte_carlo_clamped_fraction: Option<f64>,
    /// Files written.
    pub files: Vec<PathBuf>,
}

#[derive(Serialize)]
struct Resolved<'a> {
    scenario: &'a Scenario,
    speed_m_s: f64,
    lines: usize,
    channels: &'a [String],
    method: &'static str,
}

/// The output files of a PEM run, in writing order.
const FILES: [&str; 3] = ["sigma", "evolutionary_psd", "exceedance"];

/// The PEM response of `scenario` at `speed_m_s` with at most `lines` lines, for `channels`
/// (the evolutionary PSD of all of them). Returns the set-up, the response and q.
pub fn pem_response(
    scenario: &Scenario,
    catalogue: &Catalogue,
    speed_m_s: f64,
    lines: usize,
    channels: &[String],
    progress: &dyn Progress,
) -> Result<(PemSetup, PemResponse, f64)> {
    let setup = PemSetup::new(scenario, catalogue, speed_m_s)?;
    let (q, lines): (f64, Vec<Line>) = setup.lines(lines)?;
    let n_t = (setup
        .system
        .cfg
        .timeline(
            scenario.build_vehicle()?.point_offsets_m(),
            setup.system.guideway.length_m(),
        )
        .t_end_s
        / scenario.simulation.output_interval_s) as usize
        + 1;
    let opts = PemOptions {
        channels: channels.to_vec(),
        epsd_channels: (0..channels.len()).collect(),
        epsd_every: n_t.div_ceil(EPSD_TIMES).max(1),
    };
    progress.start(lines.len() as u64);
    let r = pseudo_excitation(&setup.system, &lines, &opts, &|n| progress.advance(n))?;
    progress.finish();
    Ok((setup, r, q))
}

impl PemRequest {
    /// Runs the lines and writes the tables and plots.
    pub fn run(&self, catalogue: &Catalogue, progress: &dyn Progress) -> Result<PemReport> {
        let scenario = Scenario::load(&self.scenario)?;
        if !(self.speed_m_s.is_finite() && self.speed_m_s > 0.0) {
            return Err(Error::invalid(
                "--speed-km-h",
                m_s_to_km_h(self.speed_m_s),
                "must be > 0",
            ));
        }
        let analysis = super::run::resolve_analysis(&scenario)?;
        let channels = analysis.channels.clone().expect("resolved");
        std::fs::create_dir_all(&self.out_dir).map_err(|e| Error::io(&self.out_dir, e))?;
        for f in FILES {
            check_output_path(&self.out_dir.join(format!("{f}.parquet")), self.force)?;
        }
        let mut compare = match &self.compare_run {
            Some(dir) => Some(tables::ensemble_file(dir)?),
            None => None,
        };
        if self.monte_carlo.is_some() {
            check_output_path(&self.out_dir.join("sigma_mc.parquet"), self.force)?;
        }
        // the magnet currents join the channels for the clamping check (not written)
        let all = scenario.channels()?;
        let mut run_channels = channels.clone();
        run_channels.extend(
            all.iter()
                .filter(|c| c.name.ends_with("_current_a") && !channels.contains(&c.name))
                .map(|c| c.name.clone()),
        );
        let (mut mc_elapsed_s, mut mc_clamped) = (None, None);
        let start = Instant::now();
        let (setup, mut response, q) = pem_response(
            &scenario,
            catalogue,
            self.speed_m_s,
            self.lines,
            &run_channels,
            progress,
        )?;
        let elapsed_s = start.elapsed().as_secs_f64();
        let smooth = setup.smooth_passage(&scenario)?;
        let mean_of = |name: &str| -> Vec<f64> {
            smooth
                .channel(name)
                .map_or_else(|| vec![0.0; response.t_s.len()], <[f64]>::to_vec)
        };
        let window_start_s = setup.system.taper_length_m / self.speed_m_s;
        let k0 = response.t_s.partition_point(|&t| t < window_start_s);
        let max_current = scenario.maglev_car().and_then(|c| c.magnet.max_current_a);
        let clamp = response
            .channels
            .iter()
            .enumerate()
            .filter(|(_, c)| c.name.ends_with("_current_a"))
            .map(|(i, c)| {
                let mu = mean_of(&c.name);
                let sum: f64 = (k0..response.t_s.len())
                    .map(|t| clamp_probability(mu[t], response.variance[i][t].sqrt(), max_current))
                    .sum();
                sum / (response.t_s.len() - k0).max(1) as f64
            })
            .fold(0.0, f64::max);
        // keep the written channels only
        let keep = channels.len();
        response.channels.truncate(keep);
        response.smooth.truncate(keep);
        response.variance.truncate(keep);
        response.rate_variance.truncate(keep);
        response.first_moment.truncate(keep);
        response.epsd_channels.truncate(keep);
        for l in &mut response.epsd {
            l.truncate(keep);
        }
        let mean: Vec<Vec<f64>> = channels.iter().map(|c| mean_of(c)).collect();
        let info = RunInfo::new(
            &scenario.name,
            &Resolved {
                scenario: &scenario,
                speed_m_s: self.speed_m_s,
                lines: self.lines,
                channels: &channels,
                method: "pseudo-excitation (methods.md §2)",
            },
            None,
            0,
        );
        let mut mc_files = Vec::new();
        if let Some(n) = self.monte_carlo {
            let start = Instant::now();
            let e = monte_carlo_sigma(
                &scenario,
                catalogue,
                self.speed_m_s,
                self.seed,
                0..n,
                &channels,
            )?;
            mc_elapsed_s = Some(start.elapsed().as_secs_f64());
            mc_clamped = Some(e.clamped_fraction);
            let path = self.out_dir.join("sigma_mc.parquet");
            let mc_info = RunInfo::new(
                &scenario.name,
                &Resolved {
                    scenario: &scenario,
                    speed_m_s: self.speed_m_s,
                    lines: 0,
                    channels: &channels,
                    method: "Monte Carlo (maglev run's passages)",
                },
                Some(self.seed),
                n,
            );
            tables::write_ensemble(&path, &e, &mc_info, self.force)?;
            compare.get_or_insert(path.clone());
            mc_files.push(path);
        }
        let mut report = PemReport {
            scenario_name: scenario.name.clone(),
            response,
            mean,
            cells: setup.cells(),
            spacing_q: q,
            clamp_probability: clamp,
            window_start_s,
            elapsed_s,
            monte_carlo_elapsed_s: mc_elapsed_s,
            monte_carlo_clamped_fraction: mc_clamped,
            files: Vec::new(),
        };
        report.files = tables::write_all(
            &self.out_dir,
            &report,
            &setup,
            &analysis,
            &info,
            compare.as_deref(),
            self.force,
        )?;
        report.files.extend(mc_files);
        Ok(report)
    }
}

impl PemReport {
    /// Lines, time, peak σ per channel and the clamping check.
    pub fn render(&self) -> String {
        let r = &self.response;
        let mut s = format!(
            "{} at {:.1} km/h: {} lines ({} cells in the band, spacing q = {:.3}), {} passages \
             in {:.1} s\n",
            self.scenario_name,
            m_s_to_km_h(r.speed_m_s),
            r.lines.len(),
            self.cells,
            self.spacing_q,
            2 * r.lines.len() + 2,
            self.elapsed_s
        );
        let k0 = r.t_s.partition_point(|&t| t < self.window_start_s);
        s.push_str("channel                      peak sigma(t)   at t [s]   rms sigma (window)\n");
        for (c, ch) in r.channels.iter().enumerate() {
            let (mut peak, mut at) = (0.0f64, 0.0);
            for t in k0..r.t_s.len() {
                if r.variance[c][t] > peak {
                    (peak, at) = (r.variance[c][t], r.t_s[t]);
                }
            }
            let n = (r.t_s.len() - k0).max(1) as f64;
            let ms: f64 = r.variance[c][k0..].iter().sum::<f64>() / n;
            s.push_str(&format!(
                "{:<28} {:>12.5e} {:>10.3} {:>14.5e} {}\n",
                ch.name,
                peak.sqrt(),
                at,
                ms.sqrt(),
                ch.unit
            ));
        }
        s.push_str(&format!(
            "linear range: the PD current would clamp with probability {:.2e} (largest window \
             average over the magnets; PEM cannot represent clamping)\n",
            self.clamp_probability
        ));
        if let (Some(t), Some(c)) = (
            self.monte_carlo_elapsed_s,
            self.monte_carlo_clamped_fraction,
        ) {
            s.push_str(&format!(
                "Monte Carlo passages in {t:.1} s; clamped in a fraction {c:.2e} of the magnet-steps\n"
            ));
        }
        for f in &self.files {
            s.push_str(&format!("wrote {}\n", f.display()));
        }
        s
    }
}

#[cfg(test)]
mod tests;
