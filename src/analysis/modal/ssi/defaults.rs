//! Default SSI settings of a record (methods.md §1 step 5 and the choices left open there), from
//! the record and one credible peak f_c of a peak method (FDD), when it found any (the caller
//! tries the credible peaks in turn, lowest first, so that no single pick decides the band):
//!
//! - band: [f_c/4, 8 f_c] (a first mode up to four times below the peak is still inside; the
//!   first few modes), within the record's usable band [max(0.05 Hz, 20/T), 0.8·fs/(2Q)] (no
//!   drift; 20 cycles in the record; below the Nyquist frequency after a decimation Q the user
//!   fixed); the whole usable band without f_c;
//! - decimation Q = ⌊fs/(2.5·HI)⌋ ≥ 1, so that HI lies at ≤ 0.8 of the new Nyquist frequency
//!   (the anti-alias filter is flat there, see [`super::decimate`]);
//! - block rows: the largest lag (2I − 1)Δt covers one period of LO (four of f_c), and
//!   l(I − 1) ≥ the largest order; I is capped at lI ≤ [`MAX_TOEPLITZ`] (one SVD of that size
//!   takes about a second) and at N/(40);
//! - largest order: min(80, l(I − 1)), even (80 holds 40 modes in the band, poles of noise
//!   included: every order a well-excited mode needs is reached several times over).

use super::{SAMPLES_PER_LAG, SsiSettings, StabilityCriteria, decimate};
use crate::analysis::modal::estimate::{Band, DRIFT_LIMIT_HZ};

/// Largest default size lI of the Toeplitz matrix.
pub const MAX_TOEPLITZ: usize = 600;

/// Default largest order.
pub const DEFAULT_MAX_ORDER: usize = 80;

/// What the user fixed (None: default).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct UserChoices {
    /// `--band`.
    pub band: Option<Band>,
    /// `--decimate`.
    pub decimate: Option<usize>,
    /// `--block-rows`.
    pub block_rows: Option<usize>,
    /// `--max-order`.
    pub max_order: Option<usize>,
}

/// Settings for `n` samples of `l` channels at `fs` Hz, with a credible peak `f_c` of a peak
/// method when there is one; notes say what was capped.
#[allow(clippy::too_many_arguments)]
pub fn plan(
    fs: f64,
    n: usize,
    l: usize,
    f_c: Option<f64>,
    user: UserChoices,
    criteria: StabilityCriteria,
    harmonic_damping: f64,
    bootstrap: (usize, f64, u64),
    notes: &mut Vec<String>,
) -> SsiSettings {
    let duration = n as f64 / fs;
    let band = user.band.unwrap_or_else(|| {
        let usable_hi = 0.4 * fs / user.decimate.unwrap_or(1).max(1) as f64;
        let hi = f_c.map_or(usable_hi, |f| (8.0 * f).min(usable_hi));
        let lo = [
            DRIFT_LIMIT_HZ,
            20.0 / duration,
            f_c.map_or(0.0, |f| 0.25 * f),
        ]
        .into_iter()
        .fold(0.0, f64::max)
        .min(0.5 * hi);
        Band {
            f_min_hz: lo,
            f_max_hz: hi,
        }
    });
    let q = user
        .decimate
        .unwrap_or_else(|| ((fs / (2.5 * band.f_max_hz)).floor() as usize).max(1));
    let fs_d = fs / q.max(1) as f64;
    let n_d = (n / q.max(1)).saturating_sub(if q > 1 { 2 * decimate::EDGE } else { 0 });
    let order_target = user.max_order.unwrap_or(DEFAULT_MAX_ORDER);
    let block_rows = user.block_rows.unwrap_or_else(|| {
        let lag = ((fs_d / band.f_min_hz + 1.0) / 2.0).ceil() as usize;
        let by_order = order_target.div_ceil(l) + 1;
        let wanted = lag.max(by_order).max(2);
        let cap = (MAX_TOEPLITZ / l).min(n_d / (2 * SAMPLES_PER_LAG)).max(2);
        if wanted > cap {
            notes.push(format!(
                "block rows capped at {cap} (wanted {wanted}: largest lag of one period of {:.4} Hz); \
                 lower-frequency modes are less well resolved",
                band.f_min_hz
            ));
        }
        wanted.min(cap)
    });
    let max_order = user.max_order.unwrap_or_else(|| {
        let m = DEFAULT_MAX_ORDER.min(l * block_rows.saturating_sub(1));
        (m - m % 2).max(2)
    });
    SsiSettings {
        band,
        decimate: q,
        block_rows,
        max_order,
        criteria,
        harmonic_damping,
        n_bootstrap: bootstrap.0,
        confidence_level: bootstrap.1,
        seed: bootstrap.2,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steel_frame_like_record_gets_a_small_problem() {
        // 240 s at 256 Hz, 5 channels, FDD at 1.23 Hz
        let mut notes = Vec::new();
        let s = plan(
            256.0,
            61_440,
            5,
            Some(1.23),
            UserChoices::default(),
            StabilityCriteria::default(),
            0.001,
            (99, 0.95, 0),
            &mut notes,
        );
        assert_eq!(s.decimate, 10);
        assert!((s.band.f_max_hz - 9.84).abs() < 1e-12);
        assert!((s.band.f_min_hz - 0.3075).abs() < 1e-12);
        // fs' = 25.6 Hz: lag (2I − 1)/25.6 ≥ 1/0.3075 s
        assert_eq!(s.block_rows, 43);
        assert_eq!(s.max_order, 80);
        assert!(notes.is_empty());
    }
}
