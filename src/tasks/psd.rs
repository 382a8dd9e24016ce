//! `maglev psd`: Welch PSD of one column of a record, with χ² confidence intervals.

use std::path::PathBuf;

use serde::Serialize;

use crate::analysis::record::uniform_rate;
use crate::analysis::{Average, Detrend, PsdEstimate, WelchConfig, WelchPlan, Window};
use crate::error::{Error, Result};
use crate::output::metadata::format_f64;
use crate::output::parquet::check_output_path;
use crate::output::{Metadata, PsdAxis, RowTable, RunInfo, column_names, read_record};
use crate::units::{psd_unit, unit};

/// Where the sampling rate comes from.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Sampling {
    /// A given rate, Hz.
    RateHz(f64),
    /// A uniform time column, s.
    TimeColumn(String),
    /// A uniform station column, m (the PSD is then spatial, per cycle/m).
    StationColumn(String),
}

/// A resolved PSD request.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PsdRequest {
    /// Input record (.parquet or .csv).
    pub input: PathBuf,
    /// Column to analyse.
    pub column: String,
    /// Sampling.
    pub sampling: Sampling,
    /// Segment length (default: largest power of 2 ≤ 2N/9).
    pub nperseg: Option<usize>,
    /// Overlap fraction.
    pub overlap: f64,
    /// FFT length (default nperseg).
    pub nfft: Option<usize>,
    /// Window.
    #[serde(serialize_with = "ser_window")]
    pub window: Window,
    /// Detrending.
    #[serde(serialize_with = "ser_detrend")]
    pub detrend: Detrend,
    /// Averaging.
    #[serde(serialize_with = "ser_average")]
    pub average: Average,
    /// Confidence level of the interval columns.
    pub confidence_level: f64,
    /// Unit of the column when the file does not say.
    pub quantity_unit: Option<String>,
    /// Output file (not hashed).
    #[serde(skip)]
    pub out: PathBuf,
    /// Overwrite an existing output.
    #[serde(skip)]
    pub force: bool,
}

fn ser_window<S: serde::Serializer>(w: &Window, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(w.as_str())
}
fn ser_detrend<S: serde::Serializer>(d: &Detrend, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(d.as_str())
}
fn ser_average<S: serde::Serializer>(a: &Average, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(a.as_str())
}

/// Result summary.
#[derive(Debug, Clone, PartialEq)]
pub struct PsdReport {
    /// The estimate.
    pub estimate: PsdEstimate,
    /// Whether the record is spatial.
    pub spatial: bool,
    /// Variance of the column (sum of PSD × bin spacing).
    pub variance: f64,
}

impl PsdReport {
    /// A short human summary.
    pub fn render(&self) -> String {
        let e = &self.estimate;
        let (fu, what) = if self.spatial {
            ("cycle/m", "samples/m")
        } else {
            ("Hz", "Hz")
        };
        format!(
            "Welch PSD: fs = {} {what}, nperseg = {}, noverlap = {}, K = {} segments, resolution {} {fu}, edof = {}; \
             ∫PSD = {:.6e}\n",
            format_f64(e.fs),
            e.config.nperseg,
            e.config.noverlap,
            e.n_segments,
            format_f64(e.resolution()),
            e.edof.map_or("none".to_string(), |v| format!("{v:.2}")),
            self.variance
        )
    }
}

impl PsdRequest {
    /// Reads the record, estimates and writes the PSD.
    pub fn run(&self) -> Result<PsdReport> {
        self.estimate().map_err(|e| {
            e.named_as(&[
                ("nperseg", "--nperseg"),
                ("nfft", "--nfft"),
                ("overlap", "--overlap"),
            ])
            .about_record(&self.input)
        })
    }

    fn estimate(&self) -> Result<PsdReport> {
        check_output_path(&self.out, self.force)?;
        if !(self.confidence_level > 0.0 && self.confidence_level < 1.0) {
            return Err(Error::invalid(
                "--confidence",
                self.confidence_level,
                "must lie strictly between 0 and 1",
            ));
        }
        let mut names = vec![self.column.as_str()];
        match &self.sampling {
            Sampling::TimeColumn(c) | Sampling::StationColumn(c) => names.push(c),
            Sampling::RateHz(_) => {}
        }
        // A file of several realisations (a `realization` column) is analysed per realisation
        // and the estimates are averaged (ν adds up).
        let stacked = column_names(&self.input)?
            .iter()
            .any(|c| c == "realization");
        if stacked {
            names.push("realization");
        }
        let record = read_record(&self.input, &names)?;
        let groups = realization_groups(
            record.columns[0].len(),
            stacked.then(|| &record.columns[names.len() - 1]),
        );
        let first = groups[0].clone();
        let (fs, spatial) = match &self.sampling {
            Sampling::RateHz(fs) if fs.is_finite() && *fs > 0.0 => (*fs, false),
            Sampling::RateHz(fs) => {
                return Err(Error::invalid(
                    "--fs",
                    fs,
                    "the sampling rate must be positive (Hz)",
                ));
            }
            Sampling::TimeColumn(c) => (uniform_rate(&record.columns[1][first.clone()], c)?, false),
            Sampling::StationColumn(c) => {
                (uniform_rate(&record.columns[1][first.clone()], c)?, true)
            }
        };
        let x = &record.columns[0][first];
        let cfg = match self.nperseg {
            None => WelchConfig::default_for(x.len())
                .map(|d| WelchConfig {
                    window: self.window,
                    detrend: self.detrend,
                    average: self.average,
                    ..d
                })
                .and_then(|d| {
                    WelchConfig::new(
                        x.len(),
                        d.nperseg,
                        self.overlap,
                        self.nfft,
                        d.window,
                        d.detrend,
                        d.average,
                    )
                })?,
            Some(m) => WelchConfig::new(
                x.len(),
                m,
                self.overlap,
                self.nfft,
                self.window,
                self.detrend,
                self.average,
            )?,
        };
        crate::limits::check_memory(
            if self.nfft.is_some() {
                "--nfft"
            } else {
                "--nperseg"
            },
            cfg.nfft,
            cfg.nfft as f64 * 8.0 * 8.0,
            "about 8 work arrays of nfft f64",
        )?;
        let mut plan = WelchPlan::new(cfg);
        let mut est = plan.estimate(x, fs)?;
        for g in &groups[1..] {
            if g.len() != x.len() {
                return Err(Error::invalid(
                    "realization groups",
                    format!(
                        "{} samples in one realisation, {} in the first",
                        g.len(),
                        x.len()
                    ),
                    "every realisation of a stacked file must have the same length",
                ));
            }
            let other = plan.estimate(&record.columns[0][g.clone()], fs)?;
            est.psd
                .iter_mut()
                .zip(&other.psd)
                .for_each(|(a, b)| *a += b);
        }
        let r = groups.len();
        est.psd.iter_mut().for_each(|p| *p /= r as f64);
        est.n_records = r;
        est.edof = est.edof.map(|nu| nu * r as f64);
        if est.n_segments < 8 {
            eprintln!(
                "warning: only {} Welch segments (8 or more recommended)",
                est.n_segments
            );
        }
        let quantity_unit = match (&self.quantity_unit, &record.units[0]) {
            (Some(u), _) => u.clone(),
            (None, Some(u)) => u.clone(),
            (None, None) => {
                eprintln!(
                    "warning: the unit of column '{}' is not recorded in the file; pass --unit",
                    self.column
                );
                "unknown".to_string()
            }
        };
        let axis = if spatial {
            PsdAxis::PerCycleM
        } else {
            PsdAxis::PerHz
        };
        let funit = axis.unit();
        let punit = psd_unit(&quantity_unit, funit);
        let run = RunInfo::new(&format!("psd:{}", self.column), self, None, r as u64);
        let mut md = Metadata::for_run("psd", &run);
        md.fill_missing_psd_keys()
            .set_psd_convention(axis, "welch")
            .set(
                "quantity",
                format!("column '{}' of {}", self.column, self.input.display()),
            )
            .set("quantity_unit", quantity_unit.clone())
            .set("psd_unit", punit.clone())
            .set_welch(&cfg, x.len(), est.n_segments, est.resolution(), est.edof)
            .set_welch_spacing(&cfg, est.fs)
            .set_f64("enbw", Some(est.enbw()))
            .set_f64("confidence_level", est.edof.map(|_| self.confidence_level))
            .set("mean_handling", "none")
            .set("n_realizations_averaged", r.to_string());
        if spatial {
            md.set_f64("dx_m", Some(1.0 / fs));
            md.set_f64("analysis_x_start_m", record.columns[1].first().copied());
            md.set_f64("analysis_x_end_m", record.columns[1].last().copied());
        } else {
            md.set_f64("fs_hz", Some(fs));
            let t = if let Sampling::TimeColumn(_) = self.sampling {
                Some(&record.columns[1])
            } else {
                None
            };
            md.set_f64("analysis_t_start_s", Some(t.map_or(0.0, |t| t[0])));
            md.set_f64(
                "analysis_t_end_s",
                Some(t.map_or((x.len() - 1) as f64 / fs, |t| t[t.len() - 1])),
            );
        }
        // one row per frequency bin k
        let intervals = est.confidence_intervals(self.confidence_level);
        let mut table = RowTable::new()
            .f64(axis.column(), funit, |&k: &usize| est.frequency[k])
            .f64("psd", &punit, |&k| est.psd[k]);
        if let Some((lo, hi)) = &intervals {
            table = table
                .f64("ci_lower", &punit, |&k| lo[k])
                .f64("ci_upper", &punit, |&k| hi[k])
                .f64("edof_bin", unit::ONE, |&k| {
                    est.edof_bin(k).expect("mean averaging")
                });
        }
        let bins: Vec<usize> = (0..est.psd.len()).collect();
        table.write(&self.out, &bins, &md, self.force)?;
        drop(table);
        let variance = est.psd.iter().sum::<f64>() * est.bin_spacing();
        Ok(PsdReport {
            estimate: est,
            spatial,
            variance,
        })
    }
}

/// Index ranges of consecutive equal values of a `realization` column (one range if none).
fn realization_groups(n: usize, realization: Option<&Vec<f64>>) -> Vec<std::ops::Range<usize>> {
    let Some(r) = realization.filter(|r| !r.is_empty()) else {
        return std::iter::once(0..n).collect();
    };
    let mut groups = Vec::new();
    let mut start = 0;
    for i in 1..=r.len() {
        if i == r.len() || r[i].to_bits() != r[start].to_bits() {
            groups.push(start..i);
            start = i;
        }
    }
    groups
}
