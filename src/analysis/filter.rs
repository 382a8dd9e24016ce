//! Zero-phase Butterworth low-pass of acceleration records (analysis.md §1.1).
//!
//! **Design** ([`ButterworthLowpass::design`]), exactly as
//! `scipy.signal.butter(N, f_c, fs=f_s, output='sos')`:
//! 1. analog prototype poles s_m = −exp(iπm/(2N)), m = −N+1, −N+3, …, N−1 (|s_m| = 1, no zeros);
//! 2. prewarping: Ω_c = 2f_b tan(π W_n/f_b) with the bilinear rate f_b = 2 and W_n = 2f_c/f_s, so
//!    Ω_c = 4 tan(πf_c/f_s); poles Ω_c s_m, gain k = Ω_c^N;
//! 3. bilinear transform z = (4 + s)/(4 − s): N zeros at z = −1, gain k/Re Π(4 − Ω_c s_m);
//! 4. second-order sections by scipy's `zpk2sos(pairing='nearest')`: odd N gets an extra pole and
//!    zero at 0; the pole nearest the unit circle is taken first and goes into the *last* section,
//!    a complex pole with its conjugate (a real pole with the next real one) and the two zeros
//!    nearest it; the gain multiplies the first section's numerator.
//!
//! The digital response is H(z) = Π_s (b0 + b1 z⁻¹ + b2 z⁻²)/(1 + a1 z⁻¹ + a2 z⁻²), and after
//! prewarping its magnitude is the analog Butterworth one at the warped frequency:
//!
//! |H(e^{iω})|² = 1 / (1 + (tan(ω/2) / tan(ω_c/2))^{2N}),  ω = 2πf/f_s, ω_c = 2πf_c/f_s,
//!
//! so H(1) = 1, |H| = 1/√2 at f_c and H(−1) = 0 (N-fold zero at Nyquist).
//!
//! **Filtering** ([`ButterworthLowpass::filter_in_place`]) is `scipy.signal.sosfilt`: each section
//! in transposed direct form II, y = b0 x + z0, z0 ← b1 x − a1 y + z1, z1 ← b2 x − a2 y.
//!
//! **Zero-phase filtering** ([`ZeroPhase`]) is `scipy.signal.sosfiltfilt(sos, x, padtype='odd')`:
//! the record is extended at both ends by odd reflection about its end values,
//! x[−j] = 2x[0] − x[j] and x[n−1+j] = 2x[n−1] − x[n−1−j] (j = 1 … p); it is filtered forward from the
//! steady state of a step of height x_ext[0] (`sosfilt_zi` times that value), reversed, filtered
//! again from the steady state of its first value, reversed, and the p padding samples are cut.
//! The result has the squared magnitude |H|² and zero phase. The padding length p is chosen by
//! [`Padding`]: scipy's default p = 3(2S + 1 − #{first-order sections}) for S sections, or (the
//! default here, as analysis.md §1.1 asks) at least three time constants of the slowest pole,
//! p = max(scipy's, ⌈3τ⌉) with τ = −1/ln|z_max| samples.

use realfft::num_complex::Complex64;

use crate::error::{Error, Result};

/// Largest order accepted by [`ButterworthLowpass::design`].
pub const MAX_ORDER: usize = 20;

/// Default cut-off for vehicle-body peak accelerations, Hz (analysis.md §1.1, a choice).
pub const VEHICLE_BODY_CUTOFF_HZ: f64 = 30.0;

/// Default cut-off for guideway deck accelerations, max(30 Hz, 1.5 f₁, f₃), from the bare-span
/// first and third frequencies (analysis.md §1.1; 64.1 Hz for the bundled 24 m spans at l_e = 0.5 m).
pub fn deck_cutoff_hz(f1_hz: f64, f3_hz: f64) -> f64 {
    30.0_f64.max(1.5 * f1_hz).max(f3_hz)
}

/// A digital Butterworth low-pass as second-order sections `[b0, b1, b2, 1, a1, a2]`.
#[derive(Debug, Clone, PartialEq)]
pub struct ButterworthLowpass {
    order: usize,
    cutoff_hz: f64,
    fs_hz: f64,
    sos: Vec<[f64; 6]>,
}

impl ButterworthLowpass {
    /// Order-`order` low-pass with −3 dB point `cutoff_hz` at sample rate `fs_hz`, identical to
    /// `scipy.signal.butter(order, cutoff_hz, fs=fs_hz, output='sos')` (module docs).
    ///
    /// Errors: order outside 1…[`MAX_ORDER`], fs not finite and positive, or cut-off not in
    /// (0, fs/2).
    pub fn design(order: usize, cutoff_hz: f64, fs_hz: f64) -> Result<Self> {
        if order == 0 || order > MAX_ORDER {
            return Err(Error::invalid(
                "lowpass_order",
                order,
                format!("give an order from 1 to {MAX_ORDER} (4 is the analysis.md default)"),
            ));
        }
        if !(fs_hz.is_finite() && fs_hz > 0.0) {
            return Err(Error::invalid(
                "fs_hz",
                fs_hz,
                "the sample rate must be finite and > 0",
            ));
        }
        if !(cutoff_hz.is_finite() && cutoff_hz > 0.0 && cutoff_hz < 0.5 * fs_hz) {
            return Err(Error::invalid(
                "lowpass_hz",
                cutoff_hz,
                format!(
                    "the cut-off must lie in (0, fs/2) = (0, {}) Hz",
                    0.5 * fs_hz
                ),
            ));
        }
        let n = order;
        // Prewarped analog cut-off for the bilinear rate 2 (scipy: fs = 2, warped = 2 fs tan(π Wn / fs)).
        let wn = 2.0 * cutoff_hz / fs_hz;
        let warped = 4.0 * (std::f64::consts::PI * wn / 2.0).tan();
        let analog: Vec<Complex64> = (0..n)
            .map(|j| {
                let m = 2.0 * j as f64 + 1.0 - n as f64;
                let theta = std::f64::consts::PI * m / (2.0 * n as f64);
                -Complex64::new(theta.cos(), theta.sin()) * warped
            })
            .collect();
        let four = Complex64::new(4.0, 0.0);
        let denominator: Complex64 = analog.iter().map(|&s| four - s).product();
        let gain = warped.powi(n as i32) * (Complex64::new(1.0, 0.0) / denominator).re;
        // Digital poles: the upper half-plane member of each conjugate pair, then the real ones,
        // as scipy's _cplxreal orders them (complex by real part, reals ascending).
        let mut complex: Vec<Complex64> = Vec::new();
        let mut real: Vec<f64> = Vec::new();
        for &s in &analog {
            let z = (four + s) / (four - s);
            if z.im.abs() <= 100.0 * f64::EPSILON * z.norm() {
                real.push(z.re);
            } else if z.im > 0.0 {
                complex.push(z);
            }
        }
        let mut zeros = vec![-1.0; n];
        if n % 2 == 1 {
            real.push(0.0);
            zeros.push(0.0);
        }
        complex.sort_by(|a, b| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im)));
        real.sort_by(f64::total_cmp);
        zeros.sort_by(f64::total_cmp);
        let mut poles: Vec<Complex64> = complex
            .into_iter()
            .chain(real.into_iter().map(|r| Complex64::new(r, 0.0)))
            .collect();
        let n_sections = n.div_ceil(2);
        let mut sos = vec![[0.0; 6]; n_sections];
        for section in sos.iter_mut().rev() {
            let p1 = poles.remove(worst_pole(&poles));
            let p2 = if p1.im == 0.0 {
                let reals: Vec<usize> = (0..poles.len()).filter(|&i| poles[i].im == 0.0).collect();
                let worst_real =
                    reals[worst_pole(&reals.iter().map(|&i| poles[i]).collect::<Vec<_>>())];
                poles.remove(worst_real)
            } else {
                p1.conj()
            };
            // All zeros are real (−1, and 0 for odd N), so scipy's special cases for a lone real
            // pole or a forced complex zero cannot occur: take the two zeros nearest p1.
            let z1 = zeros.remove(nearest_zero(&zeros, p1));
            let z2 = zeros.remove(nearest_zero(&zeros, p1));
            *section = [1.0, -z1 - z2, z1 * z2, 1.0, -(p1 + p2).re, (p1 * p2).re];
        }
        for c in &mut sos[0][..3] {
            *c *= gain;
        }
        Ok(Self {
            order,
            cutoff_hz,
            fs_hz,
            sos,
        })
    }

    /// Filter order N.
    pub fn order(&self) -> usize {
        self.order
    }

    /// −3 dB cut-off [Hz].
    pub fn cutoff_hz(&self) -> f64 {
        self.cutoff_hz
    }

    /// Sample rate [Hz].
    pub fn fs_hz(&self) -> f64 {
        self.fs_hz
    }

    /// Second-order sections `[b0, b1, b2, 1, a1, a2]` in filtering order (scipy's `sos` rows).
    pub fn sos(&self) -> &[[f64; 6]] {
        &self.sos
    }

    /// H(e^{iω}) at frequency `f_hz`, ω = 2πf/f_s: the product of the sections' responses.
    pub fn response(&self, f_hz: f64) -> Complex64 {
        let w = 2.0 * std::f64::consts::PI * f_hz / self.fs_hz;
        let z1 = Complex64::new(w.cos(), -w.sin());
        let z2 = z1 * z1;
        self.sos
            .iter()
            .map(|s| (s[0] + z1 * s[1] + z2 * s[2]) / (1.0 + z1 * s[4] + z2 * s[5]))
            .product()
    }

    /// Slowest decay of the impulse response in samples, τ = −1/ln|z_max| with |z| = √a2 for
    /// a complex pair and |a1| for a first-order section.
    pub fn time_constant_samples(&self) -> f64 {
        let r = self
            .sos
            .iter()
            .map(|s| {
                if s[5] == 0.0 {
                    s[4].abs()
                } else {
                    s[5].abs().sqrt()
                }
            })
            .fold(0.0, f64::max);
        -1.0 / r.ln()
    }

    /// Steady state of every section for a unit step, `scipy.signal.sosfilt_zi`: section s has
    /// z = g_s · (I − Aᵀ)⁻¹(b[1..] − a[1..] b0) with g_s the DC gain of the sections before it;
    /// for one section z0 = (B0 + B1)/(1 + a1 + a2), z1 = B1 − a2 z0, B_k = b_{k+1} − a_{k+1} b0.
    pub fn steady_state(&self) -> Vec<[f64; 2]> {
        let mut scale = 1.0;
        self.sos
            .iter()
            .map(|s| {
                let (b, a) = (&s[..3], &s[3..]);
                let big_b = [b[1] - a[1] * b[0], b[2] - a[2] * b[0]];
                let z0 = (big_b[0] + big_b[1]) / (1.0 + a[1] + a[2]);
                let zi = [scale * z0, scale * (big_b[1] - a[2] * z0)];
                scale *= b.iter().sum::<f64>() / a.iter().sum::<f64>();
                zi
            })
            .collect()
    }

    /// `scipy.signal.sosfilt` in place: filters `x` through every section, starting from and
    /// updating `state` (one `[z0, z1]` per section). Allocation-free.
    ///
    /// Panics if `state.len()` differs from the number of sections.
    pub fn filter_in_place(&self, x: &mut [f64], state: &mut [[f64; 2]]) {
        assert_eq!(state.len(), self.sos.len(), "one state per section");
        for v in x.iter_mut() {
            let mut cur = *v;
            for (s, z) in self.sos.iter().zip(state.iter_mut()) {
                let y = s[0] * cur + z[0];
                z[0] = s[1] * cur - s[4] * y + z[1];
                z[1] = s[2] * cur - s[5] * y;
                cur = y;
            }
            *v = cur;
        }
    }

    /// scipy's default `padlen` for `sosfiltfilt`: 3(2S + 1 − min(#b2 = 0, #a2 = 0)).
    pub fn scipy_default_padlen(&self) -> usize {
        let b2_zero = self.sos.iter().filter(|s| s[2] == 0.0).count();
        let a2_zero = self.sos.iter().filter(|s| s[5] == 0.0).count();
        3 * (2 * self.sos.len() + 1 - b2_zero.min(a2_zero))
    }
}

/// Index of the pole nearest the unit circle, argmin |1 − |p|| (first on ties, as numpy).
fn worst_pole(poles: &[Complex64]) -> usize {
    argmin(poles.iter().map(|p| (1.0 - p.norm()).abs()))
}

/// Index of the (real) zero nearest `p`.
fn nearest_zero(zeros: &[f64], p: Complex64) -> usize {
    argmin(zeros.iter().map(|&z| (Complex64::new(z, 0.0) - p).norm()))
}

fn argmin(values: impl Iterator<Item = f64>) -> usize {
    let mut best = (0, f64::INFINITY);
    for (i, v) in values.enumerate() {
        if v < best.1 {
            best = (i, v);
        }
    }
    best.0
}

/// Length of the odd-reflection padding at each end of a zero-phase pass.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Padding {
    /// `scipy.signal.sosfiltfilt`'s default padlen (for bit-level comparisons with scipy).
    Scipy,
    /// At least `k` time constants of the slowest pole, and never less than scipy's default:
    /// p = max(scipy, ⌈kτ⌉). analysis.md §1.1 asks k ≥ 3.
    TimeConstants(f64),
    /// Exactly this many samples (scipy's `padlen=`).
    Samples(usize),
}

impl Default for Padding {
    /// Three time constants (analysis.md §1.1): scipy's 3(2S+1) samples are only about one time
    /// constant for f_c ≪ f_s (15 samples against τ ≈ 14 samples at order 4, 30 Hz, 1 kHz), so
    /// the start-up of the backward pass would still be visible at the record's ends.
    fn default() -> Self {
        Padding::TimeConstants(3.0)
    }
}

/// Zero-phase (forward–backward) low-pass, `scipy.signal.sosfiltfilt` with odd padding.
///
/// Holds the work buffers, so repeated calls on records of similar length do not allocate.
#[derive(Debug, Clone)]
pub struct ZeroPhase {
    filter: ButterworthLowpass,
    padding: Padding,
    steady: Vec<[f64; 2]>,
    state: Vec<[f64; 2]>,
    work: Vec<f64>,
}

impl ZeroPhase {
    /// Forward–backward filtering with `filter` and the given padding.
    pub fn new(filter: ButterworthLowpass, padding: Padding) -> Self {
        let steady = filter.steady_state();
        let state = steady.clone();
        Self {
            filter,
            padding,
            steady,
            state,
            work: Vec::new(),
        }
    }

    /// Order-4 Butterworth at `cutoff_hz` with three time constants of padding: the analysis.md
    /// §1.1 acceleration filter.
    pub fn acceleration_lowpass(cutoff_hz: f64, fs_hz: f64) -> Result<Self> {
        Ok(Self::new(
            ButterworthLowpass::design(4, cutoff_hz, fs_hz)?,
            Padding::default(),
        ))
    }

    /// The filter.
    pub fn filter(&self) -> &ButterworthLowpass {
        &self.filter
    }

    /// The padding rule.
    pub fn padding(&self) -> Padding {
        self.padding
    }

    /// Padding length p in samples at each end (before checking it against a record length).
    pub fn pad_len(&self) -> usize {
        let scipy = self.filter.scipy_default_padlen();
        match self.padding {
            Padding::Scipy => scipy,
            Padding::TimeConstants(k) => {
                scipy.max((k * self.filter.time_constant_samples()).ceil() as usize)
            }
            Padding::Samples(p) => p,
        }
    }

    /// Filters `x` in place (scipy `sosfiltfilt`, module docs).
    ///
    /// Errors: a non-finite sample (naming its index), or a record no longer than the padding
    /// (scipy's rule n > p; p = 0 is allowed for n ≥ 1).
    pub fn apply(&mut self, x: &mut [f64]) -> Result<()> {
        let n = x.len();
        let p = self.pad_len();
        if n == 0 || n <= p {
            return Err(Error::invalid(
                "record length",
                n,
                format!(
                    "zero-phase filtering at {} Hz (order {}) pads {p} samples at each end: give \
                     more than {p} samples or a shorter padding",
                    self.filter.cutoff_hz, self.filter.order
                ),
            ));
        }
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            return Err(Error::invalid(
                format!("record sample {i}"),
                x[i],
                "zero-phase filtering needs finite samples",
            ));
        }
        // Odd extension: [2x0 − x[p..1], x, 2x_{n−1} − x[n−2..n−2−p]].
        self.work.clear();
        self.work.reserve(n + 2 * p);
        let (first, last) = (x[0], x[n - 1]);
        self.work.extend((1..=p).rev().map(|j| 2.0 * first - x[j]));
        self.work.extend_from_slice(x);
        self.work.extend((1..=p).map(|j| 2.0 * last - x[n - 1 - j]));
        self.pass();
        self.work.reverse();
        self.pass();
        self.work.reverse();
        x.copy_from_slice(&self.work[p..p + n]);
        Ok(())
    }

    /// Filters `x` into `out` (same length); see [`ZeroPhase::apply`].
    pub fn apply_to(&mut self, x: &[f64], out: &mut [f64]) -> Result<()> {
        assert_eq!(x.len(), out.len(), "output length equals input length");
        out.copy_from_slice(x);
        self.apply(out)
    }

    /// One forward pass over the work buffer from the steady state of its first sample.
    fn pass(&mut self) {
        let x0 = self.work[0];
        for (z, s) in self.state.iter_mut().zip(&self.steady) {
            *z = [s[0] * x0, s[1] * x0];
        }
        self.filter.filter_in_place(&mut self.work, &mut self.state);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use std::f64::consts::PI;

    /// |H|² of the prewarped analog prototype: 1/(1 + (tan(ω/2)/tan(ω_c/2))^{2N}).
    fn prewarped_analog_magnitude(f: f64, fc: f64, fs: f64, n: usize) -> f64 {
        let r = (PI * f / fs).tan() / (PI * fc / fs).tan();
        1.0 / (1.0 + r.powi(2 * n as i32)).sqrt()
    }

    #[test]
    fn closed_form_magnitude_dc_cutoff_nyquist() {
        for n in 1..=8 {
            for (fc, fs) in [(30.0, 981.0), (2.0, 1000.0), (400.0, 1000.0), (45.0, 100.0)] {
                let f = ButterworthLowpass::design(n, fc, fs).unwrap();
                assert_eq!(f.sos().len(), n.div_ceil(2));
                // Rounding of narrow high-order designs: scipy's own DC gain is off by 4e-13 at
                // order 8, 2 Hz / 1 kHz.
                assert_relative_eq!(f.response(0.0).re, 1.0, epsilon = 1e-10);
                assert!(f.response(0.0).im.abs() < 1e-10);
                assert_relative_eq!(f.response(fc).norm(), 0.5f64.sqrt(), epsilon = 1e-10);
                assert!(f.response(fs / 2.0).norm() < 1e-12, "zero at Nyquist");
                for k in 1..50 {
                    let fk = k as f64 * fs / 100.0 * 0.999;
                    let exact = prewarped_analog_magnitude(fk, fc, fs, n);
                    let got = f.response(fk).norm();
                    assert!(
                        (got - exact).abs() < 1e-9 * exact + 1e-12,
                        "N={n} fc={fc} fs={fs} f={fk}: {got} vs {exact}"
                    );
                }
            }
        }
    }

    #[test]
    fn steady_state_is_the_step_response_limit() {
        let f = ButterworthLowpass::design(5, 30.0, 1000.0).unwrap();
        let mut state = f.steady_state();
        let mut x = vec![1.0; 200];
        f.filter_in_place(&mut x, &mut state);
        for v in x {
            assert_relative_eq!(v, 1.0, epsilon = 1e-13);
        }
        for (z, s) in state.iter().zip(f.steady_state()) {
            assert_relative_eq!(z[0], s[0], epsilon = 1e-13);
            assert_relative_eq!(z[1], s[1], epsilon = 1e-13);
        }
    }

    /// A sinusoid far below f_c passes with gain |H|² (zero phase: no delay); one far above is
    /// removed to |H|² of its amplitude. Compared in the middle, away from the ends.
    #[test]
    fn zero_phase_sinusoids_below_and_above_cutoff() {
        let (fs, fc, n) = (1000.0, 30.0, 4000);
        for (f0, padding) in [
            (3.0, Padding::Scipy),
            (3.0, Padding::default()),
            (200.0, Padding::default()),
        ] {
            let mut zp = ZeroPhase::new(ButterworthLowpass::design(4, fc, fs).unwrap(), padding);
            let g = zp.filter().response(f0).norm_sqr();
            let x: Vec<f64> = (0..n)
                .map(|i| (2.0 * PI * f0 * i as f64 / fs + 0.3).sin())
                .collect();
            let mut y = x.clone();
            zp.apply(&mut y).unwrap();
            for i in 1000..3000 {
                assert!(
                    (y[i] - g * x[i]).abs() < 1e-6,
                    "f0={f0} i={i}: {} vs {}",
                    y[i],
                    g * x[i]
                );
            }
        }
    }

    /// A constant passes exactly (its odd extension is itself and the filter starts in its
    /// steady state). A ramp is passed up to an end transient (the start-up is that of a step,
    /// not of a ramp) that decays over the padding: scipy's 15 samples leave about 1 % of the
    /// ramp's step, three time constants (42 samples) a quarter of that, eight 1.5e-5.
    #[test]
    fn constants_pass_and_longer_padding_shrinks_the_end_transient() {
        let f = ButterworthLowpass::design(4, 30.0, 1000.0).unwrap();
        let mut c = vec![-3.5; 300];
        ZeroPhase::new(f.clone(), Padding::default())
            .apply(&mut c)
            .unwrap();
        assert!(c.iter().all(|v| (v + 3.5).abs() < 1e-12));
        let x: Vec<f64> = (0..500).map(|i| 2.0 - 0.01 * i as f64).collect();
        let end_error = |padding| {
            let mut y = vec![0.0; x.len()];
            ZeroPhase::new(f.clone(), padding)
                .apply_to(&x, &mut y)
                .unwrap();
            x.iter()
                .zip(&y)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max)
        };
        let (scipy, three, eight) = (
            end_error(Padding::Scipy),
            end_error(Padding::default()),
            end_error(Padding::TimeConstants(8.0)),
        );
        assert!(
            scipy > 3.0 * three && three > 10.0 * eight,
            "{scipy} {three} {eight}"
        );
        assert!(eight < 1e-4, "{eight}");
    }

    #[test]
    fn default_cutoffs() {
        // f3 governs the bundled spans, 1.5 f1 a stiff short span, 30 Hz a flexible long one.
        for ((f1, f3), want) in [
            ((7.135, 64.12), 64.12),
            ((45.0, 60.0), 67.5),
            ((15.0, 20.0), 30.0),
        ] {
            assert_eq!(deck_cutoff_hz(f1, f3).to_bits(), f64::to_bits(want));
        }
    }

    #[test]
    fn padding_lengths() {
        let f = ButterworthLowpass::design(4, 30.0, 1000.0).unwrap();
        assert_eq!(f.scipy_default_padlen(), 15);
        let tau = f.time_constant_samples();
        // Slowest analog pole Ω_c sin(π/8): τ ≈ f_s/(2π f_c sin(π/8)) = 13.86 samples.
        assert_relative_eq!(
            tau,
            1000.0 / (2.0 * PI * 30.0 * (PI / 8.0).sin()),
            max_relative = 0.02
        );
        let zp = ZeroPhase::new(f.clone(), Padding::default());
        assert_eq!(zp.pad_len(), (3.0 * tau).ceil() as usize);
        assert_eq!(ZeroPhase::new(f.clone(), Padding::Scipy).pad_len(), 15);
        assert_eq!(ZeroPhase::new(f, Padding::Samples(7)).pad_len(), 7);
        let odd = ButterworthLowpass::design(3, 30.0, 1000.0).unwrap();
        assert_eq!(odd.scipy_default_padlen(), 12);
    }

    #[test]
    fn bad_inputs_are_refused_with_the_allowed_range() {
        for (n, fc, fs) in [
            (0, 30.0, 1000.0),
            (21, 30.0, 1000.0),
            (4, 0.0, 1000.0),
            (4, 500.0, 1000.0),
            (4, f64::NAN, 1000.0),
            (4, 30.0, f64::INFINITY),
        ] {
            let e = ButterworthLowpass::design(n, fc, fs)
                .unwrap_err()
                .to_string();
            assert!(e.contains("invalid"), "{e}");
        }
        let mut zp = ZeroPhase::acceleration_lowpass(30.0, 1000.0).unwrap();
        let e = zp.apply(&mut [1.0; 40]).unwrap_err().to_string();
        assert!(e.contains("record length = 40") && e.contains("42"), "{e}");
        let mut x = vec![0.0; 100];
        x[17] = f64::NAN;
        let e = zp.apply(&mut x).unwrap_err().to_string();
        assert!(e.contains("record sample 17"), "{e}");
    }
}
