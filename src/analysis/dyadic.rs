//! Exactly mergeable sums over realisations: a pairwise sum on the fixed dyadic tree of
//! realisation indices (conventions.md §6, "partial sums per fixed block, added in block order").
//!
//! The value of the aligned block [j·2ˡ, (j+1)·2ˡ) is defined as value(left half) + value(right
//! half), a leaf being one realisation's vector. An accumulator keeps the maximal complete blocks
//! of the realisations it has seen; adding a realisation or merging another accumulator combines
//! siblings as soon as both are present. The set of maximal blocks depends only on the set of
//! realisations, so the result is bit-identical whatever the order of arrival or the split into
//! runs: merge(run over A, run over B) = run over A ∪ B, to the last bit. Memory is O(log N)
//! vectors. (Pairwise summation also bounds the rounding error by O(ε log N) instead of O(ε N).)

use std::collections::BTreeMap;

use crate::error::{Error, Result};

/// One maximal complete block: `2^level` realisations from `start`.
#[derive(Debug, Clone, PartialEq)]
pub struct Block {
    /// First realisation index (a multiple of 2^level).
    pub start: u64,
    /// log₂ of the number of realisations covered.
    pub level: u32,
    /// Realisations of the block that contributed a vector (the others contributed zero).
    pub n_contributed: u64,
    /// The block's sum; `None` when no realisation contributed.
    pub sum: Option<Vec<f64>>,
}

impl Block {
    /// Number of realisations covered, 2^level.
    pub fn len(&self) -> u64 {
        1 << self.level
    }

    /// Never empty: a block covers at least one realisation.
    pub fn is_empty(&self) -> bool {
        false
    }

    fn end(&self) -> u64 {
        self.start + self.len()
    }
}

/// Pairwise sum of equal-length vectors keyed by realisation index (see the module doc).
#[derive(Debug, Clone, PartialEq)]
pub struct DyadicSum {
    width: usize,
    /// Maximal complete blocks by start index (disjoint).
    blocks: BTreeMap<u64, Block>,
}

/// Realisation indices stay below 2⁶³ (conventions.md §6), so every block fits in u64.
const MAX_LEVEL: u32 = 63;

impl DyadicSum {
    /// An empty sum of vectors of `width` values.
    pub fn new(width: usize) -> Self {
        Self {
            width,
            blocks: BTreeMap::new(),
        }
    }

    /// Vector width.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Adds realisation `index` with its vector, or `None` if it contributes nothing (a failed
    /// passage: it still covers its index, so blocks around it complete).
    pub fn add(&mut self, index: u64, value: Option<&[f64]>) -> Result<()> {
        if let Some(v) = value
            && v.len() != self.width
        {
            return Err(Error::Numerical(format!(
                "realisation {index}: {} values, the sum has {}",
                v.len(),
                self.width
            )));
        }
        self.insert(Block {
            start: index,
            level: 0,
            n_contributed: u64::from(value.is_some()),
            sum: value.map(<[f64]>::to_vec),
        })
    }

    /// Adds every block of `other` (over realisations disjoint from this one's).
    pub fn merge(&mut self, other: &DyadicSum) -> Result<()> {
        if other.width != self.width {
            return Err(Error::invalid(
                "merged sums",
                format!("width {} vs {}", other.width, self.width),
                "runs merge only with the same analysis window and Welch settings",
            ));
        }
        for b in other.blocks.values() {
            self.insert(b.clone())?;
        }
        Ok(())
    }

    /// Inserts a complete block, then combines it with its sibling while the sibling is present.
    pub fn insert(&mut self, mut block: Block) -> Result<()> {
        if block.level > MAX_LEVEL || !block.start.is_multiple_of(block.len()) {
            return Err(Error::Numerical(format!(
                "block at {} of level {} is not an aligned dyadic block",
                block.start, block.level
            )));
        }
        if let Some(s) = &block.sum
            && s.len() != self.width
        {
            return Err(Error::Numerical(format!(
                "block at {}: {} values, the sum has {}",
                block.start,
                s.len(),
                self.width
            )));
        }
        let overlaps_before = self
            .blocks
            .range(..=block.start)
            .next_back()
            .is_some_and(|(_, b)| b.end() > block.start);
        let overlaps_after = self
            .blocks
            .range(block.start..)
            .next()
            .is_some_and(|(&s, _)| s < block.end());
        if overlaps_before || overlaps_after {
            return Err(Error::invalid(
                "realisation ranges",
                format!("{}..{}", block.start, block.end()),
                "merged runs must cover disjoint realisation ranges",
            ));
        }
        while block.level < MAX_LEVEL {
            let len = block.len();
            let sibling_start = block.start ^ len;
            let sibling_complete = self
                .blocks
                .get(&sibling_start)
                .is_some_and(|b| b.level == block.level);
            if !sibling_complete {
                break;
            }
            let sibling = self.blocks.remove(&sibling_start).expect("checked");
            let (left, right) = if sibling_start < block.start {
                (sibling, block)
            } else {
                (block, sibling)
            };
            block = Block {
                start: left.start,
                level: left.level + 1,
                n_contributed: left.n_contributed + right.n_contributed,
                sum: add_sums(left.sum, right.sum),
            };
        }
        self.blocks.insert(block.start, block);
        Ok(())
    }

    /// The maximal complete blocks in ascending index order.
    pub fn blocks(&self) -> impl Iterator<Item = &Block> {
        self.blocks.values()
    }

    /// Realisations covered.
    pub fn covered(&self) -> u64 {
        self.blocks.values().map(Block::len).sum()
    }

    /// Realisations that contributed a vector.
    pub fn n_contributed(&self) -> u64 {
        self.blocks.values().map(|b| b.n_contributed).sum()
    }

    /// The total: the block sums added in ascending index order (zeros if nothing contributed).
    pub fn total(&self) -> Vec<f64> {
        let mut total: Option<Vec<f64>> = None;
        for b in self.blocks.values() {
            total = add_sums(total, b.sum.clone());
        }
        total.unwrap_or_else(|| vec![0.0; self.width])
    }
}

/// left + right element-wise, `None` standing for a zero vector.
fn add_sums(left: Option<Vec<f64>>, right: Option<Vec<f64>>) -> Option<Vec<f64>> {
    match (left, right) {
        (Some(mut l), Some(r)) => {
            l.iter_mut().zip(&r).for_each(|(a, b)| *a += b);
            Some(l)
        }
        (l, None) => l,
        (None, r) => r,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::realization_rng;
    use rand::RngExt;

    /// Values whose sum depends on the order of addition (mixed magnitudes).
    fn leaf(i: u64) -> Vec<f64> {
        let mut rng = realization_rng(11, i).unwrap();
        (0..5)
            .map(|_| rng.random::<f64>() * 10f64.powi(rng.random_range(-8..8)))
            .collect()
    }

    fn run(range: std::ops::Range<u64>, failed: &[u64]) -> DyadicSum {
        let mut s = DyadicSum::new(5);
        for i in range {
            let v = leaf(i);
            s.add(i, (!failed.contains(&i)).then_some(v.as_slice()))
                .unwrap();
        }
        s
    }

    #[test]
    fn merge_of_any_split_is_bit_identical_to_one_run() {
        let failed = [3, 17, 18];
        let whole = run(0..45, &failed);
        for split in [1, 7, 16, 20, 33, 44] {
            let mut a = run(0..split, &failed);
            a.merge(&run(split..45, &failed)).unwrap();
            assert_eq!(a, whole, "split at {split}");
            // the other order gives the same blocks too
            let mut b = run(split..45, &failed);
            b.merge(&run(0..split, &failed)).unwrap();
            assert_eq!(b.total(), whole.total());
        }
        assert_eq!(whole.covered(), 45);
        assert_eq!(whole.n_contributed(), 42);
        // 45 = 32 + 8 + 4 + 1: four maximal blocks
        let starts: Vec<u64> = whole.blocks().map(|b| b.start).collect();
        assert_eq!(starts, [0, 32, 40, 44]);
    }

    #[test]
    fn total_is_the_sum_to_rounding_and_order_matters_for_naive_sums() {
        let whole = run(0..45, &[]);
        let naive: Vec<f64> = (0..5)
            .map(|k| (0..45).map(|i| leaf(i)[k]).sum::<f64>())
            .collect();
        for (a, b) in whole.total().iter().zip(&naive) {
            assert!((a - b).abs() <= 1e-14 * b.abs(), "{a} vs {b}");
        }
    }

    #[test]
    fn arrival_order_does_not_matter() {
        let mut s = DyadicSum::new(5);
        for i in (0..45).rev() {
            s.add(i, Some(&leaf(i))).unwrap();
        }
        assert_eq!(s, run(0..45, &[]));
    }

    #[test]
    fn overlapping_ranges_and_bad_widths_are_refused() {
        let mut a = run(0..10, &[]);
        assert!(a.merge(&run(9..12, &[])).is_err());
        assert!(a.merge(&run(4..5, &[])).is_err());
        assert!(a.add(10, Some(&[1.0])).is_err());
        assert!(a.merge(&DyadicSum::new(4)).is_err());
        assert!(
            a.insert(Block {
                start: 12,
                level: 3,
                n_contributed: 0,
                sum: None
            })
            .is_err(),
            "12 is not a multiple of 8"
        );
        assert!(a.merge(&run(10..12, &[])).is_ok());
    }

    #[test]
    fn nothing_contributed_gives_zeros() {
        let s = run(0..3, &[0, 1, 2]);
        assert_eq!(s.total(), vec![0.0; 5]);
        assert_eq!(s.n_contributed(), 0);
    }

    use proptest::prelude::*;

    /// Vector width of the property tests.
    const W: usize = 3;

    /// The sum's blocks to the bit: start, level, contributions and the bits of every value.
    type Bits = Vec<(u64, u32, u64, Option<Vec<u64>>)>;

    fn bits(s: &DyadicSum) -> Bits {
        s.blocks()
            .map(|b| {
                let sum = b
                    .sum
                    .as_ref()
                    .map(|v| v.iter().map(|x| x.to_bits()).collect());
                (b.start, b.level, b.n_contributed, sum)
            })
            .collect()
    }

    /// Realisations `start..start + n`, each a vector of mixed magnitudes (so that the order of
    /// addition shows in the last bits) or, about one in eight, nothing (a failed passage).
    fn realisations() -> impl Strategy<Value = (u64, Vec<Option<Vec<f64>>>)> {
        let leaf = prop::collection::vec(
            (-1.0f64..1.0, -8i32..8).prop_map(|(m, e)| m * 10f64.powi(e)),
            W,
        );
        let leaves = prop::collection::vec(prop::option::weighted(0.875, leaf), 1..200);
        // small indices, and indices just below the 2⁶³ limit
        let start = prop_oneof![0u64..1000, ((1u64 << 63) - 100_000)..((1u64 << 63) - 200)];
        (start, leaves)
    }

    /// One accumulator over `items` (index, vector), added in the given order.
    /// The leaves as realisations start, start + 1, …
    fn indexed(start: u64, leaves: &[Option<Vec<f64>>]) -> Vec<(u64, Option<Vec<f64>>)> {
        leaves
            .iter()
            .enumerate()
            .map(|(k, v)| (start + k as u64, v.clone()))
            .collect()
    }

    fn accumulate(items: &[(u64, Option<Vec<f64>>)]) -> DyadicSum {
        let mut s = DyadicSum::new(W);
        for (i, v) in items {
            s.add(*i, v.as_deref()).unwrap();
        }
        s
    }

    proptest! {
        /// The module's promise: the realisations dealt out to any number of runs in any way
        /// (not only contiguous ranges), each run fed in any order, and the runs merged in any
        /// order, give the blocks of the one run in index order, to the last bit.
        #[test]
        fn any_split_and_order_of_runs_and_merges_is_bit_identical(
            (start, leaves) in realisations(),
            runs in 1usize..6,
            deal in prop::collection::vec(any::<prop::sample::Index>(), 200),
            shuffle in any::<u64>(),
        ) {
            let items = indexed(start, &leaves);
            let whole = accumulate(&items);
            let mut parts: Vec<Vec<(u64, Option<Vec<f64>>)>> = vec![Vec::new(); runs];
            for (k, item) in items.iter().enumerate() {
                parts[deal[k].index(runs)].push(item.clone());
            }
            // a fixed pseudo-random permutation of each part and of the merge order
            let mut rng = realization_rng(shuffle, 0).unwrap();
            for p in &mut parts {
                for i in (1..p.len()).rev() {
                    p.swap(i, rng.random_range(0..=i));
                }
            }
            for i in (1..parts.len()).rev() {
                parts.swap(i, rng.random_range(0..=i));
            }
            let mut merged = DyadicSum::new(W);
            for p in &parts {
                merged.merge(&accumulate(p)).unwrap();
            }
            prop_assert_eq!(bits(&merged), bits(&whole));
            let total_bits =
                |s: &DyadicSum| s.total().iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            prop_assert_eq!(total_bits(&merged), total_bits(&whole));
            prop_assert_eq!(merged.covered(), leaves.len() as u64);
            prop_assert_eq!(
                merged.n_contributed(),
                leaves.iter().filter(|v| v.is_some()).count() as u64
            );
        }

        /// The blocks tile the realisations: aligned, disjoint, in ascending order, covering
        /// exactly `start..start + n`, and maximal (no two siblings of one level both present).
        #[test]
        fn blocks_are_the_maximal_aligned_tiling((start, leaves) in realisations()) {
            let items = indexed(start, &leaves);
            let s = accumulate(&items);
            let mut next = start;
            for b in s.blocks() {
                prop_assert_eq!(b.start, next, "contiguous, ascending");
                prop_assert!(b.start.is_multiple_of(b.len()), "aligned");
                let sibling = b.start ^ b.len();
                prop_assert!(
                    !s.blocks().any(|o| o.start == sibling && o.level == b.level),
                    "block at {} level {} has its sibling",
                    b.start,
                    b.level
                );
                next = b.start + b.len();
            }
            prop_assert_eq!(next, start + leaves.len() as u64);
        }

        /// The total is the exact sum to the rounding of a summation tree: every value passes
        /// through at most d = (deepest level) + (number of blocks) additions, so
        /// |total − Σx| ≤ γ_d Σ|x|, γ_d = dε/(1 − dε) (Higham, Accuracy and Stability, §4.2). The
        /// reference Σx is Neumaier's compensated sum, whose own error, 2ε|Σx| + O(nε²)Σ|x|, is
        /// covered by a further 4ε Σ|x|.
        #[test]
        fn total_is_the_sum_within_the_pairwise_rounding_bound((start, leaves) in realisations()) {
            let items = indexed(start, &leaves);
            let s = accumulate(&items);
            let deepest = s.blocks().map(|b| b.level).max().unwrap_or(0);
            let d = f64::from(deepest) + s.blocks().count() as f64;
            let eps = f64::EPSILON / 2.0;
            let gamma = d * eps / (1.0 - d * eps);
            let total = s.total();
            for k in 0..W {
                let x: Vec<f64> = leaves.iter().flatten().map(|v| v[k]).collect();
                let (mut sum, mut c) = (0.0f64, 0.0f64);
                for &xi in &x {
                    let t = sum + xi;
                    c += if sum.abs() >= xi.abs() { (sum - t) + xi } else { (xi - t) + sum };
                    sum = t;
                }
                let exact = sum + c;
                let abs_sum: f64 = x.iter().map(|v| v.abs()).sum();
                let bound = (gamma + 4.0 * eps) * abs_sum;
                prop_assert!(
                    (total[k] - exact).abs() <= bound,
                    "component {}: {} vs {} (bound {:e})",
                    k,
                    total[k],
                    exact,
                    bound
                );
            }
        }

        /// Runs over realisation sets that share an index are refused, whatever else they hold.
        #[test]
        fn merging_overlapping_runs_is_refused(
            (start, leaves) in realisations(),
            a in prop::collection::vec(any::<bool>(), 200),
            b in prop::collection::vec(any::<bool>(), 200),
            shared in any::<prop::sample::Index>(),
        ) {
            let shared = shared.index(leaves.len());
            let pick = |mask: &[bool]| -> Vec<(u64, Option<Vec<f64>>)> {
                leaves
                    .iter()
                    .enumerate()
                    .filter(|&(k, _)| mask[k] || k == shared)
                    .map(|(k, v)| (start + k as u64, v.clone()))
                    .collect()
            };
            let mut x = accumulate(&pick(&a));
            prop_assert!(x.merge(&accumulate(&pick(&b))).is_err());
        }
    }
}
