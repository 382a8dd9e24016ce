//! First-mode frequency of a measured ambient-vibration record, beside the published value.
//!
//! Reads the vendored steel-frame record `tests/data/steel-frame-weimar/measurement_1.parquet`
//! (240 s at 256 Hz, five usable channels; see that folder's README and PROVENANCE), estimates
//! the first natural frequency by frequency domain decomposition (FDD) and by the averaged
//! normalised PSD (ANPSD), each with its 95 % moving-block bootstrap interval, and prints them
//! beside the published first frequency of the frame (multi-setup SSI, 1.229 Hz).
//!
//! ```sh
//! cargo run --release --example first_frequency
//! ```

use std::path::PathBuf;

use maglev_stochastic::analysis::modal::estimate::MIN_PEAK_SHARE;
use maglev_stochastic::analysis::modal::{
    Band, PeakEstimate, PeakSettings, identify_anpsd, identify_fdd,
};
use maglev_stochastic::analysis::record::uniform_rate;
use maglev_stochastic::analysis::{Average, Detrend, WelchConfig, Window};
use maglev_stochastic::output::read_record;

/// Published first natural frequency of the frame (tests/data/steel-frame-weimar/README.md), Hz.
const PUBLISHED_F1_HZ: f64 = 1.229;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/steel-frame-weimar/measurement_1.parquet");
    // `ref_z` is unusable (the source excludes it); the time column gives the sampling rate.
    let names = ["vib_l", "vib_r", "vib_t", "ref_x", "ref_y", "t_s"];
    let record = read_record(&path, &names)?;
    let (channels, time) = record.columns.split_at(names.len() - 1);
    let fs = uniform_rate(&time[0], "t_s")?;
    let channels: Vec<&[f64]> = channels.iter().map(Vec::as_slice).collect();

    // 8192-sample segments: Δf = fs/8192 = 0.031 Hz, K = 14 half-overlapping segments.
    let nperseg = 8192;
    let (hann, detrend, mean) = (Window::HannPeriodic, Detrend::Constant, Average::Mean);
    let cfg = WelchConfig::new(channels[0].len(), nperseg, 0.5, None, hann, detrend, mean)?;
    let settings = PeakSettings {
        band: Band::measured_default(fs, nperseg),
        prominence_user_db: 3.0,
        min_peak_share: MIN_PEAK_SHARE,
        confidence_level: 0.95,
        n_bootstrap: 999,
        seed: 0,
    };
    let fdd = identify_fdd(&channels, fs, cfg, &settings)?;
    let anpsd = identify_anpsd(&channels, fs, cfg, &settings)?;

    println!(
        "{}: {} samples at {fs} Hz, {} channels",
        path.display(),
        channels[0].len(),
        channels.len()
    );
    println!(
        "search band {:.3}–{:.1} Hz, Δf = {:.4} Hz\n",
        settings.band.f_min_hz, settings.band.f_max_hz, fdd.resolution_hz
    );
    println!(
        "{:<8} {:>9} {:>22} {:>11} {:>11}",
        "method", "f1 [Hz]", "95 % interval [Hz]", "published", "difference"
    );
    let row = |name: &str, e: &PeakEstimate| {
        let diff = 100.0 * (e.frequency_hz / PUBLISHED_F1_HZ - 1.0);
        println!(
            "{name:<8} {:>9.4} {:>22} {:>11.3} {:>10.2} %",
            e.frequency_hz,
            format!("[{:.4}, {:.4}]", e.ci_hz.0, e.ci_hz.1),
            PUBLISHED_F1_HZ,
            diff
        );
    };
    row("FDD", &fdd);
    row("ANPSD", &anpsd);
    if let Some(m) = fdd.mode_check {
        println!(
            "\nFDD mode check: MAC(u1 at the peak, ±1 bin) = {:.3}, s2/s1 = {:.3}",
            m.mac, m.s2_over_s1
        );
    }
    Ok(())
}
