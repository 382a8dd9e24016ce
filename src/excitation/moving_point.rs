//! What the points of a moving vehicle see of ONE profile (spectra.md §5.7).
//!
//! Point j at offset s_j (positive forward) from the reference point x_c(t) = x_c0 + v t sees
//! r_j(t) = r(x_c(t) + s_j) and ṙ_j(t) = v r′(x_c(t) + s_j). At constant speed this is a pure
//! time lag: r_j(t) = r_1(t − τ_j) with τ_j = (s_1 − s_j)/v. Never draw independent samples
//! per point: that destroys the bogie-spacing filtering.

use super::Profile;
use crate::error::{Error, Result};

/// Samples one profile at a set of vehicle points moving at constant speed.
#[derive(Debug, Clone)]
pub struct MovingPointSampler<'a> {
    profile: &'a Profile,
    offsets_m: Vec<f64>,
    speed_m_s: f64,
    x_ref_start_m: f64,
}

/// Time series seen by each point: `values[j][k]` = r_j(t_k), `rates[j][k]` = ṙ_j(t_k).
#[derive(Debug, Clone, PartialEq)]
pub struct PointSeries {
    /// Sample times t_k = kΔt, s.
    pub t_s: Vec<f64>,
    /// Irregularity under each point, m.
    pub values: Vec<Vec<f64>>,
    /// Its time derivative v r′, m/s.
    pub rates: Vec<Vec<f64>>,
}

impl<'a> MovingPointSampler<'a> {
    /// Points at `offsets_m` from a reference point that starts at `x_ref_start_m` and moves at
    /// `speed_m_s` > 0.
    pub fn new(
        profile: &'a Profile,
        offsets_m: &[f64],
        speed_m_s: f64,
        x_ref_start_m: f64,
    ) -> Result<Self> {
        if !(speed_m_s.is_finite() && speed_m_s > 0.0) {
            return Err(Error::invalid(
                "speed_m_s",
                speed_m_s,
                "the vehicle speed must be positive",
            ));
        }
        if offsets_m.is_empty() || offsets_m.iter().any(|s| !s.is_finite()) {
            return Err(Error::invalid(
                "point offsets",
                format!("{offsets_m:?}"),
                "need at least one finite offset in m",
            ));
        }
        Ok(Self {
            profile,
            offsets_m: offsets_m.to_vec(),
            speed_m_s,
            x_ref_start_m,
        })
    }

    /// Time lag τ_j = (max_i s_i − s_j)/v of each point behind the leading one, s.
    pub fn lags_s(&self) -> Vec<f64> {
        let lead = self
            .offsets_m
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max);
        self.offsets_m
            .iter()
            .map(|s| (lead - s) / self.speed_m_s)
            .collect()
    }

    /// r_j(t) and ṙ_j(t) of point `j` at time `t_s`; an error if the point is off the profile.
    pub fn at(&self, j: usize, t_s: f64) -> Result<(f64, f64)> {
        let x = self.x_ref_start_m + self.speed_m_s * t_s + self.offsets_m[j];
        let (r, slope) = self.profile.value_and_slope(x)?;
        Ok((r, self.speed_m_s * slope))
    }

    /// The series of every point at t_k = kΔt, k = 0 … n_steps − 1.
    pub fn sample(&self, dt_s: f64, n_steps: usize) -> Result<PointSeries> {
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return Err(Error::invalid(
                "dt_s",
                dt_s,
                "the time step must be positive",
            ));
        }
        let t_s: Vec<f64> = (0..n_steps).map(|k| k as f64 * dt_s).collect();
        let mut values = vec![vec![0.0; n_steps]; self.offsets_m.len()];
        let mut rates = values.clone();
        for j in 0..self.offsets_m.len() {
            for (k, &t) in t_s.iter().enumerate() {
                (values[j][k], rates[j][k]) = self.at(j, t)?;
            }
        }
        Ok(PointSeries { t_s, values, rates })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::excitation::{Amplitudes, ProfileGrid, ProfileSynthesizer};
    use crate::spectra::{Catalogue, WavelengthBand};
    use std::collections::BTreeMap;

    fn profile() -> Profile {
        let s = Catalogue::bundled()
            .unwrap()
            .entry("german_low_vertical")
            .unwrap()
            .instantiate(&BTreeMap::new())
            .unwrap();
        let band = WavelengthBand::new(1.0, 80.0).unwrap();
        let grid = ProfileGrid::new(2000.0, 0.125, -100.0).unwrap();
        let mut syn = ProfileSynthesizer::new(&s, &band, grid, Amplitudes::Random, false).unwrap();
        syn.generate(&mut crate::rng::realization_rng(3, 0).unwrap())
    }

    /// Two points separated by d see the same series shifted by d/v (spectra.md G10).
    #[test]
    fn lagged_points_see_the_same_series() {
        let p = profile();
        let v = 25.0;
        let d = 2.5; // d/v = 0.1 s = 50 steps of 2 ms
        let dt = 0.002;
        let sampler = MovingPointSampler::new(&p, &[d, 0.0], v, 0.0).unwrap();
        assert_eq!(sampler.lags_s(), vec![0.0, 0.1]);
        let series = sampler.sample(dt, 20_000).unwrap();
        let sigma = (series.values[0].iter().map(|x| x * x).sum::<f64>() / 20_000.0).sqrt();
        let m = 50;
        let mut max_diff: f64 = 0.0;
        for k in m..20_000 {
            max_diff = max_diff.max((series.values[1][k] - series.values[0][k - m]).abs());
            max_diff = max_diff.max((series.rates[1][k] - series.rates[0][k - m]).abs() / v);
        }
        assert!(
            max_diff < 1e-9 * sigma,
            "max difference {max_diff} vs sigma {sigma}"
        );
        // and the series are not trivially equal without the shift
        let unshifted: f64 = (m..20_000)
            .map(|k| (series.values[1][k] - series.values[0][k]).abs())
            .fold(0.0, f64::max);
        assert!(unshifted > 0.1 * sigma);
    }

    #[test]
    fn off_profile_is_an_error() {
        let p = profile();
        let sampler = MovingPointSampler::new(&p, &[0.0], 100.0, 0.0).unwrap();
        assert!(sampler.at(0, 0.0).is_ok());
        let e = sampler.at(0, 100.0).unwrap_err().to_string();
        assert!(e.contains("no wrap-around"), "{e}");
        assert!(MovingPointSampler::new(&p, &[0.0], 0.0, 0.0).is_err());
    }
}
