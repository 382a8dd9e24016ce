//! Pictures of the statistics tables of `maglev run` and `maglev curve-response`: exceedance,
//! maxima, summary, comfort. Columns are found by name; columns other engineers add are ignored.

use super::draw::{Dash, Marker, Style};
use super::{Figure, Scale, Series, Table, column, ensemble_rows, groups, groups_of, pick, words};
use crate::error::Result;

/// The first column of `names` that the table has.
fn first_column<'a>(t: &'a Table, names: &[&'a str]) -> Option<(&'a str, &'a [f64])> {
    names
        .iter()
        .find_map(|n| t.numeric.get(*n).map(|v| (*n, v.as_slice())))
}

/// The unit of rows `rows` from the `quantity_unit` column, or the field unit of `column`.
fn row_unit(t: &Table, rows: &[usize], col: &str) -> String {
    t.text
        .get("quantity_unit")
        .and_then(|u| rows.first().map(|&i| u[i].clone()))
        .or_else(|| t.units.get(col).cloned())
        .filter(|u| u != "per_row" && u != "1")
        .unwrap_or_default()
}

fn with_unit(what: &str, unit: &str) -> String {
    if unit.is_empty() {
        what.to_string()
    } else {
        format!("{what} [{unit}]")
    }
}

/// Rows sorted by the values of `x`.
fn sorted_by(rows: &[usize], x: &[f64]) -> Vec<usize> {
    let mut r = rows.to_vec();
    r.sort_by(|&a, &b| x[a].total_cmp(&x[b]));
    r
}

/// Exceedance probability against the physical level, one log panel per channel and barrier
/// (deflections on their lower barrier, accelerations on |x|, as the table's `barrier` column
/// says), one colour per speed: Monte Carlo with its Wilson band, the Clopper–Pearson upper
/// bound where no run exceeded, the non-stationary Gaussian (Vanmarcke) estimate and the GEV fit.
pub(super) fn exceedance_figures(t: &Table) -> Result<Vec<Figure>> {
    let (level, p, k) = (
        column(t, "threshold")?,
        column(t, "p_mc")?,
        column(t, "k_exceed")?,
    );
    let (lo, hi) = (column(t, "wilson_low")?, column(t, "wilson_high")?);
    let bound = first_column(t, &["cp_high", "wilson_high"]).map(|c| c.1);
    let gauss = first_column(
        t,
        &[
            "p_vanmarcke_nonstationary",
            "p_vanmarcke",
            "p_vanmarcke_stationary",
        ],
    );
    let gev = t.numeric.get("p_gev");
    let mut figures = Vec::new();
    let labels: &[&str] = if t.text.contains_key("barrier") {
        &["channel", "barrier"]
    } else {
        &["channel"]
    };
    for (panel, rows) in groups(t, labels) {
        let barrier = t
            .text
            .get("barrier")
            .map_or("upper", |b| b[rows[0]].as_str());
        let event = match barrier {
            "lower" => "P(window minimum < level)",
            "abs" => "P(window max |x| > level)",
            _ => "P(window maximum > level)",
        };
        let channel = panel.split(", ").next().unwrap_or_default().to_string();
        let unit = row_unit(t, &rows, "threshold");
        let mut fig = Figure::new(
            format!("{channel} ({barrier} barrier): {event}"),
            with_unit("level", &unit),
            "exceedance probability".into(),
            Scale::Linear,
            Scale::Log,
        );
        // the floor: two decades below the smallest Monte Carlo value or bound
        let mut smallest: f64 = 1.0;
        for &i in &rows {
            if p[i] > 0.0 {
                smallest = smallest.min(p[i]);
            }
            if let Some(b) = bound.filter(|_| k[i] == 0.0) {
                smallest = smallest.min(b[i]);
            }
        }
        let floor = 10f64.powf(smallest.log10().floor() - 2.0);
        fig.y_limits(floor, 1.0);
        for (c, (speed, rows)) in groups_of(t, &rows, &["speed_km_h"]).into_iter().enumerate() {
            let rows = sorted_by(&rows, level);
            let tag = |what: &str| {
                if speed.is_empty() {
                    what.to_string()
                } else {
                    format!("{what}, {speed}")
                }
            };
            let hits: Vec<usize> = rows.iter().copied().filter(|&i| k[i] > 0.0).collect();
            fig.add_styled(
                Series {
                    name: tag("Monte Carlo (shaded: Wilson interval)"),
                    x: pick(level, &hits),
                    y: pick(p, &hits),
                    band: Some((pick(lo, &hits), pick(hi, &hits))),
                },
                Style {
                    colour: c,
                    dash: Some(Dash::Solid),
                    marker: Some(Marker::Circle),
                },
            );
            if let Some(b) = bound {
                let none: Vec<usize> = rows.iter().copied().filter(|&i| k[i] == 0.0).collect();
                if !none.is_empty() {
                    fig.add_styled(
                        Series {
                            name: tag("Monte Carlo upper bound, no run exceeded"),
                            x: pick(level, &none),
                            y: pick(b, &none),
                            band: None,
                        },
                        Style {
                            colour: c,
                            dash: None,
                            marker: Some(Marker::Triangle),
                        },
                    );
                }
            }
            if let Some((name, g)) = gauss {
                let what = if name.ends_with("_nonstationary") {
                    "non-stationary Gaussian (Vanmarcke)"
                } else {
                    "stationary Gaussian (Vanmarcke)"
                };
                fig.add_styled(
                    Series {
                        name: tag(what),
                        x: pick(level, &rows),
                        y: pick(g, &rows),
                        band: None,
                    },
                    Style {
                        colour: c,
                        dash: Some(Dash::Dashed),
                        marker: None,
                    },
                );
            }
            if let Some(g) = gev {
                let fitted: Vec<usize> =
                    rows.iter().copied().filter(|&i| g[i].is_finite()).collect();
                if !fitted.is_empty() {
                    fig.add_styled(
                        Series {
                            name: tag("GEV fit of the run maxima"),
                            x: pick(level, &fitted),
                            y: pick(g, &fitted),
                            band: None,
                        },
                        Style {
                            colour: c,
                            dash: Some(Dash::Dotted),
                            marker: Some(Marker::Square),
                        },
                    );
                }
            }
        }
        figures.push(fig);
    }
    Ok(figures)
}

/// Mean (with the range of the runs shaded) of one per-run statistic at each speed.
fn mean_and_range(t: &Table, rows: &[usize], v: &[f64], stat: &[f64]) -> Series {
    let (mut xs, mut mean, mut lo, mut hi) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for (_, rows) in groups_of(t, rows, &["speed_km_h"]) {
        let m: Vec<f64> = pick(stat, &rows)
            .into_iter()
            .filter(|x| x.is_finite())
            .collect();
        if m.is_empty() {
            continue;
        }
        xs.push(v[rows[0]]);
        mean.push(m.iter().sum::<f64>() / m.len() as f64);
        lo.push(m.iter().copied().fold(f64::INFINITY, f64::min));
        hi.push(m.iter().copied().fold(f64::NEG_INFINITY, f64::max));
    }
    Series {
        name: String::new(),
        x: xs,
        y: mean,
        band: Some((lo, hi)),
    }
}

/// Passage extremes against speed, one panel per channel: the mean of the passage maxima and of
/// the passage minima, each with the range over the passages shaded (a deflection's physical
/// extreme is its minimum, z up).
pub(super) fn maxima_figures(t: &Table) -> Result<Vec<Figure>> {
    let v = column(t, "speed_km_h")?;
    let mut figures = Vec::new();
    for (channel, rows) in groups(t, &["channel"]) {
        let unit = row_unit(t, &rows, "max");
        let mut fig = Figure::new(
            format!("{channel}: extremes of each passage"),
            "speed [km/h]".into(),
            with_unit(&words(&channel), &unit),
            Scale::Linear,
            Scale::Linear,
        );
        for (c, (col, name)) in [
            ("max", "mean of the passage maxima (shaded: range)"),
            ("min", "mean of the passage minima (shaded: range)"),
        ]
        .into_iter()
        .enumerate()
        {
            if let Some(stat) = t.numeric.get(col) {
                let mut s = mean_and_range(t, &rows, v, stat);
                s.name = name.into();
                fig.add_styled(
                    s,
                    Style {
                        colour: c,
                        dash: Some([Dash::Solid, Dash::Dashed][c]),
                        marker: Some([Marker::Circle, Marker::Triangle][c]),
                    },
                );
            }
        }
        figures.push(fig);
    }
    Ok(figures)
}

/// `summary.parquet`. Of `run`: per channel the design value against speed beside the mean
/// extreme ± one standard deviation (of the channel's barrier when the table says which). Of
/// `simulate`: per unit, max, min, mean and RMS of each channel.
pub(super) fn summary_figures(t: &Table) -> Result<Vec<Figure>> {
    if !t.numeric.contains_key("speed_km_h") {
        return simulate_summary_figures(t);
    }
    let v = column(t, "speed_km_h")?;
    let (mean, std) = match (
        first_column(t, &["mean_extreme", "mean_max"]),
        first_column(t, &["std_extreme", "std_max"]),
    ) {
        (Some(m), Some(s)) => (Some(m.1), Some(s.1)),
        _ => (None, None),
    };
    let design = t.numeric.get("design_value");
    let mut figures = Vec::new();
    for (channel, rows) in groups(t, &["channel"]) {
        let rows = sorted_by(&rows, v);
        let unit = row_unit(t, &rows, "design_value");
        let barrier = t
            .text
            .get("barrier")
            .map(|b| format!(" ({} barrier)", b[rows[0]]))
            .unwrap_or_default();
        let mut fig = Figure::new(
            format!("{channel}{barrier}: design value and mean extreme"),
            "speed [km/h]".into(),
            with_unit(&words(&channel), &unit),
            Scale::Linear,
            Scale::Linear,
        );
        if let (Some(m), Some(s)) = (mean, std) {
            let y = pick(m, &rows);
            let sd = pick(s, &rows);
            fig.add_styled(
                Series {
                    name: "mean extreme (shaded: ± one standard deviation)".into(),
                    x: pick(v, &rows),
                    band: Some((
                        y.iter().zip(&sd).map(|(a, b)| a - b).collect(),
                        y.iter().zip(&sd).map(|(a, b)| a + b).collect(),
                    )),
                    y,
                },
                Style::nth(0),
            );
        }
        if let Some(d) = design {
            let p = t
                .numeric
                .get("design_p_exceed")
                .map(|p| format!(" (exceeded with p = {})", super::round_label(p[rows[0]])))
                .unwrap_or_default();
            fig.add_styled(
                Series {
                    name: format!("design value{p}"),
                    x: pick(v, &rows),
                    y: pick(d, &rows),
                    band: None,
                },
                Style::nth(1),
            );
        }
        if !fig.is_empty() {
            figures.push(fig);
        }
    }
    Ok(figures)
}

fn simulate_summary_figures(t: &Table) -> Result<Vec<Figure>> {
    let channels = t.text.get("channel").cloned().unwrap_or_default();
    let mut figures = Vec::new();
    for (unit, rows) in groups(t, &["quantity_unit"]) {
        let mut fig = Figure::new(
            format!("passage statistics of the channels in {unit}"),
            "channel".into(),
            with_unit("value", &unit),
            Scale::Linear,
            Scale::Linear,
        );
        fig.categories_x(rows.iter().map(|&i| channels[i].clone()).collect());
        let x: Vec<f64> = (0..rows.len()).map(|i| i as f64).collect();
        for (c, col) in ["max", "min", "mean", "rms"].into_iter().enumerate() {
            if let Some(y) = t.numeric.get(col) {
                fig.add_styled(
                    Series {
                        name: words(col),
                        x: x.clone(),
                        y: pick(y, &rows),
                        band: None,
                    },
                    Style {
                        colour: c,
                        dash: None,
                        marker: Some(Style::nth(c).marker.expect("every style has a marker")),
                    },
                );
            }
        }
        figures.push(fig);
    }
    Ok(figures)
}

/// ISO 2631-1 Annex C comfort reactions: boundaries of a_w \[m/s²\] and the reaction above each.
const ISO_2631_BANDS: [(f64, &str); 5] = [
    (0.315, "ISO 2631-1: a little uncomfortable above 0.315"),
    (0.63, "ISO 2631-1: fairly uncomfortable above 0.63 (0.5–1)"),
    (1.0, "ISO 2631-1: uncomfortable above 1.0 (0.8–1.6)"),
    (1.6, "ISO 2631-1: very uncomfortable above 1.6 (1.25–2.5)"),
    (2.5, "ISO 2631-1: extremely uncomfortable above 2.5 (> 2)"),
];

/// Ride comfort against speed, one panel per index, a line per floor point: the ensemble value
/// with its confidence band, and the reference levels users judge it by (Sperling W_z 2.5 and
/// 3.0; the ISO 2631-1 comfort reactions up to the first one above the data).
pub(super) fn comfort_figures(t: &Table) -> Result<Vec<Figure>> {
    let v = column(t, "speed_km_h")?;
    let all: Vec<usize> = (0..t.rows).collect();
    let ensemble = ensemble_rows(t, &all);
    let mut figures = Vec::new();
    for (index, ci, label, title) in [
        (
            "sperling_wz",
            "sperling_wz",
            "Sperling ride index W_z",
            "Sperling W_z",
        ),
        (
            "iso_aw_m_s2",
            "iso_aw",
            "ISO 2631-1 weighted acceleration a_w [m/s^2]",
            "ISO 2631-1 a_w",
        ),
    ] {
        let Some(y) = t.numeric.get(index) else {
            continue;
        };
        let band = match (
            t.numeric.get(&format!("{ci}_ci_low")),
            t.numeric.get(&format!("{ci}_ci_high")),
        ) {
            (Some(a), Some(b)) => Some((a, b)),
            _ => None,
        };
        let mut fig = Figure::new(
            format!("{title}: ensemble value and confidence band"),
            "speed [km/h]".into(),
            label.into(),
            Scale::Linear,
            Scale::Linear,
        );
        let labels: &[&str] = if t.text.contains_key("direction") {
            &["point", "direction"]
        } else {
            &["point"]
        };
        let mut top: f64 = 0.0;
        for (point, rows) in groups_of(t, &ensemble, labels) {
            let rows = sorted_by(&rows, v);
            top = pick(y, &rows).into_iter().fold(top, f64::max);
            fig.add(Series {
                name: point,
                x: pick(v, &rows),
                y: pick(y, &rows),
                band: band.map(|(a, b)| (pick(a, &rows), pick(b, &rows))),
            });
        }
        if index == "sperling_wz" {
            fig.reference_y(2.5, "W_z = 2.5: good ride (limit)");
            fig.reference_y(3.0, "W_z = 3.0: satisfactory ride (limit)");
        } else {
            for (b, what) in ISO_2631_BANDS {
                fig.reference_y(b, what);
                if b > top {
                    break;
                }
            }
        }
        figures.push(fig);
    }
    Ok(figures)
}
