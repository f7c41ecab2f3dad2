//! Which threads trace an image's rows, and how they share them.
//!
//! The calling thread works too: it and `threads - 1` jobs on a rayon pool each run the
//! same loop, taking the next block of rows from one shared queue, top to bottom, until
//! none is left (the scheme of the Embree tracer of the peer benchmark). Blocks shrink as
//! the image is used up ("guided" scheduling): each is a share of the rows left, down to
//! one row (or a few, where a row has few pixels), so a thread traces long runs of
//! neighbouring rows while there is much to do and no thread waits at the end for more
//! than a row or two of another's. The rayon iterator this replaced handed each thread
//! runs of up to a quarter of the image that could not be split once begun, so one thread
//! could be left with a band of the bunny while the other had nothing. The pool is the
//! one the caller is in (rayon's global pool outside any) when it has the threads asked
//! for, so a render on every core starts and stops no threads: the global pool's threads,
//! already running after the scene's load and build, are reused. Only another count
//! builds a pool, of `threads - 1`.
//!
//! Finished blocks can be handed on in row order as they are done ([`InOrder`]): the PNG
//! is compressed that way while the image renders ([`super::png_stream`]).
//!
//! Which thread traces a row never changes its pixels (each pixel is a pure function of
//! the scene and its coordinates), and ray counts are sums of integers, so the bytes are
//! the same for any thread count and any interleaving.

use std::collections::BTreeMap;
use std::sync::{Mutex, PoisonError, TryLockError};

/// Blocks hold at least this many pixels (whole rows; one row if it is this wide): a
/// narrow image's rows are taken a few at a time, so taking one costs nothing beside
/// tracing it.
pub const MIN_BLOCK_PIXELS: u32 = 512;

/// A block is at most the rows left divided by this many times the threads.
pub const SHARES_PER_THREAD: usize = 4;

/// The fewest rows in a block of an image `width` pixels wide ([`MIN_BLOCK_PIXELS`]).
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

/// A block of rows taken from [`Rows`]: its first row (counted from the top of the
/// buffer) and its pixels and linear colours (empty when they are not kept).
#[derive(Debug)]
pub struct Block<'a> {
    /// The block's first row.
    pub first_row: usize,
    /// `rows * row_bytes` bytes.
    pub pixels: &'a mut [u8],
    /// The rows' linear colours, or an empty slice.
    pub linear: &'a mut [f32],
}

/// The rows of an image not yet taken, handed out from the top in blocks that shrink as
/// they run out (see the module's notes).
#[derive(Debug)]
pub struct Rows<'a> {
    left: Mutex<Block<'a>>,
    row_bytes: usize,
    min_rows: usize,
    shares: usize,
}

impl<'a> Rows<'a> {
    /// The rows of `pixels` (`row_bytes` a row) and of `linear` beside them (the same
    /// length, or empty), for `threads` threads, at least `min_rows` a block.
    pub fn new(
        pixels: &'a mut [u8],
        linear: &'a mut [f32],
        row_bytes: usize,
        min_rows: usize,
        threads: usize,
    ) -> Self {
        Self {
            left: Mutex::new(Block {
                first_row: 0,
                pixels,
                linear,
            }),
            row_bytes,
            min_rows: min_rows.max(1),
            shares: SHARES_PER_THREAD * threads.max(1),
        }
    }

    /// The next block, or `None` when every row is taken.
    pub fn next(&self) -> Option<Block<'a>> {
        let mut left = self.left.lock().unwrap_or_else(PoisonError::into_inner);
        let rows_left = left.pixels.len().checked_div(self.row_bytes)?;
        if rows_left == 0 {
            return None;
        }
        let rows = rows_left
            .div_ceil(self.shares)
            .max(self.min_rows)
            .min(rows_left);
        let (pixels, rest) = std::mem::take(&mut left.pixels).split_at_mut(rows * self.row_bytes);
        left.pixels = rest;
        let linear_len = (rows * self.row_bytes).min(left.linear.len());
        let (linear, rest) = std::mem::take(&mut left.linear).split_at_mut(linear_len);
        left.linear = rest;
        let first_row = left.first_row;
        left.first_row += rows;
        Some(Block {
            first_row,
            pixels,
            linear,
        })
    }
}

/// What takes finished rows in order ([`InOrder`]): for a render, the PNG encoder
/// ([`super::png_stream::PngStream`]).
pub trait RowSink: Send {
    /// The next rows, whole rows top to bottom, after those given before.
    fn rows(&mut self, pixels: &[u8]);
}

impl RowSink for super::png_stream::PngStream {
    fn rows(&mut self, pixels: &[u8]) {
        self.push(pixels);
    }
}

/// Finished blocks of rows handed on to one sink in row order, whatever order the
/// threads finish them in. The thread that finishes the block the sink waits for feeds
/// it that block and every later one already finished; a thread that finds the sink
/// busy leaves its block to the feeding thread and goes back to tracing, so no thread
/// ever waits for the sink. Feeding is sequential (the sink is one stream), but it runs
/// between blocks, beside the other threads' tracing, instead of after the render.
#[derive(Debug)]
pub struct InOrder<'a, S> {
    row_bytes: usize,
    ready: Mutex<Ready<'a>>,
    sink: Mutex<S>,
}

/// The blocks finished but not yet fed, by first row, and the row the sink waits for.
#[derive(Debug)]
struct Ready<'a> {
    next: usize,
    blocks: BTreeMap<usize, &'a [u8]>,
}

impl<'a, S: RowSink> InOrder<'a, S> {
    /// Rows of `row_bytes` bytes for `sink`, from row 0.
    pub fn new(row_bytes: usize, sink: S) -> Self {
        Self {
            row_bytes: row_bytes.max(1),
            ready: Mutex::new(Ready {
                next: 0,
                blocks: BTreeMap::new(),
            }),
            sink: Mutex::new(sink),
        }
    }

    /// Block `pixels`, whose first row is `first_row`, is finished: it and every block
    /// after it that is finished go to the sink now, unless another thread is feeding it
    /// (which then feeds this block too) or an earlier block is not finished yet.
    pub fn finished(&self, first_row: usize, pixels: &'a [u8]) {
        self.lock_ready().blocks.insert(first_row, pixels);
        loop {
            let mut sink = match self.sink.try_lock() {
                Ok(sink) => sink,
                Err(TryLockError::Poisoned(p)) => p.into_inner(),
                Err(TryLockError::WouldBlock) => return,
            };
            while let Some(block) = self.take_next() {
                sink.rows(block);
            }
            drop(sink);
            // A block handed in while this thread fed the sink, after it last looked,
            // found the sink busy and was left to this thread: look once more now that
            // the sink is free.
            let ready = self.lock_ready();
            if !ready.blocks.contains_key(&ready.next) {
                return;
            }
        }
    }

    /// The sink, once every block has been handed in: by then it has been fed every
    /// row. (Had a block never been handed in, the sink would lack it and every row
    /// after it: blocks are fed only in order.)
    pub fn into_sink(self) -> S {
        self.sink
            .into_inner()
            .unwrap_or_else(PoisonError::into_inner)
    }

    /// The block that starts at the row the sink waits for, taken out, the wait moved
    /// past it; or `None` if that block is not finished yet.
    fn take_next(&self) -> Option<&'a [u8]> {
        let mut ready = self.lock_ready();
        let next = ready.next;
        let block = ready.blocks.remove(&next)?;
        ready.next = next + block.len() / self.row_bytes;
        Some(block)
    }

    fn lock_ready(&self) -> std::sync::MutexGuard<'_, Ready<'a>> {
        self.ready.lock().unwrap_or_else(PoisonError::into_inner)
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
    fn every_row_is_taken_once_whatever_the_threads() {
        for (threads, width, height, min_rows) in [
            (1, 10, 1000, 1),
            (2, 10, 1000, 1),
            (4, 7, 333, 3),
            (3, 5, 1, 1),
            (2, 4, 0, 1),
        ] {
            let row_bytes = width * 3;
            let mut pixels = vec![0u8; row_bytes * height];
            let mut linear = vec![0f32; row_bytes * height];
            let rows = Rows::new(&mut pixels, &mut linear, row_bytes, min_rows, threads);
            let workers = Workers::new(Some(threads)).unwrap();
            let taken = workers.run(|| {
                let mut mine = Vec::new();
                while let Some(block) = rows.next() {
                    let n = block.pixels.len() / row_bytes;
                    assert_eq!(block.pixels.len(), n * row_bytes);
                    assert_eq!(block.linear.len(), block.pixels.len());
                    assert!(n >= min_rows.min(height - block.first_row));
                    for (j, row) in block.pixels.chunks_mut(row_bytes).enumerate() {
                        row.fill((block.first_row + j) as u8);
                    }
                    block.linear.fill(block.first_row as f32);
                    mine.extend(block.first_row..block.first_row + n);
                }
                mine
            });
            let mut all: Vec<usize> = taken.into_iter().flatten().collect();
            all.sort_unstable();
            assert_eq!(all, (0..height).collect::<Vec<_>>(), "{threads} threads");
            for (y, row) in pixels.chunks(row_bytes).enumerate() {
                assert!(row.iter().all(|&b| b == y as u8), "row {y}");
            }
        }
    }

    #[test]
    fn blocks_shrink_to_the_fewest_rows_and_linear_may_be_empty() {
        let row_bytes = 3 * 1024;
        let mut pixels = vec![0u8; row_bytes * 768];
        let rows = Rows::new(&mut pixels, &mut [], row_bytes, 1, 2);
        let mut sizes = Vec::new();
        while let Some(block) = rows.next() {
            assert!(block.linear.is_empty());
            sizes.push(block.pixels.len() / row_bytes);
        }
        assert_eq!(sizes[0], 96, "an eighth of 768 rows first");
        assert!(sizes.windows(2).all(|w| w[1] <= w[0]), "{sizes:?}");
        assert_eq!(sizes.iter().sum::<usize>(), 768);
        // Once fewer rows are left than there are shares, a block is one row.
        assert_eq!(
            sizes.iter().rev().take(7).copied().collect::<Vec<_>>(),
            [1; 7]
        );
        assert_eq!(sizes.len(), 39);
    }

    /// A sink that keeps the row numbers it is fed (each row's bytes are its number).
    struct Record(Vec<u16>, usize);

    impl RowSink for Record {
        fn rows(&mut self, pixels: &[u8]) {
            for row in pixels.chunks_exact(self.1) {
                self.0.push(u16::from_le_bytes([row[0], row[1]]));
            }
        }
    }

    #[test]
    fn finished_blocks_reach_the_sink_in_order_once() {
        for (threads, height, min_rows) in [(1, 300, 1), (2, 1000, 1), (3, 777, 2), (5, 64, 1)] {
            for round in 0..20u64 {
                let row_bytes = 6;
                let mut pixels = vec![0u8; row_bytes * height];
                let rows = Rows::new(&mut pixels, &mut [], row_bytes, min_rows, threads);
                let in_order = InOrder::new(row_bytes, Record(Vec::new(), row_bytes));
                let workers = Workers::new(Some(threads)).unwrap();
                workers.run(|| {
                    while let Some(block) = rows.next() {
                        for (j, row) in block.pixels.chunks_mut(row_bytes).enumerate() {
                            let y = (block.first_row + j) as u16;
                            row[..2].copy_from_slice(&y.to_le_bytes());
                        }
                        // Uneven work, so that blocks finish out of order.
                        let spin = (block.first_row as u64 * 7919 + round * 104_729) % 50_000;
                        for i in 0..spin {
                            std::hint::black_box(i);
                        }
                        in_order.finished(block.first_row, block.pixels);
                    }
                });
                let fed = in_order.into_sink().0;
                let expect: Vec<u16> = (0..height as u16).collect();
                assert_eq!(fed, expect, "{threads} threads, round {round}");
            }
        }
    }

    #[test]
    fn blocks_after_a_missing_one_wait() {
        let row_bytes = 2;
        let pixels: Vec<u8> = (0..10u16).flat_map(u16::to_le_bytes).collect();
        let in_order = InOrder::new(row_bytes, Record(Vec::new(), row_bytes));
        in_order.finished(3, &pixels[6..12]);
        in_order.finished(0, &pixels[0..4]);
        in_order.finished(8, &pixels[16..20]);
        // Rows 0-1 fed; 3-5 and 8-9 wait for row 2.
        assert_eq!(in_order.into_sink().0, [0, 1]);
        let in_order = InOrder::new(row_bytes, Record(Vec::new(), row_bytes));
        in_order.finished(3, &pixels[6..16]);
        in_order.finished(2, &pixels[4..6]);
        in_order.finished(0, &pixels[0..4]);
        in_order.finished(8, &pixels[16..20]);
        assert_eq!(in_order.into_sink().0, (0..10).collect::<Vec<u16>>());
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
