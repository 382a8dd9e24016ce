//! `maglev rare`: design-level exceedance probabilities of passage extremes by subset simulation
//! (methods.md §3), with the most probable failing guideway.
//!
//! A passage at speed v is a deterministic function of u ∈ ℝ^d, u ~ N(0, I): the profile
//! coefficients a_k = σ_k u_{2m}, b_k = σ_k u_{2m+1} of the random-amplitude synthesis (m-th
//! harmonic with σ_k² > 0), then the white-noise body-force coefficients, in the draw order of
//! conventions.md §6 — so the passage of the normals that realisation stream i gives *is*
//! realisation i of `maglev run` ([`PreparedPassage::with_draws`]). The limit state is the
//! passage extreme of the channel over the analysis window of `maglev run` (from the moment the
//! rearmost magnet leaves the lead-in taper): max (upper), −min (lower), max |x| (abs) against b,
//! −b, b. A passage that ends in contact or divergence counts as g = +∞ — exceeding — for every
//! channel, as in `maglev run`'s exceedance table (methods.md §3 requires it for the gap
//! channels), and is counted per level.

use std::path::PathBuf;

use serde::Serialize;

use super::Progress;
use crate::analysis::filter::ZeroPhase;
use crate::coupled::PassageResult;
use crate::error::{Error, Result};
use crate::excitation::NormalDraws;
use crate::output::parquet::check_output_path;
use crate::output::{Metadata, PER_ROW, RowTable, RunInfo};
use crate::reliability::{LevelResult, SubsetConfig, SubsetResult, subset_simulation};
use crate::scenario::passage::PreparedPassage;
use crate::scenario::{Barrier, IrregularityConfig, Limit, Scenario, VehicleConfig};
use crate::spectra::Catalogue;
use crate::tasks::run::acceleration_cutoff_hz;
use crate::units::{m_s_to_km_h, unit};

/// The conditional sampler, as written to metadata.
pub const SAMPLER: &str = "pCN (preconditioned Crank-Nicolson) u' = rho*u + sqrt(1-rho^2)*xi, \
    sigma = sqrt(1-rho^2) = min(1, lambda) adapted every 10 % of a level's chains towards an \
    acceptance rate of 0.44 (Papaioannou et al. 2015)";

/// A `maglev rare` request.
#[derive(Debug, Clone, PartialEq)]
pub struct RareRequest {
    /// Scenario file.
    pub scenario: PathBuf,
    /// Speed, m/s.
    pub speed_m_s: f64,
    /// The target; `None` = every `[[analysis.limits]]` entry of the scenario.
    pub target: Option<Limit>,
    /// Samples per level N.
    pub samples_per_level: usize,
    /// Conditional probability of the intermediate levels.
    pub p0: f64,
    /// Seed of the streams.
    pub seed: u64,
    /// Output folder.
    pub out_dir: PathBuf,
    /// Overwrite existing outputs.
    pub force: bool,
}

/// The estimate for one target.
#[derive(Debug, Clone, PartialEq)]
pub struct TargetResult {
    /// Channel, barrier and threshold.
    pub limit: Limit,
    /// The channel's unit.
    pub unit: String,
    /// The nominal passage's extreme (u = 0: smooth guideway, no body forces) in the channel's
    /// terms: max (upper), min (lower), max |x| (abs); +∞ if it failed.
    pub nominal_extreme: f64,
    /// The subset simulation.
    pub result: SubsetResult,
    /// The most probable failing realisation, if any sample failed.
    pub design: Option<DesignRealisation>,
    /// Notes (the engine's and the task's).
    pub notes: Vec<String>,
}

/// The most probable failing realisation: its guideway and its passage.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignRealisation {
    /// The irregularity profile the passage ran over (with its lead-in taper).
    pub profile: crate::excitation::Profile,
    /// The harmonic variances σ_k² of its synthesis, m² (k = 0 … ⌊N/2⌋ of the profile grid).
    pub harmonic_variances_m2: Vec<f64>,
    /// The passage, or the message of its contact or divergence.
    pub passage: std::result::Result<PassageResult, String>,
}

/// What `maglev rare` produced.
#[derive(Debug, Clone, PartialEq)]
pub struct RareReport {
    /// Scenario name.
    pub scenario_name: String,
    /// Speed, m/s.
    pub speed_m_s: f64,
    /// Dimension d of the standard-normal input.
    pub dimension: usize,
    /// Per target.
    pub targets: Vec<TargetResult>,
    /// Files written.
    pub files: Vec<PathBuf>,
}

#[derive(Serialize)]
struct Resolved<'a> {
    scenario: &'a Scenario,
    speed_m_s: f64,
    targets: &'a [Limit],
    samples_per_level: usize,
    p0: f64,
}

/// The passage statistic whose exceedance of `oriented(b)` is the barrier's event.
fn extreme(barrier: Barrier, x: &[f64]) -> f64 {
    let (lo, hi) = x
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    match barrier {
        Barrier::Upper => hi,
        Barrier::Lower => -lo,
        Barrier::Abs => hi.max(-lo),
    }
}

fn oriented(barrier: Barrier, b: f64) -> f64 {
    if barrier == Barrier::Lower { -b } else { b }
}

/// The passage as a function of standard normals at one speed.
struct PassageOfNormals<'a> {
    scenario: &'a Scenario,
    catalogue: &'a Catalogue,
    speed_m_s: f64,
    window_start_s: f64,
}

impl<'a> PassageOfNormals<'a> {
    /// The passages `maglev run` makes at `speed_m_s`, with its analysis window (after the
    /// lead-in taper 2λ_max).
    fn new(
        scenario: &'a Scenario,
        catalogue: &'a Catalogue,
        speed_m_s: f64,
        irregularity: &IrregularityConfig,
    ) -> Self {
        Self {
            scenario,
            catalogue,
            speed_m_s,
            window_start_s: irregularity.window_start_s(speed_m_s),
        }
    }
}

impl PassageOfNormals<'_> {
    /// The passage of `u` (`None`: u = 0); `Err(status)` inside for contact or divergence.
    fn passage(
        &self,
        u: Option<&[f64]>,
    ) -> Result<(PreparedPassage, std::result::Result<PassageResult, String>)> {
        let mut draws = u.map_or_else(NormalDraws::zeros, NormalDraws::given);
        let mut p = PreparedPassage::with_draws(
            self.scenario,
            self.catalogue,
            self.speed_m_s,
            Some(&mut draws),
        )?;
        draws.finish()?;
        let r = match p.run() {
            Ok(r) => Ok(r),
            Err(e @ (Error::Contact { .. } | Error::Numerical(_))) => Err(e.to_string()),
            Err(e) => return Err(e),
        };
        Ok((p, r))
    }

    /// The dimension d (normals the nominal passage consumes).
    fn dimension(&self) -> Result<usize> {
        let mut draws = NormalDraws::zeros();
        PreparedPassage::with_draws(
            self.scenario,
            self.catalogue,
            self.speed_m_s,
            Some(&mut draws),
        )?;
        Ok(draws.used().expect("zeros count"))
    }

    /// g: the oriented window extreme of `channel`, +∞ for a failed passage.
    fn g(&self, r: &std::result::Result<PassageResult, String>, limit: &Limit) -> Result<f64> {
        let Ok(r) = r else {
            return Ok(f64::INFINITY);
        };
        let k0 = r.t_s.partition_point(|&t| t < self.window_start_s);
        let x = r
            .channel(&limit.channel)
            .map(|x| &x[k0.min(x.len())..])
            .filter(|x| !x.is_empty())
            .ok_or_else(|| {
                Error::Numerical(format!(
                    "channel {} has no samples in the analysis window",
                    limit.channel
                ))
            })?;
        // the statistic of `maglev run`: accelerations after its zero-phase low-pass
        match acceleration_cutoff_hz(self.scenario, &limit.channel) {
            Some(fc) => {
                let mut x = x.to_vec();
                ZeroPhase::acceleration_lowpass(fc, 1.0 / r.sample_interval_s())?.apply(&mut x)?;
                Ok(extreme(limit.barrier, &x))
            }
            None => Ok(extreme(limit.barrier, x)),
        }
    }
}

impl RareRequest {
    fn targets(&self, scenario: &Scenario) -> Result<Vec<(Limit, String)>> {
        let channels = scenario.channels()?;
        let names: Vec<String> = channels.iter().map(|c| c.name.clone()).collect();
        let unit_of = |name: &str| {
            channels
                .iter()
                .find(|c| c.name == name)
                .map(|c| c.unit.to_string())
        };
        let limits = match &self.target {
            Some(l) => {
                if unit_of(&l.channel).is_none() {
                    return Err(Error::invalid(
                        "--channel",
                        &l.channel,
                        format!(
                            "not a channel of this scenario; its channels are {}",
                            names.join(", ")
                        ),
                    ));
                }
                if !l.threshold.is_finite() || (l.barrier == Barrier::Abs && l.threshold <= 0.0) {
                    return Err(Error::invalid(
                        "--threshold",
                        l.threshold,
                        "a finite level in the channel's unit; > 0 for --barrier abs",
                    ));
                }
                vec![l.clone()]
            }
            None => {
                scenario
                    .analysis
                    .check_channels(&names)
                    .map_err(|e| crate::scenario::in_file(&scenario.path, e))?;
                if scenario.analysis.limits.is_empty() {
                    return Err(Error::invalid(
                        "--channel",
                        "(none)",
                        "give --channel, --barrier and --threshold, or [[analysis.limits]] \
                         entries in the scenario",
                    ));
                }
                scenario.analysis.limits.clone()
            }
        };
        Ok(limits
            .into_iter()
            .map(|l| {
                let u = unit_of(&l.channel).expect("checked");
                (l, u)
            })
            .collect())
    }

    /// Runs subset simulation for every target and writes the outputs.
    pub fn run(&self, catalogue: &Catalogue, progress: &dyn Progress) -> Result<RareReport> {
        let scenario = Scenario::load(&self.scenario)?;
        if !(self.speed_m_s.is_finite() && self.speed_m_s > 0.0) {
            return Err(Error::invalid(
                "--speed-km-h",
                m_s_to_km_h(self.speed_m_s),
                "must be > 0",
            ));
        }
        let mut config = SubsetConfig::new(self.samples_per_level, self.p0, self.seed)?;
        config.confidence_level = scenario.analysis.confidence_level;
        let Some(irregularity) = &scenario.irregularity else {
            return Err(Error::bad_file(
                &scenario.path,
                "irregularity",
                "maglev rare needs an [irregularity] section (the random input)",
            ));
        };
        if matches!(
            scenario.vehicle,
            VehicleConfig::MovingForce { .. } | VehicleConfig::MovingForceLayout { .. }
        ) {
            return Err(Error::bad_file(
                &scenario.path,
                "vehicle.type",
                "moving forces do not read the irregularity, so the passage is not random; \
                 maglev rare needs a maglev_car or a sprung_mass",
            ));
        }
        let targets = self.targets(&scenario)?;
        std::fs::create_dir_all(&self.out_dir).map_err(|e| Error::io(&self.out_dir, e))?;
        let rare_path = self.out_dir.join("rare.parquet");
        check_output_path(&rare_path, self.force)?;
        let model = PassageOfNormals::new(&scenario, catalogue, self.speed_m_s, irregularity);
        let dimension = model.dimension()?;
        let (_, nominal) = model.passage(None)?;
        let mut results = Vec::new();
        progress.start(0);
        for (limit, unit) in targets {
            let b = oriented(limit.barrier, limit.threshold);
            let g0 = model.g(&nominal, &limit)?;
            if g0 > b {
                return Err(Error::invalid(
                    "--threshold",
                    limit.threshold,
                    format!(
                        "the nominal passage (u = 0: smooth guideway, no body forces) already \
                         exceeds it on {} ({} extreme {} {unit}): P ≈ 1, nothing rare to \
                         estimate; choose a level beyond it",
                        limit.channel,
                        limit.barrier.as_str(),
                        if nominal.is_ok() {
                            oriented(limit.barrier, g0).to_string()
                        } else {
                            "failed passage".into()
                        }
                    ),
                ));
            }
            let result = subset_simulation(dimension, b, &config, |u| {
                let (_, r) = model.passage(Some(u))?;
                progress.advance(1);
                model.g(&r, &limit)
            })?;
            let mut notes = result.notes.clone();
            let failed: usize = result.levels.iter().map(|l| l.n_infinite).sum();
            if failed > 0 {
                notes.push(format!(
                    "{failed} sample states were failed passages (contact or divergence), \
                     counted as exceeding"
                ));
            }
            let design = match &result.design_point {
                Some(dp) => {
                    let (prepared, passage) = model.passage(Some(&dp.u))?;
                    Some(DesignRealisation {
                        profile: prepared.profile.expect("a random passage has a profile"),
                        harmonic_variances_m2: prepared
                            .harmonic_variances_m2
                            .expect("a random passage has harmonic variances"),
                        passage,
                    })
                }
                None => None,
            };
            results.push(TargetResult {
                nominal_extreme: oriented(limit.barrier, g0),
                limit,
                unit,
                result,
                design,
                notes,
            });
        }
        progress.finish();
        let limits: Vec<Limit> = results.iter().map(|t| t.limit.clone()).collect();
        let info = RunInfo::new(
            &scenario.name,
            &Resolved {
                scenario: &scenario,
                speed_m_s: self.speed_m_s,
                targets: &limits,
                samples_per_level: self.samples_per_level,
                p0: self.p0,
            },
            Some(self.seed),
            results.iter().map(|t| t.result.evaluations).sum(),
        );
        let mut files = vec![rare_path.clone()];
        let mut md = Metadata::for_run("rare", &info);
        md.set("method", "subset simulation (Au & Beck 2001), methods.md 3")
            .set("sampler", SAMPLER)
            .set_f64("p0", Some(self.p0))
            .set_usize("samples_per_level", Some(self.samples_per_level))
            .set_usize("chains_per_level", Some(config.chains()))
            .set_usize("chain_length", Some(config.chain_length()))
            .set_usize("dimension", Some(dimension))
            .set_f64("speed_m_s", Some(self.speed_m_s))
            .set_f64("analysis_t_start_s", Some(model.window_start_s))
            .set_f64("confidence_level", Some(config.confidence_level))
            .set(
                "chain_seed_derivation",
                "level 0 sample i: realisation stream i; level j >= 1 chain c: \
                 ChaCha8Rng::seed_from_u64(seed); set_stream(2^63 + j*2^32 + c)",
            )
            .set(
                "cov_method",
                "Au & Beck 2001 eq. 29 with the chain correlation gamma_j; cov: levels \
                 uncorrelated sqrt(sum delta_j^2); cov_upper: fully correlated sum delta_j",
            )
            .set(
                "interval_method",
                "p*exp(+-z*sqrt(ln(1+cov^2))) (log-normal estimate)",
            )
            .set(
                "failed_passage_handling",
                "a passage that ended early (contact, divergence) counts as g = +inf, \
                 exceeding every level",
            )
            .set(
                "limit_state",
                "passage extreme over the analysis window: max (upper), -min (lower), max|x| (abs)",
            )
            .set("notes", {
                let all: Vec<String> = results
                    .iter()
                    .enumerate()
                    .flat_map(|(i, t)| t.notes.iter().map(move |n| format!("target {i}: {n}")))
                    .collect();
                if all.is_empty() {
                    "none".to_string()
                } else {
                    all.join("; ")
                }
            });
        write_levels(&rare_path, &results, &md, self.force)?;
        for ext in ["png", "svg"] {
            let picture = self.out_dir.join(format!("rare.{ext}"));
            crate::plot::plot_file(&rare_path, &picture)?;
            files.push(picture);
        }
        for (i, t) in results.iter().enumerate() {
            files.extend(design_point::write(
                &self.out_dir,
                i,
                t,
                &model,
                &info,
                self.force,
            )?);
        }
        Ok(RareReport {
            scenario_name: scenario.name.clone(),
            speed_m_s: self.speed_m_s,
            dimension,
            targets: results,
            files,
        })
    }
}

mod design_point;

/// Crude Monte Carlo passages for the same CoV: (1 − p)/(p δ²).
fn mc_equivalent(p: f64, cov: f64) -> f64 {
    (1.0 - p) / (p * cov * cov)
}

/// One row of `rare.parquet`: a level of target number `target`.
struct LevelRow<'a> {
    target: usize,
    t: &'a TargetResult,
    level: &'a LevelResult,
    /// z·√ln(1 + cov²): the half-width of the level's log-normal interval in ln p.
    spread: f64,
}

/// `rare.parquet`: one row per target and level.
fn write_levels(
    path: &std::path::Path,
    targets: &[TargetResult],
    md: &Metadata,
    force: bool,
) -> Result<()> {
    let table = RowTable::new()
        .i64("target", |r: &LevelRow| r.target as i64)
        .text("channel", |r| r.t.limit.channel.clone())
        .text("quantity_unit", |r| r.t.unit.clone())
        .text("barrier", |r| r.t.limit.barrier.as_str().to_string())
        .f64("target_threshold", PER_ROW, |r| r.t.limit.threshold)
        .f64("nominal_extreme", PER_ROW, |r| r.t.nominal_extreme)
        .i64("level", |r| r.level.level as i64)
        .bool("is_final", |r| r.level.is_final)
        .f64("threshold", PER_ROW, |r| {
            oriented(r.t.limit.barrier, r.level.threshold)
        })
        .f64("conditional_p", unit::ONE, |r| r.level.conditional_p)
        .f64("cumulative_p", unit::ONE, |r| r.level.cumulative_p)
        .f64("p_low", unit::ONE, |r| {
            r.level.cumulative_p * (-r.spread).exp()
        })
        .f64("p_high", unit::ONE, |r| {
            r.level.cumulative_p * r.spread.exp()
        })
        .f64("gamma", unit::ONE, |r| r.level.gamma)
        .f64("cov_level", unit::ONE, |r| r.level.cov_level)
        .f64("cov", unit::ONE, |r| r.level.cov)
        .f64("cov_upper", unit::ONE, |r| r.level.cov_upper)
        .i64("passages_spent", |r| r.level.evaluations as i64)
        .f64("mc_equivalent_passages", unit::ONE, |r| {
            mc_equivalent(r.level.cumulative_p, r.level.cov)
        })
        .i64("n_failed_passages", |r| r.level.n_infinite as i64)
        .f64_opt("acceptance_rate", unit::ONE, |r| r.level.acceptance_rate)
        .f64_opt("rho_mean", unit::ONE, |r| r.level.rho_mean);
    let mut w = table.create(path, md, force)?;
    for (i, t) in targets.iter().enumerate() {
        let z = statrs::distribution::ContinuousCDF::inverse_cdf(
            &statrs::distribution::Normal::standard(),
            0.5 * (1.0 + t.result.config.confidence_level),
        );
        let rows: Vec<LevelRow> = t
            .result
            .levels
            .iter()
            .map(|l| LevelRow {
                target: i,
                t,
                level: l,
                spread: (1.0 + l.cov * l.cov).ln().sqrt() * z,
            })
            .collect();
        w.write(table.batch(&rows))?;
    }
    w.finish()
}

impl RareReport {
    /// The printed summary: per target the estimate, its CoV and interval, the passages spent and
    /// the crude Monte Carlo passages for the same CoV.
    pub fn render(&self) -> String {
        let mut out = format!(
            "{} at {:.1} km/h: subset simulation over d = {} standard normals\n",
            self.scenario_name,
            m_s_to_km_h(self.speed_m_s),
            self.dimension
        );
        for (i, t) in self.targets.iter().enumerate() {
            let r = &t.result;
            out += &format!(
                "target {i}: P({} {} {} {}) = {:.4e}  CoV {:.3}  {:.0}% interval [{:.4e}, {:.4e}]  \
                 {} levels, {} passages (crude Monte Carlo: {:.3e} for the same CoV)\n",
                t.limit.channel,
                t.limit.barrier.as_str(),
                t.limit.threshold,
                t.unit,
                r.p,
                r.cov,
                100.0 * r.config.confidence_level,
                r.interval.0,
                r.interval.1,
                r.levels.len(),
                r.evaluations,
                mc_equivalent(r.p, r.cov)
            );
            for n in &t.notes {
                out += &format!("note: {n}\n");
            }
        }
        for f in &self.files {
            out += &format!("wrote {}\n", f.display());
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand_distr::{Distribution, StandardNormal};

    /// A one-span car scenario with white-noise body forces: both random inputs.
    fn scenario() -> Scenario {
        let text = crate::tasks::run::DEFAULT_SCENARIO
            .replace("spans = 5", "spans = 1")
            .replace("lambda_max_m = 80.0", "lambda_max_m = 10.0")
            .replace("free_vibration_s = 1.0", "free_vibration_s = 0.1")
            + "\n[mass_excitation]\nband_max_hz = 20.0\n\
               carriage = { d_intensity = { value = 4.0e5, unit = \"N^2*s\" } }\n\
               bogies = { d_intensity = { value = 1.0e5, unit = \"N^2*s\" } }\n";
        Scenario::parse(std::path::Path::new("one-span-noise.toml"), &text).unwrap()
    }

    /// The passage of the d normals that realisation stream i gives is realisation i of
    /// `maglev run` (profile and body forces), bit for bit; the nominal passage u = 0 counts d,
    /// and a wrong number of normals is refused.
    #[test]
    fn passage_of_the_stream_normals_is_the_realisation() {
        let s = scenario();
        let cat = Catalogue::bundled().unwrap();
        let v = 100.0 / 3.6;
        let model = PassageOfNormals {
            scenario: &s,
            catalogue: &cat,
            speed_m_s: v,
            window_start_s: 20.0 / v,
        };
        let d = model.dimension().unwrap();
        let mut rng = crate::rng::realization_rng(9, 3).unwrap();
        let u: Vec<f64> = (0..d).map(|_| StandardNormal.sample(&mut rng)).collect();
        let (given, r) = model.passage(Some(&u)).unwrap();
        let mut stream = PreparedPassage::new(&s, &cat, v, Some((9, 3))).unwrap();
        assert_eq!(given.profile, stream.profile);
        assert_eq!(r.unwrap(), stream.run().unwrap());
        let profile_normals = given
            .harmonic_variances_m2
            .unwrap()
            .iter()
            .filter(|&&w| w > 0.0)
            .count()
            * 2;
        assert!(
            d > profile_normals,
            "body-force normals follow the profile's"
        );
        assert!(model.passage(Some(&u[1..])).is_err());
        let mut longer = u.clone();
        longer.push(0.0);
        assert!(model.passage(Some(&longer)).is_err());
    }

    #[test]
    fn extremes_per_barrier() {
        let x = [0.5, -2.0, 1.5];
        assert_eq!(extreme(Barrier::Upper, &x).to_bits(), 1.5f64.to_bits());
        assert_eq!(extreme(Barrier::Lower, &x).to_bits(), 2.0f64.to_bits());
        assert_eq!(extreme(Barrier::Abs, &x).to_bits(), 2.0f64.to_bits());
        assert_eq!(oriented(Barrier::Lower, -1.0).to_bits(), 1.0f64.to_bits());
    }
}
