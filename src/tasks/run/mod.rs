//! `maglev run`: Monte Carlo over random guideways — N passages per speed, each over a fresh
//! irregularity realisation, streamed into mergeable reductions (analysis.md §1, §10–11, §16) —
//! and `maglev merge` of runs over disjoint realisation ranges.
//!
//! Realisation i of seed S draws its profile (and any mass excitation) from
//! `realization_rng(S, i)` at every speed (common random numbers). Passages run in parallel and
//! are added in index order ([`crate::ordered`]); every reduction is keyed by realisation index
//! ([`reduce`]), so every output is
//! identical for any thread count, and the merge of runs over [0, N) and [N, 2N) is bit-identical
//! to the run over [0, 2N). A passage that ends in magnet contact or divergence is recorded with
//! its status and counted, never dropped; PSDs use complete passages only.

mod comfort;
mod context;
mod estimates;
mod exceedance;
pub mod parts;
mod reduce;
mod state;
mod tables;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use rayon::prelude::*;
use serde::Serialize;

use super::Progress;
use crate::analysis::WelchPlan;
use crate::analysis::filter::{VEHICLE_BODY_CUTOFF_HZ, deck_cutoff_hz};
use crate::coupled::PassageResult;
use crate::error::{Error, Result};
use crate::excitation::normals::NormalDraws;
use crate::output::{Metadata, OutputDir, RunInfo};
use crate::scenario::passage::PreparedPassage;
use crate::scenario::{AnalysisConfig, Scenario};
use crate::spectra::Catalogue;
use crate::units::speed_label_km_h;
use crate::vehicle::default_analysis_channels;

pub use context::RunContext;
pub use reduce::{ChannelReduction, PassageDigest, PassageEnd, PassageStatus, Pilot, SpeedResult};
pub use tables::RunFiles;

/// The bundled default scenario, embedded so that `maglev run` works from any folder.
pub const DEFAULT_SCENARIO: &str = include_str!("../../../scenarios/lowspeed-tongji-5span.toml");
/// Its name as a path in messages.
pub const DEFAULT_SCENARIO_PATH: &str = "bundled:scenarios/lowspeed-tongji-5span.toml";

/// Realisations tried for the two pilot passages before giving up.
const PILOT_TRIES: u64 = 8;
/// Tables of a run, in the order [`tables::write_all`] writes them, then the state.
const TABLES: [&str; 5] = ["psd", "maxima", "exceedance", "summary", "comfort"];
/// Tables that get a plot.
const PLOTTED: [&str; 4] = ["psd", "maxima", "exceedance", "comfort"];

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

/// Result of a run or a merge.
#[derive(Debug, Clone)]
pub struct RunReport {
    /// Scenario name.
    pub scenario_name: String,
    /// Per speed.
    pub speeds: Vec<SpeedResult>,
    /// The analysis settings the tables were made with.
    pub analysis: AnalysisConfig,
    /// Files written.
    pub files: Vec<PathBuf>,
}

#[derive(Serialize)]
struct Resolved<'a> {
    scenario: &'a Scenario,
    channels: &'a [String],
}

/// Cut-off of the zero-phase low-pass an acceleration channel's statistics are taken after
/// (analysis.md §1.1): the deck at max(30 Hz, 1.5 f₁, f₃) of the bare span (closed form), the
/// vehicle at 30 Hz; `None` for channels that are not accelerations.
pub(crate) fn acceleration_cutoff_hz(scenario: &Scenario, channel: &str) -> Option<f64> {
    if !channel.ends_with("_accel_m_s2") {
        return None;
    }
    let g = &scenario.guideway;
    let f_bare = |j: usize| g.omega_bare_rad_s(j) / (2.0 * std::f64::consts::PI);
    Some(if channel.starts_with("span") {
        deck_cutoff_hz(f_bare(1), f_bare(3))
    } else {
        VEHICLE_BODY_CUTOFF_HZ
    })
}

/// The analysis settings with the channel list resolved: the scenario's (or the default set),
/// then any channel a limit names; every name checked against the scenario's channels.
pub(crate) fn resolve_analysis(scenario: &Scenario) -> Result<AnalysisConfig> {
    let specs = scenario.channels()?;
    let available: Vec<String> = specs.iter().map(|c| c.name.clone()).collect();
    let a = &scenario.analysis;
    a.check_channels(&available)
        .map_err(|e| crate::scenario::in_file(&scenario.path, e))?;
    let mut channels = a
        .channels
        .clone()
        .unwrap_or_else(|| default_analysis_channels(&specs));
    for l in &a.limits {
        if !channels.contains(&l.channel) {
            channels.push(l.channel.clone());
        }
    }
    let lowpass_hz = channels
        .iter()
        .filter_map(|c| Some((c.clone(), acceleration_cutoff_hz(scenario, c)?)))
        .collect();
    let comfort_points = specs
        .iter()
        .filter(|c| channels.contains(&c.name))
        .filter_map(|c| Some((c.name.clone(), c.role.comfort_point?.to_string())))
        .collect();
    Ok(AnalysisConfig {
        channels: Some(channels),
        lowpass_hz,
        comfort_points,
        ..a.clone()
    })
}

/// One passage of realisation `i` at `speed_m_s` (the same set-up as `maglev simulate
/// --irregularity-seed S --realization i`); an early end is a status, not an error.
fn passage(
    scenario: &Scenario,
    catalogue: &Catalogue,
    seed: u64,
    i: u64,
    speed_m_s: f64,
) -> Result<std::result::Result<PassageResult, PassageStatus>> {
    // only the analysed channels are recorded (the same bits; spans nobody reads are skipped)
    let channels = resolve_analysis(scenario)?.channels.expect("resolved");
    match PreparedPassage::new(scenario, catalogue, speed_m_s, Some((seed, i)))?
        .run_recording(&channels)
    {
        Ok(r) => Ok(Ok(r)),
        Err(
            e @ Error::Contact {
                magnet,
                t_s,
                station_m,
                ..
            },
        ) => Ok(Err(PassageStatus::Contact(
            PassageEnd {
                t_s,
                magnet,
                station_m,
            },
            e.to_string(),
        ))),
        Err(e @ Error::Diverged { .. }) => Ok(Err(PassageStatus::Diverged(e.to_string()))),
        Err(other) => Err(other
            .named_as(&[("speed", "simulation.speeds_km_h")])
            .in_file(&scenario.path)),
    }
}

/// The passages of a speed's pilot: the complete ones among the first [`PILOT_TRIES`]
/// realisations (at most two, with their indices) and the nominal passage where fewer than two
/// completed.
struct PilotPassages {
    complete: Vec<(u64, PassageResult)>,
    nominal: Option<PassageResult>,
}

impl PilotPassages {
    /// What anchors the level grid (see [`Pilot`]).
    fn anchor(&self) -> Pilot<'_> {
        match (&self.nominal, self.complete.as_slice()) {
            (Some(m), rest) => Pilot::Nominal(m, rest.first().map(|r| &r.1)),
            (None, [a, b]) => Pilot::Pair(&a.1, &b.1),
            (None, _) => unreachable!("two complete pilot passages or the nominal one"),
        }
    }
}

/// The nominal passage at `speed_m_s`: every standard normal zero (no irregularity, no mass
/// excitation) on the random passages' timeline. If even it ends early, no speed study can
/// stand on the scenario: an error naming the speed.
fn nominal_passage(
    scenario: &Scenario,
    catalogue: &Catalogue,
    speed_m_s: f64,
) -> Result<PassageResult> {
    let channels = resolve_analysis(scenario)?.channels.expect("resolved");
    let mut zeros = NormalDraws::zeros();
    PreparedPassage::with_draws(scenario, catalogue, speed_m_s, Some(&mut zeros))?
        .run_recording(&channels)
        .map_err(|e| match e {
            Error::Contact { .. } | Error::Diverged { .. } => Error::bad_file(
                &scenario.path,
                "simulation.speeds_km_h",
                format!(
                    "= {}: fewer than 2 of the first {PILOT_TRIES} passages complete, and the \
                     nominal one without irregularity ends early too ({e}); the scenario cannot \
                     carry the car at this speed",
                    speed_label_km_h(speed_m_s)
                ),
            ),
            other => other.in_file(&scenario.path),
        })
}

/// Realisation ranges as `a..b` joined by commas, adjacent ranges fused.
fn format_ranges(indices: impl Iterator<Item = u64>) -> String {
    let mut ranges: Vec<(u64, u64)> = Vec::new();
    for i in indices {
        match ranges.last_mut() {
            Some(r) if r.1 == i => r.1 = i + 1,
            _ => ranges.push((i, i + 1)),
        }
    }
    ranges
        .iter()
        .map(|(a, b)| format!("{a}..{b}"))
        .collect::<Vec<_>>()
        .join(",")
}

/// Every file a run folder holds: the tables, the state and the plots.
fn output_names() -> Vec<String> {
    let mut names: Vec<String> = TABLES
        .iter()
        .chain(&["state"])
        .map(|f| format!("{f}.parquet"))
        .collect();
    for name in PLOTTED {
        for ext in ["png", "svg"] {
            names.push(format!("{name}.{ext}"));
        }
    }
    names
}

/// Writes every table, the state and the plots of `results` into a staging folder and swaps it
/// in as `out_dir` (one run's complete output, or the previous folder untouched).
fn write_outputs(
    out_dir: &Path,
    results: Vec<SpeedResult>,
    ctx: &RunContext,
    force: bool,
) -> Result<RunReport> {
    let out = OutputDir::begin("--out", out_dir, force, &output_names())?;
    tables::write_all(&RunFiles::named(|n| out.staged(n)), &results, ctx, false)?;
    let mut md = Metadata::for_run("run_state", &ctx.info);
    for (k, v) in &ctx.extra {
        md.set(k, v.clone());
    }
    md.set(
        "analysis_json",
        serde_json::to_string(&ctx.analysis).expect("serialisable"),
    );
    state::write_state(&out.staged("state.parquet"), &results, &md, false)?;
    let has_comfort = results
        .iter()
        .any(|s| s.channels.iter().any(|c| !c.comfort.is_empty()));
    for name in PLOTTED {
        // a vehicle without a carriage (moving force, sprung mass) has no comfort rows to draw
        if name == "comfort" && !has_comfort {
            continue;
        }
        for ext in ["png", "svg"] {
            crate::plot::plot_file(
                &out.staged(&format!("{name}.parquet")),
                &out.staged(&format!("{name}.{ext}")),
            )?;
        }
    }
    let files = output_names()
        .iter()
        .filter(|n| out.staged(n).exists())
        .map(|n| out.final_path(n))
        .collect();
    out.commit()?;
    Ok(RunReport {
        scenario_name: ctx.info.scenario_name.clone(),
        speeds: results,
        analysis: ctx.analysis.clone(),
        files,
    })
}

/// Refuses an output folder that may not be written, before any work (nothing is created).
fn check_out_dir(out_dir: &Path, force: bool) -> Result<()> {
    OutputDir::check("--out", out_dir, force, &output_names())
}

/// Metadata every file of a run over `indices` carries besides §8.2's.
fn extra_metadata(
    indices: impl Iterator<Item = u64> + Clone,
    spectrum_note: Option<String>,
) -> Vec<(String, String)> {
    let first = indices.clone().min().unwrap_or(0);
    let mut extra = vec![
        ("first_realization".to_string(), first.to_string()),
        ("realization_range".to_string(), format_ranges(indices)),
    ];
    if let Some(note) = spectrum_note {
        extra.push(("spectrum_note".to_string(), note));
    }
    extra
}

impl RunRequest {
    /// Runs every speed of the scenario and writes the outputs.
    pub fn run(&self, catalogue: &Catalogue, progress: &dyn Progress) -> Result<RunReport> {
        let scenario = match &self.scenario {
            Some(p) => Scenario::load(p)?,
            None => Scenario::parse(Path::new(DEFAULT_SCENARIO_PATH), DEFAULT_SCENARIO)?,
        };
        if self.realizations < 2 {
            return Err(Error::invalid(
                "--realizations",
                self.realizations,
                "a Monte Carlo run needs at least 2 passages per speed",
            ));
        }
        let Some(irregularity) = &scenario.irregularity else {
            return Err(Error::bad_file(
                &scenario.path,
                "irregularity",
                "maglev run needs an [irregularity] section (the random input)",
            ));
        };
        let last = self.first_realization.checked_add(self.realizations);
        if last.is_none_or(|l| l > 1 << 63) {
            return Err(Error::invalid(
                "--first-realization",
                self.first_realization,
                "realisation indices must stay below 2^63 (conventions.md §6)",
            ));
        }
        let analysis = resolve_analysis(&scenario)?;
        check_out_dir(&self.out_dir, self.force)?;
        let speeds = scenario.simulation.speeds_m_s.clone();
        progress.start(self.realizations * speeds.len() as u64);
        let channels = analysis.channels.clone().expect("resolved");
        let mut results = Vec::new();
        for &v in &speeds {
            results.push(self.run_speed(&scenario, &analysis, catalogue, v, progress)?);
        }
        progress.finish();
        let info = RunInfo::new(
            &scenario.name,
            &Resolved {
                scenario: &scenario,
                channels: &channels,
            },
            Some(self.seed),
            self.realizations,
        );
        let note = irregularity
            .placeholder_for
            .as_ref()
            .map(|p| format!("placeholder: {} used for a {p}", irregularity.spectrum));
        let ctx = RunContext {
            info,
            analysis,
            extra: extra_metadata(
                self.first_realization..self.first_realization + self.realizations,
                note,
            ),
        };
        write_outputs(&self.out_dir, results, &ctx, self.force)
    }

    /// The pilot of a speed (see [`Pilot`]): the first two complete realisations of the seed
    /// among its first [`PILOT_TRIES`], with their indices, and the nominal passage where fewer
    /// than two complete.
    fn pilot(&self, scenario: &Scenario, catalogue: &Catalogue, v: f64) -> Result<PilotPassages> {
        // two at a time, in index order, until two have completed
        let mut ok: Vec<(u64, PassageResult)> = Vec::new();
        let mut next = 0;
        while ok.len() < 2 && next < PILOT_TRIES {
            let batch: Vec<u64> = (next..PILOT_TRIES).take(2 - ok.len()).collect();
            next += batch.len() as u64;
            let tried: Vec<(u64, std::result::Result<PassageResult, PassageStatus>)> = batch
                .par_iter()
                .map(|&i| passage(scenario, catalogue, self.seed, i, v).map(|r| (i, r)))
                .collect::<Result<_>>()?;
            ok.extend(
                tried
                    .into_iter()
                    .filter_map(|(i, r)| r.ok().map(|r| (i, r))),
            );
        }
        let nominal = if ok.len() < 2 {
            Some(nominal_passage(scenario, catalogue, v)?)
        } else {
            None
        };
        Ok(PilotPassages {
            complete: ok,
            nominal,
        })
    }

    fn run_speed(
        &self,
        scenario: &Scenario,
        analysis: &AnalysisConfig,
        catalogue: &Catalogue,
        v: f64,
        progress: &dyn Progress,
    ) -> Result<SpeedResult> {
        let pilot = self.pilot(scenario, catalogue, v)?;
        let window_start_s = scenario
            .irregularity
            .as_ref()
            .map_or(0.0, |c| c.window_start_s(v));
        let mut s = SpeedResult::new(v, analysis, window_start_s, pilot.anchor())?;
        let pilot: BTreeMap<u64, PassageResult> = pilot.complete.into_iter().collect();
        // workers digest with the empty reduction's settings while `s` takes the digests
        let shape = s.clone();
        let cfg = s.welch.0;
        // pilot passages inside the range are reused (and then dropped), not simulated twice
        let pilot = std::sync::Mutex::new(pilot);
        let first = self.first_realization;
        crate::ordered::for_each_in_order(
            first..first + self.realizations,
            || WelchPlan::new(cfg),
            |plan, i| {
                let reused = pilot
                    .lock()
                    .unwrap_or_else(std::sync::PoisonError::into_inner)
                    .remove(&i);
                let digest = match reused {
                    Some(r) => Ok(shape.digest(&r, plan)?),
                    None => match passage(scenario, catalogue, self.seed, i, v)? {
                        Ok(r) => Ok(shape.digest(&r, plan)?),
                        Err(status) => Err(status),
                    },
                };
                progress.advance(1);
                Ok(digest)
            },
            |i, digest: std::result::Result<PassageDigest, PassageStatus>| match digest {
                Ok(d) => s.add_digest(i, d),
                Err(status) => s.add_failed(i, status),
            },
        )?;
        Ok(s)
    }
}

/// A `maglev merge` request: runs of one scenario and seed over disjoint realisation ranges,
/// or folders of such runs (parts, see [`parts`]).
#[derive(Debug, Clone, PartialEq)]
pub struct MergeRequest {
    /// Output folders of the runs (at least two), or folders of parts.
    pub inputs: Vec<PathBuf>,
    /// The range the parts must tile exactly; without it a folder of parts must tile its hull.
    pub realization_range: Option<std::ops::Range<u64>>,
    /// Output folder of the merged run.
    pub out_dir: PathBuf,
    /// Overwrite existing outputs.
    pub force: bool,
}

/// Metadata keys that must agree between merged runs.
const MUST_AGREE: [&str; 5] = [
    "scenario_hash",
    "seed",
    "crate_version",
    "analysis_json",
    "spectrum_note",
];

/// Refuses the run of `dir` (metadata `md`) unless it agrees with the first run's `md0`.
fn check_same_job(
    dir: &Path,
    md: &BTreeMap<String, String>,
    dir0: &Path,
    md0: &BTreeMap<String, String>,
) -> Result<()> {
    for key in MUST_AGREE {
        if md.get(key) != md0.get(key) {
            return Err(Error::bad_file(
                dir.join("state.parquet"),
                key,
                format!(
                    "= {:?}, but {} has {:?}: only runs of the same scenario, seed, \
                     analysis and crate version merge",
                    md.get(key).map_or("(missing)", String::as_str),
                    dir0.display(),
                    md0.get(key).map_or("(missing)", String::as_str)
                ),
            ));
        }
    }
    Ok(())
}

impl MergeRequest {
    /// Checks that the runs are complete and belong together, that their ranges are disjoint
    /// (and tile the range for a folder of parts), then writes the run over the union.
    pub fn run(&self) -> Result<RunReport> {
        check_out_dir(&self.out_dir, self.force)?;
        let out = self.out_dir.canonicalize().ok();
        let is_out = |d: &&PathBuf| out.is_some() && d.canonicalize().ok() == out;
        let refuse = |input: &Path| {
            Error::invalid(
                "--out",
                self.out_dir.display(),
                format!(
                    "is the input run {}; write the merged run to a new folder",
                    input.display()
                ),
            )
        };
        if let Some(input) = self.inputs.iter().find(is_out) {
            return Err(refuse(input));
        }
        let (dirs, folder) = parts::expand_inputs(&self.inputs)?;
        if dirs.len() < 2 && !folder {
            return Err(Error::invalid(
                "maglev merge",
                dirs.len(),
                "give at least two run folders, or a folder of parts",
            ));
        }
        if let Some(part) = dirs.iter().find(is_out) {
            return Err(refuse(part));
        }
        let mut runs = Vec::with_capacity(dirs.len());
        let mut md0: Option<BTreeMap<String, String>> = None;
        for dir in &dirs {
            let (part, md) = parts::completed_run(dir)?;
            match &md0 {
                Some(first) => check_same_job(dir, &md, &dirs[0], first)?,
                None => md0 = Some(md),
            }
            runs.push(part);
        }
        parts::check_tiling(&runs, self.realization_range.clone(), folder)?;
        let results = parts::tree_merge(&runs)?;
        let md = md0.expect("at least one run");
        let get = |k: &str| md.get(k).cloned().unwrap_or_default();
        let analysis: AnalysisConfig = serde_json::from_str(&get("analysis_json"))
            .map_err(|e| Error::bad_file(&dirs[0], "analysis_json", format!("unreadable: {e}")))?;
        let indices: Vec<u64> = results[0].status.iter().map(|s| s.0).collect();
        let info = RunInfo {
            scenario_name: get("scenario_name"),
            scenario_json: get("scenario_json"),
            seed: get("seed").parse().ok(),
            n_realizations: indices.len() as u64,
        };
        let note = md.get("spectrum_note").cloned();
        let ctx = RunContext {
            info,
            analysis,
            extra: extra_metadata(indices.into_iter(), note),
        };
        write_outputs(&self.out_dir, results, &ctx, self.force)
    }
}

impl RunReport {
    /// The printed table: per speed and channel, passages (complete, failed, with current
    /// clamping), the design barrier, mean ± σ of the passage extremes on it and the design value
    /// (signed, in the channel's unit) and, at the comfort points, Sperling W_z and ISO a_w.
    pub fn render(&self) -> String {
        let mut out = format!(
            "{}: Monte Carlo over random guideways (design value at P(exceed) = {} per passage; \
             extremes on each channel's design barrier)\n",
            self.scenario_name, self.analysis.design_p_exceed
        );
        out += &format!(
            "{:>6} {:<22} {:>4} {:>6} {:>7} {:<6} {:>12} {:>11} {:>12} {:<7} {:>6} {:>9}\n",
            "km/h",
            "channel",
            "ok",
            "failed",
            "clamped",
            "side",
            "mean extreme",
            "std extreme",
            "design",
            "unit",
            "W_z",
            "a_w m/s2"
        );
        for r in estimates::summary_rows(&self.speeds, &self.analysis) {
            let (wz, aw) = r.comfort.map_or((String::new(), String::new()), |(w, a)| {
                (format!("{w:.3}"), format!("{a:.4}"))
            });
            let sci = |v: Option<f64>, digits: usize| {
                v.map_or_else(|| "-".to_string(), |v| format!("{v:.digits$e}"))
            };
            out += &format!(
                "{:>6} {:<22} {:>4} {:>6} {:>7} {:<6} {:>12} {:>11} {:>12} {:<7} {:>6} {:>9}\n",
                speed_label_km_h(r.speed_m_s),
                r.channel,
                r.n_ok,
                r.n_failed,
                r.clamping.0,
                r.barrier.as_str(),
                sci(r.mean_extreme, 4),
                sci(r.std_extreme, 3),
                sci(r.design_value, 4),
                r.unit,
                wz,
                aw
            );
        }
        for s in &self.speeds {
            let failed = s.n_failed();
            if failed > 0 {
                let complete = s.status.len() - failed;
                out += &format!(
                    "note: at {} km/h {failed} of {} passages ended early (contact or divergence; \
                     p_failed in summary.parquet, each in maxima.parquet): {}\n",
                    speed_label_km_h(s.speed_m_s),
                    s.status.len(),
                    if complete == 0 {
                        "none completed, so the speed has no extremes, PSD or exceedance rows"
                            .to_string()
                    } else {
                        format!(
                            "extremes, PSDs and exceedance are over the {complete} complete ones"
                        )
                    }
                );
            }
            let clamped = s.clamps.iter().filter(|c| c.1.events > 0).count();
            if clamped > 0 {
                out += &format!(
                    "note: at {} km/h the magnet current clamped (0 A or I_max) in {clamped} of {} \
                     complete passages: the PD control saturates there and the response is not \
                     the linear one (see clamp_events in maxima.parquet)\n",
                    speed_label_km_h(s.speed_m_s),
                    s.clamps.len()
                );
            }
        }
        for f in &self.files {
            out += &format!("wrote {}\n", f.display());
        }
        out
    }
}
