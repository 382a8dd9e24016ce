//! White-noise mass excitation forces on the vehicle bodies (model-vfife.md §3.8).
//!
//! The band-limited series are synthesised once per realisation on their own coarse grid by the
//! excitation module; here they are only evaluated at the integrator's times, by linear
//! interpolation, so the response does not depend on the integrator's Δt.

use rand::Rng;
use rand_distr::{Distribution, StandardNormal};
use realfft::RealFftPlanner;
use realfft::num_complex::Complex64;

use crate::error::{Error, Result};
use crate::numerics::next_5_smooth;

/// Time-varying vertical forces on the vehicle bodies (upward positive), in the order
/// carriage, bogie 1…n (conventions.md §6 draw order).
pub trait BodyForces {
    /// Writes the forces at `t_s` into `out_n` (length 1 + number of bogies; bodies without a
    /// force get 0).
    fn forces_n(&self, t_s: f64, out_n: &mut [f64]);
}

/// Forces given on a uniform grid t_k = k·Δt_w, linearly interpolated; zero outside the grid.
#[derive(Debug, Clone, PartialEq)]
pub struct SampledBodyForces {
    dt_s: f64,
    /// series[b][k]: force on body b at t_k [N].
    series_n: Vec<Vec<f64>>,
}

impl SampledBodyForces {
    /// From per-body series on the grid of step `dt_s` (all the same length).
    pub fn new(dt_s: f64, series_n: Vec<Vec<f64>>) -> Result<Self> {
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return Err(Error::invalid(
                "mass excitation grid step",
                dt_s,
                "must be > 0 s",
            ));
        }
        let len = series_n.first().map_or(0, Vec::len);
        if series_n
            .iter()
            .any(|s| s.len() != len || s.iter().any(|v| !v.is_finite()))
        {
            return Err(Error::invalid(
                "mass excitation series",
                len,
                "all bodies need series of equal length with finite values",
            ));
        }
        Ok(Self { dt_s, series_n })
    }
}

impl BodyForces for SampledBodyForces {
    fn forces_n(&self, t_s: f64, out_n: &mut [f64]) {
        out_n.fill(0.0);
        let s = t_s / self.dt_s;
        if s.is_nan() || s < 0.0 {
            return;
        }
        let k = s.floor() as usize;
        let frac = s - k as f64;
        for (o, series) in out_n.iter_mut().zip(&self.series_n) {
            if k + 1 < series.len() {
                *o = series[k] + frac * (series[k + 1] - series[k]);
            } else if k + 1 == series.len() && frac <= 0.0 {
                *o = series[k];
            }
        }
    }
}

/// Band-limited white noise of intensity `q_w` [N²·s] (two-sided level S0 = q_w/2π, one-sided
/// W0 = 2q_w per Hz) over [0, f_max], zero above (model-vfife.md §3.8), covering `duration_s`.
///
/// Spectral synthesis with random amplitudes as for the irregularity (spectra.md §5.1): on the
/// grid Δt_w = 1/(4f_max) with N 5-smooth samples (period T = NΔt_w ≥ duration), harmonics
/// f_k = k/T, a_k, b_k ~ N(0, σ_k²), σ_k² = W0·|[f_k − Δf/2, f_k + Δf/2] ∩ [0, f_max]|,
/// x_n = Σ_k a_k cos(2πkn/N) + b_k sin(2πkn/N), by realfft's unnormalised complex-to-real
/// transform of X_k = (a_k − i b_k)/2. Draw order: a_1, b_1, a_2, b_2, … Returns (Δt_w, x_n).
pub fn band_limited_white_noise<R: Rng + ?Sized>(
    q_w: f64,
    band_max_hz: f64,
    duration_s: f64,
    rng: &mut R,
) -> Result<(f64, Vec<f64>)> {
    let needed = white_noise_normals_needed(band_max_hz, duration_s)?;
    check_intensity(q_w, duration_s)?;
    let u: Vec<f64> = (0..needed).map(|_| StandardNormal.sample(rng)).collect();
    band_limited_white_noise_from_normals(q_w, band_max_hz, duration_s, &u)
}

/// The grid (Δt_w, N, Δf) of [`band_limited_white_noise`] and its number of harmonics.
fn white_noise_grid(band_max_hz: f64, duration_s: f64) -> Result<(f64, usize, f64, usize)> {
    if !(band_max_hz.is_finite() && band_max_hz > 0.0) {
        return Err(Error::invalid(
            "mass_excitation.band_max_hz",
            band_max_hz,
            "must be > 0 Hz",
        ));
    }
    if !(duration_s.is_finite() && duration_s > 0.0) {
        return Err(Error::invalid(
            "white-noise duration_s",
            duration_s,
            "must be > 0 s",
        ));
    }
    let dt = 1.0 / (4.0 * band_max_hz);
    let n = next_5_smooth(((duration_s / dt).ceil() as usize).max(8));
    let df = 1.0 / (n as f64 * dt);
    let harmonics = (1..=n / 2)
        .take_while(|&k| cell_hz(k, df, band_max_hz) > 0.0)
        .count();
    Ok((dt, n, df, harmonics))
}

/// The part of harmonic k's cell [f_k − Δf/2, f_k + Δf/2] inside [0, f_max], Hz.
fn cell_hz(k: usize, df: f64, band_max_hz: f64) -> f64 {
    let f = k as f64 * df;
    ((f + 0.5 * df).min(band_max_hz) - (f - 0.5 * df)).max(0.0)
}

fn check_intensity(q_w: f64, duration_s: f64) -> Result<()> {
    if !(q_w.is_finite() && q_w >= 0.0 && duration_s.is_finite() && duration_s > 0.0) {
        return Err(Error::invalid(
            "white-noise intensity q_w",
            q_w,
            "must be ≥ 0 (and duration > 0)",
        ));
    }
    Ok(())
}

/// Standard normals one [`band_limited_white_noise`] series consumes (two per harmonic).
pub fn white_noise_normals_needed(band_max_hz: f64, duration_s: f64) -> Result<usize> {
    Ok(2 * white_noise_grid(band_max_hz, duration_s)?.3)
}

/// [`band_limited_white_noise`] of given standard normals: a_k = σ_k u_{2k−2}, b_k = σ_k u_{2k−1}
/// (methods.md §3) — the computation of the random series with the normals of its stream.
pub fn band_limited_white_noise_from_normals(
    q_w: f64,
    band_max_hz: f64,
    duration_s: f64,
    normals: &[f64],
) -> Result<(f64, Vec<f64>)> {
    let (dt, n, df, harmonics) = white_noise_grid(band_max_hz, duration_s)?;
    check_intensity(q_w, duration_s)?;
    if normals.len() != 2 * harmonics {
        return Err(Error::invalid(
            "white-noise normals",
            normals.len(),
            format!("need exactly {} standard normals", 2 * harmonics),
        ));
    }
    let w0 = 2.0 * q_w;
    let mut spec = vec![Complex64::new(0.0, 0.0); n / 2 + 1];
    for (i, (x, ab)) in spec
        .iter_mut()
        .skip(1)
        .zip(normals.chunks_exact(2))
        .enumerate()
    {
        let sigma = (w0 * cell_hz(i + 1, df, band_max_hz)).sqrt();
        *x = Complex64::new(0.5 * sigma * ab[0], -0.5 * sigma * ab[1]);
    }
    let c2r = RealFftPlanner::<f64>::new().plan_fft_inverse(n);
    let mut out = vec![0.0; n];
    c2r.process(&mut spec, &mut out)
        .map_err(|e| Error::Numerical(format!("inverse FFT failed: {e}")))?;
    Ok((dt, out))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Variance Σσ_k² = W0 f_max = 2 q_w f_max; the sample variance of one long realisation lies
    /// within 5 standard errors (each harmonic's power is σ_k²χ²₂/2: relative std of the sum
    /// ≈ 1/√(number of harmonics)).
    #[test]
    fn band_limited_noise_has_the_target_variance() {
        let mut rng = crate::rng::realization_rng(11, 0).unwrap();
        let (q_w, f_max) = (3.0, 50.0);
        let (dt, x) = band_limited_white_noise(q_w, f_max, 200.0, &mut rng).unwrap();
        assert!((dt - 0.005).abs() < 1e-15);
        let var = x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64;
        let want = 2.0 * q_w * f_max;
        let harmonics = f_max * x.len() as f64 * dt;
        assert!(
            (var - want).abs() < 5.0 * want / harmonics.sqrt(),
            "{var} vs {want}"
        );
    }

    /// The series of given standard normals is the random series of the stream they were drawn
    /// from, bit for bit (subset simulation's entry point); a wrong count is refused.
    #[test]
    fn noise_of_given_normals_equals_the_stream_draw() {
        let (q_w, f_max, t) = (2.5, 40.0, 3.0);
        let (dt, x) = band_limited_white_noise(
            q_w,
            f_max,
            t,
            &mut crate::rng::realization_rng(5, 2).unwrap(),
        )
        .unwrap();
        let needed = white_noise_normals_needed(f_max, t).unwrap();
        let mut rng = crate::rng::realization_rng(5, 2).unwrap();
        let u: Vec<f64> = (0..needed)
            .map(|_| StandardNormal.sample(&mut rng))
            .collect();
        let (dt2, y) = band_limited_white_noise_from_normals(q_w, f_max, t, &u).unwrap();
        assert_eq!(dt.to_bits(), dt2.to_bits());
        assert_eq!(x, y);
        assert!(band_limited_white_noise_from_normals(q_w, f_max, t, &u[2..]).is_err());
    }

    #[test]
    fn interpolates_linearly_and_vanishes_outside() {
        let f =
            SampledBodyForces::new(0.5, vec![vec![0.0, 2.0, 4.0], vec![1.0, 1.0, 1.0]]).unwrap();
        let mut out = [9.0; 3];
        f.forces_n(0.75, &mut out);
        assert!((out[0] - 3.0).abs() < 1e-15 && (out[1] - 1.0).abs() < 1e-15);
        assert!(out[2].abs() < 1e-300);
        f.forces_n(5.0, &mut out);
        assert!(out.iter().all(|v| v.abs() < 1e-300));
    }
}
