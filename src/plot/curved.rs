//! Pictures of the curved-track tables: eigenvalues (Re λ against speed with the critical speeds
//! marked, and the root locus), critical speeds (against the swept parameter), covariance
//! (Monte Carlo against Lyapunov).

use std::path::Path;

use super::draw::{Marker, Style};
use super::{
    Figure, Scale, Series, Table, column, groups_of, pick, read_table, round_label, words,
};
use crate::error::Result;

/// Columns of the eigenvalue and critical-speed tables that are not a swept parameter.
const KNOWN: [&str; 14] = [
    "speed_km_h",
    "speed_m_s",
    "axis",
    "mode",
    "eig_index",
    "re",
    "im",
    "kind",
    "direction",
    "omega_rad_s",
    "closed_form_speed_km_h",
    "status_at_v0",
    "sweep_value",
    "realization",
];

/// The swept parameter column, if the table has one.
fn sweep_column(t: &Table) -> Option<String> {
    t.order
        .iter()
        .find(|c| t.numeric.contains_key(*c) && !KNOWN.contains(&c.as_str()))
        .cloned()
}

/// Critical speeds of `axis` (and sweep value) from `critical_speeds.parquet` beside `input`.
fn critical_marks(input: &Path, axis: &str, sweep: Option<f64>) -> Vec<(f64, String)> {
    let Ok(t) = read_table(&input.with_file_name("critical_speeds.parquet")) else {
        return Vec::new();
    };
    let (Some(v), Some(ax), Some(kind), Some(dir)) = (
        t.numeric.get("speed_km_h"),
        t.text.get("axis"),
        t.text.get("kind"),
        t.text.get("direction"),
    ) else {
        return Vec::new();
    };
    let sweep_col = sweep_column(&t);
    (0..t.rows)
        .filter(|&i| ax[i] == axis && v[i].is_finite())
        .filter(|&i| match (sweep, &sweep_col) {
            (Some(s), Some(c)) => (t.numeric[c][i] - s).abs() <= 1e-12 * s.abs().max(1.0),
            _ => true,
        })
        .map(|i| {
            (
                v[i],
                format!(
                    "{} {}: {} km/h",
                    kind[i],
                    dir[i].replace("_to_", "→").replace('_', " "),
                    round_label((v[i] * 1000.0).round() / 1000.0)
                ),
            )
        })
        .collect()
}

/// Per axis: max Re λ (or every Re λ) against speed with Re λ = 0 and the critical speeds
/// marked, and the root locus Im λ against Re λ.
pub(super) fn eigenvalue_figures(t: &Table, input: &Path) -> Result<Vec<Figure>> {
    let (v, re, im, idx) = (
        column(t, "speed_km_h")?,
        column(t, "re")?,
        column(t, "im")?,
        column(t, "eig_index")?,
    );
    let sweep = sweep_column(t);
    let all: Vec<usize> = (0..t.rows).collect();
    let mut figures = Vec::new();
    for (axis, rows) in groups_of(t, &all, &["axis"]) {
        let mode = t
            .text
            .get("mode")
            .map(|m| m[rows[0]].replace('_', "-"))
            .unwrap_or_default();
        let mut real = Figure::new(
            format!("{axis} axis ({mode} mode): real parts of the eigenvalues"),
            "speed [km/h]".into(),
            "Re λ [1/s]".into(),
            Scale::Linear,
            Scale::Linear,
        );
        let mut locus = Figure::new(
            format!("{axis} axis ({mode} mode): root locus over speed"),
            "Re λ [1/s]".into(),
            "Im λ [1/s]".into(),
            Scale::Linear,
            Scale::Linear,
        );
        // with a sweep, the leading eigenvalue per sweep value; else every eigenvalue
        let series: Vec<(String, Vec<usize>)> = match &sweep {
            Some(c) => {
                let lead: Vec<usize> = rows.iter().copied().filter(|&i| idx[i] < 1.5).collect();
                groups_of(t, &lead, &[c.as_str()])
                    .into_iter()
                    .map(|(name, r)| (format!("largest Re λ, {name}"), r))
                    .collect()
            }
            None => groups_of(t, &rows, &["eig_index"])
                .into_iter()
                .map(|(_, r)| {
                    let k = idx[r[0]];
                    (
                        format!("eigenvalue {} (by descending Re λ)", round_label(k)),
                        r,
                    )
                })
                .collect(),
        };
        for (name, r) in series {
            real.add(Series {
                name: name.clone(),
                x: pick(v, &r),
                y: pick(re, &r),
                band: None,
            });
            locus.add_styled(
                Series {
                    name,
                    x: pick(re, &r),
                    y: pick(im, &r),
                    band: None,
                },
                Style {
                    dash: None,
                    ..Style::nth(locus.len())
                },
            );
        }
        real.reference_y(0.0, "Re λ = 0: stability boundary");
        locus.reference_x(0.0, "Re λ = 0");
        if sweep.is_none() {
            for (speed, what) in critical_marks(input, &axis, None) {
                real.reference_x(speed, what);
            }
        }
        figures.push(real);
        figures.push(locus);
    }
    Ok(figures)
}

/// Critical speeds against the swept parameter (one line per axis, kind and direction), or,
/// without a sweep, each event's speed by axis.
pub(super) fn critical_speed_figures(t: &Table) -> Result<Vec<Figure>> {
    let v = column(t, "speed_km_h")?;
    let all: Vec<usize> = (0..t.rows).filter(|&i| v[i].is_finite()).collect();
    let mut fig;
    match sweep_column(t) {
        Some(c) => {
            let x = column(t, &c)?;
            let unit = t.units.get(&c).filter(|u| *u != "1").cloned();
            fig = Figure::new(
                format!("critical speeds against {}", words(&c)),
                match unit {
                    Some(u) => format!("{} [{u}]", c.replace('_', " ")),
                    None => c.replace('_', " "),
                },
                "critical speed [km/h]".into(),
                Scale::Linear,
                Scale::Linear,
            );
            for (name, rows) in groups_of(t, &all, &["axis", "kind", "direction"]) {
                let mut rows = rows;
                rows.sort_by(|&a, &b| x[a].total_cmp(&x[b]));
                fig.add(Series {
                    name: name.replace("_to_", " → ").replace('_', " "),
                    x: pick(x, &rows),
                    y: pick(v, &rows),
                    band: None,
                });
            }
        }
        None => {
            let axes: Vec<(String, Vec<usize>)> = groups_of(t, &all, &["axis"]);
            fig = Figure::new(
                "critical speeds".into(),
                "axis".into(),
                "critical speed [km/h]".into(),
                Scale::Linear,
                Scale::Linear,
            );
            fig.categories_x(axes.iter().map(|a| a.0.clone()).collect());
            let position: Vec<f64> = (0..t.rows)
                .map(|i| {
                    axes.iter()
                        .position(|a| a.1.contains(&i))
                        .map_or(f64::NAN, |p| p as f64)
                })
                .collect();
            for (name, rows) in groups_of(t, &all, &["kind", "direction"]) {
                fig.add_styled(
                    Series {
                        name: name.replace("_to_", " → ").replace('_', " "),
                        x: pick(&position, &rows),
                        y: pick(v, &rows),
                        band: None,
                    },
                    Style {
                        dash: None,
                        ..Style::nth(fig.len())
                    },
                );
            }
        }
    }
    Ok(if fig.is_empty() {
        Vec::new()
    } else {
        vec![fig]
    })
}

/// Monte Carlo against its exact target (Lyapunov, or the EM chain for Euler–Maruyama paths)
/// per covariance entry: (MC − target)/√(P_ii P_jj) with a 95 % interval from the standard
/// error; 0 is agreement (the scale of a correlation, so zero off-diagonal targets are fine).
pub(super) fn covariance_figures(t: &Table) -> Result<Vec<Figure>> {
    let (lyap, mc, se) = (
        column(t, "lyapunov")?,
        column(t, "monte_carlo")?,
        column(t, "mc_std_error")?,
    );
    let em = t.numeric.get("em_chain");
    let (rows_name, cols_name) = (
        t.text.get("row").cloned().unwrap_or_default(),
        t.text.get("col").cloned().unwrap_or_default(),
    );
    let target = |i: usize| em.map_or(lyap[i], |e| if e[i].is_finite() { e[i] } else { lyap[i] });
    let all: Vec<usize> = (0..t.rows).collect();
    let mut figures = Vec::new();
    for (axis, rows) in groups_of(t, &all, &["axis"]) {
        let variance = |state: &str| {
            rows.iter()
                .find(|&&i| rows_name[i] == state && cols_name[i] == state)
                .map_or(f64::NAN, |&i| target(i))
        };
        let scale: Vec<f64> = rows
            .iter()
            .map(|&i| (variance(&rows_name[i]) * variance(&cols_name[i])).sqrt())
            .collect();
        let mut fig = Figure::new(
            format!("{axis} axis: Monte Carlo covariance against its exact target"),
            "covariance entry".into(),
            "(Monte Carlo − target) / √(P_ii P_jj)".into(),
            Scale::Linear,
            Scale::Linear,
        );
        fig.categories_x(
            rows.iter()
                .map(|&i| format!("{} · {}", words(&rows_name[i]), words(&cols_name[i])))
                .collect(),
        );
        let x: Vec<f64> = (0..rows.len()).map(|i| i as f64).collect();
        let diff: Vec<f64> = rows
            .iter()
            .zip(&scale)
            .map(|(&i, s)| (mc[i] - target(i)) / s)
            .collect();
        let half: Vec<f64> = rows
            .iter()
            .zip(&scale)
            .map(|(&i, s)| 1.96 * se[i] / s)
            .collect();
        fig.add_styled(
            Series {
                name: "normalised difference (bars: ± 1.96 standard errors)".into(),
                x,
                band: Some((
                    diff.iter().zip(&half).map(|(r, h)| r - h).collect(),
                    diff.iter().zip(&half).map(|(r, h)| r + h).collect(),
                )),
                y: diff,
            },
            Style {
                colour: 0,
                dash: None,
                marker: Some(Marker::Circle),
            },
        );
        fig.reference_y(0.0, "agreement");
        figures.push(fig);
    }
    Ok(figures)
}
