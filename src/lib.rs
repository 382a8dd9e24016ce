//! # maglev-stochastic
//!
//! Stochastic dynamics of maglev vehicles on elevated guideways.
//!
//! The modules follow the data flow:
//!
//! `spectra` (catalogue of irregularity PSDs) → `excitation` (profile synthesis, white noise,
//! moving-point sampling) → models → `analysis` (Welch PSD, statistics) → `output` (Parquet with
//! metadata). `cli` is the thin command-line layer used by the `maglev` binary.
//!
//! Conventions (SI inside, z up, gap = rail − magnet, PSD conventions) are those of the
//! specification `conventions.md`; every function documents the equation it implements.
//!
//! # Example
//!
//! Realisation 0 of seed 1 of a catalogue spectrum, synthesised with random phases (whose
//! variance over one period is exact), against the variance the spectrum integrates to over the
//! band:
//!
//! ```rust
//! use std::collections::BTreeMap;
//!
//! use maglev_stochastic::excitation::{Amplitudes, ProfileGrid, ProfileSynthesizer};
//! use maglev_stochastic::rng::realization_rng;
//! use maglev_stochastic::spectra::{Catalogue, WavelengthBand};
//!
//! # fn main() -> maglev_stochastic::Result<()> {
//! let spectrum = Catalogue::bundled()?.resolve("german_low_vertical", &BTreeMap::new())?;
//! let band = WavelengthBand::new(2.0, 100.0)?; // wavelengths, m
//! let grid = ProfileGrid::new(1000.0, 0.25, 0.0)?; // ≥ 1 km at Δx = 0.25 m (N 5-smooth)
//! let mut synth =
//!     ProfileSynthesizer::new(&spectrum, &band, grid, Amplitudes::Deterministic, false)?;
//! let profile = synth.generate(&mut realization_rng(1, 0)?);
//!
//! let r = profile.values();
//! let variance = r.iter().map(|x| x * x).sum::<f64>() / r.len() as f64; // m²
//! let target = spectrum.band_variance(&band); // ∫_band S(Ω) dΩ, m²
//! assert!((variance / target - 1.0).abs() < 1e-6);
//! println!("RMS {:.3} mm (target {:.3} mm)", variance.sqrt() * 1e3, target.sqrt() * 1e3);
//! # Ok(())
//! # }
//! ```
//!
//! More in `examples/`: `profile_psd` (synthesis checked by Welch), `passage_statistics` (one
//! random passage of the bundled maglev scenario) and `first_frequency` (first mode of a measured
//! record); run them with `cargo run --release --example NAME`.
#![deny(clippy::float_cmp)]
#![warn(missing_docs)]

// foundations
pub mod error;
pub mod limits;
pub mod numerics;
pub mod ordered;
pub mod rng;
pub mod units;

// data flow: spectra → excitation → models → analysis → output
pub mod spectra;

pub mod excitation;

pub mod coupled;
pub mod curved;
pub mod guideway;
pub mod scenario;
pub mod vehicle;

// response statistics of the linear(ised) models
pub mod pem;

pub mod analysis;
pub mod reliability;

pub mod output;
pub mod plot;

// commands
pub mod cli;
pub mod tasks;

pub use error::{Error, Result};
