//! Parallel work whose results are consumed strictly in index order, without batch barriers.
//!
//! Indices are handed to the pool's threads in increasing order (`par_bridge`); a finished result
//! waits in a small reorder buffer until every smaller index has been consumed, and the thread
//! that completes the sequence consumes it under one lock. The consumer therefore sees the same
//! sequence whatever the thread count (so reductions stay bit-identical), no thread idles at a
//! batch boundary, and memory holds only the few results that finished ahead of a slower one.

use std::collections::BTreeMap;
use std::ops::Range;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Mutex, PoisonError};

use rayon::prelude::*;

use crate::error::{Error, Result};

/// The reorder buffer and the consumer.
struct Sequencer<T, C> {
    next: u64,
    pending: BTreeMap<u64, T>,
    consume: C,
    /// The failure with the smallest index so far.
    error: Option<(u64, Error)>,
}

impl<T, C: FnMut(u64, T) -> Result<()>> Sequencer<T, C> {
    fn fail(&mut self, i: u64, e: Error) {
        if self.error.as_ref().is_none_or(|(j, _)| i < *j) {
            self.error = Some((i, e));
        }
    }

    /// Takes result `i`, then consumes every result that is now next in line.
    fn offer(&mut self, i: u64, t: T) {
        self.pending.insert(i, t);
        while let Some(t) = self.pending.remove(&self.next) {
            let n = self.next;
            self.next += 1;
            if let Err(e) = (self.consume)(n, t) {
                self.fail(n, e);
                return;
            }
        }
    }
}

/// Runs `work(state, i)` for every i in `indices` on the current rayon pool (`init` makes one
/// state per worker) and passes each result to `consume` in increasing i. A failure (of `work`
/// or `consume`) at index f skips the work of every index after f that has not started; the
/// failure with the smallest index is returned, after every smaller index has been consumed.
pub(crate) fn for_each_in_order<S, T, I, W, C>(
    indices: Range<u64>,
    init: I,
    work: W,
    consume: C,
) -> Result<()>
where
    T: Send,
    I: Fn() -> S + Sync + Send,
    W: Fn(&mut S, u64) -> Result<T> + Sync + Send,
    C: FnMut(u64, T) -> Result<()> + Send,
{
    let sequencer = Mutex::new(Sequencer {
        next: indices.start,
        pending: BTreeMap::new(),
        consume,
        error: None,
    });
    let first_failure = AtomicU64::new(u64::MAX);
    let lock = || sequencer.lock().unwrap_or_else(PoisonError::into_inner);
    indices
        .clone()
        .par_bridge()
        .for_each_init(init, |state, i| {
            if i > first_failure.load(Ordering::Relaxed) {
                return;
            }
            let result = work(state, i);
            let mut seq = lock();
            match result {
                Ok(t) => seq.offer(i, t),
                Err(e) => seq.fail(i, e),
            }
            if let Some((f, _)) = seq.error {
                first_failure.fetch_min(f, Ordering::Relaxed);
            }
        });
    let seq = sequencer
        .into_inner()
        .unwrap_or_else(PoisonError::into_inner);
    if let Some((_, e)) = seq.error {
        return Err(e);
    }
    debug_assert!(seq.pending.is_empty() && seq.next == indices.end);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pool(threads: usize) -> rayon::ThreadPool {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
    }

    /// Work of uneven length (so results finish out of order) is consumed in index order, with
    /// per-worker state, for 1 and 4 threads; nothing is left behind.
    #[test]
    fn consumes_in_index_order_whatever_the_thread_count() {
        for threads in [1, 4] {
            let mut seen = Vec::new();
            pool(threads)
                .install(|| {
                    for_each_in_order(
                        5..205,
                        || 0u64,
                        |calls, i| {
                            *calls += 1;
                            std::thread::sleep(std::time::Duration::from_micros((i * 37) % 300));
                            Ok(i * i)
                        },
                        |i, sq| {
                            seen.push((i, sq));
                            Ok(())
                        },
                    )
                })
                .unwrap();
            let want: Vec<(u64, u64)> = (5..205).map(|i| (i, i * i)).collect();
            assert_eq!(seen, want, "{threads} threads");
        }
    }

    /// A failing index stops the run: its error is returned, nothing at or after it is
    /// consumed, and every index before it is.
    #[test]
    fn a_failure_is_returned_and_stops_consumption_at_its_index() {
        for threads in [1, 3] {
            let mut seen = Vec::new();
            let e = pool(threads)
                .install(|| {
                    for_each_in_order(
                        0..100,
                        || (),
                        |_, i| {
                            if i == 40 {
                                Err(Error::Numerical(format!("passage {i} failed")))
                            } else {
                                Ok(i)
                            }
                        },
                        |i, _| {
                            seen.push(i);
                            Ok(())
                        },
                    )
                })
                .unwrap_err();
            assert!(e.to_string().contains("passage 40 failed"), "{e}");
            assert_eq!(seen, (0..40).collect::<Vec<_>>(), "{threads} threads");
        }
    }
}
