//! The guideway irregularity seen by every force point (model-vfife.md §1, §3.7).

/// One profile r(x) for all points (upward positive: a higher stator surface opens the gap).
pub trait GuidewayIrregularity {
    /// r(x) [m] and r′(x) [1] at track position `x_m`.
    fn value_and_slope(&self, x_m: f64) -> (f64, f64);
}

/// The smooth guideway r ≡ 0 (default of §3.7).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Smooth;

impl GuidewayIrregularity for Smooth {
    fn value_and_slope(&self, _x_m: f64) -> (f64, f64) {
        (0.0, 0.0)
    }
}
