//! Statistical oracles of analysis.md §14 on simulated processes with known spectra, with fixed
//! seeds and tolerances from the estimators' sampling error.

use maglev_stochastic::analysis::crossings::{
    count_upcrossings, cycle_maxima, rayleigh_exceedance, rice_upcrossing_rate_hz,
};
use maglev_stochastic::analysis::intervals::wilson;
use maglev_stochastic::analysis::{Average, Detrend, WelchConfig, WelchPlan, Window};
use maglev_stochastic::numerics::linear_sde::DiscreteLinearSde;
use maglev_stochastic::rng::realization_rng;
use nalgebra::{DMatrix, DVector};
use rand::RngExt;
use rand_distr::StandardNormal;
use std::f64::consts::PI;

const FN_HZ: f64 = 2.0;
const ZETA: f64 = 0.02;
const FS: f64 = 200.0;

/// Displacement of the SDOF ẍ + 2ζω_n ẋ + ω_n²x = w, S0 = 1 (two-sided per rad/s), sampled at
/// FS by the exact discretisation, started from the stationary law's scale and run 60 s in.
fn sdof_record(seed: u64, realization: u64, duration_s: f64) -> Vec<f64> {
    let wn = 2.0 * PI * FN_HZ;
    let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -wn * wn, -2.0 * ZETA * wn]);
    let q_c = DMatrix::from_row_slice(2, 2, &[0.0, 0.0, 0.0, 2.0 * PI]);
    let sde = DiscreteLinearSde::new(&a, &q_c, 1.0 / FS);
    let burn = (60.0 * FS) as usize;
    let n = (duration_s * FS) as usize;
    let mut x = Vec::with_capacity(n);
    sde.simulate(
        &DVector::zeros(2),
        burn + n,
        &mut realization_rng(seed, realization).unwrap(),
        |k, s| {
            if k >= burn {
                x.push(s[0]);
            }
        },
    );
    x
}

fn sigma2_closed() -> f64 {
    PI / (2.0 * ZETA * (2.0 * PI * FN_HZ).powi(3))
}

/// O4: 8 one-hour runs: mean variance within 3 s.e. of πS0/(2ζω_n³). O5: the counted zero
/// up-crossing rate is f_n within ±1 % over each hour, and the counted rates at μ + σ and μ + 2σ
/// agree with Rice within their Poisson-with-clumping error. O11: one maximum per cycle follows
/// Rayleigh at 1σ, 2σ, 3σ within ±0.01 over 8 h.
#[test]
fn sdof_variance_rice_and_rayleigh() {
    let hours = 8;
    let sigma = sigma2_closed().sqrt();
    let mut variances = Vec::new();
    let mut peaks = Vec::new();
    let mut counts = [Vec::new(), Vec::new()]; // up-crossings of 1σ and 2σ per hour
    for h in 0..hours {
        let x = sdof_record(99, h, 3600.0);
        let var = x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64;
        variances.push(var);
        let rate = count_upcrossings(&x, 0.0) as f64 / 3600.0;
        assert!((rate / FN_HZ - 1.0).abs() < 0.01, "hour {h}: ν0⁺ = {rate}");
        counts[0].push(count_upcrossings(&x, sigma) as f64);
        counts[1].push(count_upcrossings(&x, 2.0 * sigma) as f64);
        peaks.extend(cycle_maxima(&x, 0.0));
    }
    let r = hours as f64;
    let mean = variances.iter().sum::<f64>() / r;
    let sd = (variances.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (r - 1.0)).sqrt();
    assert!(
        (mean - sigma2_closed()).abs() < 3.0 * sd / r.sqrt(),
        "variance {mean} vs {} ± {}",
        sigma2_closed(),
        sd / r.sqrt()
    );
    // Narrow-band crossings come in clumps, so the counts' error is estimated by batch means
    // over the hourly runs (each ≫ the envelope correlation time 1/(ζω_n) = 4 s).
    for (hourly, level) in counts.iter().zip([1.0, 2.0]) {
        let rice = rice_upcrossing_rate_hz(FN_HZ, 0.0, sigma, level * sigma) * 3600.0;
        let m = hourly.iter().sum::<f64>() / r;
        let se =
            (hourly.iter().map(|c| (c - m).powi(2)).sum::<f64>() / (r - 1.0)).sqrt() / r.sqrt();
        assert!(
            (m - rice).abs() < 3.0 * se,
            "{level}σ: {m} per hour vs Rice {rice} ± {se}"
        );
    }
    let n = peaks.len() as f64;
    for level in [1.0, 2.0, 3.0] {
        let p = peaks.iter().filter(|&&a| a > level * sigma).count() as f64 / n;
        assert!(
            (p - rayleigh_exceedance(level * sigma, sigma)).abs() < 0.01,
            "{level}σ: {p}"
        );
    }
}

/// One-sided per-Hz PSD of the AR(2) process x_k = a1 x_{k−1} + a2 x_{k−2} + e_k, e ~ N(0, 1):
/// W(f) = (2/fs) / |1 − a1 e^{−iω} − a2 e^{−2iω}|², ω = 2πf/fs (exact for the sampled process).
fn ar2_psd(f: f64, a1: f64, a2: f64) -> f64 {
    let w = 2.0 * PI * f / FS;
    let re = 1.0 - a1 * w.cos() - a2 * (2.0 * w).cos();
    let im = a1 * w.sin() + a2 * (2.0 * w).sin();
    2.0 / FS / (re * re + im * im)
}

/// O10: 95 % Welch intervals with overlap-corrected ν cover the true PSD in 95 % ± 1.5 % of
/// (realisation, bin) pairs. AR(2) with a resonance at 20 Hz of pole radius 0.95 (half-power
/// width ≈ 3.2 Hz ≫ Δf = 0.39 Hz, so the window bias is far below the random error).
#[test]
fn welch_intervals_cover_the_truth() {
    let (rho, f0) = (0.95, 20.0);
    let (a1, a2) = (2.0 * rho * (2.0 * PI * f0 / FS).cos(), -rho * rho);
    let n = 40_000;
    let cfg = WelchConfig::new(
        n,
        512,
        0.5,
        None,
        Window::HannPeriodic,
        Detrend::Constant,
        Average::Mean,
    )
    .unwrap();
    let mut plan = WelchPlan::new(cfg);
    let (mut inside, mut total) = (0usize, 0usize);
    for i in 0..100 {
        let mut rng = realization_rng(5, i).unwrap();
        let (mut x1, mut x2) = (0.0, 0.0);
        for _ in 0..1000 {
            let e: f64 = rng.sample(StandardNormal);
            (x1, x2) = (a1 * x1 + a2 * x2 + e, x1);
        }
        let x: Vec<f64> = (0..n)
            .map(|_| {
                let e: f64 = rng.sample(StandardNormal);
                (x1, x2) = (a1 * x1 + a2 * x2 + e, x1);
                x1
            })
            .collect();
        let est = plan.estimate(&x, FS).unwrap();
        let (lo, hi) = est.confidence_intervals(0.95).unwrap();
        // DC and the first two bins are shaped by the per-segment detrend
        for k in 3..est.psd.len() {
            let truth = ar2_psd(est.frequency[k], a1, a2);
            inside += usize::from(lo[k] <= truth && truth <= hi[k]);
            total += 1;
        }
    }
    let coverage = inside as f64 / total as f64;
    assert!((coverage - 0.95).abs() < 0.015, "coverage {coverage}");
}

/// A Monte Carlo exceedance probability with its Wilson interval covers a known probability.
/// For n = 200 trials at p = 0.05 the exact coverage of the 95 % Wilson interval is
/// C = Σ_{k: p ∈ W(k)} Binom(k; n, p) (binomial coverage is not exactly 95 %); 2000 simulated
/// experiments must cover p with frequency C ± 3√(C(1 − C)/2000), and C must lie within 2 % of 95 %.
#[test]
fn wilson_interval_covers_known_probability() {
    use statrs::distribution::{Binomial, Discrete};
    let (n, p) = (200u64, 0.05);
    let binom = Binomial::new(p, n).unwrap();
    let exact: f64 = (0..=n)
        .filter(|&k| {
            let (lo, hi) = wilson(k, n, 0.95);
            lo <= p && p <= hi
        })
        .map(|k| binom.pmf(k))
        .sum();
    assert!((exact - 0.95).abs() < 0.02, "exact coverage {exact}");
    let mut rng = realization_rng(8, 0).unwrap();
    let experiments = 2000;
    let mut covered = 0;
    for _ in 0..experiments {
        let k = (0..n).filter(|_| rng.random::<f64>() < p).count() as u64;
        let (lo, hi) = wilson(k, n, 0.95);
        covered += usize::from(lo <= p && p <= hi);
    }
    let c = covered as f64 / experiments as f64;
    let se = (exact * (1.0 - exact) / experiments as f64).sqrt();
    assert!(
        (c - exact).abs() < 3.0 * se,
        "coverage {c} vs exact {exact} ± {se}"
    );
}

/// O13: first passage of the SDOF (f_n = 2 Hz, ζ = 0.02, q = 0.1578) over 480 blocks of 60 s.
/// The Monte Carlo P(max|x| > rσ) with its Wilson interval agrees with the spec's Monte Carlo
/// table within 3 combined standard errors, and MC ≤ Vanmarcke ≤ Poisson at every r.
#[test]
fn first_passage_of_sdof_blocks() {
    use maglev_stochastic::analysis::ensemble::WindowStats;
    use maglev_stochastic::analysis::first_passage::{poisson_double, vanmarcke_double};
    let sigma = sigma2_closed().sqrt();
    let t: Vec<f64> = (0..(60.0 * FS) as usize).map(|k| k as f64 / FS).collect();
    let maxima: Vec<f64> = (0..480)
        .map(|b| {
            WindowStats::of(&t, &sdof_record(2027, b, 60.0))
                .unwrap()
                .absmax()
        })
        .collect();
    let q: f64 = 0.1578;
    for (r, table, table_se) in [
        (3.0, 0.544, 0.023),
        (3.5, 0.171, 0.017),
        (4.0, 0.023, 0.007),
    ] {
        let k = maxima.iter().filter(|&&m| m > r * sigma).count() as u64;
        let p = k as f64 / 480.0;
        let se = (p * (1.0 - p) / 480.0).sqrt();
        assert!(
            (p - table).abs() < 3.0 * (se * se + table_se * table_se).sqrt(),
            "r = {r}: {p} vs {table}"
        );
        let (lo, hi) = wilson(k, 480, 0.95);
        assert!(lo <= p && p <= hi);
        let vm = vanmarcke_double(FN_HZ, 60.0, r, q.powf(1.2));
        assert!(
            p <= vm + 2.0 * se && vm <= poisson_double(FN_HZ, 60.0, r),
            "r = {r}: MC {p}, Vanmarcke {vm}"
        );
    }
}

/// analysis.md §9.5: the non-stationary Poisson and Vanmarcke estimates against the exact
/// first-passage probability of a modulated Gaussian process with a moving mean,
/// x(t) = μ(t) + a(t) z(t) on [0, T], z the unit-variance displacement of an SDOF (f_n = 2 Hz,
/// ζ = 0.25) under white noise, μ(t) = M sin²(πt/T), a(t) = 1 + ½ sin²(πt/T), so that
/// σ(t) = a and σ_ẏ(t) = √(ȧ² + a²ω_n²) exactly. The exact probability is counted over 10⁵
/// paths (exact discretisation, 40 samples per period, started in the stationary law).
#[test]
fn non_stationary_first_passage_of_a_modulated_process() {
    use maglev_stochastic::analysis::first_passage::NonStationaryGaussian;
    use maglev_stochastic::numerics::linear_sde::{psd_factor, van_loan};
    use rayon::prelude::*;
    let (f_n, zeta, t_end, m_amp) = (2.0, 0.25, 10.0, 2.0);
    let wn = 2.0 * PI * f_n;
    let dt = 1.0 / (40.0 * f_n);
    let n = (t_end / dt) as usize + 1;
    // q = 4ζω³ gives Var z = q/(4ζω³) = 1 and Var ż = q/(4ζω) = ω²
    let a_mat = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -wn * wn, -2.0 * zeta * wn]);
    let q_c = DMatrix::from_row_slice(2, 2, &[0.0, 0.0, 0.0, 4.0 * zeta * wn.powi(3)]);
    let (phi, q_d) = van_loan(&a_mat, &q_c, dt);
    let l = psd_factor(&q_d);
    let s2 = |t: f64| (PI * t / t_end).sin().powi(2);
    let mean: Vec<f64> = (0..n).map(|k| m_amp * s2(k as f64 * dt)).collect();
    let amp: Vec<f64> = (0..n).map(|k| 1.0 + 0.5 * s2(k as f64 * dt)).collect();
    // ȧ = ½ (π/T) sin(2πt/T)
    let amp_rate = |t: f64| 0.5 * PI / t_end * (2.0 * PI * t / t_end).sin();
    let sigma_dot: Vec<f64> = (0..n)
        .map(|k| (amp_rate(k as f64 * dt).powi(2) + (amp[k] * wn).powi(2)).sqrt())
        .collect();
    let levels = [5.0, 5.75, 6.5];
    let paths = 100_000u64;
    let exceed: Vec<[u64; 3]> = (0..paths)
        .into_par_iter()
        .map(|p| {
            let mut rng = realization_rng(2026, p).unwrap();
            let mut z: f64 = rng.sample(StandardNormal);
            let mut zd: f64 = wn * rng.sample::<f64, _>(StandardNormal);
            let mut max = f64::MIN;
            for k in 0..n {
                max = max.max(mean[k] + amp[k] * z);
                let (e1, e2): (f64, f64) = (rng.sample(StandardNormal), rng.sample(StandardNormal));
                let nz = phi[(0, 0)] * z + phi[(0, 1)] * zd + l[(0, 0)] * e1 + l[(0, 1)] * e2;
                zd = phi[(1, 0)] * z + phi[(1, 1)] * zd + l[(1, 0)] * e1 + l[(1, 1)] * e2;
                z = nz;
            }
            levels.map(|b| u64::from(max > b))
        })
        .collect();
    let g = NonStationaryGaussian::new(dt, mean.clone(), amp.clone(), sigma_dot).unwrap();
    let delta_e = {
        // SDOF bandwidth q = √(1 − λ1²/(λ0λ2)) ≈ √(4ζ/π) for small ζ; exact enough here
        (4.0 * zeta / PI).sqrt().powf(1.2)
    };
    for (j, &b) in levels.iter().enumerate() {
        let k: u64 = exceed.iter().map(|e| e[j]).sum();
        let p_mc = k as f64 / paths as f64;
        let (lo, hi) = wilson(k, paths, 0.9973);
        let poisson = g.p_poisson_single(b, true);
        let vanmarcke = g.p_vanmarcke_single(b, true, delta_e);
        println!(
            "b = {b}: MC {p_mc:.5} [{lo:.5}, {hi:.5}], Poisson {poisson:.5}, Vanmarcke {vanmarcke:.5}"
        );
        // measured: MC 0.5138/0.1823/0.0438, Poisson 0.5120/0.1844/0.0448 — the Poisson
        // estimate with the exact non-stationary crossing rate lies inside the MC's 3σ interval
        assert!(
            lo <= poisson && poisson <= hi,
            "b = {b}: Poisson {poisson} outside [{lo}, {hi}]"
        );
        // Vanmarcke's start factor (Rayleigh envelope) is crude at low levels: checked at r ≥ 2.5
        if b > 5.5 {
            assert!(
                lo <= vanmarcke && vanmarcke <= hi,
                "b = {b}: Vanmarcke {vanmarcke} outside [{lo}, {hi}]"
            );
        }
        // the stationary estimate with the window's mean and σ misses the passage's peak by far
        let (mu_bar, sigma_bar) = (
            mean.iter().sum::<f64>() / n as f64,
            amp.iter().sum::<f64>() / n as f64,
        );
        let r = (b - mu_bar) / sigma_bar;
        let stationary = 1.0 - (-f_n * t_end * (-r * r / 2.0f64).exp()).exp();
        assert!(stationary < 0.2 * lo, "b = {b}: stationary {stationary}");
    }
}
