//! One passage of a vehicle over the guideway (model-vfife.md §3.6–3.7).
//!
//! Per step n (t_n = nΔt, x_ref = x₀ + v t_n), fully explicit:
//! 1. rail at every point: w, ∂w/∂x by Hermite interpolation of X_n, then r and r′ of all points
//!    from the profile in one call;
//! 2. vehicle forces from its state at n (air springs, gaps, PD currents, magnet forces);
//! 3. −F_i as consistent nodal loads on the guideway (rigid ground outside [0, N_sL));
//! 4. guideway update X_{n+1}, supports; 5. vehicle update; 6. record every k-th step, the deck
//!    accelerations through the anti-alias FIR of every step's ([`super::antialias`]).
//!
//! The run lasts until the last point has passed x = N_sL, then `free_vibration_s` more, then
//! the L unrecorded steps that complete the last sample's filtered accelerations.
//!
//! **Vehicle alone on rigid ground** ([`PassageConfig::rigid_ground_multirate`], a choice beyond
//! §3.6): while every point is still ahead of the guideway by more than [`RIGID_GROUND_GUARD_S`]·v
//! over a whole step (the lead-in), nothing couples vehicle and guideway, so the vehicle takes
//! steps of kΔt: k the largest divisor of the recording decimation with
//! kΔt ≤ [`RIGID_GROUND_STEP_FRACTION`] of its own limit
//! ([`Vehicle::rigid_ground_step_limit_s`]), while the guideway (unloaded there) still takes k
//! steps of Δt. Every sample is still at a multiple of the recording interval. The guideway is
//! untouched by this; the vehicle's lead-in differs by the O(Δt) of its lagged damping, which
//! fades within the guard (tested against the single-rate run). The run-out after the guideway
//! keeps Δt: it lies inside the analysis window.

use super::antialias::AntiAliasDecimator;
use super::irregularity::GuidewayIrregularity;
use super::recorder::GuidewayRecorder;
use super::stats::ChannelSummary;
use crate::error::{Error, Result};
use crate::guideway::{Guideway, GuidewayParams, PointLocations, critical_time_step_s};
use crate::vehicle::{ChannelSpec, Event, Rail, Vehicle};

/// Kinematics and output of a passage.
#[derive(Debug, Clone, PartialEq)]
pub struct PassageConfig {
    /// Constant speed v [m/s] (> 0).
    pub speed_m_s: f64,
    /// Distance of the front point before x = 0 at t = 0 [m] (§3.7: 0.05 m).
    pub start_clearance_m: f64,
    /// Extra run-in on rigid ground before the clearance [m]: the irregularity's lead-in taper
    /// (spectra.md §5.6); 0 for the smooth standard run.
    pub lead_in_m: f64,
    /// Free vibration after the last point has left the guideway [s] (§3.7: 1 s).
    pub free_vibration_s: f64,
    /// Recording interval [s]; rounded to a whole number of steps (at least one).
    pub output_interval_s: f64,
    /// Coarser vehicle steps on the rigid ground ahead of the guideway (module docs); false: Δt
    /// throughout, as §3.6 states it.
    pub rigid_ground_multirate: bool,
}

/// Distance in time [s] (at the passage speed) that the vehicle keeps from the guideway while it
/// takes coarse steps: a hundred time constants m_b/(4c_m) ≈ 0.45 ms of the magnet loop, so the
/// switch to Δt has faded before the first point reaches x = 0.
pub const RIGID_GROUND_GUARD_S: f64 = 0.05;

/// Fraction of the vehicle's own stability limit used for its coarse steps on rigid ground.
pub const RIGID_GROUND_STEP_FRACTION: f64 = 0.5;

/// Largest k of a coarse step kΔt (a vehicle without a finite limit, e.g. a massless one).
const MAX_RIGID_GROUND_SUBSTEPS: u64 = 1024;

impl PassageConfig {
    /// The standard run of §3.7 at `speed_m_s`, recording every `output_interval_s`.
    pub fn standard(speed_m_s: f64, output_interval_s: f64) -> Self {
        Self {
            speed_m_s,
            start_clearance_m: 0.05,
            lead_in_m: 0.0,
            free_vibration_s: 1.0,
            output_interval_s,
            rigid_ground_multirate: false,
        }
    }
}

/// Start position and duration of a passage.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Timeline {
    /// Reference position x₀ at t = 0: front point at −(clearance + lead-in) [m].
    pub x0_m: f64,
    /// End time: last point past x = N_sL, plus the free vibration [s].
    pub t_end_s: f64,
    /// Smallest station any point visits (rear point at t = 0) [m].
    pub x_min_m: f64,
    /// Largest station any point visits (front point at t_end) [m].
    pub x_max_m: f64,
}

impl PassageConfig {
    /// Where the run starts and how long it lasts, for points at `offsets_m` over a guideway of
    /// length `guideway_length_m`.
    pub fn timeline(&self, offsets_m: &[f64], guideway_length_m: f64) -> Timeline {
        let front = offsets_m.iter().copied().fold(f64::MIN, f64::max);
        let rear = offsets_m.iter().copied().fold(f64::MAX, f64::min);
        let x0_m = -front - self.start_clearance_m - self.lead_in_m;
        let t_end_s = (guideway_length_m - x0_m - rear) / self.speed_m_s + self.free_vibration_s;
        Timeline {
            x0_m,
            t_end_s,
            x_min_m: x0_m + rear,
            x_max_m: x0_m + self.speed_m_s * t_end_s + front,
        }
    }
}

/// Recorded channels and counted events of a passage.
#[derive(Debug, Clone, PartialEq)]
pub struct PassageResult {
    /// Integrator time step [s].
    pub dt_s: f64,
    /// Steps of Δt on the time grid (the guideway takes every one), the anti-alias tail
    /// included.
    pub steps: u64,
    /// Steps the vehicle took (fewer than `steps` with coarse steps on rigid ground).
    pub vehicle_steps: u64,
    /// Reference position x₀ at t = 0 [m].
    pub start_position_m: f64,
    /// Sample times [s].
    pub t_s: Vec<f64>,
    /// Channel names and units, guideway first (per span: mid displacement, mid acceleration,
    /// start rotation, end rotation), then the vehicle's.
    pub channels: Vec<ChannelSpec>,
    /// `data[c][k]`: channel c at `t_s[k]`.
    pub data: Vec<Vec<f64>>,
    /// Non-fatal events (current clamping, loss of contact), counted per point.
    pub events: Vec<Event>,
}

impl PassageResult {
    /// The samples of the channel called `name`.
    pub fn channel(&self, name: &str) -> Option<&[f64]> {
        self.channels
            .iter()
            .position(|c| c.name == name)
            .map(|i| self.data[i].as_slice())
    }

    /// The true interval between recorded samples [s]: the whole number k of steps Δt per
    /// recorded sample (`PassageConfig::output_interval_s` rounded) times Δt. Every analysis of
    /// the record takes its sampling rate from here (or from `t_s`), never from the nominal
    /// interval. 0 for a record of fewer than two samples.
    pub fn sample_interval_s(&self) -> f64 {
        match self.t_s.as_slice() {
            [t0, t1, ..] => ((t1 - t0) / self.dt_s).round() * self.dt_s,
            _ => 0.0,
        }
    }

    /// max, min, mean, RMS of every channel.
    pub fn summary(&self) -> Vec<ChannelSummary> {
        self.channels
            .iter()
            .zip(&self.data)
            .map(|(c, d)| ChannelSummary::of(&c.name, c.unit, d))
            .collect()
    }
}

/// The largest Δt ≤ `dt_max_s` of which `output_interval_s` is a whole multiple:
/// Δt = T_out/⌈T_out/Δt_max⌉, so that the recorded samples lie exactly every T_out (the interval the
/// user asked for) and every statistic of the record has the sampling rate 1/T_out. `dt_max_s`
/// itself when `output_interval_s` is 0 (every step recorded) or not above `dt_max_s`.
pub fn time_step_dividing_s(dt_max_s: f64, output_interval_s: f64) -> f64 {
    if output_interval_s > dt_max_s {
        output_interval_s / (output_interval_s / dt_max_s).ceil()
    } else {
        dt_max_s
    }
}

/// Δt: `requested_s` if given (it must lie below Δt_crit), else `safety_factor`·Δt_crit
/// (§2.9, default factor 0.8). Errors name `time_step_s` / `time_step_safety_factor` and the limit.
pub fn choose_time_step_s(
    params: &GuidewayParams,
    requested_s: Option<f64>,
    safety_factor: f64,
) -> Result<f64> {
    let dt_crit = critical_time_step_s(params)?;
    match requested_s {
        Some(dt) if dt.is_finite() && dt > 0.0 && dt < dt_crit => Ok(dt),
        Some(dt) => Err(Error::invalid(
            "time_step_s",
            dt,
            format!(
                "must be in (0, {dt_crit:.4e}) s, the stability limit Δt_crit = 2/ω_max of the \
                 guideway mesh; leave it out to use {safety_factor}·Δt_crit"
            ),
        )),
        None if safety_factor.is_finite() && safety_factor > 0.0 && safety_factor < 1.0 => {
            Ok(safety_factor * dt_crit)
        }
        None => Err(Error::invalid(
            "time_step_safety_factor",
            safety_factor,
            "must be in (0, 1)",
        )),
    }
}

/// Runs one passage of `vehicle` over `guideway` (which must be at rest) with profile `irr`,
/// recording every channel.
///
/// Errors: magnet contact (from the vehicle) and divergence (non-finite rail or vehicle state)
/// end the passage, naming time, point and position; nothing non-finite is returned.
pub fn run_passage(
    guideway: &mut Guideway,
    vehicle: &mut dyn Vehicle,
    irr: &dyn GuidewayIrregularity,
    cfg: &PassageConfig,
) -> Result<PassageResult> {
    passage_loop(guideway, vehicle, irr, cfg, None)
}

/// [`run_passage`] recording only the channels named in `recorded` (the result lists them in
/// the order of [`run_passage`]'s channels). Every recorded sample has the bits it has in
/// [`run_passage`]: spans share no force, so a span is only ever skipped where that is exact —
/// until the first point load lands on it (it is at rest, unloaded: its state stays 0), and
/// from the step on which the rear point has left it if none of its channels is recorded
/// (nothing reads it any more). An unknown name is an error naming it.
pub fn run_passage_recording(
    guideway: &mut Guideway,
    vehicle: &mut dyn Vehicle,
    irr: &dyn GuidewayIrregularity,
    cfg: &PassageConfig,
    recorded: &[String],
) -> Result<PassageResult> {
    passage_loop(guideway, vehicle, irr, cfg, Some(recorded))
}

/// The passage loop of [`run_passage`] and [`run_passage_recording`].
fn passage_loop(
    guideway: &mut Guideway,
    vehicle: &mut dyn Vehicle,
    irr: &dyn GuidewayIrregularity,
    cfg: &PassageConfig,
    recorded: Option<&[String]>,
) -> Result<PassageResult> {
    let v = cfg.speed_m_s;
    if !(v.is_finite() && v > 0.0) {
        return Err(Error::invalid("speed", v, "must be > 0 m/s"));
    }
    if !(cfg.start_clearance_m.is_finite() && cfg.start_clearance_m >= 0.0) {
        return Err(Error::invalid(
            "start_clearance_m",
            cfg.start_clearance_m,
            "must be ≥ 0 m",
        ));
    }
    if !(cfg.lead_in_m.is_finite() && cfg.lead_in_m >= 0.0) {
        return Err(Error::invalid("lead_in_m", cfg.lead_in_m, "must be ≥ 0 m"));
    }
    if !(cfg.free_vibration_s.is_finite() && cfg.free_vibration_s >= 0.0) {
        return Err(Error::invalid(
            "free_vibration_s",
            cfg.free_vibration_s,
            "must be ≥ 0 s",
        ));
    }
    let dt = guideway.dt_s();
    vehicle.prepare(dt)?;
    let offsets = vehicle.point_offsets_m().to_vec();
    let tl = cfg.timeline(&offsets, guideway.length_m());
    let (x0, t_end) = (tl.x0_m, tl.t_end_s);
    let steps = (t_end / dt).ceil() as u64;
    let every = ((cfg.output_interval_s / dt).round() as u64).max(1);

    let spans = guideway.params().spans;
    let recorder = GuidewayRecorder::new(spans);
    let mut channels = recorder.channels();
    let n_g = recorder.len();
    channels.extend(vehicle.channels());
    let keep = recorded_mask(&channels, recorded)?;
    // span k is stopped once the rear point is past (k + 1)L, if none of its channels is kept
    let span_length = guideway.params().span_length_m;
    let rear = offsets.iter().copied().fold(f64::MAX, f64::min);
    let mut stoppable: Vec<usize> = (0..spans)
        .filter(|&k| !keep[recorder.span_entries(k)].iter().any(|&c| c))
        .collect();
    let n_kept = keep.iter().filter(|&&c| c).count();
    let samples = t_end / dt / every as f64 + 1.0;
    crate::limits::check_memory(
        "speed",
        format!("{} km/h", crate::units::m_s_to_km_h(v)),
        samples * (n_kept + 1) as f64 * 8.0,
        &format!(
            "{samples:.3e} recorded samples of {n_kept} channels over a passage of {t_end:.3e} s"
        ),
    )?;
    let n_samples = (steps / every + 1) as usize;
    let mut data: Vec<Vec<f64>> = (0..n_kept).map(|_| Vec::with_capacity(n_samples)).collect();
    // the kept column of each span's mid-span acceleration, filtered from every step's
    let accel_columns: Vec<Option<usize>> = (0..spans)
        .map(|k| {
            let entry = recorder.acceleration_entry(k);
            keep[entry].then(|| keep[..entry].iter().filter(|&&c| c).count())
        })
        .collect();
    let mut antialias = accel_columns
        .iter()
        .any(Option::is_some)
        .then(|| AntiAliasDecimator::new(every, spans));
    // the steps after the last sample that complete its filtered accelerations
    let tail = antialias
        .as_ref()
        .map_or(0, AntiAliasDecimator::delay_steps);
    let last_step = steps + tail;
    let mut t_rec = Vec::with_capacity(n_samples);
    let mut row = vec![0.0; channels.len()];
    let mut rail = Rail::zeros(offsets.len());
    let mut force = vec![0.0; offsets.len()];
    // Where each point is on the mesh this step (located once, used for rail and load).
    let mut mesh = PointLocations::new(offsets.len());

    // the slopes ∂w/∂x and r′ are interpolated only for a vehicle that reads them
    let slopes = vehicle.needs_rail_slopes();
    let mut coarse = RigidGroundSteps::new(cfg, vehicle, &offsets, &tl, dt, every, last_step);
    let mut substeps = 1;
    let mut vehicle_steps = 0;
    let mut n = 0;
    while n <= last_step {
        let t = n as f64 * dt;
        let x_ref = x0 + v * t;
        let h = coarse.substeps(n);
        if h != substeps {
            vehicle.change_time_step(h as f64 * dt)?;
            substeps = h;
        }
        for (x, s) in rail.x_m.iter_mut().zip(&offsets) {
            *x = x_ref + s;
        }
        guideway.locate_points(&rail.x_m, &mut mesh);
        if slopes {
            guideway.deflections_and_slopes_at(&mesh, &mut rail.w_m, &mut rail.slope);
        } else {
            guideway.deflections_at(&mesh, &mut rail.w_m);
        }
        if let Some(i) = (0..rail.len()).find(|&i| !finite_rail(&rail, i)) {
            // Points ahead of this one that are off the profile are reported first.
            irr.sample_rail_values(&rail.x_m[..i], &mut rail.r_m[..i])?;
            return Err(Error::Diverged {
                t_s: t,
                detail: format!(
                    "guideway deflection non-finite under point {} at x = {:.3} m; Δt = {dt:.4e} s",
                    i + 1,
                    rail.x_m[i]
                ),
            });
        }
        if slopes {
            irr.sample_rail(&rail.x_m, &mut rail.r_m, &mut rail.r_slope)?;
        } else {
            irr.sample_rail_values(&rail.x_m, &mut rail.r_m)?;
        }
        vehicle.compute_forces(t, &rail, &mut force)?;
        guideway.add_downward_forces(&mesh, &force);
        while let Some(&k) = stoppable.first() {
            if x_ref + rear < (k + 1) as f64 * span_length {
                break;
            }
            guideway.stop_span(k);
            stoppable.remove(0);
        }
        let record = n <= steps && n % every == 0;
        if record {
            recorder.record_state(guideway, &mut row);
            if let Some(a) = antialias.as_mut() {
                a.request(n, t_rec.len());
            }
        }
        advance_filtered(guideway, &mut antialias);
        // checked at the recorded steps and as often in the tail
        if n % every == 0
            && let Some((span, p)) = guideway.first_non_finite()
        {
            return Err(Error::Diverged {
                t_s: t,
                detail: format!(
                    "guideway state non-finite (span {}, particle {p}); car reference at \
                     x = {x_ref:.3} m; Δt = {dt:.4e} s",
                    span + 1
                ),
            });
        }
        // the unloaded guideway's remaining steps of a coarse vehicle step (none record)
        for _ in 1..h {
            advance_filtered(guideway, &mut antialias);
        }
        vehicle.advance(t)?;
        vehicle_steps += 1;
        if record {
            vehicle.record(&mut row[n_g..]);
            t_rec.push(t);
            let kept = row.iter().zip(&keep).filter(|(_, k)| **k);
            for (d, (x, _)) in data.iter_mut().zip(kept) {
                d.push(*x);
            }
        }
        if let Some((sample, values)) = antialias.as_mut().and_then(|a| a.take_ready()) {
            for (k, (column, y)) in accel_columns.iter().zip(values).enumerate() {
                if let Some(c) = column {
                    if !y.is_finite() {
                        return Err(Error::Diverged {
                            t_s: t,
                            detail: format!(
                                "span {} mid-span acceleration non-finite; Δt = {dt:.4e} s",
                                k + 1
                            ),
                        });
                    }
                    data[*c][sample] = *y;
                }
            }
        }
        n += h;
    }
    debug_assert!(antialias.as_ref().is_none_or(AntiAliasDecimator::is_idle));
    Ok(PassageResult {
        dt_s: dt,
        steps: last_step + 1,
        vehicle_steps,
        start_position_m: x0,
        t_s: t_rec,
        channels: channels
            .into_iter()
            .zip(&keep)
            .filter_map(|(c, k)| k.then_some(c))
            .collect(),
        data,
        events: vehicle.events().to_vec(),
    })
}

/// One guideway step, its mid-span accelerations handed to the anti-alias filter (if any).
#[inline(always)]
fn advance_filtered(guideway: &mut Guideway, antialias: &mut Option<AntiAliasDecimator>) {
    guideway.advance();
    if let Some(a) = antialias {
        a.push(guideway.mid_accelerations_m_s2());
    }
}

/// Whether the deflection and slope under point `i` are finite.
#[inline(always)]
fn finite_rail(rail: &Rail, i: usize) -> bool {
    rail.w_m[i].is_finite() && rail.slope[i].is_finite()
}

/// Which of `channels` are recorded: all, or those named in `recorded` (each must exist).
fn recorded_mask(channels: &[ChannelSpec], recorded: Option<&[String]>) -> Result<Vec<bool>> {
    let Some(names) = recorded else {
        return Ok(vec![true; channels.len()]);
    };
    if let Some(bad) = names
        .iter()
        .find(|n| !channels.iter().any(|c| &c.name == *n))
    {
        return Err(Error::invalid(
            "recorded channel",
            bad,
            format!(
                "not a channel of this passage; channels are {}",
                channels
                    .iter()
                    .map(|c| c.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        ));
    }
    Ok(channels.iter().map(|c| names.contains(&c.name)).collect())
}

/// Where the vehicle takes coarse steps of kΔt: ahead of the guideway (module docs); k = 1
/// turns them off.
struct RigidGroundSteps {
    k: u64,
    last_step: u64,
    x0_m: f64,
    speed_m_s: f64,
    dt_s: f64,
    front_m: f64,
    guard_m: f64,
}

impl RigidGroundSteps {
    fn new(
        cfg: &PassageConfig,
        vehicle: &dyn Vehicle,
        offsets_m: &[f64],
        tl: &Timeline,
        dt_s: f64,
        every: u64,
        last_step: u64,
    ) -> Self {
        let limit = vehicle
            .rigid_ground_step_limit_s()
            .filter(|_| cfg.rigid_ground_multirate);
        Self {
            k: coarse_factor(every, limit, dt_s),
            last_step,
            x0_m: tl.x0_m,
            speed_m_s: cfg.speed_m_s,
            dt_s,
            front_m: offsets_m.iter().copied().fold(f64::MIN, f64::max),
            guard_m: RIGID_GROUND_GUARD_S * cfg.speed_m_s,
        }
    }

    /// Steps of Δt the vehicle takes from step n (the steps so far were all of this call's
    /// answers): k while every point is still ahead of the guideway by the guard at n + k, then 1
    /// for good.
    fn substeps(&mut self, n: u64) -> u64 {
        if self.k > 1 {
            // the same expression as the passage loop's x_ref
            let x_ref = self.x0_m + self.speed_m_s * ((n + self.k) as f64 * self.dt_s);
            if n + self.k > self.last_step || x_ref + self.front_m >= -self.guard_m {
                self.k = 1;
            }
        }
        self.k
    }
}

/// k of the coarse steps kΔt: the largest divisor of the recording decimation `every` with
/// kΔt ≤ [`RIGID_GROUND_STEP_FRACTION`]·`limit_s` and k ≤ [`MAX_RIGID_GROUND_SUBSTEPS`]; 1 without
/// a limit (or a NaN one).
fn coarse_factor(every: u64, limit_s: Option<f64>, dt_s: f64) -> u64 {
    match limit_s {
        Some(limit) if limit > 0.0 => {
            let k_max = (RIGID_GROUND_STEP_FRACTION * limit / dt_s)
                .min(every.min(MAX_RIGID_GROUND_SUBSTEPS) as f64)
                .floor() as u64;
            (1..=k_max)
                .rev()
                .find(|k| every.is_multiple_of(*k))
                .unwrap_or(1)
        }
        _ => 1,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::coupled::Smooth;
    use crate::vehicle::{ChannelSpec, Event, MaglevCar, MaglevCarParams};

    /// The car, but asking for the rail slopes.
    struct WithSlopes(MaglevCar);

    impl Vehicle for WithSlopes {
        fn point_offsets_m(&self) -> &[f64] {
            self.0.point_offsets_m()
        }
        fn prepare(&mut self, dt_s: f64) -> Result<()> {
            self.0.prepare(dt_s)
        }
        fn compute_forces(&mut self, t_s: f64, rail: &Rail, f: &mut [f64]) -> Result<()> {
            assert!(
                rail.r_slope.iter().any(|&s| s != 0.0),
                "slopes are interpolated"
            );
            self.0.compute_forces(t_s, rail, f)
        }
        fn advance(&mut self, t_s: f64) -> Result<()> {
            self.0.advance(t_s)
        }
        fn channels(&self) -> Vec<ChannelSpec> {
            self.0.channels()
        }
        fn record(&self, out: &mut [f64]) {
            self.0.record(out)
        }
        fn events(&self) -> &[Event] {
            self.0.events()
        }
        fn rigid_ground_step_limit_s(&self) -> Option<f64> {
            self.0.rigid_ground_step_limit_s()
        }
        fn change_time_step(&mut self, dt_s: f64) -> Result<()> {
            self.0.change_time_step(dt_s)
        }
    }

    /// A car that reads no slopes gets the passage it would get with them, bit for bit (the
    /// slopes are skipped, not approximated), on a sinusoidal profile over one span.
    #[test]
    fn skipping_unread_slopes_changes_nothing() {
        let p = crate::guideway::GuidewayParams {
            spans: 1,
            ..crate::guideway::GuidewayParams::paper002(1.0)
        };
        let dt = choose_time_step_s(&p, None, 0.8).unwrap();
        let grid = crate::excitation::ProfileGrid::new(80.0, 0.125, -30.0).unwrap();
        let xs = (0..grid.n).map(|j| -30.0 + j as f64 * 0.125);
        let values = xs.clone().map(|x| 1e-3 * (0.5 * x).sin()).collect();
        let slopes = xs.map(|x| 0.5e-3 * (0.5 * x).cos()).collect();
        let profile = crate::excitation::Profile::from_samples(grid, values, slopes).unwrap();
        let cfg = PassageConfig {
            free_vibration_s: 0.2,
            ..PassageConfig::standard(80.0 / 3.6, 1e-3)
        };
        let car = || MaglevCar::new(MaglevCarParams::paper002()).unwrap();
        let mut without = car();
        assert!(!without.needs_rail_slopes());
        let a = run_passage(
            &mut Guideway::new(p.clone(), dt).unwrap(),
            &mut without,
            &profile,
            &cfg,
        );
        let b = run_passage(
            &mut Guideway::new(p, dt).unwrap(),
            &mut WithSlopes(car()),
            &profile,
            &cfg,
        );
        assert_eq!(a.unwrap(), b.unwrap());
    }

    /// Done-means (issue 14): skipping spans changes no recorded bit. On three spans over a
    /// sinusoidal profile (the car with its coarse lead-in steps, the sprung mass, a train of
    /// forces), against a guideway whose spans are all updated from the start: the lazy start
    /// of `run_passage` gives every channel bit for bit, and `run_passage_recording` of channel
    /// subsets (which also stops the spans the vehicle has left, unless they are recorded)
    /// gives every recorded channel bit for bit, with fewer span updates.
    #[test]
    fn skipping_spans_changes_no_recorded_bit() {
        use crate::vehicle::{MovingForces, SprungMass, SprungMassParams};
        let p = crate::guideway::GuidewayParams {
            spans: 3,
            ..crate::guideway::GuidewayParams::paper002(1.0)
        };
        let dt = choose_time_step_s(&p, None, 0.8).unwrap();
        let grid = crate::excitation::ProfileGrid::new(150.0, 0.125, -40.0).unwrap();
        let xs = (0..grid.n).map(|j| -40.0 + j as f64 * 0.125);
        let values = xs.clone().map(|x| 1e-3 * (0.5 * x).sin()).collect();
        let slopes = xs.map(|x| 0.5e-3 * (0.5 * x).cos()).collect();
        let profile = crate::excitation::Profile::from_samples(grid, values, slopes).unwrap();
        let cfg = PassageConfig {
            free_vibration_s: 0.2,
            lead_in_m: 10.0,
            rigid_ground_multirate: true,
            ..PassageConfig::standard(80.0 / 3.6, 1e-3)
        };
        let car = || -> Box<dyn Vehicle> {
            Box::new(MaglevCar::new(MaglevCarParams::paper002()).unwrap())
        };
        let sprung = || -> Box<dyn Vehicle> {
            Box::new(
                SprungMass::new(SprungMassParams {
                    mass_kg: 4310.0,
                    stiffness_n_m: 6.806e5,
                    damping_n_s_m: 1.083e4,
                    gravity_m_s2: 9.81,
                })
                .unwrap(),
            )
        };
        let forces = || -> Box<dyn Vehicle> { Box::new(MovingForces::new(1e5, 4, 7.0).unwrap()) };
        let names = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        type Make<'a> = &'a dyn Fn() -> Box<dyn Vehicle>;
        let cases: [(&str, Make, Vec<String>); 4] = [
            (
                "car",
                &car,
                names(&["span2_mid_disp_m", "car_accel_m_s2", "magnet1_gap_dev_m"]),
            ),
            (
                "car, first span",
                &car,
                names(&["span1_end_rot_rad", "magnet20_force_n"]),
            ),
            (
                "sprung mass",
                &sprung,
                names(&["span2_mid_accel_m_s2", "mass_accel_m_s2"]),
            ),
            ("forces", &forces, names(&["span3_mid_disp_m"])),
        ];
        for (what, vehicle, subset) in cases {
            let mut all_active = Guideway::new(p.clone(), dt).unwrap();
            let zeros = vec![0.0; all_active.state().0.len()];
            all_active.start_from_rest(&zeros, &zeros, &zeros).unwrap();
            let reference =
                run_passage(&mut all_active, vehicle().as_mut(), &profile, &cfg).unwrap();
            let mut lazy = Guideway::new(p.clone(), dt).unwrap();
            let full = run_passage(&mut lazy, vehicle().as_mut(), &profile, &cfg).unwrap();
            let mut stopping = Guideway::new(p.clone(), dt).unwrap();
            let part =
                run_passage_recording(&mut stopping, vehicle().as_mut(), &profile, &cfg, &subset)
                    .unwrap();
            let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
            assert_eq!(full.channels, reference.channels);
            for (c, (a, b)) in full
                .channels
                .iter()
                .zip(full.data.iter().zip(&reference.data))
            {
                assert_eq!(bits(a), bits(b), "{what}: {} (lazy start)", c.name);
            }
            assert_eq!(part.t_s, reference.t_s);
            let got: Vec<&str> = part.channels.iter().map(|c| c.name.as_str()).collect();
            let mut want: Vec<&str> = subset.iter().map(String::as_str).collect();
            want.sort_by_key(|n| reference.channels.iter().position(|c| c.name == *n));
            assert_eq!(got, want, "{what}");
            for (c, d) in part.channels.iter().zip(&part.data) {
                let r = reference.channel(&c.name).unwrap();
                assert_eq!(bits(d), bits(r), "{what}: {} (recorded subset)", c.name);
            }
            let updates = [&all_active, &lazy, &stopping].map(|g| g.span_updates());
            eprintln!("{what}: span updates all active / lazy / stopping {updates:?}");
            assert!(
                updates[0] > updates[1] && updates[1] > updates[2],
                "{what}: {updates:?}"
            );
        }
        let e = run_passage_recording(
            &mut Guideway::new(p, dt).unwrap(),
            car().as_mut(),
            &profile,
            &cfg,
            &names(&["span9_mid_disp_m"]),
        )
        .unwrap_err();
        assert!(e.to_string().contains("span9_mid_disp_m"), "{e}");
    }

    /// A guideway state that turns non-finite between two recorded samples ends the passage when
    /// a point next reads it: a divergence naming that point and its station, not a NaN handed
    /// to the vehicle (a load that turns NaN at t = 0.5 s, between samples 20 steps apart).
    #[test]
    fn non_finite_deflection_is_a_divergence_naming_the_point() {
        struct NanAfterHalfSecond([f64; 2]);
        impl Vehicle for NanAfterHalfSecond {
            fn point_offsets_m(&self) -> &[f64] {
                &self.0
            }
            fn compute_forces(&mut self, t_s: f64, _: &Rail, f: &mut [f64]) -> Result<()> {
                f.fill(if t_s < 0.5 { 1e5 } else { f64::NAN });
                Ok(())
            }
        }
        let p = crate::guideway::GuidewayParams {
            spans: 1,
            ..crate::guideway::GuidewayParams::paper002(1.0)
        };
        let dt = choose_time_step_s(&p, None, 0.8).unwrap();
        let mut g = Guideway::new(p, dt).unwrap();
        let cfg = PassageConfig::standard(80.0 / 3.6, 1e-3);
        let mut v = NanAfterHalfSecond([2.0, 0.0]);
        let e = run_passage(&mut g, &mut v, &Smooth, &cfg).unwrap_err();
        let msg = e.to_string();
        assert!(matches!(e, Error::Diverged { .. }), "{msg}");
        // step 9814 is the first at t ≥ 0.5 s: its NaN load reaches the state of step 9815,
        // where point 1 (2 m ahead of the reference, which starts at −2.05 m) reads it
        let n = (0.5 / dt).ceil() + 1.0;
        let x = -0.05 + 80.0 / 3.6 * (n * dt);
        assert!(
            msg.contains(&format!("non-finite under point 1 at x = {x:.3} m")),
            "{msg}"
        );
    }

    /// The bundled car: limit 8.85e-4 s, Δt = 5.095e-5 s, 20 steps per sample → k = 5 (8 of the
    /// half limit would not divide 20); other decimations, no or NaN limits, unbounded limits.
    #[test]
    fn coarse_factor_divides_the_decimation_within_half_the_limit() {
        let dt = 5.0952e-5;
        assert_eq!(coarse_factor(20, Some(8.85e-4), dt), 5);
        assert_eq!(coarse_factor(16, Some(8.85e-4), dt), 8);
        assert_eq!(coarse_factor(7, Some(8.85e-4), dt), 7);
        assert_eq!(coarse_factor(7, Some(6e-4), dt), 1);
        assert_eq!(coarse_factor(1, Some(8.85e-4), dt), 1);
        assert_eq!(coarse_factor(20, None, dt), 1);
        assert_eq!(coarse_factor(20, Some(f64::NAN), dt), 1);
        assert_eq!(coarse_factor(20, Some(f64::INFINITY), dt), 20);
        assert_eq!(coarse_factor(1 << 40, Some(f64::INFINITY), dt), 1024);
    }
}
