//! `maglev frequency --method auto|ssi` (methods.md §1): SSI-cov with automated stabilisation,
//! its defaults from an FDD pre-scan, the first (vertical) physical mode, the cross-check with
//! FDD and the stabilisation diagram.
//!
//! - FDD (ANPSD for one channel) on the record gives its credible peaks, whose bands the SSI
//!   defaults are built from ([`crate::analysis::modal::ssi::defaults`]), tried lowest first
//!   until SSI finds a mode with an interval (at most [`MAX_SSI_BANDS`]), and the shapes u1(f)
//!   the SSI modes are compared with (`mac_to_fdd`).
//! - Every non-harmonic mode in the band is a row (`mode_index` 1 … M by frequency); harmonics
//!   are named in the notes. The first mode is the lowest one, or with `--vertical-columns` the
//!   lowest with ≥ [`VERTICAL_SHARE`] of its shape's energy (channel units) on those channels.
//! - `auto` also writes the FDD row and warns when the two disagree by more than their
//!   intervals; when SSI finds no mode, the FDD row is the answer (with a warning).

use crate::analysis::modal::fdd::{FddSpectrum, fdd_with_spectrum, mac};
use crate::analysis::modal::ssi::defaults::{UserChoices, plan};
use crate::analysis::modal::ssi::{SsiMode, SsiResult, SsiSettings, identify_ssi};
use crate::analysis::modal::table::ModalRow;
use crate::analysis::modal::{ModalMethod, PeakEstimate, identify_anpsd};
use crate::error::{Error, Result};
use crate::output::Metadata;
use crate::plot::stabilisation::{self, Diagram};
use crate::tasks::frequency::{
    Channels, FrequencyMethod, FrequencyRequest, few_cycles, harmonic_lines,
};

/// Most credible FDD peaks whose SSI bands are tried before the answer is "not identified".
pub const MAX_SSI_BANDS: usize = 3;

/// Orders with a line pole near an FDD peak that make it a line (see [`unresolved_below`]).
pub const MIN_LINE_ORDERS: usize = 3;

/// Share of a mode shape's energy on the vertical channels that makes it vertical.
pub const VERTICAL_SHARE: f64 = 0.5;

impl FrequencyRequest {
    /// SSI rows (and, for `auto`, the FDD row) and the file metadata.
    pub(crate) fn ssi_rows(
        &self,
        rec: &Channels,
        columns: &[String],
        warnings: &mut Vec<String>,
    ) -> Result<(Vec<ModalRow>, Metadata)> {
        let vertical = self.vertical_mask(columns)?;
        let channels: Vec<&[f64]> = rec.data.iter().map(Vec::as_slice).collect();
        let n = channels[0].len();
        let record_id = self.input.display().to_string();
        let window = (rec.t_start_s, rec.t_end_s);
        // the FDD pre-scan
        let cfg = self.welch_config(rec, warnings)?;
        let peak_settings = self.peak_settings(rec.fs, &cfg)?;
        let pre: Result<(PeakEstimate, Option<FddSpectrum>)> = if channels.len() >= 2 {
            fdd_with_spectrum(&channels, rec.fs, cfg, &peak_settings).map(|(e, s)| (e, Some(s)))
        } else {
            identify_anpsd(&channels, rec.fs, cfg, &peak_settings).map(|e| (e, None))
        };
        let (pre_est, spectrum) = match pre {
            Ok((e, s)) => {
                harmonic_lines(&e, warnings);
                (Some(e), s)
            }
            Err(e) => {
                warnings.push(format!("the FDD pre-scan found no credible peak ({e})"));
                (None, None)
            }
        };
        let user = UserChoices {
            band: self.user_band(rec.fs)?,
            decimate: self.ssi.decimate,
            block_rows: self.ssi.block_rows,
            max_order: self.ssi.max_order,
        };
        // the credible peaks' bands in turn, lowest first: the first band in which SSI finds a
        // mode with an interval is the answer's (a spurious low peak costs one more SSI run)
        let tries: Vec<Option<f64>> = match &pre_est {
            Some(e) if user.band.is_none() => e
                .candidates_hz
                .iter()
                .take(MAX_SSI_BANDS)
                .map(|&f| Some(f))
                .collect(),
            _ => vec![None],
        };
        let mut passed_over = Vec::new();
        let (settings, result) = loop {
            let f_c = tries[passed_over.len()];
            let mut notes = Vec::new();
            let settings = plan(
                rec.fs,
                n,
                channels.len(),
                f_c,
                user,
                self.ssi.criteria,
                self.ssi.harmonic_damping,
                (self.n_bootstrap, self.confidence_level, self.seed),
                &mut notes,
            );
            let result = identify_ssi(&channels, rec.fs, &settings)?;
            let found = result.modes.iter().any(|m| {
                !m.harmonic
                    && m.ci_hz.is_some()
                    && vertical
                        .as_ref()
                        .is_none_or(|v| share(&m.shape, v) >= VERTICAL_SHARE)
            });
            if found || passed_over.len() + 1 == tries.len() {
                if !passed_over.is_empty() {
                    warnings.push(format!(
                        "SSI found no mode with an interval in the band of the FDD peak(s) {} \
                         Hz; the band of the next credible peak was used",
                        passed_over
                            .iter()
                            .map(|f: &f64| format!("{f:.4}"))
                            .collect::<Vec<_>>()
                            .join(", ")
                    ));
                }
                warnings.extend(notes);
                break (settings, result);
            }
            passed_over.push(f_c.expect("several tries come from credible peaks"));
        };
        let physical: Vec<&SsiMode> = result.modes.iter().filter(|m| !m.harmonic).collect();
        for h in result.modes.iter().filter(|m| m.harmonic) {
            warnings.push(format!(
                "harmonic at {:.4} Hz rejected (zeta {:.2e}, band-passed kurtosis {:.2}): not a \
                 structural mode",
                h.frequency_hz, h.damping_ratio, h.kurtosis
            ));
        }
        let mut rows: Vec<ModalRow> = physical
            .iter()
            .enumerate()
            .map(|(k, m)| {
                let mut row = ModalRow::from_ssi(
                    m,
                    k as i64 + 1,
                    &record_id,
                    columns,
                    window,
                    self.confidence_level,
                    result.bootstrap_segments,
                );
                row.mac_to_fdd = spectrum.as_ref().map(|s| mac_at(s, m));
                row.vertical_share = vertical.as_ref().map(|v| share(&m.shape, v));
                row.reference_f_hz = self.reference_hz;
                row
            })
            .collect();
        // a mode without an interval (the resamples lost it) is never the reported first mode
        let first = rows.iter().position(|r| {
            r.ci_lower_hz.is_some() && r.vertical_share.is_none_or(|s| s >= VERTICAL_SHARE)
        });
        if let Some(i) = first {
            rows[i].is_first_mode = Some(true);
        } else if rows.iter().any(|r| r.ci_lower_hz.is_some()) {
            warnings.push(format!(
                "no identified mode has ≥ {VERTICAL_SHARE} of its shape on --vertical-columns {}",
                self.ssi.vertical_columns.join(",")
            ));
        } else if !rows.is_empty() {
            warnings.push(
                "no SSI mode kept an interval: the record bootstrap lost every one in more than \
                 half of its resamples"
                    .into(),
            );
        }
        let auto = self.method == FrequencyMethod::Auto;
        if let (Some(pre), true) = (&pre_est, auto) {
            let mut fdd = ModalRow::from_peak(
                pre,
                if channels.len() >= 2 {
                    ModalMethod::Fdd
                } else {
                    ModalMethod::AnpsdPeak
                },
                &record_id,
                columns,
                window,
            );
            fdd.reference_f_hz = self.reference_hz;
            let fdd_first = match first {
                None => {
                    warnings.push(
                        "SSI found no stable physical mode with an interval: the FDD estimate (a \
                         peak that passed the background test) is reported"
                            .into(),
                    );
                    true
                }
                Some(i) => {
                    disagreement(&rows[i], &fdd, warnings);
                    let unresolved = unresolved_below(pre, &rows[i], &result);
                    if unresolved {
                        rows[i].is_first_mode = Some(false);
                        warnings.push(format!(
                            "SSI did not resolve the FDD peak at {:.4} Hz, which stands {:.1} dB \
                             above its background (twice the {:.1} dB noise margin): it is \
                             reported as the first mode, below SSI's {:.4} Hz",
                            pre.frequency_hz,
                            10.0 * pre.background_ratio.log10(),
                            10.0 * pre.background_ratio_threshold.log10(),
                            rows[i].frequency_hz
                        ));
                    }
                    unresolved
                }
            };
            fdd.is_first_mode = Some(fdd_first);
            rows.push(fdd);
        }
        // the record length is judged against the first mode reported, SSI's or FDD's
        if let Some(r) = rows.iter().find(|r| r.is_first_mode == Some(true)) {
            few_cycles(r.frequency_hz, rec, warnings);
        }
        if rows.iter().all(|r| r.is_first_mode != Some(true)) {
            let reason = format!(
                "found no stable physical mode with an interval in {:.4}–{:.4} Hz{}",
                settings.band.f_min_hz,
                settings.band.f_max_hz,
                if auto {
                    " and FDD no credible peak"
                } else {
                    ""
                }
            );
            if !auto {
                return Err(Error::invalid(
                    "--method",
                    "ssi",
                    format!(
                        "not identified: {reason} (widen --band, raise --max-order, relax the \
                         stability thresholds, or use --method auto|fdd)"
                    ),
                ));
            }
            warnings.push(format!("not identified: {reason}"));
            rows.push(ModalRow::not_identified(
                ModalMethod::SsiCov,
                &record_id,
                columns,
                window,
                &reason,
            ));
        }
        let diagram = self.diagram(&result, &settings, spectrum.as_ref(), &rows);
        if let Some(path) = &self.plot {
            stabilisation::render(&diagram, path)?;
        }
        let mut md = self.metadata(rec, Some(self.seed));
        md.set_usize("n_samples", Some(n))
            .set_usize("ssi_decimate", Some(settings.decimate))
            .set_f64("ssi_fs_hz", Some(result.fs_hz))
            .set_usize("ssi_block_rows", Some(settings.block_rows))
            .set_usize("ssi_max_order", Some(settings.max_order))
            .set_f64("band_f_min_hz", Some(settings.band.f_min_hz))
            .set_f64("band_f_max_hz", Some(settings.band.f_max_hz))
            .set(
                "ssi_criteria",
                serde_json::to_string(&settings.criteria).expect("plain numbers"),
            )
            .set("ssi_standardisation", "demeaned, unit variance per channel")
            .set_usize("ssi_bootstrap", Some(result.n_bootstrap))
            .set_usize("ssi_bootstrap_segments", Some(result.bootstrap_segments))
            .set_f64("confidence_level", Some(self.confidence_level))
            .set(
                stabilisation::METADATA_KEY,
                serde_json::to_string(&diagram).expect("plain numbers"),
            );
        Ok((rows, md))
    }

    /// The mask of `--vertical-columns` over the used channels (None when not given).
    fn vertical_mask(&self, columns: &[String]) -> Result<Option<Vec<bool>>> {
        let v = &self.ssi.vertical_columns;
        if v.is_empty() {
            return Ok(None);
        }
        if let Some(bad) = v.iter().find(|c| !columns.contains(c)) {
            return Err(Error::invalid(
                "--vertical-columns",
                bad,
                format!(
                    "must name channels of --columns (non-constant): {}",
                    columns.join(", ")
                ),
            ));
        }
        Ok(Some(columns.iter().map(|c| v.contains(c)).collect()))
    }

    fn diagram(
        &self,
        r: &SsiResult,
        s: &SsiSettings,
        spectrum: Option<&FddSpectrum>,
        rows: &[ModalRow],
    ) -> Diagram {
        let (spectrum_hz, values) = spectrum.map_or((Vec::new(), Vec::new()), |sp| {
            let bins = s.band.bins(sp.bin_hz, sp.s1.len());
            (
                bins.clone().map(|k| k as f64 * sp.bin_hz).collect(),
                sp.s1[bins].to_vec(),
            )
        });
        let ssi_rows = rows.iter().filter(|r| r.method == ModalMethod::SsiCov);
        Diagram {
            title: format!(
                "{} — SSI-cov stabilisation (Q = {}, I = {})",
                self.input
                    .file_name()
                    .map(|f| f.to_string_lossy().into_owned())
                    .unwrap_or_default(),
                s.decimate,
                s.block_rows
            ),
            band_hz: (s.band.f_min_hz, s.band.f_max_hz),
            order: r.diagram.iter().map(|d| d.pole.order).collect(),
            frequency_hz: r.diagram.iter().map(|d| d.pole.frequency_hz).collect(),
            damping_ratio: r.diagram.iter().map(|d| d.pole.damping_ratio).collect(),
            stable: r.diagram.iter().map(|d| d.stable).collect(),
            cluster: r
                .diagram
                .iter()
                .map(|d| d.cluster.map_or(-1, |c| c as i64))
                .collect(),
            spectrum_hz,
            spectrum: values,
            modes_hz: ssi_rows.clone().map(|r| r.frequency_hz).collect(),
            first_hz: rows
                .iter()
                .find(|r| r.is_first_mode == Some(true))
                .map(|r| r.frequency_hz),
        }
    }
}

/// MAC of the mode's shape to the FDD first singular vector at the nearest bin.
fn mac_at(s: &FddSpectrum, m: &SsiMode) -> f64 {
    let k = ((m.frequency_hz / s.bin_hz).round() as usize).min(s.u1.len() - 1);
    mac(&m.shape, &s.u1[k])
}

/// Σ_{c vertical} |φ_c|² / Σ_c |φ_c|².
fn share(shape: &[realfft::num_complex::Complex64], vertical: &[bool]) -> f64 {
    let total: f64 = shape.iter().map(|z| z.norm_sqr()).sum();
    let v: f64 = shape
        .iter()
        .zip(vertical)
        .filter(|(_, v)| **v)
        .map(|(z, _)| z.norm_sqr())
        .sum();
    v / total
}

/// The FDD peak `pre` lies below SSI's first mode `ssi` by more than their intervals, no SSI
/// mode or harmonic of `result` lies within its own half-power band (2ζf), 2 % or two FDD
/// resolutions of it (the top of a broad mode's Welch peak can lie anywhere in that band), SSI
/// found no line there (poles of |ζ| < ζ_h at [`MIN_LINE_ORDERS`] orders or more: a sinusoid is
/// no missed mode), and it stands above its local background
/// by at least the square of the noise margin (twice the margin in dB: a level noise alone
/// reaches with a probability far below the margin's α): a mode SSI missed (a low mode under
/// strong drift, for instance), not a wiggle.
fn unresolved_below(pre: &PeakEstimate, ssi: &ModalRow, result: &SsiResult) -> bool {
    let half = |r: &ModalRow| match (r.ci_lower_hz, r.ci_upper_hz) {
        (Some(lo), Some(hi)) => 0.5 * (hi - lo),
        _ => 0.0,
    };
    let fdd_half = 0.5 * (pre.ci_hz.1 - pre.ci_hz.0);
    let below = ssi.frequency_hz - pre.frequency_hz > half(ssi) + fdd_half + pre.resolution_hz;
    let near = |f: f64, zeta: f64| {
        let reach = (0.02 * pre.frequency_hz)
            .max(2.0 * pre.resolution_hz)
            .max(2.0 * zeta * f);
        (f - pre.frequency_hz).abs() <= reach
    };
    let line = result
        .line_poles_hz
        .iter()
        .filter(|&&f| near(f, 0.0))
        .count()
        >= MIN_LINE_ORDERS;
    let matched = line
        || result
            .modes
            .iter()
            .any(|m| near(m.frequency_hz, m.damping_ratio));
    below && !matched && pre.background_ratio >= pre.background_ratio_threshold.powi(2)
}

/// A warning when the SSI and FDD first modes differ by more than the sum of their interval
/// half-widths (and half the FDD resolution).
fn disagreement(ssi: &ModalRow, fdd: &ModalRow, warnings: &mut Vec<String>) {
    let half = |r: &ModalRow| match (r.ci_lower_hz, r.ci_upper_hz) {
        (Some(lo), Some(hi)) => 0.5 * (hi - lo),
        _ => 0.0,
    };
    let allowed = half(ssi) + half(fdd) + 0.5 * fdd.resolution_hz.unwrap_or(0.0);
    let d = (ssi.frequency_hz - fdd.frequency_hz).abs();
    if d > allowed {
        warnings.push(format!(
            "SSI ({:.4} Hz) and FDD ({:.4} Hz) disagree by {d:.4} Hz, more than their intervals \
             allow ({allowed:.4} Hz)",
            ssi.frequency_hz, fdd.frequency_hz
        ));
    }
}
