//! Exact discretisation of a linear SDE dX = A X dt + b dW, E[dW dWᵀ] = Q_c dt (conventions.md §4.2).
//!
//! Van Loan (1978): with C = [[−A, Q_c],[0, Aᵀ]]·Δt and e^C = [[·, G],[0, F]],
//! Φ = e^{AΔt} = Fᵀ and Q_d = ∫_0^Δt e^{As} Q_c e^{Aᵀs} ds = Φ·G. Then x_{k+1} = Φ x_k + η_k with
//! η_k ~ N(0, Q_d) has no variance bias for any Δt.

use nalgebra::{DMatrix, DVector};
use rand::Rng;
use rand::RngExt;
use rand_distr::StandardNormal;

/// Φ = e^{AΔt} and Q_d of the exact discretisation.
pub fn van_loan(a: &DMatrix<f64>, q_c: &DMatrix<f64>, dt_s: f64) -> (DMatrix<f64>, DMatrix<f64>) {
    let n = a.nrows();
    let mut c = DMatrix::zeros(2 * n, 2 * n);
    c.view_mut((0, 0), (n, n)).copy_from(&(-a * dt_s));
    c.view_mut((0, n), (n, n)).copy_from(&(q_c * dt_s));
    c.view_mut((n, n), (n, n))
        .copy_from(&(a.transpose() * dt_s));
    let e = c.exp();
    let phi = e.view((n, n), (n, n)).transpose();
    let g = e.view((0, n), (n, n)).into_owned();
    let q_d = &phi * g;
    // symmetrise against rounding
    let q_d = 0.5 * (&q_d + q_d.transpose());
    (phi, q_d)
}

/// Simulates x_{k+1} = Φ x_k + η_k with η_k ~ N(0, Q_d) from `x0`, calling `record(k, x_k)` for
/// k = 0 … n_steps − 1. Q_d is factored once by [`psd_factor`].
pub struct DiscreteLinearSde {
    phi: DMatrix<f64>,
    chol: DMatrix<f64>,
}

impl DiscreteLinearSde {
    /// From the exact discretisation of (A, Q_c) at Δt.
    pub fn new(a: &DMatrix<f64>, q_c: &DMatrix<f64>, dt_s: f64) -> Self {
        let (phi, q_d) = van_loan(a, q_c, dt_s);
        Self {
            phi,
            chol: psd_factor(&q_d),
        }
    }

    /// The transition matrix Φ.
    pub fn phi(&self) -> &DMatrix<f64> {
        &self.phi
    }

    /// Runs the chain; draws n standard normals per step in state order.
    pub fn simulate<R: Rng + ?Sized>(
        &self,
        x0: &DVector<f64>,
        n_steps: usize,
        rng: &mut R,
        mut record: impl FnMut(usize, &DVector<f64>),
    ) {
        let n = x0.len();
        let mut x = x0.clone();
        let mut z = DVector::zeros(n);
        let mut next = DVector::zeros(n);
        for k in 0..n_steps {
            record(k, &x);
            for zi in z.iter_mut() {
                *zi = rng.sample(StandardNormal);
            }
            next.gemv(1.0, &self.phi, &x, 0.0);
            next.gemv(1.0, &self.chol, &z, 1.0);
            std::mem::swap(&mut x, &mut next);
        }
    }
}

/// Lower factor L with L Lᵀ = Q of a symmetric positive semi-definite Q: Cholesky that zeroes a
/// column whose pivot is ≤ 1e-14·max diag (Q_d may be singular: noise on some states only,
/// model-curved.md §8.4).
pub fn psd_factor(q: &DMatrix<f64>) -> DMatrix<f64> {
    let n = q.nrows();
    let tol = 1e-14 * q.diagonal().max().max(0.0);
    let mut l = DMatrix::zeros(n, n);
    for j in 0..n {
        let pivot = q[(j, j)] - (0..j).map(|k| l[(j, k)] * l[(j, k)]).sum::<f64>();
        if pivot <= tol {
            continue;
        }
        let d = pivot.sqrt();
        l[(j, j)] = d;
        for i in j + 1..n {
            l[(i, j)] = (q[(i, j)] - (0..j).map(|k| l[(i, k)] * l[(j, k)]).sum::<f64>()) / d;
        }
    }
    l
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// O2/O3 for the SDOF f_n = 2 Hz, ζ = 0.02, fs = 200 Hz: the Van Loan stationary variance
    /// equals πS0/(2ζω_n³) (ratio 1 to 1e-12 via the discrete Lyapunov fixed point).
    #[test]
    fn sdof_exact_discretisation_has_no_variance_bias() {
        let (wn, zeta, dt) = (2.0 * std::f64::consts::PI * 2.0, 0.02, 1.0 / 200.0);
        let s0 = 1.0;
        let q_w = 2.0 * std::f64::consts::PI * s0;
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -wn * wn, -2.0 * zeta * wn]);
        let q_c = DMatrix::from_row_slice(2, 2, &[0.0, 0.0, 0.0, q_w]);
        let (phi, q_d) = van_loan(&a, &q_c, dt);
        // stationary P = Φ P Φᵀ + Q_d, by doubling: P = Σ Φ^k Q_d Φ^kᵀ
        let (mut ak, mut p) = (phi.clone(), q_d.clone());
        for _ in 0..40 {
            p = &p + &ak * &p * ak.transpose();
            ak = &ak * &ak;
        }
        let closed = std::f64::consts::PI * s0 / (2.0 * zeta * wn.powi(3));
        assert_relative_eq!(p[(0, 0)] / closed, 1.0, max_relative = 1e-10);
        assert_relative_eq!(
            p[(1, 1)],
            std::f64::consts::PI * s0 / (2.0 * zeta * wn),
            max_relative = 1e-10
        );
        // Φ against the closed-form damped oscillator
        let wd = wn * (1.0 - zeta * zeta).sqrt();
        let e = (-zeta * wn * dt).exp();
        assert_relative_eq!(phi[(0, 1)], e * (wd * dt).sin() / wd, max_relative = 1e-12);
    }
}
