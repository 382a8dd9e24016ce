//! Stabilisation diagram and automated selection (methods.md §1, after Magalhães et al. 2009 and
//! Reynders et al. 2012).
//!
//! - A pole of order n is *stable* when some pole of the previous order n − 2 lies within
//!   |Δf|/f ≤ `df`, |Δζ|/ζ ≤ `dzeta` and MAC ≥ `mac` (defaults 1 %, 5 %, 0.98, the values of
//!   methods.md §1: a physical mode's f barely moves with the order, its shape even less; ζ is
//!   the least stable estimate, hence its wider tolerance).
//! - Poles with ζ ≤ 0 or ζ > `max_damping` (20 %) or outside the band never enter (they are not
//!   physical modes of a lightly damped structure).
//! - Stable poles are clustered by average linkage on d = |f_a − f_b|/max(f_a, f_b) + (1 − MAC_ab)
//!   with cut-off `cluster_distance` (0.02): two poles of one mode differ by far less, two modes
//!   3 % apart by more (d ≥ 0.03 from the frequency alone). Only poles closer in frequency than
//!   the cut-off can merge, so the poles sorted by f split into independent groups first.
//! - A cluster is a mode when it holds poles of at least `min_fraction` (30 %) of the orders:
//!   noise poles wander and appear at few orders.
//! - Neighbouring clusters that are one mode split in two (closer than their spreads, or of one
//!   shape a few per cent apart) are merged ([`SPLIT_SPREADS`], [`SPLIT_DF`], [`SPLIT_MAC`]).

use super::subspace::Pole;
use crate::analysis::modal::fdd::mac;
use crate::numerics::median;

/// Thresholds of the stabilisation diagram and the clustering.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct StabilityCriteria {
    /// Largest relative frequency change to the previous order.
    pub df: f64,
    /// Largest relative damping change to the previous order.
    pub dzeta: f64,
    /// Smallest MAC to the previous order's pole.
    pub mac: f64,
    /// Largest damping ratio of a physical pole.
    pub max_damping: f64,
    /// Cut-off of the average-linkage distance.
    pub cluster_distance: f64,
    /// Smallest fraction of the orders a mode's cluster must hold poles of.
    pub min_fraction: f64,
}

impl Default for StabilityCriteria {
    fn default() -> Self {
        Self {
            df: 0.01,
            dzeta: 0.05,
            mac: 0.98,
            max_damping: 0.2,
            cluster_distance: 0.02,
            min_fraction: 0.3,
        }
    }
}

/// A pole of the diagram with its stability and cluster.
#[derive(Debug, Clone, PartialEq)]
pub struct DiagramPole {
    /// The pole.
    pub pole: Pole,
    /// Stable with respect to the previous order.
    pub stable: bool,
    /// Index of the kept cluster (mode) it belongs to.
    pub cluster: Option<usize>,
}

/// Labels every pole of `by_order` (orders ascending, consecutive in the order grid) stable or
/// not; the poles of the first order are not stable (nothing to compare with).
pub fn label(by_order: Vec<Vec<Pole>>, c: &StabilityCriteria) -> Vec<DiagramPole> {
    let mut out = Vec::new();
    let mut prev: Vec<Pole> = Vec::new();
    for poles in by_order {
        for p in &poles {
            let stable = prev.iter().any(|q| {
                (p.frequency_hz - q.frequency_hz).abs() <= c.df * p.frequency_hz
                    && (p.damping_ratio - q.damping_ratio).abs() <= c.dzeta * p.damping_ratio
                    && mac(&p.shape, &q.shape) >= c.mac
            });
            out.push(DiagramPole {
                pole: p.clone(),
                stable,
                cluster: None,
            });
        }
        prev = poles;
    }
    out
}

/// A kept cluster of stable poles.
#[derive(Debug, Clone, PartialEq)]
pub struct Cluster {
    /// Indices into the diagram.
    pub members: Vec<usize>,
    /// Number of distinct orders among the members.
    pub n_orders: usize,
    /// Median frequency, Hz.
    pub frequency_hz: f64,
    /// Median damping ratio.
    pub damping_ratio: f64,
    /// Standard deviation of the members' frequencies, Hz (a consistency measure).
    pub frequency_std_hz: f64,
    /// Standard deviation of the members' damping ratios.
    pub damping_std: f64,
    /// The member closest to the median frequency (its shape is the mode shape).
    pub representative: usize,
}

fn std_dev(v: &[f64]) -> f64 {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    if v.len() < 2 {
        return 0.0;
    }
    (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
}

/// Average-linkage clusters of the stable poles of `diagram` (see the module doc), kept when
/// they hold poles of ≥ `min_fraction` of `n_orders`; sorted by frequency; the members' `cluster`
/// is set.
pub fn cluster(
    diagram: &mut [DiagramPole],
    c: &StabilityCriteria,
    n_orders: usize,
) -> Vec<Cluster> {
    let mut stable: Vec<usize> = (0..diagram.len()).filter(|&i| diagram[i].stable).collect();
    stable.sort_by(|&a, &b| {
        diagram[a]
            .pole
            .frequency_hz
            .total_cmp(&diagram[b].pole.frequency_hz)
            .then(a.cmp(&b))
    });
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for &i in &stable {
        let f = diagram[i].pole.frequency_hz;
        match groups.last_mut() {
            Some(g)
                if (f - diagram[*g.last().expect("non-empty")].pole.frequency_hz)
                    <= c.cluster_distance * f =>
            {
                g.push(i)
            }
            _ => groups.push(vec![i]),
        }
    }
    let dist = |a: usize, b: usize| {
        let (p, q) = (&diagram[a].pole, &diagram[b].pole);
        (p.frequency_hz - q.frequency_hz).abs() / p.frequency_hz.max(q.frequency_hz)
            + (1.0 - mac(&p.shape, &q.shape))
    };
    let mut clusters = Vec::new();
    for g in groups {
        clusters.extend(average_linkage(&g, &dist, c.cluster_distance));
    }
    let min_orders = (c.min_fraction * n_orders as f64).ceil().max(2.0) as usize;
    let mut kept: Vec<Cluster> = clusters
        .into_iter()
        .map(|members| summarise(diagram, members))
        .filter(|cl| cl.n_orders >= min_orders)
        .collect();
    kept.sort_by(|a, b| a.frequency_hz.total_cmp(&b.frequency_hz));
    let kept = merge_split(diagram, kept);
    for (k, cl) in kept.iter().enumerate() {
        for &i in &cl.members {
            diagram[i].cluster = Some(k);
        }
    }
    kept
}

/// Clusters closer than this many times the sum of their frequency spreads are one mode.
pub const SPLIT_SPREADS: f64 = 2.0;

/// Clusters within this relative frequency distance whose shapes have a MAC of at least
/// [`SPLIT_MAC`] are one mode (with two or more channels).
pub const SPLIT_DF: f64 = 0.05;

/// See [`SPLIT_DF`].
pub const SPLIT_MAC: f64 = 0.95;

/// Merges neighbouring clusters (sorted by frequency) that are one mode split in two: closer than
/// [`SPLIT_SPREADS`] times their spreads, or with the same shape (MAC ≥ [`SPLIT_MAC`], two or
/// more channels) within [`SPLIT_DF`]. Two close modes stay apart only with the evidence of
/// distinct shapes or of frequencies that their spreads separate; each kept cluster already
/// holds poles of enough orders.
fn merge_split(diagram: &[DiagramPole], kept: Vec<Cluster>) -> Vec<Cluster> {
    let mut out: Vec<Cluster> = Vec::with_capacity(kept.len());
    for cl in kept {
        if let Some(prev) = out.last() {
            let (a, b) = (
                &diagram[prev.representative].pole,
                &diagram[cl.representative].pole,
            );
            let df = cl.frequency_hz - prev.frequency_hz;
            let several_channels = a.shape.len() >= 2;
            let same_shape = several_channels
                && mac(&a.shape, &b.shape) >= SPLIT_MAC
                && df <= SPLIT_DF * prev.frequency_hz;
            if df <= SPLIT_SPREADS * (prev.frequency_std_hz + cl.frequency_std_hz) || same_shape {
                let prev = out.pop().expect("checked");
                let mut members = prev.members;
                members.extend(cl.members);
                out.push(summarise(diagram, members));
                continue;
            }
        }
        out.push(cl);
    }
    out
}

/// The cluster of `members`: orders, median f and ζ, spreads, the member nearest the median.
fn summarise(diagram: &[DiagramPole], members: Vec<usize>) -> Cluster {
    let mut orders: Vec<usize> = members.iter().map(|&i| diagram[i].pole.order).collect();
    orders.sort_unstable();
    orders.dedup();
    let f: Vec<f64> = members
        .iter()
        .map(|&i| diagram[i].pole.frequency_hz)
        .collect();
    let z: Vec<f64> = members
        .iter()
        .map(|&i| diagram[i].pole.damping_ratio)
        .collect();
    let f_med = median(&mut f.clone());
    let representative = *members
        .iter()
        .min_by(|&&a, &&b| {
            (diagram[a].pole.frequency_hz - f_med)
                .abs()
                .total_cmp(&(diagram[b].pole.frequency_hz - f_med).abs())
                .then(a.cmp(&b))
        })
        .expect("non-empty");
    Cluster {
        n_orders: orders.len(),
        frequency_hz: f_med,
        damping_ratio: median(&mut z.clone()),
        frequency_std_hz: std_dev(&f),
        damping_std: std_dev(&z),
        representative,
        members,
    }
}

/// Agglomerative average linkage (Lance–Williams update) of `items` under `dist`, merging while
/// the closest pair of clusters is within `cut`; deterministic (ties: lowest indices).
fn average_linkage(
    items: &[usize],
    dist: &impl Fn(usize, usize) -> f64,
    cut: f64,
) -> Vec<Vec<usize>> {
    let n = items.len();
    let mut members: Vec<Vec<usize>> = items.iter().map(|&i| vec![i]).collect();
    let mut alive = vec![true; n];
    let mut d = vec![0.0; n * n];
    for a in 0..n {
        for b in a + 1..n {
            let v = dist(items[a], items[b]);
            d[a * n + b] = v;
            d[b * n + a] = v;
        }
    }
    loop {
        let mut best: Option<(usize, usize, f64)> = None;
        for a in (0..n).filter(|&a| alive[a]) {
            for b in (a + 1..n).filter(|&b| alive[b]) {
                if best.is_none_or(|(_, _, v)| d[a * n + b] < v) {
                    best = Some((a, b, d[a * n + b]));
                }
            }
        }
        match best {
            Some((a, b, v)) if v <= cut => {
                let (na, nb) = (members[a].len() as f64, members[b].len() as f64);
                for k in (0..n).filter(|&k| alive[k] && k != a && k != b) {
                    let v = (na * d[a * n + k] + nb * d[b * n + k]) / (na + nb);
                    d[a * n + k] = v;
                    d[k * n + a] = v;
                }
                let moved = std::mem::take(&mut members[b]);
                members[a].extend(moved);
                alive[b] = false;
            }
            _ => break,
        }
    }
    members
        .into_iter()
        .zip(alive)
        .filter(|(_, a)| *a)
        .map(|(m, _)| m)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use realfft::num_complex::Complex64;

    fn pole(order: usize, f: f64, z: f64, shape: [f64; 2]) -> Pole {
        Pole {
            order,
            frequency_hz: f,
            damping_ratio: z,
            shape: shape.iter().map(|&v| Complex64::new(v, 0.0)).collect(),
        }
    }

    #[test]
    fn stable_modes_cluster_and_wandering_poles_do_not() {
        // two modes 3 % apart with different shapes, stable over 10 orders; one noise pole
        // that wanders by 5 % per order
        let by_order: Vec<Vec<Pole>> = (0..10)
            .map(|k| {
                let e = 1e-4 * k as f64;
                vec![
                    pole(2 * k + 2, 1.0 + e, 0.02, [1.0, 0.2]),
                    pole(2 * k + 2, 1.03 - e, 0.02, [0.2, -1.0]),
                    pole(2 * k + 2, 2.0 * 1.05f64.powi(k as i32), 0.05, [1.0, 1.0]),
                ]
            })
            .collect();
        let mut d = label(by_order, &StabilityCriteria::default());
        assert!(!d[0].stable && d[3].stable && d[4].stable && !d[5].stable);
        let cl = cluster(&mut d, &StabilityCriteria::default(), 10);
        assert_eq!(cl.len(), 2, "{cl:?}");
        assert_eq!(cl[0].n_orders, 9);
        assert!((cl[0].frequency_hz - 1.0005).abs() < 1e-9);
        assert!((cl[1].frequency_hz - 1.0295).abs() < 1e-9);
        assert_eq!(d[3].cluster, Some(0));
        assert_eq!(d[4].cluster, Some(1));
        assert_eq!(d[5].cluster, None);
    }

    /// One mode split over the orders into two clusters 3.3 % apart (as 1.2525 and 1.2946 Hz on
    /// a record of issue 24) with one shape is merged; two modes as close with distinct shapes,
    /// each stable, stay two.
    #[test]
    fn a_split_mode_is_merged_and_a_close_pair_is_not() {
        let c = StabilityCriteria::default();
        let split = |shape_b: [f64; 2]| -> Vec<Vec<Pole>> {
            (0..10)
                .map(|k| {
                    let e = 1e-4 * k as f64;
                    vec![
                        pole(2 * k + 2, 1.2525 + e, 0.02, [1.0, 0.5]),
                        pole(2 * k + 2, 1.2946 - e, 0.02, shape_b),
                    ]
                })
                .collect()
        };
        let mut d = label(split([1.0, 0.52]), &c);
        let one = cluster(&mut d, &c, 10);
        assert_eq!(one.len(), 1, "{one:?}");
        assert_eq!(one[0].n_orders, 9);
        let mut d = label(split([0.5, -1.0]), &c);
        assert_eq!(cluster(&mut d, &c, 10).len(), 2);
    }
}
