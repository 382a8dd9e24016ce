//! Extreme-value fits of per-realisation maxima (analysis.md §10).
//!
//! GEV: F(x) = exp{−[1 + ξ(x − μ)/σ]^{−1/ξ}} (ξ → 0: Gumbel exp(−e^{−(x−μ)/σ})); ξ here is the
//! shape of Coles (2001); scipy's `genextreme` uses c = −ξ. Maximum likelihood by Nelder–Mead
//! from Gumbel moments; profile-likelihood confidence intervals
//! {θ : 2(ℓ̂ − ℓ_p(θ)) ≤ χ²_{1;1−α}} for the exceedance probability of a level.

use statrs::distribution::{ChiSquared, ContinuousCDF};

use crate::error::{Error, Result};
use crate::numerics::optimize::{brent_root, nelder_mead};

/// Fewest maxima for which a fit is made (otherwise report empirical statistics only).
pub const MIN_FIT_SAMPLES: usize = 30;
const EULER_GAMMA: f64 = 0.577_215_664_901_532_9;

/// GEV parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gev {
    /// Location μ.
    pub mu: f64,
    /// Scale σ > 0.
    pub sigma: f64,
    /// Shape ξ (0 = Gumbel).
    pub xi: f64,
}

impl Gev {
    /// P(M > x) = 1 − F(x).
    pub fn exceedance(&self, x: f64) -> f64 {
        let z = (x - self.mu) / self.sigma;
        if self.xi.abs() < 1e-9 {
            return -(-(-z).exp()).exp_m1();
        }
        let t = 1.0 + self.xi * z;
        if t <= 0.0 {
            return if self.xi > 0.0 { 1.0 } else { 0.0 };
        }
        -(-t.powf(-1.0 / self.xi)).exp_m1()
    }

    /// The level exceeded with probability p: x_p = μ + (σ/ξ)[(−ln(1 − p))^{−ξ} − 1].
    pub fn return_level(&self, p: f64) -> f64 {
        let y = -(-p).ln_1p();
        if self.xi.abs() < 1e-9 {
            self.mu - self.sigma * y.ln()
        } else {
            self.mu + self.sigma / self.xi * (y.powf(-self.xi) - 1.0)
        }
    }

    /// Log-likelihood of `x` (−∞ outside the support).
    pub fn log_likelihood(&self, x: &[f64]) -> f64 {
        if self.sigma.is_nan() || self.sigma <= 0.0 {
            return f64::NEG_INFINITY;
        }
        let n = x.len() as f64;
        if self.xi.abs() < 1e-6 {
            let s: f64 = x
                .iter()
                .map(|&v| (v - self.mu) / self.sigma)
                .map(|z| z + (-z).exp())
                .sum();
            return -n * self.sigma.ln() - s;
        }
        // t^(−1/ξ) as exp(−ln t/ξ): one ln and one exp per maximum (a powf costs both again)
        let inv_xi = 1.0 / self.xi;
        let mut acc = -n * self.sigma.ln();
        for &v in x {
            let t = 1.0 + self.xi * (v - self.mu) / self.sigma;
            if t <= 0.0 {
                return f64::NEG_INFINITY;
            }
            let ln_t = t.ln();
            acc -= (1.0 + inv_xi) * ln_t + (-ln_t * inv_xi).exp();
        }
        acc
    }
}

/// Fit results.
#[derive(Debug, Clone, PartialEq)]
pub struct ExtremeFit {
    /// Maximum-likelihood GEV.
    pub gev: Gev,
    /// Its log-likelihood.
    pub gev_log_likelihood: f64,
    /// Maximum-likelihood Gumbel (ξ = 0).
    pub gumbel: Gev,
    /// Its log-likelihood.
    pub gumbel_log_likelihood: f64,
    /// The maxima (sorted ascending).
    data: Vec<f64>,
}

fn mle(x: &[f64], start: Gev, fixed_xi: Option<f64>) -> (Gev, f64) {
    let build = |p: &[f64]| Gev {
        mu: p[0],
        sigma: p[1].exp(),
        xi: fixed_xi.unwrap_or_else(|| p[2]),
    };
    let nll = |p: &[f64]| {
        let l = build(p).log_likelihood(x);
        if l.is_finite() { -l } else { f64::INFINITY }
    };
    let mut p0 = vec![start.mu, start.sigma.ln()];
    let mut step = vec![0.2 * start.sigma, 0.2];
    if fixed_xi.is_none() {
        p0.push(start.xi);
        step.push(0.1);
    }
    // two restarts guard against a collapsed simplex
    let (mut best, mut v) = nelder_mead(nll, &p0, &step, 1e-12, 4000);
    for _ in 0..2 {
        let (b, w) = nelder_mead(nll, &best, &step, 1e-12, 4000);
        if w >= v - 1e-12 {
            break;
        }
        (best, v) = (b, w);
    }
    (build(&best), -v)
}

impl ExtremeFit {
    /// Fits GEV and Gumbel to the maxima (n ≥ 30, finite, not all equal).
    pub fn fit(maxima: &[f64]) -> Result<Self> {
        if maxima.len() < MIN_FIT_SAMPLES {
            return Err(Error::invalid(
                "number of maxima",
                maxima.len(),
                format!("an extreme-value fit needs at least {MIN_FIT_SAMPLES}"),
            ));
        }
        if maxima.iter().any(|v| !v.is_finite()) {
            return Err(Error::Numerical(
                "non-finite maximum in extreme-value fit".into(),
            ));
        }
        let n = maxima.len() as f64;
        let mean = maxima.iter().sum::<f64>() / n;
        let sd = (maxima.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
        if sd.is_nan() || sd <= 0.0 {
            return Err(Error::Numerical(
                "all maxima are equal; no extreme-value fit".into(),
            ));
        }
        let sigma0 = sd * 6f64.sqrt() / std::f64::consts::PI;
        let start = Gev {
            mu: mean - EULER_GAMMA * sigma0,
            sigma: sigma0,
            xi: 0.0,
        };
        let (gumbel, lg) = mle(maxima, start, Some(0.0));
        let (mut gev, mut lv) = mle(maxima, Gev { xi: 1e-3, ..gumbel }, None);
        if lv < lg {
            (gev, lv) = (gumbel, lg);
        }
        let mut data = maxima.to_vec();
        data.sort_by(f64::total_cmp);
        Ok(Self {
            gev,
            gev_log_likelihood: lv,
            gumbel,
            gumbel_log_likelihood: lg,
            data,
        })
    }

    /// Likelihood-ratio statistic 2(ℓ_GEV − ℓ_Gumbel), to compare with χ²₁.
    pub fn lr_statistic(&self) -> f64 {
        2.0 * (self.gev_log_likelihood - self.gumbel_log_likelihood).max(0.0)
    }

    /// Profile log-likelihood of the exceedance probability p of `level`: μ is expressed by
    /// μ = b − (σ/ξ)[(−ln(1 − p))^{−ξ} − 1] and ℓ maximised over (σ, ξ).
    pub fn profile_exceedance(&self, level: f64, p: f64) -> f64 {
        let y = -(-p).ln_1p();
        let build = |q: &[f64]| {
            let (sigma, xi) = (q[0].exp(), q[1]);
            let mu = if xi.abs() < 1e-9 {
                level + sigma * y.ln()
            } else {
                level - sigma / xi * (y.powf(-xi) - 1.0)
            };
            Gev { mu, sigma, xi }
        };
        let nll = |q: &[f64]| {
            let l = build(q).log_likelihood(&self.data);
            if l.is_finite() { -l } else { f64::INFINITY }
        };
        let (best, v) = nelder_mead(
            nll,
            &[self.gev.sigma.ln(), self.gev.xi],
            &[0.2, 0.1],
            1e-12,
            4000,
        );
        let (_, v2) = nelder_mead(nll, &best, &[0.05, 0.05], 1e-12, 4000);
        -v.min(v2)
    }

    /// Profile-likelihood interval of P(M > level) at `confidence_level`; ends found by
    /// bracketing and Brent on 2(ℓ̂ − ℓ_p(p)) = χ²_{1;1−α}. The point estimate is the GEV's.
    pub fn exceedance_interval(&self, level: f64, confidence_level: f64) -> (f64, f64, f64) {
        let p_hat = self.gev.exceedance(level).clamp(1e-12, 1.0 - 1e-12);
        let crit = ChiSquared::new(1.0)
            .expect("1 dof")
            .inverse_cdf(confidence_level);
        let g = |p: f64| 2.0 * (self.gev_log_likelihood - self.profile_exceedance(level, p)) - crit;
        // search in logit space from the estimate outwards
        let logit = |p: f64| (p / (1.0 - p)).ln();
        let inv = |u: f64| 1.0 / (1.0 + (-u).exp());
        let u_hat = logit(p_hat);
        let end = |dir: f64| -> f64 {
            let mut step = 0.25;
            let mut u = u_hat;
            for _ in 0..60 {
                let next = u + dir * step;
                if g(inv(next)) > 0.0 {
                    return brent_root(|v| g(inv(v)), u, next, 1e-9, 100).map_or(inv(next), inv);
                }
                u = next;
                step *= 1.6;
                if inv(u) <= 1e-12 || inv(u) >= 1.0 - 1e-12 {
                    break;
                }
            }
            inv(u)
        };
        (p_hat, end(-1.0), end(1.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::realization_rng;
    use rand::RngExt;

    fn sample(g: &Gev, n: usize, seed: u64, i: u64) -> Vec<f64> {
        let mut rng = realization_rng(seed, i).unwrap();
        (0..n)
            .map(|_| g.return_level(rng.random::<f64>().max(1e-300)))
            .collect()
    }

    #[test]
    fn exceedance_and_return_level_are_inverse() {
        for xi in [-0.2, 0.0, 0.15] {
            let g = Gev {
                mu: 3.0,
                sigma: 0.4,
                xi,
            };
            for p in [0.5, 0.1, 0.01] {
                assert!((g.exceedance(g.return_level(p)) - p).abs() < 1e-12);
            }
        }
    }

    /// MLE recovers known parameters: over R = 20 samples of n = 2000 the mean estimate of each
    /// parameter is within 3 standard errors (from the spread of the estimates) of the truth.
    #[test]
    fn mle_recovers_parameters() {
        let truth = Gev {
            mu: 3.1,
            sigma: 0.42,
            xi: -0.1,
        };
        let fits: Vec<ExtremeFit> = (0..20)
            .map(|i| ExtremeFit::fit(&sample(&truth, 2000, 3, i)).unwrap())
            .collect();
        let r = fits.len() as f64;
        for (name, get, t) in [
            ("mu", (|g: &Gev| g.mu) as fn(&Gev) -> f64, truth.mu),
            ("sigma", |g: &Gev| g.sigma, truth.sigma),
            ("xi", |g: &Gev| g.xi, truth.xi),
        ] {
            let v: Vec<f64> = fits.iter().map(|f| get(&f.gev)).collect();
            let m = v.iter().sum::<f64>() / r;
            let sd = (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (r - 1.0)).sqrt();
            assert!(
                (m - t).abs() < 3.0 * sd / r.sqrt(),
                "{name}: {m} vs {t} ± {}",
                sd / r.sqrt()
            );
        }
        assert!(
            fits.iter()
                .all(|f| f.gev_log_likelihood >= f.gumbel_log_likelihood)
        );
        assert!(
            fits[0].lr_statistic() > 3.84,
            "ξ = −0.1 with n = 2000 is clearly not Gumbel"
        );
    }

    /// The 95 % profile interval of P(M > b) covers the true probability in 95 % of repeated
    /// samples: 300 samples of n = 100, tolerance 3 binomial s.e. (±3.8 %).
    #[test]
    fn profile_interval_coverage() {
        let truth = Gev {
            mu: 3.0,
            sigma: 0.4,
            xi: -0.1,
        };
        let level = truth.return_level(0.1);
        let reps = 300;
        let covered = (0..reps)
            .filter(|&i| {
                let fit = ExtremeFit::fit(&sample(&truth, 100, 11, i)).unwrap();
                let (_, lo, hi) = fit.exceedance_interval(level, 0.95);
                lo <= 0.1 && 0.1 <= hi
            })
            .count();
        let c = covered as f64 / reps as f64;
        assert!(
            (c - 0.95).abs() < 3.0 * (0.95 * 0.05 / reps as f64).sqrt(),
            "coverage {c}"
        );
    }

    #[test]
    fn too_few_maxima_are_refused() {
        assert!(ExtremeFit::fit(&[1.0; 10]).is_err());
        assert!(ExtremeFit::fit(&[1.0; 40]).is_err());
    }
}
