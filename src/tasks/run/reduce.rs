//! The per-speed reduction of `maglev run`: every passage streamed into mergeable sums
//! (analysis.md §1, §7, §10–11).
//!
//! Per channel: the [`EnsembleChannel`] (dyadic sums of records and Welch estimates, window
//! statistics), counted crossings of a fine level grid (for the σ-levels, whose σ is known only
//! at the end) and of the scenario's limits (exactly). The grid is anchored on a *pilot*, the
//! first two complete realisations of the seed: μ₀ = time mean of (x₀ + x₁)/2, σ₀ = RMS(x₀ − x₁)/√2
//! (the difference removes the deterministic response). Where fewer than two of the first
//! realisations complete (a guideway so rough that most passages fail), the nominal passage (all
//! standard normals zero, the same timeline) stands in: see [`Pilot`]. The pilot depends on the
//! scenario and seed only, so runs over different ranges share it and merge.

use crate::analysis::crossings::LevelCrossings;
use crate::analysis::ensemble::{EnsembleChannel, WindowStats};
use crate::analysis::filter::ZeroPhase;
use crate::analysis::{Average, Detrend, WelchConfig, WelchPlan, Window};
use crate::coupled::PassageResult;
use crate::error::{Error, Result};
use crate::scenario::{AnalysisConfig, Barrier, Limit};
use crate::vehicle::{Event, EventKind};

/// Grid levels per pilot σ₀ (spacing h = σ₀/20: log-linear interpolation of a Gaussian crossing
/// count is then exact to h²/(8σ²) ≈ 3·10⁻⁴ relative, far below its sampling error).
pub const GRID_PER_SIGMA: usize = 20;
/// Grid half-width in pilot σ₀ (levels μ₀ ± 10σ₀).
pub const GRID_HALF_SIGMA: usize = 10;

/// Where and when a passage ended early, as far as the model says.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PassageEnd {
    /// Time [s].
    pub t_s: f64,
    /// Magnet number (1-based, travel order).
    pub magnet: usize,
    /// Station of that magnet [m].
    pub station_m: f64,
}

/// How a passage ended.
#[derive(Debug, Clone, PartialEq)]
pub enum PassageStatus {
    /// Completed.
    Ok,
    /// Ended early in magnet contact (gap ≤ 0): where, when, and the model's message.
    Contact(PassageEnd, String),
    /// Ended early with a non-finite state, with the model's message.
    Diverged(String),
}

impl PassageStatus {
    /// Name in files.
    pub fn as_str(&self) -> &'static str {
        match self {
            PassageStatus::Ok => "ok",
            PassageStatus::Contact(..) => "contact",
            PassageStatus::Diverged(_) => "diverged",
        }
    }

    /// The model's message ("" for a complete passage).
    pub fn detail(&self) -> &str {
        match self {
            PassageStatus::Ok => "",
            PassageStatus::Contact(_, m) | PassageStatus::Diverged(m) => m,
        }
    }

    /// Where and when a contact happened.
    pub fn end(&self) -> Option<PassageEnd> {
        match self {
            PassageStatus::Contact(e, _) => Some(*e),
            _ => None,
        }
    }

    /// Rebuilds a status from its name, detail and contact location.
    pub fn parse(name: &str, detail: &str, end: Option<PassageEnd>) -> Option<Self> {
        match (name, end) {
            ("ok", _) => Some(PassageStatus::Ok),
            ("contact", Some(e)) => Some(PassageStatus::Contact(e, detail.to_string())),
            ("diverged", _) => Some(PassageStatus::Diverged(detail.to_string())),
            _ => None,
        }
    }
}

/// Current clamping of one passage (analysis.md §11: counted, not a failure): the PD law asked
/// for a current outside [0, I_max], which the model cannot follow, so the magnet runs open-loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ClampCount {
    /// Magnet-steps with the current clamped (at 0 A or at I_max), summed over the magnets.
    pub events: u64,
    /// Magnets that clamped at least once.
    pub magnets: u64,
}

impl ClampCount {
    /// The clamping among a passage's counted events.
    pub fn of(events: &[Event]) -> Self {
        let clamps = events.iter().filter(|e| {
            matches!(
                e.kind,
                EventKind::CurrentClampedAtZero | EventKind::CurrentClampedAtMax
            )
        });
        let mut points: Vec<usize> = clamps.clone().map(|e| e.point).collect();
        points.sort_unstable();
        points.dedup();
        Self {
            events: clamps.map(|e| e.count).sum(),
            magnets: points.len() as u64,
        }
    }
}

/// Welch settings of a run's analysis window of `n_samples` at `fs_hz` for a bin spacing of at
/// most `resolution_hz` (`analysis.psd_resolution_hz`): Hann, 50 % overlap, constant detrend,
/// mean, nperseg = nfft = min(⌈fs/Δf⌉, N) — one segment per passage when the window is shorter
/// than 1/Δf; the ensemble average over passages supplies the degrees of freedom.
pub fn run_welch_config(n_samples: usize, fs_hz: f64, resolution_hz: f64) -> Result<WelchConfig> {
    let wanted = (fs_hz / resolution_hz).ceil();
    let nperseg = if wanted.is_finite() && wanted >= 1.0 {
        (wanted as usize).min(n_samples)
    } else {
        n_samples
    };
    welch_config_with(n_samples, nperseg)
}

/// The run's Welch settings with a given segment length (as stored in `state.parquet`).
pub fn welch_config_with(n_samples: usize, nperseg: usize) -> Result<WelchConfig> {
    WelchConfig::new(
        n_samples,
        nperseg,
        0.5,
        None,
        Window::HannPeriodic,
        Detrend::Constant,
        Average::Mean,
    )
}

/// Sperling band [Hz] (analysis.md §12.2).
pub const SPERLING_BAND_HZ: (f64, f64) = (0.5, 30.0);

/// Comfort indices of one passage at one floor point, from its Welch PSD (total response).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ComfortIndices {
    /// Sperling W_z over [`SPERLING_BAND_HZ`].
    pub sperling_wz: f64,
    /// ISO 2631-1 W_k-weighted RMS [m/s²].
    pub iso_aw_m_s2: f64,
}

impl ComfortIndices {
    /// Vertical indices of a one-sided acceleration PSD.
    pub fn of(frequency_hz: &[f64], psd: &[f64]) -> Self {
        use crate::analysis::comfort::{Direction, iso2631_aw, sperling_index};
        let (f1, f2) = SPERLING_BAND_HZ;
        Self {
            sperling_wz: sperling_index(frequency_hz, psd, f1, f2, Direction::Vertical),
            iso_aw_m_s2: iso2631_aw(frequency_hz, psd, Direction::Vertical),
        }
    }
}

/// Counted crossings at the exact levels of a channel's limits: b for upper and lower, ±b for abs.
pub fn limit_levels(limits: &[Limit], channel: &str) -> Vec<f64> {
    let mut levels: Vec<f64> = limits
        .iter()
        .filter(|l| l.channel == channel)
        .flat_map(|l| match l.barrier {
            Barrier::Abs => vec![-l.threshold, l.threshold],
            _ => vec![l.threshold],
        })
        .collect();
    levels.sort_by(f64::total_cmp);
    levels.dedup();
    levels
}

/// The reductions of one channel at one speed.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelReduction {
    /// Channel name.
    pub name: String,
    /// Its unit.
    pub unit: String,
    /// Records, Welch sums and window statistics.
    pub ensemble: EnsembleChannel,
    /// Counted crossings of the pilot-anchored grid μ₀ + jσ₀/20, |j| ≤ 200.
    pub grid: LevelCrossings,
    /// Counted crossings of the limit levels.
    pub limits: LevelCrossings,
    /// The comfort point this channel is ([`crate::vehicle::ChannelRole`]), if any.
    pub comfort_point: Option<String>,
    /// Per-passage comfort indices (realisation order) if the channel is a comfort point.
    pub comfort: Vec<(u64, ComfortIndices)>,
    /// Cut-off [Hz] of the zero-phase low-pass applied to the window record before every
    /// statistic (acceleration channels, analysis.md §1.1); comfort indices use the raw record.
    pub lowpass_hz: Option<f64>,
}

/// One channel's share of a [`PassageDigest`].
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelDigest {
    x: Vec<f64>,
    psd: Vec<f64>,
    stats: WindowStats,
    grid: LevelCrossings,
    limits: LevelCrossings,
    comfort: Option<ComfortIndices>,
}

/// What one complete passage adds to a [`SpeedResult`] (see [`SpeedResult::digest`]).
#[derive(Debug, Clone, PartialEq)]
pub struct PassageDigest {
    channels: Vec<ChannelDigest>,
    clamps: ClampCount,
}

/// The reductions of one speed.
#[derive(Debug, Clone, PartialEq)]
pub struct SpeedResult {
    /// Speed, m/s.
    pub speed_m_s: f64,
    /// Per analysed channel.
    pub channels: Vec<ChannelReduction>,
    /// Status of every passage, in realisation order.
    pub status: Vec<(u64, PassageStatus)>,
    /// Current clamping of every complete passage, in realisation order.
    pub clamps: Vec<(u64, ClampCount)>,
    /// Welch configuration and sampling rate of the window.
    pub welch: (WelchConfig, f64),
    /// Window start, s (after the rearmost magnet has left the lead-in taper).
    pub window_start_s: f64,
}

/// Samples of `name` in the window starting at sample `k0`.
fn window<'a>(r: &'a PassageResult, name: &str, k0: usize) -> Result<&'a [f64]> {
    r.channel(name)
        .map(|x| &x[k0..])
        .ok_or_else(|| Error::Numerical(format!("channel {name} missing from a passage")))
}

/// The passages that anchor a speed's level grid (module doc).
#[derive(Debug, Clone, Copy)]
pub enum Pilot<'a> {
    /// The first two complete realisations: μ₀ = time mean of (x₀ + x₁)/2,
    /// σ₀² = time mean of (x₀ − x₁)²/2.
    Pair(&'a PassageResult, &'a PassageResult),
    /// Fewer than two of the first realisations completed: the nominal passage x̄ (u = 0, the
    /// deterministic response) with the one that completed, if any: μ₀ = time mean of x̄,
    /// σ₀² = time mean of (x − x̄)², or of (x̄ − μ₀)² without one.
    Nominal(&'a PassageResult, Option<&'a PassageResult>),
}

impl Pilot<'_> {
    /// The passage whose timeline and units shape the reduction.
    fn reference(&self) -> &PassageResult {
        match *self {
            Pilot::Pair(a, _) | Pilot::Nominal(a, _) => a,
        }
    }

    /// μ₀ and σ₀² of `name` over the window from sample `k0` (see the variants).
    fn level_scale(&self, name: &str, k0: usize) -> Result<(f64, f64)> {
        let mean = |x: &mut dyn Iterator<Item = f64>, n: usize| x.sum::<f64>() / n as f64;
        Ok(match *self {
            Pilot::Pair(a, b) => {
                let (a, b) = (window(a, name, k0)?, window(b, name, k0)?);
                let n = a.len();
                (
                    mean(&mut a.iter().zip(b).map(|(x, y)| 0.5 * (x + y)), n),
                    mean(&mut a.iter().zip(b).map(|(x, y)| (x - y).powi(2)), 2 * n),
                )
            }
            Pilot::Nominal(nominal, other) => {
                let m = window(nominal, name, k0)?;
                let n = m.len();
                let mu0 = mean(&mut m.iter().copied(), n);
                let var0 = match other {
                    Some(r) => {
                        let x = window(r, name, k0)?;
                        mean(&mut x.iter().zip(m).map(|(x, y)| (x - y).powi(2)), n)
                    }
                    None => mean(&mut m.iter().map(|y| (y - mu0).powi(2)), n),
                };
                (mu0, var0)
            }
        })
    }
}

impl SpeedResult {
    /// An empty reduction at `speed_m_s` of the resolved analysis' channels (with their limits,
    /// low-pass cut-offs and comfort points) over the window from `window_start_s`, shaped by the
    /// pilot (see the module doc).
    pub fn new(
        speed_m_s: f64,
        analysis: &AnalysisConfig,
        window_start_s: f64,
        pilot: Pilot<'_>,
    ) -> Result<Self> {
        let channels = analysis.channels.as_deref().unwrap_or_default();
        let reference = pilot.reference();
        let k0 = reference.t_s.partition_point(|&t| t < window_start_s);
        let n = reference.t_s.len() - k0;
        // the true sampling rate of the record, not the nominal output interval
        let fs = 1.0 / reference.sample_interval_s();
        let cfg = run_welch_config(n, fs, analysis.psd_resolution_hz)?;
        let mut reductions = Vec::with_capacity(channels.len());
        for name in channels {
            let unit = reference
                .channels
                .iter()
                .find(|c| &c.name == name)
                .map(|c| c.unit.to_string())
                .ok_or_else(|| Error::Numerical(format!("channel {name} missing")))?;
            let (mu0, var0) = pilot.level_scale(name, k0)?;
            // a channel the irregularity does not move gets a grid on its own scale
            let sigma0 = if var0 > 0.0 {
                var0.sqrt()
            } else {
                mu0.abs().max(f64::MIN_POSITIVE) * 1e-6
            };
            reductions.push(ChannelReduction {
                name: name.clone(),
                unit,
                ensemble: EnsembleChannel::new(n, cfg.n_bins()),
                grid: LevelCrossings::uniform(
                    mu0,
                    sigma0 / GRID_PER_SIGMA as f64,
                    GRID_PER_SIGMA * GRID_HALF_SIGMA,
                )?,
                limits: LevelCrossings::new(limit_levels(&analysis.limits, name))?,
                comfort_point: analysis.comfort_points.get(name).cloned(),
                comfort: Vec::new(),
                lowpass_hz: analysis.lowpass_hz.get(name).copied(),
            });
        }
        Ok(Self {
            speed_m_s,
            channels: reductions,
            status: Vec::new(),
            clamps: Vec::new(),
            welch: (cfg, fs),
            window_start_s,
        })
    }

    /// Everything one complete passage contributes, computed without touching the reductions
    /// (so passages digest in parallel): per channel the window record, its Welch estimate,
    /// window statistics, counted crossings and comfort indices.
    pub fn digest(&self, r: &PassageResult, plan: &mut WelchPlan) -> Result<PassageDigest> {
        let k0 = r.t_s.partition_point(|&t| t < self.window_start_s);
        let t = &r.t_s[k0..];
        let f = self.frequencies_hz();
        let channels = self
            .channels
            .iter()
            .map(|c| {
                let raw = window(r, &c.name, k0)?;
                let fs = self.welch.1;
                // the comfort weightings apply to the raw record (analysis.md §12)
                let comfort = c
                    .comfort_point
                    .as_ref()
                    .map(|_| -> Result<ComfortIndices> {
                        Ok(ComfortIndices::of(&f, &plan.estimate(raw, fs)?.psd))
                    })
                    .transpose()?;
                let mut x = raw.to_vec();
                if let Some(fc) = c.lowpass_hz {
                    ZeroPhase::acceleration_lowpass(fc, fs)?.apply(&mut x)?;
                }
                let psd = plan.estimate(&x, fs)?.psd;
                let (mut grid, mut limits) = (c.grid.cleared(), c.limits.cleared());
                grid.add_record(&x);
                limits.add_record(&x);
                Ok(ChannelDigest {
                    stats: WindowStats::of(t, &x)?,
                    comfort,
                    x,
                    psd,
                    grid,
                    limits,
                })
            })
            .collect::<Result<_>>()?;
        Ok(PassageDigest {
            channels,
            clamps: ClampCount::of(&r.events),
        })
    }

    /// Adds the digest of the complete passage of realisation `i` to every channel's reductions.
    pub fn add_digest(&mut self, i: u64, d: PassageDigest) -> Result<()> {
        for (c, d) in self.channels.iter_mut().zip(d.channels) {
            c.ensemble.add(i, &d.x, &d.psd, d.stats)?;
            c.grid.merge(&d.grid)?;
            c.limits.merge(&d.limits)?;
            if let Some(ci) = d.comfort {
                let at = c.comfort.partition_point(|p| p.0 < i);
                c.comfort.insert(at, (i, ci));
            }
        }
        self.insert_status(i, PassageStatus::Ok);
        let at = self.clamps.partition_point(|c| c.0 < i);
        self.clamps.insert(at, (i, d.clamps));
        Ok(())
    }

    /// Digests and adds one complete passage of realisation `i`.
    pub fn add_passage(&mut self, i: u64, r: &PassageResult, plan: &mut WelchPlan) -> Result<()> {
        let d = self.digest(r, plan)?;
        self.add_digest(i, d)
    }

    /// Records a passage that ended early.
    pub fn add_failed(&mut self, i: u64, status: PassageStatus) -> Result<()> {
        for c in self.channels.iter_mut() {
            c.ensemble.add_failed(i)?;
        }
        self.insert_status(i, status);
        Ok(())
    }

    fn insert_status(&mut self, i: u64, status: PassageStatus) {
        let at = self.status.partition_point(|s| s.0 < i);
        self.status.insert(at, (i, status));
    }

    /// Adds a reduction over a disjoint realisation range at the same speed.
    pub fn merge(&mut self, other: &SpeedResult) -> Result<()> {
        // bit equality: both come from the same scenario
        let same_shape = self.speed_m_s.to_bits() == other.speed_m_s.to_bits()
            && self.welch == other.welch
            && self.window_start_s.to_bits() == other.window_start_s.to_bits()
            && self.channels.len() == other.channels.len()
            && self
                .channels
                .iter()
                .zip(&other.channels)
                .all(|(a, b)| a.name == b.name);
        if !same_shape {
            return Err(Error::invalid(
                "merged runs",
                format!("{} m/s", other.speed_m_s),
                "runs merge only with the same speeds, channels, window and Welch settings",
            ));
        }
        for (a, b) in self.channels.iter_mut().zip(&other.channels) {
            a.ensemble.merge(&b.ensemble)?;
            a.grid.merge(&b.grid)?;
            a.limits.merge(&b.limits)?;
            a.comfort.extend_from_slice(&b.comfort);
            a.comfort.sort_by_key(|p| p.0);
        }
        for (i, st) in &other.status {
            if self.status.binary_search_by_key(i, |s| s.0).is_ok() {
                return Err(Error::invalid(
                    "realisation ranges",
                    i,
                    "merged runs must cover disjoint realisation ranges",
                ));
            }
            self.insert_status(*i, st.clone());
        }
        self.clamps.extend_from_slice(&other.clamps);
        self.clamps.sort_by_key(|c| c.0);
        Ok(())
    }

    /// Frequencies of the Welch bins, Hz.
    pub fn frequencies_hz(&self) -> Vec<f64> {
        let (cfg, fs) = self.welch;
        (0..cfg.n_bins())
            .map(|k| k as f64 * fs / cfg.nfft as f64)
            .collect()
    }

    /// Passages that ended early.
    pub fn n_failed(&self) -> usize {
        self.status
            .iter()
            .filter(|(_, st)| *st != PassageStatus::Ok)
            .count()
    }
}

/// Test support: a 10 s record at 200 Hz of one channel, a 1.3 Hz sine of `amplitude`.
#[cfg(test)]
pub(super) fn sine_passage(channel: &str, unit: &'static str, amplitude: f64) -> PassageResult {
    let t: Vec<f64> = (0..2000).map(|k| k as f64 / 200.0).collect();
    let x = t
        .iter()
        .map(|t| amplitude * (2.0 * std::f64::consts::PI * 1.3 * t).sin())
        .collect();
    PassageResult {
        dt_s: 0.005,
        steps: 2000,
        vehicle_steps: 2000,
        start_position_m: 0.0,
        t_s: t,
        channels: vec![crate::vehicle::ChannelSpec::new(channel, unit)],
        data: vec![x],
        events: Vec::new(),
    }
}

/// Test support: the reduction at 10 m/s of `passages[range]` (window from t = 0), its pilot
/// the first two passages.
#[cfg(test)]
impl SpeedResult {
    pub(super) fn of_passages(
        analysis: &AnalysisConfig,
        passages: &[PassageResult],
        range: std::ops::Range<u64>,
    ) -> Self {
        let pilot = Pilot::Pair(&passages[0], &passages[1]);
        let mut s = SpeedResult::new(10.0, analysis, 0.0, pilot).unwrap();
        let mut plan = WelchPlan::new(s.welch.0);
        for i in range {
            s.add_passage(i, &passages[i as usize], &mut plan).unwrap();
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::crossings::count_upcrossings;
    use crate::rng::realization_rng;
    use crate::vehicle::ChannelSpec;
    use rand::RngExt;

    const FS: f64 = 100.0;
    const T_S: f64 = 60.0;
    /// Flat one-sided PSD S on [F_LO, F_HI] Hz: σ² = S·(F_HI − F_LO), ν0⁺ = √(m2/m0).
    const S: f64 = 0.25;
    const F_LO: f64 = 2.0;
    const F_HI: f64 = 6.0;
    const MEAN: f64 = 3.0;

    /// A Gaussian record with the flat spectrum (random-phase harmonics on the 1/T grid, 240 of
    /// them: Gaussian to a good approximation) around a constant mean.
    fn passage(i: u64) -> PassageResult {
        let mut rng = realization_rng(21, i).unwrap();
        let n = (T_S * FS) as usize;
        let df = 1.0 / T_S;
        let harmonics: Vec<(f64, f64)> = (1..)
            .map(|k| k as f64 * df)
            .skip_while(|&f| f < F_LO)
            .take_while(|&f| f < F_HI)
            .map(|f| (f, 2.0 * std::f64::consts::PI * rng.random::<f64>()))
            .collect();
        let a = (2.0 * S * df).sqrt();
        let t: Vec<f64> = (0..n).map(|k| k as f64 / FS).collect();
        let x = t
            .iter()
            .map(|&t| {
                MEAN + harmonics
                    .iter()
                    .map(|(f, p)| a * (2.0 * std::f64::consts::PI * f * t + p).cos())
                    .sum::<f64>()
            })
            .collect();
        PassageResult {
            dt_s: 1.0 / FS,
            steps: n as u64,
            vehicle_steps: n as u64,
            start_position_m: 0.0,
            t_s: t,
            channels: vec![ChannelSpec::new("x_m", "m")],
            data: vec![x],
            events: Vec::new(),
        }
    }

    /// The pilot-anchored grid gives counted up-crossing rates that agree with direct counting at
    /// the exact level (within the neighbouring grid counts) and with Rice's formula (within 4
    /// standard errors of the per-record counts); merging halves equals the whole.
    #[test]
    fn grid_crossings_match_direct_counts_and_rice() {
        let r = 30;
        let passages: Vec<PassageResult> = (0..r).map(passage).collect();
        let names = ["x_m".to_string()];
        let limits = [Limit {
            channel: "x_m".into(),
            barrier: Barrier::Abs,
            threshold: 4.5,
        }];
        let analysis = AnalysisConfig {
            channels: Some(names.to_vec()),
            limits: limits.to_vec(),
            psd_resolution_hz: 0.5,
            ..AnalysisConfig::default()
        };
        let build = |range| SpeedResult::of_passages(&analysis, &passages, range);
        let whole = build(0..r);
        let mut merged = build(0..11);
        merged.merge(&build(11..r)).unwrap();
        assert_eq!(merged, whole);
        assert!(merged.merge(&build(5..6)).is_err(), "overlap refused");
        let c = &whole.channels[0];
        let sigma = (S * (F_HI - F_LO)).sqrt();
        let nu0 = ((F_HI.powi(3) - F_LO.powi(3)) / 3.0 / (F_HI - F_LO)).sqrt();
        let duration = (T_S * FS - 1.0) / FS;
        for k in [0.5, 1.0, 2.0, 2.5] {
            let b = MEAN + k * sigma;
            let per_record: Vec<f64> = passages
                .iter()
                .map(|p| count_upcrossings(&p.data[0], b) as f64)
                .collect();
            let direct: f64 = per_record.iter().sum();
            let interp = c.grid.interpolated(b, true).unwrap();
            let j = c.grid.levels().partition_point(|&l| l <= b) - 1;
            let bracket = c.grid.up()[j].abs_diff(c.grid.up()[j + 1]) as f64 + 1.0;
            assert!(
                (interp - direct).abs() <= bracket,
                "k={k}: {interp} vs {direct}"
            );
            let mean = direct / r as f64;
            let sd = (per_record.iter().map(|c| (c - mean).powi(2)).sum::<f64>()
                / (r as f64 - 1.0))
                .sqrt();
            let se_rate = sd / (r as f64).sqrt() / duration;
            let rice = nu0 * (-k * k / 2.0f64).exp();
            let counted = interp / (r as f64 * duration);
            assert!(
                (counted - rice).abs() <= 4.0 * se_rate,
                "k={k}: counted {counted} Hz, Rice {rice} Hz, s.e. {se_rate}"
            );
        }
        // the limit's ±b are counted exactly
        let direct_up: u64 = passages
            .iter()
            .map(|p| count_upcrossings(&p.data[0], 4.5) as u64)
            .sum();
        assert_eq!(c.limits.levels(), [-4.5, 4.5]);
        assert_eq!(c.limits.up()[1], direct_up);
        assert!(direct_up > 0);
    }
}
