//! A small figure model (series with optional bands, linear or log axes) drawn with plotters.

use std::path::Path;
use std::sync::Once;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::error::{Error, Result};

const FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
static REGISTER_FONT: Once = Once::new();

/// Axis scale.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scale {
    /// Linear.
    Linear,
    /// Base-10 logarithmic (non-positive values are dropped).
    Log,
}

/// One line, with an optional shaded band (lower, upper) at the same x.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend entry.
    pub name: String,
    /// Abscissae.
    pub x: Vec<f64>,
    /// Ordinates.
    pub y: Vec<f64>,
    /// Band (e.g. a confidence interval).
    pub band: Option<(Vec<f64>, Vec<f64>)>,
}

/// A figure: title, axis labels and scales, series.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    title: String,
    x_label: String,
    y_label: String,
    x_scale: Scale,
    y_scale: Scale,
    series: Vec<Series>,
}

fn range(values: impl Iterator<Item = f64>, scale: Scale) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite() && (scale == Scale::Linear || *v > 0.0))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    match scale {
        Scale::Log => {
            // at most 10 decades: numerical noise far below the content would dominate the view
            let lo = lo.max(hi * 1e-10);
            let (a, b) = (
                lo.log10().floor(),
                hi.log10().ceil().max(lo.log10().floor() + 1.0),
            );
            (10f64.powf(a), 10f64.powf(b))
        }
        Scale::Linear if hi > lo => {
            let pad = 0.05 * (hi - lo);
            (lo - pad, hi + pad)
        }
        Scale::Linear => (lo - 1.0, hi + 1.0),
    }
}

const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
];

/// Tick label: plain decimals on linear axes and in 1e-3…1e4 on log axes, else `1e-7` style.
fn tick(v: f64, scale: Scale) -> String {
    let a = v.abs();
    if scale == Scale::Log && !(1e-3..1e4).contains(&a) {
        format!("{v:.0e}")
    } else if scale == Scale::Linear && a > 0.0 && !(1e-3..1e6).contains(&a) {
        format!("{v:.2e}")
    } else {
        let s = format!("{v:.6}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

impl Figure {
    /// An empty figure.
    pub fn new(
        title: String,
        x_label: String,
        y_label: String,
        x_scale: Scale,
        y_scale: Scale,
    ) -> Self {
        Self {
            title,
            x_label,
            y_label,
            x_scale,
            y_scale,
            series: Vec::new(),
        }
    }

    /// Adds a series.
    pub fn add(&mut self, s: Series) {
        self.series.push(s);
    }

    /// Renders to `path`: SVG for `.svg`, PNG otherwise; written atomically.
    pub fn render(&self, path: &Path) -> Result<()> {
        render_grid(std::slice::from_ref(self), path)
    }
}

/// Renders figures as panels of one image (two columns when there are several), atomically.
pub fn render_grid(figures: &[Figure], path: &Path) -> Result<()> {
    REGISTER_FONT.call_once(|| {
        // The embedded font is valid; failure would only mean text is not drawn.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
    let is_svg = path.extension().is_some_and(|e| e == "svg");
    crate::output::cleanup::remove_stale(path);
    let tmp = crate::output::cleanup::TempPath::remove_on_failure(
        crate::output::cleanup::temp_sibling(path, if is_svg { "tmp.svg" } else { "tmp.png" }),
    );
    let cols = if figures.len() > 1 { 2 } else { 1 };
    let rows = figures.len().div_ceil(cols).max(1);
    let size = (1000 * cols as u32, 640 * rows as u32);
    let drawn = if is_svg {
        draw_panels(
            figures,
            &SVGBackend::new(tmp.path(), size).into_drawing_area(),
            (rows, cols),
        )
    } else {
        draw_panels(
            figures,
            &BitMapBackend::new(tmp.path(), size).into_drawing_area(),
            (rows, cols),
        )
    };
    if let Err(e) = drawn {
        return Err(Error::Numerical(format!(
            "{}: drawing failed: {e}",
            path.display()
        )));
    }
    std::fs::rename(tmp.path(), path).map_err(|e| Error::io(path, e))?;
    tmp.release();
    Ok(())
}

fn draw_panels<DB: DrawingBackend>(
    figures: &[Figure],
    root: &DrawingArea<DB, Shift>,
    grid: (usize, usize),
) -> std::result::Result<(), String>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    for (fig, area) in figures.iter().zip(root.split_evenly(grid)) {
        fig.draw(&area)?;
    }
    root.present().map_err(|e| e.to_string())
}

impl Figure {
    fn keep(&self, x: f64, y: f64) -> bool {
        x.is_finite()
            && y.is_finite()
            && (self.x_scale == Scale::Linear || x > 0.0)
            && (self.y_scale == Scale::Linear || y > 0.0)
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> std::result::Result<(), String>
    where
        DB::ErrorType: 'static,
    {
        let xs = range(
            self.series.iter().flat_map(|s| s.x.iter().copied()),
            self.x_scale,
        );
        let ys = range(
            self.series.iter().flat_map(|s| {
                s.y.iter()
                    .copied()
                    .chain(s.band.iter().flat_map(|(l, h)| l.iter().chain(h).copied()))
            }),
            self.y_scale,
        );
        let mut builder = ChartBuilder::on(root);
        builder
            .caption(&self.title, ("sans-serif", 24))
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(90);
        macro_rules! body {
            ($chart:expr) => {{
                let mut chart = $chart.map_err(|e| e.to_string())?;
                chart
                    .configure_mesh()
                    .x_desc(&self.x_label)
                    .y_desc(&self.y_label)
                    .label_style(("sans-serif", 15))
                    .x_label_formatter(&|v| tick(*v, self.x_scale))
                    .y_label_formatter(&|v| tick(*v, self.y_scale))
                    .light_line_style(RGBColor(235, 235, 235))
                    .draw()
                    .map_err(|e| e.to_string())?;
                for (i, s) in self.series.iter().enumerate() {
                    let c = PALETTE[i % PALETTE.len()];
                    if let Some((lo, hi)) = &s.band {
                        let mut poly: Vec<(f64, f64)> =
                            s.x.iter()
                                .zip(hi)
                                .filter(|(x, y)| self.keep(**x, **y))
                                .map(|(x, y)| (*x, *y))
                                .collect();
                        poly.extend(
                            s.x.iter()
                                .zip(lo)
                                .rev()
                                .filter(|(x, y)| self.keep(**x, **y))
                                .map(|(x, y)| (*x, y.max(ys.0))),
                        );
                        chart
                            .draw_series(std::iter::once(Polygon::new(poly, c.mix(0.2))))
                            .map_err(|e| e.to_string())?;
                    }
                    let pts: Vec<(f64, f64)> =
                        s.x.iter()
                            .zip(&s.y)
                            .filter(|(x, y)| self.keep(**x, **y))
                            .map(|(x, y)| (*x, y.max(ys.0)))
                            .collect();
                    // dense records read better with hairlines
                    let width = if pts.len() > 2000 { 1 } else { 2 };
                    chart
                        .draw_series(LineSeries::new(pts, c.stroke_width(width)))
                        .map_err(|e| e.to_string())?
                        .label(s.name.clone())
                        .legend(move |(x, y)| {
                            PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                        });
                }
                chart
                    .configure_series_labels()
                    .position(SeriesLabelPosition::UpperRight)
                    .background_style(WHITE.mix(0.85))
                    .border_style(BLACK)
                    .label_font(("sans-serif", 14))
                    .draw()
                    .map_err(|e| e.to_string())?;
            }};
        }
        match (self.x_scale, self.y_scale) {
            (Scale::Log, Scale::Log) => body!(
                builder.build_cartesian_2d((xs.0..xs.1).log_scale(), (ys.0..ys.1).log_scale())
            ),
            (Scale::Log, Scale::Linear) => {
                body!(builder.build_cartesian_2d((xs.0..xs.1).log_scale(), ys.0..ys.1))
            }
            (Scale::Linear, Scale::Log) => {
                body!(builder.build_cartesian_2d(xs.0..xs.1, (ys.0..ys.1).log_scale()))
            }
            (Scale::Linear, Scale::Linear) => {
                body!(builder.build_cartesian_2d(xs.0..xs.1, ys.0..ys.1))
            }
        }
        root.present().map_err(|e| e.to_string())
    }
}
