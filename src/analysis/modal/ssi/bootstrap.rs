//! Moving-block bootstrap of SSI-cov modes over segments of the record (methods.md §1: the
//! spread of a cluster is a consistency measure, this is the confidence interval).
//!
//! The decimated record is cut into K equal segments of L samples (L ≥ 4·2I, K = 8 … 64). Each
//! segment j contributes the lagged sums S_i^{(j)} of its own samples; a resample with counts w_j
//! (Σ w_j = K, drawn as in [`crate::analysis::modal::uncertainty::block_resample`]) has the
//! correlations R_i = Σ_j w_j S_i^{(j)} / (K (L − i)), i.e. T_b = Σ_j w_j T^{(j)}, linear in w.
//! Its poles at the bootstrap order n come from the basis T_b V_n of the observability subspace
//! (the full record's right singular vectors): to first order it spans the resample's leading
//! left singular subspace, so the eigenvalues of its shift-invariance solution are those of the
//! resample (without one SVD per resample). Products P_j = T^{(j)} V_n are formed once; a
//! resample costs Σ_j w_j P_j, one QR and one n × n eigenvalue problem. Lags across segment ends
//! (≤ 2I/L ≤ 25 % of the pairs, a few per cent on long records) are left out. Each mode is tracked by the resample pole nearest in
//! frequency within the clustering cut-off.

use nalgebra::DMatrix;
use rayon::prelude::*;

use super::correlation::lagged_sums;
use super::stabilisation::{Cluster, DiagramPole};
use super::subspace::{Subspace, block_toeplitz, eigenvalues_of_basis, frequency_damping};
use super::{SsiMode, SsiSettings, two_sided_z};
use crate::analysis::modal::uncertainty::{block_resample, percentile_interval};
use crate::error::Result;
use crate::numerics::median_of_sorted;

/// Shortest segment, in units of the Toeplitz matrix's lag span 2I.
const SEGMENT_LAGS: usize = 4;

/// Most and fewest segments.
const MAX_SEGMENTS: usize = 64;
const MIN_SEGMENTS: usize = 8;

/// Fills `ci_hz` and `damping_ci` of `modes`; returns (resamples, segments), (0, 0) when the
/// record is too short for 8 segments of 4·2I samples.
pub fn intervals(
    y: &[&[f64]],
    sub: &Subspace,
    clusters: &[Cluster],
    diagram: &[DiagramPole],
    modes: &mut [SsiMode],
    settings: &SsiSettings,
) -> Result<(usize, usize)> {
    let n = y[0].len();
    let i_b = sub.block_rows;
    let l = sub.n_channels;
    let seg_len = (n / MAX_SEGMENTS).max(SEGMENT_LAGS * 2 * i_b);
    let k = n / seg_len;
    if k < MIN_SEGMENTS {
        return Ok((0, 0));
    }
    // the order holding poles of most modes (ties: the lowest)
    let order = *sub_orders(diagram)
        .iter()
        .max_by_key(|&&o| {
            (
                clusters
                    .iter()
                    .filter(|c| c.members.iter().any(|&m| diagram[m].pole.order == o))
                    .count(),
                std::cmp::Reverse(o),
            )
        })
        .expect("at least one mode");
    let v = sub.v.columns(0, order).into_owned();
    let products: Vec<DMatrix<f64>> = (0..k)
        .into_par_iter()
        .map(|j| {
            let seg: Vec<&[f64]> = y
                .iter()
                .map(|c| &c[j * seg_len..(j + 1) * seg_len])
                .collect();
            let r: Vec<DMatrix<f64>> = lagged_sums(&seg, 2 * i_b)
                .into_iter()
                .enumerate()
                .map(|(i, s)| s / (k * (seg_len - i)) as f64)
                .collect();
            block_toeplitz(&r, i_b) * &v
        })
        .collect();
    let mut rng = crate::rng::analysis_rng(settings.seed, 0)?;
    let mut counts = vec![0.0; k];
    let draws: Vec<Vec<f64>> = (0..settings.n_bootstrap)
        .map(|_| {
            block_resample(&mut counts, 1, &mut rng);
            counts.clone()
        })
        .collect();
    let (band, max_damping) = (settings.band, settings.criteria.max_damping);
    let targets: Vec<f64> = modes.iter().map(|m| m.frequency_hz).collect();
    let tol = settings.criteria.cluster_distance;
    let replicates: Vec<Vec<Option<(f64, f64)>>> = draws
        .par_iter()
        .map(|w| {
            let mut o = DMatrix::<f64>::zeros(l * i_b, order);
            for (wj, p) in w.iter().zip(&products) {
                if *wj > 0.0 {
                    for (a, b) in o.iter_mut().zip(p.iter()) {
                        *a += wj * b;
                    }
                }
            }
            let poles: Vec<(f64, f64)> = eigenvalues_of_basis(&o, l)
                .into_iter()
                .filter(|lam| lam.im > 0.0)
                .map(|lam| frequency_damping(lam, sub.dt))
                .filter(|&(f, z)| {
                    f >= band.f_min_hz * (1.0 - tol)
                        && f <= band.f_max_hz * (1.0 + tol)
                        && z > 0.0
                        && z <= max_damping
                })
                .collect();
            targets
                .iter()
                .map(|&f0| {
                    poles
                        .iter()
                        .copied()
                        .filter(|(f, _)| (f - f0).abs() <= tol * f0)
                        .min_by(|a, b| (a.0 - f0).abs().total_cmp(&(b.0 - f0).abs()))
                })
                .collect()
        })
        .collect();
    for (m, mode) in modes.iter_mut().enumerate() {
        let found: Vec<(f64, f64)> = replicates.iter().filter_map(|r| r[m]).collect();
        // a mode the resamples lose more than half the time has no interval
        if 2 * found.len() < settings.n_bootstrap {
            continue;
        }
        let mut f: Vec<f64> = found.iter().map(|p| p.0).collect();
        let mut z: Vec<f64> = found.iter().map(|p| p.1).collect();
        let z_level = two_sided_z(settings.confidence_level);
        mode.ci_hz = Some(centred(
            percentile_interval(&mut f, settings.confidence_level),
            &f,
            mode.frequency_hz,
            z_level * mode.cluster_frequency_std_hz,
        ));
        mode.damping_ci = Some(centred(
            percentile_interval(&mut z, settings.confidence_level),
            &z,
            mode.damping_ratio,
            z_level * mode.cluster_damping_std,
        ));
    }
    Ok((settings.n_bootstrap, k))
}

/// The interval of a mode from the percentile interval `(lo, hi)` of the sorted replicates
/// `sorted`: each side's distance from their median, widened in quadrature by `spread` (z times
/// the cluster's standard deviation over the orders), laid off from the estimate. The replicates
/// are poles of one order, the estimate the median over the cluster's orders: the resamples give
/// the record's sampling error, the orders the model-order error, and the full record the centre
/// (an order's own offset would otherwise shift the interval off the estimate). Over the
/// benchmark suite's 210 records, `auto`'s coverage was 88 % for the plain percentile interval,
/// 92 % centred, and 94 % with the spread.
fn centred((lo, hi): (f64, f64), sorted: &[f64], estimate: f64, spread: f64) -> (f64, f64) {
    let median = median_of_sorted(sorted);
    let (below, above) = (median - lo, hi - median);
    let s2 = spread * spread;
    (
        estimate - (below * below + s2).sqrt(),
        estimate + (above * above + s2).sqrt(),
    )
}

/// The distinct orders of the diagram, ascending.
fn sub_orders(diagram: &[DiagramPole]) -> Vec<usize> {
    let mut o: Vec<usize> = diagram.iter().map(|d| d.pole.order).collect();
    o.sort_unstable();
    o.dedup();
    o
}
