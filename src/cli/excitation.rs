//! `maglev irregularity` and `maglev psd`: flags of the excitation and record commands, and the
//! sampling of a record (`--fs`, `--time-column`, `--x-column`) parsed once for every command
//! that reads one.

use std::collections::BTreeMap;
use std::path::PathBuf;

use clap::ValueEnum;

use crate::analysis::{Average, Detrend, Window};
use crate::error::{Error, Result};
use crate::excitation::Amplitudes;
use crate::spectra::WavelengthBand;
use crate::tasks::irregularity::IrregularityRequest;
use crate::tasks::psd::{PsdRequest, Sampling};

/// Amplitude method of the synthesis.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum MethodArg {
    /// Complex Gaussian coefficients (exact Gaussian; default).
    RandomAmplitude,
    /// Deterministic amplitudes, random phases (exact variance per period).
    RandomPhase,
}

/// Welch window.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum WindowArg {
    /// Periodic Hann.
    Hann,
    /// Periodic Hamming.
    Hamming,
    /// Rectangular.
    Boxcar,
}

/// Per-segment detrending.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum DetrendArg {
    /// Subtract the mean.
    Constant,
    /// Subtract the least-squares line.
    Linear,
    /// Nothing.
    None,
}

/// Segment averaging.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum AverageArg {
    /// Mean (with confidence intervals).
    Mean,
    /// Bias-corrected median (no intervals).
    Median,
}

/// How a record's samples are spaced in time: a rate or a uniform time column (one of the two).
#[derive(Debug, clap::Args)]
pub struct TimeSampling {
    /// Sampling rate, Hz.
    #[arg(long, group = "sampling")]
    fs: Option<f64>,
    /// Uniform time column, s.
    #[arg(long, group = "sampling")]
    time_column: Option<String>,
}

impl TimeSampling {
    /// The sampling given, if any (clap's group admits at most one).
    pub fn given(self) -> Option<Sampling> {
        match (self.fs, self.time_column) {
            (Some(f), _) => Some(Sampling::RateHz(f)),
            (None, Some(t)) => Some(Sampling::TimeColumn(t)),
            (None, None) => None,
        }
    }
}

/// Generate irregularity profiles from a catalogue spectrum.
#[derive(Debug, clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct IrregularityArgs {
    /// Catalogue id, or a spectrum file (FILE.toml or FILE.toml#ID).
    #[arg(long)]
    spectrum: String,
    /// Scenario parameter of the spectrum, NAME=VALUE (e.g. a=1e-6 for snyder_wormley).
    #[arg(long = "param", value_parser = parse_param)]
    params: Vec<(String, f64)>,
    /// Requested profile length, m (the file holds one period N·dx ≥ this, N 5-smooth).
    #[arg(long)]
    length_m: f64,
    /// Sample spacing, m.
    #[arg(long)]
    dx_m: f64,
    /// Shortest wavelength of the band, m.
    #[arg(long)]
    wavelength_min_m: f64,
    /// Longest wavelength of the band, m.
    #[arg(long)]
    wavelength_max_m: f64,
    /// Amplitude method.
    #[arg(long, value_enum, default_value = "random-amplitude")]
    method: MethodArg,
    /// Number of realisations.
    #[arg(long, default_value_t = 1)]
    realizations: u64,
    /// First realisation index.
    #[arg(long, default_value_t = 0)]
    first_realization: u64,
    /// Seed of the realisation family.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Allow a band outside the entry's valid band.
    #[arg(long)]
    allow_extrapolation: bool,
    /// Output Parquet file.
    #[arg(long)]
    out: PathBuf,
    /// Overwrite an existing output.
    #[arg(long)]
    force: bool,
}

impl IrregularityArgs {
    /// The request these flags describe (the band named by its flags).
    pub fn into_request(self) -> Result<IrregularityRequest> {
        let band = WavelengthBand::new(self.wavelength_min_m, self.wavelength_max_m).map_err(
            |e| match e {
                Error::InvalidInput {
                    what,
                    value,
                    allowed,
                } => Error::InvalidInput {
                    what: format!(
                        "--{}",
                        what.replace("lambda", "wavelength").replace('_', "-")
                    ),
                    value,
                    allowed,
                },
                other => other,
            },
        )?;
        Ok(IrregularityRequest {
            spectrum: self.spectrum,
            spectrum_params: self.params.into_iter().collect::<BTreeMap<_, _>>(),
            length_m: self.length_m,
            dx_m: self.dx_m,
            band,
            amplitudes: match self.method {
                MethodArg::RandomAmplitude => Amplitudes::Random,
                MethodArg::RandomPhase => Amplitudes::Deterministic,
            },
            allow_extrapolation: self.allow_extrapolation,
            seed: self.seed,
            first_realization: self.first_realization,
            realizations: self.realizations,
            out: self.out,
            force: self.force,
        })
    }
}

fn parse_param(s: &str) -> std::result::Result<(String, f64), String> {
    let (k, v) = s
        .split_once('=')
        .ok_or_else(|| format!("'{s}' is not NAME=VALUE"))?;
    let v: f64 = v.parse().map_err(|_| format!("'{v}' is not a number"))?;
    Ok((k.trim().to_string(), v))
}

/// Welch PSD of a column of a record (Parquet or CSV).
#[derive(Debug, clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct PsdArgs {
    /// Input record.
    file: PathBuf,
    /// Column to analyse.
    #[arg(long)]
    column: String,
    #[command(flatten)]
    time: TimeSampling,
    /// Uniform station column, m (spatial PSD per cycle/m).
    #[arg(long, group = "sampling")]
    x_column: Option<String>,
    /// Segment length (default: largest power of 2 ≤ 2N/9).
    #[arg(long)]
    nperseg: Option<usize>,
    /// Overlap fraction 0 ≤ F < 1.
    #[arg(long, default_value_t = 0.5)]
    overlap: f64,
    /// FFT length ≥ nperseg (zero padding).
    #[arg(long)]
    nfft: Option<usize>,
    /// Window.
    #[arg(long, value_enum, default_value = "hann")]
    window: WindowArg,
    /// Detrending.
    #[arg(long, value_enum, default_value = "constant")]
    detrend: DetrendArg,
    /// Averaging.
    #[arg(long, value_enum, default_value = "mean")]
    average: AverageArg,
    /// Confidence level of the interval columns.
    #[arg(long, default_value_t = 0.95)]
    confidence: f64,
    /// Unit of the column, when the file does not record it.
    #[arg(long)]
    unit: Option<String>,
    /// Output Parquet file.
    #[arg(long)]
    out: PathBuf,
    /// Overwrite an existing output.
    #[arg(long)]
    force: bool,
}

impl PsdArgs {
    /// The request these flags describe.
    pub fn into_request(self) -> Result<PsdRequest> {
        let sampling = match (self.time.given(), self.x_column) {
            (Some(s), None) => s,
            (None, Some(x)) => Sampling::StationColumn(x),
            _ => {
                return Err(Error::invalid(
                    "sampling",
                    "none given",
                    "give one of --fs, --time-column, --x-column",
                ));
            }
        };
        Ok(PsdRequest {
            input: self.file,
            column: self.column,
            sampling,
            nperseg: self.nperseg,
            overlap: self.overlap,
            nfft: self.nfft,
            window: match self.window {
                WindowArg::Hann => Window::HannPeriodic,
                WindowArg::Hamming => Window::HammingPeriodic,
                WindowArg::Boxcar => Window::Boxcar,
            },
            detrend: match self.detrend {
                DetrendArg::Constant => Detrend::Constant,
                DetrendArg::Linear => Detrend::Linear,
                DetrendArg::None => Detrend::None,
            },
            average: match self.average {
                AverageArg::Mean => Average::Mean,
                AverageArg::Median => Average::Median,
            },
            confidence_level: self.confidence,
            quantity_unit: self.unit,
            out: self.out,
            force: self.force,
        })
    }
}
