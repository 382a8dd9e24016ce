//! Anti-aliased recording of the guideway accelerations. The mid-span acceleration of a step,
//! (X_{n+1} − 2X_n + X_{n−1})/Δt², carries the element-scale modes of the mesh (kHz). Taken
//! only at the recorded steps, every `every`-th, that content folds into the record's band and
//! past the deck low-pass of analysis.md §4 (by up to 1.7 % on the deck-acceleration extremes of
//! the bundled scenario at 1 ms). So each recorded sample is instead a linear-phase FIR low-pass
//! of the per-step accelerations, evaluated only at the recorded steps:
//!
//! y_n = Σ_{j=−L}^{L} h_j a_{n+j},   h_j = w_j sinc(j/every)/every, normalised to Σ h_j = 1,
//!
//! a windowed sinc (Kaiser window w, Oppenheim & Schafer, *Discrete-Time Signal Processing*,
//! §7.5.3) with its cut-off at half the output rate f_s and a transition band from 0.2 f_s to
//! 0.8 f_s: the record is flat within 1e-4 up to 0.2 f_s and anything above 0.8 f_s, which could
//! fold below 0.2 f_s, is attenuated by 80 dB. It has no phase shift (symmetric taps) and gains
//! exactly 1 at 0 Hz. A sample is complete L steps after its own, so a passage runs L steps
//! beyond its last sample. Before the first step the guideway is at rest: a = 0 exactly.

use std::collections::VecDeque;

/// Attenuation of the stop band and ripple of the pass band: 80 dB, 1e-4.
const ATTENUATION_DB: f64 = 80.0;
/// The attenuation the taps are designed for. Kaiser's formulas are estimates: designed for
/// 80 dB, the 21-tap filter of every = 2 has a pass-band ripple of 1.4e-4; designed for 90 dB,
/// every decimation tested stays within 8.5e-5 and 4.4e-5.
const DESIGN_DB: f64 = ATTENUATION_DB + 10.0;
/// Pass band [0, 0.2 f_s] and stop band [0.8 f_s, ∞) of the output rate f_s.
const PASS_EDGE: f64 = 0.2;
const STOP_EDGE: f64 = 0.8;

/// The taps h_{−L…L} of the anti-alias filter for a record of every `every`-th step (one tap,
/// 1, for `every` = 1: nothing to fold).
pub fn antialias_taps(every: u64) -> Vec<f64> {
    if every <= 1 {
        return vec![1.0];
    }
    let m = every as f64;
    // Kaiser's estimates: order 2L = (A − 8)/(2.285 Δω), β = 0.1102 (A − 8.7)
    let dw = 2.0 * std::f64::consts::PI * (STOP_EDGE - PASS_EDGE) / m;
    let half = ((DESIGN_DB - 8.0) / (2.285 * dw) / 2.0).ceil() as i64;
    let beta = 0.1102 * (DESIGN_DB - 8.7);
    let i0_beta = bessel_i0(beta);
    let mut taps: Vec<f64> = (-half..=half)
        .map(|j| {
            let r = j as f64 / half as f64;
            let window = bessel_i0(beta * (1.0 - r * r).max(0.0).sqrt()) / i0_beta;
            window * sinc(j as f64 / m) / m
        })
        .collect();
    let sum: f64 = taps.iter().sum();
    taps.iter_mut().for_each(|h| *h /= sum);
    taps
}

/// Σ a_i b_i in four interleaved partial sums (a fixed order: the same bits on every run).
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0; 4];
    let (a4, b4) = (a.chunks_exact(4), b.chunks_exact(4));
    let rest: f64 = a4
        .remainder()
        .iter()
        .zip(b4.remainder())
        .map(|(x, y)| x * y)
        .sum();
    for (x, y) in a4.zip(b4) {
        for k in 0..4 {
            acc[k] += x[k] * y[k];
        }
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + rest
}

/// sin(πx)/(πx).
fn sinc(x: f64) -> f64 {
    if x == 0.0 {
        1.0
    } else {
        let px = std::f64::consts::PI * x;
        px.sin() / px
    }
}

/// The modified Bessel function I₀(x) = Σ_k ((x/2)^k / k!)², summed to round-off.
fn bessel_i0(x: f64) -> f64 {
    let (mut sum, mut term, mut k) = (1.0, 1.0, 1.0);
    while term > f64::EPSILON * sum {
        term *= (0.5 * x / k).powi(2);
        sum += term;
        k += 1.0;
    }
    sum
}

/// The recorder's filter state: the last 2L + 1 per-step accelerations of each channel and
/// the samples still waiting for their last L steps.
#[derive(Debug, Clone)]
pub struct AntiAliasDecimator {
    taps: Vec<f64>,
    /// Channel-major rings of a, 2(2L + 1) long each: every value is written at its slot and
    /// one ring width later, so that the 2L + 1 steps ending at any slot are contiguous.
    ring: Vec<f64>,
    /// Ring slot of the next step.
    slot: usize,
    /// Steps pushed so far (the index of the next step).
    pushed: u64,
    /// (step, sample index) requested and not yet complete.
    pending: VecDeque<(u64, usize)>,
    /// The sample completed by the last push, with its values (one per channel).
    ready: Option<usize>,
    ready_values: Vec<f64>,
}

impl AntiAliasDecimator {
    /// The filter of a record of every `every`-th step of `channels` channels.
    pub fn new(every: u64, channels: usize) -> Self {
        let taps = antialias_taps(every);
        let width = taps.len();
        Self {
            taps,
            ring: vec![0.0; 2 * width * channels],
            slot: 0,
            pushed: 0,
            pending: VecDeque::with_capacity(width / every.max(1) as usize + 2),
            ready: None,
            ready_values: vec![0.0; channels],
        }
    }

    /// L: how many steps after its own a sample is complete.
    pub fn delay_steps(&self) -> u64 {
        (self.taps.len() / 2) as u64
    }

    /// Asks for the sample of step `step` (not yet pushed), stored as sample `index`.
    pub fn request(&mut self, step: u64, index: usize) {
        debug_assert!(step >= self.pushed);
        self.pending.push_back((step, index));
    }

    /// Adds the accelerations of the next step, one per channel. If that completes a requested
    /// sample, it is filtered and held for [`take_ready`](Self::take_ready).
    pub fn push(&mut self, values: &[f64]) {
        let width = self.taps.len();
        let s = self.slot;
        for (ring, &a) in self.ring.chunks_exact_mut(2 * width).zip(values) {
            ring[s] = a;
            ring[s + width] = a;
        }
        self.slot = if s + 1 == width { 0 } else { s + 1 };
        let step = self.pushed;
        self.pushed += 1;
        if let Some(&(n, index)) = self.pending.front()
            && n + self.delay_steps() == step
        {
            self.pending.pop_front();
            debug_assert!(self.ready.is_none(), "a filtered sample was not taken");
            // y_n = Σ_i h_i a_{n−L+i}: the steps n − L … n + L (= step) sit at s + 1 … s + width
            for (y, ring) in self
                .ready_values
                .iter_mut()
                .zip(self.ring.chunks_exact(2 * width))
            {
                *y = dot(&self.taps, &ring[s + 1..s + 1 + width]);
            }
            self.ready = Some(index);
        }
    }

    /// Whether every requested sample has been completed and taken.
    pub fn is_idle(&self) -> bool {
        self.pending.is_empty() && self.ready.is_none()
    }

    /// The sample completed by the last [`push`](Self::push), if any: its index and its
    /// filtered value per channel.
    pub fn take_ready(&mut self) -> Option<(usize, &[f64])> {
        self.ready.take().map(|i| (i, self.ready_values.as_slice()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// H(f) = Σ h_j cos(2π f j) of symmetric taps, f in cycles per step.
    fn response(taps: &[f64], f: f64) -> f64 {
        let half = (taps.len() / 2) as f64;
        taps.iter()
            .enumerate()
            .map(|(i, h)| h * (2.0 * std::f64::consts::PI * f * (i as f64 - half)).cos())
            .sum()
    }

    /// The design meets its bands: |H − 1| ≤ 1e-4 on [0, 0.2 f_s], |H| ≤ 1e-4 from 0.8 f_s to
    /// the step rate's Nyquist frequency, checked on a fine grid, for the decimations of the
    /// bundled scenarios and others; symmetric; gain 1 at 0 Hz to the round-off of the taps' sum.
    #[test]
    fn taps_meet_the_pass_and_stop_bands() {
        assert_eq!(antialias_taps(1), [1.0]);
        for every in [2, 3, 5, 13, 14, 20, 50] {
            let h = antialias_taps(every);
            let fs = 1.0 / every as f64;
            assert!(
                h.iter()
                    .zip(h.iter().rev())
                    .all(|(a, b)| a.to_bits() == b.to_bits())
            );
            assert!((response(&h, 0.0) - 1.0).abs() < h.len() as f64 * f64::EPSILON);
            let (mut pass, mut stop) = (0.0f64, 0.0f64);
            for k in 0..=4000 {
                let f = 0.5 * k as f64 / 4000.0;
                let g = response(&h, f);
                if f <= PASS_EDGE * fs {
                    pass = pass.max((g - 1.0).abs());
                } else if f >= STOP_EDGE * fs {
                    stop = stop.max(g.abs());
                }
            }
            eprintln!(
                "every {every}: {} taps, pass ripple {pass:e}, stop {stop:e}",
                h.len()
            );
            assert!(
                pass <= 1e-4 && stop <= 1e-4,
                "every {every}: {pass:e}, {stop:e}"
            );
        }
    }

    /// A 30 Hz tone plus a 980 Hz one at 20 kHz, recorded at 1 kHz: the filtered samples are
    /// the 30 Hz tone to the pass-band ripple plus the stop band's 1e-4 of the 980 Hz one
    /// (point samples would carry the 980 Hz tone folded to 20 Hz at full amplitude), and
    /// before the first step the signal is taken as 0 (a guideway at rest).
    #[test]
    fn decimated_tones_keep_the_pass_band_and_drop_the_folding_one() {
        let (every, dt) = (20u64, 5e-5);
        let tone = |f: f64, s: u64| (2.0 * std::f64::consts::PI * f * s as f64 * dt).sin();
        let signal = |s: u64| [tone(30.0, s) + tone(980.0, s), tone(30.0, s)];
        let mut d = AntiAliasDecimator::new(every, 2);
        let late = d.delay_steps();
        let mut got = Vec::new();
        for step in 0..4000 + late {
            if step % every == 0 && step < 4000 {
                d.request(step, got.len());
                got.push(None);
            }
            d.push(&signal(step));
            if let Some((i, y)) = d.take_ready() {
                got[i] = Some((y[0], y[1]));
            }
        }
        for (i, y) in got.iter().enumerate() {
            let (mixed, pure) = y.expect("every requested sample is completed");
            let step = i as u64 * every;
            if step >= late {
                let want = tone(30.0, step);
                assert!((pure - want).abs() <= 1e-4 + 1e-12, "{i}: {pure} vs {want}");
                assert!(
                    (mixed - want).abs() <= 2e-4 + 1e-12,
                    "{i}: {mixed} vs {want}"
                );
            }
        }
    }
}
