//! Output correlations of a multichannel record by FFT (methods.md §1 step 1):
//! R_i = (1/(N − i)) Σ_{k=0}^{N−1−i} y_{k+i} y_kᵀ, from the circular cross-correlations of the
//! channels zero-padded to M ≥ 2N (no wrap-around for |i| < N), O(l² N log N).

use nalgebra::DMatrix;
use rayon::prelude::*;
use realfft::RealFftPlanner;
use realfft::num_complex::Complex64;

use crate::numerics::next_5_smooth;

/// Lagged product sums Σ_{k=0}^{N−1−i} y_{k+i} y_kᵀ for i = 0 … n_lags − 1 (l × l each, element
/// (a, b) = Σ y_a[k+i] y_b[k]) of channels `y` (each of length N ≥ n_lags).
pub fn lagged_sums(y: &[&[f64]], n_lags: usize) -> Vec<DMatrix<f64>> {
    let l = y.len();
    let n = y[0].len();
    let m = next_5_smooth(2 * n);
    let mut planner = RealFftPlanner::<f64>::new();
    let fwd = planner.plan_fft_forward(m);
    let inv = planner.plan_fft_inverse(m);
    let spectra: Vec<Vec<Complex64>> = y
        .par_iter()
        .map(|x| {
            let mut buf = vec![0.0; m];
            buf[..n].copy_from_slice(x);
            let mut out = fwd.make_output_vec();
            fwd.process(&mut buf, &mut out)
                .expect("lengths from the plan");
            out
        })
        .collect();
    let pairs: Vec<(usize, usize)> = (0..l).flat_map(|a| (a..l).map(move |b| (a, b))).collect();
    // r_ab[i] = Σ_k y_a[k+i] y_b[k] = IDFT(Y_a conj(Y_b))[i]; r_ab[M − i] = r_ba[i].
    let lags: Vec<(Vec<f64>, Vec<f64>)> = pairs
        .par_iter()
        .map(|&(a, b)| {
            let mut prod: Vec<Complex64> = spectra[a]
                .iter()
                .zip(&spectra[b])
                .map(|(p, q)| p * q.conj() / m as f64)
                .collect();
            // the DC and Nyquist bins of a real signal's product are real
            prod[0].im = 0.0;
            if m.is_multiple_of(2) {
                prod[m / 2].im = 0.0;
            }
            let mut r = vec![0.0; m];
            inv.process(&mut prod, &mut r)
                .expect("lengths from the plan");
            let ab = r[..n_lags].to_vec();
            let ba = (0..n_lags).map(|i| r[(m - i) % m]).collect();
            (ab, ba)
        })
        .collect();
    let mut sums = vec![DMatrix::<f64>::zeros(l, l); n_lags];
    for (&(a, b), (ab, ba)) in pairs.iter().zip(&lags) {
        for (i, s) in sums.iter_mut().enumerate() {
            s[(a, b)] = ab[i];
            s[(b, a)] = ba[i];
        }
    }
    sums
}

/// Unbiased correlations R_i = sums_i/(N − i) (methods.md §1 step 1).
pub fn correlations(y: &[&[f64]], n_lags: usize) -> Vec<DMatrix<f64>> {
    let n = y[0].len();
    lagged_sums(y, n_lags)
        .into_iter()
        .enumerate()
        .map(|(i, s)| s / (n - i) as f64)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fft_correlations_equal_the_direct_sums() {
        let y: Vec<Vec<f64>> = (0..3)
            .map(|c| {
                (0..101)
                    .map(|k| ((k * (c + 2)) as f64 * 0.37).sin() + 0.1 * c as f64)
                    .collect()
            })
            .collect();
        let ch: Vec<&[f64]> = y.iter().map(Vec::as_slice).collect();
        let r = correlations(&ch, 12);
        for (i, ri) in r.iter().enumerate() {
            for a in 0..3 {
                for b in 0..3 {
                    let direct: f64 =
                        (0..101 - i).map(|k| y[a][k + i] * y[b][k]).sum::<f64>() / (101 - i) as f64;
                    assert!((ri[(a, b)] - direct).abs() < 1e-12, "lag {i} ({a},{b})");
                }
            }
        }
    }
}
