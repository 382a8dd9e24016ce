//! The guideway irregularity seen by every force point (model-vfife.md §1, §3.7).

use crate::error::Result;
use crate::excitation::Profile;

/// One profile r(x) for all points (upward positive: a higher stator surface opens the gap).
pub trait GuidewayIrregularity {
    /// r(x) [m] and r′(x) [1] at track position `x_m`; errors outside the profile's domain.
    fn value_and_slope(&self, x_m: f64) -> Result<(f64, f64)>;

    /// r(x) [m] alone (the same value as [`value_and_slope`](Self::value_and_slope)).
    #[inline]
    fn value(&self, x_m: f64) -> Result<f64> {
        self.value_and_slope(x_m).map(|(r, _)| r)
    }

    /// r and r′ at every station `x_m[i]`, into `r_m[i]` and `r_slope[i]` (slices of equal
    /// length); the first station off the profile is the error. One call per step, dispatched
    /// statically inside.
    fn sample_rail(&self, x_m: &[f64], r_m: &mut [f64], r_slope: &mut [f64]) -> Result<()> {
        for ((&x, r), dr) in x_m.iter().zip(r_m).zip(r_slope) {
            (*r, *dr) = self.value_and_slope(x)?;
        }
        Ok(())
    }

    /// [`sample_rail`](Self::sample_rail) without the slopes.
    fn sample_rail_values(&self, x_m: &[f64], r_m: &mut [f64]) -> Result<()> {
        for (&x, r) in x_m.iter().zip(r_m) {
            *r = self.value(x)?;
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

    fn sample_rail(&self, _x_m: &[f64], r_m: &mut [f64], r_slope: &mut [f64]) -> Result<()> {
        r_m.fill(0.0);
        r_slope.fill(0.0);
        Ok(())
    }

    fn sample_rail_values(&self, _x_m: &[f64], r_m: &mut [f64]) -> Result<()> {
        r_m.fill(0.0);
        Ok(())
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

    fn sample_rail(&self, x_m: &[f64], r_m: &mut [f64], r_slope: &mut [f64]) -> Result<()> {
        self.values_and_slopes_at(x_m, r_m, r_slope)
    }

    fn sample_rail_values(&self, x_m: &[f64], r_m: &mut [f64]) -> Result<()> {
        self.values_at(x_m, r_m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::excitation::{Amplitudes, ProfileGrid, ProfileSynthesizer};
    use crate::numerics::simd::Simd;
    use crate::rng::realization_rng;
    use crate::spectra::{Catalogue, WavelengthBand};

    /// `sample_rail` and `sample_rail_values` equal `value_and_slope` point by point, bit for bit
    /// (with every vector level the CPU offers), on random stations, on cell boundaries and at
    /// both ends of the profile; the first station off it is the error.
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
        let (mut r, mut dr) = (vec![0.0; xs.len()], vec![0.0; xs.len()]);
        let mut values = vec![0.0; xs.len()];
        for simd in Simd::available() {
            p.values_and_slopes_at_with(simd, &xs, &mut r, &mut dr)
                .unwrap();
            p.values_at_with(simd, &xs, &mut values).unwrap();
            for (i, &x) in xs.iter().enumerate() {
                let (want, dwant) = p.value_and_slope(x).unwrap();
                assert_eq!(r[i].to_bits(), want.to_bits(), "{simd:?}: x = {x}");
                assert_eq!(dr[i].to_bits(), dwant.to_bits(), "{simd:?}: x = {x}");
                assert_eq!(values[i].to_bits(), want.to_bits(), "{simd:?}: x = {x}");
            }
        }
        let (first, second) = (x0 - 1.5, x1 + 2.5);
        xs[5] = first;
        xs[9] = second;
        for e in [
            p.sample_rail(&xs, &mut r, &mut dr).unwrap_err(),
            p.sample_rail_values(&xs, &mut values).unwrap_err(),
        ] {
            let e = e.to_string();
            assert!(e.contains(&format!("{first}")), "{e}");
            assert!(!e.contains(&format!("{second}")), "{e}");
        }
    }
}
