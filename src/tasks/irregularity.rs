//! `maglev irregularity`: K realisations of one catalogue spectrum, streamed into one Parquet file.
//!
//! Realisation i of seed S is drawn from its own stream (conventions.md §6); realisations are
//! generated in parallel in chunks and written in index order, so the file is byte-identical for
//! any thread count and memory is bounded by a chunk, not by K × length.

use std::collections::BTreeMap;
use std::path::PathBuf;

use rayon::prelude::*;
use serde::Serialize;

use super::Progress;
use crate::error::Result;
use crate::excitation::{Amplitudes, ProfileGrid, ProfileSynthesizer};
use crate::output::parquet::{ColumnData, ColumnSpec, TableWriter, check_output_path};
use crate::output::{Metadata, RunInfo};
use crate::rng::realization_rng;
use crate::spectra::{Catalogue, WavelengthBand};
use crate::units::unit;

/// A fully resolved irregularity request (what the scenario hash covers).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IrregularityRequest {
    /// Catalogue id or path of the spectrum.
    pub spectrum: String,
    /// Scenario parameters of the spectrum (e.g. `a` of Snyder–Wormley).
    pub spectrum_params: BTreeMap<String, f64>,
    /// Requested profile length, m (the file holds one full period N·Δx ≥ this).
    pub length_m: f64,
    /// Sample spacing, m.
    pub dx_m: f64,
    /// Band.
    pub band: WavelengthBand,
    /// Amplitude method.
    pub amplitudes: Amplitudes,
    /// Whether the band may leave the entry's valid band.
    pub allow_extrapolation: bool,
    /// Base seed (not hashed).
    #[serde(skip)]
    pub seed: u64,
    /// First realisation index (not hashed).
    #[serde(skip)]
    pub first_realization: u64,
    /// Number of realisations (not hashed).
    #[serde(skip)]
    pub realizations: u64,
    /// Output file (not hashed).
    #[serde(skip)]
    pub out: PathBuf,
    /// Overwrite an existing output.
    #[serde(skip)]
    pub force: bool,
}

/// What a run produced.
#[derive(Debug, Clone, PartialEq)]
pub struct IrregularityReport {
    /// Spectrum id.
    pub spectrum_id: String,
    /// Samples per realisation N.
    pub n_samples: usize,
    /// Profile period NΔx, m.
    pub profile_length_m: f64,
    /// Target band variance Σσ_k², m².
    pub target_variance: f64,
    /// Mean over realisations of the sample variance, m².
    pub mean_sample_variance: f64,
}

impl IrregularityReport {
    /// A short human summary.
    pub fn render(&self) -> String {
        format!(
            "{}: N = {} samples per realisation, period {} m; target RMS {:.4} mm, realised RMS {:.4} mm\n",
            self.spectrum_id,
            self.n_samples,
            self.profile_length_m,
            self.target_variance.sqrt() * 1e3,
            self.mean_sample_variance.sqrt() * 1e3
        )
    }
}

/// Realisations generated together before being written (bounds memory).
const CHUNK: usize = 8;

impl IrregularityRequest {
    /// Generates and writes the realisations.
    pub fn run(
        &self,
        catalogue: &Catalogue,
        progress: &dyn Progress,
    ) -> Result<IrregularityReport> {
        check_output_path(&self.out, self.force)?;
        if self.realizations == 0 {
            return Err(crate::Error::invalid(
                "--realizations",
                0,
                "must be at least 1",
            ));
        }
        let last = self.first_realization.checked_add(self.realizations - 1);
        if last.is_none_or(|l| l >= crate::rng::ANALYSIS_STREAM_BASE) {
            return Err(crate::Error::invalid(
                "realization range",
                self.first_realization,
                "must end below 2^63",
            ));
        }
        let spectrum = catalogue.resolve(&self.spectrum, &self.spectrum_params)?;
        let grid = ProfileGrid::new(self.length_m, self.dx_m, 0.0)?;
        let synth = ProfileSynthesizer::new(
            &spectrum,
            &self.band,
            grid,
            self.amplitudes,
            self.allow_extrapolation,
        )?;
        let n = grid.n;
        let run = RunInfo::new(
            &format!("irregularity:{}", spectrum.id()),
            self,
            Some(self.seed),
            self.realizations,
        );
        let mut md = Metadata::for_run("irregularity", &run);
        md.set("spectrum_id", spectrum.id())
            .set("spectrum_status", spectrum.entry.status.as_str())
            .set(
                "spectrum_source",
                spectrum.entry.source.display().to_string(),
            )
            .set("srm_amplitudes", self.amplitudes.as_str())
            .set_f64("band_lambda_min_m", Some(self.band.lambda_min_m))
            .set_f64("band_lambda_max_m", Some(self.band.lambda_max_m))
            .set_f64("profile_length_m", Some(grid.length_m()))
            .set_f64("profile_dx_m", Some(self.dx_m))
            .set_f64("band_variance_m2", Some(synth.variance()))
            .set("allow_extrapolation", self.allow_extrapolation.to_string())
            .set("first_realization", self.first_realization.to_string())
            .set(
                "irregularity_quantity_unit",
                spectrum.entry.quantity_unit.clone(),
            );
        let with_index = self.realizations > 1;
        let value_unit = spectrum.entry.quantity_unit.as_str();
        let mut cols = vec![
            ColumnSpec::f64("x_m", unit::M),
            ColumnSpec::f64("irregularity_m", value_unit),
        ];
        if with_index {
            cols.insert(0, ColumnSpec::i64("realization"));
        }
        let mut writer = TableWriter::create(&self.out, &cols, &md, self.force)?;
        let x: Vec<f64> = (0..n).map(|j| j as f64 * self.dx_m).collect();
        progress.start(self.realizations);
        let mut variance_sum = 0.0;
        let indices: Vec<u64> =
            (self.first_realization..self.first_realization + self.realizations).collect();
        for chunk in indices.chunks(CHUNK) {
            let profiles: Vec<Vec<f64>> = chunk
                .par_iter()
                .map_init(
                    || synth.clone(),
                    |s, &i| -> Result<Vec<f64>> {
                        let mut v = vec![0.0; n];
                        s.generate_into(&mut realization_rng(self.seed, i)?, &mut v, None);
                        progress.advance(1);
                        Ok(v)
                    },
                )
                .collect::<Result<_>>()?;
            for (&i, v) in chunk.iter().zip(profiles) {
                variance_sum += v.iter().map(|r| r * r).sum::<f64>() / n as f64;
                let mut batch = vec![ColumnData::F64(x.clone()), ColumnData::F64(v)];
                if with_index {
                    batch.insert(0, ColumnData::I64(vec![i as i64; n]));
                }
                writer.write(batch)?;
            }
        }
        writer.finish()?;
        progress.finish();
        Ok(IrregularityReport {
            spectrum_id: spectrum.id().to_string(),
            n_samples: n,
            profile_length_m: grid.length_m(),
            target_variance: synth.variance(),
            mean_sample_variance: variance_sum / self.realizations as f64,
        })
    }
}
