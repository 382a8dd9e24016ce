//! Oracles of methods.md §3: a linear limit state of 1000 standard normals with the known
//! P(g > β) = Φ(−β); the CoV estimate against the scatter over seeds; thread-count independence.

use super::*;
use rand::RngExt;

const D: usize = 1000;

/// A fixed direction a (its own stream), normalised: g(u) = aᵀu/‖a‖ ~ N(0, 1).
fn direction() -> Vec<f64> {
    let mut rng = crate::rng::analysis_rng(99, 0).unwrap();
    let a: Vec<f64> = (0..D).map(|_| rng.random::<f64>() - 0.3).collect();
    let norm = a.iter().map(|x| x * x).sum::<f64>().sqrt();
    a.into_iter().map(|x| x / norm).collect()
}

fn linear(a: &[f64]) -> impl Fn(&[f64]) -> Result<f64> + Sync + '_ {
    move |u: &[f64]| Ok(a.iter().zip(u).map(|(a, u)| a * u).sum())
}

fn phi_minus(beta: f64) -> f64 {
    Normal::standard().cdf(-beta)
}

/// β = 3, 4, 4.75 (p ≈ 1.3e-3 … 1.0e-6), four seeds each: the estimate lies within 3 of its own
/// CoV of the truth (on the log scale, where the estimate is close to normal); at most
/// N + (m − 1)(N − N_c) evaluations for m levels (fewer when repeated states tie at a quantile).
#[test]
fn linear_limit_state_in_1000_dimensions() {
    let a = direction();
    for beta in [3.0, 4.0, 4.75] {
        let truth = phi_minus(beta);
        for seed in 1..=4 {
            let cfg = SubsetConfig::new(1000, 0.1, seed).unwrap();
            let r = subset_simulation(D, beta, &cfg, linear(&a)).unwrap();
            // on the log scale of the (log-normal) estimate: |ln(p̂/p)| ≤ 3·√ln(1 + δ²)
            assert!(
                (r.p / truth).ln().abs() <= 3.0 * (1.0 + r.cov * r.cov).ln().sqrt(),
                "β = {beta}, seed {seed}: {} vs {truth} (CoV {})",
                r.p,
                r.cov
            );
            let m = r.levels.len() as u64;
            assert_eq!(r.evaluations, r.levels.last().unwrap().evaluations);
            assert!(r.evaluations <= 1000 + (m - 1) * 900 && r.evaluations > (m - 1) * 800);
            assert!(r.levels.last().unwrap().is_final);
            for l in &r.levels[1..] {
                let acc = l.acceptance_rate.unwrap();
                assert!(acc > 0.15 && acc < 0.8, "acceptance {acc}");
            }
            let dp = r.design_point.as_ref().unwrap();
            assert!(linear(&a)(&dp.u).unwrap() > beta);
            let mean = r.failing_mean.as_ref().unwrap();
            assert!(linear(&a)(mean).unwrap() > beta);
            assert!(r.interval.0 < r.p && r.p < r.interval.1);
        }
    }
}

/// Over 40 seeds at β = 3 with N = 500: the mean estimate is within 3 standard errors of Φ(−3),
/// and the observed CoV lies between the estimated bounds (levels uncorrelated … fully
/// correlated) widened by the 99 % χ²₃₉ interval of a sample standard deviation [0.716, 1.296].
#[test]
fn estimated_cov_matches_the_scatter_over_seeds() {
    let a = direction();
    let truth = phi_minus(3.0);
    let runs: Vec<SubsetResult> = (100..140)
        .map(|seed| {
            let cfg = SubsetConfig::new(500, 0.1, seed).unwrap();
            subset_simulation(D, 3.0, &cfg, linear(&a)).unwrap()
        })
        .collect();
    let n = runs.len() as f64;
    let mean = runs.iter().map(|r| r.p).sum::<f64>() / n;
    let sd = (runs.iter().map(|r| (r.p - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    assert!(
        (mean - truth).abs() <= 3.0 * sd / n.sqrt(),
        "{mean} vs {truth}"
    );
    let observed = sd / truth;
    let lower = runs.iter().map(|r| r.cov).sum::<f64>() / n;
    let upper = runs
        .iter()
        .map(|r| r.levels.last().unwrap().cov_upper)
        .sum::<f64>()
        / n;
    assert!(
        observed >= 0.716 * lower && observed <= 1.296 * upper,
        "observed CoV {observed}, estimated [{lower}, {upper}]"
    );
}

/// One and two worker threads give the same result, bit for bit.
#[test]
fn result_does_not_depend_on_the_thread_count() {
    let a = direction();
    let cfg = SubsetConfig::new(200, 0.1, 5).unwrap();
    let run = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| subset_simulation(D, 3.5, &cfg, linear(&a)).unwrap())
    };
    assert_eq!(run(1), run(2));
}

/// Level 0 is crude Monte Carlo over the realisation streams: with a threshold reached on level
/// 0 the estimate is #{g(u_i) > b}/N with u_i drawn from `realization_rng(seed, i)`.
#[test]
fn level_zero_is_monte_carlo_over_the_realisation_streams() {
    let a = direction();
    let cfg = SubsetConfig::new(400, 0.1, 3).unwrap();
    let r = subset_simulation(D, 0.5, &cfg, linear(&a)).unwrap();
    assert_eq!(r.levels.len(), 1);
    let k = (0..400)
        .filter(|&i| {
            let mut rng = crate::rng::realization_rng(3, i).unwrap();
            linear(&a)(&draw_normals(&mut rng, D)).unwrap() > 0.5
        })
        .count();
    assert_eq!(r.p.to_bits(), (k as f64 / 400.0).to_bits());
    assert_eq!(r.evaluations, 400);
}

/// g = +∞ (a failed passage) counts as exceeding: P(u₀ > 2.5 or u₀ > 3) = Φ(−2.5).
#[test]
fn infinite_values_count_as_failures() {
    let g = |u: &[f64]| Ok(if u[0] > 2.5 { f64::INFINITY } else { u[0] });
    let cfg = SubsetConfig::new(1000, 0.1, 8).unwrap();
    let r = subset_simulation(20, 3.0, &cfg, g).unwrap();
    let truth = phi_minus(2.5);
    let spread = (1.0 + r.cov * r.cov).ln().sqrt();
    assert!(
        (r.p / truth).ln().abs() <= 3.0 * spread,
        "{} vs {truth}",
        r.p
    );
    assert!(r.levels.last().unwrap().n_infinite > 0);
    assert!(r.design_point.unwrap().g.is_infinite());
}

/// A threshold above the supremum of g is an error, not an endless loop.
#[test]
fn unreachable_threshold_is_an_error() {
    let g = |u: &[f64]| Ok(u[0].tanh());
    let cfg = SubsetConfig::new(100, 0.1, 1).unwrap();
    let e = subset_simulation(3, 2.0, &cfg, g).unwrap_err();
    assert_eq!(e.exit_code(), 1);
}

#[test]
fn bad_settings_name_the_flag() {
    for p0 in [0.0, -0.1, 0.6, f64::NAN, 0.3] {
        let e = SubsetConfig::new(100, p0, 1).unwrap_err();
        assert_eq!(e.exit_code(), 2);
        assert!(e.to_string().contains("--p0"), "{e}");
    }
    for n in [0, 10, 105] {
        let e = SubsetConfig::new(n, 0.1, 1).unwrap_err();
        assert!(e.to_string().contains("--samples-per-level"), "{e}");
    }
    let c = SubsetConfig::new(100, 0.5, 1).unwrap();
    assert_eq!((c.chains(), c.chain_length()), (50, 2));
}

/// γ of chains that never change state is 2 Σ (1 − k/N_s) (fully correlated indicators); of
/// alternating indicators it has the closed-form lag correlations ±1.
#[test]
fn chain_gamma_closed_forms() {
    let ns = 5;
    let mut ind = vec![true; ns];
    ind.extend(vec![false; ns]);
    let want: f64 = (1..ns).map(|k| 2.0 * (1.0 - k as f64 / ns as f64)).sum();
    assert!((chain_gamma(&ind, &[ns, ns], 0.5) - want).abs() < 1e-12);
    let zero: Vec<bool> = vec![false; 2 * ns];
    assert_eq!(chain_gamma(&zero, &[ns, ns], 0.0).to_bits(), 0f64.to_bits());
    // unequal lengths: (2/N) Σ_c Σ_k (n_c − k) for constant chains
    // R(0) = 0.24; lag 1: 2 of 3 pairs both true, weight 2 + 1; lag 2: 1 of 1, weight 1
    let ind = [true, true, true, false, false];
    let want = 0.4 * (3.0 * (2.0 / 3.0 - 0.36) + (1.0 - 0.36)) / 0.24;
    assert!((chain_gamma(&ind, &[3, 2], 0.6) - want).abs() < 1e-12);
}
