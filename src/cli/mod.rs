//! The `maglev` command line: clap definitions that parse flags into the library's task requests.
//! No capability lives here; every command calls one `tasks::…::run`.

pub mod cluster;
mod curved;
mod sweep;

use std::collections::BTreeMap;
use std::path::PathBuf;

use clap::{Parser, Subcommand, ValueEnum};

mod pem;

use crate::analysis::{Average, Detrend, Window};
use crate::error::{Error, Result};
use crate::excitation::Amplitudes;
use crate::spectra::{Catalogue, WavelengthBand};
use crate::tasks::{self, Progress};

pub mod frequency;
mod rare;

/// Stochastic dynamics of maglev vehicles on elevated guideways.
#[derive(Debug, Parser)]
#[command(name = "maglev", version, about, long_about = None)]
pub struct Cli {
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long, global = true)]
    pub threads: Option<usize>,
    /// Folder with extra or replacement spectrum files (default: $MAGLEV_SPECTRA_DIR, else ./spectra if present).
    #[arg(long, global = true)]
    pub spectra_dir: Option<PathBuf>,
    /// The command.
    #[command(subcommand)]
    pub command: Command,
}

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

/// Commands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// List the irregularity spectrum catalogue.
    Spectra,
    /// Generate irregularity profiles from a catalogue spectrum.
    #[command(allow_negative_numbers = true)]
    Irregularity {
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
    },
    /// The main job: Monte Carlo over random guideways for every speed of a scenario.
    #[command(allow_negative_numbers = true)]
    Run {
        /// Scenario file (default: the bundled scenarios/lowspeed-tongji-5span.toml).
        scenario: Option<PathBuf>,
        /// Passages per speed.
        #[arg(long, default_value_t = 8)]
        realizations: u64,
        /// First realisation index (the run covers [K, K + N)).
        #[arg(long, default_value_t = 0)]
        first_realization: u64,
        /// Seed of the realisation family.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Output folder.
        #[arg(long, default_value = "maglev-run")]
        out: PathBuf,
        /// Overwrite existing outputs.
        #[arg(long)]
        force: bool,
    },
    /// Merge runs of one scenario and seed over disjoint realisation ranges into the run over
    /// their union (bit-identical to running the union at once).
    Merge {
        /// Output folders of `maglev run` (two or more), or a folder of parts (e.g. DIR/parts).
        #[arg(required = true, num_args = 1..)]
        runs: Vec<PathBuf>,
        /// Realisations the parts must tile exactly, A..B (default: their own hull).
        #[arg(long, value_parser = parse_range)]
        realization_range: Option<std::ops::Range<u64>>,
        /// Output folder of the merged run.
        #[arg(long)]
        out: PathBuf,
        /// Overwrite existing outputs.
        #[arg(long)]
        force: bool,
    },
    /// Plot any output of the tool (PNG or SVG), by its kind.
    Plot(PlotArgs),
    /// Passages over a dense speed grid: peaks, dynamic amplification, resonance maps.
    Sweep(sweep::SweepArgs),
    /// Design-level exceedance probability of a passage extreme by subset simulation, with the
    /// most probable failing guideway.
    Rare(rare::RareArgs),
    /// σ(t) of a passage by the pseudo-excitation method, with no sampling error.
    Pem(pem::PemArgs),
    /// Run on a Slurm cluster: submit a job array over realisation ranges, status, resume.
    Cluster(cluster::ClusterArgs),
    /// Curved-track model (paper 003): eigenvalue scan and critical speeds of a scenario.
    #[command(allow_negative_numbers = true)]
    Stability(curved::StabilityArgs),
    /// Curved-track model: Lyapunov vs Monte Carlo covariance and response PSDs at one speed.
    #[command(allow_negative_numbers = true)]
    CurveResponse(curved::CurveResponseArgs),
    /// Natural frequencies of the bare spans and of the car–guideway system frozen at a position.
    #[command(allow_negative_numbers = true)]
    Modes {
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
    },
    /// One passage of the scenario's vehicle over the VFIFE guideway.
    #[command(allow_negative_numbers = true)]
    Simulate {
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
    },
    /// Welch PSD of a column of a record (Parquet or CSV).
    #[command(allow_negative_numbers = true)]
    Psd {
        /// Input record.
        file: PathBuf,
        /// Column to analyse.
        #[arg(long)]
        column: String,
        /// Sampling rate, Hz.
        #[arg(long, group = "sampling")]
        fs: Option<f64>,
        /// Uniform time column, s.
        #[arg(long, group = "sampling")]
        time_column: Option<String>,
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
    },
    /// First vertical mode frequency of a measured record, with its uncertainty.
    Frequency(Box<frequency::FrequencyArgs>),
}

fn parse_range(s: &str) -> std::result::Result<std::ops::Range<u64>, String> {
    match tasks::run::parts::parse_ranges(s).as_deref() {
        Some([r]) => Ok(r.clone()),
        _ => Err(format!(
            "'{s}' is not A..B with A < B (realisation indices)"
        )),
    }
}

/// Plot arguments.
#[derive(Debug, clap::Args)]
pub struct PlotArgs {
    /// A Parquet file written by this tool.
    pub file: PathBuf,
    /// Output image (.png or .svg; default: the input with .png).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Time series only: the channels to draw, comma-separated (default: all, one panel per unit).
    #[arg(long, value_delimiter = ',')]
    pub channels: Option<Vec<String>>,
    /// Overwrite an existing image.
    #[arg(long)]
    pub force: bool,
}

fn parse_param(s: &str) -> std::result::Result<(String, f64), String> {
    let (k, v) = s
        .split_once('=')
        .ok_or_else(|| format!("'{s}' is not NAME=VALUE"))?;
    let v: f64 = v.parse().map_err(|_| format!("'{v}' is not a number"))?;
    Ok((k.trim().to_string(), v))
}

/// A progress bar on stderr (hidden when stderr is not a terminal).
struct Bar(indicatif::ProgressBar);

impl Bar {
    fn new(what: &str) -> Self {
        let bar = indicatif::ProgressBar::new(0);
        bar.set_style(
            indicatif::ProgressStyle::with_template(&format!(
                "{what} [{{bar:40}}] {{pos}}/{{len}} ({{per_sec}}, ETA {{eta}})"
            ))
            .expect("valid template"),
        );
        Self(bar)
    }
}

impl Progress for Bar {
    fn start(&self, total: u64) {
        self.0.set_length(total);
    }
    fn advance(&self, n: u64) {
        self.0.inc(n);
    }
    fn finish(&self) {
        self.0.finish_and_clear();
    }
}

/// Runs the parsed command line; returns the text to print.
pub fn run(cli: Cli) -> Result<String> {
    if let Some(t) = cli.threads {
        crate::limits::check_threads(t)?;
        // A second call in the same process (tests) keeps the first pool; results do not depend on it.
        let _ = rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build_global();
    }
    let catalogue = || Catalogue::discover(cli.spectra_dir.as_deref());
    match cli.command {
        Command::Spectra => Ok(tasks::spectra_list::render(&tasks::spectra_list::rows(
            &catalogue()?,
        ))),
        Command::Irregularity {
            spectrum,
            params,
            length_m,
            dx_m,
            wavelength_min_m,
            wavelength_max_m,
            method,
            realizations,
            first_realization,
            seed,
            allow_extrapolation,
            out,
            force,
        } => {
            let band =
                WavelengthBand::new(wavelength_min_m, wavelength_max_m).map_err(|e| match e {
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
                })?;
            let request = tasks::irregularity::IrregularityRequest {
                spectrum,
                spectrum_params: params.into_iter().collect::<BTreeMap<_, _>>(),
                length_m,
                dx_m,
                band,
                amplitudes: match method {
                    MethodArg::RandomAmplitude => Amplitudes::Random,
                    MethodArg::RandomPhase => Amplitudes::Deterministic,
                },
                allow_extrapolation,
                seed,
                first_realization,
                realizations,
                out,
                force,
            };
            Ok(request
                .run(&catalogue()?, &Bar::new("realizations"))
                .map_err(|e| match e {
                    Error::Unknown {
                        kind,
                        name,
                        available,
                    } if kind == "spectrum" => Error::invalid(
                        "--spectrum",
                        &name,
                        format!("unknown spectrum '{name}'; available: {available}"),
                    ),
                    e => e.named_as(&[("length_m", "--length-m"), ("dx_m", "--dx-m")]),
                })?
                .render())
        }
        Command::Run {
            scenario,
            realizations,
            first_realization,
            seed,
            out,
            force,
        } => {
            let request = tasks::run::RunRequest {
                scenario,
                realizations,
                first_realization,
                seed,
                out_dir: out,
                force,
            };
            Ok(request.run(&catalogue()?, &Bar::new("passages"))?.render())
        }
        Command::Merge {
            runs,
            realization_range,
            out,
            force,
        } => {
            let request = tasks::run::MergeRequest {
                inputs: runs,
                realization_range,
                out_dir: out,
                force,
            };
            Ok(request.run()?.render())
        }
        Command::Cluster(args) => args.run(cli.spectra_dir.clone()),
        Command::Pem(args) => Ok(args
            .into_request()?
            .run(&catalogue()?, &Bar::new("lines"))?
            .render()),
        Command::Rare(args) => Ok(args
            .into_request()?
            .run(&catalogue()?, &Bar::new("passages"))?
            .render()),
        Command::Sweep(args) => Ok(args
            .into_request()?
            .run(&catalogue()?, &Bar::new("passages"))?
            .render()),
        Command::Plot(PlotArgs {
            file,
            out,
            channels,
            force,
        }) => {
            let out = out.unwrap_or_else(|| crate::plot::default_output(&file));
            crate::plot::check_output(&out, force)?;
            crate::plot::plot_file_with(&file, &out, &crate::plot::PlotOptions { channels })?;
            Ok(format!("wrote {}\n", out.display()))
        }
        Command::Stability(args) => Ok(args.into_request().run()?.render()),
        Command::CurveResponse(args) => Ok(args.into_request().run()?.render()),
        Command::Modes {
            scenario,
            car_position_m,
            out,
            force,
        } => Ok(tasks::modes::ModesRequest {
            scenario,
            car_position_m,
            out,
            force,
        }
        .run()?
        .render()),
        Command::Simulate {
            scenario,
            speed_km_h,
            irregularity_seed,
            realization,
            smooth: _,
            out,
            force,
        } => Ok(tasks::simulate::SimulateRequest {
            scenario,
            speed_m_s: crate::units::km_h_to_m_s(speed_km_h),
            irregularity_seed,
            realization,
            out_dir: out,
            force,
        }
        .run(&catalogue()?)?
        .render()),
        Command::Psd {
            file,
            column,
            fs,
            time_column,
            x_column,
            nperseg,
            overlap,
            nfft,
            window,
            detrend,
            average,
            confidence,
            unit,
            out,
            force,
        } => {
            use tasks::psd::Sampling;
            let sampling = match (fs, time_column, x_column) {
                (Some(f), None, None) => Sampling::RateHz(f),
                (None, Some(t), None) => Sampling::TimeColumn(t),
                (None, None, Some(x)) => Sampling::StationColumn(x),
                _ => {
                    return Err(Error::invalid(
                        "sampling",
                        "none given",
                        "give one of --fs, --time-column, --x-column",
                    ));
                }
            };
            let request = tasks::psd::PsdRequest {
                input: file,
                column,
                sampling,
                nperseg,
                overlap,
                nfft,
                window: match window {
                    WindowArg::Hann => Window::HannPeriodic,
                    WindowArg::Hamming => Window::HammingPeriodic,
                    WindowArg::Boxcar => Window::Boxcar,
                },
                detrend: match detrend {
                    DetrendArg::Constant => Detrend::Constant,
                    DetrendArg::Linear => Detrend::Linear,
                    DetrendArg::None => Detrend::None,
                },
                average: match average {
                    AverageArg::Mean => Average::Mean,
                    AverageArg::Median => Average::Median,
                },
                confidence_level: confidence,
                quantity_unit: unit,
                out,
                force,
            };
            Ok(request.run()?.render())
        }
        Command::Frequency(args) => Ok(args.into_request()?.run()?.render()),
    }
}
