//! `maglev spectra`: the catalogue as a table.

use std::collections::BTreeMap;

use crate::spectra::{Catalogue, Status, WavelengthBand};

/// One row of the catalogue listing.
#[derive(Debug, Clone, PartialEq)]
pub struct SpectrumRow {
    /// Entry id.
    pub id: String,
    /// Form name.
    pub form: String,
    /// Valid band, m.
    pub band_m: (f64, f64),
    /// Status flag.
    pub status: Status,
    /// RMS over the valid band (m, or rad for angles); `None` if the entry needs scenario parameters.
    pub rms: Option<f64>,
    /// Unit of the RMS.
    pub quantity_unit: String,
    /// Scenario parameters the entry needs.
    pub scenario_params: Vec<String>,
}

/// The rows of the catalogue, in file order.
pub fn rows(catalogue: &Catalogue) -> Vec<SpectrumRow> {
    catalogue
        .entries()
        .iter()
        .map(|e| {
            let rms = e.instantiate(&BTreeMap::new()).ok().and_then(|s| {
                WavelengthBand::new(e.lambda_min_m, e.lambda_max_m)
                    .ok()
                    .map(|b| s.band_variance(&b).sqrt())
            });
            SpectrumRow {
                id: e.id.clone(),
                form: e.form_name.clone(),
                band_m: (e.lambda_min_m, e.lambda_max_m),
                status: e.status,
                rms,
                quantity_unit: e.quantity_unit.clone(),
                scenario_params: e.scenario_params.clone(),
            }
        })
        .collect()
}

/// The listing as text: one line per entry, RMS in mm (or mrad).
pub fn render(rows: &[SpectrumRow]) -> String {
    let mut out = format!(
        "{:<28} {:<20} {:>16}  {:<10} {:>14}\n",
        "id", "form", "valid band [m]", "status", "RMS over band"
    );
    for r in rows {
        let status = match r.status {
            Status::VerifiedInPublicImplementation => "verified",
            Status::LiteratureValue => "literature",
        };
        let rms = match (r.rms, r.quantity_unit.as_str()) {
            (Some(v), "rad") => format!("{:.4} mrad", v * 1e3),
            (Some(v), _) => format!("{:.4} mm", v * 1e3),
            (None, _) => format!("needs {}", r.scenario_params.join(",")),
        };
        let band = format!("{:.4}-{:.4}", r.band_m.0, r.band_m.1);
        out += &format!(
            "{:<28} {:<20} {:>16}  {:<10} {:>14}\n",
            r.id, r.form, band, status, rms
        );
    }
    out += "status: verified = same formula and coefficients found in a public implementation (not a check \
            against the standard); literature = secondary literature, verify against the standard.\n";
    out
}
