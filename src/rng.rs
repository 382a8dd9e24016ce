//! Seeded random streams (conventions.md §6).
//!
//! Realisation `i` of seed `S` draws from `ChaCha8Rng::seed_from_u64(S)` with `set_stream(i)`.
//! Streams `i < 2^63` are realisations; analysis task `j` (bootstrap etc.) uses stream `2^63 + j`,
//! so the two never collide. `ChaCha8Rng` is portable across platforms and crate versions.

use rand::SeedableRng;
use rand::rngs::ChaCha8Rng;

use crate::error::{Error, Result};

/// First stream index reserved for analysis tasks.
pub const ANALYSIS_STREAM_BASE: u64 = 1 << 63;

/// Description of the derivation, written to the `seed_derivation` metadata key.
pub const SEED_DERIVATION: &str = "ChaCha8Rng::seed_from_u64(seed); set_stream(realization)";

/// Name of the generator, written to the `rng` metadata key.
pub const RNG_NAME: &str = "ChaCha8Rng";

/// The generator of realisation `realization` of the family `seed`.
///
/// Errors if `realization ≥ 2^63` (those streams belong to analysis tasks).
pub fn realization_rng(seed: u64, realization: u64) -> Result<ChaCha8Rng> {
    if realization >= ANALYSIS_STREAM_BASE {
        return Err(Error::invalid(
            "realization",
            realization,
            "realisation indices must be below 2^63 (higher streams are reserved for analysis tasks)",
        ));
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(realization);
    Ok(rng)
}

/// The generator of analysis task `task` (bootstrap resampling and the like) of the family `seed`.
pub fn analysis_rng(seed: u64, task: u64) -> Result<ChaCha8Rng> {
    if task >= ANALYSIS_STREAM_BASE {
        return Err(Error::invalid("analysis task", task, "must be below 2^63"));
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(ANALYSIS_STREAM_BASE + task);
    Ok(rng)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::RngExt;

    #[test]
    fn streams_are_distinct_and_reproducible() {
        let mut r0 = realization_rng(7, 0).unwrap();
        let mut r0b = realization_rng(7, 0).unwrap();
        let mut r1 = realization_rng(7, 1).unwrap();
        let x0: u64 = r0.random();
        assert_eq!(x0, r0b.random::<u64>());
        assert_ne!(x0, r1.random::<u64>());
        let mut an = analysis_rng(7, 0).unwrap();
        assert_ne!(x0, an.random::<u64>());
    }

    #[test]
    fn reserved_streams_are_refused() {
        assert!(realization_rng(1, ANALYSIS_STREAM_BASE).is_err());
    }
}
