//! Synthesise a guideway irregularity profile from a catalogue spectrum and check it by Welch.
//!
//! Loads the bundled spectrum catalogue (`spectra/`), draws realisation 0 of seed 1 of the
//! German low-interference vertical spectrum over 1–150 m wavelengths (random amplitudes, the
//! Monte Carlo default), estimates its PSD per cycle/m by Welch and compares the sample variance
//! with the variance the target PSD integrates to over the synthesised band.
//!
//! ```sh
//! cargo run --release --example profile_psd
//! ```

use std::collections::BTreeMap;
use std::f64::consts::PI;

use maglev_stochastic::analysis::{Average, Detrend, WelchConfig, WelchPlan, Window};
use maglev_stochastic::excitation::{Amplitudes, ProfileGrid, ProfileSynthesizer};
use maglev_stochastic::rng::realization_rng;
use maglev_stochastic::spectra::{Catalogue, WavelengthBand};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let catalogue = Catalogue::bundled()?;
    let spectrum = catalogue.resolve("german_low_vertical", &BTreeMap::new())?;
    let band = WavelengthBand::new(1.0, 150.0)?;
    // 20 km at Δx = λ_min/8: N is rounded up to the next 5-smooth size.
    let grid = ProfileGrid::new(20_000.0, 0.125, 0.0)?;
    let mut synth = ProfileSynthesizer::new(&spectrum, &band, grid, Amplitudes::Random, false)?;
    let (seed, realization) = (1, 0);
    let profile = synth.generate(&mut realization_rng(seed, realization)?);
    let r = profile.values();

    let n = r.len() as f64;
    let mean = r.iter().sum::<f64>() / n;
    let sample_var = r.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
    let target_var = spectrum.band_variance(&band); // ∫ S(Ω) dΩ over the band

    // Welch per cycle/m: fs = 1/Δx samples per metre, 1024 m segments (Δn ≈ 0.001 cycle/m).
    let fs = 1.0 / grid.dx_m;
    let (hann, detrend, mean_avg) = (Window::HannPeriodic, Detrend::Constant, Average::Mean);
    let cfg = WelchConfig::new(r.len(), 8192, 0.5, None, hann, detrend, mean_avg)?;
    let est = WelchPlan::new(cfg).estimate(r, fs)?;
    let welch_power = |lo: f64, hi: f64| -> f64 {
        (est.frequency.iter().zip(&est.psd))
            .filter(|(n, _)| (lo..hi).contains(*n))
            .map(|(_, p)| p * est.bin_spacing())
            .sum()
    };
    let (lo, hi) = (band.n_lo_cyc_m(), band.n_hi_cyc_m());
    let welch_var = welch_power(lo, hi);

    println!(
        "{}: N = {}, Δx = {} m, period {} m, band {}–{} m; Welch K = {} segments",
        spectrum.id(),
        grid.n,
        grid.dx_m,
        grid.length_m(),
        band.lambda_min_m,
        band.lambda_max_m,
        est.n_segments
    );
    // Band by band: Welch power Σ Ŝ(n_k)Δn against ∫ S(Ω) dΩ of the target, in mm².
    println!("\n band [cycle/m]       Welch [mm²]  target [mm²]  ratio");
    let edges = [lo, 0.02, 0.05, 0.1, 0.2, 0.5, hi];
    for e in edges.windows(2) {
        let (a, b) = (e[0], e[1]);
        let target = spectrum.integral_rad_m(2.0 * PI * a, 2.0 * PI * b) * 1e6;
        let welch = welch_power(a, b) * 1e6;
        let ratio = welch / target;
        println!("{a:>7.4} – {b:<7.4}  {welch:>12.5}  {target:>12.5}  {ratio:.3}");
    }
    println!("\nvariance over the band [mm²]");
    let row = |what: &str, v: f64| {
        let rel = 100.0 * (v / target_var - 1.0);
        println!("  {what:<26} {:>8.4}  ({rel:+.2} % of the target)", v * 1e6);
    };
    row("target ∫_band S(Ω) dΩ", target_var);
    row("synthesiser Σ σ_k²", synth.variance());
    row("sample variance", sample_var);
    row("Welch PSD summed", welch_var);
    Ok(())
}
