//! Which threads trace an image's rows, and how they share them.
//!
//! The calling thread works too: it and `threads - 1` jobs on a rayon pool each run the
//! same loop, taking the next block of rows from one shared queue, top to bottom, until
//! none is left (the scheme of the Embree tracer of the peer benchmark, with blocks of one
//! row where a row has enough pixels). So no thread waits while another has more than one
//! block to go, and the last block is all a thread can be left waiting for (the rayon
//! iterator this replaced handed each thread runs of up to a quarter of the image that
//! could not be split once begun). The pool is the one the caller is in (rayon's global
//! pool outside any) when it has the threads asked for, so a render on every core starts
//! and stops no threads: the global pool's threads, already running after the scene's
//! load and build, are reused. Only another count builds a pool, of `threads - 1`.
//!
//! Which thread traces a row never changes its pixels (each pixel is a pure function of
//! the scene and its coordinates), and ray counts are sums of integers, so the bytes are
//! the same for any thread count and any interleaving.

use std::sync::{Mutex, PoisonError};

/// Blocks hold at least this many pixels (whole rows; one row if it is this wide): a
/// narrow image's rows are taken a few at a time, so taking one costs nothing beside
/// tracing it.
pub const MIN_BLOCK_PIXELS: u32 = 512;

/// Rows in a block of an image `width` pixels wide ([`MIN_BLOCK_PIXELS`]).
#[must_use]
pub fn block_rows(width: u32) -> usize {
    MIN_BLOCK_PIXELS.div_ceil(width.max(1)) as usize
}

/// The threads of one render: the caller's and, beside it, jobs on a rayon pool.
#[derive(Debug)]
pub enum Workers {
    /// The calling thread alone (one thread asked for, or a pool of one).
    Caller,
    /// The caller and `helpers` jobs on the pool the caller is in (rayon's global pool
    /// when it is in none), which has `helpers + 1` threads.
    Current {
        /// Jobs spawned beside the caller.
        helpers: usize,
    },
    /// The caller and one job on each thread of a pool of its own.
    Own(rayon::ThreadPool),
}

impl Workers {
    /// Threads for a render on `threads` threads (`None` or 0: rayon's default, the
    /// current pool's count: every core, or `RAYON_NUM_THREADS`).
    ///
    /// # Errors
    /// If a pool of another size is needed and cannot be started.
    pub fn new(threads: Option<usize>) -> Result<Self, rayon::ThreadPoolBuildError> {
        if threads == Some(1) {
            // Without asking rayon for its count, which would start its global pool.
            return Ok(Workers::Caller);
        }
        let current = rayon::current_num_threads();
        let wanted = threads.filter(|&n| n > 0).unwrap_or(current);
        if wanted <= 1 {
            Ok(Workers::Caller)
        } else if wanted == current {
            Ok(Workers::Current {
                helpers: wanted - 1,
            })
        } else {
            rayon::ThreadPoolBuilder::new()
                .num_threads(wanted - 1)
                .thread_name(|i| format!("ronray-render-{i}"))
                .build()
                .map(Workers::Own)
        }
    }

    /// Threads that run [`Workers::run`]'s work, the caller's included.
    #[must_use]
    pub fn count(&self) -> usize {
        1 + self.helpers()
    }

    fn helpers(&self) -> usize {
        match self {
            Workers::Caller => 0,
            Workers::Current { helpers } => *helpers,
            Workers::Own(pool) => pool.current_num_threads(),
        }
    }

    /// Runs `work` on every thread at once, the caller's among them, and returns what
    /// each returned, in no particular order. A panic in any is raised here once all
    /// are done.
    pub fn run<R: Send>(&self, work: impl Fn() -> R + Sync) -> Vec<R> {
        let helpers = self.helpers();
        if helpers == 0 {
            return vec![work()];
        }
        let results = Mutex::new(Vec::with_capacity(helpers + 1));
        let keep = |r: R| {
            results
                .lock()
                .unwrap_or_else(PoisonError::into_inner)
                .push(r);
        };
        match self {
            Workers::Own(pool) => pool.in_place_scope(|s| spawn_all(s, helpers, &work, &keep)),
            _ => rayon::in_place_scope(|s| spawn_all(s, helpers, &work, &keep)),
        }
        results.into_inner().unwrap_or_else(PoisonError::into_inner)
    }
}

/// Spawns `helpers` jobs that run `work` and hand the result to `keep`, then does the
/// same on the calling thread.
fn spawn_all<'s, R: Send + 's>(
    scope: &rayon::Scope<'s>,
    helpers: usize,
    work: &'s (impl Fn() -> R + Sync),
    keep: &'s (impl Fn(R) + Sync),
) {
    for _ in 0..helpers {
        scope.spawn(move |_| keep(work()));
    }
    keep(work());
}

/// Items handed out one at a time to whichever thread asks next, in the order the
/// iterator gives them.
#[derive(Debug)]
pub struct Queue<I> {
    items: Mutex<I>,
}

impl<I: Iterator> Queue<I> {
    /// A queue of `items`.
    pub fn new(items: I) -> Self {
        Self {
            items: Mutex::new(items),
        }
    }

    /// The next item, or `None` when all are taken.
    pub fn next(&self) -> Option<I::Item> {
        self.items
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .next()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashSet;
    use std::sync::atomic::{AtomicUsize, Ordering};

    #[test]
    fn blocks_are_whole_rows_of_enough_pixels() {
        assert_eq!(block_rows(1024), 1);
        assert_eq!(block_rows(512), 1);
        assert_eq!(block_rows(511), 2);
        assert_eq!(block_rows(64), 8);
        assert_eq!(block_rows(1), 512);
        assert_eq!(block_rows(0), 512);
    }

    #[test]
    fn the_thread_count_asked_for_runs_the_work() {
        for threads in [Some(1), Some(2), Some(3), Some(5), None, Some(0)] {
            let workers = Workers::new(threads).unwrap();
            let expected = threads
                .filter(|&n| n > 0)
                .unwrap_or_else(rayon::current_num_threads);
            assert_eq!(workers.count(), expected, "{threads:?}");
            let calls = AtomicUsize::new(0);
            let results = workers.run(|| calls.fetch_add(1, Ordering::Relaxed));
            assert_eq!(results.len(), expected);
            assert_eq!(calls.load(Ordering::Relaxed), expected);
            let distinct: HashSet<usize> = results.into_iter().collect();
            assert_eq!(distinct.len(), expected, "each call returned its own");
        }
    }

    #[test]
    fn the_callers_pool_is_reused_when_its_size_is_asked_for() {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(3)
            .build()
            .unwrap();
        pool.install(|| {
            assert!(matches!(
                Workers::new(Some(3)).unwrap(),
                Workers::Current { helpers: 2 }
            ));
            assert!(matches!(
                Workers::new(None).unwrap(),
                Workers::Current { .. }
            ));
            assert!(matches!(Workers::new(Some(2)).unwrap(), Workers::Own(_)));
            assert!(matches!(Workers::new(Some(1)).unwrap(), Workers::Caller));
        });
    }

    #[test]
    fn every_item_is_taken_once_whatever_the_threads() {
        for threads in [1, 2, 4] {
            let queue = Queue::new(0..1000usize);
            let workers = Workers::new(Some(threads)).unwrap();
            let taken = workers.run(|| {
                let mut mine = Vec::new();
                while let Some(i) = queue.next() {
                    mine.push(i);
                }
                mine
            });
            let mut all: Vec<usize> = taken.into_iter().flatten().collect();
            all.sort_unstable();
            assert_eq!(all, (0..1000).collect::<Vec<_>>(), "{threads} threads");
        }
    }

    #[test]
    fn a_panic_in_a_helper_reaches_the_caller() {
        let workers = Workers::new(Some(3)).unwrap();
        let calls = AtomicUsize::new(0);
        let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            workers.run(|| {
                if calls.fetch_add(1, Ordering::SeqCst) == 1 {
                    panic!("row failed");
                }
            })
        }));
        assert!(r.is_err());
        assert_eq!(calls.load(Ordering::SeqCst), 3, "the others ran to the end");
    }
}
