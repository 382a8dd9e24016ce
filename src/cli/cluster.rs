//! `maglev cluster submit|status|resume`: flags of the Slurm job-array commands.

use std::path::PathBuf;

use clap::{Args, Subcommand};

use crate::error::Result;
use crate::tasks::cluster::{ResumeRequest, SlurmOptions, StatusRequest, SubmitRequest};

/// Run a Monte Carlo on a Slurm cluster: a job array over realisation ranges, merged exactly.
#[derive(Debug, Args)]
pub struct ClusterArgs {
    /// The step.
    #[command(subcommand)]
    pub command: ClusterCommand,
}

/// Steps of a cluster job.
#[derive(Debug, Subcommand)]
pub enum ClusterCommand {
    /// Write the job array and merge scripts into DIR/slurm and submit them with sbatch.
    Submit(SubmitArgs),
    /// Parts done, running, pending and failed, passages done, ETA and the merge.
    Status {
        /// The job folder (--out of submit).
        dir: PathBuf,
    },
    /// Resubmit only the failed or missing parts, and the merge.
    Resume {
        /// The job folder (--out of submit).
        dir: PathBuf,
    },
}

/// Flags of `maglev cluster submit`.
#[derive(Debug, Args)]
pub struct SubmitArgs {
    /// Scenario file (default: the bundled scenarios/lowspeed-tongji-5span.toml).
    pub scenario: Option<PathBuf>,
    /// Passages per speed N of the whole job.
    #[arg(long)]
    pub realizations: u64,
    /// Array tasks K (each runs about N/K realisations).
    #[arg(long)]
    pub tasks: u64,
    /// Seed of the realisation family.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// First realisation index K0 (the job covers [K0, K0 + N)).
    #[arg(long, default_value_t = 0)]
    pub first_realization: u64,
    /// Job folder (scripts, parts, merged result).
    #[arg(long)]
    pub out: PathBuf,
    /// Slurm partition.
    #[arg(long)]
    pub partition: Option<String>,
    /// Time limit per task, as sbatch takes it (e.g. 01:30:00).
    #[arg(long)]
    pub time: Option<String>,
    /// Cores per task (the part runs with as many threads).
    #[arg(long, default_value_t = 1)]
    pub cpus_per_task: u32,
    /// Memory per task, as sbatch takes it (e.g. 2G).
    #[arg(long)]
    pub mem: Option<String>,
    /// Further sbatch option for both scripts, e.g. --sbatch-arg=--qos=debug (repeatable).
    #[arg(long, allow_hyphen_values = true)]
    pub sbatch_arg: Vec<String>,
    /// Write the scripts and job.toml only; submit nothing.
    #[arg(long)]
    pub dry_run: bool,
    /// Replace the job in an existing folder (its record, scripts, parts and result).
    #[arg(long)]
    pub force: bool,
}

impl SubmitArgs {
    /// The library request; `spectra_dir` is the global `--spectra-dir`.
    pub fn into_request(self, spectra_dir: Option<PathBuf>) -> SubmitRequest {
        SubmitRequest {
            scenario: self.scenario,
            realizations: self.realizations,
            tasks: self.tasks,
            seed: self.seed,
            first_realization: self.first_realization,
            out_dir: self.out,
            slurm: SlurmOptions {
                partition: self.partition,
                time: self.time,
                cpus_per_task: self.cpus_per_task,
                mem: self.mem,
                sbatch_args: self.sbatch_arg,
            },
            spectra_dir,
            binary: None,
            dry_run: self.dry_run,
            force: self.force,
        }
    }
}

impl ClusterArgs {
    /// Runs the step; returns the text to print.
    pub fn run(self, spectra_dir: Option<PathBuf>) -> Result<String> {
        match self.command {
            ClusterCommand::Submit(a) => Ok(a.into_request(spectra_dir).run()?.render()),
            ClusterCommand::Status { dir } => Ok(StatusRequest { dir }.run()?.render()),
            ClusterCommand::Resume { dir } => Ok(ResumeRequest { dir }.run()?.render()),
        }
    }
}
