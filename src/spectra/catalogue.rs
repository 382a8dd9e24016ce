//! The spectrum catalogue: TOML data files (spectra.md §2), bundled and user-supplied.
//!
//! The files of the repository's `spectra/` folder are embedded in the binary, so the tool works
//! from any directory. A user adds spectra by dropping a file into a folder given by
//! `--spectra-dir` (or `MAGLEV_SPECTRA_DIR`, or `./spectra` when it exists): a file with the
//! name of a bundled file replaces it, any other file adds its entries. A path may also be given
//! wherever an id is accepted.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::Spectrum;
use super::form::{self, Form, ParamValues, Variable};
use crate::error::{Error, Result};

/// The bundled catalogue files, as (file name, contents).
pub const BUNDLED: &[(&str, &str)] = &[
    (
        "german_high_speed.toml",
        include_str!("../../spectra/german_high_speed.toml"),
    ),
    (
        "fra_omega.toml",
        include_str!("../../spectra/fra_omega.toml"),
    ),
    (
        "fra_fryba.toml",
        include_str!("../../spectra/fra_fryba.toml"),
    ),
    (
        "tbt_3352_2014.toml",
        include_str!("../../spectra/tbt_3352_2014.toml"),
    ),
    (
        "china_trunk_7param.toml",
        include_str!("../../spectra/china_trunk_7param.toml"),
    ),
    ("iso_8608.toml", include_str!("../../spectra/iso_8608.toml")),
    (
        "snyder_wormley.toml",
        include_str!("../../spectra/snyder_wormley.toml"),
    ),
];

/// Environment variable naming a folder of extra or replacement spectrum files.
pub const SPECTRA_DIR_ENV: &str = "MAGLEV_SPECTRA_DIR";

/// The catalogue status flag (spectra.md §1 rule 5).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// Same formula and coefficients found in public code (named in `status_note`).
    VerifiedInPublicImplementation,
    /// From secondary literature; a maintainer with the standard must confirm it.
    LiteratureValue,
}

impl Status {
    const VERIFIED: &'static str = "verified in a public implementation";
    const LITERATURE: &'static str = "literature value, verify against the standard";

    /// The flag as written in data files and output metadata.
    pub fn as_str(self) -> &'static str {
        match self {
            Status::VerifiedInPublicImplementation => Self::VERIFIED,
            Status::LiteratureValue => Self::LITERATURE,
        }
    }

    fn parse(s: &str) -> Option<Self> {
        match s {
            Self::VERIFIED => Some(Status::VerifiedInPublicImplementation),
            Self::LITERATURE => Some(Status::LiteratureValue),
            _ => None,
        }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFile {
    schema_version: u32,
    family: String,
    spectrum: Vec<RawEntry>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawEntry {
    id: String,
    form: String,
    component: String,
    level: String,
    variable: String,
    sided: String,
    psd_unit: String,
    quantity_unit: String,
    lambda_min_m: f64,
    lambda_max_m: f64,
    extrapolation_lambda_max_m: Option<f64>,
    status: String,
    status_note: String,
    reference: String,
    #[serde(default)]
    scenario_params: Vec<String>,
    #[serde(default)]
    params: BTreeMap<String, RawParam>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawParam {
    value: Option<f64>,
    values: Option<Vec<f64>>,
    unit: String,
}

/// One catalogue entry as read from its file, checked against its form's signature.
#[derive(Debug, Clone, PartialEq)]
pub struct CatalogueEntry {
    /// Unique id, used in scenarios and metadata.
    pub id: String,
    /// Family (file-level `family`).
    pub family: String,
    /// Name of the closed form (spectra.md §2.2).
    pub form_name: String,
    /// vertical | alignment | cross_level | gauge
    pub component: String,
    /// Class or level label as printed by the source.
    pub level: String,
    /// Variable of the printed formula.
    pub variable: Variable,
    /// Unit of the printed value.
    pub psd_unit: String,
    /// Unit of the irregularity itself (`m`, or `rad` for a cross-level angle).
    pub quantity_unit: String,
    /// Valid band, shortest wavelength, m.
    pub lambda_min_m: f64,
    /// Valid band, longest wavelength, m.
    pub lambda_max_m: f64,
    /// Longest wavelength allowed with `allow_extrapolation`, m (unbounded when absent).
    pub extrapolation_lambda_max_m: Option<f64>,
    /// Status flag.
    pub status: Status,
    /// Where the status comes from.
    pub status_note: String,
    /// Bibliographic reference.
    pub reference: String,
    /// Parameters that the scenario (or CLI `--param`) must supply.
    pub scenario_params: Vec<String>,
    /// Parameters from the file, printed units.
    pub params: ParamValues,
    /// The file it came from (`bundled:NAME` for embedded files).
    pub source: PathBuf,
}

impl CatalogueEntry {
    /// The evaluable spectrum, with `supplied` holding exactly the entry's `scenario_params`.
    pub fn instantiate(&self, supplied: &BTreeMap<String, f64>) -> Result<Spectrum> {
        let mut params = self.params.clone();
        for name in &self.scenario_params {
            let v = supplied.get(name).ok_or_else(|| {
                Error::invalid(
                    format!("parameter '{name}' of spectrum '{}'", self.id),
                    "missing",
                    "this spectrum takes it from the scenario (or --param NAME=VALUE)",
                )
            })?;
            if !(v.is_finite() && *v > 0.0) {
                return Err(Error::invalid(
                    format!("parameter '{name}' of spectrum '{}'", self.id),
                    v,
                    "must be finite and positive",
                ));
            }
            params.insert(name.clone(), vec![*v]);
        }
        if let Some(extra) = supplied.keys().find(|k| !self.scenario_params.contains(k)) {
            return Err(Error::invalid(
                format!("parameter '{extra}'"),
                supplied[extra],
                format!(
                    "spectrum '{}' takes {} from the scenario",
                    self.id,
                    if self.scenario_params.is_empty() {
                        "no parameters".into()
                    } else {
                        self.scenario_params.join(", ")
                    }
                ),
            ));
        }
        let form = Form::build(&self.form_name, &params)
            .map_err(|m| Error::bad_file(&self.source, self.key("params"), m))?;
        let value_scale = length_squared_factor(&self.psd_unit).expect("psd_unit checked at load");
        Ok(Spectrum {
            entry: self.clone(),
            form,
            value_scale,
        })
    }

    fn key(&self, field: &str) -> String {
        format!("spectrum '{}': {field}", self.id)
    }
}

/// SI factor of the length² prefix of a printed density unit.
fn length_squared_factor(psd_unit: &str) -> Option<f64> {
    let prefix = psd_unit.split('/').next()?;
    match prefix {
        "m^2" | "rad^2" => Some(1.0),
        "cm^2" => Some(1e-4),
        "mm^2" => Some(1e-6),
        _ => None,
    }
}

const COMPONENTS: &[&str] = &["vertical", "alignment", "cross_level", "gauge"];

fn check_entry(raw: RawEntry, family: &str, path: &Path) -> Result<CatalogueEntry> {
    let id = raw.id.clone();
    let key = |f: &str| format!("spectrum '{id}': {f}");
    let bad = |f: &str, m: String| Error::bad_file(path, key(f), m);
    if id.is_empty()
        || !id
            .chars()
            .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
    {
        return Err(bad(
            "id",
            "ids are lowercase ASCII letters, digits and '_'".into(),
        ));
    }
    let sig = form::signature(&raw.form).ok_or_else(|| {
        bad(
            "form",
            format!(
                "unknown form '{}'; expected one of {}",
                raw.form,
                form::FORM_NAMES.join(", ")
            ),
        )
    })?;
    if !COMPONENTS.contains(&raw.component.as_str()) {
        return Err(bad(
            "component",
            format!(
                "'{}' is not one of {}",
                raw.component,
                COMPONENTS.join(", ")
            ),
        ));
    }
    if raw.variable != sig.variable.unit() {
        return Err(bad(
            "variable",
            format!(
                "form '{}' is printed in '{}', found '{}'",
                raw.form,
                sig.variable.unit(),
                raw.variable
            ),
        ));
    }
    if raw.sided != "one" {
        return Err(bad(
            "sided",
            format!(
                "only one-sided catalogue spectra are supported, found '{}'",
                raw.sided
            ),
        ));
    }
    if raw.psd_unit != sig.psd_unit {
        return Err(bad(
            "psd_unit",
            format!(
                "form '{}' has value unit '{}', found '{}'",
                raw.form, sig.psd_unit, raw.psd_unit
            ),
        ));
    }
    if raw.quantity_unit != sig.quantity_unit {
        return Err(bad(
            "quantity_unit",
            format!(
                "form '{}' describes a quantity in '{}', found '{}'",
                raw.form, sig.quantity_unit, raw.quantity_unit
            ),
        ));
    }
    if !(raw.lambda_min_m > 0.0
        && raw.lambda_max_m > raw.lambda_min_m
        && raw.lambda_max_m.is_finite())
    {
        return Err(bad(
            "lambda_min_m",
            format!(
                "the valid band must satisfy 0 < lambda_min_m < lambda_max_m < inf, found {} .. {}",
                raw.lambda_min_m, raw.lambda_max_m
            ),
        ));
    }
    if let Some(x) = raw
        .extrapolation_lambda_max_m
        .filter(|&x| !(x >= raw.lambda_max_m && x.is_finite()))
    {
        return Err(bad(
            "extrapolation_lambda_max_m",
            format!(
                "must be finite and ≥ lambda_max_m = {}, found {x}",
                raw.lambda_max_m
            ),
        ));
    }
    let status = Status::parse(&raw.status).ok_or_else(|| {
        bad(
            "status",
            format!(
                "'{}' is not one of '{}', '{}'",
                raw.status,
                Status::VERIFIED,
                Status::LITERATURE
            ),
        )
    })?;
    let mut params = ParamValues::new();
    for &(name, unit, is_list) in sig.params {
        let from_scenario = raw.scenario_params.iter().any(|p| p == name);
        match raw.params.get(name) {
            None if from_scenario => {}
            None => {
                return Err(bad(
                    &format!("params.{name}"),
                    format!("missing; form '{}' needs it in '{unit}'", raw.form),
                ));
            }
            Some(_) if from_scenario => {
                return Err(bad(
                    &format!("params.{name}"),
                    "is listed in scenario_params and must not have a value here".into(),
                ));
            }
            Some(p) => {
                if p.unit != unit {
                    return Err(bad(
                        &format!("params.{name}.unit"),
                        format!("expected '{unit}', found '{}'", p.unit),
                    ));
                }
                let values = match (is_list, &p.value, &p.values) {
                    (false, Some(v), None) => vec![*v],
                    (true, None, Some(vs)) => vs.clone(),
                    (false, _, _) => {
                        return Err(bad(
                            &format!("params.{name}"),
                            "expected one number: { value = …, unit = … }".into(),
                        ));
                    }
                    (true, _, _) => {
                        return Err(bad(
                            &format!("params.{name}"),
                            "expected a list: { values = [...], unit = … }".into(),
                        ));
                    }
                };
                if let Some(v) = values.iter().find(|v| !v.is_finite()) {
                    return Err(bad(
                        &format!("params.{name}"),
                        format!("non-finite value {v}"),
                    ));
                }
                if form::param_must_be_positive(&raw.form, name)
                    && let Some(v) = values.iter().find(|v| **v <= 0.0)
                {
                    return Err(bad(
                        &format!("params.{name}"),
                        format!(
                            "= {}: must be > 0 (in '{unit}'); form '{}' needs a positive {name}",
                            crate::error::tidy_f64(*v),
                            raw.form
                        ),
                    ));
                }
                params.insert(name.to_string(), values);
            }
        }
    }
    if let Some(extra) = raw
        .params
        .keys()
        .find(|k| !sig.params.iter().any(|p| p.0 == k.as_str()))
    {
        let names: Vec<&str> = sig.params.iter().map(|p| p.0).collect();
        return Err(bad(
            &format!("params.{extra}"),
            format!("form '{}' takes only {}", raw.form, names.join(", ")),
        ));
    }
    if let Some(p) = raw
        .scenario_params
        .iter()
        .find(|p| !sig.params.iter().any(|s| s.0 == p.as_str()))
    {
        return Err(bad(
            "scenario_params",
            format!("'{p}' is not a parameter of form '{}'", raw.form),
        ));
    }
    let entry = CatalogueEntry {
        id: id.clone(),
        family: family.to_string(),
        form_name: raw.form,
        component: raw.component,
        level: raw.level,
        variable: sig.variable,
        psd_unit: raw.psd_unit,
        quantity_unit: raw.quantity_unit,
        lambda_min_m: raw.lambda_min_m,
        lambda_max_m: raw.lambda_max_m,
        extrapolation_lambda_max_m: raw.extrapolation_lambda_max_m,
        status,
        status_note: raw.status_note,
        reference: raw.reference,
        scenario_params: raw.scenario_params,
        params,
        source: path.to_path_buf(),
    };
    // Validates list arities etc. for entries that need no scenario parameter.
    if entry.scenario_params.is_empty() {
        Form::build(&entry.form_name, &entry.params).map_err(|m| bad("params", m))?;
    }
    Ok(entry)
}

/// Parses one catalogue file's text; `path` names it in error messages.
pub fn parse_file(text: &str, path: &Path) -> Result<Vec<CatalogueEntry>> {
    let raw: RawFile = toml::from_str(text)
        .map_err(|e| Error::bad_file(path, "-", e.to_string().trim_end().to_string()))?;
    if raw.schema_version != 1 {
        return Err(Error::bad_file(
            path,
            "schema_version",
            format!("expected 1, found {}", raw.schema_version),
        ));
    }
    raw.spectrum
        .into_iter()
        .map(|e| check_entry(e, &raw.family, path))
        .collect()
}

/// The set of available spectra.
#[derive(Debug, Clone, Default)]
pub struct Catalogue {
    entries: Vec<CatalogueEntry>,
}

impl Catalogue {
    /// Only the bundled files.
    pub fn bundled() -> Result<Self> {
        Self::from_files(
            BUNDLED
                .iter()
                .map(|(n, t)| (PathBuf::from(format!("bundled:spectra/{n}")), t.to_string())),
        )
    }

    /// The bundled files, with the `*.toml` files of `dir` replacing (same file name) or adding to them.
    pub fn with_dir(dir: &Path) -> Result<Self> {
        let mut files: BTreeMap<String, (PathBuf, String)> = BUNDLED
            .iter()
            .map(|(n, t)| {
                (
                    n.to_string(),
                    (PathBuf::from(format!("bundled:spectra/{n}")), t.to_string()),
                )
            })
            .collect();
        let listing = std::fs::read_dir(dir).map_err(|e| Error::io(dir, e))?;
        for item in listing {
            let path = item.map_err(|e| Error::io(dir, e))?.path();
            if path.extension().is_some_and(|x| x == "toml") {
                let text = std::fs::read_to_string(&path).map_err(|e| Error::io(&path, e))?;
                let name = path
                    .file_name()
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or_default();
                files.insert(name, (path, text));
            }
        }
        Self::from_files(files.into_values())
    }

    /// The catalogue a command uses: bundled, plus `dir`, else `$MAGLEV_SPECTRA_DIR`, else
    /// `./spectra` if it exists.
    pub fn discover(dir: Option<&Path>) -> Result<Self> {
        match Self::discovered_dir(dir) {
            Some(d) => Self::with_dir(&d),
            None => Self::bundled(),
        }
    }

    /// The folder [`Catalogue::discover`] adds to the bundled files, if any.
    pub fn discovered_dir(dir: Option<&Path>) -> Option<PathBuf> {
        let env_dir = std::env::var_os(SPECTRA_DIR_ENV).map(PathBuf::from);
        let local = Path::new("spectra");
        dir.map(Path::to_path_buf)
            .or(env_dir)
            .or_else(|| local.is_dir().then(|| local.to_path_buf()))
    }

    fn from_files(files: impl IntoIterator<Item = (PathBuf, String)>) -> Result<Self> {
        let mut cat = Catalogue::default();
        for (path, text) in files {
            for e in parse_file(&text, &path)? {
                cat.add(e)?;
            }
        }
        Ok(cat)
    }

    fn add(&mut self, e: CatalogueEntry) -> Result<()> {
        if let Some(old) = self.entries.iter().find(|o| o.id == e.id) {
            return Err(Error::bad_file(
                &e.source,
                format!("spectrum '{}': id", e.id),
                format!("duplicate id, already defined in {}", old.source.display()),
            ));
        }
        self.entries.push(e);
        Ok(())
    }

    /// All entries, in file order.
    pub fn entries(&self) -> &[CatalogueEntry] {
        &self.entries
    }

    /// The entry `id`; the error lists the available ids.
    pub fn entry(&self, id: &str) -> Result<&CatalogueEntry> {
        self.entries
            .iter()
            .find(|e| e.id == id)
            .ok_or_else(|| Error::Unknown {
                kind: "spectrum".into(),
                name: id.into(),
                available: self
                    .entries
                    .iter()
                    .map(|e| e.id.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
            })
    }

    /// Resolves `id_or_path`: a catalogue id, or a path to a TOML file (its single entry, or
    /// `FILE.toml#ID` for one of several), then instantiates it with `params`.
    pub fn resolve(&self, id_or_path: &str, params: &BTreeMap<String, f64>) -> Result<Spectrum> {
        let (file, id) = match id_or_path.split_once('#') {
            Some((f, i)) => (f, Some(i)),
            None => (id_or_path, None),
        };
        if !file.ends_with(".toml") {
            return self.entry(id_or_path)?.instantiate(params);
        }
        let path = Path::new(file);
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        let entries = parse_file(&text, path)?;
        let pick = match id {
            Some(id) => entries.iter().find(|e| e.id == id),
            None if entries.len() == 1 => entries.first(),
            None => None,
        };
        let names = entries
            .iter()
            .map(|e| e.id.as_str())
            .collect::<Vec<_>>()
            .join(", ");
        pick.ok_or_else(|| Error::Unknown {
            kind: format!("spectrum in {file} (use FILE.toml#ID)"),
            name: id.unwrap_or("").into(),
            available: names,
        })?
        .instantiate(params)
    }
}
