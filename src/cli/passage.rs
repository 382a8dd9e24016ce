//! `maglev modes` and `maglev simulate`: flags of the frozen-car modes and of one passage.

use std::path::PathBuf;

use crate::tasks::modes::ModesRequest;
use crate::tasks::simulate::SimulateRequest;

/// Natural frequencies of the bare spans and of the car–guideway system frozen at a position.
#[derive(Debug, clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct ModesArgs {
    /// Scenario file (TOML).
    scenario: PathBuf,
    /// Car-centre position, m (default: centre of the middle span).
    #[arg(long)]
    car_position_m: Option<f64>,
    /// Output Parquet file.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Overwrite an existing output.
    #[arg(long)]
    force: bool,
}

impl ModesArgs {
    /// The request these flags describe.
    pub fn into_request(self) -> ModesRequest {
        ModesRequest {
            scenario: self.scenario,
            car_position_m: self.car_position_m,
            out: self.out,
            force: self.force,
        }
    }
}

/// One passage of the scenario's vehicle over the VFIFE guideway.
#[derive(Debug, clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct SimulateArgs {
    /// Scenario file (TOML).
    scenario: PathBuf,
    /// Speed, km/h.
    #[arg(long)]
    speed_km_h: f64,
    /// Seed of the irregularity realisation (needs an [irregularity] section).
    #[arg(long, conflicts_with = "smooth")]
    irregularity_seed: Option<u64>,
    /// Realisation index of the seed (reproduces realisation i of `maglev run`).
    #[arg(long, default_value_t = 0, requires = "irregularity_seed")]
    realization: u64,
    /// Smooth guideway (the default).
    #[arg(long)]
    smooth: bool,
    /// Output folder for timeseries.parquet and summary.parquet.
    #[arg(long, default_value = "maglev-simulate")]
    out: PathBuf,
    /// Overwrite existing outputs.
    #[arg(long)]
    force: bool,
}

impl SimulateArgs {
    /// The request these flags describe (`--smooth` is the default without a seed).
    pub fn into_request(self) -> SimulateRequest {
        SimulateRequest {
            scenario: self.scenario,
            speed_m_s: crate::units::km_h_to_m_s(self.speed_km_h),
            irregularity_seed: self.irregularity_seed,
            realization: self.realization,
            out_dir: self.out,
            force: self.force,
        }
    }
}
