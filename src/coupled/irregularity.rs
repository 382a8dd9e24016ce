//! The guideway irregularity seen by every force point (model-vfife.md §1, §3.7).

use crate::error::Result;
use crate::excitation::Profile;

/// One profile r(x) for all points (upward positive: a higher stator surface opens the gap).
pub trait GuidewayIrregularity {
    /// r(x) [m] and r′(x) [1] at track position `x_m`; errors outside the profile's domain.
    fn value_and_slope(&self, x_m: f64) -> Result<(f64, f64)>;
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
    fn value_and_slope(&self, x_m: f64) -> Result<(f64, f64)> {
        Profile::value_and_slope(self, x_m)
    }
}
