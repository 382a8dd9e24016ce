//! White-noise mass excitation forces on the vehicle bodies (model-vfife.md §3.8).
//!
//! The band-limited series are synthesised once per realisation on their own coarse grid by the
//! excitation module; here they are only evaluated at the integrator's times, by linear
//! interpolation, so the response does not depend on the integrator's Δt.

use crate::error::{Error, Result};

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

#[cfg(test)]
mod tests {
    use super::*;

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
