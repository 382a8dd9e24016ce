//! `maglev frequency --method auto|ssi` (methods.md §1): SSI-cov with automated stabilisation,
//! its defaults from an FDD pre-scan, the first (vertical) physical mode, the cross-check with
//! FDD and the stabilisation diagram.
//!
//! - FDD (ANPSD for one channel) on the record gives f_c, the first-peak estimate the SSI
//!   defaults start from ([`crate::analysis::modal::ssi::defaults`]), and the shapes u1(f) the
//!   SSI modes are compared with (`mac_to_fdd`).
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
use crate::tasks::frequency::{Channels, FrequencyMethod, FrequencyRequest, few_cycles};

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
            Ok((e, s)) => (Some(e), s),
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
        let settings = plan(
            rec.fs,
            n,
            channels.len(),
            pre_est.as_ref().map(|e| e.frequency_hz),
            user,
            self.ssi.criteria,
            self.ssi.harmonic_damping,
            (self.n_bootstrap, self.confidence_level, self.seed),
            warnings,
        );
        let result = identify_ssi(&channels, rec.fs, &settings)?;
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
        let first = rows
            .iter()
            .position(|r| r.vertical_share.is_none_or(|s| s >= VERTICAL_SHARE));
        if let Some(i) = first {
            rows[i].is_first_mode = Some(true);
            few_cycles(rows[i].frequency_hz, rec, warnings);
        } else if !rows.is_empty() {
            warnings.push(format!(
                "no identified mode has ≥ {VERTICAL_SHARE} of its shape on --vertical-columns {}",
                self.ssi.vertical_columns.join(",")
            ));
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
            fdd.is_first_mode = Some(first.is_none());
            if first.is_none() {
                warnings.push(
                    "SSI found no stable physical mode: the FDD (peak) estimate is reported".into(),
                );
            }
            if let Some(i) = first {
                disagreement(&rows[i], &fdd, warnings);
            }
            rows.push(fdd);
        }
        if rows.iter().all(|r| r.is_first_mode != Some(true)) {
            return Err(Error::invalid(
                "--method",
                "ssi",
                format!(
                    "found no stable physical mode in {:.4}–{:.4} Hz (widen --band, raise \
                     --max-order, relax the stability thresholds, or use --method auto|fdd)",
                    settings.band.f_min_hz, settings.band.f_max_hz
                ),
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
