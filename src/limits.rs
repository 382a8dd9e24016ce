//! Resource limits checked before allocating, so that an oversized request is refused with exit
//! code 2 naming the input and the estimate, never aborted by the allocator.
//!
//! The memory limit of one request is `MAGLEV_MEMORY_LIMIT_GB` gigabytes (10⁹ bytes; default
//! [`DEFAULT_MEMORY_LIMIT_GB`]); raise it to run a larger job on a larger machine.

use crate::error::{Error, Result};

/// Default memory limit of one request [GB].
pub const DEFAULT_MEMORY_LIMIT_GB: f64 = 8.0;

/// The environment variable that sets the memory limit [GB].
pub const MEMORY_LIMIT_ENV: &str = "MAGLEV_MEMORY_LIMIT_GB";

/// Fastest accepted vehicle speed [km/h] (maglev service speeds reach 600 km/h; the moving-force validation runs at 1233 km/h).
pub const MAX_SPEED_KM_H: f64 = 2000.0;

/// Checks a vehicle speed given as `what`: 0 < v ≤ [`MAX_SPEED_KM_H`] km/h.
pub fn check_speed_km_h(what: &str, speed_km_h: f64) -> Result<()> {
    if speed_km_h.is_finite() && speed_km_h > 0.0 && speed_km_h <= MAX_SPEED_KM_H {
        Ok(())
    } else {
        Err(Error::invalid(
            what,
            speed_km_h,
            format!("must be > 0 and at most {MAX_SPEED_KM_H} km/h"),
        ))
    }
}

/// Largest accepted `--threads`.
pub const MAX_THREADS: usize = 1024;

/// The memory limit in bytes, from [`MEMORY_LIMIT_ENV`] or the default.
pub fn memory_limit_bytes() -> Result<f64> {
    let gb = match std::env::var(MEMORY_LIMIT_ENV) {
        Ok(v) => v
            .trim()
            .parse::<f64>()
            .ok()
            .filter(|g| g.is_finite() && *g > 0.0)
            .ok_or_else(|| {
                Error::invalid(
                    MEMORY_LIMIT_ENV,
                    &v,
                    "must be a number of gigabytes > 0, e.g. 32",
                )
            })?,
        Err(_) => DEFAULT_MEMORY_LIMIT_GB,
    };
    Ok(gb * 1e9)
}

/// Refuses a request whose estimated memory `bytes` exceeds the limit; the error names the input
/// `what` = `value` and says what the estimate consists of (`detail`).
pub fn check_memory(
    what: &str,
    value: impl std::fmt::Display,
    bytes: f64,
    detail: &str,
) -> Result<()> {
    let limit = memory_limit_bytes()?;
    if bytes.is_finite() && bytes <= limit {
        return Ok(());
    }
    Err(Error::invalid(
        what,
        value,
        format!(
            "needs about {:.3e} bytes ({detail}), over the memory limit of {:.3e} bytes; \
             change the input, or raise the limit with {MEMORY_LIMIT_ENV}=GB",
            bytes, limit
        ),
    ))
}

/// Checks `--threads`: 1 ≤ T ≤ [`MAX_THREADS`].
pub fn check_threads(threads: usize) -> Result<()> {
    if (1..=MAX_THREADS).contains(&threads) {
        Ok(())
    } else {
        Err(Error::invalid(
            "--threads",
            threads,
            format!("must be 1 to {MAX_THREADS} (results do not depend on it)"),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refusals_name_the_input_and_the_estimate() {
        assert!(check_memory("--nfft", 8, 64.0, "x").is_ok());
        let e =
            check_memory("--nfft", 100_000_000_000u64, 2.4e12, "3 arrays of nfft f64").unwrap_err();
        let text = e.to_string();
        assert!(
            text.contains("--nfft") && text.contains("2.400e12") && text.contains(MEMORY_LIMIT_ENV),
            "{text}"
        );
        assert_eq!(e.exit_code(), 2);
        assert!(check_memory("x", 1, f64::INFINITY, "x").is_err());
        assert!(
            check_threads(0).is_err()
                && check_threads(100_000).is_err()
                && check_threads(2).is_ok()
        );
    }
}
