//! Zero-phase anti-alias filtering and decimation by an integer factor Q (methods.md §1, model):
//! a linear-phase FIR low-pass (Hamming-windowed sinc, 40Q + 1 taps, cut-off at 0.9 of the new
//! Nyquist frequency fs/(2Q)), evaluated centred on every Q-th sample, so it adds no delay and
//! no phase. Its transition band is about 3.3/(40Q)·fs = 0.165 of the new Nyquist frequency wide:
//! the pass band is flat to ≈ 0.82 and the stop band starts at ≈ 0.98 of it, so the SSI band
//! (≤ 0.8 of the new Nyquist frequency) is not distorted and nothing aliases into it. The first
//! and last 20 output samples, where the filter runs off the record, are dropped.

use std::f64::consts::PI;

/// Taps of the low-pass for decimation by `q`, normalised to unit DC gain.
pub fn lowpass_taps(q: usize) -> Vec<f64> {
    let half = 20 * q;
    let cutoff = 0.9 / q as f64; // of the original Nyquist frequency
    let mut h: Vec<f64> = (0..=2 * half)
        .map(|j| {
            let m = j as f64 - half as f64;
            let sinc = if j == half {
                cutoff
            } else {
                (PI * cutoff * m).sin() / (PI * m)
            };
            let w = 0.54 - 0.46 * (2.0 * PI * j as f64 / (2 * half) as f64).cos();
            sinc * w
        })
        .collect();
    let dc: f64 = h.iter().sum();
    for v in &mut h {
        *v /= dc;
    }
    h
}

/// Output samples dropped at each end.
pub const EDGE: usize = 20;

/// `x` filtered and decimated by `q` (`q` = 1 returns a copy): y[m] = Σ_j h[j] x[(m + EDGE)q + j − 20q].
pub fn decimate(x: &[f64], q: usize) -> Vec<f64> {
    if q <= 1 {
        return x.to_vec();
    }
    let h = lowpass_taps(q);
    let half = 20 * q;
    let n_out = x.len() / q;
    if n_out <= 2 * EDGE {
        return Vec::new();
    }
    (EDGE..n_out - EDGE)
        .map(|m| {
            let c = m * q;
            let lo = c.saturating_sub(half);
            let hi = (c + half).min(x.len() - 1);
            (lo..=hi).map(|k| h[k + half - c] * x[k]).sum()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn passes_the_band_and_stops_what_would_alias() {
        let (fs, q) = (200.0, 5);
        let tone = |f: f64| -> Vec<f64> {
            (0..20_000)
                .map(|k| (2.0 * PI * f * k as f64 / fs).sin())
                .collect()
        };
        let rms = |v: &[f64]| (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt();
        // new Nyquist 20 Hz: 10 Hz (0.5) and 16 Hz (0.8) pass within 0.5 %, 25 Hz is stopped
        for f in [1.0, 10.0, 16.0] {
            let g = rms(&decimate(&tone(f), q)) / rms(&tone(f));
            assert!((g - 1.0).abs() < 5e-3, "{f} Hz: gain {g}");
        }
        let g = rms(&decimate(&tone(25.0), q)) / rms(&tone(25.0));
        assert!(g < 1e-3, "25 Hz: gain {g}");
        // zero phase: a decimated sine keeps its phase at the kept instants
        let y = decimate(&tone(2.0), q);
        for (m, v) in y.iter().enumerate().step_by(97) {
            let t = ((m + EDGE) * q) as f64 / fs;
            assert!((v - (2.0 * PI * 2.0 * t).sin()).abs() < 2e-3, "{m}");
        }
    }
}
