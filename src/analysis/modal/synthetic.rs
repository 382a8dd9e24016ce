//! Synthetic records with known modes, for checking a first-frequency estimator across a
//! population of inputs rather than at hand-picked points (the benchmark suite
//! `benches/frequency_suite.rs` and the CI subset `tests/frequency_suite.rs`).
//!
//! A record is Σ_m φ_m q_m(t) + drift + harmonics + noise, channel by channel, where each modal
//! coordinate q_m is an AR(2) resonator driven by white noise,
//!
//!   q_k = 2r cos θ · q_{k−1} − r² q_{k−2} + e_k,  r = e^{−ζω_nΔt},  θ = ω_nΔt√(1 − ζ²),
//!
//! whose poles λ = r e^{±iθ} are exactly those of the continuous mode (ω_n, ζ) sampled at Δt, so
//! the true first frequency is f_n = ω_n/2π and μ = ln λ/Δt recovers it without bias. An
//! acceleration record takes the second difference of q times fs², whose spectrum rises as ω⁴ at
//! low frequency. Measurement noise is white, per channel, with a standard deviation stated as a
//! fraction of that channel's signal.
//!
//! [`RecordSpec::frequency_bound`] gives the Cramér–Rao bound on f_n of mode 1 for this generator
//! by Whittle's Fisher information of the multichannel Gaussian process, and
//! [`RecordSpec::snr_near_first_mode`] the signal-to-noise ratio around it; both decide whether
//! 1 % accuracy is statistically reachable on a record.

use std::f64::consts::PI;

use nalgebra::{DMatrix, DVector};
use rand::{Rng, RngExt};
use rand_distr::StandardNormal;

use crate::error::Result;
use crate::rng::realization_rng;

/// The physical quantity a record holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quantity {
    /// The modal coordinates themselves (flat spectrum below the modes).
    Displacement,
    /// Their second difference times fs² (spectrum rising with ω⁴ below the modes).
    Acceleration,
}

/// One mode of a synthetic record.
#[derive(Debug, Clone, PartialEq)]
pub struct SyntheticMode {
    /// Undamped natural frequency f_n, Hz.
    pub f_hz: f64,
    /// Damping ratio ζ.
    pub damping_ratio: f64,
    /// Shape: the factor of q_m in each channel.
    pub shape: Vec<f64>,
    /// Standard deviation of the AR(2) innovation e_k.
    pub innovation_sd: f64,
}

impl SyntheticMode {
    /// AR(2) coefficients (a₁, a₂) of q_k = a₁q_{k−1} + a₂q_{k−2} + e_k at sampling rate `fs`.
    fn ar2(&self, fs: f64) -> (f64, f64) {
        ar2(self.f_hz, self.damping_ratio, fs)
    }
}

fn ar2(f_hz: f64, zeta: f64, fs: f64) -> (f64, f64) {
    let w = 2.0 * PI * f_hz / fs;
    let r = (-zeta * w).exp();
    (2.0 * r * (w * (1.0 - zeta * zeta).sqrt()).cos(), -r * r)
}

/// A sinusoid of rotating machinery or mains, added to every channel with its own factor.
#[derive(Debug, Clone, PartialEq)]
pub struct Harmonic {
    /// Frequency, Hz.
    pub f_hz: f64,
    /// Amplitude per channel.
    pub amplitude: Vec<f64>,
}

/// What a synthetic record is made of.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordSpec {
    /// Sampling rate, Hz.
    pub fs_hz: f64,
    /// Samples per channel.
    pub n_samples: usize,
    /// Channels.
    pub n_channels: usize,
    /// Modes, by ascending frequency (mode 0 is the first mode).
    pub modes: Vec<SyntheticMode>,
    /// Quantity recorded.
    pub quantity: Quantity,
    /// White measurement noise, as a fraction of each channel's signal standard deviation.
    pub noise_fraction: f64,
    /// Low-frequency drift (a sum of AR(1) processes with corners at 0.003–0.1 Hz, a 1/f-like
    /// spectrum), standard deviation as a fraction of each channel's signal standard deviation.
    pub drift_fraction: f64,
    /// Sinusoids.
    pub harmonics: Vec<Harmonic>,
}

/// A generated record: the channels and the truth.
#[derive(Debug, Clone, PartialEq)]
pub struct SyntheticRecord {
    /// Channels, each `n_samples` long.
    pub channels: Vec<Vec<f64>>,
    /// Sampling rate, Hz.
    pub fs_hz: f64,
    /// The true first frequency f_n of mode 0, Hz.
    pub f1_hz: f64,
}

/// Corner frequencies of the drift's AR(1) components, Hz.
const DRIFT_CORNERS_HZ: [f64; 4] = [0.003, 0.01, 0.03, 0.1];

impl RecordSpec {
    /// Record length, s.
    pub fn duration_s(&self) -> f64 {
        self.n_samples as f64 / self.fs_hz
    }

    /// Cycles of the first mode in the record.
    pub fn first_mode_cycles(&self) -> f64 {
        self.modes[0].f_hz * self.duration_s()
    }

    /// Generates the record from the random stream `rng`.
    pub fn generate(&self, rng: &mut impl Rng) -> SyntheticRecord {
        let n = self.n_samples;
        let fs = self.fs_hz;
        let mut signal = vec![vec![0.0; n]; self.n_channels];
        for m in &self.modes {
            let q = self.modal_coordinate(m, rng);
            for (y, phi) in signal.iter_mut().zip(&m.shape) {
                for (v, qk) in y.iter_mut().zip(&q) {
                    *v += phi * qk;
                }
            }
        }
        let sd: Vec<f64> = signal.iter().map(|y| standard_deviation(y)).collect();
        for h in &self.harmonics {
            let phase = 2.0 * PI * rng.random::<f64>();
            for (y, a) in signal.iter_mut().zip(&h.amplitude) {
                for (k, v) in y.iter_mut().enumerate() {
                    *v += a * (2.0 * PI * h.f_hz * k as f64 / fs + phase).sin();
                }
            }
        }
        for (y, s) in signal.iter_mut().zip(&sd) {
            if self.drift_fraction > 0.0 {
                let d = drift(n, fs, rng);
                let scale = self.drift_fraction * s / standard_deviation(&d);
                for (v, dk) in y.iter_mut().zip(&d) {
                    *v += scale * dk;
                }
            }
            let noise_sd = self.noise_fraction * s;
            for v in y.iter_mut() {
                *v += noise_sd * rng.sample::<f64, _>(StandardNormal);
            }
        }
        SyntheticRecord {
            channels: signal,
            fs_hz: fs,
            f1_hz: self.modes[0].f_hz,
        }
    }

    /// One mode's coordinate (or its acceleration), after a burn-in of 10 time constants.
    fn modal_coordinate(&self, m: &SyntheticMode, rng: &mut impl Rng) -> Vec<f64> {
        let (a1, a2) = m.ar2(self.fs_hz);
        let burn = (10.0 / (m.damping_ratio * 2.0 * PI * m.f_hz) * self.fs_hz).ceil() as usize;
        let extra = match self.quantity {
            Quantity::Displacement => 0,
            Quantity::Acceleration => 2,
        };
        let (mut q1, mut q2) = (0.0, 0.0);
        let mut q = Vec::with_capacity(self.n_samples + extra);
        for k in 0..burn + self.n_samples + extra {
            let e: f64 = rng.sample(StandardNormal);
            let v = a1 * q1 + a2 * q2 + m.innovation_sd * e;
            (q1, q2) = (v, q1);
            if k >= burn {
                q.push(v);
            }
        }
        match self.quantity {
            Quantity::Displacement => q,
            Quantity::Acceleration => {
                let fs2 = self.fs_hz * self.fs_hz;
                q.windows(3)
                    .map(|w| (w[2] - 2.0 * w[1] + w[0]) * fs2)
                    .collect()
            }
        }
    }

    /// Spectral density (two-sided, per rad/sample, up to the common factor 1/2π) of mode `m`'s
    /// recorded coordinate at normalised frequency λ ∈ [0, π].
    fn modal_density(&self, f_hz: f64, zeta: f64, sd: f64, lambda: f64) -> f64 {
        let (a1, a2) = ar2(f_hz, zeta, self.fs_hz);
        let (c1, s1) = (lambda.cos(), lambda.sin());
        let (c2, s2) = ((2.0 * lambda).cos(), (2.0 * lambda).sin());
        let re = 1.0 - a1 * c1 - a2 * c2;
        let im = a1 * s1 + a2 * s2;
        let base = sd * sd / (re * re + im * im);
        match self.quantity {
            Quantity::Displacement => base,
            // |1 − e^{−iλ}|⁴ fs⁴ = (2 − 2 cos λ)² fs⁴
            Quantity::Acceleration => base * ((2.0 - 2.0 * c1) * self.fs_hz.powi(2)).powi(2),
        }
    }

    /// Measurement-noise variance of each channel (the signal variance of the modes, from the
    /// spectral densities, times the noise fraction squared).
    fn noise_variances(&self) -> Vec<f64> {
        let grid = self.lambda_grid();
        (0..self.n_channels)
            .map(|c| {
                let var: f64 = grid
                    .iter()
                    .map(|&(l, w)| {
                        self.modes
                            .iter()
                            .map(|m| {
                                m.shape[c].powi(2)
                                    * self.modal_density(
                                        m.f_hz,
                                        m.damping_ratio,
                                        m.innovation_sd,
                                        l,
                                    )
                            })
                            .sum::<f64>()
                            * w
                    })
                    .sum::<f64>()
                    / PI;
                var * self.noise_fraction.powi(2)
            })
            .collect()
    }

    /// Quadrature nodes and weights on [0, π] that resolve every mode: λ = λ_m + γ_m tan φ with
    /// uniform φ around each mode (γ_m its half-power half-width), merged and sorted, then the
    /// trapezoid rule.
    fn lambda_grid(&self) -> Vec<(f64, f64)> {
        let mut nodes: Vec<f64> = (0..=2000).map(|k| PI * k as f64 / 2000.0).collect();
        for m in &self.modes {
            let l0 = 2.0 * PI * m.f_hz / self.fs_hz;
            let g = (m.damping_ratio * l0).max(1e-9);
            let (lo, hi) = ((-l0 / g).atan(), ((PI - l0) / g).atan());
            let k = 4000;
            nodes.extend((0..=k).map(|i| {
                let phi = lo + (hi - lo) * i as f64 / k as f64;
                (l0 + g * phi.tan()).clamp(0.0, PI)
            }));
        }
        nodes.sort_by(f64::total_cmp);
        nodes.dedup();
        let mut out = Vec::with_capacity(nodes.len());
        for (i, &l) in nodes.iter().enumerate() {
            let left = if i > 0 { l - nodes[i - 1] } else { 0.0 };
            let right = nodes.get(i + 1).map_or(0.0, |r| r - l);
            out.push((l, 0.5 * (left + right)));
        }
        out
    }

    /// Cramér–Rao bound on the relative standard deviation of f_n of mode 0, with its damping
    /// ratio and innovation level unknown too (the other modes and the noise known): Whittle's
    /// Fisher information of a stationary Gaussian vector process of N samples,
    ///
    ///   I_ab = (N/2π) ∫₀^π tr(S⁻¹ ∂_a S S⁻¹ ∂_b S) dλ,  S(λ) = Σ_m s_m(λ) φ_m φ_mᵀ + diag(σ²_noise),
    ///
    /// where only s₀ depends on the parameters, so the trace is ∂_a s₀ ∂_b s₀ (φ₀ᵀS⁻¹φ₀)²; the
    /// bound is √((I⁻¹)_ff)/f_n. For one mode without noise and small ζ it tends to √(ζ/(2πN_c))
    /// with N_c the cycles in the record. Drift and harmonics are left out (they lie away from the
    /// mode in the suite).
    pub fn frequency_bound(&self) -> f64 {
        let m0 = &self.modes[0];
        let noise = self.noise_variances();
        let params = [m0.f_hz, m0.damping_ratio, m0.innovation_sd];
        let density = |p: &[f64; 3], l: f64| self.modal_density(p[0], p[1], p[2], l);
        let mut info = DMatrix::<f64>::zeros(3, 3);
        let phi0 = DVector::from_column_slice(&m0.shape);
        for (l, w) in self.lambda_grid() {
            let mut s = DMatrix::<f64>::from_diagonal(&DVector::from_column_slice(&noise));
            for m in &self.modes {
                let phi = DVector::from_column_slice(&m.shape);
                s += &phi
                    * phi.transpose()
                    * self.modal_density(m.f_hz, m.damping_ratio, m.innovation_sd, l);
            }
            let Some(x) = s.clone().cholesky().map(|c| c.solve(&phi0)) else {
                continue;
            };
            let c = phi0.dot(&x);
            let grad: Vec<f64> = (0..3)
                .map(|a| {
                    let h = 1e-6 * params[a];
                    let (mut up, mut dn) = (params, params);
                    up[a] += h;
                    dn[a] -= h;
                    (density(&up, l) - density(&dn, l)) / (2.0 * h)
                })
                .collect();
            for a in 0..3 {
                for b in 0..3 {
                    info[(a, b)] += grad[a] * grad[b] * c * c * w;
                }
            }
        }
        info *= self.n_samples as f64 / (2.0 * PI);
        info.try_inverse()
            .map_or(f64::INFINITY, |inv| inv[(0, 0)].max(0.0).sqrt() / m0.f_hz)
    }

    /// Ratio of mode 0's power to the measurement noise's within f_n(1 ± 2ζ), over all channels.
    pub fn snr_near_first_mode(&self) -> f64 {
        let m0 = &self.modes[0];
        let noise: f64 = self.noise_variances().iter().sum();
        let l0 = 2.0 * PI * m0.f_hz / self.fs_hz;
        let (lo, hi) = (
            l0 * (1.0 - 2.0 * m0.damping_ratio),
            l0 * (1.0 + 2.0 * m0.damping_ratio),
        );
        let gain: f64 = m0.shape.iter().map(|p| p * p).sum();
        let (mut signal, mut width) = (0.0, 0.0);
        for (l, w) in self.lambda_grid() {
            if (lo..=hi).contains(&l) {
                signal +=
                    gain * self.modal_density(m0.f_hz, m0.damping_ratio, m0.innovation_sd, l) * w;
                width += w;
            }
        }
        // white noise of variance v has density v (two-sided, same normalisation) over [0, π]
        signal / (noise * width)
    }
}

/// A 1/f-like drift: the sum of unit AR(1) processes with corners at [`DRIFT_CORNERS_HZ`], each
/// weighted so that the components carry equal variance per octave.
fn drift(n: usize, fs: f64, rng: &mut impl Rng) -> Vec<f64> {
    let mut out = vec![0.0; n];
    for fc in DRIFT_CORNERS_HZ {
        let a = (-2.0 * PI * fc / fs).exp();
        let mut x = 0.0;
        for v in out.iter_mut() {
            x = a * x + (1.0 - a * a).sqrt() * rng.sample::<f64, _>(StandardNormal);
            *v += x;
        }
    }
    out
}

fn standard_deviation(y: &[f64]) -> f64 {
    let n = y.len() as f64;
    let mean = y.iter().sum::<f64>() / n;
    (y.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n).sqrt()
}

/// Classes of the population of records.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RecordClass {
    /// 1–4 modes, ζ 0.5–5 %, f₁ from 0.5 Hz to 0.08·fs, fs 20–200 Hz, 1–6 channels, 10–60 min,
    /// white noise at 2–50 % of the signal sd; displacement.
    Baseline,
    /// As the baseline, recorded as acceleration.
    Acceleration,
    /// As the baseline, with a 1/f drift of 0.5–3 signal sd.
    Drift,
    /// As the baseline, with 1–2 machinery harmonics, one below the first mode.
    Harmonics,
    /// Two modes 2–5 % apart with different shapes, 2–6 channels.
    CloseModes,
    /// As the baseline, one channel.
    OneChannel,
    /// As the baseline, 2–5 min.
    Short,
}

impl RecordClass {
    /// Every class.
    pub const ALL: [RecordClass; 7] = [
        RecordClass::Baseline,
        RecordClass::Acceleration,
        RecordClass::Drift,
        RecordClass::Harmonics,
        RecordClass::CloseModes,
        RecordClass::OneChannel,
        RecordClass::Short,
    ];

    /// Name in tables.
    pub fn name(self) -> &'static str {
        match self {
            RecordClass::Baseline => "baseline",
            RecordClass::Acceleration => "acceleration",
            RecordClass::Drift => "drift",
            RecordClass::Harmonics => "harmonics",
            RecordClass::CloseModes => "close_modes",
            RecordClass::OneChannel => "one_channel",
            RecordClass::Short => "short",
        }
    }

    /// The record `index` of this class from the family `seed`: its parameters are drawn from
    /// realisation stream (seed, index) (conventions.md §6), and so is its signal, after them.
    pub fn draw(self, seed: u64, index: u64) -> Result<(RecordSpec, SyntheticRecord)> {
        let mut rng = realization_rng(seed, index)?;
        let spec = self.spec(&mut rng);
        let record = spec.generate(&mut rng);
        Ok((spec, record))
    }

    fn spec(self, rng: &mut impl Rng) -> RecordSpec {
        let log_uniform = |rng: &mut dyn FnMut() -> f64, lo: f64, hi: f64| {
            (lo.ln() + (hi.ln() - lo.ln()) * rng()).exp()
        };
        let mut u = || rng.random::<f64>();
        let fs = log_uniform(&mut u, 20.0, 200.0);
        let f1 = log_uniform(&mut u, 0.5, 0.08 * fs);
        let minutes = match self {
            RecordClass::Short => 2.0 + 3.0 * u(),
            _ => 10.0 + 50.0 * u(),
        };
        let n_channels = match self {
            RecordClass::OneChannel => 1,
            RecordClass::CloseModes => 2 + (u() * 5.0) as usize,
            _ => 1 + (u() * 6.0) as usize,
        };
        let n_modes = match self {
            RecordClass::CloseModes => 2 + (u() * 2.0) as usize,
            _ => 1 + (u() * 4.0) as usize,
        };
        let mut freqs = vec![f1];
        if self == RecordClass::CloseModes {
            freqs.push(f1 * (1.02 + 0.03 * u()));
        }
        while freqs.len() < n_modes {
            // higher modes 1.3–3.5× the previous, below 0.35 fs
            let next = freqs.last().copied().unwrap_or(f1) * (1.3 + 2.2 * u());
            if next > 0.35 * fs {
                break;
            }
            freqs.push(next);
        }
        let mut first_shape: Vec<f64> = Vec::new();
        let modes = freqs
            .iter()
            .enumerate()
            .map(|(m, &f)| {
                let zeta = log_uniform(&mut u, 0.005, 0.05);
                let shape: Vec<f64> = (0..n_channels)
                    .map(|c| {
                        let sign = if u() < 0.5 { -1.0 } else { 1.0 };
                        if m == 0 {
                            sign * (0.3 + 0.7 * u())
                        } else if self == RecordClass::CloseModes && m == 1 {
                            // mode 0's shape with every other channel reversed, rescaled: a
                            // distinct shape, as two close modes need to be told apart
                            let flip = if c % 2 == 1 { -1.0 } else { 1.0 };
                            flip * first_shape[c] * (0.5 + u())
                        } else {
                            sign * u()
                        }
                    })
                    .collect();
                if m == 0 {
                    first_shape = shape.clone();
                }
                // modal response variance ∝ innovation² /(4ζω³Δt³)-like: draw the *response* sd
                // 0.3–1 relative, and set the innovation from the AR(2) variance
                let (a1, a2) = ar2(f, zeta, fs);
                let var_unit = (1.0 - a2) / ((1.0 + a2) * ((1.0 - a2).powi(2) - a1 * a1));
                let response_sd = log_uniform(&mut u, 0.3, 1.0);
                SyntheticMode {
                    f_hz: f,
                    damping_ratio: zeta,
                    shape,
                    innovation_sd: response_sd / var_unit.sqrt(),
                }
            })
            .collect::<Vec<_>>();
        let noise_fraction = log_uniform(&mut u, 0.02, 0.5);
        let drift_fraction = if self == RecordClass::Drift {
            0.5 + 2.5 * u()
        } else {
            0.0
        };
        let harmonics = if self == RecordClass::Harmonics {
            let mut h = vec![f1 * (0.4 + 0.5 * u())];
            if u() < 0.5 {
                h.push(f1 * (1.15 + 0.6 * u()));
            }
            h.into_iter()
                .map(|f_hz| Harmonic {
                    f_hz,
                    amplitude: (0..n_channels).map(|_| 0.1 + 0.4 * u()).collect(),
                })
                .collect()
        } else {
            Vec::new()
        };
        let quantity = if self == RecordClass::Acceleration {
            Quantity::Acceleration
        } else {
            Quantity::Displacement
        };
        RecordSpec {
            fs_hz: fs,
            n_samples: (minutes * 60.0 * fs) as usize,
            n_channels,
            modes,
            quantity,
            noise_fraction,
            drift_fraction,
            harmonics,
        }
    }
}

/// A free decay: y(t) = A e^{−ζω_n t} cos(ω_d t + φ) + white noise, ω_d = ω_n√(1 − ζ²), the
/// response of a mode released from rest at a displacement (the record `--method decay` fits).
#[derive(Debug, Clone, PartialEq)]
pub struct DecaySpec {
    /// Sampling rate, Hz.
    pub fs_hz: f64,
    /// Samples.
    pub n_samples: usize,
    /// Undamped natural frequency f_n, Hz.
    pub f_hz: f64,
    /// Damping ratio.
    pub damping_ratio: f64,
    /// Noise standard deviation as a fraction of the initial amplitude A.
    pub noise_fraction: f64,
}

impl DecaySpec {
    /// The decay `index` of the family `seed`, from realisation stream (seed, index): f_n 1–50 Hz,
    /// ζ 0.5–5 %, noise 0.5–5 % of the initial amplitude (log-uniform), fs 10–40 f_n, and a
    /// record of min(40 cycles, the time to decay to 1 %).
    pub fn draw(seed: u64, index: u64) -> Result<(DecaySpec, SyntheticRecord)> {
        let mut rng = realization_rng(seed, index)?;
        let mut log_uniform =
            |lo: f64, hi: f64| (lo.ln() + (hi.ln() - lo.ln()) * rng.random::<f64>()).exp();
        let f_hz = log_uniform(1.0, 50.0);
        let damping_ratio = log_uniform(0.005, 0.05);
        let noise_fraction = log_uniform(0.005, 0.05);
        let fs_hz = f_hz * log_uniform(10.0, 40.0);
        let duration_s = (40.0 / f_hz).min(100f64.ln() / (damping_ratio * 2.0 * PI * f_hz));
        let spec = DecaySpec {
            fs_hz,
            n_samples: (duration_s * fs_hz) as usize,
            f_hz,
            damping_ratio,
            noise_fraction,
        };
        let record = spec.generate(&mut rng);
        Ok((spec, record))
    }

    /// The record (one channel) from `rng`: a random phase, A = 1.
    pub fn generate(&self, rng: &mut impl Rng) -> SyntheticRecord {
        let w = 2.0 * PI * self.f_hz;
        let wd = w * (1.0 - self.damping_ratio.powi(2)).sqrt();
        let phase = 2.0 * PI * rng.random::<f64>();
        let y = (0..self.n_samples)
            .map(|k| {
                let t = k as f64 / self.fs_hz;
                (-self.damping_ratio * w * t).exp() * (wd * t + phase).cos()
                    + self.noise_fraction * rng.sample::<f64, _>(StandardNormal)
            })
            .collect();
        SyntheticRecord {
            channels: vec![y],
            fs_hz: self.fs_hz,
            f1_hz: self.f_hz,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One mode, no noise, ζ small: the bound tends to √(ζ/(2πN_c)).
    #[test]
    fn bound_of_one_clean_mode_is_the_lorentzian_limit() {
        let spec = RecordSpec {
            fs_hz: 50.0,
            n_samples: 180_000,
            n_channels: 1,
            modes: vec![SyntheticMode {
                f_hz: 2.0,
                damping_ratio: 0.01,
                shape: vec![1.0],
                innovation_sd: 1.0,
            }],
            quantity: Quantity::Displacement,
            noise_fraction: 1e-6,
            drift_fraction: 0.0,
            harmonics: Vec::new(),
        };
        let limit = (0.01 / (2.0 * PI * spec.first_mode_cycles())).sqrt();
        let b = spec.frequency_bound();
        assert!((b / limit - 1.0).abs() < 0.02, "{b} vs {limit}");
    }

    /// The generated variance equals the spectral density's integral (the normalisation the
    /// bound and the SNR use), within the sampling error of the record.
    #[test]
    fn generated_variance_matches_the_spectral_density() {
        let spec = RecordSpec {
            fs_hz: 50.0,
            n_samples: 180_000,
            n_channels: 2,
            modes: vec![SyntheticMode {
                f_hz: 2.0,
                damping_ratio: 0.02,
                shape: vec![1.0, -0.5],
                innovation_sd: 0.1,
            }],
            quantity: Quantity::Acceleration,
            noise_fraction: 0.1,
            drift_fraction: 0.0,
            harmonics: Vec::new(),
        };
        let mut rng = realization_rng(3, 0).unwrap();
        let rec = spec.generate(&mut rng);
        let want = spec.noise_variances()[1] / spec.noise_fraction.powi(2);
        let got =
            standard_deviation(&rec.channels[1]).powi(2) / (1.0 + spec.noise_fraction.powi(2));
        // narrow-band variance: relative sd ≈ 1/√(ζωT) = 3.3 %; 4 sd
        assert!((got / want - 1.0).abs() < 0.133, "{got} vs {want}");
    }
}
