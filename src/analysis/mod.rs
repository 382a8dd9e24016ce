//! Response analysis: spectral estimation and its statistics (analysis.md).
//!
//! - [`welch`]: Welch PSD exactly as `scipy.signal.welch(scaling='density')`, with the
//!   overlap-corrected degrees of freedom and χ² confidence intervals (§2, §4).
//! - [`modal`]: first-mode frequency identification (§13).
//! - [`record`]: checks of measured or simulated records (uniform time columns, §1).
//! - [`moments`]: spectral moments with stored cut-offs and bandwidth parameters (§6).
//! - [`crossings`]: Rice's formula, counted crossings, per-cycle and local maxima (§7–8).
//! - [`dyadic`]: exactly mergeable pairwise sums over realisations (merge of runs).
//! - [`first_passage`]: Poisson, Vanmarcke and Davenport (§9).
//! - [`intervals`]: Wilson and Clopper–Pearson intervals (§11).
//! - [`comfort`]: Sperling W_z and ISO 2631-1 weighted RMS (§12).

pub mod comfort;
pub mod crossings;
pub mod dyadic;
pub mod ensemble;
pub mod extremes;
pub mod filter;
pub mod first_passage;
pub mod intervals;
pub mod modal;
pub mod moments;
pub mod record;
pub mod welch;

pub use welch::{Average, CsdMatrix, Detrend, PsdEstimate, WelchConfig, WelchPlan, Window};
