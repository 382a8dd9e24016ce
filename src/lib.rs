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
#![deny(clippy::float_cmp)]
#![warn(missing_docs)]

// foundations
pub mod error;
pub mod limits;
pub mod numerics;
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
