//! `maglev pem`: clap arguments of the pseudo-excitation method.

use std::path::PathBuf;

use crate::error::{Error, Result};
use crate::tasks::pem::{DEFAULT_LINES, PemRequest};
use crate::units::km_h_to_m_s;

/// σ(t) of a passage by the pseudo-excitation method (methods.md §2): no sampling error, for
/// the linear(ised) system.
#[derive(Debug, clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct PemArgs {
    /// Scenario file (TOML) with an [irregularity] section.
    pub scenario: PathBuf,
    /// Speed, km/h.
    #[arg(long)]
    pub speed_km_h: f64,
    /// Frequency lines at most (all cells of the band when there are fewer: exact).
    #[arg(long, default_value_t = DEFAULT_LINES)]
    pub lines: usize,
    /// Output folder.
    #[arg(long, default_value = "maglev-pem")]
    pub out: PathBuf,
    /// A folder holding the sigma_mc.parquet of an earlier `--monte-carlo` run: its band goes
    /// into the σ(t) plot.
    #[arg(long)]
    pub compare_run: Option<PathBuf>,
    /// Also run N Monte Carlo passages (realisations 0…N−1 of --seed, as `maglev run`) and
    /// write their σ(t) with its 95 % χ² interval as sigma_mc.parquet.
    #[arg(long)]
    pub monte_carlo: Option<u64>,
    /// Seed of the Monte Carlo passages.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Overwrite existing outputs.
    #[arg(long)]
    pub force: bool,
}

impl PemArgs {
    /// The request (speed in m/s).
    pub fn into_request(self) -> Result<PemRequest> {
        if !(self.speed_km_h.is_finite() && self.speed_km_h > 0.0) {
            return Err(Error::invalid(
                "--speed-km-h",
                self.speed_km_h,
                "must be > 0",
            ));
        }
        if self.lines == 0 {
            return Err(Error::invalid("--lines", self.lines, "must be ≥ 1"));
        }
        Ok(PemRequest {
            scenario: self.scenario,
            speed_m_s: km_h_to_m_s(self.speed_km_h),
            lines: self.lines,
            out_dir: self.out,
            force: self.force,
            compare_run: self.compare_run,
            monte_carlo: self.monte_carlo,
            seed: self.seed,
        })
    }
}
