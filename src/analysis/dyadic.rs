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
}
