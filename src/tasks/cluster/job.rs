//! `DIR/job.toml`: what `maglev cluster submit` was asked (scenario copy and its hash, seed,
//! ranges, binary and version, Slurm options) and every submission's job ids, read back by
//! `status` and `resume`. Plain TOML, written atomically (temporary file and rename).

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::split::PartRange;
use crate::error::{Error, Result};

/// File name of the record in the job folder.
pub const JOB_FILE: &str = "job.toml";

/// Resources and extra options of every `sbatch` of the job.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SlurmOptions {
    /// Partition (`--partition`), Slurm's default if absent.
    pub partition: Option<String>,
    /// Time limit per task (`--time`), e.g. `01:00:00`.
    pub time: Option<String>,
    /// Cores per array task (`--cpus-per-task`); the part runs with as many threads.
    pub cpus_per_task: u32,
    /// Memory per node (`--mem`), e.g. `2G`.
    pub mem: Option<String>,
    /// Further `#SBATCH` options, one per line, as given.
    pub sbatch_args: Vec<String>,
}

/// One `sbatch` of the array (all tasks, or the ones resumed) and of its merge.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Submission {
    /// Job id of the array.
    pub array_job_id: Option<String>,
    /// The array tasks submitted, as `--array` spells them (e.g. `0-3` or `1,3`).
    pub array_tasks: String,
    /// Job id of the merge.
    pub merge_job_id: Option<String>,
    /// When, seconds since the Unix epoch.
    pub submitted_unix_s: u64,
}

/// The record of a cluster job.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JobRecord {
    /// Version of the maglev that wrote the scripts.
    pub maglev_version: String,
    /// The maglev binary the scripts run (absolute; must be visible on the compute nodes).
    pub binary: PathBuf,
    /// Scenario name.
    pub scenario_name: String,
    /// Where the scenario came from (a path, or `bundled:…`).
    pub scenario_source: String,
    /// The copy the tasks read, relative to the job folder.
    pub scenario_copy: String,
    /// SHA-256 (hex) of the copy's text.
    pub scenario_sha256: String,
    /// Working directory of every task (where `submit` ran: relative paths resolve as there).
    pub workdir: PathBuf,
    /// Spectrum folder passed to every task, if any.
    pub spectra_dir: Option<PathBuf>,
    /// Seed of the realisation family.
    pub seed: u64,
    /// First realisation K0.
    pub first_realization: u64,
    /// Realisations N.
    pub realizations: u64,
    /// Speeds of the scenario (passages = realisations × speeds).
    pub speeds: u64,
    /// Slurm options.
    pub slurm: SlurmOptions,
    /// The parts, one per array task.
    pub parts: Vec<PartRange>,
    /// Submissions, oldest first (none after `--dry-run`).
    #[serde(default)]
    pub submissions: Vec<Submission>,
}

impl JobRecord {
    /// Reads `dir/job.toml`, naming it on failure.
    pub fn read(dir: &Path) -> Result<Self> {
        let path = dir.join(JOB_FILE);
        let text = std::fs::read_to_string(&path).map_err(|e| {
            Error::bad_file(
                &path,
                "-",
                format!(
                    "cannot be read ({e}): is {} a maglev cluster job folder?",
                    dir.display()
                ),
            )
        })?;
        let job: JobRecord = toml::from_str(&text)
            .map_err(|e| Error::bad_file(&path, "-", format!("not a job record: {e}")))?;
        let tiles = job
            .parts
            .first()
            .is_some_and(|p| p.first == job.first_realization)
            && job.parts.windows(2).all(|w| w[0].end() == w[1].first)
            && job
                .parts
                .last()
                .is_some_and(|p| p.end() == job.first_realization + job.realizations);
        if !tiles {
            return Err(Error::bad_file(
                &path,
                "parts",
                "do not tile [first_realization, first_realization + realizations)",
            ));
        }
        Ok(job)
    }

    /// Writes `dir/job.toml` atomically.
    pub fn write(&self, dir: &Path) -> Result<()> {
        let text = format!(
            "# maglev cluster job: written by `maglev cluster submit`, updated by `resume`.\n{}",
            toml::to_string_pretty(self).expect("a job record serialises")
        );
        let path = dir.join(JOB_FILE);
        let tmp = dir.join(format!(".{JOB_FILE}.tmp"));
        std::fs::write(&tmp, text).map_err(|e| Error::io(&tmp, e))?;
        std::fs::rename(&tmp, &path).map_err(|e| Error::io(&path, e))
    }

    /// The last (realisation) index of the job, exclusive.
    pub fn end(&self) -> u64 {
        self.first_realization + self.realizations
    }
}
