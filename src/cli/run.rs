//! `maglev run` and `maglev merge`: flags of the Monte Carlo run and of merging runs.

use std::path::PathBuf;

use crate::tasks::run::{MergeRequest, RunRequest};

/// The main job: Monte Carlo over random guideways for every speed of a scenario.
#[derive(Debug, clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct RunArgs {
    /// Scenario file (default: the bundled scenarios/lowspeed-tongji-5span.toml).
    scenario: Option<PathBuf>,
    /// Passages per speed.
    #[arg(long, default_value_t = 8)]
    realizations: u64,
    /// First realisation index (the run covers [K, K + N)).
    #[arg(long, default_value_t = 0)]
    first_realization: u64,
    /// Seed of the realisation family.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Output folder.
    #[arg(long, default_value = "maglev-run")]
    out: PathBuf,
    /// Overwrite existing outputs.
    #[arg(long)]
    force: bool,
}

impl RunArgs {
    /// The request these flags describe.
    pub fn into_request(self) -> RunRequest {
        RunRequest {
            scenario: self.scenario,
            realizations: self.realizations,
            first_realization: self.first_realization,
            seed: self.seed,
            out_dir: self.out,
            force: self.force,
        }
    }
}

/// Merge runs of one scenario and seed over disjoint realisation ranges into the run over their
/// union (bit-identical to running the union at once).
#[derive(Debug, clap::Args)]
pub struct MergeArgs {
    /// Output folders of `maglev run` (two or more), or a folder of parts (e.g. DIR/parts).
    #[arg(required = true, num_args = 1..)]
    runs: Vec<PathBuf>,
    /// Realisations the parts must tile exactly, A..B (default: their own hull).
    #[arg(long, value_parser = parse_range)]
    realization_range: Option<std::ops::Range<u64>>,
    /// Output folder of the merged run.
    #[arg(long)]
    out: PathBuf,
    /// Overwrite existing outputs.
    #[arg(long)]
    force: bool,
}

impl MergeArgs {
    /// The request these flags describe.
    pub fn into_request(self) -> MergeRequest {
        MergeRequest {
            inputs: self.runs,
            realization_range: self.realization_range,
            out_dir: self.out,
            force: self.force,
        }
    }
}

fn parse_range(s: &str) -> std::result::Result<std::ops::Range<u64>, String> {
    match crate::tasks::run::parts::parse_ranges(s).as_deref() {
        Some([r]) => Ok(r.clone()),
        _ => Err(format!(
            "'{s}' is not A..B with A < B (realisation indices)"
        )),
    }
}
