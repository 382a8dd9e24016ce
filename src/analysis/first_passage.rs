//! First-passage probabilities and peak factors of a stationary Gaussian process (analysis.md §9).
//! r = b/σ (zero mean), duration T, zero up-crossing rate ν0⁺; and their non-stationary forms
//! for a passage ([`NonStationaryGaussian`], §9.5).

use crate::error::{Error, Result};

/// Poisson, single barrier x > b: P_f = 1 − exp(−ν0⁺ T e^{−r²/2}).
pub fn poisson_single(nu0_plus_hz: f64, duration_s: f64, r: f64) -> f64 {
    -(-nu0_plus_hz * duration_s * (-r * r / 2.0).exp()).exp_m1()
}

/// Poisson, symmetric double barrier |x| > b: P_f = 1 − exp(−2ν0⁺ T e^{−r²/2}).
pub fn poisson_double(nu0_plus_hz: f64, duration_s: f64, r: f64) -> f64 {
    poisson_single(2.0 * nu0_plus_hz, duration_s, r)
}

/// Vanmarcke (1975), double barrier, δ_e = q^1.2:
/// P_f = 1 − (1 − e^{−r²/2}) exp[−2ν0⁺T (1 − e^{−√(π/2) δ_e r}) / (e^{r²/2} − 1)].
pub fn vanmarcke_double(nu0_plus_hz: f64, duration_s: f64, r: f64, delta_e: f64) -> f64 {
    let a = (-r * r / 2.0).exp();
    let clump = 1.0 - (-(std::f64::consts::PI / 2.0).sqrt() * delta_e * r).exp();
    1.0 - (1.0 - a) * (-2.0 * nu0_plus_hz * duration_s * clump / (r * r / 2.0).exp_m1()).exp()
}

/// Vanmarcke, single barrier x > b (the literature's variant of the double-barrier form, with
/// √(2π) in the clump factor and ν0⁺T; analysis.md §9.2 asks to verify it against Vanmarcke 1975):
/// P_f = 1 − (1 − e^{−r²/2}) exp[−ν0⁺T (1 − e^{−√(2π) δ_e r}) / (e^{r²/2} − 1)].
pub fn vanmarcke_single(nu0_plus_hz: f64, duration_s: f64, r: f64, delta_e: f64) -> f64 {
    let a = (-r * r / 2.0).exp();
    let clump = 1.0 - (-(2.0 * std::f64::consts::PI).sqrt() * delta_e * r).exp();
    1.0 - (1.0 - a) * (-nu0_plus_hz * duration_s * clump / (r * r / 2.0).exp_m1()).exp()
}

/// Davenport (1964) peak factor of the maximum over N = ν T cycles: (mean, standard deviation) in
/// units of σ: √(2 ln N) + 0.5772/√(2 ln N) and (π/√6)/√(2 ln N).
pub fn davenport_peak_factor(n_cycles: f64) -> (f64, f64) {
    let s = (2.0 * n_cycles.ln()).sqrt();
    (s + 0.5772 / s, std::f64::consts::PI / 6f64.sqrt() / s)
}

/// Standard normal density φ(z).
fn normal_pdf(z: f64) -> f64 {
    (-0.5 * z * z).exp() / (2.0 * std::f64::consts::PI).sqrt()
}

/// Standard normal upper tail Φ(−z) = P(Z > z).
fn normal_sf(z: f64) -> f64 {
    0.5 * statrs::function::erf::erfc(z / std::f64::consts::SQRT_2)
}

/// A Gaussian response with time-varying mean and standard deviation on a uniform time grid:
/// x(t) = μ(t) + y(t), y zero-mean Gaussian with standard deviation σ(t) and derivative standard
/// deviation σ_ẏ(t) (analysis.md §9.5). For a passage, μ, σ, σ_ẏ are ensemble statistics of
/// the realisations (or exact, from the pseudo-excitation method).
///
/// Crossings use the exact Gaussian rate of a level b by x = μ + y (Rice's formula with the
/// joint density of y and ẏ at the same instant, E[yẏ] = σσ̇):
///
///   ν⁺(b, t) = φ(r)/σ · [s φ(m/s) + m Φ(m/s)],  r = (b − μ)/σ,
///   m = μ̇ + (σ̇/σ)(b − μ) (mean of ẋ given x = b),  s² = σ_ẏ² − σ̇² (its variance),
///
/// which is ν0⁺(t) e^{−r²/2} with ν0⁺ = σ_ẏ/(2πσ) when μ and σ are constant — the form §9.5 writes.
/// μ̇ and σ̇ are central differences of the sampled μ and σ (one-sided at the ends).
#[derive(Debug, Clone, PartialEq)]
pub struct NonStationaryGaussian {
    dt_s: f64,
    mean: Vec<f64>,
    mean_rate: Vec<f64>,
    sigma: Vec<f64>,
    sigma_rate: Vec<f64>,
    sigma_dot: Vec<f64>,
}

/// Central differences of `x` sampled every `dt` (one-sided at the ends, as `numpy.gradient`).
fn gradient(x: &[f64], dt: f64) -> Vec<f64> {
    let n = x.len();
    (0..n)
        .map(|k| match k {
            _ if n < 2 => 0.0,
            0 => (x[1] - x[0]) / dt,
            k if k == n - 1 => (x[n - 1] - x[n - 2]) / dt,
            k => (x[k + 1] - x[k - 1]) / (2.0 * dt),
        })
        .collect()
}

impl NonStationaryGaussian {
    /// μ(t_k), σ(t_k) (≥ 0) and σ_ẏ(t_k) (≥ 0) at t_k = t₀ + kΔt, at least 2 samples. Where
    /// σ = 0 the response is deterministic there: no random crossings, and a mean beyond the
    /// level counts in the single-instant bound.
    pub fn new(dt_s: f64, mean: Vec<f64>, sigma: Vec<f64>, sigma_dot: Vec<f64>) -> Result<Self> {
        let n = mean.len();
        if n < 2 || sigma.len() != n || sigma_dot.len() != n {
            return Err(Error::invalid(
                "non-stationary statistics",
                format!("{n}/{}/{} samples", sigma.len(), sigma_dot.len()),
                "μ(t), σ(t) and σ_ẏ(t) need the same length, at least 2",
            ));
        }
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return Err(Error::invalid("time step", dt_s, "must be > 0 s"));
        }
        let bad = (0..n).find(|&k| {
            !(mean[k].is_finite()
                && sigma[k].is_finite()
                && sigma[k] >= 0.0
                && sigma_dot[k].is_finite()
                && sigma_dot[k] >= 0.0)
        });
        if let Some(k) = bad {
            return Err(Error::invalid(
                "non-stationary statistics",
                format!(
                    "μ = {}, σ = {}, σ_ẏ = {} at sample {k}",
                    mean[k], sigma[k], sigma_dot[k]
                ),
                "need finite μ, σ ≥ 0 and σ_ẏ ≥ 0 at every sample",
            ));
        }
        Ok(Self {
            mean_rate: gradient(&mean, dt_s),
            sigma_rate: gradient(&sigma, dt_s),
            dt_s,
            mean,
            sigma,
            sigma_dot,
        })
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.mean.len()
    }

    /// Always false (at least 2 samples).
    pub fn is_empty(&self) -> bool {
        self.mean.is_empty()
    }

    /// Zero up-crossing rate ν0⁺(t_k) = σ_ẏ/(2πσ) [Hz] of the random part.
    pub fn nu0_plus_hz(&self, k: usize) -> f64 {
        self.sigma_dot[k] / (2.0 * std::f64::consts::PI * self.sigma[k])
    }

    /// Up-crossing rate [Hz] of level `b` at sample k (exact for a Gaussian process, see the
    /// type's doc); with `upward == false`, the down-crossing rate (crossings of b from above).
    pub fn crossing_rate_hz(&self, k: usize, b: f64, upward: bool) -> f64 {
        let sign = if upward { 1.0 } else { -1.0 };
        let (sigma, d) = (self.sigma[k], sign * (b - self.mean[k]));
        if sigma <= 0.0 {
            return 0.0;
        }
        let r = d / sigma;
        let m = sign * self.mean_rate[k] + self.sigma_rate[k] / sigma * d;
        let s = (self.sigma_dot[k].powi(2) - self.sigma_rate[k].powi(2))
            .max(0.0)
            .sqrt();
        let velocity = if s > 0.0 {
            s * normal_pdf(m / s) + m * (1.0 - normal_sf(m / s))
        } else {
            m.max(0.0)
        };
        normal_pdf(r) / sigma * velocity
    }

    /// max_k P(x(t_k) beyond b): a lower bound of the first-passage probability.
    fn instant_bound(&self, b: f64, upward: bool) -> f64 {
        let sign = if upward { 1.0 } else { -1.0 };
        (0..self.len())
            .map(|k| {
                let d = sign * (b - self.mean[k]);
                match self.sigma[k] {
                    s if s > 0.0 => normal_sf(d / s),
                    _ if d < 0.0 => 1.0,
                    _ => 0.0,
                }
            })
            .fold(0.0, f64::max)
    }

    /// Trapezoid rule of f(k) over the grid.
    fn integrate(&self, f: impl Fn(usize) -> f64) -> f64 {
        let n = self.len();
        let inner: f64 = (1..n - 1).map(&f).sum();
        self.dt_s * (inner + 0.5 * (f(0) + f(n - 1)))
    }

    /// Poisson estimate (analysis.md §9.5) of P(x(t) > b for some t) (`upward`) or
    /// P(x(t) < b for some t): 1 − exp(−∫ν(b, t) dt), never below the single-instant probability
    /// max_t P(x(t) beyond b) (which it can undercut where the mean itself reaches b).
    pub fn p_poisson_single(&self, b: f64, upward: bool) -> f64 {
        let expected = self.integrate(|k| self.crossing_rate_hz(k, b, upward));
        (-(-expected).exp_m1()).max(self.instant_bound(b, upward))
    }

    /// Vanmarcke's estimate with time-varying moments (analysis.md §9.2, §9.5): hazard
    /// α(t) = ν(b, t)·(1 − e^{−√(2π) δ_e r})/(1 − e^{−r²/2}), r = distance to b in σ(t), and
    /// P = 1 − (1 − e^{−r₀²/2}) exp(−∫α dt) with r₀ at the first sample; equal to
    /// [`vanmarcke_single`] for constant statistics. A level the mean reaches (r ≤ 0) counts as
    /// exceeded. δ_e is the bandwidth factor q^1.2 of the random part. Never below the
    /// single-instant probability.
    pub fn p_vanmarcke_single(&self, b: f64, upward: bool, delta_e: f64) -> f64 {
        let sign = if upward { 1.0 } else { -1.0 };
        // distance to b in σ(t); +∞ where the response is deterministic and short of b
        let r = |k: usize| {
            let d = sign * (b - self.mean[k]);
            if self.sigma[k] > 0.0 {
                d / self.sigma[k]
            } else if d > 0.0 {
                f64::INFINITY
            } else {
                f64::NEG_INFINITY
            }
        };
        if (0..self.len()).any(|k| r(k) <= 0.0) {
            return 1.0;
        }
        let c = (2.0 * std::f64::consts::PI).sqrt() * delta_e;
        let hazard = |k: usize| {
            let rate = self.crossing_rate_hz(k, b, upward);
            if rate <= 0.0 {
                return 0.0;
            }
            let rk = r(k);
            rate * -(-c * rk).exp_m1() / -(-rk * rk / 2.0).exp_m1()
        };
        let r0 = r(0);
        let p = 1.0 - -(-r0 * r0 / 2.0).exp_m1() * (-self.integrate(hazard)).exp();
        p.max(self.instant_bound(b, upward))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// O13: f_n = 2 Hz, ζ = 0.02 (q = 0.1578), T = 60 s: Poisson 0.930/0.408/0.077 and Vanmarcke
    /// 0.601/0.183/0.034 at r = 3, 3.5, 4 (10⁻³ absolute); Vanmarcke ≤ Poisson; Davenport 3.485, 0.387.
    #[test]
    fn regression_oracle() {
        let q: f64 = 0.1578;
        for (r, p, v) in [
            (3.0, 0.930, 0.601),
            (3.5, 0.408, 0.183),
            (4.0, 0.077, 0.034),
        ] {
            let pp = poisson_double(2.0, 60.0, r);
            let vv = vanmarcke_double(2.0, 60.0, r, q.powf(1.2));
            assert!((pp - p).abs() < 1e-3, "r={r}: Poisson {pp}");
            assert!((vv - v).abs() < 1e-3, "r={r}: Vanmarcke {vv}");
            assert!(vv <= pp);
        }
        // the single barrier is crossed less often than the double one, and clumping helps it too
        for r in [3.0, 3.5, 4.0] {
            let single = vanmarcke_single(2.0, 60.0, r, q.powf(1.2));
            assert!(
                single < vanmarcke_double(2.0, 60.0, r, q.powf(1.2))
                    && single < poisson_single(2.0, 60.0, r)
            );
        }
        let (m, s) = davenport_peak_factor(2.0 * 2.0 * 60.0);
        assert!(
            (m - 3.485).abs() < 1e-3 && (s - 0.387).abs() < 1e-3,
            "{m} {s}"
        );
    }

    /// Constant μ, σ, σ_ẏ: the non-stationary forms are the stationary single-barrier ones
    /// (up to the instant bound, which is far below them here), for both directions.
    #[test]
    fn non_stationary_forms_reduce_to_stationary_ones() {
        let (n, dt, mu, sigma, sigma_dot) = (2001, 0.01, 0.3, 2.0, 25.0);
        let g = NonStationaryGaussian::new(dt, vec![mu; n], vec![sigma; n], vec![sigma_dot; n])
            .unwrap();
        let t = (n - 1) as f64 * dt;
        let nu0 = sigma_dot / (2.0 * std::f64::consts::PI * sigma);
        assert!((g.nu0_plus_hz(7) - nu0).abs() < 1e-15);
        for r in [2.0, 3.0, 4.0] {
            let rice = nu0 * (-r * r / 2.0f64).exp();
            let up = mu + r * sigma;
            let down = mu - r * sigma;
            assert!((g.crossing_rate_hz(3, up, true) - rice).abs() < 1e-14 * rice.max(1.0));
            assert!((g.crossing_rate_hz(3, down, false) - rice).abs() < 1e-14 * rice.max(1.0));
            let p = poisson_single(nu0, t, r);
            assert!((g.p_poisson_single(up, true) - p).abs() < 1e-12, "r={r}");
            assert!((g.p_poisson_single(down, false) - p).abs() < 1e-12, "r={r}");
            let v = vanmarcke_single(nu0, t, r, 0.4);
            assert!(
                (g.p_vanmarcke_single(up, true, 0.4) - v).abs() < 1e-12,
                "r={r}"
            );
            assert!(
                (g.p_vanmarcke_single(down, false, 0.4) - v).abs() < 1e-12,
                "r={r}"
            );
        }
    }

    /// A mean that moves at speed c with no random velocity (σ_ẏ = 0) crosses a level in its
    /// path at rate φ(r)/σ · c, whose time integral is the probability mass swept over:
    /// Φ(b/σ) − Φ((b − cT)/σ) for the ramp μ(t) = c t over [0, T]. And the mean reaching b gives P = 1 to
    /// Vanmarcke, never less than the instant bound to Poisson.
    #[test]
    fn moving_mean_crossings() {
        let (n, dt, c, sigma) = (20001, 1e-3, 2.0, 0.5);
        let mean: Vec<f64> = (0..n).map(|k| c * k as f64 * dt).collect();
        let g = NonStationaryGaussian::new(dt, mean, vec![sigma; n], vec![0.0; n]).unwrap();
        let b = 1.0;
        let expected = g.integrate(|k| g.crossing_rate_hz(k, b, true));
        let t_end = (n - 1) as f64 * dt;
        let swept = normal_sf(-b / sigma) - normal_sf((c * t_end - b) / sigma);
        assert!((expected - swept).abs() < 1e-6, "{expected} vs {swept}");
        assert!(
            g.crossing_rate_hz(10, b, false).abs() < f64::MIN_POSITIVE,
            "no down-crossing by a rising mean"
        );
        assert!(g.p_poisson_single(b, true) >= normal_sf((b - 40.0) / sigma) - 1e-15);
        assert!(g.p_vanmarcke_single(b, true, 0.3) > 1.0 - 1e-15);
        assert!(
            NonStationaryGaussian::new(dt, vec![0.0; 3], vec![1.0, -1.0, 1.0], vec![1.0; 3])
                .is_err()
        );
        // a deterministic stretch (σ = 0) neither crosses nor breaks the estimates
        let quiet = NonStationaryGaussian::new(
            dt,
            vec![0.0, 0.0, 0.0, 0.0],
            vec![0.0, 0.0, 1.0, 1.0],
            vec![0.0, 0.0, 10.0, 10.0],
        )
        .unwrap();
        let p = quiet.p_vanmarcke_single(3.0, true, 0.5);
        assert!(p.is_finite() && p > 0.0 && p < 0.01, "{p}");
        assert!(quiet.p_poisson_single(3.0, true) < 0.01);
    }
}
