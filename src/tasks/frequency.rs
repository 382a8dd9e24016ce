//! `maglev frequency`: first vertical mode frequency of a measured record (analysis.md §13,
//! methods.md §1), with its resolution and confidence interval and the channels used, written as
//! `modal.parquet`; with `--compare SCENARIO`, side by side with the model's (see
//! [`crate::tasks::compare`]). The SSI methods live in [`crate::tasks::frequency_ssi`].

use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::analysis::modal::ssi::StabilityCriteria;
use crate::analysis::modal::table::{self, ModalRow, compare_to_measured};
use crate::analysis::modal::{
    Band, DecaySettings, ModalMethod, PeakSettings, fit_free_decay, identify_anpsd, identify_fdd,
};
use crate::analysis::record::uniform_rate;
use crate::analysis::{Average, Detrend, WelchConfig, Window};
use crate::error::{Error, Result};
use crate::output::parquet::check_output_path;
use crate::output::{Metadata, RowTable, RunInfo, read_record};
use crate::scenario::Scenario;
use crate::tasks::compare::model_rows;
use crate::tasks::psd::Sampling;
use crate::units::unit;

/// Identification method (`--method`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FrequencyMethod {
    /// SSI-cov with automated stabilisation, cross-checked against FDD (methods.md §1).
    Auto,
    /// SSI-cov alone.
    Ssi,
    /// Lowest prominent peak of the averaged normalised PSD (§13.2).
    Peak,
    /// Frequency domain decomposition (§13.3).
    Fdd,
    /// Free-decay fit (§13.5) of one channel from `t_start_s`.
    Decay,
}

/// A resolved `maglev frequency` request.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FrequencyRequest {
    /// Input record (.parquet, .csv or .npy).
    pub input: PathBuf,
    /// Channels to use.
    pub columns: Vec<String>,
    /// Sampling (rate or uniform time column; a station column is refused).
    pub sampling: Sampling,
    /// Search band [LO, HI], Hz (default 5 fs/nperseg … 0.8 fs/2).
    pub band_hz: Option<(f64, f64)>,
    /// Method.
    pub method: FrequencyMethod,
    /// Start of the analysed window, s (record time; default the first sample). For `decay`,
    /// t_exit + t_settle.
    pub t_start_s: Option<f64>,
    /// End of the analysed window, s (default the last sample).
    pub t_end_s: Option<f64>,
    /// Modes fitted together by `decay` (1–3).
    pub decay_modes: usize,
    /// Welch segment length (default: largest power of 2 ≤ min(2N/9, 256 s·fs), so K ≥ 8).
    pub nperseg: Option<usize>,
    /// Prominence floor p_user, dB.
    pub prominence_db: f64,
    /// Smallest peak height relative to the band's largest value (peak, fdd).
    pub min_peak_share: f64,
    /// Confidence level of the interval.
    pub confidence_level: f64,
    /// Bootstrap resamples.
    pub n_bootstrap: usize,
    /// Seed of the bootstrap stream.
    pub seed: u64,
    /// Published or FE reference value stored in `reference_f_hz`, Hz.
    pub reference_hz: Option<f64>,
    /// SSI settings (methods `auto`, `ssi`).
    pub ssi: SsiOptions,
    /// Stabilisation diagram image (methods `auto`, `ssi`).
    #[serde(skip)]
    pub plot: Option<PathBuf>,
    /// VFIFE scenario for the model comparison (bare, frozen loaded, free vibration).
    pub compare: Option<PathBuf>,
    /// Output file (not hashed).
    #[serde(skip)]
    pub out: Option<PathBuf>,
    /// Overwrite an existing output.
    #[serde(skip)]
    pub force: bool,
}

/// What the user fixed of SSI (None: the defaults of
/// [`crate::analysis::modal::ssi::defaults`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SsiOptions {
    /// Decimation factor Q.
    pub decimate: Option<usize>,
    /// Block rows I.
    pub block_rows: Option<usize>,
    /// Largest order.
    pub max_order: Option<usize>,
    /// Stability and clustering thresholds.
    pub criteria: StabilityCriteria,
    /// Damping ratio below which a mode is a harmonic.
    pub harmonic_damping: f64,
    /// Channels of the vertical direction.
    pub vertical_columns: Vec<String>,
}

/// The result: the rows written and the warnings (also in the rows' notes).
#[derive(Debug, Clone, PartialEq)]
pub struct FrequencyReport {
    /// Rows of `modal.parquet`.
    pub rows: Vec<ModalRow>,
    /// Warnings.
    pub warnings: Vec<String>,
}

impl FrequencyReport {
    /// The table as text, then the warnings.
    pub fn render(&self) -> String {
        let mut out = table::render(&self.rows);
        for w in &self.warnings {
            out.push_str(&format!("warning: {w}\n"));
        }
        out
    }
}

/// A record read for identification: the channels, the sampling rate and the time window.
pub(crate) struct Channels {
    pub(crate) data: Vec<Vec<f64>>,
    pub(crate) fs: f64,
    pub(crate) t_start_s: f64,
    pub(crate) t_end_s: f64,
}

fn read_channels(input: &Path, columns: &[String], sampling: &Sampling) -> Result<Channels> {
    if columns.is_empty() {
        return Err(Error::invalid(
            "--columns",
            "''",
            "give at least one column, e.g. --columns vib_l,vib_r",
        ));
    }
    let mut names: Vec<&str> = columns.iter().map(String::as_str).collect();
    let time = match sampling {
        Sampling::TimeColumn(c) => Some(c.as_str()),
        Sampling::RateHz(_) => None,
        Sampling::StationColumn(c) => {
            return Err(Error::invalid(
                "--x-column",
                c,
                "a modal identification needs a time record: give --fs or --time-column",
            ));
        }
    };
    names.extend(time);
    let mut record = read_record(input, &names)?;
    for (c, x) in columns.iter().zip(&record.columns) {
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            return Err(Error::bad_file(
                input,
                format!("column '{c}'"),
                format!(
                    "value {} at row {i} is not finite; every sample must be a number",
                    x[i]
                ),
            ));
        }
    }
    let (fs, t_start_s) = match (sampling, time) {
        (Sampling::RateHz(fs), _) => {
            if !(fs.is_finite() && *fs > 0.0) {
                return Err(Error::invalid(
                    "--fs",
                    fs,
                    "the sampling rate must be positive (Hz)",
                ));
            }
            (*fs, 0.0)
        }
        (_, Some(t)) => {
            let tc = record.columns.pop().expect("time column read last");
            let fs = uniform_rate(&tc, t).map_err(|e| match e {
                Error::InvalidInput {
                    what,
                    value,
                    allowed,
                } => Error::bad_file(input, what, format!("{value}: {allowed}")),
                other => other,
            })?;
            (fs, tc[0])
        }
        _ => unreachable!("station columns refused above"),
    };
    let n = record.columns[0].len();
    Ok(Channels {
        data: record.columns,
        fs,
        t_start_s,
        t_end_s: t_start_s + (n.max(1) - 1) as f64 / fs,
    })
}

/// Fewest Welch segments of the default segment length (K = 8, ν ≈ 15 for Hann at 50 %
/// overlap): the peak test's margin grows as ν falls, so fine resolution costs sensitivity, not
/// false modes. The benchmark suite (`benches/frequency_suite.rs`) scored K = 8, 16, 32 at
/// 80, 85, 80 % of its records within 1 % for FDD, but K = 16 blurs the steel frame's first two
/// modes (1.229 and 1.436 Hz, 3.3 bins apart at Δf = 0.0625 Hz) into one interval.
pub const DEFAULT_MIN_SEGMENTS: usize = 8;

/// Smallest accepted `--nperseg`.
const MIN_NPERSEG: usize = 16;

/// Largest accepted `--bootstrap`.
const MAX_BOOTSTRAP: usize = 1_000_000;

/// Default prominence floor p_user, dB (analysis.md §13.2 step 3).
pub const DEFAULT_PROMINENCE_DB: f64 = 3.0;

/// Default confidence level of the intervals.
pub const DEFAULT_CONFIDENCE: f64 = 0.95;

/// Default bootstrap resamples.
pub const DEFAULT_BOOTSTRAP: usize = 999;

/// Default damping ratio below which an SSI mode is a harmonic.
pub const DEFAULT_HARMONIC_DAMPING: f64 = 0.001;

impl FrequencyRequest {
    /// The request `maglev frequency FILE --columns … --method …` makes with every other flag at
    /// its default.
    pub fn new(
        input: PathBuf,
        columns: Vec<String>,
        sampling: Sampling,
        method: FrequencyMethod,
    ) -> Self {
        Self {
            input,
            columns,
            sampling,
            band_hz: None,
            method,
            t_start_s: None,
            t_end_s: None,
            decay_modes: 2,
            nperseg: None,
            prominence_db: DEFAULT_PROMINENCE_DB,
            min_peak_share: crate::analysis::modal::estimate::MIN_PEAK_SHARE,
            confidence_level: DEFAULT_CONFIDENCE,
            n_bootstrap: DEFAULT_BOOTSTRAP,
            seed: 0,
            reference_hz: None,
            ssi: SsiOptions {
                decimate: None,
                block_rows: None,
                max_order: None,
                criteria: StabilityCriteria::default(),
                harmonic_damping: DEFAULT_HARMONIC_DAMPING,
                vertical_columns: Vec::new(),
            },
            plot: None,
            compare: None,
            out: None,
            force: false,
        }
    }

    /// Reads the record, identifies the first mode and writes `modal.parquet` if `out` is given.
    /// With `compare`, appends the scenario's model rows (bare, loaded, free vibration) and
    /// their relative differences (f − f_measured)/f_measured.
    pub fn run(&self) -> Result<FrequencyReport> {
        self.identify_record().map_err(|e| match e {
            // a method that finds nothing says on which record
            Error::InvalidInput {
                what,
                value,
                allowed,
            } if what == "--method" => Error::InvalidInput {
                what,
                value,
                allowed: format!("{allowed} (record {})", self.input.display()),
            },
            e => e,
        })
    }

    fn identify_record(&self) -> Result<FrequencyReport> {
        let scenario = self.compare.as_deref().map(Scenario::load).transpose()?;
        if let Some(out) = &self.out {
            check_output_path(out, self.force)?;
        }
        // what is wrong inside the record names the record (the scenario's errors name it)
        let in_record = |e: Error| e.about_record(&self.input);
        let rec = self
            .window(read_channels(&self.input, &self.columns, &self.sampling).map_err(in_record)?)
            .map_err(in_record)?;
        let (mut rows, mut md, warnings) = self.analyse(rec).map_err(in_record)?;
        if let Some(scenario) = &scenario {
            let model = model_rows(scenario, &self.decay_settings())?;
            rows.extend(model.rows);
            compare_to_measured(&mut rows)?;
            for (k, v) in model.metadata {
                md.set(k, v);
            }
        }
        if let Some(out) = &self.out {
            modal_table().write(out, &rows, &md, self.force)?;
        }
        Ok(FrequencyReport { rows, warnings })
    }

    /// The identification on channels already in memory (equally long, sampled at `fs_hz`, time
    /// starting at 0; `input`, `columns` and `sampling` only label the result): the rows and
    /// warnings of [`FrequencyRequest::run`] without reading or writing files or comparing.
    pub fn identify(&self, data: Vec<Vec<f64>>, fs_hz: f64) -> Result<FrequencyReport> {
        let n = data.first().map_or(0, Vec::len);
        if data.len() != self.columns.len() || data.iter().any(|c| c.len() != n) || n < 2 {
            return Err(Error::invalid(
                "channels",
                data.len(),
                format!(
                    "give one equally long record (≥ 2 samples) per column of {}",
                    self.columns.join(",")
                ),
            ));
        }
        if let Some((c, _)) = data
            .iter()
            .enumerate()
            .find(|(_, x)| x.iter().any(|v| !v.is_finite()))
        {
            return Err(Error::invalid(
                format!("column '{}'", self.columns[c]),
                "a non-finite value",
                "every sample must be a number",
            ));
        }
        let rec = self.window(Channels {
            data,
            fs: fs_hz,
            t_start_s: 0.0,
            t_end_s: (n - 1) as f64 / fs_hz,
        })?;
        let (rows, _, warnings) = self.analyse(rec)?;
        Ok(FrequencyReport { rows, warnings })
    }

    /// Checks the settings, identifies and returns rows, metadata and warnings.
    fn analyse(&self, rec: Channels) -> Result<(Vec<ModalRow>, Metadata, Vec<String>)> {
        if !(self.confidence_level > 0.0 && self.confidence_level < 1.0) {
            return Err(Error::invalid(
                "--confidence",
                self.confidence_level,
                "must lie strictly between 0 and 1",
            ));
        }
        let ssi = matches!(self.method, FrequencyMethod::Auto | FrequencyMethod::Ssi);
        if self.n_bootstrap == 0 && !ssi {
            return Err(Error::invalid(
                "--bootstrap",
                0,
                "need at least 1 resample (999 recommended; 0 is allowed for --method ssi|auto)",
            ));
        }
        // checked for every method: auto/ssi use it for the FDD cross-check
        if let Some(m) = self.nperseg.filter(|&m| m < MIN_NPERSEG) {
            return Err(Error::invalid(
                "--nperseg",
                m,
                format!(
                    "at least {MIN_NPERSEG} samples per segment (the default band starts at \
                     5·fs/nperseg, which lies below 0.4·fs only from 13 on)"
                ),
            ));
        }
        if self.n_bootstrap > MAX_BOOTSTRAP {
            return Err(Error::invalid(
                "--bootstrap",
                self.n_bootstrap,
                format!(
                    "at most {MAX_BOOTSTRAP} resamples (999 recommended; beyond 1e6 the \
                     interval's Monte Carlo error is negligible)"
                ),
            ));
        }
        if !(self.prominence_db.is_finite() && self.prominence_db >= 0.0) {
            return Err(Error::invalid(
                "--prominence-db",
                self.prominence_db,
                "must be a finite level ≥ 0 dB (default 3)",
            ));
        }
        if let Some(r) = self.reference_hz.filter(|r| !(r.is_finite() && *r > 0.0)) {
            return Err(Error::invalid(
                "--reference-hz",
                r,
                "must be a positive frequency in Hz",
            ));
        }
        let mut warnings = Vec::new();
        let (rec, columns) = self.drop_constant(rec, &mut warnings)?;
        let (mut rows, md) = match self.method {
            FrequencyMethod::Decay => self.decay_rows(&rec, &mut warnings)?,
            FrequencyMethod::Peak | FrequencyMethod::Fdd => {
                self.peak_rows(&rec, &columns, &mut warnings)?
            }
            FrequencyMethod::Auto | FrequencyMethod::Ssi => {
                self.ssi_rows(&rec, &columns, &mut warnings)?
            }
        };
        if let Some(first) = rows
            .iter_mut()
            .find(|r| r.is_first_mode == Some(true) || !r.identified)
        {
            for w in &warnings {
                if !first.notes.is_empty() {
                    first.notes.push_str("; ");
                }
                first.notes.push_str(&format!("warning: {w}"));
            }
        }
        Ok((rows, md, warnings))
    }

    /// Leaves constant channels out (with a warning); an error when none is left.
    fn drop_constant(
        &self,
        rec: Channels,
        warnings: &mut Vec<String>,
    ) -> Result<(Channels, Vec<String>)> {
        let constant: Vec<bool> = rec
            .data
            .iter()
            .map(|x| {
                let (lo, hi) = x
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                        (a.min(*v), b.max(*v))
                    });
                hi - lo <= 0.0
            })
            .collect();
        if constant.iter().all(|c| *c) {
            return Err(Error::invalid(
                "--columns",
                self.columns.join(","),
                "every channel is constant in the analysed window: nothing to identify",
            ));
        }
        let mut columns = Vec::new();
        let mut data = Vec::new();
        for ((name, x), c) in self.columns.iter().zip(rec.data).zip(&constant) {
            if *c {
                warnings.push(format!("channel '{name}' is constant and was left out"));
            } else {
                columns.push(name.clone());
                data.push(x);
            }
        }
        Ok((Channels { data, ..rec }, columns))
    }

    /// The Welch parameters of the peak methods: `--nperseg`, or the largest power of 2 ≤
    /// min(2N/9, 256 s·fs) (K ≥ [`DEFAULT_MIN_SEGMENTS`] segments; segments of at most 256 s,
    /// Δf ≥ 0.004 Hz, so that a long record averages many segments instead of resolving noise);
    /// a warning when the record holds fewer than 8 segments.
    pub(crate) fn welch_config(
        &self,
        rec: &Channels,
        warnings: &mut Vec<String>,
    ) -> Result<WelchConfig> {
        let n = rec.data[0].len();
        let cfg = match self.nperseg {
            None => {
                let cap = (256.0 * rec.fs) as usize;
                let target = (2 * n / (DEFAULT_MIN_SEGMENTS + 1)).min(cap.max(2));
                if target < 2 {
                    return Err(Error::invalid(
                        "record length",
                        n,
                        "need at least 9 samples for a Welch estimate",
                    ));
                }
                WelchConfig::new(
                    n,
                    1usize << target.ilog2(),
                    0.5,
                    None,
                    Window::HannPeriodic,
                    Detrend::Constant,
                    Average::Mean,
                )?
            }
            Some(m) => WelchConfig::new(
                n,
                m,
                0.5,
                None,
                Window::HannPeriodic,
                Detrend::Constant,
                Average::Mean,
            )
            .map_err(|e| match e {
                Error::InvalidInput { value, allowed, .. } => Error::invalid(
                    "--nperseg",
                    value,
                    format!("{allowed} (record {})", self.input.display()),
                ),
                other => other,
            })?,
        };
        let k = cfg.n_segments(n);
        if k < 8 {
            warnings.push(format!(
                "only {k} Welch segments of {} samples: the record is too short for this \
                 resolution (fs/nperseg = {:.4} Hz); intervals and prominence thresholds are wide",
                cfg.nperseg,
                rec.fs / cfg.nperseg as f64
            ));
        }
        Ok(cfg)
    }

    /// The peak-method settings for `cfg`.
    pub(crate) fn peak_settings(&self, fs: f64, cfg: &WelchConfig) -> Result<PeakSettings> {
        Ok(PeakSettings {
            band: self.band(fs, cfg.nperseg)?,
            prominence_user_db: self.prominence_db,
            min_peak_share: self.min_peak_share,
            confidence_level: self.confidence_level,
            n_bootstrap: if self.n_bootstrap > 0 {
                self.n_bootstrap
            } else {
                999
            },
            seed: self.seed,
        })
    }

    /// Method A or B: the measured row and the file metadata.
    fn peak_rows(
        &self,
        rec: &Channels,
        columns: &[String],
        warnings: &mut Vec<String>,
    ) -> Result<(Vec<ModalRow>, Metadata)> {
        let n = rec.data[0].len();
        let cfg = self.welch_config(rec, warnings)?;
        let settings = self.peak_settings(rec.fs, &cfg)?;
        let band = settings.band;
        let channels: Vec<&[f64]> = rec.data.iter().map(Vec::as_slice).collect();
        let (est, method) = match self.method {
            FrequencyMethod::Peak => (
                identify_anpsd(&channels, rec.fs, cfg, &settings)?,
                ModalMethod::AnpsdPeak,
            ),
            FrequencyMethod::Fdd => (
                identify_fdd(&channels, rec.fs, cfg, &settings)?,
                ModalMethod::Fdd,
            ),
            _ => unreachable!("handled in run"),
        };
        let mut row = ModalRow::from_peak(
            &est,
            method,
            &self.input.display().to_string(),
            columns,
            (rec.t_start_s, rec.t_end_s),
        );
        few_cycles(est.frequency_hz, rec, warnings);
        harmonic_lines(&est, warnings);
        row.reference_f_hz = self.reference_hz;
        let mut md = self.metadata(rec, Some(self.seed));
        md.set_welch(&cfg, n, est.n_segments, est.resolution_hz, Some(est.edof))
            .set_f64("band_f_min_hz", Some(band.f_min_hz))
            .set_f64("band_f_max_hz", Some(band.f_max_hz))
            .set_f64("prominence_user_db", Some(self.prominence_db))
            .set_f64("prominence_threshold_db", Some(est.prominence_threshold_db))
            .set_f64("confidence_level", Some(self.confidence_level))
            .set("ci_method", "moving_block_bootstrap")
            .set_usize("n_bootstrap", Some(self.n_bootstrap))
            .set_usize("bootstrap_block", Some(est.bootstrap_block));
        Ok((vec![row], md))
    }

    /// The free-decay settings of `--modes` and `--confidence` (also used for the model's
    /// free vibration).
    fn decay_settings(&self) -> DecaySettings {
        DecaySettings {
            n_modes: self.decay_modes,
            confidence_level: self.confidence_level,
        }
    }

    /// The required keys and the record's sampling and window.
    pub(crate) fn metadata(&self, rec: &Channels, seed: Option<u64>) -> Metadata {
        let run = RunInfo::new(
            &format!("frequency:{}", self.input.display()),
            self,
            seed,
            1,
        );
        let mut md = Metadata::for_run("modal", &run);
        md.set_f64("fs_hz", Some(rec.fs))
            .set_f64("analysis_t_start_s", Some(rec.t_start_s))
            .set_f64("analysis_t_end_s", Some(rec.t_end_s));
        md
    }

    /// The samples with t_start ≤ t ≤ t_end (record time).
    fn window(&self, rec: Channels) -> Result<Channels> {
        let (t0, t1) = (rec.t_start_s, rec.t_end_s);
        let start = self.t_start_s.unwrap_or(t0);
        let end = self.t_end_s.unwrap_or(t1);
        if !(start.is_finite() && end.is_finite() && t0 <= start && start < end && end <= t1) {
            return Err(Error::invalid(
                "--t-start/--t-end",
                format!("{start},{end} s"),
                format!(
                    "the window must satisfy {t0} ≤ start < end ≤ {t1} s (the record {})",
                    self.input.display()
                ),
            ));
        }
        let i0 = ((start - t0) * rec.fs - 1e-9).ceil() as usize;
        let i1 = (((end - t0) * rec.fs + 1e-9).floor() as usize + 1).min(rec.data[0].len());
        Ok(Channels {
            data: rec.data.into_iter().map(|c| c[i0..i1].to_vec()).collect(),
            fs: rec.fs,
            t_start_s: t0 + i0 as f64 / rec.fs,
            t_end_s: t0 + (i1 - 1) as f64 / rec.fs,
        })
    }

    /// Method C on the single channel of `rec`: the measured row and the file metadata.
    fn decay_rows(
        &self,
        rec: &Channels,
        warnings: &mut Vec<String>,
    ) -> Result<(Vec<ModalRow>, Metadata)> {
        if self.columns.len() != 1 {
            return Err(Error::invalid(
                "--columns",
                self.columns.join(","),
                "--method decay fits one channel; give exactly one column",
            ));
        }
        let fit = fit_free_decay(&rec.data[0], rec.fs, &self.decay_settings())?;
        if let Some(w) = ambient_warning(&rec.data[0][..fit.n_samples.min(rec.data[0].len())]) {
            warnings.push(w);
        }
        let mut row = ModalRow::from_decay(
            &fit,
            &self.input.display().to_string(),
            &self.columns[0],
            rec.t_start_s,
        );
        row.reference_f_hz = self.reference_hz;
        let mut md = self.metadata(rec, None);
        md.set_usize("n_samples", Some(fit.n_samples))
            .set_f64("t_fit_s", Some(fit.t_fit_s))
            .set_usize("decay_modes_requested", Some(self.decay_modes))
            .set_usize("decay_modes_fitted", Some(fit.modes.len()))
            .set_f64("confidence_level", Some(self.confidence_level))
            .set("ci_method", "t_inflated_standard_error");
        Ok((vec![row], md))
    }

    /// The user's band, checked against the record: 0 < LO < HI ≤ fs/2.
    pub(crate) fn user_band(&self, fs: f64) -> Result<Option<Band>> {
        let Some((lo, hi)) = self.band_hz else {
            return Ok(None);
        };
        let nyquist = fs / 2.0;
        if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && lo < hi && hi <= nyquist) {
            return Err(Error::invalid(
                "--band",
                format!("{lo},{hi}"),
                format!(
                    "must satisfy 0 < LO < HI ≤ fs/2 = {nyquist} Hz (the Nyquist frequency of {})",
                    self.input.display()
                ),
            ));
        }
        Ok(Some(Band {
            f_min_hz: lo,
            f_max_hz: hi,
        }))
    }

    /// The band of the peak methods: the user's, or [`Band::measured_default`].
    fn band(&self, fs: f64, nperseg: usize) -> Result<Band> {
        Ok(self
            .user_band(fs)?
            .unwrap_or_else(|| Band::measured_default(fs, nperseg)))
    }
}

/// A warning for every credible peak of `est` left out as a harmonic line.
pub(crate) fn harmonic_lines(
    est: &crate::analysis::modal::PeakEstimate,
    warnings: &mut Vec<String>,
) {
    for f in &est.harmonic_lines_hz {
        warnings.push(format!(
            "peak at {f:.4} Hz rejected as a harmonic line (its band-passed kurtosis is that of \
             a sinusoid): not a structural mode"
        ));
    }
}

/// Cycles of the identified mode below which a record is short for operational modal analysis
/// (intervals widen, damping is poorly determined; practice asks for 1000 or more).
pub const MIN_CYCLES: f64 = 100.0;

/// A warning when `rec` holds fewer than [`MIN_CYCLES`] periods of `f_hz`.
pub(crate) fn few_cycles(f_hz: f64, rec: &Channels, warnings: &mut Vec<String>) {
    let cycles = f_hz * (rec.t_end_s - rec.t_start_s);
    if cycles < MIN_CYCLES {
        warnings.push(format!(
            "the record holds only {cycles:.0} cycles of {f_hz:.4} Hz (fewer than {MIN_CYCLES}): \
             too short for a reliable identification"
        ));
    }
}

/// A warning when the fit window does not decay: the RMS of its last third is more than half
/// that of its first third (a free decay over the ≥ 30/f window loses far more), i.e. an ambient
/// or forced record.
pub(crate) fn ambient_warning(x: &[f64]) -> Option<String> {
    let third = x.len() / 3;
    if third < 2 {
        return None;
    }
    let rms = |v: &[f64]| {
        let m = v.iter().sum::<f64>() / v.len() as f64;
        (v.iter().map(|y| (y - m).powi(2)).sum::<f64>() / v.len() as f64).sqrt()
    };
    let (first, last) = (rms(&x[..third]), rms(&x[x.len() - third..]));
    (last > 0.5 * first).then(|| {
        format!(
            "the decay window does not decay (RMS of its last third is {:.0} % of its first): \
             a decay fit on an ambient or forced record is not a free-decay frequency; use \
             --method auto",
            100.0 * last / first
        )
    })
}

/// The columns of `modal.parquet` (analysis.md §16, plus `rel_diff_to_measured`).
fn modal_table() -> RowTable<'static, ModalRow> {
    RowTable::new()
        .text("source", |r: &ModalRow| r.source.as_str().into())
        .text("record_id", |r| r.record_id.clone())
        .text("method", |r| r.method.as_str().into())
        .i64("mode_index", |r| r.mode_index)
        .f64_opt("frequency_hz", unit::HZ, |r| {
            r.identified.then_some(r.frequency_hz)
        })
        .bool("identified", |r| r.identified)
        .f64_opt("f_bin_hz", unit::HZ, |r| r.f_bin_hz)
        .f64_opt("resolution_hz", unit::HZ, |r| r.resolution_hz)
        .f64_opt("ci_lower_hz", unit::HZ, |r| r.ci_lower_hz)
        .f64_opt("ci_upper_hz", unit::HZ, |r| r.ci_upper_hz)
        .text_opt("ci_method", |r| r.ci_method.clone())
        .f64_opt("confidence_level", unit::ONE, |r| r.confidence_level)
        .f64_opt("prominence_db", "dB", |r| r.prominence_db)
        .f64_opt("damping_ratio", unit::ONE, |r| r.damping_ratio)
        .f64_opt("damping_ci_lower", unit::ONE, |r| r.damping_ci_lower)
        .f64_opt("damping_ci_upper", unit::ONE, |r| r.damping_ci_upper)
        .f64_opt("mac", unit::ONE, |r| r.mac)
        .f64_opt("s2_over_s1", unit::ONE, |r| r.s2_over_s1)
        .text("channels", |r| r.channels.clone())
        .i64_opt("n_segments", |r| r.n_segments)
        .f64_opt("edof", unit::ONE, |r| r.edof)
        .bool_opt("resolution_ok", |r| r.resolution_ok)
        .bool_opt("forcing_line_suspect", |r| r.forcing_line_suspect)
        .f64_opt("t_start_s", unit::S, |r| r.t_start_s)
        .f64_opt("t_end_s", unit::S, |r| r.t_end_s)
        .f64_opt("reference_f_hz", unit::HZ, |r| r.reference_f_hz)
        .f64_opt("rel_diff_to_measured", unit::ONE, |r| {
            r.rel_diff_to_measured
        })
        .text("notes", |r| r.notes.clone())
        .bool_opt("is_first_mode", |r| r.is_first_mode)
        .i64_opt("n_stable_poles", |r| r.n_stable_poles)
        .i64_opt("n_orders", |r| r.n_orders)
        .i64_opt("model_order", |r| r.model_order)
        .f64_opt("cluster_f_std_hz", unit::HZ, |r| r.cluster_f_std_hz)
        .f64_opt("cluster_damping_std", unit::ONE, |r| r.cluster_damping_std)
        .f64_opt("mac_to_fdd", unit::ONE, |r| r.mac_to_fdd)
        .f64_opt("vertical_share", unit::ONE, |r| r.vertical_share)
}
