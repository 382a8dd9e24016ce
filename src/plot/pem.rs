//! Plots of `maglev pem`: σ(t) per channel (with the Monte Carlo band of a comparison), and the
//! evolutionary PSD as a time–frequency map.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::draw::{Panel, Scale, Series};
use super::{Figure, Table, column, groups, pick, read_table};
use crate::error::{Error, Result};

/// Time columns of the map at most (SVG size).
const MAP_TIMES: usize = 100;

/// σ(t) per channel from a `sigma.parquet`/`sigma_mc.parquet` table; with `mc` (a
/// `sigma_mc.parquet` table) its σ and χ² band beside, channel by channel.
pub(super) fn sigma_figures(t: &Table, mc: Option<&Table>) -> Result<Vec<Figure>> {
    let (ts, sigma) = (column(t, "t_s")?, column(t, "sigma")?);
    let mc_groups = mc.map(|m| (m, groups(m, &["channel"])));
    let units = t.text.get("quantity_unit");
    let mut figures = Vec::new();
    for (channel, rows) in groups(t, &["channel"]) {
        let unit = units.map_or(String::new(), |u| u[rows[0]].clone());
        let mut fig = Figure::new(
            format!("{channel}: standard deviation σ(t)"),
            "t [s]".into(),
            format!("σ [{unit}]"),
            Scale::Linear,
            Scale::Linear,
        );
        if let Some((m, g)) = &mc_groups
            && let Some((_, r)) = g.iter().find(|(c, _)| *c == channel)
        {
            let n = column(m, "n")?.first().copied().unwrap_or(0.0);
            fig.add(Series {
                name: format!("Monte Carlo ({n} passages, 95 % χ² band)"),
                x: pick(column(m, "t_s")?, r),
                y: pick(column(m, "sigma")?, r),
                band: Some((
                    pick(column(m, "sigma_low")?, r),
                    pick(column(m, "sigma_high")?, r),
                )),
            });
        }
        let name = if t.metadata.get("file_kind").map(String::as_str) == Some("pem_sigma_mc") {
            "Monte Carlo"
        } else {
            "pseudo-excitation"
        };
        fig.add(Series {
            name: name.into(),
            x: pick(ts, &rows),
            y: pick(sigma, &rows),
            band: None,
        });
        figures.push(fig);
    }
    Ok(figures)
}

/// σ(t) of `sigma_path` with the Monte Carlo band of `mc_path`, to `out`.
pub fn plot_sigma_compare(sigma_path: &Path, mc_path: &Path, out: &Path) -> Result<()> {
    let (t, m) = (read_table(sigma_path)?, read_table(mc_path)?);
    super::draw::render_grid(&sigma_figures(&t, Some(&m))?, out)
}

/// One channel's evolutionary PSD: cells (t, line) coloured by log₁₀ S.
pub(super) struct Map {
    title: String,
    /// Time column edges.
    t_edges: Vec<f64>,
    /// Per line: (f_lo, f_hi).
    bands: Vec<(f64, f64)>,
    /// `log_psd[j][l]`, clipped to six decades below the maximum.
    log_psd: Vec<Vec<f64>>,
    range: (f64, f64),
}

/// The maps of an `evolutionary_psd.parquet`, one per channel.
pub(super) fn epsd_maps(t: &Table) -> Result<Vec<Map>> {
    let (ts, f, bw, p) = (
        column(t, "t_s")?,
        column(t, "frequency_hz")?,
        column(t, "bandwidth_hz")?,
        column(t, "psd")?,
    );
    let mut maps = Vec::new();
    for (channel, rows) in groups(t, &["channel"]) {
        // rows are ordered by time, then line
        let t0 = ts[rows[0]];
        let lines = rows
            .iter()
            .take_while(|&&i| ts[i].to_bits() == t0.to_bits())
            .count();
        if lines == 0 || rows.len() % lines != 0 {
            return Err(Error::invalid(
                "plot input",
                channel,
                "evolutionary PSD rows are not a full time × line grid",
            ));
        }
        let times = rows.len() / lines;
        let step = times.div_ceil(MAP_TIMES).max(1);
        let bands: Vec<(f64, f64)> = rows[..lines]
            .iter()
            .map(|&i| (f[i] - 0.5 * bw[i], f[i] + 0.5 * bw[i]))
            .collect();
        let mut t_edges = Vec::new();
        let mut log_psd = Vec::new();
        for j in (0..times).step_by(step) {
            t_edges.push(ts[rows[j * lines]]);
            // the largest PSD over the decimated block, per line
            let block: Vec<f64> = (0..lines)
                .map(|l| {
                    (j..(j + step).min(times))
                        .map(|jj| p[rows[jj * lines + l]])
                        .fold(0.0, f64::max)
                })
                .collect();
            log_psd.push(
                block
                    .iter()
                    .map(|v| v.max(1e-300).log10())
                    .collect::<Vec<f64>>(),
            );
        }
        t_edges.push(ts[rows[(times - 1) * lines]]);
        let hi = log_psd.iter().flatten().copied().fold(f64::MIN, f64::max);
        let unit = t
            .text
            .get("psd_unit")
            .map_or(String::new(), |u| u[rows[0]].clone());
        maps.push(Map {
            title: format!("{channel}: evolutionary PSD log10 S(t, f) [{unit}]"),
            t_edges,
            bands,
            log_psd,
            range: (hi - 6.0, hi),
        });
    }
    Ok(maps)
}

/// Dark blue → green → yellow, for s in [0, 1].
fn colour(s: f64) -> RGBColor {
    const STOPS: [(f64, f64, f64); 5] = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    let x = s.clamp(0.0, 1.0) * (STOPS.len() - 1) as f64;
    let i = (x.floor() as usize).min(STOPS.len() - 2);
    let w = x - i as f64;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    let mix = |p: f64, q: f64| (p + w * (q - p)).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

impl Panel for Map {
    fn draw_panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> std::result::Result<(), String>
    where
        DB::ErrorType: 'static,
    {
        let f_hi = self.bands.iter().map(|b| b.1).fold(0.0, f64::max);
        let f_lo = self
            .bands
            .iter()
            .map(|b| b.0)
            .fold(f64::MAX, f64::min)
            .max(0.0);
        let (t0, t1) = (self.t_edges[0], *self.t_edges.last().expect("two edges"));
        let mut chart = ChartBuilder::on(area)
            .caption(&self.title, ("sans-serif", 22))
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(70)
            .build_cartesian_2d(t0..t1.max(t0 + 1e-9), f_lo..f_hi)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc("t [s]")
            .y_desc("f [Hz]")
            .label_style(("sans-serif", 15))
            .disable_mesh()
            .draw()
            .map_err(|e| e.to_string())?;
        let (lo, hi) = self.range;
        let cells = self.log_psd.iter().enumerate().flat_map(|(j, row)| {
            let (ta, tb) = (self.t_edges[j], self.t_edges[j + 1]);
            row.iter().zip(&self.bands).map(move |(v, (fa, fb))| {
                let c = colour((v - lo) / (hi - lo));
                Rectangle::new([(ta, *fa), (tb, *fb)], c.filled())
            })
        });
        chart.draw_series(cells).map_err(|e| e.to_string())?;
        area.present().map_err(|e| e.to_string())
    }
}
