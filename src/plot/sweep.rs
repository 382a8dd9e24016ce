//! Resonance maps of `sweep.parquet`: per channel its barrier peak against speed (with the most
//! severe passage when there are several) and, where defined, the dynamic amplification factor;
//! the theoretical resonance speeds v = f₁·d/k drawn as vertical ticks, one comb per load period,
//! and the scenario's limits on the channel as horizontal lines.

use super::{Figure, Scale, Series, Table, column, groups, pick};
use crate::error::Result;

/// A resonance speed of the file's `resonance_speeds_json` metadata.
#[derive(serde::Deserialize)]
struct Resonance {
    source: String,
    length_m: f64,
    speed_m_s: f64,
}

/// A limit of the file's `limits_json` metadata.
#[derive(serde::Deserialize)]
struct Limit {
    channel: String,
    threshold: f64,
}

/// Vertical ticks at `speeds_km_h` spanning [lo, hi], joined along lo: one series per comb.
fn comb(name: String, speeds_km_h: &[f64], lo: f64, hi: f64) -> Series {
    let (mut x, mut y) = (Vec::new(), Vec::new());
    for &v in speeds_km_h {
        x.extend([v, v, v]);
        y.extend([lo, hi, lo]);
    }
    Series {
        name,
        x,
        y,
        band: None,
    }
}

/// Adds the resonance combs over the y-range of the figure's data (`ys`).
fn mark_resonances(fig: &mut Figure, resonances: &[Resonance], ys: &[f64]) {
    let (lo, hi) = ys
        .iter()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        return;
    }
    let mut sources: Vec<(&str, f64)> = Vec::new();
    for r in resonances {
        if !sources
            .iter()
            .any(|s| s.0 == r.source && s.1.to_bits() == r.length_m.to_bits())
        {
            sources.push((&r.source, r.length_m));
        }
    }
    for (source, d) in sources {
        let v: Vec<f64> = resonances
            .iter()
            .filter(|r| r.source == source && r.length_m.to_bits() == d.to_bits())
            .map(|r| r.speed_m_s * 3.6)
            .collect();
        fig.add(comb(format!("f1*d/k, d = {d:.4} m ({source})"), &v, lo, hi));
    }
}

/// The figures of a `sweep` file.
pub(super) fn sweep_figures(t: &Table) -> Result<Vec<Figure>> {
    let (v, peak, worst, daf) = (
        column(t, "speed_km_h")?,
        column(t, "peak")?,
        column(t, "peak_worst")?,
        column(t, "daf")?,
    );
    let meta = |k: &str| t.metadata.get(k).map_or("[]", String::as_str);
    let resonances: Vec<Resonance> =
        serde_json::from_str(meta("resonance_speeds_json")).unwrap_or_default();
    let limits: Vec<Limit> = serde_json::from_str(meta("limits_json")).unwrap_or_default();
    let several = t
        .numeric
        .get("passages")
        .is_some_and(|p| p.iter().any(|&n| n > 1.0));
    let mut figures = Vec::new();
    for (channel, rows) in groups(t, &["channel"]) {
        let unit = t
            .text
            .get("quantity_unit")
            .and_then(|u| rows.first().map(|&i| u[i].clone()))
            .unwrap_or_default();
        let barrier = t
            .text
            .get("barrier")
            .and_then(|b| rows.first().map(|&i| b[i].clone()))
            .unwrap_or_default();
        let xs = pick(v, &rows);
        let mut fig = Figure::new(
            format!("{channel}: {barrier} peak vs speed"),
            "speed [km/h]".into(),
            format!("peak [{unit}]"),
            Scale::Linear,
            Scale::Linear,
        );
        let mut ys = pick(peak, &rows);
        fig.add(Series {
            name: if several {
                "mean over passages".into()
            } else {
                "peak".into()
            },
            x: xs.clone(),
            y: ys.clone(),
            band: None,
        });
        if several {
            let w = pick(worst, &rows);
            ys.extend(&w);
            fig.add(Series {
                name: "most severe passage".into(),
                x: xs.clone(),
                y: w,
                band: None,
            });
        }
        for l in limits.iter().filter(|l| l.channel == channel) {
            ys.push(l.threshold);
            fig.add(Series {
                name: format!("limit {}", l.threshold),
                x: vec![xs[0], xs[xs.len() - 1]],
                y: vec![l.threshold; 2],
                band: None,
            });
        }
        mark_resonances(&mut fig, &resonances, &ys);
        figures.push(fig);
        let d = pick(daf, &rows);
        if d.iter().any(|x| x.is_finite()) {
            let mut fig = Figure::new(
                format!("{channel}: dynamic amplification vs speed"),
                "speed [km/h]".into(),
                "DAF (peak / quasi-static) [1]".into(),
                Scale::Linear,
                Scale::Linear,
            );
            fig.add(Series {
                name: "DAF".into(),
                x: xs.clone(),
                y: d.clone(),
                band: None,
            });
            mark_resonances(&mut fig, &resonances, &d);
            figures.push(fig);
        }
    }
    Ok(figures)
}
