//! Exceedance levels of a passage channel and their non-stationary Gaussian estimates, shared by
//! `maglev run` (ensemble μ(t), σ(t)) and `maglev pem` (exact μ(t), σ(t)): the σ-levels on the
//! channel's design barrier and the Poisson/Vanmarcke first-passage probabilities of
//! analysis.md §9.5.

use crate::analysis::first_passage::NonStationaryGaussian;
use crate::scenario::Barrier;

/// One exceedance level of one channel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Level {
    pub barrier: Barrier,
    pub threshold: f64,
    /// k for the default σ-levels; `None` for a scenario limit.
    pub level_sigma: Option<f64>,
}

/// Non-stationary Poisson and Vanmarcke estimates of a level from the ensemble μ(t), σ(t),
/// σ_ẋ(t) (analysis.md §9.5); abs takes b and −b as independent barriers, as the stationary
/// estimates do.
pub(crate) fn nonstationary_estimates(
    level: &Level,
    g: &NonStationaryGaussian,
    delta_e: f64,
) -> (f64, f64) {
    let b = level.threshold;
    let one = |b: f64, upward: bool| {
        (
            g.p_poisson_single(b, upward),
            g.p_vanmarcke_single(b, upward, delta_e),
        )
    };
    match level.barrier {
        Barrier::Upper => one(b, true),
        Barrier::Lower => one(b, false),
        Barrier::Abs => {
            let (pu, vu) = one(b, true);
            let (pl, vl) = one(-b, false);
            (1.0 - (1.0 - pu) * (1.0 - pl), 1.0 - (1.0 - vu) * (1.0 - vl))
        }
    }
}

/// The σ-levels of a channel on its design barrier: k·σ beyond the barrier-side extreme of the
/// ensemble mean μ(t*) (its maximum for upper, minimum for lower, largest |μ| for abs), σ the
/// random part's σ(t*) at that instant (`stationary_sigma` when it is 0 or unknown). For a
/// stationary channel μ(t*) ≈ μ; for a passage channel (a deflection) the levels lie beyond the
/// deterministic peak, where the probabilities are not trivially 1.
pub(crate) fn sigma_levels(
    barrier: Barrier,
    levels_sigma: &[f64],
    mean: &[f64],
    sigma: &[f64],
    stationary_sigma: f64,
) -> Vec<Level> {
    let m = mean;
    let key = |k: usize| match barrier {
        Barrier::Upper => m[k],
        Barrier::Lower => -m[k],
        Barrier::Abs => m[k].abs(),
    };
    let t_star = (0..m.len())
        .max_by(|&a, &b| key(a).total_cmp(&key(b)))
        .unwrap_or(0);
    let sigma = match sigma.get(t_star) {
        Some(&s) if s > 0.0 => s,
        _ => stationary_sigma,
    };
    levels_sigma
        .iter()
        .map(|&k| Level {
            barrier,
            threshold: match barrier {
                Barrier::Upper => m[t_star] + k * sigma,
                Barrier::Lower => m[t_star] - k * sigma,
                Barrier::Abs => m[t_star].abs() + k * sigma,
            },
            level_sigma: Some(k),
        })
        .collect()
}
