//! Plots of the tool's outputs (PNG or SVG), chosen by the file's `file_kind`.
//!
//! Text is rendered with the embedded DejaVu Sans (ab_glyph), so images are identical on every
//! machine. Each kind gets the view an engineer reads first: PSDs log–log with their confidence
//! band, profiles and time series against their abscissa, anything else as its first numeric
//! column against the other numeric columns.

mod draw;

use std::collections::BTreeMap;
use std::fs::File;
use std::path::{Path, PathBuf};

use arrow_array::cast::AsArray;
use arrow_array::types::{Float64Type, Int64Type};
use arrow_array::{Array, RecordBatch};
use arrow_schema::DataType;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;

pub use draw::{Figure, Scale, Series};

use crate::error::{Error, Result};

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
    let file = File::open(path).map_err(|e| Error::io(path, e))?;
    let builder = ParquetRecordBatchReaderBuilder::try_new(file)
        .map_err(|e| Error::bad_file(path, "-", format!("not a readable Parquet file: {e}")))?;
    let schema = builder.schema().clone();
    let metadata = schema
        .metadata()
        .iter()
        .map(|(k, v)| (k.clone(), v.clone()))
        .collect();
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
                    let col = t.numeric.entry(f.name().clone()).or_default();
                    col.extend(
                        a.as_primitive::<Int64Type>()
                            .values()
                            .iter()
                            .map(|&v| v as f64),
                    );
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
                t.text.get(*l).map(|v| v[i].clone()).or_else(|| {
                    t.numeric
                        .get(*l)
                        .map(|v| format!("{} {}", l.replace('_', " "), round_label(v[i])))
                })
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

fn label(t: &Table, column: &str) -> String {
    match t.units.get(column).map(String::as_str) {
        Some("1") | None => column.to_string(),
        Some(u) => format!("{column} [{u}]"),
    }
}

fn pick(v: &[f64], rows: &[usize]) -> Vec<f64> {
    rows.iter().map(|&i| v[i]).collect()
}

/// The default output path: the input with the extension `png`.
pub fn default_output(input: &Path) -> PathBuf {
    input.with_extension("png")
}

/// Checks a picture path before any work: `.png` or `.svg` (the format follows the extension),
/// an existing folder, and no existing file unless `force`.
pub fn check_output(out: &Path, force: bool) -> Result<()> {
    if !out.extension().is_some_and(|e| e == "png" || e == "svg") {
        return Err(Error::invalid(
            "--out",
            out.display(),
            "pictures are written as .png or .svg, chosen by the extension",
        ));
    }
    crate::output::parquet::check_output_path(out, force)
}

/// Plots `input` (a Parquet file written by this tool) to `out` (`.png` or `.svg`).
pub fn plot_file(input: &Path, out: &Path) -> Result<()> {
    let t = read_table(input)?;
    let kind = t.metadata.get("file_kind").cloned().unwrap_or_default();
    let title = format!(
        "{} — {}",
        t.metadata.get("scenario_name").cloned().unwrap_or_default(),
        kind
    );
    match kind.as_str() {
        "psd" | "target_psd" => return draw::render_grid(&psd_figures(&t, &title)?, out),
        "exceedance" => return draw::render_grid(&exceedance_figures(&t)?, out),
        "maxima" => return draw::render_grid(&maxima_figures(&t)?, out),
        "comfort" => return draw::render_grid(&comfort_figures(&t)?, out),
        "run_state" => {
            return Err(Error::invalid(
                "plot input",
                input.display(),
                "state.parquet holds the sums `maglev merge` needs; plot psd, maxima, exceedance, \
                 summary or comfort.parquet instead",
            ));
        }
        _ => {}
    }
    let fig = match kind.as_str() {
        "irregularity" => xy_figure(&t, title, "x_m", &["irregularity_m"], &["realization"], 2)?,
        _ => {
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
            xy_figure(&t, title, &x, &ys, &["channel"], 6)?
        }
    };
    fig.render(out)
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
            let name = if name.is_empty() {
                "PSD (shaded: confidence interval)".into()
            } else {
                name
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
                (false, _) => format!("{name}: {y}"),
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

/// Exceedance probability against the level in σ, one panel per channel (log scale): Monte Carlo
/// with its Wilson band, the Vanmarcke and the Rice/Poisson estimates, per speed.
fn exceedance_figures(t: &Table) -> Result<Vec<Figure>> {
    let (x, p, lo, hi, vm, po) = (
        column(t, "level_sigma")?,
        column(t, "p_mc")?,
        column(t, "wilson_low")?,
        column(t, "wilson_high")?,
        column(t, "p_vanmarcke")?,
        column(t, "p_poisson")?,
    );
    // the σ-levels (scenario limits have no level in σ)
    let sigma_rows: Vec<usize> = (0..t.rows).filter(|&i| x[i].is_finite()).collect();
    let mut figures = Vec::new();
    for (channel, rows) in groups_of(t, &sigma_rows, &["channel"]) {
        let mut fig = Figure::new(
            format!("{channel}: P(passage maximum > mean + kσ)"),
            "level k [σ]".into(),
            "exceedance probability".into(),
            Scale::Linear,
            Scale::Log,
        );
        for (speed, rows) in groups_of(t, &rows, &["speed_km_h"]) {
            let band = Some((pick(lo, &rows), pick(hi, &rows)));
            fig.add(Series {
                name: format!("Monte Carlo, {speed}"),
                x: pick(x, &rows),
                y: pick(p, &rows),
                band,
            });
            for (name, y) in [("Vanmarcke", vm), ("Rice/Poisson", po)] {
                fig.add(Series {
                    name: format!("{name}, {speed}"),
                    x: pick(x, &rows),
                    y: pick(y, &rows),
                    band: None,
                });
            }
        }
        figures.push(fig);
    }
    Ok(figures)
}

/// Ride comfort against speed, one panel per index (Sperling W_z, ISO 2631 a_w), a line per floor
/// point: the ensemble mean with its confidence band.
fn comfort_figures(t: &Table) -> Result<Vec<Figure>> {
    let (v, real) = (column(t, "speed_km_h")?, column(t, "realization")?);
    let ensemble: Vec<usize> = (0..t.rows).filter(|&i| real[i] < 0.0).collect();
    let mut figures = Vec::new();
    for (index, label) in [
        ("sperling_wz", "Sperling W_z [1]"),
        ("iso_aw_m_s2", "ISO 2631 a_w (W_k) [m/s^2]"),
    ] {
        let (y, lo, hi) = (
            column(t, index)?,
            column(t, &format!("{}_ci_low", index.trim_end_matches("_m_s2")))?,
            column(t, &format!("{}_ci_high", index.trim_end_matches("_m_s2")))?,
        );
        let mut fig = Figure::new(
            format!("{label}: ensemble mean and confidence band"),
            "speed [km/h]".into(),
            label.into(),
            Scale::Linear,
            Scale::Linear,
        );
        for (point, rows) in groups_of(t, &ensemble, &["point"]) {
            fig.add(Series {
                name: point,
                x: pick(v, &rows),
                y: pick(y, &rows),
                band: Some((pick(lo, &rows), pick(hi, &rows))),
            });
        }
        figures.push(fig);
    }
    Ok(figures)
}

/// Passage maxima against speed, one panel per channel: the mean over passages, with the range
/// of the passages' maxima shaded.
fn maxima_figures(t: &Table) -> Result<Vec<Figure>> {
    let (v, max) = (column(t, "speed_km_h")?, column(t, "max")?);
    let mut figures = Vec::new();
    for (channel, rows) in groups(t, &["channel"]) {
        let unit = t
            .text
            .get("quantity_unit")
            .and_then(|u| rows.first().map(|&i| u[i].clone()))
            .unwrap_or_default();
        let mut fig = Figure::new(
            format!("{channel}: passage maxima"),
            "speed [km/h]".into(),
            format!("maximum [{unit}]"),
            Scale::Linear,
            Scale::Linear,
        );
        let (mut xs, mut mean, mut lo, mut hi) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for (_, rows) in groups_of(t, &rows, &["speed_km_h"]) {
            let m: Vec<f64> = pick(max, &rows)
                .into_iter()
                .filter(|x| x.is_finite())
                .collect();
            if m.is_empty() {
                continue;
            }
            xs.push(v[rows[0]]);
            mean.push(m.iter().sum::<f64>() / m.len() as f64);
            lo.push(m.iter().cloned().fold(f64::INFINITY, f64::min));
            hi.push(m.iter().cloned().fold(f64::NEG_INFINITY, f64::max));
        }
        fig.add(Series {
            name: "mean over passages (shaded: range)".into(),
            x: xs,
            y: mean,
            band: Some((lo, hi)),
        });
        figures.push(fig);
    }
    Ok(figures)
}
