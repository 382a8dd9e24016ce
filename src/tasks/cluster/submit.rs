//! `maglev cluster submit`: splits the realisations over a job array, writes the scripts and the
//! job record, and submits the array and its merge (`--dependency=afterok`).

use std::path::{Path, PathBuf};

use sha2::{Digest, Sha256};

use super::job::{JobRecord, SlurmOptions, Submission};
use super::script::{self, ARRAY_SCRIPT, MERGE_SCRIPT, PARTS_DIR, RESULT_DIR, SLURM_DIR};
use super::slurm;
use super::split::split;
use crate::error::{Error, Result};
use crate::scenario::Scenario;
use crate::spectra::Catalogue;
use crate::tasks::run::{DEFAULT_SCENARIO, DEFAULT_SCENARIO_PATH};

/// Name of the scenario copy in the job folder.
const SCENARIO_COPY: &str = "scenario.toml";

/// A `maglev cluster submit` request.
#[derive(Debug, Clone, PartialEq)]
pub struct SubmitRequest {
    /// Scenario file; `None` for the bundled default.
    pub scenario: Option<PathBuf>,
    /// Realisations N.
    pub realizations: u64,
    /// Array tasks K.
    pub tasks: u64,
    /// Seed.
    pub seed: u64,
    /// First realisation K0.
    pub first_realization: u64,
    /// Job folder.
    pub out_dir: PathBuf,
    /// Slurm options.
    pub slurm: SlurmOptions,
    /// Spectrum folder (as the global `--spectra-dir`), else the one `maglev run` would discover.
    pub spectra_dir: Option<PathBuf>,
    /// The maglev binary the scripts run; `None` for this one.
    pub binary: Option<PathBuf>,
    /// Write the scripts and the record only.
    pub dry_run: bool,
    /// Replace an existing job folder's record, scripts, parts and result.
    pub force: bool,
}

/// What `submit` (or `resume`) did.
#[derive(Debug, Clone, PartialEq)]
pub struct SubmitReport {
    /// The job folder.
    pub dir: PathBuf,
    /// Array tasks submitted (`--array` list) and realisations they cover.
    pub tasks: String,
    /// Number of tasks and realisations submitted.
    pub counts: (usize, u64),
    /// The submission (job ids), `None` after a dry run.
    pub submission: Option<Submission>,
    /// Files written.
    pub files: Vec<PathBuf>,
    /// Why nothing was submitted, when nothing was to do.
    pub note: Option<String>,
}

impl SubmitReport {
    /// Printed lines: job ids or how to submit by hand.
    pub fn render(&self) -> String {
        let mut out = String::new();
        for f in &self.files {
            out += &format!("wrote {}\n", f.display());
        }
        let (n_tasks, n_real) = self.counts;
        let array = self.dir.join(SLURM_DIR).join(ARRAY_SCRIPT);
        let merge = self.dir.join(SLURM_DIR).join(MERGE_SCRIPT);
        if let Some(note) = &self.note {
            return out + note + "\n";
        }
        match &self.submission {
            Some(s) => {
                if let Some(id) = &s.array_job_id {
                    out += &format!(
                        "submitted array job {id} (tasks {}: {n_tasks} parts, {n_real} realisations)\n",
                        self.tasks
                    );
                }
                if let Some(id) = &s.merge_job_id {
                    out += &format!(
                        "submitted merge job {id} into {}\n",
                        self.dir.join(RESULT_DIR).display()
                    );
                }
                out += &format!(
                    "follow it with: maglev cluster status {}\n",
                    self.dir.display()
                );
            }
            None => {
                out += &format!(
                    "dry run: nothing submitted; submit by hand with\n  id=$(sbatch --parsable {})\n  \
                     sbatch --dependency=afterok:$id {}\n",
                    array.display(),
                    merge.display()
                );
            }
        }
        out
    }
}

/// Seconds since the Unix epoch.
pub(super) fn now_unix_s() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs())
}

fn absolute(p: &Path) -> Result<PathBuf> {
    std::path::absolute(p).map_err(|e| Error::io(p, e))
}

/// Checks a value that goes into an `#SBATCH` line: one line, and for a plain value no blank.
fn check_directive(flag: &str, value: &str, plain: bool) -> Result<()> {
    let bad = value.contains(['\n', '\r'])
        || value.is_empty()
        || (plain && value.contains(char::is_whitespace));
    if bad {
        return Err(Error::invalid(
            flag,
            format!("{value:?}"),
            if plain {
                "must be one word (it goes into an #SBATCH line)"
            } else {
                "must be one non-empty line (it goes into an #SBATCH line)"
            },
        ));
    }
    Ok(())
}

fn check_options(s: &SlurmOptions) -> Result<()> {
    if s.cpus_per_task == 0 {
        return Err(Error::invalid("--cpus-per-task", 0, "must be at least 1"));
    }
    for (flag, v) in [
        ("--partition", &s.partition),
        ("--time", &s.time),
        ("--mem", &s.mem),
    ] {
        if let Some(v) = v {
            check_directive(flag, v, true)?;
        }
    }
    for a in &s.sbatch_args {
        check_directive("--sbatch-arg", a, false)?;
        if !a.starts_with('-') {
            return Err(Error::invalid(
                "--sbatch-arg",
                a,
                "must be an sbatch option, e.g. --qos=debug",
            ));
        }
    }
    Ok(())
}

/// Removes what a previous job left in `dir` (with `--force`), and nothing else.
fn clear_job(dir: &Path) -> Result<()> {
    for sub in [SLURM_DIR, PARTS_DIR, RESULT_DIR] {
        let p = dir.join(sub);
        if p.exists() {
            std::fs::remove_dir_all(&p).map_err(|e| Error::io(&p, e))?;
        }
    }
    for f in [super::job::JOB_FILE, SCENARIO_COPY] {
        let p = dir.join(f);
        if p.exists() {
            std::fs::remove_file(&p).map_err(|e| Error::io(&p, e))?;
        }
    }
    Ok(())
}

/// Writes the two scripts of `job` into `dir/slurm` (with its `logs` folder); returns them.
pub(super) fn write_scripts(job: &JobRecord, dir: &Path) -> Result<[PathBuf; 2]> {
    let slurm_dir = dir.join(SLURM_DIR);
    let logs = slurm_dir.join("logs");
    std::fs::create_dir_all(&logs).map_err(|e| Error::io(&logs, e))?;
    let array = slurm_dir.join(ARRAY_SCRIPT);
    let merge = slurm_dir.join(MERGE_SCRIPT);
    for (path, text) in [
        (&array, script::array_script(job, dir)),
        (&merge, script::merge_script(job, dir)),
    ] {
        std::fs::write(path, text).map_err(|e| Error::io(path, e))?;
    }
    Ok([array, merge])
}

/// Submits the array tasks `tasks` (`None`: the script's own `--array`, all of them) and the merge
/// after them and after `also_after` (older arrays still queued); records the submission.
pub(super) fn submit(
    job: &mut JobRecord,
    dir: &Path,
    tasks: Option<&str>,
    also_after: &[String],
) -> Result<Submission> {
    let slurm_dir = dir.join(SLURM_DIR);
    let mut submission = Submission {
        array_job_id: None,
        array_tasks: tasks.map_or_else(|| format!("0-{}", job.parts.len() - 1), str::to_string),
        merge_job_id: None,
        submitted_unix_s: now_unix_s(),
    };
    let mut after: Vec<String> = also_after
        .iter()
        .map(|id| format!("afterany:{id}"))
        .collect();
    if !submission.array_tasks.is_empty() {
        let options: Vec<String> = tasks.map(|t| format!("--array={t}")).into_iter().collect();
        let id = slurm::sbatch(&slurm_dir.join(ARRAY_SCRIPT), &options)?;
        after.insert(0, format!("afterok:{id}"));
        submission.array_job_id = Some(id);
        // recorded before the merge is submitted, so that a refused merge can be resumed
        job.submissions.push(submission.clone());
        job.write(dir)?;
        job.submissions.pop();
    }
    let options: Vec<String> = (!after.is_empty())
        .then(|| format!("--dependency={}", after.join(",")))
        .into_iter()
        .collect();
    let merged = slurm::sbatch(&slurm_dir.join(MERGE_SCRIPT), &options);
    if let Ok(id) = &merged {
        submission.merge_job_id = Some(id.clone());
    }
    job.submissions.push(submission.clone());
    job.write(dir)?;
    merged.map_err(|e| match (&submission.array_job_id, e) {
        (
            Some(array),
            Error::InvalidInput {
                what,
                value,
                allowed,
            },
        ) => Error::InvalidInput {
            what,
            value,
            allowed: format!(
                "{allowed}; array job {array} was submitted: fix the cause and run maglev cluster \
                 resume {} to submit the merge",
                dir.display()
            ),
        },
        (_, e) => e,
    })?;
    Ok(submission)
}

impl SubmitRequest {
    /// Checks everything, writes the job folder and submits (unless a dry run).
    pub fn run(&self) -> Result<SubmitReport> {
        let parts = split(self.first_realization, self.realizations, self.tasks)?;
        check_options(&self.slurm)?;
        let (text, source) = match &self.scenario {
            Some(p) => (
                std::fs::read_to_string(p).map_err(|e| Error::io(p, e))?,
                absolute(p)?.display().to_string(),
            ),
            None => (
                DEFAULT_SCENARIO.to_string(),
                DEFAULT_SCENARIO_PATH.to_string(),
            ),
        };
        let scenario_path = self
            .scenario
            .clone()
            .unwrap_or_else(|| PathBuf::from(DEFAULT_SCENARIO_PATH));
        let scenario = Scenario::parse(&scenario_path, &text)?;
        let Some(irregularity) = &scenario.irregularity else {
            return Err(Error::bad_file(
                &scenario_path,
                "irregularity",
                "maglev run needs an [irregularity] section (the random input)",
            ));
        };
        let spectra_dir = Catalogue::discovered_dir(self.spectra_dir.as_deref())
            .map(|d| absolute(&d))
            .transpose()?;
        Catalogue::discover(spectra_dir.as_deref())?
            .resolve(&irregularity.spectrum, &Default::default())
            .map_err(|e| e.in_file(&scenario_path))?;
        let binary = match &self.binary {
            Some(b) => absolute(b)?,
            None => std::env::current_exe().map_err(|e| Error::io("maglev binary", e))?,
        };
        if !self.dry_run {
            slurm::require("sbatch")?;
        }
        let dir = absolute(&self.out_dir)?;
        if dir.exists() {
            if !self.force {
                return Err(Error::OutputExists(dir));
            }
            clear_job(&dir)?;
        }
        std::fs::create_dir_all(dir.join(PARTS_DIR)).map_err(|e| Error::io(&dir, e))?;
        let copy = dir.join(SCENARIO_COPY);
        std::fs::write(&copy, &text).map_err(|e| Error::io(&copy, e))?;
        let mut job = JobRecord {
            maglev_version: env!("CARGO_PKG_VERSION").to_string(),
            binary,
            scenario_name: scenario.name.clone(),
            scenario_source: source,
            scenario_copy: SCENARIO_COPY.to_string(),
            scenario_sha256: format!("{:x}", Sha256::digest(text.as_bytes())),
            workdir: absolute(Path::new("."))?,
            spectra_dir,
            seed: self.seed,
            first_realization: self.first_realization,
            realizations: self.realizations,
            speeds: scenario.simulation.speeds_m_s.len() as u64,
            slurm: self.slurm.clone(),
            parts,
            submissions: Vec::new(),
        };
        let [array, merge] = write_scripts(&job, &dir)?;
        job.write(&dir)?;
        let submission = if self.dry_run {
            None
        } else {
            Some(submit(&mut job, &dir, None, &[])?)
        };
        Ok(SubmitReport {
            tasks: format!("0-{}", job.parts.len() - 1),
            counts: (job.parts.len(), job.realizations),
            dir: dir.clone(),
            submission,
            files: vec![dir.join(super::job::JOB_FILE), copy, array, merge],
            note: None,
        })
    }
}
