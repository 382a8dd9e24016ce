//! The pseudo-excitation passages (methods.md §2): per line one cosine and one sine deterministic
//! passage of the linear(ised) system, their responses squared and summed in line order.
//!
//! With random amplitudes the profile is r(ξ) = w(x) Σ_k [a_k cos Ω_kξ + b_k sin Ω_kξ], a_k, b_k
//! independent N(0, σ_k²) (spectra.md §5.1), ξ = x − x_start, w the lead-in taper. For a linear
//! system the random part of a channel is y(t) − ȳ(t) = Σ_k [a_k h_k^c(t) + b_k h_k^s(t)], where
//! ȳ is the smooth passage and h_k^c (h_k^s) the response to the unit profile w cos Ω_kξ (sin),
//! seen by every force point at its own station. Hence E[y] = ȳ and
//!
//!   σ_y²(t) = Σ_k σ_k² [h_k^c(t)² + h_k^s(t)²],
//!
//! the same for the rate ẏ. Each pseudo-profile here has amplitude σ_k and is sampled on the
//! synthesiser's grid with its Hermite interpolation and lead-in taper, so with lines equal to
//! cells the linear map from coefficients to response is the Monte Carlo passage's own, and σ²
//! is its expectation exactly. h is taken as (passage over the pseudo-profile) − (smooth passage)
//! of the same linear vehicle; rates are central differences on the recorded grid
//! ([`central_rate`]), the estimator a Monte Carlo ensemble uses on its records.

use super::lines::Line;
use crate::coupled::{GuidewayIrregularity, PassageConfig, PassageResult, Smooth, run_passage};
use crate::error::{Error, Result};
use crate::excitation::{Profile, ProfileGrid};
use crate::guideway::Guideway;
use crate::vehicle::{ChannelSpec, Vehicle};

/// Builds a fresh vehicle in its initial state (one per passage).
pub type VehicleFactory = Box<dyn Fn() -> Result<Box<dyn Vehicle>> + Send + Sync>;

/// The linear system and the passage every line runs.
pub struct PemSystem {
    /// The guideway at rest (cloned for every passage).
    pub guideway: Guideway,
    /// The linear(ised) vehicle.
    pub vehicle: VehicleFactory,
    /// Kinematics and recording of the passage (with the lead-in of the taper).
    pub cfg: PassageConfig,
    /// The synthesiser's profile grid (x_start, Δx, N).
    pub grid: ProfileGrid,
    /// Lead-in taper length [m] (spectra.md §5.6).
    pub taper_length_m: f64,
}

/// Which harmonic of a line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quadrature {
    /// σ cos Ωξ.
    Cos,
    /// σ sin Ωξ.
    Sin,
}

impl PemSystem {
    /// One passage of a fresh vehicle over a fresh guideway with profile `irr`.
    pub fn passage(&self, irr: &dyn GuidewayIrregularity) -> Result<PassageResult> {
        let mut guideway = self.guideway.clone();
        let mut vehicle = (self.vehicle)()?;
        run_passage(&mut guideway, vehicle.as_mut(), irr, &self.cfg)
    }

    /// The pseudo-profile A·w(x)·cos Ωξ (or sin) on the grid: samples and slopes
    /// (−AΩ sin, AΩ cos) at ξ_j = jΔx, Hermite interpolation, the lead-in taper.
    pub fn pseudo_profile(
        &self,
        omega_rad_m: f64,
        amplitude_m: f64,
        q: Quadrature,
    ) -> Result<Profile> {
        let n = self.grid.n;
        let mut values = Vec::with_capacity(n);
        let mut slopes = Vec::with_capacity(n);
        for j in 0..n {
            let (s, c) = (omega_rad_m * (j as f64 * self.grid.dx_m)).sin_cos();
            let (v, d) = match q {
                Quadrature::Cos => (c, -omega_rad_m * s),
                Quadrature::Sin => (s, omega_rad_m * c),
            };
            values.push(amplitude_m * v);
            slopes.push(amplitude_m * d);
        }
        let mut p = Profile::from_samples(self.grid, values, slopes)?;
        p.apply_lead_in_taper(self.taper_length_m)?;
        Ok(p)
    }
}

/// What to accumulate.
#[derive(Debug, Clone, PartialEq)]
pub struct PemOptions {
    /// Channels whose σ(t) is computed (names of the passage's channels).
    pub channels: Vec<String>,
    /// Of those (indices into `channels`), the ones whose evolutionary PSD is kept.
    pub epsd_channels: Vec<usize>,
    /// Keep the evolutionary PSD at every `epsd_every`-th recorded sample.
    pub epsd_every: usize,
}

/// σ(t) of every channel, and the evolutionary PSD of some.
#[derive(Debug, Clone, PartialEq)]
pub struct PemResponse {
    /// Speed [m/s].
    pub speed_m_s: f64,
    /// Sample times (those of `simulate`) [s].
    pub t_s: Vec<f64>,
    /// The channels, in [`PemOptions::channels`] order.
    pub channels: Vec<ChannelSpec>,
    /// The smooth passage of the linear vehicle, per channel (the mean of the linear system).
    pub smooth: Vec<Vec<f64>>,
    /// σ²(t) per channel.
    pub variance: Vec<Vec<f64>>,
    /// σ_ẏ²(t) per channel (central differences).
    pub rate_variance: Vec<Vec<f64>>,
    /// First spectral moment Σ_k f_k c_k(t) per channel [unit²·Hz].
    pub first_moment: Vec<Vec<f64>>,
    /// The lines.
    pub lines: Vec<Line>,
    /// Indices of `t_s` at which the evolutionary PSD is kept.
    pub epsd_t_index: Vec<usize>,
    /// `epsd[line][e][j]`: PSD per Hz of channel `epsd_channels[e]` at `t_s[epsd_t_index[j]]`.
    pub epsd: Vec<Vec<Vec<f64>>>,
    /// [`PemOptions::epsd_channels`].
    pub epsd_channels: Vec<usize>,
}

impl PemResponse {
    /// σ(t) of channel `c`.
    pub fn sigma(&self, c: usize) -> Vec<f64> {
        self.variance[c].iter().map(|v| v.sqrt()).collect()
    }
}

/// ẋ by central differences on a uniform grid of spacing `dt_s` (one-sided at the ends).
pub fn central_rate(x: &[f64], dt_s: f64) -> Vec<f64> {
    let n = x.len();
    if n < 2 {
        return vec![0.0; n];
    }
    let mut r = Vec::with_capacity(n);
    r.push((x[1] - x[0]) / dt_s);
    for k in 1..n - 1 {
        r.push((x[k + 1] - x[k - 1]) / (2.0 * dt_s));
    }
    r.push((x[n - 1] - x[n - 2]) / dt_s);
    r
}

/// One line's contribution, for the selected channels.
struct Contribution {
    square: Vec<Vec<f64>>,
    rate_square: Vec<Vec<f64>>,
}

/// The indices of `names` in `channels`; an unknown name is an error naming it.
fn channel_indices(channels: &[ChannelSpec], names: &[String]) -> Result<Vec<usize>> {
    names
        .iter()
        .map(|n| {
            channels.iter().position(|c| &c.name == n).ok_or_else(|| {
                Error::invalid(
                    "channel",
                    n,
                    format!(
                        "not a channel of this passage; available: {}",
                        channels
                            .iter()
                            .map(|c| c.name.as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                )
            })
        })
        .collect()
}

/// σ(t) by the pseudo-excitation method: two passages per line (in parallel over lines on the
/// current rayon pool), contributions summed in line order, so the result is bit-identical for
/// any thread count.
pub fn pseudo_excitation(
    system: &PemSystem,
    lines: &[Line],
    opts: &PemOptions,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<PemResponse> {
    let base = system.passage(&Smooth)?;
    let idx = channel_indices(&base.channels, &opts.channels)?;
    let n_t = base.t_s.len();
    let dt_rec = if n_t > 1 {
        base.t_s[1] - base.t_s[0]
    } else {
        1.0
    };
    let nc = idx.len();
    let epsd_t_index: Vec<usize> = (0..n_t).step_by(opts.epsd_every.max(1)).collect();
    let v = system.cfg.speed_m_s;
    let mut out = PemResponse {
        speed_m_s: v,
        t_s: base.t_s.clone(),
        channels: idx.iter().map(|&i| base.channels[i].clone()).collect(),
        smooth: idx.iter().map(|&i| base.data[i].clone()).collect(),
        variance: vec![vec![0.0; n_t]; nc],
        rate_variance: vec![vec![0.0; n_t]; nc],
        first_moment: vec![vec![0.0; n_t]; nc],
        lines: lines.to_vec(),
        epsd_t_index,
        epsd: Vec::with_capacity(lines.len()),
        epsd_channels: opts.epsd_channels.clone(),
    };
    let work = |_: &mut (), k: u64| -> Result<Contribution> {
        let line = &lines[k as usize];
        let amp = line.variance_m2.sqrt();
        let mut square = vec![vec![0.0; n_t]; nc];
        let mut rate_square = vec![vec![0.0; n_t]; nc];
        for q in [Quadrature::Cos, Quadrature::Sin] {
            let profile = system.pseudo_profile(line.omega_rad_m, amp, q)?;
            let r = system.passage(&profile)?;
            if r.t_s.len() != n_t {
                return Err(Error::Numerical(format!(
                    "line {k}: {} samples against {n_t} of the smooth passage",
                    r.t_s.len()
                )));
            }
            for (c, &i) in idx.iter().enumerate() {
                let h: Vec<f64> = r.data[i]
                    .iter()
                    .zip(&base.data[i])
                    .map(|(a, b)| a - b)
                    .collect();
                let hr = central_rate(&h, dt_rec);
                for t in 0..n_t {
                    square[c][t] += h[t] * h[t];
                    rate_square[c][t] += hr[t] * hr[t];
                }
            }
        }
        Ok(Contribution {
            square,
            rate_square,
        })
    };
    let consume = |k: u64, c: Contribution| -> Result<()> {
        let line = &lines[k as usize];
        let (f, df) = (line.frequency_hz(v), line.width_hz(v));
        for ch in 0..nc {
            for t in 0..n_t {
                out.variance[ch][t] += c.square[ch][t];
                out.rate_variance[ch][t] += c.rate_square[ch][t];
                out.first_moment[ch][t] += f * c.square[ch][t];
            }
        }
        out.epsd.push(
            opts.epsd_channels
                .iter()
                .map(|&e| {
                    out.epsd_t_index
                        .iter()
                        .map(|&t| c.square[e][t] / df)
                        .collect()
                })
                .collect(),
        );
        progress(1);
        Ok(())
    };
    crate::ordered::for_each_in_order(0..lines.len() as u64, || (), work, consume)?;
    Ok(out)
}
