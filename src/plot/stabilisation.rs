//! The stabilisation diagram of SSI-cov (methods.md §1): every pole in the band as frequency
//! against model order, stable poles coloured by the mode (cluster) they belong to, unstable
//! ones grey, the identified modes as vertical lines (the first one bold), and the averaged
//! spectrum (FDD s₁, in dB) behind them on the right axis.
//!
//! The data travel in the modal table's metadata ([`METADATA_KEY`]), so `maglev plot` draws the
//! diagram from the table alone.

use std::path::Path;

use plotters::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// Metadata key of the modal table holding [`Diagram`] as JSON.
pub const METADATA_KEY: &str = "ssi_stabilisation_json";

/// What the diagram shows.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Diagram {
    /// Title.
    pub title: String,
    /// Band [LO, HI], Hz.
    pub band_hz: (f64, f64),
    /// Model order of each pole.
    pub order: Vec<usize>,
    /// Frequency of each pole, Hz.
    pub frequency_hz: Vec<f64>,
    /// Damping ratio of each pole.
    pub damping_ratio: Vec<f64>,
    /// Whether each pole is stable.
    pub stable: Vec<bool>,
    /// Mode (cluster) index of each pole, −1 for none.
    pub cluster: Vec<i64>,
    /// Frequencies of the background spectrum, Hz.
    pub spectrum_hz: Vec<f64>,
    /// Background spectrum (FDD s₁ of the standardised CSD).
    pub spectrum: Vec<f64>,
    /// Frequencies of the reported modes, Hz.
    pub modes_hz: Vec<f64>,
    /// Frequency of the first (vertical) mode, Hz.
    pub first_hz: Option<f64>,
}

/// Cluster colours: the first six of the plot palette (clusters cycle through them).
const COLOURS: &[RGBColor] = super::draw::PALETTE.split_at(6).0;

/// Draws `d` to `path` (`.svg`, else PNG), atomically.
pub fn render(d: &Diagram, path: &Path) -> Result<()> {
    super::draw::register_font();
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let is_svg = path.extension().is_some_and(|e| e == "svg");
    let tmp = path.with_file_name(format!(
        ".{name}.{}.tmp.{}",
        std::process::id(),
        if is_svg { "svg" } else { "png" }
    ));
    let size = (1200, 760);
    let drawn = if is_svg {
        draw(d, SVGBackend::new(&tmp, size).into_drawing_area())
    } else {
        draw(d, BitMapBackend::new(&tmp, size).into_drawing_area())
    };
    if let Err(e) = drawn {
        let _ = std::fs::remove_file(&tmp);
        return Err(Error::Numerical(format!(
            "{}: drawing failed: {e}",
            path.display()
        )));
    }
    std::fs::rename(&tmp, path).map_err(|e| Error::io(path, e))
}

fn draw<DB: DrawingBackend>(
    d: &Diagram,
    root: DrawingArea<DB, plotters::coord::Shift>,
) -> std::result::Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |x: &dyn std::fmt::Display| x.to_string();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let max_order = d.order.iter().copied().max().unwrap_or(2).max(2) as f64;
    let (f0, f1) = d.band_hz;
    let levels: Vec<f64> = d
        .spectrum
        .iter()
        .map(|s| 10.0 * s.max(1e-300).log10())
        .collect();
    let (lmin, lmax) = levels
        .iter()
        .zip(&d.spectrum_hz)
        .filter(|(_, f)| **f >= f0 && **f <= f1)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), (l, _)| {
            (a.min(*l), b.max(*l))
        });
    let (lmin, lmax) = if lmin < lmax {
        (lmin, lmax)
    } else {
        (0.0, 1.0)
    };
    let mut chart = ChartBuilder::on(&root)
        .caption(&d.title, ("sans-serif", 24))
        .margin(16)
        .x_label_area_size(48)
        .y_label_area_size(70)
        .right_y_label_area_size(70)
        .build_cartesian_2d(f0..f1, 0.0..max_order + 2.0)
        .map_err(|x| e(&x))?
        .set_secondary_coord(f0..f1, lmin..lmax + 0.05 * (lmax - lmin));
    chart
        .configure_mesh()
        .x_desc("frequency [Hz]")
        .y_desc("model order")
        .label_style(("sans-serif", 15))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(|x| e(&x))?;
    chart
        .configure_secondary_axes()
        .y_desc("FDD s1 [dB]")
        .label_style(("sans-serif", 15))
        .draw()
        .map_err(|x| e(&x))?;
    chart
        .draw_secondary_series(LineSeries::new(
            d.spectrum_hz
                .iter()
                .zip(&levels)
                .filter(|(f, _)| **f >= f0 && **f <= f1)
                .map(|(f, l)| (*f, *l)),
            RGBColor(120, 120, 120).stroke_width(1),
        ))
        .map_err(|x| e(&x))?
        .label("FDD s1 (right axis)")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RGBColor(120, 120, 120)));
    for (k, &f) in d.modes_hz.iter().enumerate() {
        let first = d.first_hz == Some(f);
        let c = COLOURS[k % COLOURS.len()];
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(f, 0.0), (f, max_order + 2.0)],
                c.mix(if first { 0.9 } else { 0.4 })
                    .stroke_width(if first { 3 } else { 1 }),
            )))
            .map_err(|x| e(&x))?;
    }
    let unstable = (0..d.order.len()).filter(|&i| !d.stable[i]);
    chart
        .draw_series(unstable.map(|i| {
            Circle::new(
                (d.frequency_hz[i], d.order[i] as f64),
                2,
                RGBColor(170, 170, 170).filled(),
            )
        }))
        .map_err(|x| e(&x))?
        .label("unstable pole")
        .legend(|(x, y)| Circle::new((x + 10, y), 3, RGBColor(170, 170, 170).filled()));
    chart
        .draw_series(
            (0..d.order.len())
                .filter(|&i| d.stable[i] && d.cluster[i] < 0)
                .map(|i| {
                    Cross::new(
                        (d.frequency_hz[i], d.order[i] as f64),
                        4,
                        BLACK.stroke_width(1),
                    )
                }),
        )
        .map_err(|x| e(&x))?
        .label("stable, no mode")
        .legend(|(x, y)| Cross::new((x + 10, y), 4, BLACK.stroke_width(1)));
    chart
        .draw_series((0..d.order.len()).filter(|&i| d.cluster[i] >= 0).map(|i| {
            let c = COLOURS[d.cluster[i] as usize % COLOURS.len()];
            Circle::new((d.frequency_hz[i], d.order[i] as f64), 4, c.filled())
        }))
        .map_err(|x| e(&x))?
        .label("stable, in a mode (colour = mode; bold line = first)")
        .legend(|(x, y)| Circle::new((x + 10, y), 4, COLOURS[0].filled()));
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()
        .map_err(|x| e(&x))?;
    root.present().map_err(|x| e(&x))
}

/// The diagram stored in a modal table's metadata, if any.
pub fn from_metadata(
    metadata: &std::collections::BTreeMap<String, String>,
    input: &Path,
) -> Option<Result<Diagram>> {
    metadata.get(METADATA_KEY).map(|json| {
        serde_json::from_str(json).map_err(|e| {
            Error::bad_file(
                input,
                METADATA_KEY,
                format!("not a stabilisation diagram: {e}"),
            )
        })
    })
}
