//! The covariance-driven subspace step (methods.md §1 steps 2–4): block Toeplitz matrix of the
//! correlations, one SVD, and the poles of every model order from it.
//!
//! With T = U S Vᵀ and O_n = U_n S_n^{1/2}, A_n = O_n↑⁺ O_n↓ (↑: without the last l rows, ↓: without
//! the first l rows) is similar to X_n = U_n↑⁺ U_n↓ = S_n^{1/2} A_n S_n^{-1/2}, so the poles and
//! the mode shapes φ = C_n ψ_A = U_n[:l] ψ_X follow from X_n. One thin QR U_↑ = Q R of the
//! n_max leading columns gives every order: U_n↑ = Q_n R_nn, hence X_n = R_nn⁻¹ (QᵀU_↓)_nn.

use nalgebra::{DMatrix, DVector};
use realfft::num_complex::Complex64;

use crate::error::{Error, Result};

/// One identified pole of the state matrix A_n (methods.md §1 step 4), with Im μ > 0.
#[derive(Debug, Clone, PartialEq)]
pub struct Pole {
    /// Model order n.
    pub order: usize,
    /// f = |μ|/(2π), μ = ln(λ)/Δt, Hz.
    pub frequency_hz: f64,
    /// ζ = −Re μ/|μ|.
    pub damping_ratio: f64,
    /// Mode shape φ = C ψ at the channels, unit norm, largest component real positive
    /// (empty when not requested).
    pub shape: Vec<Complex64>,
}

/// f and ζ of a discrete-time eigenvalue λ at time step `dt`.
pub fn frequency_damping(lambda: Complex64, dt: f64) -> (f64, f64) {
    let mu = lambda.ln() / dt;
    let w = mu.norm();
    (w / (2.0 * std::f64::consts::PI), -mu.re / w)
}

/// The block Toeplitz matrix T (lI × lI): block (p, q), p, q = 1 … I, holds R_{I+p−q}
/// (methods.md §1 step 2); `r[i]` is R_i, i = 0 … 2I − 1.
pub fn block_toeplitz(r: &[DMatrix<f64>], block_rows: usize) -> DMatrix<f64> {
    let l = r[0].nrows();
    let i_b = block_rows;
    let mut t = DMatrix::<f64>::zeros(l * i_b, l * i_b);
    for p in 0..i_b {
        for q in 0..i_b {
            t.view_mut((p * l, q * l), (l, l))
                .copy_from(&r[i_b + p - q]);
        }
    }
    t
}

/// Unit norm, largest-modulus component real and positive.
pub fn normalise_shape(v: &mut [Complex64]) {
    let norm = v.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt();
    let big = v
        .iter()
        .copied()
        .max_by(|a, b| a.norm_sqr().total_cmp(&b.norm_sqr()))
        .unwrap_or_default();
    if norm > 0.0 && big.norm() > 0.0 {
        let rot = big.conj() / (big.norm() * norm);
        for z in v.iter_mut() {
            *z *= rot;
        }
    }
}

/// What is kept of the SVD of T for all orders up to n_max.
#[derive(Debug, Clone)]
pub struct Subspace {
    /// Channels l.
    pub n_channels: usize,
    /// Block rows I.
    pub block_rows: usize,
    /// Time step Δt, s.
    pub dt: f64,
    /// Largest order n_max.
    pub max_order: usize,
    /// Singular values of T (the first n_max).
    pub singular_values: Vec<f64>,
    /// U[:, :n_max] (lI × n_max).
    pub u: DMatrix<f64>,
    /// V[:, :n_max] (lI × n_max), for the bootstrap's projection.
    pub v: DMatrix<f64>,
    /// R of the thin QR of U↑[:, :n_max].
    r: DMatrix<f64>,
    /// Qᵀ U↓[:, :n_max].
    w: DMatrix<f64>,
}

impl Subspace {
    /// SVD of the Toeplitz matrix `t` of `n_channels` outputs and `block_rows` block rows,
    /// keeping orders up to `max_order` ≤ l(I − 1).
    pub fn new(
        t: DMatrix<f64>,
        n_channels: usize,
        block_rows: usize,
        max_order: usize,
        dt: f64,
    ) -> Result<Self> {
        let l = n_channels;
        if max_order > l * (block_rows - 1) {
            return Err(Error::invalid(
                "--max-order",
                max_order,
                format!(
                    "must be at most l(I − 1) = {} for {l} channels and {block_rows} block rows \
                     (raise --block-rows or lower --max-order)",
                    l * (block_rows - 1)
                ),
            ));
        }
        let svd =
            nalgebra::linalg::SVD::try_new(t, true, true, 1e-15, 10_000).ok_or_else(|| {
                Error::Numerical(
                    "SSI: the SVD of the block Toeplitz matrix did not converge".into(),
                )
            })?;
        let (u_full, vt_full) = (svd.u.expect("requested"), svd.v_t.expect("requested"));
        let u = u_full.columns(0, max_order).into_owned();
        let v = vt_full.rows(0, max_order).transpose();
        let rows = l * (block_rows - 1);
        let qr = u.rows(0, rows).into_owned().qr();
        let (q, r) = (qr.q(), qr.r());
        let w = q.transpose() * u.rows(l, rows);
        Ok(Self {
            n_channels,
            block_rows,
            dt,
            max_order,
            singular_values: svd
                .singular_values
                .iter()
                .take(max_order)
                .copied()
                .collect(),
            u,
            v,
            r,
            w,
        })
    }

    /// X_n = R_nn⁻¹ W_nn, or `None` when U_n↑ is rank deficient at this order.
    fn state_matrix(&self, n: usize) -> Option<DMatrix<f64>> {
        let r = self.r.view((0, 0), (n, n));
        let scale = r.diagonal().abs().max();
        if r.diagonal().iter().any(|d| d.abs() <= 1e-13 * scale) {
            return None;
        }
        r.solve_upper_triangular(&self.w.view((0, 0), (n, n)).into_owned())
    }

    /// The discrete eigenvalues of A_n (all of them), or empty when the order is degenerate.
    pub fn eigenvalues(&self, n: usize) -> Vec<Complex64> {
        self.state_matrix(n)
            .map(|x| x.complex_eigenvalues().iter().copied().collect())
            .unwrap_or_default()
    }

    /// Poles of order `n` with Im λ > 0 for which `keep(f, ζ)` holds, with their mode shapes.
    pub fn poles(&self, n: usize, keep: impl Fn(f64, f64) -> bool) -> Vec<Pole> {
        let Some(x) = self.state_matrix(n) else {
            return Vec::new();
        };
        let xc = x.map(|v| Complex64::new(v, 0.0));
        let Some(schur) = nalgebra::linalg::Schur::try_new(xc, 1e-15, 10_000) else {
            return Vec::new();
        };
        let (q, t) = schur.unpack();
        let c = self.u.view((0, 0), (self.n_channels, n));
        let mut out = Vec::new();
        for k in 0..n {
            let lambda = t[(k, k)];
            if lambda.im <= 0.0 {
                continue;
            }
            let (f, zeta) = frequency_damping(lambda, self.dt);
            if !keep(f, zeta) {
                continue;
            }
            // eigenvector of the triangular T by back substitution, v_k = 1
            let tiny = 1e-14 * t[(k, k)].norm().max(1e-300);
            let mut v = DVector::<Complex64>::zeros(n);
            v[k] = Complex64::new(1.0, 0.0);
            for i in (0..k).rev() {
                let s: Complex64 = (i + 1..=k).map(|j| t[(i, j)] * v[j]).sum();
                let mut d = t[(i, i)] - lambda;
                if d.norm() < tiny {
                    d = Complex64::new(tiny, 0.0);
                }
                v[i] = -s / d;
            }
            let psi = &q * v;
            let mut shape: Vec<Complex64> = (0..self.n_channels)
                .map(|a| (0..n).map(|j| psi[j] * c[(a, j)]).sum())
                .collect();
            normalise_shape(&mut shape);
            out.push(Pole {
                order: n,
                frequency_hz: f,
                damping_ratio: zeta,
                shape,
            });
        }
        out
    }
}

/// The eigenvalues of A from an arbitrary basis `o` (lI × n) of the observability subspace:
/// A = o↑⁺ o↓ by QR (used by the bootstrap, where o = T_b V_n spans the resample's subspace to
/// first order).
pub fn eigenvalues_of_basis(o: &DMatrix<f64>, n_channels: usize) -> Vec<Complex64> {
    let rows = o.nrows() - n_channels;
    let qr = o.rows(0, rows).into_owned().qr();
    let mut rhs = o.rows(n_channels, rows).into_owned();
    qr.q_tr_mul(&mut rhs);
    let n = o.ncols();
    let r = qr.r();
    r.solve_upper_triangular(&rhs.rows(0, n).into_owned())
        .map(|x| x.complex_eigenvalues().iter().copied().collect())
        .unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 3-mode system (n = 6) with l = 2 outputs: A block-diagonal rotations, C and G fixed.
    fn system() -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>, Vec<Complex64>) {
        let dt = 0.05;
        let modes: [(f64, f64); 3] = [(1.1, 0.02), (2.7, 0.03), (4.4, 0.015)];
        let mut a = DMatrix::<f64>::zeros(6, 6);
        let mut lambdas = Vec::new();
        for (m, (f, z)) in modes.iter().enumerate() {
            let w = 2.0 * std::f64::consts::PI * f;
            let mu = Complex64::new(-z * w, w * (1.0 - z * z).sqrt());
            let lam = (mu * dt).exp();
            lambdas.push(lam);
            a[(2 * m, 2 * m)] = lam.re;
            a[(2 * m, 2 * m + 1)] = -lam.im;
            a[(2 * m + 1, 2 * m)] = lam.im;
            a[(2 * m + 1, 2 * m + 1)] = lam.re;
        }
        let c = DMatrix::from_row_slice(
            2,
            6,
            &[
                1.0, 0.3, 0.7, -0.2, 0.4, 0.1, 0.5, -0.1, -0.9, 0.4, 0.8, 0.3,
            ],
        );
        let g = DMatrix::from_row_slice(
            6,
            2,
            &[
                0.6, 0.2, -0.3, 0.5, 0.9, -0.4, 0.1, 0.7, -0.5, 0.3, 0.2, 0.8,
            ],
        );
        (a, c, g, lambdas)
    }

    /// Oracle of methods.md §1: R_i = C A^{i−1} G exactly; SSI at the true order returns the
    /// eigenvalues of A to ≤ 1e-10 relative.
    #[test]
    fn exact_correlations_give_the_eigenvalues_of_a() {
        let (a, c, g, lambdas) = system();
        let block_rows = 6;
        let mut r = vec![DMatrix::<f64>::zeros(2, 2)];
        let mut ak = DMatrix::<f64>::identity(6, 6);
        for _ in 1..2 * block_rows {
            r.push(&c * &ak * &g);
            ak = &a * ak;
        }
        let t = block_toeplitz(&r, block_rows);
        let s = Subspace::new(t, 2, block_rows, 6, 0.05).unwrap();
        let eig = s.eigenvalues(6);
        assert_eq!(eig.len(), 6);
        for lam in &lambdas {
            for target in [*lam, lam.conj()] {
                let err = eig
                    .iter()
                    .map(|e| (e - target).norm() / target.norm())
                    .fold(f64::INFINITY, f64::min);
                assert!(err <= 1e-10, "{target}: {err:e}");
            }
        }
        // the poles with shapes: three, at the chosen f and ζ, the shapes ∝ C ψ
        let poles = s.poles(6, |_, _| true);
        assert_eq!(poles.len(), 3);
        let mut fz: Vec<(f64, f64)> = poles
            .iter()
            .map(|p| (p.frequency_hz, p.damping_ratio))
            .collect();
        fz.sort_by(|x, y| x.0.total_cmp(&y.0));
        for ((f, z), (fe, ze)) in fz.iter().zip([(1.1, 0.02), (2.7, 0.03), (4.4, 0.015)]) {
            assert!(
                (f / fe - 1.0).abs() < 1e-10 && (z / ze - 1.0).abs() < 1e-8,
                "{f} {z}"
            );
        }
        // a too-high order is refused, naming the flag
        let t = block_toeplitz(&r, block_rows);
        let e = Subspace::new(t, 2, block_rows, 12, 0.05).unwrap_err();
        assert!(e.to_string().contains("--max-order"), "{e}");
    }

    /// The mode shape of a pole is C times the eigenvector of A (here: mode m's columns of C).
    #[test]
    fn shapes_are_c_times_the_eigenvectors() {
        let (a, c, g, _) = system();
        let block_rows = 6;
        let mut r = vec![DMatrix::<f64>::zeros(2, 2)];
        let mut ak = DMatrix::<f64>::identity(6, 6);
        for _ in 1..2 * block_rows {
            r.push(&c * &ak * &g);
            ak = &a * ak;
        }
        let s = Subspace::new(block_toeplitz(&r, block_rows), 2, block_rows, 6, 0.05).unwrap();
        for p in s.poles(6, |_, _| true) {
            let m = [1.1, 2.7, 4.4]
                .iter()
                .position(|f| (p.frequency_hz - f).abs() < 1e-6)
                .unwrap();
            // eigenvector of the rotation block for λ with Im > 0 is (1, −i)/√2
            let mut expect: Vec<Complex64> = (0..2)
                .map(|row| {
                    Complex64::new(c[(row, 2 * m)], 0.0)
                        + Complex64::new(0.0, -1.0) * c[(row, 2 * m + 1)]
                })
                .collect();
            normalise_shape(&mut expect);
            for (x, y) in p.shape.iter().zip(&expect) {
                assert!((x - y).norm() < 1e-9, "{:?} vs {expect:?}", p.shape);
            }
        }
    }
}
