//! First-mode frequency identification from response records (analysis.md §13).
//!
//! - [`peak`]: scipy-style prominence, credible peaks (prominence, dominance, share and a margin
//!   above the local background that noise reaches with probability α over the band), parabolic
//!   sub-bin interpolation, half-power bandwidth.
//! - [`anpsd`]: Method A, lowest credible peak of the averaged normalised PSD (§13.2).
//! - [`decay`]: Method C, free-decay fit by Levenberg–Marquardt (§13.5).
//! - [`harmonic`]: harmonic lines (machinery, mains) told from modes by damping and band-passed
//!   kurtosis, for SSI modes and peak-method candidates alike.
//! - [`fdd`]: Method B, frequency domain decomposition across channels with MAC (§13.3).
//! - [`ssi`]: covariance-driven stochastic subspace identification with an automated
//!   stabilisation diagram (methods.md §1).
//! - [`uncertainty`]: moving-block bootstrap over Welch segments (§13.4).
//! - [`estimate`]: band, settings and the estimate shared by Methods A and B.
//! - [`synthetic`]: records with known modes and the Cramér–Rao bound of their first frequency.
//! - [`table`]: rows of `modal.parquet` (§16), measured and model, and their comparison.
//!
//! The trap these avoid (§13.1): the largest peak of one channel is often a higher mode; f1 is the
//! *lowest* clearly prominent peak.

pub mod anpsd;
pub mod decay;
pub mod estimate;
pub mod fdd;
pub mod harmonic;
pub mod peak;
pub mod ssi;
pub mod synthetic;
pub mod table;
pub mod uncertainty;

pub use anpsd::identify_anpsd;
pub use decay::{DecayFit, DecayMode, DecaySettings, fit_free_decay};
pub use estimate::{Band, ModeCheck, PeakEstimate, PeakSettings};
pub use fdd::identify_fdd;
pub use table::{ModalMethod, ModalRow, Source};
