//! `rare.parquet` (subset simulation): the exceedance probability against the threshold, one
//! panel per target, log scale — each level's threshold with its cumulative probability and
//! interval, ending at the target threshold.

use super::{Figure, Scale, Series, Table, column, groups, pick};
use crate::error::Result;

pub(super) fn figures(t: &Table) -> Result<Vec<Figure>> {
    let (b, p, lo, hi) = (
        column(t, "threshold")?,
        column(t, "cumulative_p")?,
        column(t, "p_low")?,
        column(t, "p_high")?,
    );
    let mut figures = Vec::new();
    for (target, rows) in groups(t, &["target", "channel", "barrier"]) {
        let unit = t
            .text
            .get("quantity_unit")
            .and_then(|u| rows.first().map(|&i| u[i].clone()))
            .unwrap_or_default();
        let mut fig = Figure::new(
            format!("{target}: P(passage extreme beyond threshold)"),
            format!("threshold [{unit}]"),
            "exceedance probability".into(),
            Scale::Linear,
            Scale::Log,
        );
        fig.add(Series {
            name: "subset simulation (shaded: interval)".into(),
            x: pick(b, &rows),
            y: pick(p, &rows),
            band: Some((pick(lo, &rows), pick(hi, &rows))),
        });
        figures.push(fig);
    }
    Ok(figures)
}
