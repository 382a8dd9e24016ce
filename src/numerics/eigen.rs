//! Eigenvalues of a general real matrix that always return: nalgebra's Francis double-shift QR
//! has no exceptional shifts and can cycle forever (e.g. on the frozen-car system of a car with
//! 16 bogies), so every attempt here is bounded, and a stalled attempt is retried on a matrix
//! with the same eigenvalues: shifted, A + σI with σ = ‖A‖∞ (nonzero diagonals make the
//! relative deflation test effective; absolute error ε‖A‖), and then also rotated,
//! Qᵀ(A + σI)Q with a fixed orthogonal Q (breaks the structure the iteration cycles on).

use nalgebra::{Complex, DMatrix};

use crate::error::{Error, Result};

/// Iteration cap per matrix dimension of one attempt.
const ITERATIONS_PER_DIM: usize = 200;

fn attempt(a: DMatrix<f64>) -> Option<Vec<Complex<f64>>> {
    let n = a.nrows();
    nalgebra::Schur::try_new(a, f64::EPSILON, ITERATIONS_PER_DIM * n.max(1))
        .map(|s| s.complex_eigenvalues().iter().copied().collect())
}

/// The complex eigenvalues of `a`, or an error naming `what` when every bounded attempt stalls.
pub fn complex_eigenvalues(a: &DMatrix<f64>, what: &str) -> Result<Vec<Complex<f64>>> {
    if let Some(v) = attempt(a.clone()) {
        return Ok(v);
    }
    let n = a.nrows();
    let sigma = (0..n)
        .map(|r| a.row(r).iter().map(|x| x.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let unshift = |v: Vec<Complex<f64>>| v.into_iter().map(|l| l - sigma).collect();
    let shifted = a + DMatrix::<f64>::identity(n, n) * sigma;
    if let Some(v) = attempt(shifted.clone()) {
        return Ok(unshift(v));
    }
    // A fixed orthogonal Q: the QR factor of a deterministic, well-conditioned pseudo-random matrix.
    let g = DMatrix::<f64>::from_fn(n, n, |r, c| ((r * 7919 + c * 104_729 + 1) as f64).sin());
    let q = (g + DMatrix::<f64>::identity(n, n) * n as f64).qr().q();
    if let Some(v) = attempt(q.transpose() * shifted * &q) {
        return Ok(unshift(v));
    }
    Err(Error::Numerical(format!(
        "{what}: the eigenvalue iteration ({n} states) did not converge"
    )))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eigenvalues_of_a_damped_oscillator_pair() {
        // ẍ + 2ζω ẋ + ω² x = 0 twice: λ = −ζω ± iω√(1 − ζ²)
        let (w, z) = (3.0, 0.1);
        let mut a = DMatrix::<f64>::zeros(4, 4);
        for k in 0..2 {
            a[(k, 2 + k)] = 1.0;
            a[(2 + k, k)] = -w * w;
            a[(2 + k, 2 + k)] = -2.0 * z * w;
        }
        let v = complex_eigenvalues(&a, "test").unwrap();
        for l in v {
            assert!(
                (l.re + z * w).abs() < 1e-12
                    && (l.im.abs() - w * (1.0 - z * z).sqrt()).abs() < 1e-12
            );
        }
    }
}
