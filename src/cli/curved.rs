//! `maglev stability` and `maglev curve-response`: flags of the curved-track commands.

use std::path::PathBuf;

use crate::tasks::curve_response::CurveResponseRequest;
use crate::tasks::stability::StabilityRequest;

/// `maglev stability` flags.
#[derive(Debug, clap::Args)]
pub struct StabilityArgs {
    /// Scenario file (TOML, see `curved::scenario`).
    scenario: PathBuf,
    /// Output folder for eigenvalues.parquet and critical_speeds.parquet.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Overwrite existing outputs.
    #[arg(long)]
    force: bool,
}

impl StabilityArgs {
    /// The request these flags describe.
    pub fn into_request(self) -> StabilityRequest {
        StabilityRequest {
            scenario: self.scenario,
            out_dir: self.out,
            force: self.force,
        }
    }
}

/// `maglev curve-response` flags.
#[derive(Debug, clap::Args)]
pub struct CurveResponseArgs {
    /// Scenario file (TOML).
    scenario: PathBuf,
    /// Vehicle speed, km/h.
    #[arg(long)]
    speed_km_h: f64,
    /// Monte Carlo paths (default: the scenario's simulation.paths).
    #[arg(long)]
    paths: Option<u64>,
    /// Base seed (default: the scenario's simulation.seed).
    #[arg(long)]
    seed: Option<u64>,
    /// Output folder for covariance.parquet, psd.parquet, target_psd.parquet and
    /// exceedance.parquet.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Overwrite existing outputs.
    #[arg(long)]
    force: bool,
}

impl CurveResponseArgs {
    /// The request these flags describe.
    pub fn into_request(self) -> CurveResponseRequest {
        CurveResponseRequest {
            scenario: self.scenario,
            speed_km_h: self.speed_km_h,
            paths: self.paths,
            seed: self.seed,
            out_dir: self.out,
            force: self.force,
        }
    }
}
