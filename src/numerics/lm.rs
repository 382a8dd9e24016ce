//! Levenberg–Marquardt for small nonlinear least-squares problems: minimise Σ r_i(p)², r = y − m(p).
//!
//! Step: (JᵀJ + λ diag(JᵀJ)) δ = Jᵀr with J = ∂m/∂p (Marquardt 1963); a step that lowers the RSS
//! is taken and λ shrinks ×10, otherwise λ grows ×10. Buffers are allocated once per fit.

use nalgebra::{DMatrix, DVector};

/// A model m(p) fitted to observations.
pub trait Model {
    /// Number of observations N.
    fn n_obs(&self) -> usize;
    /// Writes the residuals r_i = y_i − m_i(p).
    fn residuals(&self, p: &[f64], r: &mut [f64]);
    /// Writes the Jacobian J_ij = ∂m_i/∂p_j (N × P).
    fn jacobian(&self, p: &[f64], j: &mut DMatrix<f64>);
    /// Whether p is admissible (e.g. 0 < ζ < 1); an inadmissible trial step is rejected.
    fn admissible(&self, _p: &[f64]) -> bool {
        true
    }
}

/// A converged fit.
#[derive(Debug, Clone, PartialEq)]
pub struct Fit {
    /// Parameters p̂.
    pub params: Vec<f64>,
    /// Residuals at p̂.
    pub residuals: Vec<f64>,
    /// Residual sum of squares.
    pub rss: f64,
    /// (JᵀJ)⁻¹ at p̂ (multiply by s² = RSS/(N − P) for the covariance).
    pub jtj_inverse: DMatrix<f64>,
    /// Iterations used.
    pub iterations: usize,
}

/// Minimises the RSS from `p0`; `None` if JᵀJ is singular at the solution or no convergence within
/// `max_iter` iterations (relative RSS change below 1e-12 and relative step below 1e-10).
pub fn levenberg_marquardt<M: Model>(model: &M, p0: &[f64], max_iter: usize) -> Option<Fit> {
    let (n, np) = (model.n_obs(), p0.len());
    let mut p = p0.to_vec();
    let mut trial = p.clone();
    let mut r = DVector::<f64>::zeros(n);
    let mut r_trial = DVector::<f64>::zeros(n);
    let mut j = DMatrix::<f64>::zeros(n, np);
    let mut jtj = DMatrix::<f64>::zeros(np, np);
    let mut jtr = DVector::<f64>::zeros(np);
    model.residuals(&p, r.as_mut_slice());
    let mut rss = r.norm_squared();
    let mut lambda = 1e-3;
    for it in 0..max_iter {
        model.jacobian(&p, &mut j);
        jtj.gemm_tr(1.0, &j, &j, 0.0);
        jtr.gemv_tr(1.0, &j, &r, 0.0);
        loop {
            let mut a = jtj.clone();
            for i in 0..np {
                a[(i, i)] += lambda * jtj[(i, i)].max(1e-300);
            }
            let step = a.cholesky().map(|c| c.solve(&jtr));
            if let Some(step) = step {
                for ((t, pi), d) in trial.iter_mut().zip(&p).zip(step.iter()) {
                    *t = pi + d;
                }
                if model.admissible(&trial) {
                    model.residuals(&trial, r_trial.as_mut_slice());
                    let rss_trial = r_trial.norm_squared();
                    if rss_trial.is_finite() && rss_trial <= rss {
                        let small_step = step
                            .iter()
                            .zip(&p)
                            .all(|(d, pi)| d.abs() <= 1e-10 * pi.abs().max(1e-12));
                        let small_change = rss - rss_trial <= 1e-12 * rss;
                        std::mem::swap(&mut p, &mut trial);
                        std::mem::swap(&mut r, &mut r_trial);
                        rss = rss_trial;
                        lambda = (lambda / 10.0).max(1e-12);
                        if small_step || small_change {
                            return finish(model, p, r, rss, it + 1);
                        }
                        break;
                    }
                }
            }
            lambda *= 10.0;
            if lambda > 1e12 {
                // no descent possible: p is a minimum to working precision
                return finish(model, p, r, rss, it + 1);
            }
        }
    }
    None
}

fn finish<M: Model>(
    model: &M,
    p: Vec<f64>,
    r: DVector<f64>,
    rss: f64,
    iterations: usize,
) -> Option<Fit> {
    let mut j = DMatrix::<f64>::zeros(model.n_obs(), p.len());
    model.jacobian(&p, &mut j);
    let jtj_inverse = (j.transpose() * &j).try_inverse()?;
    Some(Fit {
        params: p,
        residuals: r.as_slice().to_vec(),
        rss,
        jtj_inverse,
        iterations,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// y = a e^{b t}, exact data: the fit recovers (a, b).
    struct Exp {
        t: Vec<f64>,
        y: Vec<f64>,
    }

    impl Model for Exp {
        fn n_obs(&self) -> usize {
            self.t.len()
        }
        fn residuals(&self, p: &[f64], r: &mut [f64]) {
            for ((r, t), y) in r.iter_mut().zip(&self.t).zip(&self.y) {
                *r = y - p[0] * (p[1] * t).exp();
            }
        }
        fn jacobian(&self, p: &[f64], j: &mut DMatrix<f64>) {
            for (i, t) in self.t.iter().enumerate() {
                j[(i, 0)] = (p[1] * t).exp();
                j[(i, 1)] = p[0] * t * (p[1] * t).exp();
            }
        }
    }

    #[test]
    fn recovers_an_exponential() {
        let t: Vec<f64> = (0..50).map(|i| i as f64 * 0.1).collect();
        let y = t.iter().map(|t| 2.5 * (-0.7 * t).exp()).collect();
        let fit = levenberg_marquardt(&Exp { t, y }, &[1.0, -0.1], 200).unwrap();
        assert_relative_eq!(fit.params[0], 2.5, max_relative = 1e-9);
        assert_relative_eq!(fit.params[1], -0.7, max_relative = 1e-9);
        assert!(fit.rss < 1e-18);
    }
}
