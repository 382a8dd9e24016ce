//! `maglev rare`: the clap arguments of the subset-simulation command (tasks::rare).

use std::path::PathBuf;

use clap::ValueEnum;

use crate::error::{Error, Result};
use crate::scenario::{Barrier, Limit};
use crate::tasks::rare::RareRequest;
use crate::units::km_h_to_m_s;

/// Barrier of the target.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum BarrierArg {
    /// Passage maximum above the threshold.
    Upper,
    /// Passage minimum below the threshold.
    Lower,
    /// Passage maximum of |x| above the threshold.
    Abs,
}

/// Design-level probability that a passage extreme exceeds a threshold, by subset simulation,
/// with the most probable failing guideway.
#[derive(Debug, clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct RareArgs {
    /// Scenario file.
    pub scenario: PathBuf,
    /// Speed, km/h.
    #[arg(long)]
    pub speed_km_h: f64,
    /// Channel (as in `maglev simulate`'s time series); without it, the scenario's
    /// [[analysis.limits]] are the targets.
    #[arg(long)]
    pub channel: Option<String>,
    /// Barrier of the target.
    #[arg(long, value_enum)]
    pub barrier: Option<BarrierArg>,
    /// Threshold in the channel's SI unit.
    #[arg(long)]
    pub threshold: Option<f64>,
    /// Samples per level N (a multiple of 1/p0).
    #[arg(long, default_value_t = 1000)]
    pub samples_per_level: usize,
    /// Conditional probability of the intermediate levels, in (0, 0.5] with 1/p0 an integer.
    #[arg(long, default_value_t = 0.1)]
    pub p0: f64,
    /// Seed of the streams.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output folder.
    #[arg(long, default_value = "maglev-rare")]
    pub out: PathBuf,
    /// Overwrite existing outputs.
    #[arg(long)]
    pub force: bool,
}

impl RareArgs {
    /// The library request; --channel, --barrier and --threshold go together.
    pub fn into_request(self) -> Result<RareRequest> {
        let target = match (self.channel, self.barrier, self.threshold) {
            (None, None, None) => None,
            (Some(channel), Some(barrier), Some(threshold)) => Some(Limit {
                channel,
                barrier: match barrier {
                    BarrierArg::Upper => Barrier::Upper,
                    BarrierArg::Lower => Barrier::Lower,
                    BarrierArg::Abs => Barrier::Abs,
                },
                threshold,
            }),
            (c, b, _) => {
                let missing = if c.is_none() {
                    "--channel"
                } else if b.is_none() {
                    "--barrier"
                } else {
                    "--threshold"
                };
                return Err(Error::invalid(
                    missing,
                    "(missing)",
                    "--channel, --barrier and --threshold go together (or none of them: the \
                     scenario's [[analysis.limits]])",
                ));
            }
        };
        Ok(RareRequest {
            scenario: self.scenario,
            speed_m_s: km_h_to_m_s(self.speed_km_h),
            target,
            samples_per_level: self.samples_per_level,
            p0: self.p0,
            seed: self.seed,
            out_dir: self.out,
            force: self.force,
        })
    }
}
