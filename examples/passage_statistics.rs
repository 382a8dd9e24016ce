//! One random passage of the bundled maglev scenario and its per-channel statistics.
//!
//! Loads `scenarios/lowspeed-tongji-5span.toml`, simulates realisation 0 of seed 1 (the passage
//! `maglev run` makes first) at the scenario's first speed, and prints for every recorded channel
//! its extreme (largest |x|, with sign), mean and RMS over the analysis window of `maglev run`:
//! from t = 2λ_max/v on, when the rearmost magnet has left the profile's lead-in taper. Nothing is
//! written to disk.
//!
//! ```sh
//! cargo run --release --example passage_statistics
//! ```

use std::path::PathBuf;
use std::time::Instant;

use maglev_stochastic::coupled::ChannelSummary;
use maglev_stochastic::scenario::Scenario;
use maglev_stochastic::scenario::passage::PreparedPassage;
use maglev_stochastic::spectra::Catalogue;
use maglev_stochastic::units::m_s_to_km_h;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenarios/lowspeed-tongji-5span.toml");
    let scenario = Scenario::load(&path)?;
    let (Some(&speed_m_s), Some(irregularity)) = (
        scenario.simulation.speeds_m_s.first(),
        &scenario.irregularity,
    ) else {
        return Err("the scenario needs a speed and an [irregularity] section".into());
    };

    // realisation 0 of seed 1: its profile and inputs exactly as `maglev run` draws them
    let mut passage =
        PreparedPassage::new(&scenario, &Catalogue::bundled()?, speed_m_s, Some((1, 0)))?;
    let clock = Instant::now();
    let result = passage.run()?;
    let elapsed_s = clock.elapsed().as_secs_f64();

    let window_start_s = irregularity.window_start_s(speed_m_s);
    let k0 = result.t_s.partition_point(|&t| t < window_start_s);
    println!(
        "{} at {:.0} km/h, realisation 0 of seed 1: Δt = {:.3e} s, {} samples, simulated in {elapsed_s:.2} s",
        scenario.name,
        m_s_to_km_h(speed_m_s),
        result.dt_s,
        result.t_s.len()
    );
    println!(
        "analysis window {window_start_s:.2} … {:.2} s ({} samples)\n",
        result.t_s.last().copied().unwrap_or(f64::NAN),
        result.t_s.len() - k0
    );
    println!(
        "{:<24} {:>12} {:>12} {:>12}  unit",
        "channel", "extreme", "mean", "RMS"
    );
    for (spec, data) in result.channels.iter().zip(&result.data) {
        let window = &data[k0..];
        let s = ChannelSummary::of(&spec.name, spec.unit, window);
        let extreme = if s.max >= -s.min { s.max } else { s.min };
        println!(
            "{:<24} {extreme:>12.4e} {:>12.4e} {:>12.4e}  {}",
            s.channel, s.mean, s.rms, s.quantity_unit
        );
    }
    for e in &result.events {
        let (kind, count, magnet) = (e.kind.as_str(), e.count, e.point);
        println!("warning: {kind} in {count} steps at magnet {magnet}");
    }
    Ok(())
}
