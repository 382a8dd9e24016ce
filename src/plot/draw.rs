//! A small figure model (series with optional bands, linear or log axes, reference lines and
//! zones) drawn with plotters.
//!
//! Every series gets its own colour *and* line style or marker, so curves stay apart in print
//! and for readers who do not tell colours apart; the legend sits beside the plot, never on the
//! data. Points outside the axis range (or ≤ 0 on a log axis) break the line: nothing is drawn
//! as a flat floor.

use std::path::Path;
use std::sync::Once;

use plotters::coord::Shift;
use plotters::element::DashedPathElement;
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

/// Line pattern.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dash {
    /// Continuous.
    Solid,
    /// Long dashes.
    Dashed,
    /// Dots.
    Dotted,
    /// Short dashes.
    Short,
}

/// Point marker.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Marker {
    /// Filled circle.
    Circle,
    /// Triangle.
    Triangle,
    /// Square.
    Square,
    /// Cross.
    Cross,
    /// Open circle.
    Ring,
}

/// How a series is drawn: its colour (palette index), line pattern (`None`: markers only) and
/// marker.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Style {
    /// Palette index.
    pub colour: usize,
    /// Line pattern, or no line.
    pub dash: Option<Dash>,
    /// Marker, if any.
    pub marker: Option<Marker>,
}

const DASHES: [Dash; 4] = [Dash::Solid, Dash::Dashed, Dash::Dotted, Dash::Short];
const MARKERS: [Marker; 5] = [
    Marker::Circle,
    Marker::Triangle,
    Marker::Square,
    Marker::Cross,
    Marker::Ring,
];

impl Style {
    /// The automatic style of series `i`: a distinct colour for the first ten, and a line
    /// pattern and marker that also change from series to series.
    pub fn nth(i: usize) -> Self {
        Style {
            colour: i,
            dash: Some(DASHES[i % DASHES.len()]),
            marker: Some(MARKERS[i % MARKERS.len()]),
        }
    }
}

/// Ten colours that stay distinct (Tableau 10, with the grey replaced by black).
pub(super) const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(0, 0, 0),
    RGBColor(188, 189, 34),
];

/// A horizontal or vertical reference line, or a horizontal zone, with its label.
#[derive(Debug, Clone, PartialEq)]
enum Reference {
    Horizontal(f64, String),
    Vertical(f64, String),
    Zone(f64, f64, String),
}

/// A figure: title, axis labels and scales, series, reference lines.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    title: String,
    x_label: String,
    y_label: String,
    x_scale: Scale,
    y_scale: Scale,
    series: Vec<Series>,
    styles: Vec<Style>,
    references: Vec<Reference>,
    x_limits: Option<(f64, f64)>,
    y_limits: Option<(f64, f64)>,
    x_categories: Option<Vec<String>>,
}

/// A backend pixel.
type Pixel = (i32, i32);

/// Most decades a log axis spans when its range comes from the data.
const MAX_DECADES: f64 = 12.0;

fn range(values: impl Iterator<Item = f64>, scale: Scale) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite() && (scale == Scale::Linear || *v > 0.0))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        return match scale {
            Scale::Linear => (0.0, 1.0),
            Scale::Log => (0.1, 1.0),
        };
    }
    match scale {
        Scale::Log => {
            let lo = lo.max(hi * 10f64.powf(-MAX_DECADES));
            let (a, b) = (lo.log10().floor(), hi.log10().ceil());
            (10f64.powf(a), 10f64.powf(b.max(a + 1.0)))
        }
        Scale::Linear if hi > lo => {
            let pad = 0.05 * (hi - lo);
            (lo - pad, hi + pad)
        }
        Scale::Linear if lo == 0.0 => (-1.0, 1.0),
        Scale::Linear => (lo - 0.05 * lo.abs(), hi + 0.05 * hi.abs()),
    }
}

/// Tick label: decimals in 1e-3…1e4 on log axes, else `1e-7` style; on linear axes decimals,
/// or `-2.0e-4` style on an axis spanning less than 0.01 or more than 1e6, and 0 for values
/// within 1e-9 of the span of zero (the rounding residue of the tick positions).
fn tick(v: f64, scale: Scale, span: f64) -> String {
    let a = v.abs();
    if scale == Scale::Log && !(1e-3..1e4).contains(&a) {
        format!("{v:.0e}")
    } else if scale == Scale::Linear && a <= 1e-9 * span {
        "0".into()
    } else if scale == Scale::Linear && !(1e-2..1e6).contains(&span) {
        format!("{v:.1e}")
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
            styles: Vec::new(),
            references: Vec::new(),
            x_limits: None,
            y_limits: None,
            x_categories: None,
        }
    }

    /// Names the integer abscissae 0, 1, … (a categorical x axis, e.g. channels).
    pub fn categories_x(&mut self, names: Vec<String>) {
        self.x_limits = Some((-0.5, names.len() as f64 - 0.5));
        self.x_categories = Some(names);
    }

    fn x_tick(&self, v: f64, span: f64) -> String {
        match &self.x_categories {
            None => tick(v, self.x_scale, span),
            Some(names) => {
                let i = v.round();
                if (v - i).abs() < 1e-6 && i >= 0.0 {
                    names.get(i as usize).cloned().unwrap_or_default()
                } else {
                    String::new()
                }
            }
        }
    }

    /// Adds a series with the next automatic style.
    pub fn add(&mut self, s: Series) {
        let style = Style::nth(self.series.len());
        self.add_styled(s, style);
    }

    /// Adds a series drawn with `style`.
    pub fn add_styled(&mut self, s: Series, style: Style) {
        self.series.push(s);
        self.styles.push(style);
    }

    /// Number of series.
    pub fn len(&self) -> usize {
        self.series.len()
    }

    /// Whether the figure has no series.
    pub fn is_empty(&self) -> bool {
        self.series.is_empty()
    }

    /// A labelled horizontal reference line at `y`.
    pub fn reference_y(&mut self, y: f64, label: impl Into<String>) {
        self.references.push(Reference::Horizontal(y, label.into()));
    }

    /// A labelled vertical reference line at `x`.
    pub fn reference_x(&mut self, x: f64, label: impl Into<String>) {
        self.references.push(Reference::Vertical(x, label.into()));
    }

    /// A labelled horizontal zone lo ≤ y ≤ hi (e.g. a comfort class).
    pub fn zone_y(&mut self, lo: f64, hi: f64, label: impl Into<String>) {
        self.references.push(Reference::Zone(lo, hi, label.into()));
    }

    /// Fixes the x range (otherwise taken from the data).
    pub fn x_limits(&mut self, lo: f64, hi: f64) {
        self.x_limits = Some((lo, hi));
    }

    /// Fixes the y range (otherwise taken from the data).
    pub fn y_limits(&mut self, lo: f64, hi: f64) {
        self.y_limits = Some((lo, hi));
    }

    /// Renders to `path`: SVG for `.svg`, PNG otherwise; written atomically.
    pub fn render(&self, path: &Path) -> Result<()> {
        render_grid(std::slice::from_ref(self), path)
    }
}

/// Renders figures as panels of one image (two columns when there are several), atomically.
pub fn render_grid(figures: &[Figure], path: &Path) -> Result<()> {
    render_panels(figures, path)
}

/// Something drawn into one panel of an image.
pub(super) trait Panel {
    /// Draws into `area`.
    fn draw_panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> std::result::Result<(), String>
    where
        DB::ErrorType: 'static;
}

impl Panel for Figure {
    fn draw_panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> std::result::Result<(), String>
    where
        DB::ErrorType: 'static,
    {
        self.draw(area)
    }
}

/// Width of the legend beside each panel, px.
const LEGEND_WIDTH: u32 = 330;

/// Registers the embedded font as "sans-serif" (once).
pub(super) fn register_font() {
    REGISTER_FONT.call_once(|| {
        // The embedded font is valid; failure would only mean text is not drawn.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// [`render_grid`] for any panels.
pub(super) fn render_panels<P: Panel>(figures: &[P], path: &Path) -> Result<()> {
    register_font();
    let is_svg = path.extension().is_some_and(|e| e == "svg");
    crate::output::cleanup::remove_stale(path);
    let tmp = crate::output::cleanup::TempPath::remove_on_failure(
        crate::output::cleanup::temp_sibling(path, if is_svg { "tmp.svg" } else { "tmp.png" }),
    );
    let cols = if figures.len() > 1 { 2 } else { 1 };
    let rows = figures.len().div_ceil(cols).max(1);
    let size = ((900 + LEGEND_WIDTH) * cols as u32, 620 * rows as u32);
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

fn draw_panels<DB: DrawingBackend, P: Panel>(
    figures: &[P],
    root: &DrawingArea<DB, Shift>,
    grid: (usize, usize),
) -> std::result::Result<(), String>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    for (fig, area) in figures.iter().zip(root.split_evenly(grid)) {
        fig.draw_panel(&area)?;
    }
    root.present().map_err(|e| e.to_string())
}

fn colour(style: &Style) -> RGBColor {
    PALETTE[style.colour % PALETTE.len()]
}

/// Draws a marker centred at backend pixel `c`.
fn marker_element<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    c: (i32, i32),
    m: Marker,
    col: RGBColor,
) -> std::result::Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |r: std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>>| {
        r.map_err(|e| e.to_string())
    };
    let (x, y) = c;
    match m {
        Marker::Circle => e(area.draw(&Circle::new(c, 4, col.filled()))),
        Marker::Ring => e(area.draw(&Circle::new(c, 5, col.stroke_width(2)))),
        Marker::Square => e(area.draw(&Rectangle::new(
            [(x - 4, y - 4), (x + 4, y + 4)],
            col.filled(),
        ))),
        Marker::Triangle => e(area.draw(&Polygon::new(
            vec![(x, y - 5), (x - 5, y + 4), (x + 5, y + 4)],
            col.filled(),
        ))),
        Marker::Cross => {
            e(area.draw(&PathElement::new(
                vec![(x - 4, y - 4), (x + 4, y + 4)],
                col.stroke_width(2),
            )))?;
            e(area.draw(&PathElement::new(
                vec![(x - 4, y + 4), (x + 4, y - 4)],
                col.stroke_width(2),
            )))
        }
    }
}

/// A polyline in pixels with a dash pattern.
fn dashed_path<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    pts: &[(i32, i32)],
    dash: Dash,
    style: ShapeStyle,
) -> std::result::Result<(), String>
where
    DB::ErrorType: 'static,
{
    let r = match dash {
        Dash::Solid => area.draw(&PathElement::new(pts.to_vec(), style)),
        Dash::Dashed => area.draw(&DashedPathElement::new(pts.iter().copied(), 12, 7, style)),
        Dash::Short => area.draw(&DashedPathElement::new(pts.iter().copied(), 5, 5, style)),
        Dash::Dotted => area.draw(&DashedPathElement::new(pts.iter().copied(), 2, 4, style)),
    };
    r.map_err(|e| e.to_string())
}

/// Splits `name` into lines of at most `width` characters at spaces.
fn wrap(name: &str, width: usize) -> Vec<String> {
    let mut lines: Vec<String> = vec![String::new()];
    for word in name.split(' ') {
        let last = lines.last_mut().expect("one line");
        if !last.is_empty() && last.chars().count() + 1 + word.chars().count() > width {
            lines.push(word.to_string());
        } else {
            if !last.is_empty() {
                last.push(' ');
            }
            last.push_str(word);
        }
    }
    lines
}

impl Figure {
    fn keep(&self, x: f64, y: f64, xs: (f64, f64), ys: (f64, f64)) -> bool {
        let inside = |v: f64, (lo, hi): (f64, f64), s: Scale| {
            v.is_finite()
                && (s == Scale::Linear || v > 0.0)
                && v >= lo * (1.0 - 1e-12) - 1e-300
                && v <= hi * (1.0 + 1e-12) + 1e-300
        };
        inside(x, xs, self.x_scale) && inside(y, ys, self.y_scale)
    }

    fn ranges(&self) -> ((f64, f64), (f64, f64)) {
        let xs = self.x_limits.unwrap_or_else(|| {
            range(
                self.series.iter().flat_map(|s| s.x.iter().copied()).chain(
                    self.references.iter().filter_map(|r| match r {
                        Reference::Vertical(x, _) => Some(*x),
                        _ => None,
                    }),
                ),
                self.x_scale,
            )
        });
        let ys = self.y_limits.unwrap_or_else(|| {
            range(
                self.series
                    .iter()
                    .flat_map(|s| {
                        s.y.iter()
                            .copied()
                            .chain(s.band.iter().flat_map(|(l, h)| l.iter().chain(h).copied()))
                    })
                    .chain(self.references.iter().flat_map(|r| match r {
                        Reference::Horizontal(y, _) => vec![*y],
                        Reference::Zone(..) | Reference::Vertical(..) => vec![],
                    })),
                self.y_scale,
            )
        });
        (xs, ys)
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> std::result::Result<(), String>
    where
        DB::ErrorType: 'static,
    {
        let (w, _) = root.dim_in_pixel();
        let (plot_area, legend_area) = root.split_horizontally(w.saturating_sub(LEGEND_WIDTH));
        let (xs, ys) = self.ranges();
        let mut builder = ChartBuilder::on(&plot_area);
        builder
            .caption(&self.title, ("sans-serif", 22))
            .margin(14)
            .x_label_area_size(52)
            .y_label_area_size(96);
        // Pixel coordinates of every kept point per series (None breaks the line).
        let mut pixels: Vec<Vec<Option<(i32, i32)>>> = Vec::new();
        let mut band_pixels: Vec<Option<Vec<(i32, i32)>>> = Vec::new();
        let mut reference_pixels: Vec<(Reference, Pixel, Pixel)> = Vec::new();
        macro_rules! body {
            ($chart:expr) => {{
                let mut chart = $chart.map_err(|e| e.to_string())?;
                chart
                    .configure_mesh()
                    .x_desc(&self.x_label)
                    .y_desc(&self.y_label)
                    .label_style(("sans-serif", 15))
                    .axis_desc_style(("sans-serif", 17))
                    .x_labels(self.x_categories.as_ref().map_or(10, |c| c.len() + 1))
                    .x_label_formatter(&|v| self.x_tick(*v, xs.1 - xs.0))
                    .y_label_formatter(&|v| tick(*v, self.y_scale, ys.1 - ys.0))
                    .light_line_style(RGBColor(235, 235, 235))
                    .draw()
                    .map_err(|e| e.to_string())?;
                let base = plot_area.get_base_pixel();
                let to_px = |x: f64, y: f64| {
                    let p = chart.backend_coord(&(x, y));
                    (p.0 - base.0, p.1 - base.1)
                };
                for r in &self.references {
                    let visible = match r {
                        Reference::Horizontal(y, _) => *y >= ys.0 && *y <= ys.1,
                        Reference::Vertical(x, _) => *x >= xs.0 && *x <= xs.1,
                        Reference::Zone(lo, hi, _) => *hi > ys.0 && *lo < ys.1,
                    };
                    if !visible {
                        continue;
                    }
                    let (a, b) = match r {
                        Reference::Horizontal(y, _) => (to_px(xs.0, *y), to_px(xs.1, *y)),
                        Reference::Vertical(x, _) => (to_px(*x, ys.0), to_px(*x, ys.1)),
                        Reference::Zone(lo, hi, _) => {
                            (to_px(xs.0, hi.min(ys.1)), to_px(xs.1, lo.max(ys.0)))
                        }
                    };
                    reference_pixels.push((r.clone(), a, b));
                }
                for s in &self.series {
                    pixels.push(
                        s.x.iter()
                            .zip(&s.y)
                            .map(|(&x, &y)| self.keep(x, y, xs, ys).then(|| to_px(x, y)))
                            .collect(),
                    );
                    band_pixels.push(s.band.as_ref().map(|(lo, hi)| {
                        let clamp = |v: f64| {
                            if self.y_scale == Scale::Log && (v.is_nan() || v <= 0.0) {
                                ys.0
                            } else {
                                v.clamp(ys.0, ys.1)
                            }
                        };
                        let ok = |x: f64| x.is_finite() && x >= xs.0 && x <= xs.1;
                        let mut poly: Vec<(i32, i32)> =
                            s.x.iter()
                                .zip(hi)
                                .filter(|(x, y)| ok(**x) && y.is_finite())
                                .map(|(&x, &y)| to_px(x, clamp(y)))
                                .collect();
                        poly.extend(
                            s.x.iter()
                                .zip(lo)
                                .rev()
                                .filter(|(x, y)| ok(**x) && !y.is_nan())
                                .map(|(&x, &y)| to_px(x, clamp(y))),
                        );
                        poly
                    }));
                }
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
        // Drawn in pixels on the panel, so the same code serves every coordinate system.
        let grey = RGBColor(90, 90, 90);
        let text = |size| ("sans-serif", size).into_font().color(&grey);
        for (k, (r, a, b)) in reference_pixels.iter().enumerate() {
            let label = match r {
                Reference::Zone(_, _, label) => {
                    plot_area
                        .draw(&Rectangle::new(
                            [*a, *b],
                            RGBColor(120, 120, 120).mix(0.08).filled(),
                        ))
                        .map_err(|e| e.to_string())?;
                    Text::new(label.clone(), (a.0 + 6, a.1 + 4), text(13))
                }
                Reference::Horizontal(_, label) => {
                    dashed_path(&plot_area, &[*a, *b], Dash::Short, grey.stroke_width(1))?;
                    Text::new(label.clone(), (a.0 + 6, a.1 - 16), text(13))
                }
                Reference::Vertical(_, label) => {
                    dashed_path(&plot_area, &[*a, *b], Dash::Short, grey.stroke_width(1))?;
                    // labels of lines near the right edge go to their left
                    let width = 7 * label.chars().count() as i32;
                    let right = plot_area.dim_in_pixel().0 as i32 - 20;
                    let x = if a.0 + 5 + width > right {
                        a.0 - 5 - width
                    } else {
                        a.0 + 5
                    };
                    Text::new(label.clone(), (x, b.1 + 4 + 16 * (k as i32 % 3)), text(13))
                }
            };
            plot_area.draw(&label).map_err(|e| e.to_string())?;
        }
        for (style, band) in self.styles.iter().zip(&band_pixels) {
            let Some(poly) = band else { continue };
            if style.dash.is_some() {
                plot_area
                    .draw(&Polygon::new(poly.clone(), colour(style).mix(0.15)))
                    .map_err(|e| e.to_string())?;
            } else {
                // markers only: the band as error bars (upper ends forward, lower ends reversed)
                let n = poly.len() / 2;
                for (top, bottom) in poly[..n].iter().zip(poly[n..].iter().rev()) {
                    let bar = [*top, *bottom];
                    plot_area
                        .draw(&PathElement::new(
                            bar.to_vec(),
                            colour(style).stroke_width(2),
                        ))
                        .map_err(|e| e.to_string())?;
                    for end in bar {
                        plot_area
                            .draw(&PathElement::new(
                                vec![(end.0 - 5, end.1), (end.0 + 5, end.1)],
                                colour(style).stroke_width(2),
                            ))
                            .map_err(|e| e.to_string())?;
                    }
                }
            }
        }
        for (pts, style) in pixels.iter().zip(&self.styles) {
            let c = colour(style);
            let n_kept = pts.iter().flatten().count();
            if let Some(dash) = style.dash {
                let width = if n_kept > 2000 { 1 } else { 2 };
                for run in pts.split(Option::is_none) {
                    let run: Vec<(i32, i32)> = run.iter().flatten().copied().collect();
                    if run.len() >= 2 {
                        dashed_path(&plot_area, &run, dash, c.stroke_width(width))?;
                    }
                }
            }
            if let Some(m) = style.marker {
                // every point of a sparse series, about 12 of a dense one (staggered per series)
                let kept: Vec<(i32, i32)> = pts.iter().flatten().copied().collect();
                let every = if kept.len() <= 40 || style.dash.is_none() {
                    1
                } else {
                    kept.len() / 12
                };
                let offset = if every > 1 {
                    (style.colour * every / 7) % every
                } else {
                    0
                };
                for p in kept.iter().skip(offset).step_by(every.max(1)) {
                    marker_element(&plot_area, *p, m, c)?;
                }
            }
        }
        self.draw_legend(&legend_area)
    }

    fn draw_legend<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> std::result::Result<(), String>
    where
        DB::ErrorType: 'static,
    {
        let (_, h) = area.dim_in_pixel();
        let entries: Vec<(Vec<String>, Style)> = self
            .series
            .iter()
            .zip(&self.styles)
            .map(|(s, st)| (wrap(&s.name, 34), *st))
            .collect();
        let lines: usize = entries.iter().map(|e| e.0.len()).sum();
        let line_h = ((h as usize).saturating_sub(60) / lines.max(1)).clamp(11, 20) as i32;
        let font = ("sans-serif", (line_h - 4).clamp(10, 15)).into_font();
        let mut y = 48;
        for (text, style) in entries {
            let c = colour(&style);
            let mid = y + line_h / 2 - 1;
            if let Some(d) = style.dash {
                dashed_path(area, &[(8, mid), (48, mid)], d, c.stroke_width(2))?;
            }
            if let Some(m) = style.marker {
                marker_element(area, (28, mid), m, c)?;
            }
            for line in text {
                area.draw(&Text::new(line, (56, y), font.clone()))
                    .map_err(|e| e.to_string())?;
                y += line_h;
            }
            y += 3;
            if y > h as i32 - line_h {
                break;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nine_series_get_nine_colours_and_varying_patterns() {
        let styles: Vec<Style> = (0..9).map(Style::nth).collect();
        let colours: std::collections::BTreeSet<usize> =
            styles.iter().map(|s| s.colour % PALETTE.len()).collect();
        assert_eq!(colours.len(), 9);
        assert!(
            styles
                .windows(2)
                .all(|w| w[0].dash != w[1].dash && w[0].marker != w[1].marker)
        );
    }

    #[test]
    fn log_range_covers_the_data_in_whole_decades() {
        let (lo, hi) = range([3e-7, 0.2, 0.5].into_iter(), Scale::Log);
        assert!((lo - 1e-7).abs() < 1e-22 && (hi - 1.0).abs() < 1e-15);
    }

    #[test]
    fn long_legend_names_wrap_at_spaces() {
        assert_eq!(
            wrap("Monte Carlo upper bound where no path exceeds", 20),
            ["Monte Carlo upper", "bound where no path", "exceeds"]
        );
    }
}
