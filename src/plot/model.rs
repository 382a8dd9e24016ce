//! Pictures of the model tables: modes (frequencies by configuration), modal identification
//! (frequencies with their intervals by source) and time series (one panel per unit).

use std::collections::BTreeMap;

use super::draw::Style;
use super::{
    Figure, PlotOptions, Scale, Series, Table, column, groups, groups_of, label, pick, words,
};
use crate::error::{Error, Result};

/// Natural frequencies against the mode number, a line per configuration and kind (and span
/// where the spans differ in number of rows), log frequency axis.
pub(super) fn modes_figures(t: &Table) -> Result<Vec<Figure>> {
    let (f, mode) = (column(t, "frequency_hz")?, column(t, "mode")?);
    let mut fig = Figure::new(
        "natural frequencies by configuration".into(),
        "mode number (within its kind)".into(),
        "frequency [Hz]".into(),
        Scale::Linear,
        Scale::Log,
    );
    for (name, rows) in groups(t, &["configuration", "kind", "span"]) {
        let mut rows = rows;
        rows.sort_by(|&a, &b| mode[a].total_cmp(&mode[b]));
        fig.add(Series {
            name,
            x: pick(mode, &rows),
            y: pick(f, &rows),
            band: None,
        });
    }
    Ok(vec![fig])
}

/// Identified and model frequencies by source, markers per mode with their confidence
/// intervals as bars.
pub(super) fn modal_figures(t: &Table) -> Result<Vec<Figure>> {
    let f = column(t, "frequency_hz")?;
    let all: Vec<usize> = (0..t.rows).filter(|&i| f[i].is_finite()).collect();
    let sources = groups_of(t, &all, &["source", "method"]);
    let mut fig = Figure::new(
        "first-mode frequency: measured and model".into(),
        "source".into(),
        "frequency [Hz]".into(),
        Scale::Linear,
        Scale::Linear,
    );
    fig.categories_x(sources.iter().map(|s| s.0.replace('_', " ")).collect());
    let position: Vec<f64> = (0..t.rows)
        .map(|i| {
            sources
                .iter()
                .position(|s| s.1.contains(&i))
                .map_or(f64::NAN, |p| p as f64)
        })
        .collect();
    let band = match (t.numeric.get("ci_lower_hz"), t.numeric.get("ci_upper_hz")) {
        (Some(a), Some(b)) => Some((a, b)),
        _ => None,
    };
    for (name, rows) in groups_of(t, &all, &["mode_index"]) {
        fig.add_styled(
            Series {
                name: format!("{name} (bars: confidence interval)").replace("mode index", "mode"),
                x: pick(&position, &rows),
                y: pick(f, &rows),
                band: band.map(|(a, b)| (pick(a, &rows), pick(b, &rows))),
            },
            Style {
                dash: None,
                ..Style::nth(fig.len())
            },
        );
    }
    Ok(vec![fig])
}

/// Most channels drawn in one panel when `--channels` is not given.
const MAX_DEFAULT_CHANNELS: usize = 8;

/// One panel per unit, the channels of that unit against time; `--channels` selects them.
pub(super) fn time_series_figures(t: &Table, options: &PlotOptions) -> Result<Vec<Figure>> {
    let time = column(t, "t_s")?;
    let available: Vec<&String> = t
        .order
        .iter()
        .filter(|c| *c != "t_s" && t.numeric.contains_key(*c))
        .collect();
    let chosen: Vec<&String> = match &options.channels {
        None => available.clone(),
        Some(names) => names
            .iter()
            .map(|n| {
                available.iter().copied().find(|c| *c == n).ok_or_else(|| {
                    Error::invalid(
                        "--channels",
                        n,
                        format!(
                            "not a channel of this file; its channels are {}",
                            available
                                .iter()
                                .map(|s| s.as_str())
                                .collect::<Vec<_>>()
                                .join(", ")
                        ),
                    )
                })
            })
            .collect::<Result<_>>()?,
    };
    let mut by_unit: BTreeMap<String, Vec<&String>> = BTreeMap::new();
    for c in chosen {
        let unit = t.units.get(c).cloned().unwrap_or_else(|| "1".into());
        by_unit.entry(unit).or_default().push(c);
    }
    let rows: Vec<usize> = (0..t.rows).collect();
    let mut figures = Vec::new();
    for (unit, channels) in by_unit {
        let shown = if options.channels.is_none() {
            channels.len().min(MAX_DEFAULT_CHANNELS)
        } else {
            channels.len()
        };
        let note = if shown < channels.len() {
            format!(
                " (first {shown} of {}; choose with --channels)",
                channels.len()
            )
        } else {
            String::new()
        };
        let y_label = if channels.len() == 1 {
            label(t, channels[0])
        } else if unit == "1" {
            "value".into()
        } else {
            format!("value [{unit}]")
        };
        let mut fig = Figure::new(
            format!("channels in {unit}{note}"),
            "time [s]".into(),
            y_label,
            Scale::Linear,
            Scale::Linear,
        );
        for c in &channels[..shown] {
            fig.add(Series {
                name: words(c),
                x: time.to_vec(),
                y: pick(&t.numeric[c.as_str()], &rows),
                band: None,
            });
        }
        figures.push(fig);
    }
    Ok(figures)
}
