//! How a cluster job splits its realisations: N realisations from K0 over K array tasks, task j
//! taking a contiguous range of ⌊N/K⌋ realisations, the first N mod K tasks one more, in index
//! order (so the ranges tile [K0, K0 + N) and differ in length by at most one).

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// Fewest realisations of a part: `maglev run` needs 2 passages per speed.
pub const MIN_PART_REALIZATIONS: u64 = 2;

/// One array task's share of the realisations.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct PartRange {
    /// Array task index j (0-based).
    pub task: u64,
    /// First realisation.
    pub first: u64,
    /// Number of realisations.
    pub count: u64,
}

impl PartRange {
    /// The part's folder name, `part-` and the task index in 5 digits (more past 99 999).
    pub fn name(&self) -> String {
        part_name(self.task)
    }

    /// One past the last realisation.
    pub fn end(&self) -> u64 {
        self.first + self.count
    }
}

/// Folder name of the part of array task `task`.
pub fn part_name(task: u64) -> String {
    format!("part-{task:05}")
}

/// Splits the `realizations` N from `first` K0 over `tasks` K (see the module doc). Refuses K = 0,
/// K > N, parts of fewer than [`MIN_PART_REALIZATIONS`] and a last index at or past 2⁶³.
pub fn split(first: u64, realizations: u64, tasks: u64) -> Result<Vec<PartRange>> {
    if tasks == 0 || tasks > realizations {
        return Err(Error::invalid(
            "--tasks",
            tasks,
            format!("must be between 1 and --realizations ({realizations})"),
        ));
    }
    if realizations / tasks < MIN_PART_REALIZATIONS {
        return Err(Error::invalid(
            "--tasks",
            tasks,
            format!(
                "each task needs at least {MIN_PART_REALIZATIONS} realisations (maglev run's \
                 minimum): use at most {} tasks for {realizations} realisations",
                realizations / MIN_PART_REALIZATIONS
            ),
        ));
    }
    if first
        .checked_add(realizations)
        .is_none_or(|end| end > 1 << 63)
    {
        return Err(Error::invalid(
            "--first-realization",
            first,
            "realisation indices must stay below 2^63 (conventions.md §6)",
        ));
    }
    let (q, r) = (realizations / tasks, realizations % tasks);
    Ok((0..tasks)
        .map(|j| PartRange {
            task: j,
            first: first + j * q + j.min(r),
            count: q + u64::from(j < r),
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_even_split_gives_equal_contiguous_ranges() {
        let p = split(0, 12, 4).unwrap();
        let ranges: Vec<(u64, u64)> = p.iter().map(|p| (p.first, p.count)).collect();
        assert_eq!(ranges, [(0, 3), (3, 3), (6, 3), (9, 3)]);
        assert_eq!(p[3].name(), "part-00003");
    }

    #[test]
    fn the_remainder_goes_to_the_first_tasks_and_the_ranges_tile() {
        for (k0, n, k) in [
            (0, 14, 4),
            (7, 101, 10),
            (1 << 40, 1_000_003, 997),
            (5, 2, 1),
        ] {
            let p = split(k0, n, k).unwrap();
            assert_eq!(p.len() as u64, k);
            assert_eq!(p[0].first, k0);
            for w in p.windows(2) {
                assert_eq!(w[0].end(), w[1].first, "contiguous");
                assert!(w[0].count == w[1].count || w[0].count == w[1].count + 1);
            }
            assert_eq!(p.last().unwrap().end(), k0 + n);
            assert_eq!(p.iter().filter(|p| p.count > n / k).count() as u64, n % k);
        }
        let p = split(0, 14, 4).unwrap();
        assert_eq!(p.iter().map(|p| p.count).collect::<Vec<_>>(), [4, 4, 3, 3]);
    }

    #[test]
    fn more_tasks_than_realisations_or_too_small_parts_are_refused() {
        for (n, k, says) in [
            (4, 5, "between 1 and --realizations (4)"),
            (4, 0, "between 1"),
            (5, 3, "at most 2 tasks"),
        ] {
            let e = split(0, n, k).expect_err("refused").to_string();
            assert!(e.contains("--tasks") && e.contains(says), "{e}");
        }
        let e = split(u64::MAX - 3, 4, 2).expect_err("refused").to_string();
        assert!(e.contains("--first-realization"), "{e}");
    }

    use proptest::prelude::*;

    /// (N, K): small N with every K around the limits (0, N/2, N/2 + 1, N, N + 1), and large N
    /// (up to u64::MAX) with K at most 5000 or past N/2 (refused), so that no case allocates
    /// more than 5000 parts.
    fn counts() -> impl Strategy<Value = (u64, u64)> {
        let n = prop_oneof![
            0u64..100,
            0u64..10_000,
            0u64..(1 << 40),
            (1u64 << 62)..=u64::MAX
        ];
        n.prop_flat_map(|n| {
            let half = n / 2;
            let k = if n <= 10_000 {
                prop_oneof![0..=n + 1, Just(half), Just(half + 1), Just(n)].boxed()
            } else {
                prop_oneof![0..=5000u64, Just(half + 1), Just(n), (half + 1)..=u64::MAX].boxed()
            };
            (Just(n), k)
        })
    }

    /// (K0, N, K): K0 small, with K0 + N exactly 2⁶³ (the last index allowed is 2⁶³ − 1) or
    /// within ±2 of it, near 2⁶³, or anything.
    fn inputs() -> impl Strategy<Value = (u64, u64, u64)> {
        counts().prop_flat_map(|(n, k)| {
            let edge = (1u64 << 63).saturating_sub(n);
            let first = prop_oneof![
                0u64..1000,
                Just(edge),
                edge.saturating_sub(2)..=edge.saturating_add(2),
                ((1u64 << 63) - 20_000)..=((1u64 << 63) + 10),
                any::<u64>()
            ];
            (first, Just(n), Just(k))
        })
    }

    proptest! {
        /// The module doc's promise for every accepted (K0, N, K): K parts, task j the j-th, in
        /// index order, tiling [K0, K0 + N) without gap or overlap, ⌊N/K⌋ realisations each and
        /// one more for the first N mod K tasks (so sizes differ by at most one), none below
        /// MIN_PART_REALIZATIONS. Accepted exactly when 1 ≤ K ≤ N, N/K ≥ 2 and the last index
        /// K0 + N − 1 lies below 2⁶³; a refusal names --tasks for K, --first-realization for K0.
        #[test]
        fn parts_tile_the_range_in_order_or_the_input_is_refused((first, n, k) in inputs()) {
            let tasks_ok = k >= 1 && k <= n && n / k >= MIN_PART_REALIZATIONS;
            let range_ok = first.checked_add(n).is_some_and(|end| end <= 1 << 63);
            match split(first, n, k) {
                Err(e) => {
                    let e = e.to_string();
                    prop_assert!(!(tasks_ok && range_ok), "refused valid input: {}", e);
                    let flag = if tasks_ok { "--first-realization" } else { "--tasks" };
                    prop_assert!(e.contains(flag), "{}", e);
                }
                Ok(parts) => {
                    prop_assert!(
                        tasks_ok && range_ok,
                        "accepted K0 = {}, N = {}, K = {}",
                        first,
                        n,
                        k
                    );
                    prop_assert_eq!(parts.len() as u64, k);
                    let (q, r) = (n / k, n % k);
                    let mut next = first;
                    for (j, p) in parts.iter().enumerate() {
                        let j = j as u64;
                        prop_assert_eq!(p.task, j);
                        prop_assert_eq!(p.first, next, "task {}: contiguous, no overlap", j);
                        prop_assert_eq!(p.count, q + u64::from(j < r), "task {}", j);
                        prop_assert!(p.count >= MIN_PART_REALIZATIONS);
                        prop_assert_eq!(p.end(), p.first + p.count);
                        next = p.end();
                    }
                    prop_assert_eq!(next, first + n, "the parts end at K0 + N");
                    let (lo, hi) = parts.iter().fold((u64::MAX, 0), |(lo, hi), p| {
                        (lo.min(p.count), hi.max(p.count))
                    });
                    prop_assert!(hi - lo <= 1, "sizes {}..={}", lo, hi);
                }
            }
        }
    }
}
