//! Random excitation: irregularity profiles from catalogue spectra, white-noise series, and what
//! a moving vehicle's points see of one profile.
//!
//! - [`profile`]: spectral-representation synthesis by inverse real FFT (spectra.md §5.1–5.4)
//!   and the sampled [`Profile`] with cubic Hermite evaluation (§5.6).
//! - [`white_noise`]: zero-order-hold white noise of a given intensity (conventions.md §4).
//! - [`moving_point`]: one profile sampled at several points of a moving vehicle (§5.7).
//! - [`normals`]: the standard normals of a realisation, drawn, given or zero.

pub mod moving_point;
pub mod normals;
pub mod profile;
pub mod white_noise;

pub use moving_point::{MovingPointSampler, PointSeries};
pub use normals::NormalDraws;
pub use profile::{Amplitudes, Profile, ProfileGrid, ProfileSynthesizer};
pub use white_noise::WhiteNoiseIntensity;
