//! Rows of `modal.parquet` (analysis.md §16): the measured estimate and, side by side, model
//! values (bare guideway, frozen loaded, free vibration after a passage) with their relative
//! differences, as in seed 002's Table 3.
//!
//! Model rows are built from plain (source, frequency) values by [`ModalRow::model`], so the model
//! side only has to supply numbers; [`compare_to_measured`] fills the relative differences.

use super::decay::DecayFit;
use super::estimate::PeakEstimate;
use super::ssi::SsiMode;
use crate::error::{Error, Result};

/// Where a frequency comes from (`source` column).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Source {
    /// Identified from a measured (or simulated-as-measured) record.
    Measured,
    /// Eigenvalue of the bare guideway model.
    ModelBare,
    /// Eigenvalue of the frozen loaded configuration.
    ModelLoaded,
    /// Free vibration of the model after a simulated passage.
    ModelFreeVibration,
}

impl Source {
    /// The column value.
    pub fn as_str(self) -> &'static str {
        match self {
            Source::Measured => "measured",
            Source::ModelBare => "model_bare",
            Source::ModelLoaded => "model_loaded",
            Source::ModelFreeVibration => "model_free_vibration",
        }
    }
}

/// How a frequency was obtained (`method` column).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ModalMethod {
    /// Method A, `--method peak` (§13.2).
    AnpsdPeak,
    /// Method B, `--method fdd` (§13.3).
    Fdd,
    /// Method C, `--method decay` (§13.5).
    FreeDecay,
    /// SSI-cov with automated stabilisation, `--method ssi|auto` (methods.md §1).
    SsiCov,
    /// Model eigen-analysis.
    Eigen,
}

impl ModalMethod {
    /// The column value.
    pub fn as_str(self) -> &'static str {
        match self {
            ModalMethod::AnpsdPeak => "anpsd_peak",
            ModalMethod::Fdd => "fdd",
            ModalMethod::FreeDecay => "free_decay",
            ModalMethod::SsiCov => "ssi_cov",
            ModalMethod::Eigen => "eigen",
        }
    }
}

/// One row of `modal.parquet`; `None` is written as null (not applicable).
#[derive(Debug, Clone, PartialEq)]
pub struct ModalRow {
    /// Source of the value.
    pub source: Source,
    /// The record or model the value comes from.
    pub record_id: String,
    /// Estimator.
    pub method: ModalMethod,
    /// Mode number (1 = first vertical mode).
    pub mode_index: i64,
    /// Frequency (interpolated for peak methods, undamped f_n for free decay), Hz; NaN in
    /// memory and null in the file when not `identified`.
    pub frequency_hz: f64,
    /// False on the row that says no mode passed the method's tests (its frequency is null).
    pub identified: bool,
    /// Peak-bin frequency, Hz.
    pub f_bin_hz: Option<f64>,
    /// Resolution fs/nperseg (1/T_fit for a free-decay fit), Hz.
    pub resolution_hz: Option<f64>,
    /// Lower confidence limit, Hz.
    pub ci_lower_hz: Option<f64>,
    /// Upper confidence limit, Hz.
    pub ci_upper_hz: Option<f64>,
    /// How the interval was obtained.
    pub ci_method: Option<String>,
    /// Its level.
    pub confidence_level: Option<f64>,
    /// Peak prominence, dB.
    pub prominence_db: Option<f64>,
    /// Damping ratio ζ.
    pub damping_ratio: Option<f64>,
    /// Lower confidence limit of ζ.
    pub damping_ci_lower: Option<f64>,
    /// Upper confidence limit of ζ.
    pub damping_ci_upper: Option<f64>,
    /// FDD mode check MAC.
    pub mac: Option<f64>,
    /// FDD s2/s1 at the peak.
    pub s2_over_s1: Option<f64>,
    /// Channels used, comma-separated.
    pub channels: String,
    /// Welch segments K.
    pub n_segments: Option<i64>,
    /// ν of interior bins.
    pub edof: Option<f64>,
    /// Δf ≤ B̂_r/4 (§5).
    pub resolution_ok: Option<bool>,
    /// Peak within ±2Δf of a load-passing line k·v/d (§13.1 trap 2).
    pub forcing_line_suspect: Option<bool>,
    /// Start of the analysed window, s.
    pub t_start_s: Option<f64>,
    /// End of the analysed window, s.
    pub t_end_s: Option<f64>,
    /// Reference value (FE eigenvalue or published value), Hz.
    pub reference_f_hz: Option<f64>,
    /// (f − f_measured)/f_measured for model rows, filled by [`compare_to_measured`].
    pub rel_diff_to_measured: Option<f64>,
    /// Free-text notes (warnings included).
    pub notes: String,
    /// The row holding the reported first (vertical) mode.
    pub is_first_mode: Option<bool>,
    /// SSI: stable poles in the mode's cluster.
    pub n_stable_poles: Option<i64>,
    /// SSI: distinct model orders in the cluster.
    pub n_orders: Option<i64>,
    /// SSI: model order of the representative pole (its shape is reported).
    pub model_order: Option<i64>,
    /// SSI: standard deviation of the cluster's frequencies (consistency, not a CI), Hz.
    pub cluster_f_std_hz: Option<f64>,
    /// SSI: standard deviation of the cluster's damping ratios.
    pub cluster_damping_std: Option<f64>,
    /// SSI: MAC of the mode shape to the FDD first singular vector at its frequency.
    pub mac_to_fdd: Option<f64>,
    /// SSI: share of the shape's energy on the `--vertical-columns`.
    pub vertical_share: Option<f64>,
}

impl ModalRow {
    /// A row with only the identity and the frequency set.
    fn bare(source: Source, record_id: &str, method: ModalMethod, frequency_hz: f64) -> Self {
        Self {
            source,
            record_id: record_id.to_string(),
            method,
            mode_index: 1,
            frequency_hz,
            identified: true,
            f_bin_hz: None,
            resolution_hz: None,
            ci_lower_hz: None,
            ci_upper_hz: None,
            ci_method: None,
            confidence_level: None,
            prominence_db: None,
            damping_ratio: None,
            damping_ci_lower: None,
            damping_ci_upper: None,
            mac: None,
            s2_over_s1: None,
            channels: String::new(),
            n_segments: None,
            edof: None,
            resolution_ok: None,
            forcing_line_suspect: None,
            t_start_s: None,
            t_end_s: None,
            reference_f_hz: None,
            rel_diff_to_measured: None,
            notes: String::new(),
            is_first_mode: None,
            n_stable_poles: None,
            n_orders: None,
            model_order: None,
            cluster_f_std_hz: None,
            cluster_damping_std: None,
            mac_to_fdd: None,
            vertical_share: None,
        }
    }

    /// The measured row that says `method` identified no mode over `channels` of `record_id` in
    /// the window [t_start_s, t_end_s], with the reason in the notes: no frequency, no interval,
    /// `identified` false.
    pub fn not_identified(
        method: ModalMethod,
        record_id: &str,
        channels: &[String],
        window_s: (f64, f64),
        reason: &str,
    ) -> Self {
        Self {
            identified: false,
            channels: channels.join(","),
            t_start_s: Some(window_s.0),
            t_end_s: Some(window_s.1),
            notes: format!("not identified: {reason}"),
            is_first_mode: Some(false),
            ..Self::bare(Source::Measured, record_id, method, f64::NAN)
        }
    }

    /// The measured row of a peak-based estimate (Method A or B) over `channels` of `record_id`
    /// in the window [t_start_s, t_end_s].
    pub fn from_peak(
        est: &PeakEstimate,
        method: ModalMethod,
        record_id: &str,
        channels: &[String],
        window_s: (f64, f64),
    ) -> Self {
        let mut notes = Vec::new();
        if est.half_power_bandwidth_hz.is_none() {
            notes.push("half-power points not reached on both sides: resolution unchecked");
        }
        if est.damping_ratio.is_none() {
            notes.push("no half-power damping (needs resolution_ok and edof >= 50)");
        }
        if est.mode_check.is_some_and(|m| m.mac < 0.9) {
            notes.push("MAC < 0.9: no single dominant mode at the peak");
        }
        Self {
            f_bin_hz: Some(est.f_bin_hz),
            resolution_hz: Some(est.resolution_hz),
            ci_lower_hz: Some(est.ci_hz.0),
            ci_upper_hz: Some(est.ci_hz.1),
            ci_method: Some("moving_block_bootstrap".into()),
            confidence_level: Some(est.confidence_level),
            prominence_db: Some(est.prominence_db),
            damping_ratio: est.damping_ratio,
            mac: est.mode_check.map(|m| m.mac),
            s2_over_s1: est.mode_check.map(|m| m.s2_over_s1),
            channels: channels.join(","),
            n_segments: Some(est.n_segments as i64),
            edof: Some(est.edof),
            resolution_ok: Some(est.resolution_ok),
            forcing_line_suspect: Some(false),
            t_start_s: Some(window_s.0),
            t_end_s: Some(window_s.1),
            notes: notes.join("; "),
            is_first_mode: Some(true),
            ..Self::bare(Source::Measured, record_id, method, est.frequency_hz)
        }
    }

    /// The row of a free-decay fit of `channel` of `record_id`, the fit window starting at
    /// `t_start_s`; resolution_hz is the Fourier resolution 1/T_fit of that window. The source is
    /// `measured`; a model's free vibration sets `source` itself.
    pub fn from_decay(fit: &DecayFit, record_id: &str, channel: &str, t_start_s: f64) -> Self {
        let m = fit.modes[0];
        let others: Vec<String> = fit.modes[1..]
            .iter()
            .map(|o| format!("{:.4} Hz (zeta {:.4})", o.f_n_hz, o.zeta))
            .collect();
        let notes = format!(
            "f_d = {:.6} Hz (se {:.2e}); se f_n {:.2e} Hz, se zeta {:.2e} (inflated x{:.3}, \
             residual rho1 {:.3}); T_fit = {:.3} s, {:.1} cycles; {} mode(s) fitted{}{}",
            m.f_d_hz,
            m.se_f_d_hz,
            m.se_f_n_hz,
            m.se_zeta,
            fit.inflation,
            fit.residual_rho1,
            fit.t_fit_s,
            fit.n_cycles,
            fit.modes.len(),
            if others.is_empty() { "" } else { ": also " },
            others.join(", ")
        );
        Self {
            resolution_hz: Some(1.0 / fit.t_fit_s),
            ci_lower_hz: Some(fit.ci_f_n_hz.0),
            ci_upper_hz: Some(fit.ci_f_n_hz.1),
            ci_method: Some("t_inflated_standard_error".into()),
            confidence_level: Some(fit.confidence_level),
            damping_ratio: Some(m.zeta),
            damping_ci_lower: Some(fit.ci_zeta.0),
            damping_ci_upper: Some(fit.ci_zeta.1),
            channels: channel.to_string(),
            forcing_line_suspect: Some(false),
            t_start_s: Some(t_start_s),
            t_end_s: Some(
                t_start_s + (fit.n_samples - 1) as f64 * fit.t_fit_s / fit.n_samples as f64,
            ),
            notes,
            is_first_mode: Some(true),
            ..Self::bare(
                Source::Measured,
                record_id,
                ModalMethod::FreeDecay,
                m.f_n_hz,
            )
        }
    }

    /// The row of SSI mode `mode_index` (1 …) over `channels` of `record_id` in the window
    /// [t_start_s, t_end_s]: cluster median f and ζ, the bootstrap interval over `n_segments`
    /// segments of the record (null without bootstrap), the cluster's spread and size;
    /// resolution_hz is the Fourier resolution 1/T of the window, for scale.
    pub fn from_ssi(
        mode: &SsiMode,
        mode_index: i64,
        record_id: &str,
        channels: &[String],
        window_s: (f64, f64),
        confidence_level: f64,
        n_segments: usize,
    ) -> Self {
        let mut notes = format!(
            "SSI-cov: {} stable poles over {} orders (representative order {}), cluster f std \
             {:.2e} Hz, zeta std {:.2e}, band-passed kurtosis {:.2}",
            mode.n_stable_poles,
            mode.n_orders,
            mode.order,
            mode.cluster_frequency_std_hz,
            mode.cluster_damping_std,
            mode.kurtosis
        );
        if mode.ci_hz.is_none() {
            notes.push_str(
                "; no interval: the record bootstrap lost this mode in more than half of its \
                 resamples, or the record is too short for 8 segments (not a first-mode candidate)",
            );
        } else if mode.ci_from_cluster_spread {
            notes.push_str(
                "; interval from the cluster's spread over the stable orders (--bootstrap 0): a \
                 consistency measure, not the record's sampling error",
            );
        }
        Self {
            resolution_hz: Some(1.0 / (window_s.1 - window_s.0)),
            ci_lower_hz: mode.ci_hz.map(|c| c.0),
            ci_upper_hz: mode.ci_hz.map(|c| c.1),
            ci_method: mode.ci_hz.map(|_| {
                if mode.ci_from_cluster_spread {
                    "cluster_spread_over_orders".into()
                } else {
                    "moving_block_bootstrap_record_segments".into()
                }
            }),
            confidence_level: mode.ci_hz.map(|_| confidence_level),
            damping_ratio: Some(mode.damping_ratio),
            damping_ci_lower: mode.damping_ci.map(|c| c.0),
            damping_ci_upper: mode.damping_ci.map(|c| c.1),
            channels: channels.join(","),
            n_segments: mode
                .ci_hz
                .filter(|_| !mode.ci_from_cluster_spread)
                .map(|_| n_segments as i64),
            forcing_line_suspect: Some(false),
            t_start_s: Some(window_s.0),
            t_end_s: Some(window_s.1),
            notes,
            is_first_mode: Some(false),
            n_stable_poles: Some(mode.n_stable_poles as i64),
            n_orders: Some(mode.n_orders as i64),
            model_order: Some(mode.order as i64),
            cluster_f_std_hz: Some(mode.cluster_frequency_std_hz),
            cluster_damping_std: Some(mode.cluster_damping_std),
            mode_index,
            ..Self::bare(
                Source::Measured,
                record_id,
                ModalMethod::SsiCov,
                mode.frequency_hz,
            )
        }
    }

    /// A model row from a plain value: `eigen` for the bare and loaded models, `free_decay` for the
    /// free vibration after a passage.
    pub fn model(source: Source, frequency_hz: f64, record_id: &str) -> Result<Self> {
        let method = match source {
            Source::ModelBare | Source::ModelLoaded => ModalMethod::Eigen,
            Source::ModelFreeVibration => ModalMethod::FreeDecay,
            Source::Measured => {
                return Err(Error::invalid(
                    "source",
                    source.as_str(),
                    "model rows are model_bare, model_loaded or model_free_vibration",
                ));
            }
        };
        if !(frequency_hz.is_finite() && frequency_hz > 0.0) {
            return Err(Error::invalid(
                format!("{} frequency", source.as_str()),
                frequency_hz,
                "must be a positive number of Hz",
            ));
        }
        Ok(Self::bare(source, record_id, method, frequency_hz))
    }
}

/// Fills `rel_diff_to_measured` = (f − f_m)/f_m of every model row, f_m the measured row of the
/// same `mode_index` (for mode 1 the row marked `is_first_mode`, when there is one: the first
/// vertical mode need not be the lowest mode); errors if a model row has no measured counterpart.
pub fn compare_to_measured(rows: &mut [ModalRow]) -> Result<()> {
    let first = rows
        .iter()
        .find(|r| r.source == Source::Measured && r.is_first_mode == Some(true))
        .map(|r| (1, r.frequency_hz));
    if first.is_none()
        && rows
            .iter()
            .any(|r| r.source == Source::Measured && !r.identified)
    {
        // nothing measured to compare with: the model rows keep no relative difference
        return Ok(());
    }
    let measured: Vec<(i64, f64)> = first
        .into_iter()
        .chain(
            rows.iter()
                .filter(|r| r.source == Source::Measured)
                .map(|r| (r.mode_index, r.frequency_hz)),
        )
        .collect();
    for r in rows.iter_mut().filter(|r| r.source != Source::Measured) {
        let f_m = measured
            .iter()
            .find(|(m, _)| *m == r.mode_index)
            .map(|(_, f)| *f)
            .ok_or_else(|| {
                Error::invalid(
                    "comparison",
                    format!("{} mode {}", r.source.as_str(), r.mode_index),
                    "has no measured row of the same mode to compare with",
                )
            })?;
        r.rel_diff_to_measured = Some((r.frequency_hz - f_m) / f_m);
    }
    Ok(())
}

/// A printable table: source, method, frequency, interval, relative difference, channels.
pub fn render(rows: &[ModalRow]) -> String {
    let opt =
        |v: Option<f64>, digits: usize| v.map_or("-".to_string(), |v| format!("{v:.digits$}"));
    let mut out = format!(
        "{:<22} {:<11} {:>4} {:>12} {:>25} {:>12} {:>9}  {}\n",
        "source", "method", "mode", "f [Hz]", "CI [Hz]", "resol. [Hz]", "rel.diff", "channels"
    );
    for r in rows {
        let ci = match (r.ci_lower_hz, r.ci_upper_hz) {
            (Some(lo), Some(hi)) => format!("[{lo:.5}, {hi:.5}]"),
            _ => "-".into(),
        };
        let rel = r
            .rel_diff_to_measured
            .map_or("-".to_string(), |d| format!("{:+.2} %", 100.0 * d));
        out.push_str(&format!(
            "{:<22} {:<11} {:>4} {:>12} {:>25} {:>12} {:>9}  {}\n",
            r.source.as_str(),
            r.method.as_str(),
            format!(
                "{}{}",
                if r.is_first_mode == Some(true) {
                    "*"
                } else {
                    ""
                },
                r.mode_index
            ),
            if r.identified {
                format!("{:.5}", r.frequency_hz)
            } else {
                "not ident.".into()
            },
            ci,
            opt(r.resolution_hz, 5),
            rel,
            r.channels
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn measured(f: f64) -> ModalRow {
        ModalRow::bare(Source::Measured, "rec", ModalMethod::AnpsdPeak, f)
    }

    #[test]
    fn relative_differences_against_the_measured_row() {
        // seed-002-like numbers: measured 6.20 Hz; bare 7.136, loaded 6.05, free vibration 7.10
        let mut rows = vec![
            measured(6.20),
            ModalRow::model(Source::ModelBare, 7.136, "span").unwrap(),
            ModalRow::model(Source::ModelLoaded, 6.05, "span").unwrap(),
            ModalRow::model(Source::ModelFreeVibration, 7.10, "span").unwrap(),
        ];
        compare_to_measured(&mut rows).unwrap();
        assert_eq!(rows[0].rel_diff_to_measured, None);
        assert_relative_eq!(
            rows[1].rel_diff_to_measured.unwrap(),
            0.936 / 6.20,
            epsilon = 1e-15
        );
        assert_relative_eq!(
            rows[2].rel_diff_to_measured.unwrap(),
            -0.15 / 6.20,
            epsilon = 1e-15
        );
        assert_relative_eq!(
            rows[3].rel_diff_to_measured.unwrap(),
            0.90 / 6.20,
            epsilon = 1e-15
        );
        assert_eq!(rows[1].method, ModalMethod::Eigen);
        assert_eq!(rows[3].method, ModalMethod::FreeDecay);
        let text = render(&rows);
        assert!(
            text.contains("model_loaded") && text.contains("-2.42 %"),
            "{text}"
        );
    }

    #[test]
    fn model_rows_need_a_measured_counterpart_and_valid_values() {
        let mut rows = vec![ModalRow::model(Source::ModelBare, 7.1, "span").unwrap()];
        assert!(compare_to_measured(&mut rows).is_err());
        assert!(ModalRow::model(Source::Measured, 7.1, "x").is_err());
        assert!(ModalRow::model(Source::ModelBare, f64::NAN, "x").is_err());
        assert!(ModalRow::model(Source::ModelBare, -1.0, "x").is_err());
    }
}
