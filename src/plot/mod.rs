//! Plots of the tool's outputs (PNG or SVG), chosen by the file's `file_kind`.
//!
//! Text is rendered with the embedded DejaVu Sans (ab_glyph), so images are identical on every
//! machine. Each kind gets the view an engineer reads first: PSDs log–log with their confidence
//! band; exceedance probability against the physical level with Monte Carlo, Gaussian and GEV
//! estimates; ride comfort with the Sperling and ISO 2631 reference levels; eigenvalues against
//! speed with the critical speeds marked; one panel per unit for time series; anything else as
//! its first numeric column against the other numeric columns. Tables are read by column name,
//! so added columns do not matter. Labels are words with units, never column names.

mod curved;
mod draw;
mod model;
pub mod pem;
mod rare;
mod run_tables;
pub mod stabilisation;
mod sweep;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use arrow_array::cast::AsArray;
use arrow_array::types::{Float64Type, Int64Type};
use arrow_array::{Array, RecordBatch};
use arrow_schema::DataType;

pub use draw::{Dash, Figure, Marker, Scale, Series, Style};

use crate::error::{Error, Result};
use crate::output::{file_metadata, open_parquet};

/// A table read back for plotting: numeric and text columns, units, and file metadata.
struct Table {
    metadata: BTreeMap<String, String>,
    numeric: BTreeMap<String, Vec<f64>>,
    text: BTreeMap<String, Vec<String>>,
    order: Vec<String>,
    units: BTreeMap<String, String>,
    rows: usize,
}

fn read_table(path: &Path) -> Result<Table> {
    let perr = |e: &dyn std::fmt::Display| Error::Parquet {
        path: path.into(),
        message: e.to_string(),
    };
    let builder = open_parquet(path)?;
    let schema = builder.schema().clone();
    let metadata = file_metadata(&schema);
    let reader = builder.build().map_err(|e| perr(&e))?;
    let mut t = Table {
        metadata,
        numeric: BTreeMap::new(),
        text: BTreeMap::new(),
        order: Vec::new(),
        units: BTreeMap::new(),
        rows: 0,
    };
    for f in schema.fields() {
        t.order.push(f.name().clone());
        if let Some(u) = f.metadata().get("unit") {
            t.units.insert(f.name().clone(), u.clone());
        }
    }
    for batch in reader {
        let batch: RecordBatch = batch.map_err(|e| perr(&e))?;
        t.rows += batch.num_rows();
        for (f, a) in schema.fields().iter().zip(batch.columns()) {
            match a.data_type() {
                DataType::Float64 => {
                    let p = a.as_primitive::<Float64Type>();
                    let col = t.numeric.entry(f.name().clone()).or_default();
                    col.extend(
                        (0..p.len()).map(|i| if p.is_null(i) { f64::NAN } else { p.value(i) }),
                    );
                }
                DataType::Int64 => {
                    let p = a.as_primitive::<Int64Type>();
                    let col = t.numeric.entry(f.name().clone()).or_default();
                    col.extend((0..p.len()).map(|i| {
                        if p.is_null(i) {
                            f64::NAN
                        } else {
                            p.value(i) as f64
                        }
                    }));
                }
                DataType::Utf8 => {
                    let s = a.as_string::<i32>();
                    t.text
                        .entry(f.name().clone())
                        .or_default()
                        .extend((0..s.len()).map(|i| s.value(i).to_string()));
                }
                _ => {}
            }
        }
    }
    Ok(t)
}

/// Row indices grouped by the values of the label columns present (e.g. `channel`, `speed_km_h`,
/// `realization`), in order of first appearance.
fn groups(t: &Table, labels: &[&str]) -> Vec<(String, Vec<usize>)> {
    groups_of(t, &(0..t.rows).collect::<Vec<_>>(), labels)
}

/// [`groups`] restricted to `rows`.
fn groups_of(t: &Table, rows: &[usize], labels: &[&str]) -> Vec<(String, Vec<usize>)> {
    let mut out: Vec<(String, Vec<usize>)> = Vec::new();
    for &i in rows {
        let key: Vec<String> = labels
            .iter()
            .filter_map(|l| {
                t.text
                    .get(*l)
                    .map(|v| v[i].clone())
                    .or_else(|| t.numeric.get(*l).map(|v| value_label(t, l, v[i])))
            })
            .collect();
        let key = key.join(", ");
        match out.iter_mut().find(|(k, _)| *k == key) {
            Some((_, rows)) => rows.push(i),
            None => out.push((key, vec![i])),
        }
    }
    out
}

/// A number as a legend label: at most 6 significant digits (60.00000000000001 → 60).
fn round_label(v: f64) -> String {
    let s = format!("{:.6}", v);
    let s = s.trim_end_matches('0').trim_end_matches('.');
    s.to_string()
}

/// A label value in words: "speed 80 km/h", "realization 3", "ensemble" (a null or −1
/// realisation), "span 2".
fn value_label(t: &Table, column: &str, v: f64) -> String {
    match column {
        "realization" if v.is_nan() || v < 0.0 => "ensemble".into(),
        _ => match t.units.get(column).map(String::as_str) {
            Some("1") | Some("per_row") | None => format!("{} {}", words(column), round_label(v)),
            Some(u) => format!("{} {} {u}", words(column), round_label(v)),
        },
    }
}

/// Unit suffixes of column names (conventions.md §1.3), longest first.
const UNIT_SUFFIXES: [&str; 13] = [
    "_km_h", "_m_s2", "_rad_s", "_m_s", "_cyc_m", "_hz", "_deg", "_kg", "_m", "_s", "_n", "_a",
    "_v",
];

/// A column name in words, without its unit suffix: `frequency_hz` → "frequency",
/// `span3_mid_disp_m` → "span3 mid disp".
fn words(column: &str) -> String {
    match column {
        "frequency_hz" => "frequency".into(),
        "n_cyc_m" => "spatial frequency".into(),
        "t_s" => "time".into(),
        "x_m" => "position along the guideway".into(),
        "psd" => "PSD".into(),
        "re" => "Re λ".into(),
        "im" => "Im λ".into(),
        _ => {
            let stem = UNIT_SUFFIXES
                .iter()
                .find_map(|s| column.strip_suffix(s).filter(|r| !r.is_empty()))
                .unwrap_or(column);
            stem.replace('_', " ")
        }
    }
}

/// A column as an axis label: its name in words and its unit, "frequency [Hz]".
fn label(t: &Table, column: &str) -> String {
    match t.units.get(column).map(String::as_str) {
        Some("1") | Some("per_row") | None => words(column),
        Some(u) => format!("{} [{u}]", words(column)),
    }
}

/// The rows of `rows` whose `realization` is the ensemble (null or −1), or all rows when the
/// table has no realisation column.
fn ensemble_rows(t: &Table, rows: &[usize]) -> Vec<usize> {
    match t.numeric.get("realization") {
        None => rows.to_vec(),
        Some(r) => rows
            .iter()
            .copied()
            .filter(|&i| r[i].is_nan() || r[i] < 0.0)
            .collect(),
    }
}

fn pick(v: &[f64], rows: &[usize]) -> Vec<f64> {
    rows.iter().map(|&i| v[i]).collect()
}

/// The default output path: the input with the extension `png`.
pub fn default_output(input: &Path) -> PathBuf {
    input.with_extension("png")
}

/// Image formats `maglev plot` writes.
pub const SUPPORTED_EXTENSIONS: [&str; 2] = ["png", "svg"];

/// Options of `maglev plot` beyond the input and output.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PlotOptions {
    /// Channels of a time series to draw (all when `None`).
    pub channels: Option<Vec<String>>,
}

/// Plots `input` (a Parquet file written by this tool) to `out` (`.png` or `.svg`).
pub fn plot_file(input: &Path, out: &Path) -> Result<()> {
    plot_file_with(input, out, &PlotOptions::default())
}

/// Checks a picture path before any work: a supported extension (the format follows it), an
/// existing folder, and no existing file unless `force`.
pub fn check_output(out: &Path, force: bool) -> Result<()> {
    check_extension(out)?;
    crate::output::parquet::check_output_path(out, force)
}

/// Refuses (exit 2) an extension other than [`SUPPORTED_EXTENSIONS`].
fn check_extension(out: &Path) -> Result<()> {
    let ext = out
        .extension()
        .map(|e| e.to_string_lossy().to_lowercase())
        .unwrap_or_default();
    if SUPPORTED_EXTENSIONS.contains(&ext.as_str()) {
        return Ok(());
    }
    Err(Error::invalid(
        "--out",
        out.display(),
        format!(
            "the image format is chosen by the extension; supported: {}",
            SUPPORTED_EXTENSIONS.map(|e| format!(".{e}")).join(", ")
        ),
    ))
}

/// [`plot_file`] with options. An output extension other than `.png`/`.svg` is refused (exit 2)
/// before anything is read.
pub fn plot_file_with(input: &Path, out: &Path, options: &PlotOptions) -> Result<()> {
    check_extension(out)?;
    let t = read_table(input)?;
    let kind = t.metadata.get("file_kind").cloned().unwrap_or_default();
    let title = format!(
        "{} — {}",
        t.metadata.get("scenario_name").cloned().unwrap_or_default(),
        kind.replace('_', " ")
    );
    let figures = match kind.as_str() {
        "psd" | "target_psd" => psd_figures(&t, &title)?,
        "sweep" => sweep::sweep_figures(&t)?,
        "rare" => rare::figures(&t)?,
        "exceedance" => run_tables::exceedance_figures(&t)?,
        "maxima" => run_tables::maxima_figures(&t)?,
        "comfort" => run_tables::comfort_figures(&t)?,
        "summary" => run_tables::summary_figures(&t)?,
        "eigenvalues" => curved::eigenvalue_figures(&t, input)?,
        "critical_speeds" => curved::critical_speed_figures(&t)?,
        "covariance" => curved::covariance_figures(&t)?,
        "modes" => model::modes_figures(&t)?,
        "pem_sigma" | "pem_sigma_mc" => pem::sigma_figures(&t, None)?,
        "evolutionary_psd" => return draw::render_panels(&pem::epsd_maps(&t)?, out),
        "modal" if t.metadata.contains_key(stabilisation::METADATA_KEY) => {
            let d = stabilisation::from_metadata(&t.metadata, input).expect("key present")?;
            return stabilisation::render(&d, out);
        }
        "modal" => model::modal_figures(&t)?,
        "time_series" => model::time_series_figures(&t, options)?,
        "irregularity" => vec![xy_figure(
            &t,
            title,
            "x_m",
            &["irregularity_m"],
            &["realization"],
            2,
        )?],
        "run_state" => {
            return Err(Error::invalid(
                "plot input",
                input.display(),
                "state.parquet holds the sums `maglev merge` needs; plot psd, maxima, exceedance, \
                 summary or comfort.parquet instead",
            ));
        }
        _ => vec![generic_figure(&t, input, title)?],
    };
    if figures.is_empty() {
        return Err(Error::invalid(
            "plot input",
            input.display(),
            "the table has no rows to plot",
        ));
    }
    draw::render_grid(&figures, out)
}

/// Any other table: its first numeric column against the others (at most 6), per channel.
fn generic_figure(t: &Table, input: &Path, title: String) -> Result<Figure> {
    let x = t
        .order
        .iter()
        .find(|c| t.numeric.contains_key(*c))
        .cloned()
        .ok_or_else(|| {
            Error::invalid(
                "plot input",
                input.display(),
                "the file has no numeric column to plot",
            )
        })?;
    let ys: Vec<&str> = t
        .order
        .iter()
        .filter(|c| **c != x && t.numeric.contains_key(*c))
        .map(String::as_str)
        .take(6)
        .collect();
    xy_figure(t, title, &x, &ys, &["channel"], 6)
}

/// One log–log panel per channel (quantities differ in unit), a line per speed or realisation.
fn psd_figures(t: &Table, title: &str) -> Result<Vec<Figure>> {
    let fcol = t
        .metadata
        .get("frequency_column")
        .cloned()
        .unwrap_or_else(|| "frequency_hz".into());
    let f = t.numeric.get(&fcol).ok_or_else(|| {
        Error::invalid("plot input", &fcol, "the PSD file has no frequency column")
    })?;
    let psd = t
        .numeric
        .get("psd")
        .ok_or_else(|| Error::invalid("plot input", "psd", "the PSD file has no psd column"))?;
    let mut figures = Vec::new();
    for (channel, rows) in groups(t, &["channel"]) {
        let psd_label = match t
            .text
            .get("psd_unit")
            .and_then(|u| rows.first().map(|&i| &u[i]))
        {
            Some(u) => format!("PSD [{u}]"),
            None => label(t, "psd"),
        };
        let panel_title = if channel.is_empty() {
            title.to_string()
        } else {
            channel
        };
        let mut fig = Figure::new(
            panel_title,
            label(t, &fcol),
            psd_label,
            Scale::Log,
            Scale::Log,
        );
        for (name, rows) in groups_of(t, &rows, &["speed_km_h", "realization"]) {
            let rows: Vec<usize> = rows
                .into_iter()
                .filter(|&i| f[i] > 0.0 && psd[i] > 0.0)
                .collect();
            let band = match (t.numeric.get("ci_lower"), t.numeric.get("ci_upper")) {
                (Some(lo), Some(hi)) => Some((pick(lo, &rows), pick(hi, &rows))),
                _ => None,
            };
            let name = match (name.is_empty(), t.numeric.contains_key("ci_lower")) {
                (true, true) => "PSD (shaded: confidence interval)".into(),
                (true, false) => "PSD".into(),
                (false, _) => name,
            };
            fig.add(Series {
                name,
                x: pick(f, &rows),
                y: pick(psd, &rows),
                band,
            });
        }
        figures.push(fig);
    }
    Ok(figures)
}

fn xy_figure(
    t: &Table,
    title: String,
    x: &str,
    ys: &[&str],
    group_by: &[&str],
    max_series: usize,
) -> Result<Figure> {
    let xv = t
        .numeric
        .get(x)
        .ok_or_else(|| Error::invalid("plot input", x, "column missing"))?;
    let ylabel = if ys.len() == 1 {
        label(t, ys[0])
    } else {
        "value".into()
    };
    let mut fig = Figure::new(title, label(t, x), ylabel, Scale::Linear, Scale::Linear);
    for (name, rows) in groups(t, group_by).into_iter().take(max_series) {
        for y in ys {
            let yv = &t.numeric[*y];
            let series_name = match (name.is_empty(), ys.len()) {
                (true, _) => label(t, y),
                (false, 1) => name.clone(),
                (false, _) => format!("{name}: {}", words(y)),
            };
            fig.add(Series {
                name: series_name,
                x: pick(xv, &rows),
                y: pick(yv, &rows),
                band: None,
            });
        }
    }
    Ok(fig)
}

fn column<'a>(t: &'a Table, name: &str) -> Result<&'a [f64]> {
    t.numeric
        .get(name)
        .map(Vec::as_slice)
        .ok_or_else(|| Error::invalid("plot input", name, "the file lacks this column"))
}
