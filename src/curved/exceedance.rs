//! Exceedance of the gap deviations in `curve-response` (analysis.md §7, §9, §11): Monte Carlo
//! over the paths beside the Gaussian first-passage estimates of the stationary response.
//!
//! The linearised response is stationary, zero-mean and (without parametric noise) Gaussian, and
//! its spectral moments are known exactly, so the Gaussian inputs are not estimated:
//!
//! ```text
//! λ0 = σ² = P_xx,   λ2 = σ_ẋ² = P_ẋẋ          (stationary Lyapunov covariance, model-curved.md §8.6)
//! ν0⁺ = σ_ẋ / (2π σ)                          (conventions.md §5)
//! λ1 = ∫₀^∞ ω G(ω) dω = 2π ∫₀^∞ f W(f) df     (W the analytic PSD 2[H Q Hᴴ]_xx, by quadrature)
//! q = √(1 − λ1²/(λ0 λ2)),  δ_e = q^1.2        (Vanmarcke's bandwidth)
//! ```
//!
//! λ1 is integrated by adaptive Gauss–Kronrod decade by decade from f = 0 to `f_high_hz`
//! = 10⁵ × the fastest pole |λ|max/2π; W ~ f⁻⁴ there, so the truncated tail is ~10⁻¹⁰ of λ1.

use super::scenario::{CurvedAnalysis, gap_channel};
use super::stochastic::AxisSde;
use crate::analysis::extremes::{ExtremeFit, MIN_FIT_SAMPLES};
use crate::analysis::first_passage::{
    poisson_double, poisson_single, vanmarcke_double, vanmarcke_single,
};
use crate::analysis::intervals::{clopper_pearson, wilson};
use crate::curved::params::Axis;
use crate::error::{Error, Result};
use crate::numerics::quadrature::adaptive_gauss_kronrod;
use crate::scenario::Barrier;

use nalgebra::DMatrix;
use std::f64::consts::PI;

/// One exceedance level of a gap deviation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GapLevel {
    /// Barrier type.
    pub barrier: Barrier,
    /// Threshold b \[m\] (for `abs`, |x| > b).
    pub threshold: f64,
    /// k of a σ-level (|x| > kσ), `None` for a scenario limit.
    pub level_sigma: Option<f64>,
}

impl GapLevel {
    /// The σ-levels (abs barrier, the response has zero mean) and then the scenario's limits of
    /// `axis`'s gap channel.
    pub fn for_axis(axis: Axis, sigma: f64, analysis: &CurvedAnalysis) -> Vec<GapLevel> {
        let channel = gap_channel(axis);
        analysis
            .levels_sigma
            .iter()
            .map(|&k| GapLevel {
                barrier: Barrier::Abs,
                threshold: k * sigma,
                level_sigma: Some(k),
            })
            .chain(
                analysis
                    .limits
                    .iter()
                    .filter(|l| l.channel == channel)
                    .map(|l| GapLevel {
                        barrier: l.barrier,
                        threshold: l.threshold,
                        level_sigma: None,
                    }),
            )
            .collect()
    }

    /// The window statistic this barrier is about, from the window's (min, max): max (upper),
    /// −min (lower), max |x| (abs); "exceeded" is "statistic > [`Self::oriented`]".
    pub fn statistic(&self, (min, max): (f64, f64)) -> f64 {
        match self.barrier {
            Barrier::Upper => max,
            Barrier::Lower => -min,
            Barrier::Abs => max.max(-min),
        }
    }

    /// The level the statistic is compared with: b, −b (lower), b.
    pub fn oriented(&self) -> f64 {
        if self.barrier == Barrier::Lower {
            -self.threshold
        } else {
            self.threshold
        }
    }

    /// Whether a window with extremes (min, max) exceeds the level.
    pub fn exceeded(&self, extremes: (f64, f64)) -> bool {
        self.statistic(extremes) > self.oriented()
    }

    /// Crossings of the level in a sampled record (analysis.md §7): up-crossings
    /// x_k < b ≤ x_{k+1} (upper), down-crossings x_k > b ≥ x_{k+1} (lower), both out of
    /// [−b, b] (abs).
    pub fn crossings(&self, record: &[f64]) -> u64 {
        let b = self.threshold;
        let up = |b: f64| record.windows(2).filter(|w| w[0] < b && w[1] >= b).count() as u64;
        let down = |b: f64| record.windows(2).filter(|w| w[0] > b && w[1] <= b).count() as u64;
        match self.barrier {
            Barrier::Upper => up(b),
            Barrier::Lower => down(b),
            Barrier::Abs => up(b) + down(-b),
        }
    }
}

/// The stationary zero-mean Gaussian gap deviation of one axis, by its exact moments.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StationaryGap {
    /// σ = √P_xx \[m\].
    pub sigma: f64,
    /// σ_ẋ = √P_ẋẋ \[m/s\].
    pub sigma_rate: f64,
    /// λ1 = ∫₀^∞ ω G(ω) dω \[m²\] (rad/s-based).
    pub lambda1: f64,
    /// Upper limit of the λ1 quadrature \[Hz\] (λ0 and λ2 are exact over [0, ∞)).
    pub f_high_hz: f64,
}

impl StationaryGap {
    /// From the axis SDE and its stationary covariance `p` (states x, ẋ first).
    pub fn new(sde: &AxisSde, p: &DMatrix<f64>) -> Result<Self> {
        let moduli: Vec<f64> = sde
            .a
            .complex_eigenvalues()
            .iter()
            .map(|l| l.norm())
            .collect();
        let fast = moduli.iter().copied().fold(0.0, f64::max) / (2.0 * PI);
        let slow = moduli.iter().copied().fold(f64::INFINITY, f64::min) / (2.0 * PI);
        let w = |f: f64| {
            sde.analytic_psd(p, &[f])
                .map_or(f64::NAN, |psd| psd[(0, 0)])
        };
        let mut edges = vec![0.0];
        let mut e = slow * 1e-3;
        while e < fast * 1e5 {
            edges.push(e);
            e *= 10.0;
        }
        edges.push(fast * 1e5);
        let m1: f64 = edges
            .windows(2)
            .map(|s| adaptive_gauss_kronrod(|f| f * w(f), s[0], s[1], 1e-12))
            .sum();
        let out = Self {
            sigma: p[(0, 0)].sqrt(),
            sigma_rate: p[(1, 1)].sqrt(),
            lambda1: 2.0 * PI * m1,
            f_high_hz: fast * 1e5,
        };
        if !(out.sigma > 0.0 && out.sigma_rate > 0.0 && out.lambda1.is_finite()) {
            return Err(Error::Numerical(format!(
                "{} axis: the stationary moments are not usable (σ = {}, σ_ẋ = {}, λ1 = {})",
                sde.axis.name(),
                out.sigma,
                out.sigma_rate,
                out.lambda1
            )));
        }
        Ok(out)
    }

    /// Zero up-crossing rate ν0⁺ = σ_ẋ/(2πσ) \[Hz\].
    pub fn nu0_plus_hz(&self) -> f64 {
        self.sigma_rate / (2.0 * PI * self.sigma)
    }

    /// Vanmarcke's q = √(1 − λ1²/(λ0 λ2)).
    pub fn q_vanmarcke(&self) -> f64 {
        let alpha1 = self.lambda1 / (self.sigma * self.sigma_rate);
        (1.0 - alpha1 * alpha1).max(0.0).sqrt()
    }

    /// Rice rate \[Hz\] of the level and the Poisson and Vanmarcke probabilities of exceeding it
    /// within `duration_s` (analysis.md §7, §9.1–9.2): single barrier for upper/lower, the
    /// symmetric double barrier for abs (the mean is 0). A level on the wrong side of the mean is
    /// exceeded almost surely (Vanmarcke 1).
    pub fn estimates(&self, level: &GapLevel, duration_s: f64) -> (f64, f64, f64) {
        let (nu0, de) = (self.nu0_plus_hz(), self.q_vanmarcke().powf(1.2));
        let r = level.oriented() / self.sigma;
        let rice = nu0 * (-r * r / 2.0).exp();
        match level.barrier {
            Barrier::Abs => (
                2.0 * rice,
                poisson_double(nu0, duration_s, r),
                vanmarcke_double(nu0, duration_s, r, de),
            ),
            Barrier::Upper | Barrier::Lower => (
                rice,
                poisson_single(nu0, duration_s, r),
                if r > 0.0 {
                    vanmarcke_single(nu0, duration_s, r, de)
                } else {
                    1.0
                },
            ),
        }
    }
}

/// The Monte Carlo record of one axis: per path the window (min, max) of the gap deviation, and
/// per level the crossings summed over paths.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct GapTally {
    /// (min, max) of each path's recorded window, in path order.
    pub extremes: Vec<(f64, f64)>,
    /// Crossings of each level, summed over the paths.
    pub crossings: Vec<u64>,
}

impl GapTally {
    /// An empty tally for `n_levels` levels.
    pub fn new(n_levels: usize) -> Self {
        Self {
            extremes: Vec::new(),
            crossings: vec![0; n_levels],
        }
    }

    /// Adds one path's record.
    pub fn add(&mut self, levels: &[GapLevel], record: &[f64]) {
        let (min, max) = record
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                (a.min(x), b.max(x))
            });
        self.extremes.push((min, max));
        for (c, l) in self.crossings.iter_mut().zip(levels) {
            *c += l.crossings(record);
        }
    }

    /// Appends `other` (the next block of paths).
    pub fn append(&mut self, other: GapTally) {
        self.extremes.extend(other.extremes);
        for (a, b) in self.crossings.iter_mut().zip(other.crossings) {
            *a += b;
        }
    }
}

/// One row of `exceedance.parquet`.
#[derive(Debug, Clone, PartialEq)]
pub struct ExceedanceRow {
    /// The level.
    pub level: GapLevel,
    /// Paths n.
    pub n_runs: u64,
    /// Paths whose window statistic exceeds the level, k.
    pub k_exceed: u64,
    /// Wilson interval.
    pub wilson: (f64, f64),
    /// Clopper–Pearson interval.
    pub clopper_pearson: (f64, f64),
    /// Counted crossing rate \[Hz\] (crossings over all paths / (n T)).
    pub counted_rate_hz: f64,
    /// Rice rate \[Hz\].
    pub rice_rate_hz: f64,
    /// Poisson estimate.
    pub p_poisson: f64,
    /// Vanmarcke estimate.
    pub p_vanmarcke: f64,
    /// GEV point estimate and profile-likelihood interval, or why there is none.
    pub gev: std::result::Result<(f64, f64, f64), String>,
}

/// The rows of one axis: Monte Carlo counts and intervals, counted and Rice rates, Poisson,
/// Vanmarcke, and a GEV fit per barrier on the paths' window statistics.
pub fn exceedance_rows(
    levels: &[GapLevel],
    tally: &GapTally,
    gauss: &StationaryGap,
    duration_s: f64,
    confidence_level: f64,
) -> Vec<ExceedanceRow> {
    let n = tally.extremes.len() as u64;
    let mut fits: Vec<(Barrier, std::result::Result<ExtremeFit, String>)> = Vec::new();
    levels
        .iter()
        .zip(&tally.crossings)
        .map(|(level, &crossings)| {
            let sample: Vec<f64> = tally.extremes.iter().map(|&e| level.statistic(e)).collect();
            let k = sample.iter().filter(|&&s| s > level.oriented()).count() as u64;
            if !fits.iter().any(|f| f.0 == level.barrier) {
                let fit = if sample.len() < MIN_FIT_SAMPLES {
                    Err(format!(
                        "{} paths: a GEV fit needs at least {MIN_FIT_SAMPLES}",
                        sample.len()
                    ))
                } else {
                    ExtremeFit::fit(&sample).map_err(|e| format!("GEV fit failed: {e}"))
                };
                fits.push((level.barrier, fit));
            }
            let fit = &fits
                .iter()
                .find(|f| f.0 == level.barrier)
                .expect("pushed")
                .1;
            let (rice, poisson, vanmarcke) = gauss.estimates(level, duration_s);
            ExceedanceRow {
                level: *level,
                n_runs: n,
                k_exceed: k,
                wilson: wilson(k, n, confidence_level),
                clopper_pearson: clopper_pearson(k, n, confidence_level),
                counted_rate_hz: crossings as f64 / (n as f64 * duration_s),
                rice_rate_hz: rice,
                p_poisson: poisson,
                p_vanmarcke: vanmarcke,
                gev: fit
                    .as_ref()
                    .map(|f| f.exceedance_interval(level.oriented(), confidence_level))
                    .map_err(Clone::clone),
            }
        })
        .collect()
}

/// The per-axis inputs of the exceedance table.
pub struct AxisExceedance<'a> {
    /// Axis.
    pub axis: Axis,
    /// Stationary moments.
    pub gap: &'a StationaryGap,
    /// Rows (levels in order).
    pub rows: Vec<ExceedanceRow>,
}

/// Notes of the exceedance table (metadata `notes` and friends).
pub const NOTES: &str = "Stationary linearised response (model-curved.md §8): the *_nonstationary \
columns equal the *_stationary ones, because the response is stationary and the Gaussian \
estimates use its exact moments. Monte Carlo: k of n paths whose maximum over the recorded \
window (duration_s, after the burn-in) exceeds the level. Gaussian estimates: abs = symmetric \
double barrier (zero mean), upper/lower = single barrier (analysis.md §9). With parametric \
(stiffness) noise the response is not Gaussian and the Monte Carlo estimate governs.";

/// How the Gaussian inputs are obtained (metadata `moment_method`).
pub const MOMENT_METHOD: &str = "lambda0 = P_xx and lambda2 = P_xdot_xdot exact from the \
stationary Lyapunov covariance (over [0, inf)); lambda1 = 2*pi * integral of f*W(f) over \
[moment_f_low_hz, moment_f_high_hz] by adaptive Gauss-Kronrod per decade, W the analytic PSD \
2[H Q H^H]_xx; nu0_plus = sigma_xdot/(2*pi*sigma); q = sqrt(1 - lambda1^2/(lambda0*lambda2))";

#[cfg(test)]
mod tests {
    use super::*;
    use crate::curved::params::{CurvedModel, Mode};
    use crate::curved::stochastic::{AxisNoise, PathStepper, Scheme};

    /// λ1 of an SDOF under white noise: α1 = λ1/√(λ0λ2) = (2/π) arccos ζ / √(1 − ζ²) for ζ < 1
    /// (analysis.md §6: (1 − (2/π) arctan(ζ/√(1−ζ²)))/√(1−ζ²)), and its continuation
    /// (2/π) arcosh ζ / √(ζ² − 1) for ζ > 1.
    fn alpha1_sdof(zeta: f64) -> f64 {
        if zeta < 1.0 {
            2.0 / PI * zeta.acos() / (1.0 - zeta * zeta).sqrt()
        } else {
            2.0 / PI * zeta.acosh() / (zeta * zeta - 1.0).sqrt()
        }
    }

    /// Quasi-static vertical axis at rest on straight track (an SDOF) with gains (k_p, k_d).
    fn vertical_sde(kp: f64, kd: f64) -> AxisSde {
        let mut model = CurvedModel::paper_table1(kp, Mode::QuasiStatic);
        model.vertical_gains.kd_v_s_m = kd;
        AxisSde::new(
            &model,
            Axis::Vertical,
            0.0,
            AxisNoise {
                additive_n2_s: 1e7,
                ..AxisNoise::default()
            },
        )
        .unwrap()
    }

    /// σ, ν0⁺ and q of the quasi-static vertical axis (an SDOF) against the closed forms:
    /// σ² = w/(2 k c m²)… via the Lyapunov solution, ν0⁺ = √(k/m)/2π, and α1 from ζ (over- and
    /// under-damped); the Gaussian columns against Poisson/Rice closed forms.
    #[test]
    fn stationary_moments_match_the_sdof_closed_forms() {
        // ζ = 1.8, 0.18 and 8.0
        for (kp, kd) in [(20_000.0, 500.0), (20_000.0, 50.0), (18_000.0, 500.0)] {
            let sde = vertical_sde(kp, kd);
            let p = sde.stationary_covariance().unwrap().covariance.unwrap();
            let g = StationaryGap::new(&sde, &p).unwrap();
            let (k, c) = (-sde.a[(1, 0)], -sde.a[(1, 1)]);
            let (wn, zeta) = (k.sqrt(), c / (2.0 * k.sqrt()));
            // σ² = q/(2ck) for ẍ + cẋ + kx = white noise of intensity q
            let q = sde.qc[(1, 1)];
            assert!((g.sigma.powi(2) / (q / (2.0 * c * k)) - 1.0).abs() < 1e-10);
            assert!((g.nu0_plus_hz() / (wn / (2.0 * PI)) - 1.0).abs() < 1e-10);
            let a1 = g.lambda1 / (g.sigma * g.sigma_rate);
            assert!(
                (a1 / alpha1_sdof(zeta) - 1.0).abs() < 1e-8,
                "ζ = {zeta}: α1 {a1} vs {}",
                alpha1_sdof(zeta)
            );
            let t = 10.0;
            for (barrier, b) in [
                (Barrier::Abs, 3.0 * g.sigma),
                (Barrier::Upper, 2.0 * g.sigma),
                (Barrier::Lower, -2.5 * g.sigma),
            ] {
                let level = GapLevel {
                    barrier,
                    threshold: b,
                    level_sigma: None,
                };
                let (rice, poisson, vanmarcke) = g.estimates(&level, t);
                let r = b.abs() / g.sigma;
                let single = wn / (2.0 * PI) * (-r * r / 2.0).exp();
                let expect = if barrier == Barrier::Abs {
                    2.0 * single
                } else {
                    single
                };
                assert!((rice / expect - 1.0).abs() < 1e-10);
                assert!((poisson - (1.0 - (-expect * t).exp())).abs() < 1e-12);
                // Vanmarcke (analysis.md §9.2): double barrier √(π/2) and 2ν0⁺T, single √(2π), ν0⁺T
                let (c, n) = if barrier == Barrier::Abs {
                    ((PI / 2.0).sqrt(), 2.0)
                } else {
                    ((2.0 * PI).sqrt(), 1.0)
                };
                let de = g.q_vanmarcke().powf(1.2);
                let vm = 1.0
                    - (1.0 - (-r * r / 2.0).exp())
                        * (-n * wn / (2.0 * PI) * t * (1.0 - (-c * de * r).exp())
                            / ((r * r / 2.0).exp() - 1.0))
                            .exp();
                assert!((vanmarcke - vm).abs() < 1e-12, "{vanmarcke} vs {vm}");
                let q_closed = (1.0 - alpha1_sdof(zeta).powi(2)).sqrt();
                assert!((g.q_vanmarcke() - q_closed).abs() < 1e-7);
            }
        }
    }

    /// The Monte Carlo columns against an independent count over the same paths.
    #[test]
    fn monte_carlo_counts_match_an_independent_count() {
        let sde = vertical_sde(20_000.0, 500.0);
        let p = sde.stationary_covariance().unwrap().covariance.unwrap();
        let g = StationaryGap::new(&sde, &p).unwrap();
        let dt = 1e-3;
        let stepper = PathStepper::new(&sde, Scheme::VanLoan, dt).unwrap();
        let levels: Vec<GapLevel> = [
            (Barrier::Abs, 1.5 * g.sigma),
            (Barrier::Upper, 1.0 * g.sigma),
            (Barrier::Lower, -2.0 * g.sigma),
        ]
        .map(|(barrier, threshold)| GapLevel {
            barrier,
            threshold,
            level_sigma: None,
        })
        .to_vec();
        let (burn, record) = (1000, 2000);
        let mut tally = GapTally::new(levels.len());
        let mut records = Vec::new();
        for path in 0..40 {
            let mut rec = Vec::new();
            stepper
                .run_path(7, path, burn + record, |k, x| {
                    if k > burn {
                        rec.push(x[0]);
                    }
                })
                .unwrap();
            tally.add(&levels, &rec);
            records.push(rec);
        }
        let rows = exceedance_rows(&levels, &tally, &g, record as f64 * dt, 0.95);
        for (level, row) in levels.iter().zip(&rows) {
            let hit = |x: f64| match level.barrier {
                Barrier::Upper => x > level.threshold,
                Barrier::Lower => x < level.threshold,
                Barrier::Abs => x.abs() > level.threshold,
            };
            let k = records.iter().filter(|r| r.iter().any(|&x| hit(x))).count() as u64;
            let mut crossings = 0;
            for r in &records {
                for i in 1..r.len() {
                    // an entry into the exceedance region between two samples
                    if !hit(r[i - 1]) && hit(r[i]) {
                        crossings += 1;
                    }
                }
            }
            assert_eq!(row.k_exceed, k, "{level:?}");
            assert_eq!(row.n_runs, 40);
            assert!(
                (row.counted_rate_hz - crossings as f64 / (40.0 * record as f64 * dt)).abs()
                    < 1e-12
            );
            assert!(row.gev.is_ok());
            assert!(k > 0 && k < 40, "the levels are chosen to be hit sometimes");
        }
    }
}
