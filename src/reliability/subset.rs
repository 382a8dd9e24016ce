//! Subset simulation for P(g(u) > b), u ~ N(0, I_d) (methods.md §3; Au & Beck 2001,
//! Probab. Eng. Mech. 16(4); conditional sampling after Papaioannou, Betz, Zwirglmaier & Straub
//! 2015, Probab. Eng. Mech. 41).
//!
//! P(F) = P(F₁) Π_j P(F_{j+1} | F_j), F_j = {g > b_j}: level 0 is crude Monte Carlo with N
//! samples; at each level the intermediate threshold b_{j+1} is the (1 − p0) quantile of the
//! level's g values (midway between the N·p0-th and the next largest), and the N·p0 samples above
//! it seed N·p0 Markov chains of N_s = 1/p0 states each (the seed is the first state) that
//! sample N(0, I) conditioned on F_{j+1}. The run stops at the first level whose quantile reaches
//! b: P̂ = p0^m · #{g > b}/N.
//!
//! **Conditional sampler**: preconditioned Crank–Nicolson, u′ = ρu + σξ, σ = √(1 − ρ²),
//! ξ ~ N(0, I), accepted if g(u′) > b_j (else the chain repeats u). The proposal leaves N(0, I)
//! invariant in any dimension, so the acceptance rate does not collapse as d grows. σ = min(1, λ)
//! is adapted within each level as in Papaioannou et al.: the chains run in batches of
//! ⌈p_a·N_c⌉ (p_a = 0.1), and after batch i, λ ← λ·exp((â_i − 0.44)/√i) with â_i the batch's
//! acceptance rate. λ starts at 0.6 and each level continues from the previous level's last λ.
//!
//! **Reproducibility** (conventions.md §6): level-0 sample i draws its d normals in order from
//! realisation stream i of the seed — so level 0 *is* realisations 0 … N − 1 of a Monte Carlo run
//! with that seed; chain c of level j ≥ 1 draws its proposals from stream 2⁶³ + j·2³² + c (the
//! analysis half, above every bootstrap task). Chains of one batch and the samples of level 0 run
//! in parallel; every reduction is in index order, so results are bit-identical for any thread
//! count.
//!
//! **Coefficient of variation** (Au & Beck 2001, eqs. 27–29): δ_j² = (1 − p_j)/(N p_j)·(1 + γ_j),
//! γ_j = 2 Σ_{k=1}^{N_s−1} (1 − k/N_s) ρ_j(k), ρ_j(k) = R_j(k)/R_j(0) the correlation of the
//! indicator 1{g > b_{j+1}} at lag k along the chains (γ_0 = 0: independent samples). Levels are
//! taken as uncorrelated, δ² = Σ δ_j²; the fully correlated bound (Σ δ_j)² is reported beside it.

use rand::SeedableRng;
use rand::rngs::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;
use statrs::distribution::{ContinuousCDF, Normal};

use crate::error::{Error, Result};
use crate::rng::{ANALYSIS_STREAM_BASE, realization_rng};

/// Target acceptance rate of the conditional sampler (Papaioannou et al. 2015).
pub const TARGET_ACCEPTANCE: f64 = 0.44;
/// Initial scale λ of the pCN step σ = min(1, λ) (Papaioannou et al. 2015).
pub const INITIAL_LAMBDA: f64 = 0.6;
/// Fraction p_a of a level's chains between two adaptations of λ.
pub const ADAPT_FRACTION: f64 = 0.1;
/// Fewer chains per level than this make the estimated chain correlation γ_j unreliable.
pub const MIN_RELIABLE_CHAINS: usize = 20;
/// Fewer samples above the final threshold than this make the last level's CoV unreliable.
pub const MIN_RELIABLE_FAILURES: usize = 10;

/// Settings of a subset simulation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SubsetConfig {
    /// Samples per level N (a multiple of 1/p0).
    pub samples_per_level: usize,
    /// Conditional probability p0 of the intermediate levels, 1/p0 an integer ≥ 2.
    pub p0: f64,
    /// Seed of the streams (conventions.md §6).
    pub seed: u64,
    /// Most conditional levels before giving up (a threshold the limit state never reaches).
    pub max_levels: usize,
    /// Confidence level of the reported interval.
    pub confidence_level: f64,
}

impl SubsetConfig {
    /// Checked settings; `max_levels` is the number of levels that reaches p0^L = 10⁻¹², the
    /// confidence level 0.95. Errors name the flags `--samples-per-level` and `--p0`.
    pub fn new(samples_per_level: usize, p0: f64, seed: u64) -> Result<Self> {
        if !(p0.is_finite() && p0 > 0.0 && p0 <= 0.5) {
            return Err(Error::invalid(
                "--p0",
                p0,
                "the conditional probability of a level must lie in (0, 0.5] (0.1 is usual)",
            ));
        }
        let ns = (1.0 / p0).round();
        if (ns * p0 - 1.0).abs() > 1e-9 {
            return Err(Error::invalid(
                "--p0",
                p0,
                "1/p0 must be an integer (the chain length): 0.5, 0.25, 0.2, 0.1, 0.05, …",
            ));
        }
        let ns = ns as usize;
        if samples_per_level < 2 * ns
            || !samples_per_level.is_multiple_of(ns)
            || samples_per_level > 1 << 32
        {
            return Err(Error::invalid(
                "--samples-per-level",
                samples_per_level,
                format!(
                    "a multiple of 1/p0 = {ns} giving at least 2 chains per level (≥ {}), at most 2^32",
                    2 * ns
                ),
            ));
        }
        Ok(Self {
            samples_per_level,
            p0,
            seed,
            max_levels: (-12.0 / p0.log10()).ceil() as usize,
            confidence_level: 0.95,
        })
    }

    /// Chain length N_s = 1/p0.
    pub fn chain_length(&self) -> usize {
        (1.0 / self.p0).round() as usize
    }

    /// Chains per conditional level N_c = N·p0.
    pub fn chains(&self) -> usize {
        self.samples_per_level / self.chain_length()
    }
}

/// The generator of chain (or level-0 sample) `chain` of level `level` (see the module doc).
pub fn chain_rng(seed: u64, level: usize, chain: usize) -> Result<ChaCha8Rng> {
    if level == 0 {
        return realization_rng(seed, chain as u64);
    }
    if level >= 1 << 31 || chain >= 1 << 32 {
        return Err(Error::invalid(
            "subset level/chain",
            format!("{level}/{chain}"),
            "levels below 2^31 and chains below 2^32",
        ));
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(ANALYSIS_STREAM_BASE + ((level as u64) << 32) + chain as u64);
    Ok(rng)
}

/// One row of the estimate: a level's threshold and conditional probability.
#[derive(Debug, Clone, PartialEq)]
pub struct LevelResult {
    /// Level j (0 = crude Monte Carlo).
    pub level: usize,
    /// Threshold the level's conditional probability refers to: b_{j+1}, or b on the last level.
    pub threshold: f64,
    /// Whether this is the last level (threshold = b).
    pub is_final: bool,
    /// P(g > threshold | level j's domain) = #{g > threshold}/N.
    pub conditional_p: f64,
    /// P(g > threshold), the product of the conditional probabilities so far.
    pub cumulative_p: f64,
    /// Chain-correlation factor γ_j (0 on level 0).
    pub gamma: f64,
    /// δ_j of this level's conditional probability.
    pub cov_level: f64,
    /// δ of the cumulative probability, levels uncorrelated: √(Σ δ_i²).
    pub cov: f64,
    /// δ of the cumulative probability, levels fully correlated: Σ δ_i.
    pub cov_upper: f64,
    /// Evaluations of g so far (passages spent).
    pub evaluations: u64,
    /// Samples of this level with g = +∞ (e.g. failed passages).
    pub n_infinite: usize,
    /// Acceptance rate of the conditional sampler on this level (`None` on level 0).
    pub acceptance_rate: Option<f64>,
    /// Mean pCN correlation ρ over the level's chains (`None` on level 0).
    pub rho_mean: Option<f64>,
    /// Markov chains the level's samples come from (0 on level 0).
    pub chains: usize,
}

/// The failing sample of highest likelihood (smallest ‖u‖) among all samples with g > b.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignPoint {
    /// The standard normals.
    pub u: Vec<f64>,
    /// g(u).
    pub g: f64,
    /// ‖u‖.
    pub norm: f64,
    /// Level it was found on.
    pub level: usize,
}

/// Result of [`subset_simulation`].
#[derive(Debug, Clone, PartialEq)]
pub struct SubsetResult {
    /// Settings.
    pub config: SubsetConfig,
    /// Dimension d.
    pub dimension: usize,
    /// Final threshold b.
    pub threshold: f64,
    /// One row per level.
    pub levels: Vec<LevelResult>,
    /// Estimate P̂(g > b).
    pub p: f64,
    /// Its coefficient of variation (levels uncorrelated).
    pub cov: f64,
    /// Interval p̂·exp(±z·√ln(1 + δ²)) at the configured confidence (log-normal estimate).
    pub interval: (f64, f64),
    /// Evaluations of g.
    pub evaluations: u64,
    /// Mean of all failing samples of the last level (the direction of the failure domain).
    pub failing_mean: Option<Vec<f64>>,
    /// Most likely failing sample.
    pub design_point: Option<DesignPoint>,
    /// Warnings about the reliability of the CoV.
    pub notes: Vec<String>,
}

/// The samples of one level: u and g(u), in chain-major order on conditional levels.
struct Level {
    u: Vec<Vec<f64>>,
    g: Vec<f64>,
}

/// What one chain produced.
struct Chain {
    u: Vec<Vec<f64>>,
    g: Vec<f64>,
    accepted: usize,
}

fn evaluate<G>(g: &G, u: &[f64]) -> Result<f64>
where
    G: Fn(&[f64]) -> Result<f64> + Sync,
{
    let v = g(u)?;
    if v.is_nan() {
        return Err(Error::Numerical(
            "the limit state returned NaN for a sample".into(),
        ));
    }
    Ok(v)
}

fn draw_normals(rng: &mut ChaCha8Rng, d: usize) -> Vec<f64> {
    (0..d).map(|_| StandardNormal.sample(rng)).collect()
}

/// γ_j of Au & Beck (2001) eq. 29 from the indicators of chains of the given lengths
/// (chain-major): γ = (2/N) Σ_c Σ_{k=1}^{n_c−1} (n_c − k) ρ(k), ρ(k) = R(k)/R(0) with
/// R(k) = Σ_c Σ_l I_{c,l} I_{c,l+k} / Σ_c (n_c − k) − p²; for N_c chains of N_s states this is
/// 2 Σ_k (1 − k/N_s) ρ(k).
fn chain_gamma(indicator: &[bool], lengths: &[usize], p: f64) -> f64 {
    let r0 = p * (1.0 - p);
    if r0 <= 0.0 {
        return 0.0;
    }
    let starts: Vec<usize> = lengths
        .iter()
        .scan(0, |s, &n| {
            let at = *s;
            *s += n;
            Some(at)
        })
        .collect();
    let longest = lengths.iter().copied().max().unwrap_or(0);
    let n: usize = lengths.iter().sum();
    (1..longest)
        .map(|k| {
            let (mut both, mut pairs, mut weight) = (0usize, 0usize, 0usize);
            for (&start, &len) in starts.iter().zip(lengths) {
                if len > k {
                    let x = &indicator[start..start + len];
                    both += (0..len - k).filter(|&l| x[l] && x[l + k]).count();
                    pairs += len - k;
                    weight += len - k;
                }
            }
            let rk = both as f64 / pairs as f64 - p * p;
            2.0 * weight as f64 / n as f64 * rk / r0
        })
        .sum()
}

/// One pCN chain from (u0, g0) conditioned on g > b_j: `ns` states including the seed.
fn run_chain<G>(
    g: &G,
    mut rng: ChaCha8Rng,
    u0: &[f64],
    g0: f64,
    b_j: f64,
    ns: usize,
    sigma: f64,
) -> Result<Chain>
where
    G: Fn(&[f64]) -> Result<f64> + Sync,
{
    let rho = (1.0 - sigma * sigma).sqrt();
    let mut chain = Chain {
        u: Vec::with_capacity(ns),
        g: Vec::with_capacity(ns),
        accepted: 0,
    };
    let (mut u, mut gu) = (u0.to_vec(), g0);
    chain.u.push(u.clone());
    chain.g.push(gu);
    for _ in 1..ns {
        let proposal: Vec<f64> = u
            .iter()
            .map(|&x| {
                let xi: f64 = StandardNormal.sample(&mut rng);
                rho * x + sigma * xi
            })
            .collect();
        let gp = evaluate(g, &proposal)?;
        if gp > b_j {
            u = proposal;
            gu = gp;
            chain.accepted += 1;
        }
        chain.u.push(u.clone());
        chain.g.push(gu);
    }
    Ok(chain)
}

/// Keeps the failing sample of smallest ‖u‖ (ties: the earlier level and index).
fn update_design_point(best: &mut Option<DesignPoint>, level: usize, lv: &Level, b: f64) {
    for (u, &gv) in lv.u.iter().zip(&lv.g) {
        if gv > b {
            let norm = u.iter().map(|x| x * x).sum::<f64>().sqrt();
            if best.as_ref().is_none_or(|d| norm < d.norm) {
                *best = Some(DesignPoint {
                    u: u.clone(),
                    g: gv,
                    norm,
                    level,
                });
            }
        }
    }
}

/// Estimates P(g(u) > `threshold`) for u ~ N(0, I_`dimension`) by subset simulation.
///
/// `g` may return +∞ (e.g. a failed passage); NaN is an error, and so is any error of `g`.
/// Errors if the level quantiles tie (g flat at the p0 quantile) or if `max_levels` conditional
/// levels do not reach the threshold.
pub fn subset_simulation<G>(
    dimension: usize,
    threshold: f64,
    config: &SubsetConfig,
    g: G,
) -> Result<SubsetResult>
where
    G: Fn(&[f64]) -> Result<f64> + Sync,
{
    if dimension == 0 {
        return Err(Error::invalid(
            "subset dimension",
            0,
            "the limit state needs at least one input",
        ));
    }
    if threshold.is_nan() {
        return Err(Error::invalid("threshold", threshold, "must be a number"));
    }
    let (n, nc) = (config.samples_per_level, config.chains());
    let seed = config.seed;
    let samples: Vec<(Vec<f64>, f64)> = (0..n)
        .into_par_iter()
        .map(|i| {
            let u = draw_normals(&mut chain_rng(seed, 0, i)?, dimension);
            let gv = evaluate(&g, &u)?;
            Ok((u, gv))
        })
        .collect::<Result<_>>()?;
    let (u, gv) = samples.into_iter().unzip();
    let mut level = Level { u, g: gv };
    let mut evaluations = n as u64;
    let (mut cum_p, mut delta2, mut delta_sum) = (1.0, 0.0, 0.0);
    let mut lambda = INITIAL_LAMBDA;
    let mut sampler: Option<(f64, f64)> = None;
    let mut rows: Vec<LevelResult> = Vec::new();
    let mut lengths: Vec<usize> = Vec::new();
    let mut best: Option<DesignPoint> = None;
    for j in 0.. {
        update_design_point(&mut best, j, &level, threshold);
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&a, &b| level.g[b].total_cmp(&level.g[a]).then(a.cmp(&b)));
        // b_{j+1}: midway between the N_c-th largest g and the next smaller *distinct* value, so
        // that a state repeated by rejections is never split by the threshold
        let g_in = level.g[order[nc - 1]];
        let g_out = order[nc..].iter().map(|&i| level.g[i]).find(|&x| x < g_in);
        let b_next = match g_out {
            _ if g_in == f64::INFINITY => f64::INFINITY,
            Some(g_out) => 0.5 * (g_in + g_out),
            None => g_in,
        };
        let is_final = b_next >= threshold;
        if !is_final && g_out.is_none() {
            return Err(Error::Numerical(format!(
                "subset simulation level {j}: the limit state is flat below its p0 quantile \
                 (g = {g_in} for every sample from there on), so no intermediate threshold \
                 separates the samples; the channel does not respond to the random input"
            )));
        }
        let b_level = if is_final { threshold } else { b_next };
        let indicator: Vec<bool> = level.g.iter().map(|&x| x > b_level).collect();
        let k = indicator.iter().filter(|&&x| x).count();
        let p = k as f64 / n as f64;
        let gamma = if j == 0 {
            0.0
        } else {
            chain_gamma(&indicator, &lengths, p)
        };
        let cov_level = if k > 0 {
            ((1.0 - p) / (n as f64 * p) * (1.0 + gamma)).sqrt()
        } else {
            f64::INFINITY
        };
        cum_p *= p;
        delta2 += cov_level * cov_level;
        delta_sum += cov_level;
        rows.push(LevelResult {
            level: j,
            threshold: b_level,
            is_final,
            conditional_p: p,
            cumulative_p: cum_p,
            gamma,
            cov_level,
            cov: delta2.sqrt(),
            cov_upper: delta_sum,
            evaluations,
            n_infinite: level.g.iter().filter(|x| x.is_infinite()).count(),
            acceptance_rate: sampler.map(|s| s.0),
            rho_mean: sampler.map(|s| s.1),
            chains: lengths.len(),
        });
        if is_final {
            break;
        }
        if j >= config.max_levels {
            return Err(Error::Numerical(format!(
                "subset simulation did not reach the threshold {threshold} after {} levels \
                 (P < {cum_p:e}; the last intermediate threshold is {b_next}): the limit state \
                 may never reach it",
                j + 1
            )));
        }
        // seeds: the k ≥ N_c samples above b_{j+1}, in their index order; chain c has
        // ⌊N/k⌋ or ⌈N/k⌉ states (N_s = 1/p0 each when there are no ties)
        let mut seeds = order[..k].to_vec();
        seeds.sort_unstable();
        lengths = (0..k).map(|c| n / k + usize::from(c < n % k)).collect();
        let batch = ((ADAPT_FRACTION * k as f64).ceil() as usize).max(1);
        let mut next = Level {
            u: Vec::with_capacity(n),
            g: Vec::with_capacity(n),
        };
        let (mut accepted, mut rho_sum) = (0usize, 0.0);
        for (i, group) in seeds.chunks(batch).enumerate() {
            let sigma = lambda.min(1.0);
            let chains: Vec<Chain> = group
                .par_iter()
                .enumerate()
                .map(|(c, &s)| {
                    let c = i * batch + c;
                    let rng = chain_rng(seed, j + 1, c)?;
                    run_chain(&g, rng, &level.u[s], level.g[s], b_next, lengths[c], sigma)
                })
                .collect::<Result<_>>()?;
            let acc: usize = chains.iter().map(|c| c.accepted).sum();
            let proposals: usize = chains.iter().map(|c| c.g.len() - 1).sum();
            let a_hat = acc as f64 / proposals.max(1) as f64;
            lambda *= ((a_hat - TARGET_ACCEPTANCE) / ((i + 1) as f64).sqrt()).exp();
            accepted += acc;
            rho_sum += group.len() as f64 * (1.0 - sigma * sigma).sqrt();
            for c in chains {
                next.u.extend(c.u);
                next.g.extend(c.g);
            }
        }
        evaluations += (n - k) as u64;
        sampler = Some((accepted as f64 / (n - k).max(1) as f64, rho_sum / k as f64));
        level = next;
    }
    let last = rows.last().expect("at least one level");
    let failing: Vec<&Vec<f64>> = level
        .u
        .iter()
        .zip(&level.g)
        .filter(|(_, g)| **g > threshold)
        .map(|(u, _)| u)
        .collect();
    let failing_mean = (!failing.is_empty()).then(|| {
        (0..dimension)
            .map(|i| failing.iter().map(|u| u[i]).sum::<f64>() / failing.len() as f64)
            .collect()
    });
    let mut notes = Vec::new();
    if nc < MIN_RELIABLE_CHAINS && rows.len() > 1 {
        notes.push(format!(
            "the chain correlation γ is estimated from only {nc} chains per level (fewer than \
             {MIN_RELIABLE_CHAINS}): the coefficient of variation is unreliable; raise \
             --samples-per-level"
        ));
    }
    let k_final = failing.len();
    if k_final < MIN_RELIABLE_FAILURES {
        notes.push(format!(
            "only {k_final} of {n} samples exceed the threshold on the last level (fewer than \
             {MIN_RELIABLE_FAILURES}): its conditional probability and CoV are unreliable"
        ));
    }
    let z = Normal::standard().inverse_cdf(0.5 * (1.0 + config.confidence_level));
    let s = (1.0 + last.cov * last.cov).ln().sqrt();
    Ok(SubsetResult {
        config: *config,
        dimension,
        threshold,
        p: last.cumulative_p,
        cov: last.cov,
        interval: (
            last.cumulative_p * (-z * s).exp(),
            last.cumulative_p * (z * s).exp(),
        ),
        evaluations,
        levels: rows,
        failing_mean,
        design_point: best,
        notes,
    })
}

#[cfg(test)]
mod tests;
