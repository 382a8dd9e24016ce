//! `maglev modes`: natural frequencies of the discretised bare spans and of the coupled
//! linearised system with the car frozen at a position (model-vfife.md §5; `modes.parquet`,
//! analysis.md §16).

use std::path::PathBuf;

use serde::Serialize;

use crate::coupled::{FrozenModes, frozen_car_modes};
use crate::error::Result;
use crate::guideway::{BareMode, BareModeKind, GuidewayParams, SpanModel};
use crate::output::parquet::check_output_path;
use crate::output::{Metadata, RowTable, RunInfo};
use crate::scenario::Scenario;
use crate::units::unit;

/// Bare modes listed per span.
pub const BARE_MODES_LISTED: usize = 10;
/// Sine modes of the loaded span in the frozen system (spec §5: 8).
pub const FROZEN_BEAM_MODES: usize = 8;

/// A resolved `maglev modes` request.
#[derive(Debug, Clone, PartialEq)]
pub struct ModesRequest {
    /// Scenario file.
    pub scenario: PathBuf,
    /// Car-centre position [m]; default: centre of the middle span ⌈N_s/2⌉.
    pub car_position_m: Option<f64>,
    /// Output Parquet file, if any.
    pub out: Option<PathBuf>,
    /// Overwrite an existing output.
    pub force: bool,
}

/// One row of `modes.parquet`.
#[derive(Debug, Clone, PartialEq)]
pub struct ModeRow {
    /// `bare` or `loaded`.
    pub configuration: &'static str,
    /// Span (1-based).
    pub span: usize,
    /// bare: `bending` | `axial`; loaded: `beam` | `vehicle`.
    pub kind: &'static str,
    /// 1-based within its kind, ascending frequency.
    pub mode: usize,
    /// Natural frequency [Hz].
    pub frequency_hz: f64,
    /// Damping ratio (bare: a₀/(2ω) of mass-proportional damping).
    pub damping_ratio: f64,
    /// Car-centre position (loaded rows) [m].
    pub car_position_m: Option<f64>,
}

#[derive(Serialize)]
struct Resolved<'a> {
    scenario: &'a Scenario,
    car_position_m: Option<f64>,
    frozen_beam_modes: usize,
}

/// The middle span ⌈N_s/2⌉ (1-based): where the car is frozen by default (model-vfife.md §5) and
/// the span a model comparison looks at.
pub(crate) fn middle_span(gp: &GuidewayParams) -> usize {
    gp.spans.div_ceil(2)
}

/// Default car-centre position: the centre of the middle span, (⌈N_s/2⌉ − ½)L.
pub(crate) fn default_car_position_m(gp: &GuidewayParams) -> f64 {
    (middle_span(gp) as f64 - 0.5) * gp.span_length_m
}

/// Damping ratio ζ = a₀/(2ω) of a bare mode at `frequency_hz` under mass-proportional damping
/// (model-vfife.md §2.8).
pub(crate) fn bare_damping_ratio(gp: &GuidewayParams, frequency_hz: f64) -> f64 {
    gp.a0_per_s() / (4.0 * std::f64::consts::PI * frequency_hz)
}

fn bare_rows(modes: &[BareMode], gp: &GuidewayParams) -> Vec<ModeRow> {
    let mut rows = Vec::new();
    for span in 1..=gp.spans {
        let (mut nb, mut na) = (0, 0);
        for m in modes.iter().take(BARE_MODES_LISTED) {
            let n = match m.kind {
                BareModeKind::Bending => &mut nb,
                BareModeKind::Axial => &mut na,
            };
            *n += 1;
            rows.push(ModeRow {
                configuration: "bare",
                span,
                kind: m.kind.as_str(),
                mode: *n,
                frequency_hz: m.frequency_hz,
                damping_ratio: bare_damping_ratio(gp, m.frequency_hz),
                car_position_m: None,
            });
        }
    }
    rows
}

fn loaded_rows(f: &FrozenModes) -> Vec<ModeRow> {
    let (mut nb, mut nv) = (0, 0);
    f.modes
        .iter()
        .map(|m| {
            let n = match m.kind {
                crate::coupled::FrozenModeKind::Beam => &mut nb,
                crate::coupled::FrozenModeKind::Vehicle => &mut nv,
            };
            *n += 1;
            ModeRow {
                configuration: "loaded",
                span: f.span,
                kind: m.kind.as_str(),
                mode: *n,
                frequency_hz: m.frequency_hz,
                damping_ratio: m.damping_ratio,
                car_position_m: Some(f.car_position_m),
            }
        })
        .collect()
}

/// What `maglev modes` found.
#[derive(Debug, Clone, PartialEq)]
pub struct ModesReport {
    /// All rows (bare first).
    pub rows: Vec<ModeRow>,
    /// Loaded first frequency (largest share in beam mode 1), if the vehicle is the car.
    pub loaded_first: Option<(f64, f64)>,
}

impl ModesRequest {
    /// Computes the modes and writes the file if asked.
    pub fn run(&self) -> Result<ModesReport> {
        let scenario = Scenario::load(&self.scenario)?;
        if let Some(out) = &self.out {
            check_output_path(out, self.force)?;
        }
        let gp = &scenario.guideway;
        let bare = SpanModel::new(gp)
            .map_err(|e| e.in_file(&scenario.path))?
            .bare_modes()?;
        let mut rows = bare_rows(&bare, gp);
        let mut loaded_first = None;
        let position = self
            .car_position_m
            .unwrap_or_else(|| default_car_position_m(gp));
        let car_position = scenario.maglev_car().map(|_| position);
        if let Some(car) = scenario.maglev_car() {
            let f = frozen_car_modes(gp, car, position, FROZEN_BEAM_MODES)?;
            loaded_first = f.loaded_first().map(|m| (m.frequency_hz, m.damping_ratio));
            rows.extend(loaded_rows(&f));
        }
        if let Some(out) = &self.out {
            let run = RunInfo::new(
                &scenario.name,
                &Resolved {
                    scenario: &scenario,
                    car_position_m: car_position,
                    frozen_beam_modes: FROZEN_BEAM_MODES,
                },
                None,
                1,
            );
            let md = Metadata::for_run("modes", &run);
            RowTable::new()
                .text("configuration", |r: &ModeRow| r.configuration.to_string())
                .i64("span", |r| r.span as i64)
                .text("kind", |r| r.kind.to_string())
                .i64("mode", |r| r.mode as i64)
                .f64("frequency_hz", unit::HZ, |r| r.frequency_hz)
                .f64("damping_ratio", unit::ONE, |r| r.damping_ratio)
                .f64_opt("car_position_m", unit::M, |r| r.car_position_m)
                .write(out, &rows, &md, self.force)?;
        }
        Ok(ModesReport { rows, loaded_first })
    }
}

impl ModesReport {
    /// The table as text (span 1 only for the identical bare spans).
    pub fn render(&self) -> String {
        let mut s = String::from(
            "configuration  span  kind      mode  frequency [Hz]  damping ratio  car position [m]\n",
        );
        for r in self
            .rows
            .iter()
            .filter(|r| r.configuration == "loaded" || r.span == 1)
        {
            s.push_str(&format!(
                "{:<13}  {:>4}  {:<8}  {:>4}  {:>14.4}  {:>13.4}  {}\n",
                r.configuration,
                r.span,
                r.kind,
                r.mode,
                r.frequency_hz,
                r.damping_ratio,
                r.car_position_m
                    .map_or("-".to_string(), |x| format!("{x:.3}"))
            ));
        }
        if let Some((f, z)) = self.loaded_first {
            s.push_str(&format!(
                "loaded first frequency: {f:.4} Hz (damping ratio {z:.4})\n"
            ));
        }
        s.push_str("(bare spans are identical; span 1 shown, all spans in the file)\n");
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scenario() -> PathBuf {
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenarios/lowspeed-tongji-5span.toml")
    }

    #[test]
    fn writes_bare_and_loaded_modes() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("modes.parquet");
        let req = ModesRequest {
            scenario: scenario(),
            car_position_m: None,
            out: Some(out.clone()),
            force: false,
        };
        let rep = req.run().unwrap();
        let (f, _) = rep.loaded_first.unwrap();
        assert!((f - 6.67).abs() < 0.0667, "{f}");
        let bare1 = rep
            .rows
            .iter()
            .find(|r| r.configuration == "bare" && r.kind == "bending" && r.mode == 1)
            .unwrap();
        assert!((bare1.frequency_hz - 7.131).abs() < 0.001);
        assert!(rep.rows.iter().any(|r| r.kind == "axial"));
        assert!(out.exists());
        let names = crate::output::column_names(&out).unwrap();
        for c in [
            "configuration",
            "span",
            "kind",
            "mode",
            "frequency_hz",
            "damping_ratio",
            "car_position_m",
        ] {
            assert!(names.iter().any(|n| n == c), "{c} missing");
        }
        // No overwrite without force.
        assert_eq!(req.run().unwrap_err().exit_code(), 2);
    }
}
