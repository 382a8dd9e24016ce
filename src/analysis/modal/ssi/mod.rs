//! Covariance-driven stochastic subspace identification with an automated stabilisation diagram
//! (methods.md §1; Peeters & De Roeck 1999, Magalhães et al. 2009, Reynders et al. 2012).
//!
//! The record is optionally low-passed and decimated ([`decimate`]); each channel is demeaned and
//! scaled to unit variance (so channels of different quantities and units weigh alike; mode
//! shapes are scaled back to channel units); correlations by FFT ([`correlation`]); one SVD of
//! the block Toeplitz matrix gives every even order 2 … n_max ([`subspace`]); stable poles are
//! clustered into modes ([`stabilisation`]); harmonics are flagged ([`super::harmonic`]); each mode gets
//! the spread of its cluster and, separately, a moving-block bootstrap interval over segments of
//! the record ([`bootstrap`]).

pub mod bootstrap;
pub mod correlation;
pub mod decimate;
pub mod defaults;
pub mod stabilisation;
pub mod subspace;

use rayon::prelude::*;
use realfft::num_complex::Complex64;

pub use stabilisation::{Cluster, DiagramPole, StabilityCriteria};
pub use subspace::Pole;

use super::estimate::Band;
use super::harmonic;
use crate::error::{Error, Result};

/// Settings of an SSI-cov identification.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SsiSettings {
    /// Band of the modes, Hz (on the decimated record: HI ≤ 0.8 of its Nyquist frequency).
    pub band: Band,
    /// Decimation factor Q ≥ 1.
    pub decimate: usize,
    /// Block rows I.
    pub block_rows: usize,
    /// Largest model order n_max (even orders 2 … n_max are identified).
    pub max_order: usize,
    /// Stability and clustering thresholds.
    pub criteria: StabilityCriteria,
    /// Damping ratio below which a mode is a harmonic (default 0.001).
    pub harmonic_damping: f64,
    /// Moving-block bootstrap resamples (0: no bootstrap interval).
    pub n_bootstrap: usize,
    /// Level of the bootstrap interval.
    pub confidence_level: f64,
    /// Seed of the analysis stream of the bootstrap.
    pub seed: u64,
}

/// Smallest number of decimated samples per lag of the Toeplitz matrix: N ≥ 20·2I.
pub const SAMPLES_PER_LAG: usize = 20;

/// One identified mode.
#[derive(Debug, Clone, PartialEq)]
pub struct SsiMode {
    /// Cluster median frequency, Hz.
    pub frequency_hz: f64,
    /// Cluster median damping ratio.
    pub damping_ratio: f64,
    /// Stable poles in the cluster.
    pub n_stable_poles: usize,
    /// Distinct orders in the cluster.
    pub n_orders: usize,
    /// Standard deviation of the cluster's frequencies, Hz.
    pub cluster_frequency_std_hz: f64,
    /// Standard deviation of the cluster's damping ratios.
    pub cluster_damping_std: f64,
    /// Mode shape in channel units, unit norm (the representative pole's).
    pub shape: Vec<Complex64>,
    /// Order of the representative pole.
    pub order: usize,
    /// Interval of f, Hz: the bootstrap percentile interval, or with `--bootstrap 0` the
    /// cluster-spread interval ([`spread_interval`]); `None` when the resamples lost the mode.
    pub ci_hz: Option<(f64, f64)>,
    /// `ci_hz` is the cluster-spread interval (no record bootstrap was run).
    pub ci_from_cluster_spread: bool,
    /// Bootstrap percentile interval of ζ.
    pub damping_ci: Option<(f64, f64)>,
    /// Kurtosis of the band-passed dominant channel (3 Gaussian, 1.5 sinusoid).
    pub kurtosis: f64,
    /// Flagged as a harmonic (see [`super::harmonic::is_harmonic`]); not a structural mode.
    pub harmonic: bool,
}

/// The result of [`identify_ssi`].
#[derive(Debug, Clone, PartialEq)]
pub struct SsiResult {
    /// Sampling rate after decimation, Hz.
    pub fs_hz: f64,
    /// Samples after decimation.
    pub n_samples: usize,
    /// Orders identified.
    pub orders: Vec<usize>,
    /// All poles in the band with 0 < ζ ≤ max damping, labelled (the stabilisation diagram).
    pub diagram: Vec<DiagramPole>,
    /// Modes (clusters) by frequency, harmonics included (flagged).
    pub modes: Vec<SsiMode>,
    /// Frequencies of every pole of every order with |ζ| < the harmonic damping (lines: a
    /// sinusoid's poles, stable or not), Hz.
    pub line_poles_hz: Vec<f64>,
    /// Resamples of the bootstrap actually used.
    pub n_bootstrap: usize,
    /// Segments of the bootstrap.
    pub bootstrap_segments: usize,
}

/// The standardised, decimated channels and their standard deviations (channel units).
pub fn prepare(channels: &[&[f64]], q: usize) -> Result<(Vec<Vec<f64>>, Vec<f64>)> {
    let mut sigma = Vec::new();
    let mut out = Vec::new();
    for (c, x) in channels.iter().enumerate() {
        let mut y = decimate::decimate(x, q);
        let n = y.len() as f64;
        let mean = y.iter().sum::<f64>() / n;
        let var = y.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
        if !(var > 0.0 && var.is_finite()) {
            return Err(Error::invalid(
                "channel",
                c,
                "is constant (zero variance after decimation); leave it out of --columns",
            ));
        }
        let s = var.sqrt();
        for v in &mut y {
            *v = (*v - mean) / s;
        }
        sigma.push(s);
        out.push(y);
    }
    Ok((out, sigma))
}

/// Checks the settings against a record of `n` samples at `fs` Hz.
fn check(settings: &SsiSettings, n: usize, n_channels: usize, fs: f64) -> Result<()> {
    let q = settings.decimate;
    if q == 0 {
        return Err(Error::invalid(
            "--decimate",
            0,
            "the factor must be at least 1",
        ));
    }
    let fs_d = fs / q as f64;
    let n_d = (n / q).saturating_sub(if q > 1 { 2 * decimate::EDGE } else { 0 });
    let b = settings.band;
    if !(b.f_min_hz > 0.0 && b.f_min_hz < b.f_max_hz && b.f_max_hz <= 0.5 * fs_d) {
        return Err(Error::invalid(
            "--band",
            format!("{},{}", b.f_min_hz, b.f_max_hz),
            format!(
                "must satisfy 0 < LO < HI ≤ fs/(2Q) = {} Hz (Nyquist frequency after decimation by {q})",
                0.5 * fs_d
            ),
        ));
    }
    let i_b = settings.block_rows;
    if i_b < 2 || n_d < SAMPLES_PER_LAG * 2 * i_b {
        return Err(Error::invalid(
            "--block-rows",
            i_b,
            format!(
                "needs 2 ≤ I ≤ {} for {n_d} samples after decimation by {q} (at least \
                 {SAMPLES_PER_LAG}·2I samples)",
                n_d / (2 * SAMPLES_PER_LAG)
            ),
        ));
    }
    let m = settings.max_order;
    if m < 2 || m > n_channels * (i_b - 1) {
        return Err(Error::invalid(
            "--max-order",
            m,
            format!(
                "must lie in 2 … l(I − 1) = {} for {n_channels} channels and {i_b} block rows",
                n_channels * (i_b - 1)
            ),
        ));
    }
    if !(settings.confidence_level > 0.0 && settings.confidence_level < 1.0) {
        return Err(Error::invalid(
            "--confidence",
            settings.confidence_level,
            "must lie strictly between 0 and 1",
        ));
    }
    let c = settings.criteria;
    for (flag, v, ok) in [
        ("--stab-df", c.df, c.df > 0.0 && c.df < 1.0),
        ("--stab-dzeta", c.dzeta, c.dzeta > 0.0 && c.dzeta < 1.0),
        ("--stab-mac", c.mac, c.mac > 0.0 && c.mac <= 1.0),
        (
            "--max-damping",
            c.max_damping,
            c.max_damping > 0.0 && c.max_damping < 1.0,
        ),
        (
            "--cluster-distance",
            c.cluster_distance,
            c.cluster_distance > 0.0 && c.cluster_distance < 1.0,
        ),
        (
            "--min-cluster-fraction",
            c.min_fraction,
            c.min_fraction > 0.0 && c.min_fraction <= 1.0,
        ),
    ] {
        if !ok {
            return Err(Error::invalid(flag, v, "must lie in (0, 1)"));
        }
    }
    Ok(())
}

/// Without a record bootstrap, the interval of a mode from its cluster's spread over the stable
/// orders: f ± z_{1−α/2}·s_f, s_f the standard deviation of the cluster's pole frequencies. It
/// measures how consistently the orders place the mode, not the sampling error of the record
/// (the bootstrap does), and is labelled as such.
pub fn spread_interval(m: &SsiMode, confidence_level: f64) -> (f64, f64) {
    let h = two_sided_z(confidence_level) * m.cluster_frequency_std_hz;
    (m.frequency_hz - h, m.frequency_hz + h)
}

/// The standard normal quantile z_{1−α/2} of a two-sided interval at `confidence_level`.
pub fn two_sided_z(confidence_level: f64) -> f64 {
    use statrs::distribution::{ContinuousCDF, Normal};
    Normal::standard().inverse_cdf(0.5 + 0.5 * confidence_level)
}

/// Identifies the modes of `channels` (equally long, at `fs` Hz) in the band by SSI-cov.
pub fn identify_ssi(channels: &[&[f64]], fs: f64, settings: &SsiSettings) -> Result<SsiResult> {
    let l = channels.len();
    let n = channels[0].len();
    check(settings, n, l, fs)?;
    let q = settings.decimate;
    let fs_d = fs / q as f64;
    let (y, sigma) = prepare(channels, q)?;
    let ys: Vec<&[f64]> = y.iter().map(Vec::as_slice).collect();
    let i_b = settings.block_rows;
    let r = correlation::correlations(&ys, 2 * i_b);
    let t = subspace::block_toeplitz(&r, i_b);
    let sub = subspace::Subspace::new(t, l, i_b, settings.max_order, 1.0 / fs_d)?;
    let (band, crit) = (settings.band, settings.criteria);
    let h = settings.harmonic_damping;
    // physical poles (0 < ζ ≤ max) and lines (|ζ| < ζ_h: a sinusoid's pole sits on the unit
    // circle, its ζ as often slightly negative as positive)
    let keep = |f: f64, z: f64| {
        f >= band.f_min_hz && f <= band.f_max_hz && z > -h && z <= crit.max_damping
    };
    let orders: Vec<usize> = (2..=settings.max_order).step_by(2).collect();
    let (by_order, lines): (Vec<Vec<Pole>>, Vec<Vec<f64>>) = orders
        .par_iter()
        .map(|&ord| {
            let (mut poles, rest): (Vec<Pole>, Vec<Pole>) = sub
                .poles(ord, keep)
                .into_iter()
                .partition(|p| p.damping_ratio > 0.0);
            let lines = poles
                .iter()
                .chain(&rest)
                .filter(|p| p.damping_ratio.abs() < h)
                .map(|p| p.frequency_hz)
                .collect();
            for p in &mut poles {
                for (z, s) in p.shape.iter_mut().zip(&sigma) {
                    *z *= s;
                }
                subspace::normalise_shape(&mut p.shape);
            }
            (poles, lines)
        })
        .unzip();
    let line_poles_hz: Vec<f64> = lines.into_iter().flatten().collect();
    let mut diagram = stabilisation::label(by_order, &crit);
    let clusters = stabilisation::cluster(&mut diagram, &crit, orders.len());
    let duration_s = y[0].len() as f64 / fs_d;
    let mut modes: Vec<SsiMode> = clusters
        .iter()
        .map(|c| {
            let rep = &diagram[c.representative].pole;
            let dominant = rep
                .shape
                .iter()
                .zip(&sigma)
                .map(|(z, s)| z.norm() / s)
                .enumerate()
                .max_by(|a, b| a.1.total_cmp(&b.1))
                .map_or(0, |(i, _)| i);
            let kurtosis = harmonic::mode_kurtosis(
                &y[dominant],
                fs_d,
                c.frequency_hz,
                c.damping_ratio,
                duration_s,
            );
            SsiMode {
                frequency_hz: c.frequency_hz,
                damping_ratio: c.damping_ratio,
                n_stable_poles: c.members.len(),
                n_orders: c.n_orders,
                cluster_frequency_std_hz: c.frequency_std_hz,
                cluster_damping_std: c.damping_std,
                shape: rep.shape.clone(),
                order: rep.order,
                ci_hz: None,
                ci_from_cluster_spread: false,
                damping_ci: None,
                kurtosis: kurtosis.kurtosis,
                harmonic: harmonic::is_harmonic(
                    c.damping_ratio,
                    &kurtosis,
                    settings.harmonic_damping,
                ),
            }
        })
        .collect();
    let (n_boot, n_seg) = if settings.n_bootstrap > 0 && !modes.is_empty() {
        bootstrap::intervals(&ys, &sub, &clusters, &diagram, &mut modes, settings)?
    } else {
        for m in &mut modes {
            m.ci_hz = Some(spread_interval(m, settings.confidence_level));
            m.ci_from_cluster_spread = true;
        }
        (0, 0)
    };
    Ok(SsiResult {
        line_poles_hz,
        fs_hz: fs_d,
        n_samples: y[0].len(),
        orders,
        diagram,
        modes,
        n_bootstrap: n_boot,
        bootstrap_segments: n_seg,
    })
}
