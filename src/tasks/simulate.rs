//! `maglev simulate`: one passage of the scenario's vehicle over the VFIFE guideway
//! (model-vfife.md §3.6–3.7), written as `timeseries.parquet` and `summary.parquet`.

use std::path::PathBuf;

use serde::Serialize;

use crate::coupled::PassageResult;
use crate::coupled::stats::ChannelSummary;
use crate::error::Result;
use crate::output::parquet::{ColumnData, ColumnSpec, TableWriter};
use crate::output::{Metadata, OutputDir, PER_ROW, RowTable, RunInfo};
use crate::scenario::Scenario;
use crate::scenario::passage::PreparedPassage;
use crate::spectra::Catalogue;
use crate::units::{m_s_to_km_h, unit};

/// A resolved `maglev simulate` request.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulateRequest {
    /// Scenario file.
    pub scenario: PathBuf,
    /// Speed [m/s].
    pub speed_m_s: f64,
    /// Seed of the irregularity realisation (realisation 0); `None` = smooth guideway.
    pub irregularity_seed: Option<u64>,
    /// Realisation index of that seed (reproduces realisation i of a `maglev run`).
    pub realization: u64,
    /// Output folder (created if missing).
    pub out_dir: PathBuf,
    /// Overwrite existing outputs.
    pub force: bool,
}

/// What the passage produced.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulateReport {
    /// The passage.
    pub result: PassageResult,
    /// Scenario name.
    pub scenario_name: String,
    /// Speed [m/s].
    pub speed_m_s: f64,
    /// Relative shift of f₁ caused by `guideway.rotary_inertia_scale` (0 unscaled; §2.9).
    pub inertia_scale_f1_shift: f64,
    /// Files written.
    pub files: Vec<PathBuf>,
}

#[derive(Serialize)]
struct Resolved<'a> {
    scenario: &'a Scenario,
    speed_m_s: f64,
    time_step_s: f64,
    irregularity: &'a str,
    profile_dx_m: Option<f64>,
    taper_length_m: Option<f64>,
}

/// The files of a `maglev simulate` output folder.
const TIMESERIES: &str = "timeseries.parquet";
const SUMMARY: &str = "summary.parquet";

impl SimulateRequest {
    /// Runs the passage and writes the two files.
    pub fn run(&self, catalogue: &Catalogue) -> Result<SimulateReport> {
        let scenario = Scenario::load(&self.scenario)?;
        crate::limits::check_speed_km_h("--speed-km-h", m_s_to_km_h(self.speed_m_s))?;
        let names = [TIMESERIES.to_string(), SUMMARY.to_string()];
        OutputDir::check("--out", &self.out_dir, self.force, &names)?;
        let random = self.irregularity_seed.map(|seed| (seed, self.realization));
        let mut prepared = PreparedPassage::new(&scenario, catalogue, self.speed_m_s, random)?;
        let result = prepared
            .run()
            .map_err(|e| e.named_as(&[("speed", "--speed-km-h")]))?;
        let (profile, dx, taper, md_extra) = (
            &prepared.profile,
            prepared.profile_dx_m,
            prepared.taper_length_m,
            &prepared.metadata,
        );

        let resolved = Resolved {
            scenario: &scenario,
            speed_m_s: self.speed_m_s,
            time_step_s: result.dt_s,
            irregularity: if profile.is_some() {
                "random"
            } else {
                "smooth"
            },
            profile_dx_m: dx,
            taper_length_m: taper,
        };
        let run = RunInfo::new(&scenario.name, &resolved, self.irregularity_seed, 1);
        let f1_shift = crate::guideway::inertia_scale_f1_shift(&scenario.guideway)?;
        let fs = if result.t_s.len() > 1 {
            Some(1.0 / (result.t_s[1] - result.t_s[0]))
        } else {
            None
        };
        let events = result
            .events
            .iter()
            .map(|e| {
                format!(
                    "{} x{} at magnet {} (first t = {:.6} s, x = {:.3} m)",
                    e.kind.as_str(),
                    e.count,
                    e.point,
                    e.first_time_s,
                    e.first_station_m
                )
            })
            .collect::<Vec<_>>()
            .join("; ");
        let fill = |md: &mut Metadata| {
            md.set_f64("speed_m_s", Some(self.speed_m_s))
                .set_f64("time_step_s", Some(result.dt_s))
                .set_f64("fs_hz", fs)
                .set_f64("element_length_m", Some(scenario.guideway.element_length_m))
                .set_f64("inertia_scale_f1_shift", Some(f1_shift))
                .set_f64("start_position_m", Some(result.start_position_m))
                .set("irregularity", resolved.irregularity)
                .set(
                    "events",
                    if events.is_empty() {
                        "none".into()
                    } else {
                        events.clone()
                    },
                );
            for (k, v) in md_extra {
                md.set(k, v.clone());
            }
        };
        let mut md = Metadata::for_run("time_series", &run);
        fill(&mut md);
        // columnar: the time, then every recorded channel with its unit
        let (cols, data): (Vec<ColumnSpec>, Vec<ColumnData>) =
            std::iter::once((ColumnSpec::f64("t_s", unit::S), &result.t_s))
                .chain(
                    result
                        .channels
                        .iter()
                        .zip(&result.data)
                        .map(|(c, d)| (ColumnSpec::f64(&c.name, c.unit), d)),
                )
                .map(|(spec, d)| (spec, ColumnData::F64(d.clone())))
                .unzip();
        let out = OutputDir::begin("--out", &self.out_dir, self.force, &names)?;
        let mut w = TableWriter::create(&out.staged(TIMESERIES), &cols, &md, false)?;
        w.write(data)?;
        w.finish()?;

        let mut md = Metadata::for_run("summary", &run);
        fill(&mut md);
        RowTable::new()
            .text("channel", |s: &ChannelSummary| s.channel.clone())
            .text("quantity_unit", |s| s.quantity_unit.to_string())
            .f64("max", PER_ROW, |s| s.max)
            .f64("min", PER_ROW, |s| s.min)
            .f64("mean", PER_ROW, |s| s.mean)
            .f64("rms", PER_ROW, |s| s.rms)
            .write(&out.staged(SUMMARY), &result.summary(), &md, false)?;
        let files = vec![out.final_path(TIMESERIES), out.final_path(SUMMARY)];
        out.commit()?;
        Ok(SimulateReport {
            result,
            scenario_name: scenario.name,
            speed_m_s: self.speed_m_s,
            inertia_scale_f1_shift: f1_shift,
            files,
        })
    }
}

impl SimulateReport {
    /// Headline maxima (mm, ‰ = mrad and km/h only in this printed table, labelled) and warnings.
    pub fn render(&self) -> String {
        let r = &self.result;
        let mut s = format!(
            "{} at {:.1} km/h: Δt = {:.4e} s, {} steps ({} of the vehicle), {} samples\n",
            self.scenario_name,
            m_s_to_km_h(self.speed_m_s),
            r.dt_s,
            r.steps,
            r.vehicle_steps,
            r.t_s.len()
        );
        if self.inertia_scale_f1_shift != 0.0 {
            s.push_str(&format!(
                "rotary inertia scaled (guideway.rotary_inertia_scale): f₁ moves by {:+.4} %\n",
                100.0 * self.inertia_scale_f1_shift
            ));
        }
        let sum = r.summary();
        let get = |name: &str| sum.iter().find(|c| c.channel == name);
        s.push_str("span  min mid u_y [mm]  max |mid accel| [m/s^2]  max |end rotation| [mrad]\n");
        let mut k = 1;
        while let Some(d) = get(&format!("span{k}_mid_disp_m")) {
            let a = get(&format!("span{k}_mid_accel_m_s2"))
                .map_or(0.0, |a| a.max.abs().max(a.min.abs()));
            let rot = [
                format!("span{k}_start_rot_rad"),
                format!("span{k}_end_rot_rad"),
            ]
            .iter()
            .filter_map(|n| get(n))
            .map(|c| c.max.abs().max(c.min.abs()))
            .fold(0.0, f64::max);
            s.push_str(&format!(
                "{k:>4}  {:>17.4}  {a:>23.4}  {:>25.4}\n",
                d.min * 1e3,
                rot * 1e3
            ));
            k += 1;
        }
        if let Some(a) = get("car_accel_m_s2") {
            s.push_str(&format!(
                "carriage: max |accel| {:.4} m/s^2\n",
                a.max.abs().max(a.min.abs())
            ));
        }
        let magnets: Vec<_> = sum
            .iter()
            .filter(|c| c.channel.ends_with("_gap_dev_m"))
            .collect();
        if !magnets.is_empty() {
            let lo = magnets.iter().map(|c| c.min).fold(f64::MAX, f64::min);
            let hi = magnets.iter().map(|c| c.max).fold(f64::MIN, f64::max);
            let cur = sum
                .iter()
                .filter(|c| c.channel.ends_with("_current_a"))
                .map(|c| c.max)
                .fold(f64::MIN, f64::max);
            s.push_str(&format!(
                "magnets: gap deviation [{:.4}, {:.4}] mm, max current {cur:.3} A\n",
                lo * 1e3,
                hi * 1e3
            ));
        }
        for e in &r.events {
            s.push_str(&format!(
                "warning: {} in {} steps at magnet {} (first at t = {:.6} s, x = {:.3} m)\n",
                e.kind.as_str(),
                e.count,
                e.point,
                e.first_time_s,
                e.first_station_m
            ));
        }
        for f in &self.files {
            s.push_str(&format!("wrote {}\n", f.display()));
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scenario(name: &str) -> PathBuf {
        PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("scenarios")
            .join(name)
    }

    #[test]
    fn writes_timeseries_and_summary() {
        let dir = tempfile::tempdir().unwrap();
        let req = SimulateRequest {
            scenario: scenario("validation-moving-force-1span.toml"),
            speed_m_s: 616.6 / 3.6,
            irregularity_seed: None,
            realization: 0,
            out_dir: dir.path().to_path_buf(),
            force: false,
        };
        let rep = req.run(&Catalogue::discover(None).unwrap()).unwrap();
        let ts = crate::output::column_names(&dir.path().join("timeseries.parquet")).unwrap();
        for c in [
            "t_s",
            "span1_mid_disp_m",
            "span1_mid_accel_m_s2",
            "span1_start_rot_rad",
            "span1_end_rot_rad",
        ] {
            assert!(ts.iter().any(|n| n == c), "{c} missing");
        }
        let sum = crate::output::column_names(&dir.path().join("summary.parquet")).unwrap();
        for c in ["channel", "max", "min", "mean", "rms"] {
            assert!(sum.iter().any(|n| n == c), "{c} missing");
        }
        // α = 0.5 undamped-ish peak ≈ 1.7 × static 1.933 mm (Frýba test covers the accuracy).
        let min = rep.result.summary()[0].min;
        assert!(min < -3.0e-3 && min > -3.5e-3, "{min}");
        assert!(rep.render().contains("wrote"));
        assert_eq!(
            req.run(&Catalogue::discover(None).unwrap())
                .unwrap_err()
                .exit_code(),
            2
        );
    }

    #[test]
    fn seed_without_irregularity_section_is_a_user_error() {
        let dir = tempfile::tempdir().unwrap();
        let req = SimulateRequest {
            scenario: scenario("validation-moving-force-1span.toml"),
            speed_m_s: 100.0,
            irregularity_seed: Some(1),
            realization: 0,
            out_dir: dir.path().to_path_buf(),
            force: false,
        };
        let e = req.run(&Catalogue::discover(None).unwrap()).unwrap_err();
        assert_eq!(e.exit_code(), 2);
        assert!(e.to_string().contains("irregularity"), "{e}");
    }
}

#[cfg(test)]
mod rough_tests {
    use super::*;

    /// A rough one-span passage: the same seed reproduces the run bit for bit, another seed
    /// changes it, and the profile reaches the magnets.
    #[test]
    fn rough_passage_is_reproducible_per_seed() {
        let base =
            PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenarios/lowspeed-tongji-5span.toml");
        let text = std::fs::read_to_string(base)
            .unwrap()
            .replace("spans = 5", "spans = 1")
            .replace("lambda_max_m = 80.0", "lambda_max_m = 10.0")
            .replace("free_vibration_s = 1.0", "free_vibration_s = 0.1");
        let dir = tempfile::tempdir().unwrap();
        let scen = dir.path().join("rough.toml");
        std::fs::write(&scen, text).unwrap();
        let cat = Catalogue::discover(None).unwrap();
        let run = |seed: u64, sub: &str| {
            SimulateRequest {
                scenario: scen.clone(),
                speed_m_s: 100.0 / 3.6,
                irregularity_seed: Some(seed),
                realization: 0,
                out_dir: dir.path().join(sub),
                force: false,
            }
            .run(&cat)
            .unwrap()
        };
        let (a, b, c) = (run(7, "a"), run(7, "b"), run(8, "c"));
        assert_eq!(a.result, b.result);
        assert_ne!(a.result.data, c.result.data);
        // The profile acts on the gaps (on a smooth guideway they move only by the deflection).
        let gap = a.result.channel("magnet1_gap_dev_m").unwrap();
        assert!(gap.iter().any(|g| g.abs() > 1e-6));
        let rec =
            crate::output::read_record(&dir.path().join("a/timeseries.parquet"), &["t_s"]).unwrap();
        assert_eq!(rec.columns[0].len(), a.result.t_s.len());
    }

    /// Coarse vehicle steps on the rigid ground ahead of the guideway (PassageConfig::
    /// rigid_ground_multirate) against Δt throughout, on the bundled car over a random profile
    /// (two spans to keep the test short) at 100 km/h. Inside the analysis window (from the end
    /// of the taper on) every channel's RMS agrees to 1e-4: a tenth of the standard error of a mean
    /// RMS over 10⁴ passages whose RMS varies by ≥ 10 %; no sample differs by more than 1 % of
    /// its channel's RMS. Measured on the bundled 5 spans (`benches/multirate_window.sh`):
    /// ≤ 1.3e-5 and ≤ 1.04e-3.
    #[test]
    fn coarse_lead_in_steps_leave_the_analysis_window_unchanged() {
        let text = crate::tasks::run::DEFAULT_SCENARIO
            .replace("spans = 5", "spans = 2")
            .replace("free_vibration_s = 1.0", "free_vibration_s = 0.3");
        let mut scenario = Scenario::parse(std::path::Path::new("two-span.toml"), &text).unwrap();
        let cat = Catalogue::bundled().unwrap();
        let v = 100.0 / 3.6;
        let mut passage = |multirate: bool| {
            scenario.simulation.rigid_ground_multirate = multirate;
            PreparedPassage::new(&scenario, &cat, v, Some((11, 0)))
                .unwrap()
                .run()
                .unwrap()
        };
        let (coarse, fine) = (passage(true), passage(false));
        assert_eq!(coarse.t_s, fine.t_s);
        assert_eq!(fine.vehicle_steps, fine.steps);
        assert!(
            coarse.vehicle_steps < fine.steps * 3 / 4,
            "{} of {} steps",
            coarse.vehicle_steps,
            fine.steps
        );
        let k0 = fine.t_s.partition_point(|&t| t < 2.0 * 80.0 / v);
        for (c, (a, b)) in fine.channels.iter().zip(coarse.data.iter().zip(&fine.data)) {
            let (a, b) = (&a[k0..], &b[k0..]);
            let rms = |x: &[f64]| (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt();
            let (ra, rb) = (rms(a), rms(b));
            assert!((ra - rb).abs() <= 1e-4 * rb, "{}: RMS {ra} vs {rb}", c.name);
            let worst = a
                .iter()
                .zip(b)
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f64::max);
            assert!(worst <= 1e-2 * rb, "{}: {worst} vs RMS {rb}", c.name);
        }
    }
}
