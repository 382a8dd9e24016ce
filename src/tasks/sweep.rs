//! `maglev sweep`: passages over a dense speed grid — smooth, or a few random realisations per
//! speed — reduced to the barrier peak of every analysed channel, its dynamic amplification
//! against the quasi-static response and its time (analysis.md §1.1), written as `sweep.parquet`
//! with resonance-map plots on which the theoretical resonance speeds v = f₁·d/k are marked.
//!
//! Passages run in parallel over (speed, realisation); each is reduced to its peaks where it ran
//! and the reductions are combined in index order, so the output is identical for any thread
//! count. Realisation i of seed S is `realization_rng(S, i)` at every speed (common random
//! numbers), the same passage as `maglev simulate --irregularity-seed S --realization i`.

use std::path::PathBuf;

use rayon::prelude::*;
use serde::Serialize;

use super::Progress;
use crate::analysis::modal::peak::parabolic_offset;
use crate::coupled::PassageResult;
use crate::error::{Error, Result};
use crate::guideway::GuidewayParams;
use crate::guideway::moving_load_series::{SpanResponse, static_response};
use crate::output::parquet::check_output_path;
use crate::output::{Metadata, PER_ROW, RowTable, RunInfo};
use crate::scenario::passage::PreparedPassage;
use crate::scenario::{Barrier, Scenario, VehicleConfig};
use crate::spectra::Catalogue;
use crate::units::{km_h_to_m_s, m_s_to_km_h, speed_label_km_h, unit};
use crate::vehicle::Rail;

/// Most speeds one sweep may hold.
const MAX_SPEEDS: usize = 100_000;

/// Speeds FROM, FROM + STEP, … up to TO (inclusive within round-off) [km/h].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SpeedGrid {
    /// First speed [km/h].
    pub from_km_h: f64,
    /// Last speed [km/h].
    pub to_km_h: f64,
    /// Step [km/h].
    pub step_km_h: f64,
}

impl SpeedGrid {
    /// Parses `FROM:TO:STEP` (km/h; 0 < FROM ≤ TO, STEP > 0); errors name `--speeds`.
    pub fn parse(s: &str) -> Result<Self> {
        let bad = |why: &str| Error::invalid("--speeds", s, why.to_string());
        let parts: Vec<&str> = s.split(':').collect();
        let [a, b, c] = parts[..] else {
            return Err(bad("must be FROM:TO:STEP in km/h, e.g. 20:500:1"));
        };
        let num = |x: &str| {
            x.trim()
                .parse::<f64>()
                .map_err(|_| bad("FROM, TO and STEP must be numbers (km/h)"))
        };
        Self::new(num(a)?, num(b)?, num(c)?)
            .map_err(|_| bad("must have 0 < FROM ≤ TO and STEP > 0 (km/h), at most 100000 speeds"))
    }

    /// A grid; 0 < `from_km_h` ≤ `to_km_h`, `step_km_h` > 0, at most 100 000 speeds.
    pub fn new(from_km_h: f64, to_km_h: f64, step_km_h: f64) -> Result<Self> {
        let g = Self {
            from_km_h,
            to_km_h,
            step_km_h,
        };
        let ok = [from_km_h, to_km_h, step_km_h]
            .iter()
            .all(|v| v.is_finite())
            && from_km_h > 0.0
            && to_km_h >= from_km_h
            && step_km_h > 0.0
            && (to_km_h - from_km_h) / step_km_h < MAX_SPEEDS as f64;
        if !ok {
            return Err(Error::invalid(
                "--speeds",
                format!("{from_km_h}:{to_km_h}:{step_km_h}"),
                "must have 0 < FROM ≤ TO and STEP > 0 (km/h), at most 100000 speeds",
            ));
        }
        Ok(g)
    }

    /// The speeds FROM + i·STEP [km/h], i = 0 … ⌊(TO − FROM)/STEP + 1e-9⌋.
    pub fn speeds_km_h(&self) -> Vec<f64> {
        let n = ((self.to_km_h - self.from_km_h) / self.step_km_h + 1e-9).floor() as usize;
        (0..=n)
            .map(|i| self.from_km_h + i as f64 * self.step_km_h)
            .collect()
    }
}

/// What each passage rides on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum SweepInputs {
    /// The smooth guideway (one deterministic passage per speed).
    Smooth,
    /// Realisations 0 … count − 1 of `seed` at every speed.
    Realizations {
        /// Passages per speed.
        count: u64,
        /// Seed of the realisation family.
        seed: u64,
    },
}

/// A `maglev sweep` request.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepRequest {
    /// Scenario file.
    pub scenario: PathBuf,
    /// Speed grid.
    pub speeds: SpeedGrid,
    /// Smooth or random passages.
    pub inputs: SweepInputs,
    /// Output folder (created if missing).
    pub out_dir: PathBuf,
    /// Overwrite existing outputs.
    pub force: bool,
}

/// A theoretical resonance speed v = f₁·d/k: load period d (a spacing of the vehicle's forces
/// or the span length) passing at k times per period of the bare first mode.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ResonanceSpeed {
    /// What d is (`bogie spacing`, `force spacing`, `span length`).
    pub source: String,
    /// d [m].
    pub length_m: f64,
    /// k ≥ 1.
    pub k: u32,
    /// v [m/s].
    pub speed_m_s: f64,
}

/// One row of `sweep.parquet`: a channel at a speed.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepRow {
    /// Speed [m/s].
    pub speed_m_s: f64,
    /// Channel name.
    pub channel: String,
    /// Its unit.
    pub unit: &'static str,
    /// Design barrier the peak is taken for.
    pub barrier: Barrier,
    /// Barrier peak (parabola-refined; the mean over the completed passages with realisations).
    pub peak: Option<f64>,
    /// The most severe barrier peak of the completed passages.
    pub peak_worst: Option<f64>,
    /// Time of that peak [s].
    pub time_of_peak_s: Option<f64>,
    /// Quasi-static barrier peak of the same loads (guideway deflections and rotations only).
    pub quasi_static: Option<f64>,
    /// peak / quasi_static.
    pub daf: Option<f64>,
    /// Passages run at this speed.
    pub passages: u64,
    /// Passages that ended early (magnet contact, divergence).
    pub failed: u64,
}

/// What a sweep produced.
#[derive(Debug, Clone)]
pub struct SweepReport {
    /// Scenario name.
    pub scenario_name: String,
    /// Bare first frequency f₁ of a span [Hz].
    pub f1_hz: f64,
    /// Theoretical resonance speeds inside the grid.
    pub resonances: Vec<ResonanceSpeed>,
    /// Rows, by speed then channel.
    pub rows: Vec<SweepRow>,
    /// Files written.
    pub files: Vec<PathBuf>,
}

#[derive(Serialize)]
struct Resolved<'a> {
    scenario: &'a Scenario,
    speeds: SpeedGrid,
    inputs: SweepInputs,
    channels: &'a [String],
    barriers: Vec<&'static str>,
}

/// The design barrier of a channel: a scenario limit's, else `lower` for displacements (the sag
/// of analysis.md §1.1) and `abs` for everything else.
pub fn design_barrier(scenario: &Scenario, channel: &str) -> Barrier {
    if let Some(l) = scenario
        .analysis
        .limits
        .iter()
        .find(|l| l.channel == channel)
    {
        return l.barrier;
    }
    if channel.ends_with("_disp_m") {
        Barrier::Lower
    } else {
        Barrier::Abs
    }
}

/// Barrier peak of a sampled record and its time, refined by the 3-point parabola through the
/// extreme sample and its neighbours (analysis.md §1.1); `None` for an empty record. Signed:
/// the maximum (`upper`), the minimum (`lower`), the largest |x| (`abs`).
pub fn barrier_peak(barrier: Barrier, t_s: &[f64], x: &[f64]) -> Option<(f64, f64)> {
    let sign = |v: f64| match barrier {
        Barrier::Upper => v,
        Barrier::Lower => -v,
        Barrier::Abs => v.abs(),
    };
    let (k, _) = x
        .iter()
        .enumerate()
        .fold(None::<(usize, f64)>, |best, (i, &v)| match best {
            Some((_, b)) if sign(v) <= b => best,
            _ => Some((i, sign(v))),
        })?;
    let (mut t, mut s) = (t_s[k], sign(x[k]));
    if k > 0 && k + 1 < x.len() {
        let (delta, value) = parabolic_offset(sign(x[k - 1]), s, sign(x[k + 1]));
        t += delta * (t_s[k + 1] - t_s[k - 1]) / 2.0;
        s = value;
    }
    let signed = match barrier {
        Barrier::Lower => -s,
        _ => s,
    };
    Some((signed, t))
}

/// Extremes (min, max) over all positions of the loads of the static response of every span to
/// the vehicle's static forces (influence lines of the continuous span, which the Hermite mesh
/// reproduces at its particles): the front force is stepped over the guideway in l_e/16.
fn quasi_static_extremes(
    params: &GuidewayParams,
    offsets_m: &[f64],
    forces_n: &[f64],
) -> Vec<[(f64, f64); 3]> {
    let l = params.span_length_m;
    let total = params.spans as f64 * l;
    let rear = offsets_m.iter().copied().fold(f64::MAX, f64::min);
    let front = offsets_m.iter().copied().fold(f64::MIN, f64::max);
    let step = params.element_length_m / 16.0;
    let n = ((total + front - rear) / step).ceil() as usize;
    let mut ext = vec![[(0.0f64, 0.0f64); 3]; params.spans];
    for i in 0..=n {
        let x_front = i as f64 * step;
        let mut r = vec![[0.0; 3]; params.spans];
        for (s, p) in offsets_m.iter().zip(forces_n) {
            let x = x_front - front + s;
            if !(0.0..total).contains(&x) {
                continue;
            }
            let k = ((x / l) as usize).min(params.spans - 1);
            let SpanResponse {
                mid_displacement_m,
                start_rotation_rad,
                end_rotation_rad,
            } = static_response(l, params.ei_n_m2, x - k as f64 * l, *p);
            r[k][0] += mid_displacement_m;
            r[k][1] += start_rotation_rad;
            r[k][2] += end_rotation_rad;
        }
        for (e, r) in ext.iter_mut().zip(&r) {
            for q in 0..3 {
                e[q] = (e[q].0.min(r[q]), e[q].1.max(r[q]));
            }
        }
    }
    ext
}

/// The quasi-static barrier peak of `channel` (`span{k}_mid_disp_m`, `span{k}_start_rot_rad`,
/// `span{k}_end_rot_rad`), if it is one of those and not zero.
fn quasi_static_peak(ext: &[[(f64, f64); 3]], channel: &str, barrier: Barrier) -> Option<f64> {
    let rest = channel.strip_prefix("span")?;
    let digits = rest.find(|c: char| !c.is_ascii_digit())?;
    let k: usize = rest[..digits].parse().ok()?;
    let q = ["_mid_disp_m", "_start_rot_rad", "_end_rot_rad"]
        .iter()
        .position(|s| *s == &rest[digits..])?;
    let (lo, hi) = ext.get(k.checked_sub(1)?)?[q];
    let v = match barrier {
        Barrier::Upper => hi,
        Barrier::Lower => lo,
        Barrier::Abs => lo.abs().max(hi),
    };
    (v != 0.0).then_some(v)
}

/// Load periods d of the scenario: the bogie spacing of the car, the spacings of a force train
/// or layout (distinct consecutive offsets), and the span length.
fn load_periods(scenario: &Scenario, offsets_m: &[f64]) -> Vec<(String, f64)> {
    let mut d: Vec<(String, f64)> = Vec::new();
    match &scenario.vehicle {
        VehicleConfig::MaglevCar(p) if p.bogies > 1 => {
            d.push(("bogie spacing".into(), p.bogie_spacing_m));
        }
        VehicleConfig::MovingForce { .. } | VehicleConfig::MovingForceLayout { .. } => {
            for w in offsets_m.windows(2) {
                let s = w[0] - w[1];
                if s > 1e-9 && !d.iter().any(|(_, x)| (x - s).abs() <= 1e-9 * s) {
                    d.push(("force spacing".into(), s));
                }
            }
        }
        _ => {}
    }
    d.push(("span length".into(), scenario.guideway.span_length_m));
    d
}

/// Largest k of the resonance speeds v = f₁·d/k listed (higher k crowd the low speeds).
const MAX_RESONANCE_ORDER: u32 = 6;

/// Resonance speeds v = f₁·d/k, k ≤ [`MAX_RESONANCE_ORDER`], inside [lo, hi] m/s for every load
/// period d.
fn resonance_speeds(
    periods: &[(String, f64)],
    f1_hz: f64,
    lo: f64,
    hi: f64,
) -> Vec<ResonanceSpeed> {
    let mut out = Vec::new();
    for (source, d) in periods {
        let mut k = 1u32;
        while f1_hz * d / k as f64 >= lo && k <= MAX_RESONANCE_ORDER {
            let v = f1_hz * d / k as f64;
            if v <= hi {
                out.push(ResonanceSpeed {
                    source: source.clone(),
                    length_m: *d,
                    k,
                    speed_m_s: v,
                });
            }
            k += 1;
        }
    }
    out
}

/// Barrier peaks (value, time) of one passage per channel, or why it ended early.
type PassagePeaks = std::result::Result<Vec<Option<(f64, f64)>>, String>;

fn passage_peaks(
    result: &PassageResult,
    channels: &[String],
    barriers: &[Barrier],
) -> Vec<Option<(f64, f64)>> {
    channels
        .iter()
        .zip(barriers)
        .map(|(c, b)| {
            result
                .channel(c)
                .and_then(|x| barrier_peak(*b, &result.t_s, x))
        })
        .collect()
}

/// How severe a barrier peak is (larger is worse).
fn severity(barrier: Barrier, v: f64) -> f64 {
    if barrier == Barrier::Lower { -v } else { v }
}

impl SweepRequest {
    /// Runs every passage and writes `sweep.parquet` and its plots.
    pub fn run(&self, catalogue: &Catalogue, progress: &dyn Progress) -> Result<SweepReport> {
        let scenario = Scenario::load(&self.scenario)?;
        let analysis = super::run::resolve_analysis(&scenario)?;
        let channels = analysis.channels.clone().expect("resolved");
        let barriers: Vec<Barrier> = channels
            .iter()
            .map(|c| design_barrier(&scenario, c))
            .collect();
        let (count, seed) = match self.inputs {
            SweepInputs::Smooth => (1, None),
            SweepInputs::Realizations { count, seed } => {
                if count == 0 || count > 1 << 20 {
                    return Err(Error::invalid(
                        "--realizations",
                        count,
                        "must be in 1..=1048576 passages per speed",
                    ));
                }
                if scenario.irregularity.is_none() {
                    return Err(Error::bad_file(
                        &scenario.path,
                        "irregularity",
                        "--realizations needs an [irregularity] section (or pass --smooth)",
                    ));
                }
                (count, Some(seed))
            }
        };
        std::fs::create_dir_all(&self.out_dir).map_err(|e| Error::io(&self.out_dir, e))?;
        let table = self.out_dir.join("sweep.parquet");
        check_output_path(&table, self.force)?;
        let pictures: Vec<PathBuf> = ["png", "svg"]
            .iter()
            .map(|e| self.out_dir.join(format!("sweep.{e}")))
            .collect();
        for p in &pictures {
            check_output_path(p, self.force)?;
        }

        let speeds: Vec<f64> = self
            .speeds
            .speeds_km_h()
            .into_iter()
            .map(km_h_to_m_s)
            .collect();
        // Fail on set-up errors before the parallel work.
        PreparedPassage::new(&scenario, catalogue, speeds[0], seed.map(|s| (s, 0)))?;
        let jobs = speeds.len() as u64 * count;
        progress.start(jobs);
        let peaks: Vec<Result<PassagePeaks>> = (0..jobs)
            .into_par_iter()
            .map(|job| {
                let (s, i) = ((job / count) as usize, job % count);
                let mut p =
                    PreparedPassage::new(&scenario, catalogue, speeds[s], seed.map(|s| (s, i)))?;
                let out = match p.run_recording(&channels) {
                    Ok(r) => Ok(passage_peaks(&r, &channels, &barriers)),
                    Err(e @ (Error::Contact { .. } | Error::Numerical(_))) => Err(e.to_string()),
                    Err(other) => return Err(other),
                };
                progress.advance(1);
                Ok(out)
            })
            .collect();
        progress.finish();
        let peaks: Vec<PassagePeaks> = peaks.into_iter().collect::<Result<_>>()?;

        let vehicle = scenario.build_vehicle()?;
        let offsets = vehicle.point_offsets_m().to_vec();
        let forces = static_forces(&scenario)?;
        let ext = quasi_static_extremes(&scenario.guideway, &offsets, &forces);
        let specs = scenario.channels()?;
        let mut rows = Vec::with_capacity(speeds.len() * channels.len());
        for (s, &v) in speeds.iter().enumerate() {
            let runs = &peaks[s * count as usize..(s + 1) * count as usize];
            for (c, (name, &barrier)) in channels.iter().zip(&barriers).enumerate() {
                let done: Vec<(f64, f64)> = runs
                    .iter()
                    .filter_map(|r| r.as_ref().ok().and_then(|p| p[c]))
                    .collect();
                let mean = (!done.is_empty())
                    .then(|| done.iter().map(|p| p.0).sum::<f64>() / done.len() as f64);
                let worst = done
                    .iter()
                    .copied()
                    .fold(None::<(f64, f64)>, |w, p| match w {
                        Some(w) if severity(barrier, p.0) <= severity(barrier, w.0) => Some(w),
                        _ => Some(p),
                    });
                let qs = quasi_static_peak(&ext, name, barrier);
                rows.push(SweepRow {
                    speed_m_s: v,
                    channel: name.clone(),
                    unit: specs
                        .iter()
                        .find(|c| &c.name == name)
                        .map_or(unit::ONE, |c| c.unit),
                    barrier,
                    peak: mean,
                    peak_worst: worst.map(|w| w.0),
                    time_of_peak_s: worst.map(|w| w.1),
                    quasi_static: qs,
                    daf: mean.zip(qs).map(|(p, q)| p / q),
                    passages: count,
                    failed: runs.iter().filter(|r| r.is_err()).count() as u64,
                });
            }
        }
        let f1_hz = scenario.guideway.omega_bare_rad_s(1) / (2.0 * std::f64::consts::PI);
        let resonances = resonance_speeds(
            &load_periods(&scenario, &offsets),
            f1_hz,
            speeds[0] * (1.0 - 1e-12),
            speeds[speeds.len() - 1] * (1.0 + 1e-12),
        );
        let info = RunInfo::new(
            &scenario.name,
            &Resolved {
                scenario: &scenario,
                speeds: self.speeds,
                inputs: self.inputs,
                channels: &channels,
                barriers: barriers.iter().map(|b| b.as_str()).collect(),
            },
            seed,
            count,
        );
        let mut md = Metadata::for_run("sweep", &info);
        md.set_f64("f1_hz", Some(f1_hz))
            .set(
                "resonance_speeds_json",
                serde_json::to_string(&resonances).expect("serialisable"),
            )
            .set(
                "limits_json",
                serde_json::to_string(&scenario.analysis.limits).expect("serialisable"),
            )
            .set("daf_reference", "quasi_static_same_loads")
            .set(
                "peak_definition",
                "barrier peak of the recorded samples refined by a 3-point parabola (analysis.md \
                 1.1); accelerations unfiltered (raw)",
            );
        sweep_table().write(&table, &rows, &md, self.force)?;
        let mut files = vec![table.clone()];
        for p in pictures {
            crate::plot::plot_file(&table, &p)?;
            files.push(p);
        }
        Ok(SweepReport {
            scenario_name: scenario.name,
            f1_hz,
            resonances,
            rows,
            files,
        })
    }
}

/// The downward forces of the scenario's vehicle at rest on rigid ground (static equilibrium:
/// F_s per magnet, P per force, m_v g for the sprung mass).
fn static_forces(scenario: &Scenario) -> Result<Vec<f64>> {
    let mut v = scenario.build_vehicle()?;
    v.prepare(scenario.time_step_s()?)?;
    let n = v.point_offsets_m().len();
    let mut rail = Rail::zeros(n);
    for (x, s) in rail.x_m.iter_mut().zip(v.point_offsets_m()) {
        *x = s - 1e6;
    }
    let mut f = vec![0.0; n];
    v.compute_forces(0.0, &rail, &mut f)?;
    Ok(f)
}

/// The columns of `sweep.parquet`, one row per speed and channel.
fn sweep_table() -> RowTable<'static, SweepRow> {
    RowTable::new()
        .f64("speed_km_h", unit::KM_PER_H, |r: &SweepRow| {
            speed_label_km_h(r.speed_m_s)
        })
        .f64("speed_m_s", unit::M_PER_S, |r| r.speed_m_s)
        .text("channel", |r| r.channel.clone())
        .text("quantity_unit", |r| r.unit.to_string())
        .text("barrier", |r| r.barrier.as_str().to_string())
        .f64_opt("peak", PER_ROW, |r| r.peak)
        .f64_opt("peak_worst", PER_ROW, |r| r.peak_worst)
        .f64_opt("time_of_peak_s", unit::S, |r| r.time_of_peak_s)
        .f64_opt("quasi_static", PER_ROW, |r| r.quasi_static)
        .f64_opt("daf", unit::ONE, |r| r.daf)
        .i64("passages", |r| r.passages as i64)
        .i64("failed", |r| r.failed as i64)
}

impl SweepReport {
    /// The resonance speeds and, per channel, the speed of its most severe peak.
    pub fn render(&self) -> String {
        let mut s = format!(
            "{}: {} rows, f1 = {:.4} Hz\n",
            self.scenario_name,
            self.rows.len(),
            self.f1_hz
        );
        for r in &self.resonances {
            s.push_str(&format!(
                "resonance v = f1*d/k: d = {:.4} m ({}), k = {}: {:.2} km/h\n",
                r.length_m,
                r.source,
                r.k,
                m_s_to_km_h(r.speed_m_s)
            ));
        }
        let mut names: Vec<&str> = Vec::new();
        for r in &self.rows {
            if !names.contains(&r.channel.as_str()) {
                names.push(&r.channel);
            }
        }
        for name in names {
            let worst = self
                .rows
                .iter()
                .filter(|r| r.channel == name)
                .filter_map(|r| r.peak.map(|p| (r, severity(r.barrier, p))))
                .max_by(|a, b| a.1.total_cmp(&b.1));
            if let Some((r, _)) = worst {
                s.push_str(&format!(
                    "{name}: most severe {} peak {:.6e} {} at {:.2} km/h{}\n",
                    r.barrier.as_str(),
                    r.peak.unwrap_or(f64::NAN),
                    r.unit,
                    m_s_to_km_h(r.speed_m_s),
                    r.daf.map_or(String::new(), |d| format!(" (DAF {d:.4})"))
                ));
            }
        }
        let failed: u64 = self.rows.iter().map(|r| r.failed).max().unwrap_or(0);
        if failed > 0 {
            s.push_str("warning: some passages ended early (column `failed`)\n");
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
    use crate::guideway::moving_load_series::MovingLoadSeries;
    use crate::tasks::NoProgress;
    use std::path::Path;

    fn scenario_text(name: &str) -> String {
        std::fs::read_to_string(
            PathBuf::from(env!("CARGO_MANIFEST_DIR"))
                .join("scenarios")
                .join(name),
        )
        .unwrap()
    }

    /// Sweeps `text` (written to a temporary scenario) over `speeds` on the smooth guideway.
    fn sweep(text: &str, speeds: SpeedGrid) -> (SweepReport, tempfile::TempDir) {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.toml");
        std::fs::write(&path, text).unwrap();
        let report = SweepRequest {
            scenario: path,
            speeds,
            inputs: SweepInputs::Smooth,
            out_dir: dir.path().join("out"),
            force: false,
        }
        .run(&Catalogue::bundled().unwrap(), &NoProgress)
        .unwrap();
        (report, dir)
    }

    /// The most negative mid-span deflection of `series` over [0, t_end] on a grid of `dt`.
    fn series_min(series: &MovingLoadSeries, t_end: f64, dt: f64) -> f64 {
        let n = (t_end / dt).ceil() as usize;
        (0..=n)
            .map(|i| series.span_response(0, i as f64 * dt).mid_displacement_m)
            .fold(f64::MAX, f64::min)
    }

    fn rows<'a>(r: &'a SweepReport, channel: &str) -> Vec<&'a SweepRow> {
        r.rows.iter().filter(|r| r.channel == channel).collect()
    }

    /// Done-means: the DAF of one force P crossing one damped span (free vibration included)
    /// against Frýba's series, max[−w(L/2)]/(PL³/48EI), at α ≈ 0.16 … 1.14; the quasi-static
    /// reference is PL³/48EI itself.
    #[test]
    fn daf_of_one_moving_force_matches_frybas_series() {
        let text = scenario_text("validation-moving-force-1span.toml");
        let (report, dir) = sweep(&text, SpeedGrid::new(200.0, 1400.0, 300.0).unwrap());
        let scenario = Scenario::parse(Path::new("s.toml"), &text).unwrap();
        let p = &scenario.guideway;
        let force = 211_405.5;
        let static_mid = force * p.span_length_m.powi(3) / (48.0 * p.ei_n_m2);
        let disp = rows(&report, "span1_mid_disp_m");
        assert_eq!(disp.len(), 5);
        for r in disp {
            let qs = r.quasi_static.unwrap();
            assert!((qs / -static_mid - 1.0).abs() < 1e-12, "{qs}");
            let series = MovingLoadSeries::new(p, r.speed_m_s, 0.0, &[0.0], &[force], 16).unwrap();
            let t_end = p.span_length_m / r.speed_m_s + scenario.simulation.free_vibration_s;
            let want = series_min(&series, t_end, 1e-5) / -static_mid;
            let got = r.daf.unwrap();
            eprintln!(
                "{:.0} km/h: DAF {got:.5}, series {want:.5}, t_peak {:.4} s",
                m_s_to_km_h(r.speed_m_s),
                r.time_of_peak_s.unwrap()
            );
            assert!((got / want - 1.0).abs() < 2e-3, "{got} vs {want}");
            assert_eq!(r.barrier, Barrier::Lower);
        }
        assert!(rows(&report, "span1_mid_accel_m_s2")[0].daf.is_none());
        for f in ["sweep.parquet", "sweep.png", "sweep.svg"] {
            assert!(dir.path().join("out").join(f).exists(), "{f}");
        }
    }

    /// Done-means: 20 equal forces at d = L/5 = 4.8 m: the sweep's most severe mid-span
    /// deflection lies at the speed where the series puts it, the grid speed next to the
    /// resonance v = f₁·d (123.3 km/h; there the residual factor |cos(πL/d)| of each force is 1),
    /// which the report lists.
    #[test]
    fn resonance_of_a_force_train_is_where_the_series_puts_it() {
        let text = scenario_text("validation-moving-force-1span.toml")
            .replace("count = 1", "count = 20\nspacing_m = 4.8")
            .replace("free_vibration_s = 1.0", "free_vibration_s = 0.3");
        let (report, _dir) = sweep(&text, SpeedGrid::new(113.0, 133.0, 1.0).unwrap());
        let scenario = Scenario::parse(Path::new("s.toml"), &text).unwrap();
        let p = &scenario.guideway;
        let offsets: Vec<f64> = (0..20).map(|k| -4.8 * k as f64).collect();
        let rows = rows(&report, "span1_mid_disp_m");
        let argmax = |v: &[f64]| (0..v.len()).max_by(|&a, &b| v[a].total_cmp(&v[b])).unwrap();
        let swept: Vec<f64> = rows.iter().map(|r| -r.peak.unwrap()).collect();
        let series: Vec<f64> = rows
            .iter()
            .map(|r| {
                let x0 = -scenario.simulation.start_clearance_m;
                let s = MovingLoadSeries::new(p, r.speed_m_s, x0, &offsets, &[211_405.5; 20], 16)
                    .unwrap();
                let t_end = (p.span_length_m - x0 + 4.8 * 19.0) / r.speed_m_s
                    + scenario.simulation.free_vibration_s;
                -series_min(&s, t_end, 2e-4)
            })
            .collect();
        let (a, b) = (argmax(&swept), argmax(&series));
        let v_res = report
            .resonances
            .iter()
            .find(|r| r.source == "force spacing" && r.k == 1)
            .unwrap()
            .speed_m_s;
        eprintln!(
            "resonance: sweep {:.0} km/h, series {:.0} km/h, f1 d = {:.2} km/h; peaks {swept:?}",
            m_s_to_km_h(rows[a].speed_m_s),
            m_s_to_km_h(rows[b].speed_m_s),
            m_s_to_km_h(v_res)
        );
        assert_eq!(a, b);
        assert!((m_s_to_km_h(rows[a].speed_m_s - v_res)).abs() <= 0.5 + 1e-9);
        // an interior peak standing 10 % above both ends of the grid
        assert!(swept[a] > 1.1 * swept[0] && swept[a] > 1.1 * swept[swept.len() - 1]);
    }

    #[test]
    fn speed_grids_parse_and_bad_ones_name_the_flag() {
        let g = SpeedGrid::parse("20:500:1").unwrap();
        let v = g.speeds_km_h();
        assert_eq!((v.len(), v[0], v[480]), (481, 20.0, 500.0));
        assert_eq!(
            SpeedGrid::parse("0.1:0.3:0.1").unwrap().speeds_km_h().len(),
            3
        );
        for bad in [
            "20:500",
            "a:b:c",
            "0:10:1",
            "10:5:1",
            "10:20:0",
            "1:1e9:1e-3",
        ] {
            let e = SpeedGrid::parse(bad).unwrap_err();
            assert!(e.to_string().contains("--speeds"), "{e}");
            assert_eq!(e.exit_code(), 2);
        }
    }

    #[test]
    fn barrier_peaks_are_refined_by_the_parabola() {
        let t: Vec<f64> = (0..5).map(|i| i as f64).collect();
        // a parabola with vertex at t = 2.25, value −4: the refined minimum is exact
        let x: Vec<f64> = t.iter().map(|t| (t - 2.25f64).powi(2) - 4.0).collect();
        let (v, tp) = barrier_peak(Barrier::Lower, &t, &x).unwrap();
        assert!(
            (v + 4.0).abs() < 1e-12 && (tp - 2.25).abs() < 1e-12,
            "{v} {tp}"
        );
        let (v, _) = barrier_peak(Barrier::Abs, &t, &x).unwrap();
        assert!((v - 4.0).abs() < 1e-12);
        assert_eq!(barrier_peak(Barrier::Upper, &t, &x).unwrap(), (x[0], 0.0));
        assert!(barrier_peak(Barrier::Upper, &[], &[]).is_none());
    }
}
