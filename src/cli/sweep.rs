//! `maglev sweep` arguments.

use std::path::PathBuf;

use crate::error::Result;
use crate::tasks::sweep::{SpeedGrid, SweepInputs, SweepRequest};

/// Passages over a dense speed grid: barrier peaks, DAF and resonance maps.
#[derive(Debug, clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct SweepArgs {
    /// Scenario file (TOML).
    pub scenario: PathBuf,
    /// Speed grid FROM:TO:STEP in km/h, e.g. 20:500:1.
    #[arg(long)]
    pub speeds: String,
    /// Smooth guideway, one deterministic passage per speed (the default).
    #[arg(long, conflicts_with = "realizations")]
    pub smooth: bool,
    /// Random passages per speed (realisations 0..N of --seed).
    #[arg(long)]
    pub realizations: Option<u64>,
    /// Seed of the realisations.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output folder for sweep.parquet and its plots.
    #[arg(long)]
    pub out: PathBuf,
    /// Overwrite existing outputs.
    #[arg(long)]
    pub force: bool,
}

impl SweepArgs {
    /// The request these arguments describe.
    pub fn into_request(self) -> Result<SweepRequest> {
        Ok(SweepRequest {
            scenario: self.scenario,
            speeds: SpeedGrid::parse(&self.speeds)?,
            inputs: match self.realizations {
                Some(count) => SweepInputs::Realizations {
                    count,
                    seed: self.seed,
                },
                None => SweepInputs::Smooth,
            },
            out_dir: self.out,
            force: self.force,
        })
    }
}
