//! Reliability methods for small failure probabilities of functions of standard normals.
//!
//! - [`subset`]: subset simulation (Au & Beck 2001) with a preconditioned Crank–Nicolson
//!   conditional sampler adapted as in Papaioannou et al. (2015); methods.md §3.

pub mod subset;

pub use subset::{DesignPoint, LevelResult, SubsetConfig, SubsetResult, subset_simulation};
