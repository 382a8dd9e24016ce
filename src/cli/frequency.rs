//! Arguments of `maglev frequency` (analysis.md §13, methods.md §1).

use std::path::PathBuf;

use clap::ValueEnum;

use crate::analysis::modal::estimate::MIN_PEAK_SHARE;
use crate::analysis::modal::ssi::StabilityCriteria;
use crate::error::{Error, Result};
use crate::tasks::frequency::{
    DEFAULT_BOOTSTRAP, DEFAULT_CONFIDENCE, DEFAULT_HARMONIC_DAMPING, DEFAULT_PROMINENCE_DB,
    FrequencyMethod, FrequencyRequest, SsiOptions,
};

/// `--method` of `maglev frequency`.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum FrequencyMethodArg {
    /// SSI-cov with automated stabilisation, cross-checked against FDD (default).
    Auto,
    /// SSI-cov with automated stabilisation alone.
    Ssi,
    /// Lowest prominent peak of the averaged normalised PSD.
    Peak,
    /// Frequency domain decomposition across channels.
    Fdd,
    /// Free-decay fit of one channel.
    Decay,
}

/// First vertical mode frequency of a measured record (Parquet, CSV or .npy), with its
/// resolution and confidence interval (analysis.md §13, methods.md §1).
#[derive(Debug, clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct FrequencyArgs {
    /// Input record.
    file: PathBuf,
    /// Channels, comma-separated (for .npy: col0, col1, … or 0, 1, …).
    #[arg(long, value_delimiter = ',', required = true)]
    columns: Vec<String>,
    #[command(flatten)]
    time: super::excitation::TimeSampling,
    /// Search band LO,HI in Hz (default: peak/fdd max(5·fs/nperseg, 0.05 Hz) to 0.8·fs/2;
    /// ssi/auto the union of [f/4, 8f] over the FDD's credible peaks f, within
    /// max(0.05 Hz, 20/T) to 0.8·fs/(2Q); the whole of that without credible peaks).
    #[arg(long, value_parser = parse_band)]
    band: Option<(f64, f64)>,
    /// Method: SSI-cov cross-checked with FDD, SSI-cov, lowest prominent ANPSD peak, frequency
    /// domain decomposition, free-decay fit.
    #[arg(long, value_enum, default_value = "auto")]
    method: FrequencyMethodArg,
    /// Channels whose shape dominance makes a mode vertical (ssi/auto): the first vertical mode
    /// is the lowest mode with ≥ 50 % of its shape's energy on them.
    #[arg(long, value_delimiter = ',')]
    vertical_columns: Vec<String>,
    /// SSI: decimation factor Q (zero-phase anti-alias FIR), default so that the band's upper
    /// edge lies at 0.8 of the new Nyquist frequency.
    #[arg(long)]
    decimate: Option<usize>,
    /// SSI: block rows I of the Toeplitz matrix (default: the largest lag covers one period of
    /// the band's lower edge, and l(I − 1) ≥ the largest order).
    #[arg(long)]
    block_rows: Option<usize>,
    /// SSI: largest model order (even orders 2 … N; default min(80, l(I − 1))).
    #[arg(long)]
    max_order: Option<usize>,
    /// SSI stability: largest relative frequency change to the previous order.
    #[arg(long, default_value_t = 0.01)]
    stab_df: f64,
    /// SSI stability: largest relative damping change to the previous order.
    #[arg(long, default_value_t = 0.05)]
    stab_dzeta: f64,
    /// SSI stability: smallest MAC to the previous order's pole.
    #[arg(long, default_value_t = 0.98)]
    stab_mac: f64,
    /// SSI: largest damping ratio of a physical pole.
    #[arg(long, default_value_t = 0.2)]
    max_damping: f64,
    /// SSI: average-linkage cut-off of d = |Δf|/f + (1 − MAC).
    #[arg(long, default_value_t = 0.02)]
    cluster_distance: f64,
    /// SSI: smallest fraction of the orders a mode's cluster must hold poles of.
    #[arg(long, default_value_t = 0.3)]
    min_cluster_fraction: f64,
    /// SSI: damping ratio below which a mode is a harmonic.
    #[arg(long, default_value_t = DEFAULT_HARMONIC_DAMPING)]
    harmonic_damping: f64,
    /// Stabilisation diagram (ssi/auto), PNG or SVG.
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Start of the analysed window, s of record time (decay: t_exit + t_settle).
    #[arg(long)]
    t_start: Option<f64>,
    /// End of the analysed window, s of record time.
    #[arg(long)]
    t_end: Option<f64>,
    /// Modes fitted together by --method decay (1–3).
    #[arg(long, default_value_t = 2)]
    modes: usize,
    /// Welch segment length (default: largest power of 2 ≤ min(2N/9, 256 s · fs), K ≥ 8).
    #[arg(long)]
    nperseg: Option<usize>,
    /// Prominence floor, dB (the χ² band width is used when larger).
    #[arg(long, default_value_t = DEFAULT_PROMINENCE_DB)]
    prominence_db: f64,
    /// Smallest peak height, as a fraction of the band's largest value, of a peak/fdd candidate.
    #[arg(long, default_value_t = MIN_PEAK_SHARE)]
    min_peak_share: f64,
    /// Confidence level of the interval.
    #[arg(long, default_value_t = DEFAULT_CONFIDENCE)]
    confidence: f64,
    /// Bootstrap resamples (ssi/auto: 0 leaves the record bootstrap out).
    #[arg(long, default_value_t = DEFAULT_BOOTSTRAP)]
    bootstrap: usize,
    /// Seed of the bootstrap stream.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Reference value stored with the result (published or FE eigenvalue), Hz.
    #[arg(long)]
    reference_hz: Option<f64>,
    /// VFIFE scenario to compare with, side by side with relative differences: bare-span
    /// eigenvalue, frozen-car loaded first frequency, and a free-decay fit of the middle
    /// span after a smooth passage at the scenario's lowest speed.
    #[arg(long, value_name = "SCENARIO")]
    compare: Option<PathBuf>,
    /// Output Parquet file (modal table).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Overwrite an existing output.
    #[arg(long)]
    force: bool,
}

fn parse_band(s: &str) -> std::result::Result<(f64, f64), String> {
    let (lo, hi) = s
        .split_once(',')
        .ok_or_else(|| format!("'{s}' is not LO,HI (two frequencies in Hz)"))?;
    let num = |v: &str| {
        v.trim()
            .parse::<f64>()
            .map_err(|_| format!("'{v}' is not a number"))
    };
    Ok((num(lo)?, num(hi)?))
}

impl FrequencyArgs {
    /// The library request.
    pub fn into_request(self) -> Result<FrequencyRequest> {
        let sampling = self.time.given().ok_or_else(|| {
            Error::invalid(
                "sampling",
                "none given",
                "give --fs HZ or --time-column NAME",
            )
        })?;
        Ok(FrequencyRequest {
            input: self.file,
            columns: self.columns,
            sampling,
            band_hz: self.band,
            method: match self.method {
                FrequencyMethodArg::Auto => FrequencyMethod::Auto,
                FrequencyMethodArg::Ssi => FrequencyMethod::Ssi,
                FrequencyMethodArg::Peak => FrequencyMethod::Peak,
                FrequencyMethodArg::Fdd => FrequencyMethod::Fdd,
                FrequencyMethodArg::Decay => FrequencyMethod::Decay,
            },
            t_start_s: self.t_start,
            t_end_s: self.t_end,
            decay_modes: self.modes,
            nperseg: self.nperseg,
            prominence_db: self.prominence_db,
            min_peak_share: self.min_peak_share,
            confidence_level: self.confidence,
            n_bootstrap: self.bootstrap,
            seed: self.seed,
            reference_hz: self.reference_hz,
            ssi: SsiOptions {
                decimate: self.decimate,
                block_rows: self.block_rows,
                max_order: self.max_order,
                criteria: StabilityCriteria {
                    df: self.stab_df,
                    dzeta: self.stab_dzeta,
                    mac: self.stab_mac,
                    max_damping: self.max_damping,
                    cluster_distance: self.cluster_distance,
                    min_fraction: self.min_cluster_fraction,
                },
                harmonic_damping: self.harmonic_damping,
                vertical_columns: self.vertical_columns,
            },
            plot: self.plot,
            compare: self.compare,
            out: self.out,
            force: self.force,
        })
    }
}
