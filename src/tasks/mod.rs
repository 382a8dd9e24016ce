//! The library side of each command: a request struct with the resolved inputs and a `run`
//! that produces files and a printable report. The CLI only parses flags into these requests.

pub mod cluster;
pub mod compare;
pub mod curve_response;
pub mod frequency;
pub mod frequency_ssi;
pub mod irregularity;
pub mod modes;
pub(crate) mod passage_levels;
pub mod pem;
pub mod plot;
pub mod psd;
pub mod rare;
pub mod run;
pub mod simulate;
pub mod spectra_list;
pub mod stability;
pub mod sweep;

/// Receives progress of long tasks (the CLI shows a progress bar; tests pass [`NoProgress`]).
pub trait Progress: Sync {
    /// Total number of units of work.
    fn start(&self, total: u64);
    /// `n` more units are done.
    fn advance(&self, n: u64);
    /// All done.
    fn finish(&self);
}

/// A progress sink that shows nothing.
pub struct NoProgress;

impl Progress for NoProgress {
    fn start(&self, _total: u64) {}
    fn advance(&self, _n: u64) {}
    fn finish(&self) {}
}
