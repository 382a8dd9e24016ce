//! `maglev stability`: the eigenvalue scan and critical speeds of a curved-track scenario
//! ([`crate::curved::stability`]), printed like the paper's Tables 3–8 and written to
//! `eigenvalues.parquet` and `critical_speeds.parquet` (analysis.md §16).

use std::path::{Path, PathBuf};

use crate::curved::critical::CriticalEvent;
use crate::curved::scenario::CurvedScenario;
use crate::curved::stability::{EigenRow, StabilityResult, SweepReport, stability};
use crate::error::Result;
use crate::output::{Metadata, OutputDir, RowTable, RunInfo};
use crate::units::{m_s_to_km_h, unit};

/// The files of a stability folder.
const STABILITY_FILES: [&str; 2] = ["eigenvalues.parquet", "critical_speeds.parquet"];

/// A `maglev stability` request.
#[derive(Debug, Clone, PartialEq)]
pub struct StabilityRequest {
    /// Curved-track scenario file.
    pub scenario: PathBuf,
    /// Output folder of the two tables (none: print only).
    pub out_dir: Option<PathBuf>,
    /// Overwrite an existing output folder.
    pub force: bool,
}

/// What `maglev stability` found, with the scenario it is about.
#[derive(Debug, Clone, PartialEq)]
pub struct StabilityReport {
    /// The scenario.
    pub scenario: CurvedScenario,
    /// Eigenvalues and critical-speed reports.
    pub result: StabilityResult,
}

impl StabilityRequest {
    /// Loads the scenario, checks the output folder, scans and writes the tables.
    pub fn run(&self) -> Result<StabilityReport> {
        let scenario = CurvedScenario::load(&self.scenario)?;
        let names = STABILITY_FILES.map(String::from);
        if let Some(dir) = &self.out_dir {
            OutputDir::check("--out", dir, self.force, &names)?;
        }
        let result = stability(&scenario)?;
        if let Some(dir) = &self.out_dir {
            OutputDir::write_with("--out", dir, self.force, &names, |d| {
                write_stability(&result, &scenario, d, false)
            })?;
        }
        Ok(StabilityReport { scenario, result })
    }
}

fn arrow(e: &CriticalEvent) -> &'static str {
    use crate::curved::critical::Crossing::*;
    match e.direction {
        StableToUnstable => "stable->unstable",
        UnstableToStable => "unstable->stable",
        Lost => "lost",
        Appears => "appears",
        Touches => "touches",
    }
}

impl StabilityReport {
    /// A table like the paper's Tables 3–8: one line per (sweep value, axis) with the status at
    /// V = 0 and every event (km/h, 3 decimals).
    pub fn render(&self) -> String {
        let scenario = &self.scenario;
        let sweep_key = scenario.sweep.as_ref().map(|s| s.parameter.as_str());
        let mut out = format!(
            "scenario {} ({} mode), scan 0-{:.1} km/h step {:.3} km/h\n",
            scenario.name,
            scenario.model.mode.name(),
            m_s_to_km_h(scenario.grid.v_max_m_s()),
            m_s_to_km_h(scenario.grid.dv_m_s())
        );
        out += &format!(
            "{:>12} | {:<8} | {:<15} | events (speed km/h)\n",
            sweep_key.unwrap_or("-"),
            "axis",
            "at V = 0"
        );
        for r in &self.result.reports {
            let events: Vec<String> = r
                .report
                .events
                .iter()
                .map(|e| {
                    let omega = e
                        .omega_rad_s
                        .map(|w| format!(", omega {w:.3} rad/s"))
                        .unwrap_or_default();
                    format!(
                        "{} {} {:.3}{omega}",
                        e.kind.name(),
                        arrow(e),
                        m_s_to_km_h(e.speed_m_s)
                    )
                })
                .collect();
            out += &format!(
                "{:>12} | {:<8} | {:<15} | {}\n",
                r.sweep_value.map_or("-".into(), |v| format!("{v}")),
                r.report.axis.name(),
                r.report.status_at_v0.name(),
                if events.is_empty() {
                    "no crossing in the scanned range".to_string()
                } else {
                    events.join("; ")
                }
            );
            for note in &r.report.notes {
                out += &format!("{:>12} | note: {note}\n", "");
            }
        }
        out
    }
}

/// Unit of a swept key's column.
fn sweep_unit(parameter: &str) -> &'static str {
    match parameter {
        "bank_deg" | "slope_deg" => "deg",
        "kp_v_m" => "V/m",
        "horizontal_radius_m" | "vertical_radius_m" => unit::M,
        _ => unit::ONE,
    }
}

/// One row of `critical_speeds.parquet`: an event of one axis at one sweep value, or `None` for
/// an axis without any.
type CriticalRow<'a> = (&'a SweepReport, Option<&'a CriticalEvent>);

/// Writes `eigenvalues.parquet` and `critical_speeds.parquet` into `out_dir`.
///
/// An axis without any event gets one row with `kind` = `direction` = `none` and null speeds, so
/// its `status_at_v0` is recorded.
pub fn write_stability(
    result: &StabilityResult,
    scenario: &CurvedScenario,
    out_dir: &Path,
    force: bool,
) -> Result<()> {
    let mode = scenario.model.mode.name().to_string();
    let sweep = scenario.sweep.as_ref();
    let info = RunInfo::new(&scenario.name, scenario, None, 0);

    let eigenvalues = RowTable::new()
        .f64("speed_km_h", unit::KM_PER_H, |r: &EigenRow| r.speed_km_h)
        .text("axis", |r| r.axis.name().to_string())
        .text("mode", |_| mode.clone())
        .i64("eig_index", |r| r.eig_index)
        .f64("re", "1/s", |r| r.re)
        .f64("im", "1/s", |r| r.im);
    let eigenvalues = match sweep {
        Some(s) => eigenvalues.f64(&s.parameter, sweep_unit(&s.parameter), |r| {
            r.sweep_value.unwrap_or(f64::NAN)
        }),
        None => eigenvalues,
    };
    eigenvalues.write(
        &out_dir.join("eigenvalues.parquet"),
        &result.eigenvalues,
        &Metadata::for_run("eigenvalues", &info),
        force,
    )?;

    let rows: Vec<CriticalRow> = result
        .reports
        .iter()
        .flat_map(|r| {
            if r.report.events.is_empty() {
                vec![(r, None)]
            } else {
                r.report.events.iter().map(|e| (r, Some(e))).collect()
            }
        })
        .collect();
    let speed = |f: fn(&CriticalEvent) -> Option<f64>| move |r: &CriticalRow| r.1.and_then(f);
    let critical = RowTable::new()
        .text("axis", |r: &CriticalRow| r.0.report.axis.name().into())
        .text("mode", |_| mode.clone())
        .text("kind", |r| r.1.map_or("none", |e| e.kind.name()).into())
        .text("direction", |r| {
            r.1.map_or("none", |e| e.direction.name()).into()
        })
        .f64_opt(
            "speed_km_h",
            unit::KM_PER_H,
            speed(|e| Some(m_s_to_km_h(e.speed_m_s))),
        )
        .f64_opt("speed_m_s", unit::M_PER_S, speed(|e| Some(e.speed_m_s)))
        .f64_opt("omega_rad_s", unit::RAD_PER_S, speed(|e| e.omega_rad_s))
        .f64_opt(
            "closed_form_speed_km_h",
            unit::KM_PER_H,
            speed(|e| e.closed_form_speed_m_s.map(m_s_to_km_h)),
        )
        .text("status_at_v0", |r| r.0.report.status_at_v0.name().into());
    let critical = match sweep {
        Some(s) => critical.f64(&s.parameter, sweep_unit(&s.parameter), |r| {
            r.0.sweep_value.unwrap_or(f64::NAN)
        }),
        None => critical,
    };
    critical.write(
        &out_dir.join("critical_speeds.parquet"),
        &rows,
        &Metadata::for_run("critical_speeds", &info),
        force,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::curved::scenario::bundled as scenario;
    use crate::output::column_names;

    #[test]
    fn stability_writes_both_tables_with_the_sweep_column() {
        let s = scenario("curved_vertical_downforce_sweep.toml");
        let result = stability(&s).unwrap();
        // 5 sweep values × 2 axes; the lateral single magnet has no equilibrium (no eigen rows).
        assert_eq!(result.reports.len(), 10);
        assert_eq!(result.eigenvalues.len(), 5 * s.grid.len() * 2);
        assert!(
            StabilityReport {
                scenario: s.clone(),
                result: result.clone(),
            }
            .render()
            .contains("static stable->unstable 283.540")
        );
        let dir = tempfile::tempdir().unwrap();
        write_stability(&result, &s, dir.path(), false).unwrap();
        let cols = column_names(&dir.path().join("critical_speeds.parquet")).unwrap();
        for c in [
            "axis",
            "kind",
            "direction",
            "speed_km_h",
            "speed_m_s",
            "omega_rad_s",
            "closed_form_speed_km_h",
            "status_at_v0",
            "c_z",
        ] {
            assert!(cols.iter().any(|x| x == c), "{c} missing from {cols:?}");
        }
        let cols = column_names(&dir.path().join("eigenvalues.parquet")).unwrap();
        assert_eq!(
            cols,
            ["speed_km_h", "axis", "mode", "eig_index", "re", "im", "c_z"]
        );
        // Existing outputs need --force.
        assert!(write_stability(&result, &s, dir.path(), false).is_err());
    }
}
