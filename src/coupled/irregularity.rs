//! The guideway irregularity seen by every force point (model-vfife.md §1, §3.7).

use crate::error::Result;
use crate::excitation::Profile;
use crate::vehicle::RailSample;

/// One profile r(x) for all points (upward positive: a higher stator surface opens the gap).
pub trait GuidewayIrregularity {
    /// r(x) [m] and r′(x) [1] at track position `x_m`; errors outside the profile's domain.
    fn value_and_slope(&self, x_m: f64) -> Result<(f64, f64)>;

    /// r(x) [m] alone (the same value as [`value_and_slope`](Self::value_and_slope)).
    #[inline]
    fn value(&self, x_m: f64) -> Result<f64> {
        self.value_and_slope(x_m).map(|(r, _)| r)
    }

    /// r and r′ at every station `rail[i].x_m`, into `rail[i].r_m` and `rail[i].r_slope`; the
    /// first station off the profile is the error. One call per step, dispatched statically inside.
    #[inline]
    fn sample_rail(&self, rail: &mut [RailSample]) -> Result<()> {
        for s in rail {
            (s.r_m, s.r_slope) = self.value_and_slope(s.x_m)?;
        }
        Ok(())
    }

    /// [`sample_rail`](Self::sample_rail) without the slopes (`r_slope` is left as it is).
    #[inline]
    fn sample_rail_values(&self, rail: &mut [RailSample]) -> Result<()> {
        for s in rail {
            s.r_m = self.value(s.x_m)?;
        }
        Ok(())
    }
}

/// The smooth guideway r ≡ 0 (default of §3.7).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Smooth;

impl GuidewayIrregularity for Smooth {
    fn value_and_slope(&self, _x_m: f64) -> Result<(f64, f64)> {
        Ok((0.0, 0.0))
    }
}

/// A synthesised profile (cubic Hermite on its samples, spectra.md §5.6).
impl GuidewayIrregularity for Profile {
    #[inline(always)]
    fn value_and_slope(&self, x_m: f64) -> Result<(f64, f64)> {
        Profile::value_and_slope(self, x_m)
    }

    #[inline(always)]
    fn value(&self, x_m: f64) -> Result<f64> {
        Profile::value(self, x_m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::excitation::{Amplitudes, ProfileGrid, ProfileSynthesizer};
    use crate::rng::realization_rng;
    use crate::spectra::{Catalogue, WavelengthBand};

    /// `sample_rail` equals `value_and_slope` point by point, bit for bit, on random stations,
    /// on cell boundaries and at both ends of the profile; the first station off it is the error.
    #[test]
    fn sample_rail_equals_pointwise_evaluation() {
        let s = Catalogue::bundled()
            .unwrap()
            .resolve("german_low_vertical", &Default::default())
            .unwrap();
        let band = WavelengthBand::new(1.0, 80.0).unwrap();
        let grid = ProfileGrid::new(200.0, 0.125, -37.3).unwrap();
        let mut syn = ProfileSynthesizer::new(&s, &band, grid, Amplitudes::Random, false).unwrap();
        let mut p = syn.generate(&mut realization_rng(3, 0).unwrap());
        p.apply_lead_in_taper(160.0).unwrap();
        let (x0, x1) = p.domain_m();
        let mut rng = realization_rng(4, 0).unwrap();
        let mut xs: Vec<f64> = (0..200)
            .map(|_| x0 + (x1 - x0) * rand::RngExt::random::<f64>(&mut rng))
            .collect();
        xs.extend((0..grid.n).step_by(7).map(|j| x0 + j as f64 * grid.dx_m));
        xs.extend([x0, x1.next_down(), x0 + (grid.n - 1) as f64 * grid.dx_m]);
        let mut rail: Vec<RailSample> = xs
            .iter()
            .map(|&x| RailSample {
                x_m: x,
                ..Default::default()
            })
            .collect();
        p.sample_rail(&mut rail).unwrap();
        for s in &rail {
            let (r, dr) = p.value_and_slope(s.x_m).unwrap();
            assert_eq!(s.r_m.to_bits(), r.to_bits(), "x = {}", s.x_m);
            assert_eq!(s.r_slope.to_bits(), dr.to_bits(), "x = {}", s.x_m);
        }
        let (first, second) = (x0 - 1.5, x1 + 2.5);
        rail[5].x_m = first;
        rail[9].x_m = second;
        let e = p.sample_rail(&mut rail).unwrap_err().to_string();
        assert!(e.contains(&format!("{first}")), "{e}");
        assert!(!e.contains(&format!("{second}")), "{e}");
    }
}
