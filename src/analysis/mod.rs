//! Response analysis: spectral estimation and its statistics (analysis.md).
//!
//! - [`welch`]: Welch PSD exactly as `scipy.signal.welch(scaling='density')`, with the
//!   overlap-corrected degrees of freedom and χ² confidence intervals (§2, §4).
//! - [`modal`]: first-mode frequency identification (§13).
//! - [`record`]: checks of measured or simulated records (uniform time columns, §1).

pub mod modal;
pub mod record;
pub mod welch;

pub use welch::{Average, CsdMatrix, Detrend, PsdEstimate, WelchConfig, WelchPlan, Window};
