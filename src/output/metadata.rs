//! File metadata (conventions.md §8): required keys, value formatting and the consistency check.

use std::collections::BTreeMap;

use arrow_schema::{DataType, Schema};

use crate::analysis::WelchConfig;
use crate::error::{Error, Result};
use crate::units::unit;

/// The keys every file carries (conventions.md §8.2).
pub const REQUIRED_KEYS: &[&str] = &[
    "crate_name",
    "crate_version",
    "git_commit",
    "file_kind",
    "units_system",
    "scenario_name",
    "scenario_hash",
    "scenario_json",
    "seed",
    "seed_derivation",
    "rng",
    "n_realizations",
    "sign_convention",
];

/// Additional keys of PSD-bearing files (conventions.md §8.3).
pub const PSD_KEYS: &[&str] = &[
    "psd_convention",
    "frequency_unit",
    "frequency_column",
    "quantity",
    "quantity_unit",
    "psd_unit",
    "estimator",
    "scaling",
    "fs_hz",
    "dx_m",
    "n_samples",
    "window",
    "nperseg",
    "noverlap",
    "overlap_fraction",
    "nfft",
    "detrend",
    "average",
    "n_segments",
    "frequency_resolution",
    "bin_spacing",
    "enbw",
    "edof",
    "edof_method",
    "confidence_level",
    "mean_handling",
    "speed_m_s",
    "spectrum_id",
    "spectrum_status",
];

/// File kinds whose files are PSD-bearing.
pub const PSD_BEARING_KINDS: &[&str] = &[
    "psd",
    "csd",
    "frf",
    "coherence",
    "target_psd",
    "fdd",
    "moments",
];

/// Value of a key that does not apply.
pub const NONE: &str = "none";

/// The sign convention string.
pub const SIGN_CONVENTION: &str = "z up; gap = rail - magnet; F>0 up on magnet";

/// Identity of a run: what produced a file.
#[derive(Debug, Clone, PartialEq)]
pub struct RunInfo {
    /// Scenario name (or the command's name for scenario-less commands).
    pub scenario_name: String,
    /// Canonical JSON of the fully resolved set-up.
    pub scenario_json: String,
    /// Base seed, or `None` for deterministic output.
    pub seed: Option<u64>,
    /// Realisations that contributed.
    pub n_realizations: u64,
}

impl RunInfo {
    /// A run from a serialisable resolved set-up.
    pub fn new<T: serde::Serialize>(
        scenario_name: &str,
        resolved: &T,
        seed: Option<u64>,
        n_realizations: u64,
    ) -> Self {
        Self {
            scenario_name: scenario_name.to_string(),
            scenario_json: super::scenario_hash::canonical_json(resolved),
            seed,
            n_realizations,
        }
    }
}

/// The frequency axis of a PSD table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PsdAxis {
    /// Temporal frequency of a time record, `frequency_hz` [Hz].
    PerHz,
    /// Spatial frequency of a profile, `n_cyc_m` [cycle/m].
    PerCycleM,
}

impl PsdAxis {
    /// The frequency unit.
    pub fn unit(self) -> &'static str {
        match self {
            PsdAxis::PerHz => unit::HZ,
            PsdAxis::PerCycleM => unit::CYCLE_PER_M,
        }
    }

    /// The frequency column's name.
    pub fn column(self) -> &'static str {
        match self {
            PsdAxis::PerHz => "frequency_hz",
            PsdAxis::PerCycleM => "n_cyc_m",
        }
    }
}

/// Key/value metadata of one file; values are strings formatted as §8.1 says.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Metadata(BTreeMap<String, String>);

/// Shortest round-trip decimal that Rust `parse` and Python `float()` both read.
pub fn format_f64(v: f64) -> String {
    format!("{v:?}")
}

impl Metadata {
    /// The required keys of §8.2 for a file of `file_kind` produced by `run`.
    pub fn for_run(file_kind: &str, run: &RunInfo) -> Self {
        let mut m = Metadata::default();
        m.set("crate_name", env!("CARGO_PKG_NAME"));
        m.set("crate_version", env!("CARGO_PKG_VERSION"));
        m.set("git_commit", env!("MAGLEV_GIT_COMMIT"));
        m.set("file_kind", file_kind);
        m.set("units_system", "SI");
        m.set("scenario_name", &run.scenario_name);
        m.set(
            "scenario_hash",
            super::scenario_hash::scenario_hash(&run.scenario_json),
        );
        m.set("scenario_json", &run.scenario_json);
        m.set("seed", run.seed.map_or(NONE.to_string(), |s| s.to_string()));
        m.set("seed_derivation", crate::rng::SEED_DERIVATION);
        m.set("rng", crate::rng::RNG_NAME);
        m.set("n_realizations", run.n_realizations.to_string());
        m.set("sign_convention", SIGN_CONVENTION);
        m
    }

    /// Sets a string value.
    pub fn set(&mut self, key: &str, value: impl Into<String>) -> &mut Self {
        self.0.insert(key.to_string(), value.into());
        self
    }

    /// Sets a number, or `"none"`.
    pub fn set_f64(&mut self, key: &str, value: Option<f64>) -> &mut Self {
        self.set(key, value.map_or(NONE.to_string(), format_f64))
    }

    /// Sets an integer, or `"none"`.
    pub fn set_usize(&mut self, key: &str, value: Option<usize>) -> &mut Self {
        self.set(key, value.map_or(NONE.to_string(), |v| v.to_string()))
    }

    /// Sets the convention keys of a one-sided density PSD (conventions.md §4, §8.3): its
    /// frequency axis (unit and column) and the estimator that produced it.
    pub fn set_psd_convention(&mut self, axis: PsdAxis, estimator: &str) -> &mut Self {
        let convention = match axis {
            PsdAxis::PerHz => "one-sided, per Hz",
            PsdAxis::PerCycleM => "one-sided, per cycle/m",
        };
        self.set("psd_convention", convention)
            .set("frequency_unit", axis.unit())
            .set("frequency_column", axis.column())
            .set("estimator", estimator)
            .set("scaling", "density")
    }

    /// Sets the segment shape of a Welch estimate: window, detrending and averaging of `cfg`.
    pub fn set_welch_shape(&mut self, cfg: &WelchConfig) -> &mut Self {
        self.set("window", cfg.window.as_str())
            .set("detrend", cfg.detrend.as_str())
            .set("average", cfg.average.as_str())
    }

    /// Sets the Welch keys of conventions.md §8.3 that every Welch estimate shares: the segment
    /// settings of `cfg`, the record length `n_samples` and its `n_segments`, the resolution
    /// fs/nperseg and the equivalent degrees of freedom ν (`edof_method` = `none` without).
    pub fn set_welch(
        &mut self,
        cfg: &WelchConfig,
        n_samples: usize,
        n_segments: usize,
        resolution_hz: f64,
        edof: Option<f64>,
    ) -> &mut Self {
        self.set_usize("n_samples", Some(n_samples))
            .set_welch_shape(cfg)
            .set_usize("nperseg", Some(cfg.nperseg))
            .set_usize("noverlap", Some(cfg.noverlap))
            .set_usize("nfft", Some(cfg.nfft))
            .set_usize("n_segments", Some(n_segments))
            .set_f64("frequency_resolution", Some(resolution_hz))
            .set_f64("edof", edof)
            .set(
                "edof_method",
                if edof.is_some() {
                    "welch1967_overlap_corrected"
                } else {
                    NONE
                },
            )
    }

    /// Sets `overlap_fraction` = noverlap/nperseg and `bin_spacing` = fs/nfft of a Welch estimate
    /// at sampling rate `fs` (per second or per metre).
    pub fn set_welch_spacing(&mut self, cfg: &WelchConfig, fs: f64) -> &mut Self {
        self.set_f64(
            "overlap_fraction",
            Some(cfg.noverlap as f64 / cfg.nperseg as f64),
        )
        .set_f64("bin_spacing", Some(fs / cfg.nfft as f64))
    }

    /// Fills every PSD key not yet set with `"none"` (they are required in PSD-bearing files).
    pub fn fill_missing_psd_keys(&mut self) -> &mut Self {
        for k in PSD_KEYS {
            self.0
                .entry(k.to_string())
                .or_insert_with(|| NONE.to_string());
        }
        self
    }

    /// A value.
    pub fn get(&self, key: &str) -> Option<&str> {
        self.0.get(key).map(String::as_str)
    }

    /// The map, for the Arrow schema and the Parquet footer.
    pub fn as_map(&self) -> &BTreeMap<String, String> {
        &self.0
    }
}

fn bad(key: &str, msg: String) -> Error {
    Error::Numerical(format!("metadata check failed: {key}: {msg}"))
}

/// Checks the required keys and the consistency rules of conventions.md §8.3 on a schema.
pub fn validate_metadata(schema: &Schema) -> Result<()> {
    let md = schema.metadata();
    let get = |k: &str| {
        md.get(k)
            .map(String::as_str)
            .ok_or_else(|| bad(k, "required key missing".into()))
    };
    for k in REQUIRED_KEYS {
        get(k)?;
    }
    let hash = get("scenario_hash")?;
    if !(hash.len() == 71
        && hash.starts_with("sha256:")
        && hash[7..].chars().all(|c| c.is_ascii_hexdigit()))
    {
        return Err(bad(
            "scenario_hash",
            format!("'{hash}' is not sha256:<64 hex>"),
        ));
    }
    for f in schema.fields() {
        if f.data_type() == &DataType::Float64 && !f.metadata().contains_key("unit") {
            return Err(bad(
                f.name(),
                "a numeric column needs field metadata 'unit'".into(),
            ));
        }
    }
    if !PSD_BEARING_KINDS.contains(&get("file_kind")?) {
        return Ok(());
    }
    for k in PSD_KEYS {
        get(k)?;
    }
    let conv = get("psd_convention")?;
    let funit = get("frequency_unit")?;
    let expected_funit = match conv {
        "one-sided, per Hz" => "Hz",
        "one-sided, per rad/s" | "two-sided, per rad/s" => "rad/s",
        "one-sided, per cycle/m" => "cycle/m",
        "one-sided, per rad/m" | "two-sided, per rad/m" => "rad/m",
        other => {
            return Err(bad(
                "psd_convention",
                format!("'{other}' is not an allowed convention"),
            ));
        }
    };
    if funit != expected_funit {
        return Err(bad(
            "frequency_unit",
            format!("'{funit}' does not match psd_convention '{conv}'"),
        ));
    }
    let qunit = get("quantity_unit")?;
    let punit = get("psd_unit")?;
    if qunit != "per_row" && punit != "per_row" && punit != crate::units::psd_unit(qunit, funit) {
        return Err(bad(
            "psd_unit",
            format!("'{punit}' is not quantity_unit²/frequency_unit"),
        ));
    }
    let num = |k: &str| get(k).map(|v| v.parse::<f64>().ok());
    if let (Some(nov), Some(nper), Some(frac)) =
        (num("noverlap")?, num("nperseg")?, num("overlap_fraction")?)
        && (frac - nov / nper).abs() > 1e-12
    {
        return Err(bad(
            "overlap_fraction",
            format!("{frac} ≠ noverlap/nperseg = {}", nov / nper),
        ));
    }
    if let (Some(nfft), Some(nper)) = (num("nfft")?, num("nperseg")?)
        && nfft < nper
    {
        return Err(bad("nfft", format!("{nfft} < nperseg {nper}")));
    }
    let no_edof = get("average")? == "median" || matches!(get("estimator")?, "analytic" | "target");
    if no_edof != (get("edof")? == NONE) {
        return Err(bad(
            "edof",
            "must be 'none' exactly for median averaging or analytic/target estimators".into(),
        ));
    }
    let fcol = get("frequency_column")?;
    let field = schema
        .field_with_name(fcol)
        .map_err(|_| bad("frequency_column", format!("column '{fcol}' is missing")))?;
    if field.metadata().get("unit").map(String::as_str) != Some(funit) {
        return Err(bad(
            "frequency_column",
            format!("column '{fcol}' must have unit '{funit}'"),
        ));
    }
    Ok(())
}
